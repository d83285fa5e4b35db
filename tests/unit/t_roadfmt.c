/*
 * t_roadfmt.c — road formats: OpenCRG write -> read round trip for every
 * variant (LRFI, LDFI, KRBI, KDBI) within float32, hand-written CRG
 * fixtures (wrapped rows, comments, CRLF, '*' missing values, position
 * mode, slope and banking), the real belgian_block.crg with its
 * published figures, RDF and OBJ structure (node and element counts,
 * every normal up), CSV grids (any order, missing nodes, duplicates,
 * frames), the resampler (exact copies, bilinear exactness on planes,
 * NaN propagation, regions outside the road), truncated CRG data, and
 * detection through a non-seekable stream.
 */
#define _GNU_SOURCE
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "roadfmt.h"
#include "pipe.h"
#include "tap.h"

#ifndef TOP
#define TOP "."
#endif

/* A test road: z = 2.1 + 0.01 sin(...) with NaN at the borders and one
 * interior NaN; optional mu layer. */
static float
zval(uint64_t i, uint32_t j)
{
	if ((i == 0 && j < 2) || (i == 3 && j == 5) || (i == 7 && j == 6))
		return NAN;
	return (float)(2.1 + 0.01 * sin(0.7 * (double)i + 1.3 * j) +
	    1e-4 * (double)j);
}

static road_info
test_info(uint64_t nx, uint32_t ny, int mu)
{
	road_info in;

	memset(&in, 0, sizeof in);
	in.g.nx = nx;
	in.g.ny = ny;
	in.g.nlayers = mu ? 2 : 1;
	in.g.x0 = 12.5;
	in.g.y0 = -0.35;
	in.g.dx = 0.02;
	in.g.dy = 0.05;
	in.g.index = 7;
	in.g.seed = 99;
	strcpy(in.layers, mu ? "z,mu" : "z");
	kv_set(&in.meta, "program", "t_roadfmt", NULL);
	return in;
}

/* Writes the test road in format f into a malloc'd buffer. */
static char *
write_road(road_fmt f, const road_sink_opts *o, uint64_t nx, uint32_t ny,
    int mu, size_t *len, rq_err *e)
{
	char *buf = NULL;
	FILE *fp = open_memstream(&buf, len);
	road_sink *k;
	road_info in = test_info(nx, ny, mu);
	float *s = malloc(sizeof(float) * ny * 2);
	uint64_t i;
	uint32_t j;
	int rc;

	rc = road_sink_new(&k, f, fp, "mem", o, e);
	if (rc == RQ_OK)
		rc = road_sink_begin(k, &in, e);
	for (i = 0; rc == RQ_OK && i < nx; i++) {
		for (j = 0; j < ny; j++) {
			s[j] = zval(i, j);
			s[ny + j] = 0.8f + 0.01f * (float)j;
		}
		rc = road_sink_slice(k, s, e);
	}
	if (rc == RQ_OK)
		rc = road_sink_end(k, e);
	road_sink_free(k);
	fclose(fp);
	free(s);
	road_info_clear(&in);
	if (rc != RQ_OK) {
		printf("# write %s: %s\n", road_fmt_name(f), e->msg);
		free(buf);
		return NULL;
	}
	return buf;
}

/* Reads the first road of buf; returns its values (nx * nl * ny) and
 * info, or NULL with e set. */
static float *
read_road(const char *buf, size_t len, road_info *info, rq_err *e)
{
	FILE *fp = fmemopen((void *)buf, len, "r");
	road_src *s;
	float *v = NULL;
	const float *sl;
	uint64_t i = 0;
	size_t sf;
	int rc;

	if (road_src_open(&s, fp, "mem", e) != RQ_OK) {
		fclose(fp);
		return NULL;
	}
	if ((rc = road_src_next(s, info, e)) == 1) {
		sf = (size_t)info->g.ny * info->g.nlayers;
		v = malloc(sf * info->g.nx * sizeof *v);
		while ((rc = road_src_slice(s, &sl, e)) == 1)
			memcpy(v + sf * i++, sl, sf * sizeof *v);
		if (rc < 0) {
			free(v);
			v = NULL;
		}
	}
	road_src_free(s);
	fclose(fp);
	return v;
}

static void
test_crg_round_trip(void)
{
	static const struct {
		road_fmt f;
		int single;
		const char *name;
		double tol_ulp; /* tolerance in float32 ulps of z */
	} var[] = {
		{ ROAD_FMT_CRG, 0, "LDFI", 0 },
		{ ROAD_FMT_CRG_BIN, 0, "KDBI", 0 },
		{ ROAD_FMT_CRG, 1, "LRFI", 1 },
		{ ROAD_FMT_CRG_BIN, 1, "KRBI", 1 },
	};
	size_t v;

	for (v = 0; v < sizeof var / sizeof var[0]; v++) {
		road_sink_opts o = { .crg_single = var[v].single };
		road_info in;
		rq_err e;
		size_t len;
		char *buf = write_road(var[v].f, &o, 9, 7, 0, &len, &e);
		float *z = buf ? read_road(buf, len, &in, &e) : NULL;
		uint64_t i;
		uint32_t j;
		double worst = 0;
		int nanok = 1;

		if (!OK(z != NULL, "%s: written and read back%s%s",
		    var[v].name, z ? "" : ": ", z ? "" : e.msg)) {
			free(buf);
			continue;
		}
		OK(strstr(buf, var[v].name) != NULL && strstr(buf,
		    "$ROAD_CRG_MODS") && strstr(buf, "reference_line_end_u"),
		    "%s: header names the format, has an empty MODS block and "
		    "end_u", var[v].name);
		OK(in.g.nx == 9 && in.g.ny == 7 && in.g.x0 == 12.5 &&
		    fabs(in.g.y0 + 0.35) < 1e-15 && fabs(in.g.dx - 0.02) < 1e-15 &&
		    fabs(in.g.dy - 0.05) < 1e-15, "%s: geometry survives",
		    var[v].name);
		for (i = 0; i < 9; i++)
			for (j = 0; j < 7; j++) {
				float a = z[i * 7 + j], b = zval(i, j);
				if (isnan(b) != isnan(a))
					nanok = 0;
				else if (!isnan(b)) {
					double ulp = nextafterf(b, INFINITY) - b;
					double d = fabs((double)a - b) / ulp;
					if (d > worst)
						worst = d;
				}
			}
		OK(nanok, "%s: missing nodes stay missing (border and interior)",
		    var[v].name);
		OK(worst <= var[v].tol_ulp, "%s: elevations within %g float32 "
		    "ulp (worst %g)", var[v].name, var[v].tol_ulp, worst);
		/* the KDBI payload is a whole number of 80-byte records */
		if (var[v].f == ROAD_FMT_CRG_BIN) {
			const char *sep = strstr(buf, "\n$$$$");
			const char *data = strchr(sep + 1, '\n') + 1;
			size_t nbytes = len - (size_t)(data - buf);
			OK(nbytes % 80 == 0 && nbytes >= 9 * 7 *
			    (var[v].single ? 4u : 8u), "%s: %zu data bytes, a "
			    "multiple of 80", var[v].name, nbytes);
		}
		{
			/* every header line within 72 characters */
			const char *p = buf, *sep = strstr(buf, "\n$$$$");
			size_t longest = 0;
			while (p <= sep) {
				const char *nl = strchr(p, '\n');
				if ((size_t)(nl - p) > longest)
					longest = (size_t)(nl - p);
				p = nl + 1;
			}
			OK(longest <= 72, "%s: header lines <= 72 characters "
			    "(longest %zu)", var[v].name, longest);
		}
		road_info_clear(&in);
		free(z);
		free(buf);
	}
}

static char *
slurp_file(const char *path, size_t *len)
{
	FILE *fp = fopen(path, "rb");
	char *b;
	long n;

	if (!fp)
		return NULL;
	fseek(fp, 0, SEEK_END);
	n = ftell(fp);
	rewind(fp);
	b = malloc((size_t)n + 1);
	*len = fread(b, 1, (size_t)n, fp);
	fclose(fp);
	return b;
}

static void
test_belgian_block(void)
{
	size_t len, n = 0, missing = 0, i;
	char *buf = slurp_file(TOP "/samples/roads/belgian_block.crg", &len);
	road_info in;
	rq_err e;
	float *z;
	double lo = INFINITY, hi = -INFINITY;

	if (!OK(buf != NULL, "belgian_block.crg present"))
		return;
	z = read_road(buf, len, &in, &e);
	if (!OK(z != NULL, "belgian_block.crg reads%s%s", z ? "" : ": ",
	    z ? "" : e.msg)) {
		free(buf);
		return;
	}
	OK(in.g.nx == 1001 && in.g.ny == 341, "1001 x 341 nodes (got %llu x "
	    "%lu)", (unsigned long long)in.g.nx, (unsigned long)in.g.ny);
	OK(fabs(in.g.dx - 0.01) < 1e-12 && fabs(in.g.dy - 0.01) < 1e-12 &&
	    in.g.x0 == 730 && fabs(in.g.y0 + 1.7) < 1e-12, "1 cm grid from "
	    "u = 730 m, v = -1.7 m");
	for (i = 0; i < 1001 * 341; i++) {
		if (isnan(z[i])) {
			missing++;
			continue;
		}
		n++;
		if (z[i] < lo)
			lo = z[i];
		if (z[i] > hi)
			hi = z[i];
	}
	OK(missing == 22228, "22 228 missing nodes (got %zu)", missing);
	NEAR(lo, 2.0355, 5e-5, "lowest elevation 2.0355 m (got %.6f)", lo);
	NEAR(hi, 2.1830, 5e-5, "highest elevation 2.1830 m (got %.6f)", hi);
	OK(kv_get(&in.meta, "crg_reference_line") &&
	    strncmp(kv_get(&in.meta, "crg_reference_line"), "curved", 6) == 0,
	    "curved reference line reported");
	OK(kv_get(&in.meta, "source_format") &&
	    strcmp(kv_get(&in.meta, "source_format"), "OpenCRG KRBI") == 0,
	    "format KRBI recorded");
	/* truncated binary data */
	{
		road_info t;
		float *zz;
		memset(&t, 0, sizeof t);
		zz = read_road(buf, len - 5000, &t, &e);
		OK(zz == NULL && strstr(e.msg, "truncated"), "truncated KRBI "
		    "data: %s", e.msg);
		road_info_clear(&t);
		free(zz);
	}
	road_info_clear(&in);
	free(z);
	free(buf);
}

static void
test_crg_fixtures(void)
{
	size_t len;
	char *buf = slurp_file(TOP "/tests/data/wrapped.crg", &len);
	road_info in;
	rq_err e;
	float *z = buf ? read_road(buf, len, &in, &e) : NULL;
	uint64_t r;
	uint32_t j;
	double worst = 0;
	int nanok = 1;

	if (OK(z != NULL, "wrapped.crg (LRFI, CRLF, wrapped rows) reads%s%s",
	    z ? "" : ": ", z ? "" : e.msg)) {
		OK(in.g.nx == 5 && in.g.ny == 10 && in.g.x0 == 100 &&
		    in.g.dx == 0.25 && fabs(in.g.y0 + 0.45) < 1e-12 &&
		    fabs(in.g.dy - 0.1) < 1e-12, "5 x 10 grid at u 100 step "
		    "0.25, v -0.45 step 0.1");
		for (r = 0; r < 5; r++)
			for (j = 0; j < 10; j++) {
				int miss = (r == 1 && j == 0) ||
				    (r == 3 && j >= 8);
				double want = 50 + 0.01 * r + 0.001 * j;
				float got = z[r * 10 + j];
				if (miss != isnan(got))
					nanok = 0;
				else if (!miss && fabs(got - want) > worst)
					worst = fabs(got - want);
			}
		OK(nanok, "'*missing*' and '**********' fields are missing");
		OK(worst < 4e-6, "z = field + reference_line_start_z (worst "
		    "%.2g m)", worst);
		road_info_clear(&in);
	}
	free(z);
	free(buf);

	buf = slurp_file(TOP "/tests/data/posmode.crg", &len);
	z = buf ? read_road(buf, len, &in, &e) : NULL;
	if (OK(z != NULL, "posmode.crg (LDFI, long sections by position) "
	    "reads%s%s", z ? "" : ": ", z ? "" : e.msg)) {
		static const double zref[4] = { 10, 10.01, 9.99, 10.02 };
		OK(in.g.nx == 4 && in.g.ny == 5 && in.g.y0 == -1 &&
		    in.g.dy == 0.5, "sorted by v: 5 sections from -1 step 0.5");
		worst = 0;
		for (r = 0; r < 4; r++)
			for (j = 0; j < 5; j++) {
				double v = -1 + 0.5 * j;
				double want = 0.1 * r + v + zref[r] + 0.02 * v;
				if (fabs(z[r * 5 + j] - want) > worst)
					worst = fabs(z[r * 5 + j] - want);
			}
		OK(worst < 2e-6, "slope integrated and banking applied (worst "
		    "%.2g m)", worst);
		road_info_clear(&in);
	}
	free(z);
	free(buf);
}

/* Parses an RDF or OBJ text: node coordinates and triangles. */
struct mesh {
	size_t nn, ne, declared_nn, declared_ne;
	double (*xyz)[3];
	size_t (*tri)[3];
	double *mu;
};

static int
parse_mesh(const char *buf, int rdf, struct mesh *m)
{
	const char *p = buf;
	int sec = 0;

	memset(m, 0, sizeof *m);
	m->xyz = malloc(100000 * sizeof *m->xyz);
	m->tri = malloc(100000 * sizeof *m->tri);
	m->mu = malloc(100000 * sizeof *m->mu);
	while (*p) {
		const char *nl = strchr(p, '\n');
		char line[256];
		size_t n = nl ? (size_t)(nl - p) : strlen(p);
		unsigned long long a, b, c, id;
		double x, y, z, mu;

		if (n >= sizeof line)
			return -1;
		memcpy(line, p, n);
		line[n] = '\0';
		p = nl ? nl + 1 : p + n;
		if (rdf) {
			if (strcmp(line, "[NODES]") == 0)
				sec = 1;
			else if (strcmp(line, "[ELEMENTS]") == 0)
				sec = 2;
			else if (sscanf(line, "NUMBER_OF_NODES = %llu", &a) == 1)
				m->declared_nn = a;
			else if (sscanf(line, "NUMBER_OF_ELEMENTS = %llu", &a) == 1)
				m->declared_ne = a;
			else if (sec == 1 && sscanf(line, "%llu %lf %lf %lf",
			    &id, &x, &y, &z) == 4) {
				if (id != m->nn + 1)
					return -2;
				m->xyz[m->nn][0] = x;
				m->xyz[m->nn][1] = y;
				m->xyz[m->nn++][2] = z;
			} else if (sec == 2 && sscanf(line, "%llu %llu %llu %lf",
			    &a, &b, &c, &mu) == 4) {
				m->tri[m->ne][0] = a;
				m->tri[m->ne][1] = b;
				m->tri[m->ne][2] = c;
				m->mu[m->ne++] = mu;
			}
		} else {
			if (sscanf(line, "v %lf %lf %lf", &x, &y, &z) == 3) {
				m->xyz[m->nn][0] = x;
				m->xyz[m->nn][1] = y;
				m->xyz[m->nn++][2] = z;
			} else if (sscanf(line, "f %llu %llu %llu", &a, &b, &c) ==
			    3) {
				if (a > m->nn || b > m->nn || c > m->nn)
					return -3; /* face before its vertices */
				m->tri[m->ne][0] = a;
				m->tri[m->ne][1] = b;
				m->tri[m->ne++][2] = c;
			}
		}
	}
	return 0;
}

static void
test_mesh(void)
{
	int rdf;

	for (rdf = 1; rdf >= 0; rdf--) {
		const char *name = rdf ? "RDF" : "OBJ";
		size_t len, t, valid = 0, expect_tri = 0, bad = 0, range = 0;
		rq_err e;
		char *buf = write_road(rdf ? ROAD_FMT_RDF : ROAD_FMT_OBJ, NULL,
		    9, 7, rdf, &len, &e);
		struct mesh m;
		uint64_t i;
		uint32_t j;

		if (!OK(buf != NULL, "%s written", name))
			continue;
		for (i = 0; i < 9; i++)
			for (j = 0; j < 7; j++) {
				valid += !isnan(zval(i, j));
				if (i > 0 && j < 6) {
					expect_tri += !isnan(zval(i - 1, j)) &&
					    !isnan(zval(i, j)) &&
					    !isnan(zval(i, j + 1));
					expect_tri += !isnan(zval(i - 1, j)) &&
					    !isnan(zval(i, j + 1)) &&
					    !isnan(zval(i - 1, j + 1));
				}
			}
		OK(parse_mesh(buf, rdf, &m) == 0, "%s parses (1-based, "
		    "contiguous node numbers; faces after their vertices)", name);
		OK(m.nn == valid, "%s: %zu nodes, one per valid grid node (%zu)",
		    name, m.nn, valid);
		OK(m.ne == expect_tri, "%s: %zu triangles, two per cell minus "
		    "those touching a missing node (%zu)", name, m.ne,
		    expect_tri);
		if (rdf)
			OK(m.declared_nn == m.nn && m.declared_ne == m.ne,
			    "RDF: NUMBER_OF_NODES and NUMBER_OF_ELEMENTS match the "
			    "tables");
		for (t = 0; t < m.ne; t++) {
			double *a, *b, *c, nz;
			if (m.tri[t][0] < 1 || m.tri[t][0] > m.nn ||
			    m.tri[t][1] < 1 || m.tri[t][1] > m.nn ||
			    m.tri[t][2] < 1 || m.tri[t][2] > m.nn) {
				range++;
				continue;
			}
			a = m.xyz[m.tri[t][0] - 1];
			b = m.xyz[m.tri[t][1] - 1];
			c = m.xyz[m.tri[t][2] - 1];
			nz = (b[0] - a[0]) * (c[1] - a[1]) -
			    (b[1] - a[1]) * (c[0] - a[0]);
			if (!(nz > 0))
				bad++;
			if (rdf && !(m.mu[t] > 0.79 && m.mu[t] < 0.9))
				bad++;
		}
		OK(range == 0, "%s: every triangle names existing nodes", name);
		OK(bad == 0, "%s: every normal points up (+z)%s", name,
		    rdf ? " and mu comes from the mu layer" : "");
		if (rdf)
			OK(strstr(buf, "METHOD = '3D'") && strstr(buf,
			    "[MDI_HEADER]") && strstr(buf, "[UNITS]") &&
			    strstr(buf, "LENGTH = 'meter'"), "RDF: MDI_HEADER, "
			    "UNITS in metres, MODEL METHOD = '3D'");
		free(m.xyz);
		free(m.tri);
		free(m.mu);
		free(buf);
	}
}

static road_src *
open_text(const char *text, FILE **fp, rq_err *e)
{
	road_src *s;

	*fp = fmemopen((void *)text, strlen(text), "r");
	if (road_src_open(&s, *fp, "in.csv", e) != RQ_OK)
		return NULL;
	return s;
}

static void
test_xyz(void)
{
	FILE *fp;
	rq_err e;
	road_info in;
	road_src *s;
	const float *sl;
	int rc;

	/* rows out of order, one node absent, one nan */
	s = open_text("x,y,z\n1,0,10\n0,0,1\n0,0.5,2\n1,0.5,nan\n2,0,20\n"
	    "2,0.5,21\n0,1,3\n2,1,22\n", &fp, &e);
	if (OK(s && road_src_next(s, &in, &e) == 1, "scattered-order grid "
	    "reads")) {
		float want[9] = { 1, 2, 3, 10, NAN, NAN, 20, 21, 22 };
		int ok = in.g.nx == 3 && in.g.ny == 3 && in.g.dx == 1 &&
		    in.g.dy == 0.5, k = 0;
		while ((rc = road_src_slice(s, &sl, &e)) == 1) {
			int j;
			for (j = 0; j < 3; j++, k++)
				ok &= isnan(want[k]) ? isnan(sl[j]) :
				    sl[j] == want[k];
		}
		OK(ok && k == 9, "3 x 3 lattice; absent and nan nodes missing");
		road_info_clear(&in);
	}
	road_src_free(s);
	fclose(fp);

	s = open_text("x,y,z\n0,0,1\n1,0,2\n0,0,3\n", &fp, &e);
	OK(!s && strstr(e.msg, "in.csv:4: duplicate node x = 0, y = 0 (first "
	    "on line 2)"), "duplicate node: %s", e.msg);
	fclose(fp);
	s = open_text("x,y,z\n0,0,1\n1,0,2\n2.5,0,3\n", &fp, &e);
	OK(!s && strstr(e.msg, "not on the lattice"), "off-lattice point: %s",
	    e.msg);
	fclose(fp);
	s = open_text("x,y\n0,0\n", &fp, &e);
	OK(!s && strstr(e.msg, "missing column \"z\""), "missing z column: %s",
	    e.msg);
	fclose(fp);
	s = open_text("frame,x,y,z\n4,0,0,1\n4,1,0,2\n9,0,0,5\n9,1,0,6\n",
	    &fp, &e);
	if (OK(s != NULL, "frame column reads")) {
		int a = road_src_next(s, &in, &e) == 1 && in.g.index == 4;
		road_info_clear(&in);
		a &= road_src_next(s, &in, &e) == 1 && in.g.index == 9 &&
		    road_src_slice(s, &sl, &e) == 1 && sl[0] == 5;
		road_info_clear(&in);
		a &= road_src_next(s, &in, &e) == 0;
		OK(a, "two frames with realization indices 4 and 9");
	}
	road_src_free(s);
	fclose(fp);
}

/* Writes a 4 x 3 road of the layers named by layers (nl of them; layer l
 * of node (i, j) = (l + 1) * (0.1 i + 0.01 j) + 1e-7 l, z missing at
 * (2, 1)) through the xyz sink into a malloc'd buffer, or NULL. */
static char *
write_layers(const char *layers, uint32_t nl, size_t *len, rq_err *e)
{
	char *buf = NULL;
	FILE *fp = open_memstream(&buf, len);
	road_sink *k;
	road_info in = test_info(4, 3, 0);
	float s[3 * RGRD_MAX_LAYERS];
	uint64_t i;
	uint32_t j, l;
	int rc;

	in.g.nlayers = nl;
	snprintf(in.layers, sizeof in.layers, "%s", layers);
	rc = road_sink_new(&k, ROAD_FMT_XYZ, fp, "mem", NULL, e);
	if (rc == RQ_OK)
		rc = road_sink_begin(k, &in, e);
	for (i = 0; rc == RQ_OK && i < 4; i++) {
		for (l = 0; l < nl; l++)
			for (j = 0; j < 3; j++)
				s[l * 3 + j] = (float)((l + 1) * (0.1 * (double)i +
				    0.01 * j) + 1e-7 * l);
		if (i == 2)
			s[1] = NAN;
		rc = road_sink_slice(k, s, e);
	}
	if (rc == RQ_OK)
		rc = road_sink_end(k, e);
	road_sink_free(k);
	fclose(fp);
	road_info_clear(&in);
	if (rc != RQ_OK) {
		free(buf);
		return NULL;
	}
	return buf;
}

/* xyz with several layers: every layer a column, `# layers` recorded,
 * read back exactly; a layer that would clash with x, y or frame. */
static void
test_xyz_layers(void)
{
	size_t len;
	rq_err e;
	road_info in;
	char *buf = write_layers("z,std,mu", 3, &len, &e);
	float *v;

	if (!OK(buf != NULL, "xyz writes a road of 3 layers z,std,mu"))
		return;
	OK(strstr(buf, "\n# layers = z,std,mu\n") != NULL &&
	    strstr(buf, "\nx,y,z,std,mu\n") != NULL,
	    "xyz: columns x,y,z,std,mu after '# layers = z,std,mu'");
	OK(strstr(buf, "\n12.54,-0.35,0.2,0.4000001,0.6000002\n") != NULL &&
	    strstr(buf, "12.54,-0.3,") == NULL, "xyz: node (2, 0) holds every "
	    "layer; the node with z missing is left out");
	v = read_road(buf, len, &in, &e);
	if (OK(v != NULL && in.g.nx == 4 && in.g.ny == 3 && in.g.nlayers == 3 &&
	    strcmp(in.layers, "z,std,mu") == 0 && !kv_get(&in.meta, "layers"),
	    "xyz read back: 4 x 3 nodes, layers z,std,mu (%s)", v ? in.layers :
	    e.msg)) {
		int ok = 1;
		uint32_t i, j, l;
		for (i = 0; i < 4; i++)
			for (l = 0; l < 3; l++)
				for (j = 0; j < 3; j++) {
					float w = (float)((l + 1) * (0.1 * i + 0.01 *
					    j) + 1e-7 * l), g = v[(i * 3 + l) * 3 + j];
					ok &= i == 2 && j == 1 ? isnan(g) : g == w;
				}
		OK(ok, "xyz read back: every layer's float32 exact, the "
		    "missing node missing in every layer");
	}
	free(v);
	road_info_clear(&in);
	free(buf);

	buf = write_layers("z,frame", 2, &len, &e);
	OK(!buf && strstr(e.msg, "a layer named 'frame' cannot be an xyz "
	    "column"), "xyz refuses a layer named frame: %s", e.msg);
	free(buf);
	{
		static const char text[] = "# layers = z,std\nx,y,z\n0,0,1\n";
		FILE *fp = fmemopen((void *)text, strlen(text), "r");
		road_src *s = NULL;
		OK(road_src_open(&s, fp, "in.csv", &e) != RQ_OK &&
		    strstr(e.msg, "missing column \"std\""), "xyz reader: a "
		    "layer that '# layers' names and the header lacks: %s",
		    e.msg);
		road_src_free(s);
		fclose(fp);
	}
}

static void
test_resample(void)
{
	/* plane z = 1 + 0.5 x - 0.25 y on a 6 x 5 grid, one NaN */
	char text[4096];
	size_t n;
	int i, j, ok = 1, nanok = 1, k = 0, rc;
	FILE *fp;
	rq_err e;
	road_src *s, *r;
	road_info in;
	const float *sl;

	n = (size_t)sprintf(text, "x,y,z\n");
	for (i = 0; i < 6; i++)
		for (j = 0; j < 5; j++) {
			if (i == 3 && j == 2)
				n += (size_t)sprintf(text + n, "%d,%g,nan\n", i,
				    0.5 * j);
			else
				n += (size_t)sprintf(text + n, "%d,%g,%.9g\n", i,
				    0.5 * j, 1 + 0.5 * i - 0.125 * j);
		}
	s = open_text(text, &fp, &e);
	{
		double region[4] = { 0.5, 4.5, 0.25, 1.75 };
		road_src_resample(&r, s, region, 0.25, 0.125, &e);
	}
	if (OK(road_src_next(r, &in, &e) == 1, "resample starts")) {
		OK(in.g.nx == 17 && in.g.ny == 13 && in.g.x0 == 0.5 &&
		    in.g.y0 == 0.25, "17 x 13 output nodes");
		while ((rc = road_src_slice(r, &sl, &e)) == 1) {
			double x = 0.5 + 0.25 * k;
			for (j = 0; j < 13; j++) {
				double y = 0.25 + 0.125 * j;
				/* does the cell use the NaN node (3, 1.0)? */
				int touches = fabs(x - 3) < 1 && fabs(y - 1) < 0.5;
				if (touches) {
					nanok &= isnan(sl[j]);
				} else
					ok &= fabs(sl[j] - (1 + 0.5 * x -
					    0.25 * y)) < 1e-6;
			}
			k++;
		}
		OK(rc == 0 && k == 17 && ok, "bilinear reproduces the plane");
		OK(nanok, "output nodes touching the missing node are missing");
		road_info_clear(&in);
	}
	road_src_free(r);
	fclose(fp);

	/* region outside the road */
	s = open_text("x,y,z\n0,0,1\n1,0,2\n0,1,3\n1,1,4\n", &fp, &e);
	{
		double region[4] = { 0, 2, 0, 1 };
		road_src_resample(&r, s, region, 0, 0, &e);
	}
	OK(road_src_next(r, &in, &e) == RQ_EARG && strstr(e.msg,
	    "outside the road"), "region outside the road: %s", e.msg);
	road_src_free(r);
	fclose(fp);

	/* aligned crop copies exactly */
	s = open_text("x,y,z\n0,0,1.1\n1,0,2.2\n2,0,3.3\n0,1,4.4\n1,1,5.5\n"
	    "2,1,6.6\n", &fp, &e);
	{
		double region[4] = { 1, 2, 0, 1 };
		road_src_resample(&r, s, region, 0, 0, &e);
	}
	ok = road_src_next(r, &in, &e) == 1 && in.g.nx == 2 && in.g.ny == 2;
	ok &= road_src_slice(r, &sl, &e) == 1 && sl[0] == 2.2f &&
	    sl[1] == 5.5f;
	ok &= road_src_slice(r, &sl, &e) == 1 && sl[0] == 3.3f &&
	    sl[1] == 6.6f;
	OK(ok, "aligned crop copies nodes bit for bit");
	road_info_clear(&in);
	road_src_free(r);
	fclose(fp);
}

static void
test_detect_pipe(void)
{
	static const road_fmt f[3] = { ROAD_FMT_RGRD, ROAD_FMT_CRG,
		ROAD_FMT_XYZ };
	static const char *type[3] = { "rgrd", "crg", "xyz" };
	int k;

	for (k = 0; k < 3; k++) {
		size_t len;
		rq_err e;
		road_sink_opts o = { .keep_nan = 1 };
		char *buf = write_road(f[k], &o, 9, 7, 0, &len, &e);
		struct pipe_cookie c;
		FILE *fp = pipe_open(&c, buf, len);
		road_src *s;
		road_info in;
		const float *sl;
		int rc, n = 0, ok;

		ok = road_src_open(&s, fp, "pipe", &e) == RQ_OK &&
		    strcmp(road_src_type(s), type[k]) == 0 &&
		    road_src_next(s, &in, &e) == 1;
		while (ok && (rc = road_src_slice(s, &sl, &e)) == 1)
			n++;
		OK(ok && n == 9, "%s detected and read through a pipe", type[k]);
		if (ok)
			road_info_clear(&in);
		road_src_free(s);
		fclose(fp);
		free(buf);
	}
}

int
main(void)
{
	test_crg_round_trip();
	test_belgian_block();
	test_crg_fixtures();
	test_mesh();
	test_xyz();
	test_xyz_layers();
	test_resample();
	test_detect_pipe();
	return tap_done();
}
