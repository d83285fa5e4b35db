/*
 * fuzz_mbd_model.c — libFuzzer target for the mbd-model reader
 * (lib/mbd_model, mbd-model(5)): the text is parsed into a system (curve
 * files resolve in a directory that does not exist).  Any crash, leak or
 * sanitizer report is a bug; errors are expected.  Built and run by
 * `make fuzz` (clang).
 */
#include "fuzz.h"

#include "mbd.h"

int
LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	mbd_system *s;
	rq_err e;

	if (mbd_model_parse(&s, (const char *)data, size, "fuzz",
	    "/nonexistent", &e) == RQ_OK) {
		(void)mbd_system_info(s);
		(void)mbd_system_opts(s);
		mbd_system_free(s);
	}
	return 0;
}
