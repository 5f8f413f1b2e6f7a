#include "hil/common/trust.hpp"

#include "hil/common/enum_names.hpp"

#include <algorithm>
#include <cstdio>

namespace hil::common {

std::string to_string(const GuidPrefix& prefix) {
  std::string out;
  out.reserve(prefix.size() * 3);
  char byte[4];
  for (std::size_t i = 0; i < prefix.size(); ++i) {
    std::snprintf(byte, sizeof byte, i == 0 ? "%02x" : ".%02x", prefix[i]);
    out += byte;
  }
  return out;
}

std::string RoleClaim::describe() const {
  return "pid " + std::to_string(pid) + " on " + (host.empty() ? "?" : host) + ", participant " +
         to_string(prefix);
}

void RoleBook::watch(const std::string& role) {
  std::lock_guard<std::mutex> lock(mutex_);
  claims_.try_emplace(role);
}

void RoleBook::observe(const std::string& role, const GuidPrefix& prefix, std::int32_t pid,
                       const std::string& host, std::uint64_t run_id, bool ended,
                       std::int64_t now_ns) noexcept {
  try {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = claims_.find(role);
    if (it == claims_.end()) return;
    auto& claims = it->second;
    auto claim = std::find_if(claims.begin(), claims.end(),
                              [&](const RoleClaim& c) { return c.prefix == prefix; });
    if (claim == claims.end()) {
      if (claims.size() >= kMaxClaims) {
        claims.erase(std::min_element(
            claims.begin(), claims.end(),
            [](const RoleClaim& a, const RoleClaim& b) { return a.seen_ns < b.seen_ns; }));
      }
      claims.push_back(RoleClaim{prefix, pid, host, run_id, now_ns, ended});
      return;
    }
    claim->ended = ended;
    claim->pid = pid;
    claim->host = host;
    claim->run_id = run_id;
    claim->seen_ns = now_ns;
  } catch (...) {
    // Out of memory in a listener: the status is not recorded (the heartbeat repeats it).
  }
}

std::vector<RoleClaim> RoleBook::live_locked(const std::string& role, std::uint64_t run_id,
                                             std::int64_t now_ns) const {
  std::vector<RoleClaim> live;
  const auto it = claims_.find(role);
  if (it == claims_.end()) return live;
  for (const auto& claim : it->second) {
    if (claim.ended || now_ns - claim.seen_ns > lost_after_ns_) continue;
    if (run_id != 0 && claim.run_id != run_id && claim.run_id != 0) continue;
    live.push_back(claim);
  }
  return live;
}

std::optional<RoleClaim> RoleBook::holder(const std::string& role, std::uint64_t run_id,
                                          std::int64_t now_ns) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto live = live_locked(role, run_id, now_ns);
  if (live.size() != 1) return std::nullopt;
  return live.front();
}

std::string RoleBook::conflict(const std::string& role, std::uint64_t run_id,
                               std::int64_t now_ns) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto live = live_locked(role, run_id, now_ns);
  if (live.size() < 2) return "";
  std::string text = std::to_string(live.size()) + " participants claim the role " + role + ": ";
  for (std::size_t i = 0; i < live.size(); ++i) {
    if (i > 0) text += i + 1 == live.size() ? " and " : ", ";
    text += live[i].describe();
  }
  return text;
}

bool RoleBook::pin(const std::string& role, std::uint64_t run_id, std::int64_t now_ns) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (pinned_.count(role) != 0) return true;
  auto live = live_locked(role, run_id, now_ns);
  if (live.size() != 1) return false;
  pinned_.emplace(role, live.front());
  return true;
}

bool RoleBook::is_holder(const std::string& role, const GuidPrefix& prefix) const noexcept {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = pinned_.find(role);
  return it != pinned_.end() && it->second.prefix == prefix;
}

bool RoleBook::may_be(const std::string& role, const GuidPrefix& prefix) const noexcept {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = pinned_.find(role);
  return it == pinned_.end() || it->second.prefix == prefix;
}

std::optional<RoleClaim> RoleBook::pinned(const std::string& role) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = pinned_.find(role);
  if (it == pinned_.end()) return std::nullopt;
  return it->second;
}

const char* to_string(RejectReason reason) {
  static constexpr EnumName<RejectReason> kNames[] = {
      {RejectReason::kForeignWriter, "foreign_writer"},
      {RejectReason::kOtherRun, "other_run"},
      {RejectReason::kStep, "step"},
      {RejectReason::kValue, "value"},
      {RejectReason::kDuplicate, "duplicate"}};
  static_assert(sizeof kNames / sizeof kNames[0] == kRejectReasons, "a name for every reason");
  return name_of(reason, kNames, "?");
}

bool RejectionLog::count(const char* topic, const Writer& writer, RejectReason reason) noexcept {
  const auto index = static_cast<std::size_t>(reason);
  if (index >= kRejectReasons) return false;
  by_reason_[index].fetch_add(1);
  total_.fetch_add(1);
  try {
    std::lock_guard<std::mutex> lock(mutex_);
    if (reason == RejectReason::kForeignWriter && foreign_.size() < kMaxKeys &&
        foreign_.insert(writer).second) {
      foreign_writers_.fetch_add(1);
    }
    if (seen_.size() >= kMaxKeys) return false;
    return seen_.emplace(topic != nullptr ? topic : "", writer, reason).second;
  } catch (...) {
    return false;  // counted; not logged
  }
}

std::string RejectionLog::take_summary(std::int64_t now_ns) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (last_summary_ns_ != 0 && now_ns - last_summary_ns_ < kSummaryPeriodNs) return "";
  std::uint64_t total = 0;
  std::string parts;
  for (std::size_t i = 0; i < kRejectReasons; ++i) {
    const std::uint64_t now = by_reason_[i].load();
    const std::uint64_t delta = now - reported_[i];
    reported_[i] = now;
    if (delta == 0) continue;
    total += delta;
    if (!parts.empty()) parts += ", ";
    parts += std::string(to_string(static_cast<RejectReason>(i))) + " " + std::to_string(delta);
  }
  const std::int64_t since = last_summary_ns_;
  last_summary_ns_ = now_ns;
  if (total == 0) return "";
  char span[32];
  std::snprintf(span, sizeof span, "%.1f", since == 0 ? 0.0 : (now_ns - since) * 1e-9);
  return std::to_string(total) + (total == 1 ? " sample" : " samples") + " rejected" +
         (since == 0 ? std::string() : " in the last " + std::string(span) + " s") + ": " + parts;
}

std::array<std::uint64_t, kRejectReasons> RejectionLog::by_reason() const {
  std::array<std::uint64_t, kRejectReasons> counts{};
  for (std::size_t i = 0; i < kRejectReasons; ++i) counts[i] = by_reason_[i].load();
  return counts;
}

}  // namespace hil::common
