#pragma once
// dqp-node's command line, without the heap or exceptions: options are
// declared into a fixed table (each binds a field of the caller's), then
// parse() fills the fields from argv. `--name VALUE` and `--name=VALUE`;
// flags take no value; an option given twice is refused; `--help` asks for
// the help. The same option
// declarations (declare_planner_options, ...) also drive CLI11 in dqp-sim,
// through an adapter with the same five methods: one definition of each
// option. Every number has its valid range (option_range.hpp), checked here
// as the value is read and shown in --help.
#include <cstddef>
#include <cstdint>
#include <cstdio>

#include <dqp/config/fixed_text.hpp>
#include <dqp/config/option_range.hpp>

namespace dqp {

class OptionParser {
 public:
  enum class Result { kOk, kHelp, kError };
  static constexpr int kCapacity = 64;

  // Every name starts with "--"; `help` is one line. The field's value at
  // declaration is its default (shown in --help).
  void number(const char* name, double& field, const char* help, const Range& range,
              const char* shown_default = nullptr);
  // `shown_default`, when given: what --help shows as the default, where the
  // field's initial value means "the mode's choice".
  void integer(const char* name, int& field, const char* help, const Range& range, const char* shown_default = nullptr);
  // Any value of the type (a seed).
  void integer(const char* name, std::uint64_t& field, const char* help);
  void flag(const char* name, bool& field, const char* help);
  template <std::size_t N>
  void text(const char* name, FixedText<N>& field, const char* help) {
    static_assert(sizeof(FixedText<N>) == N, "parse() writes the text into the FixedText's own bytes");
    add(name, Kind::kText, &field, help, N);
  }

  // On kError, `why` holds one line naming the option (or argument) and the
  // reason. Later options win over earlier ones, as in CLI11.
  [[nodiscard]] Result parse(int argc, char** argv, char* why, std::size_t why_size);
  // `intro`, then one line per option with its default.
  void print_help(std::FILE* out, const char* intro) const;
  // True when the table overflowed at declaration (a programming error,
  // reported by parse()).
  bool overflowed() const { return overflow_; }

 private:
  enum class Kind { kNumber, kInt, kU64, kFlag, kText };
  struct Entry {
    const char* name;
    Kind kind;
    void* field;
    const char* help;
    std::size_t text_capacity;  // kText: the FixedText's N
    char default_text[32];
    bool has_range;
    Range range;  // kNumber, kInt
  };
  void add(const char* name, Kind kind, void* field, const char* help, std::size_t text_capacity,
           const Range* range = nullptr);
  bool set(const Entry& e, const char* value, char* why, std::size_t why_size);
  static bool out_of_range(const Entry& e, const char* shown, char* why, std::size_t why_size);

  Entry entries_[kCapacity];
  int count_ = 0;
  bool overflow_ = false;
};

}  // namespace dqp
