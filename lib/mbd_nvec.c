/*
 * mbd_nvec.c — compiled vector kernels for the serial N_Vector that
 * IDA integrates.
 *
 * Why: Debian's SUNDIALS 6.4 libraries are built without optimisation
 * (every local lives on the stack; N_VScale_Serial costs about 15
 * instructions per element), and on a mechanism as small as Andrews'
 * (180 unknowns) IDA's vector operations were 45 % of the run (callgrind,
 * BENCHMARKS.md).  An N_Vector's operations are a table of function
 * pointers that SUNDIALS copies to every clone (N_VCloneEmpty), so
 * replacing the entries of the vector IDA is initialised with gives all
 * of IDA's work vectors these kernels.  Each one computes what the
 * serial implementation computes (SUNDIALS 6.4 nvector_serial.c
 * semantics; same summation order for the norms), so results agree to
 * the last bit or within an ulp where a product is fused differently;
 * t_mbd_nvec checks every kernel against the library's own.
 *
 * Only the operations IDA, its Newton solver and its linear-solver
 * interface call are replaced; the rest stay the library's.
 */
#include <math.h>

#include <nvector/nvector_serial.h>

#include "mbd_int.h"

#define LEN(v) NV_LENGTH_S(v)
#define DAT(v) NV_DATA_S(v)

static void
nv_linearsum(realtype a, N_Vector x, realtype b, N_Vector y, N_Vector z)
{
	sunindextype i, n = LEN(x);
	const realtype *xd = DAT(x), *yd = DAT(y);
	realtype *zd = DAT(z);

	if (a == 1.0 && b == 1.0)
		for (i = 0; i < n; i++)
			zd[i] = xd[i] + yd[i];
	else if (a == 1.0 && b == -1.0)
		for (i = 0; i < n; i++)
			zd[i] = xd[i] - yd[i];
	else if (a == -1.0 && b == 1.0)
		for (i = 0; i < n; i++)
			zd[i] = yd[i] - xd[i];
	else if (a == 1.0)
		for (i = 0; i < n; i++)
			zd[i] = xd[i] + b * yd[i];
	else if (b == 1.0)
		for (i = 0; i < n; i++)
			zd[i] = a * xd[i] + yd[i];
	else if (a == -1.0)
		for (i = 0; i < n; i++)
			zd[i] = b * yd[i] - xd[i];
	else if (b == -1.0)
		for (i = 0; i < n; i++)
			zd[i] = a * xd[i] - yd[i];
	else if (a == b)
		for (i = 0; i < n; i++)
			zd[i] = a * (xd[i] + yd[i]);
	else if (a == -b)
		for (i = 0; i < n; i++)
			zd[i] = a * (xd[i] - yd[i]);
	else
		for (i = 0; i < n; i++)
			zd[i] = a * xd[i] + b * yd[i];
}

static void
nv_const(realtype c, N_Vector z)
{
	sunindextype i, n = LEN(z);
	realtype *zd = DAT(z);

	for (i = 0; i < n; i++)
		zd[i] = c;
}

static void
nv_prod(N_Vector x, N_Vector y, N_Vector z)
{
	sunindextype i, n = LEN(x);
	const realtype *xd = DAT(x), *yd = DAT(y);
	realtype *zd = DAT(z);

	for (i = 0; i < n; i++)
		zd[i] = xd[i] * yd[i];
}

static void
nv_div(N_Vector x, N_Vector y, N_Vector z)
{
	sunindextype i, n = LEN(x);
	const realtype *xd = DAT(x), *yd = DAT(y);
	realtype *zd = DAT(z);

	for (i = 0; i < n; i++)
		zd[i] = xd[i] / yd[i];
}

static void
nv_scale(realtype c, N_Vector x, N_Vector z)
{
	sunindextype i, n = LEN(x);
	const realtype *xd = DAT(x);
	realtype *zd = DAT(z);

	if (c == 1.0) {
		if (z != x)
			for (i = 0; i < n; i++)
				zd[i] = xd[i];
	} else if (c == -1.0) {
		for (i = 0; i < n; i++)
			zd[i] = -xd[i];
	} else {
		for (i = 0; i < n; i++)
			zd[i] = c * xd[i];
	}
}

static void
nv_abs(N_Vector x, N_Vector z)
{
	sunindextype i, n = LEN(x);
	const realtype *xd = DAT(x);
	realtype *zd = DAT(z);

	for (i = 0; i < n; i++)
		zd[i] = fabs(xd[i]);
}

static void
nv_inv(N_Vector x, N_Vector z)
{
	sunindextype i, n = LEN(x);
	const realtype *xd = DAT(x);
	realtype *zd = DAT(z);

	for (i = 0; i < n; i++)
		zd[i] = 1.0 / xd[i];
}

static void
nv_addconst(N_Vector x, realtype b, N_Vector z)
{
	sunindextype i, n = LEN(x);
	const realtype *xd = DAT(x);
	realtype *zd = DAT(z);

	for (i = 0; i < n; i++)
		zd[i] = xd[i] + b;
}

static realtype
nv_dotprod(N_Vector x, N_Vector y)
{
	sunindextype i, n = LEN(x);
	const realtype *xd = DAT(x), *yd = DAT(y);
	realtype s = 0;

	for (i = 0; i < n; i++)
		s += xd[i] * yd[i];
	return s;
}

static realtype
nv_maxnorm(N_Vector x)
{
	sunindextype i, n = LEN(x);
	const realtype *xd = DAT(x);
	realtype m = 0;

	for (i = 0; i < n; i++)
		if (fabs(xd[i]) > m)
			m = fabs(xd[i]);
	return m;
}

static realtype
nv_wsqrsum(N_Vector x, N_Vector w)
{
	sunindextype i, n = LEN(x);
	const realtype *xd = DAT(x), *wd = DAT(w);
	realtype s = 0, p;

	for (i = 0; i < n; i++) {
		p = xd[i] * wd[i];
		s += p * p;
	}
	return s;
}

static realtype
nv_wsqrsummask(N_Vector x, N_Vector w, N_Vector id)
{
	sunindextype i, n = LEN(x);
	const realtype *xd = DAT(x), *wd = DAT(w), *md = DAT(id);
	realtype s = 0, p;

	for (i = 0; i < n; i++)
		if (md[i] > 0.0) {
			p = xd[i] * wd[i];
			s += p * p;
		}
	return s;
}

static realtype
nv_wrmsnorm(N_Vector x, N_Vector w)
{
	return sqrt(nv_wsqrsum(x, w) / (realtype)LEN(x));
}

static realtype
nv_wrmsnormmask(N_Vector x, N_Vector w, N_Vector id)
{
	return sqrt(nv_wsqrsummask(x, w, id) / (realtype)LEN(x));
}

static realtype
nv_min(N_Vector x)
{
	sunindextype i, n = LEN(x);
	const realtype *xd = DAT(x);
	realtype m = xd[0];

	for (i = 1; i < n; i++)
		if (xd[i] < m)
			m = xd[i];
	return m;
}

static void
nv_compare(realtype c, N_Vector x, N_Vector z)
{
	sunindextype i, n = LEN(x);
	const realtype *xd = DAT(x);
	realtype *zd = DAT(z);

	for (i = 0; i < n; i++)
		zd[i] = fabs(xd[i]) >= c ? 1.0 : 0.0;
}

static booleantype
nv_invtest(N_Vector x, N_Vector z)
{
	sunindextype i, n = LEN(x);
	const realtype *xd = DAT(x);
	realtype *zd = DAT(z);
	booleantype ok = SUNTRUE;

	for (i = 0; i < n; i++) {
		if (xd[i] == 0.0)
			ok = SUNFALSE;
		else
			zd[i] = 1.0 / xd[i];
	}
	return ok;
}

/* z = sum c[k] X[k], accumulated left to right as the library's
 * fallback (N_VScale then N_VLinearSum) does. */
static int
nv_lincomb(int nv, realtype *c, N_Vector *X, N_Vector z)
{
	sunindextype i, n = LEN(z);
	realtype *zd = DAT(z);
	int k;

	if (nv < 1)
		return -1;
	if (nv == 1) {
		nv_scale(c[0], X[0], z);
		return 0;
	}
	if (X[0] == z) {
		/* z = c0 z + sum: the library scales z in place first */
		if (c[0] != 1.0)
			nv_scale(c[0], z, z);
		for (k = 1; k < nv; k++) {
			const realtype *xd = DAT(X[k]);
			realtype ck = c[k];
			for (i = 0; i < n; i++)
				zd[i] += ck * xd[i];
		}
		return 0;
	}
	{
		const realtype *x0 = DAT(X[0]), *x1 = DAT(X[1]);
		realtype c0 = c[0], c1 = c[1];
		for (i = 0; i < n; i++)
			zd[i] = c0 * x0[i] + c1 * x1[i];
	}
	for (k = 2; k < nv; k++) {
		const realtype *xd = DAT(X[k]);
		realtype ck = c[k];
		for (i = 0; i < n; i++)
			zd[i] += ck * xd[i];
	}
	return 0;
}

/* Z[k] = a[k] x + Y[k] */
static int
nv_scaleaddmulti(int nv, realtype *a, N_Vector x, N_Vector *Y, N_Vector *Z)
{
	int k;

	for (k = 0; k < nv; k++)
		nv_linearsum(a[k], x, 1.0, Y[k], Z[k]);
	return 0;
}

static int
nv_dotprodmulti(int nv, N_Vector x, N_Vector *Y, realtype *d)
{
	int k;

	for (k = 0; k < nv; k++)
		d[k] = nv_dotprod(x, Y[k]);
	return 0;
}

static int
nv_linsumarray(int nv, realtype a, N_Vector *X, realtype b, N_Vector *Y,
    N_Vector *Z)
{
	int k;

	for (k = 0; k < nv; k++)
		nv_linearsum(a, X[k], b, Y[k], Z[k]);
	return 0;
}

static int
nv_scalearray(int nv, realtype *c, N_Vector *X, N_Vector *Z)
{
	int k;

	for (k = 0; k < nv; k++)
		nv_scale(c[k], X[k], Z[k]);
	return 0;
}

static int
nv_constarray(int nv, realtype c, N_Vector *Z)
{
	int k;

	for (k = 0; k < nv; k++)
		nv_const(c, Z[k]);
	return 0;
}

static int
nv_wrmsarray(int nv, N_Vector *X, N_Vector *W, realtype *m)
{
	int k;

	for (k = 0; k < nv; k++)
		m[k] = nv_wrmsnorm(X[k], W[k]);
	return 0;
}

static int
nv_wrmsmaskarray(int nv, N_Vector *X, N_Vector *W, N_Vector id,
    realtype *m)
{
	int k;

	for (k = 0; k < nv; k++)
		m[k] = nv_wrmsnormmask(X[k], W[k], id);
	return 0;
}

void
mbd_nvec_fast(N_Vector v)
{
	N_Vector_Ops o = v->ops;

	o->nvlinearsum = nv_linearsum;
	o->nvconst = nv_const;
	o->nvprod = nv_prod;
	o->nvdiv = nv_div;
	o->nvscale = nv_scale;
	o->nvabs = nv_abs;
	o->nvinv = nv_inv;
	o->nvaddconst = nv_addconst;
	o->nvdotprod = nv_dotprod;
	o->nvmaxnorm = nv_maxnorm;
	o->nvwrmsnorm = nv_wrmsnorm;
	o->nvwrmsnormmask = nv_wrmsnormmask;
	o->nvmin = nv_min;
	o->nvcompare = nv_compare;
	o->nvinvtest = nv_invtest;
	o->nvlinearcombination = nv_lincomb;
	o->nvscaleaddmulti = nv_scaleaddmulti;
	o->nvdotprodmulti = nv_dotprodmulti;
	o->nvlinearsumvectorarray = nv_linsumarray;
	o->nvscalevectorarray = nv_scalearray;
	o->nvconstvectorarray = nv_constarray;
	o->nvwrmsnormvectorarray = nv_wrmsarray;
	o->nvwrmsnormmaskvectorarray = nv_wrmsmaskarray;
	o->nvdotprodlocal = nv_dotprod;
	o->nvmaxnormlocal = nv_maxnorm;
	o->nvminlocal = nv_min;
	o->nvinvtestlocal = nv_invtest;
	o->nvwsqrsumlocal = nv_wsqrsum;
	o->nvwsqrsummasklocal = nv_wsqrsummask;
}
