// The rig's I/O of hil-rig-adapter-template (README.md here): the one part a lab changes. main.cpp
// is the protocol and stays as it is. Units as in idl/hil/PlantState.idl.
#pragma once

#include <cmath>
#include <cstdint>
#include <memory>

#include "hil/RunConfig.h"
#include "hil/common/process.hpp"     // monotonic_ns
#include "hil/scenario/scenario.hpp"  // only for the simulated aircraft below

namespace rig {

using hil::common::monotonic_ns;

// ==================================== FILL THIS IN: the rig's I/O ===============================
// Everything a lab changes is between these two lines.
struct RigState {
  double gamma_rad;  // flight-path angle, positive velocity up
  double theta_rad;  // pitch angle, positive nose up
  double q_radps;    // pitch rate, positive nose up
};

// Called from one thread only (the period loop), never concurrently.
class RigIo {
 public:
  virtual ~RigIo() = default;
  virtual void write_elevator_rad(double delta_rad) = 0;  // held until the next call
  virtual RigState read_state() = 0;                      // the state now
  // The run is over or broken: put the rig somewhere safe. This template holds the last elevator
  // (the simulated aircraft needs nothing more); a lab may choose neutral (0 rad) or cut power.
  virtual void go_safe() = 0;
};

// The stand-in for the hardware: the project's pure plant core (eq. 1, plant/include/hil/plant),
// built from the run's scenario as hil-plant builds it, and integrated over the wall time that has
// passed, one dt per period, with the elevator held, as a real aircraft would fly on. A lab
// replaces this class with one that drives its servo and reads its sensors.
class SimulatedAircraftIo final : public RigIo {
 public:
  SimulatedAircraftIo(const hil::common::Scenario& scenario, std::int64_t dt_ns)
      : plant_(hil::common::make_plant(scenario)), dt_ns_(dt_ns) {}
  void write_elevator_rad(double delta_rad) override {
    advance();  // the time until now flew with the previous elevator
    if (!started_) anchor_ns_ = monotonic_ns();
    started_ = true;  // frozen until the first elevator, as hil-plant --free-running holds
    delta_rad_ = delta_rad;
  }
  RigState read_state() override {
    advance();
    const hil::plant::State& x = plant_.state();
    return {x.gamma_rad, x.theta_rad, x.q_radps};
  }
  void go_safe() override {}  // holds the last elevator; the aircraft is not advanced any more

 private:
  void advance() {  // whole periods of wall time since the first elevator
    if (!started_) return;
    const auto due = static_cast<std::uint64_t>(std::llround(
        static_cast<double>(monotonic_ns() - anchor_ns_) / static_cast<double>(dt_ns_)));
    const double dt_s = static_cast<double>(dt_ns_) * 1e-9;
    for (; done_ < due; ++done_) plant_.step(static_cast<double>(done_) * dt_s, dt_s, delta_rad_);
  }
  hil::plant::LongitudinalPlant plant_;
  const std::int64_t dt_ns_;
  bool started_ = false;
  std::int64_t anchor_ns_ = 0;
  std::uint64_t done_ = 0;
  double delta_rad_ = 0.0;
};

// Opens the rig once the run's configuration is known. Throws std::exception to refuse the run.
std::unique_ptr<RigIo> make_rig_io(const hil::RunConfig& config) {
  // A lab: return std::make_unique<MyServoRigIo>(/* device, calibration */);
  return std::make_unique<SimulatedAircraftIo>(
      hil::common::parse_scenario(config.scenario_toml(), "run configuration"), config.dt_ns());
}
// ================================== end of FILL THIS IN =========================================

}  // namespace rig
