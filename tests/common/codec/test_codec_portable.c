/*
 * The C codec against the packet fixtures, portable (khep_check.h) so that
 * the m68k-test build runs it under qemu-m68k on the same files: decode and
 * re-encode every frame fixture byte for byte, the expected outcome of
 * every stream fixture, the corruption and truncation sweep, garbage
 * streams. Run from tests/ (fixtures/packets/...).
 */
#include <stdio.h>
#include <string.h>

#include "fixture_suite.h"
#include "khep_check.h"

static struct fx_entry entries[FX_MAX_ENTRIES];
static int n_entries;
static uint8_t files[FX_MAX_ENTRIES][FX_MAX_FILE];
static size_t lens[FX_MAX_ENTRIES];

static void test_manifest_loads(void)
{
	int i;

	n_entries = fx_load_manifest(entries, FX_MAX_ENTRIES);
	KCHECK(n_entries > 0);
	for (i = 0; i < n_entries; i++) {
		int n = fx_read(entries[i].file, files[i], FX_MAX_FILE);

		KCHECK(n > 0);
		lens[i] = n > 0 ? (size_t)n : 0;
	}
}

static void test_frames_roundtrip(void)
{
	int checked = 0;
	int i;

	for (i = 0; i < n_entries; i++) {
		if (strcmp(entries[i].kind, "frame") == 0) {
			KCHECK(fx_roundtrip(entries[i].file, files[i], lens[i]) == 0);
			checked++;
		}
	}
	printf("  %d frame fixtures decoded and re-encoded byte for byte\n", checked);
	KCHECK(checked > 0);
}

static void test_outcomes_match_manifest(void)
{
	struct fx_outcome o;
	int i;

	for (i = 0; i < n_entries; i++) {
		fx_parse(files[i], lens[i], &o);
		KCHECK(fx_check_outcome(&entries[i], &o) == 0);
	}
}

static void test_corruption_sweep(void)
{
	struct fx_sweep r = {0, 0, 0, 0, 0};
	int i;

	for (i = 0; i < n_entries; i++) {
		if (strcmp(entries[i].kind, "frame") == 0) {
			fx_sweep_frame(files[i], lens[i], &r);
		}
	}
	printf("  corruption sweep: %lu corrupted + %lu truncated frames, %lu wrongly "
	       "accepted, %lu sentinels missed, %lu without the right counter\n",
	       r.corrupted, r.truncated, r.wrong, r.missed, r.bad_counter);
	KCHECK(r.corrupted > 0);
	KCHECK_EQ_U(r.wrong, 0);
	KCHECK_EQ_U(r.missed, 0);
	KCHECK_EQ_U(r.bad_counter, 0);
}

static void test_garbage_streams(void)
{
	const uint8_t *fr[FX_MAX_ENTRIES];
	size_t fl[FX_MAX_ENTRIES];
	size_t n = 0;
	int i;

	for (i = 0; i < n_entries; i++) {
		if (strcmp(entries[i].kind, "frame") == 0) {
			fr[n] = files[i];
			fl[n++] = lens[i];
		}
	}
	KCHECK(n > 0);
	KCHECK_EQ_U(fx_garbage_stream(fr, fl, n, 2000, 0xC0DE5EEDu), 0);
}

int main(void)
{
	static const struct kcheck_case cases[] = {
	        KCASE(test_manifest_loads),          KCASE(test_frames_roundtrip),
	        KCASE(test_outcomes_match_manifest), KCASE(test_corruption_sweep),
	        KCASE(test_garbage_streams),
	};

	return kcheck_run("test_codec_portable", cases, KCHECK_COUNT(cases));
}
