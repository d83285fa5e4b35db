/*
 * grf-fit — maximum-likelihood Gaussian-random-field road models from
 * measured x,y,z (or x,z) points; writes a grf-model file.
 */
#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "csvio.h"
#include "grf_fit.h"
#include "grf_model.h"

#define FT 0.3048   /* metres per foot */
/* From this many points on, the dense linear algebra of one evaluation is
 * big enough for BLAS threads to pay: the starts then run one after
 * another with -j BLAS threads; otherwise (and always on the Kronecker
 * path) the starts and profiles run in -j threads with serial BLAS. */
#define BIG_PROBLEM 2000

void openblas_set_num_threads(int); /* OpenBLAS's cblas.h */

enum {
	OPT_MEAN = CLI_OPT_FIRST_PRIVATE, OPT_NUGGET, OPT_RESTARTS, OPT_UNITS,
	OPT_SELECT, OPT_TABLE, OPT_STRICT, OPT_PATH, OPT_PROFILE
};



static void
usage(FILE *fp)
{
	fputs("usage: grf-fit [-k KERNEL] [--mean zero|const|linear] "
	    "[--nugget auto|VALUE]\n"
	    "               [--restarts N] [-s SEED] [--units m|ft] "
	    "[--select aic|bic|loo]\n"
	    "               [--table FILE] [--strict] "
	    "[--path auto|dense|kronecker]\n"
	    "               [--profile yes|no] [-j THREADS] [-o FILE] [-v] "
	    "[FILE]\n"
	    "Fits a Gaussian random field road model to measurements (CSV x,y,z, "
	    "or x,z for\na profile) by maximum likelihood and writes a grf-model "
	    "file.\n"
	    "  -k KERNEL    se (default), ou, exp = matern12, matern32, matern52, "
	    "matern\n"
	    "               (nu estimated), nn, nn-full, or all (fit every one, "
	    "keep the best)\n"
	    "  --mean M     zero (default), const or linear trend (GLS, profiled "
	    "out)\n"
	    "  --nugget V   auto (estimate; default) or a fixed noise variance "
	    "(m^2), e.g. 0\n"
	    "  --restarts N random starts besides the data-driven one (default "
	    "4)\n"
	    "  -s SEED      seed of the restarts (default 0)\n"
	    "  --units U    input coordinates and values in m (default) or ft\n"
	    "  --select C   with -k all: rank by aic, bic (default) or loo\n"
	    "  --table FILE with -k all: the ranking as CSV\n"
	    "  --strict     refuse duplicate locations instead of averaging them\n"
	    "  --path P     auto (default), dense or kronecker likelihood\n"
	    "  --profile B  profile-likelihood intervals of the length-scales "
	    "(default yes)\n"
	    "  -j THREADS   threads in each evaluation and across profiles (default: the "
	    "CPUs; the\n               result is the same for any number)\n"
	    "  -o FILE      write the model to FILE atomically\n"
	    "  -v           optimiser progress on standard error\n", fp);
}

static void
progress(void *ctx, const char *msg)
{
	(void)ctx;
	fprintf(stderr, "%s: %s\n", cli_prog(), msg);
}

/* Reads x,y,z (or x,z) into d; lines[] keeps each point's line. */
static void
read_points(FILE *fp, const char *name, double unit_opt, grf_data *d,
    size_t **lines, double *unit, rq_err *e)
{
	csvio_reader *r;
	long cx, cy, cz;
	size_t cap = 0;
	const char *u;
	int rc;

	if (csvio_reader_open(&r, fp, name, e) != RQ_OK)
		die_err(e);
	cx = csvio_require(r, "x", e);
	cz = cx >= 0 ? csvio_require(r, "z", e) : -1;
	if (cx < 0 || cz < 0)
		die_err(e);
	cy = csvio_find(r, "y");
	d->dim = cy >= 0 ? 2 : 1;
	d->n = 0;
	d->x = NULL;
	d->y = NULL;
	*lines = NULL;
	while ((rc = csvio_next(r, e)) == 1) {
		size_t n = d->n;
		if (n == cap) {
			cap = cap ? 2 * cap : 1024;
			if (!(d->x = realloc(d->x, cap * 2 * sizeof *d->x)) ||
			    !(d->y = realloc(d->y, cap * sizeof *d->y)) ||
			    !(*lines = realloc(*lines, cap * sizeof **lines)))
				die("out of memory");
		}
		if (csvio_double(r, (size_t)cx, &d->x[n * d->dim], 0, e) ||
		    (cy >= 0 && csvio_double(r, (size_t)cy, &d->x[n * d->dim + 1],
		    0, e)) || csvio_double(r, (size_t)cz, &d->y[n], 0, e))
			die_err(e);
		(*lines)[n] = csvio_line(r);
		d->n++;
	}
	if (rc < 0) /* e is set only on an error */
		die_err(e);
	if (d->n == 0)
		die("%s: no data rows", name);
	u = kv_get(csvio_meta(r), "units");
	*unit = unit_opt > 0 ? unit_opt : (u && strcmp(u, "ft") == 0) ? FT : 1;
	if (u && strcmp(u, "ft") != 0 && strcmp(u, "m") != 0)
		die("%s: units = %s: only m and ft are known", name, u);
	if (*unit != 1) {
		size_t i;
		for (i = 0; i < d->n * (size_t)d->dim; i++)
			d->x[i] *= *unit;
		for (i = 0; i < d->n; i++)
			d->y[i] *= *unit;
	}
	csvio_reader_free(r);
}

/* The bytes a dense fit of kind needs: 8 n^2 for each thread's
 * covariance, and for the Fisher information a derivative matrix per
 * kernel parameter and one per estimated parameter (grf_lik.c); 0 on the
 * Kronecker path (gridded data: only the grid's factors). */
static double
memory_need(const grf_data *d, grf_kind kind, const grf_fit_opts *o)
{
	size_t nx, ny;
	grf_kernel k;

	if (grf_kernel_init(&k, kind, d->dim) != 0 ||
	    (o->path != GRF_PATH_DENSE && grf_kernel_separable(kind) &&
	    grf_data_grid(d, &nx, &ny)))
		return 0;
	return 8.0 * (double)d->n * (double)d->n * (o->threads + 2 * k.np +
	    (o->est_nugget ? 1 : 0));
}

static double
memory_have(void)
{
	long pages = sysconf(_SC_PHYS_PAGES), psz = sysconf(_SC_PAGESIZE);

	return pages <= 0 || psz <= 0 ? INFINITY : (double)pages * (double)psz;
}

/* RQ_EARG with the estimate in e if a dense fit of kind would not fit
 * in physical memory, else 0; checked before any fitting. */
static int
memory_refusal(const grf_data *d, grf_kind kind, const grf_fit_opts *o,
    rq_err *e)
{
	double need = memory_need(d, kind, o), have = memory_have();

	if (need <= have)
		return 0;
	return rq_err_set(e, RQ_EARG, "%s: %zu points on the dense path need "
	    "about %.1f GiB, more than the %.1f GiB of memory; use gridded data "
	    "with a separable kernel or fewer points", grf_kind_name(kind),
	    d->n, need / (1 << 30), have / (1 << 30));
}

struct ranked {
	grf_kind kind;
	grf_fit fit;
	int ok;
	char err[256];
};

/* -k all: two workers take the kernels in the order below, each as it
 * comes free; a nested kernel starts from its special cases' fits
 * (matern from matern12/32/52, nn-full from nn), waited for when it
 * needs them: matern at once, nn-full only after its random starts
 * (lib/grf_fit.c's LATE_NEST), so its random starts run beside nn.
 * Every kernel comes after those it nests, so one worker alone never
 * waits.  rk is indexed by kind; done[] and next under lock. */
static const grf_kind all_order[GRF_NKINDS] = { GRF_NN, GRF_NN_FULL,
	GRF_SE, GRF_OU, GRF_M12, GRF_M32, GRF_M52, GRF_MATERN };

static struct {
	pthread_mutex_t lock;
	pthread_cond_t cond;
	int done[GRF_NKINDS];
	int next;                     /* the next of all_order to take */
	struct ranked *rk;
	const grf_data *d;
} fits = { PTHREAD_MUTEX_INITIALIZER, PTHREAD_COND_INITIALIZER, { 0 }, 0,
	NULL, NULL };

/* grf_fit_opts.nest_get: kind's fit once made (NULL if it failed) */
static const grf_fit *
fit_of(void *ctx, grf_kind kind)
{
	const grf_fit *f;

	(void)ctx;
	pthread_mutex_lock(&fits.lock);
	while (!fits.done[kind])
		pthread_cond_wait(&fits.cond, &fits.lock);
	f = fits.rk[kind].ok ? &fits.rk[kind].fit : NULL;
	pthread_mutex_unlock(&fits.lock);
	return f;
}

/* A worker of -k all: fits kernels of all_order until none is left,
 * with the options *arg (its share of the threads). */
static void *
fit_worker(void *arg)
{
	const grf_fit_opts *wo = arg;

	for (;;) {
		grf_fit_opts o = *wo;
		struct ranked *r;
		rq_err e;
		pthread_mutex_lock(&fits.lock);
		o.kind = fits.next < GRF_NKINDS ? all_order[fits.next++] :
		    GRF_NKINDS;
		pthread_mutex_unlock(&fits.lock);
		if (o.kind == GRF_NKINDS)
			return NULL;
		r = &fits.rk[o.kind];
		o.nnest = 0;
		o.nest_get = fit_of;
		r->kind = o.kind;
		r->ok = memory_refusal(fits.d, o.kind, &o, &e) == 0 &&
		    grf_fit_run(fits.d, &o, &r->fit, &e) == RQ_OK;
		if (!r->ok)
			snprintf(r->err, sizeof r->err, "%.255s", e.msg);
		pthread_mutex_lock(&fits.lock);
		fits.done[o.kind] = 1;
		pthread_cond_broadcast(&fits.cond);
		pthread_mutex_unlock(&fits.lock);
	}
}

static double
criterion(const grf_fit *f, int sel)
{
	return sel == 0 ? f->aic : sel == 1 ? f->bic : -2 * f->loo;
}

int
main(int argc, char **argv)
{
	static const struct option longopts[] = {
		{ "kernel", required_argument, NULL, 'k' },
		{ "mean", required_argument, NULL, OPT_MEAN },
		{ "nugget", required_argument, NULL, OPT_NUGGET },
		{ "restarts", required_argument, NULL, OPT_RESTARTS },
		{ "units", required_argument, NULL, OPT_UNITS },
		{ "select", required_argument, NULL, OPT_SELECT },
		{ "table", required_argument, NULL, OPT_TABLE },
		{ "strict", no_argument, NULL, OPT_STRICT },
		{ "path", required_argument, NULL, OPT_PATH },
		{ "profile", required_argument, NULL, OPT_PROFILE },
		{ "threads", required_argument, NULL, 'j' },
		CLI_COMMON_LONG,
		{ NULL, 0, NULL, 0 }
	};
	static const char *const sel_names[3] = { "aic", "bic", "loo" };
	cli_common cc = { .usage = usage };
	grf_fit_opts o = { .kind = GRF_SE, .mean = GRF_MEAN_ZERO,
		.path = GRF_PATH_AUTO, .est_nugget = 1, .restarts = 4,
		.profile = 1, .threads = 0 };
	const char *in_path = NULL, *table_path = NULL, *unit_name = "m";
	double unit_opt = 0, unit;
	int all = 0, sel = 1, strict = 0, c, i, nk = 0, best = -1;
	struct ranked rk[GRF_NKINDS];
	grf_data d;
	size_t *lines, merged, gnx, gny;
	grf_model m;
	rq_err e;
	FILE *in, *out;
	uint64_t u64;

	cli_init(argv);
	while ((c = getopt_long(argc, argv, "k:j:" CLI_COMMON_SHORT, longopts,
	    NULL)) != -1) {
		switch (c) {
		case 'j':
			if (cli_parse_u64(optarg, &u64) != 0 || u64 < 1 ||
			    u64 > GRF_FIT_MAXTHREADS)
				cli_opt_error(&cc, "-j: 1 .. %d threads, not '%s'",
				    GRF_FIT_MAXTHREADS, optarg);
			else
				o.threads = (int)u64;
			break;
		case 'k':
			if (strcmp(optarg, "all") == 0)
				all = 1;
			else if ((i = grf_kind_parse(optarg)) >= 0)
				o.kind = (grf_kind)i;
			else
				cli_opt_error(&cc, "-k: unknown kernel '%s' (se, ou, "
				    "exp, matern12, matern32, matern52, matern, nn, "
				    "nn-full, all)", optarg);
			break;
		case OPT_MEAN:
			if (strcmp(optarg, "zero") == 0)
				o.mean = GRF_MEAN_ZERO;
			else if (strcmp(optarg, "const") == 0)
				o.mean = GRF_MEAN_CONST;
			else if (strcmp(optarg, "linear") == 0)
				o.mean = GRF_MEAN_LINEAR;
			else
				cli_opt_error(&cc, "--mean: zero, const or linear, not "
				    "'%s'", optarg);
			break;
		case OPT_NUGGET:
			if (strcmp(optarg, "auto") == 0)
				o.est_nugget = 1;
			else if (cli_parse_double(optarg, &o.nugget) == 0 &&
			    o.nugget >= 0)
				o.est_nugget = 0;
			else
				cli_opt_error(&cc, "--nugget: auto or a variance >= 0, "
				    "not '%s'", optarg);
			break;
		case OPT_RESTARTS:
			if (cli_parse_u64(optarg, &u64) != 0 || u64 > 1000)
				cli_opt_error(&cc, "--restarts: 0 .. 1000, not '%s'",
				    optarg);
			else
				o.restarts = (int)u64;
			break;
		case OPT_UNITS:
			if (strcmp(optarg, "m") == 0)
				unit_opt = 1;
			else if (strcmp(optarg, "ft") == 0)
				unit_opt = FT;
			else
				cli_opt_error(&cc, "--units: m or ft, not '%s'", optarg);
			break;
		case OPT_SELECT:
			for (sel = 0; sel < 3 && strcmp(optarg, sel_names[sel]); sel++)
				;
			if (sel == 3)
				cli_opt_error(&cc, "--select: aic, bic or loo, not '%s'",
				    optarg);
			break;
		case OPT_TABLE:
			table_path = optarg;
			break;
		case OPT_STRICT:
			strict = 1;
			break;
		case OPT_PATH:
			if (strcmp(optarg, "auto") == 0)
				o.path = GRF_PATH_AUTO;
			else if (strcmp(optarg, "dense") == 0)
				o.path = GRF_PATH_DENSE;
			else if (strcmp(optarg, "kronecker") == 0)
				o.path = GRF_PATH_KRON;
			else
				cli_opt_error(&cc, "--path: auto, dense or kronecker, "
				    "not '%s'", optarg);
			break;
		case OPT_PROFILE:
			if (strcmp(optarg, "yes") == 0)
				o.profile = 1;
			else if (strcmp(optarg, "no") == 0)
				o.profile = 0;
			else
				cli_opt_error(&cc, "--profile: yes or no, not '%s'",
				    optarg);
			break;
		case '?':
			cc.nerr++;
			break;
		default:
			if (!cli_common_opt(&cc, c, optarg))
				cc.nerr++;
		}
	}
	if (argc - optind > 1)
		cli_opt_error(&cc, "at most one input file");
	else if (optind < argc)
		in_path = argv[optind];
	if (table_path && !all)
		cli_opt_error(&cc, "--table needs -k all");
	cli_check_usage(&cc);
	o.seed = cc.seed;
	if (cc.verbose)
		o.progress = progress;
	if (o.threads == 0) {
		long ncpu = sysconf(_SC_NPROCESSORS_ONLN);
		o.threads = ncpu < 1 ? 1 : ncpu > GRF_FIT_MAXTHREADS ?
		    GRF_FIT_MAXTHREADS : (int)ncpu;
	}

	in = cli_in_open(in_path);
	read_points(in, cli_in_name(in_path), unit_opt, &d, &lines, &unit, &e);
	if (in != stdin)
		fclose(in);
	if (unit != 1)
		unit_name = "ft";
	if (strict) {
		size_t a, b;
		if (grf_data_first_duplicate(&d, &a, &b) == 1)
			die("%s:%zu: duplicate location (also on line %zu); "
			    "without --strict duplicates are averaged",
			    cli_in_name(in_path), lines[b], lines[a]);
	}
	if (d.n >= BIG_PROBLEM && o.threads > 1 && !(grf_data_grid(&d, &gnx,
	    &gny) && (all || grf_kernel_separable(o.kind)))) {
		openblas_set_num_threads(o.threads);
		o.threads = 1;
	}
	merged = grf_data_merge_duplicates(&d);
	if (merged)
		warn("warning: %s: %zu points at repeated locations averaged",
		    cli_in_name(in_path), merged);
	free(lines);

	if (!all && memory_refusal(&d, o.kind, &o, &e) != 0)
		die_err(&e);
	if (all) {
		/* two workers (fit_worker) with two threads or more and memory
		 * for the two largest fits side by side (matern's and
		 * nn-full's parameters), on half the threads each; else one
		 * with them all (a fit's result does not depend on its thread
		 * count or on which worker made it: the same bytes) */
		grf_fit_opts wa = o, wb = o;
		pthread_t tb;
		/* the ranking needs the optima only: the profile intervals are
		 * computed for the selected kernel alone, below */
		wa.profile = wb.profile = 0;
		fits.rk = rk;
		fits.d = &d;
		wb.threads = o.threads / 2;
		wa.threads = o.threads - wb.threads;
		if (o.threads >= 2 && memory_need(&d, GRF_MATERN, &wa) +
		    memory_need(&d, GRF_NN_FULL, &wb) <= memory_have()) {
			if (pthread_create(&tb, NULL, fit_worker, &wb) != 0)
				die("cannot start a thread");
			fit_worker(&wa);
			pthread_join(tb, NULL);
		} else {
			wa.threads = o.threads;
			fit_worker(&wa);
		}
		for (nk = 0; nk < GRF_NKINDS; nk++)
			if (rk[nk].ok && (best < 0 || criterion(&rk[nk].fit, sel) <
			    criterion(&rk[best].fit, sel)))
				best = nk;
		if (best < 0)
			die("no kernel could be fitted: %s", rk[0].err);
		if (o.profile && grf_fit_profiles(&d, &o, &rk[best].fit, &e) !=
		    RQ_OK)
			die_err(&e);
	} else {
		rk[0].kind = o.kind;
		if (grf_fit_run(&d, &o, &rk[0].fit, &e) != RQ_OK)
			die_err(&e);
		rk[0].ok = 1;
		best = 0;
		nk = 1;
	}
	if (all) {
		FILE *t = table_path ? cli_out_open(table_path) : NULL;
		int order[GRF_NKINDS], a, b;
		double cb = criterion(&rk[best].fit, sel);
		for (a = 0; a < nk; a++)
			order[a] = a;
		for (a = 1; a < nk; a++)      /* insertion sort by criterion */
			for (b = a; b > 0; b--) {
				const struct ranked *p = &rk[order[b - 1]], *q =
				    &rk[order[b]];
				double cp = p->ok ? criterion(&p->fit, sel) : INFINITY;
				double cq = q->ok ? criterion(&q->fit, sel) : INFINITY;
				if (cp <= cq)
					break;
				c = order[b];
				order[b] = order[b - 1];
				order[b - 1] = c;
			}
		fprintf(stderr, "%s: %-9s %14s %4s %14s %14s %14s %10s\n",
		    cli_prog(), "kernel", "loglik", "k", "aic", "bic", "loo",
		    sel == 2 ? "d(-2loo)" : sel ? "dbic" : "daic");
		if (t)
			fprintf(t, "rank,kernel,loglik,n_params,aic,bic,loo,delta_%s"
			    "\n", sel_names[sel]);
		for (a = 0; a < nk; a++) {
			const struct ranked *p = &rk[order[a]];
			if (!p->ok) {
				fprintf(stderr, "%s: %-9s failed: %s\n", cli_prog(),
				    grf_kind_name(p->kind), p->err);
				continue;
			}
			fprintf(stderr, "%s: %-9s %14.6f %4d %14.4f %14.4f %14.6f "
			    "%10.4f\n", cli_prog(), grf_kind_name(p->kind),
			    p->fit.loglik, p->fit.kparams, p->fit.aic, p->fit.bic,
			    p->fit.loo, criterion(&p->fit, sel) - cb);
			if (t) {
				double row[5] = { p->fit.loglik, p->fit.aic, p->fit.bic,
					p->fit.loo, criterion(&p->fit, sel) - cb };
				char buf[5][40];
				for (b = 0; b < 5; b++)
					csvio_fmt_double(buf[b], row[b]);
				fprintf(t, "%d,%s,%s,%d,%s,%s,%s,%s\n", a + 1,
				    grf_kind_name(p->kind), buf[0], p->fit.kparams,
				    buf[1], buf[2], buf[3], buf[4]);
			}
		}
		if (t)
			cli_out_close(t);
	}
	{
		grf_fit *f = &rk[best].fit;
		if (f->warnings[0]) {
			char *w = f->warnings, *s;
			while ((s = strstr(w, "; ")) != NULL) {
				*s = '\0';
				warn("warning: %s: %s", grf_kind_name(f->kind), w);
				*s = ';';
				w = s + 2;
			}
			warn("warning: %s: %s", grf_kind_name(f->kind), w);
		}
		if (grf_fit_model(f, &d, &m, &e) != RQ_OK)
			die_err(&e);
		kv_set(&m.meta, "program", "grf-fit " RQ_VERSION, NULL);
		if (all)
			kv_setf(&m.meta, NULL, "selected_by", "%s among %d kernels",
			    sel_names[sel], nk);
		if (unit != 1)
			kv_set(&m.meta, "input_units", unit_name, NULL);
		if (grf_fit_report(f, &o, unit, unit_name, &m.meta, &e) != RQ_OK)
			die_err(&e);
		cli_progress(&cc, "%s: log L %.10g, aic %.6g, bic %.6g, loo %.6g",
		    grf_kind_name(f->kind), f->loglik, f->aic, f->bic, f->loo);
	}
	out = cli_out_open(cc.out_path);
	if (grf_model_write(out, &m, &e) != RQ_OK)
		die_err(&e);
	cli_out_close(out);
	grf_model_free(&m);
	free(d.x);
	free(d.y);
	cli_finish();
}
