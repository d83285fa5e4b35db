/*
 * mbd.h — the multibody dynamics engine of mbd-run: rigid bodies in 3D
 * in absolute coordinates, joints, prescribed motions and force
 * elements, integrated as a DAE by SUNDIALS IDA.
 *
 * Formulation (Haug, "Computer Aided Kinematics and Dynamics of
 * Mechanical Systems", 1989): each body has the position r of its centre
 * of mass in ground axes and Euler parameters p (a unit quaternion) for
 * its orientation, the CoM velocity v in ground axes and the angular
 * velocity w' in body axes (Newton-Euler equations, Haug ch. 11).
 * Joints are built from Haug's basic constraints (point coincidence,
 * dot-1, dot-2, distance).  The index-3 equations of motion are reduced
 * to the stabilised index-2 form of Gear, Gupta and Leimkuhler (1985):
 *
 *   q' = T(q) (v - Phi_x^T mu) - P(q) mu_N     (T: v, w' -> r', p')
 *   M v' + gyro(v) + Phi_x^T lambda = Q(q, v, t)
 *   0 = Phi(q, t),  0 = (p.p - 1)/2              (positions, mu)
 *   0 = Phi_x v + Phi_t                          (velocities, lambda)
 *
 * where Phi_x is the constraint Jacobian in velocity coordinates.  lambda
 * and mu are algebraic (IDASetId) and left out of the error test
 * (IDASetSuppressAlg); mu is zero on the exact solution.
 *
 * Use: mbd_model_read() (or mbd_model_parse()) builds an mbd_system
 * from a model file (mbd-model(5)); mbd_sim_new() computes consistent
 * initial conditions and sets up IDA; mbd_sim_next() returns the output
 * rows one by one at the output step, interpolated with IDAGetDky.
 * No global state: every call takes its context.
 */
#ifndef RQ_MBD_H
#define RQ_MBD_H

#include <stddef.h>

#include "err.h"

typedef struct mbd_system mbd_system;
typedef struct mbd_sim mbd_sim;

enum mbd_linsol { MBD_LS_KLU = 0, MBD_LS_DENSE = 1 };
enum mbd_jacobian { MBD_JAC_ANALYTIC = 0, MBD_JAC_FD = 1 };

/* Solver settings: the model's [solver] section, overridable by the
 * caller before mbd_sim_new. */
typedef struct mbd_opts {
	double t_end;   /* end time, s (> 0) */
	double dt_out;  /* output step, s (> 0) */
	double rtol;    /* IDA relative tolerance */
	double atol;    /* IDA absolute tolerance (positions, other states) */
	double vatol_scale; /* velocities' absolute tolerance: this times atol
	                       (1/s; > 0) */
	int linsol;     /* enum mbd_linsol */
	int jacobian;   /* enum mbd_jacobian */
	int max_order;  /* BDF order limit, 1..5 */
	double h_max;   /* maximum step, s (0: none) */
	int turn_jacobian; /* reuse the Jacobian turned with the bodies
	                      (mbd_sim.c; default 1, 0 for comparisons) */
} mbd_opts;

/* Counters and figures of a run so far. */
typedef struct mbd_stats {
	long steps, res_evals, jac_evals, lin_setups;
	long newton_iters, newton_fails, err_test_fails;
	long fd_res_evals;      /* residual calls of the coloured FD Jacobian */
	int last_order;
	double last_step, t;
	double max_phi;         /* max |Phi| over steps and outputs */
	double max_phiv;        /* max |Phi_x v + Phi_t| over steps and outputs */
	int ic_iters;           /* assembly Newton iterations */
	double ic_moved;        /* sum of the assembly corrections (max norm) */
	long unknowns;          /* size of the DAE */
	long jac_nnz;           /* structural nonzeros of its Jacobian */
} mbd_stats;

/* Reads a model file (mbd-model(5)).  Curve files named in it are read
 * relative to the model's directory.  On success *out owns a system to
 * free with mbd_system_free.  Errors name file:line and the key:
 * RQ_EDATA, RQ_EIO, RQ_ENOMEM. */
int mbd_model_read(mbd_system **out, const char *path, rq_err *e);

/* As mbd_model_read from text in memory; name is used in messages and
 * dir (NULL: ".") to resolve curve files. */
int mbd_model_parse(mbd_system **out, const char *text, size_t len,
    const char *name, const char *dir, rq_err *e);

void mbd_system_free(mbd_system *s);

/* The solver settings the model asked for (defaults filled in). */
mbd_opts mbd_system_opts(const mbd_system *s);

/* Model summary for metadata: counts of bodies, joints, force elements,
 * constraint rows, and the title (NULL if none). */
typedef struct mbd_info {
	int bodies, joints, forces, constraints, redundant, dof;
	const char *title;
} mbd_info;
mbd_info mbd_system_info(const mbd_system *s);

/* Output channels.  Every quantity has a canonical name (K1.x,
 * crank.angle, spring.f, ke, ...; mbd-model(5)); the model's [output]
 * section adds named aliases.  mbd_channel_count counts all of them,
 * aliases first. */
size_t mbd_channel_count(const mbd_system *s);
const char *mbd_channel_name(const mbd_system *s, size_t i);

/* Channels written by default: the [output] aliases if the model has
 * them, else every canonical channel.  Fills idx (capacity
 * mbd_channel_count) and returns the count. */
size_t mbd_channel_default(const mbd_system *s, size_t *idx);

/* Channels whose names match the comma-separated fnmatch(3) patterns:
 * pattern by pattern, the matches of each in channel order, each name
 * once; "t" (always the first column) is skipped.  idx needs capacity
 * mbd_channel_count.  Returns the count, or RQ_EARG when a pattern
 * matches nothing. */
long mbd_channel_select(const mbd_system *s, const char *patterns,
    size_t *idx, rq_err *e);

/* Builds a run of s (which must outlive it) with settings o and the
 * output channels idx[0..n): assembly of the initial pose, velocity
 * projection, accelerations and multipliers, IDA set-up.  Errors:
 * RQ_ECOMPUTE (the model does not assemble, a SUNDIALS call failed),
 * RQ_EARG (bad settings), RQ_ENOMEM. */
int mbd_sim_new(mbd_sim **out, mbd_system *s, const mbd_opts *o,
    const size_t *idx, size_t n, rq_err *e);
void mbd_sim_free(mbd_sim *sim);

/* The next output row: *t and values[0..n) of the selected channels.
 * values NULL: the integration advances past the row's time but the row
 * is not evaluated (rows nobody writes, as a settle's; the steps are the
 * same either way).  Returns 1 (a row), 0 (past t_end, nothing written)
 * or RQ_ECOMPUTE when IDA fails (the message names the time and IDA's
 * reason). */
int mbd_sim_next(mbd_sim *sim, double *t, double *values, rq_err *e);

void mbd_sim_stats(const mbd_sim *sim, mbd_stats *st);

/* Time of output row k at step dt from the start: k / (1/dt) when 1/dt
 * is an integer (so rows read 0.7, not 0.7000000000000001), else k dt. */
double mbd_out_time(long k, double dt);

/* Changes the tolerances from the next step on (the error weights are
 * computed at every step): a settle phase at loose tolerances, then the
 * run.  RQ_EARG unless both are positive. */
int mbd_sim_set_tol(mbd_sim *sim, double rtol, double atol, rq_err *e);

/* ---- user elements -------------------------------------------------------
 * A general force element written by the caller, with its own auxiliary
 * ODE states s (tire relaxation, controller integrators): a callback
 * reads the states of a list of bodies and s, and returns generalised
 * forces on those bodies and the derivatives s' = f(t, bodies, s).  The
 * engine adds s to the DAE as differential components (residual
 * s' - f), and differentiates the callback by finite differences for
 * its Jacobian blocks (body coordinates and s).  The callback must be a
 * pure function of its arguments (it is called at perturbed states). */

/* The state of one body as a user element sees it. */
typedef struct mbd_ubody {
	double r[3];   /* centre of mass, ground axes */
	double A[9];   /* orientation, row-major: columns are the body axes in ground */
	double v[3];   /* centre-of-mass velocity, ground axes */
	double w[3];   /* angular velocity, ground axes */
} mbd_ubody;

/* b[0..nbody) the bodies, s[0..naux) the auxiliary states.  Fills F (6
 * per body, zeroed by the caller: force at the centre of mass and torque
 * about it, both in ground axes), sdot[0..naux), and out[0..nout) when
 * out is not NULL (reported channels).  Returns 0, or 1 when the state
 * is impossible (a recoverable residual failure). */
typedef int (*mbd_user_fn)(void *ctx, double t, const mbd_ubody *b,
    const double *s, double *F, double *sdot, double *out);

/* The most bodies and auxiliary states of one user element. */
#define MBD_USER_MAXB 16
#define MBD_USER_MAXAUX 32

/* The state of body b (mbd_body_find) at the row mbd_sim_next last
 * evaluated (values not NULL), until the next call.  RQ_EARG for a bad
 * b. */
int mbd_sim_body(const mbd_sim *sim, int b, mbd_ubody *out);

/* Adds a user element named name acting on the bodies bodies[0..nbody)
 * (by name, distinct, no ground) with naux auxiliary states starting at
 * s0 and nout output channels NAME.outname[k].  ctx must outlive s.  Call
 * before any channel alias is added.  RQ_EARG on a bad element (unknown
 * body, too many bodies or states, a name in use), RQ_ENOMEM. */
int mbd_system_add_user(mbd_system *s, const char *name,
    const char *const *bodies, int nbody, int naux, const double *s0,
    int nout, const char *const *outname, mbd_user_fn fn, void *ctx,
    rq_err *e);

/* Adds a probe: a user element that only reports (outputs), with no
 * forces and no states; fn's F and sdot are scratch.  Same rules. */
int mbd_system_add_probe(mbd_system *s, const char *name,
    const char *const *bodies, int nbody, int nout,
    const char *const *outname, mbd_user_fn fn, void *ctx, rq_err *e);

/* Adds the alias channel alias for the canonical channel target (as a
 * line of the [output] section).  RQ_EDATA when target is unknown or
 * alias taken. */
int mbd_system_alias(mbd_system *s, const char *alias, const char *target,
    rq_err *e);

/* Index of the body named name, or -1. */
int mbd_body_find(const mbd_system *s, const char *name);
/* Static equilibrium (mbd_static.c): moves the bodies' initial poses
 * to where every body's forces balance at rest (all velocities and
 * derivatives zero, the user elements at their initial auxiliary
 * states) and the constraints hold, by Newton from the given poses.
 * freed[k] = { body, component } leaves a balance row out: components
 * 0..2 the force along ground x, y, z, 3..5 the torque about the body's
 * x, y, z axes; those directions are then free (minimum-norm steps).
 * iters: Newton iterations; resid: the largest force row left, over the
 * weight.  RQ_ECOMPUTE when Newton fails, RQ_EARG, RQ_ENOMEM. */
int mbd_system_statics(mbd_system *s, const int (*freed)[2], int nfree,
    int *iters, double *resid, rq_err *e);
/* Total mass of the bodies, kg. */
double mbd_system_mass(const mbd_system *s);
/* Overrides the initial velocity v0 (ground) and angular velocity w0
 * (ground) of body b. */
void mbd_body_set_velocity(mbd_system *s, int b, const double *v0,
    const double *w0);

#endif
