#include "dqp/hal/input_file.hpp"

#include <filesystem>
#include <system_error>

namespace dqp::hal {

bool check_input_file(const std::string& path, std::size_t max_bytes, std::size_t& size, std::string& why) {
  if (path.empty()) {
    why = "an empty file name";
    return false;
  }
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) {
    why = path + ": cannot open file (no such file)";
    return false;
  }
  if (std::filesystem::is_directory(status)) {
    why = path + ": is a directory, not a file";
    return false;
  }
  if (!std::filesystem::is_regular_file(status)) {
    why = path + ": not a regular file (a FIFO, device or socket); give a file";
    return false;
  }
  const auto bytes = std::filesystem::file_size(path, ec);
  if (ec) {
    why = path + ": cannot read its size (" + ec.message() + ")";
    return false;
  }
  if (bytes > max_bytes) {
    why = path + ": " + std::to_string(bytes) + " bytes, over the limit of " + std::to_string(max_bytes) +
          " bytes for this kind of file";
    return false;
  }
  size = static_cast<std::size_t>(bytes);
  return true;
}

}  // namespace dqp::hal
