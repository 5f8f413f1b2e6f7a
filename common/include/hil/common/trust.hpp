// What a participant trusts of the domain (docs/topics.md, "Who may write what"), without DDS: the
// domain is shared, and any participant may join it (another vendor's, a second run on the same
// domain id, a rogue writer). Two pieces, both used from DDS listener threads and so unable to fail
// (noexcept, bounded memory whatever arrives):
//
// - RoleBook: which DDS participant holds each role of the run ("plant", "clock", ...), learned
// from
//   the ParticipantStatus it publishes (a participant's endpoints share its 12-byte GUID prefix).
//   A data sample is used only if its writer's prefix is the holder's: a writer of any other
//   participant is foreign and never used. Two live participants claiming one role (two plants,
//   two clocks: two people on one domain id) is a conflict the run refuses, naming both.
// - RejectionLog: counts rejected samples by reason and says which to log in full: the first of
//   each (topic, writer, reason), then a summary at most once a second, so a flood of foreign
//   samples costs a counter increment each, not a log line.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <tuple>
#include <vector>

namespace hil::common {

// The participant part of an RTPS GUID: equal for every endpoint of one DDS participant.
using GuidPrefix = std::array<std::uint8_t, 12>;
std::string to_string(const GuidPrefix& prefix);  // "01.0f.1a.2b..." (as Fast DDS prints it)

struct RoleClaim {
  GuidPrefix prefix{};
  std::int32_t pid = 0;
  std::string host;
  std::uint64_t run_id = 0;      // of its latest status (0: it has taken no run configuration yet)
  std::int64_t seen_ns = 0;      // arrival of its latest status
  bool ended = false;            // its latest status said FINISHED or ERROR: it claims nothing more
  std::string describe() const;  // "pid 123 on host-a, participant 01.0f..."
};

class RoleBook {
 public:
  // A claim whose last status is older than `lost_after_ns` is gone (its process ended): it is no
  // longer a conflict and no longer the holder.
  explicit RoleBook(std::int64_t lost_after_ns) : lost_after_ns_(lost_after_ns) {}

  // Only the roles watched are recorded (a flood of statuses with made-up names costs nothing).
  void watch(const std::string& role);
  // A ParticipantStatus of `role` from the participant `prefix`. At most kMaxClaims claimants are
  // remembered per role (the oldest forgotten first). Any thread.
  void observe(const std::string& role, const GuidPrefix& prefix, std::int32_t pid,
               const std::string& host, std::uint64_t run_id, bool ended,
               std::int64_t now_ns) noexcept;

  // The one live participant claiming `role` with a status of run `run_id` (or of no run yet),
  // if exactly one does.
  std::optional<RoleClaim> holder(const std::string& role, std::uint64_t run_id,
                                  std::int64_t now_ns) const;
  // "" unless two or more live participants claim `role` (statuses of run `run_id` or of no run;
  // run_id 0: of any run), else the conflict in words: "two participants claim the role plant:
  // pid 1 on a, participant 01.0f... and pid 2 on b, participant 01.0f...".
  std::string conflict(const std::string& role, std::uint64_t run_id, std::int64_t now_ns) const;

  // Pins the holder of `role` (holder() now) for the rest of the run: from then on only its
  // samples are used, whatever later statuses say (a holder whose heartbeat lapses is the clock's
  // to judge: it ends the run). False, pinning nothing, if there is no single holder.
  bool pin(const std::string& role, std::uint64_t run_id, std::int64_t now_ns);
  // Whether `prefix` is the pinned holder of `role` (false for a role not pinned). Any thread.
  bool is_holder(const std::string& role, const GuidPrefix& prefix) const noexcept;
  std::optional<RoleClaim> pinned(const std::string& role) const;
  // Whether a sample that names `role` may come from `prefix`: true unless the role is pinned to
  // another participant (before the pin anyone may; a status is how a claim is made).
  bool may_be(const std::string& role, const GuidPrefix& prefix) const noexcept;

  static constexpr std::size_t kMaxClaims = 8;

 private:
  std::vector<RoleClaim> live_locked(const std::string& role, std::uint64_t run_id,
                                     std::int64_t now_ns) const;
  const std::int64_t lost_after_ns_;
  mutable std::mutex mutex_;
  std::map<std::string, std::vector<RoleClaim>> claims_;
  std::map<std::string, RoleClaim> pinned_;
};

// Why a sample was not used. The names go into ParticipantStatus.rejected_by_reason and
// metrics.json.
enum class RejectReason : std::uint8_t {
  kForeignWriter,  // its writer is not the run's participant for that topic (RoleBook)
  kOtherRun,       // the run id is not this run's
  kStep,           // not the step being computed, or t_ns is not step x dt
  kValue,          // a non-finite or out-of-range value
  kDuplicate,      // a second sample for a step
  kCount
};
const char* to_string(RejectReason reason);  // "foreign_writer", "other_run", "step", ...
inline constexpr std::size_t kRejectReasons = static_cast<std::size_t>(RejectReason::kCount);

class RejectionLog {
 public:
  using Writer = std::array<std::uint8_t, 16>;  // a writer's full GUID
  // Counts one rejected sample. True if it is the first of (topic, writer, reason): log it in
  // full. Distinct (topic, writer, reason) triples beyond kMaxKeys are counted, not logged.
  bool count(const char* topic, const Writer& writer, RejectReason reason) noexcept;
  // The rejections since the last summary, in words ("1234 samples rejected in the last 1.0 s:
  // foreign_writer 1200, step 34"), or "" if none. At most one summary per kSummaryPeriodNs:
  // a call before that returns "" and leaves the counts to the next one, so a heartbeat may call
  // it on every turn.
  std::string take_summary(std::int64_t now_ns);
  std::uint64_t total() const { return total_.load(); }
  std::array<std::uint64_t, kRejectReasons> by_reason() const;
  // Distinct writers rejected as foreign.
  std::uint64_t foreign_writers() const { return foreign_writers_.load(); }

  static constexpr std::size_t kMaxKeys = 256;
  static constexpr std::int64_t kSummaryPeriodNs = 1'000'000'000;

 private:
  std::array<std::atomic<std::uint64_t>, kRejectReasons> by_reason_{};
  std::array<std::uint64_t, kRejectReasons> reported_{};  // by_reason_ at the last summary
  std::atomic<std::uint64_t> total_{0};
  std::atomic<std::uint64_t> foreign_writers_{0};
  std::mutex mutex_;
  std::set<std::tuple<std::string, Writer, RejectReason>> seen_;
  std::set<Writer> foreign_;
  std::int64_t last_summary_ns_ = 0;
};

}  // namespace hil::common
