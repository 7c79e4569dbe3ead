/*
** The scene file (JSON, man/petzval-scene.5) as plain data: named materials, objects
** (a mesh file or a built-in shape, a transform, a material), lights, the camera (a
** lens and its pose and focus), the sensor and the render settings.
**
** Units inside: world lengths in millimetres (the file's "units" says whether its world
** lengths are mm or m; the reader converts), lens and sensor lengths in mm, angles in
** degrees as written (converted where a field says rad), wavelengths in um.
** Reading is pure (no file is opened except the scene file itself and the bases it
** "extends"); pz_scene_load_assets() loads the meshes. The lens (.zmx) and the IES
** files are read by their own readers from the resolved paths given here.
**
** Diagnostics name the file and the key as a JSON pointer (RFC 6901), as
** "room.json: /lights/2/power: error: expected a positive number, got -3": the
** pz_diag's file field holds "room.json: /lights/2/power" and line/col are 0. A JSON
** syntax error gives "room.json:12:5: error: ...". Unknown keys are warnings.
*/
#ifndef PZ_IO_SCENE_H
#define PZ_IO_SCENE_H

#include <stddef.h>
#include <stdint.h>

#include "core/diag.h"
#include "io/mesh.h"

struct pz_glass;          /* lens/glass.h */
struct pz_glass_library;

/* ---------------------------------------------------------------- materials */

enum pz_scene_mat_kind {
	PZ_SMAT_ABSORBER = 0,  /* black: absorbs everything */
	PZ_SMAT_LAMBERT,       /* diffuse reflectance r, diffuse transmittance t */
	PZ_SMAT_MIRROR,        /* specular reflectance r */
	PZ_SMAT_DIELECTRIC,    /* Fresnel interface to index n (or glass) */
	PZ_SMAT_FIXED,         /* specular reflectance r and transmittance t, fixed */
	PZ_SMAT_COATING,       /* quarter-wave single layer of index n_layer at design_um
	                        * on a substrate of index n (or glass) */
	PZ_SMAT_ABG            /* ABg scatter (a, b, g) on a specular base of reflectance r */
};

struct pz_scene_material {
	char *name;
	enum pz_scene_mat_kind kind;
	double r, t;           /* reflectance, transmittance in [0, 1], r + t <= 1 */
	double n;              /* index of the far side (dielectric, coating, fixed; fixed
	                        * defaults to 1); 0: see glass */
	char *glass;           /* glass name for n (resolved with the lens's catalogues), or NULL */
	const struct pz_glass *glass_data; /* that glass, set by pz_scene_resolve_glass
	                        * (borrowed from its library), or NULL */
	double n_layer;        /* coating layer index */
	double design_um;      /* coating design wavelength (um) */
	double abg_a, abg_b, abg_g;
	int two_sided;         /* lambert/mirror/absorber: both sides behave alike (default 1) */
};

/* ---------------------------------------------------------------- objects */

enum pz_scene_shape {
	PZ_SHAPE_FILE = 0,     /* a mesh file (STL, OBJ, PLY, glTF) */
	PZ_SHAPE_BOX,          /* size[0..2]; inward normals when inward (a room) */
	PZ_SHAPE_QUAD,         /* size[0..1] in z = 0, normal +z */
	PZ_SHAPE_DISC,         /* radius size[0] in z = 0, normal +z */
	PZ_SHAPE_SPHERE,       /* radius size[0] */
	PZ_SHAPE_CYLINDER      /* radius size[0], height size[1] along z, capped */
};

struct pz_scene_object {
	char *name;            /* "object N" (0-based) when the file gives none */
	enum pz_scene_shape shape;
	char *path;            /* PZ_SHAPE_FILE: resolved relative to the scene file */
	double file_scale_mm;  /* PZ_SHAPE_FILE: mm per file unit (its "units" key) */
	double size[3];        /* world mm */
	int segments;          /* disc, sphere, cylinder: segments around (default 48) */
	int inward;
	double xf[12];         /* object to world, 3x4 row-major [A | b], b in mm */
	size_t material;       /* index into pz_scene.materials */
	struct pz_mesh mesh;   /* world mm, transformed; filled by pz_scene_load_assets */
};

/* ---------------------------------------------------------------- lights */

enum pz_scene_light_kind {
	PZ_SLIGHT_POINT = 0,   /* isotropic point */
	PZ_SLIGHT_SPOT,        /* point with a cone: full intensity to inner_deg, zero past
	                        * outer_deg, smooth in between */
	PZ_SLIGHT_RECT,        /* Lambertian rectangle size[0] x size[1], emitting along its axis */
	PZ_SLIGHT_MESH,        /* Lambertian emission from the surface of an object */
	PZ_SLIGHT_IES          /* point with the luminous-intensity table of an IES file */
};

/* What the light's "power", "intensity" or "luminance" key gave. */
enum pz_scene_photometry {
	PZ_PHOT_FLUX_LM = 0,   /* total luminous flux (lm) */
	PZ_PHOT_INTENSITY_CD,  /* luminous intensity (cd): on the axis for spot and IES
	                        * (IES: scales the table so its peak is this), any direction
	                        * for point */
	PZ_PHOT_LUMINANCE,     /* luminance (cd/m^2) of an area light */
	PZ_PHOT_IES_FILE       /* IES: the file's own absolute candela values (default) */
};

enum pz_scene_spectrum {
	PZ_SPEC_NAMED = 0,     /* spectrum_name: "D65", "A", "E" (equal energy), as
	                        * pz_spectrum_init_named (src/core/spectrum.h) takes */
	PZ_SPEC_BLACKBODY      /* Planck at temperature_k */
};

struct pz_scene_light {
	char *name;
	enum pz_scene_light_kind kind;
	double pos[3];         /* world mm (point, spot, IES; the centre of a rect) */
	double axis[3];        /* unit: where the light points: the emission axis (spot,
	                        * rect) or the IES nadir (0 deg vertical angle); default
	                        * (0, 0, -1), straight down in a z-up world */
	double xdir[3];        /* unit, orthogonal to axis: the light's local +x: the IES
	                        * C0 plane (0 deg horizontal angle), a rect's width */
	double rot[9];         /* row-major, columns local x, y, z in world, as struct
	                        * pz_light's rot (src/nonseq/light.h): x = xdir, z = axis
	                        * except for IES, whose local z is -axis (nadir = -z),
	                        * y = z cross x */
	double size[2];        /* rect: width (along x), height (along y), world mm */
	double inner_deg, outer_deg;   /* spot cone half angles */
	int two_sided;         /* rect, mesh: emits from both faces (default 0) */
	size_t object;         /* mesh light: index into pz_scene.objects */
	char *ies_path;        /* IES: resolved relative to the scene file */
	enum pz_scene_photometry photometry;
	double value;          /* lm, cd or cd/m^2 per photometry; unused for PZ_PHOT_IES_FILE */
	double ies_multiplier; /* IES: extra factor on the file's candelas (default 1) */
	enum pz_scene_spectrum spectrum;
	char spectrum_name[16];
	double temperature_k;
};

/* ---------------------------------------------------------------- media */

#define PZ_SCENE_MEDIUM_TABLE 32

enum pz_scene_medium_method { PZ_SMED_AUTO = 0, PZ_SMED_PATH, PZ_SMED_DIFFUSION };

/* pz_scene_medium.object of a medium inside a lens element */
#define PZ_SCENE_MEDIUM_LENS (-3)

/* A homogeneous participating medium (src/nonseq/pmedium.h): filling the scene
 * outside solids, the inside of a closed object, or the glass of a lens
 * element (bulk scatter; src/nonseq/device.h numbers the elements). */
struct pz_scene_medium {
	char *name;            /* "medium N" when the file gives none */
	long object;           /* index into pz_scene.objects it fills, or -1: the scene
	                        * (-2 after an error naming an unknown object), or
	                        * PZ_SCENE_MEDIUM_LENS: a lens element, below */
	int element;           /* "element": the lens element (1 = the front one), or 0 */
	int surfaces[2];       /* "surfaces": the element's two faces (lens surfaces), or 0 */
	double extinction_mm;  /* 1/mm (from "extinction", "mean_free_path" or "visibility") */
	double albedo;         /* [0, 1], default 1 */
	double g;              /* HG asymmetry, (-1, 1), default 0 */
	/* per wavelength: n_wave > 0 entries at wave_um (increasing); a table is
	 * used for a parameter whose has_* flag is set, else its constant above */
	int n_wave;
	double wave_um[PZ_SCENE_MEDIUM_TABLE];
	int has_ext_t, has_albedo_t, has_g_t;
	double ext_t[PZ_SCENE_MEDIUM_TABLE];      /* 1/mm */
	double albedo_t[PZ_SCENE_MEDIUM_TABLE];
	double g_t[PZ_SCENE_MEDIUM_TABLE];
	enum pz_scene_medium_method method;
};

/* ---------------------------------------------------------------- receivers */

enum pz_scene_rcv_quantity { PZ_SRCV_LUMINANCE = 0, PZ_SRCV_ILLUMINANCE, PZ_SRCV_RADIANCE,
                             PZ_SRCV_IRRADIANCE };
enum pz_scene_rcv_estimator { PZ_SRCV_AUTO = 0, PZ_SRCV_FORWARD, PZ_SRCV_BACKWARD };

/* A receiver (src/nonseq/receiver.h): a rectangle of bins on a face of a box or
 * quad object, or a free rectangle in the scene, read out as a luminance or
 * illuminance map. */
struct pz_scene_receiver {
	char *name;            /* "receiver N" when the file gives none */
	long object;           /* index into pz_scene.objects, or -1: a free rectangle */
	int face;              /* with object: 0..5 for "+x", "-x", "+y", "-y", "+z", "-z" */
	double pos[3];         /* free rectangle: centre (world mm) */
	double normal[3];      /* free rectangle: toward the viewer */
	double xdir[3];        /* free rectangle: the map's x direction */
	double size[2];        /* world mm; 0 with object: the whole face */
	double offset[2];      /* with object: the centre's offset along the map's x, y (mm) */
	int bins[2];           /* default 20 x 20 */
	double cone_deg;       /* 0: default (10 for luminance/radiance, 90 else) */
	int has_view;
	double view[3];        /* toward the viewer (default the normal) */
	enum pz_scene_rcv_quantity quantity;
	enum pz_scene_rcv_estimator estimator;
};

/* ---------------------------------------------------------------- camera */

enum pz_scene_lens_model {
	PZ_LENSMODEL_AUTO = 0, /* the least model the scene needs */
	PZ_LENSMODEL_IDEAL,
	PZ_LENSMODEL_LENS,
	PZ_LENSMODEL_DEVICE
};

struct pz_scene_camera {
	char *zmx_path;        /* resolved; NULL: an ideal lens given by the fields below */
	double focal_mm;       /* ideal lens: focal length (mm) */
	double f_number;       /* ideal lens: f-number; with a .zmx: 0 = as built, else the
	                        * stop is scaled to give this f-number at infinity */
	double field_deg;      /* ideal lens: full diagonal field (deg); 0 = from the sensor */
	enum pz_scene_lens_model model;
	int focus_as_built;    /* 1: keep the prescription's image distance */
	double focus_mm;       /* object distance (world mm, from the lens's first vertex
	                        * along the axis); used when !focus_as_built; INFINITY allowed */
	char *mount_path;      /* mount/housing description for the device, resolved, or NULL */
	double pos[3];         /* world mm: the lens's first vertex */
	double look_at[3];     /* world mm: a point on the optical axis in front of the lens */
	double up[3];          /* world: the image's up direction (default +z) */
	double roll_deg;       /* extra rotation about the view axis */
	double xf[12];         /* device frame to world, rigid: device +z (toward the image)
	                        * = -view direction, device +y = up, x = y cross z; b = pos */
};

/* ---------------------------------------------------------------- sensor */

enum pz_scene_quantity { PZ_QTY_ILLUMINANCE = 0, PZ_QTY_IRRADIANCE };

struct pz_scene_sensor {
	double width_mm, height_mm;   /* from width/height, or diagonal and the pixel aspect */
	int nx, ny;
	enum pz_scene_quantity quantity;
};

/* ---------------------------------------------------------------- render */

struct pz_scene_render {
	uint64_t spp;          /* samples per pixel (default 64) */
	double time_s;         /* budget in seconds (0: none) */
	uint64_t seed;         /* default 1 */
	int threads;           /* 0: all cores */
	int max_depth;         /* scene bounces (default 8) */
	int roulette_depth;    /* Russian roulette from this depth (default 3) */
	int wavelengths;       /* wavelengths carried per path (default 4) */
	double lambda_min_um, lambda_max_um;   /* sampled range (default 0.38 .. 0.78) */
};

/* ---------------------------------------------------------------- the scene */

struct pz_scene {
	char *name;            /* the file name as given, for messages */
	char *dir;             /* its directory ("." when none): the base of relative paths */
	double unit_mm;        /* mm per world unit of the file (1 or 1000) */
	struct pz_scene_material *materials;
	size_t n_materials;
	struct pz_scene_object *objects;
	size_t n_objects;
	struct pz_scene_light *lights;
	size_t n_lights;
	struct pz_scene_medium *media;
	size_t n_media;
	struct pz_scene_receiver *receivers;
	size_t n_receivers;
	int has_camera;
	struct pz_scene_camera camera;
	struct pz_scene_sensor sensor;
	struct pz_scene_render render;
};

/*
** Read the scene file at path (and the files it "extends", merged as a JSON merge
** patch, RFC 7386, the derived file winning). *out is NULL on error. Returns PZ_OK,
** or the first error's code with dl holding every diagnostic (warnings too).
*/
int pz_scene_read_file(const char *path, struct pz_scene **out, struct pz_diag_list *dl);

/*
** The same from n bytes in memory (need not be NUL-terminated); name is used in
** messages and its directory resolves relative paths (no file is opened: "extends"
** is an error here). For the fuzzer and the tests.
*/
int pz_scene_read_buffer(const void *buf, size_t n, const char *name, struct pz_scene **out,
                         struct pz_diag_list *dl);

/* Load every object's mesh (file or built-in shape) into world mm; PZ_OK or the first
 * error, each naming the object by its JSON pointer. */
int pz_scene_load_assets(struct pz_scene *s, struct pz_diag_list *dl);

/*
** Look up the glass every material names ("glass") in lib: the catalogues
** gcat names first, in order (the scene's lens's GCAT; may be NULL), then all
** of lib in load order, case-insensitively, as a lens's glasses are
** (pz_glass_find). Sets glass_data (borrowed from lib: lib must outlive the
** scene's use). A name in no catalogue is an error naming the material's key,
** "room.json: /materials/window/glass: error: glass 'N-BK8' is not in any
** loaded catalogue". lib may be NULL (no catalogue loaded). Returns
** the number of glasses not found (0: all).
*/
int pz_scene_resolve_glass(struct pz_scene *s, const struct pz_glass_library *lib,
                           const char (*gcat)[40], int n_gcat, struct pz_diag_list *dl);

/* Index of the material or object called name, or -1. */
long pz_scene_find_material(const struct pz_scene *s, const char *name);
long pz_scene_find_object(const struct pz_scene *s, const char *name);

/* Free everything the scene owns (meshes too); NULL is fine. */
void pz_scene_free(struct pz_scene *s);

#endif
