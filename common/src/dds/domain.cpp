#include "hil/common/dds/domain.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <mutex>
#include <set>
#include <string>
#include <thread>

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

namespace {

// Byte 0 of the file guards the turn (bytes 1..15, text); byte kIdLockBase + id holds id.
constexpr off_t kIdLockBase = 64;

bool ofd_try_lock(int fd, off_t byte) {
  struct flock lock {};
  lock.l_type = F_WRLCK;
  lock.l_whence = SEEK_SET;
  lock.l_start = byte;
  lock.l_len = 1;
  return ::fcntl(fd, F_OFD_SETLK, &lock) == 0;
}

void ofd_unlock(int fd, off_t byte) {
  struct flock lock {};
  lock.l_type = F_UNLCK;
  lock.l_whence = SEEK_SET;
  lock.l_start = byte;
  lock.l_len = 1;
  ::fcntl(fd, F_OFD_SETLK, &lock);
}

class FileIdLease final : public ParticipantIdLease {
 public:
  FileIdLease(int fd, int id) : fd_(fd), id_(id) {}
  ~FileIdLease() override { ::close(fd_); }  // drops the id's lock
  FileIdLease(const FileIdLease&) = delete;
  FileIdLease& operator=(const FileIdLease&) = delete;
  int id() const override { return id_; }

 private:
  int fd_;
  int id_;
};

}  // namespace

std::unique_ptr<ParticipantIdLease> lease_participant_id(int domain, int ids) {
  if (ids <= 0) return nullptr;
  const std::string path = "/tmp/hil-dds-domain-" + std::to_string(domain) + ".participants";
  // One open file description per lease: its locks are its own and go with its descriptor.
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
  if (fd < 0) return nullptr;
  // The turn's lock is held for microseconds; a holder that is stopped (SIGSTOP) must not stall
  // this process, so the wait is bounded and Fast DDS picks the id after it.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  while (!ofd_try_lock(fd, 0)) {
    if ((errno != EAGAIN && errno != EACCES) || std::chrono::steady_clock::now() > deadline) {
      ::close(fd);
      return nullptr;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  char text[16] = {};
  const ssize_t n = ::pread(fd, text, sizeof text - 1, 1);
  int next = n > 0 ? std::atoi(text) : 0;
  if (next < 0 || next >= ids) next = 0;
  int taken = -1;
  for (int i = 0; i < ids && taken < 0; ++i) {
    const int id = (next + i) % ids;
    if (ofd_try_lock(fd, kIdLockBase + id)) taken = id;
  }
  if (taken >= 0) {
    const std::string turn = std::to_string((taken + 1) % ids);
    char out[15] = {};
    turn.copy(out, sizeof out - 1);
    if (::pwrite(fd, out, sizeof out, 1) != static_cast<ssize_t>(sizeof out)) {
      // The turn is only a preference: the id is held all the same.
    }
  }
  ofd_unlock(fd, 0);
  if (taken < 0) {
    ::close(fd);
    return nullptr;
  }
  return std::make_unique<FileIdLease>(fd, taken);
}

}  // namespace hil::common::dds
