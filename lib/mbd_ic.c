/*
 * mbd_ic.c — consistent initial conditions for the GGL DAE, which
 * IDACalcIC cannot compute for an index-2 system:
 *
 *  1. assembly: Gauss-Newton on Phi(q, t0) = 0 from the pose of the
 *     model, each step the minimum-norm least-squares correction in the
 *     velocity coordinates (through an orthonormal basis of the rows of
 *     Phi_x, which tolerates the rank deficiency of redundant
 *     constraints);
 *  2. redundancy: rows of Phi_x that are linear combinations of earlier
 *     rows (modified Gram-Schmidt with re-orthogonalisation, in model
 *     order, so the later duplicate of a constraint is the one dropped)
 *     are left out of the DAE — a planar loop of revolute joints built
 *     in 3D has three such rows per loop; the dropped rows are still
 *     checked for violation;
 *  3. velocity projection: the velocities closest to the given ones in
 *     the kinetic-energy metric with Phi_x v + Phi_t = 0;
 *  4. accelerations and multipliers from the augmented system
 *     [M Phi_x^T; Phi_x 0] [v'; lambda] = [Q - gyro; -d/dt(Phi_x v + Phi_t)]
 *     by its Schur complement Phi_x M^-1 Phi_x^T (Cholesky); mu = 0.
 * Dense linear algebra, done once per run, written here (small systems:
 * mbd-run loads no LAPACK, and starts in 4 ms instead of 22).
 */
#include "mbd_int.h"

#include <stdlib.h>

/* Assembly converges when max |Phi| falls below this (m, or a cosine). */
#define MBD_ASSEMBLY_TOL 1e-12
#define MBD_ASSEMBLY_MAXIT 50
/* A constraint row whose part orthogonal to the earlier rows is below
 * this fraction of its length is redundant. */
#define MBD_RANK_TOL 1e-8

static void
states_from_q(const mbd_system *s, const double *q, const double *vx,
    mbd_bstate *bs)
{
	int b;

	memset(bs, 0, (size_t)s->nb * sizeof *bs);
	for (b = 0; b < s->nb; b++) {
		mbd_bstate *st = &bs[b];
		v3_copy(st->r, q + 7 * b);
		memcpy(st->p, q + 7 * b + 3, 4 * sizeof(double));
		st->pn2 = st->p[0] * st->p[0] + st->p[1] * st->p[1] +
		    st->p[2] * st->p[2] + st->p[3] * st->p[3];
		mbd_quat_to_A(st->A, st->p);
		if (vx) {
			v3_copy(st->v, vx + 6 * b);
			v3_copy(st->w, vx + 6 * b + 3);
			m3_mul_v(st->wg, st->A, st->w);
		}
	}
}

static const mbd_bstate *
bst(const mbd_bstate *bs, const mbd_bstate *ground, int b)
{
	return b < 0 ? ground : &bs[b];
}

/* Rows (all, or the kept ones if kept_only) at the states bs: Phi, vel,
 * ddt (if non-NULL) and the Jacobian J (column-major, ld rows, 6 nb
 * columns).  Returns the number of rows. */
static int
eval_rows(const mbd_system *s, const mbd_bstate *bs, double t, int kept_only,
    double *phi, double *vel, double *ddt, double *J, int ld)
{
	mbd_bstate ground;
	int p, r, m = 0, c, k;

	memset(&ground, 0, sizeof ground);
	m3_identity(ground.A);
	ground.p[0] = 1;
	ground.pn2 = 1;
	if (J)
		memset(J, 0, (size_t)ld * 6 * (size_t)s->nb * sizeof *J);
	for (p = 0; p < s->npr; p++) {
		const mbd_prim *pr = &s->pr[p];
		mbd_prim_out o;
		mbd_prim_eval(pr, bst(bs, &ground, pr->bi),
		    bst(bs, &ground, pr->bj), t, ddt != NULL, &o);
		for (r = 0; r < pr->nrow; r++) {
			if (kept_only && s->kept[pr->row + r] < 0)
				continue;
			if (phi)
				phi[m] = o.phi[r];
			if (vel)
				vel[m] = o.vel[r];
			if (ddt)
				ddt[m] = o.ddt[r];
			for (c = 0; c < 2 && J; c++) {
				int b = c ? pr->bj : pr->bi;
				if (b < 0)
					continue;
				for (k = 0; k < 6; k++)
					J[(size_t)(6 * b + k) * (size_t)ld + (size_t)m] +=
					    o.jac[r][6 * c + k];
			}
			m++;
		}
	}
	return m;
}

/* ---- dense linear algebra ------------------------------------------------ */

/* Modified Gram-Schmidt over the rows of J (m x n, column-major, ld
 * rows), in order, each twice (re-orthogonalisation): basis (r x n, a
 * row each) spans them, C (m x m, column-major) holds row i's
 * coefficients on the basis (J = C basis), kept[i] the basis vector row
 * i added or -1 when its part orthogonal to the earlier rows is below
 * MBD_RANK_TOL of its length.  Returns the rank r. */
static int
row_basis(int m, int n, const double *J, int ld, double *basis, double *C,
    int *kept, double *v)
{
	int i, k, q, pass, r = 0;

	memset(C, 0, (size_t)m * (size_t)m * sizeof *C);
	for (i = 0; i < m; i++) {
		double n0 = 0, nv = 0;
		for (k = 0; k < n; k++) {
			v[k] = J[(size_t)k * (size_t)ld + (size_t)i];
			n0 += v[k] * v[k];
		}
		n0 = sqrt(n0);
		for (pass = 0; pass < 2; pass++)
			for (q = 0; q < r; q++) {
				const double *bq = basis + (size_t)q * (size_t)n;
				double dp = 0;
				for (k = 0; k < n; k++)
					dp += bq[k] * v[k];
				for (k = 0; k < n; k++)
					v[k] -= dp * bq[k];
				C[(size_t)q * (size_t)m + (size_t)i] += dp;
			}
		for (k = 0; k < n; k++)
			nv += v[k] * v[k];
		nv = sqrt(nv);
		if (n0 > 0 && nv > MBD_RANK_TOL * n0) {
			double *bq = basis + (size_t)r * (size_t)n;
			for (k = 0; k < n; k++)
				bq[k] = v[k] / nv;
			C[(size_t)r * (size_t)m + (size_t)i] = nv;
			kept[i] = r++;
		} else {
			kept[i] = -1;
		}
	}
	return r;
}

/* z = argmin |C z - b| for C (m x r, column-major, full column rank),
 * by Householder QR in place (C and b are overwritten). */
static void
lsq_qr(int m, int r, double *C, double *b, double *z)
{
	int j, i, k;

	for (j = 0; j < r; j++) {
		double *cj = C + (size_t)j * (size_t)m, nrm = 0, alpha, vtv;
		for (i = j; i < m; i++)
			nrm += cj[i] * cj[i];
		nrm = sqrt(nrm);
		alpha = cj[j] > 0 ? -nrm : nrm;
		/* v = c - alpha e_j, stored over c[j..m) */
		cj[j] -= alpha;
		vtv = 0;
		for (i = j; i < m; i++)
			vtv += cj[i] * cj[i];
		if (vtv > 0) {
			for (k = j + 1; k < r; k++) {
				double *ck = C + (size_t)k * (size_t)m, d = 0;
				for (i = j; i < m; i++)
					d += cj[i] * ck[i];
				d *= 2 / vtv;
				for (i = j; i < m; i++)
					ck[i] -= d * cj[i];
			}
			{
				double d = 0;
				for (i = j; i < m; i++)
					d += cj[i] * b[i];
				d *= 2 / vtv;
				for (i = j; i < m; i++)
					b[i] -= d * cj[i];
			}
		}
		z[j] = alpha; /* R's diagonal, for the back substitution */
	}
	for (j = r - 1; j >= 0; j--) {
		double t = b[j];
		for (k = j + 1; k < r; k++)
			t -= C[(size_t)k * (size_t)m + (size_t)j] * z[k];
		z[j] = t / z[j];
	}
}

int
mbd_ic_lsq(int m, int n, const double *J, int ld, const double *b, double *x)
{
	double *basis = malloc(((size_t)m * (size_t)n + 1) * sizeof *basis);
	double *C = malloc(((size_t)m * (size_t)m + 1) * sizeof *C);
	double *v = malloc(((size_t)n + 1) * sizeof *v);
	double *bb = malloc(((size_t)m + 1) * sizeof *bb);
	double *z = malloc(((size_t)m + 1) * sizeof *z);
	int *kept = malloc(((size_t)m + 1) * sizeof *kept);
	int r = -1, k, c;

	if (basis && C && v && bb && z && kept) {
		memcpy(bb, b, (size_t)m * sizeof *bb);
		r = row_basis(m, n, J, ld, basis, C, kept, v);
		lsq_qr(m, r, C, bb, z);
		for (k = 0; k < n; k++) {
			x[k] = 0;
			for (c = 0; c < r; c++)
				x[k] += z[c] * basis[(size_t)c * (size_t)n + (size_t)k];
		}
	}
	free(basis);
	free(C);
	free(v);
	free(bb);
	free(z);
	free(kept);
	return r;
}

/* Cholesky factor of the symmetric positive definite A (n x n,
 * column-major; the lower triangle is read and overwritten by L).
 * Returns -1 when A is not positive definite. */
static int
chol(int n, double *A)
{
	int j, k, i;

	for (j = 0; j < n; j++) {
		double d = A[(size_t)j * (size_t)n + (size_t)j];
		for (k = 0; k < j; k++)
			d -= A[(size_t)k * (size_t)n + (size_t)j] *
			    A[(size_t)k * (size_t)n + (size_t)j];
		if (!(d > 0) || !isfinite(d))
			return -1;
		d = sqrt(d);
		A[(size_t)j * (size_t)n + (size_t)j] = d;
		for (i = j + 1; i < n; i++) {
			double t = A[(size_t)j * (size_t)n + (size_t)i];
			for (k = 0; k < j; k++)
				t -= A[(size_t)k * (size_t)n + (size_t)i] *
				    A[(size_t)k * (size_t)n + (size_t)j];
			A[(size_t)j * (size_t)n + (size_t)i] = t / d;
		}
	}
	return 0;
}

/* x <- (L L^T)^-1 x for the factor of chol. */
static void
chol_solve(int n, const double *L, double *x)
{
	int i, k;

	for (i = 0; i < n; i++) {
		double t = x[i];
		for (k = 0; k < i; k++)
			t -= L[(size_t)k * (size_t)n + (size_t)i] * x[k];
		x[i] = t / L[(size_t)i * (size_t)n + (size_t)i];
	}
	for (i = n - 1; i >= 0; i--) {
		double t = x[i];
		for (k = i + 1; k < n; k++)
			t -= L[(size_t)i * (size_t)n + (size_t)k] * x[k];
		x[i] = t / L[(size_t)i * (size_t)n + (size_t)i];
	}
}

/* The joint owning constraint row `row`. */
static const char *
row_joint(const mbd_system *s, int row)
{
	int j;

	for (j = 0; j < s->nj; j++)
		if (row >= s->jt[j].row0 && row < s->jt[j].row0 + s->jt[j].nrow)
			return s->jt[j].name;
	return "?";
}

int
mbd_ic_assemble(mbd_system *s, double t0, double *q, int *iters,
    double *moved, rq_err *e)
{
	int m = s->nrow, n = 6 * s->nb, ld = m, it, b, i, k;
	double *phi = NULL, *J = NULL, *rhs = NULL, *basis = NULL;
	double *v = NULL, *C = NULL, total = 0;
	mbd_bstate *bs = NULL;
	int rc = RQ_OK;

	*iters = 0;
	*moved = 0;
	s->nkept = 0;
	if (m == 0) {
		s->redundant_known = 1;
		return RQ_OK;
	}
	phi = malloc((size_t)m * sizeof *phi);
	J = malloc((size_t)ld * (size_t)(n ? n : 1) * sizeof *J);
	rhs = malloc((size_t)m * sizeof *rhs);
	C = malloc((size_t)m * (size_t)m * sizeof *C);
	bs = calloc((size_t)s->nb + 1, sizeof *bs);
	basis = malloc((size_t)m * (size_t)(n ? n : 1) * sizeof *basis);
	v = malloc((size_t)(n ? n : 1) * sizeof *v);
	if (!phi || !J || !rhs || !C || !bs || !basis || !v) {
		rc = rq_err_set(e, RQ_ENOMEM, "out of memory");
		goto out;
	}
	for (it = 0;; it++) {
		double worst = 0, step = 0;
		int wrow = 0;
		states_from_q(s, q, NULL, bs);
		eval_rows(s, bs, t0, 0, phi, NULL, NULL, J, ld);
		for (i = 0; i < m; i++)
			if (fabs(phi[i]) > worst) {
				worst = fabs(phi[i]);
				wrow = i;
			}
		if (worst < MBD_ASSEMBLY_TOL)
			break;
		if (it == MBD_ASSEMBLY_MAXIT || n == 0) {
			rc = rq_err_set(e, RQ_ECOMPUTE, "the model does not "
			    "assemble: after %d Newton iterations joint '%s' "
			    "is violated by %.3g (move the initial pose closer "
			    "to a configuration that satisfies the joints)", it,
			    row_joint(s, wrow), worst);
			goto out;
		}
		for (i = 0; i < m; i++)
			rhs[i] = -phi[i];
		if (mbd_ic_lsq(m, n, J, ld, rhs, v) < 0) {
			rc = rq_err_set(e, RQ_ENOMEM, "out of memory");
			goto out;
		}
		for (b = 0; b < s->nb; b++) {
			double *qb = q + 7 * b;
			v3_axpy(qb, 1, v + 6 * b);
			mbd_quat_rotate(qb + 3, v + 6 * b + 3);
		}
		for (i = 0; i < n; i++)
			step = fmax(step, fabs(v[i]));
		total += step;
		*iters = it + 1;
	}
	*moved = total;
	for (b = 0; b < s->nb; b++) {
		double *pb = q + 7 * b + 3;
		double nn = sqrt(pb[0] * pb[0] + pb[1] * pb[1] + pb[2] * pb[2] +
		    pb[3] * pb[3]);
		for (k = 0; k < 4; k++)
			pb[k] /= nn;
	}
	/* redundant rows: the rows in order that add nothing to the
	 * earlier ones */
	states_from_q(s, q, NULL, bs);
	eval_rows(s, bs, t0, 0, phi, NULL, NULL, J, ld);
	s->nkept = row_basis(m, n, J, ld, basis, C, s->kept, v);
	s->redundant_known = 1;
out:
	free(phi);
	free(J);
	free(rhs);
	free(C);
	free(bs);
	free(basis);
	free(v);
	return rc;
}

/* S = J Minv J^T (mk x mk), J column-major mk x 6nb. */
static void
schur(const mbd_system *s, const double *J, int mk, const double *Minv,
    double *S)
{
	int n = 6 * s->nb, a, b, k, l;

	memset(S, 0, (size_t)mk * (size_t)mk * sizeof *S);
	for (b = 0; b < s->nb; b++) {
		const double *Mi = Minv + 36 * b;
		for (k = 0; k < 6; k++)
			for (l = 0; l < 6; l++) {
				double m = Mi[6 * k + l];
				const double *ck, *cl;
				if (m == 0)
					continue;
				ck = J + (size_t)(6 * b + k) * (size_t)mk;
				cl = J + (size_t)(6 * b + l) * (size_t)mk;
				for (a = 0; a < mk; a++) {
					double x = ck[a] * m;
					if (x == 0)
						continue;
					for (int c = 0; c < mk; c++)
						S[(size_t)c * (size_t)mk + (size_t)a] += x * cl[c];
				}
			}
	}
	(void)n;
}

int
mbd_ic_finish(mbd_system *s, double t0, const double *q, double *y0,
    double *yp0, rq_err *e)
{
	int nb = s->nb, mk = s->nkept, n = 6 * nb, b, k, a;
	long N = mbd_neq(nb, mk), NA = N + s->naux;
	double *J = NULL, *vel = NULL, *ddt = NULL, *S = NULL, *x = NULL;
	double *Minv = NULL, *vx = NULL, *rhs = NULL, *vd = NULL;
	double *sa = NULL, *sd = NULL;
	mbd_bstate *bs = NULL, ground;
	int rc = RQ_OK;

	J = calloc((size_t)(mk ? mk : 1) * (size_t)(n ? n : 1), sizeof *J);
	vel = calloc((size_t)mk + 1, sizeof *vel);
	ddt = calloc((size_t)mk + 1, sizeof *ddt);
	S = calloc((size_t)mk * (size_t)mk + 1, sizeof *S);
	x = calloc((size_t)mk + 1, sizeof *x);
	Minv = calloc(36 * (size_t)nb + 1, sizeof *Minv);
	vx = calloc((size_t)n + 1, sizeof *vx);
	rhs = calloc((size_t)n + 1, sizeof *rhs);
	vd = calloc((size_t)n + 1, sizeof *vd);
	bs = calloc((size_t)nb + 1, sizeof *bs);
	sa = calloc((size_t)s->naux + 1, sizeof *sa);
	sd = calloc((size_t)s->naux + 1, sizeof *sd);
	if (!J || !vel || !ddt || !S || !x || !Minv || !vx || !rhs || !vd ||
	    !bs || !sa || !sd) {
		rc = rq_err_set(e, RQ_ENOMEM, "out of memory");
		goto out;
	}
	memset(&ground, 0, sizeof ground);
	m3_identity(ground.A);
	ground.p[0] = 1;
	ground.pn2 = 1;
	/* inverse mass matrix per body: diag(I/m, J^-1) */
	for (b = 0; b < nb; b++) {
		double *Mi = Minv + 36 * b, Jc[9];
		const mbd_body *bd = &s->body[b];
		for (k = 0; k < 3; k++)
			Mi[6 * k + k] = 1 / bd->m;
		memcpy(Jc, bd->J, sizeof Jc);
		if (chol(3, Jc) != 0) {
			rc = rq_err_set(e, RQ_ECOMPUTE, "body '%s': the inertia "
			    "tensor is not positive definite", bd->name);
			goto out;
		}
		/* J^-1 by columns (J symmetric: row- or column-major alike) */
		for (a = 0; a < 3; a++) {
			double col[3] = { 0, 0, 0 };
			col[a] = 1;
			chol_solve(3, Jc, col);
			for (k = 0; k < 3; k++)
				Mi[6 * (3 + k) + 3 + a] = col[k];
		}
	}
	/* given velocities in velocity coordinates */
	states_from_q(s, q, NULL, bs);
	for (b = 0; b < nb; b++) {
		v3_copy(vx + 6 * b, s->body[b].v0);
		m3t_mul_v(vx + 6 * b + 3, bs[b].A, s->body[b].w0);
	}
	if (mk > 0) {
		/* projection: v -= Minv J^T (J Minv J^T)^-1 (J v + Phi_t) */
		states_from_q(s, q, vx, bs);
		eval_rows(s, bs, t0, 1, NULL, vel, NULL, J, mk);
		schur(s, J, mk, Minv, S);
		memcpy(x, vel, (size_t)mk * sizeof *x);
		if (chol(mk, S) != 0) {
			rc = rq_err_set(e, RQ_ECOMPUTE, "velocity projection: the "
			    "constraints are singular at the initial pose (their "
			    "Schur complement is not positive definite)");
			goto out;
		}
		chol_solve(mk, S, x);
		for (k = 0; k < n; k++) {
			rhs[k] = 0;
			for (a = 0; a < mk; a++)
				rhs[k] += J[(size_t)k * (size_t)mk + (size_t)a] * x[a];
		}
		for (b = 0; b < nb; b++)
			for (k = 0; k < 6; k++)
				for (a = 0; a < 6; a++)
					vx[6 * b + k] -= Minv[36 * b + 6 * k + a] *
					    rhs[6 * b + a];
	}
	/* applied forces and gyroscopic terms at the projected velocities */
	states_from_q(s, q, vx, bs);
	for (b = 0; b < nb; b++) {
		double Jw[3], gy[3];
		v3_scale(rhs + 6 * b, s->body[b].m, s->g);
		m3_mul_v(Jw, s->body[b].J, bs[b].w);
		v3_cross(gy, bs[b].w, Jw);
		v3_scale(rhs + 6 * b + 3, -1, gy);
	}
	for (k = 0; k < s->nf; k++) {
		const mbd_force *f = &s->fe[k];
		int bi = s->mk[f->mi].body;
		int bj = f->mj >= 0 ? s->mk[f->mj].body : MBD_GROUND;
		mbd_force_out o;
		if (mbd_force_eval(s, f, bst(bs, &ground, bi),
		    bst(bs, &ground, bj), t0, 0, &o) != 0) {
			rc = rq_err_set(e, RQ_ECOMPUTE, "force element '%s' is "
			    "singular at the initial pose (zero length)", f->name);
			goto out;
		}
		for (a = 0; a < 6; a++) {
			if (bi >= 0)
				rhs[6 * bi + a] += o.Q[a];
			if (bj >= 0)
				rhs[6 * bj + a] += o.Q[6 + a];
		}
	}
	/* user elements at their initial auxiliary states */
	for (k = 0; k < s->nu; k++)
		if (s->us[k].naux)
			memcpy(sa + s->us[k].aux0, s->us[k].s0,
			    (size_t)s->us[k].naux * sizeof *sa);
	if (s->nu && mbd_dae_user_apply(s, bs, &ground, t0, sa, rhs, sd) != 0) {
		rc = rq_err_set(e, RQ_ECOMPUTE, "a user element refuses the "
		    "initial state");
		goto out;
	}
	if (mk > 0) {
		/* (J Minv J^T) lambda = J Minv rhs + ddt */
		eval_rows(s, bs, t0, 1, NULL, vel, ddt, J, mk);
		schur(s, J, mk, Minv, S);
		for (b = 0; b < nb; b++)
			for (k = 0; k < 6; k++) {
				vd[6 * b + k] = 0;
				for (a = 0; a < 6; a++)
					vd[6 * b + k] += Minv[36 * b + 6 * k + a] *
					    rhs[6 * b + a];
			}
		for (a = 0; a < mk; a++) {
			x[a] = ddt[a];
			for (k = 0; k < n; k++)
				x[a] += J[(size_t)k * (size_t)mk + (size_t)a] * vd[k];
		}
		if (chol(mk, S) != 0) {
			rc = rq_err_set(e, RQ_ECOMPUTE, "initial accelerations: "
			    "the constraints are singular (their Schur complement "
			    "is not positive definite)");
			goto out;
		}
		chol_solve(mk, S, x);
		for (k = 0; k < n; k++)
			for (a = 0; a < mk; a++)
				rhs[k] -= J[(size_t)k * (size_t)mk + (size_t)a] * x[a];
	}
	for (b = 0; b < nb; b++)
		for (k = 0; k < 6; k++) {
			vd[6 * b + k] = 0;
			for (a = 0; a < 6; a++)
				vd[6 * b + k] += Minv[36 * b + 6 * k + a] *
				    rhs[6 * b + a];
		}
	/* y0, yp0 */
	memset(y0, 0, (size_t)NA * sizeof *y0);
	memset(yp0, 0, (size_t)NA * sizeof *yp0);
	for (k = 0; k < s->naux; k++) {
		y0[N + k] = sa[k];
		yp0[N + k] = sd[k];
	}
	for (b = 0; b < nb; b++) {
		const double *p = q + 7 * b + 3, *w = vx + 6 * b + 3;
		double *pd = yp0 + mbd_iq(b) + 3;
		memcpy(y0 + mbd_iq(b), q + 7 * b, 7 * sizeof(double));
		memcpy(y0 + mbd_iv(nb, b), vx + 6 * b, 6 * sizeof(double));
		v3_copy(yp0 + mbd_iq(b), vx + 6 * b);
		/* p' = G(p)^T w' / 2 */
		pd[0] = -0.5 * (p[1] * w[0] + p[2] * w[1] + p[3] * w[2]);
		pd[1] = 0.5 * (p[0] * w[0] - p[3] * w[1] + p[2] * w[2]);
		pd[2] = 0.5 * (p[3] * w[0] + p[0] * w[1] - p[1] * w[2]);
		pd[3] = 0.5 * (-p[2] * w[0] + p[1] * w[1] + p[0] * w[2]);
		memcpy(yp0 + mbd_iv(nb, b), vd + 6 * b, 6 * sizeof(double));
	}
	for (a = 0; a < mk; a++)
		y0[mbd_il(nb, a)] = x[a];
out:
	free(J);
	free(vel);
	free(ddt);
	free(S);
	free(x);
	free(Minv);
	free(vx);
	free(rhs);
	free(vd);
	free(bs);
	free(sa);
	free(sd);
	return rc;
}
