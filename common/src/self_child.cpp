#include "hil/common/self_child.hpp"

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <thread>

extern char** environ;

namespace hil::common {

SelfChild::SelfChild(const std::vector<std::string>& args,
                     std::chrono::milliseconds destructor_grace)
    : destructor_grace_(destructor_grace) {
  std::vector<char*> argv;
  argv.reserve(args.size() + 1);
  for (const auto& arg : args) {
    argv.push_back(const_cast<char*>(arg.c_str()));  // posix_spawn's signature
  }
  argv.push_back(nullptr);
  if (posix_spawn(&pid_, "/proc/self/exe", nullptr, nullptr, argv.data(), environ) != 0) {
    pid_ = -1;
  }
}

SelfChild::~SelfChild() {
  stop(destructor_grace_);
}

bool SelfChild::running() {
  if (pid_ <= 0) return false;
  int status = 0;
  if (waitpid(pid_, &status, WNOHANG) == pid_) {
    exit_status_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    pid_ = -1;
    return false;
  }
  return true;
}

bool SelfChild::wait_exit(std::chrono::milliseconds limit) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while (running() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return !running();
}

int SelfChild::stop(std::chrono::milliseconds grace) {
  if (pid_ <= 0) return exit_status_;
  if (wait_exit(grace)) return exit_status_;
  kill(pid_, SIGTERM);
  if (wait_exit(std::chrono::milliseconds(3000))) return exit_status_;
  kill(pid_, SIGKILL);
  wait_exit(std::chrono::milliseconds(3000));
  return exit_status_;
}

}  // namespace hil::common
