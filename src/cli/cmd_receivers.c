/*
** petzval receivers: the luminance (or illuminance) maps of a scene's
** receivers by forward light tracing or a backward luminance meter, chosen per
** receiver from the medium behind it; each map to an OpenEXR file with its
** per-bin error, its uniformity (min/max, 9-point) on stdout or as JSON.
*/
#include <cjson/cJSON.h>
#include <math.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "core/alloc.h"
#include "core/version.h"
#include "io/exr.h"
#include "io/png.h"
#include "io/scene.h"
#include "nonseq/receiver.h"
#include "nonseq/world.h"

static const char *const CMD = "receivers";

static void help(FILE *f)
{
	fprintf(f,
	        "usage: petzval receivers [options] SCENE.json [-o OUT.exr]\n"
	        "  -o FILE           the map as OpenEXR (layer QUANTITY and QUANTITY_err, one\n"
	        "                    channel Y); several receivers: FILE-NAME.exr each\n"
	        "  --preview FILE    a grey PNG of the map (bins enlarged; several: FILE-NAME.png)\n"
	        "  --receiver NAME   only this receiver (repeatable)\n"
	        "  --estimator E     'auto' (default: the scene's, else chosen per receiver),\n"
	        "                    'forward' (light tracing) or 'backward' (luminance meter)\n"
	        "  --photons N       forward: photons (default 1048576)\n"
	        "  --spp N           backward: samples per bin (default 256)\n"
	        "  --time S          stop each estimator's pass after S seconds, keeping what is done\n"
	        "  --seed N          random seed (default: the scene's, else 1)\n"
	        "  --threads N       threads (default: the scene's, else all cores)\n"
	        "  --json            print the report as JSON (with the maps)\n"
	        "  -q, --quiet       do not print warnings\n");
}

static atomic_int g_cancel;

static void on_sigint(int sig)
{
	(void)sig;
	atomic_store(&g_cancel, 1);
}

/* path with "-name" before its extension when there are several receivers;
 * the name's characters other than letters, digits, '-' and '_' become '_'. */
static void out_name(const char *path, const char *name, bool several, char *buf, size_t n)
{
	if (!several) {
		snprintf(buf, n, "%s", path);
		return;
	}
	const char *dot = strrchr(path, '.'), *slash = strrchr(path, '/');
	if (dot && slash && dot < slash)
		dot = NULL;
	size_t stem = dot ? (size_t)(dot - path) : strlen(path);
	char nm[64];
	size_t k = 0;
	for (; name[k] && k + 1 < sizeof nm; k++) {
		char c = name[k];
		bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
		          c == '-' || c == '_';
		nm[k] = ok ? c : '_';
	}
	nm[k] = '\0';
	snprintf(buf, n, "%.*s-%s%s", (int)stem, path, nm, dot ? dot : "");
}

static int write_exr(const char *path, const struct pz_receiver *r,
                     const struct pz_receiver_result *res, const struct pz_uniformity *u,
                     const char *scene, uint64_t seed, struct pz_diag_list *dl)
{
	static const char *const ch1[] = { "Y" };
	size_t nb = (size_t)res->nx * (size_t)res->ny;
	float *v = pz_malloc(nb * sizeof *v), *e = pz_malloc(nb * sizeof *e);
	if (!v || !e) {
		pz_free(v);
		pz_free(e);
		return PZ_ERR_NOMEM;
	}
	/* EXR rows run from the top: the map's +ey edge first */
	for (int by = 0; by < res->ny; by++)
		for (int bx = 0; bx < res->nx; bx++) {
			size_t src = (size_t)by * (size_t)res->nx + (size_t)bx;
			size_t dst = (size_t)(res->ny - 1 - by) * (size_t)res->nx + (size_t)bx;
			v[dst] = (float)res->value[src];
			e[dst] = (float)res->err[src];
		}
	char err_name[64];
	snprintf(err_name, sizeof err_name, "%s_err", pz_rcv_quantity_name(r->quantity));
	struct pz_exr_layer layers[2] = {
		{ pz_rcv_quantity_name(r->quantity), 1, ch1, v },
		{ err_name, 1, ch1, e },
	};
	char samples[64], seed_s[32], geom[200], unif[200];
	snprintf(samples, sizeof samples, "%llu %s", (unsigned long long)res->samples,
	         res->used == PZ_RCV_FORWARD ? "photons" : "samples per bin");
	snprintf(seed_s, sizeof seed_s, "%llu", (unsigned long long)seed);
	snprintf(geom, sizeof geom, "%g x %g mm in %d x %d bins, cone %g deg", r->width, r->height,
	         r->nx, r->ny, r->cone_deg);
	snprintf(unif, sizeof unif, "min/max %.4g +- %.2g, 9-point %.4g +- %.2g", u->minmax,
	         u->minmax_err, u->nine, u->nine_err);
	const char *meta[] = {
		"receiver", r->name,
		"estimator", pz_rcv_estimator_name(res->used),
		"estimatorReason", res->why,
		"units", pz_rcv_quantity_unit(r->quantity),
		"geometry", geom,
		"samples", samples,
		"seed", seed_s,
		"uniformity", unif,
		"scene", scene,
		"petzvalVersion", PZ_VERSION_STRING,
	};
	int rc = pz_exr_write(path, res->nx, res->ny, layers, 2, meta,
	                      (int)(sizeof meta / sizeof *meta / 2), dl);
	pz_free(v);
	pz_free(e);
	return rc;
}

/* The linear value that pz_png_write_preview at exposure 1 shows as the
 * display value y in [0, 1]: the inverse of its sRGB transfer and of its tone
 * curve x (1 + x / 16) / (1 + x) (src/io/png.h). */
static double untone(double y)
{
	y = fmin(1.0, fmax(0.0, y));
	double l = y <= 0.04045 ? y / 12.92 : pow((y + 0.055) / 1.055, 2.4);
	return 8.0 * (sqrt((1.0 - l) * (1.0 - l) + l / 4.0) - (1.0 - l));
}

/* A grey preview: each bin a square of k x k pixels, k so the image is at
 * least 480 pixels wide; the grey level proportional to the value, white at
 * the highest bin, black at zero (no tone curve: a uniformity map). */
static int write_preview(const char *path, const struct pz_receiver_result *res,
                         struct pz_diag_list *dl)
{
	int k = (480 + res->nx - 1) / res->nx;
	if (k < 1)
		k = 1;
	if (k > 64)
		k = 64;
	int nx = res->nx * k, ny = res->ny * k;
	float *rgb = pz_malloc((size_t)nx * (size_t)ny * 3 * sizeof *rgb);
	if (!rgb)
		return PZ_ERR_NOMEM;
	double peak = 0.0;
	for (size_t b = 0; b < (size_t)res->nx * (size_t)res->ny; b++)
		peak = fmax(peak, res->value[b]);
	for (int y = 0; y < ny; y++)
		for (int x = 0; x < nx; x++) {
			int by = res->ny - 1 - y / k, bx = x / k;
			double v = res->value[(size_t)by * (size_t)res->nx + (size_t)bx];
			float g = (float)untone(peak > 0.0 ? v / peak : 0.0);
			for (int c = 0; c < 3; c++)
				rgb[((size_t)y * (size_t)nx + (size_t)x) * 3 + (size_t)c] = g;
		}
	int rc = pz_png_write_preview(path, nx, ny, rgb, 1.0, dl);
	pz_free(rgb);
	return rc;
}

static void report_text(const struct pz_receiver *r, const struct pz_receiver_result *res,
                        const struct pz_uniformity *u)
{
	const char *un = pz_rcv_quantity_unit(r->quantity);
	printf("receiver      %s: %g x %g mm, %d x %d bins, %s (%s) within %g deg of its view\n",
	       r->name, r->width, r->height, r->nx, r->ny, pz_rcv_quantity_name(r->quantity), un,
	       r->cone_deg);
	printf("estimator     %s\n", res->why);
	printf("samples       %llu %s in %.2f s%s\n", (unsigned long long)res->samples,
	       res->used == PZ_RCV_FORWARD ? "photons" : "per bin", res->time_s,
	       res->cancelled ? " (cancelled)" : res->out_of_time ? " (time budget)" : "");
	printf("mean          %.5g +- %.2g %s (bin errors: median %.2g%%)\n", u->mean, u->mean_err, un,
	       100.0 * u->rel_err_median);
	printf("min, max      %.5g +- %.2g, %.5g +- %.2g\n", u->lo, u->lo_err, u->hi, u->hi_err);
	printf("min/max       %.4f +- %.4f\n", u->minmax, u->minmax_err);
	printf("9-point       %.4f +- %.4f  (min/max of the bins at 1/6, 1/2, 5/6 of width and height)\n",
	       u->nine, u->nine_err);
	for (int j = 2; j >= 0; j--) {
		printf("             ");
		for (int i = 0; i < 3; i++)
			printf(" %11.5g +- %-8.2g", u->pt[3 * j + i], u->pt_err[3 * j + i]);
		printf("\n");
	}
	if (res->nx <= 32) {
		double peak = u->hi > 0.0 ? u->hi : 1.0;
		printf("map           relative to the highest bin, top row first\n");
		for (int by = res->ny - 1; by >= 0; by--) {
			printf("             ");
			for (int bx = 0; bx < res->nx; bx++)
				printf(" %4.2f", res->value[(size_t)by * (size_t)res->nx + (size_t)bx] / peak);
			printf("\n");
		}
	}
}

static cJSON *report_json(const struct pz_receiver *r, const struct pz_receiver_result *res,
                          const struct pz_uniformity *u, const char *exr)
{
	cJSON *o = cJSON_CreateObject();
	cJSON_AddStringToObject(o, "name", r->name);
	if (exr)
		cJSON_AddStringToObject(o, "output", exr);
	cJSON_AddStringToObject(o, "estimator", pz_rcv_estimator_name(res->used));
	cJSON_AddStringToObject(o, "estimator_reason", res->why);
	cJSON_AddStringToObject(o, "quantity", pz_rcv_quantity_name(r->quantity));
	cJSON_AddStringToObject(o, "unit", pz_rcv_quantity_unit(r->quantity));
	cli_json_num(o, "width_mm", r->width);
	cli_json_num(o, "height_mm", r->height);
	cJSON_AddNumberToObject(o, "nx", r->nx);
	cJSON_AddNumberToObject(o, "ny", r->ny);
	cli_json_num(o, "cone_deg", r->cone_deg);
	cJSON_AddNumberToObject(o, res->used == PZ_RCV_FORWARD ? "photons" : "spp",
	                        (double)res->samples);
	cli_json_num(o, "time_s", res->time_s);
	cJSON_AddBoolToObject(o, "out_of_time", res->out_of_time);
	cJSON_AddBoolToObject(o, "cancelled", res->cancelled);
	cli_json_num(o, "mean", u->mean);
	cli_json_num(o, "mean_error", u->mean_err);
	cli_json_num(o, "min", u->lo);
	cli_json_num(o, "min_error", u->lo_err);
	cli_json_num(o, "max", u->hi);
	cli_json_num(o, "max_error", u->hi_err);
	cli_json_num(o, "min_max", u->minmax);
	cli_json_num(o, "min_max_error", u->minmax_err);
	cli_json_num(o, "nine_point", u->nine);
	cli_json_num(o, "nine_point_error", u->nine_err);
	cli_json_num(o, "median_relative_error", u->rel_err_median);
	cJSON *pts = cJSON_AddArrayToObject(o, "points");
	for (int k = 0; k < 9; k++) {
		cJSON *p = cJSON_CreateObject();
		cli_json_num(p, "x", (1.0 + 2.0 * (k % 3)) / 6.0);
		cli_json_num(p, "y", (1.0 + 2.0 * (k / 3)) / 6.0);
		cli_json_num(p, "value", u->pt[k]);
		cli_json_num(p, "error", u->pt_err[k]);
		cJSON_AddItemToArray(pts, p);
	}
	/* rows from the -ey edge (bin row 0) */
	cJSON *map = cJSON_AddArrayToObject(o, "map");
	cJSON *err = cJSON_AddArrayToObject(o, "map_error");
	for (int by = 0; by < res->ny; by++) {
		cJSON *row = cJSON_CreateArray(), *erow = cJSON_CreateArray();
		for (int bx = 0; bx < res->nx; bx++) {
			size_t b = (size_t)by * (size_t)res->nx + (size_t)bx;
			cJSON_AddItemToArray(row, cJSON_CreateNumber(res->value[b]));
			cJSON_AddItemToArray(erow, cJSON_CreateNumber(res->err[b]));
		}
		cJSON_AddItemToArray(map, row);
		cJSON_AddItemToArray(err, erow);
	}
	return o;
}

int cmd_receivers(int argc, char **argv)
{
	struct cli_lens_opts o = { 0 };
	const char *out = NULL, *preview = NULL, *only[32];
	int n_only = 0, threads = -1, estimator = -1;
	long long photons = -1, spp = -1, seed = -1;
	double time_s = -1.0;
	for (int i = 1; i < argc; i++) {
		const char *a = argv[i], *v;
		int rc;
		if (strcmp(a, "-o") == 0 || strcmp(a, "--output") == 0) {
			if (!(out = cli_value(CMD, argc, argv, &i, "a file name")))
				return EXIT_USAGE;
		} else if (strcmp(a, "--preview") == 0) {
			if (!(preview = cli_value(CMD, argc, argv, &i, "a file name")))
				return EXIT_USAGE;
		} else if (strcmp(a, "--receiver") == 0) {
			if (!(v = cli_value(CMD, argc, argv, &i, "a receiver name")))
				return EXIT_USAGE;
			if (n_only == 32) {
				cli_error(CMD, "option '--receiver' given more than 32 times");
				return EXIT_USAGE;
			}
			only[n_only++] = v;
		} else if (strcmp(a, "--estimator") == 0) {
			if (!(v = cli_value(CMD, argc, argv, &i, "a value")))
				return EXIT_USAGE;
			if (strcmp(v, "auto") == 0)
				estimator = PZ_RCV_AUTO;
			else if (strcmp(v, "forward") == 0)
				estimator = PZ_RCV_FORWARD;
			else if (strcmp(v, "backward") == 0)
				estimator = PZ_RCV_BACKWARD;
			else {
				cli_error(CMD, "option '--estimator' takes 'auto', 'forward' or 'backward', not '%s'", v);
				return EXIT_USAGE;
			}
		} else if (strcmp(a, "--photons") == 0 || strcmp(a, "--spp") == 0 ||
		           strcmp(a, "--seed") == 0 || strcmp(a, "--threads") == 0) {
			double x;
			if (!(v = cli_value(CMD, argc, argv, &i, "a whole number")) ||
			    !cli_parse_double(CMD, a, v, &x))
				return EXIT_USAGE;
			bool is_seed = strcmp(a, "--seed") == 0;
			if (x != floor(x) || x < (is_seed ? 0.0 : 1.0) || x > 1e15) {
				cli_error(CMD, "option '%s' must be a whole number%s, not '%s'", a,
				          is_seed ? " >= 0" : " >= 1", v);
				return EXIT_USAGE;
			}
			if (a[2] == 'p' && a[3] == 'h')
				photons = (long long)x;
			else if (a[2] == 's' && a[3] == 'p')
				spp = (long long)x;
			else if (is_seed)
				seed = (long long)x;
			else
				threads = x > 256 ? 256 : (int)x;
		} else if (strcmp(a, "--time") == 0) {
			if (cli_seconds_option(CMD, argc, argv, &i, &time_s) != EXIT_OK)
				return EXIT_USAGE;
		} else if ((rc = cli_arg(CMD, argc, argv, &i, &o, help)) != CLI_NEXT) {
			return rc;
		}
	}
	if (!o.path) {
		cli_error(CMD, "no scene file given");
		help(stderr);
		return EXIT_USAGE;
	}
	int st = cli_check_output(out, false);
	if (st == EXIT_OK)
		st = cli_check_output(preview, false);
	if (st != EXIT_OK)
		return st;
	struct pz_scene *s;
	int ost = cli_open_scene(CMD, &o, false, &s, NULL);
	if (ost != EXIT_OK)
		return ost;
	struct pz_diag_list dl;
	if (!s->n_receivers) {
		fprintf(stderr, "%s: error: the scene has no receivers (key 'receivers')\n", o.path);
		pz_scene_free(s);
		return EXIT_INPUT;
	}
	struct pz_receiver *rv = NULL;
	int nr = 0;
	pz_diag_list_init(&dl);
	if (pz_receivers_from_scene(s, &rv, &nr, &dl)) {
		cli_print_diags(&dl);
		pz_diag_list_release(&dl);
		pz_scene_free(s);
		return EXIT_INPUT;
	}
	pz_diag_list_release(&dl);
	/* --receiver: keep those, in the scene's order */
	for (int k = 0; k < n_only; k++) {
		bool found = false;
		for (int q = 0; q < nr && !found; q++)
			found = strcmp(rv[q].name, only[k]) == 0;
		if (!found) {
			cli_error(CMD, "the scene has no receiver '%s'", only[k]);
			pz_free(rv);
			pz_scene_free(s);
			return EXIT_USAGE;
		}
	}
	if (n_only) {
		int m = 0;
		for (int q = 0; q < nr; q++) {
			bool keep = false;
			for (int k = 0; k < n_only && !keep; k++)
				keep = strcmp(rv[q].name, only[k]) == 0;
			if (keep)
				rv[m++] = rv[q];
		}
		nr = m;
	}
	if (estimator >= 0)
		for (int q = 0; q < nr; q++)
			rv[q].estimator = (enum pz_rcv_estimator)estimator;
	/* the world (a camera is not needed, but one is built when the scene has it) */
	struct pz_world w;
	pz_diag_list_init(&dl);
	if (pz_world_from_scene(&w, s, NULL, PZ_MODEL_IDEAL, &dl)) {
		cli_print_diags(&dl);
		int fs = cli_failure_status(&dl);
		pz_diag_list_release(&dl);
		pz_world_release(&w);
		pz_free(rv);
		pz_scene_free(s);
		return fs;
	}
	if (!o.quiet)
		cli_print_diags(&dl);
	pz_diag_list_release(&dl);
	struct pz_receiver_opts ro;
	pz_receiver_opts_default(&ro);
	if (photons > 0)
		ro.photons = (uint64_t)photons;
	if (spp > 0)
		ro.spp = (uint64_t)spp;
	ro.seed = seed >= 0 ? (uint64_t)seed : s->render.seed;
	ro.time_s = time_s > 0.0 ? time_s : s->render.time_s;
	long ncpu = sysconf(_SC_NPROCESSORS_ONLN);
	ro.threads = threads > 0 ? threads : s->render.threads > 0 ? s->render.threads :
	             ncpu > 0 ? (int)ncpu : 1;
	ro.cancel = &g_cancel;
	for (int q = 0; q < nr; q++) {
		char why[400];
		pz_receiver_choose(&w, &rv[q], why, sizeof why);
		fprintf(stderr, "petzval receivers: receiver '%s': %s\n", rv[q].name, why);
	}
	struct sigaction sa;
	memset(&sa, 0, sizeof sa);
	sa.sa_handler = on_sigint;
	sigaction(SIGINT, &sa, NULL);
	struct pz_receiver_result *res = pz_calloc((size_t)nr, sizeof *res);
	if (!res) {
		cli_error(CMD, "out of memory");
		pz_world_release(&w);
		pz_free(rv);
		pz_scene_free(s);
		return EXIT_SYSTEM;
	}
	pz_diag_list_init(&dl);
	int rc = pz_receiver_run(&w, rv, nr, &ro, res, &dl);
	int status = EXIT_OK;
	if (rc != PZ_OK) {
		cli_print_diags(&dl);
		status = rc == PZ_ERR_NOMEM ? EXIT_SYSTEM : EXIT_INPUT;
	}
	pz_diag_list_release(&dl);
	cJSON *root = NULL, *arr = NULL;
	if (status == EXIT_OK && o.json) {
		root = cJSON_CreateObject();
		cJSON_AddStringToObject(root, "scene", o.path);
		cJSON_AddNumberToObject(root, "seed", (double)ro.seed);
		cJSON_AddNumberToObject(root, "threads", ro.threads);
		arr = cJSON_AddArrayToObject(root, "receivers");
	}
	for (int q = 0; q < nr && status == EXIT_OK; q++) {
		struct pz_uniformity u;
		pz_receiver_uniformity(&res[q], &u);
		char exr[4096] = "", png[4096] = "";
		pz_diag_list_init(&dl);
		if (out) {
			out_name(out, rv[q].name, nr > 1, exr, sizeof exr);
			rc = write_exr(exr, &rv[q], &res[q], &u, o.path, ro.seed, &dl);
			if (rc != PZ_OK)
				status = rc == PZ_ERR_NOMEM || rc == PZ_ERR_IO ? EXIT_SYSTEM : EXIT_INPUT;
		}
		if (preview && status == EXIT_OK) {
			out_name(preview, rv[q].name, nr > 1, png, sizeof png);
			rc = write_preview(png, &res[q], &dl);
			if (rc != PZ_OK)
				status = rc == PZ_ERR_NOMEM || rc == PZ_ERR_IO ? EXIT_SYSTEM : EXIT_INPUT;
		}
		cli_print_diags(&dl);
		pz_diag_list_release(&dl);
		if (res[q].cancelled)
			fprintf(stderr, "petzval receivers: interrupted: writing what is done\n");
		if (status != EXIT_OK)
			break;
		if (arr) {
			cJSON_AddItemToArray(arr, report_json(&rv[q], &res[q], &u, out ? exr : NULL));
		} else {
			if (q)
				printf("\n");
			report_text(&rv[q], &res[q], &u);
		}
	}
	if (root) {
		if (status == EXIT_OK)
			cli_print_json(root);
		else
			cJSON_Delete(root);
	}
	for (int q = 0; q < nr; q++)
		pz_receiver_result_release(&res[q]);
	pz_free(res);
	pz_world_release(&w);
	pz_free(rv);
	pz_scene_free(s);
	return status;
}
