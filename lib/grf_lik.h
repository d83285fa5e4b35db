/*
 * grf_lik.h — the log marginal likelihood of a Gaussian random field
 * model and its gradient in the log-parameters (Rasmussen & Williams,
 * "Gaussian Processes for Machine Learning", 2006, eq. 2.30 and 5.9), and
 * the leave-one-out predictive density (eq. 5.10-5.12).
 *
 * Model: y = m(x) + f(x) + eps, f ~ GP(0, k_theta), eps ~ N(0, nugget).
 * The mean m is zero, a constant, or linear in the coordinates; its
 * coefficients are profiled out by generalised least squares,
 * beta = (H^T K^-1 H)^-1 H^T K^-1 y, so the likelihood is that of the
 * residual r = y - H beta (by the envelope theorem the gradient formula
 * is unchanged).
 *
 * Two exact paths:
 *   dense      Cholesky of the n x n covariance (LAPACKE dpotrf, dpotrs,
 *              dpotri): O(n^3), memory n^2 doubles;
 *   kronecker  when the data fill a rectangular grid nx x ny (every pair
 *              of the distinct x and y values present once) and the
 *              kernel is separable (se, ou): K = sigma2 Kx (x) Ky +
 *              nugget I is diagonalised by the per-axis eigenvectors,
 *              giving the likelihood and gradient in
 *              O(nx^3 + ny^3 + n (nx + ny)).
 * The parameter vector theta holds the kernel's log-parameters
 * (grf_kernel.h) followed, when the nugget is estimated, by log nugget.
 */
#ifndef RQ_GRF_LIK_H
#define RQ_GRF_LIK_H

#include <stddef.h>

#include "err.h"
#include "grf_kernel.h"

typedef enum grf_mean { GRF_MEAN_ZERO, GRF_MEAN_CONST, GRF_MEAN_LINEAR }
    grf_mean;
typedef enum grf_path { GRF_PATH_AUTO, GRF_PATH_DENSE, GRF_PATH_KRON }
    grf_path;

#define GRF_MAX_BETA (1 + GRF_MAX_DIM)

/* Measurements: n points in dim coordinates (x row-major: point i is
 * x[i*dim .. i*dim+dim-1]) with values y. */
typedef struct grf_data {
	size_t n;
	int dim;
	double *x;
	double *y;
} grf_data;

typedef struct grf_lik grf_lik;

/* A likelihood for data d (not copied: d must outlive it), kernel kind,
 * mean model and path (AUTO picks kronecker when it applies).  With
 * est_nugget the nugget is the last parameter; otherwise it is fixed to
 * fixed_nugget (which may be 0).  RQ_EARG if PATH_KRON is asked for and
 * does not apply. */
int grf_lik_new(grf_lik **out, const grf_data *d, grf_kind kind,
    grf_mean mean, grf_path path, int est_nugget, double fixed_nugget,
    rq_err *e);
void grf_lik_free(grf_lik *L);

int grf_lik_npar(const grf_lik *L);          /* length of theta */
int grf_lik_nbeta(const grf_lik *L);         /* mean coefficients */
grf_path grf_lik_path(const grf_lik *L);     /* the path in use */
void grf_lik_grid(const grf_lik *L, size_t *nx, size_t *ny);
grf_kernel *grf_lik_kernel(grf_lik *L);

/* Log-likelihood at theta into *ll and, with grad != NULL, its gradient.
 * A covariance that is not numerically positive definite gets an
 * escalating diagonal jitter (recorded, see grf_lik_jitter); when even
 * the largest fails: RQ_ECOMPUTE.  Cost as in the header comment. */
int grf_lik_eval(grf_lik *L, const double *theta, double *ll, double *grad,
    rq_err *e);

/* As grf_lik_eval, computing only the gradient components j with bit j
 * of mask set (the others are left 0 or unspecified).  On the Kronecker
 * path a mask without the length-scales makes an evaluation cheap
 * (O(n) once the axes are decomposed, which is cached while the
 * length-scales stay the same): grf_fit optimises sigma2 and the nugget
 * in an inner loop that way. */
int grf_lik_eval_mask(grf_lik *L, const double *theta, double *ll,
    double *grad, unsigned mask, rq_err *e);

/* The Fisher information (expected negative Hessian of log L) in the
 * log-parameters at theta, npar x npar row-major:
 * I_ab = tr(K^-1 dK_a K^-1 dK_b) / 2.  Kronecker path only (RQ_EARG
 * otherwise): computed in the eigenbasis in O(nx^3 + ny^3 + n nx). */
int grf_lik_fisher(grf_lik *L, const double *theta, double *info,
    rq_err *e);

/* Dense path: after grf_lik_keep_derivatives, every evaluation with a
 * gradient keeps the np derivative matrices (np n^2 doubles, plus as
 * many for scratch), and grf_lik_fisher_dense gives the Fisher
 * information at that point, I_ab = tr(K^-1 dK_a K^-1 dK_b) / 2, in
 * O(npar n^3) (-1 if no such evaluation preceded it or not dense). */
int grf_lik_keep_derivatives(grf_lik *L, rq_err *e);
/* Keeping them costs np n^2 stores an evaluation: off (0) for a phase
 * that asks no information, on (1) again before one that does (after
 * grf_lik_keep_derivatives it is on). */
void grf_lik_set_keep(grf_lik *L, int on);
int grf_lik_fisher_dense(grf_lik *L, double *info);

/* The 1x1 (nugget fixed) or 2x2 (row-major) block of the Fisher
 * information for log sigma2 and log nugget at the point of the last
 * evaluation: O(n), Kronecker path only (-1 otherwise). */
int grf_lik_fisher_scale(const grf_lik *L, double *info);

/* 1 if the points of d fill a rectangular grid (every pair of their
 * distinct x and y values present once), with its size; 0 otherwise. */
int grf_data_grid(const grf_data *d, size_t *nx, size_t *ny);

/* After grf_lik_eval: the mean coefficients in the original
 * coordinates, m(x) = beta[0] + sum_d beta[1+d] x_d (as many as
 * grf_lik_nbeta). */
void grf_lik_beta(const grf_lik *L, double *beta);

/* Leave-one-out log predictive density sum_i log p(y_i | y_-i) at theta
 * (R&W eq. 5.12; the mean coefficients held at their full-data value). */
int grf_lik_loo(grf_lik *L, const double *theta, double *loo, rq_err *e);

/* Dense path: threads used inside each evaluation (the kernel fill,
 * the gradient's pair sums and the Fisher products; default 1, at most
 * GRF_LIK_MAXTHREADS).  The results have the same bits for any number.
 * Returns the number set.  Not thread-safe itself: one grf_lik is used by
 * one caller at a time. */
#define GRF_LIK_MAXTHREADS 16
int grf_lik_set_threads(grf_lik *L, int threads);

/* Dense path, stationary kernel: when every coordinate of the points lies
 * on a lattice (values v0 + k h, as a measured road's slices and
 * stations), the kernel and its gradient are computed once per distinct
 * offset (|dk_1| h_1, .., |dk_dim| h_dim) instead of once per pair (see
 * grf_lik.c).  grf_lik_offset_classes returns the number of such classes
 * in use, 0 when the per-pair path is taken (scattered points, a
 * non-stationary kernel, the Kronecker path, or too few pairs per
 * class); grf_lik_use_offset_classes(L, 0) turns them off (1: on again,
 * if found) and returns the number then in use.  The two paths agree to
 * rounding. */
size_t grf_lik_offset_classes(const grf_lik *L);
size_t grf_lik_use_offset_classes(grf_lik *L, int on);

/* The largest jitter (added variance) any evaluation needed, 0 if none. */
double grf_lik_jitter(const grf_lik *L);

#endif
