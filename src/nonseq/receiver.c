/*
** Receivers: luminance and illuminance maps by forward light tracing or by a
** backward virtual meter (receiver.h).
*/
#include "receiver.h"

#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../core/alloc.h"
#include "../core/clock.h"
#include "../core/rng.h"
#include "../core/spectrum.h"
#include "../core/vec.h"
#include "../io/scene.h"
#include "volume_path.h"

/* The receiver plane sits a hair in front of its face, so a photon leaving
 * the face crosses it and a meter ray starting on it meets the face: 1e-3 mm,
 * or more where the float hit points of the BVH are coarser (1e-5 of the
 * rectangle's distance from the origin and of its size). */
static double lift(const struct pz_receiver *r)
{
	double far = fmax(fabs(r->c[0]), fmax(fabs(r->c[1]), fabs(r->c[2])));
	return fmax(1e-3, 1e-5 * (far + fmax(r->width, r->height)));
}
/* Photons per forward chunk, samples of every bin per backward chunk. */
#define FWD_CHUNK 4096
/* Tallies one photon may make before its per-photon list is flushed. */
#define MAX_TALLY 32
/* A forward photon stops after this many events (a guard only). */
#define MAX_EVENTS 1000000
/* Forward roulette: below this fraction of the emitted weight a photon
 * survives with probability one half (unbiased). */
#define FWD_RR 1e-3

static void cross3(const double a[3], const double b[3], double o[3])
{
	o[0] = a[1] * b[2] - a[2] * b[1];
	o[1] = a[2] * b[0] - a[0] * b[2];
	o[2] = a[0] * b[1] - a[1] * b[0];
}

static int unit3(double a[3])
{
	double l = sqrt(pz_dot3(a, a));
	if (!(l > 0.0) || !isfinite(l))
		return -1;
	for (int k = 0; k < 3; k++)
		a[k] /= l;
	return 0;
}

const char *pz_rcv_quantity_name(enum pz_rcv_quantity q)
{
	static const char *const n[] = { "luminance", "illuminance", "radiance", "irradiance" };
	return (unsigned)q < 4 ? n[q] : "?";
}

const char *pz_rcv_quantity_unit(enum pz_rcv_quantity q)
{
	static const char *const n[] = { "cd/m^2", "lx", "W m^-2 sr^-1", "W/m^2" };
	return (unsigned)q < 4 ? n[q] : "?";
}

const char *pz_rcv_estimator_name(enum pz_rcv_estimator e)
{
	return e == PZ_RCV_FORWARD ? "forward" : e == PZ_RCV_BACKWARD ? "backward" : "auto";
}

static bool photometric(enum pz_rcv_quantity q)
{
	return q == PZ_RCV_LUMINANCE || q == PZ_RCV_ILLUMINANCE;
}

static bool per_sr(enum pz_rcv_quantity q)
{
	return q == PZ_RCV_LUMINANCE || q == PZ_RCV_RADIANCE;
}

int pz_receiver_check(const struct pz_receiver *r, char *why, size_t nwhy)
{
	char dummy[8];
	if (!why || !nwhy) {
		why = dummy;
		nwhy = sizeof dummy;
	}
#define FAIL(...) do { snprintf(why, nwhy, __VA_ARGS__); return -1; } while (0)
	if (!(r->width > 0.0) || !(r->height > 0.0) || !isfinite(r->width) || !isfinite(r->height))
		FAIL("receiver '%s': size %g x %g mm is not positive", r->name, r->width, r->height);
	if (r->nx < 1 || r->ny < 1 || (long)r->nx * r->ny > PZ_RCV_MAX_BINS)
		FAIL("receiver '%s': %d x %d bins (1 to %d in all)", r->name, r->nx, r->ny,
		     PZ_RCV_MAX_BINS);
	if (!(r->cone_deg > 0.0 && r->cone_deg <= 90.0))
		FAIL("receiver '%s': cone half-angle %g deg outside (0, 90]", r->name, r->cone_deg);
	if (fabs(pz_dot3(r->n, r->n) - 1.0) > 1e-9 || fabs(pz_dot3(r->view, r->view) - 1.0) > 1e-9)
		FAIL("receiver '%s': normal or view direction is not a unit vector", r->name);
	/* the cone must lie in front of the plane: angle(view, n) + cone <= 90 deg */
	double a = acos(fmin(1.0, pz_dot3(r->view, r->n))) * 180.0 / M_PI;
	if (a + r->cone_deg > 90.0 + 1e-9)
		FAIL("receiver '%s': the view direction %.3g deg off the normal with a cone of %g deg "
		     "reaches behind the face", r->name, a, r->cone_deg);
#undef FAIL
	return 0;
}

int pz_receiver_init(struct pz_receiver *r, const char *name, const double c[3],
                     const double normal[3], const double xdir[3], double width, double height,
                     int nx, int ny, char *why, size_t nwhy)
{
	memset(r, 0, sizeof *r);
	snprintf(r->name, sizeof r->name, "%s", name ? name : "receiver");
	memcpy(r->c, c, sizeof r->c);
	memcpy(r->n, normal, sizeof r->n);
	memcpy(r->ex, xdir, sizeof r->ex);
	r->width = width;
	r->height = height;
	r->nx = nx;
	r->ny = ny;
	r->cone_deg = 10.0;
	r->quantity = PZ_RCV_LUMINANCE;
	r->estimator = PZ_RCV_AUTO;
	r->object = -1;
	double p = pz_dot3(r->ex, r->n);
	for (int k = 0; k < 3; k++)
		r->ex[k] -= p * r->n[k];
	if (unit3(r->n) || unit3(r->ex)) {
		if (why && nwhy)
			snprintf(why, nwhy, "receiver '%s': the normal is zero or the x direction is "
			         "parallel to it", r->name);
		return -1;
	}
	cross3(r->n, r->ex, r->ey);
	memcpy(r->view, r->n, sizeof r->view);
	return pz_receiver_check(r, why, nwhy);
}

void pz_receiver_opts_default(struct pz_receiver_opts *o)
{
	memset(o, 0, sizeof *o);
	o->photons = 1u << 20;
	o->spp = 256;
	o->seed = 1;
	o->threads = 1;
}

/* The medium behind the receiver: the one inside its object, else the scene's. */
static int receiver_medium(const struct pz_world *w, const struct pz_receiver *r)
{
	int m = r->object >= 0 ? pz_world_object_medium(w, r->object) : -1;
	return m >= 0 ? m : w->fill_medium;
}

enum pz_rcv_estimator pz_receiver_choose(const struct pz_world *w, const struct pz_receiver *r,
                                         char *why, size_t n)
{
	int m = receiver_medium(w, r);
	enum pz_rcv_estimator e = r->estimator;
	char med[360] = "no medium behind it";
	bool refracting = false;
	if (m >= 0) {
		pz_world_medium_report(w, m, med, sizeof med);
		if (m != w->fill_medium && r->object >= 0) {
			const struct pz_ns_object *ob = pz_ns_object_get(w->sc, r->object);
			refracting = ob && ob->material >= 0 && ob->material < w->n_mat &&
			             pz_world_material_index(w, ob->material, 0.55) > 1.0 + 1e-9;
		}
	}
	const char *how;
	if (e != PZ_RCV_AUTO) {
		how = "asked for";
	} else if (refracting) {
		e = PZ_RCV_FORWARD;
		how = "chosen: the medium fills a refracting solid, whose light enters through "
		      "faces next-event estimation from inside cannot see through";
	} else {
		e = PZ_RCV_BACKWARD;
		how = m >= 0 ? "chosen: the lights are seen from the medium"
		             : "chosen: no medium behind the receiver";
	}
	if (why && n)
		snprintf(why, n, "%s (%s); %s",
		         e == PZ_RCV_FORWARD ? "forward light tracing" : "backward luminance meter",
		         how, med);
	return e;
}

/* ------------------------------------------------------------ accumulation */

/* Per chunk: sum and sum of squares of every bin of every receiver. */
struct acc {
	double *sum, *sum2;
	size_t n;
	struct pz_path_stats st;
};

static int acc_init(struct acc *a, size_t n)
{
	a->n = n;
	a->sum = pz_calloc(n ? n : 1, sizeof *a->sum);
	a->sum2 = pz_calloc(n ? n : 1, sizeof *a->sum2);
	memset(&a->st, 0, sizeof a->st);
	return a->sum && a->sum2 ? 0 : -1;
}

static void acc_release(struct acc *a)
{
	pz_free(a->sum);
	pz_free(a->sum2);
	a->sum = a->sum2 = NULL;
}

static void acc_zero(struct acc *a)
{
	memset(a->sum, 0, a->n * sizeof *a->sum);
	memset(a->sum2, 0, a->n * sizeof *a->sum2);
	memset(&a->st, 0, sizeof a->st);
}

static void acc_add(struct acc *to, const struct acc *from)
{
	for (size_t i = 0; i < to->n; i++) {
		to->sum[i] += from->sum[i];
		to->sum2[i] += from->sum2[i];
	}
	to->st.segments += from->st.segments;
	to->st.nee += from->st.nee;
	to->st.splits += from->st.splits;
	to->st.vol_events += from->st.vol_events;
	to->st.jumps += from->st.jumps;
}

/* ---------------------------------------------------------------- forward */

struct fwd_job {
	const struct pz_world *w;
	const struct pz_receiver *r;
	const int *idx;          /* the forward receivers */
	const size_t *base;      /* their first bin in the accumulator */
	int n;
	uint64_t seed;
};

struct tally {
	size_t bin;
	double v;
};

/* The receivers crossed by the segment o + t d, 0 < t < tend, toward +n and
 * within their cones: their bins into the tally list. */
static void cross_receivers(const struct fwd_job *j, const double o[3], const double d[3],
                            double tend, double beta, struct tally *t, int *nt)
{
	for (int q = 0; q < j->n; q++) {
		const struct pz_receiver *r = &j->r[j->idx[q]];
		double dn = pz_dot3(d, r->n);
		if (!(dn > 0.0) || pz_dot3(d, r->view) < cos(r->cone_deg * M_PI / 180.0))
			continue;
		double rel[3] = { o[0] - r->c[0], o[1] - r->c[1], o[2] - r->c[2] };
		double s0 = pz_dot3(rel, r->n) - lift(r);
		if (s0 >= 0.0)
			continue;
		double tc = -s0 / dn;
		if (!(tc < tend))
			continue;
		double x = pz_dot3(rel, r->ex) + tc * pz_dot3(d, r->ex);
		double y = pz_dot3(rel, r->ey) + tc * pz_dot3(d, r->ey);
		int bx = (int)floor((x / r->width + 0.5) * r->nx);
		int by = (int)floor((y / r->height + 0.5) * r->ny);
		if (bx < 0 || bx >= r->nx || by < 0 || by >= r->ny)
			continue;
		size_t bin = j->base[q] + (size_t)by * (size_t)r->nx + (size_t)bx;
		int k = 0;
		while (k < *nt && t[k].bin != bin)
			k++;
		if (k < *nt) {
			t[k].v += beta;
		} else if (*nt < MAX_TALLY) {
			t[(*nt)++] = (struct tally){ bin, beta };
		}
	}
}

/* The medium after transmission through h into the side of index n2 (the
 * rule of world.h, as path.c applies it). */
static int medium_after(const struct pz_world *w, const struct pz_ns_hit *h, double n2)
{
	bool dev = pz_world_is_device_object(w, h->object);
	int om = dev ? -1 : pz_world_object_medium(w, h->object);
	if (om >= 0)
		return h->side == PZ_NS_FRONT ? om : w->fill_medium;
	return n2 > 1.0 + 1e-9 ? -1 : w->fill_medium;
}

/*
** One photon: a light by luminous flux, a wavelength over the world's range,
** an emitted ray; then free flights (jumps in dense media), surface events
** by the materials, tallies where it crosses a receiver. unit: the
** photometric (lm per W) or radiometric (1) factor of the photon's weight.
*/
static void forward_photon(const struct fwd_job *j, uint64_t id, bool phot, struct acc *a)
{
	const struct pz_world *w = j->w;
	struct pz_path_rng rng = { .seed = j->seed, .stream = id };
	double ps, wpdf;
	int li = pz_world_pick_light(w, pz_path_rand(&rng), &ps);
	double wave = pz_spectrum_sample_wave_in(pz_path_rand(&rng), w->wave_lo, w->wave_hi, &wpdf);
	if (li < 0 || !(ps > 0.0) || !(wpdf > 0.0))
		return;
	double u4[4] = { pz_path_rand(&rng), pz_path_rand(&rng), pz_path_rand(&rng),
	                 pz_path_rand(&rng) };
	struct pz_light_ray ray;
	if (pz_light_sample_emit(&w->light[li], wave, u4, &ray) != 0 || !(ray.power > 0.0))
		return;
	double beta = ray.power / (ps * wpdf) * (phot ? PZ_KM * pz_cie_y(wave) : 1.0);
	if (!(beta > 0.0))
		return;
	double beta0 = beta;
	double o[3], d[3];
	memcpy(d, ray.dir, sizeof d);
	/* off the emitter's own quad (the world holds one so backward rays hit it) */
	for (int k = 0; k < 3; k++)
		o[k] = ray.org[k] + 1e-4 * d[k];
	int med = w->fill_medium, depth = 0;
	struct pz_ns_from from = PZ_NS_FROM_NONE;
	double probe_p[3] = { 0, 0, 0 }, probe_d = INFINITY;
	struct tally t[MAX_TALLY];
	int nt = 0;
	for (int ev = 0; ev < MAX_EVENTS; ev++) {
		struct pz_ns_hit h;
		bool dense = pz_world_medium_dense(w, med);
		double sd = INFINITY;
		struct pz_pmedium_coef mc;
		if (med >= 0) {
			pz_pmedium_coef(&w->media[med], wave, &mc);
			sd = pz_pmedium_sample_distance(mc.sigma_t, pz_path_rand(&rng));
		}
		/* In a dense medium the last boundary probe (pz_path_medium_jump) leaves
		 * a ball free of surfaces, centre probe_p, radius 0.8 probe_d when
		 * probe_d > 0 (a complete probe: the same bound the jumps rely on): a free flight ending inside it crosses no
		 * surface, so it needs no ray. */
		bool in_ball = false;
		if (dense && probe_d > 0.0 && isfinite(probe_d) && isfinite(sd)) {
			/* both ends inside: the segment is (the ball is convex) */
			double b2 = 0.64 * probe_d * probe_d * (1.0 - 1e-9);
			double e[3] = { o[0] + sd * d[0] - probe_p[0], o[1] + sd * d[1] - probe_p[1],
			                o[2] + sd * d[2] - probe_p[2] };
			double s0[3] = { o[0] - probe_p[0], o[1] - probe_p[1], o[2] - probe_p[2] };
			in_ball = pz_dot3(e, e) < b2 && pz_dot3(s0, s0) < b2;
		}
		bool hit = false;
		double tend = HUGE_VAL;
		if (!in_ball) {
			a->st.segments++;
			hit = pz_ns_intersect(w->sc, o, d, 0.0, INFINITY, &from, &h);
			tend = hit ? h.t : HUGE_VAL;
		}
		if (med >= 0) {
			if (sd < tend) {
				cross_receivers(j, o, d, sd, beta, t, &nt);
				for (int k = 0; k < 3; k++)
					o[k] += sd * d[k];
				beta *= mc.albedo;
				a->st.vol_events++;
				if (!(beta > 0.0))
					break;
				if (!dense || !pz_path_medium_jump(w, &mc, o, d, &beta, probe_p, &probe_d,
				                                   &rng, &a->st)) {
					double wi[3] = { d[0], d[1], d[2] };
					double u1 = pz_path_rand(&rng), u2 = pz_path_rand(&rng);
					pz_hg_sample(mc.g, wi, u1, u2, d);
				}
				from = PZ_NS_FROM_NONE;
				goto roulette;
			}
		}
		cross_receivers(j, o, d, tend, beta, t, &nt);
		if (!hit)
			break;
		{
			if (w->sensor_object >= 0 && h.object == w->sensor_object)
				break;
			const struct pz_ns_object *ob = pz_ns_object_get(w->sc, h.object);
			if (!ob || ob->material < 0 || ob->material >= w->n_mat ||
			    w->mat[ob->material].kind == PZ_MAT_ABSORBER || ++depth > w->max_depth)
				break;
			double n1, n2;
			pz_path_indices(w, &h, wave, &n1, &n2);
			double u3[3] = { pz_path_rand(&rng), pz_path_rand(&rng), pz_path_rand(&rng) };
			struct pz_bsdf_sample s;
			if (pz_material_sample(&w->mat[ob->material], d, h.n, n1, n2, wave, u3, &s) != 0 ||
			    s.event == PZ_EV_ABSORB || !(s.weight > 0.0))
				break;
			beta *= s.weight;
			if (s.event == PZ_EV_SPEC_T || s.event == PZ_EV_DIFF_T)
				med = medium_after(w, &h, n2);
			memcpy(o, h.p, sizeof o);
			memcpy(d, s.wo, sizeof d);
			from = (struct pz_ns_from){ h.face, h.prim,
			                            pz_dot3(d, h.n) > 0.0 ? PZ_NS_FRONT : PZ_NS_BACK };
		}
	roulette:
		if (beta < FWD_RR * beta0) {
			if (pz_path_rand(&rng) >= 0.5)
				break;
			beta *= 2.0;
		}
	}
	for (int k = 0; k < nt; k++) {
		a->sum[t[k].bin] += t[k].v;
		a->sum2[t[k].bin] += t[k].v * t[k].v;
	}
}

/* ---------------------------------------------------------------- backward */

struct bwd_job {
	const struct pz_world *w;
	const struct pz_receiver *r;
	uint64_t seed;
};

/* One sample of every bin of the receiver: sample index s. Each bin's value
 * is the integral over the cone of L (omega . n) (for a per-sr quantity
 * divided by the projected solid angle later). */
static void backward_chunk(const struct bwd_job *j, uint64_t s, bool phot, struct acc *a)
{
	const struct pz_world *w = j->w;
	const struct pz_receiver *r = j->r;
	size_t nb = (size_t)r->nx * (size_t)r->ny;
	double st = sin(r->cone_deg * M_PI / 180.0), s2 = st * st;
	double t1[3], t2[3];
	pz_tangent_frame(r->view, t1, t2);
	int nw = w->hero_waves >= 1 && w->hero_waves <= PZ_PATH_MAXW ? w->hero_waves : 1;
	double lf = lift(r);
	for (size_t b = 0; b < nb; b++) {
		struct pz_path_rng rng = { .seed = j->seed ^ 0x5bd1e9955bd1e995ull, .stream = s * nb + b };
		int bx = (int)(b % (size_t)r->nx), by = (int)(b / (size_t)r->nx);
		double x = ((bx + pz_path_rand(&rng)) / r->nx - 0.5) * r->width;
		double y = ((by + pz_path_rand(&rng)) / r->ny - 0.5) * r->height;
		/* cosine-weighted about view within the cone: sin^2 = u s2 */
		double u1 = pz_path_rand(&rng), phi = 2.0 * M_PI * pz_path_rand(&rng);
		double ct = sqrt(fmax(0.0, 1.0 - u1 * s2)), sn = sqrt(fmax(0.0, u1 * s2));
		double om[3], o[3], d[3];
		for (int k = 0; k < 3; k++) {
			om[k] = ct * r->view[k] + sn * (cos(phi) * t1[k] + sin(phi) * t2[k]);
			o[k] = r->c[k] + x * r->ex[k] + y * r->ey[k] + lf * r->n[k];
			d[k] = -om[k];
		}
		double pdf = ct / (M_PI * s2);   /* per sr */
		double on = pz_dot3(om, r->n);
		if (!(on > 0.0) || !(pdf > 0.0))
			continue;
		double waves[PZ_PATH_MAXW], wp[PZ_PATH_MAXW];
		pz_spectrum_sample_waves_in(pz_path_rand(&rng), nw, w->wave_lo, w->wave_hi, waves, wp);
		double out[PZ_LAYER__COUNT * PZ_PATH_MAXW] = { 0 };
		pz_path_trace(w, o, d, 1.0, waves, nw, &rng, out, &a->st);
		double v = 0.0;
		for (int k = 0; k < nw; k++) {
			if (!(wp[k] > 0.0))
				continue;
			double l = 0.0;
			for (int lay = 0; lay < PZ_LAYER__COUNT; lay++)
				l += out[lay * nw + k];
			v += l / wp[k] * (phot ? PZ_KM * pz_cie_y(waves[k]) : 1.0);
		}
		v *= on / (pdf * nw);
		a->sum[b] += v;
		a->sum2[b] += v * v;
	}
}

/* ----------------------------------------------------------------- rounds */

/* Chunks of one pass, run by a few threads, merged in chunk order. */
struct pass {
	const void *job;
	int kind;                /* 0 forward, 1 backward */
	bool phot;
	uint64_t c0, nc;         /* this round's chunks */
	uint64_t photons;        /* forward: the last photon + 1 */
	struct acc *slot;        /* nc partials */
	atomic_ulong next;
	const atomic_int *cancel;
};

static void run_chunk(struct pass *p, uint64_t k)
{
	struct acc *a = &p->slot[k];
	acc_zero(a);
	uint64_t c = p->c0 + k;
	if (p->kind == 0) {
		const struct fwd_job *j = p->job;
		uint64_t end = (c + 1) * FWD_CHUNK;
		if (end > p->photons)
			end = p->photons;
		for (uint64_t i = c * FWD_CHUNK; i < end; i++)
			forward_photon(j, i, p->phot, a);
	} else {
		backward_chunk(p->job, c, p->phot, a);
	}
}

static void *pass_worker(void *arg)
{
	struct pass *p = arg;
	for (;;) {
		uint64_t k = atomic_fetch_add(&p->next, 1);
		if (k >= p->nc || (p->cancel && atomic_load(p->cancel)))
			break;
		run_chunk(p, k);
	}
	return NULL;
}

/*
** Run n_chunks chunks (in rounds of a few per thread, checking the clock and
** the cancel flag between rounds) into total. *done: chunks completed.
*/
static int run_pass(struct pass *p, uint64_t n_chunks, int threads, double time_s,
                    struct acc *total, uint64_t *done, bool *out_of_time, bool *cancelled)
{
	if (threads < 1)
		threads = 1;
	if (threads > 64)
		threads = 64;
	uint64_t per_round = (uint64_t)threads * 4u;
	p->slot = pz_calloc(per_round, sizeof *p->slot);
	if (!p->slot)
		return PZ_ERR_NOMEM;
	int rc = PZ_OK;
	for (uint64_t k = 0; k < per_round; k++)
		if (acc_init(&p->slot[k], total->n))
			rc = PZ_ERR_NOMEM;
	double t0 = pz_now_s();
	*done = 0;
	*out_of_time = *cancelled = false;
	while (rc == PZ_OK && *done < n_chunks) {
		if (p->cancel && atomic_load(p->cancel)) {
			*cancelled = true;
			break;
		}
		if (time_s > 0.0 && *done > 0 && pz_now_s() - t0 >= time_s) {
			*out_of_time = true;
			break;
		}
		p->c0 = *done;
		p->nc = n_chunks - *done < per_round ? n_chunks - *done : per_round;
		atomic_store(&p->next, 0);
		pthread_t tid[64];
		int started = 0;
		for (int t = 1; t < threads && (uint64_t)t < p->nc; t++)
			if (pthread_create(&tid[started], NULL, pass_worker, p) == 0)
				started++;
		pass_worker(p);
		for (int t = 0; t < started; t++)
			pthread_join(tid[t], NULL);
		if (p->cancel && atomic_load(p->cancel)) {
			*cancelled = true;   /* a round cut short is dropped whole */
			break;
		}
		for (uint64_t k = 0; k < p->nc; k++)
			acc_add(total, &p->slot[k]);
		*done += p->nc;
	}
	for (uint64_t k = 0; k < per_round; k++)
		acc_release(&p->slot[k]);
	pz_free(p->slot);
	p->slot = NULL;
	return rc;
}

/* Mean and standard error of a bin from n samples' sum and sum of squares,
 * times scale. */
static void bin_stats(double sum, double sum2, double n, double scale, double *v, double *e)
{
	double m = sum / n, var = sum2 / n - m * m;
	*v = m * scale;
	*e = n > 1.0 && var > 0.0 ? sqrt(var / (n - 1.0)) * scale : 0.0;
}

/* Per-bin factor from the flux tallied (W or lm) or the cone integral to the
 * receiver's quantity. */
static double quantity_scale(const struct pz_receiver *r, bool forward)
{
	double st = sin(r->cone_deg * M_PI / 180.0);
	double omega_p = M_PI * st * st * pz_dot3(r->view, r->n);
	double s = 1.0;
	if (forward) {
		double area_m2 = r->width * r->height / ((double)r->nx * r->ny) * 1e-6;
		s /= area_m2;
	}
	if (per_sr(r->quantity))
		s /= omega_p;
	return s;
}

void pz_receiver_result_release(struct pz_receiver_result *res)
{
	if (!res)
		return;
	pz_free(res->value);
	pz_free(res->err);
	res->value = res->err = NULL;
}

int pz_receiver_run(const struct pz_world *w, const struct pz_receiver *r, int n,
                    const struct pz_receiver_opts *o, struct pz_receiver_result *out,
                    struct pz_diag_list *dl)
{
	for (int k = 0; k < n; k++)
		memset(&out[k], 0, sizeof out[k]);
	char why[400];
	int nf = 0;
	int *idx = pz_calloc((size_t)(n > 0 ? n : 1), sizeof *idx);
	if (!idx) {
		pz_diag_add(dl, PZ_ERROR, PZ_ERR_NOMEM, NULL, 0, 0, "out of memory");
		return PZ_ERR_NOMEM;
	}
	int rc = PZ_OK;
	for (int k = 0; k < n && rc == PZ_OK; k++) {
		if (pz_receiver_check(&r[k], why, sizeof why)) {
			pz_diag_add(dl, PZ_ERROR, PZ_ERR_ARG, NULL, 0, 0, "%s", why);
			rc = PZ_ERR_ARG;
			break;
		}
		out[k].nx = r[k].nx;
		out[k].ny = r[k].ny;
		size_t nb = (size_t)r[k].nx * (size_t)r[k].ny;
		out[k].value = pz_calloc(nb, sizeof *out[k].value);
		out[k].err = pz_calloc(nb, sizeof *out[k].err);
		if (!out[k].value || !out[k].err) {
			pz_diag_add(dl, PZ_ERROR, PZ_ERR_NOMEM, NULL, 0, 0, "out of memory");
			rc = PZ_ERR_NOMEM;
			break;
		}
		out[k].used = pz_receiver_choose(w, &r[k], out[k].why, sizeof out[k].why);
		if (out[k].used == PZ_RCV_FORWARD) {
			if (w->n_light == 0) {
				pz_diag_add(dl, PZ_ERROR, PZ_ERR_ARG, NULL, 0, 0,
				            "receiver '%s': forward light tracing needs a light", r[k].name);
				rc = PZ_ERR_ARG;
				break;
			}
			idx[nf++] = k;
		}
	}
	/* the forward pass: one photon run for every forward receiver; the
	 * photometric receivers and the radiometric ones need runs of their own
	 * weights, so a mixed set runs twice */
	int *idx2 = pz_calloc((size_t)(nf > 0 ? nf : 1), sizeof *idx2);
	size_t *base2 = pz_calloc((size_t)(nf > 0 ? nf : 1), sizeof *base2);
	if (rc == PZ_OK && (!idx2 || !base2))
		rc = PZ_ERR_NOMEM;
	for (int ph = 0; ph < 2 && rc == PZ_OK; ph++) {
		int m = 0;
		size_t nb2 = 0;
		for (int q = 0; q < nf; q++)
			if (photometric(r[idx[q]].quantity) == (ph == 0)) {
				idx2[m] = idx[q];
				base2[m] = nb2;
				nb2 += (size_t)r[idx[q]].nx * (size_t)r[idx[q]].ny;
				m++;
			}
		if (!m)
			continue;
		struct fwd_job j = { w, r, idx2, base2, m, o->seed };
		struct acc total;
		if (acc_init(&total, nb2)) {
			acc_release(&total);
			rc = PZ_ERR_NOMEM;
			break;
		}
		struct pass p = { .job = &j, .kind = 0, .phot = ph == 0, .photons = o->photons,
		                  .cancel = o->cancel };
		uint64_t nch = (o->photons + FWD_CHUNK - 1) / FWD_CHUNK, done;
		bool oot, can;
		double t0 = pz_now_s();
		rc = run_pass(&p, nch, o->threads, o->time_s, &total, &done, &oot, &can);
		double el = pz_now_s() - t0;
		uint64_t np = done * FWD_CHUNK < o->photons ? done * FWD_CHUNK : o->photons;
		for (int q = 0; q < m && rc == PZ_OK; q++) {
			const struct pz_receiver *rr = &r[idx2[q]];
			struct pz_receiver_result *res = &out[idx2[q]];
			double sc = quantity_scale(rr, true);
			for (size_t b = 0; b < (size_t)rr->nx * (size_t)rr->ny; b++)
				if (np > 0)
					bin_stats(total.sum[base2[q] + b], total.sum2[base2[q] + b], (double)np,
					          sc, &res->value[b], &res->err[b]);
			res->samples = np;
			res->time_s = el;
			res->out_of_time = oot;
			res->cancelled = can;
			res->stats = total.st;
		}
		acc_release(&total);
	}
	pz_free(idx2);
	pz_free(base2);
	/* each backward receiver */
	for (int k = 0; k < n && rc == PZ_OK; k++) {
		if (out[k].used != PZ_RCV_BACKWARD)
			continue;
		size_t nb = (size_t)r[k].nx * (size_t)r[k].ny;
		struct bwd_job j = { w, &r[k], o->seed };
		struct acc total;
		if (acc_init(&total, nb)) {
			acc_release(&total);
			rc = PZ_ERR_NOMEM;
			break;
		}
		struct pass p = { .job = &j, .kind = 1, .phot = photometric(r[k].quantity),
		                  .cancel = o->cancel };
		uint64_t done;
		bool oot, can;
		double t0 = pz_now_s();
		rc = run_pass(&p, o->spp, o->threads, o->time_s, &total, &done, &oot, &can);
		double sc = quantity_scale(&r[k], false);
		for (size_t b = 0; b < nb && done > 0; b++)
			bin_stats(total.sum[b], total.sum2[b], (double)done, sc, &out[k].value[b],
			          &out[k].err[b]);
		out[k].samples = done;
		out[k].time_s = pz_now_s() - t0;
		out[k].out_of_time = oot;
		out[k].cancelled = can;
		out[k].stats = total.st;
		acc_release(&total);
	}
	if (rc == PZ_ERR_NOMEM)
		pz_diag_add(dl, PZ_ERROR, PZ_ERR_NOMEM, NULL, 0, 0, "out of memory");
	pz_free(idx);
	return rc;
}

/* -------------------------------------------------------------- uniformity */

static int cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return x < y ? -1 : x > y;
}

/* The ratio a / b and its first-order error. */
static void ratio(double a, double ea, double b, double eb, double *r, double *er)
{
	if (!(b > 0.0)) {
		*r = *er = 0.0;
		return;
	}
	*r = a / b;
	double ra = a > 0.0 ? ea / a : 0.0, rb = eb / b;
	*er = *r * sqrt(ra * ra + rb * rb);
}

void pz_receiver_uniformity(const struct pz_receiver_result *res, struct pz_uniformity *u)
{
	memset(u, 0, sizeof *u);
	size_t nb = (size_t)res->nx * (size_t)res->ny;
	if (!nb || !res->value)
		return;
	size_t ilo = 0, ihi = 0;
	double sum = 0.0, var = 0.0;
	double *rel = pz_malloc(nb * sizeof *rel);
	size_t nrel = 0;
	for (size_t b = 0; b < nb; b++) {
		if (res->value[b] < res->value[ilo])
			ilo = b;
		if (res->value[b] > res->value[ihi])
			ihi = b;
		sum += res->value[b];
		var += res->err[b] * res->err[b];
		if (rel && res->value[b] > 0.0)
			rel[nrel++] = res->err[b] / res->value[b];
	}
	u->mean = sum / (double)nb;
	u->mean_err = sqrt(var) / (double)nb;
	u->lo = res->value[ilo];
	u->lo_err = res->err[ilo];
	u->hi = res->value[ihi];
	u->hi_err = res->err[ihi];
	ratio(u->lo, u->lo_err, u->hi, u->hi_err, &u->minmax, &u->minmax_err);
	if (rel && nrel) {
		qsort(rel, nrel, sizeof *rel, cmp_double);
		u->rel_err_median = rel[nrel / 2];
	}
	pz_free(rel);
	int plo = 0, phi = 0;
	for (int jy = 0; jy < 3; jy++)
		for (int ix = 0; ix < 3; ix++) {
			int bx = (int)floor((1.0 + 2.0 * ix) / 6.0 * res->nx);
			int by = (int)floor((1.0 + 2.0 * jy) / 6.0 * res->ny);
			if (bx >= res->nx)
				bx = res->nx - 1;
			if (by >= res->ny)
				by = res->ny - 1;
			size_t b = (size_t)by * (size_t)res->nx + (size_t)bx;
			int k = 3 * jy + ix;
			u->pt[k] = res->value[b];
			u->pt_err[k] = res->err[b];
			if (u->pt[k] < u->pt[plo])
				plo = k;
			if (u->pt[k] > u->pt[phi])
				phi = k;
		}
	ratio(u->pt[plo], u->pt_err[plo], u->pt[phi], u->pt_err[phi], &u->nine, &u->nine_err);
}

/* ----------------------------------------------------------- from a scene */

int pz_receivers_from_scene(const struct pz_scene *s, struct pz_receiver **out, int *n,
                            struct pz_diag_list *dl)
{
	*out = NULL;
	*n = 0;
	if (!s->n_receivers)
		return 0;
	struct pz_receiver *t = pz_calloc(s->n_receivers, sizeof *t);
	if (!t) {
		pz_diag_add(dl, PZ_ERROR, PZ_ERR_NOMEM, s->name, 0, 0, "out of memory");
		return -1;
	}
	for (size_t i = 0; i < s->n_receivers; i++) {
		const struct pz_scene_receiver *sr = &s->receivers[i];
		char ptr[256], why[300];
		snprintf(ptr, sizeof ptr, "%s: /receivers/%zu", s->name, i);
		double c[3], nrm[3], xd[3], wd = sr->size[0], ht = sr->size[1];
		if (sr->object >= 0) {
			/* a face of a box or a quad: its centre, outward normal and the
			 * object's next axis as the map's x (x for +-z, y for +-x, z for +-y) */
			const struct pz_scene_object *ob = &s->objects[sr->object];
			int ax = sr->face / 2, sg = sr->face % 2 ? -1 : 1;
			int a1 = (ax + 1) % 3, a2 = (ax + 2) % 3;
			double half = ob->shape == PZ_SHAPE_QUAD ? 0.0 : 0.5 * ob->size[ax];
			double loc[3] = { 0, 0, 0 };
			loc[ax] = sg * half;
			for (int r = 0; r < 3; r++) {
				const double *row = &ob->xf[4 * r];
				c[r] = row[0] * loc[0] + row[1] * loc[1] + row[2] * loc[2] + row[3];
				nrm[r] = sg * row[ax];
				xd[r] = row[a1];
			}
			/* the map's y is n x x: for a -face flip x so y stays the next-next axis */
			if (sg < 0)
				for (int r = 0; r < 3; r++)
					xd[r] = -xd[r];
			double sx = sqrt(ob->xf[a1] * ob->xf[a1] + ob->xf[4 + a1] * ob->xf[4 + a1] +
			                 ob->xf[8 + a1] * ob->xf[8 + a1]);
			double sy = sqrt(ob->xf[a2] * ob->xf[a2] + ob->xf[4 + a2] * ob->xf[4 + a2] +
			                 ob->xf[8 + a2] * ob->xf[8 + a2]);
			if (!(wd > 0.0))
				wd = ob->size[a1] * sx;
			if (!(ht > 0.0))
				ht = ob->size[a2] * sy;
			/* the offset moves the rectangle within the face */
			double ux[3], uy[3];
			memcpy(ux, xd, sizeof ux);
			unit3(ux);
			unit3(nrm);
			cross3(nrm, ux, uy);
			for (int r = 0; r < 3; r++)
				c[r] += sr->offset[0] * ux[r] + sr->offset[1] * uy[r];
		} else {
			memcpy(c, sr->pos, sizeof c);
			memcpy(nrm, sr->normal, sizeof nrm);
			memcpy(xd, sr->xdir, sizeof xd);
		}
		struct pz_receiver *r = &t[i];
		if (pz_receiver_init(r, sr->name, c, nrm, xd, wd, ht, sr->bins[0], sr->bins[1], why,
		                     sizeof why)) {
			pz_diag_add(dl, PZ_ERROR, PZ_ERR_RANGE, ptr, 0, 0, "%s", why);
			pz_free(t);
			return -1;
		}
		r->object = sr->object >= 0 ? (int)sr->object : -1;
		r->quantity = (enum pz_rcv_quantity)sr->quantity;
		r->estimator = (enum pz_rcv_estimator)sr->estimator;
		r->cone_deg = sr->cone_deg > 0.0 ? sr->cone_deg : per_sr(r->quantity) ? 10.0 : 90.0;
		if (sr->has_view) {
			memcpy(r->view, sr->view, sizeof r->view);
			unit3(r->view);
		}
		if (pz_receiver_check(r, why, sizeof why)) {
			pz_diag_add(dl, PZ_ERROR, PZ_ERR_RANGE, ptr, 0, 0, "%s", why);
			pz_free(t);
			return -1;
		}
	}
	*out = t;
	*n = (int)s->n_receivers;
	return 0;
}
