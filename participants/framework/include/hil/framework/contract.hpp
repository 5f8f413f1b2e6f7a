// The per-step topics of the contract (idl/hil/*.idl, docs/topics.md) as the participant framework
// sees them: for each sample type, its topic, the role that writes it, who must read it before the
// writer is READY, and the framework-owned fields (the stamp, compute_ns, the safe-state bit). A
// participant names only its input and output types; the framework takes everything else from
// here, so no participant writes a stamp, a peer check or a topic name.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>

#include <spdlog/fmt/fmt.h>

#include "hil/ActuatorCommand.h"
#include "hil/ActuatorCommandPubSubTypes.h"
#include "hil/ActuatorOutput.h"
#include "hil/ActuatorOutputPubSubTypes.h"
#include "hil/ControllerDiagnostics.h"
#include "hil/ControllerDiagnosticsPubSubTypes.h"
#include "hil/PlantState.h"
#include "hil/PlantStatePubSubTypes.h"
#include "hil/Reference.h"
#include "hil/ReferencePubSubTypes.h"
#include "hil/common/names.hpp"
#include "hil/scenario/plant_state_fields.hpp"  // a PlantState's fields: set_plant_state_fields

namespace hil::common::contract {

// The safe-state bit of ActuatorOutput.status (idl/hil/ActuatorOutput.idl; hil/actuator/stages.hpp
// names the same bit for the core).
inline constexpr std::uint32_t kSafeStateBit = 16u;

// The default: a per-step sample that is only ever a step's data.
struct DataTopic {
  // The role that must read it (reliably) before its writer is READY, nullptr for none; the
  // recorder too if `recorded` and the recorder is in the barrier.
  static constexpr const char* consumer = nullptr;
  static constexpr bool recorded = false;
  // Whether a sample can be its writer's safe state (is_safe_state, mark_safe_state, describe).
  static constexpr bool has_safe_state = false;
  template <class T>
  static void set_compute_ns(T&, std::int64_t) {}
  template <class T>
  static bool is_safe_state(const T&) {
    return false;
  }
};

template <class T>
struct Topic;

template <>
struct Topic<hil::PlantState> : DataTopic {
  using PubSub = hil::PlantStatePubSubType;
  static constexpr const char* name = topics::kPlantState;
  static constexpr const char* writer = names::kPlant;
  static constexpr const char* consumer = names::kController;
  static constexpr bool recorded = true;
};

template <>
struct Topic<hil::ActuatorCommand> : DataTopic {
  using PubSub = hil::ActuatorCommandPubSubType;
  static constexpr const char* name = topics::kActuatorCommand;
  static constexpr const char* writer = names::kController;
  static constexpr const char* consumer = names::kActuator;
};

template <>
struct Topic<hil::ActuatorOutput> : DataTopic {
  using PubSub = hil::ActuatorOutputPubSubType;
  static constexpr const char* name = topics::kActuatorOutput;
  static constexpr const char* writer = names::kActuator;
  static constexpr const char* consumer = names::kPlant;
  static constexpr bool recorded = true;
  static constexpr bool has_safe_state = true;
  // The actuator's last sample of the run: not a step's output, a rig applies it.
  static bool is_safe_state(const hil::ActuatorOutput& s) {
    return (s.status() & kSafeStateBit) != 0u;
  }
  static void mark_safe_state(hil::ActuatorOutput& s) { s.status(kSafeStateBit); }
  static std::string describe(const hil::ActuatorOutput& s) {
    return fmt::format("delta {:.6g} deg", s.delta_rad() * 180.0 / 3.14159265358979323846);
  }
};

template <>
struct Topic<hil::Reference> : DataTopic {
  using PubSub = hil::ReferencePubSubType;
  static constexpr const char* name = topics::kReference;
  static constexpr const char* writer = names::kController;
};

template <>
struct Topic<hil::ControllerDiagnostics> : DataTopic {
  using PubSub = hil::ControllerDiagnosticsPubSubType;
  static constexpr const char* name = topics::kDiagnostics;
  static constexpr const char* writer = names::kController;
  static constexpr bool recorded = true;  // it carries u and gamma_d for the record
  // The wall time of the step that computed it (ns): the framework measures it.
  static void set_compute_ns(hil::ControllerDiagnostics& s, std::int64_t ns) { s.compute_ns(ns); }
};

// Stamps a sample of step k of the run: t_k = k dt in integer ns (docs/conventions.md).
template <class T>
void stamp(T& sample, std::uint64_t run_id, std::uint64_t k, std::int64_t dt_ns) {
  sample.stamp().run_id(run_id);
  sample.stamp().step(k);
  sample.stamp().t_ns(static_cast<std::int64_t>(k) * dt_ns);
}

}  // namespace hil::common::contract
