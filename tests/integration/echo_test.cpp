// Two real processes: this test and hil-echo-peer exchange PlantState, ActuatorCommand and
// ActuatorOutput over the loopback profile; every echoed sample must equal what was sent, field by
// field, in order, none missing and none extra. Also: a dead peer is noticed fast (liveliness), a
// peer stopped by SIGTERM exits cleanly and removes its shared memory. Run inside `unshare -n`.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "child_process.hpp"
#include "hil/ActuatorCommandPubSubTypes.h"
#include "hil/ActuatorOutputPubSubTypes.h"
#include "hil/PlantStatePubSubTypes.h"
#include "hil/common/dds/all.hpp"
#include "shm_janitor.hpp"

namespace hdds = hil::common::dds;
using namespace std::chrono_literals;
using hil::testing::ChildProcess;
using hil::testing::ShmJanitor;

namespace {

hil::StepStamp stamp(std::uint64_t step) {
  hil::StepStamp s;
  s.run_id(0x1234'5678'9abc'def0ULL);
  s.step(step);
  s.t_ns(static_cast<std::int64_t>(step) * 2'500'000 - 7);
  return s;
}

hil::PlantState plant_state(std::uint64_t k) {
  hil::PlantState x;
  x.stamp(stamp(k));
  x.gamma_rad(1e-3 * static_cast<double>(k) - 0.05);
  x.theta_rad(0.1 + 1e-17 * static_cast<double>(k));  // the last bits must survive too
  x.q_radps(-2.5e-4 * static_cast<double>(k));
  x.alpha_rad(0.0625);
  x.d_w_radps(-0.0);
  x.d_n_radps2(1e300);
  return x;
}

hil::ActuatorCommand actuator_command(std::uint64_t k) {
  hil::ActuatorCommand u;
  u.stamp(stamp(k));
  u.u_rad(-0.3 + 1e-3 * static_cast<double>(k));
  u.guard_flags(static_cast<std::uint32_t>(k % 8));
  return u;
}

hil::ActuatorOutput actuator_output(std::uint64_t k) {
  hil::ActuatorOutput d;
  d.stamp(stamp(k));
  d.delta_rad(0.2 - 1e-3 * static_cast<double>(k));
  d.u_rad(-0.3 + 1e-3 * static_cast<double>(k));
  d.status(static_cast<std::uint32_t>(0xF0000000u | k));
  return d;
}

void expect_equal(const hil::StepStamp& a, const hil::StepStamp& b) {
  EXPECT_EQ(a.run_id(), b.run_id());
  EXPECT_EQ(a.step(), b.step());
  EXPECT_EQ(a.t_ns(), b.t_ns());
}
void expect_equal(const hil::PlantState& a, const hil::PlantState& b) {
  expect_equal(a.stamp(), b.stamp());
  EXPECT_EQ(a.gamma_rad(), b.gamma_rad());
  EXPECT_EQ(a.theta_rad(), b.theta_rad());
  EXPECT_EQ(a.q_radps(), b.q_radps());
  EXPECT_EQ(a.alpha_rad(), b.alpha_rad());
  EXPECT_EQ(a.d_w_radps(), b.d_w_radps());
  EXPECT_EQ(a.d_n_radps2(), b.d_n_radps2());
}
void expect_equal(const hil::ActuatorCommand& a, const hil::ActuatorCommand& b) {
  expect_equal(a.stamp(), b.stamp());
  EXPECT_EQ(a.u_rad(), b.u_rad());
  EXPECT_EQ(a.guard_flags(), b.guard_flags());
}
void expect_equal(const hil::ActuatorOutput& a, const hil::ActuatorOutput& b) {
  expect_equal(a.stamp(), b.stamp());
  EXPECT_EQ(a.delta_rad(), b.delta_rad());
  EXPECT_EQ(a.u_rad(), b.u_rad());
  EXPECT_EQ(a.status(), b.status());
}

template <class T, class PubSubType>
struct Link {
  hdds::Writer<T, PubSubType> out;
  hdds::Reader<T, PubSubType> back;
};

template <class T, class PubSubType>
Link<T, PubSubType> link(hdds::Participant& participant, const std::string& topic,
                         const std::string& echo_topic) {
  return {participant.make_writer<T, PubSubType>(topic, hdds::per_step_qos()),
          participant.make_reader<T, PubSubType>(echo_topic, hdds::per_step_qos())};
}

template <class Link>
bool matched(Link& l) {
  return l.out.wait_for_matched(1, 10s) && l.back.wait_for_matched(1, 10s);
}

// Our side matching does not mean the peer's echo writer has matched our reader yet: send a
// handshake sample (step kHandshake) until its echo comes back (bounded), then drain.
constexpr std::uint64_t kHandshake = 999'999'999;

template <class Link, class Make>
bool handshake(Link& l, Make make) {
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  decltype(make(0)) echoed;
  while (std::chrono::steady_clock::now() < deadline) {
    l.out.write(make(kHandshake));
    if (l.back.take_next_within(echoed, 100ms) && echoed.stamp().step() == kHandshake) {
      while (l.back.take_next_within(echoed, 50ms)) {
      }
      return true;
    }
  }
  return false;
}

std::vector<std::string> echo_peer_args(int domain, std::uint64_t expect) {
  return {
      HIL_ECHO_PEER,       "--domain", std::to_string(domain), "--expect", std::to_string(expect),
      "--idle-timeout-ms", "20000",    "--log-level",          "warn"};
}

class integration_echo : public ::testing::Test {
 protected:
  const int domain_ = hdds::domain_id_for_this_process();
  ShmJanitor janitor_;  // declared first: cleans after the participant and the child are gone
};

}  // namespace

TEST_F(integration_echo, PlantStateCommandAndOutputComeBackExactlyAndInOrder) {
  constexpr std::uint64_t kLockstepSteps = 200;
  constexpr std::uint64_t kBurst = 8;  // = the per-step history depth: nothing may be dropped
  ChildProcess peer(echo_peer_args(domain_, kLockstepSteps + kBurst));
  ASSERT_TRUE(peer.started());
  {
    hdds::Participant participant(hdds::TransportOptions{}, domain_, "echo-test");
    auto plant = link<hil::PlantState, hil::PlantStatePubSubType>(participant, "hil/plant/state",
                                                                  "hil/test/echo/plant_state");
    auto command = link<hil::ActuatorCommand, hil::ActuatorCommandPubSubType>(
        participant, "hil/actuator/command", "hil/test/echo/actuator_command");
    auto output = link<hil::ActuatorOutput, hil::ActuatorOutputPubSubType>(
        participant, "hil/actuator/output", "hil/test/echo/actuator_output");
    ASSERT_TRUE(matched(plant) && matched(command) && matched(output))
        << "the echo peer did not match (exit status " << peer.exit_status() << ")";
    ASSERT_TRUE(handshake(plant, plant_state));
    ASSERT_TRUE(handshake(command, actuator_command));
    ASSERT_TRUE(handshake(output, actuator_output));

    std::string echo_writer;
    // Lockstep: one sample of each type per step, wait for the three echoes.
    for (std::uint64_t k = 0; k < kLockstepSteps; ++k) {
      ASSERT_TRUE(plant.out.write(plant_state(k)));
      ASSERT_TRUE(command.out.write(actuator_command(k)));
      ASSERT_TRUE(output.out.write(actuator_output(k)));
      hil::PlantState x;
      hil::ActuatorCommand u;
      hil::ActuatorOutput d;
      hdds::SampleInfo info;
      ASSERT_TRUE(plant.back.take_next_within(x, 2s, &info)) << "PlantState echo of step " << k;
      ASSERT_TRUE(command.back.take_next_within(u, 2s)) << "ActuatorCommand echo of step " << k;
      ASSERT_TRUE(output.back.take_next_within(d, 2s)) << "ActuatorOutput echo of step " << k;
      expect_equal(x, plant_state(k));
      expect_equal(u, actuator_command(k));
      expect_equal(d, actuator_output(k));
      if (k == 0) {
        echo_writer = hdds::writer_guid(info);
        EXPECT_FALSE(echo_writer.empty());
      } else {
        EXPECT_EQ(hdds::writer_guid(info), echo_writer);  // one writer, the peer's
      }
    }
    // A burst of `depth` samples back to back: all arrive, in order.
    for (std::uint64_t k = kLockstepSteps; k < kLockstepSteps + kBurst; ++k) {
      ASSERT_TRUE(plant.out.write(plant_state(k)));
      ASSERT_TRUE(command.out.write(actuator_command(k)));
      ASSERT_TRUE(output.out.write(actuator_output(k)));
    }
    for (std::uint64_t k = kLockstepSteps; k < kLockstepSteps + kBurst; ++k) {
      hil::PlantState x;
      hil::ActuatorCommand u;
      hil::ActuatorOutput d;
      ASSERT_TRUE(plant.back.take_next_within(x, 2s)) << "burst PlantState " << k;
      ASSERT_TRUE(command.back.take_next_within(u, 2s)) << "burst ActuatorCommand " << k;
      ASSERT_TRUE(output.back.take_next_within(d, 2s)) << "burst ActuatorOutput " << k;
      expect_equal(x, plant_state(k));
      expect_equal(u, actuator_command(k));
      expect_equal(d, actuator_output(k));
    }
    // Nothing extra.
    EXPECT_FALSE(plant.back.wait_for_data(100ms));
    EXPECT_FALSE(command.back.wait_for_data(10ms));
    EXPECT_FALSE(output.back.wait_for_data(10ms));
    EXPECT_TRUE(peer.wait_for_exit(5s)) << "the echo peer did not finish";
    EXPECT_EQ(peer.exit_status(), 0);
  }
}

TEST_F(integration_echo, KilledPeerIsNoticedByLivelinessWithinASecond) {
  ChildProcess peer(echo_peer_args(domain_, 0));
  ASSERT_TRUE(peer.started());
  {
    hdds::Participant participant(hdds::TransportOptions{}, domain_, "liveliness-test");
    auto plant = link<hil::PlantState, hil::PlantStatePubSubType>(participant, "hil/plant/state",
                                                                  "hil/test/echo/plant_state");
    std::atomic<std::int64_t> lost_ns{0};
    std::mutex mutex;
    std::string lost_peer;
    plant.back.set_on_writer_lost([&](const hdds::PeerLost& event) {
      if (event.reason == hdds::PeerLost::Reason::kLivelinessLost && lost_ns.load() == 0) {
        std::lock_guard<std::mutex> lock(mutex);
        lost_peer = event.peer;
        lost_ns.store(hil::common::monotonic_ns());
      }
    });
    ASSERT_TRUE(matched(plant));
    ASSERT_TRUE(handshake(plant, plant_state));
    ASSERT_TRUE(plant.out.write(plant_state(1)));
    hil::PlantState echoed;
    hdds::SampleInfo info;
    ASSERT_TRUE(plant.back.take_next_within(echoed, 3s, &info));
    // Wait for the writer to be alive (liveliness asserted) before killing it.
    const auto alive_deadline = std::chrono::steady_clock::now() + 2s;
    while (plant.back.alive_writers() == 0 && std::chrono::steady_clock::now() < alive_deadline) {
      std::this_thread::sleep_for(5ms);
    }
    ASSERT_EQ(plant.back.alive_writers(), 1u);

    const std::int64_t killed_ns = hil::common::monotonic_ns();
    peer.signal(SIGKILL);
    ASSERT_TRUE(peer.wait_for_exit(3s));
    const auto deadline = std::chrono::steady_clock::now() + 3s;
    while (lost_ns.load() == 0 && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(5ms);
    }
    ASSERT_NE(lost_ns.load(), 0) << "liveliness loss of the killed writer was not reported";
    const double detected_ms = static_cast<double>(lost_ns.load() - killed_ns) / 1e6;
    std::printf("killed writer noticed after %.0f ms (liveliness lease %lld ms)\n", detected_ms,
                static_cast<long long>(hdds::kDefaultLivelinessLease.count()));
    EXPECT_LT(detected_ms, 1000.0);
    std::lock_guard<std::mutex> lock(mutex);
    EXPECT_EQ(lost_peer, hdds::writer_guid(info));
  }
  // The killed peer could not delete its participant: the janitor removes what it left.
  EXPECT_EQ(peer.exit_status(), 128 + SIGKILL);
  janitor_.allow_leftovers();
}

TEST_F(integration_echo, PeerStoppedBySigtermDeletesItsParticipant) {
  ChildProcess peer(echo_peer_args(domain_, 0));
  ASSERT_TRUE(peer.started());
  std::string peer_prefix;
  {
    hdds::Participant participant(hdds::TransportOptions{}, domain_, "sigterm-test");
    auto plant = link<hil::PlantState, hil::PlantStatePubSubType>(participant, "hil/plant/state",
                                                                  "hil/test/echo/plant_state");
    std::atomic<int> unmatched{0};
    plant.back.set_on_writer_lost([&](const hdds::PeerLost& event) {
      if (event.reason == hdds::PeerLost::Reason::kUnmatched) unmatched.fetch_add(1);
    });
    ASSERT_TRUE(matched(plant));
    ASSERT_TRUE(handshake(plant, plant_state));
    ASSERT_TRUE(plant.out.write(plant_state(1)));
    hil::PlantState echoed;
    hdds::SampleInfo info;
    ASSERT_TRUE(plant.back.take_next_within(echoed, 3s, &info));
    peer_prefix = hdds::writer_guid(info).substr(0, 35);
    peer.signal(SIGTERM);
    ASSERT_TRUE(peer.wait_for_exit(5s));
    EXPECT_EQ(peer.exit_status(), 130);
    // A clean delete unmatches at once (no lease to wait out).
    const auto deadline = std::chrono::steady_clock::now() + 2s;
    while (unmatched.load() == 0 && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(5ms);
    }
    EXPECT_GE(unmatched.load(), 1);
  }
  // (Its files in /dev/shm are not checked here: with data-sharing off there is no segment named
  // after its GUID, and Fast DDS's port files cannot be told from a concurrent test's; the suite's
  // final check in scripts/test.sh fails a run that leaks.)
  EXPECT_FALSE(peer_prefix.empty());
}
