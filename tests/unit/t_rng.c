/*
 * t_rng.c — Philox4x32-10 against the published known-answer vectors of
 * Random123 (kat_vectors), the counter layout, purity (draw i does not
 * depend on the order of computation), and the moments of the uniform and
 * normal draws within Monte Carlo error.
 */
#include <math.h>
#include <stdint.h>

#include "rng.h"
#include "tap.h"

int
main(void)
{
	uint32_t w[4];
	double s = 0, s2 = 0, s4 = 0, u = 0, umin = 1, umax = 0, a, b;
	rng_stream r;
	int i, n = 1000000;

	/* KAT: counter 0, key 0 */
	rng_block(0, 0, 0, w);
	OK(w[0] == 0x6627e8d5 && w[1] == 0xe169c58d && w[2] == 0xbc57ac4c &&
	    w[3] == 0x9b00dbd8, "philox4x32-10 KAT, zero counter and key");
	/* KAT: all ones */
	rng_block(UINT64_MAX, UINT64_MAX, UINT64_MAX, w);
	OK(w[0] == 0x408f276d && w[1] == 0x41c83b0e && w[2] == 0xa20bc7c6 &&
	    w[3] == 0x6d5451fd, "philox4x32-10 KAT, all-ones counter and key");
	/* KAT: digits of pi; counter words (c0,c1,c2,c3) = (block lo, block
	 * hi, stream lo, stream hi), key (k0,k1) = (seed lo, seed hi) */
	rng_block(0x299f31d0a4093822ull, 0x0370734413198a2eull,
	    0x85a308d3243f6a88ull, w);
	OK(w[0] == 0xd16cfe09 && w[1] == 0x94fdcceb && w[2] == 0x5001e420 &&
	    w[3] == 0x24126ea1, "philox4x32-10 KAT, pi digits (counter layout)");

	a = rng_normal_at(42, 7, 12345);
	rng_stream_init(&r, 42, 7);
	for (i = 0; i < 12345; i++)
		rng_normal(&r);
	b = rng_normal(&r);
	OK(a == b, "draw 12345 of stream 7 is the same computed alone or in "
	    "sequence");
	OK(rng_normal_at(42, 7, 0) != rng_normal_at(42, 8, 0) &&
	    rng_normal_at(42, 7, 0) != rng_normal_at(43, 7, 0),
	    "streams and seeds give different numbers");

	rng_stream_init(&r, 1, 0);
	for (i = 0; i < n; i++) {
		double x = rng_uniform(&r);
		u += x;
		if (x < umin)
			umin = x;
		if (x > umax)
			umax = x;
	}
	u /= n;
	OK(umin > 0 && umax < 1, "uniforms in the open interval (0, 1)");
	/* sd of the mean of n uniforms: 1/sqrt(12 n) = 2.9e-4; 5 sd */
	NEAR(u, 0.5, 5 * sqrt(1.0 / (12.0 * n)), "uniform mean 1/2 (5 sd)");
	rng_stream_init(&r, 2, 0);
	for (i = 0; i < n; i++) {
		double x = rng_normal(&r);
		s += x;
		s2 += x * x;
		s4 += x * x * x * x;
	}
	s /= n;
	s2 /= n;
	s4 /= n;
	NEAR(s, 0, 5 / sqrt((double)n), "normal mean 0 (5 sd)");
	NEAR(s2, 1, 5 * sqrt(2.0 / n), "normal variance 1 (5 sd)");
	NEAR(s4, 3, 5 * sqrt(96.0 / n), "normal 4th moment 3 (5 sd)");
	{
		/* rng_normal_fill: a run of rng_normal_at, bit for bit, from
		 * even and odd starts, of even and odd lengths */
		double buf[37];
		size_t i0, len, k, bad = 0;
		for (i0 = 0; i0 < 6; i0++)
			for (len = 0; len <= 37; len += 7) {
				uint64_t c0 = i0 + ((uint64_t)1 << 48);
				rng_normal_fill(11, 3, c0, len, buf);
				for (k = 0; k < len; k++)
					bad += buf[k] != rng_normal_at(11, 3, c0 + k);
			}
		OK(bad == 0, "rng_normal_fill = rng_normal_at at every start and "
		    "length (%zu differ)", bad);
	}
	{
		/* ... and on long runs (its Philox blocks computed 8 at a time)
		 * across a carry of the block counter into its high word */
		static double buf[1000];
		size_t k, bad = 0, len;
		uint64_t starts[3] = { 0, 12345, ((uint64_t)1 << 33) - 301 };
		for (i = 0; i < 3; i++)
			for (len = 990; len <= 1000; len += 5) {
				rng_normal_fill(5, 9, starts[i], len, buf);
				for (k = 0; k < len; k++)
					bad += buf[k] != rng_normal_at(5, 9,
					    starts[i] + k);
			}
		OK(bad == 0, "rng_normal_fill = rng_normal_at on runs of 990 to "
		    "1000 from 0, 12345 and 2^33 - 301 (%zu differ)", bad);
	}
	return tap_done();
}
