#pragma once
/// @file
/// A sensor input that hands out the last sample given to it: the host boards' plant side, the PIL image's
/// SENSOR frames and the on-board model all fill one.

#include "funnelfc/hal/concepts.hpp"
#include "funnelfc/hal/types.hpp"

namespace funnelfc::hal {

/// Sensor port filled from outside the task: a read returns the latest sample, or no sample after clear()
/// (the task then reports SensorMissing).
class SampleSensors {
 public:
  void set(const SensorSnapshot& sample) {
    sample_ = sample;
    available_ = true;
  }
  void clear() { available_ = false; }
  bool read(SensorSnapshot& out) {
    if (!available_) {
      return false;
    }
    out = sample_;
    return true;
  }

 private:
  SensorSnapshot sample_{};
  bool available_ = false;
};

static_assert(SensorInput<SampleSensors>);

}  // namespace funnelfc::hal
