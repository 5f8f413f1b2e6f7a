// A child process running this same executable with other arguments (hil-latency's pong,
// hil-bench-chain's relays): started with posix_spawn of /proc/self/exe, stopped and reaped on
// every way out. No DDS.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <string>
#include <vector>

namespace hil::common {

class SelfChild {
 public:
  // `args[0]` is the name the child sees as argv[0]. The destructor stops the child with
  // `destructor_grace` (stop()).
  explicit SelfChild(const std::vector<std::string>& args,
                     std::chrono::milliseconds destructor_grace = std::chrono::milliseconds(3000));
  ~SelfChild();
  SelfChild(const SelfChild&) = delete;
  SelfChild& operator=(const SelfChild&) = delete;

  bool started() const { return pid_ > 0; }
  // Reaps the child if it has exited (its status then comes from stop()).
  bool running();
  // Waits `grace` for a clean exit, then SIGTERM (it deletes its participant), then SIGKILL, 3 s
  // each. Returns its exit status (128 + signal if killed; -1 if never started).
  int stop(std::chrono::milliseconds grace);

 private:
  bool wait_exit(std::chrono::milliseconds limit);

  pid_t pid_ = -1;
  int exit_status_ = -1;
  const std::chrono::milliseconds destructor_grace_;
};

}  // namespace hil::common
