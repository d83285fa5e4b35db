/*
 * ens.h — ens-stats' computation: from an ensemble source (run files in
 * lockstep, or merged states) to the pointwise band table, the whole-run
 * coverage of the bands, the simultaneous envelope, the per-run metrics
 * and their distribution across runs.
 *
 * Everything is computed from the values themselves, per time step, in
 * run order, by the same code whatever the source: a merge of states
 * gives the same bytes as one run over all the files.  Memory is
 * O(runs x channels) (plus the rainflow residues); with the envelope the
 * band rows are spooled to a temporary file, because its half-width is
 * known only at the end.
 *
 * Tables (ens-stats(1) documents every column):
 *   bands    t, then per channel n, mean, std, min, max, the quantiles,
 *            ci_mean_lo/hi, pi_lo/hi [, env_lo/hi]; wide
 *            (<channel>_<stat>) or long (t, channel, <stat>...), with the
 *            whole-run coverage as trailing `# key = value` lines;
 *   per-run  run, file, then <channel>_<metric> for every metric;
 *   summary  one row per metric: its distribution across runs, and
 *            P(metric > threshold) where a threshold is given.
 */
#ifndef RQ_ENS_H
#define RQ_ENS_H

#include <stdio.h>

#include "ens_iso2631.h"
#include "ens_run.h"
#include "ens_stat.h"
#include "err.h"

typedef struct ens_iso_spec {
	const char *pat;  /* channel glob */
	ens_iso_w w;
} ens_iso_spec;

typedef struct ens_threshold {
	const char *metric; /* <channel>_<metric> */
	double value;
} ens_threshold;

typedef struct ens_opts {
	const double *q;     /* quantile probabilities */
	size_t nq;
	double level;        /* CI, PI, envelope, exceedance interval */
	int long_layout;
	int envelope;
	int rainflow;        /* rainflow on the load channels */
	double rf_m, rf_neq, rf_gate;
	const ens_iso_spec *iso; /* acceleration channels (ISO 2631-1) */
	size_t niso;
	const ens_threshold *thr;
	size_t nthr;
	FILE *bands;         /* the band table (required) */
	FILE *per_run;       /* per-run metrics, or NULL */
	FILE *summary;       /* metric distribution, or NULL */
	const char *program; /* "ens-stats <version>", for the metadata */
	/* progress, every ENS_PROGRESS_STEPS steps (may be NULL) */
	void (*progress)(void *ctx, size_t step);
	void *progress_ctx;
} ens_opts;

#define ENS_PROGRESS_STEPS 100000

/* What ens_compute found, for -v (arrays of nchan; NaN where not
 * computed).  Free with ens_report_free. */
typedef struct ens_report {
	size_t nruns, nchan, steps;
	double *inside_q, *inside_pi, *inside_env, *env_k;
	double fs;           /* sampling rate used by the ISO weighting, or 0 */
} ens_report;

/* Reads src to its end and writes the tables.  Usage-level problems
 * (an --iso2631 pattern or a --threshold metric that names nothing, an
 * envelope level the ensemble is too small for) are RQ_EARG before
 * anything is written.  rep is filled on success only (free it with
 * ens_report_free); on an error nothing is left to free. */
int ens_compute(const ens_src *src, const ens_opts *o, ens_report *rep,
    rq_err *e);

void ens_report_free(ens_report *rep);

#endif
