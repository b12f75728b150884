# Processor-in-the-loop: the netduinoplus2 -pil image in QEMU through PilLink (sim_host/pil). Every test boots the
# image that the firmware.build.netduinoplus2 fixture cross-builds (tests/firmware), so each carries
# FIXTURES_REQUIRED fw_netduinoplus2 (funnelfc_add_gtest passes PROPERTIES to every discovered test).
set(_fw_dir ${PROJECT_SOURCE_DIR}/build/fw-netduinoplus2)
funnelfc_add_gtest(test_pil SOURCES test_pil.cpp LIBS funnelfc_pil funnelfc_sim
                   PROPERTIES FIXTURES_REQUIRED fw_netduinoplus2 TIMEOUT 60)
target_compile_definitions(test_pil PRIVATE FUNNELFC_PIL_IMAGE="${_fw_dir}/funnelfc-netduinoplus2-pil.elf"
                                            FUNNELFC_FLIGHT_IMAGE="${_fw_dir}/funnelfc-netduinoplus2.elf")
