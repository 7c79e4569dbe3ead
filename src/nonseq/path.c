/*
** Backward path tracing (path.h).
*/
#include "path.h"

#include <math.h>
#include <string.h>

#include "../core/rng.h"
#include "volume_path.h"
#include "../core/vec.h"

double pz_path_rand(struct pz_path_rng *r)
{
	return pz_rng_uniform(r->seed, r->stream, r->index++);
}

/* Flags of the device events of a path. */
enum { EV_GHOST = 1, EV_SCATTER = 2, EV_SCENE = 4 };

static int layer_of(int flags)
{
	if (flags & EV_SCATTER)
		return PZ_LAYER_SCATTER;
	if (flags & EV_GHOST)
		return PZ_LAYER_GHOST;
	return PZ_LAYER_DIRECT;
}

static bool is_device_object(const struct pz_world *w, int obj)
{
	return obj >= 0 && obj < w->n_obj_map && !w->obj_scene[obj];
}

void pz_path_indices(const struct pz_world *w, const struct pz_ns_hit *h, double wave_um,
                     double *n1, double *n2)
{
	*n1 = *n2 = 1.0;
	if (w->has_device && is_device_object(w, h->object)) {
		int f = pz_device_face_of_object(&w->dev, h->object);
		if (f >= 0) {
			double a = pz_device_index(&w->dev, f, h->side, wave_um);
			double b = pz_device_index(&w->dev, f, 1 - h->side, wave_um);
			if (isfinite(a) && isfinite(b)) {
				*n1 = a;
				*n2 = b;
			}
		}
		return;
	}
	const struct pz_ns_object *ob = pz_ns_object_get(w->sc, h->object);
	if (ob && ob->material >= 0 && ob->material < w->n_mat) {
		double n = pz_world_material_index(w, ob->material, wave_um);
		if (h->side == PZ_NS_FRONT) {
			*n1 = 1.0;
			*n2 = n;
		} else {
			*n1 = n;
			*n2 = 1.0;
		}
	}
}

bool pz_path_visible(const struct pz_world *w, const double p[3], const double d[3], double dist,
                     const struct pz_ns_from *from)
{
	/* the nearest hit decided in double: pz_ns_occluded's float tfar can
	 * count the light's own surface at the end of the segment */
	struct pz_ns_hit h;
	if (!pz_ns_intersect(w->sc, p, d, 0.0, dist * (1.0 + 1e-9), from, &h))
		return true;
	return h.t >= dist * (1.0 - 1e-7);
}

/* One branch of a path waiting to be traced (Fresnel splitting). */
struct branch {
	double o[3], d[3];
	struct pz_ns_from from;
	double beta;
	int depth, dev_events, flags;
	bool prev_delta;
	double prev_pdf, prev_p[3];
	int med;                 /* the medium the branch travels in, or -1 */
	long vol_events;         /* scattering events in media */
	double probe_p[3], probe_d;   /* the last boundary-distance probe (dense media) */
};

/* A path stops after this many medium events whatever its weight (a guard). */
#define MAX_VOL_EVENTS 100000L

static bool light_is_delta(const struct pz_light *l)
{
	return l->kind == PZ_LIGHT_POINT || l->kind == PZ_LIGHT_SPOT || l->kind == PZ_LIGHT_GONIO;
}

/*
** Next-event estimation to a delta light from the medium along the segment
** o + t d, 0 <= t < tseg: the scattering point drawn by equiangular sampling
** toward the light (Kulla and Fajardo 2012) or by phase-line sampling, one
** sample MIS (volume_path.h: pz_vol_point_line), weighted by the transmittance to
** it and along the shadow ray. Delta lights are reached from media only here;
** area lights only at the free-flight vertices (medium_nee_area), so each
** light has one strategy and no MIS is needed between them.
*/
static void medium_nee_delta(const struct pz_world *w, const struct branch *b, double tseg,
                             const struct pz_pmedium_coef *mc, const double *waves, int nw,
                             struct pz_path_rng *rng, double *out, struct pz_path_stats *st)
{
	double ps;
	double u0 = pz_path_rand(rng), u1 = pz_path_rand(rng);
	int l = pz_world_pick_light(w, u0, &ps);
	if (l < 0 || !light_is_delta(&w->light[l]) || !(ps > 0.0))
		return;
	double pdf;
	double t = pz_vol_point_line(b->o, b->d, tseg, w->light[l].pos, mc->g, u1,
	                             pz_path_rand(rng), &pdf);
	if (!(pdf > 0.0) || !isfinite(t))
		return;
	double x[3] = { b->o[0] + t * b->d[0], b->o[1] + t * b->d[1], b->o[2] + t * b->d[2] };
	double u[2] = { 0.5, 0.5 };
	struct pz_light_li s;
	if (pz_light_sample_li(&w->light[l], x, waves[0], u, &s) != 0 || !(s.li > 0.0))
		return;
	st->nee++;
	struct pz_ns_from none = PZ_NS_FROM_NONE;
	if (!pz_path_visible(w, x, s.wi, s.dist_mm, &none))
		return;
	double g = b->beta * exp(-mc->sigma_t * (t + s.dist_mm)) * mc->sigma_s / pdf *
	           pz_hg_eval(mc->g, pz_dot3(b->d, s.wi)) / ps;
	int lay = layer_of(b->flags | EV_SCENE);
	out[lay * nw] += g * s.li;
	for (int k = 1; k < nw; k++) {
		struct pz_light_li sk;
		if (pz_light_sample_li(&w->light[l], x, waves[k], u, &sk) == 0)
			out[lay * nw + k] += g * sk.li;
	}
}

/* Next-event estimation to an area light from the medium vertex x (direction
 * of travel d), MIS (power heuristic) against phase sampling. */
static void medium_nee_area(const struct pz_world *w, const struct branch *b, const double x[3],
                            const struct pz_pmedium_coef *mc, const double *waves, int nw,
                            struct pz_path_rng *rng, double *out, struct pz_path_stats *st)
{
	double ps;
	double u0 = pz_path_rand(rng);
	double u[2] = { pz_path_rand(rng), pz_path_rand(rng) };
	int l = pz_world_pick_light(w, u0, &ps);
	if (l < 0 || light_is_delta(&w->light[l]))
		return;
	struct pz_light_li s;
	if (pz_light_sample_li(&w->light[l], x, waves[0], u, &s) != 0 || !(s.li > 0.0))
		return;
	st->nee++;
	struct pz_ns_from none = PZ_NS_FROM_NONE;
	if (!pz_path_visible(w, x, s.wi, s.dist_mm, &none))
		return;
	double f = pz_hg_eval(mc->g, pz_dot3(b->d, s.wi));
	double pl = ps * s.pdf;
	double mis = pl * pl / (pl * pl + f * f);
	/* the albedo is already in beta (free flight weight) */
	double g = b->beta * f / pl * mis * exp(-mc->sigma_t * s.dist_mm);
	int lay = layer_of(b->flags | EV_SCENE);
	out[lay * nw] += g * s.li;
	for (int k = 1; k < nw; k++) {
		struct pz_light_li sk;
		if (pz_light_sample_li(&w->light[l], x, waves[k], u, &sk) == 0)
			out[lay * nw + k] += g * sk.li;
	}
}

/*
** The distance from x to the nearest surface, estimated by 14 rays (the
** axes and the cube diagonals; +inf when all escape). For a plane the
** estimate is at most 1 / cos(35.3 deg) = 1.22 times the true distance, so
** the caller takes 0.8 of it: a bound for slabs and convex solids, not for
** every shape (see volume_path.h).
*/
static double boundary_distance(const struct pz_world *w, const double x[3], double stop,
                                 bool *full, struct pz_path_stats *st)
{
	static const double k = 0.57735026918962576;   /* 1 / sqrt(3) */
	static const double dirs[14][3] = {
		{ 1, 0, 0 }, { -1, 0, 0 }, { 0, 1, 0 }, { 0, -1, 0 }, { 0, 0, 1 }, { 0, 0, -1 },
		{ k, k, k }, { k, k, -k }, { k, -k, k }, { k, -k, -k },
		{ -k, k, k }, { -k, k, -k }, { -k, -k, k }, { -k, -k, -k } };
	double best = INFINITY;
	struct pz_ns_from none = PZ_NS_FROM_NONE;
	for (int i = 0; i < 14; i++) {
		struct pz_ns_hit h;
		st->segments++;
		if (pz_ns_intersect(w->sc, x, dirs[i], 0.0, best, &none, &h) && h.t < best)
			best = h.t;
		if (best < stop) {
			*full = i == 13;
			return best;   /* below what a jump needs: the rest cannot help */
		}
	}
	*full = true;
	return best;
}

/*
** The dense-media jump (volume_path.h) at the medium vertex x reached along
** d: the sphere centred the walk's mean drift further along d, radius from
** the boundary distance. Returns true and moves x, d, *beta when it jumps.
*/
static bool medium_jump(const struct pz_world *w, const struct pz_pmedium_coef *mc, double x[3],
                        double d[3], double *beta, double probe_p[3], double *probe_d,
                        struct pz_path_rng *rng, struct pz_path_stats *st)
{
	double shift = mc->g > 0.0 ? mc->g / ((1.0 - mc->g) * mc->sigma_t) : 0.0;
	double str = mc->sigma_a + mc->sigma_s * (1.0 - mc->g);
	/* skip the probe where the last one shows no jump can pay: the estimate
	 * here is at most 1.22 (last estimate + distance moved), see above */
	if (isfinite(*probe_d)) {
		double mv[3] = { x[0] - probe_p[0], x[1] - probe_p[1], x[2] - probe_p[2] };
		double moved = sqrt(pz_dot3(mv, mv));
		double up = 1.22 * (fabs(*probe_d) + moved + shift);
		if (0.8 * up - PZ_VOL_JUMP_MARGIN / str < PZ_VOL_JUMP_MIN / str)
			return false;
		/* and probe again only 2 transport mean free paths away from the last
		 * failed probe: deciding from the path's past keeps the walk exact */
		if (moved < 2.0 / str)
			return false;
	}
	struct pz_ns_from none = PZ_NS_FROM_NONE;
	struct pz_ns_hit h;
	if (shift > 0.0 && pz_ns_intersect(w->sc, x, d, 0.0, shift, &none, &h))
		return false;   /* the drift would leave the medium */
	double xc[3] = { x[0] + shift * d[0], x[1] + shift * d[1], x[2] + shift * d[2] };
	/* the probe stops as soon as it shows the jump cannot pay */
	bool full;
	double need = (PZ_VOL_JUMP_MARGIN + PZ_VOL_JUMP_MIN) / (0.8 * str);
	double rb = boundary_distance(w, xc, need, &full, st);
	st->segments++;
	memcpy(probe_p, xc, 3 * sizeof *xc);
	*probe_d = full ? rb : -rb;
	double surv, R = pz_vol_jump_radius(mc, 0.8 * rb, &surv);
	if (!(R > 0.0) || !isfinite(R))
		return false;
	double mu = 2.0 * pz_path_rand(rng) - 1.0, phi = 2.0 * M_PI * pz_path_rand(rng);
	double sn = sqrt(fmax(0.0, 1.0 - mu * mu));
	double u[3] = { sn * cos(phi), sn * sin(phi), mu };
	for (int k = 0; k < 3; k++)
		x[k] = xc[k] + R * u[k];
	/* probe_p, probe_d stay: the ball about xc holds the new point too */
	mu = 2.0 * pz_path_rand(rng) - 1.0;
	phi = 2.0 * M_PI * pz_path_rand(rng);
	sn = sqrt(fmax(0.0, 1.0 - mu * mu));
	d[0] = sn * cos(phi);
	d[1] = sn * sin(phi);
	d[2] = mu;
	*beta *= surv;
	st->jumps++;
	return true;
}

/* The medium a ray is in after transmission through the hit h (n2: the index
 * of the side it enters), by the rules of world.h. */
static int medium_after(const struct pz_world *w, const struct pz_ns_hit *h, bool dev, double n2)
{
	int om = dev ? -1 : pz_world_object_medium(w, h->object);
	if (om >= 0)
		return h->side == PZ_NS_FRONT ? om : w->fill_medium;
	if (n2 > 1.0 + 1e-9)
		return -1;
	return w->fill_medium;
}

#define MAX_BRANCH 16

static bool material_is_delta(const struct pz_material *m)
{
	return m->kind == PZ_MAT_DIELECTRIC || m->kind == PZ_MAT_FIXED || m->kind == PZ_MAT_COATED ||
	       m->kind == PZ_MAT_MIRROR || m->kind == PZ_MAT_ABSORBER;
}

void pz_path_trace(const struct pz_world *w, const double o[3], const double d[3], double weight,
                   const double *waves, int nw, struct pz_path_rng *rng, double *out,
                   struct pz_path_stats *st)
{
	pz_path_trace_sensor(w, o, d, weight, 0.0, waves, nw, rng, out, st);
}

void pz_path_trace_sensor(const struct pz_world *w, const double o[3], const double d[3],
                          double weight, double cam_pdf, const double *waves, int nw,
                          struct pz_path_rng *rng, double *out, struct pz_path_stats *st)
{
	double wave_um = waves[0];
	struct branch stack[MAX_BRANCH];
	int top = 0;
	/* cam_pdf > 0: the first segment's emission is weighted against the
	 * sensor's next-event estimate (path.h) */
	struct branch b0 = { .beta = weight, .prev_delta = !(cam_pdf > 0.0), .prev_pdf = cam_pdf,
	                     .from = PZ_NS_FROM_NONE, .med = w->fill_medium, .probe_d = INFINITY };
	memcpy(b0.prev_p, o, sizeof b0.prev_p);
	memcpy(b0.o, o, sizeof b0.o);
	memcpy(b0.d, d, sizeof b0.d);
	if (w->model == PZ_MODEL_DEVICE && w->sensor_object >= 0) {
		/* the ray leaves the sensor plate toward the lens */
		b0.from.face = w->sensor_face;
		b0.from.side = pz_dot3(d, w->sensor_normal) > 0.0 ? PZ_NS_FRONT : PZ_NS_BACK;
	}
	stack[top++] = b0;
	while (top > 0) {
		struct branch b = stack[--top];
		for (;;) {
			struct pz_ns_hit h;
			st->segments++;
			bool hit = pz_ns_intersect(w->sc, b.o, b.d, 0.0, INFINITY, &b.from, &h);
			/* Participating medium along the segment */
			if (b.med >= 0) {
				struct pz_pmedium_coef mc;
				pz_pmedium_coef(&w->media[b.med], wave_um, &mc);
				double tseg = hit ? h.t : HUGE_VAL;
				if (mc.sigma_t > 0.0) {
					if (w->n_light > 0 && mc.sigma_s > 0.0)
						medium_nee_delta(w, &b, tseg, &mc, waves, nw, rng, out, st);
					double sd = pz_pmedium_sample_distance(mc.sigma_t, pz_path_rand(rng));
					if (sd < tseg) {
						/* scattering (or absorption, in the weight) inside the medium */
						double x[3] = { b.o[0] + sd * b.d[0], b.o[1] + sd * b.d[1],
						                b.o[2] + sd * b.d[2] };
						b.flags |= EV_SCENE;
						b.beta *= mc.albedo;
						b.vol_events++;
						st->vol_events++;
						if (!(b.beta > 0.0) || b.vol_events > MAX_VOL_EVENTS)
							break;
						if (w->n_light > 0)
							medium_nee_area(w, &b, x, &mc, waves, nw, rng, out, st);
						bool dense = w->medium_method && b.med < w->n_medium_arrays &&
						             w->medium_method[b.med] == PZ_PMEDIUM_DIFFUSION;
						/* no NEE from a jump's end: an area light hit next takes full weight */
						b.prev_delta = false;
						if (dense && medium_jump(w, &mc, x, b.d, &b.beta, b.probe_p, &b.probe_d,
						                         rng, st)) {
							b.prev_pdf = 1.0 / (4.0 * M_PI);
							b.prev_delta = true;
						} else {
							double wi[3] = { b.d[0], b.d[1], b.d[2] };
							double u1 = pz_path_rand(rng), u2 = pz_path_rand(rng);
							b.prev_pdf = pz_hg_sample(mc.g, wi, u1, u2, b.d);
						}
						memcpy(b.prev_p, x, sizeof b.prev_p);
						memcpy(b.o, x, sizeof b.o);
						b.from = (struct pz_ns_from)PZ_NS_FROM_NONE;
						/* medium events do not count toward the scene depth (a
						 * dense medium scatters hundreds of times); roulette does */
						/* no cap below 1 while the segment ends on a surface: in a
						 * closed conservative medium a path keeps its weight and ends
						 * at a surface (a cap of 0.95 per event gives the survivors of
						 * hundreds of events huge weights); on a segment to infinity
						 * (unbounded fog) 0.9, so that the path ends */
						if (b.depth + b.vol_events >= w->rr_depth) {
							double q = fmin(hit ? 1.0 : 0.9, b.beta / weight);
							if (!(q > 0.0) || pz_path_rand(rng) >= q)
								break;
							b.beta /= q;
						}
						continue;
					}
				}
			}
			if (!hit)
				break;                      /* escaped: no environment light */
			bool dev = is_device_object(w, h.object);
			bool first_scene = !dev && !(b.flags & EV_SCENE);
			double wo_out[3] = { -b.d[0], -b.d[1], -b.d[2] };
			/* Emission of an area light */
			int li = h.object < w->n_obj_map ? w->obj_light[h.object] : -1;
			if (li >= 0) {
				bool excluded = w->has_device && first_scene && (b.flags & EV_GHOST) &&
				                !(b.flags & EV_SCATTER);
				double le = 0.0, lek[PZ_PATH_MAXW];
				for (int k = 0; k < nw && !excluded; k++) {
					lek[k] = pz_light_le(&w->light[li], h.p, (size_t)h.prim, wo_out, waves[k]);
					le += lek[k];
				}
				if (le > 0.0) {
					double mis = 1.0;
					if (!b.prev_delta) {
						double pl = pz_world_light_prob(w, li) *
						            pz_light_pdf_li(&w->light[li], b.prev_p, h.p, (size_t)h.prim);
						mis = b.prev_pdf * b.prev_pdf / (b.prev_pdf * b.prev_pdf + pl * pl);
					}
					for (int k = 0; k < nw; k++)
						out[layer_of(b.flags) * nw + k] += b.beta * mis * lek[k];
				}
			}
			if (!dev)
				b.flags |= EV_SCENE;
			if (w->sensor_object >= 0 && h.object == w->sensor_object)
				break;                      /* back onto the sensor: absorbed */
			const struct pz_ns_object *ob = pz_ns_object_get(w->sc, h.object);
			if (!ob || ob->material < 0 || ob->material >= w->n_mat)
				break;
			const struct pz_material *m = &w->mat[ob->material];
			if (m->kind == PZ_MAT_ABSORBER)
				break;
			int scene_depth = b.depth;
			if (scene_depth >= w->max_depth)
				break;
			double n1, n2;
			pz_path_indices(w, &h, wave_um, &n1, &n2);
			/* Next-event estimation (the non-delta part of the material) */
			if (!material_is_delta(m) && w->n_light > 0) {
				double ps;
				int l = pz_world_pick_light(w, pz_path_rand(rng), &ps);
				double u[2] = { pz_path_rand(rng), pz_path_rand(rng) };
				struct pz_light_li s;
				if (l >= 0 && pz_light_sample_li(&w->light[l], h.p, wave_um, u, &s) == 0 &&
				    s.li > 0.0 && !(dev && s.delta)) {
					double pdf_b;
					double f = pz_material_eval(m, b.d, s.wi, h.n, n1, n2, wave_um, &pdf_b);
					if (f > 0.0) {
						struct pz_ns_from fr = { h.face, h.prim,
						                         pz_dot3(s.wi, h.n) > 0.0 ? PZ_NS_FRONT : PZ_NS_BACK };
						st->nee++;
						if (pz_path_visible(w, h.p, s.wi, s.dist_mm, &fr)) {
							int fl = b.flags | (dev ? EV_SCATTER : 0);
							double g;
							if (s.delta) {
								g = b.beta * f / ps;
							} else {
								double pl = ps * s.pdf;
								double mis = pl * pl / (pl * pl + pdf_b * pdf_b);
								g = b.beta * f / pl * mis;
							}
							/* through the medium of the side the ray arrived on */
							if (b.med >= 0)
								g *= pz_pmedium_transmittance(&w->media[b.med], wave_um,
								                             s.dist_mm);
							/* the same light point at the other wavelengths */
							out[layer_of(fl) * nw] += g * s.li;
							for (int k = 1; k < nw; k++) {
								struct pz_light_li sk;
								if (pz_light_sample_li(&w->light[l], h.p, waves[k], u, &sk) == 0)
									out[layer_of(fl) * nw + k] += g * sk.li;
							}
						}
					}
				}
			}
			/* Continue: split the first specular device events, else sample one */
			double u3[3] = { pz_path_rand(rng), pz_path_rand(rng), pz_path_rand(rng) };
			struct pz_bsdf_sample s;
			bool split = false;
			struct pz_split sp;
			/* (w->fx.split false: no device object can split, world.h) */
			if (dev && w->fx.split && b.dev_events < w->split_depth && top + 1 < MAX_BRANCH &&
			    (m->kind == PZ_MAT_DIELECTRIC || m->kind == PZ_MAT_FIXED ||
			     m->kind == PZ_MAT_COATED)) {
				pz_material_split(m, b.d, h.n, n1, n2, wave_um, &sp);
				split = !sp.tir && sp.spec_r > 0.0 && sp.spec_t > 0.0;
			}
			int side_r = pz_dot3(b.d, h.n) < 0.0 ? PZ_NS_FRONT : PZ_NS_BACK;
			if (split) {
				/* the reflected branch waits on the stack, the refracted goes on */
				st->splits++;
				struct branch r = b;
				memcpy(r.o, h.p, sizeof r.o);
				memcpy(r.d, sp.wo_r, sizeof r.d);
				r.from = (struct pz_ns_from){ h.face, h.prim, (enum pz_ns_side)side_r };
				r.beta = b.beta * sp.spec_r;
				r.depth = b.depth + 1;
				r.dev_events = b.dev_events + 1;
				r.flags = b.flags | (ob->kind == PZ_NS_LENS_SURFACE ? EV_GHOST : 0);
				r.prev_delta = true;
				stack[top++] = r;
				memcpy(s.wo, sp.wo_t, sizeof s.wo);
				s.event = PZ_EV_SPEC_T;
				s.weight = sp.spec_t;
				s.pdf = 1.0;
				s.delta = true;
			} else if (pz_material_sample(m, b.d, h.n, n1, n2, wave_um, u3, &s) != 0 ||
			           s.event == PZ_EV_ABSORB || !(s.weight > 0.0)) {
				break;
			}
			if (dev) {
				if (s.event == PZ_EV_SPEC_R && ob->kind == PZ_NS_LENS_SURFACE)
					b.flags |= EV_GHOST;
				if (s.event == PZ_EV_DIFF_R || s.event == PZ_EV_DIFF_T)
					b.flags |= EV_SCATTER;
				b.dev_events++;
			}
			if (s.event == PZ_EV_SPEC_T || s.event == PZ_EV_DIFF_T)
				b.med = medium_after(w, &h, dev, n2);
			b.beta *= s.weight;
			b.prev_delta = s.delta;
			b.prev_pdf = s.pdf;
			memcpy(b.prev_p, h.p, sizeof b.prev_p);
			/* inside the device only diffuse events count toward the depth */
			if (!dev || !s.delta)
				b.depth++;
			/* Russian roulette on the throughput relative to the camera weight */
			if (b.depth >= w->rr_depth || b.dev_events > 64) {
				double q = fmin(0.95, b.beta / weight);
				if (!(q > 0.0) || pz_path_rand(rng) >= q)
					break;
				b.beta /= q;
			}
			memcpy(b.o, h.p, sizeof b.o);
			memcpy(b.d, s.wo, sizeof b.d);
			b.from = (struct pz_ns_from){ h.face, h.prim,
			                              pz_dot3(s.wo, h.n) > 0.0 ? PZ_NS_FRONT : PZ_NS_BACK };
		}
	}
}

bool pz_path_medium_jump(const struct pz_world *w, const struct pz_pmedium_coef *mc, double x[3],
                         double d[3], double *beta, double probe_p[3], double *probe_d,
                         struct pz_path_rng *rng, struct pz_path_stats *st)
{
	return medium_jump(w, mc, x, d, beta, probe_p, probe_d, rng, st);
}
