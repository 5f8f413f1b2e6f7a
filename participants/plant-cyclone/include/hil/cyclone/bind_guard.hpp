// Cyclone DDS 0.10 binds its unicast receive sockets to INADDR_ANY whatever the configured
// interface (ddsi_udp_create_conn: bind_to_any for DDSI_TRAN_QOS_RECV_UC; no setting changes it).
// The testbench's network rule is "loopback only, nothing on 0.0.0.0". This process therefore
// defines bind(2) itself: once armed, an AF_INET bind to INADDR_ANY is made to `address` instead
// (the configured interface); every other bind is passed through unchanged. The executable's
// definition takes precedence over libc's for libddsc (ELF symbol interposition).
#pragma once

#include <cstdint>
#include <string>

namespace hil::cyclone {

// Arms the guard (before the first DDS entity is created). Throws std::invalid_argument for a
// non-IPv4 address.
void install_bind_guard(const std::string& ipv4_address);
// Number of binds to INADDR_ANY that were rewritten so far.
std::uint64_t rewritten_binds();

}  // namespace hil::cyclone
