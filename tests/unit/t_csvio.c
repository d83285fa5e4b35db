/*
 * t_csvio.c — strict CSV reading (metadata, header, columns by name,
 * quoted fields, CRLF, blank lines) and each error with its expected
 * message: ragged row, non-numeric, missing column, empty input,
 * duplicate column, unterminated quote; the writer's exact round trip of
 * doubles and floats; kv lists.
 */
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "csvio.h"
#include "kv.h"
#include "tap.h"

static FILE *
text(const char *s)
{
	FILE *fp = tmpfile();

	fputs(s, fp);
	rewind(fp);
	return fp;
}

/* Opens s and reads all rows; returns the first error status (or the
 * row count) with the message in e. */
static int
slurp(const char *s, rq_err *e)
{
	FILE *fp = text(s);
	csvio_reader *r;
	int rc, n = 0;

	rq_err_clear(e);
	rc = csvio_reader_open(&r, fp, "in.csv", e);
	if (rc == RQ_OK) {
		while ((rc = csvio_next(r, e)) == 1) {
			size_t i;
			double v;
			for (i = 0; i < csvio_ncols(r); i++)
				if ((rc = csvio_double(r, i, &v, 0, e)) != RQ_OK)
					goto out;
			n++;
		}
	}
out:
	if (rc == RQ_OK || rc == 0)
		rc = n;
	csvio_reader_free(r);
	fclose(fp);
	return rc;
}

/* csvio_fmt_double's definition, printf at each precision */
static void
ref_fmt(char *buf, double v)
{
	int p;
	for (p = 15; p < 17; p++) {
		snprintf(buf, 32, "%.*g", p, v);
		if (strtod(buf, NULL) == v)
			return;
	}
	snprintf(buf, 32, "%.17g", v);
}

/* csvio_fmt_double(d) against ref_fmt(d), counted; the first
 * difference printed.  1 if the same. */
static int
fmt_same(double d, long *ntry, long *nsame)
{
	static int told;
	char buf[64], ref[64];

	csvio_fmt_double(buf, d);
	ref_fmt(ref, d);
	++*ntry;
	if (strcmp(buf, ref) == 0) {
		++*nsame;
		return 1;
	}
	if (!told++)
		printf("# %.17g: \"%s\" vs \"%s\"\n", d, buf, ref);
	return 0;
}

static void
test_reading(void)
{
	FILE *fp = text("# units = m\n#   program =  grf-fit  \n# plain comment\n"
	    "\n\"x\",y,z\r\n1,2,3\r\n\n4.5, -6e-3 ,\"7\"\n# late = yes\n"
	    "8,9,10");
	csvio_reader *r;
	rq_err e;
	double v;
	long cz;

	OK(csvio_reader_open(&r, fp, "in.csv", &e) == RQ_OK, "open");
	OK(csvio_ncols(r) == 3 && strcmp(csvio_colname(r, 0), "x") == 0,
	    "3 columns, quoted name unquoted");
	OK(kv_get(csvio_meta(r), "units") &&
	    strcmp(kv_get(csvio_meta(r), "units"), "m") == 0 &&
	    strcmp(kv_get(csvio_meta(r), "program"), "grf-fit") == 0,
	    "metadata read and trimmed");
	cz = csvio_find(r, "z");
	OK(cz == 2 && csvio_find(r, "w") == -1, "columns by name");
	OK(csvio_next(r, &e) == 1 && csvio_double(r, (size_t)cz, &v, 0, &e) ==
	    RQ_OK && v == 3 && csvio_line(r) == 6, "row 1 (CRLF), line 6");
	OK(csvio_next(r, &e) == 1 && csvio_double(r, 1, &v, 0, &e) == RQ_OK &&
	    v == -6e-3 && csvio_line(r) == 8, "spaces trimmed, blank line "
	    "skipped, line 8");
	OK(csvio_double(r, 2, &v, 0, &e) == RQ_OK && v == 7, "quoted number");
	OK(csvio_next(r, &e) == 1 && csvio_line(r) == 10 &&
	    kv_get(csvio_meta(r), "late"), "comment between rows becomes "
	    "metadata; last row without newline");
	OK(csvio_next(r, &e) == 0, "end of input");
	csvio_reader_free(r);
	fclose(fp);
}

static void
test_errors(void)
{
	rq_err e;
	FILE *fp;
	csvio_reader *r;
	int rc;

	rc = slurp("x,y,z\n1,2,3\n4,5\n", &e);
	OK(rc == RQ_EDATA && strcmp(e.msg, "in.csv:3: row has 2 fields, the "
	    "header has 3") == 0, "ragged row: %s", e.msg);
	rc = slurp("x,y,z\n1,2,3\n4,5,6,7\n", &e);
	OK(rc == RQ_EDATA && strstr(e.msg, "in.csv:3: row has 4 fields"),
	    "long row: %s", e.msg);
	rc = slurp("x,y,z\n1,2,3\n4,abc,6\n", &e);
	OK(rc == RQ_EDATA && strcmp(e.msg, "in.csv:3:2: column \"y\": "
	    "expected a number, got \"abc\"") == 0, "non-numeric: %s", e.msg);
	rc = slurp("x,y,z\n1,,3\n", &e);
	OK(rc == RQ_EDATA && strstr(e.msg, "in.csv:2:2:") &&
	    strstr(e.msg, "(empty field)"), "empty field: %s", e.msg);
	rc = slurp("x,y,z\n1,2,3e999\n", &e);
	OK(rc == RQ_EDATA && strstr(e.msg, "in.csv:2:3:"), "overflow: %s",
	    e.msg);
	rc = slurp("x,y,z\n1,2,inf\n", &e);
	OK(rc == RQ_EDATA && strstr(e.msg, "\"inf\""), "inf refused: %s",
	    e.msg);
	rc = slurp("x,y,z\n1,2,nan\n", &e);
	OK(rc == RQ_EDATA, "nan refused without CSVIO_ALLOW_NAN");
	rc = slurp("x,y,z\n1,2,3 4\n", &e);
	OK(rc == RQ_EDATA && strstr(e.msg, "\"3 4\""), "trailing junk: %s",
	    e.msg);
	rc = slurp("", &e);
	OK(rc == RQ_EDATA && strcmp(e.msg, "in.csv: empty input: no header "
	    "row") == 0, "empty: %s", e.msg);
	rc = slurp("# only = metadata\n\n", &e);
	OK(rc == RQ_EDATA && strstr(e.msg, "empty input"), "only comments: %s",
	    e.msg);
	rc = slurp("x,y,x\n1,2,3\n", &e);
	OK(rc == RQ_EDATA && strcmp(e.msg, "in.csv:1:3: duplicate column "
	    "\"x\" in header") == 0, "duplicate column: %s", e.msg);
	rc = slurp("x,,z\n", &e);
	OK(rc == RQ_EDATA && strstr(e.msg, "in.csv:1:2: empty column name"),
	    "empty column name: %s", e.msg);
	rc = slurp("x,y\n1,\"2\n", &e);
	OK(rc == RQ_EDATA && strstr(e.msg, "in.csv:2:"), "unterminated "
	    "quote: %s", e.msg);
	rc = slurp("x,y\n1,2\"x\"\n", &e);
	OK(rc == RQ_EDATA && strstr(e.msg, "malformed CSV"), "stray quote: %s",
	    e.msg);
	rc = slurp("# bad key! = 1\nx\n1\n", &e);
	OK(rc == RQ_EDATA && strstr(e.msg, "in.csv:1:"), "bad metadata key: "
	    "%s", e.msg);

	fp = text("a,b\n1,2\n");
	csvio_reader_open(&r, fp, "in.csv", &e);
	OK(csvio_require(r, "z", &e) == RQ_EDATA && strcmp(e.msg, "in.csv: "
	    "missing column \"z\" (the header has: a, b)") == 0,
	    "missing column: %s", e.msg);
	csvio_reader_free(r);
	fclose(fp);
}

static void
test_nan_flag(void)
{
	FILE *fp = text("z\nnan\nNaN\n1.5\n");
	csvio_reader *r;
	rq_err e;
	double v;
	int ok = 1;

	csvio_reader_open(&r, fp, "in.csv", &e);
	csvio_next(r, &e);
	ok &= csvio_double(r, 0, &v, CSVIO_ALLOW_NAN, &e) == RQ_OK && isnan(v);
	csvio_next(r, &e);
	ok &= csvio_double(r, 0, &v, CSVIO_ALLOW_NAN, &e) == RQ_OK && isnan(v);
	csvio_next(r, &e);
	ok &= csvio_double(r, 0, &v, CSVIO_ALLOW_NAN, &e) == RQ_OK && v == 1.5;
	OK(ok, "CSVIO_ALLOW_NAN reads nan/NaN as missing");
	csvio_reader_free(r);
	fclose(fp);
}

static void
test_writer(void)
{
	double v[6] = { 0.1, 1.0 / 3.0, -2.0354859828948975e-300, 730.0, -0.0,
		DBL_MAX };
	const char *names[3] = { "x", "a,b", "z" };
	char buf[64];
	FILE *fp = tmpfile();
	csvio_reader *r;
	kv_list meta = { 0 };
	rq_err e;
	uint64_t s = 12345;
	int i, ok = 1, okf = 1;
	double w;

	kv_set(&meta, "program", "t_csvio", &e);
	csvio_write_meta(fp, &meta, &e);
	csvio_write_header(fp, names, 3, &e);
	csvio_write_row(fp, v, 3, &e);
	csvio_write_row(fp, v + 3, 3, &e);
	rewind(fp);
	OK(csvio_reader_open(&r, fp, "out.csv", &e) == RQ_OK &&
	    strcmp(csvio_colname(r, 1), "a,b") == 0 &&
	    kv_get(csvio_meta(r), "program"), "header with a comma quoted");
	for (i = 0; i < 2; i++) {
		size_t j;
		csvio_next(r, &e);
		for (j = 0; j < 3; j++) {
			csvio_double(r, j, &w, 0, &e);
			ok &= memcmp(&w, &v[3 * i + j], 8) == 0;
		}
	}
	OK(ok, "written doubles read back bit for bit");
	csvio_reader_free(r);
	fclose(fp);
	kv_free(&meta);

	/* shortest exact forms, on random bit patterns */
	for (i = 0; i < 100000; i++) {
		uint64_t bits;
		double d;
		float f;
		uint32_t fb;
		s ^= s << 13; s ^= s >> 7; s ^= s << 17;
		bits = s;
		memcpy(&d, &bits, 8);
		if (!isfinite(d))
			continue;
		csvio_fmt_double(buf, d);
		ok &= strtod(buf, NULL) == d && strlen(buf) <= 24;
		fb = (uint32_t)(s >> 17);
		memcpy(&f, &fb, 4);
		if (!isfinite(f))
			continue;
		csvio_fmt_float(buf, f);
		okf &= strtof(buf, NULL) == f;
	}
	OK(ok, "csvio_fmt_double exact on 1e5 random doubles");
	/* the same bytes as the plain definition (the shortest of printf's
	 * %.15g, %.16g, %.17g that reads back) on random bit patterns, short
	 * decimals, integers near 1e15..1e17, numbers near 1e-4..1e-5,
	 * subnormals, signed zeros, carries (9.99..), powers of two and
	 * their neighbours, exact 15- and 16-digit ties, the edges of the
	 * exact integer path (1e-8..1e-3, 1e35..1e40) */
	{
		long nsame = 0, ntry = 0;
		int same = 1;
		for (i = 0; i < 600000; i++) {
			double d;
			uint64_t bits;
			s ^= s << 13; s ^= s >> 7; s ^= s << 17;
			bits = s;
			switch (i % 12) {
			case 0: memcpy(&d, &bits, 8); break;
			case 1: d = (double)(int64_t)(bits % 2000001) / 1000 - 1000; break;
			case 2: d = (double)(bits % 1000000000000000000ULL); break;
			case 3: d = ldexp((double)(bits >> 11), -53) * 1e-4; break;
			case 4: d = ldexp((double)(bits >> 11), (int)(bits % 64) - 1100); break;
			case 5: d = 9.999999999999999 * pow(10, (double)(int)(bits % 40) - 20); break;
			case 6: d = (double)(bits % 100000) / 1e5 * pow(10, (double)(int)(bits % 30) - 10); break;
			case 8: /* powers of two and their neighbours (the gap
				 * below 2^k is half the gap above) */
				d = ldexp(1, (int)(bits % 160) - 30);
				d = bits & 2 ? nextafter(d, 0) : bits & 4 ?
				    nextafter(d, 1e300) : d;
				break;
			case 9: /* exact P-digit ties: 16- and 17-digit integers
				 * ending in 5 (15- / 16-digit midpoints) */
				d = (double)((bits % 900000000000000ULL +
				    100000000000000ULL) * 10 + 5);
				if (bits & 2)
					d = (double)((bits % 900000000000000ULL +
					    100000000000000ULL) * 50 + 25);
				break;
			case 10: /* the edges of the exact 128-bit range */
				d = ldexp((double)(bits >> 11), -53) *
				    pow(10, (double)(int)(bits % 6) - 8);
				if (bits & 2)
					d = ldexp((double)(bits >> 11), -53) *
					    pow(10, (double)(int)(bits % 6) + 35);
				break;
			case 11: /* short decimals at every scale */
				d = (double)(bits % 1000) * pow(10,
				    (double)(int)(bits % 60) - 30);
				break;
			default: memcpy(&d, &bits, 8); d = nextafter(round(d), d); break;
			}
			if (!isfinite(d))
				continue;
			if (bits & 1)
				d = -d;
			same &= fmt_same(d, &ntry, &nsame);
		}
		/* hand-picked hard cases (ties, powers of ten, 17 digits,
		 * extreme exponents), both signs */
		{
			static const double hard[] = {
				0.0, 1, 0.1, 0.2, 0.3, 1.0 / 3, 2.0 / 3, 1e22, 1e23,
				9.999999999999999e22, 123456789012345678.0, 1e15,
				1e16, 1e17, 9.9999999999999995e15, 99999999999999.99,
				0.0001, 0.00001, 1.5e-5, 123456.789, 5e-324, DBL_MAX,
				DBL_MIN, 1e-120, 1e120, 0.5, 2.5, 1e100, 1e-100,
				4503599627370496.5, 9007199254740993.0,
				3.14159265358979323846, 100, 1e6, 1e7,
				12345678901234567890.0, 0.1 + 0.2, 1e21, 1e-7
			};
			size_t h;
			for (h = 0; h < 2 * sizeof hard / sizeof hard[0]; h++)
				same &= fmt_same(h % 2 ? -hard[h / 2] : hard[h / 2],
				    &ntry, &nsame);
		}
		OK(same, "csvio_fmt_double gives the bytes of the shortest "
		    "round-tripping %%.Pg on %ld of %ld numbers (hard cases "
		    "among them, -0 too)", nsame, ntry);
	}
	OK(okf, "csvio_fmt_float exact on random floats");
	csvio_fmt_double(buf, 0.1);
	OK(strcmp(buf, "0.1") == 0, "0.1 written as \"%s\"", buf);
	csvio_fmt_float(buf, 2.0354859828948975f);
	OK(strcmp(buf, "2.035486") == 0, "float 2.035486 written as \"%s\"",
	    buf);
}

/* the number language: decimal only, as ens_num's fast path reads it */
static void
test_number_syntax(void)
{
	static const char *good[] = { "1", "-2.5", "+.5", "5.", "1e3",
	    "1.25E-7", "-0", "007" };
	static const char *bad[] = { "", " 1", "1 ", "0x10", "0x1p3", "inf",
	    "-Infinity", "nan", ".", "e5", "1e", "1e+", "1.2.3", "--1",
	    "1,5", "1e400", "\t2" };
	size_t i;
	double v;
	int nbad = 0;

	for (i = 0; i < sizeof good / sizeof *good; i++)
		if (csvio_parse_number(good[i], &v, 0) != 0 ||
		    v != strtod(good[i], NULL)) {
			printf("# refused or misread: \"%s\"\n", good[i]);
			nbad++;
		}
	for (i = 0; i < sizeof bad / sizeof *bad; i++)
		if (csvio_parse_number(bad[i], &v, 0) == 0) {
			printf("# accepted: \"%s\"\n", bad[i]);
			nbad++;
		}
	OK(nbad == 0, "numbers: %zu decimal forms read as strtod reads "
	    "them; %zu others (spaces, hex, inf, nan, overflow) refused",
	    sizeof good / sizeof *good, sizeof bad / sizeof *bad);
	OK(csvio_parse_number("nan", &v, CSVIO_ALLOW_NAN) == 0 && isnan(v),
	    "nan with CSVIO_ALLOW_NAN");
}

static void
test_kv(void)
{
	kv_list l = { 0 };
	rq_err e;

	OK(kv_set(&l, "a", "  1 ", &e) == RQ_OK && strcmp(kv_get(&l, "a"),
	    "1") == 0, "kv_set trims");
	kv_set(&l, "b", "2", &e);
	kv_set(&l, "a", "3", &e);
	OK(l.n == 2 && strcmp(l.key[0], "a") == 0 && strcmp(kv_get(&l, "a"),
	    "3") == 0, "replace keeps order");
	OK(kv_set(&l, "bad key", "1", &e) == RQ_EARG, "bad key refused");
	OK(kv_set(&l, "k", "x\ny", &e) == RQ_EARG, "newline refused");
	OK(kv_set(&l, "k", "x\ry", &e) == RQ_EARG && kv_set(&l, "k", "a\tb", &e) == RQ_OK, "CR refused, tab allowed");
	OK(kv_parse_line(&l, " c = d = e ", 11, &e) == RQ_OK &&
	    strcmp(kv_get(&l, "c"), "d = e") == 0, "parse splits at first =");
	OK(kv_parse_line(&l, "novalue", 7, &e) == RQ_EDATA, "no '=' refused");
	kv_free(&l);
	OK(l.n == 0, "kv_free empties");
	kv_free(NULL);
}

int
main(void)
{
	test_reading();
	test_errors();
	test_nan_flag();
	test_writer();
	test_number_syntax();
	test_kv();
	return tap_done();
}
