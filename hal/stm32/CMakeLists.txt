# MCU HAL backend for STM32: startup and vector table, linker scripts, clock set-up, control timer, cycle
# counter, UART, PWM motors. Exactly one family is compiled into an image: the board's (FUNNELFC_MCU_FAMILY, f4
# or h7, from board_configs/<board>/board.cmake). The family-independent drivers are header templates on the
# family's operations struct; the family folder holds its registers, clock tree and linker script.
set(_family ${FUNNELFC_MCU_FAMILY})
if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${_family}/src/clock.cpp)
  message(FATAL_ERROR "board ${FUNNELFC_BOARD}: FUNNELFC_MCU_FAMILY '${_family}' is not a family of hal/stm32 (f4, h7)")
endif()

add_library(funnelfc_hal_stm32 STATIC common/src/startup.cpp ${_family}/src/clock.cpp)
target_include_directories(funnelfc_hal_stm32 PUBLIC common/include ${_family}/include)
target_link_libraries(funnelfc_hal_stm32 PUBLIC funnelfc_hal PRIVATE funnelfc_firmware_flags)

set(FUNNELFC_LINKER_SCRIPT_PATH ${CMAKE_CURRENT_SOURCE_DIR}/${_family}/${FUNNELFC_LINKER_SCRIPT} PARENT_SCOPE)
set(FUNNELFC_LINKER_INCLUDE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/common PARENT_SCOPE)
if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${_family}/${FUNNELFC_LINKER_SCRIPT})
  message(FATAL_ERROR "board ${FUNNELFC_BOARD}: no linker script ${_family}/${FUNNELFC_LINKER_SCRIPT} in hal/stm32")
endif()
