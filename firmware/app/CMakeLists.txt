# Firmware images for the board of this build (FUNNELFC_BOARD): the flight image, which runs the control task from
# the control timer's interrupt against the on-board model and prints a result line, the benchmark image, which
# counts the cost of the control chain and its parts, and the processor-in-the-loop (PIL) image.
# Debian's python3 (3.11, tomllib built in) first.
find_program(FUNNELFC_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(FUNNELFC_PYTHON python3 REQUIRED)
set(FUNNELFC_PYTHON ${FUNNELFC_PYTHON} PARENT_SCOPE)
include(${PROJECT_SOURCE_DIR}/cmake/funnelfc_image.cmake)

# The vehicle (model, limits, gains, rate) from its TOML and the reference from the board's scenario
# (FUNNELFC_SCENARIO), as a constexpr TaskConfig that the firmware's rules check at compile time; regenerated
# when a file changes. The rate also goes to a header of its own, for the board manifest's control timer.
set(_vehicle_rel board_configs/${FUNNELFC_VEHICLE}/vehicle.toml)
if(NOT DEFINED FUNNELFC_SCENARIO)
  set(FUNNELFC_SCENARIO sim_host/scenarios/paper.toml)
endif()
set(_generated ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(_vehicle_header ${_generated}/funnelfc/generated/vehicle.hpp)
set(_rate_header ${_generated}/funnelfc/generated/vehicle_rate.hpp)
add_custom_command(
  OUTPUT ${_vehicle_header} ${_rate_header}
  COMMAND ${FUNNELFC_PYTHON} ${PROJECT_SOURCE_DIR}/tools/vehicle_gen.py ${PROJECT_SOURCE_DIR}/${_vehicle_rel}
          --scenario ${PROJECT_SOURCE_DIR}/${FUNNELFC_SCENARIO} -o ${_vehicle_header} --rate-header ${_rate_header}
          --source-name ${_vehicle_rel} --scenario-name ${FUNNELFC_SCENARIO}
  DEPENDS ${PROJECT_SOURCE_DIR}/tools/vehicle_gen.py ${PROJECT_SOURCE_DIR}/${_vehicle_rel}
          ${PROJECT_SOURCE_DIR}/${FUNNELFC_SCENARIO}
  COMMENT "Vehicle ${FUNNELFC_VEHICLE}: ${_vehicle_rel} + ${FUNNELFC_SCENARIO} -> generated/funnelfc/generated/"
  VERBATIM)

add_library(funnelfc_image STATIC src/image.cpp ${_vehicle_header} ${_rate_header})
target_include_directories(funnelfc_image PUBLIC include ${_generated} ${PROJECT_SOURCE_DIR}/board_configs/${FUNNELFC_BOARD})
target_link_libraries(funnelfc_image PUBLIC funnelfc_task funnelfc_control funnelfc_hal_stm32 PRIVATE funnelfc_firmware_flags)

# The images' powf (include/funnelfc/app/fast_powf.hpp): an object of every image, so that it, not newlib's, is
# linked. For single-precision FPUs (the M4F), where newlib's powf is its fdlibm float code: about 250
# instructions a call instead of 80, and the chain calls it six times per step. A double-precision FPU (the M7
# of the H743) gets newlib's newer powf, which is fast there, and has no fdlibm core to fall back on.
set(_single_precision_fpu OFF)
if(FUNNELFC_MCU_FPU MATCHES "-sp-")
  set(_single_precision_fpu ON)
endif()
option(FUNNELFC_IMAGE_POWF "Link the images' own powf (within 3 ulp) instead of newlib's" ${_single_precision_fpu})
set(_libm)
if(FUNNELFC_IMAGE_POWF)
  set(_libm src/libm_powf.cpp)
endif()

funnelfc_add_image(funnelfc-${FUNNELFC_BOARD} SOURCES src/main.cpp ${_libm} LIBS funnelfc_image
                   REPORT ${CMAKE_BINARY_DIR}/size_report.txt)
funnelfc_add_image(funnelfc-${FUNNELFC_BOARD}-bench SOURCES src/bench_main.cpp ${_libm} LIBS funnelfc_image)
# The processor-in-the-loop image: the control task in lockstep with the host's plant over the UART (PIL wire
# protocol; sim_host/pil is the host's end).
funnelfc_add_image(funnelfc-${FUNNELFC_BOARD}-pil SOURCES src/pil_main.cpp ${_libm} LIBS funnelfc_image funnelfc_protocol)

# On a board QEMU emulates: `fw-qemu` boots the flight image and checks its result line; `fw-cost` runs the
# benchmark image and writes fw_cost.json (instructions per control step, tools/fw_cost.py).
if(FUNNELFC_QEMU_MACHINE)
  add_custom_target(fw-qemu
    COMMAND ${FUNNELFC_PYTHON} ${PROJECT_SOURCE_DIR}/tools/qemu_run.py --machine ${FUNNELFC_QEMU_MACHINE}
            --elf ${CMAKE_BINARY_DIR}/funnelfc-${FUNNELFC_BOARD}.elf
    DEPENDS funnelfc-${FUNNELFC_BOARD}
    COMMENT "Booting funnelfc-${FUNNELFC_BOARD}.elf in QEMU (-M ${FUNNELFC_QEMU_MACHINE})"
    USES_TERMINAL VERBATIM)
  string(TOUPPER "${CMAKE_BUILD_TYPE}" _type)
  add_custom_target(fw-cost
    COMMAND ${FUNNELFC_PYTHON} ${PROJECT_SOURCE_DIR}/tools/fw_cost.py --machine ${FUNNELFC_QEMU_MACHINE}
            --elf ${CMAKE_BINARY_DIR}/funnelfc-${FUNNELFC_BOARD}-bench.elf --output ${CMAKE_BINARY_DIR}/fw_cost.json
            "--build-info=compiler=${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}"
            "--build-info=flags=${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${_type}}"
            "--build-info=lto=${CMAKE_INTERPROCEDURAL_OPTIMIZATION}"
            "--build-info=image_powf=${FUNNELFC_IMAGE_POWF}"
            "--build-info=mcu=${FUNNELFC_MCU_NAME} (${FUNNELFC_MCU_CPU}, ${FUNNELFC_MCU_FPU})"
    DEPENDS funnelfc-${FUNNELFC_BOARD}-bench
    BYPRODUCTS ${CMAKE_BINARY_DIR}/fw_cost.json
    COMMENT "Control-step cost under QEMU -icount -> fw_cost.json"
    USES_TERMINAL VERBATIM)
endif()
