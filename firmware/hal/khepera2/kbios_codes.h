/*
 * kbios_codes.h: THE table of K-Team Khepera II BIOS function codes, and
 * every uncertain choice the robot board makes, in one place.
 *
 * Shared, unchanged, by three users (so they can never drift):
 *   - firmware/hal/khepera2/kbios_stubs.S expands the table into one call
 *     stub per entry (cpp in assembler mode: only #defines outside the
 *     __ASSEMBLER__ guard below);
 *   - firmware/hal/khepera2/kbios.h expands it into C prototypes;
 *   - khep-sim (C++) emulates the BIOS at its trap interface with it
 *     (issue 6). Nothing here is m68k-specific.
 *
 * How a call works (hardware sheet section 8.5, found by disassembling two
 * public Khepera II images; no K-Team document describes it): the stub
 * pushes the 32-bit arguments again, first argument at the lowest address,
 * executes `trap #0` (`trap #6` for the com_* group) followed by an inline
 * 16-bit function code, pops the arguments and returns the BIOS's d0. The
 * trap handler reads the code word at the stacked PC and resumes 2 bytes
 * after it.
 *
 * KHEP_K2_BIOS_CALLS(X) lists X(trap, code, name, nargs, confidence, source):
 *   trap        0 or 6, the trap vector
 *   code        the inline function code word (0x00..0xFF)
 *   name        the C symbol (K-Team's name where one is known, so that
 *               KHEP_KTEAM_LIB can link K-Team's own stubs instead)
 *   nargs       number of 32-bit arguments (0..5), literal digit
 *   confidence  KHEP_K2_CONFIRMED: the library call site in real onboard
 *                 object code was followed to this stub (section 8.5 table)
 *               KHEP_K2_INFERRED: deduced from the library's own use of the
 *                 code (newlib glue, install_task, busy loops) or from the
 *                 argument count plus a name seen in onboard C source
 *               KHEP_K2_GUESSED: only the argument count and the group
 *                 position are known; the name is our assignment
 *   source      where it comes from ("8.5" = hardware sheet section)
 * Every INFERRED or GUESSED entry is UNCERTAIN. hal_self_test() calls each
 * entry the board uses and reports what it returned, so a robot owner can
 * confirm the table in one run (README.md in this folder).
 */
#ifndef KHEP_KBIOS_CODES_H
#define KHEP_KBIOS_CODES_H

/* Confidence levels (also usable from assembler). */
#define KHEP_K2_CONFIRMED 2
#define KHEP_K2_INFERRED 1
#define KHEP_K2_GUESSED 0

/* clang-format off */
#define KHEP_K2_BIOS_CALLS(X)                                                          \
	/* tim: tasks and time (codes 0x10..0x1F) */                                   \
	X(0, 0x10, tim_reset,              0, KHEP_K2_INFERRED,  "8.5: called once when the first task is installed") \
	X(0, 0x11, tim_new_task,           3, KHEP_K2_INFERRED,  "8.5: (name, stack top, entry), wrapped by install_task; name ours") \
	X(0, 0x12, tim_kill_task,          1, KHEP_K2_INFERRED,  "8.5: kills a task by id; name ours") \
	X(0, 0x13, tim_suspend_task,       1, KHEP_K2_CONFIRMED, "8.5 table: tim_suspend_task(ms)") \
	X(0, 0x14, tim_generate_event,     0, KHEP_K2_CONFIRMED, "8.5 table") \
	X(0, 0x15, tim_wait_event,         1, KHEP_K2_CONFIRMED, "8.5 table: (task_id)") \
	X(0, 0x16, tim_get_task_id,        0, KHEP_K2_INFERRED,  "8.5: returns the caller's task id; name ours") \
	X(0, 0x17, tim_get_ticcount,       0, KHEP_K2_GUESSED,   "8.5: a no-argument tim code (0x17, 0x18 or 0x20); name from obstar") \
	X(0, 0x19, tim_switch_task,        0, KHEP_K2_INFERRED,  "8.5: yield, called by every busy-wait loop; name ours") \
	X(0, 0x1A, tim_lock,               0, KHEP_K2_INFERRED,  "8.5: opens critical sections") \
	X(0, 0x1B, tim_unlock,             0, KHEP_K2_INFERRED,  "8.5: closes critical sections") \
	X(0, 0x1C, tim_define_association, 2, KHEP_K2_CONFIRMED, "8.5 table: (name, ptr)") \
	X(0, 0x1D, tim_find_association,   1, KHEP_K2_CONFIRMED, "8.5 table: (name)") \
	/* mot: the two wheel controllers (0x30..0x3F); motor 0 left, 1 right */      \
	X(0, 0x30, mot_reset,              0, KHEP_K2_CONFIRMED, "8.5 table") \
	X(0, 0x31, mot_config_speed_1m,    4, KHEP_K2_CONFIRMED, "8.5 table: (motor, Kp, Ki, Kd)") \
	X(0, 0x33, mot_get_position,       1, KHEP_K2_GUESSED,   "8.5/8.6: one of the 1-argument mot codes 0x33, 0x3E (0x34 is get_speed)") \
	X(0, 0x34, mot_get_speed,          1, KHEP_K2_CONFIRMED, "8.5 table: (motor)") \
	X(0, 0x36, mot_stop,               0, KHEP_K2_INFERRED,  "8.5/8.6: the only no-argument mot code; NRS calls mot_stop()") \
	X(0, 0x39, mot_new_speed_2m,       2, KHEP_K2_CONFIRMED, "8.5 table; argument order see KHEP_K2_SPEED_2M_RIGHT_FIRST") \
	X(0, 0x3A, mot_config_position_1m, 4, KHEP_K2_INFERRED,  "8.5/8.6: the only other 4-argument mot code") \
	X(0, 0x3D, mot_config_profil_1m,   3, KHEP_K2_INFERRED,  "8.5/8.6: the only 3-argument mot code") \
	/* sens: IR proximity and ambient (0x40..0x4F) */                              \
	X(0, 0x40, sens_reset,             0, KHEP_K2_CONFIRMED, "8.5 table") \
	X(0, 0x43, sens_get_pointer,       0, KHEP_K2_CONFIRMED, "8.5 table: returns IRSENSOR *") \
	/* var: LEDs and extension bus (0x60..0x6F) */                                 \
	X(0, 0x60, var_reset,              0, KHEP_K2_CONFIRMED, "8.5 table") \
	X(0, 0x62, var_on_led,             1, KHEP_K2_GUESSED,   "8.5/8.6: first of the 1-argument var codes 0x62..0x65") \
	X(0, 0x63, var_off_led,            1, KHEP_K2_GUESSED,   "8.5/8.6: second of 0x62..0x65") \
	X(0, 0x64, var_change_led,         1, KHEP_K2_GUESSED,   "8.5/8.6: third of 0x62..0x65") \
	/* ser: the serial line to the host (0x70..0x7F) */                           \
	X(0, 0x70, ser_reset,              0, KHEP_K2_INFERRED,  "8.5: first code of the serial group (group pattern)") \
	X(0, 0x71, ser_reserve_channel,    0, KHEP_K2_INFERRED,  "8.5: newlib write glue; 0 ok, -1 busy; name ours") \
	X(0, 0x72, ser_release_channel,    0, KHEP_K2_INFERRED,  "8.5: newlib write glue; name ours") \
	X(0, 0x73, ser_config,             1, KHEP_K2_GUESSED,   "8.5/8.6: by argument count; meaning unknown, never called") \
	X(0, 0x74, ser_send_buffer,        2, KHEP_K2_INFERRED,  "8.5: newlib write glue + NRS: (buf, len); 0 ok, -1 busy") \
	X(0, 0x75, ser_receive_byte,       0, KHEP_K2_INFERRED,  "8.5: newlib read glue + NRS: next byte or -1") \
	/* str: (0x80..0x8F) */                                                        \
	X(0, 0x80, str_reset,              0, KHEP_K2_CONFIRMED, "8.5 table") \
	/* com: trap #6 group */                                                       \
	X(6, 0x00, com_reset,              0, KHEP_K2_CONFIRMED, "8.5 table: trap #6, code 0x00")
/* clang-format on */

/* ---- Uncertain choices of the board: every one is here, nowhere else ---- */

/*
 * mot_new_speed_2m(a, b): UNCERTAIN argument order (hardware sheet 8.7).
 * Two independent onboard programs pass the RIGHT wheel first; none passes
 * left first, but no API text states it. 1 = (right, left), 0 = (left,
 * right). Check: SELF_TEST with flag bit 0 commands (KHEP_K2_TWITCH_SPEED, 0)
 * and then reports mot_get_speed(0) and mot_get_speed(1).
 */
#ifndef KHEP_K2_SPEED_2M_RIGHT_FIRST
#define KHEP_K2_SPEED_2M_RIGHT_FIRST 1
#endif

/* Motor indices of the _1m calls: 0 = left, 1 = right (sheet 8.6, inferred). */
#define KHEP_K2_MOTOR_LEFT 0
#define KHEP_K2_MOTOR_RIGHT 1

/*
 * Which code reads the 32-bit position counters: mot_get_position, the
 * table entry above (GUESSED 0x33; the alternative is 0x3E, sheet 8.5).
 * Forward motion is assumed to count up on both wheels, as in the stock
 * protocol's H command (UNCERTAIN for the BIOS call).
 */
#define KHEP_K2_POSITION_FN mot_get_position

/* Speed PID of both wheels set at boot (sheet section 2: K-Team defaults). */
#define KHEP_K2_PID_KP 3800
#define KHEP_K2_PID_KI 800
#define KHEP_K2_PID_KD 100

/*
 * IRSENSOR block returned by sens_get_pointer(): UNCERTAIN layout (sheet
 * 8.6 names only the field oProximitySensor[0..7]; K-Team's header was not
 * found). Assumed: 8 proximity values at byte offset 0, then 8 ambient
 * values, each a big-endian 32-bit integer. A value outside 0..1023 makes
 * the read fail (KHEP_ERANGE), which shows as the SENSOR status bit; SELF_TEST
 * with flag bit 2 dumps the first KHEP_K2_IR_DUMP_WORDS 32-bit words so the
 * layout can be read off a real robot. The simulator lays its emulated
 * block out the same way.
 */
#define KHEP_K2_IR_ELEM_BYTES 4 /* 2 or 4 */
#define KHEP_K2_IR_PROX_OFFSET 0
#define KHEP_K2_IR_AMBIENT_OFFSET 32
#define KHEP_K2_IR_MAX 1023
#define KHEP_K2_IR_DUMP_WORDS 16

/*
 * Time base of hal_millis(). tim_get_ticcount()'s code is NOT known (its
 * table entry is GUESSED), so by default the board counts its own timed
 * suspends: every tim_suspend_task(ms) it makes adds ms to the clock. On
 * the real robot that clock runs slow by the time spent computing between
 * suspends (UNCERTAIN, maybe 10..20 %); in khep-sim it is exact. Set to
 * KHEP_K2_TIME_TICCOUNT once SELF_TEST flag bit 1 has shown that the
 * tim_get_ticcount entry really counts milliseconds.
 */
#define KHEP_K2_TIME_SUSPENDS 0
#define KHEP_K2_TIME_TICCOUNT 1
#ifndef KHEP_K2_TIME_SOURCE
#define KHEP_K2_TIME_SOURCE KHEP_K2_TIME_SUSPENDS
#endif

/* Suspend per main-loop pass, milliseconds (lets the BIOS tasks run). */
#define KHEP_K2_LOOP_SUSPEND_MS 1

/*
 * ser_reset(): NRS comments that it leaves the port at 9600 baud
 * (UNCERTAIN, sheet 8.6), yet NRS calls it at start-up and talks at 57600.
 * 1 = call it at boot (as NRS does), 0 = leave the port as the ROM set it.
 */
#ifndef KHEP_K2_BOOT_SER_RESET
#define KHEP_K2_BOOT_SER_RESET 1
#endif

/*
 * Serial output: bytes handed to one ser_send_buffer() call (bounds the
 * time one call may take if the BIOS sends synchronously: 64 bytes are
 * 6 ms at 115200 baud, 8N2). The channel is reserved around each call and
 * released after, as the newlib write glue of the K-Team images does; the
 * read glue calls ser_receive_byte() without a reservation, and so do we.
 */
#define KHEP_K2_SER_TX_CHUNK 64

/* Bytes discarded at boot: leftovers of the S-record download (sheet 8.2). */
#define KHEP_K2_BOOT_DRAIN_MAX 4096

/* User LEDs: hal LED n is BIOS LED KHEP_K2_LED_BASE + n (UNCERTAIN). */
#define KHEP_K2_LED_BASE 0

/* SELF_TEST flag bits: the board meanings of enum khep_self_test_flags. */
#define KHEP_K2_KTEST_MOTORS 0x01  /* twitch one wheel: confirms the 2m order */
#define KHEP_K2_KTEST_GUESSED 0x02 /* call GUESSED no-argument codes */
#define KHEP_K2_KTEST_IR_DUMP 0x04 /* only: sens_get_pointer + block dump */

/* Twitch of the motor self-test: speed (pulses per 10 ms) and duration. */
#define KHEP_K2_TWITCH_SPEED 3
#define KHEP_K2_TWITCH_MS 200
/* Gap between the two tim_get_ticcount() probes, milliseconds. */
#define KHEP_K2_TICCOUNT_PROBE_MS 100

/* KTEST fn_code of IR dump line i (trap 0xFF: memory read, no call). */
#define KHEP_K2_KTEST_IR_WORD_BASE 0x4300

/* ---- Memory map of the program image (sheet 8.4; checked by tests/image) ---- */

/* Load address and entry: a bra.w to the start code sits here. */
#define KHEP_K2_LOAD_ADDR 0x00108000
/* Start code: after the bra.w and a 48-byte header area. */
#define KHEP_K2_START_ADDR 0x00108034
/* User RAM the S-loader accepts: [LOAD_ADDR, RAM_END). UNCERTAIN end. */
#define KHEP_K2_RAM_END 0x00140000
/* Initial stack pointer, set by the start code (grows down). */
#define KHEP_K2_STACK_TOP 0x00140000
/*
 * Highest address our image + BSS may reach, leaving 32 KiB of stack. The
 * K-Team images carry 0x138000 in their header (meaning UNCERTAIN, perhaps
 * a heap limit); we use it only as this bound.
 */
#define KHEP_K2_IMAGE_LIMIT 0x00138000

#ifndef __ASSEMBLER__

/* enum khep_k2_fn: KHEP_K2_FN_<name> = code, KHEP_K2_TRAP_<name> = trap. */
#define KHEP_K2_X_FN(trap, code, name, nargs, conf, src) KHEP_K2_FN_##name = (code),
#define KHEP_K2_X_TRAP(trap, code, name, nargs, conf, src) KHEP_K2_TRAP_##name = (trap),
#define KHEP_K2_X_NARGS(trap, code, name, nargs, conf, src) KHEP_K2_NARGS_##name = (nargs),
enum khep_k2_fn { KHEP_K2_BIOS_CALLS(KHEP_K2_X_FN) };
enum khep_k2_trap { KHEP_K2_BIOS_CALLS(KHEP_K2_X_TRAP) };
enum khep_k2_nargs { KHEP_K2_BIOS_CALLS(KHEP_K2_X_NARGS) };
#undef KHEP_K2_X_FN
#undef KHEP_K2_X_TRAP
#undef KHEP_K2_X_NARGS

#endif /* !__ASSEMBLER__ */

#endif /* KHEP_KBIOS_CODES_H */
