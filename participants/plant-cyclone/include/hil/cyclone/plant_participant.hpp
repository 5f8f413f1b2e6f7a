// The aircraft plant (hil::plant_core, eq. 1) as a lockstep participant on Cyclone DDS: the Cyclone
// binding (entities, QoS, polling, the C types) of the step protocol that is hil_protocol's and
// hil_process's (docs/lockstep.md), the one hil-plant runs on Fast DDS. Participant name "plant".
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include <spdlog/logger.h>

#include "hil/cyclone/config.hpp"

namespace hil::cyclone {

struct PlantOptions {
  int domain_id = 0;
  NetworkOptions network;
  std::string scenario;  // --scenario: the run's scenario must be this one (digest), else exit 2
  double config_timeout_s = 15.0;
  std::chrono::milliseconds heartbeat{100};
  std::chrono::milliseconds peer_lost{500};
  std::chrono::milliseconds match_timeout{10000};
};

// Runs one run: waits for the configuration, takes part in it, returns the exit status (0 finished,
// 1 failed, 2 refused configuration or bad scenario file, 130 signal).
int run_plant(const PlantOptions& options, std::shared_ptr<spdlog::logger> log);

}  // namespace hil::cyclone
