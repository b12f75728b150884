#pragma once
/// @file
/// Motor output (hal::MotorOutput) as timer PWM: one timer channel per rotor, pulse width from the normalized
/// command. Records a checksum of every compare value written, so that a run's motor output can be compared
/// across runs and builds.

#include <cstdint>

#include "funnelfc/hal/concepts.hpp"
#include "funnelfc/hal/stm32/board_spec.hpp"
#include "funnelfc/hal/stm32/peripherals.hpp"
#include "funnelfc/hal/types.hpp"

namespace funnelfc::hal::stm32 {

template <MotorOutputSpec kSpec, class Family>
class PwmMotors {
 public:
  static_assert(kSpec.timingFeasible(), "PWM motors: infeasible timing (see FUNNELFC_CHECK_BOARD)");
  static constexpr std::uint32_t kMinTicks = kSpec.minPulseTicks();
  static constexpr std::uint32_t kSpanTicks = kSpec.maxPulseTicks() - kSpec.minPulseTicks();

  /// Configures every motor timer and pin; all outputs at the minimum pulse (rotors stopped).
  void start() {
    for (std::size_t i = 0; i < kSpec.channels.size(); ++i) {
      const MotorChannel& m = kSpec.channels[i];
      const std::uintptr_t base = m.timer.base;
      enableClock<Family>(m.timer.rcc);
      configureAlternate<Family>(m.pin, m.alternate);
      reg(base, tim::kPsc) = kSpec.prescaler(i);
      reg(base, tim::kArr) = kSpec.frameTicks() - 1U;
      const std::uint32_t shift = (m.channel - 1U) % 2U * 8U;
      volatile std::uint32_t& ccmr = reg(base, m.channel <= 2 ? tim::kCcmr1 : tim::kCcmr2);
      writeField(ccmr, 0xFFU << shift, ((tim::kOcModePwm1 << 4U) | tim::kOcPreload) << shift);
      reg(base, tim::ccr(m.channel)) = kMinTicks;
      setBits(reg(base, tim::kCcer), 1U << (4U * (m.channel - 1U)));
      if (m.timer.advanced) {
        setBits(reg(base, tim::kBdtr), tim::kBdtrMoe);
      }
      reg(base, tim::kEgr) = tim::kEgrUg;  // load prescaler, reload and compare values
      reg(base, tim::kCr1) = tim::kCr1Arpe | tim::kCr1Cen;
    }
  }

  /// Writes one period's command (hal::MotorOutput). A command outside [0, 1] or NaN is clamped (NaN → 0).
  void write(const MotorCommand& command) {
    latest_ = command;
    for (std::size_t i = 0; i < kSpec.channels.size(); ++i) {
      const float c = command.normalized[i];
      const float clamped = c > 1.0F ? 1.0F : (c > 0.0F ? c : 0.0F);
      const auto ticks = kMinTicks + static_cast<std::uint32_t>(clamped * static_cast<float>(kSpanTicks) + 0.5F);
      reg(kSpec.channels[i].timer.base, tim::ccr(kSpec.channels[i].channel)) = ticks;
      checksum_ = (checksum_ ^ ticks) * 16777619U;  // FNV-1a over the compare values
    }
    ++writes_;
  }

  [[nodiscard]] const MotorCommand& latest() const { return latest_; }
  [[nodiscard]] std::uint32_t checksum() const { return checksum_; }
  [[nodiscard]] std::uint32_t writes() const { return writes_; }

 private:
  MotorCommand latest_{};
  std::uint32_t checksum_ = 2166136261U;
  std::uint32_t writes_ = 0;
};

}  // namespace funnelfc::hal::stm32
