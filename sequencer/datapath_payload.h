// DatapathPayload — what the cycle model computes, as opposed to when.
//
// The timing shell (Chip and its units) decides the cycle at which every slice is
// z-interpolated and every sample enters a pipeline; the payload does the arithmetic, with
// the pure stage functions of pipelines/ called in the functional model's order. The shell
// calls prepare_slice(z_s) once per section and slice, before that slice's samples, and
// sample() once per inside sample of a live ray, every ray's samples in slice order
// (front to back; back to front for BackToFront). sample() returns whether the ray has
// terminated with this sample (early ray termination), which the shell records in the
// section's termination bitmap.
#pragma once

#include <string>

namespace vpsim::sequencer {

class DatapathPayload {
 public:
  virtual ~DatapathPayload() = default;
  virtual const char* name() const = 0;
  // Section (x0..x1, y0..y1 inclusive) starts / slice z_s of it is z-interpolated.
  virtual void begin_section(int x0, int y0, int x1, int y1) {
    (void)x0, (void)y0, (void)x1, (void)y1;
  }
  virtual void prepare_slice(int zs) = 0;
  virtual bool sample(int xs, int ys, int zs) = 0;
};

// No arithmetic: timing and counters only (rays never terminate).
class GeometryPayload final : public DatapathPayload {
 public:
  const char* name() const override { return "geometry"; }
  void prepare_slice(int) override {}
  bool sample(int, int, int) override { return false; }
};

}  // namespace vpsim::sequencer
