/*
 * mbd_sim.c — a run of a system on SUNDIALS IDA (BDF, variable order and
 * step): consistent initial conditions (mbd_ic.c), the GGL residual and
 * Jacobian (mbd_dae.c) with the KLU sparse or the dense direct solver,
 * stepping with IDA_ONE_STEP up to the stop time t_end and output rows
 * at the fixed output step interpolated with IDAGetDky (the steps are
 * never forced to the output times).  After every step the revolute
 * angles are unwrapped (a step turns a joint by far less than pi) and
 * the constraint violation is measured.  Every SUNDIALS call is checked;
 * IDA's own messages are captured, not printed.
 */
#include "mbd_int.h"

#include <float.h>
#include <stdio.h>
#include <stdlib.h>

#include <ida/ida.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunlinsol/sunlinsol_klu.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunmatrix/sunmatrix_sparse.h>

/* Output times k dt within this fraction of dt of t_end count as t_end. */
#define MBD_TOUT_SLACK 1e-9
/* Newton's convergence test: the estimated error of the iterate below
 * this fraction of the local error tolerance (IDASetNonlinConvCoef,
 * IDA's default 0.33).  The multipliers are judged by this test alone
 * (IDASetSuppressAlg).  It was 0.1 while the slider-crank's reaction
 * torque lost its power balance at 0.33 (1.8e-4 of the peak power);
 * with the engine as it is now the balance is 3.9e-5 at 0.33 and
 * 6.5e-5 at 0.1 (the check's own truncation error 4e-5), and on the
 * vehicle over the Belgian block 0.1 -> 0.33 gives 2041 -> 2311 steps
 * but 3779 -> 3385 residuals and solves, 37 -> 27 Jacobians, -8 % CPU,
 * the LCA loads against tolerances / 100 0.30 -> 0.36 % (smooth road
 * 0.63 -> 0.62 %; BENCHMARKS.md). */
#define MBD_NEWTON_COEF 0.33

/* A new Jacobian when cj = alpha_0 / h has changed by more than this
 * fraction since the last one (IDASetDeltaCjLSetup; IDA's default
 * 0.25).  A stale cj only slows Newton's contraction, and the turned
 * Jacobian (below) keeps the rest of the matrix fresh: on the vehicle
 * over the Belgian block 102 -> 44 set-ups for 23 % more residuals and
 * solves, 6 % fewer instructions in all (0.3: 61 set-ups, 0.5: 35 and
 * more Newton failures; BENCHMARKS.md). */
#define MBD_DCJ_LSETUP 0.4

/* KLU's ordering code for AMD (sunlinsol_klu.h: 0 AMD, 1 COLAMD, 2 natural) */
#define MBD_KLU_AMD 0

struct mbd_sim {
	mbd_system *s;
	mbd_opts o;
	mbd_dae *d;
	long n;
	SUNContext ctx;
	void *ida;
	N_Vector y, yp, id, wy, wyp;
	SUNMatrix A;
	SUNLinearSolver LS;
	size_t *idx, nch;
	double t0, tret;
	long k_out, n_out;
	double *unwrap;
	double *y0, *yp0, *inc, *csc;
	double *pjac;  /* 4 per body: Euler parameters at the last Jacobian */
	double *turn;  /* 13 per body: its turn since then (quaternion, matrix) */
	mbd_stats st;
	char idamsg[512];
};

static void
err_handler(int code, const char *module, const char *function, char *msg,
    void *data)
{
	mbd_sim *sim = data;

	(void)code;
	snprintf(sim->idamsg, sizeof sim->idamsg, "%s: %s: %s", module,
	    function, msg);
}

double
mbd_out_time(long k, double dt)
{
	double r = rint(1.0 / dt);

	/* dt = 1/r: k / r is the correctly rounded k dt (0.7, not
	 * 0.7000000000000001) */
	if (r >= 1 && r < 1e9 && fabs(1.0 / r - dt) <= 1e-15 * dt)
		return (double)k / r;
	return (double)k * dt;
}

static int
res_fn(realtype t, N_Vector yy, N_Vector yp, N_Vector rr, void *data)
{
	mbd_sim *sim = data;

	return mbd_dae_residual(sim->d, t, N_VGetArrayPointer(yy),
	    N_VGetArrayPointer(yp), N_VGetArrayPointer(rr));
}

/* w[k0..k1) = 1 / (rtol |y| + atol) */
static void
ewt_range(double *w, const double *y, long k0, long k1, double rtol,
    double atol)
{
	long k;

	for (k = k0; k < k1; k++)
		w[k] = 1 / (rtol * fabs(y[k]) + atol);
}

/* Error weights: 1 / (rtol |y| + atol) for positions and auxiliary
 * states, 1 / (rtol |y| + vatol_scale atol) for velocities (a position
 * error of atol in a mode of angular frequency w comes with a velocity
 * error of w atol: the scale is the frequency up to which the two are
 * judged alike);
 * for the multipliers lambda and mu, which only the Newton convergence
 * test sees (IDASetSuppressAlg), the same times the step size h.  A
 * Newton correction of an index-2 variable is O(1/h) times the
 * round-off of the residual (the iteration matrix is O(h^-2)
 * ill-conditioned), so unscaled weights would refuse to converge at
 * small steps; scaled by h they measure the multipliers by their effect
 * on the positions and velocities over the step (the scaling that
 * Hairer & Wanner's RADAU5 applies to the error of index-2 components;
 * Solving ODEs II, ch. VII). */
static int
ewt_fn(N_Vector yy, N_Vector ewt, void *data)
{
	mbd_sim *sim = data;
	const double *y = N_VGetArrayPointer(yy);
	double *w = N_VGetArrayPointer(ewt), h = 0;
	long k, ndiff = 13L * sim->s->nb, nalg = sim->n - sim->s->naux;
	long nq = 7L * sim->s->nb;
	double atv = sim->o.vatol_scale * sim->o.atol;

	if (IDAGetCurrentStep(sim->ida, &h) != IDA_SUCCESS)
		return -1;
	h = fabs(h);
	/* by ranges, without a test per entry (a step's cost) */
	ewt_range(w, y, 0, nq, sim->o.rtol, sim->o.atol);
	ewt_range(w, y, nq, ndiff, sim->o.rtol, atv);
	ewt_range(w, y, ndiff, nalg, sim->o.rtol, sim->o.atol);
	for (k = ndiff; k < nalg; k++)
		w[k] *= h;
	ewt_range(w, y, nalg, sim->n, sim->o.rtol, sim->o.atol);
	return 0;
}

/*
 * A Jacobian reused over later steps, turned with the bodies.  The
 * velocity coordinates of a body are in its own axes (w'), so its
 * columns and rows of the iteration matrix turn with it: a wheel
 * spinning at 21 rad/s made a Jacobian stale in 20 steps (45 degrees),
 * Newton's contraction fell to 0.7 and every stall cost a new Jacobian
 * and a step cut to a quarter.  For a body turned by D since the
 * Jacobian (p = p_J (x) D), a residual that is the same under that turn
 * (an axisymmetric wheel, loads through its axis and centre) satisfies
 * F(S y) = S_r F(y), with S turning the body's p by (x) D and its w' by
 * A(D)^T, S_r its p rows and rotational rows alike; so J(now) = S_r
 * J(then) S^-1 and the solve x = S J^-1 S_r^-1 b uses the old factors.
 * Bodies that barely turn get a turn near the identity; parts that are
 * not symmetric only leave what staleness there was.  Newton's
 * corrections still come from the exact residual, so the solution is
 * what it was without the turn (to the tolerances); only the number of
 * iterations and Jacobians changes (the vehicle: 3494 -> 2109
 * residuals, 98 -> 22 Jacobians, with the revolute's rows of
 * mbd_model.c, which keep a wheel's part of them still).  D comes from
 * the bodies' states of the last residual evaluation, which is the
 * current Newton iterate.
 */
static void
turn_rhs(void *data, double *b)
{
	mbd_sim *sim = data;
	int nb = sim->s->nb, k, i;

	for (k = 0; k < nb; k++) {
		const double *pj = sim->pjac + 4 * k;
		const double *p = mbd_dae_bstate(sim->d, k)->p;
		double c[4] = { pj[0], -pj[1], -pj[2], -pj[3] }, *D = sim->turn +
		    13 * k, *R = D + 4, n, u[3], *bp = b + mbd_iq(k) + 3,
		    *bw = b + mbd_iv(nb, k) + 3;
		mbd_quat_mul(D, c, p);
		n = sqrt(D[0] * D[0] + D[1] * D[1] + D[2] * D[2] + D[3] * D[3]);
		for (i = 0; i < 4; i++)
			D[i] /= n;
		mbd_quat_to_A(R, D);
		/* S_r^-1: p rows (x) conj(D), rotational rows A(D) */
		c[0] = D[0];
		for (i = 1; i < 4; i++)
			c[i] = -D[i];
		mbd_quat_mul(bp, bp, c);
		m3_mul_v(u, R, bw);
		v3_copy(bw, u);
	}
}

static void
turn_sol(void *data, double *x)
{
	mbd_sim *sim = data;
	int nb = sim->s->nb, k;

	for (k = 0; k < nb; k++) {
		const double *D = sim->turn + 13 * k, *R = D + 4;
		double u[3], *xp = x + mbd_iq(k) + 3, *xw = x + mbd_iv(nb, k) + 3;
		/* S: p (x) D, w' A(D)^T */
		mbd_quat_mul(xp, xp, D);
		m3t_mul_v(u, R, xw);
		v3_copy(xw, u);
	}
}

/* The Euler parameters of y as those of the last Jacobian. */
static void
set_pjac(mbd_sim *sim, const double *y)
{
	int k;

	for (k = 0; k < sim->s->nb; k++)
		memcpy(sim->pjac + 4 * k, y + mbd_iq(k) + 3, 4 * sizeof *sim->pjac);
}

static int
jac_fn(realtype t, realtype cj, N_Vector yy, N_Vector yp, N_Vector rr,
    SUNMatrix J, void *data, N_Vector t1, N_Vector t2, N_Vector t3)
{
	mbd_sim *sim = data;
	const double *y = N_VGetArrayPointer(yy), *ypd = N_VGetArrayPointer(yp);
	long n = sim->n, k, j;
	int rc = 0;

	(void)t1;
	(void)t2;
	(void)t3;
	if (sim->pjac)
		set_pjac(sim, y);
	if (sim->o.jacobian == MBD_JAC_FD) {
		/* increments sqrt(eps) max(1, |y|, |h y'|): IDA's own rule
		 * also takes 1/ewt = rtol |y| + atol as a floor, which at a
		 * settle's rtol 1e-3 moved a chassis 15 m down the road by 15 mm,
		 * far outside the linear range of 7e7 N/m bushings (the vehicle's
		 * first set-up failed) */
		double h = 0, srur = sqrt(DBL_EPSILON);
		if (IDAGetCurrentStep(sim->ida, &h) != IDA_SUCCESS)
			return -1;
		for (j = 0; j < n; j++) {
			double inc = srur * fmax(1, fmax(fabs(y[j]), fabs(h * ypd[j])));
			if (h * ypd[j] < 0)
				inc = -inc;
			sim->inc[j] = (y[j] + inc) - y[j];
		}
		rc = mbd_dae_jac_fd_csc(sim->d, t, cj, y, ypd,
		    N_VGetArrayPointer(rr), sim->inc, sim->csc, &sim->st.fd_res_evals);
	}
	if (sim->o.linsol == MBD_LS_KLU) {
		sunindextype *cp = SUNSparseMatrix_IndexPointers(J);
		sunindextype *ri = SUNSparseMatrix_IndexValues(J);
		const long *pc = mbd_dae_colptr(sim->d), *pr = mbd_dae_rowind(sim->d);
		long nnz = mbd_dae_nnz(sim->d);
		for (k = 0; k <= n; k++)
			cp[k] = (sunindextype)pc[k];
		for (k = 0; k < nnz; k++)
			ri[k] = (sunindextype)pr[k];
		if (sim->o.jacobian == MBD_JAC_FD) {
			memcpy(SUNSparseMatrix_Data(J), sim->csc,
			    (size_t)nnz * sizeof(double));
			return rc;
		}
		return mbd_dae_jac_csc(sim->d, t, cj, y, ypd,
		    SUNSparseMatrix_Data(J));
	}
	if (sim->o.jacobian == MBD_JAC_FD) {
		double *D = SUNDenseMatrix_Data(J);
		const long *pc = mbd_dae_colptr(sim->d), *pr = mbd_dae_rowind(sim->d);
		memset(D, 0, (size_t)n * (size_t)n * sizeof *D);
		for (j = 0; j < n; j++)
			for (k = pc[j]; k < pc[j + 1]; k++)
				D[j * n + pr[k]] = sim->csc[k];
		return rc;
	}
	return mbd_dae_jac_dense(sim->d, t, cj, y, ypd, SUNDenseMatrix_Data(J));
}

static int
sun_fail(mbd_sim *sim, rq_err *e, const char *what, int flag)
{
	char *name = IDAGetReturnFlagName(flag);
	int rc = rq_err_set(e, RQ_ECOMPUTE, "SUNDIALS: %s failed: %s%s%s", what,
	    name ? name : "?", sim->idamsg[0] ? ": " : "", sim->idamsg);

	free(name);
	return rc;
}

/* Angles unwrapped to the state in d. */
static void
update_unwrap(mbd_sim *sim)
{
	const mbd_system *s = sim->s;
	int j;

	for (j = 0; j < s->nj; j++) {
		double a = mbd_joint_angle(s, sim->d, j), dlt = a - sim->unwrap[j];
		dlt -= 2 * MBD_PI * floor((dlt + MBD_PI) / (2 * MBD_PI));
		sim->unwrap[j] += dlt;
	}
}

static void
track_violation(mbd_sim *sim, double t, const double *y)
{
	double phi, phiv;

	mbd_dae_violation(sim->d, t, y, &phi, &phiv);
	if (phi > sim->st.max_phi)
		sim->st.max_phi = phi;
	if (phiv > sim->st.max_phiv)
		sim->st.max_phiv = phiv;
}

int
mbd_sim_new(mbd_sim **out, mbd_system *s, const mbd_opts *o,
    const size_t *idx, size_t n, rq_err *e)
{
	mbd_sim *sim;
	double *q = NULL;
	int rc, flag, b, j;
	long k;

	*out = NULL;
	if (!(o->t_end > 0) || !(o->dt_out > 0) || !(o->rtol > 0) ||
	    !(o->atol > 0) || !(o->vatol_scale > 0) || o->max_order < 1 ||
	    o->max_order > 5 ||
	    !(o->h_max >= 0))
		return rq_err_set(e, RQ_EARG, "bad solver settings");
	if (!(sim = calloc(1, sizeof *sim)))
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	sim->s = s;
	sim->o = *o;
	sim->t0 = 0;
	sim->nch = n;
	if (!(sim->idx = malloc((n ? n : 1) * sizeof *idx)) ||
	    !(q = malloc(7 * ((size_t)s->nb + 1) * sizeof *q)) ||
	    !(sim->unwrap = calloc((size_t)s->nj + 1, sizeof *sim->unwrap))) {
		rc = rq_err_set(e, RQ_ENOMEM, "out of memory");
		goto fail;
	}
	memcpy(sim->idx, idx, n * sizeof *idx);
	for (b = 0; b < s->nb; b++) {
		v3_copy(q + 7 * b, s->body[b].r0);
		memcpy(q + 7 * b + 3, s->body[b].p0, 4 * sizeof(double));
	}
	if ((rc = mbd_ic_assemble(s, sim->t0, q, &sim->st.ic_iters,
	    &sim->st.ic_moved, e)) != RQ_OK)
		goto fail;
	if ((rc = mbd_dae_take(&sim->d, s, e)) != RQ_OK)
		goto fail;
	sim->n = mbd_dae_size(sim->d);
	sim->st.unknowns = sim->n;
	sim->st.jac_nnz = mbd_dae_nnz(sim->d);
	if (!(sim->y0 = malloc((size_t)sim->n * sizeof(double))) ||
	    !(sim->yp0 = malloc((size_t)sim->n * sizeof(double))) ||
	    !(sim->inc = malloc((size_t)sim->n * sizeof(double))) ||
	    !(sim->csc = malloc(((size_t)mbd_dae_nnz(sim->d) + 1) *
	    sizeof(double))) || (o->turn_jacobian &&
	    (!(sim->pjac = malloc(4 * ((size_t)s->nb + 1) * sizeof(double))) ||
	    !(sim->turn = malloc(13 * ((size_t)s->nb + 1) * sizeof(double)))))) {
		rc = rq_err_set(e, RQ_ENOMEM, "out of memory");
		goto fail;
	}
	if ((rc = mbd_ic_finish(s, sim->t0, q, sim->y0, sim->yp0, e)) != RQ_OK)
		goto fail;
	if (s->nu && (rc = mbd_dae_prune_user(sim->d, sim->t0, sim->y0,
	    sim->yp0, e)) != RQ_OK)
		goto fail;
	sim->st.jac_nnz = mbd_dae_nnz(sim->d);
	if (sim->pjac)
		set_pjac(sim, sim->y0);  /* IDA sets up before its first solve */
	free(q);
	q = NULL;
	mbd_dae_states(sim->d, sim->y0, sim->yp0);
	for (j = 0; j < s->nj; j++)
		sim->unwrap[j] = mbd_joint_angle(s, sim->d, j);
	track_violation(sim, sim->t0, sim->y0);
	sim->n_out = (long)floor((o->t_end - sim->t0) / o->dt_out +
	    MBD_TOUT_SLACK);

	/* SUNDIALS objects */
	if (SUNContext_Create(NULL, &sim->ctx) != 0) {
		rc = rq_err_set(e, RQ_ECOMPUTE, "SUNDIALS: SUNContext_Create "
		    "failed");
		goto fail;
	}
	sim->y = N_VNew_Serial(sim->n, sim->ctx);
	sim->yp = N_VNew_Serial(sim->n, sim->ctx);
	sim->id = N_VNew_Serial(sim->n, sim->ctx);
	sim->wy = N_VNew_Serial(sim->n, sim->ctx);
	sim->wyp = N_VNew_Serial(sim->n, sim->ctx);
	if (!sim->y || !sim->yp || !sim->id || !sim->wy || !sim->wyp) {
		rc = rq_err_set(e, RQ_ENOMEM, "SUNDIALS: N_VNew_Serial failed");
		goto fail;
	}
	mbd_nvec_fast(sim->y);   /* IDA clones its work vectors from y */
	mbd_nvec_fast(sim->yp);
	/* IDAGetDky's linear combination runs with the output vector's
	 * operations: the library's fallback (one N_VLinearSum per
	 * history vector) was 3 % of a vehicle run */
	mbd_nvec_fast(sim->wy);
	mbd_nvec_fast(sim->wyp);
	memcpy(N_VGetArrayPointer(sim->y), sim->y0, (size_t)sim->n *
	    sizeof(double));
	memcpy(N_VGetArrayPointer(sim->yp), sim->yp0, (size_t)sim->n *
	    sizeof(double));
	{
		double *id = N_VGetArrayPointer(sim->id);
		for (k = 0; k < sim->n; k++)
			id[k] = k < 13L * s->nb || k >= sim->n - s->naux ? 1.0 : 0.0;
	}
	if (!(sim->ida = IDACreate(sim->ctx))) {
		rc = rq_err_set(e, RQ_ECOMPUTE, "SUNDIALS: IDACreate failed");
		goto fail;
	}
#define CHECK(call, what) \
	do { \
		if ((flag = (call)) < 0) { \
			rc = sun_fail(sim, e, what, flag); \
			goto fail; \
		} \
	} while (0)
	CHECK(IDASetErrHandlerFn(sim->ida, err_handler, sim),
	    "IDASetErrHandlerFn");
	CHECK(IDAInit(sim->ida, res_fn, sim->t0, sim->y, sim->yp), "IDAInit");
	CHECK(IDAWFtolerances(sim->ida, ewt_fn), "IDAWFtolerances");
	CHECK(IDASetUserData(sim->ida, sim), "IDASetUserData");
	CHECK(IDASetId(sim->ida, sim->id), "IDASetId");
	CHECK(IDASetSuppressAlg(sim->ida, SUNTRUE), "IDASetSuppressAlg");
	CHECK(IDASetNonlinConvCoef(sim->ida, MBD_NEWTON_COEF),
	    "IDASetNonlinConvCoef");
	CHECK(IDASetMaxOrd(sim->ida, o->max_order), "IDASetMaxOrd");
	CHECK(IDASetDeltaCjLSetup(sim->ida, MBD_DCJ_LSETUP),
	    "IDASetDeltaCjLSetup");
	CHECK(IDASetStopTime(sim->ida, o->t_end), "IDASetStopTime");
	if (o->h_max > 0)
		CHECK(IDASetMaxStep(sim->ida, o->h_max), "IDASetMaxStep");
	if (o->linsol == MBD_LS_KLU) {
		sim->A = SUNSparseMatrix(sim->n, sim->n, mbd_dae_nnz(sim->d),
		    CSC_MAT, sim->ctx);
		if (!sim->A) {
			rc = rq_err_set(e, RQ_ENOMEM, "SUNDIALS: SUNSparseMatrix "
			    "failed");
			goto fail;
		}
		SUNLinearSolver kl = SUNLinSol_KLU(sim->y, sim->A, sim->ctx);
		/* AMD ordering without the block triangular form: the iteration
		 * matrix is one irreducible block, and AMD gives the least fill
		 * here (Andrews: nnz(L + U) 2984 against 4688 with the default
		 * COLAMD + BTF); mbd_ls's first set-up then picks AMD's variant
		 * (row transversal, dense threshold) of least fill */
		if (kl && SUNLinSol_KLUSetOrdering(kl, MBD_KLU_AMD) != SUNLS_SUCCESS) {
			SUNLinSolFree(kl);
			kl = NULL;
		}
		if (kl)
			SUNLinSol_KLUGetCommon(kl)->btf = 0;
		sim->LS = mbd_ls_new(kl, sim->n, 1, sim->ctx);
	} else {
		sim->A = SUNDenseMatrix(sim->n, sim->n, sim->ctx);
		if (!sim->A) {
			rc = rq_err_set(e, RQ_ENOMEM, "SUNDIALS: SUNDenseMatrix "
			    "failed");
			goto fail;
		}
		sim->LS = mbd_ls_new(SUNLinSol_Dense(sim->y, sim->A, sim->ctx),
		    sim->n, 0, sim->ctx);
	}
	if (!sim->LS) {
		rc = rq_err_set(e, RQ_ECOMPUTE, "SUNDIALS: creating the %s linear "
		    "solver failed", o->linsol == MBD_LS_KLU ? "KLU" : "dense");
		goto fail;
	}
	if (sim->pjac)
		mbd_ls_set_transform(sim->LS, turn_rhs, turn_sol, sim);
	CHECK(IDASetLinearSolver(sim->ida, sim->LS, sim->A),
	    "IDASetLinearSolver");
	CHECK(IDASetJacFn(sim->ida, jac_fn), "IDASetJacFn");
#undef CHECK
	sim->tret = sim->t0;
	*out = sim;
	return RQ_OK;
fail:
	free(q);
	mbd_sim_free(sim);
	return rc;
}

void
mbd_sim_free(mbd_sim *sim)
{
	if (!sim)
		return;

	if (sim->ida)
		IDAFree(&sim->ida);
	if (sim->LS)
		SUNLinSolFree(sim->LS);
	if (sim->A)
		SUNMatDestroy(sim->A);
	N_VDestroy(sim->y);
	N_VDestroy(sim->yp);
	N_VDestroy(sim->id);
	N_VDestroy(sim->wy);
	N_VDestroy(sim->wyp);
	if (sim->ctx)
		SUNContext_Free(&sim->ctx);
	mbd_dae_free(sim->d);
	free(sim->idx);
	free(sim->unwrap);
	free(sim->y0);
	free(sim->yp0);
	free(sim->inc);
	free(sim->csc);
	free(sim->pjac);
	free(sim->turn);
	free(sim);
}

int
mbd_sim_next(mbd_sim *sim, double *t, double *values, rq_err *e)
{
	double tk;
	const double *y, *yp;
	int flag;

	if (sim->k_out > sim->n_out)
		return 0;
	tk = sim->t0 + mbd_out_time(sim->k_out, sim->o.dt_out);
	if (tk > sim->o.t_end)
		tk = sim->o.t_end;
	if (sim->k_out == 0) {
		y = sim->y0;
		yp = sim->yp0;
	} else {
		while (sim->tret < tk) {
			sim->idamsg[0] = '\0';
			flag = IDASolve(sim->ida, sim->o.t_end, &sim->tret, sim->y,
			    sim->yp, IDA_ONE_STEP);
			if (flag < 0) {
				double tc = sim->tret;
				char *name = IDAGetReturnFlagName(flag);
				if (IDAGetCurrentTime(sim->ida, &tc) != IDA_SUCCESS)
					tc = sim->tret;
				rq_err_set(e, RQ_ECOMPUTE, "IDA failed at t = %.9g s: "
				    "%s%s%s", tc, name ? name : "?",
				    sim->idamsg[0] ? ": " : "", sim->idamsg);
				free(name);
				return RQ_ECOMPUTE;
			}
			mbd_dae_states(sim->d, N_VGetArrayPointer(sim->y), NULL);
			update_unwrap(sim);
			track_violation(sim, sim->tret, NULL);  /* those states */
			if (flag == IDA_TSTOP_RETURN && sim->tret < tk)
				tk = sim->tret;
		}
		if (!values)
			goto skip;
		if ((flag = IDAGetDky(sim->ida, tk, 0, sim->wy)) < 0 ||
		    (flag = IDAGetDky(sim->ida, tk, 1, sim->wyp)) < 0) {
			char *name = IDAGetReturnFlagName(flag);
			rq_err_set(e, RQ_ECOMPUTE, "IDAGetDky at t = %.9g s failed: "
			    "%s", tk, name ? name : "?");
			free(name);
			return RQ_ECOMPUTE;
		}
		y = N_VGetArrayPointer(sim->wy);
		yp = N_VGetArrayPointer(sim->wyp);
	}
	if (values)
		mbd_channels_eval(sim->s, sim->d, tk, y, yp, sim->unwrap,
		    sim->idx, sim->nch, values);
	if (sim->k_out > 0)
		track_violation(sim, tk, NULL);  /* the states the row set */
skip:
	*t = tk;
	sim->st.t = tk;
	sim->k_out++;
	return 1;
}

int
mbd_sim_body(const mbd_sim *sim, int b, mbd_ubody *out)
{
	if (b < 0 || b >= sim->s->nb)
		return RQ_EARG;
	/* mbd_channels_eval set the body states at the row */
	mbd_ubody_from(out, mbd_dae_bstate(sim->d, b));
	return RQ_OK;
}

void
mbd_sim_stats(const mbd_sim *sim, mbd_stats *st)
{
	long v;
	int k;
	double h;

	*st = sim->st;
	if (!sim->ida)
		return;
	if (IDAGetNumSteps(sim->ida, &v) == IDA_SUCCESS)
		st->steps = v;
	if (IDAGetNumResEvals(sim->ida, &v) == IDA_SUCCESS)
		st->res_evals = v;
	if (IDAGetNumJacEvals(sim->ida, &v) == IDA_SUCCESS)
		st->jac_evals = v;
	if (IDAGetNumLinSolvSetups(sim->ida, &v) == IDA_SUCCESS)
		st->lin_setups = v;
	if (IDAGetNumNonlinSolvIters(sim->ida, &v) == IDA_SUCCESS)
		st->newton_iters = v;
	if (IDAGetNumNonlinSolvConvFails(sim->ida, &v) == IDA_SUCCESS)
		st->newton_fails = v;
	if (IDAGetNumErrTestFails(sim->ida, &v) == IDA_SUCCESS)
		st->err_test_fails = v;
	if (IDAGetLastOrder(sim->ida, &k) == IDA_SUCCESS)
		st->last_order = k;
	if (IDAGetLastStep(sim->ida, &h) == IDA_SUCCESS)
		st->last_step = h;
}

int
mbd_sim_set_tol(mbd_sim *sim, double rtol, double atol, rq_err *e)
{
	if (!(rtol > 0) || !(atol > 0))
		return rq_err_set(e, RQ_EARG, "bad tolerances");
	sim->o.rtol = rtol;
	sim->o.atol = atol;
	return RQ_OK;
}
