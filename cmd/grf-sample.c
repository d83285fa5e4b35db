/*
 * grf-sample — realizations of the posterior of a grf-model's Gaussian
 * random field on a grid (or its mean and standard deviation), as an
 * rgrd stream with one frame per realization.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "grf_model.h"
#include "grf_sample.h"
#include "rgrd.h"

enum {
	OPT_INDEX = CLI_OPT_FIRST_PRIVATE, OPT_PRIOR, OPT_MEAN, OPT_STD,
	OPT_METHOD, OPT_NOISE, OPT_APPROX, OPT_MAXMEM
};

/* Nodes along an axis from lo to hi at step d: hi is a node when it is
 * within this fraction of a cell of one (as road-to-rgr -R/-I). */
#define SNAP_CELLS 1e-6
#define MAX_THREADS 256

static void
usage(FILE *fp)
{
	fputs("usage: grf-sample -m MODEL -R xmin/xmax/ymin/ymax -I dx[/dy] "
	    "[-n N] [--index I]\n"
	    "                  [-s SEED] [--prior] [--mean] [--std] "
	    "[--with-noise]\n"
	    "                  [--method auto|dense|fft|stream] [--approx] "
	    "[--max-mem SIZE]\n"
	    "                  [-j THREADS] [-o FILE] [-v]\n"
	    "Writes N realizations of the posterior of the model's GRF given "
	    "its data on the\ngrid as an rgrd stream, frame k carrying "
	    "realization index I + k.\nThe data may lie anywhere, on the "
	    "grid lattice or off it (-v: the method and\nany error bound).\n"
	    "  -m MODEL       grf-model file (- or absent: standard input)\n"
	    "  -R x0/x1/y0/y1 the grid's region, m;  -I dx[/dy] its spacing\n"
	    "  -n N           realizations (default 1);  --index I  the first "
	    "(default 0)\n"
	    "  --prior        ignore the model's data\n"
	    "  --mean, --std  the posterior mean / pointwise standard "
	    "deviation instead\n"
	    "  --with-noise   draws of y = z + measurement noise (nugget)\n"
	    "  --method M     auto (default), dense, fft or stream\n"
	    "  --approx       fft: accept a clipped circulant embedding\n"
	    "  --max-mem SIZE refuse plans needing more (bytes, or with "
	    "K/M/G; default: RAM)\n"
	    "  -j THREADS     realizations computed at a time, and threads of the\n"
	    "                 lattice kriging's set-up (default 1)\n"
	    "  -s SEED        master seed (default 0)\n"
	    "  -o FILE        write FILE atomically (default standard output)\n"
	    "  -v             say which method and why, and the timing\n"
	    "  -h, --help     this text;  --version  the version\n", fp);
}

static size_t
node_count(double lo, double hi, double d)
{
	return (size_t)floor((hi - lo) / d + SNAP_CELLS) + 1;
}

/* SIZE: a number of bytes with an optional K, M or G (binary). */
static int
parse_size(const char *s, double *v)
{
	char *end;
	double x = strtod(s, &end), mul = 1;

	if (end == s || !(x > 0) || !isfinite(x))
		return -1;
	if (*end == 'K' || *end == 'k')
		mul = 1024.0, end++;
	else if (*end == 'M')
		mul = 1024.0 * 1024, end++;
	else if (*end == 'G')
		mul = 1024.0 * 1024 * 1024, end++;
	if (*end)
		return -1;
	*v = x * mul;
	return 0;
}

typedef struct out_ctx {
	rgrd_writer *w;
	rgrd_info info;
	kv_list *meta;
	uint64_t index0;
	size_t nx;
	FILE *fp;
	const char *name;
} out_ctx;

static int
put_slice(void *arg, size_t k, size_t ix, const float *slice, rq_err *e)
{
	out_ctx *c = arg;
	int rc;

	if (ix == 0) {
		c->info.index = c->index0 + k;
		if ((rc = kv_setf(c->meta, e, "index", "%llu",
		    (unsigned long long)c->info.index)) ||
		    (rc = rgrd_writer_begin(c->w, &c->info, "z", c->meta, e)))
			return rc;
	}
	if ((rc = rgrd_writer_slice(c->w, slice, e)))
		return rc;
	if (ix + 1 == c->nx) {
		if ((rc = rgrd_writer_end(c->w, e)))
			return rc;
		cli_check_write(c->fp, c->name);
	}
	return RQ_OK;
}

int
main(int argc, char **argv)
{
	static const struct option longopts[] = {
		{ "model", required_argument, NULL, 'm' },
		{ "region", required_argument, NULL, 'R' },
		{ "increment", required_argument, NULL, 'I' },
		{ "count", required_argument, NULL, 'n' },
		{ "index", required_argument, NULL, OPT_INDEX },
		{ "prior", no_argument, NULL, OPT_PRIOR },
		{ "mean", no_argument, NULL, OPT_MEAN },
		{ "std", no_argument, NULL, OPT_STD },
		{ "with-noise", no_argument, NULL, OPT_NOISE },
		{ "method", required_argument, NULL, OPT_METHOD },
		{ "approx", no_argument, NULL, OPT_APPROX },
		{ "max-mem", required_argument, NULL, OPT_MAXMEM },
		{ "threads", required_argument, NULL, 'j' },
		CLI_COMMON_LONG,
		{ NULL, 0, NULL, 0 }
	};
	cli_common cc = { .usage = usage };
	grf_sample_opts so = { .method = GRF_METHOD_AUTO, .threads = 1 };
	const char *model_path = NULL, *oname;
	double region[4], dx = 0, dy = 0, t0, t1;
	int c, rc, has_region = 0, want_mean = 0, want_std = 0;
	uint64_t count = 1, index0 = 0, u;
	grf_grid g;
	grf_model m;
	grf_sampler *s;
	rgrd_writer *w;
	kv_list meta = { 0 };
	FILE *in, *out;
	rq_err e;
	char digest[32];

	cli_init(argv);
	while ((c = getopt_long(argc, argv, "m:R:I:n:j:" CLI_COMMON_SHORT,
	    longopts, NULL)) != -1) {
		switch (c) {
		case 'm':
			model_path = optarg;
			break;
		case 'R':
			cli_opt_region(&cc, optarg, region);
			has_region = 1;
			break;
		case 'I':
			cli_opt_increment(&cc, optarg, &dx, &dy);
			break;
		case 'n':
			if (cli_parse_u64(optarg, &count) != 0 || count < 1)
				cli_opt_error(&cc, "-n: expected a positive "
				    "number of realizations, not '%s'", optarg);
			break;
		case OPT_INDEX:
			if (cli_parse_u64(optarg, &index0) != 0)
				cli_opt_error(&cc, "--index: expected an integer "
				    ">= 0, not '%s'", optarg);
			break;
		case 'j':
			if (cli_parse_u64(optarg, &u) != 0 || u < 1 ||
			    u > MAX_THREADS)
				cli_opt_error(&cc, "-j: expected 1..%d threads, "
				    "not '%s'", MAX_THREADS, optarg);
			else
				so.threads = (int)u;
			break;
		case OPT_PRIOR:
			so.prior = 1;
			break;
		case OPT_MEAN:
			want_mean = 1;
			break;
		case OPT_STD:
			want_std = 1;
			break;
		case OPT_NOISE:
			so.with_noise = 1;
			break;
		case OPT_APPROX:
			so.approx = 1;
			break;
		case OPT_METHOD:
			if ((rc = grf_method_parse(optarg)) < 0)
				cli_opt_error(&cc, "--method: expected auto, "
				    "dense, fft or stream, not '%s'", optarg);
			else
				so.method = (grf_method)rc;
			break;
		case OPT_MAXMEM:
			if (parse_size(optarg, &so.max_mem) != 0)
				cli_opt_error(&cc, "--max-mem: expected a size "
				    "such as 2G, 512M or 1e9, not '%s'", optarg);
			break;
		case '?':
			cc.nerr++;
			break;
		default:
			if (!cli_common_opt(&cc, c, optarg))
				cc.nerr++;
		}
	}
	if (optind < argc)
		cli_opt_error(&cc, "unexpected argument '%s' (the model is "
		    "given with -m)", argv[optind]);
	if (!has_region)
		cli_opt_error(&cc, "-R xmin/xmax/ymin/ymax is required");
	if (!(dx > 0))
		cli_opt_error(&cc, "-I dx[/dy] is required");
	if (count + index0 < index0)
		cli_opt_error(&cc, "--index + -n overflows");
	cli_check_usage(&cc);
	if (so.max_mem == 0) {
		long pages = sysconf(_SC_PHYS_PAGES), psz = sysconf(_SC_PAGESIZE);
		if (pages > 0 && psz > 0)
			so.max_mem = (double)pages * (double)psz;
	}
	so.draws = !(want_mean || want_std);

	g.x0 = region[0];
	g.y0 = region[2];
	g.dx = dx;
	g.dy = dy;
	g.nx = node_count(region[0], region[1], dx);
	g.ny = node_count(region[2], region[3], dy);
	if ((double)g.ny > RGRD_MAX_NY)
		cli_usage_error("-R/-I: %zu lateral nodes, more than rgrd's "
		    "%u", g.ny, RGRD_MAX_NY);

	in = cli_in_open(model_path);
	if (grf_model_read(in, cli_in_name(model_path), &m, &e) != RQ_OK)
		die_err(&e);
	if (in != stdin)
		fclose(in);

	t0 = cli_now();
	if (grf_sampler_new(&s, &m, &g, &so, &e) != RQ_OK)
		die_err(&e);   /* a method that does not apply: exit 2 */
	t1 = cli_now();
	cli_progress(&cc, "%s: %zu x %zu nodes, %s kernel, %zu data%s; "
	    "method %s (%s); set-up %.3f s, about %.0f MiB",
	    cli_in_name(model_path), g.nx, g.ny, grf_kind_name(m.kind),
	    so.prior ? (size_t)0 : m.data.n, so.prior ? " (prior)" : "",
	    grf_method_name(grf_sampler_method(s)), grf_sampler_reason(s),
	    t1 - t0, grf_sampler_mem(s) / (1024.0 * 1024.0));

	snprintf(digest, sizeof digest, "%016llx",
	    (unsigned long long)grf_model_digest(&m));
	if (kv_set(&meta, "program", "grf-sample " RQ_VERSION, &e) ||
	    kv_set(&meta, "kernel", grf_kind_name(m.kind), &e) ||
	    kv_set(&meta, "model_digest", digest, &e) ||
	    kv_setf(&meta, &e, "seed", "%llu", (unsigned long long)cc.seed) ||
	    kv_set(&meta, "content", want_mean || want_std ? (want_mean &&
	    want_std ? "posterior mean, standard deviation" : want_mean ?
	    "posterior mean" : "posterior standard deviation") :
	    so.prior ? "prior draw" : "posterior draw", &e) ||
	    kv_set(&meta, "with_noise", so.with_noise ? "yes" : "no", &e) ||
	    grf_sampler_meta(s, &meta, &e))
		die_err(&e);

	oname = cc.out_path ? cc.out_path : "<stdout>";
	out = cli_out_open(cc.out_path);
	cli_refuse_binary_tty(out);
	if (rgrd_writer_new(&w, out, oname, 0, &e) != RQ_OK)
		die_err(&e);
	{
		rgrd_info info = { .nx = g.nx, .ny = (uint32_t)g.ny,
			.nlayers = 1, .x0 = g.x0, .y0 = g.y0, .dx = g.dx,
			.dy = g.dy, .index = index0, .seed = cc.seed };
		if (want_mean || want_std) {
			size_t N = g.nx * g.ny, ix, j;
			double *mu = want_mean ? malloc(N * sizeof *mu) : NULL;
			double *sd = want_std ? malloc(N * sizeof *sd) : NULL;
			float *slice;
			info.nlayers = (uint32_t)(want_mean + want_std);
			slice = malloc(info.nlayers * g.ny * sizeof *slice);
			if ((want_mean && !mu) || (want_std && !sd) || !slice)
				die("out of memory for %zu nodes", N);
			if ((mu && grf_sampler_mean(s, mu, &e)) ||
			    (sd && grf_sampler_std(s, sd, &e)))
				die_err(&e);
			if (kv_setf(&meta, &e, "index", "%llu",
			    (unsigned long long)index0) ||
			    rgrd_writer_begin(w, &info, want_mean && want_std ?
			    "z,std" : "z", &meta, &e))
				die_err(&e);
			for (ix = 0; ix < g.nx; ix++) {
				float *p = slice;
				for (j = 0; mu && j < g.ny; j++)
					*p++ = (float)mu[ix * g.ny + j];
				for (j = 0; sd && j < g.ny; j++)
					*p++ = (float)sd[ix * g.ny + j];
				if (rgrd_writer_slice(w, slice, &e))
					die_err(&e);
			}
			if (rgrd_writer_end(w, &e))
				die_err(&e);
			free(mu);
			free(sd);
			free(slice);
		} else {
			out_ctx oc = { .w = w, .info = info, .meta = &meta,
				.index0 = index0, .nx = g.nx, .fp = out,
				.name = oname };
			if (grf_sample_run(s, cc.seed, index0, (size_t)count,
			    so.threads, put_slice, &oc, &e) != RQ_OK)
				die_err(&e);
		}
	}
	cli_progress(&cc, "%llu frame(s) of %zu x %zu nodes in %.3f s "
	    "(%.3g nodes/s after set-up) -> %s", want_mean || want_std ? 1ULL :
	    (unsigned long long)count, g.nx, g.ny, cli_now() - t0,
	    (double)(want_mean || want_std ? 1 : count) * (double)g.nx *
	    (double)g.ny / (cli_now() - t1), oname);
	rgrd_writer_free(w);
	cli_out_close(out);
	grf_sampler_free(s);
	kv_free(&meta);
	grf_model_free(&m);
	cli_finish();
}
