/*
 * tire_eval.c — times tire_eval (ns per call) for the point and the
 * enveloping contact, bilinear and bicubic road, on a rough 2 cm grid
 * road (8 m x 2.4 m), with the wheel rolling along it at 10 m/s with slip
 * and camber: the inputs of the calls are precomputed so only tire_eval
 * is timed.  Usage: tire_eval [calls [nrib npt]] (default 400000 calls,
 * the default plan 3 x 15).  Prints one line per case.  Run by
 * bench/tire.sh.
 */
#define _GNU_SOURCE
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "rgrd.h"
#include "road.h"
#include "tire.h"

#define NPATH 4096    /* distinct wheel states cycled through */

static road *
rough_road(void)
{
	FILE *fp = tmpfile();
	rgrd_writer *w;
	rgrd_reader *r;
	rgrd_info gi = { .nx = 401, .ny = 121, .nlayers = 1, .x0 = -1,
		.y0 = -1.2, .dx = 0.02, .dy = 0.02 };
	float sl[121];
	road *rd = NULL;
	rq_err e;
	size_t i, j;

	if (!fp || rgrd_writer_new(&w, fp, "mem", 0, &e))
		return NULL;
	rgrd_writer_begin(w, &gi, "z", NULL, &e);
	for (i = 0; i < gi.nx; i++) {
		for (j = 0; j < gi.ny; j++) {
			double x = gi.x0 + gi.dx * (double)i, y = gi.y0 + gi.dy * (double)j;

			sl[j] = (float)(0.01 * sin(7.1 * x + 0.3) * cos(3.3 * y) +
			    0.005 * sin(31 * x) * sin(17 * y + 1));
		}
		rgrd_writer_slice(w, sl, &e);
	}
	rgrd_writer_end(w, &e);
	rgrd_writer_free(w);
	rewind(fp);
	rgrd_reader_new(&r, fp, "mem", &e);
	rgrd_reader_next(r, &gi, &e);
	if (road_from_rgrd(&rd, r, &gi, &e))
		fprintf(stderr, "tire_eval: %s\n", e.msg);
	rgrd_reader_free(r);
	fclose(fp);
	return rd;
}

int
main(int argc, char **argv)
{
	long n = argc > 1 ? atol(argv[1]) : 400000, i;
	road *rd = rough_road();
	tire_in *path = malloc(NPATH * sizeof *path);
	tire_params p;
	double sink = 0;
	int c, b, k;

	if (!rd || !path || n <= 0)
		return 1;
	tire_params_default(&p);
	if (argc > 3 && (tire_param_set(&p, "nrib", argv[2], NULL) ||
	    tire_param_set(&p, "npt", argv[3], NULL)))
		return 2;
	for (k = 0; k < NPATH; k++) {
		double psi = 0.02 * sin(k * 0.01), phi = 0.01;
		double cp = cos(psi), sp = sin(psi), cf = cos(phi), sf = sin(phi);
		double A[9] = { cp, -sp * cf, sp * sf, sp, cp * cf, -cp * sf,
			0, sf, cf };
		tire_in *in = &path[k];

		memset(in, 0, sizeof *in);
		in->c[0] = 6.0 * k / NPATH;
		in->c[1] = 0.3;
		in->c[2] = p.r0 - 0.02 + 0.005 * sin(k * 0.05);
		memcpy(in->A, A, sizeof A);
		in->v[0] = 10;
		in->v[1] = 0.2;
		in->v[2] = 0.05 * cos(k * 0.05);
		for (b = 0; b < 3; b++)
			in->w[b] = 10.5 / p.r0 * A[3 * b + 1];
	}
	for (b = 0; b < 2; b++) {
		road_set_interp(rd, b ? ROAD_BICUBIC : ROAD_BILINEAR);
		for (c = 0; c < 2; c++) {
			double s[2] = { 0.001, -0.0005 }, ds[2], t0;
			tire_out o;

			p.contact = c ? TIRE_ENVELOPING : TIRE_POINT;
			t0 = cli_now();
			for (i = 0; i < n; i++) {
				tire_eval(&p, rd, &path[i % NPATH], s, &o, ds);
				sink += o.fz;
			}
			printf("%s %s %.0f ns/call road_evals %d\n",
			    b ? "bicubic" : "bilinear",
			    c ? "enveloping" : "point", (cli_now() - t0) / n * 1e9,
			    c ? p.plan.n + 1 : 1);
		}
	}
	{
		double t0 = cli_now(), z, gx, gy;

		road_set_interp(rd, ROAD_BICUBIC);
		for (i = 0; i < n * 10; i++) {
			road_eval(rd, 6.0 * (double)(i % 100003) / 100003, 0.3 +
			    0.1 * (double)(i % 7), &z, &gx, &gy, NULL);
			sink += z;
		}
		printf("bicubic road_eval %.1f ns/call\n", (cli_now() - t0) /
		    (double)(n * 10) * 1e9);
	}
	free(path);
	road_free(rd);
	return sink == 0;   /* keeps the loops */
}
