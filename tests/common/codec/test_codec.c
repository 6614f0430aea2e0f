/*
 * The C codec (khep::proto) against the packet fixtures, with CMocka:
 * CRC check value, byte-for-byte decode/re-encode of every frame fixture,
 * the manifest's expected outcome of every file (counters included), known
 * field values of a few fixtures, the corruption and truncation sweep and
 * seeded garbage streams. Run from tests/ (fixtures/packets/...).
 */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "fixture_suite.h"

struct fixtures {
	struct fx_entry e[FX_MAX_ENTRIES];
	uint8_t b[FX_MAX_ENTRIES][FX_MAX_FILE];
	size_t len[FX_MAX_ENTRIES];
	int n;
};

static struct fixtures loaded;

static int load_fixtures(void **state)
{
	int i;

	loaded.n = fx_load_manifest(loaded.e, FX_MAX_ENTRIES);
	if (loaded.n <= 0) {
		return -1;
	}
	for (i = 0; i < loaded.n; i++) {
		int n = fx_read(loaded.e[i].file, loaded.b[i], FX_MAX_FILE);

		if (n <= 0) {
			return -1;
		}
		loaded.len[i] = (size_t)n;
	}
	*state = &loaded;
	return 0;
}

static struct fixtures *fixtures(void **state)
{
	return *state;
}

static bool is_frame(const struct fx_entry *e)
{
	return strcmp(e->kind, "frame") == 0;
}

static int find(const struct fixtures *f, const char *file)
{
	int i;

	for (i = 0; i < f->n; i++) {
		if (strcmp(f->e[i].file, file) == 0) {
			return i;
		}
	}
	return -1;
}

static void test_crc_check_value(void **state)
{
	static const uint8_t check[] = "123456789";
	uint16_t crc = KHEP_CRC16_INIT;
	size_t i;

	(void)state;
	assert_int_equal(khep_crc16(KHEP_CRC16_INIT, check, 9), 0x6F91);
	for (i = 0; i < 9; i++) {
		crc = khep_crc16_byte(crc, check[i]);
	}
	assert_int_equal(crc, 0x6F91);
}

static void test_every_message_has_a_fixture(void **state)
{
	static const uint8_t ids[] = {
#define ID_ROW(id, NAME, name, dir, len, seed) id,
	        KHEP_MSGS(ID_ROW)
#undef ID_ROW
	};
	struct fixtures *f = fixtures(state);
	size_t k;
	int i;

	for (k = 0; k < sizeof(ids); k++) {
		int found = 0;

		for (i = 0; i < f->n; i++) {
			if (is_frame(&f->e[i]) && f->b[i][3] == ids[k]) {
				found++;
			}
		}
		if (found == 0) {
			fail_msg("no frame fixture for id 0x%02x", ids[k]);
		}
	}
	/* The error cases the issue requires. */
	assert_true(find(f, "telemetry_bad_crc.bin") >= 0);
	assert_true(find(f, "telemetry_truncated.bin") >= 0);
	assert_true(find(f, "len_overflow.bin") >= 0);
	assert_true(find(f, "unknown_id.bin") >= 0);
	assert_true(find(f, "garbage_prefix.bin") >= 0);
	assert_true(find(f, "two_frames.bin") >= 0);
	assert_true(find(f, "text_empty.bin") >= 0);
	assert_true(find(f, "text_full.bin") >= 0);
}

static void test_frames_reencode_byte_for_byte(void **state)
{
	struct fixtures *f = fixtures(state);
	int i;

	for (i = 0; i < f->n; i++) {
		if (is_frame(&f->e[i])) {
			assert_int_equal(fx_roundtrip(f->e[i].file, f->b[i], f->len[i]), 0);
		}
	}
}

static void test_files_match_manifest(void **state)
{
	struct fixtures *f = fixtures(state);
	struct fx_outcome o;
	int i;

	for (i = 0; i < f->n; i++) {
		fx_parse(f->b[i], f->len[i], &o);
		assert_int_equal(fx_check_outcome(&f->e[i], &o), 0);
	}
}

/* khep_parse_byte + khep_parse_resume by hand give what khep_parse_buffer gives. */
static void test_byte_at_a_time_equals_buffer(void **state)
{
	struct fixtures *f = fixtures(state);
	int i;

	for (i = 0; i < f->n; i++) {
		struct fx_outcome o;
		struct khep_parser p;
		struct khep_frame fr;
		unsigned frames = 0;
		size_t k;

		fx_parse(f->b[i], f->len[i], &o);
		khep_parser_init(&p);
		for (k = 0; k < f->len[i]; k++) {
			enum khep_parse r = khep_parse_byte(&p, f->b[i][k], &fr);

			while (r != KHEP_PARSE_MORE) {
				if (r == KHEP_PARSE_FRAME) {
					assert_true(frames < FX_MAX_DELIVERED);
					const struct khep_frame *want = &o.delivered[frames];

					assert_int_equal(fr.id, want->id);
					assert_int_equal(fr.seq, want->seq);
					assert_int_equal(fr.len, want->len);
					assert_memory_equal(fr.payload, want->payload, fr.len);
					frames++;
				}
				r = khep_parse_resume(&p, &fr);
			}
		}
		assert_int_equal(frames, o.frames);
		assert_int_equal(p.rx_bad_crc, o.parser.rx_bad_crc);
		assert_int_equal(p.rx_skipped, o.parser.rx_skipped);
	}
}

/* Field values written by mkfixture, read back through the generated codecs. */
static void test_known_field_values(void **state)
{
	struct fixtures *f = fixtures(state);
	struct khep_telemetry t;
	struct khep_set_speed s;
	struct khep_text x;
	int i;

	i = find(f, "telemetry_nominal.bin");
	assert_true(i >= 0);
	assert_int_equal(khep_telemetry_unpack(&t, f->b[i] + 4, f->b[i][1]), 0);
	assert_int_equal(t.t_ms, 123460);
	assert_int_equal(t.left_pulses, 15234);
	assert_int_equal(t.ir[3], 1023);
	assert_int_equal(t.heading, 0x0C35);
	/* Little-endian on the wire: t_ms = 0x0001e244 is 44 e2 01 00. */
	assert_int_equal(f->b[i][4], 0x44);
	assert_int_equal(f->b[i][5], 0xe2);
	assert_int_equal(f->b[i][6], 0x01);
	assert_int_equal(f->b[i][7], 0x00);

	i = find(f, "telemetry_extreme.bin");
	assert_true(i >= 0);
	assert_int_equal(khep_telemetry_unpack(&t, f->b[i] + 4, f->b[i][1]), 0);
	assert_int_equal(t.left_pulses, INT32_MIN);
	assert_int_equal(t.right_pulses, INT32_MAX);
	assert_int_equal(t.t_ms, 0xFFFFFFFFu);
	assert_int_equal(f->b[i][2], 255);

	i = find(f, "set_speed_negative.bin");
	assert_true(i >= 0);
	assert_int_equal(khep_set_speed_unpack(&s, f->b[i] + 4, f->b[i][1]), 0);
	assert_int_equal(s.left, -20);
	assert_int_equal(s.right, -127);
	i = find(f, "set_speed_extreme.bin");
	assert_true(i >= 0);
	assert_int_equal(khep_set_speed_unpack(&s, f->b[i] + 4, f->b[i][1]), 0);
	assert_int_equal(s.left, INT16_MIN);
	assert_int_equal(s.right, INT16_MAX);

	i = find(f, "text_empty.bin");
	assert_true(i >= 0);
	assert_int_equal(f->len[i], KHEP_FRAME_OVERHEAD);
	assert_int_equal(khep_text_unpack(&x, f->b[i] + 4, f->b[i][1]), 0);
	assert_int_equal(x.len, 0);
	i = find(f, "text_full.bin");
	assert_true(i >= 0);
	assert_int_equal(khep_text_unpack(&x, f->b[i] + 4, f->b[i][1]), 0);
	assert_int_equal(x.len, KHEP_TEXT_MAX);
	assert_string_equal(x.text, "0123456789abcdefghijklmnopqrstuvwxyzABCDEFGHIJKL");
	/* One byte more is refused by the codec and by the frame encoder. */
	assert_int_equal(khep_text_unpack(&x, f->b[i] + 4, KHEP_TEXT_MAX + 1), KHEP_ESHORT);
}

static void test_corruption_and_truncation_sweep(void **state)
{
	struct fixtures *f = fixtures(state);
	struct fx_sweep r = {0, 0, 0, 0, 0};
	int i;

	for (i = 0; i < f->n; i++) {
		if (is_frame(&f->e[i])) {
			fx_sweep_frame(f->b[i], f->len[i], &r);
		}
	}
	printf("corruption sweep: %lu corrupted + %lu truncated frames tried, "
	       "%lu wrongly accepted, %lu sentinels missed, %lu without the right counter\n",
	       r.corrupted, r.truncated, r.wrong, r.missed, r.bad_counter);
	assert_true(r.corrupted > 100000);
	assert_int_equal(r.wrong, 0);
	assert_int_equal(r.missed, 0);
	assert_int_equal(r.bad_counter, 0);
}

static void test_garbage_between_frames(void **state)
{
	struct fixtures *f = fixtures(state);
	const uint8_t *fr[FX_MAX_ENTRIES];
	size_t fl[FX_MAX_ENTRIES];
	size_t n = 0;
	uint32_t seed;
	int i;

	for (i = 0; i < f->n; i++) {
		if (is_frame(&f->e[i])) {
			fr[n] = f->b[i];
			fl[n++] = f->len[i];
		}
	}
	for (seed = 1; seed <= 5; seed++) {
		assert_int_equal(fx_garbage_stream(fr, fl, n, 5000, seed * 0x9E3779B9u), 0);
	}
}

int main(void)
{
	const struct CMUnitTest tests[] = {
	        cmocka_unit_test(test_crc_check_value),
	        cmocka_unit_test(test_every_message_has_a_fixture),
	        cmocka_unit_test(test_frames_reencode_byte_for_byte),
	        cmocka_unit_test(test_files_match_manifest),
	        cmocka_unit_test(test_byte_at_a_time_equals_buffer),
	        cmocka_unit_test(test_known_field_values),
	        cmocka_unit_test(test_corruption_and_truncation_sweep),
	        cmocka_unit_test(test_garbage_between_frames),
	};

	return cmocka_run_group_tests(tests, load_fixtures, NULL);
}
