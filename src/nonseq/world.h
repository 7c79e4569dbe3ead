/*
** The world a render traces: the Embree scene (scene meshes, area-light
** quads and, for the device model, the lens's solids and the sensor plate),
** the materials its objects use, the lights, the camera (one of the three
** lens models) and the sensor, and the rigid placement of the device frame
** in the world.
**
** Built either from a scene file (pz_world_from_scene: the CLI's way) or by
** hand (pz_world_init, then the pz_world_add_* calls and pz_world_commit:
** the tests' way).
*/
#ifndef PZ_NONSEQ_WORLD_H
#define PZ_NONSEQ_WORLD_H

#include <stdbool.h>
#include <stdint.h>

#include "../core/diag.h"
#include "camera.h"
#include "device.h"
#include "geom.h"
#include "light.h"
#include "material.h"
#include "pmedium.h"
#include "sensor.h"

struct pz_scene; /* io/scene.h */
struct pz_glass; /* lens/glass.h */

/*
** What a device run can produce, from the materials of its objects
** (pz_world_commit fills it; docs/paper.md, model 3). A run traces only the
** effects some surface of the world has: without a lens face that can reflect
** (partly, or by total internal reflection) no ghost exists, so area lights
** are not light-traced (their light-traced paths are ghosts only,
** lighttrace.h); without an object where a Fresnel split can branch, no
** split is computed. Each skip leaves the image bit for bit what it would be
** (the skipped work cannot add to it); pz_render_opts.all_effects turns the
** skips off. The counts are for the report. A caller that changes a
** material after the commit in a way that adds an effect (a reflectance
** where there was none) calls pz_world_effects_find again.
*/
struct pz_world_effects {
	int n_lens_faces;     /* refracting lens faces (lens-surface objects) */
	int n_reflect;        /* of them: those that reflect part of the light (an index
	                       * step with Fresnel, a coating, a fixed, mirror or ABg
	                       * material with R > 0) */
	int n_tir;            /* of them: those that reflect only by total internal
	                       * reflection (R = 0 but an index step) */
	int n_split;          /* device objects where a Fresnel split can branch */
	int n_scatter;        /* device objects of a scattering material (Lambert, ABg) */
	int n_area, n_delta;  /* area and delta (point, spot, IES) lights */
	int n_media;
	bool ghosts;          /* a lens face can reflect: ghosts exist */
	bool split;           /* Fresnel splitting of the first device events runs */
	bool scatter;         /* a device object scatters */
	bool media;           /* a participating medium exists */
};

enum pz_quantity { PZ_ILLUMINANCE = 0, PZ_IRRADIANCE };

struct pz_world {
	struct pz_ns_scene *sc;
	struct pz_material *mat;      /* owned table; objects index it */
	double *mat_index;            /* per material: index of the far (back) side, 1 if none */
	const struct pz_glass **mat_glass; /* per material: the catalogue glass of the far
	                               * side (borrowed), or NULL: mat_index then */
	int n_mat, cap_mat, cap_mat_glass;
	struct pz_light *light;       /* owned table (pz_light_release on each) */
	int n_light, cap_light;
	double *light_cdf;            /* light selection by luminous flux, n_light */
	double delta_share;           /* the delta lights' share of that selection */
	int *obj_light;               /* per scene object: the area light it is, or -1 */
	int *obj_scene;               /* per scene object: 1 a scene object, 0 device/sensor */
	int n_obj_map;
	int sensor_object;            /* DEVICE: the sensor plate's object, else -1 */
	int sensor_face;
	double sensor_normal[3];      /* world: the plate's face normal */
	/* the camera and the device (device frame -> world) */
	struct pz_camera cam;
	struct pz_ns_frame place;     /* device frame -> world (scale 1) */
	struct pz_device dev;
	/* the device's front disc and a basis across it (light tracing starts
	 * image photons there), set with the camera; front_ok false: none */
	struct pz_device_disc front;
	double front_e1[3], front_e2[3];
	bool front_ok;
	bool has_device;
	struct pz_lens *lens;         /* owned: the refocused prescription, or NULL */
	struct pz_mount *mount;       /* owned: the mount description, or NULL */
	struct pz_sensor sensor;
	enum pz_model model;
	enum pz_quantity quantity;
	/* render settings */
	int max_depth, rr_depth;
	int n_waves;                  /* spectral nodes of the lens camera */
	int hero_waves;               /* wavelengths per backward path (1 where the camera
	                               * or a material disperses) */
	double wave_lo, wave_hi;      /* sampled range (um) */
	int split_depth;              /* DEVICE: Fresnel splitting at the first this many events */
	bool no_halo_strategy;        /* media: no halo strategy (path.c), for the tests'
	                               * comparison of the estimators; false by default */
	/* what the scene contains, for the automatic model and to skip effects */
	bool any_coating;
	struct pz_world_effects fx;   /* set by pz_world_commit (before: every effect on) */
	char lens_name[128];
	void **owned;                 /* IES files to free */
	int n_owned, cap_owned;
	void **bufs;                  /* arrays to free (mesh-light triangles) */
	int n_bufs, cap_bufs;
	/* participating media (pmedium.h): one may fill the space outside solids,
	 * others fill the inside of closed scene objects */
	struct pz_pmedium *media;      /* owned table */
	int n_media, cap_media;
	int fill_medium;              /* the medium outside solids, or -1 (clear) */
	int *obj_medium;              /* per object id: the medium inside it, or -1 */
	int n_obj_medium;
	bool spectral_media;          /* a medium varies with wavelength (one per path then) */
	int *medium_method;           /* per medium: the estimator used (enum pz_pmedium_method,
	                               * PATH or DIFFUSION), set by pz_world_choose_methods */
	double *medium_size;          /* per medium: its smallest extent (mm), 0 unknown */
	int n_medium_arrays;
};

/* An empty world with a new Embree scene; the camera is set later. 0 or -1. */
int pz_world_init(struct pz_world *w, struct pz_diag_list *dl);
void pz_world_release(struct pz_world *w);

/* Add a material (copied); its index, or -1. */
int pz_world_add_material(struct pz_world *w, const struct pz_material *m);
/* Make the far side of material k the catalogue glass g (borrowed: it must
 * outlive w), for its index at every wavelength. 0 or -1. */
int pz_world_set_material_glass(struct pz_world *w, int k, const struct pz_glass *g);
/* The index of the far side of material k at wave_um: its glass's catalogue
 * formula (relative to air at the glass's reference temperature, 1 atm: the
 * catalogue as listed), else the fixed index; 1 out of range. */
double pz_world_material_index(const struct pz_world *w, int k, double wave_um);
/* Add a scene mesh object (world mm, nv vertices, nt triangles) with a
 * material; emit >= 0: it is area light number emit. Its object id, or -1. */
int pz_world_add_mesh(struct pz_world *w, const char *name, const double *v, size_t nv,
                      const unsigned *tri, size_t nt, int material, int emit);
/* Add a light (copied, then prepared); rectangle lights also get a quad of
 * absorber in the scene so that backward rays can hit them. Index or -1 with
 * why in dl. */
int pz_world_add_light(struct pz_world *w, const struct pz_light *l, struct pz_diag_list *dl);

/*
** Set the camera: the model, the device placement, the sensor. For IDEAL c is
** a prepared ideal camera; for LENS a lens camera; for DEVICE the device is
** built from lens with mounts m (may be NULL) and added to the scene with a
** sensor plate. The camera is moved into w (do not release c). 0 or -1.
*/
int pz_world_set_camera(struct pz_world *w, struct pz_camera *c, const struct pz_ns_frame *place,
                        const struct pz_sensor *s, const struct pz_mount *m,
                        struct pz_diag_list *dl);

/* Build the BVH and the light-selection table, and find the effects the
 * world can produce (w->fx, pz_world_effects_find). 0 or -1. */
int pz_world_commit(struct pz_world *w, struct pz_diag_list *dl);

/* The effects of w (see struct pz_world_effects) from its objects'
 * materials, its device's indices over the sampled spectrum, its lights and
 * media. For a model other than DEVICE only the light and media counts. */
void pz_world_effects_find(const struct pz_world *w, struct pz_world_effects *fx);
/* Every effect on (what a run without skips traces). */
void pz_world_effects_all(struct pz_world_effects *fx);
/* One line saying which effects a device run traces and which it skips and
 * why, e.g. "ghosts (12 reflecting faces), scatter (9 scattering parts),
 * media skipped: none in the scene". */
void pz_world_effects_report(const struct pz_world_effects *fx, char *buf, size_t n);

/*
** The world of a scene file (assets loaded; catalogue glasses looked up by
** pz_scene_resolve_glass, else a material naming a glass has index 1.5, a
** warning): materials, meshes, lights (IES
** files read), the camera of the model asked (AUTO: the least the scene
** needs, pz_world_auto_model; w->model says which), the sensor. lens: the
** scene's prescription read with its glasses resolved (borrowed; NULL when the
** scene has none), refocused here to the scene's focus distance unless it
** keeps the lens as built. 0, or -1 with diagnostics.
*/
int pz_world_from_scene(struct pz_world *w, const struct pz_scene *s, const struct pz_lens *lens,
                        enum pz_model model, struct pz_diag_list *dl);

/* The least model the scene needs: no prescription -> IDEAL; a prescription
 * with a mount file (mounts and their scatter materials), coated surfaces
 * (COAT) or a medium in a lens element (lensmedia.h) -> DEVICE; else LENS.
 * (The scene's own materials, Lambert walls and the like, are the scene's,
 * not the device's.) */
enum pz_model pz_world_auto_model(const struct pz_scene *s, const struct pz_lens *lens);

/* Point and direction, device frame <-> world. */
void pz_world_to_world(const struct pz_world *w, const double p[3], const double d[3],
                       double wp[3], double wd[3]);
void pz_world_to_device(const struct pz_world *w, const double wp[3], const double wd[3],
                        double p[3], double d[3]);

/*
** Media. pz_world_add_medium copies a checked medium and returns its index (or
** -1); pz_world_set_fill_medium makes it fill the space outside solids (-1:
** clear); pz_world_set_object_medium puts it inside the closed object obj
** (a path transmitted into obj through its front side is in it until it
** leaves through a back side; the object's material still decides
** refraction and Fresnel). Transport rules, path.c: a transmission into a
** solid without a medium whose index is not 1 (glass) clears the medium;
** one out of a solid into index 1 returns to the fill medium.
*/
int pz_world_add_medium(struct pz_world *w, const struct pz_pmedium *m);
void pz_world_set_fill_medium(struct pz_world *w, int medium);
int pz_world_set_object_medium(struct pz_world *w, int obj, int medium);
/* The medium inside object obj, or -1. */
int pz_world_object_medium(const struct pz_world *w, int obj);
/* The smallest extent (mm) of medium k, for the choice below (0: unknown). */
int pz_world_set_medium_size(struct pz_world *w, int k, double size_mm);
/* Decide each medium's estimator (pz_vol_choose at 0.55 um over its size:
 * from the scene, the smallest extent of the object it fills, or the largest
 * of the box of all objects for the scene's medium); pz_world_from_scene calls it; a hand-built world without it
 * traces every medium with the path tracer. 0 or -1. */
int pz_world_choose_methods(struct pz_world *w);
/* Whether medium k is traced by diffusion jumps (pz_world_choose_methods). */
bool pz_world_medium_dense(const struct pz_world *w, int k);
/* The sentence saying which estimator medium k uses and why. */
void pz_world_medium_report(const struct pz_world *w, int k, char *buf, size_t n);

/* Object obj is part of the device or the sensor plate (not of the scene). */
static inline bool pz_world_is_device_object(const struct pz_world *w, int obj)
{
	return obj >= 0 && obj < w->n_obj_map && !w->obj_scene[obj];
}

/* Pick a light for u in [0,1): its index and selection probability. -1 when none. */
int pz_world_pick_light(const struct pz_world *w, double u, double *prob);
double pz_world_light_prob(const struct pz_world *w, int light);
/* Pick a light for the surface point x, whose face turned to the arriving ray
 * has the normal n (NULL when it also transmits): the area lights keep their
 * flux probability (pz_world_light_prob, which the MIS of an emitter hit by a
 * BSDF ray uses); the delta lights share theirs in proportion to their
 * unoccluded illuminance at x (the cosine at n included) as
 * pz_light_pick_weight estimates it: exact for point and spot lights, from a
 * cheap table for IES lamps (not exact; unbiased because the table's floor
 * keeps every IES lamp's weight > 0 wherever the cosine is). In a room of six
 * lamps the flux pick spends most shadow rays on lamps far away or aimed
 * elsewhere. Its index and probability, -1 when none. */
int pz_world_pick_light_at(const struct pz_world *w, const double x[3], const double n[3],
                           double u, double *prob);

#endif
