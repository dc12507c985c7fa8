/* Memory of QEMU's mps2-an386 (ARM MPS2 with the AN386 image: a Cortex-M4 with FPU):
 * 4 MB of SSRAM at 0x0 for code, 4 MB at 0x20000000 for data. The vector table sits at 0x0. */
MEMORY
{
  CODE (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM  (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}
ENTRY(Reset_Handler)
SECTIONS
{
  .text : {
    KEEP(*(.vectors))
    *(.text*)
    *(.rodata*)
    . = ALIGN(4);
  } > CODE
  .ARM.exidx : { *(.ARM.exidx*) } > CODE
  __etext = ALIGN(4);
  .data : AT(__etext) { __data_start = .; *(.data*) . = ALIGN(4); __data_end = .; } > RAM
  .bss (NOLOAD) : { __bss_start__ = .; *(.bss*) *(COMMON) . = ALIGN(8); __bss_end__ = .; } > RAM
  end = .;                                   /* the heap (newlib's sbrk) starts here */
  __stack_top = ORIGIN(RAM) + LENGTH(RAM);
}
