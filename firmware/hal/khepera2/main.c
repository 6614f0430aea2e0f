/*
 * main.c: the robot program. crt0.S has set the stack and cleared BSS.
 * Start the BIOS managers, then run the portable core for ever, giving the
 * BIOS tasks the CPU for KHEP_K2_LOOP_SUSPEND_MS between passes.
 */
#include <stdint.h>

#include "fw/fw.h"
#include "k2_board.h"
#include "kbios_codes.h"
#include "khep/proto.h"
#include "khep/robot.h"

/* Pointed to by the image header (crt0.S, +0x24); read by tools, not code. */
struct k2_build_info {
	uint8_t magic[4];           /* "KHBI" */
	uint16_t fw_version;        /* KHEP_FW_VERSION, major << 8 | minor */
	uint16_t proto_version;     /* KHEP_PROTO_VERSION */
	uint16_t spd2m_right_first; /* KHEP_K2_SPEED_2M_RIGHT_FIRST */
	uint16_t time_source;       /* KHEP_K2_TIME_SOURCE */
};

extern const struct k2_build_info khep_k2_build_info;
const struct k2_build_info khep_k2_build_info = {
        {'K', 'H', 'B', 'I'},         KHEP_FW_VERSION,     KHEP_PROTO_VERSION,
        KHEP_K2_SPEED_2M_RIGHT_FIRST, KHEP_K2_TIME_SOURCE,
};

int main(void)
{
	static struct fw fw;

	k2_boot();
	fw_init(&fw);
	for (;;) {
		fw_step(&fw);
		k2_sleep_ms(KHEP_K2_LOOP_SUSPEND_MS);
	}
}
