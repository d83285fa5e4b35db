/*
 * mbd_model.c — the model file (mbd-model(5)): an INI-like text of
 * sections `[type name]` holding `key = value` lines, read strictly
 * (unknown sections and keys, duplicates and malformed values are errors
 * that name file, line, section and key), and turned into an mbd_system:
 * bodies placed in dependency order (a body may be placed relative to a
 * marker of another), joints expanded into basic constraints, motions
 * attached to their joints, force elements, curves, output aliases.
 */
#include "mbd_int.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>

#include "csvio.h"

/* ---- the INI layer ------------------------------------------------------- */

typedef struct ini_entry {
	char *key, *val;
	size_t line;
	int used;
} ini_entry;

typedef struct ini_sec {
	char *type, *name;
	size_t line;
	ini_entry *e;
	size_t n, cap;
	int used;
} ini_sec;

typedef struct ini {
	ini_sec *s;
	size_t n, cap;
	const char *file;
	const char *dir;
} ini;

static char *
dupn(const char *s, size_t n)
{
	char *p = malloc(n + 1);

	if (p) {
		memcpy(p, s, n);
		p[n] = '\0';
	}
	return p;
}

static void
ini_free(ini *f)
{
	size_t i, k;

	for (i = 0; i < f->n; i++) {
		for (k = 0; k < f->s[i].n; k++) {
			free(f->s[i].e[k].key);
			free(f->s[i].e[k].val);
		}
		free(f->s[i].e);
		free(f->s[i].type);
		free(f->s[i].name);
	}
	free(f->s);
}

static int
is_blank(int c)
{
	return c == ' ' || c == '\t' || c == '\r';
}

static int
key_char(int c)
{
	return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
	    (c >= '0' && c <= '9') || c == '_' || c == '.' || c == '-';
}

static int
ini_parse(ini *f, const char *text, size_t len, rq_err *e)
{
	size_t pos = 0, line = 0;
	ini_sec *cur = NULL;

	while (pos < len) {
		size_t a = pos, b, k;
		const char *l;
		line++;
		while (pos < len && text[pos] != '\n')
			pos++;
		b = pos;
		if (pos < len)
			pos++;
		l = text + a;
		for (k = a; k < b; k++)
			if (text[k] == '\0' || ((unsigned char)text[k] < 0x20 &&
			    text[k] != '\t' && text[k] != '\r'))
				return rq_err_set(e, RQ_EDATA, "%s:%zu: control "
				    "character in the model text", f->file, line);
		/* comments: a line starting with # or ;, or " #" inline */
		while (a < b && is_blank(text[a]))
			a++;
		if (a == b || text[a] == '#' || text[a] == ';')
			continue;
		for (k = a + 1; k < b; k++)
			if (text[k] == '#' && is_blank(text[k - 1])) {
				b = k;
				break;
			}
		while (b > a && is_blank(text[b - 1]))
			b--;
		l = text + a;
		if (*l == '[') {
			const char *p = l + 1, *end = text + b, *t0, *t1, *n0, *n1;
			ini_sec *sec;
			if (end[-1] != ']')
				return rq_err_set(e, RQ_EDATA, "%s:%zu: a section "
				    "header must end with ']'", f->file, line);
			end--;
			while (p < end && is_blank(*p))
				p++;
			t0 = p;
			while (p < end && !is_blank(*p))
				p++;
			t1 = p;
			while (p < end && is_blank(*p))
				p++;
			n0 = p;
			while (p < end && !is_blank(*p))
				p++;
			n1 = p;
			while (p < end && is_blank(*p))
				p++;
			if (t0 == t1 || p != end)
				return rq_err_set(e, RQ_EDATA, "%s:%zu: expected "
				    "[type] or [type name]", f->file, line);
			if (f->n == f->cap) {
				size_t nc = f->cap ? 2 * f->cap : 16;
				ini_sec *ns = realloc(f->s, nc * sizeof *ns);
				if (!ns)
					return rq_err_set(e, RQ_ENOMEM, "out of memory");
				f->s = ns;
				f->cap = nc;
			}
			sec = &f->s[f->n];
			memset(sec, 0, sizeof *sec);
			sec->line = line;
			sec->type = dupn(t0, (size_t)(t1 - t0));
			sec->name = n0 < n1 ? dupn(n0, (size_t)(n1 - n0)) : NULL;
			f->n++;
			if (!sec->type || (n0 < n1 && !sec->name))
				return rq_err_set(e, RQ_ENOMEM, "out of memory");
			for (k = 0; k + 1 < f->n; k++)
				if (strcmp(f->s[k].type, sec->type) == 0 &&
				    ((!sec->name && !f->s[k].name) ||
				    (sec->name && f->s[k].name &&
				    strcmp(f->s[k].name, sec->name) == 0)))
					return rq_err_set(e, RQ_EDATA, "%s:%zu: [%s%s%s] "
					    "repeats the section of line %zu", f->file,
					    line, sec->type, sec->name ? " " : "",
					    sec->name ? sec->name : "", f->s[k].line);
			cur = sec;
		} else {
			const char *p = l, *end = text + b, *k0, *k1, *v0;
			ini_entry *en;
			k0 = p;
			while (p < end && key_char(*p))
				p++;
			k1 = p;
			while (p < end && is_blank(*p))
				p++;
			if (k0 == k1 || p == end || *p != '=')
				return rq_err_set(e, RQ_EDATA, "%s:%zu: expected "
				    "'key = value'", f->file, line);
			p++;
			while (p < end && is_blank(*p))
				p++;
			v0 = p;
			if (!cur)
				return rq_err_set(e, RQ_EDATA, "%s:%zu: key '%.*s' "
				    "before any [section]", f->file, line,
				    (int)(k1 - k0), k0);
			for (k = 0; k < cur->n; k++)
				if (strlen(cur->e[k].key) == (size_t)(k1 - k0) &&
				    memcmp(cur->e[k].key, k0, (size_t)(k1 - k0)) == 0)
					return rq_err_set(e, RQ_EDATA, "%s:%zu: key '%s' "
					    "repeats line %zu", f->file, line,
					    cur->e[k].key, cur->e[k].line);
			if (cur->n == cur->cap) {
				size_t nc = cur->cap ? 2 * cur->cap : 8;
				ini_entry *ne = realloc(cur->e, nc * sizeof *ne);
				if (!ne)
					return rq_err_set(e, RQ_ENOMEM, "out of memory");
				cur->e = ne;
				cur->cap = nc;
			}
			en = &cur->e[cur->n];
			en->key = dupn(k0, (size_t)(k1 - k0));
			en->val = dupn(v0, (size_t)(end - v0));
			en->line = line;
			en->used = 0;
			cur->n++;
			if (!en->key || !en->val)
				return rq_err_set(e, RQ_ENOMEM, "out of memory");
		}
	}
	return RQ_OK;
}

/* ---- building context ---------------------------------------------------- */

typedef struct build {
	ini f;
	mbd_system *s;
	rq_err *e;
	/* per body: section, placed flag */
	ini_sec **bsec;
	int *placed;
	double (*frame)[12];   /* body frame: origin (3), axes (9) in ground */
	double (*cm)[3];       /* CoM in body-frame coordinates */
	mbd_fn *drive_fn;      /* motions, per joint */
} build;

static const char *
sec_label(const ini_sec *s, char *buf, size_t n)
{
	snprintf(buf, n, "[%s%s%s]", s->type, s->name ? " " : "",
	    s->name ? s->name : "");
	return buf;
}

static int __attribute__((format(printf, 4, 5)))
err_key(build *B, const ini_sec *s, const ini_entry *en, const char *fmt, ...)
{
	char lab[160], msg[RQ_ERR_MSG];
	va_list ap;

	va_start(ap, fmt);
	vsnprintf(msg, sizeof msg, fmt, ap);
	va_end(ap);
	return rq_err_set(B->e, RQ_EDATA, "%s:%zu: %s key '%s': %s", B->f.file,
	    en->line, sec_label(s, lab, sizeof lab), en->key, msg);
}

static int __attribute__((format(printf, 3, 4)))
err_sec(build *B, const ini_sec *s, const char *fmt, ...)
{
	char lab[160], msg[RQ_ERR_MSG];
	va_list ap;

	va_start(ap, fmt);
	vsnprintf(msg, sizeof msg, fmt, ap);
	va_end(ap);
	return rq_err_set(B->e, RQ_EDATA, "%s:%zu: %s: %s", B->f.file, s->line,
	    sec_label(s, lab, sizeof lab), msg);
}

static ini_entry *
get(ini_sec *s, const char *key)
{
	size_t k;

	for (k = 0; k < s->n; k++)
		if (strcmp(s->e[k].key, key) == 0) {
			s->e[k].used = 1;
			return &s->e[k];
		}
	return NULL;
}

/* Every key of s must be one of the comma-separated names in known
 * (a name ending in ".*" stands for any suffix, e.g. marker.*).  Checked
 * before a section is used, so that a misspelt key is reported as such
 * rather than as a missing one. */
static int
check_known(build *B, ini_sec *s, const char *known)
{
	size_t k;

	for (k = 0; k < s->n; k++) {
		const char *p = known, *key = s->e[k].key;
		int found = 0;
		while (*p && !found) {
			const char *q = strchr(p, ',');
			size_t n = q ? (size_t)(q - p) : strlen(p);
			while (*p == ' ') {
				p++;
				n--;
			}
			if (n >= 2 && p[n - 1] == '*' && p[n - 2] == '.')
				found = strncmp(key, p, n - 1) == 0;
			else
				found = strlen(key) == n && strncmp(key, p, n) == 0;
			p = q ? q + 1 : p + n;
		}
		if (!found)
			return err_key(B, s, &s->e[k], "unknown key (known: %s)",
			    known);
	}
	return RQ_OK;
}

/* Splits v into tokens at blanks and commas: returns the count (<= max). */
static int
tokens(const char *v, char tok[][64], int max)
{
	int n = 0;

	while (*v) {
		size_t k = 0;
		while (*v && (is_blank(*v) || *v == ','))
			v++;
		if (!*v)
			break;
		if (n == max)
			return max + 1;
		while (*v && !is_blank(*v) && *v != ',') {
			if (k < 63)
				tok[n][k++] = *v;
			v++;
		}
		tok[n][k] = '\0';
		n++;
	}
	return n;
}

static int
num(const char *s, double *v)
{
	char *end;

	errno = 0;
	*v = strtod(s, &end);
	return (*s && !*end && errno != ERANGE && isfinite(*v)) ? 0 : -1;
}

/* Exactly n numbers from entry en (or the count read into *got if
 * got != NULL, between 1 and n). */
static int
get_nums(build *B, ini_sec *s, ini_entry *en, double *out, int n, int *got)
{
	char tok[16][64];
	int k, m = tokens(en->val, tok, 16);

	if (m > n || (!got && m != n) || m == 0)
		return err_key(B, s, en, "expected %s%d number%s, got '%s'",
		    got ? "up to " : "", n, n == 1 ? "" : "s", en->val);
	for (k = 0; k < m; k++)
		if (num(tok[k], &out[k]) != 0)
			return err_key(B, s, en, "expected a number, got '%s'",
			    tok[k]);
	if (got)
		*got = m;
	return RQ_OK;
}

/* All the numbers of entry en into *out (malloc'd, the caller frees;
 * *n of them, at least 1). */
static int
get_list(build *B, ini_sec *s, ini_entry *en, double **out, int *n)
{
	const char *p = en->val;
	char tok[64];
	int cap = 16, m = 0;
	double *v = malloc((size_t)cap * sizeof *v);

	*out = NULL;
	while (v) {
		size_t len;
		while (*p == ' ' || *p == '\t')
			p++;
		if (!*p)
			break;
		len = strcspn(p, " \t");
		if (len >= sizeof tok || (memcpy(tok, p, len), tok[len] = '\0',
		    num(tok, &v[m]) != 0)) {
			free(v);
			return err_key(B, s, en, "expected a number, got '%.*s'",
			    (int)(len < 40 ? len : 40), p);
		}
		p += len;
		if (++m == cap) {
			double *w = realloc(v, (size_t)(cap *= 2) * sizeof *v);
			if (!w)
				free(v);
			v = w;
		}
	}
	if (!v)
		return rq_err_set(B->e, RQ_ENOMEM, "out of memory");
	if (m == 0) {
		free(v);
		return err_key(B, s, en, "empty value");
	}
	*out = v;
	*n = m;
	return RQ_OK;
}

/* A spring's tension map from map.length (m, increasing), map.velocity
 * (m/s, increasing), map.tension (one row of lengths per velocity, N)
 * and map.round (m/s, default 0) into f->map. */
static int
parse_map(build *B, ini_sec *s, mbd_force *f)
{
	ini_entry *el = get(s, "map.length"), *ev = get(s, "map.velocity"),
	    *et = get(s, "map.tension"), *er = get(s, "map.round");
	double *L = NULL, *V = NULL, *T = NULL;
	int nl = 0, nv = 0, nt = 0, k, i, rc;
	mbd_map *m;

	if (!el && !ev && !et && !er)
		return RQ_OK;
	if (!el || !ev || !et)
		return err_sec(B, s, "a tension map needs map.length, "
		    "map.velocity and map.tension");
	if ((rc = get_list(B, s, el, &L, &nl)) != RQ_OK ||
	    (rc = get_list(B, s, ev, &V, &nv)) != RQ_OK ||
	    (rc = get_list(B, s, et, &T, &nt)) != RQ_OK)
		goto out;
	rc = RQ_EDATA;
	if (nl < 2) {
		err_key(B, s, el, "at least 2 lengths expected");
		goto out;
	}
	for (k = 1; k < nl; k++)
		if (!(L[k] > L[k - 1])) {
			err_key(B, s, el, "the lengths must increase");
			goto out;
		}
	for (k = 1; k < nv; k++)
		if (!(V[k] > V[k - 1])) {
			err_key(B, s, ev, "the velocities must increase");
			goto out;
		}
	if (nt != nl * nv) {
		err_key(B, s, et, "%d tensions for %d velocities x %d lengths",
		    nt, nv, nl);
		goto out;
	}
	if (!(m = calloc(1, sizeof *m)) ||
	    !(m->row = calloc((size_t)nv, sizeof *m->row))) {
		free(m);
		rc = rq_err_set(B->e, RQ_ENOMEM, "out of memory");
		goto out;
	}
	f->map = m;
	m->nv = nv;
	m->v = V;
	V = NULL;
	if (er && (rc = get_nums(B, s, er, &m->round, 1, NULL)) != RQ_OK)
		goto out;
	if (!(m->round >= 0)) {
		rc = err_key(B, s, er, "must be >= 0, got %s", er->val);
		goto out;
	}
	for (k = 0; k < nv; k++) {
		mbd_curve *c = &m->row[k];
		c->n = (size_t)nl;
		c->pchip = 1;
		c->name = malloc(strlen(f->name) + 1);
		c->x = malloc((size_t)nl * sizeof *c->x);
		c->y = malloc((size_t)nl * sizeof *c->y);
		if (!c->name || !c->x || !c->y) {
			rc = rq_err_set(B->e, RQ_ENOMEM, "out of memory");
			goto out;
		}
		strcpy(c->name, f->name);
		for (i = 0; i < nl; i++) {
			c->x[i] = L[i];
			c->y[i] = T[(size_t)k * nl + i];
		}
		if ((rc = mbd_curve_build(c, B->e)) != RQ_OK)
			goto out;
	}
	rc = RQ_OK;
out:
	free(L);
	free(V);
	free(T);
	return rc;
}

static int
get_vec(build *B, ini_sec *s, const char *key, double *out, int n,
    int required)
{
	ini_entry *en = get(s, key);

	if (!en)
		return required ? err_sec(B, s, "missing key '%s'", key) : RQ_OK;
	return get_nums(B, s, en, out, n, NULL);
}

static int
get_pos(build *B, ini_sec *s, const char *key, double *v, int required)
{
	ini_entry *en = get(s, key);
	int rc;

	if (!en)
		return required ? err_sec(B, s, "missing key '%s'", key) : RQ_OK;
	if ((rc = get_nums(B, s, en, v, 1, NULL)) != RQ_OK)
		return rc;
	if (!(*v > 0))
		return err_key(B, s, en, "must be positive, got %s", en->val);
	return RQ_OK;
}

/* ---- rotations ------------------------------------------------------------ */

static void
axis_rot(double *R, int axis, double a)
{
	double c = cos(a), s = sin(a);

	m3_identity(R);
	switch (axis) {
	case 0:
		R[4] = c; R[5] = -s; R[7] = s; R[8] = c;
		break;
	case 1:
		R[0] = c; R[2] = s; R[6] = -s; R[8] = c;
		break;
	default:
		R[0] = c; R[1] = -s; R[3] = s; R[4] = c;
	}
}

/* Orientation spec from tokens tok[0..n): successive rotations about the
 * current axes (x|y|z ANGLE in radians, xdeg|ydeg|zdeg ANGLE in
 * degrees), `quat e0 e1 e2 e3`, or `zx Zx Zy Zz Xx Xy Xz` (z axis, and a
 * direction in the x-z plane). */
static int
parse_orient(build *B, ini_sec *s, ini_entry *en, char tok[][64], int n,
    double *R)
{
	int k = 0;

	m3_identity(R);
	while (k < n) {
		const char *t = tok[k];
		double v[6], M[9];
		int axis = -1, deg = 0, a;
		if (strlen(t) == 1 || (strlen(t) == 4 && strcmp(t + 1, "deg") == 0))
			axis = t[0] == 'x' ? 0 : t[0] == 'y' ? 1 : t[0] == 'z' ? 2 : -1;
		deg = strlen(t) == 4;
		if (axis >= 0) {
			if (k + 1 >= n || num(tok[k + 1], &v[0]) != 0)
				return err_key(B, s, en, "'%s' needs an angle", t);
			axis_rot(M, axis, deg ? v[0] * MBD_PI / 180 : v[0]);
			m3_mul(R, R, M);
			k += 2;
		} else if (strcmp(t, "quat") == 0) {
			double nn;
			for (a = 0; a < 4; a++)
				if (k + 1 + a >= n || num(tok[k + 1 + a], &v[a]) != 0)
					return err_key(B, s, en, "'quat' needs 4 "
					    "numbers");
			nn = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2] +
			    v[3] * v[3]);
			if (!(nn > 0))
				return err_key(B, s, en, "zero quaternion");
			mbd_quat_to_A(M, v);
			m3_mul(R, R, M);
			k += 5;
		} else if (strcmp(t, "zx") == 0) {
			double z[3], x[3], y[3], nz, nx;
			for (a = 0; a < 6; a++)
				if (k + 1 + a >= n || num(tok[k + 1 + a], &v[a]) != 0)
					return err_key(B, s, en, "'zx' needs 6 numbers "
					    "(z axis, x direction)");
			v3_copy(z, v);
			v3_copy(x, v + 3);
			nz = v3_norm(z);
			if (!(nz > 0))
				return err_key(B, s, en, "zero z axis");
			v3_scale(z, 1 / nz, z);
			v3_axpy(x, -v3_dot(x, z), z);
			nx = v3_norm(x);
			if (!(nx > 1e-9 * v3_norm(v + 3)) || !(nx > 0))
				return err_key(B, s, en, "the x direction is "
				    "parallel to the z axis");
			v3_scale(x, 1 / nx, x);
			v3_cross(y, z, x);
			for (a = 0; a < 3; a++) {
				M[3 * a] = x[a];
				M[3 * a + 1] = y[a];
				M[3 * a + 2] = z[a];
			}
			m3_mul(R, R, M);
			k += 7;
		} else {
			return err_key(B, s, en, "unknown orientation '%s' (x, y, "
			    "z, xdeg, ydeg, zdeg ANGLE; quat; zx)", t);
		}
	}
	return RQ_OK;
}

/* ---- functions ------------------------------------------------------------ */

static const mbd_curve *
find_curve(const mbd_system *s, const char *name)
{
	int k;

	for (k = 0; k < s->ncv; k++)
		if (strcmp(s->cv[k]->name, name) == 0)
			return s->cv[k];
	return NULL;
}

/* A function: NUMBER | poly C0 C1 ... | sine OFFSET AMPLITUDE HZ PHASE |
 * curve NAME.  In a deflection context (slope = 1) a plain number is the
 * slope of a linear law. */
static int
parse_fn(build *B, ini_sec *s, ini_entry *en, int slope, mbd_fn *f)
{
	char tok[MBD_FN_MAXC + 2][64];
	int n = tokens(en->val, tok, MBD_FN_MAXC + 1), k;
	double v;

	memset(f, 0, sizeof *f);
	if (n == 0)
		return err_key(B, s, en, "empty value");
	if (n == 1 && num(tok[0], &v) == 0) {
		if (slope) {
			f->kind = MBD_FN_POLY;
			f->n = 2;
			f->c[1] = v;
		} else {
			f->kind = MBD_FN_CONST;
			f->c[0] = v;
		}
		return RQ_OK;
	}
	if (strcmp(tok[0], "poly") == 0) {
		if (n < 2 || n > MBD_FN_MAXC + 1)
			return err_key(B, s, en, "'poly' takes 1 to %d "
			    "coefficients c0 c1 ...", MBD_FN_MAXC);
		f->kind = MBD_FN_POLY;
		f->n = n - 1;
		for (k = 1; k < n; k++)
			if (num(tok[k], &f->c[k - 1]) != 0)
				return err_key(B, s, en, "expected a number, got "
				    "'%s'", tok[k]);
		return RQ_OK;
	}
	if (strcmp(tok[0], "sine") == 0) {
		if (n != 5)
			return err_key(B, s, en, "'sine' takes OFFSET AMPLITUDE "
			    "FREQUENCY_HZ PHASE");
		f->kind = MBD_FN_SINE;
		for (k = 1; k < 5; k++)
			if (num(tok[k], &f->c[k - 1]) != 0)
				return err_key(B, s, en, "expected a number, got "
				    "'%s'", tok[k]);
		return RQ_OK;
	}
	if (strcmp(tok[0], "curve") == 0) {
		if (n != 2)
			return err_key(B, s, en, "'curve' takes the name of a "
			    "[curve NAME] section");
		f->kind = MBD_FN_CURVE;
		if (!(f->cv = find_curve(B->s, tok[1])))
			return err_key(B, s, en, "no [curve %s] section", tok[1]);
		return RQ_OK;
	}
	return err_key(B, s, en, "expected a number, 'poly C0 C1 ...', 'sine "
	    "OFFSET AMPLITUDE HZ PHASE' or 'curve NAME', got '%s'", en->val);
}

/* ---- sections -------------------------------------------------------------- */

static int
read_csv_curve(build *B, ini_sec *s, ini_entry *en, mbd_curve *c,
    const char *xcol, const char *ycol)
{
	char path[4096];
	FILE *fp;
	csvio_reader *r = NULL;
	long ix, iy;
	size_t cap = 0;
	int rc;
	rq_err e2;

	if (en->val[0] == '/' || !B->f.dir)
		snprintf(path, sizeof path, "%s", en->val);
	else
		snprintf(path, sizeof path, "%s/%s", B->f.dir, en->val);
	if (!(fp = fopen(path, "rb")))
		return rq_err_sys(B->e, "%s:%zu: [curve %s] file '%s'",
		    B->f.file, en->line, s->name, path);
	rc = csvio_reader_open(&r, fp, path, &e2);
	if (rc == RQ_OK && ((ix = csvio_require(r, xcol, &e2)) < 0 ||
	    (iy = csvio_require(r, ycol, &e2)) < 0))
		rc = RQ_EDATA;
	while (rc == RQ_OK) {
		int k = csvio_next(r, &e2);
		double x, y;
		if (k == 0)
			break;
		if (k < 0) {
			rc = k;
			break;
		}
		if ((rc = csvio_double(r, (size_t)ix, &x, 0, &e2)) != RQ_OK ||
		    (rc = csvio_double(r, (size_t)iy, &y, 0, &e2)) != RQ_OK)
			break;
		if (c->n == cap) {
			size_t nc = cap ? 2 * cap : 64;
			double *nx = realloc(c->x, nc * sizeof *nx);
			double *ny = nx ? realloc(c->y, nc * sizeof *ny) : NULL;
			if (nx)
				c->x = nx;
			if (!ny) {
				rc = rq_err_set(&e2, RQ_ENOMEM, "out of memory");
				break;
			}
			c->y = ny;
			cap = nc;
		}
		c->x[c->n] = x;
		c->y[c->n] = y;
		c->n++;
	}
	csvio_reader_free(r);
	fclose(fp);
	if (rc != RQ_OK) {
		*B->e = e2;
		return rq_err_prefix(B->e, "%s:%zu: [curve %s]: ", B->f.file,
		    en->line, s->name);
	}
	return RQ_OK;
}

static int
do_curve(build *B, ini_sec *s)
{
	mbd_system *sy = B->s;
	mbd_curve *c, **nv;
	ini_entry *ex, *ey, *ef, *ei, *exc, *eyc;
	int rc;

	if (!s->name)
		return err_sec(B, s, "a curve needs a name: [curve NAME]");
	if ((rc = check_known(B, s, "x, y, file, xcol, ycol, interp")) != RQ_OK)
		return rc;
	if (!(c = calloc(1, sizeof *c)) || !(c->name = dupn(s->name,
	    strlen(s->name)))) {
		free(c);
		return rq_err_set(B->e, RQ_ENOMEM, "out of memory");
	}
	if (!(nv = realloc(sy->cv, ((size_t)sy->ncv + 1) * sizeof *nv))) {
		mbd_curve_free(c);
		return rq_err_set(B->e, RQ_ENOMEM, "out of memory");
	}
	sy->cv = nv;
	sy->cv[sy->ncv++] = c;
	ex = get(s, "x");
	ey = get(s, "y");
	ef = get(s, "file");
	exc = get(s, "xcol");
	eyc = get(s, "ycol");
	if ((ei = get(s, "interp"))) {
		if (strcmp(ei->val, "linear") == 0)
			c->pchip = 0;
		else if (strcmp(ei->val, "pchip") == 0)
			c->pchip = 1;
		else
			return err_key(B, s, ei, "expected linear or pchip, got "
			    "'%s'", ei->val);
	}
	if (ef) {
		if (ex || ey)
			return err_key(B, s, ef, "give either file or x and y");
		if ((rc = read_csv_curve(B, s, ef, c, exc ? exc->val : "x",
		    eyc ? eyc->val : "y")) != RQ_OK)
			return rc;
	} else {
		char (*tok)[64];
		int nx, ny, k;
		if (!ex || !ey)
			return err_sec(B, s, "needs x and y (or file)");
		if (exc || eyc)
			return err_key(B, s, exc ? exc : eyc, "only with file");
		/* at most 4096 points inline */
		if (!(tok = malloc(4097 * sizeof *tok)))
			return rq_err_set(B->e, RQ_ENOMEM, "out of memory");
		nx = tokens(ex->val, tok, 4096);
		ny = tokens(ey->val, tok, 4096);
		if (nx > 4096 || ny > 4096 || nx != ny) {
			free(tok);
			return err_key(B, s, ey, "x has %d values and y %d (at "
			    "most 4096 inline; use file)", nx, ny);
		}
		c->x = malloc((size_t)(nx ? nx : 1) * sizeof *c->x);
		c->y = malloc((size_t)(nx ? nx : 1) * sizeof *c->y);
		if (!c->x || !c->y) {
			free(tok);
			return rq_err_set(B->e, RQ_ENOMEM, "out of memory");
		}
		c->n = (size_t)nx;
		for (k = 0; k < 2; k++) {
			ini_entry *en = k ? ey : ex;
			double *dst = k ? c->y : c->x;
			int m;
			tokens(en->val, tok, 4096);
			for (m = 0; m < nx; m++)
				if (num(tok[m], &dst[m]) != 0) {
					rc = err_key(B, s, en, "expected a number, got "
					    "'%s'", tok[m]);
					free(tok);
					return rc;
				}
		}
		free(tok);
	}
	if ((rc = mbd_curve_build(c, B->e)) != RQ_OK)
		return rq_err_prefix(B->e, "%s:%zu: ", B->f.file, s->line);
	return RQ_OK;
}

static int
find_marker(const mbd_system *s, const char *name)
{
	int k;

	for (k = 0; k < s->nmk; k++)
		if (strcmp(s->mk[k].name, name) == 0)
			return k;
	return -1;
}

/* Markers of a body (or ground) section: keys marker.NAME = x y z [orient]
 * in the body frame.  The CoM offset is applied later. */
static int
do_markers(build *B, ini_sec *s, int body, const char *bname)
{
	mbd_system *sy = B->s;
	size_t k;

	for (k = 0; k < s->n; k++) {
		ini_entry *en = &s->e[k];
		char tok[40][64], *name;
		mbd_marker *m, *nm;
		int n, a, rc;
		if (strncmp(en->key, "marker.", 7) != 0)
			continue;
		en->used = 1;
		if (!en->key[7] || strchr(en->key + 7, '.'))
			return err_key(B, s, en, "a marker name is marker.NAME "
			    "(no further dots)");
		n = tokens(en->val, tok, 39);
		if (n < 3 || n > 39)
			return err_key(B, s, en, "expected x y z [orientation], "
			    "got '%s'", en->val);
		if (!(nm = realloc(sy->mk, ((size_t)sy->nmk + 1) * sizeof *nm)))
			return rq_err_set(B->e, RQ_ENOMEM, "out of memory");
		sy->mk = nm;
		m = &sy->mk[sy->nmk];
		memset(m, 0, sizeof *m);
		name = malloc(strlen(bname) + strlen(en->key + 7) + 2);
		if (!name)
			return rq_err_set(B->e, RQ_ENOMEM, "out of memory");
		sprintf(name, "%s.%s", bname, en->key + 7);
		m->name = name;
		m->body = body;
		sy->nmk++;
		for (a = 0; a < 3; a++)
			if (num(tok[a], &m->s[a]) != 0)
				return err_key(B, s, en, "expected a number, got "
				    "'%s'", tok[a]);
		if ((rc = parse_orient(B, s, en, tok + 3, n - 3, m->C)) != RQ_OK)
			return rc;
		for (a = 0; a + 1 < sy->nmk; a++)
			if (strcmp(sy->mk[a].name, name) == 0)
				return err_key(B, s, en, "marker %s is defined "
				    "twice", name);
	}
	return RQ_OK;
}

/* Places body b (and, first, the body its relative_to marker is on). */
static int
place_body(build *B, int b, int depth)
{
	mbd_system *sy = B->s;
	ini_sec *s = B->bsec[b];
	ini_entry *en;
	double pos[3] = { 0, 0, 0 }, R[9], F0[3], FA[9], inertia[6];
	int rc, got, mk;

	if (B->placed[b])
		return RQ_OK;
	if (depth > sy->nb)
		return err_sec(B, s, "relative_to makes a cycle of bodies");
	m3_identity(FA);
	memset(F0, 0, sizeof F0);
	if ((en = get(s, "relative_to"))) {
		const mbd_marker *m;
		double MA[9], so[3];
		if ((mk = find_marker(sy, en->val)) < 0)
			return err_key(B, s, en, "no marker '%s'", en->val);
		m = &sy->mk[mk];
		if (m->body == b)
			return err_key(B, s, en, "a body cannot be placed "
			    "relative to its own marker");
		if (m->body >= 0 && (rc = place_body(B, m->body, depth + 1)) !=
		    RQ_OK)
			return rc;
		/* marker frame in ground: origin, axes (marker s and C are
		 * still in body-frame coordinates here) */
		if (m->body >= 0) {
			const double *fr = B->frame[m->body];
			m3_mul_v(so, fr + 3, m->s);
			v3_add(F0, fr, so);
			m3_mul(MA, fr + 3, m->C);
		} else {
			v3_copy(F0, m->s);
			memcpy(MA, m->C, sizeof MA);
		}
		memcpy(FA, MA, sizeof FA);
	}
	if ((rc = get_vec(B, s, "position", pos, 3, 0)) != RQ_OK)
		return rc;
	m3_identity(R);
	if ((en = get(s, "orientation"))) {
		char tok[40][64];
		int n = tokens(en->val, tok, 39);
		if (n > 39)
			return err_key(B, s, en, "too many tokens");
		if ((rc = parse_orient(B, s, en, tok, n, R)) != RQ_OK)
			return rc;
	}
	{
		double *fr = B->frame[b], t[3];
		m3_mul_v(t, FA, pos);
		v3_add(fr, F0, t);
		m3_mul(fr + 3, FA, R);
	}
	/* mass properties and the CoM */
	if ((rc = get_pos(B, s, "mass", &sy->body[b].m, 1)) != RQ_OK)
		return rc;
	if (!(en = get(s, "inertia")))
		return err_sec(B, s, "missing key 'inertia' (Ixx Iyy Izz [Ixy "
		    "Ixz Iyz] about the centre of mass, body axes)");
	if ((rc = get_nums(B, s, en, inertia, 6, &got)) != RQ_OK)
		return rc;
	if (got != 3 && got != 6)
		return err_key(B, s, en, "expected Ixx Iyy Izz [Ixy Ixz Iyz]");
	if (got == 3)
		inertia[3] = inertia[4] = inertia[5] = 0;
	{
		double *J = sy->body[b].J, d1, d2, d3, ev[3];
		J[0] = inertia[0]; J[4] = inertia[1]; J[8] = inertia[2];
		J[1] = J[3] = inertia[3];
		J[2] = J[6] = inertia[4];
		J[5] = J[7] = inertia[5];
		/* positive definite: leading minors */
		d1 = J[0];
		d2 = J[0] * J[4] - J[1] * J[3];
		d3 = J[0] * (J[4] * J[8] - J[5] * J[7]) -
		    J[1] * (J[3] * J[8] - J[5] * J[6]) +
		    J[2] * (J[3] * J[7] - J[4] * J[6]);
		if (!(d1 > 0 && d2 > 0 && d3 > 0))
			return err_key(B, s, en, "the inertia tensor must be "
			    "positive definite");
		if (mbd_inertia_check(J, ev) != 0)
			return err_key(B, s, en, "no mass distribution has "
			    "this inertia: its principal moments %.6g %.6g %.6g "
			    "break the triangle inequality (the largest must be "
			    "at most the sum of the other two)", ev[0], ev[1],
			    ev[2]);
	}
	if ((rc = get_vec(B, s, "cm", B->cm[b], 3, 0)) != RQ_OK)
		return rc;
	if ((rc = get_vec(B, s, "velocity", sy->body[b].v0, 3, 0)) != RQ_OK ||
	    (rc = get_vec(B, s, "angular_velocity", sy->body[b].w0, 3, 0)) !=
	    RQ_OK)
		return rc;
	{
		double *fr = B->frame[b], t[3];
		m3_mul_v(t, fr + 3, B->cm[b]);
		v3_add(sy->body[b].r0, fr, t);
		mbd_A_to_quat(sy->body[b].p0, fr + 3);
	}
	B->placed[b] = 1;
	return RQ_OK;
}

static int
parse_marker_ref(build *B, ini_sec *s, const char *key, int required,
    int *out)
{
	ini_entry *en = get(s, key);

	*out = -1;
	if (!en)
		return required ? err_sec(B, s, "missing key '%s' (a marker "
		    "body.name)", key) : RQ_OK;
	if ((*out = find_marker(B->s, en->val)) < 0)
		return err_key(B, s, en, "no marker '%s'", en->val);
	return RQ_OK;
}

static const char *const joint_types[] = { "spherical", "revolute",
	"prismatic", "cylindrical", "universal", "fixed", "distance",
	"inplane", "ground", NULL };

static int
lookup(const char *const *tab, const char *v)
{
	int k;

	for (k = 0; tab[k]; k++)
		if (strcmp(tab[k], v) == 0)
			return k;
	return -1;
}

/* A ground marker named ground.JOINT at marker j's initial frame. */
static int
ground_marker(build *B, mbd_joint *jt)
{
	mbd_system *sy = B->s;
	const mbd_marker *mj = &sy->mk[jt->mj];
	mbd_marker *nm, *m;
	double A[9], t[3];
	int b = mj->body;

	if (!(nm = realloc(sy->mk, ((size_t)sy->nmk + 1) * sizeof *nm)))
		return rq_err_set(B->e, RQ_ENOMEM, "out of memory");
	sy->mk = nm;
	mj = &sy->mk[jt->mj];
	m = &sy->mk[sy->nmk];
	memset(m, 0, sizeof *m);
	if (!(m->name = malloc(strlen(jt->name) + 8)))
		return rq_err_set(B->e, RQ_ENOMEM, "out of memory");
	sprintf(m->name, "ground.%s", jt->name);
	m->body = MBD_GROUND;
	if (find_marker(sy, m->name) >= 0) {
		free(m->name);
		return rq_err_set(B->e, RQ_EDATA, "%s: [joint %s]: a ground joint "
		    "makes the marker %s, which already exists", B->f.file,
		    jt->name, m->name);
	}
	if (b < 0) {
		v3_copy(m->s, mj->s);
		memcpy(m->C, mj->C, sizeof m->C);
	} else {
		mbd_quat_to_A(A, sy->body[b].p0);
		m3_mul_v(t, A, mj->s);
		v3_add(m->s, sy->body[b].r0, t);
		m3_mul(m->C, A, mj->C);
	}
	jt->mi = sy->nmk++;
	return RQ_OK;
}

static int
do_joint(build *B, ini_sec *s, mbd_joint *jt)
{
	ini_entry *en;
	int rc;

	if ((rc = check_known(B, s, "type, i, j, report, length")) != RQ_OK)
		return rc;
	if (!(en = get(s, "type")))
		return err_sec(B, s, "missing key 'type'");
	if ((jt->type = lookup(joint_types, en->val)) < 0)
		return err_key(B, s, en, "unknown joint type '%s' (spherical, "
		    "revolute, prismatic, cylindrical, universal, fixed, "
		    "distance, inplane, ground)", en->val);
	if (jt->type == JT_GROUND) {
		/* welds marker j's body to the ground where it starts: a fixed
		 * joint to a ground marker made at marker j's initial frame */
		if (get(s, "i"))
			return err_key(B, s, get(s, "i"), "a ground joint takes "
			    "only j");
		if ((rc = parse_marker_ref(B, s, "j", 1, &jt->mj)) != RQ_OK)
			return rc;
		if ((rc = ground_marker(B, jt)) != RQ_OK)
			return rc;
	} else if ((rc = parse_marker_ref(B, s, "i", 1, &jt->mi)) != RQ_OK ||
	    (rc = parse_marker_ref(B, s, "j", 1, &jt->mj)) != RQ_OK)
		return rc;
	if ((rc = parse_marker_ref(B, s, "report", 0, &jt->report)) != RQ_OK)
		return rc;
	if (jt->report < 0)
		jt->report = jt->mi;
	if (B->s->mk[jt->mi].body == B->s->mk[jt->mj].body)
		return err_sec(B, s, "markers i and j are on the same body");
	jt->len = -1;
	if ((en = get(s, "length"))) {
		if (jt->type != JT_DISTANCE)
			return err_key(B, s, en, "only for a distance joint");
		if ((rc = get_pos(B, s, "length", &jt->len, 1)) != RQ_OK)
			return rc;
	}
	return RQ_OK;
}

static int
do_motion(build *B, ini_sec *s)
{
	mbd_system *sy = B->s;
	ini_entry *en;
	mbd_joint *jt = NULL;
	int k, rc, dof;

	if ((rc = check_known(B, s, "joint, dof, value")) != RQ_OK)
		return rc;
	if (!(en = get(s, "joint")))
		return err_sec(B, s, "missing key 'joint'");
	for (k = 0; k < sy->nj; k++)
		if (strcmp(sy->jt[k].name, en->val) == 0)
			jt = &sy->jt[k];
	if (!jt)
		return err_key(B, s, en, "no [joint %s]", en->val);
	if (jt->drive_dof != DOF_NONE)
		return err_key(B, s, en, "joint '%s' already has a motion",
		    en->val);
	if ((en = get(s, "dof"))) {
		if (strcmp(en->val, "angle") == 0)
			dof = DOF_ANGLE;
		else if (strcmp(en->val, "disp") == 0)
			dof = DOF_DISP;
		else
			return err_key(B, s, en, "expected angle or disp, got "
			    "'%s'", en->val);
	} else {
		dof = jt->type == JT_REVOLUTE ? DOF_ANGLE : jt->type ==
		    JT_PRISMATIC ? DOF_DISP : DOF_NONE;
		if (dof == DOF_NONE)
			return err_sec(B, s, "say which coordinate: dof = angle "
			    "or disp");
	}
	if ((dof == DOF_ANGLE && jt->type != JT_REVOLUTE &&
	    jt->type != JT_CYLINDRICAL) || (dof == DOF_DISP &&
	    jt->type != JT_PRISMATIC && jt->type != JT_CYLINDRICAL))
		return err_sec(B, s, "a %s joint has no %s coordinate to drive",
		    joint_types[jt->type], dof == DOF_ANGLE ? "angle" : "disp");
	if (!(en = get(s, "value")))
		return err_sec(B, s, "missing key 'value' (the coordinate as a "
		    "function of time)");
	if ((rc = parse_fn(B, s, en, 0, &jt->drive)) != RQ_OK)
		return rc;
	jt->drive_dof = dof;
	return RQ_OK;
}

static int
do_force(build *B, ini_sec *s, mbd_force *f)
{
	static const char *const types[] = { "spring", "bushing", "force",
		"torque", NULL };
	static const char *const axes[] = { "x", "y", "z", "rx", "ry", "rz" };
	ini_entry *en;
	int rc, k;

	if (!(en = get(s, "type")))
		return err_sec(B, s, "missing key 'type'");
	if ((f->type = lookup(types, en->val)) < 0)
		return err_key(B, s, en, "unknown force type '%s' (spring, "
		    "bushing, force, torque)", en->val);
	if ((rc = check_known(B, s, f->type == FT_SPRING ? "type, i, j, "
	    "stiffness, force_deflection, damping, force_velocity, actuator, "
	    "length, map.length, map.velocity, map.tension, map.round" :
	    f->type == FT_BUSHING ? "type, i, j, report, stiffness, "
	    "damping, k.x, k.y, k.z, k.rx, k.ry, k.rz, c.x, c.y, c.z, c.rx, "
	    "c.ry, c.rz" : "type, i, reaction, frame, value, x, y, z")) != RQ_OK)
		return rc;
	f->len0 = -1;
	if (f->type == FT_SPRING || f->type == FT_BUSHING) {
		if ((rc = parse_marker_ref(B, s, "i", 1, &f->mi)) != RQ_OK ||
		    (rc = parse_marker_ref(B, s, "j", 1, &f->mj)) != RQ_OK)
			return rc;
	} else {
		if ((rc = parse_marker_ref(B, s, "i", 1, &f->mi)) != RQ_OK ||
		    (rc = parse_marker_ref(B, s, "reaction", 0, &f->mj)) !=
		    RQ_OK)
			return rc;
	}
	if (f->mj >= 0 && B->s->mk[f->mi].body == B->s->mk[f->mj].body)
		return err_sec(B, s, "both markers are on the same body");
	if (f->type == FT_SPRING) {
		ini_entry *ek = get(s, "stiffness"), *efd = get(s,
		    "force_deflection"), *ec = get(s, "damping"), *efv = get(s,
		    "force_velocity");
		if (ek && efd)
			return err_key(B, s, efd, "give stiffness or "
			    "force_deflection, not both");
		if (ec && efv)
			return err_key(B, s, efv, "give damping or "
			    "force_velocity, not both");
		if ((ek || efd) && (rc = parse_fn(B, s, ek ? ek : efd, 1,
		    &f->k[0])) != RQ_OK)
			return rc;
		if ((ec || efv) && (rc = parse_fn(B, s, ec ? ec : efv, 1,
		    &f->c[0])) != RQ_OK)
			return rc;
		if ((en = get(s, "actuator")) && (rc = parse_fn(B, s, en, 0,
		    &f->act)) != RQ_OK)
			return rc;
		if ((en = get(s, "length")) && (rc = get_pos(B, s, "length",
		    &f->len0, 1)) != RQ_OK)
			return rc;
		return parse_map(B, s, f);
	}
	if (f->type == FT_BUSHING) {
		double v[6];
		if ((rc = parse_marker_ref(B, s, "report", 0, &f->report)) !=
		    RQ_OK)
			return rc;
		if (f->report < 0)
			f->report = f->mj;
		for (k = 0; k < 2; k++) {
			mbd_fn *fn = k ? f->c : f->k;
			int a;
			if ((rc = get_vec(B, s, k ? "damping" : "stiffness", v, 6,
			    0)) != RQ_OK)
				return rc;
			if (get(s, k ? "damping" : "stiffness"))
				for (a = 0; a < 6; a++) {
					fn[a].kind = MBD_FN_POLY;
					fn[a].n = 2;
					fn[a].c[0] = 0;
					fn[a].c[1] = v[a];
				}
			for (a = 0; a < 6; a++) {
				char key[16];
				snprintf(key, sizeof key, "%c.%s", k ? 'c' : 'k',
				    axes[a]);
				if ((en = get(s, key)) && (rc = parse_fn(B, s, en, 1,
				    &fn[a])) != RQ_OK)
					return rc;
			}
		}
		return RQ_OK;
	}
	/* force, torque */
	if ((en = get(s, "frame"))) {
		if (strcmp(en->val, "ground") == 0)
			f->follower = 0;
		else if (strcmp(en->val, "i") == 0)
			f->follower = 1;
		else
			return err_key(B, s, en, "expected ground or i, got '%s'",
			    en->val);
	}
	if ((en = get(s, "value"))) {
		double v[3];
		if ((rc = get_nums(B, s, en, v, 3, NULL)) != RQ_OK)
			return rc;
		for (k = 0; k < 3; k++) {
			f->comp[k].kind = MBD_FN_CONST;
			f->comp[k].c[0] = v[k];
		}
	}
	for (k = 0; k < 3; k++) {
		char key[2] = { (char)('x' + k), 0 };
		ini_entry *ec = get(s, key);
		if (!ec)
			continue;
		if (get(s, "value"))
			return err_key(B, s, ec, "give value or components, not "
			    "both");
		if ((rc = parse_fn(B, s, ec, 0, &f->comp[k])) != RQ_OK)
			return rc;
	}
	return RQ_OK;
}

static int
do_solver(build *B, ini_sec *s)
{
	mbd_opts *o = &B->s->opts;
	ini_entry *en;
	double v;
	int rc;

	if ((rc = check_known(B, s, "t_end, dt_out, rtol, atol, "
	    "velocity_atol_scale, h_max, linear_solver, jacobian, max_order")) !=
	    RQ_OK)
		return rc;
	if ((rc = get_pos(B, s, "t_end", &o->t_end, 0)) != RQ_OK ||
	    (rc = get_pos(B, s, "dt_out", &o->dt_out, 0)) != RQ_OK ||
	    (rc = get_pos(B, s, "rtol", &o->rtol, 0)) != RQ_OK ||
	    (rc = get_pos(B, s, "atol", &o->atol, 0)) != RQ_OK ||
	    (rc = get_pos(B, s, "velocity_atol_scale", &o->vatol_scale, 0)) !=
	    RQ_OK ||
	    (rc = get_pos(B, s, "h_max", &o->h_max, 0)) != RQ_OK)
		return rc;
	if ((en = get(s, "linear_solver"))) {
		if (strcmp(en->val, "klu") == 0)
			o->linsol = MBD_LS_KLU;
		else if (strcmp(en->val, "dense") == 0)
			o->linsol = MBD_LS_DENSE;
		else
			return err_key(B, s, en, "expected klu or dense, got "
			    "'%s'", en->val);
	}
	if ((en = get(s, "jacobian"))) {
		if (strcmp(en->val, "analytic") == 0)
			o->jacobian = MBD_JAC_ANALYTIC;
		else if (strcmp(en->val, "fd") == 0)
			o->jacobian = MBD_JAC_FD;
		else
			return err_key(B, s, en, "expected analytic or fd, got "
			    "'%s'", en->val);
	}
	if ((en = get(s, "max_order"))) {
		if (get_nums(B, s, en, &v, 1, NULL) != RQ_OK || v != floor(v) ||
		    v < 1 || v > 5)
			return err_key(B, s, en, "expected an order 1 to 5, got "
			    "'%s'", en->val);
		o->max_order = (int)v;
	}
	return RQ_OK;
}

/* ---- joints to primitives ------------------------------------------------- */

static void
col(const double *C, int k, double *v)
{
	v[0] = C[k];
	v[1] = C[3 + k];
	v[2] = C[6 + k];
}

static int
add_prim(mbd_system *s, const mbd_joint *jt, int kind, int ka, int kb,
    const mbd_fn *drive)
{
	const mbd_marker *mi = &s->mk[jt->mi], *mj = &s->mk[jt->mj];
	mbd_prim *p, *np;

	if (!(np = realloc(s->pr, ((size_t)s->npr + 1) * sizeof *np)))
		return RQ_ENOMEM;
	s->pr = np;
	p = &s->pr[s->npr++];
	memset(p, 0, sizeof *p);
	p->kind = kind;
	p->nrow = kind == PR_SPH ? 3 : 1;
	p->bi = mi->body;
	p->bj = mj->body;
	v3_copy(p->si, mi->s);
	v3_copy(p->sj, mj->s);
	if (ka >= 0)
		col(mi->C, ka, p->ai);
	if (kb >= 0)
		col(mj->C, kb, p->aj);
	p->len = jt->len;
	p->drive = drive;
	p->row = s->nrow;
	s->nrow += p->nrow;
	return RQ_OK;
}

static int
expand_joint(mbd_system *s, mbd_joint *jt)
{
	enum { X, Y, Z };
	int rc = RQ_OK;

	jt->prim0 = s->npr;
	jt->row0 = s->nrow;
	switch (jt->type) {
	case JT_SPHERICAL:
		rc = add_prim(s, jt, PR_SPH, -1, -1, NULL);
		break;
	case JT_REVOLUTE:
		/* x_i, y_i perpendicular to z_j: j's part of the rows is its
		 * axis alone, so a wheel j spinning about it leaves the rows
		 * as they are (the iteration matrix stays valid as the wheel
		 * turns, mbd_sim.c; with the pair on j the rows turned with
		 * it and Newton stalled every ~45 degrees of a wheel) */
		if ((rc = add_prim(s, jt, PR_SPH, -1, -1, NULL)) == RQ_OK &&
		    (rc = add_prim(s, jt, PR_DOT1, X, Z, NULL)) == RQ_OK)
			rc = add_prim(s, jt, PR_DOT1, Y, Z, NULL);
		break;
	case JT_UNIVERSAL:
		if ((rc = add_prim(s, jt, PR_SPH, -1, -1, NULL)) == RQ_OK)
			rc = add_prim(s, jt, PR_DOT1, Z, Z, NULL);
		break;
	case JT_FIXED:
	case JT_GROUND:
		if ((rc = add_prim(s, jt, PR_SPH, -1, -1, NULL)) == RQ_OK &&
		    (rc = add_prim(s, jt, PR_DOT1, Z, X, NULL)) == RQ_OK &&
		    (rc = add_prim(s, jt, PR_DOT1, Z, Y, NULL)) == RQ_OK)
			rc = add_prim(s, jt, PR_DOT1, X, Y, NULL);
		break;
	case JT_CYLINDRICAL:
	case JT_PRISMATIC:
		/* the pair on i, as the revolute's */
		if ((rc = add_prim(s, jt, PR_DOT1, X, Z, NULL)) == RQ_OK &&
		    (rc = add_prim(s, jt, PR_DOT1, Y, Z, NULL)) == RQ_OK &&
		    (rc = add_prim(s, jt, PR_DOT2, X, -1, NULL)) == RQ_OK)
			rc = add_prim(s, jt, PR_DOT2, Y, -1, NULL);
		if (rc == RQ_OK && jt->type == JT_PRISMATIC)
			rc = add_prim(s, jt, PR_DOT1, X, Y, NULL);
		break;
	case JT_DISTANCE:
		rc = add_prim(s, jt, PR_DIST, -1, -1, NULL);
		break;
	default: /* inplane */
		rc = add_prim(s, jt, PR_DOT2, Z, -1, NULL);
	}
	if (rc == RQ_OK && jt->drive_dof == DOF_ANGLE) {
		/* a_i'(f) = cos f y_i' - sin f x_i', perpendicular to x_j at
		 * angle f */
		if ((rc = add_prim(s, jt, PR_DOT1, Y, X, &jt->drive)) == RQ_OK) {
			mbd_prim *p = &s->pr[s->npr - 1];
			double x[3];
			col(s->mk[jt->mi].C, X, x);
			v3_scale(p->bq, -1, x);
		}
	} else if (rc == RQ_OK && jt->drive_dof == DOF_DISP) {
		rc = add_prim(s, jt, PR_DOT2, Z, -1, &jt->drive);
	}
	jt->nprim = s->npr - jt->prim0;
	jt->nrow = s->nrow - jt->row0;
	return rc;
}

/* Marker origin in ground at the initial pose. */
static void
marker_ground(const mbd_system *s, int m, double *P)
{
	const mbd_marker *mk = &s->mk[m];
	double A[9], t[3];

	if (mk->body < 0) {
		v3_copy(P, mk->s);
		return;
	}
	mbd_quat_to_A(A, s->body[mk->body].p0);
	m3_mul_v(t, A, mk->s);
	v3_add(P, s->body[mk->body].r0, t);
}

/* ---- top level ------------------------------------------------------------ */

static int
unique_name(build *B, ini_sec *s, const char *name)
{
	mbd_system *sy = B->s;
	int k;

	if (strcmp(name, "ground") == 0 || strcmp(name, "ke") == 0 ||
	    strcmp(name, "pe") == 0 || strcmp(name, "energy") == 0 ||
	    strchr(name, '.'))
		return err_sec(B, s, "the name '%s' is reserved or has a dot",
		    name);
	for (k = 0; k < sy->nb; k++)
		if (sy->body[k].name && strcmp(sy->body[k].name, name) == 0)
			return err_sec(B, s, "the name '%s' is already used", name);
	for (k = 0; k < sy->nj; k++)
		if (sy->jt[k].name && strcmp(sy->jt[k].name, name) == 0)
			return err_sec(B, s, "the name '%s' is already used", name);
	for (k = 0; k < sy->nf; k++)
		if (sy->fe[k].name && strcmp(sy->fe[k].name, name) == 0)
			return err_sec(B, s, "the name '%s' is already used", name);
	return RQ_OK;
}

static int
build_system(build *B)
{
	mbd_system *s = B->s;
	size_t i;
	int rc, b, k, nb = 0, nj = 0, nf = 0;
	ini_sec *ground = NULL, *output = NULL;

	/* count and check section types */
	for (i = 0; i < B->f.n; i++) {
		ini_sec *sc = &B->f.s[i];
		const char *t = sc->type;
		int named = strcmp(t, "body") == 0 || strcmp(t, "joint") == 0 ||
		    strcmp(t, "force") == 0 || strcmp(t, "motion") == 0 ||
		    strcmp(t, "curve") == 0;
		int single = strcmp(t, "model") == 0 || strcmp(t, "solver") == 0 ||
		    strcmp(t, "ground") == 0 || strcmp(t, "output") == 0;
		if (!named && !single)
			return err_sec(B, sc, "unknown section type '%s' (model, "
			    "solver, ground, body, joint, motion, force, curve, "
			    "output)", t);
		if (named && !sc->name)
			return err_sec(B, sc, "needs a name: [%s NAME]", t);
		if (single && sc->name)
			return err_sec(B, sc, "takes no name: [%s]", t);
		nb += strcmp(t, "body") == 0;
		nj += strcmp(t, "joint") == 0;
		nf += strcmp(t, "force") == 0;
		if (strcmp(t, "ground") == 0)
			ground = sc;
		if (strcmp(t, "output") == 0)
			output = sc;
	}
	if (nb == 0)
		return rq_err_set(B->e, RQ_EDATA, "%s: the model has no [body NAME] "
		    "section", B->f.file);
	s->body = calloc((size_t)nb + 1, sizeof *s->body);
	s->jt = calloc((size_t)nj + 1, sizeof *s->jt);
	s->fe = calloc((size_t)nf + 1, sizeof *s->fe);
	B->bsec = calloc((size_t)nb + 1, sizeof *B->bsec);
	B->placed = calloc((size_t)nb + 1, sizeof *B->placed);
	B->frame = calloc((size_t)nb + 1, sizeof *B->frame);
	B->cm = calloc((size_t)nb + 1, sizeof *B->cm);
	if (!s->body || !s->jt || !s->fe || !B->bsec || !B->placed ||
	    !B->frame || !B->cm)
		return rq_err_set(B->e, RQ_ENOMEM, "out of memory");
	/* model, solver, curves */
	for (i = 0; i < B->f.n; i++) {
		ini_sec *sc = &B->f.s[i];
		if (strcmp(sc->type, "model") == 0) {
			ini_entry *en;
			if ((rc = check_known(B, sc, "title, gravity")) != RQ_OK)
				return rc;
			if ((en = get(sc, "title")) && !(s->title = dupn(en->val,
			    strlen(en->val))))
				return rq_err_set(B->e, RQ_ENOMEM, "out of memory");
			if ((rc = get_vec(B, sc, "gravity", s->g, 3, 0)) != RQ_OK)
				return rc;
		} else if (strcmp(sc->type, "solver") == 0) {
			if ((rc = do_solver(B, sc)) != RQ_OK)
				return rc;
		} else if (strcmp(sc->type, "curve") == 0) {
			if (find_curve(s, sc->name))
				return err_sec(B, sc, "a second [curve %s]",
				    sc->name);
			if ((rc = do_curve(B, sc)) != RQ_OK)
				return rc;
		}
	}
	/* bodies: names and markers first, then placement */
	for (i = 0; i < B->f.n; i++) {
		ini_sec *sc = &B->f.s[i];
		if (strcmp(sc->type, "body") != 0)
			continue;
		if ((rc = unique_name(B, sc, sc->name)) != RQ_OK ||
		    (rc = check_known(B, sc, "mass, inertia, cm, position, "
		    "orientation, relative_to, velocity, angular_velocity, "
		    "marker.*")) != RQ_OK)
			return rc;
		b = s->nb++;
		B->bsec[b] = sc;
		if (!(s->body[b].name = dupn(sc->name, strlen(sc->name))))
			return rq_err_set(B->e, RQ_ENOMEM, "out of memory");
		if ((rc = do_markers(B, sc, b, sc->name)) != RQ_OK)
			return rc;
	}
	if (ground) {
		if ((rc = check_known(B, ground, "marker.*")) != RQ_OK ||
		    (rc = do_markers(B, ground, MBD_GROUND, "ground")) != RQ_OK)
			return rc;
	}
	for (b = 0; b < s->nb; b++)
		if ((rc = place_body(B, b, 0)) != RQ_OK)
			return rc;
	/* marker offsets from the CoM (body axes) */
	for (k = 0; k < s->nmk; k++)
		if (s->mk[k].body >= 0)
			v3_sub(s->mk[k].s, s->mk[k].s, B->cm[s->mk[k].body]);
	/* joints, then motions, then their constraints */
	for (i = 0; i < B->f.n; i++) {
		ini_sec *sc = &B->f.s[i];
		mbd_joint *jt;
		if (strcmp(sc->type, "joint") != 0)
			continue;
		if ((rc = unique_name(B, sc, sc->name)) != RQ_OK)
			return rc;
		jt = &s->jt[s->nj++];
		if (!(jt->name = dupn(sc->name, strlen(sc->name))))
			return rq_err_set(B->e, RQ_ENOMEM, "out of memory");
		if ((rc = do_joint(B, sc, jt)) != RQ_OK)
			return rc;
		if (jt->type == JT_DISTANCE && jt->len < 0) {
			double Pi[3], Pj[3], d[3];
			marker_ground(s, jt->mi, Pi);
			marker_ground(s, jt->mj, Pj);
			v3_sub(d, Pj, Pi);
			jt->len = v3_norm(d);
			if (!(jt->len > 0))
				return err_sec(B, sc, "the markers coincide: give "
				    "length");
		}
	}
	for (i = 0; i < B->f.n; i++)
		if (strcmp(B->f.s[i].type, "motion") == 0 &&
		    (rc = do_motion(B, &B->f.s[i])) != RQ_OK)
			return rc;
	for (k = 0; k < s->nj; k++)
		if (expand_joint(s, &s->jt[k]) != RQ_OK)
			return rq_err_set(B->e, RQ_ENOMEM, "out of memory");
	/* force elements */
	for (i = 0; i < B->f.n; i++) {
		ini_sec *sc = &B->f.s[i];
		mbd_force *f;
		if (strcmp(sc->type, "force") != 0)
			continue;
		if ((rc = unique_name(B, sc, sc->name)) != RQ_OK)
			return rc;
		f = &s->fe[s->nf++];
		f->mj = f->report = -1;
		if (!(f->name = dupn(sc->name, strlen(sc->name))))
			return rq_err_set(B->e, RQ_ENOMEM, "out of memory");
		if ((rc = do_force(B, sc, f)) != RQ_OK)
			return rc;
		if (f->type == FT_SPRING && f->len0 < 0) {
			double Pi[3], Pj[3], d[3];
			marker_ground(s, f->mi, Pi);
			marker_ground(s, f->mj, Pj);
			v3_sub(d, Pj, Pi);
			f->len0 = v3_norm(d);
		}
	}
	if (!(s->kept = malloc(((size_t)s->nrow + 1) * sizeof *s->kept)))
		return rq_err_set(B->e, RQ_ENOMEM, "out of memory");
	for (k = 0; k < s->nrow; k++)
		s->kept[k] = k;
	s->nkept = s->nrow;
	if ((rc = mbd_channels_build(s, B->e)) != RQ_OK)
		return rc;
	if (output) {
		for (i = 0; i < output->n; i++) {
			ini_entry *en = &output->e[i];
			en->used = 1;
			if ((rc = mbd_channel_add_alias(s, en->key, en->val,
			    B->e)) != RQ_OK)
				return rq_err_prefix(B->e, "%s:%zu: [output] key "
				    "'%s': ", B->f.file, en->line, en->key);
		}
	}
	return RQ_OK;
}

int
mbd_model_parse(mbd_system **out, const char *text, size_t len,
    const char *name, const char *dir, rq_err *e)
{
	build B;
	mbd_system *s;
	int rc;

	*out = NULL;
	memset(&B, 0, sizeof B);
	B.f.file = name;
	B.f.dir = dir;
	B.e = e;
	if (!(s = calloc(1, sizeof *s)))
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	B.s = s;
	s->opts.t_end = 1;
	s->opts.dt_out = 1e-3;
	s->opts.rtol = 1e-6;
	s->opts.atol = 1e-8;
	s->opts.vatol_scale = 1;
	s->opts.turn_jacobian = 1;
	s->opts.linsol = MBD_LS_KLU;
	s->opts.jacobian = MBD_JAC_ANALYTIC;
	s->opts.max_order = 5;
	rc = ini_parse(&B.f, text, len, e);
	if (rc == RQ_OK)
		rc = build_system(&B);
	ini_free(&B.f);
	free(B.bsec);
	free(B.placed);
	free(B.frame);
	free(B.cm);
	if (rc != RQ_OK) {
		mbd_system_free(s);
		return rc;
	}
	*out = s;
	return RQ_OK;
}

int
mbd_model_read(mbd_system **out, const char *path, rq_err *e)
{
	FILE *fp;
	char *buf = NULL, *dir, *slash;
	size_t n = 0, cap = 0, k;
	int rc;

	*out = NULL;
	if (!(fp = fopen(path, "rb")))
		return rq_err_sys(e, "%s", path);
	for (;;) {
		if (n == cap) {
			char *nb;
			cap = cap ? 2 * cap : 65536;
			if (cap > (64u << 20) || !(nb = realloc(buf, cap))) {
				free(buf);
				fclose(fp);
				return rq_err_set(e, cap > (64u << 20) ? RQ_EDATA :
				    RQ_ENOMEM, "%s: model file too large", path);
			}
			buf = nb;
		}
		k = fread(buf + n, 1, cap - n, fp);
		n += k;
		if (k == 0)
			break;
	}
	if (ferror(fp)) {
		free(buf);
		fclose(fp);
		return rq_err_sys(e, "%s: read error", path);
	}
	fclose(fp);
	if (!(dir = dupn(path, strlen(path)))) {
		free(buf);
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	}
	slash = strrchr(dir, '/');
	if (slash)
		*slash = '\0';
	rc = mbd_model_parse(out, buf, n, path, slash ? dir : ".", e);
	free(buf);
	free(dir);
	return rc;
}

void
mbd_system_free(mbd_system *s)
{
	int k;

	if (!s)
		return;
	free(s->title);
	for (k = 0; k < s->nb; k++)
		free(s->body[k].name);
	free(s->body);
	for (k = 0; k < s->nmk; k++)
		free(s->mk[k].name);
	free(s->mk);
	for (k = 0; k < s->nj; k++)
		free(s->jt[k].name);
	free(s->jt);
	free(s->pr);
	for (k = 0; k < s->nf; k++) {
		free(s->fe[k].name);
		mbd_map_free(s->fe[k].map);
	}
	free(s->fe);
	for (k = 0; k < s->ncv; k++)
		mbd_curve_free(s->cv[k]);
	free(s->cv);
	for (size_t c = 0; c < s->nch; c++)
		free(s->ch[c].name);
	free(s->ch);
	free(s->chash);
	mbd_dae_free(s->spare);
	free(s->kept);
	mbd_user_free_all(s);
	free(s);
}

mbd_opts
mbd_system_opts(const mbd_system *s)
{
	return s->opts;
}

mbd_info
mbd_system_info(const mbd_system *s)
{
	mbd_info in;
	int k, nd = 0;

	in.bodies = s->nb;
	in.joints = s->nj;
	in.forces = s->nf;
	in.constraints = s->nrow;
	for (k = 0; k < s->nrow; k++)
		nd += s->kept[k] < 0;
	in.redundant = nd;
	in.dof = 6 * s->nb - (s->nrow - nd);
	in.title = s->title;
	return in;
}
