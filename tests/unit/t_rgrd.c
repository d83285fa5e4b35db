/*
 * t_rgrd.c — the rgrd stream: bit-exact round trip (NaN, -0, denormals,
 * extremes), multi-frame streams read sequentially, through a pipe-like
 * non-seekable stream and by random access; every truncation point and
 * every single flipped bit of a small file detected; impossible headers
 * refused by the writer; the default encoding (byte planes run-length
 * coded or stored) and explicit zlib levels all round-trip.
 */
#define _GNU_SOURCE
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <zlib.h>

#include "rgrd.h"
#include "pipe.h"
#include "tap.h"

/* Value of layer l, node (i, j) of frame f: mixes special values in. */
static float
val(int f, uint64_t i, uint32_t j, uint32_t l)
{
	uint64_t h = (i * 2654435761u) ^ (j * 40503u) ^ ((uint64_t)f << 40) ^
	    ((uint64_t)l << 50);
	switch (h % 23) {
	case 0: return NAN;
	case 1: return -0.0f;
	case 2: return FLT_TRUE_MIN;
	case 3: return -FLT_MAX;
	case 4: return INFINITY;
	default: return (float)(sin((double)i * 0.01 + j) * 0.05 + f + l);
	}
}

/* Writes nf frames of nx x ny x nl into a malloc'd buffer. */
static unsigned char *
make_stream(int nf, uint64_t nx, uint32_t ny, uint32_t nl, uint32_t spb,
    size_t *len)
{
	char *buf = NULL;
	size_t n = 0;
	FILE *fp = open_memstream(&buf, &n);
	rgrd_writer *w;
	rq_err e;
	kv_list meta = { 0 };
	float *s = malloc(sizeof(float) * ny * nl);
	int f;

	kv_set(&meta, "program", "t_rgrd", NULL);
	kv_set(&meta, "note", "a test = with equals", NULL);
	rgrd_writer_new(&w, fp, "mem", 0, &e);
	for (f = 0; f < nf; f++) {
		rgrd_info in = { .nx = nx, .ny = ny, .nlayers = nl,
			.x0 = 730.0 + f, .y0 = -1.7, .dx = 0.01, .dy = 0.02,
			.index = 100 + (uint64_t)f, .seed = 42,
			.slices_per_block = spb };
		uint64_t i;
		uint32_t j, l;
		if (rgrd_writer_begin(w, &in, nl == 2 ? "z,mu" : "z", &meta,
		    &e) != RQ_OK) {
			printf("# begin: %s\n", e.msg);
			exit(1);
		}
		for (i = 0; i < nx; i++) {
			for (l = 0; l < nl; l++)
				for (j = 0; j < ny; j++)
					s[l * ny + j] = val(f, i, j, l);
			rgrd_writer_slice(w, s, &e);
		}
		if (rgrd_writer_end(w, &e) != RQ_OK) {
			printf("# end: %s\n", e.msg);
			exit(1);
		}
	}
	rgrd_writer_free(w);
	fclose(fp);
	free(s);
	kv_free(&meta);
	*len = n;
	return (unsigned char *)buf;
}

static FILE *
mem_open(const unsigned char *p, size_t n)
{
	/* fmemopen of length 0 is an error in glibc: use an empty tmpfile */
	if (n == 0)
		return tmpfile();
	return fmemopen((void *)p, n, "r");
}

/* Reads every frame; checks values when check != 0.  Returns frames read
 * or a negative status (e filled). */
static long
read_all(FILE *fp, int check, int *mismatch, rq_err *e)
{
	rgrd_reader *r;
	rgrd_info in;
	long nf = 0;
	int rc;

	*mismatch = 0;
	rgrd_reader_new(&r, fp, "mem", e);
	while ((rc = rgrd_reader_next(r, &in, e)) == 1) {
		const float *s;
		uint64_t i = 0;
		while ((rc = rgrd_reader_slice(r, &s, e)) == 1) {
			uint32_t j, l;
			if (check)
				for (l = 0; l < in.nlayers; l++)
					for (j = 0; j < in.ny; j++) {
						float a = s[l * in.ny + j];
						float b = val((int)nf, i, j, l);
						if (memcmp(&a, &b, 4) != 0)
							(*mismatch)++;
					}
			i++;
		}
		if (rc < 0)
			break;
		if (check && (i != in.nx || in.index != 100 + (uint64_t)nf ||
		    in.x0 != 730.0 + (double)nf))
			(*mismatch)++;
		nf++;
	}
	rgrd_reader_free(r);
	return rc < 0 ? rc : nf;
}

static void
test_round_trip(void)
{
	size_t n;
	unsigned char *b = make_stream(3, 257, 33, 2, 10, &n);
	struct pipe_cookie pc;
	rq_err e;
	int mis;
	FILE *fp = mem_open(b, n);
	long nf = read_all(fp, 1, &mis, &e);

	fclose(fp);
	OK(nf == 3 && mis == 0, "3-frame 257x33x2 stream round-trips bit "
	    "for bit (NaN, -0, denormals, inf): %ld frames, %d mismatches",
	    nf, mis);
	fp = pipe_open(&pc, b, n);
	nf = read_all(fp, 1, &mis, &e);
	fclose(fp);
	OK(nf == 3 && mis == 0, "same through a non-seekable stream");
	free(b);

	b = make_stream(1, 1, 1, 1, 0, &n);
	fp = mem_open(b, n);
	nf = read_all(fp, 1, &mis, &e);
	fclose(fp);
	OK(nf == 1 && mis == 0, "1x1 grid round-trips");
	free(b);

	/* default block size on a long road: many blocks */
	b = make_stream(1, 5000, 81, 1, 0, &n);
	fp = mem_open(b, n);
	nf = read_all(fp, 1, &mis, &e);
	fclose(fp);
	OK(nf == 1 && mis == 0, "5000x81 with default blocks round-trips "
	    "(%zu bytes for %d values)", n, 5000 * 81);
	free(b);
}

static void
test_metadata(void)
{
	size_t n;
	unsigned char *b = make_stream(1, 4, 3, 2, 0, &n);
	FILE *fp = mem_open(b, n);
	rgrd_reader *r;
	rgrd_info in;
	rq_err e;
	const kv_list *m;

	rgrd_reader_new(&r, fp, "mem", &e);
	OK(rgrd_reader_next(r, &in, &e) == 1, "header reads");
	m = rgrd_reader_meta(r);
	OK(kv_get(m, "layers") && strcmp(kv_get(m, "layers"), "z,mu") == 0,
	    "layers = z,mu");
	OK(kv_get(m, "note") && strcmp(kv_get(m, "note"),
	    "a test = with equals") == 0, "value with '=' survives");
	OK(in.nx == 4 && in.ny == 3 && in.nlayers == 2 && in.dx == 0.01 &&
	    in.dy == 0.02 && in.y0 == -1.7 && in.seed == 42 && in.index == 100,
	    "header fields survive exactly");
	OK(rgrd_layer_index("z,mu", "mu") == 1 &&
	    rgrd_layer_index("z,mu", "z") == 0 &&
	    rgrd_layer_index("z,mu", "m") == -1, "rgrd_layer_index");
	rgrd_reader_free(r);
	fclose(fp);
	free(b);
}

static void
test_random_access(void)
{
	size_t n;
	unsigned char *b = make_stream(5, 100, 7, 1, 8, &n);
	FILE *fp = mem_open(b, n);
	rgrd_reader *r;
	rgrd_info in;
	rq_err e;
	const float *s;
	int ok = 1, rc;
	uint64_t i = 0;
	uint32_t j;

	rgrd_reader_new(&r, fp, "mem", &e);
	OK(rgrd_reader_skip_to(r, 3, &e) == RQ_OK, "skip to frame 3");
	OK(rgrd_reader_next(r, &in, &e) == 1 && in.index == 103 &&
	    rgrd_reader_frame_no(r) == 3, "frame 3 carries index 103");
	while ((rc = rgrd_reader_slice(r, &s, &e)) == 1) {
		for (j = 0; j < in.ny; j++) {
			float v = val(3, i, j, 0);
			if (memcmp(&s[j], &v, 4) != 0)
				ok = 0;
		}
		i++;
	}
	OK(rc == 0 && ok && i == 100, "frame 3 values exact after the skip");
	rgrd_reader_free(r);
	rewind(fp);
	rgrd_reader_new(&r, fp, "mem", &e);
	rc = rgrd_reader_skip_to(r, 7, &e);
	OK(rc == RQ_EDATA && strstr(e.msg, "only 5 frames"),
	    "skip past the end: %s", e.msg);
	rgrd_reader_free(r);
	fclose(fp);
	/* partial read of a frame then next(): the rest is skipped */
	fp = mem_open(b, n);
	rgrd_reader_new(&r, fp, "mem", &e);
	rgrd_reader_next(r, &in, &e);
	rgrd_reader_slice(r, &s, &e);
	OK(rgrd_reader_next(r, &in, &e) == 1 && in.index == 101,
	    "next() after a partly read frame gives the following frame");
	rgrd_reader_free(r);
	fclose(fp);
	free(b);
}

static void
test_truncation(void)
{
	size_t n, L;
	unsigned char *b = make_stream(1, 40, 5, 2, 7, &n);
	size_t undetected = 0, wrongmsg = 0;
	rq_err e;
	int mis;

	for (L = 1; L < n; L++) {
		FILE *fp = mem_open(b, L);
		struct pipe_cookie pc;
		FILE *pp = pipe_open(&pc, b, L);
		long a = read_all(fp, 0, &mis, &e);
		if (a >= 0)
			undetected++;
		else if (!strstr(e.msg, "truncated"))
			wrongmsg++;
		a = read_all(pp, 0, &mis, &e);
		if (a >= 0)
			undetected++;
		fclose(fp);
		fclose(pp);
	}
	OK(undetected == 0, "truncation at each of %zu byte offsets detected "
	    "(seekable and pipe): %zu missed", n - 1, undetected);
	OK(wrongmsg == 0, "and reported as truncation: %zu other messages",
	    wrongmsg);
	{
		FILE *fp = mem_open(b, 0);
		OK(read_all(fp, 0, &mis, &e) == 0, "empty stream: 0 frames");
		fclose(fp);
	}
	free(b);
}

static void
test_bit_flips(void)
{
	size_t n, i;
	unsigned char *b = make_stream(1, 20, 4, 1, 6, &n);
	size_t undetected = 0;
	int bit, mis;
	rq_err e;

	for (i = 0; i < n; i++)
		for (bit = 0; bit < 8; bit++) {
			FILE *fp;
			long a;
			b[i] ^= (unsigned char)(1u << bit);
			fp = mem_open(b, n);
			a = read_all(fp, 0, &mis, &e);
			if (a >= 0)
				undetected++;
			fclose(fp);
			b[i] ^= (unsigned char)(1u << bit);
		}
	OK(undetected == 0, "each of the %zu single-bit flips in a %zu-byte "
	    "file detected: %zu missed", 8 * n, n, undetected);
	/* and the messages name what is wrong */
	b[0] ^= 1;
	{
		FILE *fp = mem_open(b, n);
		read_all(fp, 0, &mis, &e);
		OK(strstr(e.msg, "not an rgrd stream") != NULL, "bad magic: %s",
		    e.msg);
		fclose(fp);
	}
	b[0] ^= 1;
	b[8] = 2; /* version 2, header CRC fixed up */
	{
		uLong c = crc32(0L, b, 92);
		FILE *fp;
		b[92] = (unsigned char)c; b[93] = (unsigned char)(c >> 8);
		b[94] = (unsigned char)(c >> 16); b[95] = (unsigned char)(c >> 24);
		fp = mem_open(b, n);
		read_all(fp, 0, &mis, &e);
		OK(strstr(e.msg, "version 2") != NULL, "wrong version: %s",
		    e.msg);
		fclose(fp);
	}
	free(b);
	b = make_stream(1, 20, 4, 1, 6, &n);
	b[n - 30] ^= 0x10; /* inside the last block's stored bytes */
	{
		FILE *fp = mem_open(b, n);
		read_all(fp, 0, &mis, &e);
		OK(strstr(e.msg, "CRC mismatch") != NULL, "flipped data bit: %s",
		    e.msg);
		fclose(fp);
	}
	free(b);
}

static void
test_writer_refuses(void)
{
	char *buf = NULL;
	size_t n = 0;
	FILE *fp = open_memstream(&buf, &n);
	rgrd_writer *w;
	rq_err e;
	float s[4] = { 0 };
	rgrd_info in = { .nx = 2, .ny = 4, .nlayers = 1, .dx = 1, .dy = 1 };

	rgrd_writer_new(&w, fp, "mem", 0, &e);
	in.dx = 0;
	OK(rgrd_writer_begin(w, &in, "z", NULL, &e) == RQ_EARG, "dx = 0 "
	    "refused: %s", e.msg);
	in.dx = 1;
	OK(rgrd_writer_begin(w, &in, "z,mu", NULL, &e) == RQ_EARG,
	    "layer count mismatch refused: %s", e.msg);
	in.nlayers = 2;
	OK(rgrd_writer_begin(w, &in, "z,z", NULL, &e) == RQ_EARG,
	    "duplicate layer names refused: %s", e.msg);
	in.nlayers = 1;
	in.y0 = NAN;
	OK(rgrd_writer_begin(w, &in, "z", NULL, &e) == RQ_EARG,
	    "NaN origin refused");
	in.y0 = 0;
	OK(rgrd_writer_begin(w, &in, "z", NULL, &e) == RQ_OK, "valid begins");
	rgrd_writer_slice(w, s, &e);
	OK(rgrd_writer_end(w, &e) == RQ_EARG, "ending after 1 of 2 slices "
	    "refused: %s", e.msg);
	rgrd_writer_free(w);
	fclose(fp);
	free(buf);
}

/* A rough road of nx x ny x 2: a smooth surface plus uniform noise of
 * 1 cm (some 10^5 float32 ulps at 2 m: its two low bytes white noise)
 * in layer 0, a standard deviation of 1 mm with 0.1 mm noise in layer 1. */
static float
road_val(uint64_t i, uint32_t j, uint32_t l)
{
	uint64_t h = (i * 0x9E3779B97F4A7C15ull) ^ (j * 0xC2B2AE3D27D4EB4Full) ^
	    ((uint64_t)l << 56);
	double u;

	h ^= h >> 29;
	h *= 0xBF58476D1CE4E5B9ull;
	h ^= h >> 32;
	u = (double)(h % 1000003) / 1000003.0 - 0.5;
	if (l == 1)
		return (float)(1e-3 + 1e-4 * u);
	return (float)(2.1 + 0.02 * sin(0.3 * (double)i) * cos(0.2 * j) +
	    0.01 * u);
}

/* Writes a 3000 x 81 x 2 road frame at zlib level `level`. */
static unsigned char *
road_stream(int level, size_t *len, int *rc)
{
	char *buf = NULL;
	size_t n = 0;
	FILE *fp = open_memstream(&buf, &n);
	rgrd_writer *w;
	rq_err e;
	float s[2 * 81];
	rgrd_info in = { .nx = 3000, .ny = 81, .nlayers = 2, .dx = 0.02,
		.dy = 0.05 };
	uint64_t i;
	uint32_t j;

	*rc = rgrd_writer_new(&w, fp, "mem", level, &e);
	if (*rc == RQ_OK)
		*rc = rgrd_writer_begin(w, &in, "z,mu", NULL, &e);
	for (i = 0; *rc == RQ_OK && i < in.nx; i++) {
		for (j = 0; j < 2 * 81; j++)
			s[j] = road_val(i, j % 81, j / 81);
		*rc = rgrd_writer_slice(w, s, &e);
	}
	if (*rc == RQ_OK)
		*rc = rgrd_writer_end(w, &e);
	rgrd_writer_free(w);
	fclose(fp);
	*len = n;
	return (unsigned char *)buf;
}

static void
test_encodings(void)
{
	static const int levels[] = { 0, 1, 6, 9 };
	size_t n, sizes[4], k;
	rgrd_writer *w;
	rq_err e;

	for (k = 0; k < 4; k++) {
		int rc, ok = 1, got;
		unsigned char *b = road_stream(levels[k], &n, &rc);
		FILE *fp = mem_open(b, n);
		rgrd_reader *r;
		rgrd_info in;
		const float *s;
		uint64_t i = 0;
		uint32_t j;
		unsigned long mlen;

		sizes[k] = n;
		rgrd_reader_new(&r, fp, "mem", &e);
		got = rc == RQ_OK ? rgrd_reader_next(r, &in, &e) : -1;
		while (got == 1 && (got = rgrd_reader_slice(r, &s, &e)) == 1) {
			for (j = 0; j < 2 * 81; j++) {
				float v = road_val(i, j % 81, j / 81);
				if (memcmp(&s[j], &v, 4) != 0)
					ok = 0;
			}
			i++;
		}
		OK(rc == RQ_OK && got == 0 && ok && i == 3000, "level %d: a "
		    "3000 x 81 x 2 road round-trips bit for bit (%zu bytes)",
		    levels[k], n);
		rgrd_reader_free(r);
		fclose(fp);
		if (k == 0) {
			/* the first block's zlib stream starts (after the
			 * 2-byte zlib header) with plane 0, white noise: a
			 * stored deflate block, BTYPE 00 (RFC 1951 3.2.3) */
			mlen = (unsigned long)b[36] | (unsigned long)b[37] << 8;
			OK(((b[RGRD_HEADER_SIZE + mlen + 4 + 8 + 2] >> 1) & 3) == 0,
			    "default: the white-noise byte plane is stored");
		}
		free(b);
	}
	OK(sizes[0] <= sizes[1], "default no larger than level 1 on a rough "
	    "road (%zu <= %zu bytes)", sizes[0], sizes[1]);
	OK(rgrd_writer_new(&w, stdout, "x", 10, &e) == RQ_EARG && !w,
	    "level 10 refused: %s", e.msg);
	OK(rgrd_writer_new(&w, stdout, "x", -1, &e) == RQ_EARG && !w,
	    "level -1 refused");
}

int
main(void)
{
	test_round_trip();
	test_metadata();
	test_random_access();
	test_truncation();
	test_bit_flips();
	test_writer_refuses();
	test_encodings();
	return tap_done();
}
