#include "hil/common/dds/domain.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <mutex>
#include <set>
#include <string>

namespace hil::common::dds {

int domain_id_for_seed(std::uint64_t seed) {
  return 1 + static_cast<int>(seed % static_cast<std::uint64_t>(kRunDomainCount));
}

bool try_lease_domain(int domain) {
  static std::mutex mutex;
  static std::set<int> held;
  std::lock_guard<std::mutex> lock(mutex);
  if (held.count(domain) != 0u) return true;
  const std::string path = "/tmp/hil-dds-domain-" + std::to_string(domain) + ".lock";
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
  if (fd < 0) return false;
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd);
    return false;
  }
  held.insert(domain);  // the descriptor stays open: the lease lasts as long as the process
  return true;
}

int domain_id_for_this_process() {
  static const int domain = [] {
    const auto seed = static_cast<std::uint64_t>(getpid());
    for (std::uint64_t i = 0; i < static_cast<std::uint64_t>(kRunDomainCount); ++i) {
      const int candidate = domain_id_for_seed(seed + i);
      if (try_lease_domain(candidate)) return candidate;
    }
    return domain_id_for_seed(seed);  // every run domain leased: share one (200 processes)
  }();
  return domain;
}

}  // namespace hil::common::dds
