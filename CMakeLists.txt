cmake_minimum_required(VERSION 3.25)
project(funnelfc VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Nothing reads errno: sqrt becomes one instruction and libm calls skip their error wrappers. Results are
# unchanged (IEEE semantics are kept; no -ffast-math).
add_compile_options(-fno-math-errno)

option(FUNNELFC_BUILD_HOST "Build the host side: SITL runner, tests, benchmarks" ON)
if(FUNNELFC_BUILD_HOST)
  # Host only. Nothing reads the floating-point exception flags, so the compiler may evaluate floating-point
  # operations speculatively (results are the same bits: same CSV and flight log for the paper run), and calls
  # into shared libraries (libm, Fast DDS) go through the GOT instead of a PLT stub. (Figures: README, Benchmarks.)
  add_compile_options(-fno-trapping-math -fno-plt)
endif()

# Sanitizer builds (presets asan, tsan): every target of the tree, our libraries as well as the tests, is built
# and linked with -fsanitize=<list>, and stops at the first report.
set(FUNNELFC_SANITIZE "" CACHE STRING "Sanitizers for the whole tree, as for -fsanitize= (e.g. address,undefined)")
if(FUNNELFC_SANITIZE)
  add_compile_options(-fsanitize=${FUNNELFC_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${FUNNELFC_SANITIZE})
endif()

# libFuzzer harnesses (tests/fuzz, clang only): the whole tree gets libFuzzer's coverage instrumentation, so that
# the parsers the harnesses drive, which live in our libraries, guide the fuzzer.
option(FUNNELFC_BUILD_FUZZERS "Build the libFuzzer harnesses of tests/fuzz (clang only)" OFF)
if(FUNNELFC_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(STATUS "FUNNELFC_BUILD_FUZZERS: ${CMAKE_CXX_COMPILER_ID} is not clang; no fuzz harnesses")
    set(FUNNELFC_BUILD_FUZZERS OFF)
  else()
    add_compile_options(-fsanitize=fuzzer-no-link)
  endif()
endif()

# Sized deallocation, as GCC has it by default from C++14 on (clang 14 does not): the same operator delete calls
# from either compiler, and the sized forms declared (tests/alloc counts them).
if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  add_compile_options(-fsized-deallocation)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

# Flags of firmware code, also in its host build (STYLE habits 5 and 6).
add_library(funnelfc_firmware_flags INTERFACE)
target_compile_options(funnelfc_firmware_flags INTERFACE
  -Wall -Wextra -Werror -Wdouble-promotion -Wfloat-equal -Wshadow -Wconversion -Wsign-conversion
  -fno-exceptions -fno-rtti -fno-threadsafe-statics)
# Fixed-size Eigen only: any heap use inside Eigen aborts.
target_compile_definitions(funnelfc_firmware_flags INTERFACE EIGEN_NO_MALLOC)

# Flags of host code.
add_library(funnelfc_host_flags INTERFACE)
target_compile_options(funnelfc_host_flags INTERFACE -Wall -Wextra -Werror -Wshadow)

add_subdirectory(hal)
add_subdirectory(firmware)

if(FUNNELFC_BUILD_HOST)
  enable_testing()
  add_subdirectory(sim_host)
  add_subdirectory(tests)
else()
  # Firmware images for one board (FUNNELFC_BOARD), cross-compiled with cmake/arm-none-eabi.cmake: the same
  # control libraries as above, the board's MCU HAL backend and the image's main (presets fw-<board>).
  include(board_configs/${FUNNELFC_BOARD}/board.cmake)
  add_subdirectory(hal/stm32)
  add_subdirectory(firmware/app)
endif()
