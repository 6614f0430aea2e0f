/*
 * Firmware core: scheduler, link and command dispatch (skeleton).
 */
#include "fw/fw.h"

#include "hal.h"

void fw_init(struct fw *fw)
{
	size_t i;

	for (i = 0; i < sizeof(*fw); i++) {
		((uint8_t *)fw)[i] = 0;
	}
	khep_parser_init(&fw->rx);
	fw->now_ms = hal_millis();
	fw->next_tick_ms = fw->now_ms;
}

void fw_step(struct fw *fw)
{
	fw->now_ms = hal_millis();
}
