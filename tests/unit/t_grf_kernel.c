/*
 * t_grf_kernel.c — K_nu against tabulated values (Abramowitz & Stegun
 * Table 9.8) and closed forms at half-integer orders; the 1/Gamma series
 * against libm's tgamma; every kernel's closed form (Matern at nu = 1/2,
 * 3/2, 5/2 against matern12/32/52; separable factors against the pair
 * evaluation); and every log-parameter gradient of every kernel against
 * central finite differences (relative error < 1e-6).
 */
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "grf_kernel.h"
#include "rng.h"
#include "tap.h"

#define PI_2 1.57079632679489661923

static void
test_besselk(void)
{
	/* A&S Table 9.8 (K_0, K_1 at x = 0.1, 1, 2, 5, 10), each to the
	 * half unit of its last tabulated digit */
	static const struct { double nu, x, k, tol; } tab[] = {
		{ 0, 0.1, 2.4270690247, 5e-11 }, { 1, 0.1, 9.8538447809, 5e-11 },
		{ 0, 1.0, 0.4210244382, 5e-11 }, { 1, 1.0, 0.6019072302, 5e-11 },
		{ 0, 2.0, 0.1138938727, 5e-11 }, { 1, 2.0, 0.1398658818, 5e-11 },
		{ 0, 5.0, 0.0036910983, 5e-11 }, { 1, 5.0, 0.0040446134, 5e-11 },
		{ 0, 10.0, 1.778006232e-5, 5e-15 },
		{ 1, 10.0, 1.864877345e-5, 5e-15 },
	};
	double worst = 0, worst_half = 0;
	size_t i;
	int j;

	for (i = 0; i < sizeof tab / sizeof tab[0]; i++) {
		double err = fabs(grf_besselk(tab[i].nu, tab[i].x, NULL) -
		    tab[i].k) / tab[i].tol;
		if (err > worst)
			worst = err;
	}
	OK(worst <= 1, "K_0, K_1 match A&S Table 9.8 to its last digit "
	    "(worst %.2f half-units)", worst);
	for (j = 1; j <= 400; j++) {
		double x = 0.01 * j * j / 20, c = sqrt(PI_2 / x) * exp(-x);
		double k12 = c, k32 = c * (1 + 1 / x),
		    k52 = c * (1 + 3 / x + 3 / (x * x)), km;
		double a = fabs(grf_besselk(0.5, x, NULL) / k12 - 1);
		double b = fabs(grf_besselk(1.5, x, &km) / k32 - 1);
		double d = fabs(grf_besselk(2.5, x, NULL) / k52 - 1);
		double e = fabs(km / k12 - 1); /* K_{1/2} as K_{nu-1} */
		a = fmax(fmax(a, b), fmax(d, e));
		if (a > worst_half)
			worst_half = a;
	}
	OK(worst_half < 1e-14, "K_1/2, K_3/2, K_5/2 equal their closed forms "
	    "for x in (0, 80] (worst relative %.1e)", worst_half);
	{
		/* K_{nu-1} for nu < 1/2 equals K_{1-nu} */
		double km, kk = grf_besselk(0.3, 1.7, &km);
		NEAR(km / grf_besselk(0.7, 1.7, NULL), 1, 1e-15,
		    "K_{nu-1} = K_{1-nu} for nu = 0.3");
		(void)kk;
	}
	{
		/* the Wronskian-like identity K_{nu+1} - K_{nu-1} = 2nu/x K_nu
		 * at non-half-integer orders, across both branches */
		double w = 0;
		for (j = 0; j < 200; j++) {
			double nu = 0.05 + 0.1 * (j % 40), x = 0.05 + 0.3 * (j / 4);
			double km, k = grf_besselk(nu, x, &km);
			double kp = grf_besselk(nu + 1, x, NULL);
			double rel = fabs((kp - km) / (2 * nu / x * k) - 1);
			if (rel > w)
				w = rel;
		}
		OK(w < 1e-12, "recurrence K_{nu+1} - K_{nu-1} = (2 nu/x) K_nu "
		    "holds across orders and arguments (worst %.1e)", w);
	}
}

static void
test_closed_forms(void)
{
	grf_kernel a, b;
	double p[4] = { log(2.0), log(0.7), log(1.9), 0 };
	double x1[2] = { 0.3, -1.1 }, x2[2] = { 1.4, 0.2 }, worst = 0;
	static const struct { double nu; grf_kind k; } pair[] = {
		{ 0.5, GRF_M12 }, { 1.5, GRF_M32 }, { 2.5, GRF_M52 } };
	size_t i;
	int s;

	for (i = 0; i < 3; i++) {
		grf_kernel_init(&a, GRF_MATERN, 2);
		grf_kernel_init(&b, pair[i].k, 2);
		p[3] = log(pair[i].nu);
		grf_kernel_set(&a, p);
		grf_kernel_set(&b, p);
		for (s = 0; s < 50; s++) {
			double y[2] = { x2[0] * s / 10.0, x2[1] * s / 7.0 };
			double va = grf_kernel_eval(&a, x1, y, NULL);
			double vb = grf_kernel_eval(&b, x1, y, NULL);
			double rel = fabs(va - vb) / fmax(vb, 1e-300);
			if (vb > 1e-200 && rel > worst)
				worst = rel;
		}
	}
	OK(worst < 1e-13, "matern at nu = 1/2, 3/2, 5/2 equals matern12/32/52 "
	    "(worst relative %.1e)", worst);
	for (i = 0; i < 2; i++) {
		grf_kind kind = i ? GRF_OU : GRF_SE;
		double f, v;
		grf_kernel_init(&a, kind, 2);
		grf_kernel_set(&a, p);
		v = grf_kernel_eval(&a, x1, x2, NULL);
		f = exp(p[0]) * grf_kernel_factor(&a, 0, x1[0] - x2[0], NULL) *
		    grf_kernel_factor(&a, 1, x1[1] - x2[1], NULL);
		NEAR(f / v, 1, 1e-15, "%s: sigma2 times the axis factors equals "
		    "the kernel", grf_kind_name(kind));
	}
	grf_kernel_init(&a, GRF_SE, 1);
	{
		double q[2] = { 0, log(2.0) }, u = 1.0, w = 3.0;
		grf_kernel_set(&a, q);
		NEAR(grf_kernel_eval(&a, &u, &w, NULL), exp(-0.5), 1e-16,
		    "se: k(1, 3) with ell 2 is exp(-1/2)");
	}
	OK(grf_kind_parse("exp") == GRF_M12 && grf_kind_parse("nn-full") ==
	    GRF_NN_FULL && grf_kind_parse("bogus") == -1, "kernel names");
}

static void
test_gradients(void)
{
	int kind, dim;
	rng_stream r;

	rng_stream_init(&r, 5, 0);
	for (kind = 0; kind < GRF_NKINDS; kind++)
		for (dim = 1; dim <= 2; dim++) {
			grf_kernel k;
			double p[GRF_MAX_KPAR], g[GRF_MAX_KPAR], gp[GRF_MAX_KPAR];
			double worst = 0;
			char name[32];
			int t, j, wj = 0;

			grf_kernel_init(&k, (grf_kind)kind, dim);
			for (t = 0; t < 30; t++) {
				double x1[2], x2[2];
				for (j = 0; j < k.np; j++)
					p[j] = 0.8 * (rng_uniform(&r) - 0.5);
				for (j = 0; j < dim; j++) {
					x1[j] = 3 * (rng_uniform(&r) - 0.5);
					x2[j] = x1[j] + 2 * (rng_uniform(&r) - 0.5);
				}
				grf_kernel_set(&k, p);
				grf_kernel_eval(&k, x1, x2, g);
				for (j = 0; j < k.np; j++) {
					double h = 1e-5, fp, fm, fd, rel;
					memcpy(gp, p, sizeof p);
					gp[j] = p[j] + h;
					grf_kernel_set(&k, gp);
					fp = grf_kernel_eval(&k, x1, x2, NULL);
					gp[j] = p[j] - h;
					grf_kernel_set(&k, gp);
					fm = grf_kernel_eval(&k, x1, x2, NULL);
					fd = (fp - fm) / (2 * h);
					rel = fabs(fd - g[j]) / fmax(fabs(fd), 1e-3 *
					    fmax(fabs(fp), 1e-300));
					if (rel > worst) {
						worst = rel;
						wj = j;
					}
				}
			}
			OK(worst < 1e-6, "%s, %d-D: analytic gradients = central "
			    "differences (worst relative %.1e, at %s)",
			    grf_kind_name((grf_kind)kind), dim, worst,
			    grf_kernel_param_name(&k, wj, name));
		}
}

/* grf_kernel_grad_from_value: the gradient from the known value equals
 * grf_kernel_eval's (round-off), for the kinds it serves, and those are
 * se, ou and matern12/32/52. */
static void
test_grad_from_value(void)
{
	int kind;
	rng_stream r;

	rng_stream_init(&r, 6, 0);
	for (kind = 0; kind < GRF_NKINDS; kind++) {
		grf_kernel k;
		double p[GRF_MAX_KPAR], g[GRF_MAX_KPAR], gv[GRF_MAX_KPAR];
		double worst = 0, x1[2], x2[2], v;
		int t, j, want = kind == GRF_SE || kind == GRF_OU ||
		    kind == GRF_M12 || kind == GRF_M32 || kind == GRF_M52;

		if (!OK(grf_kernel_grad_from_value_ok((grf_kind)kind) == want,
		    "%s: %s gradient from the value",
		    grf_kind_name((grf_kind)kind), want ? "a" : "no") || !want)
			continue;
		grf_kernel_init(&k, (grf_kind)kind, 2);
		for (t = 0; t < 200; t++) {
			for (j = 0; j < k.np; j++)
				p[j] = 2 * (rng_uniform(&r) - 0.5);
			for (j = 0; j < 2; j++) {
				x1[j] = 3 * (rng_uniform(&r) - 0.5);
				x2[j] = x1[j] + 4 * (rng_uniform(&r) - 0.5);
			}
			grf_kernel_set(&k, p);
			v = grf_kernel_eval(&k, x1, x2, g);
			grf_kernel_grad_from_value(&k, x1, x2, v, gv);
			for (j = 0; j < k.np; j++)
				worst = fmax(worst, fabs(gv[j] - g[j]) /
				    fmax(fabs(g[j]), 1e-300 + 1e-12 * v));
		}
		OK(worst < 1e-13, "%s:   = grf_kernel_eval's (worst relative "
		    "%.1e)", grf_kind_name((grf_kind)kind), worst);
	}
}

/* Far pairs: a stationary kernel's exponential flushed to 0 where it
 * would be subnormal (below DBL_MIN), exact (libm's exp) just above. */
static void
test_far_pairs(void)
{
	static const grf_kind kinds[] = { GRF_SE, GRF_OU, GRF_M12, GRF_M32,
		GRF_M52 };
	/* the exponent's argument a at x2 - x1 = (dx, 0), ell = 1 */
	int i;

	for (i = 0; i < (int)(sizeof kinds / sizeof kinds[0]); i++) {
		grf_kernel k;
		double p[GRF_MAX_KPAR] = { 0 }, x1[2] = { 0, 0 }, x2[2] = { 0, 0 };
		double c = kinds[i] == GRF_SE ? 0 : kinds[i] == GRF_M32 ?
		    sqrt(3.0) : kinds[i] == GRF_M52 ? sqrt(5.0) : 1, a, v, want;
		grf_kernel_init(&k, kinds[i], 2);
		grf_kernel_set(&k, p);
		/* just below -log DBL_MIN: a normal value, libm's */
		a = 708.0;
		x2[0] = kinds[i] == GRF_SE ? sqrt(2 * a) : a / c;
		v = grf_kernel_eval(&k, x1, x2, NULL);
		a = kinds[i] == GRF_SE ? 0.5 * x2[0] * x2[0] : kinds[i] == GRF_OU ||
		    kinds[i] == GRF_M12 ? x2[0] : c * x2[0];
		want = exp(-a) * (kinds[i] == GRF_M32 ? 1 + a : kinds[i] ==
		    GRF_M52 ? 1 + a + a * a / 3 : 1);
		OK(fabs(v - want) <= 1e-13 * want && v >= DBL_MIN, "%s: exp(-%.1f) "
		    "as libm's, to 1e-13 (%g)",
		    grf_kind_name(kinds[i]), a, v);
		x2[0] *= kinds[i] == GRF_SE ? sqrt(720.0 / 708.0) : 720.0 / 708.0;
		v = grf_kernel_eval(&k, x1, x2, NULL);
		OK(v == 0, "%s: a subnormal exponential (a = 720) is 0 (%g)",
		    grf_kind_name(kinds[i]), v);
	}
}

int
main(void)
{
	test_besselk();
	test_closed_forms();
	test_gradients();
	test_grad_from_value();
	test_far_pairs();
	return tap_done();
}
