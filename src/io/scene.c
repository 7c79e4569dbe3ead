/*
** Scene file reader (JSON through cJSON): the tree is checked key by key into
** struct pz_scene, each problem located by its JSON pointer (RFC 6901).
** The file format is man/petzval-scene.5; keep the two in step.
*/
#include "scene.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "core/alloc.h"
#include "core/file.h"
#include "lens/glass.h"

#define DEG (M_PI / 180.0)

/* ------------------------------------------------------------------ context */

struct ctx {
	const char *name;          /* file name for messages */
	struct pz_diag_list *dl;
	int n_err;
	int first_code;
	char ptr[224];             /* the JSON pointer of the value being read */
	size_t plen;
	double unit_mm;            /* mm per world unit */
};

static void vmsg(struct ctx *c, enum pz_level lv, enum pz_err code, const char *fmt, va_list ap)
{
	char loc[256];
	if (c->plen)
		snprintf(loc, sizeof loc, "%s: %s", c->name, c->ptr);
	else
		snprintf(loc, sizeof loc, "%s", c->name);
	if (lv == PZ_ERROR) {
		if (!c->n_err)
			c->first_code = code;
		c->n_err++;
	}
	pz_diag_vadd(c->dl, lv, code, loc, 0, 0, fmt, ap);
}

__attribute__((format(printf, 3, 4)))
static void err(struct ctx *c, enum pz_err code, const char *fmt, ...)
{
	va_list ap;
	va_start(ap, fmt);
	vmsg(c, PZ_ERROR, code, fmt, ap);
	va_end(ap);
}

__attribute__((format(printf, 2, 3)))
static void warn(struct ctx *c, const char *fmt, ...)
{
	va_list ap;
	va_start(ap, fmt);
	vmsg(c, PZ_WARNING, PZ_ERR_KEYWORD, fmt, ap);
	va_end(ap);
}

/* Append "/key" (escaped: ~ as ~0, / as ~1) to the pointer; returns the old length. */
static size_t push(struct ctx *c, const char *key)
{
	size_t old = c->plen, n = old;
	if (n + 1 < sizeof c->ptr)
		c->ptr[n++] = '/';
	for (const char *k = key ? key : ""; *k && n + 2 < sizeof c->ptr; k++) {
		if (*k == '~' || *k == '/') {
			c->ptr[n++] = '~';
			c->ptr[n++] = *k == '~' ? '0' : '1';
		} else {
			c->ptr[n++] = *k;
		}
	}
	c->ptr[n] = '\0';
	c->plen = n;
	return old;
}

static size_t pushi(struct ctx *c, size_t i)
{
	char b[24];
	snprintf(b, sizeof b, "%zu", i);
	return push(c, b);
}

static void pop(struct ctx *c, size_t old)
{
	c->plen = old;
	c->ptr[old] = '\0';
}

/* What a JSON value is, for "expected ..., got X" messages. */
static const char *what(const cJSON *v, char *buf, size_t n)
{
	if (cJSON_IsNumber(v))
		snprintf(buf, n, "%g", v->valuedouble);
	else if (cJSON_IsString(v))
		snprintf(buf, n, "'%.40s'", v->valuestring);
	else if (cJSON_IsBool(v))
		snprintf(buf, n, "%s", cJSON_IsTrue(v) ? "true" : "false");
	else if (cJSON_IsNull(v))
		snprintf(buf, n, "null");
	else if (cJSON_IsArray(v))
		snprintf(buf, n, "an array");
	else if (cJSON_IsObject(v))
		snprintf(buf, n, "an object");
	else
		snprintf(buf, n, "an invalid value");
	return buf;
}

/* Warn about keys not in the NULL-terminated list (and "comment", which is free text
 * anywhere) and about a known key given twice. */
static void check_keys(struct ctx *c, const cJSON *obj, const char *const *keys)
{
	for (const cJSON *it = obj->child; it; it = it->next) {
		const char *k = it->string ? it->string : "";
		int known = !strcmp(k, "comment");
		for (const char *const *p = keys; *p && !known; p++)
			known = !strcmp(k, *p);
		size_t o = push(c, k);
		if (!known) {
			warn(c, "unknown key '%.60s'", k);
		} else {
			for (const cJSON *b = obj->child; b != it; b = b->next)
				if (b->string && !strcmp(b->string, k)) {
					warn(c, "key '%.60s' given twice; the last one is used", k);
					break;
				}
		}
		pop(c, o);
	}
}

/* The last member called key (JSON objects keep duplicates; the last one wins). */
static const cJSON *get(const cJSON *obj, const char *key)
{
	const cJSON *found = NULL;
	for (const cJSON *it = obj ? obj->child : NULL; it; it = it->next)
		if (it->string && !strcmp(it->string, key))
			found = it;
	return found;
}

/* ------------------------------------------------------------------ values */

enum { ANY = 0, POS = 1, NONNEG = 2, UNIT = 4 /* in [0, 1] */, INT = 8 };

/* Check a number against flags and the optional range [lo, hi] (NAN: none); on
 * success store it in *out. 1 valid, -1 error (reported). */
static int number_value(struct ctx *c, const cJSON *v, int flags, double lo, double hi,
                        double *out)
{
	char b[64];
	if (!cJSON_IsNumber(v) || !isfinite(v->valuedouble)) {
		err(c, PZ_ERR_NUMBER, "expected %s, got %s",
		    flags & INT ? "an integer" : "a number", what(v, b, sizeof b));
		return -1;
	}
	double x = v->valuedouble;
	if ((flags & POS) && !(x > 0.0)) {
		err(c, PZ_ERR_RANGE, "expected a positive number, got %g", x);
		return -1;
	}
	if ((flags & NONNEG) && x < 0.0) {
		err(c, PZ_ERR_RANGE, "expected a number >= 0, got %g", x);
		return -1;
	}
	if ((flags & UNIT) && (x < 0.0 || x > 1.0)) {
		err(c, PZ_ERR_RANGE, "expected a number in [0, 1], got %g", x);
		return -1;
	}
	if ((flags & INT) && x != floor(x)) {
		err(c, PZ_ERR_NUMBER, "expected an integer, got %g", x);
		return -1;
	}
	if ((!isnan(lo) && x < lo) || (!isnan(hi) && x > hi)) {
		if (isnan(lo))
			err(c, PZ_ERR_RANGE, "expected a number <= %g, got %g", hi, x);
		else if (isnan(hi))
			err(c, PZ_ERR_RANGE, "expected a number >= %g, got %g", lo, x);
		else
			err(c, PZ_ERR_RANGE, "expected a number in [%g, %g], got %g", lo, hi, x);
		return -1;
	}
	*out = x;
	return 1;
}

/* obj[key] as a number: 0 absent (*out untouched), 1 valid, -1 error. */
static int num(struct ctx *c, const cJSON *obj, const char *key, int flags, double lo,
               double hi, double *out)
{
	const cJSON *v = get(obj, key);
	if (!v)
		return 0;
	size_t o = push(c, key);
	int r = number_value(c, v, flags, lo, hi, out);
	pop(c, o);
	return r;
}

/* A world length: obj[key] times the file's unit. */
static int length(struct ctx *c, const cJSON *obj, const char *key, int flags, double *out_mm)
{
	double x;
	int r = num(c, obj, key, flags, NAN, NAN, &x);
	if (r > 0)
		*out_mm = x * c->unit_mm;
	return r;
}

static int integer(struct ctx *c, const cJSON *obj, const char *key, double lo, double hi,
                   long long *out)
{
	double x;
	int r = num(c, obj, key, INT, lo, hi, &x);
	if (r > 0)
		*out = (long long)x;
	return r;
}

static int boolean(struct ctx *c, const cJSON *obj, const char *key, int *out)
{
	const cJSON *v = get(obj, key);
	if (!v)
		return 0;
	if (!cJSON_IsBool(v)) {
		char b[64];
		size_t o = push(c, key);
		err(c, PZ_ERR_SYNTAX, "expected true or false, got %s", what(v, b, sizeof b));
		pop(c, o);
		return -1;
	}
	*out = cJSON_IsTrue(v);
	return 1;
}

/* obj[key] as a non-empty string (borrowed). */
static int string(struct ctx *c, const cJSON *obj, const char *key, const char **out)
{
	const cJSON *v = get(obj, key);
	if (!v)
		return 0;
	if (!cJSON_IsString(v) || !v->valuestring[0]) {
		char b[64];
		size_t o = push(c, key);
		err(c, PZ_ERR_SYNTAX, "expected a non-empty string, got %s", what(v, b, sizeof b));
		pop(c, o);
		return -1;
	}
	*out = v->valuestring;
	return 1;
}

/* obj[key] as one of the NULL-terminated words; *out its index. */
static int choice(struct ctx *c, const cJSON *obj, const char *key, const char *const *words,
                  int *out)
{
	const char *s;
	int r = string(c, obj, key, &s);
	if (r <= 0)
		return r;
	for (int i = 0; words[i]; i++)
		if (!strcmp(s, words[i])) {
			*out = i;
			return 1;
		}
	char list[160] = "";
	for (int i = 0; words[i]; i++) {
		size_t n = strlen(list);
		snprintf(list + n, sizeof list - n, "%s'%s'", i ? ", " : "", words[i]);
	}
	size_t o = push(c, key);
	err(c, PZ_ERR_KEYWORD, "unknown value '%.40s' (expected %s)", s, list);
	pop(c, o);
	return -1;
}

/* obj[key] as an array of exactly n numbers (times scale). */
static int vec(struct ctx *c, const cJSON *obj, const char *key, int n, int flags, double scale,
               double *out)
{
	const cJSON *v = get(obj, key);
	if (!v)
		return 0;
	size_t o = push(c, key);
	int r = 1;
	if (!cJSON_IsArray(v) || cJSON_GetArraySize(v) != n) {
		char b[64];
		err(c, PZ_ERR_SYNTAX, "expected an array of %d numbers, got %s", n,
		    cJSON_IsArray(v) ? (snprintf(b, sizeof b, "%d elements", cJSON_GetArraySize(v)), b)
		                     : what(v, b, sizeof b));
		r = -1;
	} else {
		double tmp[16];
		int i = 0;
		for (const cJSON *e = v->child; e && i < n; e = e->next, i++) {
			size_t oi = pushi(c, (size_t)i);
			if (number_value(c, e, flags, NAN, NAN, &tmp[i]) < 0)
				r = -1;
			pop(c, oi);
		}
		if (r > 0)
			for (i = 0; i < n; i++)
				out[i] = tmp[i] * scale;
	}
	pop(c, o);
	return r;
}

/* A required object member; reports "missing key" or "expected an object". */
static const cJSON *object_at(struct ctx *c, const cJSON *obj, const char *key, int required)
{
	const cJSON *v = get(obj, key);
	if (!v) {
		if (required)
			err(c, PZ_ERR_KEYWORD, "missing key '%s'", key);
		return NULL;
	}
	if (!cJSON_IsObject(v)) {
		char b[64];
		size_t o = push(c, key);
		err(c, PZ_ERR_SYNTAX, "expected an object, got %s", what(v, b, sizeof b));
		pop(c, o);
		return NULL;
	}
	return v;
}

static char *dup_or_fail(struct ctx *c, const char *s)
{
	char *d = pz_strdup(s);
	if (!d)
		err(c, PZ_ERR_NOMEM, "out of memory");
	return d;
}

/* A path relative to the scene file's directory (absolute paths kept). */
static char *resolve(struct ctx *c, const char *dir, const char *rel)
{
	if (rel[0] == '/' || !strcmp(dir, "."))
		return dup_or_fail(c, rel);
	size_t n = strlen(dir) + strlen(rel) + 2;
	char *p = pz_malloc(n);
	if (!p) {
		err(c, PZ_ERR_NOMEM, "out of memory");
		return NULL;
	}
	snprintf(p, n, "%s/%s", dir, rel);
	return p;
}

/* ------------------------------------------------------------------ vectors */

static double dot3(const double a[3], const double b[3])
{
	return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void cross3(const double a[3], const double b[3], double out[3])
{
	double r[3] = { a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
	                a[0] * b[1] - a[1] * b[0] };
	memcpy(out, r, sizeof r);
}

static int normalize3(double a[3])
{
	double n = sqrt(dot3(a, a));
	if (!(n > 0.0) || !isfinite(n))
		return -1;
	a[0] /= n;
	a[1] /= n;
	a[2] /= n;
	return 0;
}

/* u minus its component along unit a, normalised; -1 when (nearly) parallel. */
static int orthogonalize(double u[3], const double a[3])
{
	double d = dot3(u, a);
	for (int k = 0; k < 3; k++)
		u[k] -= d * a[k];
	double n = sqrt(dot3(u, u));
	if (!(n > 1e-9))
		return -1;
	for (int k = 0; k < 3; k++)
		u[k] /= n;
	return 0;
}

/* 3x4 row-major products: out = a * b (both affine). */
static void xf_mul(const double a[12], const double b[12], double out[12])
{
	double r[12];
	for (int i = 0; i < 3; i++) {
		for (int j = 0; j < 4; j++) {
			double s = j == 3 ? a[4 * i + 3] : 0.0;
			for (int k = 0; k < 3; k++)
				s += a[4 * i + k] * b[4 * k + j];
			r[4 * i + j] = s;
		}
	}
	memcpy(out, r, sizeof r);
}

static void xf_identity(double xf[12])
{
	static const double id[12] = { 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0 };
	memcpy(xf, id, sizeof id);
}

/*
** The object-to-world transform from the keys of obj: "matrix" (12 numbers, row-major
** [A | b], b in world units) or x' = T R S x with "scale" (a number or 3), "rotate"
** (degrees about x, then y, then z: R = Rz Ry Rx) and "translate" (world units).
*/
static int transform(struct ctx *c, const cJSON *obj, double xf[12])
{
	xf_identity(xf);
	int bad = 0;
	if (get(obj, "matrix")) {
		double m[12];
		if (vec(c, obj, "matrix", 12, ANY, 1.0, m) < 0)
			return -1;
		for (int i = 0; i < 3; i++)
			m[4 * i + 3] *= c->unit_mm;
		double det = m[0] * (m[5] * m[10] - m[6] * m[9]) - m[1] * (m[4] * m[10] - m[6] * m[8])
		           + m[2] * (m[4] * m[9] - m[5] * m[8]);
		if (!(fabs(det) > 1e-300)) {
			size_t o = push(c, "matrix");
			err(c, PZ_ERR_RANGE, "singular matrix (determinant %g)", det);
			pop(c, o);
			return -1;
		}
		if (get(obj, "translate") || get(obj, "rotate") || get(obj, "scale")) {
			size_t o = push(c, "matrix");
			err(c, PZ_ERR_KEYWORD, "'matrix' excludes 'translate', 'rotate' and 'scale'");
			pop(c, o);
			return -1;
		}
		memcpy(xf, m, sizeof m);
		return 0;
	}
	double s[3] = { 1, 1, 1 }, r[3] = { 0, 0, 0 }, t[3] = { 0, 0, 0 };
	const cJSON *sv = get(obj, "scale");
	if (sv && cJSON_IsNumber(sv)) {
		if (num(c, obj, "scale", POS, NAN, NAN, &s[0]) < 0)
			bad = 1;
		s[1] = s[2] = s[0];
	} else if (sv && vec(c, obj, "scale", 3, POS, 1.0, s) < 0) {
		bad = 1;
	}
	if (vec(c, obj, "rotate", 3, ANY, DEG, r) < 0)
		bad = 1;
	if (vec(c, obj, "translate", 3, ANY, c->unit_mm, t) < 0)
		bad = 1;
	if (bad)
		return -1;
	double cx = cos(r[0]), sx = sin(r[0]), cy = cos(r[1]), sy = sin(r[1]);
	double cz = cos(r[2]), sz = sin(r[2]);
	double rx[12] = { 1, 0, 0, 0, 0, cx, -sx, 0, 0, sx, cx, 0 };
	double ry[12] = { cy, 0, sy, 0, 0, 1, 0, 0, -sy, 0, cy, 0 };
	double rz[12] = { cz, -sz, 0, 0, sz, cz, 0, 0, 0, 0, 1, 0 };
	double sc[12] = { s[0], 0, 0, 0, 0, s[1], 0, 0, 0, 0, s[2], 0 };
	xf_mul(rx, sc, xf);
	xf_mul(ry, xf, xf);
	xf_mul(rz, xf, xf);
	for (int i = 0; i < 3; i++)
		xf[4 * i + 3] = t[i];
	return 0;
}

/* ------------------------------------------------------------------ materials */

static const char *const mat_words[] = { "absorber", "lambert", "mirror", "dielectric",
                                         "fixed", "coating", "abg", NULL };

static void parse_material(struct ctx *c, const cJSON *v, struct pz_scene_material *m)
{
	static const char *const keys[] = { "type", "reflectance", "transmittance", "index",
	                                    "glass", "layer_index", "design_nm", "a", "b", "g",
	                                    "two_sided", NULL };
	char b[64];
	m->two_sided = 1;
	if (!cJSON_IsObject(v)) {
		err(c, PZ_ERR_SYNTAX, "expected an object, got %s", what(v, b, sizeof b));
		return;
	}
	check_keys(c, v, keys);
	int kind = 0;
	int r = choice(c, v, "type", mat_words, &kind);
	if (r == 0)
		err(c, PZ_ERR_KEYWORD, "missing key 'type'");
	if (r <= 0)
		return;
	m->kind = (enum pz_scene_mat_kind)kind;
	/* defaults per kind */
	switch (m->kind) {
	case PZ_SMAT_LAMBERT: m->r = 0.5; break;
	case PZ_SMAT_MIRROR: m->r = 0.95; break;
	case PZ_SMAT_FIXED: m->r = 0.01; m->t = 0.99; break;
	case PZ_SMAT_COATING: m->n_layer = 1.38; m->design_um = 0.55; break;
	case PZ_SMAT_ABG: m->r = 0.0; m->abg_g = 2.0; break;
	default: break;
	}
	int uses_r = m->kind == PZ_SMAT_LAMBERT || m->kind == PZ_SMAT_MIRROR
	          || m->kind == PZ_SMAT_FIXED || m->kind == PZ_SMAT_ABG;
	int uses_t = m->kind == PZ_SMAT_LAMBERT || m->kind == PZ_SMAT_FIXED;
	int uses_n = m->kind == PZ_SMAT_DIELECTRIC || m->kind == PZ_SMAT_COATING
	          || m->kind == PZ_SMAT_FIXED;
	struct { const char *key; int used; } use[] = {
		{ "reflectance", uses_r }, { "transmittance", uses_t }, { "index", uses_n },
		{ "glass", uses_n }, { "layer_index", m->kind == PZ_SMAT_COATING },
		{ "design_nm", m->kind == PZ_SMAT_COATING }, { "a", m->kind == PZ_SMAT_ABG },
		{ "b", m->kind == PZ_SMAT_ABG }, { "g", m->kind == PZ_SMAT_ABG },
	};
	for (size_t i = 0; i < sizeof use / sizeof use[0]; i++)
		if (!use[i].used && get(v, use[i].key)) {
			size_t o = push(c, use[i].key);
			warn(c, "key '%s' does not apply to a material of type '%s'", use[i].key,
			     mat_words[kind]);
			pop(c, o);
		}
	if (uses_r)
		num(c, v, "reflectance", UNIT, NAN, NAN, &m->r);
	if (uses_t)
		num(c, v, "transmittance", UNIT, NAN, NAN, &m->t);
	if (uses_r && uses_t && m->r + m->t > 1.0 + 1e-12) {
		err(c, PZ_ERR_RANGE, "reflectance %g plus transmittance %g exceeds 1", m->r, m->t);
	}
	if (uses_n) {
		const char *g = NULL;
		int rn = num(c, v, "index", 0, 1.0, 10.0, &m->n);
		int rg = string(c, v, "glass", &g);
		if (rn > 0 && rg > 0) {
			size_t o = push(c, "glass");
			err(c, PZ_ERR_KEYWORD, "give 'index' or 'glass', not both");
			pop(c, o);
		} else if (rg > 0) {
			m->glass = dup_or_fail(c, g);
		} else if (rn == 0 && rg == 0) {
			if (m->kind == PZ_SMAT_FIXED)
				m->n = 1.0;   /* a thin sheet: no refraction */
			else
				err(c, PZ_ERR_KEYWORD, "missing key 'index' or 'glass'");
		}
	}
	if (m->kind == PZ_SMAT_COATING) {
		double nm = m->design_um * 1000.0;
		num(c, v, "layer_index", 0, 1.0, 10.0, &m->n_layer);
		if (num(c, v, "design_nm", 0, 200.0, 20000.0, &nm) > 0)
			m->design_um = nm / 1000.0;
	}
	if (m->kind == PZ_SMAT_ABG) {
		num(c, v, "a", NONNEG, NAN, NAN, &m->abg_a);
		num(c, v, "b", POS, NAN, NAN, &m->abg_b);
		num(c, v, "g", 0, 0.0, 4.0, &m->abg_g);
		if (!get(v, "b"))
			m->abg_b = 1e-3;
	}
	boolean(c, v, "two_sided", &m->two_sided);
}

static void parse_materials(struct ctx *c, const cJSON *v, struct pz_scene *s)
{
	char b[64];
	if (!cJSON_IsObject(v)) {
		err(c, PZ_ERR_SYNTAX, "expected an object of named materials, got %s",
		    what(v, b, sizeof b));
		return;
	}
	size_t n = (size_t)cJSON_GetArraySize(v);
	if (!n)
		return;
	s->materials = pz_calloc(n, sizeof *s->materials);
	if (!s->materials) {
		err(c, PZ_ERR_NOMEM, "out of memory");
		return;
	}
	for (const cJSON *it = v->child; it; it = it->next) {
		const char *name = it->string ? it->string : "";
		size_t o = push(c, name);
		int dup = 0;
		for (size_t i = 0; i < s->n_materials; i++)
			if (!strcmp(s->materials[i].name, name))
				dup = 1;
		if (dup) {
			err(c, PZ_ERR_KEYWORD, "material '%.60s' defined twice", name);
		} else if (!name[0]) {
			err(c, PZ_ERR_KEYWORD, "a material needs a non-empty name");
		} else {
			struct pz_scene_material *m = &s->materials[s->n_materials];
			m->name = dup_or_fail(c, name);
			if (m->name) {
				s->n_materials++;
				parse_material(c, it, m);
			}
		}
		pop(c, o);
	}
}

/* ------------------------------------------------------------------ objects */

static const char *const shape_words[] = { "box", "room", "quad", "disc", "sphere", "cylinder",
                                           NULL };

static const char *const unit_words[] = { "mm", "cm", "m", "in", NULL };
static const double unit_mm_of[] = { 1.0, 10.0, 1000.0, 25.4 };

/* The entry's "name", or "KIND INDEX" when it has none (a copy; NULL and
 * the error noted when out of memory). */
static char *entry_name(struct ctx *c, const cJSON *v, const char *kind, size_t index)
{
	const char *name = NULL;
	char b[64];
	if (string(c, v, "name", &name) > 0)
		return dup_or_fail(c, name);
	snprintf(b, sizeof b, "%s %zu", kind, index);
	return dup_or_fail(c, b);
}

static void parse_object(struct ctx *c, const cJSON *v, const struct pz_scene *s,
                         struct pz_scene_object *ob, size_t index)
{
	static const char *const keys[] = { "name", "mesh", "mesh_units", "shape", "size", "radius",
	                                    "height", "segments", "inward", "material", "translate",
	                                    "rotate", "scale", "matrix", NULL };
	char b[64];
	xf_identity(ob->xf);
	ob->segments = 48;
	if (!cJSON_IsObject(v)) {
		err(c, PZ_ERR_SYNTAX, "expected an object, got %s", what(v, b, sizeof b));
		return;
	}
	check_keys(c, v, keys);
	ob->name = entry_name(c, v, "object", index);
	const char *mesh = NULL;
	int shape = -1;
	int rm = string(c, v, "mesh", &mesh);
	int rs = choice(c, v, "shape", shape_words, &shape);
	if (rm > 0 && rs > 0) {
		size_t o = push(c, "shape");
		err(c, PZ_ERR_KEYWORD, "give 'mesh' or 'shape', not both");
		pop(c, o);
		return;
	}
	if (rm == 0 && rs == 0) {
		err(c, PZ_ERR_KEYWORD, "missing key 'mesh' or 'shape'");
		return;
	}
	if (rm < 0 || rs < 0)
		return;
	if (rm > 0) {
		ob->shape = PZ_SHAPE_FILE;
		ob->path = resolve(c, s->dir, mesh);
		ob->file_scale_mm = c->unit_mm;
		int u = 0;
		if (choice(c, v, "mesh_units", unit_words, &u) > 0)
			ob->file_scale_mm = unit_mm_of[u];
	} else {
		static const enum pz_scene_shape map[] = { PZ_SHAPE_BOX, PZ_SHAPE_BOX, PZ_SHAPE_QUAD,
		                                           PZ_SHAPE_DISC, PZ_SHAPE_SPHERE,
		                                           PZ_SHAPE_CYLINDER };
		ob->shape = map[shape];
		ob->inward = shape == 1;
		if (get(v, "mesh_units")) {
			size_t o = push(c, "mesh_units");
			warn(c, "key 'mesh_units' applies only to a 'mesh' file");
			pop(c, o);
		}
		int need_size = ob->shape == PZ_SHAPE_BOX || ob->shape == PZ_SHAPE_QUAD;
		int need_r = !need_size;
		int need_h = ob->shape == PZ_SHAPE_CYLINDER;
		const char *sk[] = { "size", "radius", "height" };
		int need[] = { need_size, need_r, need_h };
		for (int k = 0; k < 3; k++) {
			if (!need[k] && get(v, sk[k])) {
				size_t o = push(c, sk[k]);
				warn(c, "key '%s' does not apply to shape '%s'", sk[k], shape_words[shape]);
				pop(c, o);
			} else if (need[k] && !get(v, sk[k])) {
				err(c, PZ_ERR_KEYWORD, "missing key '%s' for shape '%s'", sk[k],
				    shape_words[shape]);
			}
		}
		if (need_size)
			vec(c, v, "size", ob->shape == PZ_SHAPE_BOX ? 3 : 2, POS, c->unit_mm, ob->size);
		if (need_r)
			length(c, v, "radius", POS, &ob->size[0]);
		if (need_h)
			length(c, v, "height", POS, &ob->size[1]);
		long long seg = ob->segments;
		if (need_size && get(v, "segments")) {
			size_t o = push(c, "segments");
			warn(c, "key 'segments' does not apply to shape '%s'", shape_words[shape]);
			pop(c, o);
		} else if (integer(c, v, "segments", 3, 4096, &seg) > 0) {
			ob->segments = (int)seg;
		}
		int inward = ob->inward;
		if (boolean(c, v, "inward", &inward) > 0) {
			if (ob->shape != PZ_SHAPE_BOX) {
				size_t o = push(c, "inward");
				warn(c, "key 'inward' applies only to 'box' and 'room'");
				pop(c, o);
			}
			ob->inward = inward;
		}
	}
	transform(c, v, ob->xf);
	const char *mat = NULL;
	int r = string(c, v, "material", &mat);
	if (r == 0) {
		err(c, PZ_ERR_KEYWORD, "missing key 'material'");
	} else if (r > 0) {
		long i = pz_scene_find_material(s, mat);
		if (i < 0) {
			size_t o = push(c, "material");
			err(c, PZ_ERR_KEYWORD, "unknown material '%.60s'", mat);
			pop(c, o);
		} else {
			ob->material = (size_t)i;
		}
	}
}

/* ------------------------------------------------------------------ lights */

static const char *const light_words[] = { "point", "spot", "rect", "mesh", "ies", NULL };
static const char *const spectrum_words[] = { "D65", "A", "E", NULL };

/* Orientation from "look_at" (a point) or "direction"; *has_axis says one was given. */
static int orientation(struct ctx *c, const cJSON *v, const double pos[3], double axis[3],
                       int *has_axis)
{
	double p[3], d[3];
	*has_axis = 0;
	int rl = vec(c, v, "look_at", 3, ANY, c->unit_mm, p);
	int rd = vec(c, v, "direction", 3, ANY, 1.0, d);
	if (rl < 0 || rd < 0)
		return -1;
	if (rl > 0 && rd > 0) {
		size_t o = push(c, "direction");
		err(c, PZ_ERR_KEYWORD, "give 'look_at' or 'direction', not both");
		pop(c, o);
		return -1;
	}
	if (rl > 0)
		for (int k = 0; k < 3; k++)
			d[k] = p[k] - pos[k];
	if (rl > 0 || rd > 0) {
		if (normalize3(d)) {
			size_t o = push(c, rl > 0 ? "look_at" : "direction");
			err(c, PZ_ERR_RANGE, rl > 0 ? "'look_at' is the position itself"
			                             : "'direction' is the zero vector");
			pop(c, o);
			return -1;
		}
		memcpy(axis, d, sizeof d);
		*has_axis = 1;
	}
	return 0;
}

/* rot from axis and xdir (pz_light's frame: IES has its nadir along local -z). */
static void light_frame(struct pz_scene_light *L)
{
	double z[3], y[3];
	double sg = L->kind == PZ_SLIGHT_IES ? -1.0 : 1.0;
	for (int k = 0; k < 3; k++)
		z[k] = sg * L->axis[k];
	cross3(z, L->xdir, y);
	for (int r = 0; r < 3; r++) {
		L->rot[3 * r] = L->xdir[r];
		L->rot[3 * r + 1] = y[r];
		L->rot[3 * r + 2] = z[r];
	}
}

static void parse_light(struct ctx *c, const cJSON *v, const struct pz_scene *s,
                        struct pz_scene_light *L, size_t index)
{
	static const char *const keys[] = { "name", "type", "position", "look_at", "direction",
	                                    "x_direction", "size", "inner_angle", "outer_angle", "two_sided",
	                                    "object", "file", "multiplier", "power", "intensity",
	                                    "luminance", "spectrum", "temperature", NULL };
	char b[64];
	L->axis[2] = -1.0;
	L->xdir[0] = 1.0;
	L->ies_multiplier = 1.0;
	L->spectrum = PZ_SPEC_NAMED;
	snprintf(L->spectrum_name, sizeof L->spectrum_name, "D65");
	if (!cJSON_IsObject(v)) {
		err(c, PZ_ERR_SYNTAX, "expected an object, got %s", what(v, b, sizeof b));
		return;
	}
	check_keys(c, v, keys);
	L->name = entry_name(c, v, "light", index);
	int kind = 0;
	int r = choice(c, v, "type", light_words, &kind);
	if (r == 0)
		err(c, PZ_ERR_KEYWORD, "missing key 'type'");
	if (r <= 0)
		return;
	L->kind = (enum pz_scene_light_kind)kind;
	int is_mesh = L->kind == PZ_SLIGHT_MESH;
	int is_area = is_mesh || L->kind == PZ_SLIGHT_RECT;

	/* which keys apply */
	struct { const char *key; int used; } use[] = {
		{ "position", !is_mesh }, { "look_at", !is_mesh && L->kind != PZ_SLIGHT_POINT },
		{ "direction", !is_mesh && L->kind != PZ_SLIGHT_POINT },
		{ "x_direction", L->kind == PZ_SLIGHT_RECT || L->kind == PZ_SLIGHT_IES },
		{ "size", L->kind == PZ_SLIGHT_RECT }, { "two_sided", is_area },
		{ "inner_angle", L->kind == PZ_SLIGHT_SPOT }, { "outer_angle", L->kind == PZ_SLIGHT_SPOT },
		{ "object", is_mesh }, { "file", L->kind == PZ_SLIGHT_IES },
		{ "multiplier", L->kind == PZ_SLIGHT_IES }, { "intensity", !is_area },
		{ "luminance", is_area },
	};
	for (size_t i = 0; i < sizeof use / sizeof use[0]; i++)
		if (!use[i].used && get(v, use[i].key)) {
			size_t o = push(c, use[i].key);
			err(c, PZ_ERR_KEYWORD, "key '%s' does not apply to a light of type '%s'",
			    use[i].key, light_words[kind]);
			pop(c, o);
		}

	/* placement */
	if (!is_mesh) {
		r = vec(c, v, "position", 3, ANY, c->unit_mm, L->pos);
		if (r == 0)
			err(c, PZ_ERR_KEYWORD, "missing key 'position'");
		int has_axis = 0;
		if (L->kind != PZ_SLIGHT_POINT && r > 0)
			orientation(c, v, L->pos, L->axis, &has_axis);
		double xd[3];
		int rx = vec(c, v, "x_direction", 3, ANY, 1.0, xd);
		if (rx == 0) {
			/* default: world +x, or +y when the axis is along x */
			double ux[3] = { 1, 0, 0 }, uy[3] = { 0, 1, 0 };
			memcpy(xd, fabs(L->axis[0]) > 0.9 ? uy : ux, sizeof xd);
		}
		if (rx >= 0 && orthogonalize(xd, L->axis)) {
			size_t o = push(c, "x_direction");
			err(c, PZ_ERR_RANGE, "'x_direction' is parallel to the light's axis");
			pop(c, o);
		} else if (rx >= 0) {
			memcpy(L->xdir, xd, sizeof xd);
		}
	}
	light_frame(L);
	if (L->kind == PZ_SLIGHT_RECT) {
		if (vec(c, v, "size", 2, POS, c->unit_mm, L->size) == 0)
			err(c, PZ_ERR_KEYWORD, "missing key 'size'");
		boolean(c, v, "two_sided", &L->two_sided);
	}
	if (L->kind == PZ_SLIGHT_SPOT) {
		L->inner_deg = 30.0;
		L->outer_deg = 45.0;
		num(c, v, "outer_angle", POS, NAN, 180.0, &L->outer_deg);
		if (!get(v, "inner_angle"))
			L->inner_deg = fmin(L->inner_deg, L->outer_deg);
		num(c, v, "inner_angle", NONNEG, NAN, 180.0, &L->inner_deg);
		if (L->inner_deg > L->outer_deg) {
			size_t o = push(c, "inner_angle");
			err(c, PZ_ERR_RANGE, "inner angle %g deg exceeds the outer angle %g deg",
			    L->inner_deg, L->outer_deg);
			pop(c, o);
		}
	}
	if (is_mesh) {
		boolean(c, v, "two_sided", &L->two_sided);
		const char *on = NULL;
		r = string(c, v, "object", &on);
		if (r == 0) {
			err(c, PZ_ERR_KEYWORD, "missing key 'object'");
		} else if (r > 0) {
			long i = pz_scene_find_object(s, on);
			size_t o = push(c, "object");
			if (i < 0)
				err(c, PZ_ERR_KEYWORD, "unknown object '%.60s'", on);
			else
				L->object = (size_t)i;
			pop(c, o);
		}
	}
	if (L->kind == PZ_SLIGHT_IES) {
		const char *f = NULL;
		r = string(c, v, "file", &f);
		if (r == 0)
			err(c, PZ_ERR_KEYWORD, "missing key 'file'");
		else if (r > 0)
			L->ies_path = resolve(c, s->dir, f);
		num(c, v, "multiplier", POS, NAN, NAN, &L->ies_multiplier);
	}

	/* photometry: exactly one of power, intensity, luminance (IES: or none) */
	const char *pk[] = { "power", "intensity", "luminance" };
	enum pz_scene_photometry pv[] = { PZ_PHOT_FLUX_LM, PZ_PHOT_INTENSITY_CD, PZ_PHOT_LUMINANCE };
	int n_given = 0;
	for (int k = 0; k < 3; k++)
		if (get(v, pk[k])) {
			if (n_given++) {
				size_t o = push(c, pk[k]);
				err(c, PZ_ERR_KEYWORD, "give one of 'power', 'intensity' and 'luminance'");
				pop(c, o);
				break;
			}
			L->photometry = pv[k];
			num(c, v, pk[k], POS, NAN, NAN, &L->value);
		}
	if (!n_given) {
		if (L->kind == PZ_SLIGHT_IES)
			L->photometry = PZ_PHOT_IES_FILE;
		else
			err(c, PZ_ERR_KEYWORD, "missing key 'power' (lm) or %s",
			    is_area ? "'luminance' (cd/m^2)" : "'intensity' (cd)");
	}

	/* spectrum: a name, or a blackbody temperature */
	int sp = 0;
	int rsp = choice(c, v, "spectrum", spectrum_words, &sp);
	double tk = 0.0;
	int rt = num(c, v, "temperature", 0, 500.0, 100000.0, &tk);
	if (rsp > 0 && rt > 0) {
		size_t o = push(c, "temperature");
		err(c, PZ_ERR_KEYWORD, "give 'spectrum' or 'temperature', not both");
		pop(c, o);
	} else if (rsp > 0) {
		snprintf(L->spectrum_name, sizeof L->spectrum_name, "%s", spectrum_words[sp]);
	} else if (rt > 0) {
		L->spectrum = PZ_SPEC_BLACKBODY;
		L->temperature_k = tk;
		L->spectrum_name[0] = '\0';
	}
}

/* ------------------------------------------------------------------ camera */

static const char *const model_words[] = { "auto", "ideal", "lens", "device", NULL };

static void parse_camera(struct ctx *c, const cJSON *v, const struct pz_scene *s,
                         struct pz_scene_camera *cam)
{
	static const char *const keys[] = { "lens", "ideal", "model", "f_number", "focus", "mount",
	                                    "position", "look_at", "direction", "up", "roll", NULL };
	static const char *const ideal_keys[] = { "focal_length_mm", "f_number", "field", NULL };
	check_keys(c, v, keys);
	cam->focus_as_built = 1;
	cam->up[2] = 1.0;
	const char *zmx = NULL;
	int rl = string(c, v, "lens", &zmx);
	const cJSON *ideal = object_at(c, v, "ideal", 0);
	if (rl > 0 && get(v, "ideal")) {
		size_t o = push(c, "ideal");
		err(c, PZ_ERR_KEYWORD, "give 'lens' or 'ideal', not both");
		pop(c, o);
	} else if (rl == 0 && !get(v, "ideal")) {
		err(c, PZ_ERR_KEYWORD, "missing key 'lens' (a .zmx file) or 'ideal'");
	}
	if (rl > 0)
		cam->zmx_path = resolve(c, s->dir, zmx);
	if (ideal) {
		size_t o = push(c, "ideal");
		check_keys(c, ideal, ideal_keys);
		if (num(c, ideal, "focal_length_mm", POS, NAN, NAN, &cam->focal_mm) == 0)
			err(c, PZ_ERR_KEYWORD, "missing key 'focal_length_mm'");
		if (num(c, ideal, "f_number", 0, 0.5, 1000.0, &cam->f_number) == 0)
			err(c, PZ_ERR_KEYWORD, "missing key 'f_number'");
		num(c, ideal, "field", POS, NAN, 179.0, &cam->field_deg);
		pop(c, o);
		if (get(v, "f_number")) {
			o = push(c, "f_number");
			err(c, PZ_ERR_KEYWORD, "an ideal lens gives its f-number in /camera/ideal");
			pop(c, o);
		}
	} else {
		num(c, v, "f_number", 0, 0.5, 1000.0, &cam->f_number);
	}
	int model = 0;
	if (choice(c, v, "model", model_words, &model) > 0) {
		cam->model = (enum pz_scene_lens_model)model;
		if (!cam->zmx_path && (cam->model == PZ_LENSMODEL_LENS
		                       || cam->model == PZ_LENSMODEL_DEVICE)) {
			size_t o = push(c, "model");
			err(c, PZ_ERR_KEYWORD, "model '%s' needs a prescription ('lens')",
			    model_words[model]);
			pop(c, o);
		}
	}
	const cJSON *f = get(v, "focus");
	if (f) {
		size_t o = push(c, "focus");
		if (cJSON_IsString(f) && !strcmp(f->valuestring, "as built")) {
			cam->focus_as_built = 1;
		} else if (cJSON_IsString(f) && !strcmp(f->valuestring, "infinity")) {
			cam->focus_as_built = 0;
			cam->focus_mm = INFINITY;
		} else if (cJSON_IsNumber(f)) {
			double d;
			if (number_value(c, f, POS, NAN, NAN, &d) > 0) {
				cam->focus_as_built = 0;
				cam->focus_mm = d * c->unit_mm;
			}
		} else {
			char b[64];
			err(c, PZ_ERR_SYNTAX, "expected a distance, 'infinity' or 'as built', got %s",
			    what(f, b, sizeof b));
		}
		pop(c, o);
	}
	const char *mount = NULL;
	if (string(c, v, "mount", &mount) > 0)
		cam->mount_path = resolve(c, s->dir, mount);

	/* pose */
	if (vec(c, v, "position", 3, ANY, c->unit_mm, cam->pos) == 0)
		err(c, PZ_ERR_KEYWORD, "missing key 'position'");
	double axis[3] = { 0, 0, 0 };
	int has_axis = 0;
	if (orientation(c, v, cam->pos, axis, &has_axis) == 0 && !has_axis)
		err(c, PZ_ERR_KEYWORD, "missing key 'look_at' or 'direction'");
	for (int k = 0; k < 3; k++)
		cam->look_at[k] = cam->pos[k] + axis[k] * 1000.0;
	if (get(v, "look_at"))
		vec(c, v, "look_at", 3, ANY, c->unit_mm, cam->look_at);
	vec(c, v, "up", 3, ANY, 1.0, cam->up);
	num(c, v, "roll", 0, -360.0, 360.0, &cam->roll_deg);
	if (!has_axis)
		return;
	double up[3];
	memcpy(up, cam->up, sizeof up);
	if (orthogonalize(up, axis)) {
		size_t o = push(c, "up");
		err(c, PZ_ERR_RANGE, "'up' is parallel to the view direction");
		pop(c, o);
		return;
	}
	/* roll: rotate up about the view axis (Rodrigues; up is orthogonal to it) */
	double ro = cam->roll_deg * DEG, side[3];
	cross3(axis, up, side);
	for (int k = 0; k < 3; k++)
		up[k] = cos(ro) * up[k] + sin(ro) * side[k];
	/* device frame: +z toward the image = -view, +y = up, +x = y cross z */
	double z[3] = { -axis[0], -axis[1], -axis[2] }, x[3];
	cross3(up, z, x);
	for (int r = 0; r < 3; r++) {
		cam->xf[4 * r] = x[r];
		cam->xf[4 * r + 1] = up[r];
		cam->xf[4 * r + 2] = z[r];
		cam->xf[4 * r + 3] = cam->pos[r];
	}
}

static const char *const qty_words[] = { "illuminance", "irradiance", NULL };

static void parse_sensor(struct ctx *c, const cJSON *v, struct pz_scene *s)
{
	static const char *const keys[] = { "width_mm", "height_mm", "diagonal_mm", "pixels",
	                                    "quantity", NULL };
	struct pz_scene_sensor *sn = &s->sensor;
	check_keys(c, v, keys);
	double px[2] = { 0, 0 };
	int rp = vec(c, v, "pixels", 2, POS | INT, 1.0, px);
	if (rp == 0)
		err(c, PZ_ERR_KEYWORD, "missing key 'pixels'");
	if (rp > 0) {
		if (px[0] > 65536 || px[1] > 65536) {
			size_t o = push(c, "pixels");
			err(c, PZ_ERR_RANGE, "at most 65536 pixels a side, got %g x %g", px[0], px[1]);
			pop(c, o);
			rp = -1;
		} else {
			sn->nx = (int)px[0];
			sn->ny = (int)px[1];
		}
	}
	int rw = num(c, v, "width_mm", POS, NAN, NAN, &sn->width_mm);
	int rh = num(c, v, "height_mm", POS, NAN, NAN, &sn->height_mm);
	double diag = 0.0;
	int rd = num(c, v, "diagonal_mm", POS, NAN, NAN, &diag);
	if (rd != 0 && (rw != 0 || rh != 0)) {
		size_t o = push(c, "diagonal_mm");
		err(c, PZ_ERR_KEYWORD, "give 'width_mm' and 'height_mm', or 'diagonal_mm'");
		pop(c, o);
	} else if (rd == 0 && rw != 0 && rh == 0) {
		err(c, PZ_ERR_KEYWORD, "missing key 'height_mm'");
	} else if (rd == 0 && rh != 0 && rw == 0) {
		err(c, PZ_ERR_KEYWORD, "missing key 'width_mm'");
	} else if (rd == 0 && rw == 0) {
		/* an ideal lens's field gives the diagonal */
		if (s->camera.field_deg > 0.0 && s->camera.focal_mm > 0.0)
			diag = 2.0 * s->camera.focal_mm * tan(0.5 * s->camera.field_deg * DEG);
		else
			err(c, PZ_ERR_KEYWORD, "missing key 'width_mm' and 'height_mm', or 'diagonal_mm'");
	}
	if (diag > 0.0 && rp > 0) {
		/* square pixels: the aspect is nx : ny */
		double h = hypot((double)sn->nx, (double)sn->ny);
		sn->width_mm = diag * sn->nx / h;
		sn->height_mm = diag * sn->ny / h;
	}
	int q = 0;
	if (choice(c, v, "quantity", qty_words, &q) > 0)
		sn->quantity = (enum pz_scene_quantity)q;
	/* an ideal lens's field and the sensor's diagonal must agree */
	if (s->camera.field_deg > 0.0 && s->camera.focal_mm > 0.0 && sn->width_mm > 0.0) {
		double fd = 2.0 * atan(0.5 * hypot(sn->width_mm, sn->height_mm) / s->camera.focal_mm)
		          / DEG;
		if (fabs(fd - s->camera.field_deg) > 0.01 * s->camera.field_deg)
			warn(c, "the sensor's diagonal gives a %.4g deg field, /camera/ideal/field says "
			     "%.4g deg", fd, s->camera.field_deg);
	}
}

static void parse_render(struct ctx *c, const cJSON *v, struct pz_scene_render *r)
{
	static const char *const keys[] = { "spp", "time", "seed", "threads", "max_depth",
	                                    "roulette_depth", "wavelengths", "wavelength_range_nm",
	                                    NULL };
	check_keys(c, v, keys);
	long long x;
	double t;
	if (integer(c, v, "spp", 1, 1e12, &x) > 0)
		r->spp = (uint64_t)x;
	if (num(c, v, "time", NONNEG, NAN, NAN, &t) > 0)
		r->time_s = t;
	if (integer(c, v, "seed", 0, 9007199254740992.0, &x) > 0)
		r->seed = (uint64_t)x;
	if (integer(c, v, "threads", 0, 4096, &x) > 0)
		r->threads = (int)x;
	if (integer(c, v, "max_depth", 0, 1000, &x) > 0)
		r->max_depth = (int)x;
	if (integer(c, v, "roulette_depth", 0, 1000, &x) > 0)
		r->roulette_depth = (int)x;
	if (integer(c, v, "wavelengths", 1, 64, &x) > 0)
		r->wavelengths = (int)x;
	double wr[2];
	if (vec(c, v, "wavelength_range_nm", 2, POS, 1.0, wr) > 0) {
		size_t o = push(c, "wavelength_range_nm");
		if (!(wr[0] < wr[1]) || wr[0] < 200.0 || wr[1] > 20000.0)
			err(c, PZ_ERR_RANGE, "expected 200 <= min < max <= 20000 nm, got %g, %g", wr[0],
			    wr[1]);
		else {
			r->lambda_min_um = wr[0] / 1000.0;
			r->lambda_max_um = wr[1] / 1000.0;
		}
		pop(c, o);
	}
}

/* ------------------------------------------------------------------ the scene */

/* ------------------------------------------------------------------ media */

static const char *const method_words[] = { "auto", "path", "diffusion", NULL };

/*
** obj[key] as a number or, when the medium has a wavelength table (n > 0), an
** array of n numbers; each checked by flags and [lo, hi] and scaled. 0 absent,
** 1 a number (*one), 2 an array (tab), -1 error.
*/
static int num_or_table(struct ctx *c, const cJSON *obj, const char *key, int n, int flags,
                        double lo, double hi, double scale, double *one, double *tab)
{
	const cJSON *v = get(obj, key);
	if (!v)
		return 0;
	if (!cJSON_IsArray(v)) {
		double x;
		int r = num(c, obj, key, flags, lo, hi, &x);
		if (r > 0)
			*one = x * scale;
		return r;
	}
	size_t o = push(c, key);
	int r = 2;
	if (n == 0) {
		err(c, PZ_ERR_KEYWORD, "a table of values needs 'wavelengths_nm'");
		r = -1;
	} else if (cJSON_GetArraySize(v) != n) {
		err(c, PZ_ERR_SYNTAX, "expected %d values (one per wavelength), got %d", n,
		    cJSON_GetArraySize(v));
		r = -1;
	} else {
		int i = 0;
		for (const cJSON *it = v->child; it; it = it->next, i++) {
			size_t oi = pushi(c, (size_t)i);
			double x;
			if (number_value(c, it, flags, lo, hi, &x) < 0)
				r = -1;
			else
				tab[i] = x * scale;
			pop(c, oi);
		}
	}
	pop(c, o);
	return r;
}

static void parse_medium(struct ctx *c, const cJSON *v, const struct pz_scene *s,
                         struct pz_scene_medium *m, size_t index)
{
	static const char *const keys[] = { "name", "inside", "element", "surfaces", "extinction",
	                                    "mean_free_path", "visibility", "albedo", "g",
	                                    "wavelengths_nm", "method", NULL };
	char b[64];
	m->object = -1;
	m->albedo = 1.0;
	m->g = 0.0;
	if (!cJSON_IsObject(v)) {
		err(c, PZ_ERR_SYNTAX, "expected an object, got %s", what(v, b, sizeof b));
		return;
	}
	check_keys(c, v, keys);
	m->name = entry_name(c, v, "medium", index);
	const char *in = NULL;
	if (string(c, v, "inside", &in) > 0) {
		m->object = pz_scene_find_object(s, in);
		if (m->object < 0) {
			size_t o = push(c, "inside");
			err(c, PZ_ERR_KEYWORD, "no object named '%.60s'", in);
			pop(c, o);
			m->object = -2;   /* not the scene either */
		}
	}
	/* or a lens element, by number or by its two surfaces (checked against
	 * the lens when the device is built) */
	long long el;
	double sf[2];
	int where = !!get(v, "inside") + !!get(v, "element") + !!get(v, "surfaces");
	if (where > 1)
		err(c, PZ_ERR_KEYWORD, "give one of 'inside', 'element', 'surfaces'");
	if (integer(c, v, "element", 1, 1e6, &el) > 0 && where == 1) {
		m->element = (int)el;
		m->object = PZ_SCENE_MEDIUM_LENS;
	}
	if (vec(c, v, "surfaces", 2, POS | INT, 1.0, sf) > 0 && where == 1) {
		if (!(sf[1] > sf[0]) || sf[1] > 1e6) {
			size_t o = push(c, "surfaces");
			err(c, PZ_ERR_RANGE, "expected two increasing surface numbers, got [%g, %g]", sf[0],
			    sf[1]);
			pop(c, o);
		} else {
			m->surfaces[0] = (int)sf[0];
			m->surfaces[1] = (int)sf[1];
			m->object = PZ_SCENE_MEDIUM_LENS;
		}
	}
	/* the wavelength table first: the parameters may be given on it */
	const cJSON *wl = get(v, "wavelengths_nm");
	if (wl) {
		size_t o = push(c, "wavelengths_nm");
		int n = cJSON_IsArray(wl) ? cJSON_GetArraySize(wl) : -1;
		if (n < 1 || n > PZ_SCENE_MEDIUM_TABLE) {
			err(c, PZ_ERR_SYNTAX, "expected an array of 1 to %d wavelengths, got %s",
			    PZ_SCENE_MEDIUM_TABLE, what(wl, b, sizeof b));
		} else {
			int i = 0, ok = 1;
			for (const cJSON *it = wl->child; it; it = it->next, i++) {
				size_t oi = pushi(c, (size_t)i);
				double x;
				if (number_value(c, it, 0, 200.0, 20000.0, &x) < 0) {
					ok = 0;
				} else {
					m->wave_um[i] = x / 1000.0;
					if (i > 0 && !(m->wave_um[i] > m->wave_um[i - 1])) {
						err(c, PZ_ERR_RANGE, "wavelengths must increase, got %g after %g", x,
						    m->wave_um[i - 1] * 1000.0);
						ok = 0;
					}
				}
				pop(c, oi);
			}
			if (ok)
				m->n_wave = n;
		}
		pop(c, o);
	}
	/* extinction: exactly one of three ways; per file unit of length */
	int given = 0;
	double inv = 1.0 / c->unit_mm;
	int r = num_or_table(c, v, "extinction", m->n_wave, NONNEG, NAN, NAN, inv,
	                     &m->extinction_mm, m->ext_t);
	if (r != 0)
		given++;
	m->has_ext_t = r == 2;
	double len;
	if (num(c, v, "mean_free_path", POS, NAN, NAN, &len) > 0) {
		m->extinction_mm = 1.0 / (len * c->unit_mm);
		given++;
	} else if (get(v, "mean_free_path")) {
		given++;
	}
	if (num(c, v, "visibility", POS, NAN, NAN, &len) > 0) {
		/* meteorological visibility (Koschmieder, 2% contrast): sigma = ln(50) / V */
		m->extinction_mm = log(50.0) / (len * c->unit_mm);
		given++;
	} else if (get(v, "visibility")) {
		given++;
	}
	if (given == 0)
		err(c, PZ_ERR_KEYWORD, "missing key 'extinction', 'mean_free_path' or 'visibility'");
	else if (given > 1)
		err(c, PZ_ERR_KEYWORD, "give one of 'extinction', 'mean_free_path', 'visibility'");
	r = num_or_table(c, v, "albedo", m->n_wave, UNIT, NAN, NAN, 1.0, &m->albedo, m->albedo_t);
	m->has_albedo_t = r == 2;
	/* |g| < 1: the HG phase function is a delta at +-1 */
	r = num_or_table(c, v, "g", m->n_wave, 0, -0.999999, 0.999999, 1.0, &m->g, m->g_t);
	m->has_g_t = r == 2;
	int meth = 0;
	if (choice(c, v, "method", method_words, &meth) > 0)
		m->method = (enum pz_scene_medium_method)meth;
}

/*
** The table for the JSON array v at the current pointer: n zeroed elements of
** size sz, or NULL with *n = 0 for an empty array, a value that is not an
** array (said as an error) or no memory (said).
*/
static void *array_table(struct ctx *c, const cJSON *v, size_t sz, size_t *n)
{
	char b[64];
	*n = 0;
	if (!cJSON_IsArray(v)) {
		err(c, PZ_ERR_SYNTAX, "expected an array, got %s", what(v, b, sizeof b));
		return NULL;
	}
	size_t k = (size_t)cJSON_GetArraySize(v);
	if (!k)
		return NULL;
	void *t = pz_calloc(k, sz);
	if (!t)
		err(c, PZ_ERR_NOMEM, "out of memory");
	else
		*n = k;
	return t;
}

static void parse_media(struct ctx *c, const cJSON *v, struct pz_scene *s)
{
	size_t n;
	s->media = array_table(c, v, sizeof *s->media, &n);
	if (!s->media)
		return;
	size_t i = 0;
	for (const cJSON *it = v->child; it; it = it->next, i++) {
		size_t oi = pushi(c, i);
		struct pz_scene_medium *m = &s->media[s->n_media++];
		parse_medium(c, it, s, m, i);
		for (size_t k = 0; k + 1 < s->n_media; k++)
			if (m->object >= -1 && s->media[k].object == m->object) {
				if (m->object < 0)
					err(c, PZ_ERR_KEYWORD, "/media/%zu fills the scene already", k);
				else
					err(c, PZ_ERR_KEYWORD, "/media/%zu fills object '%.60s' already", k,
					    s->objects[m->object].name);
				break;
			}
		pop(c, oi);
	}
}

/* ------------------------------------------------------------------ receivers */

static const char *const face_words[] = { "+x", "-x", "+y", "-y", "+z", "-z", NULL };
static const char *const rcv_qty_words[] = { "luminance", "illuminance", "radiance",
                                             "irradiance", NULL };
static const char *const rcv_est_words[] = { "auto", "forward", "backward", NULL };

/* One receiver: on a face of an object ("object", "face") or a free rectangle
 * ("position", "normal", "x_direction", "size"); src/nonseq/receiver.h. */
static void parse_receiver(struct ctx *c, const cJSON *v, const struct pz_scene *s,
                           struct pz_scene_receiver *r, size_t index)
{
	static const char *const keys[] = { "name", "object", "face", "position", "normal",
	                                    "x_direction", "size", "offset", "bins", "cone",
	                                    "view", "quantity", "estimator", NULL };
	char b[64];
	r->object = -1;
	r->face = 4;
	r->bins[0] = r->bins[1] = 20;
	if (!cJSON_IsObject(v)) {
		err(c, PZ_ERR_SYNTAX, "expected an object, got %s", what(v, b, sizeof b));
		return;
	}
	check_keys(c, v, keys);
	r->name = entry_name(c, v, "receiver", index);
	const char *on = NULL;
	if (string(c, v, "object", &on) > 0) {
		r->object = pz_scene_find_object(s, on);
		size_t o = push(c, "object");
		if (r->object < 0)
			err(c, PZ_ERR_KEYWORD, "no object named '%.60s'", on);
		else if (s->objects[r->object].shape != PZ_SHAPE_BOX &&
		         s->objects[r->object].shape != PZ_SHAPE_QUAD)
			err(c, PZ_ERR_KEYWORD, "object '%.60s' is not a box or a quad (give 'position', "
			    "'normal', 'x_direction' and 'size' instead)", on);
		pop(c, o);
		choice(c, v, "face", face_words, &r->face);
		if (r->object >= 0 && s->objects[r->object].shape == PZ_SHAPE_QUAD && r->face < 4) {
			size_t of = push(c, "face");
			err(c, PZ_ERR_KEYWORD, "a quad has the faces '+z' and '-z' only");
			pop(c, of);
		}
		vec(c, v, "offset", 2, 0, c->unit_mm, r->offset);
		const char *const free_keys[] = { "position", "normal", "x_direction" };
		for (int k = 0; k < 3; k++)
			if (get(v, free_keys[k])) {
				size_t ok = push(c, free_keys[k]);
				err(c, PZ_ERR_KEYWORD, "give 'object' or '%s', not both", free_keys[k]);
				pop(c, ok);
			}
	} else {
		const char *const need[] = { "position", "normal", "x_direction", "size" };
		for (int k = 0; k < 4; k++)
			if (!get(v, need[k]))
				err(c, PZ_ERR_KEYWORD, "missing key '%s' (or 'object')", need[k]);
		vec(c, v, "position", 3, 0, c->unit_mm, r->pos);
		vec(c, v, "normal", 3, 0, 1.0, r->normal);
		vec(c, v, "x_direction", 3, 0, 1.0, r->xdir);
		if (get(v, "face") || get(v, "offset")) {
			size_t o = push(c, get(v, "face") ? "face" : "offset");
			warn(c, "key '%s' applies only with 'object'", get(v, "face") ? "face" : "offset");
			pop(c, o);
		}
	}
	vec(c, v, "size", 2, POS, c->unit_mm, r->size);
	double bins[2];
	if (vec(c, v, "bins", 2, POS | INT, 1.0, bins) > 0) {
		if (bins[0] * bins[1] > 1048576.0) {
			size_t o = push(c, "bins");
			err(c, PZ_ERR_RANGE, "%g x %g bins: at most 1048576 in all", bins[0], bins[1]);
			pop(c, o);
		} else {
			r->bins[0] = (int)bins[0];
			r->bins[1] = (int)bins[1];
		}
	}
	num(c, v, "cone", 0, 1e-3, 90.0, &r->cone_deg);
	if (vec(c, v, "view", 3, 0, 1.0, r->view) > 0)
		r->has_view = 1;
	int q = 0, e = 0;
	if (choice(c, v, "quantity", rcv_qty_words, &q) > 0)
		r->quantity = (enum pz_scene_rcv_quantity)q;
	if (choice(c, v, "estimator", rcv_est_words, &e) > 0)
		r->estimator = (enum pz_scene_rcv_estimator)e;
}

static void parse_receivers(struct ctx *c, const cJSON *v, struct pz_scene *s)
{
	size_t n;
	s->receivers = array_table(c, v, sizeof *s->receivers, &n);
	size_t i = 0;
	for (const cJSON *it = v->child; s->receivers && it && i < n; it = it->next, i++) {
		size_t oi = pushi(c, i);
		struct pz_scene_receiver *r = &s->receivers[s->n_receivers++];
		parse_receiver(c, it, s, r, i);
		for (size_t k = 0; k + 1 < s->n_receivers; k++)
			if (r->name && s->receivers[k].name && !strcmp(r->name, s->receivers[k].name)) {
				err(c, PZ_ERR_KEYWORD, "receiver name '%.60s' also names /receivers/%zu",
				    r->name, k);
				break;
			}
		pop(c, oi);
	}
}

static void parse_root(struct ctx *c, const cJSON *root, struct pz_scene *s)
{
	static const char *const keys[] = { "units", "extends", "materials", "objects", "lights",
	                                    "media", "receivers", "camera", "sensor", "render",
	                                    NULL };
	char b[64];
	if (!cJSON_IsObject(root)) {
		err(c, PZ_ERR_SYNTAX, "expected a JSON object at the top, got %s",
		    what(root, b, sizeof b));
		return;
	}
	check_keys(c, root, keys);
	int u = 0;
	static const char *const world_units[] = { "mm", "m", NULL };
	if (choice(c, root, "units", world_units, &u) > 0)
		c->unit_mm = u ? 1000.0 : 1.0;
	s->unit_mm = c->unit_mm;

	const cJSON *mats = get(root, "materials");
	if (mats) {
		size_t o = push(c, "materials");
		parse_materials(c, mats, s);
		pop(c, o);
	}
	const cJSON *objs = get(root, "objects");
	if (objs) {
		size_t o = push(c, "objects");
		size_t n, i = 0;
		s->objects = array_table(c, objs, sizeof *s->objects, &n);
		for (const cJSON *it = objs->child; it && i < n; it = it->next, i++) {
			size_t oi = pushi(c, i);
			struct pz_scene_object *ob = &s->objects[s->n_objects++];
			parse_object(c, it, s, ob, i);
			for (size_t k = 0; k + 1 < s->n_objects; k++)
				if (ob->name && s->objects[k].name && !strcmp(ob->name, s->objects[k].name)) {
					warn(c, "object name '%.60s' also names /objects/%zu", ob->name, k);
					break;
				}
			pop(c, oi);
		}
		pop(c, o);
	}
	const cJSON *lights = get(root, "lights");
	if (lights) {
		size_t o = push(c, "lights");
		size_t n, i = 0;
		s->lights = array_table(c, lights, sizeof *s->lights, &n);
		for (const cJSON *it = lights->child; it && i < n; it = it->next, i++) {
			size_t oi = pushi(c, i);
			parse_light(c, it, s, &s->lights[s->n_lights++], i);
			pop(c, oi);
		}
		pop(c, o);
	}
	const cJSON *media = get(root, "media");
	if (media) {
		size_t o = push(c, "media");
		parse_media(c, media, s);
		pop(c, o);
	}
	const cJSON *rcv = get(root, "receivers");
	if (rcv) {
		size_t o = push(c, "receivers");
		parse_receivers(c, rcv, s);
		pop(c, o);
	}
	const cJSON *cam = object_at(c, root, "camera", 0);
	if (cam) {
		size_t o = push(c, "camera");
		s->has_camera = 1;
		parse_camera(c, cam, s, &s->camera);
		pop(c, o);
		const cJSON *sn = object_at(c, root, "sensor", 1);
		if (sn) {
			o = push(c, "sensor");
			parse_sensor(c, sn, s);
			pop(c, o);
		}
	} else if (get(root, "sensor") && !get(root, "camera")) {
		size_t o = push(c, "sensor");
		warn(c, "a sensor without a camera is ignored");
		pop(c, o);
	}
	s->render = (struct pz_scene_render){ .spp = 64, .seed = 1, .max_depth = 8,
	                                      .roulette_depth = 3, .wavelengths = 4,
	                                      .lambda_min_um = 0.38, .lambda_max_um = 0.78 };
	const cJSON *rs = object_at(c, root, "render", 0);
	if (rs) {
		size_t o = push(c, "render");
		parse_render(c, rs, &s->render);
		pop(c, o);
	}
	if (!s->n_lights)
		warn(c, "the scene has no lights");
}

/* Line and column (1-based) of byte offset off in buf. */
static void line_col(const char *buf, size_t off, int *line, int *col)
{
	int l = 1, cc = 1;
	for (size_t i = 0; i < off; i++) {
		if (buf[i] == '\n') {
			l++;
			cc = 1;
		} else {
			cc++;
		}
	}
	*line = l;
	*col = cc;
}

/* Parse JSON text; a syntax error is reported at its line and column. */
static cJSON *parse_json(const char *buf, size_t n, const char *name, struct pz_diag_list *dl,
                         int *code)
{
	size_t i = 0;
	while (i < n && (buf[i] == ' ' || buf[i] == '\t' || buf[i] == '\r' || buf[i] == '\n'))
		i++;
	if (i == n) {
		pz_diag_add(dl, PZ_ERROR, PZ_ERR_EMPTY, name, 0, 0, "empty scene file");
		*code = PZ_ERR_EMPTY;
		return NULL;
	}
	const char *end = NULL;
	cJSON *root = cJSON_ParseWithLengthOpts(buf, n, &end, 0);
	if (root) {
		/* trailing content after the value */
		size_t off = (size_t)(end - buf);
		while (off < n && (buf[off] == ' ' || buf[off] == '\t' || buf[off] == '\r'
		                   || buf[off] == '\n' || buf[off] == '\0'))
			off++;
		if (off == n)
			return root;
		cJSON_Delete(root);
		int l, cc;
		line_col(buf, off, &l, &cc);
		pz_diag_add(dl, PZ_ERROR, PZ_ERR_SYNTAX, name, l, cc,
		            "unexpected text after the JSON value");
		*code = PZ_ERR_SYNTAX;
		return NULL;
	}
	size_t off = end && end >= buf && (size_t)(end - buf) <= n ? (size_t)(end - buf) : n;
	if (off + 1 == n) {
		/* cJSON reports running out of input at the last byte: parse again with a
		 * blank appended; if the error moves onto it, the input was cut short */
		char *more = pz_malloc(n + 1);
		if (more) {
			memcpy(more, buf, n);
			more[n] = ' ';
			const char *e2 = NULL;
			cJSON *r2 = cJSON_ParseWithLengthOpts(more, n + 1, &e2, 0);
			if (!r2 && e2 && e2 >= more + n)
				off = n;
			cJSON_Delete(r2);
			pz_free(more);
		}
	}
	int l, cc;
	line_col(buf, off, &l, &cc);
	if (off >= n)
		pz_diag_add(dl, PZ_ERROR, PZ_ERR_SYNTAX, name, l, cc,
		            "invalid JSON: unexpected end of file");
	else {
		char near[24];
		size_t k = 0;
		while (k + 1 < sizeof near && off + k < n && buf[off + k] != '\n' && buf[off + k] != '\r'
		       && (unsigned char)buf[off + k] >= 0x20 && (unsigned char)buf[off + k] < 0x7f) {
			near[k] = buf[off + k];
			k++;
		}
		near[k] = '\0';
		pz_diag_add(dl, PZ_ERROR, PZ_ERR_SYNTAX, name, l, cc, "invalid JSON near '%s'", near);
	}
	*code = PZ_ERR_SYNTAX;
	return NULL;
}

static char *dir_of(const char *name)
{
	const char *slash = strrchr(name, '/');
	if (!slash)
		return pz_strdup(".");
	if (slash == name)
		return pz_strdup("/");
	return pz_strndup(name, (size_t)(slash - name));
}

/* Build the scene from a parsed tree. */
static int scene_from_tree(const cJSON *root, const char *name, struct pz_scene **out,
                           struct pz_diag_list *dl)
{
	*out = NULL;
	struct pz_scene *s = pz_calloc(1, sizeof *s);
	struct ctx c = { .name = name, .dl = dl, .unit_mm = 1.0 };
	if (!s || !(s->name = pz_strdup(name)) || !(s->dir = dir_of(name))) {
		pz_scene_free(s);
		pz_diag_add(dl, PZ_ERROR, PZ_ERR_NOMEM, name, 0, 0, "out of memory");
		return PZ_ERR_NOMEM;
	}
	s->unit_mm = 1.0;
	parse_root(&c, root, s);
	if (c.n_err) {
		pz_scene_free(s);
		return c.first_code ? c.first_code : PZ_ERR_SYNTAX;
	}
	*out = s;
	return PZ_OK;
}

int pz_scene_read_buffer(const void *buf, size_t n, const char *name, struct pz_scene **out,
                         struct pz_diag_list *dl)
{
	*out = NULL;
	if (!name)
		name = "<memory>";
	int code = PZ_OK;
	cJSON *root = parse_json(buf, n, name, dl, &code);
	if (!root)
		return code;
	if (cJSON_IsObject(root) && get(root, "extends")) {
		pz_diag_add(dl, PZ_ERROR, PZ_ERR_KEYWORD, name, 0, 0,
		            "/extends: a scene read from memory cannot extend a file");
		cJSON_Delete(root);
		return PZ_ERR_KEYWORD;
	}
	int st = scene_from_tree(root, name, out, dl);
	cJSON_Delete(root);
	return st;
}

/* RFC 7386 merge patch: patch applied onto target in place (null deletes). */
static int merge_patch(cJSON *target, const cJSON *patch)
{
	for (const cJSON *p = patch->child; p; p = p->next) {
		if (!p->string)
			continue;
		if (cJSON_IsNull(p)) {
			while (cJSON_GetObjectItemCaseSensitive(target, p->string))
				cJSON_DeleteItemFromObjectCaseSensitive(target, p->string);
			continue;
		}
		cJSON *t = NULL;   /* the last member of that name, as get() reads */
		for (cJSON *it = target->child; it; it = it->next)
			if (it->string && !strcmp(it->string, p->string))
				t = it;
		if (cJSON_IsObject(p) && cJSON_IsObject(t)) {
			if (merge_patch(t, p))
				return -1;
			continue;
		}
		cJSON *copy = cJSON_Duplicate(p, 1);
		if (!copy)
			return -1;
		if (t)
			cJSON_ReplaceItemViaPointer(target, t, copy);
		else
			cJSON_AddItemToObject(target, p->string, copy);
	}
	return 0;
}

/* Read path into a tree, following "extends" (depth at most 8). */
static cJSON *read_tree(const char *path, const char *shown, int depth, struct pz_diag_list *dl,
                        int *code)
{
	unsigned char *buf = NULL;
	size_t n = 0;
	int st = pz_file_read(path, &buf, &n, dl);
	if (st) {
		*code = st;
		return NULL;
	}
	cJSON *root = parse_json((const char *)buf, n, shown, dl, code);
	pz_free(buf);
	if (!root || !cJSON_IsObject(root))
		return root;
	const cJSON *ext = get(root, "extends");
	if (!ext)
		return root;
	char loc[256];
	snprintf(loc, sizeof loc, "%s: /extends", shown);
	if (!cJSON_IsString(ext) || !ext->valuestring[0]) {
		pz_diag_add(dl, PZ_ERROR, PZ_ERR_SYNTAX, loc, 0, 0, "expected a scene file name");
		*code = PZ_ERR_SYNTAX;
		cJSON_Delete(root);
		return NULL;
	}
	if (depth >= 8) {
		pz_diag_add(dl, PZ_ERROR, PZ_ERR_RANGE, loc, 0, 0,
		            "more than 8 levels of 'extends' (a loop?)");
		*code = PZ_ERR_RANGE;
		cJSON_Delete(root);
		return NULL;
	}
	char *dir = dir_of(path);
	char *base_path = NULL;
	if (dir) {
		size_t len = strlen(dir) + strlen(ext->valuestring) + 2;
		base_path = pz_malloc(len);
		if (base_path) {
			if (ext->valuestring[0] == '/' || !strcmp(dir, "."))
				snprintf(base_path, len, "%s", ext->valuestring);
			else
				snprintf(base_path, len, "%s/%s", dir, ext->valuestring);
		}
	}
	pz_free(dir);
	if (!base_path) {
		pz_diag_add(dl, PZ_ERROR, PZ_ERR_NOMEM, loc, 0, 0, "out of memory");
		*code = PZ_ERR_NOMEM;
		cJSON_Delete(root);
		return NULL;
	}
	cJSON *base = read_tree(base_path, base_path, depth + 1, dl, code);
	pz_free(base_path);
	if (!base) {
		cJSON_Delete(root);
		return NULL;
	}
	if (!cJSON_IsObject(base)) {
		pz_diag_add(dl, PZ_ERROR, PZ_ERR_SYNTAX, loc, 0, 0, "the base scene is not an object");
		*code = PZ_ERR_SYNTAX;
		cJSON_Delete(base);
		cJSON_Delete(root);
		return NULL;
	}
	cJSON_DeleteItemFromObjectCaseSensitive(root, "extends");
	cJSON_DeleteItemFromObjectCaseSensitive(base, "extends");
	if (merge_patch(base, root)) {
		pz_diag_add(dl, PZ_ERROR, PZ_ERR_NOMEM, loc, 0, 0, "out of memory");
		*code = PZ_ERR_NOMEM;
		cJSON_Delete(base);
		base = NULL;
	}
	cJSON_Delete(root);
	return base;
}

int pz_scene_read_file(const char *path, struct pz_scene **out, struct pz_diag_list *dl)
{
	*out = NULL;
	int code = PZ_OK;
	cJSON *root = read_tree(path, path, 0, dl, &code);
	if (!root)
		return code ? code : PZ_ERR_SYNTAX;
	int st = scene_from_tree(root, path, out, dl);
	cJSON_Delete(root);
	return st;
}

/* ------------------------------------------------------------------ assets */

int pz_scene_resolve_glass(struct pz_scene *s, const struct pz_glass_library *lib,
                           const char (*gcat)[40], int n_gcat, struct pz_diag_list *dl)
{
	int missing = 0;
	int n_cat = lib ? pz_glass_library_catalog_count(lib) : 0;
	for (size_t i = 0; i < s->n_materials; i++) {
		struct pz_scene_material *m = &s->materials[i];
		m->glass_data = NULL;
		if (!m->glass)
			continue;
		if (n_cat > 0)
			m->glass_data = pz_glass_find(lib, m->glass, gcat, gcat ? n_gcat : 0, NULL);
		if (m->glass_data && m->glass_data->usable)
			continue;
		/* the key's JSON pointer: /materials/<name, escaped>/glass */
		char loc[512];
		int k = snprintf(loc, sizeof loc, "%s: /materials/", s->name);
		for (const char *c = m->name; *c && k >= 0 && (size_t)k + 3 < sizeof loc; c++) {
			if (*c == '~' || *c == '/') {
				loc[k++] = '~';
				loc[k++] = *c == '~' ? '0' : '1';
			} else {
				loc[k++] = *c;
			}
		}
		loc[k < 0 ? 0 : k] = '\0';
		snprintf(loc + strlen(loc), sizeof loc - strlen(loc), "/glass");
		if (m->glass_data)
			pz_diag_add(dl, PZ_ERROR, PZ_ERR_GLASS, loc, 0, 0,
			            "glass '%s' has a dispersion formula petzval cannot evaluate", m->glass);
		else if (n_cat == 0)
			pz_diag_add(dl, PZ_ERROR, PZ_ERR_GLASS, loc, 0, 0,
			            "glass '%s' not found: no glass catalogue loaded", m->glass);
		else
			pz_diag_add(dl, PZ_ERROR, PZ_ERR_GLASS, loc, 0, 0,
			            "glass '%s' is not in any loaded catalogue", m->glass);
		m->glass_data = NULL;
		missing++;
	}
	return missing;
}

int pz_scene_load_assets(struct pz_scene *s, struct pz_diag_list *dl)
{
	int first = PZ_OK;
	for (size_t i = 0; i < s->n_objects; i++) {
		struct pz_scene_object *ob = &s->objects[i];
		char loc[256];
		snprintf(loc, sizeof loc, "%s: /objects/%zu", s->name, i);
		pz_mesh_release(&ob->mesh);
		int st;
		switch (ob->shape) {
		case PZ_SHAPE_FILE:
			st = pz_mesh_load(ob->path, ob->file_scale_mm, &ob->mesh, dl);
			if (st)
				pz_diag_add(dl, PZ_NOTE, st, loc, 0, 0, "the mesh of object '%s'", ob->name);
			break;
		case PZ_SHAPE_BOX:
			st = pz_mesh_box(&ob->mesh, ob->size[0], ob->size[1], ob->size[2], ob->inward);
			break;
		case PZ_SHAPE_QUAD:
			st = pz_mesh_quad(&ob->mesh, ob->size[0], ob->size[1]);
			break;
		case PZ_SHAPE_DISC:
			st = pz_mesh_disc(&ob->mesh, ob->size[0], ob->segments);
			break;
		case PZ_SHAPE_SPHERE:
			st = pz_mesh_sphere(&ob->mesh, ob->size[0], ob->segments, (ob->segments + 1) / 2);
			break;
		case PZ_SHAPE_CYLINDER:
			st = pz_mesh_cylinder(&ob->mesh, ob->size[0], ob->size[1], ob->segments, 1);
			break;
		default:
			st = PZ_ERR_ARG;
			break;
		}
		if (st && ob->shape != PZ_SHAPE_FILE)
			pz_diag_add(dl, PZ_ERROR, st, loc, 0, 0, "cannot build shape of object '%s'",
			            ob->name);
		if (st) {
			if (!first)
				first = st;
			continue;
		}
		pz_mesh_transform(&ob->mesh, ob->xf);
	}
	return first;
}

/* ------------------------------------------------------------------ lookup, free */

long pz_scene_find_material(const struct pz_scene *s, const char *name)
{
	for (size_t i = 0; i < s->n_materials; i++)
		if (s->materials[i].name && !strcmp(s->materials[i].name, name))
			return (long)i;
	return -1;
}

long pz_scene_find_object(const struct pz_scene *s, const char *name)
{
	for (size_t i = 0; i < s->n_objects; i++)
		if (s->objects[i].name && !strcmp(s->objects[i].name, name))
			return (long)i;
	return -1;
}

void pz_scene_free(struct pz_scene *s)
{
	if (!s)
		return;
	for (size_t i = 0; i < s->n_materials; i++) {
		pz_free(s->materials[i].name);
		pz_free(s->materials[i].glass);
	}
	pz_free(s->materials);
	for (size_t i = 0; i < s->n_objects; i++) {
		pz_free(s->objects[i].name);
		pz_free(s->objects[i].path);
		pz_mesh_release(&s->objects[i].mesh);
	}
	pz_free(s->objects);
	for (size_t i = 0; i < s->n_lights; i++) {
		pz_free(s->lights[i].name);
		pz_free(s->lights[i].ies_path);
	}
	pz_free(s->lights);
	for (size_t i = 0; i < s->n_media; i++)
		pz_free(s->media[i].name);
	pz_free(s->media);
	for (size_t i = 0; i < s->n_receivers; i++)
		pz_free(s->receivers[i].name);
	pz_free(s->receivers);
	pz_free(s->camera.zmx_path);
	pz_free(s->camera.mount_path);
	pz_free(s->name);
	pz_free(s->dir);
	pz_free(s);
}
