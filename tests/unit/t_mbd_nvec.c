/*
 * t_mbd_nvec.c — the compiled vector kernels IDA runs on (mbd_nvec.c)
 * against SUNDIALS' own serial implementation as the peer: every
 * replaced operation, on random vectors, with the special coefficients
 * the library treats separately (1, -1, a = b, a = -b) and with the
 * output aliasing an input.  Results must be bit-identical (same
 * arithmetic in the same order), except the fused linear combinations,
 * which agree within 2 ulp.
 */
#include <stdio.h>
#include <stdlib.h>

#include <nvector/nvector_serial.h>

#include "mbd_int.h"
#include "tap.h"

#define N 37

static unsigned long long seed = 99;

static double
rnd(void)
{
	seed = seed * 6364136223846793005ULL + 1442695040888963407ULL;
	return (double)(seed >> 11) / 9007199254740992.0 * 2 - 1;
}

static SUNContext ctx;

/* a library vector and a fast one with the same random contents */
static void
pair(N_Vector *lib, N_Vector *fast, int positive)
{
	int i;
	*lib = N_VNew_Serial(N, ctx);
	*fast = N_VNew_Serial(N, ctx);
	mbd_nvec_fast(*fast);
	for (i = 0; i < N; i++) {
		double v = rnd();
		if (positive)
			v = fabs(v) + 0.1;
		if (i == 5 && !positive)
			v = 0;
		{ N_Vector a = *lib, f = *fast; NV_Ith_S(a, i) = NV_Ith_S(f, i) = v; }
	}
}

static int
same(N_Vector a, N_Vector b, double ulps)
{
	int i;
	for (i = 0; i < N; i++) {
		double x = NV_Ith_S(a, i), y = NV_Ith_S(b, i);
		if (ulps == 0 ? x != y :
		    fabs(x - y) > ulps * 2.2e-16 * fmax(fabs(x), 1e-300) + 1e-300)
			return 0;
	}
	return 1;
}

int
main(void)
{
	N_Vector xl, xf, yl, yf, zl, zf, wl, wf, ml, mf;
	double coef[][2] = { { 1, 1 }, { 1, -1 }, { -1, 1 }, { 1, 0.3 },
		{ 0.3, 1 }, { -1, 0.7 }, { 0.7, -1 }, { -1, -1 }, { 0.4, 0.4 },
		{ 0.4, -0.4 }, { 0.3, -2.5 } };
	size_t k;
	int i;

	if (SUNContext_Create(NULL, &ctx) != 0) {
		printf("not ok - SUNContext_Create\n");
		return 1;
	}
	pair(&xl, &xf, 0);
	pair(&yl, &yf, 0);
	pair(&zl, &zf, 0);
	pair(&wl, &wf, 1);
	pair(&ml, &mf, 0);
	for (i = 0; i < N; i++)
		NV_Ith_S(ml, i) = NV_Ith_S(mf, i) = i % 3 ? 1.0 : 0.0;

	/* clones inherit the kernels */
	{
		N_Vector c = N_VClone(xf);
		OK(c->ops->nvlinearsum == xf->ops->nvlinearsum &&
		    c->ops->nvlinearsum != xl->ops->nvlinearsum,
		    "clones of a fast vector use the fast kernels");
		N_VDestroy(c);
	}

	for (k = 0; k < sizeof coef / sizeof coef[0]; k++) {
		double a = coef[k][0], b = coef[k][1];
		N_VLinearSum(a, xl, b, yl, zl);
		N_VLinearSum(a, xf, b, yf, zf);
		OK(same(zl, zf, 0), "linearsum a=%g b=%g", a, b);
		/* aliased: z = y, z = x */
		N_VScale(1, yl, zl); N_VScale(1, yf, zf);
		N_VLinearSum(a, xl, b, zl, zl);
		N_VLinearSum(a, xf, b, zf, zf);
		OK(same(zl, zf, 0), "linearsum a=%g b=%g into y", a, b);
		N_VScale(1, xl, zl); N_VScale(1, xf, zf);
		N_VLinearSum(a, zl, b, yl, zl);
		N_VLinearSum(a, zf, b, yf, zf);
		OK(same(zl, zf, 0), "linearsum a=%g b=%g into x", a, b);
	}
	{
		double cs[] = { 1, -1, 0.37 };
		for (k = 0; k < 3; k++) {
			N_VScale(cs[k], xl, zl);
			N_VScale(cs[k], xf, zf);
			OK(same(zl, zf, 0), "scale %g", cs[k]);
			N_VScale(cs[k], zl, zl);
			N_VScale(cs[k], zf, zf);
			OK(same(zl, zf, 0), "scale %g in place", cs[k]);
		}
	}
	N_VConst(2.5, zl); N_VConst(2.5, zf);
	OK(same(zl, zf, 0), "const");
	N_VProd(xl, yl, zl); N_VProd(xf, yf, zf);
	OK(same(zl, zf, 0), "prod");
	N_VDiv(xl, wl, zl); N_VDiv(xf, wf, zf);
	OK(same(zl, zf, 0), "div");
	N_VAbs(xl, zl); N_VAbs(xf, zf);
	OK(same(zl, zf, 0), "abs");
	N_VInv(wl, zl); N_VInv(wf, zf);
	OK(same(zl, zf, 0), "inv");
	N_VAddConst(xl, -0.25, zl); N_VAddConst(xf, -0.25, zf);
	OK(same(zl, zf, 0), "addconst");
	N_VCompare(0.5, xl, zl); N_VCompare(0.5, xf, zf);
	OK(same(zl, zf, 0), "compare");
	N_VConst(7, zl); N_VConst(7, zf);
	OK(N_VInvTest(xl, zl) == N_VInvTest(xf, zf) && same(zl, zf, 0),
	    "invtest with a zero element");
	OK(N_VDotProd(xl, yl) == N_VDotProd(xf, yf), "dotprod");
	OK(N_VMaxNorm(xl) == N_VMaxNorm(xf), "maxnorm");
	OK(N_VMin(xl) == N_VMin(xf), "min");
	OK(N_VWrmsNorm(xl, wl) == N_VWrmsNorm(xf, wf), "wrmsnorm");
	OK(N_VWrmsNormMask(xl, wl, ml) == N_VWrmsNormMask(xf, wf, mf),
	    "wrmsnormmask");
	OK(N_VWSqrSumLocal(xl, wl) == N_VWSqrSumLocal(xf, wf), "wsqrsumlocal");
	OK(N_VWSqrSumMaskLocal(xl, wl, ml) == N_VWSqrSumMaskLocal(xf, wf, mf),
	    "wsqrsummasklocal");

	/* fused operations, against the library's unfused fallback */
	{
		double c[4] = { 0.3, -1.7, 2.2, 1.0 };
		N_Vector Xl[3] = { xl, yl, wl }, Xf[3] = { xf, yf, wf };
		int nv;
		for (nv = 1; nv <= 3; nv++) {
			N_VLinearCombination(nv, c, Xl, zl);
			N_VLinearCombination(nv, c, Xf, zf);
			OK(same(zl, zf, 2), "linear combination of %d", nv);
		}
		/* z = c0 z + ..., z aliased to X[0] */
		{
			double c1[3] = { 1.0, 0.5, -0.25 }, c2[3] = { 0.8, 0.5, -0.25 };
			N_Vector Al[3] = { zl, yl, wl }, Af[3] = { zf, yf, wf };
			N_VScale(1, xl, zl); N_VScale(1, xf, zf);
			N_VLinearCombination(3, c1, Al, zl);
			N_VLinearCombination(3, c1, Af, zf);
			OK(same(zl, zf, 2), "linear combination into X[0], c0 = 1");
			N_VLinearCombination(3, c2, Al, zl);
			N_VLinearCombination(3, c2, Af, zf);
			OK(same(zl, zf, 2), "linear combination into X[0], c0 != 1");
		}
		{
			N_Vector Yl[2] = { yl, wl }, Yf[2] = { yf, wf };
			N_Vector Zl[2], Zf[2];
			double d1[2], d2[2], nrm1[2], nrm2[2];
			Zl[0] = N_VClone(xl); Zl[1] = N_VClone(xl);
			Zf[0] = N_VClone(xf); Zf[1] = N_VClone(xf);
			N_VScaleAddMulti(2, c, xl, Yl, Zl);
			N_VScaleAddMulti(2, c, xf, Yf, Zf);
			OK(same(Zl[0], Zf[0], 0) && same(Zl[1], Zf[1], 0),
			    "scaleaddmulti");
			N_VLinearSumVectorArray(2, 0.3, Yl, -1.0, Zl, Zl);
			N_VLinearSumVectorArray(2, 0.3, Yf, -1.0, Zf, Zf);
			OK(same(Zl[0], Zf[0], 0) && same(Zl[1], Zf[1], 0),
			    "linearsumvectorarray");
			N_VScaleVectorArray(2, c, Yl, Zl);
			N_VScaleVectorArray(2, c, Yf, Zf);
			OK(same(Zl[0], Zf[0], 0) && same(Zl[1], Zf[1], 0),
			    "scalevectorarray");
			N_VDotProdMulti(2, xl, Yl, d1);
			N_VDotProdMulti(2, xf, Yf, d2);
			OK(d1[0] == d2[0] && d1[1] == d2[1], "dotprodmulti");
			N_VWrmsNormVectorArray(2, Yl, Yl, nrm1);
			N_VWrmsNormVectorArray(2, Yf, Yf, nrm2);
			OK(nrm1[0] == nrm2[0] && nrm1[1] == nrm2[1],
			    "wrmsnormvectorarray");
			N_VWrmsNormMaskVectorArray(2, Yl, Yl, ml, nrm1);
			N_VWrmsNormMaskVectorArray(2, Yf, Yf, mf, nrm2);
			OK(nrm1[0] == nrm2[0] && nrm1[1] == nrm2[1],
			    "wrmsnormmaskvectorarray");
			N_VConstVectorArray(2, -3.0, Zl);
			N_VConstVectorArray(2, -3.0, Zf);
			OK(same(Zl[0], Zf[0], 0) && same(Zl[1], Zf[1], 0),
			    "constvectorarray");
			for (i = 0; i < 2; i++) {
				N_VDestroy(Zl[i]);
				N_VDestroy(Zf[i]);
			}
		}
	}
	N_VDestroy(xl); N_VDestroy(xf); N_VDestroy(yl); N_VDestroy(yf);
	N_VDestroy(zl); N_VDestroy(zf); N_VDestroy(wl); N_VDestroy(wf);
	N_VDestroy(ml); N_VDestroy(mf);
	SUNContext_Free(&ctx);
	return tap_done();
}
