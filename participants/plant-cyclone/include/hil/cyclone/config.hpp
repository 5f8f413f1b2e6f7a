// The Cyclone DDS domain configuration of the testbench, built in code (never from CYCLONEDDS_URI):
// one interface (127.0.0.1 by default), no multicast at all, unicast discovery of the peers' RTPS
// participant indices 0..31, participant index picked automatically (docs/cyclone-plant.md).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace hil::cyclone {

struct NetworkOptions {
  // IPv4 address of the one interface to use. 127.0.0.1: this machine only (the Fast DDS
  // `loopback` profile); another address: the Fast DDS `lan` profile's --interface.
  std::string interface_address = "127.0.0.1";
  // Unicast discovery peers, "a.b.c.d" (participant indices 0..max_participant_index-1 of that
  // host) or "a.b.c.d:port" (exactly that metatraffic port). The interface itself is always a peer.
  std::vector<std::string> peers;
  // Discovery/MaxAutoParticipantIndex. Fast DDS's loopback profile expands its initial peer to
  // participant ids 0..31 (maxInitialPeersRange 32); Cyclone 0.10 expands a port-less peer to
  // indices 0..max-1 (its trace: "add_peer_addresses: add udp/127.0.0.1:7410+250d, ..."), so 32
  // reaches exactly ids 0..31, and its own automatic index is the first free one.
  int max_participant_index = 32;
  int lease_ms = 3000;           // participant lease, as the Fast DDS profiles (3 s)
  int spdp_interval_ms = 500;    // participant announcements, as the Fast DDS profiles (0.5 s)
  std::string trace_file;        // Cyclone's own trace (empty: none); for debugging interop
  std::string trace_categories;  // e.g. "config,discovery" or "finest"
};

// Throws std::invalid_argument naming the bad value.
void check(const NetworkOptions& options);
// "a.b.c.d" with each part 0..255.
bool is_ipv4(const std::string& text);
// The XML fragment for dds_create_domain (every setting the testbench depends on, explicitly).
std::string config_xml(const NetworkOptions& options);

}  // namespace hil::cyclone
