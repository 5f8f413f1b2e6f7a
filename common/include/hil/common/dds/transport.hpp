// Transport profiles: every DDS participant of the testbench is built from one of these, in code.
// See docs/transports.md. Never create a participant from a default-constructed
// DomainParticipantQos: it ignores the profile and sends multicast on every interface.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

#include "hil/common/process.hpp"

namespace hil::common::dds {

// The profile names accepted by --transport.
inline constexpr const char* kLoopbackProfile = "loopback";
inline constexpr const char* kLanProfile = "lan";
inline constexpr const char* kDiscoveryServerProfile = "discovery-server";

// Highest participant id reachable through an initial peer given without a port (ids 0..N-1).
// Fast DDS's default is 4; the testbench runs a dozen processes or more on one host.
inline constexpr std::uint32_t kMaxInitialPeersRange = 32;

struct TransportOptions {
  std::string profile = kLoopbackProfile;  // loopback | lan | discovery-server
  // lan: IPv4 address of the interface to use (required). discovery-server: the interface the
  // client uses (default 127.0.0.1; required when the server is not on 127.0.0.0/8). Must be an
  // address of this machine (local_ipv4_addresses()), else participant_qos throws.
  std::string interface_address;
  // lan: unicast discovery peers, "a.b.c.d" (participant ids 0..kMaxInitialPeersRange-1 of that
  // host) or "a.b.c.d:port" (exactly that metatraffic port). The interface address itself is always
  // added, so processes on the same machine find each other.
  std::vector<std::string> peers;
  std::string discovery_server;  // discovery-server: "a.b.c.d:port" of server id 0
  // loopback: also the shared-memory transport (--shm). Off by default: with Fast DDS 2.9.1's
  // shared-memory transport a participant can go deaf for good (a descriptor of a writer that has
  // exited makes its port's listener fail on it forever), and it is not faster than UDP on
  // loopback here (docs/latency.md, docs/transports.md).
  bool shared_memory = false;
  // loopback with shared memory: let Fast DDS use data-sharing (AUTO) for bounded types. Off for
  // every participant of a run (the SHM transport carries the samples; the latency is the same
  // within this machine's noise, docs/latency.md): when a peer is SIGKILLed holding its pool's
  // interprocess mutex (a rig that dies), Fast DDS 2.9.1 throws from its own threads (a writer's
  // periodic heartbeat, the data-sharing listener), uncaught, and the process aborts (seen in
  // distributed.rig.rig_dies: the actuator died of SIGABRT when the free-running plant was
  // killed). hil-latency turns it on to measure it.
  bool data_sharing = false;
  // DDS Security (the `secure` addition to any profile, docs/security.md): a keystore made by
  // hil-keystore. Empty: no security. The participant authenticates with the enclave named after
  // it (enclaves/NAME: cert.pem, key.pem, permissions.p7s) against the keystore's identity CA,
  // and its permissions and the governance are checked against the permissions CA.
  std::string security_dir;
  // Participant liveliness (how fast a vanished participant is removed).
  std::int32_t lease_ms = 3000;
  std::int32_t announcement_ms = 500;
};

// A keystore file that cannot be used (missing, tampered with, expired, a key that is not its
// certificate's): thrown by participant_qos, naming the file. The processes exit 2 on it.
class SecurityError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Extra transport flags that are not in CommonOptions.
struct TransportExtras {
  std::vector<std::string> peers;  // --peer (repeatable), lan profile
  bool shm = false;                // --shm, loopback profile: also shared memory
  bool no_shm = false;             // --no-shm, loopback profile: UDP only (the default; wins)
  // Not a flag: data-sharing off (now the default of every participant, TransportOptions); kept
  // for the processes that must outlive any peer to say so explicitly (hil-run's recorder).
  bool no_data_sharing = false;
  std::string security;  // --security DIR: DDS Security from the keystore DIR (docs/security.md)
};

// Registers --peer, --shm and --no-shm on `app`.
void add_transport_extra_options(CLI::App& app, TransportExtras& extras);

// The transport options the common flags (--transport --interface --discovery-server) ask for.
TransportOptions transport_from(const hil::common::CommonOptions& options,
                                const TransportExtras& extras = {});

// The participant QoS of a profile, named `participant_name`. Throws std::runtime_error naming the
// profile and the option on a bad profile name or address. Only the factory (Participant) uses
// this to create participants; it is public so tests and docs can inspect what a profile sets.
eprosima::fastdds::dds::DomainParticipantQos participant_qos(const TransportOptions& transport,
                                                             const std::string& participant_name);

// The IPv4 addresses of this machine's interfaces (getifaddrs; empty if that fails). The lan and
// discovery-server profiles refuse an --interface that is not one of them.
std::vector<std::string> local_ipv4_addresses();

// One line saying what a profile opens, for the start-up log.
std::string describe(const TransportOptions& transport);

}  // namespace hil::common::dds
