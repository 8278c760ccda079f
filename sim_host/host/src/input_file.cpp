#include <dqp/host/input_file.hpp>

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <system_error>

#include <dqp/host/input_error.hpp>

namespace dqp::host {

std::size_t check_input_file(const std::string& path, std::size_t max_bytes, const std::string& option) {
  const std::string name = option.empty() ? path : option + " " + path;
  if (path.empty()) throw InputError((option.empty() ? "" : option + ": ") + "an empty file name");
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) throw InputError(name + ": cannot open file (no such file)");
  if (std::filesystem::is_directory(status)) throw InputError(name + ": is a directory, not a file");
  if (!std::filesystem::is_regular_file(status))
    throw InputError(name + ": not a regular file (a FIFO, device or socket); give a file");
  const auto bytes = std::filesystem::file_size(path, ec);
  if (ec) throw InputError(name + ": cannot read its size (" + ec.message() + ")");
  if (bytes > max_bytes)
    throw InputError(name + ": " + std::to_string(bytes) + " bytes, over the limit of " + std::to_string(max_bytes) +
                     " bytes for this kind of file");
  return static_cast<std::size_t>(bytes);
}

std::string read_input_file(const std::string& path, std::size_t max_bytes) {
  const std::size_t size = check_input_file(path, max_bytes);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open file");
  std::string data(size, '\0');
  in.read(data.data(), static_cast<std::streamsize>(size));
  if (static_cast<std::uintmax_t>(in.gcount()) != size) throw InputError(path + ": read failed (the file changed or is unreadable)");
  return data;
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

// Why `path` cannot take an output, or "" when it can.
std::string output_problem(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) return "is a directory; give a file name";
  std::filesystem::path folder = std::filesystem::path(path).parent_path();
  if (folder.empty()) folder = ".";
  if (!std::filesystem::is_directory(folder, ec)) return "its folder " + folder.string() + " does not exist";
  const bool exists = std::filesystem::exists(path, ec);
  if (::access(exists ? path.c_str() : folder.c_str(), W_OK) != 0)
    return std::string("cannot write ") + (exists ? "the file" : "in its folder") + " (" + std::strerror(errno) + ")";
  return {};
}

}  // namespace

void check_output_files(const std::vector<OutputFile>& outputs, const std::vector<std::string>& inputs) {
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    const OutputFile& out = outputs[i];
    if (out.path.empty()) continue;
    const std::string name = std::string(out.option) + " " + out.path + ": ";
    if (const std::string problem = output_problem(out.path); !problem.empty()) throw InputError(name + problem);
    for (const std::string& input : inputs) {
      std::error_code ec;
      if (input.empty() || !std::filesystem::exists(input, ec)) continue;  // a built-in name, or refused as an input
      if (same_file(out.path, input))
        throw InputError(name + "is also an input of this run (" + input + "); writing it would destroy what is read");
    }
    for (std::size_t k = 0; k < i; ++k)
      if (!outputs[k].path.empty() && same_file(out.path, outputs[k].path))
        throw InputError(name + "is also given to " + outputs[k].option + "; each output needs its own file");
  }
}

}  // namespace dqp::host
