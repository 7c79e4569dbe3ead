/*
** The three lens models of docs/paper.md ("Three models of an optical
** device") as cameras: from a sensor point and a pupil sample to a ray that
** leaves the lens into the scene (backward, for path tracing), and from a ray
** that enters the lens to a sensor point (forward, for light tracing).
**
** Frame: the device frame of the nonsequential stage, millimetres, lens
** surface 1's vertex at the origin, optical axis +z toward the image. The
** sensor is a plane z = sensor_z normal to the axis.
**
** Image irradiance (docs/paper.md): E(p) = integral over the exit pupil of
** L(p, -w) cos(theta) dw. Every model samples a plane disk or box B parallel
** to the sensor at distance d from it, uniformly (pdf 1 / area(B)); with rho
** the distance from the sensor point to the sample, dw = cos(theta) dA /
** rho^2 and cos(theta) = d / rho, so one sample estimates E by
**   L * area(B) * d^2 / rho^4                      (pbrt-v4's T cos^4 / (pdf z^2))
** the "solid angle of the pupil divided by the rays" of the paper, with the
** cos^4 law built in.
**
** - IDEAL: thin-lens imaging 1/a' - 1/a = 1/f' about the principal planes,
**   pupils as given (a lens without a prescription: both pupils are the lens
**   aperture f / (2 N) in the principal plane at z = 0), distortion through
**   a mapping h = f g(theta) (g = tan: rectilinear; else the fitted
**   polynomial of src/fit/ideal.h). Sampled region: the exit pupil.
**   The object-space ray starts at the entrance-pupil point with the same
**   normalised coordinates as the exit-pupil sample and passes through the
**   object conjugate of the sensor point on the focused object plane (a
**   sphere about the entrance pupil for an equidistant, fisheye mapping).
** - LENS: the real lens traced sequentially backward along its ray path
**   (src/seq/trace.h); a ray that leaves the path (misses, is blocked, TIR)
**   is killed. Sampled region: a per-field-band bound of the exit pupil on
**   the rear vertex plane, found by tracing a grid of rays (a box, as
**   pbrt-v4's RealisticCamera::BoundExitPupil, then cut into rows, each
**   narrowed to the span its traced rays pass within, plus a column: the
**   vignetted pupil's shape, not its box), rotated to the azimuth of the
**   sensor point; or, for the benchmark baselines, a disc on that plane: the whole
**   rear opening of the device (REAR: its housing radius, 1.2 times the
**   largest clear semi-diameter, the device's default housing) or the whole
**   rear surface (REAR_SURFACE: its mechanical radius, the largest clear
**   radius of the rear element or its MEMA).
** - DEVICE: the rear opening (REAR, the default) or the rear surface
**   (REAR_SURFACE) is sampled and the ray is handed to the nonsequential
**   device (path.c); the camera only generates it. With the device's faces
**   lossless and its other parts absorbing, DEVICE with REAR_SURFACE is
**   plain Monte Carlo toward the whole rear surface without a ray path: the
**   baseline of the lens model's ray path (tests/bench/bench_render.c).
*/
#ifndef PZ_NONSEQ_CAMERA_H
#define PZ_NONSEQ_CAMERA_H

#include <stdbool.h>

#include "../core/diag.h"
#include "../lens/lens.h"
#include "../seq/trace.h"

enum pz_model { PZ_MODEL_AUTO = 0, PZ_MODEL_IDEAL, PZ_MODEL_LENS, PZ_MODEL_DEVICE };
const char *pz_model_name(enum pz_model m);
/* "auto", "ideal", "lens", "device" -> the model; -1 when none. */
int pz_model_parse(const char *s);

/* Mapping of the ideal model: image height h = f g(theta) at infinity. */
enum pz_map { PZ_MAP_TAN = 0, PZ_MAP_POLY_TAN, PZ_MAP_POLY_THETA };

/* The ideal lens, device frame, mm. */
struct pz_ideal_lens {
	double f;                /* focal length (n = n' = 1) */
	double z_p, z_pp;        /* front and rear principal planes */
	double z_ep, r_ep;       /* entrance pupil: plane and radius */
	double z_xp, r_xp;       /* exit pupil */
	double transmission;     /* T, 1 by default */
	enum pz_map map;
	int n_coef;              /* POLY: h / f = sum c[k] v^(2k+1), v = tan or theta */
	double coef[10];
};

/* An ideal lens of focal length f_mm, f-number fno, thin (pupils at z = 0). */
void pz_ideal_lens_thin(struct pz_ideal_lens *il, double f_mm, double fno);

/* Pupil-sampling region of the lens model. */
enum pz_lens_sampling { PZ_SAMPLE_PUPIL = 0, PZ_SAMPLE_REAR, PZ_SAMPLE_REAR_SURFACE };

#define PZ_CAMERA_BANDS 64
#define PZ_CAMERA_ROWS 128

struct pz_camera {
	enum pz_model model;
	double sensor_z;         /* device frame */
	double sensor_half_diag; /* mm: the bounds cover the sensor out to here */
	/* IDEAL */
	struct pz_ideal_lens ideal;
	double obj_z;            /* the focused object plane (-INFINITY: at infinity) */
	/* LENS and DEVICE */
	const struct pz_lens *lens;   /* borrowed */
	struct pz_lens *spec;         /* owned copy at the render's wavelengths */
	double unit_mm;               /* lens unit in mm */
	struct pz_trace_sys sys;      /* the lens at the render's wavelengths */
	struct pz_ray_path back, fwd; /* image..1 and 1..image */
	int n_waves;
	double *waves_um;             /* the wavelengths of sys's table */
	double rear_z, rear_r;        /* rear vertex plane and aperture radius, mm */
	double housing_r;             /* the device's rear opening (REAR sampling), mm */
	double rear_mech_r;           /* the rear surface's mechanical radius (REAR_SURFACE), mm */
	double front_z, front_r;      /* surface 1's vertex plane and aperture radius, mm */
	enum pz_lens_sampling sampling;
	/* exit-pupil bounds on the rear plane per radial band of the sensor, in
	 * the frame where the sensor point lies on +x: the box [x0, x1] x
	 * [y0, y1], cut into PZ_CAMERA_ROWS rows of equal height, each with the
	 * span [a, b] its rays pass within (a = b: none), row_cdf their area
	 * fractions (row_cdf[k][0] = 0) and band_area the rows' area (mm^2) */
	double band[PZ_CAMERA_BANDS][4];
	double row[PZ_CAMERA_BANDS][PZ_CAMERA_ROWS][2];
	double row_cdf[PZ_CAMERA_BANDS][PZ_CAMERA_ROWS + 1];
	double band_area[PZ_CAMERA_BANDS];
	bool prepared;
};

/*
** An ideal camera: sensor at the image of the plane obj_z (mm, device frame;
** -INFINITY for infinity) through il. PZ_OK or PZ_ERR_ARG (object inside the
** focal length, f <= 0) in dl.
*/
int pz_camera_init_ideal(struct pz_camera *c, const struct pz_ideal_lens *il, double obj_z,
                         double sensor_half_diag, struct pz_diag_list *dl);

/*
** A lens or device camera on lens (media resolved; borrowed, must outlive c),
** its image surface being the sensor, traced at n_waves wavelengths waves_um
** (the render's spectral nodes; indices at each from the lens's glasses).
** The exit-pupil bounds are found by tracing (sampling PUPIL). PZ_OK, or an
** error in dl (PZ_ERR_TRACE: no ray passes the lens; PZ_ERR_NOMEM).
*/
int pz_camera_init_lens(struct pz_camera *c, enum pz_model model, const struct pz_lens *lens,
                        const double *waves_um, int n_waves, double sensor_half_diag,
                        struct pz_diag_list *dl);
void pz_camera_release(struct pz_camera *c);

/* One camera ray in the device frame. */
struct pz_cam_ray {
	double o[3], d[3];       /* leaves the lens (backward) or the sensor (DEVICE) */
	double weight;           /* area(B) d^2 / rho^4 (T included): multiply by L */
	int wave;                /* index into the camera's wavelengths */
};

/*
** Backward ray from sensor point (x, y) (on the plane sensor_z) with pupil
** sample u[2] in [0,1)^2 at wavelength index wave (LENS, DEVICE) or any
** wavelength (IDEAL, wave ignored). false when the ray is killed (weight 0).
*/
bool pz_camera_ray(const struct pz_camera *c, double x, double y, const double u[2], int wave,
                   struct pz_cam_ray *r);

/*
** n backward rays at once (LENS: one sequential trace of the batch b, grown
** as needed and owned by the caller); r[i].weight is 0 for a killed ray.
** 0, or -1 when b cannot grow.
*/
int pz_camera_rays(const struct pz_camera *c, size_t n, const double *x, const double *y,
                   const double (*u)[2], const int *wave, struct pz_cam_ray *r,
                   struct pz_ray_batch *b);

/*
** Forward: a ray (o, d) in the device frame entering the lens (IDEAL: at the
** entrance pupil plane; LENS: from object space toward surface 1) at wave.
** On success the sensor point (x, y) where it lands, the flux factor T it
** keeps, and true; false if the lens stops it. For IDEAL the ray must cross
** the entrance pupil disk.
*/
bool pz_camera_forward(const struct pz_camera *c, const double o[3], const double d[3], int wave,
                       double *x, double *y, double *t);

/*
** Sample a point on the entrance region the forward rays must cross: a
** point q with pdf 1 / *area on a disk normal to the axis, from u[2]. IDEAL:
** the entrance pupil; LENS: 1.5 times surface 1's aperture on its vertex plane.
*/
void pz_camera_entrance(const struct pz_camera *c, const double u[2], double q[3], double *area);

/* The f-number the sensor sees on axis: d_xp / (2 r_xp) (IDEAL), for reports. */
double pz_camera_working_fno(const struct pz_camera *c);

#endif
