/*
 * mbd_dae.c — the stabilised index-2 (GGL) residual of mbd.h and its
 * Jacobian dF/dy + cj dF/dy'.
 *
 * Layout of y (nb bodies, nk kept constraint rows): per body q = (r, p)
 * (7), then per body (v, w') (6), then lambda (nk), mu (nk), mu_N (nb).
 * Rows of F: kinematic (7 per body), dynamic (6 per body), velocity
 * constraints (nk, paired with lambda), position constraints (nk, with
 * mu), Euler-parameter normalisation (nb, with mu_N), then the
 * auxiliary states s of the user elements (naux, differential: rows
 * s' - sdot, mbd_user.c).
 *
 * The Jacobian is assembled from element blocks in the velocity
 * coordinates x = (r, pi') and mapped to q = (r, p) with the chain rule
 * dpi' = L(p) dp, L = 2 G(p) / |p|^2 (A depends on p/|p| only; G as in
 * Haug eq. 6.3.18), and rows of p' with T(p) = G(p)^T / 2 (p' = T w').
 * Plan once, execute many: a first pass in pattern mode records the
 * (row, column) of every addition; they are sorted into a CSC structure
 * and each addition gets its slot, so that a numeric pass replays the
 * same sequence of additions straight into the KLU matrix (or into a
 * dense array).  No addition depends on the values, so the sequence is
 * fixed.  Blocks are written whole; entries that vanish identically
 * (zero at two random states) are then dropped from the structure and
 * their additions go nowhere: for Andrews' mechanism 1888 of 4068.
 */
#include "mbd_int.h"

#include <float.h>
#include <stdlib.h>

enum { JM_PATTERN, JM_CSC, JM_DENSE };

/* d->keep of an entry: not from a user element's block (0); from one
 * that mbd_dae_prune_user may prune at the run's initial state; from a
 * one-body element, kept whole.  The pruning is by value: a tire at rest
 * on the flat extension of the road before the grid does not depend on
 * its longitudinal position there, but does on the grid. */
enum { KEEP_NONE, KEEP_PRUNE, KEEP_WHOLE };

/* mbd_dae_prune_user: the second state is this relative distance from
 * the given one. */
#define MBD_PRUNE_NEAR 1e-3

struct mbd_dae {
	const mbd_system *s;
	int nb, nk, naux;
	long n, iaux;                /* size, index of the first aux state */
	double *sdot;                /* naux */
	double *uout;                /* outputs of one user element */
	int uout_for;                /* its index, or -1 */
	unsigned long gen, uout_gen; /* state generation, of the cache */
	char *keep;                  /* pattern: entries of user blocks */
	char *tkeep;                 /* per triplet, pattern pass */
	int in_user;
	mbd_bstate *bs;
	mbd_bstate ground;
	double *Ql, *Qm, *Qf;        /* 6 per body */
	/* Jacobian plan */
	long nnz, *colptr, *rowind;
	long nadd, *slot;
	long *tr, *tc, ntrip, captrip;
	int mode, oom;
	long cursor;
	double *out;                 /* CSC values or dense array */
	/* what the plan was made for (mbd_dae_take) */
	int sig[6];
	/* colouring for the FD Jacobian */
	int ncolor;
	int *color;
	double *yw, *ypw, *Fw;
};

/* ---- state ---------------------------------------------------------------- */

static void
state_from(mbd_bstate *b, const double *q, const double *vw, const double *vwd)
{
	v3_copy(b->r, q);
	memcpy(b->p, q + 3, 4 * sizeof(double));
	b->pn2 = b->p[0] * b->p[0] + b->p[1] * b->p[1] + b->p[2] * b->p[2] +
	    b->p[3] * b->p[3];
	mbd_quat_to_A(b->A, b->p);
	v3_copy(b->v, vw);
	v3_copy(b->w, vw + 3);
	m3_mul_v(b->wg, b->A, b->w);
	if (vwd) {
		v3_copy(b->vd, vwd);
		v3_copy(b->wd, vwd + 3);
	} else {
		memset(b->vd, 0, sizeof b->vd);
		memset(b->wd, 0, sizeof b->wd);
	}
}

void
mbd_dae_states(mbd_dae *d, const double *y, const double *yp)
{
	int b;

	d->gen++;
	for (b = 0; b < d->nb; b++)
		state_from(&d->bs[b], y + mbd_iq(b), y + mbd_iv(d->nb, b),
		    yp ? yp + mbd_iv(d->nb, b) : NULL);
}

const double *
mbd_dae_user_out(mbd_dae *d, int u, double t, const double *y)
{
	const mbd_user *us = &d->s->us[u];
	const mbd_bstate *st[MBD_USER_MAXB];
	double Q[6 * MBD_USER_MAXB], sd[MBD_USER_MAXAUX];
	int b;

	if (d->uout_for == u && d->uout_gen == d->gen)
		return d->uout;
	for (b = 0; b < us->nbody; b++)
		st[b] = &d->bs[us->body[b]];
	for (b = 0; b < us->nout; b++)
		d->uout[b] = NAN;
	if (mbd_user_eval(us, t, st, y + d->iaux + us->aux0, Q, sd, d->uout))
		for (b = 0; b < us->nout; b++)
			d->uout[b] = NAN;
	d->uout_for = u;
	d->uout_gen = d->gen;
	return d->uout;
}

const mbd_bstate *
mbd_dae_bstate(const mbd_dae *d, int b)
{
	return b < 0 ? &d->ground : &d->bs[b];
}

long
mbd_dae_size(const mbd_dae *d)
{
	return d->n;
}

/* ---- residual ------------------------------------------------------------- */

static void
acc6(double *Q, int b, const double *row, int off, double w)
{
	int k;

	if (b < 0)
		return;
	for (k = 0; k < 6; k++)
		Q[6 * b + k] += w * row[off + k];
}

/* G(p)^T w (4) */
static void
gt_mul(double *o, const double *p, const double *w)
{
	o[0] = -(p[1] * w[0] + p[2] * w[1] + p[3] * w[2]);
	o[1] = p[0] * w[0] - p[3] * w[1] + p[2] * w[2];
	o[2] = p[3] * w[0] + p[0] * w[1] - p[1] * w[2];
	o[3] = -p[2] * w[0] + p[1] * w[1] + p[0] * w[2];
}

/* The constraint and force terms of the residual: fills the constraint
 * rows of F (if F) and the generalised forces Ql, Qm, Qf.  Returns 0 or
 * 1 (a singular element). */
static int
accumulate(mbd_dae *d, double t, const double *y, double *F)
{
	const mbd_system *s = d->s;
	int j, p, r, b, rc = 0;
	size_t nq = 6 * (size_t)d->nb;

	memset(d->Ql, 0, nq * sizeof(double));
	memset(d->Qm, 0, nq * sizeof(double));
	memset(d->Qf, 0, nq * sizeof(double));
	for (p = 0; p < s->npr; p++) {
		const mbd_prim *pr = &s->pr[p];
		double w[2][3] = { { 0, 0, 0 }, { 0, 0, 0 } }, g[2][12], phi[3];
		double vel[3];
		memset(g, 0, sizeof g);
		for (r = 0; r < pr->nrow; r++) {
			int k = s->kept[pr->row + r];
			if (k < 0)
				continue;
			w[0][r] = y[mbd_il(d->nb, k)];
			w[1][r] = y[mbd_imu(d->nb, d->nk, k)];
		}
		mbd_prim_apply(pr, mbd_dae_bstate(d, pr->bi),
		    mbd_dae_bstate(d, pr->bj), t, 2, (const double (*)[3])w, g,
		    phi, vel);
		if (F)
			for (r = 0; r < pr->nrow; r++) {
				int k = s->kept[pr->row + r];
				if (k < 0)
					continue;
				F[mbd_il(d->nb, k)] = vel[r];
				F[mbd_imu(d->nb, d->nk, k)] = phi[r];
			}
		acc6(d->Ql, pr->bi, g[0], 0, 1);
		acc6(d->Ql, pr->bj, g[0], 6, 1);
		acc6(d->Qm, pr->bi, g[1], 0, 1);
		acc6(d->Qm, pr->bj, g[1], 6, 1);
	}
	for (j = 0; j < s->nf; j++) {
		const mbd_force *f = &s->fe[j];
		int bi = s->mk[f->mi].body, bj = f->mj >= 0 ? s->mk[f->mj].body :
		    MBD_GROUND;
		mbd_force_out o;
		if (mbd_force_eval(s, f, mbd_dae_bstate(d, bi),
		    mbd_dae_bstate(d, bj), t, 0, &o) != 0) {
			rc = 1;
			continue;
		}
		acc6(d->Qf, bi, o.Q, 0, 1);
		acc6(d->Qf, bj, o.Q, 6, 1);
	}
	for (b = 0; b < d->nb; b++) {
		double m = s->body[b].m;
		v3_axpy(d->Qf + 6 * b, m, s->g);
	}
	if (s->nu && mbd_dae_user_apply(s, d->bs, &d->ground, t, y + d->iaux,
	    d->Qf, d->sdot) != 0)
		rc = 1;
	return rc;
}

int
mbd_dae_residual(mbd_dae *d, double t, const double *y, const double *yp,
    double *F)
{
	const mbd_system *s = d->s;
	int b, rc;
	long i;

	mbd_dae_states(d, y, yp);
	rc = accumulate(d, t, y, F);
	for (b = 0; b < d->nb; b++) {
		const mbd_bstate *st = &d->bs[b];
		const double *J = s->body[b].J, *qd = yp + mbd_iq(b);
		const double *Qm = d->Qm + 6 * b, *Ql = d->Ql + 6 * b,
		    *Qf = d->Qf + 6 * b;
		double *Fq = F + mbd_iq(b), *Fv = F + mbd_iv(d->nb, b);
		double weff[3], gt[4], Jw[3], gyro[3], Jwd[3];
		double muN = y[mbd_imun(d->nb, d->nk, b)];
		int k;

		for (k = 0; k < 3; k++) {
			Fq[k] = qd[k] - st->v[k] + Qm[k];
			weff[k] = st->w[k] - Qm[3 + k];
		}
		gt_mul(gt, st->p, weff);
		for (k = 0; k < 4; k++)
			Fq[3 + k] = qd[3 + k] - 0.5 * gt[k] + st->p[k] * muN;
		m3_mul_v(Jw, J, st->w);
		v3_cross(gyro, st->w, Jw);
		m3_mul_v(Jwd, J, st->wd);
		for (k = 0; k < 3; k++) {
			Fv[k] = s->body[b].m * st->vd[k] + Ql[k] - Qf[k];
			Fv[3 + k] = Jwd[k] + gyro[k] + Ql[3 + k] - Qf[3 + k];
		}
		F[mbd_imun(d->nb, d->nk, b)] = 0.5 * (st->pn2 - 1);
	}
	for (i = 0; i < d->naux; i++)
		F[d->iaux + i] = yp[d->iaux + i] - d->sdot[i];
	for (i = 0; i < d->n; i++)
		if (!isfinite(F[i]))
			return 1;
	return rc;
}

/* ---- Jacobian assembly ---------------------------------------------------- */

static void jadd_other(mbd_dae *d, long r, long c, double v);

/* Adds v at (r, c): into the CSC slot of this addition (the plan's
 * order), or the pattern's triplets, or the dense array.  Inline for the
 * CSC case, a set-up's million additions. */
static inline void
jadd(mbd_dae *d, long r, long c, double v)
{
	if (d->mode == JM_CSC) {
		long k = d->slot[d->cursor++];
		if (k >= 0)
			d->out[k] += v;
	} else {
		jadd_other(d, r, c, v);
	}
}

static void
jadd_other(mbd_dae *d, long r, long c, double v)
{
	switch (d->mode) {
	case JM_PATTERN:
		if (d->ntrip == d->captrip) {
			long nc = d->captrip ? 2 * d->captrip : 4096;
			long *a = realloc(d->tr, (size_t)nc * sizeof *a);
			long *b = a ? realloc(d->tc, (size_t)nc * sizeof *b) : NULL;
			char *f = b ? realloc(d->tkeep, (size_t)nc) : NULL;
			if (a)
				d->tr = a;
			if (b)
				d->tc = b;
			if (!a || !b || !f) {
				d->oom = 1;
				return;
			}
			d->tkeep = f;
			d->captrip = nc;
		}
		d->tr[d->ntrip] = r;
		d->tc[d->ntrip] = c;
		d->tkeep[d->ntrip] = (char)d->in_user;
		d->ntrip++;
		break;
	default:        /* JM_DENSE */
		d->out[c * d->n + r] += v;
	}
}

/* L(p) = 2 G(p) / |p|^2 (3x4, row-major) and T(p) = G(p)^T / 2 (4x3) */
static void
lmat(double *L, const mbd_bstate *b)
{
	const double *p = b->p;
	double s = 2.0 / b->pn2;
	double G[12] = { -p[1], p[0], p[3], -p[2],
			 -p[2], -p[3], p[0], p[1],
			 -p[3], p[2], -p[1], p[0] };
	int k;

	for (k = 0; k < 12; k++)
		L[k] = s * G[k];
}

static void
tmat(double *T, const mbd_bstate *b)
{
	const double *p = b->p;
	double G[12] = { -p[1], p[0], p[3], -p[2],
			 -p[2], -p[3], p[0], p[1],
			 -p[3], p[2], -p[1], p[0] };
	int a, c;

	for (a = 0; a < 4; a++)
		for (c = 0; c < 3; c++)
			T[3 * a + c] = 0.5 * G[4 * c + a];
}

/* A 6 x 6 block M (local rows r0.., cols c0.. of a 12-wide matrix) into
 * rows of body a (q rows if qrow, else v rows) and columns of body c (q
 * columns if qcol, else v columns). */
static void
put66(mbd_dae *d, int a, int c, double (*K)[12], int r0, int c0, int qrow,
    int qcol)
{
	double Lc[12], Ta[12], R[7][7];
	int nr = qrow ? 7 : 6, nc = qcol ? 7 : 6, i, k, m;
	long row0, col0;

	if (a < 0 || c < 0)
		return;
	if (qcol)
		lmat(Lc, &d->bs[c]);
	if (qrow)
		tmat(Ta, &d->bs[a]);
	/* columns */
	double C[6][7];
	for (i = 0; i < 6; i++) {
		for (k = 0; k < 3; k++)
			C[i][k] = K[r0 + i][c0 + k];
		if (qcol) {
			for (k = 0; k < 4; k++)
				C[i][3 + k] = K[r0 + i][c0 + 3] * Lc[k] +
				    K[r0 + i][c0 + 4] * Lc[4 + k] +
				    K[r0 + i][c0 + 5] * Lc[8 + k];
		} else {
			for (k = 3; k < 6; k++)
				C[i][k] = K[r0 + i][c0 + k];
		}
	}
	/* rows */
	for (k = 0; k < nc; k++) {
		for (i = 0; i < 3; i++)
			R[i][k] = C[i][k];
		if (qrow) {
			for (m = 0; m < 4; m++)
				R[3 + m][k] = Ta[3 * m] * C[3][k] +
				    Ta[3 * m + 1] * C[4][k] + Ta[3 * m + 2] * C[5][k];
		} else {
			for (i = 3; i < 6; i++)
				R[i][k] = C[i][k];
		}
	}
	row0 = qrow ? mbd_iq(a) : mbd_iv(d->nb, a);
	col0 = qcol ? mbd_iq(c) : mbd_iv(d->nb, c);
	for (k = 0; k < nc; k++)
		for (i = 0; i < nr; i++)
			jadd(d, row0 + i, col0 + k, R[i][k]);
}

/* A 1 x 6 row (x-coordinates of body c) into row `row`. */
static void
put_row(mbd_dae *d, long row, int c, const double *v6, int qcol)
{
	int k;

	if (c < 0)
		return;
	if (qcol) {
		double L[12];
		long c0 = mbd_iq(c);
		lmat(L, &d->bs[c]);
		for (k = 0; k < 3; k++)
			jadd(d, row, c0 + k, v6[k]);
		for (k = 0; k < 4; k++)
			jadd(d, row, c0 + 3 + k, v6[3] * L[k] + v6[4] * L[4 + k] +
			    v6[5] * L[8 + k]);
	} else {
		long c0 = mbd_iv(d->nb, c);
		for (k = 0; k < 6; k++)
			jadd(d, row, c0 + k, v6[k]);
	}
}

/* A 6 x 1 column (generalised-force rows of body a) into column col. */
static void
put_col(mbd_dae *d, int a, long col, const double *v6, int qrow)
{
	int k;

	if (a < 0)
		return;
	if (qrow) {
		double T[12];
		long r0 = mbd_iq(a);
		tmat(T, &d->bs[a]);
		for (k = 0; k < 3; k++)
			jadd(d, r0 + k, col, v6[k]);
		for (k = 0; k < 4; k++)
			jadd(d, r0 + 3 + k, col, T[3 * k] * v6[3] +
			    T[3 * k + 1] * v6[4] + T[3 * k + 2] * v6[5]);
	} else {
		long r0 = mbd_iv(d->nb, a);
		for (k = 0; k < 6; k++)
			jadd(d, r0 + k, col, v6[k]);
	}
}

/* The blocks of the user elements: rows of their bodies' dynamic
 * equations (-dQ/d.) and of their aux states (cj I - dsdot/d.).  Every
 * entry is written whatever its value (the sequence of additions is
 * fixed) and kept in the pattern (a tire out of contact at the pattern's
 * random states has zero blocks that are not structurally zero). */
static int
user_blocks(mbd_dae *d, double t, double cj, const double *y)
{
	const mbd_system *s = d->s;
	double K[12][12], Jx[6 * MBD_USER_MAXB + MBD_USER_MAXAUX][12];
	double col[6 * MBD_USER_MAXB + MBD_USER_MAXAUX];
	double Q0[6 * MBD_USER_MAXB], sd0[MBD_USER_MAXAUX], v6[6];
	int j, a, c, i, k, rc = 0;

	for (j = 0; j < s->nu; j++) {
		const mbd_user *u = &s->us[j];
		const mbd_bstate *st[MBD_USER_MAXB];
		const double *sa = y + d->iaux + u->aux0;
		int nr = 6 * u->nbody;
		if (u->probe)
			continue;
		/* a one-body element's block lies in its body's own diagonal
		 * block and its aux states: kept whole (no fill to save);
		 * others are pruned at the run's initial state */
		d->in_user = u->nbody == 1 ? KEEP_WHOLE : KEEP_PRUNE;
		for (a = 0; a < u->nbody; a++)
			st[a] = &d->bs[u->body[a]];
		if (mbd_user_eval(u, t, st, sa, Q0, sd0, NULL) != 0)
			rc = 1;
		for (c = 0; c < u->nbody; c++) {
			int bc = u->body[c];
			if (mbd_user_jac_body(u, t, st, sa, c, Q0, sd0, Jx) != 0)
				rc = 1;
			for (a = 0; a < u->nbody; a++) {
				for (i = 0; i < 6; i++)
					for (k = 0; k < 12; k++)
						K[i][k] = -Jx[6 * a + i][k];
				/* x columns: K[0..6)[0..6); v columns: [6..12) */
				put66(d, u->body[a], bc, K, 0, 0, 0, 1);
				put66(d, u->body[a], bc, K, 0, 6, 0, 0);
			}
			for (i = 0; i < u->naux; i++) {
				long row = d->iaux + u->aux0 + i;
				for (k = 0; k < 6; k++)
					v6[k] = -Jx[nr + i][k];
				put_row(d, row, bc, v6, 1);
				for (k = 0; k < 6; k++)
					v6[k] = -Jx[nr + i][6 + k];
				put_row(d, row, bc, v6, 0);
			}
		}
		for (k = 0; k < u->naux; k++) {
			long ccol = d->iaux + u->aux0 + k;
			if (mbd_user_jac_aux(u, t, st, sa, k, Q0, sd0, col) != 0)
				rc = 1;
			for (a = 0; a < u->nbody; a++) {
				for (i = 0; i < 6; i++)
					v6[i] = -col[6 * a + i];
				put_col(d, u->body[a], ccol, v6, 0);
			}
			for (i = 0; i < u->naux; i++)
				jadd(d, d->iaux + u->aux0 + i, ccol, -col[nr + i] +
				    (i == k ? cj : 0));
		}
	}
	d->in_user = 0;
	return rc;
}

/* The whole Jacobian through jadd in the current mode. */
static int
assemble(mbd_dae *d, double t, double cj, const double *y, const double *yp)
{
	const mbd_system *s = d->s;
	int b, j, p, r, a, c, rc = 0;
	double Kl[12][12], Km[12][12];

	mbd_dae_states(d, y, yp);
	if (accumulate(d, t, y, NULL))
		rc = 1;
	/* joints: multiplier terms per joint (body pair), then each row */
	for (j = 0; j < s->nj; j++) {
		const mbd_joint *jt = &s->jt[j];
		int bb[2];
		bb[0] = s->mk[jt->mi].body;
		bb[1] = s->mk[jt->mj].body;
		memset(Kl, 0, sizeof Kl);
		memset(Km, 0, sizeof Km);
		for (p = jt->prim0; p < jt->prim0 + jt->nprim; p++) {
			const mbd_prim *pr = &s->pr[p];
			double wl[3] = { 0, 0, 0 }, wm[3] = { 0, 0, 0 };
			for (r = 0; r < pr->nrow; r++) {
				int k = s->kept[pr->row + r];
				if (k < 0)
					continue;
				wl[r] = y[mbd_il(d->nb, k)];
				wm[r] = y[mbd_imu(d->nb, d->nk, k)];
			}
			mbd_prim_kw(pr, mbd_dae_bstate(d, pr->bi),
			    mbd_dae_bstate(d, pr->bj), t, wl, Kl);
			mbd_prim_kw(pr, mbd_dae_bstate(d, pr->bi),
			    mbd_dae_bstate(d, pr->bj), t, wm, Km);
		}
		for (a = 0; a < 2; a++)
			for (c = 0; c < 2; c++) {
				put66(d, bb[a], bb[c], Km, 6 * a, 6 * c, 1, 1);
				put66(d, bb[a], bb[c], Kl, 6 * a, 6 * c, 0, 1);
			}
		for (p = jt->prim0; p < jt->prim0 + jt->nprim; p++) {
			const mbd_prim *pr = &s->pr[p];
			mbd_prim_out o;
			mbd_prim_eval(pr, mbd_dae_bstate(d, pr->bi),
			    mbd_dae_bstate(d, pr->bj), t, 1, &o);
			for (r = 0; r < pr->nrow; r++) {
				int k = s->kept[pr->row + r];
				long vrow, prow;
				if (k < 0)
					continue;
				vrow = mbd_il(d->nb, k);
				prow = mbd_imu(d->nb, d->nk, k);
				for (c = 0; c < 2; c++) {
					put_row(d, vrow, bb[c], o.kv[r] + 6 * c, 1);
					put_row(d, vrow, bb[c], o.jac[r] + 6 * c, 0);
					put_row(d, prow, bb[c], o.jac[r] + 6 * c, 1);
					put_col(d, bb[c], prow, o.jac[r] + 6 * c, 1);
					put_col(d, bb[c], vrow, o.jac[r] + 6 * c, 0);
				}
			}
		}
	}
	/* force elements */
	for (j = 0; j < s->nf; j++) {
		const mbd_force *f = &s->fe[j];
		int bb[2];
		mbd_force_out o;
		bb[0] = s->mk[f->mi].body;
		bb[1] = f->mj >= 0 ? s->mk[f->mj].body : MBD_GROUND;
		if (mbd_force_eval(s, f, mbd_dae_bstate(d, bb[0]),
		    mbd_dae_bstate(d, bb[1]), t, MBD_FE_JAC, &o) != 0) {
			memset(o.dQdx, 0, sizeof o.dQdx);
			memset(o.dQdv, 0, sizeof o.dQdv);
			rc = 1;
		}
		for (a = 0; a < 12; a++)
			for (c = 0; c < 12; c++) {
				o.dQdx[a][c] = -o.dQdx[a][c];
				o.dQdv[a][c] = -o.dQdv[a][c];
			}
		for (a = 0; a < 2; a++)
			for (c = 0; c < 2; c++) {
				put66(d, bb[a], bb[c], o.dQdx, 6 * a, 6 * c, 0, 1);
				put66(d, bb[a], bb[c], o.dQdv, 6 * a, 6 * c, 0, 0);
			}
	}
	/* user elements: forward differences (mbd_user.c) */
	if (s->nu && user_blocks(d, t, cj, y) != 0)
		rc = 1;
	/* bodies */
	for (b = 0; b < d->nb; b++) {
		const mbd_bstate *st = &d->bs[b];
		const double *J = s->body[b].J, *pp = st->p;
		const double *Qm = d->Qm + 6 * b;
		long q0 = mbd_iq(b), v0 = mbd_iv(d->nb, b);
		long mun = mbd_imun(d->nb, d->nk, b);
		double w[3], T[12], Jw[3], S[9], M[9], D[16];
		double muN = y[mun];
		int k, m;

		for (k = 0; k < 3; k++)
			w[k] = st->w[k] - Qm[3 + k];
		/* q rows x q columns: cj I, and -D_G(w)/2 + mu_N I on p, where
		 * D_G(w) = d(G(p)^T w)/dp = [0 -w^T; w -skew(w)] */
		memset(D, 0, sizeof D);
		for (k = 0; k < 3; k++) {
			D[1 + k] = -w[k];
			D[4 * (1 + k)] = w[k];
		}
		D[4 * 1 + 2] = w[2];
		D[4 * 1 + 3] = -w[1];
		D[4 * 2 + 1] = -w[2];
		D[4 * 2 + 3] = w[0];
		D[4 * 3 + 1] = w[1];
		D[4 * 3 + 2] = -w[0];
		for (k = 0; k < 3; k++)
			jadd(d, q0 + k, q0 + k, cj);
		for (m = 0; m < 4; m++)
			for (k = 0; k < 4; k++)
				jadd(d, q0 + 3 + k, q0 + 3 + m, -0.5 * D[4 * k + m] +
				    (k == m ? cj + muN : 0));
		/* q rows x v columns: -I, -T(p) */
		tmat(T, st);
		for (k = 0; k < 3; k++)
			jadd(d, q0 + k, v0 + k, -1);
		for (m = 0; m < 3; m++)
			for (k = 0; k < 4; k++)
				jadd(d, q0 + 3 + k, v0 + 3 + m, -T[3 * k + m]);
		/* p rows x mu_N: p; normalisation row x p: p^T */
		for (k = 0; k < 4; k++) {
			jadd(d, q0 + 3 + k, mun, pp[k]);
			jadd(d, mun, q0 + 3 + k, pp[k]);
		}
		/* v rows x v columns: cj M + d(w x J w)/dw = skew(w) J - skew(J w) */
		m3_mul_v(Jw, J, st->w);
		m3_skew(S, st->w);
		m3_mul(M, S, J);
		m3_skew(S, Jw);
		for (k = 0; k < 3; k++)
			jadd(d, v0 + k, v0 + k, cj * s->body[b].m);
		for (m = 0; m < 3; m++)
			for (k = 0; k < 3; k++)
				jadd(d, v0 + 3 + k, v0 + 3 + m, cj * J[3 * k + m] +
				    M[3 * k + m] - S[3 * k + m]);
	}
	return rc;
}

int
mbd_dae_jac_dense(mbd_dae *d, double t, double cj, const double *y,
    const double *yp, double *J)
{
	memset(J, 0, (size_t)d->n * (size_t)d->n * sizeof *J);
	d->mode = JM_DENSE;
	d->out = J;
	return assemble(d, t, cj, y, yp);
}

int
mbd_dae_jac_csc(mbd_dae *d, double t, double cj, const double *y,
    const double *yp, double *vals)
{
	memset(vals, 0, (size_t)d->nnz * sizeof *vals);
	d->mode = JM_CSC;
	d->out = vals;
	d->cursor = 0;
	return assemble(d, t, cj, y, yp);
}

long
mbd_dae_nnz(const mbd_dae *d)
{
	return d->nnz;
}

const long *
mbd_dae_colptr(const mbd_dae *d)
{
	return d->colptr;
}

const long *
mbd_dae_rowind(const mbd_dae *d)
{
	return d->rowind;
}

/* ---- plan ----------------------------------------------------------------- */

struct trip_key {
	long key, idx;   /* key = column * n + row: CSC order */
};

/* Sorts the triplets into perm by (column, row, addition): two stable
 * counting sorts, by row then by column, O(ntrip + n) (qsort's merge
 * sort of 1e5 additions was 60 % of a vehicle's start-up).  cnt: n + 1
 * longs, tmp: ntrip. */
static void
sort_trip(const mbd_dae *d, struct trip_key *perm, long *cnt, long *tmp)
{
	long k, n = d->n;

	memset(cnt, 0, (size_t)(n + 1) * sizeof *cnt);
	for (k = 0; k < d->ntrip; k++)
		cnt[d->tr[k] + 1]++;
	for (k = 0; k < n; k++)
		cnt[k + 1] += cnt[k];
	for (k = 0; k < d->ntrip; k++)
		tmp[cnt[d->tr[k]]++] = k;
	memset(cnt, 0, (size_t)(n + 1) * sizeof *cnt);
	for (k = 0; k < d->ntrip; k++)
		cnt[d->tc[k] + 1]++;
	for (k = 0; k < n; k++)
		cnt[k + 1] += cnt[k];
	for (k = 0; k < d->ntrip; k++) {
		long i = tmp[k], c = cnt[d->tc[i]]++;
		perm[c].key = d->tc[i] * n + d->tr[i];
		perm[c].idx = i;
	}
}

/* Greedy distance-2 colouring of the columns (Curtis, Powell & Reid,
 * "On the estimation of sparse Jacobian matrices", 1974): columns that
 * share no row get the same colour. */
static int
color_columns(mbd_dae *d)
{
	long n = d->n, j, k, q, *rp = NULL, *ci = NULL, *fill = NULL;
	int *mark = NULL, c, rc = -1;

	rp = calloc((size_t)n + 1, sizeof *rp);
	ci = malloc((size_t)(d->nnz ? d->nnz : 1) * sizeof *ci);
	fill = calloc((size_t)n, sizeof *fill);
	mark = malloc(((size_t)n + 1) * sizeof *mark);
	d->color = malloc((size_t)n * sizeof *d->color);
	if (!rp || !ci || !fill || !mark || !d->color)
		goto out;
	/* row-wise index of the columns (CSR of the pattern) */
	for (k = 0; k < d->nnz; k++)
		rp[d->rowind[k] + 1]++;
	for (j = 0; j < n; j++)
		rp[j + 1] += rp[j];
	for (j = 0; j < n; j++)
		for (k = d->colptr[j]; k < d->colptr[j + 1]; k++) {
			long r = d->rowind[k];
			ci[rp[r] + fill[r]++] = j;
		}
	for (j = 0; j <= n; j++)
		mark[j] = -1;
	d->ncolor = 0;
	for (j = 0; j < n; j++) {
		for (k = d->colptr[j]; k < d->colptr[j + 1]; k++) {
			long r = d->rowind[k];
			for (q = rp[r]; q < rp[r + 1]; q++) {
				long o = ci[q];
				if (o < j)
					mark[d->color[o]] = (int)j;
			}
		}
		for (c = 0; mark[c] == (int)j; c++)
			;
		d->color[j] = c;
		if (c + 1 > d->ncolor)
			d->ncolor = c + 1;
	}
	rc = 0;
out:
	free(rp);
	free(ci);
	free(fill);
	free(mark);
	return rc;
}

/* Deterministic pseudo-random numbers in [-1, 1) (an LCG: the pattern
 * must not depend on anything but the model). */
static double
lcg(unsigned long long *st)
{
	*st = *st * 6364136223846793005ULL + 1442695040888963407ULL;
	return (double)(*st >> 11) / 4503599627370496.0 - 1.0;
}

/* Removes the entries k with drop[k] from the structure: the column
 * pointers, row indices and the slots of the additions (dropped ones get
 * the null slot -1) are compacted in place. */
static void
compact(mbd_dae *d, const char *drop, long *map)
{
	long k, j, u = 0;

	for (j = 0; j < d->n; j++) {
		long c0 = d->colptr[j];
		d->colptr[j] = u;
		for (k = c0; k < d->colptr[j + 1]; k++) {
			if (!drop[k]) {
				map[k] = u;
				d->rowind[u] = d->rowind[k];
				d->keep[u] = d->keep[k];
				u++;
			} else {
				map[k] = -1;
			}
		}
	}
	d->colptr[d->n] = u;
	for (k = 0; k < d->nadd; k++)
		if (d->slot[k] >= 0)
			d->slot[k] = map[d->slot[k]];
	d->nnz = u;
}

/* Drops the entries that are zero at two random states: they are
 * structurally zero (the blocks are written whole).  Additions to them
 * get the null slot -1.  Entries of user blocks stay (d->keep). */
static int
prune(mbd_dae *d, double *y, double *yp)
{
	unsigned long long st = 0x6d6264ULL;
	double *v = calloc((size_t)d->nnz + 1, sizeof *v), *w;
	long *map = malloc(((size_t)d->nnz + 1) * sizeof *map), k;
	char *drop = calloc((size_t)d->nnz + 1, 1);
	int trial, b;

	w = calloc((size_t)d->nnz + 1, sizeof *w);
	if (!v || !map || !w || !drop) {
		free(v);
		free(map);
		free(w);
		free(drop);
		return -1;
	}
	for (trial = 0; trial < 2; trial++) {
		for (k = 0; k < d->n; k++) {
			y[k] = lcg(&st);
			yp[k] = lcg(&st);
		}
		for (b = 0; b < d->nb; b++)
			y[mbd_iq(b) + 3] += 2;   /* a p of length about 2 */
		mbd_dae_jac_csc(d, 0.5 + 0.5 * lcg(&st), 10 + lcg(&st), y, yp, v);
		for (k = 0; k < d->nnz; k++)
			w[k] += fabs(v[k]);
	}
	for (k = 0; k < d->nnz; k++)
		drop[k] = !(w[k] != 0 || !isfinite(w[k]) || d->keep[k]);
	compact(d, drop, map);
	memset(y, 0, (size_t)d->n * sizeof *y);
	memset(yp, 0, (size_t)d->n * sizeof *yp);
	free(v);
	free(map);
	free(w);
	free(drop);
	return 0;
}

int
mbd_dae_prune_user(mbd_dae *d, double t, const double *y, const double *yp,
    rq_err *e)
{
	unsigned long long st = 0x75736572ULL;
	double *v = calloc((size_t)d->nnz + 1, sizeof *v);
	double *w = calloc((size_t)d->nnz + 1, sizeof *w);
	double *y2 = malloc(((size_t)d->n + 1) * sizeof *y2);
	double *yp2 = malloc(((size_t)d->n + 1) * sizeof *yp2);
	long *map = malloc(((size_t)d->nnz + 1) * sizeof *map), k;
	char *drop = calloc((size_t)d->nnz + 1, 1);
	int rc = RQ_OK, trial;

	if (!v || !w || !y2 || !yp2 || !map || !drop) {
		rc = rq_err_set(e, RQ_ENOMEM, "out of memory");
		goto out;
	}
	for (trial = 0; trial < 2; trial++) {
		for (k = 0; k < d->n; k++) {
			double f = trial ? MBD_PRUNE_NEAR * lcg(&st) : 0;
			y2[k] = y[k] + f * (1 + fabs(y[k]));
			yp2[k] = yp[k] + f * (1 + fabs(yp[k]));
		}
		mbd_dae_jac_csc(d, t, 10, y2, yp2, v);
		for (k = 0; k < d->nnz; k++)
			w[k] += fabs(v[k]);
	}
	for (k = 0; k < d->nnz; k++)
		drop[k] = d->keep[k] == KEEP_PRUNE && w[k] == 0;
	compact(d, drop, map);
	free(d->color);
	d->color = NULL;        /* coloured again when first needed */
out:
	free(v);
	free(w);
	free(y2);
	free(yp2);
	free(map);
	free(drop);
	return rc;
}

/* The elements and kept rows a plan depends on (they are only ever
 * appended to; the kept rows are fixed once known). */
static void
signature(const mbd_system *s, int *sig)
{
	sig[0] = s->nb;
	sig[1] = s->npr;
	sig[2] = s->nf;
	sig[3] = s->nu;
	sig[4] = s->nkept;
	sig[5] = s->naux;
}

int
mbd_dae_new(mbd_dae **out, const mbd_system *s, rq_err *e)
{
	mbd_dae *d = calloc(1, sizeof *d);
	double *y = NULL, *yp = NULL;
	struct trip_key *perm = NULL;
	long k, u;
	int b;

	*out = NULL;
	if (!d)
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	d->s = s;
	d->nb = s->nb;
	d->nk = s->nkept;
	d->naux = s->naux;
	d->iaux = mbd_neq(d->nb, d->nk);
	d->n = d->iaux + d->naux;
	d->uout_for = -1;
	m3_identity(d->ground.A);
	d->ground.p[0] = 1;
	d->ground.pn2 = 1;
	d->bs = calloc((size_t)d->nb + 1, sizeof *d->bs);
	d->Ql = calloc(6 * (size_t)d->nb + 1, sizeof(double));
	d->Qm = calloc(6 * (size_t)d->nb + 1, sizeof(double));
	d->Qf = calloc(6 * (size_t)d->nb + 1, sizeof(double));
	y = calloc((size_t)d->n, sizeof *y);
	yp = calloc((size_t)d->n, sizeof *yp);
	d->yw = malloc((size_t)d->n * sizeof *d->yw);
	d->ypw = malloc((size_t)d->n * sizeof *d->ypw);
	d->Fw = malloc((size_t)d->n * sizeof *d->Fw);
	d->sdot = calloc((size_t)d->naux + 1, sizeof *d->sdot);
	{
		int ui, mo = 0;
		for (ui = 0; ui < s->nu; ui++)
			if (s->us[ui].nout > mo)
				mo = s->us[ui].nout;
		d->uout = calloc((size_t)mo + 1, sizeof *d->uout);
	}
	if (!d->bs || !d->Ql || !d->Qm || !d->Qf || !y || !yp || !d->yw ||
	    !d->ypw || !d->Fw || !d->sdot || !d->uout)
		goto oom;
	/* pattern pass at a neutral state */
	for (b = 0; b < d->nb; b++)
		y[mbd_iq(b) + 3] = 1;
	d->mode = JM_PATTERN;
	assemble(d, 0, 1, y, yp);
	if (d->oom)
		goto oom;
	d->nadd = d->ntrip;
	perm = malloc((size_t)(d->ntrip ? d->ntrip : 1) * sizeof *perm);
	d->slot = malloc((size_t)(d->ntrip ? d->ntrip : 1) * sizeof *d->slot);
	d->rowind = malloc((size_t)(d->ntrip ? d->ntrip : 1) *
	    sizeof *d->rowind);
	d->colptr = calloc((size_t)d->n + 1, sizeof *d->colptr);
	d->keep = calloc((size_t)d->ntrip + 1, 1);
	if (!perm || !d->slot || !d->rowind || !d->colptr || !d->keep)
		goto oom;
	{
		long *cnt = malloc(((size_t)d->n + 1) * sizeof *cnt);
		long *tmp = malloc((size_t)(d->ntrip ? d->ntrip : 1) * sizeof *tmp);
		if (!cnt || !tmp) {
			free(cnt);
			free(tmp);
			goto oom;
		}
		sort_trip(d, perm, cnt, tmp);
		free(cnt);
		free(tmp);
	}
	/* unique entries in CSC order; slot of each addition */
	u = 0;
	for (k = 0; k < d->ntrip; k++) {
		long i = perm[k].idx;
		if (k == 0 || perm[k].key != perm[k - 1].key) {
			d->rowind[u] = d->tr[i];
			d->colptr[d->tc[i] + 1]++;
			u++;
		}
		d->slot[i] = u - 1;
		if (d->tkeep[i] > d->keep[u - 1])
			d->keep[u - 1] = d->tkeep[i];
	}
	d->nnz = u;
	for (k = 0; k < d->n; k++)
		d->colptr[k + 1] += d->colptr[k];
	free(d->tr);
	free(d->tc);
	free(d->tkeep);
	d->tkeep = NULL;
	d->tr = d->tc = NULL;
	d->captrip = d->ntrip = 0;
	free(perm);
	perm = NULL;
	if (prune(d, y, yp) != 0)
		goto oom;
	signature(s, d->sig);
	free(y);
	free(yp);
	*out = d;
	return RQ_OK;
oom:
	free(perm);
	free(y);
	free(yp);
	mbd_dae_free(d);
	return rq_err_set(e, RQ_ENOMEM, "out of memory");
}

int
mbd_dae_take(mbd_dae **out, mbd_system *s, rq_err *e)
{
	mbd_dae *d = s->spare;
	int sig[6];

	s->spare = NULL;
	signature(s, sig);
	if (d && d->s == s && memcmp(sig, d->sig, sizeof sig) == 0) {
		*out = d;
		return RQ_OK;
	}
	mbd_dae_free(d);
	return mbd_dae_new(out, s, e);
}

void
mbd_dae_keep(mbd_system *s, mbd_dae *d)
{
	mbd_dae_free(s->spare);
	d->out = NULL;          /* the caller's Jacobian array */
	s->spare = d;
}

void
mbd_dae_free(mbd_dae *d)
{
	if (!d)
		return;
	free(d->bs);
	free(d->Ql);
	free(d->Qm);
	free(d->Qf);
	free(d->colptr);
	free(d->rowind);
	free(d->slot);
	free(d->tr);
	free(d->tc);
	free(d->color);
	free(d->yw);
	free(d->ypw);
	free(d->Fw);
	free(d->sdot);
	free(d->uout);
	free(d->keep);
	free(d->tkeep);
	free(d);
}

/* The colouring on first use (only the finite-difference Jacobian
 * needs it: Sigma over rows of their entries squared, 10 M instructions
 * on the vehicle, made three times at every start-up before). */
static int
colors(mbd_dae *d)
{
	return d->color || color_columns(d) == 0 ? 0 : -1;
}

int
mbd_dae_ncolors(mbd_dae *d)
{
	return colors(d) == 0 ? d->ncolor : -1;
}

int
mbd_dae_jac_fd_csc(mbd_dae *d, double t, double cj, const double *y,
    const double *yp, const double *F0, const double *inc, double *vals,
    long *nres)
{
	long j, k, n = d->n;
	int c, rc = 0;

	if (colors(d) != 0)
		return -1;
	memcpy(d->yw, y, (size_t)n * sizeof *y);
	memcpy(d->ypw, yp, (size_t)n * sizeof *yp);
	for (c = 0; c < d->ncolor; c++) {
		for (j = 0; j < n; j++)
			if (d->color[j] == c) {
				d->yw[j] += inc[j];
				d->ypw[j] += cj * inc[j];
			}
		if (mbd_dae_residual(d, t, d->yw, d->ypw, d->Fw) != 0)
			rc = 1;
		(*nres)++;
		for (j = 0; j < n; j++)
			if (d->color[j] == c) {
				for (k = d->colptr[j]; k < d->colptr[j + 1]; k++)
					vals[k] = (d->Fw[d->rowind[k]] -
					    F0[d->rowind[k]]) / inc[j];
				d->yw[j] = y[j];
				d->ypw[j] = yp[j];
			}
	}
	return rc;
}

void
mbd_dae_violation(mbd_dae *d, double t, const double *y, double *phi_max,
    double *phiv)
{
	const mbd_system *s = d->s;
	int p, r;

	if (y)
		mbd_dae_states(d, y, NULL);
	*phi_max = *phiv = 0;
	for (p = 0; p < s->npr; p++) {
		const mbd_prim *pr = &s->pr[p];
		double phi[3], vel[3];
		mbd_prim_apply(pr, mbd_dae_bstate(d, pr->bi),
		    mbd_dae_bstate(d, pr->bj), t, 0, NULL, NULL, phi, vel);
		for (r = 0; r < pr->nrow; r++) {
			if (fabs(phi[r]) > *phi_max)
				*phi_max = fabs(phi[r]);
			if (fabs(vel[r]) > *phiv)
				*phiv = fabs(vel[r]);
		}
	}
}
