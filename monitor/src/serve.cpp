// hil-monitor serve (issue 6, docs/monitor-dashboard.md): a live dashboard of the loop in a
// browser. One read-only DDS participant (the LoopTap: best effort, no data-sharing, never in the
// barrier) feeds a bounded, decimated history; a small HTTP server on a local address serves the
// page (compiled into the binary) and two JSON endpoints the page polls:
//   GET /                      the page
//   GET /api/status            run, rate, participants, overruns, live metrics
//   GET /api/series?since=N&epoch=E   the history's points newer than N, columnar
// Every request only reads; nothing a browser does reaches the loop.
#include <arpa/inet.h>
#include <ifaddrs.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include <spdlog/fmt/fmt.h>
#include <nlohmann/json.hpp>

#include "hil/common/dds/participant.hpp"
#include "hil/common/dds/transport.hpp"
#include "hil/framework/node.hpp"
#include "hil/monitor/commands.hpp"
#include "hil/monitor/format.hpp"
#include "hil/monitor/loop_metrics.hpp"
#include "hil/monitor/loop_tap.hpp"
#include "hil/monitor/observer.hpp"
#include "hil/monitor/serve.hpp"

// Last: httplib.h includes <resolv.h>, whose macro `_res` breaks Eigen's headers (a parameter of
// that name) if they come after it.
#include <httplib.h>

namespace hil::monitor {
namespace {

using namespace hil::common;
namespace hdds = hil::common::dds;
using Clock = std::chrono::steady_clock;
using json = nlohmann::json;

struct ServeOptions {
  int port = 8765;
  std::string bind = "127.0.0.1";
  double history_s = 60.0;
  double rate_hz = 50.0;
  double duration_s = 0.0;
  double metrics_window_s = 2.0;
};

// --- The bind address ------------------------------------------------------------------------

struct BindAddress {
  int family = AF_INET;
  std::string text;  // numeric, as given to the server
  bool loopback = false;
};

// The dashboard serves only on an address of this machine: loopback by default, or one address
// of one of its interfaces when asked. Not the wildcard (it would serve on every interface,
// including ones added later), not an address of another machine (bind would fail with a less
// clear message). Returns the reason for a refusal, or "".
std::string check_bind_address(const std::string& given, BindAddress& out) {
  out.text = given == "localhost" ? "127.0.0.1" : given;
  in_addr v4{};
  in6_addr v6{};
  if (inet_pton(AF_INET, out.text.c_str(), &v4) == 1) {
    out.family = AF_INET;
    if (v4.s_addr == htonl(INADDR_ANY)) {
      return "0.0.0.0 would serve on every interface; give one address of this machine";
    }
    out.loopback = (ntohl(v4.s_addr) >> 24) == 127;
  } else if (inet_pton(AF_INET6, out.text.c_str(), &v6) == 1) {
    out.family = AF_INET6;
    if (IN6_IS_ADDR_UNSPECIFIED(&v6)) {
      return ":: would serve on every interface; give one address of this machine";
    }
    out.loopback = IN6_IS_ADDR_LOOPBACK(&v6);
  } else {
    return "'" + given + "' is not a numeric IPv4 or IPv6 address (nor localhost)";
  }
  if (out.loopback) return "";
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0)
    return std::string("cannot list this machine's addresses: ") + std::strerror(errno);
  bool found = false;
  for (const ifaddrs* a = list; a != nullptr && !found; a = a->ifa_next) {
    if (a->ifa_addr == nullptr || a->ifa_addr->sa_family != out.family) continue;
    if (out.family == AF_INET) {
      in_addr addr{};
      std::memcpy(&addr, &reinterpret_cast<const sockaddr_in*>(a->ifa_addr)->sin_addr, sizeof addr);
      found = addr.s_addr == v4.s_addr;
    } else {
      in6_addr addr{};
      std::memcpy(&addr, &reinterpret_cast<const sockaddr_in6*>(a->ifa_addr)->sin6_addr,
                  sizeof addr);
      found = std::memcmp(&addr, &v6, sizeof addr) == 0;
    }
  }
  freeifaddrs(list);
  return found ? ""
               : given + " is not an address of this machine (loopback or one of its interfaces)";
}

// Whether the port can be bound, with the system's reason if not. httplib's bind_to_port only says
// false; this asks the kernel the same question (same SO_REUSEADDR as httplib) to name the cause.
std::string probe_port(const BindAddress& address, int port) {
  const int fd = socket(address.family, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return std::string("socket: ") + std::strerror(errno);
  const int yes = 1;
  setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  int rc = 0;
  if (address.family == AF_INET) {
    sockaddr_in sa{};
    sa.sin_family = AF_INET;
    sa.sin_port = htons(static_cast<std::uint16_t>(port));
    inet_pton(AF_INET, address.text.c_str(), &sa.sin_addr);
    rc = bind(fd, reinterpret_cast<const sockaddr*>(&sa), sizeof sa);
  } else {
    sockaddr_in6 sa{};
    sa.sin6_family = AF_INET6;
    sa.sin6_port = htons(static_cast<std::uint16_t>(port));
    inet_pton(AF_INET6, address.text.c_str(), &sa.sin6_addr);
    rc = bind(fd, reinterpret_cast<const sockaddr*>(&sa), sizeof sa);
  }
  const int error = errno;
  close(fd);
  if (rc == 0) return "";
  if (error == EADDRINUSE) return "port " + std::to_string(port) + " is in use";
  if (error == EACCES) return "port " + std::to_string(port) + " needs privileges";
  return std::strerror(error);
}

std::string url_host(const BindAddress& address) {
  return address.family == AF_INET6 ? "[" + address.text + "]" : address.text;
}

// --- The dashboard's state -----------------------------------------------------------------------

// What the page shows: the history (fed by the tap's listener thread, one call per joined step),
// the live metrics over every step (not only the kept points), and what the poll (main thread,
// every 100 ms) reads from the tap: participants, run configuration, rate. One mutex; every
// piece of work under it is short (a deque push, or copying out for a JSON answer).
class Dashboard {
 public:
  explicit Dashboard(const ServeOptions& options)
      : options_(options),
        history_(options.history_s, options.rate_hz),
        metrics_(metrics_options(options)),
        start_(Clock::now()) {}

  void on_step(const LoopSample& sample) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (history_.add(sample) == serve::SeriesHistory::Added::kNewRun) {
      metrics_.reset();
      reset_by_steps_ = true;  // the new run's configuration, when it comes, must not reset again
    }
    metrics_.add(sample);
    latest_ = sample;
  }

  // Reads the tap's view. Everything is read from the tap before taking mutex_: the tap calls
  // on_step with its own lock held, so holding mutex_ while asking the tap deadlocks (seen).
  void poll(const LoopTap& tap) {
    const auto config = tap.run_config();
    const auto peers = tap.participants();
    const std::uint64_t joined = tap.steps_joined(), dropped = tap.steps_dropped();
    const auto now = Clock::now();
    std::lock_guard<std::mutex> lock(mutex_);
    if (config && (!config_ || config->run_id() != config_->run_id())) {
      // A new run on the domain. The history is cleared unless its first steps already did it.
      if (config_ && !reset_by_steps_) {
        history_.clear();
        metrics_.reset();
        latest_.reset();
      }
      reset_by_steps_ = false;
      rate_window_.clear();
      config_ = config;
    }
    for (const auto& [name, status] : peers) {
      auto& seen = seen_[name];
      if (!seen.any || status.heartbeat() != seen.heartbeat || status.state() != seen.state) {
        seen.any = true;
        seen.heartbeat = status.heartbeat();
        seen.state = status.state();
        seen.changed = now;
      }
    }
    peers_ = peers;
    joined_ = joined;
    dropped_ = dropped;
    // Steps per second of wall time over the last second, from the newest step known.
    const std::uint64_t step = newest_step();
    if (!rate_window_.empty() && step < rate_window_.back().second) rate_window_.clear();
    rate_window_.emplace_back(now, step);
    while (rate_window_.size() > 2 && now - rate_window_[1].first >= std::chrono::seconds(1)) {
      rate_window_.pop_front();
    }
  }

  std::string status_json() const {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto now = Clock::now();
    json j;
    j["server"] = {{"history_s", options_.history_s},
                   {"rate_hz", options_.rate_hz},
                   {"metrics_window_s", options_.metrics_window_s},
                   {"uptime_s", std::chrono::duration<double>(now - start_).count()}};
    double dt_s = 0;
    if (config_) {
      dt_s = static_cast<double>(config_->dt_ns()) * 1e-9;
      j["run"] = {{"run_id", fmt::format("{:016x}", config_->run_id())},
                  {"scenario", config_->scenario_name().to_string()},
                  {"dt_s", dt_s},
                  {"steps", config_->steps()},
                  {"duration_s", dt_s * static_cast<double>(config_->steps())},
                  {"mode", config_->mode() == hil::CLOCK_MODE_REALTIME ? "realtime" : "lockstep"},
                  {"pacing_rtf", config_->real_time_factor()}};
    } else {
      j["run"] = nullptr;
    }
    double steps_per_s = 0;
    if (rate_window_.size() >= 2) {
      const double span =
          std::chrono::duration<double>(rate_window_.back().first - rate_window_.front().first)
              .count();
      if (span > 0.2) {
        steps_per_s =
            static_cast<double>(rate_window_.back().second - rate_window_.front().second) / span;
      }
    }
    j["loop"] = {{"last_step", newest_step()}, {"t_s", latest_ ? latest_->t_s : 0.0},
                 {"steps_per_s", steps_per_s}, {"real_time_factor", steps_per_s * dt_s},
                 {"steps_joined", joined_},    {"steps_dropped", dropped_},
                 {"points", history_.size()},  {"epoch", history_.epoch()}};
    json participants = json::array();
    std::uint64_t clock_overruns = 0;
    for (const auto& [name, s] : peers_) {
      double age = 0;
      if (const auto it = seen_.find(name); it != seen_.end()) {
        age = std::chrono::duration<double>(now - it->second.changed).count();
      }
      if (name == names::kClock) clock_overruns = s.overruns();
      participants.push_back({{"name", name},
                              {"host", s.host().to_string()},
                              {"pid", s.pid()},
                              {"state", lifecycle_state_name(s.state())},
                              {"mode", mode_name(s.mode())},
                              {"run_id", fmt::format("{:016x}", s.run_id())},
                              {"last_step", s.last_step()},
                              {"overruns", s.overruns()},
                              {"rejected_samples", s.rejected_samples()},
                              {"message", s.message().to_string()},
                              {"silent_s", age}});
    }
    j["participants"] = participants;
    j["clock_overruns"] = clock_overruns;
    // The metrics' own JSON (loop_metrics.hpp), as it is; null if it is not valid JSON.
    j["metrics"] = json::parse(to_json_text(metrics_.snapshot()), nullptr, false);
    if (j["metrics"].is_discarded()) j["metrics"] = nullptr;
    return j.dump();
  }

  std::string series_json(std::uint64_t since, std::uint64_t epoch) const {
    std::lock_guard<std::mutex> lock(mutex_);
    return history_.json_since(since, epoch);
  }

 private:
  static LoopMetricsOptions metrics_options(const ServeOptions& options) {
    LoopMetricsOptions m;
    m.window_s = options.metrics_window_s;
    return m;
  }
  // The newest step: the tap's, or (before any joined step) the participants' own count.
  std::uint64_t newest_step() const {
    if (latest_) return latest_->step;
    std::uint64_t step = 0;
    for (const auto& [name, s] : peers_) step = std::max<std::uint64_t>(step, s.last_step());
    return step;
  }

  struct Seen {
    bool any = false;
    std::uint64_t heartbeat = 0;
    hil::LifecycleState state = hil::STATE_STARTING;
    Clock::time_point changed;
  };
  const ServeOptions options_;
  mutable std::mutex mutex_;
  serve::SeriesHistory history_;
  LoopMetrics metrics_;
  std::optional<LoopSample> latest_;
  bool reset_by_steps_ = false;
  std::optional<hil::RunConfig> config_;
  std::map<std::string, hil::ParticipantStatus> peers_;
  std::map<std::string, Seen> seen_;
  std::deque<std::pair<Clock::time_point, std::uint64_t>> rate_window_;
  std::uint64_t joined_ = 0, dropped_ = 0;
  const Clock::time_point start_;
};

std::uint64_t query_u64(const httplib::Request& request, const char* key) {
  if (!request.has_param(key)) return 0;
  try {
    return std::stoull(request.get_param_value(key));
  } catch (const std::exception&) {
    return 0;  // a bad number is a client that knows nothing yet: it gets everything
  }
}

int run_serve(const NodeOptions& node_options, const ServeOptions& options) {
  BindAddress address;
  if (const std::string why = check_bind_address(options.bind, address); !why.empty()) {
    std::fprintf(stderr, "hil-monitor serve: refused --bind %s: %s\n", options.bind.c_str(),
                 why.c_str());
    return kExitUsage;
  }
  if (options.port != 0) {
    if (const std::string why = probe_port(address, options.port); !why.empty()) {
      std::fprintf(stderr, "hil-monitor serve: cannot listen on %s:%d: %s\n",
                   url_host(address).c_str(), options.port, why.c_str());
      return kExitFailure;
    }
  }
  Dashboard dashboard(options);
  httplib::Server server;
  // A few threads are plenty for a page or two polling 4 times a second (httplib's default is at
  // least 8); keep-alive connections of an idle tab are let go after 2 s so they do not hold them.
  server.new_task_queue = [] { return new httplib::ThreadPool(4); };
  server.set_keep_alive_timeout(2);
  server.set_payload_max_length(64 * 1024);
  server.Get("/api/status", [&](const httplib::Request&, httplib::Response& response) {
    response.set_header("Cache-Control", "no-store");
    response.set_content(dashboard.status_json(), "application/json");
  });
  server.Get("/api/series", [&](const httplib::Request& request, httplib::Response& response) {
    response.set_header("Cache-Control", "no-store");
    response.set_content(
        dashboard.series_json(query_u64(request, "since"), query_u64(request, "epoch")),
        "application/json");
  });
  server.Get(R"(/.*)", [](const httplib::Request& request, httplib::Response& response) {
    const serve::Asset* asset = serve::find_asset(request.path);
    if (asset == nullptr) {
      response.status = 404;
      response.set_content("not found\n", "text/plain");
      return;
    }
    response.set_content(reinterpret_cast<const char*>(asset->data), asset->size,
                         asset->content_type);
  });

  int port = options.port;
  if (port == 0) {
    port = server.bind_to_any_port(address.text);
  } else if (!server.bind_to_port(address.text, port)) {
    port = -1;
  }
  if (port <= 0) {
    std::fprintf(stderr, "hil-monitor serve: cannot listen on %s:%d\n", url_host(address).c_str(),
                 options.port);
    return kExitFailure;
  }

  auto participant = make_observer_participant(node_options);
  auto tap = std::make_unique<LoopTap>(*participant,
                                       [&dashboard](const LoopSample& s) { dashboard.on_step(s); });
  std::thread http([&server] { server.listen_after_bind(); });
  // The one line on stdout: scripts and tests read the port from it.
  std::printf("hil-monitor serve: http://%s:%d/\n", url_host(address).c_str(), port);
  std::fflush(stdout);
  std::fprintf(
      stderr, "hil-monitor serve: domain %d, history %g s at %g points/s, metrics over %g s%s\n",
      node_options.common.domain_id, options.history_s, options.rate_hz, options.metrics_window_s,
      address.loopback ? "" : " (not loopback: reachable from that interface's network)");

  const auto start = Clock::now();
  while (!Shutdown::wait_for(std::chrono::milliseconds(100))) {
    dashboard.poll(*tap);
    if (options.duration_s > 0 &&
        Clock::now() - start >= std::chrono::duration<double>(options.duration_s)) {
      break;
    }
  }
  const int status = Shutdown::requested() ? kExitInterrupted : kExitOk;
  std::fprintf(stderr, "hil-monitor serve: stopping (%s)\n",
               Shutdown::requested() ? "signal" : "--duration-s reached");
  exit_if_teardown_hangs(status);
  server.stop();
  http.join();
  tap.reset();
  participant.reset();
  return status;
}

}  // namespace

Command add_serve_command(CLI::App& app, const common::NodeOptions& node_options) {
  auto options = std::make_shared<ServeOptions>();
  Command command;
  auto* serve = app.add_subcommand(
      "serve",
      "live dashboard in a browser: plots, participants, metrics (docs/monitor-dashboard.md)");
  add_bounded_option(serve, "--port", options->port,
                     "TCP port (0: any free port, printed on stdout)", 0, 65535);
  serve
      ->add_option("--bind", options->bind,
                   "local address to serve on (loopback by default; not the wildcard)")
      ->capture_default_str();
  add_bounded_option(serve, "--history-s", options->history_s,
                     "seconds of loop time kept and plotted", 1.0, 3600.0);
  add_bounded_option(serve, "--rate-hz", options->rate_hz, "points kept per second of loop time",
                     1.0, 1000.0);
  add_bounded_option(serve, "--metrics-window-s", options->metrics_window_s,
                     "window of the live metrics (seconds of loop time)", 0.1, 3600.0);
  add_bounded_option(serve, "--duration-s", options->duration_s,
                     "stop after this long (0 = until ^C)", 0.0, 1e6, ShowDefault::kNo);
  command.subcommand = serve;
  command.run = [&node_options, options] { return run_serve(node_options, *options); };
  return command;
}

}  // namespace hil::monitor
