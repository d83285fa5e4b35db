/*
 * road.c — a road surface in memory: bilinear or Keys cubic-convolution
 * interpolation of the z and mu layers of an rgrd frame (see road.h for
 * the definitions and the flat extension outside the grid).
 *
 * Both schemes are tensor products of 1-D weights: along each axis the
 * point's cell i and local coordinate t in [0, 1] give weights on up to
 * four nodes (and their t-derivatives for the gradient); virtual nodes
 * beyond the border (cubic only) are folded into the real ones by Keys'
 * boundary condition, so every evaluation is a <= 4 x 4 weighted sum.
 */
#include "road.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

struct road {
	int flat;           /* 1: z = z0, mu = mu0 everywhere */
	int interp;         /* ROAD_BILINEAR / ROAD_BICUBIC */
	size_t nx, ny;      /* nodes, >= 2 each unless flat */
	double x0, y0, dx, dy;
	double idx, idy;    /* 1 / dx, 1 / dy: every evaluation's cell search */
	double z0, mu0;     /* flat road */
	double *z;          /* z[i * ny + j] */
	double *mu;         /* same layout, or NULL (mu = ROAD_MU_DEFAULT) */
};

/* One axis of an evaluation: up to four node indices with value weights
 * w and derivative weights dw (per unit t). */
struct axis {
	int n;
	size_t idx[4];
	double w[4], dw[4];
};

void
road_free(road *r)
{
	if (!r)
		return;
	free(r->z);
	free(r->mu);
	free(r);
}

int
road_flat(road **out, double z0, double mu, rq_err *e)
{
	road *r;

	*out = NULL;
	if (!isfinite(z0) || !isfinite(mu) || mu < 0)
		return rq_err_set(e, RQ_EARG, "flat road: bad height %g or "
		    "friction factor %g", z0, mu);
	if (!(r = calloc(1, sizeof *r)))
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	r->flat = 1;
	r->interp = ROAD_BICUBIC;
	r->z0 = z0;
	r->mu0 = mu;
	*out = r;
	return RQ_OK;
}

int
road_from_rgrd(road **out, rgrd_reader *rd, const rgrd_info *info, rq_err *e)
{
	const kv_list *meta = rgrd_reader_meta(rd);
	const char *layers = meta ? kv_get(meta, "layers") : NULL;
	const float *slice;
	road *r;
	size_t i, j, nx, ny;
	int iz, imu, st;

	*out = NULL;
	if (!layers)
		return rq_err_set(e, RQ_EDATA, "road frame without a `layers` "
		    "entry");
	iz = rgrd_layer_index(layers, "z");
	imu = rgrd_layer_index(layers, "mu");
	if (iz < 0)
		return rq_err_set(e, RQ_EDATA, "road frame without a z layer "
		    "(layers = %s)", layers);
	if (info->nx < 2 || info->ny < 2)
		return rq_err_set(e, RQ_EDATA, "road frame of %llu x %lu nodes: "
		    "the tire needs at least 2 x 2", (unsigned long long)info->nx,
		    (unsigned long)info->ny);
	if (info->nx > SIZE_MAX / info->ny / 2 / sizeof(double))
		return rq_err_set(e, RQ_ENOMEM, "road frame of %llu x %lu nodes "
		    "is too large", (unsigned long long)info->nx,
		    (unsigned long)info->ny);
	nx = (size_t)info->nx;
	ny = info->ny;
	if (!(r = calloc(1, sizeof *r)))
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	r->interp = ROAD_BICUBIC;
	r->nx = nx;
	r->ny = ny;
	r->x0 = info->x0;
	r->y0 = info->y0;
	r->dx = info->dx;
	r->dy = info->dy;
	r->idx = 1 / r->dx;
	r->idy = 1 / r->dy;
	if (!(r->z = malloc(nx * ny * sizeof *r->z)) ||
	    (imu >= 0 && !(r->mu = malloc(nx * ny * sizeof *r->mu)))) {
		road_free(r);
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	}
	for (i = 0; i < nx; i++) {
		if ((st = rgrd_reader_slice(rd, &slice, e)) < 0) {
			road_free(r);
			return st;
		}
		if (st == 0) {
			road_free(r);
			return rq_err_set(e, RQ_EDATA, "road frame ends after %zu "
			    "of %zu slices", i, nx);
		}
		for (j = 0; j < ny; j++) {
			double z = slice[(size_t)iz * ny + j];

			if (!isfinite(z)) {
				road_free(r);
				return rq_err_set(e, RQ_EDATA, "road node (%zu, %zu) "
				    "has no height (NaN): the tire cannot run over "
				    "missing data", i, j);
			}
			r->z[i * ny + j] = z;
			if (r->mu) {
				double mu = slice[(size_t)imu * ny + j];

				if (!isfinite(mu) || mu < 0) {
					road_free(r);
					return rq_err_set(e, RQ_EDATA, "road node "
					    "(%zu, %zu): bad friction factor %g", i,
					    j, mu);
				}
				r->mu[i * ny + j] = mu;
			}
		}
	}
	/* consume the trailer (verifies it) */
	if ((st = rgrd_reader_slice(rd, &slice, e)) < 0) {
		road_free(r);
		return st;
	}
	if (st != 0) {
		road_free(r);
		return rq_err_set(e, RQ_EDATA, "road frame has more slices than "
		    "its header's %zu", nx);
	}
	*out = r;
	return RQ_OK;
}

void
road_set_interp(road *r, int interp)
{
	if (interp == ROAD_BILINEAR || interp == ROAD_BICUBIC)
		r->interp = interp;
}

int
road_interp(const road *r)
{
	return r->interp;
}

int
road_has_mu(const road *r)
{
	return r->mu != NULL;
}

void
road_bounds(const road *r, double *xmin, double *xmax, double *ymin,
    double *ymax)
{
	if (r->flat) {
		*xmin = *ymin = -HUGE_VAL;
		*xmax = *ymax = HUGE_VAL;
		return;
	}
	*xmin = r->x0;
	*xmax = r->x0 + (double)(r->nx - 1) * r->dx;
	*ymin = r->y0;
	*ymax = r->y0 + (double)(r->ny - 1) * r->dy;
}

int
road_outside(const road *r, const double box[4])
{
	double xmin, xmax, ymin, ymax;
	int w = 0;

	road_bounds(r, &xmin, &xmax, &ymin, &ymax);
	if (!(box[1] <= xmax))
		w |= ROAD_AHEAD;
	if (box[0] < xmin)
		w |= ROAD_BEHIND;
	if (box[3] > ymax)
		w |= ROAD_LEFT;
	if (box[2] < ymin)
		w |= ROAD_RIGHT;
	if (isnan(box[0]) || isnan(box[2]) || isnan(box[3]))
		w |= ROAD_AHEAD;
	return w;
}

/* Adds weight (w, dw) to node k of the axis (merging repeated nodes). */
static void
axis_add(struct axis *a, size_t k, double w, double dw)
{
	int m;

	for (m = 0; m < a->n; m++)
		if (a->idx[m] == k) {
			a->w[m] += w;
			a->dw[m] += dw;
			return;
		}
	a->idx[a->n] = k;
	a->w[a->n] = w;
	a->dw[a->n] = dw;
	a->n++;
}

/* Adds virtual node v (-1 or n) through the boundary extrapolation:
 * cubic f(-1) = 3 f0 - 3 f1 + f2 when n >= 3,
 * linear f(-1) = 2 f0 - f1 for n = 2; mirrored at the far end. */
static void
axis_add_virtual(struct axis *a, size_t n, int lo, double w, double dw)
{
	size_t k0 = lo ? 0 : n - 1, k1 = lo ? 1 : n - 2, k2 = lo ? 2 : n - 3;

	if (n >= 3) {
		axis_add(a, k0, 3 * w, 3 * dw);
		axis_add(a, k1, -3 * w, -3 * dw);
		axis_add(a, k2, w, dw);
	} else {
		axis_add(a, k0, 2 * w, 2 * dw);
		axis_add(a, k1, -w, -dw);
	}
}

/* Sets up one axis for coordinate u (in node units from the first node)
 * on n nodes.  Returns 1 if u was outside [0, n - 1] (clamped; the
 * derivative weights are then zero: flat extension). */
static int
axis_setup(struct axis *a, double u, size_t n, int cubic)
{
	int outside = 0;
	double t, umax = (double)(n - 1);
	size_t i;

	if (!(u >= 0)) {          /* also NaN: the caller checked finiteness */
		u = 0;
		outside = 1;
	} else if (u > umax) {
		u = umax;
		outside = 1;
	}
	i = (size_t)u;
	if (i > n - 2)
		i = n - 2;
	t = u - (double)i;
	a->n = 0;
	if (!cubic) {
		a->n = 2;
		a->idx[0] = i;
		a->idx[1] = i + 1;
		a->w[0] = 1 - t;
		a->w[1] = t;
		a->dw[0] = -1;
		a->dw[1] = 1;
	} else {
		/* Catmull-Rom / Keys (a = -1/2) weights on nodes i-1..i+2 and
		 * their derivatives in t (Keys 1981). */
		double t2 = t * t, t3 = t2 * t;
		double w[4] = {
			0.5 * (-t + 2 * t2 - t3),
			0.5 * (2 - 5 * t2 + 3 * t3),
			0.5 * (t + 4 * t2 - 3 * t3),
			0.5 * (-t2 + t3)
		};
		double dw[4] = {
			0.5 * (-1 + 4 * t - 3 * t2),
			0.5 * (-10 * t + 9 * t2),
			0.5 * (1 + 8 * t - 9 * t2),
			0.5 * (-2 * t + 3 * t2)
		};

		int m;

		if (i >= 1 && i + 2 < n) {     /* interior: four real nodes */
			a->n = 4;
			for (m = 0; m < 4; m++) {
				a->idx[m] = i - 1 + (size_t)m;
				a->w[m] = w[m];
				a->dw[m] = dw[m];
			}
		} else {
			if (i == 0)
				axis_add_virtual(a, n, 1, w[0], dw[0]);
			else
				axis_add(a, i - 1, w[0], dw[0]);
			axis_add(a, i, w[1], dw[1]);
			axis_add(a, i + 1, w[2], dw[2]);
			if (i + 2 >= n)
				axis_add_virtual(a, n, 0, w[3], dw[3]);
			else
				axis_add(a, i + 2, w[3], dw[3]);
		}
	}
	if (outside) {
		int m;

		for (m = 0; m < a->n; m++)
			a->dw[m] = 0;
	}
	return outside;
}

/* Keys / Catmull-Rom weights on nodes i-1..i+2 at t in [0, 1] (the same
 * polynomials as in axis_setup). */
static inline void
keys_w(double t, double *w)
{
	double t2 = t * t, t3 = t2 * t;

	w[0] = 0.5 * (-t + 2 * t2 - t3);
	w[1] = 0.5 * (2 - 5 * t2 + 3 * t3);
	w[2] = 0.5 * (t + 4 * t2 - 3 * t3);
	w[3] = 0.5 * (-t2 + t3);
}

/* keys_w and the weights' t-derivatives. */
static void
keys_weights(double t, double *w, double *dw)
{
	double t2 = t * t;

	keys_w(t, w);
	dw[0] = 0.5 * (-1 + 4 * t - 3 * t2);
	dw[1] = 0.5 * (-10 * t + 9 * t2);
	dw[2] = 0.5 * (1 + 8 * t - 9 * t2);
	dw[3] = 0.5 * (-2 * t + 3 * t2);
}

/* The bicubic evaluation away from the border (the four-node stencil
 * inside the grid on both axes), the hot path of the enveloping tire:
 * a plain 4 x 4 tensor sum.  Returns 0 (nothing written) when the point
 * needs the border treatment. */
static int
road_eval_interior(const road *r, double x, double y, double *z,
    double *dzdx, double *dzdy, double *mu)
{
	double u = (x - r->x0) * r->idx, v = (y - r->y0) * r->idy;
	double wx[4], dwx[4], wy[4], dwy[4], sz = 0, sx = 0, sy = 0, sm = 0;
	const double *row;
	size_t i, j;
	int a;

	if (!(u >= 1 && v >= 1 && u < (double)(r->nx - 2) &&
	    v < (double)(r->ny - 2)))
		return 0;
	i = (size_t)u;
	j = (size_t)v;
	keys_weights(u - (double)i, wx, dwx);
	keys_weights(v - (double)j, wy, dwy);
	row = r->z + (i - 1) * r->ny + (j - 1);
	for (a = 0; a < 4; a++, row += r->ny) {
		double rz = row[0] * wy[0] + row[1] * wy[1] + row[2] * wy[2] +
		    row[3] * wy[3];
		double rd = row[0] * dwy[0] + row[1] * dwy[1] + row[2] * dwy[2] +
		    row[3] * dwy[3];

		sz += wx[a] * rz;
		sx += dwx[a] * rz;
		sy += wx[a] * rd;
	}
	if (mu && r->mu) {
		row = r->mu + (i - 1) * r->ny + (j - 1);
		for (a = 0; a < 4; a++, row += r->ny)
			sm += wx[a] * (row[0] * wy[0] + row[1] * wy[1] +
			    row[2] * wy[2] + row[3] * wy[3]);
	}
	if (z)
		*z = sz;
	if (dzdx)
		*dzdx = sx / r->dx;
	if (dzdy)
		*dzdy = sy / r->dy;
	if (mu)
		*mu = r->mu ? (sm > 0 ? sm : 0) : ROAD_MU_DEFAULT;
	return 1;
}

/* Bicubic beyond the first or last row with y away from the side
 * borders (the settle's approach to the grid): the clamped evaluation is
 * the edge row's 1-D cubic in y, zero slope in x.  Returns 0 (nothing
 * written) otherwise. */
static int
road_eval_edge(const road *r, double x, double y, double *z, double *dzdx,
    double *dzdy, double *mu)
{
	double u = (x - r->x0) * r->idx, v = (y - r->y0) * r->idy;
	double wy[4], dwy[4];
	const double *row;
	size_t j, off;

	if (!((u < 0 || u > (double)(r->nx - 1)) && v >= 1 &&
	    v < (double)(r->ny - 2)))
		return 0;
	j = (size_t)v;
	keys_weights(v - (double)j, wy, dwy);
	off = (u < 0 ? 0 : (r->nx - 1) * r->ny) + j - 1;
	row = r->z + off;
	if (z)
		*z = row[0] * wy[0] + row[1] * wy[1] + row[2] * wy[2] +
		    row[3] * wy[3];
	if (dzdx)
		*dzdx = 0;
	if (dzdy)
		*dzdy = (row[0] * dwy[0] + row[1] * dwy[1] + row[2] * dwy[2] +
		    row[3] * dwy[3]) / r->dy;
	if (mu) {
		if (r->mu) {
			double sm;

			row = r->mu + off;
			sm = row[0] * wy[0] + row[1] * wy[1] + row[2] * wy[2] +
			    row[3] * wy[3];
			*mu = sm > 0 ? sm : 0;
		} else {
			*mu = ROAD_MU_DEFAULT;
		}
	}
	return 1;
}

int
road_eval(const road *r, double x, double y, double *z, double *dzdx,
    double *dzdy, double *mu)
{
	struct axis ax, ay;
	double sz = 0, sx = 0, sy = 0, sm = 0;
	int outside, cubic, a, b;

	if (r->flat) {
		if (z)
			*z = r->z0;
		if (dzdx)
			*dzdx = 0;
		if (dzdy)
			*dzdy = 0;
		if (mu)
			*mu = r->mu0;
		return 0;
	}
	if (!isfinite(x))
		x = x > 0 ? HUGE_VAL : -HUGE_VAL; /* NaN lands on the low edge */
	if (!isfinite(y))
		y = y > 0 ? HUGE_VAL : -HUGE_VAL;
	cubic = r->interp == ROAD_BICUBIC;
	if (cubic && road_eval_interior(r, x, y, z, dzdx, dzdy, mu))
		return 0;
	if (cubic && road_eval_edge(r, x, y, z, dzdx, dzdy, mu))
		return 1;
	outside = axis_setup(&ax, (x - r->x0) * r->idx, r->nx, cubic);
	outside |= axis_setup(&ay, (y - r->y0) * r->idy, r->ny, cubic);
	for (a = 0; a < ax.n; a++) {
		const double *row = r->z + ax.idx[a] * r->ny;
		double rz = 0, rdy = 0;

		for (b = 0; b < ay.n; b++) {
			double f = row[ay.idx[b]];

			rz += ay.w[b] * f;
			rdy += ay.dw[b] * f;
		}
		sz += ax.w[a] * rz;
		sx += ax.dw[a] * rz;
		sy += ax.w[a] * rdy;
		if (mu && r->mu) {
			const double *mrow = r->mu + ax.idx[a] * r->ny;
			double rm = 0;

			for (b = 0; b < ay.n; b++)
				rm += ay.w[b] * mrow[ay.idx[b]];
			sm += ax.w[a] * rm;
		}
	}
	if (z)
		*z = sz;
	if (dzdx)
		*dzdx = sx / r->dx;
	if (dzdy)
		*dzdy = sy / r->dy;
	if (mu)
		*mu = r->mu ? (sm > 0 ? sm : 0) : ROAD_MU_DEFAULT;
	return outside;
}

/* road_height off the bicubic interior: flat, near the edges, outside,
 * bilinear */
static double
height_other(const road *r, double x, double y, double *mu)
{
	double z;

	if (r->flat) {
		if (mu)
			*mu = r->mu0;
		return r->z0;
	}
	if (r->interp == ROAD_BICUBIC &&
	    road_eval_edge(r, x, y, &z, NULL, NULL, mu))
		return z;
	if (r->interp == ROAD_BILINEAR) {
		double u = (x - r->x0) * r->idx, v = (y - r->y0) * r->idy;

		if (u >= 0 && v >= 0 && u < (double)(r->nx - 1) &&
		    v < (double)(r->ny - 1)) {
			size_t i = (size_t)u, j = (size_t)v;
			double t = u - (double)i, s = v - (double)j;
			const double *q = r->z + i * r->ny + j;

			z = (1 - t) * ((1 - s) * q[0] + s * q[1]) +
			    t * ((1 - s) * q[r->ny] + s * q[r->ny + 1]);
			if (mu) {
				if (r->mu) {
					q = r->mu + i * r->ny + j;
					*mu = (1 - t) * ((1 - s) * q[0] + s * q[1]) +
					    t * ((1 - s) * q[r->ny] +
					    s * q[r->ny + 1]);
				} else {
					*mu = ROAD_MU_DEFAULT;
				}
			}
			return z;
		}
	}
	road_eval(r, x, y, &z, NULL, NULL, mu);
	return z;
}

double
road_height(const road *r, double x, double y, double *mu)
{
	double z;

	road_heights(r, 1, &x, &y, &z, mu);
	return z;
}

/* The bicubic interior's 4 x 4 sum in the loop itself (so that one
 * point's lookup overlaps the next), anything else by height_other; the
 * same numbers as road_eval's. */
void
road_heights(const road *r, int n, const double *x, const double *y,
    double *z, double *mu)
{
	double u, v, zk, sm, wx[4], wy[4];
	const double *row;
	size_t i, j;
	int a, k;

	if (r->flat || r->interp != ROAD_BICUBIC) {
		for (k = 0; k < n; k++)
			z[k] = height_other(r, x[k], y[k], mu ? mu + k : NULL);
		return;
	}
	for (k = 0; k < n; k++) {
		u = (x[k] - r->x0) * r->idx;
		v = (y[k] - r->y0) * r->idy;
		if (!(u >= 1 && v >= 1 && u < (double)(r->nx - 2) &&
		    v < (double)(r->ny - 2))) {
			z[k] = height_other(r, x[k], y[k], mu ? mu + k : NULL);
			continue;
		}
		i = (size_t)u;
		j = (size_t)v;
		keys_w(u - (double)i, wx);
		keys_w(v - (double)j, wy);
		row = r->z + (i - 1) * r->ny + (j - 1);
		zk = 0;
		for (a = 0; a < 4; a++, row += r->ny)
			zk += wx[a] * (row[0] * wy[0] + row[1] * wy[1] +
			    row[2] * wy[2] + row[3] * wy[3]);
		z[k] = zk;
		if (!mu)
			continue;
		if (!r->mu) {
			mu[k] = ROAD_MU_DEFAULT;
			continue;
		}
		row = r->mu + (i - 1) * r->ny + (j - 1);
		sm = 0;
		for (a = 0; a < 4; a++, row += r->ny)
			sm += wx[a] * (row[0] * wy[0] + row[1] * wy[1] +
			    row[2] * wy[2] + row[3] * wy[3]);
		mu[k] = sm > 0 ? sm : 0;
	}
}
