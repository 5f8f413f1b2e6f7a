#include "hil/launcher/progress.hpp"

#include <algorithm>
#include <cstdio>

#include "hil/common/lifecycle.hpp"

namespace hil::launcher {

std::string waiting_report(const std::map<std::string, recorder::PeerStatus>& peers,
                           const std::vector<std::string>& nodes,
                           const std::vector<std::string>& expect,
                           const std::set<std::string>& external, int domain) {
  std::vector<std::string> missing, waiting_only;
  std::vector<std::string> waited = nodes;
  waited.insert(waited.end(), expect.begin(), expect.end());
  for (const auto& name : waited) {
    const auto it = peers.find(name);
    const bool ext =
        external.count(name) != 0 || std::find(expect.begin(), expect.end(), name) != expect.end();
    if (it == peers.end()) {
      missing.push_back(name +
                        (ext ? " (external, not seen on domain " + std::to_string(domain) + ")"
                             : " (not seen yet)"));
    } else if (it->second.state == hil::STATE_STARTING &&
               it->second.message.rfind("waiting for ", 0) == 0) {
      waiting_only.push_back(name + " (" + it->second.message + ")");
    } else if (it->second.state != hil::STATE_READY && it->second.state != hil::STATE_RUNNING) {
      missing.push_back(name + " (" +
                        common::lifecycle_state_name(static_cast<long>(it->second.state)) +
                        (it->second.message.empty() ? "" : ": " + it->second.message) + ")");
    }
  }
  if (missing.empty() && waiting_only.empty()) return "";
  auto join_all = [](const std::vector<std::string>& items) {
    std::string text;
    for (const auto& item : items) text += (text.empty() ? "" : ", ") + item;
    return text;
  };
  return "waiting for " + (missing.empty() ? "their endpoints to match" : join_all(missing)) +
         (waiting_only.empty() ? "" : "; only waiting for their peers: ") + join_all(waiting_only);
}

std::string ProgressLine::update(std::uint64_t done, std::int64_t now_ns) {
  if (rate_ns_ != 0 && now_ns > rate_ns_) {
    const double instant =
        static_cast<double>(done - rate_steps_) / (static_cast<double>(now_ns - rate_ns_) * 1e-9);
    rate_ = rate_ == 0 ? instant : 0.5 * rate_ + 0.5 * instant;
  }
  rate_steps_ = done;
  rate_ns_ = now_ns;
  const double total_s = static_cast<double>(steps_) * dt_s_;
  const double eta = rate_ > 0 ? static_cast<double>(steps_ - done) / rate_ : 0;
  char line[256];
  std::snprintf(line, sizeof line, "  sim %.3f / %.3f s   %.0f steps/s   ETA %.1f s",
                static_cast<double>(done) * dt_s_, total_s, rate_, eta);
  return line;
}

}  // namespace hil::launcher
