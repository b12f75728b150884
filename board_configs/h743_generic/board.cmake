# A generic STM32H743 flight controller (Cortex-M7 at 480 MHz, 8 MHz crystal, motors on TIM1/TIM8, UART1).
set(FUNNELFC_MCU_CPU cortex-m7)
set(FUNNELFC_MCU_FPU fpv5-d16)
set(FUNNELFC_MCU_FAMILY h7)
set(FUNNELFC_MCU_NAME stm32h743vi)
set(FUNNELFC_LINKER_SCRIPT stm32h743xi.ld)
set(FUNNELFC_VEHICLE paper_quad)
set(FUNNELFC_SCENARIO sim_host/scenarios/paper.toml)  # the reference (and fault) the images fly
set(FUNNELFC_FLASH_BUDGET_BYTES 2097152)     # the part: 2 MiB flash
set(FUNNELFC_RAM_BUDGET_BYTES 131072)        # DTCM, where .data and .bss live
set(FUNNELFC_QEMU_MACHINE "")
