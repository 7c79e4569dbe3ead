/*
** Spectra and colour: the CIE 1931 2-degree colour-matching functions, the
** standard illuminants a scene needs, photometric units, XYZ to linear sRGB,
** and the sampling of one wavelength (or several, stratified) per path.
**
** Wavelengths are in um everywhere. Integrals over wavelength are in um too:
** a spectral flux is in W/um, so Phi_v = K_m * integral Phi_e(l) ybar(l) dl
** with dl in um gives lumens.
*/
#ifndef PZ_CORE_SPECTRUM_H
#define PZ_CORE_SPECTRUM_H

#include <stddef.h>

/* Maximum luminous efficacy of radiation (lm/W) at 540 THz (555.016 nm in
 * air), the SI definition of the candela rounded as CIE 018 gives it. */
#define PZ_KM 683.002

/* The range of the CIE tables and of wavelength sampling (um). */
#define PZ_SPECTRUM_MIN_UM 0.360
#define PZ_SPECTRUM_MAX_UM 0.830

/* The colour-matching functions xbar, ybar, zbar at wave_um, linearly
 * interpolated in the 1 nm table; 0 outside 360-830 nm. */
void pz_cie_xyz(double wave_um, double xyz[3]);
double pz_cie_y(double wave_um);

/* Planck's law: the spectral radiance of a blackbody at temp_k, in
 * W m^-2 sr^-1 um^-1 (c2 = 14387.768775 um K, CODATA 2018). */
double pz_planck(double wave_um, double temp_k);

/* A relative spectral power distribution, as a light's colour. */
enum pz_spectrum_kind {
	PZ_SPECTRUM_E = 0,       /* equal energy: 1 everywhere */
	PZ_SPECTRUM_D65,         /* CIE standard illuminant D65 (1 nm table), 100 at 560 nm */
	PZ_SPECTRUM_A,           /* CIE standard illuminant A (its defining formula, a Planck
	                          * curve at 2856 K in the CIE's c2), 100 at 560 nm */
	PZ_SPECTRUM_BLACKBODY,   /* Planck at temp_k, normalised to 1 at 560 nm */
	PZ_SPECTRUM_TABLE        /* n samples (wave_um increasing, value), linear between,
	                          * 0 outside; the arrays are borrowed */
};

struct pz_spectrum {
	enum pz_spectrum_kind kind;
	double temp_k;           /* PZ_SPECTRUM_BLACKBODY */
	const double *wave_um;   /* PZ_SPECTRUM_TABLE */
	const double *value;
	size_t n;
};

/* Fill s as one of the kinds (table: borrowed arrays of n points). */
void pz_spectrum_init(struct pz_spectrum *s, enum pz_spectrum_kind kind);
void pz_spectrum_init_blackbody(struct pz_spectrum *s, double temp_k);
void pz_spectrum_init_table(struct pz_spectrum *s, const double *wave_um, const double *value,
                            size_t n);
/* By name: "E", "D65", "A"; -1 when unknown. */
int pz_spectrum_init_named(struct pz_spectrum *s, const char *name);

/* The relative spectral power at wave_um (0 outside 360-830 nm for the CIE kinds). */
double pz_spectrum_eval(const struct pz_spectrum *s, double wave_um);

/* integral S(l) ybar(l) dl over 360-830 nm, dl in um (trapezoid on the 1 nm
 * grid). A light of Phi_v lumens with relative spectrum S emits the spectral
 * flux Phi_e(l) = Phi_v S(l) / (PZ_KM * pz_spectrum_y_integral(S)) W/um. */
double pz_spectrum_y_integral(const struct pz_spectrum *s);
/* The same for xbar, ybar, zbar at once. */
void pz_spectrum_xyz_integral(const struct pz_spectrum *s, double xyz[3]);

/* XYZ to linear sRGB (IEC 61966-2-1, D65 white, primaries of ITU-R BT.709). */
void pz_xyz_to_srgb(const double xyz[3], double rgb[3]);
/* The sRGB transfer function of a linear value in [0, 1] (clamped). */
double pz_srgb_encode(double linear);

/*
** Wavelength sampling over 360-830 nm. The density is piecewise constant on
** the 1 nm grid: half xbar + ybar + zbar and half ybar, each normalised, plus
** a floor of 1% of the peak (so every wavelength of the range has a nonzero
** pdf). The ybar half is for the illuminance (lux), petzval's main figure:
** for a flat spectrum one sample's relative variance of Y is 0.22 (0.69 with
** xbar + ybar + zbar alone; under illuminant A 0.27 against 0.62), while the
** xbar + ybar + zbar half keeps the X and Z weights bounded (flat spectrum:
** X 0.46 against 0.49, Z 3.2 against 1.4). u in [0, 1).
** Returns the wavelength (um); *pdf_per_um its density (1/um).
*/
double pz_spectrum_sample_wave(double u, double *pdf_per_um);
/* The density of pz_spectrum_sample_wave at wave_um (0 outside the range). */
double pz_spectrum_wave_pdf(double wave_um);

/*
** n wavelengths for one path from one u in [0, 1): wave[k] is sampled with
** u_k = frac(u + k / n), so each is distributed with the pdf above on its own
** and together they stratify the range (hero wavelengths). The estimate of
** integral f is (1/n) sum_k f(wave[k]) / pdf[k].
*/
void pz_spectrum_sample_waves(double u, int n, double *wave_um, double *pdf_per_um);

/* The same density restricted to [lo_um, hi_um] (clamped to 360-830 nm) and
 * renormalised there, for a render limited to part of the range: the inverse
 * CDF over the sub-range. The single-range functions above are these with
 * lo = 0.360 and hi = 0.830. An empty range gives lo and pdf 0. */
double pz_spectrum_sample_wave_in(double u, double lo_um, double hi_um, double *pdf_per_um);
double pz_spectrum_wave_pdf_in(double wave_um, double lo_um, double hi_um);
void pz_spectrum_sample_waves_in(double u, int n, double lo_um, double hi_um, double *wave_um,
                                 double *pdf_per_um);

#endif
