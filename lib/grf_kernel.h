/*
 * grf_kernel.h — covariance families of the roaduq road model and their
 * derivatives with respect to the log-parameters.
 *
 * Every kernel is anisotropic: one length-scale ell_d per input
 * dimension (dim = 1 for a profile x, 2 for a surface x, y), with
 * u_d = (x_d - x'_d) / ell_d and r = sqrt(sum u_d^2):
 *   se        sigma2 exp(-r^2 / 2)                       (R&W eq. 4.9)
 *   ou        sigma2 exp(-sum |u_d|)   separable exponential, the paper's
 *                                      exp(-sum |dx_d| / theta_d)
 *   matern12  sigma2 exp(-r)           ("exp": Euclidean exponential)
 *   matern32  sigma2 (1 + sqrt3 r) exp(-sqrt3 r)         (R&W eq. 4.17)
 *   matern52  sigma2 (1 + sqrt5 r + 5 r^2/3) exp(-sqrt5 r)
 *   matern    sigma2 2^(1-nu)/Gamma(nu) z^nu K_nu(z), z = sqrt(2 nu) r,
 *             nu estimated                                (R&W eq. 4.14)
 *   nn        Neal's neural-network covariance (R&W eq. 4.29),
 *             sigma2 (2/pi) asin(2 a / sqrt((1 + 2 b)(1 + 2 c))),
 *             a = xt' S xt, b = xt' S xt, c = xt'' S xt', xt = (1, x):
 *             nonstationary; S = diag(s_0^2 .. s_dim^2) for `nn`, and
 *             S = L L^T with L lower triangular for `nn-full`.
 *
 * Parameters are handled in log space (all positive ones): p[0] =
 * log sigma2, then log ell_1 .. log ell_dim (stationary kernels), then
 * log nu (matern).  For nn: log s_0 .. log s_dim; for nn-full the lower
 * triangle of L row by row, log of the diagonal entries, the
 * off-diagonal entries as they are.
 */
#ifndef RQ_GRF_KERNEL_H
#define RQ_GRF_KERNEL_H

#include <stddef.h>

#define GRF_MAX_DIM 3
#define GRF_MAX_KPAR 12   /* kernel parameters, at most */

typedef enum grf_kind {
	GRF_SE,
	GRF_OU,
	GRF_M12,
	GRF_M32,
	GRF_M52,
	GRF_MATERN,
	GRF_NN,
	GRF_NN_FULL,
	GRF_NKINDS
} grf_kind;

/* A kernel family on dim inputs, with its parameters decoded once
 * (grf_kernel_set) so that pair evaluations do no transcendental work
 * beyond the kernel's own. */
typedef struct grf_kernel {
	grf_kind kind;
	int dim;
	int np;                      /* number of log-parameters */
	double p[GRF_MAX_KPAR];      /* the current log-parameters */
	/* decoded */
	double sigma2;
	double inv_ell[GRF_MAX_DIM];
	double nu, matern_c, sqrt2nu; /* matern: 2^(1-nu)/Gamma(nu) */
	double log_matern_c;
	/* matern at nu (1 +- MATERN_DNU_H), for the nu derivative: the
	 * log of 2^(1-nu)/Gamma(nu) and sqrt(2 nu) */
	double dnu_c[2], dnu_s[2];
	double S[(GRF_MAX_DIM + 1) * (GRF_MAX_DIM + 1)]; /* nn: Sigma */
	double L[(GRF_MAX_DIM + 1) * (GRF_MAX_DIM + 1)]; /* nn-full: L */
} grf_kernel;

/* nn, nn-full: what a pair evaluation needs of one point x, for the
 * current parameters (grf_kernel_nn_point): a pair then costs the
 * cross form in Sigma, an asin and per parameter a few flops, instead
 * of three quadratic forms and the parameter terms of each point. */
typedef struct grf_nn_pt {
	double t[GRF_MAX_DIM + 1];   /* (1, x) */
	double g[GRF_MAX_DIM + 1];   /* nn-full: L^T t (Sigma = L L^T) */
	double q;                    /* 1 + 2 t' Sigma t */
	double e[GRF_MAX_KPAR];      /* (t' dSigma/dp_j t) / q */
} grf_nn_pt;

/* Name <-> kind: se ou matern12 (also "exp") matern32 matern52 matern nn
 * nn-full.  grf_kind_parse returns -1 for an unknown name. */
const char *grf_kind_name(grf_kind kind);
int grf_kind_parse(const char *name);

/* Sets up kind on dim inputs (1..GRF_MAX_DIM) with all log-parameters
 * 0.  Returns 0, or -1 for an impossible combination. */
int grf_kernel_init(grf_kernel *k, grf_kind kind, int dim);

/* Installs the log-parameters p[0..np-1] and decodes them. */
void grf_kernel_set(grf_kernel *k, const double *p);

/* 1 for the kinds whose gradient follows from the kernel's value
 * without its exponential (se, ou, matern12/32/52), and that gradient
 * (as grf_kernel_eval's) for such a kind, v = k(x1, x2). */
int grf_kernel_grad_from_value_ok(grf_kind kind);
void grf_kernel_grad_from_value(const grf_kernel *k, const double *x1,
    const double *x2, double v, double *grad);

/* nn, nn-full: point x's quantities (see grf_nn_pt) into pt, and the
 * kernel of two points from them (grad as for grf_kernel_eval;
 * grf_kernel_eval computes nn this way). */
void grf_kernel_nn_point(const grf_kernel *k, const double *x,
    grf_nn_pt *pt);
double grf_kernel_nn_pair(const grf_kernel *k, const grf_nn_pt *p1,
    const grf_nn_pt *p2, double *grad);
/* The same gradient from the pair's kernel value v = grf_kernel_nn_pair
 * (k, p1, p2, NULL), without its asin. */
void grf_kernel_nn_pair_grad(const grf_kernel *k, const grf_nn_pt *p1,
    const grf_nn_pt *p2, double v, double *grad);

/* Name of log-parameter j ("log_sigma2", "log_ell_x", "log_nu", ...)
 * into buf (>= 32 bytes). */
const char *grf_kernel_param_name(const grf_kernel *k, int j, char *buf);

/* 1 if k(x, x') = sigma2 prod_d k_d(x_d - x'_d) (se, ou). */
int grf_kernel_separable(grf_kind kind);
/* 1 if the kernel depends on x - x' only. */
int grf_kernel_stationary(grf_kind kind);

/* k(x1, x2); with grad != NULL also dk/dp_j for the np log-parameters.
 * Cost: a few flops plus one exp (K_nu for matern, which also costs 4
 * more evaluations for the nu derivative when grad is asked). */
double grf_kernel_eval(const grf_kernel *k, const double *x1,
    const double *x2, double *grad);

/* Separable kernels: the unit-variance factor of dimension d at offset
 * delta, and with dl != NULL its derivative with respect to log ell_d. */
double grf_kernel_factor(const grf_kernel *k, int d, double delta,
    double *dl);

/* Modified Bessel function of the second kind K_nu(x), nu >= 0, x > 0
 * (Temme's series for x <= 2, Steed's continued fraction CF2 above,
 * upward recurrence in the order).  With knm1 != NULL also K_{nu-1}(x)
 * (= K_{1-nu} for nu < 1).  Relative accuracy about 1e-15. */
double grf_besselk(double nu, double x, double *knm1);

#endif
