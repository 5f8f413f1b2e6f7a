// Removes the Fast DDS /dev/shm files (fastrtps_*, sem.fastrtps_*, fast_datasharing_*) that
// appeared during a test and that no other live process still has mapped or open: what a child
// killed with SIGKILL leaves behind. Files of concurrent runs are in use and stay. Run it after
// this process's own participants are deleted (its own stale mappings of the child's files are
// ignored). What it removes is printed (not failed: see the destructor).
#pragma once

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace hil::testing {

class ShmJanitor {
 public:
  ShmJanitor() : before_(fastdds_files()) {}
  ~ShmJanitor() {
    std::vector<std::string> removed;
    clean(&removed);
    // Reported, not failed: with ctest -j 2 the files of another test's processes (Fast DDS 2.9.1
    // leaves port files and lock files behind even after a clean delete, when the last users of a
    // port close it at the same moment) cannot be told apart from this test's own, and a strict
    // janitor failed 1 of 3 fresh-clone CI runs that way. scripts/test.sh's check after the whole
    // suite is the one that fails a run for a leak.
    if (!removed.empty()) {
      std::string names;
      for (const auto& name : removed) names += " " + name;
      std::printf("shm janitor: removed %zu Fast DDS file(s)%s:%s\n", removed.size(),
                  allow_leftovers_ ? " (the test killed a process)" : "", names.c_str());
    }
  }
  // The test kills a process on purpose (SIGKILL): what it leaves is expected, and removed.
  void allow_leftovers() { allow_leftovers_ = true; }
  ShmJanitor(const ShmJanitor&) = delete;
  ShmJanitor& operator=(const ShmJanitor&) = delete;

  static std::set<std::string> fastdds_files() {
    std::set<std::string> names;
    std::error_code error;
    for (const auto& entry : std::filesystem::directory_iterator("/dev/shm", error)) {
      const std::string name = entry.path().filename().string();
      if (name.rfind("fastrtps_", 0) == 0 || name.rfind("sem.fastrtps_", 0) == 0 ||
          name.rfind("fast_datasharing_", 0) == 0) {
        names.insert(name);
      }
    }
    return names;
  }

  // Returns the number of files removed (their names in `names`, if given).
  std::size_t clean(std::vector<std::string>* names = nullptr) {
    const std::set<std::string> in_use = used_by_other_processes();
    std::size_t removed = 0;
    for (const auto& name : fastdds_files()) {
      if (before_.count(name) == 0 && in_use.count(name) == 0) {
        std::error_code error;
        if (std::filesystem::remove("/dev/shm/" + name, error)) {
          ++removed;
          if (names != nullptr) names->push_back(name);
        }
      }
    }
    return removed;
  }

 private:
  static std::set<std::string> used_by_other_processes() {
    std::set<std::string> used;
    const std::string self = std::to_string(getpid());
    std::error_code error;
    for (const auto& process : std::filesystem::directory_iterator("/proc", error)) {
      const std::string pid = process.path().filename().string();
      if (pid.find_first_not_of("0123456789") != std::string::npos || pid == self) continue;
      std::ifstream maps(process.path() / "maps");
      std::string line;
      while (std::getline(maps, line)) {
        const auto at = line.find("/dev/shm/");
        if (at != std::string::npos) used.insert(line.substr(at + 9, line.find(' ', at) - at - 9));
      }
      std::error_code fd_error;
      for (const auto& fd : std::filesystem::directory_iterator(process.path() / "fd", fd_error)) {
        std::error_code link_error;
        const std::string target = std::filesystem::read_symlink(fd.path(), link_error).string();
        if (target.rfind("/dev/shm/", 0) == 0) used.insert(target.substr(9));
      }
    }
    return used;
  }

  const std::set<std::string> before_;
  bool allow_leftovers_ = false;
};

}  // namespace hil::testing
