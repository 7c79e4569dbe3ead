/*
** The world a render traces (world.h).
*/
#include "world.h"
#include "lensmedia.h"
#include "light_ies.h"
#include "volume_path.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "../core/alloc.h"
#include "../fit/ideal.h"
#include "../fit/refocus.h"
#include "../io/ies.h"
#include "../io/scene.h"
#include "../lens/glass.h"
#include "../core/vec.h"
#include "../seq/paraxial.h"

int pz_world_init(struct pz_world *w, struct pz_diag_list *dl)
{
	memset(w, 0, sizeof *w);
	w->sensor_object = -1;
	w->sensor_face = -1;
	w->max_depth = 8;
	w->rr_depth = 3;
	w->n_waves = 32;
	w->wave_lo = PZ_SPECTRUM_MIN_UM;
	w->wave_hi = PZ_SPECTRUM_MAX_UM;
	w->split_depth = 2;
	w->hero_waves = 1;
	w->fill_medium = -1;
	pz_world_effects_all(&w->fx);
	pz_ns_frame_identity(&w->place);
	w->sc = pz_ns_scene_new(0, dl);
	return w->sc ? 0 : -1;
}

void pz_world_release(struct pz_world *w)
{
	if (w->sc)
		pz_ns_scene_free(w->sc);
	for (int i = 0; i < w->n_light; i++)
		pz_light_release(&w->light[i]);
	pz_free(w->light);
	pz_free(w->mat);
	pz_free(w->mat_index);
	pz_free(w->mat_glass);
	pz_free(w->light_cdf);
	pz_free(w->obj_light);
	pz_free(w->obj_scene);
	if (w->cam.prepared || w->cam.spec)
		pz_camera_release(&w->cam);
	if (w->has_device)
		pz_device_release(&w->dev);
	if (w->mount)
		pz_mount_free(w->mount);
	if (w->lens)
		pz_lens_free(w->lens);
	for (int i = 0; i < w->n_owned; i++)
		pz_ies_free(w->owned[i]);
	pz_free(w->owned);
	for (int i = 0; i < w->n_bufs; i++)
		pz_free(w->bufs[i]);
	pz_free(w->bufs);
	pz_free(w->media);
	pz_free(w->obj_medium);
	pz_free(w->medium_method);
	pz_free(w->medium_size);
	memset(w, 0, sizeof *w);
}

int pz_world_add_medium(struct pz_world *w, const struct pz_pmedium *m)
{
	size_t cap = (size_t)w->cap_media;
	if (pz_grow((void **)&w->media, &cap, (size_t)w->n_media + 1, sizeof *w->media))
		return -1;
	w->cap_media = (int)cap;
	w->media[w->n_media] = *m;
	return w->n_media++;
}

void pz_world_set_fill_medium(struct pz_world *w, int medium)
{
	w->fill_medium = medium >= 0 && medium < w->n_media ? medium : -1;
}

int pz_world_set_object_medium(struct pz_world *w, int obj, int medium)
{
	if (obj < 0 || medium < -1 || medium >= w->n_media)
		return -1;
	if (obj >= w->n_obj_medium) {
		int *a = pz_realloc(w->obj_medium, (size_t)(obj + 1) * sizeof *a);
		if (!a)
			return -1;
		for (int i = w->n_obj_medium; i <= obj; i++)
			a[i] = -1;
		w->obj_medium = a;
		w->n_obj_medium = obj + 1;
	}
	w->obj_medium[obj] = medium;
	return 0;
}

int pz_world_object_medium(const struct pz_world *w, int obj)
{
	return obj >= 0 && obj < w->n_obj_medium ? w->obj_medium[obj] : -1;
}

/* Both per-medium arrays at n_media entries (new ones 0). */
static int medium_arrays(struct pz_world *w)
{
	size_t n = (size_t)w->n_media;
	int *m = pz_realloc(w->medium_method, n * sizeof *m);
	if (!m)
		return -1;
	w->medium_method = m;
	double *z = pz_realloc(w->medium_size, n * sizeof *z);
	if (!z)
		return -1;
	for (int k = w->n_medium_arrays; k < w->n_media; k++) {
		m[k] = PZ_PMEDIUM_PATH;
		z[k] = 0.0;
	}
	w->medium_size = z;
	w->n_medium_arrays = w->n_media;
	return 0;
}

int pz_world_set_medium_size(struct pz_world *w, int k, double size_mm)
{
	if (k < 0 || k >= w->n_media || medium_arrays(w))
		return -1;
	w->medium_size[k] = size_mm > 0.0 && isfinite(size_mm) ? size_mm : 0.0;
	return 0;
}

int pz_world_choose_methods(struct pz_world *w)
{
	if (w->n_media == 0)
		return 0;
	if (medium_arrays(w))
		return -1;
	for (int k = 0; k < w->n_media; k++)
		w->medium_method[k] = (int)pz_vol_choose(&w->media[k], 0.55, w->medium_size[k], NULL, 0);
	return 0;
}

bool pz_world_medium_dense(const struct pz_world *w, int k)
{
	return w->medium_method && k >= 0 && k < w->n_medium_arrays &&
	       w->medium_method[k] == PZ_PMEDIUM_DIFFUSION;
}

void pz_world_medium_report(const struct pz_world *w, int k, char *buf, size_t n)
{
	char why[240];
	double size = w->medium_size && k < w->n_medium_arrays ? w->medium_size[k] : 0.0;
	pz_vol_choose(&w->media[k], 0.55, size, why, sizeof why);
	char place[80];
	snprintf(buf, n, "medium '%s' (%s): %s", w->media[k].name,
	         pz_world_medium_place(w, k, place, sizeof place), why);
}

int pz_world_add_material(struct pz_world *w, const struct pz_material *m)
{
	size_t cap = (size_t)w->cap_mat, cap2 = cap;
	if (pz_grow((void **)&w->mat, &cap, (size_t)w->n_mat + 1, sizeof *w->mat) ||
	    pz_grow((void **)&w->mat_index, &cap2, (size_t)w->n_mat + 1, sizeof *w->mat_index))
		return -1;
	w->cap_mat = (int)(cap < cap2 ? cap : cap2);
	size_t cap3 = (size_t)w->cap_mat_glass;
	if (pz_grow((void **)&w->mat_glass, &cap3, (size_t)w->n_mat + 1, sizeof *w->mat_glass))
		return -1;
	w->cap_mat_glass = (int)cap3;
	w->mat[w->n_mat] = *m;
	w->mat_index[w->n_mat] = 1.0;
	w->mat_glass[w->n_mat] = NULL;
	return w->n_mat++;
}

int pz_world_set_material_glass(struct pz_world *w, int k, const struct pz_glass *g)
{
	if (k < 0 || k >= w->n_mat)
		return -1;
	w->mat_glass[k] = g;
	if (g)
		w->mat_index[k] = pz_world_material_index(w, k, PZ_WAVE_D);
	return 0;
}

double pz_world_material_index(const struct pz_world *w, int k, double wave_um)
{
	if (k < 0 || k >= w->n_mat)
		return 1.0;
	const struct pz_glass *g = w->mat_glass ? w->mat_glass[k] : NULL;
	if (!g)
		return w->mat_index[k];
	/* the catalogue as listed (relative to air at Tref, 1 atm); where the
	 * formula is undefined (NaN), its nd */
	double n = pz_glass_index_raw(g, wave_um, NULL);
	return isfinite(n) && n > 0.0 ? n : g->nd;
}

/* Record what object id is: a scene object (and the light it is) or not. */
static int map_object(struct pz_world *w, int id, bool scene, int light)
{
	if (id < 0)
		return -1;
	if (id >= w->n_obj_map) {
		int n = id + 1;
		int *a = pz_realloc(w->obj_light, (size_t)n * sizeof *a);
		if (!a)
			return -1;
		w->obj_light = a;
		int *b = pz_realloc(w->obj_scene, (size_t)n * sizeof *b);
		if (!b)
			return -1;
		w->obj_scene = b;
		for (int i = w->n_obj_map; i < n; i++) {
			w->obj_light[i] = -1;
			w->obj_scene[i] = 0;
		}
		w->n_obj_map = n;
	}
	w->obj_scene[id] = scene;
	w->obj_light[id] = light;
	return id;
}

int pz_world_add_mesh(struct pz_world *w, const char *name, const double *v, size_t nv,
                      const unsigned *tri, size_t nt, int material, int emit)
{
	int id = pz_ns_add_object(w->sc, name, PZ_NS_MESH, material, -1);
	if (id < 0)
		return -1;
	struct pz_ns_frame fr;
	pz_ns_frame_identity(&fr);
	if (nt > 0 && pz_ns_add_mesh(w->sc, id, &fr, v, nv, tri, nt) < 0)
		return -1;
	return map_object(w, id, true, emit);
}

/* The absorbing "lamp" material emitters are made of. */
static int black_material(struct pz_world *w)
{
	for (int i = 0; i < w->n_mat; i++)
		if (w->mat[i].kind == PZ_MAT_ABSORBER && strcmp(w->mat[i].name, "lamp") == 0)
			return i;
	struct pz_material m;
	pz_material_init_absorber(&m, "lamp");
	return pz_world_add_material(w, &m);
}

int pz_world_add_light(struct pz_world *w, const struct pz_light *l, struct pz_diag_list *dl)
{
	size_t cap = (size_t)w->cap_light;
	if (pz_grow((void **)&w->light, &cap, (size_t)w->n_light + 1, sizeof *w->light))
		return -1;
	w->cap_light = (int)cap;
	struct pz_light *L = &w->light[w->n_light];
	*L = *l;
	L->tri_cdf = NULL;   /* the tables are the copy's own (pz_light_prepare) */
	L->pick_cd = NULL;
	char why[160];
	if (pz_light_prepare(L, why, sizeof why)) {
		pz_diag_add(dl, PZ_ERROR, PZ_ERR_RANGE, "<memory>", 0, 0, "%s", why);
		return -1;
	}
	int idx = w->n_light++;
	if (L->kind == PZ_LIGHT_RECT) {
		/* a quad of the lamp's black material, so backward rays can hit it */
		double v[12];
		double hx = 0.5 * L->width_mm, hy = 0.5 * L->height_mm;
		const double sx[4] = { -1, 1, 1, -1 }, sy[4] = { -1, -1, 1, 1 };
		for (int k = 0; k < 4; k++)
			for (int c = 0; c < 3; c++)
				v[3 * k + c] = L->pos[c] + sx[k] * hx * L->rot[3 * c] + sy[k] * hy * L->rot[3 * c + 1];
		const unsigned tri[6] = { 0, 1, 2, 0, 2, 3 };
		int mat = black_material(w);
		if (mat < 0 || pz_world_add_mesh(w, L->name, v, 4, tri, 2, mat, idx) < 0)
			return -1;
	}
	return idx;
}

static int device_material(void *ud, const char *name)
{
	struct pz_world *w = ud;
	for (int i = 0; i < w->n_mat; i++)
		if (strcmp(w->mat[i].name, name) == 0)
			return i;
	struct pz_material m;
	if (pz_material_init_named(&m, name))
		return -1;
	return pz_world_add_material(w, &m);
}

int pz_world_set_camera(struct pz_world *w, struct pz_camera *c, const struct pz_ns_frame *place,
                        const struct pz_sensor *s, const struct pz_mount *m,
                        struct pz_diag_list *dl)
{
	w->cam = *c;
	memset(c, 0, sizeof *c);
	w->model = w->cam.model;
	if (place)
		w->place = *place;
	w->sensor = *s;
	w->sensor.z = w->cam.sensor_z;
	if (w->model != PZ_MODEL_DEVICE)
		return 0;
	if (pz_device_build(&w->dev, w->cam.spec, m, dl))
		return -1;
	w->has_device = true;
	int n0 = pz_ns_object_count(w->sc);
	if (pz_device_add_to_scene(&w->dev, w->sc, &w->place, device_material, w, dl))
		return -1;
	/* after the device is placed: the front disc in world coordinates (its
	 * frame composes the device's placement, set by pz_device_add_to_scene) */
	w->front_ok = pz_device_front_disc(&w->dev, &w->front) == 0;
	if (w->front_ok && w->front.face >= 0 && w->front.face < w->dev.n_face &&
	    w->dev.face[w->front.face].mirror) {
		/* the disc's axis points toward the image, i.e. after the surface: for a
		 * first surface that is a mirror (a reflector) that is back toward the
		 * scene; the light tracer wants the direction light arrives in */
		double t = w->front.zmin;
		for (int k = 0; k < 3; k++)
			w->front.axis[k] = -w->front.axis[k];
		w->front.zmin = -w->front.zmax;
		w->front.zmax = -t;
	}
	if (w->front_ok) {
		/* e1 = axis x t (t the x or y axis, whichever is farther from it), e2 = axis x e1 */
		const double *a = w->front.axis;
		double t[3] = { fabs(a[0]) < 0.9 ? 1.0 : 0.0, fabs(a[0]) < 0.9 ? 0.0 : 1.0, 0.0 };
		double *e1 = w->front_e1, *e2 = w->front_e2;
		e1[0] = a[1] * t[2] - a[2] * t[1];
		e1[1] = a[2] * t[0] - a[0] * t[2];
		e1[2] = a[0] * t[1] - a[1] * t[0];
		double n = sqrt(e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2]);
		for (int k = 0; k < 3; k++)
			e1[k] /= n;
		e2[0] = a[1] * e1[2] - a[2] * e1[1];
		e2[1] = a[2] * e1[0] - a[0] * e1[2];
		e2[2] = a[0] * e1[1] - a[1] * e1[0];
	}
	int n1 = pz_ns_object_count(w->sc);
	for (int i = n0; i < n1; i++)
		if (map_object(w, i, false, -1) < 0)
			return -1;
	/* the sensor plate: an absorber at the image plane, normal +z */
	int mat = black_material(w);
	int id = pz_ns_add_object(w->sc, "sensor", PZ_NS_HOUSING, mat, -1);
	struct pz_ns_frame fr = w->place;
	if (id < 0 || map_object(w, id, false, -1) < 0)
		return -1;
	w->sensor_face = pz_ns_add_rect(w->sc, id, &fr, w->sensor.z, -0.5 * w->sensor.width,
	                                0.5 * w->sensor.width, 0.5 * w->sensor.height);
	if (w->sensor_face < 0)
		return -1;
	w->sensor_object = id;
	const double z[3] = { 0, 0, 1 };
	pz_ns_frame_dir_to_world(&w->place, z, w->sensor_normal);
	return 0;
}

/* ---- the effects a device run traces ----------------------------------------- */

void pz_world_effects_all(struct pz_world_effects *fx)
{
	memset(fx, 0, sizeof *fx);
	fx->ghosts = fx->split = fx->scatter = fx->media = true;
}

/* Whether the two sides of optical face f have different indices anywhere in
 * the sampled spectrum (17 wavelengths from lo to hi: two dispersion curves
 * that agree at all of them are the same glass); an unknown index counts as
 * a step. */
static bool index_step(const struct pz_device *d, int f, double lo, double hi)
{
	for (int k = 0; k <= 16; k++) {
		double wv = lo + (hi - lo) * k / 16.0;
		double a = pz_device_index(d, f, PZ_NS_FRONT, wv), b = pz_device_index(d, f, PZ_NS_BACK, wv);
		if (!(a == b))
			return true;
	}
	return false;
}

/*
** What one material can do on a device object, by the rules the tracers
** apply (path.c, lighttrace.c): step says whether the indices on its two
** sides differ (always false off the optical faces: pz_path_indices gives
** 1 | 1 there). Conservative: "can" wherever a case is not ruled out.
**   partial: reflects part of the light specularly at some incidence;
**   tir:     reflects by total internal reflection (specular, fixed);
**   split:   pz_material_split can give both a reflected and a refracted part;
**   scatter: scatters diffusely.
*/
static void material_can(const struct pz_material *m, bool step, bool *partial, bool *tir,
                         bool *split, bool *scatter)
{
	*partial = *tir = *split = *scatter = false;
	switch (m->kind) {
	case PZ_MAT_DIELECTRIC:
		*partial = *tir = *split = step;
		break;
	case PZ_MAT_FIXED:
		*partial = m->r > 0.0;
		*tir = step && m->r + m->t > 0.0;
		*split = m->r > 0.0 && m->t > 0.0;
		break;
	case PZ_MAT_COATED:
		/* a thin film reflects even between equal indices */
		*partial = *split = true;
		*tir = step;
		break;
	case PZ_MAT_MIRROR:
		*partial = m->r > 0.0;
		break;
	case PZ_MAT_LAMBERT:
		*scatter = m->r > 0.0 || m->t > 0.0;
		break;
	case PZ_MAT_ABG:
		*partial = m->r > 0.0;
		*scatter = m->r > 0.0 && m->abg_a > 0.0;
		break;
	default:
		break;
	}
}

void pz_world_effects_find(const struct pz_world *w, struct pz_world_effects *fx)
{
	pz_world_effects_all(fx);
	for (int i = 0; i < w->n_light; i++) {
		enum pz_light_kind k = w->light[i].kind;
		if (k == PZ_LIGHT_POINT || k == PZ_LIGHT_SPOT || k == PZ_LIGHT_GONIO)
			fx->n_delta++;
		else
			fx->n_area++;
	}
	fx->n_media = w->n_media;
	fx->media = w->n_media > 0;
	if (w->model != PZ_MODEL_DEVICE || !w->has_device)
		return;
	int n_obj = pz_ns_object_count(w->sc);
	for (int i = 0; i < n_obj && i < w->n_obj_map; i++) {
		if (w->obj_scene[i] || i == w->sensor_object)
			continue;
		const struct pz_ns_object *ob = pz_ns_object_get(w->sc, i);
		if (!ob || ob->material < 0 || ob->material >= w->n_mat)
			continue;
		bool lens = ob->kind == PZ_NS_LENS_SURFACE;
		int f = lens ? pz_device_face_of_object(&w->dev, i) : -1;
		bool step = f >= 0 && index_step(&w->dev, f, w->wave_lo, w->wave_hi);
		bool partial, tir, split, scatter;
		material_can(&w->mat[ob->material], step, &partial, &tir, &split, &scatter);
		if (lens) {
			fx->n_lens_faces++;
			if (partial)
				fx->n_reflect++;
			else if (tir)
				fx->n_tir++;
		}
		fx->n_split += split;
		fx->n_scatter += scatter;
	}
	fx->ghosts = fx->n_reflect + fx->n_tir > 0;
	fx->split = fx->n_split > 0;
	fx->scatter = fx->n_scatter > 0;
}

static void cat(char *buf, size_t n, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static void cat(char *buf, size_t n, const char *fmt, ...)
{
	size_t used = strlen(buf);
	if (used + 1 >= n)
		return;
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(buf + used, n - used, fmt, ap);
	va_end(ap);
}

static const char *plural(int k)
{
	return k == 1 ? "" : "s";
}

void pz_world_effects_report(const struct pz_world_effects *fx, char *buf, size_t n)
{
	if (n == 0)
		return;
	buf[0] = '\0';
	if (fx->ghosts && fx->n_reflect > 0)
		cat(buf, n, "ghosts (%d reflecting face%s)", fx->n_reflect, plural(fx->n_reflect));
	else if (fx->ghosts && fx->n_tir > 0)
		cat(buf, n, "ghosts (total internal reflection only, at %d face%s)", fx->n_tir,
		    plural(fx->n_tir));
	else if (fx->ghosts)
		cat(buf, n, "ghosts");
	else
		cat(buf, n, "ghosts skipped: %s", fx->n_lens_faces ? "no lens face reflects"
		                                                   : "no refracting lens face");
	if (fx->n_area > 0)
		cat(buf, n, ", ghost light tracing of %d area light%s%s", fx->n_area, plural(fx->n_area),
		    fx->ghosts ? "" : " skipped: no ghost");
	if (fx->split && fx->n_split > 0)
		cat(buf, n, ", Fresnel splitting (%d surface%s)", fx->n_split, plural(fx->n_split));
	else if (!fx->split)
		cat(buf, n, ", Fresnel splitting skipped: no surface both reflects and refracts");
	if (fx->scatter && fx->n_scatter > 0)
		cat(buf, n, ", scatter (%d scattering part%s)", fx->n_scatter, plural(fx->n_scatter));
	else if (!fx->scatter)
		cat(buf, n, ", scatter skipped: no scattering surface");
	if (fx->media)
		cat(buf, n, ", media (%d)", fx->n_media);
	else
		cat(buf, n, ", media skipped: none in the scene");
}

int pz_world_commit(struct pz_world *w, struct pz_diag_list *dl)
{
	if (pz_ns_scene_commit(w->sc, dl))
		return -1;
	pz_world_effects_find(w, &w->fx);
	if (w->n_light > 0) {
		w->light_cdf = pz_malloc((size_t)w->n_light * sizeof *w->light_cdf);
		if (!w->light_cdf)
			return -1;
		double s = 0.0;
		for (int i = 0; i < w->n_light; i++) {
			s += w->light[i].phi_v > 0.0 ? w->light[i].phi_v : 0.0;
			w->light_cdf[i] = s;
		}
		for (int i = 0; i < w->n_light; i++)
			w->light_cdf[i] = s > 0.0 ? w->light_cdf[i] / s : (i + 1.0) / w->n_light;
		w->delta_share = 0.0;
		for (int i = 0; i < w->n_light; i++)
			if (pz_light_is_delta(&w->light[i]))
				w->delta_share += pz_world_light_prob(w, i);
	}
	return 0;
}

int pz_world_pick_light(const struct pz_world *w, double u, double *prob)
{
	if (w->n_light == 0)
		return -1;
	int lo = 0, hi = w->n_light - 1;
	while (lo < hi) {
		int mid = (lo + hi) / 2;
		if (u < w->light_cdf[mid])
			hi = mid;
		else
			lo = mid + 1;
	}
	*prob = pz_world_light_prob(w, lo);
	return *prob > 0.0 ? lo : -1;
}

double pz_world_light_prob(const struct pz_world *w, int i)
{
	return w->light_cdf[i] - (i > 0 ? w->light_cdf[i - 1] : 0.0);
}

/* Lights up to which pz_world_pick_light_at weighs every delta light at the
 * point (beyond: the flux pick). */
#define PICK_AT_MAX 64

int pz_world_pick_light_at(const struct pz_world *w, const double x[3], const double n[3],
                           double u, double *prob)
{
	if (w->n_light == 0 || w->n_light > PICK_AT_MAX)
		return pz_world_pick_light(w, u, prob);
	double e[PICK_AT_MAX], E;
	/* The estimate is unbiased as long as every lamp that can light x has a
	 * probability > 0 there; the weights need not be exact, the nearer to
	 * proportional the lower the noise. Point and spot lights weigh their
	 * exact illuminance (pz_light_pick_weight), 0 only where they give x
	 * nothing (outside a spot's cone); an IES lamp its pick table's upper
	 * estimate, which the table's floor (1e-3 of the peak) keeps > 0 in every
	 * direction, lit or not. The cosine makes a weight 0 only behind the face,
	 * where a face that does not transmit (n given) gets nothing from the
	 * lamp either. So no defensive share is needed: a table value below the
	 * exact intensity (a peak between its lattice points) costs noise, not
	 * bias. */
	E = pz_light_pick_weights(w->light, w->n_light, x, n, e);
	if (!(E > 0.0))
		return pz_world_pick_light(w, u, prob);
	double c = 0.0, p = 0.0, DE = w->delta_share / E;
	int last = -1;
	for (int i = 0; i < w->n_light; i++) {
		double pi = pz_light_is_delta(&w->light[i]) ? DE * e[i] : pz_world_light_prob(w, i);
		if (!(pi > 0.0))
			continue;
		last = i;
		p = pi;
		c += pi;
		if (u < c)
			break;
	}
	*prob = p;
	return last;
}

void pz_world_to_world(const struct pz_world *w, const double p[3], const double d[3],
                       double wp[3], double wd[3])
{
	pz_ns_frame_point_to_world(&w->place, p, wp);
	pz_ns_frame_dir_to_world(&w->place, d, wd);
}

void pz_world_to_device(const struct pz_world *w, const double wp[3], const double wd[3],
                        double p[3], double d[3])
{
	pz_ns_frame_point_to_local(&w->place, wp, p);
	pz_mat3_tvec(w->place.rot, wd, d);   /* rot is orthonormal: R^-1 = R^T */
}

/* ---- from a scene file ------------------------------------------------------ */

enum pz_model pz_world_auto_model(const struct pz_scene *s, const struct pz_lens *lens)
{
	if (s->camera.model != PZ_LENSMODEL_AUTO)
		return (enum pz_model)s->camera.model;
	if (!lens)
		return PZ_MODEL_IDEAL;
	if (s->camera.mount_path)
		return PZ_MODEL_DEVICE;
	if (pz_scene_has_lens_media(s))   /* a medium in a lens element: only the device has one */
		return PZ_MODEL_DEVICE;
	for (int i = 0; i < lens->n_surf; i++)
		if (lens->surf[i].coating && lens->surf[i].coating[0])
			return PZ_MODEL_DEVICE;
	return PZ_MODEL_LENS;
}

static void scene_material(const struct pz_scene_material *sm, struct pz_material *m,
                           double *n_far)
{
	*n_far = 1.0;
	switch (sm->kind) {
	case PZ_SMAT_LAMBERT:
		pz_material_init_lambert(m, sm->name, sm->r, sm->t);
		break;
	case PZ_SMAT_MIRROR:
		pz_material_init_mirror(m, sm->name, sm->r);
		break;
	case PZ_SMAT_DIELECTRIC:
		pz_material_init_dielectric(m, sm->name);
		/* a named glass: its index at each wavelength (the caller sets it) */
		*n_far = sm->n > 0.0 ? sm->n : 1.5;
		break;
	case PZ_SMAT_FIXED:
		pz_material_init_fixed(m, sm->name, sm->r, sm->t);
		*n_far = sm->n > 0.0 ? sm->n : 1.0;   /* a thin sheet unless an index is given */
		break;
	case PZ_SMAT_COATING:
		pz_material_init_coated(m, sm->name, sm->n_layer, sm->design_um);
		*n_far = sm->n > 0.0 ? sm->n : 1.5;
		break;
	case PZ_SMAT_ABG:
		pz_material_init_abg(m, sm->name, sm->abg_a, sm->abg_b, sm->abg_g, sm->r);
		break;
	default:
		pz_material_init_absorber(m, sm->name);
		break;
	}
}

static int add_owned(struct pz_world *w, void *p)
{
	size_t cap = (size_t)w->cap_owned;
	if (pz_grow((void **)&w->owned, &cap, (size_t)w->n_owned + 1, sizeof *w->owned))
		return -1;
	w->cap_owned = (int)cap;
	w->owned[w->n_owned++] = p;
	return 0;
}

static int scene_light(struct pz_world *w, const struct pz_scene *s, size_t k,
                       struct pz_diag_list *dl)
{
	const struct pz_scene_light *sl = &s->lights[k];
	static const enum pz_light_kind kinds[] = { PZ_LIGHT_POINT, PZ_LIGHT_SPOT, PZ_LIGHT_RECT,
	                                            PZ_LIGHT_MESH, PZ_LIGHT_GONIO };
	struct pz_light l;
	pz_light_init(&l, kinds[sl->kind], sl->name);
	memcpy(l.pos, sl->pos, sizeof l.pos);
	char ptr[64];
	snprintf(ptr, sizeof ptr, "%s: /lights/%zu", s->name, k);
	memcpy(l.rot, sl->rot, sizeof l.rot);   /* the scene gives the light's frame */
	if (sl->spectrum == PZ_SPEC_BLACKBODY)
		pz_spectrum_init_blackbody(&l.spectrum, sl->temperature_k);
	else if (pz_spectrum_init_named(&l.spectrum, sl->spectrum_name))
		pz_spectrum_init(&l.spectrum, PZ_SPECTRUM_D65);
	switch (sl->photometry) {
	case PZ_PHOT_FLUX_LM: l.unit = PZ_LIGHT_LUMENS; break;
	case PZ_PHOT_INTENSITY_CD: l.unit = PZ_LIGHT_CANDELA; break;
	case PZ_PHOT_LUMINANCE: l.unit = PZ_LIGHT_NITS; break;
	case PZ_PHOT_IES_FILE: l.unit = PZ_LIGHT_TABLE; break;
	}
	l.value = sl->value;
	l.cos_inner = cos(sl->inner_deg * M_PI / 180.0);
	l.cos_outer = cos(sl->outer_deg * M_PI / 180.0);
	l.width_mm = sl->size[0];
	l.height_mm = sl->size[1];
	l.two_sided = sl->two_sided;
	if (sl->kind == PZ_SLIGHT_MESH) {
		/* the object's triangles as v0 v1 v2 triples */
		const struct pz_mesh *me = &s->objects[sl->object].mesh;
		double *tri = pz_malloc(me->n_tri * 9 * sizeof *tri);
		size_t cap = (size_t)w->cap_bufs;
		if (!tri || pz_grow((void **)&w->bufs, &cap, (size_t)w->n_bufs + 1, sizeof *w->bufs)) {
			pz_free(tri);
			return -1;
		}
		w->cap_bufs = (int)cap;
		w->bufs[w->n_bufs++] = tri;
		for (size_t t = 0; t < me->n_tri; t++)
			for (int c = 0; c < 3; c++)
				memcpy(tri + 9 * t + 3 * c, me->v + 3 * me->tri[3 * t + c], 3 * sizeof *tri);
		l.tri = tri;
		l.n_tri = me->n_tri;
	}
	if (sl->kind == PZ_SLIGHT_IES) {
		struct pz_ies *ies;
		if (pz_ies_read_file(sl->ies_path, &ies, dl) != PZ_OK)
			return -1;
		if (add_owned(w, ies)) {
			pz_ies_free(ies);
			return -1;
		}
		pz_light_gonio_from_ies(&l.gonio, ies);
		l.gonio_scale = sl->ies_multiplier > 0.0 ? sl->ies_multiplier : 1.0;
	}
	int idx = pz_world_add_light(w, &l, dl);
	if (idx < 0) {
		pz_diag_add(dl, PZ_ERROR, PZ_ERR_RANGE, ptr, 0, 0, "light '%s' cannot be used",
		            sl->name);
		return -1;
	}
	if (sl->kind == PZ_SLIGHT_MESH)
		map_object(w, (int)sl->object, true, idx);
	return 0;
}

/* The scene's media: checked, added, placed (the scene or inside an object). */
static int scene_media(struct pz_world *w, const struct pz_scene *s, struct pz_diag_list *dl)
{
	for (size_t i = 0; i < s->n_media; i++) {
		const struct pz_scene_medium *sm = &s->media[i];
		char ptr[300], why[200];
		snprintf(ptr, sizeof ptr, "%s: /media/%zu", s->name, i);
		struct pz_pmedium m;
		pz_pmedium_init(&m, sm->name, sm->extinction_mm, sm->albedo, sm->g);
		m.method = sm->method == PZ_SMED_PATH ? PZ_PMEDIUM_PATH
		         : sm->method == PZ_SMED_DIFFUSION ? PZ_PMEDIUM_DIFFUSION : PZ_PMEDIUM_AUTO;
		int bad = 0;
		if (sm->has_ext_t)
			bad |= pz_pmedium_set_table(&m, PZ_PMEDIUM_SIGMA_T, sm->n_wave, sm->wave_um,
			                            sm->ext_t, why, sizeof why);
		if (sm->has_albedo_t)
			bad |= pz_pmedium_set_table(&m, PZ_PMEDIUM_ALBEDO, sm->n_wave, sm->wave_um,
			                            sm->albedo_t, why, sizeof why);
		if (sm->has_g_t)
			bad |= pz_pmedium_set_table(&m, PZ_PMEDIUM_G, sm->n_wave, sm->wave_um, sm->g_t,
			                            why, sizeof why);
		if (bad || pz_pmedium_check(&m, why, sizeof why)) {
			pz_diag_add(dl, PZ_ERROR, PZ_ERR_RANGE, ptr, 0, 0, "%s", why);
			return -1;
		}
		int k = pz_world_add_medium(w, &m);
		if (k < 0)
			return -1;
		/* its size for the choice: the smallest extent of the object it fills (a
		 * slab's thickness bounds the dense estimator's jumps), or the largest
		 * of the box of every object for a medium filling the scene */
		double lo[3] = { INFINITY, INFINITY, INFINITY }, hi[3] = { -INFINITY, -INFINITY, -INFINITY };
		for (size_t o = 0; o < s->n_objects; o++) {
			if (sm->object >= 0 && (size_t)sm->object != o)
				continue;
			const struct pz_mesh *me = &s->objects[o].mesh;
			for (size_t v = 0; v < me->n_v; v++)
				for (int c = 0; c < 3; c++) {
					lo[c] = fmin(lo[c], me->v[3 * v + c]);
					hi[c] = fmax(hi[c], me->v[3 * v + c]);
				}
		}
		double size = sm->object >= 0 ? fmin(hi[0] - lo[0], fmin(hi[1] - lo[1], hi[2] - lo[2]))
		                              : fmax(hi[0] - lo[0], fmax(hi[1] - lo[1], hi[2] - lo[2]));
		if (pz_world_set_medium_size(w, k, size))
			return -1;
		if (sm->object == -1)
			pz_world_set_fill_medium(w, k);
		else if (sm->object >= 0 && pz_world_set_object_medium(w, (int)sm->object, k))
			return -1;
		/* a medium given per wavelength: one wavelength per path */
		if (sm->n_wave > 0 && (sm->has_ext_t || sm->has_albedo_t || sm->has_g_t))
			w->spectral_media = true;
	}
	return 0;
}

/* The ideal lens of a prescription: its fitted model, in the device frame. */
static int ideal_of_lens(const struct pz_lens *lens, struct pz_ideal_lens *il,
                         struct pz_diag_list *dl)
{
	struct pz_ideal m;
	struct pz_ideal_opts o;
	pz_ideal_opts_default(&o);
	if (pz_ideal_fit(lens, &o, &m, dl) != PZ_OK)
		return -1;
	double u = pz_unit_mm(lens->unit);
	struct pz_trace_sys sys;
	if (pz_trace_sys_init(&sys, lens, dl)) {
		pz_ideal_release(&m);
		return -1;
	}
	double z_img = sys.org[lens->n_surf - 1][2] * u;
	pz_trace_sys_release(&sys);
	memset(il, 0, sizeof *il);
	il->f = m.efl * u;
	il->z_p = m.p1 * u;
	il->z_pp = z_img + m.p2 * u;
	il->z_ep = m.epl * u;
	il->r_ep = 0.5 * m.epd * u;
	il->z_xp = z_img + m.xpl * u;
	il->r_xp = 0.5 * fabs(m.xpd) * u;
	il->transmission = 1.0;
	il->map = m.basis == PZ_IDEAL_THETA ? PZ_MAP_POLY_THETA :
	          m.basis == PZ_IDEAL_TAN ? PZ_MAP_POLY_TAN : PZ_MAP_TAN;
	il->n_coef = m.order < 10 ? m.order : 10;
	for (int k = 0; k < il->n_coef; k++)
		il->coef[k] = m.coef[(size_t)m.primary * (size_t)m.order + (size_t)k];
	pz_ideal_release(&m);
	return 0;
}

/* Scale lens's aperture (ENPD or FNUM) and its stop's semi-diameter to the
 * image-space f-number fno at infinity. */
static int stop_down(struct pz_lens *L, double fno, const char *file, struct pz_diag_list *dl)
{
	struct pz_paraxial par;
	struct pz_paraxial_opts po;
	pz_paraxial_opts_default(&po);
	if (pz_paraxial_compute(L, L->primary, &po, &par, dl) != PZ_OK)
		return -1;
	double now = par.fno;
	pz_paraxial_release(&par);
	if (!(now > 0.0) || (L->aper_type != PZ_APERTURE_ENPD && L->aper_type != PZ_APERTURE_FNUM)) {
		pz_diag_add(dl, PZ_ERROR, PZ_ERR_ARG, file, 0, 0,
		            "camera 'f_number': the lens's aperture type cannot be scaled (ENPD or FNUM only)");
		return -1;
	}
	double k = now / fno;
	if (L->aper_type == PZ_APERTURE_ENPD)
		L->aper_value *= k;
	else
		L->aper_value = fno;
	struct pz_surface *st = &L->surf[L->stop];
	if (st->semi_diam > 0.0)
		st->semi_diam *= k;
	if (st->aper.kind == PZ_APER_CIRCULAR)
		st->aper.b *= k;
	else if (st->aper.kind == PZ_APER_FLOAT)
		st->aper.a *= k;
	return 0;
}

int pz_world_from_scene(struct pz_world *w, const struct pz_scene *s, const struct pz_lens *lens,
                        enum pz_model model, struct pz_diag_list *dl)
{
	if (pz_world_init(w, dl))
		return -1;
	w->quantity = s->sensor.quantity == PZ_QTY_IRRADIANCE ? PZ_IRRADIANCE : PZ_ILLUMINANCE;
	w->max_depth = s->render.max_depth > 0 ? s->render.max_depth : 8;
	w->rr_depth = s->render.roulette_depth > 0 ? s->render.roulette_depth : 3;
	/* materials, in the scene's order (object material indices stay valid) */
	bool dispersive = false;
	for (size_t i = 0; i < s->n_materials; i++) {
		const struct pz_scene_material *sm = &s->materials[i];
		struct pz_material m;
		double n;
		scene_material(sm, &m, &n);
		int k = pz_world_add_material(w, &m);
		if (k < 0)
			return -1;
		w->mat_index[k] = n;
		bool has_n = sm->kind == PZ_SMAT_DIELECTRIC || sm->kind == PZ_SMAT_FIXED ||
		             sm->kind == PZ_SMAT_COATING;
		if (has_n && sm->glass) {
			if (!sm->glass_data) {
				/* a caller that did not look the glasses up (pz_scene_resolve_glass) */
				pz_diag_add(dl, PZ_WARNING, PZ_ERR_GLASS, s->name, 0, 0,
				            "material '%s': glass '%s' was not looked up in a catalogue: "
				            "index %g", sm->name, sm->glass, n);
				continue;
			}
			if (pz_world_set_material_glass(w, k, sm->glass_data))
				return -1;
			dispersive = true;
		}
	}
	/* objects */
	for (size_t i = 0; i < s->n_objects; i++) {
		const struct pz_scene_object *o = &s->objects[i];
		if (pz_world_add_mesh(w, o->name, o->mesh.v, o->mesh.n_v, o->mesh.tri, o->mesh.n_tri,
		                      (int)o->material, -1) != (int)i) {
			pz_diag_add(dl, PZ_ERROR, PZ_ERR_NOMEM, s->name, 0, 0, "cannot add object '%s'",
			            o->name);
			return -1;
		}
	}
	for (size_t k = 0; k < s->n_lights; k++)
		if (scene_light(w, s, k, dl))
			return -1;
	if (scene_media(w, s, dl) || pz_world_choose_methods(w))
		return -1;
	/* the camera */
	const struct pz_scene_camera *sc = &s->camera;
	w->model = model == PZ_MODEL_AUTO ? pz_world_auto_model(s, lens) : model;
	if (!lens && w->model != PZ_MODEL_IDEAL) {
		pz_diag_add(dl, PZ_ERROR, PZ_ERR_ARG, s->name, 0, 0,
		            "model '%s' needs a prescription (camera 'lens')", pz_model_name(w->model));
		return -1;
	}
	struct pz_ns_frame place;
	for (int r = 0; r < 3; r++) {
		for (int c = 0; c < 3; c++)
			place.rot[3 * r + c] = sc->xf[4 * r + c];
		place.org[r] = sc->xf[4 * r + 3];
	}
	place.scale = 1.0;
	struct pz_sensor sen;
	pz_sensor_init(&sen, s->sensor.nx, s->sensor.ny, s->sensor.width_mm, s->sensor.height_mm, 0.0);
	double hd = pz_sensor_half_diag(&sen);
	const struct pz_lens *use = lens;
	if (lens) {
		snprintf(w->lens_name, sizeof w->lens_name, "%s", lens->name ? lens->name : "");
		/* the ideal model focuses by 1/a' - 1/a = 1/f' on the lens as built */
		if (!sc->focus_as_built && w->model != PZ_MODEL_IDEAL) {
			struct pz_refocus_opts ro;
			struct pz_refocus_result rr;
			pz_refocus_opts_default(&ro);
			double dist = sc->focus_mm / pz_unit_mm(lens->unit);
			if (isinf(dist))
				dist = 1e12;
			if (pz_refocus(lens, dist, &ro, &w->lens, &rr, dl) != PZ_OK)
				return -1;
			pz_refocus_result_release(&rr);
			use = w->lens;
		}
		/* a new f-number: the stop (its semi-diameter) and the entrance pupil
		 * scaled together, paraxially (stop radius proportional to EPD) */
		if (sc->f_number > 0.0 && w->model != PZ_MODEL_IDEAL) {
			if (!w->lens && !(w->lens = pz_lens_clone(lens)))
				return -1;
			if (stop_down(w->lens, sc->f_number, s->name, dl))
				return -1;
			use = w->lens;
		}
	} else {
		snprintf(w->lens_name, sizeof w->lens_name, "ideal %g mm f/%g", sc->focal_mm,
		         sc->f_number);
	}
	struct pz_camera cam;
	int rc;
	if (w->model == PZ_MODEL_IDEAL) {
		struct pz_ideal_lens il;
		if (use) {
			if (ideal_of_lens(use, &il, dl))
				return -1;
		} else {
			double f = sc->focal_mm;
			if (!(f > 0.0) && sc->field_deg > 0.0)
				f = hd / tan(0.5 * sc->field_deg * M_PI / 180.0);
			pz_ideal_lens_thin(&il, f, sc->f_number > 0.0 ? sc->f_number : 4.0);
		}
		double obj_z = -INFINITY;
		if (!sc->focus_as_built && isfinite(sc->focus_mm))
			obj_z = -sc->focus_mm;
		rc = pz_camera_init_ideal(&cam, &il, obj_z, hd, dl);
	} else {
		double *waves = pz_malloc((size_t)w->n_waves * sizeof *waves);
		if (!waves)
			return -1;
		for (int j = 0; j < w->n_waves; j++)
			waves[j] = w->wave_lo + (w->wave_hi - w->wave_lo) * (j + 0.5) / w->n_waves;
		rc = pz_camera_init_lens(&cam, w->model, use, waves, w->n_waves, hd, dl);
		pz_free(waves);
	}
	if (rc != PZ_OK)
		return -1;
	if (w->model == PZ_MODEL_DEVICE && sc->mount_path &&
	    pz_mount_read_file(sc->mount_path, &w->mount, dl) != PZ_OK) {
		pz_camera_release(&cam);
		return -1;
	}
	if (pz_world_set_camera(w, &cam, &place, &sen, w->mount, dl))
		return -1;
	if (pz_world_lens_media(w, s, lens, dl))
		return -1;
	/* several wavelengths per path where nothing disperses: the ideal lens and
	 * scene materials of fixed index */
	w->hero_waves = s->render.wavelengths > 0 ? s->render.wavelengths : 4;
	if (w->spectral_media)
		w->hero_waves = 1;   /* the path's free flights are those of waves[0] */
	if (w->model == PZ_MODEL_IDEAL) {
		/* the ideal lens does not disperse; a coating or a catalogue glass does */
		for (int i = 0; i < w->n_mat; i++)
			if (w->mat[i].kind == PZ_MAT_COATED)
				w->hero_waves = 1;
		if (dispersive)
			w->hero_waves = 1;
	}
	return pz_world_commit(w, dl);
}
