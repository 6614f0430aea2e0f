| crt0.S: start of the robot image, laid out like the public Khepera II
| images (hardware sheet 8.4):
|
|   0x108000  bra.w to the start code          (S7 entry, first load address)
|   0x108004  48-byte header area              (ours, see below)
|   0x108034  start code: SP = 0x140000, clear BSS, call main
|
| Header, default (our own fields; the K-Team header semantics are NOT
| known, and nothing here claims them):
|   +0x04  "KHEP"                 magic of this project
|   +0x08  1                      layout version of this header
|   +0x0C  load address           0x108000
|   +0x10  loaded bytes           text + data, what the S-records carry
|   +0x14  image bytes            text + data + bss
|   +0x18  bss start
|   +0x1C  bss end
|   +0x20  initial stack pointer  0x140000
|   +0x24  address of khep_k2_build_info (main.c: versions)
|   +0x28  0, 0, 0                reserved
|
| With KHEP_K2_OBSERVED_HEADER defined (CMake option of the same name) the
| area instead repeats the values seen in the two public images, at their
| offsets, computed for this image: "FUUA", load address, image bytes, bss
| end, 0x138000, 0, 0x01000000, 0, 1, 0x108004, 0, 0. What they mean is
| UNCERTAIN; the option exists only for trying the flash route
| (run user-flash), which might check them.

#include "kbios_codes.h"

	.section .text.start,"ax",@progbits
	.globl	_start
	.type	_start,@function
_start:
	bra.w	k2_start

k2_header:
#ifdef KHEP_K2_OBSERVED_HEADER
	.long	0x46555541
	.long	_start
	.long	_end - _start
	.long	_end
	.long	KHEP_K2_IMAGE_LIMIT
	.long	0
	.long	0x01000000
	.long	0
	.long	1
	.long	k2_header
	.long	0
	.long	0
#else
	.ascii	"KHEP"
	.long	1
	.long	_start
	.long	__load_end - _start
	.long	_end - _start
	.long	__bss_start
	.long	__bss_end
	.long	__stack_top
	.long	khep_k2_build_info
	.long	0
	.long	0
	.long	0
#endif

	.org	KHEP_K2_START_ADDR - KHEP_K2_LOAD_ADDR
	.globl	k2_start
k2_start:
	lea	__stack_top,%sp
	lea	__bss_start,%a0
	lea	__bss_end,%a1
	bra.s	2f
1:	clr.l	(%a0)+
2:	cmpa.l	%a1,%a0
	bcs.s	1b
	jsr	main
	| main never returns; if it did, keep yielding to the BIOS tasks.
3:	pea	1000
	jsr	tim_suspend_task
	addq.l	#4,%sp
	bra.s	3b
	.size	_start,.-_start

	.section .note.GNU-stack,"",@progbits
