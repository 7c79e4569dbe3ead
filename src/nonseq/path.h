/*
** Backward path tracing (from the sensor into the scene) with next-event
** estimation, multiple importance sampling (power heuristic, beta = 2) and
** Russian roulette, at one wavelength per path.
**
** A backward path starts with a camera ray (camera.h) carrying its weight:
** for IDEAL and LENS the ray leaves the lens into the scene; for DEVICE it
** leaves the sensor and meets every face of the device in any order, with
** deterministic Fresnel splitting (both the reflected and the refracted
** branch, each with its fraction as weight) at the first split_depth
** specular events inside the device, then one branch chosen by the fractions.
**
** Each contribution is filed by the device events of its path:
**   direct  - no reflection at a refracting lens surface, no diffuse event
**             on the device (the ray-path component);
**   ghost   - at least one specular reflection at a refracting surface,
**             no diffuse device event;
**   scatter - at least one diffuse event (Lambert, ABg) on the device
**             (edges, annuli, stop, mounts, housing).
**
** Partition with light tracing (lighttrace.h states the other half): a path
** whose first segment goes from a light straight into the device belongs to
** the light tracer when the light is a delta light (point, spot, IES) or its
** device part has a ghost event and no diffuse event. So the backward tracer
** (1) never counts emission from an area light reached straight from the
** device after a ghost event without a diffuse device event, and (2) never
** counts next-event estimation from a device vertex to a delta light. Delta
** lights cannot be hit by backward rays. Every other path is the backward
** tracer's alone.
*/
#ifndef PZ_NONSEQ_PATH_H
#define PZ_NONSEQ_PATH_H

#include <stdbool.h>
#include <stdint.h>

#include "path_qmc.h"
#include "world.h"

enum pz_layer { PZ_LAYER_DIRECT = 0, PZ_LAYER_GHOST, PZ_LAYER_SCATTER, PZ_LAYER__COUNT };

/* Counter-based random numbers of one path: (seed, stream) fixed per camera
 * sample, index counting dimensions; number k is pz_rng_uniform(seed, stream,
 * k). key and keyed are the stream's key, made on the first draw (a new rng
 * is { .seed = ..., .stream = ... }, the rest zero). */
struct pz_path_rng {
	uint64_t seed, stream, index;
	uint64_t key;
	bool keyed;
};
double pz_path_rand(struct pz_path_rng *r);

/* Segment and event counts (for the speed report). */
struct pz_path_stats {
	uint64_t segments, nee, splits;
	uint64_t vol_events;   /* scattering (or absorbing) collisions in media */
	uint64_t jumps;        /* dense-media diffusion jumps (volume_path.h) */
};

#define PZ_PATH_MAXW 8

/*
** Trace one backward path from the world-space ray (o, d) leaving the lens
** (IDEAL, LENS) or the sensor (DEVICE) with weight w at the nw wavelengths
** waves (1 <= nw <= PZ_PATH_MAXW; hero wavelengths: the path's directions and
** materials are those of waves[0], the lights are evaluated at every one, so
** nw > 1 only where nothing on the path disperses). Adds the spectral
** irradiance estimate (W m^-2 um^-1: w times the radiance found) per layer
** and wavelength to out[layer * nw + k].
*/
void pz_path_trace(const struct pz_world *w, const double o[3], const double d[3], double weight,
                   const double *waves, int nw, struct pz_path_rng *rng, double *out,
                   struct pz_path_stats *st);

/*
** pz_path_trace of a camera ray, with two refinements the render uses:
** - cam_pdf > 0 (a DEVICE camera ray from the sensor drawn with that
**   solid-angle pdf): an area light that the ray's first segment reaches (a
**   bare sensor seeing a lamp around the lens, no device event) is weighted
**   by the power heuristic against the next-event estimate from the sensor
**   point that the render adds (render.c), instead of taking full weight:
**   the camera ray alone finds a small lamp so seldom that each find is a
**   firefly. 0: as pz_path_trace.
** - qmc (NULL: none): the path's stratified numbers (path_qmc.h), used at
**   each scene vertex of the camera path (the branch that leaves the lens;
**   the reflected branches of a Fresnel split draw random numbers) instead
**   of random numbers: at PZ_QMC_LIGHT the light choice of the next-event
**   estimate, PZ_QMC_POINT two for the light point (pz_light_sample_li's
**   u), PZ_QMC_BSDF three for the continuation (pz_material_sample's u: the
**   event, then the direction), PZ_QMC_ROULETTE one for a Russian roulette
**   there. Where it gives NAN: a random number.
*/
void pz_path_trace_camera(const struct pz_world *w, const double o[3], const double d[3],
                          double weight, double cam_pdf, const struct pz_path_qmc *qmc,
                          const double *waves, int nw, struct pz_path_rng *rng, double *out,
                          struct pz_path_stats *st);

/* Nothing between p and the point at distance dist along unit d (the end
 * point's own surface, at dist, does not block). */
bool pz_path_visible(const struct pz_world *w, const double p[3], const double d[3], double dist,
                     const struct pz_ns_from *from);

/* Index on the two sides of a hit (n1: the side the ray arrives from). */
void pz_path_indices(const struct pz_world *w, const struct pz_ns_hit *h, double wave_um,
                     double *n1, double *n2);

/*
** The dense-media jump (volume_path.h) at the collision x reached along d in
** a medium of coefficients mc, for light tracing too (the diffusion Green's
** function is symmetric): the sphere about the walk's mean drift, radius from
** the distance to the nearest surface (estimated by rays). Returns true after
** moving x, drawing an isotropic d and multiplying *beta by the survival;
** false when no jump pays (then scatter as usual). probe_p, *probe_d: the
** last probe of this path (start with *probe_d = INFINITY): *probe_d > 0 is
** the 14-ray estimate of the distance from probe_p to the nearest surface
** (no surface lies within 0.8 of it, for slabs and convex solids, as the
** jumps assume; it stays valid after a jump from probe_p), *probe_d < 0 minus
** an upper bound of it (a probe stopped early, once it showed no jump pays).
** A failed probe is repeated only 2 transport mean free paths further on.
*/
bool pz_path_medium_jump(const struct pz_world *w, const struct pz_pmedium_coef *mc, double x[3],
                         double d[3], double *beta, double probe_p[3], double *probe_d,
                         struct pz_path_rng *rng, struct pz_path_stats *st);

/* The medium (an index of w->media, or -1: clear) a ray is in after it is
 * transmitted through the hit h into the side of index n2, by the rules of
 * world.h (the path tracer's and the light tracer's one rule). */
int pz_path_medium_after(const struct pz_world *w, const struct pz_ns_hit *h, double n2);

#endif
