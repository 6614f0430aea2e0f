/*
 * CRC-16/MCRF4XX, the X.25 variant MAVLink calls crc_accumulate: reflected
 * polynomial 0x8408, init 0xFFFF, no final xor. Check value 0x6F91.
 * Bitwise-free form (no table), so the firmware pays no 512-byte table.
 */
#include "khep/proto.h"

uint16_t khep_crc16_byte(uint16_t crc, uint8_t byte)
{
	uint8_t t = (uint8_t)(byte ^ (uint8_t)(crc & 0xFFu));

	t = (uint8_t)(t ^ (uint8_t)(t << 4));
	return (uint16_t)((crc >> 8) ^ ((uint16_t)t << 8) ^ ((uint16_t)t << 3) ^ (t >> 4));
}

uint16_t khep_crc16(uint16_t crc, const uint8_t *buf, size_t len)
{
	size_t i;

	for (i = 0; i < len; i++) {
		crc = khep_crc16_byte(crc, buf[i]);
	}
	return crc;
}
