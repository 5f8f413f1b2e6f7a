// Transport profiles and the participant factory. Creates participants: run inside `unshare -n`.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include "hil/PlantStatePubSubTypes.h"
#include "hil/common/dds/all.hpp"

namespace hdds = hil::common::dds;
namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::rtps::IPLocator;

namespace {

hdds::TransportOptions profile(const std::string& name) {
  hdds::TransportOptions transport;
  transport.profile = name;
  return transport;
}

// The message of the std::runtime_error `make` throws, or "" if it does not throw.
template <class F>
std::string error_of(F make) {
  try {
    make();
  } catch (const std::runtime_error& error) {
    return error.what();
  }
  return "";
}

// Local addresses of every UDP socket of this network namespace, from /proc/net/udp (hex, as the
// kernel prints them: 0100007F is 127.0.0.1). Inside `unshare -n` these are only ours.
// The local addresses of this process's own UDP sockets: /proc/net/udp lists every socket of the
// network namespace (a test running beside this one would be blamed), so only the lines whose
// inode is one of this process's descriptors count.
std::vector<std::string> udp_local_addresses() {
  std::set<std::string> inodes;
  for (const auto& entry : std::filesystem::directory_iterator("/proc/self/fd")) {
    std::error_code ec;
    const std::string target = std::filesystem::read_symlink(entry.path(), ec).string();
    if (!ec && target.rfind("socket:[", 0) == 0) {
      inodes.insert(target.substr(8, target.size() - 9));
    }
  }
  std::ifstream table("/proc/net/udp");
  std::vector<std::string> addresses;
  std::string line;
  std::getline(table, line);  // header
  while (std::getline(table, line)) {
    std::istringstream fields(line);
    std::string slot, local, remote, state, queues, timer, retransmits, uid, timeout, inode;
    fields >> slot >> local >> remote >> state >> queues >> timer >> retransmits >> uid >>
        timeout >> inode;
    if (inodes.count(inode) != 0u) addresses.push_back(local.substr(0, local.find(':')));
  }
  return addresses;
}

}  // namespace

TEST(dds_transport, LoopbackQosHasNoMulticastAndOnlyLoopbackLocators) {
  auto transport = profile("loopback");
  transport.shared_memory = true;  // --shm: both transports
  const auto qos = hdds::participant_qos(transport, "t");
  EXPECT_FALSE(qos.transport().use_builtin_transports);
  ASSERT_EQ(qos.transport().user_transports.size(), 2u);
  EXPECT_NE(std::dynamic_pointer_cast<eprosima::fastdds::rtps::SharedMemTransportDescriptor>(
                qos.transport().user_transports[0]),
            nullptr);
  auto udp = std::dynamic_pointer_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(
      qos.transport().user_transports[1]);
  ASSERT_NE(udp, nullptr);
  EXPECT_EQ(udp->interfaceWhiteList, std::vector<std::string>{"127.0.0.1"});
  EXPECT_GE(udp->maxInitialPeersRange, 12u);
  const auto& builtin = qos.wire_protocol().builtin;
  EXPECT_TRUE(builtin.metatrafficMulticastLocatorList.empty());
  EXPECT_TRUE(qos.wire_protocol().default_multicast_locator_list.empty());
  ASSERT_EQ(builtin.metatrafficUnicastLocatorList.size(), 1u);
  EXPECT_EQ(IPLocator::ip_to_string(*builtin.metatrafficUnicastLocatorList.begin()), "127.0.0.1");
  ASSERT_EQ(builtin.initialPeersList.size(), 1u);
  EXPECT_EQ(IPLocator::ip_to_string(*builtin.initialPeersList.begin()), "127.0.0.1");
  EXPECT_EQ(builtin.discovery_config.leaseDuration.seconds, 3);
  EXPECT_EQ(qos.name().to_string(), "t");
}

TEST(dds_transport, LoopbackWithoutSharedMemoryIsUdpOnly) {
  auto transport = profile("loopback");
  EXPECT_FALSE(transport.shared_memory) << "shared memory is opt-in (--shm)";
  const auto qos = hdds::participant_qos(transport, "t");
  ASSERT_EQ(qos.transport().user_transports.size(), 1u);
  EXPECT_NE(std::dynamic_pointer_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(
                qos.transport().user_transports[0]),
            nullptr);
}

TEST(dds_transport, LanQosUsesTheInterfaceAndThePeers) {
  auto transport = profile("lan");
  transport.interface_address = "127.0.0.1";
  transport.peers = {"127.0.0.2", "127.0.0.3:7412"};
  const auto qos = hdds::participant_qos(transport, "t");
  ASSERT_EQ(qos.transport().user_transports.size(), 1u);  // no shared memory
  const auto& builtin = qos.wire_protocol().builtin;
  EXPECT_TRUE(builtin.metatrafficMulticastLocatorList.empty());
  ASSERT_EQ(builtin.initialPeersList.size(), 3u);
  auto peer = builtin.initialPeersList.begin();
  EXPECT_EQ(IPLocator::ip_to_string(*peer), "127.0.0.1");
  ++peer;
  EXPECT_EQ(IPLocator::ip_to_string(*peer), "127.0.0.2");
  EXPECT_EQ(peer->port, 0u);
  ++peer;
  EXPECT_EQ(peer->port, 7412u);
}

TEST(dds_transport, DiscoveryServerQosIsAClientOfTheServer) {
  auto transport = profile("discovery-server");
  transport.discovery_server = "127.0.0.1:11811";
  const auto qos = hdds::participant_qos(transport, "t");
  const auto& discovery = qos.wire_protocol().builtin.discovery_config;
  EXPECT_EQ(discovery.discoveryProtocol, eprosima::fastrtps::rtps::DiscoveryProtocol_t::CLIENT);
  ASSERT_EQ(discovery.m_DiscoveryServers.size(), 1u);
  const auto& server = *discovery.m_DiscoveryServers.begin();
  ASSERT_EQ(server.metatrafficUnicastLocatorList.size(), 1u);
  EXPECT_EQ(server.metatrafficUnicastLocatorList.begin()->port, 11811u);
  EXPECT_TRUE(qos.wire_protocol().builtin.metatrafficMulticastLocatorList.empty());
}

TEST(dds_transport, RejectsBadProfilesAndAddressesWithClearMessages) {
  EXPECT_NE(error_of([] {
              hdds::participant_qos(profile("carrier-pigeon"), "t");
            }).find("unknown transport profile 'carrier-pigeon'"),
            std::string::npos);
  EXPECT_NE(error_of([] { hdds::participant_qos(profile("lan"), "t"); }).find("--interface"),
            std::string::npos);
  auto lan = profile("lan");
  lan.interface_address = "eth0";
  EXPECT_NE(error_of([&] { hdds::participant_qos(lan, "t"); }).find("'lan': --interface 'eth0'"),
            std::string::npos);
  lan.interface_address = "127.0.0.1";
  lan.peers = {"10.0.0.300"};
  EXPECT_NE(error_of([&] { hdds::participant_qos(lan, "t"); }).find("--peer '10.0.0.300'"),
            std::string::npos);
  auto server = profile("discovery-server");
  server.discovery_server = "127.0.0.1";
  EXPECT_NE(error_of([&] { hdds::participant_qos(server, "t"); }).find("has no port"),
            std::string::npos);
  server.discovery_server = "10.1.2.3:11811";
  EXPECT_NE(error_of([&] { hdds::participant_qos(server, "t"); }).find("--interface is required"),
            std::string::npos);
  // The factory itself rejects the same way, and a bad domain id.
  EXPECT_NE(error_of([] { hdds::Participant p(profile("wifi"), 1, "t"); }).find("'wifi'"),
            std::string::npos);
  EXPECT_NE(
      error_of([] { hdds::Participant p(profile("loopback"), 233, "t"); }).find("domain id 233"),
      std::string::npos);
}

// Fast DDS filters the interface whitelist against this machine's addresses; with nothing left it
// opens no socket and the participant silently discovers nothing. The profiles refuse that.
TEST(dds_transport, InterfaceMustBeAnAddressOfThisMachine) {
  const auto local = hdds::local_ipv4_addresses();
  EXPECT_NE(std::find(local.begin(), local.end(), "127.0.0.1"), local.end());  // lo is up
  auto lan = profile("lan");
  lan.interface_address = "192.0.2.1";  // TEST-NET-1, never assigned here
  const std::string message = error_of([&] { hdds::participant_qos(lan, "t"); });
  EXPECT_NE(message.find("'lan': --interface 192.0.2.1 is not an address of this machine"),
            std::string::npos)
      << message;
  EXPECT_NE(message.find("127.0.0.1"), std::string::npos) << message;  // lists the local ones
  lan.interface_address = "0.0.0.0";                                   // would be every interface
  EXPECT_NE(error_of([&] { hdds::participant_qos(lan, "t"); }).find("not an address of this"),
            std::string::npos);
  lan.interface_address = "127.0.0.1";
  EXPECT_EQ(error_of([&] { hdds::participant_qos(lan, "t"); }), "");
  auto server = profile("discovery-server");
  server.discovery_server = "192.0.2.2:11811";
  server.interface_address = "192.0.2.1";
  EXPECT_NE(error_of([&] {
              hdds::participant_qos(server, "t");
            }).find("'discovery-server': --interface 192.0.2.1 is not an address"),
            std::string::npos);
  lan.interface_address = "192.0.2.1";
  EXPECT_NE(error_of([&] {
              hdds::Participant p(lan, hdds::domain_id_for_this_process(), "t");
            }).find("not an address of this machine"),
            std::string::npos);
}

TEST(dds_transport, FactoryCreatesEveryProfile) {
  const int domain = hdds::domain_id_for_this_process();
  {
    auto transport = profile("loopback");
    transport.shared_memory = true;
    hdds::Participant p(transport, domain, "loopback-shm");
    EXPECT_NE(p.native(), nullptr);
    EXPECT_EQ(p.guid_prefix().size(), 35u);  // 12 bytes as "xx." x 12 minus the last dot
  }
  {
    auto transport = profile("loopback");
    transport.shared_memory = false;
    hdds::Participant p(transport, domain, "loopback-udp");
    EXPECT_NE(p.native(), nullptr);
  }
  {
    auto transport = profile("lan");
    transport.interface_address = "127.0.0.1";
    hdds::Participant p(transport, domain, "lan");
    EXPECT_NE(p.native(), nullptr);
  }
  {
    auto transport = profile("discovery-server");
    transport.discovery_server = "127.0.0.1:11811";  // no server running: creation still works
    hdds::Participant p(transport, domain, "ds-client");
    EXPECT_NE(p.native(), nullptr);
  }
}

TEST(dds_transport, TransportFromCommonOptions) {
  hil::common::CommonOptions options;
  options.transport = "lan";
  options.interface_address = "192.168.1.5";
  hdds::TransportExtras extras;
  extras.peers = {"192.168.1.6"};
  const auto transport = hdds::transport_from(options, extras);
  EXPECT_EQ(transport.profile, "lan");
  EXPECT_EQ(transport.interface_address, "192.168.1.5");
  EXPECT_EQ(transport.peers, extras.peers);
  EXPECT_FALSE(transport.shared_memory) << "shared memory is opt-in";
  extras.shm = true;
  EXPECT_TRUE(hdds::transport_from(options, extras).shared_memory) << "--shm";
  extras.no_shm = true;
  EXPECT_FALSE(hdds::transport_from(options, extras).shared_memory) << "--no-shm wins";
  EXPECT_NE(hdds::describe(transport).find("no multicast"), std::string::npos);
}

TEST(dds_transport, LoopbackParticipantOpensOnlyLoopbackSockets) {
  hdds::Participant p(profile("loopback"), hdds::domain_id_for_this_process(), "sockets");
  auto writer = p.make_writer<hil::PlantState, hil::PlantStatePubSubType>("hil/plant/state",
                                                                          hdds::per_step_qos());
  const auto addresses = udp_local_addresses();
  EXPECT_FALSE(addresses.empty());
  for (const auto& address : addresses) {
    EXPECT_EQ(address, "0100007F") << "a UDP socket is bound to a non-loopback address";
  }
}

TEST(dds_transport, DomainIdsPerRunStayInRange) {
  EXPECT_EQ(hdds::domain_id_for_seed(0), 1);
  EXPECT_EQ(hdds::domain_id_for_seed(199), 200);
  EXPECT_EQ(hdds::domain_id_for_seed(200), 1);
  const int mine = hdds::domain_id_for_this_process();
  EXPECT_GE(mine, 1);
  EXPECT_LE(mine, 200);
}

// Participant ids are handed out in turn (domain.hpp): a freed id is not reused at once, which
// with Fast DDS 2.9.1's shared-memory transport cut a new participant off from its predecessor's
// writers.
TEST(dds_transport, ParticipantIdsAreHandedOutInTurnAndNotReusedAtOnce) {
  const int domain = hdds::domain_id_for_this_process();  // leased: no other process uses it
  auto a = hdds::lease_participant_id(domain, 3);
  auto b = hdds::lease_participant_id(domain, 3);
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  EXPECT_EQ(b->id(), (a->id() + 1) % 3);
  const int freed = a->id();
  a.reset();
  auto c = hdds::lease_participant_id(domain, 3);
  ASSERT_NE(c, nullptr);
  EXPECT_NE(c->id(), freed) << "an id freed a moment ago was handed out again";
  EXPECT_EQ(c->id(), (b->id() + 1) % 3);
  auto d = hdds::lease_participant_id(domain, 3);  // the freed one: the only one left
  ASSERT_NE(d, nullptr);
  EXPECT_EQ(d->id(), freed);
  EXPECT_EQ(hdds::lease_participant_id(domain, 3), nullptr) << "all 3 ids are held";
}

TEST(dds_transport, LoopbackParticipantsTakeTheLeasedIds) {
  const int domain = hdds::domain_id_for_this_process();
  auto shm = profile("loopback");
  shm.shared_memory = true;  // the ids are leased where a port is a shared-memory segment
  auto first = std::make_unique<hdds::Participant>(shm, domain, "first");
  auto second = std::make_unique<hdds::Participant>(shm, domain, "second");
  const auto id = [](const hdds::Participant& p) {
    return p.native()->get_qos().wire_protocol().participant_id;
  };
  const int ids = static_cast<int>(hdds::kMaxInitialPeersRange);
  EXPECT_EQ(id(*second), (id(*first) + 1) % ids);
  const int freed = id(*first);
  first.reset();
  hdds::Participant third(shm, domain, "third");
  EXPECT_NE(id(third), freed);
  EXPECT_EQ(id(third), (id(*second) + 1) % ids);
}
