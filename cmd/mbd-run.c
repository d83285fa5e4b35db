/*
 * mbd-run — simulates a multibody model (mbd-model(5)) with the engine of
 * lib/mbd.h and writes the output channels as CSV t,<channels> at the
 * output step, with the run's metadata as `# key = value` comments
 * (solver statistics and figures known only at the end after the rows).
 * With -V VEHICLE it builds the full vehicle of lib/mbd_vehicle.h on a
 * road grid (rgrd, -r or standard input) or a flat road, settles it
 * (rows of the settle are not written) and runs it at the speed.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>
#ifdef __GLIBC__
#include <malloc.h>
#endif

#include "cli.h"
#include "csvio.h"
#include "kv.h"
#include "mbd.h"
#include "mbd_vehicle.h"
#include "rgrd.h"
#include "road.h"

enum { OPT_DT_OUT = CLI_OPT_FIRST_PRIVATE, OPT_RTOL, OPT_ATOL, OPT_LINSOL,
	OPT_JACOBIAN, OPT_FLAT, OPT_SET, OPT_SPEED, OPT_START, OPT_DISTANCE,
	OPT_OFF_ROAD };

/* --off-road: a tire contact off the road grid is an error, or the run
 * goes on over the grid's flat extension (warned once, recorded) */
enum { OFF_ROAD_ERROR, OFF_ROAD_FLAT };

/* Output rows within this fraction of dt before the end of the settle
 * belong to the run. */
#define RUN_T_SLACK 1e-9
#define RUN_MAX_SET 256

static void
usage(FILE *fp)
{
	fputs("usage: mbd-run -m MODEL [-t TEND] [--dt-out DT] [--rtol R] "
	    "[--atol A]\n"
	    "               [-c PATTERN] [--linsol klu|dense] "
	    "[--jacobian analytic|fd]\n"
	    "               [-o FILE] [-v]\n"
	    "       mbd-run -V VEHICLE [-r ROAD] [-i INDEX] [--flat] "
	    "[--set KEY=VALUE]...\n"
	    "               [--speed V] [--start X] [-t TEND | --distance D] "
	    "[--dt-out DT]\n"
	    "               [--off-road error|flat] [-c PATTERN] [-o FILE] "
	    "[-v]\n"
	    "Simulates the multibody model MODEL (mbd-model(5)), or the vehicle "
	    "VEHICLE\n(mbd-vehicle(5)) on a road, on SUNDIALS IDA and writes "
	    "CSV t,<channels> at\nthe output step.\n"
	    "  -m MODEL         the model file\n"
	    "  -V VEHICLE       the vehicle file\n"
	    "  -r ROAD          the road grid (rgrd; default standard input)\n"
	    "  -i INDEX         the road frame with realization index INDEX "
	    "(default: the\n                   first)\n"
	    "  --flat           a flat road z = 0 instead of a grid\n"
	    "  --set KEY=VALUE  override a vehicle parameter (repeatable)\n"
	    "  --speed V        forward speed, m/s (default 10)\n"
	    "  --start X        x of the front axle when the output starts, m\n"
	    "                   (default: the first with every tire on the "
	    "road)\n"
	    "  --distance D     run until the vehicle has gone D metres (at the "
	    "speed)\n"
	    "  -t TEND          end time, s (default: the model's t_end; vehicle "
	    "1 s)\n"
	    "  --dt-out DT      output step, s (default: the model's dt_out)\n"
	    "  --off-road M     a tire off the road grid: error (default) or "
	    "flat (drive\n                   on the grid's flat extension, "
	    "warned)\n"
	    "  --rtol R         relative tolerance (default: the model's)\n"
	    "  --atol A         absolute tolerance (default: the model's)\n"
	    "  -c PATTERN       channels to write: comma-separated names or "
	    "fnmatch\n"
	    "                   patterns (default: the model's [output], else "
	    "all)\n"
	    "  --linsol S       klu (sparse, default) or dense\n"
	    "  --jacobian J     analytic (default) or fd (coloured finite "
	    "differences)\n"
	    "  -o FILE          write FILE atomically (default standard "
	    "output)\n"
	    "  -v               report the model and the progress on standard "
	    "error\n"
	    "  -h, --help       this text;  --version  the version\n", fp);
}

/* CRC-32 of the model file, for the provenance metadata. */
static unsigned long
file_crc(const char *path)
{
	unsigned char buf[65536];
	unsigned long crc = crc32(0L, Z_NULL, 0);
	size_t n;
	FILE *fp = fopen(path, "rb");

	if (!fp)
		return 0;
	while ((n = fread(buf, 1, sizeof buf, fp)) > 0)
		crc = crc32(crc, buf, (uInt)n);
	fclose(fp);
	return crc;
}

static void
setd(kv_list *m, const char *key, double v)
{
	char b[32];

	csvio_fmt_double(b, v);
	kv_set(m, key, b, NULL);
}

int
main(int argc, char **argv)
{
	static const struct option longopts[] = {
		{ "model", required_argument, NULL, 'm' },
		{ "t-end", required_argument, NULL, 't' },
		{ "dt-out", required_argument, NULL, OPT_DT_OUT },
		{ "rtol", required_argument, NULL, OPT_RTOL },
		{ "atol", required_argument, NULL, OPT_ATOL },
		{ "channels", required_argument, NULL, 'c' },
		{ "linsol", required_argument, NULL, OPT_LINSOL },
		{ "jacobian", required_argument, NULL, OPT_JACOBIAN },
		{ "vehicle", required_argument, NULL, 'V' },
		{ "road", required_argument, NULL, 'r' },
		{ "index", required_argument, NULL, 'i' },
		{ "flat", no_argument, NULL, OPT_FLAT },
		{ "set", required_argument, NULL, OPT_SET },
		{ "speed", required_argument, NULL, OPT_SPEED },
		{ "start", required_argument, NULL, OPT_START },
		{ "distance", required_argument, NULL, OPT_DISTANCE },
		{ "off-road", required_argument, NULL, OPT_OFF_ROAD },
		CLI_COMMON_LONG,
		{ NULL, 0, NULL, 0 }
	};
	cli_common cc = { .usage = usage };
	const char *model = NULL, *pattern = NULL, *vpath = NULL, *rpath = NULL;
	const char *sets[RUN_MAX_SET];
	double tend = 0, dt = 0, rtol = 0, atol = 0, t0, t, *row;
	double speed = 10, start = NAN, dist = 0, settle = 0, srtol = 0, satol = 0;
	long rindex = -1;
	int linsol = -1, jac = -1, c, rc, flat = 0, nset = 0, vopt = 0;
	int off_road = OFF_ROAD_ERROR, off_warned = 0;
	long off_rows = 0;
	double off_t = NAN, vstart = 0;
	const char *rn = NULL;
	mbd_vehicle *veh = NULL;
	road *rd = NULL;
	rgrd_info rinfo;
	int have_rinfo = 0;
	size_t *idx, n, k;
	long nsel, nrows = 0, kr, nskip;
	const char **names;
	mbd_system *s;
	mbd_sim *sim;
	mbd_opts o;
	mbd_info info;
	mbd_stats st;
	kv_list meta = { 0 };
	FILE *out = NULL;
	rq_err e;

	cli_init(argv);
#ifdef __GLIBC__
	/* a run's few megabytes stay in the heap: glibc trimmed its top and
	 * mapped the larger work arrays anew at every set-up of the start-up
	 * (statics, the DAE's plans, KLU's orderings), 1242 page faults where
	 * 882 remain (a vehicle run 1.2 % faster) */
	mallopt(M_TRIM_THRESHOLD, 64 << 20);
	mallopt(M_MMAP_THRESHOLD, 64 << 20);
#endif
	while ((c = getopt_long(argc, argv, "m:t:c:V:r:i:" CLI_COMMON_SHORT,
	    longopts, NULL)) != -1) {
		switch (c) {
		case 'V':
			vpath = optarg;
			break;
		case 'r':
			rpath = optarg;
			break;
		case 'i': {
			char *end;
			rindex = strtol(optarg, &end, 10);
			if (end == optarg || *end || rindex < 0)
				cli_opt_error(&cc, "-i: expected a realization index "
				    ">= 0, not '%s'", optarg);
			break;
		}
		case OPT_FLAT:
			flat = 1;
			break;
		case OPT_SET:
			if (nset == RUN_MAX_SET)
				cli_opt_error(&cc, "--set: more than %d", RUN_MAX_SET);
			else if (!strchr(optarg, '='))
				cli_opt_error(&cc, "--set: expected KEY=VALUE, not '%s'",
				    optarg);
			else
				sets[nset++] = optarg;
			break;
		case OPT_SPEED:
			vopt = 1;
			if (cli_parse_double(optarg, &speed) != 0 || !(speed >= 0))
				cli_opt_error(&cc, "--speed: expected a speed >= 0, "
				    "not '%s'", optarg);
			break;
		case OPT_START:
			if (cli_parse_double(optarg, &start) != 0)
				cli_opt_error(&cc, "--start: expected a number, not "
				    "'%s'", optarg);
			break;
		case OPT_OFF_ROAD:
			vopt = 1;
			if (strcmp(optarg, "error") == 0)
				off_road = OFF_ROAD_ERROR;
			else if (strcmp(optarg, "flat") == 0)
				off_road = OFF_ROAD_FLAT;
			else
				cli_opt_error(&cc, "--off-road: expected error or flat, "
				    "not '%s'", optarg);
			break;
		case OPT_DISTANCE:
			if (cli_parse_double(optarg, &dist) != 0 || !(dist > 0))
				cli_opt_error(&cc, "--distance: expected a positive "
				    "distance, not '%s'", optarg);
			break;
		case 'm':
			model = optarg;
			break;
		case 't':
			if (cli_parse_double(optarg, &tend) != 0 || !(tend > 0))
				cli_opt_error(&cc, "-t: expected a positive end "
				    "time, not '%s'", optarg);
			break;
		case OPT_DT_OUT:
			if (cli_parse_double(optarg, &dt) != 0 || !(dt > 0))
				cli_opt_error(&cc, "--dt-out: expected a positive "
				    "step, not '%s'", optarg);
			break;
		case OPT_RTOL:
			if (cli_parse_double(optarg, &rtol) != 0 || !(rtol > 0))
				cli_opt_error(&cc, "--rtol: expected a positive "
				    "tolerance, not '%s'", optarg);
			break;
		case OPT_ATOL:
			if (cli_parse_double(optarg, &atol) != 0 || !(atol > 0))
				cli_opt_error(&cc, "--atol: expected a positive "
				    "tolerance, not '%s'", optarg);
			break;
		case 'c':
			pattern = optarg;
			break;
		case OPT_LINSOL:
			if (strcmp(optarg, "klu") == 0)
				linsol = MBD_LS_KLU;
			else if (strcmp(optarg, "dense") == 0)
				linsol = MBD_LS_DENSE;
			else
				cli_opt_error(&cc, "--linsol: expected klu or dense, "
				    "not '%s'", optarg);
			break;
		case OPT_JACOBIAN:
			if (strcmp(optarg, "analytic") == 0)
				jac = MBD_JAC_ANALYTIC;
			else if (strcmp(optarg, "fd") == 0)
				jac = MBD_JAC_FD;
			else
				cli_opt_error(&cc, "--jacobian: expected analytic or "
				    "fd, not '%s'", optarg);
			break;
		case '?':
			cc.nerr++;
			break;
		default:
			if (!cli_common_opt(&cc, c, optarg))
				cc.nerr++;
		}
	}
	if (!model && !vpath)
		cli_opt_error(&cc, "-m MODEL is required (or -V VEHICLE)");
	if (model && vpath)
		cli_opt_error(&cc, "-m and -V exclude each other");
	if (model && (rpath || flat || nset || dist > 0 || isfinite(start) ||
	    rindex >= 0 || vopt))
		cli_opt_error(&cc, "-r, -i, --flat, --set, --speed, --start, "
		    "--distance and --off-road need -V VEHICLE");
	if (rpath && flat)
		cli_opt_error(&cc, "-r and --flat exclude each other");
	if (dist > 0 && tend > 0)
		cli_opt_error(&cc, "-t and --distance exclude each other");
	if (dist > 0 && !(speed > 0))
		cli_opt_error(&cc, "--distance needs a speed > 0");
	if (optind < argc)
		cli_opt_error(&cc, "unexpected argument '%s'", argv[optind]);
	cli_check_usage(&cc);

	if (model) {
		if (mbd_model_read(&s, model, &e) != RQ_OK)
			die_err(&e);
		o = mbd_system_opts(s);
		if (tend > 0)
			o.t_end = tend;
	} else {
		mbd_vehicle_run vr = { .speed = speed, .lateral = 0,
			.contact = -1 };
		double xmin, xmax, ymin, ymax;
		if (mbd_vehicle_read(&veh, vpath, sets, nset, &e) != RQ_OK)
			die_err(&e);
		if (flat) {
			if (road_flat(&rd, 0, ROAD_MU_DEFAULT, &e) != RQ_OK)
				die_err(&e);
		} else {
			FILE *fp = cli_in_open(rpath);
			rgrd_reader *rr;
			rn = rpath ? rpath : "<stdin>";
			if (rgrd_reader_new(&rr, fp, rn, &e) != RQ_OK)
				die_err(&e);
			/* the frame whose realization index is INDEX (as
			 * road-to-rgr -i), or the first */
			while ((rc = rgrd_reader_next(rr, &rinfo, &e)) == 1 &&
			    rindex >= 0 && rinfo.index != (uint64_t)rindex)
				;
			if (rc == 0)
				die("%s: no frame with realization index %ld", rn,
				    rindex);
			if (rc < 0 || road_from_rgrd(&rd, rr, &rinfo, &e) != RQ_OK)
				die_err(&e);
			have_rinfo = 1;
			rgrd_reader_free(rr);
			if (fp != stdin)
				fclose(fp);
		}
		road_bounds(rd, &xmin, &xmax, &ymin, &ymax);
		vr.start = vstart = isfinite(start) ? start :
		    mbd_vehicle_start_default(veh, rd);
		vr.lateral = flat ? 0 : 0.5 * (ymin + ymax);
		/* the nominal path on the grid, before the build (its statics)
		 * and anything written */
		if (!flat && mbd_vehicle_path_check(veh, rd, &vr, dist > 0 ?
		    dist / speed : tend > 0 ? tend : 1, &e) != 0) {
			if (off_road == OFF_ROAD_ERROR)
				die("%s: %s (a longer road, another --start or "
				    "--distance, or --off-road flat)", rn, e.msg);
			warn("warning: %s: %s: the run goes on over the grid's flat "
			    "extension (--off-road flat)", rn, e.msg);
			off_warned = 1;
		}
		if (mbd_vehicle_build(veh, rd, &vr, &s, &e) != RQ_OK)
			die("%s: %s", vpath, e.msg);
		if (mbd_vehicle_statics_failed(veh))
			warn("warning: %s: %s: the vehicle settles instead "
			    "(run.equilibrium = settle)", vpath,
			    mbd_vehicle_statics_failed(veh));
		o = mbd_system_opts(s);
		mbd_vehicle_solver(veh, &o);
		if (dt > 0)
			o.dt_out = dt;
		settle = mbd_vehicle_settle(veh);
		mbd_vehicle_settle_tol(veh, &srtol, &satol);
		/* the settle ends on an output row */
		settle = ceil(settle / o.dt_out - RUN_T_SLACK) * o.dt_out;
		if (dist > 0)
			tend = dist / speed;
		o.t_end = settle + (tend > 0 ? tend : 1);
		model = vpath;
	}
	if (dt > 0)
		o.dt_out = dt;
	if (rtol > 0)
		o.rtol = rtol;
	if (atol > 0)
		o.atol = atol;
	if (linsol >= 0)
		o.linsol = linsol;
	if (jac >= 0)
		o.jacobian = jac;
	n = mbd_channel_count(s);
	if (!(idx = malloc((n + 1) * sizeof *idx)) ||
	    !(names = malloc((n + 2) * sizeof *names)) ||
	    !(row = malloc((n + 2) * sizeof *row)))
		die("out of memory");
	if (pattern) {
		if ((nsel = mbd_channel_select(s, pattern, idx, &e)) < 0)
			die_err(&e);
		n = (size_t)nsel;
	} else {
		n = mbd_channel_default(s, idx);
	}
	names[0] = "t";
	for (k = 0; k < n; k++)
		names[k + 1] = mbd_channel_name(s, idx[k]);

	t0 = cli_now();
	if (veh && settle > 0) {
		/* the settle at its own (loose) tolerances */
		mbd_opts os = o;
		os.rtol = srtol;
		os.atol = satol;
		if ((rc = mbd_sim_new(&sim, s, &os, idx, n, &e)) != RQ_OK)
			die("%s: %s", model, e.msg);
	} else if ((rc = mbd_sim_new(&sim, s, &o, idx, n, &e)) != RQ_OK) {
		die("%s: %s", model, e.msg);
	}
	info = mbd_system_info(s);
	mbd_sim_stats(sim, &st);
	cli_progress(&cc, "%s: %d bodies, %d joints, %d force elements, %d "
	    "constraint rows (%d redundant, left out), %d degree(s) of freedom; "
	    "assembled in %d Newton iterations", model, info.bodies,
	    info.joints, info.forces, info.constraints, info.redundant, info.dof,
	    st.ic_iters);

	kv_set(&meta, "program", "mbd-run " RQ_VERSION, NULL);
	if (veh) {
		int k2;
		kv_set(&meta, "vehicle", vpath, NULL);
		kv_setf(&meta, NULL, "vehicle_crc32", "%08lx", file_crc(vpath));
		for (k2 = 0; k2 < nset; k2++) {
			char key[32];
			snprintf(key, sizeof key, "set_%d", k2 + 1);
			kv_set(&meta, key, sets[k2], NULL);
		}
		setd(&meta, "total_mass", mbd_vehicle_mass(veh));
		setd(&meta, "speed", speed);
		setd(&meta, "start", vstart);
		setd(&meta, "settle", settle);
		setd(&meta, "settle_rtol", srtol);
		setd(&meta, "settle_atol", satol);
		{
			int si;
			double sr;
			kv_set(&meta, "equilibrium", mbd_vehicle_equilibrium(veh, &si,
			    &sr), NULL);
			if (settle == 0) {
				kv_setf(&meta, NULL, "statics_iterations", "%d", si);
				setd(&meta, "statics_residual", sr);
			}
			if (mbd_vehicle_statics_failed(veh))
				kv_set(&meta, "statics_failed",
				    mbd_vehicle_statics_failed(veh), NULL);
		}
		if (have_rinfo) {
			kv_set(&meta, "road", rpath ? rpath : "<stdin>", NULL);
			kv_setf(&meta, NULL, "road_index", "%llu",
			    (unsigned long long)rinfo.index);
			kv_setf(&meta, NULL, "road_seed", "%llu",
			    (unsigned long long)rinfo.seed);
			kv_set(&meta, "off_road", off_road == OFF_ROAD_FLAT ?
			    "flat" : "error", NULL);
		} else {
			kv_set(&meta, "road", "flat", NULL);
		}
	} else {
		kv_set(&meta, "model", model, NULL);
		kv_setf(&meta, NULL, "model_crc32", "%08lx", file_crc(model));
	}
	if (info.title)
		kv_set(&meta, "title", info.title, NULL);
	kv_set(&meta, "units", "SI", NULL);
	kv_setf(&meta, NULL, "bodies", "%d", info.bodies);
	kv_setf(&meta, NULL, "joints", "%d", info.joints);
	kv_setf(&meta, NULL, "force_elements", "%d", info.forces);
	kv_setf(&meta, NULL, "constraints", "%d", info.constraints);
	kv_setf(&meta, NULL, "redundant_constraints", "%d", info.redundant);
	kv_setf(&meta, NULL, "dof", "%d", info.dof);
	kv_set(&meta, "formulation", "GGL stabilised index 2, IDA BDF", NULL);
	kv_set(&meta, "linear_solver", o.linsol == MBD_LS_KLU ? "klu" : "dense",
	    NULL);
	kv_set(&meta, "jacobian", o.jacobian == MBD_JAC_FD ? "fd" : "analytic",
	    NULL);
	setd(&meta, "rtol", o.rtol);
	setd(&meta, "atol", o.atol);
	setd(&meta, "velocity_atol_scale", o.vatol_scale);
	setd(&meta, "t_end", o.t_end);
	setd(&meta, "dt_out", o.dt_out);
	kv_setf(&meta, NULL, "unknowns", "%ld", st.unknowns);
	kv_setf(&meta, NULL, "jacobian_nnz", "%ld", st.jac_nnz);
	kv_setf(&meta, NULL, "assembly_iterations", "%d", st.ic_iters);

	out = cli_out_open(cc.out_path);
	/* the settle's rows (k dt < settle = m dt) are not evaluated */
	nskip = veh ? (long)llround(settle / o.dt_out) : 0;
	for (kr = 0; (rc = mbd_sim_next(sim, &t, kr < nskip ? NULL : row + 1,
	    &e)) == 1; kr++) {
		if (t < settle - RUN_T_SLACK * o.dt_out)
			continue;
		if (kr < nskip)
			die("internal error: settle row %ld at t = %.17g", kr, t);
		if (veh && nrows == 0 &&
		    mbd_sim_set_tol(sim, o.rtol, o.atol, &e) != RQ_OK)
			die_err(&e);
		/* the output grid after the settle, as mbd_sim's own: k dt */
		row[0] = veh ? mbd_out_time(nrows, o.dt_out) : t;
		if (have_rinfo &&
		    mbd_vehicle_road_check(veh, s, sim, &e) != 0) {
			if (off_road == OFF_ROAD_ERROR)
				die("%s: t = %.6g s: %s (a longer road, another "
				    "--start or --distance, or --off-road flat)", rn,
				    row[0], e.msg);
			if (!off_warned)
				warn("warning: %s: t = %.6g s: %s: the run goes on over the "
				    "grid's flat extension (--off-road flat)", rn,
				    row[0], e.msg);
			off_warned = 1;
			if (off_rows++ == 0)
				off_t = row[0];
		}
		/* the header once the first row is known to be good, so that
		 * an error at the start leaves standard output empty */
		if (nrows == 0) {
			if (csvio_write_meta(out, &meta, &e) != RQ_OK ||
			    csvio_write_header(out, names, n + 1, &e) != RQ_OK)
				die_err(&e);
			kv_free(&meta);
		}
		if (csvio_write_row(out, row, n + 1, &e) != RQ_OK)
			die_err(&e);
		if (++nrows % 64 == 0)
			cli_check_write(out, cc.out_path);
		if (cc.verbose && nrows % 100 == 0) {
			mbd_sim_stats(sim, &st);
			cli_progress(&cc, "t = %g s, %ld steps", t, st.steps);
		}
	}
	if (rc < 0)
		die("%s: %s", model, e.msg);
	if (nrows == 0)
		die("%s: no output row", model);
	mbd_sim_stats(sim, &st);
	if (have_rinfo && off_road == OFF_ROAD_FLAT) {
		kv_setf(&meta, NULL, "off_road_rows", "%ld", off_rows);
		if (off_rows > 0)
			setd(&meta, "off_road_first_t", off_t);
	}
	kv_setf(&meta, NULL, "steps", "%ld", st.steps);
	kv_setf(&meta, NULL, "residual_evals", "%ld", st.res_evals);
	kv_setf(&meta, NULL, "jacobian_evals", "%ld", st.jac_evals);
	if (o.jacobian == MBD_JAC_FD)
		kv_setf(&meta, NULL, "fd_residual_evals", "%ld", st.fd_res_evals);
	kv_setf(&meta, NULL, "linear_setups", "%ld", st.lin_setups);
	kv_setf(&meta, NULL, "newton_iterations", "%ld", st.newton_iters);
	kv_setf(&meta, NULL, "newton_failures", "%ld", st.newton_fails);
	kv_setf(&meta, NULL, "error_test_failures", "%ld", st.err_test_fails);
	kv_setf(&meta, NULL, "last_order", "%d", st.last_order);
	setd(&meta, "last_step", st.last_step);
	setd(&meta, "max_constraint_violation", st.max_phi);
	setd(&meta, "max_velocity_violation", st.max_phiv);
	if (csvio_write_meta(out, &meta, &e) != RQ_OK)
		die_err(&e);
	/* the wall time goes to standard error only: the output is the same
	 * bytes for the same inputs */
	cli_progress(&cc, "done: t = %g s, %ld steps, %ld residual and %ld "
	    "Jacobian evaluations, max |Phi| %.3g, max |Phi_x v| %.3g, wall "
	    "%.6f s", st.t, st.steps, st.res_evals, st.jac_evals, st.max_phi,
	    st.max_phiv, cli_now() - t0);
	kv_free(&meta);
	mbd_sim_free(sim);
	mbd_system_free(s);
	mbd_vehicle_free(veh);
	road_free(rd);
	free(idx);
	free(names);
	free(row);
	cli_out_close(out);
	cli_finish();
}
