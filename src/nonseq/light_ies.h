/*
** A goniometric light from an IES file: the three callbacks of struct
** pz_light_gonio over a struct pz_ies of src/io/ies.h. Header-only (static
** inline), so src/nonseq/light.c does not depend on src/io.
**
** Use:  pz_light_init(&l, PZ_LIGHT_GONIO, name);
**       pz_light_gonio_from_ies(&l.gonio, ies);   (ies outlives the light)
**       pz_light_set_frame(&l, axis, c0_dir);     (axis = -nadir, see light.h)
**       l.unit = PZ_LIGHT_TABLE; l.gonio_scale = 1; pz_light_prepare(&l, ...);
*/
#ifndef PZ_NONSEQ_LIGHT_IES_H
#define PZ_NONSEQ_LIGHT_IES_H

#include "../io/ies.h"
#include "light.h"

static inline double pz_light_ies_intensity(const void *ctx, const double dir[3])
{
	return pz_ies_intensity_dir((const struct pz_ies *)ctx, dir);
}

/* the axis is -nadir: the cosine from the nadir is -z */
static inline double pz_light_ies_intensity_z(const void *ctx, double z)
{
	return pz_ies_intensity_nadir_cos((const struct pz_ies *)ctx, -z);
}

static inline void pz_light_ies_sample(const void *ctx, const double u[2], double dir[3],
                                       double *pdf_sr)
{
	pz_ies_sample((const struct pz_ies *)ctx, u, dir, pdf_sr);
}

static inline double pz_light_ies_pdf(const void *ctx, const double dir[3])
{
	return pz_ies_pdf((const struct pz_ies *)ctx, dir);
}

/* Fill g from ies (borrowed): callbacks, total flux, peak intensity and
 * whether it is rotational. */
static inline void pz_light_gonio_from_ies(struct pz_light_gonio *g, const struct pz_ies *ies)
{
	double t, p;
	g->ctx = ies;
	g->intensity = pz_light_ies_intensity;
	g->sample = pz_light_ies_sample;
	g->pdf = pz_light_ies_pdf;
	g->flux_lm = pz_ies_flux(ies);
	pz_ies_peak(ies, &g->peak_cd, &t, &p);
	g->rotational = ies->symmetry == PZ_IES_ROTATIONAL;
	g->intensity_z = g->rotational ? pz_light_ies_intensity_z : NULL;
}

#endif
