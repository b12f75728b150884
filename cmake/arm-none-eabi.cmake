# Cross toolchain for Cortex-M firmware images: Debian's gcc-arm-none-eabi with newlib-nano.
#
# The CPU flags come from the board: FUNNELFC_BOARD names a folder of board_configs/ whose board.cmake sets
# FUNNELFC_MCU_CPU (cortex-m4 or cortex-m7), FUNNELFC_MCU_FPU and the rest of the board's build data, so the
# control libraries, the HAL and the app are all compiled for the same core.
#
#   cmake --preset fw-netduinoplus2        (CMakePresets.json sets FUNNELFC_BOARD and this file)

set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)

set(_funnelfc_prefix arm-none-eabi-)
find_program(CMAKE_C_COMPILER ${_funnelfc_prefix}gcc REQUIRED)
find_program(CMAKE_CXX_COMPILER ${_funnelfc_prefix}g++ REQUIRED)
find_program(CMAKE_ASM_COMPILER ${_funnelfc_prefix}gcc REQUIRED)
find_program(CMAKE_OBJCOPY ${_funnelfc_prefix}objcopy REQUIRED)
find_program(CMAKE_SIZE ${_funnelfc_prefix}size REQUIRED)
find_program(CMAKE_NM ${_funnelfc_prefix}nm REQUIRED)

# Compiler checks build a static library: an executable would need the board's linker script.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)
# try_compile projects re-read this file; they need the board too.
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES FUNNELFC_BOARD)

if(NOT FUNNELFC_BOARD)
  message(FATAL_ERROR "arm-none-eabi toolchain: FUNNELFC_BOARD is not set (expected a folder of board_configs/, "
                      "e.g. -DFUNNELFC_BOARD=netduinoplus2)")
endif()
get_filename_component(_funnelfc_root "${CMAKE_CURRENT_LIST_DIR}/.." ABSOLUTE)
set(_funnelfc_board_cmake "${_funnelfc_root}/board_configs/${FUNNELFC_BOARD}/board.cmake")
if(NOT EXISTS "${_funnelfc_board_cmake}")
  message(FATAL_ERROR "arm-none-eabi toolchain: FUNNELFC_BOARD '${FUNNELFC_BOARD}' has no ${_funnelfc_board_cmake}")
endif()
include("${_funnelfc_board_cmake}")
foreach(_var FUNNELFC_MCU_CPU FUNNELFC_MCU_FPU)
  if(NOT ${_var})
    message(FATAL_ERROR "board ${FUNNELFC_BOARD}: ${_funnelfc_board_cmake} does not set ${_var}")
  endif()
endforeach()

set(_funnelfc_cpu_flags "-mcpu=${FUNNELFC_MCU_CPU} -mthumb -mfpu=${FUNNELFC_MCU_FPU} -mfloat-abi=hard")
# Sections per function and object, so that --gc-sections drops what the image does not call.
set(_funnelfc_common "${_funnelfc_cpu_flags} -ffunction-sections -fdata-sections -fno-common")
set(CMAKE_C_FLAGS_INIT "${_funnelfc_common}")
set(CMAKE_ASM_FLAGS_INIT "${_funnelfc_cpu_flags}")
# No exceptions, no RTTI anywhere in an image (the firmware flags say it again for firmware code).
# Eigen: scalar code only (Cortex-M has no SIMD Eigen could use; stated so that no alignment assumption differs).
set(CMAKE_CXX_FLAGS_INIT
    "${_funnelfc_common} -fno-exceptions -fno-rtti -fno-threadsafe-statics -fno-use-cxa-atexit -DEIGEN_DONT_VECTORIZE")
# newlib-nano; no crt0: the HAL's startup code owns the reset path. No nosys.specs: there are no system
# calls to stub, and an image that reaches for one (malloc's _sbrk, say) fails to link.
set(CMAKE_EXE_LINKER_FLAGS_INIT "${_funnelfc_cpu_flags} --specs=nano.specs -nostartfiles -Wl,--gc-sections")

# Link-time optimization for every target of an image: the chain's small functions (funnel, transform, terminal,
# switching) live in separate translation units; LTO inlines them across, which takes the chain from about 4,000
# to 3,500 instructions per step on the M4F (tools/fw_cost.py). -DCMAKE_INTERPROCEDURAL_OPTIMIZATION=OFF to compare.
if(NOT DEFINED CMAKE_INTERPROCEDURAL_OPTIMIZATION)
  set(CMAKE_INTERPROCEDURAL_OPTIMIZATION ON)
endif()

# Eigen is header-only and comes from the host (/usr/include/eigen3). No CMAKE_FIND_ROOT_PATH is set, so the
# host's package config is found as is; the Generic platform has no default prefixes, hence the hint.
if(NOT Eigen3_DIR AND EXISTS /usr/share/eigen3/cmake/Eigen3Config.cmake)
  set(Eigen3_DIR /usr/share/eigen3/cmake CACHE PATH "Eigen3 package configuration (host, header-only)")
endif()
