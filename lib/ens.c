/*
 * ens.c — from an ensemble source to ens-stats' tables (see ens.h).
 *
 * One pass over the time steps.  At each step and channel the n values
 * (one per run) give the band statistics (ens_stat), which are written
 * at once (or spooled, with the envelope), then update, per run: whether
 * it is still inside the quantile band and the prediction interval, its
 * largest studentized deviation |x - mean| / std (the envelope), and its
 * metrics (extremes, sum of squares, rainflow, ISO 2631-1 weighting).
 * Per-run arrays are channel-major, index c * n + k.
 */
#define _POSIX_C_SOURCE 200809L
#include "ens.h"

#include <fnmatch.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "csvio.h"
#include "ens_num.h"
#include "ens_rainflow.h"
#include "kv.h"

/* ceil(level (n + 1)) is taken with this much slack, so that a product
 * that is an integer in exact arithmetic is not pushed up by round-off */
#define ENV_RANK_SLACK 1e-9
/* The ISO weighting assumes a fixed step: every time must lie within
 * this fraction of a step of t0 + i dt. */
#define ISO_DT_RTOL 1e-6
#define NUM_CHARS 32   /* a formatted double and its comma */

enum { M_PEAK, M_MIN, M_RMS, M_CYCLES, M_DAMAGE, M_DEL, M_WRMS, M_VDV,
	M_CREST, M_KINDS };
static const char *const metric_suffix[M_KINDS] = { "peak", "min", "rms",
	"cycles", "damage", "del", "wrms", "vdv", "crest" };

typedef struct metric {
	size_t chan;
	int kind;
	char *name;
	int thr;          /* index into o->thr, or -1 */
} metric;

typedef struct eng {
	const ens_src *src;
	const ens_opts *o;
	size_t n, nc, ns, nmet;
	ens_stat_plan plan;
	ens_num_tab tab;
	double *scratch, *vals, *row;
	ens_rank *rank;       /* per channel */
	char *line;
	size_t linecap;
	char **qchan;        /* channel names as CSV fields */
	/* whole-run bands */
	int qband;
	size_t qlo, qhi;
	unsigned char *in_q, *in_pi;
	double *maxdev;
	/* metrics */
	int metrics;
	metric *met;
	int *iso_of;         /* per channel: weighting, or -1 */
	ens_iso_filter *filt;
	ens_iso_state *ist;
	double *peak, *mn, *ss, *ssc, *a2, *a2c, *a4, *a4c, *amax, *first;
	ens_rf *rf;
	int rf_ready;
	double t0, dt, fs;
	size_t steps;
	FILE *spool;
} eng;

/* --- small helpers --------------------------------------------------------- */

static void
neumaier_add(double *s, double *c, double v)
{
	double t = *s + v;

	if (fabs(*s) >= fabs(v))
		*c += (*s - t) + v;
	else
		*c += (v - t) + *s;
	*s = t;
}

/* name as one CSV field (quoted if it needs to be), via csvio's writer */
static char *
csv_field(const char *name)
{
	char *buf = NULL;
	size_t len = 0;
	FILE *fp = open_memstream(&buf, &len);
	const char *one[1] = { name };

	if (!fp)
		return NULL;
	if (csvio_write_header(fp, one, 1, NULL) != RQ_OK) {
		fclose(fp);
		free(buf);
		return NULL;
	}
	if (fclose(fp) != 0) {
		free(buf);
		return NULL;
	}
	if (len && buf[len - 1] == '\n')
		buf[len - 1] = '\0';
	return buf;
}

/* "p2_5" for 0.025: p, then 100 q with '_' for the point */
static void
q_name(char *buf, size_t cap, double q)
{
	char *d;

	snprintf(buf, cap, "p%.10g", 100 * q);
	if ((d = strchr(buf, '.')))
		*d = '_';
}

/* a metadata key for a channel: characters outside [A-Za-z0-9_.:-]
 * become '_'; 0 if it does not fit */
static int
chan_key(char *buf, size_t cap, const char *chan, const char *what)
{
	size_t i, n;

	if ((size_t)snprintf(buf, cap, "%s.%s", chan, what) >= cap ||
	    strlen(buf) > KV_KEY_MAX)
		return 0;
	for (i = 0, n = strlen(chan); i < n; i++) {
		char c = buf[i];
		if (!((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') ||
		    (c >= '0' && c <= '9') || c == '_' || c == '.' || c == ':' ||
		    c == '-'))
			buf[i] = '_';
	}
	return 1;
}

static int
set_num(kv_list *l, const char *key, double v, rq_err *e)
{
	char b[NUM_CHARS];

	csvio_fmt_double(b, v);
	return kv_set(l, key, b, e);
}

static int
write_meta(FILE *fp, const kv_list *l, rq_err *e)
{
	return csvio_write_meta(fp, l, e);
}

/* The metadata every table starts with. */
static int
common_meta(eng *g, kv_list *l, const char *table, rq_err *e)
{
	const ens_opts *o = g->o;
	char b[64];
	size_t i;
	int rc = RQ_OK;

	rc |= kv_set(l, "program", o->program, e);
	rc |= kv_set(l, "table", table, e);
	rc |= kv_setf(l, e, "runs", "%zu", g->n);
	rc |= kv_setf(l, e, "channels", "%zu", g->nc);
	for (i = 0; i < g->src->meta->n; i++) {
		if ((size_t)snprintf(b, sizeof b, "run.%s",
		    g->src->meta->key[i]) < sizeof b && kv_key_ok(b))
			rc |= kv_set(l, b, g->src->meta->val[i], e);
	}
	return rc ? RQ_ENOMEM : RQ_OK;
}

static int
stat_meta(eng *g, kv_list *l, rq_err *e)
{
	const ens_opts *o = g->o;
	char b[64 * ENS_MAX_Q];
	size_t i, len = 0;
	int rc = RQ_OK;

	for (i = 0; i < o->nq; i++) {
		char v[NUM_CHARS];
		csvio_fmt_double(v, o->q[i]);
		len += (size_t)snprintf(b + len, sizeof b - len, "%s%s",
		    i ? "," : "", v);
	}
	rc |= kv_set(l, "quantiles", o->nq ? b : "none", e);
	rc |= kv_set(l, "quantile_method", "linear interpolation between order "
	    "statistics at h = (n - 1) p (Hyndman & Fan 1996 definition 7, "
	    "R type 7, numpy's default)", e);
	rc |= kv_set(l, "std", "sample standard deviation, ddof = 1", e);
	rc |= set_num(l, "level", o->level, e);
	rc |= set_num(l, "t_quantile", g->plan.t, e);
	rc |= kv_set(l, "ci_mean", "mean -/+ t std / sqrt(n): Student t "
	    "confidence interval of the mean, t the (1 + level)/2 quantile "
	    "with n - 1 degrees of freedom", e);
	rc |= kv_set(l, "pi", "mean -/+ t std sqrt(1 + 1/n): prediction "
	    "interval for one more run", e);
	return rc ? RQ_ENOMEM : RQ_OK;
}

/* --- set-up ---------------------------------------------------------------- */

static int
add_metric(eng *g, size_t c, int kind, rq_err *e)
{
	metric *m = &g->met[g->nmet];
	const char *ch = g->src->chan[c];
	size_t len = strlen(ch) + strlen(metric_suffix[kind]) + 2;

	m->chan = c;
	m->kind = kind;
	m->thr = -1;
	if (!(m->name = malloc(len)))
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	snprintf(m->name, len, "%s_%s", ch, metric_suffix[kind]);
	g->nmet++;
	return RQ_OK;
}

static int
setup(eng *g, rq_err *e)
{
	const ens_opts *o = g->o;
	size_t n = g->n, nc = g->nc, c, i, j, nn = n * nc;
	int rc;

	if ((rc = ens_stat_plan_init(&g->plan, n, o->q, o->nq, o->level, e)) !=
	    RQ_OK)
		return rc;
	ens_num_tab_init(&g->tab);
	g->ns = 9 + o->nq;
	/* quantile column names must differ */
	for (i = 0; i < o->nq; i++)
		for (j = 0; j < i; j++) {
			char a[64], b[64];
			q_name(a, sizeof a, o->q[i]);
			q_name(b, sizeof b, o->q[j]);
			if (strcmp(a, b) == 0)
				return rq_err_set(e, RQ_EARG, "-q: %.17g and %.17g "
				    "give the same column %s", o->q[j], o->q[i],
				    a);
		}
	/* the quantile band: between the smallest and largest quantile */
	for (i = 0; i < o->nq; i++) {
		if (o->q[i] < o->q[g->qlo])
			g->qlo = i;
		if (o->q[i] > o->q[g->qhi])
			g->qhi = i;
	}
	g->qband = o->nq >= 2 && o->q[g->qlo] < o->q[g->qhi];
	if (o->envelope) {
		double r = ceil(o->level * (double)(n + 1) - ENV_RANK_SLACK);
		if (r > (double)n)
			return rq_err_set(e, RQ_EARG, "--envelope at level %g "
			    "needs at least %.0f runs (the envelope is the "
			    "ceil(level (n + 1))-th smallest deviation), not %zu",
			    o->level, ceil(o->level / (1 - o->level) -
			    ENV_RANK_SLACK), n);
	}
	if (!(g->scratch = malloc(n * sizeof *g->scratch)) ||
	    !(g->vals = malloc(nn * sizeof *g->vals)) ||
	    !(g->row = malloc(nc * g->ns * sizeof *g->row)) ||
	    !(g->qchan = calloc(nc, sizeof *g->qchan)) ||
	    !(g->in_q = malloc(nn)) || !(g->in_pi = malloc(nn)) ||
	    !(g->maxdev = calloc(nn, sizeof *g->maxdev)))
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	memset(g->in_q, 1, nn);
	memset(g->in_pi, 1, nn);
	if (!(g->rank = calloc(nc, sizeof *g->rank)))
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	for (c = 0; c < nc; c++)
		if ((rc = ens_rank_init(&g->rank[c], n, e)) != RQ_OK)
			return rc;
	for (c = 0; c < nc; c++)
		if (!(g->qchan[c] = csv_field(g->src->chan[c])))
			return rq_err_set(e, RQ_ENOMEM, "out of memory");
	{
		size_t longest = 0;
		for (c = 0; c < nc; c++)
			if (strlen(g->qchan[c]) > longest)
				longest = strlen(g->qchan[c]);
		g->linecap = (1 + nc * (g->ns + 2)) * NUM_CHARS + longest + 64;
		if (!(g->line = malloc(g->linecap)))
			return rq_err_set(e, RQ_ENOMEM, "out of memory");
	}

	/* metrics: the ISO channels, the load channels, the list */
	g->metrics = o->per_run || o->summary;
	if (!(g->iso_of = malloc(nc * sizeof *g->iso_of)))
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	for (c = 0; c < nc; c++)
		g->iso_of[c] = -1;
	for (i = 0; i < o->niso; i++) {
		int hit = 0;
		for (c = 0; c < nc; c++)
			if (fnmatch(o->iso[i].pat, g->src->chan[c], 0) == 0) {
				hit = 1;
				if (g->iso_of[c] < 0)
					g->iso_of[c] = (int)o->iso[i].w;
			}
		if (!hit)
			return rq_err_set(e, RQ_EARG, "--iso2631: '%s' matches no "
			    "selected channel", o->iso[i].pat);
	}
	if (!g->metrics) {
		if (o->nthr)
			return rq_err_set(e, RQ_EARG, "--threshold needs "
			    "--per-run or --summary");
		return RQ_OK;
	}
	if (!(g->met = calloc(nc * 6, sizeof *g->met)))
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	for (c = 0; c < nc; c++) {
		static const int base[] = { M_PEAK, M_MIN, M_RMS };
		static const int rf[] = { M_CYCLES, M_DAMAGE, M_DEL };
		static const int iso[] = { M_WRMS, M_VDV, M_CREST };
		for (i = 0; i < 3; i++)
			if ((rc = add_metric(g, c, base[i], e)) != RQ_OK)
				return rc;
		for (i = 0; i < 3; i++) {
			if (g->iso_of[c] >= 0)
				rc = add_metric(g, c, iso[i], e);
			else if (o->rainflow)
				rc = add_metric(g, c, rf[i], e);
			if (rc != RQ_OK)
				return rc;
		}
	}
	for (i = 0; i < o->nthr; i++) {
		for (j = 0; j < g->nmet && strcmp(g->met[j].name,
		    o->thr[i].metric) != 0; j++)
			;
		if (j == g->nmet)
			return rq_err_set(e, RQ_EARG, "--threshold: no metric "
			    "'%s' (metrics are <channel>_<metric>, e.g. %s)",
			    o->thr[i].metric, g->met[g->nmet - 1].name);
		if (g->met[j].thr >= 0)
			return rq_err_set(e, RQ_EARG, "--threshold: '%s' given "
			    "twice", o->thr[i].metric);
		g->met[j].thr = (int)i;
	}
	if (!(g->peak = malloc(nn * sizeof *g->peak)) ||
	    !(g->mn = malloc(nn * sizeof *g->mn)) ||
	    !(g->ss = calloc(nn, sizeof *g->ss)) ||
	    !(g->ssc = calloc(nn, sizeof *g->ssc)) ||
	    !(g->a2 = calloc(nn, sizeof *g->a2)) ||
	    !(g->a2c = calloc(nn, sizeof *g->a2c)) ||
	    !(g->a4 = calloc(nn, sizeof *g->a4)) ||
	    !(g->a4c = calloc(nn, sizeof *g->a4c)) ||
	    !(g->amax = calloc(nn, sizeof *g->amax)) ||
	    !(g->first = malloc(nn * sizeof *g->first)) ||
	    !(g->ist = malloc(nn * sizeof *g->ist)) ||
	    !(g->filt = malloc(nc * sizeof *g->filt)))
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	if (o->rainflow) {
		if (!(g->rf = calloc(nn, sizeof *g->rf)))
			return rq_err_set(e, RQ_ENOMEM, "out of memory");
		for (i = 0; i < nn; i++)
			if ((rc = ens_rf_init(&g->rf[i], o->rf_gate, o->rf_m,
			    NULL, NULL, e)) != RQ_OK)
				return rc;
		g->rf_ready = 1;
	}
	return RQ_OK;
}

/* --- the band table ------------------------------------------------------ */

/* The statistic names in column order, into stat[] (the quantile names
 * written to qn); env adds env_lo, env_hi.  Returns the count. */
static size_t
stat_names(const ens_opts *o, int env, const char **stat,
    char qn[][64])
{
	size_t m = 0, i;

	stat[m++] = "n";
	stat[m++] = "mean";
	stat[m++] = "std";
	stat[m++] = "min";
	stat[m++] = "max";
	for (i = 0; i < o->nq; i++) {
		q_name(qn[i], sizeof qn[i], o->q[i]);
		stat[m++] = qn[i];
	}
	stat[m++] = "ci_mean_lo";
	stat[m++] = "ci_mean_hi";
	stat[m++] = "pi_lo";
	stat[m++] = "pi_hi";
	if (env) {
		stat[m++] = "env_lo";
		stat[m++] = "env_hi";
	}
	return m;
}

static int
write_band_header(eng *g, rq_err *e)
{
	const ens_opts *o = g->o;
	kv_list l = { 0 };
	const char *stat[11 + ENS_MAX_Q], **names = NULL;
	char qn[ENS_MAX_Q][64], **owned = NULL;
	size_t m, ncol, c, i, k = 0;
	int rc;

	if ((rc = common_meta(g, &l, "ens-stats bands", e)) != RQ_OK ||
	    (rc = stat_meta(g, &l, e)) != RQ_OK)
		goto out;
	if (o->envelope && (rc = kv_set(&l, "envelope", "mean -/+ k std, k the "
	    "ceil(level (n + 1))-th smallest over the runs of max over t of "
	    "|x - mean| / std (<channel>.env_k below): simultaneous band for "
	    "one more run", e)) != RQ_OK)
		goto out;
	if ((rc = kv_set(&l, "coverage", "<channel>.inside_q, inside_pi, "
	    "inside_env (below): the fraction of runs inside that band at "
	    "every step", e)) != RQ_OK ||
	    (rc = write_meta(o->bands, &l, e)) != RQ_OK)
		goto out;
	m = stat_names(o, o->envelope, stat, qn);
	ncol = o->long_layout ? 2 + m : 1 + g->nc * m;
	if (!(names = calloc(ncol, sizeof *names)) ||
	    !(owned = calloc(ncol, sizeof *owned))) {
		rc = rq_err_set(e, RQ_ENOMEM, "out of memory");
		goto out;
	}
	names[k++] = "t";
	if (o->long_layout) {
		names[k++] = "channel";
		for (i = 0; i < m; i++)
			names[k++] = stat[i];
	} else {
		for (c = 0; c < g->nc; c++)
			for (i = 0; i < m; i++, k++) {
				size_t len = strlen(g->src->chan[c]) +
				    strlen(stat[i]) + 2;
				if (!(owned[k] = malloc(len))) {
					rc = rq_err_set(e, RQ_ENOMEM, "out of "
					    "memory");
					goto out;
				}
				snprintf(owned[k], len, "%s_%s", g->src->chan[c],
				    stat[i]);
				names[k] = owned[k];
			}
	}
	rc = csvio_write_header(o->bands, names, k, e);
out:
	if (owned)
		for (i = 0; i < ncol; i++)
			free(owned[i]);
	free(owned);
	free(names);
	kv_free(&l);
	return rc;
}

static char *
put_num(char *p, double v)
{
	*p++ = ',';
	return p + csvio_fmt_double(p, v);
}

/* Writes the band row(s) of one step; env_k NULL without envelope. */
static int
write_band_row(eng *g, double t, const double *row, const double *env_k,
    rq_err *e)
{
	const ens_opts *o = g->o;
	size_t c, i, ns = g->ns;
	char *p = g->line;

	if (!o->long_layout)
		p += csvio_fmt_double(p, t);
	for (c = 0; c < g->nc; c++) {
		const double *r = row + c * ns;
		if (o->long_layout) {
			p = g->line;
			p += csvio_fmt_double(p, t);
			*p++ = ',';
			p = stpcpy(p, g->qchan[c]);
		}
		for (i = 0; i < ns; i++)
			p = put_num(p, r[i]);
		if (env_k) {
			/* r[1] mean, r[2] std */
			double h = env_k[c] * r[2];
			p = put_num(p, r[2] > 0 ? r[1] - h : r[1]);
			p = put_num(p, r[2] > 0 ? r[1] + h : r[1]);
		}
		if (o->long_layout) {
			*p++ = '\n';
			fwrite(g->line, 1, (size_t)(p - g->line), o->bands);
		}
	}
	if (!o->long_layout) {
		*p++ = '\n';
		fwrite(g->line, 1, (size_t)(p - g->line), o->bands);
	}
	if (ferror(o->bands))
		return rq_err_sys(e, "write error");
	return RQ_OK;
}

/* --- one time step --------------------------------------------------------- */

static int
iso_begin(eng *g, double t1, rq_err *e)
{
	size_t c, k, n = g->n;
	int rc;

	g->dt = t1 - g->t0;
	g->fs = 1 / g->dt;
	for (c = 0; c < g->nc; c++) {
		if (g->iso_of[c] < 0)
			continue;
		if ((rc = ens_iso_design(&g->filt[c], (ens_iso_w)g->iso_of[c],
		    g->fs, e)) != RQ_OK)
			return rq_err_prefix(e, "%s: ", g->src->chan[c]);
		for (k = 0; k < n; k++) {
			size_t i = c * n + k;
			double y;
			ens_iso_state_init(&g->filt[c], &g->ist[i], g->first[i]);
			y = ens_iso_step(&g->filt[c], &g->ist[i], g->first[i]);
			neumaier_add(&g->a2[i], &g->a2c[i], y * y);
			neumaier_add(&g->a4[i], &g->a4c[i], y * y * y * y);
			if (fabs(y) > g->amax[i])
				g->amax[i] = fabs(y);
		}
	}
	return RQ_OK;
}

static int
update_metrics(eng *g, size_t c, const double *x, double t, rq_err *e)
{
	size_t n = g->n, k, i0 = c * n;
	int rc;

	for (k = 0; k < n; k++) {
		size_t i = i0 + k;
		double v = x[k];
		if (g->steps == 0) {
			g->peak[i] = g->mn[i] = v;
		} else {
			if (v > g->peak[i])
				g->peak[i] = v;
			if (v < g->mn[i])
				g->mn[i] = v;
		}
		neumaier_add(&g->ss[i], &g->ssc[i], v * v);
	}
	if (g->iso_of[c] >= 0) {
		if (g->steps == 0) {
			memcpy(g->first + i0, x, n * sizeof *x);
			return RQ_OK;
		}
		if (g->steps >= 2 && fabs(t - (g->t0 + (double)g->steps *
		    g->dt)) > ISO_DT_RTOL * g->dt) {
			char a[32], b[32], d[32];
			csvio_fmt_double(a, t);
			csvio_fmt_double(b, g->t0);
			csvio_fmt_double(d, g->dt);
			return rq_err_set(e, RQ_EDATA, "ISO 2631-1 weighting needs "
			    "a fixed time step: t = %s is not t0 + %zu dt (t0 = "
			    "%s, dt = %s)", a, g->steps, b, d);
		}
		for (k = 0; k < n; k++) {
			size_t i = i0 + k;
			double y = ens_iso_step(&g->filt[c], &g->ist[i], x[k]);
			neumaier_add(&g->a2[i], &g->a2c[i], y * y);
			neumaier_add(&g->a4[i], &g->a4c[i], y * y * y * y);
			if (fabs(y) > g->amax[i])
				g->amax[i] = fabs(y);
		}
	} else if (g->o->rainflow) {
		for (k = 0; k < n; k++)
			if ((rc = ens_rf_push(&g->rf[i0 + k], x[k], e)) != RQ_OK)
				return rc;
	}
	return RQ_OK;
}

static int
step(eng *g, double t, rq_err *e)
{
	const ens_opts *o = g->o;
	size_t n = g->n, c, k, i;
	ens_stat st;
	int rc;

	if (g->metrics && g->steps == 0)
		g->t0 = t;
	if (g->metrics && g->steps == 1 && (rc = iso_begin(g, t, e)) != RQ_OK)
		return rc;
	for (c = 0; c < g->nc; c++) {
		const double *x = g->vals + c * n;
		double *r = g->row + c * g->ns;
		unsigned char *iq = g->in_q + c * n, *ip = g->in_pi + c * n;
		double *md = g->maxdev + c * n;

		ens_stat_compute(&g->plan, x, g->scratch, &g->rank[c], &st);
		r[0] = st.n;
		r[1] = st.mean;
		r[2] = st.std;
		r[3] = st.min;
		r[4] = st.max;
		for (i = 0; i < o->nq; i++)
			r[5 + i] = st.q[i];
		r[5 + o->nq] = st.ci_lo;
		r[6 + o->nq] = st.ci_hi;
		r[7 + o->nq] = st.pi_lo;
		r[8 + o->nq] = st.pi_hi;
		if (g->qband) {
			double lo = st.q[g->qlo], hi = st.q[g->qhi];
			for (k = 0; k < n; k++)
				iq[k] &= x[k] >= lo && x[k] <= hi;
		}
		if (n >= 2)
			for (k = 0; k < n; k++)
				ip[k] &= x[k] >= st.pi_lo && x[k] <= st.pi_hi;
		if (o->envelope && st.std > 0)
			for (k = 0; k < n; k++) {
				double d = fabs(x[k] - st.mean) / st.std;
				if (d > md[k])
					md[k] = d;
			}
		if (g->metrics && (rc = update_metrics(g, c, x, t, e)) != RQ_OK)
			return rc;
	}
	if (o->envelope) {
		if (fwrite(&t, sizeof t, 1, g->spool) != 1 ||
		    fwrite(g->row, sizeof *g->row, g->nc * g->ns, g->spool) !=
		    g->nc * g->ns)
			return rq_err_sys(e, "temporary file: write error");
	} else if ((rc = write_band_row(g, t, g->row, NULL, e)) != RQ_OK) {
		return rc;
	}
	g->steps++;
	return RQ_OK;
}

/* --- the end ---------------------------------------------------------------- */

static int
cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return (x > y) - (x < y);
}

static double
fraction(const unsigned char *in, size_t n)
{
	size_t k, m = 0;

	for (k = 0; k < n; k++)
		m += in[k];
	return (double)m / (double)n;
}

static int
finish_bands(eng *g, ens_report *rep, rq_err *e)
{
	const ens_opts *o = g->o;
	size_t n = g->n, c, k;
	kv_list l = { 0 };
	char key[128];
	double *envk = NULL;
	int rc = RQ_OK;

	if (o->envelope) {
		size_t r = (size_t)ceil(o->level * (double)(n + 1) -
		    ENV_RANK_SLACK);
		if (!(envk = malloc(g->nc * sizeof *envk)))
			return rq_err_set(e, RQ_ENOMEM, "out of memory");
		for (c = 0; c < g->nc; c++) {
			memcpy(g->scratch, g->maxdev + c * n, n * sizeof *g->scratch);
			qsort(g->scratch, n, sizeof *g->scratch, cmp_double);
			envk[c] = g->scratch[r - 1];
		}
		rewind(g->spool);
		for (k = 0; k < g->steps; k++) {
			double t;
			if (fread(&t, sizeof t, 1, g->spool) != 1 ||
			    fread(g->row, sizeof *g->row, g->nc * g->ns,
			    g->spool) != g->nc * g->ns) {
				rc = rq_err_sys(e, "temporary file: read error");
				goto out;
			}
			if ((rc = write_band_row(g, t, g->row, envk, e)) != RQ_OK)
				goto out;
		}
	}
	rc |= kv_setf(&l, e, "steps", "%zu", g->steps);
	for (c = 0; c < g->nc; c++) {
		const char *ch = g->src->chan[c];
		double fq = NAN, fp = NAN, fe = NAN;
		if (g->qband) {
			fq = fraction(g->in_q + c * n, n);
			if (chan_key(key, sizeof key, ch, "inside_q"))
				rc |= set_num(&l, key, fq, e);
		}
		if (n >= 2) {
			fp = fraction(g->in_pi + c * n, n);
			if (chan_key(key, sizeof key, ch, "inside_pi"))
				rc |= set_num(&l, key, fp, e);
		}
		if (o->envelope) {
			size_t m = 0;
			for (k = 0; k < n; k++)
				m += g->maxdev[c * n + k] <= envk[c];
			fe = (double)m / (double)n;
			if (chan_key(key, sizeof key, ch, "env_k"))
				rc |= set_num(&l, key, envk[c], e);
			if (chan_key(key, sizeof key, ch, "inside_env"))
				rc |= set_num(&l, key, fe, e);
			rep->env_k[c] = envk[c];
		}
		rep->inside_q[c] = fq;
		rep->inside_pi[c] = fp;
		rep->inside_env[c] = fe;
	}
	if (rc != RQ_OK)
		rc = rq_err_set(e, RQ_ENOMEM, "out of memory");
	else
		rc = write_meta(o->bands, &l, e);
out:
	kv_free(&l);
	free(envk);
	return rc;
}

/* The value of metric m for run k. */
static double
metric_value(eng *g, const metric *m, size_t k)
{
	size_t i = m->chan * g->n + k;
	double s = (double)g->steps, wrms;

	switch (m->kind) {
	case M_PEAK: return g->peak[i];
	case M_MIN: return g->mn[i];
	case M_RMS: return sqrt((g->ss[i] + g->ssc[i]) / s);
	case M_CYCLES: return g->rf[i].cycles;
	case M_DAMAGE: return g->rf[i].damage;
	case M_DEL: return ens_rf_del(&g->rf[i], g->o->rf_neq);
	case M_WRMS: return sqrt((g->a2[i] + g->a2c[i]) / s);
	case M_VDV: return pow((g->a4[i] + g->a4c[i]) * g->dt, 0.25);
	case M_CREST:
		wrms = sqrt((g->a2[i] + g->a2c[i]) / s);
		return wrms > 0 ? g->amax[i] / wrms : NAN;
	default: return NAN;
	}
}

static int
metric_meta(eng *g, kv_list *l, rq_err *e)
{
	const ens_opts *o = g->o;
	char b[1024];
	size_t c, len = 0;
	int rc = RQ_OK;

	rc |= kv_set(l, "peak", "largest value of the run", e);
	rc |= kv_set(l, "min", "smallest value of the run", e);
	rc |= kv_set(l, "rms", "sqrt of the mean of x^2 over the steps", e);
	if (o->rainflow) {
		char m[NUM_CHARS], nq[NUM_CHARS], gt[NUM_CHARS];
		csvio_fmt_double(m, o->rf_m);
		csvio_fmt_double(nq, o->rf_neq);
		csvio_fmt_double(gt, o->rf_gate);
		rc |= kv_setf(l, e, "rainflow", "ASTM E1049-85 5.4.4 on every "
		    "channel without ISO weighting; half cycles and the residue "
		    "count 1/2; hysteresis gate %s; m = %s, neq = %s", gt, m, nq);
		rc |= kv_set(l, "damage", "pseudo-damage sum n_i S_i^m, S the "
		    "cycle range (Basquin, constant left out)", e);
		rc |= kv_set(l, "del", "damage-equivalent load (damage / neq)^(1/m)"
		    ", a range", e);
		rc |= kv_set(l, "cycles", "cycles counted, half cycles as 1/2", e);
	}
	for (c = 0; c < g->nc && len < sizeof b - 128; c++)
		if (g->iso_of[c] >= 0)
			len += (size_t)snprintf(b + len, sizeof b - len, "%s%s %s",
			    len ? ", " : "", g->src->chan[c],
			    ens_iso_name((ens_iso_w)g->iso_of[c]));
	if (len) {
		char fs[NUM_CHARS];
		csvio_fmt_double(fs, g->fs);
		rc |= kv_set(l, "iso2631", b, e);
		rc |= kv_setf(l, e, "iso2631_filter", "ISO 2631-1 Annex A "
		    "weighting, bilinear transform with prewarped corners at "
		    "fs = %s Hz; state at rest on the first sample", fs);
		for (c = 0; c < g->nc; c++)
			if (g->iso_of[c] >= 0 && g->steps >= 2 &&
			    !g->filt[c].lowpass) {
				rc |= kv_set(l, "iso2631_lowpass", "omitted: the "
				    "sampling rate is at most 2 x 100 Hz", e);
				break;
			}
		rc |= kv_set(l, "wrms", "r.m.s. of the weighted acceleration "
		    "(ISO 2631-1 6.1)", e);
		rc |= kv_set(l, "vdv", "vibration dose value (sum a_w^4 dt)^(1/4) "
		    "(ISO 2631-1 6.3.2)", e);
		rc |= kv_set(l, "crest", "crest factor max |a_w| / wrms "
		    "(ISO 2631-1 6.2.1)", e);
	}
	return rc ? RQ_ENOMEM : RQ_OK;
}

static int
write_per_run(eng *g, const double *mv, rq_err *e)
{
	FILE *fp = g->o->per_run;
	kv_list l = { 0 };
	const char **names = NULL;
	size_t k, j;
	int rc;

	if ((rc = common_meta(g, &l, "ens-stats per-run metrics", e)) != RQ_OK ||
	    (rc = metric_meta(g, &l, e)) != RQ_OK ||
	    (rc = write_meta(fp, &l, e)) != RQ_OK)
		goto out;
	if (!(names = calloc(g->nmet + 2, sizeof *names))) {
		rc = rq_err_set(e, RQ_ENOMEM, "out of memory");
		goto out;
	}
	names[0] = "run";
	names[1] = "file";
	for (j = 0; j < g->nmet; j++)
		names[2 + j] = g->met[j].name;
	if ((rc = csvio_write_header(fp, names, g->nmet + 2, e)) != RQ_OK)
		goto out;
	for (k = 0; k < g->n; k++) {
		char *f = csv_field(g->src->run[k]);
		if (!f) {
			rc = rq_err_set(e, RQ_ENOMEM, "out of memory");
			goto out;
		}
		fprintf(fp, "%zu,%s", k, f);
		free(f);
		for (j = 0; j < g->nmet; j++) {
			char b[NUM_CHARS];
			csvio_fmt_double(b, mv[j * g->n + k]);
			fputc(',', fp);
			fputs(b, fp);
		}
		fputc('\n', fp);
	}
	if (ferror(fp))
		rc = rq_err_sys(e, "write error");
out:
	free(names);
	kv_free(&l);
	return rc;
}

static int
write_summary(eng *g, const double *mv, rq_err *e)
{
	const ens_opts *o = g->o;
	FILE *fp = o->summary;
	kv_list l = { 0 };
	const char *names[16 + ENS_MAX_Q];
	char qn[ENS_MAX_Q][64];
	size_t j, i, m = 0;
	ens_stat st;
	int rc;

	if ((rc = common_meta(g, &l, "ens-stats metric distribution", e)) !=
	    RQ_OK || (rc = stat_meta(g, &l, e)) != RQ_OK ||
	    (rc = metric_meta(g, &l, e)) != RQ_OK)
		goto out;
	if (o->nthr && (rc = kv_set(&l, "p_exceed", "fraction of runs with "
	    "metric > threshold; p_exceed_lo/hi: Wilson score interval at "
	    "level", e)) != RQ_OK)
		goto out;
	if ((rc = write_meta(fp, &l, e)) != RQ_OK)
		goto out;
	names[m++] = "metric";
	m += stat_names(o, 0, names + m, qn);
	if (o->nthr) {
		names[m++] = "threshold";
		names[m++] = "p_exceed";
		names[m++] = "p_exceed_lo";
		names[m++] = "p_exceed_hi";
	}
	if ((rc = csvio_write_header(fp, names, m, e)) != RQ_OK)
		goto out;
	for (j = 0; j < g->nmet; j++) {
		const double *x = mv + j * g->n;
		double v[16 + ENS_MAX_Q];
		size_t nv = 0, k;
		char *name = csv_field(g->met[j].name);
		int finite = 1;

		if (!name) {
			rc = rq_err_set(e, RQ_ENOMEM, "out of memory");
			goto out;
		}
		fputs(name, fp);
		free(name);
		for (k = 0; k < g->n; k++)
			finite &= isfinite(x[k]) != 0;
		if (finite) {
			ens_stat_compute(&g->plan, x, g->scratch, NULL, &st);
		} else {
			/* e.g. a crest factor of a zero signal: no distribution */
			memset(&st, 0, sizeof st);
			st.n = (double)g->n;
			st.mean = st.std = st.min = st.max = NAN;
			for (i = 0; i < o->nq; i++)
				st.q[i] = NAN;
			st.ci_lo = st.ci_hi = st.pi_lo = st.pi_hi = NAN;
		}
		v[nv++] = st.n;
		v[nv++] = st.mean;
		v[nv++] = st.std;
		v[nv++] = st.min;
		v[nv++] = st.max;
		for (i = 0; i < o->nq; i++)
			v[nv++] = st.q[i];
		v[nv++] = st.ci_lo;
		v[nv++] = st.ci_hi;
		v[nv++] = st.pi_lo;
		v[nv++] = st.pi_hi;
		if (o->nthr) {
			if (g->met[j].thr >= 0) {
				double th = o->thr[g->met[j].thr].value, lo, hi;
				size_t over = 0;
				for (k = 0; k < g->n; k++)
					over += x[k] > th;
				ens_wilson((double)over, (double)g->n, o->level, &lo,
				    &hi);
				v[nv++] = th;
				v[nv++] = (double)over / (double)g->n;
				v[nv++] = lo;
				v[nv++] = hi;
			} else {
				for (i = 0; i < 4; i++)
					v[nv++] = NAN;
			}
		}
		for (i = 0; i < nv; i++) {
			char b[NUM_CHARS];
			csvio_fmt_double(b, v[i]);
			fputc(',', fp);
			fputs(b, fp);
		}
		fputc('\n', fp);
	}
	if (ferror(fp))
		rc = rq_err_sys(e, "write error");
out:
	kv_free(&l);
	return rc;
}

static int
finish_metrics(eng *g, rq_err *e)
{
	size_t nn = g->n * g->nc, j, k;
	double *mv;
	int rc = RQ_OK;

	if (!g->metrics)
		return RQ_OK;
	if (g->steps < 2)
		for (j = 0; j < g->nc; j++)
			if (g->iso_of[j] >= 0)
				return rq_err_set(e, RQ_EDATA, "ISO 2631-1 weighting "
				    "needs at least two time steps");
	if (g->o->rainflow)
		for (k = 0; k < nn; k++)
			if ((rc = ens_rf_finish(&g->rf[k], e)) != RQ_OK)
				return rc;
	if (!(mv = malloc(g->nmet * g->n * sizeof *mv)))
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	for (j = 0; j < g->nmet; j++)
		for (k = 0; k < g->n; k++)
			mv[j * g->n + k] = metric_value(g, &g->met[j], k);
	if (g->o->per_run)
		rc = write_per_run(g, mv, e);
	if (rc == RQ_OK && g->o->summary)
		rc = write_summary(g, mv, e);
	free(mv);
	return rc;
}

static void
eng_free(eng *g)
{
	size_t i;

	if (g->qchan)
		for (i = 0; i < g->nc; i++)
			free(g->qchan[i]);
	if (g->met)
		for (i = 0; i < g->nmet; i++)
			free(g->met[i].name);
	if (g->rf_ready)
		for (i = 0; i < g->n * g->nc; i++)
			ens_rf_free(&g->rf[i]);
	if (g->rank)
		for (i = 0; i < g->nc; i++)
			ens_rank_free(&g->rank[i]);
	free(g->rank);
	free(g->qchan);
	free(g->met);
	free(g->rf);
	free(g->scratch);
	free(g->vals);
	free(g->row);
	free(g->line);
	free(g->in_q);
	free(g->in_pi);
	free(g->maxdev);
	free(g->iso_of);
	free(g->filt);
	free(g->ist);
	free(g->peak);
	free(g->mn);
	free(g->ss);
	free(g->ssc);
	free(g->a2);
	free(g->a2c);
	free(g->a4);
	free(g->a4c);
	free(g->amax);
	free(g->first);
	if (g->spool)
		fclose(g->spool);
}

int
ens_compute(const ens_src *src, const ens_opts *o, ens_report *rep,
    rq_err *e)
{
	eng g;
	double t;
	size_t c;
	int rc;

	memset(&g, 0, sizeof g);
	memset(rep, 0, sizeof *rep);
	g.src = src;
	g.o = o;
	g.n = src->nruns;
	g.nc = src->nchan;
	rep->nruns = g.n;
	rep->nchan = g.nc;
	if (!(rep->inside_q = malloc(g.nc * sizeof *rep->inside_q)) ||
	    !(rep->inside_pi = malloc(g.nc * sizeof *rep->inside_pi)) ||
	    !(rep->inside_env = malloc(g.nc * sizeof *rep->inside_env)) ||
	    !(rep->env_k = malloc(g.nc * sizeof *rep->env_k))) {
		rc = rq_err_set(e, RQ_ENOMEM, "out of memory");
		goto out;
	}
	for (c = 0; c < g.nc; c++)
		rep->inside_q[c] = rep->inside_pi[c] = rep->inside_env[c] =
		    rep->env_k[c] = NAN;
	if ((rc = setup(&g, e)) != RQ_OK)
		goto out;
	if (o->envelope && !(g.spool = tmpfile())) {
		rc = rq_err_sys(e, "cannot create a temporary file for the "
		    "envelope");
		goto out;
	}
	if ((rc = write_band_header(&g, e)) != RQ_OK)
		goto out;
	while ((rc = src->next(src->ctx, &t, g.vals, e)) == 1) {
		if ((rc = step(&g, t, e)) != RQ_OK)
			goto out;
		if (o->progress && g.steps % ENS_PROGRESS_STEPS == 0)
			o->progress(o->progress_ctx, g.steps);
	}
	if (rc < 0)
		goto out;
	if (g.steps == 0) {
		rc = rq_err_set(e, RQ_EDATA, "no time steps");
		goto out;
	}
	if ((rc = finish_bands(&g, rep, e)) != RQ_OK ||
	    (rc = finish_metrics(&g, e)) != RQ_OK)
		goto out;
	rep->steps = g.steps;
	rep->fs = g.fs;
	rc = RQ_OK;
out:
	eng_free(&g);
	if (rc != RQ_OK)
		ens_report_free(rep); /* the report only on success */
	return rc;
}

void
ens_report_free(ens_report *rep)
{
	if (rep) {
		free(rep->inside_q);
		free(rep->inside_pi);
		free(rep->inside_env);
		free(rep->env_k);
		rep->inside_q = rep->inside_pi = rep->inside_env = rep->env_k =
		    NULL;
	}
}
