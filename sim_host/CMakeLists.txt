# Host simulation: plant, scenarios, SITL runner.
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

# One-line message text, shared by the host libraries (header only).
add_library(funnelfc_text INTERFACE)
target_include_directories(funnelfc_text INTERFACE text/include)

# The plant's truth of a control period, the record the sinks get beside the task's snapshot (header only; the
# DDS edge sees it without the rest of funnelfc_sim).
add_library(funnelfc_plant_truth INTERFACE)
target_include_directories(funnelfc_plant_truth INTERFACE truth/include)
target_link_libraries(funnelfc_plant_truth INTERFACE funnelfc_hal)

add_library(funnelfc_sim STATIC
  src/config_reader.cpp
  src/environment.cpp
  src/flight_log.cpp
  src/metrics.cpp
  src/plant.cpp
  src/recorder.cpp
  src/pil_runner.cpp
  src/run_core.cpp
  src/runner.cpp
  src/scenario.cpp)
target_include_directories(funnelfc_sim PUBLIC include)
target_link_libraries(funnelfc_sim
  PUBLIC funnelfc_task funnelfc_hal_host funnelfc_text funnelfc_plant_truth tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE funnelfc_dds funnelfc_protocol funnelfc_pil funnelfc_host_flags)

add_executable(funnel-sim apps/funnel_sim.cpp)
target_link_libraries(funnel-sim PRIVATE funnelfc_sim CLI11::CLI11 funnelfc_host_flags)

# Bit-exact replay of a run's flight_log.bin through the control task.
add_executable(funnel-replay apps/funnel_replay.cpp)
target_link_libraries(funnel-replay PRIVATE funnelfc_sim CLI11::CLI11 funnelfc_host_flags)
add_subdirectory(dds)

# A firmware→host PIL capture (MOTOR and TELEMETRY frames) decoded into telemetry.csv.
add_executable(funnel-pil-decode apps/funnel_pil_decode.cpp)
target_link_libraries(funnel-pil-decode PRIVATE funnelfc_sim funnelfc_protocol CLI11::CLI11 funnelfc_host_flags)

# Processor-in-the-loop: the host link to a firmware image in QEMU.
add_subdirectory(pil)
