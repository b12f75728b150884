/* STM32H743xI: 2 MiB flash, 128 KiB DTCM (core-coupled, zero wait state, no DMA), 512 KiB AXI SRAM, 288 KiB
   SRAM1-3 (D2), 64 KiB SRAM4 (D3), 64 KiB ITCM. Stack, .data and .bss live in DTCM: the control task's state
   is touched every period and never by DMA. Buffers for DMA go to AXI SRAM (.axi, none yet). */
ENTRY(funnelfcResetHandler)

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 2048K
  SRAM  (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
  AXI   (rw)  : ORIGIN = 0x24000000, LENGTH = 512K
  ITCM  (rwx) : ORIGIN = 0x00000000, LENGTH = 64K
}

__stack_size = DEFINED(__stack_size) ? __stack_size : 4K;

INCLUDE funnelfc_sections.ld

SECTIONS
{
  .axi (NOLOAD) : { . = ALIGN(32); *(.axi .axi.*) . = ALIGN(32); } > AXI
}
