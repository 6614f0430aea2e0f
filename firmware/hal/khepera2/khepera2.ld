/*
 * khepera2.ld: the robot image (hardware sheet 8.4). Numbers repeat
 * kbios_codes.h (KHEP_K2_*); tests/image checks the result against it.
 *
 *   0x108000 .. 0x13FFFF  user RAM the S-loader accepts (UNCERTAIN end)
 *   0x108000              load address and entry: bra.w, header, start
 *   text, rodata, data    loaded by the S-loader (no copy at start)
 *   bss                   cleared by crt0.S
 *   .. 0x138000           image limit (KHEP_K2_IMAGE_LIMIT)
 *   0x138000 .. 0x140000  stack, 32 KiB, initial SP 0x140000
 */
OUTPUT_FORMAT("elf32-m68k")
OUTPUT_ARCH(m68k)
ENTRY(_start)

MEMORY
{
	uram (rwx) : ORIGIN = 0x00108000, LENGTH = 0x00030000 /* up to the image limit */
}

__stack_top = 0x00140000;

/* Code read-execute, data read-write (no RWX segment). */
PHDRS
{
	text PT_LOAD FLAGS(5);
	data PT_LOAD FLAGS(6);
}

SECTIONS
{
	.text 0x00108000 : {
		KEEP(*(.text.start))
		*(.text .text.*)
	} > uram :text
	.rodata : {
		*(.rodata .rodata.*)
	} > uram :text
	.data : ALIGN(4) {
		*(.data .data.*)
		. = ALIGN(4);
	} > uram :data
	__load_end = .;
	.bss (NOLOAD) : ALIGN(4) {
		__bss_start = .;
		*(.bss .bss.* COMMON)
		. = ALIGN(4);
		__bss_end = .;
	} > uram :data
	_end = .;

	/DISCARD/ : {
		*(.comment) *(.note .note.*) *(.eh_frame*) *(.init_array*) *(.fini_array*)
	}
}

ASSERT(_start == 0x00108000, "the entry bra.w must sit at 0x108000")
ASSERT(k2_start == 0x00108034, "the start code must follow the 48-byte header")
ASSERT(_end <= 0x00138000, "image + bss reach into the 32 KiB stack")
