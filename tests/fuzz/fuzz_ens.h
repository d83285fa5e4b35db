/*
 * fuzz_ens.h — the ens-stats computation both ensemble targets
 * (fuzz_ens_run.c, fuzz_ens_state.c) run their source through; include
 * after fuzz.h.
 */
#ifndef RQ_FUZZ_ENS_H
#define RQ_FUZZ_ENS_H
#include "ens.h"
/* ens-stats' computation over src with its defaults and every table
 * (quantiles, rainflow, per-run metrics, summary) written to /dev/null:
 * reads src to its end.  Returns ens_compute's status. */
static inline int
fuzz_ens_compute(const ens_src *src)
{
	static const double q[3] = { 0.025, 0.5, 0.975 };
	FILE *null = fopen("/dev/null", "w");
	ens_opts o = { .q = q, .nq = 3, .level = 0.95, .rainflow = 1,
		.rf_m = 5, .rf_neq = 1e6, .program = "fuzz" };
	ens_report rep;
	rq_err e;
	int rc;

	if (!null)
		abort();
	o.bands = o.per_run = o.summary = null;
	if ((rc = ens_compute(src, &o, &rep, &e)) == RQ_OK)
		ens_report_free(&rep);
	fclose(null);
	return rc;
}
#endif
