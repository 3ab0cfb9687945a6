// golden::for_each_band: bands of image rows on OpenMP threads (see golden.h).
#include <exception>

#include "sim/error.h"
#include "testbench/golden/golden.h"

namespace vpsim::golden {

void for_each_band(int bands, const std::function<void(int)>& band) {
  if (bands < 1) fail("BadThreads", "thread count {} (it must be at least 1)", bands);
  if (bands == 1) {
    band(0);
    return;
  }
  // An exception may not leave an OpenMP region: the first is kept and rethrown.
  std::exception_ptr error;
#pragma omp parallel for num_threads(bands) schedule(static, 1)
  for (int b = 0; b < bands; ++b) {
    try {
      band(b);
    } catch (...) {
#pragma omp critical(vpsim_band_error)
      if (!error) error = std::current_exception();
    }
  }
  if (error) std::rethrow_exception(error);
}

}  // namespace vpsim::golden
