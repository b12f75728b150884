// The board of the include path as it is: must compile (the harness's control case).
#include "board.hpp"

int main() { return static_cast<int>(funnelfc::board::current::kControlTimer.timebase().found ? 0 : 1); }
