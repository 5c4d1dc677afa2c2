/* Memory of the MPS2 AN386 image as qemu models it: 4 MB of code SSRAM at 0,
 * 4 MB of data SRAM at 0x20000000 (the ELF is loaded as linked; nothing is copied). */
MEMORY
{
  CODE (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  DATA (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}
ENTRY(Reset_Handler)
SECTIONS
{
  .text : { KEEP(*(.vectors)) *(.text*) *(.rodata*) KEEP(*(.init)) KEEP(*(.fini)) } > CODE
  .ARM.exidx : { *(.ARM.exidx*) } > CODE
  .init_array : { __init_array_start = .; KEEP(*(.init_array*)) __init_array_end = .; } > CODE
  .fini_array : { __fini_array_start = .; KEEP(*(.fini_array*)) __fini_array_end = .; } > CODE
  .preinit_array : { __preinit_array_start = .; KEEP(*(.preinit_array*)) __preinit_array_end = .; } > CODE
  .data : { *(.data*) } > DATA
  .bss : { __bss_start__ = .; *(.bss*) *(COMMON) __bss_end__ = .; } > DATA
  end = .;
  _end = .;
  __end__ = .;
  __stack_top = ORIGIN(DATA) + LENGTH(DATA);
}
