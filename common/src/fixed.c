/*
 * Fixed-point arithmetic and binary angles; contract and bounds in fixed.h.
 * Everything works on magnitudes and applies the sign last, which gives
 * halves-away-from-zero rounding and exact odd symmetry at no extra cost.
 */
#include "khep/fixed.h"

/* An unsigned 64-bit value as two words, so both builds share one code path. */
struct wide {
	uint32_t hi;
	uint32_t lo;
};

#ifdef KHEP_FIXED_NO64
/* 32x32->64 from four 16x16->32 products (schoolbook, Knuth TAOCP 4.3.1 M). */
static struct wide wide_mul(uint32_t a, uint32_t b)
{
	uint32_t al = a & 0xFFFFu;
	uint32_t ah = a >> 16;
	uint32_t bl = b & 0xFFFFu;
	uint32_t bh = b >> 16;
	uint32_t ll = al * bl;
	uint32_t hl = ah * bl;
	uint32_t mid = al * bh + (ll >> 16); /* < 2^32: (2^16-1)^2 + 2^16-1 */
	uint32_t carry;
	struct wide w;

	mid += hl;
	carry = mid < hl ? 0x10000u : 0u;
	w.lo = (mid << 16) | (ll & 0xFFFFu);
	w.hi = ah * bh + (mid >> 16) + carry;
	return w;
}
#else
static struct wide wide_mul(uint32_t a, uint32_t b)
{
	uint64_t p = (uint64_t)a * b;
	struct wide w;

	w.hi = (uint32_t)(p >> 32);
	w.lo = (uint32_t)p;
	return w;
}
#endif /* KHEP_FIXED_NO64 */

static struct wide wide_add(struct wide w, uint32_t x)
{
	w.lo += x;
	w.hi += w.lo < x ? 1u : 0u;
	return w;
}

/*
 * w / 2^s rounded half up, 1 <= s <= 31. Returns the low 32 bits of the
 * result; *fits tells whether those are all of it.
 */
static uint32_t wide_round_shift(struct wide w, unsigned s, bool *fits)
{
	w = wide_add(w, 1u << (s - 1));
	*fits = (w.hi >> s) == 0;
	return (w.hi << (32 - s)) | (w.lo >> s);
}

static uint32_t mag(int32_t v)
{
	return v < 0 ? 0u - (uint32_t)v : (uint32_t)v;
}

/* Two's complement reinterpretation without implementation-defined casts. */
static int32_t to_i32(uint32_t u)
{
	return u < 0x80000000u ? (int32_t)u : -(int32_t)(0xFFFFFFFFu - u) - 1;
}

static int32_t with_sign(uint32_t m, bool neg)
{
	return to_i32(neg ? 0u - m : m);
}

static int32_t with_sign_sat(uint32_t m, bool fits, bool neg)
{
	if (neg) {
		return (!fits || m > 0x80000000u) ? Q16_16_MIN : with_sign(m, true);
	}
	return (!fits || m > 0x7FFFFFFFu) ? Q16_16_MAX : (int32_t)m;
}

q16_16_t q16_16_from_int(int32_t v)
{
	return to_i32((uint32_t)v << 16);
}

int32_t q16_16_to_int_round(q16_16_t v)
{
	return with_sign((mag(v) + 0x8000u) >> 16, v < 0);
}

q16_16_t q16_16_add_sat(q16_16_t a, q16_16_t b)
{
	int32_t r = to_i32((uint32_t)a + (uint32_t)b);

	if (a >= 0 && b >= 0 && r < 0) {
		return Q16_16_MAX;
	}
	if (a < 0 && b < 0 && r >= 0) {
		return Q16_16_MIN;
	}
	return r;
}

q16_16_t q16_16_sub_sat(q16_16_t a, q16_16_t b)
{
	int32_t r = to_i32((uint32_t)a - (uint32_t)b);

	if (a >= 0 && b < 0 && r < 0) {
		return Q16_16_MAX;
	}
	if (a < 0 && b >= 0 && r >= 0) {
		return Q16_16_MIN;
	}
	return r;
}

q16_16_t q16_16_mul(q16_16_t a, q16_16_t b)
{
	bool fits;
	uint32_t m = wide_round_shift(wide_mul(mag(a), mag(b)), 16, &fits);

	/* Negating the low word of the magnitude is the exact result mod 2^32. */
	return with_sign(m, (a < 0) != (b < 0));
}

q16_16_t q16_16_mul_sat(q16_16_t a, q16_16_t b)
{
	bool fits;
	uint32_t m = wide_round_shift(wide_mul(mag(a), mag(b)), 16, &fits);

	return with_sign_sat(m, fits, (a < 0) != (b < 0));
}

/*
 * Restoring division, one quotient bit a step, for the 16 fraction bits:
 * 32-bit only in both builds (the CPU32 divides 32/32 natively).
 */
q16_16_t q16_16_div_sat(q16_16_t a, q16_16_t b)
{
	bool neg = (a < 0) != (b < 0);
	uint32_t ua = mag(a);
	uint32_t ub = mag(b);
	uint32_t q;
	uint32_t r;
	int i;

	if (b == 0) {
		return a >= 0 ? Q16_16_MAX : Q16_16_MIN;
	}
	q = ua / ub;
	r = ua % ub;
	if (q > 0x8000u) {
		return with_sign_sat(0, false, neg);
	}
	for (i = 0; i < 16; i++) {
		r <<= 1; /* r < ub <= 2^31 */
		q <<= 1;
		if (r >= ub) {
			r -= ub;
			q |= 1u;
		}
	}
	if (r >= ub - r) {
		q++;
	}
	return with_sign_sat(q, true, neg);
}

int32_t q1_15_mul_i32(q1_15_t a, int32_t b)
{
	bool fits;
	uint32_t m = wide_round_shift(wide_mul(mag(a), mag(b)), 15, &fits);

	return with_sign(m, (a < 0) != (b < 0));
}

/* round(sin(i * pi / 512) * 2^30), i = 0..256: a quarter wave, Q2.30. */
/* clang-format off */
static const uint32_t sin_tab[257] = {
	0x00000000, 0x006487c4, 0x00c90e90, 0x012d936c, 0x0192155f, 0x01f69373,
	0x025b0caf, 0x02bf801a, 0x0323ecbe, 0x038851a2, 0x03ecadcf, 0x0451004d,
	0x04b54825, 0x0519845e, 0x057db403, 0x05e1d61b, 0x0645e9af, 0x06a9edc9,
	0x070de172, 0x0771c3b3, 0x07d59396, 0x08395024, 0x089cf867, 0x09008b6a,
	0x09640837, 0x09c76dd8, 0x0a2abb59, 0x0a8defc3, 0x0af10a22, 0x0b540982,
	0x0bb6ecef, 0x0c19b374, 0x0c7c5c1e, 0x0cdee5f9, 0x0d415013, 0x0da39978,
	0x0e05c135, 0x0e67c65a, 0x0ec9a7f3, 0x0f2b650f, 0x0f8cfcbe, 0x0fee6e0d,
	0x104fb80e, 0x10b0d9d0, 0x1111d263, 0x1172a0d7, 0x11d3443f, 0x1233bbac,
	0x1294062f, 0x12f422db, 0x135410c3, 0x13b3cefa, 0x14135c94, 0x1472b8a5,
	0x14d1e242, 0x1530d881, 0x158f9a76, 0x15ee2738, 0x164c7ddd, 0x16aa9d7e,
	0x17088531, 0x1766340f, 0x17c3a931, 0x1820e3b0, 0x187de2a7, 0x18daa52f,
	0x19372a64, 0x19937161, 0x19ef7944, 0x1a4b4128, 0x1aa6c82b, 0x1b020d6c,
	0x1b5d100a, 0x1bb7cf23, 0x1c1249d8, 0x1c6c7f4a, 0x1cc66e99, 0x1d2016e9,
	0x1d79775c, 0x1dd28f15, 0x1e2b5d38, 0x1e83e0eb, 0x1edc1953, 0x1f340596,
	0x1f8ba4dc, 0x1fe2f64c, 0x2039f90f, 0x2090ac4d, 0x20e70f32, 0x213d20e8,
	0x2192e09b, 0x21e84d76, 0x223d66a8, 0x22922b5e, 0x22e69ac8, 0x233ab414,
	0x238e7673, 0x23e1e117, 0x2434f332, 0x2487abf7, 0x24da0a9a, 0x252c0e4f,
	0x257db64c, 0x25cf01c8, 0x261feffa, 0x2670801a, 0x26c0b162, 0x2710830c,
	0x275ff452, 0x27af0472, 0x27fdb2a7, 0x284bfe2f, 0x2899e64a, 0x28e76a37,
	0x29348937, 0x2981428c, 0x29cd9578, 0x2a19813f, 0x2a650525, 0x2ab02071,
	0x2afad269, 0x2b451a55, 0x2b8ef77d, 0x2bd8692b, 0x2c216eaa, 0x2c6a0746,
	0x2cb2324c, 0x2cf9ef09, 0x2d413ccd, 0x2d881ae8, 0x2dce88aa, 0x2e148566,
	0x2e5a1070, 0x2e9f291b, 0x2ee3cebe, 0x2f2800af, 0x2f6bbe45, 0x2faf06da,
	0x2ff1d9c7, 0x30343667, 0x30761c18, 0x30b78a36, 0x30f8801f, 0x3138fd35,
	0x317900d6, 0x31b88a66, 0x31f79948, 0x32362ce0, 0x32744493, 0x32b1dfc9,
	0x32eefdea, 0x332b9e5e, 0x3367c090, 0x33a363ec, 0x33de87de, 0x34192bd5,
	0x34534f41, 0x348cf190, 0x34c61236, 0x34feb0a5, 0x3536cc52, 0x356e64b2,
	0x35a5793c, 0x35dc0968, 0x361214b0, 0x36479a8e, 0x367c9a7e, 0x36b113fd,
	0x36e5068a, 0x371871a5, 0x374b54ce, 0x377daf89, 0x37af8159, 0x37e0c9c3,
	0x3811884d, 0x3841bc7f, 0x387165e3, 0x38a08402, 0x38cf1669, 0x38fd1ca4,
	0x392a9642, 0x395782d3, 0x3983e1e8, 0x39afb313, 0x39daf5e8, 0x3a05a9fd,
	0x3a2fcee8, 0x3a596442, 0x3a8269a3, 0x3aaadea6, 0x3ad2c2e8, 0x3afa1605,
	0x3b20d79e, 0x3b470753, 0x3b6ca4c4, 0x3b91af97, 0x3bb6276e, 0x3bda0bf0,
	0x3bfd5cc4, 0x3c201994, 0x3c42420a, 0x3c63d5d1, 0x3c84d496, 0x3ca53e09,
	0x3cc511d9, 0x3ce44fb7, 0x3d02f757, 0x3d21086c, 0x3d3e82ae, 0x3d5b65d2,
	0x3d77b192, 0x3d9365a8, 0x3dae81cf, 0x3dc905c5, 0x3de2f148, 0x3dfc4418,
	0x3e14fdf7, 0x3e2d1ea8, 0x3e44a5ef, 0x3e5b9392, 0x3e71e759, 0x3e87a10c,
	0x3e9cc076, 0x3eb14563, 0x3ec52fa0, 0x3ed87efc, 0x3eeb3347, 0x3efd4c54,
	0x3f0ec9f5, 0x3f1fabff, 0x3f2ff24a, 0x3f3f9cab, 0x3f4eaafe, 0x3f5d1d1d,
	0x3f6af2e3, 0x3f782c30, 0x3f84c8e2, 0x3f90c8da, 0x3f9c2bfb, 0x3fa6f228,
	0x3fb11b48, 0x3fbaa740, 0x3fc395f9, 0x3fcbe75e, 0x3fd39b5a, 0x3fdab1d9,
	0x3fe12acb, 0x3fe7061f, 0x3fec43c7, 0x3ff0e3b6, 0x3ff4e5e0, 0x3ff84a3c,
	0x3ffb10c1, 0x3ffd3969, 0x3ffec42d, 0x3fffb10b, 0x40000000,};
/* clang-format on */

/* sin of r quarter-turn units (angle32, 0..2^30) as a Q2.30 magnitude. */
static uint32_t quarter_sin(uint32_t r)
{
	uint32_t idx = r >> 22;
	bool fits;

	if (idx >= 256) {
		return sin_tab[256];
	}
	return sin_tab[idx] +
	       wide_round_shift(wide_mul(sin_tab[idx + 1] - sin_tab[idx], r & 0x3FFFFFu), 22,
	                        &fits);
}

q2_30_t angle32_sin(angle32_t a)
{
	uint32_t r = a & 0x3FFFFFFFu;
	int32_t m;

	if (a & 0x40000000u) {
		r = 0x40000000u - r;
	}
	m = (int32_t)quarter_sin(r);
	return (a & 0x80000000u) ? -m : m;
}

q2_30_t angle32_cos(angle32_t a)
{
	return angle32_sin(a + 0x40000000u);
}

q1_15_t angle16_sin(angle16_t a)
{
	q2_30_t v = angle32_sin((angle32_t)a << 16);
	uint32_t m = (mag(v) + 0x4000u) >> 15;

	if (m > 0x7FFFu) {
		m = 0x7FFFu;
	}
	return (q1_15_t)(v < 0 ? -(int32_t)m : (int32_t)m);
}

q1_15_t angle16_cos(angle16_t a)
{
	return angle16_sin((angle16_t)(a + ANGLE16_QUARTER_TURN));
}

/* round(atan(i / 256) / 2pi * 2^32), i = 0..256: the first octant, angle32. */
/* clang-format off */
static const uint32_t atan_tab[257] = {
	0x00000000, 0x0028be53, 0x00517c55, 0x007a39b4, 0x00a2f61e, 0x00cbb143,
	0x00f46ad1, 0x011d2276, 0x0145d7e1, 0x016e8ac2, 0x01973ac8, 0x01bfe7a1,
	0x01e890fd, 0x0211368b, 0x0239d7fc, 0x026274fe, 0x028b0d43, 0x02b3a07a,
	0x02dc2e54, 0x0304b681, 0x032d38b4, 0x0355b49c, 0x037e29eb, 0x03a69855,
	0x03ceff8a, 0x03f75f3d, 0x041fb721, 0x044806ea, 0x04704e4b, 0x04988cf8,
	0x04c0c2a5, 0x04e8ef07, 0x051111d4, 0x05392ac1, 0x05613984, 0x05893dd4,
	0x05b13767, 0x05d925f6, 0x06010937, 0x0628e0e5, 0x0650acb7, 0x06786c67,
	0x06a01faf, 0x06c7c649, 0x06ef5ff2, 0x0716ec63, 0x073e6b5b, 0x0765dc95,
	0x078d3fcf, 0x07b494c6, 0x07dbdb3a, 0x080312ea, 0x082a3b95, 0x085154fc,
	0x08785edf, 0x089f5902, 0x08c64325, 0x08ed1d0d, 0x0913e67c, 0x093a9f37,
	0x09614704, 0x0987dda7, 0x09ae62e7, 0x09d4d68b, 0x09fb385b, 0x0a218820,
	0x0a47c5a2, 0x0a6df0ac, 0x0a940907, 0x0aba0e80, 0x0ae000e2, 0x0b05dffa,
	0x0b2bab95, 0x0b516382, 0x0b770790, 0x0b9c978d, 0x0bc2134c, 0x0be77a9b,
	0x0c0ccd4f, 0x0c320b38, 0x0c57342b, 0x0c7c47fb, 0x0ca1467d, 0x0cc62f87,
	0x0ceb02ef, 0x0d0fc08d, 0x0d346837, 0x0d58f9c7, 0x0d7d7515, 0x0da1d9fc,
	0x0dc62856, 0x0dea6000, 0x0e0e80d4, 0x0e328ab1, 0x0e567d73, 0x0e7a58fa,
	0x0e9e1d24, 0x0ec1c9d1, 0x0ee55ee3, 0x0f08dc39, 0x0f2c41b7, 0x0f4f8f3f,
	0x0f72c4b4, 0x0f95e1fb, 0x0fb8e6f9, 0x0fdbd394, 0x0ffea7b1, 0x10216337,
	0x1044060f, 0x10669021, 0x10890156, 0x10ab5998, 0x10cd98d1, 0x10efbeed,
	0x1111cbd6, 0x1133bf7a, 0x115599c7, 0x11775aa8, 0x1199020e, 0x11ba8fe7,
	0x11dc0423, 0x11fd5eb3, 0x121e9f86, 0x123fc690, 0x1260d3c2, 0x1281c70f,
	0x12a2a06a, 0x12c35fc8, 0x12e4051e, 0x13049060, 0x13250184, 0x13455882,
	0x1365954f, 0x1385b7e4, 0x13a5c038, 0x13c5ae45, 0x13e58204, 0x14053b6e,
	0x1424da7e, 0x14445f2e, 0x1463c97a, 0x1483195f, 0x14a24ed8, 0x14c169e2,
	0x14e06a7b, 0x14ff50a0, 0x151e1c51, 0x153ccd8c, 0x155b6450, 0x1579e09e,
	0x15984275, 0x15b689d7, 0x15d4b6c5, 0x15f2c93f, 0x1610c149, 0x162e9ee6,
	0x164c6217, 0x166a0ae0, 0x16879946, 0x16a50d4c, 0x16c266f7, 0x16dfa64c,
	0x16fccb50, 0x1719d60a, 0x1736c67f, 0x17539cb6, 0x177058b6, 0x178cfa85,
	0x17a9822d, 0x17c5efb4, 0x17e24323, 0x17fe7c82, 0x181a9bdb, 0x1836a137,
	0x18528c9f, 0x186e5e1d, 0x188a15bc, 0x18a5b386, 0x18c13785, 0x18dca1c6,
	0x18f7f252, 0x19132937, 0x192e4680, 0x19494a38, 0x1964346e, 0x197f052c,
	0x1999bc81, 0x19b45a79, 0x19cedf22, 0x19e94a8a, 0x1a039cbe, 0x1a1dd5cd,
	0x1a37f5c5, 0x1a51fcb4, 0x1a6beaaa, 0x1a85bfb5, 0x1a9f7be5, 0x1ab91f49,
	0x1ad2a9f0, 0x1aec1beb, 0x1b057548, 0x1b1eb61a, 0x1b37de6f, 0x1b50ee58,
	0x1b69e5e6, 0x1b82c529, 0x1b9b8c33, 0x1bb43b15, 0x1bccd1e0, 0x1be550a5,
	0x1bfdb776, 0x1c160664, 0x1c2e3d81, 0x1c465ce0, 0x1c5e6492, 0x1c7654a9,
	0x1c8e2d38, 0x1ca5ee52, 0x1cbd9807, 0x1cd52a6c, 0x1ceca593, 0x1d04098f,
	0x1d1b5672, 0x1d328c4f, 0x1d49ab3b, 0x1d60b347, 0x1d77a487, 0x1d8e7f0f,
	0x1da542f1, 0x1dbbf042, 0x1dd28714, 0x1de9077c, 0x1dff718c, 0x1e15c55a,
	0x1e2c02f8, 0x1e422a7a, 0x1e583bf4, 0x1e6e377b, 0x1e841d21, 0x1e99ecfc,
	0x1eafa71f, 0x1ec54b9e, 0x1edada8d, 0x1ef05401, 0x1f05b80e, 0x1f1b06c8,
	0x1f304043, 0x1f456493, 0x1f5a73cd, 0x1f6f6e05, 0x1f84534f, 0x1f9923c0,
	0x1faddf6b, 0x1fc28667, 0x1fd718c6, 0x1feb969d, 0x20000000,};
/* clang-format on */

/* num / den in Q16 rounded to nearest, for num <= den, den > 0. */
static uint32_t ratio_q16(uint32_t num, uint32_t den)
{
	uint32_t r = num;
	uint32_t t = 0;
	int i;

	if (num == den) {
		return 0x10000u;
	}
	for (i = 0; i < 16; i++) {
		r <<= 1; /* r < den <= 2^31 */
		t <<= 1;
		if (r >= den) {
			r -= den;
			t |= 1u;
		}
	}
	if (r >= den - r) {
		t++;
	}
	return t;
}

/*
 * Octant reduction, then atan of the ratio min/max by table and linear
 * interpolation; the unfolding into the other octants is exact.
 */
angle16_t angle16_atan2(int32_t y, int32_t x)
{
	uint32_t ax = mag(x);
	uint32_t ay = mag(y);
	bool steep = ay > ax;
	uint32_t t;
	uint32_t idx;
	uint32_t phi;

	if (ax == 0 && ay == 0) {
		return 0;
	}
	t = steep ? ratio_q16(ax, ay) : ratio_q16(ay, ax);
	idx = t >> 8;
	phi = atan_tab[idx];
	if (idx < 256) {
		phi += ((atan_tab[idx + 1] - atan_tab[idx]) * (t & 0xFFu) + 0x80u) >> 8;
	}
	phi = (phi + 0x8000u) >> 16;
	if (steep) {
		phi = ANGLE16_QUARTER_TURN - phi;
	}
	if (x < 0) {
		phi = ANGLE16_HALF_TURN - phi;
	}
	if (y < 0) {
		phi = 0x10000u - phi;
	}
	return (angle16_t)phi;
}

int32_t angle16_diff(angle16_t a, angle16_t b)
{
	int32_t d = (int32_t)(uint16_t)(a - b);

	return d <= (int32_t)ANGLE16_HALF_TURN ? d : d - 0x10000;
}

/* 65536 / 2000pi: in Q28 (hi word) and the next 32 fraction bits (lo word). */
#define MRAD_TO_ANGLE16_HI 0xA6E2D468u
#define MRAD_TO_ANGLE16_LO 0xC2D5139Fu
/* 2000pi / 65536 in Q31. */
#define ANGLE16_TO_MRAD_Q31 205887416u

angle16_t angle16_from_mrad(int32_t mrad)
{
	uint32_t m = mag(mrad);
	struct wide w = wide_mul(m, MRAD_TO_ANGLE16_HI);
	bool fits;

	w = wide_add(w, wide_mul(m, MRAD_TO_ANGLE16_LO).hi);
	/* Only the low 16 bits matter: the angle wraps modulo one turn. */
	m = wide_round_shift(w, 28, &fits);
	return (angle16_t)(mrad < 0 ? 0u - m : m);
}

int32_t angle16_to_mrad(angle16_t a)
{
	int32_t s = a <= ANGLE16_HALF_TURN ? (int32_t)a : (int32_t)a - 0x10000;
	bool fits;
	uint32_t m = wide_round_shift(wide_mul(mag(s), ANGLE16_TO_MRAD_Q31), 31, &fits);

	return with_sign(m, s < 0);
}

/* Digit-by-digit square root, Warren, Hacker's Delight 2nd ed., fig. 11-4. */
uint32_t khep_isqrt32(uint32_t v)
{
	uint32_t res = 0;
	uint32_t bit = 1u << 30;

	while (bit > v) {
		bit >>= 2;
	}
	while (bit != 0) {
		if (v >= res + bit) {
			v -= res + bit;
			res = (res >> 1) + bit;
		} else {
			res >>= 1;
		}
		bit >>= 2;
	}
	return res;
}

/* Same method; only shifts, adds and compares on 64 bits (no multiply). */
uint32_t khep_isqrt64(uint64_t v)
{
	uint64_t res = 0;
	uint64_t bit = (uint64_t)1 << 62;

	while (bit > v) {
		bit >>= 2;
	}
	while (bit != 0) {
		if (v >= res + bit) {
			v -= res + bit;
			res = (res >> 1) + bit;
		} else {
			res >>= 1;
		}
		bit >>= 2;
	}
	return (uint32_t)res;
}
