#include "engine/process.hpp"

#include <fcntl.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <spawn.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

#ifndef FEDRL_HELPER_INSTALL_DIR
#define FEDRL_HELPER_INSTALL_DIR "/usr/local/lib/fedrl"
#endif

extern char** environ;
// Defined only when mimalloc is linked in.
extern "C" int mi_version(void) __attribute__((weak));

namespace fedrl {

namespace {
std::string& program_override() {
  static std::string path;
  return path;
}
}  // namespace

void set_executable_path(std::string path) { program_override() = std::move(path); }

std::string executable_path() {
  if (!program_override().empty()) return program_override();
  char buf[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return "";
  return std::string(buf, static_cast<std::size_t>(n));
}

std::string executable_dir() {
  const std::string p = executable_path();
  const auto slash = p.find_last_of('/');
  return slash == std::string::npos ? "" : p.substr(0, slash);
}

std::vector<std::string> helper_candidates(const std::string& name) {
  std::vector<std::string> c;
  const std::string dir = executable_dir();
  if (!dir.empty()) {
    c.push_back(dir + "/" + name);
    c.push_back(dir + "/../lib/fedrl/" + name);
  }
  const std::string installed = std::string(FEDRL_HELPER_INSTALL_DIR) + "/" + name;
  if (c.empty() || installed != c.back()) c.push_back(installed);
  return c;
}

std::string sibling_program(const std::string& name) {
  for (const std::string& p : helper_candidates(name))
    if (access(p.c_str(), X_OK) == 0) return p;
  return "";
}

std::string allocator_name() { return mi_version != nullptr ? "mimalloc" : "glibc"; }

void replace_process(const std::vector<std::string>& argv) {
  if (argv.empty()) return;
  std::vector<char*> a;
  for (const std::string& x : argv) a.push_back(const_cast<char*>(x.c_str()));
  a.push_back(nullptr);
  execv(a[0], a.data());
}

namespace {
// write() that reports EPIPE instead of raising SIGPIPE (a worker that exits early must not kill
// us): SIGPIPE is blocked in this thread for the call and a pending one is consumed.
ssize_t write_no_sigpipe(int fd, const char* data, std::size_t n) {
  sigset_t pipe_set, old;
  sigemptyset(&pipe_set);
  sigaddset(&pipe_set, SIGPIPE);
  pthread_sigmask(SIG_BLOCK, &pipe_set, &old);
  const ssize_t w = write(fd, data, n);
  const int err = errno;
  if (w < 0 && err == EPIPE) {
    const timespec zero{0, 0};
    while (sigtimedwait(&pipe_set, nullptr, &zero) > 0) {
    }
  }
  pthread_sigmask(SIG_SETMASK, &old, nullptr);
  errno = err;
  return w;
}
}  // namespace

ProcessResult run_process(const std::vector<std::string>& argv, const std::string& input) {
  if (argv.empty()) throw std::runtime_error("run_process: no program");
  int in[2], out[2];
  if (pipe2(in, O_CLOEXEC) != 0) throw std::runtime_error("pipe failed");
  if (pipe2(out, O_CLOEXEC) != 0) {
    close(in[0]);
    close(in[1]);
    throw std::runtime_error("pipe failed");
  }
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, in[0], 0);
  posix_spawn_file_actions_adddup2(&fa, out[1], 1);
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  // Its environment: ours, and our process id (tie_to_parent checks that it is still its parent).
  const std::string parent = "FEDRL_PARENT_PID=" + std::to_string(::getpid());
  std::vector<char*> env;
  for (char** e = environ; *e != nullptr; ++e)
    if (std::strncmp(*e, "FEDRL_PARENT_PID=", 17) != 0) env.push_back(*e);
  env.push_back(const_cast<char*>(parent.c_str()));
  env.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, argv[0].c_str(), &fa, nullptr, args.data(), env.data());
  posix_spawn_file_actions_destroy(&fa);
  close(in[0]);
  close(out[1]);
  if (rc != 0) {
    close(in[1]);
    close(out[0]);
    throw std::runtime_error("cannot start " + argv[0] + ": " + std::strerror(rc));
  }
  // Feed its input and drain its output together, so that neither pipe can fill up and block.
  ProcessResult r;
  std::size_t written = 0;
  bool in_open = true;
  if (input.empty()) {
    close(in[1]);
    in_open = false;
  }
  char buf[65536];
  for (;;) {
    pollfd fds[2] = {{out[0], POLLIN, 0}, {in_open ? in[1] : -1, POLLOUT, 0}};
    if (poll(fds, 2, -1) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    if (in_open && (fds[1].revents & (POLLOUT | POLLERR | POLLHUP))) {
      const ssize_t w = write_no_sigpipe(in[1], input.data() + written, input.size() - written);
      if (w > 0) written += static_cast<std::size_t>(w);
      if (w < 0 && errno != EINTR && errno != EAGAIN) written = input.size();  // it went away
      if (written >= input.size()) {
        close(in[1]);
        in_open = false;
      }
    }
    if (fds[0].revents & (POLLIN | POLLERR | POLLHUP)) {
      const ssize_t n = read(out[0], buf, sizeof buf);
      if (n > 0) {
        r.out.append(buf, static_cast<std::size_t>(n));
      } else if (n == 0 || (errno != EINTR && errno != EAGAIN)) {
        break;
      }
    }
  }
  if (in_open) close(in[1]);
  close(out[0]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  r.exit_code =
      WIFEXITED(status) ? WEXITSTATUS(status) : (WIFSIGNALED(status) ? 128 + WTERMSIG(status) : -1);
  return r;
}

void tie_to_parent() {
  const char* parent = std::getenv("FEDRL_PARENT_PID");
  if (parent == nullptr || *parent == '\0') return;
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);
  // The parent may have died before the line above: then we have been re-parented already.
  if (std::to_string(::getppid()) != parent) ::_exit(137);
}

}  // namespace fedrl
