# The host simulation, a folder per concern (docs/design.md, "Host simulation"):
#   plant/      the true vehicle: rigid body, rotors, faults and disturbances (double precision)
#   sensors/    what the vehicle's sensors report of the plant's truth: the IMU and an external pose fix, from
#               seeded streams that give the same bits on every platform
#   config/     vehicle and scenario files (TOML) into the task's configuration and the plant's
#   output/     outputs that never lose data: written beside the target under a lock, renamed into place
#   recording/  the run folder: telemetry.csv and flight.ulg with the flight log's records, written off the control thread
#   replay/     the bit-exact replay of a flight log through the control task (funnel-replay)
#   mission/    the mission and what ground commands do to it (pure)
#   ground/     the ground interface as plain records: commands, status, the command rules
#   run/        the run core: lockstep and real-time loops, metrics; observers, command sources and remote
#               tasks plug in through run_links.hpp
#   dds/        the DDS edge (Fast DDS): publisher, ground link, the run's DDS link
#   pil/        the PIL edge: the link to a firmware image under QEMU and the remote task that flies it
#   campaign/   Monte Carlo campaigns: dispersions, draws, feasibility, statistics, shard files (funnel-campaign)
#   apps/       the command-line tools, where the edges are plugged into the core
# funnelfc_sim (the run core) links neither Fast DDS nor the PIL link (checked by tests/sim/core_links.cmake).
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

# The TOML parser: Debian's shared toml++, or in sanitizer builds the same version compiled from its headers into
# our objects (header-only mode), so that the sanitizers check the parser's memory too and the fuzz harnesses'
# coverage reaches into it.
add_library(funnelfc_toml INTERFACE)
if(FUNNELFC_SANITIZE)
  get_target_property(_toml_includes tomlplusplus::tomlplusplus INTERFACE_INCLUDE_DIRECTORIES)
  target_include_directories(funnelfc_toml SYSTEM INTERFACE ${_toml_includes})
  target_compile_definitions(funnelfc_toml INTERFACE TOML_HEADER_ONLY=1)
else()
  target_link_libraries(funnelfc_toml INTERFACE tomlplusplus::tomlplusplus)
endif()

# One-line message text, shared by the host libraries (header only).
add_library(funnelfc_text INTERFACE)
target_include_directories(funnelfc_text INTERFACE text/include)

# The plant, and its truth of a control period: the record the sinks get beside the task's snapshot.
add_library(funnelfc_plant STATIC plant/src/plant.cpp plant/src/rigid_body_plant.cpp plant/src/euler_zyx.cpp
                           plant/src/environment.cpp plant/src/vehicle_plant.cpp)
target_include_directories(funnelfc_plant PUBLIC plant/include)
target_link_libraries(funnelfc_plant PUBLIC Eigen3::Eigen funnelfc_hal PRIVATE funnelfc_host_flags)

# The sensor models: the IMU (noise, bias walk, turn-on bias, scale error, range, resolution) and the pose fix (rate,
# latency, noise, dropouts, outages), double precision inside, HAL records out. No fused multiply-add contraction, so
# that a seed gives the same bits on every platform (sensors/include/funnelfc/sim/random.hpp).
add_library(funnelfc_sensors STATIC sensors/src/random.cpp sensors/src/imu_model.cpp sensors/src/pose_fix_model.cpp)
target_include_directories(funnelfc_sensors PUBLIC sensors/include)
target_link_libraries(funnelfc_sensors PUBLIC Eigen3::Eigen funnelfc_hal PRIVATE funnelfc_text funnelfc_host_flags)
target_compile_options(funnelfc_sensors PRIVATE -ffp-contract=off)

# Run folders and output files written beside their target and renamed into place when complete.
add_library(funnelfc_output STATIC output/src/staged_output.cpp)
target_include_directories(funnelfc_output PUBLIC output/include)
target_link_libraries(funnelfc_output PRIVATE funnelfc_text funnelfc_host_flags)

add_library(funnelfc_config STATIC config/src/config_reader.cpp config/src/scenario.cpp
                                   config/src/config_fingerprint.cpp
                                   config/src/toml_limits.cpp)
target_include_directories(funnelfc_config PUBLIC config/include)
target_link_libraries(funnelfc_config PUBLIC funnelfc_plant funnelfc_sensors funnelfc_task funnelfc_text funnelfc_toml
                      PRIVATE funnelfc_host_flags)

# PX4's ULog format: writer and reader (funnel-log), no funnelfc types.
add_library(funnelfc_ulog STATIC ulog/src/ulog_writer.cpp ulog/src/reader.cpp)
target_include_directories(funnelfc_ulog PUBLIC ulog/include)
target_link_libraries(funnelfc_ulog PRIVATE funnelfc_host_flags)

add_library(funnelfc_recording STATIC recording/src/recorder.cpp recording/src/flight_log_format.cpp
                                      recording/src/flight_ulog.cpp recording/src/replay_topics.cpp)
target_include_directories(funnelfc_recording PUBLIC recording/include)
target_link_libraries(funnelfc_recording PUBLIC funnelfc_config funnelfc_task funnelfc_hal_host funnelfc_ulog
                      Threads::Threads PRIVATE funnelfc_protocol funnelfc_host_flags)
target_compile_definitions(funnelfc_recording PRIVATE FUNNELFC_VERSION="${PROJECT_VERSION}")

# A flight log replayed through a fresh control task, compared bit for bit.
add_library(funnelfc_replay STATIC replay/src/replay.cpp)
target_include_directories(funnelfc_replay PUBLIC replay/include)
target_link_libraries(funnelfc_replay PUBLIC funnelfc_recording funnelfc_task funnelfc_hal_host
                      PRIVATE funnelfc_host_flags)

add_library(funnelfc_ground STATIC ground/src/commands.cpp ground/src/command_validator.cpp)
target_include_directories(funnelfc_ground PUBLIC ground/include)
target_link_libraries(funnelfc_ground PUBLIC funnelfc_hal PRIVATE funnelfc_text funnelfc_host_flags)

add_library(funnelfc_mission STATIC mission/src/mission.cpp)
target_include_directories(funnelfc_mission PUBLIC mission/include)
target_link_libraries(funnelfc_mission PUBLIC funnelfc_control funnelfc_ground PRIVATE funnelfc_host_flags)

# The run core.
add_library(funnelfc_sim STATIC run/src/runner.cpp run/src/run_core.cpp run/src/metrics.cpp)
target_include_directories(funnelfc_sim PUBLIC run/include)
target_link_libraries(funnelfc_sim
  PUBLIC funnelfc_config funnelfc_recording funnelfc_output funnelfc_mission funnelfc_ground funnelfc_task funnelfc_hal_host
         nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE funnelfc_host_flags)

add_subdirectory(dds)
add_subdirectory(pil)
add_subdirectory(campaign)

add_executable(funnel-sim apps/funnel_sim.cpp)
target_link_libraries(funnel-sim PRIVATE funnelfc_sim funnelfc_dds_run funnelfc_pil_run CLI11::CLI11 funnelfc_host_flags)

# Monte Carlo campaigns: in-process threads, GNU parallel jobs or a Slurm job array (docs/campaigns.md).
add_executable(funnel-campaign apps/funnel_campaign.cpp)
target_link_libraries(funnel-campaign PRIVATE funnelfc_campaign funnelfc_sim CLI11::CLI11 funnelfc_host_flags)

# Bit-exact replay of a run's flight.ulg (its replay records) through the control task.
add_executable(funnel-replay apps/funnel_replay.cpp)
target_link_libraries(funnel-replay PRIVATE funnelfc_sim funnelfc_replay CLI11::CLI11 funnelfc_host_flags)

# Ground station: records telemetry, sends commands (DDS).
add_executable(funnel-telemetry apps/funnel_telemetry.cpp)
target_link_libraries(funnel-telemetry PRIVATE funnelfc_dds funnelfc_sim CLI11::CLI11 funnelfc_host_flags)

# A firmware→host PIL capture (MOTOR and TELEMETRY frames) decoded into telemetry.csv.
add_executable(funnel-log apps/funnel_log.cpp)
target_link_libraries(funnel-log PRIVATE funnelfc_ulog funnelfc_output funnelfc_config funnelfc_text CLI11::CLI11
                      funnelfc_host_flags)

add_executable(funnel-pil-decode apps/funnel_pil_decode.cpp)
target_link_libraries(funnel-pil-decode PRIVATE funnelfc_recording funnelfc_output funnelfc_protocol CLI11::CLI11 funnelfc_host_flags)
