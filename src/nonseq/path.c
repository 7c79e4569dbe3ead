/*
** Backward path tracing (path.h).
*/
#include "path.h"

#include <math.h>
#include <string.h>

#include "../core/rng.h"
#include "lensmedia.h"
#include "volume_path.h"
#include "../core/vec.h"

double pz_path_rand(struct pz_path_rng *r)
{
	/* pz_rng_uniform(seed, stream, index) with the stream's key made once */
	if (!r->keyed) {
		r->key = pz_rng_stream_key(r->seed, r->stream);
		r->keyed = true;
	}
	return (double)(pz_rng_bits_at(r->key, r->index++) >> 11) * 0x1.0p-53;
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

void pz_path_indices(const struct pz_world *w, const struct pz_ns_hit *h, double wave_um,
                     double *n1, double *n2)
{
	*n1 = *n2 = 1.0;
	if (w->has_device && pz_world_is_device_object(w, h->object)) {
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
	bool halo_mis;           /* the segment's direction was sampled where the halo
	                          * strategy also ran (halo_sample): MIS with it */
	double halo_pa;          /* then the density (sr^-1) of that direction */
	double probe_p[3], probe_d;   /* the last boundary-distance probe (dense media) */
	int qv;                  /* the stratified numbers' vertex for the branch's next scene
	                          * vertex (path_qmc.h), -1: random numbers */
};

/* A path stops after this many medium events whatever its weight (a guard). */
#define MAX_VOL_EVENTS 100000L

/*
** The in-scatter from the delta light l (picked with probability ps) along the
** segment o + t d, 0 <= t < tseg, in a medium of coefficients mc: the
** scattering point drawn by equiangular sampling toward the light (Kulla and
** Fajardo 2012) or by the phase table in the equiangular angle, one-sample
** MIS (volume_path.h: pz_vol_point_table), weighted by the transmittance to
** it and along the shadow ray; gain times the estimate is added to layer lay.
*/
static void line_nee(const struct pz_world *w, int l, double ps, const double o[3],
                     const double d[3], double tseg, double gain, int lay,
                     const struct pz_pmedium_coef *mc, const double *waves, int nw,
                     struct pz_path_rng *rng, double *out, struct pz_path_stats *st)
{
	double pdf;
	double u1 = pz_path_rand(rng), u2 = pz_path_rand(rng);
	double t = pz_vol_point_table(o, d, tseg, w->light[l].pos, mc->g, u1, u2, &pdf);
	if (!(pdf > 0.0) || !isfinite(t))
		return;
	double x[3] = { o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2] };
	double u[2] = { 0.5, 0.5 };
	struct pz_light_li s;
	if (pz_light_sample_li(&w->light[l], x, waves[0], u, &s) != 0 || !(s.li > 0.0))
		return;
	st->nee++;
	struct pz_ns_from none = PZ_NS_FROM_NONE;
	if (!pz_path_visible(w, x, s.wi, s.dist_mm, &none))
		return;
	double g = gain * exp(-mc->sigma_t * (t + s.dist_mm)) * mc->sigma_s / pdf *
	           pz_hg_eval(mc->g, pz_dot3(d, s.wi)) / ps;
	out[lay * nw] += g * s.li;
	for (int k = 1; k < nw; k++) {
		struct pz_light_li sk;
		if (pz_light_sample_li(&w->light[l], x, waves[k], u, &sk) == 0)
			out[lay * nw + k] += g * sk.li;
	}
}

/*
** The halo strategy. Seen from a vertex y, the light a point lamp scatters
** into a ray of direction w in fog grows as 1 / alpha toward the lamp's
** direction (alpha the angle between them: the ray passes the lamp at
** distance |y - lamp| sin alpha), and faster still for a forward phase
** function. A direction drawn by the BSDF or the phase function reaches the
** small alphas rarely, with huge weights: the fireflies of the fog renders
** (the lamps' halos seen by secondary rays). halo_sample draws w about the
** lamp's direction instead, alpha from an even mixture of uniform on [0,
** HALO_CONE] (solid-angle density 1 / (2 pi HALO_CONE sin alpha), which
** cancels the 1 / alpha) and log-uniform on [HALO_MIN, HALO_CONE] (denser
** still near the lamp: where the vertex's own density is large too, a
** forward phase function aimed at the lamp, the balance weight then keeps
** the sample's value within a few times the halo's mean), and the in-scatter
** along it is combined with the one along the path's own next segment by the
** balance heuristic on the density of w (the light pick and the point along
** the ray are drawn alike by both).
*/
#define HALO_CONE (0.5 * M_PI)
#define HALO_MIN 1e-6
#define SEG_PICK_MAX 64          /* lights up to which the line NEE picks per segment */

/* The density in alpha of the halo strategy's mixture. */
static double halo_pdf_alpha(double al)
{
	double p = 0.5 / HALO_CONE;
	if (al >= HALO_MIN && al < HALO_CONE)
		p += 0.5 / (al * log(HALO_CONE / HALO_MIN));
	return p;
}

/* The halo strategy's density (sr^-1) of the direction wo from y toward the
 * lamp at lp. */
static double halo_pdf(const double y[3], const double lp[3], const double wo[3])
{
	double a[3] = { lp[0] - y[0], lp[1] - y[1], lp[2] - y[2] };
	double r = sqrt(pz_dot3(a, a));
	if (!(r > 0.0))
		return 0.0;
	double c = pz_dot3(a, wo) / r;
	if (c >= 1.0)
		return HUGE_VAL;
	double al = acos(c);
	if (!(al < HALO_CONE))
		return 0.0;
	return halo_pdf_alpha(al) / (2.0 * M_PI * sin(al));
}

/*
** The light pick of the line NEE along the segment o + t d, 0 <= t < tseg:
** half by luminous flux (every light keeps a share), half by each delta
** light's unoccluded equiangular estimate of its in-scatter along the
** segment, its flux times (theta_b - theta_a) / h (h the light's distance
** from the line, at least 1 mm; the mean intensity stands for the
** direction's: no rays and no lamp evaluation), so the lamp a ray passes close
** to is the one chosen (in a room of six lamps the flux pick alone spends
** most line samples on far lamps). prob[l] for each light (n_light of them).
*/
static void seg_pick_probs(const struct pz_world *w, const double o[3], const double d[3],
                           double tseg, double *prob)
{
	double wsum = 0.0;
	for (int l = 0; l < w->n_light; l++) {
		prob[l] = 0.0;
		const struct pz_light *L = &w->light[l];
		if (!pz_light_is_delta(L))
			continue;
		double v[3] = { L->pos[0] - o[0], L->pos[1] - o[1], L->pos[2] - o[2] };
		double t0 = pz_dot3(v, d);
		double h = fmax(1.0, sqrt(fmax(0.0, pz_dot3(v, v) - t0 * t0)));
		/* theta_b - theta_a in one atan2: theta = atan((t - t0) / h) at t = 0, tseg */
		double x1 = -t0, x2 = tseg - t0;
		double dth = isfinite(tseg) ? atan2(h * (x2 - x1), h * h + x1 * x2) : atan2(h, -x1);
		double wt = pz_world_light_prob(w, l) * dth / h;
		if (isfinite(wt) && wt > 0.0) {
			prob[l] = wt;
			wsum += wt;
		}
	}
	for (int l = 0; l < w->n_light; l++) {
		double pf = pz_world_light_prob(w, l);
		prob[l] = wsum > 0.0 ? 0.5 * pf + 0.5 * prob[l] / wsum : pf;
	}
}

/* A light drawn from prob (n_light entries, sum 1) for u in [0, 1), or -1. */
static int pick_from(const struct pz_world *w, const double *prob, double u)
{
	int last = -1;
	for (int l = 0; l < w->n_light; l++) {
		if (!(prob[l] > 0.0))
			continue;
		last = l;
		if (u < prob[l])
			return l;
		u -= prob[l];
	}
	return last;
}

/* MIS weight of the path's own segment (o, d) for the in-scatter of lamp l,
 * which the segment's pick chose with probability ps_a: 1 unless its
 * direction was sampled where the halo strategy ran (which picks by flux). */
static double halo_weight_path(const struct pz_world *w, const struct branch *b, int l,
                               double ps_a)
{
	if (!b->halo_mis)
		return 1.0;
	double pb = halo_pdf(b->o, w->light[l].pos, b->d) * pz_world_light_prob(w, l);
	double pa = b->halo_pa * ps_a;
	return isinf(pb) ? 0.0 : pa / (pa + pb);
}

/*
** Next-event estimation to a delta light from the medium along the path's
** segment o + t d, 0 <= t < tseg (line_nee), MIS against the halo strategy
** where it ran. Delta lights are reached from media only here and by
** halo_sample; area lights only at the free-flight vertices
** (medium_nee_area).
*/
static void medium_nee_delta(const struct pz_world *w, const struct branch *b, double tseg,
                             const struct pz_pmedium_coef *mc, const double *waves, int nw,
                             struct pz_path_rng *rng, double *out, struct pz_path_stats *st)
{
	double u0 = pz_path_rand(rng), prob[SEG_PICK_MAX];
	int l;
	double ps;
	if (w->n_light <= SEG_PICK_MAX) {
		seg_pick_probs(w, b->o, b->d, tseg, prob);
		l = pick_from(w, prob, u0);
		ps = l >= 0 ? prob[l] : 0.0;
	} else {
		l = pz_world_pick_light(w, u0, &ps);
	}
	if (l < 0 || !pz_light_is_delta(&w->light[l]) || !(ps > 0.0))
		return;
	double mis = halo_weight_path(w, b, l, ps);
	if (!(mis > 0.0))
		return;
	line_nee(w, l, ps, b->o, b->d, tseg, b->beta * mis, layer_of(b->flags | EV_SCENE), mc, waves,
	         nw, rng, out, st);
}

/*
** The halo strategy at the vertex y of a branch in medium med (reflection
** side of a surface, or a medium vertex): a lamp picked, a direction wo drawn
** about it, the ray traced to its first surface, the in-scatter along it by
** line_nee. f_pa(ctx, wo, &pa) gives the vertex's f (BSDF times |cos|, or
** the phase function; 0 where the path could not go) and the density pa of
** the path's own sampling of wo. hs: the surface hit at y, or NULL in a
** medium. Wherever it runs, the path's next segment takes the MIS weight
** (halo_weight_path) if its direction was drawn on the same side.
*/
typedef double (*vertex_f)(const void *ctx, const double wo[3], double *pa);

static void halo_sample(const struct pz_world *w, const struct branch *b, const double y[3],
                        const struct pz_ns_hit *hs, const struct pz_pmedium_coef *mc,
                        vertex_f f_pa, const void *ctx, int lay, const double *waves, int nw,
                        struct pz_path_rng *rng, double *out, struct pz_path_stats *st)
{
	double ps;
	double u0 = pz_path_rand(rng), u1 = pz_path_rand(rng), u2 = pz_path_rand(rng);
	int l = pz_world_pick_light(w, u0, &ps);
	if (l < 0 || !(ps > 0.0))
		return;     /* ran: drew nothing for this pick (its density still counts) */
	if (!pz_light_is_delta(&w->light[l]))
		return;
	const double *lp = w->light[l].pos;
	double a[3] = { lp[0] - y[0], lp[1] - y[1], lp[2] - y[2] };
	double r = sqrt(pz_dot3(a, a));
	if (!(r > 0.0))
		return;
	for (int k = 0; k < 3; k++)
		a[k] /= r;
	double al = u1 < 0.5 ? 2.0 * u1 * HALO_CONE
	                     : HALO_MIN * pow(HALO_CONE / HALO_MIN, 2.0 * u1 - 1.0);
	double phi = 2.0 * M_PI * u2, e1[3], e2[3], wo[3];
	pz_tangent_frame(a, e1, e2);
	double ca = cos(al), sa = sin(al);
	for (int k = 0; k < 3; k++)
		wo[k] = ca * a[k] + sa * (cos(phi) * e1[k] + sin(phi) * e2[k]);
	double pb = halo_pdf(y, lp, wo);
	if (!(pb > 0.0) || isinf(pb))
		return;
	double pa, f = f_pa(ctx, wo, &pa);
	if (!(f > 0.0))
		return;
	struct pz_ns_from from = PZ_NS_FROM_NONE;
	if (hs)
		from = (struct pz_ns_from){ hs->face, hs->prim,
		                            pz_dot3(wo, hs->n) > 0.0 ? PZ_NS_FRONT : PZ_NS_BACK };
	struct pz_ns_hit h;
	st->segments++;
	double tseg = pz_ns_intersect(w->sc, y, wo, 0.0, INFINITY, &from, &h) ? h.t : HUGE_VAL;
	/* the path's own segment along wo would pick l with ps_a (seg_pick_probs) */
	double ps_a = ps, prob[SEG_PICK_MAX];
	if (w->n_light <= SEG_PICK_MAX) {
		seg_pick_probs(w, y, wo, tseg, prob);
		ps_a = prob[l];
	}
	/* f / (ps pb) times the balance weight ps pb / (ps_a pa + ps pb) */
	double gain = b->beta * f / (ps_a * pa + ps * pb);
	line_nee(w, l, 1.0, y, wo, tseg, gain, lay, mc, waves, nw, rng, out, st);
	return;
}

/* The vertex f of a medium vertex: the phase function (its own sampling density). */
struct phase_ctx {
	double g, wi[3];
};

static double phase_f(const void *ctx, const double wo[3], double *pa)
{
	const struct phase_ctx *c = ctx;
	*pa = pz_hg_eval(c->g, pz_dot3(c->wi, wo));
	return *pa;
}

/* The vertex f of a surface vertex, on the side the path arrived from. */
struct surf_ctx {
	const struct pz_material *m;
	const double *wi, *n;
	double n1, n2, wave;
};

static double surf_f(const void *ctx, const double wo[3], double *pa)
{
	const struct surf_ctx *c = ctx;
	*pa = 0.0;
	if (pz_dot3(wo, c->n) * pz_dot3(c->wi, c->n) >= 0.0)
		return 0.0;        /* not back to the side it came from */
	double pdf;
	double f = pz_material_eval(c->m, c->wi, wo, c->n, c->n1, c->n2, c->wave, &pdf);
	*pa = pdf;
	return f;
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
	if (l < 0 || pz_light_is_delta(&w->light[l]))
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
	if (dev) {
		int lm = pz_world_lens_medium_after(w, h);   /* a lens element's */
		if (lm >= 0)
			return lm;
	}
	int om = dev ? -1 : pz_world_object_medium(w, h->object);
	if (om >= 0)
		return h->side == PZ_NS_FRONT ? om : w->fill_medium;
	if (n2 > 1.0 + 1e-9)
		return -1;
	return w->fill_medium;
}

int pz_path_medium_after(const struct pz_world *w, const struct pz_ns_hit *h, double n2)
{
	return medium_after(w, h, pz_world_is_device_object(w, h->object), n2);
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
	pz_path_trace_camera(w, o, d, weight, 0.0, NULL, waves, nw, rng, out, st);
}

/* The stratified number k of vertex v (v < 0 or none: a random one). */
static double qmc_u(const struct pz_path_qmc *qmc, int v, int k, struct pz_path_rng *rng)
{
	if (qmc && pz_path_qmc_stratified(qmc, v, k))
		return pz_path_qmc_number(qmc, v, k);
	return pz_path_rand(rng);
}

void pz_path_trace_camera(const struct pz_world *w, const double o[3], const double d[3],
                          double weight, double cam_pdf, const struct pz_path_qmc *qmc,
                          const double *waves, int nw, struct pz_path_rng *rng, double *out,
                          struct pz_path_stats *st)
{
	double wave_um = waves[0];
	struct branch stack[MAX_BRANCH];
	int top = 0;
	/* cam_pdf > 0: the first segment's emission is weighted against the
	 * sensor's next-event estimate (path.h) */
	struct branch b0 = { .beta = weight, .prev_delta = !(cam_pdf > 0.0), .prev_pdf = cam_pdf,
	                     .from = PZ_NS_FROM_NONE, .med = w->fill_medium, .probe_d = INFINITY,
	                     .qv = qmc ? 0 : -1 };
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
			/* the segment's medium (b.med holds to the surface's halo below) */
			struct pz_pmedium_coef mc = { 0 };
			if (b.med >= 0) {
				pz_pmedium_coef(&w->media[b.med], wave_um, &mc);
				double tseg = hit ? h.t : HUGE_VAL;
				/* in a lens element's glass: a scattering event is a diffuse device
				 * event, and every shadow ray would end on the element's faces */
				bool in_lens = pz_world_medium_in_lens(w, b.med);
				if (mc.sigma_t > 0.0) {
					if (w->n_light > 0 && mc.sigma_s > 0.0 && !in_lens)
						medium_nee_delta(w, &b, tseg, &mc, waves, nw, rng, out, st);
					double sd = pz_pmedium_sample_distance(mc.sigma_t, pz_path_rand(rng));
					if (sd < tseg) {
						/* scattering (or absorption, in the weight) inside the medium */
						double x[3] = { b.o[0] + sd * b.d[0], b.o[1] + sd * b.d[1],
						                b.o[2] + sd * b.d[2] };
						b.flags |= in_lens ? EV_SCATTER : EV_SCENE;
						b.beta *= mc.albedo;
						b.vol_events++;
						st->vol_events++;
						if (!(b.beta > 0.0) || b.vol_events > MAX_VOL_EVENTS)
							break;
						if (w->n_light > 0 && !in_lens)
							medium_nee_area(w, &b, x, &mc, waves, nw, rng, out, st);
						bool dense = pz_world_medium_dense(w, b.med);
						/* no NEE from a jump's end: an area light hit next takes full weight */
						b.prev_delta = false;
						b.halo_mis = false;
						if (dense && medium_jump(w, &mc, x, b.d, &b.beta, b.probe_p, &b.probe_d,
						                         rng, st)) {
							b.prev_pdf = 1.0 / (4.0 * M_PI);
							b.prev_delta = true;
						} else {
							double wi[3] = { b.d[0], b.d[1], b.d[2] };
							if (w->n_light > 0 && !dense && !in_lens && !w->no_halo_strategy) {
								struct phase_ctx pc = { mc.g, { wi[0], wi[1], wi[2] } };
								halo_sample(w, &b, x, NULL, &mc, phase_f, &pc,
								            layer_of(b.flags), waves, nw, rng, out, st);
								b.halo_mis = true;
							}
							double u1 = pz_path_rand(rng), u2 = pz_path_rand(rng);
							b.prev_pdf = pz_hg_sample(mc.g, wi, u1, u2, b.d);
							b.halo_pa = b.prev_pdf;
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
			bool dev = pz_world_is_device_object(w, h.object);
			bool first_scene = !dev && !(b.flags & EV_SCENE);
			/* the stratified numbers of the camera path's scene vertices
			 * (path.h): the reflected branches of a split draw their own */
			int qv = -1;
			if (!dev && b.qv >= 0)
				qv = b.qv++;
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
				double ps, ul = qmc_u(qmc, qv, PZ_QMC_LIGHT, rng);
				/* a scene face weighs the lamps by what they give it; a device
				 * face sees no delta light (below) and keeps the flux pick */
				double na[3];
				for (int k = 0; k < 3; k++)
					na[k] = pz_dot3(b.d, h.n) < 0.0 ? h.n[k] : -h.n[k];
				bool sided = !(m->kind == PZ_MAT_LAMBERT && m->t > 0.0);
				int l = dev ? pz_world_pick_light(w, ul, &ps)
				            : pz_world_pick_light_at(w, h.p, sided ? na : NULL, ul, &ps);
				double u[2] = { qmc_u(qmc, qv, PZ_QMC_POINT, rng),
				                qmc_u(qmc, qv, PZ_QMC_POINT + 1, rng) };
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
			/* The halo strategy from a scene surface in a medium (halo_sample) */
			bool halo = false;
			if (!dev && b.med >= 0 && !material_is_delta(m) && w->n_light > 0 &&
			    !w->no_halo_strategy && !pz_world_medium_dense(w, b.med)) {
				if (mc.sigma_s > 0.0) {
					struct surf_ctx sc = { m, b.d, h.n, n1, n2, wave_um };
					halo_sample(w, &b, h.p, &h, &mc, surf_f, &sc, layer_of(b.flags), waves, nw,
					            rng, out, st);
					halo = true;
				}
			}
			/* Continue: split the first specular device events, else sample one */
			double u3[3] = { qmc_u(qmc, qv, PZ_QMC_BSDF, rng),
			                 qmc_u(qmc, qv, PZ_QMC_BSDF + 1, rng),
			                 qmc_u(qmc, qv, PZ_QMC_BSDF + 2, rng) };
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
				r.halo_mis = false;
				r.qv = -1;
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
			/* MIS with the halo strategy for a diffuse reflection back into its medium */
			b.halo_mis = halo && !s.delta && s.event == PZ_EV_DIFF_R;
			b.halo_pa = s.pdf;
			memcpy(b.prev_p, h.p, sizeof b.prev_p);
			/* inside the device only diffuse events count toward the depth */
			if (!dev || !s.delta)
				b.depth++;
			/* Russian roulette on the throughput relative to the camera weight */
			if (b.depth >= w->rr_depth || b.dev_events > 64) {
				double q = fmin(0.95, b.beta / weight);
				if (!(q > 0.0) || qmc_u(qmc, qv, PZ_QMC_ROULETTE, rng) >= q)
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
