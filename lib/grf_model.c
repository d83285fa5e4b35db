/*
 * grf_model.c — reading and writing grf-model files (see grf_model.h and
 * man/man5/grf-model.5).
 */
#include "grf_model.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "csvio.h"

static const char *const mean_names[3] = { "zero", "const", "linear" };

/* 1 if log-parameter j of kind on dim inputs is a log (positive). */
static int
is_log(grf_kind kind, int dim, int j)
{
	int m = dim + 1, r, c, n = 1;

	if (kind != GRF_NN_FULL || j == 0)
		return 1;
	for (r = 0; r < m; r++)
		for (c = 0; c <= r; c++, n++)
			if (n == j)
				return r == c;
	return 1;
}

void
grf_model_theta(const grf_model *m, double *theta)
{
	grf_kernel k;
	int j;

	grf_kernel_init(&k, m->kind, m->dim);
	for (j = 0; j < k.np; j++)
		theta[j] = is_log(m->kind, m->dim, j) ? log(m->par[j]) : m->par[j];
}

void
grf_model_set_theta(grf_model *m, const double *theta)
{
	grf_kernel k;
	int j;

	grf_kernel_init(&k, m->kind, m->dim);
	for (j = 0; j < k.np; j++)
		m->par[j] = is_log(m->kind, m->dim, j) ? exp(theta[j]) : theta[j];
}

double
grf_model_mean(const grf_model *m, const double *x)
{
	double v = 0;
	int d;

	if (m->nbeta) {
		v = m->beta[0];
		for (d = 1; d < m->nbeta; d++)
			v += m->beta[d] * x[d - 1];
	}
	return v;
}

void
grf_model_kernel(const grf_model *m, grf_kernel *k)
{
	double th[GRF_MAX_KPAR];

	grf_kernel_init(k, m->kind, m->dim);
	grf_model_theta(m, th);
	grf_kernel_set(k, th);
}


/* The model's parameter entries, in order, into l (with_digest: and the
 * model_digest). */
static int
model_keys(const grf_model *m, kv_list *l, int with_digest, rq_err *e)
{
	grf_kernel k;
	char buf[512];
	int rc, np;

	grf_kernel_init(&k, m->kind, m->dim);
	np = k.np;
	if ((rc = kv_set(l, "format", GRF_MODEL_FORMAT, e)) ||
	    (rc = kv_set(l, "kernel", grf_kind_name(m->kind), e)) ||
	    (rc = kv_setf(l, e, "dims", "%d", m->dim)) ||
	    (rc = kv_set(l, "mean", mean_names[m->mean], e)))
		return rc;
	if (m->nbeta) {
		csvio_fmt_list(buf, sizeof buf, m->beta, m->nbeta);
		if ((rc = kv_set(l, "beta", buf, e)))
			return rc;
	}
	csvio_fmt_double(buf, m->par[0]);
	if ((rc = kv_set(l, "sigma2", buf, e)))
		return rc;
	if (m->kind == GRF_NN || m->kind == GRF_NN_FULL) {
		csvio_fmt_list(buf, sizeof buf, m->par + 1, np - 1);
		if ((rc = kv_set(l, m->kind == GRF_NN ? "nn_sigma" : "nn_chol",
		    buf, e)))
			return rc;
	} else {
		csvio_fmt_list(buf, sizeof buf, m->par + 1, m->dim);
		if ((rc = kv_set(l, "ell", buf, e)))
			return rc;
		if (m->kind == GRF_MATERN) {
			csvio_fmt_double(buf, m->par[1 + m->dim]);
			if ((rc = kv_set(l, "nu", buf, e)))
				return rc;
		}
	}
	csvio_fmt_double(buf, m->nugget);
	if ((rc = kv_set(l, "nugget", buf, e)))
		return rc;
	if (!with_digest)
		return RQ_OK;
	return kv_setf(l, e, "model_digest", "%016llx",
	    (unsigned long long)grf_model_digest(m));
}

uint64_t
grf_model_digest(const grf_model *m)
{
	uint64_t h = 1469598103934665603ull;
	kv_list l = { 0 };
	char buf[40];
	size_t i, k;

#define FNV(p, n) do { const unsigned char *q = (const void *)(p); \
	for (k = 0; k < (n); k++) { h ^= q[k]; h *= 1099511628211ull; } } \
	while (0)
	/* the canonical text of the model keys, then of the data */
	if (model_keys(m, &l, 0, NULL) == RQ_OK)
		for (i = 0; i < l.n; i++) {
			FNV(l.key[i], strlen(l.key[i]) + 1);
			FNV(l.val[i], strlen(l.val[i]) + 1);
		}
	kv_free(&l);
	for (i = 0; i < m->data.n * (size_t)m->dim; i++) {
		int n = csvio_fmt_double(buf, m->data.x[i]);
		FNV(buf, (size_t)n + 1);
	}
	for (i = 0; i < m->data.n; i++) {
		int n = csvio_fmt_double(buf, m->data.y[i]);
		FNV(buf, (size_t)n + 1);
	}
#undef FNV
	return h;
}

int
grf_model_write(FILE *fp, const grf_model *m, rq_err *e)
{
	kv_list l = { 0 };
	const char *cols2[3] = { "x", "y", "z" }, *cols1[2] = { "x", "z" };
	double row[3];
	size_t i, j;
	int rc;

	if ((rc = model_keys(m, &l, 1, e)) != RQ_OK)
		goto out;
	for (i = 0; i < m->meta.n; i++)
		if (!kv_get(&l, m->meta.key[i]) &&
		    (rc = kv_set(&l, m->meta.key[i], m->meta.val[i], e)))
			goto out;
	if ((rc = csvio_write_meta(fp, &l, e)) ||
	    (rc = csvio_write_header(fp, m->dim == 2 ? cols2 : cols1,
	    (size_t)m->dim + 1, e)))
		goto out;
	for (i = 0; i < m->data.n; i++) {
		for (j = 0; j < (size_t)m->dim; j++)
			row[j] = m->data.x[i * (size_t)m->dim + j];
		row[m->dim] = m->data.y[i];
		if ((rc = csvio_write_row(fp, row, (size_t)m->dim + 1, e)))
			goto out;
	}
out:
	kv_free(&l);
	return rc;
}

void
grf_model_free(grf_model *m)
{
	if (!m)
		return;
	free(m->data.x);
	free(m->data.y);
	kv_free(&m->meta);
	memset(m, 0, sizeof *m);
}

/* Parses a comma list of exactly n finite numbers. */
static int
parse_list(const char *s, double *v, int n)
{
	int i;

	for (i = 0; i < n; i++) {
		char tmp[64];
		const char *c = strchr(s, ',');
		size_t len = c ? (size_t)(c - s) : strlen(s);
		if (len == 0 || len >= sizeof tmp)
			return -1;
		memcpy(tmp, s, len);
		tmp[len] = '\0';
		while (len && tmp[len - 1] == ' ')
			tmp[--len] = '\0';
		if (csvio_parse_number(tmp + strspn(tmp, " "), &v[i], 0) != 0)
			return -1;
		if (i + 1 < n && !c)
			return -1;
		if (i + 1 == n && c)
			return -1;
		s = c ? c + 1 : s;
	}
	return 0;
}

static int
need(const kv_list *l, const char *name, const char *key, const char **v,
    rq_err *e)
{
	*v = kv_get(l, key);
	if (!*v)
		return rq_err_set(e, RQ_EDATA, "%s: grf-model: missing '%s'",
		    name, key);
	return RQ_OK;
}

int
grf_model_read(FILE *fp, const char *name, grf_model *m, rq_err *e)
{
	csvio_reader *r = NULL;
	const kv_list *l;
	const char *v;
	grf_kernel k;
	double tmp[GRF_MAX_KPAR];
	long cx, cy = -1, cz;
	size_t cap = 0;
	int rc, i, kind;

	memset(m, 0, sizeof *m);
	if ((rc = csvio_reader_open(&r, fp, name, e)) != RQ_OK)
		return rc;
	l = csvio_meta(r);
/* a bad value of key: name:line (of its comment): message */
#define KBAD(key, fmt, ...) do { rc = rq_err_set(e, RQ_EDATA, "%s:%zu: " fmt, \
	name, csvio_meta_line(r, key), __VA_ARGS__); goto fail; } while (0)
	if ((rc = need(l, name, "format", &v, e)))
		goto fail;
	if (strcmp(v, GRF_MODEL_FORMAT) != 0)
		KBAD("format", "format '%s' is not '%s'", v, GRF_MODEL_FORMAT);
	if ((rc = need(l, name, "kernel", &v, e)))
		goto fail;
	if ((kind = grf_kind_parse(v)) < 0)
		KBAD("kernel", "unknown kernel '%s'", v);
	m->kind = (grf_kind)kind;
	if ((rc = need(l, name, "dims", &v, e)))
		goto fail;
	if (strcmp(v, "1") != 0 && strcmp(v, "2") != 0)
		KBAD("dims", "dims must be 1 or 2, not '%s'", v);
	m->dim = v[0] - '0';
	if ((rc = need(l, name, "mean", &v, e)))
		goto fail;
	for (i = 0; i < 3 && strcmp(v, mean_names[i]) != 0; i++)
		;
	if (i == 3)
		KBAD("mean", "mean must be zero, const or linear, not '%s'", v);
	m->mean = (grf_mean)i;
	m->nbeta = i == 0 ? 0 : i == 1 ? 1 : 1 + m->dim;
	if (m->nbeta) {
		if ((rc = need(l, name, "beta", &v, e)))
			goto fail;
		if (parse_list(v, m->beta, m->nbeta) != 0)
			KBAD("beta", "beta must be %d numbers, not '%s'", m->nbeta, v);
	}
	grf_kernel_init(&k, m->kind, m->dim);
	if ((rc = need(l, name, "sigma2", &v, e)))
		goto fail;
	if (parse_list(v, tmp, 1) != 0 || !(tmp[0] > 0))
		KBAD("sigma2", "sigma2 must be a positive number, not '%s'", v);
	m->par[0] = tmp[0];
	if (m->kind == GRF_NN || m->kind == GRF_NN_FULL) {
		const char *key = m->kind == GRF_NN ? "nn_sigma" : "nn_chol";
		int np = k.np - 1, mm = m->dim + 1, r2, c2, j = 0;
		if ((rc = need(l, name, key, &v, e)))
			goto fail;
		if (parse_list(v, tmp, np) != 0)
			KBAD(key, "%s must be %d numbers, not '%s'", key, np, v);
		for (r2 = 0; r2 < mm; r2++)
			for (c2 = 0; c2 <= (m->kind == GRF_NN ? 0 : r2); c2++, j++) {
				int diag = m->kind == GRF_NN || c2 == r2;
				if (diag && !(tmp[j] > 0))
					KBAD(key, "%s: diagonal entries must be positive",
					    key);
				m->par[1 + j] = tmp[j];
			}
	} else {
		if ((rc = need(l, name, "ell", &v, e)))
			goto fail;
		if (parse_list(v, tmp, m->dim) != 0)
			KBAD("ell", "ell must be %d positive numbers, not '%s'",
			    m->dim, v);
		for (i = 0; i < m->dim; i++) {
			if (!(tmp[i] > 0))
				KBAD("ell", "ell must be positive, not '%s'", v);
			m->par[1 + i] = tmp[i];
		}
		if (m->kind == GRF_MATERN) {
			if ((rc = need(l, name, "nu", &v, e)))
				goto fail;
			if (parse_list(v, tmp, 1) != 0 || !(tmp[0] > 0))
				KBAD("nu", "nu must be a positive number, not '%s'", v);
			m->par[1 + m->dim] = tmp[0];
		}
	}
	if ((rc = need(l, name, "nugget", &v, e)))
		goto fail;
	if (parse_list(v, tmp, 1) != 0 || tmp[0] < 0)
		KBAD("nugget", "nugget must be a number >= 0, not '%s'", v);
	m->nugget = tmp[0];
	/* the data */
	if ((cx = csvio_require(r, "x", e)) < 0 ||
	    (m->dim == 2 && (cy = csvio_require(r, "y", e)) < 0) ||
	    (cz = csvio_require(r, "z", e)) < 0) {
		rc = RQ_EDATA;
		goto fail;
	}
	m->data.dim = m->dim;
	while ((rc = csvio_next(r, e)) == 1) {
		size_t n = m->data.n;
		if (n == cap) {
			double *a, *b;
			cap = cap ? 2 * cap : 1024;
			a = realloc(m->data.x, cap * (size_t)m->dim * sizeof *a);
			if (a)
				m->data.x = a;
			b = realloc(m->data.y, cap * sizeof *b);
			if (b)
				m->data.y = b;
			if (!a || !b) {
				rc = rq_err_set(e, RQ_ENOMEM, "out of memory");
				goto fail;
			}
		}
		if ((rc = csvio_double(r, (size_t)cx, &m->data.x[n * m->dim], 0,
		    e)) || (m->dim == 2 && (rc = csvio_double(r, (size_t)cy,
		    &m->data.x[n * m->dim + 1], 0, e))) ||
		    (rc = csvio_double(r, (size_t)cz, &m->data.y[n], 0, e)))
			goto fail;
		m->data.n++;
	}
	if (rc < 0)
		goto fail;
	if ((rc = kv_merge(&m->meta, l, e)) != RQ_OK)
		goto fail;
	csvio_reader_free(r);
	return RQ_OK;
#undef KBAD
fail:
	csvio_reader_free(r);
	grf_model_free(m);
	return rc;
}
