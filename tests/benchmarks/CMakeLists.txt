find_package(benchmark REQUIRED)
add_executable(bench_sitl bench_sitl.cpp)
target_link_libraries(bench_sitl PRIVATE funnelfc_sim benchmark::benchmark funnelfc_host_flags)
target_compile_definitions(bench_sitl PRIVATE FUNNELFC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
