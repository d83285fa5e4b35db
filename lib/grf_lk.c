/* grf_lk.c — the prior draw at data off the lattice as the lattice's
 * kriging plus its exact residual (grf_lk.h). */
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cblas.h>
#include <fftw3.h>
#include <lapacke.h>

#include "grf_lk.h"
#include "grf_sample.h"
#include "rng.h"

#define LK_REG 1e-14          /* Tikhonov delta / the largest eigenvalue */
#define LK_RTOL 1e-11         /* residual covariance beyond S_R columns */
#define LK_QUANT 68719476736.0 /* 2^36: classes' positions, per cell */
#define LK_BLOCK 16           /* classes per block of the weights */
#define LK_2PI 6.28318530717958647692
#define LK_MAXT 64            /* threads of the set-up at most */

struct grf_lk {
	size_t n, ny, nc, P;
	size_t reach;         /* k <= GRF_LK_IMAGE_TOL sigma2 beyond it */
	double sigma;
	size_t *cls;          /* n: the datum's class */
	long *col;            /* n: floor(tx), the datum's column */
	double *cu, *cy;      /* nc: class position in its cell, its y */
	double *w;            /* per class P x ny: columns -P/2 + 1 .. P/2 */
	double *F;            /* n x n: sigma Q sqrt(L) of R (col-major) */
	size_t SR;
	double bound, cross, mem;
};

static double
kv(const grf_kernel *k, double dx, double dy)
{
	double x[2] = { dx, dy }, x0[2] = { 0, 0 };

	return grf_kernel_eval(k, x, x0, NULL) / k->sigma2;
}

size_t
grf_lk_window(const grf_lk *lk)
{
	return lk->P / 2;
}

double
grf_lk_bound(const grf_lk *lk)
{
	return lk->bound;
}

double
grf_lk_cross(const grf_lk *lk)
{
	return lk->cross;
}

double
grf_lk_mem(const grf_lk *lk)
{
	return lk->mem;
}

void
grf_lk_describe(const grf_lk *lk, char *buf, size_t len)
{
	snprintf(buf, len, "%zu position classes, weights over %zu x %zu "
	    "nodes, residuals within %zu columns", lk->nc, lk->P, lk->ny,
	    lk->SR);
}

void
grf_lk_free(grf_lk *lk)
{
	if (!lk)
		return;
	free(lk->cls);
	free(lk->col);
	free(lk->cu);
	free(lk->cy);
	free(lk->w);
	free(lk->F);
	free(lk);
}

/* ---------------------------------------------------------------- */

typedef struct lkey {
	double u, y;
	size_t i;
} lkey;

static int
lkey_cmp(const void *a, const void *b)
{
	const lkey *p = a, *q = b;

	if (p->u != q->u)
		return p->u < q->u ? -1 : 1;
	if (p->y != q->y)
		return p->y < q->y ? -1 : 1;
	return p->i < q->i ? -1 : p->i > q->i;
}

/* Classes of the data: the position in the cell and the y, quantised. */
static int
lk_classes(grf_lk *lk, const double *tx, const double *ty)
{
	size_t n = lk->n, i, c;
	lkey *key = malloc((n ? n : 1) * sizeof *key);

	if (!key)
		return -1;
	for (i = 0; i < n; i++) {
		double fl = floor(tx[i]);
		double u = nearbyint((tx[i] - fl) * LK_QUANT) / LK_QUANT;
		if (u >= 1) {
			u -= 1;
			fl += 1;
		}
		lk->col[i] = (long)fl;
		key[i].u = u;
		key[i].y = nearbyint(ty[i] * LK_QUANT) / LK_QUANT;
		key[i].i = i;
	}
	qsort(key, n, sizeof *key, lkey_cmp);
	for (i = 0, c = 0; i < n; i++) {
		if (i == 0 || key[i].u != key[i - 1].u || key[i].y !=
		    key[i - 1].y) {
			lk->cu[c] = key[i].u;
			lk->cy[c] = key[i].y;
			c++;
		}
		lk->cls[key[i].i] = c - 1;
	}
	lk->nc = c;
	free(key);
	return 0;
}

/* The row blocks T_p: eigenvectors Q (P/2 + 1 blocks of ny x ny) and
 * eigenvalues L (negative round-off clipped to 0); *lmax the largest;
 * tau0[p] the kernel's transform along a row (y lag 0). */
static int
lk_blocks(const grf_kernel *k, double hx, double hy, size_t ny, size_t P,
    double *Q, double *L, double *lmax, double *tau0)
{
	size_t h = P / 2 + 1, p, q, a, b;
	double *line = fftw_malloc(P * sizeof *line);
	fftw_complex *sp = fftw_malloc(h * sizeof *sp);
	double *tau = malloc(h * ny * sizeof *tau);
	fftw_plan pl = NULL;
	int rc = -1;

	if (!line || !sp || !tau)
		goto out;
	pl = fftw_plan_dft_r2c_1d((int)P, line, sp, FFTW_ESTIMATE);
	if (!pl)
		goto out;
	for (q = 0; q < ny; q++) {
		for (p = 0; p < P; p++) {
			double im = p <= P / 2 ? (double)p : (double)p -
			    (double)P;
			line[p] = kv(k, im * hx, (double)q * hy);
		}
		fftw_execute(pl);
		for (p = 0; p < h; p++)
			tau[p * ny + q] = ((const double *)sp)[2 * p];
	}
	*lmax = 0;
	for (p = 0; p < h; p++) {
		double *T = Q + p * ny * ny, *l = L + p * ny;
		tau0[p] = tau[p * ny];
		for (a = 0; a < ny; a++)
			for (b = 0; b < ny; b++)
				T[a + b * ny] = tau[p * ny + (a > b ? a - b :
				    b - a)];
		if (LAPACKE_dsyevd(LAPACK_COL_MAJOR, 'V', 'U', (lapack_int)ny,
		    T, (lapack_int)ny, l) != 0)
			goto out;
		if (l[ny - 1] > *lmax)
			*lmax = l[ny - 1];
		for (a = 0; a < ny; a++)
			if (l[a] < 0)
				l[a] = 0;
	}
	rc = 0;
out:
	if (pl)
		fftw_destroy_plan(pl);
	fftw_free(line);
	fftw_free(sp);
	free(tau);
	return rc;
}

/* The weights of every class over the whole torus (columns -P/2 + 1 ..
 * P/2 from the datum's), per block of classes: each row's covariance
 * with the datum, its transform, per frequency g = (L + delta)^-1 Q^T c
 * and w = Q g by the eigenpairs, and back; V = L^1/2 g (P/2 + 1 x ny
 * complex per class) for the residual covariance.  A class's residual
 * with itself at shift s, R_aa(s) = k(s hx, 0) - w^T K w(. - s), comes
 * with it (one inverse transform): sr the shift beyond which it stays
 * within LK_RTOL up to P/2, the largest over the classes.  Job tid of T
 * takes the blocks tid, tid + T, ...: each class's numbers are the same
 * whatever T. */
struct lkjob {
	grf_lk *lk;
	const grf_kernel *k;
	double hx, hy, delta;
	const double *Q, *L, *tau0;
	double *V;
	fftw_plan fw, bw;
	int tid, T, rc;
	double wmax, l1max;
	size_t sr;
};

static void *
lk_weights_job(void *arg)
{
	struct lkjob *jb = arg;
	grf_lk *lk = jb->lk;
	const grf_kernel *k = jb->k;
	double hx = jb->hx, hy = jb->hy, delta = jb->delta;
	size_t ny = lk->ny, P = lk->P, h = P / 2 + 1, nb, c0, c, j, p, i, m;
	fftw_complex *S = fftw_malloc(LK_BLOCK * ny * h * sizeof *S);
	fftw_complex *hs = fftw_malloc(h * sizeof *hs);
	double *wt = fftw_malloc(P * sizeof *wt);
	double *B = malloc(ny * 2 * LK_BLOCK * sizeof *B);
	double *G = malloc(ny * 2 * LK_BLOCK * sizeof *G);

	jb->rc = -1;
	if (!S || !hs || !wt || !B || !G)
		goto out;
	for (c0 = (size_t)jb->tid * LK_BLOCK; c0 < lk->nc; c0 += (size_t)jb->T *
	    LK_BLOCK) {
		nb = lk->nc - c0 < LK_BLOCK ? lk->nc - c0 : LK_BLOCK;
		for (c = 0; c < nb; c++)
			for (j = 0; j < ny; j++) {
				double u = lk->cu[c0 + c], yq = lk->cy[c0 + c];
				double dy = (yq - (double)j) * hy;
				/* beyond the reach (the kernel decreases in each
				 * |lag|) the entries are below GRF_LK_IMAGE_TOL:
				 * 0 */
				int row = fabs(kv(k, 0, dy)) > GRF_LK_IMAGE_TOL;
				for (i = 0; i < P; i++) {
					double im = i <= P / 2 ? (double)i :
					    (double)i - (double)P;
					wt[i] = row && fabs(u - im) <= (double)(lk->reach
					    + 1) ?
					    kv(k, (u - im) * hx, dy) : 0;
				}
				fftw_execute_dft_r2c(jb->fw, wt, S + (c * ny + j) *
				    h);
			}
		for (p = 0; p < h; p++) {
			const double *Qp = jb->Q + p * ny * ny;
			const double *Lp = jb->L + p * ny;
			for (c = 0; c < nb; c++)
				for (j = 0; j < ny; j++) {
					const double *sv = (const double *)(S +
					    (c * ny + j) * h + p);
					B[j + c * ny] = sv[0];
					B[j + (nb + c) * ny] = sv[1];
				}
			cblas_dgemm(CblasColMajor, CblasTrans, CblasNoTrans,
			    (int)ny, (int)(2 * nb), (int)ny, 1.0, Qp, (int)ny, B,
			    (int)ny, 0.0, G, (int)ny);
			for (c = 0; c < 2 * nb; c++)
				for (m = 0; m < ny; m++)
					G[m + c * ny] /= Lp[m] + delta;
			for (c = 0; c < nb; c++) {
				double *v = jb->V + ((c0 + c) * h + p) * 2 * ny;
				for (m = 0; m < ny; m++) {
					double r = sqrt(Lp[m]);
					v[2 * m] = r * G[m + c * ny];
					v[2 * m + 1] = r * G[m + (nb + c) * ny];
				}
			}
			cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans,
			    (int)ny, (int)(2 * nb), (int)ny, 1.0, Qp, (int)ny, G,
			    (int)ny, 0.0, B, (int)ny);
			for (c = 0; c < nb; c++)
				for (j = 0; j < ny; j++) {
					double *sv = (double *)(S + (c * ny + j) *
					    h + p);
					sv[0] = B[j + c * ny];
					sv[1] = B[j + (nb + c) * ny];
				}
		}
		for (c = 0; c < nb; c++) {
			size_t a = c0 + c, s0;
			double l1 = 0, *wa = lk->w + a * P * ny;
			const double *v = jb->V + a * h * 2 * ny;
			for (j = 0; j < ny; j++) {
				fftw_execute_dft_c2r(jb->bw, S + (c * ny + j) * h,
				    wt);
				/* column i - P/2 + 1 of the datum's */
				for (i = 0; i < P; i++) {
					double x = wt[(i + P / 2 + 1) % P] /
					    (double)P;
					wa[i * ny + j] = x;
					l1 += fabs(x);
					if (fabs(x) > jb->wmax)
						jb->wmax = fabs(x);
				}
			}
			if (l1 > jb->l1max)
				jb->l1max = l1;
			/* R_aa(s): the inverse transform of tau0 - |V|^2 */
			for (p = 0; p < h; p++) {
				double q2 = 0;
				for (m = 0; m < 2 * ny; m++)
					q2 += v[p * 2 * ny + m] * v[p * 2 * ny + m];
				((double *)hs)[2 * p] = jb->tau0[p] - q2;
				((double *)hs)[2 * p + 1] = 0;
			}
			fftw_execute_dft_c2r(jb->bw, hs, wt);
			for (s0 = P / 2; s0 > 0 && fabs(wt[s0]) / (double)P <=
			    LK_RTOL; s0--)
				;
			if (s0 + 1 > jb->sr)
				jb->sr = s0 + 1;
		}
	}
	jb->rc = 0;
out:
	fftw_free(S);
	fftw_free(hs);
	fftw_free(wt);
	free(B);
	free(G);
	return NULL;
}

/* Runs fn on T jobs of `size` bytes each: the first on this thread, the
 * others on their own (or here, when a thread cannot start). */
static void
lk_run(void *(*fn)(void *), void *jobs, size_t size, int T)
{
	pthread_t tid[LK_MAXT];
	int started[LK_MAXT] = { 0 }, t;

	for (t = 1; t < T; t++)
		started[t] = pthread_create(&tid[t], NULL, fn, (char *)jobs +
		    (size_t)t * size) == 0;
	fn(jobs);
	for (t = 1; t < T; t++) {
		if (started[t])
			pthread_join(tid[t], NULL);
		else
			fn((char *)jobs + (size_t)t * size);
	}
}

static int
lk_weights(grf_lk *lk, const grf_kernel *k, double hx, double hy,
    const double *Q, const double *L, const double *tau0, double delta,
    double *V, int T, double *wmax, double *l1max, size_t *sr)
{
	size_t P = lk->P, h = P / 2 + 1;
	double *wt = fftw_malloc(P * sizeof *wt);
	fftw_complex *S = fftw_malloc(h * sizeof *S);
	struct lkjob jb[LK_MAXT];
	int t, rc = -1;

	*wmax = *l1max = 0;
	*sr = 0;
	memset(jb, 0, sizeof jb);
	if (!wt || !S)
		goto out;
	/* the plans, made here (the planner is not thread-safe), serve
	 * every job's arrays (fftw_malloc aligns them alike) */
	jb[0].fw = fftw_plan_dft_r2c_1d((int)P, wt, S, FFTW_ESTIMATE);
	jb[0].bw = fftw_plan_dft_c2r_1d((int)P, S, wt, FFTW_ESTIMATE);
	if (!jb[0].fw || !jb[0].bw)
		goto out;
	for (t = 0; t < T; t++) {
		jb[t].lk = lk;
		jb[t].k = k;
		jb[t].hx = hx;
		jb[t].hy = hy;
		jb[t].delta = delta;
		jb[t].Q = Q;
		jb[t].L = L;
		jb[t].tau0 = tau0;
		jb[t].V = V;
		jb[t].fw = jb[0].fw;
		jb[t].bw = jb[0].bw;
		jb[t].tid = t;
		jb[t].T = T;
	}
	lk_run(lk_weights_job, jb, sizeof jb[0], T);
	rc = 0;
	for (t = 0; t < T; t++) {
		if (jb[t].rc)
			rc = -1;
		if (jb[t].wmax > *wmax)
			*wmax = jb[t].wmax;
		if (jb[t].l1max > *l1max)
			*l1max = jb[t].l1max;
		if (jb[t].sr > *sr)
			*sr = jb[t].sr;
	}
out:
	if (jb[0].fw)
		fftw_destroy_plan(jb[0].fw);
	if (jb[0].bw)
		fftw_destroy_plan(jb[0].bw);
	fftw_free(wt);
	fftw_free(S);
	return rc;
}

typedef struct lcol {
	long c;
	size_t i;
} lcol;

static int
lcol_cmp(const void *a, const void *b)
{
	const lcol *p = a, *q = b;

	if (p->c != q->c)
		return p->c < q->c ? -1 : 1;
	return p->i < q->i ? -1 : p->i > q->i;
}

/* R between the data within S_R columns of each other, on the torus:
 * R_de = k(x_d - x_e) - (1/P) sum_p c_p Re(e^(-2 pi i p s / P) V_a^H
 * V_b) (c_p = 1 at p = 0 and P/2, else 2; s the columns from d to e;
 * R = K_DD - W^T K W by Parseval), its eigenpairs, F = sigma Q L^1/2.
 * Job tid of T takes the data tid, tid + T, ... in column order (each
 * pair once, from its first datum). */
struct lkrjob {
	const grf_lk *lk;
	const grf_kernel *k;
	double hx, hy;
	const double *V, *tw;
	const lcol *ord;
	double *R;
	int tid, T;
};

static void *
lk_resid_job(void *arg)
{
	const struct lkrjob *jb = arg;
	const grf_lk *lk = jb->lk;
	size_t n = lk->n, ny = lk->ny, P = lk->P, h = P / 2 + 1, i, j, p;
	const lcol *ord = jb->ord;

	for (i = (size_t)jb->tid; i < n; i += (size_t)jb->T) {
		size_t d = ord[i].i, q, a = lk->cls[d];
		for (q = i; q < n && ord[q].c - ord[i].c <= (long)lk->SR; q++) {
			size_t e2 = ord[q].i, b = lk->cls[e2];
			size_t s = (size_t)(ord[q].c - ord[i].c);
			const double *va = jb->V + a * h * 2 * ny;
			const double *vb = jb->V + b * h * 2 * ny;
			double acc = 0, r;
			for (p = 0; p < h; p++) {
				const double *x = va + p * 2 * ny;
				const double *y = vb + p * 2 * ny;
				const double *t = jb->tw + 2 * (p * s % P);
				double re = 0, im = 0;
				for (j = 0; j < ny; j++) {
					re += x[2 * j] * y[2 * j] + x[2 * j + 1] *
					    y[2 * j + 1];
					im += x[2 * j] * y[2 * j + 1] - x[2 * j +
					    1] * y[2 * j];
				}
				acc += (p == 0 || 2 * p == P ? 1.0 : 2.0) *
				    (t[0] * re - t[1] * im);
			}
			r = kv(jb->k, (lk->cu[a] - lk->cu[b] - (double)s) *
			    jb->hx, (lk->cy[a] - lk->cy[b]) * jb->hy) - acc /
			    (double)P;
			jb->R[d + e2 * n] = r;
			jb->R[e2 + d * n] = r;
		}
	}
	return NULL;
}

static int
lk_residual(grf_lk *lk, const grf_kernel *k, double hx, double hy,
    const double *V, int T, double *neg)
{
	size_t n = lk->n, P = lk->P, i, j, p;
	double *R = calloc(n * n, sizeof *R), *lam = malloc(n * sizeof *lam);
	double *tw = malloc(2 * P * sizeof *tw);
	lcol *ord = malloc(n * sizeof *ord);
	struct lkrjob jb[LK_MAXT];
	int t, rc = -1;

	if (!R || !lam || !tw || !ord)
		goto out;
	for (p = 0; p < P; p++) {
		tw[2 * p] = cos(LK_2PI * (double)p / (double)P);
		tw[2 * p + 1] = -sin(LK_2PI * (double)p / (double)P);
	}
	for (i = 0; i < n; i++) {
		ord[i].c = lk->col[i];
		ord[i].i = i;
	}
	qsort(ord, n, sizeof *ord, lcol_cmp);
	for (t = 0; t < T; t++) {
		jb[t].lk = lk;
		jb[t].k = k;
		jb[t].hx = hx;
		jb[t].hy = hy;
		jb[t].V = V;
		jb[t].tw = tw;
		jb[t].ord = ord;
		jb[t].R = R;
		jb[t].tid = t;
		jb[t].T = T;
	}
	lk_run(lk_resid_job, jb, sizeof jb[0], T);
	if (n && LAPACKE_dsyevd(LAPACK_COL_MAJOR, 'V', 'U', (lapack_int)n, R,
	    (lapack_int)n, lam) != 0)
		goto out;
	*neg = 0;
	for (i = 0; i < n; i++) {
		double sc = lam[i] > 0 ? sqrt(lam[i]) * lk->sigma : 0;
		if (-lam[i] > *neg)
			*neg = -lam[i];
		for (j = 0; j < n; j++)
			R[j + i * n] *= sc;
	}
	lk->F = R;
	R = NULL;
	rc = 0;
out:
	free(R);
	free(lam);
	free(tw);
	free(ord);
	return rc;
}

int
grf_lk_new(grf_lk **out, const grf_kernel *k, double hx, double hy,
    size_t ny, size_t reach, size_t P, size_t n, const double *tx,
    const double *ty, int threads, double max_mem, rq_err *e)
{
	grf_lk *lk;
	size_t h = P / 2 + 1, n1 = n ? n : 1;
	double *Q = NULL, *L = NULL, *V = NULL, *tau0 = NULL;
	double lmax, delta, wmax, l1, neg = 0, quant, need;
	int rc, T;

	*out = NULL;
	if (!(lk = calloc(1, sizeof *lk)))
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	lk->n = n;
	lk->ny = ny;
	lk->P = P;
	lk->reach = reach;
	lk->sigma = sqrt(k->sigma2);
	lk->cls = malloc(n1 * sizeof *lk->cls);
	lk->col = malloc(n1 * sizeof *lk->col);
	lk->cu = malloc(n1 * sizeof *lk->cu);
	lk->cy = malloc(n1 * sizeof *lk->cy);
	if (!lk->cls || !lk->col || !lk->cu || !lk->cy || lk_classes(lk, tx,
	    ty))
		goto oom;
	/* set-up: the blocks' eigenpairs, V and w per class, a block of
	 * classes' spectra, R and its eigenvectors; kept: w, F */
	need = (double)h * (double)ny * ((double)ny + 1) * 8 + (double)lk->nc *
	    (double)ny * (16 * (double)h + 8 * (double)P) + (double)h *
	    (double)ny * LK_BLOCK * 16 + 16 * (double)n * (double)n;
	lk->mem = (double)lk->nc * (double)P * (double)ny * 8 + 8 * (double)n *
	    (double)n;
	if (max_mem > 0 && need > max_mem) {
		rq_err_set(e, RQ_ENOMEM, "the lattice's kriging of the data "
		    "(%zu classes, %zu rows, torus %zu) needs about %.3g MiB, "
		    "more than --max-mem", lk->nc, ny, P, need / 1048576);
		grf_lk_free(lk);
		return 2;
	}
	Q = malloc(h * ny * ny * sizeof *Q);
	L = malloc(h * ny * sizeof *L);
	tau0 = malloc(h * sizeof *tau0);
	V = malloc(lk->nc * h * 2 * ny * sizeof *V);
	lk->w = malloc(lk->nc * P * ny * sizeof *lk->w);
	if (!Q || !L || !tau0 || !V || !lk->w)
		goto oom;
	if (lk_blocks(k, hx, hy, ny, P, Q, L, &lmax, tau0))
		goto oom;
	delta = LK_REG * lmax;
	T = threads < 1 ? 1 : threads > LK_MAXT ? LK_MAXT : threads;
	rc = lk_weights(lk, k, hx, hy, Q, L, tau0, delta, V, T, &wmax, &l1,
	    &lk->SR);
	free(Q);
	free(L);
	free(tau0);
	Q = L = tau0 = NULL;
	if (rc < 0)
		goto oom;
	if (lk->SR > P / 4) {    /* the residual does not decay soon enough */
		free(V);
		grf_lk_free(lk);
		return 1;
	}
	rc = lk_residual(lk, k, hx, hy, V, T, &neg);
	free(V);
	V = NULL;
	if (rc)
		goto oom;
	/* a datum moved by at most 2^-37 of a cell per axis: the Matern
	 * family's slope is at most sqrt(2 nu + 1)/ell in each unit axis */
	quant = 2 * ldexp(1, -37) * (hx * k->inv_ell[0] + hy *
	    k->inv_ell[1]) * sqrt(2 * (k->nu > 0 ? k->nu : 2.5) + 1);
	/* the cross covariance with the lattice: K w - c = -delta w, plus
	 * the torus's images (its kernel is the kernel's but for the
	 * images beyond P/2, each side, and the datum's covariances beyond
	 * the reach taken as 0: on the weights' sum and on the datum); the
	 * data's own covariance: R's dropped entries and its clipped
	 * eigenvalues */
	lk->cross = delta * wmax + 4 * GRF_LK_IMAGE_TOL * (1 + l1) + quant;
	lk->bound = lk->cross + LK_RTOL + neg;
	*out = lk;
	return RQ_OK;
oom:
	free(Q);
	free(L);
	free(tau0);
	free(V);
	grf_lk_free(lk);
	return rq_err_set(e, RQ_ENOMEM, "out of memory planning the draw at "
	    "the data off the lattice");
}

void
grf_lk_draw(const grf_lk *lk, const double *A, size_t sx, size_t sy,
    size_t c0, uint64_t seed, uint64_t index, double *zd, double *z)
{
	size_t d, i, j, ny = lk->ny, n = lk->n, P = lk->P;

	for (d = 0; d < n; d++) {
		const double *w = lk->w + lk->cls[d] * P * ny;
		const double *base = A + (size_t)((long)c0 + lk->col[d] -
		    (long)(P / 2 - 1)) * sx;
		double acc = 0;
		/* row by row: along a row the lattice draw of the circles per
		 * x frequency is contiguous (sx = 1) */
		for (j = 0; j < ny; j++)
			for (i = 0; i < P; i++)
				acc += w[i * ny + j] * base[i * sx + j * sy];
		zd[d] = acc;
	}
	if (n == 0)
		return;
	rng_normal_fill(seed, index, GRF_NOISE_LK, n, z);
	cblas_dgemv(CblasColMajor, CblasNoTrans, (int)n, (int)n, 1.0, lk->F,
	    (int)n, z, 1, 1.0, zd, 1);
}

void
grf_lk_spread(const grf_lk *lk, const double *b, double *A, size_t sx,
    size_t sy, size_t c0)
{
	size_t d, i, j, ny = lk->ny, P = lk->P;

	for (d = 0; d < lk->n; d++) {
		const double *w = lk->w + lk->cls[d] * P * ny;
		double *base = A + (size_t)((long)c0 + lk->col[d] - (long)(P /
		    2 - 1)) * sx, bd = b[d];
		if (bd == 0)
			continue;
		for (j = 0; j < ny; j++)
			for (i = 0; i < P; i++)
				base[i * sx + j * sy] += bd * w[i * ny + j];
	}
}
