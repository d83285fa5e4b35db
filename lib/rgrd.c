/*
 * rgrd.c — writer and streaming reader of the rgrd road-grid format.
 * The layout (all integers little-endian) is specified in rgrd(5):
 *
 *   frame   := header(96) metadata block* trailer(20)
 *   header  := magic "RGRD\r\n\032\n", u16 version, u16 header size,
 *              u32 flags, u64 nx, u32 ny, u16 nlayers, u16 0,
 *              u32 slices per block, u32 metadata length,
 *              f64 x0, y0, dx, dy, u64 index, u64 seed, u32 0,
 *              u32 CRC-32 of bytes 0..91
 *   metadata:= UTF-8 `key = value\n` lines, u32 CRC-32 of them
 *   block   := u32 stored length, u32 CRC-32 of the stored bytes,
 *              stored bytes = zlib stream of the block's slices
 *   trailer := "RGRDEND\n", u64 value count, u32 CRC-32 of bytes 0..15
 *
 * Both sides keep one zlib stream and one block buffer for their whole
 * life (deflateReset / inflateReset between blocks): nothing is
 * allocated per block.
 */
#define _POSIX_C_SOURCE 200809L
#include "rgrd.h"
#include "le.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <zlib.h>

/* The default encoding (level 0): Z_RLE at this level (zlib's run-length
 * matcher ignores the level's search parameters), planes above this
 * entropy in bits per byte stored (Huffman coding would save at most
 * (8 - H)/8 of them, < 0.6%, at the cost of coding every byte). */
#define RGRD_RLE_LEVEL 1
#define RGRD_STORE_ENTROPY 7.95
#define RGRD_MEM_LEVEL 8   /* zlib's default memLevel */

static const unsigned char rgrd_magic[8] = { 'R', 'G', 'R', 'D', '\r', '\n',
	0x1a, '\n' };
static const unsigned char rgrd_end[8] = { 'R', 'G', 'R', 'D', 'E', 'N', 'D',
	'\n' };

static uint32_t
crc(const void *p, size_t n)
{
	return (uint32_t)crc32(crc32(0L, Z_NULL, 0), p, (uInt)n);
}

static int
host_is_le(void)
{
	const uint16_t one = 1;

	return *(const unsigned char *)&one == 1;
}

/* Converts n float32 between host order and little-endian, in place. */
static void
swap_floats_if_be(unsigned char *p, size_t n)
{
	size_t i;
	unsigned char t;

	if (host_is_le())
		return;
	for (i = 0; i < n; i++, p += 4) {
		t = p[0]; p[0] = p[3]; p[3] = t;
		t = p[1]; p[1] = p[2]; p[2] = t;
	}
}

/* HDF5-style byte shuffle of n 4-byte values: byte b of value i goes to
 * b*n + i.  Groups sign/exponent bytes together, which deflate likes. */
static void
shuffle4(unsigned char *dst, const unsigned char *src, size_t n)
{
	size_t i;

	for (i = 0; i < n; i++) {
		dst[i] = src[4 * i];
		dst[n + i] = src[4 * i + 1];
		dst[2 * n + i] = src[4 * i + 2];
		dst[3 * n + i] = src[4 * i + 3];
	}
}

static void
unshuffle4(unsigned char *dst, const unsigned char *src, size_t n)
{
	size_t i;

	for (i = 0; i < n; i++) {
		dst[4 * i] = src[i];
		dst[4 * i + 1] = src[n + i];
		dst[4 * i + 2] = src[2 * n + i];
		dst[4 * i + 3] = src[3 * n + i];
	}
}

/* Counts comma-separated layer names; -1 if one is empty, invalid or
 * repeated, or the first is not "z". */
static int
count_layers(const char *layers)
{
	char names[RGRD_MAX_LAYERS][KV_KEY_MAX + 1];
	const char *p = layers, *q;
	int n = 0, i;

	for (;;) {
		size_t len;
		q = strchr(p, ',');
		len = q ? (size_t)(q - p) : strlen(p);
		if (n == RGRD_MAX_LAYERS || len == 0 || len > KV_KEY_MAX)
			return -1;
		memcpy(names[n], p, len);
		names[n][len] = '\0';
		if (!kv_key_ok(names[n]))
			return -1;
		for (i = 0; i < n; i++)
			if (strcmp(names[i], names[n]) == 0)
				return -1;
		if (n == 0 && strcmp(names[0], "z") != 0)
			return -1;  /* layer 0 is the elevation */
		n++;
		if (!q)
			return n;
		p = q + 1;
	}
}

int
rgrd_layer_index(const char *layers, const char *name)
{
	const char *p = layers, *q;
	size_t len = strlen(name);
	int k = 0;

	for (;; k++) {
		q = strchr(p, ',');
		if ((q ? (size_t)(q - p) : strlen(p)) == len &&
		    strncmp(p, name, len) == 0)
			return k;
		if (!q)
			return -1;
		p = q + 1;
	}
}

int
rgrd_is_magic(const unsigned char *buf, size_t n)
{
	return n >= 8 && memcmp(buf, rgrd_magic, 8) == 0;
}

/* Checks the geometry a header can carry; msg gets the reason. */
static int
info_problem(const rgrd_info *in, char *msg, size_t cap)
{
	uint64_t slice_bytes;

	if (in->nx < 1 || in->nx > ((uint64_t)1 << 40))
		return snprintf(msg, cap, "nx = %llu out of range 1..2^40",
		    (unsigned long long)in->nx), -1;
	if (in->ny < 1 || in->ny > RGRD_MAX_NY)
		return snprintf(msg, cap, "ny = %lu out of range 1..%u",
		    (unsigned long)in->ny, RGRD_MAX_NY), -1;
	if (in->nlayers < 1 || in->nlayers > RGRD_MAX_LAYERS)
		return snprintf(msg, cap, "%lu layers, out of range 1..%d",
		    (unsigned long)in->nlayers, RGRD_MAX_LAYERS), -1;
	if (!isfinite(in->x0) || !isfinite(in->y0) || !isfinite(in->dx) ||
	    !isfinite(in->dy) || !(in->dx > 0) || !(in->dy > 0))
		return snprintf(msg, cap, "origin and spacing must be finite "
		    "with dx, dy > 0 (x0 %g, y0 %g, dx %g, dy %g)", in->x0,
		    in->y0, in->dx, in->dy), -1;
	if (!isfinite(in->x0 + (double)(in->nx - 1) * in->dx) ||
	    !isfinite(in->y0 + (double)(in->ny - 1) * in->dy))
		return snprintf(msg, cap, "grid extent overflows"), -1;
	if ((double)in->nx * in->ny * in->nlayers > RGRD_MAX_VALUES)
		return snprintf(msg, cap, "%llu x %lu x %lu values exceed 2^62",
		    (unsigned long long)in->nx, (unsigned long)in->ny,
		    (unsigned long)in->nlayers), -1;
	slice_bytes = (uint64_t)in->ny * in->nlayers * 4;
	if (in->slices_per_block < 1 ||
	    slice_bytes * in->slices_per_block > RGRD_MAX_BLOCK_RAW)
		return snprintf(msg, cap, "%lu slices per block of %llu bytes "
		    "each exceeds the block limit of %u bytes",
		    (unsigned long)in->slices_per_block,
		    (unsigned long long)slice_bytes, RGRD_MAX_BLOCK_RAW), -1;
	if (in->flags & ~RGRD_FLAG_SHUFFLE)
		return snprintf(msg, cap, "unknown flags 0x%lx",
		    (unsigned long)in->flags), -1;
	return 0;
}

/* ======================= writer ======================= */
struct rgrd_writer {
	FILE *fp;
	char *name;
	int level;
	z_stream zs;
	int zs_ready;
	rgrd_info info;
	int in_frame;
	uint64_t slices;       /* slices written in this frame */
	uint32_t in_block;     /* slices in the pending block */
	size_t slice_floats;
	unsigned char *raw;    /* pending block, little-endian floats */
	unsigned char *shuf;
	unsigned char *out;
	size_t cap_raw, cap_out;
};

int
rgrd_writer_new(rgrd_writer **out, FILE *fp, const char *name, int level,
    rq_err *e)
{
	rgrd_writer *w;

	*out = NULL;
	if (level < 0 || level > 9)
		return rq_err_set(e, RQ_EARG, "zlib level %d not in 0..9", level);
	if (!(w = calloc(1, sizeof *w)) ||
	    !(w->name = strdup(name ? name : "<stdout>"))) {
		free(w);
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	}
	w->fp = fp;
	w->level = level;
	if (deflateInit2(&w->zs, level ? level : RGRD_RLE_LEVEL, Z_DEFLATED,
	    MAX_WBITS, RGRD_MEM_LEVEL, level ? Z_DEFAULT_STRATEGY : Z_RLE) !=
	    Z_OK) {
		free(w->name);
		free(w);
		return rq_err_set(e, RQ_ENOMEM, "zlib: deflateInit failed");
	}
	w->zs_ready = 1;
	*out = w;
	return RQ_OK;
}

void
rgrd_writer_free(rgrd_writer *w)
{
	if (!w)
		return;
	if (w->zs_ready)
		deflateEnd(&w->zs);
	free(w->raw);
	free(w->shuf);
	free(w->out);
	free(w->name);
	free(w);
}

static int
wr(rgrd_writer *w, const void *p, size_t n, rq_err *e)
{
	if (n && fwrite(p, 1, n, w->fp) != n)
		return rq_err_sys(e, "%s: write error", w->name);
	return RQ_OK;
}

int
rgrd_writer_begin(rgrd_writer *w, const rgrd_info *info, const char *layers,
    const kv_list *meta, rq_err *e)
{
	unsigned char h[RGRD_HEADER_SIZE], c4[4];
	char why[256];
	rgrd_info in = *info;
	size_t slice_bytes, need, mlen = 0, i;
	char *mtext, *p;
	int nl, rc;

	if (w->in_frame)
		return rq_err_set(e, RQ_EARG, "%s: previous frame not ended",
		    w->name);
	nl = count_layers(layers);
	if (nl < 0)
		return rq_err_set(e, RQ_EARG, "bad layer list '%s'", layers);
	if ((uint32_t)nl != in.nlayers)
		return rq_err_set(e, RQ_EARG, "layer list '%s' names %d layers, "
		    "the grid has %lu", layers, nl, (unsigned long)in.nlayers);
	in.flags = RGRD_FLAG_SHUFFLE;
	slice_bytes = (size_t)in.ny * in.nlayers * 4;
	if (in.ny >= 1 && in.ny <= RGRD_MAX_NY && in.nlayers >= 1 &&
	    in.nlayers <= RGRD_MAX_LAYERS && in.slices_per_block == 0) {
		in.slices_per_block = (uint32_t)(RGRD_TARGET_BLOCK_RAW /
		    slice_bytes);
		if (in.slices_per_block < 1)
			in.slices_per_block = 1;
		if (in.nx >= 1 && in.slices_per_block > in.nx)
			in.slices_per_block = (uint32_t)in.nx;
	}
	if (info_problem(&in, why, sizeof why) != 0)
		return rq_err_set(e, RQ_EARG, "%s: cannot write grid: %s",
		    w->name, why);
	/* metadata text: layers first, then the caller's entries */
	mlen = strlen("layers = \n") + strlen(layers);
	if (meta)
		for (i = 0; i < meta->n; i++) {
			if (strcmp(meta->key[i], "layers") == 0)
				continue;
			mlen += strlen(meta->key[i]) + strlen(meta->val[i]) + 4;
		}
	if (mlen > RGRD_MAX_META)
		return rq_err_set(e, RQ_EARG, "%s: metadata of %zu bytes exceeds "
		    "%u", w->name, mlen, RGRD_MAX_META);
	if (!(mtext = malloc(mlen + 1)))
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	p = mtext + sprintf(mtext, "layers = %s\n", layers);
	if (meta)
		for (i = 0; i < meta->n; i++)
			if (strcmp(meta->key[i], "layers") != 0)
				p += sprintf(p, "%s = %s\n", meta->key[i],
				    meta->val[i]);
	mlen = (size_t)(p - mtext);

	need = slice_bytes * in.slices_per_block;
	if (need > w->cap_raw) {
		unsigned char *a = realloc(w->raw, need), *b;
		if (!a) {
			free(mtext);
			return rq_err_set(e, RQ_ENOMEM, "out of memory");
		}
		w->raw = a;
		if (!(b = realloc(w->shuf, need))) {
			free(mtext);
			return rq_err_set(e, RQ_ENOMEM, "out of memory");
		}
		w->shuf = b;
		w->cap_raw = need;
	}
	need = deflateBound(&w->zs, (uLong)need);
	if (need > w->cap_out) {
		unsigned char *a = realloc(w->out, need);
		if (!a) {
			free(mtext);
			return rq_err_set(e, RQ_ENOMEM, "out of memory");
		}
		w->out = a;
		w->cap_out = need;
	}

	memset(h, 0, sizeof h);
	memcpy(h, rgrd_magic, 8);
	le_put16(h + 8, RGRD_VERSION);
	le_put16(h + 10, RGRD_HEADER_SIZE);
	le_put32(h + 12, in.flags);
	le_put64(h + 16, in.nx);
	le_put32(h + 24, in.ny);
	le_put16(h + 28, (uint16_t)in.nlayers);
	le_put32(h + 32, in.slices_per_block);
	le_put32(h + 36, (uint32_t)mlen);
	le_put_f64(h + 40, in.x0);
	le_put_f64(h + 48, in.y0);
	le_put_f64(h + 56, in.dx);
	le_put_f64(h + 64, in.dy);
	le_put64(h + 72, in.index);
	le_put64(h + 80, in.seed);
	le_put32(h + 92, crc(h, 92));
	le_put32(c4, crc(mtext, mlen));
	rc = wr(w, h, sizeof h, e);
	if (rc == RQ_OK)
		rc = wr(w, mtext, mlen, e);
	if (rc == RQ_OK)
		rc = wr(w, c4, 4, e);
	free(mtext);
	if (rc != RQ_OK)
		return rc;
	w->info = in;
	w->in_frame = 1;
	w->slices = 0;
	w->in_block = 0;
	w->slice_floats = (size_t)in.ny * in.nlayers;
	return RQ_OK;
}

/* Shannon entropy, bits per byte, of the n bytes at p (n > 0). */
static double
byte_entropy(const unsigned char *p, size_t n)
{
	size_t h[4][256] = { { 0 } }, i;
	double H = 0;
	int c;

	for (i = 0; i + 4 <= n; i += 4) {   /* four tables: no store stalls */
		h[0][p[i]]++;
		h[1][p[i + 1]]++;
		h[2][p[i + 2]]++;
		h[3][p[i + 3]]++;
	}
	for (; i < n; i++)
		h[0][p[i]]++;
	for (c = 0; c < 256; c++) {
		size_t k = h[0][c] + h[1][c] + h[2][c] + h[3][c];
		if (k) {
			double q = (double)k / (double)n;
			H -= q * log2(q);
		}
	}
	return H;
}

/* Deflates the pending block into w->out.  An explicit level: one
 * deflate call over the shuffled block (zlib's default strategy).  The
 * default (level 0): each of the four byte planes in turn, a plane whose
 * byte entropy exceeds RGRD_STORE_ENTROPY (the low mantissa bytes of a
 * rough surface: white noise) as stored deflate blocks, the others with
 * Z_RLE; one zlib stream either way (rgrd(5) unchanged). */
static int
deflate_block(rgrd_writer *w, size_t nfl, rq_err *e)
{
	int zrc, p;

	if (deflateReset(&w->zs) != Z_OK)
		return rq_err_set(e, RQ_ENOMEM, "zlib: deflateReset failed");
	w->zs.next_out = w->out;
	w->zs.avail_out = (uInt)w->cap_out;
	if (w->level > 0) {
		w->zs.next_in = w->shuf;
		w->zs.avail_in = (uInt)(nfl * 4);
		zrc = deflate(&w->zs, Z_FINISH);
	} else
		for (p = 0, zrc = Z_OK; p < 4 && zrc == Z_OK; p++) {
			const unsigned char *plane = w->shuf + (size_t)p * nfl;
			int store = byte_entropy(plane, nfl) > RGRD_STORE_ENTROPY;
			/* deflateParams flushes what came before (Z_BLOCK) */
			if (deflateParams(&w->zs, store ? 0 : RGRD_RLE_LEVEL,
			    Z_RLE) != Z_OK)
				return rq_err_set(e, RQ_ECOMPUTE, "zlib: "
				    "deflateParams failed");
			w->zs.next_in = (unsigned char *)plane;
			w->zs.avail_in = (uInt)nfl;
			zrc = deflate(&w->zs, p == 3 ? Z_FINISH : Z_NO_FLUSH);
		}
	if (zrc != Z_STREAM_END)
		return rq_err_set(e, RQ_ECOMPUTE, "zlib: deflate failed (%d)",
		    zrc);
	return RQ_OK;
}

static int
flush_block(rgrd_writer *w, rq_err *e)
{
	size_t nfl = w->slice_floats * w->in_block;
	unsigned char bh[8];
	int rc;

	shuffle4(w->shuf, w->raw, nfl);
	if ((rc = deflate_block(w, nfl, e)) != RQ_OK)
		return rc;
	le_put32(bh, (uint32_t)w->zs.total_out);
	le_put32(bh + 4, crc(w->out, w->zs.total_out));
	if ((rc = wr(w, bh, 8, e)) != RQ_OK ||
	    (rc = wr(w, w->out, w->zs.total_out, e)) != RQ_OK)
		return rc;
	w->in_block = 0;
	return RQ_OK;
}

int
rgrd_writer_slice(rgrd_writer *w, const float *slice, rq_err *e)
{
	unsigned char *dst;

	if (!w->in_frame)
		return rq_err_set(e, RQ_EARG, "%s: slice outside a frame",
		    w->name);
	if (w->slices == w->info.nx)
		return rq_err_set(e, RQ_EARG, "%s: more than nx = %llu slices",
		    w->name, (unsigned long long)w->info.nx);
	dst = w->raw + w->in_block * w->slice_floats * 4;
	memcpy(dst, slice, w->slice_floats * 4);
	swap_floats_if_be(dst, w->slice_floats);
	w->in_block++;
	w->slices++;
	if (w->in_block == w->info.slices_per_block)
		return flush_block(w, e);
	return RQ_OK;
}

int
rgrd_writer_end(rgrd_writer *w, rq_err *e)
{
	unsigned char t[RGRD_TRAILER_SIZE];
	int rc;

	if (!w->in_frame)
		return rq_err_set(e, RQ_EARG, "%s: no frame to end", w->name);
	if (w->slices != w->info.nx)
		return rq_err_set(e, RQ_EARG, "%s: frame ended after %llu of "
		    "%llu slices", w->name, (unsigned long long)w->slices,
		    (unsigned long long)w->info.nx);
	if (w->in_block && (rc = flush_block(w, e)) != RQ_OK)
		return rc;
	memcpy(t, rgrd_end, 8);
	le_put64(t + 8, w->info.nx * w->info.ny * w->info.nlayers);
	le_put32(t + 16, crc(t, 16));
	w->in_frame = 0;
	return wr(w, t, sizeof t, e);
}

/* ======================= reader ======================= */
struct rgrd_reader {
	FILE *fp;
	char *name;
	int seekable;
	uint64_t off;          /* stream offset of the next byte to read */
	uint64_t next_ordinal; /* ordinal of the frame next() returns */
	uint64_t frame_no;     /* ordinal of the current frame */
	uint64_t frame_off;    /* its offset */
	z_stream zs;
	int zs_ready;
	int in_frame;          /* header read, trailer not yet */
	rgrd_info info;
	kv_list meta;
	size_t slice_floats;
	uint64_t block_no, nblocks;
	uint64_t slices_out;   /* slices handed out in this frame */
	uint32_t block_slices; /* slices in the loaded block */
	uint32_t block_pos;    /* next slice to hand out from it */
	unsigned char *stored, *shuf;
	float *raw;
	size_t cap_stored, cap_raw, cap_rawf;
};

int
rgrd_reader_new(rgrd_reader **out, FILE *fp, const char *name, rq_err *e)
{
	rgrd_reader *r;
	off_t pos;

	*out = NULL;
	if (!(r = calloc(1, sizeof *r)) ||
	    !(r->name = strdup(name ? name : "<stdin>"))) {
		free(r);
		return rq_err_set(e, RQ_ENOMEM, "out of memory");
	}
	r->fp = fp;
	pos = ftello(fp);
	r->seekable = pos >= 0 && fseeko(fp, pos, SEEK_SET) == 0;
	r->off = pos > 0 ? (uint64_t)pos : 0;
	if (inflateInit(&r->zs) != Z_OK) {
		free(r->name);
		free(r);
		return rq_err_set(e, RQ_ENOMEM, "zlib: inflateInit failed");
	}
	r->zs_ready = 1;
	*out = r;
	return RQ_OK;
}

void
rgrd_reader_free(rgrd_reader *r)
{
	if (!r)
		return;
	if (r->zs_ready)
		inflateEnd(&r->zs);
	kv_free(&r->meta);
	free(r->stored);
	free(r->shuf);
	free(r->raw);
	free(r->name);
	free(r);
}

const kv_list *
rgrd_reader_meta(const rgrd_reader *r)
{
	return &r->meta;
}

uint64_t
rgrd_reader_frame_no(const rgrd_reader *r)
{
	return r->frame_no;
}

/* Reads exactly n bytes.  RQ_OK; RQ_EDATA naming `what` on a short
 * read (truncation); RQ_EIO on a read error.  *got may be NULL. */
static int
rd(rgrd_reader *r, void *p, size_t n, const char *what, size_t *got,
    rq_err *e)
{
	size_t k = n ? fread(p, 1, n, r->fp) : 0;

	if (got)
		*got = k;
	r->off += k;
	if (k == n)
		return RQ_OK;
	if (ferror(r->fp))
		return rq_err_sys(e, "%s: read error", r->name);
	return rq_err_set(e, RQ_EDATA, "%s: frame %llu: truncated in %s at "
	    "byte offset %llu (%zu of %zu bytes present)", r->name,
	    (unsigned long long)r->frame_no, what,
	    (unsigned long long)(r->off - k), k, n);
}

/* Skips n bytes: seeks on a file, reads otherwise; truncation is an
 * error either way (a seek past the end is caught by the next read). */
static int
skip_bytes(rgrd_reader *r, uint64_t n, const char *what, rq_err *e)
{
	unsigned char buf[8192];

	if (r->seekable && n > sizeof buf) {
		if (fseeko(r->fp, (off_t)n, SEEK_CUR) != 0)
			return rq_err_sys(e, "%s: seek error", r->name);
		r->off += n;
		return RQ_OK;
	}
	while (n) {
		size_t k = n < sizeof buf ? (size_t)n : sizeof buf;
		int rc = rd(r, buf, k, what, NULL, e);
		if (rc != RQ_OK)
			return rc;
		n -= k;
	}
	return RQ_OK;
}

static int
ensure(void *pp, size_t *cap, size_t need, rq_err *e)
{
	void **p = pp;
	void *q;

	if (need <= *cap)
		return RQ_OK;
	if (!(q = realloc(*p, need)))
		return rq_err_set(e, RQ_ENOMEM, "out of memory for a %zu-byte "
		    "block", need);
	*p = q;
	*cap = need;
	return RQ_OK;
}

/* Parses the metadata text into r->meta and checks `layers`. */
static int
parse_meta(rgrd_reader *r, const char *t, size_t n, rq_err *e)
{
	size_t a = 0, b, line = 0;
	const char *layers;
	int nl;

	kv_free(&r->meta);
	while (a < n) {
		line++;
		size_t c;
		for (b = a; b < n && t[b] != '\n'; b++)
			;
		for (c = a; c < b && (t[c] == ' ' || t[c] == '\t' ||
		    t[c] == '\r'); c++)
			;
		if (c < b && kv_parse_line(&r->meta, t + a, b - a, e) != RQ_OK)
			return rq_err_prefix(e, "%s: frame %llu: metadata line "
			    "%zu: ", r->name, (unsigned long long)r->frame_no,
			    line);
		a = b + 1;
	}
	if (!(layers = kv_get(&r->meta, "layers")))
		return rq_err_set(e, RQ_EDATA, "%s: frame %llu: metadata has "
		    "no 'layers' entry", r->name,
		    (unsigned long long)r->frame_no);
	nl = count_layers(layers);
	if (nl < 0 || (uint32_t)nl != r->info.nlayers)
		return rq_err_set(e, RQ_EDATA, "%s: frame %llu: metadata "
		    "'layers = %s' does not name the header's %lu layers",
		    r->name, (unsigned long long)r->frame_no, layers,
		    (unsigned long)r->info.nlayers);
	return RQ_OK;
}

/* Reads and checks a frame header.  1 ok, 0 clean EOF, < 0 error.
 * With want_meta == 0 the metadata bytes are skipped unparsed (but their
 * length is checked). */
static int
read_header(rgrd_reader *r, int want_meta, rq_err *e)
{
	unsigned char h[RGRD_HEADER_SIZE], c4[4];
	char why[256], *mtext;
	rgrd_info in;
	uint32_t mlen, ver, hsz;
	size_t got;
	int rc;

	r->frame_no = r->next_ordinal;
	r->frame_off = r->off;
	got = fread(h, 1, 8, r->fp);
	r->off += got;
	if (got == 0 && !ferror(r->fp))
		return 0;
	if (got < 8) {
		if (ferror(r->fp))
			return rq_err_sys(e, "%s: read error", r->name);
		return rq_err_set(e, RQ_EDATA, "%s: frame %llu: truncated in "
		    "the header at byte offset %llu (%zu of %d bytes present)",
		    r->name, (unsigned long long)r->frame_no,
		    (unsigned long long)r->frame_off, got, RGRD_HEADER_SIZE);
	}
	if (memcmp(h, rgrd_magic, 8) != 0)
		return rq_err_set(e, RQ_EDATA, r->frame_no == 0 ?
		    "%s: not an rgrd stream (bad magic at byte offset %llu)" :
		    "%s: bad magic at byte offset %llu: garbage after the "
		    "last frame, or a corrupt stream", r->name,
		    (unsigned long long)r->frame_off);
	if ((rc = rd(r, h + 8, RGRD_HEADER_SIZE - 8, "the header", NULL, e)))
		return rc;
	ver = le_get16(h + 8);
	hsz = le_get16(h + 10);
	if (le_get32(h + 92) != crc(h, 92))
		return rq_err_set(e, RQ_EDATA, "%s: frame %llu: header CRC "
		    "mismatch at byte offset %llu (corrupt header)", r->name,
		    (unsigned long long)r->frame_no,
		    (unsigned long long)r->frame_off);
	if (ver != RGRD_VERSION)
		return rq_err_set(e, RQ_EDATA, "%s: frame %llu: rgrd version "
		    "%lu, this reader knows version %d", r->name,
		    (unsigned long long)r->frame_no, (unsigned long)ver,
		    RGRD_VERSION);
	if (hsz != RGRD_HEADER_SIZE || le_get16(h + 30) != 0 || le_get32(h + 88) != 0)
		return rq_err_set(e, RQ_EDATA, "%s: frame %llu: impossible "
		    "header (size %lu, reserved fields not zero)", r->name,
		    (unsigned long long)r->frame_no, (unsigned long)hsz);
	in.flags = le_get32(h + 12);
	in.nx = le_get64(h + 16);
	in.ny = le_get32(h + 24);
	in.nlayers = le_get16(h + 28);
	in.slices_per_block = le_get32(h + 32);
	mlen = le_get32(h + 36);
	in.x0 = le_get_f64(h + 40);
	in.y0 = le_get_f64(h + 48);
	in.dx = le_get_f64(h + 56);
	in.dy = le_get_f64(h + 64);
	in.index = le_get64(h + 72);
	in.seed = le_get64(h + 80);
	if (info_problem(&in, why, sizeof why) != 0)
		return rq_err_set(e, RQ_EDATA, "%s: frame %llu: impossible "
		    "header: %s", r->name, (unsigned long long)r->frame_no, why);
	if (mlen > RGRD_MAX_META)
		return rq_err_set(e, RQ_EDATA, "%s: frame %llu: impossible "
		    "header: metadata length %lu exceeds %u", r->name,
		    (unsigned long long)r->frame_no, (unsigned long)mlen,
		    RGRD_MAX_META);
	r->info = in;
	if (want_meta) {
		if (!(mtext = malloc((size_t)mlen + 1)))
			return rq_err_set(e, RQ_ENOMEM, "out of memory");
		rc = rd(r, mtext, mlen, "the metadata", NULL, e);
		if (rc == RQ_OK)
			rc = rd(r, c4, 4, "the metadata CRC", NULL, e);
		if (rc == RQ_OK && le_get32(c4) != crc(mtext, mlen))
			rc = rq_err_set(e, RQ_EDATA, "%s: frame %llu: metadata "
			    "CRC mismatch (corrupt metadata)", r->name,
			    (unsigned long long)r->frame_no);
		if (rc == RQ_OK && memchr(mtext, '\0', mlen))
			rc = rq_err_set(e, RQ_EDATA, "%s: frame %llu: NUL "
			    "byte in metadata", r->name,
			    (unsigned long long)r->frame_no);
		if (rc == RQ_OK)
			rc = parse_meta(r, mtext, mlen, e);
		free(mtext);
		if (rc != RQ_OK)
			return rc;
	} else if ((rc = skip_bytes(r, (uint64_t)mlen + 4, "the metadata",
	    e)) != RQ_OK)
		return rc;
	r->slice_floats = (size_t)in.ny * in.nlayers;
	r->nblocks = (in.nx + in.slices_per_block - 1) / in.slices_per_block;
	r->block_no = 0;
	r->slices_out = 0;
	r->block_slices = r->block_pos = 0;
	r->in_frame = 1;
	r->next_ordinal++;
	return 1;
}

/* Slices in block b of the current frame. */
static uint32_t
block_len(const rgrd_reader *r, uint64_t b)
{
	uint64_t first = b * r->info.slices_per_block;
	uint64_t left = r->info.nx - first;

	return left < r->info.slices_per_block ? (uint32_t)left :
	    r->info.slices_per_block;
}

/* Reads block header and stored bytes of the next block; inflates unless
 * skip.  With skip on a seekable stream, the stored bytes are seeked
 * over (no CRC check). */
static int
load_block(rgrd_reader *r, int skip, rq_err *e)
{
	unsigned char bh[8];
	char what[96];
	uint32_t nsl = block_len(r, r->block_no);
	size_t raw_bytes = (size_t)nsl * r->slice_floats * 4;
	uint32_t slen, scrc;
	uint64_t boff = r->off;
	int rc, zrc;

	snprintf(what, sizeof what, "block %llu of %llu",
	    (unsigned long long)r->block_no + 1,
	    (unsigned long long)r->nblocks);
	if ((rc = rd(r, bh, 8, what, NULL, e)) != RQ_OK)
		return rc;
	slen = le_get32(bh);
	scrc = le_get32(bh + 4);
	if (slen < 8 || slen > RGRD_STORED_MAX(raw_bytes))
		return rq_err_set(e, RQ_EDATA, "%s: frame %llu: %s at byte "
		    "offset %llu: impossible stored length %lu for %zu bytes",
		    r->name, (unsigned long long)r->frame_no, what,
		    (unsigned long long)boff, (unsigned long)slen, raw_bytes);
	if (skip && r->seekable) {
		if ((rc = skip_bytes(r, slen, what, e)) != RQ_OK)
			return rc;
		r->block_no++;
		return RQ_OK;
	}
	if ((rc = ensure(&r->stored, &r->cap_stored, slen, e)) != RQ_OK)
		return rc;
	if ((rc = rd(r, r->stored, slen, what, NULL, e)) != RQ_OK)
		return rc;
	if (crc(r->stored, slen) != scrc)
		return rq_err_set(e, RQ_EDATA, "%s: frame %llu: %s at byte "
		    "offset %llu: CRC mismatch (corrupt data)", r->name,
		    (unsigned long long)r->frame_no, what,
		    (unsigned long long)boff);
	if (skip) {
		r->block_no++;
		return RQ_OK;
	}
	if ((rc = ensure(&r->shuf, &r->cap_raw, raw_bytes, e)) != RQ_OK)
		return rc;
	if (raw_bytes > r->cap_rawf) {
		float *q = realloc(r->raw, raw_bytes);
		if (!q)
			return rq_err_set(e, RQ_ENOMEM, "out of memory");
		r->raw = q;
		r->cap_rawf = raw_bytes;
	}
	inflateReset(&r->zs);
	r->zs.next_in = r->stored;
	r->zs.avail_in = slen;
	r->zs.next_out = r->shuf;
	r->zs.avail_out = (uInt)raw_bytes;
	zrc = inflate(&r->zs, Z_FINISH);
	if (zrc != Z_STREAM_END || r->zs.total_out != raw_bytes ||
	    r->zs.avail_in != 0)
		return rq_err_set(e, RQ_EDATA, "%s: frame %llu: %s at byte "
		    "offset %llu: bad compressed data (%s)", r->name,
		    (unsigned long long)r->frame_no, what,
		    (unsigned long long)boff, zrc == Z_STREAM_END ?
		    "wrong inflated length" : (r->zs.msg ? r->zs.msg :
		    "inflate failed"));
	if (r->info.flags & RGRD_FLAG_SHUFFLE)
		unshuffle4((unsigned char *)r->raw, r->shuf, raw_bytes / 4);
	else
		memcpy(r->raw, r->shuf, raw_bytes);
	swap_floats_if_be((unsigned char *)r->raw, raw_bytes / 4);
	r->block_no++;
	r->block_slices = nsl;
	r->block_pos = 0;
	return RQ_OK;
}

static int
read_trailer(rgrd_reader *r, rq_err *e)
{
	unsigned char t[RGRD_TRAILER_SIZE];
	uint64_t toff = r->off;
	int rc;

	if ((rc = rd(r, t, sizeof t, "the end marker", NULL, e)) != RQ_OK)
		return rc;
	if (memcmp(t, rgrd_end, 8) != 0 || le_get32(t + 16) != crc(t, 16))
		return rq_err_set(e, RQ_EDATA, "%s: frame %llu: bad end marker "
		    "at byte offset %llu (corrupt or extra data)", r->name,
		    (unsigned long long)r->frame_no, (unsigned long long)toff);
	if (le_get64(t + 8) != r->info.nx * r->info.ny * r->info.nlayers)
		return rq_err_set(e, RQ_EDATA, "%s: frame %llu: end marker "
		    "counts %llu values, the header %llu", r->name,
		    (unsigned long long)r->frame_no,
		    (unsigned long long)le_get64(t + 8), (unsigned long long)
		    (r->info.nx * r->info.ny * r->info.nlayers));
	r->in_frame = 0;
	return RQ_OK;
}

/* Skips the rest of the current frame (seeking over the blocks of a
 * seekable file, reading and CRC-checking them otherwise). */
static int
finish_frame(rgrd_reader *r, rq_err *e)
{
	int rc;

	while (r->block_no < r->nblocks)
		if ((rc = load_block(r, 1, e)) != RQ_OK)
			return rc;
	return read_trailer(r, e);
}

int
rgrd_reader_next(rgrd_reader *r, rgrd_info *info, rq_err *e)
{
	int rc;

	if (r->in_frame && (rc = finish_frame(r, e)) != RQ_OK)
		return rc;
	rc = read_header(r, 1, e);
	if (rc == 1 && info)
		*info = r->info;
	return rc;
}

int
rgrd_reader_slice(rgrd_reader *r, const float **slice, rq_err *e)
{
	int rc;

	if (!r->in_frame)
		return 0;
	if (r->slices_out == r->info.nx) {
		if ((rc = read_trailer(r, e)) != RQ_OK)
			return rc;
		return 0;
	}
	if (r->block_pos == r->block_slices &&
	    (rc = load_block(r, 0, e)) != RQ_OK)
		return rc;
	*slice = r->raw + (size_t)r->block_pos * r->slice_floats;
	r->block_pos++;
	r->slices_out++;
	return 1;
}

int
rgrd_reader_skip_to(rgrd_reader *r, uint64_t k, rq_err *e)
{
	int rc;

	if (r->in_frame && (rc = finish_frame(r, e)) != RQ_OK)
		return rc;
	if (k < r->next_ordinal)
		return rq_err_set(e, RQ_EARG, "%s: cannot go back to frame %llu",
		    r->name, (unsigned long long)k);
	while (r->next_ordinal < k) {
		rc = read_header(r, 0, e);
		if (rc == 0)
			return rq_err_set(e, RQ_EDATA, "%s: the stream has "
			    "only %llu frame%s", r->name,
			    (unsigned long long)r->next_ordinal,
			    r->next_ordinal == 1 ? "" : "s");
		if (rc < 0 || (rc = finish_frame(r, e)) != RQ_OK)
			return rc;
	}
	return RQ_OK;
}
