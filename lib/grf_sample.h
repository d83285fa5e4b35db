/*
 * grf_sample.h — realizations, posterior mean and pointwise standard
 * deviation of a grf-model's Gaussian random field on a regular grid,
 * conditioned on the model's data (Rasmussen & Williams, "Gaussian
 * Processes for Machine Learning", 2006, eq. 2.23-2.24).
 *
 * Model (grf_lik.h): y = m(x) + f(x) + eps, f ~ GP(0, k), eps ~ N(0,
 * nugget); the mean coefficients beta of the model are taken as known.
 * The road surface is z = m + f (the latent field, not the noisy y);
 * with_noise adds eps for those who want y.
 *
 * Grid: node (ix, iy) at x = x0 + ix dx, y = y0 + iy dy, in x-major order
 * node = ix ny + iy, so that x-slices come out in rgrd order.  A 1-D
 * (profile) model is a field of x alone: its nodes are ix < nx and every
 * lateral node of a slice carries the same value.
 *
 * Methods (all exact):
 *   dense   Cholesky of the posterior covariance on the grid: O(N^3),
 *           memory N^2 doubles; the reference, and the method for the
 *           nonstationary nn kernels.
 *   fft     circulant embedding of the stationary kernel on a padded
 *           grid (Dietrich & Newsam, SIAM J. Sci. Comput. 18, 1997; Wood
 *           & Chan, J. Comput. Graph. Stat. 3, 1994): z = C^1/2 w, C^1/2
 *           applied by FFT (the symmetric square root, so that the white
 *           noise w lives on the grid nodes).  Conditioning by kriging
 *           the residual (Matheron's rule; Hoffman & Ribak, ApJ 380,
 *           1991): f = f_u + K_GD (K_DD + nugget I)^-1 (y - m_D - f_u,D -
 *           eps), with f_u drawn jointly at the grid and the data, which
 *           must lie on the grid lattice or on it refined by factors rx,
 *           ry <= GRF_REFINE_MAX (x0 + i dx/rx, y0 + j dy/ry; the
 *           smallest that fit are used, and the grid is every rx-th,
 *           ry-th node of that computational lattice: still one exact
 *           draw of the stationary field); K_GD times a vector is an FFT
 *           convolution with the same embedding, so a realization costs
 *           four FFTs of the padded lattice plus O(n^2).  A separable kernel
 *           (se, ou) on up to 512 lateral nodes is embedded along x only
 *           and its cross-track factor applied exactly by the symmetric
 *           square root of Ky (K = Kx (x) Ky, so C^1/2 = Cx^1/2 (x)
 *           Ky^1/2): half the noise and transform of a 2-D embedding.
 *           An axis of n nodes is embedded in n + L nodes instead of
 *           2 (n - 1) when the kernel's reach L (below 1e-16 sigma2
 *           beyond it) makes that shorter: a long road costs half.
 *           A kernel that is not separable (matern12/32/52, matern; se
 *           beyond 512 lateral nodes) is embedded along x alone too,
 *           and each x frequency k (independent of the others) gets a
 *           cross-track circle of its own for its covariance along y,
 *           t_k(j) = sum_i c(i, j) cos(2 pi k i / mx): cny + R_k nodes
 *           where t_k falls below 1e-16 t_0(0) within R_k lags, else
 *           the classic 2 (cny - 1) grown until non-negative definite
 *           (Dietrich & Newsam per frequency).  The field's covariance
 *           on the lattice is the kernel's to that tolerance; most
 *           frequencies of a long road need far less than the 2-D
 *           embedding's one circle for all (the mile at 2 x 5 cm:
 *           a mean of 119-124 for 81 nodes instead of 160-360).
 *           Data anywhere else (off the lattice, scattered, outside the
 *           region): the prior draw at a datum is the circulant draw's
 *           own trigonometric interpolant there, evaluated from its
 *           spectrum (per distinct data row, the row's spectrum along x,
 *           then O(mx) per datum), so the grid values stay the on-lattice
 *           draw's.  Its covariance is the kernel's at lattice lags and
 *           elsewhere differs by at most 3 T(W) + 4 S, T the kernel's
 *           spectral mass beyond W = (1/2 - 1/m)/h (closed form for se
 *           and the Matern family, per axis), S the kernel's sum beyond
 *           the circle's wrap-around; an interpolated axis is refined by
 *           the smallest factor (<= GRF_OFF_REFINE_MAX) that brings the
 *           bound to GRF_COND_TOL sigma2 (the grid every r-th node, as
 *           above) and its circle is at least twice the kernel's reach.
 *           A separable kernel carries the data's lateral positions as
 *           extra rows of its cross-track factor instead (B = K_qy Ky^-1/2
 *           on fresh noise for the rest, (K_qq - B B^T)^1/2): exact in y.
 *           A kernel Markov along x (ou; matern12 on a profile) is not
 *           interpolated along x: the draw at a datum is its exact bridge
 *           from the two lattice nodes around it on its row, plus a
 *           residual independent between cells (setup_bridge).
 *           The kriging correction K_GD b (and the mean K_GD alpha) is
 *           then summed directly over each datum's reach (where the
 *           kernel exceeds a tolerance set so that the mean's truncation
 *           is below GRF_COND_TOL / 10 sigma).  Both bounds go into the
 *           frame's conditioning_error_bound.  Where no refinement meets
 *           the goal (2-D matern12/32; ou's y across more than 512
 *           lateral nodes), fft refuses naming the bound and
 *           auto takes stream or dense.  On-lattice data take the
 *           lattice route above, unchanged.
 *   stream  kernels Markov along x (ou in 1-D and 2-D, matern12/32/52 on
 *           profiles): slice by slice by their state-space recursions,
 *           conditioned by kriging (lib/grf_stream.h); memory a few
 *           slices whatever the road length, output as it is made.
 *
 * Common random numbers: the white noise at grid node `node` of
 * realization `index` is rng_normal_at(seed, index, node) for every
 * method; other noise (padding of the embedding, the data's fresh
 * measurement noise, with_noise, the nodes of a refined lattice between
 * the grid's) comes from the counters at and above GRF_NOISE_EXTRA:
 * padded node p (outside the grid's box on the lattice) GRF_NOISE_PAD +
 * p, datum i GRF_NOISE_DATA + i, with_noise at grid node `node`
 * GRF_NOISE_NUGGET + node, and node (a, b) of the grid's box on a
 * refined lattice (a <= (nx - 1) rx, b <= (ny - 1) ry; grid node (ix,
 * iy) is (ix rx, iy ry)) that is not a grid node GRF_NOISE_REFINE + a
 * ((ny - 1) ry + 1) + b, and the extra cross-track row j of data off
 * the lattice at x-node ix GRF_NOISE_ROWS + j mx + ix; the padding of
 * x frequency kx's cross-track circle (non-separable fft), drawn in the
 * frequency domain with the law of the x transform of white noise,
 * GRF_NOISE_SPEC + 2 (kx P + p) (real part) and + 1 (imaginary), p <
 * the circle's length - cny, P the longest such; the x bridge's
 * residual at datum i off the lattice (a kernel Markov along x: ou, a
 * profile's matern12) GRF_NOISE_BRIDGE + i; the kriging residual at
 * datum i (grf_lk.h: a 2-D Euclidean Matern off the lattice)
 * GRF_NOISE_LK + i.  So an SE and an OU ensemble of one seed share
 * their noise run by run, and a realization depends only on (seed,
 * index).
 */
#ifndef RQ_GRF_SAMPLE_H
#define RQ_GRF_SAMPLE_H

#include <stddef.h>
#include <stdint.h>

#include "err.h"
#include "grf_model.h"
#include "kv.h"

/* Counter layout of a realization's normals (stream = index). */
#define GRF_NOISE_EXTRA ((uint64_t)1 << 48)          /* first extra one */
#define GRF_NOISE_PAD GRF_NOISE_EXTRA                /* + padded node */
#define GRF_NOISE_DATA ((uint64_t)2 << 48)           /* + data point */
#define GRF_NOISE_NUGGET ((uint64_t)3 << 48)         /* + grid node */
#define GRF_NOISE_REFINE ((uint64_t)4 << 48)         /* + refined node */
#define GRF_NOISE_ROWS ((uint64_t)5 << 48)           /* + row mx + ix */
#define GRF_NOISE_SPEC ((uint64_t)6 << 48)           /* + 2 (kx P + p) */
#define GRF_NOISE_BRIDGE ((uint64_t)7 << 48)         /* + data point */
#define GRF_NOISE_LK ((uint64_t)8 << 48)             /* + data point */

/* fft with data off the lattice: the bound on the error of the draw's
 * prior covariance at the data (|cov - k| / sigma2) and of the mean
 * (/ sigma) that the plan must meet, and the largest refinement of an
 * axis it may use to meet it. */
#define GRF_COND_TOL 1e-10
#define GRF_OFF_REFINE_MAX 1024

/* fft: the largest refinement of the grid lattice along an axis that
 * brings the data onto the computational lattice (a refined lattice of
 * r^2 times the nodes in 2-D is still cheaper than the dense method). */
#define GRF_REFINE_MAX 16

/* Largest grid (field nodes) the dense method takes: its covariance is
 * N^2 doubles (288 MB here) and its factorisation N^3/3 flops. */
#define GRF_DENSE_MAX_NODES 6000

typedef enum grf_method {
	GRF_METHOD_AUTO,
	GRF_METHOD_DENSE,
	GRF_METHOD_FFT,
	GRF_METHOD_STREAM,
	GRF_NMETHODS
} grf_method;

/* "auto", "dense", "fft", "stream"; parse returns -1 for an unknown name. */
const char *grf_method_name(grf_method m);
int grf_method_parse(const char *name);

typedef struct grf_grid {
	double x0, y0;   /* first node, m */
	double dx, dy;   /* spacing, m, > 0 */
	size_t nx, ny;   /* nodes, >= 1 */
} grf_grid;

typedef struct grf_sample_opts {
	grf_method method;
	int prior;        /* ignore the model's data */
	int with_noise;   /* draws (and std) of y = z + eps */
	int approx;       /* fft: clip a negative embedding, record it */
	int draws;        /* set up for draws (else mean/std only) */
	int threads;      /* realizations at a time (memory estimate) */
	double max_mem;   /* bytes the set-up may use; 0: no limit */
} grf_sample_opts;

typedef struct grf_sampler grf_sampler;

/* Plans sampling model m (which must outlive the sampler) on grid g:
 * picks the method (auto: stream for kernels Markov along x; else fft
 * for stationary kernels when the data lie on the grid lattice, or on
 * it refined up to GRF_REFINE_MAX times along each axis, or off it
 * within the error goal GRF_COND_TOL, and the embedding is non-negative
 * definite; else dense within GRF_DENSE_MAX_NODES), estimates its memory and refuses
 * (RQ_ENOMEM, with the estimate) what exceeds o->max_mem, factors K_DD
 * once, and builds the method's factor or spectrum.  RQ_EARG for a
 * method that does not apply (with the reason), RQ_ECOMPUTE when a
 * factorisation fails.  Free with grf_sampler_free. */
int grf_sampler_new(grf_sampler **out, const grf_model *m,
    const grf_grid *g, const grf_sample_opts *o, rq_err *e);
void grf_sampler_free(grf_sampler *s);

grf_method grf_sampler_method(const grf_sampler *s);
/* Why the method was chosen (one line of text, owned by s). */
const char *grf_sampler_reason(const grf_sampler *s);
/* The set-up's memory estimate, bytes (what max_mem is checked against:
 * the sampler plus one workspace). */
double grf_sampler_mem(const grf_sampler *s);
/* Adds the plan's provenance to meta: method, method_reason, and for fft
 * the embedding size, the lattice refinement (when not 1), any clipped
 * eigenvalue mass and, with data off the lattice,
 * conditioning_error_bound ("covariance E sigma2, mean F sigma ..."),
 * for dense the jitter. */
int grf_sampler_meta(const grf_sampler *s, kv_list *meta, rq_err *e);

/* Posterior mean of z (prior: m) at every grid node, nx ny doubles in
 * node order (a 1-D model's value repeated across y). */
int grf_sampler_mean(const grf_sampler *s, double *out, rq_err *e);
/* Pointwise posterior standard deviation of z (with_noise: of y), as
 * grf_sampler_mean.  Cost O(N n^2) with n data; fft with data off the
 * lattice O(n^3 + N s^2), s the data within the kernel's reach of a
 * slice (the truncation below GRF_COND_TOL / 10 sigma2). */
int grf_sampler_std(const grf_sampler *s, double *out, rq_err *e);

/* Receives slice ix (ny values) of realization number k of a
 * grf_sample_run call; returns RQ_OK or a status that stops the run. */
typedef int (*grf_slice_fn)(void *ctx, size_t k, size_t ix,
    const float *slice, rq_err *e);

/* Realizations index0 .. index0 + count - 1 of seed, handed to fn slice
 * by slice in order (realization by realization, x-slices in order).
 * threads > 1 computes that many realizations at a time (one workspace
 * and one nx ny float buffer each); the result does not depend on
 * threads.  With threads = 1 nothing but the workspace is held. */
int grf_sample_run(const grf_sampler *s, uint64_t seed, uint64_t index0,
    size_t count, int threads, grf_slice_fn fn, void *ctx, rq_err *e);

/* One realization into out (nx ny doubles, node order). */
int grf_sample_one(const grf_sampler *s, uint64_t seed, uint64_t index,
    double *out, rq_err *e);

#endif
