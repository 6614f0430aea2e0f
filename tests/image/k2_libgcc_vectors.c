/*
 * k2_libgcc_vectors.c: drives the CPU32-safe libgcc replacements of
 * firmware/hal/khepera2/k2_libgcc.c over fixed edge cases and a seeded
 * xorshift64 stream, printing "op a b result" lines in hex. Built for
 * m68k-linux and run under qemu-m68k by check_libgcc.py, which recomputes
 * every line with Python integers.
 */
#include <inttypes.h>
#include <stdint.h>
#include <stdio.h>

uint64_t __udivdi3(uint64_t n, uint64_t d);
uint64_t __umoddi3(uint64_t n, uint64_t d);
int64_t __divdi3(int64_t a, int64_t b);
int64_t __moddi3(int64_t a, int64_t b);
int __clzsi2(uint32_t x);
int __ctzsi2(uint32_t x);
int __clzdi2(uint64_t x);
int __ctzdi2(uint64_t x);
int __ffssi2(uint32_t x);
int __ffsdi2(uint64_t x);

static uint64_t rng = 0x9E3779B97F4A7C15u;

/* Marsaglia, "Xorshift RNGs", J. Stat. Software 8(14), 2003. */
static uint64_t next(void)
{
	rng ^= rng << 13;
	rng ^= rng >> 7;
	rng ^= rng << 17;
	return rng;
}

static void one(uint64_t a, uint64_t b)
{
	int64_t sa = (int64_t)a;
	int64_t sb = (int64_t)b;

	if (b != 0) {
		printf("udiv %016" PRIx64 " %016" PRIx64 " %016" PRIx64 "\n", a, b,
		       __udivdi3(a, b));
		printf("umod %016" PRIx64 " %016" PRIx64 " %016" PRIx64 "\n", a, b,
		       __umoddi3(a, b));
		if (!(sa == INT64_MIN && sb == -1)) {
			printf("sdiv %016" PRIx64 " %016" PRIx64 " %016" PRIx64 "\n", a, b,
			       (uint64_t)__divdi3(sa, sb));
			printf("smod %016" PRIx64 " %016" PRIx64 " %016" PRIx64 "\n", a, b,
			       (uint64_t)__moddi3(sa, sb));
		}
	}
	if (a != 0) {
		printf("clzd %016" PRIx64 " 0 %x\n", a, (unsigned)__clzdi2(a));
		printf("ctzd %016" PRIx64 " 0 %x\n", a, (unsigned)__ctzdi2(a));
	}
	printf("ffsd %016" PRIx64 " 0 %x\n", a, (unsigned)__ffsdi2(a));
	if ((uint32_t)a != 0) {
		printf("clzs %08" PRIx32 " 0 %x\n", (uint32_t)a, (unsigned)__clzsi2((uint32_t)a));
		printf("ctzs %08" PRIx32 " 0 %x\n", (uint32_t)a, (unsigned)__ctzsi2((uint32_t)a));
	}
	printf("ffss %08" PRIx32 " 0 %x\n", (uint32_t)a, (unsigned)__ffssi2((uint32_t)a));
}

int main(void)
{
	static const uint64_t edge[] = {
	        0,
	        1,
	        2,
	        3,
	        7,
	        0xFF,
	        0x7FFFFFFF,
	        0x80000000u,
	        0xFFFFFFFFu,
	        0x100000000u,
	        0x7FFFFFFFFFFFFFFFu,
	        0x8000000000000000u,
	        0xFFFFFFFFFFFFFFFFu,
	        0xFFFFFFFF00000000u,
	        0x123456789ABCDEF0u,
	        80000,
	        53000,
	        65536,
	};
	unsigned i, j;

	for (i = 0; i < sizeof(edge) / sizeof(edge[0]); i++) {
		for (j = 0; j < sizeof(edge) / sizeof(edge[0]); j++) {
			one(edge[i], edge[j]);
		}
	}
	for (i = 0; i < 3000; i++) {
		uint64_t a = next();
		uint64_t b = next() >> (next() & 63);

		one(a >> (i % 40), b);
	}
	return 0;
}
