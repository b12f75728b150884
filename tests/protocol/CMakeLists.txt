# The PIL wire protocol: CRC-32 against zlib, frame layout and round trips, the streaming decoder under corruption
# and fuzz (against a reference parser), and funnel-pil-decode's command line; the telemetry schema that the wire,
# the flight log, DDS and the CSV are produced from, and the IDL checked against it.
find_package(ZLIB REQUIRED)
funnelfc_add_gtest(test_protocol
  SOURCES test_crc32.cpp test_wire.cpp test_frame_decoder.cpp test_decoder_fuzz.cpp test_funnel_pil_decode_cli.cpp
          test_telemetry_schema.cpp
  LIBS funnelfc_protocol funnelfc_sim ZLIB::ZLIB
  LABELS unit)
# The schema's test reads the IDL's text, not the types generated from it.
target_compile_definitions(test_protocol PRIVATE
  FUNNEL_PIL_DECODE_EXE="$<TARGET_FILE:funnel-pil-decode>"
  FUNNELFC_IDL_FILE="${PROJECT_SOURCE_DIR}/sim_host/dds/idl/funnelfc.idl")
add_dependencies(test_protocol funnel-pil-decode)
