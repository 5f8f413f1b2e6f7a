// hil-shm-check: Fast DDS /dev/shm files before and after a test.
//   hil-shm-check snapshot FILE            write the names present now
//   hil-shm-check leftovers FILE [--remove] [--wait-s S]
//       print the files that are new since FILE and used by no live process (open or mapped);
//       polls up to S seconds (default 3) for them to go away (a concurrent run cleaning up after
//       itself); exit 1 if some are left (after removing them with --remove).
//   hil-shm-check free-domain SEED           print a domain id whose shared-memory ports are unused
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <set>
#include <string>
#include <thread>

#include "hil/launcher/supervisor.hpp"

namespace {

std::set<std::string> leftovers(const std::set<std::string>& before) {
  std::set<std::string> fresh;
  for (const auto& name : hil::launcher::dds_shm_files()) {
    if (before.count(name) == 0) fresh.insert(name);
  }
  if (fresh.empty()) return fresh;
  const auto used = hil::launcher::shm_files_in_use();
  std::set<std::string> left;
  for (const auto& name : fresh) {
    if (used.count(name) == 0 && used.count(hil::launcher::owner_segment(name)) == 0)
      left.insert(name);
  }
  return left;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s snapshot FILE | leftovers FILE [--remove] [--wait-s S]\n",
                 argv[0]);
    return 2;
  }
  const std::string command = argv[1];
  if (command == "free-domain") {  // free-domain SEED: a domain id no shared-memory port uses
    std::printf("%d\n", hil::launcher::pick_free_domain(std::stoull(argv[2])));
    return 0;
  }
  const std::string file = argv[2];
  if (command == "snapshot") {
    std::ofstream out(file);
    for (const auto& name : hil::launcher::dds_shm_files()) out << name << "\n";
    return out ? 0 : 1;
  }
  if (command != "leftovers") return 2;
  bool remove = false;
  double wait_s = 3.0;
  for (int i = 3; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--remove")
      remove = true;
    else if (arg == "--wait-s" && i + 1 < argc)
      wait_s = std::stod(argv[++i]);
  }
  std::set<std::string> before;
  {
    std::ifstream in(file);
    std::string line;
    while (std::getline(in, line)) before.insert(line);
  }
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(static_cast<long>(wait_s * 1000));
  auto left = leftovers(before);
  while (!left.empty() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    left = leftovers(before);
  }
  for (const auto& name : left) {
    std::printf("%s\n", name.c_str());
    if (remove) ::unlink(("/dev/shm/" + name).c_str());
  }
  return left.empty() ? 0 : 1;
}
