/*
 * fixture_suite: the codec checks shared by the CMocka test (test_codec.c)
 * and the portable program run under qemu-m68k (test_codec_portable.c).
 * Plain C99 with stdio only; every function returns a count or 0/-1 and
 * leaves the asserting to its caller. Fixture paths are relative to the
 * working directory tests/ (fixtures/packets/...).
 */
#ifndef KHEP_TEST_FIXTURE_SUITE_H
#define KHEP_TEST_FIXTURE_SUITE_H

#include <stddef.h>
#include <stdint.h>

#include "khep/proto.h"

#define FX_DIR "fixtures/packets/"
#define FX_MAX_ENTRIES 128
#define FX_MAX_FILE 512
#define FX_MAX_DELIVERED 16

/* One line of MANIFEST.txt. */
struct fx_entry {
	char file[64];   /* e.g. "telemetry_nominal.bin" */
	char kind[8];    /* "frame" (one valid frame) or "stream" */
	unsigned frames; /* frames delivered */
	char ids[64];    /* delivered ids, hex, comma separated, or "-" */
	unsigned ok;
	unsigned bad_crc;
	unsigned bad_len;
	unsigned unknown_id;
	unsigned seq_gaps;
	unsigned skipped;
};

/* What a fresh parser reported for a byte stream. */
struct fx_outcome {
	unsigned frames;
	struct khep_frame delivered[FX_MAX_DELIVERED]; /* the first ones */
	struct khep_parser parser;                     /* final state, counters */
};

/* Read MANIFEST.txt into e (cap entries). Returns the entries read, or -1. */
int fx_load_manifest(struct fx_entry *e, size_t cap);

/* Read fixtures/packets/<file>. Returns its length, or -1. */
int fx_read(const char *file, uint8_t *buf, size_t cap);

/* Feed n bytes to a fresh parser (khep_parse_buffer). */
void fx_parse(const uint8_t *b, size_t n, struct fx_outcome *o);

/*
 * Compare an outcome with a manifest entry: frames, ids in order and all
 * six counters. Returns 0, or -1 with a reason printed to stdout.
 */
int fx_check_outcome(const struct fx_entry *e, const struct fx_outcome *o);

/*
 * A kind-frame fixture: parse it, unpack the payload with the message's
 * generated codec, pack it again (must equal the payload) and encode the
 * frame again (must equal the file). Returns 0, or -1 with a reason printed.
 */
int fx_roundtrip(const char *file, const uint8_t *b, size_t n);

struct fx_sweep {
	unsigned long corrupted;   /* corrupted frames fed */
	unsigned long truncated;   /* truncated frames fed */
	unsigned long wrong;       /* frames delivered that were not sent intact */
	unsigned long missed;      /* intact sentinel frames not delivered */
	unsigned long bad_counter; /* the expected rejection counter did not move */
};

/*
 * Every single-byte corruption (all 255 other values at every position)
 * and every truncation of the frame b[0..n), each followed by sentinel
 * frames; adds to *r. A correct parser delivers exactly the sentinels.
 */
void fx_sweep_frame(const uint8_t *b, size_t n, struct fx_sweep *r);

/*
 * Interleave `count` frames drawn from frames[] (nframes files' bytes) with
 * random garbage (seeded; often 0xAA) and check that exactly those frames
 * are delivered, in order. Returns the frames missing or wrong (0 is good).
 */
unsigned long fx_garbage_stream(const uint8_t *const *frames, const size_t *lens, size_t nframes,
                                unsigned count, uint32_t seed);

#endif /* KHEP_TEST_FIXTURE_SUITE_H */
