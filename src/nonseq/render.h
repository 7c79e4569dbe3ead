/*
** The image render: backward path tracing of every pixel (path.h) plus light
** tracing (lighttrace.h), split into independent seeded chunks run on
** threads, with progress, cancellation and a time budget.
**
** Determinism. Every random number is a pure function of (seed, stream,
** index) (src/core/rng.h): a backward sample's stream is its pixel and sample
** number, a light chunk's stream its chunk number. A pixel's samples are
** added in sample order by the one job that owns the pixel; light chunks are
** reduced in chunk order after each pass. So the same seed and sample count
** give the same image bit for bit whatever the thread count, and chunks can
** be spread over machines.
**
** Stratification. A pixel's samples take the pixel position, pupil point and
** wavelength from a Halton sequence (bases 2, 3, 5, 7, 11) rotated per pixel,
** and the numbers of the first scene vertex (the light choice, light point,
** event and direction of the continuation, roulette) and the roulette of
** every later vertex from Owen-scrambled base-2 (0, 2)-sequences padded by
** index shuffles (path_qmc.h); the rest of a path is random.
**
** Passes. The render runs passes of 1, 1, 2, 4, 8, ... samples per pixel (up
** to a million paths or 8 per pixel a pass)
** until spp is reached, the time budget would be exceeded by the next pass
** (or is exceeded during one: the pixels then keep what they have), or it
** is cancelled (the same). Each pass has one job per band of rows and
** lt_chunks_per_spp light chunks per sample per pixel (and megapixel), at
** least PZ_RENDER_MIN_CHUNKS.
**
** Layers and errors. Each layer (direct, ghost, scatter and their sum) is the
** backward mean per pixel plus the light-traced mean per pixel. Its standard
** error combines the backward per-pixel second moment (over samples) and the
** light tracer's per-pixel second moment over chunks:
**   se^2 = (S2 - S1^2 / n) / (n (n - 1)) + (F2 - F1^2 / C) / (C (C - 1)).
** The sum layer uses the second moments of the per-sample (per-chunk) sums,
** so the correlation between layers is in it. The chunks are independent
** (each its own random streams and wavelength rotation), so their spread
** describes the error of the light-traced mean even though the photons
** within a chunk are stratified (wavelengths), which a per-photon variance
** would not; the floor on the chunks of a pass keeps that spread's degrees
** of freedom from being too few to trust.
*/
#ifndef PZ_NONSEQ_RENDER_H
#define PZ_NONSEQ_RENDER_H

#include <stdatomic.h>
#include <stdbool.h>
#include <stdint.h>

#include "lighttrace.h"
#include "path.h"
#include "world.h"

/* Progress: the fraction done, the seconds elapsed and the estimated seconds
 * left (NAN when unknown). Called from the thread that called pz_render. */
typedef void (*pz_render_progress_fn)(void *ud, double frac, double elapsed_s, double left_s);

struct pz_render_opts {
	uint64_t spp;             /* samples per pixel (default 16) */
	double time_s;            /* budget (0: none) */
	uint64_t seed;
	int threads;              /* <= 0: 1 */
	int lt_photons;           /* image photons per light chunk (default 4096) */
	double lt_chunks_per_spp; /* light chunks per sample per pixel and megapixel
	                           * (default 4): chunks of a pass =
	                           * ceil(lt_chunks_per_spp spp_pass nx ny / 1e6),
	                           * at least PZ_RENDER_MIN_CHUNKS */
	int flux_photons;         /* flux photons per light chunk (default 256) */
	enum pz_lens_sampling sampling; /* LENS: PUPIL (ray path), REAR or REAR_SURFACE
	                                 * (baselines); DEVICE: its whole rear opening,
	                                 * or REAR_SURFACE */
	bool all_effects;         /* DEVICE: trace every effect, even those no surface of the
	                           * world has (w->fx, world.h: the skips never change the
	                           * image; this is the check and the baseline of their cost) */
	bool first_vertex_random; /* the first scene vertex's light point, event, direction
	                           * and roulette, and every later vertex's roulette, random
	                           * instead of stratified (the first light choice stays):
	                           * the comparison of the tests and benches */
	pz_render_progress_fn progress;
	void *progress_ud;
	atomic_int *cancel;       /* set non-zero to stop (Ctrl-C); may be NULL */
};
void pz_render_opts_default(struct pz_render_opts *o);

/* Light chunks of a pass at least: the chunks' spread is the light tracer's
 * error (above), a Student t of chunks - 1 degrees of freedom. */
#define PZ_RENDER_MIN_CHUNKS 16

#define PZ_RENDER_LAYERS 4    /* direct, ghost, scatter, sum */
const char *pz_render_layer_name(int layer);

struct pz_render_result {
	int nx, ny;
	/* per layer: X, Y, Z per pixel (row-major from the top), and the standard
	 * error of Y; lux (illuminance) or W/m^2 (irradiance: Y is the integral of
	 * the spectral irradiance, X and Z are scaled alike) */
	double *xyz[PZ_RENDER_LAYERS];
	double *err[PZ_RENDER_LAYERS];
	bool stochastic[PZ_RENDER_LAYERS]; /* a layer with any nonzero error */
	uint64_t spp_done;        /* complete samples per pixel (least over pixels) */
	uint64_t chunks_done;     /* light chunks */
	uint64_t lt_splats;       /* splats of image photons (box filter: photons landed) */
	struct pz_flux flux;      /* totals of the flux photons, per photon (W or lm) */
	struct pz_path_stats stats;
	double time_s;
	bool cancelled, out_of_time;
	bool photometric;
};

/*
** Render w (committed) with o. PZ_OK (also when cancelled or out of time: the
** result holds what is done), PZ_ERR_NOMEM. pz_render_result_release frees.
*/
int pz_render(const struct pz_world *w, const struct pz_render_opts *o, struct pz_render_result *r,
              struct pz_diag_list *dl);
void pz_render_result_release(struct pz_render_result *r);

/* The mean Y of a layer over the pixel rectangle [i0, i1) x [j0, j1) and the
 * standard error of that mean (errors of pixels taken as independent). */
void pz_render_region_mean(const struct pz_render_result *r, int layer, int i0, int i1, int j0,
                           int j1, double *mean, double *se);

#endif
