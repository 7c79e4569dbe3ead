/*
** Light tracing: paths from the lights through the lens onto the sensor,
** for what a backward ray cannot find (a point lamp seen directly or through
** two specular bounces), and the flux bookkeeping of a run.
**
** Partition of path space with the backward tracer (path.h). A light path
** x0 (on a light) -> x1 -> ... -> sensor is the light tracer's, set F, when
**   (1) x1 is on the device (the light shines straight into the lens: no
**       scene vertex between the light and the lens), and
**   (2) the light is a delta light (point, spot, IES), whatever its device
**       part; or it is an area light and the device part has at least one
**       specular reflection at a refracting surface (a ghost) and no diffuse
**       event.
** Every other path is the backward tracer's; path.c skips exactly the F
** paths it could form (emission of an area light reached straight from the
** device after a ghost without a diffuse event; next-event estimation from a
** device vertex to a delta light), and delta lights cannot be hit. So every
** path is counted once. For IDEAL and LENS the lens has no solids: F is the
** delta lights shining into the entrance pupil (LENS: surface 1), mapped by
** the camera onto the sensor.
**
** Image photons. For each light, a point q is sampled uniformly on the lens's
** entrance disc (IDEAL: the entrance pupil; LENS: 1.5 times surface 1's
** aperture; DEVICE: the front optical surface's disc, 1.5 times its clear
** radius) and joined to the light: the photon carries the flux the light
** sends through dA at q, L cos(q) dA dw (area lights) or I cos(q) dA / d^2
** (delta lights), over the pdf; if its path is in F it is splatted where it
** meets the sensor, as irradiance (flux over the pixel area). In the device,
** a photon splits at each lens-surface specular event while it has fewer
** than two reflections at lens surfaces (both branches, weighted R and T), so
** every two-reflection ghost of each photon reaches the sensor with its exact
** weight.
**
** Flux photons. Emitted by pz_light_sample_emit (light chosen by its
** luminous flux) and traced through everything with Russian roulette, each
** photon's weight ends as detected (on the sensor), absorbed (by a material,
** the lens barrel, the stop, a killed lens ray, or a medium: at each free-flight
** collision the 1 - albedo part), escaped (no hit) or removed by roulette
** (killed weight less the weight added to survivors: zero on average), so the
** four add up to the emitted weight exactly. In media (the scene's, an
** object's) flux photons take free flights and scatter by the phase function;
** image photons carry only the unscattered part (the transmittance of every
** segment from the light on: what the medium scatters toward the lens is the
** backward tracer's, by its line NEE toward the lamps).
*/
#ifndef PZ_NONSEQ_LIGHTTRACE_H
#define PZ_NONSEQ_LIGHTTRACE_H

#include <stdint.h>

#include "path.h"
#include "world.h"

/* The flux bookkeeping (W, or lm for a photometric render). */
struct pz_flux {
	double source, detected, absorbed, escaped, roulette;
	uint64_t photons;
};
void pz_flux_add(struct pz_flux *a, const struct pz_flux *b);

/* One splat of a light-traced image photon: spectral irradiance value per
 * pixel and layer (before the wavelength's colour weights). */
struct pz_lt_splat {
	int pix;
	int layer;
	double e;            /* W m^-2 um^-1 */
	double wave_um;
	double wpdf;         /* 1 / pdf of the wavelength */
	int refl[2];         /* the lens surfaces (.zmx numbers) of the path's first two
	                      * reflections at lens surfaces, in path order; -1: none */
};

/* A growable list of splats. */
struct pz_lt_splats {
	struct pz_lt_splat *v;
	size_t n, cap;
};
void pz_lt_splats_release(struct pz_lt_splats *s);

/* True when the light tracer has anything to do in w (delta lights, or area
 * lights with a device that has ghosts: w->fx.ghosts). */
bool pz_lt_needed(const struct pz_world *w);

/*
** One image photon for every light of w at wave_um (pdf wpdf of the
** wavelength), random numbers from rng; its splats are appended to out. 0, or
** -1 when out cannot grow.
*/
int pz_lt_image_photon(const struct pz_world *w, double wave_um, double inv_wpdf,
                       struct pz_path_rng *rng, struct pz_lt_splats *out, struct pz_path_stats *st);

/*
** One flux photon at wave_um; its weight in the report's unit is the
** emitted spectral power times unit_w (K_m ybar / pdf for lumens, 1 / pdf
** for watts). Adds to f.
*/
void pz_lt_flux_photon(const struct pz_world *w, double wave_um, double unit_w,
                       struct pz_path_rng *rng, struct pz_flux *f, struct pz_path_stats *st);

#endif
