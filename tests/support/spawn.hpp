#pragma once
// Tests that run whole processes (training killed and resumed, c10d ranks): start a
// binary with extra environment, its stdout and stderr in files, and wait for it.

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace covernet::testing {

// Starts `exe` with `args` and the extra environment `env`; stdout to <stem>.out, stderr
// to <stem>.err. WORLD_SIZE is unset unless `env` sets it (a test's own environment must
// not make a child a c10d rank).
inline pid_t spawn_process(const std::string& exe, const std::vector<std::string>& args,
                           const std::map<std::string, std::string>& env, const std::filesystem::path& stem) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    for (const auto& [k, v] : env) ::setenv(k.c_str(), v.c_str(), 1);
    if (env.find("WORLD_SIZE") == env.end()) ::unsetenv("WORLD_SIZE");
    const int out = ::open((stem.string() + ".out").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err = ::open((stem.string() + ".err").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(out, 1);
    ::dup2(err, 2);
    std::string path = exe;
    std::vector<std::string> copy = args;
    std::vector<char*> argv{path.data()};
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(path.c_str(), argv.data());
    ::_exit(127);
  }
  return pid;
}

// The exit code, or -signal when the process was killed.
inline int wait_for_exit(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return WIFSIGNALED(status) ? -WTERMSIG(status) : -1000;
}

}  // namespace covernet::testing
