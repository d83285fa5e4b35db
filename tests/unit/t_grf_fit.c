/*
 * t_grf_fit.c — the fitting driver: for every kernel the maximum found
 * is at least the log-likelihood of the true parameters the data were
 * drawn from (an optimiser that stops short fails this); profile
 * intervals bracket the estimate and agree with the Wald interval for a
 * well-identified parameter; the result does not depend on the number of
 * threads (bit for bit); duplicates are merged or found; a model file
 * written and read back is the same model; bad model files are refused
 * with the key named; nested kernels are never below the special cases
 * they contain (matern >= matern12/32/52, nn-full >= nn); the optimiser's
 * evaluation counts stay under stated bounds on a well-posed and an
 * ill-posed problem; a length-scale the data cannot identify (three
 * identical slices) is flagged, kept at its bound, and the rest of the
 * fit matches an independent maximisation with it fixed there.
 */
#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "grf_fit.h"
#include "grf_model.h"
#include "rng.h"
#include "tap.h"

/* Upper bounds of the (deterministic) evaluation counts: a regression
 * of the optimiser shows here */
#define EVAL_WELL_POSED 40
#define EVAL_ILL_POSED 1550   /* measured 1411 (1788 before BFGS handed over to
                                 Fisher scoring where it struggles) */

/* n points in [0, X] x [0, Y] and a draw of kernel k plus noise. */
static grf_data
draw(const grf_kernel *k, double nugget, size_t n, double X, double Y,
    uint64_t seed)
{
	grf_data d = { n, 2, malloc(2 * n * sizeof(double)),
		malloc(n * sizeof(double)) };
	double *K = malloc(n * n * sizeof *K);
	size_t i, j;

	for (i = 0; i < n; i++) {
		d.x[2 * i] = X * rng_uniform_at(seed, 9, 2 * i);
		d.x[2 * i + 1] = Y * rng_uniform_at(seed, 9, 2 * i + 1);
	}
	for (j = 0; j < n; j++)
		for (i = j; i < n; i++)
			K[i + n * j] = grf_kernel_eval(k, d.x + 2 * i, d.x + 2 * j,
			    NULL) + (i == j ? 1e-10 : 0);
	LAPACKE_dpotrf(LAPACK_COL_MAJOR, 'L', (lapack_int)n, K, (lapack_int)n);
	for (i = 0; i < n; i++) {
		double s = 0;
		for (j = 0; j <= i; j++)
			s += K[i + n * j] * rng_normal_at(seed, 0, j);
		d.y[i] = s + sqrt(nugget) * rng_normal_at(seed, 1, i);
	}
	free(K);
	return d;
}

static void
test_beats_truth(void)
{
	static const double truth[GRF_NKINDS][7] = {
		{ 0.7, -0.2, -0.5 }, { 0.7, 0.4, -0.2 }, { 0.7, 0.2, -0.5 },
		{ 0.7, -0.1, -0.3 }, { 0.7, -0.3, -0.5 }, { 0.7, -0.2, -0.5, 0.2 },
		{ 0.7, 0, 0.4, 0 }, { 0.7, 0, 0.3, 0.4, -0.2, 0.4, 0 },
	};
	static grf_fit rs[GRF_NKINDS];
	int kind;

	for (kind = 0; kind < GRF_NKINDS; kind++) {
		grf_kernel k;
		grf_lik *L;
		grf_fit r;
		grf_fit_opts o = { .kind = (grf_kind)kind, .est_nugget = 1,
			.restarts = 1, .seed = 3, .threads = 2 };
		double th[GRF_MAX_PAR], ll0;
		int nn = kind == GRF_NN || kind == GRF_NN_FULL, j, rc;
		grf_data d;
		rq_err e;

		grf_kernel_init(&k, (grf_kind)kind, 2);
		memcpy(th, truth[kind], sizeof truth[kind]);
		grf_kernel_set(&k, th);
		d = draw(&k, 0.01, 120, nn ? 2 : 8, nn ? 1 : 3, 40 + (uint64_t)kind);
		th[k.np] = log(0.01);
		grf_lik_new(&L, &d, (grf_kind)kind, GRF_MEAN_ZERO, GRF_PATH_AUTO, 1,
		    0, &e);
		grf_lik_eval(L, th, &ll0, NULL, &e);
		grf_lik_free(L);
		/* the nested kernels: the fits of their special cases on the
		 * same data (and for matern also fitted afresh, below) */
		if (kind == GRF_MATERN || kind == GRF_NN_FULL) {
			int sub;
			for (sub = kind == GRF_MATERN ? GRF_M12 : GRF_NN;
			    sub <= (kind == GRF_MATERN ? GRF_M52 : GRF_NN); sub++) {
				grf_fit_opts so = o;
				so.kind = (grf_kind)sub;
				if (grf_fit_run(&d, &so, &rs[sub], &e) != RQ_OK)
					continue;
				o.nest[o.nnest++] = &rs[sub];
			}
		}
		if (!OK(grf_fit_run(&d, &o, &r, &e) == RQ_OK, "%s: fit runs%s%s",
		    grf_kind_name((grf_kind)kind), "", "")) {
			printf("# %s\n", e.msg);
			continue;
		}
		OK(r.loglik >= ll0 - 1e-9 * fabs(ll0), "%s: the maximum %.8f is at "
		    "least the log-likelihood of the truth %.8f",
		    grf_kind_name((grf_kind)kind), r.loglik, ll0);
		for (j = 0; j < r.npar; j++)
			if (!isfinite(r.theta[j]))
				break;
		OK(j == r.npar && isfinite(r.aic) && isfinite(r.bic) &&
		    isfinite(r.loo) && r.kparams == r.npar, "%s: finite "
		    "estimates, AIC, BIC, LOO", grf_kind_name((grf_kind)kind));
		for (j = 0; j < o.nnest; j++)
			OK(r.loglik >= o.nest[j]->loglik - 1e-9 * fabs(r.loglik),
			    "%s: log L %.8f >= %.8f of %s, the special case it "
			    "contains", grf_kind_name((grf_kind)kind), r.loglik,
			    o.nest[j]->loglik, grf_kind_name(o.nest[j]->kind));
		if (kind == GRF_MATERN) {
			/* without the special cases given: fitted inside */
			grf_fit r2;
			o.nnest = 0;
			rc = grf_fit_run(&d, &o, &r2, &e);
			OK(rc == RQ_OK && fabs(r2.loglik - r.loglik) <= 1e-6 *
			    fabs(r.loglik),
			    "matern: fitting its special cases itself, the same "
			    "optimum (%.8f, %.8f)", r2.loglik, r.loglik);
		}
		free(d.x);
		free(d.y);
	}
}

static void
test_profile_and_threads(void)
{
	grf_kernel k;
	double th[3] = { 0, log(0.8), log(0.6) };
	grf_data d;
	grf_fit r1, r3;
	grf_fit_opts o = { .kind = GRF_SE, .est_nugget = 1, .restarts = 3,
		.seed = 11, .profile = 1, .threads = 1 };
	rq_err e;
	int a, j, same = 1;

	grf_kernel_init(&k, GRF_SE, 2);
	grf_kernel_set(&k, th);
	d = draw(&k, 0.01, 200, 10, 4, 77);
	grf_fit_run(&d, &o, &r1, &e);
	o.threads = 3;
	grf_fit_run(&d, &o, &r3, &e);
	for (j = 0; j < r1.npar; j++)
		same &= memcmp(&r1.theta[j], &r3.theta[j], sizeof(double)) == 0;
	same &= memcmp(&r1.loglik, &r3.loglik, sizeof(double)) == 0;
	for (a = 0; a < 2; a++)
		same &= r1.ell_lo[a] == r3.ell_lo[a] && r1.ell_hi[a] ==
		    r3.ell_hi[a];
	OK(same, "1 and 3 threads: the same estimate, log-likelihood and "
	    "profile intervals, bit for bit");
	{
		/* the profiles added afterwards (grf-fit -k all's winner) */
		grf_fit r0;
		int rc;
		o.profile = 0;
		o.threads = 2;
		grf_fit_run(&d, &o, &r0, &e);
		OK(!r0.profiled && isnan(r0.ell_lo[0]), "profile 0: no intervals");
		rc = grf_fit_profiles(&d, &o, &r0, &e);
		same = rc == RQ_OK && r0.profiled && memcmp(r0.theta, r1.theta,
		    sizeof r0.theta) == 0 && r0.evaluations == r1.evaluations;
		for (a = 0; a < 2; a++)
			same &= r0.ell_lo[a] == r1.ell_lo[a] && r0.ell_hi[a] ==
			    r1.ell_hi[a];
		OK(same, "a fit without profiles, then grf_fit_profiles = the "
		    "fit with them, bit for bit (intervals, estimate, %d = %d "
		    "evaluations)", r0.evaluations, r1.evaluations);
		OK(grf_fit_profiles(&d, &o, &r0, &e) == RQ_OK && r0.evaluations ==
		    r1.evaluations, "... and a second call adds nothing");
		o.profile = 1;
	}
	for (a = 0; a < 2; a++) {
		double ell = exp(r1.theta[1 + a]), se = r1.se_log[1 + a];
		double wlo = ell * exp(-1.96 * se), whi = ell * exp(1.96 * se);
		OK(r1.ell_lo[a] < ell && ell < r1.ell_hi[a], "ell_%c = %.4g inside "
		    "its profile interval %.4g .. %.4g", "xy"[a], ell,
		    r1.ell_lo[a], r1.ell_hi[a]);
		OK(fabs(log(r1.ell_lo[a] / wlo)) < 0.3 * 1.96 * se &&
		    fabs(log(r1.ell_hi[a] / whi)) < 0.3 * 1.96 * se,
		    "  and close to the Wald interval %.4g .. %.4g (a well "
		    "identified parameter)", wlo, whi);
	}
	free(d.x);
	free(d.y);
}

static void
test_duplicates(void)
{
	double x[10] = { 0, 0, 1, 0, 0, 0, 2, 1, 1, 0 };
	double y[5] = { 1, 2, 3, 4, 6 };
	grf_data d = { 5, 2, x, y };
	size_t a, b;

	OK(grf_data_first_duplicate(&d, &a, &b) == 1 && a == 0 && b == 2,
	    "first duplicate: points 0 and 2");
	OK(grf_data_merge_duplicates(&d) == 2 && d.n == 3 && d.y[0] == 2 &&
	    d.y[1] == 4 && d.y[2] == 4, "merge: 5 points to 3, values "
	    "averaged, first occurrences kept in order");
	OK(grf_data_first_duplicate(&d, &a, &b) == 0, "no duplicate left");
}

static void
test_model_io(void)
{
	grf_model m, back;
	char *buf = NULL;
	size_t len = 0, i;
	FILE *fp;
	rq_err e;
	int same = 1, kind;

	for (kind = 0; kind < GRF_NKINDS; kind++) {
		grf_kernel k;
		memset(&m, 0, sizeof m);
		m.kind = (grf_kind)kind;
		m.dim = 2;
		m.mean = GRF_MEAN_LINEAR;
		m.nbeta = 3;
		m.beta[0] = 2.1;
		m.beta[1] = -1e-3;
		m.beta[2] = 0.25;
		grf_kernel_init(&k, m.kind, 2);
		{
			double th[GRF_MAX_KPAR];
			for (i = 0; i < (size_t)k.np; i++)
				th[i] = 0.1 * (double)i - 0.3;
			grf_model_set_theta(&m, th);
		}
		m.nugget = 1.0 / 3;
		m.data.n = 3;
		m.data.dim = 2;
		m.data.x = malloc(6 * sizeof(double));
		m.data.y = malloc(3 * sizeof(double));
		for (i = 0; i < 6; i++)
			m.data.x[i] = 0.1 * (double)i + 730;
		for (i = 0; i < 3; i++)
			m.data.y[i] = 1.0 / (double)(i + 3);
		kv_set(&m.meta, "loglik", "12.5", NULL);
		fp = open_memstream(&buf, &len);
		grf_model_write(fp, &m, &e);
		fclose(fp);
		fp = fmemopen(buf, len, "r");
		if (grf_model_read(fp, "mem", &back, &e) != RQ_OK) {
			OK(0, "%s: read back: %s", grf_kind_name(m.kind), e.msg);
			same = 0;
		} else {
			same &= back.kind == m.kind && back.mean == m.mean &&
			    back.nugget == m.nugget && back.data.n == 3 &&
			    memcmp(back.beta, m.beta, 3 * sizeof(double)) == 0 &&
			    memcmp(back.data.x, m.data.x, 6 * sizeof(double)) == 0 &&
			    memcmp(back.data.y, m.data.y, 3 * sizeof(double)) == 0 &&
			    grf_model_digest(&back) == grf_model_digest(&m) &&
			    kv_get(&back.meta, "loglik") != NULL;
			same &= memcmp(back.par, m.par, (size_t)k.np *
			    sizeof(double)) == 0;
			grf_model_free(&back);
		}
		fclose(fp);
		free(buf);
		buf = NULL;
		grf_model_free(&m);
	}
	OK(same, "every kernel's model file reads back bit for bit "
	    "(parameters, mean, data, digest)");

	{
		static const struct { const char *text, *want; } bad[] = {
			{ "# format = grf-model 1\n# kernel = se\n# dims = 2\n"
			  "# mean = zero\n# sigma2 = 1\n# nugget = 0\nx,y,z\n",
			  "missing 'ell'" },
			{ "# format = grf-model 2\nx,y,z\n", "m.grf:1: format 'grf-model 2' is not 'grf-model 1'" },
			{ "# format = grf-model 1\n# kernel = gauss\nx,y,z\n",
			  "m.grf:2: unknown kernel 'gauss'" },
			{ "# format = grf-model 1\n# kernel = se\n# dims = 2\n"
			  "# mean = zero\n# sigma2 = -1\nx,y,z\n",
			  "m.grf:5: sigma2 must be a positive number" },
			{ "# format = grf-model 1\n# kernel = se\n# dims = 2\n"
			  "# mean = zero\n# sigma2 = 1\n# ell = 1\n# nugget = 0\n"
			  "x,y,z\n", "m.grf:6: ell must be 2 positive numbers" },
			{ "# format = grf-model 1\n# kernel = se\n# dims = 2\n"
			  "# mean = zero\n# sigma2 = 1\n# ell = 1,2\n# nugget = 0\n"
			  "x,z\n1,2\n", "missing column \"y\"" },
		};
		for (i = 0; i < sizeof bad / sizeof bad[0]; i++) {
			fp = fmemopen((void *)bad[i].text, strlen(bad[i].text), "r");
			OK(grf_model_read(fp, "m.grf", &back, &e) == RQ_EDATA &&
			    strstr(e.msg, bad[i].want), "bad model file: %s", e.msg);
			fclose(fp);
		}
	}
}

/* -log L and gradient for grf_opt, on a grf_lik */
static int
negll(void *c, const double *x, double *f, double *g)
{
	grf_lik *L = c;
	double ll, gr[GRF_MAX_PAR];
	rq_err e;
	int j;

	if (grf_lik_eval(L, x, &ll, gr, &e) != RQ_OK)
		return 1;
	*f = -ll;
	for (j = 0; j < grf_lik_npar(L); j++)
		g[j] = -gr[j];
	return 0;
}

/* Evaluation counts (deterministic) as upper bounds: a well-posed
 * matern32 on scattered points, and three identical slices, where the
 * cross-track length-scale is not identified (the likelihood only grows
 * towards perfect correlation): flagged, kept at its upper bound, and
 * the other parameters and log L those of a maximisation (plain BFGS,
 * tight tolerance) with it fixed there. */
static void
test_evaluations_and_unidentified(void)
{
	grf_kernel k;
	double th[3] = { log(0.5), log(0.7), log(0.9) }, x[GRF_MAX_PAR];
	double lo[GRF_MAX_PAR], hi[GRF_MAX_PAR];
	grf_fit r;
	grf_fit_opts o = { .kind = GRF_M32, .est_nugget = 1, .restarts = 0,
		.seed = 5, .threads = 2 };
	grf_opt_opts oo = { .maxit = 2000, .gtol = 1e-7, .ftol = 1e-15 };
	grf_opt_result res;
	grf_data d, s;
	grf_lik *L;
	rq_err e;
	size_t i, nx = 60;
	int j, iy = 2, rc;

	grf_kernel_init(&k, GRF_M32, 2);
	grf_kernel_set(&k, th);
	d = draw(&k, 0.005, 150, 10, 4, 91);
	rc = grf_fit_run(&d, &o, &r, &e);
	OK(rc == RQ_OK && r.evaluations <= EVAL_WELL_POSED && !r.unidentified,
	    "well posed (matern32, 150 scattered points, 1 start): %d "
	    "evaluations (at most %d), nothing unidentified", r.evaluations,
	    EVAL_WELL_POSED);
	o.restarts = 4;
	rc = grf_fit_run(&d, &o, &r, &e);
	OK(rc == RQ_OK && r.evaluations <= 5 * EVAL_WELL_POSED,
	    "  5 starts: %d evaluations (at most %d: restarts stop in the "
	    "basin found)", r.evaluations, 5 * EVAL_WELL_POSED);
	free(d.x);
	free(d.y);

	/* three identical slices 1.2192 m apart (the paper's spacing) of a
	 * matern32 profile */
	s.n = 3 * nx;
	s.dim = 2;
	s.x = malloc(2 * s.n * sizeof(double));
	s.y = malloc(s.n * sizeof(double));
	grf_kernel_init(&k, GRF_M32, 2);
	th[2] = log(1e3);   /* a profile: no cross-track variation */
	grf_kernel_set(&k, th);
	d = draw(&k, 0.005, nx, 10, 0, 92);
	for (i = 0; i < s.n; i++) {
		s.x[2 * i] = d.x[2 * (i / 3)];
		s.x[2 * i + 1] = 1.2192 * (double)(i % 3);
		s.y[i] = d.y[i / 3];
	}
	free(d.x);
	free(d.y);
	o.restarts = 2;
	o.profile = 1;
	rc = grf_fit_run(&s, &o, &r, &e);
	if (!OK(rc == RQ_OK, "identical slices: fit runs"))
		return;
	OK(r.unidentified == 1u << iy && r.theta[iy] == r.hi[iy] &&
	    strstr(r.warnings, "log_ell_y is not identified") != NULL,
	    "identical slices: ell_y unidentified, kept at its upper bound "
	    "(%.4g m), warned (%s)", exp(r.theta[iy]), r.warnings);
	OK(r.evaluations <= EVAL_ILL_POSED, "  %d evaluations with 3 starts "
	    "and profiles (at most %d)", r.evaluations, EVAL_ILL_POSED);
	OK(r.profiled && isinf(r.ell_hi[1]) && r.ell_lo[1] > 0,
	    "  its profile interval unbounded above only (%.4g .. %g)",
	    r.ell_lo[1], r.ell_hi[1]);
	grf_lik_new(&L, &s, GRF_M32, GRF_MEAN_ZERO, GRF_PATH_DENSE, 1, 0, &e);
	memcpy(x, r.theta, sizeof x);
	memcpy(lo, r.lo, sizeof lo);
	memcpy(hi, r.hi, sizeof hi);
	lo[iy] = hi[iy] = r.hi[iy];
	for (j = 0; j < r.npar; j++)   /* from elsewhere than the fit */
		if (j != iy)
			x[j] += 0.3;
	grf_opt_minimize(r.npar, x, lo, hi, negll, L, &oo, &res, &e);
	NEAR(-res.f, r.loglik, 1e-6 * fabs(r.loglik), "  log L the same as "
	    "with ell_y fixed at its bound");
	for (j = 0; j < r.npar; j++)
		if (j != iy)
			NEAR(x[j], r.theta[j], 5e-3, "  log-parameter %d the same as "
			    "with ell_y fixed at its bound", j);
	grf_lik_free(L);
	free(s.x);
	free(s.y);
}

int
main(void)
{
	test_beats_truth();
	test_profile_and_threads();
	test_evaluations_and_unidentified();
	test_duplicates();
	test_model_io();
	return tap_done();
}
