/*
 * ens_run.c — lockstep reading of run files (see ens_run.h).
 *
 * Metadata and header go through csvio (the one strict CSV reader); the
 * data rows, which are all numbers, are split here and converted with
 * ens_num, the hot path: a 200-run study is 12 million fields.  The
 * grammar is csvio's: fields separated by commas, blanks around a field
 * ignored, a field may be quoted ("" inside for a quote), blank lines and
 * `#` lines skipped, CRLF accepted; anything ens_num does not take is
 * handed to csvio_parse_number, so the accepted numbers are csvio's.
 *
 * Each run keeps a store of up to `chunk` parsed rows; a refill parses
 * the next rows of that file.  In chunked mode (more runs than max_open)
 * the file is opened at its saved offset for the refill and closed
 * after it, so at most one run file is open at a time besides stdin.
 */
#define _POSIX_C_SOURCE 200809L
#include "ens_run.h"

#include <errno.h>
#include <fnmatch.h>
#include <pthread.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>

#include "csvio.h"
#include "ens_num.h"

#define CHUNK_OPEN 64      /* rows per refill when every file stays open */
#define CHUNK_REOPEN 512   /* rows per refill when files are reopened */
#define CHUNK_MIN 16       /* ... but at least this many */
#define STORE_BUDGET (64u << 20) /* bytes of parsed rows over all runs */
#define BUF_MAX 65536      /* read buffer per open file */
#define BUF_MIN 8192
#define BUF_BUDGET (64u << 20) /* bytes of read buffers over all runs */
#define FIELD_MAX 256      /* a number field longer than this is bad */
/* Parsing is the hot path and the runs are independent: with at least
 * this many runs a lockstep refill parses the two halves of the ensemble
 * on two threads.  The result, and which error is reported (that of the
 * lowest-numbered run), are those of the serial order. */
#define PARALLEL_MIN_RUNS 8

struct run {
	char *path;
	const char *name;   /* for messages */
	FILE *fp;           /* NULL while closed */
	int is_stdin;
	off_t offset;       /* while closed: offset of the next byte */
	char *buf;
	size_t cap, pos, len;
	int eof;            /* fp has no more bytes */
	size_t lineno;      /* physical lines consumed */
	size_t ncols;
	int *slot;          /* per column: -1 skip, 0 t, 1 + c channel c */
	double *rows;       /* store: chunk rows of 1 + nchan values */
	size_t *rline;
	size_t nrows, rpos;
	int done;           /* the file has no more rows */
	double tprev;
	size_t nread;       /* data rows parsed so far */
	size_t reopens;
	/* resampling: the rows around the current time (1 + nchan each) */
	double *ra, *rb;
	int have_a, have_b;
};

struct ens_runs {
	size_t n, nchan;
	char **chan;
	char **names;
	struct run *r;
	ens_num_tab tab;
	size_t chunk, bufsize;
	int chunked, resample;
	kv_list meta;
	size_t step;        /* time steps delivered */
	double t0prev;      /* the first run's previous time */
};

/* --- buffered lines ------------------------------------------------------ */

static int
run_fill(struct run *r, size_t bufsize, rq_err *e)
{
	size_t got;

	if (r->pos > 0) {
		memmove(r->buf, r->buf + r->pos, r->len - r->pos);
		r->len -= r->pos;
		r->pos = 0;
	}
	if (r->len + 1 >= r->cap) {
		size_t cap = r->cap ? 2 * r->cap : bufsize;
		char *b = realloc(r->buf, cap);
		if (!b)
			return rq_err_set(e, RQ_ENOMEM, "out of memory");
		r->buf = b;
		r->cap = cap;
	}
	got = fread(r->buf + r->len, 1, r->cap - 1 - r->len, r->fp);
	r->len += got;
	if (got == 0) {
		if (ferror(r->fp))
			return rq_err_sys(e, "%s: read error", r->name);
		r->eof = 1;
	}
	return RQ_OK;
}

/* The next physical line: *line, its end *end (at the '\n', or the end
 * of input), with the CR of a CRLF excluded.  1 line, 0 end, < 0 error. */
static int
run_line(struct run *r, size_t bufsize, const char **line, const char **end,
    rq_err *e)
{
	int rc;

	for (;;) {
		/* no pointer arithmetic on a buffer not yet allocated */
		char *s = r->len > r->pos ? r->buf + r->pos : NULL;
		char *nl = s ? memchr(s, '\n', r->len - r->pos) : NULL;
		if (nl || (r->eof && s)) {
			char *stop = nl ? nl : r->buf + r->len;
			if (!nl)
				r->buf[r->len++] = '\n'; /* room kept by run_fill */
			r->pos = (size_t)(stop - r->buf) + 1;
			if (stop > s && stop[-1] == '\r')
				stop--;
			*line = s;
			*end = stop;
			r->lineno++;
			return 1;
		}
		if (r->eof)
			return 0;
		if ((rc = run_fill(r, bufsize, e)) != RQ_OK)
			return rc;
	}
}

/* --- fields -------------------------------------------------------------- */

static int
is_blank(char c)
{
	return c == ' ' || c == '\t';
}

/* End of the field starting at p (quote-aware), p <= e. */
static const char *
field_end(const char *p, const char *e)
{
	const char *q = p;

	while (q < e && is_blank(*q))
		q++;
	if (q < e && *q == '"') {
		for (q++; q < e; q++)
			if (*q == '"') {
				if (q + 1 < e && q[1] == '"')
					q++;
				else
					break;
			}
		if (q < e)
			q++;
	}
	while (q < e && *q != ',')
		q++;
	return q;
}

static size_t
count_fields(const char *p, const char *e)
{
	size_t n = 1;

	for (p = field_end(p, e); p < e; p = field_end(p + 1, e))
		n++;
	return n;
}

/* The text of field [p, q) without blanks and quotes, into out. */
static void
field_text(const char *p, const char *q, char *out, size_t cap)
{
	size_t n = 0;

	while (p < q && is_blank(*p))
		p++;
	while (q > p && is_blank(q[-1]))
		q--;
	if (p < q && *p == '"') {
		for (p++; p < q && n + 1 < cap; p++) {
			if (*p == '"') {
				if (p + 1 < q && p[1] == '"')
					p++;
				else
					break;
			}
			out[n++] = *p;
		}
	} else {
		while (p < q && n + 1 < cap)
			out[n++] = *p++;
	}
	out[n] = '\0';
}

static int
field_error(const struct run *r, size_t col, const char *cname,
    const char *text, rq_err *e)
{
	if (strcmp(text, "nan") == 0 || strcmp(text, "NaN") == 0 ||
	    strcmp(text, "NAN") == 0)
		return rq_err_set(e, RQ_EDATA, "%s:%zu:%zu: column \"%s\": NaN "
		    "(a run must be complete: was a solver step lost?)",
		    r->name, r->lineno, col + 1, cname);
	return rq_err_set(e, RQ_EDATA, "%s:%zu:%zu: column \"%s\": expected "
	    "a number, got \"%.40s\"%s", r->name, r->lineno, col + 1, cname,
	    text, *text ? "" : " (empty field)");
}

static const char *
slot_name(const ens_runs *rs, int sl)
{
	return sl == 0 ? "t" : rs->chan[sl - 1];
}

/* Parses the data line [line, e) into row (1 + nchan values). */
static int
parse_row(ens_runs *rs, struct run *r, const char *line, const char *e,
    double *row, rq_err *err)
{
	const char *p = line, *lim = r->buf + r->len;
	size_t j, nf;

	for (j = 0; j < r->ncols; j++) {
		int sl = r->slot[j];
		if (sl >= 0) {
			double v;
			const char *q = ens_num_parse(&rs->tab, p, lim, &v);
			if (q)
				while (q < e && is_blank(*q))
					q++;
			if (q && q <= e && (q == e || *q == ',')) {
				p = q;
			} else {
				char text[FIELD_MAX];
				q = field_end(p, e);
				field_text(p, q, text, sizeof text);
				if (csvio_parse_number(text, &v, 0) != 0)
					return field_error(r, j,
					    slot_name(rs, sl), text, err);
				p = q;
			}
			row[sl] = v;
		} else {
			p = field_end(p, e);
		}
		if (j + 1 < r->ncols) {
			if (p >= e)
				break;
			p++;
		} else if (p == e) {
			return RQ_OK;
		}
	}
	nf = count_fields(line, e);
	return rq_err_set(err, RQ_EDATA, "%s:%zu: row has %zu field%s, the "
	    "header has %zu", r->name, r->lineno, nf, nf == 1 ? "" : "s",
	    r->ncols);
}

/* --- opening, refilling -------------------------------------------------- */

static int
run_open_file(struct run *r, rq_err *e)
{
	if (r->is_stdin) {
		r->fp = stdin;
		return RQ_OK;
	}
	if (!(r->fp = fopen(r->path, "rb")))
		return rq_err_sys(e, "%s", r->path);
	return RQ_OK;
}

static int
run_reopen(struct run *r, rq_err *e)
{
	int rc;

	if (r->fp)
		return RQ_OK;
	if ((rc = run_open_file(r, e)) != RQ_OK)
		return rc;
	if (fseeko(r->fp, r->offset, SEEK_SET) != 0) {
		rc = rq_err_sys(e, "%s: cannot seek back to byte %lld (files are "
		    "reopened when there are more runs than --max-open)",
		    r->name, (long long)r->offset);
		fclose(r->fp);
		r->fp = NULL;
		return rc;
	}
	r->pos = r->len = 0;
	r->eof = 0;
	r->reopens++;
	return RQ_OK;
}

/* Closes a file between chunks, remembering where the next byte is. */
static int
run_park(struct run *r, rq_err *e)
{
	off_t at;

	if (!r->fp || r->is_stdin)
		return RQ_OK;
	if ((at = ftello(r->fp)) < 0)
		return rq_err_sys(e, "%s: cannot tell the file offset",
		    r->name);
	r->offset = at - (off_t)(r->len - r->pos);
	fclose(r->fp);
	r->fp = NULL;
	free(r->buf);
	r->buf = NULL;
	r->cap = r->pos = r->len = 0;
	return RQ_OK;
}

static int
refill(ens_runs *rs, struct run *r, rq_err *e)
{
	size_t w = rs->nchan + 1;
	const char *line = NULL, *end = NULL;
	int rc;

	r->nrows = r->rpos = 0;
	if (r->done)
		return RQ_OK;
	if ((rc = run_reopen(r, e)) != RQ_OK)
		return rc;
	while (r->nrows < rs->chunk) {
		const char *s;
		double *row = r->rows + r->nrows * w;
		rc = run_line(r, rs->bufsize, &line, &end, e);
		if (rc < 0)
			return rc;
		if (rc == 0) {
			r->done = 1;
			break;
		}
		for (s = line; s < end && is_blank(*s); s++)
			;
		if (s == end || *line == '#')
			continue;
		if ((rc = parse_row(rs, r, line, end, row, e)) != RQ_OK)
			return rc;
		if (r->nread > 0 && !(row[0] > r->tprev)) {
			char a[32], b[32];
			csvio_fmt_double(a, row[0]);
			csvio_fmt_double(b, r->tprev);
			return rq_err_set(e, RQ_EDATA, "%s:%zu: t = %s does not "
			    "increase (the row before has t = %s)", r->name,
			    r->lineno, a, b);
		}
		r->tprev = row[0];
		r->nread++;
		r->rline[r->nrows++] = r->lineno;
	}
	if (r->done && r->nread == 0)
		return rq_err_set(e, RQ_EDATA, "%s: no data rows after the "
		    "header", r->name);
	if (rs->chunked)
		return run_park(r, e);
	return RQ_OK;
}

/* Refills runs k0..k1-1 whose store is used up; on error *bad is the run
 * that failed (the first in order). */
typedef struct refill_job {
	ens_runs *rs;
	size_t k0, k1, bad;
	int rc;
	rq_err err;
} refill_job;

static void *
refill_range(void *arg)
{
	refill_job *j = arg;
	size_t k;

	j->rc = RQ_OK;
	rq_err_clear(&j->err);
	for (k = j->k0; k < j->k1; k++) {
		struct run *r = &j->rs->r[k];
		if (r->rpos == r->nrows &&
		    (j->rc = refill(j->rs, r, &j->err)) != RQ_OK) {
			j->bad = k;
			break;
		}
	}
	return NULL;
}

/* Refills every used-up store, the two halves on two threads. */
static int
refill_all(ens_runs *rs, rq_err *e)
{
	refill_job a = { rs, 0, rs->n / 2, 0, 0, { 0 } };
	refill_job b = { rs, rs->n / 2, rs->n, 0, 0, { 0 } };
	pthread_t th;
	int threaded = rs->n >= PARALLEL_MIN_RUNS &&
	    pthread_create(&th, NULL, refill_range, &b) == 0;

	refill_range(&a);
	if (threaded)
		pthread_join(th, NULL);
	else if (a.rc == RQ_OK)
		refill_range(&b);
	if (a.rc != RQ_OK || b.rc != RQ_OK) {
		refill_job *j = a.rc != RQ_OK ? &a : &b;
		if (e)
			*e = j->err;
		return j->rc;
	}
	return RQ_OK;
}

/* The next row of run r, or NULL at its end (*rc < 0 on error). */
static const double *
take_row(ens_runs *rs, struct run *r, size_t *line, int *rc, rq_err *e)
{
	*rc = RQ_OK;
	if (r->rpos == r->nrows) {
		if ((*rc = refill(rs, r, e)) != RQ_OK || r->nrows == 0)
			return NULL;
	}
	if (line)
		*line = r->rline[r->rpos];
	return r->rows + (r->rpos++) * (rs->nchan + 1);
}

/* Is there another row (refilling if needed)? */
static int
has_row(ens_runs *rs, struct run *r, int *rc, rq_err *e)
{
	*rc = RQ_OK;
	if (r->rpos == r->nrows && (*rc = refill(rs, r, e)) != RQ_OK)
		return 0;
	return r->rpos < r->nrows;
}

static int
matches(const ens_runs_opts *o, const char *name, size_t *hit)
{
	size_t i;
	int any = 0;

	for (i = 0; i < o->npat; i++)
		if (fnmatch(o->pat[i], name, 0) == 0) {
			hit[i]++;
			any = 1;
		}
	return any;
}

/* Opens run k, reads its header, maps its columns. */
static int
run_start(ens_runs *rs, size_t k, const ens_runs_opts *o, rq_err *e)
{
	struct run *r = &rs->r[k];
	csvio_reader *cr = NULL;
	long tcol;
	size_t j, c;
	int rc;

	if ((rc = run_open_file(r, e)) != RQ_OK)
		return rc;
	if ((rc = csvio_reader_open(&cr, r->fp, r->name, e)) != RQ_OK)
		goto fail;
	r->ncols = csvio_ncols(cr);
	r->lineno = csvio_line(cr);
	if (!(r->slot = malloc(r->ncols * sizeof *r->slot))) {
		rc = rq_err_set(e, RQ_ENOMEM, "out of memory");
		goto fail;
	}
	for (j = 0; j < r->ncols; j++)
		r->slot[j] = -1;
	if ((tcol = csvio_require(cr, "t", e)) < 0) {
		rc = RQ_EDATA;
		goto fail;
	}
	r->slot[tcol] = 0;
	if (k == 0) {
		/* the first run chooses the channels */
		size_t *hit = calloc(o->npat + 1, sizeof *hit);
		if (!hit || !(rs->chan = calloc(r->ncols, sizeof *rs->chan))) {
			free(hit);
			rc = rq_err_set(e, RQ_ENOMEM, "out of memory");
			goto fail;
		}
		for (j = 0; j < r->ncols; j++) {
			const char *nm = csvio_colname(cr, j);
			if ((long)j == tcol || (o->npat && !matches(o, nm, hit)))
				continue;
			if (!(rs->chan[rs->nchan] = strdup(nm))) {
				free(hit);
				rc = rq_err_set(e, RQ_ENOMEM, "out of memory");
				goto fail;
			}
			r->slot[j] = (int)(1 + rs->nchan++);
		}
		for (j = 0; j < o->npat; j++)
			if (!hit[j]) {
				rc = rq_err_set(e, RQ_EARG, "%s: -c '%s' matches "
				    "no channel", r->name, o->pat[j]);
				free(hit);
				goto fail;
			}
		free(hit);
		if (rs->nchan == 0) {
			rc = rq_err_set(e, RQ_EDATA, "%s: no channel besides t",
			    r->name);
			goto fail;
		}
		if ((rc = kv_merge(&rs->meta, csvio_meta(cr), e)) != RQ_OK)
			goto fail;
		if (!rs->chunk) {
			/* memory stays bounded whatever the number of runs: the
			 * row stores share a fixed budget (and so do the read
			 * buffers, see ens_runs_open) */
			size_t row = (rs->nchan + 1) * sizeof(double) + sizeof(size_t);
			rs->chunk = rs->chunked ? CHUNK_REOPEN : CHUNK_OPEN;
			if (rs->chunk > STORE_BUDGET / (rs->n * row))
				rs->chunk = STORE_BUDGET / (rs->n * row);
			if (rs->chunk < CHUNK_MIN)
				rs->chunk = CHUNK_MIN;
		}
	} else {
		const kv_list *m = csvio_meta(cr);
		for (c = 0; c < rs->nchan; c++) {
			long col = csvio_require(cr, rs->chan[c], e);
			if (col < 0) {
				rc = RQ_EDATA;
				goto fail;
			}
			r->slot[col] = (int)(1 + c);
		}
		/* keep the metadata every run has with the same value */
		for (j = rs->meta.n; j-- > 0;) {
			const char *v = kv_get(m, rs->meta.key[j]);
			if (!v || strcmp(v, rs->meta.val[j]) != 0)
				kv_del(&rs->meta, rs->meta.key[j]);
		}
	}
	csvio_reader_free(cr);
	cr = NULL;
	if (!(r->rows = malloc(rs->chunk * (rs->nchan + 1) * sizeof *r->rows)) ||
	    !(r->rline = malloc(rs->chunk * sizeof *r->rline)) ||
	    (rs->resample && (!(r->ra = malloc((rs->nchan + 1) *
	    sizeof *r->ra)) || !(r->rb = malloc((rs->nchan + 1) *
	    sizeof *r->rb)))))
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	if (rs->chunked)
		return run_park(r, e);
	return RQ_OK;
fail:
	csvio_reader_free(cr);
	return rc;
}

static int runs_next(void *ctx, double *t, double *vals, rq_err *e);

int
ens_runs_open(ens_runs **out, const char *const *path, size_t n,
    const ens_runs_opts *o, rq_err *e)
{
	ens_runs *rs;
	size_t k, nstdin = 0;
	int rc;

	*out = NULL;
	if (n == 0)
		return rq_err_set(e, RQ_EARG, "no run files");
	for (k = 0; k < n; k++)
		if (strcmp(path[k], "-") == 0)
			nstdin++;
	if (nstdin > 1)
		return rq_err_set(e, RQ_EARG, "standard input (-) can be one "
		    "run only");
	if (!(rs = calloc(1, sizeof *rs)))
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	ens_num_tab_init(&rs->tab);
	rs->n = n;
	rs->resample = o->resample;
	rs->chunked = o->max_open && n > o->max_open;
	rs->chunk = o->chunk_rows; /* 0: chosen with the channels */
	rs->bufsize = BUF_BUDGET / (rs->chunked ? 1 : n);
	rs->bufsize = rs->bufsize > BUF_MAX ? BUF_MAX : rs->bufsize < BUF_MIN ?
	    BUF_MIN : rs->bufsize;
	if (!(rs->r = calloc(n, sizeof *rs->r)) ||
	    !(rs->names = calloc(n, sizeof *rs->names))) {
		ens_runs_free(rs);
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	}
	for (k = 0; k < n; k++) {
		struct run *r = &rs->r[k];
		if (!(r->path = strdup(path[k]))) {
			ens_runs_free(rs);
			return rq_err_set(e, RQ_ENOMEM, "out of memory");
		}
		rs->names[k] = r->path;
		r->is_stdin = strcmp(path[k], "-") == 0;
		r->name = r->is_stdin ? "<stdin>" : r->path;
	}
	for (k = 0; k < n; k++)
		if ((rc = run_start(rs, k, o, e)) != RQ_OK) {
			ens_runs_free(rs);
			return rc;
		}
	*out = rs;
	return RQ_OK;
}

void
ens_runs_src(ens_runs *rs, ens_src *src)
{
	src->nruns = rs->n;
	src->nchan = rs->nchan;
	src->chan = (const char *const *)rs->chan;
	src->run = (const char *const *)rs->names;
	src->meta = &rs->meta;
	src->next = runs_next;
	src->ctx = rs;
}

size_t
ens_runs_reopens(const ens_runs *rs)
{
	size_t k, n = 0;

	for (k = 0; k < rs->n; k++)
		n += rs->r[k].reopens;
	return n;
}

/* --- the lockstep step --------------------------------------------------- */

static int
next_same_grid(ens_runs *rs, double *t, double *vals, rq_err *e)
{
	size_t k, c, n = rs->n, line0;
	const double *row0;
	double tol;
	int rc;

	if (rs->r[0].rpos == rs->r[0].nrows && (rc = refill_all(rs, e)) != RQ_OK)
		return rc;
	row0 = take_row(rs, &rs->r[0], &line0, &rc, e);
	if (rc != RQ_OK)
		return rc;
	if (!row0) {
		for (k = 1; k < n; k++) {
			if (has_row(rs, &rs->r[k], &rc, e))
				return rq_err_set(e, RQ_EDATA, "%s:%zu: more rows "
				    "than %s (%zu); runs must have the same length "
				    "(--resample interpolates onto the first "
				    "run's times)", rs->r[k].name,
				    rs->r[k].rline[rs->r[k].rpos], rs->r[0].name,
				    rs->step);
			if (rc != RQ_OK)
				return rc;
		}
		return 0;
	}
	tol = ENS_TGRID_RTOL * (rs->step ? row0[0] - rs->t0prev :
	    fabs(row0[0]));
	*t = row0[0];
	for (c = 0; c < rs->nchan; c++)
		vals[c * n] = row0[1 + c];
	for (k = 1; k < n; k++) {
		size_t line;
		const double *row = take_row(rs, &rs->r[k], &line, &rc, e);
		if (rc != RQ_OK)
			return rc;
		if (!row)
			return rq_err_set(e, RQ_EDATA, "%s: ends after %zu rows, "
			    "but %s has more; runs must have the same length "
			    "(--resample interpolates onto the first run's "
			    "times)", rs->r[k].name, rs->step, rs->r[0].name);
		if (fabs(row[0] - row0[0]) > tol) {
			char a[32], b[32];
			csvio_fmt_double(a, row[0]);
			csvio_fmt_double(b, row0[0]);
			return rq_err_set(e, RQ_EDATA, "%s:%zu: t = %s, but %s:%zu "
			    "has t = %s at the same row: the runs do not share one "
			    "time grid (--resample interpolates onto the first "
			    "run's times)", rs->r[k].name, line, a, rs->r[0].name,
			    line0, b);
		}
		for (c = 0; c < rs->nchan; c++)
			vals[c * n + k] = row[1 + c];
	}
	rs->t0prev = row0[0];
	rs->step++;
	return 1;
}

static int
next_resampled(ens_runs *rs, double *t, double *vals, rq_err *e)
{
	size_t k, c, n = rs->n, w = (rs->nchan + 1) * sizeof(double);
	const double *row0;
	double tol, tt;
	int rc;

	row0 = take_row(rs, &rs->r[0], NULL, &rc, e);
	if (rc != RQ_OK)
		return rc;
	if (!row0)
		return 0;
	tt = row0[0];
	tol = ENS_TGRID_RTOL * (rs->step ? tt - rs->t0prev : fabs(tt));
	*t = tt;
	for (c = 0; c < rs->nchan; c++)
		vals[c * n] = row0[1 + c];
	for (k = 1; k < n; k++) {
		struct run *r = &rs->r[k];
		const double *row;
		if (!r->have_b) {
			if (!(row = take_row(rs, r, NULL, &rc, e)))
				return rc ? rc : RQ_EDATA;
			memcpy(r->rb, row, w);
			r->have_b = 1;
			if (r->rb[0] > tt + tol) {
				char a[32], b[32];
				csvio_fmt_double(a, r->rb[0]);
				csvio_fmt_double(b, tt);
				return rq_err_set(e, RQ_EDATA, "%s: starts at t = %s, "
				    "after the first run's t = %s (resampling does "
				    "not extrapolate)", r->name, a, b);
			}
		}
		while (r->rb[0] < tt - tol) {
			memcpy(r->ra, r->rb, w);
			r->have_a = 1;
			if (!(row = take_row(rs, r, NULL, &rc, e))) {
				char a[32], b[32];
				if (rc != RQ_OK)
					return rc;
				csvio_fmt_double(a, r->ra[0]);
				csvio_fmt_double(b, tt);
				return rq_err_set(e, RQ_EDATA, "%s: ends at t = %s, "
				    "before the first run's t = %s (resampling does "
				    "not extrapolate)", r->name, a, b);
			}
			memcpy(r->rb, row, w);
		}
		if (fabs(r->rb[0] - tt) <= tol || !r->have_a) {
			for (c = 0; c < rs->nchan; c++)
				vals[c * n + k] = r->rb[1 + c];
		} else {
			double u = (tt - r->ra[0]) / (r->rb[0] - r->ra[0]);
			for (c = 0; c < rs->nchan; c++)
				vals[c * n + k] = r->ra[1 + c] +
				    u * (r->rb[1 + c] - r->ra[1 + c]);
		}
	}
	rs->t0prev = tt;
	rs->step++;
	return 1;
}

static int
runs_next(void *ctx, double *t, double *vals, rq_err *e)
{
	ens_runs *rs = ctx;

	return rs->resample ? next_resampled(rs, t, vals, e) :
	    next_same_grid(rs, t, vals, e);
}

void
ens_runs_free(ens_runs *rs)
{
	size_t k, c;

	if (!rs)
		return;
	for (k = 0; rs->r && k < rs->n; k++) {
		struct run *r = &rs->r[k];
		if (r->fp && !r->is_stdin)
			fclose(r->fp);
		free(r->path);
		free(r->buf);
		free(r->slot);
		free(r->rows);
		free(r->rline);
		free(r->ra);
		free(r->rb);
	}
	for (c = 0; rs->chan && c < rs->nchan; c++)
		free(rs->chan[c]);
	free(rs->chan);
	free(rs->names);
	free(rs->r);
	kv_free(&rs->meta);
	free(rs);
}

/* --- paired differences ----------------------------------------------------- */

struct ens_paired {
	ens_src in;
	size_t n;        /* pairs */
	double *both;    /* a step of in: nchan x 2n values */
	char **names;    /* "A_k - B_k" */
	kv_list meta;
};

static int
paired_next(void *ctx, double *t, double *vals, rq_err *e)
{
	struct ens_paired *p = ctx;
	size_t n = p->n, c, k;
	int rc = p->in.next(p->in.ctx, t, p->both, e);

	if (rc != 1)
		return rc;
	for (c = 0; c < p->in.nchan; c++) {
		const double *a = p->both + c * 2 * n, *b = a + n;
		for (k = 0; k < n; k++)
			vals[c * n + k] = a[k] - b[k];
	}
	return 1;
}

int
ens_paired_open(ens_paired **out, const ens_src *in, rq_err *e)
{
	struct ens_paired *p;
	size_t n = in->nruns / 2, k;

	*out = NULL;
	if (in->nruns % 2 != 0 || n == 0)
		return rq_err_set(e, RQ_EARG, "paired runs: %zu runs are not two "
		    "sets of the same size (A_0 .. A_n-1, then B_0 .. B_n-1)",
		    in->nruns);
	if (!(p = calloc(1, sizeof *p)))
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	p->in = *in;
	p->n = n;
	if (!(p->both = malloc((in->nchan ? in->nchan : 1) * 2 * n *
	    sizeof *p->both)) || !(p->names = calloc(n, sizeof *p->names))) {
		ens_paired_free(p);
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	}
	for (k = 0; k < n; k++) {
		size_t len = strlen(in->run[k]) + strlen(in->run[n + k]) + 4;
		if (!(p->names[k] = malloc(len))) {
			ens_paired_free(p);
			return rq_err_set(e, RQ_ENOMEM, "out of memory");
		}
		snprintf(p->names[k], len, "%s - %s", in->run[k], in->run[n + k]);
	}
	if (kv_merge(&p->meta, in->meta, e) != RQ_OK ||
	    kv_set(&p->meta, "paired", "A_k - B_k: run k of the first half "
	    "of the inputs minus run k of the second", e) != RQ_OK) {
		ens_paired_free(p);
		return RQ_ENOMEM;
	}
	*out = p;
	return RQ_OK;
}

void
ens_paired_src(ens_paired *p, ens_src *src)
{
	src->nruns = p->n;
	src->nchan = p->in.nchan;
	src->chan = p->in.chan;
	src->run = (const char *const *)p->names;
	src->meta = &p->meta;
	src->next = paired_next;
	src->ctx = p;
}

void
ens_paired_free(ens_paired *p)
{
	size_t k;

	if (!p)
		return;
	for (k = 0; p->names && k < p->n; k++)
		free(p->names[k]);
	free(p->names);
	free(p->both);
	kv_free(&p->meta);
	free(p);
}
