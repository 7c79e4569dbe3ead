/*
** PNG previews through libpng's simplified API (png_image), which reports
** errors in the image structure instead of longjmp'ing through our frames.
** The image is encoded in memory and written with pz_file_write_atomic.
*/
#include "png.h"

#include <math.h>
#include <png.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "../core/alloc.h"
#include "../core/file.h"

/* Rec. 709 / sRGB luminance weights of linear RGB. */
static double luminance(const float *p)
{
	return 0.2126 * (double)p[0] + 0.7152 * (double)p[1] + 0.0722 * (double)p[2];
}

double pz_png_auto_exposure(int nx, int ny, const float *rgb)
{
	/* Reinhard et al. 2002, "Photographic tone reproduction": the key value
	 * 0.18 over the log-average luminance */
	double sum = 0.0;
	size_t n = 0, np = (size_t)(nx > 0 ? nx : 0) * (size_t)(ny > 0 ? ny : 0);
	for (size_t i = 0; i < np; i++) {
		double L = luminance(rgb + 3 * i);
		if (L > 0 && isfinite(L)) {
			sum += log(L);
			n++;
		}
	}
	if (!n)
		return 1.0;
	double e = 0.18 / exp(sum / (double)n);
	return isfinite(e) && e > 0 ? e : 1.0;
}

double pz_png_tone(double x)
{
	/* extended Reinhard with white point W = 4: W maps to 1, slope 1 at 0 */
	const double inv_w2 = 1.0 / 16.0;
	if (!(x > 0))
		return 0.0;
	if (x >= 4.0)
		return 1.0;
	return x * (1.0 + x * inv_w2) / (1.0 + x);
}

double pz_png_srgb(double v)
{
	/* IEC 61966-2-1 */
	if (!(v > 0))
		return 0.0;
	if (v >= 1.0)
		return 1.0;
	return v <= 0.0031308 ? 12.92 * v : 1.055 * pow(v, 1.0 / 2.4) - 0.055;
}

/* Encode the 8-bit pixels px (freed here) as a PNG at path. */
static int encode_write(const char *path, int nx, int ny, unsigned char *px,
                        struct pz_diag_list *dl)
{
	png_image img;
	memset(&img, 0, sizeof img);
	img.version = PNG_IMAGE_VERSION;
	img.width = (png_uint_32)nx;
	img.height = (png_uint_32)ny;
	img.format = PNG_FORMAT_RGB;
	png_alloc_size_t size = 0;
	int rc = PZ_OK;
	unsigned char *mem = NULL;
	/* first the size, then the encoding */
	if (!png_image_write_to_memory(&img, NULL, &size, 0, px, 0, NULL) ||
	    !(mem = pz_malloc(size ? size : 1)) ||
	    !png_image_write_to_memory(&img, mem, &size, 0, px, 0, NULL)) {
		rc = mem || img.warning_or_error ? PZ_ERR_IO : PZ_ERR_NOMEM;
		pz_diag_add(dl, PZ_ERROR, (enum pz_err)rc, path, 0, 0, "png: cannot encode: %s",
		            img.message[0] ? img.message : "out of memory");
	} else {
		rc = pz_file_write_atomic(path, mem, size, dl);
	}
	png_image_free(&img);
	pz_free(mem);
	pz_free(px);
	return rc;
}

static bool bad_image(const char *path, int nx, int ny, const float *rgb, double x,
                      struct pz_diag_list *dl)
{
	if (nx < 1 || ny < 1 || !rgb || !(x >= 0) || !isfinite(x) ||
	    (size_t)nx > SIZE_MAX / 3 / (size_t)ny) {
		pz_diag_add(dl, PZ_ERROR, PZ_ERR_ARG, path, 0, 0,
		            "png: bad image (%d by %d pixels, exposure %g)", nx, ny, x);
		return true;
	}
	return false;
}

int pz_png_write_preview(const char *path, int nx, int ny, const float *rgb, double exposure,
                         struct pz_diag_list *dl)
{
	if (bad_image(path, nx, ny, rgb, exposure, dl))
		return PZ_ERR_ARG;
	if (exposure == 0)
		exposure = pz_png_auto_exposure(nx, ny, rgb);
	size_t n = (size_t)nx * (size_t)ny * 3;
	unsigned char *px = pz_malloc(n);
	if (!px) {
		pz_diag_add(dl, PZ_ERROR, PZ_ERR_NOMEM, path, 0, 0, "out of memory");
		return PZ_ERR_NOMEM;
	}
	for (size_t i = 0; i < n; i++) {
		double v = pz_png_srgb(pz_png_tone(exposure * (double)rgb[i]));
		px[i] = (unsigned char)lround(255.0 * v);
	}
	return encode_write(path, nx, ny, px, dl);
}

static int cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return x < y ? -1 : x > y;
}

/* The q-quantile (0..1) of the sorted v[0..n), linear between ranks. */
static double quantile(const double *v, size_t n, double q)
{
	double r = q * (double)(n - 1);
	size_t k = (size_t)r;
	if (k + 1 >= n)
		return v[n - 1];
	return v[k] + (r - (double)k) * (v[k + 1] - v[k]);
}

int pz_png_write_stretch(const char *path, int nx, int ny, const float *rgb, double lo_q,
                         double hi_q, double gain, struct pz_diag_list *dl)
{
	if (bad_image(path, nx, ny, rgb, gain, dl))
		return PZ_ERR_ARG;
	if (!(lo_q >= 0.0 && lo_q < hi_q && hi_q <= 1.0)) {
		pz_diag_add(dl, PZ_ERROR, PZ_ERR_ARG, path, 0, 0,
		            "png: bad quantiles %g and %g for the stretch", lo_q, hi_q);
		return PZ_ERR_ARG;
	}
	size_t np = (size_t)nx * (size_t)ny, m = 0;
	double *y = pz_malloc(np * sizeof *y), *ys = pz_malloc(np * sizeof *ys);
	unsigned char *px = pz_malloc(np * 3);
	if (!y || !ys || !px) {
		pz_free(y);
		pz_free(ys);
		pz_free(px);
		pz_diag_add(dl, PZ_ERROR, PZ_ERR_NOMEM, path, 0, 0, "out of memory");
		return PZ_ERR_NOMEM;
	}
	for (size_t i = 0; i < np; i++) {
		double L = luminance(rgb + 3 * i);
		y[i] = isfinite(L) && L > 0.0 ? L : 0.0;
		ys[m++] = y[i];
	}
	qsort(ys, m, sizeof *ys, cmp_double);
	double lo = quantile(ys, m, lo_q), hi = quantile(ys, m, hi_q);
	if (!(hi > lo))
		hi = ys[m - 1] > lo ? ys[m - 1] : lo + 1.0;
	hi = lo + (hi - lo) / (gain > 0.0 ? gain : 1.0);
	for (size_t i = 0; i < np; i++) {
		double v = (y[i] - lo) / (hi - lo);
		v = v < 0.0 ? 0.0 : v > 1.0 ? 1.0 : v;
		/* the luminance stretched, the colour kept */
		double sc = y[i] > 0.0 ? v / y[i] : 0.0;
		for (int k = 0; k < 3; k++) {
			double c = (double)rgb[3 * i + (size_t)k] * sc;
			px[3 * i + (size_t)k] = (unsigned char)lround(255.0 * pz_png_srgb(c > 0.0 && isfinite(c) ? c : 0.0));
		}
	}
	pz_free(y);
	pz_free(ys);
	return encode_write(path, nx, ny, px, dl);
}

int pz_png_read_rgb8(const char *path, int *nx, int *ny, unsigned char **rgb,
                     struct pz_diag_list *dl)
{
	*rgb = NULL;
	*nx = *ny = 0;
	unsigned char *file = NULL;
	size_t len = 0;
	int rc = pz_file_read(path, &file, &len, dl);
	if (rc != PZ_OK)
		return rc;
	png_image img;
	memset(&img, 0, sizeof img);
	img.version = PNG_IMAGE_VERSION;
	unsigned char *px = NULL;
	if (png_image_begin_read_from_memory(&img, file, len)) {
		img.format = PNG_FORMAT_RGB;
		px = pz_malloc(PNG_IMAGE_SIZE(img));
		if (px && png_image_finish_read(&img, NULL, px, 0, NULL)) {
			*rgb = px;
			*nx = (int)img.width;
			*ny = (int)img.height;
			px = NULL;
		} else {
			rc = px ? PZ_ERR_IO : PZ_ERR_NOMEM;
		}
	} else {
		rc = PZ_ERR_IO;
	}
	if (rc != PZ_OK)
		pz_diag_add(dl, PZ_ERROR, (enum pz_err)rc, path, 0, 0, "png: cannot read: %s",
		            img.message[0] ? img.message : "out of memory");
	png_image_free(&img);
	pz_free(px);
	pz_free(file);
	return rc;
}
