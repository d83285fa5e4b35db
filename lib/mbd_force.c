/*
 * mbd_force.c — force elements and their analytic derivatives:
 *
 *   spring   translational spring-damper-actuator between two marker
 *            origins: tension f = k(l - l0) + c(l') + a(t), k and c
 *            linear or any function (tabulated curves for bump stops,
 *            piecewise dampers);
 *   bushing  6-DOF between markers I and J: per axis of J, force
 *            -k(x) - c(x') from the position x of I in J axes and
 *            torque -k(theta) - c(w_rel) from the rotation vector theta
 *            of the relative rotation (as ADAMS' BUSHING, with the exact
 *            logarithm instead of small-angle approximations);
 *   force / torque  at a marker, components f(t) in ground axes or in
 *            the marker's axes (follower), optional reaction marker.
 *
 * Q holds the generalised forces (force in ground axes, torque about the
 * CoM in body axes) on the bodies of markers i and j; dQdx, dQdv their
 * derivatives in the velocity coordinates (see mbd_int.h).  The
 * derivative of the logarithm of a rotation uses the inverse right and
 * left Jacobians of SO(3) (e.g. Chirikjian, Stochastic Models,
 * Information Theory, and Lie Groups, vol. 2, 2011, eq. 10.86).
 */
#include "mbd_int.h"

/* A spring shorter than this (m) has no direction: the state is refused
 * (a recoverable residual failure). */
#define MBD_SPRING_MIN_LEN 1e-12

typedef double mat3x12[3][12];

static void
x12_zero(mat3x12 M)
{
	memset(M, 0, sizeof(mat3x12));
}

/* M[:, c0..c0+3) += s X (3x3) */
static void
x12_blk(mat3x12 M, int c0, double s, const double *X)
{
	int a, b;

	for (a = 0; a < 3; a++)
		for (b = 0; b < 3; b++)
			M[a][c0 + b] += s * X[3 * a + b];
}

/* O = X (3x3) N (3x12); O may not alias N */
static void
x12_mul(mat3x12 O, const double *X, mat3x12 N)
{
	int a, c;

	for (a = 0; a < 3; a++)
		for (c = 0; c < 12; c++)
			O[a][c] = X[3 * a] * N[0][c] + X[3 * a + 1] * N[1][c] +
			    X[3 * a + 2] * N[2][c];
}

/* O += s X N */
static void
x12_muladd(mat3x12 O, double s, const double *X, mat3x12 N)
{
	mat3x12 T;
	int a, c;

	x12_mul(T, X, N);
	for (a = 0; a < 3; a++)
		for (c = 0; c < 12; c++)
			O[a][c] += s * T[a][c];
}

/* rows r0..r0+3 of K += s N */
static void
k_rows(double K[12][12], int r0, double s, mat3x12 N)
{
	int a, c;

	for (a = 0; a < 3; a++)
		for (c = 0; c < 12; c++)
			K[r0 + a][c] += s * N[a][c];
}

static void
m3_scaled_add(double *O, double s, const double *X)
{
	int k;

	for (k = 0; k < 9; k++)
		O[k] += s * X[k];
}

static void
m3_transpose_to(double *O, const double *A)
{
	int a, b;

	for (a = 0; a < 3; a++)
		for (b = 0; b < 3; b++)
			O[3 * a + b] = A[3 * b + a];
}

/* K[r0.., c0..] += s X (3x3) */
static void
blk_add(double (*K)[12], int r0, int c0, double s, const double *X)
{
	int a, b;

	for (a = 0; a < 3; a++)
		for (b = 0; b < 3; b++)
			K[r0 + a][c0 + b] += s * X[3 * a + b];
}

/* ---- spring ------------------------------------------------------------- */

/* The spherical primitive between a bushing's markers: phi and vel
 * alone by the residual's lean path unless the Jacobian is wanted (its
 * Phi_x, kv and ddt too); the same bits either way.  (A spring's
 * generalised forces take Phi_x in the residual too.) */
static void
prim_eval(const mbd_prim *sp, const mbd_bstate *bi, const mbd_bstate *bj,
    double t, int jac, mbd_prim_out *s)
{
	if (jac)
		mbd_prim_eval(sp, bi, bj, t, 1, s);
	else
		mbd_prim_apply(sp, bi, bj, t, 0, NULL, NULL, s->phi, s->vel);
}

static int
spring_eval(const mbd_force *f, const mbd_marker *mi, const mbd_marker *mj,
    const mbd_bstate *bi, const mbd_bstate *bj, double t, int jac,
    int want_pe, mbd_force_out *o)
{
	mbd_prim sp = { .kind = PR_SPH, .nrow = 3 };
	mbd_prim_out s;
	double len, n[3], ld, defl, fk[3], fc[3], fa[3], ften, D[12], dld[12];
	int a, b, k;

	v3_copy(sp.si, mi->s);
	v3_copy(sp.sj, mj->s);
	mbd_prim_eval(&sp, bi, bj, t, jac, &s);
	len = v3_norm(s.phi);
	if (!(len > MBD_SPRING_MIN_LEN))
		return 1;
	v3_scale(n, 1 / len, s.phi);
	ld = v3_dot(n, s.vel);
	defl = len - f->len0;
	mbd_fn_eval(&f->k[0], defl, fk);
	mbd_fn_eval(&f->c[0], ld, fc);
	mbd_fn_eval(&f->act, t, fa);
	ften = fk[0] + fc[0] + fa[0];
	if (f->map) {
		double fm[3];
		mbd_map_eval(f->map, len, ld, fm);
		ften += fm[0];
		fk[1] += fm[1];
		fc[1] += fm[2];
	}
	for (b = 0; b < 12; b++) {
		D[b] = 0;
		for (k = 0; k < 3; k++)
			D[b] += n[k] * s.jac[k][b];
		o->Q[b] = -ften * D[b];
	}
	o->pe = want_pe ? mbd_fn_integral(&f->k[0], defl) : 0;
	o->val[0] = ften;
	o->val[1] = defl;
	o->val[2] = len;
	o->val[3] = ld;
	if (!jac)
		return 0;
	/* dl'/dx = d'^T (I - n n^T) jac / l + n^T kv */
	for (b = 0; b < 12; b++) {
		dld[b] = 0;
		for (k = 0; k < 3; k++)
			dld[b] += (s.vel[k] - ld * n[k]) * s.jac[k][b] / len +
			    n[k] * s.kv[k][b];
	}
	memset(o->dQdx, 0, sizeof o->dQdx);
	mbd_prim_kw(&sp, bi, bj, t, n, o->dQdx);
	for (a = 0; a < 12; a++)
		for (b = 0; b < 12; b++) {
			double pj = 0;
			for (k = 0; k < 3; k++)
				pj += s.jac[k][a] * s.jac[k][b];
			pj -= D[a] * D[b];
			o->dQdx[a][b] = -ften * (o->dQdx[a][b] + pj / len) -
			    D[a] * (fk[1] * D[b] + fc[1] * dld[b]);
			o->dQdv[a][b] = -fc[1] * D[a] * D[b];
		}
	return 0;
}

/* ---- bushing ------------------------------------------------------------ */

/* Inverse right Jacobian of SO(3) at th (the left one is its transpose):
 * I + skew(th)/2 + beta skew(th)^2. */
static void
so3_jr_inv(double *Jr, const double *th)
{
	double a = v3_norm(th), S[9], S2[9], beta;

	/* beta = 1/a^2 - (1 + cos a) / (2 a sin a), by its series below 1e-3
	 * (truncation < 1e-15) */
	beta = a > 1e-3 ? 1 / (a * a) - (1 + cos(a)) / (2 * a * sin(a)) :
	    1.0 / 12 + a * a / 720;
	m3_skew(S, th);
	m3_mul(S2, S, S);
	m3_identity(Jr);
	m3_scaled_add(Jr, 0.5, S);
	m3_scaled_add(Jr, beta, S2);
}

/* rows of M scaled: M[a][:] *= -s[a] */
static void
x12_rowscale_neg(mat3x12 O, const double *s, mat3x12 M)
{
	int a, c;

	for (a = 0; a < 3; a++)
		for (c = 0; c < 12; c++)
			O[a][c] -= s[a] * M[a][c];
}

static void
bushing_eval(const mbd_force *f, const mbd_marker *mi, const mbd_marker *mj,
    const mbd_bstate *bi, const mbd_bstate *bj, double t, int jac,
    int want_pe, mbd_force_out *o)
{
	mbd_prim sp = { .kind = PR_SPH, .nrow = 3 };
	mbd_prim_out s;
	double AI[9], AJ[9], R[9], d[3], x[3], th[3], z[3], xd[3], dw[3];
	double wrel[3], FJ[3], TJ[3], F[3], T[3], sI[3], e[3], y[3], u[3];
	double kx[6][3], cx[6][3], M[9], X[9], Jr[9], S1[9], S2[9];
	double kp[3], cp[3], kpr[3], cpr[3];
	mat3x12 dd, ddd, dx, dxd, dxv, dth, dwr, dwv, dz, dF, dT, dFv, dTv;
	mat3x12 N, de;
	int a, b;

	/* s.phi = P_J - P_I = -d, with columns (i, j) */
	v3_copy(sp.si, mi->s);
	v3_copy(sp.sj, mj->s);
	prim_eval(&sp, bi, bj, t, jac, &s);
	m3_mul(AI, bi->A, mi->C);
	m3_mul(AJ, bj->A, mj->C);
	v3_scale(d, -1, s.phi);
	m3t_mul_v(x, AJ, d);
	m3t_mul(R, AJ, AI);
	mbd_rot_log(th, R);
	/* x' = A_J^T z, z = d' - w_j x d */
	v3_cross(y, bj->wg, d);
	for (a = 0; a < 3; a++)
		z[a] = -s.vel[a] - y[a];
	m3t_mul_v(xd, AJ, z);
	v3_sub(dw, bi->wg, bj->wg);
	m3t_mul_v(wrel, AJ, dw);
	for (a = 0; a < 3; a++) {
		mbd_fn_eval(&f->k[a], x[a], kx[a]);
		mbd_fn_eval(&f->c[a], xd[a], cx[a]);
		mbd_fn_eval(&f->k[3 + a], th[a], kx[3 + a]);
		mbd_fn_eval(&f->c[3 + a], wrel[a], cx[3 + a]);
		FJ[a] = -kx[a][0] - cx[a][0];
		TJ[a] = -kx[3 + a][0] - cx[3 + a][0];
		kp[a] = kx[a][1];
		cp[a] = cx[a][1];
		kpr[a] = kx[3 + a][1];
		cpr[a] = cx[3 + a][1];
	}
	m3_mul_v(F, AJ, FJ);
	m3_mul_v(T, AJ, TJ);
	m3_mul_v(sI, bi->A, mi->s);
	v3_add(e, bi->r, sI);
	v3_sub(e, e, bj->r);
	/* Q_i = (F, A_i^T (s_I x F + T)), Q_j = (-F, A_j^T (-e x F - T)) */
	v3_cross(y, sI, F);
	v3_add(y, y, T);
	v3_copy(o->Q, F);
	m3t_mul_v(o->Q + 3, bi->A, y);
	v3_scale(o->Q + 6, -1, F);
	v3_cross(u, e, F);
	v3_add(u, u, T);
	v3_scale(u, -1, u);
	m3t_mul_v(o->Q + 9, bj->A, u);
	o->pe = 0;
	for (a = 0; want_pe && a < 6; a++)
		o->pe += mbd_fn_integral(&f->k[a], a < 3 ? x[a] : th[a - 3]);
	v3_copy(o->val, F);
	v3_copy(o->val + 3, T);
	v3_copy(o->val + 6, x);
	v3_copy(o->val + 9, th);
	if (!jac)
		return;

	for (a = 0; a < 3; a++)
		for (b = 0; b < 12; b++) {
			dd[a][b] = -s.jac[a][b];   /* dd/dX = dd'/dV */
			ddd[a][b] = -s.kv[a][b];   /* dd'/dX */
		}
	/* dx = A_J^T dd + skew(x) C_J^T [pi_j] */
	m3_transpose_to(M, AJ);
	x12_mul(dx, M, dd);
	m3_skew(S1, x);
	m3_mul_t(X, S1, mj->C);
	x12_blk(dx, 9, 1, X);
	/* dth = Jr^-1 C_I^T [pi_i] - Jr^-T C_J^T [pi_j] */
	x12_zero(dth);
	so3_jr_inv(Jr, th);
	m3_mul_t(X, Jr, mi->C);
	x12_blk(dth, 3, 1, X);
	m3_transpose_to(S2, mj->C);
	m3t_mul(X, Jr, S2);
	x12_blk(dth, 9, -1, X);
	/* dz = ddd - skew(d) skew(w_j) A_j [pi_j] - skew(w_j) dd */
	memcpy(dz, ddd, sizeof dz);
	m3_skew(S1, d);
	m3_skew(S2, bj->wg);
	m3_mul(X, S1, S2);
	m3_mul(X, X, bj->A);
	x12_blk(dz, 9, -1, X);
	x12_muladd(dz, -1, S2, dd);
	/* dxd = skew(A_J^T z) C_J^T [pi_j] + A_J^T dz */
	m3_transpose_to(M, AJ);
	x12_mul(dxd, M, dz);
	m3t_mul_v(u, AJ, z);
	m3_skew(S1, u);
	m3_mul_t(X, S1, mj->C);
	x12_blk(dxd, 9, 1, X);
	/* dxv = A_J^T (dd + skew(d) A_j [w_j]) */
	memcpy(N, dd, sizeof N);
	m3_skew(S1, d);
	m3_mul(X, S1, bj->A);
	x12_blk(N, 9, 1, X);
	x12_mul(dxv, M, N);
	/* dwr = skew(wrel) C_J^T [pi_j] + A_J^T (-skew(w_i) A_i [pi_i] +
	 * skew(w_j) A_j [pi_j]); dwv = A_J^T (A_i [w_i] - A_j [w_j]) */
	x12_zero(N);
	m3_skew(S1, bi->wg);
	m3_mul(X, S1, bi->A);
	x12_blk(N, 3, -1, X);
	m3_skew(S1, bj->wg);
	m3_mul(X, S1, bj->A);
	x12_blk(N, 9, 1, X);
	x12_mul(dwr, M, N);
	m3_skew(S1, wrel);
	m3_mul_t(X, S1, mj->C);
	x12_blk(dwr, 9, 1, X);
	x12_zero(N);
	x12_blk(N, 3, 1, bi->A);
	x12_blk(N, 9, -1, bj->A);
	x12_mul(dwv, M, N);
	/* force and torque in J axes, then in ground axes */
	x12_zero(N);
	x12_rowscale_neg(N, kp, dx);
	x12_rowscale_neg(N, cp, dxd);
	x12_mul(dF, AJ, N);
	m3_skew(S1, F);
	m3_mul(X, S1, bj->A);
	x12_blk(dF, 9, -1, X);
	x12_zero(N);
	x12_rowscale_neg(N, cp, dxv);
	x12_mul(dFv, AJ, N);
	x12_zero(N);
	x12_rowscale_neg(N, kpr, dth);
	x12_rowscale_neg(N, cpr, dwr);
	x12_mul(dT, AJ, N);
	m3_skew(S1, T);
	m3_mul(X, S1, bj->A);
	x12_blk(dT, 9, -1, X);
	x12_zero(N);
	x12_rowscale_neg(N, cpr, dwv);
	x12_mul(dTv, AJ, N);

	memset(o->dQdx, 0, sizeof o->dQdx);
	memset(o->dQdv, 0, sizeof o->dQdv);
	k_rows(o->dQdx, 0, 1, dF);
	k_rows(o->dQdv, 0, 1, dFv);
	k_rows(o->dQdx, 6, -1, dF);
	k_rows(o->dQdv, 6, -1, dFv);
	/* rotation rows of i */
	m3_transpose_to(M, bi->A);
	v3_cross(y, sI, F);
	v3_add(y, y, T);
	m3t_mul_v(u, bi->A, y);
	m3_skew(S1, u);
	blk_add(o->dQdx, 3, 3, 1, S1);
	memcpy(N, dT, sizeof N);
	m3_skew(S1, sI);
	x12_muladd(N, 1, S1, dF);
	m3_skew(S2, F);
	m3_mul(X, S2, S1);
	m3_mul(X, X, bi->A);
	x12_blk(N, 3, 1, X);
	x12_mul(dz, M, N);
	k_rows(o->dQdx, 3, 1, dz);
	memcpy(N, dTv, sizeof N);
	x12_muladd(N, 1, S1, dFv);
	x12_mul(dz, M, N);
	k_rows(o->dQdv, 3, 1, dz);
	/* rotation rows of j */
	m3_transpose_to(M, bj->A);
	v3_cross(y, e, F);
	v3_add(y, y, T);
	v3_scale(y, -1, y);
	m3t_mul_v(u, bj->A, y);
	m3_skew(S1, u);
	blk_add(o->dQdx, 9, 9, 1, S1);
	x12_zero(de);
	for (a = 0; a < 3; a++) {
		de[a][a] = 1;
		de[a][6 + a] = -1;
	}
	m3_skew(S1, sI);
	m3_mul(X, S1, bi->A);
	x12_blk(de, 3, -1, X);
	x12_zero(N);
	m3_skew(S2, F);
	x12_muladd(N, 1, S2, de);
	m3_skew(S1, e);
	x12_muladd(N, -1, S1, dF);
	for (a = 0; a < 3; a++)
		for (b = 0; b < 12; b++)
			N[a][b] -= dT[a][b];
	x12_mul(dz, M, N);
	k_rows(o->dQdx, 9, 1, dz);
	x12_zero(N);
	x12_muladd(N, -1, S1, dFv);
	for (a = 0; a < 3; a++)
		for (b = 0; b < 12; b++)
			N[a][b] -= dTv[a][b];
	x12_mul(dz, M, N);
	k_rows(o->dQdv, 9, 1, dz);
}

/* ---- point force and torque ------------------------------------------- */

static void
load_eval(const mbd_force *f, const mbd_marker *mi, const mbd_marker *mj,
    const mbd_bstate *bi, const mbd_bstate *bj, double t, int jac,
    mbd_force_out *o)
{
	double fv[3], Fb[3], F[3], u[3], U[9], S[9], M[9], X[9], tmp[3];
	int a, torque = f->type == FT_TORQUE, follower = f->follower;

	for (a = 0; a < 3; a++) {
		double v[3];
		mbd_fn_eval(&f->comp[a], t, v);
		fv[a] = v[0];
	}
	if (follower) {
		m3_mul_v(Fb, mi->C, fv);   /* body-i axes */
		m3_mul_v(F, bi->A, Fb);    /* ground axes */
	} else {
		v3_copy(F, fv);
		m3t_mul_v(Fb, bi->A, F);
	}
	memset(o->Q, 0, sizeof o->Q);
	o->pe = 0;
	v3_copy(o->val, F);
	if (torque) {
		v3_copy(o->Q + 3, Fb);
	} else {
		v3_copy(o->Q, F);
		v3_cross(o->Q + 3, mi->s, Fb);
	}
	if (mj) {
		m3t_mul_v(u, bj->A, F);  /* F in body-j axes */
		if (torque) {
			v3_scale(o->Q + 9, -1, u);
		} else {
			v3_scale(o->Q + 6, -1, F);
			v3_cross(tmp, mj->s, u);
			v3_scale(o->Q + 9, -1, tmp);
		}
	}
	if (!jac)
		return;
	memset(o->dQdx, 0, sizeof o->dQdx);
	memset(o->dQdv, 0, sizeof o->dQdv);
	m3_skew(U, Fb);
	if (follower) {
		/* F = A_i Fb: dF/dpi_i' = -A_i skew(Fb) */
		m3_mul(M, bi->A, U);
		if (!torque)
			blk_add(o->dQdx, 0, 3, -1, M);
	} else {
		/* Fb = A_i^T F: dFb/dpi_i' = skew(Fb) */
		if (torque) {
			blk_add(o->dQdx, 3, 3, 1, U);
		} else {
			m3_skew(S, mi->s);
			m3_mul(X, S, U);
			blk_add(o->dQdx, 3, 3, 1, X);
		}
	}
	if (!mj)
		return;
	/* reaction on j: -F (at the J origin), torque -A_j^T F or -s_J' x A_j^T F */
	m3_skew(U, u);
	if (torque) {
		blk_add(o->dQdx, 9, 9, -1, U);
	} else {
		m3_skew(S, mj->s);
		m3_mul(X, S, U);
		blk_add(o->dQdx, 9, 9, -1, X);
	}
	if (follower) {
		/* F depends on pi_i': d(-F)/dpi_i' = A_i skew(Fb); d(A_j^T F) =
		 * -A_j^T A_i skew(Fb) */
		m3_skew(U, Fb);
		m3_mul(M, bi->A, U);
		m3t_mul(X, bj->A, M);
		if (torque) {
			blk_add(o->dQdx, 9, 3, 1, X);
		} else {
			blk_add(o->dQdx, 6, 3, 1, M);
			m3_skew(S, mj->s);
			m3_mul(X, S, X);
			blk_add(o->dQdx, 9, 3, 1, X);
		}
	}
}

int
mbd_force_eval(const mbd_system *s, const mbd_force *f, const mbd_bstate *bi,
    const mbd_bstate *bj, double t, int jac, mbd_force_out *o)
{
	const mbd_marker *mi = &s->mk[f->mi];
	const mbd_marker *mj = f->mj >= 0 ? &s->mk[f->mj] : NULL;

	switch (f->type) {
	case FT_SPRING:
		return spring_eval(f, mi, mj, bi, bj, t, jac & MBD_FE_JAC,
		    jac & MBD_FE_PE, o);
	case FT_BUSHING:
		bushing_eval(f, mi, mj, bi, bj, t, jac & MBD_FE_JAC,
		    jac & MBD_FE_PE, o);
		return 0;
	default:
		load_eval(f, mi, mj, bi, bj, t, jac & MBD_FE_JAC, o);
		return 0;
	}
}
