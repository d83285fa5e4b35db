/*
 * tire.c — the tire of tire.h: contact geometry (single point or
 * enveloping), vertical force, TMeasy slip forces with first-order tire
 * dynamics, rolling resistance and aligning torque.
 *
 * Sources (equations re-derived and written here, not copied):
 *  - G. Rill, "Road Vehicle Dynamics: Fundamentals and Modeling", CRC
 *    Press 2011, ch. 3 (TMeasy): the characteristic curve (rational
 *    function up to s_M, cubic step to s_S, constant beyond), the
 *    normalised combined slip, the pneumatic trail, the dynamic rolling
 *    radius r_d = 2/3 r0 + 1/3 r_s;
 *  - G. Rill, "First order tire dynamics", ECCOMAS III European Conf. on
 *    Computational Mechanics, Lisbon 2006: the tread deflection dynamics
 *    dx_e/dt = -(v_T c x_e + F/s v_s) / (v_T d + F/s);
 *  - the load dependence through the points at 1x and 2x nominal load
 *    (quadratic through 0 for forces and slopes, linear for slips) and the
 *    friction scaling as in Project Chrono's ChTMeasyTire (R. Gericke).
 *  - Enveloping: a penetration-weighted effective road plane over sample
 *    points on the undeformed tread, in the spirit of the radial-spring /
 *    effective-plane contacts (P. W. A. Zegelaar, "The dynamic response of
 *    tyres to brake torque variations and road unevennesses", PhD thesis,
 *    TU Delft 1998; A. J. C. Schmeitz, "A semi-empirical three-dimensional
 *    model of the pneumatic tyre rolling over arbitrarily uneven road
 *    surfaces", PhD thesis, TU Delft 2004): see env_plane().
 *
 * Invariants: tire_eval allocates nothing and reads only its arguments;
 * every division is by a quantity bounded away from zero (v_low > 0,
 * d > 0, dF0 > 0 when loaded).
 */
#include "tire.h"

#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

/* Below this |ey x ez| the spin axis is vertical (wheel lying flat): no
 * longitudinal direction, treated as no contact. */
#define TIRE_AXIS_MIN 1e-6
/* Friction scale below which the tire transmits no slip force (ice
 * limit, keeps the slip curves' scaled s_M, s_S positive). */
#define TIRE_MUSCALE_MIN 1e-6
/* Rolling resistance reaches full strength over this rolling speed
 * (m/s): Omega r_d / sqrt((Omega r_d)^2 + v^2) replaces sign(Omega) so the
 * torque is smooth through standstill (no chatter). */
#define TIRE_RR_V 0.25
/* Regularisation of the effective plane's slopes, as a fraction of the
 * tread width squared, relative to the total weight: keeps the 2 x 2
 * normal equations regular with one rib or one touching point (the
 * slopes are pulled towards the road gradient under the wheel). */
#define TIRE_ENV_REG 1e-4
#define TIRE_SQRT1_2 0.70710678118654752440

void
tire_params_default(tire_params *p)
{
	memset(p, 0, sizeof *p);
	p->contact = TIRE_ENVELOPING;
	/*
	 * The 37x12.5R16.5 HMMWV tire, as Project Chrono tabulates it for
	 * its TMeasy tire (data/vehicle/hmmwv/tire/HMMWV_TMeasyTire.json;
	 * the same values are the HMMWV defaults of the Chrono-derived
	 * reduced-order vehicle models, e.g. chrono-HIL's TMeasyParam).
	 * Facts: unloaded radius 0.4699 m, width 0.3175 m (12.5 in),
	 * vertical stiffness 411121 N/m, vertical damping 3900 N s/m,
	 * nominal load 8562.8266 N, maximum load 29969.893 N, friction 0.8,
	 * rolling resistance 0.015, tread stiffness 185004.42 / 164448.37
	 * N/m and damping 3700 / 3488 N s/m (longitudinal / lateral).
	 */
	p->r0 = 0.4699;
	p->width = 0.3175;
	p->cz = 411121.0;
	p->dz = 3900.0;
	p->dz_defl = 0.002;
	p->fz_nom = 8562.8266;
	p->fz_max = 29969.893;
	p->mu = 0.8;
	p->mu0 = 0.8;
	/* curve points at 1x and 2x nominal load (same source) */
	p->x.df0[0] = 151447.29;  p->x.df0[1] = 236412.79;
	p->x.fm[0] = 7575.3614;   p->x.fm[1] = 12808.276;
	p->x.sm[0] = 0.12;        p->x.sm[1] = 0.15;
	p->x.fs[0] = 4657.9208;   p->x.fs[1] = 8625.3352;
	p->x.ss[0] = 0.9;         p->x.ss[1] = 0.95;
	p->y.df0[0] = 50931.693;  p->y.df0[1] = 94293.847;
	p->y.fm[0] = 6615.0404;   p->y.fm[1] = 12509.947;
	p->y.sm[0] = 0.38786;     p->y.sm[1] = 0.38786;
	p->y.fs[0] = 6091.5092;   p->y.fs[1] = 11443.875;
	p->y.ss[0] = 0.82534;     p->y.ss[1] = 0.91309;
	p->nto0[0] = 0.178;       p->nto0[1] = 0.19;
	p->synto0[0] = 0.40726;   p->synto0[1] = 0.40726;
	p->syntoe[0] = 0.82534;   p->syntoe[1] = 0.91309;
	p->rr = 0.015;
	p->cx = 185004.42;
	p->cy = 164448.37;
	p->dx = 3700.0;
	p->dy = 3488.0;
	/* Chrono's TMeasy regularising speed is 0.01 m/s; the tread
	 * spring-damper carries standstill, so any small value works. */
	p->v_low = 0.01;
	/* enveloping plan: 3 ribs x 15 points over +-0.25 m (the patch
	 * half-length at 2x nominal load is sqrt(2 r0 2 Fz/cz) = 0.20 m;
	 * the rest looks ahead and behind for obstacles), 3.6 cm apart */
	p->nrib = 3;
	p->npt = 15;
	p->env_len = 0.25;
	p->env_eps = 1e-3;
	tire_params_check(p, NULL);
}

int
tire_nstate(const tire_params *p)
{
	(void)p;
	return TIRE_NSTATE;
}

/* ---------------- parameters by key ---------------- */

enum ptype { P_DBL, P_INT, P_CONTACT };

struct pkey {
	const char *key;
	enum ptype type;
	size_t off;
};

#define PD(k, f) { k, P_DBL, offsetof(tire_params, f) }
static const struct pkey pkeys[] = {
	{ "contact", P_CONTACT, offsetof(tire_params, contact) },
	PD("r0", r0), PD("width", width), PD("cz", cz), PD("dz", dz),
	PD("dz_defl", dz_defl),
	PD("fz_nom", fz_nom), PD("fz_max", fz_max), PD("mu", mu),
	PD("mu0", mu0),
	PD("x.df0_1", x.df0[0]), PD("x.df0_2", x.df0[1]),
	PD("x.fm_1", x.fm[0]), PD("x.fm_2", x.fm[1]),
	PD("x.sm_1", x.sm[0]), PD("x.sm_2", x.sm[1]),
	PD("x.fs_1", x.fs[0]), PD("x.fs_2", x.fs[1]),
	PD("x.ss_1", x.ss[0]), PD("x.ss_2", x.ss[1]),
	PD("y.df0_1", y.df0[0]), PD("y.df0_2", y.df0[1]),
	PD("y.fm_1", y.fm[0]), PD("y.fm_2", y.fm[1]),
	PD("y.sm_1", y.sm[0]), PD("y.sm_2", y.sm[1]),
	PD("y.fs_1", y.fs[0]), PD("y.fs_2", y.fs[1]),
	PD("y.ss_1", y.ss[0]), PD("y.ss_2", y.ss[1]),
	PD("nto0_1", nto0[0]), PD("nto0_2", nto0[1]),
	PD("synto0_1", synto0[0]), PD("synto0_2", synto0[1]),
	PD("syntoe_1", syntoe[0]), PD("syntoe_2", syntoe[1]),
	PD("rr", rr), PD("cx", cx), PD("cy", cy), PD("dx", dx), PD("dy", dy),
	PD("v_low", v_low),
	{ "nrib", P_INT, offsetof(tire_params, nrib) },
	{ "npt", P_INT, offsetof(tire_params, npt) },
	PD("env_len", env_len), PD("env_eps", env_eps),
};
#undef PD

int
tire_param_set(tire_params *p, const char *key, const char *value,
    rq_err *e)
{
	tire_params t = *p;
	size_t k;
	char *end;
	int st;

	for (k = 0; k < sizeof pkeys / sizeof pkeys[0]; k++)
		if (strcmp(pkeys[k].key, key) == 0)
			break;
	if (k == sizeof pkeys / sizeof pkeys[0])
		return rq_err_set(e, RQ_EDATA, "tire: unknown parameter `%s`",
		    key);
	errno = 0;
	switch (pkeys[k].type) {
	case P_DBL: {
		double v = strtod(value, &end);

		if (end == value || *end || errno || !isfinite(v))
			return rq_err_set(e, RQ_EDATA, "tire: %s = `%s`: not a "
			    "finite number", key, value);
		*(double *)((char *)&t + pkeys[k].off) = v;
		break;
	}
	case P_INT: {
		long v = strtol(value, &end, 10);

		if (end == value || *end || errno || v < -1000000 ||
		    v > 1000000)
			return rq_err_set(e, RQ_EDATA, "tire: %s = `%s`: not an "
			    "integer", key, value);
		*(int *)((char *)&t + pkeys[k].off) = (int)v;
		break;
	}
	case P_CONTACT:
		if (strcmp(value, "point") == 0)
			t.contact = TIRE_POINT;
		else if (strcmp(value, "enveloping") == 0)
			t.contact = TIRE_ENVELOPING;
		else
			return rq_err_set(e, RQ_EDATA, "tire: contact = `%s`: "
			    "expected point or enveloping", value);
		break;
	}
	if ((st = tire_params_check(&t, e)) != RQ_OK)
		return st;
	*p = t;
	return RQ_OK;
}

/* Load interpolation (Chrono's ChTMeasyTire InterpQ / InterpL):
 * quadratic through (0, 0), (1, y1), (2, y2) in q = Fz / Fz_nom for
 * forces and slopes; linear through (1, y1), (2, y2) for slips. */
static double
interp_q(double q, const double y[2])
{
	return q * (2 * y[0] - 0.5 * y[1] - (y[0] - 0.5 * y[1]) * q);
}

static double
interp_l(double q, const double y[2])
{
	return y[0] + (y[1] - y[0]) * (q - 1);
}

static int
check_curve(const tire_curve *c, char d, double qmax, rq_err *e)
{
	/* positive data, s_M < s_S, F_S <= F_M; and the interpolated curve
	 * stays valid over the whole load range 0 < q <= qmax (the
	 * quadratic's and the lines' extremes are at the ends or at the
	 * quadratic's vertex). */
	double qs[3] = { 1e-9, qmax, 0 };
	int k, n = 2;

	for (k = 0; k < 2; k++) {
		if (!(c->df0[k] > 0) || !(c->fm[k] > 0) || !(c->sm[k] > 0) ||
		    !(c->fs[k] > 0) || !(c->ss[k] > c->sm[k]) ||
		    c->fs[k] > c->fm[k])
			return rq_err_set(e, RQ_EDATA, "tire: %c curve at %dx "
			    "nominal load: need df0, fm, sm, fs > 0, sm < ss, "
			    "fs <= fm", d, k + 1);
	}
	for (k = 0; k < n; k++) {
		double q = qs[k];

		if (!(interp_q(q, c->df0) > 0) || !(interp_q(q, c->fm) > 0) ||
		    !(interp_q(q, c->fs) > 0) || !(interp_l(q, c->sm) > 0) ||
		    !(interp_l(q, c->ss) > interp_l(q, c->sm)) ||
		    interp_q(q, c->fs) > interp_q(q, c->fm) * (1 + 1e-12))
			return rq_err_set(e, RQ_EDATA, "tire: %c curve "
			    "interpolated to %.3g x nominal load becomes "
			    "invalid (non-positive or s_m >= s_s or fs > fm); "
			    "lower fz_max or fix the points", d, q);
	}
	return RQ_OK;
}

int
tire_params_check(tire_params *p, rq_err *e)
{
	double qmax;
	int i, j;

#define NEED(cond, key, what) do { if (!(cond)) return rq_err_set(e, \
	RQ_EDATA, "tire: %s: %s", key, what); } while (0)
	NEED(p->contact == TIRE_POINT || p->contact == TIRE_ENVELOPING,
	    "contact", "point or enveloping");
	NEED(p->r0 > 0 && isfinite(p->r0), "r0", "must be > 0");
	NEED(p->width > 0 && isfinite(p->width), "width", "must be > 0");
	NEED(p->cz > 0 && isfinite(p->cz), "cz", "must be > 0");
	NEED(p->dz >= 0 && isfinite(p->dz), "dz", "must be >= 0");
	NEED(p->dz_defl >= 0 && isfinite(p->dz_defl), "dz_defl", "must be >= 0");
	NEED(p->fz_nom > 0 && isfinite(p->fz_nom), "fz_nom", "must be > 0");
	NEED(p->fz_max >= p->fz_nom && isfinite(p->fz_max), "fz_max",
	    "must be >= fz_nom");
	NEED(p->mu >= 0 && isfinite(p->mu), "mu", "must be >= 0");
	NEED(p->mu0 > 0 && isfinite(p->mu0), "mu0", "must be > 0");
	NEED(p->rr >= 0 && p->rr < 1, "rr", "must be in [0, 1)");
	NEED(p->cx > 0 && isfinite(p->cx), "cx", "must be > 0");
	NEED(p->cy > 0 && isfinite(p->cy), "cy", "must be > 0");
	NEED(p->dx > 0 && isfinite(p->dx), "dx", "must be > 0");
	NEED(p->dy > 0 && isfinite(p->dy), "dy", "must be > 0");
	NEED(p->v_low > 0 && isfinite(p->v_low), "v_low", "must be > 0");
	NEED(p->nrib >= 1 && p->nrib <= TIRE_MAX_RIB, "nrib",
	    "must be 1..7");
	NEED(p->npt >= 3 && p->npt <= TIRE_MAX_PT, "npt", "must be 3..31");
	NEED(p->env_len > 0 && p->env_len < p->r0, "env_len",
	    "must be in (0, r0)");
	NEED(p->env_eps > 0 && isfinite(p->env_eps), "env_eps",
	    "must be > 0");
	for (i = 0; i < 2; i++) {
		NEED(p->nto0[i] >= 0 && p->nto0[i] < 1, i ? "nto0_2" : "nto0_1",
		    "must be in [0, 1)");
		NEED(p->synto0[i] > 0 && p->syntoe[i] >= p->synto0[i],
		    i ? "synto0_2" : "synto0_1", "need 0 < synto0 <= syntoe");
	}
#undef NEED
	qmax = p->fz_max / p->fz_nom;
	if (check_curve(&p->x, 'x', qmax, e) || check_curve(&p->y, 'y', qmax,
	    e))
		return RQ_EDATA;
	/* the plan: ribs at the centres of nrib equal strips of the tread,
	 * points evenly over [-env_len, env_len] */
	p->plan.n = p->nrib * p->npt;
	for (i = 0; i < p->nrib; i++)
		for (j = 0; j < p->npt; j++) {
			int k = i * p->npt + j;
			double xi = p->env_len * (2.0 * j / (p->npt - 1) - 1);

			p->plan.xi[k] = xi;
			p->plan.rho[k] = sqrt(p->r0 * p->r0 - xi * xi);
			p->plan.eta[k] = p->width * ((i + 0.5) / p->nrib - 0.5);
		}
	return RQ_OK;
}

/* ---------------- small vector helpers ---------------- */

/* sqrt(a^2 + b^2) without libm's hypot (slow; the arguments here are
 * forces in N and slips, far from overflow) */
static double
len2(double a, double b)
{
	return sqrt(a * a + b * b);
}

static double
dot3(const double *a, const double *b)
{
	return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void
cross3(const double *a, const double *b, double *c)
{
	c[0] = a[1] * b[2] - a[2] * b[1];
	c[1] = a[2] * b[0] - a[0] * b[2];
	c[2] = a[0] * b[1] - a[1] * b[0];
}

/* ---------------- contact geometry ---------------- */

/* The plane of the road under the tire: a point p0 on it, its unit
 * normal n (n_z > 0) and the friction factor. */
struct plane {
	double p0[3], n[3], mu;
};

static void
plane_from_slope(struct plane *pl, double x, double y, double z, double gx,
    double gy, double mu)
{
	double s = 1 / sqrt(1 + gx * gx + gy * gy);

	pl->p0[0] = x;
	pl->p0[1] = y;
	pl->p0[2] = z;
	pl->n[0] = -gx * s;
	pl->n[1] = -gy * s;
	pl->n[2] = s;
	pl->mu = mu;
}

/*
 * Enveloping contact.  Sample point k sits on rib i of the undeformed
 * tread (offset eta along the spin axis) at longitudinal offset xi: the
 * lowest point of the rib's circle there, P = c + eta e_s + xi e_x0 -
 * rho e_w (rho = sqrt(r0^2 - xi^2), e_x0 the horizontal heading, e_w the
 * wheel-plane up direction).  Its penetration into the road is
 * p = z_road(P_x, P_y) - P_z.  The effective road plane is the weighted
 * least-squares plane z = h + a (X - Xb) + b (Y - Yb) through the sampled
 * road points, with weights
 *     w(p) = eps + p               for p > 0   (a radial spring's force
 *                                               is proportional to p),
 *     w(p) = eps^2 / (eps - p)     for p <= 0  (C1 at 0, -> 0 far away),
 * so the touching points dominate: a cleat entering the front of the
 * patch lifts and tilts the plane gradually, over about the patch
 * length, and a feature narrower than the patch raises it only by its
 * share.  Any weights reproduce a plane road exactly, so on a plane
 * the enveloping and point contacts coincide.  Cost: plan.n + 1 road
 * evaluations and O(plan.n) arithmetic.
 */
static void
env_plane(const tire_params *p, const road *rd, const double *c,
    const double *es, const double *ex0, const double *ew,
    struct plane *pl)
{
	const tire_plan *pn = &p->plan;
	double eps = p->env_eps;
	double W = 0, Sx = 0, Sy = 0, Sz = 0, Sm = 0;
	double Sxx = 0, Sxy = 0, Syy = 0, Sxz = 0, Syz = 0;
	double xb, yb, zb, det, a, b, a0, b0, reg;
	double ox[TIRE_MAX_RIB * TIRE_MAX_PT], oy[TIRE_MAX_RIB * TIRE_MAX_PT];
	double px[TIRE_MAX_RIB * TIRE_MAX_PT], py[TIRE_MAX_RIB * TIRE_MAX_PT];
	double pz[TIRE_MAX_RIB * TIRE_MAX_PT], pmu[TIRE_MAX_RIB * TIRE_MAX_PT];
	int k;

	/* the sample points, their heights in one call, then one pass of
	 * weighted raw moments in coordinates relative to the wheel centre
	 * (offsets < r0, so the centring below loses nothing to
	 * cancellation whatever the road's absolute elevation) */
	for (k = 0; k < pn->n; k++) {
		ox[k] = pn->eta[k] * es[0] + pn->xi[k] * ex0[0] -
		    pn->rho[k] * ew[0];
		oy[k] = pn->eta[k] * es[1] + pn->xi[k] * ex0[1] -
		    pn->rho[k] * ew[1];
		px[k] = c[0] + ox[k];
		py[k] = c[1] + oy[k];
	}
	road_heights(rd, pn->n, px, py, pz, pmu);
	for (k = 0; k < pn->n; k++) {
		double oz = pn->eta[k] * es[2] - pn->rho[k] * ew[2];
		double mu = pmu[k], dz, pen, wk;

		/* ex0 is horizontal: no xi term in oz */
		dz = pz[k] - c[2];
		pen = dz - oz;
		wk = pen > 0 ? eps + pen : eps * eps / (eps - pen);
		W += wk;
		Sx += wk * ox[k];
		Sy += wk * oy[k];
		Sz += wk * dz;
		Sm += wk * mu;
		Sxx += wk * ox[k] * ox[k];
		Sxy += wk * ox[k] * oy[k];
		Syy += wk * oy[k] * oy[k];
		Sxz += wk * ox[k] * dz;
		Syz += wk * oy[k] * dz;
	}
	xb = Sx / W;
	yb = Sy / W;
	zb = Sz / W;
	Sxx -= W * xb * xb;
	Sxy -= W * xb * yb;
	Syy -= W * yb * yb;
	Sxz -= W * xb * zb;
	Syz -= W * yb * zb;
	/* the regularisation pulls the slopes towards the road's gradient
	 * under the wheel (a0, b0), so that a plane road stays exact */
	road_eval(rd, c[0] - p->r0 * ew[0], c[1] - p->r0 * ew[1], NULL, &a0,
	    &b0, NULL);
	reg = TIRE_ENV_REG * p->width * p->width * W;
	Sxx += reg;
	Syy += reg;
	Sxz += reg * a0;
	Syz += reg * b0;
	det = Sxx * Syy - Sxy * Sxy;
	a = (Syy * Sxz - Sxy * Syz) / det;
	b = (Sxx * Syz - Sxy * Sxz) / det;
	plane_from_slope(pl, c[0] + xb, c[1] + yb, c[2] + zb, a, b, Sm / W);
}

/* ---------------- TMeasy ---------------- */

/* The characteristic curve F(s), s >= 0 (Rill 2011, sec. 3.7): rational
 * up to s_M with F(0) = 0, F'(0) = df0, F(s_M) = F_M, F'(s_M) = 0; a
 * cubic step from F_M down to F_S on [s_M, s_S]; F_S beyond. */
static double
tm_curve(double s, double df0, double sm, double fm, double ss, double fs)
{
	if (s <= 0)
		return 0;
	if (s >= ss)
		return fs;
	if (s < sm) {
		double sn = s / sm, pp = df0 * sm / fm - 2;

		return df0 * s / (1 + sn * (sn + pp));
	} else {
		double u = (s - sm) / (ss - sm);

		return fm - (fm - fs) * u * u * (3 - 2 * u);
	}
}

/* Normalised pneumatic trail n / L as a function of |sy| (Rill 2011,
 * sec. 3.8): from n0 at 0, through 0 at s0, back to 0 at sE. */
static double
tm_trail(double sy, double n0, double s0, double se)
{
	double a = fabs(sy), wf;

	if (se < s0)
		se = s0;
	if (a >= se)
		return 0;
	wf = s0 / se;
	if (a <= s0) {
		double u = a / s0;

		return n0 * ((1 - wf) * (1 - u) + wf * (1 - (3 - 2 * u) * u * u));
	} else {
		double u = (se - a) / (se - s0);

		return -n0 * (1 - wf) * (a - s0) / s0 * u * u;
	}
}

/* The steady-state TMeasy state at load fz, slips sx, sy (TMeasy's
 * definitions: sx = -v_sx / v_T, sy = -v_sy / v_T), road friction factor
 * mu_road, deflection defl (for the trail's patch length). */
struct tm_state {
	double fx, fy;     /* steady-state forces, N */
	double fos;        /* secant slope F/s of the combined curve, N */
	double hsx, hsy;   /* slip normalisation factors */
	double trail;      /* pneumatic trail, m */
};

static void
tm_forces(const tire_params *p, double fz, double sx, double sy,
    double mu_road, double defl, struct tm_state *t)
{
	double mus = mu_road * p->mu / p->mu0;
	double fzc = fz < p->fz_max ? fz : p->fz_max;
	double q = fzc / p->fz_nom;

	t->fx = t->fy = t->fos = t->trail = 0;
	t->hsx = t->hsy = 1;
	if (!(fz > 0) || !(mus > TIRE_MUSCALE_MIN))
		return;
	{
		/* load dependence (1x / 2x points) and friction scaling of the
		 * maxima, sliding values and their slips, as in Chrono */
		double dfx0 = interp_q(q, p->x.df0), dfy0 = interp_q(q, p->y.df0);
		double fxm = mus * interp_q(q, p->x.fm);
		double fym = mus * interp_q(q, p->y.fm);
		double fxsl = mus * interp_q(q, p->x.fs);
		double fysl = mus * interp_q(q, p->y.fs);
		double sxm = mus * interp_l(q, p->x.sm);
		double sym = mus * interp_l(q, p->y.sm);
		double sxs = mus * interp_l(q, p->x.ss);
		double sys = mus * interp_l(q, p->y.ss);
		double nto0 = interp_l(q, p->nto0);
		double synto0 = mus * interp_l(q, p->synto0);
		double syntoe = mus * interp_l(q, p->syntoe);
		double sxn, syn, sc, cph, sph, df0, sm, fm, ss, fs, f;

		/* normalised combined slip (Rill 2011, sec. 3.7.3): each
		 * direction's slip scaled so that the two curves' maxima and
		 * initial slopes are comparable, s = |(sx/hsx, sy/hsy)| */
		t->hsx = sxm / (sxm + sym) +
		    (fxm / dfx0) / (fxm / dfx0 + fym / dfy0);
		t->hsy = sym / (sxm + sym) +
		    (fym / dfy0) / (fxm / dfx0 + fym / dfy0);
		sxn = sx / t->hsx;
		syn = sy / t->hsy;
		sc = len2(sxn, syn);
		if (sc > 0) {
			cph = sxn / sc;
			sph = syn / sc;
		} else {
			cph = sph = TIRE_SQRT1_2;
		}
		df0 = len2(dfx0 * t->hsx * cph, dfy0 * t->hsy * sph);
		fm = len2(fxm * cph, fym * sph);
		sm = len2(sxm / t->hsx * cph, sym / t->hsy * sph);
		fs = len2(fxsl * cph, fysl * sph);
		ss = len2(sxs / t->hsx * cph, sys / t->hsy * sph);
		f = tm_curve(sc, df0, sm, fm, ss, fs);
		t->fos = sc > 0 ? f / sc : df0;   /* limit at s = 0: df0 */
		t->fx = f * cph;
		t->fy = f * sph;
		/* trail from the patch length L = 2 sqrt(r0 defl) (Rill's
		 * estimate, as in Chrono) */
		if (defl > 0)
			t->trail = 2 * sqrt(p->r0 * defl) *
			    tm_trail(sy, nto0, synto0, syntoe);
	}
}

int
tire_steady(const tire_params *p, double fz, double sx, double sy,
    double mu_road, double *fx, double *fy)
{
	struct tm_state t;

	if (!isfinite(fz) || !isfinite(sx) || !isfinite(sy) ||
	    !isfinite(mu_road))
		return 1;
	tm_forces(p, fz, sx, sy, mu_road, 0, &t);
	*fx = t.fx;
	*fy = t.fy;
	return 0;
}

/* ---------------- evaluation ---------------- */

/* The wheel's axes from its orientation A (row-major, body y the spin
 * axis): the unit spin axis e_s, the horizontal heading e_x0 = e_s x e_z
 * and the wheel-plane up direction e_w = e_x0 x e_s.  0, 1 for a spin axis
 * within TIRE_AXIS_MIN of vertical (no heading: no contact), -1 for a
 * zero or non-finite one. */
static int
wheel_axes(const double *A, double *es, double *ex0, double *ew)
{
	double nrm;
	int k;

	es[0] = A[1];
	es[1] = A[4];
	es[2] = A[7];
	nrm = sqrt(dot3(es, es));
	if (!(nrm > 0) || !isfinite(nrm))
		return -1;
	for (k = 0; k < 3; k++)
		es[k] /= nrm;
	ex0[0] = es[1];
	ex0[1] = -es[0];
	ex0[2] = 0;
	nrm = len2(ex0[0], ex0[1]);
	if (nrm < TIRE_AXIS_MIN)
		return 1;
	ex0[0] /= nrm;
	ex0[1] /= nrm;
	cross3(ex0, es, ew);
	return 0;
}

static void
out_clear(tire_out *o)
{
	memset(o, 0, sizeof *o);
	o->n_eff[2] = 1;
}

double
tire_rr_factor(double v)
{
	return v / sqrt(v * v + TIRE_RR_V * TIRE_RR_V);
}

int
tire_eval(const tire_params *p, const road *rd, const tire_in *in,
    const double *s, tire_out *out, double *ds)
{
	double es[3], ex0[3], ew[3], ex[3], ey[3], ezw[3], nrm;
	double defl, ddefl, fz, rs, rd_, omega, vsx, vsy, vr, rcp[3], vcp[3];
	double xdot, ydot, fx, fy, murs, ncos;
	struct tm_state tm;
	struct plane pl;
	const double *n;
	int k;

	out_clear(out);
	for (k = 0; k < 3; k++)
		if (!isfinite(in->c[k]) || !isfinite(in->v[k]) ||
		    !isfinite(in->w[k]))
			return 1;
	for (k = 0; k < 9; k++)
		if (!isfinite(in->A[k]))
			return 1;
	for (k = 0; k < TIRE_NSTATE; k++)
		if (!isfinite(s[k]))
			return 1;
	/* default: no contact, tread relaxes with d/c */
	ds[0] = -p->cx / p->dx * s[0];
	ds[1] = -p->cy / p->dy * s[1];
	if ((k = wheel_axes(in->A, es, ex0, ew)) != 0)
		return k < 0;

	if (p->contact == TIRE_ENVELOPING) {
		env_plane(p, rd, in->c, es, ex0, ew, &pl);
	} else {
		double bx = in->c[0] - p->r0 * ew[0], by = in->c[1] - p->r0 * ew[1];
		double z, gx, gy, mu;

		road_eval(rd, bx, by, &z, &gx, &gy, &mu);
		plane_from_slope(&pl, bx, by, z, gx, gy, mu);
	}
	n = pl.n;
	/* contact frame on the plane: e_x = e_s x n, e_y = n x e_x; the
	 * disc's point deepest below the plane is c - r0 e_zw, e_zw =
	 * e_x x e_s (the wheel-plane direction nearest n) */
	cross3(es, n, ex);
	nrm = sqrt(dot3(ex, ex));
	if (nrm < TIRE_AXIS_MIN)
		return 0;
	for (k = 0; k < 3; k++)
		ex[k] /= nrm;
	cross3(n, ex, ey);
	cross3(ex, es, ezw);
	ncos = dot3(ezw, n);            /* cos(camber against the plane) */
	{
		double d[3] = { in->c[0] - pl.p0[0], in->c[1] - pl.p0[1],
			in->c[2] - pl.p0[2] };

		defl = p->r0 * ncos - dot3(d, n);
	}
	for (k = 0; k < 3; k++) {
		out->n_eff[k] = n[k];
		out->cp[k] = in->c[k] - p->r0 * ezw[k] + defl * n[k];
	}
	/* effective height: the plane's height under the wheel centre */
	out->h_eff = pl.p0[2] - (n[0] * (in->c[0] - pl.p0[0]) +
	    n[1] * (in->c[1] - pl.p0[1])) / n[2];
	out->defl = defl;
	if (defl <= 0)
		return 0;
	/* vertical force: spring + damper on the deflection, the damper's
	 * share growing over the first dz_defl (continuous at touchdown),
	 * no pull */
	ddefl = -dot3(in->v, n);
	fz = p->cz * defl + p->dz * ddefl *
	    (defl < p->dz_defl ? defl / p->dz_defl : 1);
	if (fz <= 0)
		return 0;

	/* slip velocities (Rill 2011, sec. 3.4): static radius r_s, dynamic
	 * rolling radius r_d = 2/3 r0 + 1/3 r_s, transport velocity
	 * v_T = r_d |Omega| + v_low */
	rs = p->r0 - defl;
	rd_ = p->r0 - defl / 3;
	omega = dot3(in->w, es);
	for (k = 0; k < 3; k++)
		rcp[k] = out->cp[k] - in->c[k];
	cross3(in->w, rcp, vcp);
	for (k = 0; k < 3; k++)
		vcp[k] += in->v[k];
	vsx = dot3(in->v, ex) - omega * rd_;
	vsy = dot3(vcp, ey);
	vr = rd_ * fabs(omega) + p->v_low;
	out->kappa = -vsx / vr;
	out->alpha = atan(-vsy / vr);

	/* steady-state TMeasy forces at the current slip */
	tm_forces(p, fz, -vsx / vr, -vsy / vr, pl.mu, defl, &tm);
	/* first-order tire dynamics (Rill 2006): the tread deflection
	 * x_e with c x_e + d x_e' = F(slip of v_s + x_e'), the curve taken
	 * by its secant F/s in the normalised slip: */
	{
		double vtx = vr * tm.hsx, vty = vr * tm.hsy;

		xdot = -(vtx * p->cx * s[0] + tm.fos * vsx) /
		    (vtx * p->dx + tm.fos);
		ydot = -(vty * p->cy * s[1] + tm.fos * vsy) /
		    (vty * p->dy + tm.fos);
	}
	ds[0] = xdot;
	ds[1] = ydot;
	fx = p->cx * s[0] + p->dx * xdot;
	fy = p->cy * s[1] + p->dy * ydot;

	/* Forces and where they act: fx at the contact point, fy behind it
	 * by the pneumatic trail (aligning torque -trail fy), fz ahead of it
	 * by rr r_s (rolling resistance torque -rr fz r_s sign(Omega),
	 * smoothed); moment about the centre = sum of r x F. */
	murs = p->rr * rs * tire_rr_factor(omega * rd_);
	{
		double Fx[3], Fy[3], Fz[3], ry[3], rz[3], m[3];

		for (k = 0; k < 3; k++) {
			Fx[k] = fx * ex[k];
			Fy[k] = fy * ey[k];
			Fz[k] = fz * n[k];
			out->F[k] = Fx[k] + Fy[k] + Fz[k];
			ry[k] = rcp[k] - tm.trail * ex[k];
			rz[k] = rcp[k] + murs * ex[k];
		}
		cross3(rcp, Fx, out->M);
		cross3(ry, Fy, m);
		for (k = 0; k < 3; k++)
			out->M[k] += m[k];
		cross3(rz, Fz, m);
		for (k = 0; k < 3; k++)
			out->M[k] += m[k];
	}
	out->fx = fx;
	out->fy = fy;
	out->fz = fz;
	out->contact = 1;
	return 0;
}

/* ---------------- footprint ---------------- */

/* The points tire_eval samples, as env_plane places them: each plan
 * point c + eta e_s + xi e_x0 - rho e_w, and the point under the centre
 * c - r0 e_w (the point contact's only one, the enveloping contact's
 * gradient). */
int
tire_footprint(const tire_params *p, const tire_in *in, double box[4])
{
	double es[3], ex0[3], ew[3];
	const tire_plan *pn = &p->plan;
	int k, n = p->contact == TIRE_ENVELOPING ? pn->n : 0;

	if (!isfinite(in->c[0]) || !isfinite(in->c[1]) ||
	    wheel_axes(in->A, es, ex0, ew) != 0)
		return 1;
	box[0] = box[1] = in->c[0] - p->r0 * ew[0];
	box[2] = box[3] = in->c[1] - p->r0 * ew[1];
	for (k = 0; k < n; k++) {
		double x = in->c[0] + pn->eta[k] * es[0] + pn->xi[k] * ex0[0] -
		    pn->rho[k] * ew[0];
		double y = in->c[1] + pn->eta[k] * es[1] + pn->xi[k] * ex0[1] -
		    pn->rho[k] * ew[1];

		/* fmin and fmax for these finite numbers, inline (libm's
		 * calls were most of a row's road check) */
		box[0] = x < box[0] ? x : box[0];
		box[1] = x > box[1] ? x : box[1];
		box[2] = y < box[2] ? y : box[2];
		box[3] = y > box[3] ? y : box[3];
	}
	return 0;
}
