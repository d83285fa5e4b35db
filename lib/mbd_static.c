/*
 * mbd_static.c — static equilibrium of a system: Newton on the GGL
 * residual of mbd_dae.c with every velocity, acceleration and
 * derivative zero.  Then the kinematic rows hold with mu = 0 and the
 * velocity-constraint rows with v = 0; what is left is the force balance
 * of each body (its dynamic rows: Q(q, 0) = Phi_x^T lambda, the user
 * elements' loads at their initial auxiliary states included), the
 * position constraints Phi(q) = 0 and the Euler-parameter
 * normalisation, in the unknowns q and lambda (Haug, Computer-Aided
 * Kinematics and Dynamics of Mechanical Systems, 1989, sec. 9.3:
 * equilibrium analysis).
 *
 * Balance rows the caller names free are left out (a vehicle's chassis
 * along and across the road and in yaw, which the road cannot hold
 * without the tread forces of rolling, and each wheel's spin): in their
 * place each Newton step holds those coordinates (dr = 0, or no turn
 * about the body's axis), so the square system is solved by sparse LU
 * (KLU) after row and column equilibration.
 * The Jacobian is the DAE's own dF/dy (cj = 0; the user elements' blocks
 * by finite differences) on its sparse pattern, the square system's
 * rows and columns picked out of it once, factorised by KLU (a few
 * hundred unknowns: the dense LU and its n x n Jacobian had been a
 * third of a vehicle run's start-up).  The steps are
 * capped and halved until the residual falls (a damped Newton method;
 * Dennis & Schnabel, Numerical Methods for Unconstrained Optimization
 * and Nonlinear Equations, 1983, sec. 6.3): a vehicle's estimated pose on
 * a block-paved road is centimetres from static, tires meeting or
 * leaving the road within a step.
 */
#include "mbd_int.h"

#include <stdio.h>
#include <stdlib.h>

#include <klu.h>

/* Newton stops when the force rows are below this fraction of the
 * weight, the position constraints below MBD_STATIC_PHI (m) and the
 * normalisation below MBD_STATIC_PHI, or when a step stops reducing
 * them (round-off). */
#define MBD_STATIC_FTOL 1e-12
#define MBD_STATIC_PHI 1e-13
#define MBD_STATIC_MAXIT 60
/* Newton steps move no centre of mass by more than this (m), and are
 * halved up to MBD_STATIC_HALVE times until the residual decreases. */
#define MBD_STATIC_DMAX 0.02
#define MBD_STATIC_HALVE 12
/* No halving reducing the residual below this (over the tolerances
 * above: 1e-8 of the weight) is the round-off floor: converged (a
 * tire's contact on block edges is not smooth to the last bits). */
#define MBD_STATIC_FLOOR 1e4

/* Scales the rows of the n x n CSC matrix (Ap, Ai, Ax) (and b) to a
 * largest entry of 1, then its columns likewise (cs[j]: x_j = cs[j]
 * z_j): forces of 7e7 N/m bushings, constraints in metres and
 * multipliers in newtons differ by 1e9, beyond the row-dependence test
 * of mbd_ic_lsq.  rmax: n of work. */
static void
equilibrate(long n, const SuiteSparse_long *Ap, const SuiteSparse_long *Ai,
    double *Ax, double *b, double *cs, double *rmax)
{
	long i, j, k;

	for (i = 0; i < n; i++)
		rmax[i] = 0;
	for (k = 0; k < (long)Ap[n]; k++)
		rmax[Ai[k]] = fmax(rmax[Ai[k]], fabs(Ax[k]));
	for (k = 0; k < (long)Ap[n]; k++)
		if (rmax[Ai[k]] > 0)
			Ax[k] /= rmax[Ai[k]];
	for (i = 0; i < n; i++)
		if (rmax[i] > 0)
			b[i] /= rmax[i];
	for (j = 0; j < n; j++) {
		double c = 0;
		for (k = (long)Ap[j]; k < (long)Ap[j + 1]; k++)
			c = fmax(c, fabs(Ax[k]));
		cs[j] = c > 0 ? 1 / c : 1;
		for (k = (long)Ap[j]; k < (long)Ap[j + 1]; k++)
			Ax[k] *= cs[j];
	}
}

/* A held coordinate's row in the square system: its first column (the
 * body's x, y, z, or its Euler parameters) and how many (1 or 4). */
static long
held_cols(const int *fr, long *c0)
{
	*c0 = mbd_iq(fr[0]) + (fr[1] < 3 ? fr[1] : 3);
	return fr[1] < 3 ? 1 : 4;
}

/* The residual at y into F, and its largest force row (fmax, N) and
 * constraint row (pmax); returns the larger over its tolerance, or
 * HUGE_VAL when the forces are singular or not finite. */
static double
merit(mbd_dae *d, int nb, const double *y, const double *yp, double *F,
    const long *row, int m, double W, double *fmax, double *pmax)
{
	int i;

	*fmax = *pmax = 0;
	if (mbd_dae_residual(d, 0, y, yp, F) != 0)
		return HUGE_VAL;
	for (i = 0; i < m; i++) {
		double a = fabs(F[row[i]]);
		if (row[i] < 13L * nb) {
			if (a > *fmax)
				*fmax = a;
		} else if (a > *pmax) {
			*pmax = a;
		}
	}
	return fmax[0] / (W * MBD_STATIC_FTOL) > pmax[0] / MBD_STATIC_PHI ?
	    fmax[0] / (W * MBD_STATIC_FTOL) : pmax[0] / MBD_STATIC_PHI;
}

int
mbd_system_statics(mbd_system *s, const int (*freed)[2], int nfree,
    int *iters, double *resid, rq_err *e)
{
	int nb = s->nb, nk, it, b, k, m = 0, nc, ic_it, full = 1, stuck;
	long n, i, j;
	double *q = NULL, *y = NULL, *yp = NULL, *F = NULL, *J = NULL;
	double *A = NULL, *rhs = NULL, *rmax = NULL, *cs = NULL, *yt = NULL;
	SuiteSparse_long *Ap = NULL, *Ai = NULL;
	long *src = NULL, *rinv = NULL, *next = NULL, nnzA = 0;
	double *fv = NULL;
	klu_l_symbolic *Sy = NULL;
	klu_l_numeric *Nu = NULL;
	klu_l_common Cm;
	double fres = 0, pres = 0, worst, W, moved, prev = HUGE_VAL, best;
	long *row = NULL, *col = NULL;
	char *drop = NULL;
	mbd_dae *d = NULL;
	int rc = RQ_OK;

	*iters = 0;
	*resid = 0;
	if (!(q = malloc(7 * ((size_t)nb + 1) * sizeof *q)))
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	for (b = 0; b < nb; b++) {
		v3_copy(q + 7 * b, s->body[b].r0);
		memcpy(q + 7 * b + 3, s->body[b].p0, 4 * sizeof(double));
	}
	if ((rc = mbd_ic_assemble(s, 0, q, &ic_it, &moved, e)) != RQ_OK ||
	    (rc = mbd_dae_take(&d, s, e)) != RQ_OK)
		goto out;
	nk = s->nkept;
	n = mbd_dae_size(d);
	nc = 7 * nb + nk;
	y = calloc((size_t)n, sizeof *y);
	yp = calloc((size_t)n, sizeof *yp);
	F = malloc((size_t)n * sizeof *F);
	J = malloc((size_t)mbd_dae_nnz(d) * sizeof *J + 1);
	row = malloc((size_t)n * sizeof *row);
	col = malloc((size_t)nc * sizeof *col);
	drop = calloc(6 * (size_t)nb + 1, 1);
	rhs = malloc(((size_t)n + (size_t)nfree) * sizeof *rhs);
	rmax = malloc((size_t)nc * sizeof *rmax);
	rinv = malloc((size_t)n * sizeof *rinv);
	next = malloc(((size_t)nc + 1) * sizeof *next);
	fv = malloc((4 * (size_t)nfree + 1) * sizeof *fv);
	Ap = calloc((size_t)nc + 2, sizeof *Ap);
	cs = malloc((size_t)nc * sizeof *cs);
	yt = malloc((size_t)n * sizeof *yt);
	klu_l_defaults(&Cm);
	if (!y || !yp || !F || !J || !row || !col || !drop || !rhs || !rmax ||
	    !cs || !yt || !rinv || !next || !fv || !Ap) {
		rc = rq_err_set(e, RQ_ENOMEM, "out of memory");
		goto out;
	}
	for (k = 0; k < nfree; k++) {
		if (freed[k][0] < 0 || freed[k][0] >= nb || freed[k][1] < 0 ||
		    freed[k][1] > 5) {
			rc = rq_err_set(e, RQ_EARG, "statics: no such free "
			    "coordinate (body %d, component %d)", freed[k][0],
			    freed[k][1]);
			goto out;
		}
		drop[6 * freed[k][0] + freed[k][1]] = 1;
	}
	/* the equations: kept balance rows, Phi, normalisation */
	for (b = 0; b < nb; b++)
		for (k = 0; k < 6; k++)
			if (!drop[6 * b + k])
				row[m++] = mbd_iv(nb, b) + k;
	for (k = 0; k < nk; k++)
		row[m++] = mbd_imu(nb, nk, k);
	for (b = 0; b < nb; b++)
		row[m++] = mbd_imun(nb, nk, b);
	if (m + nfree != nc) {
		rc = rq_err_set(e, RQ_EARG, "statics: %d equations and %d held "
		    "coordinates for %d unknowns", m, nfree, nc);
		goto out;
	}
	/* the unknowns: q and lambda */
	for (j = 0; j < 7L * nb; j++)
		col[j] = j;
	for (k = 0; k < nk; k++)
		col[7 * nb + k] = mbd_il(nb, k);
	/* the square system's pattern, picked out of the DAE's once: column
	 * j is the DAE's column col[j] on the kept rows (row[i] -> i), then
	 * the held coordinates' rows m + k (their values fv[4 k + c], set at
	 * each iteration: src -1 - (4 k + c)) */
	{
		const long *cp = mbd_dae_colptr(d), *ri = mbd_dae_rowind(d);
		long p, t;

		for (i = 0; i < n; i++)
			rinv[i] = -1;
		for (i = 0; i < m; i++)
			rinv[row[i]] = i;
		for (j = 0; j < nc; j++)
			for (p = cp[col[j]]; p < cp[col[j] + 1]; p++)
				Ap[j + 1] += rinv[ri[p]] >= 0;
		for (k = 0; k < nfree; k++) {
			long c0, nt = held_cols(freed[k], &c0);
			for (t = 0; t < nt; t++)
				Ap[c0 + t + 1]++;
		}
		for (j = 0; j < nc; j++)
			Ap[j + 1] += Ap[j];
		nnzA = (long)Ap[nc];
		Ai = malloc((size_t)(nnzA + 1) * sizeof *Ai);
		A = malloc((size_t)(nnzA + 1) * sizeof *A);
		src = malloc((size_t)(nnzA + 1) * sizeof *src);
		if (!Ai || !A || !src) {
			rc = rq_err_set(e, RQ_ENOMEM, "out of memory");
			goto out;
		}
		for (j = 0; j < nc; j++) {
			next[j] = (long)Ap[j];
			for (p = cp[col[j]]; p < cp[col[j] + 1]; p++)
				if (rinv[ri[p]] >= 0) {
					Ai[next[j]] = rinv[ri[p]];
					src[next[j]++] = p;
				}
		}
		for (k = 0; k < nfree; k++) {
			long c0, nt = held_cols(freed[k], &c0);
			for (t = 0; t < nt; t++) {
				Ai[next[c0 + t]] = m + k;
				src[next[c0 + t]++] = -1 - (4 * k + t);
			}
		}
		/* rows ascending in each column (insertion: a few dozen) */
		for (j = 0; j < nc; j++)
			for (p = (long)Ap[j] + 1; p < (long)Ap[j + 1]; p++)
				for (t = p; t > (long)Ap[j] &&
				    Ai[t - 1] > Ai[t]; t--) {
					SuiteSparse_long a = Ai[t];
					long sv = src[t];
					Ai[t] = Ai[t - 1];
					Ai[t - 1] = a;
					src[t] = src[t - 1];
					src[t - 1] = sv;
				}
		if (!(Sy = klu_l_analyze(nc, Ap, Ai, &Cm))) {
			rc = Cm.status == KLU_OUT_OF_MEMORY ?
			    rq_err_set(e, RQ_ENOMEM, "out of memory") :
			    rq_err_set(e, RQ_ECOMPUTE, "statics: the equilibrium "
			    "equations' pattern is singular");
			goto out;
		}
	}
	memcpy(y, q, 7 * (size_t)nb * sizeof *y);
	for (k = 0; k < s->nu; k++)
		if (s->us[k].naux)
			memcpy(y + mbd_iaux(nb, nk, s->us[k].aux0), s->us[k].s0,
			    (size_t)s->us[k].naux * sizeof *y);
	W = mbd_system_mass(s) * sqrt(v3_dot(s->g, s->g));
	if (!(W > 0))
		W = 1;
	best = worst = merit(d, nb, y, yp, F, row, m, W, &fres, &pres);
	if (!(worst < HUGE_VAL)) {
		rc = rq_err_set(e, RQ_ECOMPUTE, "statics: the forces are singular "
		    "or not finite at the start pose");
		goto out;
	}
	for (it = 0;; it++) {
		double amax = 0, alpha;
		*resid = fres / W;
		if (worst <= 1)
			break;
		/* round-off: a full step that no longer halves the residual
		 * ends it once it is near the tolerance */
		if (full && worst > 0.5 * prev && worst < 1e4)
			break;
		if (it >= MBD_STATIC_MAXIT) {
			rc = rq_err_set(e, RQ_ECOMPUTE, "statics: Newton did not "
			    "converge in %d iterations (force residual %.3g of the "
			    "weight, constraints %.3g m)", it, fres / W, pres);
			goto out;
		}
		prev = worst;
		if (mbd_dae_jac_csc(d, 0, 0, y, yp, J) != 0) {
			rc = rq_err_set(e, RQ_ECOMPUTE, "statics: the Jacobian is "
			    "not finite at Newton iteration %d", it);
			goto out;
		}
		for (i = 0; i < m; i++)
			rhs[i] = -F[row[i]];
		/* the held coordinates: dr_k = 0, or the turn about the body's
		 * axis k, 2 G(p) dp (Haug eq. 6.3.18), = 0 */
		for (k = 0; k < nfree; k++) {
			int hb = freed[k][0], hc = freed[k][1];
			const double *p = y + mbd_iq(hb) + 3;
			double G[3][4] = { { -p[1], p[0], p[3], -p[2] },
				{ -p[2], -p[3], p[0], p[1] },
				{ -p[3], p[2], -p[1], p[0] } };
			rhs[m + k] = 0;
			for (j = 0; j < 4; j++)
				fv[4 * k + j] = hc < 3 ? 1 : 2 * G[hc - 3][j];
		}
		for (j = 0; j < nnzA; j++)
			A[j] = src[j] >= 0 ? J[src[j]] : fv[-1 - src[j]];
		equilibrate(nc, Ap, Ai, A, rhs, cs, rmax);
		klu_l_free_numeric(&Nu, &Cm);
		if (!(Nu = klu_l_factor(Ap, Ai, A, Sy, &Cm)) ||
		    !klu_l_solve(Sy, Nu, nc, 1, rhs, &Cm)) {
			rc = Cm.status == KLU_OUT_OF_MEMORY ?
			    rq_err_set(e, RQ_ENOMEM, "out of memory") :
			    rq_err_set(e, RQ_ECOMPUTE, "statics: the equilibrium "
			    "equations are singular at Newton iteration %d (a body "
			    "free to move at rest?)", it);
			goto out;
		}
		/* the step, at most MBD_STATIC_DMAX in any position, taken if
		 * the residual grows less than tenfold (Newton's largest row need
		 * not fall at every step), else halved until the residual
		 * decreases (a tire that leaves or meets the road in the step
		 * changes the forces more than the Jacobian says).  The growth
		 * is allowed only from the lowest residual met so far (a simple
		 * watchdog, after Chamberlain, Powell, Lemarechal & Pedersen,
		 * Math. Prog. Study 16, 1982): else two capped steps can undo each
		 * other for ever (two of the study's 400 rough OU roads cycled
		 * between 0.53 and 0.80 of the weight) */
		for (j = 0; j < nc; j++) {
			rhs[j] *= cs[j];
			if (col[j] < 7L * nb && col[j] % 7 < 3)
				amax = fmax(amax, fabs(rhs[j]));
		}
		alpha = amax > MBD_STATIC_DMAX ? MBD_STATIC_DMAX / amax : 1;
		stuck = 0;
		for (k = 0;; k++) {
			double w2, f2, p2;
			memcpy(yt, y, (size_t)n * sizeof *yt);
			for (j = 0; j < nc; j++)
				yt[col[j]] += alpha * rhs[j];
			w2 = merit(d, nb, yt, yp, F, row, m, W, &f2, &p2);
			if (!(w2 < worst) && k == MBD_STATIC_HALVE &&
			    worst < MBD_STATIC_FLOOR)
			{
				stuck = 1;   /* the round-off floor */
				break;
			}
			if (w2 < worst || (k == 0 && worst <= best &&
			    w2 < 10 * worst) || k == MBD_STATIC_HALVE) {
				if (!(w2 < HUGE_VAL)) {
					rc = rq_err_set(e, RQ_ECOMPUTE, "statics: the forces "
					    "are singular or not finite at Newton iteration "
					    "%d", it);
					goto out;
				}
				if (w2 < best)
					best = w2;
				memcpy(y, yt, (size_t)n * sizeof *y);
				full = alpha == 1;
				worst = w2;
				fres = f2;
				pres = p2;
				break;
			}
			alpha *= 0.5;
		}
		if (stuck)
			break;
	}
	*iters = it;
	for (b = 0; b < nb; b++) {
		const double *p = y + mbd_iq(b) + 3;
		double pn = sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2] +
		    p[3] * p[3]);
		v3_copy(s->body[b].r0, y + mbd_iq(b));
		for (k = 0; k < 4; k++)
			s->body[b].p0[k] = p[k] / pn;
	}
out:
	if (d)
		mbd_dae_keep(s, d);     /* the run's plan */
	free(q);
	free(y);
	free(yp);
	free(F);
	free(J);
	free(row);
	free(col);
	free(drop);
	free(A);
	free(Ap);
	free(Ai);
	free(src);
	free(rinv);
	free(next);
	free(fv);
	klu_l_free_numeric(&Nu, &Cm);
	klu_l_free_symbolic(&Sy, &Cm);
	free(rhs);
	free(rmax);
	free(cs);
	free(yt);
	return rc;
}
