/*
** Receivers: virtual luminance (or illuminance) meters on a rectangle of the
** scene, usually a face of an object (the output face of a light guide), read
** out as a map of bins, the way backlight design tools report a light guide.
**
** A receiver is a rectangle (centre c, unit axes ex, ey, its normal n = ex x
** ey pointing toward the viewer) divided into nx x ny bins, a viewing
** direction v (default n) and a cone half-angle about v. It does not block
** light: it sits a hair (1e-3 mm or more, receiver.c) in front of the face
** it is on and measures what crosses it toward +n.
**
** Quantities, per bin (A the bin's area, Omega_p = pi sin^2(cone) (v . n)
** the projected solid angle of the cone seen from the plane):
**   luminance   (cd/m^2) and radiance (W m^-2 sr^-1): the flux crossing the
**               bin within the cone / (A Omega_p), i.e. the radiance averaged
**               over the bin and over the cone weighted by the cosine to n
**               (for a 10 deg cone within 0.8% of the plain average);
**   illuminance (lx) and irradiance (W m^-2): the flux crossing the bin
**               within the cone / A (a cone of 90 deg: all of it).
** Photometric quantities weigh the spectrum by the CIE 1931 ybar with Km =
** 683.002 lm/W (src/core/spectrum.h) over the world's wavelength range.
**
** Two estimators of the same quantity:
**   forward  - light tracing: photons from the lights (by luminous flux),
**              through Fresnel, TIR, the materials and the media (free
**              flights, HG phase sampling, and in a medium whose estimator is
**              the dense one the diffusion jumps of volume_path.h), tallied
**              where they cross a receiver within its cone. One photon run
**              serves every forward receiver. Efficient where light reaches
**              the receiver only through refracting faces (a light guide fed
**              through its edge: next-event estimation from inside cannot see
**              the LEDs), dense or not;
**   backward - a virtual luminance meter: per bin, a point on the bin and a
**              direction in the cone (cosine-weighted about v), then a
**              backward path (path.h: NEE, MIS, media with their estimators).
**              Efficient where lights are seen from the medium (fog in a room,
**              a diffuser lit from behind).
** Both estimate the same integral, so they agree within their errors where
** both converge (tests/unit/test_receiver.c checks it).
**
** Bins: value[by * nx + bx], bx along ex from -w/2, by along ey from -h/2
** (so row 0 is the -ey edge: an image shows it at the bottom).
*/
#ifndef PZ_NONSEQ_RECEIVER_H
#define PZ_NONSEQ_RECEIVER_H

#include <stdatomic.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "../core/diag.h"
#include "path.h"
#include "world.h"

enum pz_rcv_quantity {
	PZ_RCV_LUMINANCE = 0,  /* cd/m^2 */
	PZ_RCV_ILLUMINANCE,    /* lx */
	PZ_RCV_RADIANCE,       /* W m^-2 sr^-1 */
	PZ_RCV_IRRADIANCE      /* W m^-2 */
};

enum pz_rcv_estimator {
	PZ_RCV_AUTO = 0,       /* chosen per receiver from its medium (pz_receiver_choose) */
	PZ_RCV_FORWARD,
	PZ_RCV_BACKWARD
};

#define PZ_RCV_MAX_BINS 1048576

struct pz_receiver {
	char name[64];
	double c[3];           /* centre (world mm), on the face */
	double ex[3], ey[3];   /* unit, orthogonal: the map's x and y */
	double n[3];           /* unit, ex x ey: toward the viewer */
	double width, height;  /* mm, along ex and ey */
	int nx, ny;            /* bins */
	double view[3];        /* unit: toward the viewer; v . n >= cos(90 deg - cone) */
	double cone_deg;       /* half-angle about view, (0, 90] */
	enum pz_rcv_quantity quantity;
	enum pz_rcv_estimator estimator;   /* asked (AUTO: chosen) */
	int object;            /* the world object whose face it is on, or -1 (free plane) */
};

/* Set r to a receiver (name may be NULL) from its centre, normal and x
 * direction (projected orthogonal to the normal), size and bins; view = n,
 * cone 10 deg, luminance, AUTO, no object. 0, or -1 with why for bad values
 * ("receiver 'top': ..."). */
int pz_receiver_init(struct pz_receiver *r, const char *name, const double c[3],
                     const double normal[3], const double xdir[3], double width, double height,
                     int nx, int ny, char *why, size_t nwhy);

/* Check r's fields (after changing view, cone or the others by hand): 0, or
 * -1 with why. */
int pz_receiver_check(const struct pz_receiver *r, char *why, size_t nwhy);

/*
** The estimator for r in w: r->estimator when asked for; else FORWARD when the
** medium behind the receiver (the one inside its object) fills a refracting
** solid (index above 1: its light enters through Fresnel and TIR at faces
** that next-event estimation from inside cannot see through, so backward
** paths must find the lights by chance: a light guide fed through its edge);
** BACKWARD otherwise (clear space, fog and other media the lights are seen
** from). Either way a medium is traced by its own estimator (the path tracer,
** or the diffusion jumps where pz_vol_choose finds it dense from its optical
** depth and albedo). Density alone does not make forward pay: a dense slab
** under a large emitter is faster backward, the meter's paths finding the
** emitter as soon as they leave (a 2 mm slab of transport optical depth 16
** over a 60 mm panel, 10 x 10 mm receiver: the meter reached 10% error in
** 0.1 s, light tracing 7.7% in 8 s). why (n bytes) gets a sentence for the
** user.
*/
enum pz_rcv_estimator pz_receiver_choose(const struct pz_world *w, const struct pz_receiver *r,
                                         char *why, size_t n);

struct pz_receiver_opts {
	uint64_t photons;      /* forward: photons for the whole run (default 1 << 20) */
	uint64_t spp;          /* backward: samples per bin (default 256) */
	double time_s;         /* > 0: each estimator's pass stops after this, keeping
	                        * what is done (then fewer photons or samples) */
	uint64_t seed;
	int threads;           /* >= 1; results do not depend on it */
	const atomic_int *cancel;   /* non-zero: stop soon, keeping what is done */
};
void pz_receiver_opts_default(struct pz_receiver_opts *o);

struct pz_receiver_result {
	int nx, ny;
	double *value;         /* per bin, in the receiver's quantity */
	double *err;           /* its standard error */
	enum pz_rcv_estimator used;
	char why[400];         /* pz_receiver_choose's sentence */
	uint64_t samples;      /* forward: photons traced; backward: samples per bin */
	double time_s;         /* of its pass (forward receivers share one) */
	bool out_of_time, cancelled;
	struct pz_path_stats stats;
};

/*
** Compute n receivers' maps in w: the forward ones from one shared photon run,
** each backward one by its own meter. out[k] is filled for every receiver
** (release each with pz_receiver_result_release, also on error). PZ_OK,
** PZ_ERR_ARG (a receiver fails pz_receiver_check, or no lights for a forward
** receiver), PZ_ERR_NOMEM, with diagnostics.
*/
int pz_receiver_run(const struct pz_world *w, const struct pz_receiver *r, int n,
                    const struct pz_receiver_opts *o, struct pz_receiver_result *out,
                    struct pz_diag_list *dl);
void pz_receiver_result_release(struct pz_receiver_result *res);

/*
** Uniformity of a map: its lowest and highest bin, min/max, and the 9-point
** figure: min/max of the bins holding the 3 x 3 points at 1/6, 1/2 and 5/6 of
** the width and height (as backlight datasheets quote it, e.g. VESA FPDM
** 306-1's 9 points). Errors by first-order propagation of the bins' standard
** errors (a ratio's relative error is the root sum of squares of its two
** terms'); min and max over noisy bins are biased apart by about their errors,
** so min/max is pessimistic until the errors are small.
*/
struct pz_uniformity {
	double mean, mean_err;            /* over the bins */
	double lo, lo_err, hi, hi_err;    /* lowest and highest bin */
	double minmax, minmax_err;
	double pt[9], pt_err[9];          /* the 9 points: pt[3 * j + i], i along x, j along y */
	double nine, nine_err;
	double rel_err_median;            /* median relative error of the bins */
};
void pz_receiver_uniformity(const struct pz_receiver_result *res, struct pz_uniformity *u);

/* "luminance", "cd/m^2", ...; "forward", "backward". */
const char *pz_rcv_quantity_name(enum pz_rcv_quantity q);
const char *pz_rcv_quantity_unit(enum pz_rcv_quantity q);
const char *pz_rcv_estimator_name(enum pz_rcv_estimator e);

struct pz_scene;
/*
** The receivers of a scene file (its "receivers" array, src/io/scene.h) in
** world coordinates; *out pz_malloc'd (n may be 0: NULL). 0, or -1 with
** diagnostics.
*/
int pz_receivers_from_scene(const struct pz_scene *s, struct pz_receiver **out, int *n,
                            struct pz_diag_list *dl);

#endif
