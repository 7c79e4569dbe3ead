/*
** The report, long-run and scale-out options of petzval stray (stray_report.h).
*/
#include "stray_report.h"

#include <math.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/alloc.h"
#include "core/clock.h"
#include "core/version.h"
#include "nonseq/checkpoint.h"
#include "nonseq/mount.h"
#include "pst_report.h"
#include "pst_split.h"

static const char *const CMD = "stray";

void stray_report_opts_init(struct stray_report_opts *ro)
{
	memset(ro, 0, sizeof *ro);
	ro->image_px = 128;
	ro->field = -1;
	ro->checkpoint_s = 60;
	ro->n_ranks = 1;
}

void stray_report_help(FILE *f)
{
	fprintf(f,
	        "reports:\n"
	        "  --image FILE.exr    stray-light image per angle: EXR layers direct, ghost, scatter,\n"
	        "                      total (PST per pixel) and a log-scale PNG preview beside it\n"
	        "  --image-px N        image pixels per side (default 128)\n"
	        "  --cone DEG          also the off-field cone: directions uniform in solid angle from\n"
	        "                      the field edge to DEG off axis, all azimuths\n"
	        "  --field DEG         the field's half-angle (default: the lens's largest field angle)\n"
	        "  --plot FILE         log10 PST against angle with error bars (.png, .svg, .pdf)\n"
	        "  --compare LENS.zmx  the same angles for a second device (its sidecar mount), on the\n"
	        "                      plot and in the report\n"
	        "  --report FILE.html  one self-contained page: tables, plot, images\n"
	        "long runs:\n"
	        "  --checkpoint FILE   save the finished chunks there every --checkpoint-every seconds\n"
	        "  --checkpoint-every S  (default 60)\n"
	        "  --resume            start from the checkpoint; the numbers equal an uninterrupted run\n"
	        "  --plan              with --error: print the rays and core-hours a pilot predicts, stop\n"
	        "  under mpirun -np N the chunks are split over the ranks, with the numbers of one process\n");
}

static int need_positive(const char *opt, const char *v, double x)
{
	if (!(x > 0) || !isfinite(x)) {
		cli_error(CMD, "option '%s' needs a positive number, not '%s'", opt, v);
		return EXIT_USAGE;
	}
	return 0;
}

int stray_report_option(int argc, char **argv, int *i, struct stray_report_opts *ro)
{
	const char *a = argv[*i], *v;
	const char **sp = !strcmp(a, "--image")       ? &ro->image
	                  : !strcmp(a, "--plot")       ? &ro->plot
	                  : !strcmp(a, "--report")     ? &ro->report
	                  : !strcmp(a, "--compare")    ? &ro->compare
	                  : !strcmp(a, "--checkpoint") ? &ro->checkpoint
	                                               : NULL;
	if (sp) {
		if (!(v = cli_value(CMD, argc, argv, i, "a file name")))
			return EXIT_USAGE;
		*sp = v;
		return 0;
	}
	if (!strcmp(a, "--cone") || !strcmp(a, "--field") || !strcmp(a, "--checkpoint-every")) {
		double x;
		if (!(v = cli_value(CMD, argc, argv, i, "a value")) || !cli_parse_double(CMD, a, v, &x))
			return EXIT_USAGE;
		if (need_positive(a, v, x))
			return EXIT_USAGE;
		if (a[2] == 'c' && a[3] == 'o')
			ro->cone = x;
		else if (a[2] == 'f')
			ro->field = x;
		else
			ro->checkpoint_s = x;
		if ((a[2] == 'c' && a[3] == 'o') && x >= 90) {
			cli_error(CMD, "option '--cone' needs an angle below 90 degrees, not '%s'", v);
			return EXIT_USAGE;
		}
		return 0;
	}
	if (!strcmp(a, "--image-px")) {
		int x;
		if (!(v = cli_value(CMD, argc, argv, i, "a value")) || !cli_parse_int(CMD, a, v, &x))
			return EXIT_USAGE;
		if (x < 8 || x > 2048) {
			cli_error(CMD, "option '--image-px' needs a number from 8 to 2048, not '%s'", v);
			return EXIT_USAGE;
		}
		ro->image_px = x;
		return 0;
	}
	if (!strcmp(a, "--resume")) {
		ro->resume = true;
		return 0;
	}
	if (!strcmp(a, "--plan")) {
		ro->plan_only = true;
		return 0;
	}
	return CLI_NEXT;
}

/* ---------------------------------------------------------------- progress */

static int bar_open;   /* a bar is on the line: end it before other output */

static void bar_end(void)
{
	if (bar_open)
		fputc('\n', stderr);
	bar_open = 0;
}

static void draw(double frac, const char *what, double left_s)
{
	bar_open = 1;
	int w = 30, k = (int)(frac * w + 0.5);
	char b[40];
	for (int j = 0; j < w; j++)
		b[j] = j < k ? '#' : '.';
	b[w] = 0;
	if (isfinite(left_s) && left_s >= 0)
		fprintf(stderr, "\r%s %s [%s] %3.0f%% %s, %.0f s left   ", cli_progname, CMD, b, 100 * frac,
		        what, left_s);
	else
		fprintf(stderr, "\r%s %s [%s] %3.0f%% %s   ", cli_progname, CMD, b, 100 * frac, what);
}

static int progress_point(void *ud, int point, long long done, long long planned, double rel)
{
	struct stray_report_opts *ro = ud;
	char what[96];
	if (isfinite(rel))
		snprintf(what, sizeof what, "angle %d/%d, %lld rays, rel.err %.3f", point + 1, ro->n_points,
		         done, rel);
	else
		snprintf(what, sizeof what, "angle %d/%d, %lld rays", point + 1, ro->n_points, done);
	/* with --error the most is rarely used: the plan says how far the run goes */
	double want = (double)planned;
	if (point >= 0 && point < 256 && ro->plan_pt[point] > 0)
		want = fmin(want, fmax(ro->plan_pt[point], 1.0));
	double frac = want > 0 ? fmin((double)done / want, 1.0) : 0;
	draw(frac, what, NAN);
	if (done >= planned)
		bar_end();
	return 0;
}

static void progress_chunks(void *ud, uint64_t done, uint64_t n, double elapsed)
{
	(void)ud;
	char what[64];
	snprintf(what, sizeof what, "%llu/%llu chunks", (unsigned long long)done, (unsigned long long)n);
	double frac = n ? (double)done / (double)n : 1.0;
	draw(frac, what, frac > 0 ? elapsed * (1 - frac) / frac : (double)NAN);
	if (done >= n)
		bar_end();
}

/* ---------------------------------------------------------------- set-up */

int stray_report_prepare(struct stray_report_opts *ro, struct pz_pst_opts *po, bool json)
{
	if (stray_mpi_init(&ro->rank, &ro->n_ranks) < 0)
		return EXIT_SYSTEM;
	if (ro->resume && !ro->checkpoint) {
		cli_error(CMD, "option '--resume' needs '--checkpoint FILE'");
		return EXIT_USAGE;
	}
	if (ro->plan_only && !(po->target_error > 0)) {
		cli_error(CMD, "option '--plan' needs '--error E'");
		return EXIT_USAGE;
	}
	if (ro->image || ro->report)
		po->image_px = ro->image_px;
	ro->progress = isatty(2) && ro->rank == 0;
	(void)json;
	if (ro->progress) {
		po->progress = progress_point;
		po->progress_ud = ro;
	}
	return CLI_NEXT;
}

/* The field's half-angle: --field, else the lens's largest angle field. */
static double field_half(const struct stray_report_opts *ro, const struct pz_lens *lens)
{
	if (ro->field > 0)
		return ro->field;
	double m = 0;
	if (lens && lens->field_type == PZ_FIELD_ANGLE)
		for (int k = 0; k < lens->n_fields; k++)
			m = fmax(m, hypot(lens->fields[k].x, lens->fields[k].y));
	return m;
}

/* The points of the command, in cmd_stray's order, then the cone. */
static int make_points(const struct stray_report_opts *ro, const struct pz_pst *ps, const double *angles,
                       int n_ang, const double *az, int n_az, struct pz_pst_split_point **out)
{
	int n = 0;
	struct pz_pst_split_point *p = pz_calloc((size_t)(n_ang * n_az + 1), sizeof *p);
	if (!p)
		return -1;
	for (int a = 0; a < n_ang; a++)
		for (int z = 0; z < n_az; z++) {
			p[n].angle_deg = angles[a];
			p[n].azimuth_deg = ps->opts.azimuth_ring ? 0.0 : az[z];
			n++;
			if (ps->opts.azimuth_ring)
				break;
		}
	if (ro->cone > 0) {
		p[n].angle_deg = field_half(ro, ps->lens);
		p[n].cone_deg = ro->cone;
		n++;
	}
	*out = p;
	return n;
}

/* A pilot of each point: the rays and core-hours for the target error. */
static int plan(struct stray_report_opts *ro, struct pz_pst *ps, const struct pz_pst_split_point *pts,
                int n, struct pz_diag_list *dl)
{
	struct pz_pst pilot = *ps;    /* shallow: the same scene, other run options */
	long long cr = ps->opts.chunk_rays;
	long long prays = ps->opts.min_rays > 0 ? ps->opts.min_rays : 16 * cr;
	pilot.opts.rays = prays;
	pilot.opts.target_error = 0;
	pilot.opts.progress = NULL;
	pilot.opts.image_px = 0;
	double worst = 0;
	for (int k = 0; k < n; k++) {
		if (pts[k].cone_deg > 0)
			continue;   /* the cone follows the largest of the angles' plans */
		struct pz_pst_point p;
		double t0 = pz_now_s();
		if (pz_pst_run_point(&pilot, k, pts[k].angle_deg, pts[k].azimuth_deg, &p, dl) < 0)
			return -1;
		double secs = pz_now_s() - t0;
		double rel = p.pst > 0 ? p.pst_err / p.pst : (double)NAN;
		struct pz_plan pl;
		int th = ps->opts.threads > 1 ? ps->opts.threads : 1;
		if (ro->rank == 0) {
			if (pz_plan_from_pilot((double)p.tally.rays, rel, secs, th, ps->opts.target_error, &pl) == 0) {
				fprintf(stderr,
				        "%s %s: plan: %g deg: rel. error %.3g after a pilot of %lld rays in %.2f s; "
				        "%.3g rays expected for %.3g, %.3g core-hours (%.3g h on %d thread%s)\n",
				        cli_progname, CMD, pts[k].angle_deg, rel, p.tally.rays, secs, pl.rays, ps->opts.target_error,
				        pl.core_hours, pl.wall_hours / (ro->n_ranks > 0 ? ro->n_ranks : 1),
				        th * ro->n_ranks, th * ro->n_ranks > 1 ? "s" : "");
				worst = fmax(worst, pl.rays);
				if (k < 256)
					ro->plan_pt[k] = pl.rays;
			} else {
				fprintf(stderr, "%s %s: plan: %g deg: nothing detected in a pilot of %lld rays\n",
				        cli_progname, CMD,
				        pts[k].angle_deg, p.tally.rays);
			}
		} else if (pz_plan_from_pilot((double)p.tally.rays, rel, secs, th, ps->opts.target_error, &pl) == 0) {
			worst = fmax(worst, pl.rays);
		}
		pz_pst_point_release(&p);
	}
	ro->plan_rays = worst;
	return 0;
}

/* Ctrl-C during a checkpointed run: finish the running chunks, write the
 * checkpoint, stop (a second Ctrl-C kills as usual). */
static volatile int cancel_flag;

static void on_sigint(int sig)
{
	cancel_flag = 1;
	signal(sig, SIG_DFL);
}

int stray_report_run(struct stray_report_opts *ro, struct pz_pst *ps, const struct cli_lens_opts *lo,
                     const double *angles, int n_ang, const double *az, int n_az,
                     struct pz_diag_list *dl)
{
	struct pz_pst_split_point *pts = NULL;
	int n = make_points(ro, ps, angles, n_ang, az, n_az, &pts);
	if (n < 0)
		return EXIT_SYSTEM;
	ro->n_points = n;
	ro->cmd_lens = lo->path;
	if (ps->opts.target_error > 0 && plan(ro, ps, pts, n, dl) < 0) {
		pz_free(pts);
		return cli_failure_status(dl);
	}
	if (ro->plan_only) {
		pz_free(pts);
		return EXIT_OK;
	}
	bool driver = ro->checkpoint || ro->n_ranks > 1;
	int n_drv = driver ? n : 0;                    /* the driver runs every point */
	int first = 0;
	if (!driver && ro->cone > 0) {
		first = n - 1;                              /* only the cone goes through it */
		n_drv = 1;
	}
	if (n_drv == 0) {
		pz_free(pts);
		return CLI_NEXT;
	}
	if (driver && ps->opts.target_error > 0 && ro->plan_rays > 0) {
		/* a fixed count that every rank agrees on: the plan's, within --rays */
		double r = fmin(ro->plan_rays, (double)ps->opts.rays);
		ps->opts.rays = (long long)ceil(r);
	}
	struct pz_split_opts so;
	pz_split_opts_default(&so);
	so.threads = ps->opts.threads > 1 ? ps->opts.threads : 1;
	so.rank = (uint64_t)ro->rank;
	so.n_ranks = (uint64_t)ro->n_ranks;
	so.tr = ro->n_ranks > 1 ? stray_mpi_transport() : NULL;
	so.checkpoint = ro->checkpoint;
	so.checkpoint_s = ro->checkpoint_s;
	if (ro->checkpoint) {
		so.cancel = &cancel_flag;
		signal(SIGINT, on_sigint);
	}
	if (ro->progress) {
		so.progress = progress_chunks;
		so.progress_ud = ro;
	}
	/* the key: the bytes of the lens and mount files and the points
	 * (pz_pst_split_run adds the options) */
	so.key = PZ_CKPT_KEY_INIT;
	const char *keyed[2] = { lo->path, ro->mount };
	for (int k = 0; k < 2; k++) {
		unsigned char *buf = NULL;
		size_t len = 0;
		struct pz_diag_list tmp;
		pz_diag_list_init(&tmp);
		if (keyed[k] && pz_file_read(keyed[k], &buf, &len, &tmp) == 0)
			so.key = pz_ckpt_key(so.key, buf, len);
		so.key = pz_ckpt_key(so.key, &k, sizeof k);   /* no mount differs from an empty one */
		pz_free(buf);
		pz_diag_list_release(&tmp);
	}
	struct pz_pst_point *out = pz_calloc((size_t)n_drv, sizeof *out);
	if (!out) {
		pz_free(pts);
		return EXIT_SYSTEM;
	}
	/* --resume without a checkpoint yet starts afresh (a job script can always pass it) */
	bool resume = ro->resume && access(ro->checkpoint, F_OK) == 0;
	int st = pz_pst_split_run(ps, pts + first, n_drv, &so, resume, out, dl);
	if (ro->checkpoint)
		signal(SIGINT, SIG_DFL);
	bar_end();
	pz_free(pts);
	if (st == 1) {
		if (ro->rank == 0)
			cli_error(CMD, "stopped; '--resume' continues from '%s'", ro->checkpoint);
		for (int k = 0; k < n_drv; k++)
			pz_pst_point_release(&out[k]);
		pz_free(out);
		return EXIT_INPUT;
	}
	if (st) {
		for (int k = 0; k < n_drv; k++)
			pz_pst_point_release(&out[k]);
		pz_free(out);
		return cli_failure_status(dl);
	}
	if (ro->rank != 0) {
		pz_free(out);
		return EXIT_OK;
	}
	if (ro->cone > 0) {
		ro->cone_pt = out[n_drv - 1];
		memset(&out[n_drv - 1], 0, sizeof out[n_drv - 1]);   /* moved */
		ro->have_cone = true;
		n_drv--;
	}
	if (driver)
		ro->pre = out;
	else
		pz_free(out);
	return CLI_NEXT;
}

int stray_report_point(struct stray_report_opts *ro, const struct pz_pst *ps, int n_res,
                       double angle, double azimuth, struct pz_pst_point *p, struct pz_diag_list *dl)
{
	if (ro->pre) {
		*p = ro->pre[n_res];
		memset(&ro->pre[n_res], 0, sizeof ro->pre[n_res]);
		return 0;
	}
	int rc = pz_pst_run_point(ps, n_res, angle, azimuth, p, dl);
	bar_end();
	return rc;
}

void stray_report_release(struct stray_report_opts *ro)
{
	if (ro->pre) {
		for (int k = 0; k < ro->n_points; k++)
			pz_pst_point_release(&ro->pre[k]);
		pz_free(ro->pre);
		ro->pre = NULL;
	}
	if (ro->have_cone)
		pz_pst_point_release(&ro->cone_pt);
	ro->have_cone = false;
}

/* ---------------------------------------------------------------- outputs */

/* FILE.exr -> FILE<suffix>.<ext> (the extension replaced or added). */
static void derive(char *out, size_t n, const char *path, const char *suffix, const char *ext)
{
	const char *dot = strrchr(path, '.'), *slash = strrchr(path, '/');
	size_t stem = dot && (!slash || dot > slash) ? (size_t)(dot - path) : strlen(path);
	snprintf(out, n, "%.*s%s.%s", (int)stem, path, suffix, ext);
}

struct figs {
	char path[16][1024];
	char caption[16][512];
	int n;
};

static int write_image(const struct stray_report_opts *ro, const char *base, const char *suffix,
                       const struct pz_pst_point *p, const struct pz_pst *ps, const char *what,
                       struct figs *fg, struct pz_diag_list *dl)
{
	if (!p->image[0])
		return 0;
	char exr[1024], png[1024];
	derive(exr, sizeof exr, base, suffix, "exr");
	derive(png, sizeof png, base, suffix, "png");
	char px[32], ang[64], rays[32], seed[32], det[64];
	snprintf(px, sizeof px, "%d", ps->opts.image_px);
	snprintf(ang, sizeof ang, "%s", what);
	snprintf(rays, sizeof rays, "%lld", p->tally.rays);
	snprintf(seed, sizeof seed, "%llu", (unsigned long long)ps->opts.seed);
	snprintf(det, sizeof det, "%.6g mm square, centred", 2 * ps->det_r);
	const char *meta[] = {"lens", ro->cmd_lens ? ro->cmd_lens : "", "source", ang,
	                      "units", "PST per pixel", "detector", det, "rays", rays, "seed", seed,
	                      "petzvalVersion", PZ_VERSION_STRING};
	double lo, hi;
	int st = pz_stray_image_write(ro->image ? exr : NULL, png, ps->opts.image_px,
	                              (const double *const *)p->image, 6, meta, 7, &lo, &hi, dl);
	if (st)
		return -1;
	if (fg->n < 16) {
		snprintf(fg->path[fg->n], sizeof fg->path[0], "%s", png);
		snprintf(fg->caption[fg->n], sizeof fg->caption[0],
		         "Stray-light image, %s: tiles direct | ghost (top), scatter | total (bottom); "
		         "log10 scale of PST per pixel from %.2e (left of the bar) to %.2e (right), "
		         "black: nothing detected; %d x %d pixels over the %.4g mm detector",
		         what, lo, hi, ps->opts.image_px, ps->opts.image_px, 2 * ps->det_r);
		fg->n++;
	}
	return 0;
}

/* The second device of --compare: the same points with its own sidecar mount. */
struct other {
	struct pz_lens *lens;
	struct pz_mount *m;
	struct pz_pst ps;
	bool ps_ok;
	struct pz_pst_point *pts;
	int n;
};

static int run_other(const struct stray_report_opts *ro, const struct cli_lens_opts *lo,
                     const struct pz_pst_opts *po, const double *angles, int n_ang,
                     const double *az, int n_az, struct other *o, struct pz_diag_list *dl)
{
	struct cli_lens_opts l2 = *lo;
	l2.path = ro->compare;
	int status;
	o->lens = cli_load_lens(CMD, &l2, &status);
	if (!o->lens)
		return -1;
	char *side = pz_mount_sidecar_path(ro->compare);
	if (side && access(side, R_OK) == 0 && pz_mount_read_file(side, &o->m, dl) != PZ_OK) {
		pz_free(side);
		return -1;
	}
	pz_free(side);
	struct pz_pst_opts p2 = *po;
	p2.progress = NULL;
	if (pz_pst_setup(&o->ps, o->lens, o->m, &p2, dl) < 0)
		return -1;
	o->ps_ok = true;
	o->pts = pz_calloc((size_t)(n_ang * n_az + 1), sizeof *o->pts);
	if (!o->pts)
		return -1;
	for (int a = 0; a < n_ang; a++)
		for (int z = 0; z < n_az; z++) {
			if (ro->progress)
				fprintf(stderr, "\r%s %s: %s: angle %d of %d   ", cli_progname, CMD, ro->compare, o->n + 1,
				        ro->n_points);
			if (pz_pst_run_point(&o->ps, o->n, angles[a], po->azimuth_ring ? 0.0 : az[z], &o->pts[o->n],
			                     dl) < 0)
				return -1;
			o->n++;
			if (po->azimuth_ring)
				break;
		}
	if (ro->progress)
		fputc('\n', stderr);
	return 0;
}

static void other_release(struct other *o)
{
	for (int k = 0; k < o->n; k++)
		pz_pst_point_release(&o->pts[k]);
	pz_free(o->pts);
	if (o->ps_ok)
		pz_pst_release(&o->ps);
	pz_mount_free(o->m);
	if (o->lens)
		pz_lens_free(o->lens);
}

static const char *base_name(const char *p)
{
	const char *s = strrchr(p, '/');
	return s ? s + 1 : p;
}

/* The curve of a run: points at azimuth az0 (the first), sorted as given. */
static void curve_of(const struct pz_pst_point *pts, int n, const char *label, double *x, double *y,
                     double *e, struct pz_pst_curve *c)
{
	int m = 0;
	for (int k = 0; k < n; k++) {
		if (pts[k].azimuth_deg != pts[0].azimuth_deg)
			continue;
		x[m] = pts[k].angle_deg;
		y[m] = pts[k].pst;
		e[m] = pts[k].pst_err;
		m++;
	}
	*c = (struct pz_pst_curve){label, m, x, y, e};
}

int stray_report_finish(struct stray_report_opts *ro, struct pz_pst *ps, const struct cli_lens_opts *lo,
                        const struct pz_pst_opts *po, const double *angles, int n_ang,
                        const double *az, int n_az, const struct pz_pst_point *res, int n_res,
                        int show, struct pz_diag_list *dl)
{
	if (!ro->image && !ro->plot && !ro->report && !ro->have_cone)
		return 0;
	if (ro->have_cone && !lo->json) {
		const struct pz_pst_point *p = &ro->cone_pt;
		printf("\noff-field cone %.4g to %.4g deg (directions uniform in solid angle, all azimuths):"
		       " PST %.4e, s.e. %.3e, direct %.4e, ghost %.4e, scatter %.4e, %lld rays\n",
		       field_half(ro, ps->lens), ro->cone, p->pst, p->pst_err, p->pst_class[0],
		       p->pst_class[1], p->pst_class[2], p->tally.rays);
	}
	int rc = 0;
	struct figs *fg = pz_calloc(1, sizeof *fg);
	struct other oth;
	memset(&oth, 0, sizeof oth);
	if (!fg)
		return -1;
	char plot_path[1024] = "";
	/* the images: with --image at the given names, for --report beside the report */
	const char *img_base = ro->image ? ro->image : ro->report;
	char tmpbase[1024];
	if (!ro->image && ro->report) {
		derive(tmpbase, sizeof tmpbase, ro->report, ".img", "exr");
		img_base = tmpbase;
	}
	for (int k = 0; k < n_res && !rc && img_base; k++) {
		char suffix[96] = "", what[96];
		if (n_res > 1)
			snprintf(suffix, sizeof suffix, po->azimuth_ring || n_az == 1 ? "-%gdeg" : "-%gdeg-az%g",
			         res[k].angle_deg, res[k].azimuth_deg);
		if (po->azimuth_ring)
			snprintf(what, sizeof what, "%g deg off axis, all azimuths", res[k].angle_deg);
		else
			snprintf(what, sizeof what, "%g deg off axis, azimuth %g deg", res[k].angle_deg,
			         res[k].azimuth_deg);
		rc = write_image(ro, img_base, suffix, &res[k], ps, what, fg, dl);
	}
	if (!rc && ro->have_cone && img_base) {
		char what[128];
		snprintf(what, sizeof what, "the off-field cone %.4g to %.4g deg", field_half(ro, ps->lens),
		         ro->cone);
		rc = write_image(ro, img_base, "-cone", &ro->cone_pt, ps, what, fg, dl);
	}
	if (!rc && ro->compare)
		rc = run_other(ro, lo, po, angles, n_ang, az, n_az, &oth, dl);
	if (!rc && (ro->plot || ro->report) && n_res > 0) {
		if (ro->plot)
			snprintf(plot_path, sizeof plot_path, "%s", ro->plot);
		else
			derive(plot_path, sizeof plot_path, ro->report, ".plot", "png");
		/* a PNG for the report when the plot asked for is SVG or PDF */
		const char *ext = strrchr(plot_path, '.');
		char report_plot[1024];
		snprintf(report_plot, sizeof report_plot, "%s", plot_path);
		bool extra = ro->report && (!ext || strcmp(ext, ".png"));
		if (extra)
			derive(report_plot, sizeof report_plot, plot_path, ".report", "png");
		int nmax = n_res > oth.n ? n_res : oth.n;
		double *buf = pz_calloc((size_t)(6 * nmax + 6), sizeof *buf);
		if (!buf) {
			rc = -1;
		} else {
			struct pz_pst_curve cv[2];
			char l1[256], l2[256];
			snprintf(l1, sizeof l1, "%s", base_name(lo->path));
			curve_of(res, n_res, l1, buf, buf + nmax, buf + 2 * nmax, &cv[0]);
			int nc = 1;
			if (oth.n) {
				snprintf(l2, sizeof l2, "%s", base_name(ro->compare));
				curve_of(oth.pts, oth.n, l2, buf + 3 * nmax, buf + 4 * nmax, buf + 5 * nmax, &cv[1]);
				nc = 2;
			}
			double fe = field_half(ro, ps->lens);
			const char *title = "PST against off-axis angle (error bars: 1 s.e.)";
			if (ro->plot)
				rc = pz_pst_plot(plot_path, cv, nc, fe, title, dl) ? -1 : 0;
			if (!rc && (extra || !ro->plot))
				rc = pz_pst_plot(report_plot, cv, nc, fe, title, dl) ? -1 : 0;
			pz_free(buf);
			if (!rc && ro->report && fg->n < 16) {
				memmove(fg->path[1], fg->path[0], (size_t)fg->n * sizeof fg->path[0]);
				memmove(fg->caption[1], fg->caption[0], (size_t)fg->n * sizeof fg->caption[0]);
				snprintf(fg->path[0], sizeof fg->path[0], "%s", report_plot);
				snprintf(fg->caption[0], sizeof fg->caption[0],
				         "log10 PST against the off-axis angle, error bars 1 standard error; "
				         "dashed: the field edge at %.4g deg", fe);
				fg->n++;
			}
			if (!rc && extra)
				snprintf(plot_path, sizeof plot_path, "%s", report_plot);
			else if (!rc && ro->plot)
				plot_path[0] = 0;   /* asked for: keep it */
		}
	}
	if (!rc && ro->report) {
		struct pz_pst_report_run runs[2];
		int nr = 1;
		double fe = field_half(ro, ps->lens);
		runs[0] = (struct pz_pst_report_run){base_name(lo->path), lo->path, ps, res, n_res,
		                                      ro->have_cone ? &ro->cone_pt : NULL, ro->cone, fe};
		if (oth.n)
			runs[nr++] = (struct pz_pst_report_run){base_name(ro->compare), ro->compare, &oth.ps,
			                                         oth.pts, oth.n, NULL, 0, fe};
		struct pz_pst_report_fig rf[16];
		for (int k = 0; k < fg->n; k++)
			rf[k] = (struct pz_pst_report_fig){fg->path[k], fg->caption[k]};
		char notes[1024];
		snprintf(notes, sizeof notes,
		         "petzval %s; lens %s; wavelength %.4g um; detector: disc of radius %.4g mm (%.6g mm^2); "
		         "source: collimated, filling a disc of radius %.4g mm; %lld rays per angle in chunks of "
		         "%d, seed %llu, %d thread%s%s; importance sampling %s; ghost order %d, up to %d "
		         "scatter events per path.%s",
		         PZ_VERSION_STRING, lo->path, ps->wave_um, ps->det_r, ps->det_area, ps->src_r,
		         ps->opts.rays, ps->opts.chunk_rays, (unsigned long long)ps->opts.seed,
		         ps->opts.threads > 1 ? ps->opts.threads : 1, ps->opts.threads > 1 ? "s" : "",
		         ro->n_ranks > 1 ? " per rank, several MPI ranks" : "", ps->opts.importance ? "on" : "off",
		         ps->opts.ghost_order, ps->opts.max_scatter,
		         ro->have_cone ? " The off-field cone: source directions uniform in solid angle between "
		                         "the field edge and the cone's half-angle, at all azimuths, "
		                         "stratified in cos(theta) over the chunks." : "");
		rc = pz_pst_report_html(ro->report, "Stray-light report", notes, runs, nr, rf, fg->n, show, dl)
		         ? -1 : 0;
	}
	/* images and plots made only for the report do not stay beside it */
	if (ro->report && !ro->image)
		for (int k = 0; k < fg->n; k++)
			if (strcmp(fg->path[k], ro->plot ? ro->plot : ""))
				unlink(fg->path[k]);
	if (plot_path[0] && ro->report && (!ro->plot || strcmp(plot_path, ro->plot)))
		unlink(plot_path);
	other_release(&oth);
	pz_free(fg);
	return rc;
}
