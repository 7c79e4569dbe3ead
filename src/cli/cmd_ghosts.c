/*
** petzval ghosts: every two-reflection ghost of a lens (analysis/ghosts.h),
** ranked by irradiance relative to the main image: a table, JSON or a plot.
*/
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "ghosts.h"
#include "io/plot.h"

static const char *aiming = "";

static const char *const CMD = "ghosts";

static void help(FILE *f)
{
	fprintf(f,
	        "usage: petzval ghosts [options] FILE.zmx\n"
	        "  --coating none|fixed:R|mgf2   surface reflectances: uncoated Fresnel (default),\n"
	        "                     R at every refracting interface, or quarter-wave MgF2 on\n"
	        "                     the air-glass interfaces\n"
	        "  --reflectance S:R  reflectance R of surface S instead of the coating model\n"
	        "                     (a refracting interface or a mirror; repeat for more)\n"
	        "  --field N          only lens field N (1-based; repeat for more; default all)\n"
	        "  --rings N          hexapolar rings of the real-ray bundle (default 8)\n"
	        "  --aperture F       fraction of the pupil radius (default 1)\n"
	        "  --near D           warn of a ghost focus within D lens units of a surface\n"
	        "                     (default 1)\n"
	        "  --no-clip          do not stop ghost rays at the clear semi-diameters\n"
	        "  --top N            print only the N brightest ghosts (default all)\n"
	        "  --plot FILE        ghost spots on the sensor and focus against brightness\n"
	        "                     (.png, .svg or .pdf)\n"
	        "  --threads N        trace on N threads (same numbers)\n"
	        "  --json             print JSON instead of tables\n"
	        "  --config N, --glass-dir DIR, --aim MODE, -q, -v   as for 'petzval lens'\n");
}

static const char *kind_char(enum pz_reflector k)
{
	return k == PZ_REFLECTOR_MIRROR ? "M" : "L";
}

static void coating_text(const struct pz_ghost_result *r, char *buf, size_t n)
{
	switch (r->coating) {
	case PZ_COATING_NONE:
		snprintf(buf, n, "none (uncoated Fresnel at normal incidence)");
		break;
	case PZ_COATING_FIXED:
		snprintf(buf, n, "fixed R = %g at every refracting interface", r->fixed_r);
		break;
	case PZ_COATING_MGF2:
		snprintf(buf, n, "quarter-wave MgF2 (n %.2f) on air-glass interfaces, cemented uncoated",
		         PZ_MGF2_INDEX);
		break;
	}
}

static void num_text(char *buf, size_t n, double v)
{
	if (isfinite(v))
		snprintf(buf, n, "%.4f", cli_clean(v));
	else
		snprintf(buf, n, "%s", v > 0 ? "inf" : v < 0 ? "-inf" : "-");
}

static void warn_text(const struct pz_lens *L, const struct pz_ghost_warn *w, char *buf, size_t n)
{
	const char *u = cli_unit_name(L->unit);
	if (w->kind == PZ_GHOST_IN_GLASS) {
		const struct pz_medium *m = pz_lens_medium_after(L, w->surf_a);
		snprintf(buf, n, "focus inside the element of surfaces %d-%d (%s, n %.4f), %.4g %s from "
		         "surface %d", w->surf_a, w->surf_b, m && m->name[0] ? m->name : "glass", w->index,
		         w->dist, u, w->near_surf);
	} else {
		snprintf(buf, n, "focus in air %.4g %s from surface %d (between surfaces %d and %d)",
		         w->dist, u, w->near_surf, w->surf_a, w->surf_b);
	}
}

static void print_table(const struct pz_lens *L, const struct pz_ghost_result *r, int top)
{
	const char *u = cli_unit_name(L->unit);
	char ct[160];
	coating_text(r, ct, sizeof ct);
	printf("lens: %s\n", L->name && *L->name ? L->name : "(no name)");
	printf("ray aiming: %s\n", aiming);
	printf("wavelength: %.6g um (primary); coating: %s\n", r->wave_um, ct);
	printf("rays: %zu per field and ghost (hexapolar, %d rings, %g x the pupil radius)\n",
	       r->n_rays, r->rings, r->aperture);
	int nm = 0;
	printf("reflectors: %d (", r->n_reflectors);
	for (int s = 1, first = 1; s < r->n_surf; s++) {
		if (!r->reflector[s])
			continue;
		nm += r->reflector[s] == PZ_REFLECTOR_MIRROR;
		printf("%s%d%s", first ? "" : " ", s, r->reflector[s] == PZ_REFLECTOR_MIRROR ? "M" : "");
		first = 0;
	}
	printf("); mirrors %d; ghosts %d = N(N-1)/2\n", nm, r->n_ghosts);
	printf("main image: working F/# %.4g, Airy radius %.4g um\n", r->wfno,
	       r->airy * 1000.0 * pz_unit_mm(L->unit));
	for (int f = 0; f < r->n_fields; f++) {
		const struct pz_ghost_main *M = &r->main[f];
		char ft[64];
		cli_field_text(L, r->field[f], ft, sizeof ft);
		printf("  field %d (%s): centroid (%.6f, %.6f) %s, RMS %.4g um, %zu of %zu rays\n",
		       r->field[f] + 1, ft, cli_clean(M->cx), cli_clean(M->cy), u,
		       M->rms * 1000.0 * pz_unit_mm(L->unit), M->ok, M->traced);
	}
	printf("\npower: R_i R_j prod T_k^2 (i < k < j); irradiance: power (r_main / r_ghost)^2,\n"
	       "r = max(sqrt(2) RMS, Airy radius); foci along the light from the image surface;\n"
	       "lengths in %s, ghosts sorted by their largest relative irradiance\n\n", u);
	printf("%-7s %2s %9s %9s %10s %11s %10s %5s %11s %11s %10s %10s %11s %6s %10s\n", "ghost",
	       "LM", "R_i", "R_j", "power", "par focus", "par blur", "field", "centroid x",
	       "centroid y", "RMS", "GEO", "best focus", "rays", "irradiance");
	int n = top > 0 && top < r->n_ghosts ? top : r->n_ghosts;
	for (int g = 0; g < n; g++) {
		const struct pz_ghost *G = &r->ghost[g];
		char id[24], kd[4], pf[24], pb[24];
		snprintf(id, sizeof id, "%d-%d", G->i, G->j);
		snprintf(kd, sizeof kd, "%s%s", kind_char(G->kind_i), kind_char(G->kind_j));
		num_text(pf, sizeof pf, G->parax_focus);
		num_text(pb, sizeof pb, G->parax_radius);
		for (int f = 0; f < r->n_fields; f++) {
			const struct pz_ghost_field *F = &G->field[f];
			if (f == 0)
				printf("%-7s %2s %9.3e %9.3e %10.3e %11s %10s", id, kd, G->r_i, G->r_j, G->power,
				       pf, pb);
			else
				printf("%-7s %2s %9s %9s %10s %11s %10s", "", "", "", "", "", "", "");
			if (!F->ok) {
				printf(" %5d %11s %11s %10s %10s %11s %6zu %10.3e\n", r->field[f] + 1, "-", "-",
				       "-", "-", "-", F->ok, 0.0);
				continue;
			}
			char bf[24];
			num_text(bf, sizeof bf, F->best_focus);
			printf(" %5d %11.4f %11.4f %10.4f %10.4f %11s %6zu %10.3e\n", r->field[f] + 1,
			       cli_clean(F->cx), cli_clean(F->cy), F->rms, F->geo, bf, F->ok, F->irradiance);
		}
	}
	if (n < r->n_ghosts)
		printf("(%d fainter ghosts not shown)\n", r->n_ghosts - n);
	int nw = 0;
	for (int g = 0; g < r->n_ghosts; g++)
		nw += r->ghost[g].n_warn;
	if (nw) {
		printf("\nghost foci in the lens (paraxial; laser or sun damage):\n");
		for (int g = 0; g < r->n_ghosts; g++)
			for (int k = 0; k < r->ghost[g].n_warn; k++) {
				char w[200];
				warn_text(L, &r->ghost[g].warn[k], w, sizeof w);
				printf("  ghost %d-%d: %s\n", r->ghost[g].i, r->ghost[g].j, w);
			}
	}
}

static cJSON *to_json(const struct pz_lens *L, const struct pz_ghost_result *r)
{
	char ct[160];
	coating_text(r, ct, sizeof ct);
	cJSON *j = cJSON_CreateObject();
	cJSON_AddStringToObject(j, "lens", L->name ? L->name : "");
	cJSON_AddStringToObject(j, "ray_aiming", aiming);
	cJSON_AddStringToObject(j, "units", cli_unit_name(L->unit));
	cJSON_AddNumberToObject(j, "wavelength_um", r->wave_um);
	cJSON *c = cJSON_AddObjectToObject(j, "coating");
	cJSON_AddStringToObject(c, "model", r->coating == PZ_COATING_NONE ? "none" :
	                        r->coating == PZ_COATING_FIXED ? "fixed" : "mgf2");
	if (r->coating == PZ_COATING_FIXED)
		cJSON_AddNumberToObject(c, "r", r->fixed_r);
	cJSON_AddStringToObject(c, "description", ct);
	cJSON_AddNumberToObject(j, "rays_per_field", (double)r->n_rays);
	cJSON_AddNumberToObject(j, "rings", r->rings);
	cJSON_AddNumberToObject(j, "aperture", r->aperture);
	cJSON_AddNumberToObject(j, "near", r->near);
	cJSON_AddNumberToObject(j, "working_fno", r->wfno);
	cJSON_AddNumberToObject(j, "airy_radius", r->airy);
	cJSON *sa = cJSON_AddArrayToObject(j, "reflectors");
	for (int s = 1; s < r->n_surf; s++) {
		if (!r->reflector[s])
			continue;
		cJSON *o = cJSON_CreateObject();
		cJSON_AddNumberToObject(o, "surface", s);
		cJSON_AddStringToObject(o, "kind", r->reflector[s] == PZ_REFLECTOR_MIRROR ? "mirror" : "partial");
		cJSON_AddNumberToObject(o, "r", r->r[s]);
		cJSON_AddNumberToObject(o, "t", r->t[s]);
		cJSON_AddItemToArray(sa, o);
	}
	cJSON *ma = cJSON_AddArrayToObject(j, "main_image");
	for (int f = 0; f < r->n_fields; f++) {
		const struct pz_ghost_main *M = &r->main[f];
		cJSON *o = cJSON_CreateObject();
		cJSON_AddNumberToObject(o, "field", r->field[f] + 1);
		cJSON_AddNumberToObject(o, "field_x", L->fields[r->field[f]].x);
		cJSON_AddNumberToObject(o, "field_y", L->fields[r->field[f]].y);
		cJSON_AddNumberToObject(o, "centroid_x", M->cx);
		cJSON_AddNumberToObject(o, "centroid_y", M->cy);
		cJSON_AddNumberToObject(o, "rms", M->rms);
		cJSON_AddNumberToObject(o, "geo", M->geo);
		cJSON_AddNumberToObject(o, "r_eff", M->r_eff);
		cJSON_AddNumberToObject(o, "rays", (double)M->ok);
		cJSON_AddNumberToObject(o, "traced", (double)M->traced);
		cJSON_AddItemToArray(ma, o);
	}
	cJSON_AddNumberToObject(j, "n_reflectors", r->n_reflectors);
	cJSON *ga = cJSON_AddArrayToObject(j, "ghosts");
	for (int g = 0; g < r->n_ghosts; g++) {
		const struct pz_ghost *G = &r->ghost[g];
		cJSON *o = cJSON_CreateObject();
		char id[24];
		snprintf(id, sizeof id, "%d-%d", G->i, G->j);
		cJSON_AddStringToObject(o, "id", id);
		cJSON_AddNumberToObject(o, "rank", g + 1);
		cJSON_AddNumberToObject(o, "i", G->i);
		cJSON_AddNumberToObject(o, "j", G->j);
		cJSON_AddStringToObject(o, "kind_i", G->kind_i == PZ_REFLECTOR_MIRROR ? "mirror" : "partial");
		cJSON_AddStringToObject(o, "kind_j", G->kind_j == PZ_REFLECTOR_MIRROR ? "mirror" : "partial");
		cJSON_AddNumberToObject(o, "r_i", G->r_i);
		cJSON_AddNumberToObject(o, "r_j", G->r_j);
		cJSON_AddNumberToObject(o, "power", G->power);
		cli_json_num(o, "paraxial_focus", G->parax_focus);
		cli_json_num(o, "paraxial_blur_radius", G->parax_radius);
		cJSON_AddNumberToObject(o, "irradiance", G->irradiance);
		cJSON *fa = cJSON_AddArrayToObject(o, "fields");
		for (int f = 0; f < r->n_fields; f++) {
			const struct pz_ghost_field *F = &G->field[f];
			cJSON *q = cJSON_CreateObject();
			cJSON_AddNumberToObject(q, "field", r->field[f] + 1);
			cJSON_AddNumberToObject(q, "field_x", L->fields[r->field[f]].x);
			cJSON_AddNumberToObject(q, "field_y", L->fields[r->field[f]].y);
			cJSON_AddNumberToObject(q, "rays", (double)F->ok);
			cJSON_AddNumberToObject(q, "traced", (double)F->traced);
			cJSON_AddBoolToObject(q, "valid", F->valid);
			if (F->ok) {
				cJSON_AddNumberToObject(q, "centroid_x", F->cx);
				cJSON_AddNumberToObject(q, "centroid_y", F->cy);
				cJSON_AddNumberToObject(q, "rms", F->rms);
				cJSON_AddNumberToObject(q, "geo", F->geo);
				cli_json_num(q, "best_focus", F->best_focus);
			}
			cJSON_AddNumberToObject(q, "power", F->power);
			cJSON_AddNumberToObject(q, "irradiance", F->irradiance);
			cJSON_AddItemToArray(fa, q);
		}
		cJSON *wa = cJSON_AddArrayToObject(o, "warnings");
		for (int k = 0; k < G->n_warn; k++) {
			const struct pz_ghost_warn *w = &G->warn[k];
			cJSON *q = cJSON_CreateObject();
			char t[200];
			warn_text(L, w, t, sizeof t);
			cJSON_AddStringToObject(q, "kind", w->kind == PZ_GHOST_IN_GLASS ? "in_glass" : "near_surface");
			cJSON_AddNumberToObject(q, "surface_a", w->surf_a);
			cJSON_AddNumberToObject(q, "surface_b", w->surf_b);
			cJSON_AddNumberToObject(q, "near_surface", w->near_surf);
			cJSON_AddNumberToObject(q, "distance", w->dist);
			cJSON_AddNumberToObject(q, "z", w->z);
			cJSON_AddStringToObject(q, "text", t);
			cJSON_AddItemToArray(wa, q);
		}
		cJSON_AddItemToArray(ga, o);
	}
	return j;
}

static int plot_ghosts(const struct pz_lens *L, const struct pz_ghost_result *r, const char *path);

static int parse_coating(const char *v, struct pz_ghost_opts *o)
{
	if (!strcmp(v, "none")) {
		o->coating = PZ_COATING_NONE;
		return 0;
	}
	if (!strcmp(v, "mgf2")) {
		o->coating = PZ_COATING_MGF2;
		return 0;
	}
	if (!strncmp(v, "fixed:", 6)) {
		char *end;
		double x = strtod(v + 6, &end);
		if (end != v + 6 && !*end && x >= 0.0 && x <= 1.0) {
			o->coating = PZ_COATING_FIXED;
			o->fixed_r = x;
			return 0;
		}
	}
	return -1;
}

int cmd_ghosts(int argc, char **argv)
{
	struct cli_lens_opts lo = { 0 };
	struct pz_ghost_opts go;
	pz_ghost_opts_default(&go);
	const char *plot = NULL;
	int fields[64], nf = 0, top = 0;
	int rs[256], nrs = 0;
	double rv[256];
	for (int i = 1; i < argc; i++) {
		const char *a = argv[i], *v;
		int rc;
		if (!strcmp(a, "--coating")) {
			if (!(v = cli_value(CMD, argc, argv, &i, "a value")))
				return EXIT_USAGE;
			if (parse_coating(v, &go)) {
				cli_error(CMD, "option '--coating' needs 'none', 'fixed:R' (R from 0 to 1) or "
				          "'mgf2', not '%s'", v);
				return EXIT_USAGE;
			}
		} else if (!strcmp(a, "--reflectance")) {
			if (!(v = cli_value(CMD, argc, argv, &i, "a value")))
				return EXIT_USAGE;
			char *end;
			long sn = strtol(v, &end, 10);
			double x = -1.0;
			if (end != v && *end == ':') {
				char *e2;
				x = strtod(end + 1, &e2);
				if (e2 == end + 1 || *e2)
					x = -1.0;
			}
			if (sn < 1 || sn > 100000 || !(x >= 0.0 && x <= 1.0) || nrs >= 256) {
				cli_error(CMD, "option '--reflectance' needs SURFACE:R with R from 0 to 1, not '%s'",
				          v);
				return EXIT_USAGE;
			}
			rs[nrs] = (int)sn;
			rv[nrs++] = x;
		} else if (!strcmp(a, "--field")) {
			int fv;
			if (!(v = cli_value(CMD, argc, argv, &i, "a value")) || !cli_parse_int(CMD, a, v, &fv))
				return EXIT_USAGE;
			if (fv < 1 || nf >= 64) {
				cli_error(CMD, "option '--field' needs a field number from 1, at most 64 times");
				return EXIT_USAGE;
			}
			fields[nf++] = fv - 1;
		} else if (!strcmp(a, "--rings")) {
			if (!(v = cli_value(CMD, argc, argv, &i, "a value")) ||
			    !cli_parse_int(CMD, a, v, &go.rings))
				return EXIT_USAGE;
			if (go.rings < 1 || go.rings > 200) {
				cli_error(CMD, "option '--rings' needs a number from 1 to 200");
				return EXIT_USAGE;
			}
		} else if (!strcmp(a, "--aperture")) {
			if (!(v = cli_value(CMD, argc, argv, &i, "a value")) ||
			    !cli_parse_double(CMD, a, v, &go.aperture))
				return EXIT_USAGE;
			if (!(go.aperture > 0.0 && go.aperture <= 1.0)) {
				cli_error(CMD, "option '--aperture' needs a fraction above 0 and at most 1, not '%s'", v);
				return EXIT_USAGE;
			}
		} else if (!strcmp(a, "--near")) {
			if (!(v = cli_value(CMD, argc, argv, &i, "a value")) ||
			    !cli_parse_double(CMD, a, v, &go.near))
				return EXIT_USAGE;
			if (!(go.near >= 0.0)) {
				cli_error(CMD, "option '--near' needs a distance >= 0, not '%s'", v);
				return EXIT_USAGE;
			}
		} else if (!strcmp(a, "--no-clip")) {
			go.clip_semi_diam = false;
		} else if (!strcmp(a, "--top")) {
			if (!(v = cli_value(CMD, argc, argv, &i, "a value")) || !cli_parse_int(CMD, a, v, &top))
				return EXIT_USAGE;
			if (top < 1) {
				cli_error(CMD, "option '--top' needs a number >= 1");
				return EXIT_USAGE;
			}
		} else if (!strcmp(a, "--plot")) {
			if (!(plot = cli_value(CMD, argc, argv, &i, "a file name")))
				return EXIT_USAGE;
		} else if (!strcmp(a, "--threads")) {
			if (!(v = cli_value(CMD, argc, argv, &i, "a value")) ||
			    !cli_parse_int(CMD, a, v, &go.n_threads))
				return EXIT_USAGE;
			if (go.n_threads < 1 || go.n_threads > 256) {
				cli_error(CMD, "option '--threads' needs a number from 1 to 256");
				return EXIT_USAGE;
			}
		} else if ((rc = cli_arg(CMD, argc, argv, &i, &lo, help)) != CLI_NEXT) {
			return rc;
		}
	}
	int status;
	struct pz_lens *lens = cli_open_lens(CMD, &lo, help, &status);
	if (!lens)
		return status;
	for (int k = 0; k < nf; k++)
		if (fields[k] >= lens->n_fields) {
			cli_error(CMD, "option '--field': the lens has %d fields, not %d", lens->n_fields,
			          fields[k] + 1);
			pz_lens_free(lens);
			return EXIT_USAGE;
		}
	if (nf) {
		go.fields = fields;
		go.n_fields = nf;
	}
	double *surf_r = NULL;
	if (nrs) {
		surf_r = malloc((size_t)lens->n_surf * sizeof *surf_r);
		if (!surf_r) {
			cli_error(CMD, "out of memory");
			pz_lens_free(lens);
			return EXIT_SYSTEM;
		}
		for (int s = 0; s < lens->n_surf; s++)
			surf_r[s] = -1.0;
		for (int k = 0; k < nrs; k++) {
			if (rs[k] >= lens->n_surf - 1) {
				cli_error(CMD, "option '--reflectance': the lens has surfaces 1 to %d, not %d",
				          lens->n_surf - 2, rs[k]);
				free(surf_r);
				pz_lens_free(lens);
				return EXIT_USAGE;
			}
			surf_r[rs[k]] = rv[k];
		}
		go.surface_r = surf_r;
		go.n_surface_r = lens->n_surf;
	}
	go.aim = cli_aim_mode(&lo);
	aiming = cli_aim_name(&lo, lens);
	struct pz_ghost_result r;
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	int rc = pz_ghosts_compute(lens, &go, &r, &dl);
	free(surf_r);
	cli_finish_diags(&lo, &dl);
	if (rc) {
		pz_lens_free(lens);
		return cli_input_status(rc);
	}
	if (lo.json)
		cli_print_json(to_json(lens, &r));
	else
		print_table(lens, &r, top);
	if (plot) {
		int prc = plot_ghosts(lens, &r, plot);
		if (prc)
			status = cli_exit_status(prc);
	}
	pz_ghost_result_release(&r);
	pz_lens_free(lens);
	return status;
}

/*
** Two panels. Left: every ghost by rank, a stem to its log10 peak irradiance
** relative to the main image, red when its focus lies inside glass or near a
** surface, the brightest labelled with their surface pair. Right: the sensor,
** the image circle dashed, the main image's centroids as dots and the
** brightest ghosts' footprints (centroid, largest radius) at every field.
*/
#define PLOT_TOP 4

static int plot_ghosts(const struct pz_lens *L, const struct pz_ghost_result *r, const char *path)
{
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	struct pz_plot *p;
	int rc = pz_plot_open(&p, path, 2, 1, 1600, 760, &dl);
	if (rc) {
		cli_print_diags(&dl);
		pz_diag_list_release(&dl);
		return rc;
	}
	const char *u = cli_unit_name(L->unit);
	char t[160];
	/* Left: the ranking */
	double lo = INFINITY, hi = -INFINITY;
	for (int g = 0; g < r->n_ghosts; g++)
		if (r->ghost[g].irradiance > 0.0) {
			lo = fmin(lo, log10(r->ghost[g].irradiance));
			hi = fmax(hi, log10(r->ghost[g].irradiance));
		}
	if (!isfinite(lo)) {
		lo = -12.0;
		hi = 0.0;
	}
	lo = floor(lo) - 0.5;
	hi = ceil(hi) + 0.3;
	double nx = r->n_ghosts > 0 ? r->n_ghosts : 1;
	/* Room above the stems: the legend (top left, down to 0.18 of the
	 * height) clears the brightest stem, and the list of the 8 brightest
	 * (from 0.55 of the width, down to 0.60 of the height) clears the
	 * stems under it; the ranking falls, so the first stem under the list
	 * is its tallest. */
	double room = hi, list_hi = -INFINITY;
	for (int g = (int)floor(0.55 * (nx + 1.0)) - 1; g < r->n_ghosts; g++)
		if (g >= 0 && r->ghost[g].irradiance > 0.0)
			list_hi = fmax(list_hi, log10(r->ghost[g].irradiance));
	room = fmax(room, (hi - 0.18 * lo) / 0.82);
	if (isfinite(list_hi))
		room = fmax(room, (list_hi + 0.3 - 0.60 * lo) / 0.40);
	hi = room;
	snprintf(t, sizeof t, "%d ghosts of %d reflectors, ranked", r->n_ghosts, r->n_reflectors);
	pz_plot_panel(p, 0.0, nx + 1.0, lo, hi, false, "rank",
	              "log#d10#u peak irradiance / main image", t);
	for (int g = 0; g < r->n_ghosts; g++) {
		const struct pz_ghost *G = &r->ghost[g];
		if (!(G->irradiance > 0.0))
			continue;
		double x[2] = { g + 1.0, g + 1.0 }, y[2] = { lo, log10(G->irradiance) };
		pz_plot_color(p, G->n_warn ? PZ_COLOR_RED : PZ_COLOR_BLUE);
		pz_plot_line(p, 2, x, y);
		pz_plot_points(p, 1, x + 1, y + 1);
	}
	pz_plot_legend(p, 0, PZ_COLOR_BLUE, "ghost");
	pz_plot_legend(p, 1, PZ_COLOR_RED, "focus in glass or near a surface");
	/* the brightest by name, as a list at the top right */
	for (int g = 0; g < r->n_ghosts && g < 8; g++) {
		char id[64];
		snprintf(id, sizeof id, "%2d.  %d-%d  %.2g", g + 1, r->ghost[g].i, r->ghost[g].j,
		         r->ghost[g].irradiance);
		pz_plot_color(p, r->ghost[g].n_warn ? PZ_COLOR_RED : PZ_COLOR_BLACK);
		pz_plot_text(p, 0.55 * (nx + 1.0), hi - (0.19 + 0.05 * g) * (hi - lo), id);
	}

	/* Right: the sensor, framed on the image circle and every circle drawn,
	 * with a band above them for the legend (its lines run from 0.07 of the
	 * height down by 0.06 each) */
	double h = fabs(r->img_height);
	for (int f = 0; f < r->n_fields; f++)
		h = fmax(h, hypot(r->main[f].cx, r->main[f].cy));
	if (!(h > 0.0))
		h = 1.0;
	double x0 = -h, x1 = h, y0 = -h, y1 = h;
	for (int g = 0; g < r->n_ghosts && g < PLOT_TOP; g++)
		for (int f = 0; f < r->n_fields; f++) {
			const struct pz_ghost_field *F = &r->ghost[g].field[f];
			if (!F->valid || !isfinite(F->geo))
				continue;
			x0 = fmin(x0, F->cx - F->geo);
			x1 = fmax(x1, F->cx + F->geo);
			y0 = fmin(y0, F->cy - F->geo);
			y1 = fmax(y1, F->cy + F->geo);
		}
	double pad = 0.05 * fmax(x1 - x0, y1 - y0);
	x0 -= pad;
	x1 += pad;
	y0 -= pad;
	int n_leg = (r->n_ghosts < PLOT_TOP ? r->n_ghosts : PLOT_TOP) + 1;
	double top = y0 + (y1 - y0) / (1.0 - (0.10 + 0.06 * n_leg));
	double xc = 0.5 * (x0 + x1), span = fmax(x1 - x0, top - y0);   /* a square panel */
	x0 = xc - 0.5 * span;
	x1 = xc + 0.5 * span;
	snprintf(t, sizeof t, "the %d brightest on the sensor, all fields",
	         r->n_ghosts < PLOT_TOP ? r->n_ghosts : PLOT_TOP);
	char xl[32], yl[32];
	snprintf(xl, sizeof xl, "x (%s)", u);
	snprintf(yl, sizeof yl, "y (%s)", u);
	pz_plot_panel(p, x0, x1, y0, top, true, xl, yl, t);
	double cx[721], cy[721];
	for (int k = 0; k <= 720; k++) {
		cx[k] = h * cos(k * M_PI / 360.0);
		cy[k] = h * sin(k * M_PI / 360.0);
	}
	pz_plot_color(p, PZ_COLOR_GREY);
	pz_plot_dashed(p, 721, cx, cy);
	static const enum pz_plot_color cyc[6] = { PZ_COLOR_RED, PZ_COLOR_BLUE, PZ_COLOR_GREEN,
	                                                  PZ_COLOR_ORANGE, PZ_COLOR_PURPLE, PZ_COLOR_CYAN };
	for (int g = 0; g < r->n_ghosts && g < PLOT_TOP; g++) {
		const struct pz_ghost *G = &r->ghost[g];
		pz_plot_color(p, cyc[g]);
		for (int f = 0; f < r->n_fields; f++) {
			const struct pz_ghost_field *F = &G->field[f];
			if (!F->valid)
				continue;
			pz_plot_circle(p, F->cx, F->cy, F->geo);
			pz_plot_points(p, 1, &F->cx, &F->cy);
		}
		char lg[96];
		snprintf(lg, sizeof lg, "%d-%d  %.2g", G->i, G->j, G->irradiance);
		pz_plot_legend(p, g, cyc[g], lg);
	}
	pz_plot_color(p, PZ_COLOR_BLACK);
	for (int f = 0; f < r->n_fields; f++)
		pz_plot_points(p, 1, &r->main[f].cx, &r->main[f].cy);
	pz_plot_legend(p, n_leg - 1, PZ_COLOR_GREY, "dashed: image circle");
	rc = pz_plot_close(p, &dl);
	cli_print_diags(&dl);
	pz_diag_list_release(&dl);
	return rc;
}
