// hil-keystore: the DDS Security keystore of a run (docs/security.md), modelled on SROS2's. The
// `openssl` command does the cryptography (ECDSA P-256 keys, X.509 certificates, S/MIME
// signatures); this tool only lays out the files and writes the XML, the permissions from one
// table of who publishes and subscribes what (the contract of docs/topics.md).
//
//   hil-keystore create DIR [--protection encrypt|none]
//                                           identity CA, permissions CA, signed governance
//   hil-keystore enclave DIR NAME [--role ROLE] [--days N]
//                                           NAME's key, certificate (CN=NAME) and signed
//                                           permissions of ROLE (default: NAME)
//   hil-keystore governance DIR [--protection P]   rewrite and sign the governance
//   hil-keystore roles                      the permission table
//
// Layout: DIR/identity_ca.cert.pem, DIR/permissions_ca.cert.pem, DIR/governance.xml|.p7s,
// DIR/private/*_ca.key.pem (the CAs' keys: keep them off the rigs), DIR/enclaves/NAME/cert.pem,
// key.pem, permissions.xml|.p7s. A process started with --security DIR uses enclaves/<its name>.
#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "hil/common/names.hpp"
#include "hil/common/process.hpp"

extern char** environ;

namespace {

namespace topics = hil::common::topics;
namespace names = hil::common::names;

struct Grant {
  std::vector<std::string> publish, subscribe;
};

// Who may publish and subscribe what: the contract (docs/topics.md's table), one place. Every
// participant publishes its status and reads the run configuration, the control ticks and the
// statuses; the rest is its role's.
const std::map<std::string, Grant>& permission_table() {
  static const std::map<std::string, Grant> table = [] {
    const std::vector<std::string> common_reads = {topics::kRunConfig, topics::kControl,
                                                   topics::kStatus};
    auto with = [&](std::vector<std::string> publish, std::vector<std::string> reads) {
      Grant g;
      g.publish = std::move(publish);
      g.publish.push_back(topics::kStatus);
      g.subscribe = common_reads;
      g.subscribe.insert(g.subscribe.end(), reads.begin(), reads.end());
      return g;
    };
    std::map<std::string, Grant> t;
    t[names::kClock] = with({topics::kRunConfig, topics::kTick, topics::kControl}, {topics::kAck});
    t[names::kPlant] =
        with({topics::kPlantState, topics::kAck}, {topics::kActuatorOutput, topics::kTick});
    t[names::kActuator] =
        with({topics::kActuatorOutput, topics::kAck}, {topics::kActuatorCommand, topics::kTick});
    t[names::kController] =
        with({topics::kActuatorCommand, topics::kReference, topics::kDiagnostics, topics::kAck},
             {topics::kPlantState, topics::kTick});
    // The recorder reads everything; it acknowledges steps.
    t[names::kRecorder] = with({topics::kAck}, {"*"});
    // A watcher: reads everything, writes nothing at all.
    Grant monitor;
    monitor.subscribe = {"*"};
    t["monitor"] = monitor;
    return t;
  }();
  return table;
}

int fail(const std::string& message) {
  std::fprintf(stderr, "hil-keystore: %s\n", message.c_str());
  return hil::common::kExitFailure;
}

// Runs `openssl ARGS...` (the PATH's), its output to a log; true on exit 0.
bool openssl(const std::vector<std::string>& args, const std::string& log, std::string& error) {
  std::vector<std::string> all = {"openssl"};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0600);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, "openssl", &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    error = std::string("cannot run openssl: ") + std::strerror(rc) + " (apt install openssl)";
    return false;
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::string command;
    for (const auto& a : all) command += (command.empty() ? "" : " ") + a;
    error = "'" + command + "' failed (see " + log + ")";
    return false;
  }
  return true;
}

bool write_file(const std::string& path, const std::string& text, std::string& error) {
  std::ofstream out(path, std::ios::trunc);
  out << text;
  out.close();
  if (!out) {
    error = "cannot write " + path + ": " + std::strerror(errno);
    return false;
  }
  return true;
}

bool exists(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0;
}

bool make_dir(const std::string& path, mode_t mode, std::string& error) {
  if (::mkdir(path.c_str(), mode) == 0 || errno == EEXIST) return true;
  error = "cannot create " + path + ": " + std::strerror(errno);
  return false;
}

constexpr const char* kOrganisation = "hil-testbench";
constexpr const char* kDomains =
    "<domains><id_range><min>0</min><max>232</max></id_range></domains>";

// Authentication required, join access control, and discovery, liveliness and every topic's
// samples (submessage and payload) protected as `protection` says: encrypt (the default) or none
// (authentication and access control only, readable on the wire).
// docs/security.md says why encrypt is the default and what each costs.
std::string governance_xml(const std::string& protection) {
  // No "sign": with data_protection_kind SIGN, Fast DDS 2.9.1 fails to decode every sample ("Error
  // decoding encoded payload"), and a run never completes its first step (docs/security.md).
  const std::string kind = protection == "none" ? "NONE" : "ENCRYPT";
  return std::string(R"(<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      )") +
         kDomains + R"(
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>)" +
         kind + R"(</discovery_protection_kind>
      <liveliness_protection_kind>)" +
         kind + R"(</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>)" +
         kind + R"(</metadata_protection_kind>
          <data_protection_kind>)" +
         kind + R"(</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
)";
}

std::string topics_xml(const std::vector<std::string>& list) {
  std::string out;
  for (const auto& t : list) out += "<topic>" + t + "</topic>";
  return out;
}

std::string permissions_xml(const std::string& name, const Grant& grant, int days) {
  // Valid from a day ago (clock skew between machines) for `days` days, in UTC.
  char from[32], until[32];
  const std::time_t now = std::time(nullptr);
  const std::time_t start = now - 86400, end = now + static_cast<std::time_t>(days) * 86400;
  std::strftime(from, sizeof from, "%Y-%m-%dT%H:%M:%S", std::gmtime(&start));
  std::strftime(until, sizeof until, "%Y-%m-%dT%H:%M:%S", std::gmtime(&end));
  std::string rule = std::string("<allow_rule>") + kDomains;
  if (!grant.publish.empty()) {
    rule += "<publish><topics>" + topics_xml(grant.publish) + "</topics></publish>";
  }
  if (!grant.subscribe.empty()) {
    rule += "<subscribe><topics>" + topics_xml(grant.subscribe) + "</topics></subscribe>";
  }
  rule += "</allow_rule>";
  return std::string(R"(<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name=")") +
         name + R"(">
      <subject_name>CN=)" +
         name + ",O=" + kOrganisation + R"(</subject_name>
      <validity><not_before>)" +
         from + "</not_before><not_after>" + until +
         R"(</not_after></validity>
      )" +
         rule + R"(
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
)";
}

// S/MIME-signs `xml` with the permissions CA into `p7s`.
bool sign(const std::string& dir, const std::string& xml, const std::string& p7s,
          std::string& error) {
  return openssl(
      {"smime", "-sign", "-in", xml, "-text", "-out", p7s, "-signer",
       dir + "/permissions_ca.cert.pem", "-inkey", dir + "/private/permissions_ca.key.pem"},
      dir + "/openssl.log", error);
}

int governance(const std::string& dir, const std::string& protection) {
  std::string error;
  if (!write_file(dir + "/governance.xml", governance_xml(protection), error) ||
      !sign(dir, dir + "/governance.xml", dir + "/governance.p7s", error)) {
    return fail(error);
  }
  std::printf("%s/governance.p7s: protection %s, signed by the permissions CA\n", dir.c_str(),
              protection.c_str());
  return hil::common::kExitOk;
}

int create(const std::string& dir, const std::string& protection) {
  std::string error;
  if (exists(dir + "/identity_ca.cert.pem")) {
    return fail(dir + " is a keystore already (identity_ca.cert.pem exists): not overwritten");
  }
  if (!make_dir(dir, 0755, error) || !make_dir(dir + "/private", 0700, error) ||
      !make_dir(dir + "/enclaves", 0755, error)) {
    return fail(error);
  }
  // A CA that signs certificates and (the permissions CA) S/MIME documents.
  if (!write_file(dir + "/private/ca.cnf",
                  "[req]\ndistinguished_name = dn\nprompt = no\n[dn]\nO = hil-testbench\n"
                  "[v3_ca]\nbasicConstraints = critical, CA:true\n"
                  "keyUsage = critical, digitalSignature, keyCertSign, cRLSign\n",
                  error)) {
    return fail(error);
  }
  const std::string log = dir + "/openssl.log";
  for (const std::string ca : {"identity", "permissions"}) {
    const std::string key = dir + "/private/" + ca + "_ca.key.pem";
    if (!openssl({"ecparam", "-name", "prime256v1", "-genkey", "-noout", "-out", key}, log,
                 error) ||
        !openssl({"req", "-x509", "-new", "-key", key, "-sha256", "-days", "3650", "-subj",
                  std::string("/O=") + kOrganisation + "/CN=hil " + ca + " CA", "-config",
                  dir + "/private/ca.cnf", "-extensions", "v3_ca", "-out",
                  dir + "/" + ca + "_ca.cert.pem"},
                 log, error)) {
      return fail(error);
    }
  }
  if (const int status = governance(dir, protection); status != hil::common::kExitOk) {
    return status;
  }
  std::printf("%s: identity CA, permissions CA, governance\n", dir.c_str());
  return hil::common::kExitOk;
}

int enclave(const std::string& dir, const std::string& name, std::string role, int days) {
  if (role.empty()) role = name;
  const auto grant = permission_table().find(role);
  if (grant == permission_table().end()) {
    std::string known;
    for (const auto& [r, g] : permission_table()) known += (known.empty() ? "" : ", ") + r;
    return fail("unknown role '" + role + "' (known: " + known + ")");
  }
  // A participant's name (names::check's rule): it becomes a directory and a certificate's CN.
  if (name.empty() || name.size() > 31 ||
      name.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-.") !=
          std::string::npos ||
      name[0] == '.') {
    return fail("enclave name '" + name + "': 1 to 31 letters, digits, '_', '-', '.'");
  }
  if (!exists(dir + "/private/identity_ca.key.pem")) {
    return fail(dir + " is not a keystore with its CA keys (hil-keystore create " + dir + ")");
  }
  std::string error;
  const std::string e = dir + "/enclaves/" + name;
  const std::string log = dir + "/openssl.log";
  if (!make_dir(e, 0700, error) ||
      !openssl({"ecparam", "-name", "prime256v1", "-genkey", "-noout", "-out", e + "/key.pem"}, log,
               error) ||
      !openssl({"req", "-new", "-key", e + "/key.pem", "-subj",
                std::string("/O=") + kOrganisation + "/CN=" + name, "-out", e + "/request.csr"},
               log, error) ||
      !openssl({"x509", "-req", "-in", e + "/request.csr", "-CA", dir + "/identity_ca.cert.pem",
                "-CAkey", dir + "/private/identity_ca.key.pem", "-CAcreateserial", "-CAserial",
                dir + "/private/identity_ca.srl", "-days", std::to_string(days), "-sha256", "-out",
                e + "/cert.pem"},
               log, error) ||
      !write_file(e + "/permissions.xml", permissions_xml(name, grant->second, days), error) ||
      !sign(dir, e + "/permissions.xml", e + "/permissions.p7s", error)) {
    return fail(error);
  }
  ::unlink((e + "/request.csr").c_str());
  std::printf("%s: key, certificate (CN=%s) and permissions of role %s, valid %d days\n", e.c_str(),
              name.c_str(), role.c_str(), days);
  return hil::common::kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"hil-keystore: the DDS Security keystore of a run (docs/security.md)"};
  app.require_subcommand(1);
  std::string dir, name, role, protection = "encrypt";
  int days = 365;
  auto* create_cmd = app.add_subcommand("create", "identity CA, permissions CA, signed governance");
  create_cmd->add_option("DIR", dir, "the keystore (created)")->required();
  for (auto* cmd : {create_cmd}) {
    cmd->add_option("--protection", protection,
                    "discovery, liveliness and data: encrypt | none (docs/security.md)")
        ->check(CLI::IsMember({"encrypt", "none"}))
        ->capture_default_str();
  }
  auto* enclave_cmd =
      app.add_subcommand("enclave", "a participant's key, certificate and signed permissions");
  enclave_cmd->add_option("DIR", dir, "the keystore")->required();
  enclave_cmd->add_option("NAME", name, "the participant's name (clock, plant, ...)")->required();
  enclave_cmd->add_option("--role", role, "whose permissions (default: NAME)");
  enclave_cmd->add_option("--days", days, "validity of the certificate and permissions")
      ->check(CLI::Range(1, 36500))
      ->capture_default_str();
  auto* governance_cmd = app.add_subcommand("governance", "rewrite and sign the governance");
  governance_cmd->add_option("DIR", dir, "the keystore")->required();
  governance_cmd->add_option("--protection", protection, "encrypt | none (docs/security.md)")
      ->check(CLI::IsMember({"encrypt", "none"}))
      ->capture_default_str();
  auto* roles_cmd = app.add_subcommand("roles", "the permission table");
  if (const int status = hil::common::parse_command_line(app, argc, argv); status >= 0) {
    return status;
  }
  if (*create_cmd) return create(dir, protection);
  if (*enclave_cmd) return enclave(dir, name, role, days);
  if (*governance_cmd) return governance(dir, protection);
  if (*roles_cmd) {
    for (const auto& [r, g] : permission_table()) {
      std::string pub, sub;
      for (const auto& t : g.publish) pub += (pub.empty() ? "" : " ") + t;
      for (const auto& t : g.subscribe) sub += (sub.empty() ? "" : " ") + t;
      std::printf("%-10s publish: %s\n%-10s subscribe: %s\n", r.c_str(),
                  pub.empty() ? "-" : pub.c_str(), "", sub.c_str());
    }
  }
  return hil::common::kExitOk;
}
