#pragma once
// Bad input outside the core (command lines, map files, bus options) is
// reported by throwing InputError with one line that names the option, file
// or field and what is wrong; main() prints it and exits 2.
#include <stdexcept>
#include <string>

namespace dqp::host {

struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace dqp::host
