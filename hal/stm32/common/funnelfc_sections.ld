/* Sections shared by every STM32 image: the family script defines FLASH and SRAM and __stack_size, then
   includes this. */
SECTIONS
{
  .isr_vector :
  {
    . = ALIGN(1024);             /* VTOR: the table size rounded up to a power of two (H743: 166 vectors) */
    __isr_vector_start = .;
    KEEP(*(.isr_vector))
    . = ALIGN(4);
  } > FLASH

  .text :
  {
    *(.text .text.*)
    *(.glue_7) *(.glue_7t) *(.vfp11_veneer) *(.v4_bx)
    . = ALIGN(4);
  } > FLASH

  .rodata :
  {
    *(.rodata .rodata.*)
    . = ALIGN(4);
  } > FLASH

  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
  .ARM.exidx :
  {
    __exidx_start = .;
    *(.ARM.exidx* .gnu.linkonce.armexidx.*)
    __exidx_end = .;
  } > FLASH

  .preinit_array :
  {
    __preinit_array_start = .;
    KEEP(*(.preinit_array*))
    __preinit_array_end = .;
  } > FLASH
  .init_array :
  {
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array*))
    __init_array_end = .;
  } > FLASH

  /* The image never exits: static destructors are never run. */
  /DISCARD/ : { *(.fini_array*) *(.fini) }

  .stack (NOLOAD) :
  {
    . = ALIGN(8);
    __stack_start = .;
    . = . + __stack_size;
    . = ALIGN(8);
    _estack = .;
  } > SRAM

  _sidata = LOADADDR(.data);
  .data :
  {
    . = ALIGN(4);
    _sdata = .;
    *(.data .data.*)
    . = ALIGN(4);
    _edata = .;
  } > SRAM AT > FLASH

  .bss (NOLOAD) :
  {
    . = ALIGN(4);
    _sbss = .;
    *(.bss .bss.*)
    *(COMMON)
    . = ALIGN(4);
    _ebss = .;
  } > SRAM

  /* No heap: nothing provides one (and nothing may ask for one; the build checks the symbols). */
  ASSERT(_estack <= _sdata, "stack must sit below .data")
}
