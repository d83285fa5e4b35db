/*
 * t_mbd_user.c — user elements with auxiliary states (mbd.h):
 *   - a spring-damper written as a user element gives the same motion
 *     as the built-in spring element (two runs, same tolerances);
 *   - an auxiliary state integrating a known signal (s' = cos t, and
 *     s' = x(t) of a body in free flight) matches the closed form;
 *   - the Jacobian with user blocks (forward differences in the body
 *     coordinates, rotations included, and in the aux states) against
 *     central differences of the whole residual at random states; the
 *     consistent initial state has F(y0, y0') = 0 with the aux rows;
 *   - errors: unknown body, duplicate name, after an alias.
 */
#include <stdio.h>
#include <stdlib.h>

#include "mbd_int.h"
#include "fdjac.h"
#include "tap.h"

/* A 2 kg block hanging from a spring-damper attached at ground point
 * (0, 0, 1); the block's attachment is 0.1 m above its CoM. */
static const char hang_builtin[] =
    "[model]\ngravity = 0 0 -9.81\n"
    "[solver]\nt_end = 2\nrtol = 1e-10\natol = 1e-12\n"
    "[ground]\nmarker.top = 0.1 0 1\n"
    "[body m]\nmass = 2\ninertia = 0.02 0.03 0.04\n"
    "position = 0 0 0.3\nvelocity = 0.2 0.1 0\n"
    "angular_velocity = 0.5 0.2 0.3\n"
    "marker.a = 0 0 0.1\n"
    "[force k]\ntype = spring\ni = ground.top\nj = m.a\n"
    "stiffness = 400\ndamping = 3\nlength = 0.5\n";

static const char hang_user[] =
    "[model]\ngravity = 0 0 -9.81\n"
    "[solver]\nt_end = 2\nrtol = 1e-10\natol = 1e-12\n"
    "[body m]\nmass = 2\ninertia = 0.02 0.03 0.04\n"
    "position = 0 0 0.3\nvelocity = 0.2 0.1 0\n"
    "angular_velocity = 0.5 0.2 0.3\n";

/* The same spring: tension k (l - l0) + c l' between ground (0.1, 0, 1)
 * and the body point A (0, 0, 0.1) */
static int
spring_fn(void *ctx, double t, const mbd_ubody *b, const double *s,
    double *F, double *sdot, double *out)
{
	const double top[3] = { 0.1, 0, 1 }, a[3] = { 0, 0, 0.1 };
	double P[3], d[3], vP[3], ga[3], l, n[3], ld, f;
	int k;

	(void)ctx;
	(void)t;
	(void)s;
	(void)sdot;
	m3_mul_v(ga, b[0].A, a);
	v3_add(P, b[0].r, ga);
	v3_cross(vP, b[0].w, ga);
	v3_add(vP, vP, b[0].v);
	v3_sub(d, top, P);
	l = v3_norm(d);
	v3_scale(n, 1 / l, d);
	ld = -v3_dot(n, vP);
	f = 400 * (l - 0.5) + 3 * ld;
	for (k = 0; k < 3; k++)
		F[k] = f * n[k];
	v3_cross(F + 3, ga, F);
	if (out)
		out[0] = f;
	return 0;
}

static int
probe_fn(void *ctx, double t, const mbd_ubody *b, const double *s,
    double *F, double *sdot, double *out)
{
	(void)ctx;
	(void)t;
	(void)s;
	(void)sdot;
	F[2] = 1e6;    /* scratch: a probe's forces are ignored */
	if (out)
		out[0] = b[0].r[2];
	return 0;
}

static int
run_to(mbd_system *s, double tend, const char *chan, double *val,
    double *zout)
{
	mbd_opts o = mbd_system_opts(s);
	mbd_sim *sim;
	size_t idx[2], k, n = 1;
	double t, v[2];
	rq_err e;
	int rc;

	o.t_end = tend;
	o.dt_out = tend;
	for (k = 0; k < mbd_channel_count(s); k++)
		if (strcmp(mbd_channel_name(s, k), "m.z") == 0)
			idx[0] = k;
	if (chan) {
		for (k = 0; k < mbd_channel_count(s); k++)
			if (strcmp(mbd_channel_name(s, k), chan) == 0)
				idx[1] = k;
		n = 2;
	}
	if (mbd_sim_new(&sim, s, &o, idx, n, &e) != RQ_OK) {
		printf("# %s\n", e.msg);
		return -1;
	}
	while ((rc = mbd_sim_next(sim, &t, v, &e)) == 1)
		;
	mbd_sim_free(sim);
	if (rc != 0) {
		printf("# %s\n", e.msg);
		return -1;
	}
	*zout = v[0];
	if (chan)
		*val = v[1];
	return 0;
}

static void
test_spring(void)
{
	mbd_system *a, *b;
	rq_err e;
	double za, zb, fb;
	const char *bodies[] = { "m" }, *outs[] = { "f" };

	if (mbd_model_parse(&a, hang_builtin, strlen(hang_builtin), "a.ini",
	    NULL, &e) != RQ_OK || mbd_model_parse(&b, hang_user,
	    strlen(hang_user), "b.ini", NULL, &e) != RQ_OK) {
		OK(0, "models parse: %s", e.msg);
		return;
	}
	OK(mbd_system_add_user(b, "k", bodies, 1, 0, NULL, 1, outs, spring_fn,
	    NULL, &e) == RQ_OK, "a user spring is added");
	{
		const char *pz[] = { "z" };
		double pv;
		OK(mbd_system_add_probe(b, "p", bodies, 1, 1, pz, probe_fn, NULL,
		    &e) == RQ_OK, "a probe is added");
		if (run_to(b, 2, "p.z", &pv, &zb) == 0)
			NEAR(pv, zb, 0, "the probe reports m.z and exerts nothing");
	}
	if (run_to(a, 2, NULL, NULL, &za) == 0 &&
	    run_to(b, 2, "k.f", &fb, &zb) == 0) {
		NEAR(zb, za, 1e-7, "user spring = built-in spring: z(2) %.12g "
		    "and %.12g", zb, za);
		OK(isfinite(fb) && fabs(fb) < 100, "user output channel k.f = %g",
		    fb);
	} else {
		OK(0, "both runs finish");
	}
	mbd_system_free(a);
	mbd_system_free(b);
}

/* s0' = cos t, s1' = x of the body */
static int
integ_fn(void *ctx, double t, const mbd_ubody *b, const double *s,
    double *F, double *sdot, double *out)
{
	(void)ctx;
	(void)F;
	sdot[0] = cos(t);
	sdot[1] = b[0].r[0];
	if (out) {
		out[0] = s[0];
		out[1] = s[1];
	}
	return 0;
}

static void
test_integrate(void)
{
	static const char flight[] =
	    "[solver]\nt_end = 1\nrtol = 1e-10\natol = 1e-12\n"
	    "[body m]\nmass = 1\ninertia = 1 1 1\nposition = 0.5 0 0\n"
	    "velocity = 2 0 0\n";
	const char *bodies[] = { "m" }, *outs[] = { "s0", "s1" };
	double s0[2] = { 0.25, -1 }, v, z;
	mbd_system *s;
	rq_err e;

	if (mbd_model_parse(&s, flight, strlen(flight), "f.ini", NULL, &e) !=
	    RQ_OK) {
		OK(0, "%s", e.msg);
		return;
	}
	OK(mbd_system_add_user(s, "q", bodies, 1, 2, s0, 2, outs, integ_fn,
	    NULL, &e) == RQ_OK, "an integrator element is added");
	if (run_to(s, 1.5, "q.s0", &v, &z) == 0)
		NEAR(v, 0.25 + sin(1.5), 1e-8, "s' = cos t: s(1.5) = s0 + sin 1.5");
	if (run_to(s, 1.5, "q.s1", &v, &z) == 0)
		NEAR(v, -1 + 0.5 * 1.5 + 1.5 * 1.5, 1e-8, "s' = x(t) of a body "
		    "in free flight: s(1.5) = s0 + x0 t + v t^2 / 2");
	mbd_system_free(s);
}

/* A coupled element on two bodies with rotations and two aux states:
 * a bushing-like law in ground axes, a torque from the body y axes'
 * misalignment and the angular velocities, aux states relaxing toward
 * combinations of the states and feeding back into the forces. */
static int
couple_fn(void *ctx, double t, const mbd_ubody *b, const double *s,
    double *F, double *sdot, double *out)
{
	double d[3], yax[3], yb[3], c[3], dv[3];
	int k;

	(void)ctx;
	(void)out;
	v3_sub(d, b[1].r, b[0].r);
	v3_sub(dv, b[1].v, b[0].v);
	for (k = 0; k < 3; k++) {
		yax[k] = b[0].A[3 * k + 1];
		yb[k] = b[1].A[3 * k + 1];
	}
	v3_cross(c, yax, yb);
	for (k = 0; k < 3; k++) {
		double f = 30 * d[k] + 2 * dv[k] + 5 * s[0] * yax[k] +
		    d[k] * d[k] * s[1];
		F[k] += f;
		F[6 + k] -= f;
		F[3 + k] += 7 * c[k] - 0.3 * b[0].w[k] + 0.2 * b[1].w[k] * s[1];
		F[9 + k] -= 7 * c[k] + 0.1 * b[1].w[k];
	}
	sdot[0] = -3 * s[0] + d[0] * b[1].w[2] + sin(t);
	sdot[1] = -s[1] * s[0] + yb[2] + b[0].v[1];
	return 0;
}

static unsigned long long seed = 777;

static double
rnd(void)
{
	seed = seed * 6364136223846793005ULL + 1442695040888963407ULL;
	return (double)(seed >> 11) / 9007199254740992.0 * 2 - 1;
}

static void
test_jacobian(void)
{
	static const char two[] =
	    "[model]\ngravity = 0 0 -9.81\n"
	    "[ground]\nmarker.o = 0 0 0\n"
	    "[body a]\nmass = 1.2\ninertia = 0.1 0.2 0.15 0.01 0 0.02\n"
	    "position = 0 0 0.5\norientation = z 0.3 x 0.2\n"
	    "velocity = 0.3 0 0\nangular_velocity = 0.2 0.5 -0.3\n"
	    "marker.p = 0 0 -0.5\n"
	    "[body b]\nmass = 0.8\ninertia = 0.05 0.07 0.06\n"
	    "position = 0.4 0.1 0.6\norientation = y 0.4\n"
	    "[joint j]\ntype = spherical\ni = ground.o\nj = a.p\n";
	const char *bodies[] = { "a", "b" };
	double s0[2] = { 0.1, -0.2 };
	mbd_system *s;
	mbd_dae *d;
	rq_err e;
	double *q, *y, *yp, *F, *J, worst, mv;
	long n, i, j;
	int trial, it, bb;

	if (mbd_model_parse(&s, two, strlen(two), "two.ini", NULL, &e) !=
	    RQ_OK) {
		OK(0, "%s", e.msg);
		return;
	}
	mbd_system_add_user(s, "c", bodies, 2, 2, s0, 0, NULL, couple_fn, NULL,
	    &e);
	q = malloc(7 * (size_t)s->nb * sizeof *q);
	for (bb = 0; bb < s->nb; bb++) {
		v3_copy(q + 7 * bb, s->body[bb].r0);
		memcpy(q + 7 * bb + 3, s->body[bb].p0, 4 * sizeof(double));
	}
	mbd_ic_assemble(s, 0, q, &it, &mv, &e);
	if (!OK(mbd_dae_new(&d, s, &e) == RQ_OK, "DAE with a user element"))
		return;
	n = mbd_dae_size(d);
	OK(n == mbd_neq(s->nb, s->nkept) + 2, "two aux states in the DAE "
	    "(n = %ld)", n);
	y = malloc((size_t)n * sizeof *y);
	yp = malloc((size_t)n * sizeof *yp);
	F = malloc((size_t)n * sizeof *F);
	J = malloc((size_t)n * (size_t)n * sizeof *J);
	OK(mbd_ic_finish(s, 0, q, y, yp, &e) == RQ_OK, "initial conditions");
	mbd_dae_residual(d, 0, y, yp, F);
	worst = 0;
	for (i = 0; i < n; i++)
		worst = fmax(worst, fabs(F[i]));
	OK(worst < 1e-11, "F(t0, y0, y0') = 0 with the aux rows (max %.2g)",
	    worst);
	NEAR(y[n - 2], 0.1, 0, "aux state 0 starts at s0");
	for (trial = 0; trial < 3; trial++) {
		double cj = 10 + 40 * fabs(rnd()), t = 0.5 + 0.3 * rnd();
		long nnz = mbd_dae_nnz(d), k;
		const long *cp = mbd_dae_colptr(d), *ri = mbd_dae_rowind(d);
		double *v = malloc((size_t)nnz * sizeof *v), sw = 0;
		for (i = 0; i < n; i++) {
			y[i] = rnd();
			yp[i] = rnd();
		}
		mbd_dae_jac_dense(d, t, cj, y, yp, J);
		worst = fd_worst(d, t, cj, y, yp, J, n);
		OK(worst < 1e-5, "#%d: Jacobian with user blocks = central "
		    "differences of the residual (worst relative %.2g)", trial,
		    worst);
		mbd_dae_jac_csc(d, t, cj, y, yp, v);
		for (j = 0; j < n; j++)
			for (k = cp[j]; k < cp[j + 1]; k++)
				sw = fmax(sw, fabs(v[k] - J[j * n + ri[k]]));
		OK(sw == 0, "#%d: sparse = dense with user blocks", trial);
		free(v);
	}
	free(q);
	free(y);
	free(yp);
	free(F);
	free(J);
	mbd_dae_free(d);
	mbd_system_free(s);
}

/* A one-body element that depends on the body's x only beyond x = 1 (a
 * tire reaching the grid from the road's flat extension). */
static int
ramp_fn(void *ctx, double t, const mbd_ubody *b, const double *s,
    double *F, double *sdot, double *out)
{
	double u = b[0].r[0] - 1;

	(void)ctx;
	(void)t;
	(void)out;
	F[2] += u > 0 ? -50 * u * u : 0;
	sdot[0] = -s[0] + (u > 0 ? u * u : 0);
	return 0;
}

/* mbd_dae_prune_user at a state where the one-body element's coupling to
 * x vanishes must not drop it: the Jacobian beyond x = 1 has it. */
static void
test_prune_one_body(void)
{
	static const char one[] =
	    "[ground]\nmarker.o = 0 0 0\n"
	    "[body a]\nmass = 1\ninertia = 0.1 0.1 0.1\n"
	    "position = 0 0 0\nvelocity = 2 0 0\n";
	const char *bodies[] = { "a" };
	double s0 = 0, *q, *y, *yp, *J, worst, mv;
	mbd_system *s;
	mbd_dae *d;
	rq_err e;
	long n, j;
	int it;

	if (mbd_model_parse(&s, one, strlen(one), "one.ini", NULL, &e) !=
	    RQ_OK) {
		OK(0, "%s", e.msg);
		return;
	}
	mbd_system_add_user(s, "r", bodies, 1, 1, &s0, 0, NULL, ramp_fn, NULL,
	    &e);
	q = malloc(7 * sizeof *q);
	v3_copy(q, s->body[0].r0);
	memcpy(q + 3, s->body[0].p0, 4 * sizeof(double));
	mbd_ic_assemble(s, 0, q, &it, &mv, &e);
	if (!OK(mbd_dae_new(&d, s, &e) == RQ_OK, "DAE with a ramp element"))
		return;
	n = mbd_dae_size(d);
	y = malloc((size_t)n * sizeof *y);
	yp = malloc((size_t)n * sizeof *yp);
	J = calloc((size_t)n * (size_t)n, sizeof *J);
	mbd_ic_finish(s, 0, q, y, yp, &e);
	OK(mbd_dae_prune_user(d, 0, y, yp, &e) == RQ_OK, "pruned at x = 0");
	y[0] = 2;       /* beyond the ramp */
	{
		long nnz = mbd_dae_nnz(d), k;
		const long *cp = mbd_dae_colptr(d), *ri = mbd_dae_rowind(d);
		double *v = malloc((size_t)nnz * sizeof *v);
		mbd_dae_jac_csc(d, 0, 10, y, yp, v);
		for (j = 0; j < n; j++)
			for (k = cp[j]; k < cp[j + 1]; k++)
				J[j * n + ri[k]] = v[k];
		free(v);
	}
	worst = fd_worst(d, 0, 10, y, yp, J, n);
	OK(worst < 1e-5, "a one-body element's coupling absent at the initial "
	    "state is kept: sparse Jacobian = central differences at x = 2 "
	    "(worst relative %.2g)", worst);
	free(q);
	free(y);
	free(yp);
	free(J);
	mbd_dae_free(d);
	mbd_system_free(s);
}

static void
test_errors(void)
{
	mbd_system *s;
	rq_err e;
	const char *nob[] = { "nobody" }, *m[] = { "m" };

	if (mbd_model_parse(&s, hang_builtin, strlen(hang_builtin), "a.ini",
	    NULL, &e) != RQ_OK)
		return;
	OK(mbd_system_add_user(s, "u", nob, 1, 0, NULL, 0, NULL, spring_fn,
	    NULL, &e) == RQ_EARG && strstr(e.msg, "nobody"), "unknown body: %s",
	    e.msg);
	OK(mbd_system_add_user(s, "k", m, 1, 0, NULL, 0, NULL, spring_fn,
	    NULL, &e) == RQ_EARG, "a name in use: %s", e.msg);
	OK(mbd_system_alias(s, "zz", "m.z", &e) == RQ_OK, "an alias");
	OK(mbd_system_add_user(s, "u", m, 1, 0, NULL, 0, NULL, spring_fn,
	    NULL, &e) == RQ_EARG, "after an alias: %s", e.msg);
	mbd_system_free(s);
}

int
main(void)
{
	test_spring();
	test_integrate();
	test_jacobian();
	test_prune_one_body();
	test_errors();
	return tap_done();
}
