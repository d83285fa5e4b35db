/*
 * fuzz_ens_run.c — libFuzzer target for ens-stats' run files
 * (lib/ens_run): up to FUZZ_MAXPART runs separated by lines `%%`
 * (fuzz.h), read in lockstep and through ens-stats' computation.  The
 * last byte picks the reading mode: resampling or not, every file open
 * or one at a time in chunks of a few rows (files closed and reopened at
 * their offset).  Any crash, leak or sanitizer report is a bug; errors
 * are expected.  Built and run by `make fuzz` (clang).
 */
#include "fuzz.h"
#include "fuzz_ens.h"

#include "ens_run.h"

int
LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	const uint8_t *p[FUZZ_MAXPART];
	size_t n[FUZZ_MAXPART];
	char path[FUZZ_MAXPART][32];
	const char *pp[FUZZ_MAXPART];
	int fd[FUZZ_MAXPART], k, np, mode;
	ens_runs_opts o = { 0 };
	ens_runs *rs;
	rq_err e;

	if (size < 2)
		return 0;
	mode = data[--size];
	np = fuzz_split(data, size, p, n);
	for (k = 0; k < np; k++) {
		fd[k] = fuzz_memfile(p[k], n[k], path[k]);
		pp[k] = path[k];
	}
	o.resample = mode & 1;
	o.max_open = mode & 2 ? 1 : 0;
	o.chunk_rows = mode & 2 ? 1 + (size_t)(mode >> 2 & 3) : 0;
	if (ens_runs_open(&rs, pp, (size_t)np, &o, &e) == RQ_OK) {
		ens_src src;
		ens_runs_src(rs, &src);
		(void)fuzz_ens_compute(&src);
		ens_runs_free(rs);
	}
	for (k = 0; k < np; k++)
		close(fd[k]);
	return 0;
}
