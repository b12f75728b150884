// A board with a pin used twice: the netduinoplus2 board with motor 4 moved onto PB6, the UART's TX pin. The build
// must fail with "board bad_pin_twice: a pin is used twice" and name the pin (PinUsedTwice<Port::B, 6>).
#include "board.hpp"

namespace funnelfc::board::bad_pin_twice {
using namespace ::funnelfc::board::netduinoplus2;
namespace s = ::funnelfc::hal::stm32;
inline constexpr s::MotorOutputSpec kMotors{.channels = {{
                                                {s::f4::kTim3, kQemuTimerClockHz, 1, {s::Port::A, 6}, 2},
                                                {s::f4::kTim3, kQemuTimerClockHz, 2, {s::Port::A, 7}, 2},
                                                {s::f4::kTim3, kQemuTimerClockHz, 3, {s::Port::B, 0}, 2},
                                                {s::f4::kTim3, kQemuTimerClockHz, 4, {s::Port::B, 6}, 2},
                                            }},
                                            .pwm = {}};
inline constexpr auto kPins = s::claimedPins(kMotors, kTelemetryUart, kExtraPins);
}  // namespace funnelfc::board::bad_pin_twice

FUNNELFC_CHECK_BOARD(bad_pin_twice);
