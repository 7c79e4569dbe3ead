/*
** Light tracing and flux bookkeeping (lighttrace.h).
*/
#include "lighttrace.h"
#include "lensmedia.h"

#include <math.h>
#include <string.h>

#include "../core/alloc.h"
#include "../core/vec.h"

void pz_flux_add(struct pz_flux *a, const struct pz_flux *b)
{
	a->source += b->source;
	a->detected += b->detected;
	a->absorbed += b->absorbed;
	a->escaped += b->escaped;
	a->roulette += b->roulette;
	a->photons += b->photons;
}

void pz_lt_splats_release(struct pz_lt_splats *s)
{
	pz_free(s->v);
	memset(s, 0, sizeof *s);
}

bool pz_lt_needed(const struct pz_world *w)
{
	for (int i = 0; i < w->n_light; i++)
		if (pz_light_is_delta(&w->light[i]) || (w->model == PZ_MODEL_DEVICE && w->fx.ghosts))
			return true;
	return false;
}

static int push(struct pz_lt_splats *out, int pix, int layer, double e, double wave,
                double inv_wpdf, const int refl[2])
{
	if (pz_grow((void **)&out->v, &out->cap, out->n + 1, sizeof *out->v))
		return -1;
	out->v[out->n++] = (struct pz_lt_splat){ pix, layer, e, wave, inv_wpdf, { refl[0], refl[1] } };
	return 0;
}

static const int no_refl[2] = { -1, -1 };

static int splat(const struct pz_world *w, double x, double y, int layer, double flux,
                 double wave, double inv_wpdf, const int refl[2], struct pz_lt_splats *out)
{
	struct pz_splat sp;
	pz_sensor_splat(&w->sensor, x, y, &sp);
	/* flux (W/um) over the pixel area (mm^2 -> m^2) */
	double e = flux / (pz_sensor_pixel_area(&w->sensor) * 1e-6);
	for (int k = 0; k < sp.n; k++)
		if (push(out, sp.pix[k], layer, e * sp.w[k], wave, inv_wpdf, refl))
			return -1;
	return 0;
}

/* The nearest wavelength node of the lens camera. */
static int wave_node(const struct pz_world *w, double wave)
{
	const struct pz_camera *c = &w->cam;
	if (c->n_waves <= 1)
		return 0;
	int j = (int)floor((wave - w->wave_lo) / (w->wave_hi - w->wave_lo) * c->n_waves);
	return j < 0 ? 0 : j >= c->n_waves ? c->n_waves - 1 : j;
}

/*
** Media along light paths (the path tracer's conventions, path.c): a photon
** starts in the scene's medium, changes medium where it is transmitted
** (pz_path_medium_after), and carries one wavelength, so its free flights are
** analogue (pz_pmedium_free_flight with one channel: the weight is the
** albedo at a collision, 1 across a segment).
*/

/* Transmittance of a segment of length t (mm, may be +inf) in medium med
 * (-1: clear) at wave: the unscattered part, for image photons. */
static double seg_transmittance(const struct pz_world *w, int med, double wave, double t)
{
	return med >= 0 ? pz_pmedium_transmittance(&w->media[med], wave, t) : 1.0;
}

/* The medium after the sampled event ev at the hit h (n2: the index of the
 * side a transmitted ray enters): transmissions change it, reflections not. */
static int medium_after_event(const struct pz_world *w, int med, const struct pz_ns_hit *h,
                              int ev, double n2)
{
	return ev == PZ_EV_SPEC_T || ev == PZ_EV_DIFF_T ? pz_path_medium_after(w, h, n2) : med;
}

/*
** A flux photon's free flight in medium med (-1: clear: no collision) along
** the segment o + t d, 0 <= t < tseg (may be +inf). false when it crosses
** the segment; true when it collides inside: the absorbed part of *beta
** (1 - albedo) is booked in f, o moves to the collision and d is drawn from
** the phase function (HG).
*/
static bool flux_collide(const struct pz_world *w, int med, double wave, double tseg,
                         double o[3], double d[3], double *beta, struct pz_path_rng *rng,
                         struct pz_flux *f)
{
	double a;
	if (!pz_medium_flight(w, med, wave, tseg, o, d, beta, &a, rng))
		return false;
	f->absorbed += a;
	return true;
}

/* A uniform point on the entrance disc, world; its area and the lens axis. */
static void entrance_point(const struct pz_world *w, const double u[2], double q[3],
                           double *area, double axis[3])
{
	const double z[3] = { 0, 0, 1 };
	double ql[3];
	if (w->model == PZ_MODEL_DEVICE && w->front_ok) {
		/* the disc is in world coordinates already */
		const struct pz_device_disc *dc = &w->front;
		const double *a = dc->axis, *e1 = w->front_e1, *e2 = w->front_e2;
		double R = 1.5 * dc->r, r = R * sqrt(u[0]), phi = 2.0 * M_PI * u[1];
		/* in front of the surface's sag so the photon meets it from outside */
		for (int k = 0; k < 3; k++)
			q[k] = dc->c[k] + r * cos(phi) * e1[k] + r * sin(phi) * e2[k] + (dc->zmin - 1e-3) * a[k];
		*area = M_PI * R * R;
		memcpy(axis, a, 3 * sizeof *axis);
		return;
	}
	pz_camera_entrance(&w->cam, u, ql, area);
	pz_ns_frame_point_to_world(&w->place, ql, q);
	pz_ns_frame_dir_to_world(&w->place, z, axis);
}

/* A branch of an image photon in the device (ghost splitting). */
struct lt_branch {
	double o[3], d[3];
	struct pz_ns_from from;
	double beta, beta0;       /* weight now and when the branch began */
	int events, n_refl;       /* events since it began; reflections at lens surfaces */
	int refl[2];              /* the lens surfaces of the first two of them, or -1 */
	bool scatter;
	int med;                  /* the medium it travels in, or -1 */
};

#define LT_MAX_BRANCH 64
#define LT_SPLIT_REFL 2       /* split while a branch has fewer reflections */

/* Device part of an image photon from (o, d) that reaches the device: trace
 * until the sensor, then splat if the path is in F. Ghost splitting: at a
 * specular event on a lens surface, a branch with fewer than LT_SPLIT_REFL
 * reflections there goes on both ways, weighted R and T (pz_material_split),
 * so every two-reflection ghost of the photon is traced, with its exact
 * weight, instead of one in about 1 / R^2 photons; past that, one event is
 * sampled. Russian roulette (after 4 events of a branch) compares a branch's
 * weight with its weight when it began, not with the photon's. */
static int device_photon(const struct pz_world *w, const double o0[3], const double d0[3],
                         double flux, bool delta, double wave, double inv_wpdf,
                         struct pz_path_rng *rng, struct pz_lt_splats *out, struct pz_path_stats *st)
{
	struct lt_branch stack[LT_MAX_BRANCH];
	int top = 0;
	struct lt_branch b0 = { .from = PZ_NS_FROM_NONE, .beta = flux, .beta0 = flux,
	                        .refl = { -1, -1 }, .med = w->fill_medium };
	memcpy(b0.o, o0, sizeof b0.o);
	memcpy(b0.d, d0, sizeof b0.d);
	stack[top++] = b0;
	while (top > 0) {
		struct lt_branch b = stack[--top];
		for (int k = 0; k < 256; k++) {
			struct pz_ns_hit h;
			st->segments++;
			if (!pz_ns_intersect(w->sc, b.o, b.d, 0.0, INFINITY, &b.from, &h))
				break;
			if (!pz_world_is_device_object(w, h.object))
				break;                       /* left for the scene: not F */
			/* the unscattered part (a lens element's medium is flown below) */
			if (!pz_world_medium_in_lens(w, b.med))
				b.beta *= seg_transmittance(w, b.med, wave, h.t);
			if (h.object == w->sensor_object) {
				bool ghost = b.n_refl > 0;
				if (!delta && (!ghost || b.scatter))
					break;
				double p[3], dd[3];
				pz_world_to_device(w, h.p, b.d, p, dd);
				int layer = b.scatter ? PZ_LAYER_SCATTER : ghost ? PZ_LAYER_GHOST : PZ_LAYER_DIRECT;
				if (splat(w, p[0], p[1], layer, b.beta, wave, inv_wpdf, b.refl, out))
					return -1;
				break;
			}
			/* bulk scatter in a lens element (lensmedia.h), a diffuse device event;
			 * a segment in one ends on the element's faces, never on the sensor */
			if (pz_world_medium_in_lens(w, b.med) &&
			    pz_medium_flight(w, b.med, wave, h.t, b.o, b.d, &b.beta, NULL, rng)) {
				b.scatter = true;
				b.from = (struct pz_ns_from)PZ_NS_FROM_NONE;
				if (!delta)
					break;
				if (++b.events > 4) {
					double q = fmin(0.95, b.beta / b.beta0);
					if (!(q > 0.0) || pz_path_rand(rng) >= q)
						break;
					b.beta /= q;
				}
				continue;
			}
			const struct pz_ns_object *ob = pz_ns_object_get(w->sc, h.object);
			if (!ob || ob->material < 0 || ob->material >= w->n_mat)
				break;
			const struct pz_material *m = &w->mat[ob->material];
			double n1, n2;
			pz_path_indices(w, &h, wave, &n1, &n2);
			double u3[3] = { pz_path_rand(rng), pz_path_rand(rng), pz_path_rand(rng) };
			struct pz_bsdf_sample s;
			bool lens_surf = ob->kind == PZ_NS_LENS_SURFACE, split = false;
			struct pz_split sp;
			if (lens_surf && w->fx.split && b.n_refl < LT_SPLIT_REFL && top < LT_MAX_BRANCH &&
			    (m->kind == PZ_MAT_DIELECTRIC || m->kind == PZ_MAT_FIXED ||
			     m->kind == PZ_MAT_COATED)) {
				pz_material_split(m, b.d, h.n, n1, n2, wave, &sp);
				split = !sp.tir && sp.spec_r > 0.0 && sp.spec_t > 0.0;
			}
			int side_r = pz_dot3(b.d, h.n) < 0.0 ? PZ_NS_FRONT : PZ_NS_BACK;
			if (split) {
				/* the reflected branch waits, the refracted goes on */
				struct lt_branch r = b;
				memcpy(r.o, h.p, sizeof r.o);
				memcpy(r.d, sp.wo_r, sizeof r.d);
				r.from = (struct pz_ns_from){ h.face, h.prim, (enum pz_ns_side)side_r };
				r.beta = r.beta0 = b.beta * sp.spec_r;
				r.events = 0;
				if (b.n_refl < 2)
					r.refl[b.n_refl] = ob->lens_surf;
				r.n_refl = b.n_refl + 1;
				stack[top++] = r;
				memcpy(s.wo, sp.wo_t, sizeof s.wo);
				s.event = PZ_EV_SPEC_T;
				s.weight = sp.spec_t;
			} else if (pz_material_sample(m, b.d, h.n, n1, n2, wave, u3, &s) != 0 ||
			           s.event == PZ_EV_ABSORB) {
				break;
			}
			if (s.event == PZ_EV_SPEC_R && lens_surf) {
				if (b.n_refl < 2)
					b.refl[b.n_refl] = ob->lens_surf;
				b.n_refl++;
			}
			if (s.event == PZ_EV_DIFF_R || s.event == PZ_EV_DIFF_T)
				b.scatter = true;
			if (!delta && b.scatter)
				break;
			b.beta *= s.weight;
			b.med = medium_after_event(w, b.med, &h, s.event, n2);
			if (++b.events > 4) {
				double q = fmin(0.95, b.beta / b.beta0);
				if (!(q > 0.0) || pz_path_rand(rng) >= q)
					break;
				b.beta /= q;
			}
			memcpy(b.o, h.p, sizeof b.o);
			memcpy(b.d, s.wo, sizeof b.d);
			b.from = (struct pz_ns_from){ h.face, h.prim, pz_dot3(b.d, h.n) > 0.0 ? PZ_NS_FRONT : PZ_NS_BACK };
		}
	}
	return 0;
}

int pz_lt_image_photon(const struct pz_world *w, double wave, double inv_wpdf,
                       struct pz_path_rng *rng, struct pz_lt_splats *out, struct pz_path_stats *st)
{
	for (int i = 0; i < w->n_light; i++) {
		const struct pz_light *l = &w->light[i];
		bool delta = pz_light_is_delta(l);
		double u[2] = { pz_path_rand(rng), pz_path_rand(rng) };
		double ul[2] = { pz_path_rand(rng), pz_path_rand(rng) };
		/* an area light's light-traced paths are ghosts (F, above): none
		 * without a lens face that reflects (w->fx, world.h) */
		if (!delta && (w->model != PZ_MODEL_DEVICE || !w->fx.ghosts))
			continue;
		double q[3], area, axis[3];
		entrance_point(w, u, q, &area, axis);
		struct pz_light_li s;
		if (pz_light_sample_li(l, q, wave, ul, &s) != 0 || !(s.li > 0.0))
			continue;
		double cq = -pz_dot3(s.wi, axis);      /* the photon travels -wi, into the lens */
		if (!(cq > 0.0))
			continue;
		/* flux through dA at q (mm^2 -> m^2): delta: I / d^2 cos dA; area: L cos dA dw / pdf */
		double flux = s.li * cq * area * 1e-6 / (s.delta ? 1.0 : s.pdf);
		/* the unscattered part through the scene's medium (what fog scatters on
		 * the way is the backward tracer's, by equiangular NEE); in the
		 * device, device_photon attenuates each segment from the light on */
		if (w->fill_medium >= 0 && w->model != PZ_MODEL_DEVICE)
			flux *= pz_pmedium_transmittance(&w->media[w->fill_medium], wave, s.dist_mm);
		double d[3] = { -s.wi[0], -s.wi[1], -s.wi[2] };
		if (w->model == PZ_MODEL_DEVICE) {
			/* from just off the light (an area light's own quad is in the
			 * scene) toward q */
			double o0[3];
			for (int k = 0; k < 3; k++)
				o0[k] = s.pos[k] + (delta ? 0.0 : 1e-4) * d[k];
			if (device_photon(w, o0, d, flux, delta, wave, inv_wpdf, rng, out, st))
				return -1;
			continue;
		}
		/* IDEAL, LENS: nothing of the scene between the light and q */
		st->segments++;
		if (!pz_path_visible(w, q, s.wi, s.dist_mm, NULL))
			continue;
		double pl[3], dl[3], x, y, t;
		pz_world_to_device(w, s.pos, d, pl, dl);
		if (!pz_camera_forward(&w->cam, pl, dl, wave_node(w, wave), &x, &y, &t))
			continue;
		if (splat(w, x, y, PZ_LAYER_DIRECT, flux * t, wave, inv_wpdf, no_refl, out))
			return -1;
	}
	return 0;
}

/* Where (o, d) enters the camera's entrance disc (IDEAL, LENS) before tmax:
 * its parameter, or INFINITY. */
static double portal(const struct pz_world *w, const double o[3], const double d[3], double tmax)
{
	double p[3], dd[3];
	pz_world_to_device(w, o, d, p, dd);
	double z, r;
	if (w->model == PZ_MODEL_IDEAL) {
		z = w->cam.ideal.z_ep;
		r = w->cam.ideal.r_ep;
	} else {
		z = w->cam.front_z;
		r = 1.5 * w->cam.front_r;
	}
	if (!(dd[2] > 0.0))
		return INFINITY;
	double t = (z - p[2]) / dd[2];
	if (!(t > 0.0) || t >= tmax)
		return INFINITY;
	double x = p[0] + t * dd[0], y = p[1] + t * dd[1];
	return x * x + y * y <= r * r ? t : HUGE_VAL;
}

/* Russian roulette of a flux photon of weight *beta (w0 when emitted): false
 * when it is killed; the killed weight less the weight added to survivors
 * goes to f->roulette. */
static bool flux_roulette(double *beta, double w0, struct pz_path_rng *rng, struct pz_flux *f)
{
	double q = fmin(0.95, *beta / w0);
	if (!(q > 0.0) || pz_path_rand(rng) >= q) {
		f->roulette += *beta;
		return false;
	}
	f->roulette += *beta - *beta / q;
	*beta /= q;
	return true;
}

void pz_lt_flux_photon(const struct pz_world *w, double wave, double unit_w,
                       struct pz_path_rng *rng, struct pz_flux *f, struct pz_path_stats *st)
{
	f->photons++;
	double ps;
	int li = pz_world_pick_light(w, pz_path_rand(rng), &ps);
	double u4[4] = { pz_path_rand(rng), pz_path_rand(rng), pz_path_rand(rng), pz_path_rand(rng) };
	struct pz_light_ray r;
	if (li < 0 || pz_light_sample_emit(&w->light[li], wave, u4, &r) != 0)
		return;
	double beta = r.power / ps * unit_w;
	if (!isfinite(beta) || beta == 0.0)
		return;
	double w0 = beta;
	f->source += beta;
	double o[3], d[3];
	memcpy(o, r.org, sizeof o);
	memcpy(d, r.dir, sizeof d);
	struct pz_ns_from from = PZ_NS_FROM_NONE;
	int med = w->fill_medium;
	/* an area light's photon leaves its own quad */
	for (int k = 0;; k++) {
		struct pz_ns_hit h;
		st->segments++;
		bool hit = pz_ns_intersect(w->sc, o, d, 0.0, INFINITY, &from, &h);
		if (hit && k == 0 && li < w->n_light && h.object < w->n_obj_map &&
		    w->obj_light[h.object] == li && h.t < 1e-6) {
			from = (struct pz_ns_from){ h.face, h.prim,
			                            pz_dot3(d, h.n) > 0.0 ? PZ_NS_FRONT : PZ_NS_BACK };
			hit = pz_ns_intersect(w->sc, o, d, 0.0, INFINITY, &from, &h);
		}
		double tp = w->model != PZ_MODEL_DEVICE ? portal(w, o, d, hit ? h.t : HUGE_VAL) : HUGE_VAL;
		if (flux_collide(w, med, wave, isfinite(tp) ? tp : hit ? h.t : HUGE_VAL, o, d, &beta,
		                 rng, f)) {
			/* scattered in a medium before the surface (or the camera) */
			from = (struct pz_ns_from)PZ_NS_FROM_NONE;
			if (!(beta > 0.0))
				return;                      /* all absorbed (albedo 0) */
			if (k >= w->rr_depth && !flux_roulette(&beta, w0, rng, f))
				return;
			continue;
		}
		if (w->model != PZ_MODEL_DEVICE) {
			if (isfinite(tp)) {
				/* into the camera: onto the sensor, or absorbed by the lens */
				double p[3], dd[3], x, y, t, fi, fj;
				pz_world_to_device(w, o, d, p, dd);
				int node = w->model == PZ_MODEL_LENS ? wave_node(w, wave) : 0;
				if (pz_camera_forward(&w->cam, p, dd, node, &x, &y, &t) &&
				    pz_sensor_pixel(&w->sensor, x, y, &fi, &fj)) {
					f->detected += beta * t;
					f->absorbed += beta * (1.0 - t);
				} else {
					f->absorbed += beta;
				}
				return;
			}
		}
		if (!hit) {
			f->escaped += beta;
			return;
		}
		if (w->sensor_object >= 0 && h.object == w->sensor_object) {
			f->detected += beta;
			return;
		}
		const struct pz_ns_object *ob = pz_ns_object_get(w->sc, h.object);
		if (!ob || ob->material < 0 || ob->material >= w->n_mat) {
			f->absorbed += beta;
			return;
		}
		const struct pz_material *m = &w->mat[ob->material];
		double n1, n2;
		pz_path_indices(w, &h, wave, &n1, &n2);
		double u3[3] = { pz_path_rand(rng), pz_path_rand(rng), pz_path_rand(rng) };
		struct pz_bsdf_sample s;
		if (m->kind == PZ_MAT_ABSORBER ||
		    pz_material_sample(m, d, h.n, n1, n2, wave, u3, &s) != 0 ||
		    s.event == PZ_EV_ABSORB || !(s.weight > 0.0)) {
			f->absorbed += beta;
			return;
		}
		double after = beta * s.weight;
		f->absorbed += beta - after;
		beta = after;
		med = medium_after_event(w, med, &h, s.event, n2);
		if (k >= w->rr_depth && !flux_roulette(&beta, w0, rng, f))
			return;
		memcpy(o, h.p, sizeof o);
		memcpy(d, s.wo, sizeof d);
		from = (struct pz_ns_from){ h.face, h.prim, pz_dot3(d, h.n) > 0.0 ? PZ_NS_FRONT : PZ_NS_BACK };
	}
}
