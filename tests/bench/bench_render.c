/*
** Speed against error of the ray path (issue 11, "speed against error";
** docs/paper.md, model 2): the RMS error of the direct image against a long
** reference render as a function of the render time, for
**   ray-path  the lens model, camera rays into the traced exit-pupil bound,
**             traced sequentially along the ray path (killed when they leave it);
**   plain-mc  plain Monte Carlo toward the whole rear surface: camera rays to
**             uniform points of the rear surface's mechanical disc, traced
**             without a ray path, nonsequentially through the device (the
**             `device` model's Embree solids, every surface in any order);
**             refraction only: the optical faces lossless (the lens model's
**             convention: it has no Fresnel loss), edges, rims and the stop
**             plate absorbing, no Fresnel splitting, so its direct layer has
**             the lens model's expectation; a ray that misses is traced until
**             it is absorbed;
** and, for information, two more:
**   rear-path the lens model toward the same rear-surface disc, but along the
**             ray path (a miss is killed at the first surface it leaves the
**             path: almost free), which isolates the sampling from the tracing;
**   housing   plain-mc toward the device's whole rear opening (its housing
**             radius, what the `device` model samples);
**   scatter-mc plain-mc with the paper's materials on the mechanics: lens edges
**             and rims 50% / 50% Lambert, stop, barrel and cells 1% Lambert
**             (docs/paper.md, model 3), so a ray that misses scatters and is
**             traced on, as in the paper's baseline; its direct layer has the
**             same expectation (the scattered light goes to the scatter layer).
** Scenes: the room (examples/scenes/room-4m.json), where the scene's own lamp
** and indirect noise is large, and tests/bench/emitting-wall.json, a uniform
** emitting wall filling the field (direct emission only), where the lens's
** transport is all the noise. The light tracer is off in every mode (the
** room's lamps are outside the field: it adds nothing to the direct layer).
**
** Each mode runs at 1, 2, 4, ... spp, RUNS times with different seeds; the
** medians of the time and of the relative RMSE per spp give its curve. The
** time of each mode to reach a given RMSE is interpolated on it in log-log;
** the targets are plain-mc's median errors. The reference is the ray-path
** mode at REF_SPP with its own seed, cached in build/ (its own error is
** printed: the measured RMSE includes it; delete build/bench-render-ref-*
** after a change of the renderer). Times are CPU seconds of both threads
** (the wall clock of a shared machine is also printed); the RMSE of a seed
** does not depend on the load, so the runs differ in their times only.
**
** The first scene vertex's numbers and every vertex's roulette are
** stratified over a pixel's samples in every mode (render.h, path_qmc.h);
** FIRST=random makes them random but for the first light choice, as before
** that stratification (the reference stays the cached one).
**
** Wavelengths: each sample carries the scene's render.wavelengths (4 in the
** room and the wall), stratified over the spectrum; through a real lens each
** has its own camera ray (sensor point, pupil sample) and path (render.c), so
** a sample costs that many paths in every mode. WAVES overrides it (1: a
** single wavelength per path, whose spectral noise is the same in every mode).
**
** Usage: build/bench-render [SCENE] [NX] [MAX_SPP] [RUNS] [REF_SPP] [FIRST] [WAVES]
*/
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cli/cli.h"
#include "core/alloc.h"
#include "core/clock.h"
#include "core/diag.h"
#include "core/rng.h"
#include "bench_stats.h"
#include "io/scene.h"
#include "lens/glass.h"
#include "lens/zmx.h"
#include "nonseq/material.h"
#include "nonseq/render.h"
#include "nonseq/world.h"
#include "seq/surface.h"

enum { M_PATH, M_REARPATH, M_PLAIN, M_HOUSING, M_SCATTER, N_MODES };
static const char *const mode_name[N_MODES] = { "ray-path", "rear-path", "plain-mc", "housing",
                                                "scatter-mc" };
#define MAX_LEV 16
#define MAX_RUNS 9

static void print_diags(const struct pz_diag_list *dl)
{
	for (size_t i = 0; i < dl->n; i++) {
		char buf[512];
		pz_diag_format(&dl->v[i], buf, sizeof buf);
		fprintf(stderr, "%s\n", buf);
	}
}

/* CPU seconds of the process (all threads): less sensitive than the wall
 * clock to the other jobs of a shared machine. */
static double cpu_s(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Relative RMSE of the direct layer's Y against the reference image. */
static double rel_rmse(const struct pz_render_result *a, const double *ref, size_t n)
{
	double s = 0.0, m = 0.0;
	for (size_t p = 0; p < n; p++) {
		double d = a->xyz[0][3 * p + 1] - ref[p];
		s += d * d;
		m += ref[p];
	}
	return sqrt(s / (double)n) / (m / (double)n);
}

/* FIRST=random: the first scene vertex's numbers random but for the light
 * choice (pz_render_opts.first_vertex_random), in every mode */
static bool random_first;

static int render(const struct pz_world *w, enum pz_lens_sampling smp, uint64_t spp,
                  uint64_t seed, struct pz_render_result *r)
{
	struct pz_render_opts o;
	pz_render_opts_default(&o);
	o.spp = spp;
	o.seed = seed;
	o.threads = 2;
	o.sampling = smp;
	o.lt_photons = 0;
	o.flux_photons = 0;
	o.first_vertex_random = random_first;
	return pz_render(w, &o, r, NULL);
}

/* The device as plain Monte Carlo: lossless optical faces (the lens model's
 * convention), no Fresnel splitting; the mount file makes the rest absorb. */
static void plain_device(struct pz_world *w)
{
	w->split_depth = 0;
	for (int i = 0; i < w->n_mat; i++)
		if (strcmp(w->mat[i].name, "dielectric") == 0)
			pz_material_init_fixed(&w->mat[i], "dielectric", 0.0, 1.0);
}

static bool glass_after(const struct pz_lens *lens, int i)
{
	const struct pz_medium *m = pz_lens_medium_after(lens, i);
	return m && m->kind != PZ_MEDIUM_AIR && m->kind != PZ_MEDIUM_MIRROR;
}

/*
** A light-tight housing for the lens of camera c (a lens of
** refracting elements, coaxial): every edge, rim and the stop plate absorb;
** a barrel at the device's housing radius from surface 1 to past the
** sensor (the body: else the sensor's own next-event estimate sees the
** scene around the lens); and per element a cell (a tube from its edge out to the barrel
** between its two rim planes) so that a ray outside an element's edge meets
** an absorber, as a real lens's spacers make it: without them the default
** device is open around its elements and light reaches the sensor past them.
** Written as a mount file (man/petzval-zmx.5) to path; with absorbing false
** the parts take the paper's materials instead ("lens-edge" for edges and
** rims, "mount" for the rest). 0 or -1.
*/
static int write_plain_mount(const struct pz_camera *c, const char *path, bool absorbing)
{
	const char *edge = absorbing ? "absorber" : "lens-edge", *mech = absorbing ? "absorber" : "mount";
	const struct pz_lens *L = c->spec;
	double u = c->unit_mm, H = c->housing_r / u;
	int last = L->n_surf - 2;
	FILE *f = fopen(path, "w");
	if (!f)
		return -1;
	fprintf(f, "{\n  \"version\": 1,\n  \"edge_material\": \"%s\",\n"
	           "  \"stop_material\": \"%s\",\n  \"parts\": [\n", edge, mech);
	double zr = c->sys.org[last][2] - c->sys.org[1][2], z, zx, zy;
	if (pz_surf_sag(&c->sys.geom[last], c->rear_r / u, 0.0, &z, &zx, &zy))
		zr += fmax(z, 0.0);
	fprintf(f, "    { \"type\": \"tube\", \"name\": \"barrel\", \"kind\": \"housing\", "
	           "\"material\": \"%s\", \"surface\": 1, \"r_in\": %.9g, \"r_out\": %.9g, "
	           "\"z0\": %.9g, \"z1\": %.9g }", mech, H, 1.05 * H, -0.5,
	        fmax(zr + 0.5, c->sensor_z / u + 1.0));
	for (int a = 1; a <= last; a++) {
		if (glass_after(L, a - 1) || !glass_after(L, a))
			continue;
		int b = a;
		double rm = 0.0;
		while (b <= last && glass_after(L, b))
			b++;
		for (int i = a; i <= b; i++)
			rm = fmax(rm, L->surf[i].semi_diam);
		double za = 0.0, zb = c->sys.org[b][2] - c->sys.org[a][2];
		if (pz_surf_sag(&c->sys.geom[a], L->surf[a].semi_diam, 0.0, &z, &zx, &zy))
			za = z;
		if (pz_surf_sag(&c->sys.geom[b], L->surf[b].semi_diam, 0.0, &z, &zx, &zy))
			zb += z;
		if (rm < H)
			fprintf(f, ",\n    { \"type\": \"tube\", \"name\": \"cell %d-%d\", "
			           "\"material\": \"%s\", \"surface\": %d, \"r_in\": %.9g, "
			           "\"r_out\": %.9g, \"z0\": %.9g, \"z1\": %.9g }",
			        a, b, mech, a, rm, H, fmin(za, zb), fmax(za, zb));
		a = b;
	}
	fprintf(f, "\n  ]\n}\n");
	return fclose(f) == 0 ? 0 : -1;
}

/* The reference image (Y of the direct layer), from the cache file or rendered. */
static double *reference(const struct pz_world *w, const char *scene, uint64_t spp,
                         double *rel_se, double *secs)
{
	int nx = w->sensor.nx, ny = w->sensor.ny;
	size_t n = (size_t)nx * (size_t)ny;
	const char *base = strrchr(scene, '/');
	base = base ? base + 1 : scene;
	char path[512];
	snprintf(path, sizeof path, "build/bench-render-ref-%s-%dx%d-%llu.bin", base, nx, ny,
	         (unsigned long long)spp);
	double *ref = pz_malloc(2 * n * sizeof *ref);
	if (!ref)
		return NULL;
	FILE *f = fopen(path, "rb");
	*secs = 0.0;
	if (!f || fread(ref, sizeof *ref, 2 * n, f) != 2 * n) {
		if (f)
			fclose(f);
		struct pz_render_result r;
		render(w, PZ_SAMPLE_PUPIL, spp, 99, &r);
		for (size_t p = 0; p < n; p++) {
			ref[p] = r.xyz[0][3 * p + 1];
			ref[n + p] = r.err[0][p];
		}
		*secs = r.time_s;
		pz_render_result_release(&r);
		char tmp[520];
		snprintf(tmp, sizeof tmp, "%s.tmp", path);
		f = fopen(tmp, "wb");
		if (f) {
			bool ok = fwrite(ref, sizeof *ref, 2 * n, f) == 2 * n;
			if (fclose(f) == 0 && ok)
				rename(tmp, path);
			else
				remove(tmp);
		}
	} else {
		fclose(f);
	}
	double m = 0.0, v = 0.0;
	for (size_t p = 0; p < n; p++) {
		m += ref[p];
		v += ref[n + p] * ref[n + p];
	}
	*rel_se = sqrt(v / (double)n) / (m / (double)n);
	return ref;
}

/*
** The camera alone, over every pixel centre with a (2,3) Halton pupil
** sequence: the fraction of camera rays the lens passes along the ray path,
** the mean sampled area, and the time per ray of the sequential trace.
*/
static void camera_probe(struct pz_world *w, enum pz_lens_sampling smp, int per_pixel,
                         double *pass, double *area, double *us)
{
	struct pz_camera c = w->cam;
	c.sampling = smp;
	int nx = w->sensor.nx, ny = w->sensor.ny;
	size_t n = (size_t)nx * (size_t)ny * (size_t)per_pixel;
	double *x = pz_malloc(n * sizeof *x), *y = pz_malloc(n * sizeof *y);
	double (*u)[2] = pz_malloc(n * sizeof *u);
	int *wv = pz_calloc(n, sizeof *wv);
	struct pz_cam_ray *r = pz_malloc(n * sizeof *r);
	struct pz_ray_batch b = { 0 };
	size_t k = 0;
	double a_sum = 0.0;
	for (int j = 0; j < ny; j++)
		for (int i = 0; i < nx; i++)
			for (int s = 0; s < per_pixel; s++, k++) {
				pz_sensor_point(&w->sensor, i, j, 0.5, 0.5, &x[k], &y[k]);
				double h2 = 0.0, h3 = 0.0, f = 0.5;
				for (unsigned q = (unsigned)s + 1; q; q /= 2, f *= 0.5)
					h2 += f * (q % 2);
				f = 1.0 / 3.0;
				for (unsigned q = (unsigned)s + 1; q; q /= 3, f /= 3.0)
					h3 += f * (q % 3);
				/* rotated per pixel as the render's are: the same 16 points
				 * everywhere kept off the rows' ends, and passed 97% where
				 * random points passed 89% */
				uint64_t pix = (uint64_t)j * (uint64_t)nx + (uint64_t)i;
				h2 += pz_rng_uniform(7, pix, 0);
				h3 += pz_rng_uniform(7, pix, 1);
				u[k][0] = h2 >= 1.0 ? h2 - 1.0 : h2;
				u[k][1] = h3 >= 1.0 ? h3 - 1.0 : h3;
			}
	double t0 = cpu_s();
	pz_camera_rays(&c, n, x, y, (const double (*)[2])u, wv, r, &b);
	*us = (cpu_s() - t0) / (double)n * 1e6;
	size_t np = 0;
	for (size_t q = 0; q < n; q++)
		np += r[q].weight > 0.0;
	/* sampled area: the rear disc, or the mean pupil bound */
	if (smp == PZ_SAMPLE_PUPIL) {
		for (size_t q = 0; q < n; q += (size_t)per_pixel) {
			double rr = hypot(x[q], y[q]);
			int kb = (int)(rr / c.sensor_half_diag * PZ_CAMERA_BANDS);
			kb = kb >= PZ_CAMERA_BANDS ? PZ_CAMERA_BANDS - 1 : kb;
			a_sum += c.band_area[kb];
		}
		*area = a_sum / (double)(n / (size_t)per_pixel);
	} else {
		double R = smp == PZ_SAMPLE_REAR ? c.housing_r : c.rear_mech_r;
		*area = M_PI * R * R;
	}
	*pass = (double)np / (double)n;
	pz_free(x); pz_free(y); pz_free(u); pz_free(wv); pz_free(r);
	pz_ray_batch_release(&b);
}

/* log-log interpolation of the time at which the curve (t, e) reaches target;
 * *lower set when the first point is already below it (then t[0]: a bound). */
static double time_at(const double *t, const double *e, int n, double target, bool *lower)
{
	*lower = false;
	if (e[0] <= target) {
		*lower = true;
		return t[0];
	}
	for (int k = 1; k < n; k++)
		if (e[k] <= target) {
			double a = log(e[k - 1] / target) / log(e[k - 1] / e[k]);
			return exp(log(t[k - 1]) + a * (log(t[k]) - log(t[k - 1])));
		}
	return NAN;
}

int main(int argc, char **argv)
{
	const char *path = argc > 1 ? argv[1] : "examples/scenes/room-4m.json";
	int nx = argc > 2 ? atoi(argv[2]) : 96;
	int max_spp = argc > 3 ? atoi(argv[3]) : 32;
	int runs = argc > 4 ? atoi(argv[4]) : 3;
	uint64_t ref_spp = argc > 5 ? (uint64_t)atoll(argv[5]) : 2048;
	random_first = argc > 6 && strcmp(argv[6], "random") == 0;
	if (runs < 1)
		runs = 1;
	if (runs > MAX_RUNS)
		runs = MAX_RUNS;
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	struct pz_scene *s;
	if (pz_scene_read_file(path, &s, &dl) || pz_scene_load_assets(s, &dl)) {
		print_diags(&dl);
		fprintf(stderr, "bench-render: cannot read %s\n", path);
		return 1;
	}
	s->sensor.ny = (int)lround(nx * s->sensor.height_mm / s->sensor.width_mm);
	s->sensor.nx = nx;
	if (argc > 7 && atoi(argv[7]) > 0)
		s->render.wavelengths = atoi(argv[7]);
	struct pz_lens *L;
	struct pz_glass_library *g = pz_glass_library_new();
	if (!s->camera.zmx_path || pz_zmx_read_file(s->camera.zmx_path, NULL, &L, &dl) ||
	    pz_glass_library_add_dir(g, "prescriptions/catalogs", &dl) ||
	    pz_lens_resolve_media(L, g, &dl) ||
	    pz_scene_resolve_glass(s, g, (const char (*)[40])L->gcat, L->n_gcat, &dl) > 0) {
		print_diags(&dl);
		fprintf(stderr, "bench-render: cannot read the scene's lens or its glasses\n");
		return 1;
	}
	struct pz_world wl, wd, ws;
	if (pz_world_from_scene(&wl, s, L, PZ_MODEL_LENS, &dl)) {
		print_diags(&dl);
		return 1;
	}
	const char *mount = "build/bench-render-plain.mount.json";
	pz_free(s->camera.mount_path);
	s->camera.mount_path = pz_strdup(mount);
	if (write_plain_mount(&wl.cam, mount, true) ||
	    pz_world_from_scene(&wd, s, L, PZ_MODEL_DEVICE, &dl)) {
		print_diags(&dl);
		fprintf(stderr, "bench-render: cannot build the plain device (%s)\n", mount);
		return 1;
	}
	plain_device(&wd);
	const char *smount = "build/bench-render-scatter.mount.json";
	pz_free(s->camera.mount_path);
	s->camera.mount_path = pz_strdup(smount);
	if (write_plain_mount(&wl.cam, smount, false) ||
	    pz_world_from_scene(&ws, s, L, PZ_MODEL_DEVICE, &dl)) {
		print_diags(&dl);
		fprintf(stderr, "bench-render: cannot build the scattering device (%s)\n", smount);
		return 1;
	}
	plain_device(&ws);
	const struct pz_world *mw[N_MODES] = { &wl, &wl, &wd, &wd, &ws };
	const enum pz_lens_sampling ms[N_MODES] = { PZ_SAMPLE_PUPIL, PZ_SAMPLE_REAR_SURFACE,
	                                            PZ_SAMPLE_REAR_SURFACE, PZ_SAMPLE_REAR,
	                                            PZ_SAMPLE_REAR_SURFACE };
	size_t np = (size_t)wl.sensor.nx * (size_t)wl.sensor.ny;
	double l0;
	l0 = bench_loadavg();
	printf("speed against error, %s, %dx%d pixels, %d wavelengths per sample, 2 threads, "
	       "%d runs per point (seeds 1..%d), first scene vertex %s, load average %.2f at the "
	       "start\n",
	       path, wl.sensor.nx, wl.sensor.ny, s->render.wavelengths, runs, runs,
	       random_first ? "random (but the light choice)" : "stratified", l0);

	/* the camera alone */
	printf("\ncamera rays alone (the pixel centres, 16 pupil samples each rotated per pixel, "
	       "one thread, CPU time):\n");
	printf("%-10s %12s %10s %12s\n", "sampling", "area_mm2", "passing", "us_per_ray");
	const enum pz_lens_sampling cs[3] = { PZ_SAMPLE_PUPIL, PZ_SAMPLE_REAR_SURFACE, PZ_SAMPLE_REAR };
	const char *cn[3] = { "pupil", "rear", "housing" };
	double c_pass[3], c_area[3], c_us[3];
	for (int k = 0; k < 3; k++) {
		camera_probe(&wl, cs[k], 16, &c_pass[k], &c_area[k], &c_us[k]);
		printf("%-10s %12.1f %10.4f %12.3f\n", cn[k], c_area[k], c_pass[k], c_us[k]);
	}
	printf("passing area (area x passing): pupil %.1f, rear %.1f, housing %.1f mm^2; "
	       "rear disc radius %.3f mm, housing %.3f mm\n",
	       c_area[0] * c_pass[0], c_area[1] * c_pass[1], c_area[2] * c_pass[2],
	       wl.cam.rear_mech_r, wl.cam.housing_r);

	/* the reference */
	double ref_se, ref_s;
	double *ref = reference(&wl, path, ref_spp, &ref_se, &ref_s);
	if (!ref)
		return 1;
	printf("\nreference: ray path, %llu spp, seed 99%s%.1f s; its estimated relative RMS "
	       "error %.5f\n", (unsigned long long)ref_spp, ref_s > 0.0 ? ", " : " (cached file), ",
	       ref_s, ref_se);

	/* the curves: the modes interleaved within each level and run, so that a
	 * change of the machine's load falls on all of them alike */
	int nlev = 0;
	int spp_of[MAX_LEV];
	for (int spp = 1; spp <= max_spp && nlev < MAX_LEV; spp *= 2)
		spp_of[nlev++] = spp;
	static double tt[N_MODES][MAX_LEV][MAX_RUNS], ww[N_MODES][MAX_LEV][MAX_RUNS],
		ee[N_MODES][MAX_LEV][MAX_RUNS], sg[N_MODES][MAX_LEV][MAX_RUNS],
		mr[N_MODES][MAX_LEV][MAX_RUNS], sd[N_MODES][MAX_LEV][MAX_RUNS];
	for (int k = 0; k < nlev; k++)
		for (int q = 0; q < runs; q++)
			for (int m = 0; m < N_MODES; m++) {
				struct pz_render_result r;
				double c0 = cpu_s();
				render(mw[m], ms[m], (uint64_t)spp_of[k], (uint64_t)(q + 1), &r);
				tt[m][k][q] = cpu_s() - c0;
				ww[m][k][q] = r.time_s;
				ee[m][k][q] = rel_rmse(&r, ref, np);
				sg[m][k][q] = (double)r.stats.segments / ((double)np * spp_of[k]);
				double a = 0.0, b = 0.0, v = 0.0;
				for (size_t p = 0; p < np; p++) {
					a += r.xyz[0][3 * p + 1];
					b += ref[p];
					v += r.err[0][p] * r.err[0][p];
				}
				mr[m][k][q] = a / b;
				/* one sample's relative standard deviation, from the render's own
				 * error estimate (pixels pooled; blind to the stratification) */
				sd[m][k][q] = sqrt(v / (double)np * spp_of[k]) / (b / (double)np);
				pz_render_result_release(&r);
			}
	double T[N_MODES][MAX_LEV], W[N_MODES][MAX_LEV], E[N_MODES][MAX_LEV], MEAN[N_MODES];
	printf("\n%-10s %6s %10s %10s %10s %12s %12s %10s %9s\n", "mode", "spp", "cpu_s", "wall_s",
	       "rel_rmse", "cpu_us/smp", "seg/sample", "mean/ref", "smp_rsd");
	for (int m = 0; m < N_MODES; m++)
		for (int k = 0; k < nlev; k++) {
			T[m][k] = bench_median(tt[m][k], runs);
			W[m][k] = bench_median(ww[m][k], runs);
			E[m][k] = bench_median(ee[m][k], runs);
			MEAN[m] = bench_median(mr[m][k], runs);
			printf("%-10s %6d %10.3f %10.3f %10.5f %12.3f %12.2f %10.5f %9.3f\n", mode_name[m],
			       spp_of[k], T[m][k], W[m][k], E[m][k], T[m][k] / ((double)np * spp_of[k]) * 1e6,
			       bench_median(sg[m][k], runs), MEAN[m], spp_of[k] > 1 ? bench_median(sd[m][k], runs) : (double)NAN);
		}
	/* the time of each mode to reach plain-mc's errors */
	printf("\nCPU time (both threads) to reach plain-mc's median RMSE at each of its spp:\n");
	printf("%9s %10s", "plain_spp", "rel_rmse");
	for (int m = 0; m < N_MODES; m++)
		printf(" %10s", mode_name[m]);
	printf(" %11s %13s %12s %11s\n", "plain/path", "rearpath/path", "scatter/path", "wall: p/p");
	for (int k = 0; k < nlev; k++) {
		double target = E[M_PLAIN][k], t[N_MODES], tw[2];
		bool lo[N_MODES], lw;
		printf("%9d %10.5f", spp_of[k], target);
		for (int m = 0; m < N_MODES; m++) {
			t[m] = time_at(T[m], E[m], nlev, target, &lo[m]);
			printf(" %9.3f%s", t[m], lo[m] ? "<" : " ");
		}
		tw[0] = time_at(W[M_PATH], E[M_PATH], nlev, target, &lw);
		tw[1] = time_at(W[M_PLAIN], E[M_PLAIN], nlev, target, &lw);
		const char *gt = lo[M_PATH] ? ">" : " ";
		printf(" %10.1f%s %12.1f%s %11.1f%s %10.1f%s\n", t[M_PLAIN] / t[M_PATH], gt,
		       t[M_REARPATH] / t[M_PATH], gt, t[M_SCATTER] / t[M_PATH], gt, tw[1] / tw[0], gt);
	}
	printf("(\"<\": that mode's 1 spp is already below the target, its 1 spp time is given, "
	       "the ratio is a lower bound \">\")\n");
	/* The same ratio with the cost per sample taken pair by pair: at each level
	 * and seed the two modes ran back to back, so the median of their time
	 * ratios is the cost ratio with the machine's drift between levels taken
	 * out (the times above compare ray-path's few samples, run early, with
	 * plain-mc's many); the samples each mode needs for the target come from
	 * its error curve, which does not depend on the load. */
	{
		double cr[MAX_LEV * MAX_RUNS], cmin = INFINITY, cmax = 0.0;
		int nc = 0;
		for (int k = 0; k < nlev; k++)
			for (int q = 0; q < runs; q++)
				if (tt[M_PATH][k][q] > 0.0) {
					cr[nc] = tt[M_PLAIN][k][q] / tt[M_PATH][k][q];
					cmin = fmin(cmin, cr[nc]);
					cmax = fmax(cmax, cr[nc]);
					nc++;
				}
		double c = bench_median(cr, nc), spp_d[MAX_LEV];
		for (int k = 0; k < nlev; k++)
			spp_d[k] = (double)spp_of[k];
		printf("\npaired: plain-mc / ray-path CPU time per sample, median of the %d pairs "
		       "(level, seed) %.3f (min %.3f, max %.3f)\n", nc, c, cmin, cmax);
		printf("%9s %10s %12s %12s %12s\n", "plain_spp", "rel_rmse", "path_spp", "spp_ratio",
		       "plain/path");
		for (int k = 0; k < nlev; k++) {
			bool lo;
			double target = E[M_PLAIN][k], n_path = time_at(spp_d, E[M_PATH], nlev, target, &lo);
			printf("%9d %10.5f %11.2f%s %12.2f %11.1f%s\n", spp_of[k], target, n_path,
			       lo ? "<" : " ", spp_d[k] / n_path, c * spp_d[k] / n_path, lo ? ">" : " ");
		}
	}
	printf("mean of the direct image over the reference at %d spp: ", spp_of[nlev - 1]);
	for (int m = 0; m < N_MODES; m++)
		printf("%s %.5f%s", mode_name[m], MEAN[m], m + 1 < N_MODES ? ", " : "\n");
	/* convergence order: the slope of log error against log spp over the last levels */
	printf("error slope d log(rmse) / d log(spp), last 4 levels: ");
	for (int m = 0; m < N_MODES; m++) {
		int k0 = nlev > 4 ? nlev - 4 : 0;
		double sl = log(E[m][nlev - 1] / E[m][k0]) / log((double)spp_of[nlev - 1] / spp_of[k0]);
		printf("%s %.2f%s", mode_name[m], sl, m + 1 < N_MODES ? ", " : "\n");
	}
	/* where the ratio comes from: the variance ratio at equal samples and the
	 * cost ratio per sample, at the largest spp (their product is the ratio
	 * at a common error when both fall alike) */
	{
		int k = nlev - 1;
		double vr = pow(E[M_PLAIN][k] / E[M_PATH][k], 2.0), cr = T[M_PLAIN][k] / T[M_PATH][k];
		double vr2 = pow(E[M_REARPATH][k] / E[M_PATH][k], 2.0), cr2 = T[M_REARPATH][k] / T[M_PATH][k];
		printf("at %d spp: plain-mc / ray-path variance %.2f x time %.2f = %.1f; "
		       "rear-path / ray-path variance %.2f x time %.2f = %.1f\n", spp_of[k], vr, cr,
		       vr * cr, vr2, cr2, vr2 * cr2);
		/* per sample, thread-seconds: the scene path's share from the rear-path
		 * mode, whose lens cost is the sequential trace alone */
		printf("per camera sample (CPU us): ray-path %.2f, rear-path %.2f, plain-mc %.2f; "
		       "sequential camera trace alone %.2f (pupil) %.2f (rear) per ray\n",
		       T[M_PATH][k] * 1e6 / ((double)np * spp_of[k]),
		       T[M_REARPATH][k] * 1e6 / ((double)np * spp_of[k]),
		       T[M_PLAIN][k] * 1e6 / ((double)np * spp_of[k]), c_us[0], c_us[1]);
	}
	/* the conventions: the device's default faces (Fresnel, "dielectric") lose
	 * R at each air-glass surface, which the lens model does not */
	{
		int k = nlev - 1;
		for (int i = 0; i < wd.n_mat; i++)
			if (strcmp(wd.mat[i].name, "dielectric") == 0)
				pz_material_init_dielectric(&wd.mat[i], "dielectric");
		struct pz_render_result r;
		render(&wd, PZ_SAMPLE_REAR_SURFACE, (uint64_t)spp_of[k], 1, &r);
		double a = 0.0, b = 0.0, t = 1.0;
		for (size_t p = 0; p < np; p++) {
			a += r.xyz[0][3 * p + 1];
			b += ref[p];
		}
		pz_render_result_release(&r);
		const struct pz_lens *Ls = wl.cam.spec;
		for (int i = 1; i < Ls->n_surf - 1; i++) {
			double n1 = pz_lens_index_at(Ls, i - 1, 0.5876), n2 = pz_lens_index_at(Ls, i, 0.5876);
			if (isfinite(n1) && isfinite(n2) && fabs(n1 - n2) > 1e-9)
				t *= 1.0 - pz_fresnel(n1, n2, 1.0, NULL, NULL);
		}
		printf("device with its default Fresnel faces (no splitting), %d spp: direct / reference "
		       "%.4f; product of (1 - R) at normal incidence (d line) %.4f: the lens model has "
		       "no Fresnel loss, plain-mc's faces are lossless to match it\n", spp_of[k], a / b, t);
	}
	double l1;
	l1 = bench_loadavg();
	printf("load average %.2f at the end\n", l1);
	pz_free(ref);
	pz_world_release(&wl);
	pz_world_release(&wd);
	pz_world_release(&ws);
	pz_lens_free(L);
	pz_glass_library_free(g);
	pz_scene_free(s);
	pz_diag_list_release(&dl);
	return 0;
}
