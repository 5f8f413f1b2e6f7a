// No Fast DDS counterpart: Cyclone DDS 0.10 binds its unicast receive sockets to INADDR_ANY
// whatever its configuration (hil/cyclone/bind_guard.hpp), Fast DDS binds to the interface its
// transport names. This guard is what keeps the Cyclone processes to the testbench's rule
// "loopback only, nothing on 0.0.0.0".
#include "hil/cyclone/bind_guard.hpp"

#include <arpa/inet.h>
#include <dlfcn.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace {

std::atomic<bool> g_armed{false};
std::atomic<std::uint32_t> g_address{0};  // network byte order
std::atomic<std::uint64_t> g_rewritten{0};

using BindFn = int (*)(int, const sockaddr*, socklen_t);

BindFn real_bind() {
  static const BindFn fn = reinterpret_cast<BindFn>(dlsym(RTLD_NEXT, "bind"));
  return fn;
}

}  // namespace

// Interposes libc's bind for the whole process (libddsc included).
extern "C" int bind(int fd, const sockaddr* addr, socklen_t len) noexcept {
  const BindFn next = real_bind();
  if (next == nullptr) {
    errno = ENOSYS;
    return -1;
  }
  if (g_armed.load() && addr != nullptr && addr->sa_family == AF_INET &&
      len >= static_cast<socklen_t>(sizeof(sockaddr_in))) {
    sockaddr_in copy;
    std::memcpy(&copy, addr, sizeof copy);
    if (copy.sin_addr.s_addr == htonl(INADDR_ANY)) {
      copy.sin_addr.s_addr = g_address.load();
      g_rewritten.fetch_add(1);
      return next(fd, reinterpret_cast<const sockaddr*>(&copy),
                  static_cast<socklen_t>(sizeof copy));
    }
  }
  return next(fd, addr, len);
}

namespace hil::cyclone {

void install_bind_guard(const std::string& ipv4_address) {
  in_addr address{};
  if (inet_pton(AF_INET, ipv4_address.c_str(), &address) != 1) {
    throw std::invalid_argument("'" + ipv4_address + "' is not an IPv4 address");
  }
  if (real_bind() == nullptr) throw std::runtime_error("bind guard: libc's bind not found");
  g_address.store(address.s_addr);
  g_armed.store(true);
}

std::uint64_t rewritten_binds() {
  return g_rewritten.load();
}

}  // namespace hil::cyclone
