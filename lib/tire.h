/*
 * tire.h — contact and slip forces of a pneumatic tire on a road (lib/road):
 * the force and moment on the body that carries the tire (the rigid belt
 * ring of a rigid-ring tire, or the wheel itself), from that body's state.
 *
 *  - Contact geometry: TIRE_POINT takes the road's tangent plane under the
 *    lowest point of the wheel disc; TIRE_ENVELOPING samples the road over
 *    the contact patch and ahead of and behind it (nrib ribs across the
 *    tread, npt points each, planned once in tire_params) and fits an
 *    effective road plane by least squares weighted by each point's
 *    penetration into the undeformed tread (a radial-spring-like weighting),
 *    so features comparable to the patch are filtered.  On a plane road the
 *    two contacts give the same plane, hence identical forces.  (The point
 *    contact extends the local tangent plane under the whole disc, so on
 *    steep short features such as block edges it overestimates the
 *    deflection: the known weakness the enveloping contact removes.)
 *    Cost: 1 road evaluation (point), nrib * npt + 1 (enveloping).
 *  - Vertical force: fz = cz defl + dz min(1, defl/dz_defl) d(defl)/dt,
 *    clipped at 0 (no pull): the damping grows with the deflection over
 *    its first dz_defl, so the force is continuous at touchdown (as Hunt &
 *    Crossley's damping proportional to the penetration, J. Appl. Mech.
 *    42, 1975); a jump there cost the integrator a step cut at every
 *    landing on a rough road.
 *  - Slip forces: TMeasy (G. Rill, "Road Vehicle Dynamics", CRC 2011,
 *    ch. 3; Rill, "First order tire dynamics", ECCOMAS 2006): longitudinal
 *    and lateral characteristic curves through dF0, Fmax at s_max and
 *    Fslide at s_slide, load dependence through the points at 1x and 2x the
 *    nominal load, combined slip by the normalised generalised slip, self
 *    aligning torque through the pneumatic trail, rolling resistance.
 *  - Relaxation: TMeasy's first-order tire dynamics (Rill 2006): the
 *    states are the tread deflections s = (x_e, y_e), m; the force is
 *    c x_e + d dx_e/dt, balanced against the steady-state force at the
 *    slip velocity reduced by dx_e/dt.  Time constant d/c + dF0/(c v_r),
 *    v_r = r_d |Omega| + v_low (relaxation length dF0/c); at standstill
 *    the tread acts as a spring-damper (c, d), and nothing divides by
 *    zero; with no load the force is exactly 0 and x_e decays with d/c.
 *
 * Frames: ground axes z up.  The body's orientation A (row-major) has the
 * body axes as columns; body y (column 1) is the spin axis.  Contact frame:
 * ex = longitudinal (ey_spin x n normalised), n = effective road normal,
 * ey = n x ex (lateral).  fx > 0 drives forward along ex, fy along ey,
 * fz along n (>= 0).  fx acts at the contact point cp, fy behind it by the
 * pneumatic trail, fz ahead of it by rr r_s (rolling resistance); M is the
 * sum of their moments r x F about the body centre.
 */
#ifndef RQ_TIRE_H
#define RQ_TIRE_H

#include "err.h"
#include "road.h"

enum tire_contact { TIRE_POINT = 0, TIRE_ENVELOPING = 1 };

#define TIRE_MAX_RIB 7     /* enveloping: ribs across the tread */
#define TIRE_MAX_PT 31     /* enveloping: points per rib */
#define TIRE_NSTATE 2      /* states: longitudinal, lateral tread deflection (m) */

/* TMeasy characteristic curve points of one direction at 1x ([0]) and 2x
 * ([1]) the nominal load. */
typedef struct tire_curve {
	double df0[2];     /* initial slope dF/ds at s = 0, N */
	double fm[2];      /* maximum force, N */
	double sm[2];      /* slip at the maximum */
	double fs[2];      /* sliding force, N */
	double ss[2];      /* slip where sliding starts */
} tire_curve;

/* The enveloping contact's sample plan (derived: tire_param_set and
 * tire_params_default recompute it; do not set by hand). */
typedef struct tire_plan {
	int n;                               /* nrib * npt */
	double xi[TIRE_MAX_RIB * TIRE_MAX_PT];  /* longitudinal offset, m */
	double rho[TIRE_MAX_RIB * TIRE_MAX_PT]; /* sqrt(r0^2 - xi^2), m */
	double eta[TIRE_MAX_RIB * TIRE_MAX_PT]; /* offset along the spin axis, m */
} tire_plan;

typedef struct tire_params {
	int contact;       /* TIRE_POINT or TIRE_ENVELOPING (key contact=point|enveloping) */
	double r0;         /* unloaded radius, m */
	double width;      /* tread width, m */
	double cz;         /* vertical stiffness, N/m */
	double dz;         /* vertical damping, N s/m */
	double dz_defl;    /* deflection over which it grows to dz, m (0: at once) */
	double fz_nom;     /* nominal load, N (the curves' 1x load) */
	double fz_max;     /* load beyond which the curves are not extrapolated, N */
	double mu;         /* tire-road friction coefficient (road mu factor 1) */
	double mu0;        /* friction coefficient the curve points were measured at */
	tire_curve x, y;   /* longitudinal and lateral curves (keys x.df0_1, x.df0_2, ...) */
	double nto0[2];    /* pneumatic trail / patch length at zero lateral slip (keys nto0_1, nto0_2) */
	double synto0[2];  /* lateral slip where the trail changes sign */
	double syntoe[2];  /* lateral slip where the trail vanishes */
	double rr;         /* rolling resistance coefficient */
	double cx, cy;     /* tread (longitudinal, lateral) stiffness, N/m */
	double dx, dy;     /* tread damping, N s/m; relaxation length dF0/c */
	double v_low;      /* regularising speed of the slips, m/s (TMeasy's v_N) */
	int nrib;          /* enveloping: ribs across the width, 1..TIRE_MAX_RIB */
	int npt;           /* enveloping: points per rib, 3..TIRE_MAX_PT */
	double env_len;    /* enveloping: sampled half-length fore and aft, m (< r0) */
	double env_eps;    /* enveloping: weight floor, m (penetration smoothing) */
	tire_plan plan;    /* derived */
} tire_params;

/* The 37x12.5R16.5 HMMWV tire (values and sources in tire.c). */
void tire_params_default(tire_params *p);

/* Sets one parameter by key (the names in the comments above, e.g. "r0",
 * "cz", "contact", "x.fm_1", "y.sm_2"), parsing value, then validates the
 * whole set and recomputes the plan.  Returns RQ_OK, or RQ_EDATA with a
 * message naming the key for an unknown key, an unparsable or out-of-range
 * value (p unchanged then). */
int tire_param_set(tire_params *p, const char *key, const char *value,
    rq_err *e);

/* Validates p (ranges, curve ordering) and recomputes the plan; RQ_EDATA
 * with a message naming the offending key.  tire_param_set calls it; call
 * it after changing fields directly. */
int tire_params_check(tire_params *p, rq_err *e);

/* Number of relaxation states (TIRE_NSTATE). */
int tire_nstate(const tire_params *p);

typedef struct tire_in {
	double c[3];   /* centre of the body carrying the tire (belt ring, or wheel) in ground axes */
	double A[9];   /* its orientation, row-major, columns = body axes in ground; body y = spin axis */
	double v[3];   /* centre velocity, ground axes */
	double w[3];   /* angular velocity, ground axes */
} tire_in;

typedef struct tire_out {
	double F[3];   /* force on the body at its centre, ground axes */
	double M[3];   /* moment about its centre, ground axes */
	double fx, fy, fz;   /* in the contact frame (longitudinal, lateral, normal) */
	double kappa, alpha; /* TMeasy slip sx = -v_sx / v_T (> 0 driving); atan(sy), rad (> 0 pushes fy > 0) */
	double defl;         /* radial deflection, m */
	double h_eff;        /* effective road plane's height under the wheel centre, m */
	double n_eff[3];     /* effective road normal */
	double cp[3];        /* contact point, ground */
	int contact;         /* 1 in contact, 0 airborne */
} tire_out;

/* The steady-state TMeasy slip forces (N) at load fz (N), slips
 * sx = -v_sx / v_T (longitudinal, > 0 driving) and sy = -v_sy / v_T
 * (lateral), on a road of friction factor mu_road: what tire_eval's tread
 * dynamics converge to.  0, or 1 for non-finite input.  Pure. */
int tire_steady(const tire_params *p, double fz, double sx, double sy,
    double mu_road, double *fx, double *fy);

/* The rolling resistance's share at the rolling speed v (m/s): v /
 * sqrt(v^2 + 0.25^2), sign(v) smoothed through standstill. */
double tire_rr_factor(double v);

/* Pure function: forces from the body state, the road and the relaxation
 * states s[0..nstate); ds[0..nstate) receives ds/dt.  Returns 0, or 1 when
 * the state is impossible (non-finite).  No allocation, thread-safe. */
int tire_eval(const tire_params *p, const road *rd, const tire_in *in,
    const double *s, tire_out *out, double *ds);

/* The ground (x, y) box of every road point tire_eval samples for the
 * state in (the enveloping plan's points and the point under the centre;
 * the point contact's one point): box[0..3] = xmin, xmax, ymin, ymax, m.
 * Returns 0, or 1 when tire_eval samples nothing (a vertical spin axis, a
 * non-finite state).  Pure; O(plan.n).  For checking that a road grid
 * covers the contact (road_outside). */
int tire_footprint(const tire_params *p, const tire_in *in, double box[4]);

#endif
