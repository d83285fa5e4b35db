/*
 * t_grf_sample — the posterior sampler against references outside it:
 *   - the posterior mean (kriging map) against an independent dense
 *     solve (dposv on the full matrices, R&W eq. 2.23) and against
 *     scikit-learn's GaussianProcessRegressor.predict with the same
 *     hyper-parameters, to 1e-8 relative;
 *   - Monte Carlo: 1e4 draws (dense and fft, prior and conditional) whose
 *     empirical mean and covariance match the exact posterior (eq. 2.24)
 *     entry by entry within MC_Z standard errors;
 *   - the posterior variance at a datum (analytic for one datum), the
 *     prior variance sigma2;
 *   - determinism: threads 1 = 3,
 *     realization k independent of how many are drawn;
 *   - the embedding truncated at the kernel's reach on long domains
 *     (size, moments, the kriging mean);
 *   - data off the grid lattice but on it refined (half cells in x,
 *     thirds in y, both; separable, 2-D and profile embeddings): the
 *     mean against the dense reference, the MC moments, the output
 *     grid's noise unchanged, determinism; data beyond the refinement
 *     limit (dense under auto, fft refused);
 *   - data anywhere (issue 13): off the lattice, scattered, outside the
 *     region, for se (the cross-track rows and the 1-D interpolant),
 *     matern52 (2-D and 1-D), matern32 (1-D) on fft and ou, matern32,
 *     matern52 on stream: mean and std = the dense reference to 1e-8
 *     (also on a 40 m profile, whose --std sums over the data in reach,
 *     off and on the lattice, fft and stream),
 *     1e4-draw moments, determinism, the frame's error bound <= 1e-10;
 *     data beyond the refinement limit now fft (it was dense);
 *   - the embedding's failure and --approx, nonstationary kernels, the
 *     memory refusal.
 */
#include <lapacke.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "grf_model.h"
#include "grf_sample.h"
#include "rng.h"
#include "tap.h"


/* Relative agreement of means with the references. */
#define MEAN_RTOL 1e-8
/* ... and of the standard deviations (the reference's dposv and the
 * sampler's Cholesky differ by round-off of the conditioning). */
#define STD_RTOL 1e-8
/* Monte Carlo: draws, and the bound on each entry's |z| (error over its
 * standard error).  With at most ~600 entries per test, P(max |z| > 5)
 * < 600 * 5.7e-7 = 3.4e-4 per test for a correct sampler. */
#define MC_DRAWS 10000
#define MC_Z 5.0

static void
model_init(grf_model *m, grf_kind kind, int dim, double sigma2,
    const double *ell, double nugget)
{
	int d;

	memset(m, 0, sizeof *m);
	m->kind = kind;
	m->dim = dim;
	m->par[0] = sigma2;
	for (d = 0; d < dim; d++)
		m->par[1 + d] = ell[d];
	m->nugget = nugget;
	m->data.dim = dim;
}

static void
model_data(grf_model *m, size_t n, const double *x, const double *y)
{
	m->data.n = n;
	m->data.x = malloc(n * m->dim * sizeof(double));
	m->data.y = malloc(n * sizeof(double));
	memcpy(m->data.x, x, n * m->dim * sizeof(double));
	memcpy(m->data.y, y, n * sizeof(double));
}

static void
grid_x(const grf_model *m, const grf_grid *g, size_t i, double *x)
{
	if (m->dim == 1)
		x[0] = g->x0 + (double)i * g->dx;
	else {
		x[0] = g->x0 + (double)(i / g->ny) * g->dx;
		x[1] = g->y0 + (double)(i % g->ny) * g->dy;
	}
}

/* Independent reference: mean (nf) and covariance (nf x nf) of f | y
 * by solving (K_DD + nugget I) X = [y - m_D, K_DG] with dposv. */
static int
reference(const grf_model *m, const grf_grid *g, int prior, double *mu,
    double *cov)
{
	grf_kernel k;
	size_t nf = m->dim == 1 ? g->nx : g->nx * g->ny, n = prior ? 0 :
	    m->data.n, i, j, q;
	double xi[3], xj[3], *A, *B;
	int dim = m->dim;

	grf_model_kernel(m, &k);
	for (i = 0; i < nf; i++) {
		grid_x(m, g, i, xi);
		mu[i] = grf_model_mean(m, xi);
		for (j = 0; j < nf; j++) {
			grid_x(m, g, j, xj);
			cov[i + j * nf] = grf_kernel_eval(&k, xi, xj, NULL);
		}
	}
	if (n == 0)
		return 0;
	A = malloc(n * n * sizeof *A);
	B = malloc(n * (nf + 1) * sizeof *B);
	for (i = 0; i < n; i++) {
		for (j = 0; j < n; j++)
			A[i + j * n] = grf_kernel_eval(&k, m->data.x + i * dim,
			    m->data.x + j * dim, NULL) + (i == j ? m->nugget : 0);
		B[i] = m->data.y[i] - grf_model_mean(m, m->data.x + i * dim);
		for (j = 0; j < nf; j++) {
			grid_x(m, g, j, xj);
			B[i + (j + 1) * n] = grf_kernel_eval(&k,
			    m->data.x + i * dim, xj, NULL);
		}
	}
	/* keep K_DG for the products */
	{
		double *KDG = malloc(n * nf * sizeof *KDG);
		memcpy(KDG, B + n, n * nf * sizeof *KDG);
		if (LAPACKE_dposv(LAPACK_COL_MAJOR, 'U', (lapack_int)n,
		    (lapack_int)(nf + 1), A, (lapack_int)n, B, (lapack_int)n))
			return -1;
		for (j = 0; j < nf; j++) {
			for (q = 0; q < n; q++)
				mu[j] += KDG[q + j * n] * B[q];
			for (i = 0; i < nf; i++) {
				double t = 0;
				for (q = 0; q < n; q++)
					t += KDG[q + i * n] * B[q + (j + 1) * n];
				cov[i + j * nf] -= t;
			}
		}
		free(KDG);
	}
	free(A);
	free(B);
	return 0;
}

static double
max_rel(const double *a, const double *b, size_t n)
{
	double num = 0, den = 0;
	size_t i;

	for (i = 0; i < n; i++) {
		if (fabs(a[i] - b[i]) > num)
			num = fabs(a[i] - b[i]);
		if (fabs(b[i]) > den)
			den = fabs(b[i]);
	}
	return den > 0 ? num / den : num;
}

/* ---- test models ---- */

/* 2-D se, constant mean, data on the 0.25 lattice of grid g. */
static void
model_se2(grf_model *m, grf_kind kind, grf_grid *g)
{
	static const double ell[2] = { 0.6, 0.45 };
	double x[2 * 7], y[7];
	int i;

	model_init(m, kind, 2, 0.8, ell, 0.01);
	m->mean = GRF_MEAN_CONST;
	m->nbeta = 1;
	m->beta[0] = 0.3;
	for (i = 0; i < 7; i++) {
		x[2 * i] = 0.25 * (double)((3 * i) % 8);      /* 0 .. 1.75 */
		x[2 * i + 1] = -0.5 + 0.25 * (double)(i % 4); /* -0.5 .. 0.25 */
		y[i] = 0.3 + 0.5 * sin(1.7 * i) + 0.1 * i;
	}
	model_data(m, 7, x, y);
	g->x0 = 0;
	g->y0 = -0.5;
	g->dx = 0.25;
	g->dy = 0.25;
	g->nx = 8;
	g->ny = 4;
}

/* 1-D profile, linear mean, data on the lattice and one off it */
static void
model_1d(grf_model *m, grf_kind kind, grf_grid *g, int off_lattice)
{
	static const double ell[1] = { 0.7 };
	double x[6] = { 0.2, 0.6, 1.0, 1.8, 2.6, 3.0 }, y[6];
	int i;

	model_init(m, kind, 1, 1.3, ell, 0.02);
	m->mean = GRF_MEAN_LINEAR;
	m->nbeta = 2;
	m->beta[0] = -0.1;
	m->beta[1] = 0.05;
	if (off_lattice)
		x[3] = 1.83;
	for (i = 0; i < 6; i++)
		y[i] = cos(2.1 * x[i]) - 0.1 + 0.05 * x[i];
	model_data(m, 6, x, y);
	g->x0 = 0;
	g->y0 = 0;
	g->dx = 0.2;
	g->dy = 1;
	g->nx = 20;
	g->ny = 1;
}

static int
new_sampler(grf_sampler **s, const grf_model *m, const grf_grid *g,
    grf_method method, int prior, int draws)
{
	grf_sample_opts o = { .method = method, .prior = prior, .draws = draws,
		.threads = 1 };
	rq_err e;
	int rc = grf_sampler_new(s, m, g, &o, &e);

	if (rc)
		printf("# grf_sampler_new: %s\n", e.msg);
	return rc;
}

/* ---- tests ---- */

static void
test_mean_reference(const char *what, grf_model *m, const grf_grid *g,
    grf_method method)
{
	size_t nf = m->dim == 1 ? g->nx : g->nx * g->ny, N = g->nx * g->ny, i;
	double *mu = malloc(N * sizeof *mu), *rm = malloc(nf * sizeof *rm);
	double *rc = malloc(nf * nf * sizeof *rc), *sd = malloc(N * sizeof *sd);
	double *rmN = malloc(N * sizeof *rmN), *rsN = malloc(N * sizeof *rsN);
	grf_sampler *s;
	rq_err e;

	if (new_sampler(&s, m, g, method, 0, 0) || reference(m, g, 0, rm, rc)) {
		OK(0, "%s: set-up", what);
		return;
	}
	OK(grf_sampler_method(s) == method, "%s: method %s (%s)", what,
	    grf_method_name(grf_sampler_method(s)), grf_sampler_reason(s));
	grf_sampler_mean(s, mu, &e);
	grf_sampler_std(s, sd, &e);
	for (i = 0; i < N; i++) {
		size_t f = m->dim == 1 ? i / g->ny : i;
		rmN[i] = rm[f];
		rsN[i] = sqrt(rc[f + f * nf]);
	}
	OK(max_rel(mu, rmN, N) < MEAN_RTOL, "%s: posterior mean = dense "
	    "reference, max rel. error %.2e", what, max_rel(mu, rmN, N));
	OK(max_rel(sd, rsN, N) < STD_RTOL, "%s: posterior std = reference, max "
	    "rel. error %.2e", what, max_rel(sd, rsN, N));
	grf_sampler_free(s);
	free(mu);
	free(rm);
	free(rc);
	free(sd);
	free(rmN);
	free(rsN);
}

/* scikit-learn's predict through tests/peer/grf_sample_peer.py, one
 * python run for all the cases (its start-up is seconds). */
#define NPEER 4
typedef struct peer_case {
	const char *what;
	grf_model m;
	grf_grid g;
} peer_case;

static void
test_mean_sklearn(peer_case *pc, int npc)
{
	char cmd[4096], path[4200], dir[4096];
	const char *tmp = getenv("TMPDIR");
	size_t len, got = 0, total = 0, i;
	double *pk;
	FILE *fp;
	rq_err e;
	int c, st;

	/* the models for the peer in a directory of their own */
	snprintf(dir, sizeof dir, "%s/t_grf_sample.XXXXXX", tmp && *tmp ? tmp :
	    "/tmp");
	if (!mkdtemp(dir)) {
		OK(0, "a temporary directory for the peer's models");
		return;
	}
	len = (size_t)snprintf(cmd, sizeof cmd, "/usr/bin/python3 %s/tests/peer/"
	    "grf_sample_peer.py", TOP);
	for (c = 0; c < npc; c++) {
		grf_grid *g = &pc[c].g;
		snprintf(path, sizeof path, "%s/peer_%d.grf", dir, c);
		fp = fopen(path, "w");
		grf_model_write(fp, &pc[c].m, &e);
		fclose(fp);
		if (pc[c].m.dim == 2)
			len += (size_t)snprintf(cmd + len, sizeof cmd - len,
			    " %s %.17g %zu %.17g %.17g %zu %.17g", path, g->x0,
			    g->nx, g->dx, g->y0, g->ny, g->dy);
		else
			len += (size_t)snprintf(cmd + len, sizeof cmd - len,
			    " %s %.17g %zu %.17g", path, g->x0, g->nx, g->dx);
		total += pc[c].m.dim == 1 ? g->nx : g->nx * g->ny;
	}
	pk = malloc(total * sizeof *pk);
	fp = popen(cmd, "r");
	while (fp && got < total && fscanf(fp, "%lf", &pk[got]) == 1)
		got++;
	st = fp ? pclose(fp) : -1;
	for (c = 0; c < npc; c++) {
		snprintf(path, sizeof path, "%s/peer_%d.grf", dir, c);
		remove(path);
	}
	remove(dir);
	if (st != 0 || got != total) {
		tap_skip("scikit-learn peer not available (python3-sklearn)");
		free(pk);
		return;
	}
	got = 0;
	for (c = 0; c < npc; c++) {
		grf_model *m = &pc[c].m;
		grf_grid *g = &pc[c].g;
		size_t N = g->nx * g->ny, nf = m->dim == 1 ? g->nx : N;
		double *mu = malloc(N * sizeof *mu), *pN = malloc(N * sizeof *pN);
		grf_sampler *s;
		if (new_sampler(&s, m, g, GRF_METHOD_AUTO, 0, 0) == 0) {
			grf_sampler_mean(s, mu, &e);
			for (i = 0; i < N; i++)
				pN[i] = pk[got + (m->dim == 1 ? i / g->ny : i)];
			OK(max_rel(mu, pN, N) < MEAN_RTOL, "%s: posterior mean "
			    "(%s) = scikit-learn predict, max rel. error %.2e",
			    pc[c].what, grf_method_name(grf_sampler_method(s)),
			    max_rel(mu, pN, N));
			grf_sampler_free(s);
		} else
			OK(0, "%s: set-up", pc[c].what);
		got += nf;
		free(mu);
		free(pN);
	}
	free(pk);
}

/* Empirical mean and covariance of MC_DRAWS realizations against the
 * exact posterior: each entry within MC_Z standard errors (mean:
 * sqrt(S_ii / N); covariance: sqrt((S_ii S_jj + S_ij^2) / N), the
 * variance of a Gaussian sample covariance). */
static void
test_mc_sub(const char *what, grf_model *m, const grf_grid *g,
    grf_method method, int prior, size_t sub)
{
	size_t nf = m->dim == 1 ? g->nx : g->nx * g->ny, N = g->nx * g->ny;
	size_t i, j, r, bad_m = 0, bad_c = 0, nc = 0;
	double *z = malloc(N * sizeof *z), *sum = calloc(nf, sizeof *sum);
	double *cp = calloc(nf * nf, sizeof *cp), *mu = malloc(nf * sizeof *mu);
	double *cov = malloc(nf * nf * sizeof *cov), zm = 0, zc = 0;
	grf_sampler *s;
	rq_err e;

	if (new_sampler(&s, m, g, method, prior, 1) ||
	    reference(m, g, prior, mu, cov)) {
		OK(0, "%s: set-up", what);
		return;
	}
	for (r = 0; r < MC_DRAWS; r++) {
		grf_sample_one(s, 42, r, z, &e);
		for (i = 0; i < nf; i++) {
			/* centred on the exact mean: the covariance estimate
			 * then has the plain Gaussian standard error */
			double a = z[m->dim == 1 ? i * g->ny : i] - mu[i];
			sum[i] += a;
			if (i % sub)
				continue;
			for (j = 0; j < (sub > 1 ? nf : i + 1); j++)
				cp[i + j * nf] += a * (z[m->dim == 1 ? j * g->ny :
				    j] - mu[j]);
		}
	}
	for (i = 0; i < nf; i++) {
		double se = sqrt(cov[i + i * nf] / MC_DRAWS);
		double zz = fabs(sum[i] / MC_DRAWS) / se;
		if (zz > zm)
			zm = zz;
		bad_m += zz > MC_Z;
		if (i % sub)
			continue;
		for (j = 0; j < (sub > 1 ? nf : i + 1); j++) {
			double c = cp[i + j * nf] / MC_DRAWS, sij = cov[i + j * nf];
			double sec = sqrt((cov[i + i * nf] * cov[j + j * nf] +
			    sij * sij) / MC_DRAWS);
			zz = fabs(c - sij) / sec;
			if (zz > zc)
				zc = zz;
			bad_c += zz > MC_Z;
			nc++;
		}
	}
	OK(bad_m == 0, "%s: %d draws, empirical mean = exact within %g "
	    "standard errors at all %zu nodes (max |z| %.2f)", what, MC_DRAWS,
	    MC_Z, nf, zm);
	OK(bad_c == 0, "%s: empirical covariance = exact within %g standard "
	    "errors at all %zu entries%s (max |z| %.2f)", what, MC_Z, nc,
	    sub > 1 ? " (every node's with each of a subset)" : "", zc);
	grf_sampler_free(s);
	free(z);
	free(sum);
	free(cp);
	free(mu);
	free(cov);
}

static void
test_mc(const char *what, grf_model *m, const grf_grid *g, grf_method method,
    int prior)
{
	test_mc_sub(what, m, g, method, prior, 1);
}

static void
test_variance(void)
{
	grf_model m;
	grf_grid g = { 0, 0, 0.1, 0.1, 11, 3 };
	static const double ell[2] = { 0.3, 0.2 };
	double x[2] = { 0.5, 0.1 }, y = 0.7, sd[33], mu[33];
	double s2 = 0.5, tau2 = 1e-4, want;
	grf_sampler *s;
	grf_method meth;
	rq_err e;

	for (meth = GRF_METHOD_DENSE; meth <= GRF_METHOD_STREAM; meth++) {
		/* ou: every method applies */
		model_init(&m, GRF_OU, 2, s2, ell, tau2);
		model_data(&m, 1, x, &y);
		new_sampler(&s, &m, &g, meth, 0, 0);
		grf_sampler_std(s, sd, &e);
		grf_sampler_mean(s, mu, &e);
		/* one datum: var = s2 - s2^2/(s2 + tau2) = s2 tau2/(s2 + tau2) */
		want = sqrt(s2 * tau2 / (s2 + tau2));
		NEAR(sd[5 * 3 + 1], want, 1e-12, "%s: posterior std at the datum "
		    "= sqrt(s2 tau2/(s2+tau2)) = %.6g (just under the noise "
		    "sqrt(tau2) = %.3g)", grf_method_name(meth), want, sqrt(tau2));
		NEAR(mu[5 * 3 + 1], y * s2 / (s2 + tau2), 1e-12, "%s: posterior "
		    "mean at the datum = y s2/(s2+tau2)", grf_method_name(meth));
		grf_sampler_free(s);
		new_sampler(&s, &m, &g, meth, 1, 0);
		grf_sampler_std(s, sd, &e);
		NEAR(sd[17], sqrt(s2), 1e-14, "%s: prior std = sqrt(sigma2)",
		    grf_method_name(meth));
		grf_sampler_free(s);
		grf_model_free(&m);
	}
}

typedef struct collect {
	float *z;
	size_t nx, ny;
} collect;

static int
collect_slice(void *ctx, size_t k, size_t ix, const float *slice, rq_err *e)
{
	collect *c = ctx;

	(void)e;
	memcpy(c->z + (k * c->nx + ix) * c->ny, slice, c->ny * sizeof *slice);
	return RQ_OK;
}

/* Sampler s on the nx x ny grid g: 10 realizations with 1 thread = with 3
 * threads, and one at a time = a run of 10, bit for bit. */
static void
check_splits(grf_sampler *s, const grf_grid *g, const char *what)
{
	size_t N = g->nx * g->ny, k;
	collect a = { calloc(10 * N, sizeof(float)), g->nx, g->ny };
	collect b = { calloc(10 * N, sizeof(float)), g->nx, g->ny };
	collect c = { calloc(10 * N, sizeof(float)), g->nx, g->ny };
	int same_j, same_n = 1;
	rq_err e;

	grf_sample_run(s, 9, 0, 10, 1, collect_slice, &a, &e);
	grf_sample_run(s, 9, 0, 10, 3, collect_slice, &b, &e);
	same_j = memcmp(a.z, b.z, 10 * N * sizeof(float)) == 0;
	for (k = 0; k < 10; k++) {
		grf_sample_run(s, 9, k, 1, 1, collect_slice, &c, &e);
		same_n &= memcmp(c.z, a.z + k * N, N * sizeof(float)) == 0;
	}
	OK(same_j, "%s: 10 realizations with 1 thread = with 3 threads, bit "
	    "for bit", what);
	OK(same_n, "%s: realizations 0..9 one at a time = a run of 10", what);
	free(a.z);
	free(b.z);
	free(c.z);
}

static void
test_determinism(void)
{
	grf_model m;
	grf_grid g;
	grf_sampler *s;
	grf_method meth;

	model_se2(&m, GRF_OU, &g);
	for (meth = GRF_METHOD_DENSE; meth <= GRF_METHOD_STREAM; meth++) {
		new_sampler(&s, &m, &g, meth, 0, 1);
		check_splits(s, &g, grf_method_name(meth));
		grf_sampler_free(s);
	}
	grf_model_free(&m);
}

static void
test_crn(void)
{
	/* common random numbers: a prior fft field with a kernel of tiny
	 * length-scale (white at the grid spacing) is sqrt(sigma2) times the
	 * node's noise rng_normal_at(seed, index, node) */
	grf_model m;
	static const double ell[2] = { 1e-4, 1e-4 };
	grf_grid g = { 0, 0, 1, 1, 6, 5 };
	double z[30], err = 0;
	grf_sampler *s;
	rq_err e;
	size_t i;
	grf_method meth;

	model_init(&m, GRF_OU, 2, 4.0, ell, 0);
	for (meth = GRF_METHOD_DENSE; meth <= GRF_METHOD_STREAM; meth++) {
		err = 0;
		new_sampler(&s, &m, &g, meth, 1, 1);
		grf_sample_one(s, 5, 7, z, &e);
		for (i = 0; i < 30; i++)
			err = fmax(err, fabs(z[i] - 2 * rng_normal_at(5, 7, i)));
		OK(err < 1e-9, "%s: the noise at grid node i of realization 7 is "
		    "rng_normal_at(seed, 7, i) (max deviation %.1e)",
		    grf_method_name(meth), err);
		grf_sampler_free(s);
	}
	grf_model_free(&m);
	/* and on fft's circles per x frequency (matern52, not separable):
	 * the frequency-domain padding leaves the nodes' noise alone */
	model_init(&m, GRF_M52, 2, 4.0, ell, 0);
	err = 0;
	new_sampler(&s, &m, &g, GRF_METHOD_FFT, 1, 1);
	grf_sample_one(s, 5, 7, z, &e);
	for (i = 0; i < 30; i++)
		err = fmax(err, fabs(z[i] - 2 * rng_normal_at(5, 7, i)));
	OK(err < 1e-9, "fft matern52 (%s): the noise at grid node i of "
	    "realization 7 is rng_normal_at(seed, 7, i) (max deviation %.1e)",
	    grf_sampler_reason(s), err);
	grf_sampler_free(s);
	grf_model_free(&m);
}

static void
test_failures(void)
{
	grf_model m;
	grf_grid g = { 0, 0, 0.05, 0.05, 40, 1 };
	static const double ell_long[1] = { 3.0 }, ell[2] = { 0.3, 0.3 };
	grf_sample_opts o = { .method = GRF_METHOD_FFT, .draws = 1,
		.threads = 1 };
	grf_sampler *s;
	rq_err e;
	int rc;

	/* se, length-scale 1.5 x the 2 m domain: the minimal embedding is
	 * indefinite and the memory limit (a padding of about 3 times the
	 * minimal one) stops its growth before it gets definite */
	model_init(&m, GRF_SE, 1, 1, ell_long, 0);
	o.max_mem = 16384;
	rc = grf_sampler_new(&s, &m, &g, &o, &e);
	OK(rc == RQ_ECOMPUTE && strstr(e.msg, "eigenvalue mass"), "fft: "
	    "smooth se on a short domain is refused with the clipped mass: %s",
	    e.msg);
	o.approx = 1;
	rc = grf_sampler_new(&s, &m, &g, &o, &e);
	OK(rc == RQ_OK, "--approx accepts it");
	if (rc == RQ_OK) {
		kv_list meta = { 0 };
		grf_sampler_meta(s, &meta, &e);
		OK(kv_get(&meta, "embedding_clipped_mass") &&
		    atof(kv_get(&meta, "embedding_clipped_mass")) > 0,
		    "and records embedding_clipped_mass = %s",
		    kv_get(&meta, "embedding_clipped_mass"));
		kv_free(&meta);
		grf_sampler_free(s);
	}
	o.approx = 0;
	o.method = GRF_METHOD_AUTO;
	rc = grf_sampler_new(&s, &m, &g, &o, &e);
	OK(rc == RQ_OK && grf_sampler_method(s) == GRF_METHOD_DENSE &&
	    strstr(grf_sampler_reason(s), "indefinite"), "auto falls back to "
	    "dense: %s", rc ? e.msg : grf_sampler_reason(s));
	if (rc == RQ_OK)
		grf_sampler_free(s);
	grf_model_free(&m);
	o.max_mem = 0;

	/* nonstationary nn: auto is dense, fft refused, too large refused */
	memset(&m, 0, sizeof m);
	m.kind = GRF_NN;
	m.dim = 2;
	m.par[0] = 1;
	m.par[1] = 0.5;
	m.par[2] = 0.4;
	m.par[3] = 0.3;
	m.nugget = 1e-3;
	{
		grf_grid g2 = { 0, 0, 0.1, 0.1, 10, 10 };
		grf_grid g3 = { 0, 0, 0.1, 0.1, 100, 100 };
		o.method = GRF_METHOD_AUTO;
		rc = grf_sampler_new(&s, &m, &g2, &o, &e);
		OK(rc == RQ_OK && grf_sampler_method(s) == GRF_METHOD_DENSE,
		    "nn: auto picks dense (%s)", rc ? e.msg :
		    grf_sampler_reason(s));
		if (rc == RQ_OK)
			grf_sampler_free(s);
		rc = grf_sampler_new(&s, &m, &g3, &o, &e);
		OK(rc == RQ_EARG && strstr(e.msg, "limit"), "nn: a 10^4-node "
		    "grid is refused with the size limit: %s", e.msg);
		o.method = GRF_METHOD_FFT;
		rc = grf_sampler_new(&s, &m, &g2, &o, &e);
		OK(rc == RQ_EARG && strstr(e.msg, "stationary"), "nn: fft is "
		    "refused: %s", e.msg);
	}
	/* memory refusal with the estimate */
	model_init(&m, GRF_SE, 2, 1, ell, 0);
	{
		grf_grid g4 = { 0, 0, 0.01, 0.01, 8000, 400 };
		o.method = GRF_METHOD_AUTO;
		o.max_mem = 16.0 * 1024 * 1024;  /* the plan: about 50 MiB */
		rc = grf_sampler_new(&s, &m, &g4, &o, &e);
		OK(rc == RQ_ENOMEM && strstr(e.msg, "MiB"), "a plan beyond "
		    "max_mem is refused with its estimate: %s", e.msg);
		if (rc == RQ_OK)
			grf_sampler_free(s);
	}
	grf_model_free(&m);
	/* stream: only for kernels Markov along x */
	model_init(&m, GRF_M32, 2, 1, ell, 0);
	{
		grf_grid g5 = { 0, 0, 0.1, 0.1, 10, 10 };
		o.method = GRF_METHOD_STREAM;
		o.max_mem = 0;
		rc = grf_sampler_new(&s, &m, &g5, &o, &e);
		OK(rc == RQ_EARG && strstr(e.msg, "not Markov along x"), "stream "
		    "with a 2-D Euclidean matern32 is refused: %s", e.msg);
		o.method = GRF_METHOD_AUTO;
		rc = grf_sampler_new(&s, &m, &g5, &o, &e);
		OK(rc == RQ_OK && grf_sampler_method(s) == GRF_METHOD_FFT,
		    "auto picks fft for 2-D matern32 (%s)", rc ? e.msg :
		    grf_sampler_reason(s));
		if (rc == RQ_OK)
			grf_sampler_free(s);
	}
	grf_model_free(&m);
}

/* The embedding of a domain longer than the kernel's reach (lag at
 * which it falls below 1e-16 sigma2): a circle of n + reach nodes, not
 * 2 (n - 1); its metadata says so, and its draws (prior, and
 * conditional: kriging by convolution with the same embedding) match
 * the exact moments; the posterior mean (the same convolution) equals
 * the dense reference to MEAN_RTOL. */
static void
test_truncated(void)
{
	static const struct { const char *what; grf_kind kind; int dim;
		double ellx; size_t nx, ny, mx_max; } c[3] = {
		/* se reach 8.6 ell: 11 nodes at 0.2 (1-D), 9 at 0.25 */
		{ "1-D se", GRF_SE, 1, 0.25, 30, 1, 42 },
		{ "2-D se (separable)", GRF_SE, 2, 0.25, 17, 2, 28 },
		/* matern32 reach 23 ell: 10 nodes */
		{ "2-D matern32", GRF_M32, 2, 0.1, 16, 2, 28 },
	};
	int k, prior;

	for (k = 0; k < 3; k++)
		for (prior = 1; prior >= 0; prior--) {
			grf_model m;
			grf_grid g;
			grf_sampler *s;
			kv_list meta = { 0 };
			rq_err e;
			char what[96];
			size_t mx = 0, my = 0;
			const char *emb;

			if (c[k].dim == 1)
				model_1d(&m, c[k].kind, &g, 0);
			else
				model_se2(&m, c[k].kind, &g);
			m.par[1] = c[k].ellx;
			g.nx = c[k].nx;
			g.ny = c[k].ny;
			snprintf(what, sizeof what, "fft %s, %zu x %zu, ell_x "
			    "%g (truncated embedding) %s", c[k].what, g.nx,
			    g.ny, c[k].ellx, prior ? "prior" : "conditional");
			if (new_sampler(&s, &m, &g, GRF_METHOD_FFT, prior, 1) ==
			    RQ_OK) {
				grf_sampler_meta(s, &meta, &e);
				emb = kv_get(&meta, "embedding");
				if (emb)
					sscanf(emb, "%zu x %zu", &mx, &my);
				OK(mx >= g.nx && mx <= c[k].mx_max && mx < 2 *
				    (g.nx - 1), "%s: embedding %s along x is "
				    "n + reach, below the minimal 2 (n - 1) = %zu",
				    what, emb ? emb : "?", 2 * (g.nx - 1));
				kv_free(&meta);
				grf_sampler_free(s);
			} else
				OK(0, "%s: set-up", what);
			test_mc(what, &m, &g, GRF_METHOD_FFT, prior);
			if (!prior)   /* the kriging convolution, to 1e-8 */
				test_mean_reference(what, &m, &g,
				    GRF_METHOD_FFT);
			grf_model_free(&m);
		}
}

/* Data off the grid lattice on it refined: a 2-D model on the 0.25
 * grid of model_se2 (x0 = 0, y0 = -0.5) with its 7 data moved by half
 * a cell in x (rx = 2) and/or to thirds of a cell in y (ry = 3), one
 * of them outside the grid; or the 1-D profile's data at thirds of its
 * 0.2 cells (rx = 3). */
static void
model_refined(grf_model *m, grf_kind kind, grf_grid *g, int rx, int ry)
{
	int i;

	if (ry == 0) {      /* profile */
		model_1d(m, kind, g, 0);
		for (i = 0; i < 6; i++)
			m->data.x[i] += 0.2 * (double)(i % 3) / rx;
		m->data.x[5] = 4.2 + 0.2 / rx;  /* beyond x1 = 3.8 */
		return;
	}
	model_se2(m, kind, g);
	for (i = 0; i < 7; i++) {
		if (rx > 1 && i % 2 == 0)
			m->data.x[2 * i] += 0.25 / rx;
		if (ry > 1 && i % 3 != 1)
			m->data.x[2 * i + 1] += 0.25 * (double)(1 + i % 2) / ry;
	}
	m->data.x[2 * 6] = -0.25 - 0.25 / rx;  /* outside the grid */
}

static int
has_refinement(const grf_sampler *s, const char *want)
{
	char buf[64];

	snprintf(buf, sizeof buf, "refined %s,", want);
	return grf_sampler_method(s) == GRF_METHOD_FFT &&
	    strstr(grf_sampler_reason(s), buf) != NULL;
}

static void
test_refined(void)
{
	/* auto: the method auto picks (ou and profiles: stream) */
	static const struct { const char *what; grf_kind kind; int rx, ry;
		const char *r; grf_method meth; } c[] = {
		{ "2-D se (separable), half cells in x", GRF_SE, 2, 1, "2 x 1",
		    GRF_METHOD_AUTO },
		{ "2-D se (separable), thirds in y", GRF_SE, 1, 3, "1 x 3",
		    GRF_METHOD_AUTO },
		{ "2-D matern32 (2-D embedding), half cells in x, thirds in y",
		    GRF_M32, 2, 3, "2 x 3", GRF_METHOD_AUTO },
		{ "2-D ou (separable), half cells in x, thirds in y", GRF_OU,
		    2, 3, "2 x 3", GRF_METHOD_FFT },
		{ "1-D matern32, thirds of a cell", GRF_M32, 3, 0, "3",
		    GRF_METHOD_FFT },
	};
	size_t k;

	for (k = 0; k < sizeof c / sizeof c[0]; k++) {
		grf_model m;
		grf_grid g;
		grf_sampler *s;
		kv_list meta = { 0 };
		rq_err e;
		char what[128];

		model_refined(&m, c[k].kind, &g, c[k].rx, c[k].ry);
		if (c[k].ry)
			g.nx = 5;   /* 20 nodes for the MC */
		snprintf(what, sizeof what, "fft %s", c[k].what);
		if (new_sampler(&s, &m, &g, c[k].meth, 0, 1) == RQ_OK) {
			OK(has_refinement(s, c[k].r), "%s: %s is fft on the "
			    "lattice refined %s (%s)", what,
			    grf_method_name(c[k].meth), c[k].r,
			    grf_sampler_reason(s));
			grf_sampler_meta(s, &meta, &e);
			OK(kv_get(&meta, "lattice_refinement") && strcmp(kv_get(
			    &meta, "lattice_refinement"), c[k].r) == 0,
			    "%s: metadata lattice_refinement = %s", what,
			    kv_get(&meta, "lattice_refinement"));
			kv_free(&meta);
			grf_sampler_free(s);
		} else
			OK(0, "%s: set-up", what);
		test_mean_reference(what, &m, &g, GRF_METHOD_FFT);
		test_mc(what, &m, &g, GRF_METHOD_FFT, 0);
		grf_model_free(&m);
	}
}

/* The output grid's noise on a refined lattice is still the grid
 * node's rng_normal_at(seed, index, node): a nearly white field (ell
 * 1e-4 cells) conditioned on data half a cell off the grid, whose
 * kriging correction at the grid nodes is nil, is 2 w_node + mean. */
static void
test_refined_crn(void)
{
	grf_model m;
	static const double ell[2] = { 1e-4, 1e-4 };
	double x[4] = { 0.5, 1.0 / 3, 3.5, 2 + 2.0 / 3 }, y[2] = { 1, -1 };
	grf_grid g = { 0, 0, 1, 1, 6, 5 };
	double z[30], err = 0;
	grf_sampler *s;
	rq_err e;
	size_t i;

	model_init(&m, GRF_SE, 2, 4.0, ell, 1e-3);
	model_data(&m, 2, x, y);
	if (new_sampler(&s, &m, &g, GRF_METHOD_FFT, 0, 1)) {
		OK(0, "refined crn: set-up");
		return;
	}
	OK(has_refinement(s, "2 x 3"), "refined crn: %s",
	    grf_sampler_reason(s));
	grf_sample_one(s, 5, 7, z, &e);
	for (i = 0; i < 30; i++)
		err = fmax(err, fabs(z[i] - 2 * rng_normal_at(5, 7, i)));
	OK(err < 1e-9, "fft on the lattice refined 2 x 3: the noise at grid "
	    "node i of realization 7 is rng_normal_at(seed, 7, i) (max "
	    "deviation %.1e)", err);
	grf_sampler_free(s);
	grf_model_free(&m);
}

static void
test_refined_determinism(void)
{
	grf_model m;
	grf_grid g;
	grf_sampler *s;
	int r;

	for (r = 0; r < 2; r++) {  /* separable (se), 2-D (matern32) */
		model_refined(&m, r ? GRF_M32 : GRF_SE, &g, 2, 3);
		new_sampler(&s, &m, &g, GRF_METHOD_FFT, 0, 1);
		check_splits(s, &g, r ? "fft refined matern32 2 x 3" :
		    "fft refined se 2 x 3");
		grf_sampler_free(s);
		grf_model_free(&m);
	}
}

/* Data beyond the refinement limit: fft (auto and asked for) conditions
 * on them off the lattice (the draw's interpolant, issue 13; before it
 * auto fell back to dense and fft refused); data needing two
 * refinements with no common one up to the limit (1/3 and 1/7: 21)
 * likewise; the memory estimate counts the refined lattice. */
static void
test_refined_limit(void)
{
	grf_model m;
	grf_grid g;
	grf_sample_opts o = { .method = GRF_METHOD_AUTO, .draws = 1,
		.threads = 1 };
	grf_sampler *s;
	rq_err e;
	int rc;

	model_se2(&m, GRF_SE, &g);
	m.data.x[2 * 3] += 0.25 / (GRF_REFINE_MAX + 1);
	rc = grf_sampler_new(&s, &m, &g, &o, &e);
	OK(rc == RQ_OK && grf_sampler_method(s) == GRF_METHOD_FFT &&
	    strstr(grf_sampler_reason(s), "off the lattice"), "a datum at 1/%d "
	    "of a cell: auto is fft off the lattice (%s)", GRF_REFINE_MAX + 1,
	    rc ? e.msg : grf_sampler_reason(s));
	if (rc == RQ_OK)
		grf_sampler_free(s);
	o.method = GRF_METHOD_FFT;
	rc = grf_sampler_new(&s, &m, &g, &o, &e);
	OK(rc == RQ_OK, "... and so is --method fft (%s)", rc ? e.msg :
	    grf_sampler_reason(s));
	if (rc == RQ_OK)
		grf_sampler_free(s);
	m.data.x[2 * 3] = 0.25 * 3 + 0.25 / 3;
	m.data.x[2 * 5 + 1] = -0.5 + 0.25 * 3 / 7;
	m.data.x[2 * 4 + 1] = -0.5 + 0.25 / 3;
	rc = grf_sampler_new(&s, &m, &g, &o, &e);
	OK(rc == RQ_OK && strstr(grf_sampler_reason(s), "off the lattice"),
	    "y at 1/3 and 3/7 of a cell: fft off the lattice (%s)", rc ? e.msg
	    : grf_sampler_reason(s));
	if (rc == RQ_OK)
		grf_sampler_free(s);
	m.data.x[2 * 5 + 1] = -0.5 + 0.25 * 3 / 5;  /* 1/3 and 3/5: 15 */
	o.method = GRF_METHOD_AUTO;
	rc = grf_sampler_new(&s, &m, &g, &o, &e);
	OK(rc == RQ_OK && has_refinement(s, "3 x 15"), "x at 1/3, y at 1/3 "
	    "and 3/5 of a cell: fft on the lattice refined 3 x 15 (%s)",
	    rc ? e.msg : grf_sampler_reason(s));
	if (rc == RQ_OK) {
		/* the estimate counts the refined lattice: a limit just
		 * below it is refused with it */
		double mem = grf_sampler_mem(s);
		grf_sampler_free(s);
		OK(mem > 15 * 9 * (double)(g.nx * g.ny) * 8, "its memory "
		    "estimate %.0f bytes counts the refined lattice", mem);
		o.max_mem = mem * 0.5;
		rc = grf_sampler_new(&s, &m, &g, &o, &e);
		OK(rc == RQ_ENOMEM && strstr(e.msg, "refined 3 x 15"), "half "
		    "that as max_mem is refused: %s", e.msg);
		if (rc == RQ_OK)
			grf_sampler_free(s);
	}
	grf_model_free(&m);
}


/* ---- data anywhere (issue 13) ---- */

/* n scattered data (rng_uniform-free: an irrational rotation, so that no
 * two share a lattice) over [-0.3, 2.1] x [-0.7, 0.5] around the 0.25 grid
 * of model_se2 (x 0 .. 1.75 or 1.0, y -0.5 .. 0.25): off the lattice,
 * some outside the region; or, with rows, on the paper's layout in
 * miniature: 3 rows at y = -0.5 + 0.3048 j (off the y lattice but the
 * first), x at 0.19 steps (off the x lattice). */
static void
model_off2(grf_model *m, grf_kind kind, grf_grid *g, int rows)
{
	double x[2 * 12], y[12];
	size_t n = rows ? 9 : 12, i;

	model_se2(m, kind, g);   /* its model and grid, other data */
	free(m->data.x);
	free(m->data.y);
	for (i = 0; i < n; i++) {
		if (rows == 2) {   /* three rows at each of three x */
			x[2 * i] = -0.23 + 0.19 * (double)(i / 3);
			x[2 * i + 1] = -0.5 + 0.3048 * (double)(i % 3);
		} else if (rows) {
			x[2 * i] = -0.2 + 0.19 * (double)i;
			x[2 * i + 1] = -0.5 + 0.3048 * (double)(i % 3);
		} else {
			x[2 * i] = -0.3 + 2.4 * fmod(0.6180339887 * (double)(i +
			    1), 1.0);
			x[2 * i + 1] = -0.7 + 1.2 * fmod(0.4142135624 * (double)
			    (i + 1), 1.0);
		}
		y[i] = 0.3 + 0.5 * sin(1.7 * (double)i) + 0.1 * x[2 * i];
	}
	model_data(m, n, x, y);
	g->nx = 5;
}

/* model_1d's profile with n data at 0.617 m steps from x = -0.31 (off
 * its 0.2 lattice, one before the grid and one beyond it), or with on
 * at 0.6 m steps from 0 (on it); with n > 7 the grid is 40 m long (201
 * nodes), many reaches of the kernel. */
static void
model_off1(grf_model *m, grf_kind kind, grf_grid *g, int n, int on)
{
	double x[66], y[66];
	int i;

	model_1d(m, kind, g, 0);
	free(m->data.x);
	free(m->data.y);
	for (i = 0; i < n; i++) {
		x[i] = on ? 0.6 * i : -0.31 + 0.617 * i;
		y[i] = cos(2.1 * x[i]) - 0.1 + 0.05 * x[i];
	}
	model_data(m, (size_t)n, x, y);
	if (n > 7)
		g->nx = 201;
}

/* The frame's conditioning_error_bound is there and within the goal. */
static void
check_bound(const grf_sampler *s, const char *what)
{
	kv_list meta = { 0 };
	rq_err e;
	const char *b;
	double cb = 1, mb = 1;

	grf_sampler_meta(s, &meta, &e);
	b = kv_get(&meta, "conditioning_error_bound");
	OK(b && sscanf(b, "covariance %lg sigma2, mean %lg", &cb, &mb) == 2 &&
	    cb <= GRF_COND_TOL && mb <= GRF_COND_TOL, "%s: "
	    "conditioning_error_bound = %s", what, b ? b : "(none)");
	kv_free(&meta);
}

static void
test_offlattice(void)
{
	/* ell: the model's length-scales times this; mc: 2 the 1e4-draw
	 * check and the determinism, 1 the determinism alone, 0 neither
	 * (1-D matern32 takes a 300-fold refinement of the interpolant;
	 * 2-D matern52, whose interpolant would need the lattice refined,
	 * and the rough 2-D kernels take the lattice's kriging) */
	static const struct { const char *what; grf_kind kind; int layout;
		grf_method meth; double ell; int mc; } c[] = {
		{ "2-D se, the paper's rows in miniature", GRF_SE, 1,
		    GRF_METHOD_FFT, 1, 2 },
		{ "2-D se, scattered and outside", GRF_SE, 0, GRF_METHOD_FFT,
		    1, 2 },
		{ "2-D matern52, scattered and outside", GRF_M52, 0,
		    GRF_METHOD_FFT, 4, 2 },
		/* the Euclidean Matern family where the interpolant cannot
		 * meet the goal: the lattice's kriging plus its residual */
		{ "2-D matern32, scattered and outside", GRF_M32, 0,
		    GRF_METHOD_FFT, 1, 2 },
		{ "2-D matern12, scattered and outside", GRF_M12, 0,
		    GRF_METHOD_FFT, 1, 2 },
		{ "2-D matern32, the paper's rows in miniature", GRF_M32, 1,
		    GRF_METHOD_FFT, 1, 2 },
		{ "2-D matern12, three rows at each x", GRF_M12, 5,
		    GRF_METHOD_FFT, 1, 2 },
		{ "1-D matern52, off and outside", GRF_M52, 2, GRF_METHOD_FFT,
		    1, 2 },
		{ "1-D matern32, off and outside", GRF_M32, 2, GRF_METHOD_FFT,
		    1, 1 },
		{ "1-D se, off and outside", GRF_SE, 2, GRF_METHOD_FFT, 1, 2 },
		{ "1-D se, 40 m (std over the data in reach)", GRF_SE, 3,
		    GRF_METHOD_FFT, 1, 1 },
		{ "1-D matern52, 40 m (std over the data in reach)", GRF_M52, 3,
		    GRF_METHOD_FFT, 1, 1 },
		/* ou (and a profile's matern12) under fft: the x bridge */
		{ "2-D ou, scattered and outside", GRF_OU, 0, GRF_METHOD_FFT,
		    1, 2 },
		{ "2-D ou, the paper's rows in miniature", GRF_OU, 1,
		    GRF_METHOD_FFT, 1, 2 },
		{ "2-D ou, three rows at each x (a bridge cell of three)",
		    GRF_OU, 5, GRF_METHOD_FFT, 1, 2 },
		{ "1-D ou, off and outside", GRF_OU, 2, GRF_METHOD_FFT, 1, 2 },
		{ "1-D matern12, off and outside", GRF_M12, 2, GRF_METHOD_FFT,
		    1, 2 },
		{ "1-D ou, 40 m (std over the data in reach)", GRF_OU, 3,
		    GRF_METHOD_FFT, 1, 1 },
		{ "2-D ou, scattered and outside", GRF_OU, 0,
		    GRF_METHOD_STREAM, 1, 2 },
		{ "2-D ou, the paper's rows in miniature", GRF_OU, 1,
		    GRF_METHOD_STREAM, 1, 2 },
		{ "1-D matern32, off and outside", GRF_M32, 2,
		    GRF_METHOD_STREAM, 1, 2 },
		{ "1-D matern52, off and outside", GRF_M52, 2,
		    GRF_METHOD_STREAM, 1, 2 },
		{ "1-D ou, off and outside", GRF_OU, 2, GRF_METHOD_STREAM, 1,
		    2 },
		{ "1-D matern52, 40 m (std over the data in reach)", GRF_M52, 3,
		    GRF_METHOD_STREAM, 1, 0 },
		/* data on the lattice (every 3 nodes): the same local --std */
		{ "1-D se, 40 m on the lattice (std in reach)", GRF_SE, 4,
		    GRF_METHOD_FFT, 1, 0 },
		{ "1-D matern52, 40 m on the lattice (std in reach)", GRF_M52,
		    4, GRF_METHOD_FFT, 1, 0 },
		{ "1-D matern52, 40 m on the lattice (std in reach)", GRF_M52,
		    4, GRF_METHOD_STREAM, 1, 0 },
		{ "1-D ou, 40 m on the lattice (std in reach)", GRF_OU, 4,
		    GRF_METHOD_STREAM, 1, 0 },
	};
	size_t k;
	int d;

	for (k = 0; k < sizeof c / sizeof c[0]; k++) {
		grf_model m;
		grf_grid g;
		grf_sampler *s;
		char what[128];

		if (c[k].layout >= 2 && c[k].layout <= 4)
			model_off1(&m, c[k].kind, &g, c[k].layout >= 3 ? 66 :
			    7, c[k].layout == 4);
		else
			model_off2(&m, c[k].kind, &g, c[k].layout == 5 ? 2 :
			    c[k].layout);
		for (d = 0; d < m.dim; d++)
			m.par[1 + d] *= c[k].ell;
		snprintf(what, sizeof what, "%s %s", grf_method_name(c[k].meth),
		    c[k].what);
		if (new_sampler(&s, &m, &g, c[k].meth, 0, 1) == RQ_OK) {
			if (c[k].meth == GRF_METHOD_FFT && c[k].layout != 4)
				check_bound(s, what);
			if (c[k].mc)
				check_splits(s, &g, what);
			grf_sampler_free(s);
		} else
			OK(0, "%s: set-up", what);
		test_mean_reference(what, &m, &g, c[k].meth);
		if (c[k].mc > 1)
			test_mc(what, &m, &g, c[k].meth, 0);
		grf_model_free(&m);
	}
	/* no nugget: the lattice kriging's correction by FFT bounds its
	 * error with the data covariance's own smallest eigenvalue */
	{
		static const char what[] = "fft 2-D matern32, scattered and "
		    "outside, no nugget";
		grf_model m;
		grf_grid g;
		grf_sampler *s;

		model_off2(&m, GRF_M32, &g, 0);
		m.nugget = 0;
		if (new_sampler(&s, &m, &g, GRF_METHOD_FFT, 0, 1) == RQ_OK) {
			check_bound(s, what);
			OK(strstr(grf_sampler_reason(s), "the correction by FFT") !=
			    NULL, "%s: the correction by FFT (%s)", what,
			    grf_sampler_reason(s));
			check_splits(s, &g, what);
			grf_sampler_free(s);
		} else
			OK(0, "%s: set-up", what);
		test_mean_reference(what, &m, &g, GRF_METHOD_FFT);
		test_mc(what, &m, &g, GRF_METHOD_FFT, 0);
		grf_model_free(&m);
	}
}

/* fft on a 2-D embedding that is not separable (matern12, 32, 52 and
 * matern nu = 1.2; issue 13): each x frequency has its own cross-track
 * circle.  On a 48 x 12 grid (dx 0.1, dy 0.4, ell 0.1 x 0.3) the circles
 * differ by frequency (the metadata's embedding says a..b); prior and
 * conditional draws (six data on the lattice) match the exact moments
 * (1e4 draws: every node's mean, and the covariance of every node with
 * each of 13 nodes spread over the grid, i = 0, 47, 94, ...), the
 * kriging mean (the same circles, by convolution) equals the dense
 * reference to 1e-8, and the draws are deterministic across threads and
 * splits. */
static void
test_xf(void)
{
	static const grf_kind kinds[4] = { GRF_M12, GRF_M32, GRF_M52,
		GRF_MATERN };
	static const double ell[2] = { 0.1, 0.3 };
	int k, prior, i;

	for (k = 0; k < 4; k++) {
		grf_model m;
		grf_grid g = { 0, 0, 0.1, 0.4, 48, 12 };
		double x[12], y[6];

		model_init(&m, kinds[k], 2, 0.8, ell, 0.01);
		if (kinds[k] == GRF_MATERN)
			m.par[3] = 1.2;
		m.mean = GRF_MEAN_CONST;
		m.nbeta = 1;
		m.beta[0] = 0.3;
		for (i = 0; i < 6; i++) {
			x[2 * i] = 0.1 * (double)((17 * i + 3) % 48);
			x[2 * i + 1] = 0.4 * (double)((5 * i + 1) % 12);
			y[i] = 0.3 + 0.5 * sin(1.7 * i);
		}
		model_data(&m, 6, x, y);
		for (prior = 1; prior >= 0; prior--) {
			char what[128];
			grf_sampler *s;
			kv_list meta = { 0 };
			rq_err e;
			size_t mx = 0, a = 0, b = 0;
			const char *emb;

			snprintf(what, sizeof what, "fft 2-D %s%s, 48 x 12, a "
			    "cross-track circle per x frequency, %s",
			    grf_kind_name(kinds[k]), kinds[k] == GRF_MATERN ?
			    " nu 1.2" : "", prior ? "prior" : "conditional");
			if (new_sampler(&s, &m, &g, GRF_METHOD_FFT, prior, 1) ==
			    RQ_OK) {
				grf_sampler_meta(s, &meta, &e);
				emb = kv_get(&meta, "embedding");
				OK(emb && sscanf(emb, "%zu x %zu..%zu", &mx, &a,
				    &b) == 3 && a < b, "%s: embedding %s", what,
				    emb ? emb : "(none)");
				check_splits(s, &g, what);
				kv_free(&meta);
				grf_sampler_free(s);
			} else
				OK(0, "%s: set-up", what);
			test_mc_sub(what, &m, &g, GRF_METHOD_FFT, prior, 47);
			if (!prior)
				test_mean_reference(what, &m, &g,
				    GRF_METHOD_FFT);
		}
		grf_model_free(&m);
	}
}

/* Where the interpolant cannot meet the goal: ou (spectral tail ~ h)
 * with fft asked for is refused naming the bound, auto takes stream;
 * 2-D matern32, whose interpolant misses the goal too, is fft by the
 * lattice's kriging under auto, on a small grid and a large one; so is
 * matern52 whose interpolant would need a refined lattice beyond
 * --max-mem, and a --max-mem below the kriging's need sends auto to
 * dense. */
static void
test_offlattice_refusals(void)
{
	grf_model m;
	grf_grid g;
	grf_sample_opts o = { .method = GRF_METHOD_FFT, .draws = 1,
		.threads = 1 };
	grf_sampler *s;
	rq_err e;
	int rc;

	/* ou's x is its bridge; its y, beyond the 512 lateral nodes that
	 * take the data's y as extra cross-track rows, would be the
	 * interpolant's */
	model_off2(&m, GRF_OU, &g, 0);
	g.ny = 513;
	rc = grf_sampler_new(&s, &m, &g, &o, &e);
	OK(rc == RQ_EARG && strstr(e.msg, "aliasing error") &&
	    strstr(e.msg, "goal of 1e-10") && strstr(e.msg, "data's y"),
	    "ou off the lattice across 513 lateral nodes, fft: refused naming "
	    "the bound along y (%s)", rc ? e.msg : "accepted");
	if (rc == RQ_OK)
		grf_sampler_free(s);
	o.method = GRF_METHOD_AUTO;
	rc = grf_sampler_new(&s, &m, &g, &o, &e);
	OK(rc == RQ_OK && grf_sampler_method(s) == GRF_METHOD_STREAM,
	    "... auto is stream");
	if (rc == RQ_OK)
		grf_sampler_free(s);
	grf_model_free(&m);

	/* 2-D matern32: the interpolant misses the goal; the lattice's
	 * kriging plus its residual takes it, on a small grid and on one
	 * beyond the dense method's limit (8000 nodes) */
	model_off2(&m, GRF_M32, &g, 0);
	rc = grf_sampler_new(&s, &m, &g, &o, &e);
	OK(rc == RQ_OK && grf_sampler_method(s) == GRF_METHOD_FFT &&
	    strstr(grf_sampler_reason(s), "kriging at the data"), "2-D "
	    "matern32 off the lattice, auto: fft by the lattice's kriging (%s)",
	    rc ? e.msg : grf_sampler_reason(s));
	if (rc == RQ_OK)
		grf_sampler_free(s);
	g.nx = 200;
	g.ny = 40;
	rc = grf_sampler_new(&s, &m, &g, &o, &e);
	OK(rc == RQ_OK && grf_sampler_method(s) == GRF_METHOD_FFT, "... and "
	    "on 8000 nodes (%s)", rc ? e.msg : grf_sampler_reason(s));
	if (rc == RQ_OK)
		grf_sampler_free(s);
	grf_model_free(&m);

	/* matern52: its interpolant would need the lattice refined (there
	 * 10 x 14 times the nodes, more than 64 MiB); the lattice's kriging
	 * fits within it */
	model_off2(&m, GRF_M52, &g, 0);
	o.max_mem = 64 << 20;
	rc = grf_sampler_new(&s, &m, &g, &o, &e);
	OK(rc == RQ_OK && grf_sampler_method(s) == GRF_METHOD_FFT &&
	    strstr(grf_sampler_reason(s), "kriging at the data"), "2-D "
	    "matern52 off the lattice, auto, --max-mem 64M: fft by the "
	    "lattice's kriging (%s)", rc ? e.msg : grf_sampler_reason(s));
	if (rc == RQ_OK)
		grf_sampler_free(s);
	o.max_mem = 1 << 16;
	rc = grf_sampler_new(&s, &m, &g, &o, &e);
	OK(rc == RQ_OK && grf_sampler_method(s) == GRF_METHOD_DENSE &&
	    strstr(grf_sampler_reason(s), "more than --max-mem"), "... "
	    "--max-mem 64K: dense (%s)", rc ? e.msg : grf_sampler_reason(s));
	if (rc == RQ_OK)
		grf_sampler_free(s);
	grf_model_free(&m);
}

int
main(void)
{
	grf_model m;
	grf_grid g;
	static const grf_kind kinds[3] = { GRF_SE, GRF_M32, GRF_OU };
	peer_case pc[NPEER];
	int i;

	for (i = 0; i < 3; i++) {
		char what[64];
		model_se2(&m, kinds[i], &g);
		snprintf(what, sizeof what, "2-D %s dense", grf_kind_name(kinds[i]));
		test_mean_reference(what, &m, &g, GRF_METHOD_DENSE);
		snprintf(what, sizeof what, "2-D %s fft", grf_kind_name(kinds[i]));
		test_mean_reference(what, &m, &g, GRF_METHOD_FFT);
		grf_model_free(&m);
	}
	model_se2(&m, GRF_OU, &g);
	test_mean_reference("2-D ou stream", &m, &g, GRF_METHOD_STREAM);
	grf_model_free(&m);
	model_1d(&m, GRF_M52, &g, 0);
	test_mean_reference("1-D matern52 dense", &m, &g, GRF_METHOD_DENSE);
	test_mean_reference("1-D matern52 fft", &m, &g, GRF_METHOD_FFT);
	test_mean_reference("1-D matern52 stream", &m, &g, GRF_METHOD_STREAM);
	grf_model_free(&m);
	model_1d(&m, GRF_M32, &g, 1);
	test_mean_reference("1-D matern32, a datum off the lattice, stream",
	    &m, &g, GRF_METHOD_STREAM);
	grf_model_free(&m);
	model_1d(&m, GRF_M12, &g, 1);
	test_mean_reference("1-D matern12, a datum off the lattice, dense", &m,
	    &g, GRF_METHOD_DENSE);
	grf_model_free(&m);

	pc[0].what = "2-D se";
	pc[1].what = "2-D matern32";
	pc[2].what = "1-D matern52";
	pc[3].what = "1-D matern12, a datum off the lattice";
	model_se2(&pc[0].m, GRF_SE, &pc[0].g);
	model_se2(&pc[1].m, GRF_M32, &pc[1].g);
	model_1d(&pc[2].m, GRF_M52, &pc[2].g, 0);
	model_1d(&pc[3].m, GRF_M12, &pc[3].g, 1);
	test_mean_sklearn(pc, NPEER);
	for (i = 0; i < NPEER; i++)
		grf_model_free(&pc[i].m);

	test_variance();
	test_xf();

	model_se2(&m, GRF_SE, &g);
	g.nx = 5; /* 20 nodes, 210 covariance entries */
	test_mc("dense se conditional", &m, &g, GRF_METHOD_DENSE, 0);
	test_mc("fft se conditional", &m, &g, GRF_METHOD_FFT, 0);
	test_mc("dense se prior", &m, &g, GRF_METHOD_DENSE, 1);
	test_mc("fft se prior", &m, &g, GRF_METHOD_FFT, 1);
	grf_model_free(&m);
	model_se2(&m, GRF_OU, &g);
	g.nx = 5;
	test_mc("fft ou conditional", &m, &g, GRF_METHOD_FFT, 0);
	test_mc("stream ou conditional", &m, &g, GRF_METHOD_STREAM, 0);
	test_mc("stream ou prior", &m, &g, GRF_METHOD_STREAM, 1);
	grf_model_free(&m);
	model_1d(&m, GRF_M32, &g, 0);
	test_mc("fft 1-D matern32 conditional", &m, &g, GRF_METHOD_FFT, 0);
	test_mc("dense 1-D matern32 conditional", &m, &g, GRF_METHOD_DENSE, 0);
	test_mc("stream 1-D matern32 conditional", &m, &g, GRF_METHOD_STREAM, 0);
	test_mc("stream 1-D matern32 prior", &m, &g, GRF_METHOD_STREAM, 1);
	grf_model_free(&m);
	model_1d(&m, GRF_M52, &g, 1);
	test_mc("stream 1-D matern52 conditional, a datum off the lattice", &m,
	    &g, GRF_METHOD_STREAM, 0);
	grf_model_free(&m);

	test_offlattice();
	test_offlattice_refusals();
	test_truncated();
	test_refined();
	test_refined_crn();
	test_refined_determinism();
	test_refined_limit();
	test_determinism();
	test_crn();
	test_failures();
	return tap_done();
}
