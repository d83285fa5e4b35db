/*
 * grfstream_time — times the stream method of grf-sample on a road grid
 * (one core, no output: each slice is summed into a checksum so the work
 * cannot be skipped) and reports the peak resident memory:
 *
 *   grfstream_time KIND NX NY DX DY ND XSPAN [REPS]
 *
 * KIND ou (2-D when NY > 1, else a 1-D profile) or matern12/32/52 (1-D,
 * NY = 1); sigma2 = 1e-5 m^2, ell_x = 0.8 m, ell_y = 0.4 m; ND data at
 * pseudo-random off-grid positions in [0, XSPAN] x [0, (NY-1) DY] with
 * nugget 1e-6 m^2 (ND = 0: unconditional).  Prints "kind nx ny nd
 * plan_s draw_s points_per_s maxrss_MB checksum", draw_s the best of
 * REPS draws (realization indices 0..REPS-1).  The 1-mile road at 2 cm x
 * 5 cm: grfstream_time ou 80467 80 0.02 0.05 600 14.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/resource.h>

#include "cli.h"
#include "grf_stream.h"
#include "rng.h"

void openblas_set_num_threads(int);

typedef struct sink {
	long ny;
	double sum;
} sink;

static int
consume(void *ctx, long ix, const double *z)
{
	sink *s = ctx;
	long j;

	(void)ix;
	for (j = 0; j < s->ny; j++)
		s->sum += z[j];
	return 0;
}

int
main(int argc, char **argv)
{
	grf_kernel k;
	grf_stream *st;
	rq_err e;
	struct rusage ru;
	long nx, ny, nd, i;
	int kind, dim, reps, r;
	double dx, dy, span, t0, tplan, best = INFINITY, *xd, *zd;
	double p[3] = { log(1e-5), log(0.8), log(0.4) };
	sink sk = { 0, 0 };

	if (argc < 8) {
		fprintf(stderr, "usage: grfstream_time KIND NX NY DX DY ND XSPAN "
		    "[REPS]\n");
		return 2;
	}
	openblas_set_num_threads(1);
	kind = grf_kind_parse(argv[1]);
	nx = atol(argv[2]);
	ny = atol(argv[3]);
	dx = atof(argv[4]);
	dy = atof(argv[5]);
	nd = atol(argv[6]);
	span = atof(argv[7]);
	reps = argc > 8 ? atoi(argv[8]) : 3;
	dim = kind == GRF_OU && ny > 1 ? 2 : 1;
	if (kind < 0 || grf_kernel_init(&k, (grf_kind)kind, dim) != 0) {
		fprintf(stderr, "grfstream_time: bad kernel %s\n", argv[1]);
		return 2;
	}
	grf_kernel_set(&k, p);
	xd = malloc(sizeof(double) * (size_t)(2 * nd + 1));
	zd = malloc(sizeof(double) * (size_t)(nd + 1));
	for (i = 0; i < nd; i++) {
		double u = rng_uniform_at(1, RNG_STREAM_TAG(77), 2 * (uint64_t)i);
		double v = rng_uniform_at(1, RNG_STREAM_TAG(77), 2 * (uint64_t)i
		    + 1);
		xd[dim * i] = u * span;
		if (dim == 2)
			xd[dim * i + 1] = v * (double)(ny - 1) * dy;
		zd[i] = 3e-3 * sin(xd[dim * i] * 2.1) * cos(v * 5);
	}
	t0 = cli_now();
	if (grf_stream_new(&st, &k, 0, dx, nx, 0, dy, ny, xd, zd, nd, 1e-6,
	    &e) != RQ_OK) {
		fprintf(stderr, "grfstream_time: %s\n", e.msg);
		return 1;
	}
	tplan = cli_now() - t0;
	sk.ny = ny;
	for (r = 0; r < reps; r++) {
		t0 = cli_now();
		if (grf_stream_draw(st, 42, (uint64_t)r, consume, &sk, &e)) {
			fprintf(stderr, "grfstream_time: %s\n", e.msg);
			return 1;
		}
		t0 = cli_now() - t0;
		if (t0 < best)
			best = t0;
	}
	getrusage(RUSAGE_SELF, &ru);
	printf("%s %ld %ld %ld %.4f %.4f %.4g %.1f %.6g\n", argv[1], nx, ny, nd,
	    tplan, best, (double)nx * (double)ny / best,
	    (double)ru.ru_maxrss / 1024.0, sk.sum);
	grf_stream_free(st);
	free(xd);
	free(zd);
	return 0;
}
