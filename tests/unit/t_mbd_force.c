/*
 * t_mbd_force.c — force elements against finite differences at random
 * states: dQ/dx and dQ/dv of springs (linear and tabulated laws, an
 * actuator), bushings (linear and tabulated, large rotations), point
 * forces and torques in ground and follower axes with reactions; the
 * conservative elements' generalised forces are minus the gradient of
 * their stored energy; curves and functions (values, derivatives,
 * integrals, monotone interpolation).
 */
#include <stdio.h>
#include <stdlib.h>

#include "mbd_int.h"
#include "tap.h"

#define H 1e-6
/* velocity steps: damping forces are small beside elastic ones, whose
 * round-off a smaller step would magnify */
#define HV 1e-4
#define TOL 1e-7

static unsigned long long seed = 777;

static double
rnd(void)
{
	seed = seed * 6364136223846793005ULL + 1442695040888963407ULL;
	return (double)(seed >> 11) / 9007199254740992.0 * 2 - 1;
}

static void
fill(mbd_bstate *b)
{
	mbd_quat_to_A(b->A, b->p);
	m3_mul_v(b->wg, b->A, b->w);
}

static void
random_state(mbd_bstate *b, double rscale)
{
	int k;
	double n = 0;

	memset(b, 0, sizeof *b);
	for (k = 0; k < 3; k++) {
		b->r[k] = rscale * rnd();
		b->v[k] = rnd();
		b->w[k] = rnd();
	}
	for (k = 0; k < 4; k++) {
		b->p[k] = rnd();
		n += b->p[k] * b->p[k];
	}
	for (k = 0; k < 4; k++)
		b->p[k] /= sqrt(n);
	b->pn2 = 1;
	fill(b);
}

static void
nudge(mbd_bstate *bi, mbd_bstate *bj, int c, double h, int vel)
{
	mbd_bstate *b = c < 6 ? bi : bj;
	int k = c % 6;

	if (vel) {
		if (k < 3)
			b->v[k] += h;
		else
			b->w[k - 3] += h;
	} else if (k < 3) {
		b->r[k] += h;
	} else {
		double d[3] = { 0, 0, 0 };
		d[k - 3] = h;
		mbd_quat_rotate(b->p, d);
	}
	fill(b);
}

static double
relerr(double a, double b)
{
	return fabs(a - b) / (1 + fabs(b));
}

static void
check_force(const char *what, mbd_system *s, mbd_force *f, double rscale,
    int conservative)
{
	mbd_bstate bi, bj, a, b;
	mbd_force_out o, op, om;
	int trial, r, c, vel;

	for (trial = 0; trial < 4; trial++) {
		random_state(&bi, rscale);
		random_state(&bj, rscale);
		OK(mbd_force_eval(s, f, &bi, &bj, 0.4, MBD_FE_JAC | MBD_FE_PE,
		    &o) == 0, "%s #%d: "
		    "evaluates", what, trial);
		for (vel = 0; vel < 2; vel++) {
			double worst = 0, h = vel ? HV : H;
			for (c = 0; c < 12; c++) {
				a = bi; b = bj;
				nudge(&a, &b, c, h, vel);
				mbd_force_eval(s, f, &a, &b, 0.4, MBD_FE_PE, &op);
				a = bi; b = bj;
				nudge(&a, &b, c, -h, vel);
				mbd_force_eval(s, f, &a, &b, 0.4, MBD_FE_PE, &om);
				for (r = 0; r < 12; r++) {
					double fd = (op.Q[r] - om.Q[r]) / (2 * h);
					double an = vel ? o.dQdv[r][c] : o.dQdx[r][c];
					worst = fmax(worst, relerr(an, fd));
				}
			}
			OK(worst < TOL, "%s #%d: dQ/d%s (worst %.2g)", what, trial,
			    vel ? "v" : "x", worst);
		}
		if (conservative) {
			double worst = 0;
			for (c = 0; c < 12; c++) {
				a = bi; b = bj;
				nudge(&a, &b, c, H, 0);
				mbd_force_eval(s, f, &a, &b, 0.4, MBD_FE_PE, &op);
				a = bi; b = bj;
				nudge(&a, &b, c, -H, 0);
				mbd_force_eval(s, f, &a, &b, 0.4, MBD_FE_PE, &om);
				worst = fmax(worst, relerr(o.Q[c], -(op.pe - om.pe) /
				    (2 * H)));
			}
			OK(worst < TOL, "%s #%d: Q = -dV/dx (worst %.2g)", what,
			    trial, worst);
		}
	}
}

static mbd_curve *
curve(const char *name, int pchip, int n, const double *x, const double *y)
{
	mbd_curve *c = calloc(1, sizeof *c);

	c->name = strdup(name);
	c->n = (size_t)n;
	c->x = malloc((size_t)n * sizeof *c->x);
	c->y = malloc((size_t)n * sizeof *c->y);
	memcpy(c->x, x, (size_t)n * sizeof *x);
	memcpy(c->y, y, (size_t)n * sizeof *y);
	c->pchip = pchip;
	mbd_curve_build(c, NULL);
	return c;
}

static void
linear(mbd_fn *f, double k)
{
	memset(f, 0, sizeof *f);
	f->kind = MBD_FN_POLY;
	f->n = 2;
	f->c[1] = k;
}

static void
test_functions(void)
{
	/* a bump-stop law: soft, then stiff; and a non-monotone table */
	double x[] = { -0.2, -0.1, 0, 0.05, 0.1, 0.2 };
	double y[] = { -900, -100, 0, 20, 300, 2500 };
	double y2[] = { 0, 1, 0.5, 0.5, 2, 1 };
	mbd_curve *c1 = curve("stop", 1, 6, x, y), *c2 = curve("wavy", 1, 6, x,
	    y2), *c3 = curve("lin", 0, 6, x, y2);
	mbd_fn f = { .kind = MBD_FN_CURVE };
	mbd_fn fs[3];
	double v[3], vp[3], vm[3], worst, q;
	int k, i, mono = 1, over = 0;

	f.cv = c1;
	for (k = 0; k < 6; k++) {
		mbd_fn_eval(&f, x[k], v);
		if (fabs(v[0] - y[k]) > 1e-12)
			mono = 0;
	}
	OK(mono, "pchip curve passes through its knots");
	mono = 1;
	for (k = 0; k < 400; k++) {
		double xa = -0.25 + 0.5 * k / 400, xb = xa + 0.5 / 400;
		mbd_fn_eval(&f, xa, v);
		mbd_fn_eval(&f, xb, vp);
		if (vp[0] < v[0])
			mono = 0;
	}
	OK(mono, "pchip keeps a monotone table monotone (no overshoot)");
	f.cv = c2;
	for (k = 0; k < 400; k++) {
		double xx = -0.2 + 0.4 * k / 400;
		mbd_fn_eval(&f, xx, v);
		if (v[0] < -1e-12 || v[0] > 2 + 1e-12)
			over = 1;
	}
	OK(!over, "pchip stays within the data range of each segment");
	/* derivatives and integrals of every kind against numerics */
	fs[0].kind = MBD_FN_POLY;
	fs[0].n = 4;
	fs[0].c[0] = 1;
	fs[0].c[1] = -2;
	fs[0].c[2] = 0.5;
	fs[0].c[3] = 3;
	fs[1].kind = MBD_FN_SINE;
	fs[1].c[0] = 0.1;
	fs[1].c[1] = 2;
	fs[1].c[2] = 1.5;
	fs[1].c[3] = 0.3;
	fs[2].kind = MBD_FN_CURVE;
	fs[2].cv = c2;
	for (i = 0; i < 4; i++) {
		mbd_fn *g = i < 3 ? &fs[i] : &f;
		double pts[] = { -0.33, -0.15, -0.02, 0.07, 0.16, 0.31 };
		if (i == 3)
			f.cv = c3;
		worst = 0;
		for (k = 0; k < 6; k++) {
			double h = 1e-6;
			mbd_fn_eval(g, pts[k], v);
			mbd_fn_eval(g, pts[k] + h, vp);
			mbd_fn_eval(g, pts[k] - h, vm);
			worst = fmax(worst, relerr(v[1], (vp[0] - vm[0]) / (2 * h)));
			worst = fmax(worst, relerr(v[2], (vp[1] - vm[1]) / (2 * h)));
		}
		OK(worst < 1e-6, "function kind %d: f' and f'' (worst %.2g)", i,
		    worst);
		/* integral from 0 to x by composite Simpson */
		worst = 0;
		for (k = 0; k < 6; k++) {
			int m, n = 20000;
			double hh = pts[k] / n, sum = 0;
			for (m = 0; m <= n; m++) {
				mbd_fn_eval(g, m * hh, v);
				sum += v[0] * (m == 0 || m == n ? 1 : m % 2 ? 4 : 2);
			}
			q = sum * hh / 3;
			worst = fmax(worst, relerr(mbd_fn_integral(g, pts[k]), q));
		}
		OK(worst < 1e-9, "function kind %d: integral (worst %.2g)", i,
		    worst);
	}
	mbd_curve_free(c1);
	mbd_curve_free(c2);
	mbd_curve_free(c3);
	{
		double xb[] = { 0, 1, 1 }, yb[] = { 0, 1, 2 };
		mbd_curve *c = calloc(1, sizeof *c);
		rq_err e;
		c->name = strdup("bad");
		c->n = 3;
		c->x = malloc(sizeof xb);
		c->y = malloc(sizeof yb);
		memcpy(c->x, xb, sizeof xb);
		memcpy(c->y, yb, sizeof yb);
		OK(mbd_curve_build(c, &e) == RQ_EDATA && strstr(e.msg,
		    "must increase"), "a curve whose x repeats is refused: %s",
		    e.msg);
		mbd_curve_free(c);
	}
}

/* A tension map of nv rows over nl lengths (rows pchip in the length). */
static mbd_map *
tmap(int nl, const double *l, int nv, const double *v, const double *T,
    double round)
{
	mbd_map *m = calloc(1, sizeof *m);
	int k;

	m->nv = nv;
	m->v = malloc((size_t)nv * sizeof *m->v);
	memcpy(m->v, v, (size_t)nv * sizeof *v);
	m->round = round;
	m->row = calloc((size_t)nv, sizeof *m->row);
	for (k = 0; k < nv; k++) {
		mbd_curve *c = curve("row", 1, nl, l, T + (size_t)k * nl);
		m->row[k] = *c;
		free(c);
	}
	return m;
}

/*
 * Tension maps against hand-computed values: Chrono's HMMWV front shock
 * (data/vehicle/hmmwv/suspension/HMMWV_DoubleWishboneFront_mapShock.json,
 * rates in N s/m: midstroke compression 12521.5641 and rebound
 * 22460.0083 between the lengths 0.324104 and 0.418592 m, bump rates
 * 5896.5 and 60068.5 outside), rounded over 0.05 m/s:
 *  - a row on a plateau is linear in v away from the corners:
 *    T(0.37, 0.2) = 0.2 x 22460.0083 (the rows at +-1/3 m/s lie on the
 *    lines);
 *  - at the corner the row's value is kept, T(l, 0) = 0, with dT/dv =
 *    (s_l + s_r) / 2, and at v = -+r/2 T = v (s_l + (s_r - s_l) s) with
 *    the smoothstep s(-+1/2) = 5/32, 27/32;
 *  - the damper stays dissipative: T v > 0 for v != 0 at all lengths;
 *  - in the ramp 0.293624 -> 0.324104 between a plateau and the next,
 *    pchip's slopes at both ends are 0 (Fritsch-Carlson: neighbouring
 *    secants of opposite sign or zero), so at the midpoint T is the mean
 *    of the plateaus and dT/dl = 1.5 x their difference / the width;
 * and the derivatives against central differences, and continuity of T
 * and dT/dv at the rounding's ends.
 */
static void
test_map(void)
{
	static const double l[15] = { 0.273304, 0.278384, 0.283464, 0.288544,
		0.293624, 0.324104, 0.343002, 0.361899, 0.380797, 0.399694,
		0.418592, 0.423672, 0.428752, 0.433832, 0.438912 };
	static const double v[5] = { -0.666667, -0.333333, 0, 0.333333,
		0.666667 };
	static const int mid[15] = { 0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1, 0, 0, 0,
		0 };
	double T[75], o[3], p[3], q[3], cc = 12521.5641, cr = 22460.0083;
	double bc = 5896.5, br = 60068.5, r = 0.05, sl, sr, want, h, err;
	mbd_map *m;
	int i, k;

	for (k = 0; k < 5; k++)
		for (i = 0; i < 15; i++)
			T[k * 15 + i] = v[k] * (v[k] < 0 ? (mid[i] ? cc : bc) :
			    (mid[i] ? cr : br));
	m = tmap(15, l, 5, v, T, r);
	mbd_map_eval(m, 0.37, 0.2, o);
	OK(fabs(o[0] - 0.2 * cr) < 1e-9 * cr && fabs(o[2] - cr) < 1e-9 * cr &&
	    fabs(o[1]) < 1e-9, "map: midstroke rebound at 0.2 m/s: T = %.10g "
	    "(hand %.10g), dT/dv = %.10g", o[0], 0.2 * cr, o[2]);
	mbd_map_eval(m, 0.37, -0.5, o);
	OK(fabs(o[0] + 0.5 * cc) < 1e-9 * cc, "map: midstroke compression "
	    "at -0.5 m/s: T = %.10g (hand %.10g)", o[0], -0.5 * cc);
	mbd_map_eval(m, 0.43, 1.0, o);
	OK(fabs(o[0] - br) < 1e-6 * br, "map: beyond the rows, the bump rate "
	    "extrapolated: T(0.43, 1) = %.10g (hand %.10g)", o[0], br);
	sl = T[2 * 15 + 7] - T[1 * 15 + 7];
	sl /= v[2] - v[1];
	sr = (T[3 * 15 + 7] - T[2 * 15 + 7]) / (v[3] - v[2]);
	mbd_map_eval(m, 0.37, 0, o);
	OK(fabs(o[0]) < 1e-9 * cr && fabs(o[2] - (sl + sr) / 2) < 1e-9 * cr,
	    "map: the corner at 0 rounded through the row's value: T(0.37, 0) "
	    "= %.3g (hand 0), dT/dv = %.10g (hand %.10g)", o[0], o[2],
	    (sl + sr) / 2);
	err = 0;
	for (k = -1; k <= 1; k += 2) {
		double x = k * r / 2;
		want = x * (sl + (sr - sl) * (k < 0 ? 5.0 : 27.0) / 32);
		mbd_map_eval(m, 0.37, x, o);
		err = fmax(err, fabs(o[0] - want) / (cr * r));
	}
	OK(err < 1e-9, "map: T(0.37, -+r/2) = -+r/2 (s_l + (s_r - s_l) "
	    "{5, 27}/32) (worst %.1e of cr r)", err);
	/* dissipative: T v > 0 off v = 0, on the plateaus and in the ramps */
	want = 1;
	for (i = 0; i <= 200; i++)
		for (k = -400; k <= 400; k++) {
			double x = 0.27 + 0.17 * i / 200, y = k * 0.8 / 400;
			if (k == 0)
				continue;
			mbd_map_eval(m, x, y, o);
			want = fmin(want, o[0] * y / (bc * y * y));
		}
	OK(want > 0.99, "map: dissipative, T v >= %.4f x the least rate x "
	    "v^2 (bump compression %.6g N s/m)", want, bc);
	{
		double lm = 0.5 * (l[4] + l[5]), Tb = 0.2 * br, Tm = 0.2 * cr;
		mbd_map_eval(m, lm, 0.2, o);
		OK(fabs(o[0] - 0.5 * (Tb + Tm)) < 1e-9 * cr &&
		    fabs(o[1] - 1.5 * (Tm - Tb) / (l[5] - l[4])) < 1e-6 * cr / 0.03,
		    "map: mid-ramp T = %.10g (hand %.10g), dT/dl = %.10g (hand "
		    "%.10g)", o[0], 0.5 * (Tb + Tm), o[1], 1.5 * (Tm - Tb) /
		    (l[5] - l[4]));
	}
	/* derivatives by central differences, inside and outside the
	 * roundings and the ramps */
	err = 0;
	for (k = 0; k < 40; k++) {
		/* a lattice of points, shifted off the knots (rnd() is left to
		 * the random states below) */
		double x = 0.2713 + 0.18 * (k % 8) / 7;
		double y = -0.8123 + 1.6 * (k / 8) / 4 + 0.011 * (k % 3);
		mbd_map_eval(m, x, y, o);
		h = 1e-7;
		mbd_map_eval(m, x + h, y, p);
		mbd_map_eval(m, x - h, y, q);
		err = fmax(err, fabs((p[0] - q[0]) / (2 * h) - o[1]) / (br / 0.03));
		h = 1e-7;
		mbd_map_eval(m, x, y + h, p);
		mbd_map_eval(m, x, y - h, q);
		err = fmax(err, fabs((p[0] - q[0]) / (2 * h) - o[2]) / br);
	}
	OK(err < 1e-6, "map: dT/dl and dT/dv = central differences (worst "
	    "%.1e of the largest rate)", err);
	/* C1 at the ends of the corner's rounding */
	err = 0;
	for (k = -1; k <= 1; k += 2) {
		double e = 1e-9;
		mbd_map_eval(m, 0.37, k * r - e, p);
		mbd_map_eval(m, 0.37, k * r + e, q);
		/* across 2e: T moves by 2e dT/dv, dT/dv by O(e) */
		err = fmax(err, fabs(q[0] - p[0] - 2 * e * p[2]) / (br * 1e-9) +
		    fabs(p[2] - q[2]) / br);
	}
	OK(err < 1e-6, "map: T and dT/dv continuous where the rounding meets "
	    "the lines (%.1e)", err);
	mbd_map_free(m);
}

int
main(void)
{
	mbd_system s;
	mbd_marker mk[3];
	mbd_force f;
	double x[] = { -0.5, 0, 0.3, 1.2 }, y[] = { -300, 0, 80, 2000 };
	double xv[] = { -2, -0.5, 0, 0.5, 2 }, yv[] = { -90, -40, 0, 15, 30 };
	mbd_curve *stop = curve("stop", 1, 4, x, y), *damp = curve("damp", 1, 5,
	    xv, yv);
	int k, a;

	test_functions();
	test_map();
	memset(&s, 0, sizeof s);
	memset(mk, 0, sizeof mk);
	for (k = 0; k < 3; k++) {
		double R[9], p[4] = { rnd(), rnd(), rnd(), rnd() };
		mk[k].body = k == 2 ? 1 : k;
		for (a = 0; a < 3; a++)
			mk[k].s[a] = 0.5 * rnd();
		mbd_quat_to_A(R, p);
		memcpy(mk[k].C, R, sizeof R);
	}
	s.mk = mk;
	s.nmk = 3;

	/* spring: linear, then tabulated */
	memset(&f, 0, sizeof f);
	f.type = FT_SPRING;
	f.mi = 0;
	f.mj = 1;
	f.len0 = 0.7;
	linear(&f.k[0], 1500);
	check_force("linear spring", &s, &f, 1, 1);
	linear(&f.c[0], 25);
	f.act.kind = MBD_FN_SINE;
	f.act.c[1] = 30;
	f.act.c[2] = 2;
	check_force("spring-damper-actuator", &s, &f, 1, 0);
	f.k[0].kind = MBD_FN_CURVE;
	f.k[0].cv = stop;
	f.c[0].kind = MBD_FN_CURVE;
	f.c[0].cv = damp;
	check_force("spring with a tabulated bump stop and damper", &s, &f, 1,
	    0);
	memset(&f.c[0], 0, sizeof f.c[0]);
	memset(&f.act, 0, sizeof f.act);
	check_force("tabulated spring (conservative)", &s, &f, 1, 1);
	{
		/* a tension map over the random states' lengths (0.2-2 m) */
		double ml[] = { 0.2, 0.8, 1.1, 1.3, 2.5 }, mv[] = { -1, 0, 1 };
		double mt[] = { -50, -50, -90, -90, -60, 0, 0, 0, 0, 0, 80, 80,
			300, 300, 120 };
		f.map = tmap(5, ml, 3, mv, mt, 0.3);
		check_force("spring with a tabulated stop and a tension map", &s,
		    &f, 1, 0);
		mbd_map_free(f.map);
		f.map = NULL;
	}

	/* bushing */
	memset(&f, 0, sizeof f);
	f.type = FT_BUSHING;
	f.mi = 0;
	f.mj = 1;
	for (a = 0; a < 6; a++) {
		linear(&f.k[a], 1000 * (a + 1));
		linear(&f.c[a], 5 * (a + 1));
	}
	check_force("linear bushing, large rotations", &s, &f, 0.3, 0);
	for (a = 0; a < 3; a++) {
		f.k[a].kind = MBD_FN_CURVE;
		f.k[a].cv = stop;
		f.c[3 + a].kind = MBD_FN_CURVE;
		f.c[3 + a].cv = damp;
	}
	check_force("tabulated bushing", &s, &f, 0.3, 0);
	for (a = 0; a < 6; a++) {
		memset(&f.c[a], 0, sizeof f.c[a]);
		if (a >= 3)
			memset(&f.k[a], 0, sizeof f.k[a]);
	}
	check_force("translational bushing (conservative)", &s, &f, 0.3, 1);

	/* point force and torque, ground and follower axes, with reaction */
	for (k = 0; k < 4; k++) {
		char what[64];
		memset(&f, 0, sizeof f);
		f.type = k < 2 ? FT_FORCE : FT_TORQUE;
		f.follower = k % 2;
		f.mi = 0;
		f.mj = 2;
		for (a = 0; a < 3; a++) {
			f.comp[a].kind = MBD_FN_SINE;
			f.comp[a].c[0] = rnd();
			f.comp[a].c[1] = rnd();
			f.comp[a].c[2] = 1;
		}
		snprintf(what, sizeof what, "%s in %s axes with a reaction",
		    k < 2 ? "force" : "torque", k % 2 ? "follower" : "ground");
		check_force(what, &s, &f, 1, 0);
	}
	mbd_curve_free(stop);
	mbd_curve_free(damp);
	return tap_done();
}
