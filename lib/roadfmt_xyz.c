/*
 * roadfmt_xyz.c — roads as CSV `x,y,z[,<layer>...]` rows: reader and
 * writer.
 *
 * Layers: the columns after x and y are the road's layers, z first.  The
 * writer writes every layer and records their names as `# layers =
 * z,...`; the reader reads the layers that entry names, or without it z
 * and an optional mu (other columns are ignored).
 *
 * Reader: the rows may come in any order.  The grid is the one named by
 * `# grid_x = x0,dx,nx` and `# grid_y = y0,dy,ny` metadata when present
 * (the writer records them, so missing border nodes survive a round
 * trip); otherwise it is inferred from the distinct x and y values
 * (spacing = the smallest gap; every value must lie on that lattice
 * within LATTICE_TOL of a spacing).  Nodes without a row are missing
 * (NaN), as are rows whose z is `nan`.  An optional
 * `frame` column (non-negative integers, each frame's rows together)
 * carries several roads, each with that realization index.
 *
 * Writer: one row per node, x-slice by x-slice, y inner; missing nodes
 * (z NaN) are left out unless keep_nan.  Coordinates are written in the
 * shortest exact form of the double, the layers in the shortest form
 * that reads back to the same float32.
 */
#include "roadfmt_int.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "csvio.h"

/* A coordinate belongs to the lattice if it is within this fraction of
 * the spacing from a lattice line. */
#define LATTICE_TOL 1e-6
/* A lattice may have at most this many nodes per data row (plus a
 * margin): more means the points are scattered, not a grid. */
#define LATTICE_FILL 16

/* A data row: its node and line; its nl layer values are in a parallel
 * array, row r's at val[r * nl]. */
struct xyz_row {
	double x, y;
	size_t line;
};

static int
cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return x < y ? -1 : x > y;
}

/* Infers origin, spacing and count of the lattice of the n values v
 * (scratch copy sorted in place).  Returns 0 or -1 (msg set). */
static int
lattice(double *v, size_t n, double *o, double *d, uint64_t *cnt,
    char *msg, size_t cap)
{
	size_t i, m = 1;
	double gap = INFINITY;

	qsort(v, n, sizeof *v, cmp_double);
	for (i = 1; i < n; i++)
		if (v[i] != v[m - 1])
			v[m++] = v[i];
	*o = v[0];
	if (m == 1) {
		*d = 1.0;
		*cnt = 1;
		return 0;
	}
	for (i = 1; i < m; i++)
		if (v[i] - v[i - 1] < gap)
			gap = v[i] - v[i - 1];
	for (i = 1; i < m; i++) {
		double k = round((v[i] - *o) / gap);
		if (fabs(*o + k * gap - v[i]) > LATTICE_TOL * gap + 1e-9 *
		    fabs(v[i]))
			return snprintf(msg, cap, "%.17g is not on the lattice "
			    "%.17g + k * %.17g", v[i], *o, gap), -1;
	}
	/* refine the spacing from the extremes */
	{
		double span = v[m - 1] - *o;
		double k = round(span / gap);
		if (!(k < RGRD_MAX_VALUES))   /* also keeps the cast defined */
			return snprintf(msg, cap, "%.17g .. %.17g at spacing "
			    "%.17g: more than 2^62 nodes", *o, v[m - 1], gap),
			    -1;
		*d = span / k;
		*cnt = (uint64_t)k + 1;
	}
	return 0;
}

/* Parses `origin,spacing,count` of a grid_x / grid_y metadata entry. */
static int
grid_meta(const kv_list *m, const char *key, double *o, double *d,
    uint64_t *cnt)
{
	const char *s = kv_get(m, key);
	unsigned long long k;
	char tail;

	if (!s)
		return 0;
	if (sscanf(s, "%lf,%lf,%llu%c", o, d, &k, &tail) != 3 ||
	    !isfinite(*o) || !(*d > 0) || k < 1)
		return -1;
	*cnt = k;
	return 1;
}

/* Fills rm from the n rows and their values (nl per row, the layers
 * named by layers). */
static int
build_road(road_mem *rm, struct xyz_row *rows, const double *val, size_t n,
    const char *layers, uint32_t nl, const kv_list *meta, const char *name,
    rq_err *e)
{
	double *tmp = malloc((n ? n : 1) * sizeof *tmp);
	size_t *owner = NULL, i;
	char msg[256];
	rgrd_info *g = &rm->info.g;
	uint64_t nx, ny, nodes;
	uint32_t l;
	int rc = RQ_OK, gx, gy;

	if (!tmp)
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	if ((gx = grid_meta(meta, "grid_x", &g->x0, &g->dx, &nx)) < 0 ||
	    (gy = grid_meta(meta, "grid_y", &g->y0, &g->dy, &ny)) < 0 ||
	    gx != gy) {
		rc = rq_err_set(e, RQ_EDATA, "%s: metadata grid_x and grid_y must "
		    "both be 'origin,spacing,count'", name);
		goto out;
	}
	if (!gx) {
		for (i = 0; i < n; i++)
			tmp[i] = rows[i].x;
		if (lattice(tmp, n, &g->x0, &g->dx, &nx, msg, sizeof msg)) {
			rc = rq_err_set(e, RQ_EDATA, "%s: x values do not form "
			    "a regular grid: %s", name, msg);
			goto out;
		}
		for (i = 0; i < n; i++)
			tmp[i] = rows[i].y;
		if (lattice(tmp, n, &g->y0, &g->dy, &ny, msg, sizeof msg)) {
			rc = rq_err_set(e, RQ_EDATA, "%s: y values do not form "
			    "a regular grid: %s", name, msg);
			goto out;
		}
	}
	for (i = 0; i < n; i++) {
		double a = (rows[i].x - g->x0) / g->dx;
		double b = (rows[i].y - g->y0) / g->dy;
		if (fabs(a - round(a)) > LATTICE_TOL || a < -LATTICE_TOL ||
		    round(a) > (double)(nx - 1) || fabs(b - round(b)) >
		    LATTICE_TOL || b < -LATTICE_TOL || round(b) >
		    (double)(ny - 1)) {
			rc = rq_err_set(e, RQ_EDATA, "%s:%zu: x = %.17g, y = "
			    "%.17g is not a node of the grid", name,
			    rows[i].line, rows[i].x, rows[i].y);
			goto out;
		}
	}
	nodes = nx * ny;
	if (ny > RGRD_MAX_NY || (!gx && nodes > (uint64_t)LATTICE_FILL * n +
	    4096) || nodes > ((uint64_t)1 << 34)) {
		rc = rq_err_set(e, RQ_EDATA, "%s: %zu points are not a grid: "
		    "their spacing (dx %g, dy %g) implies %llu x %llu nodes",
		    name, n, g->dx, g->dy, (unsigned long long)nx,
		    (unsigned long long)ny);
		goto out;
	}
	g->nx = nx;
	g->ny = (uint32_t)ny;
	g->nlayers = nl;
	snprintf(rm->info.layers, sizeof rm->info.layers, "%s", layers);
	rm->v = malloc((size_t)nodes * g->nlayers * sizeof(float));
	owner = calloc((size_t)nodes, sizeof *owner);
	if (!rm->v || !owner) {
		rc = rq_err_set(e, RQ_ENOMEM, "out of memory");
		goto out;
	}
	for (i = 0; i < nodes * g->nlayers; i++)
		rm->v[i] = NAN;
	for (i = 0; i < n; i++) {
		uint64_t a = (uint64_t)llround((rows[i].x - g->x0) / g->dx);
		uint64_t b = (uint64_t)llround((rows[i].y - g->y0) / g->dy);
		size_t slot = (size_t)(a * ny + b);
		size_t base = (size_t)a * g->nlayers * ny;
		if (owner[slot]) {
			rc = rq_err_set(e, RQ_EDATA, "%s:%zu: duplicate node "
			    "x = %.17g, y = %.17g (first on line %zu)", name,
			    rows[i].line, rows[i].x, rows[i].y, owner[slot]);
			goto out;
		}
		owner[slot] = rows[i].line;
		for (l = 0; l < nl; l++)
			rm->v[base + l * ny + b] = (float)val[i * nl + l];
	}
out:
	free(tmp);
	free(owner);
	return rc;
}

/* Splits the layer list s (comma-separated, at most RGRD_MAX_LAYERS
 * names) into buf, name[l] pointing into it; returns the count, or -1 if
 * the list is empty, too long or has an empty name. */
static int
split_layers(const char *s, char buf[ROAD_LAYERS_MAX],
    const char *name[RGRD_MAX_LAYERS])
{
	char *p;
	int n = 0;

	if (snprintf(buf, ROAD_LAYERS_MAX, "%s", s) >= ROAD_LAYERS_MAX)
		return -1;
	for (p = buf;; p++) {
		if (n == RGRD_MAX_LAYERS)
			return -1;
		name[n++] = p;
		p += strcspn(p, ",");
		if (p == name[n - 1])
			return -1;
		if (*p == '\0')
			return n;
		*p = '\0';
	}
}

int
road_xyz_read(road_src **out, FILE *fp, const char *name, rq_err *e)
{
	csvio_reader *r = NULL;
	struct xyz_row *rows = NULL;
	double *frame = NULL, *val = NULL;
	road_mem *roads = NULL;
	size_t n = 0, cap = 0, nroads = 0, i, a;
	long cx, cy, cl[RGRD_MAX_LAYERS], cf;
	const char *lname[RGRD_MAX_LAYERS], *ls;
	char lbuf[ROAD_LAYERS_MAX], layers[ROAD_LAYERS_MAX];
	int rc, nl, l;

	if ((rc = csvio_reader_open(&r, fp, name, e)) != RQ_OK)
		return rc;
	if ((cx = csvio_require(r, "x", e)) < 0 ||
	    (cy = csvio_require(r, "y", e)) < 0 ||
	    (cl[0] = csvio_require(r, "z", e)) < 0) {
		rc = RQ_EDATA;
		goto done;
	}
	/* the layers: those `# layers` names (this writer's), else z[,mu] */
	if ((ls = kv_get(csvio_meta(r), "layers"))) {
		if ((nl = split_layers(ls, lbuf, lname)) < 0 ||
		    strcmp(lname[0], "z") != 0) {
			rc = rq_err_set(e, RQ_EDATA, "%s: metadata layers = %s: "
			    "expected up to %d comma-separated column names, z "
			    "first", name, ls, RGRD_MAX_LAYERS);
			goto done;
		}
		for (l = 1; l < nl; l++)
			if ((cl[l] = csvio_require(r, lname[l], e)) < 0) {
				rc = RQ_EDATA;
				goto done;
			}
		snprintf(layers, sizeof layers, "%s", ls);
	} else {
		nl = (cl[1] = csvio_find(r, "mu")) >= 0 ? 2 : 1;
		strcpy(layers, nl == 2 ? "z,mu" : "z");
	}
	cf = csvio_find(r, "frame");
	while ((rc = csvio_next(r, e)) == 1) {
		struct xyz_row *w;
		if (n == cap) {
			size_t nc = cap ? 2 * cap : 4096;
			struct xyz_row *q = realloc(rows, nc * sizeof *q);
			double *v, *f;
			if (q)
				rows = q;
			v = q ? realloc(val, nc * (size_t)nl * sizeof *v) : NULL;
			if (v)
				val = v;
			f = v && cf >= 0 ? realloc(frame, nc * sizeof *f) : frame;
			if (!q || !v || (cf >= 0 && !f)) {
				rc = rq_err_set(e, RQ_ENOMEM, "out of memory");
				goto done;
			}
			frame = f;
			cap = nc;
		}
		w = &rows[n];
		w->line = csvio_line(r);
		if ((rc = csvio_double(r, (size_t)cx, &w->x, 0, e)) ||
		    (rc = csvio_double(r, (size_t)cy, &w->y, 0, e)) ||
		    (cf >= 0 && (rc = csvio_double(r, (size_t)cf, &frame[n], 0,
		    e))))
			goto done;
		for (l = 0; l < nl; l++)
			if ((rc = csvio_double(r, (size_t)cl[l],
			    &val[n * (size_t)nl + (size_t)l], CSVIO_ALLOW_NAN, e)))
				goto done;
		if (cf >= 0 && (frame[n] < 0 || frame[n] != floor(frame[n]) ||
		    frame[n] > 9007199254740992.0)) {
			rc = rq_err_set(e, RQ_EDATA, "%s:%zu: frame must be a "
			    "non-negative integer, not %.17g", name, w->line,
			    frame[n]);
			goto done;
		}
		n++;
	}
	if (rc < 0)
		goto done;
	if (n == 0) {
		rc = rq_err_set(e, RQ_EDATA, "%s: no data rows", name);
		goto done;
	}
	/* split into roads: runs of equal frame */
	for (a = 0; a < n; nroads++) {
		size_t b = a + 1;
		road_mem *q;
		while (cf >= 0 && b < n && frame[b] == frame[a])
			b++;
		if (cf < 0)
			b = n;
		for (i = 0; i < nroads; i++)
			if (cf >= 0 && (double)roads[i].info.g.index == frame[a]) {
				rc = rq_err_set(e, RQ_EDATA, "%s:%zu: rows of "
				    "frame %.0f are not together", name,
				    rows[a].line, frame[a]);
				goto done;
			}
		if (!(q = realloc(roads, (nroads + 1) * sizeof *q))) {
			rc = rq_err_set(e, RQ_ENOMEM, "out of memory");
			goto done;
		}
		roads = q;
		memset(&roads[nroads], 0, sizeof roads[nroads]);
		if ((rc = build_road(&roads[nroads], rows + a, val + a *
		    (size_t)nl, b - a, layers, (uint32_t)nl, csvio_meta(r), name,
		    e)) != RQ_OK) {
			nroads++;
			goto done;
		}
		if ((rc = kv_merge(&roads[nroads].info.meta, csvio_meta(r), e)))
		{
			nroads++;
			goto done;
		}
		if (cf >= 0)
			roads[nroads].info.g.index = (uint64_t)frame[a];
		else {
			const char *s = kv_get(csvio_meta(r), "index");
			roads[nroads].info.g.index = s ? strtoull(s, NULL, 10) : 0;
		}
		{
			const char *s = kv_get(csvio_meta(r), "seed");
			roads[nroads].info.g.seed = s ? strtoull(s, NULL, 10) : 0;
		}
		/* index, seed and layers live in the road_info, not the
		 * metadata */
		kv_del(&roads[nroads].info.meta, "index");
		kv_del(&roads[nroads].info.meta, "seed");
		kv_del(&roads[nroads].info.meta, "grid_x");
		kv_del(&roads[nroads].info.meta, "grid_y");
		kv_del(&roads[nroads].info.meta, "layers");
		a = b;
	}
	rc = road_src_mem_new(out, roads, nroads, "xyz", e);
	roads = NULL;
	nroads = 0;
done:
	for (i = 0; i < nroads; i++) {
		road_info_clear(&roads[i].info);
		free(roads[i].v);
	}
	free(roads);
	free(rows);
	free(val);
	free(frame);
	csvio_reader_free(r);
	return rc;
}

/* ======================= writer ======================= */
struct sink_xyz {
	road_sink k;
	rgrd_info g;
	uint64_t slices;
	char layers[ROAD_LAYERS_MAX];
	char *line;       /* one row's text */
	size_t line_cap;
};

static int
xyz_begin(road_sink *k, const road_info *info, rq_err *e)
{
	struct sink_xyz *p = (struct sink_xyz *)k;
	const char *names[3 + RGRD_MAX_LAYERS], *lname[RGRD_MAX_LAYERS];
	char lbuf[ROAD_LAYERS_MAX];
	size_t n = 0;
	int rc, nl, l;

	if (k->nroads > 1) {
		if (strcmp(p->layers, info->layers) != 0)
			return rq_err_set(e, RQ_EARG, "%s: roads with different "
			    "layers (%s, %s) cannot share one table", k->name,
			    p->layers, info->layers);
	} else {
		kv_list meta = { 0 };
		if ((nl = split_layers(info->layers, lbuf, lname)) < 0 ||
		    (uint32_t)nl != info->g.nlayers)
			return rq_err_set(e, RQ_EARG, "%s: layer list '%s' for "
			    "%lu layers", k->name, info->layers,
			    (unsigned long)info->g.nlayers);
		for (l = 0; l < nl; l++)
			if (strcmp(lname[l], "x") == 0 || strcmp(lname[l], "y") ==
			    0 || strcmp(lname[l], "frame") == 0)
				return rq_err_set(e, RQ_EARG, "%s: a layer named "
				    "'%s' cannot be an xyz column", k->name,
				    lname[l]);
		memcpy(p->layers, info->layers, sizeof p->layers);
		/* a row: frame, x, y and each layer (at most 40 bytes each) */
		p->line_cap = (3 + (size_t)nl) * 40 + 2;
		if (!(p->line = malloc(p->line_cap)))
			return rq_err_set(e, RQ_ENOMEM, "out of memory");
		if ((rc = kv_merge(&meta, &info->meta, e)) != RQ_OK ||
		    (rc = kv_setf(&meta, e, "grid_x", "%.17g,%.17g,%llu",
		    info->g.x0, info->g.dx, (unsigned long long)info->g.nx)) ||
		    (rc = kv_setf(&meta, e, "grid_y", "%.17g,%.17g,%lu",
		    info->g.y0, info->g.dy, (unsigned long)info->g.ny)) ||
		    (nl > 1 && (rc = kv_set(&meta, "layers", info->layers, e))) ||
		    (!k->opts.frame_column && ((rc = kv_setf(&meta, e,
		    "index", "%llu", (unsigned long long)info->g.index)) ||
		    (rc = kv_setf(&meta, e, "seed", "%llu",
		    (unsigned long long)info->g.seed))))) {
			kv_free(&meta);
			return rc;
		}
		rc = csvio_write_meta(k->fp, &meta, e);
		kv_free(&meta);
		if (rc != RQ_OK)
			return rc;
		if (k->opts.frame_column)
			names[n++] = "frame";
		names[n++] = "x";
		names[n++] = "y";
		for (l = 0; l < nl; l++)
			names[n++] = lname[l];
		if ((rc = csvio_write_header(k->fp, names, n, e)) != RQ_OK)
			return rc;
	}
	p->g = info->g;
	p->slices = 0;
	return RQ_OK;
}

static int
xyz_slice(road_sink *k, const float *s, rq_err *e)
{
	struct sink_xyz *p = (struct sink_xyz *)k;
	char fr[32] = "", xs[40];
	uint32_t j, l;

	if (k->opts.frame_column)
		snprintf(fr, sizeof fr, "%llu,", (unsigned long long)p->g.index);
	csvio_fmt_double(xs, road_x(&p->g, p->slices));
	for (j = 0; j < p->g.ny; j++) {
		char *q = p->line;
		if (isnan(s[j]) && !k->opts.keep_nan)
			continue;
		q += sprintf(q, "%s%s,", fr, xs);
		q += csvio_fmt_double(q, road_y(&p->g, j));
		for (l = 0; l < p->g.nlayers; l++) {
			*q++ = ',';
			q += csvio_fmt_float(q, s[(size_t)l * p->g.ny + j]);
		}
		*q++ = '\n';
		fwrite(p->line, 1, (size_t)(q - p->line), k->fp);
	}
	p->slices++;
	return road_sink_check(k, e);
}

static int
xyz_end(road_sink *k, rq_err *e)
{
	struct sink_xyz *p = (struct sink_xyz *)k;

	if (p->slices != p->g.nx)
		return rq_err_set(e, RQ_EARG, "%s: road ended after %llu of "
		    "%llu slices", k->name, (unsigned long long)p->slices,
		    (unsigned long long)p->g.nx);
	return road_sink_check(k, e);
}

static void
xyz_free(road_sink *k)
{
	road_sink_fini(k);
	free(((struct sink_xyz *)k)->line);
	free(k);
}

static const struct road_sink_ops xyz_ops = { xyz_begin, xyz_slice, xyz_end,
	xyz_free };

int
road_sink_xyz_new(road_sink **out, FILE *fp, const char *name,
    const road_sink_opts *opts, rq_err *e)
{
	struct sink_xyz *p = calloc(1, sizeof *p);
	int rc;

	if (!p)
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	if ((rc = road_sink_init(&p->k, &xyz_ops, ROAD_FMT_XYZ, fp, name, opts,
	    e))) {
		free(p);
		return rc;
	}
	*out = &p->k;
	return RQ_OK;
}
