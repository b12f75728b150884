# Netduino Plus 2 (STM32F405RG) as QEMU emulates it: `qemu-system-arm -M netduinoplus2`.
# Build data of the board; the hardware manifest is board.hpp.
set(FUNNELFC_MCU_CPU cortex-m4)
set(FUNNELFC_MCU_FPU fpv4-sp-d16)
set(FUNNELFC_MCU_FAMILY f4)
set(FUNNELFC_MCU_NAME stm32f405rg)
set(FUNNELFC_LINKER_SCRIPT stm32f405xg.ld)   # in hal/stm32/<family>/
set(FUNNELFC_VEHICLE paper_quad)             # board_configs/<vehicle>/vehicle.toml: vehicle, limits, gains
set(FUNNELFC_SCENARIO sim_host/scenarios/paper.toml)  # the reference (and fault) the images fly
set(FUNNELFC_FLASH_BUDGET_BYTES 131072)      # the image budget: flash <= 128 KiB
set(FUNNELFC_RAM_BUDGET_BYTES 32768)         # the image budget: static RAM (.data + .bss) <= 32 KiB
set(FUNNELFC_QEMU_MACHINE netduinoplus2)     # the image can be booted in QEMU
