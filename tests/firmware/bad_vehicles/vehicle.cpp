// The vehicle headers that tools/vehicle_gen.py generated (into the include path) from a vehicle file: must compile
// when the configuration is valid, and fail with task::ConfigAccepted's note when it breaks a rule.
#include "funnelfc/generated/vehicle.hpp"

int main() { return funnelfc::vehicle::kConfigCheck.ok() ? 0 : 1; }
