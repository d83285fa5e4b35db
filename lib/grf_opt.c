/*
 * grf_opt.c — projected BFGS with box bounds (see grf_opt.h).
 * The inverse-Hessian approximation is dense (n <= GRF_OPT_MAXN), scaled
 * before the first update by s'y / y'y (Nocedal & Wright, "Numerical
 * Optimization", 2nd ed., eq. 6.20), updated by eq. 6.17 when the
 * curvature condition s'y > 0 holds, and reset to the identity when it
 * stops giving descent directions.
 */
#include "grf_opt.h"

#include <math.h>
#include <string.h>

#define ARMIJO_C1 1e-4     /* sufficient decrease */
#define LS_MAXHALF 40      /* step halvings per line search */
#define FTOL_STALL 3       /* iterations of no decrease to stop */
#define CURV_EPS 1e-12     /* s'y must exceed this * |s| |y| to update */
#define LM_LAMBDA0 1e-4    /* first damping, relative to the curvature */
#define LM_TRIES 12        /* damping increases (x10 each) */
#define GRF_OPT_SLOW_MAXW 64  /* the longest slow_iters window */

const char *
grf_opt_status_name(grf_opt_status s)
{
	switch (s) {
	case GRF_OPT_GTOL: return "gradient tolerance";
	case GRF_OPT_FTOL: return "no further decrease";
	case GRF_OPT_MAXIT: return "iteration limit";
	case GRF_OPT_LINESEARCH: return "line search failed";
	case GRF_OPT_STOPPED: return "in a basin already found";
	case GRF_OPT_SLOW: return "progress too slow";
	}
	return "?";
}

static double
clampd(double v, double lo, double hi)
{
	return v < lo ? lo : v > hi ? hi : v;
}

/* Free variables: not fixed, not on a bound with the gradient pushing
 * outward.  Returns the largest projected-gradient entry. */
static double
free_set(int n, const double *x, const double *g, const double *lo,
    const double *hi, int *fr)
{
	double pg = 0;
	int i;

	for (i = 0; i < n; i++) {
		fr[i] = !(lo[i] == hi[i] || (x[i] <= lo[i] && g[i] > 0) ||
		    (x[i] >= hi[i] && g[i] < 0));
		if (fr[i] && fabs(g[i]) > pg)
			pg = fabs(g[i]);
	}
	return pg;
}

/* d = -(A_ff + lambda I)^-1 g_f for the free variables (Cholesky of the
 * free block of the symmetric A, plus lambda on its diagonal); 0 on
 * success, -1 if not positive definite. */
static int
damped_step(int n, const double *A, double lambda, const double *g,
    const int *fr, double *d)
{
	double C[GRF_OPT_MAXN * GRF_OPT_MAXN], b[GRF_OPT_MAXN];
	int idx[GRF_OPT_MAXN], m = 0, i, j, k;

	for (i = 0; i < n; i++)
		if (fr[i])
			idx[m++] = i;
	for (i = 0; i < m; i++) {
		b[i] = -g[idx[i]];
		for (j = 0; j < m; j++)
			C[i * m + j] = A[idx[i] * n + idx[j]];
		C[i * m + i] += lambda;
	}
	/* in-place Cholesky C = L L' (lower) */
	for (j = 0; j < m; j++) {
		double s = C[j * m + j];
		for (k = 0; k < j; k++)
			s -= C[j * m + k] * C[j * m + k];
		if (!(s > 0))
			return -1;
		C[j * m + j] = sqrt(s);
		for (i = j + 1; i < m; i++) {
			double t = C[i * m + j];
			for (k = 0; k < j; k++)
				t -= C[i * m + k] * C[j * m + k];
			C[i * m + j] = t / C[j * m + j];
		}
	}
	for (i = 0; i < m; i++) {        /* L y = b */
		for (k = 0; k < i; k++)
			b[i] -= C[i * m + k] * b[k];
		b[i] /= C[i * m + i];
	}
	for (i = m - 1; i >= 0; i--) {   /* L' x = y */
		for (k = i + 1; k < m; k++)
			b[i] -= C[k * m + i] * b[k];
		b[i] /= C[i * m + i];
	}
	for (i = 0; i < n; i++)
		d[i] = 0;
	for (i = 0; i < m; i++)
		d[idx[i]] = b[i];
	return 0;
}

/* The Newton / Fisher step, Levenberg-Marquardt damped until no
 * variable moves more than maxstep: where the curvature of one direction
 * is tiny (a flat likelihood) the plain step is huge there, and scaling
 * the whole step down would stall the well-determined directions. */
static int
newton_step(int n, const double *A, const double *g, const int *fr,
    double maxstep, double *d)
{
	double lambda = 0, dmax, amax = 0;
	int i, k;

	for (i = 0; i < n; i++)
		if (fr[i] && fabs(A[i * n + i]) > amax)
			amax = fabs(A[i * n + i]);
	for (k = 0; k < LM_TRIES; k++) {
		if (damped_step(n, A, lambda, g, fr, d) != 0)
			return -1;
		for (dmax = 0, i = 0; i < n; i++)
			if (fabs(d[i]) > dmax)
				dmax = fabs(d[i]);
		if (dmax <= maxstep)
			return 0;
		lambda = lambda ? 10 * lambda : LM_LAMBDA0 * amax;
	}
	return -1;
}

/* The curvature callback's matrix B (at the new point) made to satisfy
 * the secant condition of the last step, B s = y, by one direct BFGS
 * update (Nocedal & Wright eq. 6.19): B += y y' / y's - B s s' B / s'Bs.
 * The expected information alone converges only linearly where it
 * differs from the observed one (a misspecified model, real data); the
 * update restores the curvature seen along the step, at no cost. */
static void
bfgs_direct(int n, double *B, const double *s, const double *y)
{
	double Bs[GRF_OPT_MAXN], sBs = 0, sy = 0;
	int i, j;

	for (i = 0; i < n; i++) {
		Bs[i] = 0;
		for (j = 0; j < n; j++)
			Bs[i] += B[i * n + j] * s[j];
		sBs += s[i] * Bs[i];
		sy += s[i] * y[i];
	}
	if (!(sy > 1e-12) || !(sBs > 0))
		return;
	for (i = 0; i < n; i++)
		for (j = 0; j < n; j++)
			B[i * n + j] += y[i] * y[j] / sy - Bs[i] * Bs[j] / sBs;
}

static void
identity(int n, double *H)
{
	int i;

	memset(H, 0, (size_t)n * n * sizeof *H);
	for (i = 0; i < n; i++)
		H[i * n + i] = 1;
}

int
grf_opt_minimize(int n, double *x, const double *lo, const double *hi,
    grf_opt_fn fn, void *ctx, const grf_opt_opts *opts,
    grf_opt_result *res, rq_err *e)
{
	grf_opt_opts o = { 200, 1e-6, 1e-12, 2.0, NULL, NULL, NULL, 0, 0, 0 };
	/* the last slow_iters + 1 iterates and their f (ring buffers) */
	double hx[(GRF_OPT_SLOW_MAXW + 1) * GRF_OPT_MAXN];
	double hf[GRF_OPT_SLOW_MAXW + 1];
	double Hx[GRF_OPT_MAXN * GRF_OPT_MAXN], Fx[GRF_OPT_MAXN * GRF_OPT_MAXN];
	int have_hx = 0, use_hess, struggle = 0;
	double H[GRF_OPT_MAXN * GRF_OPT_MAXN], g[GRF_OPT_MAXN], d[GRF_OPT_MAXN];
	double xt[GRF_OPT_MAXN], gt[GRF_OPT_MAXN], s[GRF_OPT_MAXN], y[GRF_OPT_MAXN];
	double f, ft = 0;
	int fr[GRF_OPT_MAXN], i, j, it, stall = 0, scaled = 0;

	if (n < 1 || n > GRF_OPT_MAXN)
		return rq_err_set(e, RQ_EARG, "optimiser: %d variables", n);
	if (opts) {
		o = *opts;
		if (o.maxit <= 0)
			o.maxit = 200;
		if (o.gtol <= 0)
			o.gtol = 1e-6;
		if (o.ftol <= 0)
			o.ftol = 1e-12;
		if (o.maxstep <= 0)
			o.maxstep = 2.0;
		if (o.slow_iters > GRF_OPT_SLOW_MAXW)
			o.slow_iters = GRF_OPT_SLOW_MAXW;
	}
	memset(res, 0, sizeof *res);
	for (i = 0; i < n; i++)
		x[i] = clampd(x[i], lo[i], hi[i]);
	if (fn(ctx, x, &f, g) != 0 || !isfinite(f))
		return rq_err_set(e, RQ_ECOMPUTE, "the objective cannot be "
		    "evaluated at the starting point");
	res->evaluations = 1;
	memcpy(hx, x, (size_t)n * sizeof *x);
	hf[0] = f;
	identity(n, H);
	use_hess = o.hess && !o.hess_lazy;
	if (use_hess) {
		have_hx = o.hess(ctx, x, Fx) == 0;
		memcpy(Hx, Fx, sizeof Hx);
	}
	for (it = 0; it < o.maxit; it++) {
		double pg = free_set(n, x, g, lo, hi, fr), gd = 0, dmax = 0, t;
		int k, ok = 0, tries;

		res->pgnorm = pg;
		if (pg < o.gtol) {
			res->status = GRF_OPT_GTOL;
			goto done;
		}
		for (tries = 0; tries < 2 && !ok; tries++) {
			if (tries == 0 && have_hx && (newton_step(n, Hx, g, fr,
			    o.maxstep, d) == 0 || newton_step(n, Fx, g, fr,
			    o.maxstep, d) == 0))
				;   /* d = -Hx_ff^-1 g_f */
			else    /* d = -H_ff g_f */
			for (i = 0; i < n; i++) {
				d[i] = 0;
				if (!fr[i])
					continue;
				for (j = 0; j < n; j++)
					if (fr[j])
						d[i] -= H[i * n + j] * g[j];
			}
			gd = 0;
			dmax = 0;
			for (i = 0; i < n; i++) {
				gd += g[i] * d[i];
				if (fabs(d[i]) > dmax)
					dmax = fabs(d[i]);
			}
			/* a Newton / Fisher step predicts the remaining decrease
			 * -g'd/2: stop when it is negligible */
			if (tries == 0 && have_hx && gd < 0 && -0.5 * gd <=
			    o.ftol * fmax(1.0, fabs(f))) {
				res->status = GRF_OPT_FTOL;
				goto done;
			}
			if (!(gd < 0)) {
				identity(n, H);
				scaled = 0;
				continue;
			}
			t = dmax > o.maxstep ? o.maxstep / dmax : 1.0;
			for (k = 0; k < LS_MAXHALF; k++, t *= 0.5) {
				double dec = 0;
				for (i = 0; i < n; i++) {
					xt[i] = clampd(x[i] + t * d[i], lo[i], hi[i]);
					dec += g[i] * (xt[i] - x[i]);
				}
				res->evaluations++;
				if (fn(ctx, xt, &ft, gt) == 0 && isfinite(ft) &&
				    ft <= f + ARMIJO_C1 * dec) {
					ok = 1;
					break;
				}
			}
			if (!ok) {
				/* retry once along the steepest descent */
				identity(n, H);
				scaled = 0;
			}
		}
		if (!ok) {
			res->status = GRF_OPT_LINESEARCH;
			goto done;
		}
		{
			double sy = 0, yy = 0, ss = 0;
			for (i = 0; i < n; i++) {
				s[i] = xt[i] - x[i];
				y[i] = gt[i] - g[i];
				sy += s[i] * y[i];
				yy += y[i] * y[i];
				ss += s[i] * s[i];
			}
			if (sy > CURV_EPS * sqrt(ss * yy)) {
				double rho = 1 / sy, Hy[GRF_OPT_MAXN], yHy = 0;
				if (!scaled) {
					identity(n, H);
					for (i = 0; i < n; i++)
						H[i * n + i] = sy / yy;
					scaled = 1;
				}
				for (i = 0; i < n; i++) {
					Hy[i] = 0;
					for (j = 0; j < n; j++)
						Hy[i] += H[i * n + j] * y[j];
					yHy += y[i] * Hy[i];
				}
				/* H += rho^2 (yHy + sy) s s' - rho (Hy s' + s Hy') */
				for (i = 0; i < n; i++)
					for (j = 0; j < n; j++)
						H[i * n + j] += rho * rho * (yHy + sy) *
						    s[i] * s[j] - rho * (Hy[i] * s[j] +
						    s[i] * Hy[j]);
			}
		}
		if (fabs(f - ft) <= o.ftol * fmax(1.0, fabs(f)))
			stall++;
		else
			stall = 0;
		memcpy(x, xt, (size_t)n * sizeof *x);
		memcpy(g, gt, (size_t)n * sizeof *g);
		f = ft;
		if (o.hess && !use_hess) {
			/* lazy: BFGS until its line searches keep cutting the
			 * step (a narrow curved valley it zig-zags in) */
			struggle = k >= 3 || tries >= 2 ? struggle + 1 : 0;
			use_hess = struggle >= GRF_OPT_STRUGGLE;
		}
		if (use_hess) {
			have_hx = o.hess(ctx, x, Fx) == 0;
			memcpy(Hx, Fx, sizeof Hx);
			if (have_hx)
				bfgs_direct(n, Hx, s, y);
		}
		res->iterations = it + 1;
		if (o.progress)
			o.progress(ctx, it + 1, f, free_set(n, x, g, lo, hi, fr));
		if (o.stop && o.stop(ctx, x, f)) {
			res->status = GRF_OPT_STOPPED;
			goto done;
		}
		if (stall >= FTOL_STALL) {
			res->status = GRF_OPT_FTOL;
			goto done;
		}
		if (o.slow_iters > 0) {
			/* iterate k = it + 1 goes to slot k % w; iterate
			 * k - slow_iters is in slot (k + 1) % w */
			int w = o.slow_iters + 1, old = (it + 2) % w;
			if (it + 1 >= o.slow_iters && hf[old] - f < o.slow_gain) {
				for (i = 0; i < n; i++)
					res->slow_dx[i] = x[i] - hx[old * n + i];
				res->status = GRF_OPT_SLOW;
				goto done;
			}
			memcpy(hx + ((it + 1) % w) * n, x, (size_t)n * sizeof *x);
			hf[(it + 1) % w] = f;
		}
	}
	res->status = GRF_OPT_MAXIT;
done:
	res->f = f;
	res->pgnorm = free_set(n, x, g, lo, hi, fr);
	return RQ_OK;
}
