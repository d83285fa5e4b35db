/*
 * ens_num.h — exact number text in for the tables ens-stats reads (12
 * million fields for a 200-run study, where strtod's multi-precision path
 * would dominate the run time; the text out is csvio_fmt_double's).
 *
 * A field of the plain form [+-]digits[.digits][(e|E)[+-]digits] with at
 * most 19 significant digits is converted exactly (the result is the
 * double nearest to the decimal value, ties to even — what strtod gives)
 * with a 128-bit truncated power of five and an interval test, in the
 * manner of Lemire, "Number parsing at a gigabyte per second", Softw.
 * Pract. Exper. 51 (2021).
 * Whenever the interval test cannot decide, or the text is of another
 * form (hexadecimal, inf, nan, more digits, subnormal or overflowing
 * results), the caller is told to fall back to csvio_parse_number(), so
 * the accepted language and every value are exactly those of the shared
 * CSV reader.
 *
 * The powers of five are computed once, exactly, with integer arithmetic
 * (ens_num_tab_init); the table is read-only afterwards and may be shared.
 */
#ifndef RQ_ENS_NUM_H
#define RQ_ENS_NUM_H

#include <stdint.h>

/* Decimal exponents q (value = w * 10^q, w < 10^19) served by the table;
 * others fall back.  Wide enough for any physical quantity in SI. */
#define ENS_NUM_QMIN (-120)
#define ENS_NUM_QMAX 120

typedef struct ens_num_tab {
	/* for q in [QMIN, QMAX]: 5^q ~ (hi*2^64 + lo) * 2^e2, the 128-bit
	 * mantissa in [2^127, 2^128) truncated (a lower bound) */
	uint64_t hi[ENS_NUM_QMAX - ENS_NUM_QMIN + 1];
	uint64_t lo[ENS_NUM_QMAX - ENS_NUM_QMIN + 1];
	int e2[ENS_NUM_QMAX - ENS_NUM_QMIN + 1];
	unsigned char exact[ENS_NUM_QMAX - ENS_NUM_QMIN + 1];
} ens_num_tab;

/* Fills the table (about 10 microseconds). */
void ens_num_tab_init(ens_num_tab *t);

/* Converts the number at s (leading blanks skipped, s[] readable up to
 * end).  On success stores the value and returns the position just after
 * the number (trailing blanks are the caller's business); returns NULL
 * when the text is not of the plain form or the conversion is not
 * certain — then the caller must use the general parser.  Never reads at
 * or beyond end. */
const char *ens_num_parse(const ens_num_tab *t, const char *s,
    const char *end, double *v);

#endif
