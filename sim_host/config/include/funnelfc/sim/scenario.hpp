#pragma once
/// @file
/// Boards and scenarios as TOML files, validated on load.

#include <cstddef>
#include <filesystem>
#include <string>

#include <toml++/toml.h>

#include "funnelfc/control/robust_variant.hpp"
#include "funnelfc/sim/environment.hpp"
#include "funnelfc/sim/imu_model.hpp"
#include "funnelfc/sim/plant.hpp"
#include "funnelfc/sim/pose_fix_model.hpp"
#include "funnelfc/sim/vehicle_plant.hpp"
#include "funnelfc/task/task_config.hpp"

namespace funnelfc::sim {

/// A vehicle file: the vehicle as the controller models it, its limits and gains, and the control rate.
struct VehicleConfig {
  std::string name;
  std::filesystem::path source;
  /// The numbers the file holds, trajectory left at its default (scenarios set it). With variant Robust the vehicle
  /// flies control::withVariant(task.controller, variant): a scenario's overrides apply to these numbers first.
  task::TaskConfig task{};
  /// [controller] variant; a file without the key flies the robust variant (README, the default campaign's table).
  control::LawVariant variant = control::LawVariant::Robust;
  PlantParams plant{};  ///< the same vehicle in double: the plant, unless a scenario's [plant] changes it
};

/// The simulated sensors of a run ([sensors]): what the on-board estimator reads.
struct SensorSuite {
  bool enabled = false;  ///< a [sensors] table was given
  std::string imu_profile = "ideal";
  std::string fix_profile = "mocap";
  ImuSettings imu = imuIdeal();
  PoseFixSettings fix = poseFixMotionCapture();
  std::uint64_t seed = 1;  ///< master seed of every sensor stream (random.hpp)
};

/// One simulation run: vehicle, true plant, initial state, reference, faults and disturbances.
struct Scenario {
  std::string name;
  std::string description;
  std::filesystem::path source;
  VehicleConfig vehicle;  ///< the vehicle file named by the scenario
  double duration_s = 10.0;
  int plant_substeps = 4;
  /// The vehicle's configuration with the scenario's overrides and trajectory, the variant's rule applied: what flies.
  task::TaskConfig task{};
  control::LawVariant variant = control::LawVariant::Paper;  ///< the vehicle's, or the scenario's [controller] variant
  PlantParams plant{};                                       ///< the true plant
  PlantModel plant_model = PlantModel::Euler;
  Eigen::Vector3d inertia_products{0.0, 0.0, 0.0};  ///< Ixy, Ixz, Iyz [kg·m²] (rigid body only)
  PlantState initial{};
  bool hover_rotors = false;  ///< [initial] rotors = "hover": the rotors start at the true plant's hover speed
  SensorSuite sensors{};
  EfficiencySchedule faults;  ///< true rotor efficiency over time
  DisturbanceProfile disturbances;
  /// First time a fault or disturbance starts [s]; negative when there is none.
  [[nodiscard]] double onsetS() const;
};

/// Loads a vehicle file; throws ConfigError with one line naming the field, the value and what is allowed.
[[nodiscard]] VehicleConfig loadVehicle(const std::filesystem::path& file);

/// Loads a scenario file and the vehicle file it names (a path relative to the scenario file).
[[nodiscard]] Scenario loadScenario(const std::filesystem::path& file);
/// Loads a scenario from @p root, a TOML table held in memory, as if it were the contents of @p file: the messages
/// name @p file and the vehicle path is relative to its folder (the file need not exist; the vehicle file must).
[[nodiscard]] Scenario loadScenario(const toml::table& root, const std::filesystem::path& file);

/// Name of a switching function as used in files and on the command line ("sign", "sat", "tanh").
[[nodiscard]] const char* switchingName(control::Switching s);
/// Parses a switching name; throws ConfigError naming @p what when unknown.
[[nodiscard]] control::Switching parseSwitching(const std::string& name, const std::string& what);

/// "euler" or "rigid_body".
[[nodiscard]] const char* plantModelName(PlantModel m);

/// Channel names in telemetry order.
/// The longest scenario or vehicle name [bytes] (the flight log's header holds it).
inline constexpr std::size_t kMaxNameBytes = 1024;

inline constexpr std::array<const char*, 6> kChannelNames = {"x", "y", "z", "roll", "pitch", "yaw"};

}  // namespace funnelfc::sim
