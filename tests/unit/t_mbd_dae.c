/*
 * t_mbd_dae.c — the GGL residual and its Jacobian as a whole, on a 3D
 * model that uses every joint type, both drivers and every force
 * element, and on Andrews' mechanism:
 *   - the analytic Jacobian dF/dy + cj dF/dy' against plain central
 *     finite differences of the residual, column by column, at random
 *     states (Euler parameters of any length, random multipliers);
 *   - the sparse (CSC) assembly equals the dense one, and no nonzero of
 *     the dense Jacobian falls outside the sparsity structure;
 *   - the column-coloured finite-difference Jacobian against the
 *     analytic one, with far fewer residual calls than columns;
 *   - consistent initial conditions: F(y0, y0') = 0, and for Andrews the
 *     initial accelerations of the Test Set for IVP Solvers.
 */
#include <stdio.h>
#include <stdlib.h>

#include "mbd_int.h"
#include "fdjac.h"
#include "tap.h"

static const char every_joint[] =
    "[model]\n"
    "gravity = 0.3 -1.2 -9.81\n"
    "[ground]\n"
    "marker.a = 0.1 0.2 0.3 x 0.4 y -0.2\n"
    "marker.b = -0.4 0.5 0.1 zx 0.2 0.3 1 1 0 0\n"
    "marker.c = 0.7 -0.3 0.2 quat 0.9 0.1 -0.3 0.2\n"
    "[curve stop]\n"
    "x = -0.5 0 0.2 0.6\n"
    "y = -400 0 50 900\n"
    "interp = pchip\n"
    "[curve damp]\n"
    "x = -3 0 3\n"
    "y = -60 0 20\n"
    "[curve push]\n"
    "x = 0 0.5 1\n"
    "y = 1 3 -2\n"
    "interp = pchip\n"
    "[body B1]\n"
    "mass = 1.3\n"
    "inertia = 0.11 0.13 0.17 0.01 -0.02 0.015\n"
    "cm = 0.05 -0.02 0.03\n"
    "position = 0.2 0.1 -0.1\n"
    "orientation = z 0.3 y 0.2\n"
    "velocity = 0.1 0.2 -0.1\n"
    "angular_velocity = 0.5 -0.3 0.8\n"
    "marker.s = -0.1 0.05 0.2\n"
    "marker.r = 0.3 0.1 -0.05 x 0.3\n"
    "marker.f = 0.1 0.3 0.1 z 0.4\n"
    "[body B2]\n"
    "mass = 0.7\n"
    "inertia = 0.05 0.06 0.04\n"
    "position = 0.5 0.2 0.0\n"
    "orientation = x 0.2\n"
    "marker.r = 0 0.1 0.1 x 0.2\n"
    "marker.p = 0.1 -0.1 0 y 0.5\n"
    "marker.u = 0.2 0 0.1\n"
    "[body B3]\n"
    "mass = 0.4\n"
    "inertia = 0.02 0.03 0.025\n"
    "position = 0.7 0.0 0.3\n"
    "marker.p = 0 0 0.1 y 0.4\n"
    "marker.c = 0.1 0.1 0 x -0.3\n"
    "marker.k = -0.1 0 0.2\n"
    "[body B4]\n"
    "mass = 0.9\n"
    "inertia = 0.04 0.05 0.06\n"
    "position = 0.9 0.3 0.1\n"
    "orientation = y 0.7\n"
    "marker.c = 0 0 0 x -0.2\n"
    "marker.u = 0.1 0.2 -0.1 xdeg 90\n"
    "marker.f = 0.2 0 0\n"
    "[body B5]\n"
    "mass = 0.6\n"
    "inertia = 0.03 0.02 0.04\n"
    "position = 1.1 0.4 0.0\n"
    "marker.u = 0 0 0 ydeg 90\n"
    "marker.x = 0.1 0.1 0.1\n"
    "marker.b = -0.1 0.2 0 z 1\n"
    "[body B6]\n"
    "mass = 0.5\n"
    "inertia = 0.02 0.02 0.02\n"
    "position = 1.3 0.2 -0.2\n"
    "marker.x = 0 0 0.1 y 0.3\n"
    "marker.d = 0.2 -0.1 0\n"
    "marker.q = -0.1 0 0.05\n"
    "[joint j1]\n"
    "type = spherical\n"
    "i = ground.a\n"
    "j = B1.s\n"
    "[joint j2]\n"
    "type = revolute\n"
    "i = B1.r\n"
    "j = B2.r\n"
    "[joint j3]\n"
    "type = prismatic\n"
    "i = B2.p\n"
    "j = B3.p\n"
    "[joint j4]\n"
    "type = cylindrical\n"
    "i = B3.c\n"
    "j = B4.c\n"
    "[joint j5]\n"
    "type = universal\n"
    "i = B4.u\n"
    "j = B5.u\n"
    "[joint j6]\n"
    "type = fixed\n"
    "i = B5.x\n"
    "j = B6.x\n"
    "[joint j7]\n"
    "type = distance\n"
    "i = ground.b\n"
    "j = B6.d\n"
    "[joint j8]\n"
    "type = inplane\n"
    "i = ground.c\n"
    "j = B6.q\n"
    "[motion m1]\n"
    "joint = j2\n"
    "value = sine 0.1 0.4 1.5 0.2\n"
    "[motion m2]\n"
    "joint = j3\n"
    "value = curve push\n"
    "[motion m3]\n"
    "joint = j4\n"
    "dof = angle\n"
    "value = poly 0.2 1.1 -0.3\n"
    "[force spring]\n"
    "type = spring\n"
    "i = B1.f\n"
    "j = B3.k\n"
    "force_deflection = curve stop\n"
    "force_velocity = curve damp\n"
    "actuator = sine 0 5 2 0\n"
    "length = 0.4\n"
    "[force bush]\n"
    "type = bushing\n"
    "i = B2.u\n"
    "j = B5.b\n"
    "stiffness = 1000 2000 1500 30 40 50\n"
    "damping = 5 6 7 0.1 0.2 0.3\n"
    "k.y = curve stop\n"
    "c.rz = curve damp\n"
    "[force push]\n"
    "type = force\n"
    "i = B4.f\n"
    "reaction = B1.f\n"
    "frame = i\n"
    "x = 3\n"
    "y = sine 0 2 1 0\n"
    "z = curve push\n"
    "[force twist]\n"
    "type = torque\n"
    "i = B6.q\n"
    "value = 0.3 -0.2 0.5\n"
    "[force twist2]\n"
    "type = torque\n"
    "i = B5.x\n"
    "reaction = ground.a\n"
    "frame = i\n"
    "value = 0.1 0.2 -0.4\n";

static unsigned long long seed = 4242;

static double
rnd(void)
{
	seed = seed * 6364136223846793005ULL + 1442695040888963407ULL;
	return (double)(seed >> 11) / 9007199254740992.0 * 2 - 1;
}

/* Analytic against central differences at a random state.  Returns the
 * worst relative difference. */
static double
check_jacobian(mbd_dae *d, const char *what, int trial)
{
	long n = mbd_dae_size(d), i, j, k, outside = 0, nnz = mbd_dae_nnz(d);
	double *y = malloc((size_t)n * sizeof *y), *yp = malloc((size_t)n *
	    sizeof *yp), *F1 = malloc((size_t)n * sizeof *F1), *J =
	    malloc((size_t)n * (size_t)n *
	    sizeof *J), *v = malloc((size_t)nnz * sizeof *v), *fd =
	    malloc((size_t)nnz * sizeof *fd), *inc = malloc((size_t)n *
	    sizeof *inc), *F0 = malloc((size_t)n * sizeof *F0);
	const long *cp = mbd_dae_colptr(d), *ri = mbd_dae_rowind(d);
	double cj = 20 + 50 * fabs(rnd()), t = 0.3 + 0.2 * rnd(), worst = 0;
	double cworst = 0, sworst = 0;
	long nres = 0;

	for (i = 0; i < n; i++) {
		y[i] = rnd();
		yp[i] = rnd();
	}
	mbd_dae_jac_dense(d, t, cj, y, yp, J);
	worst = fd_worst(d, t, cj, y, yp, J, n);
	OK(worst < 1e-6, "%s #%d: analytic Jacobian = central differences, "
	    "n = %ld (worst relative difference %.2g)", what, trial, n, worst);
	/* CSC = dense on the structure, nothing outside it */
	mbd_dae_jac_csc(d, t, cj, y, yp, v);
	for (j = 0; j < n; j++) {
		long cnt = 0;
		for (k = cp[j]; k < cp[j + 1]; k++)
			sworst = fmax(sworst, fabs(v[k] - J[j * n + ri[k]]));
		/* entries off the structure may only be round-off of terms that
		 * vanish identically */
		double cmax = 0;
		for (i = 0; i < n; i++)
			cmax = fmax(cmax, fabs(J[j * n + i]));
		for (i = 0; i < n; i++)
			cnt += fabs(J[j * n + i]) > 1e-14 * cmax;
		if (cnt > cp[j + 1] - cp[j])
			outside++;
	}
	OK(sworst == 0, "%s #%d: sparse = dense assembly on the structure",
	    what, trial);
	OK(outside == 0, "%s #%d: no nonzero outside the structure of %ld "
	    "entries (%.1f%%)", what, trial, nnz,
	    100.0 * (double)nnz / ((double)n * (double)n));
	/* coloured forward differences */
	mbd_dae_residual(d, t, y, yp, F0);
	for (i = 0; i < n; i++)
		inc[i] = 1e-7 * (1 + fabs(y[i]));
	mbd_dae_jac_fd_csc(d, t, cj, y, yp, F0, inc, fd, &nres);
	for (k = 0; k < nnz; k++)
		cworst = fmax(cworst, fabs(fd[k] - v[k]) / (1 + fabs(v[k])));
	OK(cworst < 1e-4, "%s #%d: coloured FD Jacobian = analytic to the "
	    "accuracy of forward differences (worst %.2g)", what, trial, cworst);
	/* plain forward differences with the same increments: the colouring
	 * must not change a single column */
	cworst = 0;
	for (j = 0; j < n; j++) {
		double sy = y[j], syp = yp[j];
		y[j] += inc[j];
		yp[j] += cj * inc[j];
		mbd_dae_residual(d, t, y, yp, F1);
		y[j] = sy;
		yp[j] = syp;
		for (k = cp[j]; k < cp[j + 1]; k++) {
			double f = (F1[ri[k]] - F0[ri[k]]) / inc[j];
			cworst = fmax(cworst, fabs(fd[k] - f) / (1 + fabs(f)));
		}
	}
	OK(cworst < 1e-8 && nres == mbd_dae_ncolors(d) && nres < n, "%s #%d: "
	    "coloured FD = plain FD, %ld residuals for %ld columns (worst "
	    "%.2g)", what, trial, nres, n, cworst);
	free(y);
	free(yp);
	free(F1);
	free(J);
	free(v);
	free(fd);
	free(inc);
	free(F0);
	return worst;
}

static void
test_every_joint(void)
{
	mbd_system *s;
	mbd_dae *d;
	rq_err e;
	int trial;

	if (!OK(mbd_model_parse(&s, every_joint, strlen(every_joint),
	    "every.ini", NULL, &e) == RQ_OK, "the every-joint model parses"))
		printf("# %s\n", e.msg);
	if (!s)
		return;
	OK(s->nrow == 3 + 5 + 5 + 4 + 4 + 6 + 1 + 1 + 3, "constraint rows: %d "
	    "(joints and their three drivers)", s->nrow);
	OK(mbd_dae_new(&d, s, &e) == RQ_OK, "the DAE plan is built");
	for (trial = 0; trial < 3; trial++)
		check_jacobian(d, "every joint and force", trial);
	mbd_dae_free(d);
	mbd_system_free(s);
}

static void
test_andrews(void)
{
	mbd_system *s;
	mbd_dae *d;
	rq_err e;
	double *q, *y, *yp, *F, mv, worst = 0;
	int it, b;
	long n, i;

	if (mbd_model_read(&s, TOP "/samples/mechanisms/andrews.ini", &e) !=
	    RQ_OK) {
		OK(0, "andrews.ini: %s", e.msg);
		return;
	}
	q = malloc(7 * (size_t)s->nb * sizeof *q);
	for (b = 0; b < s->nb; b++) {
		v3_copy(q + 7 * b, s->body[b].r0);
		memcpy(q + 7 * b + 3, s->body[b].p0, 4 * sizeof(double));
	}
	b = mbd_ic_assemble(s, 0, q, &it, &mv, &e);
	OK(b == RQ_OK && mv < 1e-15, "andrews: the pose from the test set's "
	    "initial angles assembles as it is (%d iterations, moved %.2g)", it,
	    mv);
	OK(mbd_system_info(s).redundant == 9 && mbd_system_info(s).dof == 1,
	    "andrews: 9 of 50 constraint rows redundant, 1 degree of freedom "
	    "(%d, %d)", mbd_system_info(s).redundant, mbd_system_info(s).dof);
	mbd_dae_new(&d, s, &e);
	n = mbd_dae_size(d);
	y = malloc((size_t)n * sizeof *y);
	yp = malloc((size_t)n * sizeof *yp);
	F = malloc((size_t)n * sizeof *F);
	OK(mbd_ic_finish(s, 0, q, y, yp, &e) == RQ_OK, "andrews: initial "
	    "velocities, accelerations and multipliers");
	mbd_dae_residual(d, 0, y, yp, F);
	for (i = 0; i < n; i++)
		worst = fmax(worst, fabs(F[i]));
	OK(worst < 1e-12, "andrews: F(t0, y0, y0') = 0 (max %.2g)", worst);
	/* Test Set for IVP Solvers, andrews: beta'' = 14222.4439199541138705911625887,
	 * theta'' = -10666.8329399655854029433719415 at t = 0; K1 and K2
	 * turn about z: w1' = beta'', w2' = beta'' + theta'' */
	NEAR(yp[mbd_iv(s->nb, 0) + 5], 14222.4439199541138705911625887, 1e-7,
	    "andrews: initial beta'' from the augmented system");
	NEAR(yp[mbd_iv(s->nb, 1) + 5] - yp[mbd_iv(s->nb, 0) + 5],
	    -10666.8329399655854029433719415, 1e-7,
	    "andrews: initial theta''");
	check_jacobian(d, "andrews", 0);
	free(q);
	free(y);
	free(yp);
	free(F);
	mbd_dae_free(d);
	mbd_system_free(s);
}

int
main(void)
{
	test_every_joint();
	test_andrews();
	return tap_done();
}
