/*
 * k2_board.h: what the robot's main (main.c) needs from the board beside
 * hal.h. Main task only; none of these may run in an interrupt.
 */
#ifndef KHEP_K2_BOARD_H
#define KHEP_K2_BOARD_H

#include <stdint.h>

/*
 * Start the BIOS managers the board uses (com, var, sens, ser unless
 * KHEP_K2_BOOT_SER_RESET is 0, mot), set both speed PIDs to
 * KHEP_K2_PID_KP/KI/KD and discard up to KHEP_K2_BOOT_DRAIN_MAX leftover
 * download bytes. Every result is kept for hal_self_test(), which reports
 * them instead of resetting the managers again. Call once, before fw_init().
 */
void k2_boot(void);

/*
 * Give the CPU to the BIOS tasks for ms milliseconds (tim_suspend_task) and,
 * with the default time source, advance hal_millis() by ms.
 */
void k2_sleep_ms(uint32_t ms);

#endif /* KHEP_K2_BOARD_H */
