/*
 * grf_lk.h — grf-sample's fft with data off the lattice for a 2-D
 * kernel that is neither separable nor Markov along x (matern12,
 * matern32, matern52, matern: the Euclidean Matern family), where the
 * circulant draw's interpolant cannot meet the error goal (its spectral
 * tail falls too slowly).  The prior draw at a datum is made jointly
 * with the lattice draw f_L, exactly:
 *
 *     f_d = w_d^T f_L + r_d,
 *
 * w_d the kriging weights of the datum from the lattice (the grid's
 * rows, every column along x: R&W eq. 2.19 with K_LL as the matrix), and
 * r = (r_d) the kriging residuals, a Gaussian vector independent of f_L
 * with covariance R = K_DD - W^T K_LL W, drawn from its eigenpairs.  The
 * joint covariance of (f_L, f_D) is then the kernel's (Journel and
 * Huijbregts 1978: conditioning by kriging, turned around), whatever the
 * data's positions, and conditioning is by kriging the residual as on
 * the lattice.
 *
 * How the weights are computed.  Along x the lattice is taken as
 * infinite and periodised on a torus of P columns, P at least twice the
 * kernel's reach (where it falls below GRF_LK_IMAGE_TOL sigma2), so that
 * the torus's covariance is the kernel's but for those images; there K_LL is
 * block-diagonal in the x frequency p, each block T_p the ny x ny
 * covariance of the rows at that frequency (real symmetric: the kernel is
 * even in x), factored once by its eigenpairs.  A datum's weights are
 * w = (T_p + delta I)^-1 c_p per frequency, c its covariance with the
 * lattice (Tikhonov delta = LK_REG times the largest eigenvalue: rows
 * that carry the same information, as an unidentified lateral
 * length-scale makes them, stay solvable), then back along x: P x ny
 * weights, every column of the torus from the datum's (the torus is
 * exact for its periodic kernel, so no window is cut).  Data sharing the
 * position within a cell and the y (to 2^-36 of a cell) share weights.
 * The residual covariance, by Parseval on the torus, is summed between
 * the data within S_R columns of each other, S_R where each class's
 * residual with itself (at every lag, one inverse transform) has fallen
 * below LK_RTOL for good; a torus whose S_R would pass P/4 is doubled by
 * the caller.
 *
 * The error left (grf_lk_bound, / sigma2): the cross covariance of the
 * draw at the data with the lattice differs from the kernel by delta
 * times the weight (K w = c - delta w), plus the torus's images and the
 * datum's covariances beyond the reach taken as 0 (GRF_LK_IMAGE_TOL each,
 * on the weights' sum and on the datum); the data's own covariance by
 * LK_RTOL (residual covariances dropped) and the residual's clipped
 * negative eigenvalues; both by the quantisation of the classes'
 * positions (the kernel's slope times 2^-37 of a cell).
 *
 * Cost, for n data in c classes, ny rows, torus P, s data within S_R
 * columns of a datum: set-up O(P ny^3) (the blocks' eigenpairs) +
 * O(c P ny^2) (the weights) + O(n s P ny) (the residual covariance) +
 * O(n^3) (its eigenpairs); memory O(P ny^2 + c P ny) during set-up, then
 * O(c P ny + n^2); per realization O(n P ny + n^2) (the draw at the
 * data, and grf_lk_spread for the kriging correction by FFT).
 */
#ifndef RQ_GRF_LK_H
#define RQ_GRF_LK_H

#include <stddef.h>
#include <stdint.h>

#include "err.h"
#include "grf_kernel.h"

typedef struct grf_lk grf_lk;

/* The tolerance of the kernel's reach along x (|k| below it times
 * sigma2): the torus is at least twice the reach, the datum's
 * covariances beyond it are taken as 0. */
#define GRF_LK_IMAGE_TOL 1e-13

/* Plans the draw at n data at tx, ty (lattice cells from the grid's
 * first node, x and y; any value) from a lattice of ny rows at spacing
 * hx, hy and columns along x (the kernel's reach along x `reach`
 * columns at GRF_LK_IMAGE_TOL; torus P, even, at least 2 reach + 2),
 * the weights and the residual covariance on `threads` threads (the
 * same numbers for any count).
 * Returns RQ_OK, 1 when the residuals' covariance does not decay within
 * P/4 columns (a larger torus may do), 2 when the plan would need more
 * than max_mem bytes (> 0; why in e), or an error. */
int grf_lk_new(grf_lk **out, const grf_kernel *k, double hx, double hy,
    size_t ny, size_t reach, size_t P, size_t n, const double *tx,
    const double *ty, int threads, double max_mem, rq_err *e);
void grf_lk_free(grf_lk *lk);

/* W = P/2: datum d reads columns floor(tx_d) - W + 1 .. floor(tx_d) + W
 * of the lattice. */
size_t grf_lk_window(const grf_lk *lk);
double grf_lk_bound(const grf_lk *lk);
/* The cross covariance's part of the bound, beta: |(K_LL w_d)(g) -
 * k(g - x_d)| <= beta sigma2 at every lattice node g. */
double grf_lk_cross(const grf_lk *lk);
double grf_lk_mem(const grf_lk *lk);
/* "C position classes, weights over P x ny nodes, residuals within S
 * columns" */
void grf_lk_describe(const grf_lk *lk, char *buf, size_t len);

/* zd[d] = w_d^T f_L + r_d for realization (seed, index): f_L in A, node
 * (column c, row j) at A[(c0 + c) sx + j sy] for grid-relative column c;
 * r from the normals GRF_NOISE_LK + d (grf_sample.h); z: n doubles. */
void grf_lk_draw(const grf_lk *lk, const double *A, size_t sx, size_t sy,
    size_t c0, uint64_t seed, uint64_t index, double *zd, double *z);

/* A += sum_d b_d w_d (the layout of grf_lk_draw): then K_LL A is K_LD b
 * at the lattice's nodes but for beta sigma2 sum |b_d|. */
void grf_lk_spread(const grf_lk *lk, const double *b, double *A, size_t sx,
    size_t sy, size_t c0);

#endif
