/*
** The mount sidecar (src/nonseq/mount.c): parsing, JSON-pointer errors, and
** mount parts placed on their lens surface in the device.
*/
#include <criterion/criterion.h>
#include <math.h>
#include <string.h>

#include "core/alloc.h"
#include "lens/glass.h"
#include "lens/lens.h"
#include "lens/zmx.h"
#include "nonseq/device.h"
#include "nonseq/mount.h"

#define HEAD \
	"{\n" \
	"  \"version\": 1,\n" \
	"  \"housing_radius\": 32,\n" \
	"  \"edge_material\": \"paper-edge\",\n" \
	"  \"faces\": [ { \"surface\": 1, \"material\": \"paper-1pct\" } ],\n" \
	"  \"parts\": [\n" \
	"    { \"type\": \"tube\", \"name\": \"barrel\", \"surface\": 6, \"r_in\": 30, \"r_out\": 31,\n" \
	"      \"z0\": -4, \"z1\": 4, \"kind\": \"housing\" },\n" \
	"    { \"type\": \"annulus\", \"surface\": 6, \"z\": 2, \"r_in\": 26, \"r_out\": 30 },\n" \
	"    { \"type\": \"cone\", \"surface\": 1, \"r0\": 40, \"z0\": -30, \"r1\": 31, \"z1\": -5,\n" \
	"      \"thickness\": 0.5, \"material\": \"black\" },\n" \
	"    { \"type\": \"vanes\", \"surface\": 1, \"z\": -8, \"n\": 3, \"width\": 1, \"r_in\": 2,\n" \
	"      \"r_out\": 29, \"angle\": 90 }"

/* Every kind of part and override; GOOD_DEV without the mesh, for the device. */
static const char GOOD[] = HEAD ",\n"
	"    { \"type\": \"mesh\", \"file\": \"cad/housing.stl\", \"scale\": 0.001 }\n"
	"  ]\n}\n";
static const char GOOD_DEV[] = HEAD "\n  ]\n}\n";

static int parse(const char *text, struct pz_mount **m, char *first, size_t size)
{
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	int r = pz_mount_read_buffer(text, strlen(text), "dir/lens.mount.json", m, &dl);
	first[0] = '\0';
	if (dl.n)
		pz_diag_format(&dl.v[0], first, size);
	pz_diag_list_release(&dl);
	return r;
}

Test(mount, parse_good)
{
	struct pz_mount *m;
	char msg[256];
	cr_assert_eq(parse(GOOD, &m, msg, sizeof msg), PZ_OK, "%s", msg);
	cr_expect_eq(m->housing_radius, 32.0);
	cr_expect_str_eq(m->edge_material, "paper-edge");
	cr_assert_eq(m->n_faces, 1);
	cr_expect_str_eq(pz_mount_face_find(m, 1)->material, "paper-1pct");
	cr_expect_null(pz_mount_face_find(m, 2));
	cr_assert_eq(m->n_parts, 5);
	cr_expect_eq(m->parts[0].type, PZ_MOUNT_TUBE);
	cr_expect_str_eq(m->parts[0].name, "barrel");
	cr_expect_eq(m->parts[0].kind, PZ_NS_HOUSING);
	cr_expect_str_eq(m->parts[0].material, "mount");
	cr_expect_eq(m->parts[0].surface, 6);
	cr_expect_eq(m->parts[1].z0, 2.0);
	cr_expect_str_eq(m->parts[1].name, "annulus 1");
	cr_expect_eq(m->parts[2].thickness, 0.5);
	cr_expect_eq(m->parts[3].n, 3);
	cr_expect_eq(m->parts[3].angle_deg, 90.0);
	cr_expect_str_eq(m->parts[4].file, "dir/cad/housing.stl");
	cr_expect_eq(m->parts[4].surface, 1);
	cr_expect_eq(m->parts[4].scale, 0.001);
	pz_mount_free(m);
}

/* Each bad input and the exact first message. */
Test(mount, errors_are_located)
{
	static const struct {
		const char *text, *msg;
	} cases[] = {
		{ "{ \"parts\": [ { \"type\": \"tube\", \"r_in\": 5, \"r_out\": 3, \"z0\": 0, \"z1\": 1 } ] }",
		  "dir/lens.mount.json: /parts/0/r_out: error: 'r_out' 3 is below 'r_in' 5" },
		{ "{ \"parts\": [ {}, { \"type\": \"annulus\", \"z\": 1, \"r_in\": 2, \"r_out\": 2 } ] }",
		  "dir/lens.mount.json: /parts/0: error: missing 'type'" },
		{ "{ \"parts\": [ { \"type\": \"annulus\", \"z\": 1, \"r_in\": 2, \"r_out\": 2 } ] }",
		  "dir/lens.mount.json: /parts/0/r_out: error: 'r_out' 2 must exceed 'r_in' 2" },
		{ "{ \"parts\": [ { \"type\": \"disc\" } ] }",
		  "dir/lens.mount.json: /parts/0/type: error: unknown part type 'disc' (tube, annulus, cone, vanes, mesh)" },
		{ "{ \"parts\": [ { \"type\": \"cone\", \"r0\": 1, \"r1\": 2, \"z0\": 0, \"z1\": 1, \"colour\": 3 } ] }",
		  "dir/lens.mount.json: /parts/0/colour: error: unknown key 'colour'" },
		{ "{ \"parts\": [ { \"type\": \"vanes\", \"z\": 0, \"n\": 2.5, \"width\": 1, \"r_out\": 3 } ] }",
		  "dir/lens.mount.json: /parts/0/n: error: 'n' must be an integer" },
		{ "{ \"housing_radius\": \"big\" }",
		  "dir/lens.mount.json: /housing_radius: error: 'housing_radius' must be a finite number" },
		{ "{ \"version\": 2 }",
		  "dir/lens.mount.json: /version: error: unsupported version 2 (this petzval reads 1)" },
		{ "{ \"faces\": [ { \"surface\": 3 }, { \"surface\": 3 } ] }",
		  "dir/lens.mount.json: /faces/1/surface: error: surface 3 already has an entry (/faces/0)" },
		{ "[1, 2]", "dir/lens.mount.json: /: error: the mount description must be a json object" },
		{ "{\n  \"parts\": [\n    { \"type\": \"tube\", }\n  ]\n}",
		  "dir/lens.mount.json:3:24: error: json syntax error" },
		{ "{ \"parts\": [ { \"type\": \"mesh\", \"translate\": [1, 2] , \"file\": \"a.stl\"} ] }",
		  "dir/lens.mount.json: /parts/0/translate: error: 'translate' must be an array of 3 numbers" },
	};
	for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
		struct pz_mount *m = (struct pz_mount *)1;
		char msg[256];
		int r = parse(cases[i].text, &m, msg, sizeof msg);
		cr_expect_neq(r, PZ_OK, "case %zu parsed", i);
		cr_expect_null(m, "case %zu: no description on error", i);
		cr_expect_str_eq(msg, cases[i].msg, "case %zu", i);
	}
}

Test(mount, sidecar_path)
{
	char *p = pz_mount_sidecar_path("lenses/dg.zmx");
	cr_expect_str_eq(p, "lenses/dg.mount.json");
	pz_free(p);
	p = pz_mount_sidecar_path("a.b/lens");
	cr_expect_str_eq(p, "a.b/lens.mount.json");
	pz_free(p);
}

static struct pz_lens *double_gauss(struct pz_glass_library **lib)
{
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	struct pz_lens *L = NULL;
	cr_assert_eq(pz_zmx_read_file("prescriptions/codev_double_gauss.zmx", NULL, &L, &dl), 0);
	if (!*lib) {
		*lib = pz_glass_library_new();
		cr_assert_eq(pz_glass_library_add_dir(*lib, "prescriptions/catalogs", &dl), 0);
	}
	cr_assert_eq(pz_lens_resolve_media(L, *lib, &dl), 0);
	pz_diag_list_release(&dl);
	return L;
}

static int mat_index(void *ud, const char *name)
{
	static const char *const names[] = { "dielectric", "mirror", "lens-edge", "mount", "paper-edge",
	                                     "paper-1pct", "black" };
	(void)ud;
	for (int i = 0; i < 7; i++)
		if (strcmp(names[i], name) == 0)
			return i;
	return -1;
}

/*
** The parts sit on their surface's vertex: a radial ray 2 mm after the stop
** hits the barrel's inner wall at r 30; after a refocus that adds 1 mm before
** the stop, the same ray 1 mm further on still does (the barrel moved with
** surface 6). Materials resolve by name; the overridden face keeps its own.
*/
Test(mount, parts_follow_their_surface)
{
	static struct pz_glass_library *lib;
	struct pz_mount *m;
	char msg[256];
	cr_assert_eq(parse(GOOD_DEV, &m, msg, sizeof msg), PZ_OK, "%s", msg);
	double z6_first = 0.0;
	for (int pass = 0; pass < 2; pass++) {
		struct pz_lens *L = double_gauss(&lib);
		if (pass)
			L->surf[5].thickness += 1.0;
		struct pz_device d;
		struct pz_diag_list dl;
		pz_diag_list_init(&dl);
		cr_assert_eq(pz_device_build(&d, L, m, &dl), 0);
		cr_expect_eq(dl.n, 0, "no diagnostics");
		struct pz_ns_scene *sc = pz_ns_scene_new(1, &dl);
		cr_assert_eq(pz_device_add_to_scene(&d, sc, NULL, mat_index, NULL, &dl), 0);
		cr_assert_eq(pz_ns_scene_commit(sc, &dl), 0);
		/* surface 6 at 8.75 + 0.5 + 12.5 + 3.8 + t5, one more after the refocus */
		double z6 = d.sys.org[6][2];
		cr_expect(fabs(z6 - (25.55 + 16.36944492653564 + pass)) < 1e-9, "stop at %.12f", z6);
		if (pass == 0)
			z6_first = z6;
		else
			cr_expect(fabs(z6 - z6_first - 1.0) < 1e-12);
		double p[3] = { 0, 0, z6 + 3 }, dir[3] = { 0.6, 0.8, 0 };
		struct pz_ns_hit h;
		cr_assert(pz_ns_intersect(sc, p, dir, 0, INFINITY, NULL, &h));
		const struct pz_ns_object *o = pz_ns_object_get(sc, h.object);
		cr_expect_str_eq(o->name, "barrel");
		cr_expect_eq(o->kind, PZ_NS_HOUSING);
		cr_expect_eq(o->material, 3, "'mount'");
		cr_expect(fabs(h.t - 30.0) < 1e-12 && h.side == PZ_NS_BACK, "t %.15g side %d", h.t, h.side);
		/* 2 mm after the stop: the flat ring r 26..30 */
		double q[3] = { 0, 27, z6 + 3 }, down[3] = { 0, 0, -1 };
		cr_assert(pz_ns_intersect(sc, q, down, 0, INFINITY, NULL, &h));
		cr_expect_str_eq(pz_ns_object_get(sc, h.object)->name, "annulus 1");
		cr_expect(fabs(h.p[2] - (z6 + 2)) < 1e-12);
		/* the vanes at z -8 before surface 1: the first along +y (angle 90) */
		double v[3] = { 0, 10, -9 }, up[3] = { 0, 0, 1 };
		cr_assert(pz_ns_intersect(sc, v, up, 0, INFINITY, NULL, &h));
		cr_expect_str_eq(pz_ns_object_get(sc, h.object)->name, "vanes 3");
		cr_expect(fabs(h.p[2] + 8) < 1e-12);
		double v2[3] = { 10, 0, -9 };
		cr_assert(pz_ns_intersect(sc, v2, up, 0, INFINITY, NULL, &h));
		cr_expect_str_eq(pz_ns_object_get(sc, h.object)->name, "surface 1", "between the vanes");
		cr_expect_eq(pz_ns_object_get(sc, h.object)->material, 5, "'paper-1pct'");
		/* edges take the mount file's edge material */
		for (int k = 0; k < d.n_part; k++)
			if (d.part[k].kind == PZ_NS_EDGE)
				cr_expect_str_eq(d.part[k].material, "paper-edge");
		cr_expect_eq(d.housing_radius, 32.0);
		pz_ns_scene_free(sc);
		pz_device_release(&d);
		pz_lens_free(L);
		pz_diag_list_release(&dl);
	}
	pz_mount_free(m);
}

/* A part on a surface the lens does not have is an error naming its pointer. */
Test(mount, part_on_missing_surface)
{
	static struct pz_glass_library *lib;
	struct pz_mount *m;
	char msg[256];
	const char *text = "{ \"parts\": [ { \"type\": \"annulus\", \"surface\": 40, \"z\": 0, \"r_in\": 1, \"r_out\": 2 } ] }";
	cr_assert_eq(parse(text, &m, msg, sizeof msg), PZ_OK);
	struct pz_lens *L = double_gauss(&lib);
	struct pz_device d;
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	cr_expect_eq(pz_device_build(&d, L, m, &dl), -1);
	cr_assert_geq(dl.n, 1);
	pz_diag_format(&dl.v[0], msg, sizeof msg);
	cr_expect_str_eq(msg, "dir/lens.mount.json: /parts/0: error: 'surface' 40 is not a surface of the lens (1 to 12)");
	pz_diag_list_release(&dl);
	pz_lens_free(L);
	pz_mount_free(m);
}

#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

/* A CAD part: a 4 x 4 x 2 box (OBJ, in cm: scale 10) turned 90 deg about x
 * (its 2-unit side along y) and put 20 mm before surface 1: the axis ray
 * meets its face at z = -20 - 20 (half of 4 cm) = -40. */
Test(mount, mesh_part)
{
	char dir[] = P_tmpdir "/pz-mount-XXXXXX";
	cr_assert(mkdtemp(dir));
	char obj[256], json[256];
	snprintf(obj, sizeof obj, "%s/box.obj", dir);
	snprintf(json, sizeof json, "%s/lens.mount.json", dir);
	FILE *f = fopen(obj, "w");
	cr_assert(f);
	for (int i = 0; i < 8; i++)
		fprintf(f, "v %d %d %d\n", (i & 1) ? 2 : -2, (i & 2) ? 2 : -2, (i & 4) ? 1 : -1);
	fputs("f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\n", f);
	fclose(f);
	f = fopen(json, "w");
	fputs("{ \"parts\": [ { \"type\": \"mesh\", \"name\": \"cad\", \"file\": \"box.obj\", \"scale\": 10,"
	      " \"rotate\": [90, 0, 0], \"translate\": [0, 0, -20] } ] }", f);
	fclose(f);
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	struct pz_mount *m;
	cr_assert_eq(pz_mount_read_file(json, &m, &dl), PZ_OK);
	static struct pz_glass_library *lib;
	struct pz_lens *L = double_gauss(&lib);
	struct pz_device d;
	cr_assert_eq(pz_device_build(&d, L, m, &dl), 0);
	struct pz_ns_scene *sc = pz_ns_scene_new(1, &dl);
	cr_assert_eq(pz_device_add_to_scene(&d, sc, NULL, NULL, NULL, &dl), 0);
	cr_assert_eq(pz_ns_scene_commit(sc, &dl), 0);
	double p[3] = { 0, 0, -100 }, up[3] = { 0, 0, 1 };
	struct pz_ns_hit h;
	cr_assert(pz_ns_intersect(sc, p, up, 0, INFINITY, NULL, &h));
	cr_expect_str_eq(pz_ns_object_get(sc, h.object)->name, "cad");
	cr_expect(fabs(h.p[2] + 40.0) < 1e-12, "z %.15g", h.p[2]);
	cr_expect_eq(h.side, PZ_NS_FRONT, "the box's outward normal faces the ray");
	pz_ns_scene_free(sc);
	pz_device_release(&d);
	pz_lens_free(L);
	pz_mount_free(m);
	pz_diag_list_release(&dl);
	remove(obj);
	remove(json);
	rmdir(dir);
}
