/*
 * grf_sample.c — posterior draws, mean and standard deviation of a GRF
 * on a grid: the dense and circulant-embedding (fft) methods (see
 * grf_sample.h for the model, the node order and the noise layout).
 *
 * Invariants: a realization is a pure function of (seed, index) and the
 * plan (its noise is drawn by counter, never sequentially), and its
 * floating-point operations do not depend on the thread that computes
 * it (BLAS is serial, FFTW plans are FFTW_ESTIMATE and shared), so any
 * split of the work gives the same bytes.  Set-up work (K_DD's factor,
 * the dense posterior factor, the embedding's spectrum, the FFTW plans)
 * is done once in grf_sampler_new.
 */
#define _DEFAULT_SOURCE   /* madvise, MADV_HUGEPAGE */
#include "grf_sample.h"

#include <cblas.h>
#include <fftw3.h>
#include <lapacke.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

#include "grf_lk.h"
#include "grf_stream.h"
#include "rng.h"

/* Diagonal jitter for a covariance that is numerically singular (a grid
 * node on a noiseless datum, a smooth kernel at close nodes): JITTER0
 * times sigma2 first, ten times more at each failure, up to JITTER_MAX
 * times sigma2 (a standard deviation error of 1e-3 sigma at worst,
 * recorded in the metadata). */
#define JITTER0 1e-12
#define JITTER_MAX 1e-6
/* A datum is on the lattice when it is within this fraction of a cell
 * (of the refined lattice, when refined) of a node (coordinates written
 * by csvio are exact; the slack covers x0 + i dx arithmetic). */
#define LATTICE_SNAP 1e-6
/* Eigenvalues of the embedding above -EMBED_ROUNDOFF times the largest
 * are FFT round-off of a spectrum that is zero in exact arithmetic (the
 * spectrum of a smooth kernel falls to 1e-16 of its peak): set to 0 as
 * non-negative. */
#define EMBED_ROUNDOFF 1e-10
/* The padding grows by this factor per attempt, at most EMBED_MAX_STEPS
 * times (Dietrich & Newsam: the needed padding is a few length-scales). */
#define EMBED_GROW 1.5
#define EMBED_MAX_STEPS 12
/* Beyond the lag at which the kernel has fallen below EMBED_TAIL_TOL
 * times sigma2 (below double round-off of the covariance), it is taken
 * as 0: an axis of n nodes whose kernel reach is L < n - 2 nodes is
 * embedded in a circle of m >= n + L nodes instead of 2 (n - 1).  The
 * circulant c(d) = k(min(d, m - d)) then differs from the covariance
 * only at lags >= m - n + 1 > L, where both are below the tolerance
 * (the minimal embedding of Dietrich & Newsam 1997 rests on exactly
 * this: c must agree with k at lags 0 .. n - 1); on a road much longer
 * than the correlation length this halves the noise and the
 * transforms.  The stationary families here are positive and
 * decreasing in each |u_d|, so the first lag below the tolerance along
 * an axis (the other at lag 0) bounds all further ones. */
#define EMBED_TAIL_TOL 1e-16
/* An axis is grown when the kernel at its wrap-around lag is at least
 * this share of the other axis's (growing an axis along which the
 * kernel has died out changes nothing). */
#define EMBED_TAIL_SHARE 0.1
/* Separable kernels with at most this many lateral nodes are embedded
 * along x only and their cross-track factor applied by a dense square
 * root (cny^2 per slice): half the noise and transform size of the 2-D
 * embedding, whose y padding doubles both; beyond it the dense product
 * costs more than the y transforms. */
#define FFT_SEP_MAX_NY 512
/* Rows of noise per block when scattered into the column layout. */
#define NOISE_BLOCK 16
#define MIB (1024.0 * 1024.0)
/* Workspace arrays from this size on are given huge pages. */
#define HUGE_MIN_BYTES (8u << 20)

static const char *const method_names[GRF_NMETHODS] = { "auto", "dense",
	"fft", "stream" };

const char *
grf_method_name(grf_method m)
{
	return (unsigned)m < GRF_NMETHODS ? method_names[m] : "?";
}

int
grf_method_parse(const char *name)
{
	int i;

	for (i = 0; i < GRF_NMETHODS; i++)
		if (strcmp(name, method_names[i]) == 0)
			return i;
	return -1;
}

struct grf_sampler {
	const grf_model *m;
	grf_kernel k;
	grf_grid g;
	grf_sample_opts o;
	int dim;              /* 1: a profile (field of x alone) */
	size_t nf;            /* field nodes: nx ny, or nx for a profile */
	grf_method method;
	char reason[512];
	double mem;
	/* conditioning data (none when prior or the model has none) */
	size_t n;
	const double *xd;     /* the model's, n x dim row-major */
	double *Ld;           /* n x n lower Cholesky of K_DD + nugget I */
	double *alpha;        /* (K_DD + nugget I)^-1 (y - m_D) */
	double jitter_d;
	/* dense */
	double *mu;           /* posterior mean at the field nodes */
	double *var;          /* posterior variance at the field nodes */
	double *Lp;           /* nf x nf lower Cholesky of the posterior */
	double jitter_p;
	/* fft */
	size_t cnx, cny;      /* computational lattice (grid and data) */
	size_t ox, oy;        /* the grid's first node in it */
	size_t rx, ry;        /* its refinement: grid node (ix, iy) is
	                       * lattice node (ox + ix rx, oy + iy ry) */
	double ldx, ldy;      /* its spacing: dx / rx, dy / ry */
	char rstr[48];        /* "rx x ry", or "rx" on a profile */
	size_t mx, my, mh;    /* padded grid; mh = my/2 + 1 */
	size_t hx;            /* mx/2 + 1 */
	double *sq;           /* sqrt(lambda)/M on hx x mh (even symmetry) */
	size_t *dnode;        /* padded node of each datum */
	double clipped;       /* clipped eigenvalue mass (approx) */
	double lam_min;       /* most negative eigenvalue / largest */
	int steps;            /* padding growths */
	int mem_bound;        /* the growth stopped at max_mem */
	int sep;              /* separable: embedded along x only */
	size_t crows, ccols;  /* the half spectrum's layout */
	double Mnorm;         /* the transforms' scale */
	double *Sy;           /* sep: cny x cny square root of unit Ky */
	size_t ldr;           /* sep: column stride of R (in-place r2c) */
	size_t nR;            /* doubles of R */
	double *ky;           /* sep: unit Ky's first column */
	fftw_plan fwd, bwd;
	/* fft xf (2-D, not separable, data on the lattice): embedded along x
	 * (cny columns, the column layout of sep), then for each x frequency
	 * kx its own cross-track circle (grf_sample.h) */
	int xf;
	size_t nyc;           /* distinct circle lengths */
	struct ycirc {
		size_t my;
		fftw_plan f1, b1;       /* one line */
		fftw_plan fB, bB;       /* XF_BLOCK lines */
	} *yc;
	unsigned char *kyc;   /* hx: kx's circle, an index into yc */
	size_t *soff;         /* hx: kx's sqrt(lambda)/(mx my) in sqk */
	double *sqk;          /* ky = 0 .. my/2 for each kx */
	size_t ymax, ymin;    /* the longest, shortest circle */
	double ymean;         /* the mean circle */
	size_t ypad;          /* ymax - cny: the pad noise's stride */
	double xf_bound;      /* the circles' truncation, sigma2 */
	char estr[96];        /* the embedding, as the metadata says it */
	/* fft off the lattice (off): the draw at the data is the circulant
	 * draw's trigonometric interpolant; K_GD b summed directly */
	int off;
	int interp[2];        /* axis interpolated (else data on nodes) */
	int rows;             /* sep: the data's y as extra cross-track rows */
	/* bridge: a kernel Markov along x (ou; a 1-D matern12) takes the
	 * data's x by its exact bridge between the two lattice nodes around
	 * each datum (setup_bridge) instead of the interpolant */
	int bridge;
	size_t *bj;           /* n: the datum's left node (lattice cells) */
	double *bw;           /* n x 2: the weights of nodes bj, bj + 1 */
	size_t nblk;          /* cells holding data between their nodes */
	size_t *bstart;       /* nblk + 1: each cell's data in bperm */
	size_t *bperm;        /* the data of each cell, cell by cell */
	double *bfac;         /* each cell's factor F (F F^T = C), sz x sz */
	size_t *bfoff;        /* nblk: F's offset in bfac */
	const char *offhow;   /* how the draw reaches the data */
	/* lk: a 2-D kernel neither separable nor Markov along x (the
	 * Euclidean Matern family) whose interpolant misses the goal: the
	 * draw at the data is the lattice's kriging plus its exact residual
	 * (grf_lk.h); the lattice is unrefined, the grid's rows and the
	 * data's (lattice_lk) */
	grf_lk *lk;
	char lkstr[160];      /* grf_lk_describe */
	int lkfft;            /* the draw's kriging by FFT (setup_lk_plan) */
	double *lkmean;       /* ... its mean part K_GD alpha, nf */
	double *tx, *ty;      /* n: datum in lattice cells from node 0 */
	size_t nyd;           /* the data's distinct rows */
	size_t *drow;         /* n: datum's row */
	double *rowy;         /* nyd: row's ty */
	size_t q, ncol;       /* sep: off-lattice rows; columns my + q */
	double *Crow;         /* sep: nyd x ncol row coefficients */
	double err_rows;      /* sep: the rows' covariance error / sigma2 */
	double bound;         /* |cov - k| / sigma2 at the data, at most */
	double kreach[2];     /* krige_direct: reach per axis, m */
	double ktol;          /* ... beyond which k < ktol sigma2 */
	double mean_err;      /* the mean's truncation / sigma, at most */
	/* stream */
	grf_stream *st;
	size_t sny;           /* the stream's slice: ny, or 1 for a profile */
};

/* A realization's workspace. */
typedef struct ws {
	double *R;            /* fft: padded real grid */
	fftw_complex *C;      /* fft: its half spectrum */
	double *f;            /* the field at the nf nodes */
	double *zd;           /* n: the draw at the data */
	double *w;            /* dense: nf normals */
	double *T;            /* fft sep: the field on the lattice rows */
	double *G;            /* fft off: a data row's spectrum */
	double *kb;           /* fft off: nx + ny for krige_direct */
	fftw_complex *Y;      /* fft xf: XF_BLOCK cross-track circles */
	float *buf;           /* threads > 1: nx ny floats */
} ws;

/* ---------------------------------------------------------------- */

/* Coordinates of field node i. */
static void
node_x(const grf_sampler *s, size_t i, double *x)
{
	if (s->dim == 1) {
		x[0] = s->g.x0 + (double)i * s->g.dx;
	} else {
		x[0] = s->g.x0 + (double)(i / s->g.ny) * s->g.dx;
		x[1] = s->g.y0 + (double)(i % s->g.ny) * s->g.dy;
	}
}

/* Cholesky (lower, column-major, in place) of the n x n symmetric matrix
 * whose strict upper triangle is in A and diagonal in diag; on failure
 * the lower triangle is restored from the upper one and the diagonal
 * jittered (JITTER0 .. JITTER_MAX times scale).  Returns 0 and the
 * jitter used, or -1. */
static int
chol_jitter(double *A, size_t n, const double *diag, double scale,
    double *jitter)
{
	double jit = 0;
	size_t i, j;

	for (;;) {
		for (j = 0; j < n; j++) {
			for (i = j + 1; i < n; i++)
				A[i + j * n] = A[j + i * n];
			A[j + j * n] = diag[j] + jit;
		}
		if (LAPACKE_dpotrf(LAPACK_COL_MAJOR, 'L', (lapack_int)n, A,
		    (lapack_int)n) == 0) {
			*jitter = jit;
			return 0;
		}
		jit = jit > 0 ? jit * 10 : JITTER0 * scale;
		if (jit > JITTER_MAX * scale * 1.0000001)
			return -1;
	}
}

static int
oom(rq_err *e)
{
	return rq_err_set(e, RQ_ENOMEM, "grf-sample: out of memory");
}

/* K_DD + nugget I, its factor, alpha (R&W eq. 2.25 with the mean
 * removed, Algorithm 2.1 lines 2-3). */
static int
setup_data(grf_sampler *s, rq_err *e)
{
	const grf_model *m = s->m;
	size_t n = s->n, i, j;
	double *diag, *r;
	int dim = s->dim;

	s->Ld = malloc(n * n * sizeof *s->Ld);
	s->alpha = malloc(n * sizeof *s->alpha);
	diag = malloc(n * sizeof *diag);
	if (!s->Ld || !s->alpha || !diag) {
		free(diag);
		return oom(e);
	}
	for (j = 0; j < n; j++) {
		for (i = 0; i < j; i++)
			s->Ld[i + j * n] = grf_kernel_eval(&s->k,
			    s->xd + i * dim, s->xd + j * dim, NULL);
		diag[j] = grf_kernel_eval(&s->k, s->xd + j * dim,
		    s->xd + j * dim, NULL) + m->nugget;
	}
	if (chol_jitter(s->Ld, n, diag, s->k.sigma2, &s->jitter_d) != 0) {
		free(diag);
		return rq_err_set(e, RQ_ECOMPUTE, "the data covariance K_DD + "
		    "nugget I of %zu points is not positive definite even "
		    "with a jitter of %g sigma2", n, JITTER_MAX);
	}
	free(diag);
	r = s->alpha;
	for (i = 0; i < n; i++)
		r[i] = m->data.y[i] - grf_model_mean(m, s->xd + i * dim);
	LAPACKE_dpotrs(LAPACK_COL_MAJOR, 'L', (lapack_int)n, 1, s->Ld,
	    (lapack_int)n, r, (lapack_int)n);
	return RQ_OK;
}

/* ---------------------------------------------------------------- */
/* dense */

static int
setup_dense(grf_sampler *s, rq_err *e)
{
	size_t nf = s->nf, n = s->n, i, j;
	double *K, *V = NULL, xi[GRF_MAX_DIM], xj[GRF_MAX_DIM];
	int dim = s->dim;

	s->mu = malloc(nf * sizeof *s->mu);
	s->var = malloc(nf * sizeof *s->var);
	/* the covariance itself only for draws (mean and std need V) */
	K = s->o.draws ? (s->Lp = malloc(nf * nf * sizeof *K)) : NULL;
	if (!s->mu || !s->var || (s->o.draws && !K))
		return oom(e);
	/* prior covariance, upper triangle and diagonal */
	for (j = 0; j < nf; j++) {
		node_x(s, j, xj);
		for (i = 0; K && i < j; i++) {
			node_x(s, i, xi);
			K[i + j * nf] = grf_kernel_eval(&s->k, xi, xj, NULL);
		}
		s->var[j] = grf_kernel_eval(&s->k, xj, xj, NULL);
		if (K)
			K[j + j * nf] = s->var[j];
		s->mu[j] = grf_model_mean(s->m, xj);
	}
	if (n > 0) {
		/* V = L^-1 K_DG (n x nf); posterior covariance K_GG - V^T V
		 * (R&W eq. 2.24), mean m + V^T L^-1 (y - m_D) (eq. 2.23) */
		double *w = malloc(n * sizeof *w);
		V = malloc(n * nf * sizeof *V);
		if (!V || !w) {
			free(w);
			free(V);
			return oom(e);
		}
		for (j = 0; j < nf; j++) {
			node_x(s, j, xj);
			for (i = 0; i < n; i++)
				V[i + j * n] = grf_kernel_eval(&s->k,
				    s->xd + i * dim, xj, NULL);
		}
		cblas_dtrsm(CblasColMajor, CblasLeft, CblasLower, CblasNoTrans,
		    CblasNonUnit, (int)n, (int)nf, 1.0, s->Ld, (int)n, V,
		    (int)n);
		/* L^-1 (y - m_D) = L^T alpha */
		for (i = 0; i < n; i++) {
			double t = 0;
			for (j = i; j < n; j++)
				t += s->Ld[j + i * n] * s->alpha[j];
			w[i] = t;
		}
		cblas_dgemv(CblasColMajor, CblasTrans, (int)n, (int)nf, 1.0, V,
		    (int)n, w, 1, 1.0, s->mu, 1);
		free(w);
		for (j = 0; j < nf; j++) {
			double t = 0;
			for (i = 0; i < n; i++)
				t += V[i + j * n] * V[i + j * n];
			s->var[j] -= t;
		}
		if (K)
			cblas_dsyrk(CblasColMajor, CblasUpper, CblasTrans,
			    (int)nf, (int)n, -1.0, V, (int)n, 1.0, K, (int)nf);
		free(V);
	}
	if (!s->o.draws)
		return RQ_OK;
	if (chol_jitter(K, nf, s->var, s->k.sigma2, &s->jitter_p) != 0)
		return rq_err_set(e, RQ_ECOMPUTE, "the posterior covariance of "
		    "%zu nodes is not positive definite even with a jitter of "
		    "%g sigma2", nf, JITTER_MAX);
	return RQ_OK;
}

static void
draw_dense(const grf_sampler *s, ws *w, uint64_t seed, uint64_t index)
{
	size_t nf = s->nf;

	rng_normal_fill(seed, index, 0, nf, w->w);
	memcpy(w->f, w->w, nf * sizeof *w->f);
	cblas_dtrmv(CblasColMajor, CblasLower, CblasNoTrans, CblasNonUnit,
	    (int)nf, s->Lp, (int)nf, w->f, 1);
	cblas_daxpy((int)nf, 1.0, s->mu, 1, w->f, 1);
}

/* ---------------------------------------------------------------- */
/* fft: circulant embedding */

/* Smallest multiple of step (>= 2) at or above want whose prime factors
 * are 2, 3, 5, 7 (FFTW's fast sizes). */
static size_t
smooth_size(size_t want, size_t step)
{
	size_t n, r;

	for (n = want > step ? (want + step - 1) / step * step : step;;
	    n += step) {
		for (r = n; r % 2 == 0; r /= 2)
			;
		while (r % 3 == 0)
			r /= 3;
		while (r % 5 == 0)
			r /= 5;
		while (r % 7 == 0)
			r /= 7;
		if (r == 1)
			return n;
	}
}

/* Smallest even 7-smooth n >= want. */
static size_t
fft_size(size_t want)
{
	return smooth_size(want, 2);
}

/* Coordinate d (0 x, 1 y) of datum i is on the grid lattice refined r
 * times: r (x - x0) / h within LATTICE_SNAP of an integer (h the grid
 * spacing; r = 1 is the grid lattice). */
static int
refine_fits(const grf_sampler *s, int d, size_t i, size_t r)
{
	double x0 = d ? s->g.y0 : s->g.x0, h = d ? s->g.dy : s->g.dx;
	double p = (s->xd[i * s->dim + d] - x0) / h * (double)r;

	return fabs(p - nearbyint(p)) <= LATTICE_SNAP && fabs(p) <= 1e15;
}

/* The smallest refinement r <= GRF_REFINE_MAX of axis d that fits
 * data lo .. hi - 1, or 0 if none does. */
static size_t
refine_axis(const grf_sampler *s, int d, size_t lo, size_t hi)
{
	size_t r, i;

	for (r = 1; r <= GRF_REFINE_MAX; r++) {
		for (i = lo; i < hi && refine_fits(s, d, i, r); i++)
			;
		if (i == hi)
			return r;
	}
	return 0;
}

/* Why axis d of the data fits no refinement up to GRF_REFINE_MAX: the
 * first datum that fits none itself, or two that need different ones
 * (the one needing the most, and the first that does not fit that). */
static void
refine_why(const grf_sampler *s, int d, char *msg, size_t msglen)
{
	const char *v = d ? "y" : "x", *o = d ? "y0 + j dy" : "x0 + i dx";
	size_t i, i1 = 0, r1 = 0, r;

	for (i = 0; i < s->n; i++) {
		if ((r = refine_axis(s, d, i, i + 1)) == 0) {
			snprintf(msg, msglen, "datum %zu (%s = %.10g) is not on "
			    "the grid lattice %s, nor on it refined up to %d "
			    "times", i + 1, v, s->xd[i * s->dim + d], o,
			    GRF_REFINE_MAX);
			return;
		}
		if (r > r1) {
			r1 = r;
			i1 = i;
		}
	}
	for (i = 0; i < s->n && refine_fits(s, d, i, r1); i++)
		;
	if (i == s->n)   /* cannot happen: then r1 would fit them all */
		i = i1;
	snprintf(msg, msglen, "the data's %s are on the grid lattice %s "
	    "refined by factors with no common one up to %d (datum %zu by "
	    "%zu, datum %zu by %zu)", v, o, GRF_REFINE_MAX, i1 + 1, r1, i + 1,
	    refine_axis(s, d, i, i + 1));
}

/* With the refinement s->rx, s->ry chosen: its name and spacing, or 1
 * when the refined counters of the grid's box (grf_sample.h) would pass
 * 2^48 (why into msg). */
static int
lattice_set(grf_sampler *s, char *msg, size_t msglen)
{
	size_t bny = s->dim == 2 ? (s->g.ny - 1) * s->ry + 1 : 1;

	if (((double)(s->g.nx - 1) * (double)s->rx + 1) * (double)bny >=
	    (double)GRF_NOISE_EXTRA) {
		snprintf(msg, msglen, "the grid lattice refined %zu x %zu for "
		    "the data has more than 2^48 nodes", s->rx, s->ry);
		return 1;
	}
	if (s->dim == 2)
		snprintf(s->rstr, sizeof s->rstr, "%zu x %zu", s->rx, s->ry);
	else
		snprintf(s->rstr, sizeof s->rstr, "%zu", s->rx);
	s->ldx = s->g.dx / (double)s->rx;
	s->ldy = s->g.dy / (double)s->ry;
	return 0;
}

/* Places the data on the lattice of the grid refined by the smallest
 * factors that fit them (s->rx, s->ry): 0 and s->cnx .. filled, or 1
 * when no refinement up to GRF_REFINE_MAX fits (why into msg). */
static int
lattice(grf_sampler *s, long *di, long *dj, char *msg, size_t msglen)
{
	long ilo = 0, ihi, jlo = 0, jhi = 0;
	size_t i;

	s->rx = refine_axis(s, 0, 0, s->n);
	s->ry = s->dim == 2 ? refine_axis(s, 1, 0, s->n) : 1;
	if (s->rx == 0 || s->ry == 0) {
		refine_why(s, s->rx == 0 ? 0 : 1, msg, msglen);
		return 1;
	}
	if (lattice_set(s, msg, msglen))
		return 1;
	ihi = (long)((s->g.nx - 1) * s->rx);
	if (s->dim == 2)
		jhi = (long)((s->g.ny - 1) * s->ry);
	for (i = 0; i < s->n; i++) {
		const double *x = s->xd + i * s->dim;
		di[i] = (long)nearbyint((x[0] - s->g.x0) / s->g.dx *
		    (double)s->rx);
		dj[i] = s->dim == 2 ? (long)nearbyint((x[1] - s->g.y0) /
		    s->g.dy * (double)s->ry) : 0;
		if (di[i] < ilo)
			ilo = di[i];
		if (di[i] > ihi)
			ihi = di[i];
		if (dj[i] < jlo)
			jlo = dj[i];
		if (dj[i] > jhi)
			jhi = dj[i];
	}
	s->cnx = (size_t)(ihi - ilo + 1);
	s->cny = (size_t)(jhi - jlo + 1);
	s->ox = (size_t)-ilo;
	s->oy = (size_t)-jlo;
	for (i = 0; i < s->n; i++) {
		di[i] -= ilo;
		dj[i] -= jlo;
	}
	return 0;
}

/* A separable embedding whose lattice is the grid (no datum outside
 * it): the lattice field T is laid out as f, and serves as f. */
static int
fft_f_is_T(const grf_sampler *s)
{
	return s->sep && s->rx == 1 && s->ry == 1 && s->ox == 0 &&
	    s->oy == 0 && s->cnx == s->g.nx && s->cny == s->g.ny;
}

/* Bytes of the fft plan for an mx x my padding (sep: my = cny, the
 * spectrum along x alone, plus the cross-track square root). */
static double
fft_mem(const grf_sampler *s, size_t mx, size_t my)
{
	double M = (double)mx * (double)my, crow, spec, wsb;
	int T = s->o.threads > 1 ? s->o.threads : 1;

	if (s->sep) {
		crow = (double)(mx / 2 + 1);
		spec = crow + 2 * (double)my * (double)my + (double)my;
	} else {
		crow = (double)mx;
		spec = (double)(mx / 2 + 1) * (double)(my / 2 + 1);
	}
	wsb = (s->sep ? 0 : M * 8) + crow * (double)(s->sep ? my + s->q :
	    my / 2 + 1) * 16 + (fft_f_is_T(s) ? 0 : (double)s->nf * 8) +
	    (double)s->n * 8;
	if (s->off)   /* a row's spectrum, krige_direct's factors */
		wsb += 2 * (double)mx * 8 + (double)(s->g.nx + s->g.ny) * 8;
	if (s->sep)
		wsb += (double)s->cnx * (double)my * 8;
	if (T > 1)
		wsb += (double)s->g.nx * (double)s->g.ny * 4;
	return 2 * spec * 8 + (double)s->n * (double)s->n * 8 + T * wsb;
}

/* The eigenvalues of the embedding on mx x my (even or 1) of the
 * computational lattice (spacing ldx, ldy): c on the
 * half grid hx x hy, then a DCT-I per dimension of size > 1, which is
 * the DFT of the even extension (FFTW REDFT00).  Fills s->sq with
 * lambda (not yet rooted); returns the minimum / maximum ratio, the
 * clipped mass fraction, and the kernel's relative size at the far end
 * of each axis (tail[0] x, tail[1] y: what growing that axis cures). */
static int
embed_spectrum(grf_sampler *s, size_t mx, size_t my, double *ratio,
    double *clip, double *tail, rq_err *e)
{
	size_t hx = mx > 1 ? mx / 2 + 1 : 1, hy = my > 1 ? my / 2 + 1 : 1;
	size_t i, j;
	double *c, lmax = 0, lmin = 0, neg = 0, tot = 0;
	int sep = grf_kernel_separable(s->k.kind);
	fftw_plan p;
	fftw_r2r_kind kinds[2] = { FFTW_REDFT00, FFTW_REDFT00 };
	int dims[2], rank = 0;

	c = fftw_malloc(hx * hy * sizeof *c);
	if (!c)
		return oom(e);
	if (sep) {
		/* sigma2 prod_d k_d(delta_d) */
		double *fy = malloc(hy * sizeof *fy);
		if (!fy) {
			fftw_free(c);
			return oom(e);
		}
		for (j = 0; j < hy; j++)
			fy[j] = s->dim == 2 ? grf_kernel_factor(&s->k, 1,
			    (double)j * s->ldy, NULL) : 1;
		for (i = 0; i < hx; i++) {
			double fx = s->k.sigma2 * grf_kernel_factor(&s->k, 0,
			    (double)i * s->ldx, NULL);
			for (j = 0; j < hy; j++)
				c[i * hy + j] = fx * fy[j];
		}
		free(fy);
	} else {
		double x0[GRF_MAX_DIM] = { 0 }, x[GRF_MAX_DIM] = { 0 };
		for (i = 0; i < hx; i++)
			for (j = 0; j < hy; j++) {
				x[0] = (double)i * s->ldx;
				if (s->dim == 2)
					x[1] = (double)j * s->ldy;
				c[i * hy + j] = grf_kernel_eval(&s->k, x, x0,
				    NULL);
			}
	}
	tail[0] = hx > 1 ? fabs(c[(hx - 1) * hy]) / c[0] : 0;
	tail[1] = hy > 1 ? fabs(c[hy - 1]) / c[0] : 0;
	if (hx > 1)
		dims[rank++] = (int)hx;
	if (hy > 1)
		dims[rank++] = (int)hy;
	if (rank > 0) {
		p = fftw_plan_r2r(rank, dims, c, c, kinds, FFTW_ESTIMATE);
		if (!p) {
			fftw_free(c);
			return rq_err_set(e, RQ_ECOMPUTE, "FFTW could not plan a "
			    "%zu x %zu DCT", hx, hy);
		}
		fftw_execute(p);
		fftw_destroy_plan(p);
	}
	for (i = 0; i < hx; i++) {
		double wx = (i == 0 || 2 * i == mx) ? 1 : 2;
		for (j = 0; j < hy; j++) {
			double wy = (j == 0 || 2 * j == my) ? 1 : 2;
			double l = c[i * hy + j];
			if (l > lmax)
				lmax = l;
			if (l < lmin)
				lmin = l;
			tot += wx * wy * fabs(l);
			if (l < 0)
				neg += wx * wy * -l;
		}
	}
	fftw_free(s->sq);
	s->sq = c;
	*ratio = lmax > 0 ? lmin / lmax : -1;
	*clip = tot > 0 ? neg / tot : 1;
	return RQ_OK;
}

static int setup_rows(grf_sampler *s, const double *Q, const double *lam,
    rq_err *e);

/* Separable kernel: the unit cross-track covariance Ky (cny x cny,
 * Toeplitz, s->ky its first column) and its symmetric square root Sy =
 * Q diag(sqrt(lambda)) Q^T (LAPACKE dsyevd; eigenvalues below 0 are
 * round-off of a covariance and taken as 0). */
static int
setup_cross(grf_sampler *s, rq_err *e)
{
	size_t n = s->cny, i, j, k;
	double *Q = malloc(n * n * sizeof *Q), *lam = malloc(n * sizeof *lam);
	double *sl;
	int rc;

	s->ky = malloc(n * sizeof *s->ky);
	s->Sy = malloc(n * n * sizeof *s->Sy);
	if (!Q || !lam || !s->ky || !s->Sy) {
		free(Q);
		free(lam);
		return oom(e);
	}
	for (i = 0; i < n; i++)
		s->ky[i] = grf_kernel_factor(&s->k, 1, (double)i * s->ldy, NULL);
	for (j = 0; j < n; j++)
		for (i = 0; i < n; i++)
			Q[i + j * n] = s->ky[i > j ? i - j : j - i];
	if (LAPACKE_dsyevd(LAPACK_COL_MAJOR, 'V', 'L', (lapack_int)n, Q,
	    (lapack_int)n, lam) != 0) {
		free(Q);
		free(lam);
		return rq_err_set(e, RQ_ECOMPUTE, "the cross-track covariance "
		    "of %zu nodes could not be diagonalised", n);
	}
	if (!(sl = malloc(n * sizeof *sl))) {
		free(Q);
		free(lam);
		return oom(e);
	}
	for (k = 0; k < n; k++)
		sl[k] = lam[k] > 0 ? sqrt(lam[k]) : 0;
	for (j = 0; j < n; j++)
		for (i = 0; i <= j; i++) {
			double t = 0;
			for (k = 0; k < n; k++)
				t += Q[i + k * n] * sl[k] * Q[j + k * n];
			s->Sy[i + j * n] = s->Sy[j + i * n] = t;
		}
	s->ncol = n;
	rc = s->off ? setup_rows(s, Q, lam, e) : RQ_OK;
	free(sl);
	free(Q);
	free(lam);
	return rc;
}

/* The kernel's reach along axis d at lattice step `step`: the smallest
 * L < nmax with |k| <= tol sigma2 at lag (L + 1) steps (the other axis
 * at lag 0), or nmax. */
static size_t
reach_at(const grf_kernel *k, int d, double step, double tol, size_t nmax)
{
	double x0[GRF_MAX_DIM] = { 0 }, x[GRF_MAX_DIM] = { 0 }, v;
	int sep = grf_kernel_separable(k->kind);
	size_t L;

	for (L = 0; L < nmax; L++) {
		x[d] = (double)(L + 1) * step;
		v = sep ? grf_kernel_factor(k, d, x[d], NULL) :
		    grf_kernel_eval(k, x, x0, NULL) / k->sigma2;
		if (fabs(v) <= tol)
			return L;
	}
	return nmax;
}

/* The kernel's reach along axis d (0 x, 1 y) on the computational
 * lattice at EMBED_TAIL_TOL. */
static size_t
kernel_reach(const grf_sampler *s, int d, size_t nmax)
{
	return reach_at(&s->k, d, d == 0 ? s->ldx : s->ldy, EMBED_TAIL_TOL,
	    nmax);
}

/* Circle length for an axis of n nodes, kernel reach L, growth factor
 * grow: n + L (EMBED_TAIL_TOL) when that is shorter than the minimal
 * 2 (n - 1), else 2 (n - 1) grow; even, FFTW-fast. */
static size_t
axis_len(size_t n, size_t L, double grow)
{
	if (n <= 1)
		return 1;
	if (grow == 1 && n + L < 2 * (n - 1))
		return fft_size(n + L);
	return fft_size((size_t)ceil(2.0 * (double)(n - 1) * grow));
}

/* ---------------------------------------------------------------- */
/* fft off the lattice: the circulant draw's trigonometric interpolant
 * at the data (grf_sample.h) */

/* The two-sided mass of the unit spectral density of the kernel's
 * restriction to axis d, k(u e_d) / sigma2, at |omega| >= W cycles per
 * metre (an upper bound).  se: S(w) = sqrt(2 pi) l exp(-2 pi^2 l^2 w^2),
 * mass erfc(sqrt2 pi l W).  Matern nu (ou and matern12: nu = 1/2; R&W
 * eq. 4.15 with D = 1): S(w) ~ (2 nu / l^2 + 4 pi^2 w^2)^-(nu + 1/2);
 * with w = sqrt(2 nu) tan(theta) / (2 pi l) the mass is int_0^phi
 * sin^p / int_0^(pi/2) sin^p, p = 2 nu - 1, phi = atan(sqrt(2 nu) /
 * (2 pi l W)); the numerator is at most phi^(p+1)/(p+1) max(1,
 * (sin phi / phi)^p) (sin t / t decreases on [0, pi/2]). */
static double
spec_tail(const grf_kernel *k, int d, double W)
{
	double ell = 1 / k->inv_ell[d], nu, p, phi, num, den;

	if (!(W > 0))
		return 1;
	if (k->kind == GRF_SE)
		return erfc(M_SQRT2 * M_PI * ell * W);
	nu = k->kind == GRF_M32 ? 1.5 : k->kind == GRF_M52 ? 2.5 :
	    k->kind == GRF_MATERN ? k->nu : 0.5;
	p = 2 * nu - 1;
	phi = atan(sqrt(2 * nu) / (2 * M_PI * ell * W));
	num = exp((p + 1) * log(phi)) / (p + 1);
	if (p < 0)
		num *= exp(p * log(sin(phi) / phi));
	den = 0.5 * sqrt(M_PI) * exp(lgamma(nu) - lgamma(nu + 0.5));
	return fmin(1, num / den);
}

/* Circle length of an interpolated axis of n nodes, reach L: at least
 * n + L (the lags of the lattice) and 2 (L + 1) (the kernel negligible
 * at the wrap-around, so that the circulant is the periodised kernel
 * sampled: the spectral bound applies), grown by `grow`. */
static size_t
axis_len_off(size_t n, size_t L, double grow)
{
	double w = (double)(n + L > 2 * (L + 1) ? n + L : 2 * (L + 1));

	return fft_size((size_t)ceil(w * grow));
}

/* The sum of |k| / sigma2 over the lattice nodes at lag u >= u0 along
 * axis d (all lags along the other axis of a 2-D non-separable kernel),
 * bounded from above: k decreases in each |u_d|, so a block of b x c
 * nodes is at most b c times its corner nearest the origin; blocks grow
 * so that at most ~WRAP_CELLS corners are evaluated.  Stops where the
 * kernel is below WRAP_ZERO (its remaining sum then below 1e-30). */
#define WRAP_CELLS 4096
#define REACH_MAX ((size_t)1 << 40)
#define WRAP_ZERO 1e-40
static double
wrap_sum(const grf_sampler *s, int d, size_t u0)
{
	const grf_kernel *k = &s->k;
	double h = d ? s->ldy : s->ldx, ho = d ? s->ldx : s->ldy;
	double x0[GRF_MAX_DIM] = { 0 }, x[GRF_MAX_DIM] = { 0 }, sum = 0;
	int two = s->dim == 2 && !s->sep, o = 1 - d;
	size_t nu = reach_at(k, d, h, WRAP_ZERO, REACH_MAX);
	size_t nv = two ? reach_at(k, o, ho, WRAP_ZERO,
	    REACH_MAX) + 1 : 1;
	size_t bu, bv, u, v;

	nu = nu + 1 > u0 ? nu + 1 - u0 : 0;
	if (nu == 0)
		return 0;
	bu = nu / WRAP_CELLS + 1;
	bv = nv / WRAP_CELLS + 1;
	for (u = 0; u < nu; u += bu)
		for (v = 0; v < nv; v += bv) {
			double kv;
			x[d] = (double)(u0 + u) * h;
			if (two)
				x[o] = (double)v * ho;
			kv = grf_kernel_separable(k->kind) ?
			    grf_kernel_factor(k, d, x[d], NULL) :
			    grf_kernel_eval(k, x, x0, NULL) / k->sigma2;
			/* the other axis's lags v and -v, except v = 0 */
			sum += fabs(kv) * (double)bu * (double)bv * (two && v ?
			    2 : 1);
		}
	/* the tail beyond nu: below WRAP_ZERO per node, ~ geometric */
	return sum;
}

/* The bound on |cov - k| / sigma2 left by the interpolant along axis d
 * (circle m, lattice span cells): three times the aliased spectral mass
 * beyond W = (1/2 - 1/m) / h (R&W 4.2; the sampled periodic kernel's
 * interpolant differs from it by at most twice the mass beyond the
 * Nyquist frequency, the real interpolant's Nyquist term by once more),
 * plus four times the kernel's sum beyond the wrap-around (the circulant
 * against the periodised kernel, and that against the kernel at the
 * lags used). */
static double
axis_bound(const grf_sampler *s, int d, size_t m, size_t span)
{
	double h = d ? s->ldy : s->ldx;
	size_t u0 = (m + 1) / 2 < m - span ? (m + 1) / 2 : m - span;

	return 3 * spec_tail(&s->k, d, (0.5 - 1.0 / (double)m) / h) +
	    4 * wrap_sum(s, d, u0);
}

/* Lattice extent of axis d at refinement r: lo .. hi in cells of h / r
 * from the grid's first node, spanning the grid and the data. */
static void
axis_extent(const grf_sampler *s, int d, size_t r, long *lo, long *hi)
{
	double o0 = d ? s->g.y0 : s->g.x0, h = (d ? s->g.dy : s->g.dx) /
	    (double)r;
	size_t nG = d ? s->g.ny : s->g.nx, i;

	*lo = 0;
	*hi = (long)((nG - 1) * r);
	for (i = 0; i < s->n; i++) {
		double t = (s->xd[i * s->dim + d] - o0) / h;
		if (floor(t + LATTICE_SNAP) < (double)*lo)
			*lo = (long)floor(t + LATTICE_SNAP);
		if (ceil(t - LATTICE_SNAP) > (double)*hi)
			*hi = (long)ceil(t - LATTICE_SNAP);
	}
}

/* The smallest refinement r <= GRF_OFF_REFINE_MAX of interpolated axis
 * d whose aliasing term meets GRF_COND_TOL / 4, or 0 (the last term in
 * *eb). */
static size_t
refine_off(grf_sampler *s, int d, double *eb)
{
	double H = d ? s->g.dy : s->g.dx;
	size_t r, L, cn, m;
	long lo, hi;

	for (r = 1; r <= GRF_OFF_REFINE_MAX; r++) {
		double h = H / (double)r;
		/* the tail at the Nyquist frequency itself first: it falls
		 * with W, so a refinement failing it fails at any circle */
		*eb = 3 * spec_tail(&s->k, d, 0.5 / h);
		if (*eb > GRF_COND_TOL / 4)
			continue;
		axis_extent(s, d, r, &lo, &hi);
		cn = (size_t)(hi - lo + 1);
		L = reach_at(&s->k, d, h, EMBED_TAIL_TOL, REACH_MAX);
		m = axis_len_off(cn, L, 1);
		*eb = 3 * spec_tail(&s->k, d, (0.5 - 1.0 / (double)m) / h);
		if (*eb <= GRF_COND_TOL / 4)
			return r;
	}
	return 0;
}

/* The number of distinct data y, counted up to FFT_SEP_MAX_NY + 1. */
static size_t
distinct_y(const grf_sampler *s)
{
	size_t i, j, nd = 0;

	for (i = 0; i < s->n && nd <= FFT_SEP_MAX_NY; i++) {
		for (j = 0; j < i && s->xd[j * 2 + 1] != s->xd[i * 2 + 1]; j++)
			;
		nd += j == i;
	}
	return nd;
}

/* Places the data off the lattice (s->off): per axis, the refinement
 * that fits the data (<= GRF_REFINE_MAX) when there is one (the axis is
 * then exact: the data at lattice nodes), else the smallest that meets
 * the error goal (interpolated).  A separable kernel on up to
 * FFT_SEP_MAX_NY lateral nodes whose data's y fit no refinement keeps
 * the grid's rows and carries the data's rows as extra rows of the
 * cross-track factor (s->rows).  Fills s->tx, s->ty (lattice cells from
 * the lattice's first node), s->drow, s->rowy, s->nyd.  Returns 0, 1
 * when no refinement meets the goal (why into msg), or an error. */
static int markov_x(const grf_sampler *s);
static int setup_bridge(grf_sampler *s, rq_err *e);

/* The lk route (s->lk, grf_lk.h): the lattice is the grid's rows (and
 * the data's, LK_YPAD beyond them) and every column within half a torus
 * of a datum; the torus twice the kernel's reach along x, doubled (up
 * to LK_TORUS_GROW-fold) while the residuals stay correlated beyond a
 * quarter of it.  With no draws (--mean, --std) nothing is planned.
 * Returns as lattice_off. */
#define LK_REACH_MAX ((size_t)1 << 22)
#define LK_TORUS_GROW 8   /* the torus grows up to 8-fold */
#define LK_YPAD 2         /* rows beyond the data across the road */
static int
lattice_lk(grf_sampler *s, char *msg, size_t msglen, rq_err *e)
{
	size_t i, L, P, P0, W;
	double *tx, *ty;
	long lo = 0, hi = (long)s->g.nx - 1, ylo = 0, yhi = (long)s->g.ny - 1;
	int rc = 0;

	s->rx = s->ry = 1;
	s->interp[0] = s->interp[1] = 0;
	s->bridge = 0;
	if (lattice_set(s, msg, msglen))
		return 1;
	/* the first lag at which the kernel is below the tolerance */
	L = reach_at(&s->k, 0, s->ldx, GRF_LK_IMAGE_TOL, LK_REACH_MAX) + 1;
	if (L > LK_REACH_MAX) {
		snprintf(msg, msglen, "the data are off the grid lattice and the "
		    "kernel's reach along x is beyond %zu lattice columns",
		    LK_REACH_MAX);
		return 1;
	}
	tx = malloc(s->n * sizeof *tx);
	ty = malloc(s->n * sizeof *ty);
	if (!tx || !ty) {
		free(tx);
		free(ty);
		return oom(e);
	}
	/* the rows: the grid's, and LK_YPAD beyond the data across the road
	 * (a datum between rows is interpolated, its residual short-ranged;
	 * beyond the last row it is extrapolated, its residual correlated
	 * over many columns) when that stays within FFT_SEP_MAX_NY rows */
	for (i = 0; i < s->n; i++) {
		double t = (s->xd[2 * i + 1] - s->g.y0) / s->ldy;
		if (floor(t) - LK_YPAD < (double)ylo)
			ylo = (long)floor(t) - LK_YPAD;
		if (ceil(t) + LK_YPAD > (double)yhi)
			yhi = (long)ceil(t) + LK_YPAD;
	}
	if (yhi - ylo + 1 > FFT_SEP_MAX_NY) {
		ylo = 0;
		yhi = (long)s->g.ny - 1;
	}
	for (i = 0; i < s->n; i++) {
		tx[i] = (s->xd[2 * i] - s->g.x0) / s->ldx;
		ty[i] = (s->xd[2 * i + 1] - s->g.y0) / s->ldy - (double)ylo;
	}
	/* --mean and --std alone draw nothing: no plan, the grid's lattice */
	P0 = P = fft_size(2 * L + 2);
	for (; s->o.draws; P = fft_size(2 * P)) {
		rc = grf_lk_new(&s->lk, &s->k, s->ldx, s->ldy, (size_t)(yhi -
		    ylo + 1), L, P, s->n, tx, ty, s->o.threads, s->o.max_mem, e);
		if (rc != 1 || P >= LK_TORUS_GROW * P0)
			break;
	}
	if (rc == 1)
		snprintf(msg, msglen, "the data are off the grid lattice and "
		    "the residuals of their kriging from it stay correlated "
		    "beyond %zu columns", P / 4);
	else if (rc == 2) {
		snprintf(msg, msglen, "the data are off the grid lattice and "
		    "%.200s", e->msg);
		rc = 1;
	}
	if (rc) {
		free(tx);
		free(ty);
		return rc;
	}
	W = s->lk ? grf_lk_window(s->lk) + 1 : 0;  /* + 1: rounded up */
	for (i = 0; i < s->n; i++) {
		long c = (long)floor(tx[i]);
		if (c - (long)W < lo)
			lo = c - (long)W;
		if (c + (long)W > hi)
			hi = c + (long)W;
	}
	free(tx);
	free(ty);
	s->cnx = (size_t)(hi - lo + 1);
	s->cny = (size_t)(yhi - ylo + 1);
	s->ox = (size_t)-lo;
	s->oy = (size_t)-ylo;
	s->offhow = "the lattice's kriging at the data plus its exact residual";
	if (s->lk)
		grf_lk_describe(s->lk, s->lkstr, sizeof s->lkstr);
	else
		s->offhow = "no draws: the kriging sums alone";
	return 0;
}

static int
lattice_off(grf_sampler *s, char *msg, size_t msglen, rq_err *e)
{
	size_t r[2] = { 1, 1 }, i, j, nyd = 0;
	long lo[2] = { 0, 0 }, hi[2] = { 0, 0 };
	int d, exact[2] = { 1, 1 };
	double eb = 0;

	s->off = 1;
	for (d = 0; d < s->dim; d++) {
		size_t fit = refine_axis(s, d, 0, s->n);
		if (fit) {
			r[d] = fit;
			continue;
		}
		exact[d] = 0;
		if (d == 0 && markov_x(s)) {   /* the x bridge */
			s->bridge = 1;
			continue;
		}
		if (d == 1 && grf_kernel_separable(s->k.kind) &&
		    s->g.ny <= FFT_SEP_MAX_NY && distinct_y(s) <=
		    FFT_SEP_MAX_NY) {
			s->rows = 1;
			continue;
		}
		r[d] = refine_off(s, d, &eb);
		/* a 2-D Euclidean Matern whose interpolant needs a finer
		 * lattice than the grid's (r^2 times the nodes at least), or
		 * meets the goal on none: the lattice's kriging */
		if (r[d] != 1 && s->dim == 2 && !grf_kernel_separable(
		    s->k.kind))
			return lattice_lk(s, msg, msglen, e);
		if (r[d] == 0) {
			snprintf(msg, msglen, "the data's %s are off the grid "
			    "lattice, and the circulant draw's interpolant "
			    "along %s leaves an aliasing error of %.2g sigma2 "
			    "even on the lattice refined %d times, above its "
			    "share %.2g of the goal of %g sigma2", d ? "y" : "x",
			    d ? "y" : "x", eb, GRF_OFF_REFINE_MAX,
			    GRF_COND_TOL / 4, GRF_COND_TOL);
			return 1;
		}
	}
	s->rx = r[0];
	s->ry = r[1];
	s->interp[0] = !exact[0] && !s->bridge;
	s->interp[1] = s->dim == 2 && !exact[1] && !s->rows;
	for (d = 0; d < s->dim; d++)
		if (d == 1 && s->rows)
			hi[1] = (long)s->g.ny - 1;   /* the grid's rows */
		else
			axis_extent(s, d, r[d], &lo[d], &hi[d]);
	if (lattice_set(s, msg, msglen))
		return 1;
	s->cnx = (size_t)(hi[0] - lo[0] + 1);
	s->cny = s->dim == 2 ? (size_t)(hi[1] - lo[1] + 1) : 1;
	s->ox = (size_t)-lo[0];
	s->oy = (size_t)-lo[1];
	s->tx = malloc(s->n * sizeof *s->tx);
	s->ty = malloc(s->n * sizeof *s->ty);
	s->drow = malloc(s->n * sizeof *s->drow);
	s->rowy = malloc(s->n * sizeof *s->rowy);
	if (!s->tx || !s->ty || !s->drow || !s->rowy)
		return oom(e);
	for (i = 0; i < s->n; i++) {
		const double *x = s->xd + i * s->dim;
		s->tx[i] = (x[0] - s->g.x0) / s->ldx - (double)lo[0];
		if (exact[0])
			s->tx[i] = nearbyint(s->tx[i]);
		s->ty[i] = 0;
		if (s->dim == 2) {
			s->ty[i] = (x[1] - s->g.y0) / s->ldy - (double)lo[1];
			if (exact[1] || (s->rows && fabs(s->ty[i] -
			    nearbyint(s->ty[i])) <= LATTICE_SNAP &&
			    s->ty[i] > -0.5 && s->ty[i] < (double)s->cny - 0.5))
				s->ty[i] = nearbyint(s->ty[i]);
		}
		/* the data's distinct rows (y) */
		for (j = 0; j < nyd && s->rowy[j] != s->ty[i]; j++)
			;
		if (j == nyd)
			s->rowy[nyd++] = s->ty[i];
		s->drow[i] = j;
	}
	s->nyd = nyd;
	for (j = 0; s->rows && j < nyd; j++)
		if (!(s->rowy[j] == nearbyint(s->rowy[j]) && s->rowy[j] >= 0 &&
		    s->rowy[j] < (double)s->cny))
			s->q++;
	s->offhow = s->bridge ? (s->interp[1] ? "x by the kernel's Markov "
	    "bridge, y by the draw's interpolant" : "the kernel's Markov "
	    "bridge along x, exact") : "the draw's interpolant";
	if (s->bridge) {
		int rc = setup_bridge(s, e);
		if (rc)
			return rc;
	}
	return 0;
}

/* sep rows: the coefficients of each data row over the ncol columns of
 * the x-transformed noise (grf_sample.h).  A data row on the lattice
 * row j is Sy's row j.  The q off-lattice rows a are [B_a, Lr_a]:
 * B = K_qy Q L^-1/2 Q^T on the eigenpairs (Q, L) of Ky above
 * ROW_EIG_CUT of the largest, so that Sy B^T = K_yq but for the
 * dropped components, and Lr = (K_qq - B B^T)^1/2 (negative eigenvalues,
 * round-off, taken as 0) on q fresh noise columns: their joint
 * covariance with the lattice rows is the kernel's but for the errors
 * measured into s->err_rows. */
#define ROW_EIG_CUT 1e-13
static int
setup_rows(grf_sampler *s, const double *Q, const double *lam, rq_err *e)
{
	size_t n = s->cny, q = 0, nc, a, b, r, j, c;
	double lmax = lam[n - 1], *kq = NULL, *S = NULL, *W = NULL;
	double *ev = NULL, err = 0;
	size_t *xr = malloc(s->nyd * sizeof *xr);

	for (r = 0; xr && r < s->nyd; r++) {
		double t = s->rowy[r];
		xr[r] = t == nearbyint(t) && t >= 0 && t < (double)n ? (size_t)-1 :
		    q++;
	}
	s->q = q;
	s->ncol = nc = n + q;
	s->Crow = calloc(s->nyd * nc, sizeof *s->Crow);
	kq = malloc((q ? q : 1) * n * sizeof *kq);
	S = malloc((q ? q * q : 1) * sizeof *S);
	W = malloc((q ? q * q : 1) * sizeof *W);
	ev = malloc((q ? q : 1) * sizeof *ev);
	if (!xr || !s->Crow || !kq || !S || !W || !ev) {
		free(xr);
		free(kq);
		free(S);
		free(W);
		free(ev);
		return oom(e);
	}
	for (r = 0; r < s->nyd; r++) {
		double *cr = s->Crow + r * nc;
		if (xr[r] == (size_t)-1) {
			j = (size_t)s->rowy[r];
			memcpy(cr, s->Sy + j * n, n * sizeof *cr);
			continue;
		}
		a = xr[r];
		for (j = 0; j < n; j++)
			kq[a * n + j] = grf_kernel_factor(&s->k, 1, (s->rowy[r] -
			    (double)j) * s->ldy, NULL);
		for (c = 0; c < n; c++) {   /* eigenpair c */
			double t = 0;
			if (!(lam[c] > ROW_EIG_CUT * lmax))
				continue;
			for (j = 0; j < n; j++)
				t += Q[j + c * n] * kq[a * n + j];
			t /= sqrt(lam[c]);
			for (j = 0; j < n; j++)
				cr[j] += Q[j + c * n] * t;
		}
		/* Sy B_a^T against k_qy */
		for (j = 0; j < n; j++) {
			double t = 0;
			for (c = 0; c < n; c++)
				t += s->Sy[j * n + c] * cr[c];
			err = fmax(err, fabs(t - kq[a * n + j]));
		}
	}
	if (q) {
		/* K_qq - B B^T, its square root into the extra columns */
		size_t ra[FFT_SEP_MAX_NY], k2;
		for (r = 0; r < s->nyd; r++)
			if (xr[r] != (size_t)-1)
				ra[xr[r]] = r;
		for (a = 0; a < q; a++)
			for (b = 0; b < q; b++) {
				const double *ca = s->Crow + ra[a] * nc;
				const double *cb = s->Crow + ra[b] * nc;
				double t = grf_kernel_factor(&s->k, 1,
				    (s->rowy[ra[a]] - s->rowy[ra[b]]) * s->ldy,
				    NULL);
				for (c = 0; c < n; c++)
					t -= ca[c] * cb[c];
				S[a + b * q] = t;
			}
		memcpy(W, S, q * q * sizeof *W);
		if (LAPACKE_dsyevd(LAPACK_COL_MAJOR, 'V', 'L', (lapack_int)q,
		    W, (lapack_int)q, ev) != 0) {
			free(xr);
			free(kq);
			free(S);
			free(W);
			free(ev);
			return rq_err_set(e, RQ_ECOMPUTE, "the data rows' "
			    "residual cross-track covariance could not be "
			    "diagonalised");
		}
		for (k2 = 0; k2 < q; k2++)
			ev[k2] = ev[k2] > 0 ? sqrt(ev[k2]) : 0;
		for (a = 0; a < q; a++)
			for (b = 0; b < q; b++) {
				double t = 0;
				for (k2 = 0; k2 < q; k2++)
					t += W[a + k2 * q] * ev[k2] * W[b + k2 *
					    q];
				s->Crow[ra[a] * nc + n + b] = t;
			}
		/* the rows' joint covariance against K_qq */
		for (a = 0; a < q; a++)
			for (b = 0; b < q; b++) {
				double t = 0;
				for (c = n; c < nc; c++)
					t += s->Crow[ra[a] * nc + c] *
					    s->Crow[ra[b] * nc + c];
				err = fmax(err, fabs(t - S[a + b * q]));
			}
	}
	s->err_rows = err;
	free(xr);
	free(kq);
	free(S);
	free(W);
	free(ev);
	return RQ_OK;
}

/* Twiddles e^(2 pi i k t / m) are advanced by a rotation and recomputed
 * from the angle every TWIDDLE_SYNC steps (the rotation's round-off
 * grows by ~1e-16 per step). */
#define TWIDDLE_SYNC 32

static void
twiddle(double t, size_t k, size_t m, double *c, double *sn)
{
	double a = 2 * M_PI * fmod((double)k * t, (double)m) / (double)m;

	*c = cos(a);
	*sn = sin(a);
}

/* The real trigonometric interpolant at t (cells) of a line of m points
 * from its spectrum G (re, im pairs), already scaled so that the inverse
 * transform gives the line.  full = 0: the half spectrum G[0 .. m/2] of
 * a real line, G_0 + 2 sum_k Re(G_k e^(2 pi i k t/m)) + Re G_(m/2)
 * cos(pi t); full = 1: a whole complex line G[0 .. m-1] (a 2-D spectrum
 * folded over y), Re sum_k G_k e^(2 pi i k' t/m), k' = k - m above m/2,
 * the Nyquist term with cos(pi t). */
static double
line_eval(const double *G, size_t m, double t, int full)
{
	double v = G[0], c = 1, sn = 0, c1, s1;
	size_t k;

	if (m < 2)
		return v;
	t = fmod(t, (double)m);
	twiddle(t, 1, m, &c1, &s1);
	for (k = 1; 2 * k < m; k++) {
		const double *p = G + 2 * k, *q = G + 2 * (m - k);
		if (k % TWIDDLE_SYNC == 0)
			twiddle(t, k, m, &c, &sn);
		else {
			double cn = c * c1 - sn * s1;
			sn = sn * c1 + c * s1;
			c = cn;
		}
		/* Re(p e^(i a)) + Re(q e^(-i a)); the real line's q = conj p */
		v += full ? (p[0] + q[0]) * c - (p[1] - q[1]) * sn :
		    2 * (p[0] * c - p[1] * sn);
	}
	if (m % 2 == 0)
		v += G[m] * cos(M_PI * t);
	return v;
}

/* A kernel Markov along x: ou (a product of exponentials, any
 * dimension) and, on a profile, matern12 (the same exponential). */
static int
markov_x(const grf_sampler *s)
{
	return s->k.kind == GRF_OU || (s->dim == 1 && s->k.kind == GRF_M12);
}

/* The unit-variance kernel along x at lag u (markov_x kernels). */
static double
bridge_k(const grf_sampler *s, double u)
{
	double zero = 0;

	if (s->dim == 1)
		return grf_kernel_eval(&s->k, &u, &zero, NULL) / s->k.sigma2;
	return grf_kernel_factor(&s->k, 0, u, NULL);
}

/* The x bridge (s->bridge).  For a kernel Markov along x the field at
 * a datum (x, y_r) given the whole lattice (the grid's rows and the
 * data's rows at the lattice's x) is, exactly, its kriging from the two
 * nodes a = x_j, b = x_(j+1) of its own row around it: weights w = K2^-1
 * k(x), K2 = [1 rho; rho 1], rho = k(h), k(x) = (k(x - a), k(b - x));
 * the residuals are independent between cells (the Markov property)
 * and within a cell have covariance sigma2 k_y(y_r - y_r')
 * (k(x - x') - k(x)^T K2^-1 k(x')) (for a separable kernel the whole
 * lattice's weights are the tensor product of the axes'; on a row of
 * the lattice, y's are delta).  setup_bridge computes the weights and,
 * per cell, a factor F of that covariance (its eigenpairs, negative
 * round-off taken as 0); draw_fft adds F xi, xi_i from GRF_NOISE_BRIDGE
 * + i.  Cost O(n) weights and O(sum sz^3) factors at set-up, O(n mx)
 * (two lattice values per datum from the row's spectrum) and O(sum
 * sz^2) per realization. */
static int
setup_bridge(grf_sampler *s, rq_err *e)
{
	size_t n = s->n, i, a, b, k, nf = 0, maxsz = 0;
	double h = s->ldx, rho = bridge_k(s, h), det = 1 - rho * rho;
	double *C = NULL, *ev = NULL;
	size_t *key = NULL;
	int rc = RQ_OK;

	s->bj = malloc(n * sizeof *s->bj);
	s->bw = malloc(2 * n * sizeof *s->bw);
	s->bperm = malloc(n * sizeof *s->bperm);
	s->bstart = malloc((n + 1) * sizeof *s->bstart);
	s->bfoff = malloc((n + 1) * sizeof *s->bfoff);
	key = malloc(n * sizeof *key);
	if (!s->bj || !s->bw || !s->bperm || !s->bstart || !s->bfoff || !key) {
		free(key);
		return oom(e);
	}
	if (!(det > 0)) {
		free(key);
		return rq_err_set(e, RQ_ECOMPUTE, "fft: the lattice's neighbour "
		    "correlation %.17g along x leaves no bridge", rho);
	}
	for (i = 0; i < n; i++) {
		double t = s->tx[i], j = floor(t), fr = t - j;
		double ka, kb;
		s->bj[i] = (size_t)j;
		if (fr == 0) {     /* on a node: the node itself */
			s->bw[2 * i] = 1;
			s->bw[2 * i + 1] = 0;
			key[i] = (size_t)-1;
			continue;
		}
		ka = bridge_k(s, fr * h);
		kb = bridge_k(s, (1 - fr) * h);
		s->bw[2 * i] = (ka - rho * kb) / det;
		s->bw[2 * i + 1] = (kb - rho * ka) / det;
		key[i] = s->bj[i];
	}
	/* the data between nodes, grouped by cell (stable: by datum within) */
	for (i = 0, k = 0; i < n; i++)
		if (key[i] != (size_t)-1)
			s->bperm[k++] = i;
	for (a = 1; a < k; a++) {      /* insertion sort by cell, stable */
		size_t v = s->bperm[a];
		for (b = a; b > 0 && key[s->bperm[b - 1]] > key[v]; b--)
			s->bperm[b] = s->bperm[b - 1];
		s->bperm[b] = v;
	}
	s->nblk = 0;
	for (a = 0; a < k; a = b) {
		for (b = a + 1; b < k && key[s->bperm[b]] == key[s->bperm[a]];
		    b++)
			;
		s->bstart[s->nblk] = a;
		s->bfoff[s->nblk] = nf;
		nf += (b - a) * (b - a);
		if (b - a > maxsz)
			maxsz = b - a;
		s->nblk++;
	}
	s->bstart[s->nblk] = k;
	s->bfac = malloc((nf ? nf : 1) * sizeof *s->bfac);
	C = malloc((maxsz ? maxsz * maxsz : 1) * sizeof *C);
	ev = malloc((maxsz ? maxsz : 1) * sizeof *ev);
	if (!s->bfac || !C || !ev) {
		rc = oom(e);
		goto out;
	}
	for (k = 0; k < s->nblk; k++) {
		size_t p0 = s->bstart[k], sz = s->bstart[k + 1] - p0, c;
		double *F = s->bfac + s->bfoff[k];
		for (a = 0; a < sz; a++)
			for (b = 0; b <= a; b++) {
				size_t u = s->bperm[p0 + a], v = s->bperm[p0 + b];
				double fu = s->tx[u] - floor(s->tx[u]);
				double fv = s->tx[v] - floor(s->tx[v]);
				double ku[2] = { bridge_k(s, fu * h),
				    bridge_k(s, (1 - fu) * h) };
				/* k(u - v) - ku^T K2^-1 kv, K2^-1 kv = w_v */
				double cx = bridge_k(s, (fu - fv) * h) -
				    ku[0] * s->bw[2 * v] - ku[1] * s->bw[2 * v + 1];
				double ky = s->dim == 2 ? grf_kernel_factor(&s->k,
				    1, (s->rowy[s->drow[u]] - s->rowy[s->drow[v]]) *
				    s->ldy, NULL) : 1;
				C[a + b * sz] = C[b + a * sz] = s->k.sigma2 * ky *
				    cx;
			}
		if (LAPACKE_dsyevd(LAPACK_COL_MAJOR, 'V', 'L', (lapack_int)sz, C,
		    (lapack_int)sz, ev) != 0) {
			rc = rq_err_set(e, RQ_ECOMPUTE, "fft: a bridge's "
			    "covariance could not be diagonalised");
			goto out;
		}
		for (c = 0; c < sz; c++) {
			double r = ev[c] > 0 ? sqrt(ev[c]) : 0;
			for (a = 0; a < sz; a++)
				F[a + c * sz] = C[a + c * sz] * r;
		}
	}
out:
	free(key);
	free(C);
	free(ev);
	return rc;
}

/* The bridge at datum i from its row's spectrum G (off_data). */
static double
bridge_eval(const grf_sampler *s, const double *G, size_t i, int full)
{
	double j = (double)s->bj[i];
	double v = s->bw[2 * i] * line_eval(G, s->mx, j, full);

	if (s->bw[2 * i + 1] != 0)
		v += s->bw[2 * i + 1] * line_eval(G, s->mx, j + 1, full);
	return v;
}

/* zd += the bridges' residuals, cell by cell (setup_bridge). */
static void
bridge_noise(const grf_sampler *s, double *zd, uint64_t seed, uint64_t index)
{
	size_t k, a, b;

	for (k = 0; k < s->nblk; k++) {
		size_t p0 = s->bstart[k], sz = s->bstart[k + 1] - p0;
		const double *F = s->bfac + s->bfoff[k];
		for (b = 0; b < sz; b++) {
			double xi = rng_normal_at(seed, index, GRF_NOISE_BRIDGE +
			    s->bperm[p0 + b]);
			for (a = 0; a < sz; a++)
				zd[s->bperm[p0 + a]] += F[a + b * sz] * xi;
		}
	}
}

/* The prior draw at the data from the scaled spectrum C (before the
 * inverse transform) into zd: per data row, the row's spectrum along x
 * (sep: the rows' combination of the columns; 2-D: folded over y at
 * the row's y), then the interpolant at each datum's x.  Cost O(nyd M
 * + n mx). */
static void
off_data(const grf_sampler *s, const fftw_complex *C, double *G, double *zd)
{
	size_t r, i, c, k, mx = s->mx;
	const double *Cd = (const double *)C;

	for (r = 0; r < s->nyd; r++) {
		if (s->sep) {
			const double *cr = s->Crow + r * s->ncol;
			memset(G, 0, 2 * s->crows * sizeof *G);
			for (c = 0; c < s->ncol; c++) {
				const double *col = Cd + 2 * c * s->crows;
				double w = cr[c];
				if (w == 0)
					continue;
				for (k = 0; k < 2 * s->crows; k++)
					G[k] += w * col[k];
			}
		} else if (s->my == 1) {
			G = (double *)Cd;  /* the 1-D half spectrum itself */
		} else {
			/* fold over y: w_ky psi_ky(ty), ky = 0 .. my/2 */
			size_t my = s->my, mh = s->mh, ky;
			double ty = fmod(s->rowy[r], (double)my), cy, sy;
			memset(G, 0, 2 * mx * sizeof *G);
			for (ky = 0; ky < mh; ky++) {
				double wr, wi;
				if (ky == 0) {
					wr = 1;
					wi = 0;
				} else if (2 * ky == my) {
					wr = cos(M_PI * ty);
					wi = 0;
				} else {
					twiddle(ty, ky, my, &cy, &sy);
					wr = 2 * cy;
					wi = 2 * sy;
				}
				for (k = 0; k < mx; k++) {
					const double *p = Cd + 2 * (k * mh + ky);
					G[2 * k] += p[0] * wr - p[1] * wi;
					G[2 * k + 1] += p[0] * wi + p[1] * wr;
				}
			}
		}
		for (i = 0; i < s->n; i++)
			if (s->drow[i] == r)
				zd[i] = s->bridge ? bridge_eval(s, G, i, !s->sep &&
				    s->my > 1) : line_eval(G, mx, s->tx[i], !s->sep &&
				    s->my > 1);
	}
}

/* The extra noise columns of a sep plan with off-lattice data rows:
 * column my + j, x-node ix, takes GRF_NOISE_ROWS + j mx + ix. */
static void
off_noise(const grf_sampler *s, double *R, uint64_t seed, uint64_t index)
{
	size_t j;

	for (j = 0; j < s->q; j++)
		rng_normal_fill(seed, index, GRF_NOISE_ROWS + (uint64_t)j *
		    s->mx, s->mx, R + (s->my + j) * s->ldr);
}

/* f += K_GD b at the grid nodes, exactly: for each datum the sum over
 * the nodes within the kernel's reach (s->kreach, beyond which it is
 * below s->ktol sigma2); tmp holds nx + ny doubles.  Cost O(n Lx Ly)
 * (separable kernels: O(n (Lx + Ly)) exponentials). */
static void
krige_direct(const grf_sampler *s, const double *b, double *f, double *tmp)
{
	size_t i, ix, iy, ny = s->dim == 2 ? s->g.ny : 1;
	int sep = grf_kernel_separable(s->k.kind);
	double *fx = tmp, *fy = tmp + s->g.nx;

	for (i = 0; i < s->n; i++) {
		const double *xi = s->xd + i * s->dim;
		long a0, a1, b0 = 0, b1 = 0;
		a0 = (long)ceil((xi[0] - s->kreach[0] - s->g.x0) / s->g.dx);
		a1 = (long)floor((xi[0] + s->kreach[0] - s->g.x0) / s->g.dx);
		if (a0 < 0)
			a0 = 0;
		if (a1 > (long)s->g.nx - 1)
			a1 = (long)s->g.nx - 1;
		if (s->dim == 2) {
			b0 = (long)ceil((xi[1] - s->kreach[1] - s->g.y0) /
			    s->g.dy);
			b1 = (long)floor((xi[1] + s->kreach[1] - s->g.y0) /
			    s->g.dy);
			if (b0 < 0)
				b0 = 0;
			if (b1 > (long)ny - 1)
				b1 = (long)ny - 1;
		}
		if (a0 > a1 || b0 > b1 || b[i] == 0)
			continue;
		if (sep) {
			double w = s->k.sigma2 * b[i];
			for (ix = (size_t)a0; ix <= (size_t)a1; ix++)
				fx[ix] = w * grf_kernel_factor(&s->k, 0, s->g.x0 +
				    (double)ix * s->g.dx - xi[0], NULL);
			for (iy = (size_t)b0; iy <= (size_t)b1; iy++)
				fy[iy] = s->dim == 2 ? grf_kernel_factor(&s->k, 1,
				    s->g.y0 + (double)iy * s->g.dy - xi[1],
				    NULL) : 1;
			for (ix = (size_t)a0; ix <= (size_t)a1; ix++) {
				double *row = f + ix * ny, v = fx[ix];
				for (iy = (size_t)b0; iy <= (size_t)b1; iy++)
					row[iy] += v * fy[iy];
			}
		} else {
			double x[GRF_MAX_DIM];
			for (ix = (size_t)a0; ix <= (size_t)a1; ix++) {
				double *row = f + ix * ny;
				x[0] = s->g.x0 + (double)ix * s->g.dx;
				for (iy = (size_t)b0; iy <= (size_t)b1; iy++) {
					if (s->dim == 2)
						x[1] = s->g.y0 + (double)iy *
						    s->g.dy;
					row[iy] += b[i] * grf_kernel_eval(&s->k, x,
					    xi, NULL);
				}
			}
		}
	}
}

/* The reach of krige_direct: the tolerance KRIG_TAIL_TOL, or smaller
 * when the weights alpha are large, so that the mean's truncation
 * ktol sigma2 sum |alpha| stays below GRF_COND_TOL sigma / 10; the
 * distance per axis at which the kernel (the other axis at lag 0, an
 * upper bound off it: the families decrease in each |u_d|) falls below
 * it. */
#define KRIG_TAIL_TOL 1e-30
static void
setup_reach(grf_sampler *s)
{
	double sa = 0, sig = sqrt(s->k.sigma2);
	size_t i;
	int d;

	for (i = 0; i < s->n; i++)
		sa += fabs(s->alpha[i]);
	s->ktol = KRIG_TAIL_TOL;
	if (sa * sig * s->ktol > GRF_COND_TOL / 10)
		s->ktol = GRF_COND_TOL / 10 / (sa * sig);
	if (s->ktol < 1e-300)
		s->ktol = 1e-300;
	for (d = 0; d < s->dim; d++) {
		double h = d ? s->g.dy : s->g.dx;
		size_t nG = d ? s->g.ny : s->g.nx, L;
		/* the data may lie beyond the grid: any lag up to the span */
		double span = (double)nG * h;
		for (i = 0; i < s->n; i++) {
			double o0 = d ? s->g.y0 : s->g.x0, u = s->xd[i * s->dim +
			    d] - o0;
			span = fmax(span, fmax(fabs(u), fabs(u - (double)(nG -
			    1) * h)));
		}
		L = reach_at(&s->k, d, h, s->ktol, (size_t)(span / h)
		    + 2);
		s->kreach[d] = (double)(L + 1) * h;
	}
	s->mean_err = s->ktol * s->k.sigma2 * sa / sig;
}

/* ---------------------------------------------------------------- */
/* fft xf: a cross-track circle per x frequency (grf_sample.h).
 *
 * With the lattice embedded along x in a circle of mx (as for the other
 * embeddings: n + reach, or 2 (n - 1) grown), the covariance's x
 * transform at y-lag j, t_k(j) = sum_i c(i, j) cos(2 pi k i / mx), is
 * the covariance along y of x frequency k's component, and frequencies
 * 0 .. mx/2 are independent: each can be embedded along y in a circle
 * of its own.  For the Matern family t_k is, up to the lattice's
 * aliases, a Matern of smoothness nu + 1/2 in y whose inverse range
 * sqrt(a^2 + w_k^2) grows with the frequency w_k (the spectral density
 * (a^2 + w_x^2 + w_y^2)^-(nu + 1) at fixed w_x), so positive and
 * decreasing in j: where it falls below XF_TAIL_TOL t_0(0) within R_k
 * lags, the truncated circle of cny + R_k nodes is exact to that
 * (Dietrich & Newsam's minimal embedding, per frequency); else the
 * classic 2 (cny - 1), grown by EMBED_GROW until non-negative definite.
 * On a long road most frequencies need cny + a few tens; the 2-D
 * embedding gives every one the circle of the worst (k = 0).  The noise
 * stays on the nodes (the cny lattice rows, transformed along x); the
 * rest of a circle is noise drawn in the frequency domain, with the law
 * of the x transform of white noise (independent real and imaginary
 * parts of variance mx / 2; real of variance mx at k = 0 and mx/2). */

/* Relative tolerance of a circle's truncation: t_k(j) below it times
 * t_0(0) is taken as 0; the field's covariance then moves by at most
 * XF_TAIL_TOL t_0(0) (the mean over k of the dropped t_k), t_0(0) =
 * sum_i c(i, 0) a few times ell_x / dx sigma2: within round-off of the
 * transforms. */
#define XF_TAIL_TOL EMBED_TAIL_TOL
/* Circles transformed together (one FFTW plan over the block), and lags
 * computed together (one plan of DCTs along x). */
#define XF_BLOCK 32
#define XF_LAGS 8
#define XF_UNSET ((size_t)-1)
/* The lag table of the frequencies whose circle must grow is kept below
 * this many times the first one (hx x 2 cny): a kernel much longer than
 * the road is wide would otherwise ask for lags without end. */
#define XF_TABLE_MAX 4.0

/* Smallest 7-smooth length >= want that is a multiple of 4 (so every
 * circle of a block starts 64-byte aligned, as FFTW's plans on them
 * assume). */
static size_t
ycirc_size(size_t want)
{
	return smooth_size(want, 4);
}

/* The lags t_k(j), j0 <= j < j1 (j0, j1 multiples of XF_LAGS), of x
 * frequencies k < kmax into T[k ld + j]: XF_LAGS columns c(i, j) at a
 * time (i <= ilim; 0 beyond, where the kernel is below EMBED_TAIL_TOL
 * sigma2, and for j > Ry), then their DCT-I along x (plan p on cols,
 * hx x XF_LAGS; none when hx = 1). */
static void
xf_lags(const grf_sampler *s, size_t hx, size_t ilim, size_t Ry,
    fftw_plan p, double *cols, size_t j0, size_t j1, size_t kmax,
    double *T, size_t ld)
{
	double x0[GRF_MAX_DIM] = { 0 }, x[GRF_MAX_DIM] = { 0 };
	size_t j, b, i, k;

	for (j = j0; j < j1; j += XF_LAGS) {
		for (b = 0; b < XF_LAGS; b++) {
			double *c = cols + b * hx;
			memset(c, 0, hx * sizeof *c);
			if (j + b > Ry)
				continue;
			x[1] = (double)(j + b) * s->ldy;
			for (i = 0; i <= ilim; i++) {
				x[0] = (double)i * s->ldx;
				c[i] = grf_kernel_eval(&s->k, x, x0, NULL);
			}
		}
		if (p)
			fftw_execute(p);
		for (k = 0; k < kmax; k++)
			for (b = 0; b < XF_LAGS; b++)
				T[k * ld + j + b] = cols[b * hx + k];
	}
}

/* A DCT-I plan of length h on buf (a small cache: the circles share a
 * handful of lengths). */
typedef struct dct_cache {
	size_t n, h[64];
	fftw_plan p[64];
	double *buf;
} dct_cache;

static fftw_plan
dct_plan(dct_cache *dc, size_t h)
{
	fftw_r2r_kind kind = FFTW_REDFT00;
	size_t i;

	for (i = 0; i < dc->n; i++)
		if (dc->h[i] == h)
			return dc->p[i];
	if (dc->n == 64) {   /* full: drop the oldest */
		fftw_destroy_plan(dc->p[0]);
		memmove(dc->h, dc->h + 1, 63 * sizeof *dc->h);
		memmove(dc->p, dc->p + 1, 63 * sizeof *dc->p);
		dc->n--;
	}
	dc->h[dc->n] = h;
	dc->p[dc->n] = fftw_plan_r2r_1d((int)h, dc->buf, dc->buf, kind,
	    FFTW_ESTIMATE);
	return dc->p[dc->n++];
}

static void
dct_cache_free(dct_cache *dc)
{
	size_t i;

	for (i = 0; i < dc->n; i++)
		fftw_destroy_plan(dc->p[i]);
	fftw_free(dc->buf);
}

/* The eigenvalues of a circle of my (>= 4) from lags t (t[j] for j <=
 * my/2, those beyond R taken as 0): c(j) = t(min(j, my - j)), its DFT
 * as a DCT-I of my/2 + 1, left in dc->buf.  Returns the smallest. */
static double
xf_eig(dct_cache *dc, const double *t, size_t R, size_t my)
{
	size_t h = my / 2 + 1, j;
	fftw_plan p = dct_plan(dc, h);
	double m;

	for (j = 0; j < h; j++)
		dc->buf[j] = j <= R ? t[j] : 0;
	fftw_execute(p);
	m = dc->buf[0];
	for (j = 1; j < h; j++)
		if (dc->buf[j] < m)
			m = dc->buf[j];
	return m;
}

static void
xf_free(grf_sampler *s)
{
	size_t i;

	for (i = 0; s->yc && i < s->nyc; i++) {
		fftw_destroy_plan(s->yc[i].f1);
		fftw_destroy_plan(s->yc[i].b1);
		fftw_destroy_plan(s->yc[i].fB);
		fftw_destroy_plan(s->yc[i].bB);
	}
	free(s->yc);
	free(s->kyc);
	free(s->soff);
	fftw_free(s->sqk);
	s->yc = NULL;
	s->kyc = NULL;
	s->soff = NULL;
	s->sqk = NULL;
	s->nyc = 0;
}

/* Bytes of an xf plan on a circle of mx along x, circles of at most ymax
 * (the set-up's lag table of hx x 2 cny included). */
static double
xf_mem(const grf_sampler *s, size_t mx, size_t ymax)
{
	double hx = (double)(mx / 2 + 1), cny = (double)s->cny;
	int T = s->o.threads > 1 ? s->o.threads : 1;
	double wsb = 2 * hx * cny * 8 + (double)s->nf * 8 + (double)s->n * 8 +
	    XF_BLOCK * (double)ymax * 16 + NOISE_BLOCK * cny * 8;
	double spec = hx * ((double)ymax / 2 + 1) * 8 + hx * 10;

	if (T > 1)
		wsb += (double)s->g.nx * (double)s->g.ny * 4;
	return spec + (double)s->n * (double)s->n * 8 + T * wsb + hx * (2 * cny)
	    * 8;
}

/* Chooses each x frequency's circle for an x circle of mx (xtrunc: mx is
 * cnx + the reach Lx, the kernel 0 beyond Lx along x), fills s->yc, kyc,
 * soff, sqk (sqrt(lambda) / (mx my), clipped at 0), ymin, ymax, ymean,
 * clipped, lam_min; *bad = the frequencies with no non-negative definite
 * circle (their largest tried is kept, clipped). */
static int
xf_circles(grf_sampler *s, size_t mx, int xtrunc, size_t Lx, size_t *bad,
    rq_err *e)
{
	size_t hx = mx > 1 ? mx / 2 + 1 : 1, cny = s->cny, k, j, step;
	size_t ilim = xtrunc && Lx < hx - 1 ? Lx : hx - 1, Ry, J0, J1 = 0, K = 0;
	size_t g, gmax = 0, nunset = hx, *R = NULL, *my = NULL, *scan = NULL;
	size_t nsq = 0, mh;
	unsigned char *tried = NULL;
	double *T0 = NULL, *T1 = NULL, *cols = NULL, ttol, lmax = 0, neg = 0;
	double tot = 0, lmin = 0, ysum = 0;
	fftw_plan p = NULL;
	fftw_r2r_kind kinds[1] = { FFTW_REDFT00 };
	dct_cache dc = { 0 };
	int rc = RQ_OK, n1 = (int)hx;

	xf_free(s);
	Ry = kernel_reach(s, 1, REACH_MAX);
	g = ycirc_size(2 * (cny - 1));
	J0 = (g / 2 + 1 + XF_LAGS - 1) / XF_LAGS * XF_LAGS;
	R = malloc(hx * sizeof *R);
	my = malloc(hx * sizeof *my);
	scan = malloc(hx * sizeof *scan);
	tried = calloc(hx, 1);
	T0 = malloc(hx * J0 * sizeof *T0);
	cols = fftw_malloc(hx * XF_LAGS * sizeof *cols);
	/* a circle's half: g/2 + 1 of the classic ones tried (they stop
	 * beyond 2 (Ry + 2), about, or at the table's cap) and cny + R / 2
	 * + 1 of the truncated ones (R <= Ry + 1) */
	dc.buf = fftw_malloc(2 * (cny + Ry + 64) * sizeof *dc.buf);
	if (!R || !my || !scan || !tried || !T0 || !cols || !dc.buf) {
		rc = oom(e);
		goto out;
	}
	if (hx > 1 && !(p = fftw_plan_many_r2r(1, &n1, XF_LAGS, cols, NULL, 1,
	    n1, cols, NULL, 1, n1, kinds, FFTW_ESTIMATE))) {
		rc = rq_err_set(e, RQ_ECOMPUTE, "FFTW could not plan a DCT of %zu",
		    hx);
		goto out;
	}
	xf_lags(s, hx, ilim, Ry, p, cols, 0, J0, hx, T0, J0);
	ttol = XF_TAIL_TOL * T0[0];
	for (k = 0; k < hx; k++) {
		R[k] = XF_UNSET;
		my[k] = 0;
		scan[k] = 1;
	}
	for (step = 0; nunset > 0; step++) {
		size_t need, Jn;
		if (step > 0)
			g = ycirc_size((size_t)ceil(2.0 * (double)(cny - 1) *
			    pow(EMBED_GROW, (double)step)));
		need = g / 2 + 1;
		if (need > Ry + 2)
			need = Ry + 2;
		if (need > J0 && need > J1) {
			/* more lags for the frequencies still open, all below K */
			double *Tn;
			if (K == 0)
				for (k = 0; k < hx; k++)
					if (!my[k])
						K = k + 1;
			Jn = (need + XF_LAGS - 1) / XF_LAGS * XF_LAGS;
			if ((double)K * (double)Jn > XF_TABLE_MAX * (double)hx *
			    (double)J0)
				break;      /* those still open stay so */
			if (!(Tn = malloc(K * Jn * sizeof *Tn))) {
				rc = oom(e);
				goto out;
			}
			for (k = 0; k < K; k++) {
				if (J1)
					memcpy(Tn + k * Jn, T1 + k * J1, J1 * sizeof
					    *Tn);
				else
					memcpy(Tn + k * Jn, T0 + k * J0, J0 * sizeof
					    *Tn);
			}
			xf_lags(s, hx, ilim, Ry, p, cols, J1 ? J1 : J0, Jn, K, Tn,
			    Jn);
			free(T1);
			T1 = Tn;
			J1 = Jn;
		}
		nunset = 0;
		for (k = 0; k < hx; k++) {
			const double *t;
			size_t avail, c, ntry;
			if (my[k])
				continue;
			t = k < K && J1 ? T1 + k * J1 : T0 + k * J0;
			avail = k < K && J1 ? J1 : J0;
			if (avail > Ry + 2)
				avail = Ry + 2;
			if (R[k] == XF_UNSET) {
				for (j = scan[k]; j < avail; j++)
					if (fabs(t[j]) < ttol) {
						R[k] = j - 1;
						break;
					}
				scan[k] = avail;
			}
			/* candidates: the truncated circle, then the classic */
			for (ntry = 0; ntry < 2 && !my[k]; ntry++) {
				if (ntry == 0) {
					if (R[k] == XF_UNSET || tried[k])
						continue;
					c = ycirc_size(cny + R[k]);
					if (c > g)
						continue;
					tried[k] = 1;
				} else
					c = g;
				if (c / 2 >= avail && R[k] == XF_UNSET)
					continue;   /* not reached: avail > g/2 */
				{
					double m = xf_eig(&dc, t, R[k], c);
					if (lmax == 0)
						lmax = dc.buf[0];
					if (m >= -EMBED_ROUNDOFF * lmax)
						my[k] = c;
				}
			}
			if (!my[k])
				nunset++;
		}
		gmax = g;
		if (step == EMBED_MAX_STEPS || need >= Ry + 2)
			break;
	}
	*bad = nunset;
	/* the spectrum: each frequency's circle (the open ones at the
	 * largest tried, clipped) */
	s->ymin = (size_t)-1;
	s->ymax = 0;
	for (k = 0; k < hx; k++) {
		if (!my[k])
			my[k] = gmax;   /* the largest tried */
		if (my[k] < s->ymin)
			s->ymin = my[k];
		if (my[k] > s->ymax)
			s->ymax = my[k];
		ysum += (double)my[k];
		nsq += my[k] / 2 + 1;
	}
	s->ymean = ysum / (double)hx;
	s->ypad = s->ymax - cny;
	s->kyc = malloc(hx * sizeof *s->kyc);
	s->soff = malloc(hx * sizeof *s->soff);
	s->sqk = fftw_malloc(nsq * sizeof *s->sqk);
	s->yc = calloc(256, sizeof *s->yc);
	if (!s->kyc || !s->soff || !s->sqk || !s->yc) {
		rc = oom(e);
		goto out;
	}
	nsq = 0;
	for (k = 0; k < hx; k++) {
		const double *t = k < K && J1 ? T1 + k * J1 : T0 + k * J0;
		double wk = (k == 0 || 2 * k == mx) ? 1 : 2, m;
		size_t c;
		for (c = 0; c < s->nyc && s->yc[c].my != my[k]; c++)
			;
		if (c == s->nyc) {
			if (s->nyc == 256) {
				rc = rq_err_set(e, RQ_ECOMPUTE, "fft: more than 256 "
				    "cross-track circle lengths");
				goto out;
			}
			s->yc[s->nyc++].my = my[k];
		}
		s->kyc[k] = (unsigned char)c;
		s->soff[k] = nsq;
		m = xf_eig(&dc, t, R[k], my[k]);
		mh = my[k] / 2 + 1;
		if (m / lmax < lmin)
			lmin = m / lmax;
		for (j = 0; j < mh; j++) {
			double l = dc.buf[j], w = wk * ((j == 0 || 2 * j ==
			    my[k]) ? 1 : 2);
			tot += w * fabs(l);
			if (l < 0)
				neg += w * -l;
			s->sqk[nsq + j] = l > 0 ? sqrt(l) / ((double)mx *
			    (double)my[k]) : 0;
		}
		nsq += mh;
	}
	s->lam_min = lmin;
	s->clipped = lmin < -EMBED_ROUNDOFF ? neg / tot : 0;
	s->xf_bound = ttol / s->k.sigma2;
out:
	if (p)
		fftw_destroy_plan(p);
	dct_cache_free(&dc);
	fftw_free(cols);
	free(T0);
	free(T1);
	free(R);
	free(my);
	free(scan);
	free(tried);
	return rc;
}

/* The xf embedding (s->xf): the x circle (growing it, when it is the
 * classic 2 (cnx - 1) and some frequency finds no non-negative definite
 * circle), the circles, the plans.  Returns RQ_OK, 1 when some
 * frequency stays indefinite (and !approx), or an error. */
static int
setup_xf(grf_sampler *s, const long *di, const long *dj, rq_err *e)
{
	size_t Lx = kernel_reach(s, 0, s->cnx), mx, bad = 0, i, c;
	double grow = 1;
	int rc, step, xtrunc;
	double *R;
	fftw_complex *Y;

	for (step = 0;; step++) {
		mx = axis_len(s->cnx, Lx, grow);
		xtrunc = s->cnx > 1 && grow == 1 && s->cnx + Lx < 2 * (s->cnx -
		    1);
		if (s->o.max_mem > 0 && xf_mem(s, mx, 2 * s->cny) >
		    s->o.max_mem) {
			if (step == 0) {
				char ref[96] = "";
				if (s->rx > 1 || s->ry > 1)
					snprintf(ref, sizeof ref, " (the lattice "
					    "refined %s for the data)", s->rstr);
				s->mem = xf_mem(s, mx, 2 * s->cny);
				return rq_err_set(e, RQ_ENOMEM, "fft: the padded "
				    "grid %zu x %zu%s needs about %.0f MiB, more "
				    "than the limit of %.0f MiB (--max-mem)", mx,
				    s->cny, ref, s->mem / MIB, s->o.max_mem /
				    MIB);
			}
			s->mem_bound = 1;
			break;
		}
		if ((rc = xf_circles(s, mx, xtrunc, Lx, &bad, e)))
			return rc;
		s->mx = mx;
		s->steps = step;
		if (!bad || xtrunc || step == EMBED_MAX_STEPS)
			break;
		grow *= EMBED_GROW;
	}
	if (s->clipped > 0 && !s->o.approx) {
		s->my = s->ymax;
		return 1;
	}
	mx = s->mx;
	s->my = s->cny;           /* the lattice rows: noise_row's length */
	s->hx = mx / 2 + 1;
	s->mh = 1;
	s->crows = s->hx;
	s->ccols = s->cny;
	s->ncol = s->cny;
	s->Mnorm = (double)mx;
	s->ldr = 2 * s->crows;
	s->nR = s->ldr * s->cny;
	s->mem = xf_mem(s, mx, s->ymax);
	if (s->ymin == s->ymax)
		snprintf(s->estr, sizeof s->estr, "%zu x %zu", mx, s->ymax);
	else
		snprintf(s->estr, sizeof s->estr, "%zu x %zu..%zu (a cross-track "
		    "circle per x frequency, mean %.0f)", mx, s->ymin, s->ymax,
		    s->ymean);
	if (s->n && !s->off) {
		s->dnode = malloc(s->n * sizeof *s->dnode);
		if (!s->dnode)
			return oom(e);
		for (i = 0; i < s->n; i++)
			s->dnode[i] = (size_t)dj[i] * s->ldr + (size_t)di[i];
	}
	R = fftw_malloc(s->nR * sizeof *R);
	Y = fftw_malloc(XF_BLOCK * s->ymax * sizeof *Y);
	if (!R || !Y) {
		fftw_free(R);
		fftw_free(Y);
		return oom(e);
	}
	{
		int n0 = (int)mx;
		fftw_complex *C = (fftw_complex *)R;
		s->fwd = fftw_plan_many_dft_r2c(1, &n0, (int)s->cny, R, NULL, 1,
		    (int)s->ldr, C, NULL, 1, (int)s->crows, FFTW_ESTIMATE);
		s->bwd = fftw_plan_many_dft_c2r(1, &n0, (int)s->cny, C, NULL, 1,
		    (int)s->crows, R, NULL, 1, (int)s->ldr, FFTW_ESTIMATE);
	}
	rc = s->fwd && s->bwd ? RQ_OK : -1;
	for (c = 0; c < s->nyc && rc == RQ_OK; c++) {
		struct ycirc *y = &s->yc[c];
		int n1 = (int)y->my;
		y->f1 = fftw_plan_dft_1d(n1, Y, Y, FFTW_FORWARD, FFTW_ESTIMATE);
		y->b1 = fftw_plan_dft_1d(n1, Y, Y, FFTW_BACKWARD, FFTW_ESTIMATE);
		y->fB = fftw_plan_many_dft(1, &n1, XF_BLOCK, Y, NULL, 1, n1, Y,
		    NULL, 1, n1, FFTW_FORWARD, FFTW_ESTIMATE);
		y->bB = fftw_plan_many_dft(1, &n1, XF_BLOCK, Y, NULL, 1, n1, Y,
		    NULL, 1, n1, FFTW_BACKWARD, FFTW_ESTIMATE);
		if (!y->f1 || !y->b1 || !y->fB || !y->bB)
			rc = -1;
	}
	fftw_free(R);
	fftw_free(Y);
	if (rc)
		return rq_err_set(e, RQ_ECOMPUTE, "FFTW could not plan the %zu x "
		    "%zu transforms", mx, s->ymax);
	return RQ_OK;
}

/* The cross-track step of an xf realization on the half spectrum C
 * (hx x cny, column layout C[iy crows + kx]): each x frequency's lattice
 * rows, padded to its circle (power 1: with the frequency-domain noise
 * of (seed, index); power 2: with zeros, a convolution), transformed,
 * scaled by sqrt(lambda) (power 1) or lambda (power 2), transformed
 * back, the lattice rows kept. */
static void
xf_apply(const grf_sampler *s, ws *w, int power, uint64_t seed,
    uint64_t index)
{
	fftw_complex *C = w->C, *Y = w->Y;
	size_t hx = s->crows, cny = s->cny, mx = s->mx, kx = 0;
	double sh = sqrt((double)mx / 2), s0 = sqrt((double)mx);

	while (kx < hx) {
		const struct ycirc *yc = &s->yc[s->kyc[kx]];
		size_t my = yc->my, np = my - cny, b = 1, kk, iy, ky;
		while (kx + b < hx && b < XF_BLOCK && s->kyc[kx + b] ==
		    s->kyc[kx])
			b++;
		for (iy = 0; iy < cny; iy++) {
			const double *src = (const double *)(C + iy * hx + kx);
			double *y = (double *)(Y + iy);
			for (kk = 0; kk < b; kk++) {
				y[2 * kk * my] = src[2 * kk];
				y[2 * kk * my + 1] = src[2 * kk + 1];
			}
		}
		for (kk = 0; kk < b; kk++) {
			double *p = (double *)(Y + kk * my + cny);
			size_t k = kx + kk, q;
			if (power == 2) {
				memset(p, 0, 2 * np * sizeof *p);
				continue;
			}
			rng_normal_fill(seed, index, GRF_NOISE_SPEC + 2 * k *
			    s->ypad, 2 * np, p);
			if (k == 0 || 2 * k == mx)
				for (q = 0; q < np; q++) {
					p[2 * q] *= s0;
					p[2 * q + 1] = 0;
				}
			else
				for (q = 0; q < 2 * np; q++)
					p[q] *= sh;
		}
		if (b == XF_BLOCK)
			fftw_execute_dft(yc->fB, Y, Y);
		else
			for (kk = 0; kk < b; kk++)
				fftw_execute_dft(yc->f1, Y + kk * my, Y + kk * my);
		for (kk = 0; kk < b; kk++) {
			const double *q = s->sqk + s->soff[kx + kk];
			double *y = (double *)(Y + kk * my);
			if (power == 1)
				for (ky = 0; ky < my; ky++) {
					double l = q[ky <= my / 2 ? ky : my - ky];
					y[2 * ky] *= l;
					y[2 * ky + 1] *= l;
				}
			else
				for (ky = 0; ky < my; ky++) {
					double l = q[ky <= my / 2 ? ky : my - ky];
					l *= l * (double)mx * (double)my;
					y[2 * ky] *= l;
					y[2 * ky + 1] *= l;
				}
		}
		if (b == XF_BLOCK)
			fftw_execute_dft(yc->bB, Y, Y);
		else
			for (kk = 0; kk < b; kk++)
				fftw_execute_dft(yc->b1, Y + kk * my, Y + kk * my);
		for (iy = 0; iy < cny; iy++) {
			double *dst = (double *)(C + iy * hx + kx);
			const double *y = (const double *)(Y + iy);
			for (kk = 0; kk < b; kk++) {
				dst[2 * kk] = y[2 * kk * my];
				dst[2 * kk + 1] = y[2 * kk * my + 1];
			}
		}
		kx += b;
	}
}

/* lk: the plan's bound (grf_lk_bound; 2 when above GRF_COND_TOL), its
 * memory, the direct kriging sum's reach, and the draw's kriging
 * correction K_GD b by FFT.  With b = alpha + b'
 * (b' = -(K_DD + nugget I)^-1 (f_D + eps), the realization's part), the
 * mean's part K_GD alpha is summed once, exactly (krige_direct), into
 * s->lkmean, and K_GD b' is K_LL W b' by spreading b' with the kriging
 * weights and one convolution with the embedding.  Its error E (entries
 * within beta sigma2, grf_lk_cross) leaves the mean exact and moves the
 * covariance by E A^-1 E^T alone (A = K_DD + nugget I; the cross terms
 * cancel, Cov(f_G, b') = -K_GD A^-1): at most beta^2 sigma2 n /
 * lambda_min(A), added to s->bound.  Taken when that is within
 * GRF_COND_TOL / 10 (lambda_min(A) at least the nugget and jitter, or
 * computed when they are too small, less round-off), else the direct
 * sum per realization. */
#define LK_LMIN_MAXN 4000   /* data_lmin's n at most (O(n^3)) */
static double
data_lmin(const grf_sampler *s)
{
	size_t n = s->n, i, j;
	double *Lc = calloc(n * n, sizeof *Lc), *A = malloc(n * n * sizeof *A);
	double w[1] = { 0 };
	lapack_int m = 0, sup[2];

	if (Lc && A) {
		for (j = 0; j < n; j++)     /* the factor's lower triangle */
			for (i = j; i < n; i++)
				Lc[i + j * n] = s->Ld[i + j * n];
		cblas_dsyrk(CblasColMajor, CblasLower, CblasNoTrans, (int)n,
		    (int)n, 1.0, Lc, (int)n, 0.0, A, (int)n);
		if (LAPACKE_dsyevr(LAPACK_COL_MAJOR, 'N', 'I', 'L',
		    (lapack_int)n, A, (lapack_int)n, 0, 0, 1, 1, 0, &m, w, NULL,
		    1, sup) != 0 || m != 1)
			w[0] = 0;
	}
	free(Lc);
	free(A);
	return w[0];
}

static int
setup_lk_plan(grf_sampler *s, rq_err *e)
{
	double lmin = s->m->nugget + s->jitter_d, beta = grf_lk_cross(s->lk);
	double eps = (double)s->n * 1e-15 * s->k.sigma2, e2, *tmp;

	s->bound = grf_lk_bound(s->lk);
	s->mem += grf_lk_mem(s->lk);
	setup_reach(s);
	if (s->bound > GRF_COND_TOL)
		return 2;
	/* A's smallest eigenvalue: the nugget and jitter bound it below;
	 * where that is too small (a nugget at its floor), A's own */
	if (beta * beta * s->k.sigma2 * (double)s->n > GRF_COND_TOL / 10 *
	    (lmin - eps) && s->n <= LK_LMIN_MAXN) {
		double l2 = data_lmin(s);
		if (l2 > lmin)
			lmin = l2;
	}
	lmin -= eps;   /* less the round-off */
	if (!(lmin > 0))
		return RQ_OK;
	e2 = beta * beta * s->k.sigma2 * (double)s->n / lmin;
	if (e2 > GRF_COND_TOL / 10)
		return RQ_OK;
	s->lkmean = calloc(s->nf, sizeof *s->lkmean);
	tmp = malloc((s->g.nx + s->g.ny) * sizeof *tmp);
	if (!s->lkmean || !tmp) {
		free(tmp);
		return oom(e);
	}
	krige_direct(s, s->alpha, s->lkmean, tmp);
	free(tmp);
	s->lkfft = 1;
	snprintf(s->lkstr + strlen(s->lkstr), sizeof s->lkstr -
	    strlen(s->lkstr), ", the correction by FFT");
	s->bound += e2;
	s->mem += (double)s->nf * 8;
	return RQ_OK;
}

/* Chooses the padding (growing it until the embedding is non-negative
 * definite), roots the spectrum, places the data and plans the FFTs.
 * Separable kernels on up to FFT_SEP_MAX_NY lateral nodes are embedded
 * along x alone (s->sep), their cross-track factor applied exactly by
 * its symmetric square root.  Returns RQ_OK, 1 when the embedding stays
 * indefinite (and !approx; the figures in s->clipped, s->lam_min), or an
 * error. */
static int
setup_fft(grf_sampler *s, const long *di, const long *dj, rq_err *e)
{
	size_t mx, my, i, j, M, cols;
	double ratio = 0, clip = 0, grow[2] = { 1, 1 }, tail[2] = { 0, 0 };
	int rc, step;
	double *R;
	fftw_complex *C;

	size_t Lx, Ly;

	s->sep = s->rows || (grf_kernel_separable(s->k.kind) && s->dim == 2 &&
	    s->cny > 1 && s->cny <= FFT_SEP_MAX_NY);
	/* the lattice's kriging reads the lattice draw itself: the circles
	 * per x frequency serve it as they serve data on the lattice */
	s->xf = !s->sep && s->dim == 2 && (!s->off || s->lk) && s->cny > 1;
	if (s->xf) {
		rc = setup_xf(s, di, dj, e);
		return rc == RQ_OK && s->lk ? setup_lk_plan(s, e) : rc;
	}
	/* an interpolated axis needs the reach even beyond the lattice */
	Lx = kernel_reach(s, 0, s->interp[0] ? REACH_MAX : s->cnx);
	Ly = s->dim == 2 ? kernel_reach(s, 1, s->interp[1] ? REACH_MAX :
	    s->cny) : 0;
	for (step = 0;; step++) {
		/* an interpolated axis: the kernel negligible at the wrap */
		mx = s->interp[0] ? axis_len_off(s->cnx, Lx, grow[0]) :
		    axis_len(s->cnx, Lx, grow[0]);
		my = s->interp[1] ? axis_len_off(s->cny, Ly, grow[1]) :
		    axis_len(s->cny, Ly, grow[1]);
		if (s->sep)
			my = s->cny;
		if (s->o.max_mem > 0 && fft_mem(s, mx, my) > s->o.max_mem) {
			if (step == 0) {
				char ref[96] = "";
				if (s->rx > 1 || s->ry > 1)
					snprintf(ref, sizeof ref, " (the lattice "
					    "refined %s for the data)",
					    s->rstr);
				s->mem = fft_mem(s, mx, my);
				return rq_err_set(e, RQ_ENOMEM, "fft: the padded "
				    "grid %zu x %zu%s needs about %.0f MiB, more "
				    "than the limit of %.0f MiB (--max-mem)", mx,
				    my, ref, s->mem / MIB, s->o.max_mem / MIB);
			}
			s->mem_bound = 1;
			break;  /* cannot grow further: judge the last one */
		}
		if ((rc = embed_spectrum(s, mx, s->sep ? 1 : my, &ratio, &clip,
		    tail, e)))
			return rc;
		s->mx = mx;
		s->my = my;
		s->steps = step;
		if (ratio >= -EMBED_ROUNDOFF || step == EMBED_MAX_STEPS)
			break;
		/* grow the axes along which the kernel is still sizeable at
		 * the wrap-around (within EMBED_TAIL_SHARE of the larger) */
		if (tail[0] >= EMBED_TAIL_SHARE * tail[1])
			grow[0] *= EMBED_GROW;
		if (tail[1] >= EMBED_TAIL_SHARE * tail[0])
			grow[1] *= EMBED_GROW;
	}
	s->lam_min = ratio;
	s->clipped = ratio < -EMBED_ROUNDOFF ? clip : 0;
	if (s->clipped > 0 && !s->o.approx)
		return 1;
	mx = s->mx;
	my = s->my;
	s->hx = mx > 1 ? mx / 2 + 1 : 1;
	if (s->sep) {
		s->mh = 1;                /* spectrum: along x only */
		s->crows = mx / 2 + 1;    /* r2c along x of each column */
		s->Mnorm = (double)mx;
		s->ldr = 2 * s->crows;    /* the in-place r2c's padded column */
		if ((rc = setup_cross(s, e)))
			return rc;
		s->ccols = s->ncol;       /* my, and the data's extra rows */
		s->nR = s->ldr * s->ncol;
	} else {
		s->mh = my / 2 + 1;
		s->crows = mx;
		s->ccols = s->mh;
		s->Mnorm = (double)mx * (double)my;
		s->ldr = mx;
		s->nR = mx * my;
	}
	M = mx * my;
	/* sqrt(lambda) / M: the FFTW transforms are unnormalised */
	for (i = 0; i < s->hx; i++)
		for (j = 0; j < s->mh; j++) {
			double *l = &s->sq[i * s->mh + j];
			*l = *l > 0 ? sqrt(*l) / s->Mnorm : 0;
		}
	s->mem = fft_mem(s, mx, my);
	if (s->lk) {
		if ((rc = setup_lk_plan(s, e)))
			return rc;
	} else if (s->off) {
		/* the interpolant's bound at the chosen circle */
		double ex = s->interp[0] ? axis_bound(s, 0, mx, s->cnx - 1) : 0;
		double ey = s->interp[1] ? axis_bound(s, 1, my, s->cny - 1) : 0;
		s->bound = ex + ey + s->err_rows * (1 + ex);
		setup_reach(s);
		if (s->bound > GRF_COND_TOL)
			return 2;
	} else if (s->n) {
		s->dnode = malloc(s->n * sizeof *s->dnode);
		if (!s->dnode)
			return oom(e);
		for (i = 0; i < s->n; i++)
			s->dnode[i] = s->sep ? (size_t)dj[i] * s->ldr +
			    (size_t)di[i] :
			    (size_t)di[i] * my + (size_t)dj[i];
	}
	/* plans on scratch arrays: fftw_malloc aligns every array alike, so
	 * the plans apply to each workspace (fftw_execute_dft_r2c) */
	cols = s->crows * s->ccols;
	R = fftw_malloc(s->nR * sizeof *R);
	C = s->sep ? (fftw_complex *)R : fftw_malloc(cols * sizeof *C);
	if (!R || !C) {
		fftw_free(R);
		if (!s->sep)
			fftw_free(C);
		return oom(e);
	}
	(void)M;
	if (s->sep) {
		/* column layout R[iy ldr + ix]: each x-line contiguous,
		 * transformed in place */
		int n0 = (int)mx;
		s->fwd = fftw_plan_many_dft_r2c(1, &n0, (int)s->ncol, R, NULL,
		    1, (int)s->ldr, C, NULL, 1, (int)s->crows, FFTW_ESTIMATE);
		s->bwd = fftw_plan_many_dft_c2r(1, &n0, (int)s->ncol, C, NULL, 1,
		    (int)s->crows, R, NULL, 1, (int)s->ldr, FFTW_ESTIMATE);
	} else if (my > 1) {
		s->fwd = fftw_plan_dft_r2c_2d((int)mx, (int)my, R, C,
		    FFTW_ESTIMATE);
		s->bwd = fftw_plan_dft_c2r_2d((int)mx, (int)my, C, R,
		    FFTW_ESTIMATE);
	} else {
		s->fwd = fftw_plan_dft_r2c_1d((int)mx, R, C, FFTW_ESTIMATE);
		s->bwd = fftw_plan_dft_c2r_1d((int)mx, C, R, FFTW_ESTIMATE);
	}
	fftw_free(R);
	if (!s->sep)
		fftw_free(C);
	if (!s->fwd || !s->bwd)
		return rq_err_set(e, RQ_ECOMPUTE, "FFTW could not plan a %zu x "
		    "%zu transform", mx, my);
	snprintf(s->estr, sizeof s->estr, "%zu x %zu", mx, my);
	return RQ_OK;
}

/* C *= sqrt(lambda)/M (power 1) or lambda/M (power 2). */
static void
fft_scale(const grf_sampler *s, fftw_complex *C, int power)
{
	size_t kx, ky, mx = s->mx, mh = s->mh, nc = s->ccols;
	double M = s->Mnorm;

	if (s->sep) {
		/* column iy holds kx = 0 .. mx/2 of x-line iy */
		for (ky = 0; ky < nc; ky++) {
			double *c = (double *)(C + ky * s->crows);
			for (kx = 0; kx < s->crows; kx++) {
				double l = power == 1 ? s->sq[kx] : s->sq[kx] *
				    s->sq[kx] * M;
				c[2 * kx] *= l;
				c[2 * kx + 1] *= l;
			}
		}
		return;
	}
	for (kx = 0; kx < s->crows; kx++) {
		size_t h = kx < s->hx ? kx : mx - kx;
		const double *q = s->sq + h * mh;
		double *c = (double *)(C + kx * nc); /* re, im pairs */
		if (power == 1)
			for (ky = 0; ky < nc; ky++) {
				c[2 * ky] *= q[ky];
				c[2 * ky + 1] *= q[ky];
			}
		else
			for (ky = 0; ky < nc; ky++) {
				double l = q[ky] * q[ky] * M;
				c[2 * ky] *= l;
				c[2 * ky + 1] *= l;
			}
	}
}

/* The white noise of realization (seed, index) on row ix of the padded
 * lattice (grf_sample.h): grid node `node` takes normal `node`, a node
 * of the grid's box on a refined lattice that is not a grid node
 * GRF_NOISE_REFINE + its place in the box, every other padded node p
 * GRF_NOISE_PAD + p. */
static void
noise_row(const grf_sampler *s, size_t ix, double *row, uint64_t seed,
    uint64_t index)
{
	size_t my = s->my, nx = s->g.nx, ny = s->dim == 2 ? s->g.ny : 1;
	size_t rx = s->rx, ry = s->ry, bny = (ny - 1) * ry + 1, lx, iy;
	uint64_t p0 = GRF_NOISE_PAD + (uint64_t)ix * my, q0;
	double *b = row + s->oy;

	if (ix < s->ox || ix > s->ox + (nx - 1) * rx) {
		rng_normal_fill(seed, index, p0, my, row);
		return;
	}
	rng_normal_fill(seed, index, p0, s->oy, row);
	rng_normal_fill(seed, index, p0 + s->oy + bny, my - s->oy - bny,
	    b + bny);
	lx = ix - s->ox;
	q0 = GRF_NOISE_REFINE + (uint64_t)lx * bny;
	if (lx % rx) {           /* a refined row between grid slices */
		rng_normal_fill(seed, index, q0, bny, b);
		return;
	}
	rng_normal_fill(seed, index, (uint64_t)(lx / rx) * ny, ny, b);
	if (ry == 1)
		return;
	/* the grid nodes to every ry-th place (backwards, so in place),
	 * the refined nodes between them */
	for (iy = ny - 1; iy > 0; iy--)
		b[iy * ry] = b[iy];
	for (iy = 0; iy + 1 < ny; iy++)
		rng_normal_fill(seed, index, q0 + iy * ry + 1, ry - 1,
		    b + iy * ry + 1);
}


static void
fft_noise(const grf_sampler *s, double *R, uint64_t seed, uint64_t index,
    double *tmp)
{
	size_t ix, mx = s->mx, my = s->my;

	if (s->sep || s->xf) {
		/* the same numbers as the row layout, written by columns */
		for (ix = 0; ix < mx; ix += NOISE_BLOCK) {
			size_t b = mx - ix < NOISE_BLOCK ? mx - ix : NOISE_BLOCK;
			size_t r, iy;
			for (r = 0; r < b; r++)
				noise_row(s, ix + r, tmp + r * my, seed, index);
			for (iy = 0; iy < my; iy++)
				for (r = 0; r < b; r++)
					R[iy * s->ldr + ix + r] = tmp[r * my + iy];
		}
		return;
	}
	for (ix = 0; ix < mx; ix++)
		noise_row(s, ix, R + ix * my, seed, index);
}

/* f += the grid part (every rx-th, ry-th node from ox, oy) of a
 * lattice array A: in the column layout (cols:
 * A[iy ld + ix], the padded R of a separable embedding, ld = s->ldr) or
 * the row layout (A[ix ld + iy]: the 2-D padded R, ld = my, and the
 * separable lattice field T, ld = cny). */
#define GATHER_BLOCK 128

static void
fft_gather(const grf_sampler *s, const double *A, int cols, size_t ld,
    double *f)
{
	size_t ix, iy, ny = s->dim == 2 ? s->g.ny : 1;

	if (cols) {
		/* in blocks of x, so that the block of f stays in cache */
		size_t x0, x1;
		for (x0 = 0; x0 < s->g.nx; x0 = x1) {
			x1 = x0 + GATHER_BLOCK < s->g.nx ? x0 + GATHER_BLOCK :
			    s->g.nx;
			for (iy = 0; iy < ny; iy++) {
				const double *col = A + (iy * s->ry + s->oy) *
				    ld + s->ox;
				for (ix = x0; ix < x1; ix++)
					f[ix * ny + iy] += col[ix * s->rx];
			}
		}
		return;
	}
	for (ix = 0; ix < s->g.nx; ix++) {
		const double *row = A + (ix * s->rx + s->ox) * ld + s->oy;
		double *out = f + ix * ny;
		for (iy = 0; iy < ny; iy++)
			out[iy] += row[iy * s->ry];
	}
}

/* R = K_PD b as a convolution with the embedding (P the padded grid);
 * separable: b spread across y by Ky first, then convolved along x. */
static void
fft_kriging(const grf_sampler *s, ws *w, const double *b)
{
	size_t i, iy, ny = s->my;

	memset(w->R, 0, s->nR * sizeof *w->R);
	if (s->lk)     /* the data off the lattice: their kriging weights */
		grf_lk_spread(s->lk, b, w->R, s->xf ? 1 : s->my, s->xf ?
		    s->ldr : 1, s->ox);
	for (i = 0; i < s->n && !s->lk; i++) {
		if (s->sep && !s->xf) {
			size_t jy = s->dnode[i] / s->ldr;
			size_t ix = s->dnode[i] % s->ldr;
			for (iy = 0; iy < ny; iy++)
				w->R[iy * s->ldr + ix] += b[i] * s->ky[iy > jy ?
				    iy - jy : jy - iy];
		} else
			w->R[s->dnode[i]] += b[i];
	}
	fftw_execute_dft_r2c(s->fwd, w->R, w->C);
	if (s->xf)
		xf_apply(s, w, 2, 0, 0);
	else
		fft_scale(s, w->C, 2);
	fftw_execute_dft_c2r(s->bwd, w->C, w->R);
}

/* f += the model's mean function at the grid nodes. */
static void
mean_add(const grf_sampler *s, double *f)
{
	double x[GRF_MAX_DIM];
	size_t ix, iy, ny = s->dim == 2 ? s->g.ny : 1;

	if (s->m->nbeta == 0)
		return;
	for (ix = 0; ix < s->g.nx; ix++) {
		double *row = f + ix * ny;
		x[0] = s->g.x0 + (double)ix * s->g.dx;
		for (iy = 0; iy < ny; iy++) {
			if (s->dim == 2)
				x[1] = s->g.y0 + (double)iy * s->g.dy;
			row[iy] += grf_model_mean(s->m, x);
		}
	}
}

static void
mean_fill(const grf_sampler *s, double *f)
{
	memset(f, 0, s->nf * sizeof *f);
	mean_add(s, f);
}

static void
draw_fft(const grf_sampler *s, ws *w, uint64_t seed, uint64_t index)
{
	size_t i, n = s->n;
	double sn = sqrt(s->m->nugget);
	const double *Z = w->R;

	fft_noise(s, w->R, seed, index, w->T);
	if (s->q)
		off_noise(s, w->R, seed, index);
	fftw_execute_dft_r2c(s->fwd, w->R, w->C);
	if (s->xf)
		xf_apply(s, w, 1, seed, index);
	else
		fft_scale(s, w->C, 1);
	if (s->off && !s->lk) {  /* the draw at the data, from its spectrum */
		off_data(s, w->C, w->G, w->zd);
		if (s->bridge)
			bridge_noise(s, w->zd, seed, index);
	}
	fftw_execute_dft_c2r(s->bwd, w->C, w->R);
	if (s->lk)     /* the lattice's kriging and its residual */
		grf_lk_draw(s->lk, w->R, s->xf ? 1 : s->my, s->xf ? s->ldr : 1,
		    s->ox, seed, index, w->zd, w->G);
	for (i = 0; i < n && s->off; i++)
		w->zd[i] += sn * rng_normal_at(seed, index, GRF_NOISE_DATA + i);
	if (s->sep) {
		/* the cross-track factor on the lattice rows: T = Sy R_lat^T,
		 * cny x cnx column-major (R_lat: the cnx x cny head of the
		 * column layout, leading dim ldr), i.e. the row layout
		 * T[ix cny + iy] of the grid */
		cblas_dgemm(CblasColMajor, CblasNoTrans, CblasTrans,
		    (int)s->my, (int)s->cnx, (int)s->my, 1.0, s->Sy,
		    (int)s->my, w->R, (int)s->ldr, 0.0, w->T, (int)s->my);
		Z = w->T;
	}
	/* the unconditional draw at the data, before f (which may be T)
	 * gets the mean */
	for (i = 0; i < n && !s->off; i++) {
		size_t q = s->dnode[i];
		if (s->sep)    /* R index jy ldr + ix -> T index ix cny + jy */
			q = q % s->ldr * s->my + q / s->ldr;
		w->zd[i] = Z[q] + sn * rng_normal_at(seed, index,
		    GRF_NOISE_DATA + i);
	}
	if (w->f == w->T)
		mean_add(s, w->f);
	else {
		mean_fill(s, w->f);
		fft_gather(s, Z, s->xf, s->xf ? s->ldr : s->my, w->f);
	}
	if (n == 0)
		return;
	/* kriging the residual: b = alpha - (K_DD + nugget I)^-1 (f_u,D +
	 * eps), f += K_GD b */
	LAPACKE_dpotrs(LAPACK_COL_MAJOR, 'L', (lapack_int)n, 1, s->Ld,
	    (lapack_int)n, w->zd, (lapack_int)n);
	if (s->lkfft) {   /* b' = -A^-1 (f_D + eps); K_GD alpha cached */
		for (i = 0; i < n; i++)
			w->zd[i] = -w->zd[i];
		fft_kriging(s, w, w->zd);
		fft_gather(s, w->R, s->xf, s->xf ? s->ldr : s->my, w->f);
		for (i = 0; i < s->nf; i++)
			w->f[i] += s->lkmean[i];
		return;
	}
	for (i = 0; i < n; i++)
		w->zd[i] = s->alpha[i] - w->zd[i];
	if (s->off) {
		krige_direct(s, w->zd, w->f, w->kb);
		return;
	}
	fft_kriging(s, w, w->zd);
	fft_gather(s, w->R, s->sep || s->xf, s->sep || s->xf ? s->ldr :
	    s->my, w->f);
}

/* ---------------------------------------------------------------- */
/* stream (lib/grf_stream.h): the zero-mean field slice by slice; the
 * mean function and the nugget noise are added here */

static double
stream_mem(const grf_sampler *s)
{
	size_t per = 0, plan = grf_stream_mem(&s->k, (long)s->sny,
	    (long)s->n, &per);
	int T = s->o.threads > 1 ? s->o.threads : 1;
	double wsb = (double)per + (double)s->nf * 8;

	if (T > 1)
		wsb += (double)s->g.nx * (double)s->g.ny * 4;
	else
		wsb = (double)per + (double)s->g.ny * 12;
	return (double)plan + (double)s->n * (double)s->n * 8 + T * wsb;
}

static int
setup_stream(grf_sampler *s, rq_err *e)
{
	double *r = NULL;
	size_t i;
	int rc;

	s->method = GRF_METHOD_STREAM;
	s->sny = s->dim == 2 ? s->g.ny : 1;
	s->mem = stream_mem(s);
	if (s->o.max_mem > 0 && s->mem > s->o.max_mem)
		return rq_err_set(e, RQ_ENOMEM, "stream: %zu data and %zu "
		    "lateral nodes need about %.0f MiB, more than the limit of "
		    "%.0f MiB (--max-mem)", s->n, s->sny, s->mem / MIB,
		    s->o.max_mem / MIB);
	if (s->n) {
		if (!(r = malloc(s->n * sizeof *r)))
			return oom(e);
		for (i = 0; i < s->n; i++)
			r[i] = s->m->data.y[i] - grf_model_mean(s->m,
			    s->xd + i * s->dim);
	}
	rc = grf_stream_new(&s->st, &s->k, s->g.x0, s->g.dx, (long)s->g.nx,
	    s->g.y0, s->g.dy, (long)s->sny, s->n ? s->xd : NULL, r,
	    (long)s->n, s->m->nugget, e);
	free(r);
	return rc;
}

/* One realization's slices: to a double array (f) or, with fn, as
 * floats straight to the caller. */
typedef struct stream_ctx {
	const grf_sampler *s;
	uint64_t seed, index;
	int noise;            /* add the nugget noise */
	double *f;            /* nf values, or NULL */
	grf_slice_fn fn;
	void *fctx;
	size_t k;
	float *slice;         /* ny floats */
	rq_err *e;
} stream_ctx;

static int
stream_slice(void *arg, long ixl, const double *z)
{
	stream_ctx *c = arg;
	const grf_sampler *s = c->s;
	size_t ix = (size_t)ixl, iy, j, ny = s->sny;
	double x[GRF_MAX_DIM], sn = sqrt(s->m->nugget), v;
	double *dst = c->f ? c->f + ix * ny : NULL;

	x[0] = s->g.x0 + (double)ix * s->g.dx;
	for (iy = 0; iy < ny; iy++) {
		if (s->dim == 2)
			x[1] = s->g.y0 + (double)iy * s->g.dy;
		v = z[iy] + grf_model_mean(s->m, x);
		if (c->noise)
			v += sn * rng_normal_at(c->seed, c->index,
			    GRF_NOISE_NUGGET + ix * ny + iy);
		if (dst)
			dst[iy] = v;
		else if (s->dim == 2)
			c->slice[iy] = (float)v;
		else                   /* a profile: the same across y */
			for (j = 0; j < s->g.ny; j++)
				c->slice[j] = (float)v;
	}
	return dst ? RQ_OK : c->fn(c->fctx, c->k, ix, c->slice, c->e);
}

static int
draw_stream(const grf_sampler *s, stream_ctx *c, rq_err *e)
{
	c->s = s;
	c->noise = s->o.with_noise && s->m->nugget > 0;
	c->e = e;
	return grf_stream_draw(s->st, c->seed, c->index, stream_slice, c, e);
}

/* ---------------------------------------------------------------- */

/* Asks for transparent huge pages on the whole pages of a large
 * workspace array (Linux; elsewhere, or when refused, nothing changes):
 * first touching 10^8 bytes in 4 KiB pages is tens of thousands of page
 * faults, a third of a realization's time on a road. */
static void
huge_pages(void *p, size_t bytes)
{
#ifdef MADV_HUGEPAGE
	long pg = sysconf(_SC_PAGESIZE);
	uintptr_t a = (uintptr_t)p, b = a + bytes;

	if (pg <= 0 || bytes < HUGE_MIN_BYTES)
		return;
	a = (a + (uintptr_t)pg - 1) / (uintptr_t)pg * (uintptr_t)pg;
	b = b / (uintptr_t)pg * (uintptr_t)pg;
	if (b > a)
		(void)madvise((void *)a, b - a, MADV_HUGEPAGE);
#else
	(void)p;
	(void)bytes;
#endif
}

static void
ws_free(ws *w)
{
	if (!w)
		return;
	if ((void *)w->C != (void *)w->R)
		fftw_free(w->C);
	fftw_free(w->R);
	if (w->f != w->T)
		free(w->f);
	free(w->T);
	fftw_free(w->Y);
	free(w->G);
	free(w->kb);
	free(w->zd);
	free(w->w);
	free(w->buf);
	free(w);
}

static int
ws_new(const grf_sampler *s, int with_buf, ws **out, rq_err *e)
{
	ws *w = calloc(1, sizeof *w);
	/* G: a data row's spectrum, or the lattice kriging's normals */
	size_t ng = 2 * (s->mx + 1) > s->n ? 2 * (s->mx + 1) : s->n;

	*out = NULL;
	if (!w)
		return oom(e);
	w->zd = malloc((s->n ? s->n : 1) * sizeof *w->zd);
	if (!w->zd)
		goto fail;
	if (s->method == GRF_METHOD_FFT) {
		w->R = fftw_malloc(s->nR * sizeof *w->R);
		w->C = s->sep || s->xf ? (fftw_complex *)w->R :  /* in place */
		    fftw_malloc(s->crows * s->ccols * sizeof *w->C);
		if (!w->R || !w->C)
			goto fail;
		if (s->sep && !(w->T = malloc((s->cnx > NOISE_BLOCK ? s->cnx :
		    NOISE_BLOCK) * s->my * sizeof *w->T)))
			goto fail;
		if (s->xf && (!(w->T = malloc(NOISE_BLOCK * s->my * sizeof
		    *w->T)) || !(w->Y = fftw_malloc(XF_BLOCK * s->ymax *
		    sizeof *w->Y))))
			goto fail;
		huge_pages(w->R, s->nR * sizeof *w->R);
		if ((void *)w->C != (void *)w->R)
			huge_pages(w->C, s->crows * s->ccols * sizeof *w->C);
		if (w->T && s->sep)
			huge_pages(w->T, (s->cnx > NOISE_BLOCK ? s->cnx :
			    NOISE_BLOCK) * s->my * sizeof *w->T);
		if (fft_f_is_T(s))
			w->f = w->T;
		if (s->off && (!(w->G = malloc(ng * sizeof *w->G)) ||
		    !(w->kb = malloc((s->g.nx + s->g.ny) * sizeof *w->kb))))
			goto fail;
	}
	if (!w->f && !(w->f = malloc(s->nf * sizeof *w->f)))
		goto fail;
	if (s->method == GRF_METHOD_DENSE &&
	    !(w->w = malloc(s->nf * sizeof *w->w)))
		goto fail;
	if (with_buf && !(w->buf = malloc(s->g.nx * s->g.ny * sizeof
	    *w->buf)))
		goto fail;
	*out = w;
	return RQ_OK;
fail:
	ws_free(w);
	return oom(e);
}

/* The realization into w->f (nf field values). */
static int
draw(const grf_sampler *s, ws *w, uint64_t seed, uint64_t index, rq_err *e)
{
	size_t i;

	if (s->method == GRF_METHOD_STREAM) {
		stream_ctx c = { .seed = seed, .index = index, .f = w->f };
		return draw_stream(s, &c, e);
	}
	if (s->method == GRF_METHOD_FFT)
		draw_fft(s, w, seed, index);
	else
		draw_dense(s, w, seed, index);
	if (s->o.with_noise && s->m->nugget > 0) {
		double sn = sqrt(s->m->nugget);
		for (i = 0; i < s->nf; i++)
			w->f[i] += sn * rng_normal_at(seed, index,
			    GRF_NOISE_NUGGET + i);
	}
	return RQ_OK;
}

/* Field values to the nx ny grid (a profile repeated across y). */
static void
spread(const grf_sampler *s, const double *f, size_t ix, double *dst)
{
	size_t iy, ny = s->g.ny;

	if (s->dim == 1)
		for (iy = 0; iy < ny; iy++)
			dst[iy] = f[ix];
	else
		memcpy(dst, f + ix * ny, ny * sizeof *dst);
}

/* Slice ix of the field as the ny floats of the rgrd slice. */
static void
to_slice(const grf_sampler *s, const double *f, size_t ix, float *dst)
{
	size_t iy, ny = s->g.ny;

	if (s->dim == 1)
		for (iy = 0; iy < ny; iy++)
			dst[iy] = (float)f[ix];
	else
		for (iy = 0; iy < ny; iy++)
			dst[iy] = (float)f[ix * ny + iy];
}

/* ---------------------------------------------------------------- */

static double
dense_mem(const grf_sampler *s)
{
	double nf = (double)s->nf, n = (double)s->n;
	int T = s->o.threads > 1 ? s->o.threads : 1;
	double wsb = 3 * nf * 8 + n * 8;

	if (T > 1)
		wsb += (double)s->g.nx * (double)s->g.ny * 4;
	return nf * nf * 8 + n * nf * 8 + n * n * 8 + 2 * nf * 8 + T * wsb;
}

static int
plan_dense(grf_sampler *s, const char *why, rq_err *e)
{
	s->method = GRF_METHOD_DENSE;
	if (s->nf > GRF_DENSE_MAX_NODES)
		return rq_err_set(e, RQ_EARG, "%s: the grid has %zu nodes, more "
		    "than the dense method's limit of %d", why, s->nf,
		    GRF_DENSE_MAX_NODES);
	s->mem = dense_mem(s);
	if (s->o.max_mem > 0 && s->mem > s->o.max_mem)
		return rq_err_set(e, RQ_ENOMEM, "dense: %zu nodes need about "
		    "%.0f MiB, more than the limit of %.0f MiB (--max-mem)",
		    s->nf, s->mem / MIB, s->o.max_mem / MIB);
	snprintf(s->reason, sizeof s->reason, "%s", why);
	return RQ_OK;
}

int
grf_sampler_new(grf_sampler **out, const grf_model *m, const grf_grid *g,
    const grf_sample_opts *o, rq_err *e)
{
	grf_sampler *s;
	long *di = NULL, *dj = NULL;
	char why[256] = "";
	int rc, stationary, on_lattice = 1, markov, use_stream;
	const char *kname;

	*out = NULL;
	if (g->nx < 1 || g->ny < 1 || !(g->dx > 0) || !(g->dy > 0))
		return rq_err_set(e, RQ_EARG, "empty grid");
	if (m->dim != 1 && m->dim != 2)
		return rq_err_set(e, RQ_EARG, "the model has %d input "
		    "dimensions; grf-sample takes 1 (profile) or 2", m->dim);
	if ((double)g->nx * (double)g->ny >= (double)GRF_NOISE_EXTRA)
		return rq_err_set(e, RQ_EARG, "the grid has more than 2^48 "
		    "nodes");
	if (!(s = calloc(1, sizeof *s)))
		return oom(e);
	s->m = m;
	s->g = *g;
	s->o = *o;
	s->dim = m->dim;
	s->nf = s->dim == 2 ? g->nx * g->ny : g->nx;
	grf_model_kernel(m, &s->k);
	s->n = o->prior ? 0 : m->data.n;
	s->xd = m->data.x;
	kname = grf_kind_name(m->kind);
	stationary = grf_kernel_stationary(m->kind);
	markov = stationary && grf_stream_supported(&s->k);
	use_stream = o->method == GRF_METHOD_STREAM ||
	    (o->method == GRF_METHOD_AUTO && markov);
	if (o->method == GRF_METHOD_STREAM && !markov) {
		rc = rq_err_set(e, RQ_EARG, "stream: the %s kernel in %d-D is "
		    "not Markov along x (stream takes ou, and matern12, "
		    "matern32, matern52 on profiles); use fft or dense", kname,
		    s->dim);
		goto fail;
	}
	/* the stream plan factors K_DD itself; ours is for the std */
	if (s->n > 0 && (!use_stream || !o->draws)) {
		double dm = (double)s->n * (double)s->n * 8;
		if (o->max_mem > 0 && dm > o->max_mem) {
			rc = rq_err_set(e, RQ_ENOMEM, "the %zu data need about "
			    "%.0f MiB for K_DD, more than the limit of %.0f MiB "
			    "(--max-mem)", s->n, dm / MIB, o->max_mem / MIB);
			goto fail;
		}
		if ((rc = setup_data(s, e)))
			goto fail;
	}
	if (use_stream) {
		if ((rc = setup_stream(s, e)))
			goto fail;
		if (o->method == GRF_METHOD_STREAM)
			snprintf(s->reason, sizeof s->reason, "stream (asked "
			    "for)");
		else
			snprintf(s->reason, sizeof s->reason, "stream: the %s "
			    "kernel%s is Markov along x (state-space "
			    "recursion): exact slice by slice in memory of a "
			    "few slices", kname, s->dim == 1 ? " on a profile" :
			    "");
		*out = s;
		return RQ_OK;
	}
	if (s->n > 0) {
		di = malloc(s->n * sizeof *di);
		dj = malloc(s->n * sizeof *dj);
		if (!di || !dj) {
			rc = oom(e);
			goto fail;
		}
	}
	if (stationary && lattice(s, di, dj, why, sizeof why)) {
		/* off the lattice: the draw's interpolant at the data */
		char w2[256];
		if ((rc = lattice_off(s, w2, sizeof w2, e)) < 0)
			goto fail;
		if (rc == 1) {
			on_lattice = 0;
			snprintf(why, sizeof why, "%s", w2);
		}
	}

	switch (o->method) {
	case GRF_METHOD_DENSE:
		rc = plan_dense(s, "dense (asked for)", e);
		if (rc == RQ_OK)
			rc = setup_dense(s, e);
		break;
	case GRF_METHOD_FFT:
		if (!stationary) {
			rc = rq_err_set(e, RQ_EARG, "fft: the %s kernel is not "
			    "stationary; use dense", kname);
			break;
		}
		if (!on_lattice) {
			rc = rq_err_set(e, RQ_EARG, "fft: %s; use %s", why,
			    markov ? "stream or dense" : "dense");
			break;
		}
		s->method = GRF_METHOD_FFT;
		rc = setup_fft(s, di, dj, e);
		if (rc == 2)
			rc = rq_err_set(e, RQ_EARG, "fft: the data are off the "
			    "lattice and the draw's interpolant there leaves a "
			    "covariance error of up to %.2g sigma2, above the goal "
			    "of %g; use dense or stream", s->bound, GRF_COND_TOL);
		else if (rc == 1)
			rc = rq_err_set(e, RQ_ECOMPUTE, "fft: the circulant "
			    "embedding of the %s kernel is not non-negative "
			    "definite even padded to %zu x %zu (smallest "
			    "eigenvalue %.3g of the largest; clipping would drop "
			    "%.3g of the eigenvalue mass%s); --approx accepts that",
			    kname, s->mx, s->my, s->lam_min, s->clipped,
			    s->mem_bound ? "; the padding was limited by "
			    "--max-mem" : "");
		else if (rc == RQ_OK && s->lk)
			snprintf(s->reason, sizeof s->reason, "fft (asked for): "
			    "data off the lattice (%s: %s, error bound %.2g "
			    "sigma2), circulant embedding %s%s", s->offhow,
			    s->lkstr, s->bound, s->estr, s->clipped > 0 ?
			    ", clipped" : "");
		else if (rc == RQ_OK && s->off)
			snprintf(s->reason, sizeof s->reason, "fft (asked for): "
			    "data off the lattice (%s, error bound %.2g sigma2), "
			    "lattice refined %s, circulant embedding %zu x %zu%s",
			    s->offhow, s->bound, s->rstr, s->mx,
			    s->my, s->clipped > 0 ? ", clipped" : "");
		else if (rc == RQ_OK && s->rx == 1 && s->ry == 1)
			snprintf(s->reason, sizeof s->reason, "fft (asked for): "
			    "circulant embedding %s%s", s->estr,
			    s->clipped > 0 ? ", clipped" : "");
		else if (rc == RQ_OK)
			snprintf(s->reason, sizeof s->reason, "fft (asked for): "
			    "data on the lattice refined %s, circulant embedding "
			    "%s%s", s->rstr, s->estr,
			    s->clipped > 0 ? ", clipped" : "");
		break;
	default: /* auto */
		if (!stationary) {
			snprintf(why, sizeof why, "dense: the %s kernel is "
			    "nonstationary", kname);
			rc = plan_dense(s, why, e);
			if (rc == RQ_OK)
				rc = setup_dense(s, e);
			break;
		}
		if (!on_lattice) {
			char w2[320];
			snprintf(w2, sizeof w2, "dense: %s, so fft cannot "
			    "condition on it", why);
			snprintf(why, sizeof why, "%.250s", w2);
			rc = plan_dense(s, why, e);
			if (rc == RQ_OK)
				rc = setup_dense(s, e);
			break;
		}
		s->method = GRF_METHOD_FFT;
		rc = setup_fft(s, di, dj, e);
		if (rc == RQ_OK) {
			char on[256] = "";
			if (s->lk)
				snprintf(on, sizeof on, " with the data off the "
				    "lattice (%s: %s, error bound %.2g sigma2)",
				    s->offhow, s->lkstr, s->bound);
			else if (s->off)
				snprintf(on, sizeof on, " with the data off the "
				    "lattice (%s, error bound %.2g sigma2; lattice "
				    "refined %s)", s->offhow, s->bound, s->rstr);
			else if (s->rx > 1 || s->ry > 1)
				snprintf(on, sizeof on, " with the data on the "
				    "lattice refined %s", s->rstr);
			else if (s->n)
				snprintf(on, sizeof on, " with the data on the "
				    "grid lattice");
			snprintf(s->reason, sizeof s->reason, "fft: stationary "
			    "%s kernel%s, circulant embedding %s "
			    "non-negative definite%s", kname, on, s->estr,
			    s->clipped > 0 ? " after clipping (--approx)" : "");
		} else if (rc == 1 || rc == 2 || (rc == RQ_ENOMEM && s->off)) {
			if (rc == RQ_ENOMEM)
				snprintf(why, sizeof why, "dense: the data are "
				    "off the lattice and fft's lattice refined %s "
				    "for its error bound needs about %.0f MiB, more "
				    "than --max-mem", s->rstr, s->mem / MIB);
			else if (rc == 2)
				snprintf(why, sizeof why, "dense: the data are "
				    "off the lattice and fft's interpolant there "
				    "leaves a covariance error of up to %.2g "
				    "sigma2, above the goal of %g", s->bound,
				    GRF_COND_TOL);
			else
				snprintf(why, sizeof why, "dense: the circulant "
				    "embedding of the %s kernel is indefinite even "
				    "padded to %zu x %zu (clipping would drop %.3g "
				    "of the eigenvalue mass)", kname, s->mx, s->my,
				    s->clipped);
			fftw_free(s->sq);
			s->sq = NULL;
			int embed = rc == 1;
			rc = plan_dense(s, why, e);
			if (rc == RQ_EARG && embed)
				rq_err_prefix(e, "(--approx accepts the clipped "
				    "embedding) ");
			if (rc == RQ_OK)
				rc = setup_dense(s, e);
		}
	}
	if (rc)
		goto fail;
	free(di);
	free(dj);
	*out = s;
	return RQ_OK;
fail:
	free(di);
	free(dj);
	grf_sampler_free(s);
	return rc;
}

void
grf_sampler_free(grf_sampler *s)
{
	if (!s)
		return;
	free(s->Ld);
	free(s->alpha);
	free(s->mu);
	free(s->var);
	free(s->Lp);
	fftw_free(s->sq);
	free(s->Sy);
	free(s->ky);
	free(s->dnode);
	grf_lk_free(s->lk);
	free(s->lkmean);
	free(s->tx);
	free(s->ty);
	free(s->drow);
	free(s->rowy);
	free(s->Crow);
	free(s->bj);
	free(s->bw);
	free(s->bstart);
	free(s->bperm);
	free(s->bfac);
	free(s->bfoff);
	xf_free(s);
	if (s->fwd)
		fftw_destroy_plan(s->fwd);
	if (s->bwd)
		fftw_destroy_plan(s->bwd);
	grf_stream_free(s->st);
	free(s);
}

grf_method
grf_sampler_method(const grf_sampler *s)
{
	return s->method;
}

const char *
grf_sampler_reason(const grf_sampler *s)
{
	return s->reason;
}

double
grf_sampler_mem(const grf_sampler *s)
{
	return s->mem;
}

int
grf_sampler_meta(const grf_sampler *s, kv_list *meta, rq_err *e)
{
	int rc;

	if ((rc = kv_set(meta, "method", grf_method_name(s->method), e)) ||
	    (rc = kv_set(meta, "method_reason", s->reason, e)) ||
	    (rc = kv_setf(meta, e, "conditioning_data", "%zu", s->n)))
		return rc;
	if (s->jitter_d > 0 && (rc = kv_setf(meta, e, "data_jitter", "%.3g",
	    s->jitter_d)))
		return rc;
	if (s->method == GRF_METHOD_FFT) {
		if ((rc = kv_set(meta, "embedding", s->estr, e)))
			return rc;
		/* only when refined: an on-lattice plan's metadata as before */
		if ((s->rx > 1 || s->ry > 1) && (rc = kv_set(meta,
		    "lattice_refinement", s->rstr, e)))
			return rc;
		if (s->clipped > 0 && (rc = kv_setf(meta, e,
		    "embedding_clipped_mass", "%.6g", s->clipped)))
			return rc;
		if (s->off && (rc = kv_setf(meta, e, "conditioning_error_bound",
		    "covariance %.2g sigma2, mean %.2g sigma (data off the "
		    "lattice: %s)", s->bound, s->mean_err, s->offhow)))
			return rc;
	} else if (s->jitter_p > 0 && (rc = kv_setf(meta, e, "jitter",
	    "%.3g", s->jitter_p)))
		return rc;
	return RQ_OK;
}

int
grf_sampler_mean(const grf_sampler *s, double *out, rq_err *e)
{
	double *f;
	size_t ix;

	if (!(f = malloc(s->nf * sizeof *f)))
		return oom(e);
	if (s->method == GRF_METHOD_DENSE) {
		memcpy(f, s->mu, s->nf * sizeof *f);
	} else if (s->method == GRF_METHOD_STREAM) {
		stream_ctx c = { .s = s, .f = f };
		int rc = grf_stream_mean(s->st, stream_slice, &c, e);
		if (rc) {
			free(f);
			return rc;
		}
	} else {
		mean_fill(s, f);
		if (s->n) {
			ws *w;
			int rc = ws_new(s, 0, &w, e);
			if (rc) {
				free(f);
				return rc;
			}
			if (s->off)
				krige_direct(s, s->alpha, f, w->kb);
			else {
				fft_kriging(s, w, s->alpha);
				fft_gather(s, w->R, s->sep || s->xf, s->sep ||
				    s->xf ? s->ldr : s->my, f);
			}
			ws_free(w);
		}
	}
	for (ix = 0; ix < s->g.nx; ix++)
		spread(s, f, ix, out + ix * s->g.ny);
	free(f);
	return RQ_OK;
}

/* --std (fft and stream, on or off the lattice): the kriging
 * variance's reduction k_S^T A^-1_SS k_S over the data S within the
 * kernel's reach of each x-slice only (A = K_DD + nugget I, A^-1 once by dpotri), O(N s^2)
 * for s data within reach instead of O(N n^2).  The data left out have
 * |k| <= tol sigma2, so the reduction's error is at most tol sigma2
 * ||A^-1||_1 (2 ||k_S||_1 + n tol sigma2) <= tol sigma2^2 ||A^-1||_1
 * 3 n; tol is chosen to keep that below GRF_COND_TOL sigma2 / 10. */
typedef struct xsort {
	double x;
	size_t i;
} xsort;

static int
xsort_cmp(const void *a, const void *b)
{
	double u = ((const xsort *)a)->x, w = ((const xsort *)b)->x;

	return u < w ? -1 : u > w;
}

static int
std_local(const grf_sampler *s, double *v, rq_err *e)
{
	size_t n = s->n, ny = s->dim == 2 ? s->g.ny : 1, i, j, ix, iy;
	size_t a = 0, b = 0, ca = 1, cb = 0, ns, L;
	double *Ai = malloc(n * n * sizeof *Ai), *Bs = NULL, *Ks = NULL;
	double *V = NULL, norm1 = 0, tol, Rx, x[GRF_MAX_DIM];
	xsort *xs = malloc(n * sizeof *xs);
	int rc = RQ_OK;

	if (!Ai || !xs || !(Bs = malloc(n * n * sizeof *Bs)) ||
	    !(Ks = malloc(n * ny * sizeof *Ks)) ||
	    !(V = malloc(n * ny * sizeof *V))) {
		rc = oom(e);
		goto out;
	}
	memcpy(Ai, s->Ld, n * n * sizeof *Ai);
	if (LAPACKE_dpotri(LAPACK_COL_MAJOR, 'L', (lapack_int)n, Ai,
	    (lapack_int)n) != 0) {
		rc = rq_err_set(e, RQ_ECOMPUTE, "the inverse of K_DD + nugget I "
		    "failed");
		goto out;
	}
	for (j = 0; j < n; j++) {
		double c = 0;
		for (i = j + 1; i < n; i++)
			Ai[j + i * n] = Ai[i + j * n];
		for (i = 0; i < n; i++)
			c += fabs(Ai[i + j * n]);
		norm1 = fmax(norm1, c);
	}
	tol = GRF_COND_TOL / 10 / (3 * (double)n * s->k.sigma2 * norm1 + 1e-300);
	if (tol > EMBED_TAIL_TOL)
		tol = EMBED_TAIL_TOL;
	if (tol < 1e-300)
		tol = 1e-300;
	/* reach along x at tol (the other axis at lag 0 bounds it) */
	L = reach_at(&s->k, 0, s->g.dx, tol, REACH_MAX);
	Rx = (double)(L + 1) * s->g.dx;
	for (i = 0; i < n; i++) {
		xs[i].x = s->xd[i * s->dim];
		xs[i].i = i;
	}
	qsort(xs, n, sizeof *xs, xsort_cmp);
	for (ix = 0; ix < s->g.nx; ix++) {
		double xc = s->g.x0 + (double)ix * s->g.dx, *vs = v + ix * ny;
		while (a < n && xs[a].x < xc - Rx)
			a++;
		if (b < a)
			b = a;
		while (b < n && xs[b].x <= xc + Rx)
			b++;
		if ((ns = b - a) == 0)
			continue;
		if (a != ca || b != cb) {  /* A^-1 on the data in reach */
			for (j = 0; j < ns; j++)
				for (i = 0; i < ns; i++)
					Bs[i + j * ns] = Ai[xs[a + i].i +
					    xs[a + j].i * n];
			ca = a;
			cb = b;
		}
		x[0] = xc;
		for (iy = 0; iy < ny; iy++) {
			if (s->dim == 2)
				x[1] = s->g.y0 + (double)iy * s->g.dy;
			for (i = 0; i < ns; i++)
				Ks[i + iy * ns] = grf_kernel_eval(&s->k, s->xd +
				    xs[a + i].i * s->dim, x, NULL);
		}
		cblas_dsymm(CblasColMajor, CblasLeft, CblasLower, (int)ns,
		    (int)ny, 1.0, Bs, (int)ns, Ks, (int)ns, 0.0, V, (int)ns);
		for (iy = 0; iy < ny; iy++)
			vs[iy] -= cblas_ddot((int)ns, Ks + iy * ns, 1, V + iy *
			    ns, 1);
	}
out:
	free(Ai);
	free(Bs);
	free(Ks);
	free(V);
	free(xs);
	return rc;
}

int
grf_sampler_std(const grf_sampler *s, double *out, rq_err *e)
{
	double *v, x[GRF_MAX_DIM];
	size_t i, ix, nf = s->nf;
	double nug = s->o.with_noise ? s->m->nugget : 0;

	if (!(v = malloc(nf * sizeof *v)))
		return oom(e);
	if (s->method == GRF_METHOD_DENSE) {
		memcpy(v, s->var, nf * sizeof *v);
	} else {
		for (i = 0; i < nf; i++) {
			node_x(s, i, x);
			v[i] = grf_kernel_eval(&s->k, x, x, NULL);
		}
		if (s->n) {
			int rc = std_local(s, v, e);
			if (rc) {
				free(v);
				return rc;
			}
		}
	}
	for (i = 0; i < nf; i++)
		v[i] = sqrt((v[i] > 0 ? v[i] : 0) + nug);
	for (ix = 0; ix < s->g.nx; ix++)
		spread(s, v, ix, out + ix * s->g.ny);
	free(v);
	return RQ_OK;
}

int
grf_sample_one(const grf_sampler *s, uint64_t seed, uint64_t index,
    double *out, rq_err *e)
{
	ws *w;
	size_t ix;
	int rc;

	if ((rc = ws_new(s, 0, &w, e)))
		return rc;
	if ((rc = draw(s, w, seed, index, e)) == RQ_OK)
		for (ix = 0; ix < s->g.nx; ix++)
			spread(s, w->f, ix, out + ix * s->g.ny);
	ws_free(w);
	return rc;
}

/* ---------------------------------------------------------------- */
/* runs */

typedef struct job {
	const grf_sampler *s;
	ws *w;
	uint64_t seed, index;
	int rc;
	rq_err e;
} job;

static void *
job_run(void *arg)
{
	job *j = arg;
	const grf_sampler *s = j->s;
	size_t ix, ny = s->g.ny;

	if ((j->rc = draw(s, j->w, j->seed, j->index, &j->e)))
		return NULL;
	for (ix = 0; ix < s->g.nx; ix++)
		to_slice(s, j->w->f, ix, j->w->buf + ix * ny);
	return NULL;
}

int
grf_sample_run(const grf_sampler *s, uint64_t seed, uint64_t index0,
    size_t count, int threads, grf_slice_fn fn, void *ctx, rq_err *e)
{
	size_t k, t, ix, ny = s->g.ny;
	int rc = RQ_OK;

	if (threads < 1)
		threads = 1;
	if ((size_t)threads > count)
		threads = count ? (int)count : 1;
	if (threads == 1 && s->method == GRF_METHOD_STREAM) {
		/* slices go out as the recursion makes them */
		stream_ctx c = { .seed = seed, .fn = fn, .fctx = ctx };
		if (!(c.slice = malloc(ny * sizeof *c.slice)))
			return oom(e);
		for (k = 0; k < count && rc == RQ_OK; k++) {
			c.index = index0 + k;
			c.k = k;
			rc = draw_stream(s, &c, e);
		}
		free(c.slice);
		return rc;
	}
	if (threads == 1) {
		ws *w;
		float *slice = malloc(ny * sizeof *slice);
		if (!slice || (rc = ws_new(s, 0, &w, e))) {
			free(slice);
			return rc ? rc : oom(e);
		}
		for (k = 0; k < count && rc == RQ_OK; k++) {
			if ((rc = draw(s, w, seed, index0 + k, e)))
				break;
			for (ix = 0; ix < s->g.nx && rc == RQ_OK; ix++) {
				to_slice(s, w->f, ix, slice);
				rc = fn(ctx, k, ix, slice, e);
			}
		}
		ws_free(w);
		free(slice);
		return rc;
	}
	{
		job *jobs = calloc((size_t)threads, sizeof *jobs);
		pthread_t *tid = calloc((size_t)threads, sizeof *tid);
		if (!jobs || !tid) {
			free(jobs);
			free(tid);
			return oom(e);
		}
		for (t = 0; t < (size_t)threads && rc == RQ_OK; t++) {
			jobs[t].s = s;
			jobs[t].seed = seed;
			rc = ws_new(s, 1, &jobs[t].w, e);
		}
		for (k = 0; k < count && rc == RQ_OK; k += (size_t)threads) {
			size_t nb = count - k < (size_t)threads ? count - k :
			    (size_t)threads, started = 0;
			for (t = 0; t < nb; t++) {
				jobs[t].index = index0 + k + t;
				if (pthread_create(&tid[t], NULL, job_run,
				    &jobs[t]) != 0) {
					rc = rq_err_set(e, RQ_ENOMEM, "cannot "
					    "start a thread");
					break;
				}
				started++;
			}
			for (t = 0; t < started; t++)
				pthread_join(tid[t], NULL);
			for (t = 0; t < started && rc == RQ_OK; t++)
				if ((rc = jobs[t].rc))
					*e = jobs[t].e;
			for (t = 0; t < nb && rc == RQ_OK; t++)
				for (ix = 0; ix < s->g.nx && rc == RQ_OK; ix++)
					rc = fn(ctx, k + t, ix, jobs[t].w->buf +
					    ix * ny, e);
		}
		for (t = 0; t < (size_t)threads; t++)
			ws_free(jobs[t].w);
		free(jobs);
		free(tid);
	}
	return rc;
}
