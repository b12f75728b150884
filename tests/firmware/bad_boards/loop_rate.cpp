// A board whose loop rate cannot be reached: the netduinoplus2 board with its control loop at 7 kHz, which
// QEMU's 1 GHz timer clock does not divide into without remainder (1e9 / 7000 = 142857.14...). The build must
// fail with "board bad_loop_rate: control rate not reachable exactly ...".
#include "board.hpp"

namespace funnelfc::board::bad_loop_rate {
using namespace ::funnelfc::board::netduinoplus2;  // everything else as on the real board
inline constexpr hal::stm32::ControlTimerSpec kControlTimer{
    .timer = hal::stm32::f4::kTim2, .clock_hz = kQemuTimerClockHz, .rate_hz = 7000, .priority = 2};
}  // namespace funnelfc::board::bad_loop_rate

FUNNELFC_CHECK_BOARD(bad_loop_rate);
