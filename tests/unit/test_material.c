/*
** Materials: energy balance of every kind, Fresnel and thin-film optics
** against their closed forms, and the samplers against their own eval and
** pdf and against independent Monte Carlo integrals (fixed seeds).
*/
#include <criterion/criterion.h>
#include <math.h>
#include <string.h>

#include "core/rng.h"
#include "nonseq/material.h"

static double dot(const double a[3], const double b[3])
{
	return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* A unit direction toward the surface z = 0 from above at theta (deg), in the xz plane. */
static void incoming(double theta_deg, double wi[3])
{
	double t = theta_deg * M_PI / 180.0;
	wi[0] = sin(t);
	wi[1] = 0.0;
	wi[2] = -cos(t);
}

/* The materials of the paper and of docs/stray-light.md, one of each kind. */
static int all_materials(struct pz_material *m)
{
	pz_material_init_absorber(&m[0], "black");
	pz_material_init_dielectric(&m[1], "glass");
	pz_material_init_fixed(&m[2], "lens surface", 0.01, 0.99);
	pz_material_init_coated(&m[3], "mgf2", 1.38, 0.55);
	pz_material_init_mirror(&m[4], "mirror", 0.95);
	pz_material_init_lambert(&m[5], "lens edge", 0.5, 0.5);
	pz_material_init_lambert(&m[6], "mount", 0.01, 0.0);
	pz_material_init_abg(&m[7], "polished", 0.0025, 0.001, 1.8, 0.9);
	return 8;
}

Test(material, check_all_kinds)
{
	struct pz_material m[8];
	int n = all_materials(m);
	char why[160];
	for (int i = 0; i < n; i++)
		cr_assert_eq(pz_material_check(&m[i], why, sizeof why), 0, "%s: %s", m[i].name, why);
}

Test(material, check_messages)
{
	struct pz_material m;
	char why[160];
	pz_material_init_lambert(&m, "edge", 0.7, 0.5);
	cr_assert_eq(pz_material_check(&m, why, sizeof why), -1);
	cr_assert_str_eq(why, "'edge': r + t = 1.2 exceeds 1");
	pz_material_init_mirror(&m, "m", 1.5);
	cr_assert_eq(pz_material_check(&m, why, sizeof why), -1);
	cr_assert_str_eq(why, "'m': reflectance 1.5 outside [0, 1]");
	pz_material_init_abg(&m, "rough", 0.01, 0.001, 2.0, 0.05);   /* TIS = pi A ln(1 + 1/B) = 0.2170 */
	cr_assert_eq(pz_material_check(&m, why, sizeof why), -1);
	cr_assert_str_eq(why, "'rough': ABg scatter 0.217045 at 0 deg exceeds the reflectance 0.05");
	pz_material_init_abg(&m, "b0", 0.01, 0.0, 2.0, 0.5);
	cr_assert_eq(pz_material_check(&m, why, sizeof why), -1);
	cr_assert_str_eq(why, "'b0': ABg B = 0 is not positive");
	pz_material_init_coated(&m, "c", 0.5, 0.55);
	cr_assert_eq(pz_material_check(&m, why, sizeof why), -1);
	cr_assert_str_eq(why, "'c': coating index 0.5 outside [1, 10)");
	cr_assert_eq(pz_material_check(&m, NULL, 0), -1);
}

/* R + T + A = 1 for random incidences, normals facing either way, both sides. */
Test(material, energy_balance_random)
{
	struct pz_material m[8];
	int n = all_materials(m);
	for (int i = 0; i < n; i++)
		for (int k = 0; k < 2000; k++) {
			double th = 89.99 * pz_rng_uniform(11, (uint64_t)i, (uint64_t)(2 * k));
			double wi[3], nrm[3] = { 0, 0, (k & 1) ? 1.0 : -1.0 };
			incoming(th, wi);
			double n1 = (k & 2) ? 1.0 : 1.7, n2 = (k & 2) ? 1.7 : 1.0;
			double w = 0.36 + 0.47 * pz_rng_uniform(11, (uint64_t)i, (uint64_t)(2 * k + 1));
			struct pz_split s;
			pz_material_split(&m[i], wi, nrm, n1, n2, w, &s);
			double sum = s.spec_r + s.spec_t + s.diff_r + s.diff_t + s.absorbed;
			cr_assert_float_eq(sum, 1.0, 1e-12, "%s at %.3f deg: %.15f", m[i].name, th, sum);
		}
}

/* Normal incidence: R = ((n1 - n2) / (n1 + n2))^2 from either side; 45 deg on
 * n = 1.5: Rs = 0.092013, Rp = 0.0084664 (Hecht, Optics, fig. 4.51 values). */
Test(material, fresnel_values)
{
	double rs, rp;
	double r0 = pz_fresnel(1.0, 1.5, 1.0, &rs, &rp);
	cr_assert_float_eq(r0, 0.04, 1e-15);
	cr_assert_float_eq(rs, rp, 1e-15);
	cr_assert_float_eq(pz_fresnel(1.5, 1.0, 1.0, NULL, NULL), 0.04, 1e-15);
	cr_assert_float_eq(pz_fresnel(1.0, 1.8, 1.0, NULL, NULL), (0.8 / 2.8) * (0.8 / 2.8), 1e-15);
	pz_fresnel(1.0, 1.5, cos(M_PI / 4), &rs, &rp);
	cr_assert_float_eq(rs, 0.0920134, 1e-6, "%.7f", rs);
	cr_assert_float_eq(rp, 0.0084664, 1e-6, "%.7f", rp);
}

/* Brewster: Rp = 0 at atan(n2/n1), from both sides; Rs is not. */
Test(material, brewster)
{
	double pairs[2][2] = { { 1.0, 1.5 }, { 1.5, 1.0 } };
	for (int i = 0; i < 2; i++) {
		double n1 = pairs[i][0], n2 = pairs[i][1], tb = atan(n2 / n1), rs, rp;
		pz_fresnel(n1, n2, cos(tb), &rs, &rp);
		cr_assert_lt(rp, 1e-28, "%g", rp);
		cr_assert_gt(rs, 0.1);
		pz_fresnel(n1, n2, cos(tb + 0.01), &rs, &rp);
		cr_assert_gt(rp, 1e-6);
	}
}

/* TIR: glass to air beyond asin(1/1.5) reflects everything, the material's
 * split says so, and the fixed-R/T surface sends r + t back. */
Test(material, tir)
{
	double tc = asin(1.0 / 1.5) * 180.0 / M_PI;
	double nrm[3] = { 0, 0, 1 }, wi[3];
	struct pz_material d, f;
	pz_material_init_dielectric(&d, "g");
	pz_material_init_fixed(&f, "f", 0.01, 0.99);
	struct pz_split s;
	incoming(tc + 0.01, wi);
	pz_material_split(&d, wi, nrm, 1.5, 1.0, 0.55, &s);
	cr_assert(s.tir);
	cr_assert_eq(s.spec_r, 1.0);
	cr_assert_eq(s.spec_t, 0.0);
	pz_material_split(&f, wi, nrm, 1.5, 1.0, 0.55, &s);
	cr_assert(s.tir);
	cr_assert_float_eq(s.spec_r, 1.0, 1e-15);
	incoming(tc - 0.01, wi);
	pz_material_split(&d, wi, nrm, 1.5, 1.0, 0.55, &s);
	cr_assert(!s.tir);
	cr_assert_lt(s.spec_r, 1.0);
	cr_assert_gt(s.spec_r, 0.5);     /* near the critical angle R rises steeply */
	/* sampling under TIR always reflects */
	incoming(60.0, wi);
	struct pz_bsdf_sample b;
	double u[3] = { 0.999, 0.5, 0.5 };
	cr_assert_eq(pz_material_sample(&d, wi, nrm, 1.5, 1.0, 0.55, u, &b), 0);
	cr_assert_eq(b.event, PZ_EV_SPEC_R);
	cr_assert_float_eq(b.weight, 1.0, 1e-15);
}

/* Directions: the law of reflection and Snell's law, the normal given from
 * either side. */
Test(material, directions)
{
	struct pz_material d;
	pz_material_init_dielectric(&d, "g");
	for (int side = 0; side < 2; side++) {
		double nrm[3] = { 0, 0, side ? -1.0 : 1.0 }, wi[3];
		incoming(30.0, wi);
		struct pz_split s;
		pz_material_split(&d, wi, nrm, 1.0, 1.5, 0.55, &s);
		cr_assert_float_eq(s.wo_r[0], wi[0], 1e-15);
		cr_assert_float_eq(s.wo_r[2], -wi[2], 1e-15);
		cr_assert_float_eq(dot(s.wo_t, s.wo_t), 1.0, 1e-14);
		cr_assert_float_eq(1.5 * s.wo_t[0], 1.0 * wi[0], 1e-14);   /* n sin conserved */
		cr_assert_eq(s.wo_t[1], 0.0);
		cr_assert_lt(s.wo_t[2], 0.0);                               /* goes on through */
	}
}

/* Thin film: a zero-thickness layer is the bare interface (both polarisations,
 * every angle); a quarter wave of index sqrt(n1 n2) cancels reflection at the
 * design wavelength at normal incidence; a half-wave layer is absentee; MgF2
 * (1.38) on 1.52 at its design wavelength: R = ((n1 n2 - nl^2) / (n1 n2 + nl^2))^2. */
Test(material, thin_film)
{
	for (int a = 0; a < 90; a += 7) {
		double c = cos(a * M_PI / 180.0), rs0, rp0, rs, rp;
		pz_fresnel(1.0, 1.5, c, &rs0, &rp0);
		pz_thin_film(1.0, 1.38, 1.5, 0.0, c, 0.55, &rs, &rp);
		cr_assert_float_eq(rs, rs0, 1e-14, "%d deg", a);
		cr_assert_float_eq(rp, rp0, 1e-14, "%d deg", a);
		/* a layer of the incident medium's index is no layer at all */
		pz_thin_film(1.0, 1.0, 1.5, 0.3, c, 0.55, &rs, &rp);
		cr_assert_float_eq(rs, rs0, 1e-14, "%d deg", a);
		cr_assert_float_eq(rp, rp0, 1e-14, "%d deg", a);
	}
	double ng = 1.5, nl = sqrt(ng), d = 0.55 / (4.0 * nl);
	cr_assert_lt(pz_thin_film(1.0, nl, ng, d, 1.0, 0.55, NULL, NULL), 1e-30);
	cr_assert_float_eq(pz_thin_film(1.0, 1.38, 1.5, 0.55 / (4 * 1.38), 1.0, 0.275, NULL, NULL),
	                   0.04, 1e-14);
	double want = (1.52 - 1.38 * 1.38) / (1.52 + 1.38 * 1.38);
	cr_assert_float_eq(pz_thin_film(1.0, 1.38, 1.52, 0.55 / (4 * 1.38), 1.0, 0.55, NULL, NULL),
	                   want * want, 1e-14);
	/* the material: R ~ 0 at design, T = 1 - R, higher away from it */
	struct pz_material m;
	pz_material_init_coated(&m, "ar", nl, 0.55);
	struct pz_split s;
	double wi[3] = { 0, 0, -1 }, nrm[3] = { 0, 0, 1 };
	pz_material_split(&m, wi, nrm, 1.0, ng, 0.55, &s);
	cr_assert_lt(s.spec_r, 1e-30);
	cr_assert_float_eq(s.spec_t, 1.0, 1e-15);
	pz_material_split(&m, wi, nrm, ng, 1.0, 0.55, &s);     /* from the glass side too */
	cr_assert_lt(s.spec_r, 1e-30);
	pz_material_split(&m, wi, nrm, 1.0, ng, 0.40, &s);
	cr_assert_gt(s.spec_r, 1e-3);
	cr_assert_lt(s.spec_r, 0.04);
	/* beyond the critical angle from the glass side: TIR through the layer */
	incoming(45.0, wi);
	pz_material_split(&m, wi, nrm, ng, 1.0, 0.55, &s);
	cr_assert(s.tir);
	cr_assert_eq(s.spec_r, 1.0);
	/* frustrated TIR: the layer evanescent, the far side not (1.7 | 1.2 | 1.6 at
	 * 50 deg): a thin layer leaks, a thick one reflects nearly all */
	double c50 = cos(50.0 * M_PI / 180.0);
	double thin = pz_thin_film(1.7, 1.2, 1.6, 0.01, c50, 0.55, NULL, NULL);
	double thick = pz_thin_film(1.7, 1.2, 1.6, 2.0, c50, 0.55, NULL, NULL);
	cr_assert_lt(thin, 0.2, "%g", thin);
	cr_assert_gt(thick, 0.999, "%g", thick);
}

/* Lambert: the cosines of sampled directions follow P(cos < c) = c^2 (10
 * bins), eval / pdf equals the weight, the pdf integrates to the lobe's
 * probability on each side, and the reflectance integral of eval by uniform
 * hemisphere sampling is rho_r (4 standard errors, fixed seed). */
Test(material, lambert)
{
	struct pz_material m;
	pz_material_init_lambert(&m, "edge", 0.3, 0.5);
	double wi[3], nrm[3] = { 0, 0, -1 };   /* normal on the far side: must be flipped */
	incoming(40.0, wi);
	enum { N = 100000, NB = 10 };
	double hist[NB] = { 0 };
	int nr = 0;
	for (int k = 0; k < N; k++) {
		double u[3] = { pz_rng_uniform(5, 0, (uint64_t)k), pz_rng_uniform(5, 1, (uint64_t)k),
		                pz_rng_uniform(5, 2, (uint64_t)k) };
		struct pz_bsdf_sample s;
		cr_assert_eq(pz_material_sample(&m, wi, nrm, 1.0, 1.0, 0.55, u, &s), 0);
		cr_assert(!s.delta);
		cr_assert_float_eq(s.weight, 0.8, 1e-12);
		double pdf, fc = pz_material_eval(&m, wi, s.wo, nrm, 1.0, 1.0, 0.55, &pdf);
		cr_assert_float_eq(pdf, s.pdf, 1e-12 * pdf + 1e-300);
		cr_assert_float_eq(fc / pdf, s.weight, 1e-9);
		if (s.event == PZ_EV_DIFF_R) {
			nr++;
			cr_assert_gt(s.wo[2], 0.0);
			int b = (int)(s.wo[2] * s.wo[2] * NB);
			hist[b < NB ? b : NB - 1] += 1.0;
		} else {
			cr_assert_eq(s.event, PZ_EV_DIFF_T);
			cr_assert_lt(s.wo[2], 0.0);
		}
	}
	double p = 0.3 / 0.8;
	cr_assert(fabs(nr - p * N) < 4.0 * sqrt(N * p * (1 - p)), "%d", nr);
	for (int b = 0; b < NB; b++)
		cr_assert(fabs(hist[b] - nr / (double)NB) < 4.0 * sqrt(nr * 0.1 * 0.9), "bin %d %.0f", b,
		          hist[b]);
	/* uniform hemisphere estimate of integral f cos dw above, and of the pdf */
	double s1 = 0, s2 = 0, ps = 0;
	for (int k = 0; k < N; k++) {
		double z = pz_rng_uniform(6, 0, (uint64_t)k), ph = 2 * M_PI * pz_rng_uniform(6, 1, (uint64_t)k);
		double r = sqrt(1 - z * z), wo[3] = { r * cos(ph), r * sin(ph), z }, pdf;
		double e = pz_material_eval(&m, wi, wo, nrm, 1.0, 1.0, 0.55, &pdf) * 2 * M_PI;
		s1 += e;
		s2 += e * e;
		ps += pdf * 2 * M_PI;
	}
	double mean = s1 / N, se = sqrt((s2 / N - mean * mean) / N);
	cr_assert(fabs(mean - 0.3) < 4 * se, "%.5f +- %.1e", mean, se);
	cr_assert_float_eq(ps / N, p, 0.01);
	/* a ray in the face's plane, or not a number, is refused */
	const double along[3] = { 1, 0, 0 }, nan3[3] = { NAN, 0, 0 }, u[3] = { 0.5, 0.5, 0.5 };
	struct pz_bsdf_sample s;
	cr_assert_eq(pz_material_sample(&m, along, nrm, 1.0, 1.0, 0.55, u, &s), -1);
	cr_assert_eq(s.event, PZ_EV_ABSORB);
	cr_assert_eq(pz_material_sample(&m, nan3, nrm, 1.0, 1.0, 0.55, u, &s), -1);
}

/* Reciprocity f(wi, wo) = f(-wo, -wi) for the reflecting lobes (eval returns
 * f |cos wo|, so divide it out), random pairs. */
Test(material, reciprocity)
{
	struct pz_material m[2];
	pz_material_init_lambert(&m[0], "l", 0.6, 0.2);
	pz_material_init_abg(&m[1], "abg", 0.01, 0.002, 1.5, 0.9);
	double nrm[3] = { 0.0, 0.6, 0.8 };
	for (int i = 0; i < 2; i++)
		for (int k = 0; k < 500; k++) {
			double a[3], b[3];
			for (int j = 0; j < 2; j++) {
				double *v = j ? b : a;
				double z = pz_rng_uniform(9, (uint64_t)j, (uint64_t)k);
				double ph = 2 * M_PI * pz_rng_uniform(9, (uint64_t)j + 2, (uint64_t)k);
				double r = sqrt(1 - z * z), t[3] = { r * cos(ph), r * sin(ph), z };
				/* rotate so z is along nrm: frame (x, nrm x x, nrm) */
				double ex[3] = { 1, 0, 0 }, ey[3] = { 0, 0.8, -0.6 };
				for (int c = 0; c < 3; c++)
					v[c] = t[0] * ex[c] + t[1] * ey[c] + t[2] * nrm[c];
			}
			double wi[3] = { -a[0], -a[1], -a[2] };    /* arrives from the a side */
			double f1 = pz_material_eval(&m[i], wi, b, nrm, 1, 1, 0.55, NULL) / dot(b, nrm);
			double wi2[3] = { -b[0], -b[1], -b[2] };
			double f2 = pz_material_eval(&m[i], wi2, a, nrm, 1, 1, 0.55, NULL) / dot(a, nrm);
			cr_assert_float_eq(f1, f2, 1e-9 * f1, "%s: %g vs %g", m[i].name, f1, f2);
		}
}

/* ABg at normal incidence with g = 2 has the closed form TIS = pi A ln(1 + 1/B). */
Test(material, abg_tis_closed_form)
{
	struct pz_material m;
	pz_material_init_abg(&m, "g2", 0.002, 0.003, 2.0, 0.9);
	double want = M_PI * 0.002 * log(1.0 + 1.0 / 0.003);
	cr_assert_float_eq(pz_material_abg_tis_exact(&m, 0.0), want, 1e-9 * want, "%.10f vs %.10f",
	                   pz_material_abg_tis_exact(&m, 0.0), want);
	cr_assert_float_eq(pz_material_abg_tis(&m, 0.0), want, 1e-9 * want);
	/* between the table's nodes the interpolated TIS stays within 1e-3 relative */
	for (double a = 0.5; a < 89.0; a += 7.3) {
		double s = sin(a * M_PI / 180.0), e = pz_material_abg_tis_exact(&m, s);
		cr_assert_float_eq(pz_material_abg_tis(&m, s), e, 1e-3 * e, "%.1f deg", a);
	}
	/* grazing: half the lobe leaves the disc */
	double g = pz_material_abg_tis_exact(&m, 1.0);
	cr_assert_lt(g, 0.6 * want);
	cr_assert_gt(g, 0.4 * want);
}

/* ABg: the TIS integrated numerically equals (i) a plain Monte Carlo integral
 * of the BSDF over the unit disc of direction cosines and (ii) the mean of
 * the sampler's lobe weights times the lobe's probability; eval / pdf is the
 * weight; the split is TIS diffuse and r - TIS specular. */
Test(material, abg_sampling)
{
	const double angles[3] = { 0.0, 30.0, 70.0 };
	struct pz_material m;
	pz_material_init_abg(&m, "fred default", 0.0025, 0.001, 1.8, 0.9);
	double nrm[3] = { 0, 0, 1 };
	for (int ia = 0; ia < 3; ia++) {
		double wi[3];
		incoming(angles[ia], wi);
		double s0 = sin(angles[ia] * M_PI / 180.0);
		double tis = pz_material_abg_tis_exact(&m, s0);
		struct pz_split sp;
		pz_material_split(&m, wi, nrm, 1.0, 1.0, 0.55, &sp);
		cr_assert_float_eq(sp.diff_r, pz_material_abg_tis(&m, s0), 1e-15);
		cr_assert_float_eq(sp.spec_r, 0.9 - sp.diff_r, 1e-15);
		cr_assert_float_eq(sp.absorbed, 0.1, 1e-15);
		/* (i) stratified uniform samples on the disc of the BSDF */
		const int N = 200000;
		double a1 = 0, a2 = 0;
		for (int k = 0; k < N; k++) {
			double r = sqrt(pz_rng_uniform(21, 0, (uint64_t)k));
			double ph = 2 * M_PI * pz_rng_uniform(21, 1, (uint64_t)k);
			double bx = r * cos(ph) - s0, by = r * sin(ph);
			double f = 0.0025 / (0.001 + pow(sqrt(bx * bx + by * by), 1.8)) * M_PI;
			a1 += f;
			a2 += f * f;
		}
		double mu = a1 / N, se = sqrt((a2 / N - mu * mu) / N);
		cr_assert(fabs(mu - tis) < 4 * se, "%.0f deg: uniform %.6f +- %.1e vs %.6f",
		          angles[ia], mu, se, tis);
		/* (ii) the sampler, forced into the ABg lobe by u[0] */
		double w1 = 0, w2 = 0;
		double prob = sp.diff_r / 0.9;
		for (int k = 0; k < N; k++) {
			double u[3] = { 1.0 - 1e-9 * pz_rng_uniform(22, 0, (uint64_t)k),
			                pz_rng_uniform(22, 1, (uint64_t)k), pz_rng_uniform(22, 2, (uint64_t)k) };
			struct pz_bsdf_sample s;
			pz_material_sample(&m, wi, nrm, 1.0, 1.0, 0.55, u, &s);
			double w = 0.0;
			if (s.event == PZ_EV_DIFF_R) {
				cr_assert(!s.delta);
				cr_assert_float_eq(dot(s.wo, s.wo), 1.0, 1e-12);
				cr_assert_gt(s.wo[2], 0.0);
				double pdf, fc = pz_material_eval(&m, wi, s.wo, nrm, 1.0, 1.0, 0.55, &pdf);
				cr_assert_float_eq(pdf, s.pdf, 1e-6 * pdf);
				cr_assert_float_eq(fc / pdf, s.weight, 1e-6 * s.weight);
				w = s.weight * prob;
			} else {
				cr_assert_eq(s.event, PZ_EV_ABSORB);
			}
			w1 += w;
			w2 += w * w;
		}
		double mw = w1 / N, sw = sqrt((w2 / N - mw * mw) / N);
		cr_assert(fabs(mw - tis) < 4 * sw + 1e-6 * tis, "%.0f deg: sampled %.6f +- %.1e vs %.6f",
		          angles[ia], mw, sw, tis);
	}
}

/* Delta materials: the sampled event frequencies follow the split, weights
 * are (1 - A), eval is 0. */
Test(material, specular_sampling)
{
	struct pz_material m;
	pz_material_init_fixed(&m, "paper", 0.01, 0.99);
	double wi[3], nrm[3] = { 0, 0, 1 };
	incoming(20.0, wi);
	int nr = 0;
	const int N = 100000;
	for (int k = 0; k < N; k++) {
		double u[3] = { pz_rng_uniform(3, 0, (uint64_t)k), 0.5, 0.5 };
		struct pz_bsdf_sample s;
		pz_material_sample(&m, wi, nrm, 1.0, 1.5, 0.55, u, &s);
		cr_assert(s.delta);
		cr_assert_float_eq(s.weight, 1.0, 1e-12);
		nr += s.event == PZ_EV_SPEC_R;
	}
	cr_assert(fabs(nr - 0.01 * N) < 4 * sqrt(N * 0.01 * 0.99), "%d", nr);
	double pdf = 1;
	cr_assert_eq(pz_material_eval(&m, wi, wi, nrm, 1.0, 1.5, 0.55, &pdf), 0.0);
	cr_assert_eq(pdf, 0.0);
	pz_material_init_mirror(&m, "m", 0.8);
	struct pz_bsdf_sample s;
	double u[3] = { 0.3, 0.1, 0.1 };
	pz_material_sample(&m, wi, nrm, 1.0, 1.0, 0.55, u, &s);
	cr_assert_eq(s.event, PZ_EV_SPEC_R);
	cr_assert_float_eq(s.weight, 0.8, 1e-15);
	pz_material_init_absorber(&m, "b");
	pz_material_sample(&m, wi, nrm, 1.0, 1.0, 0.55, u, &s);
	cr_assert_eq(s.event, PZ_EV_ABSORB);
	cr_assert_eq(s.weight, 0.0);
}

/* docs/stray-light.md's sanity numbers: a 50% / 50% Lambertian lens edge has
 * BRDF = BTDF = 0.159 sr^-1, a 1% diffuse mount 3.2e-3 sr^-1. */
Test(material, lambert_brdf_values)
{
	struct pz_material e, h;
	pz_material_init_lambert(&e, "edge", 0.5, 0.5);
	pz_material_init_lambert(&h, "housing", 0.01, 0.0);
	double wi[3], nrm[3] = { 0, 0, 1 };
	incoming(30.0, wi);
	double up[3] = { 0.6, 0.0, 0.8 }, down[3] = { 0.0, 0.6, -0.8 };
	cr_assert_float_eq(pz_material_eval(&e, wi, up, nrm, 1, 1.5, 0.55, NULL) / 0.8, 0.159, 5e-4);
	cr_assert_float_eq(pz_material_eval(&e, wi, down, nrm, 1, 1.5, 0.55, NULL) / 0.8, 0.159, 5e-4);
	cr_assert_float_eq(pz_material_eval(&h, wi, up, nrm, 1, 1, 0.55, NULL) / 0.8, 3.2e-3, 5e-5);
	cr_assert_eq(pz_material_eval(&h, wi, down, nrm, 1, 1, 0.55, NULL), 0.0);
}

/* The device's named materials carry the paper's properties (docs/paper.md:
 * lens surfaces R 1% / T 99% specular, edges 50% / 50% diffuse, mounts 1%
 * diffuse, mirrors 100%), each in energy balance; an unknown name is refused. */
Test(material, named_device_materials)
{
	static const struct { const char *name; double sr, st, dr, dt; } want[] = {
		{ "paper-ar", 0.01, 0.99, 0, 0 },  { "mirror", 1, 0, 0, 0 },
		{ "lens-edge", 0, 0, 0.5, 0.5 },   { "mount", 0, 0, 0.01, 0 },
		{ "housing", 0, 0, 0.01, 0 },      { "black", 0, 0, 0, 0 },
	};
	double wi[3] = { 0, 0, 1 }, n[3] = { 0, 0, -1 };
	for (size_t i = 0; i < sizeof want / sizeof *want; i++) {
		struct pz_material m;
		char why[128];
		cr_assert_eq(pz_material_init_named(&m, want[i].name), 0, "%s", want[i].name);
		cr_expect_eq(pz_material_check(&m, why, sizeof why), 0, "%s: %s", want[i].name, why);
		struct pz_split s;
		pz_material_split(&m, wi, n, 1.0, 1.5, 0.55, &s);
		cr_expect(fabs(s.spec_r - want[i].sr) < 1e-12 && fabs(s.spec_t - want[i].st) < 1e-12 &&
		          fabs(s.diff_r - want[i].dr) < 1e-12 && fabs(s.diff_t - want[i].dt) < 1e-12,
		          "%s: split %g %g %g %g", want[i].name, s.spec_r, s.spec_t, s.diff_r, s.diff_t);
	}
	struct pz_material m;
	cr_expect_eq(pz_material_init_named(&m, "paper_ar"), -1);
}
