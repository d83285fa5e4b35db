/*
 * cli.h — the command-line helper every cmd/ program uses.
 *
 * It owns the process-level conventions of roaduq, so that they mean the
 * same in every program:
 *   - messages `program: text` on stderr; die() exits 1 (bad data or a
 *     failed computation), cli_usage_error() exits 2 (bad usage);
 *   - the common options -o FILE, -s SEED, -v, -h/--help, --version,
 *     parsed by cli_common_opt() from each program's getopt_long loop;
 *   - outputs opened with cli_out_open() are written atomically: a temp
 *     file in the same directory, renamed over FILE by cli_out_close();
 *     on any failure exit (die, a signal) the temp file is removed, so a
 *     failed run never leaves a partial file;
 *   - SIGPIPE is ignored and a write that fails with EPIPE (the reader of
 *     standard output went away, as with `| head`) ends the program
 *     quietly with status 0;
 *   - standard output is flushed and closed with a check at the end
 *     (cli_finish), so a full disk is an error, not silent truncation.
 *
 * This module is the one place where process-wide state lives (the
 * program name and the list of pending temp files); it is cmd-side code.
 */
#ifndef RQ_CLI_H
#define RQ_CLI_H

#include <getopt.h>
#include <stdint.h>
#include <stdio.h>
#include <stdnoreturn.h>

#include "err.h"

enum { CLI_OPT_VERSION = 0x1000, CLI_OPT_FIRST_PRIVATE = 0x1100 };

/* Short options shared by every program; splice into the optstring. */
#define CLI_COMMON_SHORT "o:s:vh"
/* Long options shared by every program; splice into long_options[]. */
#define CLI_COMMON_LONG                                   \
	{ "output", required_argument, NULL, 'o' },       \
	{ "seed", required_argument, NULL, 's' },         \
	{ "verbose", no_argument, NULL, 'v' },            \
	{ "help", no_argument, NULL, 'h' },               \
	{ "version", no_argument, NULL, CLI_OPT_VERSION }

typedef struct cli_common {
	const char *out_path; /* -o FILE, NULL for standard output */
	uint64_t seed;        /* -s SEED */
	int seed_given;
	int verbose;          /* -v count */
	int nerr;             /* option errors counted so far */
	void (*usage)(FILE *); /* prints the program's usage text */
} cli_common;

/* Records the program name (basename of argv[0]), makes BLAS serial
 * (cli_blas_serial) and installs the signal and exit handlers.  Call
 * first in main. */
void cli_init(char **argv);

/* Makes OpenBLAS single-threaded for this process: roaduq programs run
 * their parallel work in their own threads, each calling BLAS serially,
 * so that results do not depend on the machine's core count (OpenBLAS's
 * own threading changes the order of floating-point sums).  OpenBLAS
 * reads OPENBLAS_NUM_THREADS when it is loaded, before main, so when the
 * variable is unset this sets it to 1 and re-executes the program (once;
 * if that fails the program goes on as it is).  OpenBLAS's idle thread
 * pool would otherwise spin beside the work.  Programs that do not load
 * OpenBLAS (linked --as-needed: road-to-rgr, ens-stats, mbd-run) start
 * once.  cli_init calls this. */
void cli_blas_serial(char **argv);

/* The program name given to cli_init. */
const char *cli_prog(void);

/* Handles one common option returned by getopt_long (c, optarg).
 * Returns 1 if c was a common option (and acted on it: -h and --version
 * print and exit 0), 0 otherwise. */
int cli_common_opt(cli_common *cc, int c, const char *arg);

/* Prints `program: text` on stderr.  A format ending in ':' appends
 * strerror(errno). */
void warn(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

/* warn() then exit 1 (or exit 0 quietly if errno is EPIPE and the format
 * ends in ':'). */
noreturn void die(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

/* Reports a lib/ error and exits: quietly with 0 for EPIPE, else
 * `program: message` and exit 1 (2 for RQ_EARG).  An I/O error while an
 * output (cli_out_open, stdout) has its error flag set is reported as
 * `program: OUTPUT: message`: lib/ writers know no file names. */
noreturn void die_err(const rq_err *e);

/* Prints `program: text` and a hint to use --help, then exits 2. */
noreturn void cli_usage_error(const char *fmt, ...)
	__attribute__((format(printf, 1, 2)));

/* Counts an option error: prints `program: text` and increments
 * cc->nerr.  Programs report every option error, then call
 * cli_check_usage(). */
void cli_opt_error(cli_common *cc, const char *fmt, ...)
	__attribute__((format(printf, 2, 3)));

/* Exits 2 with a --help hint if any option error was counted. */
void cli_check_usage(const cli_common *cc);

/* Seconds on the monotonic clock, for the timings -v and the metadata
 * report. */
double cli_now(void);

/* Progress message on stderr when cc->verbose is set. */
void cli_progress(const cli_common *cc, const char *fmt, ...)
	__attribute__((format(printf, 2, 3)));

/* Option value parsers: return 0 and store the value, or -1 (nothing
 * stored) when s is not entirely a finite number / an integer in range. */
int cli_parse_double(const char *s, double *v);
int cli_parse_u64(const char *s, uint64_t *v);
/* GMT region xmin/xmax/ymin/ymax with xmin < xmax, ymin < ymax. */
int cli_parse_region(const char *s, double r[4]);
/* GMT increment dx or dx/dy, both > 0 (dy = dx when omitted). */
int cli_parse_increment(const char *s, double *dx, double *dy);
/* The -R and -I options of every gridding program: parse optarg as
 * above, or count an option error with the one message for it. */
void cli_opt_region(cli_common *cc, const char *arg, double r[4]);
void cli_opt_increment(cli_common *cc, const char *arg, double *dx,
    double *dy);

/* Opens an output: NULL or "-" is standard output; an existing file that
 * is not a regular file (a device, a FIFO) is opened directly; anything
 * else is a temp file in the same directory, renamed over path by
 * cli_out_close().  Dies on failure.  At most 8 outputs at a time. */
FILE *cli_out_open(const char *path);

/* Finishes an output from cli_out_open: flush, check, close, rename.
 * Dies (removing the temp file) on any error.  Standard output is only
 * flushed and checked here; cli_finish() closes it. */
void cli_out_close(FILE *fp);

/* If fp has seen a write error, dies with it (quietly on EPIPE).  Cheap;
 * call after each chunk of output so a dead pipe stops the work early. */
void cli_check_write(FILE *fp, const char *what);

/* Opens an input: NULL or "-" is standard input.  Dies on failure. */
FILE *cli_in_open(const char *path);

/* Display name of an input path for messages ("<stdin>" for NULL/"-"). */
const char *cli_in_name(const char *path);

/* Refuses (exit 2) to write binary output to a terminal. */
void cli_refuse_binary_tty(FILE *fp);

/* Flushes and closes standard output with a check; exits 0.  The last
 * call of every program. */
noreturn void cli_finish(void);

#endif
