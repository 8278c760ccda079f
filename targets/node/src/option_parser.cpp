#include <dqp/target/option_parser.hpp>

#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <cstring>

namespace dqp {

namespace {

// A value shown in an error: control bytes become '?', and it is cut short,
// so a hostile argument cannot garble the terminal or the line.
void quote(const char* value, char* out, std::size_t n) {
  std::size_t i = 0;
  for (; value[i] != '\0' && i + 4 < n && i < 40; ++i) {
    const unsigned char c = static_cast<unsigned char>(value[i]);
    out[i] = c < 0x20 || c == 0x7F ? '?' : static_cast<char>(c);
  }
  if (value[i] != '\0' && i + 4 < n) {
    std::memcpy(out + i, "...", 3);
    i += 3;
  }
  out[i] = '\0';
}

}  // namespace

bool OptionParser::out_of_range(const Entry& e, const char* shown, char* why, std::size_t why_size) {
  char range[64];
  e.range.format(range, sizeof range, e.kind != Kind::kNumber);
  std::snprintf(why, why_size, "%s '%s': out of range %s", e.name, shown, range);
  return false;
}

void OptionParser::add(const char* name, Kind kind, void* field, const char* help, std::size_t text_capacity,
                       const Range* range) {
  if (count_ == kCapacity) {
    overflow_ = true;
    return;
  }
  Entry& e = entries_[count_++];
  e = Entry{name, kind, field, help, text_capacity, {}, range != nullptr, range != nullptr ? *range : Range{}};
  switch (kind) {
    case Kind::kNumber: std::snprintf(e.default_text, sizeof e.default_text, "%g", *static_cast<double*>(field)); break;
    case Kind::kInt: std::snprintf(e.default_text, sizeof e.default_text, "%d", *static_cast<int*>(field)); break;
    case Kind::kU64:
      std::snprintf(e.default_text, sizeof e.default_text, "%llu",
                    static_cast<unsigned long long>(*static_cast<std::uint64_t*>(field)));
      break;
    case Kind::kFlag: break;
    case Kind::kText: std::snprintf(e.default_text, sizeof e.default_text, "%s", static_cast<const char*>(field)); break;
  }
}

void OptionParser::number(const char* name, double& field, const char* help, const Range& range,
                          const char* shown_default) {
  add(name, Kind::kNumber, &field, help, 0, &range);
  if (shown_default != nullptr && !overflow_)
    std::snprintf(entries_[count_ - 1].default_text, sizeof entries_[count_ - 1].default_text, "%s", shown_default);
}
void OptionParser::integer(const char* name, int& field, const char* help, const Range& range, const char* shown_default) {
  add(name, Kind::kInt, &field, help, 0, &range);
  if (shown_default != nullptr && !overflow_)
    std::snprintf(entries_[count_ - 1].default_text, sizeof entries_[count_ - 1].default_text, "%s", shown_default);
}
void OptionParser::integer(const char* name, std::uint64_t& field, const char* help) {
  add(name, Kind::kU64, &field, help, 0);
}
void OptionParser::flag(const char* name, bool& field, const char* help) { add(name, Kind::kFlag, &field, help, 0); }

bool OptionParser::set(const Entry& e, const char* value, char* why, std::size_t why_size) {
  char shown[48];
  quote(value, shown, sizeof shown);
  char* end = nullptr;
  errno = 0;
  switch (e.kind) {
    case Kind::kNumber: {
      const double v = std::strtod(value, &end);
      if (end == value || *end != '\0' || errno == ERANGE) {
        std::snprintf(why, why_size, "%s '%s': not a number", e.name, shown);
        return false;
      }
      if (!e.range.contains(v)) return out_of_range(e, shown, why, why_size);
      *static_cast<double*>(e.field) = v;
      return true;
    }
    case Kind::kInt:
    case Kind::kU64: {
      const bool is_int = e.kind == Kind::kInt;
      const long long v = std::strtoll(value, &end, 10);
      const bool in_range = is_int ? v >= INT_MIN && v <= INT_MAX : v >= 0;
      if (end == value || *end != '\0' || errno == ERANGE || !in_range) {
        std::snprintf(why, why_size, "%s '%s': not %s", e.name, shown, is_int ? "an integer" : "a whole number >= 0");
        return false;
      }
      if (is_int && e.has_range && !e.range.contains(static_cast<double>(v))) return out_of_range(e, shown, why, why_size);
      if (is_int) *static_cast<int*>(e.field) = static_cast<int>(v);
      else *static_cast<std::uint64_t*>(e.field) = static_cast<std::uint64_t>(v);
      return true;
    }
    case Kind::kText: {
      const std::size_t n = std::strlen(value);
      if (n + 1 > e.text_capacity) {
        std::snprintf(why, why_size, "%s '%s': longer than %zu characters", e.name, shown, e.text_capacity - 1);
        return false;
      }
      std::memcpy(e.field, value, n + 1);  // FixedText<N> is its N bytes
      return true;
    }
    case Kind::kFlag: break;
  }
  return false;
}

OptionParser::Result OptionParser::parse(int argc, char** argv, char* why, std::size_t why_size) {
  if (overflow_) {
    std::snprintf(why, why_size, "internal error: more than %d options declared", kCapacity);
    return Result::kError;
  }
  bool given[kCapacity] = {};  // a repeated option is refused, as CLI11 refuses it in dqp-sim
  for (int i = 1; i < argc; ++i) {
    const char* arg = argv[i];
    if (std::strcmp(arg, "--help") == 0 || std::strcmp(arg, "-h") == 0) return Result::kHelp;
    const char* eq = std::strchr(arg, '=');
    const std::size_t name_len = eq != nullptr ? static_cast<std::size_t>(eq - arg) : std::strlen(arg);
    const Entry* found = nullptr;
    for (int k = 0; k < count_ && found == nullptr; ++k)
      if (std::strlen(entries_[k].name) == name_len && std::strncmp(entries_[k].name, arg, name_len) == 0) found = &entries_[k];
    char shown[48];
    quote(arg, shown, sizeof shown);
    if (found == nullptr) {
      std::snprintf(why, why_size, "%s: %s", shown, arg[0] == '-' ? "unknown option" : "unexpected argument");
      return Result::kError;
    }
    if (given[found - entries_]) {
      std::snprintf(why, why_size, "%s given twice: give each option once", found->name);
      return Result::kError;
    }
    given[found - entries_] = true;
    if (found->kind == Kind::kFlag) {
      if (eq != nullptr) {
        std::snprintf(why, why_size, "%s is a flag: it takes no value", found->name);
        return Result::kError;
      }
      *static_cast<bool*>(found->field) = true;
      continue;
    }
    const char* value = eq != nullptr ? eq + 1 : (i + 1 < argc ? argv[++i] : nullptr);
    if (value == nullptr) {
      std::snprintf(why, why_size, "%s needs a value", found->name);
      return Result::kError;
    }
    if (!set(*found, value, why, why_size)) return Result::kError;
  }
  return Result::kOk;
}

void OptionParser::print_help(std::FILE* out, const char* intro) const {
  std::fprintf(out, "%s\n\nOptions:\n  --help  this text\n", intro);
  for (int k = 0; k < count_; ++k) {
    const Entry& e = entries_[k];
    const char* value = e.kind == Kind::kFlag ? "" : e.kind == Kind::kText ? " TEXT" : e.kind == Kind::kNumber ? " NUMBER" : " INT";
    std::fprintf(out, "  %s%s\n      %s", e.name, value, e.help);
    if (e.has_range) {
      char range[64];
      e.range.format(range, sizeof range, e.kind != Kind::kNumber);
      std::fprintf(out, "; %s", range);
    }
    if (e.kind != Kind::kFlag && e.default_text[0] != '\0') std::fprintf(out, " (default: %s)", e.default_text);
    std::fprintf(out, "\n");
  }
}

}  // namespace dqp
