/*
 * fuzz_grf_model.c — libFuzzer target for the grf-model reader
 * (lib/grf_model, grf-model(5)).  A model that reads must write, and
 * read back as the same model (the same digest): the format's promise.
 * Any crash, leak, sanitizer report or failed round trip is a bug;
 * errors are expected.  Built and run by `make fuzz` (clang).
 */
#include "fuzz.h"

#include "grf_model.h"

int
LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	grf_model m, m2;
	FILE *fp;
	rq_err e;
	char *text = NULL;
	size_t len = 0;

	if (size == 0 || !(fp = fmemopen((void *)data, size, "r")))
		return 0;
	if (grf_model_read(fp, "fuzz", &m, &e) == RQ_OK) {
		FILE *out = open_memstream(&text, &len);
		double x[2] = { 0.5, -0.25 };
		if (!out || grf_model_write(out, &m, &e) != RQ_OK)
			abort();
		fclose(out);
		(void)grf_model_mean(&m, x);
		if (!(out = fmemopen(text, len, "r")) ||
		    grf_model_read(out, "again", &m2, &e) != RQ_OK) {
			fprintf(stderr, "round trip: %s\n", e.msg);
			abort();
		}
		if (grf_model_digest(&m) != grf_model_digest(&m2))
			abort();
		fclose(out);
		free(text);
		grf_model_free(&m2);
		grf_model_free(&m);
	}
	fclose(fp);
	return 0;
}
