/*
 * grf_opt.h — minimisation of a smooth function of a few variables
 * (tens at most) within box bounds: a projected quasi-Newton (BFGS)
 * method with an active set (Bertsekas, "Projected Newton methods for
 * optimization problems with simple constraints", SIAM J. Control Optim.
 * 20 (1982); Kelley, "Iterative Methods for Optimization", SIAM 1999,
 * sec. 5.5.3).  Used by grf-fit on the negative log-likelihood in
 * log-parameters.
 *
 * A variable is active when it sits on a bound and its gradient points
 * outward; the BFGS step is taken in the free variables, the trial point
 * projected onto the box, and accepted by an Armijo backtracking line
 * search along the projection arc.  Converged when the projected
 * gradient's largest entry falls below gtol, or when f stops decreasing
 * (relative change below ftol for three iterations, or, with a curvature
 * callback, a predicted remaining decrease -g'd/2 below ftol |f|), or,
 * when asked, when f falls by less than a given amount over a given
 * number of iterations.  A variable with lo == hi is held fixed.
 */
#ifndef RQ_GRF_OPT_H
#define RQ_GRF_OPT_H

#include "err.h"

#define GRF_OPT_MAXN 32
#define GRF_OPT_STRUGGLE 3

/* Evaluates f(x) and its gradient g.  Returns 0, or non-zero when f
 * cannot be evaluated at x (the line search then backs off). */
typedef int (*grf_opt_fn)(void *ctx, const double *x, double *f, double *g);

typedef struct grf_opt_opts {
	int maxit;          /* iterations (default 200) */
	double gtol;        /* projected-gradient tolerance (default 1e-6) */
	double ftol;        /* relative decrease tolerance (default 1e-12) */
	double maxstep;     /* largest change of a variable per step (2) */
	/* called after every iteration when set */
	void (*progress)(void *ctx, int it, double f, double pgnorm);
	/* Optional curvature: an n x n symmetric positive definite
	 * approximation H of the Hessian of f at the point of the most
	 * recent fn call (e.g. the Fisher information of a likelihood).
	 * When it returns 0 the step solves B_ff d = -g_f, B = H corrected
	 * by one BFGS update so that B s = y holds on the last step (a
	 * projected Newton / Fisher-scoring step with a secant
	 * correction); otherwise, or when B_ff is not positive definite,
	 * the BFGS step is used. */
	int (*hess)(void *ctx, const double *x, double *H);
	/* Optional: called after every accepted step; non-zero stops the
	 * search with GRF_OPT_STOPPED (grf_fit: a restart that has entered
	 * the basin of an optimum already found). */
	int (*stop)(void *ctx, const double *x, double f);
	/* Optional (slow_iters > 0): stop with GRF_OPT_SLOW when the last
	 * slow_iters iterations decreased f by less than slow_gain in all
	 * (absolute): a crawl along a ridge whose infimum lies at a bound
	 * or at infinity, where neither tolerance above ends the search. */
	int slow_iters;
	double slow_gain;
	/* 1: hess is called only once BFGS struggles (GRF_OPT_STRUGGLE
	 * iterations in a row whose step needed 3 or more halvings or the
	 * steepest-descent retry), and from then on at every iterate */
	int hess_lazy;
} grf_opt_opts;

typedef enum grf_opt_status {
	GRF_OPT_GTOL,       /* projected gradient small: a minimum */
	GRF_OPT_FTOL,       /* f no longer decreases */
	GRF_OPT_MAXIT,      /* iteration limit */
	GRF_OPT_LINESEARCH, /* no decrease along the search direction */
	GRF_OPT_STOPPED,    /* the stop callback asked to stop */
	GRF_OPT_SLOW        /* f decreasing too slowly (slow_iters) */
} grf_opt_status;

typedef struct grf_opt_result {
	double f;
	double pgnorm;      /* largest projected-gradient entry at x */
	int iterations, evaluations;
	grf_opt_status status;
	/* GRF_OPT_SLOW: how x moved over the last slow_iters iterations */
	double slow_dx[GRF_OPT_MAXN];
} grf_opt_result;

/* Minimises fn from x (projected into [lo, hi]), leaving the minimiser
 * in x.  opts may be NULL for the defaults.  Returns RQ_OK (see
 * res->status for how it ended), RQ_EARG for n out of range, or
 * RQ_ECOMPUTE when fn fails at the starting point. */
int grf_opt_minimize(int n, double *x, const double *lo, const double *hi,
    grf_opt_fn fn, void *ctx, const grf_opt_opts *opts,
    grf_opt_result *res, rq_err *e);

const char *grf_opt_status_name(grf_opt_status s);

#endif
