#include <dqp/host/input_file.hpp>

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <system_error>

namespace dqp::host {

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

namespace {

// The same file whether or not it exists yet: both canonical paths, or the
// same inode when both exist (hard links).
bool same_file(const std::string& a, const std::string& b) {
  std::error_code ec1, ec2;
  if (std::filesystem::exists(a, ec1) && std::filesystem::exists(b, ec2)) {
    std::error_code ec;
    return std::filesystem::equivalent(a, b, ec);
  }
  const auto ca = std::filesystem::weakly_canonical(a, ec1), cb = std::filesystem::weakly_canonical(b, ec2);
  return !ec1 && !ec2 && ca == cb;
}

bool check_one_output(const std::string& path, std::string& why) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    why = "is a directory; give a file name";
    return false;
  }
  std::filesystem::path folder = std::filesystem::path(path).parent_path();
  if (folder.empty()) folder = ".";
  if (!std::filesystem::is_directory(folder, ec)) {
    why = "its folder " + folder.string() + " does not exist";
    return false;
  }
  const bool exists = std::filesystem::exists(path, ec);
  if (::access(exists ? path.c_str() : folder.c_str(), W_OK) != 0) {
    why = std::string("cannot write ") + (exists ? "the file" : "in its folder") + " (" + std::strerror(errno) + ")";
    return false;
  }
  return true;
}

}  // namespace

bool check_output_files(const std::vector<OutputFile>& outputs, const std::vector<std::string>& inputs, std::string& why) {
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    const OutputFile& out = outputs[i];
    if (out.path.empty()) continue;
    const std::string name = std::string(out.option) + " " + out.path + ": ";
    std::string reason;
    if (!check_one_output(out.path, reason)) {
      why = name + reason;
      return false;
    }
    for (const std::string& input : inputs) {
      std::error_code ec;
      if (input.empty() || !std::filesystem::exists(input, ec)) continue;  // a built-in name, or refused as an input
      if (same_file(out.path, input)) {
        why = name + "is also an input of this run (" + input + "); writing it would destroy what is read";
        return false;
      }
    }
    for (std::size_t k = 0; k < i; ++k)
      if (!outputs[k].path.empty() && same_file(out.path, outputs[k].path)) {
        why = name + "is also given to " + outputs[k].option + "; each output needs its own file";
        return false;
      }
  }
  return true;
}

}  // namespace dqp::host
