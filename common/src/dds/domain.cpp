#include "hil/common/dds/domain.hpp"

#include <unistd.h>

namespace hil::common::dds {

int domain_id_for_seed(std::uint64_t seed) {
  return 1 + static_cast<int>(seed % static_cast<std::uint64_t>(kRunDomainCount));
}

int domain_id_for_this_process() {
  return domain_id_for_seed(static_cast<std::uint64_t>(getpid()));
}

}  // namespace hil::common::dds
