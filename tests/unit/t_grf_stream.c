/*
 * t_grf_stream.c — the stream method against references computed here:
 *   - state-space forms: sigma2 (A Pinf)[0,0] against grf_kernel_eval,
 *     the semigroup A(s)A(t) = A(s+t), A against a Taylor/squaring
 *     matrix exponential of F, Q against Pinf - A Pinf A^T and against
 *     its own semigroup Q(2t) = A Q(t) A^T + Q(t) at tiny lags;
 *   - ou draws pathwise against the dense Cholesky draw sigma (Lx (x) Ly)
 *     w with the same white noise;
 *   - empirical mean and covariance of 2e4 draws against the exact prior
 *     and posterior (dense kriging written here), entrywise within 5
 *     Monte Carlo standard deviations (sd of a sample covariance entry
 *     sqrt((C_ii C_jj + C_ij^2)/N)); with ~1e3 entries in all, a correct
 *     sampler fails with probability ~1e-3 — and the seeds are fixed;
 *   - the posterior mean (grf_stream_mean) against dense kriging to 1e-10;
 *   - the posterior variance at a datum on the grid;
 *   - determinism, prefixes, threads, and bad arguments.
 */
#include <lapacke.h>
#include <math.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "grf_kernel.h"
#include "grf_stream.h"
#include "rng.h"
#include "tap.h"

#define TOL_SS 1e-12      /* state-space identities (unit variance) */
#define TOL_PATH 1e-10    /* stream vs dense Cholesky, same noise */
#define TOL_MEAN 1e-10    /* kriging mean vs dense */
#define NSD 5.0           /* Monte Carlo tolerance in standard deviations */
#define NDRAW 20000

static grf_kernel
mk(grf_kind kind, int dim, double sigma2, double ellx, double elly)
{
	grf_kernel k;
	double p[3] = { log(sigma2), log(ellx), log(elly) };

	grf_kernel_init(&k, kind, dim);
	grf_kernel_set(&k, p);
	return k;
}

/* ---------------------------------------------------------------- */
static void
mmul(int m, const double *a, const double *b, double *c)
{
	int i, j, l;

	for (i = 0; i < m; i++)
		for (j = 0; j < m; j++) {
			double s = 0;
			for (l = 0; l < m; l++)
				s += a[i + l * m] * b[l + j * m];
			c[i + j * m] = s;
		}
}

/* reference matrix exponential: scaling and squaring of a Taylor sum */
static void
expm_ref(int m, const double *F, double t, double *E)
{
	double X[9], T[9], P[9], S[9];
	int i, kk, sq = 0;
	double nrm = 0;

	for (i = 0; i < m * m; i++) {
		X[i] = F[i] * t;
		nrm = fmax(nrm, fabs(X[i]));
	}
	while (nrm > 0.125) {
		nrm /= 2;
		sq++;
	}
	for (i = 0; i < m * m; i++)
		X[i] = ldexp(X[i], -sq);
	memset(S, 0, sizeof S);
	memset(P, 0, sizeof P);
	for (i = 0; i < m; i++)
		S[i + i * m] = P[i + i * m] = 1;
	for (kk = 1; kk < 30; kk++) {
		mmul(m, P, X, T);
		for (i = 0; i < m * m; i++) {
			P[i] = T[i] / kk;
			S[i] += P[i];
		}
	}
	for (; sq > 0; sq--) {
		mmul(m, S, S, T);
		memcpy(S, T, sizeof T);
	}
	memcpy(E, S, sizeof(double) * m * m);
}

static void
mmulT(int m, const double *a, const double *b, double *c) /* a b^T */
{
	double bt[9];
	int i, j;

	for (i = 0; i < m; i++)
		for (j = 0; j < m; j++)
			bt[j + i * m] = b[i + j * m];
	mmul(m, a, bt, c);
}

static void
test_ss(void)
{
	static const grf_kind kinds[] = { GRF_OU, GRF_M12, GRF_M32, GRF_M52 };
	static const double lags[] = { 0, 0.01, 0.1, 0.5, 1, 2.5, 7 };
	int ki;

	for (ki = 0; ki < 4; ki++) {
		double ell = 0.7, s2 = 2.5;
		grf_kernel k = mk(kinds[ki], 1, s2, ell, 1);
		double A[9], Q[9], P[9], F[9], E[9], A1[9], A2[9], T[9], T2[9];
		double worst = 0, wexp = 0, wsg = 0, wq = 0, wqs = 0;
		const char *nm = grf_kind_name(kinds[ki]);
		int m = grf_stream_ss(&k, 0.3, A, Q, P, F), li, i;

		OK(m == (ki < 2 ? 1 : ki), "%s: state dimension %d", nm, m);
		if (m < 1)
			continue;
		for (li = 0; li < 7; li++) {
			double tau = lags[li] * ell, x0 = 0, x1 = tau;
			grf_stream_ss(&k, tau, A, Q, P, F);
			mmul(m, A, P, T);
			worst = fmax(worst, fabs(s2 * T[0] -
			    grf_kernel_eval(&k, &x1, &x0, NULL)) / s2);
			expm_ref(m, F, tau, E);
			for (i = 0; i < m * m; i++)
				wexp = fmax(wexp, fabs(E[i] - A[i]));
			/* Q = Pinf - A Pinf A^T where that is well conditioned */
			if (lags[li] >= 0.5) {
				mmulT(m, T, A, T2);
				for (i = 0; i < m * m; i++)
					wq = fmax(wq, fabs(Q[i] - (P[i] - T2[i])));
			}
		}
		NEAR(worst, 0, TOL_SS, "%s: sigma2 (A Pinf)[0,0] = k(tau) at 7 "
		    "lags 0 .. 10 ell (max rel err %.2g)", nm, worst);
		NEAR(wexp, 0, TOL_SS, "%s: closed-form A = expm(F tau) (Taylor "
		    "with squaring; max err %.2g)", nm, wexp);
		NEAR(wq, 0, TOL_SS, "%s: Q = Pinf - A Pinf A^T at lags >= ell/2 "
		    "(max err %.2g)", nm, wq);
		grf_stream_ss(&k, 0.37, A1, NULL, NULL, NULL);
		grf_stream_ss(&k, 1.21, A2, NULL, NULL, NULL);
		grf_stream_ss(&k, 1.58, A, NULL, NULL, NULL);
		mmul(m, A1, A2, T);
		for (i = 0; i < m * m; i++)
			wsg = fmax(wsg, fabs(T[i] - A[i]));
		NEAR(wsg, 0, TOL_SS, "%s: semigroup A(s) A(t) = A(s + t) "
		    "(Markov; max err %.2g)", nm, wsg);
		/* tiny lag: Q(2t) = A(t) Q(t) A(t)^T + Q(t), relative */
		{
			double t = 1e-4 * ell, Qt[9], Q2[9];
			grf_stream_ss(&k, t, A, Qt, NULL, NULL);
			grf_stream_ss(&k, 2 * t, NULL, Q2, NULL, NULL);
			mmul(m, A, Qt, T);
			mmulT(m, T, A, T2);
			for (i = 0; i < m; i++)
				wqs = fmax(wqs, fabs(T2[i + i * m] + Qt[i + i * m] -
				    Q2[i + i * m]) / Q2[i + i * m]);
			NEAR(wqs, 0, 1e-12, "%s: Q at lag 1e-4 ell accurate: "
			    "Q(2t) = A Q(t) A^T + Q(t) on the diagonal (max rel "
			    "err %.2g, Q00 = %.3g)", nm, wqs, Q2[0]);
		}
		/* Lyapunov: F Pinf + Pinf F^T = -L q L^T, only the last entry */
		grf_stream_ss(&k, 0, NULL, NULL, P, F);
		mmul(m, F, P, T);
		wq = 0;
		for (i = 0; i < m * m; i++) {
			int r = i % m, c = i / m;
			double v = T[i] + T[c + r * m];
			if (i != m * m - 1)
				wq = fmax(wq, fabs(v) * ell);
		}
		NEAR(wq, 0, TOL_SS, "%s: F Pinf + Pinf F^T vanishes but in the "
		    "noise entry (max %.2g)", nm, wq);
		NEAR(P[0], 1, TOL_SS, "%s: unit stationary variance", nm);
	}
}

/* ---------------------------------------------------------------- */
/* collecting slices */
typedef struct grab {
	long nx, ny, calls, stop_at;
	double *z;
} grab;

static int
grab_slice(void *ctx, long ix, const double *z)
{
	grab *g = ctx;

	if (ix != g->calls)
		return RQ_EDATA;
	g->calls++;
	if (ix == g->stop_at)
		return RQ_EIO;
	memcpy(g->z + ix * g->ny, z, (size_t)g->ny * sizeof *z);
	return 0;
}

/* dense covariance of grid (x-major) and data points */
static double
kpt(const grf_kernel *k, const double *a, const double *b)
{
	return grf_kernel_eval(k, a, b, NULL);
}

static void
grid_pts(double x0, double dx, long nx, double y0, double dy, long ny,
    double *pts)
{
	long i, j;

	for (i = 0; i < nx; i++)
		for (j = 0; j < ny; j++) {
			pts[2 * (i * ny + j)] = x0 + i * dx;
			pts[2 * (i * ny + j) + 1] = y0 + j * dy;
		}
}

static void
test_path(void)
{
	static const grf_kind kinds[] = { GRF_OU, GRF_OU, GRF_M12 };
	static const int dims[] = { 2, 1, 1 };
	int c;

	for (c = 0; c < 3; c++) {
		long nx = 9, ny = dims[c] == 2 ? 6 : 1, n = nx * ny, i, j;
		double x0 = -1.3, dx = 0.21, y0 = 0.4, dy = 0.15;
		grf_kernel k = mk(kinds[c], dims[c], 1.7, 0.8, 0.45);
		double *K = malloc(sizeof(double) * n * n), *pts =
		    malloc(sizeof(double) * 2 * n), *f = calloc(n, sizeof *f);
		double worst = 0;
		grab g = { nx, ny, 0, -1, malloc(sizeof(double) * n) };
		grf_stream *s;
		rq_err e;

		grid_pts(x0, dx, nx, y0, dy, ny, pts);
		for (i = 0; i < n; i++)
			for (j = 0; j < n; j++) {
				double a[2] = { pts[2 * i], pts[2 * i + 1] },
				    b[2] = { pts[2 * j], pts[2 * j + 1] };
				K[i + j * n] = kpt(&k, a, b);
			}
		LAPACKE_dpotrf(LAPACK_COL_MAJOR, 'L', n, K, n);
		for (i = 0; i < n; i++)
			for (j = 0; j <= i; j++)
				f[i] += K[i + j * n] * rng_normal_at(11, 5, j);
		OK(grf_stream_new(&s, &k, x0, dx, nx, y0, dy, ny, NULL, NULL, 0,
		    0, &e) == RQ_OK, "%s %d-D plan", grf_kind_name(kinds[c]),
		    dims[c]);
		OK(grf_stream_draw(s, 11, 5, grab_slice, &g, &e) == RQ_OK &&
		    g.calls == nx, "%s %d-D draw streams %ld slices",
		    grf_kind_name(kinds[c]), dims[c], nx);
		for (i = 0; i < n; i++)
			worst = fmax(worst, fabs(g.z[i] - f[i]));
		NEAR(worst, 0, TOL_PATH, "%s %d-D: the stream draw is the dense "
		    "Cholesky draw L w with the same white noise (max diff "
		    "%.2g)", grf_kind_name(kinds[c]), dims[c], worst);
		grf_stream_free(s);
		free(K);
		free(pts);
		free(f);
		free(g.z);
	}
}

/* ---------------------------------------------------------------- */
/* Monte Carlo against an exact covariance C (n x n) and mean mu. */
static void
mc_check(const char *what, const grf_stream *s, long nx, long ny,
    const double *mu, const double *C, int ndraw)
{
	long n = nx * ny, i, j;
	double *sum = calloc(n, sizeof *sum), *cr = calloc(n * n, sizeof *cr);
	double wm = 0, wc = 0;
	grab g = { nx, ny, 0, -1, malloc(sizeof(double) * n) };
	int r, bad_m = 0, bad_c = 0;
	rq_err e;

	for (r = 0; r < ndraw; r++) {
		g.calls = 0;
		if (grf_stream_draw(s, 2024, (uint64_t)r, grab_slice, &g, &e)) {
			OK(0, "%s: draw %d failed: %s", what, r, e.msg);
			break;
		}
		for (i = 0; i < n; i++) {
			double di = g.z[i] - mu[i];
			sum[i] += di;
			for (j = 0; j <= i; j++)
				cr[i + j * n] += di * (g.z[j] - mu[j]);
		}
	}
	for (i = 0; i < n; i++) {
		double m = sum[i] / ndraw, sd = sqrt(C[i + i * n] / ndraw);
		double z = fabs(m) / sd;
		wm = fmax(wm, z);
		bad_m += z > NSD;
		for (j = 0; j <= i; j++) {
			/* covariance about the exact mean */
			double cij = cr[i + j * n] / ndraw;
			double sdc = sqrt((C[i + i * n] * C[j + j * n] +
			    C[i + j * n] * C[i + j * n]) / ndraw);
			z = fabs(cij - C[i + j * n]) / sdc;
			wc = fmax(wc, z);
			bad_c += z > NSD;
		}
	}
	OK(bad_m == 0, "%s: mean of %d draws within %.0f sd at all %ld nodes "
	    "(worst %.2f sd)", what, ndraw, NSD, n, wm);
	OK(bad_c == 0, "%s: covariance of %d draws within %.0f sd at all %ld "
	    "entries (worst %.2f sd)", what, ndraw, NSD, n * (n + 1) / 2, wc);
	free(sum);
	free(cr);
	free(g.z);
}

/* Exact posterior of the grid given data (R&W eq. 2.23-2.24); mean and
 * covariance into mu, C (nugget > 0 or distinct points). */
static void
posterior(const grf_kernel *k, const double *pts, long n, const double *xd,
    const double *zd, long nd, double nugget, double *mu, double *C)
{
	double *Kd = malloc(sizeof(double) * nd * nd);
	double *Ksd = malloc(sizeof(double) * n * nd), *V;
	double *w = malloc(sizeof(double) * nd);
	long i, j, l;
	int D = k->dim;

	for (i = 0; i < nd; i++) {
		for (j = 0; j < nd; j++)
			Kd[i + j * nd] = kpt(k, xd + D * i, xd + D * j) +
			    (i == j ? nugget : 0);
		w[i] = zd[i];
	}
	for (i = 0; i < n; i++)
		for (j = 0; j < nd; j++)
			Ksd[j + i * nd] = kpt(k, pts + 2 * i, xd + D * j);
	LAPACKE_dpotrf(LAPACK_COL_MAJOR, 'L', nd, Kd, nd);
	LAPACKE_dpotrs(LAPACK_COL_MAJOR, 'L', nd, 1, Kd, nd, w, nd);
	V = malloc(sizeof(double) * n * nd);
	memcpy(V, Ksd, sizeof(double) * n * nd);
	/* V = L^-1 K_DS */
	LAPACKE_dtrtrs(LAPACK_COL_MAJOR, 'L', 'N', 'N', nd, n, Kd, nd, V, nd);
	for (i = 0; i < n; i++) {
		mu[i] = 0;
		for (l = 0; l < nd; l++)
			mu[i] += Ksd[l + i * nd] * w[l];
		for (j = 0; j < n; j++) {
			double s = kpt(k, pts + 2 * i, pts + 2 * j);
			for (l = 0; l < nd; l++)
				s -= V[l + i * nd] * V[l + j * nd];
			C[i + j * n] = s;
		}
	}
	free(Kd);
	free(Ksd);
	free(V);
	free(w);
}

static void
test_stats(void)
{
	/* 1-D kernels, 8 slices; 2-D ou 5 x 4 */
	static const grf_kind kinds[] = { GRF_M12, GRF_M32, GRF_M52, GRF_OU };
	static const int dims[] = { 1, 1, 1, 2 };
	int c;

	for (c = 0; c < 4; c++) {
		int D = dims[c];
		long nx = D == 2 ? 5 : 8, ny = D == 2 ? 4 : 1, n = nx * ny, i;
		double x0 = 0.5, dx = 0.3, y0 = -0.2, dy = 0.25;
		grf_kernel k = mk(kinds[c], D, 1.3, 0.9, 0.5);
		double *pts = malloc(sizeof(double) * 2 * n);
		double *C = malloc(sizeof(double) * n * n);
		double *mu = calloc(n, sizeof *mu), *mk_ = malloc(sizeof(double) *
		    n);
		/* data: inside a cell, before x0, beyond the end, on a grid
		 * node, two in one cell, repeated; in 2-D off-grid rows
		 * inside, below and above the grid, one on a row, two rows
		 * in one cell, rows met again at later x (their x-processes
		 * carried over) */
		double xd1[] = { 0.95, 0.1, 3.1, 1.4, 1.52, 1.61, 0.95 };
		double zd1[] = { 0.8, -0.5, 0.3, 1.1, 0.9, 0.7, 0.6 };
		double xd2[] = { 0.95, 0.1, 0.1, -0.5, 2.0, 0.55, 1.1, 0.3,
			1.13, 0.3, 1.7, 0.95, 0.7, -0.2, 0.95, 0.1, 1.25, 0.1,
			0.62, 0.17, 1.4, -0.5, 0.8, -0.35, 1.45, 0.17 };
		double zd2[] = { 0.8, -0.5, 0.3, 1.1, 0.9, 0.7, 0.6, 0.2, 0.5,
			0.4, -0.3, -0.1, 0.6 };
		const double *xd = D == 2 ? xd2 : xd1, *zd = D == 2 ? zd2 : zd1;
		long nd = D == 2 ? 13 : 7;
		double nugget = 0.01, worst = 0;
		char what[96];
		grf_stream *s;
		rq_err e;
		grab g = { nx, ny, 0, -1, malloc(sizeof(double) * n) };

		grid_pts(x0, dx, nx, y0, dy, ny, pts);
		for (i = 0; i < n * n; i++) {
			long a = i % n, b = i / n;
			C[i] = kpt(&k, pts + 2 * a, pts + 2 * b);
		}
		OK(grf_stream_new(&s, &k, x0, dx, nx, y0, dy, ny, NULL, NULL, 0,
		    0, &e) == RQ_OK, "%s %d-D prior plan", grf_kind_name(kinds[c]),
		    D);
		snprintf(what, sizeof what, "%s %d-D prior", grf_kind_name(
		    kinds[c]), D);
		mc_check(what, s, nx, ny, mu, C, NDRAW);
		grf_stream_free(s);

		posterior(&k, pts, n, xd, zd, nd, nugget, mu, C);
		OK(grf_stream_new(&s, &k, x0, dx, nx, y0, dy, ny, xd, zd, nd,
		    nugget, &e) == RQ_OK, "%s %d-D posterior plan (%ld data)",
		    grf_kind_name(kinds[c]), D, nd);
		g.calls = 0;
		OK(grf_stream_mean(s, grab_slice, &g, &e) == RQ_OK, "%s %d-D "
		    "kriging mean streams", grf_kind_name(kinds[c]), D);
		for (i = 0; i < n; i++)
			worst = fmax(worst, fabs(g.z[i] - mu[i]));
		NEAR(worst, 0, TOL_MEAN, "%s %d-D: stream kriging mean = dense "
		    "K_SD (K_DD + nugget I)^-1 z (max diff %.2g)",
		    grf_kind_name(kinds[c]), D, worst);
		snprintf(what, sizeof what, "%s %d-D posterior", grf_kind_name(
		    kinds[c]), D);
		mc_check(what, s, nx, ny, mu, C, NDRAW);
		grf_stream_free(s);
		(void)mk_;
		free(mk_);
		free(pts);
		free(C);
		free(mu);
		free(g.z);
	}
}

/* kriging mean on a road much longer than the kernel's reach, data all
 * along it: the skipped far data (matern) and the two-sided recursion
 * (ou) must still give the dense predictor */
static void
test_mean_long(void)
{
	static const grf_kind kinds[] = { GRF_M52, GRF_M32, GRF_OU };
	static const int dims[] = { 1, 1, 2 };
	int c;

	for (c = 0; c < 3; c++) {
		int D = dims[c];
		long nx = 400, ny = D == 2 ? 3 : 1, n = nx * ny, nd = 40, i;
		double dx = 0.1, dy = 0.2, worst = 0, scale = 0;
		grf_kernel k = mk(kinds[c], D, 0.8, 0.2, 0.3);
		double *pts = malloc(sizeof(double) * 2 * n);
		double *C = malloc(sizeof(double) * n * n);
		double *mu = malloc(sizeof(double) * n);
		double xd[80], zd[40];
		grab g = { nx, ny, 0, -1, malloc(sizeof(double) * n) };
		grf_stream *s;
		rq_err e;

		for (i = 0; i < nd; i++) {
			xd[D * i] = -1 + 42 * rng_uniform_at(3, 9, 2 * i);
			if (D == 2)
				xd[D * i + 1] = -0.1 + 0.6 * rng_uniform_at(3, 9,
				    2 * i + 1);
			zd[i] = sin(xd[D * i]);
		}
		grid_pts(0, dx, nx, 0, dy, ny, pts);
		posterior(&k, pts, n, xd, zd, nd, 0.05, mu, C);
		OK(grf_stream_new(&s, &k, 0, dx, nx, 0, dy, ny, xd, zd, nd, 0.05,
		    &e) == RQ_OK && grf_stream_mean(s, grab_slice, &g, &e) ==
		    RQ_OK, "%s %d-D: 40 m road, 40 data: mean streams",
		    grf_kind_name(kinds[c]), D);
		for (i = 0; i < n; i++) {
			worst = fmax(worst, fabs(g.z[i] - mu[i]));
			scale = fmax(scale, fabs(mu[i]));
		}
		NEAR(worst, 0, TOL_MEAN, "%s %d-D: 40 m road, 40 data: kriging "
		    "mean = dense at all %ld nodes (max diff %.2g, max |mean| "
		    "%.2g)", grf_kind_name(kinds[c]), D, n, worst, scale);
		grf_stream_free(s);
		free(pts);
		free(C);
		free(mu);
		free(g.z);
	}
}

/* posterior variance at a datum on a grid node with a small nugget:
 * close to the nugget, and its exact value */
static void
test_datum_variance(void)
{
	grf_kernel k = mk(GRF_M52, 1, 2.0, 0.6, 1);
	long nx = 12, n = nx, i, r, node = 5;
	double x0 = 0, dx = 0.1, xd[] = { 0.5, 0.83 }, zd[] = { 1.2, -0.4 };
	double nugget = 1e-4, *pts = malloc(sizeof(double) * 2 * n);
	double *C = malloc(sizeof(double) * n * n), *mu = malloc(sizeof(double)
	    * n), s1 = 0, s2 = 0, v, var, sd;
	grab g = { nx, 1, 0, -1, malloc(sizeof(double) * n) };
	grf_stream *s;
	rq_err e;

	grid_pts(x0, dx, nx, 0, 0, 1, pts);
	posterior(&k, pts, n, xd, zd, 2, nugget, mu, C);
	grf_stream_new(&s, &k, x0, dx, nx, 0, 0, 1, xd, zd, 2, nugget, &e);
	for (r = 0; r < NDRAW; r++) {
		g.calls = 0;
		grf_stream_draw(s, 99, (uint64_t)r, grab_slice, &g, &e);
		v = g.z[node] - mu[node];
		s1 += v;
		s2 += v * v;
	}
	var = s2 / NDRAW;
	sd = C[node + node * n] * sqrt(2.0 / NDRAW);
	OK(C[node + node * n] < nugget && C[node + node * n] > 0.5 * nugget,
	    "m52: exact posterior variance at the datum %.3g is just below the "
	    "nugget %.3g", C[node + node * n], nugget);
	NEAR(var, C[node + node * n], NSD * sd, "m52: empirical posterior "
	    "variance at the datum %.4g vs exact %.4g (5 sd)", var,
	    C[node + node * n]);
	for (i = 0; i < 1; i++)
		;
	grf_stream_free(s);
	free(pts);
	free(C);
	free(mu);
	free(g.z);
}

/* ---------------------------------------------------------------- */
typedef struct thr {
	const grf_stream *s;
	uint64_t index;
	grab g;
	int rc;
} thr;

static void *
thr_run(void *p)
{
	thr *t = p;
	rq_err e;

	t->rc = grf_stream_draw(t->s, 7, t->index, grab_slice, &t->g, &e);
	return NULL;
}

static void
test_determinism(void)
{
	grf_kernel k = mk(GRF_OU, 2, 1.0, 0.5, 0.3);
	grf_kernel k3 = mk(GRF_M32, 1, 1.0, 0.5, 1);
	long nx = 60, ny = 7, nshort = 25, i;
	double xd[] = { 0.31, 0.2, 1.05, 0.33, 0.5, 0.61 };
	double zd[] = { 0.3, -0.2, 0.5 };
	double xd1[] = { 0.31, 1.05, 0.5 };
	grab a = { nx, ny, 0, -1, malloc(sizeof(double) * nx * ny) };
	grab b = { nx, ny, 0, -1, malloc(sizeof(double) * nx * ny) };
	grf_stream *s, *t;
	rq_err e;
	thr th[2];
	pthread_t id[2];
	int cond, ok;

	for (cond = 0; cond < 2; cond++) {
		long nd = cond ? 3 : 0;
		grf_stream_new(&s, &k, 0, 0.05, nx, 0, 0.1, ny, xd, zd, nd, 0.01,
		    &e);
		grf_stream_new(&t, &k, 0, 0.05, nshort, 0, 0.1, ny, xd, zd, nd,
		    0.01, &e);
		a.calls = b.calls = 0;
		grf_stream_draw(s, 7, 3, grab_slice, &a, &e);
		grf_stream_draw(s, 7, 3, grab_slice, &b, &e);
		OK(!memcmp(a.z, b.z, sizeof(double) * nx * ny), "%s: same seed "
		    "and index, same bytes", cond ? "posterior" : "prior");
		b.calls = 0;
		grf_stream_draw(t, 7, 3, grab_slice, &b, &e);
		OK(b.calls == nshort && !memcmp(a.z, b.z, sizeof(double) *
		    nshort * ny), "%s: a %ld-slice road is bitwise the start of "
		    "the %ld-slice one (data within it)", cond ? "posterior" :
		    "prior", nshort, nx);
		b.calls = 0;
		grf_stream_draw(s, 7, 4, grab_slice, &b, &e);
		OK(memcmp(a.z, b.z, sizeof(double) * nx * ny) != 0, "%s: another "
		    "index, another field", cond ? "posterior" : "prior");
		/* two threads on one plan */
		for (i = 0; i < 2; i++) {
			th[i].s = s;
			th[i].index = 3 + (uint64_t)i;
			th[i].g = (grab){ nx, ny, 0, -1,
			    malloc(sizeof(double) * nx * ny) };
			pthread_create(&id[i], NULL, thr_run, &th[i]);
		}
		for (i = 0; i < 2; i++)
			pthread_join(id[i], NULL);
		OK(th[0].rc == 0 && th[1].rc == 0 && !memcmp(th[0].g.z, a.z,
		    sizeof(double) * nx * ny) && !memcmp(th[1].g.z, b.z,
		    sizeof(double) * nx * ny), "%s: two threads drawing from one "
		    "plan give the same bytes", cond ? "posterior" : "prior");
		free(th[0].g.z);
		free(th[1].g.z);
		grf_stream_free(s);
		grf_stream_free(t);
	}
	/* common random numbers: ou and m32 share the grid noise, so their
	 * prior draws are strongly correlated run by run */
	{
		grf_kernel k1 = mk(GRF_OU, 1, 1.0, 0.5, 1);
		double sab = 0, saa = 0, sbb = 0;
		grab c = { 200, 1, 0, -1, malloc(sizeof(double) * 200) };
		grab d = { 200, 1, 0, -1, malloc(sizeof(double) * 200) };
		grf_stream_new(&s, &k1, 0, 0.05, 200, 0, 0, 1, NULL, NULL, 0, 0,
		    &e);
		grf_stream_new(&t, &k3, 0, 0.05, 200, 0, 0, 1, NULL, NULL, 0, 0,
		    &e);
		grf_stream_draw(s, 7, 1, grab_slice, &c, &e);
		grf_stream_draw(t, 7, 1, grab_slice, &d, &e);
		for (i = 0; i < 200; i++) {
			sab += c.z[i] * d.z[i];
			saa += c.z[i] * c.z[i];
			sbb += d.z[i] * d.z[i];
		}
		OK(sab / sqrt(saa * sbb) > 0.5, "common random numbers: ou and "
		    "matern32 draws of one seed/index correlate (%.2f)",
		    sab / sqrt(saa * sbb));
		grf_stream_free(s);
		grf_stream_free(t);
		free(c.z);
		free(d.z);
	}
	/* the callback stops a draw */
	grf_stream_new(&s, &k3, 0, 0.05, 40, 0, 0, 1, xd1, zd, 3, 0.01, &e);
	a.calls = 0;
	a.ny = 1;
	a.stop_at = 10;
	ok = grf_stream_draw(s, 1, 1, grab_slice, &a, &e);
	OK(ok == RQ_EIO && a.calls == 11, "a callback's nonzero return stops "
	    "the draw and is returned (%d after %ld slices)", ok, a.calls);
	grf_stream_free(s);
	free(a.z);
	free(b.z);
}

static void
test_args(void)
{
	grf_kernel se = mk(GRF_SE, 1, 1, 1, 1), m2 = mk(GRF_M12, 2, 1, 1, 1);
	grf_kernel m32 = mk(GRF_M32, 2, 1, 1, 1), ou = mk(GRF_OU, 2, 1, 1, 1);
	grf_kernel m1 = mk(GRF_M52, 1, 1, 1, 1);
	double xd[] = { 0.1, 0.1, 0.1, 0.1 }, zd[] = { 1, 1 }, nanx[] = { NAN };
	grf_stream *s = (grf_stream *)&s;
	rq_err e;
	size_t per, plan;

	OK(!grf_stream_supported(&se) && !grf_stream_supported(&m2) &&
	    !grf_stream_supported(&m32) && grf_stream_supported(&ou) &&
	    grf_stream_supported(&m1), "supported: ou, 1-D matern12/32/52; "
	    "not se, 2-D matern");
	OK(grf_stream_new(&s, &se, 0, 1, 5, 0, 1, 1, NULL, NULL, 0, 0, &e) ==
	    RQ_EARG && s == NULL, "se: RQ_EARG (%s)", e.msg);
	OK(grf_stream_new(&s, &m2, 0, 1, 5, 0, 1, 1, NULL, NULL, 0, 0, &e) ==
	    RQ_EARG, "2-D matern12: RQ_EARG");
	OK(grf_stream_new(&s, &ou, 0, 0, 5, 0, 1, 2, NULL, NULL, 0, 0, &e) ==
	    RQ_EARG, "dx = 0: RQ_EARG");
	OK(grf_stream_new(&s, &ou, 0, 1, 0, 0, 1, 2, NULL, NULL, 0, 0, &e) ==
	    RQ_EARG, "nx = 0: RQ_EARG");
	OK(grf_stream_new(&s, &ou, 0, 1, 5, 0, -1, 2, NULL, NULL, 0, 0, &e) ==
	    RQ_EARG, "dy < 0: RQ_EARG");
	OK(grf_stream_new(&s, &m1, 0, 1, 5, 0, 1, 2, NULL, NULL, 0, 0, &e) ==
	    RQ_EARG, "1-D kernel with ny = 2: RQ_EARG");
	OK(grf_stream_new(&s, &m1, 0, 1, 5, 0, 1, 1, xd, zd, 1, -1, &e) ==
	    RQ_EARG, "negative nugget: RQ_EARG");
	OK(grf_stream_new(&s, &m1, 0, 1, 5, 0, 1, 1, NULL, zd, 1, 0, &e) ==
	    RQ_EARG, "data without coordinates: RQ_EARG");
	OK(grf_stream_new(&s, &m1, 0, 1, 5, 0, 1, 1, nanx, zd, 1, 0, &e) ==
	    RQ_EARG, "NaN coordinate: RQ_EARG (%s)", e.msg);
	OK(grf_stream_new(&s, &ou, 0, 1, 5, 0, 1, 2, xd, zd, 2, 0, &e) ==
	    RQ_ECOMPUTE, "repeated point, nugget 0: RQ_ECOMPUTE (%s)", e.msg);
	OK(grf_stream_new(&s, &ou, 0, 1, 5, 0, 1, 2, xd, zd, 2, 1e-3, &e) ==
	    RQ_OK, "repeated point with a nugget: fine");
	OK(grf_stream_draw(s, 0, 0, NULL, NULL, &e) == RQ_EARG,
	    "draw without a callback: RQ_EARG");
	grf_stream_free(s);
	grf_stream_free(NULL);
	plan = grf_stream_mem(&ou, 80, 600, &per);
	OK(plan < 8u << 20 && per < 1u << 20, "memory of an 80-row plan with "
	    "600 data: %zu + %zu per draw bytes, whatever nx", plan, per);
}

int
main(void)
{
	test_ss();
	test_path();
	test_stats();
	test_mean_long();
	test_datum_variance();
	test_determinism();
	test_args();
	return tap_done();
}
