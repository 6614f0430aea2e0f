/*
 * mkfixture: write the golden packet fixtures of tests/fixtures/packets.
 *
 *   mkfixture <dir>      write every fixture into <dir> (which must exist)
 *
 * For each case it writes <msg>_<case>.bin (the raw bytes on the wire) and
 * <msg>_<case>.txt (the decoded fields, printed through the field lists of
 * proto.h, and a hex dump), plus MANIFEST.txt: one line per .bin with what
 * a parser fed the whole file must report (frames delivered, their ids,
 * the counter values from a fresh parser). The expected values of the
 * stream cases are written here by hand from the framing rules in proto.h
 * and frame.c, not computed by the parser, so the codec tests that read the
 * manifest really check the parser. The output is deterministic: a ctest
 * regenerates it and compares byte for byte with the checked-in files.
 */
#include <stdio.h>
#include <string.h>

#include "khep/proto.h"
#include "khep/robot.h"

/* Any decoded payload. */
union msg {
#define MK_UNION(id, NAME, name, dir, len, seed) struct khep_##name name;
	KHEP_MSGS(MK_UNION)
#undef MK_UNION
};

/* A single valid frame. */
struct frame_case {
	const char *file; /* <msg>_<case>, without extension */
	uint8_t id;
	uint8_t seq;
	const char *note;
	union msg m;
};

/* clang-format off */
static const struct frame_case frames[] = {
	{"hello_nominal", KHEP_MSG_HELLO, 0, "boot greeting of the robot",
	 {.hello = {KHEP_PROTO_VERSION, KHEP_FW_VERSION, KHEP_SCHEMA_HASH,
		    KHEP_BOARD_KHEPERA2, KHEP_BOOT_POWER_ON}}},
	{"info_nominal", KHEP_MSG_INFO, 1, "robot constants, robot.h defaults",
	 {.info = {KHEP_WHEEL_BASE_UM, KHEP_PULSE_NM, KHEP_WATCHDOG_MS, KHEP_SPEED_MAX,
		   KHEP_ACCEL_MAX, KHEP_TELEMETRY_PERIOD_MS, KHEP_STREAM_TELEMETRY,
		   KHEP_AMBIENT_EVERY, KHEP_TICK_MS, KHEP_IR_COUNT}}},
	{"pong_nominal", KHEP_MSG_PONG, 2, "answer to ping_nominal",
	 {.pong = {0x01020304u, 61234u}}},
	{"ack_nominal", KHEP_MSG_ACK, 3, "SET_SPEED seq 42 accepted",
	 {.ack = {KHEP_MSG_SET_SPEED, 42}}},
	{"nack_nominal", KHEP_MSG_NACK, 4, "SET_STREAM seq 43 refused: range",
	 {.nack = {KHEP_MSG_SET_STREAM, 43, KHEP_NACK_RANGE}}},
	{"fault_nominal", KHEP_MSG_FAULT, 5, "the link watchdog fired (third time)",
	 {.fault = {987654u, KHEP_FAULT_WATCHDOG, 0, 3}}},
	{"ktest_nominal", KHEP_MSG_KTEST, 6, "one self-test line",
	 {.ktest = {0x0301u, 0, KHEP_KTEST_OK, 4660}}},
	{"stats_nominal", KHEP_MSG_STATS, 7, "link counters after two minutes",
	 {.stats = {120000u, 5999u, 2, 1, 0, 3, 17, 0, 1}}},
	{"telemetry_nominal", KHEP_MSG_TELEMETRY, 8, "driving forward, obstacle front right",
	 {.telemetry = {123460u, 15234, 14987, {12, 40, 320, 1023, 880, 75, 8, 0},
			1218720, 35640, 0x0C35u, KHEP_STATUS_MOVING}}},
	{"telemetry_negative", KHEP_MSG_TELEMETRY, 9, "reversing, pose in the third quadrant",
	 {.telemetry = {5000u, -20417, -19876, {0, 1, 2, 3, 1020, 1021, 1022, 1023},
			-503200, -1207300, 0xF123u,
			KHEP_STATUS_MOVING | KHEP_STATUS_RAMPING}}},
	{"telemetry_extreme", KHEP_MSG_TELEMETRY, 255, "every field at an extreme, seq 255",
	 {.telemetry = {0xFFFFFFFFu, INT32_MIN, INT32_MAX,
			{0xFFFFu, 0, 0xFFFFu, 0, 0xFFFFu, 0, 0xFFFFu, 0},
			INT32_MIN, INT32_MAX, 0xFFFFu, 0xFFFFu}}},
	{"ambient_nominal", KHEP_MSG_AMBIENT, 10, "a lamp on the left",
	 {.ambient = {123460u, {498, 502, 430, 120, 77, 501, 499, 500}}}},
	{"request_nominal", KHEP_MSG_REQUEST, 11, "ask for HELLO and INFO",
	 {.request = {KHEP_REQUEST_HELLO}}},
	{"set_speed_nominal", KHEP_MSG_SET_SPEED, 12, "gentle left curve",
	 {.set_speed = {40, 35}}},
	{"set_speed_negative", KHEP_MSG_SET_SPEED, 13, "reverse, turning",
	 {.set_speed = {-20, -127}}},
	{"set_speed_extreme", KHEP_MSG_SET_SPEED, 14, "int16 limits (the robot clamps)",
	 {.set_speed = {INT16_MIN, INT16_MAX}}},
	{"stop_nominal", KHEP_MSG_STOP, 15, "host stop", {.stop = {KHEP_STOP_HOST}}},
	{"reset_odometry_nominal", KHEP_MSG_RESET_ODOMETRY, 16, "pose from localisation",
	 {.reset_odometry = {250000, -120000, 0x4000u}}},
	{"set_stream_nominal", KHEP_MSG_SET_STREAM, 17, "50 Hz telemetry, ambient every 5th",
	 {.set_stream = {20, KHEP_STREAM_TELEMETRY | KHEP_STREAM_AMBIENT, 5}}},
	{"ping_nominal", KHEP_MSG_PING, 18, "round-trip probe", {.ping = {0x01020304u}}},
	{"led_nominal", KHEP_MSG_LED, 19, "toggle LED 1", {.led = {1, KHEP_LED_TOGGLE}}},
	{"set_config_nominal", KHEP_MSG_SET_CONFIG, 20, "another robot's geometry",
	 {.set_config = {52500u, 83333u, 500, 100, 8}}},
	{"self_test_nominal", KHEP_MSG_SELF_TEST, 21, "self test without motors",
	 {.self_test = {0}}},
	{"text_nominal", KHEP_MSG_TEXT, 22, "a debug line", {.text = {7, "boot ok"}}},
	{"text_empty", KHEP_MSG_TEXT, 23, "zero-length TEXT", {.text = {0, ""}}},
	{"text_full", KHEP_MSG_TEXT, 24, "KHEP_TEXT_MAX bytes",
	 {.text = {48, "0123456789abcdefghijklmnopqrstuvwxyzABCDEFGHIJKL"}}},
};
/* clang-format on */

#define N_FRAMES (sizeof(frames) / sizeof(frames[0]))

/* Bytes under construction, with a log of the pieces for the .txt. */
struct bytes {
	uint8_t b[512];
	size_t n;
	char log[1024];
	size_t log_n;
};

static int fail(const char *what, const char *file)
{
	fprintf(stderr, "mkfixture: %s: %s\n", what, file);
	return 1;
}

static void note_piece(struct bytes *s, size_t from, const char *what)
{
	int w = snprintf(s->log + s->log_n, sizeof(s->log) - s->log_n, "  bytes %3zu..%3zu  %s\n",
	                 from, s->n - 1, what);

	if (w > 0 && (size_t)w < sizeof(s->log) - s->log_n) {
		s->log_n += (size_t)w;
	}
}

static size_t pack_msg(uint8_t id, const union msg *m, uint8_t *buf)
{
	switch (id) {
#define MK_PACK(id_, NAME, name, dir, len, seed) \
	case id_:                                \
		return khep_##name##_pack(&m->name, buf);
		KHEP_MSGS(MK_PACK)
#undef MK_PACK
	default:
		return 0;
	}
}

/* Append the frame of case c (its seq replaced by seq), whole or its first keep bytes. */
static int add_frame(struct bytes *s, const struct frame_case *c, uint8_t seq, size_t keep,
                     const char *what)
{
	uint8_t payload[KHEP_MAX_PAYLOAD];
	size_t len = pack_msg(c->id, &c->m, payload);
	size_t from = s->n;
	int n = khep_frame_encode(s->b + s->n, sizeof(s->b) - s->n, c->id, seq, payload,
	                          (uint8_t)len);

	if (n < 0) {
		return n;
	}
	s->n += keep < (size_t)n ? keep : (size_t)n;
	note_piece(s, from, what);
	return 0;
}

static void add_raw(struct bytes *s, const uint8_t *raw, size_t n, const char *what)
{
	size_t from = s->n;

	memcpy(s->b + s->n, raw, n);
	s->n += n;
	note_piece(s, from, what);
}

static const struct frame_case *find_case(const char *file)
{
	size_t i;

	for (i = 0; i < N_FRAMES; i++) {
		if (strcmp(frames[i].file, file) == 0) {
			return &frames[i];
		}
	}
	return NULL;
}

/* ---- .txt output: the field lists of proto.h, printed generically ---- */

static inline void put_u8(FILE *f, const char *n, uint8_t v)
{
	fprintf(f, "  %-16s u8   %u\n", n, (unsigned)v);
}
static inline void put_u16(FILE *f, const char *n, uint16_t v)
{
	fprintf(f, "  %-16s u16  %u (0x%04x)\n", n, (unsigned)v, (unsigned)v);
}
static inline void put_u32(FILE *f, const char *n, uint32_t v)
{
	fprintf(f, "  %-16s u32  %lu (0x%08lx)\n", n, (unsigned long)v, (unsigned long)v);
}
static inline void put_i16(FILE *f, const char *n, int16_t v)
{
	fprintf(f, "  %-16s i16  %d\n", n, (int)v);
}
static inline void put_i32(FILE *f, const char *n, int32_t v)
{
	fprintf(f, "  %-16s i32  %ld\n", n, (long)v);
}

#define MK_PUT_ARRAY(t, ctype, fmt, cast)                                                \
	static inline void put_arr_##t(FILE *f, const char *n, const ctype *v, size_t c) \
	{                                                                                \
		char label[64];                                                          \
		size_t i;                                                                \
		snprintf(label, sizeof(label), "%s[%zu]", n, c);                         \
		fprintf(f, "  %-16s %-4s", label, #t);                                   \
		for (i = 0; i < c; i++) {                                                \
			fprintf(f, " " fmt, (cast)v[i]);                                 \
		}                                                                        \
		fprintf(f, "\n");                                                        \
	}
MK_PUT_ARRAY(u8, uint8_t, "%u", unsigned)
MK_PUT_ARRAY(u16, uint16_t, "%u", unsigned)
MK_PUT_ARRAY(u32, uint32_t, "%lu", unsigned long)
MK_PUT_ARRAY(i16, int16_t, "%d", int)
MK_PUT_ARRAY(i32, int32_t, "%ld", long)

#define MK_PF(t, n) put_##t(f, #n, v->n);
#define MK_PA(t, n, c) put_arr_##t(f, #n, v->n, c);

/* Print the decoded payload of a frame; returns -1 if it does not unpack. */
static int print_payload(FILE *f, uint8_t id, const uint8_t *payload, uint8_t len)
{
	union msg u;
	size_t i;

	switch (id) {
#define MK_PRINT(id_, NAME, name, dir, len_, seed)                      \
	case id_: {                                                     \
		const struct khep_##name *v = &u.name;                  \
		if (khep_##name##_unpack(&u.name, payload, len) != 0) { \
			return -1;                                      \
		}                                                       \
		KHEP_##NAME##_FIELDS(MK_PF, MK_PA) return 0;            \
	}
		KHEP_FIXED_MSGS(MK_PRINT)
#undef MK_PRINT
	case KHEP_MSG_TEXT:
		if (khep_text_unpack(&u.text, payload, len) != 0) {
			return -1;
		}
		fprintf(f, "  %-16s u8   %u\n", "len", (unsigned)u.text.len);
		fprintf(f, "  %-16s char \"", "text");
		for (i = 0; i < u.text.len; i++) {
			unsigned char ch = (unsigned char)u.text.text[i];

			if (ch >= 0x20 && ch < 0x7F && ch != '"' && ch != '\\') {
				fputc(ch, f);
			} else {
				fprintf(f, "\\x%02x", ch);
			}
		}
		fprintf(f, "\"\n");
		return 0;
	default:
		return -1;
	}
}

static void print_hex(FILE *f, const uint8_t *b, size_t n)
{
	size_t i;

	fprintf(f, "hex (%zu bytes):\n", n);
	for (i = 0; i < n; i++) {
		fprintf(f, "%s%02x", i % 16 == 0 ? "  " : " ", b[i]);
		if (i % 16 == 15 || i + 1 == n) {
			fprintf(f, "\n");
		}
	}
}

/* ---- expected outcomes ---- */

struct expect {
	unsigned frames;
	const char *ids; /* delivered ids in order, hex, comma separated; "-" if none */
	unsigned ok;
	unsigned bad_crc;
	unsigned bad_len;
	unsigned unknown_id;
	unsigned seq_gaps;
	unsigned skipped;
};

static void print_expect(FILE *f, const char *file, const char *kind, const struct expect *e)
{
	char name[64];

	snprintf(name, sizeof(name), "%s.bin", file);
	fprintf(f,
	        "%-34s %-6s frames=%u ids=%s ok=%u bad_crc=%u bad_len=%u unknown_id=%u "
	        "seq_gaps=%u skipped=%u\n",
	        name, kind, e->frames, e->ids, e->ok, e->bad_crc, e->bad_len, e->unknown_id,
	        e->seq_gaps, e->skipped);
}

static FILE *open_out(const char *dir, const char *file, const char *ext)
{
	char path[1024];

	snprintf(path, sizeof(path), "%s/%s%s", dir, file, ext);
	return fopen(path, "wb");
}

static int write_bin(const char *dir, const char *file, const uint8_t *b, size_t n)
{
	FILE *f = open_out(dir, file, ".bin");

	if (f == NULL) {
		return fail("cannot write", file);
	}
	if (fwrite(b, 1, n, f) != n) {
		fclose(f);
		return fail("short write", file);
	}
	return fclose(f) == 0 ? 0 : fail("close failed", file);
}

static const char header[] = "generated by tools/mkfixture; do not edit, regenerate";

static int write_frame_case(const char *dir, FILE *manifest, const struct frame_case *c)
{
	struct bytes s = {{0}, 0, {0}, 0};
	char ids[8];
	struct expect e = {1, ids, 1, 0, 0, 0, 0, 0};
	FILE *f;
	int r;

	if (add_frame(&s, c, c->seq, sizeof(s.b), "frame") != 0) {
		return fail("cannot encode", c->file);
	}
	if (write_bin(dir, c->file, s.b, s.n) != 0) {
		return 1;
	}
	f = open_out(dir, c->file, ".txt");
	if (f == NULL) {
		return fail("cannot write", c->file);
	}
	fprintf(f, "%s.bin: %s (%s)\n", c->file, c->note, header);
	fprintf(f, "frame: sof 0x%02x len %u seq %u id 0x%02x %s crc 0x%02x%02x (lo first)\n",
	        s.b[0], s.b[1], s.b[2], s.b[3], khep_msg_name(c->id), s.b[s.n - 1], s.b[s.n - 2]);
	fprintf(f, "payload:\n");
	r = print_payload(f, c->id, s.b + 4, s.b[1]);
	print_hex(f, s.b, s.n);
	fclose(f);
	if (r != 0) {
		return fail("payload does not unpack", c->file);
	}
	snprintf(ids, sizeof(ids), "%02x", c->id);
	print_expect(manifest, c->file, "frame", &e);
	return 0;
}

/* A byte stream built from pieces, with its expected outcome. */
struct stream_case {
	const char *file;
	const char *note;
	struct expect e;
};

static int write_stream_case(const char *dir, FILE *manifest, const struct stream_case *c,
                             const struct bytes *s)
{
	FILE *f = open_out(dir, c->file, ".txt");

	if (write_bin(dir, c->file, s->b, s->n) != 0) {
		if (f != NULL) {
			fclose(f);
		}
		return 1;
	}
	if (f == NULL) {
		return fail("cannot write", c->file);
	}
	fprintf(f, "%s.bin: %s (%s)\n", c->file, c->note, header);
	fprintf(f, "pieces:\n%s", s->log);
	fprintf(f, "expected from a fresh parser fed the whole file:\n");
	fprintf(f,
	        "  frames %u (ids %s), rx_ok %u, rx_bad_crc %u, rx_bad_len %u, "
	        "rx_unknown_id %u, rx_seq_gaps %u, rx_skipped %u\n",
	        c->e.frames, c->e.ids, c->e.ok, c->e.bad_crc, c->e.bad_len, c->e.unknown_id,
	        c->e.seq_gaps, c->e.skipped);
	print_hex(f, s->b, s->n);
	fclose(f);
	print_expect(manifest, c->file, "stream", &c->e);
	return 0;
}

/*
 * The stream cases. Expected counters follow frame.c: a rejected frame
 * drops its start marker and every byte up to the next 0xAA (all counted in
 * rx_skipped, as are bytes outside any frame); bytes of an incomplete frame
 * stay buffered and are not counted. None of the frames used below holds
 * 0xAA after its marker (the codec tests would notice).
 */
static int write_streams(const char *dir, FILE *manifest)
{
	static const struct stream_case cases[] = {
	        {"telemetry_bad_crc",
	         "telemetry_nominal with the high CRC byte flipped",
	         {0, "-", 0, 1, 0, 0, 0, 46}},
	        {"telemetry_truncated",
	         "the first 30 of the 46 bytes of telemetry_nominal",
	         {0, "-", 0, 0, 0, 0, 0, 0}},
	        {"telemetry_bad_len",
	         "a TELEMETRY header claiming 39 bytes (40 is valid)",
	         {0, "-", 0, 0, 1, 0, 0, 45}},
	        {"telemetry_truncated_resync",
	         "20 bytes of a TELEMETRY, then a PING and a whole TELEMETRY",
	         {2, "25,10", 2, 1, 0, 0, 0, 20}},
	        {"len_overflow",
	         "a header with len 65 (> KHEP_MAX_PAYLOAD), then a PING",
	         {1, "25", 1, 0, 1, 0, 0, 12}},
	        {"unknown_id",
	         "a header with the unused id 0x7f, then a PING",
	         {1, "25", 1, 0, 0, 1, 0, 10}},
	        {"garbage_prefix",
	         "garbage with a fake header of unknown id and a fake PING header "
	         "that swallows the start of the real PING",
	         {1, "25", 1, 1, 0, 1, 0, 12}},
	        {"two_frames",
	         "TELEMETRY seq 8 and AMBIENT seq 9 back to back",
	         {2, "10,11", 2, 0, 0, 0, 0, 0}},
	        {"seq_gap",
	         "PING seq 3 then PING seq 7: three frames missed",
	         {2, "25,25", 2, 0, 0, 0, 3, 0}},
	};
	static const uint8_t overflow[] = {0xAA, 0x41, 0x05, 0x10, 0, 0, 0, 0, 0, 0, 0, 0};
	static const uint8_t unknown[] = {0xAA, 0x04, 0x09, 0x7F, 1, 2, 3, 4, 0xC1, 0xC2};
	static const uint8_t garbage[] = {0x00, 0xFF, 0x13, 0xAA, 0x02, 0x01, 0x7F, 0x55};
	static const uint8_t fake_ping[] = {0xAA, 0x04, 0x00, KHEP_MSG_PING};
	const struct frame_case *tm = find_case("telemetry_nominal");
	const struct frame_case *am = find_case("ambient_nominal");
	const struct frame_case *pi = find_case("ping_nominal");
	struct bytes s[sizeof(cases) / sizeof(cases[0])];
	uint8_t bad_len[KHEP_MAX_FRAME];
	uint8_t payload[KHEP_MAX_PAYLOAD];
	uint16_t crc;
	size_t i;
	int r = 0;

	memset(s, 0, sizeof(s));
	r |= add_frame(&s[0], tm, tm->seq, sizeof(s[0].b), "telemetry_nominal");
	s[0].b[s[0].n - 1] ^= 0xFFu;
	r |= add_frame(&s[1], tm, tm->seq, 30, "telemetry_nominal, first 30 bytes");

	/* telemetry_bad_len: 39 payload bytes with a CRC that would match them. */
	pack_msg(tm->id, &tm->m, payload);
	bad_len[0] = KHEP_SOF;
	bad_len[1] = KHEP_TELEMETRY_LEN - 1;
	bad_len[2] = tm->seq;
	bad_len[3] = KHEP_MSG_TELEMETRY;
	memcpy(bad_len + 4, payload, KHEP_TELEMETRY_LEN - 1);
	crc = khep_crc16(KHEP_CRC16_INIT, bad_len + 1, 3 + KHEP_TELEMETRY_LEN - 1);
	crc = khep_crc16_byte(crc, KHEP_TELEMETRY_SEED);
	bad_len[4 + KHEP_TELEMETRY_LEN - 1] = (uint8_t)crc;
	bad_len[5 + KHEP_TELEMETRY_LEN - 1] = (uint8_t)(crc >> 8);
	add_raw(&s[2], bad_len, KHEP_TELEMETRY_LEN - 1 + KHEP_FRAME_OVERHEAD,
	        "TELEMETRY, len 39, CRC over the 39 bytes");

	r |= add_frame(&s[3], tm, 30, 20, "TELEMETRY seq 30, first 20 bytes");
	r |= add_frame(&s[3], pi, 31, sizeof(s[3].b), "PING seq 31");
	r |= add_frame(&s[3], tm, 32, sizeof(s[3].b), "TELEMETRY seq 32");

	add_raw(&s[4], overflow, sizeof(overflow), "header with len 65, 8 bytes");
	r |= add_frame(&s[4], pi, pi->seq, sizeof(s[4].b), "ping_nominal");

	add_raw(&s[5], unknown, sizeof(unknown), "frame-shaped bytes with id 0x7f");
	r |= add_frame(&s[5], pi, pi->seq, sizeof(s[5].b), "ping_nominal");

	add_raw(&s[6], garbage, sizeof(garbage), "garbage: a header with unknown id 0x7f");
	add_raw(&s[6], fake_ping, sizeof(fake_ping), "fake PING header");
	r |= add_frame(&s[6], pi, pi->seq, sizeof(s[6].b), "ping_nominal");

	r |= add_frame(&s[7], tm, 8, sizeof(s[7].b), "telemetry_nominal, seq 8");
	r |= add_frame(&s[7], am, 9, sizeof(s[7].b), "ambient_nominal, seq 9");

	r |= add_frame(&s[8], pi, 3, sizeof(s[8].b), "PING seq 3");
	r |= add_frame(&s[8], pi, 7, sizeof(s[8].b), "PING seq 7");

	if (r != 0) {
		return fail("cannot encode", "stream cases");
	}
	for (i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
		if (write_stream_case(dir, manifest, &cases[i], &s[i]) != 0) {
			return 1;
		}
	}
	return 0;
}

int main(int argc, char **argv)
{
	FILE *manifest;
	size_t i;

	if (argc != 2) {
		fprintf(stderr, "usage: mkfixture <dir>\n");
		return 2;
	}
	manifest = open_out(argv[1], "MANIFEST", ".txt");
	if (manifest == NULL) {
		return fail("cannot write", "MANIFEST.txt");
	}
	fprintf(manifest,
	        "# Packet fixtures (%s).\n"
	        "# One line per .bin: what a fresh khep_parser fed the whole file, one byte\n"
	        "# at a time (khep_parse_buffer), must report. kind frame: the file is exactly\n"
	        "# one valid frame, which must re-encode byte for byte; kind stream: anything.\n"
	        "# ids: delivered message ids in order (hex); counters: their final values.\n",
	        header);
	for (i = 0; i < N_FRAMES; i++) {
		if (write_frame_case(argv[1], manifest, &frames[i]) != 0) {
			fclose(manifest);
			return 1;
		}
	}
	if (write_streams(argv[1], manifest) != 0) {
		fclose(manifest);
		return 1;
	}
	return fclose(manifest) == 0 ? 0 : fail("close failed", "MANIFEST.txt");
}
