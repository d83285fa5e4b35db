/*
 * cli.c — process-level conventions shared by every program (see cli.h).
 *
 * Invariant: every temp file in pending[] is either renamed into place by
 * cli_out_close() (and dropped from the list) or unlinked at exit or on a
 * fatal signal; a program never leaves a partial output behind.
 */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"

#include <errno.h>
#include <fcntl.h>
#include <inttypes.h>
#include <limits.h>
#include <math.h>
#include <signal.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <sys/stat.h>
#include <unistd.h>

#define CLI_MAX_OUT 8

struct pending_out {
	FILE *fp;
	char *final_path; /* the path as given (NULL: out of memory) */
	char *tmp_path;   /* NULL: written in place (a device) */
};

static const char *prog = "roaduq";
static struct pending_out pending[CLI_MAX_OUT];
/* Copies of the temp paths for the signal handler (no malloc there). */
static char sig_tmp[CLI_MAX_OUT][PATH_MAX];
static volatile sig_atomic_t sig_tmp_used[CLI_MAX_OUT];

static void
remove_pending(void)
{
	int i;

	for (i = 0; i < CLI_MAX_OUT; i++) {
		if (pending[i].tmp_path) {
			if (pending[i].fp)
				fclose(pending[i].fp);
			unlink(pending[i].tmp_path);
			free(pending[i].tmp_path);
			free(pending[i].final_path);
			pending[i].tmp_path = pending[i].final_path = NULL;
			pending[i].fp = NULL;
			sig_tmp_used[i] = 0;
		}
	}
}

static void
on_fatal_signal(int sig)
{
	int i;

	for (i = 0; i < CLI_MAX_OUT; i++)
		if (sig_tmp_used[i])
			unlink(sig_tmp[i]);
	signal(sig, SIG_DFL);
	raise(sig);
}

void
cli_init(char **argv)
{
	const char *argv0 = argv[0];
	const char *s;
	struct sigaction sa;
	int sigs[] = { SIGINT, SIGTERM, SIGHUP, SIGQUIT };
	size_t i;

	cli_blas_serial(argv);
	if (argv0 && *argv0) {
		s = strrchr(argv0, '/');
		prog = s ? s + 1 : argv0;
	}
	signal(SIGPIPE, SIG_IGN);
	memset(&sa, 0, sizeof sa);
	sa.sa_handler = on_fatal_signal;
	sigemptyset(&sa.sa_mask);
	for (i = 0; i < sizeof sigs / sizeof sigs[0]; i++)
		sigaction(sigs[i], &sa, NULL);
	atexit(remove_pending);
}

/* OpenBLAS's, when the program loaded it (weak: NULL otherwise) */
extern int openblas_get_num_threads(void) __attribute__((weak));

void
cli_blas_serial(char **argv)
{
	/* a program that does not load OpenBLAS (road-to-rgr, ens-stats,
	 * mbd-run) starts once (loading it costs about 8 ms) */
	if (!openblas_get_num_threads || getenv("OPENBLAS_NUM_THREADS"))
		return;
	if (setenv("OPENBLAS_NUM_THREADS", "1", 1) != 0)
		return;
	execv("/proc/self/exe", argv);
	/* no /proc: carry on with OpenBLAS's default threading */
}

const char *
cli_prog(void)
{
	return prog;
}

static void
vwarn(const char *fmt, va_list ap, int saved_errno)
{
	size_t n = strlen(fmt);

	fprintf(stderr, "%s: ", prog);
	vfprintf(stderr, fmt, ap);
	if (n && fmt[n - 1] == ':')
		fprintf(stderr, " %s", strerror(saved_errno));
	fputc('\n', stderr);
}

void
warn(const char *fmt, ...)
{
	int saved = errno;
	va_list ap;

	va_start(ap, fmt);
	vwarn(fmt, ap, saved);
	va_end(ap);
}

noreturn void
die(const char *fmt, ...)
{
	int saved = errno;
	size_t n = strlen(fmt);
	va_list ap;

	if (saved == EPIPE && n && fmt[n - 1] == ':')
		exit(0);
	va_start(ap, fmt);
	vwarn(fmt, ap, saved);
	va_end(ap);
	exit(1);
}

/* The name of an output whose stream has its error flag set (the one a
 * lib/ writer, which knows no names, failed on), or NULL. */
static const char *
failed_output(void)
{
	int i;

	for (i = 0; i < CLI_MAX_OUT; i++)
		if (pending[i].fp && ferror(pending[i].fp))
			return pending[i].final_path ? pending[i].final_path :
			    "output";
	return ferror(stdout) ? "<stdout>" : NULL;
}

noreturn void
die_err(const rq_err *e)
{
	const char *msg = e->msg[0] ? e->msg : rq_strerror(e->code);
	const char *out = e->code == RQ_EIO ? failed_output() : NULL;
	size_t n = out ? strlen(out) : 0;

	if (e->code == RQ_EIO && e->sys_errno == EPIPE)
		exit(0);
	if (out && strncmp(msg, out, n) == 0 && msg[n] == ':')
		out = NULL;               /* the message names it already */
	fprintf(stderr, "%s: %s%s%s\n", prog, out ? out : "", out ? ": " : "",
	    msg);
	exit(e->code == RQ_EARG ? 2 : 1);
}

noreturn void
cli_usage_error(const char *fmt, ...)
{
	va_list ap;

	fprintf(stderr, "%s: ", prog);
	va_start(ap, fmt);
	vfprintf(stderr, fmt, ap);
	va_end(ap);
	fprintf(stderr, "\nTry '%s --help' for more information.\n", prog);
	exit(2);
}

void
cli_opt_error(cli_common *cc, const char *fmt, ...)
{
	va_list ap;

	fprintf(stderr, "%s: ", prog);
	va_start(ap, fmt);
	vfprintf(stderr, fmt, ap);
	va_end(ap);
	fputc('\n', stderr);
	cc->nerr++;
}

void
cli_check_usage(const cli_common *cc)
{
	if (cc->nerr) {
		fprintf(stderr, "Try '%s --help' for more information.\n", prog);
		exit(2);
	}
}

void
cli_progress(const cli_common *cc, const char *fmt, ...)
{
	va_list ap;

	if (!cc->verbose)
		return;
	fprintf(stderr, "%s: ", prog);
	va_start(ap, fmt);
	vfprintf(stderr, fmt, ap);
	va_end(ap);
	fputc('\n', stderr);
}

int
cli_common_opt(cli_common *cc, int c, const char *arg)
{
	switch (c) {
	case 'o':
		cc->out_path = (arg && strcmp(arg, "-") == 0) ? NULL : arg;
		return 1;
	case 's':
		if (cli_parse_u64(arg, &cc->seed) != 0)
			cli_opt_error(cc, "-s: seed must be an integer in "
			    "0..18446744073709551615, not '%s'", arg);
		cc->seed_given = 1;
		return 1;
	case 'v':
		cc->verbose++;
		return 1;
	case 'h':
		if (cc->usage)
			cc->usage(stdout);
		cli_finish();
	case CLI_OPT_VERSION:
		printf("%s (roaduq) %s\n", prog, RQ_VERSION);
		cli_finish();
	default:
		return 0;
	}
}

int
cli_parse_double(const char *s, double *v)
{
	char *end;
	double x;

	if (!s || !*s)
		return -1;
	errno = 0;
	x = strtod(s, &end);
	if (*end || errno == ERANGE || !isfinite(x))
		return -1;
	*v = x;
	return 0;
}

int
cli_parse_u64(const char *s, uint64_t *v)
{
	char *end;
	uintmax_t x;

	if (!s || *s < '0' || *s > '9')
		return -1;
	errno = 0;
	x = strtoumax(s, &end, 10);
	if (*end || errno == ERANGE || x > UINT64_MAX)
		return -1;
	*v = (uint64_t)x;
	return 0;
}

/* Splits s at '/' into at most max numbers; returns the count or -1. */
static int
parse_slashed(const char *s, double *out, int max)
{
	char buf[256], *p, *q;
	int n = 0;

	if (!s || strlen(s) >= sizeof buf)
		return -1;
	strcpy(buf, s);
	for (p = buf;; p = q + 1) {
		q = strchr(p, '/');
		if (q)
			*q = '\0';
		if (n == max || cli_parse_double(p, &out[n]) != 0)
			return -1;
		n++;
		if (!q)
			return n;
	}
}

int
cli_parse_region(const char *s, double r[4])
{
	double t[4];

	if (parse_slashed(s, t, 4) != 4 || !(t[0] < t[1]) || !(t[2] < t[3]))
		return -1;
	memcpy(r, t, sizeof t);
	return 0;
}

int
cli_parse_increment(const char *s, double *dx, double *dy)
{
	double t[2];
	int n = parse_slashed(s, t, 2);

	if (n < 1 || !(t[0] > 0) || (n == 2 && !(t[1] > 0)))
		return -1;
	*dx = t[0];
	*dy = n == 2 ? t[1] : t[0];
	return 0;
}

double
cli_now(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void
cli_opt_region(cli_common *cc, const char *arg, double r[4])
{
	if (cli_parse_region(arg, r) != 0)
		cli_opt_error(cc, "-R: expected xmin/xmax/ymin/ymax with "
		    "xmin < xmax and ymin < ymax, not '%s'", arg);
}

void
cli_opt_increment(cli_common *cc, const char *arg, double *dx, double *dy)
{
	if (cli_parse_increment(arg, dx, dy) != 0)
		cli_opt_error(cc, "-I: expected dx or dx/dy, positive, not "
		    "'%s'", arg);
}

FILE *
cli_out_open(const char *path)
{
	struct stat st;
	const char *slash, *base;
	char *tmp;
	size_t dirlen;
	mode_t um;
	int i, fd;
	FILE *fp;

	if (!path || strcmp(path, "-") == 0)
		return stdout;
	for (i = 0; i < CLI_MAX_OUT && pending[i].fp; i++)
		;
	if (i == CLI_MAX_OUT)
		die("too many output files");
	if (stat(path, &st) == 0 && !S_ISREG(st.st_mode)) {
		if (!(fp = fopen(path, "w")))
			die("%s:", path);
		pending[i].fp = fp;
		pending[i].final_path = strdup(path);  /* its name; NULL: "output" */
		return fp;
	}
	slash = strrchr(path, '/');
	base = slash ? slash + 1 : path;
	dirlen = slash ? (size_t)(slash - path) + 1 : 0;
	if (!*base)
		die("%s: output path names a directory", path);
	if (dirlen + strlen(base) + 16 >= PATH_MAX)
		die("%s: output path too long", path);
	if (!(tmp = malloc(dirlen + strlen(base) + 16)))
		die("out of memory");
	sprintf(tmp, "%.*s.%s.tmpXXXXXX", (int)dirlen, path, base);
	if ((fd = mkstemp(tmp)) < 0)
		die("%s: cannot create a temporary file beside it:", path);
	um = umask(0);
	umask(um);
	fchmod(fd, 0666 & ~um);
	if (!(fp = fdopen(fd, "w"))) {
		unlink(tmp);
		die("%s:", path);
	}
	pending[i].fp = fp;
	pending[i].tmp_path = tmp;
	if (!(pending[i].final_path = strdup(path))) {
		unlink(tmp);
		die("out of memory");
	}
	strncpy(sig_tmp[i], tmp, PATH_MAX - 1);
	sig_tmp_used[i] = 1;
	return fp;
}

void
cli_check_write(FILE *fp, const char *what)
{
	if (ferror(fp)) {
		if (!errno)
			errno = EIO;
		die("%s: write error:", what ? what : "<stdout>");
	}
}

void
cli_out_close(FILE *fp)
{
	int i;
	const char *name;

	if (fp == stdout) {
		if (fflush(stdout) != 0 || ferror(stdout)) {
			if (!errno)
				errno = EIO;
			die("<stdout>: write error:");
		}
		return;
	}
	for (i = 0; i < CLI_MAX_OUT && pending[i].fp != fp; i++)
		;
	if (i == CLI_MAX_OUT)
		die("internal error: closing an output that was not opened");
	name = pending[i].final_path ? pending[i].final_path : "output";
	errno = 0;
	if (fflush(fp) != 0 || ferror(fp)) {
		if (!errno)
			errno = EIO;
		die("%s: write error:", name);
	}
	pending[i].fp = NULL;
	if (fclose(fp) != 0)
		die("%s: write error:", name);
	if (pending[i].tmp_path) {
		if (rename(pending[i].tmp_path, pending[i].final_path) != 0)
			die("%s: cannot rename the temporary file into place:",
			    pending[i].final_path);
		sig_tmp_used[i] = 0;
		free(pending[i].tmp_path);
		pending[i].tmp_path = NULL;
	}
	free(pending[i].final_path);
	pending[i].final_path = NULL;
}

FILE *
cli_in_open(const char *path)
{
	FILE *fp;

	if (!path || strcmp(path, "-") == 0)
		return stdin;
	if (!(fp = fopen(path, "rb")))
		die("%s:", path);
	return fp;
}

const char *
cli_in_name(const char *path)
{
	return (!path || strcmp(path, "-") == 0) ? "<stdin>" : path;
}

void
cli_refuse_binary_tty(FILE *fp)
{
	if (isatty(fileno(fp)))
		cli_usage_error("refusing to write binary data to a terminal; "
		    "use -o FILE or redirect standard output");
}

noreturn void
cli_finish(void)
{
	errno = 0;
	if (fflush(stdout) != 0 || ferror(stdout)) {
		if (!errno)
			errno = EIO;
		die("<stdout>: write error:");
	}
	if (fclose(stdout) != 0)
		die("<stdout>: write error:");
	exit(0);
}
