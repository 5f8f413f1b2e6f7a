#include "hil/common/dds/transport.hpp"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <netinet/in.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>

#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastdds/rtps/common/Locator.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

namespace hil::common::dds {

namespace fdds = eprosima::fastdds::dds;
namespace frtps = eprosima::fastrtps::rtps;

namespace {

[[noreturn]] void fail(const TransportOptions& transport, const std::string& what) {
  throw std::runtime_error("transport profile '" + transport.profile + "': " + what);
}

bool is_ipv4(const std::string& text) {
  in_addr address{};
  return inet_pton(AF_INET, text.c_str(), &address) == 1;
}

bool is_loopback_ipv4(const std::string& text) {
  return text.rfind("127.", 0) == 0;
}

// The interface address must be one of this machine's: Fast DDS filters its whitelist against the
// local interfaces, and with nothing left ("All whitelist interfaces were filtered out") the
// participant opens no socket at all and waits forever, discovering nothing.
void require_local_address(const TransportOptions& transport, const std::string& address) {
  const std::vector<std::string> local = local_ipv4_addresses();
  if (local.empty()) return;  // cannot tell (getifaddrs failed): let Fast DDS decide
  for (const auto& candidate : local) {
    if (candidate == address) return;
  }
  std::string list;
  for (const auto& candidate : local) list += (list.empty() ? "" : ", ") + candidate;
  fail(transport, "--interface " + address +
                      " is not an address of this machine (its IPv4 addresses: " + list +
                      "); no socket could be opened on it");
}

struct HostPort {
  std::string host;
  std::uint32_t port = 0;  // 0: not given
};

// "a.b.c.d" or "a.b.c.d:port"; `option` names the flag in error messages.
HostPort parse_host_port(const TransportOptions& transport, const std::string& text,
                         const std::string& option, bool port_required) {
  HostPort result;
  const auto colon = text.rfind(':');
  result.host = colon == std::string::npos ? text : text.substr(0, colon);
  if (!is_ipv4(result.host)) {
    fail(transport, option + " '" + text + "' is not an IPv4 address (a.b.c.d" +
                        (port_required ? ":port)" : "[:port])"));
  }
  if (colon == std::string::npos) {
    if (port_required) {
      fail(transport, option + " '" + text + "' has no port (expected a.b.c.d:port)");
    }
    return result;
  }
  const std::string port_text = text.substr(colon + 1);
  char* end = nullptr;
  const long port = std::strtol(port_text.c_str(), &end, 10);
  if (port_text.empty() || end == nullptr || *end != '\0' || port < 1 || port > 65535) {
    fail(transport, option + " '" + text + "' has a bad port (1..65535)");
  }
  result.port = static_cast<std::uint32_t>(port);
  return result;
}

frtps::Locator_t udp_locator(const std::string& address, std::uint32_t port = 0) {
  frtps::Locator_t locator;
  locator.kind = LOCATOR_KIND_UDPv4;
  eprosima::fastrtps::rtps::IPLocator::setIPv4(locator, address);
  locator.port = port;
  return locator;
}

std::shared_ptr<eprosima::fastdds::rtps::UDPv4TransportDescriptor> udp_transport(
    const std::string& interface_address) {
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  udp->interfaceWhiteList = {interface_address};
  udp->maxInitialPeersRange = kMaxInitialPeersRange;
  return udp;
}

}  // namespace

std::vector<std::string> local_ipv4_addresses() {
  std::vector<std::string> addresses;
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return addresses;
  for (const ifaddrs* entry = list; entry != nullptr; entry = entry->ifa_next) {
    if (entry->ifa_addr == nullptr || entry->ifa_addr->sa_family != AF_INET) continue;
    char text[INET_ADDRSTRLEN] = {};
    const auto* address = reinterpret_cast<const sockaddr_in*>(entry->ifa_addr);
    if (inet_ntop(AF_INET, &address->sin_addr, text, sizeof text) != nullptr) {
      addresses.emplace_back(text);
    }
  }
  freeifaddrs(list);
  return addresses;
}

void add_transport_extra_options(CLI::App& app, TransportExtras& extras) {
  app.add_option("--peer", extras.peers,
                 "lan profile: unicast discovery peer a.b.c.d[:port] (repeatable)");
  app.add_flag("--shm", extras.shm,
               "loopback profile: also Fast DDS's shared-memory transport (off by default: "
               "Fast DDS 2.9.1 can leave a participant deaf, docs/transports.md)");
  app.add_flag("--no-shm", extras.no_shm,
               "loopback profile: UDPv4 on 127.0.0.1 only (the default; overrides --shm)");
  app.add_option("--security", extras.security,
                 "DDS Security from this keystore (hil-keystore create / enclave; "
                 "docs/security.md): authenticated, access-controlled, encrypted");
}

TransportOptions transport_from(const hil::common::CommonOptions& options,
                                const TransportExtras& extras) {
  TransportOptions transport;
  transport.profile = options.transport;
  transport.interface_address = options.interface_address;
  transport.discovery_server = options.discovery_server;
  transport.peers = extras.peers;
  transport.shared_memory = extras.shm && !extras.no_shm;
  if (extras.no_data_sharing) transport.data_sharing = false;
  transport.security_dir = extras.security;
  return transport;
}

namespace {

// The keystore's files, checked here so that a bad one is named (Fast DDS's plugins only say that
// the participant could not be created): each readable; the certificate signed by the identity CA
// and within its validity; the key the certificate's; the governance and the permissions signed
// by the permissions CA.
std::string openssl_error() {
  const unsigned long code = ERR_get_error();
  if (code == 0) return "";
  char text[256];
  ERR_error_string_n(code, text, sizeof text);
  ERR_clear_error();
  return std::string(": ") + text;
}

X509* read_certificate(const std::string& path) {
  FILE* file = std::fopen(path.c_str(), "r");
  if (file == nullptr) throw SecurityError("cannot read " + path + ": " + std::strerror(errno));
  X509* cert = PEM_read_X509(file, nullptr, nullptr, nullptr);
  std::fclose(file);
  if (cert == nullptr) throw SecurityError(path + ": not a PEM certificate" + openssl_error());
  return cert;
}

void check_signed(const std::string& path, X509* ca) {
  BIO* in = BIO_new_file(path.c_str(), "r");
  if (in == nullptr) throw SecurityError("cannot read " + path + openssl_error());
  BIO* content = nullptr;
  PKCS7* p7 = SMIME_read_PKCS7(in, &content);
  bool ok = false;
  std::string why;
  if (p7 == nullptr) {
    why = "not an S/MIME signed document" + openssl_error();
  } else {
    X509_STORE* store = X509_STORE_new();
    X509_STORE_add_cert(store, ca);
    BIO* out = BIO_new(BIO_s_mem());
    ok = PKCS7_verify(p7, nullptr, store, content, out, PKCS7_TEXT) == 1;
    if (!ok) why = "its signature does not verify against the permissions CA" + openssl_error();
    BIO_free(out);
    X509_STORE_free(store);
    PKCS7_free(p7);
  }
  BIO_free(content);
  BIO_free(in);
  if (!ok) throw SecurityError(path + ": " + why + " (tampered with, or signed by another CA?)");
}

void check_keystore(const std::string& dir, const std::string& enclave) {
  X509* identity_ca = read_certificate(dir + "/identity_ca.cert.pem");
  X509* permissions_ca = nullptr;
  X509* cert = nullptr;
  EVP_PKEY* key = nullptr;
  try {
    permissions_ca = read_certificate(dir + "/permissions_ca.cert.pem");
    const std::string cert_path = enclave + "/cert.pem";
    cert = read_certificate(cert_path);
    if (X509_cmp_current_time(X509_get0_notAfter(cert)) <= 0) {
      throw SecurityError(cert_path +
                          ": the certificate has expired (make a new one: "
                          "hil-keystore enclave)");
    }
    if (X509_cmp_current_time(X509_get0_notBefore(cert)) >= 0) {
      throw SecurityError(cert_path + ": the certificate is not valid yet (clock skew?)");
    }
    EVP_PKEY* ca_key = X509_get0_pubkey(identity_ca);
    if (ca_key == nullptr || X509_verify(cert, ca_key) != 1) {
      ERR_clear_error();
      throw SecurityError(cert_path + ": not signed by this keystore's identity CA (" + dir +
                          "/identity_ca.cert.pem)");
    }
    const std::string key_path = enclave + "/key.pem";
    FILE* file = std::fopen(key_path.c_str(), "r");
    if (file == nullptr) {
      throw SecurityError("cannot read " + key_path + ": " + std::strerror(errno));
    }
    key = PEM_read_PrivateKey(file, nullptr, nullptr, nullptr);
    std::fclose(file);
    if (key == nullptr) throw SecurityError(key_path + ": not a PEM private key" + openssl_error());
    if (X509_check_private_key(cert, key) != 1) {
      ERR_clear_error();
      throw SecurityError(key_path + ": this key does not match the certificate " + cert_path);
    }
    check_signed(dir + "/governance.p7s", permissions_ca);
    check_signed(enclave + "/permissions.p7s", permissions_ca);
  } catch (...) {
    EVP_PKEY_free(key);
    X509_free(cert);
    X509_free(permissions_ca);
    X509_free(identity_ca);
    throw;
  }
  EVP_PKEY_free(key);
  X509_free(cert);
  X509_free(permissions_ca);
  X509_free(identity_ca);
}

// The security plugins' properties (Fast DDS's built-in PKI-DH, Access-Permissions, AES-GCM-GMAC)
// from a keystore.
void add_security(fdds::DomainParticipantQos& qos, const std::string& dir,
                  const std::string& participant_name) {
  const std::string enclave = dir + "/enclaves/" + participant_name;
  const std::vector<std::pair<const char*, std::string>> files = {
      {"dds.sec.auth.builtin.PKI-DH.identity_ca", dir + "/identity_ca.cert.pem"},
      {"dds.sec.auth.builtin.PKI-DH.identity_certificate", enclave + "/cert.pem"},
      {"dds.sec.auth.builtin.PKI-DH.private_key", enclave + "/key.pem"},
      {"dds.sec.access.builtin.Access-Permissions.permissions_ca",
       dir + "/permissions_ca.cert.pem"},
      {"dds.sec.access.builtin.Access-Permissions.governance", dir + "/governance.p7s"},
      {"dds.sec.access.builtin.Access-Permissions.permissions", enclave + "/permissions.p7s"},
  };
  for (const auto& [property, path] : files) {
    if (::access(path.c_str(), R_OK) != 0) {
      throw SecurityError("--security " + dir + ": cannot read " + path + " (" +
                          std::strerror(errno) + "): the participant '" + participant_name +
                          "' needs an enclave (hil-keystore enclave " + dir + " " +
                          participant_name + ")");
    }
  }
  check_keystore(dir, enclave);
  // Fast DDS wants "file://" and an absolute path.
  char resolved[PATH_MAX];
  if (::realpath(dir.c_str(), resolved) == nullptr) {
    throw SecurityError("--security " + dir + ": " + std::strerror(errno));
  }
  const std::string root = resolved;
  auto& props = qos.properties().properties();
  props.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
  props.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
  props.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
  for (const auto& [property, path] : files) {
    props.emplace_back(property, "file://" + root + path.substr(dir.size()));
  }
}

}  // namespace

fdds::DomainParticipantQos participant_qos(const TransportOptions& transport,
                                           const std::string& participant_name) {
  if (transport.profile != kLoopbackProfile && transport.profile != kLanProfile &&
      transport.profile != kDiscoveryServerProfile) {
    throw std::runtime_error("unknown transport profile '" + transport.profile +
                             "' (expected loopback, lan or discovery-server)");
  }
  if (transport.lease_ms <= 0 || transport.announcement_ms <= 0 ||
      transport.announcement_ms >= transport.lease_ms) {
    fail(transport, "participant announcement period must be positive and below the lease");
  }
  // Fast DDS turns a SIMPLE participant into a discovery-server client when this is set, which
  // would make a loopback or lan participant talk to whatever server it names.
  if (transport.profile != kDiscoveryServerProfile &&
      std::getenv("ROS_DISCOVERY_SERVER") != nullptr) {
    fail(transport,
         "the environment variable ROS_DISCOVERY_SERVER is set and would override the profile's "
         "discovery; unset it or use --transport discovery-server");
  }

  // Starts from the library default (never a default-constructed QoS), then sets every transport
  // field explicitly; nothing is left to the built-in
  // transports (UDP multicast on every interface) or to XML profiles.
  fdds::DomainParticipantQos qos = fdds::PARTICIPANT_QOS_DEFAULT;
  qos.name(participant_name);
  if (!transport.security_dir.empty()) {
    if (transport.profile == kDiscoveryServerProfile) {
      // Tried: secure clients never discovered each other through a secure Fast DDS 2.9.1
      // discovery server (docs/security.md). Refused rather than a run that waits and times out.
      throw SecurityError(
          "--security with the discovery-server profile: not supported (secure "
          "clients do not discover each other through a Fast DDS 2.9.1 discovery "
          "server here; use --transport lan, docs/security.md)");
    }
    add_security(qos, transport.security_dir, participant_name);
  }
  qos.transport().use_builtin_transports = false;
  qos.transport().user_transports.clear();
  auto& builtin = qos.wire_protocol().builtin;
  builtin.metatrafficMulticastLocatorList.clear();
  builtin.metatrafficUnicastLocatorList.clear();
  builtin.initialPeersList.clear();
  builtin.avoid_builtin_multicast = true;
  builtin.use_WriterLivelinessProtocol = true;
  qos.wire_protocol().default_multicast_locator_list.clear();
  qos.wire_protocol().default_unicast_locator_list.clear();  // each transport's own: SHM + UDP
  auto& discovery = builtin.discovery_config;
  discovery.leaseDuration = eprosima::fastrtps::Duration_t(
      transport.lease_ms / 1000, static_cast<std::uint32_t>((transport.lease_ms % 1000) * 1000000));
  discovery.leaseDuration_announcementperiod = eprosima::fastrtps::Duration_t(
      transport.announcement_ms / 1000,
      static_cast<std::uint32_t>((transport.announcement_ms % 1000) * 1000000));

  if (transport.profile == kLoopbackProfile) {
    if (transport.shared_memory) {
      auto shm = std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>();
      // A write to the port of a process that died blocks for this long before Fast DDS declares
      // the port dead (default 1000 ms): it delayed a node's notice of a killed peer past 1 s.
      // 250 ms stays well above a busy but live reader's response time on a loaded 2-core machine.
      shm->healthy_check_timeout_ms(250);
      qos.transport().user_transports.push_back(shm);
    }
    qos.transport().user_transports.push_back(udp_transport("127.0.0.1"));
    discovery.discoveryProtocol = frtps::DiscoveryProtocol_t::SIMPLE;
    // Discovery (metatraffic) always runs over UDP on 127.0.0.1; user data prefers SHM.
    builtin.metatrafficUnicastLocatorList.push_back(udp_locator("127.0.0.1"));
    builtin.initialPeersList.push_back(udp_locator("127.0.0.1"));
    return qos;
  }

  if (transport.profile == kLanProfile) {
    if (transport.interface_address.empty()) {
      fail(transport, "--interface is required (IPv4 address of the interface to use)");
    }
    if (!is_ipv4(transport.interface_address)) {
      fail(transport, "--interface '" + transport.interface_address + "' is not an IPv4 address");
    }
    require_local_address(transport, transport.interface_address);
    qos.transport().user_transports.push_back(udp_transport(transport.interface_address));
    discovery.discoveryProtocol = frtps::DiscoveryProtocol_t::SIMPLE;
    builtin.metatrafficUnicastLocatorList.push_back(udp_locator(transport.interface_address));
    builtin.initialPeersList.push_back(udp_locator(transport.interface_address));
    for (const auto& peer : transport.peers) {
      const HostPort parsed = parse_host_port(transport, peer, "--peer", false);
      builtin.initialPeersList.push_back(udp_locator(parsed.host, parsed.port));
    }
    return qos;
  }

  // discovery-server: a client of server id 0 at host:port.
  if (transport.discovery_server.empty()) {
    fail(transport, "--discovery-server is required (a.b.c.d:port)");
  }
  const HostPort server =
      parse_host_port(transport, transport.discovery_server, "--discovery-server", true);
  std::string interface_address = transport.interface_address;
  if (interface_address.empty()) {
    if (!is_loopback_ipv4(server.host)) {
      fail(transport, "--interface is required when the server (" + transport.discovery_server +
                          ") is not on 127.0.0.0/8");
    }
    interface_address = "127.0.0.1";
  }
  if (!is_ipv4(interface_address)) {
    fail(transport, "--interface '" + interface_address + "' is not an IPv4 address");
  }
  require_local_address(transport, interface_address);
  qos.transport().user_transports.push_back(udp_transport(interface_address));
  discovery.discoveryProtocol = frtps::DiscoveryProtocol_t::CLIENT;
  builtin.metatrafficUnicastLocatorList.push_back(udp_locator(interface_address));
  eprosima::fastdds::rtps::RemoteServerAttributes remote;
  if (!eprosima::fastdds::rtps::get_server_client_default_guidPrefix(0, remote.guidPrefix)) {
    fail(transport, "cannot compute the GUID prefix of discovery server id 0");
  }
  remote.metatrafficUnicastLocatorList.push_back(udp_locator(server.host, server.port));
  discovery.m_DiscoveryServers.push_back(remote);
  return qos;
}

std::string describe(const TransportOptions& transport) {
  std::ostringstream out;
  out << "transport '" << transport.profile << "': ";
  if (transport.profile == kLoopbackProfile) {
    out << (transport.shared_memory ? "shared memory + " : "")
        << "UDPv4 on 127.0.0.1, unicast discovery to 127.0.0.1 (participant ids 0.."
        << kMaxInitialPeersRange - 1 << ")";
  } else if (transport.profile == kLanProfile) {
    out << "UDPv4 on " << transport.interface_address << ", unicast discovery to "
        << transport.interface_address;
    for (const auto& peer : transport.peers) {
      out << ", " << peer;
    }
  } else {
    out << "UDPv4 on "
        << (transport.interface_address.empty() ? "127.0.0.1" : transport.interface_address)
        << ", discovery-server client of " << transport.discovery_server;
  }
  out << ", no multicast, participant lease " << transport.lease_ms << " ms";
  if (!transport.security_dir.empty()) {
    out << ", DDS Security (keystore " << transport.security_dir << ")";
  }
  return out.str();
}

}  // namespace hil::common::dds
