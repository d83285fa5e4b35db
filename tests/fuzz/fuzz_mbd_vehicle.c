/*
 * fuzz_mbd_vehicle.c — libFuzzer target for the mbd-vehicle reader
 * (lib/mbd_vehicle, mbd-vehicle(5)) with mbd-run's --set overrides: the
 * input is a vehicle file, then after each line `%%` one --set
 * "key=value" (fuzz.h).  A vehicle that reads is built on a flat road.
 * Any crash, leak or sanitizer report is a bug; errors are expected.
 * Built and run by `make fuzz` (clang).
 */
#include "fuzz.h"

#include "mbd_vehicle.h"

int
LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	const uint8_t *p[FUZZ_MAXPART];
	size_t n[FUZZ_MAXPART];
	char *set[FUZZ_MAXPART];
	int k, np = fuzz_split(data, size, p, n);
	mbd_vehicle *v;
	rq_err e;

	for (k = 1; k < np; k++) /* a --set ends at its line's end */
		set[k - 1] = fuzz_strdup(p[k], n[k] && p[k][n[k] - 1] == '\n' ?
		    n[k] - 1 : n[k]);
	if (mbd_vehicle_parse(&v, (const char *)p[0], n[0], "fuzz",
	    (const char *const *)set, np - 1, &e) == RQ_OK) {
		mbd_vehicle_run r = { .speed = 10, .start = 0, .lateral = 0,
			.contact = -1 };
		mbd_system *s;
		road *rd;
		(void)mbd_vehicle_mass(v);
		if (road_flat(&rd, 0, 1, &e) == RQ_OK) {
			if (mbd_vehicle_build(v, rd, &r, &s, &e) == RQ_OK)
				mbd_system_free(s);
			road_free(rd);
		}
		mbd_vehicle_free(v);
	}
	for (k = 1; k < np; k++)
		free(set[k - 1]);
	return 0;
}
