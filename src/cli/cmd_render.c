/*
** petzval render: a scene through one of the three lens models to a
** multi-layer OpenEXR image of the sensor's illuminance (or irradiance),
** with a tone-mapped PNG preview and the flux bookkeeping of the run.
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
#include "nonseq/lensmedia.h"
#include "nonseq/render.h"
#include "nonseq/world.h"
#include "core/spectrum.h"

static const char *const CMD = "render";

static void help(FILE *f)
{
	fprintf(f,
	        "usage: petzval render [options] SCENE.json -o OUT.exr\n"
	        "  -o FILE           the OpenEXR image (layers direct, ghost, scatter, sum)\n"
	        "  --model M         'auto' (default: the least the scene needs), 'ideal', 'lens'\n"
	        "                    or 'device'\n"
	        "  --spp N           samples per pixel (default: the scene's, else 64)\n"
	        "  --time S          stop after S seconds, keeping what is done\n"
	        "  --seed N          random seed (default: the scene's, else 1)\n"
	        "  --threads N       threads (default: the scene's, else all cores)\n"
	        "  --preview FILE    a tone-mapped PNG of the sum layer\n"
	        "  --preview-layer L the layer of the preview: 'sum' (default), 'direct',\n"
	        "                    'ghost' or 'scatter', each at its own exposure\n"
	        "  --ghost-preview FILE  also a PNG of the ghost layer's luminance alone, in\n"
	        "                    grey, stretched from its 1st to its 99.5th percentile\n"
	        "  --preview-stops S the preview's exposure S stops above the automatic one\n"
	        "  --light-chunks K  light-tracing chunks (4096 photons each) per sample per\n"
	        "                    pixel and megapixel (default 4): more for ghosts\n"
	        "  --crop I,J,NX,NY  render only NX x NY of the sensor's pixels from column I,\n"
	        "                    row J (0-based, top left)\n"
	        "  --sampling S      camera rays: 'pupil' (lens model: the exit-pupil bound,\n"
	        "                    default), 'rear' (the device's rear opening, the device's\n"
	        "                    default) or 'rear-surface' (the rear surface's mechanical\n"
	        "                    disc: plain Monte Carlo baselines)\n"
	        "  --all-effects     device: trace every effect, also those no surface has\n"
	        "                    (skipped by default; the image is the same)\n"
	        "  --json            print the report as JSON\n"
	        "  --glass-dir DIR   search DIR for .agf catalogues (repeatable)\n"
	        "  -q, --quiet       do not print warnings\n");
}

static atomic_int g_cancel;

static void on_sigint(int sig)
{
	(void)sig;
	atomic_store(&g_cancel, 1);
}

static void progress(void *ud, double frac, double elapsed, double left)
{
	(void)ud;
	int w = 40, n = (int)(frac * w + 0.5);
	if (n > w) n = w;
	if (n < 0) n = 0;
	char bar[64];
	memset(bar, '#', (size_t)n);
	memset(bar + n, '.', (size_t)(w - n));
	bar[w] = '\0';
	if (isfinite(left))
		fprintf(stderr, "\r[%s] %3.0f%%  %.0f s, %.0f s left ", bar, 100.0 * frac, elapsed, left);
	else
		fprintf(stderr, "\r[%s] %3.0f%%  %.0f s ", bar, 100.0 * frac, elapsed);
	fflush(stderr);
}

static const char *model_reason(const struct pz_scene *s, const struct pz_lens *lens,
                                enum pz_model asked, enum pz_model used)
{
	if (asked != PZ_MODEL_AUTO)
		return "asked for";
	if (s->camera.model != PZ_LENSMODEL_AUTO)
		return "the scene's camera asks for it";
	if (!lens)
		return "the scene has no prescription";
	if (used == PZ_MODEL_LENS)
		return "a prescription without device properties";
	if (pz_scene_has_lens_media(s))
		return "a medium in a lens element";
	return "the lens has mounts or coatings";
}

/* Float copies of a layer: R, G, B, Y interleaved, and the error of Y. */
static int layer_floats(const struct pz_render_result *r, int l, float **rgby, float **err)
{
	size_t np = (size_t)r->nx * (size_t)r->ny;
	*rgby = pz_malloc(np * 4 * sizeof **rgby);
	*err = pz_malloc(np * sizeof **err);
	if (!*rgby || !*err)
		return -1;
	for (size_t p = 0; p < np; p++) {
		double rgb[3];
		pz_xyz_to_srgb(&r->xyz[l][3 * p], rgb);
		for (int k = 0; k < 3; k++)
			(*rgby)[4 * p + (size_t)k] = (float)rgb[k];
		(*rgby)[4 * p + 3] = (float)r->xyz[l][3 * p + 1];
		(*err)[p] = (float)r->err[l][p];
	}
	return 0;
}

/* Write the EXR, the PNG preview of layer preview_layer (NULL: none) at the
 * automatic exposure of its layer times 2^stops, and the one of the ghost
 * layer (NULL: none), its luminance in grey stretched from the 1st to the
 * 99.5th percentile (the white point 2^stops lower). */
static int write_outputs(const char *out, const char *preview, int preview_layer,
                         const char *ghost_preview, double stops,
                         const struct pz_render_result *r, const char *const *meta, int n_meta,
                         struct pz_diag_list *dl)
{
	static const char *const ch4[] = { "R", "G", "B", "Y" };
	static const char *const ch1[] = { "Y" };
	static const char *const err_names[] = { "direct_err", "ghost_err", "scatter_err", "sum_err" };
	struct pz_exr_layer layers[2 * PZ_RENDER_LAYERS];
	float *rgby[PZ_RENDER_LAYERS] = { 0 }, *err[PZ_RENDER_LAYERS] = { 0 };
	int n = 0, rc = PZ_OK;
	for (int l = 0; l < PZ_RENDER_LAYERS; l++) {
		if (layer_floats(r, l, &rgby[l], &err[l])) {
			rc = PZ_ERR_NOMEM;
			goto done;
		}
		layers[n++] = (struct pz_exr_layer){ pz_render_layer_name(l), 4, ch4, rgby[l] };
		layers[n++] = (struct pz_exr_layer){ err_names[l], 1, ch1, err[l] };
	}
	rc = pz_exr_write(out, r->nx, r->ny, layers, n, meta, n_meta, dl);
	const char *pv[2] = { preview, ghost_preview };
	int pl[2] = { preview_layer, PZ_LAYER_GHOST };
	for (int v = 0; v < 2 && rc == PZ_OK; v++) {
		if (!pv[v])
			continue;
		size_t np = (size_t)r->nx * (size_t)r->ny;
		float *rgb = pz_malloc(np * 3 * sizeof *rgb);
		if (!rgb) {
			rc = PZ_ERR_NOMEM;
			goto done;
		}
		for (size_t p = 0; p < np; p++)
			for (int k = 0; k < 3; k++)
				rgb[3 * p + (size_t)k] = rgby[pl[v]][4 * p + (size_t)(v == 1 ? 3 : k)];
		if (v == 1) {
			/* the ghost layer's luminance (grey: its X and Z, one wavelength
			 * a photon, are far noisier than Y), a broad glow of overlapping
			 * ghosts whose edges are small contrasts, stretched from its 1st
			 * to 99.5th percentile */
			rc = pz_png_write_stretch(pv[v], r->nx, r->ny, rgb, 0.01, 0.995, exp2(stops), dl);
		} else {
			double e = pz_png_auto_exposure(r->nx, r->ny, rgb) * exp2(stops);
			rc = pz_png_write_preview(pv[v], r->nx, r->ny, rgb, e, dl);
		}
		pz_free(rgb);
	}
done:
	for (int l = 0; l < PZ_RENDER_LAYERS; l++) {
		pz_free(rgby[l]);
		pz_free(err[l]);
	}
	return rc;
}

static void report_text(const struct pz_world *w, const struct pz_render_result *r, int threads)
{
	const char *u = r->photometric ? "lx" : "W/m^2";
	const char *fu = r->photometric ? "lm" : "W";
	printf("model         %s\n", pz_model_name(w->model));
	printf("lens          %s\n", w->lens_name);
	printf("samples       %llu per pixel, %llu light chunks%s\n", (unsigned long long)r->spp_done,
	       (unsigned long long)r->chunks_done,
	       r->cancelled ? " (cancelled)" : r->out_of_time ? " (time budget)" : "");
	printf("time          %.2f s on %d thread%s, %.3g segments/s\n", r->time_s, threads,
	       threads == 1 ? "" : "s", r->time_s > 0 ? (double)r->stats.segments / r->time_s : 0.0);
	printf("\nlayer     mean %-6s  peak %-6s  mean error\n", u, u);
	for (int l = 0; l < PZ_RENDER_LAYERS; l++) {
		double m, se, peak = 0.0;
		pz_render_region_mean(r, l, 0, r->nx, 0, r->ny, &m, &se);
		for (size_t p = 0; p < (size_t)r->nx * (size_t)r->ny; p++)
			peak = fmax(peak, r->xyz[l][3 * p + 1]);
		printf("%-8s  %-12.5g  %-12.5g  %.3g\n", pz_render_layer_name(l), m, peak, se);
	}
	const struct pz_flux *f = &r->flux;
	double s = f->source > 0.0 ? f->source : 1.0;
	printf("\nflux (%llu photons)   %s        %%\n", (unsigned long long)f->photons, fu);
	printf("  source          %-12.6g  100\n", f->source);
	printf("  detected        %-12.6g  %.4f\n", f->detected, 100.0 * f->detected / s);
	printf("  absorbed        %-12.6g  %.4f\n", f->absorbed, 100.0 * f->absorbed / s);
	printf("  escaped         %-12.6g  %.4f\n", f->escaped, 100.0 * f->escaped / s);
	printf("  roulette        %-12.6g  %.4f\n", f->roulette, 100.0 * f->roulette / s);
	printf("  balance         %-12.3g  (source less the four)\n",
	       f->source - f->detected - f->absorbed - f->escaped - f->roulette);
}

static void report_json(const struct pz_world *w, const struct pz_render_result *r, int threads,
                        const char *out)
{
	cJSON *root = cJSON_CreateObject();
	cJSON_AddStringToObject(root, "model", pz_model_name(w->model));
	cJSON_AddStringToObject(root, "lens", w->lens_name);
	cJSON_AddStringToObject(root, "output", out);
	cJSON_AddStringToObject(root, "units", r->photometric ? "lx" : "W/m^2");
	cJSON_AddNumberToObject(root, "nx", r->nx);
	cJSON_AddNumberToObject(root, "ny", r->ny);
	cJSON_AddNumberToObject(root, "spp", (double)r->spp_done);
	cJSON_AddNumberToObject(root, "light_chunks", (double)r->chunks_done);
	cJSON_AddBoolToObject(root, "cancelled", r->cancelled);
	cJSON_AddBoolToObject(root, "out_of_time", r->out_of_time);
	cli_json_num(root, "time_s", r->time_s);
	cJSON_AddNumberToObject(root, "threads", threads);
	cJSON_AddNumberToObject(root, "segments", (double)r->stats.segments);
	cJSON *ls = cJSON_AddObjectToObject(root, "layers");
	for (int l = 0; l < PZ_RENDER_LAYERS; l++) {
		double m, se;
		pz_render_region_mean(r, l, 0, r->nx, 0, r->ny, &m, &se);
		cJSON *o = cJSON_AddObjectToObject(ls, pz_render_layer_name(l));
		cli_json_num(o, "mean", m);
		cli_json_num(o, "mean_error", se);
	}
	cJSON *f = cJSON_AddObjectToObject(root, "flux");
	cJSON_AddStringToObject(f, "unit", r->photometric ? "lm" : "W");
	cJSON_AddNumberToObject(f, "photons", (double)r->flux.photons);
	cli_json_num(f, "source", r->flux.source);
	cli_json_num(f, "detected", r->flux.detected);
	cli_json_num(f, "absorbed", r->flux.absorbed);
	cli_json_num(f, "escaped", r->flux.escaped);
	cli_json_num(f, "roulette", r->flux.roulette);
	cli_print_json(root);
}

int cmd_render(int argc, char **argv)
{
	struct cli_lens_opts o = { 0 };
	const char *out = NULL, *preview = NULL, *ghost_preview = NULL;
	int model = PZ_MODEL_AUTO, threads = -1, sampling = PZ_SAMPLE_PUPIL;
	int preview_layer = PZ_RENDER_LAYERS - 1;
	long long spp = -1, seed = -1;
	double time_s = -1.0, preview_stops = 0.0, light_chunks = -1.0;
	int crop[4] = { -1, -1, -1, -1 };
	bool all_effects = false;
	for (int i = 1; i < argc; i++) {
		const char *a = argv[i], *v;
		int rc;
		if (strcmp(a, "-o") == 0 || strcmp(a, "--output") == 0) {
			if (!(out = cli_value(CMD, argc, argv, &i, "a file name")))
				return EXIT_USAGE;
		} else if (strcmp(a, "--preview") == 0) {
			if (!(preview = cli_value(CMD, argc, argv, &i, "a file name")))
				return EXIT_USAGE;
		} else if (strcmp(a, "--ghost-preview") == 0) {
			if (!(ghost_preview = cli_value(CMD, argc, argv, &i, "a file name")))
				return EXIT_USAGE;
		} else if (strcmp(a, "--preview-layer") == 0) {
			if (!(v = cli_value(CMD, argc, argv, &i, "a layer name")))
				return EXIT_USAGE;
			preview_layer = -1;
			for (int l = 0; l < PZ_RENDER_LAYERS; l++)
				if (strcmp(v, pz_render_layer_name(l)) == 0)
					preview_layer = l;
			if (preview_layer < 0) {
				cli_error(CMD, "option '--preview-layer' takes 'sum', 'direct', 'ghost' or 'scatter', not '%s'", v);
				return EXIT_USAGE;
			}
		} else if (strcmp(a, "--preview-stops") == 0) {
			if (!(v = cli_value(CMD, argc, argv, &i, "a number")) ||
			    !cli_parse_double(CMD, a, v, &preview_stops))
				return EXIT_USAGE;
			if (!(fabs(preview_stops) <= 30.0)) {
				cli_error(CMD, "option '--preview-stops' must be within -30 to 30, not '%s'", v);
				return EXIT_USAGE;
			}
		} else if (strcmp(a, "--light-chunks") == 0) {
			if (!(v = cli_value(CMD, argc, argv, &i, "a number")) ||
			    !cli_parse_double(CMD, a, v, &light_chunks))
				return EXIT_USAGE;
			if (!(light_chunks > 0.0 && light_chunks <= 1e6)) {
				cli_error(CMD, "option '--light-chunks' must be a number above 0, at most 1e6, not '%s'", v);
				return EXIT_USAGE;
			}
		} else if (strcmp(a, "--all-effects") == 0) {
			all_effects = true;
		} else if (strcmp(a, "--crop") == 0) {
			char tail;
			if (!(v = cli_value(CMD, argc, argv, &i, "I,J,NX,NY")))
				return EXIT_USAGE;
			if (sscanf(v, "%d,%d,%d,%d%c", &crop[0], &crop[1], &crop[2], &crop[3], &tail) != 4 ||
			    crop[0] < 0 || crop[1] < 0 || crop[2] < 1 || crop[3] < 1) {
				cli_error(CMD, "option '--crop' takes I,J,NX,NY (whole numbers, I, J >= 0, NX, NY >= 1), not '%s'", v);
				return EXIT_USAGE;
			}
		} else if (strcmp(a, "--model") == 0) {
			if (!(v = cli_value(CMD, argc, argv, &i, "a value")))
				return EXIT_USAGE;
			if ((model = pz_model_parse(v)) < 0) {
				cli_error(CMD, "option '--model' takes 'auto', 'ideal', 'lens' or 'device', not '%s'", v);
				return EXIT_USAGE;
			}
		} else if (strcmp(a, "--sampling") == 0) {
			if (!(v = cli_value(CMD, argc, argv, &i, "a value")))
				return EXIT_USAGE;
			if (strcmp(v, "pupil") == 0)
				sampling = PZ_SAMPLE_PUPIL;
			else if (strcmp(v, "rear") == 0)
				sampling = PZ_SAMPLE_REAR;
			else if (strcmp(v, "rear-surface") == 0)
				sampling = PZ_SAMPLE_REAR_SURFACE;
			else {
				cli_error(CMD, "option '--sampling' takes 'pupil', 'rear' or 'rear-surface', "
				          "not '%s'", v);
				return EXIT_USAGE;
			}
		} else if (strcmp(a, "--spp") == 0 || strcmp(a, "--seed") == 0 ||
		           strcmp(a, "--threads") == 0) {
			int n;
			if (!(v = cli_value(CMD, argc, argv, &i, "a whole number")) ||
			    !cli_parse_int(CMD, a, v, &n))
				return EXIT_USAGE;
			if (n < (strcmp(a, "--seed") == 0 ? 0 : 1)) {
				cli_error(CMD, "option '%s' must be positive, not '%s'", a, v);
				return EXIT_USAGE;
			}
			if (a[2] == 's' && a[3] == 'p')
				spp = n;
			else if (a[2] == 's')
				seed = n;
			else
				threads = n;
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
	if (!out) {
		cli_error(CMD, "no output given (-o OUT.exr)");
		return EXIT_USAGE;
	}
	/* The scene, its meshes, its lens and its glasses */
	struct pz_scene *s;
	struct pz_lens *lens;
	int ost = cli_open_scene(CMD, &o, true, &s, &lens);
	if (ost != EXIT_OK)
		return ost;
	struct pz_diag_list dl;
	struct pz_world w;
	pz_diag_list_init(&dl);
	if (pz_world_from_scene(&w, s, lens, (enum pz_model)model, &dl)) {
		cli_print_diags(&dl);
		int st = cli_failure_status(&dl);
		pz_diag_list_release(&dl);
		pz_world_release(&w);
		if (lens)
			pz_lens_free(lens);
		pz_scene_free(s);
		return st;
	}
	if (!o.quiet)
		cli_print_diags(&dl);
	pz_diag_list_release(&dl);
	if (crop[2] > 0 && !pz_sensor_crop(&w.sensor, crop[0], crop[1], crop[2], crop[3])) {
		cli_error(CMD, "option '--crop' %d,%d,%d,%d is not inside the sensor's %d x %d pixels",
		          crop[0], crop[1], crop[2], crop[3], w.sensor.nx, w.sensor.ny);
		pz_world_release(&w);
		if (lens)
			pz_lens_free(lens);
		pz_scene_free(s);
		return EXIT_USAGE;
	}
	fprintf(stderr, "petzval render: model '%s' (%s)\n", pz_model_name(w.model),
	        model_reason(s, lens, (enum pz_model)model, w.model));
	/* the effects a device run traces and those it skips (world.h) */
	char effects_s[600];
	if (w.model == PZ_MODEL_DEVICE) {
		pz_world_effects_report(&w.fx, effects_s, sizeof effects_s);
		if (all_effects) {
			size_t used = strlen(effects_s);
			snprintf(effects_s + used, sizeof effects_s - used,
			         "; every effect traced all the same (--all-effects)");
		}
		fprintf(stderr, "petzval render: device: %s\n", effects_s);
	} else {
		snprintf(effects_s, sizeof effects_s, "none: model '%s' has no device",
		         pz_model_name(w.model));
	}
	/* each medium's estimator, for stderr and the EXR metadata */
	char media_s[1024] = "";
	for (int k = 0; k < w.n_media; k++) {
		char line[400];
		pz_world_medium_report(&w, k, line, sizeof line);
		fprintf(stderr, "petzval render: %s\n", line);
		size_t used = strlen(media_s);
		snprintf(media_s + used, sizeof media_s - used, "%s%s", k ? "; " : "", line);
	}
	/* Settings: the command line over the scene's */
	struct pz_render_opts ro;
	pz_render_opts_default(&ro);
	ro.spp = spp > 0 ? (uint64_t)spp : s->render.spp > 0 ? s->render.spp : 64;
	ro.seed = seed >= 0 ? (uint64_t)seed : s->render.seed;
	ro.time_s = time_s > 0.0 ? time_s : s->render.time_s;
	long ncpu = sysconf(_SC_NPROCESSORS_ONLN);
	ro.threads = threads > 0 ? threads : s->render.threads > 0 ? s->render.threads :
	             ncpu > 0 ? (int)ncpu : 1;
	ro.sampling = (enum pz_lens_sampling)sampling;
	ro.all_effects = all_effects;
	if (light_chunks > 0.0)
		ro.lt_chunks_per_spp = light_chunks;
	ro.cancel = &g_cancel;
	if (isatty(2) && !o.json)
		ro.progress = progress;
	struct sigaction sa;
	memset(&sa, 0, sizeof sa);
	sa.sa_handler = on_sigint;
	sigaction(SIGINT, &sa, NULL);
	struct pz_render_result r;
	pz_diag_list_init(&dl);
	int rc = pz_render(&w, &ro, &r, &dl);
	if (ro.progress)
		fputc('\n', stderr);
	if (rc != PZ_OK) {
		cli_print_diags(&dl);
		pz_diag_list_release(&dl);
		pz_render_result_release(&r);
		pz_world_release(&w);
		if (lens)
			pz_lens_free(lens);
		pz_scene_free(s);
		return EXIT_SYSTEM;
	}
	if (r.cancelled)
		fprintf(stderr, "petzval render: interrupted: writing the %llu samples per pixel done\n",
		        (unsigned long long)r.spp_done);
	/* Metadata and outputs */
	char spp_s[32], seed_s[32], model_s[64];
	snprintf(spp_s, sizeof spp_s, "%llu", (unsigned long long)r.spp_done);
	snprintf(seed_s, sizeof seed_s, "%llu", (unsigned long long)ro.seed);
	snprintf(model_s, sizeof model_s, "%s", pz_model_name(w.model));
	const char *meta[] = {
		"lens", w.lens_name,
		"model", model_s,
		"samples", spp_s,
		"seed", seed_s,
		"units", r.photometric ? "lx (Y), linear sRGB (R, G, B) scaled alike" :
		                         "W/m^2 (Y), linear sRGB (R, G, B) scaled alike",
		"scene", o.path,
		"petzvalVersion", PZ_VERSION_STRING,
		"media", w.n_media ? media_s : "none",
		"effects", effects_s,
	};
	rc = write_outputs(out, preview, preview_layer, ghost_preview, preview_stops, &r, meta,
	                   (int)(sizeof meta / sizeof *meta / 2), &dl);
	cli_print_diags(&dl);
	pz_diag_list_release(&dl);
	int status = EXIT_OK;
	if (rc != PZ_OK) {
		status = rc == PZ_ERR_NOMEM || rc == PZ_ERR_IO ? EXIT_SYSTEM : EXIT_INPUT;
	} else if (o.json) {
		report_json(&w, &r, ro.threads, out);
	} else {
		report_text(&w, &r, ro.threads);
	}
	pz_render_result_release(&r);
	pz_world_release(&w);
	if (lens)
		pz_lens_free(lens);
	pz_scene_free(s);
	return status;
}
