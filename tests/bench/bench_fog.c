/*
** The cost of fog on the lamp-lit room (examples/scenes/room-4m.json against
** room-4m-fog-light, -medium and -dense.json: visibility 100, 30 and 10 m):
** the same view, sensor and samples, rendered in turn in one run (clear air
** is the baseline of the same run), repeated; the medians of
**
**   - the time per sample per pixel (the cost of the media's free flights,
**     line NEE toward the lamps and the halo strategy),
**   - the relative error of the sum layer: the RMS difference of two renders
**     with different seeds over sqrt(2), over the image's mean (measured
**     between independent renders, not from the renders' own error
**     estimates, which rare bright samples make optimistic at few samples),
**   - the efficiency 1 / (relative error^2 x time of one render): its ratio
**     clear / fog is how much longer fog takes at equal error.
**
** Figures only, nothing asserted.
**
** Usage: build/bench-fog [nx [spp [runs]]]   (defaults 48, 16, 5; from the top of the checkout)
*/
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench_stats.h"
#include "io/scene.h"
#include "lens/glass.h"
#include "lens/zmx.h"
#include "nonseq/render.h"
#include "nonseq/world.h"

#define NSCENE 4
#define MAXRUN 15

static int load(const char *path, int nx, struct pz_world *w, struct pz_lens **L,
                struct pz_glass_library *g)
{
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	struct pz_scene *s;
	if (pz_scene_read_file(path, &s, &dl) || pz_scene_load_assets(s, &dl)) {
		fprintf(stderr, "bench-fog: cannot read %s\n", path);
		return -1;
	}
	s->sensor.ny = (int)lround(nx * s->sensor.height_mm / s->sensor.width_mm);
	s->sensor.nx = nx;
	s->render.wavelengths = 1;
	if (!s->camera.zmx_path || pz_zmx_read_file(s->camera.zmx_path, NULL, L, &dl) ||
	    pz_lens_resolve_media(*L, g, &dl)) {
		fprintf(stderr, "bench-fog: cannot read the lens of %s\n", path);
		return -1;
	}
	if (pz_world_from_scene(w, s, *L, PZ_MODEL_LENS, &dl)) {
		for (size_t i = 0; i < dl.n; i++) {
			char buf[512];
			pz_diag_format(&dl.v[i], buf, sizeof buf);
			fprintf(stderr, "%s\n", buf);
		}
		return -1;
	}
	pz_scene_free(s);
	pz_diag_list_release(&dl);
	return 0;
}

/* The RMS difference of the sum layers' Y of a and b over sqrt(2), over their mean. */
static double rel_error(const struct pz_render_result *a, const struct pz_render_result *b)
{
	size_t n = (size_t)a->nx * (size_t)a->ny;
	double s = 0.0, m = 0.0;
	for (size_t p = 0; p < n; p++) {
		double ya = a->xyz[3][3 * p + 1], yb = b->xyz[3][3 * p + 1];
		s += (ya - yb) * (ya - yb);
		m += 0.5 * (ya + yb);
	}
	return m > 0.0 ? sqrt(s / (2.0 * (double)n)) / (m / (double)n) : 0.0;
}

int main(int argc, char **argv)
{
	int nx = argc > 1 ? atoi(argv[1]) : 48;
	uint64_t spp = argc > 2 ? (uint64_t)atoll(argv[2]) : 16;
	int runs = argc > 3 ? atoi(argv[3]) : 5;
	if (nx < 4 || spp < 1 || runs < 1 || runs > MAXRUN) {
		fprintf(stderr, "usage: bench-fog [nx [spp [runs (1 to %d)]]]\n", MAXRUN);
		return 2;
	}
	static const char *const path[NSCENE] = {
		"examples/scenes/room-4m.json", "examples/scenes/room-4m-fog-light.json",
		"examples/scenes/room-4m-fog-medium.json", "examples/scenes/room-4m-fog-dense.json" };
	static const char *const name[NSCENE] = { "clear", "fog 100 m", "fog 30 m", "fog 10 m" };
	struct pz_glass_library *g = pz_glass_library_new();
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	if (!g || pz_glass_library_add_dir(g, "prescriptions/catalogs", &dl)) {
		fprintf(stderr, "bench-fog: cannot read prescriptions/catalogs\n");
		return 1;
	}
	struct pz_world w[NSCENE];
	struct pz_lens *L[NSCENE];
	for (int k = 0; k < NSCENE; k++)
		if (load(path[k], nx, &w[k], &L[k], g))
			return 1;
	double t[NSCENE][MAXRUN], e[NSCENE][MAXRUN], eff[NSCENE][MAXRUN], seg[NSCENE][MAXRUN];
	for (int run = 0; run < runs; run++)
		for (int k = 0; k < NSCENE; k++) {
			struct pz_render_result r[2];
			for (int i = 0; i < 2; i++) {
				struct pz_render_opts o;
				pz_render_opts_default(&o);
				o.spp = spp;
				o.seed = 1 + 2 * (uint64_t)run + (uint64_t)i;
				o.threads = 2;
				if (pz_render(&w[k], &o, &r[i], NULL) != PZ_OK) {
					fprintf(stderr, "bench-fog: render of %s failed\n", path[k]);
					return 1;
				}
			}
			double tr = 0.5 * (r[0].time_s + r[1].time_s);
			double npix = (double)r[0].nx * (double)r[0].ny;
			t[k][run] = tr / ((double)spp * npix);
			e[k][run] = rel_error(&r[0], &r[1]);
			eff[k][run] = 1.0 / (e[k][run] * e[k][run] * tr);
			seg[k][run] = (double)r[0].stats.segments / ((double)spp * npix);
			pz_render_result_release(&r[0]);
			pz_render_result_release(&r[1]);
		}
	printf("the cost of fog, the room through the 100 mm f/2.8 (lens model), %dx%d pixels,\n"
	       "%llu spp, one wavelength per sample, 2 threads; medians of %d runs, clear air the\n"
	       "baseline of the same run\n\n",
	       w[0].sensor.nx, w[0].sensor.ny, (unsigned long long)spp, runs);
	printf("%-10s %12s %10s %12s %10s %12s %12s\n", "scene", "us/path", "x clear", "segs/path",
	       "rel_err", "efficiency", "clear/eff");
	double t0 = bench_median(t[0], runs), f0 = bench_median(eff[0], runs);
	for (int k = 0; k < NSCENE; k++) {
		double tk = bench_median(t[k], runs), fk = bench_median(eff[k], runs);
		printf("%-10s %12.4g %10.2f %12.1f %10.4f %12.4g %12.2f\n", name[k], 1e6 * tk, tk / t0,
		       bench_median(seg[k], runs), bench_median(e[k], runs), fk, f0 / fk);
	}
	for (int k = 0; k < NSCENE; k++) {
		pz_world_release(&w[k]);
		pz_lens_free(L[k]);
	}
	pz_glass_library_free(g);
	pz_diag_list_release(&dl);
	return 0;
}
