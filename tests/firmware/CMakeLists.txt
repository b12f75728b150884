# Firmware image tests, part of the host suite (ctest --preset host):
#  - firmware.build.netduinoplus2: cross-builds the netduinoplus2 image through its preset (nested build in
#    FUNNELFC_FW_BUILD_DIR, tests/CMakeLists.txt; a fixture, so the boot tests wait for it);
#  - firmware.qemu.netduinoplus2_flight: boots it in QEMU twice and checks the result line (every period run at
#    the board's rate, armed on the estimator, no funnel event), the estimator's line (every fix fused, the estimate
#    near the on-board model's truth) and that the run is deterministic (same motor checksum);
#  - firmware.cost.netduinoplus2_chain_within_target: the benchmark image's count of the whole chain stays within
#    4,000 instructions per step (max) and the estimator's within 4,000 (mean) (fw_cost.json in this test's build
#    folder); firmware.cost.netduinoplus2_json then checks that file: the estimator's parts beside the chain's, and
#    the chain and its parts of every controller kind (nftsmc and pid_cascade beside the vehicle's ppc_nftsmc);
#  - firmware.board.*: every board manifest compiles; a board with an impossible loop rate or a pin used twice
#    is refused with a message naming the board and the problem;
#  - firmware.vehicle_gen: the vehicle generator turns the paper quad into a header and refuses bad files with one line;
#  - firmware.vehicle.*: the generated configuration compiles, and one that breaks a rule of the firmware's
#    task::validateConfig fails the build with a note naming the field, the rule and the value.
set(_fw ${CMAKE_CURRENT_SOURCE_DIR})
set(_root ${PROJECT_SOURCE_DIR})
set(_netduino_elf ${FUNNELFC_FW_FLIGHT_ELF})

# FUNNELFC_FIRMWARE_IMAGE_TESTS off (sanitizer trees): no image is built or booted; the host-compiled checks stay.
if(FUNNELFC_FIRMWARE_IMAGE_TESTS)
add_test(NAME firmware.build.netduinoplus2
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${_root} -DPRESET=fw-netduinoplus2 -DBUILD_DIR=${FUNNELFC_FW_BUILD_DIR}
                 -P ${_fw}/build_image.cmake)
set_tests_properties(firmware.build.netduinoplus2 PROPERTIES FIXTURES_SETUP fw_netduinoplus2 TIMEOUT 600
                     RESOURCE_LOCK fw_netduinoplus2_build LABELS "firmware;slow")

add_test(NAME firmware.qemu.netduinoplus2_flight
         COMMAND /usr/bin/python3 ${_root}/tools/qemu_run.py --elf ${_netduino_elf} --timeout 20 --runs 2
                 --expect periods=2000 --expect expected_hz=1000 --expect mode=armed --expect failsafe=none
                 --expect funnel_events=0 --expect overruns=0 --expect missed=0 --near rate_hz=1000:0.001
                 --same motor_checksum
                 # flies on its estimator: aligned at arming, a fix every 10 ms fused (2 s: 200), and at the end
                 # the estimate within 0.01 rad and 1 cm of the model's true attitude and position
                 --expect state_source=estimator --expect estimator.source=estimator --expect estimator.aligned=yes
                 --expect estimator.fixes_fused=200 --expect estimator.fixes_rejected=0
                 --at-most estimator.att_err_rad=0.01 --at-most estimator.pos_err_m=0.01)
set_tests_properties(firmware.qemu.netduinoplus2_flight PROPERTIES FIXTURES_REQUIRED fw_netduinoplus2 TIMEOUT 60
                     FAIL_REGULAR_EXPRESSION "FUNNELFC RESULT FAIL" LABELS firmware)

# The control chain's and the estimator's cost per step on the M4F, in instructions under QEMU -icount, within
# their budgets (kChainTargetInstructions, kEstimatorTargetInstructions).
add_test(NAME firmware.cost.netduinoplus2_chain_within_target
         COMMAND /usr/bin/python3 ${_root}/tools/fw_cost.py --require-target
                 --elf ${FUNNELFC_FW_BENCH_ELF}
                 --output ${CMAKE_CURRENT_BINARY_DIR}/fw_cost.json)
set_tests_properties(firmware.cost.netduinoplus2_chain_within_target PROPERTIES FIXTURES_REQUIRED fw_netduinoplus2
                     FIXTURES_SETUP fw_cost_json TIMEOUT 60 LABELS firmware)
add_test(NAME firmware.cost.netduinoplus2_json
         COMMAND /usr/bin/python3 ${_fw}/test_fw_cost_json.py ${CMAKE_CURRENT_BINARY_DIR}/fw_cost.json)
set_tests_properties(firmware.cost.netduinoplus2_json PROPERTIES FIXTURES_REQUIRED fw_cost_json TIMEOUT 30
                     LABELS firmware)
endif()

# Board manifests, checked with the host compiler (they are constexpr data; no cross toolchain needed).
set(_hal_includes ${_root}/hal/include ${_root}/hal/stm32/common/include ${_root}/hal/stm32/f4/include
                  ${_root}/hal/stm32/h7/include)
# Every board manifest sets its control timer from the vehicle's rate (generated): the checks generate the vehicle
# headers first (expect_compile.cmake, VEHICLE).
set(_vehicle_args -DVEHICLE=${_root}/board_configs/paper_quad/vehicle.toml
                  -DSCENARIO=${_root}/sim_host/scenarios/paper.toml -DPYTHON=/usr/bin/python3
                  -DGENERATOR=${_root}/tools/vehicle_gen.py)
function(funnelfc_board_check name board source)
  cmake_parse_arguments(ARG "" "EXPECT_ERROR;EXPECT_NOTE" "" ${ARGN})
  set(extra ${_vehicle_args} -DWORKDIR=${CMAKE_CURRENT_BINARY_DIR}/board_check/${name})
  if(ARG_EXPECT_ERROR)
    list(APPEND extra "-DEXPECT_ERROR=${ARG_EXPECT_ERROR}")
  endif()
  if(ARG_EXPECT_NOTE)
    list(APPEND extra "-DEXPECT_NOTE=${ARG_EXPECT_NOTE}")
  endif()
  string(REPLACE ";" "|" includes "${_root}/board_configs/${board};${_hal_includes}")
  add_test(NAME firmware.board.${name}
           COMMAND ${CMAKE_COMMAND} -DCXX=${CMAKE_CXX_COMPILER} -DSOURCE=${_fw}/bad_boards/${source}
                   "-DINCLUDES=${includes}" ${extra} -P ${_fw}/expect_compile.cmake)
  set_tests_properties(firmware.board.${name} PROPERTIES LABELS firmware)
endfunction()
foreach(board netduinoplus2 f405_generic h743_generic)
  funnelfc_board_check(${board}_is_valid ${board} good_board.cpp)
endforeach()
funnelfc_board_check(impossible_loop_rate_fails_the_build netduinoplus2 loop_rate.cpp
                     EXPECT_ERROR "board bad_loop_rate: control rate not reachable exactly"
                     EXPECT_NOTE "ControlRateReachable<false, 1000000000, 7000, 32>")
funnelfc_board_check(pin_used_twice_fails_the_build netduinoplus2 pin_twice.cpp
                     EXPECT_ERROR "board bad_pin_twice: a pin is used twice"
                     EXPECT_NOTE "PinUsedTwice<funnelfc::hal::stm32::Port::B, 6>")

add_test(NAME firmware.vehicle_gen COMMAND /usr/bin/python3 ${_fw}/test_vehicle_gen.py)
set_tests_properties(firmware.vehicle_gen PROPERTIES LABELS firmware)

# The vehicle's generated configuration against the firmware's rules, at compile time (host compiler).
get_target_property(_eigen_includes Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
function(funnelfc_vehicle_check name)
  cmake_parse_arguments(ARG "" "EDIT_OLD;EDIT_NEW;EXPECT_ERROR;EXPECT_NOTE" "" ${ARGN})
  set(extra ${_vehicle_args} -DWORKDIR=${CMAKE_CURRENT_BINARY_DIR}/vehicle_check/${name})
  if(ARG_EDIT_OLD)
    list(APPEND extra "-DEDIT_OLD=${ARG_EDIT_OLD}" "-DEDIT_NEW=${ARG_EDIT_NEW}")
  endif()
  if(ARG_EXPECT_ERROR)
    list(APPEND extra "-DEXPECT_ERROR=${ARG_EXPECT_ERROR}" "-DEXPECT_NOTE=${ARG_EXPECT_NOTE}")
  endif()
  string(REPLACE ";" "|" includes "${_root}/firmware/task/include;${_root}/firmware/control/include;${_root}/firmware/estimation/include;${_hal_includes};${_eigen_includes}")
  add_test(NAME firmware.vehicle.${name}
           COMMAND ${CMAKE_COMMAND} -DCXX=${CMAKE_CXX_COMPILER} -DSOURCE=${_fw}/bad_vehicles/vehicle.cpp
                   "-DINCLUDES=${includes}" ${extra} -P ${_fw}/expect_compile.cmake)
  set_tests_properties(firmware.vehicle.${name} PROPERTIES LABELS firmware)
endfunction()
set(_refused "breaks a rule of task::validateConfig")
funnelfc_vehicle_check(paper_quad_is_valid)
# The robust variant: the header applies control::robustVariant() in its constexpr initializer, checked the same way.
funnelfc_vehicle_check(robust_variant_is_valid EDIT_OLD "variant = \"paper\"" EDIT_NEW "variant = \"robust\"")
funnelfc_vehicle_check(negative_funnel_width_fails_the_build EDIT_OLD "delta0 = 0.3" EDIT_NEW "delta0 = -0.3"
                       EXPECT_ERROR "${_refused}"
                       EXPECT_NOTE "DiagnosticText{\"gains.yaw.delta0\"}, funnelfc::task::DiagnosticText{\"expected a finite number > 0\"}, -3[.0-9]*e-1f")
funnelfc_vehicle_check(rate_without_whole_microsecond_period_fails_the_build
                       EDIT_OLD "control_rate_hz = 1000" EDIT_NEW "control_rate_hz = 3000" EXPECT_ERROR "${_refused}"
                       EXPECT_NOTE "\"controller.control_rate_hz\"}.*whose period is a whole number of microseconds\"}, [^,]*, 3000")
funnelfc_vehicle_check(rotors_that_cannot_lift_fail_the_build
                       EDIT_OLD "omega_max_rad_s = 1400.0" EDIT_NEW "omega_max_rad_s = 900.0" EXPECT_ERROR "${_refused}"
                       EXPECT_NOTE "\"rotors.omega_max_rad_s\"}.*lift 4.b.omega_max.2 > m.g\"}, 9.0e.2f")
funnelfc_vehicle_check(recovery_above_guard_fails_the_build
                       EDIT_OLD "funnel_recovery_ratio = 0.6" EDIT_NEW "funnel_recovery_ratio = 0.995"
                       EXPECT_ERROR "${_refused}"
                       EXPECT_NOTE "\"controller.funnel_recovery_ratio\"}.*expected < funnel_guard\"}, 9.9")
funnelfc_vehicle_check(mass_beyond_the_float_range_fails_the_build EDIT_OLD "mass_kg = 0.8" EDIT_NEW "mass_kg = 1e300"
                       EXPECT_ERROR "${_refused}" EXPECT_NOTE "\"vehicle.mass_kg\"}.*> 0\"}, [+]Inf")
funnelfc_vehicle_check(nan_inertia_fails_the_build EDIT_OLD "inertia_kg_m2 = [0.082, 0.082, 0.149]"
                       EDIT_NEW "inertia_kg_m2 = [0.082, nan, 0.149]" EXPECT_ERROR "${_refused}"
                       EXPECT_NOTE "\"vehicle.inertia_kg_m2.1.\"}.*QNaN")

# The images' powf against double precision (host build of the same header).
funnelfc_add_gtest(test_fast_powf SOURCES test_fast_powf.cpp LIBS funnelfc_firmware_flags LABELS unit)
target_include_directories(test_fast_powf PRIVATE ${_root}/firmware/app/include)
add_test(NAME firmware.image_check COMMAND /usr/bin/python3 ${_fw}/test_fw_image_check.py)
set_tests_properties(firmware.image_check PROPERTIES LABELS firmware)
