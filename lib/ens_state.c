/*
 * ens_state.c — ens-state(5) files: writing a batch, reading several in
 * lockstep as one ensemble.
 *
 * Layout (all little-endian; CRC-32 as zlib's):
 *   header  32 bytes: magic "ENSS\r\n\032\n", u16 version, u16 header size,
 *           u32 flags, u32 nruns, u32 nchan, u32 names_len, u32 CRC of
 *           bytes 0..27
 *   names   names_len bytes, then their u32 CRC: nchan channel names,
 *           nruns run names, u32 nmeta, nmeta (key, value) pairs; each
 *           string a u32 length and its bytes
 *   steps   per step: f64 t, then nchan x nruns f64 (channel-major)
 *   trailer 24 bytes: 8-byte end marker (a NaN, so never a time), u64
 *           nsteps, u32 CRC of all step bytes, u32 CRC of bytes 0..19
 */
#include "ens_state.h"
#include "le.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <zlib.h>

#include "csvio.h"

#define STATE_VERSION 1
#define HEADER_SIZE 32
#define TRAILER_SIZE 24
#define NAMES_MAX (64u << 20)   /* bytes of names block */
#define COUNT_MAX (1u << 24)    /* runs, channels */
#define STRING_MAX (1u << 20)

static const unsigned char magic[8] = { 'E', 'N', 'S', 'S', '\r', '\n',
	0x1a, '\n' };
/* "END" and the exponent of a quiet NaN: t is never NaN */
static const unsigned char endmark[8] = { 'E', 'N', 'D', 0, 0, 0, 0xf8,
	0x7f };

/* --- writing ------------------------------------------------------------ */

typedef struct { unsigned char *p; size_t n, cap; int oom; } bytes;

static void
bytes_add(bytes *b, const void *s, size_t n)
{
	if (b->oom)
		return;
	if (b->n + n > b->cap) {
		size_t cap = b->cap ? b->cap : 256;
		unsigned char *q;
		while (cap < b->n + n)
			cap *= 2;
		if (!(q = realloc(b->p, cap))) {
			b->oom = 1;
			return;
		}
		b->p = q;
		b->cap = cap;
	}
	memcpy(b->p + b->n, s, n);
	b->n += n;
}

static void
bytes_str(bytes *b, const char *s)
{
	unsigned char l[4];

	le_put32(l, (uint32_t)strlen(s));
	bytes_add(b, l, 4);
	bytes_add(b, s, strlen(s));
}

int
ens_state_write(const ens_src *src, FILE *fp, const char *name,
    size_t *nsteps, rq_err *e)
{
	unsigned char h[HEADER_SIZE], tr[TRAILER_SIZE], l[4], *blk = NULL;
	bytes nb = { 0 };
	size_t i, nv = src->nruns * src->nchan, steps = 0;
	double t, *vals = NULL;
	uLong crc = crc32(0L, Z_NULL, 0);
	int rc;

	for (i = 0; i < src->nchan; i++)
		bytes_str(&nb, src->chan[i]);
	for (i = 0; i < src->nruns; i++)
		bytes_str(&nb, src->run[i]);
	le_put32(l, (uint32_t)src->meta->n);
	bytes_add(&nb, l, 4);
	for (i = 0; i < src->meta->n; i++) {
		bytes_str(&nb, src->meta->key[i]);
		bytes_str(&nb, src->meta->val[i]);
	}
	if (nb.oom || !(vals = malloc(nv * sizeof *vals)) ||
	    !(blk = malloc(8 * (nv + 1)))) {
		rc = rq_err_set(e, RQ_ENOMEM, "out of memory");
		goto out;
	}
	if (nb.n > NAMES_MAX || src->nruns > COUNT_MAX ||
	    src->nchan > COUNT_MAX) {
		rc = rq_err_set(e, RQ_EARG, "%s: too many runs, channels or "
		    "names for a state file", name);
		goto out;
	}
	memcpy(h, magic, 8);
	le_put16(h + 8, STATE_VERSION);
	le_put16(h + 10, HEADER_SIZE);
	le_put32(h + 12, 0);
	le_put32(h + 16, (uint32_t)src->nruns);
	le_put32(h + 20, (uint32_t)src->nchan);
	le_put32(h + 24, (uint32_t)nb.n);
	le_put32(h + 28, (uint32_t)crc32(0L, h, 28));
	le_put32(l, (uint32_t)crc32(0L, nb.p, (uInt)nb.n));
	fwrite(h, 1, sizeof h, fp);
	fwrite(nb.p, 1, nb.n, fp);
	fwrite(l, 1, 4, fp);
	while ((rc = src->next(src->ctx, &t, vals, e)) == 1) {
		le_put_f64(blk, t);
		for (i = 0; i < nv; i++)
			le_put_f64(blk + 8 * (i + 1), vals[i]);
		crc = crc32(crc, blk, (uInt)(8 * (nv + 1)));
		if (fwrite(blk, 1, 8 * (nv + 1), fp) != 8 * (nv + 1)) {
			rc = rq_err_sys(e, "%s: write error", name);
			goto out;
		}
		steps++;
	}
	if (rc < 0)
		goto out;
	memcpy(tr, endmark, 8);
	le_put64(tr + 8, steps);
	le_put32(tr + 16, (uint32_t)crc);
	le_put32(tr + 20, (uint32_t)crc32(0L, tr, 20));
	fwrite(tr, 1, sizeof tr, fp);
	if (ferror(fp)) {
		rc = rq_err_sys(e, "%s: write error", name);
		goto out;
	}
	if (nsteps)
		*nsteps = steps;
	rc = RQ_OK;
out:
	free(nb.p);
	free(vals);
	free(blk);
	return rc;
}

/* --- reading ------------------------------------------------------------ */

struct state {
	char *path;
	FILE *fp;
	size_t nruns, nchan;
	char **chan, **run;
	kv_list meta;
	unsigned char *blk;  /* one step's values */
	uLong crc;
	size_t steps;
	int ended;
};

struct ens_merge {
	size_t n, nruns, nchan;
	struct state *s;
	char **run;          /* all run names, in order */
	kv_list meta;
	double *tbuf;
	size_t step;
	double t0prev;
};

static int
rd(struct state *s, void *p, size_t n, const char *what, rq_err *e)
{
	size_t got = fread(p, 1, n, s->fp);

	if (got == n)
		return RQ_OK;
	if (ferror(s->fp))
		return rq_err_sys(e, "%s: read error", s->path);
	return rq_err_set(e, RQ_EDATA, "%s: truncated in the %s (not an "
	    "ens-state file, or cut short)", s->path, what);
}

/* A string of the names block at *p (bounded by end). */
static int
take_str(struct state *s, const unsigned char **p, const unsigned char *end,
    char **out, rq_err *e)
{
	uint32_t len;

	if (end - *p < 4 || (len = le_get32(*p)) > STRING_MAX ||
	    (size_t)(end - *p - 4) < len)
		return rq_err_set(e, RQ_EDATA, "%s: bad names block", s->path);
	if (!(*out = malloc(len + 1)))
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	memcpy(*out, *p + 4, len);
	(*out)[len] = '\0';
	if (strlen(*out) != len)
		return rq_err_set(e, RQ_EDATA, "%s: NUL in a name", s->path);
	*p += 4 + len;
	return RQ_OK;
}

static int
state_open(struct state *s, rq_err *e)
{
	unsigned char h[HEADER_SIZE], l[4], *nb = NULL;
	const unsigned char *p, *end;
	uint32_t nlen, nmeta, i;
	struct stat st;
	int rc;

	if (!(s->fp = fopen(s->path, "rb")))
		return rq_err_sys(e, "%s", s->path);
	if ((rc = rd(s, h, sizeof h, "header", e)) != RQ_OK)
		return rc;
	if (memcmp(h, magic, 8) != 0)
		return rq_err_set(e, RQ_EDATA, "%s: not an ens-state file (bad "
		    "magic)", s->path);
	if (le_get32(h + 28) != (uint32_t)crc32(0L, h, 28))
		return rq_err_set(e, RQ_EDATA, "%s: header CRC mismatch "
		    "(corrupt)", s->path);
	if (le_get16(h + 8) != STATE_VERSION || le_get16(h + 10) != HEADER_SIZE)
		return rq_err_set(e, RQ_EDATA, "%s: ens-state version %u is "
		    "not supported (this program reads version %d)", s->path,
		    (unsigned)le_get16(h + 8), STATE_VERSION);
	s->nruns = le_get32(h + 16);
	s->nchan = le_get32(h + 20);
	nlen = le_get32(h + 24);
	/* each name takes at least its 4-byte length (nmeta 4 more) */
	if (le_get32(h + 12) != 0 || s->nruns < 1 || s->nchan < 1 ||
	    s->nruns > COUNT_MAX || s->nchan > COUNT_MAX || nlen > NAMES_MAX ||
	    4 * ((uint64_t)s->nruns + s->nchan) + 4 > nlen)
		return rq_err_set(e, RQ_EDATA, "%s: bad header fields",
		    s->path);
	/* a file must hold the names, the trailer and any step it has:
	 * checked before the header's counts size an allocation */
	if (fstat(fileno(s->fp), &st) == 0 && S_ISREG(st.st_mode)) {
		uint64_t size = (uint64_t)st.st_size, fixed = HEADER_SIZE +
		    (uint64_t)nlen + 4 + TRAILER_SIZE;
		if (size < fixed || (size > fixed && size - fixed < 8 +
		    8 * (uint64_t)s->nchan * s->nruns))
			return rq_err_set(e, RQ_EDATA, "%s: truncated in the %s "
			    "(not an ens-state file, or cut short)", s->path,
			    size < fixed ? "names" : "steps");
	}
	if (!(nb = malloc(nlen ? nlen : 1)) ||
	    !(s->chan = calloc(s->nchan, sizeof *s->chan)) ||
	    !(s->run = calloc(s->nruns, sizeof *s->run)) ||
	    !(s->blk = malloc(8 * s->nchan * s->nruns))) {
		free(nb);
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	}
	if ((rc = rd(s, nb, nlen, "names", e)) != RQ_OK ||
	    (rc = rd(s, l, 4, "names", e)) != RQ_OK)
		goto out;
	if (le_get32(l) != (uint32_t)crc32(0L, nb, nlen)) {
		rc = rq_err_set(e, RQ_EDATA, "%s: names CRC mismatch (corrupt)",
		    s->path);
		goto out;
	}
	p = nb;
	end = nb + nlen;
	for (i = 0; i < s->nchan; i++)
		if ((rc = take_str(s, &p, end, &s->chan[i], e)) != RQ_OK)
			goto out;
	for (i = 0; i < s->nruns; i++)
		if ((rc = take_str(s, &p, end, &s->run[i], e)) != RQ_OK)
			goto out;
	if (end - p < 4) {
		rc = rq_err_set(e, RQ_EDATA, "%s: bad names block", s->path);
		goto out;
	}
	nmeta = le_get32(p);
	p += 4;
	for (i = 0; i < nmeta; i++) {
		char *k = NULL, *v = NULL;
		if ((rc = take_str(s, &p, end, &k, e)) == RQ_OK &&
		    (rc = take_str(s, &p, end, &v, e)) == RQ_OK &&
		    (rc = kv_set(&s->meta, k, v, e)) != RQ_OK)
			rq_err_prefix(e, "%s: metadata: ", s->path);
		free(k);
		free(v);
		if (rc != RQ_OK)
			goto out;
	}
	if (p != end) {
		rc = rq_err_set(e, RQ_EDATA, "%s: bad names block", s->path);
		goto out;
	}
	s->crc = crc32(0L, Z_NULL, 0);
	rc = RQ_OK;
out:
	free(nb);
	return rc;
}

/* Reads the next step of s: 1 (t and s->blk filled), 0 (trailer read
 * and checked), < 0. */
static int
state_step(struct state *s, double *t, rq_err *e)
{
	unsigned char b[TRAILER_SIZE];
	size_t nb = 8 * s->nchan * s->nruns, i;
	int rc, c;

	if ((rc = rd(s, b, 8, "steps", e)) != RQ_OK)
		return rc;
	if (memcmp(b, endmark, 8) == 0) {
		if ((rc = rd(s, b + 8, TRAILER_SIZE - 8, "trailer", e)) != RQ_OK)
			return rc;
		if (le_get32(b + 20) != (uint32_t)crc32(0L, b, 20))
			return rq_err_set(e, RQ_EDATA, "%s: trailer CRC mismatch "
			    "(corrupt)", s->path);
		if (le_get64(b + 8) != s->steps)
			return rq_err_set(e, RQ_EDATA, "%s: the trailer counts "
			    "%llu steps, the file holds %zu (corrupt)", s->path,
			    (unsigned long long)le_get64(b + 8), s->steps);
		if (le_get32(b + 16) != (uint32_t)s->crc)
			return rq_err_set(e, RQ_EDATA, "%s: data CRC mismatch "
			    "(corrupt)", s->path);
		if ((c = getc(s->fp)) != EOF)
			return rq_err_set(e, RQ_EDATA, "%s: data after the "
			    "trailer", s->path);
		s->ended = 1;
		return 0;
	}
	s->crc = crc32(s->crc, b, 8);
	*t = le_get_f64(b);
	if ((rc = rd(s, s->blk, nb, "steps", e)) != RQ_OK)
		return rc;
	s->crc = crc32(s->crc, s->blk, (uInt)nb);
	if (!isfinite(*t))
		return rq_err_set(e, RQ_EDATA, "%s: step %zu: time is not a "
		    "finite number (corrupt)", s->path, s->steps);
	for (i = 0; i < nb; i += 8)
		if (!isfinite(le_get_f64(s->blk + i)))
			return rq_err_set(e, RQ_EDATA, "%s: step %zu: a value is "
			    "not a finite number (corrupt)", s->path, s->steps);
	s->steps++;
	return 1;
}

static int merge_next(void *ctx, double *t, double *vals, rq_err *e);

int
ens_merge_open(ens_merge **out, const char *const *path, size_t n,
    rq_err *e)
{
	ens_merge *m;
	size_t i, j, k;
	int rc;

	*out = NULL;
	if (n == 0)
		return rq_err_set(e, RQ_EARG, "no state files");
	if (!(m = calloc(1, sizeof *m)) || !(m->s = calloc(n, sizeof *m->s)) ||
	    !(m->tbuf = calloc(n, sizeof *m->tbuf))) {
		ens_merge_free(m);
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	}
	m->n = n;
	for (i = 0; i < n; i++) {
		struct state *s = &m->s[i];
		if (!(s->path = strdup(path[i]))) {
			ens_merge_free(m);
			return rq_err_set(e, RQ_ENOMEM, "out of memory");
		}
		if ((rc = state_open(s, e)) != RQ_OK) {
			ens_merge_free(m);
			return rc;
		}
		if (i == 0) {
			m->nchan = s->nchan;
			if ((rc = kv_merge(&m->meta, &s->meta, e)) != RQ_OK) {
				ens_merge_free(m);
				return rc;
			}
		} else {
			int same = s->nchan == m->nchan;
			for (j = 0; same && j < s->nchan; j++)
				same = strcmp(s->chan[j], m->s[0].chan[j]) == 0;
			if (!same) {
				rc = rq_err_set(e, RQ_EDATA, "%s: its channels are "
				    "not those of %s (merge states made with the "
				    "same -c)", s->path, m->s[0].path);
				ens_merge_free(m);
				return rc;
			}
			for (j = m->meta.n; j-- > 0;) {
				const char *v = kv_get(&s->meta, m->meta.key[j]);
				if (!v || strcmp(v, m->meta.val[j]) != 0)
					kv_del(&m->meta, m->meta.key[j]);
			}
		}
		m->nruns += s->nruns;
	}
	if (!(m->run = calloc(m->nruns, sizeof *m->run))) {
		ens_merge_free(m);
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	}
	for (i = 0, k = 0; i < n; i++)
		for (j = 0; j < m->s[i].nruns; j++)
			m->run[k++] = m->s[i].run[j];
	*out = m;
	return RQ_OK;
}

void
ens_merge_src(ens_merge *m, ens_src *src)
{
	src->nruns = m->nruns;
	src->nchan = m->nchan;
	src->chan = (const char *const *)m->s[0].chan;
	src->run = (const char *const *)m->run;
	src->meta = &m->meta;
	src->next = merge_next;
	src->ctx = m;
}

static int
merge_next(void *ctx, double *t, double *vals, rq_err *e)
{
	ens_merge *m = ctx;
	size_t i, c, k, off = 0, ended = 0;
	double tol = 0;
	int rc;

	for (i = 0; i < m->n; i++) {
		if ((rc = state_step(&m->s[i], &m->tbuf[i], e)) < 0)
			return rc;
		ended += rc == 0;
	}
	if (ended) {
		if (ended == m->n)
			return 0;
		for (i = 0; i < m->n; i++)
			if (m->s[i].ended != m->s[0].ended)
				break;
		return rq_err_set(e, RQ_EDATA, "%s has %zu steps but %s has "
		    "more: the states do not cover the same time grid",
		    m->s[0].ended ? m->s[0].path : m->s[i].path, m->step,
		    m->s[0].ended ? m->s[i].path : m->s[0].path);
	}
	tol = ENS_TGRID_RTOL * (m->step ? m->tbuf[0] - m->t0prev :
	    fabs(m->tbuf[0]));
	for (i = 1; i < m->n; i++)
		if (fabs(m->tbuf[i] - m->tbuf[0]) > tol) {
			char a[32], b[32];
			csvio_fmt_double(a, m->tbuf[i]);
			csvio_fmt_double(b, m->tbuf[0]);
			return rq_err_set(e, RQ_EDATA, "%s: step %zu: t = %s, but "
			    "%s has t = %s: the states do not share one time grid",
			    m->s[i].path, m->step, a, m->s[0].path, b);
		}
	*t = m->tbuf[0];
	for (i = 0; i < m->n; i++) {
		struct state *s = &m->s[i];
		for (c = 0; c < m->nchan; c++)
			for (k = 0; k < s->nruns; k++)
				vals[c * m->nruns + off + k] =
				    le_get_f64(s->blk + 8 * (c * s->nruns + k));
		off += s->nruns;
	}
	m->t0prev = m->tbuf[0];
	m->step++;
	return 1;
}

void
ens_merge_free(ens_merge *m)
{
	size_t i, j;

	if (!m)
		return;
	for (i = 0; m->s && i < m->n; i++) {
		struct state *s = &m->s[i];
		if (s->fp)
			fclose(s->fp);
		for (j = 0; s->chan && j < s->nchan; j++)
			free(s->chan[j]);
		for (j = 0; s->run && j < s->nruns; j++)
			free(s->run[j]);
		free(s->chan);
		free(s->run);
		free(s->blk);
		free(s->path);
		kv_free(&s->meta);
	}
	free(m->s);
	free(m->run);
	free(m->tbuf);
	kv_free(&m->meta);
	free(m);
}
