/*
 * khep_check.h: a tiny test harness for the portable conformance programs
 * that must also run under qemu-m68k, where CMocka is not installed (Debian
 * ships no m68k build of it). Host-only unit tests use CMocka instead.
 *
 *   static void test_something(void) { KCHECK(x == 1); KCHECK_EQ_U(a, b); }
 *   int main(void) {
 *           static const struct kcheck_case cases[] = {KCASE(test_something)};
 *           return kcheck_run("test_codec_portable", cases, KCHECK_COUNT(cases));
 *   }
 *
 * kcheck_run prints one line per failed check, a line per case, and ends
 * with the plain closing line "N passed, N failed" (counting cases). It
 * returns 0 only if every case passed and at least one ran.
 */
#ifndef KHEP_CHECK_H
#define KHEP_CHECK_H

#include <stdio.h>

struct kcheck_case {
	const char *name;
	void (*fn)(void);
};

#define KCASE(fn)       \
	{               \
#fn, fn \
	}
#define KCHECK_COUNT(a) (sizeof(a) / sizeof((a)[0]))

/* Failures seen in the case being run; reset by kcheck_run. */
static int kcheck_failures;

#define KCHECK(cond)                                                             \
	do {                                                                     \
		if (!(cond)) {                                                   \
			kcheck_failures++;                                       \
			printf("  FAIL %s:%d: %s\n", __FILE__, __LINE__, #cond); \
		}                                                                \
	} while (0)

#define KCHECK_EQ_U(a, b)                                                                       \
	do {                                                                                    \
		unsigned long kc_a_ = (unsigned long)(a);                                       \
		unsigned long kc_b_ = (unsigned long)(b);                                       \
		if (kc_a_ != kc_b_) {                                                           \
			kcheck_failures++;                                                      \
			printf("  FAIL %s:%d: %s == %s (%lu != %lu)\n", __FILE__, __LINE__, #a, \
			       #b, kc_a_, kc_b_);                                               \
		}                                                                               \
	} while (0)

#define KCHECK_EQ_I(a, b)                                                                       \
	do {                                                                                    \
		long kc_a_ = (long)(a);                                                         \
		long kc_b_ = (long)(b);                                                         \
		if (kc_a_ != kc_b_) {                                                           \
			kcheck_failures++;                                                      \
			printf("  FAIL %s:%d: %s == %s (%ld != %ld)\n", __FILE__, __LINE__, #a, \
			       #b, kc_a_, kc_b_);                                               \
		}                                                                               \
	} while (0)

static int kcheck_run(const char *suite, const struct kcheck_case *cases, size_t n)
{
	size_t i;
	int passed = 0;
	int failed = 0;

	printf("[suite] %s: %zu cases\n", suite, n);
	for (i = 0; i < n; i++) {
		kcheck_failures = 0;
		cases[i].fn();
		if (kcheck_failures == 0) {
			passed++;
			printf("[ ok ] %s\n", cases[i].name);
		} else {
			failed++;
			printf("[FAIL] %s (%d checks)\n", cases[i].name, kcheck_failures);
		}
	}
	printf("%d passed, %d failed\n", passed, failed);
	return (failed == 0 && passed > 0) ? 0 : 1;
}

#endif /* KHEP_CHECK_H */
