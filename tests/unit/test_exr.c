/*
** EXR output (src/io/exr.h) and PNG previews (src/io/png.h): a multi-layer
** float image reads back bit for bit with its metadata, exrheader (when
** installed) lists the layers' channels and the attributes, a failed write
** leaves an existing file untouched; the preview maps a constant to the
** sRGB byte computed by hand and a gradient to a monotone ramp.
*/
#include <criterion/criterion.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/alloc.h"
#include "io/exr.h"
#include "io/png.h"

static char g_dir[64];

static const char *tmp_path(const char *name)
{
	static char buf[128];
	if (!g_dir[0]) {
		strcpy(g_dir, "/tmp/pz_exr_XXXXXX");
		cr_assert_not_null(mkdtemp(g_dir));
	}
	snprintf(buf, sizeof buf, "%s/%s", g_dir, name);
	return buf;
}

static void cleanup(void)
{
	if (g_dir[0]) {
		char cmd[128];
		snprintf(cmd, sizeof cmd, "rm -rf '%s'", g_dir);
		if (system(cmd)) { /* best effort */ }
		g_dir[0] = 0;
	}
}

/* An image with values no half float could hold, NaN-free, distinct per channel. */
static float *pattern(int nx, int ny, int n_ch, float seed)
{
	float *d = malloc(sizeof *d * (size_t)nx * (size_t)ny * (size_t)n_ch);
	for (int i = 0; i < nx * ny * n_ch; i++)
		d[i] = seed + 1.0e-7f * (float)i + (float)(i % 7) * 3.25e5f - (i % 3 == 0 ? 1e-30f : 0.0f);
	return d;
}

Test(exr, layers_and_metadata_round_trip, .fini = cleanup)
{
	const int nx = 37, ny = 41; /* not a multiple of the 16 lines of a ZIP chunk */
	static const char *const rgb[] = { "R", "G", "B" }, *const y[] = { "Y" };
	float *a = pattern(nx, ny, 3, 1.0f), *b = pattern(nx, ny, 1, -2.5f), *c = pattern(nx, ny, 3, 7.0f);
	struct pz_exr_layer L[] = {
		{ "direct", 3, rgb, a }, { "direct_err", 1, y, b }, { "ghost", 3, rgb, c },
	};
	const char *meta[] = { "lens", "codev_double_gauss.zmx", "model", "device", "samples", "64",
	                       "units", "lux" };
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	const char *path = tmp_path("img.exr");
	cr_assert_eq(pz_exr_write(path, nx, ny, L, 3, meta, 4, &dl), PZ_OK);
	for (int l = 0; l < 3; l++) {
		int rx, ry;
		float *back;
		cr_assert_eq(pz_exr_read(path, L[l].name, L[l].n_ch, L[l].ch, &rx, &ry, &back, &dl), PZ_OK);
		cr_assert_eq(rx, nx);
		cr_assert_eq(ry, ny);
		cr_assert(!memcmp(back, L[l].data, sizeof(float) * (size_t)(nx * ny * L[l].n_ch)),
		          "layer %s differs", L[l].name);
		pz_free(back);
	}
	/* one channel alone, and the channels in another order */
	static const char *const bg[] = { "B", "G" };
	int rx, ry;
	float *back;
	cr_assert_eq(pz_exr_read(path, "ghost", 2, bg, &rx, &ry, &back, &dl), PZ_OK);
	for (int i = 0; i < nx * ny; i++) {
		cr_assert_eq(back[2 * i], c[3 * i + 2]);
		cr_assert_eq(back[2 * i + 1], c[3 * i + 1]);
	}
	pz_free(back);
	char v[64];
	cr_assert_eq(pz_exr_read_string(path, "lens", v, sizeof v, &dl), PZ_OK);
	cr_assert_str_eq(v, "codev_double_gauss.zmx");
	cr_assert_eq(pz_exr_read_string(path, "units", v, sizeof v, &dl), PZ_OK);
	cr_assert_str_eq(v, "lux");
	cr_assert_eq(dl.n_errors, 0);
	/* a missing channel is named */
	cr_assert_eq(pz_exr_read(path, "scatter", 1, y, &rx, &ry, &back, &dl), PZ_ERR_ARG);
	cr_assert_str_eq(pz_diag_first_error(&dl)->detail, "exr: no channel 'scatter.Y'");
	pz_diag_list_release(&dl);

	/* exrheader (Debian's openexr package) sees the channels and the attributes */
	if (access("/usr/bin/exrheader", X_OK) == 0) {
		char cmd[256];
		snprintf(cmd, sizeof cmd, "exrheader '%s' 2>&1", path);
		FILE *p = popen(cmd, "r");
		cr_assert_not_null(p);
		char out[8192];
		size_t n = fread(out, 1, sizeof out - 1, p);
		out[n] = 0;
		cr_assert_eq(pclose(p), 0, "exrheader failed:\n%s", out);
		static const char *const want[] = {
			"direct.R, 32-bit floating-point", "direct.B, 32-bit floating-point",
			"direct_err.Y, 32-bit floating-point", "ghost.G, 32-bit floating-point",
			"zip, multi-scanline blocks", "lens (type string): \"codev_double_gauss.zmx\"",
			"samples (type string): \"64\"", "units (type string): \"lux\"",
			"dataWindow (type box2i): (0 0) - (36 40)",
		};
		for (size_t k = 0; k < sizeof want / sizeof want[0]; k++)
			cr_assert_not_null(strstr(out, want[k]), "exrheader lacks '%s':\n%s", want[k], out);
	} else {
		cr_log_warn("exrheader not installed: header check skipped");
	}
	free(a);
	free(b);
	free(c);
}

Test(exr, bad_arguments_leave_the_file, .fini = cleanup)
{
	const char *path = tmp_path("keep.exr");
	FILE *f = fopen(path, "w");
	fputs("keep me\n", f);
	fclose(f);
	static const char *const y[] = { "Y" };
	float px[4] = { 1, 2, 3, 4 };
	struct pz_exr_layer L[] = { { "a", 1, y, px }, { "a", 1, y, px } };
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	cr_assert_eq(pz_exr_write(path, 2, 2, L, 2, NULL, 0, &dl), PZ_ERR_ARG);
	cr_assert_str_eq(pz_diag_first_error(&dl)->detail, "exr: channel 'a.Y' given twice");
	const char *meta[] = { "dataWindow", "x" };
	cr_assert_eq(pz_exr_write(path, 2, 2, L, 1, meta, 1, &dl), PZ_ERR_ARG);
	cr_assert_eq(pz_exr_write(path, 0, 2, L, 1, NULL, 0, &dl), PZ_ERR_ARG);
	pz_diag_list_release(&dl);
	char buf[16] = { 0 };
	f = fopen(path, "r");
	cr_assert_not_null(fgets(buf, sizeof buf, f));
	fclose(f);
	cr_assert_str_eq(buf, "keep me\n");
	/* a directory that does not exist: an I/O error, no crash */
	pz_diag_list_init(&dl);
	cr_assert_eq(pz_exr_write("/nonexistent-dir/x.exr", 2, 2, L, 1, NULL, 0, &dl), PZ_ERR_IO);
	pz_diag_list_release(&dl);
	/* not an EXR file */
	pz_diag_list_init(&dl);
	int nx, ny;
	float *d;
	cr_assert_eq(pz_exr_read(path, "a", 1, y, &nx, &ny, &d, &dl), PZ_ERR_IO);
	cr_assert_null(d);
	pz_diag_list_release(&dl);
}

/* sRGB byte of linear v after exposure e, by the formulas of png.h. */
Test(png, constant_maps_to_the_hand_computed_byte, .fini = cleanup)
{
	enum { NX = 8, NY = 5 };
	float img[NX * NY * 3];
	for (int i = 0; i < NX * NY * 3; i++)
		img[i] = 2.0f;
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	const char *path = tmp_path("c.png");
	/* exposure 0.5: x = 1, tone (1 + 1/16) / 2 = 0.53125,
	 * sRGB 1.055 * 0.53125^(1/2.4) - 0.055 = 0.755558, 255 * that = 192.67 -> 193 */
	cr_assert_eq(pz_png_write_preview(path, NX, NY, img, 0.5, &dl), PZ_OK);
	int nx, ny;
	unsigned char *px;
	cr_assert_eq(pz_png_read_rgb8(path, &nx, &ny, &px, &dl), PZ_OK);
	cr_assert_eq(nx, NX);
	cr_assert_eq(ny, NY);
	for (int i = 0; i < NX * NY * 3; i++)
		cr_assert_eq(px[i], 193, "byte %d is %d", i, px[i]);
	pz_free(px);
	/* automatic: the key 0.18 whatever the level: x = 0.18, tone 0.154258,
	 * sRGB 0.429195, 255 * that = 109.44 -> 109 */
	for (int i = 0; i < NX * NY * 3; i++)
		img[i] = 1234.5f;
	cr_assert_eq(pz_png_write_preview(path, NX, NY, img, 0, &dl), PZ_OK);
	cr_assert_eq(pz_png_read_rgb8(path, &nx, &ny, &px, &dl), PZ_OK);
	for (int i = 0; i < NX * NY * 3; i++)
		cr_assert_eq(px[i], 109, "byte %d is %d", i, px[i]);
	pz_free(px);
	cr_assert_eq(dl.n_errors, 0);
	pz_diag_list_release(&dl);
	/* the curve's fixed points */
	cr_assert_eq(pz_png_tone(0), 0);
	cr_assert_eq(pz_png_tone(4), 1);
	cr_assert_float_eq(pz_png_srgb(0.0031308), 0.0404500, 1e-6);
}

Test(png, gradient_is_monotone, .fini = cleanup)
{
	enum { NX = 256, NY = 2 };
	float img[NX * NY * 3];
	for (int y = 0; y < NY; y++)
		for (int x = 0; x < NX; x++)
			for (int c = 0; c < 3; c++) /* 6 decades, some below zero and one NaN */
				img[(y * NX + x) * 3 + c] = x == 0 ? -1.0f : x == 1 ? NAN
				                          : (float)pow(10.0, -3.0 + 6.0 * x / (NX - 1));
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	const char *path = tmp_path("g.png");
	cr_assert_eq(pz_png_write_preview(path, NX, NY, img, 0, &dl), PZ_OK);
	int nx, ny;
	unsigned char *px;
	cr_assert_eq(pz_png_read_rgb8(path, &nx, &ny, &px, &dl), PZ_OK);
	cr_assert_eq(px[0], 0);
	cr_assert_eq(px[3], 0);
	for (int x = 3; x < NX; x++)
		cr_assert_geq(px[3 * x], px[3 * (x - 1)], "not monotone at %d", x);
	cr_assert_lt(px[3 * 2], 10);
	cr_assert_eq(px[3 * (NX - 1)], 255);
	pz_free(px);
	pz_diag_list_release(&dl);
}

/* The stretch of the ghost preview on five pixels of luminance 0, 10, 20,
 * 30, 40 (Rec. 709 weights sum to 1, so a grey v has luminance v), the one
 * of 20 coloured (10, 10, r), r = (20 - 0.7874 * 10) / 0.2126 = 57.04 red:
 * quantiles 0.25 and 0.75 are ranks 1 and 3, black at 10, white at 30;
 * 20 maps to 0.5, sRGB 1.055 * 0.5^(1/2.4) - 0.055 = 0.73536, 255 * that =
 * 187.5 -> 188 for a grey; the coloured pixel's channels scale by 0.5 / 20:
 * green and blue 0.25, sRGB 0.53715 -> 137, red 1.43 clipped -> 255. With
 * gain 2 the white point is 10 + 20 / 2 = 20. */
Test(png, stretch_maps_the_quantiles, .fini = cleanup)
{
	float img[5 * 3] = { 0, 0, 0, 10, 10, 10, 20, 20, 20, 30, 30, 30, 40, 40, 40 };
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	const char *path = tmp_path("s.png");
	int nx, ny;
	unsigned char *px;
	cr_assert_eq(pz_png_write_stretch(path, 5, 1, img, 0.25, 0.75, 1.0, &dl), PZ_OK);
	cr_assert_eq(pz_png_read_rgb8(path, &nx, &ny, &px, &dl), PZ_OK);
	const unsigned char want[5] = { 0, 0, 188, 255, 255 };
	for (int i = 0; i < 5; i++)
		for (int c = 0; c < 3; c++)
			cr_assert_eq(px[3 * i + c], want[i], "pixel %d channel %d: %d", i, c, px[3 * i + c]);
	pz_free(px);
	img[6] = (float)((20.0 - 0.7874 * 10.0) / 0.2126);
	img[7] = img[8] = 10.0f;
	cr_assert_eq(pz_png_write_stretch(path, 5, 1, img, 0.25, 0.75, 1.0, &dl), PZ_OK);
	cr_assert_eq(pz_png_read_rgb8(path, &nx, &ny, &px, &dl), PZ_OK);
	cr_assert(px[6] == 255 && px[7] == 137 && px[8] == 137, "colour (%d, %d, %d)", px[6], px[7],
	          px[8]);
	pz_free(px);
	cr_assert_eq(pz_png_write_stretch(path, 5, 1, img, 0.25, 0.75, 2.0, &dl), PZ_OK);
	cr_assert_eq(pz_png_read_rgb8(path, &nx, &ny, &px, &dl), PZ_OK);
	/* 10 black, 30 white, the coloured 20 at white: green 10 / 20 -> 188 */
	cr_assert(px[3] == 0 && px[7] == 188 && px[9] == 255, "gain 2: %d %d %d", px[3], px[7], px[9]);
	pz_free(px);
	cr_assert_eq(dl.n_errors, 0);
	/* quantiles out of order */
	cr_assert_eq(pz_png_write_stretch(path, 5, 1, img, 0.5, 0.5, 1.0, &dl), PZ_ERR_ARG);
	pz_diag_list_release(&dl);
}

/* Fail the n-th allocation for every n until the write succeeds: each failure
 * is an error with a message and leaves no file (leaks: make check). */
static long countdown;

static void *failing_alloc(void *ud, void *ptr, size_t size)
{
	(void)ud;
	if (size == 0) {
		free(ptr);
		return NULL;
	}
	if (countdown == 0)
		return NULL;
	if (countdown > 0)
		countdown--;
	return realloc(ptr, size);
}

Test(exr, allocation_failures, .fini = cleanup)
{
	static const char *const rgb[] = { "R", "G", "B" };
	float *a = pattern(20, 18, 3, 1.0f);
	struct pz_exr_layer L[] = { { "sum", 3, rgb, a } };
	const char *meta[] = { "units", "lux" };
	const char *path = tmp_path("af.exr");
	char png[128];
	snprintf(png, sizeof png, "%s/af.png", g_dir);
	for (int which = 0; which < 2; which++) {
		long k;
		for (k = 0; k < 100000; k++) {
			struct pz_diag_list dl;
			pz_diag_list_init(&dl);
			pz_set_allocator(failing_alloc, NULL);
			countdown = k;
			int rc = which ? pz_png_write_preview(png, 20, 18, a, 0, &dl)
			               : pz_exr_write(path, 20, 18, L, 1, meta, 1, &dl);
			countdown = -1;
			pz_set_allocator(NULL, NULL);
			if (rc == PZ_OK) {
				pz_diag_list_release(&dl);
				break;
			}
			cr_assert(dl.n_errors > 0, "%s, allocation %ld: status %d without a message",
			          which ? "png" : "exr", k, rc);
			cr_assert_neq(access(which ? png : path, F_OK), 0, "a failed write left a file");
			pz_diag_list_release(&dl);
		}
		cr_assert_gt(k, 1);
		cr_assert_lt(k, 100000);
	}
	int nx, ny;
	float *back;
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	cr_assert_eq(pz_exr_read(path, "sum", 3, rgb, &nx, &ny, &back, &dl), PZ_OK);
	cr_assert(!memcmp(back, a, sizeof(float) * 20 * 18 * 3));
	pz_free(back);
	pz_diag_list_release(&dl);
	free(a);
}
