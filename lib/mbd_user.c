/*
 * mbd_user.c — user elements (mbd.h): force elements written by the
 * caller as a callback, with auxiliary ODE states.  The engine sees a
 * user element as generalised forces Q on its bodies (force in ground
 * axes, torque about the CoM in body axes) and as the right-hand side
 * sdot of its auxiliary states, both functions of the body coordinates
 * x = (r, pi'), the velocities (v, w') and the states s.
 *
 * Jacobian: forward differences, one callback per coordinate (12 per
 * body, one per auxiliary state).  A rotation coordinate pi' is
 * perturbed by turning the body about its own axis (A -> A exp(h e_k^),
 * mbd_quat_rotate), the engine's definition of the velocity coordinates
 * (mbd_int.h), with the body-axes angular velocity w' held, so that the
 * ground-axes w = A w' turns with the body, as it does in the engine.
 * Step sizes as Dennis & Schnabel, "Numerical Methods for Unconstrained
 * Optimization" (1983), sec. 5.4: sqrt(eps) times the magnitude of the
 * coordinate (at least 1).
 */
#include "mbd_int.h"

#include <float.h>
#include <stdio.h>
#include <stdlib.h>

/* Relative forward-difference step (sqrt of the double epsilon). */
#define MBD_USER_FD_REL 1.4901161193847656e-08

void
mbd_ubody_from(mbd_ubody *u, const mbd_bstate *b)
{
	v3_copy(u->r, b->r);
	memcpy(u->A, b->A, sizeof u->A);
	v3_copy(u->v, b->v);
	m3_mul_v(u->w, b->A, b->w);
}

int
mbd_user_eval(const mbd_user *u, double t, const mbd_bstate *const *st,
    const double *sa, double *Q, double *sdot, double *out)
{
	mbd_ubody ub[MBD_USER_MAXB];
	double F[6 * MBD_USER_MAXB];
	int b, rc;

	for (b = 0; b < u->nbody; b++)
		mbd_ubody_from(&ub[b], st[b]);
	memset(F, 0, 6 * (size_t)u->nbody * sizeof *F);
	if (u->naux)
		memset(sdot, 0, (size_t)u->naux * sizeof *sdot);
	rc = u->fn(u->ctx, t, ub, sa, F, sdot, out);
	for (b = 0; b < u->nbody; b++) {
		v3_copy(Q + 6 * b, F + 6 * b);
		/* torque: ground axes -> body axes */
		m3t_mul_v(Q + 6 * b + 3, st[b]->A, F + 6 * b + 3);
	}
	for (b = 0; b < 6 * u->nbody; b++)
		if (!isfinite(Q[b]))
			return 1;
	for (b = 0; b < u->naux; b++)
		if (!isfinite(sdot[b]))
			return 1;
	return rc != 0;
}

int
mbd_user_jac_body(const mbd_user *u, double t, const mbd_bstate *const *st,
    const double *sa, int c, const double *Q0, const double *sd0,
    double (*Jx)[12])
{
	const mbd_bstate *pst[MBD_USER_MAXB];
	mbd_bstate w;
	double Q[6 * MBD_USER_MAXB], sd[MBD_USER_MAXAUX];
	int k, i, nr = 6 * u->nbody, rc = 0;

	memcpy(pst, st, (size_t)u->nbody * sizeof *pst);
	for (k = 0; k < 12; k++) {
		double h;
		w = *st[c];
		if (k < 3) {
			h = MBD_USER_FD_REL * fmax(1, fabs(w.r[k]));
			w.r[k] += h;
		} else if (k < 6) {
			double dpi[3] = { 0, 0, 0 }, n;
			h = MBD_USER_FD_REL;
			dpi[k - 3] = h;
			n = sqrt(w.pn2);
			mbd_quat_rotate(w.p, dpi);
			for (i = 0; i < 4; i++)
				w.p[i] *= n;    /* keep |p|: A depends on p/|p| */
			mbd_quat_to_A(w.A, w.p);
			m3_mul_v(w.wg, w.A, w.w);
		} else if (k < 9) {
			h = MBD_USER_FD_REL * fmax(1, fabs(w.v[k - 6]));
			w.v[k - 6] += h;
		} else {
			h = MBD_USER_FD_REL * fmax(1, fabs(w.w[k - 9]));
			w.w[k - 9] += h;
			m3_mul_v(w.wg, w.A, w.w);
		}
		pst[c] = &w;
		if (mbd_user_eval(u, t, pst, sa, Q, sd, NULL) != 0)
			rc = 1;
		for (i = 0; i < nr; i++)
			Jx[i][k] = (Q[i] - Q0[i]) / h;
		for (i = 0; i < u->naux; i++)
			Jx[nr + i][k] = (sd[i] - sd0[i]) / h;
	}
	return rc;
}

int
mbd_user_jac_aux(const mbd_user *u, double t, const mbd_bstate *const *st,
    const double *sa, int k, const double *Q0, const double *sd0, double *col)
{
	double s[MBD_USER_MAXAUX], Q[6 * MBD_USER_MAXB], sd[MBD_USER_MAXAUX], h;
	int i, nr = 6 * u->nbody, rc;

	memcpy(s, sa, (size_t)u->naux * sizeof *s);
	h = MBD_USER_FD_REL * fmax(1, fabs(s[k]));
	s[k] += h;
	rc = mbd_user_eval(u, t, st, s, Q, sd, NULL);
	for (i = 0; i < nr; i++)
		col[i] = (Q[i] - Q0[i]) / h;
	for (i = 0; i < u->naux; i++)
		col[nr + i] = (sd[i] - sd0[i]) / h;
	return rc;
}

int
mbd_dae_user_apply(const mbd_system *s, const mbd_bstate *bs,
    const mbd_bstate *ground, double t, const double *sa, double *Q,
    double *sdot)
{
	int j, b, k, rc = 0;

	(void)ground;
	for (j = 0; j < s->nu; j++) {
		const mbd_user *u = &s->us[j];
		const mbd_bstate *st[MBD_USER_MAXB];
		double Qu[6 * MBD_USER_MAXB];
		if (u->probe)
			continue;
		for (b = 0; b < u->nbody; b++)
			st[b] = &bs[u->body[b]];
		if (mbd_user_eval(u, t, st, sa + u->aux0, Qu, sdot + u->aux0,
		    NULL) != 0)
			rc = 1;
		if (Q)
			for (b = 0; b < u->nbody; b++)
				for (k = 0; k < 6; k++)
					Q[6 * u->body[b] + k] += Qu[6 * b + k];
	}
	return rc;
}

/* ---- building ------------------------------------------------------------ */

int
mbd_body_find(const mbd_system *s, const char *name)
{
	int b;

	for (b = 0; b < s->nb; b++)
		if (strcmp(s->body[b].name, name) == 0)
			return b;
	return -1;
}

double
mbd_system_mass(const mbd_system *s)
{
	double m = 0;
	int b;

	for (b = 0; b < s->nb; b++)
		m += s->body[b].m;
	return m;
}

void
mbd_body_set_velocity(mbd_system *s, int b, const double *v0,
    const double *w0)
{
	v3_copy(s->body[b].v0, v0);
	v3_copy(s->body[b].w0, w0);
}

static char *
dup(const char *a)
{
	char *p = malloc(strlen(a) + 1);

	if (p)
		strcpy(p, a);
	return p;
}

static int
name_used(const mbd_system *s, const char *name)
{
	int k;

	for (k = 0; k < s->nb; k++)
		if (strcmp(s->body[k].name, name) == 0)
			return 1;
	for (k = 0; k < s->nj; k++)
		if (strcmp(s->jt[k].name, name) == 0)
			return 1;
	for (k = 0; k < s->nf; k++)
		if (strcmp(s->fe[k].name, name) == 0)
			return 1;
	for (k = 0; k < s->nu; k++)
		if (strcmp(s->us[k].name, name) == 0)
			return 1;
	return 0;
}

static void
user_clear(mbd_user *u)
{
	int k;

	free(u->name);
	free(u->s0);
	if (u->outname)
		for (k = 0; k < u->nout; k++)
			free(u->outname[k]);
	free(u->outname);
}

int
mbd_system_add_user(mbd_system *s, const char *name,
    const char *const *bodies, int nbody, int naux, const double *s0,
    int nout, const char *const *outname, mbd_user_fn fn, void *ctx,
    rq_err *e)
{
	mbd_user u, *nu;
	mbd_channel *nc;
	size_t need, k;
	int b, c;

	if (s->nalias)
		return rq_err_set(e, RQ_EARG, "user element '%s': added after "
		    "the channel aliases", name);
	if (!name || !*name || strchr(name, '.') || name_used(s, name))
		return rq_err_set(e, RQ_EARG, "user element '%s': the name is "
		    "empty, holds a dot or is in use", name ? name : "");
	if (nbody < 1 || nbody > MBD_USER_MAXB || naux < 0 ||
	    naux > MBD_USER_MAXAUX || nout < 0 || !fn)
		return rq_err_set(e, RQ_EARG, "user element '%s': %d bodies and "
		    "%d states (1..%d and 0..%d)", name, nbody, naux,
		    MBD_USER_MAXB, MBD_USER_MAXAUX);
	memset(&u, 0, sizeof u);
	u.nbody = nbody;
	for (b = 0; b < nbody; b++) {
		if ((u.body[b] = mbd_body_find(s, bodies[b])) < 0)
			return rq_err_set(e, RQ_EARG, "user element '%s': no body "
			    "'%s'", name, bodies[b]);
		for (c = 0; c < b; c++)
			if (u.body[c] == u.body[b])
				return rq_err_set(e, RQ_EARG, "user element '%s': "
				    "body '%s' twice", name, bodies[b]);
	}
	u.naux = naux;
	u.aux0 = s->naux;
	u.nout = nout;
	u.fn = fn;
	u.ctx = ctx;
	u.name = dup(name);
	u.s0 = calloc((size_t)naux + 1, sizeof *u.s0);
	u.outname = calloc((size_t)nout + 1, sizeof *u.outname);
	if (!u.name || !u.s0 || !u.outname)
		goto oom;
	if (naux && s0)
		memcpy(u.s0, s0, (size_t)naux * sizeof *s0);
	for (c = 0; c < nout; c++)
		if (!(u.outname[c] = dup(outname[c])))
			goto oom;
	/* channels NAME.OUT, appended to the canonical ones */
	need = s->nch + (size_t)nout;
	if (need > s->chcap) {
		if (!(nc = realloc(s->ch, (need ? need : 1) * sizeof *nc)))
			goto oom;
		s->ch = nc;
		s->chcap = need;
	}
	if (!(nu = realloc(s->us, ((size_t)s->nu + 1) * sizeof *nu)))
		goto oom;
	s->us = nu;
	for (c = 0; c < nout; c++) {
		mbd_channel *ch = &s->ch[s->nch + (size_t)c];
		size_t n = strlen(name) + strlen(outname[c]) + 2;
		if (!(ch->name = malloc(n))) {
			for (k = 0; k < (size_t)c; k++)
				free(s->ch[s->nch + k].name);
			goto oom;
		}
		snprintf(ch->name, n, "%s.%s", name, outname[c]);
		ch->kind = CH_USER;
		ch->index = s->nu;
		ch->comp = c;
		ch->alias_of = -1;
	}
	s->nch = need;
	s->us[s->nu++] = u;
	s->naux += naux;
	return RQ_OK;
oom:
	user_clear(&u);
	return rq_err_set(e, RQ_ENOMEM, "out of memory");
}

int
mbd_system_add_probe(mbd_system *s, const char *name,
    const char *const *bodies, int nbody, int nout,
    const char *const *outname, mbd_user_fn fn, void *ctx, rq_err *e)
{
	int rc = mbd_system_add_user(s, name, bodies, nbody, 0, NULL, nout,
	    outname, fn, ctx, e);

	if (rc == RQ_OK)
		s->us[s->nu - 1].probe = 1;
	return rc;
}

void
mbd_user_free_all(mbd_system *s)
{
	int k;

	for (k = 0; k < s->nu; k++)
		user_clear(&s->us[k]);
	free(s->us);
	s->us = NULL;
	s->nu = 0;
}

int
mbd_system_alias(mbd_system *s, const char *alias, const char *target,
    rq_err *e)
{
	return mbd_channel_add_alias(s, alias, target, e);
}
