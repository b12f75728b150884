# A generic STM32F405 flight controller (the common F4 layout: 8 MHz crystal, motors on TIM3/TIM8, UART1).
set(FUNNELFC_MCU_CPU cortex-m4)
set(FUNNELFC_MCU_FPU fpv4-sp-d16)
set(FUNNELFC_MCU_FAMILY f4)
set(FUNNELFC_MCU_NAME stm32f405rg)
set(FUNNELFC_LINKER_SCRIPT stm32f405xg.ld)
set(FUNNELFC_VEHICLE paper_quad)
set(FUNNELFC_SCENARIO sim_host/scenarios/paper.toml)  # the reference (and fault) the images fly
set(FUNNELFC_FLASH_BUDGET_BYTES 1048576)     # the part: 1 MiB flash
set(FUNNELFC_RAM_BUDGET_BYTES 131072)        # the part: 128 KiB SRAM
set(FUNNELFC_QEMU_MACHINE "")                # not emulated: build and link only
