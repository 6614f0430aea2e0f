| kbios_stubs.S: one BIOS call stub per entry of KHEP_K2_BIOS_CALLS
| (kbios_codes.h), our own code, shaped like the K-Team library stubs seen
| by disassembly (hardware sheet 8.5):
|
|	link	%fp,#0
|	move.l	<arg n-1> ... <arg 0>, -(%sp)	| first argument lowest
|	trap	#0 (or #6)
|	.short	<function code>			| read by the BIOS, skipped
|	lea	4n(%sp),%sp
|	unlk	%fp
|	rts					| result in d0
|
| Each stub is weak and in its own section: the K-Team library, when linked
| (KHEP_KTEAM_LIB), wins for every name it defines, and --gc-sections drops
| the stubs nobody calls. The arguments are re-pushed rather than left in
| place because that is what the BIOS was built against.

#include "kbios_codes.h"

	.macro	KSTUB name, trapno, code, nargs
	.section .text.kbios.\name,"ax",@progbits
	.weak	\name
	.type	\name,@function
	.balign	2
\name:
	link.w	%fp,#0
	| After each push the next-lower argument sits at the same offset.
	.rept	\nargs
	move.l	(4+4*\nargs)(%sp),-(%sp)
	.endr
	trap	#\trapno
	.short	\code
	.if	\nargs
	lea	(4*\nargs)(%sp),%sp
	.endif
	unlk	%fp
	rts
	.size	\name,.-\name
	.endm

#define KHEP_K2_X_STUB(trap, code, name, nargs, conf, src) \
	KSTUB name, trap, code, nargs ;
KHEP_K2_BIOS_CALLS(KHEP_K2_X_STUB)

	.section .note.GNU-stack,"",@progbits
