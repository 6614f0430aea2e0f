/*
 * proto_lint: recompute every message seed and the schema hash from the
 * field lists in common/include/khep/proto.h and compare them with the
 * values written in its table.
 *
 *   proto_lint          print the table with computed values; exit 1 on drift
 *
 * A message's schema string is its NAME followed by " type field" for every
 * field (" type field[count]" for arrays), e.g. "ACK u8 id u8 seq". Its seed
 * is the CRC-16/MCRF4XX of that string folded to one byte (low ^ high), as
 * MAVLink derives crc_extra. The schema hash is FNV-1a (32 bit) over
 * "v<version>;" and then "<id>:<schema string>;" for every message in table
 * order.
 */
#include <stdio.h>
#include <string.h>

#include "khep/proto.h"

#define LINT_F(t, n) " " #t " " #n
#define LINT_A(t, n, c) " " #t " " #n "[" #c "]"

struct lint_row {
	unsigned id;
	const char *name;
	unsigned seed;
	const char *schema;
};

#define LINT_ROW(id, NAME, name, dir, len, seed) \
	{id, #NAME, seed, #NAME KHEP_##NAME##_FIELDS(LINT_F, LINT_A)},
#define KHEP_TEXT_FIELDS(F, A) " char text[48]"
#define LINT_TEXT_ROW(id, NAME, name, dir, len, seed) \
	{id, #NAME, seed, #NAME KHEP_TEXT_FIELDS(LINT_F, LINT_A)},

static const struct lint_row rows[] = {KHEP_FIXED_MSGS(LINT_ROW) LINT_TEXT_ROW(
        KHEP_MSG_TEXT, TEXT, text, KHEP_DIR_R2H, 48, KHEP_TEXT_SEED)};

static unsigned fnv1a(unsigned h, const char *s)
{
	while (*s) {
		h ^= (unsigned char)*s++;
		h *= 16777619u;
	}
	return h & 0xFFFFFFFFu;
}

int main(void)
{
	unsigned hash = 2166136261u;
	char buf[64];
	size_t i;
	int drift = 0;

	snprintf(buf, sizeof(buf), "v%u;", KHEP_PROTO_VERSION);
	hash = fnv1a(hash, buf);
	printf("%-5s %-15s %-5s %-5s schema\n", "id", "name", "seed", "want");
	for (i = 0; i < sizeof(rows) / sizeof(rows[0]); i++) {
		uint16_t crc = khep_crc16(KHEP_CRC16_INIT, (const uint8_t *)rows[i].schema,
		                          strlen(rows[i].schema));
		unsigned seed = (crc & 0xFFu) ^ (crc >> 8);

		printf("0x%02x  %-15s 0x%02x  0x%02x  %s%s\n", rows[i].id, rows[i].name,
		       rows[i].seed, seed, rows[i].schema,
		       seed == rows[i].seed ? "" : "   <-- drift");
		drift |= seed != rows[i].seed;
		snprintf(buf, sizeof(buf), "%u:", rows[i].id);
		hash = fnv1a(hash, buf);
		hash = fnv1a(hash, rows[i].schema);
		hash = fnv1a(hash, ";");
	}
	printf("schema hash: header 0x%08x, computed 0x%08x%s\n", KHEP_SCHEMA_HASH, hash,
	       hash == KHEP_SCHEMA_HASH ? "" : "   <-- drift");
	drift |= hash != KHEP_SCHEMA_HASH;
	if (drift) {
		fprintf(stderr, "proto_lint: proto.h seeds or schema hash drifted from the field "
		                "lists; write the computed values into the table (and bump "
		                "KHEP_PROTO_VERSION if the wire changed)\n");
		return 1;
	}
	printf("proto_lint: %zu messages, seeds and schema hash match\n",
	       sizeof(rows) / sizeof(rows[0]));
	return 0;
}
