/*
 * mbd_ls.c — an equilibrating wrapper around a SUNDIALS direct linear
 * solver (SUNLinSol_KLU or SUNLinSol_Dense).
 *
 * The GGL iteration matrix dF/dy + cj dF/dy' mixes rows and columns of
 * very different sizes (cj ~ 1/h on the kinematic rows, masses and
 * inertias of grams and g cm^2, lever arms of centimetres) and its
 * condition number grows like cj^2: 1e16 for Andrews' mechanism at
 * h = 1e-6 s, although after row and column scaling it is 7e4 whatever
 * h is.  Unscaled, SUNLinSol_KLU finds the reciprocal condition
 * estimate below eps^(2/3) at every set-up and refactorises from
 * scratch.  So each set-up first equilibrates the matrix in place by
 * Ruiz's iteration (D. Ruiz, "A scaling algorithm to equilibrate both
 * rows and columns norms in matrices", RAL-TR-2001-034): rows and
 * columns divided by the square roots of their largest entries, a few
 * sweeps, scale factors rounded to powers of two so that scaling is
 * exact; each solve scales the right-hand side by R and the solution by
 * C.  The inner solver does the factorisation (KLU: symbolic analysis
 * once, numeric refactorisation thereafter).
 *
 * KLU gets the rows permuted to a zero-free diagonal first (a maximum
 * transversal, btf_l_maxtrans: Duff, ACM TOMS 7 (1981) 315-330), found
 * once from the pattern: the GGL matrix's multiplier rows have no
 * diagonal entry, so AMD's symmetric ordering of A + A^T (which assumes
 * diagonal pivots) met off-diagonal pivots in the factorisation and the
 * fill they bring.  KLU's own BTF does the same but also splits the
 * matrix into its strongly connected blocks, which Andrews' mechanism,
 * the corner and the slider-crank have (then the factors are KLU's to
 * solve with, below); the transversal alone keeps one block.  On the
 * vehicle nnz(L + U) 21.5 k -> 18.8 k.
 */
#include "mbd_int.h"

#include <float.h>
#include <limits.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <sundials/sundials_linearsolver.h>
#include <amd.h>
#include <btf.h>
#include <sunlinsol/sunlinsol_klu.h>
#ifdef __SSE2__
#include <emmintrin.h>
#endif
#include <sunmatrix/sunmatrix_dense.h>
#include <sunmatrix/sunmatrix_sparse.h>

/* Ruiz sweeps per set-up: on Andrews' iteration matrix at h = 1e-6 s,
 * three take the condition number from 1e16 to 1.6e6 and the range of
 * diag(U) to 1e-5, far above the eps^(2/3) at which KLU refactorises
 * (six sweeps: 1e5, hardly better). */
#define MBD_RUIZ_SWEEPS 3

/* KLU's factors after each set-up (P (Rs \ A) Q = L U, Rs in pivot
 * order), extracted and turned into rows: L's strict lower part and U's
 * strict upper part by rows (columns ascending), U's diagonal apart.  A
 * solve is then two sweeps of dot products gathered in a register
 * instead of KLU's column sweeps scattered through memory; every entry
 * of the solution takes the same subtractions in the same order as in
 * KLU.  The divisions are multiplications by reciprocals made once per
 * set-up (Udi, and Sb = R / Rs: the equilibrations of both sides in one
 * factor): U's diagonal divides on the back substitution's critical
 * path, each row waiting for the one before (the solution moves by an
 * ulp or so from KLU's bits). */
typedef struct ls_lu {
	long cap_l, cap_u, cap_r;
	SuiteSparse_long *Lp, *Li, *Up, *Ui, *P, *Q, *Rp, *Ri, *cnt;
	double *Lx, *Ux, *Ud, *Rs, *Rx, *y;
	double *Udi, *Sb;   /* 1 / Ud; R[P[k]] / Rs[k] */
	/* the rows for the solve: 32-bit column indices (half the index
	 * traffic; n < 2^31 checked), U's rows reversed so that both sweeps
	 * run forwards through memory in the order KLU subtracts */
	int32_t *li, *ui;
	long cap_li, cap_ui;
	/* klu_l_extract's output as it comes (rL*, rU*, rP, rQ), the
	 * pattern the maps were made for (s*), and the maps from its
	 * positions to the rows' (mapL; mapU, -1 - k for U's diagonal k):
	 * a refactorisation keeps the pattern, and its values are then
	 * scattered instead of sorted */
	SuiteSparse_long *rLp, *rLi, *rUp, *rUi, *rP, *rQ;
	SuiteSparse_long *sLp, *sLi, *sUp, *sUi, *sP, *sQ;
	double *rLx, *rUx;
	long *mapL, *mapU;
	long cap_rl, cap_ru;
	int mapped;
	int ok;             /* the arrays hold the current factors */
} ls_lu;

typedef struct ls_content {
	SUNLinearSolver inner;
	long n;
	double *R, *C, *rmax, *cmax;
	int sparse;
	ls_lu lu;
	/* the row transversal: row i of A is row match[i] of KLU's matrix,
	 * row r of KLU's matrix is row minv[r] of A (identity when A is
	 * structurally singular); mt the transversal found; ri0 the pattern's
	 * row indices */
	SuiteSparse_long *match, *minv, *ri0, *mt;
	double *tmp;
	long nnz0;
	double dense;       /* AMD's dense-row threshold in use */
	int mt_done;        /* the first set-up has chosen */
	int mt_ok;          /* a full transversal exists */
	int mt_on;          /* it is in use (else match is the identity) */
	void (*pre)(void *, double *), (*post)(void *, double *);
	void *tdata;
} ls_content;

#define LSC(S) ((ls_content *)(S)->content)

static SUNLinearSolver_Type
ls_gettype(SUNLinearSolver S)
{
	(void)S;
	return SUNLINEARSOLVER_DIRECT;
}

static SUNLinearSolver_ID
ls_getid(SUNLinearSolver S)
{
	(void)S;
	return SUNLINEARSOLVER_CUSTOM;
}

static int
ls_initialize(SUNLinearSolver S)
{
	return SUNLinSolInitialize(LSC(S)->inner);
}

/* 1/sqrt(m) rounded to a power of two (1 for an empty row). */
static double
pow2_rsqrt(double m)
{
	double y;
	int ex;

	if (!(m > 0) || !isfinite(m))
		return 1;
	y = 1 / sqrt(m);
	if (y >= DBL_MIN) {
		/* a normal y: its exponent bits alone (frexp and ldexp were
		 * calls, 100 k a run) */
		uint64_t b;
		memcpy(&b, &y, sizeof b);
		b &= (uint64_t)0x7ff << 52;
		memcpy(&y, &b, sizeof y);
		return y;
	}
	frexp(y, &ex);
	return ldexp(1.0, ex - 1);
}

/* The CSC matrix (p, i, x) of order n by rows, in place (columns
 * ascending within a row), through the scratch arrays of f. */
static void
to_rows(long n, SuiteSparse_long *p, SuiteSparse_long *i, double *x, ls_lu *f)
{
	long k, q, nz = p[n];

	for (k = 0; k <= n; k++)
		f->cnt[k] = 0;
	for (q = 0; q < nz; q++)
		f->cnt[i[q] + 1]++;
	for (k = 0; k < n; k++)
		f->cnt[k + 1] += f->cnt[k];
	for (k = 0; k <= n; k++)
		f->Rp[k] = f->cnt[k];
	for (k = 0; k < n; k++)
		for (q = p[k]; q < p[k + 1]; q++) {
			long d = f->cnt[i[q]]++;
			f->Ri[d] = k;
			f->Rx[d] = x[q];
		}
	memcpy(p, f->Rp, (size_t)(n + 1) * sizeof *p);
	memcpy(i, f->Ri, (size_t)nz * sizeof *i);
	memcpy(x, f->Rx, (size_t)nz * sizeof *x);
}

/* Makes the index and value arrays *i, *x hold at least need entries
 * (their contents are not kept); 0, or -1 out of memory. */
static int
grow(SuiteSparse_long **i, double **x, long *cap, long need)
{
	if (need <= *cap && *i && *x)
		return 0;
	free(*i);
	free(*x);
	*i = malloc((size_t)need * sizeof **i);
	*x = malloc((size_t)need * sizeof **x);
	*cap = *i && *x ? need : 0;
	return *cap ? 0 : -1;
}

/* Takes the diagonal out of the CSC matrix (p, i, x) of order n, keeping
 * the order of the other entries of each column: into d (n) if not
 * NULL (0 where a column has none), else dropped. */
static void
split_diag(long n, SuiteSparse_long *p, SuiteSparse_long *i, double *x,
    double *d)
{
	long k, q, e;

	for (k = 0, q = 0; k < n; k++) {
		e = p[k];
		p[k] = q;
		if (d)
			d[k] = 0;
		for (; e < p[k + 1]; e++)
			if (i[e] == k) {
				if (d)
					d[k] = x[e];
			} else {
				i[q] = i[e];
				x[q++] = x[e];
			}
	}
	p[n] = q;
}

/* Makes *i hold at least need 32-bit indices; 0, or -1 out of memory. */
static int
grow32(int32_t **i, long *cap, long need)
{
	if (need <= *cap && *i)
		return 0;
	free(*i);
	*i = malloc((size_t)(need > 0 ? need : 1) * sizeof **i);
	*cap = *i ? need : 0;
	return *i ? 0 : -1;
}

/* The row factors of f in the solve's form: L's column indices as 32
 * bits; each row of U reversed (values and indices, so that the
 * backward sweep's dot product walks forwards) with 32-bit indices.
 * 0, or -1 (out of memory, or n too large for 32 bits). */
static int
compact_rows(ls_lu *f, long n)
{
	long k, q, nl = f->Lp[n], nu = f->Up[n];

	if (n >= INT32_MAX || grow32(&f->li, &f->cap_li, nl) ||
	    grow32(&f->ui, &f->cap_ui, nu))
		return -1;
	for (q = 0; q < nl; q++)
		f->li[q] = (int32_t)f->Li[q];
	for (k = 0; k < n; k++) {
		long a = f->Up[k], b = f->Up[k + 1] - 1;
		for (; a < b; a++, b--) {
			double t = f->Ux[a];
			f->Ux[a] = f->Ux[b];
			f->Ux[b] = t;
			SuiteSparse_long u = f->Ui[a];
			f->Ui[a] = f->Ui[b];
			f->Ui[b] = u;
		}
	}
	for (q = 0; q < nu; q++)
		f->ui[q] = (int32_t)f->Ui[q];
	return 0;
}

/* s minus the dot product of x[0..m) with y gathered at ix[0..m), the
 * subtractions one after another in index order (the same bits as the
 * plain loop; unrolled by four for fewer branches).  Under SSE2 two
 * entries' values, indices and products go by one load or operation
 * (four loads for two entries instead of six; the solve 6 % faster,
 * the same bits). */
static inline double
row_sub(double s, const double *x, const int32_t *ix, const double *y,
    long m)
{
	long p = 0;

#ifdef __SSE2__
	for (; p + 4 <= m; p += 4) {
		uint64_t i01, i23;
		__m128d a, b;
		memcpy(&i01, ix + p, 8);
		memcpy(&i23, ix + p + 2, 8);
		a = _mm_mul_pd(_mm_loadu_pd(x + p), _mm_loadh_pd(_mm_load_sd(
		    y + (int32_t)i01), y + (int32_t)(i01 >> 32)));
		b = _mm_mul_pd(_mm_loadu_pd(x + p + 2), _mm_loadh_pd(_mm_load_sd(
		    y + (int32_t)i23), y + (int32_t)(i23 >> 32)));
		s -= _mm_cvtsd_f64(a);
		s -= _mm_cvtsd_f64(_mm_unpackhi_pd(a, a));
		s -= _mm_cvtsd_f64(b);
		s -= _mm_cvtsd_f64(_mm_unpackhi_pd(b, b));
	}
#else
	for (; p + 4 <= m; p += 4) {
		s -= x[p] * y[ix[p]];
		s -= x[p + 1] * y[ix[p + 1]];
		s -= x[p + 2] * y[ix[p + 2]];
		s -= x[p + 3] * y[ix[p + 3]];
	}
#endif
	for (; p < m; p++)
		s -= x[p] * y[ix[p]];
	return s;
}

/* Makes the raw and saved arrays hold need entries (L: which 0, U: 1);
 * 0, or -1 out of memory. */
static int
grow_raw(ls_lu *f, int which, long need)
{
	SuiteSparse_long **ri = which ? &f->rUi : &f->rLi;
	SuiteSparse_long **si = which ? &f->sUi : &f->sLi;
	double **rx = which ? &f->rUx : &f->rLx;
	long **map = which ? &f->mapU : &f->mapL;
	long *cap = which ? &f->cap_ru : &f->cap_rl;

	if (need <= *cap && *ri && *si && *rx && *map)
		return 0;
	free(*ri);
	free(*si);
	free(*rx);
	free(*map);
	*ri = malloc((size_t)need * sizeof **ri);
	*si = malloc((size_t)need * sizeof **si);
	*rx = malloc((size_t)need * sizeof **rx);
	*map = malloc((size_t)need * sizeof **map);
	f->mapped = 0;
	*cap = *ri && *si && *rx && *map ? need : 0;
	return *cap ? 0 : -1;
}

static int
same_longs(const SuiteSparse_long *a, const SuiteSparse_long *b, long n)
{
	return memcmp(a, b, (size_t)n * sizeof *a) == 0;
}

/* The rows' arrays of f from the raw factors: L's unit diagonal dropped,
 * U's into Ud, by rows (to_rows), U's rows reversed (compact_rows); run
 * on the entries' positions (1-based, 0: none) to make the maps. */
static int
lu_map(ls_content *c)
{
	ls_lu *f = &c->lu;
	long n = c->n, nl = (long)f->rLp[n], nu = (long)f->rUp[n], k, q;

	memcpy(f->Lp, f->rLp, (size_t)(n + 1) * sizeof *f->Lp);
	memcpy(f->Up, f->rUp, (size_t)(n + 1) * sizeof *f->Up);
	memcpy(f->Li, f->rLi, (size_t)nl * sizeof *f->Li);
	memcpy(f->Ui, f->rUi, (size_t)nu * sizeof *f->Ui);
	for (q = 0; q < nl; q++)
		f->Lx[q] = (double)(q + 1);
	for (q = 0; q < nu; q++)
		f->Ux[q] = (double)(q + 1);
	split_diag(n, f->Lp, f->Li, f->Lx, NULL);
	split_diag(n, f->Up, f->Ui, f->Ux, f->Ud);
	to_rows(n, f->Lp, f->Li, f->Lx, f);
	to_rows(n, f->Up, f->Ui, f->Ux, f);
	if (compact_rows(f, n))
		return -1;
	for (q = 0; q < nl; q++)
		f->mapL[q] = -1;        /* the unit diagonal */
	for (q = 0; q < nu; q++)
		f->mapU[q] = -1;
	for (q = 0; q < (long)f->Lp[n]; q++)
		f->mapL[(long)f->Lx[q] - 1] = q;
	for (q = 0; q < (long)f->Up[n]; q++)
		f->mapU[(long)f->Ux[q] - 1] = q;
	for (k = 0; k < n; k++) {
		if (f->Ud[k] == 0)
			return -1;      /* no diagonal: not KLU's U */
		f->mapU[(long)f->Ud[k] - 1] = -1 - k;
	}
	memcpy(f->sLp, f->rLp, (size_t)(n + 1) * sizeof *f->sLp);
	memcpy(f->sUp, f->rUp, (size_t)(n + 1) * sizeof *f->sUp);
	memcpy(f->sLi, f->rLi, (size_t)nl * sizeof *f->sLi);
	memcpy(f->sUi, f->rUi, (size_t)nu * sizeof *f->sUi);
	memcpy(f->sP, f->rP, (size_t)n * sizeof *f->sP);
	memcpy(f->sQ, f->rQ, (size_t)n * sizeof *f->sQ);
	/* KLU's pivot rows in A's numbering */
	for (k = 0; k < n; k++) {
		f->P[k] = c->minv[f->rP[k]];
		f->Q[k] = f->rQ[k];
	}
	f->mapped = 1;
	return 0;
}

/* Extracts the KLU factors into c->lu (c->lu.ok = 0 when that fails: the
 * solves then go through KLU). */
static void
lu_extract(ls_content *c)
{
	ls_lu *f = &c->lu;
	klu_l_numeric *N = SUNLinSol_KLUGetNumeric(c->inner);
	klu_l_symbolic *Sy = SUNLinSol_KLUGetSymbolic(c->inner);
	klu_l_common *Cm = SUNLinSol_KLUGetCommon(c->inner);
	long n = c->n, nl, nu, q;

	f->ok = 0;
	if (!N || !Sy || !Cm || Sy->nblocks != 1 || N->nzoff != 0)
		return;
	if (grow(&f->Li, &f->Lx, &f->cap_l, N->lnz) ||
	    grow(&f->Ui, &f->Ux, &f->cap_u, N->unz) ||
	    grow(&f->Ri, &f->Rx, &f->cap_r, N->lnz > N->unz ? N->lnz : N->unz) ||
	    grow_raw(f, 0, N->lnz) || grow_raw(f, 1, N->unz))
		return;
	if (!f->Lp) {
		f->Lp = malloc((size_t)(n + 1) * sizeof *f->Lp);
		f->Up = malloc((size_t)(n + 1) * sizeof *f->Up);
		f->P = malloc((size_t)n * sizeof *f->P);
		f->Q = malloc((size_t)n * sizeof *f->Q);
		f->Ud = malloc((size_t)n * sizeof *f->Ud);
		f->Rs = malloc((size_t)n * sizeof *f->Rs);
		f->y = malloc((size_t)n * sizeof *f->y);
		f->Udi = malloc((size_t)n * sizeof *f->Udi);
		f->Sb = malloc((size_t)n * sizeof *f->Sb);
		f->Rp = malloc((size_t)(n + 1) * sizeof *f->Rp);
		f->cnt = malloc((size_t)(n + 1) * sizeof *f->cnt);
		f->rLp = malloc((size_t)(n + 1) * sizeof *f->rLp);
		f->rUp = malloc((size_t)(n + 1) * sizeof *f->rUp);
		f->sLp = malloc((size_t)(n + 1) * sizeof *f->sLp);
		f->sUp = malloc((size_t)(n + 1) * sizeof *f->sUp);
		f->rP = malloc((size_t)n * sizeof *f->rP);
		f->rQ = malloc((size_t)n * sizeof *f->rQ);
		f->sP = malloc((size_t)n * sizeof *f->sP);
		f->sQ = malloc((size_t)n * sizeof *f->sQ);
	}
	if (!f->Lp || !f->Up || !f->P || !f->Q || !f->Ud || !f->Rs || !f->y ||
	    !f->Udi || !f->Sb ||
	    !f->Rp || !f->cnt || !f->rLp || !f->rUp || !f->sLp || !f->sUp ||
	    !f->rP || !f->rQ || !f->sP || !f->sQ)
		return;
	if (!klu_l_extract(N, Sy, f->rLp, f->rLi, f->rLx, f->rUp, f->rUi,
	    f->rUx, NULL, NULL, NULL, f->rP, f->rQ, f->Rs, NULL, Cm))
		return;
	nl = (long)f->rLp[n];
	nu = (long)f->rUp[n];
	if (!(f->mapped && same_longs(f->rLp, f->sLp, n + 1) &&
	    same_longs(f->rUp, f->sUp, n + 1) && same_longs(f->rLi, f->sLi, nl) &&
	    same_longs(f->rUi, f->sUi, nu) && same_longs(f->rP, f->sP, n) &&
	    same_longs(f->rQ, f->sQ, n))) {
		f->mapped = 0;
		if (lu_map(c))
			return;
	}
	for (q = 0; q < nl; q++)
		if (f->mapL[q] >= 0)
			f->Lx[f->mapL[q]] = f->rLx[q];
	for (q = 0; q < nu; q++) {
		long t = f->mapU[q];
		if (t >= 0)
			f->Ux[t] = f->rUx[q];
		else
			f->Ud[-1 - t] = f->rUx[q];
	}
	for (q = 0; q < n; q++) {
		f->Udi[q] = 1 / f->Ud[q];
		f->Sb[q] = c->R[f->P[q]] / f->Rs[q];
	}
	f->ok = 1;
}

/* Finds the row transversal of the pattern of A (c->match, minv, ri0)
 * and makes the identity the renaming (c->match[i] = i); 0, or -1 out of
 * memory. */
static int
transversal_find(ls_content *c, SUNMatrix A)
{
	sunindextype *cp = SUNSparseMatrix_IndexPointers(A);
	sunindextype *ri = SUNSparseMatrix_IndexValues(A);
	long n = c->n, nnz = (long)cp[n], k, got;
	SuiteSparse_long *Ap, *Ai, *work;
	double wk;

	free(c->ri0);
	c->ri0 = malloc((size_t)(nnz > 0 ? nnz : 1) * sizeof *c->ri0);
	Ap = malloc((size_t)(n + 1) * sizeof *Ap);
	Ai = malloc((size_t)(nnz > 0 ? nnz : 1) * sizeof *Ai);
	work = malloc((size_t)(5 * n > 0 ? 5 * n : 1) * sizeof *work);
	if (!c->ri0 || !Ap || !Ai || !work) {
		free(Ap);
		free(Ai);
		free(work);
		return -1;
	}
	for (k = 0; k <= n; k++)
		Ap[k] = (SuiteSparse_long)cp[k];
	for (k = 0; k < nnz; k++)
		c->ri0[k] = Ai[k] = (SuiteSparse_long)ri[k];
	got = (long)btf_l_maxtrans(n, n, Ap, Ai, 0, &wk, c->mt, work);
	free(Ap);
	free(Ai);
	free(work);
	c->nnz0 = nnz;
	c->mt_ok = got == n;   /* else structurally singular: none */
	return 0;
}

/* The renaming: the transversal (use != 0) or the identity. */
static void
transversal_use(ls_content *c, int use)
{
	long k;

	for (k = 0; k < c->n; k++)
		c->match[k] = use && c->mt_ok ? c->mt[k] : k;
	for (k = 0; k < c->n; k++)
		c->minv[c->match[k]] = k;
	c->mt_on = use && c->mt_ok;
}

/* A's row indices renamed by c->match. */
static void
transversal_apply(ls_content *c, SUNMatrix A)
{
	sunindextype *ri = SUNSparseMatrix_IndexValues(A);
	long k;

	for (k = 0; k < c->nnz0; k++)
		ri[k] = (sunindextype)c->match[c->ri0[k]];
}

/* nnz(L) + nnz(U) of KLU's current factors (LONG_MAX if none). */
static long
klu_fill(ls_content *c)
{
	klu_l_numeric *N = SUNLinSol_KLUGetNumeric(c->inner);

	return N ? (long)(N->lnz + N->unz) : LONG_MAX;
}

/* AMD's dense-row thresholds the first set-up tries (AMD_DENSE: rows
 * and columns of more than dense sqrt(n) entries are ordered last):
 * AMD's default, and half of it.  The vehicle's chassis couples to a
 * hundred unknowns or more; at half the default its rows go last and
 * nnz(L + U) falls 18.8 k -> 16.8 k. */
static const double ls_dense[] = { AMD_DEFAULT_DENSE, AMD_DEFAULT_DENSE / 2 };

/* KLU's user ordering (Common->ordering = 3): AMD with the dense-row
 * threshold at Common->user_data; returns AMD's nnz(L) estimate, 0 on
 * failure (klu_l_analyze's contract). */
static SuiteSparse_long
amd_dense_order(SuiteSparse_long n, SuiteSparse_long *Ap,
    SuiteSparse_long *Ai, SuiteSparse_long *Perm, klu_l_common *Cm)
{
	double Control[AMD_CONTROL], Info[AMD_INFO];

	amd_l_defaults(Control);
	Control[AMD_DENSE] = *(const double *)Cm->user_data;
	if (amd_l_order(n, Ap, Ai, Perm, Control, Info) < AMD_OK)
		return 0;
	return (SuiteSparse_long)Info[AMD_LNZ] + n;
}

/* One trial of the first set-up: the transversal or not (k / 2) and
 * AMD's dense threshold ls_dense[k % 2]; a fresh analysis unless first
 * (SUNLinSol_KLUReInit). */
static int
setup_trial(ls_content *c, SUNMatrix A, int k, int first)
{
	klu_l_common *Cm = SUNLinSol_KLUGetCommon(c->inner);

	transversal_use(c, k / 2);
	transversal_apply(c, A);
	c->dense = ls_dense[k % 2];
	Cm->ordering = 3;
	Cm->user_order = amd_dense_order;
	Cm->user_data = &c->dense;
	if (!first && SUNLinSol_KLUReInit(c->inner, A, c->nnz0,
	    SUNKLU_REINIT_PARTIAL) != 0)
		return -1;
	return SUNLinSolSetup(c->inner, A);
}

/* The first KLU set-up: factorised without and with the transversal,
 * each with AMD's default and half dense threshold, and kept with the
 * one of least fill (the identity and the default on ties; the others'
 * analyses dropped by SUNLinSol_KLUReInit).  A's values are not changed
 * by a factorisation. */
static int
first_setup(ls_content *c, SUNMatrix A)
{
	long fill, best = LONG_MAX;
	int rc, k, kbest = 0, last = -1;

	if (transversal_find(c, A))
		return -1;
	c->mt_done = 1;
	for (k = 0; k < 4; k++) {
		if (k >= 2 && !c->mt_ok)
			break;
		if ((rc = setup_trial(c, A, k, last < 0)) != 0)
			return rc;
		last = k;
		fill = klu_fill(c);
		if (fill < best) {
			best = fill;
			kbest = k;
		}
	}
	return kbest == last ? 0 : setup_trial(c, A, kbest, 0);
}

static int
ls_setup(SUNLinearSolver S, SUNMatrix A)
{
	ls_content *c = LSC(S);
	long n = c->n, i, j, k, sweep;
	int rc;

	for (i = 0; i < n; i++)
		c->R[i] = c->C[i] = 1;
	for (sweep = 0; sweep < MBD_RUIZ_SWEEPS; sweep++) {
		for (i = 0; i < n; i++)
			c->rmax[i] = c->cmax[i] = 0;
		if (c->sparse) {
			sunindextype *cp = SUNSparseMatrix_IndexPointers(A);
			sunindextype *ri = SUNSparseMatrix_IndexValues(A);
			double *v = SUNSparseMatrix_Data(A);
			for (j = 0; j < n; j++)
				for (k = cp[j]; k < cp[j + 1]; k++) {
					double a = fabs(v[k]);
					if (a > c->rmax[ri[k]])
						c->rmax[ri[k]] = a;
					if (a > c->cmax[j])
						c->cmax[j] = a;
				}
		} else {
			double *v = SUNDenseMatrix_Data(A);
			for (j = 0; j < n; j++)
				for (i = 0; i < n; i++) {
					double a = fabs(v[j * n + i]);
					if (a > c->rmax[i])
						c->rmax[i] = a;
					if (a > c->cmax[j])
						c->cmax[j] = a;
				}
		}
		for (i = 0; i < n; i++) {
			c->rmax[i] = pow2_rsqrt(c->rmax[i]);
			c->cmax[i] = pow2_rsqrt(c->cmax[i]);
			c->R[i] *= c->rmax[i];
			c->C[i] *= c->cmax[i];
		}
		if (c->sparse) {
			sunindextype *cp = SUNSparseMatrix_IndexPointers(A);
			sunindextype *ri = SUNSparseMatrix_IndexValues(A);
			double *v = SUNSparseMatrix_Data(A);
			for (j = 0; j < n; j++)
				for (k = cp[j]; k < cp[j + 1]; k++)
					v[k] *= c->rmax[ri[k]] * c->cmax[j];
		} else {
			double *v = SUNDenseMatrix_Data(A);
			for (j = 0; j < n; j++)
				for (i = 0; i < n; i++)
					v[j * n + i] *= c->rmax[i] * c->cmax[j];
		}
	}
	if (c->sparse && !c->mt_done) {
		if ((rc = first_setup(c, A)) != 0)
			return rc;
	} else {
		if (c->sparse)
			transversal_apply(c, A);
		if ((rc = SUNLinSolSetup(c->inner, A)) != 0)
			return rc;
	}
	if (c->sparse)
		lu_extract(c);
	return 0;
}

static int
ls_solve(SUNLinearSolver S, SUNMatrix A, N_Vector x, N_Vector b, realtype tol)
{
	ls_content *c = LSC(S);
	double *xd = N_VGetArrayPointer(x);
	const double *bd = N_VGetArrayPointer(b);
	long i;
	int rc;

	if (c->pre) {
		/* the solves below work in place: x may be b */
		if (xd != bd)
			memcpy(xd, bd, (size_t)c->n * sizeof *xd);
		c->pre(c->tdata, xd);
		bd = xd;
	}
	rc = 0;
	if (c->sparse && c->lu.ok) {
		/* x = C Q U^-1 L^-1 P Rs^-1 R b, as KLU's solve does it (the
		 * divisions by reciprocals) */
		const ls_lu *f = &c->lu;
		double *y = f->y;
		long k, p;

		for (k = 0; k < c->n; k++)
			y[k] = f->Sb[k] * bd[f->P[k]];
		for (k = 0; k < c->n; k++) {
			p = f->Lp[k];
			y[k] = row_sub(y[k], f->Lx + p, f->li + p, y,
			    f->Lp[k + 1] - p);
		}
		for (k = c->n - 1; k >= 0; k--) {
			p = f->Up[k];
			y[k] = row_sub(y[k], f->Ux + p, f->ui + p, y,
			    f->Up[k + 1] - p) * f->Udi[k];
		}
		for (k = 0; k < c->n; k++)
			xd[f->Q[k]] = y[k] * c->C[f->Q[k]];
	} else {
		if (c->sparse && c->mt_on) {
			for (i = 0; i < c->n; i++)
				c->tmp[c->match[i]] = c->R[i] * bd[i];
			memcpy(xd, c->tmp, (size_t)c->n * sizeof *xd);
		} else {
			for (i = 0; i < c->n; i++)
				xd[i] = c->R[i] * bd[i];
		}
		if ((rc = SUNLinSolSolve(c->inner, A, x, x, tol)) != 0)
			return rc;
		for (i = 0; i < c->n; i++)
			xd[i] *= c->C[i];
	}
	if (c->post)
		c->post(c->tdata, xd);
	return rc;
}

void
mbd_ls_set_transform(SUNLinearSolver S, void (*pre)(void *, double *),
    void (*post)(void *, double *), void *data)
{
	ls_content *c = LSC(S);

	c->pre = pre;
	c->post = post;
	c->tdata = data;
}

static sunindextype
ls_lastflag(SUNLinearSolver S)
{
	return SUNLinSolLastFlag(LSC(S)->inner);
}

static int
ls_free(SUNLinearSolver S)
{
	ls_content *c;

	if (!S)
		return 0;
	c = LSC(S);
	if (c) {
		SUNLinSolFree(c->inner);
		free(c->lu.Lp);
		free(c->lu.Li);
		free(c->lu.Lx);
		free(c->lu.Up);
		free(c->lu.Ui);
		free(c->lu.Ux);
		free(c->lu.Ud);
		free(c->lu.P);
		free(c->lu.Q);
		free(c->lu.Rs);
		free(c->lu.y);
		free(c->lu.Udi);
		free(c->lu.Sb);
		free(c->lu.Rp);
		free(c->lu.Ri);
		free(c->lu.Rx);
		free(c->lu.cnt);
		free(c->lu.li);
		free(c->lu.ui);
		free(c->lu.rLp);
		free(c->lu.rLi);
		free(c->lu.rLx);
		free(c->lu.rUp);
		free(c->lu.rUi);
		free(c->lu.rUx);
		free(c->lu.rP);
		free(c->lu.rQ);
		free(c->lu.sLp);
		free(c->lu.sLi);
		free(c->lu.sUp);
		free(c->lu.sUi);
		free(c->lu.sP);
		free(c->lu.sQ);
		free(c->lu.mapL);
		free(c->lu.mapU);
		free(c->match);
		free(c->mt);
		free(c->minv);
		free(c->ri0);
		free(c->tmp);
		free(c->R);
		free(c->C);
		free(c->rmax);
		free(c->cmax);
		free(c);
	}
	S->content = NULL;
	SUNLinSolFreeEmpty(S);
	return 0;
}

SUNLinearSolver
mbd_ls_new(SUNLinearSolver inner, long n, int sparse, SUNContext ctx)
{
	SUNLinearSolver S;
	ls_content *c;

	if (!inner)
		return NULL;
	if (!(S = SUNLinSolNewEmpty(ctx))) {
		SUNLinSolFree(inner);
		return NULL;
	}
	c = calloc(1, sizeof *c);
	if (c) {
		c->R = malloc((size_t)n * sizeof *c->R);
		c->C = malloc((size_t)n * sizeof *c->C);
		c->rmax = malloc((size_t)n * sizeof *c->rmax);
		c->cmax = malloc((size_t)n * sizeof *c->cmax);
		c->match = malloc((size_t)n * sizeof *c->match);
		c->mt = malloc((size_t)n * sizeof *c->mt);
		c->minv = malloc((size_t)n * sizeof *c->minv);
		c->tmp = malloc((size_t)n * sizeof *c->tmp);
	}
	if (!c || !c->R || !c->C || !c->rmax || !c->cmax || !c->match ||
	    !c->mt || !c->minv || !c->tmp) {
		if (c) {
			free(c->match);
			free(c->mt);
			free(c->minv);
			free(c->tmp);
			free(c->R);
			free(c->C);
			free(c->rmax);
			free(c->cmax);
			free(c);
		}
		SUNLinSolFree(inner);
		SUNLinSolFreeEmpty(S);
		return NULL;
	}
	c->inner = inner;
	c->n = n;
	c->sparse = sparse;
	S->content = c;
	S->ops->gettype = ls_gettype;
	S->ops->getid = ls_getid;
	S->ops->initialize = ls_initialize;
	S->ops->setup = ls_setup;
	S->ops->solve = ls_solve;
	S->ops->lastflag = ls_lastflag;
	S->ops->free = ls_free;
	return S;
}
