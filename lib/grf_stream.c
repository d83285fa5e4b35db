/*
 * grf_stream.c — the stream method: exact draws of Markov-along-x
 * Gaussian random fields slice by slice (see grf_stream.h for the
 * method, its cost and the white-noise layout).
 *
 * Invariants: the plan is read only after grf_stream_new; all small
 * matrices are m x m column-major (a[i + j*m]); states are kept with unit
 * variance (sigma applied on output); the grid recursion uses only the
 * grid's own noise, so data never change the prior grid values.
 */
#include "grf_stream.h"

#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "rng.h"

#define M GRF_STREAM_MAXM
#define SQRT3 1.7320508075688772935
#define SQRT5 2.2360679774997896964

/* Data closer than SNAP spacings (dx, dy; ell_y for a single grid row)
 * to a grid line or to each other share that position: bridging over a
 * gap of 1e-9 spacings would only add rounding noise. */
#define SNAP 1e-9
/* Terms of the incomplete-gamma series are summed until below this
 * fraction of the sum (double precision). */
#define SERIES_EPS 1e-17
#define SERIES_MAXTERMS 400
/* A conditional covariance pivot below -NEG_PIVOT (relative to the unit
 * variance of the states) is a real error, not rounding. */
#define NEG_PIVOT 1e-9
/* Step of the search for the negligible lag (in units of 1/lambda). */
#define UCUT_STEP 0.25

enum { LEFT_NONE, LEFT_GRID, LEFT_STEP };

/* A distinct data x-position, an extra step of the x-recursion. */
typedef struct xstep {
	double x;
	long ir;          /* right grid neighbour (nx: none); = on if on grid */
	long on;          /* grid slice the step lies on, or -1 */
	int left;         /* LEFT_NONE, LEFT_GRID (slice ir-1), LEFT_STEP */
	double Ml[M * M], Mr[M * M], Lc[M * M]; /* s = Ml sl + Mr sr + Lc v */
	long d0, nd;      /* its data: sorted data d0 .. d0+nd-1 */
} xstep;

/* A distinct off-grid data y-position: f = al f(known) + be f(grid
 * right) + c sigma u, u its own unit OU process along x. */
typedef struct ynode {
	double y;
	long kg, kn;      /* known neighbour: grid row kg, or node kn (-1) */
	long rg;          /* right grid row, or -1 */
	double al, be, c;
} ynode;

struct grf_stream {
	grf_kernel k;
	int m, dim;
	double lambda, sigma;
	double x0, dx, y0, dy;
	long nx, ny;
	double A[M * M], Lq[M * M], Lp[M * M]; /* grid step, first slice */
	double by, sby;                        /* y AR(1): b, sqrt(1-b^2) */
	/* data, sorted by x */
	long nd;
	double nugget;
	double *xs, *ys, *zs;   /* snapped positions, residual values */
	long *orig;             /* caller's index of sorted datum */
	long *dstep;            /* x-step of datum */
	long *dyg, *dyn;        /* grid row or y-node of datum (-1) */
	double *Kc;             /* Cholesky of K_DD + nugget I, nd x nd */
	double *Kyg;            /* ky(y_iy - y_d), ny per datum (2-D) */
	long nxs, nyd;
	xstep *xst;
	ynode *yn;
	long ix_end;            /* last slice the data pass needs */
	double xcut;            /* |dx| beyond which kx < NEGLIGIBLE */
	double xdmin, xdmax;
};

/* ---------------------------------------------------------------- */
/* State-space forms.  In the unit u = lambda x the process obeys
 * (D + 1)^m f = w with impulse response h(u) = u^(m-1) e^-u / (m-1)!;
 * the state s_i = D^i f has impulse response h_i = e^-u p_i(u), p_0 =
 * u^(m-1)/(m-1)!, p_(i+1) = p_i' - p_i (Hartikainen & Sarkka 2010, sec.
 * 3; Sarkka & Solin 2019, sec. 12.3).  With white-noise level q chosen
 * for unit variance, Q(U) = q int_0^U h h^T du, and int_0^U u^k e^-2u du
 * = k!/2^(k+1) P(k+1, 2U) (P the regularized lower incomplete gamma
 * function), a sum of positive or slowly varying terms: no cancellation
 * as U -> 0 where Q = O(U^(2m-1)). */

static int
ss_dim(const grf_kernel *k, double *lambda)
{
	double il = k->inv_ell[0];

	switch (k->kind) {
	case GRF_OU:
		if (k->dim < 1 || k->dim > 2)
			return 0;
		*lambda = il;
		return 1;
	case GRF_M12:
		*lambda = il;
		return k->dim == 1 ? 1 : 0;
	case GRF_M32:
		*lambda = SQRT3 * il;
		return k->dim == 1 ? 2 : 0;
	case GRF_M52:
		*lambda = SQRT5 * il;
		return k->dim == 1 ? 3 : 0;
	default:
		return 0;
	}
}

int
grf_stream_supported(const grf_kernel *k)
{
	double l;

	return k && ss_dim(k, &l) > 0 && isfinite(k->sigma2) &&
	    k->sigma2 > 0 && k->inv_ell[0] > 0 && isfinite(k->inv_ell[0]) &&
	    (k->dim < 2 || (k->inv_ell[1] > 0 && isfinite(k->inv_ell[1])));
}

/* P(a, x) for integer a >= 1: e^-x sum_{j>=a} x^j/j! below x = a + 1,
 * else 1 - e^-x sum_{j<a} x^j/j! (then P > 1/2: no cancellation). */
static double
gammp_int(int a, double x)
{
	double t, s;
	int j;

	if (!(x > 0))
		return 0;
	if (isinf(x))
		return 1;
	if (x < a + 1.0) {
		t = exp(-x);
		for (j = 1; j <= a; j++)
			t *= x / j;
		s = t;
		for (j = a + 1; j < a + SERIES_MAXTERMS; j++) {
			t *= x / j;
			s += t;
			if (t < SERIES_EPS * s)
				break;
		}
		return s;
	}
	t = exp(-x);
	s = t;
	for (j = 1; j < a; j++) {
		t *= x / j;
		s += t;
	}
	return 1 - s;
}

/* Polynomials p_i (coefficients of u^0 .. u^(m-1)). */
static void
ss_poly(int m, double p[M][M])
{
	int i, j;
	double f = 1;

	memset(p, 0, sizeof(double) * M * M);
	for (j = 2; j < m; j++)
		f *= j;
	p[0][m - 1] = 1 / f;
	for (i = 1; i < m; i++)
		for (j = 0; j < m; j++)
			p[i][j] = (j + 1 < m ? (j + 1) * p[i - 1][j + 1] : 0) -
			    p[i - 1][j];
}

/* Q(U) (U = inf: Pinf), unit variance. */
static void
ss_Q(int m, double U, double *Q)
{
	double p[M][M], fact[2 * M], q, norm;
	int i, j, a, b, kk;

	ss_poly(m, p);
	fact[0] = 1;
	for (kk = 1; kk < 2 * M; kk++)
		fact[kk] = fact[kk - 1] * kk;
	/* int_0^inf h^2 = (2m-2)! / (2^(2m-1) ((m-1)!)^2) */
	norm = fact[2 * m - 2] / (ldexp(1.0, 2 * m - 1) * fact[m - 1] *
	    fact[m - 1]);
	q = 1 / norm;
	for (i = 0; i < m; i++)
		for (j = 0; j <= i; j++) {
			double s = 0;
			for (a = 0; a < m; a++)
				for (b = 0; b < m; b++) {
					double c = p[i][a] * p[j][b];
					if (c == 0)
						continue;
					kk = a + b;
					s += c * fact[kk] / ldexp(1.0, kk + 1) *
					    gammp_int(kk + 1, 2 * U);
				}
			Q[i + j * m] = Q[j + i * m] = q * s;
		}
}

/* F~ (unit u): companion form of (D + 1)^m. */
static void
ss_F(int m, double *F)
{
	int i, kk;
	double binom = 1;

	memset(F, 0, sizeof(double) * m * m);
	for (i = 0; i + 1 < m; i++)
		F[i + (i + 1) * m] = 1;
	for (kk = 0; kk < m; kk++) {
		/* binom(m, kk) */
		F[(m - 1) + kk * m] = -binom;
		binom = binom * (m - kk) / (kk + 1);
	}
}

/* A(U) = e^-U sum_{k<m} N^k U^k / k!, N = F~ + I nilpotent ((D+1)^m is
 * the characteristic polynomial of the companion matrix). */
static void
ss_A(int m, double U, double *A)
{
	double N[M * M], P[M * M], T[M * M], c = 1, e = exp(-U);
	int i, j, l, kk;

	ss_F(m, N);
	for (i = 0; i < m; i++)
		N[i + i * m] += 1;
	memset(P, 0, sizeof P);
	for (i = 0; i < m; i++)
		P[i + i * m] = 1;
	memset(A, 0, sizeof(double) * m * m);
	for (kk = 0; kk < m; kk++) {
		for (i = 0; i < m * m; i++)
			A[i] += c * P[i];
		c *= U / (kk + 1);
		for (i = 0; i < m; i++)
			for (j = 0; j < m; j++) {
				double s = 0;
				for (l = 0; l < m; l++)
					s += N[i + l * m] * P[l + j * m];
				T[i + j * m] = s;
			}
		memcpy(P, T, sizeof T);
	}
	for (i = 0; i < m * m; i++)
		A[i] *= e;
}

int
grf_stream_ss(const grf_kernel *k, double tau, double *A, double *Q,
    double *Pinf, double *F)
{
	double lambda, U;
	int m, i;

	if (!grf_stream_supported(k) || !(tau >= 0))
		return 0;
	m = ss_dim(k, &lambda);
	U = lambda * tau;
	if (A)
		ss_A(m, U, A);
	if (Q)
		ss_Q(m, U, Q);
	if (Pinf)
		ss_Q(m, INFINITY, Pinf);
	if (F) {
		ss_F(m, F);
		for (i = 0; i < m * m; i++)
			F[i] *= lambda;
	}
	return m;
}

/* ---------------------------------------------------------------- */
/* Small dense algebra, m x m column-major. */

static void
mm(int m, const double *a, const double *b, double *c)
{
	double t[M * M];
	int i, j, l;

	for (i = 0; i < m; i++)
		for (j = 0; j < m; j++) {
			double s = 0;
			for (l = 0; l < m; l++)
				s += a[i + l * m] * b[l + j * m];
			t[i + j * m] = s;
		}
	memcpy(c, t, sizeof(double) * m * m);
}

static void
mt(int m, const double *a, double *t)
{
	int i, j;

	for (i = 0; i < m; i++)
		for (j = 0; j < m; j++)
			t[j + i * m] = a[i + j * m];
}

/* Lower Cholesky factor of a symmetric positive semi-definite c: a
 * pivot that rounding made <= 0 gives a zero column.  -1 if c is
 * clearly indefinite. */
static int
chol_psd(int m, const double *c, double *L)
{
	int i, j, l;

	memset(L, 0, sizeof(double) * m * m);
	for (j = 0; j < m; j++) {
		double d = c[j + j * m];
		for (l = 0; l < j; l++)
			d -= L[j + l * m] * L[j + l * m];
		if (d < -NEG_PIVOT)
			return -1;
		if (d <= 0)
			continue;
		d = sqrt(d);
		L[j + j * m] = d;
		for (i = j + 1; i < m; i++) {
			double s = 0.5 * (c[i + j * m] + c[j + i * m]);
			for (l = 0; l < j; l++)
				s -= L[i + l * m] * L[j + l * m];
			L[i + j * m] = s / d;
		}
	}
	return 0;
}

/* X = B S^-1 for symmetric positive definite S (equilibrated by its
 * diagonal first: the states' scales differ by powers of the step). */
static int
solve_right(int m, const double *S, const double *B, double *X)
{
	double Se[M * M], L[M * M], D[M];
	int i, j, l, r;

	for (i = 0; i < m; i++) {
		if (!(S[i + i * m] > 0))
			return -1;
		D[i] = 1 / sqrt(S[i + i * m]);
	}
	for (i = 0; i < m; i++)
		for (j = 0; j < m; j++)
			Se[i + j * m] = D[i] * S[i + j * m] * D[j];
	if (chol_psd(m, Se, L) != 0)
		return -1;
	for (i = 0; i < m; i++)
		if (!(L[i + i * m] > 0))
			return -1;
	/* row r of X: solve S x^T = b^T, i.e. De Se De x = b */
	for (r = 0; r < m; r++) {
		double y[M];
		for (i = 0; i < m; i++) {
			double s = D[i] * B[r + i * m];
			for (l = 0; l < i; l++)
				s -= L[i + l * m] * y[l];
			y[i] = s / L[i + i * m];
		}
		for (i = m - 1; i >= 0; i--) {
			double s = y[i];
			for (l = i + 1; l < m; l++)
				s -= L[l + i * m] * y[l];
			y[i] = s / L[i + i * m];
		}
		for (i = 0; i < m; i++)
			X[r + i * m] = D[i] * y[i];
	}
	return 0;
}

/* The bridge of an extra x-step: left state at distance d1 (d1 < 0:
 * none, the stationary prior), right state at distance d2 (d2 < 0:
 * none).  Conditional of s given sl, sr: N(Ml sl + Mr sr, Lc Lc^T),
 * by Gaussian conditioning on sr = A2 s + e2 (R&W eq. A.6). */
static int
bridge(int m, double lambda, double d1, double d2, double *Ml, double *Mr,
    double *Lc)
{
	double A1[M * M], Q1[M * M], A2[M * M], S[M * M], G[M * M],
	    T[M * M], C[M * M], A2t[M * M];
	int i;

	if (d1 >= 0) {
		ss_A(m, lambda * d1, A1);
		ss_Q(m, lambda * d1, Q1);
	} else {
		memset(A1, 0, sizeof A1);
		ss_Q(m, INFINITY, Q1);
	}
	if (d2 < 0) {
		memcpy(Ml, A1, sizeof(double) * m * m);
		memset(Mr, 0, sizeof(double) * m * m);
		return chol_psd(m, Q1, Lc);
	}
	ss_A(m, lambda * d2, A2);
	/* S = Cov(sr | sl) = Q(d1 + d2), or Pinf without a left state */
	ss_Q(m, d1 >= 0 ? lambda * (d1 + d2) : INFINITY, S);
	mt(m, A2, A2t);
	mm(m, Q1, A2t, T);               /* Q1 A2^T */
	if (solve_right(m, S, T, G) != 0)
		return -1;
	mm(m, G, A2, T);                 /* G A2 */
	mm(m, T, A1, Ml);
	for (i = 0; i < m * m; i++)
		Ml[i] = A1[i] - Ml[i];
	memcpy(Mr, G, sizeof(double) * m * m);
	mm(m, T, Q1, C);
	for (i = 0; i < m * m; i++)
		C[i] = Q1[i] - C[i];
	return chol_psd(m, C, Lc);
}

/* ---------------------------------------------------------------- */
/* Plan. */

/* The unit-variance x factor of the kernel at lag d (grf_kernel.h). */
static double
kx_unit(const grf_stream *s, double d)
{
	double zero = 0;

	if (s->k.kind == GRF_OU)
		return grf_kernel_factor(&s->k, 0, d, NULL);
	return grf_kernel_eval(&s->k, &d, &zero, NULL) / s->k.sigma2;
}

static double
ky_unit(const grf_stream *s, double d)
{
	return grf_kernel_factor(&s->k, 1, d, NULL);
}

typedef struct sort_key {
	double v;
	long i;
} sort_key;

static int
cmp_key(const void *a, const void *b)
{
	const sort_key *p = a, *q = b;

	if (p->v != q->v)
		return p->v < q->v ? -1 : 1;
	return (p->i > q->i) - (p->i < q->i);
}

void
grf_stream_free(grf_stream *s)
{
	if (!s)
		return;
	free(s->xs);
	free(s->ys);
	free(s->zs);
	free(s->orig);
	free(s->dstep);
	free(s->dyg);
	free(s->dyn);
	free(s->Kc);
	free(s->Kyg);
	free(s->xst);
	free(s->yn);
	free(s);
}

size_t
grf_stream_mem(const grf_kernel *k, long ny, long nd, size_t *per_draw)
{
	double l;
	int m = k ? ss_dim(k, &l) : 1;
	size_t nyz = ny > 0 ? (size_t)ny : 1, ndz = nd > 0 ? (size_t)nd : 0;
	size_t plan, draw;

	if (m < 1)
		m = 1;
	plan = sizeof(grf_stream) + ndz * ndz * sizeof(double) +
	    (k && k->dim == 2 ? nyz * ndz * sizeof(double) : 0) +
	    ndz * (3 * sizeof(double) + 4 * sizeof(long) + sizeof(xstep) +
	    sizeof(ynode));
	draw = (4 * nyz * (size_t)m + 5 * nyz + (m == 1 ? nyz * ndz : 0) +
	    2 * ndz) * sizeof(double) +
	    ndz * (2 * sizeof(double) + 3 * sizeof(long));
	if (per_draw)
		*per_draw = draw;
	return plan;
}

/* Data positions: snap, sort, group into x-steps and y-nodes, bridges. */
static int
plan_data(grf_stream *s, const double *xd, const double *zd, rq_err *e)
{
	long nd = s->nd, i, j, n;
	int D = s->dim, m = s->m;
	sort_key *key = malloc((size_t)nd * sizeof *key);
	double hy = s->ny > 1 ? s->dy : 1 / s->k.inv_ell[D - 1];
	double xlast = s->x0 + (double)(s->nx - 1) * s->dx;

	if (!key)
		return rq_err_set(e, RQ_ENOMEM, "grf_stream: out of memory");
	for (i = 0; i < nd; i++) {
		double x = xd[i * D], t = (x - s->x0) / s->dx, r = nearbyint(t);
		if (!isfinite(x) || !isfinite(zd[i]) ||
		    (D == 2 && !isfinite(xd[i * D + 1]))) {
			free(key);
			return rq_err_set(e, RQ_EARG, "grf_stream: datum %ld "
			    "is not finite", i + 1);
		}
		if (fabs(t - r) <= SNAP && r >= 0 && r < (double)s->nx)
			x = s->x0 + r * s->dx;
		key[i].v = x;
		key[i].i = i;
	}
	qsort(key, (size_t)nd, sizeof *key, cmp_key);
	for (n = 0; n < nd; n++) {
		i = key[n].i;
		s->orig[n] = i;
		s->xs[n] = key[n].v;
		s->zs[n] = zd[i];
		s->ys[n] = D == 2 ? xd[i * D + 1] : 0;
	}
	free(key);
	/* x-steps */
	s->nxs = 0;
	for (n = 0; n < nd; n++) {
		xstep *st;
		if (s->nxs > 0 && s->xs[n] - s->xst[s->nxs - 1].x <=
		    SNAP * s->dx) {
			st = &s->xst[s->nxs - 1];
			s->xs[n] = st->x;
			st->nd++;
			s->dstep[n] = s->nxs - 1;
			continue;
		}
		st = &s->xst[s->nxs];
		memset(st, 0, sizeof *st);
		st->x = s->xs[n];
		st->d0 = n;
		st->nd = 1;
		s->dstep[n] = s->nxs++;
		{
			double t = (st->x - s->x0) / s->dx, r = nearbyint(t);
			if (r >= 0 && r < (double)s->nx &&
			    st->x == s->x0 + r * s->dx) {
				st->on = st->ir = (long)r;
			} else {
				st->on = -1;
				st->ir = st->x < s->x0 ? 0 : st->x > xlast ?
				    s->nx : (long)floor(t) + 1;
				if (st->ir > s->nx)
					st->ir = s->nx;
			}
		}
	}
	s->ix_end = 0;
	for (j = 0; j < s->nxs; j++) {
		xstep *st = &s->xst[j];
		double d1 = -1, d2 = -1;
		long iend = st->ir < s->nx ? st->ir : s->nx - 1;
		if (iend > s->ix_end)
			s->ix_end = iend;
		if (st->on >= 0)
			continue;
		if (j > 0 && s->xst[j - 1].on < 0 && s->xst[j - 1].ir == st->ir) {
			st->left = LEFT_STEP;
			d1 = st->x - s->xst[j - 1].x;
		} else if (st->ir > 0) {
			st->left = LEFT_GRID;
			d1 = st->x - (s->x0 + (double)(st->ir - 1) * s->dx);
		} else {
			st->left = LEFT_NONE;
		}
		if (st->ir < s->nx)
			d2 = s->x0 + (double)st->ir * s->dx - st->x;
		if (bridge(m, s->lambda, d1, d2, st->Ml, st->Mr, st->Lc) != 0)
			return rq_err_set(e, RQ_ECOMPUTE, "grf_stream: the "
			    "bridge to the datum at x = %.17g failed", st->x);
	}
	s->xdmin = s->xs[0];
	s->xdmax = s->xs[nd - 1];
	/* y-nodes (2-D kernels) */
	s->nyd = 0;
	for (n = 0; n < nd; n++)
		s->dyg[n] = s->dyn[n] = -1;
	if (D == 2) {
		double ylast = s->y0 + (double)(s->ny - 1) * s->dy;
		long *cell;
		key = malloc((size_t)nd * sizeof *key);
		cell = malloc((size_t)nd * sizeof *cell);
		if (!key || !cell) {
			free(key);
			free(cell);
			return rq_err_set(e, RQ_ENOMEM, "grf_stream: out of "
			    "memory");
		}
		n = 0;
		for (i = 0; i < nd; i++) {
			double y = s->ys[i], t = s->ny > 1 ? (y - s->y0) / s->dy :
			    (y - s->y0) / hy, r = nearbyint(t);
			if (fabs(t - r) <= SNAP && r >= 0 && r < (double)s->ny) {
				s->dyg[i] = (long)r;
				s->ys[i] = s->y0 + r * (s->ny > 1 ? s->dy : 0);
				continue;
			}
			key[n].v = y;
			key[n].i = i;
			n++;
		}
		qsort(key, (size_t)n, sizeof *key, cmp_key);
		for (i = 0; i < n; i++) {
			long d = key[i].i;
			double y = key[i].v;
			if (s->nyd > 0 && y - s->yn[s->nyd - 1].y <= SNAP * hy) {
				s->dyn[d] = s->nyd - 1;
				s->ys[d] = s->yn[s->nyd - 1].y;
				continue;
			}
			s->yn[s->nyd].y = y;
			cell[s->nyd] = y < s->y0 ? -1 : y > ylast ? s->ny - 1 :
			    (long)floor((y - s->y0) / s->dy);
			if (cell[s->nyd] > s->ny - 1)
				cell[s->nyd] = s->ny - 1;
			s->dyn[d] = s->nyd++;
		}
		free(key);
		/* neighbours: interior cells and the right edge left to
		 * right, the left edge right to left (toward the grid). */
		for (j = 0; j < s->nyd; j++) {
			ynode *y = &s->yn[j];
			long c = cell[j];
			double dl, rl, rr = 0, q;
			if (c < 0) {
				if (j + 1 < s->nyd && cell[j + 1] < 0) {
					y->kn = j + 1;
					y->kg = -1;
					dl = s->yn[j + 1].y - y->y;
				} else {
					y->kn = -1;
					y->kg = 0;
					dl = s->y0 - y->y;
				}
				y->rg = -1;
			} else {
				double yc = s->y0 + (double)c * s->dy;
				if (j > 0 && cell[j - 1] == c) {
					y->kn = j - 1;
					y->kg = -1;
					dl = y->y - s->yn[j - 1].y;
				} else {
					y->kn = -1;
					y->kg = c;
					dl = y->y - yc;
				}
				y->rg = c < s->ny - 1 ? c + 1 : -1;
				if (y->rg >= 0)
					rr = exp(-(yc + s->dy - y->y) *
					    s->k.inv_ell[1]);
			}
			rl = exp(-dl * s->k.inv_ell[1]);
			if (y->rg >= 0) {
				/* OU bridge between two known values */
				double den = -expm1(log(rl * rr) * 2);
				double ol = -expm1(-2 * dl * s->k.inv_ell[1]);
				double orr = 1 - rr * rr;
				y->al = rl * orr / den;
				y->be = rr * ol / den;
				q = ol * orr / den;
			} else {
				y->al = rl;
				y->be = 0;
				q = -expm1(-2 * dl * s->k.inv_ell[1]);
			}
			y->c = sqrt(q > 0 ? q : 0);
		}
		free(cell);
		/* ky between grid rows and data */
		for (i = 0; i < nd; i++)
			for (j = 0; j < s->ny; j++)
				s->Kyg[i * s->ny + j] = ky_unit(s, s->y0 +
				    (double)j * s->dy - s->ys[i]);
	}
	return RQ_OK;
}

/* K_DD + nugget I on the snapped positions, factored. */
static int
plan_kriging(grf_stream *s, rq_err *e)
{
	long nd = s->nd, i, j;
	lapack_int info;

	for (j = 0; j < nd; j++)
		for (i = j; i < nd; i++) {
			double p[2] = { s->xs[i], s->ys[i] },
			    q[2] = { s->xs[j], s->ys[j] };
			s->Kc[i + j * nd] = grf_kernel_eval(&s->k, p, q, NULL) +
			    (i == j ? s->nugget : 0);
		}
	info = LAPACKE_dpotrf(LAPACK_COL_MAJOR, 'L', (lapack_int)nd, s->Kc,
	    (lapack_int)nd);
	if (info != 0)
		return rq_err_set(e, RQ_ECOMPUTE, "grf_stream: the data "
		    "covariance K_DD + nugget I is not positive definite "
		    "(pivot %d; repeated points need a nugget > 0)", (int)info);
	return RQ_OK;
}

int
grf_stream_new(grf_stream **out, const grf_kernel *k, double x0,
    double dx, long nx, double y0, double dy, long ny, const double *xd,
    const double *zd, long nd, double nugget, rq_err *e)
{
	grf_stream *s;
	double Pinf[M * M], Q[M * M], u;
	int rc;

	if (!out)
		return rq_err_set(e, RQ_EARG, "grf_stream: no output pointer");
	*out = NULL;
	if (!grf_stream_supported(k))
		return rq_err_set(e, RQ_EARG, "grf_stream: kernel %s in %d-D "
		    "is not Markov along x (stream needs ou, or matern12/32/52 "
		    "in 1-D)", k ? grf_kind_name(k->kind) : "(none)",
		    k ? k->dim : 0);
	if (!(dx > 0) || !isfinite(dx) || !isfinite(x0) || !isfinite(y0) ||
	    nx < 1 || ny < 1 || (ny > 1 && (!(dy > 0) || !isfinite(dy))))
		return rq_err_set(e, RQ_EARG, "grf_stream: bad grid (need dx > "
		    "0, nx >= 1, ny >= 1, dy > 0 when ny > 1)");
	if (k->dim == 1 && ny != 1)
		return rq_err_set(e, RQ_EARG, "grf_stream: a 1-D kernel needs "
		    "ny = 1");
	if (nd < 0 || (nd > 0 && (!xd || !zd)) || !(nugget >= 0) ||
	    !isfinite(nugget))
		return rq_err_set(e, RQ_EARG, "grf_stream: bad data (nd >= 0, "
		    "coordinates and values, nugget >= 0)");
	if ((double)nx * (double)ny >= (double)GRF_STREAM_CTR_EXTRA ||
	    (double)nx * (double)ny * GRF_STREAM_MAXM >=
	    (double)GRF_STREAM_CTR_REGION ||
	    (double)nd * (double)(ny * GRF_STREAM_MAXM + nd) >=
	    (double)GRF_STREAM_CTR_REGION)
		return rq_err_set(e, RQ_EARG, "grf_stream: grid or data too "
		    "large for the noise counters");
	s = calloc(1, sizeof *s);
	if (!s)
		return rq_err_set(e, RQ_ENOMEM, "grf_stream: out of memory");
	s->k = *k;
	s->dim = k->dim;
	s->m = ss_dim(k, &s->lambda);
	s->sigma = sqrt(k->sigma2);
	s->x0 = x0;
	s->dx = dx;
	s->nx = nx;
	s->y0 = y0;
	s->dy = ny > 1 ? dy : 0;
	s->ny = ny;
	s->nd = nd;
	s->nugget = nugget;
	ss_A(s->m, s->lambda * dx, s->A);
	ss_Q(s->m, s->lambda * dx, Q);
	ss_Q(s->m, INFINITY, Pinf);
	if (chol_psd(s->m, Q, s->Lq) != 0 || chol_psd(s->m, Pinf, s->Lp)) {
		grf_stream_free(s);
		return rq_err_set(e, RQ_ECOMPUTE, "grf_stream: process noise "
		    "not positive semi-definite");
	}
	if (ny > 1) {
		s->by = exp(-dy * k->inv_ell[1]);
		s->sby = sqrt(-expm1(-2 * dy * k->inv_ell[1]));
	}
	/* lag beyond which kx < NEGLIGIBLE */
	for (u = 0; kx_unit(s, u / s->lambda) >= GRF_STREAM_NEGLIGIBLE;
	    u += UCUT_STEP)
		;
	s->xcut = u / s->lambda;
	if (nd > 0) {
		size_t n = (size_t)nd;
		s->xs = malloc(n * sizeof *s->xs);
		s->ys = malloc(n * sizeof *s->ys);
		s->zs = malloc(n * sizeof *s->zs);
		s->orig = malloc(n * sizeof *s->orig);
		s->dstep = malloc(n * sizeof *s->dstep);
		s->dyg = malloc(n * sizeof *s->dyg);
		s->dyn = malloc(n * sizeof *s->dyn);
		s->Kc = malloc(n * n * sizeof *s->Kc);
		s->xst = malloc(n * sizeof *s->xst);
		s->yn = malloc(n * sizeof *s->yn);
		if (s->dim == 2)
			s->Kyg = malloc(n * (size_t)ny * sizeof *s->Kyg);
		if (!s->xs || !s->ys || !s->zs || !s->orig || !s->dstep ||
		    !s->dyg || !s->dyn || !s->Kc || !s->xst || !s->yn ||
		    (s->dim == 2 && !s->Kyg)) {
			grf_stream_free(s);
			return rq_err_set(e, RQ_ENOMEM, "grf_stream: out of "
			    "memory for %ld data", nd);
		}
		if ((rc = plan_data(s, xd, zd, e)) != RQ_OK ||
		    (rc = plan_kriging(s, e)) != RQ_OK) {
			grf_stream_free(s);
			return rc;
		}
	}
	*out = s;
	return RQ_OK;
}

/* ---------------------------------------------------------------- */
/* Draws. */

typedef struct work {
	double *ua, *ub, *sa, *sb;   /* grid states, x-step states */
	double *g, *z, *corr, *lf, *pk; /* profiles */
	double *bk;                  /* ou correction, right sums per step */
	long kl;                     /* last step folded into lf */
	double *fd, *r;
	double *uh, *fh;             /* y-node processes and values */
	long *uhk, *fhk, *stack;
} work;

static void
work_free(work *w)
{
	free(w->ua);
	free(w->uhk);
}

static int
work_new(const grf_stream *s, work *w, rq_err *e)
{
	size_t nm = (size_t)s->ny * (size_t)s->m, ny = (size_t)s->ny;
	size_t nd = (size_t)s->nd, nyd = (size_t)s->nyd;
	size_t nb = s->m == 1 ? (size_t)s->nxs * ny : 0;
	double *p;
	long *q;

	memset(w, 0, sizeof *w);
	w->ua = malloc((4 * nm + 5 * ny + nb + 2 * nd + 2 * nyd + 1) *
	    sizeof(double));
	w->uhk = malloc((3 * nyd + 1) * sizeof(long));
	if (!w->ua || !w->uhk) {
		work_free(w);
		return rq_err_set(e, RQ_ENOMEM, "grf_stream: out of memory "
		    "for the work space");
	}
	p = w->ua;
	w->ub = p += nm;
	w->sa = p += nm;
	w->sb = p += nm;
	w->g = p += nm;
	w->z = p += ny;
	w->corr = p += ny;
	w->lf = p += ny;
	w->pk = p += ny;
	w->bk = p += ny;
	w->fd = p += nb;
	w->r = p += nd;
	w->uh = p += nd;
	w->fh = p += nyd;
	q = w->uhk;
	w->fhk = q += nyd;
	w->stack = q += nyd;
	return RQ_OK;
}

/* Grid slice ix into u from the previous slice up (ix > 0). */
static void
grid_step(const grf_stream *s, uint64_t seed, uint64_t index, long ix,
    const double *up, double *u)
{
	long j, ny = s->ny;
	int m = s->m, a, b;
	uint64_t c0 = (uint64_t)ix * (uint64_t)ny;

	if (m == 1) {
		double A = s->A[0], L = ix ? s->Lq[0] : s->Lp[0];
		if (ix == 0)
			for (j = 0; j < ny; j++)
				u[j] = L * rng_normal_at(seed, index, c0 + j);
		else
			for (j = 0; j < ny; j++)
				u[j] = A * up[j] + L * rng_normal_at(seed, index,
				    c0 + j);
		return;
	}
	for (j = 0; j < ny; j++) {
		double w[M], *uj = u + j * m;
		const double *L = ix ? s->Lq : s->Lp;
		uint64_t node = c0 + (uint64_t)j;
		w[0] = rng_normal_at(seed, index, node);
		for (a = 1; a < m; a++)
			w[a] = rng_normal_at(seed, index, GRF_STREAM_CTR_EXTRA +
			    node * (uint64_t)(m - 1) + (uint64_t)(a - 1));
		for (a = 0; a < m; a++) {
			double v = 0;
			for (b = 0; b <= a; b++)
				v += L[a + b * m] * w[b];
			if (ix)
				for (b = 0; b < m; b++)
					v += s->A[a + b * m] * up[j * m + b];
			uj[a] = v;
		}
	}
}

/* Unit-variance profile across the rows: z = Ly u_0 (Ly by the AR(1)
 * recursion of the exponential ky). */
static void
profile(const grf_stream *s, const double *u, double *z)
{
	long j, ny = s->ny;
	int m = s->m;

	z[0] = u[0];
	for (j = 1; j < ny; j++)
		z[j] = s->by * z[j - 1] + s->sby * u[j * m];
}

/* Value of y-node jj at x-step k (g: sigma-scaled grid profile there). */
static double
ynode_value(const grf_stream *s, work *w, uint64_t seed, uint64_t index,
    long k, long jj, const double *g)
{
	long top = 0, t;

	/* walk toward the grid until a known value */
	for (t = jj; t >= 0 && w->fhk[t] != k; t = s->yn[t].kn)
		w->stack[top++] = t;
	while (top > 0) {
		const ynode *y;
		double u, known;
		t = w->stack[--top];
		y = &s->yn[t];
		u = rng_normal_at(seed, index, GRF_STREAM_CTR_YNODE +
		    (uint64_t)k * (uint64_t)s->nyd + (uint64_t)t);
		if (w->uhk[t] >= 0) {
			double d = s->xst[k].x - s->xst[w->uhk[t]].x;
			double rho = exp(-d * s->lambda);
			u = rho * w->uh[t] + sqrt(-expm1(-2 * d * s->lambda)) *
			    u;
		}
		w->uh[t] = u;
		w->uhk[t] = k;
		known = y->kn >= 0 ? w->fh[y->kn] : g[y->kg];
		w->fh[t] = y->al * known + (y->rg >= 0 ? y->be * g[y->rg] : 0) +
		    y->c * s->sigma * u;
		w->fhk[t] = k;
	}
	return w->fh[jj];
}

/* The prior draw at x-step k (state in st), into w->fd. */
static void
step_values(const grf_stream *s, work *w, uint64_t seed, uint64_t index,
    long k, const double *st)
{
	const xstep *x = &s->xst[k];
	long n, j;

	if (s->dim == 1) {
		for (n = x->d0; n < x->d0 + x->nd; n++)
			w->fd[n] = s->sigma * st[0];
		return;
	}
	profile(s, st, w->g);
	for (j = 0; j < s->ny; j++)
		w->g[j] *= s->sigma;
	for (n = x->d0; n < x->d0 + x->nd; n++)
		w->fd[n] = s->dyg[n] >= 0 ? w->g[s->dyg[n]] :
		    ynode_value(s, w, seed, index, k, s->dyn[n], w->g);
}

/* Bridge x-step k from its left (sl, or none) and right (sr) states. */
static void
step_state(const grf_stream *s, uint64_t seed, uint64_t index, long k,
    const double *sl, const double *sr, double *st)
{
	const xstep *x = &s->xst[k];
	int m = s->m, a, b;
	long j;
	uint64_t c0 = GRF_STREAM_CTR_XSTEP + (uint64_t)k * (uint64_t)s->ny *
	    (uint64_t)m;

	for (j = 0; j < s->ny; j++) {
		double v[M];
		for (a = 0; a < m; a++)
			v[a] = rng_normal_at(seed, index, c0 + (uint64_t)(j * m +
			    a));
		for (a = 0; a < m; a++) {
			double t = 0;
			for (b = 0; b < m; b++) {
				if (sl)
					t += x->Ml[a + b * m] * sl[j * m + b];
				if (sr)
					t += x->Mr[a + b * m] * sr[j * m + b];
				t += x->Lc[a + b * m] * v[b];
			}
			st[j * m + a] = t;
		}
	}
}

/* Pass 1: the prior draw at the data, jointly with the grid. */
static void
data_pass(const grf_stream *s, work *w, uint64_t seed, uint64_t index)
{
	long ix, k = 0, j;
	double *up = w->ua, *uc = w->ub, *sp = w->sa, *sc = w->sb, *t;
	size_t nm = (size_t)s->ny * (size_t)s->m;

	for (j = 0; j < s->nyd; j++)
		w->uhk[j] = w->fhk[j] = -1;
	for (ix = 0; ix <= s->ix_end; ix++) {
		grid_step(s, seed, index, ix, up, uc);
		for (; k < s->nxs && s->xst[k].ir == ix; k++) {
			const xstep *x = &s->xst[k];
			if (x->on >= 0)
				memcpy(sc, uc, nm * sizeof *sc);
			else
				step_state(s, seed, index, k, x->left ==
				    LEFT_GRID ? up : x->left == LEFT_STEP ? sp :
				    NULL, uc, sc);
			step_values(s, w, seed, index, k, sc);
			t = sp, sp = sc, sc = t;
		}
		t = up, up = uc, uc = t;
	}
	/* beyond the last slice: forward only */
	for (; k < s->nxs; k++) {
		const xstep *x = &s->xst[k];
		step_state(s, seed, index, k, x->left == LEFT_GRID ? up : sp,
		    NULL, sc);
		step_values(s, w, seed, index, k, sc);
		t = sp, sp = sc, sc = t;
	}
}

/* out[0..ny-1] += wgt ky(y_iy - y_d) (out[0] += wgt on a profile). */
static void
add_datum(const grf_stream *s, long d, double wgt, double *out)
{
	long j, ny = s->ny;

	if (s->dim == 1) {
		out[0] += wgt;
		return;
	}
	for (j = 0; j < ny; j++)
		out[j] += wgt * s->Kyg[d * ny + j];
}

/* sum_d sigma2 kx(x - x_d) ky(y - y_d) r_d over data within xcut, added
 * to out[0..ny-1]. */
static void
corr_direct(const grf_stream *s, double x, const double *r, double *out)
{
	long lo = 0, hi = s->nd, mid, d;

	/* first datum with x_d >= x - xcut */
	while (lo < hi) {
		mid = lo + (hi - lo) / 2;
		if (s->xs[mid] < x - s->xcut)
			lo = mid + 1;
		else
			hi = mid;
	}
	for (d = lo; d < s->nd && s->xs[d] <= x + s->xcut; d++)
		add_datum(s, d, s->k.sigma2 * kx_unit(s, x - s->xs[d]) * r[d], out);
}

/* Profile sigma2 sum_{d in x-step k} r_d ky(y_iy - y_d) into out. */
static void
step_profile(const grf_stream *s, long k, const double *r, double *out)
{
	const xstep *x = &s->xst[k];
	long d;

	memset(out, 0, (size_t)s->ny * sizeof *out);
	for (d = x->d0; d < x->d0 + x->nd; d++)
		add_datum(s, d, s->k.sigma2 * r[d], out);
}

/* ou along x (m = 1): the correction c(x) = sum_k e^(-lambda |x - x_k|)
 * P_k splits into the steps at or left of x, carried forward slice by
 * slice (lf, with its last step kl), and those right of x, B_kr =
 * sum_{k >= kr} e^(-lambda (x_k - x_kr)) P_k summed backward once per
 * draw.  Exact, O(ny) per slice, every factor a decay (no overflow). */
static void
corr_prepare(const grf_stream *s, work *w, const double *r)
{
	long k, j, ny = s->ny;
	double *b;

	for (k = s->nxs - 1; k >= 0; k--) {
		b = w->bk + k * ny;
		step_profile(s, k, r, b);
		if (k + 1 < s->nxs) {
			double f = exp(-(s->xst[k + 1].x - s->xst[k].x) *
			    s->lambda);
			for (j = 0; j < ny; j++)
				b[j] += f * b[ny + j];
		}
	}
	memset(w->lf, 0, (size_t)ny * sizeof *w->lf);
	w->kl = -1;
}

/* Kriging correction at slice ix into w->corr (zero without data). */
static void
correction(const grf_stream *s, work *w, long ix, const double *r)
{
	double x = s->x0 + (double)ix * s->dx, fl, fr;
	long j, ny = s->ny, kr;

	memset(w->corr, 0, (size_t)ny * sizeof *w->corr);
	if (s->nd == 0)
		return;
	if (s->m > 1) {
		if (x >= s->xdmin - s->xcut && x <= s->xdmax + s->xcut)
			corr_direct(s, x, r, w->corr);
		return;
	}
	while (w->kl + 1 < s->nxs && s->xst[w->kl + 1].x <= x) {
		long k = w->kl + 1;
		fl = w->kl >= 0 ? exp(-(s->xst[k].x - s->xst[w->kl].x) *
		    s->lambda) : 0;
		step_profile(s, k, r, w->pk);
		for (j = 0; j < ny; j++)
			w->lf[j] = fl * w->lf[j] + w->pk[j];
		w->kl = k;
	}
	kr = w->kl + 1;
	fl = w->kl >= 0 ? exp(-(x - s->xst[w->kl].x) * s->lambda) : 0;
	fr = kr < s->nxs ? exp(-(s->xst[kr].x - x) * s->lambda) : 0;
	for (j = 0; j < ny; j++)
		w->corr[j] = fl * w->lf[j] + (fr > 0 ? fr * w->bk[kr * ny + j] :
		    0);
}

/* Pass 2: the grid again, corrected, to the callback.  r: the kriging
 * weights (sorted data order), or NULL for no correction; with_field 0
 * streams the correction alone (the posterior mean). */
static int
stream_pass(const grf_stream *s, work *w, uint64_t seed, uint64_t index,
    const double *r, int with_field, grf_stream_slice_fn slice, void *ctx,
    rq_err *e)
{
	long ix, j, ny = s->ny;
	double *up = w->ua, *uc = w->ub, *t;
	int rc;

	if (r && s->m == 1)
		corr_prepare(s, w, r);
	for (ix = 0; ix < s->nx; ix++) {
		if (r)
			correction(s, w, ix, r);
		if (with_field) {
			grid_step(s, seed, index, ix, up, uc);
			profile(s, uc, w->z);
			for (j = 0; j < ny; j++)
				w->z[j] = s->sigma * w->z[j] +
				    (r ? w->corr[j] : 0);
			t = up, up = uc, uc = t;
		} else {
			for (j = 0; j < ny; j++)
				w->z[j] = r ? w->corr[j] : 0;
		}
		if ((rc = slice(ctx, ix, w->z)) != 0)
			return rq_err_set(e, rc, "grf_stream: stopped by the "
			    "slice callback at slice %ld", ix);
	}
	return RQ_OK;
}

int
grf_stream_draw(const grf_stream *s, uint64_t seed, uint64_t index,
    grf_stream_slice_fn slice, void *ctx, rq_err *e)
{
	work w;
	int rc;
	long n;

	if (!s || !slice)
		return rq_err_set(e, RQ_EARG, "grf_stream_draw: no plan or "
		    "callback");
	if ((rc = work_new(s, &w, e)) != RQ_OK)
		return rc;
	if (s->nd > 0) {
		double sn = sqrt(s->nugget);
		data_pass(s, &w, seed, index);
		for (n = 0; n < s->nd; n++)
			w.r[n] = s->zs[n] - w.fd[n] - sn * rng_normal_at(seed,
			    index, GRF_STREAM_CTR_NOISE + (uint64_t)s->orig[n]);
		if (LAPACKE_dpotrs(LAPACK_COL_MAJOR, 'L', (lapack_int)s->nd, 1,
		    s->Kc, (lapack_int)s->nd, w.r, (lapack_int)s->nd) != 0) {
			work_free(&w);
			return rq_err_set(e, RQ_ECOMPUTE, "grf_stream: kriging "
			    "solve failed");
		}
	}
	rc = stream_pass(s, &w, seed, index, s->nd > 0 ? w.r : NULL, 1, slice,
	    ctx, e);
	work_free(&w);
	return rc;
}

int
grf_stream_mean(const grf_stream *s, grf_stream_slice_fn slice, void *ctx,
    rq_err *e)
{
	work w;
	int rc;

	if (!s || !slice)
		return rq_err_set(e, RQ_EARG, "grf_stream_mean: no plan or "
		    "callback");
	if ((rc = work_new(s, &w, e)) != RQ_OK)
		return rc;
	if (s->nd > 0) {
		memcpy(w.r, s->zs, (size_t)s->nd * sizeof *w.r);
		if (LAPACKE_dpotrs(LAPACK_COL_MAJOR, 'L', (lapack_int)s->nd, 1,
		    s->Kc, (lapack_int)s->nd, w.r, (lapack_int)s->nd) != 0) {
			work_free(&w);
			return rq_err_set(e, RQ_ECOMPUTE, "grf_stream: kriging "
			    "solve failed");
		}
	}
	rc = stream_pass(s, &w, 0, 0, s->nd > 0 ? w.r : NULL, 0, slice, ctx, e);
	work_free(&w);
	return rc;
}
