/*
 * t_road.c — the road surface: bilinear fields reproduced exactly by both
 * schemes and biquadratic fields by the cubic one (up to the border),
 * gradients against central differences, C0 / C1 continuity across cell
 * edges, the flat extension outside, the mu layer, bad frames refused,
 * and a real road (samples/roads/belgian_block.crg through the roadfmt
 * converter into an rgrd frame) reproduced at its nodes.
 */
#define _GNU_SOURCE
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "road.h"
#include "roadfmt.h"
#include "rng.h"
#include "tap.h"


/* roundoff of a 4 x 4 weighted sum of O(1) values */
#define EXACT_TOL 1e-12
/* central-difference step and the agreement expected (O(h^2) error) */
#define FD_H 1e-6
#define FD_TOL 1e-6

/* Grid of the synthetic roads: dyadic spacing and coefficients so that
 * every node value is exact in float32. */
#define GX0 (-1.0)
#define GY0 (0.5)
#define GDX 0.25
#define GDY 0.125
#define GNX 9
#define GNY 7

typedef double (*field_fn)(double x, double y);

static double
f_bilin(double x, double y)
{
	return 0.5 + 0.25 * x - 0.375 * y + 0.125 * x * y;
}

static void
g_bilin(double x, double y, double *gx, double *gy)
{
	*gx = 0.25 + 0.125 * y;
	*gy = -0.375 + 0.125 * x;
}

static double
f_biquad(double x, double y)
{
	return 0.25 - 0.5 * x + 0.125 * y + 0.25 * x * x - 0.375 * y * y +
	    0.125 * x * y - 0.0625 * x * x * y + 0.125 * x * y * y +
	    0.03125 * x * x * y * y;
}

static void
g_biquad(double x, double y, double *gx, double *gy)
{
	*gx = -0.5 + 0.5 * x + 0.125 * y - 0.125 * x * y + 0.125 * y * y +
	    0.0625 * x * y * y;
	*gy = 0.125 - 0.75 * y + 0.125 * x - 0.0625 * x * x + 0.25 * x * y +
	    0.0625 * x * x * y;
}

static double
f_rough(double x, double y)
{
	return 0.02 * sin(3.1 * x + 0.7) * cos(2.3 * y - 0.2) +
	    0.01 * sin(7.0 * x * y);
}

/* Writes a one-frame rgrd of layer z = f (and mu = fm when non-NULL)
 * into a memory stream and returns it rewound for reading. */
static FILE *
make_frame(field_fn f, field_fn fm, size_t nx, size_t ny, double x0,
    double y0, double dx, double dy, int nan_at)
{
	FILE *fp = tmpfile();
	rgrd_writer *w;
	rgrd_info in = { .nx = nx, .ny = (uint32_t)ny, .nlayers = fm ? 2 : 1,
		.x0 = x0, .y0 = y0, .dx = dx, .dy = dy };
	float *s = malloc(sizeof(float) * 2 * ny);
	size_t i, j;
	rq_err e;

	rgrd_writer_new(&w, fp, "mem", 0, &e);
	rgrd_writer_begin(w, &in, fm ? "z,mu" : "z", NULL, &e);
	for (i = 0; i < nx; i++) {
		for (j = 0; j < ny; j++) {
			double x = x0 + (double)i * dx, y = y0 + (double)j * dy;

			s[j] = (float)f(x, y);
			if ((int)(i * ny + j) == nan_at)
				s[j] = NAN;
			if (fm)
				s[ny + j] = (float)fm(x, y);
		}
		rgrd_writer_slice(w, s, &e);
	}
	rgrd_writer_end(w, &e);
	rgrd_writer_free(w);
	free(s);
	rewind(fp);
	return fp;
}

static road *
load(FILE *fp, rq_err *e, int *status)
{
	rgrd_reader *rd;
	rgrd_info info;
	road *r = NULL;

	*status = rgrd_reader_new(&rd, fp, "mem", e);
	if (*status == RQ_OK && rgrd_reader_next(rd, &info, e) == 1)
		*status = road_from_rgrd(&r, rd, &info, e);
	rgrd_reader_free(rd);
	return r;
}

static road *
synth(field_fn f, field_fn fm)
{
	FILE *fp = make_frame(f, fm, GNX, GNY, GX0, GY0, GDX, GDY, -1);
	rq_err e;
	int st;
	road *r = load(fp, &e, &st);

	fclose(fp);
	if (!r)
		printf("# load failed: %s\n", e.msg);
	return r;
}

/* A deterministic point in [lo, hi]. */
static double
upick(uint64_t k, double lo, double hi)
{
	return lo + (hi - lo) * rng_uniform_at(7, 3, k);
}

static void
test_exact(void)
{
	road *r = synth(f_bilin, NULL), *q = synth(f_biquad, NULL);
	double xmax = GX0 + (GNX - 1) * GDX, ymax = GY0 + (GNY - 1) * GDY;
	double worst[4] = { 0 };
	int k, s;

	if (!OK(r && q, "synthetic roads load")) {
		road_free(r);
		road_free(q);
		return;
	}
	OK(road_interp(r) == ROAD_BICUBIC, "loaded roads start bicubic");
	for (s = 0; s < 2; s++) {
		road_set_interp(r, s ? ROAD_BICUBIC : ROAD_BILINEAR);
		for (k = 0; k < 400; k++) {
			double x = upick(2 * (uint64_t)k, GX0, xmax);
			double y = upick(2 * (uint64_t)k + 1, GY0, ymax);
			double z, gx, gy, ex, ey;
			int o = road_eval(r, x, y, &z, &gx, &gy, NULL);

			g_bilin(x, y, &ex, &ey);
			if (o)
				worst[s] = 1;
			worst[s] = fmax(worst[s], fabs(z - f_bilin(x, y)));
			worst[s] = fmax(worst[s], fabs(gx - ex));
			worst[s] = fmax(worst[s], fabs(gy - ey));
		}
	}
	NEAR(worst[0], 0, EXACT_TOL, "bilinear scheme reproduces a bilinear "
	    "field and its gradient (400 points, worst %.2g)", worst[0]);
	NEAR(worst[1], 0, EXACT_TOL, "bicubic scheme reproduces a bilinear "
	    "field and its gradient (worst %.2g)", worst[1]);
	/* biquadratic: everywhere, including the border cells */
	for (k = 0; k < 400; k++) {
		double x = upick(1000 + 2 * (uint64_t)k, GX0, xmax);
		double y = upick(1001 + 2 * (uint64_t)k, GY0, ymax);
		double z, gx, gy, ex, ey;

		road_eval(q, x, y, &z, &gx, &gy, NULL);
		g_biquad(x, y, &ex, &ey);
		worst[2] = fmax(worst[2], fabs(z - f_biquad(x, y)));
		worst[3] = fmax(worst[3], fmax(fabs(gx - ex), fabs(gy - ey)));
	}
	NEAR(worst[2], 0, EXACT_TOL, "bicubic (Keys) reproduces a biquadratic "
	    "field up to the border (worst %.2g)", worst[2]);
	NEAR(worst[3], 0, 1e-11, "... and its gradient (worst %.2g)",
	    worst[3]);
	/* the bilinear scheme is not exact on it (the test can fail) */
	road_set_interp(q, ROAD_BILINEAR);
	{
		double z, x = GX0 + 2.5 * GDX, y = GY0 + 3.5 * GDY;

		road_eval(q, x, y, &z, NULL, NULL, NULL);
		OK(fabs(z - f_biquad(x, y)) > 1e-4, "bilinear misses the "
		    "biquadratic mid-cell (error %.3g)", fabs(z - f_biquad(x, y)));
	}
	road_free(r);
	road_free(q);
}

static void
test_gradient_continuity(void)
{
	FILE *fp = make_frame(f_rough, NULL, 41, 33, 0.0, -1.0, 0.05, 0.0625,
	    -1);
	rq_err e;
	int st, s, k;
	road *r = load(fp, &e, &st);

	fclose(fp);
	if (!OK(r, "rough road loads"))
		return;
	for (s = 0; s < 2; s++) {
		double worst = 0, jz = 0, jg = 0;

		road_set_interp(r, s ? ROAD_BICUBIC : ROAD_BILINEAR);
		for (k = 0; k < 300; k++) {
			/* points kept off the cell edges by more than FD_H */
			double x = (floor(upick(5000 + 2 * (uint64_t)k, 0, 39.99)) +
			    upick(9000 + (uint64_t)k, 0.01, 0.99)) * 0.05;
			double y = -1.0 + (floor(upick(5001 + 2 * (uint64_t)k, 0,
			    31.99)) + upick(9500 + (uint64_t)k, 0.01, 0.99)) * 0.0625;
			double gx, gy, zp, zm;

			road_eval(r, x, y, NULL, &gx, &gy, NULL);
			road_eval(r, x + FD_H, y, &zp, NULL, NULL, NULL);
			road_eval(r, x - FD_H, y, &zm, NULL, NULL, NULL);
			worst = fmax(worst, fabs(gx - (zp - zm) / (2 * FD_H)));
			road_eval(r, x, y + FD_H, &zp, NULL, NULL, NULL);
			road_eval(r, x, y - FD_H, &zm, NULL, NULL, NULL);
			worst = fmax(worst, fabs(gy - (zp - zm) / (2 * FD_H)));
		}
		OK(worst < FD_TOL, "%s gradient = central differences (300 "
		    "points, worst %.2g)", s ? "bicubic" : "bilinear", worst);
		/* across every interior x edge and y edge, at random positions */
		for (k = 1; k < 40; k++) {
			double xe = k * 0.05, y = upick(20000 + (uint64_t)k, -1, 1);
			double za, zb, gxa, gxb, gya, gyb;

			road_eval(r, xe - 1e-10, y, &za, &gxa, &gya, NULL);
			road_eval(r, xe + 1e-10, y, &zb, &gxb, &gyb, NULL);
			jz = fmax(jz, fabs(za - zb));
			jg = fmax(jg, fmax(fabs(gxa - gxb), fabs(gya - gyb)));
		}
		for (k = 1; k < 32; k++) {
			double ye = -1 + k * 0.0625, x = upick(21000 + (uint64_t)k, 0,
			    2);
			double za, zb, gxa, gxb, gya, gyb;

			road_eval(r, x, ye - 1e-10, &za, &gxa, &gya, NULL);
			road_eval(r, x, ye + 1e-10, &zb, &gxb, &gyb, NULL);
			jz = fmax(jz, fabs(za - zb));
			jg = fmax(jg, fmax(fabs(gxa - gxb), fabs(gya - gyb)));
		}
		{
			double wh = 0;

			for (k = 0; k < 300; k++) {
				double x = upick(40000 + 2 * (uint64_t)k, -0.2, 2.2);
				double y = upick(40001 + 2 * (uint64_t)k, -1.2, 1.2);
				double z, h = road_height(r, x, y, NULL);

				road_eval(r, x, y, &z, NULL, NULL, NULL);
				wh = fmax(wh, fabs(h - z));
			}
			OK(wh == 0, "%s road_height = road_eval's z, inside, at "
			    "the border and outside (worst %.2g)",
			    s ? "bicubic" : "bilinear", wh);
		}
		OK(jz < 1e-9, "%s height continuous across cell edges (jump "
		    "%.2g)", s ? "bicubic" : "bilinear", jz);
		if (s)
			OK(jg < 1e-7, "bicubic gradient continuous across cell "
			    "edges (C1; jump %.2g)", jg);
		else
			OK(jg > 1e-4, "bilinear gradient jumps across cell edges "
			    "(%.2g), as documented", jg);
	}
	road_free(r);
}

static double
f_mu(double x, double y)
{
	return 0.75 + 0.125 * x - 0.0625 * y;
}

static void
test_outside_and_mu(void)
{
	road *r = synth(f_bilin, f_mu), *n = synth(f_bilin, NULL), *fl = NULL;
	double xmin, xmax, ymin, ymax, z, gx, gy, mu, ez, ex, ey;
	rq_err e;
	int s;

	if (!OK(r && n, "roads with and without mu load")) {
		road_free(r);
		road_free(n);
		return;
	}
	road_bounds(r, &xmin, &xmax, &ymin, &ymax);
	OK(xmin == GX0 && xmax == GX0 + (GNX - 1) * GDX && ymin == GY0 &&
	    ymax == GY0 + (GNY - 1) * GDY, "bounds are the first and last "
	    "nodes");
	OK(road_has_mu(r) && !road_has_mu(n), "mu layer detected");
	for (s = 0; s < 2; s++) {
		road_set_interp(r, s ? ROAD_BICUBIC : ROAD_BILINEAR);
		OK(road_eval(r, 0.3, 0.9, &z, &gx, &gy, &mu) == 0, "inside: 0");
		NEAR(mu, f_mu(0.3, 0.9), EXACT_TOL, "%s mu interpolates the "
		    "(linear) layer", s ? "bicubic" : "bilinear");
		{
			double m2, h = road_height(r, 0.3, 0.9, &m2);

			OK(h == z && m2 == mu, "road_height gives the same z and "
			    "mu");
		}
		/* beyond the x end: edge value, zero slope across, slope along */
		OK(road_eval(r, xmax + 3.0, 0.9, &z, &gx, &gy, &mu) == 1,
		    "outside: 1");
		g_bilin(xmax, 0.9, &ex, &ey);
		NEAR(z, f_bilin(xmax, 0.9), EXACT_TOL, "outside x: the edge "
		    "height");
		OK(gx == 0, "outside x: zero slope across the edge");
		NEAR(gy, ey, EXACT_TOL, "outside x: the edge's own slope along "
		    "it");
		NEAR(mu, f_mu(xmax, 0.9), EXACT_TOL, "outside x: the edge mu");
		/* a corner: the corner node */
		OK(road_eval(r, xmin - 1, ymin - 1, &z, &gx, &gy, NULL) == 1 &&
		    gx == 0 && gy == 0, "outside a corner: flat");
		NEAR(z, f_bilin(xmin, ymin), EXACT_TOL, "outside a corner: the "
		    "corner height");
		/* non-finite input stays defined */
		OK(road_eval(r, NAN, INFINITY, &z, &gx, &gy, &mu) == 1 &&
		    isfinite(z), "NaN / inf coordinates: outside, finite");
	}
	road_eval(n, 0.3, 0.9, &z, NULL, NULL, &mu);
	OK(mu == ROAD_MU_DEFAULT, "no mu layer: mu = 1");
	OK(road_flat(&fl, 0.125, 0.6, &e) == RQ_OK, "flat road");
	OK(road_eval(fl, 1e6, -3e5, &ez, &gx, &gy, &mu) == 0 && ez == 0.125 &&
	    gx == 0 && gy == 0 && mu == 0.6, "flat road: z0, no slope, mu, "
	    "never outside");
	road_bounds(fl, &xmin, &xmax, &ymin, &ymax);
	OK(isinf(xmin) && isinf(xmax), "flat road unbounded");
	road_free(fl);
	OK(road_flat(&fl, 0, -1, &e) == RQ_EARG && fl == NULL, "negative mu "
	    "refused: %s", e.msg);
	road_free(r);
	road_free(n);
	road_free(NULL);
}

/* road_outside: the grid's extent, edges inclusive, each direction
 * named; a flat road covers everything. */
static void
test_extent(void)
{
	road *r = synth(f_bilin, NULL), *fl = NULL;
	double xmin, xmax, ymin, ymax;
	rq_err e;

	if (!OK(r != NULL, "extent: the road loads"))
		return;
	road_bounds(r, &xmin, &xmax, &ymin, &ymax);
	{
		double in[4] = { xmin, xmax, ymin, ymax };
		double mid[4] = { xmin + 0.1, xmin + 0.2, ymin + 0.1, ymax - 0.1 };
		double ahead[4] = { xmax - 0.1, xmax + 1e-9, ymin, ymin };
		double behind[4] = { xmin - 1e-9, xmin + 0.1, ymax, ymax };
		double left[4] = { xmin, xmin, ymax - 0.1, ymax + 1e-9 };
		double right[4] = { xmin, xmin, ymin - 1e-9, ymin };
		double all[4] = { xmin - 1, xmax + 1, ymin - 1, ymax + 1 };
		double nan_[4] = { NAN, NAN, NAN, NAN };

		OK(road_outside(r, in) == 0, "extent: the grid's own box is on "
		    "it (edges inclusive)");
		OK(road_outside(r, mid) == 0, "extent: a box inside: 0");
		OK(road_outside(r, ahead) == ROAD_AHEAD, "extent: past the last "
		    "x: ahead");
		OK(road_outside(r, behind) == ROAD_BEHIND, "extent: before the "
		    "first x: behind");
		OK(road_outside(r, left) == ROAD_LEFT, "extent: past the last "
		    "y: left");
		OK(road_outside(r, right) == ROAD_RIGHT, "extent: before the "
		    "first y: right");
		OK(road_outside(r, all) == (ROAD_AHEAD | ROAD_BEHIND |
		    ROAD_LEFT | ROAD_RIGHT), "extent: a box around the grid: "
		    "all four");
		OK(road_outside(r, nan_) != 0, "extent: NaN is outside");
		OK(road_flat(&fl, 0, 1, &e) == RQ_OK && road_outside(fl, all) ==
		    0, "extent: a flat road covers any box");
	}
	road_free(fl);
	road_free(r);
}

static double
f_negmu(double x, double y)
{
	return x > 0 && y > 0.8 ? -0.5 : 1.0;
}

static void
test_bad_frames(void)
{
	FILE *fp;
	rq_err e;
	int st;
	road *r;

	fp = make_frame(f_bilin, NULL, GNX, GNY, GX0, GY0, GDX, GDY, 17);
	r = load(fp, &e, &st);
	fclose(fp);
	OK(!r && st == RQ_EDATA && strstr(e.msg, "NaN"), "a NaN node is "
	    "refused: %s", e.msg);
	fp = make_frame(f_bilin, f_negmu, GNX, GNY, GX0, GY0, GDX, GDY, -1);
	r = load(fp, &e, &st);
	fclose(fp);
	OK(!r && st == RQ_EDATA && strstr(e.msg, "friction"), "a negative mu "
	    "is refused: %s", e.msg);
	fp = make_frame(f_bilin, NULL, 1, GNY, GX0, GY0, GDX, GDY, -1);
	r = load(fp, &e, &st);
	fclose(fp);
	OK(!r && st == RQ_EDATA && strstr(e.msg, "2 x 2"), "a single slice is "
	    "refused: %s", e.msg);
	/* truncated frame: the reader's error comes through */
	{
		FILE *src = make_frame(f_rough, NULL, 200, 50, 0, 0, 0.01, 0.01,
		    -1);
		char buf[65536];
		size_t n = fread(buf, 1, sizeof buf, src);
		FILE *t = tmpfile();

		fclose(src);
		fwrite(buf, 1, n - 40, t);
		rewind(t);
		r = load(t, &e, &st);
		fclose(t);
		OK(!r && st < 0, "a truncated frame is refused: %s", e.msg);
	}
}

/* The real Belgian block: its KRBI file converted to rgrd (a region free
 * of missing nodes, 2 m x 0.8 m at the file's 1 cm) by the roadfmt
 * library as road-to-rgr does, then loaded.  Checks: nodes reproduced
 * exactly by both schemes, the gradient on a real surface against
 * differences, heights within the file's range. */
static void
test_belgian_block(void)
{
	FILE *in = fopen(TOP "/samples/roads/belgian_block.crg", "rb");
	FILE *mem = tmpfile(), *mem2 = tmpfile();
	road_src *src = NULL, *rs = NULL;
	road_sink *k = NULL;
	road_info info;
	double region[4] = { 731.0, 733.0, -0.4, 0.4 };
	const float *sl;
	rq_err e;
	int st, ok = 1;
	road *r;
	size_t i, j, nslice = 0;
	float *keep = NULL;
	uint32_t ny = 0;

	memset(&info, 0, sizeof info);
	if (!OK(in != NULL, "belgian_block.crg present")) {
		fclose(mem);
		fclose(mem2);
		return;
	}
	ok = road_src_open(&src, in, "belgian_block.crg", &e) == RQ_OK &&
	    road_src_resample(&rs, src, region, 0, 0, &e) == RQ_OK;
	if (!ok)
		road_src_free(src);
	ok = ok && road_src_next(rs, &info, &e) == 1 &&
	    road_sink_new(&k, ROAD_FMT_RGRD, mem, "mem", NULL, &e) == RQ_OK &&
	    road_sink_begin(k, &info, &e) == RQ_OK;
	if (ok) {
		ny = info.g.ny;
		keep = malloc(sizeof(float) * (size_t)info.g.nx * ny);
	}
	while (ok && (st = road_src_slice(rs, &sl, &e)) == 1) {
		memcpy(keep + nslice * ny, sl, sizeof(float) * ny);
		nslice++;
		ok = road_sink_slice(k, sl, &e) == RQ_OK;
	}
	ok = ok && road_sink_end(k, &e) == RQ_OK;
	road_sink_free(k);
	road_src_free(rs);
	fclose(in);
	fclose(mem2);
	if (!OK(ok, "belgian block converted to rgrd%s%s", ok ? "" : ": ",
	    ok ? "" : e.msg)) {
		road_info_clear(&info);
		free(keep);
		fclose(mem);
		return;
	}
	rewind(mem);
	r = load(mem, &e, &st);
	fclose(mem);
	if (!OK(r != NULL, "belgian block frame loads (%llu x %lu nodes)%s%s",
	    (unsigned long long)info.g.nx, (unsigned long)info.g.ny,
	    r ? "" : ": ", r ? "" : e.msg)) {
		road_info_clear(&info);
		free(keep);
		return;
	}
	{
		double worst[2] = { 0, 0 }, lo = INFINITY, hi = -INFINITY;
		double gworst = 0, gmax = 0;
		int s, kk;

		for (s = 0; s < 2; s++) {
			road_set_interp(r, s ? ROAD_BICUBIC : ROAD_BILINEAR);
			for (i = 0; i < nslice; i += 7)
				for (j = 0; j < ny; j += 5) {
					double z, f = keep[i * ny + j];

					road_eval(r, info.g.x0 + (double)i * info.g.dx,
					    info.g.y0 + (double)j * info.g.dy, &z, NULL,
					    NULL, NULL);
					worst[s] = fmax(worst[s], fabs(z - f));
				}
		}
		NEAR(worst[0], 0, 1e-12, "bilinear reproduces the real nodes "
		    "(worst %.2g m)", worst[0]);
		NEAR(worst[1], 0, 1e-12, "bicubic reproduces the real nodes "
		    "(worst %.2g m)", worst[1]);
		for (kk = 0; kk < 200; kk++) {
			double x = upick(30000 + 2 * (uint64_t)kk, 731.05, 732.95);
			double y = upick(30001 + 2 * (uint64_t)kk, -0.35, 0.35);
			double z, gx, gy, zp, zm;

			road_eval(r, x, y, &z, &gx, &gy, NULL);
			lo = fmin(lo, z);
			hi = fmax(hi, z);
			gmax = fmax(gmax, fabs(gx));
			road_eval(r, x + 1e-7, y, &zp, NULL, NULL, NULL);
			road_eval(r, x - 1e-7, y, &zm, NULL, NULL, NULL);
			gworst = fmax(gworst, fabs(gx - (zp - zm) / 2e-7));
		}
		OK(lo > 2.03 && hi < 2.19, "heights within the file's range "
		    "(%.4f .. %.4f m)", lo, hi);
		OK(gworst < 1e-5 * fmax(1, gmax), "real-road gradient = "
		    "differences (worst %.2g, max slope %.2f)", gworst, gmax);
	}
	road_free(r);
	road_info_clear(&info);
	free(keep);
}

int
main(void)
{
	test_exact();
	test_gradient_continuity();
	test_outside_and_mu();
	test_extent();
	test_bad_frames();
	test_belgian_block();
	return tap_done();
}
