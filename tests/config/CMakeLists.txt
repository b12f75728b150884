# The configuration model: the firmware's validation rules, the task refusing what breaks them, the host's
# one-line messages and the configuration fingerprint.
funnelfc_add_gtest(test_config SOURCES test_config_validation.cpp test_toml_limits.cpp LIBS funnelfc_config LABELS unit)

# An image's configuration, generated as for the image (tools/vehicle_gen.py --scenario-settings), against SITL's
# loading of the same scenario: the realistic PIL image's (the paper's law) and the same with the robust variant.
function(funnelfc_image_config_test name scenario)
  set(_generated ${CMAKE_CURRENT_BINARY_DIR}/generated_${name})
  set(_header ${_generated}/funnelfc/generated/vehicle.hpp)
  add_custom_command(
    OUTPUT ${_header} ${_generated}/funnelfc/generated/vehicle_rate.hpp
    COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/vehicle_gen.py
            ${PROJECT_SOURCE_DIR}/board_configs/paper_quad/vehicle.toml
            --scenario ${PROJECT_SOURCE_DIR}/sim_host/scenarios/${scenario} --scenario-settings -o ${_header}
    DEPENDS ${PROJECT_SOURCE_DIR}/tools/vehicle_gen.py ${PROJECT_SOURCE_DIR}/board_configs/paper_quad/vehicle.toml
            ${PROJECT_SOURCE_DIR}/sim_host/scenarios/${scenario}
    VERBATIM)
  funnelfc_add_gtest(${name} SOURCES test_image_config.cpp ${_header} LIBS funnelfc_config LABELS unit)
  target_include_directories(${name} PRIVATE ${_generated})
  target_compile_definitions(${name} PRIVATE FUNNELFC_IMAGE_SCENARIO="sim_host/scenarios/${scenario}")
endfunction()
funnelfc_image_config_test(test_image_config paper_realistic.toml)
funnelfc_image_config_test(test_image_config_robust paper_realistic_robust.toml)
