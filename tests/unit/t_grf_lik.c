/*
 * t_grf_lik.c — the GRF likelihood: analytic gradient against central
 * differences for every kernel, every mean model and both paths; the
 * Kronecker path against the dense path (log-likelihood and LOO, 1e-9
 * relative) on grid data; the dense log-likelihood against an explicit
 * 3-point computation; the closed-form LOO against brute-force
 * leave-one-out predictions; jitter on a singular covariance; the
 * dense path's lattice offset classes against its per-pair path (log
 * L 1e-12 relative, gradient, Fisher information) and not taken off the
 * lattice.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "grf_lik.h"
#include "rng.h"
#include "tap.h"

#define LOG_2PI 1.8378770664093454836

static rng_stream rs;

/* n scattered points (dim 2 unless dim == 1) with a smooth signal. */
static grf_data
make_scattered(size_t n, int dim)
{
	grf_data d = { n, dim, malloc(n * dim * sizeof(double)),
		malloc(n * sizeof(double)) };
	size_t i;

	for (i = 0; i < n; i++) {
		double x = 4 * rng_uniform(&rs), y = 1.5 * rng_uniform(&rs);
		d.x[i * dim] = x;
		if (dim == 2)
			d.x[i * dim + 1] = y;
		d.y[i] = sin(1.3 * x) + (dim == 2 ? 0.5 * cos(2 * y) : 0) +
		    0.1 * rng_normal(&rs) + 0.3 * x;
	}
	return d;
}

/* An nx x ny grid (irregular spacing), points in shuffled order. */
static grf_data
make_grid(size_t nx, size_t ny)
{
	size_t n = nx * ny, i, j, k;
	grf_data d = { n, 2, malloc(2 * n * sizeof(double)),
		malloc(n * sizeof(double)) };
	double *gx = malloc(nx * sizeof *gx), *gy = malloc(ny * sizeof *gy);

	gx[0] = 0;
	for (i = 1; i < nx; i++)
		gx[i] = gx[i - 1] + 0.2 + 0.3 * rng_uniform(&rs);
	gy[0] = -1;
	for (j = 1; j < ny; j++)
		gy[j] = gy[j - 1] + 0.5 + 0.5 * rng_uniform(&rs);
	for (k = 0; k < n; k++) {
		size_t p = (k * 7919) % n; /* a permutation (n not a multiple) */
		i = p % nx;
		j = p / nx;
		d.x[2 * k] = gx[i];
		d.x[2 * k + 1] = gy[j];
		d.y[k] = sin(gx[i]) * cos(gy[j]) + 0.05 * rng_normal(&rs) +
		    0.2 * gy[j];
	}
	free(gx);
	free(gy);
	return d;
}

static void
free_data(grf_data *d)
{
	free(d->x);
	free(d->y);
}

static void
random_theta(grf_lik *L, double *th)
{
	int j, np = grf_lik_kernel(L)->np;

	for (j = 0; j < grf_lik_npar(L); j++)
		th[j] = 0.6 * (rng_uniform(&rs) - 0.5);
	th[0] = log(0.8);
	if (grf_lik_npar(L) > np)
		th[np] = log(0.02); /* nugget */
}

static double
grad_error(grf_lik *L, const double *th0, int *wj)
{
	double th[GRF_MAX_KPAR + 1], g[GRF_MAX_KPAR + 1], ll, worst = 0;
	rq_err e;
	int j, np = grf_lik_npar(L);

	memcpy(th, th0, sizeof th);
	if (grf_lik_eval(L, th, &ll, g, &e) != RQ_OK) {
		printf("# eval: %s\n", e.msg);
		return INFINITY;
	}
	for (j = 0; j < np; j++) {
		double h = 1e-5, lp, lm, fd, rel;
		th[j] = th0[j] + h;
		grf_lik_eval(L, th, &lp, NULL, &e);
		th[j] = th0[j] - h;
		grf_lik_eval(L, th, &lm, NULL, &e);
		th[j] = th0[j];
		fd = (lp - lm) / (2 * h);
		rel = fabs(fd - g[j]) / fmax(fabs(fd), 1e-4 * fabs(ll));
		if (rel > worst) {
			worst = rel;
			*wj = j;
		}
	}
	return worst;
}

static void
test_gradients(void)
{
	static const char *mean_name[3] = { "zero", "const", "linear" };
	grf_data sc2 = make_scattered(40, 2), sc1 = make_scattered(30, 1);
	grf_data gr = make_grid(7, 5);
	int kind, mean, path;

	for (kind = 0; kind < GRF_NKINDS; kind++)
		for (mean = 0; mean < 3; mean++)
			for (path = 0; path < 2; path++) {
				grf_lik *L;
				rq_err e;
				double th[GRF_MAX_KPAR + 1], worst = 0, w;
				int wj = 0, t;
				const grf_data *d = path ? &gr : &sc2;
				if (path && !grf_kernel_separable((grf_kind)kind))
					continue;
				if (grf_lik_new(&L, d, (grf_kind)kind,
				    (grf_mean)mean, path ? GRF_PATH_KRON :
				    GRF_PATH_DENSE, 1, 0, &e) != RQ_OK) {
					OK(0, "new: %s", e.msg);
					continue;
				}
				if (!path) {
					/* the threaded evaluation: the same bits as one
					 * thread, then checked against differences */
					double g1[GRF_MAX_KPAR + 1], g3[GRF_MAX_KPAR + 1];
					double l1, l3;
					random_theta(L, th);
					grf_lik_eval(L, th, &l1, g1, &e);
					grf_lik_set_threads(L, 3);
					grf_lik_eval(L, th, &l3, g3, &e);
					OK(memcmp(&l1, &l3, sizeof l1) == 0 && memcmp(g1, g3,
					    (size_t)grf_lik_npar(L) * sizeof *g1) == 0,
					    "%s, mean %s, dense: 3 threads give the same "
					    "log L and gradient as 1, bit for bit",
					    grf_kind_name((grf_kind)kind), mean_name[mean]);
				}
				for (t = 0; t < 3; t++) {
					random_theta(L, th);
					w = grad_error(L, th, &wj);
					if (w > worst)
						worst = w;
				}
				OK(worst < 1e-6, "%s, mean %s, %s: gradient = central "
				    "differences (worst relative %.1e, parameter %d)",
				    grf_kind_name((grf_kind)kind), mean_name[mean],
				    path ? "kronecker" : "dense", worst, wj);
				grf_lik_free(L);
			}
	/* 1-D profiles and a fixed nugget */
	for (kind = 0; kind < GRF_NKINDS; kind++) {
		grf_lik *L;
		rq_err e;
		double th[GRF_MAX_KPAR + 1];
		int wj = 0;
		grf_lik_new(&L, &sc1, (grf_kind)kind, GRF_MEAN_LINEAR,
		    GRF_PATH_AUTO, 0, 0.01, &e);
		random_theta(L, th);
		OK(grad_error(L, th, &wj) < 1e-6, "%s, 1-D, fixed nugget: "
		    "gradient = central differences",
		    grf_kind_name((grf_kind)kind));
		grf_lik_free(L);
	}
	free_data(&sc2);
	free_data(&sc1);
	free_data(&gr);
}

static void
test_kron_vs_dense(void)
{
	grf_data gr = make_grid(9, 4);
	int kind, mean;

	for (kind = 0; kind < 2; kind++)
		for (mean = 0; mean < 3; mean++) {
			grf_lik *K, *D;
			rq_err e;
			double th[4] = { log(0.7), log(0.9), log(1.3), log(0.01) };
			double lk, ld, ook, ood, bk[3], bd[3];
			grf_lik_new(&K, &gr, (grf_kind)kind, (grf_mean)mean,
			    GRF_PATH_AUTO, 1, 0, &e);
			grf_lik_new(&D, &gr, (grf_kind)kind, (grf_mean)mean,
			    GRF_PATH_DENSE, 1, 0, &e);
			OK(grf_lik_path(K) == GRF_PATH_KRON, "grid data take the "
			    "Kronecker path automatically");
			grf_lik_eval(K, th, &lk, NULL, &e);
			grf_lik_eval(D, th, &ld, NULL, &e);
			NEAR(lk / ld, 1, 1e-9, "%s, mean %d: Kronecker log-lik %.12g "
			    "= dense %.12g", grf_kind_name((grf_kind)kind), mean,
			    lk, ld);
			grf_lik_beta(K, bk);
			grf_lik_beta(D, bd);
			if (mean)
				NEAR(bk[0], bd[0], 1e-9 * fmax(1, fabs(bd[0])),
				    "  and the same GLS intercept");
			grf_lik_loo(K, th, &ook, &e);
			grf_lik_loo(D, th, &ood, &e);
			NEAR(ook / ood, 1, 1e-9, "  and the same LOO (%.10g, %.10g)",
			    ook, ood);
			grf_lik_free(K);
			grf_lik_free(D);
		}
	free_data(&gr);
}

/* Explicit 3-point Gaussian log-density with a 3x3 inverse by cofactors. */
static void
test_explicit(void)
{
	double x[6] = { 0, 0, 1, 0.5, 2.5, -1 }, y[3] = { 0.3, -0.2, 1.1 };
	grf_data d = { 3, 2, x, y };
	grf_lik *L;
	grf_kernel k;
	rq_err e;
	double th[4] = { log(1.7), log(1.2), log(0.8), log(0.05) };
	double K[3][3], inv[3][3], det, q = 0, ll, want;
	int i, j;

	grf_kernel_init(&k, GRF_M32, 2);
	grf_kernel_set(&k, th);
	for (i = 0; i < 3; i++)
		for (j = 0; j < 3; j++)
			K[i][j] = grf_kernel_eval(&k, x + 2 * i, x + 2 * j, NULL) +
			    (i == j ? 0.05 : 0);
	det = K[0][0] * (K[1][1] * K[2][2] - K[1][2] * K[2][1]) -
	    K[0][1] * (K[1][0] * K[2][2] - K[1][2] * K[2][0]) +
	    K[0][2] * (K[1][0] * K[2][1] - K[1][1] * K[2][0]);
	for (i = 0; i < 3; i++)
		for (j = 0; j < 3; j++) {
			int a = (j + 1) % 3, b = (j + 2) % 3, c = (i + 1) % 3,
			    dd = (i + 2) % 3;
			inv[i][j] = (K[a][c] * K[b][dd] - K[a][dd] * K[b][c]) / det;
		}
	for (i = 0; i < 3; i++)
		for (j = 0; j < 3; j++)
			q += y[i] * inv[i][j] * y[j];
	want = -0.5 * q - 0.5 * log(det) - 1.5 * LOG_2PI;
	grf_lik_new(&L, &d, GRF_M32, GRF_MEAN_ZERO, GRF_PATH_DENSE, 1, 0, &e);
	grf_lik_eval(L, th, &ll, NULL, &e);
	NEAR(ll, want, 1e-12, "3 points: log-lik %.15g = explicit Gaussian "
	    "density %.15g", ll, want);
	grf_lik_free(L);
}

/* LOO: predict each point from the others with the full-data beta. */
static void
test_loo(void)
{
	grf_data d = make_scattered(25, 2);
	grf_lik *L;
	grf_kernel k;
	rq_err e;
	double th[4] = { log(0.9), log(1.1), log(0.6), log(0.03) }, loo, ll;
	double beta[3], brute = 0;
	size_t n = d.n, i, a, b;

	grf_lik_new(&L, &d, GRF_SE, GRF_MEAN_LINEAR, GRF_PATH_DENSE, 1, 0, &e);
	grf_lik_loo(L, th, &loo, &e);
	grf_lik_eval(L, th, &ll, NULL, &e);
	grf_lik_beta(L, beta);
	grf_kernel_init(&k, GRF_SE, 2);
	grf_kernel_set(&k, th);
	for (i = 0; i < n; i++) {
		/* Gaussian conditioning on the n-1 others, by Gauss-Jordan */
		size_t m = n - 1, r, c;
		double *A = malloc(m * (m + 2) * sizeof *A), mu = 0, var;
		size_t *o = malloc(m * sizeof *o);
		for (a = 0, r = 0; a < n; a++)
			if (a != i)
				o[r++] = a;
		/* augmented [K | k* | r] */
		for (r = 0; r < m; r++) {
			for (c = 0; c < m; c++)
				A[r * (m + 2) + c] = grf_kernel_eval(&k, d.x + 2 *
				    o[r], d.x + 2 * o[c], NULL) + (r == c ? 0.03 : 0);
			A[r * (m + 2) + m] = grf_kernel_eval(&k, d.x + 2 * o[r],
			    d.x + 2 * i, NULL);
			A[r * (m + 2) + m + 1] = d.y[o[r]] - beta[0] - beta[1] *
			    d.x[2 * o[r]] - beta[2] * d.x[2 * o[r] + 1];
		}
		for (c = 0; c < m; c++) {
			double piv = A[c * (m + 2) + c];
			for (b = 0; b < m + 2; b++)
				A[c * (m + 2) + b] /= piv;
			for (r = 0; r < m; r++)
				if (r != c) {
					double f = A[r * (m + 2) + c];
					for (b = 0; b < m + 2; b++)
						A[r * (m + 2) + b] -= f *
						    A[c * (m + 2) + b];
				}
		}
		var = 0.9 + 0.03;
		for (r = 0; r < m; r++) {
			double ks = grf_kernel_eval(&k, d.x + 2 * o[r], d.x + 2 * i,
			    NULL);
			mu += ks * A[r * (m + 2) + m + 1];
			var -= ks * A[r * (m + 2) + m];
		}
		mu += beta[0] + beta[1] * d.x[2 * i] + beta[2] * d.x[2 * i + 1];
		brute += -0.5 * log(var) - 0.5 * (d.y[i] - mu) * (d.y[i] - mu) /
		    var - 0.5 * LOG_2PI;
		free(A);
		free(o);
	}
	NEAR(loo / brute, 1, 1e-9, "closed-form LOO %.12g = brute-force "
	    "leave-one-out %.12g", loo, brute);
	grf_lik_free(L);
	free_data(&d);
}

/* The Kronecker Fisher information against the dense definition
 * I_ab = tr(K^-1 dK_a K^-1 dK_b) / 2 with explicit matrices. */
static void
test_fisher(void)
{
	grf_data gr = make_grid(6, 3);
	size_t n = gr.n, i, j, k;
	int kind;

	for (kind = 0; kind < 2; kind++) {
		grf_lik *L;
		grf_kernel kk;
		rq_err e;
		double th[4] = { log(0.7), log(0.9), log(1.3), log(0.02) };
		double F[16], *K = malloc(n * n * sizeof *K), *Ki = malloc(n * n *
		    sizeof *Ki), *dK[4], worst = 0;
		int a, b;
		grf_lik_new(&L, &gr, (grf_kind)kind, GRF_MEAN_ZERO, GRF_PATH_KRON,
		    1, 0, &e);
		grf_lik_fisher(L, th, F, &e);
		grf_kernel_init(&kk, (grf_kind)kind, 2);
		grf_kernel_set(&kk, th);
		for (a = 0; a < 4; a++)
			dK[a] = malloc(n * n * sizeof(double));
		for (i = 0; i < n; i++)
			for (j = 0; j < n; j++) {
				double g[3];
				K[i * n + j] = grf_kernel_eval(&kk, gr.x + 2 * i,
				    gr.x + 2 * j, g) + (i == j ? 0.02 : 0);
				for (a = 0; a < 3; a++)
					dK[a][i * n + j] = g[a];
				dK[3][i * n + j] = i == j ? 0.02 : 0;
			}
		/* Ki = K^-1 by Gauss-Jordan */
		for (i = 0; i < n * n; i++)
			Ki[i] = (i % (n + 1)) == 0;
		for (k = 0; k < n; k++) {
			double p = K[k * n + k];
			for (j = 0; j < n; j++) {
				K[k * n + j] /= p;
				Ki[k * n + j] /= p;
			}
			for (i = 0; i < n; i++)
				if (i != k) {
					double f = K[i * n + k];
					for (j = 0; j < n; j++) {
						K[i * n + j] -= f * K[k * n + j];
						Ki[i * n + j] -= f * Ki[k * n + j];
					}
				}
		}
		for (a = 0; a < 4; a++)
			for (b = 0; b < 4; b++) {
				/* tr(Ki dKa Ki dKb) = sum (Ki dKa)_ij (Ki dKb)_ji */
				double t = 0;
				size_t p2, q2, r2;
				double *A = malloc(n * n * sizeof *A), *B = malloc(n * n *
				    sizeof *B);
				for (p2 = 0; p2 < n; p2++)
					for (q2 = 0; q2 < n; q2++) {
						double sa = 0, sb = 0;
						for (r2 = 0; r2 < n; r2++) {
							sa += Ki[p2 * n + r2] * dK[a][r2 * n + q2];
							sb += Ki[p2 * n + r2] * dK[b][r2 * n + q2];
						}
						A[p2 * n + q2] = sa;
						B[p2 * n + q2] = sb;
					}
				for (p2 = 0; p2 < n; p2++)
					for (q2 = 0; q2 < n; q2++)
						t += A[p2 * n + q2] * B[q2 * n + p2];
				t *= 0.5;
				if (fabs(F[a * 4 + b] - t) / fabs(t) > worst)
					worst = fabs(F[a * 4 + b] - t) / fabs(t);
				free(A);
				free(B);
			}
		OK(worst < 1e-9, "%s: Kronecker Fisher information = dense "
		    "tr(K^-1 dK_a K^-1 dK_b)/2 (worst relative %.1e)",
		    grf_kind_name((grf_kind)kind), worst);
		{
			/* the dense path's Fisher information (by dsygst) at the
			 * same point, against the same explicit traces */
			grf_lik *Ld;
			double Fd[16], ll, g[4];
			worst = 0;
			grf_lik_new(&Ld, &gr, (grf_kind)kind, GRF_MEAN_ZERO,
			    GRF_PATH_DENSE, 1, 0, &e);
			grf_lik_keep_derivatives(Ld, &e);
			grf_lik_set_threads(Ld, 3);
			grf_lik_eval(Ld, th, &ll, g, &e);
			OK(grf_lik_fisher_dense(Ld, Fd) == 0, "%s: dense Fisher "
			    "information computed", grf_kind_name((grf_kind)kind));
			for (a = 0; a < 16; a++)
				worst = fmax(worst, fabs(Fd[a] - F[a]) / fabs(F[a]));
			OK(worst < 1e-9, "%s: dense Fisher information = the "
			    "explicit traces (worst relative %.1e)",
			    grf_kind_name((grf_kind)kind), worst);
			grf_lik_free(Ld);
		}
		for (a = 0; a < 4; a++)
			free(dK[a]);
		free(K);
		free(Ki);
		grf_lik_free(L);
	}
	free_data(&gr);
}

static void
test_jitter(void)
{
	double x[8] = { 0, 0, 0, 0, 1, 0, 2, 0 }, y[4] = { 1, 1, 2, 3 };
	grf_data d = { 4, 2, x, y };
	grf_lik *L;
	rq_err e;
	double th[3] = { 0, 0, 0 }, ll;
	int rc;

	grf_lik_new(&L, &d, GRF_SE, GRF_MEAN_ZERO, GRF_PATH_DENSE, 0, 0, &e);
	rc = grf_lik_eval(L, th, &ll, NULL, &e);
	OK(rc == RQ_OK && grf_lik_jitter(L) > 0 && isfinite(ll),
	    "a repeated point with nugget 0: jitter %g added, log-lik finite",
	    grf_lik_jitter(L));
	grf_lik_free(L);
}

/* A measured road's layout: nx stations every 5 cm from x = 730 m on 3
 * slices 1.2 m apart, the coordinates as a CSV reader sees them (printed
 * with 6 decimals and parsed back), the points in shuffled order. */
static grf_data
make_lattice(size_t nx)
{
	size_t n = 3 * nx, k;
	grf_data d = { n, 2, malloc(2 * n * sizeof(double)),
		malloc(n * sizeof(double)) };

	for (k = 0; k < n; k++) {
		size_t p = (k * 7919) % n, i = p % nx, j = p / nx;
		char buf[64];
		snprintf(buf, sizeof buf, "%.6f", 730 + 0.05 * (double)i);
		d.x[2 * k] = strtod(buf, NULL);
		snprintf(buf, sizeof buf, "%.6f", -1.2 + 1.2 * (double)j);
		d.x[2 * k + 1] = strtod(buf, NULL);
		d.y[k] = 0.02 * sin(7 * d.x[2 * k]) * cos(d.x[2 * k + 1]) +
		    0.002 * rng_normal(&rs);
	}
	return d;
}

/* The same likelihood with and without the offset classes. */
static void
test_lattice(void)
{
	grf_data lat = make_lattice(60), sc = make_scattered(40, 2);
	size_t npairs = lat.n * (lat.n + 1) / 2;
	int kind;

	for (kind = 0; kind < GRF_NKINDS; kind++) {
		grf_lik *L;
		rq_err e;
		double th[GRF_MAX_KPAR + 1], g1[GRF_MAX_KPAR + 1];
		double g0[GRF_MAX_KPAR + 1], g3[GRF_MAX_KPAR + 1], l1, l0, l3;
		double F1[(GRF_MAX_KPAR + 1) * (GRF_MAX_KPAR + 1)];
		double F0[(GRF_MAX_KPAR + 1) * (GRF_MAX_KPAR + 1)];
		/* matern's nu derivative is a central difference in nu, which
		 * magnifies the rounding by which the class offsets and the
		 * pairs' coordinate differences part */
		double tol = kind == GRF_MATERN ? 1e-8 : 1e-10;
		double gw = 0, fw = 0, gs = 0;
		size_t ncls;
		int j, np, wj = 0;
		const char *name = grf_kind_name((grf_kind)kind);

		if (grf_lik_new(&L, &lat, (grf_kind)kind, GRF_MEAN_CONST,
		    GRF_PATH_DENSE, 1, 0, &e) != RQ_OK) {
			OK(0, "new: %s", e.msg);
			continue;
		}
		ncls = grf_lik_offset_classes(L);
		if (!grf_kernel_stationary((grf_kind)kind)) {
			OK(ncls == 0, "%s (not stationary) on the lattice: no "
			    "offset classes (%zu)", name, ncls);
			grf_lik_free(L);
			continue;
		}
		OK(ncls == 60 * 3, "%s on a 60 x 3 lattice: %zu offset classes "
		    "(want 180) for %zu pairs", name, ncls, npairs);
		np = grf_lik_npar(L);
		grf_lik_keep_derivatives(L, &e);
		for (j = 0; j < np; j++)
			th[j] = 0.4 * (rng_uniform(&rs) - 0.5);
		th[0] = log(4e-4);
		th[1] = log(0.3);
		th[2] = log(2.0);
		th[np - 1] = log(4e-6);
		grf_lik_eval(L, th, &l1, g1, &e);
		grf_lik_fisher_dense(L, F1);
		grf_lik_set_threads(L, 3);
		grf_lik_eval(L, th, &l3, g3, &e);
		OK(memcmp(&l1, &l3, sizeof l1) == 0 && memcmp(g1, g3,
		    (size_t)np * sizeof *g1) == 0, "%s, offset classes: 3 "
		    "threads give the same log L and gradient as 1, bit for "
		    "bit", name);
		grf_lik_set_threads(L, 1);
		OK(grf_lik_use_offset_classes(L, 0) == 0, "%s: classes off",
		    name);
		grf_lik_eval(L, th, &l0, g0, &e);
		grf_lik_fisher_dense(L, F0);
		NEAR(l1 / l0, 1, 1e-12, "%s: log L with offset classes %.15g = "
		    "per pair %.15g", name, l1, l0);
		for (j = 0; j < np; j++)
			gs = fmax(gs, fabs(g0[j]));
		for (j = 0; j < np; j++)
			gw = fmax(gw, fabs(g1[j] - g0[j]) / gs);
		OK(gw < tol, "%s: gradient with offset classes = per pair "
		    "(worst %.1e of the largest component)", name, gw);
		for (j = 0; j < np * np; j++)
			fw = fmax(fw, fabs(F1[j] - F0[j]) / fmax(fabs(F0[j]), 1e-8 *
			    fabs(F0[0])));
		OK(fw < 10 * tol, "%s: Fisher information with offset classes = "
		    "per pair (worst relative %.1e)", name, fw);
		grf_lik_use_offset_classes(L, 1);
		gw = grad_error(L, th, &wj);
		OK(gw < 1e-6, "%s, offset classes: gradient = central "
		    "differences (worst relative %.1e, parameter %d)", name, gw,
		    wj);
		grf_lik_free(L);

		/* off the lattice: scattered points, and one station moved
		 * by 1 micrometre */
		grf_lik_new(&L, &sc, (grf_kind)kind, GRF_MEAN_CONST,
		    GRF_PATH_DENSE, 1, 0, &e);
		OK(grf_lik_offset_classes(L) == 0, "%s on scattered points: "
		    "no offset classes", name);
		grf_lik_free(L);
		lat.x[10] += 1e-6;
		grf_lik_new(&L, &lat, (grf_kind)kind, GRF_MEAN_CONST,
		    GRF_PATH_DENSE, 1, 0, &e);
		OK(grf_lik_offset_classes(L) == 0, "%s, one point 1 um off the "
		    "lattice: no offset classes", name);
		grf_lik_free(L);
		lat.x[10] -= 1e-6;
	}
	free_data(&lat);
	free_data(&sc);
}

int
main(void)
{
	rng_stream_init(&rs, 11, 0);
	test_gradients();
	test_kron_vs_dense();
	test_explicit();
	test_loo();
	test_fisher();
	test_jitter();
	test_lattice();
	return tap_done();
}
