/*
 * ens_run.h — reading an ensemble of run files (the CSV time histories
 * mbd-run writes: `# key = value` metadata, a header `t,<channel>...`,
 * one row per time step) in lockstep, one time step of every run at a
 * time, so memory is O(runs x channels) whatever the run length.
 *
 * The first run fixes the channels (those matching the -c patterns, in
 * its column order; every column but t without patterns) and the time
 * grid.  Every other run must have those columns (any order, extra ones
 * ignored) and, unless resampling, the same number of rows at the same
 * times (within ENS_TGRID_RTOL of a step); with resampling every run is
 * interpolated linearly onto the first run's times, which it must
 * cover.  t must increase strictly in every run.  Every error names the
 * file and, where there is one, the line.
 *
 * Numbers are read exactly (ens_num, falling back on csvio's parser);
 * NaN, infinities and non-numbers are errors.  When there are more runs
 * than max_open, files are read a chunk of rows at a time and closed
 * between chunks (reopened at their offset), so any number of runs can
 * be read in bounded memory with a bounded number of descriptors.
 */
#ifndef RQ_ENS_RUN_H
#define RQ_ENS_RUN_H

#include <stddef.h>

#include "err.h"
#include "kv.h"

/* Two runs share a time step if their times differ by at most this
 * fraction of the first run's step (text round-off, never a real
 * offset). */
#define ENS_TGRID_RTOL 1e-9

/* A source of ensemble time steps: the runs (this module) or merged
 * state files (ens_state).  next() stores the time and the values of
 * every run, channel-major: vals[c * nruns + k] is channel c of run k;
 * returns 1 (a step), 0 (end) or a negative status. */
typedef struct ens_src {
	size_t nruns, nchan;
	const char *const *chan; /* channel names */
	const char *const *run;  /* run names (file names as given) */
	const kv_list *meta;     /* metadata common to every run */
	int (*next)(void *ctx, double *t, double *vals, rq_err *e);
	void *ctx;
} ens_src;

typedef struct ens_runs_opts {
	const char *const *pat; /* -c glob patterns (fnmatch), NULL: all */
	size_t npat;
	int resample;           /* interpolate onto the first run's times */
	size_t max_open;        /* files open at once, 0 = unlimited */
	size_t chunk_rows;      /* rows per refill, 0 = default */
} ens_runs_opts;

typedef struct ens_runs ens_runs;

/* Opens the n runs named in path ("-" is standard input, at most once),
 * reads their metadata and headers and checks the channels.  On success
 * *out owns the set, to free with ens_runs_free.  RQ_EDATA (bad file),
 * RQ_EIO, RQ_ENOMEM, RQ_EARG (a pattern matching nothing). */
int ens_runs_open(ens_runs **out, const char *const *path, size_t n,
    const ens_runs_opts *o, rq_err *e);

/* The set as an ens_src (valid while the set lives). */
void ens_runs_src(ens_runs *rs, ens_src *src);

/* How many times files were reopened for a chunk (0 when all fit). */
size_t ens_runs_reopens(const ens_runs *rs);

void ens_runs_free(ens_runs *rs);

/* ---- paired differences (common random numbers) ----------------------
 * Two sets of runs of one design each, run k of the one paired with run
 * k of the other (the same road noise, seed and index): the ensemble of
 * the differences A_k - B_k, channel by channel at each step, answers
 * whether the designs differ run by run.  in holds the 2n runs, A_0 ..
 * A_{n-1} then B_0 .. B_{n-1}. */
typedef struct ens_paired ens_paired;

/* The pairs of in (which must outlive them) as an ensemble of n runs,
 * named "A_k - B_k", with in's metadata and a `paired` entry saying what
 * was subtracted (the same for any n, so that states of shards merge).  *out is freed with ens_paired_free.  RQ_EARG if in
 * has an odd number of runs, RQ_ENOMEM. */
int ens_paired_open(ens_paired **out, const ens_src *in, rq_err *e);

/* The differences as an ens_src (valid while p lives). */
void ens_paired_src(ens_paired *p, ens_src *src);

void ens_paired_free(ens_paired *p);

#endif
