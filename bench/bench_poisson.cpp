#include <stdexcept>

#include "bench.h"

namespace im::bench {
void bench_poisson(const Options&, nlohmann::json&) {
  throw std::runtime_error("poisson: not built yet");
}
}  // namespace im::bench
