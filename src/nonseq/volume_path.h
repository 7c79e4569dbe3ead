/*
** Monte Carlo transport through a homogeneous medium (pmedium.h), standalone
** of the scene, so it can be tested against independent references:
**
** - a plane-parallel slab with index-matched boundaries: total diffuse
**   reflectance and transmittance under collimated or diffuse incidence
**   (free flights, HG phase sampling, albedo as weight, Russian roulette);
** - the radiance scattered toward a viewer along a ray through a medium
**   filling space lit by an isotropic point light (a lamp's halo in fog):
**   next-event estimation to the light with the transmittance of the shadow
**   segment, the scattering point drawn either by free flight or by
**   equiangular sampling toward the light (Kulla and Fajardo, "Importance
**   sampling techniques for path tracing in participating media", EGSR 2012),
**   optionally followed by further phase-sampled bounces with NEE at each.
**
** Lengths in mm, coefficients in 1/mm. Random numbers come from
** src/core/rng.h keyed by (seed, path index, dimension), so results do not
** depend on thread count or order.
*/
#ifndef PZ_NONSEQ_VOLUME_PATH_H
#define PZ_NONSEQ_VOLUME_PATH_H

#include <stdint.h>

#include "nonseq/pmedium.h"

/* Slab results: fractions of the incident flux, with their standard errors. */
struct pz_vol_slab_result {
	double r, r_se;              /* diffuse reflectance (scattered light leaving the lit face) */
	double t, t_se;              /* diffuse transmittance (scattered light leaving the far face) */
	double t_direct, t_direct_se; /* unscattered transmittance, counted (expected:
	                              * exp(-tau / mu0) collimated, 2 E3(tau) diffuse) */
	double absorbed;             /* 1 - r - t - t_direct */
	double mean_events;          /* scattering events per path */
};

/*
** n paths into a slab 0 <= z <= thickness of medium m at wave_um, entering at
** z = 0 going +z: collimated at direction cosine mu0 (0 < mu0 <= 1), or with
** diffuse (Lambertian, cosine-weighted) incidence when mu0 == 0. Russian
** roulette once the weight falls below 0.1 (survival 0.5, unbiased). Returns
** 0, or -1 for bad arguments.
*/
int pz_vol_slab_trace(const struct pz_pmedium *m, double wave_um, double thickness, double mu0,
                      long n, uint64_t seed, struct pz_vol_slab_result *out);

/*
** The dense-media estimator: the random-walk method of Fleck and Canfield
** ("A random walk procedure for improving the computational efficiency of
** the implicit Monte Carlo method", J. Comput. Phys. 54, 1984), for steady
** transport. At a collision deeper than a few transport mean free paths
** (1 / sigma_tr, sigma_tr = sigma_a + sigma_s (1 - g)) from every boundary,
** the many collisions that follow are replaced by one jump to a uniform point
** on a sphere of radius R about it, R the distance to the nearest boundary
** less a margin of 2 transport mean free paths, with the weight multiplied by
** the diffusion equation's probability of reaching the sphere before
** absorption, kR / sinh(kR), k = sqrt(3 sigma_a sigma_tr); the direction then
** is isotropic. Cost per path grows as log(tau) instead of tau^2.
**
** Why this one: it keeps the transport near boundaries exact (analogue
** flights within the margin), so Fresnel and TIR at a solid's faces, the
** light guide's mechanism, are untouched; it needs only the distance to the
** nearest boundary; and it falls back to the path tracer wherever jumps do
** not pay. Where it fails: it is the diffusion approximation inside the
** sphere, so it is biased where diffusion is (strong absorption, albedo
** below about 0.9: then few collisions happen anyway; a memory of the
** direction across the jump for strongly forward g, weakened by the margin);
** it does nothing in media thinner than a few transport mean free paths in
** their smallest dimension, where the path tracer is efficient anyway; in the
** render (path.c) the distance to the boundary is estimated by rays, exact
** for slabs and convex solids within the directions' angular gap.
*/
#define PZ_VOL_JUMP_MARGIN 2.0   /* transport mean free paths kept from boundaries */
#define PZ_VOL_JUMP_MIN 3.0      /* smallest jump radius worth it (transport mfp) */

/*
** The estimator for medium m (its method, or the automatic choice): DIFFUSION
** when the transport optical depth sigma_tr * size_mm across the medium's
** smallest dimension is at least 10 and the albedo at least 0.9, else PATH.
** why (n bytes) gets a sentence for the user ("path tracing: transport
** optical depth 0.3 across 4000 mm, albedo 0.9").
*/
enum pz_pmedium_method pz_vol_choose(const struct pz_pmedium *m, double wave_um, double size_mm,
                                     char *why, size_t n);

/* One diffusion jump from the collision at distance r_boundary from the
 * nearest boundary: 0 when it does not pay (then scatter as usual), else the
 * jump radius, with *survival the weight factor. */
double pz_vol_jump_radius(const struct pz_pmedium_coef *c, double r_boundary, double *survival);

/* pz_vol_slab_trace with an estimator: PATH (analogue, as pz_vol_slab_trace)
 * or DIFFUSION (the jumps above). */
int pz_vol_slab_trace_method(const struct pz_pmedium *m, double wave_um, double thickness,
                             double mu0, long n, uint64_t seed, enum pz_pmedium_method method,
                             struct pz_vol_slab_result *out);

/* How the scattering point along the viewing ray is drawn. */
enum pz_vol_strategy {
	PZ_VOL_FREE_FLIGHT = 0,   /* density sigma_t exp(-sigma_t t), truncated to [0, tmax] */
	PZ_VOL_EQUIANGULAR,       /* density proportional to 1 / |x(t) - light|^2 on [0, tmax] */
	PZ_VOL_EQUIANGULAR_PHASE, /* one-sample MIS (balance heuristic) of equiangular and
	                           * of the phase-line sampler below */
	PZ_VOL_EQUIANGULAR_TABLE  /* pz_vol_point_table: the render's choice */
};

/*
** Equiangular sampling of t in [0, tmax] along the ray o + t d (d unit) toward
** the point lp: the density is h / ((theta_b - theta_a) (h^2 + (t - t0)^2)),
** t0 the ray parameter of lp's foot and h its distance from the ray. Returns
** t and its pdf (1/mm) in *pdf. When lp lies on the ray's line (h == 0) the
** density degenerates; the sampler then falls back to uniform on [0, tmax].
*/
double pz_vol_equiangular(const double o[3], const double d[3], double tmax, const double lp[3],
                          double u, double *pdf);

/* The density of pz_vol_equiangular at t (0 outside [0, tmax]). */
double pz_vol_equiangular_pdf(const double o[3], const double d[3], double tmax,
                              const double lp[3], double t);

/*
** Phase-line sampling: t in [0, tmax] drawn so that the cosine mu(t) between
** the ray's direction and the direction from lp to x(t) follows HG(g)
** restricted to the range mu takes on the segment. Along the ray, in the
** equiangular variable theta, the single-scattering integrand of a point
** light is p(mu(theta)) (times transmittances): for a strongly forward phase
** function seen close to the lamp's direction it is concentrated near the
** ray's start, which equiangular sampling spreads over all of theta; this
** sampler concentrates there (its density in theta carries an extra
** |sin(scattering angle)|, so it misses the exact forward direction, which
** equiangular covers: hence the MIS of the two). Returns t and its pdf.
*/
double pz_vol_phase_line(const double o[3], const double d[3], double tmax, const double lp[3],
                         double g, double u, double *pdf);
double pz_vol_phase_line_pdf(const double o[3], const double d[3], double tmax,
                             const double lp[3], double g, double t);
/* One-sample MIS of the two: u0 picks the strategy (half each), u1 draws t;
 * *pdf is the mixture density (equiangular + phase-line) / 2 at t. */
double pz_vol_point_line(const double o[3], const double d[3], double tmax, const double lp[3],
                         double g, double u0, double u1, double *pdf);

/*
** Phase-table sampling: t in [0, tmax] drawn so that the equiangular angle
** theta (t = t0 + h tan(theta)) has a piecewise-constant density over
** PZ_VOL_TABLE_BINS equal bins of [theta_a, theta_b], each bin's value the
** larger of p(mu) at its two edges (mu = -sin(theta) the cosine between the
** ray and the direction to lp; p is monotone in it, so the value bounds p
** over the bin). In theta the single-scattering integrand of a point light is
** p(mu(theta)) times transmittances and the light's intensity (see above), so
** this sampler follows it to within the variation of p across one bin, where
** the phase-line sampler loses a factor sin(scattering angle) near the
** forward peak. pz_vol_point_table mixes it one-sample with equiangular
** (3 : 1: equiangular covers a light whose intensity, not the phase
** function, shapes the integrand); *pdf is the mixture density at t. When lp
** lies on the ray's line both fall back to uniform on [0, tmax].
*/
#define PZ_VOL_TABLE_BINS 64
double pz_vol_phase_table(const double o[3], const double d[3], double tmax, const double lp[3],
                          double g, double u, double *pdf);
double pz_vol_phase_table_pdf(const double o[3], const double d[3], double tmax,
                              const double lp[3], double g, double t);
double pz_vol_point_table(const double o[3], const double d[3], double tmax, const double lp[3],
                          double g, double u0, double u1, double *pdf);

/* A point light for the halo estimator: isotropic, intensity in W/sr (or any
 * unit: the radiance comes out in that unit per mm^2). */
struct pz_vol_point_light {
	double pos[3];
	double intensity;
};

/* Result of pz_vol_halo. */
struct pz_vol_estimate {
	double mean, se;             /* radiance estimate and its standard error */
};

/*
** Radiance arriving at o from direction -d (the viewing ray o + t d, 0 <= t <=
** tmax, d unit) scattered in a medium filling space lit by one point light:
** n independent samples. max_bounces = 1 gives single scattering only (the
** airlight integral); more adds phase-sampled bounces with NEE at each
** (unbounded space, no surfaces). The light's direct radiance is not
** included (a point light is not seen). Returns 0, or -1 for bad arguments.
*/
int pz_vol_halo(const struct pz_pmedium *m, double wave_um, const double o[3], const double d[3],
                double tmax, const struct pz_vol_point_light *light, enum pz_vol_strategy strat,
                int max_bounces, long n, uint64_t seed, struct pz_vol_estimate *out);

#endif
