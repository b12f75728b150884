# Processor-in-the-loop: the netduinoplus2 -pil image in QEMU through PilLink (sim_host/pil). Every test boots the
# image that the firmware.build.netduinoplus2 fixture cross-builds (tests/firmware), so each carries
# FIXTURES_REQUIRED fw_netduinoplus2 (funnelfc_add_gtest passes PROPERTIES to every discovered test).
set(_fw_dir ${PROJECT_SOURCE_DIR}/build/fw-netduinoplus2)
funnelfc_add_gtest(test_pil SOURCES test_pil.cpp LIBS funnelfc_pil funnelfc_sim
                   PROPERTIES FIXTURES_REQUIRED fw_netduinoplus2 TIMEOUT 60)
target_compile_definitions(test_pil PRIVATE FUNNELFC_PIL_IMAGE="${_fw_dir}/funnelfc-netduinoplus2-pil.elf"
                                            FUNNELFC_FLIGHT_IMAGE="${_fw_dir}/funnelfc-netduinoplus2.elf")

find_package(nlohmann_json 3.10 REQUIRED)

# The whole 80 s paper run in PIL (minutes: alone, with a long timeout), beside SITL, and its capture decoded.
funnelfc_add_gtest(test_pil_paper SOURCES test_pil_paper.cpp LIBS nlohmann_json::nlohmann_json SERIAL
                   PROPERTIES FIXTURES_REQUIRED fw_netduinoplus2 TIMEOUT 1800)
target_compile_definitions(test_pil_paper PRIVATE FUNNELFC_PIL_IMAGE="${_fw_dir}/funnelfc-netduinoplus2-pil.elf"
                                                  FUNNEL_PIL_DECODE_EXE="$<TARGET_FILE:funnel-pil-decode>"
                                                  FUNNEL_TELEMETRY_EXE="$<TARGET_FILE:funnel-telemetry>")
add_dependencies(test_pil_paper funnel-sim funnel-pil-decode funnel-telemetry)
