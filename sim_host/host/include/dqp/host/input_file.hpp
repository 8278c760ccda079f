#pragma once
// The files a host tool reads and writes, checked before the work starts.
//
// Each check throws InputError with one line ("PATH: reason", "OPTION PATH:
// reason") on a file the tool may not use: the host's one way to refuse,
// turned into exit code 2 in main (run_program).
//
// check_input_file: whether a path names a file a host tool may read whole:
// it exists, is a regular file (a FIFO would block, a device such as
// /dev/zero never ends, a directory has no bytes) and is at most `max_bytes`
// long. Checked before the file is opened.
//
// check_output_file: whether a tool may write a result to a path once its
// work is done, checked before the work (a typo in a folder name must not
// cost a long run its result) and without touching the file: its folder
// exists and is writable, it is not a folder, and it is none of the inputs
// nor another output of the same run (one file never holds two results or
// overwrites what the run reads).
//
// Host tools only (they allocate their messages).
#include <cstddef>
#include <string>
#include <vector>

namespace dqp::host {

// The file's size. `option` ("--log"), when given, starts each refusal.
std::size_t check_input_file(const std::string& path, std::size_t max_bytes, const std::string& option = "");
// The whole file, checked first.
std::string read_input_file(const std::string& path, std::size_t max_bytes);

// One file a run writes, under the name of the option that gave it.
struct OutputFile {
  const char* option;  // "--report"
  std::string path;    // "" when the output is not wanted (then never checked)
};

// Every wanted output may be written; `inputs` are the files the run reads.
void check_output_files(const std::vector<OutputFile>& outputs, const std::vector<std::string>& inputs);

}  // namespace dqp::host
