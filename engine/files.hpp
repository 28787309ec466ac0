// Small helpers for the files fedrl reads (scenarios, sweeps, mazes, floor plans) and the output
// directories it writes.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace fedrl {

// "dir/name.ext" -> "name".
inline std::string file_stem(const std::string& path) {
  const auto slash = path.find_last_of('/');
  std::string s = slash == std::string::npos ? path : path.substr(slash + 1);
  const auto dot = s.find_last_of('.');
  return dot == std::string::npos ? s : s.substr(0, dot);
}

// The whole of an input file that must be a readable regular file; `what` names it in the
// message ("a scenario file"). Anything else (missing, unreadable, a directory, a FIFO, a device
// such as /dev/null) throws InputError "PATH: expected WHAT (a readable regular file), found ...",
// without blocking: a FIFO is opened non-blocking and refused.
std::string read_input_file(const std::string& path, const std::string& what);

// An input file opened with read_input_file's checks, read piece by piece (a file of any size
// costs the memory of one buffer). Throws InputError as read_input_file does.
class InputFile {
 public:
  InputFile(const std::string& path, const std::string& what);
  ~InputFile();
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;
  // Up to n bytes into buf; 0 at the end of the file.
  std::size_t read(char* buf, std::size_t n);
  std::uint64_t size() const { return size_; }

 private:
  std::string path_, what_;
  int fd_ = -1;
  std::uint64_t size_ = 0;
};

// A digest of the file's contents (32 hex digits), "" if it cannot be read. Computed once per
// version of the file in a process: cached by path, device, inode, size and modification time.
std::string file_digest(const std::string& path);

// An output directory, made ready before a run starts: created if missing (with its missing
// parents) and probed by creating and removing a file in it, so that an unwritable place (a path
// under a file, /proc, a read-only file system) is found before any work. `option` names where the
// path came from in the message ("--out"). Unless keep() is called, the destructor removes the
// directories it created (if they are still empty), so a run that fails writes nothing.
// Writes `content` to `path` atomically: to a temporary name unique to this host, process and call
// (PATH.tmp-HOST-PID-N), then renamed into place; safe when several processes, on one machine or
// several sharing a network file system, write into one folder. A killed writer may leave its
// temporary file behind (never PATH itself half-written). Throws std::runtime_error.
void write_file_atomic(const std::string& path, const std::string& content);

class OutputDir {
 public:
  OutputDir(std::string path, const std::string& option);
  ~OutputDir();
  OutputDir(const OutputDir&) = delete;
  OutputDir& operator=(const OutputDir&) = delete;
  const std::string& path() const { return path_; }
  void keep() { keep_ = true; }

 private:
  std::string path_;
  std::vector<std::string> created_;  // outermost first
  bool keep_ = false;
};

}  // namespace fedrl
