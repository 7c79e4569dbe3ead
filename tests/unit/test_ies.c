/*
** IES LM-63 reader (src/io/ies.h), on the synthetic files of tests/data/ies
** (README.md there gives their formulas): the flux of I0 cos(theta) is pi I0
** within the stated interpolation error, an isotropic lamp's is 4 pi I0; the
** horizontal symmetries give the same intensity at mirrored angles and the
** same as the full 0-360 table; sampled directions follow I / flux (chi-square,
** fixed seed); every truncation of a valid file gives a located error, never
** a crash; unsupported content is refused with its message; the renderer's
** cosine lookup of a rotational table equals the direction lookup.
*/
#include <criterion/criterion.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/file.h"
#include "core/rng.h"
#include "io/ies.h"

#define DIR "tests/data/ies/"

static struct pz_ies *load(const char *path)
{
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	struct pz_ies *ies = NULL;
	int rc = pz_ies_read_file(path, &ies, &dl);
	char msg[600] = "";
	if (dl.n)
		pz_diag_format(&dl.v[0], msg, sizeof msg);
	cr_assert_eq(rc, PZ_OK, "cannot read %s: %s", path, msg);
	cr_assert_eq(dl.n, 0, "%s: %s", path, msg);
	pz_diag_list_release(&dl);
	return ies;
}

/* The first error's formatted text when reading text, and the status. */
static int read_text(const char *text, char *msg, size_t size)
{
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	struct pz_ies *ies = NULL;
	int rc = pz_ies_read_buffer("lamp.ies", text, strlen(text), &ies, &dl);
	const struct pz_diag *e = pz_diag_first_error(&dl);
	msg[0] = 0;
	if (e)
		pz_diag_format(e, msg, size);
	cr_assert_eq(rc == PZ_OK, ies != NULL);
	cr_assert_eq(rc == PZ_OK, e == NULL);
	pz_ies_free(ies);
	pz_diag_list_release(&dl);
	return rc;
}

Test(ies, cosine_flux_is_pi_i0)
{
	struct pz_ies *ies = load(DIR "cosine.ies");
	cr_assert_eq(ies->version, PZ_IES_2002);
	cr_assert_eq(ies->symmetry, PZ_IES_ROTATIONAL);
	cr_assert_eq(ies->n_v, 19);
	cr_assert_eq(ies->n_kw, 6);
	cr_assert_str_eq(ies->kw[0].key, "TEST");
	cr_assert_str_eq(ies->kw[0].value, "cosine");
	cr_assert_eq(ies->kw[0].line, 2);
	/* Linear interpolation of the concave I0 cos over steps h = 5 deg lies below
	 * it by at most I0 cos(theta) h^2 / 8; times sin(theta) over the hemisphere
	 * (integral 1/2, times 2 pi) the flux is low by at most pi I0 h^2 / 8 =
	 * 2.99 lm. The file's values are rounded to 1e-6 cd (a 1e-5 lm effect). */
	double h = 5 * M_PI / 180, exact = M_PI * 1000;
	double flux = pz_ies_flux(ies);
	cr_assert_lt(flux, exact + 1e-4, "flux %.9g above pi I0", flux);
	cr_assert_gt(flux, exact * (1 - h * h / 8) - 1e-4, "flux %.9g", flux);
	/* the mean error of linear interpolation, |f''| h^2 / 12, predicts the
	 * defect: pi I0 h^2 / 12 = 1.994 lm, to 1 % */
	cr_assert_float_eq(exact - flux, exact * h * h / 12, 0.02, "defect %.6g", exact - flux);
	/* intensity: nodes exactly, linear between, nothing above the horizon */
	cr_assert_float_eq(pz_ies_intensity(ies, 60, 123), 500, 1e-9);
	cr_assert_float_eq(pz_ies_intensity(ies, 62.5, 0), 0.5 * (500 + 422.618262), 1e-9);
	cr_assert_eq(pz_ies_intensity(ies, 91, 0), 0);
	double down[3] = { 0, 0, -1 }, up[3] = { 0, 0, 1 };
	cr_assert_float_eq(pz_ies_intensity_dir(ies, down), 1000, 1e-9);
	cr_assert_eq(pz_ies_intensity_dir(ies, up), 0);
	double cd, th, ph;
	pz_ies_peak(ies, &cd, &th, &ph);
	cr_assert_eq(cd, 1000);
	cr_assert_eq(th, 0);
	/* beam (50 %): cos 60 = 0.5 at a node, so 120 deg; field (10 %): the linear
	 * interpolant reaches 100 cd at 84.258 deg (cos^-1 0.1 = 84.261) */
	double lo, hi;
	cr_assert_float_eq(pz_ies_spread(ies, 0, 0.5, &lo, &hi), 120, 1e-9);
	cr_assert_float_eq(lo, -60, 1e-9);
	cr_assert_float_eq(hi, 60, 1e-9);
	cr_assert_float_eq(pz_ies_spread(ies, 90, 0.1, NULL, NULL), 2 * acos(0.1) * 180 / M_PI, 0.01);
	/* zones add up to the whole; 0-30 deg of I0 cos holds sin^2 30 = 1/4 of pi I0
	 * (less its share of the interpolation defect) */
	cr_assert_float_eq(pz_ies_zone_flux(ies, 0, 90), flux, 1e-9);
	cr_assert_float_eq(pz_ies_zone_flux(ies, 0, 27.5) + pz_ies_zone_flux(ies, 27.5, 180), flux, 1e-9);
	cr_assert_eq(pz_ies_zone_flux(ies, 90, 180), 0);
	cr_assert_float_eq(pz_ies_zone_flux(ies, 0, 30), exact / 4, 0.5);
	pz_ies_free(ies);
}

Test(ies, isotropic_flux_is_4_pi_i0)
{
	for (int k = 0; k < 2; k++) {
		struct pz_ies *ies = load(k ? DIR "isotropic-1986-crlf.ies" : DIR "isotropic.ies");
		cr_assert_eq(ies->version, k ? PZ_IES_1986 : PZ_IES_1995);
		/* a constant is interpolated exactly: only rounding */
		cr_assert_float_eq(pz_ies_flux(ies), 4 * M_PI * 500, 1e-9);
		cr_assert_float_eq(pz_ies_intensity(ies, 137.3, 271.1), 500, 1e-12);
		cr_assert_eq(pz_ies_spread(ies, 0, 0.5, NULL, NULL), 360);
		pz_ies_free(ies);
	}
}

/* I = 1000 cos(theta) (1 + 0.5 cos 2 phi), written in four horizontal layouts. */
Test(ies, symmetries_agree)
{
	static const char *const files[] = { DIR "quad-0-90.ies", DIR "quad-0-180.ies",
	                                     DIR "quad-90-270.ies", DIR "quad-0-360.ies" };
	static const enum pz_ies_symmetry sym[] = { PZ_IES_QUADRANT, PZ_IES_BILATERAL,
	                                            PZ_IES_BILATERAL_90, PZ_IES_FULL };
	struct pz_ies *q[4];
	for (int k = 0; k < 4; k++) {
		q[k] = load(files[k]);
		cr_assert_eq(q[k]->symmetry, sym[k], "%s", files[k]);
	}
	/* cos 2 phi sums to 0 over the 15-degree nodes: the flux is the cosine lamp's */
	struct pz_ies *c = load(DIR "cosine.ies");
	for (int k = 0; k < 4; k++)
		cr_assert_float_eq(pz_ies_flux(q[k]), pz_ies_flux(c), 1e-6, "%s", files[k]);
	for (int a = 0; a <= 360; a += 7)
		for (int t = 0; t <= 90; t += 3) {
			double phi = a + 0.37, th = t + 0.61;
			double ref = pz_ies_intensity(q[3], th, phi);
			/* the mirrors of a quadrant-symmetric lamp */
			double m[4] = { -phi, 180 - phi, 180 + phi, 360 - phi };
			for (int k = 0; k < 4; k++) {
				cr_assert_float_eq(pz_ies_intensity(q[k], th, phi), ref, 1e-9,
				                   "%s at (%g, %g)", files[k], th, phi);
				for (int j = 0; j < 4; j++)
					cr_assert_float_eq(pz_ies_intensity(q[k], th, m[j]), ref, 1e-9,
					                   "%s at (%g, %g)", files[k], th, m[j]);
			}
		}
	/* at a node the table's value: 1000 cos 30 (1 + 0.5 cos 60) */
	cr_assert_float_eq(pz_ies_intensity(q[0], 30, 30), 1000 * cos(M_PI / 6) * 1.25, 1e-5);
	cr_assert_float_eq(pz_ies_intensity(q[2], 30, 330), 1000 * cos(M_PI / 6) * 1.25, 1e-5);
	for (int k = 0; k < 4; k++)
		pz_ies_free(q[k]);
	pz_ies_free(c);

	/* symmetric about C0-C180 only (1 + 0.5 cos phi): 0-180 against 0-345 wrapping */
	struct pz_ies *b = load(DIR "bil-0-180.ies"), *bf = load(DIR "bil-0-345.ies");
	cr_assert_eq(b->symmetry, PZ_IES_BILATERAL);
	cr_assert_eq(bf->symmetry, PZ_IES_FULL);
	/* about C90-C270 only (1 + 0.5 sin phi): 90-270 against 0-360 */
	struct pz_ies *n = load(DIR "b90-90-270.ies"), *nf = load(DIR "b90-0-360.ies");
	cr_assert_eq(n->symmetry, PZ_IES_BILATERAL_90);
	for (int a = 0; a <= 360; a += 11)
		for (int t = 0; t <= 90; t += 4) {
			double phi = a + 0.29, th = t + 0.53;
			cr_assert_float_eq(pz_ies_intensity(b, th, phi), pz_ies_intensity(bf, th, phi), 1e-9);
			cr_assert_float_eq(pz_ies_intensity(b, th, -phi), pz_ies_intensity(b, th, phi), 1e-9);
			cr_assert_float_eq(pz_ies_intensity(n, th, phi), pz_ies_intensity(nf, th, phi), 1e-9);
			cr_assert_float_eq(pz_ies_intensity(n, th, 180 - phi), pz_ies_intensity(n, th, phi), 1e-9);
		}
	/* the C0 side is three times the C180 side: 1.5 / 0.5 */
	cr_assert_float_eq(pz_ies_intensity(b, 40, 0), 3 * pz_ies_intensity(b, 40, 180), 1e-5);
	cr_assert_float_eq(pz_ies_intensity(n, 40, 90), 3 * pz_ies_intensity(n, 40, 270), 1e-5);
	pz_ies_free(b);
	pz_ies_free(bf);
	pz_ies_free(n);
	pz_ies_free(nf);
}

/* Chi-square of sampled directions against the probability of each (theta,
 * phi) bin, integrated from pz_ies_intensity by Gauss-Legendre (8 x 8 points
 * per bin: exact for the bilinear interpolant times a smooth sin theta to far
 * below the statistical error). */
static double bin_prob(const struct pz_ies *ies, double t0, double t1, double p0, double p1)
{
	static const double x[4] = { 0.1834346424956498, 0.5255324099163290, 0.7966664774136267,
	                             0.9602898564975363 };
	static const double w[4] = { 0.3626837833783620, 0.3137066458778873, 0.2223810344533745,
	                             0.1012285362903763 };
	double sum = 0;
	for (int a = 0; a < 8; a++)
		for (int b = 0; b < 8; b++) {
			double xa = a < 4 ? -x[a] : x[a - 4], wa = w[a % 4];
			double xb = b < 4 ? -x[b] : x[b - 4], wb = w[b % 4];
			double th = 0.5 * (t0 + t1) + 0.5 * (t1 - t0) * xa;
			double ph = 0.5 * (p0 + p1) + 0.5 * (p1 - p0) * xb;
			sum += wa * wb * pz_ies_intensity(ies, th, ph) * sin(th * M_PI / 180);
		}
	return sum * 0.25 * (t1 - t0) * (p1 - p0) * (M_PI / 180) * (M_PI / 180) / pz_ies_flux(ies);
}

static void chi_square(const char *path, int nt, double tmax, int np, long n)
{
	struct pz_ies *ies = load(path);
	long *count = pz_calloc((size_t)(nt * np), sizeof *count);
	for (long k = 0; k < n; k++) {
		double u[2] = { pz_rng_uniform(7, 0, (uint64_t)k), pz_rng_uniform(7, 1, (uint64_t)k) };
		double d[3], pdf;
		pz_ies_sample(ies, u, d, &pdf);
		cr_assert_float_eq(d[0] * d[0] + d[1] * d[1] + d[2] * d[2], 1, 1e-12);
		/* the density is I / flux, as pz_ies_pdf says */
		cr_assert_float_eq(pdf, pz_ies_intensity_dir(ies, d) / pz_ies_flux(ies), 1e-12);
		cr_assert_float_eq(pdf, pz_ies_pdf(ies, d), 1e-12);
		double th = atan2(hypot(d[0], d[1]), -d[2]) * 180 / M_PI;
		double ph = atan2(d[1], d[0]) * 180 / M_PI;
		if (ph < 0)
			ph += 360;
		int i = (int)(th / tmax * nt), j = (int)(ph / 360 * np);
		cr_assert_lt(i, nt, "sample above the table at theta %g", th);
		count[(i < nt ? i : nt - 1) * np + (j < np ? j : np - 1)]++;
	}
	double chi2 = 0, total_p = 0;
	int dof = -1;
	for (int i = 0; i < nt; i++)
		for (int j = 0; j < np; j++) {
			double p = bin_prob(ies, tmax * i / nt, tmax * (i + 1) / nt, 360.0 * j / np,
			                    360.0 * (j + 1) / np);
			total_p += p;
			double e = p * (double)n, o = (double)count[i * np + j];
			if (e < 5) { /* too few expected for the statistic: must be near empty */
				cr_assert_leq(o, 5 * e + 10, "bin (%d, %d): %g expected, %g seen", i, j, e, o);
				continue;
			}
			chi2 += (o - e) * (o - e) / e;
			dof++;
		}
	cr_assert_float_eq(total_p, 1, 1e-6, "bins hold %g of the flux", total_p);
	/* the 1e-6 tail: dof + 5 sqrt(2 dof) */
	cr_assert_lt(chi2, dof + 5 * sqrt(2.0 * dof), "%s: chi2 %g for %d degrees of freedom", path,
	             chi2, dof);
	cr_log_info("%s: chi2 %.1f for %d degrees of freedom", path, chi2, dof);
	pz_free(count);
	pz_ies_free(ies);
}

/*
** The renderer's next-event estimate asks a rotational table for the intensity
** at a cosine from the nadir (pz_ies_intensity_nadir_cos, no horizontal angle):
** the same number as pz_ies_intensity_dir toward any unit direction of that
** cosine, bit for bit, at the poles and across the whole sphere; a table with
** horizontal planes (a quadrant) is read in its C0 plane.
*/
Test(ies, nadir_cosine_is_the_direction_value)
{
	static const char *const files[] = { DIR "cosine.ies", DIR "isotropic.ies",
	                                     "examples/scenes/ies/downlight.ies",
	                                     "examples/scenes/ies/spot.ies" };
	for (int f = 0; f < 4; f++) {
		struct pz_ies *ies = load(files[f]);
		cr_assert_eq(ies->symmetry, PZ_IES_ROTATIONAL, "%s", files[f]);
		for (int k = 0; k <= 20000; k++) {
			/* the two poles, then uniform in the cosine */
			double c = k < 2 ? (k ? 1.0 : -1.0) : 1.0 - 2.0 * pz_rng_uniform(17, 0, (uint64_t)k);
			double ph = 2.0 * M_PI * pz_rng_uniform(17, 1, (uint64_t)k);
			double r = sqrt(fmax(0.0, 1.0 - c * c));
			double d[3] = { r * cos(ph), r * sin(ph), -c };
			double n2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
			for (int q = 0; q < 3; q++)
				d[q] /= sqrt(n2);
			double a = pz_ies_intensity_nadir_cos(ies, -d[2]), b = pz_ies_intensity_dir(ies, d);
			cr_assert_eq(a, b, "%s: cos %.17g: %.17g against %.17g", files[f], -d[2], a, b);
		}
		pz_ies_free(ies);
	}
	struct pz_ies *q = load(DIR "quad-0-90.ies");
	for (int t = 0; t <= 90; t += 5) {
		double c = cos(t * M_PI / 180.0);
		cr_assert_float_eq(pz_ies_intensity_nadir_cos(q, c), pz_ies_intensity(q, t, 0.0), 1e-9,
		                   "quadrant table at %d deg", t);
	}
	pz_ies_free(q);
}

Test(ies, sampling_follows_intensity)
{
	/* bins halve the table's cells (so that the within-cell sampling is seen)
	 * and keep the interpolant's kinks on their edges */
	chi_square(DIR "quad-0-90.ies", 36, 90, 48, 400000);
	chi_square(DIR "b90-90-270.ies", 36, 90, 48, 200000);
	chi_square(DIR "isotropic.ies", 36, 180, 8, 100000);
}

/* Every truncation of every test file: PZ_OK (the end was only blanks) or an
 * error with a line number; the first error of a file cut inside the table is
 * the count-giving one. */
Test(ies, every_truncation_is_located)
{
	static const char *const files[] = { DIR "cosine.ies", DIR "quad-90-270.ies",
	                                     DIR "isotropic-1986-crlf.ies" };
	for (size_t f = 0; f < sizeof files / sizeof files[0]; f++) {
		unsigned char *buf;
		size_t len;
		struct pz_diag_list dl;
		pz_diag_list_init(&dl);
		cr_assert_eq(pz_file_read(files[f], &buf, &len, &dl), PZ_OK);
		for (size_t n = 0; n < len; n++) {
			struct pz_diag_list d2;
			pz_diag_list_init(&d2);
			struct pz_ies *ies = NULL;
			int rc = pz_ies_read_buffer("cut.ies", (const char *)buf, n, &ies, &d2);
			if (n == 0) {
				cr_assert_eq(rc, PZ_ERR_EMPTY);
			} else if (rc == PZ_OK) {
				/* only the last value's final digits or the line end can be cut */
				cr_assert_geq(n, len - 12, "%s cut at %zu of %zu reads", files[f], n, len);
			} else {
				const struct pz_diag *e = pz_diag_first_error(&d2);
				cr_assert_not_null(e);
				cr_assert_gt(e->line, 0, "%s cut at %zu: '%s' has no line", files[f], n, e->detail);
			}
			pz_ies_free(ies);
			pz_diag_list_release(&d2);
		}
		pz_free(buf);
		pz_diag_list_release(&dl);
	}
}

Test(ies, located_errors)
{
	char m[600];
	const char *head = "IESNA:LM-63-2002\n[TEST] x\nTILT=NONE\n1 -1 1 3 1 1 2 0 0 0\n1 1 10\n";
	char t[1024];
	/* a short candela table: the count and the last line */
	snprintf(t, sizeof t, "%s0 45 90\n0\n100 50\n", head);
	cr_assert_eq(read_text(t, m, sizeof m), PZ_ERR_SYNTAX);
	cr_assert_str_eq(m, "lamp.ies:8: error: candela table short: expected 3 values, read 2");
	snprintf(t, sizeof t, "%s0 45\n", head);
	read_text(t, m, sizeof m);
	cr_assert_str_eq(m, "lamp.ies:6: error: vertical angles short: expected 3 values, read 2");
	snprintf(t, sizeof t, "%s0 45 90\n0\n100 5O 0\n", head);
	cr_assert_eq(read_text(t, m, sizeof m), PZ_ERR_NUMBER, "%s", m);
	cr_assert_str_eq(m, "lamp.ies:8:5: error: bad number '5O' for a candela value");
	snprintf(t, sizeof t, "%s0 90 45\n0\n100 50 0\n", head);
	read_text(t, m, sizeof m);
	cr_assert_str_eq(m, "lamp.ies:6:6: error: vertical angle '45' does not increase from '90'");
	cr_assert_eq(read_text("IESNA:LM-63-2002\n[TEST] x\nTILT=INCLUDE\n1\n2\n0 90\n1 1\n", m, sizeof m),
	             PZ_ERR_KEYWORD);
	cr_assert_str_eq(m, "lamp.ies:3:1: error: tilt data ('TILT=INCLUDE') are not supported; only 'TILT=NONE'");
	read_text("IESNA:LM-63-1995\nTILT=lamp.tlt\n", m, sizeof m);
	cr_assert_str_eq(m, "lamp.ies:2:1: error: tilt file 'lamp.tlt' is not supported; only 'TILT=NONE'");
	read_text("IESNA:LM-63-2002\n[TEST] x\n", m, sizeof m);
	cr_assert_str_eq(m, "lamp.ies:2: error: no 'TILT=' line: not an IES LM-63 file");
	read_text("IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 3 1 3 2 0 0 0\n1 1 10\n0 45 90\n0\n1 1 1\n", m, sizeof m);
	cr_assert_str_eq(m, "lamp.ies:3:12: error: photometric type 3 (type A) is not supported; only type C (1)");
	read_text("IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 3 2 1 2 0 0 0\n1 1 10\n0 45 90\n0 120\n1 1 1 1 1 1\n",
	          m, sizeof m);
	cr_assert_str_eq(m, "lamp.ies:6:1: error: horizontal angles '0' to '120' are none of the type C "
	                    "layouts (0; 0 to 90; 0 to 180; 90 to 270; 0 to 360)");
	read_text("IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 3 1\n", m, sizeof m);
	cr_assert_str_eq(m, "lamp.ies:3: error: photometric data short: expected 13 values after 'TILT=NONE', read 5");
	read_text("IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 3 1 1 2 0 0 0\n1 1 10\n0 45 90\n0\n0 0 0\n", m, sizeof m);
	cr_assert_str_eq(m, "lamp.ies:7:1: error: the candela table emits no light (all zero, or one vertical angle)");
	/* 1986 free text that begins with "Tilt" is text, "TILT =NONE" the tilt line */
	cr_assert_eq(read_text("Tilted mounting not allowed\nTILT =NONE\n1 1000 1 2 1 1 2 0 0 0\n"
	                       "1 1 10\n0 90\n0\n100 0\n", m, sizeof m), PZ_OK, "%s", m);
	read_text("", m, sizeof m);
	cr_assert_str_eq(m, "lamp.ies: error: empty file");
}

Test(ies, warnings_and_scale)
{
	/* multiplier 2, ballast factor 0.5, a negative value read as 0, a value too many */
	const char *t = "IESNA:LM-63-2002\nTILT=NONE\n1 1000 2 3 1 1 2 0 0 0\n0.5 1 10\n0 45 90\n0\n"
	                "100 -3 0\n7\n";
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	struct pz_ies *ies;
	cr_assert_eq(pz_ies_read_buffer("w.ies", t, strlen(t), &ies, &dl), PZ_OK);
	cr_assert_eq(dl.n_warnings, 2);
	char m[600];
	pz_diag_format(&dl.v[0], m, sizeof m);
	cr_assert_str_eq(m, "w.ies:7:5: warning: 1 negative candela values read as 0");
	pz_diag_format(&dl.v[1], m, sizeof m);
	cr_assert_str_eq(m, "w.ies:8:1: warning: 1 values after the candela table ignored");
	cr_assert_eq(ies->scale, 1);
	cr_assert_eq(pz_ies_intensity(ies, 0, 0), 100);
	cr_assert_eq(ies->lumens_per_lamp, 1000);
	pz_ies_free(ies);
	pz_diag_list_release(&dl);
	/* the second value of the ballast line: a factor in LM-63-1995, the file
	 * generation type in LM-63-2019, not a factor */
	static const char *const v[2] = { "IESNA:LM-63-1995", "IES:LM-63-2019" };
	for (int k = 0; k < 2; k++) {
		char b[256];
		snprintf(b, sizeof b, "%s\nTILT=NONE\n1 -1 2 2 1 1 2 0 0 0\n0.5 %s 10\n0 90\n0\n100 0\n", v[k],
		         k ? "1.10100" : "0.9");
		pz_diag_list_init(&dl);
		cr_assert_eq(pz_ies_read_buffer("s.ies", b, strlen(b), &ies, &dl), PZ_OK);
		cr_assert_float_eq(pz_ies_intensity(ies, 0, 0), k ? 100 : 90, 1e-12);
		pz_ies_free(ies);
		pz_diag_list_release(&dl);
	}
}

/* Fail the n-th allocation for every n until the read succeeds: each failure
 * is PZ_ERR_NOMEM with its message, never a crash (leaks: make check). */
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

Test(ies, allocation_failures)
{
	unsigned char *buf;
	size_t len;
	cr_assert_eq(pz_file_read(DIR "quad-90-270.ies", &buf, &len, NULL), PZ_OK);
	pz_set_allocator(failing_alloc, NULL);
	long k;
	for (k = 0; k < 10000; k++) {
		countdown = k;
		struct pz_diag_list dl;
		pz_diag_list_init(&dl);
		struct pz_ies *ies = NULL;
		int rc = pz_ies_read_buffer("q.ies", (const char *)buf, len, &ies, &dl);
		countdown = -1;
		if (rc == PZ_OK) {
			pz_ies_free(ies);
			pz_diag_list_release(&dl);
			break;
		}
		cr_assert_eq(rc, PZ_ERR_NOMEM, "allocation %ld: status %d", k, rc);
		cr_assert_null(ies);
		pz_diag_list_release(&dl);
	}
	pz_set_allocator(NULL, NULL);
	cr_assert_gt(k, 5, "only %ld allocations", k);
	cr_assert_lt(k, 10000);
	pz_free(buf);
}
