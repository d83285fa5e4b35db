/*
 * fuzz_ens_state.c — libFuzzer target for the ens-state reader
 * (lib/ens_state, ens-state(5)): the state files ens-stats --merge reads
 * in lockstep, read through ens-stats' computation.  The first byte of
 * the input picks the mode: bit 0 repairs the CRCs (of the header, the
 * names block and the trailer, where the input is long enough to have
 * them) so that mutations reach the parser behind them; bit 1 merges the
 * file with itself.  The rest is the file.  Any crash, leak or sanitizer
 * report is a bug; errors are expected.  Built and run by `make fuzz`
 * (clang).
 */
#include "fuzz.h"
#include "fuzz_ens.h"

#include <zlib.h>

#include "ens_state.h"
#include "le.h"

#define HEADER 32
#define TRAILER 24

static void
repair(uint8_t *f, size_t len)
{
	size_t nlen, steps;

	if (len < HEADER)
		return;
	le_put32(f + 28, (uint32_t)crc32(0L, f, 28));
	nlen = le_get32(f + 24);
	if (nlen > len || HEADER + nlen + 4 > len)
		return;
	le_put32(f + HEADER + nlen, (uint32_t)crc32(0L, f + HEADER,
	    (uInt)nlen));
	steps = HEADER + nlen + 4;
	if (len - steps < TRAILER)
		return;
	le_put32(f + len - 8, (uint32_t)crc32(0L, f + steps,
	    (uInt)(len - TRAILER - steps)));
	le_put32(f + len - 4, (uint32_t)crc32(0L, f + len - TRAILER, 20));
}

int
LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	char path[32];
	const char *pp[2] = { path, path };
	uint8_t *f;
	ens_merge *m;
	rq_err e;
	int fd, mode;

	if (size < 1)
		return 0;
	mode = data[0];
	if (!(f = malloc(size)))
		abort();
	memcpy(f, data + 1, size - 1);
	if (mode & 1)
		repair(f, size - 1);
	fd = fuzz_memfile(f, size - 1, path);
	if (ens_merge_open(&m, pp, mode & 2 ? 2 : 1, &e) == RQ_OK) {
		ens_src src;
		ens_merge_src(m, &src);
		(void)fuzz_ens_compute(&src);
		ens_merge_free(m);
	}
	close(fd);
	free(f);
	return 0;
}
