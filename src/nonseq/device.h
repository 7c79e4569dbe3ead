/*
** The device: the solids of a lens built from its prescription, for the
** nonsequential stage (docs/paper.md, model 3).
**
** - each lens element (a run of surfaces with glass between them) is a solid
**   bounded by its optical surfaces (user geometry, to the clear radius), its
**   edge cylinders (out to the mechanical radius: MEMA or the largest
**   semi-diameter of the element) and the flat rings between clear and
**   mechanical radius on each face, at the sag of the clear rim, so every rim
**   is one exact circle shared by two faces;
** - a cemented surface is ONE face with the two glasses on its two sides;
** - the stop is a thin plate with its hole, out to the housing radius;
** - a mirror has its substrate: rim ring, edge and a flat back;
** - coordinate breaks and tilts place everything through the sequential frames.
**
** The device frame is the sequential global frame (src/seq/trace.h: surface 1's
** vertex at the origin, +z along the axis toward the image), scaled to mm.
** pz_device_add_to_scene places it in a scene with a rigid transform.
**
** Materials are names here ("dielectric": Fresnel; "mirror"; "lens-edge": the
** paper's 50% / 50% Lambert; "mount": 1% Lambert; or a name from the mount
** file); the scene resolves them to its material table.
**
** Lens elements for media: element k (1, 2, ... from the front) is the k-th
** surface s, in surface order, that is not a coordinate break or a mirror and
** has glass after it; its glass runs from s to the next surface that is not a
** coordinate break (so a cemented doublet is two elements, and its cemented
** face bounds both). A medium placed in an element (bulk scatter, milky
** glass) is named by that surface s: every face whose side lies in the glass
** after s (the two optical surfaces, the rims and the edge cylinder) names s
** in its medium_surf, so the medium a ray enters is known from the face it
** crosses.
*/
#ifndef PZ_NONSEQ_DEVICE_H
#define PZ_NONSEQ_DEVICE_H

#include <stdbool.h>

#include "../core/diag.h"
#include "../lens/lens.h"
#include "../seq/trace.h"
#include "geom.h"
#include "mount.h"

/* One piece of geometry of a part, in the device frame (mm). */
struct pz_device_shape {
	enum pz_ns_shape shape;
	struct pz_ns_frame fr;      /* device frame; scale = mm per lens unit */
	int surf;                   /* PZ_NS_SURFACE: the lens surface of its geometry */
	double a[6];                /* parameters in the order of the pz_ns_add_* call:
	                             * surface r_in r_out; cylinder r z0 z1; annulus z0 r_in r_out;
	                             * cone r0 z0 r1 z1; rect z0 x0 x1 half_w */
	const double *mesh_v;       /* mesh (owned by the device): nv xyz, local units */
	const unsigned *mesh_tri;
	size_t mesh_nv, mesh_nt;
};

/* One object of the device: a named part with its shapes. */
struct pz_device_part {
	char name[64];
	enum pz_ns_kind kind;
	char material[32];
	int lens_surf;              /* -1 for mounts */
	int face;                   /* optical face (below), or -1 */
	int first_shape, n_shapes;
	int object;                 /* scene object id after pz_device_add_to_scene, else -1 */
};

/* An optical face: a lens surface that light crosses or reflects from. */
struct pz_device_face {
	int lens_surf;
	int part;
	bool mirror;
	bool cemented;              /* glass on both sides */
	/* Surfaces whose medium lies on each side (PZ_NS_FRONT = +z local, BACK):
	 * the index on a side is that surface's medium (pz_lens_medium_after). */
	int medium_surf[2];
	double r_in, r_clear, r_mech; /* lens units */
	const char *coating;        /* the .zmx COAT name (borrowed from the lens), or NULL */
};

struct pz_device {
	const struct pz_lens *lens;   /* borrowed: must outlive the device */
	unsigned long serial;         /* unique per build (keys the index memo) */
	struct pz_trace_sys sys;      /* geometry and frames of every surface */
	double mm;                    /* mm per lens unit */
	struct pz_device_part *part;
	int n_part;
	struct pz_device_shape *shape;
	int n_shape;
	struct pz_device_face *face;
	int n_face;
	int *path;                    /* the nominal ray path: optical faces in order */
	int n_path;
	int stop_part;                /* the stop plate part, or -1 */
	double housing_radius;        /* lens units */
	double lo[3], hi[3];          /* device-frame bounds (mm) */
	int *medium;                  /* per lens surface s: the medium in the glass after s
	                               * (an index into the owner's media table), or -1 */
	struct pz_ns_frame place;     /* the placement of the last pz_device_add_to_scene */
};

/*
** Build the device of lens (media resolved: lens->index filled) with the
** mounts of m (may be NULL). Errors (a paraxial surface, a surface without a
** semi-diameter, a mount part on a surface that does not exist) go to dl,
** named by surface or JSON pointer. 0, or -1.
*/
int pz_device_build(struct pz_device *d, const struct pz_lens *lens, const struct pz_mount *m,
                    struct pz_diag_list *dl);
void pz_device_release(struct pz_device *d);

/* Resolves a material name to the scene's material index (-1: unknown). */
typedef int (*pz_device_material_fn)(void *ud, const char *name);

/*
** Add every part as a scene object (kind, name, material, lens surface,
** optical face) with its faces, placed by place (device mm -> world mm; scale
** 1; NULL: identity). material may be NULL (every object gets -1). An unknown
** material name is an error naming the part. Records part[i].object. 0 or -1.
*/
int pz_device_add_to_scene(struct pz_device *d, struct pz_ns_scene *sc, const struct pz_ns_frame *place,
                           pz_device_material_fn material, void *ud, struct pz_diag_list *dl);

/* Refractive index on side (PZ_NS_FRONT / PZ_NS_BACK) of optical face at any
 * wavelength (um), with the lens's glass, model-glass and environment rules.
 * NaN for a bad face or an unknown glass. */
double pz_device_index(const struct pz_device *d, int face, int side, double wave_um);

/*
** Lens elements (the numbering above), from the prescription alone:
** pz_device_element_count: how many; pz_device_element: the surfaces of
** element k (1-based), first (the glass lies after it) and last, 0 or -1 for
** no such element; pz_device_element_of: the element whose two faces are the
** surfaces a and b (a < b), or -1.
*/
int pz_device_element_count(const struct pz_lens *lens);
int pz_device_element(const struct pz_lens *lens, int k, int *first, int *last);
int pz_device_element_of(const struct pz_lens *lens, int a, int b);

/*
** Put medium (>= 0, the owner's index; -1 clears) in the glass after lens
** surface surf, which must be the first surface of an element. 0, or -1.
** pz_device_medium: the medium on side (PZ_NS_FRONT / BACK) of face f, or -1;
** pz_device_medium_surface: the surface whose glass holds medium, or -1 (a
** medium the device does not hold).
*/
int pz_device_set_medium(struct pz_device *d, int surf, int medium);
int pz_device_medium(const struct pz_device *d, int face, int side);
int pz_device_medium_surface(const struct pz_device *d, int medium);

/* The optical face of a scene object (via the object table), or -1. */
int pz_device_face_of_object(const struct pz_device *d, int object);

/* The scene object of step k of the nominal ray path (d->path[k]), after
 * pz_device_add_to_scene; -1 out of range. A ray that meets any other object
 * where step k is due has left the path. */
int pz_device_path_object(const struct pz_device *d, int k);

/* The rear (last) optical surface as a disc for sampling rays from the whole
 * rear surface, in world coordinates of the last placement: centre (vertex),
 * unit axis toward the image, clear radius (mm), and the sag range along the
 * axis over the clear disc (zmin <= 0 <= zmax relative to the vertex, mm). */
struct pz_device_disc {
	double c[3], axis[3];
	double r;
	double zmin, zmax;
	int face;
};
int pz_device_rear_disc(const struct pz_device *d, struct pz_device_disc *disc);
/* The same for the first optical surface (axis toward the image). */
int pz_device_front_disc(const struct pz_device *d, struct pz_device_disc *disc);

#endif
