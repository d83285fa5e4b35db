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

	return ((double)m + 0.5) * TWO_M53;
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

void
rng_normal_fill(uint64_t seed, uint64_t stream, uint64_t i0, size_t n,
    double *out)
{
	size_t k = 0;

	if (n && (i0 & 1)) {           /* odd start: the second of a pair */
		out[k++] = rng_normal_at(seed, stream, i0);
	}
	for (; k + 1 < n; k += 2) {
		uint32_t w[4];
		double u1, u2, r;

		rng_block(seed, stream, (i0 + k) >> 1, w);
		u1 = to_open01(w[0], w[1]);
		u2 = to_open01(w[2], w[3]);
		r = sqrt(-2.0 * log(u1));
		out[k] = r * cos(TWO_PI * u2);
		out[k + 1] = r * sin(TWO_PI * u2);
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
