/*
 * libFuzzer target for the frame parser (common/src/frame.c), seeded from
 * tests/fixtures/packets/. The input is fed one byte at a time exactly as
 * the firmware and the host feed the link; every delivered frame and every
 * counter is checked against the parser's contract:
 *  - a delivered frame has a known id and a valid length for it, and
 *    encoding it again gives bytes that occur in the input just before the
 *    current position (so its CRC and seed really matched those bytes);
 *  - the counters never decrease, rx_ok counts exactly the frames
 *    delivered, and the buffer never exceeds KHEP_MAX_FRAME.
 * A violation aborts, which libFuzzer reports as a crash (its input then
 * goes to tests/regression/, see run_fuzz.sh).
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "khep/proto.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void check(int cond)
{
	if (!cond) {
		abort();
	}
}

/* Whether frame[0..n) occurs in data[0..end) ending no earlier than end - window. */
static int occurs_before(const uint8_t *data, size_t end, const uint8_t *frame, size_t n)
{
	size_t window = 2 * KHEP_MAX_FRAME;
	size_t start = end > window ? end - window : 0;
	size_t i;

	for (i = start; i + n <= end; i++) {
		if (memcmp(data + i, frame, n) == 0) {
			return 1;
		}
	}
	return 0;
}

static void check_frame(const struct khep_frame *f, const uint8_t *data, size_t end)
{
	uint8_t again[KHEP_MAX_FRAME];
	int n;

	check(khep_msg_seed(f->id) >= 0);
	check(khep_msg_len_ok(f->id, f->len));
	n = khep_frame_encode(again, sizeof(again), f->id, f->seq, f->payload, f->len);
	check(n == (int)f->len + (int)KHEP_FRAME_OVERHEAD);
	check(occurs_before(data, end, again, (size_t)n));
}

static void check_monotonic(const struct khep_parser *before, const struct khep_parser *p)
{
	check(p->rx_ok >= before->rx_ok);
	check(p->rx_bad_crc >= before->rx_bad_crc);
	check(p->rx_bad_len >= before->rx_bad_len);
	check(p->rx_unknown_id >= before->rx_unknown_id);
	check(p->rx_seq_gaps >= before->rx_seq_gaps);
	check(p->rx_skipped >= before->rx_skipped);
	check(p->n <= KHEP_MAX_FRAME);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	struct khep_parser p;
	struct khep_frame f;
	uint32_t delivered = 0;
	size_t i;

	khep_parser_init(&p);
	for (i = 0; i < size; i++) {
		struct khep_parser before = p;
		enum khep_parse r = khep_parse_byte(&p, data[i], &f);
		int rounds = 0;

		while (r != KHEP_PARSE_MORE) {
			check(r == KHEP_PARSE_FRAME || r == KHEP_PARSE_BAD_CRC ||
			      r == KHEP_PARSE_BAD_LEN || r == KHEP_PARSE_UNKNOWN);
			if (r == KHEP_PARSE_FRAME) {
				delivered++;
				check_frame(&f, data, i + 1);
			}
			/* Each result consumes at least one buffered byte. */
			check(++rounds <= (int)KHEP_MAX_FRAME);
			check_monotonic(&before, &p);
			before = p;
			r = khep_parse_resume(&p, &f);
		}
		check_monotonic(&before, &p);
		check(p.rx_ok == delivered);
	}
	return 0;
}
