# The DDS edge of the host: Fast DDS telemetry, status and commands, and funnel-telemetry.
# Type support is generated from idl/funnelfc.idl by fastddsgen at build time, into the build tree only.
find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)
find_program(FASTDDSGEN fastddsgen REQUIRED)  # Debian's fastddsgen (needs a Java runtime)

set(funnelfc_idl ${CMAKE_CURRENT_SOURCE_DIR}/idl/funnelfc.idl)
set(funnelfc_gen_dir ${CMAKE_CURRENT_BINARY_DIR}/generated/funnelfc_msgs)
set(funnelfc_gen_files
  ${funnelfc_gen_dir}/funnelfc.h
  ${funnelfc_gen_dir}/funnelfc.cxx
  ${funnelfc_gen_dir}/funnelfcPubSubTypes.h
  ${funnelfc_gen_dir}/funnelfcPubSubTypes.cxx)
# -typeros2: types registered under ROS 2 names (funnelfc_msgs::msg::dds_::Telemetry_).
add_custom_command(
  OUTPUT ${funnelfc_gen_files}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${funnelfc_gen_dir} ${CMAKE_CURRENT_BINARY_DIR}/fastddsgen_tmp
  COMMAND ${FASTDDSGEN} -typeros2 -replace -d ${funnelfc_gen_dir} -t ${CMAKE_CURRENT_BINARY_DIR}/fastddsgen_tmp
          ${funnelfc_idl}
  DEPENDS ${funnelfc_idl}
  COMMENT "fastddsgen: type support from sim_host/dds/idl/funnelfc.idl"
  VERBATIM)

# Generated code is not ours: built without the project's -Werror, its headers included as system headers.
add_library(funnelfc_dds_types STATIC ${funnelfc_gen_dir}/funnelfc.cxx ${funnelfc_gen_dir}/funnelfcPubSubTypes.cxx)
target_include_directories(funnelfc_dds_types SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(funnelfc_dds_types PUBLIC fastrtps fastcdr)

# The vehicle's publisher and the ground station's link: the HAL records and the ground interface only.
add_library(funnelfc_dds STATIC
  src/dds_internal.cpp
  src/dds_publisher.cpp
  src/ground_link.cpp
  src/security.cpp
  src/topics.cpp
  src/types.cpp)
target_include_directories(funnelfc_dds PUBLIC include)
find_package(OpenSSL REQUIRED)  # DDS Security material checked before Fast DDS loads it (src/security.cpp)
target_link_libraries(funnelfc_dds
  PUBLIC funnelfc_ground funnelfc_plant funnelfc_hal_host funnelfc_text Threads::Threads
  PRIVATE funnelfc_dds_types funnelfc_host_flags OpenSSL::Crypto)

# The run's DDS link: the publisher as the run core's observer and command source (funnel-sim --dds).
add_library(funnelfc_dds_run STATIC src/run_link.cpp)
target_link_libraries(funnelfc_dds_run PUBLIC funnelfc_dds funnelfc_sim PRIVATE funnelfc_host_flags)
