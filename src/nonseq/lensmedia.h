/*
** Media inside lens elements (bulk scatter, "milky" glass) for the device
** model: the scene's "media" entries that name a lens element ("element" or
** "surfaces", man/petzval-scene.5) placed in the device, and the free flight
** of a light-traced photon through them.
**
** Transport (path.c for backward paths, lighttrace.c for photons): a ray
** transmitted through a device face into the glass of an element holding a
** medium is in that medium (pz_device_medium: the face's side names the
** element) until it is transmitted out; the glass's index (its catalogue
** dispersion) and the Fresnel boundaries apply at every face as without the
** medium. A scattering event in the glass is a diffuse device event: the path
** goes to the scatter layer (path.h), never to direct or ghost. Inside glass
** every shadow ray ends on the element's own faces, so neither tracer does
** next-event estimation from a point in a lens medium.
*/
#ifndef PZ_NONSEQ_LENSMEDIA_H
#define PZ_NONSEQ_LENSMEDIA_H

#include <stdbool.h>

#include "../core/diag.h"
#include "path.h"
#include "world.h"

struct pz_scene;

/*
** Place the scene's lens-element media (media k of the scene is medium k of
** w, as pz_world_from_scene adds them) in w's device, after the camera is
** set: each element checked against lens (the prescription of the scene),
** located errors for an element that does not exist, two surfaces that do not
** bound one element, or two media in one element; each medium's size for the
** estimator choice is its element's axial thickness, and the estimators are
** chosen again. With a model other than DEVICE the lens media are ignored,
** with a warning. 0, or -1 with diagnostics in dl.
*/
int pz_world_lens_media(struct pz_world *w, const struct pz_scene *s, const struct pz_lens *lens,
                        struct pz_diag_list *dl);

/* True when the scene has a medium in a lens element (the automatic model is
 * then DEVICE). */
bool pz_scene_has_lens_media(const struct pz_scene *s);

/* Medium k is in a lens element of w's device. */
bool pz_world_medium_in_lens(const struct pz_world *w, int k);

/* Where medium k is, for the report: "fills the scene", "inside lens element
 * 1, surfaces 1-2" or "inside an object", written to buf (n bytes); buf. */
const char *pz_world_medium_place(const struct pz_world *w, int k, char *buf, size_t n);

/*
** One free flight of a photon of weight *beta in medium k at wave_um from o
** along the unit direction d, over the segment to the next surface at tseg:
** analogue distance sampling with the albedo as weight. Returns false when the
** photon reaches the surface (nothing changes); true when it scatters: o moves
** to the event, d is the new direction (Henyey-Greenstein), *beta is times
** the albedo, and *absorbed (may be NULL) gets the weight lost to absorption.
*/
bool pz_medium_flight(const struct pz_world *w, int k, double wave_um, double tseg, double o[3],
                      double d[3], double *beta, double *absorbed, struct pz_path_rng *rng);

/* The lens medium a photon is in after transmission through the device hit h
 * (the element on the side it enters), or -1. */
int pz_world_lens_medium_after(const struct pz_world *w, const struct pz_ns_hit *h);

#endif
