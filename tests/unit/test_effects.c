/*
** What a device run traces (struct pz_world_effects, src/nonseq/world.h) and
** the scene's catalogue glasses (pz_scene_resolve_glass, src/io/scene.h).
**
** Effects: a reflector (the Hubble telescope's two mirrors,
** prescriptions/optiland_hubble_telescope.zmx) has no refracting face, so it
** has no ghost: its run traces no light from its area light and splits no
** path, and its image is bit for bit the image of the same run with every
** effect traced (pz_render_opts.all_effects), while the light tracer's work
** (its chunks and segments) is gone. A plate whose faces have R = 0 still
** reflects by total internal reflection: ghosts stay on, splitting goes. The
** plain plate (Fresnel faces, the paper's 50 % / 50 % Lambert edges) has
** every effect.
**
** Glass: a dielectric of SCHOTT N-BK7 has the catalogue's index, nd = 1.5168
** at the d line (SCHOTT.AGF, prescriptions/catalogs: the NM record's nd, and
** the formula evaluated there), its dispersion (nF - nC = (nd - 1) / vd, vd =
** 64.17 from the same record), and a normal-incidence Fresnel reflectance
** ((n - 1) / (n + 1))^2; a glass in no catalogue is an error naming the key.
*/
#include <criterion/criterion.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "core/alloc.h"
#include "core/spectrum.h"
#include "io/scene.h"
#include "lens/glass.h"
#include "lens/zmx.h"
#include "nonseq/render.h"
#include "nonseq/world.h"

static struct pz_glass_library *library(void)
{
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	struct pz_glass_library *lib = pz_glass_library_new();
	cr_assert_not_null(lib);
	cr_assert_eq(pz_glass_library_add_dir(lib, "prescriptions/catalogs", &dl), 0);
	pz_diag_list_release(&dl);
	return lib;
}

static struct pz_lens *read_lens(const char *path, struct pz_glass_library *lib)
{
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	struct pz_lens *L = NULL;
	cr_assert_eq(pz_zmx_read_file(path, NULL, &L, &dl), 0, "cannot read %s", path);
	cr_assert_eq(pz_lens_resolve_media(L, lib, &dl), 0);
	pz_diag_list_release(&dl);
	return L;
}

/* A plane-parallel plate of index 1.5 (no dispersion), 4 mm in front of the
 * stop, as in test_render.c's device_plate_ghost. */
static struct pz_lens *plate(void)
{
	struct pz_lens *L = pz_lens_new();
	cr_assert_not_null(L);
	pz_lens_set_defaults(L);
	L->aper_type = PZ_APERTURE_ENPD;
	L->aper_value = 16.0;
	const double t[4] = { INFINITY, 4.0, 6.0, 0.0 };
	for (int i = 0; i < 4; i++) {
		struct pz_surface *s = pz_lens_add_surface(L);
		cr_assert_not_null(s);
		s->thickness = t[i];
		s->semi_diam = i == 1 || i == 2 ? 10.0 : 12.0;
		if (i == 1) {
			s->medium.kind = PZ_MEDIUM_MODEL;
			s->medium.nd = 1.5;
			s->medium.vd = 1e12;
		}
	}
	L->stop = 1;
	L->surf[1].stop = true;
	L->index = pz_calloc(4, sizeof *L->index);
	for (int i = 0; i < 4; i++)
		L->index[i] = i == 1 ? 1.5 : 1.0;
	return L;
}

/* Add a light facing +z at z (rect: a square of side 2 half; point: on the axis). */
static void add_light(struct pz_world *w, enum pz_light_kind kind, double z, double half,
                      double value)
{
	struct pz_light l;
	pz_light_init(&l, kind, kind == PZ_LIGHT_RECT ? "sky" : "lamp");
	l.pos[0] = kind == PZ_LIGHT_RECT ? 0.0 : 0.01 * z;   /* a little off the axis */
	l.pos[2] = z;
	const double ax[3] = { 0, 0, 1 }, rx[3] = { 1, 0, 0 };
	cr_assert_eq(pz_light_set_frame(&l, ax, rx), 0);
	l.width_mm = l.height_mm = 2.0 * half;
	l.unit = kind == PZ_LIGHT_RECT ? PZ_LIGHT_NITS : PZ_LIGHT_CANDELA;
	l.value = value;
	pz_spectrum_init(&l.spectrum, PZ_SPECTRUM_E);
	cr_assert_geq(pz_world_add_light(w, &l, NULL), 0);
}

/* The device world of L with the lights already in w; the extra materials
 * (by name) replace the device's built-in ones. */
static void device_world(struct pz_world *w, const struct pz_lens *L, double sensor_mm, int px)
{
	struct pz_camera c;
	const double wv[1] = { 0.55 };
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	cr_assert_eq(pz_camera_init_lens(&c, PZ_MODEL_DEVICE, L, wv, 1, 0.75 * sensor_mm, &dl),
	             PZ_OK);
	struct pz_sensor s;
	pz_sensor_init(&s, px, px, sensor_mm, sensor_mm, 0.0);
	cr_assert_eq(pz_world_set_camera(w, &c, NULL, &s, NULL, &dl), 0);
	cr_assert_eq(pz_world_commit(w, &dl), 0);
	pz_diag_list_release(&dl);
}

static void add_absorber(struct pz_world *w, const char *name)
{
	struct pz_material m;
	pz_material_init_absorber(&m, name);
	cr_assert_geq(pz_world_add_material(w, &m), 0);
}

/* Both results hold the same image: every layer's X, Y, Z and error, bit for bit. */
static void assert_same_image(const struct pz_render_result *a, const struct pz_render_result *b)
{
	cr_assert_eq(a->nx, b->nx);
	cr_assert_eq(a->ny, b->ny);
	size_t np = (size_t)a->nx * (size_t)a->ny;
	for (int l = 0; l < PZ_RENDER_LAYERS; l++) {
		cr_assert_eq(memcmp(a->xyz[l], b->xyz[l], np * 3 * sizeof(double)), 0,
		             "layer %s differs", pz_render_layer_name(l));
		cr_assert_eq(memcmp(a->err[l], b->err[l], np * sizeof(double)), 0,
		             "error of layer %s differs", pz_render_layer_name(l));
	}
	cr_assert_eq(a->spp_done, b->spp_done);
}

static void render(const struct pz_world *w, bool all, int lt_photons,
                   struct pz_render_result *r)
{
	struct pz_render_opts o;
	pz_render_opts_default(&o);
	o.spp = 4;
	o.threads = 2;
	o.lt_photons = lt_photons;
	o.flux_photons = 64;
	o.all_effects = all;
	cr_assert_eq(pz_render(w, &o, r, NULL), PZ_OK);
}

Test(effects, reflector_has_no_ghost)
{
	struct pz_glass_library *lib = library();
	struct pz_lens *L = read_lens("prescriptions/optiland_hubble_telescope.zmx", lib);
	struct pz_world w;
	cr_assert_eq(pz_world_init(&w, NULL), 0);
	/* a bright sky patch 1 km away, filling the field; black mounts */
	add_light(&w, PZ_LIGHT_RECT, -1e6, 1e4, 3000.0);
	add_absorber(&w, "mount");
	add_absorber(&w, "lens-edge");
	device_world(&w, L, 20.0, 12);
	const struct pz_world_effects *fx = &w.fx;
	cr_assert_eq(fx->n_lens_faces, 0);
	cr_assert_eq(fx->n_area, 1);
	cr_assert_eq(fx->n_delta, 0);
	cr_assert(!fx->ghosts && !fx->split && !fx->scatter && !fx->media);
	char line[600];
	pz_world_effects_report(fx, line, sizeof line);
	cr_assert_str_eq(line, "ghosts skipped: no refracting lens face, ghost light tracing of 1 "
	                       "area light skipped: no ghost, Fresnel splitting skipped: no surface "
	                       "both reflects and refracts, scatter skipped: no scattering surface, "
	                       "media skipped: none in the scene");
	struct pz_render_result skip, all;
	render(&w, false, 2000, &skip);
	render(&w, true, 2000, &all);
	assert_same_image(&skip, &all);
	/* the image is not empty: the sky through the two mirrors */
	double m, se;
	pz_render_region_mean(&skip, PZ_LAYER_DIRECT, 0, 12, 0, 12, &m, &se);
	cr_assert(m > 0.0);
	/* the skipped work: no light chunk, fewer segments; the flux photons
	 * (their streams independent of the image photons) are the same */
	cr_assert_eq(skip.chunks_done, 0);
	cr_assert_gt(all.chunks_done, 0);
	cr_assert_eq(skip.lt_splats, 0);
	cr_assert_eq(all.lt_splats, 0);
	cr_assert_lt(skip.stats.segments, all.stats.segments, "segments %llu, all %llu", (unsigned long long)skip.stats.segments, (unsigned long long)all.stats.segments);
	cr_assert_eq(skip.stats.splits, 0);
	cr_assert_eq(all.stats.splits, 0);
	cr_assert_eq(memcmp(&skip.flux, &all.flux, sizeof skip.flux), 0);
	pz_render_result_release(&skip);
	pz_render_result_release(&all);
	pz_world_release(&w);
	pz_lens_free(L);
	pz_glass_library_free(lib);
}

/* With a point lamp besides the sky, light tracing runs for the lamp; the
 * sky's photons are skipped inside it, the lamp's are the same photons. */
Test(effects, reflector_point_lamp_same_photons)
{
	struct pz_glass_library *lib = library();
	struct pz_lens *L = read_lens("prescriptions/optiland_hubble_telescope.zmx", lib);
	struct pz_world w;
	cr_assert_eq(pz_world_init(&w, NULL), 0);
	add_light(&w, PZ_LIGHT_RECT, -1e6, 1e4, 3000.0);
	add_light(&w, PZ_LIGHT_POINT, -1e6, 0.0, 1e9);
	device_world(&w, L, 20.0, 12);
	cr_assert(!w.fx.ghosts);
	cr_assert(w.fx.scatter);   /* the built-in mounts: Lambert 1 % */
	struct pz_render_result skip, all;
	render(&w, false, 500, &skip);
	render(&w, true, 500, &all);
	assert_same_image(&skip, &all);
	cr_assert_eq(skip.chunks_done, all.chunks_done);
	cr_assert_eq(skip.lt_splats, all.lt_splats);
	cr_assert_lt(skip.stats.segments, all.stats.segments, "segments %llu, all %llu", (unsigned long long)skip.stats.segments, (unsigned long long)all.stats.segments);
	pz_render_result_release(&skip);
	pz_render_result_release(&all);
	pz_world_release(&w);
	pz_lens_free(L);
	pz_glass_library_free(lib);
}

/* R = 0 faces (a fixed material, T = 1): no split, but TIR keeps the ghosts. */
Test(effects, zero_reflectance_plate_keeps_tir_ghosts)
{
	struct pz_lens *L = plate();
	struct pz_world w;
	cr_assert_eq(pz_world_init(&w, NULL), 0);
	add_light(&w, PZ_LIGHT_POINT, -1e5, 0.0, 1e9);
	add_light(&w, PZ_LIGHT_RECT, -1e5, 3e4, 100.0);
	struct pz_material ar;
	pz_material_init_fixed(&ar, "dielectric", 0.0, 1.0);
	cr_assert_geq(pz_world_add_material(&w, &ar), 0);
	add_absorber(&w, "mount");
	add_absorber(&w, "lens-edge");
	device_world(&w, L, 24.0, 10);
	const struct pz_world_effects *fx = &w.fx;
	cr_assert_eq(fx->n_lens_faces, 2);
	cr_assert_eq(fx->n_reflect, 0);
	cr_assert_eq(fx->n_tir, 2);
	cr_assert(fx->ghosts && !fx->split && !fx->scatter);
	char line[600];
	pz_world_effects_report(fx, line, sizeof line);
	cr_assert_str_eq(line, "ghosts (total internal reflection only, at 2 faces), ghost light "
	                       "tracing of 1 area light, Fresnel splitting skipped: no surface both "
	                       "reflects and refracts, scatter skipped: no scattering surface, media "
	                       "skipped: none in the scene");
	struct pz_render_result skip, all;
	render(&w, false, 500, &skip);
	render(&w, true, 500, &all);
	assert_same_image(&skip, &all);
	cr_assert_eq(skip.stats.segments, all.stats.segments);
	cr_assert_eq(all.stats.splits, 0);
	pz_render_result_release(&skip);
	pz_render_result_release(&all);
	pz_world_release(&w);
	pz_lens_free(L);
}

/* The plain plate: Fresnel faces, the built-in edges and stop: every effect. */
Test(effects, fresnel_plate_has_every_effect)
{
	struct pz_lens *L = plate();
	struct pz_world w;
	cr_assert_eq(pz_world_init(&w, NULL), 0);
	add_light(&w, PZ_LIGHT_POINT, -1e5, 0.0, 1e9);
	device_world(&w, L, 24.0, 10);
	const struct pz_world_effects *fx = &w.fx;
	cr_assert_eq(fx->n_lens_faces, 2);
	cr_assert_eq(fx->n_reflect, 2);
	cr_assert_eq(fx->n_tir, 0);
	cr_assert_eq(fx->n_split, 2);   /* the Lambert edge and mount cannot split */
	cr_assert(fx->ghosts && fx->split && fx->scatter && !fx->media);
	cr_assert_gt(fx->n_scatter, 0);
	struct pz_render_result r;
	render(&w, false, 500, &r);
	cr_assert_gt(r.stats.splits, 0);
	pz_render_result_release(&r);
	pz_world_release(&w);
	pz_lens_free(L);
}

/* ---- scene glass by catalogue name ----------------------------------------- */

static const char *const glass_scene =
	"{ \"units\": \"m\","
	"  \"materials\": { \"window\": { \"type\": \"dielectric\", \"glass\": \"%s\" },"
	"                   \"grey\": { \"type\": \"lambert\" } },"
	"  \"objects\": [ { \"name\": \"slab\", \"shape\": \"box\", \"size\": [1, 0.01, 1],"
	"                   \"translate\": [0, 1, 0], \"material\": \"window\" } ],"
	"  \"lights\": [ { \"name\": \"lamp\", \"type\": \"point\", \"position\": [0, 2, 0],"
	"                  \"power\": 100 } ],"
	"  \"camera\": { \"ideal\": { \"focal_length_mm\": 50, \"f_number\": 4 },"
	"                \"position\": [0, 0, 0], \"look_at\": [0, 1, 0] },"
	"  \"sensor\": { \"width_mm\": 36, \"height_mm\": 24, \"pixels\": [6, 4] } }";

static struct pz_scene *read_scene(const char *glass, struct pz_diag_list *dl)
{
	char text[2048];
	snprintf(text, sizeof text, glass_scene, glass);
	struct pz_scene *s = NULL;
	cr_assert_eq(pz_scene_read_buffer(text, strlen(text), "scene.json", &s, dl), PZ_OK);
	cr_assert_eq(pz_scene_load_assets(s, dl), PZ_OK);
	return s;
}

Test(effects, scene_glass_from_the_catalogue)
{
	struct pz_glass_library *lib = library();
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	struct pz_scene *s = read_scene("N-BK7", &dl);
	cr_assert_eq(pz_scene_resolve_glass(s, lib, NULL, 0, &dl), 0);
	long k = pz_scene_find_material(s, "window");
	cr_assert_geq(k, 0);
	cr_assert_not_null(s->materials[k].glass_data);
	struct pz_world w;
	cr_assert_eq(pz_world_from_scene(&w, s, NULL, PZ_MODEL_AUTO, &dl), 0);
	/* SCHOTT.AGF: NM N-BK7 ... nd 1.5168, vd 64.17 */
	double nd = pz_world_material_index(&w, (int)k, PZ_WAVE_D);
	cr_assert(fabs(nd - 1.5168) < 5e-5, "N-BK7 nd %.6f, SCHOTT 1.5168", nd);
	double dn = pz_world_material_index(&w, (int)k, PZ_WAVE_F) -
	            pz_world_material_index(&w, (int)k, PZ_WAVE_C);
	cr_assert(fabs(dn - 0.5168 / 64.17) < 2e-5, "nF - nC %.6f, (nd - 1) / vd %.6f", dn,
	          0.5168 / 64.17);
	/* a dispersive material: one wavelength per path through the ideal lens */
	cr_assert_eq(w.hero_waves, 1);
	/* the index the tracers see on a hit of the slab from outside, and its
	 * Fresnel reflectance at normal incidence */
	struct pz_ns_hit h;
	memset(&h, 0, sizeof h);
	h.object = 0;
	h.side = PZ_NS_FRONT;
	double n1, n2;
	pz_path_indices(&w, &h, PZ_WAVE_D, &n1, &n2);
	cr_assert_eq(n1, 1.0);
	cr_assert_eq(n2, nd);
	const double wi[3] = { 0, 0, -1 }, nrm[3] = { 0, 0, 1 };
	struct pz_split sp;
	pz_material_split(&w.mat[k], wi, nrm, n1, n2, PZ_WAVE_D, &sp);
	double R = (1.5168 - 1.0) / (1.5168 + 1.0);
	R *= R;
	cr_assert(fabs(sp.spec_r - R) < 1e-5, "R %.6f, ((n - 1) / (n + 1))^2 %.6f", sp.spec_r, R);
	cr_assert(fabs(sp.spec_r + sp.spec_t - 1.0) < 1e-12);
	pz_world_release(&w);
	pz_scene_free(s);
	pz_diag_list_release(&dl);
	pz_glass_library_free(lib);
}

Test(effects, scene_glass_not_in_any_catalogue)
{
	struct pz_glass_library *lib = library();
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	struct pz_scene *s = read_scene("N-BK8", &dl);
	pz_diag_list_release(&dl);
	pz_diag_list_init(&dl);
	cr_assert_eq(pz_scene_resolve_glass(s, lib, NULL, 0, &dl), 1);
	cr_assert_eq(dl.n, 1);
	char line[600];
	pz_diag_format(&dl.v[0], line, sizeof line);
	cr_assert_str_eq(line, "scene.json: /materials/window/glass: error: glass 'N-BK8' is not "
	                       "in any loaded catalogue");
	pz_diag_list_release(&dl);
	/* no library at all */
	pz_diag_list_init(&dl);
	cr_assert_eq(pz_scene_resolve_glass(s, NULL, NULL, 0, &dl), 1);
	pz_diag_format(&dl.v[0], line, sizeof line);
	cr_assert_str_eq(line, "scene.json: /materials/window/glass: error: glass 'N-BK8' not "
	                       "found: no glass catalogue loaded");
	pz_diag_list_release(&dl);
	/* not looked up: index 1.5, said */
	pz_diag_list_init(&dl);
	struct pz_world w;
	cr_assert_eq(pz_world_from_scene(&w, s, NULL, PZ_MODEL_AUTO, &dl), 0);
	cr_assert_eq(dl.n_errors, 0);
	cr_assert_eq(pz_world_material_index(&w, (int)pz_scene_find_material(s, "window"), 0.5), 1.5);
	bool said = false;
	for (size_t q = 0; q < dl.n; q++) {
		pz_diag_format(&dl.v[q], line, sizeof line);
		said = said || strcmp(line, "scene.json: warning: material 'window': glass 'N-BK8' was "
		                            "not looked up in a catalogue: index 1.5") == 0;
	}
	cr_assert(said);
	pz_world_release(&w);
	pz_diag_list_release(&dl);
	pz_scene_free(s);
	pz_glass_library_free(lib);
}
/*
** A point lamp 10 000 km away on the axis of the reflector: the light tracer
** enters the device through its first surface, the primary mirror (whose
** disc faces the scene), so the image holds the lamp's luminous flux through
** the primary's annulus, I / d^2 pi (R^2 - r_hole^2) (R 1200 mm, the central
** hole of OBSC 177.8 mm; mirrors of R = 1, the secondary inside the hole's
** shadow), within 2 %.
*/
Test(effects, reflector_point_lamp_flux)
{
	struct pz_glass_library *lib = library();
	struct pz_lens *L = read_lens("prescriptions/optiland_hubble_telescope.zmx", lib);
	struct pz_world w;
	cr_assert_eq(pz_world_init(&w, NULL), 0);
	add_light(&w, PZ_LIGHT_POINT, -1e10, 0.0, 1e9);
	w.light[0].pos[0] = 0.0;
	device_world(&w, L, 20.0, 16);
	struct pz_render_opts o;
	pz_render_opts_default(&o);
	o.spp = 1;
	o.threads = 2;
	o.lt_photons = 50000;
	o.flux_photons = 16;
	struct pz_render_result r;
	cr_assert_eq(pz_render(&w, &o, &r, NULL), PZ_OK);
	double pa = pz_sensor_pixel_area(&w.sensor) * 1e-6, lm = 0.0;
	for (size_t p = 0; p < (size_t)r.nx * (size_t)r.ny; p++)
		lm += r.xyz[PZ_LAYER_DIRECT][3 * p + 1] * pa;
	double d = (1e10 + 4910.01016) * 1e-3, R = 1.2, h = 0.17780035;
	double want = 1e9 / (d * d) * M_PI * (R * R - h * h);
	cr_log_info("reflector: %.6g lm on the sensor, I / d^2 A = %.6g lm", lm, want);
	cr_assert(fabs(lm / want - 1.0) < 0.02, "%.6g lm, I A / d^2 = %.6g lm", lm, want);
	pz_render_result_release(&r);
	pz_world_release(&w);
	pz_lens_free(L);
	pz_glass_library_free(lib);
}
