/*
 * ens_num.c — exact decimal to double (see ens_num.h).
 *
 * Value = w * 10^q = w * 5^q * 2^q with w < 10^19 an integer.  With w
 * normalised to wn = w * 2^lz in [2^63, 2^64) and 5^q = T * 2^e2, T the
 * 128-bit truncation of the exact power (so T <= 5^q / 2^e2 < T + 1), the
 * exact product wn * 5^q / 2^e2 lies in [P, P + wn) where P = wn * T is
 * a 192-bit integer.  The double is M * 2^E with M the 53 leading bits of
 * that product rounded to nearest; if every real in [P, P + wn] rounds to
 * the same M, M is correct (the interval is 2^64 wide, a rounding cell
 * 2^138: undecided cases are exact ties, which fall back).  When T is the
 * exact power (0 <= q <= 55) P itself is exact and ties go to even.
 */
#include "ens_num.h"

#include <stddef.h>
#include <string.h>

typedef unsigned __int128 u128;

#define MAX_DIGITS 19        /* 10^19 - 1 < 2^64 */
#define EXP_CLAMP 100000     /* far beyond any table entry */

/* --- a little fixed-size big integer for the table (32-bit limbs, least
 * significant first) --------------------------------------------------- */
#define BIG_LIMBS 20 /* 640 bits: 5^120 has 279, 2^K below needs 408 */

typedef struct { uint32_t d[BIG_LIMBS]; } big;

static void
big_mul_small(big *a, uint32_t m)
{
	uint64_t carry = 0;
	int i;

	for (i = 0; i < BIG_LIMBS; i++) {
		uint64_t x = (uint64_t)a->d[i] * m + carry;
		a->d[i] = (uint32_t)x;
		carry = x >> 32;
	}
}

/* a = floor(a / m) */
static void
big_div_small(big *a, uint32_t m)
{
	uint64_t rem = 0;
	int i;

	for (i = BIG_LIMBS - 1; i >= 0; i--) {
		uint64_t x = (rem << 32) | a->d[i];
		a->d[i] = (uint32_t)(x / m);
		rem = x % m;
	}
}

static int
big_bitlen(const big *a)
{
	int i, b;

	for (i = BIG_LIMBS - 1; i >= 0; i--)
		if (a->d[i]) {
			for (b = 31; !(a->d[i] >> b); b--)
				;
			return 32 * i + b + 1;
		}
	return 0;
}

static int
big_bit(const big *a, int k)
{
	return k >= 0 && k < 32 * BIG_LIMBS ? (a->d[k / 32] >> (k % 32)) & 1 :
	    0;
}

/* The 128 bits of a starting at bit `from` (may be negative: zeros
 * shifted in); *exact is cleared if a nonzero bit lies below `from`. */
static void
big_take128(const big *a, int from, uint64_t *hi, uint64_t *lo, int *exact)
{
	int k;

	*hi = *lo = 0;
	for (k = 0; k < 128; k++)
		if (big_bit(a, from + k)) {
			if (k < 64)
				*lo |= UINT64_C(1) << k;
			else
				*hi |= UINT64_C(1) << (k - 64);
		}
	*exact = 1;
	for (k = 0; k < from; k++)
		if (big_bit(a, k))
			*exact = 0;
}

void
ens_num_tab_init(ens_num_tab *t)
{
	big p, r;
	int q, n, ex, lmax, kbits;

	/* q >= 0: the 128 leading bits of 5^q, e2 = bitlen - 128 */
	memset(&p, 0, sizeof p);
	p.d[0] = 1;
	for (q = 0; q <= ENS_NUM_QMAX; q++) {
		int l = big_bitlen(&p), i = q - ENS_NUM_QMIN;
		big_take128(&p, l - 128, &t->hi[i], &t->lo[i], &ex);
		t->e2[i] = l - 128;
		t->exact[i] = (unsigned char)ex;
		big_mul_small(&p, 5);
	}
	/* q = -n < 0: T = floor(2^(127 + L) / 5^n), L = bitlen(5^n), taken
	 * from R = floor(2^K / 5^n) (repeated exact floor division by 5:
	 * floor(floor(x / a) / b) = floor(x / (a b))), shifted right. */
	memset(&p, 0, sizeof p);
	p.d[0] = 1;
	for (n = 0; n < -ENS_NUM_QMIN; n++)
		big_mul_small(&p, 5);
	lmax = big_bitlen(&p);
	kbits = 127 + lmax + 1;
	memset(&r, 0, sizeof r);
	r.d[kbits / 32] = UINT32_C(1) << (kbits % 32);
	memset(&p, 0, sizeof p);
	p.d[0] = 1;
	for (n = 1; n <= -ENS_NUM_QMIN; n++) {
		int l, i = -n - ENS_NUM_QMIN;
		big_mul_small(&p, 5);
		big_div_small(&r, 5);
		l = big_bitlen(&p);
		big_take128(&r, kbits - 127 - l, &t->hi[i], &t->lo[i], &ex);
		t->e2[i] = -(127 + l);
		t->exact[i] = 0;
	}
}

static int
is_digit(char c)
{
	return c >= '0' && c <= '9';
}

/* Eight ASCII digits at once ("SWAR", as in Lemire's fast_float): in
 * the little-endian 64-bit word of eight bytes, the high bit of a byte of
 * (x + 0x46..) | (x - 0x30..) is set iff the byte is not a digit. */
static uint64_t
load8(const char *p)
{
	uint64_t x;

	memcpy(&x, p, 8);
	return x;
}

/* value of eight digits, the first (lowest address) most significant:
 * pairs, then quads, then the two quads, by multiply-and-shift */
static uint64_t
eight_value(uint64_t x)
{
	x -= UINT64_C(0x3030303030303030);
	x = x * 10 + (x >> 8);
	return ((x & UINT64_C(0x000000FF000000FF)) * UINT64_C(0x000F424000000064) +
	    ((x >> 16) & UINT64_C(0x000000FF000000FF)) *
	    UINT64_C(0x0000271000000001)) >> 32;
}

static const uint64_t pow10_u64[9] = {
	1, 10, 100, 1000, 10000, 100000, 1000000, 10000000, 100000000
};

/* Accumulates the digits at *pp into *w; *n counts them and must stay
 * <= MAX_DIGITS (returns -1 beyond: the caller falls back).  Takes up to
 * eight digits per step: the count k of leading digit bytes of a word is
 * found from the mask of non-digit bytes, and the k digits are shifted to
 * the end of a word padded with '0' characters — one branch per run of
 * digits instead of one per digit. */
static inline __attribute__((always_inline)) int
take_digits(const char **pp, const char *end, uint64_t *w, int *n)
{
	const char *p = *pp;

	while (end - p >= 8) {
		uint64_t x = load8(p), nd;
		int k;
		nd = ((x + UINT64_C(0x4646464646464646)) |
		    (x - UINT64_C(0x3030303030303030))) &
		    UINT64_C(0x8080808080808080);
		k = nd ? __builtin_ctzll(nd) / 8 : 8;
		if (k == 0)
			break;
		if (*n + k > MAX_DIGITS)
			return -1;
		if (k < 8)
			x = (x << (8 * (8 - k))) |
			    (UINT64_C(0x3030303030303030) >> (8 * k));
		*w = *w * pow10_u64[k] + eight_value(x);
		*n += k;
		p += k;
		if (k < 8) {
			*pp = p;
			return 0;
		}
	}
	for (; p < end && is_digit(*p); p++) {
		if (*n == MAX_DIGITS)
			return -1;
		*w = *w * 10 + (uint64_t)(*p - '0');
		++*n;
	}
	*pp = p;
	return 0;
}

const char *
ens_num_parse(const ens_num_tab *t, const char *s, const char *end,
    double *v)
{
	const char *p = s, *q0;
	uint64_t w = 0, wn, m_lo, m_hi, bits;
	int neg = 0, any = 0, nint = 0, nfr = 0, dexp = 0, q, lz, sh, idx, e;
	u128 a, b, mid, top, x;
	uint64_t p0, p1, p2;

	while (p < end && (*p == ' ' || *p == '\t'))
		p++;
	if (p < end && (*p == '-' || *p == '+'))
		neg = *p++ == '-';
	/* leading zeros are not significant digits */
	for (q0 = p; p < end && *p == '0'; p++)
		;
	any = p > q0;
	q0 = p;
	if (take_digits(&p, end, &w, &nint) != 0)
		return NULL;
	any |= p > q0;
	if (p < end && *p == '.') {
		p++;
		if (nint == 0)
			for (; p < end && *p == '0'; p++) {
				dexp--;
				any = 1;
			}
		q0 = p;
		nfr = nint;
		if (take_digits(&p, end, &w, &nfr) != 0)
			return NULL;
		any |= p > q0;
		nfr -= nint;
		dexp -= nfr;
	}
	if (!any)
		return NULL;
	if (p < end && (*p == 'e' || *p == 'E')) {
		int eneg = 0, ev = 0;
		p++;
		if (p < end && (*p == '-' || *p == '+'))
			eneg = *p++ == '-';
		if (p >= end || !is_digit(*p))
			return NULL;
		for (; p < end && is_digit(*p); p++)
			if (ev < EXP_CLAMP)
				ev = ev * 10 + (*p - '0');
		dexp += eneg ? -ev : ev;
	}
	if (w == 0) {
		*v = neg ? -0.0 : 0.0;
		return p;
	}
	q = dexp;
	if (q < ENS_NUM_QMIN || q > ENS_NUM_QMAX)
		return NULL;
	idx = q - ENS_NUM_QMIN;
	lz = __builtin_clzll(w);
	wn = w << lz;
	/* P = wn * (hi:lo) as p2:p1:p0 */
	a = (u128)wn * t->lo[idx];
	b = (u128)wn * t->hi[idx];
	p0 = (uint64_t)a;
	mid = (a >> 64) + (uint64_t)b;
	p1 = (uint64_t)mid;
	top = (b >> 64) + (mid >> 64);
	p2 = (uint64_t)top;
	/* P >= 2^190: the 53-bit mantissa is p2 >> sh, sh = 11 or 10 */
	sh = 10 + (int)(p2 >> 63);
	/* round half up at P: (P + 2^(sh - 1 + 128)) >> (sh + 128) */
	x = (u128)p2 + (UINT64_C(1) << (sh - 1));
	m_lo = (uint64_t)(x >> sh);
	if (t->exact[idx]) {
		/* exact tie (low bits exactly one half): to even */
		if ((p2 & ((UINT64_C(1) << sh) - 1)) == UINT64_C(1) << (sh - 1) &&
		    p1 == 0 && p0 == 0 && (m_lo & 1))
			m_lo--;
	} else {
		/* the upper end P + wn must round the same */
		x = (u128)p0 + wn;
		x = (u128)p1 + (uint64_t)(x >> 64);
		x = (u128)p2 + (uint64_t)(x >> 64) + (UINT64_C(1) << (sh - 1));
		m_hi = (uint64_t)(x >> sh);
		if (m_hi != m_lo)
			return NULL;
	}
	e = sh + 128 + t->e2[idx] + q - lz;
	if (m_lo == (UINT64_C(1) << 53)) {
		m_lo >>= 1;
		e++;
	}
	if (e < -1074 || e > 971)
		return NULL; /* subnormal or overflow: the general parser */
	bits = ((uint64_t)(e + 52 + 1023) << 52) | (m_lo & ((UINT64_C(1) << 52) - 1));
	if (neg)
		bits |= UINT64_C(1) << 63;
	memcpy(v, &bits, sizeof *v);
	return p;
}
