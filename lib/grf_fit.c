/*
 * grf_fit.c — maximum-likelihood fitting of GRF road models (see
 * grf_fit.h).
 *
 * Bounds and starts come from the data: the variance scale sy (variance
 * about the mean, or mean square for a zero-mean model), and per
 * coordinate the span and the typical spacing (median gap between
 * distinct values).  Start 0 is sigma2 = 0.9 sy, ell_d = sqrt(gap span),
 * nugget = sy/100, nu = 3/2; an even restart k draws every
 * log-parameter uniformly in a data-driven range (see bounds_and_start),
 * an odd one in the middle 60% of its bounds (the likelihood can have
 * optima far from the data's scales, e.g. a zero-mean model of
 * elevations with an offset), from the counter-based generator (seed, stream RNG_STREAM_TAG(1), draw
 * 64 k + j), so restarts are deterministic in the seed.
 *
 * Standard errors: the observed information I = -d2 log L / d theta2 in
 * the log-parameters, by central differences of the analytic gradient,
 * inverted over the parameters not on a bound.
 *
 * Profile intervals (95%): for each length-scale, the set where
 * max over the other parameters of log L >= log L_max - chi2_1(0.95)/2
 * = log L_max - 1.920729; its ends are bracketed from the Wald ends by
 * doubling steps in log ell and refined by regula falsi (Illinois), each
 * point a bound-fixed re-optimisation warm-started from its neighbour.
 */
#include "grf_fit.h"

#include <lapacke.h>
#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "csvio.h"
#include "rng.h"

#define HALF_CHI2_95 1.9207294103471103  /* chi2_1(0.95) / 2 */
#define HESS_H 1e-4          /* log-parameter step of the FD Hessian */
#define BOUND_EPS 1e-6       /* a parameter this close to a bound is on it */
#define FLAT_SE 3.0          /* se of a log-parameter above this: flat */
#define OPT_GTOL 1e-3        /* main fits: projected gradient, log L units */
#define OPT_FTOL 1e-10      /* relative: 1e-7 of log L at |log L| = 1e3 */
#define POLISH_GTOL 1e-5     /* nn, nn-full: the Fisher polish (fisher_kind) */
/* the largest change of a log-parameter per step: a factor e; with 2,
 * scoring steps along a direction of little information overshoot onto
 * plateaus (a length-scale far below the spacing, where the gradient
 * vanishes) short of the optimum */
#define OPT_MAXSTEP 1.0
/* nn-full's Fisher polish stops when SLOW_ITERS iterations raised log L
 * by less than SLOW_GAIN in all (a profile point: PROF_SLOW): on a ridge
 * whose top lies at a bound or at infinity no gradient or relative
 * tolerance ends the crawl (nn-full on the Belgian block: +2e-4 an
 * iteration for 300 iterations, one Cholesky entry growing without
 * end; Matern profile points on the nugget's ridge), and a rise of
 * 1e-3 an iteration changes no ranking.  Not for the starts: a random
 * start crosses plateaus as slow before it climbs (nn-full on the
 * study's measurement: 23 log L units lost with it).  Not for nn's
 * polish, which converges: its optimum is nn-full's first start, whose
 * path hangs on its last digits (400 scattered points of the Belgian
 * block: nn stopped 1.4e-3 short, and nn-full ended at 915.1 instead of
 * 1231.5). */
#define SLOW_ITERS 10
#define SLOW_GAIN 0.01
#define PROF_GTOL 1e-3       /* profile points need less */
#define PROF_SLOW 1e-3       /* SLOW_GAIN of a profile point */
#define PROF_FTOL 1e-10
#define PROF_TOL 0.005       /* interval ends to 0.5% of ell */
#define PROF_GTOL_LL 1e-3    /* or the profile within this of its target */
#define PROF_MAXEXP 10       /* bracket doublings */
#define PROF_MAXROOT 30      /* root-finding steps */
#define FISHER_MAXN 2000     /* dense Fisher scoring up to this many points
                                (it keeps 2 npar n^2 doubles) */
/* A restart has entered the basin of an optimum already found when
 * every log-parameter is within BASIN_DX of it (and its log L within
 * BASIN_DLL below it): it would end there, so it stops. */
#define BASIN_DX 0.05
#define BASIN_DLL 1.0
/* A parameter is unidentified when its profile stays within UNID_DLL
 * of the maximum up to its bound: the likelihood is flat there. */
#define UNID_DLL 1e-3
/* nn-full's start from nn's optimum (start 0) runs after its random
 * starts, never stopped in their basins: they need nothing from nn, so
 * `-k all` runs them beside the other kernels while nn is fitted (its
 * random starts seldom end in a basin found before: on the Belgian
 * block's measurements none of them did). */
#define LATE_NEST(kind) ((kind) == GRF_NN_FULL)

/* Kernels fitted by dense Fisher scoring (see workspaces): matern with
 * nu free throughout (its K_nu and nu derivative cost more than the
 * information); nn and nn-full by BFGS from every start, then Fisher
 * scoring from the best optimum found (polish_kind): their asin kernel
 * is cheap beside an information of npar n^3 flops (n = 603, 6-9
 * parameters: 55 ms an iteration against 10 ms for BFGS), and the
 * polish brings BFGS's stops ("no further decrease", gradients 0.01-0.5)
 * to the scoring's convergence. */
static int
fisher_kind(grf_kind kind)
{
	return kind == GRF_MATERN;
}

static int
polish_kind(grf_kind kind)
{
	return kind == GRF_NN || kind == GRF_NN_FULL;
}

struct objctx {
	grf_lik *L;
	rq_err err;
	int failed;
	int fisher;        /* dense: Fisher scoring (grf_lik_fisher_dense) */
	int npar;
	/* optima of the earlier starts (npar each, GRF_MAX_PAR apart) and
	 * their -log L: a start that comes near one stops */
	const double *bx, *bf;
	int nb;
	/* dense stationary kernels whose workspace keeps derivative
	 * matrices (lazy_ok): in the phase that sets lazy, Fisher scoring
	 * once BFGS struggles (lazy_hess), the matrices kept from then on
	 * (kept), the evaluation that switches them on counted in extra */
	int lazy_ok, lazy, kept, extra;
};

/* 1 when theta (all npar parameters) lies in the basin of an optimum
 * already found (see BASIN_DX). */
static int
in_basin(const struct objctx *oc, const double *theta, double f)
{
	int b, j;

	for (b = 0; b < oc->nb; b++) {
		const double *y = oc->bx + (size_t)b * GRF_MAX_PAR;
		if (f > oc->bf[b] + BASIN_DLL)
			continue;
		for (j = 0; j < oc->npar; j++)
			if (fabs(theta[j] - y[j]) > BASIN_DX)
				break;
		if (j == oc->npar)
			return 1;
	}
	return 0;
}

static int
basin_stop(void *c, const double *x, double f)
{
	return in_basin(c, x, f);
}

/* Dense curvature: the Fisher information at the last evaluation. */
static int
dense_hess(void *c, const double *x, double *H)
{
	struct objctx *o = c;

	(void)x;
	return grf_lik_fisher_dense(o->L, H);
}

static int objective(void *c, const double *x, double *f, double *g);

/* The Fisher information at x for a BFGS that struggles: the first call
 * keeps the derivative matrices from then on and evaluates x again to
 * have them. */
static int
lazy_hess(void *c, const double *x, double *H)
{
	struct objctx *o = c;

	if (!o->kept) {
		double f, g[GRF_MAX_PAR];
		grf_lik_set_keep(o->L, 1);
		o->kept = 1;
		o->extra++;
		if (objective(c, x, &f, g) != 0)
			return -1;
	}
	return grf_lik_fisher_dense(o->L, H);
}

static int
objective(void *c, const double *x, double *f, double *g)
{
	struct objctx *o = c;
	double ll, gr[GRF_MAX_PAR];
	int j, n = grf_lik_npar(o->L);

	if (grf_lik_eval(o->L, x, &ll, gr, &o->err) != RQ_OK) {
		o->failed++;
		return 1;
	}
	*f = -ll;
	for (j = 0; j < n; j++)
		g[j] = -gr[j];
	return 0;
}

static void
warnf(grf_fit *r, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void
warnf(grf_fit *r, const char *fmt, ...)
{
	size_t n = strlen(r->warnings);
	va_list ap;

	if (n + 4 >= sizeof r->warnings)
		return;
	if (n)
		n += (size_t)snprintf(r->warnings + n, sizeof r->warnings - n,
		    "; ");
	va_start(ap, fmt);
	vsnprintf(r->warnings + n, sizeof r->warnings - n, fmt, ap);
	va_end(ap);
}

static void
say(const grf_fit_opts *o, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));
static void
say(const grf_fit_opts *o, const char *fmt, ...)
{
	char buf[512];
	va_list ap;

	if (!o->progress)
		return;
	va_start(ap, fmt);
	vsnprintf(buf, sizeof buf, fmt, ap);
	va_end(ap);
	o->progress(o->ctx, buf);
}

static int
cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return x < y ? -1 : x > y;
}

struct scales {
	double sy;
	double span[GRF_MAX_DIM], gap[GRF_MAX_DIM], absmax[GRF_MAX_DIM];
};

static int
data_scales(const grf_data *d, grf_mean mean, struct scales *s, rq_err *e)
{
	static const char axis[3] = { 'x', 'y', 'z' };
	size_t n = d->n, i, m;
	double mu = 0, v = 0, *t;
	int c;

	for (i = 0; i < n; i++)
		mu += d->y[i];
	mu /= (double)n;
	for (i = 0; i < n; i++)
		v += mean == GRF_MEAN_ZERO ? d->y[i] * d->y[i] :
		    (d->y[i] - mu) * (d->y[i] - mu);
	s->sy = v / (double)n;
	if (!(s->sy > 0))
		return rq_err_set(e, RQ_EDATA, "the values are constant (%g): "
		    "nothing to fit", d->y[0]);
	if (!(t = malloc(n * sizeof *t)))
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	for (c = 0; c < d->dim; c++) {
		double amax = 0;
		for (i = 0; i < n; i++) {
			t[i] = d->x[i * d->dim + c];
			if (fabs(t[i]) > amax)
				amax = fabs(t[i]);
		}
		qsort(t, n, sizeof *t, cmp_double);
		s->span[c] = t[n - 1] - t[0];
		s->absmax[c] = amax > 0 ? amax : 1;
		if (!(s->span[c] > 0)) {
			double v0 = t[0];
			free(t);
			return rq_err_set(e, RQ_EDATA, "every point has the same %c "
			    "= %g: a length-scale along %c cannot be estimated%s",
			    axis[c], v0, axis[c], d->dim == 2 ? " (give x,z for "
			    "a single profile)" : "");
		}
		/* distinct gaps, then their median */
		for (i = 1, m = 0; i < n; i++)
			if (t[i] > t[i - 1])
				t[m++] = t[i] - t[i - 1];
		/* t[0..m-1] now gaps; (the sorted values are overwritten in
		 * order, each gap written at or before its right end) */
		qsort(t, m, sizeof *t, cmp_double);
		s->gap[c] = t[m / 2];
	}
	free(t);
	return RQ_OK;
}

/* Bounds, the data-driven start and the ranges restarts draw from, all
 * from the data's scales: sigma2 within a factor e of sy, ell_d between
 * the spacing and the span, nugget between sy/10^4 and sy/10, nu between
 * 1/2 and 5; nn scales within a factor e^2 of the start, small values
 * around 0 for the off-diagonal Cholesky entries of nn-full. */
static void
bounds_and_start(const grf_kernel *k, const struct scales *s, int est_nugget,
    double *lo, double *hi, double *x0, double *rlo, double *rhi)
{
	int d, m = k->dim + 1, np = k->np, j;

	lo[0] = log(s->sy * 1e-6);
	hi[0] = log(s->sy * 1e3);
	x0[0] = log(s->sy * (est_nugget ? 0.9 : 1.0));
	rlo[0] = log(s->sy) - 1;
	rhi[0] = log(s->sy) + 1;
	if (k->kind == GRF_NN || k->kind == GRF_NN_FULL) {
		int r, c;
		j = 1;
		for (r = 0; r < m; r++) {
			double sc = r ? 1 / s->absmax[r - 1] : 1;
			double st = r ? 2 / s->span[r - 1] : 1;
			if (k->kind == GRF_NN) {
				lo[j] = log(sc * 1e-4);
				hi[j] = log(sc * 1e4);
				x0[j] = log(st);
				rlo[j] = x0[j] - 2;
				rhi[j] = x0[j] + 2;
				j++;
				continue;
			}
			for (c = 0; c <= r; c++, j++) {
				if (c == r) {
					lo[j] = log(sc * 1e-4);
					hi[j] = log(sc * 1e4);
					x0[j] = log(st);
					rlo[j] = x0[j] - 2;
					rhi[j] = x0[j] + 2;
				} else {
					lo[j] = -1e4 * sc;
					hi[j] = 1e4 * sc;
					x0[j] = 0;
					rlo[j] = -sc;
					rhi[j] = sc;
				}
			}
		}
	} else {
		for (d = 0; d < k->dim; d++) {
			lo[1 + d] = log(s->gap[d] * 1e-2);
			hi[1 + d] = log(s->span[d] * 1e3);
			x0[1 + d] = 0.5 * log(s->gap[d] * s->span[d]);
			rlo[1 + d] = log(s->gap[d]);
			rhi[1 + d] = log(10 * s->span[d]);
		}
		if (k->kind == GRF_MATERN) {
			lo[1 + k->dim] = log(0.1);
			hi[1 + k->dim] = log(30.0);
			x0[1 + k->dim] = log(1.5);
			rlo[1 + k->dim] = log(0.5);
			rhi[1 + k->dim] = log(5.0);
		}
	}
	if (est_nugget) {
		lo[np] = log(s->sy * 1e-10);
		hi[np] = log(s->sy * 10);
		x0[np] = log(s->sy * 0.01);
		rlo[np] = log(s->sy * 1e-4);
		rhi[np] = log(s->sy * 1e-1);
	}
}

/* Lexicographic order of the points' coordinates, ties by index
 * (a stable merge sort): ord gets the permutation.  -1 on no memory. */
static int
sort_by_location(const grf_data *d, size_t *ord)
{
	size_t n = d->n, w, i, *tmp = malloc(n * sizeof *tmp);
	int D = d->dim, c;

	if (!tmp)
		return -1;
	for (i = 0; i < n; i++)
		ord[i] = i;
	for (w = 1; w < n; w *= 2) {
		for (i = 0; i < n; i += 2 * w) {
			size_t a = i, ea = i + w < n ? i + w : n, b = ea;
			size_t eb = i + 2 * w < n ? i + 2 * w : n, k = i;
			while (a < ea || b < eb) {
				int take_a = b >= eb;
				if (a < ea && b < eb) {
					int cmp = 0;
					for (c = 0; c < D && !cmp; c++) {
						double u = d->x[ord[a] * D + c];
						double v = d->x[ord[b] * D + c];
						cmp = u < v ? -1 : u > v;
					}
					take_a = cmp <= 0;
				}
				tmp[k++] = take_a ? ord[a++] : ord[b++];
			}
		}
		memcpy(ord, tmp, n * sizeof *ord);
	}
	free(tmp);
	return 0;
}

static int
same_location(const grf_data *d, size_t a, size_t b)
{
	int c;

	for (c = 0; c < d->dim; c++)
		if (d->x[a * d->dim + c] != d->x[b * d->dim + c])
			return 0;
	return 1;
}

int
grf_data_first_duplicate(const grf_data *d, size_t *a, size_t *b)
{
	size_t *ord = malloc((d->n ? d->n : 1) * sizeof *ord), i;
	int found = 0;

	if (!ord || sort_by_location(d, ord) != 0) {
		free(ord);
		return -1;
	}
	*a = *b = (size_t)-1;
	for (i = 1; i < d->n; i++)
		if (same_location(d, ord[i - 1], ord[i]) && (!found ||
		    ord[i] < *b)) {
			/* the pair whose later point comes first in the input */
			*a = ord[i - 1];
			*b = ord[i];
			found = 1;
		}
	free(ord);
	return found;
}

size_t
grf_data_merge_duplicates(grf_data *d)
{
	size_t n = d->n, i, j, m, *ord, *keep;
	int D = d->dim, c;

	if (n < 2 || !(ord = malloc(n * sizeof *ord)))
		return 0;
	if (!(keep = calloc(n, sizeof *keep)) || sort_by_location(d, ord)) {
		free(ord);
		free(keep);
		return 0;
	}
	/* each run of equal locations: the mean goes to its first point in
	 * input order (the sort is stable, so that is ord[i]) */
	for (i = 0; i < n; i = j) {
		double s = 0;
		for (j = i + 1; j < n && same_location(d, ord[i], ord[j]); j++)
			;
		for (m = i; m < j; m++)
			s += d->y[ord[m]];
		d->y[ord[i]] = s / (double)(j - i);
		keep[ord[i]] = 1;
	}
	for (i = 0, m = 0; i < n; i++)
		if (keep[i]) {
			for (c = 0; c < D; c++)
				d->x[m * D + c] = d->x[i * D + c];
			d->y[m] = d->y[i];
			m++;
		}
	free(ord);
	free(keep);
	d->n = m;
	return n - m;
}

/* The nested scheme of the Kronecker path: the outer optimiser moves
 * the length-scales only, each outer evaluation first maximises over
 * sigma2 and the nugget (which leave the axis eigendecompositions
 * unchanged, so an inner evaluation costs O(n)), and by the envelope
 * theorem the outer gradient is the length-scale gradient at that inner
 * optimum.  Fewer outer iterations, each a single eigendecomposition per
 * axis: far fewer O(n_axis^3) operations than a joint search. */
#define INNER_GTOL 1e-8

struct nested {
	struct objctx *oc;
	int npar, dim, ninner, inner[2];
	double full[GRF_MAX_PAR], lo[GRF_MAX_PAR], hi[GRF_MAX_PAR];
	int evaluations;
	unsigned inner_mask;
};

static int
nested_basin_stop(void *c, const double *x, double f)
{
	struct nested *nc = c;

	(void)x;   /* nc->full holds the point of the last evaluation */
	return in_basin(nc->oc, nc->full, f);
}

static int
inner_obj(void *c, const double *x, double *f, double *g)
{
	struct nested *nc = c;
	double th[GRF_MAX_PAR], ll, gr[GRF_MAX_PAR];
	int k;

	memcpy(th, nc->full, sizeof th);
	for (k = 0; k < nc->ninner; k++)
		th[nc->inner[k]] = x[k];
	if (grf_lik_eval_mask(nc->oc->L, th, &ll, gr, nc->inner_mask,
	    &nc->oc->err) != RQ_OK) {
		nc->oc->failed++;
		return 1;
	}
	*f = -ll;
	for (k = 0; k < nc->ninner; k++)
		g[k] = -gr[nc->inner[k]];
	return 0;
}

/* Inner curvature: the (sigma2, nugget) block of the Fisher information,
 * O(n) at the current inner point. */
static int
inner_hess(void *c, const double *x, double *H)
{
	struct nested *nc = c;

	(void)x;
	return grf_lik_fisher_scale(nc->oc->L, H);
}

static int
outer_obj(void *c, const double *x, double *f, double *g)
{
	struct nested *nc = c;
	grf_opt_opts oo = { .maxit = 200, .gtol = INNER_GTOL, .ftol = 1e-15,
	    .maxstep = 2.0, .hess = inner_hess };
	double xi[2], ilo[2], ihi[2], ll, gr[GRF_MAX_PAR];
	grf_opt_result res;
	rq_err e;
	int k;

	for (k = 0; k < nc->dim; k++)
		nc->full[1 + k] = x[k];
	for (k = 0; k < nc->ninner; k++) {
		xi[k] = nc->full[nc->inner[k]];
		ilo[k] = nc->lo[nc->inner[k]];
		ihi[k] = nc->hi[nc->inner[k]];
	}
	if (grf_opt_minimize(nc->ninner, xi, ilo, ihi, inner_obj, nc, &oo, &res,
	    &e) != RQ_OK)
		return 1;
	nc->evaluations += res.evaluations;
	for (k = 0; k < nc->ninner; k++)
		nc->full[nc->inner[k]] = xi[k];
	if (grf_lik_eval(nc->oc->L, nc->full, &ll, gr, &nc->oc->err) != RQ_OK) {
		nc->oc->failed++;
		return 1;
	}
	nc->evaluations++;
	*f = -ll;
	for (k = 0; k < nc->dim; k++)
		g[k] = -gr[1 + k];
	return 0;
}

/* Curvature of the outer problem: the Fisher information of the
 * length-scales with sigma2 and the nugget profiled out (the Schur
 * complement I_oo - I_oi I_ii^-1 I_io of the full information at the
 * current inner optimum), so the outer steps are Fisher scoring. */
static int
outer_hess(void *c, const double *x, double *H)
{
	struct nested *nc = c;
	double F[GRF_MAX_PAR * GRF_MAX_PAR], A[4], Ai[4], det;
	int n = nc->npar, a, b, k, l;
	rq_err e;

	(void)x;
	if (grf_lik_fisher(nc->oc->L, nc->full, F, &e) != RQ_OK)
		return -1;
	for (k = 0; k < nc->ninner; k++)
		for (l = 0; l < nc->ninner; l++)
			A[k * 2 + l] = F[nc->inner[k] * n + nc->inner[l]];
	if (nc->ninner == 1) {
		if (!(A[0] > 0))
			return -1;
		Ai[0] = 1 / A[0];
	} else {
		det = A[0] * A[3] - A[1] * A[2];
		if (!(det > 0))
			return -1;
		Ai[0] = A[3] / det;
		Ai[3] = A[0] / det;
		Ai[1] = -A[1] / det;
		Ai[2] = -A[2] / det;
	}
	for (a = 0; a < nc->dim; a++)
		for (b = 0; b < nc->dim; b++) {
			double v = F[(1 + a) * n + (1 + b)];
			for (k = 0; k < nc->ninner; k++)
				for (l = 0; l < nc->ninner; l++)
					v -= F[(1 + a) * n + nc->inner[k]] *
					    Ai[k * 2 + l] * F[nc->inner[l] * n + (1 + b)];
			H[a * nc->dim + b] = v;
		}
	return 0;
}

/* The variable that moved most over a GRF_OPT_SLOW stop's window. */
static int
ridge_of(const grf_opt_result *res, int n)
{
	int j, b = 0;

	if (res->status != GRF_OPT_SLOW)
		return -1;
	for (j = 1; j < n; j++)
		if (fabs(res->slow_dx[j]) > fabs(res->slow_dx[b]))
			b = j;
	return b;
}

/* Maximises log L over the parameters free in [lo, hi] from x (nested on
 * the Kronecker path); res->evaluations counts likelihood evaluations. */
static int
maximize(struct objctx *oc, int n, double *x, const double *lo,
    const double *hi, double gtol, double ftol, double slow,
    grf_opt_result *res, rq_err *e)
{
	grf_opt_opts oo = { .maxit = 300, .gtol = gtol, .ftol = ftol,
	    .maxstep = OPT_MAXSTEP, .slow_iters = slow > 0 ? SLOW_ITERS : 0,
	    .slow_gain = slow };
	int rc, k;

	if (grf_lik_path(oc->L) == GRF_PATH_KRON) {
		struct nested nc;
		int np = grf_lik_kernel(oc->L)->np;
		double xo[2], olo[2], ohi[2];
		memset(&nc, 0, sizeof nc);
		nc.oc = oc;
		nc.npar = n;
		nc.dim = np - 1;
		nc.inner[nc.ninner++] = 0;
		if (n > np)
			nc.inner[nc.ninner++] = np;
		nc.inner_mask = 1u | (n > np ? 1u << np : 0);
		memcpy(nc.full, x, (size_t)n * sizeof *x);
		memcpy(nc.lo, lo, (size_t)n * sizeof *lo);
		memcpy(nc.hi, hi, (size_t)n * sizeof *hi);
		for (k = 0; k < nc.dim; k++) {
			xo[k] = x[1 + k];
			olo[k] = lo[1 + k];
			ohi[k] = hi[1 + k];
		}
		oo.hess = outer_hess;
		if (oc->nb)
			oo.stop = nested_basin_stop;
		rc = grf_opt_minimize(nc.dim, xo, olo, ohi, outer_obj, &nc, &oo,
		    res, e);
		for (k = 0; k < nc.dim; k++)
			nc.full[1 + k] = xo[k];
		if (rc == RQ_OK) {
			/* the inner values belong to the last evaluation, which
			 * may be a rejected trial: re-solve at the optimum */
			double f, g[2];
			outer_obj(&nc, xo, &f, g);
			res->f = f;
		}
		memcpy(x, nc.full, (size_t)n * sizeof *x);
		res->evaluations = nc.evaluations;
	} else {
		if (oc->fisher)
			oo.hess = dense_hess;
		else if (oc->lazy) {
			oo.hess = lazy_hess;
			oo.hess_lazy = 1;
			oc->kept = oc->extra = 0;
		}
		if (oc->nb)
			oo.stop = basin_stop;
		rc = grf_opt_minimize(n, x, lo, hi, objective, oc, &oo, res, e);
		if (oc->lazy) {
			grf_lik_set_keep(oc->L, 0);
			res->evaluations += oc->extra;
		}
	}
	if (rc == RQ_ECOMPUTE && oc->failed)
		rq_err_set(e, RQ_ECOMPUTE, "%s", oc->err.msg);
	return rc;
}

/* Profile log-likelihood with parameter j fixed at t, warm-started from
 * and updating x. */
static int
profile_at(struct objctx *oc, int n, double *x, const double *lo,
    const double *hi, int j, double t, double *ll, int *evals, rq_err *e)
{
	double plo[GRF_MAX_PAR], phi[GRF_MAX_PAR];
	grf_opt_result res;
	int rc;

	memcpy(plo, lo, (size_t)n * sizeof *lo);
	memcpy(phi, hi, (size_t)n * sizeof *hi);
	plo[j] = phi[j] = t;
	x[j] = t;
	rc = maximize(oc, n, x, plo, phi, PROF_GTOL, PROF_FTOL, PROF_SLOW, &res, e);
	*evals += res.evaluations;
	*ll = -res.f;
	return rc;
}

/* One end (side -1: lower, +1: upper) of the profile 95% interval of
 * ell_d: *end gets the value of ell there, or 0 / INFINITY when the
 * profile stays above the threshold up to the bound (unbounded).  The
 * first trial is the Wald end (1.96 standard errors), then steps double
 * until the threshold is crossed; the crossing is refined by the
 * Illinois variant of regula falsi on the smooth profile. */
static void
profile_end(struct objctx *oc, const grf_fit *r, int d, int side,
    double *end, int *unbounded, int *evals)
{
	int n = r->npar, j = 1 + d, k, last = 0;
	double target = r->loglik - HALF_CHI2_95;
	double xin[GRF_MAX_PAR], xt[GRF_MAX_PAR], tin = r->theta[j];
	double tout = NAN, gin = HALF_CHI2_95, gout = 0, ll, bound, step;
	rq_err e;

	*unbounded = 0;
	memcpy(xin, r->theta, sizeof xin);
	bound = side < 0 ? r->lo[j] : r->hi[j];
	if ((r->unidentified & (1u << j)) && r->theta[j] == bound) {
		/* flat up to the bound it is kept at */
		*unbounded = 1;
		*end = side < 0 ? 0 : INFINITY;
		return;
	}
	step = isfinite(r->se_log[j]) && r->se_log[j] > 0 ?
	    1.96 * r->se_log[j] : log(2.0);
	step = step < PROF_TOL ? PROF_TOL : step > log(10.0) ? log(10.0) : step;
	for (k = 0; k < PROF_MAXEXP; k++, step *= 2) {
		double t = tin + side * step;
		if ((side < 0 && t <= bound) || (side > 0 && t >= bound))
			t = bound;
		memcpy(xt, xin, sizeof xt);
		if (profile_at(oc, n, xt, r->lo, r->hi, j, t, &ll, evals, &e) !=
		    RQ_OK)
			break;
		if (ll < target) {
			tout = t;
			gout = ll - target;
			break;
		}
		tin = t;
		gin = ll - target;
		memcpy(xin, xt, sizeof xin);
		if (t == bound)
			break;
	}
	if (isnan(tout)) {
		*unbounded = 1;
		*end = side < 0 ? 0 : INFINITY;
		return;
	}
	for (k = 0; k < PROF_MAXROOT && fabs(tout - tin) > PROF_TOL; k++) {
		/* regula falsi between g(tin) >= 0 > g(tout); Illinois: halve
		 * the weight of an end kept twice in a row */
		double t = tin + (tout - tin) * gin / (gin - gout), g;
		memcpy(xt, xin, sizeof xt);
		if (profile_at(oc, n, xt, r->lo, r->hi, j, t, &ll, evals, &e) !=
		    RQ_OK)
			break;
		g = ll - target;
		if (fabs(g) < PROF_GTOL_LL) {
			tin = tout = t;
			break;
		}
		if (g >= 0) {
			tin = t;
			gin = g;
			memcpy(xin, xt, sizeof xin);
			if (last == 1)
				gout *= 0.5;
			last = 1;
		} else {
			tout = t;
			gout = g;
			if (last == -1)
				gin *= 0.5;
			last = -1;
		}
	}
	*end = exp(0.5 * (tin + tout));
}

static void
standard_errors(struct objctx *oc, grf_fit *r)
{
	int n = r->npar, fr[GRF_MAX_PAR], nf = 0, a, b;
	double Hs[GRF_MAX_PAR * GRF_MAX_PAR], x[GRF_MAX_PAR];
	double gp[GRF_MAX_PAR], gm[GRF_MAX_PAR], ll, info[GRF_MAX_PAR * GRF_MAX_PAR];
	char name[32];
	rq_err e;

	for (a = 0; a < n; a++) {
		r->se_log[a] = NAN;
		if (!r->on_bound[a])
			fr[nf++] = a;
	}
	if (!nf)
		return;
	for (b = 0; b < nf; b++) {
		memcpy(x, r->theta, sizeof x);
		x[fr[b]] = r->theta[fr[b]] + HESS_H;
		if (grf_lik_eval(oc->L, x, &ll, gp, &e) != RQ_OK)
			goto fail;
		x[fr[b]] = r->theta[fr[b]] - HESS_H;
		if (grf_lik_eval(oc->L, x, &ll, gm, &e) != RQ_OK)
			goto fail;
		r->evaluations += 2;
		for (a = 0; a < nf; a++)
			Hs[a + nf * b] = (gp[fr[a]] - gm[fr[a]]) / (2 * HESS_H);
	}
	for (a = 0; a < nf; a++)
		for (b = 0; b < nf; b++)
			info[a + nf * b] = -0.5 * (Hs[a + nf * b] + Hs[b + nf * a]);
	if (LAPACKE_dpotrf(LAPACK_COL_MAJOR, 'L', nf, info, nf) != 0 ||
	    LAPACKE_dpotri(LAPACK_COL_MAJOR, 'L', nf, info, nf) != 0) {
		warnf(r, "the log-likelihood is not strictly concave at the "
		    "optimum: standard errors undefined (a flat or ridged "
		    "optimum)");
		return;
	}
	for (a = 0; a < nf; a++) {
		double v = info[a + nf * a];
		r->se_log[fr[a]] = v > 0 ? sqrt(v) : NAN;
		if (v > FLAT_SE * FLAT_SE)
			warnf(r, "the optimum is flat in %s (standard error %.3g "
			    "on the log scale): it is poorly identified",
			    a == nf - 1 && r->est_nugget && fr[a] == r->np ?
			    "log_nugget" : grf_kernel_param_name(
			    grf_lik_kernel(oc->L), fr[a], name), sqrt(v));
	}
	return;
fail:
	warnf(r, "standard errors unavailable: %s", e.msg);
}

/* The parallel part of a fit: every start, then every end of every
 * profile interval, is a task; thread t (of nthreads, each with its own
 * likelihood workspace) runs tasks t, t + nthreads, ...  Each task is
 * computed the same way whichever thread runs it, and results are
 * combined in task order, so the fit does not depend on the number of
 * threads.  Threads take the next task from a shared counter. */
struct work {
	const grf_fit_opts *o;
	grf_fit *r;
	int nthreads, ntasks, phase;     /* phase 0: starts, 1: profiles */
	struct objctx *oc;               /* per thread */
	const double *x0, *rlo, *rhi;
	int nwarm;                       /* starts 0 .. nwarm-1: warm[] */
	double warm[GRF_FIT_MAXWARM][GRF_MAX_PAR];
	double *sx;                      /* starts: x, npar each */
	double *bf;                      /* -log L of each start's optimum */
	double *bx, *bfc;                /* the optima found (not stopped) */
	grf_opt_result *sres;
	int *src;
	char (*serr)[256];
	double pend[2 * GRF_MAX_DIM];
	int punb[2 * GRF_MAX_DIM], pev[2 * GRF_MAX_DIM];
	pthread_mutex_t lock;
	int next;
};

struct thread_arg {
	struct work *w;
	int t;
};

static void
run_start(struct work *w, int s, int t)
{
	grf_fit *r = w->r;
	int j, n = r->npar;
	double *x = w->sx + (size_t)s * GRF_MAX_PAR;
	rq_err e2;

	for (j = 0; j < n; j++) {
		double u;
		int sr = s - w->nwarm;     /* the data-driven and random starts */
		if (sr < 0) {
			x[j] = w->warm[s][j];
			continue;
		}
		if (sr == 0) {
			x[j] = w->x0[j];
			continue;
		}
		u = rng_uniform_at(w->o->seed, RNG_STREAM_TAG(1),
		    64 * (uint64_t)sr + (uint64_t)j);
		if (sr % 2 == 0 || (w->rlo[j] < 0 && r->lo[j] == -r->hi[j]))
			x[j] = w->rlo[j] + u * (w->rhi[j] - w->rlo[j]);
		else   /* odd restarts explore the whole box */
			x[j] = r->lo[j] + (0.2 + 0.6 * u) * (r->hi[j] - r->lo[j]);
	}
	w->src[s] = maximize(&w->oc[t], n, x, r->lo, r->hi, OPT_GTOL, OPT_FTOL,
	    0, &w->sres[s], &e2);
	w->bf[s] = w->sres[s].f;
	if (w->src[s] != RQ_OK) {
		snprintf(w->serr[s], sizeof w->serr[s], "%.255s", e2.msg);
		say(w->o, "%s: start %d failed: %s", grf_kind_name(r->kind), s,
		    e2.msg);
	} else
		say(w->o, "%s: start %d: log L %.10g after %d iterations, %d "
		    "evaluations (%s, gradient %.2g)", grf_kind_name(r->kind), s,
		    -w->sres[s].f, w->sres[s].iterations, w->sres[s].evaluations,
		    grf_opt_status_name(w->sres[s].status),
		    w->sres[s].pgnorm);
}

/* The next task to run (a shared counter: the threads take tasks as
 * they come free; which thread runs a task does not change its result). */
static int
next_task(struct work *w)
{
	int k;

	pthread_mutex_lock(&w->lock);
	k = w->next++;
	pthread_mutex_unlock(&w->lock);
	return k;
}

static void *
thread_main(void *arg)
{
	struct thread_arg *a = arg;
	struct work *w = a->w;
	int k;

	while ((k = next_task(w)) < w->ntasks) {
		if (w->phase == 0)
			run_start(w, k, a->t);
		else
			profile_end(&w->oc[a->t], w->r, k / 2, k % 2 ? 1 : -1,
			    &w->pend[k], &w->punb[k], &w->pev[k]);
	}
	return NULL;
}

static int
run_tasks(struct work *w, int ntasks, rq_err *e)
{
	pthread_t th[GRF_FIT_MAXTHREADS];
	struct thread_arg ta[GRF_FIT_MAXTHREADS];
	int t, nt = w->nthreads < ntasks ? w->nthreads : ntasks, started = 0;

	w->ntasks = ntasks;
	w->next = 0;
	if (nt <= 1) {
		ta[0].w = w;
		ta[0].t = 0;
		w->nthreads = 1;
		thread_main(&ta[0]);
		return RQ_OK;
	}
	w->nthreads = nt;
	for (t = 0; t < nt; t++) {
		ta[t].w = w;
		ta[t].t = t;
		if (pthread_create(&th[t], NULL, thread_main, &ta[t]) != 0)
			break;
		started++;
	}
	for (t = 0; t < started; t++)
		pthread_join(th[t], NULL);
	if (started < nt)
		return rq_err_set(e, RQ_ECOMPUTE, "cannot start %d threads", nt);
	return RQ_OK;
}

/* The special cases a kernel contains: matern (nu free) contains
 * matern12, 32 and 52 (nu = 1/2, 3/2, 5/2), nn-full contains nn (a
 * diagonal Cholesky factor).  Returns how many, into sub[]. */
static int
special_cases(grf_kind kind, grf_kind *sub)
{
	if (kind == GRF_MATERN) {
		sub[0] = GRF_M12;
		sub[1] = GRF_M32;
		sub[2] = GRF_M52;
		return 3;
	}
	if (kind == GRF_NN_FULL) {
		sub[0] = GRF_NN;
		return 1;
	}
	return 0;
}

/* The parameters of special-case fit f as a point of the nested kernel
 * (see special_cases) into x. */
static void
embed_special(const grf_fit *f, grf_kind kind, double *x)
{
	int d, m = f->dim + 1, rr, j = 1;

	x[0] = f->theta[0];
	if (kind == GRF_MATERN) {
		static const double nu[3] = { 0.5, 1.5, 2.5 };
		for (d = 0; d < f->dim; d++)
			x[1 + d] = f->theta[1 + d];
		x[1 + f->dim] = log(nu[f->kind - GRF_M12]);
		j = 2 + f->dim;
	} else {   /* nn-full: L = diag(s_0 .. s_dim) */
		for (rr = 0; rr < m; rr++) {
			int c;
			for (c = 0; c < rr; c++)
				x[j++] = 0;
			x[j++] = f->theta[1 + rr];
		}
	}
	if (f->est_nugget)
		x[j] = f->theta[f->np];
}

/* A nested kernel starts first from the best optimum of the special
 * cases it contains (o->nest, or fitted here without profiles), so its
 * optimum is never below theirs. */
static int
nested_start(const grf_data *d, const grf_fit_opts *o, grf_fit *r,
    struct work *w, rq_err *e)
{
	grf_kind sub[3];
	const grf_fit *src[3], *cand[3], *bestf = NULL;
	grf_fit *own = NULL;
	int ns = special_cases(o->kind, sub), k, nc = 0, rc = RQ_OK;

	w->nwarm = 0;
	if (!ns)
		return RQ_OK;
	for (k = 0; k < ns; k++)
		src[k] = NULL;
	/* the fits given: asked for (nest_get) or listed (nest) */
	if (o->nest_get)
		for (k = 0; k < ns; k++)
			cand[nc++] = o->nest_get(o->nest_ctx, sub[k]);
	else
		for (k = 0; k < o->nnest && k < 3; k++)
			cand[nc++] = o->nest[k];
	for (k = 0; k < nc; k++) {
		int i;
		for (i = 0; i < ns; i++)
			if (cand[k] && cand[k]->kind == sub[i] &&
			    cand[k]->est_nugget == o->est_nugget &&
			    cand[k]->mean == o->mean)
				src[i] = cand[k];
	}
	for (k = 0; k < ns; k++) {
		if (!src[k]) {
			grf_fit_opts so = *o;
			if (!own && !(own = calloc(3, sizeof *own)))
				return rq_err_set(e, RQ_ENOMEM, "out of memory");
			so.kind = sub[k];
			so.profile = 0;
			so.nnest = 0;
			say(o, "%s: first the special case %s", grf_kind_name(o->kind),
			    grf_kind_name(sub[k]));
			if (grf_fit_run(d, &so, &own[k], e) != RQ_OK)
				continue;   /* the nested fit goes on without it */
			src[k] = &own[k];
			r->evaluations += own[k].evaluations;
		}
		if (!bestf || src[k]->loglik > bestf->loglik)
			bestf = src[k];
	}
	if (bestf) {
		embed_special(bestf, o->kind, w->warm[0]);
		w->nwarm = 1;
		say(o, "%s: start 0 from the optimum of %s (log L %.10g)",
		    grf_kind_name(o->kind), grf_kind_name(bestf->kind),
		    bestf->loglik);
	}
	free(own);
	return rc;
}

/* Length-scales the data do not identify: on a bound at the optimum
 * (the profile rises or stays flat up to it: the data give no value,
 * e.g. perfectly correlated slices, ell -> infinity), or inside with a Fisher information below 1 / FLAT_SE^2 and a profile
 * at a bound within UNID_DLL of the maximum (then the fit moves there,
 * the other parameters re-optimised).  Each is flagged in
 * r->unidentified (bit j for theta[j]) and kept at its bound. */
static void
unidentified(struct objctx *oc, grf_fit *r)
{
	double g[GRF_MAX_PAR], ll, info[GRF_MAX_PAR * GRF_MAX_PAR];
	int j, n = r->npar, have_info = 0, side;
	rq_err e;

	if (!grf_kernel_stationary(r->kind))
		return;
	if (grf_lik_eval(oc->L, r->theta, &ll, g, &e) != RQ_OK)
		return;
	if (grf_lik_path(oc->L) == GRF_PATH_KRON)
		have_info = grf_lik_fisher(oc->L, r->theta, info, &e) == RQ_OK;
	else
		have_info = grf_lik_fisher_dense(oc->L, info) == 0;
	r->evaluations++;
	for (j = 1; j <= r->dim; j++) {
		double wb = (r->hi[j] - r->lo[j]) * BOUND_EPS;
		int at = r->theta[j] <= r->lo[j] + wb ? -1 :
		    r->theta[j] >= r->hi[j] - wb ? 1 : 0;
		if (at) {
			/* converged on it: the profile rises (or stays flat) up to
			 * the bound, the data give no value */
			r->theta[j] = at < 0 ? r->lo[j] : r->hi[j];
			r->unidentified |= 1u << j;
			continue;
		}
		if (!have_info || !(info[j * n + j] < 1 / (FLAT_SE * FLAT_SE)))
			continue;
		for (side = 1; side >= -1; side -= 2) {
			double x[GRF_MAX_PAR];
			int ev = 0;
			memcpy(x, r->theta, sizeof x);
			if (profile_at(oc, n, x, r->lo, r->hi, j, side < 0 ? r->lo[j] :
			    r->hi[j], &ll, &ev, &e) != RQ_OK) {
				r->evaluations += ev;
				continue;
			}
			r->evaluations += ev;
			if (ll >= r->loglik - UNID_DLL) {
				memcpy(r->theta, x, sizeof x);
				if (ll > r->loglik)
					r->loglik = ll;
				r->unidentified |= 1u << j;
				break;
			}
		}
	}
}

/* The likelihood workspaces of nthreads threads (L[t], oc[t]). */
static int
workspaces(const grf_data *d, const grf_fit_opts *o, int nthreads,
    grf_lik **L, struct objctx *oc, rq_err *e)
{
	int t, rc;

	for (t = 0; t < nthreads; t++) {
		if ((rc = grf_lik_new(&L[t], d, o->kind, o->mean, o->path,
		    o->est_nugget, o->nugget, e)) != RQ_OK)
			return rc;
		oc[t].L = L[t];
		/* dense Fisher scoring where a kernel evaluation costs much
		 * more than the O(npar n^3) information (Matern with nu, nn,
		 * nn-full: K_nu, asin) and n is small enough to keep npar n^2
		 * matrices; for the others an information costs 3 to 4
		 * evaluations with gradient (measured in CPU time, n = 603)
		 * and BFGS is cheaper */
		if (grf_lik_path(L[t]) == GRF_PATH_DENSE && d->n <= FISHER_MAXN &&
		    (fisher_kind(o->kind) || (t == 0 && (polish_kind(o->kind) ||
		    grf_kernel_stationary(o->kind))))) {
			if ((rc = grf_lik_keep_derivatives(L[t], e)) != RQ_OK)
				return rc;
			oc[t].fisher = fisher_kind(o->kind);
			oc[t].lazy_ok = !oc[t].fisher &&
			    grf_kernel_stationary(o->kind);
			/* the polish's workspace and the starts' (lazy, below):
			 * BFGS first, no derivatives written */
			grf_lik_set_keep(L[t], oc[t].fisher);
		}
	}
	return RQ_OK;
}

/* The profile 95% intervals of the length-scales of fit r (every end a
 * task of w, on w->nthreads threads), their warnings, and the jitter
 * the workspaces needed. */
static int
profile_intervals(struct work *w, const grf_data *d, const grf_fit_opts *o,
    grf_fit *r, grf_lik **L, rq_err *e)
{
	static const char axis[3] = { 'x', 'y', 'z' };
	int j, side, t, rc;

	w->phase = 1;
	if ((rc = run_tasks(w, 2 * d->dim, e)) != RQ_OK)
		return rc;
	for (j = 0; j < d->dim; j++) {
		r->ell_lo[j] = w->pend[2 * j];
		r->ell_hi[j] = w->pend[2 * j + 1];
		for (side = 0; side < 2; side++) {
			r->evaluations += w->pev[2 * j + side];
			if (w->punb[2 * j + side])
				warnf(r, "the profile likelihood of ell_%c is "
				    "flat %s the optimum: its 95%% interval is "
				    "unbounded %s (the data do not identify it)",
				    axis[j], side ? "above" : "below",
				    side ? "above" : "below");
		}
		say(o, "%s: profile 95%% interval of ell_%c: %.6g .. %.6g",
		    grf_kind_name(r->kind), axis[j], r->ell_lo[j],
		    r->ell_hi[j]);
	}
	r->profiled = 1;
	for (t = 0; t < w->nthreads; t++)
		if (L[t] && grf_lik_jitter(L[t]) > r->jitter)
			r->jitter = grf_lik_jitter(L[t]);
	return RQ_OK;
}

int
grf_fit_run(const grf_data *d, const grf_fit_opts *o, grf_fit *r, rq_err *e)
{
	struct scales sc;
	struct work w;
	grf_lik *L[GRF_FIT_MAXTHREADS] = { 0 };
	struct objctx oc[GRF_FIT_MAXTHREADS];
	double x0[GRF_MAX_PAR], rlo[GRF_MAX_PAR], rhi[GRF_MAX_PAR];
	double best = -INFINITY;
	int s, j, rc, n, nstart = 1 + o->restarts, t, nthreads;
	char name[32];

	memset(r, 0, sizeof *r);
	memset(&w, 0, sizeof w);
	memset(oc, 0, sizeof oc);
	if (d->n < 3)
		return rq_err_set(e, RQ_EDATA, "%zu distinct point%s: at least 3 "
		    "are needed", d->n, d->n == 1 ? "" : "s");
	if ((rc = data_scales(d, o->mean, &sc, e)) != RQ_OK)
		return rc;
	nthreads = o->threads < 1 ? 1 : o->threads > GRF_FIT_MAXTHREADS ?
	    GRF_FIT_MAXTHREADS : o->threads;
	{
		/* no more workspaces than tasks */
		int maxtasks = o->profile && 2 * d->dim > nstart ? 2 * d->dim :
		    nstart;
		if (nthreads > maxtasks)
			nthreads = maxtasks;
	}
	if ((rc = workspaces(d, o, nthreads, L, oc, e)) != RQ_OK)
		goto out;
	r->kind = o->kind;
	r->mean = o->mean;
	r->dim = d->dim;
	r->n = d->n;
	r->np = grf_lik_kernel(L[0])->np;
	r->npar = n = grf_lik_npar(L[0]);
	r->est_nugget = o->est_nugget;
	r->nbeta = grf_lik_nbeta(L[0]);
	r->path = grf_lik_path(L[0]);
	grf_lik_grid(L[0], &r->nx, &r->ny);
	for (j = 0; j < GRF_MAX_DIM; j++)
		r->ell_lo[j] = r->ell_hi[j] = NAN;
	bounds_and_start(grf_lik_kernel(L[0]), &sc, o->est_nugget, r->lo, r->hi,
	    x0, rlo, rhi);
	say(o, "%s: %zu points, %s path, %d parameters, %d start%s, %d "
	    "thread%s", grf_kind_name(o->kind), d->n, r->path == GRF_PATH_KRON ?
	    "Kronecker" : "dense", n, nstart, nstart > 1 ? "s" : "", nthreads,
	    nthreads > 1 ? "s" : "");
	pthread_mutex_init(&w.lock, NULL);
	w.o = o;
	w.r = r;
	w.nthreads = nthreads;
	w.oc = oc;
	w.x0 = x0;
	w.rlo = rlo;
	w.rhi = rhi;
	if (LATE_NEST(o->kind))
		w.nwarm = 1;   /* provisional: start 0 runs last */
	else if ((rc = nested_start(d, o, r, &w, e)) != RQ_OK)
		goto out;
	nstart += w.nwarm;
	w.sx = malloc((size_t)nstart * GRF_MAX_PAR * sizeof *w.sx);
	w.bx = malloc((size_t)nstart * GRF_MAX_PAR * sizeof *w.bx);
	w.bf = calloc((size_t)nstart, sizeof *w.bf);
	w.bfc = calloc((size_t)nstart, sizeof *w.bfc);
	w.sres = calloc((size_t)nstart, sizeof *w.sres);
	w.src = calloc((size_t)nstart, sizeof *w.src);
	w.serr = calloc((size_t)nstart, sizeof *w.serr);
	if (!w.sx || !w.bx || !w.bf || !w.bfc || !w.sres || !w.src ||
	    !w.serr) {
		rc = rq_err_set(e, RQ_ENOMEM, "out of memory");
		goto out;
	}
	/* The starts run one after another, each evaluation on all the
	 * threads, so that a start can stop in the basin of an earlier one
	 * (the same result for any number of threads). */
	grf_lik_set_threads(L[0], o->threads);
	oc[0].npar = n;
	oc[0].bx = w.bx;
	oc[0].bf = w.bfc;
	/* the starts (on workspace 0 alone, which keeps derivative
	 * matrices) hand over to Fisher scoring where BFGS struggles; the
	 * profile ends, on any thread, do not (with it there, in every
	 * workspace, the ill-posed cases took more evaluations, not fewer) */
	oc[0].lazy = oc[0].lazy_ok;
	for (s = LATE_NEST(o->kind) ? 1 : 0; s < nstart; s++) {
		run_start(&w, s, 0);
		if (w.src[s] == RQ_OK && w.sres[s].status != GRF_OPT_STOPPED) {
			memcpy(w.bx + (size_t)oc[0].nb * GRF_MAX_PAR, w.sx +
			    (size_t)s * GRF_MAX_PAR, GRF_MAX_PAR * sizeof *w.bx);
			w.bfc[oc[0].nb++] = w.sres[s].f;
		}
	}
	if (LATE_NEST(o->kind)) {
		/* start 0 from the special case's optimum, last and not
		 * stopped in a basin (it keeps the kernel above nn) */
		int nb = oc[0].nb;
		if ((rc = nested_start(d, o, r, &w, e)) != RQ_OK)
			goto out;
		oc[0].nb = 0;
		if (w.nwarm)
			run_start(&w, 0, 0);
		else {
			w.src[0] = RQ_ECOMPUTE;
			snprintf(w.serr[0], sizeof w.serr[0], "no fit of the "
			    "special case to start from");
		}
		oc[0].nb = nb;
		w.nwarm = 1;
	}
	oc[0].nb = 0;
	oc[0].lazy = 0;
	grf_lik_set_threads(L[0], 1);
	for (s = 0; s < nstart; s++) {
		r->evaluations += w.sres[s].evaluations;
		r->starts++;
		if (w.src[s] == RQ_OK && -w.sres[s].f > best) {
			best = -w.sres[s].f;
			memcpy(r->theta, w.sx + (size_t)s * GRF_MAX_PAR,
			    sizeof r->theta);
			r->iterations = w.sres[s].iterations;
			r->grad_norm = w.sres[s].pgnorm;
			r->status = w.sres[s].status;
			r->ridge = ridge_of(&w.sres[s], n);
			r->best_start = s;
		}
	}
	if (best == -INFINITY) {
		rc = rq_err_set(e, RQ_ECOMPUTE, "the optimiser failed from every "
		    "start (%s)", w.serr[0]);
		goto out;
	}
	if (polish_kind(o->kind) && grf_lik_path(L[0]) == GRF_PATH_DENSE &&
	    d->n <= FISHER_MAXN) {
		/* Fisher scoring from the best optimum (see fisher_kind) */
		double x[GRF_MAX_PAR];
		grf_opt_result pr;
		rq_err pe;
		memcpy(x, r->theta, sizeof x);
		oc[0].fisher = 1;
		oc[0].nb = 0;
		grf_lik_set_keep(L[0], 1);
		grf_lik_set_threads(L[0], o->threads);
		if (maximize(&oc[0], n, x, r->lo, r->hi, POLISH_GTOL, OPT_FTOL,
		    o->kind == GRF_NN_FULL ? SLOW_GAIN : 0, &pr, &pe) == RQ_OK) {
			r->evaluations += pr.evaluations;
			say(o, "%s: Fisher scoring from start %d: log L %.10g after "
			    "%d iterations (%s, gradient %.2g)", grf_kind_name(o->kind),
			    r->best_start, -pr.f, pr.iterations,
			    grf_opt_status_name(pr.status), pr.pgnorm);
			if (-pr.f >= best) {
				best = -pr.f;
				memcpy(r->theta, x, sizeof r->theta);
				r->iterations += pr.iterations;
				r->grad_norm = pr.pgnorm;
				r->status = pr.status;
				r->ridge = ridge_of(&pr, n);
				r->polished = 1;
			}
		}
		grf_lik_set_threads(L[0], 1);
		oc[0].fisher = 0;
	}
	r->loglik = best;
	unidentified(&oc[0], r);
	/* refresh the state at the optimum */
	if ((rc = grf_lik_eval(L[0], r->theta, &r->loglik, NULL, e)) != RQ_OK)
		goto out;
	grf_lik_beta(L[0], r->beta);
	r->nugget = o->est_nugget ? exp(r->theta[r->np]) : o->nugget;
	for (j = 0; j < n; j++) {
		double wb = (r->hi[j] - r->lo[j]) * BOUND_EPS;
		r->on_bound[j] = r->theta[j] <= r->lo[j] + wb ||
		    r->theta[j] >= r->hi[j] - wb;
		if (r->unidentified & (1u << j))
			warnf(r, "%s is not identified by the data: its profile "
			    "likelihood is flat up to its %s bound (%.6g), where it is "
			    "kept", grf_kernel_param_name(grf_lik_kernel(L[0]), j,
			    name), r->theta[j] <= r->lo[j] + wb ? "lower" : "upper",
			    exp(r->theta[j]));
		else if (r->on_bound[j])
			warnf(r, "%s is on its %s bound (%.6g)", j == r->np ?
			    "log_nugget" : grf_kernel_param_name(grf_lik_kernel(L[0]),
			    j, name), r->theta[j] <= r->lo[j] + wb ? "lower" : "upper",
			    r->theta[j]);
	}
	if (r->status == GRF_OPT_MAXIT)
		warnf(r, "the optimiser stopped at its iteration limit (gradient "
		    "%.3g)", r->grad_norm);
	if (r->status == GRF_OPT_SLOW && r->grad_norm >= OPT_GTOL)
		warnf(r, "the optimiser stopped on a flat ridge (log L rose by less "
		    "than %g over its last %d iterations, gradient %.3g, %s moving "
		    "most): its top may lie at a bound or at infinity", SLOW_GAIN,
		    SLOW_ITERS, r->grad_norm, r->ridge == r->np ? "log_nugget" :
		    grf_kernel_param_name(grf_lik_kernel(L[0]), r->ridge, name));
	r->kparams = n + r->nbeta;
	r->aic = 2 * r->kparams - 2 * r->loglik;
	r->bic = r->kparams * log((double)d->n) - 2 * r->loglik;
	if ((rc = grf_lik_loo(L[0], r->theta, &r->loo, e)) != RQ_OK)
		goto out;
	standard_errors(&oc[0], r);
	w.nthreads = nthreads;
	if (o->profile && grf_kernel_stationary(o->kind) &&
	    (rc = profile_intervals(&w, d, o, r, L, e)) != RQ_OK)
		goto out;
	for (t = 0; t < nthreads; t++)
		if (grf_lik_jitter(L[t]) > r->jitter)
			r->jitter = grf_lik_jitter(L[t]);
	if (r->jitter > 0)
		warnf(r, "the covariance needed a diagonal jitter of up to %.3g to "
		    "be factorised", r->jitter);
	rc = RQ_OK;
out:
	for (t = 0; t < GRF_FIT_MAXTHREADS; t++)
		grf_lik_free(L[t]);
	free(w.sx);
	free(w.bx);
	free(w.bf);
	free(w.bfc);
	free(w.sres);
	free(w.src);
	free(w.serr);
	pthread_mutex_destroy(&w.lock);
	return rc;
}

/* grf_fit_profiles: see grf_fit.h. */
int
grf_fit_profiles(const grf_data *d, const grf_fit_opts *o, grf_fit *r,
    rq_err *e)
{
	struct work w;
	grf_lik *L[GRF_FIT_MAXTHREADS] = { 0 };
	struct objctx oc[GRF_FIT_MAXTHREADS];
	grf_fit_opts po = *o;
	double jit = r->jitter;
	int t, rc, nthreads;

	if (r->profiled || !grf_kernel_stationary(r->kind))
		return RQ_OK;
	po.kind = r->kind;
	po.mean = r->mean;
	po.path = r->path;
	po.est_nugget = r->est_nugget;
	memset(&w, 0, sizeof w);
	memset(oc, 0, sizeof oc);
	nthreads = o->threads < 1 ? 1 : o->threads > GRF_FIT_MAXTHREADS ?
	    GRF_FIT_MAXTHREADS : o->threads;
	if (nthreads > 2 * d->dim)
		nthreads = 2 * d->dim;
	pthread_mutex_init(&w.lock, NULL);
	w.o = &po;
	w.r = r;
	w.oc = oc;
	w.nthreads = nthreads;
	for (t = 0; t < nthreads; t++)
		oc[t].npar = r->npar;
	if ((rc = workspaces(d, &po, nthreads, L, oc, e)) == RQ_OK)
		rc = profile_intervals(&w, d, &po, r, L, e);
	if (rc == RQ_OK && jit == 0 && r->jitter > 0)
		warnf(r, "the covariance needed a diagonal jitter of up to %.3g "
		    "to be factorised", r->jitter);
	for (t = 0; t < GRF_FIT_MAXTHREADS; t++)
		grf_lik_free(L[t]);
	pthread_mutex_destroy(&w.lock);
	return rc;
}

double
grf_fit_sigma2(const grf_fit *r, double *se)
{
	double v = exp(r->theta[0]);

	if (se)
		*se = v * r->se_log[0];
	return v;
}

double
grf_fit_ell(const grf_fit *r, int d, double *se)
{
	double v = exp(r->theta[1 + d]);

	if (se)
		*se = v * r->se_log[1 + d];
	return v;
}

double
grf_fit_nu(const grf_fit *r, double *se)
{
	double v = exp(r->theta[1 + r->dim]);

	if (se)
		*se = v * r->se_log[1 + r->dim];
	return v;
}

int
grf_fit_model(const grf_fit *r, const grf_data *d, grf_model *m, rq_err *e)
{
	memset(m, 0, sizeof *m);
	m->kind = r->kind;
	m->dim = r->dim;
	m->mean = r->mean;
	grf_model_set_theta(m, r->theta);
	m->nugget = r->nugget;
	m->nbeta = r->nbeta;
	memcpy(m->beta, r->beta, sizeof m->beta);
	m->data.n = d->n;
	m->data.dim = d->dim;
	m->data.x = malloc(d->n * (size_t)d->dim * sizeof *d->x);
	m->data.y = malloc(d->n * sizeof *d->y);
	if (!m->data.x || !m->data.y) {
		grf_model_free(m);
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	}
	memcpy(m->data.x, d->x, d->n * (size_t)d->dim * sizeof *d->x);
	memcpy(m->data.y, d->y, d->n * sizeof *d->y);
	return RQ_OK;
}


int
grf_fit_report(const grf_fit *r, const grf_fit_opts *o, double unit,
    const char *unit_name, kv_list *meta, rq_err *e)
{
	char buf[1024];
	double v[GRF_MAX_DIM], se;
	int d, rc;

	grf_fit_sigma2(r, &se);
	csvio_fmt_double(buf, se);
	if ((rc = kv_set(meta, "sigma2_se", buf, e)))
		return rc;
	if (grf_kernel_stationary(r->kind)) {
		for (d = 0; d < r->dim; d++)
			grf_fit_ell(r, d, &v[d]);
		csvio_fmt_list(buf, sizeof buf, v, r->dim);
		if ((rc = kv_set(meta, "ell_se", buf, e)))
			return rc;
		if (r->profiled) {
			csvio_fmt_list(buf, sizeof buf, r->ell_lo, r->dim);
			if ((rc = kv_set(meta, "ell_lo", buf, e)))
				return rc;
			csvio_fmt_list(buf, sizeof buf, r->ell_hi, r->dim);
			if ((rc = kv_set(meta, "ell_hi", buf, e)))
				return rc;
		}
		if (r->kind == GRF_MATERN) {
			grf_fit_nu(r, &se);
			csvio_fmt_double(buf, se);
			if ((rc = kv_set(meta, "nu_se", buf, e)))
				return rc;
		}
		if (r->kind == GRF_SE || r->kind == GRF_OU) {
			for (d = 0; d < r->dim; d++) {
				double l = grf_fit_ell(r, d, NULL) / unit;
				v[d] = r->kind == GRF_SE ? 2 * l * l : l;
			}
			csvio_fmt_list(buf, sizeof buf, v, r->dim);
			if ((rc = kv_set(meta, "theta_paper", buf, e)) ||
			    (rc = kv_setf(meta, e, "theta_paper_units", "%s%s",
			    unit_name, r->kind == GRF_SE ? "^2" : "")))
				return rc;
		}
	}
	if (r->kind == GRF_NN || r->kind == GRF_NN_FULL) {
		/* natural scale: log-parameters by the delta method, the
		 * off-diagonal Cholesky entries as they are */
		double v2[GRF_MAX_KPAR];
		int m = r->dim + 1, rr, cc, k = 0;
		for (rr = 0; rr < m; rr++)
			for (cc = 0; cc <= (r->kind == GRF_NN ? 0 : rr); cc++, k++) {
				int logp = r->kind == GRF_NN || rr == cc;
				v2[k] = (logp ? exp(r->theta[1 + k]) : 1) *
				    r->se_log[1 + k];
			}
		csvio_fmt_list(buf, sizeof buf, v2, k);
		if ((rc = kv_set(meta, r->kind == GRF_NN ? "nn_sigma_se" :
		    "nn_chol_se", buf, e)))
			return rc;
	}
	if (r->est_nugget) {
		csvio_fmt_double(buf, r->nugget * r->se_log[r->np]);
		if ((rc = kv_set(meta, "nugget_se", buf, e)))
			return rc;
	}
	if ((rc = kv_set(meta, "nugget_estimated", r->est_nugget ? "yes" :
	    "no", e)))
		return rc;
	csvio_fmt_double(buf, r->loglik);
	if ((rc = kv_set(meta, "loglik", buf, e)))
		return rc;
	csvio_fmt_double(buf, r->aic);
	if ((rc = kv_set(meta, "aic", buf, e)))
		return rc;
	csvio_fmt_double(buf, r->bic);
	if ((rc = kv_set(meta, "bic", buf, e)))
		return rc;
	csvio_fmt_double(buf, r->loo);
	if ((rc = kv_set(meta, "loo", buf, e)) ||
	    (rc = kv_setf(meta, e, "n", "%zu", r->n)) ||
	    (rc = kv_setf(meta, e, "n_params", "%d", r->kparams)) ||
	    (rc = kv_set(meta, "optimizer", r->path == GRF_PATH_DENSE &&
	    r->n <= FISHER_MAXN && fisher_kind(r->kind) ? "projected Fisher scoring with a secant "
	    "correction, box bounds, log-parameters" : r->polished ?
	    "projected BFGS, then Fisher scoring from the best optimum, box "
	    "bounds, log-parameters" : "projected BFGS, box "
	    "bounds, log-parameters", e)) ||
	    (rc = kv_setf(meta, e, "iterations", "%d", r->iterations)) ||
	    (rc = kv_setf(meta, e, "evaluations", "%d", r->evaluations)) ||
	    (rc = kv_setf(meta, e, "grad_norm", "%.3g", r->grad_norm)) ||
	    (rc = kv_set(meta, "stop", grf_opt_status_name(r->status), e)) ||
	    (rc = kv_setf(meta, e, "starts", "%d", r->starts)) ||
	    (rc = kv_setf(meta, e, "best_start", "%d", r->best_start)) ||
	    (rc = kv_setf(meta, e, "seed", "%llu",
	    (unsigned long long)o->seed)))
		return rc;
	if (r->path == GRF_PATH_KRON)
		rc = kv_setf(meta, e, "path", "kronecker %zux%zu", r->nx, r->ny);
	else
		rc = kv_set(meta, "path", "dense", e);
	if (rc)
		return rc;
	csvio_fmt_double(buf, r->jitter);
	if ((rc = kv_set(meta, "jitter", buf, e)))
		return rc;
	if (r->unidentified) {
		/* the natural names: ell_y for log_ell_y */
		grf_kernel k;
		char nm[32];
		size_t len = 0;
		int j;
		grf_kernel_init(&k, r->kind, r->dim);
		buf[0] = '\0';
		for (j = 0; j < r->npar && j < 32; j++)
			if (r->unidentified & (1u << j)) {
				const char *p = grf_kernel_param_name(&k, j, nm);
				if (strncmp(p, "log_", 4) == 0)
					p += 4;
				len += (size_t)snprintf(buf + len, sizeof buf - len, "%s%s",
				    len ? "," : "", p);
			}
		if ((rc = kv_set(meta, "unidentified", buf, e)))
			return rc;
	}
	if (r->warnings[0] && (rc = kv_set(meta, "warnings", r->warnings, e)))
		return rc;
	return kv_set(meta, "units", "m", e);
}
