/*
** CIE tables, illuminants, photometry and wavelength sampling, against the
** published values of CIE 018:2019 and CIE 15:2004 and their own invariants.
*/
#include <criterion/criterion.h>
#include <math.h>

#include "core/rng.h"
#include "core/spectrum.h"

/* The sum of ybar over the 1 nm table is 106.856895 (CIE 018:2019, table of
 * the CIE 1931 observer; the normalising constant of CIE 15 for 1 nm data);
 * the trapezoid differs from the plain sum by half the end values (5e-6). */
Test(spectrum, ybar_integral)
{
	struct pz_spectrum e;
	pz_spectrum_init(&e, PZ_SPECTRUM_E);
	double xyz[3];
	pz_spectrum_xyz_integral(&e, xyz);
	cr_assert_float_eq(xyz[1] * 1000.0, 106.857, 1e-3, "%.6f", xyz[1] * 1000.0);
	/* Equal energy has equal X, Y and Z by construction of the 1931 observer
	 * (to the 4 significant figures of the table's normalisation). */
	cr_assert_float_eq(xyz[0] / xyz[1], 1.0, 2e-4, "%.6f", xyz[0] / xyz[1]);
	cr_assert_float_eq(xyz[2] / xyz[1], 1.0, 5e-4, "%.6f", xyz[2] / xyz[1]);
}

/* Table values themselves: ybar(555 nm) = 1, xbar(600 nm) = 1.0622,
 * zbar(450 nm) = 1.77211; interpolation halfway between 555 and 556 nm. */
Test(spectrum, cmf_values)
{
	double xyz[3];
	pz_cie_xyz(0.555, xyz);
	cr_assert_float_eq(xyz[1], 1.0, 1e-12);
	pz_cie_xyz(0.600, xyz);
	cr_assert_float_eq(xyz[0], 1.0622, 1e-12);
	pz_cie_xyz(0.450, xyz);
	cr_assert_float_eq(xyz[2], 1.77211, 1e-12);
	cr_assert_float_eq(pz_cie_y(0.5555), 0.5 * (1.0 + 0.9998567), 1e-12);
	cr_assert_eq(pz_cie_y(0.3599), 0.0);
	cr_assert_eq(pz_cie_y(0.8301), 0.0);
	cr_assert_float_eq(pz_cie_y(0.830), 0.00000045181, 1e-15);
}

/* D65 through the observer has the white point x = 0.31272, y = 0.32903
 * (CIE 15:2004 table T.3, 1 nm data), and maps to sRGB (1, 1, 1) once Y = 1. */
Test(spectrum, d65_white)
{
	struct pz_spectrum d;
	pz_spectrum_init(&d, PZ_SPECTRUM_D65);
	cr_assert_float_eq(pz_spectrum_eval(&d, 0.560), 100.0, 1e-12);
	double xyz[3], rgb[3];
	pz_spectrum_xyz_integral(&d, xyz);
	double s = xyz[0] + xyz[1] + xyz[2];
	cr_assert_float_eq(xyz[0] / s, 0.31272, 5e-5, "x %.6f", xyz[0] / s);
	cr_assert_float_eq(xyz[1] / s, 0.32903, 5e-5, "y %.6f", xyz[1] / s);
	double n[3] = { xyz[0] / xyz[1], 1.0, xyz[2] / xyz[1] };
	pz_xyz_to_srgb(n, rgb);
	for (int c = 0; c < 3; c++)
		cr_assert_float_eq(rgb[c], 1.0, 1e-3, "rgb[%d] = %.6f", c, rgb[c]);
}

/* Illuminant A: CIE 15:2004 table T.1 gives 0.930483 at 300 nm, 9.7951 at
 * 380 nm, 100 at 560 and 241.675 at 780 nm; white point x = 0.44758,
 * y = 0.40745. A is Planck at 2856 K in today's c2 (to 1e-4 relative). */
Test(spectrum, illuminant_a)
{
	struct pz_spectrum a;
	pz_spectrum_init(&a, PZ_SPECTRUM_A);
	cr_assert_float_eq(pz_spectrum_eval(&a, 0.300), 0.930483, 1e-6);
	cr_assert_float_eq(pz_spectrum_eval(&a, 0.380), 9.7951, 1e-4);
	cr_assert_float_eq(pz_spectrum_eval(&a, 0.560), 100.0, 1e-12);
	cr_assert_float_eq(pz_spectrum_eval(&a, 0.780), 241.675, 1e-3);
	double xyz[3];
	pz_spectrum_xyz_integral(&a, xyz);
	double s = xyz[0] + xyz[1] + xyz[2];
	cr_assert_float_eq(xyz[0] / s, 0.44758, 5e-5, "x %.6f", xyz[0] / s);
	cr_assert_float_eq(xyz[1] / s, 0.40745, 5e-5, "y %.6f", xyz[1] / s);
	struct pz_spectrum bb;
	double t = 2848.0 * 14387.768775 / 14350.0;   /* 2856 K */
	pz_spectrum_init_blackbody(&bb, t);
	for (double w = 0.38; w <= 0.78; w += 0.05)
		cr_assert_float_eq(pz_spectrum_eval(&bb, w) * 100.0, pz_spectrum_eval(&a, w),
		                   1e-9 * pz_spectrum_eval(&a, w), "%.3f um", w);
}

/* Planck: the peak of the spectral radiance is at b / T (Wien, b = 2897.771955
 * um K); the integral over all wavelengths is sigma T^4 / pi. */
Test(spectrum, planck)
{
	double T = 5000.0, peak = 2897.771955 / T, h = 1e-4;
	cr_assert_gt(pz_planck(peak, T), pz_planck(peak - h, T));
	cr_assert_gt(pz_planck(peak, T), pz_planck(peak + h, T));
	double sum = 0.0, dw = 1e-4;
	for (double w = 0.5 * dw; w < 100.0; w += dw)
		sum += pz_planck(w, T) * dw;
	double sigma = 5.670374419e-8;
	cr_assert_float_eq(sum, sigma * T * T * T * T / M_PI, 1e-5 * sum, "%.6e", sum);
}

/* A monochromatic watt at 555 nm is 683 lm: K_m ybar(555) = 683.002. With a
 * narrow table spectrum (1 nm triangle at 555) normalised to 1 W: 683 lm. */
Test(spectrum, luminous_efficacy)
{
	cr_assert_float_eq(PZ_KM * pz_cie_y(0.555), 683.002, 1e-9);
	const double w[3] = { 0.554, 0.555, 0.556 }, v[3] = { 0.0, 1.0, 0.0 };
	struct pz_spectrum s;
	pz_spectrum_init_table(&s, w, v, 3);
	/* radiant power of the table spectrum: integral of S dl = 1e-3 (um) */
	double phi_e = 1e-3;
	double lm_per_w = PZ_KM * pz_spectrum_y_integral(&s) / phi_e;
	cr_assert_float_eq(lm_per_w, 683.002, 0.02, "%.4f", lm_per_w);
}

/* The wavelength pdf integrates to 1 over 360-830 nm, is 0 outside, and the
 * sampler's histogram (100 bins, 200000 samples) follows it within 5 sigma. */
Test(spectrum, wave_sampler)
{
	double sum = 0.0, dw = 1e-6;
	for (double w = 0.359; w < 0.831; w += dw)
		sum += pz_spectrum_wave_pdf(w + 0.5 * dw) * dw;
	cr_assert_float_eq(sum, 1.0, 1e-4, "%.6f", sum);
	cr_assert_eq(pz_spectrum_wave_pdf(0.35), 0.0);
	cr_assert_eq(pz_spectrum_wave_pdf(0.84), 0.0);

	enum { NB = 94, NS = 200000 };
	double hist[NB] = { 0 }, bw = (0.830 - 0.360) / NB;
	for (int k = 0; k < NS; k++) {
		double pdf, w = pz_spectrum_sample_wave(pz_rng_uniform(7, 1, (uint64_t)k), &pdf);
		cr_assert(w >= 0.360 && w <= 0.830);
		cr_assert_float_eq(pdf, pz_spectrum_wave_pdf(w), 1e-9 * pdf, "%.6f", w);
		int b = (int)((w - 0.360) / bw);
		if (b == NB)
			b--;
		hist[b] += 1.0;
	}
	for (int b = 0; b < NB; b++) {
		double p = 0.0, lo = 0.360 + b * bw;
		for (int j = 0; j < 100; j++)
			p += pz_spectrum_wave_pdf(lo + (j + 0.5) * bw / 100) * bw / 100;
		double mean = p * NS, sd = sqrt(NS * p * (1.0 - p));
		cr_assert(fabs(hist[b] - mean) < 5.0 * sd + 1.0, "bin %d: %.0f vs %.1f", b, hist[b],
		          mean);
	}
	/* The inverse CDF at the ends and in the middle. */
	double pdf;
	cr_assert_float_eq(pz_spectrum_sample_wave(0.0, &pdf), 0.360, 1e-12);
	cr_assert_float_eq(pz_spectrum_sample_wave(nextafter(1.0, 0.0), &pdf), 0.830, 1e-9);
}

/* What the sampler is for (spectrum.h): one sample's relative variance of
 * X, Y and Z, E[(f cmf / pdf)^2] / (integral f cmf)^2 - 1, by quadrature on
 * 0.1 nm for a flat spectrum and for illuminant A. The ybar half of the
 * density is what brings Y down from 0.69 (xbar + ybar + zbar alone: 0.687,
 * 0.618 under A, computed with the same table). */
Test(spectrum, wave_sampler_variance)
{
	struct pz_spectrum flat, a;
	pz_spectrum_init(&flat, PZ_SPECTRUM_E);
	pz_spectrum_init(&a, PZ_SPECTRUM_A);
	const struct pz_spectrum *sp[2] = { &flat, &a };
	const double want[2][3] = { { 0.464, 0.222, 3.221 }, { 1.015, 0.266, 2.889 } };
	for (int k = 0; k < 2; k++) {
		double i1[3] = { 0 }, i2[3] = { 0 }, dw = 1e-4;
		for (double w = 0.360 + 0.5 * dw; w < 0.830; w += dw) {
			double xyz[3], p = pz_spectrum_wave_pdf(w), f = pz_spectrum_eval(sp[k], w);
			pz_cie_xyz(w, xyz);
			for (int c = 0; c < 3; c++) {
				i1[c] += f * xyz[c] * dw;
				i2[c] += f * f * xyz[c] * xyz[c] / p * dw;
			}
		}
		for (int c = 0; c < 3; c++) {
			double v = i2[c] / (i1[c] * i1[c]) - 1.0;
			cr_assert_float_eq(v, want[k][c], 0.01, "spectrum %d, %c: %.4f", k, "XYZ"[c], v);
		}
	}
}

/* The stratified set: n wavelengths, each from frac(u + k/n) with the pdf of
 * the single sampler; the per-path estimate of integral ybar is unbiased. */
Test(spectrum, stratified_waves)
{
	const int n = 4;
	double w[4], p[4];
	pz_spectrum_sample_waves(0.9, n, w, p);
	for (int k = 0; k < n; k++) {
		double pk, wk = pz_spectrum_sample_wave(fmod(0.9 + 0.25 * k, 1.0), &pk);
		cr_assert_float_eq(w[k], wk, 1e-15);
		cr_assert_float_eq(p[k], pk, 1e-12);
	}
	/* Mean of the per-path estimate (1/n) sum ybar / pdf: the integral, 0.106857 um. */
	double s = 0.0, s2 = 0.0;
	const int N = 20000;
	for (int i = 0; i < N; i++) {
		pz_spectrum_sample_waves(pz_rng_uniform(3, 0, (uint64_t)i), n, w, p);
		double e = 0.0;
		for (int k = 0; k < n; k++)
			e += pz_cie_y(w[k]) / p[k] / n;
		s += e;
		s2 += e * e;
	}
	double mean = s / N, se = sqrt((s2 / N - mean * mean) / N);
	cr_assert(fabs(mean - 0.1068569) < 4.0 * se + 1e-9, "%.6f +- %.2e", mean, se);
}

Test(spectrum, srgb_encode)
{
	cr_assert_float_eq(pz_srgb_encode(0.0), 0.0, 1e-15);
	cr_assert_float_eq(pz_srgb_encode(1.0), 1.0, 1e-15);
	cr_assert_float_eq(pz_srgb_encode(0.0031308), 0.0031308 * 12.92, 1e-12);
	cr_assert_float_eq(pz_srgb_encode(0.18), 0.4613561, 1e-6);
	struct pz_spectrum s;
	cr_assert_eq(pz_spectrum_init_named(&s, "D65"), 0);
	cr_assert_eq(s.kind, PZ_SPECTRUM_D65);
	cr_assert_eq(pz_spectrum_init_named(&s, "F2"), -1);
}

/* A sub-range (380-780 nm, the scene's default): the pdf integrates to 1 on
 * it, is the full-range pdf over the sub-range's probability, and samples
 * stay inside; the estimate of integral_380^780 ybar is unbiased. */
Test(spectrum, wave_sub_range)
{
	const double lo = 0.380, hi = 0.780;
	double sum = 0.0, mass = 0.0, dw = 1e-6;
	for (double w = 0.359; w < 0.831; w += dw) {
		sum += pz_spectrum_wave_pdf_in(w + 0.5 * dw, lo, hi) * dw;
		if (w + 0.5 * dw >= lo && w + 0.5 * dw <= hi)
			mass += pz_spectrum_wave_pdf(w + 0.5 * dw) * dw;
	}
	cr_assert_float_eq(sum, 1.0, 1e-4, "%.6f", sum);
	cr_assert_float_eq(pz_spectrum_wave_pdf_in(0.555, lo, hi), pz_spectrum_wave_pdf(0.555) / mass,
	                   1e-3 * pz_spectrum_wave_pdf(0.555) / mass);
	cr_assert_eq(pz_spectrum_wave_pdf_in(0.379, lo, hi), 0.0);
	double ytrue = 0.0;
	for (int i = 20; i <= 420; i++) {
		double w = (360 + i) * 1e-3;
		ytrue += pz_cie_y(w) * ((i == 20 || i == 420) ? 0.5 : 1.0) * 1e-3;
	}
	double s1 = 0.0, s2 = 0.0, w[3], p[3];
	const int N = 20000;
	for (int i = 0; i < N; i++) {
		pz_spectrum_sample_waves_in(pz_rng_uniform(4, 0, (uint64_t)i), 3, lo, hi, w, p);
		double e = 0.0;
		for (int k = 0; k < 3; k++) {
			cr_assert(w[k] >= lo && w[k] <= hi, "%.9f", w[k]);
			cr_assert_float_eq(p[k], pz_spectrum_wave_pdf_in(w[k], lo, hi), 1e-9 * p[k]);
			e += pz_cie_y(w[k]) / p[k] / 3.0;
		}
		s1 += e;
		s2 += e * e;
	}
	double mean = s1 / N, se = sqrt((s2 / N - mean * mean) / N);
	cr_assert(fabs(mean - ytrue) < 4.0 * se + 1e-9, "%.7f +- %.1e vs %.7f", mean, se, ytrue);
	double pdf = 1.0;
	cr_assert_eq(pz_spectrum_sample_wave_in(0.5, 0.9, 1.0, &pdf), 0.9);
	cr_assert_eq(pdf, 0.0);
}
