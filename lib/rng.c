/*
 * rng.c — Philox4x32-10 draws as pure functions of (seed, stream, index).
 * Counter words: c0, c1 = block number (low, high), c2, c3 = stream (low,
 * high); key words k0, k1 = seed (low, high).
 */
#include "rng.h"

#include <math.h>
#include <Random123/philox.h>

#define TWO_PI 6.283185307179586476925286766559
#define TWO_M53 (1.0 / 9007199254740992.0) /* 2^-53 */

void
rng_block(uint64_t seed, uint64_t stream, uint64_t block, uint32_t out[4])
{
	philox4x32_ctr_t c = { { (uint32_t)block, (uint32_t)(block >> 32),
		(uint32_t)stream, (uint32_t)(stream >> 32) } };
	philox4x32_key_t k = { { (uint32_t)seed, (uint32_t)(seed >> 32) } };
	philox4x32_ctr_t r = philox4x32(c, k);

	out[0] = r.v[0];
	out[1] = r.v[1];
	out[2] = r.v[2];
	out[3] = r.v[3];
}

/* 53 bits of two words, mapped to (0, 1): (m + 0.5) 2^-53. */
static double
to_open01(uint32_t hi, uint32_t lo)
{
	uint64_t m = (((uint64_t)hi << 32) | lo) >> 11;

	/* m < 2^53: the signed conversion is exact and one instruction */
	return ((double)(int64_t)m + 0.5) * TWO_M53;
}

double
rng_uniform_at(uint64_t seed, uint64_t stream, uint64_t i)
{
	uint32_t w[4];
	int h = (int)(i & 1) * 2;

	rng_block(seed, stream, i >> 1, w);
	return to_open01(w[h], w[h + 1]);
}

double
rng_normal_at(uint64_t seed, uint64_t stream, uint64_t i)
{
	uint32_t w[4];
	double u1, u2, r;

	rng_block(seed, stream, i >> 1, w);
	u1 = to_open01(w[0], w[1]);
	u2 = to_open01(w[2], w[3]);
	r = sqrt(-2.0 * log(u1));
	return (i & 1) ? r * sin(TWO_PI * u2) : r * cos(TWO_PI * u2);
}

/* Philox4x32-10 (Random123's philox4x32_R(10, ...): ten rounds, the key
 * bumped between them) of blocks block0 .. block0 + RNG_LANES - 1 at
 * once, lane by lane (structure of arrays, so that the compiler can
 * vectorise the 32 x 32 -> 64-bit products): w[j][l] is word j of block
 * block0 + l, the words of rng_block bit for bit (integer arithmetic). */
#define RNG_LANES 8
#define PHILOX_M0 0xD2511F53u
#define PHILOX_M1 0xCD9E8D57u
#define PHILOX_W0 0x9E3779B9u
#define PHILOX_W1 0xBB67AE85u

static void
philox_lanes(uint64_t seed, uint64_t stream, uint64_t block0,
    uint32_t w[4][RNG_LANES])
{
	uint32_t k0 = (uint32_t)seed, k1 = (uint32_t)(seed >> 32);
	int l, r;

	for (l = 0; l < RNG_LANES; l++) {
		uint64_t b = block0 + (uint64_t)l;
		w[0][l] = (uint32_t)b;
		w[1][l] = (uint32_t)(b >> 32);
		w[2][l] = (uint32_t)stream;
		w[3][l] = (uint32_t)(stream >> 32);
	}
	for (r = 0; r < 10; r++) {
		for (l = 0; l < RNG_LANES; l++) {
			uint64_t p0 = (uint64_t)PHILOX_M0 * w[0][l];
			uint64_t p1 = (uint64_t)PHILOX_M1 * w[2][l];
			uint32_t c1 = w[1][l], c3 = w[3][l];
			w[0][l] = (uint32_t)(p1 >> 32) ^ c1 ^ k0;
			w[1][l] = (uint32_t)p1;
			w[2][l] = (uint32_t)(p0 >> 32) ^ c3 ^ k1;
			w[3][l] = (uint32_t)p0;
		}
		k0 += PHILOX_W0;
		k1 += PHILOX_W1;
	}
}

void
rng_normal_fill(uint64_t seed, uint64_t stream, uint64_t i0, size_t n,
    double *out)
{
	size_t k = 0;

	if (n && (i0 & 1)) {           /* odd start: the second of a pair */
		out[k++] = rng_normal_at(seed, stream, i0);
	}
	while (k + 1 < n) {
		uint32_t w[4][RNG_LANES];
		size_t pairs = (n - k) / 2, nb = pairs < RNG_LANES ? pairs :
		    RNG_LANES, l;

		philox_lanes(seed, stream, (i0 + k) >> 1, w);
		for (l = 0; l < nb; l++, k += 2) {
			double u1 = to_open01(w[0][l], w[1][l]);
			double u2 = to_open01(w[2][l], w[3][l]);
			double r = sqrt(-2.0 * log(u1));
			out[k] = r * cos(TWO_PI * u2);
			out[k + 1] = r * sin(TWO_PI * u2);
		}
	}
	if (k < n)
		out[k] = rng_normal_at(seed, stream, i0 + k);
}

void
rng_stream_init(rng_stream *r, uint64_t seed, uint64_t stream)
{
	r->seed = seed;
	r->stream = stream;
	r->next = 0;
}

double
rng_uniform(rng_stream *r)
{
	return rng_uniform_at(r->seed, r->stream, r->next++);
}

double
rng_normal(rng_stream *r)
{
	return rng_normal_at(r->seed, r->stream, r->next++);
}
