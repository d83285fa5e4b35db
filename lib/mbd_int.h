/*
 * mbd_int.h — internals shared by the lib/mbd_*.c files: the system
 * description, body states, constraint primitives, force elements,
 * curves and time functions, and small 3-vector / 3x3-matrix helpers
 * (row-major double[9]).
 *
 * Conventions.  A body's velocity coordinates are x = (r, pi'), where
 * pi' is a virtual rotation in body axes: A -> A (I + skew(dpi')).  A
 * vector fixed in the body, a = A a', varies as da = dpi x a with the
 * ground-axes rotation dpi = A dpi'.  Local element matrices have 12
 * columns (r_i, pi_i', r_j, pi_j') for the two bodies an element
 * connects; a ground body has no columns.  Generalised forces have 6
 * rows per body: force in ground axes, torque about the CoM in body
 * axes.  The orientation matrix is A(p/|p|), so that constraints do not
 * depend on the length of p (Haug eq. 6.3.6 for A(p)).
 */
#ifndef RQ_MBD_INT_H
#define RQ_MBD_INT_H

#include <math.h>
#include <string.h>

#include "mbd.h"

enum { MBD_GROUND = -1 };

#define MBD_PI 3.14159265358979323846

/* ---- scalar functions: of time (drivers, loads) or of a deflection -- */

enum mbd_fn_kind { MBD_FN_ZERO, MBD_FN_CONST, MBD_FN_POLY, MBD_FN_SINE,
	MBD_FN_CURVE };
#define MBD_FN_MAXC 8

typedef struct mbd_curve {
	char *name;
	size_t n;
	double *x, *y, *d; /* knots (increasing), values, slopes */
	double *cum;       /* integral from x[0] to x[k] */
	int pchip;         /* 0: piecewise linear, 1: monotone cubic */
} mbd_curve;

typedef struct mbd_fn {
	int kind;
	int n;                  /* POLY: number of coefficients */
	double c[MBD_FN_MAXC];  /* CONST c0; POLY c0..; SINE off amp hz ph */
	const mbd_curve *cv;    /* CURVE */
} mbd_fn;

/* f(x), f'(x), f''(x) into out[3]: a linear law (a bushing's rates,
 * twelve per bushing and residual) inline, Horner's bits for finite x;
 * anything else by mbd_fn_eval_any. */
void mbd_fn_eval_any(const mbd_fn *f, double x, double out[3]);
static inline void
mbd_fn_eval(const mbd_fn *f, double x, double out[3])
{
	if (f->kind == MBD_FN_POLY && f->n == 2) {
		out[0] = f->c[1] * x + f->c[0];
		out[1] = f->c[1];
		out[2] = 0;
	} else {
		mbd_fn_eval_any(f, x, out);
	}
}
/* The integral of f from 0 to x. */
double mbd_fn_integral(const mbd_fn *f, double x);
/* Builds the slopes and running integrals of a curve with n >= 2 knots
 * (x increasing); pchip selects Fritsch-Carlson monotone cubic Hermite
 * interpolation (Fritsch & Carlson, SIAM J. Numer. Anal. 17, 1980),
 * else piecewise linear.  Outside the knots: linear extrapolation with
 * the end slope.  Returns RQ_OK, RQ_EDATA (x not increasing), RQ_ENOMEM. */
int mbd_curve_build(mbd_curve *c, rq_err *e);
void mbd_curve_free(mbd_curve *c);

/* A spring's tension map T(l, l') over its length l and rate l': one row
 * of tensions at each rate v[k] (increasing), each a monotone cubic
 * curve over the lengths (mbd_curve, pchip), the rows joined linearly in
 * the rate with their corners rounded over +-round (see mbd_map_eval). */
typedef struct mbd_map {
	int nv;
	double *v;        /* nv rates, increasing */
	mbd_curve *row;   /* nv curves over the length, the same knots */
	double round;     /* m/s, >= 0 */
} mbd_map;

/* T, dT/dl, dT/dl' at (l, v) into out[3].  C1 in both: the rows are C1
 * in l (linear beyond the lengths' ends), and between the rows the
 * piecewise linear interpolant in v (extrapolated beyond the end rows)
 * has each interior corner v_j rounded on |v - v_j| < r_j by a cubic
 * smoothstep that meets both lines tangentially and keeps the row's
 * value at v_j (r_j = round, at most half of either neighbouring gap;
 * see mbd_math.c). */
void mbd_map_eval(const mbd_map *m, double l, double v, double out[3]);
/* Frees m's rows and m (NULL is fine). */
void mbd_map_free(mbd_map *m);

/* ---- the model ---------------------------------------------------------- */

typedef struct mbd_body {
	char *name;
	double m;          /* mass, kg */
	double J[9];       /* inertia about the CoM, body axes, kg m^2 */
	double r0[3], p0[4]; /* initial CoM position, Euler parameters */
	double v0[3], w0[3]; /* initial CoM velocity, angular velocity (ground) */
} mbd_body;

typedef struct mbd_marker {
	char *name;   /* "body.marker" */
	int body;     /* index, or MBD_GROUND */
	double s[3];  /* origin relative to the CoM, body axes */
	double C[9];  /* marker axes in body axes: columns x, y, z */
} mbd_marker;

enum mbd_prim_kind { PR_SPH, PR_DOT1, PR_DOT2, PR_DIST };

/* One basic constraint (Haug 1989, sec. 9.2): SPH Phi = P_j - P_i (3
 * rows); DOT1 Phi = a_i . a_j, where a driver turns a_i' = cos f ai +
 * sin f bq by the angle f(t); DOT2 Phi = a_i . (P_j - P_i) - g(t); DIST
 * Phi = (d.d - L^2) / (2L). */
typedef struct mbd_prim {
	int kind, nrow;
	int bi, bj;
	double si[3], sj[3];  /* points, body axes, from the CoM */
	double ai[3], aj[3];  /* body-fixed vectors */
	double bq[3];         /* DOT1 driver: quadrature of ai */
	double len;           /* DIST */
	const mbd_fn *drive;  /* DOT1 angle f(t), DOT2 offset g(t), or NULL */
	int row;              /* first constraint row */
} mbd_prim;

enum mbd_joint_type { JT_SPHERICAL, JT_REVOLUTE, JT_PRISMATIC,
	JT_CYLINDRICAL, JT_UNIVERSAL, JT_FIXED, JT_DISTANCE, JT_INPLANE,
	JT_GROUND };
enum mbd_dof { DOF_NONE, DOF_ANGLE, DOF_DISP };

typedef struct mbd_joint {
	char *name;
	int type;
	int mi, mj, report;   /* markers */
	double len;           /* distance joint */
	int drive_dof;        /* DOF_NONE or the driven coordinate */
	mbd_fn drive;
	int prim0, nprim;
	int row0, nrow;
} mbd_joint;

enum mbd_force_type { FT_SPRING, FT_BUSHING, FT_FORCE, FT_TORQUE };

typedef struct mbd_force {
	char *name;
	int type;
	int mi, mj, report;   /* mj: reaction marker (-1: none) for FORCE/TORQUE */
	int follower;         /* FORCE/TORQUE: components in marker i axes */
	mbd_fn k[6], c[6];    /* elastic and damping laws: SPRING [0]; BUSHING x y z rx ry rz */
	mbd_fn act;           /* SPRING actuator force f(t) */
	mbd_map *map;         /* SPRING tension map T(l, l'), or NULL */
	double len0;          /* SPRING free length */
	mbd_fn comp[3];       /* FORCE/TORQUE components f(t) */
} mbd_force;

/* A user element (mbd.h): bodies, auxiliary states aux0..aux0+naux of
 * the system's auxiliary vector, outputs. */
typedef struct mbd_user {
	char *name;
	int nbody, body[MBD_USER_MAXB];
	int naux, aux0;
	double *s0;
	int nout;
	char **outname;
	mbd_user_fn fn;
	void *ctx;
	int probe;       /* outputs only: no forces, no states */
} mbd_user;

/* An output channel: what and which component. */
enum mbd_chan_kind { CH_BODY, CH_MARKER, CH_JOINT, CH_FORCE, CH_ENERGY,
	CH_USER };
typedef struct mbd_channel {
	char *name;
	int kind, index, comp;
	int alias_of;   /* -1, or the canonical channel this alias names */
} mbd_channel;

struct mbd_system {
	char *title;
	mbd_body *body; int nb;
	mbd_marker *mk; int nmk;
	mbd_joint *jt; int nj;
	mbd_prim *pr; int npr;
	mbd_force *fe; int nf;
	mbd_curve **cv; int ncv;
	mbd_channel *ch; size_t nch, nalias;
	size_t chcap;           /* ch's capacity (add_ch) */
	size_t *chash, nhash, hashed;  /* name index of ch[0..hashed) */
	struct mbd_dae *spare;  /* mbd_dae_keep's plan */
	mbd_user *us; int nu, naux;   /* user elements, their auxiliary states */
	double g[3];
	mbd_opts opts;
	int nrow;       /* constraint rows */
	int *kept;      /* row -> index among the kept rows, or -1 (redundant) */
	int nkept;
	int redundant_known;
};

/* ---- body state ---------------------------------------------------------- */

typedef struct mbd_bstate {
	double r[3], p[4], pn2;   /* p as integrated, |p|^2 */
	double A[9];              /* A(p/|p|) */
	double v[3], w[3];        /* CoM velocity (ground), angular velocity (body) */
	double wg[3];             /* A w */
	double vd[3], wd[3];      /* time derivatives of v and w */
} mbd_bstate;

/* Layout of the DAE vector for nb bodies and nk kept constraint rows. */
static inline long mbd_iq(int b) { return 7L * b; }
static inline long mbd_iv(int nb, int b) { return 7L * nb + 6L * b; }
static inline long mbd_il(int nb, int k) { return 13L * nb + k; }
static inline long mbd_imu(int nb, int nk, int k) { return 13L * nb + nk + k; }
static inline long mbd_imun(int nb, int nk, int b) { return 13L * nb + 2L * nk + b; }
static inline long mbd_neq(int nb, int nk) { return 14L * nb + 2L * nk; }
/* The auxiliary states of the user elements follow: index of aux k. */
static inline long mbd_iaux(int nb, int nk, int k) { return mbd_neq(nb, nk) + k; }

/* ---- primitives (mbd_prim.c) --------------------------------------------- */

typedef struct mbd_prim_out {
	double phi[3];      /* Phi */
	double jac[3][12];  /* Phi_x */
	double vel[3];      /* Phi_x v + Phi_t */
	double kv[3][12];   /* d(Phi_x v + Phi_t)/dx */
	double ddt[3];      /* d(Phi_x v + Phi_t)/dt along the motion, v' = 0 */
} mbd_prim_out;

/* Evaluates a primitive at time t for body states bi, bj (the ground
 * state for a ground body).  second: also kv and ddt. */
void mbd_prim_eval(const mbd_prim *pr, const mbd_bstate *bi,
    const mbd_bstate *bj, double t, int second, mbd_prim_out *o);
/* The residual's lean path: phi and vel (as mbd_prim_eval), and for
 * each of the nw multiplier sets w[k][0..nrow) adds Phi_x^T w[k] to
 * g[k][0..12) without forming Phi_x.  nw = 0: phi and vel only. */
void mbd_prim_apply(const mbd_prim *pr, const mbd_bstate *bi,
    const mbd_bstate *bj, double t, int nw, const double (*w)[3],
    double (*g)[12], double *phi, double *vel);
/* K += d(Phi_x^T w)/dx for the multipliers w[0..nrow). */
void mbd_prim_kw(const mbd_prim *pr, const mbd_bstate *bi,
    const mbd_bstate *bj, double t, const double *w, double K[12][12]);

/* ---- force elements (mbd_force.c) ----------------------------------------- */

typedef struct mbd_force_out {
	double Q[12];        /* generalised forces on bodies i, j */
	double dQdx[12][12];
	double dQdv[12][12];
	double pe;           /* stored elastic energy */
	double val[12];      /* reported quantities (see mbd_force_eval) */
} mbd_force_out;

/* mbd_force_eval's requests beyond Q and val */
#define MBD_FE_JAC 1    /* dQdx and dQdv */
#define MBD_FE_PE  2    /* the potential energy pe (else pe = 0: the
                         * residual and the Jacobian do not need it, and
                         * a bushing's is six integrals of its curves) */

/* Evaluates force element f (bodies of its markers) at time t.  jac: a
 * set of MBD_FE_* flags.  Returns 0, or 1 when the element is singular
 * in this state (a spring of zero length). */
int mbd_force_eval(const mbd_system *s, const mbd_force *f,
    const mbd_bstate *bi, const mbd_bstate *bj, double t, int jac,
    mbd_force_out *o);

/* ---- user elements (mbd_user.c) ------------------------------------------- */

/* A body state as user elements and mbd_sim_body see it. */
void mbd_ubody_from(mbd_ubody *u, const mbd_bstate *b);
/* Evaluates u at the body states st[0..nbody) and aux states sa: Q (6
 * per element body: force in ground axes, torque about the CoM in body
 * axes, the engine's generalised forces), sdot, out (NULL: none).
 * Returns 0 or 1 (the callback refused the state). */
int mbd_user_eval(const mbd_user *u, double t, const mbd_bstate *const *st,
    const double *sa, double *Q, double *sdot, double *out);
/* Forward-difference Jacobian of (Q, sdot) of u in the velocity
 * coordinates of body c (index among the element's bodies): the
 * columns r, pi', v, w' (12) into Jx[row][12] for the rows 6 nbody Q
 * rows then naux sdot rows; Q0, sd0 the values at the state. */
int mbd_user_jac_body(const mbd_user *u, double t, const mbd_bstate *const *st,
    const double *sa, int c, const double *Q0, const double *sd0,
    double (*Jx)[12]);
/* The column of aux state k: dQ/ds_k, dsdot/ds_k into col. */
int mbd_user_jac_aux(const mbd_user *u, double t, const mbd_bstate *const *st,
    const double *sa, int k, const double *Q0, const double *sd0, double *col);

/* Frees the user elements of s (mbd_system_free). */
void mbd_user_free_all(mbd_system *s);

/* ---- the DAE (mbd_dae.c) -------------------------------------------------- */

typedef struct mbd_dae mbd_dae;

/* Work space and Jacobian plan for s (whose kept rows are known). */
int mbd_dae_new(mbd_dae **out, const mbd_system *s, rq_err *e);
void mbd_dae_free(mbd_dae *d);
/* mbd_dae_new, or the plan mbd_dae_keep left on s when s has the same
 * elements and kept rows (the statics' plan for the run: its pattern
 * pass, sort and pruning cost as much as a Newton iteration). */
int mbd_dae_take(mbd_dae **out, mbd_system *s, rq_err *e);
/* Leaves d (of s, not pruned by mbd_dae_prune_user) on s for the next
 * mbd_dae_take; mbd_system_free frees it. */
void mbd_dae_keep(mbd_system *s, mbd_dae *d);
long mbd_dae_size(const mbd_dae *d);
/* Body states from y (and yp, may be NULL). */
void mbd_dae_states(mbd_dae *d, const double *y, const double *yp);
const mbd_bstate *mbd_dae_bstate(const mbd_dae *d, int b);
/* F(t, y, yp).  Returns 0, or 1 (recoverable: a singular element, a
 * non-finite value). */
int mbd_dae_residual(mbd_dae *d, double t, const double *y,
    const double *yp, double *F);
/* Jacobian dF/dy + cj dF/dyp, analytic, into a dense column-major n x n
 * array (zeroed first) or the CSC arrays of the plan. */
int mbd_dae_jac_dense(mbd_dae *d, double t, double cj, const double *y,
    const double *yp, double *J);
/* CSC structure of the Jacobian: column pointers (n+1), row indices. */
long mbd_dae_nnz(const mbd_dae *d);
const long *mbd_dae_colptr(const mbd_dae *d);
const long *mbd_dae_rowind(const mbd_dae *d);
int mbd_dae_jac_csc(mbd_dae *d, double t, double cj, const double *y,
    const double *yp, double *vals);
/* Coloured finite-difference Jacobian (Curtis, Powell & Reid 1974) on
 * the same structure: column j of dF/dy + cj dF/dyp from one residual
 * per colour; inc[j] is the increment of column j. */
int mbd_dae_jac_fd_csc(mbd_dae *d, double t, double cj, const double *y,
    const double *yp, const double *F0, const double *inc, double *vals,
    long *nres);
int mbd_dae_ncolors(mbd_dae *d);   /* -1 out of memory */

/* Drops the entries of the multi-body user elements' blocks that are
 * zero at the state (t, y, yp) and at a state near it (the
 * finite-difference blocks are kept whole by mbd_dae_new, since a tire
 * out of contact at its random states has zero blocks; at the run's
 * initial state the real couplings show), and recolours the columns.
 * One-body elements keep their blocks whole: they fill nothing, and a
 * coupling absent at the initial state (a tire on a road flat in x) may
 * appear later.  RQ_ENOMEM. */
int mbd_dae_prune_user(mbd_dae *d, double t, const double *y,
    const double *yp, rq_err *e);

/* The outputs of user element u at the state y (cached per state: call
 * mbd_dae_states first; the cache is dropped by the next state). */
const double *mbd_dae_user_out(mbd_dae *d, int u, double t, const double *y);
/* Aux derivatives of every user element at the state of d (after
 * mbd_dae_states) with aux states sa: into sdot[0..s->naux); and adds
 * their generalised forces to Q (6 per body) if Q. */
int mbd_dae_user_apply(const mbd_system *s, const mbd_bstate *bs,
    const mbd_bstate *ground, double t, const double *sa, double *Q,
    double *sdot);

/* Constraint violations at y (NULL: at the states mbd_dae_states set
 * last): max |Phi| and max |Phi_x v + Phi_t| over every row, the
 * redundant ones included. */
void mbd_dae_violation(mbd_dae *d, double t, const double *y,
    double *phi, double *phiv);

/* ---- initial conditions (mbd_ic.c) --------------------------------------- */

/* Assembles s at t0 (Newton on Phi from the given pose, min-norm steps),
 * finds the redundant constraint rows (s->kept), projects the initial
 * velocities onto Phi_x v + Phi_t = 0 in the kinetic-energy metric, and
 * solves for accelerations and multipliers.  q (7 per body) holds the
 * pose: mbd_ic_assemble corrects it and sets s->kept; mbd_ic_finish then
 * fills y0, yp0 (size mbd_neq for the kept rows). */
/* The minimum-norm least-squares solution x (n) of J x = b, J m x n
 * column-major with ld rows, whatever its rank: through an orthonormal
 * basis of J's rows (modified Gram-Schmidt in row order, twice; a row
 * adding less than 1e-8 of its length is dependent) and Householder QR
 * of the rows' coefficients.  Returns the rank, -1 out of memory. */
int mbd_ic_lsq(int m, int n, const double *J, int ld, const double *b,
    double *x);
int mbd_ic_assemble(mbd_system *s, double t0, double *q, int *iters,
    double *moved, rq_err *e);
int mbd_ic_finish(mbd_system *s, double t0, const double *q, double *y0,
    double *yp0, rq_err *e);

/* ---- channels (mbd_out.c) ------------------------------------------------- */

int mbd_channels_build(mbd_system *s, rq_err *e);
int mbd_channel_add_alias(mbd_system *s, const char *alias,
    const char *target, rq_err *e);
/* Values of the channels idx[0..n) at t from y, yp; unwrap[nj] holds the
 * reference (unwrapped) joint angles. */
void mbd_channels_eval(const mbd_system *s, mbd_dae *d, double t,
    const double *y, const double *yp, const double *unwrap,
    const size_t *idx, size_t n, double *out);
/* Raw joint angle (atan2 of the marker axes) of joint j at the states
 * of d; 0 for joints without an angle. */
double mbd_joint_angle(const mbd_system *s, const mbd_dae *d, int j);

/* ---- linear solver (mbd_ls.c) ---------------------------------------------- */

/* A direct linear solver that equilibrates each matrix (Ruiz) before
 * handing it to inner (SUNLinSol_KLU if sparse, else SUNLinSol_Dense),
 * which it owns.  NULL on failure (inner freed). */
struct _generic_SUNLinearSolver;
struct _SUNContext;
struct _generic_SUNLinearSolver *mbd_ls_new(
    struct _generic_SUNLinearSolver *inner, long n, int sparse,
    struct _SUNContext *ctx);
/* Sets transforms around each solve of S: the right-hand side goes
 * through pre (in place) before the solve, the solution through post
 * after it, both called with data (mbd_sim.c turns a reused iteration
 * matrix with the bodies). */
void mbd_ls_set_transform(struct _generic_SUNLinearSolver *S,
    void (*pre)(void *, double *), void (*post)(void *, double *),
    void *data);

/* ---- IDA's vectors (mbd_nvec.c) ------------------------------------------ */

/* Replaces the operations of the serial N_Vector v (and so of every clone
 * made from it afterwards) by compiled kernels with the library's
 * semantics. */
struct _generic_N_Vector;
void mbd_nvec_fast(struct _generic_N_Vector *v);

/* ---- vector helpers ------------------------------------------------------ */

static inline void v3_set(double *o, double x, double y, double z)
{ o[0] = x; o[1] = y; o[2] = z; }
static inline void v3_copy(double *o, const double *a)
{ o[0] = a[0]; o[1] = a[1]; o[2] = a[2]; }
static inline double v3_dot(const double *a, const double *b)
{ return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
static inline double v3_norm(const double *a) { return sqrt(v3_dot(a, a)); }
static inline void v3_add(double *o, const double *a, const double *b)
{ o[0] = a[0] + b[0]; o[1] = a[1] + b[1]; o[2] = a[2] + b[2]; }
static inline void v3_sub(double *o, const double *a, const double *b)
{ o[0] = a[0] - b[0]; o[1] = a[1] - b[1]; o[2] = a[2] - b[2]; }
static inline void v3_scale(double *o, double s, const double *a)
{ o[0] = s * a[0]; o[1] = s * a[1]; o[2] = s * a[2]; }
static inline void v3_axpy(double *o, double s, const double *a)
{ o[0] += s * a[0]; o[1] += s * a[1]; o[2] += s * a[2]; }
static inline void v3_cross(double *o, const double *a, const double *b)
{
	double x = a[1] * b[2] - a[2] * b[1], y = a[2] * b[0] - a[0] * b[2],
	    z = a[0] * b[1] - a[1] * b[0];
	o[0] = x; o[1] = y; o[2] = z;
}
/* o = M a, o = M^T a */
static inline void m3_mul_v(double *o, const double *M, const double *a)
{
	double x = M[0] * a[0] + M[1] * a[1] + M[2] * a[2];
	double y = M[3] * a[0] + M[4] * a[1] + M[5] * a[2];
	double z = M[6] * a[0] + M[7] * a[1] + M[8] * a[2];
	o[0] = x; o[1] = y; o[2] = z;
}
static inline void m3t_mul_v(double *o, const double *M, const double *a)
{
	double x = M[0] * a[0] + M[3] * a[1] + M[6] * a[2];
	double y = M[1] * a[0] + M[4] * a[1] + M[7] * a[2];
	double z = M[2] * a[0] + M[5] * a[1] + M[8] * a[2];
	o[0] = x; o[1] = y; o[2] = z;
}
/* skew(a) b = a x b */
static inline void m3_skew(double *o, const double *a)
{
	o[0] = 0; o[1] = -a[2]; o[2] = a[1];
	o[3] = a[2]; o[4] = 0; o[5] = -a[0];
	o[6] = -a[1]; o[7] = a[0]; o[8] = 0;
}
static inline void m3_mul(double *o, const double *A, const double *B)
{
	double t[9];
	int i, j;
	for (i = 0; i < 3; i++)
		for (j = 0; j < 3; j++)
			t[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] +
			    A[3 * i + 2] * B[6 + j];
	memcpy(o, t, sizeof t);
}
/* o = A^T B */
static inline void m3t_mul(double *o, const double *A, const double *B)
{
	double t[9];
	int i, j;
	for (i = 0; i < 3; i++)
		for (j = 0; j < 3; j++)
			t[3 * i + j] = A[i] * B[j] + A[3 + i] * B[3 + j] +
			    A[6 + i] * B[6 + j];
	memcpy(o, t, sizeof t);
}
/* o = A B^T */
static inline void m3_mul_t(double *o, const double *A, const double *B)
{
	double t[9];
	int i, j;
	for (i = 0; i < 3; i++)
		for (j = 0; j < 3; j++)
			t[3 * i + j] = A[3 * i] * B[3 * j] +
			    A[3 * i + 1] * B[3 * j + 1] + A[3 * i + 2] * B[3 * j + 2];
	memcpy(o, t, sizeof t);
}
static inline void m3_identity(double *o)
{
	memset(o, 0, 9 * sizeof *o);
	o[0] = o[4] = o[8] = 1;
}

/* Rotation matrix of the unit quaternion p/|p| (Haug eq. 6.3.6:
 * A = (2 e0^2 - 1) I + 2 (e e^T + e0 skew(e))). */
static inline void mbd_quat_to_A(double *A, const double *p)
{
	double n2 = p[0] * p[0] + p[1] * p[1] + p[2] * p[2] + p[3] * p[3];
	double s = 2.0 / n2;
	double e0 = p[0], e1 = p[1], e2 = p[2], e3 = p[3];
	A[0] = 1 - s * (e2 * e2 + e3 * e3);
	A[1] = s * (e1 * e2 - e0 * e3);
	A[2] = s * (e1 * e3 + e0 * e2);
	A[3] = s * (e1 * e2 + e0 * e3);
	A[4] = 1 - s * (e1 * e1 + e3 * e3);
	A[5] = s * (e2 * e3 - e0 * e1);
	A[6] = s * (e1 * e3 - e0 * e2);
	A[7] = s * (e2 * e3 + e0 * e1);
	A[8] = 1 - s * (e1 * e1 + e2 * e2);
}
/* Unit quaternion of a rotation matrix (Shepperd's method), e0 >= 0. */
void mbd_A_to_quat(double *p, const double *A);
/* o = p (x) q, the quaternion product (o may be p or q): A(o) =
 * A(p) A(q) for unit p, q. */
void mbd_quat_mul(double *o, const double *p, const double *q);
/* p <- p * q(dpi'): a body-axes rotation by the vector dpi' (exact
 * exponential), renormalised. */
void mbd_quat_rotate(double *p, const double *dpi);
/* Rotation vector (axis * angle, |angle| <= pi) of a rotation matrix. */
void mbd_rot_log(double *th, const double *R);
/* Whether the symmetric 3 x 3 J (row-major) is the inertia tensor about
 * the centre of mass of some mass distribution: its principal moments
 * I1 <= I2 <= I3 are positive and I3 <= I1 + I2 (the triangle
 * inequality; equality is a plane lamina), to MBD_INERTIA_SLACK of the
 * trace.  0 if so, else -1 with the principal moments in ev (ascending;
 * ev may be NULL). */
int mbd_inertia_check(const double *J, double *ev);

#endif
