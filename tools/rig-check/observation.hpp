// What hil-rig-check saw of a run: the participant under test's status and samples as its own
// best-effort observer received them, the clock's control ticks, the run configuration, and the
// discovery data of every writer (docs/rig-check.md). Plain data, no DDS: judge.hpp works on it.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "hil/ClockTick.h"
#include "hil/ParticipantStatus.h"

namespace hil::rig_check {

enum class Role { kPlant, kActuator, kController };
const char* role_name(Role role);
std::optional<Role> parse_role(const std::string& name);

// One ParticipantStatus sample, as received (arrival in this process's CLOCK_MONOTONIC).
struct StatusRecord {
  std::int64_t arrival_ns = 0;
  std::uint64_t run_id = 0;
  std::string participant;
  std::string host;
  long pid = 0;
  hil::LifecycleState state = hil::STATE_STARTING;
  hil::ParticipationMode mode = hil::MODE_LOCKSTEP;
  std::uint64_t heartbeat = 0;
  std::uint64_t last_step = 0;
  std::uint64_t overruns = 0;
  std::uint64_t rejected = 0;
  std::uint64_t stale_inputs = 0;
  std::uint64_t input_age_count = 0;
  std::int64_t input_max_age_ns = 0;
  std::int64_t wall_time_ns = 0;  // the writer's CLOCK_MONOTONIC at publication
  std::string message;
};

// One sample of a data topic of the participant under test (the values are checked on arrival,
// see TopicObservation).
struct DataRecord {
  std::uint8_t topic = 0;    // index into Observation::topics
  std::uint16_t writer = 0;  // index into that topic's writers
  bool safe_state = false;   // ActuatorOutput with status value 16 (the actuator's last sample)
  std::int64_t arrival_ns = 0;
  std::uint64_t run_id = 0;
  std::uint64_t step = 0;
  std::int64_t t_ns = 0;
};

// The actuator's safe-state sample (ActuatorOutput.status value 16), seen on hil/actuator/output.
struct SafeSample {
  std::int64_t arrival_ns = 0;
  std::uint64_t run_id = 0;
  std::uint64_t step = 0;
  double delta_rad = 0.0;
  std::string writer;
};

struct TopicObservation {
  std::string name;  // hil/plant/state
  std::string type;  // hil::PlantState
  std::uint64_t samples = 0;
  std::uint64_t range_violations = 0;  // samples with a non-finite or out-of-range value
  std::string first_violation;         // "step 12: gamma_rad 1.7 rad (97.4 deg) beyond +-90 deg"
  std::vector<std::string> writers;    // GUIDs of the writers whose samples arrived
  std::uint64_t lost = 0;              // samples this observer's reader knows it lost
};

struct TickRecord {
  std::int64_t arrival_ns = 0;
  std::uint64_t run_id = 0;
  hil::TickKind kind = hil::TICK_STEP;
  std::uint64_t step = 0;
  bool abort = false;
  std::int64_t wall_time_ns = 0;  // the clock's CLOCK_MONOTONIC at publication
};

struct RunConfigRecord {
  std::int64_t arrival_ns = 0;
  std::uint64_t run_id = 0;
  std::string scenario_name;
  std::int64_t dt_ns = 0;
  std::uint64_t steps = 0;
  bool realtime = false;
  std::vector<std::string> required, free_running;
};

// A writer as discovery announced it: what it offers.
struct WriterOffer {
  std::int64_t arrival_ns = 0;
  std::string guid;
  std::string participant;  // the DDS participant name of its GUID prefix ("" if not seen)
  std::string topic;
  std::string type;
  bool reliable = false;
  std::string durability;                    // VOLATILE, TRANSIENT_LOCAL, TRANSIENT, PERSISTENT
  std::string liveliness;                    // AUTOMATIC, MANUAL_BY_PARTICIPANT, MANUAL_BY_TOPIC
  std::int64_t lease_ns = 0;                 // -1: infinite
  std::vector<std::string> representations;  // empty: the default (XCDR1)
};

struct Observation {
  std::vector<TopicObservation> topics;  // the role's data topics, in a fixed order
  std::vector<DataRecord> data;          // their samples, in arrival order
  std::vector<SafeSample> safe_samples;  // the actuator's safe-state samples (any role)
  // Arrivals of the actuator's step samples (not safe-state) when the role is plant: its input.
  std::vector<std::int64_t> input_arrivals;
  std::vector<StatusRecord> role_status;  // every status sample named after the role
  std::optional<StatusRecord> actuator_status, clock_status;  // the latest of each
  std::vector<TickRecord> control;                            // hil/clock/control
  std::optional<RunConfigRecord> config;                      // the latest
  std::vector<WriterOffer> writers;                           // every writer discovered
};

}  // namespace hil::rig_check
