/*
 * k2_libgcc.c: CPU32-safe replacements for the libgcc helpers whose Debian
 * m68k build uses 68020 bit-field instructions (bfffo), which the CPU32
 * lacks: 64-bit division and modulo, and the bit counts. Linked as objects
 * of the image, ahead of libgcc.a, so these win; tests/image proves that the
 * final ELF holds no instruction the CPU32 cannot run.
 *
 * Division is restoring shift-subtract (one quotient bit per step, Knuth
 * TAOCP vol. 2, 4.3.1), with the 32-bit case done by the CPU's divu.l.
 * Division by zero is undefined in C; here it yields an all-ones quotient
 * and the dividend as remainder.
 */
#include <stdint.h>

uint64_t __udivmoddi4(uint64_t n, uint64_t d, uint64_t *rem);
uint64_t __udivdi3(uint64_t n, uint64_t d);
uint64_t __umoddi3(uint64_t n, uint64_t d);
int64_t __divmoddi4(int64_t a, int64_t b, int64_t *rem);
int64_t __divdi3(int64_t a, int64_t b);
int64_t __moddi3(int64_t a, int64_t b);
int __clzsi2(uint32_t x);
int __ctzsi2(uint32_t x);
int __clzdi2(uint64_t x);
int __ctzdi2(uint64_t x);
int __ffssi2(uint32_t x);
int __ffsdi2(uint64_t x);

uint64_t __udivmoddi4(uint64_t n, uint64_t d, uint64_t *rem)
{
	uint64_t q = 0;
	uint64_t r = 0;
	int i;

	if (d == 0) {
		if (rem) {
			*rem = n;
		}
		return ~(uint64_t)0;
	}
	if ((n >> 32) == 0 && (d >> 32) == 0) {
		uint32_t n32 = (uint32_t)n;
		uint32_t d32 = (uint32_t)d;

		if (rem) {
			*rem = n32 % d32;
		}
		return n32 / d32;
	}
	for (i = 0; i < 64; i++) {
		r = (r << 1) | (n >> 63);
		n <<= 1;
		q <<= 1;
		if (r >= d) {
			r -= d;
			q |= 1;
		}
	}
	if (rem) {
		*rem = r;
	}
	return q;
}

uint64_t __udivdi3(uint64_t n, uint64_t d)
{
	return __udivmoddi4(n, d, 0);
}

uint64_t __umoddi3(uint64_t n, uint64_t d)
{
	uint64_t r;

	(void)__udivmoddi4(n, d, &r);
	return r;
}

/* Truncating signed division: quotient toward zero, remainder has a's sign. */
int64_t __divmoddi4(int64_t a, int64_t b, int64_t *rem)
{
	uint64_t ua = a < 0 ? -(uint64_t)a : (uint64_t)a;
	uint64_t ub = b < 0 ? -(uint64_t)b : (uint64_t)b;
	uint64_t ur;
	uint64_t uq = __udivmoddi4(ua, ub, &ur);

	if (rem) {
		*rem = (int64_t)(a < 0 ? -ur : ur);
	}
	return (int64_t)((a < 0) != (b < 0) ? -uq : uq);
}

int64_t __divdi3(int64_t a, int64_t b)
{
	return __divmoddi4(a, b, 0);
}

int64_t __moddi3(int64_t a, int64_t b)
{
	int64_t r;

	(void)__divmoddi4(a, b, &r);
	return r;
}

/* Undefined for x == 0 (as in libgcc); returns 32 here. */
int __clzsi2(uint32_t x)
{
	int n = 0;

	if (x == 0) {
		return 32;
	}
	if (!(x & 0xFFFF0000u)) {
		n += 16;
		x <<= 16;
	}
	if (!(x & 0xFF000000u)) {
		n += 8;
		x <<= 8;
	}
	if (!(x & 0xF0000000u)) {
		n += 4;
		x <<= 4;
	}
	if (!(x & 0xC0000000u)) {
		n += 2;
		x <<= 2;
	}
	if (!(x & 0x80000000u)) {
		n += 1;
	}
	return n;
}

int __ctzsi2(uint32_t x)
{
	return x == 0 ? 32 : 31 - __clzsi2(x & -x);
}

int __clzdi2(uint64_t x)
{
	uint32_t hi = (uint32_t)(x >> 32);

	return hi ? __clzsi2(hi) : 32 + __clzsi2((uint32_t)x);
}

int __ctzdi2(uint64_t x)
{
	uint32_t lo = (uint32_t)x;

	return lo ? __ctzsi2(lo) : 32 + __ctzsi2((uint32_t)(x >> 32));
}

int __ffssi2(uint32_t x)
{
	return x == 0 ? 0 : __ctzsi2(x) + 1;
}

int __ffsdi2(uint64_t x)
{
	return x == 0 ? 0 : __ctzdi2(x) + 1;
}
