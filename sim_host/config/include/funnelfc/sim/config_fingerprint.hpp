#pragma once
/// @file
/// The fingerprint of a task configuration, as a flight log's header stores it (config_fingerprint):
/// funnel-replay refuses a log recorded with another configuration.

#include <cstdint>

#include "funnelfc/task/task_config.hpp"

namespace funnelfc::sim {

/// 64-bit FNV-1a (over 64-bit words) of every field of @p config (controller vehicle, mixer, limits, all gains,
/// settings, command filter, trajectory, rate, divider, sensor limits), each serialized explicitly; floats by bit
/// pattern. Any change of any field gives another value (up to hash collisions); equal configurations give equal values
/// on every host.
[[nodiscard]] std::uint64_t configFingerprint(const task::TaskConfig& config);

}  // namespace funnelfc::sim
