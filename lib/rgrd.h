/*
 * rgrd.h — the roaduq road-grid stream: float32 layers on a regular
 * x-y grid, x-slice by x-slice, in CRC-checked zlib blocks; one frame per
 * road realization, frames back to back.  The byte layout is specified in
 * rgrd(5) (man/man5/rgrd.5); this header is the C interface.
 *
 * Grid: node (i, j) is at x = x0 + i dx, y = y0 + j dy, i < nx, j < ny.
 * A slice is the nlayers * ny floats of one i: layer 0 (z, elevation,
 * metres) for j = 0..ny-1, then layer 1 (e.g. mu), and so on.  NaN marks
 * a missing node.
 *
 * Writer: rgrd_writer_begin / _slice (nx times) / _end per frame.
 * Reader: rgrd_reader_next starts a frame, rgrd_reader_slice hands out
 * its slices one at a time; memory is one compressed block (bounded by
 * RGRD_MAX_BLOCK_RAW), whatever nx is.  Every read is checked: magic,
 * version, header CRC, impossible sizes, metadata CRC, each block's CRC
 * and inflated length, the trailer's CRC and value count, and
 * truncation anywhere, each reported with the file name, frame number and
 * byte offset.
 */
#ifndef RQ_RGRD_H
#define RQ_RGRD_H

#include <stdint.h>
#include <stdio.h>

#include "err.h"
#include "kv.h"

#define RGRD_VERSION 1
#define RGRD_HEADER_SIZE 96
#define RGRD_TRAILER_SIZE 20
#define RGRD_MAX_LAYERS 16
#define RGRD_MAX_NY (1u << 24)
#define RGRD_MAX_META (1u << 20)          /* metadata bytes */
#define RGRD_MAX_BLOCK_RAW (64u << 20)    /* inflated bytes per block */
#define RGRD_TARGET_BLOCK_RAW (256u << 10) /* writer's default block size */
#define RGRD_FLAG_SHUFFLE 1u              /* bytes of each block shuffled */
#define RGRD_MAX_VALUES 4611686018427387904.0 /* 2^62 values per frame */
/* Largest stored length a block of n raw bytes may have (well above
 * zlib's compressBound, the same rule for every reader). */
#define RGRD_STORED_MAX(n) ((uint64_t)(n) + (uint64_t)(n) / 16 + 64)

typedef struct rgrd_info {
	uint64_t nx;        /* number of x-slices, >= 1 */
	uint32_t ny;        /* nodes per slice per layer, >= 1 */
	uint32_t nlayers;   /* 1..RGRD_MAX_LAYERS */
	double x0, y0;      /* first node, metres */
	double dx, dy;      /* spacing, metres, > 0 */
	uint64_t index;     /* realization index */
	uint64_t seed;      /* master seed of the realization (0 if none) */
	uint32_t flags;     /* RGRD_FLAG_* (reader: as stored) */
	uint32_t slices_per_block; /* 0 for the writer's default */
} rgrd_info;

/* ---- writer ---- */
typedef struct rgrd_writer rgrd_writer;

/* Creates a writer on fp (not owned).  name is used in messages.
 * level 0 is the default encoding: each byte plane of a shuffled block
 * deflated with zlib's run-length strategy (Z_RLE), or as stored deflate
 * blocks when its bytes are white noise (the low mantissa bytes of a
 * rough surface) -- several times faster than level 1 and no larger on
 * road grids.  level 1..9 is that zlib level with zlib's default
 * strategy.  Both write the same format (any zlib reads either).
 * Returns RQ_OK, RQ_EARG (level) or RQ_ENOMEM. */
int rgrd_writer_new(rgrd_writer **out, FILE *fp, const char *name, int level,
    rq_err *e);

/* Starts a frame.  layers is the comma-separated layer names ("z" or
 * "z,mu"; their count must equal info->nlayers); meta (may be NULL) holds
 * further `key = value` provenance, written after `layers`.  Validates
 * the info like a reader would (RQ_EARG) and writes the header and
 * metadata (RQ_EIO). */
int rgrd_writer_begin(rgrd_writer *w, const rgrd_info *info,
    const char *layers, const kv_list *meta, rq_err *e);

/* Appends one slice of nlayers * ny floats. */
int rgrd_writer_slice(rgrd_writer *w, const float *slice, rq_err *e);

/* Ends the frame: flushes the last block, writes the trailer.  RQ_EARG if
 * fewer than nx slices were given. */
int rgrd_writer_end(rgrd_writer *w, rq_err *e);

void rgrd_writer_free(rgrd_writer *w);

/* ---- reader ---- */
typedef struct rgrd_reader rgrd_reader;

/* Creates a reader on fp (not owned); name is used in messages. */
int rgrd_reader_new(rgrd_reader **out, FILE *fp, const char *name, rq_err *e);

/* Advances to the next frame (skipping, with every check, what is left of
 * the current one) and reads its header and metadata.  Returns 1 (a
 * frame, *info filled), 0 (clean end of stream: no byte after the last
 * trailer) or a negative status. */
int rgrd_reader_next(rgrd_reader *r, rgrd_info *info, rq_err *e);

/* Hands out the next slice of the current frame: 1 and *slice points to
 * nlayers * ny floats owned by the reader (valid until the next call),
 * or 0 after the last slice once the trailer is verified, or < 0. */
int rgrd_reader_slice(rgrd_reader *r, const float **slice, rq_err *e);

/* Metadata of the current frame (includes `layers`). */
const kv_list *rgrd_reader_meta(const rgrd_reader *r);

/* Ordinal (0-based) of the current frame in the stream. */
uint64_t rgrd_reader_frame_no(const rgrd_reader *r);

/* Positions the reader so that the next rgrd_reader_next returns the
 * frame with ordinal k: on a seekable file by hopping from block header to
 * block header without inflating, otherwise by reading.  Returns RQ_OK,
 * RQ_EDATA when the stream has fewer frames (or is corrupt). */
int rgrd_reader_skip_to(rgrd_reader *r, uint64_t k, rq_err *e);

void rgrd_reader_free(rgrd_reader *r);

/* Index of layer name in a comma-separated list, or -1. */
int rgrd_layer_index(const char *layers, const char *name);

/* 1 if the first n bytes of buf (n >= 8) are the rgrd magic. */
int rgrd_is_magic(const unsigned char *buf, size_t n);

#endif
