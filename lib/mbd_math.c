/*
 * mbd_math.c — rotations (quaternion <-> matrix, exponential update,
 * logarithm) and the scalar functions of the engine: constants,
 * polynomials, sines and tabulated curves (piecewise linear or monotone
 * cubic Hermite), with first and second derivatives and integrals.
 */
#include "mbd_int.h"

#include <stdlib.h>
#include <string.h>

void
mbd_A_to_quat(double *p, const double *A)
{
	/* Shepperd (1978): pick the largest of 4 e0^2, 4 ei^2 for accuracy. */
	double tr = A[0] + A[4] + A[8], t[4], n;
	int k = 0, i;

	t[0] = 1 + tr;
	t[1] = 1 + 2 * A[0] - tr;
	t[2] = 1 + 2 * A[4] - tr;
	t[3] = 1 + 2 * A[8] - tr;
	for (i = 1; i < 4; i++)
		if (t[i] > t[k])
			k = i;
	n = 0.5 * sqrt(t[k]);
	switch (k) {
	case 0:
		p[0] = n;
		p[1] = (A[7] - A[5]) / (4 * n);
		p[2] = (A[2] - A[6]) / (4 * n);
		p[3] = (A[3] - A[1]) / (4 * n);
		break;
	case 1:
		p[1] = n;
		p[0] = (A[7] - A[5]) / (4 * n);
		p[2] = (A[1] + A[3]) / (4 * n);
		p[3] = (A[2] + A[6]) / (4 * n);
		break;
	case 2:
		p[2] = n;
		p[0] = (A[2] - A[6]) / (4 * n);
		p[1] = (A[1] + A[3]) / (4 * n);
		p[3] = (A[5] + A[7]) / (4 * n);
		break;
	default:
		p[3] = n;
		p[0] = (A[3] - A[1]) / (4 * n);
		p[1] = (A[2] + A[6]) / (4 * n);
		p[2] = (A[5] + A[7]) / (4 * n);
	}
	if (p[0] < 0)
		for (i = 0; i < 4; i++)
			p[i] = -p[i];
	n = sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2] + p[3] * p[3]);
	for (i = 0; i < 4; i++)
		p[i] /= n;
}

void
mbd_quat_mul(double *o, const double *p, const double *q)
{
	double r[4];

	r[0] = p[0] * q[0] - p[1] * q[1] - p[2] * q[2] - p[3] * q[3];
	r[1] = p[0] * q[1] + p[1] * q[0] + p[2] * q[3] - p[3] * q[2];
	r[2] = p[0] * q[2] - p[1] * q[3] + p[2] * q[0] + p[3] * q[1];
	r[3] = p[0] * q[3] + p[1] * q[2] - p[2] * q[1] + p[3] * q[0];
	memcpy(o, r, sizeof r);
}

void
mbd_quat_rotate(double *p, const double *dpi)
{
	double th = v3_norm(dpi), c = cos(0.5 * th), s, q[4], o[4], n;
	int i;

	/* sin(th/2)/th, by its series below 1e-4 (error < 1e-18) */
	s = th > 1e-4 ? sin(0.5 * th) / th : 0.5 - th * th / 48.0;
	q[0] = c;
	q[1] = s * dpi[0];
	q[2] = s * dpi[1];
	q[3] = s * dpi[2];
	/* body-axes rotation composes on the right */
	mbd_quat_mul(o, p, q);
	n = sqrt(o[0] * o[0] + o[1] * o[1] + o[2] * o[2] + o[3] * o[3]);
	for (i = 0; i < 4; i++)
		p[i] = o[i] / n;
}

void
mbd_rot_log(double *th, const double *R)
{
	double p[4], vn, ang;

	/* via the quaternion: robust near 0 and near pi */
	mbd_A_to_quat(p, R);
	vn = sqrt(p[1] * p[1] + p[2] * p[2] + p[3] * p[3]);
	ang = 2 * atan2(vn, p[0]);
	if (vn < 1e-12) {
		/* th = 2 v (1 + |v|^2/6 + ...) for small angles */
		v3_scale(th, 2.0, p + 1);
		return;
	}
	v3_scale(th, ang / vn, p + 1);
}

/* Inertias are written to 4-6 significant digits: a plate (I3 = I1 + I2
 * exactly) rounded to 5 digits can miss the triangle inequality by 1e-5
 * of its trace. */
#define MBD_INERTIA_SLACK 1e-5

/* The eigenvalues of the symmetric 3 x 3 A, ascending, by the
 * trigonometric solution of the characteristic cubic (Smith, "Eigenvalues
 * of a symmetric 3 x 3 matrix", CACM 4(4), 1961). */
static void
sym3_eig(const double *A, double *ev)
{
	double p1 = A[1] * A[1] + A[2] * A[2] + A[5] * A[5];
	double q = (A[0] + A[4] + A[8]) / 3, p2, p, B[9], r, phi, t;
	int i, j;

	p2 = (A[0] - q) * (A[0] - q) + (A[4] - q) * (A[4] - q) +
	    (A[8] - q) * (A[8] - q) + 2 * p1;
	p = sqrt(p2 / 6);
	if (!(p > 0)) {
		ev[0] = ev[1] = ev[2] = q;
		return;
	}
	for (i = 0; i < 9; i++)
		B[i] = (A[i] - (i % 4 == 0 ? q : 0)) / p;
	r = (B[0] * (B[4] * B[8] - B[5] * B[7]) -
	    B[1] * (B[3] * B[8] - B[5] * B[6]) +
	    B[2] * (B[3] * B[7] - B[4] * B[6])) / 2;
	phi = r <= -1 ? MBD_PI / 3 : r >= 1 ? 0 : acos(r) / 3;
	ev[2] = q + 2 * p * cos(phi);
	ev[0] = q + 2 * p * cos(phi + 2 * MBD_PI / 3);
	ev[1] = 3 * q - ev[0] - ev[2];
	for (i = 0; i < 2; i++)     /* round-off can swap neighbours */
		for (j = 0; j < 2 - i; j++)
			if (ev[j] > ev[j + 1]) {
				t = ev[j];
				ev[j] = ev[j + 1];
				ev[j + 1] = t;
			}
}

int
mbd_inertia_check(const double *J, double *ev)
{
	double e[3], tr;

	sym3_eig(J, e);
	if (ev)
		memcpy(ev, e, sizeof e);
	tr = e[0] + e[1] + e[2];
	if (!(e[0] > 0) || !(e[2] <= e[0] + e[1] + MBD_INERTIA_SLACK * tr))
		return -1;
	return 0;
}

/* ---- curves -------------------------------------------------------------- */

void
mbd_curve_free(mbd_curve *c)
{
	if (!c)
		return;
	free(c->name);
	free(c->x);
	free(c->y);
	free(c->d);
	free(c->cum);
	free(c);
}

/* Integral over [0, tau] (in units of t) of the cubic Hermite segment
 * with end values y0, y1 and end slopes (times h) m0, m1. */
static double
hermite_int(double y0, double y1, double m0, double m1, double tau)
{
	double t2 = tau * tau, t3 = t2 * tau, t4 = t3 * tau;

	return y0 * (t4 / 2 - t3 + tau) + m0 * (t4 / 4 - 2 * t3 / 3 + t2 / 2) +
	    y1 * (-t4 / 2 + t3) + m1 * (t4 / 4 - t3 / 3);
}

static double
sign(double a)
{
	return (a > 0) - (a < 0);
}

int
mbd_curve_build(mbd_curve *c, rq_err *e)
{
	size_t n = c->n, k;
	double *h = NULL, *del = NULL;

	if (n < 2)
		return rq_err_set(e, RQ_EDATA, "curve '%s': needs at least 2 "
		    "points", c->name);
	for (k = 1; k < n; k++)
		if (!(c->x[k] > c->x[k - 1]))
			return rq_err_set(e, RQ_EDATA, "curve '%s': x must increase "
			    "(x[%zu] = %g after %g)", c->name, k, c->x[k],
			    c->x[k - 1]);
	free(c->d);
	free(c->cum);
	c->d = malloc(n * sizeof *c->d);
	c->cum = malloc(n * sizeof *c->cum);
	h = malloc(n * sizeof *h);
	del = malloc(n * sizeof *del);
	if (!c->d || !c->cum || !h || !del) {
		free(h);
		free(del);
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	}
	for (k = 0; k + 1 < n; k++) {
		h[k] = c->x[k + 1] - c->x[k];
		del[k] = (c->y[k + 1] - c->y[k]) / h[k];
	}
	if (!c->pchip || n == 2) {
		/* linear: slope of the segment to the right (left at the end) */
		for (k = 0; k + 1 < n; k++)
			c->d[k] = del[k];
		c->d[n - 1] = del[n - 2];
	} else {
		/* Fritsch-Carlson: weighted harmonic mean of the neighbouring
		 * secants where they agree in sign, else 0 (the form of
		 * Fritsch & Butland 1984, as in MATLAB's pchip). */
		for (k = 1; k + 1 < n; k++) {
			if (del[k - 1] * del[k] <= 0) {
				c->d[k] = 0;
			} else {
				double w1 = 2 * h[k] + h[k - 1], w2 = h[k] + 2 * h[k - 1];
				c->d[k] = (w1 + w2) / (w1 / del[k - 1] + w2 / del[k]);
			}
		}
		/* ends: three-point formula, kept shape-preserving */
		for (k = 0; k < 2; k++) {
			size_t i = k ? n - 1 : 0, a = k ? n - 2 : 0, b = k ? n - 3 : 1;
			double d = ((2 * h[a] + h[b]) * del[a] - h[a] * del[b]) /
			    (h[a] + h[b]);
			if (sign(d) != sign(del[a]))
				d = 0;
			else if (sign(del[a]) != sign(del[b]) &&
			    fabs(d) > fabs(3 * del[a]))
				d = 3 * del[a];
			c->d[i] = d;
		}
	}
	c->cum[0] = 0;
	for (k = 0; k + 1 < n; k++)
		c->cum[k + 1] = c->cum[k] + h[k] * (c->pchip ?
		    hermite_int(c->y[k], c->y[k + 1], h[k] * c->d[k],
		    h[k] * c->d[k + 1], 1.0) : 0.5 * (c->y[k] + c->y[k + 1]));
	free(h);
	free(del);
	return RQ_OK;
}

/* Segment of x: the k with x[k] <= x < x[k+1], clamped to [0, n-2]. */
static size_t
curve_seg(const mbd_curve *c, double x)
{
	size_t lo = 0, hi = c->n - 1;

	while (hi - lo > 1) {
		size_t mid = (lo + hi) / 2;
		if (x < c->x[mid])
			hi = mid;
		else
			lo = mid;
	}
	return lo;
}

static void
curve_eval(const mbd_curve *c, double x, double out[3])
{
	size_t k;
	double h, t, y0, y1, m0, m1;

	if (x <= c->x[0] || x >= c->x[c->n - 1]) {
		size_t i = x <= c->x[0] ? 0 : c->n - 1;
		out[0] = c->y[i] + c->d[i] * (x - c->x[i]);
		out[1] = c->d[i];
		out[2] = 0;
		return;
	}
	k = curve_seg(c, x);
	h = c->x[k + 1] - c->x[k];
	t = (x - c->x[k]) / h;
	y0 = c->y[k];
	y1 = c->y[k + 1];
	if (!c->pchip) {
		out[0] = y0 + (y1 - y0) * t;
		out[1] = (y1 - y0) / h;
		out[2] = 0;
		return;
	}
	m0 = h * c->d[k];
	m1 = h * c->d[k + 1];
	/* cubic Hermite basis h00, h10, h01, h11 and derivatives */
	out[0] = y0 * (2 * t * t * t - 3 * t * t + 1) +
	    m0 * (t * t * t - 2 * t * t + t) + y1 * (-2 * t * t * t + 3 * t * t) +
	    m1 * (t * t * t - t * t);
	out[1] = (y0 * (6 * t * t - 6 * t) + m0 * (3 * t * t - 4 * t + 1) +
	    y1 * (-6 * t * t + 6 * t) + m1 * (3 * t * t - 2 * t)) / h;
	out[2] = (y0 * (12 * t - 6) + m0 * (6 * t - 4) + y1 * (-12 * t + 6) +
	    m1 * (6 * t - 2)) / (h * h);
}

/* Integral of the curve from x[0] to x (negative below x[0]). */
static double
curve_cum(const mbd_curve *c, double x)
{
	size_t k, n = c->n;
	double h, t;

	if (x <= c->x[0]) {
		double dx = x - c->x[0];
		return c->y[0] * dx + 0.5 * c->d[0] * dx * dx;
	}
	if (x >= c->x[n - 1]) {
		double dx = x - c->x[n - 1];
		return c->cum[n - 1] + c->y[n - 1] * dx +
		    0.5 * c->d[n - 1] * dx * dx;
	}
	k = curve_seg(c, x);
	h = c->x[k + 1] - c->x[k];
	t = (x - c->x[k]) / h;
	if (!c->pchip)
		return c->cum[k] + h * (c->y[k] * t +
		    0.5 * (c->y[k + 1] - c->y[k]) * t * t);
	return c->cum[k] + h * hermite_int(c->y[k], c->y[k + 1], h * c->d[k],
	    h * c->d[k + 1], t);
}

void
mbd_fn_eval_any(const mbd_fn *f, double x, double out[3])
{
	int k;

	out[0] = out[1] = out[2] = 0;
	switch (f->kind) {
	case MBD_FN_CONST:
		out[0] = f->c[0];
		break;
	case MBD_FN_POLY:
		/* Horner for the value and both derivatives */
		for (k = f->n - 1; k >= 0; k--) {
			out[2] = out[2] * x + 2 * out[1];
			out[1] = out[1] * x + out[0];
			out[0] = out[0] * x + f->c[k];
		}
		break;
	case MBD_FN_SINE: {
		double w = 2 * MBD_PI * f->c[2], ph = w * x + f->c[3];
		out[0] = f->c[0] + f->c[1] * sin(ph);
		out[1] = f->c[1] * w * cos(ph);
		out[2] = -f->c[1] * w * w * sin(ph);
		break;
	}
	case MBD_FN_CURVE:
		curve_eval(f->cv, x, out);
		break;
	default:
		break;
	}
}

double
mbd_fn_integral(const mbd_fn *f, double x)
{
	double s = 0, xp;
	int k;

	switch (f->kind) {
	case MBD_FN_CONST:
		return f->c[0] * x;
	case MBD_FN_POLY:
		for (k = 0, xp = x; k < f->n; k++, xp *= x)
			s += f->c[k] * xp / (k + 1);
		return s;
	case MBD_FN_SINE: {
		double w = 2 * MBD_PI * f->c[2];
		if (w == 0)
			return (f->c[0] + f->c[1] * sin(f->c[3])) * x;
		return f->c[0] * x - f->c[1] / w * (cos(w * x + f->c[3]) -
		    cos(f->c[3]));
	}
	case MBD_FN_CURVE:
		return curve_cum(f->cv, x) - curve_cum(f->cv, 0.0);
	default:
		return 0;
	}
}

/* ---- tension maps ------------------------------------------------------- */

void
mbd_map_free(mbd_map *m)
{
	int k;

	if (!m)
		return;
	for (k = 0; m->row && k < m->nv; k++) {
		free(m->row[k].name);
		free(m->row[k].x);
		free(m->row[k].y);
		free(m->row[k].d);
		free(m->row[k].cum);
	}
	free(m->row);
	free(m->v);
	free(m);
}

/* The rounding half-width at interior rate knot j. */
static double
map_r(const mbd_map *m, int j)
{
	double r = m->round;

	r = fmin(r, 0.5 * (m->v[j] - m->v[j - 1]));
	return fmin(r, 0.5 * (m->v[j + 1] - m->v[j]));
}

void
mbd_map_eval(const mbd_map *m, double l, double v, double out[3])
{
	double g[3][3], sl, sr, sl1, sr1, hl, hr, a, r;
	int k, j, lo, hi, mid;

	if (m->nv == 1) {
		curve_eval(&m->row[0], l, g[0]);
		out[0] = g[0][0];
		out[1] = g[0][1];
		out[2] = 0;
		return;
	}
	/* k: v[k] <= v < v[k+1], clamped to [0, nv-2] */
	lo = 0;
	hi = m->nv - 1;
	while (hi - lo > 1) {
		mid = (lo + hi) / 2;
		if (v < m->v[mid])
			hi = mid;
		else
			lo = mid;
	}
	k = lo;
	j = -1;
	if (k >= 1 && v - m->v[k] < map_r(m, k))
		j = k;
	else if (k + 1 <= m->nv - 2 && m->v[k + 1] - v < map_r(m, k + 1))
		j = k + 1;
	if (j < 0) {
		double t = (v - m->v[k]) / (m->v[k + 1] - m->v[k]);
		curve_eval(&m->row[k], l, g[0]);
		curve_eval(&m->row[k + 1], l, g[1]);
		out[0] = g[0][0] + t * (g[1][0] - g[0][0]);
		out[1] = g[0][1] + t * (g[1][1] - g[0][1]);
		out[2] = (g[1][0] - g[0][0]) / (m->v[k + 1] - m->v[k]);
		return;
	}
	/* the corner at v_j: with x = v - v_j, u = x / r, the left line
	 * G_j + sl x plus (sr - sl) rho(x), rho(x) = x s(u), s(u) = 1/2 +
	 * (3u - u^3)/4 the smoothstep from 0 at u = -1 to 1 at u = 1 (zero
	 * slope at both): rho meets 0 and x with their slopes at x = -+r,
	 * so T is C1 and keeps the row's value at v_j (T(l, 0) = 0 for a
	 * damper: no force at rest), and T / x lies between sl and sr (a
	 * damper whose rates are positive stays dissipative: T v > 0);
	 * rho' = 1/2 + 3u/2 - u^3.  Linear in the rows G, so d/dl is the
	 * same in G' */
	r = map_r(m, j);
	for (k = 0; k < 3; k++)
		curve_eval(&m->row[j - 1 + k], l, g[k]);
	hl = m->v[j] - m->v[j - 1];
	hr = m->v[j + 1] - m->v[j];
	sl = (g[1][0] - g[0][0]) / hl;
	sr = (g[2][0] - g[1][0]) / hr;
	sl1 = (g[1][1] - g[0][1]) / hl;
	sr1 = (g[2][1] - g[1][1]) / hr;
	a = v - m->v[j];
	{
		double u = a / r, rho = a * (0.5 + 0.25 * u * (3 - u * u)),
		    drho = 0.5 + u * (1.5 - u * u);
		out[0] = g[1][0] + sl * a + (sr - sl) * rho;
		out[1] = g[1][1] + sl1 * a + (sr1 - sl1) * rho;
		out[2] = sl + (sr - sl) * drho;
	}
}
