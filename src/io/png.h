/*
** A tone-mapped 8-bit sRGB PNG preview of a linear, scene-referred RGB image
** (libpng), written to a temporary file and renamed.
*/
#ifndef PZ_IO_PNG_H
#define PZ_IO_PNG_H

#include "../core/diag.h"

/* The automatic exposure of pz_png_write_preview: the factor that maps the
 * log-average luminance (Rec. 709 weights, over pixels with luminance > 0 and
 * finite) to middle grey 0.18 (Reinhard's key value). 1 when no pixel is
 * lit. */
double pz_png_auto_exposure(int nx, int ny, const float *rgb);

/* The display value (0..1, before the sRGB transfer) of a linear value v after
 * exposure: the filmic curve x (1 + x / W^2) / (1 + x) (extended Reinhard,
 * white point W = 4: x = W maps to 1), x = exposure * v, clipped to [0, 1]. */
double pz_png_tone(double x);
/* The sRGB transfer of a display value in [0, 1] (IEC 61966-2-1). */
double pz_png_srgb(double linear);

/* Write rgb (nx * ny * 3 floats, row-major from the top, linear) as an 8-bit
 * RGB PNG: each channel times exposure (0: pz_png_auto_exposure), through
 * pz_png_tone per channel and the sRGB transfer, rounded. NaN and negative
 * values are black. PZ_OK, PZ_ERR_ARG, PZ_ERR_IO or PZ_ERR_NOMEM. */
int pz_png_write_preview(const char *path, int nx, int ny, const float *rgb, double exposure,
                         struct pz_diag_list *dl);

/* Write rgb as an 8-bit RGB PNG with its luminance stretched: the lo_q
 * quantile of the pixels' luminance (Rec. 709 weights; NaN, negative and
 * zero count as 0) maps to black, lo + (hi - lo) / gain (hi the hi_q
 * quantile) to white, linearly in between, each pixel's colour kept (its
 * channels scaled alike, clipped at 1) and sRGB-encoded. For a faint layer
 * whose structure is a small contrast on a broad glow (the ghosts of a lens,
 * many broad discs overlapping), which an exposure alone shows as a flat
 * grey. 0 <= lo_q < hi_q <= 1, gain > 0 (2^stops); PZ_OK, PZ_ERR_ARG,
 * PZ_ERR_IO or PZ_ERR_NOMEM. */
int pz_png_write_stretch(const char *path, int nx, int ny, const float *rgb, double lo_q,
                         double hi_q, double gain, struct pz_diag_list *dl);

/* Read a PNG as 8-bit RGB (libpng converts other formats) into *rgb
 * (pz_malloc'd, nx * ny * 3 bytes, from the top row). For tests and tools. */
int pz_png_read_rgb8(const char *path, int *nx, int *ny, unsigned char **rgb,
                     struct pz_diag_list *dl);

#endif
