/*
 * kbios.h: C prototypes of the BIOS call stubs, one per entry of
 * KHEP_K2_BIOS_CALLS (kbios_codes.h). Robot board only.
 *
 * Every argument and every result is a 32-bit integer, as the BIOS sees it
 * (sheet 8.5): pass a pointer as (int32_t)(uintptr_t)p and turn a returned
 * address back the same way. The result is the BIOS's d0; what it means is
 * per call (a status where negative means "not accepted, retry" for the
 * mot_* set/config calls and the serial calls, a value otherwise).
 *
 * The stubs are in kbios_stubs.S and are weak, so K-Team's own library
 * (CMake option KHEP_KTEAM_LIB) overrides any it defines. They may be called
 * from the main task only (not from an interrupt); each enters the BIOS.
 */
#ifndef KHEP_KBIOS_H
#define KHEP_KBIOS_H

#include <stdint.h>

#include "kbios_codes.h"

#define KHEP_K2_PARAMS_0 void
#define KHEP_K2_PARAMS_1 int32_t
#define KHEP_K2_PARAMS_2 int32_t, int32_t
#define KHEP_K2_PARAMS_3 int32_t, int32_t, int32_t
#define KHEP_K2_PARAMS_4 int32_t, int32_t, int32_t, int32_t
#define KHEP_K2_PARAMS_5 int32_t, int32_t, int32_t, int32_t, int32_t

#define KHEP_K2_X_PROTO(trap, code, name, nargs, conf, src) int32_t name(KHEP_K2_PARAMS_##nargs);
KHEP_K2_BIOS_CALLS(KHEP_K2_X_PROTO)
#undef KHEP_K2_X_PROTO

#endif /* KHEP_KBIOS_H */
