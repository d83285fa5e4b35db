/*
 * t_ens_num.c — the exact number text of ens-stats against the general
 * routine it stands in for: ens_num_parse must give strtod's double bit
 * for bit (or decline), on hand-picked hard cases (ties, powers of ten,
 * 17 digits, extreme exponents) and on hundreds of thousands of random
 * values of every magnitude.
 */
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "csvio.h"
#include "ens_num.h"
#include "tap.h"

/* random cases per family (SAN builds run them too: keep it modest) */
#define NRANDOM 200000

static ens_num_tab tab;
static uint64_t rs = 0x853c49e6748fea9bu;

static uint64_t
rnd(void)
{
	rs ^= rs << 13;
	rs ^= rs >> 7;
	rs ^= rs << 17;
	return rs;
}

static int
same_bits(double a, double b)
{
	return memcmp(&a, &b, sizeof a) == 0;
}

/* 1 if ens_num_parse agrees with strtod on s (or declines), and the
 * whole string was taken when it accepted */
static int
parse_ok(const char *s, int *declined)
{
	double a, b;
	const char *e = ens_num_parse(&tab, s, s + strlen(s), &b);

	a = strtod(s, NULL);
	*declined = !e;
	return !e || (same_bits(a, b) && *e == '\0');
}

static void
test_parse_cases(void)
{
	static const char *const cases[] = {
		"0", "-0", "+0", "0.0", "1", "-1", "+3", ".5", "5.", "007",
		"0.1", "0.2", "0.3", "1e5", "1E+05", "1e-5", "123.456",
		"-123.45678901234567", "9007199254740993", "9007199254740992",
		"9007199254740991", "1.7976931348623157e308",
		"2.2250738585072014e-308", "4.9406564584124654e-324",
		"1e23", "8.98846567431158e307", "0.000123456789012345678",
		"1234567890123456789", "9999999999999999999", "2.5", "0.5",
		"1.00000000000000011102230246251565404236316680908203125",
		"4503599627370496.5", "4503599627370497.5",
		"9007199254740993.0", "1e-120", "1e120", "1e-121", "1e121",
		"3.14159265358979323846", "2.718281828459045",
		"100000000000000000000000", "0.30000000000000004",
		"123456789012345678e-10", "-5e-324"
	};
	size_t i, bad = 0, dec = 0;
	int d;

	for (i = 0; i < sizeof cases / sizeof cases[0]; i++) {
		if (!parse_ok(cases[i], &d)) {
			printf("# parse mismatch: %s\n", cases[i]);
			bad++;
		}
		dec += d;
	}
	OK(bad == 0, "parser = strtod on %zu hand-picked cases (%zu declined)",
	    i, dec);
}

/* the forms a run file is made of must be taken, not declined */
static void
test_parse_taken(void)
{
	static const char *const plain[] = {
		"-123.45678901234567", "0.001", "1e-5", "123456789012345678",
		"5.0000000000000001e-05", "-0.00012345678901234567", "42",
		"6.02214076e23", "1.6e-19"
	};
	size_t i, taken = 0;
	double v;

	for (i = 0; i < sizeof plain / sizeof plain[0]; i++)
		taken += ens_num_parse(&tab, plain[i], plain[i] +
		    strlen(plain[i]), &v) != NULL;
	OK(taken == i, "plain decimal forms are converted here (%zu of %zu)",
	    taken, i);
}

static void
test_parse_grammar(void)
{
	double v = 0;
	const char *s;

	s = "1.5,2";
	OK(ens_num_parse(&tab, s, s + 5, &v) == s + 3 && v == 1.5,
	    "stops at the comma");
	s = "  -2e3\n";
	OK(ens_num_parse(&tab, s, s + 7, &v) == s + 6 && v == -2000,
	    "leading blanks, stops at the newline");
	s = "0x1p3";
	OK(ens_num_parse(&tab, s, s + 5, &v) == s + 1 && v == 0,
	    "hexadecimal: takes the 0, the caller sees trailing text");
	OK(!ens_num_parse(&tab, "nan", (const char *)"nan" + 3, &v),
	    "nan declined");
	OK(!ens_num_parse(&tab, "inf", (const char *)"inf" + 3, &v),
	    "inf declined");
	OK(!ens_num_parse(&tab, "1e", (const char *)"1e" + 2, &v),
	    "exponent without digits declined");
	OK(!ens_num_parse(&tab, "-", (const char *)"-" + 1, &v),
	    "a sign alone declined");
	OK(!ens_num_parse(&tab, "12345678901234567890", (const char *)
	    "12345678901234567890" + 20, &v), "20 significant digits declined");
	s = "12345678";
	OK(ens_num_parse(&tab, s, s + 4, &v) == s + 4 && v == 1234,
	    "never reads at or past end");
	OK(!ens_num_parse(&tab, "1e400", (const char *)"1e400" + 5, &v),
	    "overflow declined (the general parser reports it)");
}

static void
test_parse_random(void)
{
	char buf[64];
	size_t bad = 0, dec = 0, n = 0, i;
	int d;

	for (i = 0; i < NRANDOM; i++) {
		uint64_t b = rnd();
		double x;
		int kind = (int)(i % 4);
		if (kind == 0) {
			/* doubles of physical magnitudes, 15..17 digits */
			x = ldexp((double)(b >> 11), (int)(rnd() % 160) - 120);
			snprintf(buf, sizeof buf, "%.*g", 15 + (int)(rnd() % 3),
			    (rnd() & 1) ? -x : x);
		} else if (kind == 1) {
			/* random digit strings with a point and an exponent */
			int nd = (int)(rnd() % 19) + 1, k, p = 0;
			if (rnd() & 1)
				buf[p++] = '-';
			for (k = 0; k < nd; k++) {
				buf[p++] = (char)('0' + rnd() % 10);
				if (k == 0 && (rnd() & 1))
					buf[p++] = '.';
			}
			snprintf(buf + p, sizeof buf - (size_t)p, "e%d",
			    (int)(rnd() % 240) - 120);
		} else if (kind == 2) {
			/* exact ties: an odd integer in [2^53, 2^54) lies halfway
			 * between two doubles (strtod rounds to even) */
			uint64_t m = (UINT64_C(1) << 53) + ((b >> 12) << 1) + 1;
			snprintf(buf, sizeof buf, "%llu", (unsigned long long)m);
		} else {
			/* short decimals, as %.6g tables carry */
			x = (double)(int64_t)(b % 2000001 - 1000000) /
			    pow(10, (double)(rnd() % 12));
			snprintf(buf, sizeof buf, "%.6g", x);
		}
		n++;
		if (!parse_ok(buf, &d)) {
			if (bad < 5)
				printf("# parse mismatch: %s\n", buf);
			bad++;
		}
		dec += d;
	}
	OK(bad == 0, "parser = strtod bit for bit on %zu random numbers", n);
	OK(dec < n / 100, "it declines rarely (%zu of %zu)", dec, n);
}

int
main(void)
{
	ens_num_tab_init(&tab);
	test_parse_cases();
	test_parse_taken();
	test_parse_grammar();
	test_parse_random();
	return tap_done();
}
