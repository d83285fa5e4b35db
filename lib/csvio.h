/*
 * csvio.h — strict CSV in and out, the text format between roaduq
 * programs (RFC 4180 through libcsv).
 *
 * Input: optional metadata lines `# key = value` (before the header, and
 * also accepted between data rows, e.g. statistics a program knows only
 * at the end), one header row of unique non-empty column names, then data
 * rows with exactly as many fields as the header.  Blank lines are
 * skipped; CRLF is accepted.  Columns are found by name.  Every error
 * names `file:line` and, for a field, `file:line:column` where column is
 * the 1-based field number, and quotes the offending text.
 *
 * Output: numbers are written in the shortest form that reads back to
 * the same double (%.15g, %.16g or %.17g, whichever is shortest and
 * exact), so a round trip is exact; float32 values in the shortest form
 * that reads back to the same float.
 */
#ifndef RQ_CSVIO_H
#define RQ_CSVIO_H

#include <stddef.h>
#include <stdio.h>

#include "err.h"
#include "kv.h"

typedef struct csvio_reader csvio_reader;

/* Number parsing flags for csvio_double(). */
enum { CSVIO_ALLOW_NAN = 1 }; /* accept nan/NaN/NAN as a missing value */

/* Opens a reader on fp (not owned, not closed) and reads metadata and
 * header.  name is used in messages.  On success *out owns a reader to
 * free with csvio_reader_free.  Errors: RQ_EDATA (empty input, bad
 * header, malformed CSV), RQ_EIO, RQ_ENOMEM. */
int csvio_reader_open(csvio_reader **out, FILE *fp, const char *name,
    rq_err *e);
void csvio_reader_free(csvio_reader *r);

size_t csvio_ncols(const csvio_reader *r);
const char *csvio_colname(const csvio_reader *r, size_t i);
/* Index of the column called name, or -1. */
long csvio_find(const csvio_reader *r, const char *name);
/* Index of the column called name, or RQ_EDATA with a message that lists
 * the columns present. */
long csvio_require(const csvio_reader *r, const char *name, rq_err *e);

/* Metadata read so far (grows if comments appear between rows). */
const kv_list *csvio_meta(const csvio_reader *r);
/* The line (1-based) of the comment that last set metadata key, or 0. */
size_t csvio_meta_line(const csvio_reader *r, const char *key);

/* Reads the next data row.  Returns 1 (a row), 0 (end of input) or a
 * negative status. */
int csvio_next(csvio_reader *r, rq_err *e);

/* Line number (1-based) where the current row starts. */
size_t csvio_line(const csvio_reader *r);
const char *csvio_name(const csvio_reader *r);

/* Text of field i of the current row (valid until the next csvio_next). */
const char *csvio_field(const csvio_reader *r, size_t i);

/* Parses field i as a finite double (or NaN with CSVIO_ALLOW_NAN).
 * Returns RQ_OK or RQ_EDATA: `file:line:col: column "z": expected a
 * number, got "abc"`. */
int csvio_double(const csvio_reader *r, size_t i, double *v, unsigned flags,
    rq_err *e);

/* Parses a whole string as a finite double: 0 ok, -1 not a number. */
int csvio_parse_number(const char *s, double *v, unsigned flags);

/* Shortest exact text of v (buf of at least 32 bytes); returns its
 * length.  NaN is "nan", infinities "inf" / "-inf". */
int csvio_fmt_double(char *buf, double v);
/* Shortest text that reads back to the same float32 (buf >= 32). */
int csvio_fmt_float(char *buf, float v);

/* The comma-separated shortest exact texts of n doubles into buf (cap
 * bytes; entries that would not fit are left out); returns buf. */
char *csvio_fmt_list(char *buf, size_t cap, const double *v, int n);

/* Writes `# key = value` lines.  Returns RQ_OK or RQ_EIO. */
int csvio_write_meta(FILE *fp, const kv_list *meta, rq_err *e);
/* Writes a header row, quoting names that need it. */
int csvio_write_header(FILE *fp, const char *const *names, size_t n,
    rq_err *e);
/* Writes one row of n doubles. */
int csvio_write_row(FILE *fp, const double *v, size_t n, rq_err *e);

#endif
