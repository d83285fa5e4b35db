/*
 * t_tire.c — the tire: parameters by key; vertical force = stiffness x
 * deflection + damping x its rate (the rate checked by differences), no
 * pull; the TMeasy curves through dF0, Fmax at s_max, Fslide at s_slide at
 * 1x and 2x nominal load and the interpolation between; combined slip
 * reducing to the pure curves; friction scaling; mirror symmetry; the
 * tread dynamics' time constant and steady state, standstill; moment =
 * sum of r x F; point and enveloping contacts identical on plane roads;
 * the enveloping contact filtering a half-sine cleat and the real Belgian
 * block; smoothness in the state; timing.
 */
#define _GNU_SOURCE
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "road.h"
#include "roadfmt.h"
#include "rng.h"
#include "tap.h"
#include "tire.h"

/* relative agreement of two evaluations that must be identical up to
 * roundoff */
#define SAME_TOL 1e-9

static void
cross(const double *a, const double *b, double *c)
{
	c[0] = a[1] * b[2] - a[2] * b[1];
	c[1] = a[2] * b[0] - a[0] * b[2];
	c[2] = a[0] * b[1] - a[1] * b[0];
}

/* Orientation: yaw psi about z, then camber (roll) phi about the new x,
 * row-major, columns the body axes. */
static void
orient(double psi, double phi, double *A)
{
	double cp = cos(psi), sp = sin(psi), cf = cos(phi), sf = sin(phi);
	/* Rz(psi) * Rx(phi) */
	double R[9] = { cp, -sp * cf, sp * sf,
		sp, cp * cf, -cp * sf,
		0, sf, cf };

	memcpy(A, R, sizeof R);
}

/* A wheel at height zc above (0, 0) heading along x at speed v with spin
 * omega, lateral velocity vy. */
static void
wheel(tire_in *in, double x, double y, double zc, double psi, double phi,
    double vx, double vy, double vz, double omega)
{
	memset(in, 0, sizeof *in);
	in->c[0] = x;
	in->c[1] = y;
	in->c[2] = zc;
	orient(psi, phi, in->A);
	in->v[0] = vx;
	in->v[1] = vy;
	in->v[2] = vz;
	/* spin about the body y axis (column 1) */
	in->w[0] = omega * in->A[1];
	in->w[1] = omega * in->A[4];
	in->w[2] = omega * in->A[7];
}

static void
test_params(void)
{
	tire_params p, q;
	rq_err e;

	tire_params_default(&p);
	OK(p.r0 == 0.4699 && p.cz == 411121.0 && p.dz == 3900.0 &&
	    p.fz_nom == 8562.8266 && p.mu == 0.8, "defaults: the HMMWV "
	    "37x12.5R16.5 (r0 0.4699 m, 411 kN/m, 3.9 kN s/m, 8.56 kN, mu 0.8)");
	OK(p.x.fm[0] == 7575.3614 && p.y.df0[1] == 94293.847,
	    "defaults: Chrono's TMeasy curve points");
	OK(tire_nstate(&p) == 2, "two tread states");
	q = p;
	OK(tire_param_set(&q, "x.fm_1", "8000", &e) == RQ_OK &&
	    q.x.fm[0] == 8000, "set x.fm_1");
	OK(tire_param_set(&q, "contact", "point", &e) == RQ_OK &&
	    q.contact == TIRE_POINT, "set contact = point");
	OK(tire_param_set(&q, "npt", "9", &e) == RQ_OK && q.plan.n == 27 &&
	    q.plan.xi[0] == -q.env_len && q.plan.xi[8] == q.env_len,
	    "npt = 9 replans (27 points over +-env_len)");
	q = p;
	OK(tire_param_set(&q, "wobble", "1", &e) == RQ_EDATA &&
	    strstr(e.msg, "wobble"), "unknown key named: %s", e.msg);
	OK(tire_param_set(&q, "cz", "12x", &e) == RQ_EDATA &&
	    strstr(e.msg, "cz"), "bad number named: %s", e.msg);
	OK(tire_param_set(&q, "r0", "-1", &e) == RQ_EDATA &&
	    strstr(e.msg, "r0"), "negative radius refused: %s", e.msg);
	OK(tire_param_set(&q, "x.ss_1", "0.1", &e) == RQ_EDATA,
	    "s_slide < s_max refused: %s", e.msg);
	OK(tire_param_set(&q, "contact", "ring", &e) == RQ_EDATA,
	    "bad contact refused: %s", e.msg);
	OK(tire_param_set(&q, "nrib", "8", &e) == RQ_EDATA, "nrib > 7 "
	    "refused: %s", e.msg);
	OK(memcmp(&q, &p, sizeof p) == 0, "failed sets leave the parameters "
	    "unchanged");
}

static void
test_vertical(void)
{
	tire_params p;
	road *flat;
	rq_err e;
	int c;

	tire_params_default(&p);
	road_flat(&flat, 0.2, 1.0, &e);
	for (c = 0; c < 2; c++) {
		tire_in in;
		tire_out o, o2;
		double s[2] = { 0, 0 }, ds[2], d = 0.021, h = 1e-7, def1;
		const char *nm = c ? "enveloping" : "point";

		p.contact = c ? TIRE_ENVELOPING : TIRE_POINT;
		wheel(&in, 1, 2, 0.2 + p.r0 - d, 0.3, 0, 0, 0, 0, 0);
		tire_eval(&p, flat, &in, s, &o, ds);
		NEAR(o.defl, d, 1e-12, "%s: deflection on a flat road", nm);
		NEAR(o.fz, p.cz * d, 1e-6, "%s: fz = cz x deflection at rest "
		    "(%.1f N)", nm, o.fz);
		OK(o.contact == 1 && fabs(o.fx) < 1e-9 && fabs(o.fy) < 1e-9,
		    "%s: at rest no slip force", nm);
		NEAR(o.F[2], o.fz, 1e-9, "%s: the force is vertical", nm);
		/* damping, and the rate against differences of defl */
		wheel(&in, 1, 2, 0.2 + p.r0 - d, 0.3, 0.05, 0.4, -0.3, -0.2, 0);
		tire_eval(&p, flat, &in, s, &o, ds);
		def1 = o.defl;
		{
			tire_in in2 = in;
			int k;

			for (k = 0; k < 3; k++)
				in2.c[k] += h * in.v[k];
			tire_eval(&p, flat, &in2, s, &o2, ds);
		}
		NEAR(o.fz, p.cz * def1 + p.dz * (o2.defl - def1) / h, 1e-3,
		    "%s: fz = cz defl + dz d(defl)/dt (rate by differences)", nm);
		/* touchdown at 1 m/s: the damping grows over the first dz_defl,
		 * so the force goes to 0 with the deflection (no jump) and is
		 * the full cz defl + dz rate beyond it */
		{
			double dd[3] = { 1e-6, 0.5 * p.dz_defl, 2 * p.dz_defl }, r;
			int k;

			for (k = 0; k < 3; k++) {
				wheel(&in, 1, 2, 0.2 + p.r0 - dd[k], 0, 0, 0, 0, -1.0, 0);
				tire_eval(&p, flat, &in, s, &o, ds);
				r = k < 2 ? dd[k] / p.dz_defl : 1;
				NEAR(o.fz, p.cz * dd[k] + p.dz * 1.0 * r, 1e-6 * p.dz,
				    "%s: touchdown, deflection %g m: fz = cz defl + dz "
				    "min(1, defl/dz_defl) rate (%.2f N)", nm, dd[k], o.fz);
			}
			OK(o.fz > 2 * p.cz * p.dz_defl && p.dz_defl == 0.002,
			    "%s: dz_defl 2 mm by default", nm);
		}
		/* rebound faster than the spring: no pull */
		wheel(&in, 1, 2, 0.2 + p.r0 - 0.001, 0, 0, 0, 0, 2.0, 0);
		tire_eval(&p, flat, &in, s, &o, ds);
		OK(o.fz == 0 && o.contact == 0 && o.F[2] == 0, "%s: fast rebound: "
		    "fz = 0, no pull", nm);
		/* airborne: zero force, tread relaxes */
		wheel(&in, 1, 2, 0.2 + p.r0 + 0.05, 0, 0, 10, 0, 0, 20);
		s[0] = 0.01;
		s[1] = -0.02;
		tire_eval(&p, flat, &in, s, &o, ds);
		OK(o.contact == 0 && o.F[0] == 0 && o.F[1] == 0 && o.F[2] == 0 &&
		    o.M[0] == 0 && o.M[1] == 0 && o.M[2] == 0, "%s: airborne: "
		    "no force", nm);
		NEAR(ds[0], -p.cx / p.dx * s[0], 1e-12, "%s: airborne: tread "
		    "relaxes with c/d", nm);
		NEAR(ds[1], -p.cy / p.dy * s[1], 1e-12, "%s: ... both "
		    "directions", nm);
		s[0] = NAN;
		OK(tire_eval(&p, flat, &in, s, &o, ds) == 1, "%s: NaN state: 1",
		    nm);
		s[0] = 0;
		in.c[2] = INFINITY;
		OK(tire_eval(&p, flat, &in, s, &o, ds) == 1, "%s: infinite "
		    "position: 1", nm);
	}
	road_free(flat);
}

/* TMeasy's load interpolations, written out in the test independently */
static double
iq(const double *y, double q)
{
	/* the parabola through (0, 0), (1, y1), (2, y2) by Lagrange */
	return y[0] * q * (2 - q) + y[1] * q * (q - 1) / 2;
}

static void
test_curves(void)
{
	tire_params p;
	int d, k;
	double loads[3] = { 1, 2, 1.5 };

	tire_params_default(&p);
	for (d = 0; d < 2; d++) {
		const tire_curve *c = d ? &p.y : &p.x;
		char nm = d ? 'y' : 'x';

		for (k = 0; k < 3; k++) {
			double q = loads[k], fz = q * p.fz_nom;
			double df0, fm, sm, fs, ss, f, fa, fb, fx, fy, h = 1e-7;

			if (k < 2) {
				df0 = c->df0[k];
				fm = c->fm[k];
				sm = c->sm[k];
				fs = c->fs[k];
				ss = c->ss[k];
			} else {
				df0 = iq(c->df0, q);
				fm = iq(c->fm, q);
				fs = iq(c->fs, q);
				sm = 0.5 * (c->sm[0] + c->sm[1]);
				ss = 0.5 * (c->ss[0] + c->ss[1]);
			}
#define F(sl) (tire_steady(&p, fz, d ? 0 : (sl), d ? (sl) : 0, 1, &fx, &fy), \
	d ? fy : fx)
			f = F(h);
			NEAR(f / h, df0, 1e-4 * df0, "%c, %.1fx load: initial slope "
			    "dF0 = %.1f N", nm, q, df0);
			f = F(sm);
			NEAR(f, fm, 1e-9 * fm, "%c, %.1fx load: F(s_max) = Fmax = "
			    "%.1f N", nm, q, fm);
			fa = F(sm * 0.99);
			fb = F(sm * 1.01);
			OK(fa < f && fb < f, "%c, %.1fx load: Fmax is the maximum",
			    nm, q);
			f = F(ss);
			NEAR(f, fs, 1e-9 * fs, "%c, %.1fx load: F(s_slide) = Fslide "
			    "= %.1f N", nm, q, fs);
			f = F(3 * ss);
			NEAR(f, fs, 1e-9 * fs, "%c, %.1fx load: sliding beyond",
			    nm, q);
			f = F(-sm);
			NEAR(f, -fm, 1e-9 * fm, "%c, %.1fx load: odd in the slip",
			    nm, q);
			if (k == 2) {
				double lo = d ? p.y.fm[0] : p.x.fm[0];
				double hi = d ? p.y.fm[1] : p.x.fm[1];

				OK(fm > lo && fm < hi, "%c: Fmax at 1.5x load lies "
				    "between the 1x and 2x values", nm);
			}
#undef F
		}
	}
	/* combined slip: pure cases reproduced, the resultant bounded */
	{
		double fx, fy, fx0, fy0, worst = 0, rmax = 0;
		int i;

		for (i = 0; i < 50; i++) {
			double sx = -1 + 2 * rng_uniform_at(3, 1, (uint64_t)i);
			double fz = p.fz_nom * (0.3 + 1.5 * rng_uniform_at(3, 2,
			    (uint64_t)i));

			tire_steady(&p, fz, sx, 0, 1, &fx, &fy);
			tire_steady(&p, fz, sx, 1e-300, 1, &fx0, &fy0);
			worst = fmax(worst, fabs(fy) + fabs(fx - fx0));
			tire_steady(&p, fz, 0, sx, 1, &fx, &fy);
			worst = fmax(worst, fabs(fx));
		}
		OK(worst < 1e-9, "combined slip with one slip zero = the pure "
		    "curves (worst %.2g N)", worst);
		for (i = 0; i < 200; i++) {
			double sx = -1 + 2 * rng_uniform_at(4, 1, (uint64_t)i);
			double sy = -1 + 2 * rng_uniform_at(4, 2, (uint64_t)i);
			double r;

			tire_steady(&p, p.fz_nom, sx, sy, 1, &fx, &fy);
			r = hypot(fx, fy);
			rmax = fmax(rmax, r);
			OK(fx * sx >= 0 && fy * sy >= 0, "combined (%.2f, %.2f): "
			    "force along the slip", sx, sy) || (i = 200);
		}
		OK(rmax <= fmax(p.x.fm[0], p.y.fm[0]) * (1 + 1e-12), "combined: "
		    "resultant never above the larger Fmax (%.1f N)", rmax);
		tire_steady(&p, p.fz_nom, 0.05, 0.05, 1, &fx, &fy);
		tire_steady(&p, p.fz_nom, 0.05, 0, 1, &fx0, &fy0);
		OK(fx < fx0, "adding lateral slip reduces fx (%.0f < %.0f N)", fx,
		    fx0);
		/* friction factor scales the maximum */
		tire_steady(&p, p.fz_nom, p.x.sm[0] * 0.5, 0, 0.5, &fx, &fy);
		NEAR(fx, 0.5 * p.x.fm[0], 1e-9 * p.x.fm[0], "road mu 0.5 halves "
		    "Fmax (at half s_max)");
		tire_steady(&p, p.fz_nom, 0.1, 0.1, 0, &fx, &fy);
		OK(fx == 0 && fy == 0, "mu 0: no slip force");
		tire_steady(&p, 0, 0.1, 0.1, 1, &fx, &fy);
		OK(fx == 0 && fy == 0, "no load: no slip force");
	}
}

/* Integrates the tread states with classical RK4 at fixed body state. */
static void
relax(const tire_params *p, const road *rd, const tire_in *in, double *s,
    double t, int n)
{
	double h = t / n, k1[2], k2[2], k3[2], k4[2], y[2];
	tire_out o;
	int i, j;

	for (i = 0; i < n; i++) {
		tire_eval(p, rd, in, s, &o, k1);
		for (j = 0; j < 2; j++)
			y[j] = s[j] + 0.5 * h * k1[j];
		tire_eval(p, rd, in, y, &o, k2);
		for (j = 0; j < 2; j++)
			y[j] = s[j] + 0.5 * h * k2[j];
		tire_eval(p, rd, in, y, &o, k3);
		for (j = 0; j < 2; j++)
			y[j] = s[j] + h * k3[j];
		tire_eval(p, rd, in, y, &o, k4);
		for (j = 0; j < 2; j++)
			s[j] += h / 6 * (k1[j] + 2 * k2[j] + 2 * k3[j] + k4[j]);
	}
}

static void
test_relaxation(void)
{
	tire_params p;
	road *flat;
	rq_err e;
	tire_in in;
	tire_out o;
	double s[2] = { 0, 0 }, ds[2], v = 10, d0 = 0.0208, fss, fy, T, vsx;
	double rd_, omega, sx, fexp;

	tire_params_default(&p);
	p.contact = TIRE_POINT;
	road_flat(&flat, 0, 1, &e);
	/* braking at sx = -0.02, 10 m/s, fixed deflection (dz term zero) */
	rd_ = p.r0 - d0 / 3;
	omega = v * (1 - 0.02) / rd_;
	wheel(&in, 0, 0, p.r0 - d0, 0, 0, v, 0, 0, omega);
	tire_eval(&p, flat, &in, s, &o, ds);
	vsx = v - omega * rd_;
	sx = -vsx / (rd_ * fabs(omega) + p.v_low);
	NEAR(o.kappa, sx, 1e-12, "kappa = -v_sx / v_T (%.5f)", o.kappa);
	tire_steady(&p, o.fz, sx, 0, 1, &fss, &fy);
	/* T = d/c + F/(c (-v_sx)) (linear ODE at fixed slip) */
	T = p.dx / p.cx + fss / (p.cx * -vsx);
	relax(&p, flat, &in, s, T, 2000);
	tire_eval(&p, flat, &in, s, &o, ds);
	fexp = fss * ((1 - exp(-1)) + p.dx / (p.cx * T) * exp(-1));
	NEAR(o.fx, fexp, 1e-6 * fabs(fss), "tread dynamics: fx(T) on the "
	    "first-order response, T = %.4f s (relaxation length %.3f m)", T,
	    T * v);
	relax(&p, flat, &in, s, 25 * T, 20000);
	tire_eval(&p, flat, &in, s, &o, ds);
	NEAR(o.fx, fss, 1e-8 * fabs(fss), "tread dynamics converge to the "
	    "steady state %.1f N", fss);
	OK(fabs(ds[0]) < 1e-10 && fabs(ds[1]) < 1e-12, "... with zero rates");
	NEAR((T - p.dx / p.cx) * v, p.x.df0[0] / p.cx, 0.1 * p.x.df0[0] /
	    p.cx, "relaxation length (T - d/c) v = %.3f m, near dF0/c = %.3f "
	    "m (secant F/s below dF0 at 2%% slip)", (T - p.dx / p.cx) * v,
	    p.x.df0[0] / p.cx);
	/* standstill: at rest nothing moves; a held tread deflection is a
	 * spring; creeping is resisted by the tread damper, no 1/v */
	{
		double s0[2] = { 0.002, -0.001 };

		wheel(&in, 0, 0, p.r0 - d0, 0, 0, 0, 0, 0, 0);
		s[0] = s[1] = 0;
		tire_eval(&p, flat, &in, s, &o, ds);
		OK(o.fx == 0 && o.fy == 0 && ds[0] == 0 && ds[1] == 0,
		    "standstill at rest: no force, no drift");
		tire_eval(&p, flat, &in, s0, &o, ds);
		NEAR(o.fx, p.cx * s0[0], 0.01 * p.cx * s0[0], "standstill: the "
		    "tread holds as a spring (%.1f N)", o.fx);
		NEAR(o.fy, p.cy * s0[1], 0.01 * fabs(p.cy * s0[1]),
		    "standstill: ... laterally (%.1f N)", o.fy);
		wheel(&in, 0, 0, p.r0 - d0, 0, 0, 1e-3, 0, 0, 0);
		tire_eval(&p, flat, &in, s, &o, ds);
		NEAR(ds[0], -1e-3, 2e-5, "creep 1 mm/s: the tread follows the "
		    "ground (dx_e/dt = %.3g m/s)", ds[0]);
		OK(isfinite(o.fx) && fabs(o.fx) < 1.01 * p.dx * 1e-3,
		    "creep: force bounded by the tread damper (%.3f N)", o.fx);
	}
	road_free(flat);
}

static void
test_symmetry_and_moments(void)
{
	tire_params p;
	road *flat, *sym;
	rq_err e;
	int c, i;
	FILE *fp = tmpfile();

	/* a laterally symmetric rough road, z(x, -y) = z(x, y) */
	{
		rgrd_writer *w;
		rgrd_info gi = { .nx = 201, .ny = 81, .nlayers = 1, .x0 = -1,
			.y0 = -0.8, .dx = 0.01, .dy = 0.02 };
		float sl[81];
		size_t a, b;
		rgrd_reader *rdr;

		rgrd_writer_new(&w, fp, "mem", 0, &e);
		rgrd_writer_begin(w, &gi, "z", NULL, &e);
		for (a = 0; a < 201; a++) {
			for (b = 0; b < 81; b++) {
				double x = -1 + 0.01 * (double)a;
				double y = -0.8 + 0.02 * (double)b;

				sl[b] = (float)(0.01 * sin(9 * x) * cos(5 * y) +
				    0.004 * cos(23 * x + 1) * (1 + y * y));
			}
			rgrd_writer_slice(w, sl, &e);
		}
		rgrd_writer_end(w, &e);
		rgrd_writer_free(w);
		rewind(fp);
		rgrd_reader_new(&rdr, fp, "mem", &e);
		rgrd_reader_next(rdr, &gi, &e);
		if (road_from_rgrd(&sym, rdr, &gi, &e) != RQ_OK)
			sym = NULL;
		rgrd_reader_free(rdr);
		fclose(fp);
	}
	tire_params_default(&p);
	road_flat(&flat, 0, 1, &e);
	if (!OK(sym != NULL, "symmetric road loads"))
		return;
	for (c = 0; c < 2; c++) {
		double worst = 0, wm = 0;
		const char *nm = c ? "enveloping" : "point";

		p.contact = c ? TIRE_ENVELOPING : TIRE_POINT;
		for (i = 0; i < 40; i++) {
			tire_in in, im;
			tire_out o, om;
			double s[2], sm[2], ds[2], dsm[2];
			const road *rd = i % 2 ? sym : flat;
			int k;

			wheel(&in, -0.3 + 0.6 * rng_uniform_at(5, 1, (uint64_t)i),
			    0.3 * rng_uniform_at(5, 2, (uint64_t)i),
			    p.r0 - 0.03 * rng_uniform_at(5, 3, (uint64_t)i),
			    0.2 * rng_uniform_at(5, 4, (uint64_t)i) - 0.1,
			    0.1 * rng_uniform_at(5, 5, (uint64_t)i) - 0.05,
			    8 + rng_uniform_at(5, 6, (uint64_t)i),
			    rng_uniform_at(5, 7, (uint64_t)i) - 0.5,
			    0.2 * rng_uniform_at(5, 8, (uint64_t)i) - 0.1,
			    (8 + 2 * rng_uniform_at(5, 9, (uint64_t)i)) / p.r0);
			s[0] = 0.01 * (rng_uniform_at(5, 10, (uint64_t)i) - 0.5);
			s[1] = 0.01 * (rng_uniform_at(5, 11, (uint64_t)i) - 0.5);
			/* mirror y -> -y: positions and velocities by S =
			 * diag(1, -1, 1), orientation S A S, angular velocity (a
			 * pseudovector) by -S, the lateral tread state negated */
			im = in;
			im.c[1] = -in.c[1];
			im.v[1] = -in.v[1];
			im.w[0] = -in.w[0];
			im.w[2] = -in.w[2];
			for (k = 0; k < 9; k++) {
				int r = k / 3, col = k % 3;
				double sg = (r == 1 ? -1 : 1) * (col == 1 ? -1 : 1);

				im.A[k] = sg * in.A[k];
			}
			sm[0] = s[0];
			sm[1] = -s[1];
			tire_eval(&p, rd, &in, s, &o, ds);
			tire_eval(&p, rd, &im, sm, &om, dsm);
			worst = fmax(worst, fabs(o.F[0] - om.F[0]) +
			    fabs(o.F[1] + om.F[1]) + fabs(o.F[2] - om.F[2]) +
			    fabs(o.fx - om.fx) + fabs(o.fy + om.fy) +
			    fabs(o.fz - om.fz) + fabs(ds[0] - dsm[0]) * 1e3 +
			    fabs(ds[1] + dsm[1]) * 1e3);
			worst = fmax(worst, fabs(o.M[0] + om.M[0]) +
			    fabs(o.M[1] - om.M[1]) + fabs(o.M[2] + om.M[2]));
			/* moments: sum of r x F, checked with rr = trail = 0 */
			{
				tire_params p0 = p;
				double r[3], m[3];

				p0.rr = 0;
				p0.nto0[0] = p0.nto0[1] = 0;
				tire_eval(&p0, rd, &in, s, &o, ds);
				for (k = 0; k < 3; k++)
					r[k] = o.cp[k] - in.c[k];
				cross(r, o.F, m);
				wm = fmax(wm, fabs(m[0] - o.M[0]) + fabs(m[1] -
				    o.M[1]) + fabs(m[2] - o.M[2]));
			}
		}
		OK(worst < 1e-8, "%s: mirror y gives mirrored fy, F, M (flat and "
		    "symmetric rough road, 40 states, worst %.2g)", nm, worst);
		OK(wm < 1e-9, "%s: M = (cp - c) x F without rolling resistance "
		    "and trail (worst %.2g N m)", nm, wm);
	}
	/* rolling resistance and aligning torque on top of r x F */
	{
		tire_in in;
		tire_out o;
		double s[2] = { 0, 0 }, ds[2], r[3], m[3], es[3], v = 10;
		double d0 = 0.02, rd_ = p.r0 - d0 / 3, extra;
		int k;

		p.contact = TIRE_POINT;
		wheel(&in, 0, 0, p.r0 - d0, 0, 0, v, 0, 0, v / rd_);
		tire_eval(&p, flat, &in, s, &o, ds);
		for (k = 0; k < 3; k++)
			r[k] = o.cp[k] - in.c[k];
		cross(r, o.F, m);
		es[0] = in.A[1];
		es[1] = in.A[4];
		es[2] = in.A[7];
		extra = (o.M[0] - m[0]) * es[0] + (o.M[1] - m[1]) * es[1] +
		    (o.M[2] - m[2]) * es[2];
		NEAR(extra, -p.rr * o.fz * (p.r0 - d0), 1e-3 * p.rr * o.fz *
		    p.r0, "rolling resistance torque -rr fz r_s = %.2f N m",
		    extra);
		/* side slip: aligning torque about the normal opposes fy */
		wheel(&in, 0, 0, p.r0 - d0, 0, 0, v, 0.5, 0, v / rd_);
		s[1] = -0.01;
		tire_eval(&p, flat, &in, s, &o, ds);
		for (k = 0; k < 3; k++)
			r[k] = o.cp[k] - in.c[k];
		cross(r, o.F, m);
		extra = o.M[2] - m[2];
		OK(o.fy < 0 && extra * o.fy < 0, "aligning torque %.1f N m "
		    "opposes fy = %.0f N (positive trail)", extra, o.fy);
	}
	road_free(flat);
	road_free(sym);
}

/* Writes a road z(x, y) on a grid and loads it. */
static road *
grid_road(double (*f)(double, double), double x0, double y0, double dx,
    double dy, size_t nx, size_t ny)
{
	FILE *fp = tmpfile();
	rgrd_writer *w;
	rgrd_reader *rdr;
	rgrd_info gi = { .nx = nx, .ny = (uint32_t)ny, .nlayers = 1, .x0 = x0,
		.y0 = y0, .dx = dx, .dy = dy };
	float *sl = malloc(ny * sizeof *sl);
	road *r = NULL;
	rq_err e;
	size_t a, b;

	rgrd_writer_new(&w, fp, "mem", 0, &e);
	rgrd_writer_begin(w, &gi, "z", NULL, &e);
	for (a = 0; a < nx; a++) {
		for (b = 0; b < ny; b++)
			sl[b] = (float)f(x0 + dx * (double)a, y0 + dy * (double)b);
		rgrd_writer_slice(w, sl, &e);
	}
	rgrd_writer_end(w, &e);
	rgrd_writer_free(w);
	free(sl);
	rewind(fp);
	rgrd_reader_new(&rdr, fp, "mem", &e);
	rgrd_reader_next(rdr, &gi, &e);
	if (road_from_rgrd(&r, rdr, &gi, &e) != RQ_OK)
		r = NULL;
	rgrd_reader_free(rdr);
	fclose(fp);
	return r;
}

static double
f_plane(double x, double y)
{
	return 0.25 + 0.125 * x - 0.0625 * y;
}

static void
test_plane_agreement(void)
{
	tire_params pp, pe;
	road *flat, *incl = grid_road(f_plane, -2, -2, 0.125, 0.125, 33, 33);
	rq_err e;
	int r, i;

	tire_params_default(&pp);
	pe = pp;
	pp.contact = TIRE_POINT;
	pe.contact = TIRE_ENVELOPING;
	road_flat(&flat, 0.1, 0.9, &e);
	if (!OK(incl != NULL, "inclined plane road loads"))
		return;
	for (r = 0; r < 2; r++) {
		const road *rd = r ? incl : flat;
		double worst = 0, scale = 0, ana = 0;

		for (i = 0; i < 50; i++) {
			tire_in in;
			tire_out a, b;
			double s[2], da[2], db[2], zc;
			int k;

			zc = (r ? f_plane(0, 0) : 0.1) + pp.r0 - 0.005 -
			    0.04 * rng_uniform_at(6, 3, (uint64_t)i);
			wheel(&in, 0.2 * rng_uniform_at(6, 1, (uint64_t)i) - 0.1,
			    0.2 * rng_uniform_at(6, 2, (uint64_t)i) - 0.1, zc,
			    rng_uniform_at(6, 4, (uint64_t)i) - 0.5,
			    0.1 * rng_uniform_at(6, 5, (uint64_t)i) - 0.05,
			    10 * rng_uniform_at(6, 6, (uint64_t)i),
			    rng_uniform_at(6, 7, (uint64_t)i) - 0.5,
			    0.2 * rng_uniform_at(6, 8, (uint64_t)i) - 0.1,
			    25 * rng_uniform_at(6, 9, (uint64_t)i));
			s[0] = 0.004 * (rng_uniform_at(6, 10, (uint64_t)i) - 0.5);
			s[1] = 0.004 * (rng_uniform_at(6, 11, (uint64_t)i) - 0.5);
			tire_eval(&pp, rd, &in, s, &a, da);
			tire_eval(&pe, rd, &in, s, &b, db);
			/* analytic: the plane z = f(x, y) has the normal
			 * (-0.125, 0.0625, 1) / |.| (flat: e_z); the disc's
			 * deepest point lies r0 sqrt(1 - (n.e_s)^2) below its
			 * centre along the plane's normal */
			{
				double nn[3] = { r ? -0.125 : 0, r ? 0.0625 : 0, 1 };
				double l = sqrt(nn[0] * nn[0] + nn[1] * nn[1] + 1);
				double zp = r ? f_plane(in.c[0], in.c[1]) : 0.1;
				double es[3] = { in.A[1], in.A[4], in.A[7] }, ne, dist;

				for (k = 0; k < 3; k++)
					nn[k] /= l;
				ne = nn[0] * es[0] + nn[1] * es[1] + nn[2] * es[2];
				dist = (in.c[2] - zp) * nn[2];
				ana = fmax(ana, fabs(a.defl - (pp.r0 * sqrt(1 - ne * ne) -
				    dist)));
				for (k = 0; k < 3; k++)
					ana = fmax(ana, fabs(a.n_eff[k] - nn[k]));
				/* the contact point lies on the road */
				ana = fmax(ana, fabs(a.cp[2] - (r ? f_plane(a.cp[0],
				    a.cp[1]) : 0.1)));
			}
			for (k = 0; k < 3; k++) {
				worst = fmax(worst, fabs(a.F[k] - b.F[k]));
				worst = fmax(worst, fabs(a.M[k] - b.M[k]));
				worst = fmax(worst, 1e4 * fabs(a.cp[k] - b.cp[k]));
				worst = fmax(worst, 1e4 * fabs(a.n_eff[k] - b.n_eff[k]));
				scale = fmax(scale, fabs(a.F[k]));
			}
			worst = fmax(worst, 1e4 * fabs(da[0] - db[0]));
			worst = fmax(worst, 1e4 * fabs(da[1] - db[1]));
			worst = fmax(worst, 1e6 * fabs(a.defl - b.defl));
		}
		OK(worst < SAME_TOL * scale, "%s road: point and enveloping "
		    "contacts agree (50 states, worst %.2g of %.0f N)",
		    r ? "inclined plane" : "flat", worst, scale);
		OK(ana < 1e-12, "%s road: deflection, normal and contact point "
		    "= the disc-plane geometry (worst %.2g)",
		    r ? "inclined plane" : "flat", ana);
	}
	road_free(flat);
	road_free(incl);
}

/* The half-sine cleat of the cleat test: height 0.05 m, length 0.2 m,
 * from x = 0; flat elsewhere. */
#define CLEAT_H 0.05
#define CLEAT_L 0.2

/* tire_footprint: the box of the points tire_eval samples.  Upright and
 * heading along x or y: the analytic box (the plan's +-env_len fore and
 * aft, ribs at +-width/3 across; the point contact's one point under the
 * centre).  Turned and cambered: on a ramp (a plane, which every weighting
 * reproduces exactly) gridded exactly over the box, tire_eval gives the
 * ramp's height and normal; on the grid 1 cm short on any side some point
 * is clamped to the flat extension and the effective plane moves. */
/* the grid holds float32 heights (~3e-8 m here): the exact plane's
 * height and normal to that; a clamped point moves them by >= 2e-5 */
#define FOOT_EXACT_Z 1e-7
#define FOOT_EXACT_N 1e-6
#define FOOT_MOVED 5e-6

static void
test_footprint(void)
{
	tire_params p, pp;
	tire_in in;
	double box[4], hw, ang;
	int k;

	tire_params_default(&p);
	pp = p;
	pp.contact = TIRE_POINT;
	hw = p.width / 3;
	wheel(&in, 2, 1, p.r0 - 0.02, 0, 0, 10, 0, 0, 10 / p.r0);
	OK(tire_footprint(&p, &in, box) == 0 && fabs(box[0] - (2 - p.env_len))
	    < 1e-12 && fabs(box[1] - (2 + p.env_len)) < 1e-12 &&
	    fabs(box[2] - (1 - hw)) < 1e-12 && fabs(box[3] - (1 + hw)) < 1e-12,
	    "footprint: upright along x: x 2 +- env_len, y 1 +- width/3");
	wheel(&in, 2, 1, p.r0 - 0.02, M_PI / 2, 0, 0, 10, 0, 10 / p.r0);
	OK(tire_footprint(&p, &in, box) == 0 && fabs(box[0] - (2 - hw)) <
	    1e-12 && fabs(box[1] - (2 + hw)) < 1e-12 &&
	    fabs(box[2] - (1 - p.env_len)) < 1e-12 &&
	    fabs(box[3] - (1 + p.env_len)) < 1e-12,
	    "footprint: heading along y: the box turned");
	wheel(&in, 2, 1, p.r0 - 0.02, 0, 0, 10, 0, 0, 10 / p.r0);
	OK(tire_footprint(&pp, &in, box) == 0 && fabs(box[0] - 2) < 1e-12 &&
	    box[1] == box[0] && fabs(box[2] - 1) < 1e-12 && box[3] == box[2],
	    "footprint: the point contact's one point under the centre");
	in.A[1] = in.A[4] = 0;
	in.A[7] = 1;
	OK(tire_footprint(&p, &in, box) == 1, "footprint: a vertical spin "
	    "axis samples nothing (1)");
	for (k = 0, ang = 0.4; k < 2; k++, ang = -0.7) {
		double dz = 0, dn = 0;
		int side;

		wheel(&in, 1.5, -0.5, 0, ang, 0.06, 8, 0, 0, 8 / p.r0);
		in.c[2] = f_plane(1.5, -0.5) + p.r0 - 0.02;
		tire_footprint(&p, &in, box);
		for (side = -1; side < 4; side++) {
			/* side -1: the exact box; else that edge 1 cm in */
			double g[4] = { box[0], box[1], box[2], box[3] };
			road *rd;
			tire_out o;
			double s[2] = { 0, 0 }, ds[2], h;

			if (side >= 0)
				g[side] += side % 2 ? -0.01 : 0.01;
			rd = grid_road(f_plane, g[0], g[2], (g[1] - g[0]) / 64,
			    (g[3] - g[2]) / 16, 65, 17);
			if (!rd) {
				OK(0, "footprint: the ramp grid loads");
				return;
			}
			tire_eval(&p, rd, &in, s, &o, ds);
			h = f_plane(in.c[0], in.c[1]);
			if (side < 0) {
				dz = fabs(o.h_eff - h);
				dn = fabs(o.n_eff[0] * 8 + o.n_eff[2]) +
				    fabs(o.n_eff[1] * 16 - o.n_eff[2]);
			} else {
				double off = fabs(o.h_eff - h) +
				    fabs(o.n_eff[0] * 8 + o.n_eff[2]) +
				    fabs(o.n_eff[1] * 16 - o.n_eff[2]);

				OK(off > FOOT_MOVED, "footprint (yaw %g): the grid 1 cm "
				    "short at edge %d moves the effective plane "
				    "(%.2g)", ang, side, off);
			}
			road_free(rd);
			if (side < 0)
				OK(dz < FOOT_EXACT_Z && dn < FOOT_EXACT_N,
				    "footprint (yaw %g, camber 0.06): the ramp "
				    "gridded over the box alone gives its height "
				    "(%.2g m) and normal (%.2g) to float32", ang, dz,
				    dn);
		}
	}
}

static double
f_cleat(double x, double y)
{
	(void)y;
	return x > 0 && x < CLEAT_L ? CLEAT_H * sin(M_PI * x / CLEAT_L) : 0;
}

/* Position where the height series first reaches frac of its maximum
 * (linear interpolation between samples). */
static double
first_reach(const double *xs, const double *h, int n, double frac)
{
	double mx = 0, lvl;
	int i;

	for (i = 0; i < n; i++)
		mx = fmax(mx, h[i]);
	lvl = frac * mx;
	for (i = 1; i < n; i++)
		if (h[i] >= lvl && h[i - 1] < lvl)
			return xs[i - 1] + (xs[i] - xs[i - 1]) * (lvl - h[i - 1]) /
			    (h[i] - h[i - 1]);
	return NAN;
}

static void
test_cleat(void)
{
	enum { N = 241 };
	tire_params p;
	road *rd = grid_road(f_cleat, -1.5, -0.5, 0.005, 0.05, 701, 21);
	double xs[N], hp[N], he[N], fzp[N], fze[N];
	double d0 = p.fz_nom / 411121.0, patch, rise_p, rise_e, mxp = 0,
	    mxe = 0, mfp = 0, mfe = 0;
	int i, c;

	tire_params_default(&p);
	d0 = p.fz_nom / p.cz;
	patch = 2 * sqrt(2 * p.r0 * d0);  /* geometric chord at nominal load */
	if (!OK(rd != NULL, "cleat road loads"))
		return;
	for (c = 0; c < 2; c++) {
		p.contact = c ? TIRE_ENVELOPING : TIRE_POINT;
		for (i = 0; i < N; i++) {
			tire_in in;
			tire_out o;
			double s[2] = { 0, 0 }, ds[2];

			xs[i] = -0.6 + 1.4 * i / (N - 1);
			wheel(&in, xs[i], 0, p.r0 - d0, 0, 0, 0, 0, 0, 0);
			tire_eval(&p, rd, &in, s, &o, ds);
			(c ? he : hp)[i] = o.h_eff;
			(c ? fze : fzp)[i] = o.fz;
		}
	}
	for (i = 0; i < N; i++) {
		mxp = fmax(mxp, hp[i]);
		mxe = fmax(mxe, he[i]);
		mfp = fmax(mfp, fzp[i]);
		mfe = fmax(mfe, fze[i]);
	}
	rise_p = first_reach(xs, hp, N, 0.9) - first_reach(xs, hp, N, 0.1);
	rise_e = first_reach(xs, he, N, 0.9) - first_reach(xs, he, N, 0.1);
	printf("# cleat h %.3f m, length %.3f m, patch length %.3f m\n",
	    CLEAT_H, CLEAT_L, patch);
	printf("# point:      peak h_eff %.4f m, 10-90%% rise over %.3f m, "
	    "onset (10%%) at x = %.3f m, peak fz %.0f N\n", mxp, rise_p,
	    first_reach(xs, hp, N, 0.1), mfp);
	printf("# enveloping: peak h_eff %.4f m, 10-90%% rise over %.3f m, "
	    "onset (10%%) at x = %.3f m, peak fz %.0f N\n", mxe, rise_e,
	    first_reach(xs, he, N, 0.1), mfe);
	NEAR(mxp, CLEAT_H, 0.002, "point contact follows the profile: peak "
	    "h_eff %.4f m = cleat height", mxp);
	NEAR(rise_p, 0.3245 * CLEAT_L, 0.01, "point contact: 10-90%% rise "
	    "over %.3f m = the sine's own 0.32 L", rise_p);
	OK(mxe < 0.9 * CLEAT_H && mxe > 0.3 * CLEAT_H, "enveloping: peak "
	    "h_eff %.4f m filtered below the cleat height", mxe);
	OK(rise_e > rise_p + 0.3 * patch && rise_e < rise_p + 2 * patch,
	    "enveloping: the rise (%.3f m) is longer than the point's by the "
	    "order of the patch length (%.3f m)", rise_e, patch);
	OK(first_reach(xs, he, N, 0.1) < first_reach(xs, hp, N, 0.1) - 0.1,
	    "enveloping: the rise starts ahead (the front of the tread meets "
	    "the cleat first)");
	OK(mfe < mfp, "enveloping: peak load %.0f N below the point "
	    "contact's %.0f N", mfe, mfp);
	/* continuity of the enveloping forces along the path */
	{
		double jump = 0;

		for (i = 1; i < N; i++)
			jump = fmax(jump, fabs(fze[i] - fze[i - 1]));
		OK(jump < 0.05 * mfe, "enveloping fz varies smoothly along the "
		    "path (largest step %.0f N per %.1f mm)", jump,
		    1400.0 / (N - 1));
	}
	road_free(rd);
}

static double
f_rough(double x, double y)
{
	return 0.01 * sin(7.1 * x + 0.3) * cos(3.3 * y) +
	    0.005 * sin(31 * x) * sin(17 * y + 1) + 0.002 * cos(83 * x + 2 * y);
}

/* Smoothness for the integrator's finite-difference Jacobians: along
 * random directions in the state (centre position, velocity, spin), the
 * enveloping contact's forces on a rough bicubic road have central
 * differences at steps h and h/2 that agree to O(h) (C1: no kinks), and
 * agree with the point contact's on the same road. */
static void
test_smoothness(void)
{
	tire_params p;
	road *rd = grid_road(f_rough, -1, -1, 0.02, 0.02, 201, 101);
	int c, i;

	tire_params_default(&p);
	if (!OK(rd != NULL, "smoothness road loads"))
		return;
	for (c = 0; c < 2; c++) {
		double worst = 0;
		const char *nm = c ? "enveloping" : "point";

		p.contact = c ? TIRE_ENVELOPING : TIRE_POINT;
		for (i = 0; i < 30; i++) {
			tire_in in, ip;
			tire_out o;
			double s[2] = { 0.001, -0.0005 }, ds[2], dir[9], d1[3], d2[3];
			double h = 1e-5, fp[3], fm[3];
			int k, m, r;

			wheel(&in, -0.5 + 1.5 * rng_uniform_at(8, 1, (uint64_t)i),
			    0.2 * rng_uniform_at(8, 2, (uint64_t)i) - 0.1,
			    p.r0 - 0.025, 0.02, 0.01, 10, 0.2, 0.05, 21.5);
			for (k = 0; k < 9; k++)
				dir[k] = rng_uniform_at(8, 10 + (uint64_t)k,
				    (uint64_t)i) - 0.5;
			for (r = 0; r < 2; r++) {
				double hh = r ? h / 2 : h;

				for (m = 0; m < 2; m++) {
					double sg = m ? -hh : hh;

					ip = in;
					for (k = 0; k < 3; k++) {
						ip.c[k] += sg * 0.1 * dir[k];
						ip.v[k] += sg * dir[3 + k];
						ip.w[k] += sg * 10 * dir[6 + k];
					}
					tire_eval(&p, rd, &ip, s, &o, ds);
					for (k = 0; k < 3; k++)
						(m ? fm : fp)[k] = o.F[k];
				}
				for (k = 0; k < 3; k++)
					(r ? d2 : d1)[k] = (fp[k] - fm[k]) / (2 * hh);
			}
			for (k = 0; k < 3; k++)
				worst = fmax(worst, fabs(d1[k] - d2[k]) /
				    (fabs(d1[k]) + 1e3));
		}
		OK(worst < 1e-3, "%s: forces smooth in the state (central "
		    "differences at h and h/2 agree, worst relative %.2g)", nm,
		    worst);
	}
	road_free(rd);
}

/* The real Belgian block (samples/roads/belgian_block.crg, a 2 m x
 * 0.8 m region free of missing nodes converted to rgrd through the
 * roadfmt library): a wheel at its static height rolled along it.  The
 * enveloping contact filters the block edges: its load varies less than
 * the point contact's, with about the same mean. */
static road *
belgian_block(void)
{
	FILE *in = fopen(TOP "/samples/roads/belgian_block.crg", "rb");
	FILE *mem = tmpfile();
	road_src *src = NULL, *rs = NULL;
	road_sink *k = NULL;
	road_info info;
	double region[4] = { 731.0, 733.0, -0.4, 0.4 };
	const float *sl;
	rgrd_reader *rdr = NULL;
	rgrd_info gi;
	road *r = NULL;
	rq_err e;
	int ok, st = 1;

	memset(&info, 0, sizeof info);
	if (!in || !mem) {
		if (in)
			fclose(in);
		if (mem)
			fclose(mem);
		return NULL;
	}
	ok = road_src_open(&src, in, "belgian_block.crg", &e) == RQ_OK;
	ok = ok && road_src_resample(&rs, src, region, 0, 0, &e) == RQ_OK;
	if (!ok)
		road_src_free(src);
	ok = ok && road_src_next(rs, &info, &e) == 1 &&
	    road_sink_new(&k, ROAD_FMT_RGRD, mem, "mem", NULL, &e) == RQ_OK &&
	    road_sink_begin(k, &info, &e) == RQ_OK;
	while (ok && (st = road_src_slice(rs, &sl, &e)) == 1)
		ok = road_sink_slice(k, sl, &e) == RQ_OK;
	ok = ok && st == 0 && road_sink_end(k, &e) == RQ_OK;
	road_sink_free(k);
	road_src_free(rs);
	road_info_clear(&info);
	fclose(in);
	rewind(mem);
	if (ok && rgrd_reader_new(&rdr, mem, "mem", &e) == RQ_OK &&
	    rgrd_reader_next(rdr, &gi, &e) == 1 &&
	    road_from_rgrd(&r, rdr, &gi, &e) != RQ_OK)
		r = NULL;
	rgrd_reader_free(rdr);
	fclose(mem);
	if (!ok)
		printf("# belgian block: %s\n", e.msg);
	return r;
}

static void
test_belgian_block(void)
{
	enum { N = 600 };
	tire_params p;
	road *rd = belgian_block();
	double mean[2] = { 0, 0 }, sd[2] = { 0, 0 }, jump[2] = { 0, 0 };
	double zc, d0;
	int c, i;

	tire_params_default(&p);
	if (!OK(rd != NULL, "belgian block loads as a road"))
		return;
	d0 = p.fz_nom / p.cz;
	/* the block tops' level: the wheel at static deflection above the
	 * mean height of the line */
	{
		double m = 0;

		for (i = 0; i < N; i++)
			m += road_height(rd, 731.2 + 1.6 * i / N, 0.0, NULL);
		zc = m / N + p.r0 - d0;
	}
	for (c = 0; c < 2; c++) {
		double prev = 0, m2 = 0;

		p.contact = c ? TIRE_ENVELOPING : TIRE_POINT;
		for (i = 0; i < N; i++) {
			tire_in in;
			tire_out o;
			double s[2] = { 0, 0 }, ds[2];

			wheel(&in, 731.2 + 1.6 * i / N, 0.0, zc, 0, 0, 0, 0, 0, 0);
			tire_eval(&p, rd, &in, s, &o, ds);
			mean[c] += o.fz / N;
			m2 += o.fz * o.fz / N;
			if (i)
				jump[c] = fmax(jump[c], fabs(o.fz - prev));
			prev = o.fz;
		}
		sd[c] = sqrt(fmax(0, m2 - mean[c] * mean[c]));
	}
	printf("# belgian block, wheel at static height over 1.6 m: fz mean / "
	    "sd / largest step per 2.7 mm: point %.0f / %.0f / %.0f N, "
	    "enveloping %.0f / %.0f / %.0f N\n", mean[0], sd[0], jump[0],
	    mean[1], sd[1], jump[1]);
	OK(sd[1] < 0.7 * sd[0], "belgian block: the enveloping load varies "
	    "less (sd %.0f N) than the point contact's (%.0f N)", sd[1], sd[0]);
	OK(jump[1] < 0.5 * jump[0], "belgian block: and has no steps at the "
	    "block edges (largest %.0f N against %.0f N)", jump[1], jump[0]);
	road_free(rd);
}

static void
test_timing(void)
{
	tire_params p;
	road *rd = grid_road(f_rough, -1, -1, 0.02, 0.02, 301, 101);
	int c, i, n = 200000;
	double sink = 0;

	tire_params_default(&p);
	if (!OK(rd != NULL, "timing road loads"))
		return;
	for (c = 0; c < 2; c++) {
		double t0, t1;
		tire_in in;
		tire_out o;
		double s[2] = { 0.001, -0.0005 }, ds[2];

		p.contact = c ? TIRE_ENVELOPING : TIRE_POINT;
		t0 = cli_now();
		for (i = 0; i < n; i++) {
			wheel(&in, -0.5 + 4.0 * i / n, 0.1, p.r0 - 0.02, 0.01, 0.01,
			    10, 0.1, 0, 21.8);
			tire_eval(&p, rd, &in, s, &o, ds);
			sink += o.fz;
		}
		t1 = cli_now();
		printf("# tire_eval %s: %.0f ns per call (%d calls, %d road "
		    "evaluations each)\n", c ? "enveloping" : "point",
		    (t1 - t0) / n * 1e9, n, c ? p.plan.n : 1);
		OK((t1 - t0) / n < 50e-6, "%s: tire_eval %.0f ns per call",
		    c ? "enveloping" : "point", (t1 - t0) / n * 1e9);
	}
	OK(sink > 0, "timing loop did work");
	road_free(rd);
}

int
main(void)
{
	test_params();
	test_vertical();
	test_curves();
	test_relaxation();
	test_symmetry_and_moments();
	test_plane_agreement();
	test_footprint();
	test_cleat();
	test_smoothness();
	test_belgian_block();
	test_timing();
	return tap_done();
}
