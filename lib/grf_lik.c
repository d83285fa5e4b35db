/*
 * grf_lik.c — log marginal likelihood, gradient and LOO of a GRF model
 * on the dense and Kronecker paths (see grf_lik.h).
 *
 * Dense (R&W Algorithm 2.1 and eq. 5.9): L = chol(K); alpha = K^-1 r;
 * log p = -r'alpha/2 - sum log L_ii - n/2 log 2pi; with W = alpha alpha'
 * - K^-1, d log p / d theta_j = tr(W dK/dtheta_j) / 2, accumulated pair
 * by pair so that no dK matrix is stored, or per lattice offset class
 * when the points lie on a lattice (see LAT_TOL_ULP).  The Fisher
 * information (R&W 5.4.1) is tr(A_a A_b) / 2 with A_a = L^-1 dK_a L^-T.
 *
 * Kronecker (Saatci 2012, "Scalable inference for structured Gaussian
 * process models", ch. 5): Kx = Qx Lx Qx', Ky = Qy Ly Qy', K = (Qx (x)
 * Qy)(sigma2 Lx (x) Ly + s2 I)(Qx (x) Qy)'.  A field on the grid is an
 * nx x ny matrix M (column-major, M[i + nx j] at (x_i, y_j)) and
 * (Qx (x) Qy)' vec(M) = vec(Qx' M Qy).  With D = sigma2 lx_i ly_j + s2
 * and At = T(r) / D: r' K^-1 r = sum T(r) At, log|K| = sum log D,
 * dK/dlog sigma2 term: sigma2 (sum lx ly At^2 - sum lx ly / D),
 * dK/dlog ell_x: sigma2 (alpha' (dKx (x) Ky) alpha - tr(K^-1 (dKx (x)
 * Ky))), the quadratic form in data space (A = Qx At Qy', sum (dKx A
 * Ky) o A) and the trace as <dKx, Qx diag(w) Qx'>, w_i = sum_j ly_j /
 * D_ij; likewise for y.
 */
#include "grf_lik.h"

#include <cblas.h>
#include <float.h>
#include <lapacke.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#define LOG_2PI 1.8378770664093454836
/* Jitter: first try JITTER0 of the variance scale, then ten times more,
 * up to JITTER_MAX; beyond that the covariance is declared singular. */
#define JITTER0 1e-10
#define JITTER_MAX 1e-4
/* Kronecker: the smallest eigenvalue sum accepted, relative to the
 * variance scale, before jitter is added. */
#define KRON_DMIN 1e-13

struct grf_lik {
	const grf_data *d;
	grf_kernel k;
	grf_mean mean;
	int q;                        /* mean basis size */
	int est_nugget;
	double fixed_nugget;
	int npar;
	grf_path path;
	double center[GRF_MAX_DIM];   /* of the mean basis */
	double *H;                    /* n x q, column-major */
	double beta[GRF_MAX_BETA];    /* centered basis coefficients */
	double jitter_max;
	int have_inverse;             /* dense: K holds K^-1 */
	/* dense */
	double *K, *r, *alpha, *KiH;
	/* kronecker */
	size_t nx, ny, *idx;
	double *gx, *gy;
	double *Kx, *Ky, *Qx, *Qy, *lx, *ly, *dKx, *dKy, *Bw, *Pw;
	double *Dm, *Rt, *At, *Ad, *M, *Ht, *tmp;
	double s2_used;
	double cache_ell[2];          /* log ell of the cached axis eig */
	int cache_ok[2];
	double *Yt;                   /* transformed data, valid if yt_ok */
	double *dK;                   /* dense Fisher: np matrices dK/dtheta */
	grf_nn_pt *nnp;               /* dense nn, nn-full: per point, for the
	                                 current parameters */
	double *Mf;                   /* dense Fisher scratch, npar n x n */
	double *Ldiag;                /* dense Fisher: the Cholesky factor's
	                                 diagonal (its L' is K's upper
	                                 triangle, see eval_dense) */
	int dk_ok;
	int keep;                     /* write dK (grf_lik_set_keep) */
	int vup;                      /* this evaluation: fill_cols keeps the
	                                 kernel's values in K's strict upper
	                                 triangle (dpotrf, dpotri leave it),
	                                 grad_cols takes them from there */
	double *dKx2;                 /* Fisher scratch, nx x nx */
	int yt_ok;
	int threads;                  /* dense: threads inside an evaluation */
	/* dense, stationary kernel, points on a lattice: offset classes
	 * (see lattice_classes); ncls 0 when not used, ncls_found when
	 * found */
	size_t ncls, ncls_found;
	int *lk;                      /* n x dim lattice indices */
	size_t cstride[GRF_MAX_DIM];  /* class = sum_c |dk_c| cstride[c] */
	double lh[GRF_MAX_DIM];       /* lattice spacing per coordinate */
	double *cv, *cg, *cw;         /* values, gradients (ncls x np), W sums
	                                 (PAR_BLOCKS x ncls) */
};

/* Threads inside one dense evaluation: the O(n^2) kernel loops (the
 * fill of K and the gradient's pair sums, where the kernel's own cost
 * lies: exp, K_nu, asin) are cut into PAR_BLOCKS column blocks of equal
 * pair counts, fixed whatever the number of threads; each block sums its
 * own part of the gradient and the parts are added in block order, so
 * the result has the same bits for any thread count.  The Fisher
 * information's products K^-1 dK_a and traces are split by parameter. */
#define PAR_BLOCKS 16

/* Lattice offset classes.  A stationary kernel depends on the offset
 * x_i - x_j only, through |dx_c| (every kernel here is even in each
 * coordinate).  When every coordinate's values lie on a lattice v0 + k h
 * (a measured road: slices at fixed spacing, points every few cm), a
 * pair's offset is (|dk_1| h_1, .., |dk_dim| h_dim), and the number of
 * distinct offsets, prod_c (kmax_c + 1), is far below the n(n+1)/2
 * pairs: the kernel and its gradient are computed once per offset class
 * (a Matern K_nu and its nu derivative: four Bessel functions per class
 * instead of per pair), and the gradient pass sums W = alpha alpha' -
 * K^-1 per class.  A value is on the lattice when within LAT_TOL_ULP
 * units of rounding of the coordinates' magnitude of v0 + k h: the
 * offsets then differ from the computed differences by rounding only.
 * Used when the classes number at most 1/LAT_MIN_GAIN of the pairs and
 * at most LAT_MAXCLS (the W sums take PAR_BLOCKS x ncls doubles). */
#define LAT_TOL_ULP 64.0
#define LAT_MIN_GAIN 8
#define LAT_MAXCLS 65536

static int
cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return x < y ? -1 : x > y;
}

/* Sorted distinct values of coordinate c; returns the count. */
static size_t
distinct(const grf_data *d, int c, double *out)
{
	size_t i, m = 0;

	for (i = 0; i < d->n; i++)
		out[i] = d->x[i * d->dim + c];
	qsort(out, d->n, sizeof *out, cmp_double);
	for (i = 0; i < d->n; i++)
		if (i == 0 || out[i] != out[m - 1])
			out[m++] = out[i];
	return m;
}

static size_t
find(const double *v, size_t n, double x)
{
	size_t lo = 0, hi = n;

	while (hi - lo > 1) {
		size_t mid = (lo + hi) / 2;
		if (v[mid] <= x)
			lo = mid;
		else
			hi = mid;
	}
	return lo;
}

/* Detects a full rectangular grid; fills nx, ny, gx, gy, idx. */
static int
detect_grid(grf_lik *L)
{
	const grf_data *d = L->d;
	size_t i, nx, ny;
	double *vx, *vy;
	size_t *idx;

	if (d->dim != 2 || d->n < 4)
		return 0;
	vx = malloc(d->n * sizeof *vx);
	vy = malloc(d->n * sizeof *vy);
	if (!vx || !vy)
		goto no;
	nx = distinct(d, 0, vx);
	ny = distinct(d, 1, vy);
	if (nx < 2 || ny < 2 || nx * ny != d->n)
		goto no;
	if (!(idx = malloc(d->n * sizeof *idx)))
		goto no;
	for (i = 0; i < d->n; i++)
		idx[i] = (size_t)-1;
	for (i = 0; i < d->n; i++) {
		size_t a = find(vx, nx, d->x[2 * i]);
		size_t b = find(vy, ny, d->x[2 * i + 1]);
		size_t slot = a + nx * b;
		if (idx[slot] != (size_t)-1) {
			free(idx);
			goto no;
		}
		idx[slot] = i;
	}
	L->nx = nx;
	L->ny = ny;
	L->gx = realloc(vx, nx * sizeof *vx);
	L->gy = realloc(vy, ny * sizeof *vy);
	L->idx = idx;
	return 1;
no:
	free(vx);
	free(vy);
	return 0;
}

/* Sets up the lattice offset classes of L (see LAT_TOL_ULP) when the
 * points allow it; otherwise leaves ncls 0.  O(n log n). */
static void
lattice_classes(grf_lik *L)
{
	const grf_data *d = L->d;
	size_t n = d->n, i, m, ncls = 1, npairs = n * (n + 1) / 2;
	double *v;
	int c, D = d->dim;

	if (n < 2 || !(v = malloc(n * sizeof *v)))
		return;
	if (!(L->lk = malloc(n * (size_t)D * sizeof *L->lk)))
		goto no;
	for (c = 0; c < D; c++) {
		double v0, g0 = INFINITY, h, tol, kl;
		m = distinct(d, c, v);
		v0 = v[0];
		for (i = 1; i < m; i++)
			if (v[i] - v[i - 1] < g0)
				g0 = v[i] - v[i - 1];
		tol = LAT_TOL_ULP * DBL_EPSILON * fmax(fabs(v0), fabs(v[m - 1]));
		kl = m > 1 ? nearbyint((v[m - 1] - v0) / g0) : 0;
		if (!(kl + 1 <= (double)LAT_MAXCLS / (double)ncls))
			goto no;
		h = kl > 0 ? (v[m - 1] - v0) / kl : 1;
		for (i = 0; i < n; i++) {
			double x = d->x[i * D + c], k = nearbyint((x - v0) / h);
			if (!(fabs(x - (v0 + k * h)) <= tol))
				goto no;
			L->lk[i * D + c] = (int)k;
		}
		L->lh[c] = h;
		L->cstride[c] = ncls;
		ncls *= (size_t)kl + 1;
	}
	if (ncls > npairs / LAT_MIN_GAIN)
		goto no;
	if (!(L->cv = malloc(ncls * sizeof *L->cv)) ||
	    !(L->cg = malloc(ncls * (size_t)L->k.np * sizeof *L->cg)) ||
	    !(L->cw = malloc(ncls * PAR_BLOCKS * sizeof *L->cw)))
		goto no;
	L->ncls = L->ncls_found = ncls;
	free(v);
	return;
no:
	free(v);
	free(L->lk);
	free(L->cv);
	free(L->cg);
	free(L->cw);
	L->lk = NULL;
	L->cv = L->cg = L->cw = NULL;
	L->ncls = L->ncls_found = 0;
}

size_t
grf_lik_offset_classes(const grf_lik *L)
{
	return L->ncls;
}

size_t
grf_lik_use_offset_classes(grf_lik *L, int on)
{
	L->ncls = on ? L->ncls_found : 0;
	return L->ncls;
}

/* The offset class of the pair (i, j). */
static size_t
pair_class(const grf_lik *L, size_t i, size_t j)
{
	const int *a = L->lk + i * (size_t)L->d->dim;
	const int *b = L->lk + j * (size_t)L->d->dim;
	size_t cl = 0;
	int c;

	for (c = 0; c < L->d->dim; c++)
		cl += (size_t)abs(a[c] - b[c]) * L->cstride[c];
	return cl;
}

/* The kernel (and with grad its gradient) of every offset class. */
static void
class_tables(grf_lik *L, int grad)
{
	double off[GRF_MAX_DIM], zero[GRF_MAX_DIM] = { 0 };
	size_t cl, r;
	int c, D = L->d->dim, np = L->k.np;

	for (cl = 0; cl < L->ncls; cl++) {
		for (c = 0, r = cl; c < D; c++) {
			size_t span = c + 1 < D ? L->cstride[c + 1] / L->cstride[c] :
			    L->ncls / L->cstride[c];
			off[c] = (double)(r % span) * L->lh[c];
			r /= span;
		}
		L->cv[cl] = grf_kernel_eval(&L->k, off, zero, grad ?
		    L->cg + cl * (size_t)np : NULL);
	}
}

void
grf_lik_free(grf_lik *L)
{
	if (!L)
		return;
	free(L->H);
	free(L->K);
	free(L->r);
	free(L->alpha);
	free(L->KiH);
	free(L->idx);
	free(L->gx);
	free(L->gy);
	free(L->Qx);
	free(L->Qy);
	free(L->lx);
	free(L->ly);
	free(L->dKx);
	free(L->dKy);
	free(L->Kx);
	free(L->Ky);
	free(L->Bw);
	free(L->Pw);
	free(L->Ad);
	free(L->Yt);
	free(L->dK);
	free(L->Mf);
	free(L->Ldiag);
	free(L->dKx2);
	free(L->Dm);
	free(L->Rt);
	free(L->At);
	free(L->M);
	free(L->Ht);
	free(L->tmp);
	free(L->lk);
	free(L->cv);
	free(L->cg);
	free(L->cw);
	free(L->nnp);
	free(L);
}

int
grf_lik_new(grf_lik **out, const grf_data *d, grf_kind kind, grf_mean mean,
    grf_path path, int est_nugget, double fixed_nugget, rq_err *e)
{
	grf_lik *L;
	size_t n = d->n, i;
	int c;

	*out = NULL;
	if (!(L = calloc(1, sizeof *L)))
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	L->d = d;
	if (grf_kernel_init(&L->k, kind, d->dim) != 0) {
		free(L);
		return rq_err_set(e, RQ_EARG, "kernel %s on %d dimensions",
		    grf_kind_name(kind), d->dim);
	}
	L->mean = mean;
	L->q = mean == GRF_MEAN_ZERO ? 0 : mean == GRF_MEAN_CONST ? 1 :
	    1 + d->dim;
	L->est_nugget = est_nugget;
	L->fixed_nugget = fixed_nugget;
	L->npar = L->k.np + (est_nugget ? 1 : 0);
	if (L->q) {
		if (!(L->H = malloc(n * (size_t)L->q * sizeof *L->H)))
			goto oom;
		for (c = 0; c < d->dim; c++) {
			double s = 0;
			for (i = 0; i < n; i++)
				s += d->x[i * d->dim + c];
			L->center[c] = s / (double)n;
		}
		for (i = 0; i < n; i++) {
			L->H[i] = 1;
			for (c = 1; c < L->q; c++)
				L->H[i + n * c] = d->x[i * d->dim + c - 1] -
				    L->center[c - 1];
		}
	}
	if (path != GRF_PATH_DENSE && grf_kernel_separable(kind) &&
	    detect_grid(L))
		L->path = GRF_PATH_KRON;
	else if (path == GRF_PATH_KRON) {
		grf_lik_free(L);
		return rq_err_set(e, RQ_EARG, "the Kronecker path needs a "
		    "separable kernel (se, ou) and data filling a rectangular "
		    "grid");
	} else
		L->path = GRF_PATH_DENSE;
	if (L->path == GRF_PATH_DENSE) {
		if (n > 100000) {
			grf_lik_free(L);
			return rq_err_set(e, RQ_EARG, "%zu points need a %.0f GiB "
			    "dense covariance; use gridded data with a separable "
			    "kernel, or fewer points", n,
			    (double)n * n * 8 / (1 << 30));
		}
		if (grf_kernel_stationary(kind))
			lattice_classes(L);
		if ((kind == GRF_NN || kind == GRF_NN_FULL) &&
		    !(L->nnp = malloc(n * sizeof *L->nnp)))
			goto oom;
		if (!(L->K = malloc(n * n * sizeof *L->K)) ||
		    !(L->r = malloc(n * sizeof *L->r)) ||
		    !(L->alpha = malloc(n * sizeof *L->alpha)) ||
		    (L->q && !(L->KiH = malloc(n * (size_t)L->q *
		    sizeof *L->KiH))))
			goto oom;
	} else {
		size_t nx = L->nx, ny = L->ny, m = nx > ny ? nx : ny;
		if (!(L->Kx = malloc(nx * nx * sizeof(double))) ||
		    !(L->Ky = malloc(ny * ny * sizeof(double))) ||
		    !(L->Bw = malloc(m * m * sizeof(double))) ||
		    !(L->Pw = malloc(m * m * sizeof(double))) ||
		    !(L->Ad = malloc(n * sizeof(double))) ||
		    !(L->Yt = malloc(n * sizeof(double))) ||
		    !(L->dKx2 = malloc(m * m * sizeof(double))) ||
		    !(L->Qx = malloc(nx * nx * sizeof(double))) ||
		    !(L->Qy = malloc(ny * ny * sizeof(double))) ||
		    !(L->lx = malloc(nx * sizeof(double))) ||
		    !(L->ly = malloc(ny * sizeof(double))) ||
		    !(L->dKx = malloc(nx * nx * sizeof(double))) ||
		    !(L->dKy = malloc(ny * ny * sizeof(double))) ||
		    !(L->Dm = malloc(n * sizeof(double))) ||
		    !(L->Rt = malloc(n * sizeof(double))) ||
		    !(L->At = malloc(n * sizeof(double))) ||
		    !(L->M = malloc(n * sizeof(double))) ||
		    !(L->tmp = malloc((n > m * m ? n : m * m) * sizeof(double))) ||
		    (L->q && !(L->Ht = malloc(n * (size_t)L->q *
		    sizeof(double)))))
			goto oom;
	}
	*out = L;
	return RQ_OK;
oom:
	grf_lik_free(L);
	return rq_err_set(e, RQ_ENOMEM, "out of memory for %zu points", n);
}

int
grf_lik_npar(const grf_lik *L)
{
	return L->npar;
}

int
grf_lik_nbeta(const grf_lik *L)
{
	return L->q;
}

grf_path
grf_lik_path(const grf_lik *L)
{
	return L->path;
}

void
grf_lik_grid(const grf_lik *L, size_t *nx, size_t *ny)
{
	*nx = L->nx;
	*ny = L->ny;
}

grf_kernel *
grf_lik_kernel(grf_lik *L)
{
	return &L->k;
}

double
grf_lik_jitter(const grf_lik *L)
{
	return L->jitter_max;
}

void
grf_lik_beta(const grf_lik *L, double *beta)
{
	int c;

	if (!L->q)
		return;
	beta[0] = L->beta[0];
	for (c = 1; c < L->q; c++) {
		beta[c] = L->beta[c];
		beta[0] -= L->beta[c] * L->center[c - 1];
	}
}

/* Solves the q x q SPD system A b = rhs in place (Cholesky). */
static int
small_spd_solve(double *A, double *rhs, int q)
{
	if (LAPACKE_dpotrf(LAPACK_COL_MAJOR, 'L', q, A, q) != 0)
		return -1;
	return LAPACKE_dpotrs(LAPACK_COL_MAJOR, 'L', q, 1, A, q, rhs, q) ? -1 : 0;
}

/* ======================= dense ======================= */
/* Where fill_cols keeps the kernel's value of the pair i > j (L->vup):
 * column j's pairs in the strict upper triangle's column n-1-j, rows 0
 * .. n-2-j, so that the fill and the gradient sums, which both run down
 * the lower triangle's columns, write and read them contiguously (the
 * mirror K[j + n i] had cost a cache line per pair). */
#define VUP(L, n, i, j) ((L)->K[((i) - (j) - 1) + (n) * ((n) - 1 - (j))])

/* Column j0 .. j1-1 of the lower triangle of K (diag added). */
static void
fill_cols(grf_lik *L, double diag, size_t j0, size_t j1)
{
	const grf_data *d = L->d;
	size_t n = d->n, i, j;

	for (j = j0; j < j1; j++) {
		const double *xj = d->x + j * (size_t)d->dim;
		if (L->ncls)
			for (i = j; i < n; i++)
				L->K[i + n * j] = L->cv[pair_class(L, i, j)];
		else if (L->nnp)
			for (i = j; i < n; i++) {
				double v = grf_kernel_nn_pair(&L->k, L->nnp + i,
				    L->nnp + j, NULL);
				L->K[i + n * j] = v;
				if (L->vup && i != j)
					VUP(L, n, i, j) = v;
			}
		else
			for (i = j; i < n; i++) {
				double v = grf_kernel_eval(&L->k,
				    d->x + i * (size_t)d->dim, xj, NULL);
				L->K[i + n * j] = v;
				if (L->vup && i != j)
					VUP(L, n, i, j) = v;
			}
		L->K[j + n * j] += diag;
	}
}

/* No loop vectorisation in grad_cols under GCC (lib/ is built with
 * -ftree-vectorize): its pair sums loaded two gradient entries at once,
 * just stored one by one by the kernel's call, which stalls store
 * forwarding (400 scattered points, matern32, 6 starts: 1.18 -> 1.04 s
 * with exp_neg, the same bits) */
#if defined(__GNUC__) && !defined(__clang__)
#define NO_VECTORIZE __attribute__((optimize("no-tree-vectorize")))
#else
#define NO_VECTORIZE
#endif

/* Gradient pair sums over columns j0 .. j1-1 into g[0..np-1]: tr(W dK)
 * / 2 with W = alpha alpha' - K^-1 (K holds K^-1), keeping dK when the
 * Fisher information is wanted. */
static void NO_VECTORIZE
grad_cols(grf_lik *L, size_t j0, size_t j1, double *gsum, double *wsum)
{
	const grf_data *d = L->d;
	size_t n = d->n, i, j, cl;
	int c, np = L->k.np;
	double *dK = L->keep ? L->dK : NULL;

	for (c = 0; c < np; c++)
		gsum[c] = 0;
	if (L->ncls) {
		/* W summed per offset class, then weighted by its gradient */
		memset(wsum, 0, L->ncls * sizeof *wsum);
		for (j = j0; j < j1; j++) {
			wsum[0] += 0.5 * (L->alpha[j] * L->alpha[j] - L->K[j + n * j]);
			for (i = j + 1; i < n; i++) {
				cl = pair_class(L, i, j);
				wsum[cl] += L->alpha[i] * L->alpha[j] - L->K[i + n * j];
				if (dK)
					for (c = 0; c < np; c++)
						dK[(size_t)c * n * n + i + n * j] =
						    dK[(size_t)c * n * n + j + n * i] =
						    L->cg[cl * (size_t)np + c];
			}
			if (dK)
				for (c = 0; c < np; c++)
					dK[(size_t)c * n * n + j + n * j] = L->cg[c];
		}
		for (cl = 0; cl < L->ncls; cl++)
			if (wsum[cl] != 0)
				for (c = 0; c < np; c++)
					gsum[c] += wsum[cl] * L->cg[cl * (size_t)np + c];
		return;
	}
	for (j = j0; j < j1; j++) {
		const double *xj = d->x + j * (size_t)d->dim;
		for (i = j; i < n; i++) {
			double g[GRF_MAX_KPAR], w = L->alpha[i] * L->alpha[j] -
			    L->K[i + n * j];
			if (i == j)
				w *= 0.5;
			if (L->nnp && L->vup && i != j)
				grf_kernel_nn_pair_grad(&L->k, L->nnp + i, L->nnp + j,
				    VUP(L, n, i, j), g);
			else if (L->nnp)
				grf_kernel_nn_pair(&L->k, L->nnp + i, L->nnp + j, g);
			else if (L->vup && i != j)
				grf_kernel_grad_from_value(&L->k, d->x + i *
				    (size_t)d->dim, xj, VUP(L, n, i, j), g);
			else
				grf_kernel_eval(&L->k, d->x + i * (size_t)d->dim, xj,
				    g);
			for (c = 0; c < np; c++)
				gsum[c] += w * g[c];
			if (dK)   /* kept for the Fisher information */
				for (c = 0; c < np; c++)
					dK[(size_t)c * n * n + i + n * j] =
					    dK[(size_t)c * n * n + j + n * i] = g[c];
		}
	}
}

struct par_job {
	grf_lik *L;
	int what;                 /* 0 fill, 1 gradient, 2 Fisher products */
	double diag;
	size_t cut[PAR_BLOCKS + 1];
	double part[PAR_BLOCKS][GRF_MAX_KPAR];
	int nt, t;
};

static void fisher_product(grf_lik *L, int a);

static void
par_run(struct par_job *p, int t)
{
	int b;

	if (p->what == 2) {
		for (b = t; b < p->L->npar; b += p->nt)
			fisher_product(p->L, b);
		return;
	}
	for (b = t; b < PAR_BLOCKS; b += p->nt)
		if (p->what == 0)
			fill_cols(p->L, p->diag, p->cut[b], p->cut[b + 1]);
		else
			grad_cols(p->L, p->cut[b], p->cut[b + 1], p->part[b],
			    p->L->cw ? p->L->cw + (size_t)b * p->L->ncls : NULL);
}

struct par_arg {
	struct par_job *p;
	int t;
};

static void *
par_main(void *arg)
{
	struct par_arg *a = arg;

	par_run(a->p, a->t);
	return NULL;
}

/* Runs job p on L->threads threads (the calling one among them). */
static void
par_exec(grf_lik *L, struct par_job *p)
{
	pthread_t th[GRF_LIK_MAXTHREADS];
	struct par_arg a[GRF_LIK_MAXTHREADS];
	size_t n = L->d->n, j = 0;
	int t, nt = L->threads > 1 ? L->threads : 1, started = 0, b;
	double total = 0.5 * (double)n * (double)(n + 1), acc = 0;

	/* blocks of about equal pair counts: column j has n - j pairs */
	p->cut[0] = 0;
	for (b = 1; b < PAR_BLOCKS; b++) {
		double want = total * b / PAR_BLOCKS;
		while (j < n && acc + (double)(n - j) <= want)
			acc += (double)(n - j++);
		p->cut[b] = j;
	}
	p->cut[PAR_BLOCKS] = n;
	p->L = L;
	p->nt = nt;
	for (t = 1; t < nt; t++) {
		a[t].p = p;
		a[t].t = t;
		if (pthread_create(&th[t], NULL, par_main, &a[t]) != 0)
			break;
		started = t;
	}
	/* threads that could not start: their blocks run here */
	for (t = 0; t < nt; t++)
		if (t == 0 || t > started)
			par_run(p, t);
	for (t = 1; t <= started; t++)
		pthread_join(th[t], NULL);
}

static void
fill_dense(grf_lik *L, double diag)
{
	struct par_job p;

	p.what = 0;
	p.diag = diag;
	par_exec(L, &p);
}

int
grf_lik_set_threads(grf_lik *L, int threads)
{
	L->threads = threads < 1 ? 1 : threads > GRF_LIK_MAXTHREADS ?
	    GRF_LIK_MAXTHREADS : threads;
	return L->threads;
}

static int
eval_dense(grf_lik *L, double s2, double *ll, double *grad, unsigned mask,
    rq_err *e)
{
	const grf_data *d = L->d;
	size_t n = d->n, i;
	double scale = L->k.sigma2 + s2, jit = 0, logdet = 0, quad = 0;
	int q = L->q, c, a, np = L->k.np;

	if (L->ncls)
		class_tables(L, 0);
	/* the kernel's values kept for the gradient's pairs: not with the
	 * Fisher derivatives (their L' takes the upper triangle) */
	L->vup = grad && !L->ncls && !(L->dK && L->keep) &&
	    (grf_kernel_grad_from_value_ok(L->k.kind) || L->nnp);
	for (;;) {
		lapack_int info;
		fill_dense(L, s2 + jit);
		info = LAPACKE_dpotrf(LAPACK_COL_MAJOR, 'L', (lapack_int)n, L->K,
		    (lapack_int)n);
		if (info == 0)
			break;
		if (info < 0)
			return rq_err_set(e, RQ_ECOMPUTE, "dpotrf: argument %d",
			    (int)-info);
		jit = jit ? 10 * jit : JITTER0 * scale;
		if (jit > JITTER_MAX * scale)
			return rq_err_set(e, RQ_ECOMPUTE, "the covariance is not "
			    "positive definite even with a jitter of %g (%g of "
			    "the variance)", jit / 10, JITTER_MAX);
	}
	if (jit > L->jitter_max)
		L->jitter_max = jit;
	L->s2_used = s2;
	L->have_inverse = 0;
	L->dk_ok = 0;
	for (i = 0; i < n; i++)
		logdet += 2 * log(L->K[i + n * i]);
	memcpy(L->alpha, d->y, n * sizeof *d->y);
	/* the _work calls skip LAPACKE's O(n^2) NaN scans: the factor
	 * comes from dpotrf, whose input was scanned */
	LAPACKE_dpotrs_work(LAPACK_COL_MAJOR, 'L', (lapack_int)n, 1, L->K,
	    (lapack_int)n, L->alpha, (lapack_int)n);
	memcpy(L->r, d->y, n * sizeof *d->y);
	if (q) {
		double A[GRF_MAX_BETA * GRF_MAX_BETA], b[GRF_MAX_BETA];
		memcpy(L->KiH, L->H, n * (size_t)q * sizeof *L->H);
		LAPACKE_dpotrs_work(LAPACK_COL_MAJOR, 'L', (lapack_int)n, q,
		    L->K, (lapack_int)n, L->KiH, (lapack_int)n);
		for (a = 0; a < q; a++) {
			b[a] = 0;
			for (i = 0; i < n; i++)
				b[a] += L->H[i + n * a] * L->alpha[i];
			for (c = 0; c < q; c++) {
				double s = 0;
				for (i = 0; i < n; i++)
					s += L->H[i + n * a] * L->KiH[i + n * c];
				A[a + q * c] = s;
			}
		}
		if (small_spd_solve(A, b, q) != 0)
			return rq_err_set(e, RQ_ECOMPUTE, "the mean basis is "
			    "degenerate (collinear coordinates?)");
		for (a = 0; a < q; a++) {
			L->beta[a] = b[a];
			for (i = 0; i < n; i++) {
				L->r[i] -= L->H[i + n * a] * b[a];
				L->alpha[i] -= L->KiH[i + n * a] * b[a];
			}
		}
	}
	for (i = 0; i < n; i++)
		quad += L->r[i] * L->alpha[i];
	*ll = -0.5 * quad - 0.5 * logdet - 0.5 * (double)n * LOG_2PI;
	if (!grad)
		return RQ_OK;
	if (L->dK && L->keep) {
		/* kept for the Fisher information: L' in the upper triangle,
		 * which dpotri leaves alone, and L's diagonal */
		size_t j;
		for (j = 0; j < n; j++) {
			L->Ldiag[j] = L->K[j + n * j];
			for (i = j + 1; i < n; i++)
				L->K[j + n * i] = L->K[i + n * j];
		}
	}
	if (LAPACKE_dpotri_work(LAPACK_COL_MAJOR, 'L', (lapack_int)n, L->K,
	    (lapack_int)n) != 0)
		return rq_err_set(e, RQ_ECOMPUTE, "dpotri failed");
	L->have_inverse = 1;
	for (c = 0; c < L->npar; c++)
		grad[c] = 0;
	if (mask & ((1u << np) - 1)) {
		struct par_job p;
		if (L->ncls)
			class_tables(L, 1);
		p.what = 1;
		par_exec(L, &p);
		for (a = 0; a < PAR_BLOCKS; a++)
			for (c = 0; c < np; c++)
				grad[c] += p.part[a][c];
	}
	L->dk_ok = L->dK && L->keep;
	if (L->est_nugget) {
		double s = 0;
		for (i = 0; i < n; i++)
			s += L->alpha[i] * L->alpha[i] - L->K[i + n * i];
		grad[np] = 0.5 * s2 * s;
	}
	return RQ_OK;
}

/* ======================= kronecker ======================= */

/* out = Qx' M Qy (forward) or Qx M Qy' (inverse); M, out nx x ny. */
static void
kron_transform(grf_lik *L, const double *M, double *out, int inverse)
{
	int nx = (int)L->nx, ny = (int)L->ny;

	cblas_dgemm(CblasColMajor, inverse ? CblasNoTrans : CblasTrans,
	    CblasNoTrans, nx, ny, nx, 1.0, L->Qx, nx, M, nx, 0.0, L->tmp, nx);
	cblas_dgemm(CblasColMajor, CblasNoTrans, inverse ? CblasTrans :
	    CblasNoTrans, nx, ny, ny, 1.0, L->tmp, nx, L->Qy, ny, 0.0, out, nx);
}

/* The unit-variance covariance of axis c (Kc, full), its derivative in
 * log ell_c (dKc, full), and the eigendecomposition Kc = Qc diag(lc)
 * Qc'.  Cached: recomputed only when ell_c changed since the last call
 * (the line search, the Hessian and the profiles often move only the
 * other parameters). */
static int
axis_eig(grf_lik *L, int c, rq_err *e)
{
	size_t n = c ? L->ny : L->nx, i, j;
	const double *g = c ? L->gy : L->gx;
	double *Q = c ? L->Qy : L->Qx, *w = c ? L->ly : L->lx;
	double *K = c ? L->Ky : L->Kx, *dK = c ? L->dKy : L->dKx;
	lapack_int info;

	if (L->cache_ok[c] && L->cache_ell[c] == L->k.p[1 + c])
		return RQ_OK;
	L->yt_ok = 0;
	for (j = 0; j < n; j++)
		for (i = j; i < n; i++) {
			double dl, v = grf_kernel_factor(&L->k, c, g[i] - g[j], &dl);
			K[i + n * j] = K[j + n * i] = v;
			dK[i + n * j] = dK[j + n * i] = dl;
		}
	memcpy(Q, K, n * n * sizeof *Q);
	info = LAPACKE_dsyevd(LAPACK_COL_MAJOR, 'V', 'L', (lapack_int)n, Q,
	    (lapack_int)n, w);
	if (info != 0) {
		L->cache_ok[c] = 0;
		return rq_err_set(e, RQ_ECOMPUTE, "dsyevd failed (%d)",
		    (int)info);
	}
	for (i = 0; i < n; i++)
		if (w[i] < 0)
			w[i] = 0; /* rounding: a covariance is PSD */
	L->cache_ok[c] = 1;
	L->cache_ell[c] = L->k.p[1 + c];
	return RQ_OK;
}

/* tr(K^-1 (dKc (x) K_other)) / sigma2-free part: sum_i (Qc' dKc Qc)_ii w_i
 * with w_i = sum over the other axis of l_other / D, computed as
 * <dKc, Qc diag(w) Qc'> with one dsyrk. */
static double
axis_trace(grf_lik *L, int c)
{
	size_t nx = L->nx, ny = L->ny, n = c ? ny : nx, i, j;
	double *Q = c ? L->Qy : L->Qx, *dK = c ? L->dKy : L->dKx;
	double *B = L->Bw, *P = L->Pw, t = 0;

	for (i = 0; i < n; i++) {
		double w = 0;
		if (c == 0)
			for (j = 0; j < ny; j++)
				w += L->ly[j] / L->Dm[i + nx * j];
		else
			for (j = 0; j < nx; j++)
				w += L->lx[j] / L->Dm[j + nx * i];
		w = sqrt(w);
		for (j = 0; j < n; j++)
			B[j + n * i] = Q[j + n * i] * w;
	}
	cblas_dsyrk(CblasColMajor, CblasLower, CblasNoTrans, (int)n, (int)n,
	    1.0, B, (int)n, 0.0, P, (int)n);
	for (j = 0; j < n; j++) {
		t += dK[j + n * j] * P[j + n * j];
		for (i = j + 1; i < n; i++)
			t += 2 * dK[i + n * j] * P[i + n * j];
	}
	return t;
}

static int
eval_kron(grf_lik *L, double s2, double *ll, double *grad, unsigned mask,
    rq_err *e)
{
	size_t nx = L->nx, ny = L->ny, n = nx * ny, i, j;
	double sig = L->k.sigma2, scale = sig + s2, jit = 0, dmin = INFINITY;
	double quad = 0, logdet = 0;
	int q = L->q, a, c, rc;

	if ((rc = axis_eig(L, 0, e)) != RQ_OK || (rc = axis_eig(L, 1, e)))
		return rc;
	for (j = 0; j < ny; j++)
		for (i = 0; i < nx; i++) {
			double v = sig * L->lx[i] * L->ly[j] + s2;
			if (v < dmin)
				dmin = v;
		}
	if (dmin < KRON_DMIN * scale) {
		jit = KRON_DMIN * scale - dmin;
		if (jit > JITTER_MAX * scale)
			return rq_err_set(e, RQ_ECOMPUTE, "the covariance is "
			    "singular (smallest eigenvalue %g)", dmin);
		if (jit > L->jitter_max)
			L->jitter_max = jit;
	}
	L->s2_used = s2 + jit;
	for (j = 0; j < ny; j++)
		for (i = 0; i < nx; i++)
			L->Dm[i + nx * j] = sig * L->lx[i] * L->ly[j] + s2 + jit;
	/* the data and the mean basis as grids, transformed: they depend on
	 * the eigenvectors only, so they are kept while the axes are cached */
	if (!L->yt_ok) {
		for (i = 0; i < n; i++)
			L->M[i] = L->d->y[L->idx[i]];
		kron_transform(L, L->M, L->Yt, 0);
		for (c = 0; c < q; c++) {
			for (i = 0; i < n; i++)
				L->M[i] = L->H[L->idx[i] + L->d->n * (size_t)c];
			kron_transform(L, L->M, L->Ht + n * (size_t)c, 0);
		}
		L->yt_ok = 1;
	}
	memcpy(L->Rt, L->Yt, n * sizeof *L->Rt);
	if (q) {
		double A[GRF_MAX_BETA * GRF_MAX_BETA], b[GRF_MAX_BETA];
		for (a = 0; a < q; a++) {
			const double *ha = L->Ht + n * (size_t)a;
			b[a] = 0;
			for (i = 0; i < n; i++)
				b[a] += ha[i] * L->Rt[i] / L->Dm[i];
			for (c = 0; c < q; c++) {
				const double *hc = L->Ht + n * (size_t)c;
				double s = 0;
				for (i = 0; i < n; i++)
					s += ha[i] * hc[i] / L->Dm[i];
				A[a + q * c] = s;
			}
		}
		if (small_spd_solve(A, b, q) != 0)
			return rq_err_set(e, RQ_ECOMPUTE, "the mean basis is "
			    "degenerate (collinear coordinates?)");
		for (a = 0; a < q; a++) {
			L->beta[a] = b[a];
			for (i = 0; i < n; i++)
				L->Rt[i] -= b[a] * L->Ht[i + n * (size_t)a];
		}
	}
	for (i = 0; i < n; i++) {
		L->At[i] = L->Rt[i] / L->Dm[i];
		quad += L->Rt[i] * L->At[i];
		logdet += log(L->Dm[i]);
	}
	*ll = -0.5 * quad - 0.5 * logdet - 0.5 * (double)n * LOG_2PI;
	if (!grad)
		return RQ_OK;
	{
		double qs = 0, ts = 0;
		for (j = 0; j < ny; j++)
			for (i = 0; i < nx; i++) {
				double ll2 = L->lx[i] * L->ly[j], at = L->At[i + nx * j];
				qs += ll2 * at * at;
				ts += ll2 / L->Dm[i + nx * j];
			}
		grad[0] = 0.5 * sig * (qs - ts);
	}
	/* alpha in data space (as a grid): A = Qx At Qy' */
	if (mask & 6)
		kron_transform(L, L->At, L->Ad, 1);
	if (mask & 2) {
		/* x: alpha' (dKx (x) Ky) alpha = sum (dKx A Ky) o A */
		double qs = 0;
		cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, (int)nx,
		    (int)ny, (int)nx, 1.0, L->dKx, (int)nx, L->Ad, (int)nx, 0.0,
		    L->tmp, (int)nx);
		cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, (int)nx,
		    (int)ny, (int)ny, 1.0, L->tmp, (int)nx, L->Ky, (int)ny, 0.0,
		    L->M, (int)nx);
		for (i = 0; i < n; i++)
			qs += L->M[i] * L->Ad[i];
		grad[1] = 0.5 * sig * (qs - axis_trace(L, 0));
	}
	if (mask & 4) {
		/* y: alpha' (Kx (x) dKy) alpha = sum (Kx A dKy) o A */
		double qs = 0;
		cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, (int)nx,
		    (int)ny, (int)ny, 1.0, L->Ad, (int)nx, L->dKy, (int)ny, 0.0,
		    L->tmp, (int)nx);
		cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, (int)nx,
		    (int)ny, (int)nx, 1.0, L->Kx, (int)nx, L->tmp, (int)nx, 0.0,
		    L->M, (int)nx);
		for (i = 0; i < n; i++)
			qs += L->M[i] * L->Ad[i];
		grad[2] = 0.5 * sig * (qs - axis_trace(L, 1));
	}
	if (L->est_nugget) {
		double qs = 0, ts = 0;
		for (i = 0; i < n; i++) {
			qs += L->At[i] * L->At[i];
			ts += 1 / L->Dm[i];
		}
		grad[3] = 0.5 * s2 * (qs - ts);
	}
	return RQ_OK;
}

int
grf_lik_eval(grf_lik *L, const double *theta, double *ll, double *grad,
    rq_err *e)
{
	return grf_lik_eval_mask(L, theta, ll, grad, ~0u, e);
}

int
grf_lik_eval_mask(grf_lik *L, const double *theta, double *ll, double *grad,
    unsigned mask, rq_err *e)
{
	double s2;
	int c;

	for (c = 0; c < L->npar; c++)
		if (!isfinite(theta[c]))
			return rq_err_set(e, RQ_ECOMPUTE, "non-finite parameter");
	grf_kernel_set(&L->k, theta);
	if (L->nnp) {
		size_t i;
		for (i = 0; i < L->d->n; i++)
			grf_kernel_nn_point(&L->k, L->d->x + i * (size_t)L->d->dim,
			    L->nnp + i);
	}
	s2 = L->est_nugget ? exp(theta[L->k.np]) : L->fixed_nugget;
	if (L->path == GRF_PATH_KRON)
		return eval_kron(L, s2, ll, grad, mask, e);
	return eval_dense(L, s2, ll, grad, mask, e);
}

int
grf_lik_loo(grf_lik *L, const double *theta, double *loo, rq_err *e)
{
	size_t n = L->d->n, i;
	double ll, s = 0;
	int rc;

	if (L->path == GRF_PATH_DENSE) {
		double g[GRF_MAX_KPAR + 1];
		if ((rc = grf_lik_eval(L, theta, &ll, g, e)) != RQ_OK)
			return rc;
		for (i = 0; i < n; i++) {
			double kii = L->K[i + n * i], a = L->alpha[i];
			s += 0.5 * log(kii) - 0.5 * a * a / kii - 0.5 * LOG_2PI;
		}
		*loo = s;
		return RQ_OK;
	}
	if ((rc = grf_lik_eval(L, theta, &ll, NULL, e)) != RQ_OK)
		return rc;
	{
		size_t nx = L->nx, ny = L->ny, j;
		double *alpha = L->Rt; /* reuse: data-space alpha */
		double *Qx2 = L->Bw, *Qy2 = L->Pw, *E = L->M, *diag = L->Ad;
		/* diag(K^-1) = (Qx o Qx) (1/D) (Qy o Qy)', alpha = T^-1(At)
		 * (Bw, Pw hold max(nx, ny)^2 values) */
		kron_transform(L, L->At, alpha, 1);
		for (i = 0; i < nx * nx; i++)
			Qx2[i] = L->Qx[i] * L->Qx[i];
		for (i = 0; i < ny * ny; i++)
			Qy2[i] = L->Qy[i] * L->Qy[i];
		for (i = 0; i < n; i++)
			E[i] = 1 / L->Dm[i];
		cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, (int)nx,
		    (int)ny, (int)nx, 1.0, Qx2, (int)nx, E, (int)nx, 0.0, L->tmp,
		    (int)nx);
		cblas_dgemm(CblasColMajor, CblasNoTrans, CblasTrans, (int)nx,
		    (int)ny, (int)ny, 1.0, L->tmp, (int)nx, Qy2, (int)ny, 0.0,
		    diag, (int)nx);
		for (j = 0; j < n; j++)
			s += 0.5 * log(diag[j]) - 0.5 * alpha[j] * alpha[j] /
			    diag[j] - 0.5 * LOG_2PI;
	}
	*loo = s;
	return RQ_OK;
}

/* Dense Fisher information from the state of the last evaluation with
 * gradient (K's upper triangle holds L' of K = L L', with its diagonal
 * put in place of K^-1's by fisher_dense; dK the derivative matrices):
 * with the symmetric A_a = L^-1 dK_a L^-T, tr(K^-1 dK_a K^-1 dK_b) =
 * tr(A_a A_b) = sum_ij A_a,ij A_b,ij.  A_a comes from LAPACK's dsygst
 * (n^3 flops, half a dgemm's K^-1 dK_a; only upper triangles are
 * touched); the nugget's dK is s2 I. */
static void
fisher_product(grf_lik *L, int a)
{
	size_t n = L->d->n, i, j;
	double *A = L->Mf + (size_t)a * n * n;

	if (a < L->k.np)
		for (j = 0; j < n; j++)
			memcpy(A + n * j, L->dK + (size_t)a * n * n + n * j,
			    (j + 1) * sizeof *A);
	else
		for (j = 0; j < n; j++) {
			for (i = 0; i < j; i++)
				A[i + n * j] = 0;
			A[j + n * j] = L->s2_used;
		}
	LAPACKE_dsygst_work(LAPACK_COL_MAJOR, 1, 'U', (lapack_int)n, A,
	    (lapack_int)n, L->K, (lapack_int)n);
}

static int
fisher_dense(grf_lik *L, double *info)
{
	size_t n = L->d->n, i, j;
	int npar = L->npar, a, b;

	if (!L->dk_ok || !L->have_inverse)
		return -1;
	/* L's diagonal in, K^-1's out (and back after the products) */
	for (i = 0; i < n; i++) {
		double t = L->K[i + n * i];
		L->K[i + n * i] = L->Ldiag[i];
		L->Ldiag[i] = t;
	}
	{
		struct par_job p;
		p.what = 2;
		par_exec(L, &p);
	}
	for (i = 0; i < n; i++) {
		double t = L->K[i + n * i];
		L->K[i + n * i] = L->Ldiag[i];
		L->Ldiag[i] = t;
	}
	for (a = 0; a < npar; a++)
		for (b = a; b < npar; b++) {
			const double *A = L->Mf + (size_t)a * n * n;
			const double *B = L->Mf + (size_t)b * n * n;
			double t = 0, dg = 0;
			for (j = 0; j < n; j++) {
				for (i = 0; i < j; i++)
					t += A[i + n * j] * B[i + n * j];
				dg += A[j + n * j] * B[j + n * j];
			}
			info[a * npar + b] = info[b * npar + a] = t + 0.5 * dg;
		}
	return 0;
}

int
grf_lik_fisher_dense(grf_lik *L, double *info)
{
	if (L->path != GRF_PATH_DENSE)
		return -1;
	return fisher_dense(L, info);
}

int
grf_lik_keep_derivatives(grf_lik *L, rq_err *e)
{
	size_t n = L->d->n;
	int np = L->k.np;

	if (L->path != GRF_PATH_DENSE || L->dK)
		return RQ_OK;
	if (!(L->dK = malloc((size_t)np * n * n * sizeof *L->dK)) ||
	    !(L->Mf = malloc((size_t)L->npar * n * n * sizeof *L->Mf)) ||
	    !(L->Ldiag = malloc(n * sizeof *L->Ldiag))) {
		free(L->dK);
		free(L->Mf);
		L->dK = L->Mf = NULL;
		return rq_err_set(e, RQ_ENOMEM, "out of memory for the Fisher "
		    "information of %zu points", n);
	}
	L->keep = 1;
	return RQ_OK;
}

void
grf_lik_set_keep(grf_lik *L, int on)
{
	L->keep = on && L->dK;
	if (!L->keep)
		L->dk_ok = 0;
}

int
grf_lik_fisher(grf_lik *L, const double *theta, double *info, rq_err *e)
{
	size_t nx = L->nx, ny = L->ny, i, j, ip, jp;
	double ll, sig, s2, D2, g[4];
	int np, npar = L->npar, a, b, rc;
	/* diagonal derivative patterns in the eigenbasis: a0 = sigma2 lx ly,
	 * a3 = s2; and Gx = Qx' dKx Qx, Gy = Qy' dKy Qy */
	double *Gx = L->Bw, *Gy = L->Pw;

	if (L->path != GRF_PATH_KRON)
		return rq_err_set(e, RQ_EARG, "Fisher information: Kronecker path "
		    "only");
	if ((rc = grf_lik_eval_mask(L, theta, &ll, g, 0, e)) != RQ_OK)
		return rc;
	np = L->k.np;
	sig = L->k.sigma2;
	s2 = L->s2_used;
	cblas_dgemm(CblasColMajor, CblasTrans, CblasNoTrans, (int)nx, (int)nx,
	    (int)nx, 1.0, L->Qx, (int)nx, L->dKx, (int)nx, 0.0, L->tmp, (int)nx);
	cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, (int)nx, (int)nx,
	    (int)nx, 1.0, L->tmp, (int)nx, L->Qx, (int)nx, 0.0, Gx, (int)nx);
	for (a = 0; a < npar * npar; a++)
		info[a] = 0;
	for (j = 0; j < ny; j++) {
		for (i = 0; i < nx; i++) {
			double D = L->Dm[i + nx * j], a0 = sig * L->lx[i] * L->ly[j];
			double gx = Gx[i + nx * i];
			D2 = D * D;
			info[0] += a0 * a0 / D2;
			info[0 * npar + 1] += a0 * sig * gx * L->ly[j] / D2;
			if (npar > np) {
				info[0 * npar + np] += a0 * s2 / D2;
				info[np * npar + np] += s2 * s2 / D2;
				info[1 * npar + np] += sig * gx * L->ly[j] * s2 / D2;
			}
		}
	}
	/* y-axis pieces: Gy = Qy' dKy Qy */
	cblas_dgemm(CblasColMajor, CblasTrans, CblasNoTrans, (int)ny, (int)ny,
	    (int)ny, 1.0, L->Qy, (int)ny, L->dKy, (int)ny, 0.0, L->tmp, (int)ny);
	cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, (int)ny, (int)ny,
	    (int)ny, 1.0, L->tmp, (int)ny, L->Qy, (int)ny, 0.0, Gy, (int)ny);
	for (j = 0; j < ny; j++)
		for (i = 0; i < nx; i++) {
			double D = L->Dm[i + nx * j], a0 = sig * L->lx[i] * L->ly[j];
			double gx = Gx[i + nx * i], gy = Gy[j + ny * j];
			D2 = D * D;
			info[0 * npar + 2] += a0 * sig * L->lx[i] * gy / D2;
			info[1 * npar + 2] += sig * gx * L->ly[j] * sig * L->lx[i] * gy /
			    D2;
			if (npar > np)
				info[2 * npar + np] += sig * L->lx[i] * gy * s2 / D2;
		}
	/* (x, x): sum_j ly_j^2 sum_{i,i'} Gx_ii'^2 E_ij E_i'j, and (y, y):
	 * sum_i lx_i^2 sum_{j,j'} Gy_jj'^2 E_ij E_ij', E = 1/D, as one gemm
	 * each: M = (Gx o Gx) E and M = E (Gy o Gy) */
	{
		double *E = L->Ad, *M = L->M, *Gx2 = L->dKx2, *Gy2 = L->tmp;
		for (i = 0; i < nx * ny; i++)
			E[i] = 1 / L->Dm[i];
		for (i = 0; i < nx * nx; i++)
			Gx2[i] = Gx[i] * Gx[i];
		cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, (int)nx,
		    (int)ny, (int)nx, 1.0, Gx2, (int)nx, E, (int)nx, 0.0, M,
		    (int)nx);
		for (j = 0; j < ny; j++) {
			double t = 0;
			for (i = 0; i < nx; i++)
				t += E[i + nx * j] * M[i + nx * j];
			info[1 * npar + 1] += sig * sig * L->ly[j] * L->ly[j] * t;
		}
		for (i = 0; i < ny * ny; i++)
			Gy2[i] = Gy[i] * Gy[i];
		cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, (int)nx,
		    (int)ny, (int)ny, 1.0, E, (int)nx, Gy2, (int)ny, 0.0, M,
		    (int)nx);
		for (i = 0; i < nx; i++) {
			double t = 0;
			for (j = 0; j < ny; j++)
				t += E[i + nx * j] * M[i + nx * j];
			info[2 * npar + 2] += sig * sig * L->lx[i] * L->lx[i] * t;
		}
	}
	(void)ip;
	(void)jp;
	for (a = 0; a < npar; a++)
		for (b = 0; b < a; b++)
			info[a * npar + b] = info[b * npar + a];
	for (a = 0; a < npar * npar; a++)
		info[a] *= 0.5;
	return RQ_OK;
}

int
grf_lik_fisher_scale(const grf_lik *L, double *info)
{
	size_t i, n = L->nx * L->ny;
	double sig = L->k.sigma2, s2 = L->s2_used, a00 = 0, a0n = 0, ann = 0;
	int k = 0;

	if (L->path != GRF_PATH_KRON)
		return -1;
	for (i = 0; i < n; i++) {
		size_t ix = i % L->nx, iy = i / L->nx;
		double e = 1 / L->Dm[i], a0 = sig * L->lx[ix] * L->ly[iy] * e;
		a00 += a0 * a0;
		a0n += a0 * s2 * e;
		ann += s2 * s2 * e * e;
	}
	info[k++] = 0.5 * a00;
	if (L->est_nugget) {
		info[k++] = 0.5 * a0n;
		info[k++] = 0.5 * a0n;
		info[k++] = 0.5 * ann;
	}
	return 0;
}

int
grf_data_grid(const grf_data *d, size_t *nx, size_t *ny)
{
	grf_lik L;
	int g;

	memset(&L, 0, sizeof L);
	L.d = d;
	g = detect_grid(&L);
	*nx = L.nx;
	*ny = L.ny;
	free(L.idx);
	free(L.gx);
	free(L.gy);
	return g;
}
