/*
 * grflik_time — times one log-likelihood + gradient evaluation of the
 * dense path (squared exponential, 2-D, n random points), best of
 * `reps`, with `threads` BLAS threads: `grflik_time N [REPS] [THREADS]`.
 * Prints "n seconds".  For the time-versus-n curve of the benchmarks.
 * `grflik_time N REPS 1 ratio` instead compares, in CPU time (best of
 * REPS), one evaluation with its gradient of matern32 and of se to
 * LAPACK's dpotrf + dpotri of the same covariance, and prints the
 * ratios (the dense path's overhead over the factorisation it needs).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <lapacke.h>

#include "cli.h"
#include "grf_lik.h"
#include "rng.h"

void openblas_set_num_threads(int);

static double
cpu_now(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* CPU seconds, best of reps: one evaluation with gradient of kind, and
 * dpotrf + dpotri of its covariance (rebuilt from the kernel each time
 * outside the timing). */
static int
ratio(size_t n, int reps)
{
	grf_kind kinds[2] = { GRF_M32, GRF_SE };
	grf_data d = { n, 2, malloc(2 * n * sizeof(double)),
		malloc(n * sizeof(double)) };
	double th[4] = { 0, log(0.8), log(0.5), log(0.01) }, ll, g[4];
	double *K = malloc(n * n * sizeof *K);
	size_t i, j;
	int k, r;

	for (i = 0; i < n; i++) {
		d.x[2 * i] = 20 * rng_uniform_at(1, 0, 2 * i);
		d.x[2 * i + 1] = 4 * rng_uniform_at(1, 0, 2 * i + 1);
		d.y[i] = sin(d.x[2 * i]) + 0.1 * rng_normal_at(1, 1, i);
	}
	for (k = 0; k < 2; k++) {
		grf_lik *L;
		grf_kernel kn;
		rq_err e;
		double te = INFINITY, tl = INFINITY, t0;
		if (grf_lik_new(&L, &d, kinds[k], GRF_MEAN_ZERO, GRF_PATH_DENSE,
		    1, 0, &e) != RQ_OK)
			return 1;
		grf_kernel_init(&kn, kinds[k], 2);
		grf_kernel_set(&kn, th);
		for (r = 0; r < reps; r++) {
			t0 = cpu_now();
			grf_lik_eval(L, th, &ll, g, &e);
			t0 = cpu_now() - t0;
			te = t0 < te ? t0 : te;
			for (j = 0; j < n; j++)
				for (i = j; i < n; i++)
					K[i + n * j] = grf_kernel_eval(&kn, d.x + 2 * i,
					    d.x + 2 * j, NULL) + (i == j ? 0.01 : 0);
			t0 = cpu_now();
			LAPACKE_dpotrf(LAPACK_COL_MAJOR, 'L', (lapack_int)n, K,
			    (lapack_int)n);
			LAPACKE_dpotri(LAPACK_COL_MAJOR, 'L', (lapack_int)n, K,
			    (lapack_int)n);
			t0 = cpu_now() - t0;
			tl = t0 < tl ? t0 : tl;
		}
		printf("n %zu %-8s evaluation+gradient %.4f s  dpotrf+dpotri "
		    "%.4f s  ratio %.2f\n", n, grf_kind_name(kinds[k]), te, tl,
		    te / tl);
		grf_lik_free(L);
	}
	free(K);
	free(d.x);
	free(d.y);
	return 0;
}

int
main(int argc, char **argv)
{
	size_t n = argc > 1 ? strtoul(argv[1], NULL, 10) : 1000, i;
	int reps = argc > 2 ? atoi(argv[2]) : 3, r;
	grf_data d = { n, 2, malloc(2 * n * sizeof(double)),
		malloc(n * sizeof(double)) };
	double th[4] = { 0, log(0.8), log(0.5), log(0.01) }, ll, g[4];
	double best = INFINITY;
	grf_lik *L;
	rq_err e;

	if (argc > 4 && strcmp(argv[4], "ratio") == 0) {
		/* OpenBLAS started serial, as the programs run it: its idle
		 * threads, set to 1 only after loading, spin in sched_yield
		 * and had tripled the n = 600 evaluation */
		cli_blas_serial(argv);
		return ratio(n, reps);
	}
	if (argc > 3)
		openblas_set_num_threads(atoi(argv[3]));
	for (i = 0; i < n; i++) {
		d.x[2 * i] = 20 * rng_uniform_at(1, 0, 2 * i);
		d.x[2 * i + 1] = 4 * rng_uniform_at(1, 0, 2 * i + 1);
		d.y[i] = sin(d.x[2 * i]) + 0.1 * rng_normal_at(1, 1, i);
	}
	if (grf_lik_new(&L, &d, GRF_SE, GRF_MEAN_ZERO, GRF_PATH_DENSE, 1, 0,
	    &e) != RQ_OK) {
		fprintf(stderr, "grflik_time: %s\n", e.msg);
		return 1;
	}
	for (r = 0; r < reps; r++) {
		double t0 = cli_now();
		if (grf_lik_eval(L, th, &ll, g, &e) != RQ_OK) {
			fprintf(stderr, "grflik_time: %s\n", e.msg);
			return 1;
		}
		t0 = cli_now() - t0;
		if (t0 < best)
			best = t0;
	}
	printf("%zu %.6f\n", n, best);
	grf_lik_free(L);
	free(d.x);
	free(d.y);
	return 0;
}
