# Bad-input handling of the host: board and scenario files, the runner's start checks, the funnel-sim CLI.
funnelfc_add_gtest(test_scenario
  SOURCES test_scenario_load.cpp test_runner_start.cpp test_funnel_sim_cli.cpp test_recorder_format.cpp test_resident.cpp
          test_progress.cpp
  LIBS funnelfc_sim
  LABELS unit
  THREADS "RunRecorderMemory")  # the recorder's ring between the task's thread and its writer
add_dependencies(test_scenario funnel-sim)

# The run core does not depend on its edges: libfunnelfc_sim.a needs no Fast DDS, DDS-edge or PIL symbol. The
# controls run the same check on the edges' libraries, which must be seen to need them. gcc-nm reads the LTO
# objects of the host preset as well as plain ones.
find_program(FUNNELFC_GCC_NM NAMES gcc-nm-${CMAKE_CXX_COMPILER_VERSION_MAJOR} gcc-nm REQUIRED)
set(_edges "eprosima::|funnelfc::dds::|funnelfc::pil::|funnelfc::protocol::Frame")
function(funnelfc_link_check name target)
  add_test(NAME sim.core_links.${name}
           COMMAND ${CMAKE_COMMAND} -DNM=${FUNNELFC_GCC_NM} -DARCHIVE=$<TARGET_FILE:${target}>
                   "-DFORBIDDEN=${_edges}" ${ARGN} -P ${CMAKE_CURRENT_SOURCE_DIR}/core_links.cmake)
  set_tests_properties(sim.core_links.${name} PROPERTIES LABELS unit)
endfunction()
funnelfc_link_check(run_core_needs_no_dds_or_pil_symbol funnelfc_sim)
funnelfc_link_check(control_the_dds_link_needs_dds_symbols funnelfc_dds_run -DEXPECT_FOUND=ON)
funnelfc_link_check(control_the_pil_task_needs_pil_symbols funnelfc_pil_run -DEXPECT_FOUND=ON)
