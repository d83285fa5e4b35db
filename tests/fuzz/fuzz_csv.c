/*
 * fuzz_csv.c — libFuzzer target for the CSV reader (lib/csvio): the
 * measurements grf-fit reads and every other table.  The input is read
 * to the end, each field parsed as a number (as grf-fit and ens-stats
 * do), the metadata and column lookups exercised.  Any crash, leak or
 * sanitizer report is a bug; errors are expected.  Built and run by
 * `make fuzz` (clang).
 */
#include "fuzz.h"

#include "csvio.h"

int
LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	csvio_reader *r;
	FILE *fp;
	rq_err e;
	size_t i, nc;
	double v;
	char buf[32];

	if (size == 0 || !(fp = fmemopen((void *)data, size, "r")))
		return 0;
	if (csvio_reader_open(&r, fp, "fuzz", &e) == RQ_OK) {
		nc = csvio_ncols(r);
		for (i = 0; i < nc; i++)
			if (csvio_find(r, csvio_colname(r, i)) != (long)i)
				abort(); /* names are unique: found where they are */
		(void)csvio_require(r, "z", &e);
		while (csvio_next(r, &e) == 1) {
			(void)csvio_line(r);
			for (i = 0; i < nc; i++)
				if (csvio_double(r, i, &v, CSVIO_ALLOW_NAN, &e) ==
				    RQ_OK) {
					double w;
					/* the shortest text reads back exactly */
					csvio_fmt_double(buf, v);
					if (csvio_parse_number(buf, &w,
					    CSVIO_ALLOW_NAN) != 0 ||
					    (v == v && w != v))
						abort();
				}
		}
		(void)kv_get(csvio_meta(r), "units");
		csvio_reader_free(r);
	}
	fclose(fp);
	return 0;
}
