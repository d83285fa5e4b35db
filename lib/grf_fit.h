/*
 * grf_fit.h — maximum-likelihood estimation of a GRF road model: bounds
 * and starting points from the data, multi-start projected BFGS on the
 * log marginal likelihood (grf_lik, grf_opt), standard errors from the
 * observed information (the Hessian of the log-likelihood, by central
 * differences of the analytic gradient), AIC, BIC, LOO, and
 * profile-likelihood 95% intervals for the length-scales.
 */
#ifndef RQ_GRF_FIT_H
#define RQ_GRF_FIT_H

#include <stdint.h>

#include "err.h"
#include "grf_lik.h"
#include "grf_model.h"
#include "grf_opt.h"
#include "kv.h"

#define GRF_MAX_PAR (GRF_MAX_KPAR + 1)
#define GRF_FIT_MAXTHREADS 64
#define GRF_FIT_MAXWARM 1

typedef struct grf_fit_opts {
	grf_kind kind;
	grf_mean mean;
	grf_path path;
	int est_nugget;       /* else the nugget is fixed to `nugget` */
	double nugget;
	int restarts;         /* random starts besides the data-driven one */
	uint64_t seed;
	int profile;          /* compute profile intervals of the ell_d */
	int threads;          /* threads inside each evaluation (the starts
	                         run one after another) and across the
	                         profile ends; the result does not depend on
	                         it */
	/* Nested kernels (matern: nu free; nn-full) start from the best
	 * optimum of the special cases they contain (matern12/32/52; nn):
	 * fits of those given here are used (kind, mean and nugget
	 * treatment must match), the missing ones are fitted first. */
	const struct grf_fit *nest[3];
	int nnest;
	/* nn-full, whose start from nn's optimum runs after its random
	 * starts (see LATE_NEST in grf_fit.c): when set, called then for
	 * the fit of nn (NULL: none), which may be made meanwhile by
	 * another thread; nest[] is not looked at */
	const struct grf_fit *(*nest_get)(void *nest_ctx, grf_kind kind);
	void *nest_ctx;
	/* progress messages (-v), when set */
	void (*progress)(void *ctx, const char *msg);
	void *ctx;
} grf_fit_opts;

typedef struct grf_fit grf_fit;
struct grf_fit {
	grf_kind kind;
	grf_mean mean;
	int dim;
	size_t n;
	int np;                          /* kernel log-parameters */
	int npar;                        /* + log nugget when estimated */
	int est_nugget;
	double theta[GRF_MAX_PAR];       /* the estimate */
	double lo[GRF_MAX_PAR], hi[GRF_MAX_PAR];
	double se_log[GRF_MAX_PAR];      /* standard errors of theta; NaN if
	                                    on a bound or not identified */
	int on_bound[GRF_MAX_PAR];
	double nugget;
	int nbeta;
	double beta[GRF_MAX_BETA];
	double loglik, aic, bic, loo;
	int kparams;                     /* estimated: npar + nbeta */
	/* profile 95% intervals of ell_d: 0 / INFINITY when unbounded */
	int profiled;
	int polished;         /* nn, nn-full: Fisher scoring after BFGS */
	double ell_lo[GRF_MAX_DIM], ell_hi[GRF_MAX_DIM];
	int iterations, evaluations, starts, best_start;
	double grad_norm;
	grf_opt_status status;
	int ridge;            /* status GRF_OPT_SLOW: the parameter that
	                         moved most over the last SLOW_ITERS */
	grf_path path;
	size_t nx, ny;
	double jitter;
	/* bit j: theta[j] (a length-scale) is not identified: its profile
	 * is flat up to the bound it is kept at */
	unsigned unidentified;
	char warnings[2048];             /* "; "-separated, "" if none */
};

/* Fits d (n >= 3 distinct points with non-constant values) under o.
 * Returns RQ_OK or RQ_EDATA / RQ_ECOMPUTE with a message. */
int grf_fit_run(const grf_data *d, const grf_fit_opts *o, grf_fit *r,
    rq_err *e);

/* Averages the values of points at the same location (in place),
 * returning how many points were merged away; the order of the first
 * occurrences is kept. */
size_t grf_data_merge_duplicates(grf_data *d);

/* Finds a pair of points at the same location: 1 and their indices
 * (*a < *b in input order, the pair with the earliest second point), 0
 * if none, -1 on no memory. */
int grf_data_first_duplicate(const grf_data *d, size_t *a, size_t *b);

/* Adds the profile 95% intervals of the length-scales (and their
 * warnings) to a fit r of d made with profile = 0, as grf_fit_run would
 * have computed them with profile = 1 (o gives the threads and the
 * progress; the kernel, mean and nugget are r's); nothing for a
 * nonstationary kernel or a fit already profiled. */
int grf_fit_profiles(const grf_data *d, const grf_fit_opts *o, grf_fit *r,
    rq_err *e);

/* Fills m with the fitted model and a copy of the data d (m is freed
 * with grf_model_free). */
int grf_fit_model(const grf_fit *r, const grf_data *d, grf_model *m,
    rq_err *e);

/* Adds the fit report to meta: standard errors, profile intervals,
 * loglik, aic, bic, loo, optimiser figures, path, jitter, warnings, and
 * theta_paper (se: 2 ell^2, ou: ell, in the input unit of length `unit`
 * metres, named unit_name). */
int grf_fit_report(const grf_fit *r, const grf_fit_opts *o, double unit,
    const char *unit_name, kv_list *meta, rq_err *e);

/* Natural-scale parameters of a fit: sigma2, ell_d (stationary kernels),
 * nu (matern) and their standard errors by the delta method (value times
 * the standard error of its log). */
double grf_fit_sigma2(const grf_fit *r, double *se);
double grf_fit_ell(const grf_fit *r, int d, double *se);
double grf_fit_nu(const grf_fit *r, double *se);

#endif
