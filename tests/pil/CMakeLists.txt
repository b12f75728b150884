# Processor-in-the-loop: the netduinoplus2 -pil image in QEMU through PilLink (sim_host/pil). Every test boots the
# image that the firmware.build.netduinoplus2 fixture cross-builds (tests/firmware), so each carries
# FIXTURES_REQUIRED fw_netduinoplus2 (funnelfc_add_gtest passes PROPERTIES to every discovered test).
# The images' paths come from FUNNELFC_FW_BUILD_DIR (tests/CMakeLists.txt), where the fixture builds them.
funnelfc_add_gtest(test_pil SOURCES test_pil.cpp LIBS funnelfc_pil funnelfc_sim LABELS pil
                   SLOW "MotorCommandsAgreeWithTheHostControlTask|BitIdenticalFramesAcrossQemuRunsAndTransports"
                   PROPERTIES FIXTURES_REQUIRED fw_netduinoplus2 TIMEOUT 60)
target_compile_definitions(test_pil PRIVATE FUNNELFC_PIL_IMAGE="${FUNNELFC_FW_PIL_ELF}"
                                            FUNNELFC_PIL_REALISTIC_IMAGE="${FUNNELFC_FW_PIL_REALISTIC_ELF}"
                                            FUNNELFC_FLIGHT_IMAGE="${FUNNELFC_FW_FLIGHT_ELF}")

find_package(nlohmann_json 3.10 REQUIRED)

# The whole 80 s paper run in PIL (~15 s over the semihosting console; alone), beside SITL, and its capture decoded;
# the same stretch over both transports.
funnelfc_add_gtest(test_pil_paper SOURCES test_pil_paper.cpp LIBS nlohmann_json::nlohmann_json funnelfc_ulog LABELS pil slow SERIAL
                   PROPERTIES FIXTURES_REQUIRED fw_netduinoplus2 TIMEOUT 600)
target_compile_definitions(test_pil_paper PRIVATE FUNNELFC_PIL_IMAGE="${FUNNELFC_FW_PIL_ELF}"
                                                  FUNNEL_PIL_DECODE_EXE="$<TARGET_FILE:funnel-pil-decode>"
                                                  FUNNEL_TELEMETRY_EXE="$<TARGET_FILE:funnel-telemetry>")
add_dependencies(test_pil_paper funnel-sim funnel-pil-decode funnel-telemetry)

# The realistic scenario in PIL: its image flies on the on-board estimator, fed RAW_SENSOR frames. CI flies the
# whole 80 s run (about 15 s over the semihosting console), beside SITL (docs/testing.md).
funnelfc_add_gtest(test_pil_realistic SOURCES test_pil_realistic.cpp LIBS nlohmann_json::nlohmann_json LABELS pil
                   SLOW "TheImageFliesTheWholeRun"
                   SERIAL PROPERTIES FIXTURES_REQUIRED fw_netduinoplus2 TIMEOUT 900)
target_compile_definitions(test_pil_realistic PRIVATE FUNNELFC_PIL_REALISTIC_IMAGE="${FUNNELFC_FW_PIL_REALISTIC_ELF}"
                                                      FUNNELFC_PIL_IMAGE="${FUNNELFC_FW_PIL_ELF}")
add_dependencies(test_pil_realistic funnel-sim)
