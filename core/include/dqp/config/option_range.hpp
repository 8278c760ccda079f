#pragma once
// The valid range of a numeric option, declared with the option itself
// (declare_planner_options, ...): shown in --help, checked by both parsers
// (dqp-node's OptionParser and the CLI11 adapter of dqp-sim) when the value
// is read, and again by choose_planner / flight_options_valid for options
// built in code. Allocation-free.
#include <cmath>
#include <cstddef>
#include <cstdio>

namespace dqp {

struct Range {
  double lo = 0.0;
  double hi = 0.0;
  bool lo_open = false;  // (lo, ...: lo itself is refused
  bool hi_open = false;  // ..., hi): hi itself is refused
  bool has_sentinel = false;  // `sentinel` is valid too, outside [lo, hi] ("-1: the mode's")
  double sentinel = 0.0;

  static constexpr Range closed(double lo, double hi) { return {lo, hi, false, false}; }
  static constexpr Range above(double lo, double hi) { return {lo, hi, true, false}; }  // (lo, hi]
  static constexpr Range below(double lo, double hi) { return {lo, hi, false, true}; }  // [lo, hi)
  // `sentinel` or [lo, hi]: a value that means "the default" beside the real ones.
  static constexpr Range closed_or(double sentinel, double lo, double hi) { return {lo, hi, false, false, true, sentinel}; }

  // NaN and the infinities are never inside.
  bool contains(double v) const {
    if (!std::isfinite(v)) return false;
    if (has_sentinel && v == sentinel) return true;
    const bool lo_ok = lo_open ? v > lo : v >= lo;
    const bool hi_ok = hi_open ? v < hi : v <= hi;
    return lo_ok && hi_ok;
  }
  // "[0, 10]", "(0, 100]", "1..3000" (integers), "-1 or [0, 5]".
  void format(char* out, std::size_t n, bool integer) const {
    char either[24] = "";
    if (has_sentinel) std::snprintf(either, sizeof either, "%g or ", sentinel);
    if (integer) std::snprintf(out, n, "%s%.0f..%.0f", either, lo, hi);
    else std::snprintf(out, n, "%s%c%g, %g%c", either, lo_open ? '(' : '[', lo, hi, hi_open ? ')' : ']');
  }
};

// An option whose value lies outside its range: `why` gets
// "--name VALUE: out of range R" (VALUE as the program holds it).
inline bool refuse_out_of_range(const char* name, double value, const Range& r, bool integer, char* why,
                                std::size_t n) {
  char range[64];
  r.format(range, sizeof range, integer);
  std::snprintf(why, n, "%s %g: out of range %s", name, value, range);
  return false;
}

// Checks every declared number against its range (the sixth "parser": it
// reads nothing, it only checks). The first value out of range is reported.
struct RangeChecker {
  char* why;
  std::size_t why_size;
  bool ok = true;
  void number(const char* name, const double& v, const char*, const Range& r, const char* = nullptr) {
    if (ok && !r.contains(v)) ok = refuse_out_of_range(name, v, r, false, why, why_size);
  }
  template <class Int>
  void integer(const char* name, const Int& v, const char*, const Range& r, const char* = nullptr) {
    if (ok && !r.contains(static_cast<double>(v))) ok = refuse_out_of_range(name, static_cast<double>(v), r, true, why, why_size);
  }
  template <class Int>
  void integer(const char*, const Int&, const char*) {}  // any value of its type
  template <class Field>
  void flag(const char*, const Field&, const char*) {}
  template <class Field>
  void text(const char*, const Field&, const char*) {}
};

}  // namespace dqp
