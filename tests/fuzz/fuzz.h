/*
 * fuzz.h — helpers shared by the libFuzzer targets tests/fuzz/fuzz_*.c
 * (static, one copy per target): splitting an input into parts and
 * handing a part to a reader that wants a path.
 *
 * Inputs that hold several files (ens-stats' runs, mbd-vehicle's --set
 * lines) separate the parts with a line `%%`, so the seed corpora stay
 * plain text a reader can edit.
 */
#ifndef RQ_FUZZ_H
#define RQ_FUZZ_H
#define _GNU_SOURCE
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define FUZZ_MAXPART 8

/* Splits data[0..size) at lines `%%` into at most FUZZ_MAXPART parts:
 * part k is p[k][0..n[k]) (not NUL-terminated).  Returns the count. */
static inline int
fuzz_split(const uint8_t *data, size_t size, const uint8_t **p, size_t *n)
{
	size_t i, start = 0;
	int k = 0;

	for (i = 0; i + 3 <= size && k < FUZZ_MAXPART - 1; i++)
		if ((i == 0 || data[i - 1] == '\n') && data[i] == '%' &&
		    data[i + 1] == '%' && (i + 2 == size || data[i + 2] == '\n')) {
			p[k] = data + start;
			n[k++] = i - start;
			start = i + 3 > size ? size : i + 3;
			i = start - 1;
		}
	p[k] = data + start;
	n[k++] = size - start;
	return k;
}

/* An anonymous in-memory file holding data[0..size), and its path
 * (/proc/self/fd/N, opened afresh by the reader) in path (>= 32 bytes).
 * Returns the descriptor to close (aborts if there is none to make: the
 * fuzzer then stops on the machine, not on the input). */
static inline int
fuzz_memfile(const uint8_t *data, size_t size, char *path)
{
	int fd = memfd_create("fuzz", 0);
	size_t off = 0;

	if (fd < 0)
		abort();
	while (off < size) {
		ssize_t w = write(fd, data + off, size - off);
		if (w <= 0)
			abort();
		off += (size_t)w;
	}
	snprintf(path, 32, "/proc/self/fd/%d", fd);
	return fd;
}

/* A NUL-terminated copy of data[0..size) (abort on no memory: the
 * fuzzer reports it). */
static inline char *
fuzz_strdup(const uint8_t *data, size_t size)
{
	char *s = malloc(size + 1);

	if (!s)
		abort();
	memcpy(s, data, size);
	s[size] = '\0';
	return s;
}

#endif
