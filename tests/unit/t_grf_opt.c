/*
 * t_grf_opt.c — the bound-constrained quasi-Newton minimiser: an
 * unconstrained quadratic (exact minimiser), a quadratic whose minimiser
 * lies outside the box (KKT conditions: zero gradient on free variables,
 * outward gradient on active ones), Rosenbrock from the classic start
 * with and without a bound through the valley, fixed variables
 * (lo == hi), an objective that fails in part of the domain, and a
 * ridge whose infimum lies at infinity (the slow-decrease stop).
 */
#include <math.h>
#include <string.h>

#include "grf_opt.h"
#include "tap.h"

static const double A3[9] = { 4, 1, 0.5, 1, 3, 0.2, 0.5, 0.2, 2 };
static const double C3[3] = { 1, -2, 0.5 };

static int
quad(void *ctx, const double *x, double *f, double *g)
{
	int i, j;

	(void)ctx;
	*f = 0;
	for (i = 0; i < 3; i++) {
		g[i] = 0;
		for (j = 0; j < 3; j++)
			g[i] += A3[i * 3 + j] * (x[j] - C3[j]);
		*f += 0.5 * (x[i] - C3[i]) * g[i];
	}
	return 0;
}

static int
rosen(void *ctx, const double *x, double *f, double *g)
{
	double a = x[1] - x[0] * x[0], b = 1 - x[0];

	(void)ctx;
	*f = 100 * a * a + b * b;
	g[0] = -400 * a * x[0] - 2 * b;
	g[1] = 200 * a;
	return 0;
}

/* (x - 3)^2 + (y + 1)^2, undefined (fails) for x > 5 */
static int
partial(void *ctx, const double *x, double *f, double *g)
{
	(void)ctx;
	if (x[0] > 5)
		return 1;
	*f = (x[0] - 3) * (x[0] - 3) + (x[1] + 1) * (x[1] + 1);
	g[0] = 2 * (x[0] - 3);
	g[1] = 2 * (x[1] + 1);
	return 0;
}

/* (y - 0.5)^2 - 1e-3 log(1 + x): no minimum, f falls ever more slowly
 * along x (gradient 1e-3 / (1 + x)) */
static int
ridge(void *ctx, const double *x, double *f, double *g)
{
	(void)ctx;
	if (x[0] <= -1)
		return 1;
	*f = (x[1] - 0.5) * (x[1] - 0.5) - 1e-3 * log1p(x[0]);
	g[0] = -1e-3 / (1 + x[0]);
	g[1] = 2 * (x[1] - 0.5);
	return 0;
}

/* |x - 1|^P + 100 |y - x|^P, P = 1.01: a valley whose curvature grows
 * without bound towards its floor and minimum, so that BFGS's steps
 * overshoot and its line searches keep cutting them; and its Hessian
 * (a curvature callback), counting its calls */
#define KINK_P 1.01
static int hess_calls;

static int
kink(void *ctx, const double *x, double *f, double *g)
{
	double u = x[0] - 1, v = x[1] - x[0];
	double du = KINK_P * pow(fabs(u), KINK_P - 1) * (u > 0 ? 1 : -1);
	double dv = 100 * KINK_P * pow(fabs(v), KINK_P - 1) * (v > 0 ? 1 : -1);

	(void)ctx;
	*f = pow(fabs(u), KINK_P) + 100 * pow(fabs(v), KINK_P);
	g[0] = du - dv;
	g[1] = dv;
	return 0;
}

static int
kink_hess(void *ctx, const double *x, double *H)
{
	double u = fabs(x[0] - 1), v = fabs(x[1] - x[0]);
	double hu = KINK_P * (KINK_P - 1) * pow(u, KINK_P - 2);
	double hv = 100 * KINK_P * (KINK_P - 1) * pow(v, KINK_P - 2);

	(void)ctx;
	hess_calls++;
	if (!(u > 0 && v > 0 && isfinite(hu) && isfinite(hv)))
		return -1;
	H[0] = hu + hv;
	H[1] = H[2] = -hv;
	H[3] = hv;
	return 0;
}

static int
quad_hess(void *ctx, const double *x, double *H)
{
	(void)ctx;
	(void)x;
	hess_calls++;
	memcpy(H, A3, sizeof A3);
	return 0;
}

int
main(void)
{
	double lo[3] = { -10, -10, -10 }, hi[3] = { 10, 10, 10 };
	double x[3] = { 5, 5, 5 }, g[3], f;
	grf_opt_result r;
	rq_err e;
	int i;

	{
		grf_opt_opts o = { .maxit = 100, .gtol = 1e-10, .ftol = 1e-15 };
		grf_opt_minimize(3, x, lo, hi, quad, NULL, &o, &r, &e);
	}
	/* |x - c| <= |g| / lambda_min(A) < 1e-10 / 1.5 */
	OK(fabs(x[0] - 1) < 1e-9 && fabs(x[1] + 2) < 1e-9 &&
	    fabs(x[2] - 0.5) < 1e-9 && r.status == GRF_OPT_GTOL,
	    "quadratic: the exact minimiser (%d iterations, %s)", r.iterations,
	    grf_opt_status_name(r.status));

	/* box excludes the minimiser: x0 <= 0, x1 >= -1 */
	hi[0] = 0;
	lo[1] = -1;
	x[0] = x[1] = x[2] = -0.5;
	grf_opt_minimize(3, x, lo, hi, quad, NULL, NULL, &r, &e);
	quad(NULL, x, &f, g);
	{
		int kkt = 1;
		for (i = 0; i < 3; i++) {
			if (x[i] <= lo[i])
				kkt &= g[i] >= -1e-6;
			else if (x[i] >= hi[i])
				kkt &= g[i] <= 1e-6;
			else
				kkt &= fabs(g[i]) < 1e-6;
		}
		OK(kkt && x[0] == 0 && x[1] == -1, "bounded quadratic: KKT "
		    "conditions hold with x0, x1 on their bounds (x = %.6g %.6g "
		    "%.6g)", x[0], x[1], x[2]);
	}

	{
		double lr[2] = { -5, -5 }, hr[2] = { 5, 5 }, z[2] = { -1.2, 1 };
		grf_opt_opts o = { .maxit = 500, .gtol = 1e-9, .ftol = 1e-15 };
		grf_opt_minimize(2, z, lr, hr, rosen, NULL, &o, &r, &e);
		OK(fabs(z[0] - 1) < 1e-6 && fabs(z[1] - 1) < 1e-6,
		    "Rosenbrock from (-1.2, 1): (1, 1) (%d iterations, %d "
		    "evaluations)", r.iterations, r.evaluations);
		hr[0] = 0.5;
		z[0] = -1.2;
		z[1] = 1;
		grf_opt_minimize(2, z, lr, hr, rosen, NULL, &o, &r, &e);
		rosen(NULL, z, &f, g);
		OK(z[0] == 0.5 && fabs(z[1] - 0.25) < 1e-6 && g[0] < 0,
		    "Rosenbrock with x <= 0.5: (0.5, 0.25) on the bound (got %.8g, "
		    "%.8g)", z[0], z[1]);
	}

	/* a fixed variable */
	lo[0] = hi[0] = 0.25;
	lo[1] = -10;
	x[0] = 0.25;
	x[1] = x[2] = 3;
	grf_opt_minimize(3, x, lo, hi, quad, NULL, NULL, &r, &e);
	quad(NULL, x, &f, g);
	OK(x[0] == 0.25 && fabs(g[1]) < 1e-6 && fabs(g[2]) < 1e-6,
	    "lo == hi holds a variable fixed; the others are optimal");

	{
		double lp[2] = { -10, -10 }, hp[2] = { 10, 10 }, z[2] = { 4.9, 5 };
		grf_opt_minimize(2, z, lp, hp, partial, NULL, NULL, &r, &e);
		OK(fabs(z[0] - 3) < 1e-6 && fabs(z[1] + 1) < 1e-6,
		    "an objective failing for x > 5: the line search backs off and "
		    "finds (3, -1)");
		z[0] = 6;
		OK(grf_opt_minimize(2, z, lp, hp, partial, NULL, NULL, &r, &e) ==
		    RQ_ECOMPUTE, "failing at the start is an error: %s", e.msg);
	}
	{
		double lr[2] = { 0, -10 }, hr[2] = { 1e9, 10 }, z[2] = { 1, 3 };
		grf_opt_opts o = { .maxit = 200, .gtol = 1e-7, .ftol = 1e-15 };
		grf_opt_minimize(2, z, lr, hr, ridge, NULL, &o, &r, &e);
		OK(r.status == GRF_OPT_MAXIT, "a ridge to infinity: without the "
		    "slow stop the search runs to its iteration limit (%s, x = "
		    "%.4g)", grf_opt_status_name(r.status), z[0]);
		o.slow_iters = 10;
		o.slow_gain = 1e-3;
		z[0] = 1;
		z[1] = 3;
		grf_opt_minimize(2, z, lr, hr, ridge, NULL, &o, &r, &e);
		OK(r.status == GRF_OPT_SLOW && r.iterations <= 40 &&
		    fabs(z[1] - 0.5) < 1e-4 && r.slow_dx[0] > 0 &&
		    fabs(r.slow_dx[0]) > fabs(r.slow_dx[1]), "  with slow_iters "
		    "10, slow_gain 1e-3: stopped on the ridge after %d iterations "
		    "(%s), y optimal, x moving most (dx %.3g, dy %.3g)",
		    r.iterations, grf_opt_status_name(r.status), r.slow_dx[0],
		    r.slow_dx[1]);
		lo[0] = lo[1] = lo[2] = -10;
		hi[0] = hi[1] = hi[2] = 10;
		x[0] = x[1] = x[2] = 5;
		o.gtol = 1e-10;
		o.slow_gain = 1;
		grf_opt_minimize(3, x, lo, hi, quad, NULL, &o, &r, &e);
		OK(r.status == GRF_OPT_GTOL && fabs(x[0] - 1) < 1e-9 &&
		    fabs(x[1] + 2) < 1e-9 && fabs(x[2] - 0.5) < 1e-9,
		    "  a quadratic still converges to its minimiser with the slow "
		    "stop on (%d iterations, %s)", r.iterations,
		    grf_opt_status_name(r.status));
	}
	{
		/* hess_lazy: the curvature only once BFGS struggles */
		double lr[2] = { -5, -5 }, hr[2] = { 5, 5 }, z[2] = { -1.2, 1 };
		double lq[3] = { -10, -10, -10 }, hq[3] = { 10, 10, 10 };
		double w[3] = { 5, 5, 5 };
		grf_opt_opts o = { .maxit = 500, .gtol = 1e-9, .ftol = 1e-15,
			.hess = quad_hess, .hess_lazy = 1 };
		hess_calls = 0;
		grf_opt_minimize(3, w, lq, hq, quad, NULL, &o, &r, &e);
		OK(hess_calls == 0 && fabs(w[0] - 1) < 1e-8 && fabs(w[1] + 2) <
		    1e-8, "hess_lazy: a quadratic BFGS solves alone never asks for "
		    "the curvature (%d calls, %d iterations)", hess_calls,
		    r.iterations);
		o.hess = kink_hess;
		z[0] = -3;
		z[1] = 2;
		hess_calls = 0;
		grf_opt_minimize(2, z, lr, hr, kink, NULL, &o, &r, &e);
		OK(hess_calls > 0 && fabs(z[0] - 1) < 1e-6 && fabs(z[1] - 1) < 1e-6,
		    "  a valley whose steps BFGS keeps cutting: handed over to the "
		    "curvature (%d calls), (1, 1) (%d iterations, %d evaluations, "
		    "%s)", hess_calls, r.iterations, r.evaluations,
		    grf_opt_status_name(r.status));
		/* the hand-over's worth: t_grf_fit's identical slices */
	}
	return tap_done();
}
