/*
 * csvio.c — strict CSV through libcsv (see csvio.h).
 *
 * Input is fed to libcsv one physical line at a time so that every row
 * knows the line it started on; a row ends with the newline that ends a
 * line (unless a quoted field spans lines), so at most one row completes
 * per line fed.  Field text is kept in one growing buffer per row.
 */
#define _POSIX_C_SOURCE 200809L
#include "csvio.h"

#include <csv.h>
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

struct csvio_reader {
	FILE *fp;
	char *name;
	struct csv_parser p;
	char *line;
	size_t linecap;
	size_t lineno;      /* physical lines read */
	size_t row_line;    /* line where the current row started */
	int mid_row;        /* a quoted field continues on the next line */
	/* the row being assembled / the current row */
	char *buf;
	size_t buflen, bufcap;
	size_t *off;        /* field i starts at buf + off[i] */
	size_t *len;
	size_t nf, fcap;
	int row_done;
	int oom;
	/* header */
	char **cols;
	size_t ncols;
	kv_list meta;
	size_t *meta_line;  /* line of meta entry i (its last setting) */
	size_t meta_cap;
};

static void
on_field(void *s, size_t n, void *data)
{
	csvio_reader *r = data;

	if (r->oom)
		return;
	if (r->nf == r->fcap) {
		size_t cap = r->fcap ? 2 * r->fcap : 16;
		size_t *o = realloc(r->off, cap * sizeof *o), *l;
		if (!o) {
			r->oom = 1;
			return;
		}
		r->off = o;
		if (!(l = realloc(r->len, cap * sizeof *l))) {
			r->oom = 1;
			return;
		}
		r->len = l;
		r->fcap = cap;
	}
	if (r->buflen + n + 1 > r->bufcap) {
		size_t cap = r->bufcap ? r->bufcap : 256;
		char *b;
		while (cap < r->buflen + n + 1)
			cap *= 2;
		if (!(b = realloc(r->buf, cap))) {
			r->oom = 1;
			return;
		}
		r->buf = b;
		r->bufcap = cap;
	}
	if (n)
		memcpy(r->buf + r->buflen, s, n);
	r->buf[r->buflen + n] = '\0';
	r->off[r->nf] = r->buflen;
	r->len[r->nf] = n;
	r->nf++;
	r->buflen += n + 1;
}

static void
on_row(int c, void *data)
{
	csvio_reader *r = data;

	(void)c;
	r->row_done = 1;
}

static int
is_blank_line(const char *s, size_t n)
{
	size_t i;

	for (i = 0; i < n; i++)
		if (s[i] != ' ' && s[i] != '\t' && s[i] != '\r' && s[i] != '\n')
			return 0;
	return 1;
}

/* Records the line of the entry that `key = value` (s, n) just set. */
static int
note_meta_line(csvio_reader *r, const char *s, size_t n, rq_err *e)
{
	const char *eq = memchr(s, '=', n);
	size_t k = (size_t)(eq - s), i;

	while (k && (s[k - 1] == ' ' || s[k - 1] == '\t'))
		k--;
	if (r->meta.n > r->meta_cap) {
		size_t cap = r->meta_cap ? 2 * r->meta_cap : 16, *l;
		while (cap < r->meta.n)
			cap *= 2;
		if (!(l = realloc(r->meta_line, cap * sizeof *l)))
			return rq_err_set(e, RQ_ENOMEM, "out of memory");
		r->meta_line = l;
		r->meta_cap = cap;
	}
	for (i = 0; i < r->meta.n; i++)
		if (strlen(r->meta.key[i]) == k &&
		    memcmp(r->meta.key[i], s, k) == 0)
			r->meta_line[i] = r->lineno;
	return RQ_OK;
}

/* Parses a `# key = value` comment; lines without '=' are plain comments. */
static int
take_comment(csvio_reader *r, const char *s, size_t n, rq_err *e)
{
	size_t a = 1;
	int rc;

	while (n && (s[n - 1] == '\n' || s[n - 1] == '\r'))
		n--;
	if (n <= a || !memchr(s + a, '=', n - a))
		return RQ_OK;
	while (a < n && (s[a] == ' ' || s[a] == '\t'))
		a++;
	if ((rc = kv_parse_line(&r->meta, s + a, n - a, e)) != RQ_OK)
		return rq_err_prefix(e, "%s:%zu: ", r->name, r->lineno);
	return note_meta_line(r, s + a, n - a, e);
}

/* Reads lines until a row completes.  1 row, 0 EOF, <0 error. */
static int
read_row(csvio_reader *r, rq_err *e)
{
	ssize_t n;

	r->nf = 0;
	r->buflen = 0;
	r->row_done = 0;
	for (;;) {
		errno = 0;
		n = getline(&r->line, &r->linecap, r->fp);
		if (n < 0) {
			if (ferror(r->fp))
				return rq_err_sys(e, "%s: read error", r->name);
			if (csv_fini(&r->p, on_field, on_row, r) != 0)
				return rq_err_set(e, RQ_EDATA,
				    "%s:%zu: malformed CSV at end of input (%s)",
				    r->name, r->row_line,
				    csv_strerror(csv_error(&r->p)));
			if (r->oom)
				return rq_err_set(e, RQ_ENOMEM, "out of memory");
			if (r->mid_row && !r->row_done)
				return rq_err_set(e, RQ_EDATA,
				    "%s:%zu: unterminated quoted field",
				    r->name, r->row_line);
			r->mid_row = 0;
			return r->row_done ? 1 : 0;
		}
		r->lineno++;
		if (!r->mid_row) {
			if (is_blank_line(r->line, (size_t)n))
				continue;
			if (r->line[0] == '#') {
				int rc = take_comment(r, r->line, (size_t)n, e);
				if (rc != RQ_OK)
					return rc;
				continue;
			}
			r->row_line = r->lineno;
		}
		if (memchr(r->line, '\0', (size_t)n))
			return rq_err_set(e, RQ_EDATA, "%s:%zu: NUL byte in "
			    "text input (is this a binary file?)", r->name,
			    r->lineno);
		if (csv_parse(&r->p, r->line, (size_t)n, on_field, on_row, r) !=
		    (size_t)n)
			return rq_err_set(e, RQ_EDATA, "%s:%zu: malformed CSV "
			    "(%s)", r->name, r->lineno,
			    csv_strerror(csv_error(&r->p)));
		if (r->oom)
			return rq_err_set(e, RQ_ENOMEM, "out of memory");
		if (r->row_done) {
			r->mid_row = 0;
			return 1;
		}
		r->mid_row = 1;
	}
}

int
csvio_reader_open(csvio_reader **out, FILE *fp, const char *name, rq_err *e)
{
	csvio_reader *r;
	size_t i, j;
	int rc;

	*out = NULL;
	if (!(r = calloc(1, sizeof *r)))
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	r->fp = fp;
	if (!(r->name = strdup(name ? name : "<stdin>")) ||
	    csv_init(&r->p, CSV_STRICT | CSV_STRICT_FINI | CSV_APPEND_NULL) != 0) {
		free(r->name);
		free(r);
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	}
	rc = read_row(r, e);
	if (rc == 0)
		rc = rq_err_set(e, RQ_EDATA, "%s: empty input: no header row",
		    r->name);
	if (rc < 0) {
		csvio_reader_free(r);
		return rc;
	}
	if (!(r->cols = calloc(r->nf, sizeof *r->cols))) {
		csvio_reader_free(r);
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	}
	r->ncols = r->nf;
	for (i = 0; i < r->nf; i++) {
		const char *c = r->buf + r->off[i];
		if (!*c) {
			rc = rq_err_set(e, RQ_EDATA, "%s:%zu:%zu: empty column "
			    "name in header", r->name, r->row_line, i + 1);
			goto fail;
		}
		for (j = 0; j < i; j++)
			if (strcmp(r->cols[j], c) == 0) {
				rc = rq_err_set(e, RQ_EDATA, "%s:%zu:%zu: "
				    "duplicate column \"%s\" in header",
				    r->name, r->row_line, i + 1, c);
				goto fail;
			}
		if (!(r->cols[i] = strdup(c))) {
			rc = rq_err_set(e, RQ_ENOMEM, "out of memory");
			goto fail;
		}
	}
	r->nf = 0;
	*out = r;
	return RQ_OK;
fail:
	csvio_reader_free(r);
	return rc;
}

void
csvio_reader_free(csvio_reader *r)
{
	size_t i;

	if (!r)
		return;
	csv_free(&r->p);
	if (r->cols)
		for (i = 0; i < r->ncols; i++)
			free(r->cols[i]);
	free(r->cols);
	free(r->line);
	free(r->buf);
	free(r->off);
	free(r->len);
	free(r->name);
	kv_free(&r->meta);
	free(r->meta_line);
	free(r);
}

size_t
csvio_ncols(const csvio_reader *r)
{
	return r->ncols;
}

const char *
csvio_colname(const csvio_reader *r, size_t i)
{
	return i < r->ncols ? r->cols[i] : NULL;
}

long
csvio_find(const csvio_reader *r, const char *name)
{
	size_t i;

	for (i = 0; i < r->ncols; i++)
		if (strcmp(r->cols[i], name) == 0)
			return (long)i;
	return -1;
}

long
csvio_require(const csvio_reader *r, const char *name, rq_err *e)
{
	char list[512];
	size_t i, n = 0;
	long k = csvio_find(r, name);

	if (k >= 0)
		return k;
	list[0] = '\0';
	for (i = 0; i < r->ncols && n < sizeof list - 8; i++)
		n += (size_t)snprintf(list + n, sizeof list - n, "%s%s",
		    i ? ", " : "", r->cols[i]);
	return rq_err_set(e, RQ_EDATA, "%s: missing column \"%s\" "
	    "(the header has: %s)", r->name, name, list);
}

const kv_list *
csvio_meta(const csvio_reader *r)
{
	return &r->meta;
}

size_t
csvio_meta_line(const csvio_reader *r, const char *key)
{
	size_t i;

	for (i = 0; i < r->meta.n; i++)
		if (strcmp(r->meta.key[i], key) == 0)
			return r->meta_line[i];
	return 0;
}

int
csvio_next(csvio_reader *r, rq_err *e)
{
	int rc = read_row(r, e);

	if (rc <= 0)
		return rc;
	if (r->nf != r->ncols)
		return rq_err_set(e, RQ_EDATA, "%s:%zu: row has %zu field%s, "
		    "the header has %zu", r->name, r->row_line, r->nf,
		    r->nf == 1 ? "" : "s", r->ncols);
	return 1;
}

size_t
csvio_line(const csvio_reader *r)
{
	return r->row_line;
}

const char *
csvio_name(const csvio_reader *r)
{
	return r->name;
}

const char *
csvio_field(const csvio_reader *r, size_t i)
{
	return i < r->nf ? r->buf + r->off[i] : NULL;
}

/* decimal_syntax: s is [+-]digits[.digits][(e|E)[+-]digits] with a
 * digit before or after the point: strtod alone would also take leading
 * white space, hexadecimal (0x1p3), inf and nan spellings. */
static int
decimal_syntax(const char *s)
{
	int nd = 0;

	if (*s == '+' || *s == '-')
		s++;
	for (; *s >= '0' && *s <= '9'; s++)
		nd++;
	if (*s == '.')
		for (s++; *s >= '0' && *s <= '9'; s++)
			nd++;
	if (!nd)
		return 0;
	if (*s == 'e' || *s == 'E') {
		s++;
		if (*s == '+' || *s == '-')
			s++;
		if (!(*s >= '0' && *s <= '9'))
			return 0;
		while (*s >= '0' && *s <= '9')
			s++;
	}
	return *s == '\0';
}

int
csvio_parse_number(const char *s, double *v, unsigned flags)
{
	char *end;
	double x;

	if (!*s)
		return -1;
	if ((flags & CSVIO_ALLOW_NAN) && (strcmp(s, "nan") == 0 ||
	    strcmp(s, "NaN") == 0 || strcmp(s, "NAN") == 0)) {
		*v = NAN;
		return 0;
	}
	if (!decimal_syntax(s))
		return -1;
	errno = 0;
	x = strtod(s, &end);
	if (end == s || *end || !isfinite(x) || (errno == ERANGE &&
	    fabs(x) > 1.0))
		return -1;
	*v = x;
	return 0;
}

int
csvio_double(const csvio_reader *r, size_t i, double *v, unsigned flags,
    rq_err *e)
{
	const char *s = csvio_field(r, i);

	if (!s)
		return rq_err_set(e, RQ_EARG, "no field %zu", i + 1);
	if (r->len[i] != strlen(s) || csvio_parse_number(s, v, flags) != 0)
		return rq_err_set(e, RQ_EDATA, "%s:%zu:%zu: column \"%s\": "
		    "expected a number, got \"%.40s\"%s", r->name, r->row_line,
		    i + 1, r->cols[i], s, *s ? "" : " (empty field)");
	return RQ_OK;
}

/* Writes the P significant digits d[0..P) of a number with decimal
 * exponent X (d[0] != 0 unless the number is zero) as printf's "%.Pg"
 * does (C11 7.21.6.1: fixed when P > X >= -4, else exponential; trailing
 * zeros and a bare point removed).  Returns the length. */
static int
fmt_g(char *buf, int neg, const char *d, int P, int X)
{
	char *o = buf;
	int i, last = P - 1;

	if (neg)
		*o++ = '-';
	while (last > 0 && d[last] == '0')
		last--;
	if (X >= 0 && X < P) {  /* fixed: ddd[.ddd] */
		memcpy(o, d, (size_t)X + 1);
		o += X + 1;
		if (last > X) {
			*o = '.';
			memcpy(o + 1, d + X + 1, (size_t)(last - X));
			o += last - X + 1;
		}
	} else if (X < 0 && X >= -4) {  /* fixed: 0.000ddd */
		*o++ = '0';
		*o++ = '.';
		for (i = 0; i < -X - 1; i++)
			*o++ = '0';
		memcpy(o, d, (size_t)last + 1);
		o += last + 1;
	} else {
		*o++ = d[0];
		if (last > 0) {
			*o++ = '.';
			for (i = 1; i <= last; i++)
				*o++ = d[i];
		}
		{
			int ax = X < 0 ? -X : X;
			*o++ = 'e';
			*o++ = X < 0 ? '-' : '+';
			if (ax >= 100)
				*o++ = (char)('0' + ax / 100);
			*o++ = (char)('0' + ax / 10 % 10);
			*o++ = (char)('0' + ax % 10);
		}
	}
	*o = '\0';
	return (int)(o - buf);
}

/* ---- exact binary-to-decimal for the common range ----
 *
 * v = M 2^E (M < 2^53) to 17 significant digits in exact 128-bit
 * integer arithmetic, once, and its correct roundings to 15 and 16
 * digits from that expansion: with s = 16 - X (X = floor(log10 |v|)),
 * v 10^s = A / B where A = M 2^max(E,0) 10^max(s,0) and
 * B = 2^max(-E,0) 10^max(-s,0), so v 10^s = q + r / B (10^16 <= q <
 * 10^17, 0 <= r < B).  Rounded to P = 17 - t digits, half to even:
 * D = q / 10^t rounded by the digits q mod 10^t and r, exactly; D 10^t
 * 10^-s reads back as v iff it lies within v's rounding interval:
 * |D 10^t B - A| < C / 2 with C = A / M (one ulp in units of 1/B), <=
 * when M is even (strtod rounds ties to even), and C / 4 below v when
 * M = 2^52 (the gap below a power of two is half).  Numbers whose A or
 * B would not fit (|v| below about 1e-6 or above about 1e38,
 * subnormals) take printf. */
__extension__ typedef unsigned __int128 u128;

static const u128 p10[23] = {
	1, 10, 100, 1000, 10000, 100000, 1000000, 10000000, 100000000,
	1000000000, 10000000000ULL, 100000000000ULL, 1000000000000ULL,
	10000000000000ULL, 100000000000000ULL, 1000000000000000ULL,
	10000000000000000ULL, 100000000000000000ULL, 1000000000000000000ULL,
	10000000000000000000ULL, (u128)10000000000000000000ULL * 10,
	(u128)10000000000000000000ULL * 100,
	(u128)10000000000000000000ULL * 1000
};
/* bits of 10^k */
static const unsigned char p10_bits[23] = {
	1, 4, 7, 10, 14, 17, 20, 24, 27, 30, 34, 37, 40, 44, 47, 50, 54, 57,
	60, 64, 67, 70, 74
};

/* about floor(k log10 2), within one or two, for |k| < 1700 */
static int
floor_log10_pow2(int k)
{
	long t = (long)k * 78913;

	return (int)(t >= 0 ? t >> 18 : -((-t + (1L << 18) - 1) >> 18));
}

/* v's 17-digit expansion: v 10^s = q + r / B, C one ulp of v in units
 * of 1/B, X the decimal exponent */
struct dec17 {
	uint64_t M, q;
	u128 r, B, C;
	int X;
};

/* v = M 2^E (normal: 2^52 <= M < 2^53) into *d; 0, or -1 if out of
 * the exact range. */
static int
dec17(uint64_t M, int E, struct dec17 *d)
{
	int X10 = floor_log10_pow2(E + 52), s, ep, en, sp, sn;
	u128 A, B, C, q, r;

	for (;;) {
		s = 16 - X10;
		ep = E > 0 ? E : 0;
		en = E < 0 ? -E : 0;
		sp = s > 0 ? s : 0;
		sn = s < 0 ? -s : 0;
		if (sp > 22 || sn > 22 || 53 + ep + p10_bits[sp] > 128 ||
		    en + p10_bits[sn] > 124)
			return -1;
		C = p10[sp] << ep;
		A = (u128)M * C;
		if (sn == 0) {
			q = A >> en;
			r = A - (q << en);
			B = (u128)1 << en;
		} else {
			B = p10[sn] << en;
			q = A / B;
			r = A - q * B;
		}
		if (q >= p10[17])
			X10++;  /* the estimate is off by at most one or two */
		else if (q < p10[16])
			X10--;
		else
			break;
	}
	d->M = M;
	d->q = (uint64_t)q;
	d->r = r;
	d->B = B;
	d->C = C;
	d->X = X10;
	return 0;
}

/* v correctly rounded to P (15..17) digits: the P-digit integer *Dout
 * and the decimal exponent *X; 1 if it reads back as v, 0 if not. */
static int
round_dec(const struct dec17 *d, int P, uint64_t *Dout, int *X)
{
	/* divisions by constants (a division by t was a sixth of the time) */
	uint64_t t = P == 17 ? 1 : P == 16 ? 10 : 100;
	uint64_t qq = P == 17 ? d->q : P == 16 ? d->q / 10 : d->q / 100;
	uint64_t rr = d->q - qq * t, m;
	u128 dist;
	int up, ok;

	/* up: the dropped part rr + r / B exceeds t / 2, or is t / 2 and
	 * qq odd; m B + (B - r) or m B + r is then |D t B - A| */
	if (t == 1) {
		up = 2 * d->r > d->B || (2 * d->r == d->B && (qq & 1));
		m = 0;
	} else {
		up = rr > t / 2 || (rr == t / 2 && (d->r > 0 || (qq & 1)));
		m = up ? t - rr - 1 : rr;
	}
	if (m && d->B >= d->C) {
		ok = 0;         /* dist >= B >= C (C < 2^76: m B fits below) */
	} else {
		dist = (u128)m * d->B + (up ? d->B - d->r : d->r);
		if (dist == 0)
			ok = 1;
		else if (!up && d->M == (uint64_t)1 << 52)
			ok = 4 * dist <= d->C;  /* M even: ties read back */
		else
			ok = (d->M & 1) ? 2 * dist < d->C : 2 * dist <= d->C;
	}
	qq += (uint64_t)up;
	*X = d->X;
	if (qq == (uint64_t)p10[P]) {   /* 99..9 rounded up: 10..0 */
		qq = (uint64_t)p10[P - 1];
		++*X;
	}
	*Dout = qq;
	return ok;
}

static const char digit_pairs[201] =
	"00010203040506070809101112131415161718192021222324252627282930313233"
	"34353637383940414243444546474849505152535455565758596061626364656667"
	"6869707172737475767778798081828384858687888990919293949596979899";

/* The 8 decimal digits of u < 10^8 into d, two at a time */
static void
put8(char *d, uint32_t u)
{
	int i;

	for (i = 6; i >= 0; i -= 2) {
		uint32_t q = u / 100, k = 2 * (u - 100 * q);
		d[i] = digit_pairs[k];
		d[i + 1] = digit_pairs[k + 1];
		u = q;
	}
}

/* The 17 decimal digits of D < 10^17 into d[0..17), leading zeros
 * included, so that a P-digit D's digits are d + 17 - P: the last 8,
 * the 8 before them and the first as two independent chains of
 * divisions by 100 (a chain of 17 divisions by 10 was a third of the
 * formatting's time), each digit stored where it stays. */
static void
put_digits(char *d, uint64_t D)
{
	uint64_t hi = D / 100000000;
	uint32_t top = (uint32_t)(hi / 100000000);

	put8(d + 9, (uint32_t)(D - hi * 100000000));
	put8(d + 1, (uint32_t)(hi - (uint64_t)top * 100000000));
	d[0] = (char)('0' + top);
}

/* The shortest of %.15g, %.16g, %.17g that reads back as v: in the
 * common range from v's exact 17-digit expansion (dec17, round_dec),
 * elsewhere with one binary-to-decimal conversion by printf: "%.16e"
 * gives D, the 17 significant digits of v correctly rounded, and D
 * rounded to P < 17 digits is v correctly rounded to P digits unless D
 * itself is a P-digit rounding midpoint (digits P.. of D are 5 then
 * zeros) -- every other midpoint M would lie strictly between v and D,
 * closer to v than D is, which no 17-digit number can be.  That case
 * takes printf's own %.Pg.  Each candidate is checked by strtod. */
int
csvio_fmt_double(char *buf, double v)
{
	char e[32], d[17], r[17];
	int i, P, X, neg, n;

	if (isnan(v))
		return sprintf(buf, "nan");
	if (isinf(v))
		return sprintf(buf, v > 0 ? "inf" : "-inf");
	if (v == 0) {   /* "%.15g" of +-0, without printf (a channel at rest) */
		if (signbit(v)) {
			memcpy(buf, "-0", 3);
			return 2;
		}
		memcpy(buf, "0", 2);
		return 1;
	}
	{
		uint64_t bits, M, D;
		struct dec17 dd;
		int E;

		memcpy(&bits, &v, sizeof bits);
		neg = (int)(bits >> 63);
		E = (int)((bits >> 52) & 0x7ff);
		M = (bits & (((uint64_t)1 << 52) - 1)) | ((uint64_t)1 << 52);
		/* normal (not zero, not subnormal): the first of 15, 16, 17
		 * digits that reads back */
		if (E > 0 && dec17(M, E - 1075, &dd) == 0)
			for (P = 15; P <= 17; P++)
				if (round_dec(&dd, P, &D, &X) == 1) {
					put_digits(r, D);
					return fmt_g(buf, neg, r + 17 - P, P, X);
				}
	}
	snprintf(e, sizeof e, "%.16e", v);
	neg = e[0] == '-';
	d[0] = e[neg];
	memcpy(d + 1, e + neg + 2, 16);
	X = atoi(e + neg + 19);
	for (P = 15; P < 17; P++) {
		int mid = d[P] == '5', carry, Xr = X;
		for (i = P + 1; mid && i < 17; i++)
			mid = d[i] == '0';
		if (mid) {
			n = snprintf(buf, 32, "%.*g", P, v);
		} else {
			memcpy(r, d, (size_t)P);
			carry = d[P] >= '5';
			for (i = P - 1; carry && i >= 0; i--) {
				if (r[i] == '9') {
					r[i] = '0';
				} else {
					r[i]++;
					carry = 0;
				}
			}
			if (carry) {    /* 99..9 rounded up: 10..0 */
				r[0] = '1';
				Xr++;
			}
			n = fmt_g(buf, neg, r, P, Xr);
		}
		if (strtod(buf, NULL) == v)
			return n;
	}
	return fmt_g(buf, neg, d, 17, X);
}

int
csvio_fmt_float(char *buf, float v)
{
	int p;

	if (isnan(v))
		return sprintf(buf, "nan");
	if (isinf(v))
		return sprintf(buf, v > 0 ? "inf" : "-inf");
	for (p = 6; p < 9; p++) {
		int n = snprintf(buf, 32, "%.*g", p, (double)v);
		if (strtof(buf, NULL) == v)
			return n;
	}
	return snprintf(buf, 32, "%.9g", (double)v);
}

char *
csvio_fmt_list(char *buf, size_t cap, const double *v, int n)
{
	size_t k = 0;
	int i;

	buf[0] = '\0';
	for (i = 0; i < n && k + 34 < cap; i++) {
		if (i)
			buf[k++] = ',';
		k += (size_t)csvio_fmt_double(buf + k, v[i]);
	}
	buf[k] = '\0';
	return buf;
}

int
csvio_write_meta(FILE *fp, const kv_list *meta, rq_err *e)
{
	size_t i;

	for (i = 0; i < meta->n; i++)
		fprintf(fp, "# %s = %s\n", meta->key[i], meta->val[i]);
	if (ferror(fp))
		return rq_err_sys(e, "write error");
	return RQ_OK;
}

int
csvio_write_header(FILE *fp, const char *const *names, size_t n, rq_err *e)
{
	size_t i;

	for (i = 0; i < n; i++) {
		if (i)
			fputc(',', fp);
		if (strpbrk(names[i], ",\"\r\n") || names[i][0] == ' ' ||
		    names[i][0] == '#')
			csv_fwrite(fp, names[i], strlen(names[i]));
		else
			fputs(names[i], fp);
	}
	fputc('\n', fp);
	if (ferror(fp))
		return rq_err_sys(e, "write error");
	return RQ_OK;
}

int
csvio_write_row(FILE *fp, const double *v, size_t n, rq_err *e)
{
	char buf[4096];     /* whole numbers of fields, one fwrite each */
	size_t i, k = 0;

	for (i = 0; i < n; i++) {
		if (k > sizeof buf - 40) {
			fwrite(buf, 1, k, fp);
			k = 0;
		}
		if (i)
			buf[k++] = ',';
		k += (size_t)csvio_fmt_double(buf + k, v[i]);
	}
	buf[k++] = '\n';
	fwrite(buf, 1, k, fp);
	if (ferror(fp))
		return rq_err_sys(e, "write error");
	return RQ_OK;
}
