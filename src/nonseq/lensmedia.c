/*
** Media inside lens elements (lensmedia.h).
*/
#include "lensmedia.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "../io/scene.h"
#include "pmedium.h"

bool pz_scene_has_lens_media(const struct pz_scene *s)
{
	for (size_t i = 0; i < s->n_media; i++)
		if (s->media[i].object == PZ_SCENE_MEDIUM_LENS)
			return true;
	return false;
}

bool pz_world_medium_in_lens(const struct pz_world *w, int k)
{
	return w->has_device && pz_device_medium_surface(&w->dev, k) >= 0;
}

const char *pz_world_medium_place(const struct pz_world *w, int k, char *buf, size_t n)
{
	int s = pz_world_medium_in_lens(w, k) ? pz_device_medium_surface(&w->dev, k) : -1;
	int el = 0, first = 0, last = 0;
	for (int e = 1; s >= 0 && pz_device_element(w->dev.lens, e, &first, &last) == 0; e++)
		if (first == s) {
			el = e;
			break;
		}
	if (k == w->fill_medium)
		snprintf(buf, n, "fills the scene");
	else if (el > 0)
		snprintf(buf, n, "inside lens element %d, surfaces %d-%d", el, first, last);
	else
		snprintf(buf, n, "inside an object");
	return buf;
}

/* The element of scene medium sm in lens: its number and surfaces, or an
 * error at loc. 0 or -1. */
static int resolve(const struct pz_scene_medium *sm, const struct pz_lens *lens, const char *loc,
                   int *el, int *first, int *last, struct pz_diag_list *dl)
{
	int n = pz_device_element_count(lens);
	if (sm->element > 0) {
		*el = sm->element;
		if (pz_device_element(lens, sm->element, first, last) == 0)
			return 0;
		if (n == 0)
			pz_diag_add(dl, PZ_ERROR, PZ_ERR_RANGE, loc, 0, 0,
			            "element %d: the lens has no elements", sm->element);
		else
			pz_diag_add(dl, PZ_ERROR, PZ_ERR_RANGE, loc, 0, 0,
			            "element %d is not an element of the lens (1 to %d)", sm->element, n);
		return -1;
	}
	*el = pz_device_element_of(lens, sm->surfaces[0], sm->surfaces[1]);
	if (*el > 0 && pz_device_element(lens, *el, first, last) == 0)
		return 0;
	pz_diag_add(dl, PZ_ERROR, PZ_ERR_RANGE, loc, 0, 0,
	            "surfaces %d and %d are not the two faces of one lens element", sm->surfaces[0],
	            sm->surfaces[1]);
	return -1;
}

int pz_world_lens_media(struct pz_world *w, const struct pz_scene *s, const struct pz_lens *lens,
                        struct pz_diag_list *dl)
{
	int bad = 0, placed = 0;
	for (size_t i = 0; i < s->n_media; i++) {
		const struct pz_scene_medium *sm = &s->media[i];
		if (sm->object != PZ_SCENE_MEDIUM_LENS)
			continue;
		char loc[300];
		snprintf(loc, sizeof loc, "%s: /media/%zu/%s", s->name, i,
		         sm->element > 0 ? "element" : "surfaces");
		if (!lens) {
			pz_diag_add(dl, PZ_ERROR, PZ_ERR_ARG, loc, 0, 0,
			            "medium '%s': a lens element needs a prescription (camera 'lens')",
			            sm->name);
			bad = 1;
			continue;
		}
		int el, first, last;
		if (resolve(sm, lens, loc, &el, &first, &last, dl)) {
			bad = 1;
			continue;
		}
		if (w->model != PZ_MODEL_DEVICE) {
			pz_diag_add(dl, PZ_WARNING, PZ_ERR_ARG, loc, 0, 0,
			            "medium '%s' in lens element %d is ignored by model '%s' (it needs "
			            "'device')", sm->name, el, pz_model_name(w->model));
			continue;
		}
		/* the scene's media were added in order: scene medium i is w's medium i */
		if (i >= (size_t)w->n_media || strcmp(w->media[i].name, sm->name) != 0 ||
		    !w->has_device || first >= w->dev.lens->n_surf) {
			pz_diag_add(dl, PZ_ERROR, PZ_ERR_ARG, loc, 0, 0,
			            "medium '%s': the media of the world are not the scene's", sm->name);
			return -1;
		}
		int held = w->dev.medium ? w->dev.medium[first] : -1;
		if (held >= 0) {
			pz_diag_add(dl, PZ_ERROR, PZ_ERR_KEYWORD, loc, 0, 0,
			            "lens element %d (surfaces %d-%d) holds medium '%s' already", el, first,
			            last, w->media[held].name);
			bad = 1;
			continue;
		}
		if (pz_device_set_medium(&w->dev, first, (int)i)) {
			pz_diag_add(dl, PZ_ERROR, PZ_ERR_RANGE, loc, 0, 0,
			            "lens element %d (surfaces %d-%d) has no solid in the device", el, first,
			            last);
			bad = 1;
			continue;
		}
		/* the estimator's size: the axial thickness between the two vertices */
		const double *a = w->dev.sys.org[first], *b = w->dev.sys.org[last];
		double dx = b[0] - a[0], dy = b[1] - a[1], dz = b[2] - a[2];
		if (pz_world_set_medium_size(w, (int)i, sqrt(dx * dx + dy * dy + dz * dz) * w->dev.mm))
			return -1;
		placed++;
	}
	if (bad)
		return -1;
	return placed ? pz_world_choose_methods(w) : 0;
}

bool pz_medium_flight(const struct pz_world *w, int k, double wave_um, double tseg, double o[3],
                      double d[3], double *beta, double *absorbed, struct pz_path_rng *rng)
{
	if (k < 0 || k >= w->n_media)
		return false;
	struct pz_pmedium_coef c;
	pz_pmedium_coef(&w->media[k], wave_um, &c);
	double u = pz_path_rand(rng);
	if (!(c.sigma_t > 0.0))
		return false;
	double s = pz_pmedium_sample_distance(c.sigma_t, u);
	if (!(s < tseg))
		return false;
	double before = *beta;
	*beta *= c.albedo;
	if (absorbed)
		*absorbed = before - *beta;
	double wi[3] = { d[0], d[1], d[2] };
	for (int i = 0; i < 3; i++)
		o[i] += s * wi[i];
	double u1 = pz_path_rand(rng), u2 = pz_path_rand(rng);
	pz_hg_sample(c.g, wi, u1, u2, d);
	return true;
}

int pz_world_lens_medium_after(const struct pz_world *w, const struct pz_ns_hit *h)
{
	if (!w->has_device)
		return -1;
	return pz_device_medium(&w->dev, pz_device_face_of_object(&w->dev, h->object),
	                        1 - (int)h->side);
}
