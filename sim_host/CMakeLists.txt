# Host simulation: plant, scenarios, SITL runner.
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

add_library(funnelfc_sim STATIC
  src/config_reader.cpp
  src/environment.cpp
  src/metrics.cpp
  src/plant.cpp
  src/recorder.cpp
  src/runner.cpp
  src/scenario.cpp)
target_include_directories(funnelfc_sim PUBLIC include)
target_link_libraries(funnelfc_sim
  PUBLIC funnelfc_task funnelfc_hal_host tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE funnelfc_host_flags)

add_executable(funnel-sim apps/funnel_sim.cpp)
target_link_libraries(funnel-sim PRIVATE funnelfc_sim CLI11::CLI11 funnelfc_host_flags)
