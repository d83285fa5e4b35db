/*
 * grflik_time — times one log-likelihood + gradient evaluation of the
 * dense path (squared exponential, 2-D, n random points), best of
 * `reps`, with `threads` BLAS threads: `grflik_time N [REPS] [THREADS]`.
 * Prints "n seconds".  For the time-versus-n curve of the benchmarks.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "cli.h"
#include "grf_lik.h"
#include "rng.h"

void openblas_set_num_threads(int);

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
