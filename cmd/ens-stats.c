/*
 * ens-stats — statistics of an ensemble of runs: pointwise bands per time
 * step (mean, std, quantiles, confidence and prediction intervals,
 * simultaneous envelope), whole-run coverage, per-run metrics (extremes,
 * RMS, rainflow damage, ISO 2631-1 weighted RMS and VDV) and their
 * distribution; mergeable exact states for studies fanned out over
 * machines.
 */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>

#include "cli.h"
#include "ens.h"
#include "ens_state.h"

enum {
	OPT_LEVEL = CLI_OPT_FIRST_PRIVATE, OPT_LONG, OPT_ENVELOPE,
	OPT_RESAMPLE, OPT_PER_RUN, OPT_SUMMARY, OPT_RAINFLOW, OPT_ISO,
	OPT_THRESHOLD, OPT_STATE, OPT_MERGE, OPT_MAX_OPEN, OPT_PAIRED
};

/* descriptors kept free besides the run files: stdio, outputs, spool */
#define FD_RESERVE 16
#define MAX_LIST 4096
#define MAX_ISO 256

static void
usage(FILE *fp)
{
	fputs("usage: ens-stats [-c PATTERN] [-q P,...] [--level L] [--long] "
	    "[--envelope]\n"
	    "                 [--resample] [--paired] [--per-run FILE] "
	    "[--summary FILE]\n"
	    "                 [--rainflow m=M,neq=N[,gate=G]] "
	    "[--iso2631 CHANNEL[=wk|wd],...]\n"
	    "                 [--threshold METRIC=VALUE] [--max-open N] "
	    "[-o FILE] [-v] [-@] FILE...\n"
	    "       ens-stats --state FILE [-c PATTERN] [--resample] [--paired] "
	    "[-@] FILE...\n"
	    "       ens-stats --merge [options as above] STATE...\n"
	    "Statistics of an ensemble of runs (CSV t,<channel>...), step by "
	    "step across the runs.\n"
	    "  -c PATTERN     channels to use: globs, comma-separated "
	    "(default all but t)\n"
	    "  -q P,...       quantile probabilities (default "
	    "0.025,0.5,0.975; none: no quantiles)\n"
	    "  --level L      level of the CI, PI and envelope (default 0.95)\n"
	    "  --long         rows t,channel,stat... instead of "
	    "<channel>_<stat> columns\n"
	    "  --envelope     add the simultaneous band env_lo, env_hi\n"
	    "  --resample     interpolate runs onto the first run's times\n"
	    "  --paired       the inputs are runs A_0.. then as many B_0..: the "
	    "statistics\n"
	    "                 of the differences A_k - B_k (common random "
	    "numbers)\n"
	    "  --per-run FILE write the metrics of each run to FILE\n"
	    "  --summary FILE write the distribution of each metric across "
	    "runs to FILE\n"
	    "  --rainflow m=M,neq=N[,gate=G]  rainflow damage (Basquin slope M,"
	    " N cycles)\n"
	    "  --iso2631 CHANNEL[=wk|wd],...  acceleration channels: ISO "
	    "2631-1 weighting\n"
	    "  --threshold METRIC=VALUE       P(metric > VALUE) in the summary"
	    " (repeatable)\n"
	    "  --state FILE   write the exact state of this batch (no tables)\n"
	    "  --merge        the inputs are state files: combine them\n"
	    "  --max-open N   run files open at once (default: the descriptor "
	    "limit)\n"
	    "  -@             read more input names from standard input, one a "
	    "line\n"
	    "  -o FILE        write the band table to FILE atomically (default "
	    "standard output)\n"
	    "  -v             report progress and the coverage on standard "
	    "error\n"
	    "  -h, --help     this text;  --version  the version\n", fp);
}

/* Splits s at commas into list (pointers into s, which is modified). */
static size_t
split(char *s, char **list, size_t max)
{
	size_t n = 0;
	char *p;

	for (p = s; n < max; p++) {
		list[n++] = p;
		if (!(p = strchr(p, ',')))
			break;
		*p = '\0';
	}
	return n;
}

static void
parse_rainflow(cli_common *cc, char *arg, ens_opts *o)
{
	char *item[8];
	size_t i, n = split(arg, item, 8);
	int have_m = 0, have_n = 0;

	o->rainflow = 1;
	o->rf_gate = 0;
	for (i = 0; i < n; i++) {
		char *eq = strchr(item[i], '=');
		double v;
		if (!eq || cli_parse_double(eq + 1, &v) != 0) {
			cli_opt_error(cc, "--rainflow: expected key=number, not "
			    "'%s'", item[i]);
			continue;
		}
		*eq = '\0';
		if (strcmp(item[i], "m") == 0 && v > 0)
			o->rf_m = v, have_m = 1;
		else if (strcmp(item[i], "neq") == 0 && v > 0)
			o->rf_neq = v, have_n = 1;
		else if (strcmp(item[i], "gate") == 0 && v >= 0)
			o->rf_gate = v;
		else
			cli_opt_error(cc, "--rainflow: '%s=%g': keys are m > 0, "
			    "neq > 0, gate >= 0", item[i], v);
	}
	if (!have_m || !have_n)
		cli_opt_error(cc, "--rainflow: give m=SLOPE and neq=CYCLES");
}

int
main(int argc, char **argv)
{
	static const struct option longopts[] = {
		{ "channels", required_argument, NULL, 'c' },
		{ "quantiles", required_argument, NULL, 'q' },
		{ "level", required_argument, NULL, OPT_LEVEL },
		{ "long", no_argument, NULL, OPT_LONG },
		{ "envelope", no_argument, NULL, OPT_ENVELOPE },
		{ "resample", no_argument, NULL, OPT_RESAMPLE },
		{ "per-run", required_argument, NULL, OPT_PER_RUN },
		{ "summary", required_argument, NULL, OPT_SUMMARY },
		{ "rainflow", required_argument, NULL, OPT_RAINFLOW },
		{ "iso2631", required_argument, NULL, OPT_ISO },
		{ "threshold", required_argument, NULL, OPT_THRESHOLD },
		{ "state", required_argument, NULL, OPT_STATE },
		{ "merge", no_argument, NULL, OPT_MERGE },
		{ "max-open", required_argument, NULL, OPT_MAX_OPEN },
		{ "paired", no_argument, NULL, OPT_PAIRED },
		CLI_COMMON_LONG,
		{ NULL, 0, NULL, 0 }
	};
	static char *pat[MAX_LIST];
	static ens_iso_spec iso[MAX_ISO];
	static ens_threshold thr[MAX_LIST];
	static double q[ENS_MAX_Q];
	cli_common cc = { .usage = usage };
	ens_opts o = { 0 };
	ens_runs_opts ro = { 0 };
	const char *per_run = NULL, *summary = NULL, *state = NULL;
	char **files = NULL, *line = NULL;
	size_t nfiles = 0, cap = 0, linecap = 0, npat = 0, niso = 0, nthr = 0;
	size_t nq = 3, i;
	int c, merge = 0, names_stdin = 0, q_given = 0, paired = 0;
	uint64_t max_open = 0;
	ens_runs *rs = NULL;
	ens_merge *mg = NULL;
	ens_paired *pr = NULL;
	ens_report rep;
	ens_src src;
	struct rlimit rl;
	rq_err e;

	q[0] = 0.025;
	q[1] = 0.5;
	q[2] = 0.975;
	o.level = 0.95;
	cli_init(argv);
	while ((c = getopt_long(argc, argv, "c:q:@" CLI_COMMON_SHORT, longopts,
	    NULL)) != -1) {
		char *item[ENS_MAX_Q + 1], *isos[MAX_ISO], *eq;
		size_t n;
		switch (c) {
		case 'c':
			npat += split(optarg, pat + npat, MAX_LIST - npat);
			break;
		case 'q':
			q_given = 1;
			if (strcmp(optarg, "none") == 0) {
				nq = 0;
				break;
			}
			n = split(optarg, item, ENS_MAX_Q + 1);
			if (n > ENS_MAX_Q)
				cli_opt_error(&cc, "-q: at most %d quantiles",
				    ENS_MAX_Q);
			for (nq = 0; nq < n && nq < ENS_MAX_Q; nq++)
				if (cli_parse_double(item[nq], &q[nq]) != 0 ||
				    q[nq] < 0 || q[nq] > 1)
					cli_opt_error(&cc, "-q: '%s' is not a "
					    "probability in [0, 1]", item[nq]);
			break;
		case OPT_LEVEL:
			if (cli_parse_double(optarg, &o.level) != 0 ||
			    !(o.level > 0 && o.level < 1))
				cli_opt_error(&cc, "--level: expected a number in "
				    "(0, 1), not '%s'", optarg);
			break;
		case OPT_LONG:
			o.long_layout = 1;
			break;
		case OPT_ENVELOPE:
			o.envelope = 1;
			break;
		case OPT_RESAMPLE:
			ro.resample = 1;
			break;
		case OPT_PER_RUN:
			per_run = optarg;
			break;
		case OPT_SUMMARY:
			summary = optarg;
			break;
		case OPT_RAINFLOW:
			parse_rainflow(&cc, optarg, &o);
			break;
		case OPT_ISO:
			n = split(optarg, isos, MAX_ISO);
			for (i = 0; i < n && niso < MAX_ISO; i++) {
				char *s = isos[i];
				iso[niso].w = ENS_ISO_WK;
				if ((eq = strchr(s, '='))) {
					*eq = '\0';
					if (strcmp(eq + 1, "wd") == 0 ||
					    strcmp(eq + 1, "Wd") == 0)
						iso[niso].w = ENS_ISO_WD;
					else if (strcmp(eq + 1, "wk") != 0 &&
					    strcmp(eq + 1, "Wk") != 0)
						cli_opt_error(&cc, "--iso2631: '%s': the "
						    "weighting is wk or wd", eq + 1);
				}
				if (!(iso[niso].pat = strdup(s)))
					die("out of memory");
				niso++;
			}
			break;
		case OPT_THRESHOLD:
			if (nthr == MAX_LIST || !(eq = strrchr(optarg, '=')) ||
			    eq == optarg || cli_parse_double(eq + 1,
			    &thr[nthr].value) != 0) {
				cli_opt_error(&cc, "--threshold: expected "
				    "METRIC=VALUE, not '%s'", optarg);
				break;
			}
			*eq = '\0';
			thr[nthr++].metric = optarg;
			break;
		case OPT_STATE:
			state = optarg;
			break;
		case OPT_MERGE:
			merge = 1;
			break;
		case OPT_PAIRED:
			paired = 1;
			break;
		case OPT_MAX_OPEN:
			if (cli_parse_u64(optarg, &max_open) != 0 || max_open < 1)
				cli_opt_error(&cc, "--max-open: expected a count "
				    ">= 1, not '%s'", optarg);
			break;
		case '@':
			names_stdin = 1;
			break;
		case '?':
			cc.nerr++;
			break;
		default:
			if (!cli_common_opt(&cc, c, optarg))
				cc.nerr++;
		}
	}
	if (state && (per_run || summary || o.envelope || o.long_layout ||
	    q_given || o.rainflow || niso || nthr || cc.out_path))
		cli_opt_error(&cc, "--state writes the state only: the table "
		    "options belong to the --merge that reads it");
	if (merge && paired)
		cli_opt_error(&cc, "--paired pairs run files: give the runs "
		    "(--state of the pairs, then --merge of those states)");
	if (merge && (npat || ro.resample || max_open))
		cli_opt_error(&cc, "--merge reads the channels and times of the "
		    "states: -c, --resample and --max-open do not apply");
	cli_check_usage(&cc);

	/* the inputs: arguments, then names on standard input */
	for (i = (size_t)optind; i < (size_t)argc || names_stdin; i++) {
		char *name;
		if (i < (size_t)argc) {
			name = argv[i];
		} else {
			ssize_t len = getline(&line, &linecap, stdin);
			if (len < 0) {
				if (ferror(stdin))
					die("<stdin>: read error:");
				break;
			}
			while (len > 0 && (line[len - 1] == '\n' ||
			    line[len - 1] == '\r'))
				line[--len] = '\0';
			if (len == 0)
				continue;
			if (!(name = strdup(line)))
				die("out of memory");
		}
		if (nfiles == cap) {
			cap = cap ? 2 * cap : 64;
			if (!(files = realloc(files, cap * sizeof *files)))
				die("out of memory");
		}
		files[nfiles++] = name;
	}
	free(line);
	if (nfiles == 0)
		cli_usage_error("no input files (give FILE... or -@)");
	if (names_stdin)
		for (i = 0; i < nfiles; i++)
			if (strcmp(files[i], "-") == 0)
				cli_usage_error("-@ reads names from standard input; "
				    "'-' cannot be a run then");

	if (merge) {
		if (ens_merge_open(&mg, (const char *const *)files, nfiles, &e) !=
		    RQ_OK)
			die_err(&e);
		ens_merge_src(mg, &src);
	} else {
		if (!max_open && getrlimit(RLIMIT_NOFILE, &rl) == 0 &&
		    rl.rlim_cur != RLIM_INFINITY)
			max_open = rl.rlim_cur > FD_RESERVE + 1 ?
			    rl.rlim_cur - FD_RESERVE : 1;
		ro.pat = (const char *const *)pat;
		ro.npat = npat;
		ro.max_open = (size_t)max_open;
		if (ens_runs_open(&rs, (const char *const *)files, nfiles, &ro,
		    &e) != RQ_OK)
			die_err(&e);
		ens_runs_src(rs, &src);
		if (paired) {
			if (nfiles % 2 != 0)
				cli_usage_error("--paired: %zu runs are not two sets "
				    "of the same size", nfiles);
			if (ens_paired_open(&pr, &src, &e) != RQ_OK)
				die_err(&e);
			ens_paired_src(pr, &src);
		}
	}
	cli_progress(&cc, "%zu runs, %zu channels%s", src.nruns, src.nchan,
	    !merge && max_open && nfiles > max_open ? "; more runs than "
	    "--max-open: reading in chunks, reopening files" : "");

	if (state) {
		FILE *out = cli_out_open(state);
		size_t steps;
		cli_refuse_binary_tty(out);
		if (ens_state_write(&src, out, state, &steps, &e) != RQ_OK)
			die_err(&e);
		cli_out_close(out);
		cli_progress(&cc, "%s: %zu runs x %zu steps x %zu channels",
		    state, src.nruns, steps, src.nchan);
	} else {
		char prog[64];
		snprintf(prog, sizeof prog, "%s %s", cli_prog(), RQ_VERSION);
		o.q = q;
		o.nq = nq;
		o.iso = iso;
		o.niso = niso;
		o.thr = thr;
		o.nthr = nthr;
		o.program = prog;
		o.bands = cli_out_open(cc.out_path);
		o.per_run = per_run ? cli_out_open(per_run) : NULL;
		o.summary = summary ? cli_out_open(summary) : NULL;
		if (ens_compute(&src, &o, &rep, &e) != RQ_OK)
			die_err(&e);
		if (o.summary)
			cli_out_close(o.summary);
		if (o.per_run)
			cli_out_close(o.per_run);
		cli_out_close(o.bands);
		cli_progress(&cc, "%zu runs x %zu steps x %zu channels%s",
		    rep.nruns, rep.steps, rep.nchan, rs && ens_runs_reopens(rs) ?
		    " (files reopened for chunks)" : "");
		for (i = 0; i < rep.nchan; i++)
			if (o.envelope)
				cli_progress(&cc, "%s: runs inside at every step: "
				    "quantile band %.3g, prediction interval %.3g, "
				    "envelope (k = %.4g) %.3g", src.chan[i],
				    rep.inside_q[i], rep.inside_pi[i], rep.env_k[i],
				    rep.inside_env[i]);
			else
				cli_progress(&cc, "%s: runs inside at every step: "
				    "quantile band %.3g, prediction interval %.3g",
				    src.chan[i], rep.inside_q[i], rep.inside_pi[i]);
		ens_report_free(&rep);
	}
	ens_paired_free(pr);
	ens_runs_free(rs);
	ens_merge_free(mg);
	for (i = 0; i < niso; i++)
		free((char *)iso[i].pat);
	for (i = (size_t)(argc - optind); i < nfiles; i++)
		free(files[i]);
	free(files);
	cli_finish();
}
