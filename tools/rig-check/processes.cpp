// hil-rig-check's view of processes and of the host: the participant's command line for the run,
// an executable looked up in PATH, a process's parent and whether it is alive, the host's name, a
// sleep to an absolute deadline, and the actuator held with SIGSTOP (item 8).
#include <signal.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "check_parts.hpp"

namespace hil::rig_check {

namespace fs = std::filesystem;

namespace {

void replace_all(std::string& text, const std::string& what, const std::string& with) {
  for (std::size_t at = text.find(what); at != std::string::npos;
       at = text.find(what, at + with.size())) {
    text.replace(at, what.size(), with);
  }
}

}  // namespace

std::vector<std::string> participant_command(std::vector<std::string> argv, int domain,
                                             const std::string& scenario, std::string& note) {
  const std::string d = std::to_string(domain);
  bool placeholder = false;
  for (auto& arg : argv) {
    if (arg.find("{domain}") != std::string::npos) placeholder = true;
    replace_all(arg, "{domain}", d);
    replace_all(arg, "{scenario}", scenario);
  }
  if (placeholder) return argv;
  for (std::size_t i = 1; i < argv.size(); ++i) {
    if (argv[i] == "--domain" && i + 1 < argv.size()) {
      if (argv[i + 1] != d) note = "its --domain " + argv[i + 1] + " replaced by " + d;
      argv[i + 1] = d;
      return argv;
    }
    if (argv[i].rfind("--domain=", 0) == 0) {
      note = "its " + argv[i] + " replaced by --domain=" + d;
      argv[i] = "--domain=" + d;
      return argv;
    }
  }
  argv.insert(argv.end(), {"--domain", d});
  return argv;
}

std::string resolve_executable(const std::string& name) {
  if (name.find('/') != std::string::npos) {
    return ::access(name.c_str(), X_OK) == 0 ? fs::absolute(name).string() : "";
  }
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path != nullptr ? path : "");
  for (std::string dir; std::getline(dirs, dir, ':');) {
    const std::string candidate = (dir.empty() ? "." : dir) + "/" + name;
    struct stat info {};
    if (::stat(candidate.c_str(), &info) == 0 && S_ISREG(info.st_mode) &&
        ::access(candidate.c_str(), X_OK) == 0) {
      return candidate;
    }
  }
  return "";
}

long parent_of(long pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string text;
  std::getline(stat, text);
  const auto close = text.rfind(')');  // the command name may hold spaces
  if (close == std::string::npos) return -1;
  std::istringstream rest(text.substr(close + 1));
  std::string state;
  long ppid = -1;
  rest >> state >> ppid;
  return ppid;
}

bool alive(long pid) {
  if (pid <= 0 || (::kill(static_cast<pid_t>(pid), 0) != 0 && errno != EPERM)) return false;
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string text;
  std::getline(stat, text);
  const auto close = text.rfind(')');
  return close == std::string::npos || close + 2 >= text.size() || text[close + 2] != 'Z';
}

std::string local_host() {
  char host[256] = {};
  ::gethostname(host, sizeof host - 1);
  return host;
}

void sleep_until(std::int64_t deadline_ns) {
  const timespec ts{static_cast<time_t>(deadline_ns / kSecond),
                    static_cast<long>(deadline_ns % kSecond)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

FrozenProcess::~FrozenProcess() {
  release();
}

void FrozenProcess::stop(long pid) {
  pid_ = pid;
  ::kill(static_cast<pid_t>(pid_), SIGSTOP);
}

void FrozenProcess::release() {
  if (pid_ > 0) ::kill(static_cast<pid_t>(pid_), SIGCONT);
  pid_ = 0;
}

}  // namespace hil::rig_check
