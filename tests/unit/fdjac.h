/*
 * fdjac.h — the analytic-against-central-differences check of the GGL
 * Jacobian shared by t_mbd_dae and t_mbd_user (include after
 * mbd_int.h).
 */
#ifndef RQ_TEST_FDJAC_H
#define RQ_TEST_FDJAC_H

#include <stdlib.h>

/* The worst |dF/dy + cj dF/dy' - J| / (1 + |.|) over the dense n x n J
 * (column-major), by central differences of the residual at (t, y, yp). */
static double
fd_worst(mbd_dae *d, double t, double cj, double *y, double *yp,
    const double *J, long n)
{
	double *F1 = malloc((size_t)n * sizeof *F1);
	double *F2 = malloc((size_t)n * sizeof *F2), worst = 0;
	long i, j;

	for (j = 0; j < n; j++) {
		double h = 1e-6 * (1 + fabs(y[j])), sy = y[j], syp = yp[j];
		y[j] = sy + h;
		yp[j] = syp + cj * h;
		mbd_dae_residual(d, t, y, yp, F1);
		y[j] = sy - h;
		yp[j] = syp - cj * h;
		mbd_dae_residual(d, t, y, yp, F2);
		y[j] = sy;
		yp[j] = syp;
		for (i = 0; i < n; i++) {
			double f = (F1[i] - F2[i]) / (2 * h);
			worst = fmax(worst, fabs(f - J[j * n + i]) / (1 + fabs(f)));
		}
	}
	free(F1);
	free(F2);
	return worst;
}

#endif
