#include "engine/files.hpp"

#include <fcntl.h>
#include <fmt/core.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <stdexcept>
#include <utility>
#include <vector>

#include "engine/fingerprint.hpp"
#include "engine/input_error.hpp"

namespace fedrl {

namespace {
// What a file that is not a regular file is, for messages.
std::string file_kind(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

std::string open_error(int err) {
  if (err == ENOENT) return "nothing (no such file or directory)";
  return fmt::format("a file it cannot open ({})", std::strerror(err));
}
}  // namespace

InputFile::InputFile(const std::string& path, const std::string& what) : path_(path), what_(what) {
  auto refuse = [&](const std::string& found) -> InputError {
    return InputError(input_message(path, 0, "", what + " (a readable regular file)", found));
  };
  // O_NONBLOCK: opening a FIFO for reading does not wait for a writer.
  fd_ = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) throw refuse(open_error(errno));
  struct stat st {};
  const int err = ::fstat(fd_, &st) != 0 ? errno : 0;
  if (err != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd_);
    fd_ = -1;
    throw refuse(err != 0 ? open_error(err) : file_kind(st.st_mode));
  }
  size_ = static_cast<std::uint64_t>(st.st_size);
}

InputFile::~InputFile() {
  if (fd_ >= 0) ::close(fd_);
}

std::size_t InputFile::read(char* buf, std::size_t n) {
  for (;;) {
    const ssize_t r = ::read(fd_, buf, n);
    if (r >= 0) return static_cast<std::size_t>(r);
    if (errno == EINTR) continue;
    throw InputError(
        input_message(path_, 0, "", what_ + " (a readable regular file)",
                      fmt::format("a file it cannot read ({})", std::strerror(errno))));
  }
}

std::string read_input_file(const std::string& path, const std::string& what) {
  InputFile f(path, what);
  std::string text;
  char buf[1 << 16];
  while (const std::size_t n = f.read(buf, sizeof buf)) text.append(buf, n);
  return text;
}

std::string file_digest(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) return "";
  // The version of the file: a rewrite changes its modification time (or size, or inode).
  const std::string version = fmt::format("{}:{}:{}:{}.{}", st.st_dev, st.st_ino, st.st_size,
                                          st.st_mtim.tv_sec, st.st_mtim.tv_nsec);
  static std::mutex mu;
  static std::map<std::string, std::pair<std::string, std::string>>
      cache;  // path -> version, digest
  {
    std::lock_guard<std::mutex> lock(mu);
    const auto it = cache.find(path);
    if (it != cache.end() && it->second.first == version) return it->second.second;
  }
  std::string digest;
  try {
    InputFile f(path, "an input file");
    Fingerprint fp;
    fp.add_u64(f.size());
    std::vector<char> buf(1 << 16);
    std::uint64_t word = 0;
    std::size_t filled = 0;
    while (const std::size_t n = f.read(buf.data(), buf.size()))
      for (std::size_t i = 0; i < n; ++i) {  // eight bytes a word
        word = (word << 8) | static_cast<unsigned char>(buf[i]);
        if (++filled == 8) {
          fp.add_u64(word);
          word = 0;
          filled = 0;
        }
      }
    fp.add_u64(word);
    fp.add_u64(filled);
    digest = fp.hex();
  } catch (const InputError&) {
    return "";
  }
  std::lock_guard<std::mutex> lock(mu);
  cache[path] = {version, digest};
  return digest;
}

OutputDir::OutputDir(std::string path, const std::string& option) : path_(std::move(path)) {
  // `why` says what is wrong with `at`, the path itself or one of its parents.
  auto refuse = [&](const std::string& at, const std::string& why) {
    // Undo what was created before the failure.
    for (auto it = created_.rbegin(); it != created_.rend(); ++it) ::rmdir(it->c_str());
    created_.clear();
    const std::string what = at == path_ ? why : fmt::format("\"{}\" {}", at, why);
    throw InputError(input_message(option, 0, "", "a directory fedrl can write",
                                   fmt::format("\"{}\" ({})", path_, what)));
  };
  if (path_.empty()) refuse(path_, "an empty path");
  // Each prefix ending before a '/' (and the whole path), outermost first.
  std::vector<std::string> prefixes;
  for (std::size_t i = 1; i < path_.size(); ++i)
    if (path_[i] == '/' && path_[i - 1] != '/') prefixes.push_back(path_.substr(0, i));
  prefixes.push_back(path_);
  for (const std::string& p : prefixes) {
    struct stat st {};
    if (::stat(p.c_str(), &st) == 0) {
      if (!S_ISDIR(st.st_mode)) {
        const std::string kind = S_ISREG(st.st_mode) ? "a file" : file_kind(st.st_mode);
        refuse(p, p == path_ ? kind : "is " + kind);
      }
      continue;
    }
    if (errno != ENOENT) refuse(p, std::strerror(errno));
    if (::mkdir(p.c_str(), 0777) == 0) {
      created_.push_back(p);
      continue;
    }
    // Another process (a shard on another machine) may have created it since the stat.
    const int err = errno;
    if (err == EEXIST && ::stat(p.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) continue;
    refuse(p, fmt::format("cannot be created: {}", std::strerror(err)));
  }
  // Permissions do not tell (root ignores them; a file system may be read-only): write a file.
  const std::string probe = fmt::format("{}/.fedrl-probe-{}", path_, ::getpid());
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0) refuse(path_, fmt::format("no file can be created in it: {}", std::strerror(errno)));
  ::close(fd);
  ::unlink(probe.c_str());
}

OutputDir::~OutputDir() {
  if (keep_) return;
  for (auto it = created_.rbegin(); it != created_.rend(); ++it) ::rmdir(it->c_str());
}

void write_file_atomic(const std::string& path, const std::string& content) {
  // A name no other writer uses (host, process, call), so that processes on several machines
  // writing into one folder on a network file system never share a temporary file; rename within
  // a folder is atomic there too. close() is checked: NFS reports write errors at close.
  static std::atomic<unsigned long> calls{0};
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0) host[0] = '\0';
  const std::string tmp =
      fmt::format("{}.tmp-{}-{}-{}", path, host, static_cast<long>(getpid()), calls++);
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw std::runtime_error(path + ": cannot write");
    f << content;
    f.close();
    if (!f) {
      std::remove(tmp.c_str());
      throw std::runtime_error(path + ": write failed");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::remove(tmp.c_str());
    throw std::runtime_error(path + ": cannot rename into place: " + ec.message());
  }
}

}  // namespace fedrl
