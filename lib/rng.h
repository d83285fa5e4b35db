/*
 * rng.h — counter-based random numbers (Philox4x32-10, Salmon et al.,
 * "Parallel random numbers: as easy as 1, 2, 3", SC'11; the Random123
 * implementation, Debian librandom123-dev).
 *
 * A draw is a pure function of (seed, stream, index): the key is the
 * 64-bit master seed, the counter holds the 64-bit stream (e.g. the
 * realization index, or a purpose tag) and the 64-bit position of the
 * draw.  So draw i of stream s is the same number whoever computes it,
 * in whatever order, on however many processes — the determinism roaduq
 * promises.  No state is global; an rng_stream is a small value.
 */
#ifndef RQ_RNG_H
#define RQ_RNG_H

#include <stddef.h>
#include <stdint.h>

/* The four 32-bit words of Philox4x32-10 block `block` of (seed, stream). */
void rng_block(uint64_t seed, uint64_t stream, uint64_t block, uint32_t out[4]);

/* Uniform on the open interval (0, 1) with 53 random bits: draw i of
 * (seed, stream) (uses words 2(i%2), 2(i%2)+1 of block i/2). */
double rng_uniform_at(uint64_t seed, uint64_t stream, uint64_t i);

/* Standard normal: draw i of (seed, stream), by Box-Muller on the two
 * uniforms of block i/2 (the pair of normals 2k, 2k+1 shares block k). */
double rng_normal_at(uint64_t seed, uint64_t stream, uint64_t i);

/* out[k] = rng_normal_at(seed, stream, i0 + k) for k < n, bit for bit,
 * at about half the cost (each Philox block and Box-Muller pair is
 * computed once for both of its normals). */
void rng_normal_fill(uint64_t seed, uint64_t stream, uint64_t i0, size_t n,
    double *out);

/* Sequential convenience over the same numbers. */
typedef struct rng_stream {
	uint64_t seed, stream, next;
} rng_stream;

void rng_stream_init(rng_stream *r, uint64_t seed, uint64_t stream);
double rng_uniform(rng_stream *r);
double rng_normal(rng_stream *r);

/* Purpose tags for streams that are not realizations (high bit set, so
 * they never collide with a realization index). */
#define RNG_STREAM_TAG(n) (((uint64_t)1 << 63) | (uint64_t)(n))

#endif
