/*
 * mbd_out.c — output channels: their canonical names (mbd-model(5)),
 * the aliases of the [output] section, selection by fnmatch patterns,
 * and their values at a state: body positions, Tait-Bryan angles,
 * velocities, accelerations and kinetic energy; marker positions; joint
 * coordinates (revolute angles unwrapped) and reactions from lambda in a
 * marker frame; force element forces and deflections; energies.
 */
#include "mbd_int.h"

#include <fnmatch.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

static const char *const body_comp[] = { "x", "y", "z", "roll", "pitch",
	"yaw", "vx", "vy", "vz", "wx", "wy", "wz", "ax", "ay", "az", "dwx",
	"dwy", "dwz", "ke" };
#define NBODYC 19
static const char *const joint_comp[] = { "angle", "disp", "fx", "fy", "fz",
	"tx", "ty", "tz" };
static const char *const spring_comp[] = { "f", "defl", "length", "vel" };
static const char *const bushing_comp[] = { "fx", "fy", "fz", "tx", "ty",
	"tz", "dx", "dy", "dz", "rx", "ry", "rz" };
static const char *const load_comp[] = { "fx", "fy", "fz" };
static const char *const torque_comp[] = { "tx", "ty", "tz" };
static const char *const energy_comp[] = { "ke", "pe", "energy" };

static int
add_ch(mbd_system *s, const char *a, const char *b, int kind, int index,
    int comp, rq_err *e)
{
	mbd_channel *c;
	size_t n = strlen(a) + (b ? strlen(b) + 1 : 0) + 1;

	if (s->nch >= s->chcap) {
		size_t nc = s->nch >= 32 ? 2 * s->nch : 64;
		mbd_channel *nv = realloc(s->ch, nc * sizeof *nv);
		if (!nv)
			return rq_err_set(e, RQ_ENOMEM, "out of memory");
		s->ch = nv;
		s->chcap = nc;
	}
	c = &s->ch[s->nch];
	if (!(c->name = malloc(n)))
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	if (b)
		snprintf(c->name, n, "%s.%s", a, b);
	else
		snprintf(c->name, n, "%s", a);
	c->kind = kind;
	c->index = index;
	c->comp = comp;
	c->alias_of = -1;
	s->nch++;
	return RQ_OK;
}

/* ---- the name index: open addressing over ch[0..hashed), slots hold
 * k + 1 (0 empty), at most half full; brought up to date on use (the
 * channels are only ever appended).  An alias's two name searches had
 * scanned every channel: 123 aliases, 10 M instructions, a twentieth of
 * a vehicle's start-up. */

static size_t
name_hash(const char *p)
{
	size_t h = 2166136261u;         /* FNV-1a */

	for (; *p; p++)
		h = (h ^ (unsigned char)*p) * 16777619u;
	return h;
}

static void
hash_put(size_t *slot, size_t nslot, const char *name, size_t k)
{
	size_t i = name_hash(name) & (nslot - 1);

	while (slot[i])
		i = (i + 1) & (nslot - 1);
	slot[i] = k + 1;
}

/* -1 out of memory */
static int
hash_update(mbd_system *s)
{
	size_t k;

	if (!s->chash || 2 * s->nch > s->nhash) {
		size_t ns = 64, *sl;
		while (ns < 4 * s->nch)
			ns *= 2;
		if (!(sl = calloc(ns, sizeof *sl)))
			return -1;
		free(s->chash);
		s->chash = sl;
		s->nhash = ns;
		s->hashed = 0;
	}
	for (k = s->hashed; k < s->nch; k++)
		hash_put(s->chash, s->nhash, s->ch[k].name, k);
	s->hashed = s->nch;
	return 0;
}

/* The channels named name, in [lo, hi), one per call: *pos is the probe
 * position (start with SIZE_MAX); -1 when no more. */
static long
hash_next(const mbd_system *s, const char *name, size_t lo, size_t hi,
    size_t *pos)
{
	size_t i = *pos == SIZE_MAX ? name_hash(name) & (s->nhash - 1) :
	    (*pos + 1) & (s->nhash - 1);

	for (; s->chash[i]; i = (i + 1) & (s->nhash - 1)) {
		size_t k = s->chash[i] - 1;
		if (k >= lo && k < hi && strcmp(s->ch[k].name, name) == 0) {
			*pos = i;
			return (long)k;
		}
	}
	*pos = i;
	return -1;
}

int
mbd_channels_build(mbd_system *s, rq_err *e)
{
	int k, c, rc;

	for (k = 0; k < s->nb; k++)
		for (c = 0; c < NBODYC; c++)
			if ((rc = add_ch(s, s->body[k].name, body_comp[c],
			    CH_BODY, k, c, e)) != RQ_OK)
				return rc;
	for (k = 0; k < s->nmk; k++)
		for (c = 0; c < 3; c++)
			if ((rc = add_ch(s, s->mk[k].name, body_comp[c],
			    CH_MARKER, k, c, e)) != RQ_OK)
				return rc;
	for (k = 0; k < s->nj; k++) {
		int t = s->jt[k].type;
		for (c = 0; c < 8; c++) {
			if (c == 0 && t != JT_REVOLUTE && t != JT_CYLINDRICAL)
				continue;
			if (c == 1 && t != JT_PRISMATIC && t != JT_CYLINDRICAL)
				continue;
			if ((rc = add_ch(s, s->jt[k].name, joint_comp[c],
			    CH_JOINT, k, c, e)) != RQ_OK)
				return rc;
		}
	}
	for (k = 0; k < s->nf; k++) {
		const char *const *names;
		int n;
		switch (s->fe[k].type) {
		case FT_SPRING: names = spring_comp; n = 4; break;
		case FT_BUSHING: names = bushing_comp; n = 12; break;
		case FT_FORCE: names = load_comp; n = 3; break;
		default: names = torque_comp; n = 3;
		}
		for (c = 0; c < n; c++)
			if ((rc = add_ch(s, s->fe[k].name, names[c],
			    CH_FORCE, k, c, e)) != RQ_OK)
				return rc;
	}
	for (c = 0; c < 3; c++)
		if ((rc = add_ch(s, energy_comp[c], NULL, CH_ENERGY, 0, c,
		    e)) != RQ_OK)
			return rc;
	return RQ_OK;
}

int
mbd_channel_add_alias(mbd_system *s, const char *alias, const char *target,
    rq_err *e)
{
	size_t ncanon = s->nch - s->nalias, pos = SIZE_MAX;
	long found, k;
	int rc;

	if (hash_update(s) != 0)
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	/* an alias may repeat its own target's name (ke = ke) */
	while ((k = hash_next(s, alias, 0, s->nch, &pos)) >= 0)
		if ((size_t)k >= ncanon || strcmp(alias, target) != 0)
			return rq_err_set(e, RQ_EDATA, "the name '%s' is already a "
			    "channel", alias);
	pos = SIZE_MAX;
	found = -1;     /* the last of equal names, as a scan had it */
	while ((k = hash_next(s, target, 0, ncanon, &pos)) >= 0)
		if (k > found)
			found = k;
	if (found < 0)
		return rq_err_set(e, RQ_EDATA, "no channel '%s' (body.x, "
		    "joint.angle, spring.f, ke, ...: see mbd-model(5))", target);
	if ((rc = add_ch(s, alias, NULL, s->ch[found].kind,
	    s->ch[found].index, s->ch[found].comp, e)) != RQ_OK)
		return rc;
	s->ch[s->nch - 1].alias_of = (int)found;
	s->nalias++;
	return RQ_OK;
}

/* Channel i of the public numbering: aliases first, then canonical. */
static const mbd_channel *
chan(const mbd_system *s, size_t i)
{
	size_t ncanon = s->nch - s->nalias;

	return i < s->nalias ? &s->ch[ncanon + i] : &s->ch[i - s->nalias];
}

size_t
mbd_channel_count(const mbd_system *s)
{
	return s->nch;
}

const char *
mbd_channel_name(const mbd_system *s, size_t i)
{
	return chan(s, i)->name;
}

size_t
mbd_channel_default(const mbd_system *s, size_t *idx)
{
	size_t k, n = s->nalias ? s->nalias : s->nch;

	for (k = 0; k < n; k++)
		idx[k] = k;
	return n;
}

long
mbd_channel_select(const mbd_system *s, const char *patterns, size_t *idx,
    rq_err *e)
{
	char *buf, *p, *q;
	size_t k, m, n = 0;

	if (!(buf = malloc(strlen(patterns) + 1)))
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	strcpy(buf, patterns);
	for (p = buf;; p = q + 1) {
		int hit = 0;
		if ((q = strchr(p, ',')))
			*q = '\0';
		/* t, the first column, is always written */
		if (strcmp(p, "t") == 0) {
			if (!q)
				break;
			continue;
		}
		for (k = 0; k < s->nch; k++) {
			if (fnmatch(p, mbd_channel_name(s, k), 0) != 0)
				continue;
			hit = 1;
			/* one column per name (an alias may repeat its channel's) */
			for (m = 0; m < n; m++)
				if (strcmp(mbd_channel_name(s, idx[m]),
				    mbd_channel_name(s, k)) == 0)
					break;
			if (m == n)
				idx[n++] = k;
		}
		if (!hit) {
			rq_err_set(e, RQ_EARG, "-c: no channel matches '%s'", p);
			free(buf);
			return RQ_EARG;
		}
		if (!q)
			break;
	}
	free(buf);
	return (long)n;
}

/* ---- values -------------------------------------------------------------- */

static void
marker_frame(const mbd_system *s, mbd_dae *d, int m, double *P, double *AM)
{
	const mbd_marker *mk = &s->mk[m];
	const mbd_bstate *b = mbd_dae_bstate(d, mk->body);
	double t[3];

	m3_mul_v(t, b->A, mk->s);
	v3_add(P, b->r, t);
	if (AM)
		m3_mul(AM, b->A, mk->C);
}

double
mbd_joint_angle(const mbd_system *s, const mbd_dae *d, int j)
{
	const mbd_joint *jt = &s->jt[j];
	double P[3], Ai[9], Aj[9];

	if (jt->type != JT_REVOLUTE && jt->type != JT_CYLINDRICAL)
		return 0;
	marker_frame(s, (mbd_dae *)d, jt->mi, P, Ai);
	marker_frame(s, (mbd_dae *)d, jt->mj, P, Aj);
	/* x_j . y_i, x_j . x_i */
	return atan2(Ai[1] * Aj[0] + Ai[4] * Aj[3] + Ai[7] * Aj[6],
	    Ai[0] * Aj[0] + Ai[3] * Aj[3] + Ai[6] * Aj[6]);
}

/* a - ref wrapped into (-pi, pi] */
static double
wrap(double a)
{
	return a - 2 * MBD_PI * floor((a + MBD_PI) / (2 * MBD_PI));
}

static double
joint_value(const mbd_system *s, mbd_dae *d, double t, const double *y,
    const double *unwrap, int j, int comp)
{
	const mbd_joint *jt = &s->jt[j];
	double Pi[3], Pj[3], Ai[9], F[3] = { 0, 0, 0 }, n[3] = { 0, 0, 0 };
	double T[3], sI[3], AR[9], PR[3], o3[3];
	int p, r, k, c;

	if (comp == 0)
		return unwrap[j] + wrap(mbd_joint_angle(s, d, j) - unwrap[j]);
	if (comp == 1) {
		marker_frame(s, d, jt->mi, Pi, Ai);
		marker_frame(s, d, jt->mj, Pj, NULL);
		return Ai[2] * (Pj[0] - Pi[0]) + Ai[5] * (Pj[1] - Pi[1]) +
		    Ai[8] * (Pj[2] - Pi[2]);
	}
	/* reaction on the body of marker i: -Phi_x^T lambda */
	for (p = jt->prim0; p < jt->prim0 + jt->nprim; p++) {
		const mbd_prim *pr = &s->pr[p];
		mbd_prim_out o;
		mbd_prim_eval(pr, mbd_dae_bstate(d, pr->bi),
		    mbd_dae_bstate(d, pr->bj), t, 0, &o);
		for (r = 0; r < pr->nrow; r++) {
			int kk = s->kept[pr->row + r];
			double lam;
			if (kk < 0)
				continue;
			lam = y[mbd_il(s->nb, kk)];
			for (k = 0; k < 3; k++) {
				F[k] -= o.jac[r][k] * lam;
				n[k] -= o.jac[r][3 + k] * lam;
			}
		}
	}
	{
		const mbd_bstate *bi = mbd_dae_bstate(d, s->mk[jt->mi].body);
		m3_mul_v(T, bi->A, n);
		m3_mul_v(sI, bi->A, s->mk[jt->mi].s);
		v3_cross(o3, sI, F);
		v3_sub(T, T, o3);
	}
	marker_frame(s, d, jt->report, PR, AR);
	c = comp - 2;
	return c < 3 ? AR[c] * F[0] + AR[3 + c] * F[1] + AR[6 + c] * F[2] :
	    AR[c - 3] * T[0] + AR[c] * T[1] + AR[c + 3] * T[2];
}

static double
body_ke(const mbd_system *s, const mbd_bstate *b, int k)
{
	double Jw[3];

	m3_mul_v(Jw, s->body[k].J, b->w);
	return 0.5 * s->body[k].m * v3_dot(b->v, b->v) + 0.5 * v3_dot(b->w, Jw);
}

static double
energy(const mbd_system *s, mbd_dae *d, double t, int comp)
{
	double ke = 0, pe = 0;
	int k;

	for (k = 0; k < s->nb; k++) {
		const mbd_bstate *b = mbd_dae_bstate(d, k);
		ke += body_ke(s, b, k);
		pe -= s->body[k].m * v3_dot(s->g, b->r);
	}
	if (comp == 0)
		return ke;
	for (k = 0; k < s->nf; k++) {
		const mbd_force *f = &s->fe[k];
		mbd_force_out o;
		int bj = f->mj >= 0 ? s->mk[f->mj].body : MBD_GROUND;
		if (mbd_force_eval(s, f, mbd_dae_bstate(d, s->mk[f->mi].body),
		    mbd_dae_bstate(d, bj), t, MBD_FE_PE, &o) == 0)
			pe += o.pe;
		else
			pe = NAN;
	}
	return comp == 1 ? pe : ke + pe;
}

void
mbd_channels_eval(const mbd_system *s, mbd_dae *d, double t, const double *y,
    const double *yp, const double *unwrap, const size_t *idx, size_t n,
    double *out)
{
	size_t i;
	/* the last force element evaluated, for its other components (a
	 * bushing's six channels come together) */
	int last_f = -1, last_ok = 0;
	mbd_force_out o;
	double AR[9];

	mbd_dae_states(d, y, yp);
	for (i = 0; i < n; i++) {
		const mbd_channel *c = chan(s, idx[i]);
		const mbd_bstate *b;
		double v = NAN, P[3];
		switch (c->kind) {
		case CH_BODY:
			b = mbd_dae_bstate(d, c->index);
			switch (c->comp) {
			case 0: case 1: case 2:
				v = b->r[c->comp];
				break;
			case 3: /* roll, pitch, yaw: A = Rz(yaw) Ry(pitch) Rx(roll) */
				v = atan2(b->A[7], b->A[8]);
				break;
			case 4:
				v = asin(fmax(-1, fmin(1, -b->A[6])));
				break;
			case 5:
				v = atan2(b->A[3], b->A[0]);
				break;
			case 6: case 7: case 8:
				v = b->v[c->comp - 6];
				break;
			case 9: case 10: case 11:
				v = b->wg[c->comp - 9];
				break;
			case 12: case 13: case 14:
				v = b->vd[c->comp - 12];
				break;
			case 15: case 16: case 17: {
				double wd[3];
				m3_mul_v(wd, b->A, b->wd);
				v = wd[c->comp - 15];
				break;
			}
			default:
				v = body_ke(s, b, c->index);
			}
			break;
		case CH_MARKER:
			marker_frame(s, d, c->index, P, NULL);
			v = P[c->comp];
			break;
		case CH_JOINT:
			v = joint_value(s, d, t, y, unwrap, c->index, c->comp);
			break;
		case CH_FORCE: {
			const mbd_force *f = &s->fe[c->index];
			int bj = f->mj >= 0 ? s->mk[f->mj].body : MBD_GROUND;
			if (c->index != last_f) {
				last_f = c->index;
				last_ok = mbd_force_eval(s, f, mbd_dae_bstate(d,
				    s->mk[f->mi].body), mbd_dae_bstate(d, bj), t, 0,
				    &o) == 0;
				if (last_ok && f->type == FT_BUSHING)
					marker_frame(s, d, f->report, P, AR);
			}
			if (!last_ok)
				break;
			if (f->type == FT_BUSHING && c->comp < 6) {
				const double *vec = o.val + (c->comp < 3 ? 0 : 3);
				int a = c->comp % 3;
				v = AR[a] * vec[0] + AR[3 + a] * vec[1] +
				    AR[6 + a] * vec[2];
			} else {
				v = o.val[c->comp];
			}
			break;
		}
		case CH_USER:
			v = mbd_dae_user_out(d, c->index, t, y)[c->comp];
			break;
		default:
			v = energy(s, d, t, c->comp);
		}
		out[i] = v;
	}
}
