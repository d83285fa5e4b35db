/*
 * road-to-rgr — converts a road (a frame of an rgrd stream, an OpenCRG
 * file or an x,y,z CSV grid) into the regular-grid files simulators
 * read: rgrd, OpenCRG text and binary, ADAMS 3D shell road, OBJ, CSV.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "roadfmt.h"

enum { OPT_KEEP_NAN = CLI_OPT_FIRST_PRIVATE };

static void
usage(FILE *fp)
{
	fputs("usage: road-to-rgr [-f FORMAT] [-i INDEX|all] "
	    "[-R xmin/xmax/ymin/ymax] [-I dx[/dy]]\n"
	    "                   [--keep-nan] [-o FILE] [-v] [FILE]\n"
	    "Converts one road (an rgrd frame, an OpenCRG file or an x,y,z CSV "
	    "grid, detected\nfrom the content) to FORMAT:\n"
	    "  rgrd     roaduq road grid (default unless the input is rgrd)\n"
	    "  crg      ASAM OpenCRG text (LDFI)\n"
	    "  crg-bin  ASAM OpenCRG binary (KDBI)\n"
	    "  rdf      MSC ADAMS 3D shell road\n"
	    "  obj      Wavefront OBJ mesh\n"
	    "  xyz      CSV x,y,<layers> (z[,mu], z,std, ...)\n"
	    "Without -f the format follows the -o suffix (.rgrd .crg .rdf .obj "
	    ".csv .xyz).\n"
	    "  -i INDEX     the frame with realization index INDEX (default: the "
	    "first);\n"
	    "               all: every frame (rgrd and xyz output)\n"
	    "  -R x0/x1/y0/y1  crop to this region\n"
	    "  -I dx[/dy]   resample (bilinear) at this spacing\n"
	    "  --keep-nan   xyz: write missing nodes as nan rows\n"
	    "  -o FILE      write FILE atomically (default standard output)\n"
	    "  -v           report what was converted on standard error\n"
	    "  -h, --help   this text;  --version  the version\n", fp);
}

/* Warns of the layers of the list layers that format f does not carry:
 * OpenCRG holds the elevation alone, RDF and OBJ the elevation and mu,
 * rgrd and xyz every layer. */
static void
warn_dropped(road_fmt f, const char *layers)
{
	const char *p = strchr(layers, ',');
	int n;

	if (f == ROAD_FMT_RGRD || f == ROAD_FMT_XYZ)
		return;
	for (; p; p = strchr(p, ',')) {
		n = (int)strcspn(++p, ",");
		if (f == ROAD_FMT_CRG || f == ROAD_FMT_CRG_BIN || n != 2 ||
		    strncmp(p, "mu", 2) != 0)
			warn("warning: %s carries %s only; the %.*s layer is "
			    "not written", f == ROAD_FMT_CRG || f ==
			    ROAD_FMT_CRG_BIN ? "OpenCRG" : f == ROAD_FMT_RDF ?
			    "RDF" : "OBJ", f == ROAD_FMT_CRG || f ==
			    ROAD_FMT_CRG_BIN ? "elevation" : "elevation and mu",
			    n, p);
	}
}

int
main(int argc, char **argv)
{
	static const struct option longopts[] = {
		{ "format", required_argument, NULL, 'f' },
		{ "index", required_argument, NULL, 'i' },
		{ "region", required_argument, NULL, 'R' },
		{ "increment", required_argument, NULL, 'I' },
		{ "keep-nan", no_argument, NULL, OPT_KEEP_NAN },
		CLI_COMMON_LONG,
		{ NULL, 0, NULL, 0 }
	};
	cli_common cc = { .usage = usage };
	road_sink_opts so = { 0 };
	const char *in_path = NULL, *iarg = NULL;
	double region[4], dx = 0, dy = 0;
	int fmt = -1, has_region = 0, all = 0, c, rc, nroads = 0;
	uint64_t want = 0;
	road_src *src;
	road_sink *sink;
	road_info info;
	FILE *in, *out;
	rq_err e;

	cli_init(argv);
	while ((c = getopt_long(argc, argv, "f:i:R:I:" CLI_COMMON_SHORT,
	    longopts, NULL)) != -1) {
		switch (c) {
		case 'f':
			if ((fmt = road_fmt_parse(optarg)) < 0)
				cli_opt_error(&cc, "-f: unknown format '%s' (rgrd, "
				    "crg, crg-bin, rdf, obj, xyz)", optarg);
			break;
		case 'i':
			iarg = optarg;
			if (strcmp(optarg, "all") == 0)
				all = 1;
			else if (cli_parse_u64(optarg, &want) != 0)
				cli_opt_error(&cc, "-i: expected a realization "
				    "index or 'all', not '%s'", optarg);
			break;
		case 'R':
			cli_opt_region(&cc, optarg, region);
			has_region = 1;
			break;
		case 'I':
			cli_opt_increment(&cc, optarg, &dx, &dy);
			break;
		case OPT_KEEP_NAN:
			so.keep_nan = 1;
			break;
		case '?':
			cc.nerr++;
			break;
		default:
			if (!cli_common_opt(&cc, c, optarg))
				cc.nerr++;
		}
	}
	if (argc - optind > 1)
		cli_opt_error(&cc, "at most one input file");
	else if (optind < argc)
		in_path = argv[optind];
	if (fmt < 0 && cc.out_path)
		fmt = road_fmt_from_suffix(cc.out_path);
	if (all && fmt >= 0 && !road_fmt_multi((road_fmt)fmt))
		cli_opt_error(&cc, "-i all: %s holds one road; use rgrd or xyz",
		    road_fmt_name((road_fmt)fmt));
	cli_check_usage(&cc);

	in = cli_in_open(in_path);
	if (road_src_open(&src, in, cli_in_name(in_path), &e) != RQ_OK)
		die_err(&e);
	if (fmt < 0) {
		if (strcmp(road_src_type(src), "rgrd") == 0)
			cli_usage_error("the input is rgrd: say which format to "
			    "write with -f (or an -o suffix)");
		fmt = ROAD_FMT_RGRD;
	}
	if ((has_region || dx > 0) && road_src_resample(&src, src,
	    has_region ? region : NULL, dx, dy, &e) != RQ_OK)
		die_err(&e);
	so.frame_column = all && fmt == ROAD_FMT_XYZ;
	out = cli_out_open(cc.out_path);
	if (fmt == ROAD_FMT_RGRD || fmt == ROAD_FMT_CRG_BIN)
		cli_refuse_binary_tty(out);
	if (road_sink_new(&sink, (road_fmt)fmt, out, cc.out_path ?
	    cc.out_path : "<stdout>", &so, &e) != RQ_OK)
		die_err(&e);

	for (;;) {
		const float *s;
		uint64_t nodes = 0, missing = 0;
		double zmin = INFINITY, zmax = -INFINITY;
		const char *refl;

		if (all || nroads == 0)
			rc = iarg && !all ? road_src_find(src, want, &info, &e) :
			    road_src_next(src, &info, &e);
		else
			break;
		if (rc < 0)
			die_err(&e);
		if (rc == 0) {
			if (nroads == 0)
				die("%s: no road in the input",
				    cli_in_name(in_path));
			break;
		}
		if (nroads == 0)
			warn_dropped((road_fmt)fmt, info.layers);
		refl = kv_get(&info.meta, "crg_reference_line");
		if (refl && strncmp(refl, "curved", 6) == 0 &&
		    strcmp(road_src_type(src), "crg") == 0)
			warn("warning: %s: the OpenCRG reference line is curved; "
			    "the grid is written in road coordinates (x = u, "
			    "y = v)", cli_in_name(in_path));
		kv_set(&info.meta, "program", "road-to-rgr " RQ_VERSION, NULL);
		if (road_sink_begin(sink, &info, &e) != RQ_OK)
			die_err(&e);
		while ((rc = road_src_slice(src, &s, &e)) == 1) {
			uint32_t j;
			for (j = 0; j < info.g.ny; j++) {
				if (isnan(s[j])) {
					missing++;
					continue;
				}
				if (s[j] < zmin)
					zmin = s[j];
				if (s[j] > zmax)
					zmax = s[j];
			}
			nodes += info.g.ny;
			if (road_sink_slice(sink, s, &e) != RQ_OK)
				die_err(&e);
		}
		if (rc < 0)
			die_err(&e);
		if (road_sink_end(sink, &e) != RQ_OK)
			die_err(&e);
		cli_progress(&cc, "%s (%s) road %llu: %llu x %lu nodes at %g x "
		    "%g m, x %.10g..%.10g, y %.10g..%.10g, %llu missing, z "
		    "%.6g..%.6g m -> %s (%s)", cli_in_name(in_path),
		    road_src_type(src), (unsigned long long)info.g.index,
		    (unsigned long long)info.g.nx, (unsigned long)info.g.ny,
		    info.g.dx, info.g.dy, info.g.x0,
		    info.g.x0 + (double)(info.g.nx - 1) * info.g.dx, info.g.y0,
		    info.g.y0 + (double)(info.g.ny - 1) * info.g.dy,
		    (unsigned long long)missing, zmin, zmax,
		    cc.out_path ? cc.out_path : "<stdout>",
		    road_fmt_name((road_fmt)fmt));
		(void)nodes;
		road_info_clear(&info);
		nroads++;
		cli_check_write(out, cc.out_path);
	}
	road_sink_free(sink);
	road_src_free(src);
	cli_out_close(out);
	if (in != stdin)
		fclose(in);
	cli_finish();
}
