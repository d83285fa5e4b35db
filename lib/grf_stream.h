/*
 * grf_stream.h — exact Gaussian-random-field draws on a road grid, x-slice
 * by x-slice, in memory bounded by a few slices whatever the road length:
 * the `stream` method of grf-sample.
 *
 * Applies to kernels that are Markov along x (grf_stream_supported):
 *   ou        in 1-D and 2-D: sigma2 kx(dx) ky(dy) with exponential
 *             factors, so along x the slice f(x, .) is an exact vector
 *             AR(1): with a = exp(-dx/ell_x) and Ky the cross-track
 *             covariance, f_i = a f_{i-1} + sqrt(1 - a^2) sigma Ly w_i,
 *             Ly = chol(Ky).  Ky is itself exponential, so Ly is applied
 *             by its AR(1) recursion in y (L^-1 is bidiagonal): O(1) per
 *             node, and the field equals sigma (Lx (x) Ly) w, the dense
 *             Cholesky draw with the same white noise, up to rounding.
 *   matern12, matern32, matern52 in 1-D: the state-space forms of
 *             Hartikainen & Sarkka (2010), "Kalman filtering and smoothing
 *             solutions to temporal Gaussian process regression models",
 *             and Sarkka & Solin (2019), "Applied stochastic differential
 *             equations", ch. 12: (D + lambda)^m f = white noise, m = nu +
 *             1/2, lambda = sqrt(2 nu)/ell, state s = (f, f'/lambda, ..).
 *             Transition A(dx) = expm(F dx) in closed form (F + lambda I
 *             is nilpotent), process noise Q(dx) = int_0^dx h h^T from the
 *             impulse response h (incomplete-gamma sums, no cancellation),
 *             stationary covariance Pinf = Q(inf).
 * 2-D Euclidean Matern and se are not Markov along x: not supported.
 *
 * White noise (binding for common random numbers with the other
 * grf-sample methods): grid node (ix, iy) of realization `index` uses
 * rng_normal_at(seed, index, ix*ny + iy) as the innovation of its field
 * value; everything else uses counters at or above GRF_STREAM_CTR_EXTRA
 * (2^48), in the regions below.  Unconditional slice ix depends only on
 * the noise of slices 0..ix, so a grid is bitwise the first part of any
 * longer road with the same x0, dx, y0, dy, ny.
 *
 * Conditioning (nd > 0): exact posterior draws by the kriging correction
 * (R&W eq. 2.23-2.24 applied to a prior draw; Journel & Huijbregts 1978,
 * "conditioning by kriging"):  f | z = f + K_SD (K_DD + nugget I)^-1
 * (z - f_D - eps), eps ~ N(0, nugget I), where f_D is the same prior draw
 * at the data points.  The prior draw at the data is made jointly with
 * the grid without changing the grid values: data x-positions are extra
 * x-steps, drawn as exact Markov bridges between the grid states on
 * either side (forward, or backward from slice 0, outside the grid);
 * data y-positions are extra cross-track nodes with their own
 * independent x-processes, each an exact bridge in y between its grid
 * (or data) neighbours.  So f is prior-exact at grid and data jointly.
 * Cost: _new factors K_DD + nugget I once (O(nd^3), nd^2 doubles); each
 * draw runs the recursion twice over the x-range of the data (once to
 * get f_D, once to stream), solves with the factor (O(nd^2)), and adds
 * the correction slice by slice: for ou exactly by a two-sided
 * exponential recursion over the data x-steps (O(ny) per slice plus
 * O(nd ny) per draw); for matern32/52 (1-D) by the sum over the data
 * within the lag where the kernel falls below GRF_STREAM_NEGLIGIBLE.
 * Memory: O(nd^2 + nd ny) for the plan, O(nd ny + ny) per draw — none
 * of it grows with nx.
 * Streaming starts after the data pass, i.e. the first slice comes out
 * after the work of the data x-range.
 * Conditional prefix property: a grid is the first part of a longer one
 * (bitwise) when no data x lies beyond the shorter grid's last slice.
 */
#ifndef RQ_GRF_STREAM_H
#define RQ_GRF_STREAM_H

#include <stddef.h>
#include <stdint.h>

#include "err.h"
#include "grf_kernel.h"

/* Largest state dimension along x (matern52). */
#define GRF_STREAM_MAXM 3

/* Counter regions of rng_normal_at(seed, index, .) beyond the grid's
 * nx*ny innovations (each region holds 2^46 counters):
 *   EXTRA + (ix*ny + iy)*(m-1) + c   state components c = 1..m-1 of the
 *                                    grid step (matern32/52)
 *   XSTEP + k*ny*m + iy*m + c        bridge of distinct data x-step k
 *   YNODE + k*nyd + j                cross-track data node j at x-step k
 *   NOISE + i                        nugget noise eps_i of datum i
 *                                    (caller's order) */
#define GRF_STREAM_CTR_EXTRA ((uint64_t)1 << 48)
#define GRF_STREAM_CTR_REGION ((uint64_t)1 << 46)
#define GRF_STREAM_CTR_XSTEP (GRF_STREAM_CTR_EXTRA + GRF_STREAM_CTR_REGION)
#define GRF_STREAM_CTR_YNODE (GRF_STREAM_CTR_EXTRA + 2 * GRF_STREAM_CTR_REGION)
#define GRF_STREAM_CTR_NOISE (GRF_STREAM_CTR_EXTRA + 3 * GRF_STREAM_CTR_REGION)

/* Kernel terms (relative to sigma2) below this are skipped in the
 * kriging correction: below half an ulp of the values they add to. */
#define GRF_STREAM_NEGLIGIBLE 1e-17

/* 1 if k can be streamed along x (ou in 1-D or 2-D; matern12/32/52 in
 * 1-D), else 0. */
int grf_stream_supported(const grf_kernel *k);

/* The unit-variance state-space form of a supported 1-D kernel along x
 * (ou uses its x factor, as matern12): returns the state dimension m
 * (1..GRF_STREAM_MAXM) and fills, each m x m column-major (any may be
 * NULL): A = expm(F tau), Q = Pinf - A Pinf A^T (computed without that
 * cancellation), Pinf, and F (per metre), for lag tau >= 0 in metres.
 * State: s = (f, f'/lambda, f''/lambda^2) / sigma.  Returns 0 if k is not
 * supported.  sigma2 (A(tau) Pinf)[0,0] = k(tau). */
int grf_stream_ss(const grf_kernel *k, double tau, double *A, double *Q,
    double *Pinf, double *F);

typedef struct grf_stream grf_stream;

/* A plan for draws on the grid x = x0 + ix dx (ix < nx), y = y0 + iy dy
 * (iy < ny; ny = 1 for a profile, where y0 is its y for a 2-D kernel
 * and dy is ignored), of the zero-mean field with kernel k (copied),
 * conditioned on nd measured points: coordinates xd (k->dim per point,
 * row-major), residual values zd (measurement minus mean function) and
 * measurement noise variance nugget >= 0 (nd = 0: unconditional; xd, zd
 * may be NULL).  Data are copied.  A 1-D kernel needs ny = 1.
 * RQ_EARG for an unsupported kernel or bad grid/data, RQ_ECOMPUTE when
 * K_DD + nugget I is not positive definite (e.g. repeated points with
 * nugget 0), RQ_ENOMEM.  Free with grf_stream_free. */
int grf_stream_new(grf_stream **out, const grf_kernel *k, double x0,
    double dx, long nx, double y0, double dy, long ny, const double *xd,
    const double *zd, long nd, double nugget, rq_err *e);
void grf_stream_free(grf_stream *s);

/* Bytes a plan for (k, ny, nd) holds, an upper bound for any data
 * layout, and with per_draw != NULL the bytes of work space each
 * concurrent grf_stream_draw call allocates.  Neither depends on nx. */
size_t grf_stream_mem(const grf_kernel *k, long ny, long nd,
    size_t *per_draw);

/* The callback receives slice ix (0, 1, .., nx-1 in order) as z[0..ny-1]
 * (valid during the call only).  Return 0 to go on; any other value
 * stops the draw, which returns it (use a negative RQ_E* code). */
typedef int (*grf_stream_slice_fn)(void *ctx, long ix, const double *z);

/* Realization `index` of the posterior (prior when nd = 0) under seed,
 * streamed to slice().  The plan is read only: several threads may draw
 * from one plan at once (each call allocates its own work space,
 * grf_stream_mem's per_draw bytes).  Cost: O(nx ny) plus the data terms
 * of the header comment.  Returns RQ_OK, RQ_ENOMEM, or the callback's
 * value. */
int grf_stream_draw(const grf_stream *s, uint64_t seed, uint64_t index,
    grf_stream_slice_fn slice, void *ctx, rq_err *e);

/* The posterior mean (the kriging map K_SD (K_DD + nugget I)^-1 zd;
 * zero when nd = 0), streamed the same way. */
int grf_stream_mean(const grf_stream *s, grf_stream_slice_fn slice,
    void *ctx, rq_err *e);

#endif
