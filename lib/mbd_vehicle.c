/*
 * mbd_vehicle.c — the full-vehicle template (mbd_vehicle.h): the vehicle
 * file (mbd-vehicle(5)) and the multibody system built from it.
 *
 * The system is written as an mbd-model(5) text in memory and read by
 * the engine's own parser (one description of bodies, markers, joints
 * and force elements, the same checks), then the user elements are
 * added: the four tires (lib/tire on each belt body), the driver and a
 * probe per corner for the wheel travel; and the channel names of
 * DESIGN.md as aliases.
 *
 * Geometry follows Project Chrono's vehicle conventions (X forward, Y
 * left, Z up; each axle's hardpoints given for the left side in an axle
 * frame at the axle's location in the chassis frame, the right side
 * mirrored y -> -y).
 *
 * Controllers (documented in mbd-vehicle(5)):
 *  - speed: drive torque T = kp (V - vx) + z, z' = ki (V - vx), vx the
 *    chassis CoM velocity along the chassis x axis, T split equally over
 *    the four wheels about their spin axes, the reaction on the uprights;
 *  - steering: a servo on the rack (the pinion's force on the rack,
 *    F = -k (u - u_cmd) - c u', u the rack travel in the chassis), with
 *    the command u_cmd = ky (y - y_path) + kpsi psi (a straight-line path
 *    along x, psi the yaw of the chassis), clipped to +-rack.travel.
 */
#include "mbd_vehicle.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>
#include <errno.h>

#include "mbd_int.h"
#include "tire.h"

#define VH_MAXTAB 64
/* the shock map's tensions: up to VH_MAXTAB rates x lengths */
#define VH_MAXMAP 1024
/* Gravity, m/s^2 (standard gravity rounded as in the engine's models). */
#define VH_G 9.81

/* ---- parameters -------------------------------------------------------- */

typedef struct vh_axle {
	double loc[3];
	double spindle[3], upright[3], uca_f[3], uca_b[3], uca_u[3], uca_cm[3];
	double lca_f[3], lca_b[3], lca_u[3], lca_cm[3], spring_c[3], spring_a[3];
	double shock_c[3], shock_a[3], tierod_c[3], tierod_u[3];
	double m_spindle, m_upright, m_uca, m_lca, m_wheel;
	double J_spindle[3], J_upright[3], J_uca[3], J_lca[3], J_wheel[3];
	double spring_l0, spring_x[VH_MAXTAB], spring_f[VH_MAXTAB];
	int spring_n, spring_fn;
	double spring_scale, spring_min, spring_max, stop_k;
	double shock_comp, shock_reb, shock_scale, shock_round;
	/* the shock's tension map (shock.map.*): nml lengths, nmv rates,
	 * nmf tensions (nmv rows of nml); nml = 0: none */
	double map_l[VH_MAXTAB], map_v[VH_MAXTAB], map_f[VH_MAXMAP];
	int nml, nmv, nmf;
	double bk, bc, bkr, bcr;
	double m_belt, J_belt[3], belt_k[3], belt_c[3], belt_kr[3], belt_cr[3];
	tire_params tire;
} vh_axle;

typedef struct vh_tirectx {
	const tire_params *p;
	const road *rd;
} vh_tirectx;

/* the settle's speed loop: critically damped at this angular frequency */
#define VH_SETTLE_OMEGA 10.0

typedef struct vh_driver {
	double speed, lateral;
	double kp, ki, tmax;
	double kp_s, ki_s, t_fast;  /* the settle's speed loop, until t_fast */
	int at_rest;                /* the statics: no drive torque */
	double ky, kpsi, servo_k, servo_c, travel;
	double rack0[3];   /* rack CoM relative to the chassis CoM, chassis axes */
} vh_driver;

typedef struct vh_corner {
	double z0;         /* design wheel-centre height in the chassis frame */
	double c0[3];      /* wheel centre relative to the chassis CoM, chassis axes */
} vh_corner;

struct mbd_vehicle {
	char *name;
	unsigned long crc;
	double m_chassis, J_chassis[6], cg[3];
	double m_rack, J_rack[3];
	vh_axle ax[2];        /* front, rear */
	vh_driver drv;
	double settle, settle_rtol, settle_atol, rtol, atol, vatol_scale, dt_out,
	    h_max;
	int equil;            /* VH_STATICS or VH_SETTLE (run.equilibrium) */
	int statics_iters;    /* of the last build */
	double statics_resid;
	char statics_failed[RQ_ERR_MSG]; /* why the settle took over, or "" */
	int max_order;
	vh_tirectx tctx[4];
	vh_corner corner[4];
	int belt[4];          /* the belts' body indices (road check) */
};

enum { P_NUM, P_VEC, P_TAB, P_INT };
enum { VH_STATICS, VH_SETTLE };

typedef struct vh_param {
	char key[48];
	int type, n;         /* P_VEC: 3 (or 3|6 for inertia: n = 6 allows 3) */
	double *d;
	int *cnt;            /* P_TAB */
	int req, set;
	char where[128];     /* where it was set: "file:line", "--set KEY" */
} vh_param;

typedef struct vh_tab {
	vh_param p[200];
	int n;
} vh_tab;

static void
padd(vh_tab *t, const char *pre, const char *key, int type, int n,
    double *d, int *cnt, int req)
{
	vh_param *p = &t->p[t->n++];

	snprintf(p->key, sizeof p->key, "%s%s%s", pre, *pre ? "." : "", key);
	p->type = type;
	p->n = n;
	p->d = d;
	p->cnt = cnt;
	p->req = req;
	p->set = 0;
}

static void
axle_params(vh_tab *t, const char *pre, vh_axle *a)
{
	static const char *const pts[] = { "location", "spindle", "upright",
		"uca.front", "uca.back", "uca.upright", "uca.cm", "lca.front",
		"lca.back", "lca.upright", "lca.cm", "spring.chassis", "spring.arm",
		"shock.chassis", "shock.arm", "tierod.chassis", "tierod.upright" };
	double *pp[17];
	int k;

	pp[0] = a->loc; pp[1] = a->spindle; pp[2] = a->upright;
	pp[3] = a->uca_f; pp[4] = a->uca_b; pp[5] = a->uca_u; pp[6] = a->uca_cm;
	pp[7] = a->lca_f; pp[8] = a->lca_b; pp[9] = a->lca_u; pp[10] = a->lca_cm;
	pp[11] = a->spring_c; pp[12] = a->spring_a; pp[13] = a->shock_c;
	pp[14] = a->shock_a; pp[15] = a->tierod_c; pp[16] = a->tierod_u;
	for (k = 0; k < 17; k++)
		padd(t, pre, pts[k], P_VEC, 3, pp[k], NULL, 1);
	padd(t, pre, "spindle.mass", P_NUM, 1, &a->m_spindle, NULL, 1);
	padd(t, pre, "spindle.inertia", P_VEC, 3, a->J_spindle, NULL, 1);
	padd(t, pre, "upright.mass", P_NUM, 1, &a->m_upright, NULL, 1);
	padd(t, pre, "upright.inertia", P_VEC, 3, a->J_upright, NULL, 1);
	padd(t, pre, "uca.mass", P_NUM, 1, &a->m_uca, NULL, 1);
	padd(t, pre, "uca.inertia", P_VEC, 3, a->J_uca, NULL, 1);
	padd(t, pre, "lca.mass", P_NUM, 1, &a->m_lca, NULL, 1);
	padd(t, pre, "lca.inertia", P_VEC, 3, a->J_lca, NULL, 1);
	padd(t, pre, "wheel.mass", P_NUM, 1, &a->m_wheel, NULL, 1);
	padd(t, pre, "wheel.inertia", P_VEC, 3, a->J_wheel, NULL, 1);
	padd(t, pre, "spring.free_length", P_NUM, 1, &a->spring_l0, NULL, 1);
	padd(t, pre, "spring.deflection", P_TAB, VH_MAXTAB, a->spring_x,
	    &a->spring_n, 1);
	padd(t, pre, "spring.force", P_TAB, VH_MAXTAB, a->spring_f,
	    &a->spring_fn, 1);
	padd(t, pre, "spring.scale", P_NUM, 1, &a->spring_scale, NULL, 0);
	padd(t, pre, "spring.min_length", P_NUM, 1, &a->spring_min, NULL, 1);
	padd(t, pre, "spring.max_length", P_NUM, 1, &a->spring_max, NULL, 1);
	padd(t, pre, "spring.stop_stiffness", P_NUM, 1, &a->stop_k, NULL, 1);
	padd(t, pre, "shock.compression", P_NUM, 1, &a->shock_comp, NULL, 0);
	padd(t, pre, "shock.rebound", P_NUM, 1, &a->shock_reb, NULL, 0);
	padd(t, pre, "shock.map.length", P_TAB, VH_MAXTAB, a->map_l, &a->nml,
	    0);
	padd(t, pre, "shock.map.velocity", P_TAB, VH_MAXTAB, a->map_v,
	    &a->nmv, 0);
	padd(t, pre, "shock.map.force", P_TAB, VH_MAXMAP, a->map_f, &a->nmf,
	    0);
	padd(t, pre, "shock.round", P_NUM, 1, &a->shock_round, NULL, 0);
	padd(t, pre, "shock.scale", P_NUM, 1, &a->shock_scale, NULL, 0);
	padd(t, pre, "bushing.k", P_NUM, 1, &a->bk, NULL, 1);
	padd(t, pre, "bushing.c", P_NUM, 1, &a->bc, NULL, 1);
	padd(t, pre, "bushing.kr", P_NUM, 1, &a->bkr, NULL, 1);
	padd(t, pre, "bushing.cr", P_NUM, 1, &a->bcr, NULL, 1);
	padd(t, pre, "belt.mass", P_NUM, 1, &a->m_belt, NULL, 1);
	padd(t, pre, "belt.inertia", P_VEC, 3, a->J_belt, NULL, 1);
	padd(t, pre, "belt.k", P_VEC, 3, a->belt_k, NULL, 1);
	padd(t, pre, "belt.c", P_VEC, 3, a->belt_c, NULL, 1);
	padd(t, pre, "belt.kr", P_VEC, 3, a->belt_kr, NULL, 1);
	padd(t, pre, "belt.cr", P_VEC, 3, a->belt_cr, NULL, 1);
}

static void
all_params(vh_tab *t, mbd_vehicle *v)
{
	t->n = 0;
	padd(t, "chassis", "mass", P_NUM, 1, &v->m_chassis, NULL, 1);
	padd(t, "chassis", "inertia", P_VEC, 6, v->J_chassis, NULL, 1);
	padd(t, "chassis", "cg", P_VEC, 3, v->cg, NULL, 1);
	padd(t, "steering", "rack.mass", P_NUM, 1, &v->m_rack, NULL, 1);
	padd(t, "steering", "rack.inertia", P_VEC, 3, v->J_rack, NULL, 1);
	padd(t, "steering", "servo_k", P_NUM, 1, &v->drv.servo_k, NULL, 1);
	padd(t, "steering", "servo_c", P_NUM, 1, &v->drv.servo_c, NULL, 1);
	padd(t, "steering", "travel", P_NUM, 1, &v->drv.travel, NULL, 1);
	padd(t, "driver", "kp", P_NUM, 1, &v->drv.kp, NULL, 1);
	padd(t, "driver", "ki", P_NUM, 1, &v->drv.ki, NULL, 1);
	padd(t, "driver", "max_torque", P_NUM, 1, &v->drv.tmax, NULL, 1);
	padd(t, "driver", "ky", P_NUM, 1, &v->drv.ky, NULL, 1);
	padd(t, "driver", "kpsi", P_NUM, 1, &v->drv.kpsi, NULL, 1);
	padd(t, "run", "settle", P_NUM, 1, &v->settle, NULL, 0);
	padd(t, "run", "settle_rtol", P_NUM, 1, &v->settle_rtol, NULL, 0);
	padd(t, "run", "settle_atol", P_NUM, 1, &v->settle_atol, NULL, 0);
	padd(t, "solver", "rtol", P_NUM, 1, &v->rtol, NULL, 0);
	padd(t, "solver", "atol", P_NUM, 1, &v->atol, NULL, 0);
	padd(t, "solver", "dt_out", P_NUM, 1, &v->dt_out, NULL, 0);
	padd(t, "solver", "h_max", P_NUM, 1, &v->h_max, NULL, 0);
	padd(t, "solver", "velocity_atol_scale", P_NUM, 1, &v->vatol_scale, NULL,
	    0);
	axle_params(t, "front", &v->ax[0]);
	axle_params(t, "rear", &v->ax[1]);
}

static int
parse_nums(const char *val, double *out, int max, int *got)
{
	const char *p = val;
	char *end;
	int n = 0;

	for (;;) {
		while (*p == ' ' || *p == '\t' || *p == ',')
			p++;
		if (!*p)
			break;
		if (n == max)
			return -2;
		out[n] = strtod(p, &end);
		if (end == p || !isfinite(out[n]))
			return -1;
		if (*end && *end != ' ' && *end != '\t' && *end != ',')
			return -1;
		n++;
		p = end;
	}
	*got = n;
	return 0;
}

/* Sets key = val; where names the place for messages ("file:line"). */
static int
set_param(mbd_vehicle *v, vh_tab *t, const char *key, const char *val,
    const char *where, rq_err *e)
{
	int k, got = 0, n = 0;
	double buf[VH_MAXMAP];

	if (!strncmp(key, "front.tire.", 11) || !strncmp(key, "rear.tire.", 10)) {
		int ax = key[0] == 'r';
		const char *sub = key + (ax ? 10 : 11);
		rq_err te;
		if (tire_param_set(&v->ax[ax].tire, sub, val, &te) != RQ_OK)
			return rq_err_set(e, RQ_EDATA, "%s: key '%s': %s", where,
			    key, te.msg);
		return RQ_OK;
	}
	if (!strncmp(key, "tire.", 5)) {
		rq_err te;
		for (k = 0; k < 2; k++)
			if (tire_param_set(&v->ax[k].tire, key + 5, val, &te) != RQ_OK)
				return rq_err_set(e, RQ_EDATA, "%s: key '%s': %s", where,
				    key, te.msg);
		return RQ_OK;
	}
	if (!strcmp(key, "run.equilibrium")) {
		if (!strcmp(val, "statics"))
			v->equil = VH_STATICS;
		else if (!strcmp(val, "settle"))
			v->equil = VH_SETTLE;
		else
			return rq_err_set(e, RQ_EDATA, "%s: key '%s': statics or "
			    "settle expected, got '%s'", where, key, val);
		return RQ_OK;
	}
	for (k = 0; k < t->n; k++)
		if (strcmp(t->p[k].key, key) == 0)
			break;
	if (k == t->n)
		return rq_err_set(e, RQ_EDATA, "%s: unknown key '%s' (see "
		    "mbd-vehicle(5))", where, key);
	if ((got = parse_nums(val, buf, t->p[k].type == P_TAB ? t->p[k].n : 6,
	    &n)) == -2 && t->p[k].type == P_TAB)
		return rq_err_set(e, RQ_EDATA, "%s: key '%s': more than %d "
		    "numbers", where, key, t->p[k].n);
	if (got != 0)
		return rq_err_set(e, RQ_EDATA, "%s: key '%s': bad number list '%.60s"
		    "%s'", where, key, val, strlen(val) > 60 ? "..." : "");
	got = n;
	switch (t->p[k].type) {
	case P_NUM:
		if (got != 1)
			return rq_err_set(e, RQ_EDATA, "%s: key '%s': one number "
			    "expected, got %d", where, key, got);
		break;
	case P_VEC:
		if (got != 3 && !(t->p[k].n == 6 && got == 6))
			return rq_err_set(e, RQ_EDATA, "%s: key '%s': %s numbers "
			    "expected, got %d", where, key, t->p[k].n == 6 ?
			    "3 or 6" : "3", got);
		if (t->p[k].n == 6 && got == 3)
			buf[3] = buf[4] = buf[5] = 0;
		got = t->p[k].n;
		break;
	default:
		if (got < 2)
			return rq_err_set(e, RQ_EDATA, "%s: key '%s': a table of at "
			    "least 2 numbers expected", where, key);
		*t->p[k].cnt = got;
	}
	memcpy(t->p[k].d, buf, (size_t)got * sizeof *buf);
	t->p[k].set = 1;
	snprintf(t->p[k].where, sizeof t->p[k].where, "%s", where);
	return RQ_OK;
}

static void
axle_defaults(vh_axle *a)
{
	a->spring_scale = 1;
	a->shock_scale = 1;
	a->shock_round = 0.05;
	tire_params_default(&a->tire);
}

/* key's entry (it is one of all_params'). */
static const vh_param *
tab_get(const vh_tab *t, const char *key)
{
	int k;

	for (k = 0; k < t->n; k++)
		if (strcmp(t->p[k].key, key) == 0)
			return &t->p[k];
	return NULL;
}

/* RQ_EDATA unless the shock of axle an (x) has its two rates or a whole
 * map (shock.map.length, .velocity, .force): at least 2 lengths, both
 * knot lists increasing, a tension per velocity and length. */
static int
check_shock(const vh_axle *x, const vh_tab *t, const char *an,
    const char *name, rq_err *e)
{
	static const char *const sub[] = { "compression", "rebound",
		"map.length", "map.velocity", "map.force" };
	const vh_param *p[5];
	char key[64];
	int k, i, hm;

	for (k = 0; k < 5; k++) {
		snprintf(key, sizeof key, "%s.shock.%s", an, sub[k]);
		p[k] = tab_get(t, key);
	}
	hm = p[2]->set || p[3]->set || p[4]->set;
	if (hm && (p[0]->set || p[1]->set))
		return rq_err_set(e, RQ_EDATA, "%s: key '%s': the shock has a "
		    "map (shock.map.*): give it or the rates shock.compression "
		    "and shock.rebound, not both", p[0]->set ? p[0]->where :
		    p[1]->where, p[0]->set ? p[0]->key : p[1]->key);
	if (!hm) {
		for (k = 0; k < 2; k++)
			if (!p[k]->set)
				return rq_err_set(e, RQ_EDATA, "%s: missing key '%s' "
				    "(or a map, %s.shock.map.*)", name, p[k]->key, an);
		return RQ_OK;
	}
	for (k = 2; k < 5; k++)
		if (!p[k]->set)
			return rq_err_set(e, RQ_EDATA, "%s: missing key '%s' (a "
			    "shock map needs shock.map.length, shock.map.velocity and "
			    "shock.map.force)", name, p[k]->key);
	for (k = 2; k < 4; k++) {
		const double *q = k == 2 ? x->map_l : x->map_v;
		int n = k == 2 ? x->nml : x->nmv;
		for (i = 1; i < n; i++)
			if (!(q[i] > q[i - 1]))
				return rq_err_set(e, RQ_EDATA, "%s: key '%s': not "
				    "increasing (%.10g then %.10g, numbers %d and %d)",
				    p[k]->where, p[k]->key, q[i - 1], q[i], i, i + 1);
	}
	if (x->nmf != x->nml * x->nmv)
		return rq_err_set(e, RQ_EDATA, "%s: key '%s': %d tensions, "
		    "expected %d velocities x %d lengths = %d", p[4]->where,
		    p[4]->key, x->nmf, x->nmv, x->nml, x->nmv * x->nml);
	return RQ_OK;
}

/* RQ_EDATA unless J (Ixx Iyy Izz [Ixy Ixz Iyz]) is the inertia of some
 * mass distribution (mbd_inertia_check). */
static int
check_inertia(const double *J, int n, const char *name, const char *key,
    rq_err *e)
{
	double M[9] = { J[0], 0, 0, 0, J[1], 0, 0, 0, J[2] }, ev[3];

	if (n == 6) {
		M[1] = M[3] = J[3];
		M[2] = M[6] = J[4];
		M[5] = M[7] = J[5];
	}
	if (mbd_inertia_check(M, ev) == 0)
		return RQ_OK;
	if (!(ev[0] > 0))
		return rq_err_set(e, RQ_EDATA, "%s: key '%s': the inertia "
		    "tensor must be positive definite", name, key);
	return rq_err_set(e, RQ_EDATA, "%s: key '%s': no mass distribution "
	    "has this inertia: its principal moments %.6g %.6g %.6g break the "
	    "triangle inequality (the largest must be at most the sum of the "
	    "other two)", name, key, ev[0], ev[1], ev[2]);
}

static int
check_vehicle(mbd_vehicle *v, vh_tab *t, const char *name, rq_err *e)
{
	int k, a, i;
	char key[64];

	for (k = 0; k < t->n; k++)
		if (t->p[k].req && !t->p[k].set)
			return rq_err_set(e, RQ_EDATA, "%s: missing key '%s'", name,
			    t->p[k].key);
	if (!(v->m_chassis > 0) || !(v->m_rack > 0))
		return rq_err_set(e, RQ_EDATA, "%s: key '%s': a mass must be "
		    "positive, got %g", name, v->m_chassis > 0 ?
		    "steering.rack.mass" : "chassis.mass", v->m_chassis > 0 ?
		    v->m_rack : v->m_chassis);
	if ((k = check_inertia(v->J_chassis, 6, name,
	    "chassis.inertia", e)) != RQ_OK ||
	    (k = check_inertia(v->J_rack, 3, name, "steering.rack.inertia",
	    e)) != RQ_OK)
		return k;
	for (a = 0; a < 2; a++) {
		vh_axle *x = &v->ax[a];
		const char *an = a ? "rear" : "front";
		if (x->spring_n != x->spring_fn)
			return rq_err_set(e, RQ_EDATA, "%s: key '%s.spring.force': %d "
			    "values for %d deflections", name, an, x->spring_fn,
			    x->spring_n);
		for (i = 1; i < x->spring_n; i++)
			if (!(x->spring_x[i] > x->spring_x[i - 1]))
				return rq_err_set(e, RQ_EDATA, "%s: key "
				    "'%s.spring.deflection': not increasing", name, an);
		if (!(x->m_spindle > 0) || !(x->m_upright > 0) || !(x->m_uca > 0) ||
		    !(x->m_lca > 0) || !(x->m_wheel >= 0) || !(x->m_belt > 0))
			return rq_err_set(e, RQ_EDATA, "%s: %s: masses must be "
			    "positive", name, an);
		if ((k = check_shock(x, t, an, name, e)) != RQ_OK)
			return k;
		if (!(x->spring_l0 > 0) || !(x->spring_min < x->spring_max) ||
		    !(x->stop_k >= 0) || !(x->spring_scale > 0) ||
		    !(x->shock_scale >= 0) || !(x->shock_comp >= 0) ||
		    !(x->shock_reb >= 0) || !(x->shock_round >= 0 &&
		    x->shock_round < 1))
			return rq_err_set(e, RQ_EDATA, "%s: %s: spring or shock "
			    "parameters out of range (free_length > 0, min_length < "
			    "max_length, scales > 0, 0 <= shock.round < 1)", name, an);
		{
			const char *part[] = { "spindle", "upright", "uca", "lca",
				"wheel", "belt" };
			const double *J[] = { x->J_spindle, x->J_upright, x->J_uca,
				x->J_lca, x->J_wheel, x->J_belt };
			for (i = 0; i < 6; i++) {
				/* the wheel is one body with the spindle: it may add
				 * no inertia of its own */
				if (i == 4 && J[i][0] == 0 && J[i][1] == 0 &&
				    J[i][2] == 0)
					continue;
				snprintf(key, sizeof key, "%s.%s.inertia", an, part[i]);
				if ((k = check_inertia(J[i], 3, name, key, e)) != RQ_OK)
					return k;
			}
		}
		if (!(x->bk > 0) || !(x->bc >= 0) || !(x->bkr >= 0) ||
		    !(x->bcr >= 0))
			return rq_err_set(e, RQ_EDATA, "%s: %s: bushing parameters "
			    "out of range", name, an);
		if (tire_params_check(&x->tire, e) != RQ_OK) {
			rq_err te = *e;
			return rq_err_set(e, RQ_EDATA, "%s: %s.tire: %s", name, an,
			    te.msg);
		}
	}
	if (!(v->settle >= 0) || !(v->rtol > 0) || !(v->atol > 0) ||
	    !(v->settle_rtol > 0) || !(v->settle_atol > 0) ||
	    !(v->dt_out > 0) || !(v->h_max >= 0) || !(v->vatol_scale > 0))
		return rq_err_set(e, RQ_EDATA, "%s: run.settle >= 0, solver.rtol, "
		    "atol, velocity_atol_scale, dt_out > 0 expected", name);
	return RQ_OK;
}

int
mbd_vehicle_parse(mbd_vehicle **out, const char *text, size_t len,
    const char *name, const char *const *sets, int nset, rq_err *e)
{
	mbd_vehicle *v;
	vh_tab *t;
	char sec[32] = "", *line, where[4400], key[4200];
	size_t pos = 0;
	int lineno = 0, rc = RQ_OK, k;

	*out = NULL;
	v = calloc(1, sizeof *v);
	t = calloc(1, sizeof *t);
	line = malloc(len + 1);    /* any line fits: a map's are long */
	if (!v || !t || !line || !(v->name = malloc(strlen(name) + 1))) {
		free(line);
		free(t);
		mbd_vehicle_free(v);
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	}
	strcpy(v->name, name);
	v->crc = crc32(crc32(0L, Z_NULL, 0), (const Bytef *)text, (uInt)len);
	axle_defaults(&v->ax[0]);
	axle_defaults(&v->ax[1]);
	v->settle = 1.5;
	v->settle_rtol = 1e-3;
	v->settle_atol = 1e-5;
	v->rtol = 1e-4;
	v->atol = 1e-6;
	v->vatol_scale = 100;
	v->dt_out = 1e-3;
	v->max_order = 5;
	all_params(t, v);
	while (pos < len && rc == RQ_OK) {
		size_t n = 0;
		char *p, *q, *eq;
		lineno++;
		while (pos < len && text[pos] != '\n') {
			line[n++] = text[pos];
			pos++;
		}
		pos++;
		line[n] = '\0';
		snprintf(where, sizeof where, "%s:%d", name, lineno);
		/* comments: a line from # or ;, the rest of a line from " #" */
		for (p = line; *p == ' ' || *p == '\t' || *p == '\r'; p++)
			;
		if (*p == '#' || *p == ';' || !*p)
			continue;
		for (q = p; *q; q++)
			if (*q == '#' && (q[-1] == ' ' || q[-1] == '\t')) {
				*q = '\0';
				break;
			}
		for (q = p + strlen(p); q > p && (q[-1] == ' ' || q[-1] == '\t' ||
		    q[-1] == '\r'); q--)
			*--q = '\0', q++;
		if (*p == '[') {
			char *c = strchr(p, ']');
			if (!c || c[1] || c - p - 1 <= 0 || c - p - 1 >= (long)sizeof sec) {
				rc = rq_err_set(e, RQ_EDATA, "%s: malformed section "
				    "header", where);
				break;
			}
			memcpy(sec, p + 1, (size_t)(c - p - 1));
			sec[c - p - 1] = '\0';
			if (strcmp(sec, "chassis") && strcmp(sec, "steering") &&
			    strcmp(sec, "driver") && strcmp(sec, "run") &&
			    strcmp(sec, "solver") && strcmp(sec, "front") &&
			    strcmp(sec, "rear") && strcmp(sec, "tire") &&
			    strcmp(sec, "vehicle")) {
				rc = rq_err_set(e, RQ_EDATA, "%s: unknown section [%s]",
				    where, sec);
				break;
			}
			continue;
		}
		if (!(eq = strchr(p, '='))) {
			rc = rq_err_set(e, RQ_EDATA, "%s: 'key = value' expected",
			    where);
			break;
		}
		*eq = '\0';
		for (q = eq; q > p && (q[-1] == ' ' || q[-1] == '\t'); q--)
			q[-1] = '\0';
		for (q = eq + 1; *q == ' ' || *q == '\t'; q++)
			;
		if (!*sec) {
			rc = rq_err_set(e, RQ_EDATA, "%s: key '%s' before any section",
			    where, p);
			break;
		}
		if (!strcmp(sec, "vehicle"))
			continue;    /* free text: name, source */
		snprintf(key, sizeof key, "%s.%s", sec, p);
		rc = set_param(v, t, key, q, where, e);
	}
	for (k = 0; k < nset && rc == RQ_OK; k++) {
		const char *eq = strchr(sets[k], '=');
		size_t kl;
		if (!eq || eq == sets[k] || (kl = (size_t)(eq - sets[k])) >=
		    sizeof key) {
			rc = rq_err_set(e, RQ_EDATA, "--set '%s': key=value expected",
			    sets[k]);
			break;
		}
		memcpy(key, sets[k], kl);
		key[kl] = '\0';
		snprintf(where, sizeof where, "--set %s", key);
		rc = set_param(v, t, key, eq + 1, where, e);
	}
	if (rc == RQ_OK)
		rc = check_vehicle(v, t, name, e);
	free(line);
	free(t);
	if (rc != RQ_OK) {
		mbd_vehicle_free(v);
		return rc;
	}
	*out = v;
	return RQ_OK;
}

int
mbd_vehicle_read(mbd_vehicle **out, const char *path,
    const char *const *sets, int nset, rq_err *e)
{
	FILE *fp = fopen(path, "rb");
	char *buf = NULL;
	size_t len = 0, cap = 0, n;
	int rc;

	*out = NULL;
	if (!fp)
		return rq_err_set(e, RQ_EIO, "%s: cannot open: %s", path,
		    strerror(errno));
	for (;;) {
		if (len + 65536 > cap) {
			char *nb = realloc(buf, cap = 2 * cap + 65536);
			if (!nb) {
				free(buf);
				fclose(fp);
				return rq_err_set(e, RQ_ENOMEM, "out of memory");
			}
			buf = nb;
		}
		n = fread(buf + len, 1, cap - len, fp);
		len += n;
		if (n == 0)
			break;
	}
	if (ferror(fp)) {
		free(buf);
		fclose(fp);
		return rq_err_set(e, RQ_EIO, "%s: read error", path);
	}
	fclose(fp);
	rc = mbd_vehicle_parse(out, buf, len, path, sets, nset, e);
	free(buf);
	return rc;
}

void
mbd_vehicle_free(mbd_vehicle *v)
{
	if (!v)
		return;
	free(v->name);
	free(v);
}

double
mbd_vehicle_settle(const mbd_vehicle *v)
{
	return v->equil == VH_SETTLE ? v->settle : 0;
}

const char *
mbd_vehicle_statics_failed(const mbd_vehicle *v)
{
	return v->statics_failed[0] ? v->statics_failed : NULL;
}

const char *
mbd_vehicle_equilibrium(const mbd_vehicle *v, int *iters, double *resid)
{
	*iters = v->statics_iters;
	*resid = v->statics_resid;
	return v->equil == VH_SETTLE ? "settle" : "statics";
}

void
mbd_vehicle_settle_tol(const mbd_vehicle *v, double *rtol, double *atol)
{
	*rtol = v->settle_rtol;
	*atol = v->settle_atol;
}

void
mbd_vehicle_solver(const mbd_vehicle *v, mbd_opts *o)
{
	o->rtol = v->rtol;
	o->atol = v->atol;
	o->vatol_scale = v->vatol_scale;
	o->dt_out = v->dt_out;
	o->h_max = v->h_max;
	o->max_order = v->max_order;
}

double
mbd_vehicle_mass(const mbd_vehicle *v)
{
	double m = v->m_chassis + v->m_rack;
	int a;

	for (a = 0; a < 2; a++) {
		const vh_axle *x = &v->ax[a];
		m += 2 * (x->m_spindle + x->m_upright + x->m_uca + x->m_lca +
		    x->m_wheel + x->m_belt);
	}
	return m;
}

/* ---- user elements --------------------------------------------------------- */

static const char *const tire_out_names[] = { "fx", "fy", "fz", "kappa",
	"alpha", "defl", "heff", "contact", "cpx", "cpy" };
#define VH_NTOUT 10

static int
tire_fn(void *ctx, double t, const mbd_ubody *b, const double *s, double *F,
    double *sdot, double *out)
{
	const vh_tirectx *c = ctx;
	tire_in in;
	tire_out o;
	int rc;

	(void)t;
	v3_copy(in.c, b[0].r);
	memcpy(in.A, b[0].A, sizeof in.A);
	v3_copy(in.v, b[0].v);
	v3_copy(in.w, b[0].w);
	rc = tire_eval(c->p, c->rd, &in, s, &o, sdot);
	v3_copy(F, o.F);
	v3_copy(F + 3, o.M);
	if (out) {
		out[0] = o.fx;
		out[1] = o.fy;
		out[2] = o.fz;
		out[3] = o.kappa;
		out[4] = o.alpha;
		out[5] = o.defl;
		out[6] = o.h_eff;
		out[7] = o.contact;
		out[8] = o.cp[0];
		out[9] = o.cp[1];
	}
	return rc;
}

/* Wheel travel: the wheel centre's height in the chassis frame above its
 * design height (bump positive). */
static int
corner_fn(void *ctx, double t, const mbd_ubody *b, const double *s,
    double *F, double *sdot, double *out)
{
	const vh_corner *c = ctx;
	double d[3], l[3];

	(void)t;
	(void)s;
	(void)F;
	(void)sdot;
	if (out) {
		v3_sub(d, b[1].r, b[0].r);
		m3t_mul_v(l, b[0].A, d);
		out[0] = l[2] - c->c0[2];
	}
	return 0;
}

/* bodies: chassis, 4 wheels, 4 uprights; s[0] the integral term of the
 * torque, ki times the speed error's integral (so that the settle's
 * faster loop hands over without a jump) */
static int
drive_fn(void *ctx, double t, const mbd_ubody *b, const double *s,
    double *F, double *sdot, double *out)
{
	const vh_driver *d = ctx;
	double vx, T, ax[3], kp = d->kp, ki = d->ki;
	int k, i;

	if (d->at_rest) {
		/* the statics: the vehicle at rest, not driven */
		sdot[0] = 0;
		if (out)
			out[0] = out[1] = 0;
		return 0;
	}
	if (t < d->t_fast) {
		kp = d->kp_s;
		ki = d->ki_s;
	}
	vx = b[0].A[0] * b[0].v[0] + b[0].A[3] * b[0].v[1] + b[0].A[6] * b[0].v[2];
	sdot[0] = ki * (d->speed - vx);
	T = kp * (d->speed - vx) + s[0];
	if (T > d->tmax)
		T = d->tmax;
	if (T < -d->tmax)
		T = -d->tmax;
	for (k = 0; k < 4; k++) {
		/* the wheel's spin axis (body y) */
		for (i = 0; i < 3; i++)
			ax[i] = b[1 + k].A[3 * i + 1];
		v3_axpy(F + 6 * (1 + k) + 3, 0.25 * T, ax);
		v3_axpy(F + 6 * (5 + k) + 3, -0.25 * T, ax);
	}
	if (out) {
		out[0] = T;
		out[1] = d->speed - vx;
	}
	return 0;
}

/* bodies: chassis, rack */
static int
steer_fn(void *ctx, double t, const mbd_ubody *b, const double *s,
    double *F, double *sdot, double *out)
{
	const vh_driver *d = ctx;
	double ay[3], rel[3], wxr[3], u, ud, cmd, psi, f, P[3];
	int i;

	(void)t;
	(void)s;
	(void)sdot;
	for (i = 0; i < 3; i++)
		ay[i] = b[0].A[3 * i + 1];
	v3_sub(rel, b[1].r, b[0].r);
	u = v3_dot(rel, ay) - d->rack0[1];
	v3_sub(P, b[1].v, b[0].v);
	v3_cross(wxr, b[0].w, ay);
	ud = v3_dot(P, ay) + v3_dot(rel, wxr);
	psi = atan2(b[0].A[3], b[0].A[0]);
	cmd = d->ky * (b[0].r[1] - d->lateral) + d->kpsi * psi;
	if (cmd > d->travel)
		cmd = d->travel;
	if (cmd < -d->travel)
		cmd = -d->travel;
	f = -d->servo_k * (u - cmd) - d->servo_c * ud;
	/* on the rack along the chassis y axis, the reaction on the chassis
	 * at the rack's centre */
	v3_axpy(F + 6, f, ay);
	v3_axpy(F, -f, ay);
	{
		double m[3], fv[3];
		v3_scale(fv, -f, ay);
		v3_cross(m, rel, fv);
		v3_add(F + 3, F + 3, m);
	}
	if (out) {
		out[0] = f;
		out[1] = u;
		out[2] = cmd;
	}
	return 0;
}

/* ---- the model text --------------------------------------------------------- */

static const char *const cname[4] = { "fl", "fr", "rl", "rr" };

typedef struct vh_w {
	FILE *fp;
	double C[3];   /* chassis frame origin in ground */
	double V;
} vh_w;

/* a point of axle a, side s (+1 left, -1 right), in the chassis frame */
static void
apt(const vh_axle *a, const double *p, int side, double *o)
{
	o[0] = a->loc[0] + p[0];
	o[1] = a->loc[1] + side * p[1];
	o[2] = a->loc[2] + p[2];
}

/* A body with its CoM at chassis-frame point cm, its axes turned by R
 * from the chassis axes (NULL: not turned), spinning at wy about its own
 * y axis. */
static void
w_body(vh_w *w, const char *name, double m, const double *J, int nJ,
    const double *cm, const double *R, double wy)
{
	fprintf(w->fp, "[body %s]\nmass = %.17g\ninertia = %.17g %.17g %.17g",
	    name, m, J[0], J[1], J[2]);
	if (nJ == 6)
		fprintf(w->fp, " %.17g %.17g %.17g", J[3], J[4], J[5]);
	fprintf(w->fp, "\nposition = %.17g %.17g %.17g\nvelocity = %.17g 0 0\n",
	    w->C[0] + cm[0], w->C[1] + cm[1], w->C[2] + cm[2], w->V);
	if (R) {
		double q[4];
		mbd_A_to_quat(q, R);
		fprintf(w->fp, "orientation = quat %.17g %.17g %.17g %.17g\n", q[0],
		    q[1], q[2], q[3]);
	}
	if (wy != 0)
		fprintf(w->fp, "angular_velocity = %.17g %.17g %.17g\n",
		    R ? wy * R[1] : 0, R ? wy * R[4] : wy, R ? wy * R[7] : 0);
}

/* marker at chassis-frame point P on a body whose CoM is at cm */
static void
w_marker(vh_w *w, const char *name, const double *P, const double *cm,
    const char *orient)
{
	fprintf(w->fp, "marker.%s = %.17g %.17g %.17g%s%s\n", name, P[0] - cm[0],
	    P[1] - cm[1], P[2] - cm[2], orient ? " " : "", orient ? orient : "");
}

/* "zx" orientation with x along the unit pivot axis from b to f */
static void
pivot_orient(char *buf, size_t n, const double *f, const double *b)
{
	double a[3], z[3] = { 0, 0, 1 }, l;

	v3_sub(a, f, b);
	l = v3_norm(a);
	v3_scale(a, 1 / l, a);
	v3_axpy(z, -a[2], a);
	l = v3_norm(z);
	v3_scale(z, 1 / l, z);
	snprintf(buf, n, "zx %.17g %.17g %.17g %.17g %.17g %.17g", z[0], z[1],
	    z[2], a[0], a[1], a[2]);
}

/* The spring's tension at deflection x = l - l0: the table (linear
 * inside, its end slopes outside) times the scale, plus the linear stops
 * beyond the min/max length. */
static double
spring_tension(const vh_axle *a, double x)
{
	double f, lo = a->spring_min - a->spring_l0,
	    hi = a->spring_max - a->spring_l0;
	int m = a->spring_n, k;

	if (x <= a->spring_x[0])
		k = 0;
	else if (x >= a->spring_x[m - 1])
		k = m - 2;
	else
		for (k = 0; k < m - 2 && x > a->spring_x[k + 1]; k++)
			;
	f = a->spring_f[k] + (a->spring_f[k + 1] - a->spring_f[k]) *
	    (x - a->spring_x[k]) / (a->spring_x[k + 1] - a->spring_x[k]);
	f *= a->spring_scale;
	if (x < lo)
		f -= a->stop_k * (lo - x);
	if (x > hi)
		f += a->stop_k * (x - hi);
	return f;
}

/* The spring's force-deflection curve (tension against l - l0) through
 * the table's points and the stops' corners (spring_tension there),
 * interpolated by monotone cubics (pchip, C1): the table samples a smooth
 * curve, and its linear interpolant put a kink in the spring force every
 * 2 cm of travel and at each stop, which a rough road crosses all the
 * time (each kink an error-test failure; BENCHMARKS.md).  The static-pose
 * estimate uses the linear interpolant; the statics solve the curve. */
static void
w_spring_curve(vh_w *w, const char *name, const vh_axle *a)
{
	double x[VH_MAXTAB + 4], lo = a->spring_min - a->spring_l0,
	    hi = a->spring_max - a->spring_l0;
	int n = 0, i, j;

	x[n++] = a->spring_x[0] - 1;
	for (i = 0; i < a->spring_n; i++)
		x[n++] = a->spring_x[i];
	x[n++] = lo;
	x[n++] = hi;
	x[n++] = a->spring_x[a->spring_n - 1] + 1;
	/* sort, unique */
	for (i = 1; i < n; i++)
		for (j = i; j > 0 && x[j] < x[j - 1]; j--) {
			double tt = x[j];
			x[j] = x[j - 1];
			x[j - 1] = tt;
		}
	for (i = j = 0; i < n; i++)
		if (j == 0 || x[i] > x[j - 1])
			x[j++] = x[i];
	n = j;
	fprintf(w->fp, "[curve %s]\ninterp = pchip\nx =", name);
	for (i = 0; i < n; i++)
		fprintf(w->fp, " %.17g", x[i]);
	fprintf(w->fp, "\ny =");
	for (i = 0; i < n; i++)
		fprintf(w->fp, " %.17g", spring_tension(a, x[i]));
	fprintf(w->fp, "\n");
}

/* The shock's tension at the rate v of its length: (cr + cc)/2 v +
 * (cr - cc)/2 v tanh(v / vr), the rebound rate cr for v > 0, the
 * compression rate cc for v < 0, the corner between them rounded over
 * |v| ~ vr (the largest change 0.14 (cr - cc) vr, at |v| = 0.64 vr; 7e-4
 * of (cr - cc)/2 v at 4 vr), tabulated at 2 VH_SHOCK_NK + 1 points over
 * +-VH_SHOCK_SPAN vr and at +-1 m/s for a monotone cubic. */
#define VH_SHOCK_NK 10
#define VH_SHOCK_SPAN 4.0
static double
shock_force(double cc, double cr, double vr, double v)
{
	return 0.5 * (cr + cc) * v + 0.5 * (cr - cc) * v * tanh(v / vr);
}

/* ---- the static pose estimate ---------------------------------------------
 *
 * The design pose (the hardpoints) is far from the static pose (for the
 * HMMWV the wheels hang 0.10 m lower at rest), and a settle from it is a
 * drop test that lifts wheels off the ground.  So each corner starts
 * turned into an estimate of its static pose: the lower arm about its
 * pivot axis by the angle theta at which the spring balances the corner's
 * load by virtual work with the chassis held,
 *     T(l) dl/dtheta = (F_n - m_us g) dz_w/dtheta,
 * T the spring tension (its curve with the stops), l its length, z_w the
 * wheel centre's height, F_n the corner's share of the weight (by the
 * CoM's x between the axles), m_us the unsprung mass (upright, spindle,
 * wheel, belt and half the arms); the shocks carry nothing at rest and the
 * bushings are free about the pivots.  The linkage closes exactly: the
 * upper arm turns about its pivot axis to keep the ball joints' distance,
 * the upright follows the ball joints and turns about their line to keep
 * the tie rod's length (Newton in one angle each); wheel and belt move
 * with the upright.  The settle then finds the exact equilibrium from
 * close by. */

typedef struct vh_pose {
	double Rl[9], Ru[9], Rp[9];   /* LCA, UCA, upright (wheel, belt) */
	double bl[3], bu[3];          /* the arms' rear pivots (fixed) */
	double L0[3], L1[3];          /* upright: X -> L1 + Rp (X - L0) */
	double zw;                    /* the wheel centre's height (chassis) */
	double len;                   /* the spring's length */
} vh_pose;

#define VH_POSE_ITER 60
#define VH_POSE_TOL 1e-13       /* closure residual, m^2 */
#define VH_POSE_MAXTH 0.6       /* lower-arm angle searched, rad */
#define VH_POSE_DTH 0.005       /* its scan step, rad */

/* R = rotation by th about the unit axis u (Rodrigues) */
static void
rot_axis(double *R, const double *u, double th)
{
	double c = cos(th), sn = sin(th), t = 1 - c;

	R[0] = c + t * u[0] * u[0];
	R[1] = t * u[0] * u[1] - sn * u[2];
	R[2] = t * u[0] * u[2] + sn * u[1];
	R[3] = t * u[1] * u[0] + sn * u[2];
	R[4] = c + t * u[1] * u[1];
	R[5] = t * u[1] * u[2] - sn * u[0];
	R[6] = t * u[2] * u[0] - sn * u[1];
	R[7] = t * u[2] * u[1] + sn * u[0];
	R[8] = c + t * u[2] * u[2];
}

/* o = c + R (X - c) */
static void
xf_about(double *o, const double *R, const double *c, const double *X)
{
	double d[3];

	v3_sub(d, X, c);
	m3_mul_v(o, R, d);
	v3_add(o, o, c);
}

static void
unit_from(double *u, const double *a, const double *b)
{
	v3_sub(u, a, b);
	v3_scale(u, 1 / v3_norm(u), u);
}

/* The angle *th about the unit axis u through c at which the point X0
 * (at angle 0) is at squared distance len2 from Y: Newton from *th.  0,
 * or -1 without convergence. */
static int
close_angle(const double *u, const double *c, const double *X0,
    const double *Y, double len2, double *th)
{
	double R[9], X[3], e[3], t[3], d[3], g, dg;
	int it;

	for (it = 0; it < VH_POSE_ITER; it++) {
		rot_axis(R, u, *th);
		xf_about(X, R, c, X0);
		v3_sub(e, X, Y);
		g = v3_dot(e, e) - len2;
		if (fabs(g) < VH_POSE_TOL)
			return 0;
		v3_sub(t, X, c);
		v3_cross(d, u, t);
		dg = 2 * v3_dot(e, d);
		if (!(fabs(dg) > 0))
			return -1;
		*th -= g / dg;
	}
	return -1;
}

/* The corner's pose with the lower arm turned by th.  0, or -1 when the
 * linkage does not close. */
static int
corner_pose(const vh_axle *a, int side, double th, vh_pose *p)
{
	double lf[3], lb[3], uf[3], ub[3], L[3], U[3], T[3], Tc[3], W[3];
	double Sa[3], Sc[3], al[3], au[3], L1[3], U1[3], d0[3], d1[3], ax[3];
	double R1[9], R2[9], T0[3], phi = th, psi = 0, sn, cs;

	apt(a, a->lca_f, side, lf);
	apt(a, a->lca_b, side, lb);
	apt(a, a->uca_f, side, uf);
	apt(a, a->uca_b, side, ub);
	apt(a, a->lca_u, side, L);
	apt(a, a->uca_u, side, U);
	apt(a, a->tierod_u, side, T);
	apt(a, a->tierod_c, side, Tc);
	apt(a, a->spindle, side, W);
	apt(a, a->spring_a, side, Sa);
	apt(a, a->spring_c, side, Sc);
	unit_from(al, lf, lb);
	unit_from(au, uf, ub);
	rot_axis(p->Rl, al, th);
	xf_about(L1, p->Rl, lb, L);
	/* the upper arm about its axis: |U1 - L1| = |U - L| */
	v3_sub(d0, U, L);
	if (close_angle(au, ub, U, L1, v3_dot(d0, d0), &phi) != 0)
		return -1;
	rot_axis(p->Ru, au, phi);
	xf_about(U1, p->Ru, ub, U);
	/* the upright: the ball-joint line d0 -> d1 (R1), then about d1 (R2)
	 * to keep the tie rod's length */
	unit_from(d0, U, L);
	unit_from(d1, U1, L1);
	v3_cross(ax, d0, d1);
	sn = v3_norm(ax);
	cs = v3_dot(d0, d1);
	if (sn > 0)
		v3_scale(ax, 1 / sn, ax);
	else
		v3_set(ax, 1, 0, 0);
	rot_axis(R1, ax, atan2(sn, cs));
	v3_sub(ax, T, L);
	m3_mul_v(T0, R1, ax);
	v3_add(T0, T0, L1);
	v3_sub(ax, T, Tc);
	if (close_angle(d1, L1, T0, Tc, v3_dot(ax, ax), &psi) != 0)
		return -1;
	rot_axis(R2, d1, psi);
	m3_mul(p->Rp, R2, R1);
	v3_copy(p->bl, lb);
	v3_copy(p->bu, ub);
	v3_copy(p->L0, L);
	v3_copy(p->L1, L1);
	{
		double t[3], W1[3], S1[3];
		v3_sub(t, W, L);
		m3_mul_v(W1, p->Rp, t);
		p->zw = L1[2] + W1[2];
		xf_about(S1, p->Rl, lb, Sa);
		v3_sub(t, S1, Sc);
		p->len = v3_norm(t);
	}
	return 0;
}

/* The virtual-work balance at th: T(l) l' - Fnet z_w' (central
 * differences); NAN when the linkage does not close there. */
static double
corner_balance(const vh_axle *a, int side, double th, double fnet)
{
	vh_pose p0, p1;
	double h = 1e-6;

	if (corner_pose(a, side, th - h, &p0) != 0 ||
	    corner_pose(a, side, th + h, &p1) != 0)
		return NAN;
	return spring_tension(a, 0.5 * (p0.len + p1.len) - a->spring_l0) *
	    (p1.len - p0.len) / (2 * h) - fnet * (p1.zw - p0.zw) / (2 * h);
}

/* The static pose estimate of corner c: the root of the balance nearest
 * the design pose (scan, then bisection); the design pose itself when
 * there is none within +-VH_POSE_MAXTH. */
static void
corner_static(const mbd_vehicle *v, int c, vh_pose *p)
{
	const vh_axle *a = &v->ax[c / 2];
	int side = (c % 2) ? -1 : 1, k, i;
	double xf = v->ax[0].loc[0] + v->ax[0].spindle[0];
	double xr = v->ax[1].loc[0] + v->ax[1].spindle[0];
	double M = mbd_vehicle_mass(v), mx = v->m_chassis * v->cg[0], fn, mus;
	double th = 0, g0, lo = 0, hi = 0, glo = 0;

	double rk[3];

	for (k = 0; k < 2; k++) {
		const vh_axle *x = &v->ax[k];
		mx += 2 * (x->m_spindle + x->m_upright + x->m_uca + x->m_lca +
		    x->m_wheel + x->m_belt) * (x->loc[0] + x->spindle[0]);
	}
	apt(&v->ax[0], v->ax[0].tierod_c, 1, rk);
	mx += v->m_rack * rk[0];
	/* the axle's share of the weight by the CoM's x, half per corner */
	fn = M * VH_G / 2 * (c < 2 ? (mx / M - xr) : (xf - mx / M)) / (xf - xr);
	mus = a->m_upright + a->m_spindle + a->m_wheel + a->m_belt +
	    0.5 * (a->m_uca + a->m_lca);
	fn -= mus * VH_G;
	g0 = corner_balance(a, side, 0, fn);
	if (isfinite(g0) && g0 != 0) {
		/* the nearest sign change, alternating directions */
		for (i = 1; i * VH_POSE_DTH <= VH_POSE_MAXTH && hi == lo; i++) {
			int sgn;
			for (sgn = -1; sgn <= 1 && hi == lo; sgn += 2) {
				double t0 = sgn * (i - 1) * VH_POSE_DTH;
				double t1 = sgn * i * VH_POSE_DTH;
				double g1 = corner_balance(a, side, t1, fn);
				double gp = i == 1 ? g0 : corner_balance(a, side, t0, fn);
				if (isfinite(g1) && isfinite(gp) && (g1 > 0) != (gp > 0)) {
					lo = t0;
					hi = t1;
					glo = gp;
				}
			}
		}
		if (hi != lo) {
			for (i = 0; i < 60; i++) {
				double m = 0.5 * (lo + hi), gm = corner_balance(a, side, m,
				    fn);
				if (!isfinite(gm))
					break;
				if ((gm > 0) == (glo > 0)) {
					lo = m;
					glo = gm;
				} else {
					hi = m;
				}
			}
			th = 0.5 * (lo + hi);
		}
	}
	if (corner_pose(a, side, th, p) != 0)
		corner_pose(a, side, 0, p);
}

/* X of the upright (or wheel, belt) moved by the pose */
static void
pose_upright(const vh_pose *p, const double *X, double *o)
{
	double t[3];

	v3_sub(t, X, p->L0);
	m3_mul_v(o, p->Rp, t);
	v3_add(o, o, p->L1);
}

static void
w_corner(vh_w *w, mbd_vehicle *v, int c, const double *cg, const vh_pose *ps)
{
	const vh_axle *a = &v->ax[c / 2];
	int side = (c % 2) ? -1 : 1;
	const char *n = cname[c], *an = c < 2 ? "front" : "rear";
	double P[3], ucm[3], lcm[3], upc[3], wc[3], Jw[3];
	/* the wheels start spinning at V over TMeasy's dynamic rolling
	 * radius under the static load estimate (rolling without slip) */
	double rd = a->tire.r0 - mbd_vehicle_mass(v) * VH_G / 4 / a->tire.cz / 3;
	char bn[64], o1[256], tmp[64];
	int k;
	static const char *const arm[2] = { "uca", "lca" };
	static const char *const end[2] = { "front", "rear" };

	apt(a, a->uca_cm, side, ucm);
	apt(a, a->lca_cm, side, lcm);
	apt(a, a->upright, side, upc);
	apt(a, a->spindle, side, wc);
	/* the chassis ends of the bushings, springs, shocks and rear tie
	 * rods are markers of the chassis (w_chassis) */
	(void)cg;
	/* UCA */
	snprintf(bn, sizeof bn, "%s_uca", n);
	xf_about(P, ps->Ru, ps->bu, ucm);
	w_body(w, bn, a->m_uca, a->J_uca, 3, P, ps->Ru, 0);
	for (k = 0; k < 2; k++) {
		double f[3], b[3];
		const double *ar = k ? a->lca_f : a->uca_f, *br = k ? a->lca_b :
		    a->uca_b;
		apt(a, ar, side, f);
		apt(a, br, side, b);
		pivot_orient(o1, sizeof o1, f, b);
		if (k == 1) {
			snprintf(bn, sizeof bn, "%s_lca", n);
			double Q[3];
			xf_about(Q, ps->Rl, ps->bl, lcm);
			w_body(w, bn, a->m_lca, a->J_lca, 3, Q, ps->Rl, 0);
		}
		w_marker(w, "front", f, k ? lcm : ucm, o1);
		w_marker(w, "rear", b, k ? lcm : ucm, o1);
		apt(a, k ? a->lca_u : a->uca_u, side, P);
		w_marker(w, "upright", P, k ? lcm : ucm, NULL);
		if (k == 1) {
			apt(a, a->spring_a, side, P);
			w_marker(w, "spring", P, lcm, NULL);
			apt(a, a->shock_a, side, P);
			w_marker(w, "shock", P, lcm, NULL);
		}
	}
	/* upright */
	snprintf(bn, sizeof bn, "%s_upright", n);
	pose_upright(ps, upc, P);
	w_body(w, bn, a->m_upright, a->J_upright, 3, P, ps->Rp, 0);
	apt(a, a->uca_u, side, P);
	w_marker(w, "uca", P, upc, NULL);
	apt(a, a->lca_u, side, P);
	w_marker(w, "lca", P, upc, NULL);
	w_marker(w, "spindle", wc, upc, "xdeg -90");
	apt(a, a->tierod_u, side, P);
	w_marker(w, "tierod", P, upc, NULL);
	/* wheel = spindle + wheel, on the revolute joint */
	snprintf(bn, sizeof bn, "%s_wheel", n);
	for (k = 0; k < 3; k++)
		Jw[k] = a->J_spindle[k] + a->J_wheel[k];
	pose_upright(ps, wc, P);
	w_body(w, bn, a->m_spindle + a->m_wheel, Jw, 3, P, ps->Rp, w->V / rd);
	w_marker(w, "spindle", wc, wc, "xdeg -90");
	w_marker(w, "centre", wc, wc, NULL);
	/* belt ring */
	snprintf(bn, sizeof bn, "%s_belt", n);
	pose_upright(ps, wc, P);
	w_body(w, bn, a->m_belt, a->J_belt, 3, P, ps->Rp, w->V / rd);
	w_marker(w, "centre", wc, wc, NULL);
	/* joints */
	fprintf(w->fp, "[joint %s_uca_ball]\ntype = spherical\ni = %s_upright.uca\n"
	    "j = %s_uca.upright\n", n, n, n);
	fprintf(w->fp, "[joint %s_lca_ball]\ntype = spherical\ni = %s_upright.lca\n"
	    "j = %s_lca.upright\n", n, n, n);
	fprintf(w->fp, "[joint %s_spindle]\ntype = revolute\ni = %s_upright.spindle\n"
	    "j = %s_wheel.spindle\n", n, n, n);
	if (c < 2)
		fprintf(w->fp, "[joint %s_tierod]\ntype = distance\ni = %s_upright.tierod\n"
		    "j = rack.%s\n", n, n, side > 0 ? "left" : "right");
	else
		fprintf(w->fp, "[joint %s_tierod]\ntype = distance\ni = %s_upright.tierod\n"
		    "j = chassis.%s_tierod\n", n, n, n);
	/* bushings: i on the chassis, j on the arm, reported in chassis axes */
	for (k = 0; k < 4; k++) {
		snprintf(tmp, sizeof tmp, "%s_%s_%s", n, arm[k / 2], end[k % 2]);
		fprintf(w->fp, "[force %s]\ntype = bushing\ni = chassis.%s\n"
		    "j = %s_%s.%s\nreport = chassis.%s_r\n"
		    "stiffness = %.17g %.17g %.17g 0 %.17g %.17g\n"
		    "damping = %.17g %.17g %.17g 0 %.17g %.17g\n", tmp, tmp, n,
		    arm[k / 2], end[k % 2], tmp, a->bk, a->bk, a->bk, a->bkr, a->bkr,
		    a->bc, a->bc, a->bc, a->bcr, a->bcr);
	}
	fprintf(w->fp, "[force %s_spring]\ntype = spring\ni = chassis.%s_spring\n"
	    "j = %s_lca.spring\nforce_deflection = curve %s_spring_k\n"
	    "length = %.17g\n", n, n, n, an, a->spring_l0);
	fprintf(w->fp, "[force %s_shock]\ntype = spring\ni = chassis.%s_shock\n"
	    "j = %s_lca.shock\nstiffness = 0\n", n, n, n);
	if (a->nml) {
		/* the tension map, its corners in the rate rounded over
		 * +-shock.round */
		int q;
		fprintf(w->fp, "map.length =");
		for (q = 0; q < a->nml; q++)
			fprintf(w->fp, " %.17g", a->map_l[q]);
		fprintf(w->fp, "\nmap.velocity =");
		for (q = 0; q < a->nmv; q++)
			fprintf(w->fp, " %.17g", a->map_v[q]);
		fprintf(w->fp, "\nmap.tension =");
		for (q = 0; q < a->nmf; q++)
			fprintf(w->fp, " %.17g", a->map_f[q] * a->shock_scale);
		fprintf(w->fp, "\nmap.round = %.17g\n", a->shock_round);
	} else {
		fprintf(w->fp, "force_velocity = curve %s_shock_c\n", an);
	}
	fprintf(w->fp, "[force %s_ring]\ntype = bushing\ni = %s_belt.centre\n"
	    "j = %s_wheel.centre\nstiffness = %.17g %.17g %.17g %.17g %.17g %.17g\n"
	    "damping = %.17g %.17g %.17g %.17g %.17g %.17g\n", n, n, n,
	    a->belt_k[0], a->belt_k[1], a->belt_k[2], a->belt_kr[0],
	    a->belt_kr[1], a->belt_kr[2], a->belt_c[0], a->belt_c[1],
	    a->belt_c[2], a->belt_cr[0], a->belt_cr[1], a->belt_cr[2]);
}

/* the chassis body with every marker of the corners and the rack mount */
static void
w_chassis(vh_w *w, mbd_vehicle *v, const double *cg)
{
	char o1[256], nm[64];
	double P[3], f[3], b[3];
	int c, k;
	static const char *const arm[2] = { "uca", "lca" };

	w_body(w, "chassis", v->m_chassis, v->J_chassis, 6, cg, NULL, 0);
	for (c = 0; c < 4; c++) {
		const vh_axle *a = &v->ax[c / 2];
		int side = (c % 2) ? -1 : 1;
		for (k = 0; k < 2; k++) {
			apt(a, k ? a->lca_f : a->uca_f, side, f);
			apt(a, k ? a->lca_b : a->uca_b, side, b);
			pivot_orient(o1, sizeof o1, f, b);
			snprintf(nm, sizeof nm, "%s_%s_front", cname[c], arm[k]);
			w_marker(w, nm, f, cg, o1);
			snprintf(nm, sizeof nm, "%s_%s_front_r", cname[c], arm[k]);
			w_marker(w, nm, f, cg, NULL);
			snprintf(nm, sizeof nm, "%s_%s_rear", cname[c], arm[k]);
			w_marker(w, nm, b, cg, o1);
			snprintf(nm, sizeof nm, "%s_%s_rear_r", cname[c], arm[k]);
			w_marker(w, nm, b, cg, NULL);
		}
		apt(a, a->spring_c, side, P);
		snprintf(nm, sizeof nm, "%s_spring", cname[c]);
		w_marker(w, nm, P, cg, NULL);
		apt(a, a->shock_c, side, P);
		snprintf(nm, sizeof nm, "%s_shock", cname[c]);
		w_marker(w, nm, P, cg, NULL);
		if (c >= 2) {
			apt(a, a->tierod_c, side, P);
			snprintf(nm, sizeof nm, "%s_tierod", cname[c]);
			w_marker(w, nm, P, cg, NULL);
		}
	}
}

struct membuf {
	char *p;
	size_t n;
};

static int
build_text(mbd_vehicle *v, const mbd_vehicle_run *r, double zroad,
    struct membuf *mb)
{
	vh_w w;
	double cg[3], rk[3], P[3], defl;
	const vh_axle *f = &v->ax[0];
	vh_pose ps[4];
	int a;

	w.fp = open_memstream(&mb->p, &mb->n);
	if (!w.fp)
		return -1;
	w.V = r->speed;
	/* chassis frame: the front axle at x = start - V settle, the design
	 * wheel centres at the loaded radius above the road */
	defl = mbd_vehicle_mass(v) * VH_G / 4 / f->tire.cz;
	w.C[0] = r->start - f->loc[0] - r->speed * mbd_vehicle_settle(v);
	w.C[1] = r->lateral;
	for (a = 0; a < 4; a++)
		corner_static(v, a, &ps[a]);
	/* the wheel centres (mean of the axles) at the loaded radius */
	w.C[2] = zroad + f->tire.r0 - defl - 0.5 * (ps[0].zw + ps[2].zw);
	v3_copy(cg, v->cg);
	fprintf(w.fp, "[model]\ntitle = vehicle %s\ngravity = 0 0 -%.17g\n",
	    v->name, VH_G);
	for (a = 0; a < 2; a++) {
		const vh_axle *x = &v->ax[a];
		char nm[32];
		snprintf(nm, sizeof nm, "%s_spring_k", a ? "rear" : "front");
		w_spring_curve(&w, nm, x);
		/* the shock: tension = rate * l' (compression rate for l' < 0),
		 * the corner at l' = 0 rounded over +-shock.round by monotone
		 * cubics (the lines stay lines beyond: pchip keeps collinear
		 * knots' slopes); a kink there cost an error-test failure at
		 * every reversal of the shock */
		if (x->nml) {
			/* the map instead (w_axle) */
		} else if (x->shock_round > 0) {
			double cc = x->shock_comp * x->shock_scale, cr = x->shock_reb *
			    x->shock_scale, vr = x->shock_round;
			int k;
			fprintf(w.fp, "[curve %s_shock_c]\ninterp = pchip\nx = -1",
			    a ? "rear" : "front");
			for (k = -VH_SHOCK_NK; k <= VH_SHOCK_NK; k++)
				fprintf(w.fp, " %.17g", VH_SHOCK_SPAN * vr * k / VH_SHOCK_NK);
			fprintf(w.fp, " 1\ny = %.17g", shock_force(cc, cr, vr, -1));
			for (k = -VH_SHOCK_NK; k <= VH_SHOCK_NK; k++)
				fprintf(w.fp, " %.17g", shock_force(cc, cr, vr,
				    VH_SHOCK_SPAN * vr * k / VH_SHOCK_NK));
			fprintf(w.fp, " %.17g\n", shock_force(cc, cr, vr, 1));
		} else {
			fprintf(w.fp, "[curve %s_shock_c]\nx = -1 0 1\n"
			    "y = %.17g 0 %.17g\n", a ? "rear" : "front",
			    -x->shock_comp * x->shock_scale,
			    x->shock_reb * x->shock_scale);
		}
	}
	w_chassis(&w, v, cg);
	/* the rack's inner tie-rod points: the front tierod.chassis points */
	apt(f, f->tierod_c, 1, P);
	rk[0] = P[0];
	rk[1] = 0;
	rk[2] = P[2];
	w_marker(&w, "rack_mount", rk, cg, "xdeg -90");
	for (a = 0; a < 3; a++)
		v->drv.rack0[a] = rk[a] - cg[a];
	w_body(&w, "rack", v->m_rack, v->J_rack, 3, rk, NULL, 0);
	w_marker(&w, "mount", rk, rk, "xdeg -90");
	w_marker(&w, "left", P, rk, NULL);
	P[1] = -P[1];
	w_marker(&w, "right", P, rk, NULL);
	fprintf(w.fp, "[joint rack_slide]\ntype = prismatic\ni = chassis.rack_mount\n"
	    "j = rack.mount\n");
	for (a = 0; a < 4; a++) {
		const vh_axle *x = &v->ax[a / 2];
		apt(x, x->spindle, a % 2 ? -1 : 1, v->corner[a].c0);
		v3_sub(v->corner[a].c0, v->corner[a].c0, cg);
		w_corner(&w, v, a, cg, &ps[a]);
	}
	if (fclose(w.fp) != 0)
		return -1;
	return 0;
}

static int
alias(mbd_system *s, const char *a, const char *t, rq_err *e)
{
	return mbd_system_alias(s, a, t, e);
}

/* The static equilibrium on the road (mbd_system_statics), the
 * vehicle at rest and not driven, from the estimated pose of
 * corner_static: the chassis free in height, pitch and roll, its
 * position along and across the road and its yaw held (their balance
 * rows left out: at rest only the tread forces of rolling would hold a
 * chassis on a sloped patch), and each wheel's spin free (the drive
 * torque is off).  The velocities stay those of the run. */
static int
vehicle_statics(mbd_vehicle *v, mbd_system *s, rq_err *e)
{
	int fr[7][2], c, rc;
	char nm[32];

	fr[0][0] = fr[1][0] = fr[2][0] = mbd_body_find(s, "chassis");
	fr[0][1] = 0;
	fr[1][1] = 1;
	fr[2][1] = 5;
	for (c = 0; c < 4; c++) {
		snprintf(nm, sizeof nm, "%s_wheel", cname[c]);
		fr[3 + c][0] = mbd_body_find(s, nm);
		fr[3 + c][1] = 4;   /* the spin axis, body y */
	}
	v->drv.at_rest = 1;
	rc = mbd_system_statics(s, (const int (*)[2])fr, 7, &v->statics_iters,
	    &v->statics_resid, e);
	v->drv.at_rest = 0;
	return rc;
}

int
mbd_vehicle_build(mbd_vehicle *v, const road *rd, const mbd_vehicle_run *r,
    mbd_system **out, rq_err *e)
{
	struct membuf mb = { NULL, 0 };
	mbd_system *s = NULL;
	double zr = 0, dx, dy, mu;
	int c, k, rc;
	char a1[64], a2[64];
	static const char *const cgc[] = { "x", "y", "z", "vx", "vy", "vz",
		"ax", "ay", "az" };
	static const char *const angc[] = { "roll", "pitch", "yaw" };
	static const char *const bc[] = { "fx", "fy", "fz" };
	static const char *const part[4] = { "lca_front", "lca_rear",
		"uca_front", "uca_rear" };

	*out = NULL;
	if (!(r->speed >= 0))
		return rq_err_set(e, RQ_EARG, "the speed must be >= 0");
	for (k = 0; k < 2; k++)
		if (r->contact >= 0)
			v->ax[k].tire.contact = r->contact;
	/* the road height where the front axle starts the settle; for the
	 * statics the lowest of the four wheels' (so that every tire
	 * starts on the road: a tire in the air has no stiffness for
	 * Newton to see, and a rough road lifts one by centimetres) */
	road_eval(rd, r->start - r->speed * mbd_vehicle_settle(v), r->lateral,
	    &zr, &dx,
	    &dy, &mu);
	if (v->equil != VH_SETTLE)
		for (c = 0; c < 4; c++) {
			const vh_axle *x = &v->ax[c / 2];
			double zc;
			road_eval(rd, r->start - v->ax[0].loc[0] - v->ax[0].spindle[0] +
			    x->loc[0] + x->spindle[0], r->lateral + (c % 2 ? -1 : 1) *
			    (x->loc[1] + x->spindle[1]), &zc, &dx, &dy, &mu);
			if (zc < zr)
				zr = zc;
		}
	if (build_text(v, r, zr, &mb) != 0) {
		free(mb.p);
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	}
	rc = mbd_model_parse(&s, mb.p, mb.n, v->name, NULL, e);
	free(mb.p);
	if (rc != RQ_OK)
		return rc;
	v->drv.speed = r->speed;
	v->drv.lateral = r->lateral;
	for (c = 0; c < 4; c++) {
		char nm[32], b0[32];
		const char *bodies[2];
		const char *tb[1] = { b0 }, *trav[1] = { "travel" };
		v->tctx[c].p = &v->ax[c / 2].tire;
		v->tctx[c].rd = rd;
		snprintf(nm, sizeof nm, "%s_tire", cname[c]);
		snprintf(b0, sizeof b0, "%s_belt", cname[c]);
		v->belt[c] = mbd_body_find(s, b0);
		{
			double s0[TIRE_NSTATE] = { 0 };
			if ((rc = mbd_system_add_user(s, nm, tb, 1,
			    tire_nstate(&v->ax[c / 2].tire), s0, VH_NTOUT,
			    tire_out_names, tire_fn, &v->tctx[c], e)) != RQ_OK)
				goto fail;
		}
		snprintf(nm, sizeof nm, "%s_corner", cname[c]);
		snprintf(b0, sizeof b0, "%s_wheel", cname[c]);
		bodies[0] = "chassis";
		bodies[1] = b0;
		if ((rc = mbd_system_add_probe(s, nm, bodies, 2, 1, trav,
		    corner_fn, &v->corner[c], e)) != RQ_OK)
			goto fail;
	}
	{
		const char *db[9] = { "chassis", "fl_wheel", "fr_wheel", "rl_wheel",
			"rr_wheel", "fl_upright", "fr_upright", "rl_upright",
			"rr_upright" };
		const char *dout[2] = { "torque", "speed_error" };
		const char *sb[2] = { "chassis", "rack" };
		const char *sout[3] = { "force", "travel", "command" };
		/* the integral term starts at the steady torque estimate, the
		 * rolling resistance rr W r_s of the four tires at the speed
		 * (smoothed through standstill as the tire's own; P control
		 * alone: none); during the first three quarters of the settle
		 * the loop is critically damped at VH_SETTLE_OMEGA (the
		 * vehicle's mass on the rolling radius, the wheels' spin
		 * inertia on it), so the slow PI mode of a gentle driver has
		 * died out when the output starts */
		const tire_params *tp = &v->ax[0].tire;
		double W = mbd_vehicle_mass(v) * VH_G, rs = tp->r0 - W / 4 / tp->cz;
		double z0 = v->drv.ki > 0 ? tp->rr * W * rs * tire_rr_factor(r->speed) :
		    0, Mr = W / VH_G * rs;
		for (k = 0; k < 2; k++)
			Mr += 2 * (v->ax[k].J_spindle[1] + v->ax[k].J_wheel[1]) / rs;
		v->drv.kp_s = 2 * VH_SETTLE_OMEGA * Mr;
		v->drv.ki_s = v->drv.ki > 0 ? VH_SETTLE_OMEGA * VH_SETTLE_OMEGA * Mr :
		    0;
		v->drv.t_fast = 0.75 * mbd_vehicle_settle(v);
		if ((rc = mbd_system_add_user(s, "driver", db, 9, 1, &z0, 2, dout,
		    drive_fn, &v->drv, e)) != RQ_OK)
			goto fail;
		if ((rc = mbd_system_add_user(s, "steer", sb, 2, 0, NULL, 3, sout,
		    steer_fn, &v->drv, e)) != RQ_OK)
			goto fail;
	}
	/* the channels of DESIGN.md */
	for (k = 0; k < 9; k++) {
		snprintf(a1, sizeof a1, "cg_%s", cgc[k]);
		snprintf(a2, sizeof a2, "chassis.%s", cgc[k]);
		if ((rc = alias(s, a1, a2, e)) != RQ_OK)
			goto fail;
	}
	for (k = 0; k < 3; k++) {
		snprintf(a2, sizeof a2, "chassis.%s", angc[k]);
		if ((rc = alias(s, angc[k], a2, e)) != RQ_OK)
			goto fail;
	}
	for (c = 0; c < 4; c++) {
		int p;
		for (p = 0; p < 4; p++)
			for (k = 0; k < 3; k++) {
				snprintf(a1, sizeof a1, "%s_%s_%s", cname[c], part[p], bc[k]);
				snprintf(a2, sizeof a2, "%s_%s.%s", cname[c], part[p], bc[k]);
				if ((rc = alias(s, a1, a2, e)) != RQ_OK)
					goto fail;
			}
		for (p = 0; p < 2; p++) {
			const char *el = p ? "shock" : "spring";
			snprintf(a1, sizeof a1, "%s_%s_f", cname[c], el);
			snprintf(a2, sizeof a2, "%s_%s.f", cname[c], el);
			if ((rc = alias(s, a1, a2, e)) != RQ_OK)
				goto fail;
			snprintf(a1, sizeof a1, "%s_%s_length", cname[c], el);
			snprintf(a2, sizeof a2, "%s_%s.length", cname[c], el);
			if ((rc = alias(s, a1, a2, e)) != RQ_OK)
				goto fail;
		}
		for (k = 0; k < VH_NTOUT; k++) {
			snprintf(a1, sizeof a1, "%s_tire_%s", cname[c], tire_out_names[k]);
			snprintf(a2, sizeof a2, "%s_tire.%s", cname[c], tire_out_names[k]);
			if ((rc = alias(s, a1, a2, e)) != RQ_OK)
				goto fail;
		}
		snprintf(a1, sizeof a1, "%s_wheel_travel", cname[c]);
		snprintf(a2, sizeof a2, "%s_corner.travel", cname[c]);
		if ((rc = alias(s, a1, a2, e)) != RQ_OK)
			goto fail;
	}
	if ((rc = alias(s, "drive_torque", "driver.torque", e)) != RQ_OK ||
	    (rc = alias(s, "rack_force", "steer.force", e)) != RQ_OK ||
	    (rc = alias(s, "rack_travel", "steer.travel", e)) != RQ_OK)
		goto fail;
	v->statics_iters = 0;
	v->statics_resid = 0;
	if (v->equil == VH_STATICS && (rc = vehicle_statics(v, s, e)) != RQ_OK) {
		/* Newton stalls where the contact is not smooth enough for it
		 * (a raw scan's cobbles at 1 cm under a tire): the settle finds
		 * the equilibrium dynamically instead, and says so */
		if (rc != RQ_ECOMPUTE)
			goto fail;
		mbd_system_free(s);
		snprintf(v->statics_failed, sizeof v->statics_failed, "%s", e->msg);
		v->equil = VH_SETTLE;
		return mbd_vehicle_build(v, rd, r, out, e);
	}
	*out = s;
	return RQ_OK;
fail:
	mbd_system_free(s);
	return rc;
}

/* ---- the tires on the road grid (mbd-run --off-road) ---------------------- */

/* --start's default lies this far past the first x at which the nominal
 * pose has every tire's contact on the grid, m: the start pose (the
 * statics', or the settle's end) lies within a centimetre of the nominal
 * one (the HMMWV's contacts 0.7 cm ahead of the design wheel centres). */
#define VH_START_SLACK 0.05

/* The nominal contact box of corner c: the wheel upright at its design
 * centre with the front axle at x = xf on the path y = lateral. */
static int
nominal_box(const mbd_vehicle *v, int c, double xf, double lateral,
    double box[4])
{
	const vh_axle *x = &v->ax[c / 2];
	tire_in in = { .A = { 1, 0, 0, 0, 1, 0, 0, 0, 1 } };
	double P[3];

	apt(x, x->spindle, c % 2 ? -1 : 1, P);
	in.c[0] = xf - v->ax[0].loc[0] + P[0];
	in.c[1] = lateral + P[1];
	in.c[2] = x->tire.r0;
	return tire_footprint(&x->tire, &in, box);
}

/* The message for corner c's contact box off the grid (where: ROAD_*). */
static int
offroad_msg(int c, int where, const double *box, const road *rd, rq_err *e)
{
	double g[4];
	const char *dir, *edge;
	double at;

	road_bounds(rd, &g[0], &g[1], &g[2], &g[3]);
	if (where & ROAD_AHEAD)
		dir = "ahead", edge = "ends at x", at = g[1];
	else if (where & ROAD_BEHIND)
		dir = "behind", edge = "begins at x", at = g[0];
	else if (where & ROAD_LEFT)
		dir = "to the left", edge = "ends at y", at = g[3];
	else
		dir = "to the right", edge = "begins at y", at = g[2];
	rq_err_set(e, RQ_EDATA, "the %s tire's contact (x %.6g .. %.6g m, y "
	    "%.6g .. %.6g m) leaves the road %s: the grid %s = %.6g m",
	    cname[c], box[0], box[1], box[2], box[3], dir, edge, at);
	return where;
}

double
mbd_vehicle_start_default(const mbd_vehicle *v, const road *rd)
{
	double xmin, xmax, ymin, ymax, box[4], reach = 0;
	int c;

	road_bounds(rd, &xmin, &xmax, &ymin, &ymax);
	if (!isfinite(xmin))
		return 0;
	for (c = 0; c < 4; c++)
		if (nominal_box(v, c, 0, 0, box) == 0 && -box[0] > reach)
			reach = -box[0];
	return xmin + reach + VH_START_SLACK;
}

int
mbd_vehicle_path_check(const mbd_vehicle *v, const road *rd,
    const mbd_vehicle_run *r, double t_run, rq_err *e)
{
	double box[4];
	int end, c, w;

	for (end = 0; end < 2; end++)
		for (c = 0; c < 4; c++) {
			double xf = r->start + (end ? r->speed * t_run : 0);

			if (nominal_box(v, c, xf, r->lateral, box) == 0 &&
			    (w = road_outside(rd, box)) != 0) {
				double b0[4], g[4], t_off = 0;

				/* ahead at the end: when the front of the box
				 * passes the grid's end, at the speed */
				road_bounds(rd, &g[0], &g[1], &g[2], &g[3]);
				if (end && w == ROAD_AHEAD && nominal_box(v, c,
				    r->start, r->lateral, b0) == 0 && r->speed > 0)
					t_off = (g[1] - b0[1]) / r->speed;
				offroad_msg(c, w, box, rd, e);
				if (end)
					rq_err_prefix(e, "on the nominal path, from t "
					    "= %.6g s on; at t = %.6g s, the end, ",
					    t_off, t_run);
				else
					rq_err_prefix(e, "on the nominal path at t = 0,"
					    " the start, ");
				return w;
			}
		}
	return 0;
}

int
mbd_vehicle_road_check(const mbd_vehicle *v, const mbd_system *s,
    const mbd_sim *sim, rq_err *e)
{
	double box[4];
	int c, w;

	(void)s;
	for (c = 0; c < 4; c++) {
		mbd_ubody b;
		tire_in in = { .c = { 0 } };

		if (mbd_sim_body(sim, v->belt[c], &b) != RQ_OK)
			continue;
		v3_copy(in.c, b.r);
		memcpy(in.A, b.A, sizeof in.A);
		if (tire_footprint(&v->ax[c / 2].tire, &in, box) == 0 &&
		    (w = road_outside(v->tctx[c].rd, box)) != 0)
			return offroad_msg(c, w, box, v->tctx[c].rd, e);
	}
	return 0;
}
