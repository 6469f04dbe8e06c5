/* STM32L476RG: 1 MB flash at 0x0800 0000 (two banks of 256 pages of 2 KB), 96 KB SRAM1 at
 * 0x2000 0000 (SRAM2, 32 KB at 0x1000 0000, is left free). The last flash page (bank 2,
 * page 255, 0x080F F800) holds the parameter record and is kept out of the program. The link
 * fails when .data and .bss leave less than STACK_RESERVE below the top of RAM. */
MEMORY {
    FLASH (rx) : ORIGIN = 0x08000000, LENGTH = 1024K - 2K
    PARAMS (r) : ORIGIN = 0x080FF800, LENGTH = 2K
    RAM (rwx) : ORIGIN = 0x20000000, LENGTH = 96K
}
ENTRY(Reset_Handler)
_estack = ORIGIN(RAM) + LENGTH(RAM);
/* The stack grows down from the top of RAM towards .bss; the self-test measured 928 bytes at
 * the deepest (the core's calls and an interrupt on top), so 4 KB are kept for it. */
STACK_RESERVE = 4K;
SECTIONS {
    .isr_vector : { KEEP(*(.isr_vector)) } > FLASH
    .text : { *(.text*) *(.rodata*) . = ALIGN(4); } > FLASH
    .ARM.exidx : { *(.ARM.exidx*) } > FLASH
    _sidata = LOADADDR(.data);
    .data : { . = ALIGN(4); _sdata = .; *(.data*) . = ALIGN(4); _edata = .; } > RAM AT > FLASH
    .bss (NOLOAD) : { . = ALIGN(4); _sbss = .; *(.bss*) *(COMMON) . = ALIGN(4); _ebss = .; } > RAM
    .stack (NOLOAD) : { . = ALIGN(8); _sstack = .; . = . + STACK_RESERVE; } > RAM
}
ASSERT(_ebss + STACK_RESERVE <= _estack, "RAM: .data and .bss leave less than the stack reserve")
