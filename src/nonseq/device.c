/*
** The device: lens elements as solids (optical surfaces, rims, edges), the
** stop plate, mirror substrates and the mount parts, in the device frame.
*/
#include "device.h"

#include <math.h>
#include <stdatomic.h>
#include <stdio.h>
#include <string.h>

#include "../core/alloc.h"
#include "../io/mesh.h"
#include "../lens/glass.h"

#define MAT_DIELECTRIC "dielectric"
#define MAT_MIRROR "mirror"
#define MAT_EDGE "lens-edge"
#define MAT_MOUNT "mount"

static const char *src_name(const struct pz_lens *lens)
{
	return lens->source ? lens->source : "<memory>";
}

/* ---- building blocks ----------------------------------------------------------- */

static int add_part(struct pz_device *d, size_t *cap, const char *name, enum pz_ns_kind kind,
                    const char *material, int lens_surf, int face)
{
	if (pz_grow((void **)&d->part, cap, (size_t)d->n_part + 1, sizeof *d->part))
		return -1;
	struct pz_device_part *p = &d->part[d->n_part];
	memset(p, 0, sizeof *p);
	snprintf(p->name, sizeof p->name, "%s", name);
	p->kind = kind;
	snprintf(p->material, sizeof p->material, "%s", material);
	p->lens_surf = lens_surf;
	p->face = face;
	p->first_shape = d->n_shape;
	p->object = -1;
	return d->n_part++;
}

/* Append a shape to the last part. */
static int add_shape(struct pz_device *d, size_t *cap, enum pz_ns_shape shape,
                     const struct pz_ns_frame *fr, int surf, double a0, double a1, double a2,
                     double a3)
{
	if (pz_grow((void **)&d->shape, cap, (size_t)d->n_shape + 1, sizeof *d->shape))
		return -1;
	struct pz_device_shape *s = &d->shape[d->n_shape++];
	memset(s, 0, sizeof *s);
	s->shape = shape;
	s->fr = *fr;
	s->surf = surf;
	s->a[0] = a0; s->a[1] = a1; s->a[2] = a2; s->a[3] = a3;
	d->part[d->n_part - 1].n_shapes++;
	return 0;
}

static int add_face(struct pz_device *d, size_t *cap, int surf, int part, int front, int back)
{
	if (pz_grow((void **)&d->face, cap, (size_t)d->n_face + 1, sizeof *d->face))
		return -1;
	struct pz_device_face *f = &d->face[d->n_face];
	memset(f, 0, sizeof *f);
	f->lens_surf = surf;
	f->part = part;
	f->medium_surf[PZ_NS_FRONT] = front;
	f->medium_surf[PZ_NS_BACK] = back;
	return d->n_face++;
}

/* The device frame of surface i: the sequential frame scaled to mm. */
static void surf_frame(const struct pz_device *d, int i, struct pz_ns_frame *fr)
{
	memcpy(fr->rot, d->sys.rot[i], sizeof fr->rot);
	for (int k = 0; k < 3; k++)
		fr->org[k] = d->sys.org[i][k] * d->mm;
	fr->scale = d->mm;
}

static bool glass_after(const struct pz_lens *lens, int i)
{
	const struct pz_medium *m = pz_lens_medium_after(lens, i);
	return m && m->kind != PZ_MEDIUM_AIR;
}

/* Clear radii of surface i: hole (CLAP rmin; on a mirror also a central
 * OBSC, the hole of a Cassegrain primary) and outer radius; false when the
 * surface gives none. */
static bool clear_radius(const struct pz_surface *s, double *r_in, double *r_out)
{
	*r_in = 0.0;
	*r_out = s->semi_diam;
	if (s->medium.kind == PZ_MEDIUM_MIRROR && s->aper.kind == PZ_APER_CIRC_OBSC && s->aper.a <= 0.0 &&
	    s->aper.b > 0.0 && s->aper.dx == 0.0 && s->aper.dy == 0.0) {
		*r_in = s->aper.b;
	} else if (s->aper.kind == PZ_APER_CIRCULAR) {
		*r_in = s->aper.a > 0.0 ? s->aper.a : 0.0;
		if (s->aper.b > 0.0)
			*r_out = s->aper.b;
	} else if (s->aper.kind == PZ_APER_FLOAT && s->aper.a > 0.0) {
		*r_out = s->aper.a;
	}
	return *r_out > 0.0 && isfinite(*r_out) && *r_in < *r_out;
}

static double rim_sag(const struct pz_device *d, int i, double r)
{
	double z, zx, zy;
	if (!pz_surf_sag(&d->sys.geom[i], r, 0.0, &z, &zx, &zy))
		return NAN;
	return z;
}

/* Surface j's vertex and axis in surface i's frame (lens units): z of the
 * vertex, and whether j is only shifted along i's axis. */
static double z_in_frame(const struct pz_device *d, int i, int j, bool *coaxial)
{
	const double *ri = d->sys.rot[i], *rj = d->sys.rot[j];
	double v[3] = { d->sys.org[j][0] - d->sys.org[i][0], d->sys.org[j][1] - d->sys.org[i][1],
	                d->sys.org[j][2] - d->sys.org[i][2] };
	double l[3];
	for (int c = 0; c < 3; c++)
		l[c] = ri[c] * v[0] + ri[3 + c] * v[1] + ri[6 + c] * v[2];
	bool ok = fabs(l[0]) <= 1e-9 * (1.0 + fabs(l[2])) && fabs(l[1]) <= 1e-9 * (1.0 + fabs(l[2]));
	for (int k = 0; k < 9 && ok; k++)
		ok = fabs(ri[k] - rj[k]) <= 1e-12;
	*coaxial = ok;
	return l[2];
}

static void frame_rot_z(const struct pz_ns_frame *f, double deg, struct pz_ns_frame *out)
{
	struct pz_ns_frame rz;
	pz_ns_frame_identity(&rz);
	double a = deg * (M_PI / 180.0), c = cos(a), s = sin(a);
	if (deg == 0.0)
		c = 1.0, s = 0.0;
	rz.rot[0] = c; rz.rot[1] = -s;
	rz.rot[3] = s; rz.rot[4] = c;
	pz_ns_frame_compose(f, &rz, out);
}

/* ---- mounts ------------------------------------------------------------------------ */

/*
** A mesh part: the file loaded in lens units (scale: lens units per file
** unit), rotated about x, then y, then z, translated, in its surface's frame.
** 0, 1 (an error in dl) or -1 (no memory).
*/
static int add_mesh_part(struct pz_device *d, const struct pz_mount_part *mp,
                         const struct pz_ns_frame *fr, size_t *cap_part,
                         size_t *cap_shape, struct pz_diag_list *dl)
{
	struct pz_mesh mesh;
	pz_mesh_init(&mesh);
	if (!mp->file || pz_mesh_load(mp->file, mp->scale, &mesh, dl) != PZ_OK)
		return 1;
	double r[9] = { 1, 0, 0, 0, 1, 0, 0, 0, 1 };
	for (int ax = 0; ax < 3; ax++) {
		/* r = R_ax r: x first, then y, then z */
		double a = mp->rotate_deg[ax] * (M_PI / 180.0), c = cos(a), s = sin(a), m[9] = { 0 }, t[9];
		if (mp->rotate_deg[ax] == 0.0)
			continue;
		int i = (ax + 1) % 3, j = (ax + 2) % 3;
		m[ax * 3 + ax] = 1.0;
		m[i * 3 + i] = c; m[i * 3 + j] = -s;
		m[j * 3 + i] = s; m[j * 3 + j] = c;
		for (int u = 0; u < 3; u++)
			for (int v = 0; v < 3; v++)
				t[u * 3 + v] = m[u * 3] * r[v] + m[u * 3 + 1] * r[3 + v] + m[u * 3 + 2] * r[6 + v];
		memcpy(r, t, sizeof t);
	}
	double xf[12] = { r[0], r[1], r[2], mp->translate[0], r[3], r[4], r[5], mp->translate[1],
	                  r[6], r[7], r[8], mp->translate[2] };
	pz_mesh_transform(&mesh, xf);
	double *v = pz_malloc(mesh.n_v * 3 * sizeof *v);
	unsigned *tri = pz_malloc(mesh.n_tri * 3 * sizeof *tri);
	int part = v && tri ? add_part(d, cap_part, mp->name, mp->kind, mp->material, -1, -1) : -1;
	if (part < 0 || add_shape(d, cap_shape, PZ_NS_TRIANGLES, fr, -1, 0, 0, 0, 0)) {
		pz_free(v);
		pz_free(tri);
		pz_mesh_release(&mesh);
		return -1;
	}
	memcpy(v, mesh.v, mesh.n_v * 3 * sizeof *v);
	for (size_t k = 0; k < mesh.n_tri * 3; k++)
		tri[k] = (unsigned)mesh.tri[k];
	struct pz_device_shape *sh = &d->shape[d->n_shape - 1];
	sh->mesh_v = v;
	sh->mesh_tri = tri;
	sh->mesh_nv = mesh.n_v;
	sh->mesh_nt = mesh.n_tri;
	pz_mesh_release(&mesh);
	return 0;
}

static int build_mounts(struct pz_device *d, const struct pz_mount *m, size_t *cap_part,
                        size_t *cap_shape, struct pz_diag_list *dl)
{
	int bad = 0;
	const char *mfile = m->source ? m->source : "<mount>";
	for (int k = 0; k < m->n_parts; k++) {
		const struct pz_mount_part *mp = &m->parts[k];
		char loc[256];
		snprintf(loc, sizeof loc, "%s: %s", mfile, mp->pointer);
		if (mp->surface < 1 || mp->surface >= d->lens->n_surf) {
			pz_diag_add(dl, PZ_ERROR, PZ_ERR_RANGE, loc, 0, 0,
			            "'surface' %d is not a surface of the lens (1 to %d)", mp->surface,
			            d->lens->n_surf - 1);
			bad = 1;
			continue;
		}
		struct pz_ns_frame fr;
		surf_frame(d, mp->surface, &fr);
		if (mp->type == PZ_MOUNT_MESH) {
			int r = add_mesh_part(d, mp, &fr, cap_part, cap_shape, dl);
			if (r < 0)
				return -1;
			bad |= r;
			continue;
		}
		if (add_part(d, cap_part, mp->name, mp->kind, mp->material, -1, -1) < 0)
			return -1;
		int e = 0;
		switch (mp->type) {
		case PZ_MOUNT_TUBE:
			if (mp->r_in == mp->r_out) {
				e |= add_shape(d, cap_shape, PZ_NS_CYLINDER, &fr, -1, mp->r_in, mp->z0, mp->z1, 0);
				break;
			}
			e |= add_shape(d, cap_shape, PZ_NS_CYLINDER, &fr, -1, mp->r_in, mp->z0, mp->z1, 0);
			e |= add_shape(d, cap_shape, PZ_NS_CYLINDER, &fr, -1, mp->r_out, mp->z0, mp->z1, 0);
			e |= add_shape(d, cap_shape, PZ_NS_ANNULUS_SHAPE, &fr, -1, mp->z0, mp->r_in, mp->r_out, 0);
			e |= add_shape(d, cap_shape, PZ_NS_ANNULUS_SHAPE, &fr, -1, mp->z1, mp->r_in, mp->r_out, 0);
			break;
		case PZ_MOUNT_ANNULUS:
			e |= add_shape(d, cap_shape, PZ_NS_ANNULUS_SHAPE, &fr, -1, mp->z0, mp->r_in, mp->r_out, 0);
			break;
		case PZ_MOUNT_CONE: {
			double t = mp->thickness;
			e |= add_shape(d, cap_shape, PZ_NS_CONE, &fr, -1, mp->r0, mp->z0, mp->r1, mp->z1);
			if (t > 0.0) {
				e |= add_shape(d, cap_shape, PZ_NS_CONE, &fr, -1, mp->r0 + t, mp->z0, mp->r1 + t, mp->z1);
				e |= add_shape(d, cap_shape, PZ_NS_ANNULUS_SHAPE, &fr, -1, mp->z0, mp->r0, mp->r0 + t, 0);
				e |= add_shape(d, cap_shape, PZ_NS_ANNULUS_SHAPE, &fr, -1, mp->z1, mp->r1, mp->r1 + t, 0);
			}
			break;
		}
		case PZ_MOUNT_VANES:
			for (int v = 0; v < mp->n; v++) {
				struct pz_ns_frame fv;
				frame_rot_z(&fr, mp->angle_deg + 360.0 * v / mp->n, &fv);
				e |= add_shape(d, cap_shape, PZ_NS_RECT, &fv, -1, mp->z0, mp->r_in, mp->r_out,
				               0.5 * mp->width);
			}
			break;
		case PZ_MOUNT_MESH:
			break;
		}
		if (e)
			return -1;
	}
	return bad;
}

/* ---- the lens ------------------------------------------------------------------------ */

static void shape_bounds(const struct pz_device_shape *s, const struct pz_device *d, double lo[3],
                         double hi[3])
{
	double l[3], h[3];
	switch (s->shape) {
	case PZ_NS_SURFACE: {
		double zl = INFINITY, zh = -INFINITY;
		for (int i = 0; i <= 16; i++) {
			double r = s->a[0] + (s->a[1] - s->a[0]) * i / 16, z = rim_sag(d, s->surf, r);
			if (isfinite(z)) {
				zl = fmin(zl, z);
				zh = fmax(zh, z);
			}
		}
		if (!(zl <= zh))
			zl = zh = 0.0;
		l[0] = l[1] = -s->a[1]; h[0] = h[1] = s->a[1]; l[2] = zl; h[2] = zh;
		break;
	}
	case PZ_NS_CYLINDER:
		l[0] = l[1] = -s->a[0]; h[0] = h[1] = s->a[0]; l[2] = s->a[1]; h[2] = s->a[2];
		break;
	case PZ_NS_ANNULUS_SHAPE:
		l[0] = l[1] = -s->a[2]; h[0] = h[1] = s->a[2]; l[2] = h[2] = s->a[0];
		break;
	case PZ_NS_CONE: {
		double r = fmax(s->a[0], s->a[2]);
		l[0] = l[1] = -r; h[0] = h[1] = r; l[2] = s->a[1]; h[2] = s->a[3];
		break;
	}
	case PZ_NS_RECT:
		l[0] = s->a[1]; h[0] = s->a[2]; l[1] = -s->a[3]; h[1] = s->a[3]; l[2] = h[2] = s->a[0];
		break;
	case PZ_NS_TRIANGLES:
		for (size_t k = 0; k < s->mesh_nv; k++) {
			double w[3];
			pz_ns_frame_point_to_world(&s->fr, &s->mesh_v[3 * k], w);
			for (int i = 0; i < 3; i++) {
				lo[i] = fmin(lo[i], w[i]);
				hi[i] = fmax(hi[i], w[i]);
			}
		}
		return;
	default:
		l[0] = l[1] = l[2] = h[0] = h[1] = h[2] = 0.0;
		break;
	}
	for (int c = 0; c < 8; c++) {
		double p[3] = { (c & 1) ? h[0] : l[0], (c & 2) ? h[1] : l[1], (c & 4) ? h[2] : l[2] }, w[3];
		pz_ns_frame_point_to_world(&s->fr, p, w);
		for (int k = 0; k < 3; k++) {
			lo[k] = fmin(lo[k], w[k]);
			hi[k] = fmax(hi[k], w[k]);
		}
	}
}

/*
** The indices at the last wavelength asked, per thread: a path or a photon
** keeps its wavelength, so the glass model runs once per surface and path
** rather than at every hit. A pure memo (the same numbers bit for bit), keyed
** by the device's build serial so a device rebuilt at the same address is a
** new key.
*/
#define INDEX_MEMO 128
static _Thread_local struct {
	unsigned long serial;
	double wave;
	double n[INDEX_MEMO];
	unsigned char set[INDEX_MEMO];
} index_memo;
static atomic_ulong device_serial;

int pz_device_build(struct pz_device *d, const struct pz_lens *lens, const struct pz_mount *m,
                    struct pz_diag_list *dl)
{
	memset(d, 0, sizeof *d);
	d->serial = atomic_fetch_add(&device_serial, 1) + 1;
	d->stop_part = -1;
	pz_ns_frame_identity(&d->place);
	const char *src = src_name(lens);
	if (pz_trace_sys_init(&d->sys, lens, dl))
		return -1;
	d->lens = lens;
	d->mm = pz_unit_mm(lens->unit);
	int n = lens->n_surf, last = n - 2;  /* the image surface is not part of the device */
	size_t cap_part = 0, cap_shape = 0, cap_face = 0;
	int bad = 0;
	int *face_of = pz_calloc((size_t)n, sizeof *face_of);
	double *rc = pz_calloc((size_t)n, sizeof *rc), *rh = pz_calloc((size_t)n, sizeof *rh);
	d->medium = pz_malloc((size_t)n * sizeof *d->medium);
	if (!face_of || !rc || !rh || !d->medium)
		goto nomem;
	for (int i = 0; i < n; i++)
		d->medium[i] = -1;
	const char *edge_mat = m && m->edge_material[0] ? m->edge_material : MAT_EDGE;

	/* Optical faces: every surface with glass on a side, and mirrors */
	int mirrors = 0;
	double r_max = 0.0;
	for (int i = 1; i <= last; i++) {
		const struct pz_surface *s = &lens->surf[i];
		face_of[i] = -1;
		if (s->type == PZ_SURF_COORDBRK)
			continue;
		bool mirror = s->medium.kind == PZ_MEDIUM_MIRROR;
		bool optical = mirror || glass_after(lens, i - 1) || glass_after(lens, i);
		if (mirror)
			mirrors++;
		if (!optical && !s->stop)
			continue;
		if (s->type == PZ_SURF_PARAXIAL) {
			pz_diag_add(dl, PZ_ERROR, PZ_ERR_SURFACE, src, s->line, 0,
			            "surface %d: a paraxial surface has no solid for the device", i);
			bad = 1;
			continue;
		}
		if (!clear_radius(s, &rh[i], &rc[i])) {
			pz_diag_add(dl, PZ_ERROR, PZ_ERR_SURFACE, src, s->line, 0,
			            "surface %d: no semi-diameter for the device", i);
			bad = 1;
			continue;
		}
		r_max = fmax(r_max, fmax(rc[i], s->has_mema ? s->mech_semi_diam : 0.0));
		if (!optical)
			continue;
		/* After surface i light travels +z locally when the mirrors so far are even */
		bool fwd = mirrors % 2 == 0;
		bool fwd_in = (mirrors - (mirror ? 1 : 0)) % 2 == 0;
		int front = fwd ? i : i - 1, back = fwd ? i - 1 : i;
		if (mirror)   /* the medium before, on the side light comes from */
			front = back = i - 1;
		(void)fwd_in;
		const struct pz_mount_face *ov = m ? pz_mount_face_find(m, i) : NULL;
		const char *mat = ov && ov->material[0] ? ov->material : mirror ? MAT_MIRROR : MAT_DIELECTRIC;
		char name[64];
		snprintf(name, sizeof name, "surface %d", i);
		int part = add_part(d, &cap_part, name, mirror ? PZ_NS_MIRROR : PZ_NS_LENS_SURFACE, mat, i, -1);
		int f = part < 0 ? -1 : add_face(d, &cap_face, i, part, front, back);
		if (f < 0)
			goto nomem;
		d->part[part].face = f;
		d->face[f].mirror = mirror;
		d->face[f].cemented = !mirror && glass_after(lens, i - 1) && glass_after(lens, i);
		d->face[f].r_in = rh[i];
		d->face[f].r_clear = rc[i];
		d->face[f].coating = s->coating;
		face_of[i] = f;
		struct pz_ns_frame fr;
		surf_frame(d, i, &fr);
		if (add_shape(d, &cap_shape, PZ_NS_SURFACE, &fr, i, rh[i], rc[i], 0, 0))
			goto nomem;
	}
	if (bad)
		goto fail;

	/* Elements: chains of optical surfaces with glass between them */
	for (int i = 1; i <= last; i++) {
		if (face_of[i] < 0 || d->face[face_of[i]].mirror || glass_after(lens, i - 1) ||
		    !glass_after(lens, i))
			continue;
		int chain[64], nc = 0;
		for (int j = i; j <= last && nc < 64;) {
			chain[nc++] = j;
			if (!glass_after(lens, j))
				break;
			int k = j + 1;
			while (k <= last && face_of[k] < 0)
				k++;
			if (k > last || d->face[face_of[k]].mirror) {
				pz_diag_add(dl, PZ_ERROR, PZ_ERR_SURFACE, src, lens->surf[j].line, 0,
				            "surface %d: the glass after it reaches no lens surface or a mirror; "
				            "the device has no solid for it", j);
				bad = 1;
				break;
			}
			j = k;
		}
		if (bad)
			break;
		double rm = 0.0;
		for (int c = 0; c < nc; c++) {
			const struct pz_surface *s = &lens->surf[chain[c]];
			rm = fmax(rm, fmax(rc[chain[c]], s->has_mema ? s->mech_semi_diam : 0.0));
		}
		for (int c = 0; c < nc; c++)
			d->face[face_of[chain[c]]].r_mech = rm;
		/* Rims: flat rings from the clear rim out to the mechanical radius */
		for (int c = 0; c < nc; c++) {
			int s = chain[c], f = face_of[s];
			if (rc[s] >= rm)
				continue;
			const struct pz_mount_face *ov = m ? pz_mount_face_find(m, s) : NULL;
			bool cem = d->face[f].cemented;
			const char *mat = cem ? d->part[d->face[f].part].material
			                      : ov && ov->edge_material[0] ? ov->edge_material : edge_mat;
			char name[64];
			snprintf(name, sizeof name, "rim of surface %d", s);
			if (add_part(d, &cap_part, name, PZ_NS_ANNULUS, mat, s, f) < 0)
				goto nomem;
			struct pz_ns_frame fr;
			surf_frame(d, s, &fr);
			if (add_shape(d, &cap_shape, PZ_NS_ANNULUS_SHAPE, &fr, -1, rim_sag(d, s, rc[s]), rc[s], rm, 0))
				goto nomem;
		}
		/* Edges: a cylinder at the mechanical radius between consecutive rims */
		for (int c = 0; c + 1 < nc; c++) {
			int a = chain[c], b = chain[c + 1];
			bool coax;
			double zb = z_in_frame(d, a, b, &coax) + rim_sag(d, b, rc[b]);
			double za = rim_sag(d, a, rc[a]);
			if (!coax)
				pz_diag_add(dl, PZ_WARNING, PZ_ERR_SURFACE, src, lens->surf[b].line, 0,
				            "surface %d: tilted or decentred within its element; the edge is "
				            "built coaxial with surface %d", b, a);
			/* light's direction in the element decides which way the edge runs */
			int mir = 0;
			for (int k = 1; k <= a; k++)
				mir += lens->surf[k].medium.kind == PZ_MEDIUM_MIRROR;
			double sg = mir % 2 == 0 ? 1.0 : -1.0;
			if (!((zb - za) * sg > 0.0) || !isfinite(zb - za)) {
				pz_diag_add(dl, PZ_ERROR, PZ_ERR_SURFACE, src, lens->surf[a].line, 0,
				            "surfaces %d-%d: the rims cross at the mechanical radius (edge "
				            "thickness %g)", a, b, (zb - za) * sg);
				bad = 1;
				continue;
			}
			const struct pz_mount_face *ov = m ? pz_mount_face_find(m, a) : NULL;
			const char *mat = ov && ov->edge_material[0] ? ov->edge_material : edge_mat;
			char name[64];
			snprintf(name, sizeof name, "edge of surfaces %d-%d", a, b);
			int part = add_part(d, &cap_part, name, PZ_NS_EDGE, mat, a, -1);
			/* outward normal: the front is the medium around the element */
			int f = part < 0 ? -1 : add_face(d, &cap_face, a, part, chain[0] - 1, a);
			if (f < 0)
				goto nomem;
			d->part[part].face = f;
			d->face[f].r_clear = d->face[f].r_mech = rm;
			struct pz_ns_frame fr;
			surf_frame(d, a, &fr);
			if (add_shape(d, &cap_shape, PZ_NS_CYLINDER, &fr, -1, rm, fmin(za, zb), fmax(za, zb), 0))
				goto nomem;
		}
	}
	if (bad)
		goto fail;

	/* Mirror substrates: rim ring, edge, back, hole */
	mirrors = 0;
	for (int i = 1; i <= last; i++) {
		const struct pz_surface *s = &lens->surf[i];
		if (s->medium.kind == PZ_MEDIUM_MIRROR)
			mirrors++;
		if (face_of[i] < 0 || !d->face[face_of[i]].mirror)
			continue;
		double rm = fmax(rc[i], s->has_mema ? s->mech_semi_diam : 0.0);
		d->face[face_of[i]].r_mech = rm;
		double tm = m && m->mirror_thickness > 0.0 ? m->mirror_thickness : rm / 3.0;
		/* light arrives travelling +z when the mirrors before this one are even */
		double sg = (mirrors - 1) % 2 == 0 ? 1.0 : -1.0;
		double zr = rim_sag(d, i, rc[i]);
		double zb = sg > 0.0 ? fmax(0.0, zr) + tm : fmin(0.0, zr) - tm;
		char name[64];
		snprintf(name, sizeof name, "back of mirror %d", i);
		if (add_part(d, &cap_part, name, PZ_NS_MIRROR_BACK, MAT_MOUNT, i, -1) < 0)
			goto nomem;
		struct pz_ns_frame fr;
		surf_frame(d, i, &fr);
		int e = 0;
		if (rm > rc[i])
			e |= add_shape(d, &cap_shape, PZ_NS_ANNULUS_SHAPE, &fr, -1, zr, rc[i], rm, 0);
		e |= add_shape(d, &cap_shape, PZ_NS_CYLINDER, &fr, -1, rm, fmin(zr, zb), fmax(zr, zb), 0);
		e |= add_shape(d, &cap_shape, PZ_NS_ANNULUS_SHAPE, &fr, -1, zb, rh[i], rm, 0);
		if (rh[i] > 0.0) {
			double zh = rim_sag(d, i, rh[i]);
			e |= add_shape(d, &cap_shape, PZ_NS_CYLINDER, &fr, -1, rh[i], fmin(zh, zb), fmax(zh, zb), 0);
		}
		if (e)
			goto nomem;
	}

	/* The stop plate: a thin ring from the hole (or the element's rim) to the housing */
	d->housing_radius = m && m->housing_radius > 0.0 ? m->housing_radius : 1.2 * r_max;
	{
		int s = lens->stop;
		if (s >= 1 && s <= last && rc[s] > 0.0) {
			double r_in = face_of[s] >= 0 ? fmax(rc[s], d->face[face_of[s]].r_mech) : rc[s];
			if (d->housing_radius > r_in) {
				const char *mat = m && m->stop_material[0] ? m->stop_material : MAT_MOUNT;
				int part = add_part(d, &cap_part, "stop", PZ_NS_STOP, mat, s, -1);
				struct pz_ns_frame fr;
				surf_frame(d, s, &fr);
				double z = face_of[s] >= 0 ? rim_sag(d, s, rc[s]) : 0.0;
				if (part < 0 || add_shape(d, &cap_shape, PZ_NS_ANNULUS_SHAPE, &fr, -1, z, r_in,
				                          d->housing_radius, 0))
					goto nomem;
				d->stop_part = part;
			} else {
				pz_diag_add(dl, PZ_WARNING, PZ_ERR_RANGE, src, lens->surf[s].line, 0,
				            "surface %d: housing radius %g does not exceed the stop's %g; no stop plate",
				            s, d->housing_radius, r_in);
			}
		}
	}

	if (m) {
		int r = build_mounts(d, m, &cap_part, &cap_shape, dl);
		if (r < 0)
			goto nomem;
		bad |= r;
		for (int k = 0; k < m->n_faces; k++) {
			int s = m->faces[k].surface;
			if (s < 1 || s > last || face_of[s] < 0) {
				char loc[256];
				snprintf(loc, sizeof loc, "%s: %s", m->source ? m->source : "<mount>",
				         m->faces[k].pointer);
				pz_diag_add(dl, PZ_ERROR, PZ_ERR_RANGE, loc, 0, 0,
				            "surface %d is not an optical surface of the lens", s);
				bad = 1;
			}
		}
	}
	if (bad)
		goto fail;

	/* The nominal ray path: the optical surfaces in sequence */
	d->path = pz_calloc((size_t)n, sizeof *d->path);
	if (!d->path)
		goto nomem;
	for (int i = 1; i <= last; i++)
		if (face_of[i] >= 0)
			d->path[d->n_path++] = face_of[i];

	for (int k = 0; k < 3; k++) {
		d->lo[k] = INFINITY;
		d->hi[k] = -INFINITY;
	}
	for (int k = 0; k < d->n_shape; k++)
		shape_bounds(&d->shape[k], d, d->lo, d->hi);
	pz_free(face_of);
	pz_free(rc);
	pz_free(rh);
	return 0;
nomem:
	pz_diag_add(dl, PZ_ERROR, PZ_ERR_NOMEM, src, 0, 0, "out of memory");
fail:
	pz_free(face_of);
	pz_free(rc);
	pz_free(rh);
	pz_device_release(d);
	return -1;
}

void pz_device_release(struct pz_device *d)
{
	if (!d)
		return;
	pz_trace_sys_release(&d->sys);
	for (int k = 0; k < d->n_shape; k++) {
		pz_free((void *)d->shape[k].mesh_v);
		pz_free((void *)d->shape[k].mesh_tri);
	}
	pz_free(d->part);
	pz_free(d->shape);
	pz_free(d->face);
	pz_free(d->path);
	pz_free(d->medium);
	memset(d, 0, sizeof *d);
	d->stop_part = -1;
}

int pz_device_add_to_scene(struct pz_device *d, struct pz_ns_scene *sc, const struct pz_ns_frame *place,
                           pz_device_material_fn material, void *ud, struct pz_diag_list *dl)
{
	const char *src = src_name(d->lens);
	if (place)
		d->place = *place;
	else
		pz_ns_frame_identity(&d->place);
	for (int k = 0; k < d->n_part; k++) {
		struct pz_device_part *p = &d->part[k];
		int mat = -1;
		if (material) {
			mat = material(ud, p->material);
			if (mat < 0) {
				pz_diag_add(dl, PZ_ERROR, PZ_ERR_ARG, src, 0, 0,
				            "%s: unknown material '%s'", p->name, p->material);
				return -1;
			}
		}
		int obj = pz_ns_add_object(sc, p->name, p->kind, mat, p->lens_surf);
		if (obj < 0) {
			pz_diag_add(dl, PZ_ERROR, PZ_ERR_NOMEM, src, 0, 0, "%s", pz_ns_scene_error(sc));
			return -1;
		}
		pz_ns_object(sc, obj)->dev_face = p->face;
		p->object = obj;
		for (int j = 0; j < p->n_shapes; j++) {
			const struct pz_device_shape *s = &d->shape[p->first_shape + j];
			struct pz_ns_frame fr;
			pz_ns_frame_compose(&d->place, &s->fr, &fr);
			int f = -1;
			switch (s->shape) {
			case PZ_NS_SURFACE:
				f = pz_ns_add_surface(sc, obj, &fr, &d->sys.geom[s->surf], s->a[0], s->a[1]);
				break;
			case PZ_NS_CYLINDER:
				f = pz_ns_add_cylinder(sc, obj, &fr, s->a[0], s->a[1], s->a[2]);
				break;
			case PZ_NS_ANNULUS_SHAPE:
				f = pz_ns_add_annulus(sc, obj, &fr, s->a[0], s->a[1], s->a[2]);
				break;
			case PZ_NS_CONE:
				f = pz_ns_add_cone(sc, obj, &fr, s->a[0], s->a[1], s->a[2], s->a[3]);
				break;
			case PZ_NS_RECT:
				f = pz_ns_add_rect(sc, obj, &fr, s->a[0], s->a[1], s->a[2], s->a[3]);
				break;
			case PZ_NS_TRIANGLES:
				f = pz_ns_add_mesh(sc, obj, &fr, s->mesh_v, s->mesh_nv, s->mesh_tri, s->mesh_nt);
				break;
			}
			if (f < 0) {
				pz_diag_add(dl, PZ_ERROR, PZ_ERR_ARG, src, 0, 0, "%s: %s", p->name,
				            pz_ns_scene_error(sc));
				return -1;
			}
		}
	}
	return 0;
}

double pz_device_index(const struct pz_device *d, int face, int side, double wave_um)
{
	if (face < 0 || face >= d->n_face || (side != PZ_NS_FRONT && side != PZ_NS_BACK))
		return NAN;
	int s = d->face[face].medium_surf[side];
	if (s < 0 || s >= d->lens->n_surf)
		return NAN;
	/* A listed wavelength: the lens's own table (CBs and mirrors resolved) */
	for (int j = 0; j < d->lens->n_waves; j++)
		if (d->lens->waves[j].um == wave_um)
			return d->sys.n_eff[(size_t)s * (size_t)d->sys.n_waves + (size_t)j];
	if (s >= INDEX_MEMO)
		return pz_lens_index_at(d->lens, s, wave_um);
	if (index_memo.serial != d->serial || index_memo.wave != wave_um) {
		index_memo.serial = d->serial;
		index_memo.wave = wave_um;
		memset(index_memo.set, 0, sizeof index_memo.set);
	}
	if (!index_memo.set[s]) {
		index_memo.n[s] = pz_lens_index_at(d->lens, s, wave_um);
		index_memo.set[s] = 1;
	}
	return index_memo.n[s];
}

/* ---- lens elements and their media ------------------------------------------------ */

/* Surface s starts an element: glass after it, not a coordinate break or a mirror. */
static bool element_start(const struct pz_lens *lens, int s)
{
	const struct pz_surface *sf = &lens->surf[s];
	return sf->type != PZ_SURF_COORDBRK && sf->medium.kind != PZ_MEDIUM_MIRROR &&
	       glass_after(lens, s);
}

/* The surface that ends the glass after s: the next that is not a coordinate
 * break, or -1 when the glass reaches the image. */
static int element_end(const struct pz_lens *lens, int s)
{
	for (int k = s + 1; k <= lens->n_surf - 2; k++)
		if (lens->surf[k].type != PZ_SURF_COORDBRK)
			return k;
	return -1;
}

int pz_device_element_count(const struct pz_lens *lens)
{
	int n = 0;
	for (int s = 1; s <= lens->n_surf - 2; s++)
		n += element_start(lens, s);
	return n;
}

int pz_device_element(const struct pz_lens *lens, int k, int *first, int *last)
{
	for (int s = 1; s <= lens->n_surf - 2 && k >= 1; s++) {
		if (!element_start(lens, s) || --k > 0)
			continue;
		int e = element_end(lens, s);
		if (e < 0)
			return -1;
		*first = s;
		*last = e;
		return 0;
	}
	return -1;
}

int pz_device_element_of(const struct pz_lens *lens, int a, int b)
{
	int n = pz_device_element_count(lens);
	for (int k = 1; k <= n; k++) {
		int f, l;
		if (pz_device_element(lens, k, &f, &l) == 0 && f == a && l == b)
			return k;
	}
	return -1;
}

int pz_device_set_medium(struct pz_device *d, int surf, int medium)
{
	if (!d->medium || !d->lens || surf < 1 || surf > d->lens->n_surf - 2 || medium < -1 ||
	    !element_start(d->lens, surf) || element_end(d->lens, surf) < 0)
		return -1;
	d->medium[surf] = medium;
	return 0;
}

int pz_device_medium(const struct pz_device *d, int face, int side)
{
	if (!d->medium || face < 0 || face >= d->n_face || (side != PZ_NS_FRONT && side != PZ_NS_BACK))
		return -1;
	int s = d->face[face].medium_surf[side];
	return s >= 0 && s < d->lens->n_surf ? d->medium[s] : -1;
}

int pz_device_medium_surface(const struct pz_device *d, int medium)
{
	if (!d->medium || medium < 0)
		return -1;
	for (int s = 0; s < d->lens->n_surf; s++)
		if (d->medium[s] == medium)
			return s;
	return -1;
}

int pz_device_face_of_object(const struct pz_device *d, int object)
{
	/* the parts' objects are consecutive when added by pz_device_add_to_scene */
	if (d->n_part > 0 && d->part[0].object >= 0) {
		int k = object - d->part[0].object;
		if (k >= 0 && k < d->n_part && d->part[k].object == object)
			return d->part[k].face;
	}
	for (int k = 0; k < d->n_part; k++)
		if (d->part[k].object == object)
			return d->part[k].face;
	return -1;
}

int pz_device_path_object(const struct pz_device *d, int k)
{
	if (k < 0 || k >= d->n_path)
		return -1;
	return d->part[d->face[d->path[k]].part].object;
}

static int face_disc(const struct pz_device *d, int face, struct pz_device_disc *disc)
{
	if (face < 0 || face >= d->n_face)
		return -1;
	const struct pz_device_face *f = &d->face[face];
	int s = f->lens_surf;
	struct pz_ns_frame fr, w;
	surf_frame(d, s, &fr);
	pz_ns_frame_compose(&d->place, &fr, &w);
	double zero[3] = { 0, 0, 0 }, ez[3] = { 0, 0, 1 };
	pz_ns_frame_point_to_world(&w, zero, disc->c);
	pz_ns_frame_dir_to_world(&w, ez, disc->axis);
	/* toward the image: the local +z unless an odd number of mirrors precede */
	int mir = 0;
	for (int k = 1; k <= s; k++)
		mir += d->lens->surf[k].medium.kind == PZ_MEDIUM_MIRROR;
	if (mir % 2)
		for (int k = 0; k < 3; k++)
			disc->axis[k] = -disc->axis[k];
	disc->r = f->r_clear * d->mm;
	double zl = 0.0, zh = 0.0;
	for (int i = 0; i <= 32; i++) {
		double z = rim_sag(d, s, f->r_clear * i / 32.0);
		if (isfinite(z)) {
			zl = fmin(zl, z);
			zh = fmax(zh, z);
		}
	}
	if (mir % 2) {
		double t = zl;
		zl = -zh;
		zh = -t;
	}
	disc->zmin = zl * d->mm;
	disc->zmax = zh * d->mm;
	disc->face = face;
	return 0;
}

int pz_device_rear_disc(const struct pz_device *d, struct pz_device_disc *disc)
{
	return d->n_path > 0 ? face_disc(d, d->path[d->n_path - 1], disc) : -1;
}

int pz_device_front_disc(const struct pz_device *d, struct pz_device_disc *disc)
{
	return d->n_path > 0 ? face_disc(d, d->path[0], disc) : -1;
}
