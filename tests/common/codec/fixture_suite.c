/* Codec checks over the packet fixtures; see fixture_suite.h. */
#include "fixture_suite.h"

#include <stdio.h>
#include <string.h>

int fx_load_manifest(struct fx_entry *e, size_t cap)
{
	FILE *f = fopen(FX_DIR "MANIFEST.txt", "r");
	char line[256];
	int n = 0;

	if (f == NULL) {
		printf("cannot open " FX_DIR "MANIFEST.txt (run from tests/)\n");
		return -1;
	}
	while (fgets(line, sizeof(line), f) != NULL && (size_t)n < cap) {
		struct fx_entry *x = &e[n];

		if (line[0] == '#' || line[0] == '\n') {
			continue;
		}
		if (sscanf(line,
		           "%63s %7s frames=%u ids=%63s ok=%u bad_crc=%u bad_len=%u "
		           "unknown_id=%u seq_gaps=%u skipped=%u",
		           x->file, x->kind, &x->frames, x->ids, &x->ok, &x->bad_crc, &x->bad_len,
		           &x->unknown_id, &x->seq_gaps, &x->skipped) != 10) {
			printf("bad manifest line: %s", line);
			fclose(f);
			return -1;
		}
		n++;
	}
	fclose(f);
	return n;
}

int fx_read(const char *file, uint8_t *buf, size_t cap)
{
	char path[128];
	FILE *f;
	size_t n;

	snprintf(path, sizeof(path), FX_DIR "%s", file);
	f = fopen(path, "rb");
	if (f == NULL) {
		printf("cannot open %s\n", path);
		return -1;
	}
	n = fread(buf, 1, cap, f);
	fclose(f);
	return n < cap ? (int)n : -1;
}

static void collect(const struct khep_frame *fr, void *ctx)
{
	struct fx_outcome *o = ctx;

	if (o->frames < FX_MAX_DELIVERED) {
		o->delivered[o->frames] = *fr;
	}
	o->frames++;
}

void fx_parse(const uint8_t *b, size_t n, struct fx_outcome *o)
{
	o->frames = 0;
	khep_parser_init(&o->parser);
	khep_parse_buffer(&o->parser, b, n, collect, o);
}

int fx_check_outcome(const struct fx_entry *e, const struct fx_outcome *o)
{
	const struct khep_parser *p = &o->parser;
	char ids[64] = "-";
	size_t used = 0;
	unsigned i;

	for (i = 0; i < o->frames && i < FX_MAX_DELIVERED; i++) {
		used += (size_t)snprintf(ids + used, sizeof(ids) - used, "%s%02x", i ? "," : "",
		                         o->delivered[i].id);
	}
	if (o->frames != e->frames || strcmp(ids, e->ids) != 0 || p->rx_ok != e->ok ||
	    p->rx_bad_crc != e->bad_crc || p->rx_bad_len != e->bad_len ||
	    p->rx_unknown_id != e->unknown_id || p->rx_seq_gaps != e->seq_gaps ||
	    p->rx_skipped != e->skipped) {
		printf("%s: got frames=%u ids=%s ok=%lu bad_crc=%lu bad_len=%lu "
		       "unknown_id=%lu seq_gaps=%lu skipped=%lu\n",
		       e->file, o->frames, ids, (unsigned long)p->rx_ok,
		       (unsigned long)p->rx_bad_crc, (unsigned long)p->rx_bad_len,
		       (unsigned long)p->rx_unknown_id, (unsigned long)p->rx_seq_gaps,
		       (unsigned long)p->rx_skipped);
		return -1;
	}
	return 0;
}

union fx_msg {
#define FX_UNION(id, NAME, name, dir, len, seed) struct khep_##name name;
	KHEP_MSGS(FX_UNION)
#undef FX_UNION
};

/* Unpack with the message's codec and pack again. Returns the packed length or -1. */
static int repack(uint8_t id, const uint8_t *payload, uint8_t len, uint8_t *out)
{
	union fx_msg m;

	switch (id) {
#define FX_REPACK(id_, NAME, name, dir, len_, seed)                     \
	case id_:                                                       \
		if (khep_##name##_unpack(&m.name, payload, len) != 0) { \
			return -1;                                      \
		}                                                       \
		return (int)khep_##name##_pack(&m.name, out);
		KHEP_MSGS(FX_REPACK)
#undef FX_REPACK
	default:
		return -1;
	}
}

int fx_roundtrip(const char *file, const uint8_t *b, size_t n)
{
	struct fx_outcome o;
	uint8_t payload[KHEP_MAX_PAYLOAD];
	uint8_t frame[KHEP_MAX_FRAME];
	const struct khep_frame *f = &o.delivered[0];
	int len;
	int flen;

	fx_parse(b, n, &o);
	if (o.frames != 1) {
		printf("%s: %u frames delivered, expected 1\n", file, o.frames);
		return -1;
	}
	len = repack(f->id, f->payload, f->len, payload);
	if (len != f->len || memcmp(payload, f->payload, f->len) != 0) {
		printf("%s: pack(unpack(payload)) differs from the payload\n", file);
		return -1;
	}
	flen = khep_frame_encode(frame, sizeof(frame), f->id, f->seq, payload, (uint8_t)len);
	if (flen < 0 || (size_t)flen != n || memcmp(frame, b, n) != 0) {
		printf("%s: re-encoded frame differs from the file\n", file);
		return -1;
	}
	return 0;
}

#define SENTINELS 10
#define SENTINEL_LEN 8 /* LED: 2 payload bytes */

static size_t sentinel_stream(uint8_t *out)
{
	static const uint8_t led[2] = {1, KHEP_LED_ON};
	size_t i;

	for (i = 0; i < SENTINELS; i++) {
		if (khep_frame_encode(out + i * SENTINEL_LEN, SENTINEL_LEN, KHEP_MSG_LED, 200, led,
		                      2) != SENTINEL_LEN) {
			return 0;
		}
	}
	return SENTINELS * SENTINEL_LEN;
}

/* Feed head + sentinels; count frames other than the sentinel and missing sentinels. */
static void feed_with_sentinels(const uint8_t *head, size_t n, struct fx_sweep *r,
                                struct khep_parser *out)
{
	uint8_t buf[FX_MAX_FILE + SENTINELS * SENTINEL_LEN];
	struct fx_outcome o;
	size_t s = sentinel_stream(buf + n);
	unsigned good = 0;
	unsigned i;

	memcpy(buf, head, n);
	fx_parse(buf, n + s, &o);
	for (i = 0; i < o.frames && i < FX_MAX_DELIVERED; i++) {
		const struct khep_frame *f = &o.delivered[i];

		if (f->id == KHEP_MSG_LED && f->seq == 200 && f->len == 2 &&
		    memcmp(f->payload, buf + n + 4, 2) == 0) {
			good++;
		}
	}
	r->wrong += o.frames - good;
	r->missed += SENTINELS - good;
	*out = o.parser;
}

void fx_sweep_frame(const uint8_t *b, size_t n, struct fx_sweep *r)
{
	uint8_t c[FX_MAX_FILE];
	struct khep_parser p;
	struct fx_outcome alone;
	size_t pos;
	size_t k;
	unsigned v;

	for (pos = 0; pos < n; pos++) {
		for (v = 0; v < 256; v++) {
			uint32_t want;

			if (v == b[pos]) {
				continue;
			}
			memcpy(c, b, n);
			c[pos] = (uint8_t)v;
			r->corrupted++;
			feed_with_sentinels(c, n, r, &p);
			/* The counter that must move, by the byte that was hit. */
			if (pos == 0) {
				want = p.rx_skipped;
			} else if (pos == 1 && !khep_msg_len_ok(c[3], c[1])) {
				want = p.rx_bad_len;
			} else if (pos == 3 && khep_msg_seed(c[3]) < 0) {
				want = p.rx_unknown_id;
			} else if (pos == 3 && !khep_msg_len_ok(c[3], c[1])) {
				want = p.rx_bad_len;
			} else {
				want = p.rx_bad_crc;
			}
			if (want == 0) {
				r->bad_counter++;
			}
		}
	}
	for (k = 1; k < n; k++) {
		r->truncated++;
		/* Alone, a prefix is just incomplete: nothing delivered or counted. */
		fx_parse(b, k, &alone);
		if (alone.frames != 0) {
			r->wrong += alone.frames;
		}
		if (alone.parser.rx_bad_crc + alone.parser.rx_bad_len + alone.parser.rx_unknown_id +
		            alone.parser.rx_skipped !=
		    0) {
			r->bad_counter++;
		}
		feed_with_sentinels(b, k, r, &p);
		if (p.rx_bad_crc + p.rx_bad_len + p.rx_unknown_id == 0) {
			r->bad_counter++;
		}
	}
}

static uint32_t fx_rng(uint32_t *s)
{
	*s ^= *s << 13;
	*s ^= *s >> 17;
	*s ^= *s << 5;
	return *s;
}

struct fx_expect_ctx {
	const uint8_t *const *frames;
	const size_t *lens;
	const size_t *order; /* indices into frames, in stream order */
	size_t n;
	size_t next;
	unsigned long bad;
};

static void expect_next(const struct khep_frame *f, void *ctx)
{
	struct fx_expect_ctx *x = ctx;
	const uint8_t *want;

	if (x->next >= x->n) {
		x->bad++;
		return;
	}
	want = x->frames[x->order[x->next++]];
	if (f->len != want[1] || f->seq != want[2] || f->id != want[3] ||
	    memcmp(f->payload, want + 4, f->len) != 0) {
		x->bad++;
	}
}

unsigned long fx_garbage_stream(const uint8_t *const *frames, const size_t *lens, size_t nframes,
                                unsigned count, uint32_t seed)
{
	static uint8_t stream[(FX_MAX_FILE + 32) * 64];
	static size_t order[4096];
	struct fx_expect_ctx x = {frames, lens, order, 0, 0, 0};
	struct khep_parser p;
	uint32_t s = seed;
	unsigned done = 0;

	khep_parser_init(&p);
	while (done < count) {
		size_t used = 0;

		/* Chunks of up to 64 frames keep the buffers small. */
		for (x.n = 0, x.next = 0; x.n < 64 && done < count; x.n++, done++) {
			size_t g = fx_rng(&s) % 25u;
			size_t pick = fx_rng(&s) % nframes;

			while (g-- > 0) {
				stream[used++] =
				        (fx_rng(&s) & 3u) == 0 ? KHEP_SOF : (uint8_t)fx_rng(&s);
			}
			memcpy(stream + used, frames[pick], lens[pick]);
			used += lens[pick];
			order[x.n] = pick;
		}
		/* Flush any fake header still waiting for bytes. */
		memset(stream + used, 0, KHEP_MAX_FRAME);
		used += KHEP_MAX_FRAME;
		khep_parse_buffer(&p, stream, used, expect_next, &x);
		x.bad += x.n - x.next;
	}
	return x.bad;
}
