#include <dqp/host/program.hpp>

#include <exception>
#include <new>
#include <string>

#include <dqp/hal/terminal.hpp>
#include <dqp/host/input_error.hpp>

namespace dqp::host {

int run_program(const char* program, CLI::App& app, int argc, char** argv, const int& exit_code) {
  const std::string internal = std::string(program) + ": internal error";
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    hal::print_refusal(program, e.what(), " (try --help)");
    return 2;
  } catch (const InputError& e) {
    hal::print_refusal(program, e.what());
    return 2;
  } catch (const std::bad_alloc&) {
    // Every input is held to a size limit before it is read: running out of
    // memory here is the machine's limit, not bad input.
    hal::print_refusal(program, "out of memory");
    return 3;
  } catch (const std::exception& e) {
    hal::print_refusal(internal.c_str(), e.what());
    return 3;
  }
  const int output = hal::finish_stdout(program);
  return output != 0 ? output : exit_code;
}

}  // namespace dqp::host
