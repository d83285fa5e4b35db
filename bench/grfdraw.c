/*
 * grfdraw — draws one realization of the Gaussian random field of a
 * grf-model file (its kernel, parameters, mean and nugget; its data are
 * ignored) at grid or random points, as CSV x,y,z (x,z in one
 * dimension), for the grf-fit tests and benchmarks.
 *
 *   grfdraw MODEL SEED grid NX NY DX DY      (NY = 1: one dimension)
 *   grfdraw MODEL SEED random N X Y          (Y = 0: one dimension)
 *
 * The draw is exact: z = m(x) + L e + sqrt(nugget) e', L the Cholesky
 * factor of the kernel's covariance, e, e' standard normals from the
 * counter-based generator (seed, streams 0 and 1); on a grid with a
 * separable kernel (se, ou) L = Lx (x) Ly, so large grids cost
 * O(nx^3 + ny^3 + n (nx + ny)).
 */
#include <lapacke.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "csvio.h"
#include "grf_kernel.h"
#include "grf_model.h"
#include "rng.h"

/* Jitter on the diagonal so that smooth kernels factorise. */
#define DRAW_JITTER 1e-10

int
main(int argc, char **argv)
{
	grf_model m;
	grf_kernel k;
	rq_err e;
	FILE *fp;
	double *x, *z, *K;
	uint64_t seed;
	size_t n, i, j, nx = 0, ny = 1;
	int dim, grid;

	if (argc < 7) {
		fprintf(stderr, "usage: grfdraw MODEL SEED grid NX NY DX DY | "
		    "random N X Y\n");
		return 2;
	}
	if (!(fp = fopen(argv[1], "r")) || grf_model_read(fp, argv[1], &m,
	    &e) != RQ_OK) {
		fprintf(stderr, "grfdraw: %s\n", fp ? e.msg : argv[1]);
		return 1;
	}
	fclose(fp);
	seed = strtoull(argv[2], NULL, 10);
	grid = strcmp(argv[3], "grid") == 0;
	if (grid) {
		double dx = atof(argv[6]), dy = argc > 7 ? atof(argv[7]) : 1;
		nx = strtoul(argv[4], NULL, 10);
		ny = strtoul(argv[5], NULL, 10);
		dim = ny > 1 ? 2 : 1;
		n = nx * ny;
		x = malloc(n * 2 * sizeof *x);
		for (j = 0; j < ny; j++)
			for (i = 0; i < nx; i++) {
				x[(j * nx + i) * dim] = (double)i * dx;
				if (dim == 2)
					x[(j * nx + i) * dim + 1] = (double)j * dy;
			}
	} else {
		double X = atof(argv[5]), Y = atof(argv[6]);
		n = strtoul(argv[4], NULL, 10);
		dim = Y > 0 ? 2 : 1;
		x = malloc(n * 2 * sizeof *x);
		for (i = 0; i < n; i++) {
			x[i * dim] = X * rng_uniform_at(seed, RNG_STREAM_TAG(7), 2 * i);
			if (dim == 2)
				x[i * dim + 1] = Y * rng_uniform_at(seed,
				    RNG_STREAM_TAG(7), 2 * i + 1);
		}
	}
	if (dim != m.dim) {
		fprintf(stderr, "grfdraw: the model has %d dimensions, the points "
		    "%d\n", m.dim, dim);
		return 2;
	}
	grf_model_kernel(&m, &k);
	z = malloc(n * sizeof *z);
	if (grid && dim == 2 && grf_kernel_separable(m.kind)) {
		size_t a, b, c;
		double *Lx = malloc(nx * nx * sizeof *Lx), *Ly = malloc(ny * ny *
		    sizeof *Ly), *T = malloc(n * sizeof *T);
		for (b = 0; b < nx; b++)
			for (a = b; a < nx; a++)
				Lx[a + nx * b] = grf_kernel_factor(&k, 0, x[a * 2] -
				    x[b * 2], NULL) + (a == b ? DRAW_JITTER : 0);
		for (b = 0; b < ny; b++)
			for (a = b; a < ny; a++)
				Ly[a + ny * b] = grf_kernel_factor(&k, 1, x[a * nx * 2 +
				    1] - x[b * nx * 2 + 1], NULL) + (a == b ? DRAW_JITTER :
				    0);
		if (LAPACKE_dpotrf(LAPACK_COL_MAJOR, 'L', (lapack_int)nx, Lx,
		    (lapack_int)nx) || LAPACKE_dpotrf(LAPACK_COL_MAJOR, 'L',
		    (lapack_int)ny, Ly, (lapack_int)ny)) {
			fprintf(stderr, "grfdraw: covariance not positive definite\n");
			return 1;
		}
		/* field at (i, j) = (Lx E Ly')_ij, E[i + nx j] = normal j*nx+i */
		for (b = 0; b < ny; b++)
			for (a = 0; a < nx; a++) {
				double t = 0;
				for (c = 0; c <= a; c++)
					t += Lx[a + nx * c] * rng_normal_at(seed, 0,
					    b * nx + c);
				T[a + nx * b] = t;
			}
		for (b = 0; b < ny; b++)
			for (a = 0; a < nx; a++) {
				double t = 0;
				for (c = 0; c <= b; c++)
					t += T[a + nx * c] * Ly[b + ny * c];
				z[b * nx + a] = sqrt(k.sigma2) * t;
			}
		free(Lx);
		free(Ly);
		free(T);
	} else {
		double *ev = malloc(n * sizeof *ev);
		K = malloc(n * n * sizeof *K);
		if (!K || !ev)
			return 1;
		for (j = 0; j < n; j++)
			for (i = j; i < n; i++)
				K[i + n * j] = grf_kernel_eval(&k, x + i * dim, x + j * dim,
				    NULL) + (i == j ? DRAW_JITTER * k.sigma2 : 0);
		if (LAPACKE_dpotrf(LAPACK_COL_MAJOR, 'L', (lapack_int)n, K,
		    (lapack_int)n) != 0) {
			fprintf(stderr, "grfdraw: covariance not positive definite\n");
			return 1;
		}
		for (i = 0; i < n; i++)
			ev[i] = rng_normal_at(seed, 0, i);
		for (i = 0; i < n; i++) {
			double s = 0;
			for (j = 0; j <= i; j++)
				s += K[i + n * j] * ev[j];
			z[i] = s;
		}
		free(K);
		free(ev);
	}
	printf("# drawn by grfdraw from %s, seed %s\n", argv[1], argv[2]);
	printf(dim == 2 ? "x,y,z\n" : "x,z\n");
	for (i = 0; i < n; i++) {
		double row[3];
		row[0] = x[i * dim];
		if (dim == 2)
			row[1] = x[i * dim + 1];
		row[dim] = z[i] + grf_model_mean(&m, x + i * dim) +
		    sqrt(m.nugget) * rng_normal_at(seed, 1, i);
		csvio_write_row(stdout, row, (size_t)dim + 1, NULL);
	}
	free(x);
	free(z);
	grf_model_free(&m);
	return fflush(stdout) != 0;
}
