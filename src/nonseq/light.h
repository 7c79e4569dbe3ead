/*
** Lights of the nonsequential scene: point, spot, rectangle and mesh area
** lights, and goniometric point lights (measured luminous-intensity
** distributions: an IES file through pz_light_gonio), each with a relative
** spectrum and a photometric size (lm, cd or cd/m^2).
**
** Units: geometry in world mm; radiometry in SI per metre: spectral flux in
** W/um, spectral intensity in W sr^-1 um^-1, spectral radiance in
** W m^-2 sr^-1 um^-1, spectral irradiance in W m^-2 um^-1. (The mm to m
** conversion of areas and distances is done here.)
**
** Photometric normalisation: a lamp of Phi_v lumens with relative spectrum S
** emits Phi_e(l) = Phi_v S(l) / (PZ_KM * integral S ybar dl), dl in um; the
** same factor turns cd into W sr^-1 um^-1 and cd/m^2 into W m^-2 sr^-1 um^-1.
**
** The light frame: pos (mm) and rot, a row-major 3x3 rotation whose columns
** are the light's local x, y, z axes in world coordinates. The axis is the
** third column (local +z):
** - spot: emits around +axis;
** - rectangle: centred at pos, sides width along local x and height along
**   local y, emitting toward +axis (and -axis when two-sided);
** - goniometric (IES, type C): the nadir (vertical angle 0) is -axis, the
**   C0 plane is local +x, C90 local +y: local direction
**   (sin t cos p, sin t sin p, -cos t), as src/io/ies.h defines its frame.
** A mesh light's triangles are in world mm already (rot and pos unused); a
** triangle emits toward (v1 - v0) x (v2 - v0) (and the other way when
** two-sided).
*/
#ifndef PZ_NONSEQ_LIGHT_H
#define PZ_NONSEQ_LIGHT_H

#include <stdbool.h>
#include <stddef.h>

#include "../core/spectrum.h"

enum pz_light_kind {
	PZ_LIGHT_POINT = 0,   /* isotropic point */
	PZ_LIGHT_SPOT,        /* point with a cone: full intensity to cos_inner, none past
	                       * cos_outer, smoothstep in cos(theta) between */
	PZ_LIGHT_RECT,        /* Lambertian rectangle */
	PZ_LIGHT_MESH,        /* Lambertian triangles, uniform over their area */
	PZ_LIGHT_GONIO        /* point with a measured intensity distribution (IES) */
};

/* The photometric quantity a light is given by. */
enum pz_light_unit {
	PZ_LIGHT_LUMENS = 0,  /* total luminous flux (lm) */
	PZ_LIGHT_CANDELA,     /* luminous intensity (cd): point: any direction; spot: on the
	                       * axis; gonio: a factor so the distribution's peak is this */
	PZ_LIGHT_NITS,        /* luminance (cd/m^2): area lights */
	PZ_LIGHT_TABLE        /* gonio: the distribution's own candelas (times gonio.scale) */
};

/*
** A measured distribution (a type C IES table): callbacks in candela on the
** luminaire's own directions (local frame as above). With an IES file from
** src/io/ies.h, ctx is the struct pz_ies, intensity wraps pz_ies_intensity_dir,
** sample pz_ies_sample, pdf pz_ies_pdf, flux_lm is pz_ies_flux(ies) and
** peak_cd the peak from pz_ies_peak.
** sample must have pdf = intensity / flux_lm exactly (as pz_ies_sample has).
*/
struct pz_light_gonio {
	const void *ctx;
	double (*intensity)(const void *ctx, const double dir[3]);            /* cd */
	void (*sample)(const void *ctx, const double u[2], double dir[3], double *pdf_sr);
	double (*pdf)(const void *ctx, const double dir[3]);
	/* a rotational distribution may also give intensity at the local z of a
	 * unit direction (its cosine with the axis), exactly intensity's value; NULL:
	 * intensity is used */
	double (*intensity_z)(const void *ctx, double z);
	double flux_lm;       /* integral of intensity over the sphere (lm) */
	double peak_cd;       /* its largest intensity (pz_ies_peak), for unit CANDELA */
	bool rotational;      /* the same in every vertical plane (an IES table of one
	                       * horizontal angle): the pick table is then 1-D */
};

struct pz_light {
	enum pz_light_kind kind;
	char name[64];
	double pos[3];            /* mm */
	double rot[9];            /* columns: local x, y, z (axis) in world */
	struct pz_spectrum spectrum;
	enum pz_light_unit unit;
	double value;             /* in unit */

	double cos_inner, cos_outer;   /* spot */
	double width_mm, height_mm;    /* rectangle */
	bool two_sided;                /* rectangle, mesh */
	const double *tri;             /* mesh: n_tri * 9 doubles (v0, v1, v2), world mm; borrowed */
	size_t n_tri;
	struct pz_light_gonio gonio;   /* gonio */
	double gonio_scale;            /* gonio: factor on its candelas (unit TABLE) */

	/* derived by pz_light_prepare */
	double norm;              /* 1 / (PZ_KM * integral S ybar dl) (W/um per lm) */
	double phi_v;             /* total luminous flux (lm) */
	double i_v;               /* point, spot: on-axis intensity (cd); gonio: factor on cd */
	double l_v;               /* area lights: luminance (cd/m^2) */
	double area_mm2;          /* area lights: one face */
	double *tri_cdf;          /* mesh: n_tri cumulative area fractions (owned) */
	double *pick_cd;          /* gonio: PZ_LIGHT_PICK_N^2 upper estimates of the
	                           * distribution's candelas (before i_v), one per cell of
	                           * the octahedral map of local directions, row v, column
	                           * u; for a rotational distribution PZ_LIGHT_PICK_NZ of
	                           * them, one per step of the local z of the unit
	                           * direction over [-1, 1]; for pz_light_pick_weight
	                           * (owned; read-only after pz_light_prepare, so threads
	                           * may share it) */
};

/*
** The pick table of a gonio light: a local unit direction d maps without
** trigonometry to the square [0, 1]^2 by the octahedral map: p = d / (|dx| +
** |dy| + |dz|); for dz < 0 the lower half is folded out, (px, py) ->
** ((1 - |py|) sign px, (1 - |px|) sign py); u = (px + 1) / 2, v = (py + 1) / 2.
** The square is cut into PZ_LIGHT_PICK_N x PZ_LIGHT_PICK_N cells (each about
** 4 pi / N^2 sr, 3 degrees across); a cell holds the largest intensity of
** (PZ_LIGHT_PICK_SUB + 1)^2 directions spread evenly over it, its edges and
** corners included (a lattice of N SUB + 1 points a side, under a degree
** apart), and never less than PZ_LIGHT_PICK_FLOOR times the lamp's peak. 32 KB
** a lamp; prepared in a few ms (66049 intensity evaluations).
*/
#define PZ_LIGHT_PICK_N 64
#define PZ_LIGHT_PICK_SUB 4
#define PZ_LIGHT_PICK_FLOOR 1e-3
/* A rotational distribution's table instead (light.h, gonio.rotational): the
 * local z of the unit direction (-cos of the vertical angle) cut into
 * PZ_LIGHT_PICK_NZ equal steps over [-1, 1], each the largest intensity at
 * PZ_LIGHT_PICK_SUB + 1 values of z spread evenly over it, ends included
 * (steps of under 2 degrees at the poles, finer elsewhere), and the same
 * floor; the weight then needs one dot product, no map. */
#define PZ_LIGHT_PICK_NZ 4096

/* Set the common fields (kind, name, pos = 0, rot = identity, spectrum E,
 * unit LUMENS, value 0, everything else 0/NULL). */
void pz_light_init(struct pz_light *l, enum pz_light_kind kind, const char *name);

/* Set rot from an axis (unit, becomes local +z) and a reference direction
 * (projected orthogonal to axis, becomes local +x); -1 when they are parallel
 * or zero. For a gonio light from a nadir direction: axis = -nadir. */
int pz_light_set_frame(struct pz_light *l, const double axis[3], const double ref_x[3]);

/* Derive the normalisation and the tables from the fields; 0, or -1 with why
 * (may be NULL) saying what is wrong ("'lamp': spot outer angle inside the
 * inner one"). Must be called before any query and after any field change. */
int pz_light_prepare(struct pz_light *l, char *why, size_t n);

/* Free what pz_light_prepare allocated (NULL is fine). */
void pz_light_release(struct pz_light *l);

/* A point, spot or gonio light (no area: reached only by next-event
 * estimation, never hit by a ray). Inline: the light choice asks it of every
 * lamp at every vertex. */
static inline bool pz_light_is_delta(const struct pz_light *l)
{
	return l->kind == PZ_LIGHT_POINT || l->kind == PZ_LIGHT_SPOT || l->kind == PZ_LIGHT_GONIO;
}

/* Total spectral radiant flux (W/um) at wave_um. */
double pz_light_power(const struct pz_light *l, double wave_um);

/* Next-event estimation: a direction from a point toward the light. */
struct pz_light_li {
	double wi[3];         /* unit, from the shaded point toward the light */
	double dist_mm;       /* to the sampled point of the light */
	double pos[3];        /* that point (mm) */
	double li;            /* delta lights: spectral irradiance at normal incidence,
	                       * I / d^2 (W m^-2 um^-1); area lights: the spectral radiance
	                       * L (W m^-2 sr^-1 um^-1). Either way the point's spectral
	                       * irradiance estimate is li |cos| / pdf */
	double pdf;           /* area: solid-angle density (sr^-1); delta: 1. A rectangle
	                       * is sampled uniformly in the solid angle it subtends
	                       * (pdf 1 / Omega; by area when Omega < 1e-3 sr or the
	                       * point is in its plane), a mesh uniformly by area */
	bool delta;           /* point, spot, gonio */
};

/* Sample the light as seen from point (mm); u two uniforms in [0, 1). Returns 0,
 * or -1 when the light gives nothing toward point (behind a one-sided emitter,
 * outside a spot's cone, zero intensity, zero pdf): out->li is then 0. */
int pz_light_sample_li(const struct pz_light *l, const double point[3], double wave_um,
                       const double u[2], struct pz_light_li *out);

/*
** The weight (lx) with which the light choice at a scene face
** (pz_world_pick_light_at) favours a delta light at point, whose face turned
** to the arriving ray has the unit normal n (NULL: a face that also
** transmits, no cosine): I cos / d^2, 0 when the lamp is behind the face
** (cos <= 0), with I the exact luminous intensity toward point for point and
** spot lights, and for gonio lights the pick table's value of the cell
** holding the direction times i_v: an upper estimate of the intensity there
** (it may fall below it where the distribution peaks sharply between the
** cell's sample directions), never below the floor, so it is > 0 in every
** direction, and in every direction with light in particular. 0 for area
** lights, at the light's own position, outside a spot's cone and for a lamp
** of zero scale. Cheap: no trigonometry, no table search, one square root.
*/
double pz_light_pick_weight(const struct pz_light *l, const double point[3], const double n[3]);
/* The weights of lights l[0 .. n_light - 1] at point into e, and their sum:
 * the loop of pz_world_pick_light_at in one call. */
double pz_light_pick_weights(const struct pz_light *l, int n_light, const double point[3],
                             const double n[3], double *e);

/* Density (sr^-1 at point) with which pz_light_sample_li would pick the light
 * point y (mm), for MIS with a BSDF-sampled ray from point that hit the light
 * at y; face is the triangle index for a mesh light (ignored otherwise: the
 * light knows its own normals). 0 for delta lights and from a side that does
 * not emit. */
double pz_light_pdf_li(const struct pz_light *l, const double point[3], const double y[3],
                       size_t face);

/* Spectral radiance (W m^-2 sr^-1 um^-1) leaving the area light at y (on
 * triangle face of a mesh light) in the unit direction wo (away from the
 * light); 0 from a non-emitting side and for delta lights. */
double pz_light_le(const struct pz_light *l, const double y[3], size_t face, const double wo[3],
                   double wave_um);

/* A ray for light tracing. */
struct pz_light_ray {
	double org[3];        /* mm */
	double dir[3];        /* unit */
	double power;         /* spectral power weight (W/um): emitted power along this
	                       * sample / (pdf_pos pdf_dir); the mean over samples is
	                       * pz_light_power */
	double pdf_pos;       /* per mm^2 (1 for delta positions) */
	double pdf_dir;       /* per sr, the solid-angle density of dir (area lights:
	                       * cos / pi about the face, times 1/2 when two-sided) */
	double n[3];          /* area lights: the emitting face's normal (0 for points) */
};

/* Sample an emitted ray; u four uniforms in [0, 1) (two for the position, two
 * for the direction; a two-sided emitter also uses u[0] for its side). 0, or -1
 * when the light emits nothing. */
int pz_light_sample_emit(const struct pz_light *l, double wave_um, const double u[4],
                         struct pz_light_ray *ray);

const char *pz_light_kind_name(enum pz_light_kind k);   /* "point", ... */

#endif
