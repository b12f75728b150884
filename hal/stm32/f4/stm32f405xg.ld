/* STM32F405xG / F407xG: 1 MiB flash, 128 KiB SRAM (SRAM1 + SRAM2), 64 KiB CCM (core-coupled, no DMA).
   The main stack sits at the bottom of SRAM, below .data and .bss: an overflow runs into the reserved region
   below 0x20000000 and faults instead of silently overwriting static data. CCM holds what is placed in a
   .ccm section explicitly (nothing by default; QEMU's netduinoplus2 does not map CCM). */
ENTRY(funnelfcResetHandler)

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 1024K
  SRAM  (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
  CCM   (rw)  : ORIGIN = 0x10000000, LENGTH = 64K
}

__stack_size = DEFINED(__stack_size) ? __stack_size : 4K;

INCLUDE funnelfc_sections.ld

SECTIONS
{
  .ccm (NOLOAD) : { . = ALIGN(4); *(.ccm .ccm.*) . = ALIGN(4); } > CCM
}
