/*
** IES LM-63 photometric files: the reader (the 1986/1991 layouts without a
** version line, LM-63-1995, -2002 and -2019), the luminous intensity
** distribution it describes, and what a renderer and a lighting engineer need
** from it: interpolated intensity, total flux, peak, beam and field angles,
** and importance sampling of emission directions.
**
** The luminaire frame (type C photometry): the photometric axis is the
** luminaire's vertical z axis. The vertical angle theta is measured from the
** nadir, theta = 0 straight down (-z), 90 horizontal, 180 straight up (+z).
** The horizontal angle phi (the C plane) is measured in the xy plane from the
** luminaire's +x axis (C0, along its length) toward +y (C90), counterclockwise
** seen from above. A direction is
**     dir = (sin theta cos phi, sin theta sin phi, -cos theta).
** Intensities are in candela, already multiplied by the file's candela
** multiplier, ballast factor and (up to LM-63-1995) ballast-lamp photometric
** factor: pz_ies.scale.
*/
#ifndef PZ_IO_IES_H
#define PZ_IO_IES_H

#include <stddef.h>

#include "../core/diag.h"

/* The layout, from the first line. */
enum pz_ies_version {
	PZ_IES_1986 = 0,     /* no version line (LM-63-1986) */
	PZ_IES_1991,         /* "IESNA91" */
	PZ_IES_1995,         /* "IESNA:LM-63-1995" */
	PZ_IES_2002,         /* "IESNA:LM-63-2002" */
	PZ_IES_2019          /* "IES:LM-63-2019" */
};

/* The horizontal symmetry of a type C table, from its horizontal angles. */
enum pz_ies_symmetry {
	PZ_IES_ROTATIONAL = 0,   /* one plane (0): the same in every plane */
	PZ_IES_QUADRANT,         /* 0 to 90: symmetric about the C0-C180 and C90-C270 planes */
	PZ_IES_BILATERAL,        /* 0 to 180: symmetric about the C0-C180 plane */
	PZ_IES_BILATERAL_90,     /* 90 to 270 (LM-63-1995): symmetric about the C90-C270 plane */
	PZ_IES_FULL              /* 0 to 360 (or to the last angle, wrapping to 0): no symmetry */
};

/* One "[KEYWORD] value" line of the header (a repeated [MORE] is its own entry). */
struct pz_ies_keyword {
	char *key;               /* without brackets: "MANUFAC", "LUMCAT", ... */
	char *value;             /* the rest of the line, trimmed */
	int line;
};

/*
** A photometric file as read. The fields up to cd are the file's own data
** (cd raw, as written, without the multiplier); the rest is derived for
** evaluation and sampling and is private to src/io/ies.c. One pz_ies_free()
** releases everything. A pz_ies is read-only after reading: every query below
** is thread-safe.
*/
struct pz_ies {
	enum pz_ies_version version;
	struct pz_ies_keyword *kw;
	int n_kw;
	int tilt_line;               /* line of "TILT=" */
	int n_lamps;
	double lumens_per_lamp;      /* rated lamp lumens; -1: absolute photometry */
	double multiplier;           /* candela multiplier */
	int n_v, n_h;                /* counts of vertical and horizontal angles */
	int photometric_type;        /* 1 = type C (the only one supported) */
	int units_type;              /* 1 = feet, 2 = metres */
	double width, length, height;    /* luminous opening, in units_type (LM-63 signs) */
	double ballast_factor;
	double ballast_lamp_factor;  /* the ballast-lamp photometric factor up to LM-63-1995;
	                              * "future use" (1) in LM-63-2002, the file generation
	                              * type in LM-63-2019: applied only up to 1995 */
	double input_watts;
	double *v_deg;               /* n_v vertical angles, increasing, 0..180 */
	double *h_deg;               /* n_h horizontal angles, increasing */
	double *cd;                  /* n_h * n_v candela values: cd[h * n_v + v] */
	enum pz_ies_symmetry symmetry;
	double scale;                /* multiplier * ballast_factor (* ballast_lamp_factor) */

	/* derived (private): the table unfolded to phi in [0, 360] by the symmetry */
	int n_p;
	double *p_deg;               /* n_p horizontal angles, 0 .. 360 */
	double *grid;                /* n_p * n_v scaled candela: grid[p * n_v + v] */
	double *cell_cdf;            /* (n_p - 1) * (n_v - 1) + 1: cumulative cell flux / flux */
	double flux;                 /* lumens: the exact integral of the interpolant */
	double v_step;               /* the vertical angles' spacing when uniform, else 0 */
};

/* Read an IES file. On success *out is the file (free with pz_ies_free), PZ_OK.
 * Errors are located ("lamp.ies:14: error: candela table short: expected 370
 * values, read 365"); warnings (values after the table, ...) leave it usable.
 * Unsupported content is refused with an error: TILT=INCLUDE or a tilt file,
 * photometric types A and B. */
int pz_ies_read_file(const char *path, struct pz_ies **out, struct pz_diag_list *dl);
/* The same over a buffer (need not be NUL-terminated); name labels the messages
 * (NULL: "<memory>"). */
int pz_ies_read_buffer(const char *name, const char *buf, size_t len, struct pz_ies **out,
                       struct pz_diag_list *dl);
void pz_ies_free(struct pz_ies *ies);

/* Luminous intensity (cd) toward (theta_deg from the nadir, phi_deg the C plane),
 * by bilinear interpolation in (theta, phi) of the table with its symmetry; 0
 * outside the table's vertical range (e.g. above 90 for a 0-90 table). */
double pz_ies_intensity(const struct pz_ies *ies, double theta_deg, double phi_deg);
/* The same toward a unit direction of the luminaire frame. */
double pz_ies_intensity_dir(const struct pz_ies *ies, const double dir[3]);
/* The same toward the direction at cosine c (|c| <= 1) from the nadir, in the
 * C0 plane: for a rotational table, pz_ies_intensity_dir of any unit direction
 * of that cosine, without its horizontal angle (the renderer's next-event
 * estimate). */
double pz_ies_intensity_nadir_cos(const struct pz_ies *ies, double c);

/* Total luminous flux (lm): the integral of pz_ies_intensity over the sphere,
 * computed exactly for the bilinear interpolant cell by cell (the zonal lumens
 * of the table with linear interpolation in theta and phi). */
double pz_ies_flux(const struct pz_ies *ies);

/* The flux (lm) emitted into the zone theta0_deg <= theta <= theta1_deg (all
 * phi), from the same interpolant (zonal lumens: 0-90 downward, 90-180 upward). */
double pz_ies_zone_flux(const struct pz_ies *ies, double theta0_deg, double theta1_deg);

/* The largest intensity (cd) and its direction (the first node where it occurs). */
void pz_ies_peak(const struct pz_ies *ies, double *cd, double *theta_deg, double *phi_deg);

/* The angular spread in the plane through the photometric axis made of the
 * half-planes phi_deg and phi_deg + 180: the full angle (deg) over which the
 * intensity stays at or above fraction times the plane's largest intensity,
 * around that largest intensity (beam angle: fraction 0.5; field angle: 0.1).
 * lo_deg/hi_deg (either may be NULL) receive its edges as signed angles from
 * the nadir, positive toward phi_deg and negative toward phi_deg + 180.
 * Returns 360 when the intensity never falls that low in the plane, 0 when the
 * plane is dark. */
double pz_ies_spread(const struct pz_ies *ies, double phi_deg, double fraction, double *lo_deg,
                     double *hi_deg);

/* Sample an emission direction (luminaire frame) with density proportional to
 * the intensity: pdf = I(dir) / flux per steradian, exactly, so I / pdf is the
 * flux. u in [0, 1)^2. */
void pz_ies_sample(const struct pz_ies *ies, const double u[2], double dir[3], double *pdf_sr);
/* The density of pz_ies_sample toward a unit direction (per steradian). */
double pz_ies_pdf(const struct pz_ies *ies, const double dir[3]);

const char *pz_ies_version_name(enum pz_ies_version v);   /* "LM-63-2002" ... */
const char *pz_ies_symmetry_name(enum pz_ies_symmetry s); /* "bilateral (0-180)" ... */

#endif
