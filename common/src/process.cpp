#include "hil/common/process.hpp"

#include <execinfo.h>
#include <unistd.h>

#include <mutex>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

namespace hil::common {

void add_common_options(CLI::App& app, CommonOptions& options, unsigned groups) {
  if ((groups & kDdsOptions) != 0u) {
    // 232 is the largest domain id whose RTPS port numbers stay below 65535 with the default
    // mapping.
    add_checked_option(app, "--domain", options.domain_id, "DDS domain id", CLI::Range(0, 232));
    add_checked_option(app, "--transport", options.transport,
                       "transport profile: loopback (shared memory + UDP on 127.0.0.1), lan, "
                       "discovery-server",
                       CLI::IsMember({"loopback", "lan", "discovery-server"}));
    app.add_option("--interface", options.interface_address,
                   "lan profile: IPv4 address of the interface to use");
    app.add_option("--discovery-server", options.discovery_server,
                   "discovery-server profile: server address host:port")
        ->capture_default_str();
  }
  if ((groups & kLogOptions) != 0u) {
    add_checked_option(
        app, "--log-level", options.log_level, "log level",
        CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}));
    app.add_option("--log-file", options.log_file, "also write the log to this file");
  }
  if ((groups & kScenarioOption) != 0u) {
    app.add_option("--scenario", options.scenario, "scenario file (TOML)")
        ->check(CLI::ExistingFile);
  }
}

int parse_command_line(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitUsage;
  }
  return -1;
}

std::shared_ptr<spdlog::logger> make_logger(const std::string& name, const std::string& level,
                                            const std::string& log_file) {
  if (auto existing = spdlog::get(name)) {
    return existing;
  }
  std::vector<spdlog::sink_ptr> sinks;
  sinks.push_back(std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
  if (!log_file.empty()) {
    sinks.push_back(std::make_shared<spdlog::sinks::basic_file_sink_mt>(log_file, true));
  }
  auto logger = std::make_shared<spdlog::logger>(name, sinks.begin(), sinks.end());
  logger->set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%-5l%$ [%n] %v");
  logger->set_level(spdlog::level::from_str(level));
  logger->flush_on(spdlog::level::warn);
  // The process's first logger is also spdlog's default (which registers it), for library code
  // such as the DDS endpoints; so is a logger made again under the default's name after it was
  // dropped (hil-run re-makes its own with a log file), since dropping the default leaves none.
  static std::mutex default_mutex;
  static bool default_set = false;
  {
    std::lock_guard<std::mutex> lock(default_mutex);
    if (!default_set || spdlog::default_logger() == nullptr) {
      spdlog::set_default_logger(logger);
      default_set = true;
    } else {
      spdlog::register_logger(logger);
    }
  }
  // Log files are read while a run goes on (tail -f, the tests): flush the rest every second.
  static const bool periodic_flush = [] {
    spdlog::flush_every(std::chrono::seconds(1));
    return true;
  }();
  (void)periodic_flush;
  return logger;
}

namespace {
std::atomic<int> g_shutdown_signal{-1};  // -1: not requested
extern "C" void on_shutdown_signal(int signal_number) {
  g_shutdown_signal.store(signal_number);
}
}  // namespace

namespace {
// A crash (abort, segfault) writes its backtrace to stderr before the default action (core, exit
// 128 + signal): a rare crash seen once in CI leaves something to read. Frames are printed as
// binary(+offset), for addr2line -e binary offset.
extern "C" void on_crash_signal(int signal_number) {
  static const char header[] = "\n*** fatal signal: backtrace ***\n";
  (void)!::write(STDERR_FILENO, header, sizeof header - 1);
  void* frames[64];
  const int count = ::backtrace(frames, 64);
  ::backtrace_symbols_fd(frames, count, STDERR_FILENO);
  ::signal(signal_number, SIG_DFL);
  ::raise(signal_number);
}
}  // namespace

void Shutdown::install() {
  struct sigaction action {};
  action.sa_handler = on_shutdown_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  void* warm_up[1];
  ::backtrace(warm_up, 1);  // loads libgcc now: backtrace() must not allocate inside the handler
  struct sigaction crash {};
  crash.sa_handler = on_crash_signal;
  sigemptyset(&crash.sa_mask);
  crash.sa_flags = SA_RESETHAND;
  for (const int signal_number : {SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL}) {
    sigaction(signal_number, &crash, nullptr);
  }
}

bool Shutdown::requested() {
  return g_shutdown_signal.load() >= 0;
}

int Shutdown::signal_number() {
  const int value = g_shutdown_signal.load();
  return value < 0 ? 0 : value;
}

void Shutdown::request(int signal_number) {
  g_shutdown_signal.store(signal_number);
}

bool Shutdown::wait_for(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!requested() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return requested();
}

void exit_if_teardown_hangs(int exit_code, std::chrono::milliseconds limit) {
  std::thread([exit_code, limit] {
    std::this_thread::sleep_for(limit);
    std::fprintf(stderr, "teardown took longer than %lld ms: exiting with status %d\n",
                 static_cast<long long>(limit.count()), exit_code);
    std::_Exit(exit_code);
  }).detach();
}

void exit_skipping_teardown(int exit_code) {
  spdlog::apply_all([](const std::shared_ptr<spdlog::logger>& logger) { logger->flush(); });
  std::fflush(nullptr);
  std::_Exit(exit_code);
}

long peak_rss_kb() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::strtol(line.c_str() + 6, nullptr, 10);
  }
  return 0;
}

std::int64_t monotonic_ns() {
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  return static_cast<std::int64_t>(now.tv_sec) * 1000000000LL + now.tv_nsec;
}

std::string executable_path() {
  char buffer[4096];
  const ssize_t size = ::readlink("/proc/self/exe", buffer, sizeof buffer - 1);
  return size > 0 ? std::string(buffer, static_cast<std::size_t>(size)) : std::string();
}

std::string executable_dir() {
  const std::string path = executable_path();
  const auto slash = path.rfind('/');
  return slash == std::string::npos ? "." : path.substr(0, slash);
}

std::string shell_quote(const std::string& arg) {
  if (!arg.empty() && arg.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                            "0123456789-_./:=,+@") == std::string::npos) {
    return arg;
  }
  std::string quoted = "'";
  for (const char c : arg) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

std::string join_command(const std::vector<std::string>& argv) {
  std::string line;
  for (const auto& arg : argv) line += (line.empty() ? "" : " ") + shell_quote(arg);
  return line;
}

}  // namespace hil::common
