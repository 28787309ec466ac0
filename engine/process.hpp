// The running program and the programs it starts: where this executable lives, and running a
// program (typically this executable again) as a worker process that gets `input` on its
// standard input and whose standard output is collected. Knows nothing of what they run.
#pragma once

#include <string>
#include <vector>

namespace fedrl {

// Absolute path of the running executable (/proc/self/exe), "" if unknown; or the fedrl program a
// host that embeds fedrl (the Python module, whose process is python) named with
// set_executable_path: the program its worker processes run and its helpers are found beside.
std::string executable_path();
void set_executable_path(std::string path);
// Its directory, "" if unknown.
std::string executable_dir();
// Where a helper installed with this program (the SimGrid module, fedrl-mimalloc) is looked for,
// in order: next to this executable, in ../lib/fedrl from its directory (where `cmake --install`
// puts fedrl's helpers), then in the lib/fedrl of the install prefix this build was made for.
std::vector<std::string> helper_candidates(const std::string& name);
// The first of helper_candidates(name) that is an executable file, "" if none is.
std::string sibling_program(const std::string& name);
// The allocator serving this process's malloc: "mimalloc" when it is linked in, else "glibc".
std::string allocator_name();
// Replaces this process with the program argv[0] (a path) run with arguments argv (execv; the
// environment is kept). Returns only if that fails, with errno set.
void replace_process(const std::vector<std::string>& argv);

struct ProcessResult {
  int exit_code = -1;  // the exit status, or 128 + signal number if it was killed by one
  std::string out;     // what it wrote on standard output
};

// Starts argv[0] (a path) with arguments argv (posix_spawn: safe from a multi-threaded process),
// writes `input` to its standard input, collects its standard output and waits for it. Its
// standard error is ours. Throws std::runtime_error if it cannot be started. The child's
// environment names this process (FEDRL_PARENT_PID), for tie_to_parent.
ProcessResult run_process(const std::vector<std::string>& argv, const std::string& input);

// In a process started by run_process: dies (SIGKILL) when the thread that started it ends, so
// that a parent killed with kill -9 leaves no worker running (Linux's PR_SET_PDEATHSIG); if the
// parent is already gone when this is called (it died between the spawn and now), exits at once.
// Does nothing in a process not started by run_process.
void tie_to_parent();

}  // namespace fedrl
