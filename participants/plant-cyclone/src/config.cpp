// Mirrors the loopback and LAN transport profiles of the Fast DDS processes
// (common/src/dds/transport.cpp): one interface, no multicast, unicast discovery of the peers. It
// cannot share them: those are Fast DDS participant QoS and transport descriptors, this is
// Cyclone's own XML configuration schema. Only the escaping of values is shared
// (hil/common/text.hpp).
#include "hil/cyclone/config.hpp"

#include <sstream>
#include <stdexcept>

#include "hil/common/text.hpp"

namespace hil::cyclone {

bool is_ipv4(const std::string& text) {
  int parts = 0;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const std::size_t dot = text.find('.', pos);
    const std::string part =
        text.substr(pos, dot == std::string::npos ? std::string::npos : dot - pos);
    if (part.empty() || part.size() > 3) return false;
    for (const char c : part) {
      if (c < '0' || c > '9') return false;
    }
    if (std::stoi(part) > 255) return false;
    ++parts;
    if (dot == std::string::npos) break;
    pos = dot + 1;
  }
  return parts == 4;
}

namespace {

bool is_peer(const std::string& text) {
  const std::size_t colon = text.find(':');
  if (colon == std::string::npos) return is_ipv4(text);
  const std::string port = text.substr(colon + 1);
  if (port.empty() || port.size() > 5) return false;
  for (const char c : port) {
    if (c < '0' || c > '9') return false;
  }
  const int value = std::stoi(port);
  return is_ipv4(text.substr(0, colon)) && value > 0 && value < 65536;
}

// Values go into "-quoted attributes and element text: ' stays as it was (hil/common/text.hpp).
std::string escape(const std::string& text) {
  return common::xml_escape(text, false);
}

}  // namespace

void check(const NetworkOptions& options) {
  if (!is_ipv4(options.interface_address)) {
    throw std::invalid_argument("--interface '" + options.interface_address +
                                "' is not an IPv4 address (a.b.c.d)");
  }
  for (const auto& peer : options.peers) {
    if (!is_peer(peer)) {
      throw std::invalid_argument("--peer '" + peer + "' is not an IPv4 address (a.b.c.d[:port])");
    }
  }
  if (options.max_participant_index < 0 || options.max_participant_index > 119) {
    throw std::invalid_argument("max participant index must be 0..119");
  }
  if (options.lease_ms <= 0 || options.spdp_interval_ms <= 0 ||
      options.spdp_interval_ms >= options.lease_ms) {
    throw std::invalid_argument(
        "participant announcement period must be positive and below the lease");
  }
}

std::string config_xml(const NetworkOptions& options) {
  check(options);
  std::ostringstream x;
  x << "<CycloneDDS><Domain Id=\"any\">";
  x << "<General>";
  x << "<Interfaces><NetworkInterface address=\"" << options.interface_address
    << "\" multicast=\"false\"/></Interfaces>";
  x << "<AllowMulticast>false</AllowMulticast>";
  x << "<DontRoute>" << (options.interface_address.rfind("127.", 0) == 0 ? "true" : "false")
    << "</DontRoute>";
  x << "<Transport>udp</Transport>";
  x << "</General>";
  x << "<Discovery>";
  x << "<ParticipantIndex>auto</ParticipantIndex>";
  x << "<MaxAutoParticipantIndex>" << options.max_participant_index << "</MaxAutoParticipantIndex>";
  x << "<Peers>";
  x << "<Peer address=\"" << options.interface_address << "\"/>";
  for (const auto& peer : options.peers) {
    if (peer != options.interface_address) x << "<Peer address=\"" << escape(peer) << "\"/>";
  }
  x << "</Peers>";
  x << "<SPDPInterval>" << options.spdp_interval_ms << "ms</SPDPInterval>";
  x << "<LeaseDuration>" << options.lease_ms << "ms</LeaseDuration>";
  x << "</Discovery>";
  // A deleted writer waits at most this long for unacknowledged samples (default 1 s, per writer):
  // the final status is waited for explicitly, and a dead peer must not slow the exit.
  x << "<Internal><WriterLingerDuration>200ms</WriterLingerDuration></Internal>";
  x << "<SharedMemory><Enable>false</Enable></SharedMemory>";
  x << "<Tracing>";
  if (options.trace_file.empty()) {
    x << "<Category>fatal,error,warning</Category><OutputFile>stderr</OutputFile>";
  } else {
    const std::string what =
        options.trace_categories.empty() ? "config,discovery" : options.trace_categories;
    // A verbosity level (finest, fine, config, ...) or a list of categories (discovery,data,...).
    const bool level = what == "finest" || what == "finer" || what == "fine" || what == "config" ||
                       what == "info" || what == "warning" || what == "severe" || what == "none";
    x << (level ? "<Verbosity>" : "<Category>") << escape(what)
      << (level ? "</Verbosity>" : "</Category>") << "<OutputFile>" << escape(options.trace_file)
      << "</OutputFile>";
  }
  x << "</Tracing>";
  x << "</Domain></CycloneDDS>";
  return x.str();
}

}  // namespace hil::cyclone
