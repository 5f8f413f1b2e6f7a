// A child process for integration tests: spawned with posix_spawn, stopped with a bounded wait
// (SIGTERM, then SIGKILL) and always reaped, also when a test fails half-way (no orphans).
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace hil::testing {

class ChildProcess {
 public:
  // Starts `args[0]` with `args`; stdout goes to `stdout_file` if not empty.
  explicit ChildProcess(const std::vector<std::string>& args, const std::string& stdout_file = "") {
    std::vector<char*> argv;
    for (const auto& arg : args) {
      argv.push_back(const_cast<char*>(arg.c_str()));  // posix_spawn's signature
    }
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    if (!stdout_file.empty()) {
      posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, stdout_file.c_str(),
                                       O_WRONLY | O_CREAT | O_TRUNC, 0644);
    }
    if (posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ) != 0) {
      pid_ = -1;
    }
    posix_spawn_file_actions_destroy(&actions);
  }
  ~ChildProcess() { stop(std::chrono::milliseconds(0)); }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  bool started() const { return pid_ > 0 || exit_status_ >= 0; }
  pid_t pid() const { return pid_; }

  bool running() {
    if (pid_ <= 0) return false;
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      exit_status_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      pid_ = -1;
      return false;
    }
    return true;
  }

  // Waits up to `timeout` for the child to exit; true if it did.
  bool wait_for_exit(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (running() && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return !running();
  }

  // Exit status (128 + signal if killed), -1 while running.
  int exit_status() {
    running();
    return exit_status_;
  }

  void signal(int signal_number) {
    if (running()) kill(pid_, signal_number);
  }

  // Grace period for a clean exit, then SIGTERM (3 s), then SIGKILL. Returns the exit status.
  int stop(std::chrono::milliseconds grace) {
    if (wait_for_exit(grace)) return exit_status_;
    signal(SIGTERM);
    if (wait_for_exit(std::chrono::milliseconds(3000))) return exit_status_;
    signal(SIGKILL);
    wait_for_exit(std::chrono::milliseconds(3000));
    return exit_status_;
  }

 private:
  pid_t pid_ = -1;
  int exit_status_ = -1;
};

}  // namespace hil::testing
