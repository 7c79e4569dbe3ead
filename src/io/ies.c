/*
** IES LM-63 reader and the intensity distribution of a type C luminaire.
**
** The file: an optional version line ("IESNA:LM-63-2002", ...), header lines
** ("[KEYWORD] value", free text in the 1986 layout), "TILT=NONE", then numbers
** separated by blanks, commas or line ends, in this order: lamps, lumens per
** lamp, candela multiplier, number of vertical angles, number of horizontal
** angles, photometric type, units type, width, length, height; ballast factor,
** ballast-lamp photometric factor ("future use" since LM-63-2002), input
** watts; the vertical angles, the horizontal angles, and the candela values,
** one horizontal angle after another, each over all vertical angles.
**
** The distribution: the table is unfolded by its symmetry onto horizontal
** angles covering 0..360 (so that one bilinear interpolant serves every
** symmetry), the flux is the exact integral of that interpolant times
** sin(theta) cell by cell, and sampling inverts it exactly: a cell by its
** flux, theta by Newton on the cell's analytic marginal, phi by the linear
** conditional. Hence pdf = I / flux exactly, for light tracing without weights.
*/
#include "ies.h"

#include <math.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "../core/alloc.h"
#include "../core/file.h"
#include "../core/num.h"
#include "../core/text.h"

#define DEG (M_PI / 180.0)
#define MAX_ANGLES 100000           /* of one kind */
#define MAX_VALUES 20000000         /* the whole table */
#define ANGLE_EPS 1e-6              /* degrees: "the same angle" */

/* ---- reading ------------------------------------------------------------------ */

struct token {
	const char *s;
	int len, line, col;
};

struct reader {
	const char *name;
	struct pz_diag_list *dl;
	struct token *tok;
	size_t n_tok, cap_tok, next;
	int last_line;              /* line of the last token, or of TILT= */
	int errors;
};

static void err_at(struct reader *r, int line, int col, enum pz_err code, const char *fmt, ...)
	__attribute__((format(printf, 5, 6)));
static void err_at(struct reader *r, int line, int col, enum pz_err code, const char *fmt, ...)
{
	va_list ap;
	va_start(ap, fmt);
	pz_diag_vadd(r->dl, PZ_ERROR, code, r->name, line, col, fmt, ap);
	va_end(ap);
	r->errors++;
}

static bool is_sep(char c)
{
	return c == ' ' || c == '\t' || c == ',' || c == '\v' || c == '\f' || c == '\r' || c == '\n';
}

static int add_token(struct reader *r, const char *s, int len, int line, int col)
{
	if (r->n_tok == r->cap_tok && pz_grow((void **)&r->tok, &r->cap_tok, r->n_tok + 1, sizeof *r->tok))
		return -1;
	r->tok[r->n_tok++] = (struct token){ s, len, line, col };
	return 0;
}

/* A short excerpt of a token for a message. */
static void excerpt(char *buf, size_t size, const struct token *t)
{
	snprintf(buf, size, "%.*s%s", t->len > 24 ? 24 : t->len, t->s, t->len > 24 ? "..." : "");
}

/* The next token as a number; false after a message ("short" ones by the caller). */
static bool take_num(struct reader *r, double *v, bool integer, const char *what)
{
	const struct token *t = &r->tok[r->next++];
	char ex[40];
	if (integer) {
		long l;
		if (pz_parse_int(t->s, (size_t)t->len, &l) == PZ_NUM_OK && l >= -2147483647L && l <= 2147483647L) {
			*v = (double)l;
			return true;
		}
		excerpt(ex, sizeof ex, t);
		err_at(r, t->line, t->col, PZ_ERR_NUMBER, "bad whole number '%s' for %s", ex, what);
		return false;
	}
	if (pz_parse_double(t->s, (size_t)t->len, false, v) == PZ_NUM_OK && isfinite(*v))
		return true;
	excerpt(ex, sizeof ex, t);
	err_at(r, t->line, t->col, PZ_ERR_NUMBER, "bad number '%s' for %s", ex, what);
	return false;
}

/* Read n numbers of a section into out: PZ_OK, or PZ_ERR_SYNTAX (too few) or
 * PZ_ERR_NUMBER after a located message. */
static int enough(struct reader *r, size_t n, const char *section)
{
	size_t left = r->n_tok - r->next;
	if (left < n) {
		err_at(r, r->last_line, 0, PZ_ERR_SYNTAX, "%s short: expected %zu values, read %zu",
		       section, n, left);
		return PZ_ERR_SYNTAX;
	}
	return PZ_OK;
}

/* (called after enough(), so that no table is allocated for values not there) */
static int take_list(struct reader *r, double *out, size_t n, const char *section,
                     const char *what)
{
	int rc = enough(r, n, section);
	if (rc != PZ_OK)
		return rc;
	for (size_t i = 0; i < n; i++)
		if (!take_num(r, &out[i], false, what))
			return PZ_ERR_NUMBER;
	return PZ_OK;
}

static const struct token *peek(const struct reader *r, size_t k)
{
	return r->next + k < r->n_tok ? &r->tok[r->next + k] : NULL;
}

static bool starts_with_ci(const char *s, size_t len, const char *prefix)
{
	size_t n = strlen(prefix);
	return len >= n && !strncasecmp(s, prefix, n);
}

/* The version line: the layout, and whether the line is the version line. */
static bool version_line(const char *s, size_t len, enum pz_ies_version *v, bool *unknown)
{
	char b[64];
	size_t k = 0;
	for (size_t i = 0; i < len && k + 1 < sizeof b; i++)
		if (s[i] != ' ' && s[i] != '\t')
			b[k++] = s[i];
	b[k] = 0;
	*unknown = false;
	if (!strncasecmp(b, "IESNA:LM-63-1995", 16)) *v = PZ_IES_1995;
	else if (!strncasecmp(b, "IESNA:LM-63-2002", 16)) *v = PZ_IES_2002;
	else if (!strncasecmp(b, "IES:LM-63-2019", 14) || !strncasecmp(b, "IESNA:LM-63-2019", 16))
		*v = PZ_IES_2019;
	else if (!strncasecmp(b, "IESNA91", 7) || !strncasecmp(b, "IESNA:LM-63-1991", 16))
		*v = PZ_IES_1991;
	else if (!strncasecmp(b, "IESNA", 5) || !strncasecmp(b, "IES:", 4)) {
		*v = PZ_IES_2002;
		*unknown = true;
	} else {
		*v = PZ_IES_1986;
		return false;
	}
	return true;
}

static int add_keyword(struct pz_ies *ies, size_t *cap, const char *line, size_t len, int lineno)
{
	const char *close = memchr(line, ']', len);
	if (!close || close == line + 1)
		return 1; /* not a keyword line */
	size_t klen = (size_t)(close - line - 1);
	const char *v = close + 1, *end = line + len;
	while (v < end && (*v == ' ' || *v == '\t'))
		v++;
	while (end > v && (end[-1] == ' ' || end[-1] == '\t' || end[-1] == '\r'))
		end--;
	if ((size_t)ies->n_kw == *cap &&
	    pz_grow((void **)&ies->kw, cap, (size_t)ies->n_kw + 1, sizeof *ies->kw))
		return -1;
	struct pz_ies_keyword *k = &ies->kw[ies->n_kw];
	k->key = pz_strndup(line + 1, klen);
	k->value = pz_strndup(v, (size_t)(end - v));
	k->line = lineno;
	if (!k->key || !k->value) {
		pz_free(k->key);
		pz_free(k->value);
		return -1;
	}
	ies->n_kw++;
	return 0;
}

/* ---- the distribution ------------------------------------------------------------- */

static bool same(double a, double b)
{
	return fabs(a - b) <= ANGLE_EPS;
}

/* The symmetry of the horizontal angles, or -1 when they fit none. */
static int find_symmetry(const double *h, int n)
{
	double first = h[0], last = h[n - 1];
	if (n == 1)
		return PZ_IES_ROTATIONAL;
	if (same(first, 0) && same(last, 90)) return PZ_IES_QUADRANT;
	if (same(first, 0) && same(last, 180)) return PZ_IES_BILATERAL;
	if (same(first, 90) && same(last, 270)) return PZ_IES_BILATERAL_90;
	if (same(first, 0) && last > 180 && last <= 360 + ANGLE_EPS) {
		/* the last interval wraps to 360 = 0: no longer than the widest step */
		double step = 0;
		for (int i = 1; i < n; i++)
			step = fmax(step, h[i] - h[i - 1]);
		if (360 - last <= step + ANGLE_EPS)
			return PZ_IES_FULL;
	}
	return -1;
}

/* A horizontal angle of the unfolded table and its column: (1 - w) times the
 * file's column a plus w times column b. */
struct node {
	double p;
	int a, b;
	double w;
};

static int cmp_node(const void *x_, const void *y_)
{
	const struct node *x = x_, *y = y_;
	return x->p < y->p ? -1 : x->p > y->p ? 1 : x->a - y->a;
}

/* The spacing of the n >= 2 increasing angles a when they are uniform (to
 * 1e-9 of a degree), else 0. */
static double uniform_step(const double *a, int n)
{
	if (n < 2)
		return 0.0;
	double step = (a[n - 1] - a[0]) / (n - 1);
	for (int i = 1; i < n; i++)
		if (fabs(a[i] - (a[0] + i * step)) > 1e-9)
			return 0.0;
	return step;
}

static double wrap360(double p)
{
	p = fmod(p, 360.0);
	if (p < 0)
		p += 360.0;
	return p;
}

/* Integral over a cell of [t0, t1] (rad) of ((1-t) a + t b) sin(theta) dtheta,
 * t = (theta - t0) / (t1 - t0), up to theta = x. */
static double cell_theta_cdf(double a, double b, double t0, double t1, double x)
{
	double h = t1 - t0;
	double c0 = cos(t0) - cos(x);
	double c1 = (sin(x) - sin(t0) - (x - t0) * cos(x)) / h;
	return a * (c0 - c1) + b * c1;
}

/* Unfold the table onto 0..360, compute the cell fluxes and their CDF. */
static int build(struct pz_ies *ies)
{
	int nv = ies->n_v, nh = ies->n_h;
	size_t cap = (size_t)nh * 4 + 4, n = 0;
	struct node *nd = pz_calloc(cap, sizeof *nd);
	if (!nd)
		return PZ_ERR_NOMEM;
	for (int j = 0; j < nh; j++) {
		double p = ies->h_deg[j];
		switch (ies->symmetry) {
		case PZ_IES_ROTATIONAL:
			nd[n++] = (struct node){ 0, j, j, 0 };
			nd[n++] = (struct node){ 360, j, j, 0 };
			break;
		case PZ_IES_QUADRANT:
			nd[n++] = (struct node){ p, j, j, 0 };
			nd[n++] = (struct node){ 180 - p, j, j, 0 };
			nd[n++] = (struct node){ 180 + p, j, j, 0 };
			nd[n++] = (struct node){ 360 - p, j, j, 0 };
			break;
		case PZ_IES_BILATERAL:
			nd[n++] = (struct node){ p, j, j, 0 };
			nd[n++] = (struct node){ 360 - p, j, j, 0 };
			break;
		case PZ_IES_BILATERAL_90:
			/* mirror about the C90-C270 plane: phi -> 180 - phi */
			nd[n++] = (struct node){ p, j, j, 0 };
			nd[n++] = (struct node){ wrap360(180 - p), j, j, 0 };
			break;
		case PZ_IES_FULL:
			nd[n++] = (struct node){ p, j, j, 0 };
			break;
		}
	}
	if (ies->symmetry == PZ_IES_FULL && ies->h_deg[nh - 1] < 360 - ANGLE_EPS)
		nd[n++] = (struct node){ 360, 0, 0, 0 };
	if (ies->symmetry == PZ_IES_BILATERAL_90) {
		/* phi = 0 and 360 fold onto 180, a node of the file or between two */
		int k = 0;
		while (k + 2 < nh && ies->h_deg[k + 1] <= 180)
			k++;
		double w = (180 - ies->h_deg[k]) / (ies->h_deg[k + 1] - ies->h_deg[k]);
		w = fmin(fmax(w, 0), 1);
		nd[n++] = (struct node){ 0, k, k + 1, w };
		nd[n++] = (struct node){ 360, k, k + 1, w };
	}
	qsort(nd, n, sizeof *nd, cmp_node);
	size_t m = 0;
	for (size_t i = 0; i < n; i++)
		if (!m || !same(nd[i].p, nd[m - 1].p))
			nd[m++] = nd[i];
	nd[0].p = 0;
	nd[m - 1].p = 360;
	ies->n_p = (int)m;
	size_t cells = (m - 1) * (size_t)(nv - 1);
	ies->p_deg = pz_calloc(m, sizeof *ies->p_deg);
	ies->grid = pz_calloc(m * (size_t)nv, sizeof *ies->grid);
	ies->cell_cdf = pz_calloc(cells + 1, sizeof *ies->cell_cdf);
	if (!ies->p_deg || !ies->grid || !ies->cell_cdf) {
		pz_free(nd);
		return PZ_ERR_NOMEM;
	}
	for (size_t i = 0; i < m; i++) {
		ies->p_deg[i] = nd[i].p;
		const double *ca = ies->cd + (size_t)nd[i].a * (size_t)nv, *cb = ies->cd + (size_t)nd[i].b * (size_t)nv;
		for (int v = 0; v < nv; v++)
			ies->grid[i * (size_t)nv + (size_t)v] = ies->scale * ((1 - nd[i].w) * ca[v] + nd[i].w * cb[v]);
	}
	pz_free(nd);
	/* cell (p j..j+1, v i..i+1) at index j * (nv - 1) + i: the exact integral of
	 * the bilinear interpolant times sin(theta) */
	double sum = 0;
	for (size_t j = 0; j + 1 < m; j++) {
		double dp = (ies->p_deg[j + 1] - ies->p_deg[j]) * DEG;
		const double *g0 = ies->grid + j * (size_t)nv, *g1 = g0 + nv;
		for (int i = 0; i + 1 < nv; i++) {
			double a = 0.5 * (g0[i] + g1[i]), b = 0.5 * (g0[i + 1] + g1[i + 1]);
			double t0 = ies->v_deg[i] * DEG, t1 = ies->v_deg[i + 1] * DEG;
			double f = dp * cell_theta_cdf(a, b, t0, t1, t1);
			sum += f > 0 ? f : 0;
			ies->cell_cdf[j * (size_t)(nv - 1) + (size_t)i + 1] = sum;
		}
	}
	ies->flux = sum;
	ies->v_step = uniform_step(ies->v_deg, nv);
	if (sum > 0)
		for (size_t k = 1; k <= cells; k++)
			ies->cell_cdf[k] /= sum;
	return PZ_OK;
}

/* ---- the reader proper -------------------------------------------------------- */

static int parse(struct reader *r, const char *text, size_t len, struct pz_ies *ies)
{
	struct pz_line_cursor cur;
	pz_line_cursor_init(&cur, text, len);
	const char *line;
	size_t ll;
	size_t kw_cap = 0;
	bool first = true, tilt = false;

	/* Header: the version line, keywords, TILT= */
	while (pz_line_next(&cur, &line, &ll)) {
		int no = cur.lineno;
		const char *s = line, *e = line + ll;
		while (s < e && (*s == ' ' || *s == '\t'))
			s++;
		while (e > s && (e[-1] == ' ' || e[-1] == '\t'))
			e--;
		size_t n = (size_t)(e - s);
		r->last_line = no;
		if (first) {
			first = false;
			bool unknown;
			if (version_line(s, n, &ies->version, &unknown)) {
				if (unknown)
					pz_diag_add(r->dl, PZ_WARNING, PZ_ERR_KEYWORD, r->name, no, 1,
					            "unknown version line '%.*s', read as LM-63-2002",
					            (int)(n > 40 ? 40 : n), s);
				continue;
			}
		}
		const char *eq = s + 4;
		if (starts_with_ci(s, n, "TILT")) /* "TILT", blanks, '=' */
			while (eq < e && (*eq == ' ' || *eq == '\t'))
				eq++;
		if (starts_with_ci(s, n, "TILT") && eq < e && *eq == '=') {
			const char *v = eq + 1;
			while (v < e && (*v == ' ' || *v == '\t'))
				v++;
			size_t vn = (size_t)(e - v);
			ies->tilt_line = no;
			r->last_line = no;
			if (vn == 4 && !strncasecmp(v, "NONE", 4)) {
				tilt = true;
				break;
			}
			if (vn == 7 && !strncasecmp(v, "INCLUDE", 7))
				err_at(r, no, 1, PZ_ERR_KEYWORD, "tilt data ('TILT=INCLUDE') are not supported; "
				       "only 'TILT=NONE'");
			else
				err_at(r, no, 1, PZ_ERR_KEYWORD, "tilt file '%.*s' is not supported; only 'TILT=NONE'",
				       (int)(vn > 60 ? 60 : vn), v);
			return PZ_ERR_KEYWORD;
		}
		if (n && *s == '[') {
			int k = add_keyword(ies, &kw_cap, s, n, no);
			if (k < 0)
				return PZ_ERR_NOMEM;
		}
	}
	if (!tilt) {
		err_at(r, r->last_line, 0, PZ_ERR_SYNTAX, "no 'TILT=' line: not an IES LM-63 file");
		return PZ_ERR_SYNTAX;
	}

	/* The numbers after TILT=NONE, tokenized once (bounded by the input) */
	while (pz_line_next(&cur, &line, &ll)) {
		for (size_t i = 0; i < ll;) {
			while (i < ll && is_sep(line[i]))
				i++;
			size_t b = i;
			while (i < ll && !is_sep(line[i]))
				i++;
			if (i > b) {
				if (add_token(r, line + b, (int)(i - b), cur.lineno, (int)b + 1))
					return PZ_ERR_NOMEM;
				r->last_line = cur.lineno;
			}
		}
	}

	/* Lamps, lumens, multiplier, counts, type, units, dimensions, ballast, watts */
	static const char *const what[13] = {
		"the number of lamps", "the lumens per lamp", "the candela multiplier",
		"the number of vertical angles", "the number of horizontal angles",
		"the photometric type", "the units type", "the width", "the length", "the height",
		"the ballast factor", "the ballast-lamp photometric factor", "the input watts",
	};
	static const bool integer[13] = { 1, 0, 0, 1, 1, 1, 1, 0, 0, 0, 0, 0, 0 };
	double h[13];
	if (r->n_tok < 13) {
		err_at(r, r->last_line, 0, PZ_ERR_SYNTAX,
		       "photometric data short: expected 13 values after 'TILT=NONE', read %zu", r->n_tok);
		return PZ_ERR_SYNTAX;
	}
	for (int k = 0; k < 13; k++)
		if (!take_num(r, &h[k], integer[k], what[k]))
			return PZ_ERR_NUMBER;
	ies->n_lamps = (int)h[0];
	ies->lumens_per_lamp = h[1];
	ies->multiplier = h[2];
	ies->photometric_type = (int)h[5];
	ies->units_type = (int)h[6];
	ies->width = h[7], ies->length = h[8], ies->height = h[9];
	ies->ballast_factor = h[10];
	ies->ballast_lamp_factor = h[11];
	ies->input_watts = h[12];
	const struct token *tk = r->tok;
	if (ies->n_lamps < 1) {
		err_at(r, tk[0].line, tk[0].col, PZ_ERR_RANGE, "number of lamps '%d' is not positive", ies->n_lamps);
		return PZ_ERR_RANGE;
	}
	if (!(h[1] > 0) && h[1] != -1) {
		err_at(r, tk[1].line, tk[1].col, PZ_ERR_RANGE,
		       "lumens per lamp '%g' is neither positive nor -1 (absolute photometry)", h[1]);
		return PZ_ERR_RANGE;
	}
	if (!(h[2] > 0)) {
		err_at(r, tk[2].line, tk[2].col, PZ_ERR_RANGE, "candela multiplier '%g' is not positive", h[2]);
		return PZ_ERR_RANGE;
	}
	for (int k = 3; k <= 4; k++)
		if (h[k] < 1 || h[k] > MAX_ANGLES) {
			err_at(r, tk[k].line, tk[k].col, PZ_ERR_RANGE, "%s '%g' is not between 1 and %d",
			       k == 3 ? "number of vertical angles" : "number of horizontal angles", h[k],
			       MAX_ANGLES);
			return PZ_ERR_RANGE;
		}
	ies->n_v = (int)h[3];
	ies->n_h = (int)h[4];
	if ((double)ies->n_v * ies->n_h > MAX_VALUES) {
		err_at(r, tk[3].line, tk[3].col, PZ_ERR_RANGE, "candela table of %d by %d values is too large",
		       ies->n_v, ies->n_h);
		return PZ_ERR_RANGE;
	}
	if (ies->photometric_type == 2 || ies->photometric_type == 3) {
		err_at(r, tk[5].line, tk[5].col, PZ_ERR_RANGE,
		       "photometric type %d (type %s) is not supported; only type C (1)",
		       ies->photometric_type, ies->photometric_type == 2 ? "B" : "A");
		return PZ_ERR_RANGE;
	}
	if (ies->photometric_type != 1) {
		err_at(r, tk[5].line, tk[5].col, PZ_ERR_RANGE,
		       "photometric type '%d' is not 1 (C), 2 (B) or 3 (A)", ies->photometric_type);
		return PZ_ERR_RANGE;
	}
	if (ies->units_type != 1 && ies->units_type != 2) {
		err_at(r, tk[6].line, tk[6].col, PZ_ERR_RANGE, "units type '%d' is not 1 (feet) or 2 (metres)",
		       ies->units_type);
		return PZ_ERR_RANGE;
	}
	if (!(h[10] > 0) || !(h[11] > 0)) {
		int k = h[10] > 0 ? 11 : 10;
		err_at(r, tk[k].line, tk[k].col, PZ_ERR_RANGE, "%s '%g' is not positive",
		       k == 10 ? "ballast factor"
		       : ies->version >= PZ_IES_2019 ? "file generation type"
		       : ies->version == PZ_IES_2002 ? "future use value"
		                                     : "ballast-lamp photometric factor", h[k]);
		return PZ_ERR_RANGE;
	}
	/* the second value of that line is a factor only up to LM-63-1995 */
	ies->scale = ies->multiplier * ies->ballast_factor *
	             (ies->version <= PZ_IES_1995 ? ies->ballast_lamp_factor : 1.0);

	/* The angles */
	int rc;
	size_t nv = (size_t)ies->n_v, nh = (size_t)ies->n_h;
	if ((rc = enough(r, nv, "vertical angles")) != PZ_OK)
		return rc;
	ies->v_deg = pz_malloc(nv * sizeof *ies->v_deg);
	if (!ies->v_deg)
		return PZ_ERR_NOMEM;
	size_t v_first = r->next;
	if ((rc = take_list(r, ies->v_deg, nv, "vertical angles", "a vertical angle")) != PZ_OK)
		return rc;
	for (size_t i = 0; i < nv; i++) {
		const struct token *t = &r->tok[v_first + i];
		if (ies->v_deg[i] < -ANGLE_EPS || ies->v_deg[i] > 180 + ANGLE_EPS) {
			err_at(r, t->line, t->col, PZ_ERR_RANGE, "vertical angle '%g' is outside 0 to 180",
			       ies->v_deg[i]);
			return PZ_ERR_RANGE;
		}
		ies->v_deg[i] = fmin(fmax(ies->v_deg[i], 0), 180);
		if (i && !(ies->v_deg[i] > ies->v_deg[i - 1])) {
			err_at(r, t->line, t->col, PZ_ERR_RANGE,
			       "vertical angle '%g' does not increase from '%g'", ies->v_deg[i], ies->v_deg[i - 1]);
			return PZ_ERR_RANGE;
		}
	}
	if ((rc = enough(r, nh, "horizontal angles")) != PZ_OK)
		return rc;
	ies->h_deg = pz_malloc(nh * sizeof *ies->h_deg);
	if (!ies->h_deg)
		return PZ_ERR_NOMEM;
	size_t h_first = r->next;
	if ((rc = take_list(r, ies->h_deg, nh, "horizontal angles", "a horizontal angle")) != PZ_OK)
		return rc;
	for (size_t i = 0; i < nh; i++) {
		const struct token *t = &r->tok[h_first + i];
		if (ies->h_deg[i] < -ANGLE_EPS || ies->h_deg[i] > 360 + ANGLE_EPS) {
			err_at(r, t->line, t->col, PZ_ERR_RANGE, "horizontal angle '%g' is outside 0 to 360",
			       ies->h_deg[i]);
			return PZ_ERR_RANGE;
		}
		if (i && !(ies->h_deg[i] > ies->h_deg[i - 1])) {
			err_at(r, t->line, t->col, PZ_ERR_RANGE,
			       "horizontal angle '%g' does not increase from '%g'", ies->h_deg[i], ies->h_deg[i - 1]);
			return PZ_ERR_RANGE;
		}
	}
	int sym = find_symmetry(ies->h_deg, ies->n_h);
	if (sym < 0) {
		const struct token *t = &r->tok[h_first];
		err_at(r, t->line, t->col, PZ_ERR_RANGE,
		       "horizontal angles '%g' to '%g' are none of the type C layouts "
		       "(0; 0 to 90; 0 to 180; 90 to 270; 0 to 360)", ies->h_deg[0], ies->h_deg[nh - 1]);
		return PZ_ERR_RANGE;
	}
	ies->symmetry = (enum pz_ies_symmetry)sym;

	/* The candela table */
	if ((rc = enough(r, nv * nh, "candela table")) != PZ_OK)
		return rc;
	ies->cd = pz_malloc(nv * nh * sizeof *ies->cd);
	if (!ies->cd)
		return PZ_ERR_NOMEM;
	size_t c_first = r->next;
	if ((rc = take_list(r, ies->cd, nv * nh, "candela table", "a candela value")) != PZ_OK)
		return rc;
	size_t n_neg = 0, first_neg = 0;
	for (size_t i = 0; i < nv * nh; i++)
		if (ies->cd[i] < 0) {
			if (!n_neg++)
				first_neg = i;
			ies->cd[i] = 0;
		}
	if (n_neg) {
		const struct token *t = &r->tok[c_first + first_neg];
		pz_diag_add(r->dl, PZ_WARNING, PZ_ERR_RANGE, r->name, t->line, t->col,
		            "%zu negative candela values read as 0", n_neg);
	}
	const struct token *extra = peek(r, 0);
	if (extra)
		pz_diag_add(r->dl, PZ_WARNING, PZ_ERR_SYNTAX, r->name, extra->line, extra->col,
		            "%zu values after the candela table ignored", r->n_tok - r->next);

	rc = build(ies);
	if (rc != PZ_OK)
		return rc;
	if (!(ies->flux > 0) || !isfinite(ies->flux)) {
		const struct token *t = &r->tok[c_first];
		err_at(r, t->line, t->col, PZ_ERR_RANGE,
		       isfinite(ies->flux) ? "the candela table emits no light (all zero, or one vertical angle)"
		                           : "the candela table's flux overflows");
		return PZ_ERR_RANGE;
	}
	return PZ_OK;
}

void pz_ies_free(struct pz_ies *ies)
{
	if (!ies)
		return;
	for (int i = 0; i < ies->n_kw; i++) {
		pz_free(ies->kw[i].key);
		pz_free(ies->kw[i].value);
	}
	pz_free(ies->kw);
	pz_free(ies->v_deg);
	pz_free(ies->h_deg);
	pz_free(ies->cd);
	pz_free(ies->p_deg);
	pz_free(ies->grid);
	pz_free(ies->cell_cdf);
	pz_free(ies);
}

int pz_ies_read_buffer(const char *name, const char *buf, size_t len, struct pz_ies **out,
                       struct pz_diag_list *dl)
{
	*out = NULL;
	if (!name)
		name = "<memory>";
	if (len == 0) {
		pz_diag_add(dl, PZ_ERROR, PZ_ERR_EMPTY, name, 0, 0, "empty file");
		return PZ_ERR_EMPTY;
	}
	struct pz_text text;
	if (pz_text_decode((const unsigned char *)buf, len, &text)) {
		pz_diag_add(dl, PZ_ERROR, PZ_ERR_NOMEM, name, 0, 0, "out of memory");
		return PZ_ERR_NOMEM;
	}
	struct pz_ies *ies = pz_calloc(1, sizeof *ies);
	struct reader r = { .name = name, .dl = dl };
	int rc = ies ? parse(&r, text.buf, text.len, ies) : PZ_ERR_NOMEM;
	if (rc == PZ_ERR_NOMEM)
		pz_diag_add(dl, PZ_ERROR, PZ_ERR_NOMEM, name, 0, 0, "out of memory");
	pz_free(r.tok);
	pz_text_release(&text);
	if (rc != PZ_OK) {
		pz_ies_free(ies);
		return rc;
	}
	*out = ies;
	return PZ_OK;
}

int pz_ies_read_file(const char *path, struct pz_ies **out, struct pz_diag_list *dl)
{
	*out = NULL;
	unsigned char *buf;
	size_t len;
	int rc = pz_file_read(path, &buf, &len, dl);
	if (rc != PZ_OK)
		return rc;
	rc = pz_ies_read_buffer(path, (const char *)buf, len, out, dl);
	pz_free(buf);
	return rc;
}

/* ---- queries ------------------------------------------------------------------------ */

/* The interval [a[k], a[k+1]] holding x (a increasing, n >= 2), clamped. */
static int interval(const double *a, int n, double x)
{
	int lo = 0, hi = n - 1;
	while (hi - lo > 1) {
		int mid = (lo + hi) / 2;
		if (a[mid] <= x)
			lo = mid;
		else
			hi = mid;
	}
	return lo;
}

/* The interval holding x as interval() finds it, in one step on a uniform
 * grid of spacing step (> 0), moved by one where rounding put it beside. */
static int interval_on(const double *a, int n, double step, double x)
{
	if (!(step > 0.0))
		return interval(a, n, x);
	double f = (x - a[0]) / step;
	int i = f > 0.0 ? (f < n - 2 ? (int)f : n - 2) : 0;
	if (i > 0 && a[i] > x)
		i--;
	else if (i < n - 2 && a[i + 1] <= x)
		i++;
	return i;
}

double pz_ies_intensity(const struct pz_ies *ies, double theta_deg, double phi_deg)
{
	int nv = ies->n_v;
	if (!(theta_deg >= ies->v_deg[0] - ANGLE_EPS) || !(theta_deg <= ies->v_deg[nv - 1] + ANGLE_EPS))
		return 0.0;
	/* a rotational table's two planes (0 and 360) are the same: no horizontal
	 * search, the second plane's weight s 0 */
	const double *g0 = ies->grid, *g1 = g0;
	double s = 0.0;
	if (ies->symmetry != PZ_IES_ROTATIONAL) {
		double p = phi_deg >= 0.0 && phi_deg < 360.0 ? phi_deg : wrap360(phi_deg);
		int j = interval(ies->p_deg, ies->n_p, p);
		s = (p - ies->p_deg[j]) / (ies->p_deg[j + 1] - ies->p_deg[j]);
		g0 = ies->grid + (size_t)j * (size_t)nv;
		g1 = g0 + nv;
	}
	if (nv == 1)
		return (1 - s) * g0[0] + s * g1[0];
	int i = interval_on(ies->v_deg, nv, ies->v_step, theta_deg);
	double t = (theta_deg - ies->v_deg[i]) / (ies->v_deg[i + 1] - ies->v_deg[i]);
	t = fmin(fmax(t, 0), 1);
	s = fmin(fmax(s, 0), 1);
	return (1 - s) * ((1 - t) * g0[i] + t * g0[i + 1]) + s * ((1 - t) * g1[i] + t * g1[i + 1]);
}

/* The angles of the direction d (|d| about 1, so sqrt cannot overflow); a
 * rotationally symmetric table has no need of phi (0). */
static void dir_angles(const struct pz_ies *ies, const double d[3], double *theta_deg,
                       double *phi_deg)
{
	/* a unit vector (the renderer's, to rounding) takes acos, a third of the
	 * time of atan2 and its square root; its error near the poles, about
	 * 1e-8 rad, is far below the table's resolution */
	double h2 = d[0] * d[0] + d[1] * d[1], r2 = h2 + d[2] * d[2];
	if (fabs(r2 - 1.0) < 1e-12)
		*theta_deg = acos(fmin(fmax(-d[2], -1.0), 1.0)) / DEG;
	else
		*theta_deg = atan2(sqrt(h2), -d[2]) / DEG;
	*phi_deg = 0.0;
	if (ies->symmetry != PZ_IES_ROTATIONAL && (d[0] != 0 || d[1] != 0)) {
		double p = atan2(d[1], d[0]) / DEG;
		*phi_deg = p < 0.0 ? p + 360.0 : p;
	}
}

double pz_ies_intensity_dir(const struct pz_ies *ies, const double dir[3])
{
	double th, ph;
	dir_angles(ies, dir, &th, &ph);
	return pz_ies_intensity(ies, th, ph);
}

double pz_ies_intensity_nadir_cos(const struct pz_ies *ies, double c)
{
	return pz_ies_intensity(ies, acos(fmin(fmax(c, -1.0), 1.0)) / DEG, 0.0);
}

double pz_ies_flux(const struct pz_ies *ies)
{
	return ies->flux;
}

double pz_ies_zone_flux(const struct pz_ies *ies, double theta0_deg, double theta1_deg)
{
	int nv = ies->n_v;
	double sum = 0;
	for (int i = 0; i + 1 < nv; i++) {
		double a0 = fmax(ies->v_deg[i], theta0_deg), a1 = fmin(ies->v_deg[i + 1], theta1_deg);
		if (!(a1 > a0))
			continue;
		double t0 = ies->v_deg[i] * DEG, t1 = ies->v_deg[i + 1] * DEG;
		for (int j = 0; j + 1 < ies->n_p; j++) {
			double dp = (ies->p_deg[j + 1] - ies->p_deg[j]) * DEG;
			const double *g0 = ies->grid + (size_t)j * (size_t)nv, *g1 = g0 + nv;
			double a = 0.5 * (g0[i] + g1[i]), b = 0.5 * (g0[i + 1] + g1[i + 1]);
			sum += dp * (cell_theta_cdf(a, b, t0, t1, a1 * DEG) - cell_theta_cdf(a, b, t0, t1, a0 * DEG));
		}
	}
	return sum;
}

void pz_ies_peak(const struct pz_ies *ies, double *cd, double *theta_deg, double *phi_deg)
{
	double best = -1;
	int bv = 0, bh = 0;
	for (int h = 0; h < ies->n_h; h++)
		for (int v = 0; v < ies->n_v; v++)
			if (ies->cd[(size_t)h * (size_t)ies->n_v + (size_t)v] > best) {
				best = ies->cd[(size_t)h * (size_t)ies->n_v + (size_t)v];
				bv = v;
				bh = h;
			}
	if (cd) *cd = best * ies->scale;
	if (theta_deg) *theta_deg = ies->v_deg[bv];
	if (phi_deg) *phi_deg = ies->h_deg[bh];
}

/*
** The plane curve through the axis: gamma in [-180, 180], I(gamma) =
** I(gamma, phi) for gamma >= 0 and I(-gamma, phi + 180) below. Along a fixed
** phi the interpolant is linear in theta between the vertical angles, so the
** curve is exactly the polyline through these points (with a jump to 0 where
** the table's vertical range ends).
*/
struct pt {
	double g, i;
};

static size_t plane_curve(const struct pz_ies *ies, double phi, struct pt *out)
{
	size_t n = 0;
	const double *v = ies->v_deg;
	int nv = ies->n_v;
	double v0 = v[0], v1 = v[nv - 1];
	/* the phi + 180 side, from -180 up to 0 */
	if (v1 < 180) {
		out[n++] = (struct pt){ -180, 0 };
		out[n++] = (struct pt){ -v1, 0 };
	}
	for (int k = nv - 1; k >= 0; k--)
		out[n++] = (struct pt){ -v[k], pz_ies_intensity(ies, v[k], phi + 180) };
	if (v0 > 0) {
		out[n++] = (struct pt){ -v0, 0 };
		out[n++] = (struct pt){ v0, 0 };
	}
	for (int k = 0; k < nv; k++)
		out[n++] = (struct pt){ v[k], pz_ies_intensity(ies, v[k], phi) };
	if (v1 < 180) {
		out[n++] = (struct pt){ v1, 0 };
		out[n++] = (struct pt){ 180, 0 };
	}
	return n;
}

/* Walk from point k along dir (+1/-1) with wrap-around; the gamma where the
 * curve first falls below T, or NAN when it never does. */
static double walk(const struct pt *c, size_t n, size_t k, int dir, double T)
{
	double off = 0;
	size_t cur = k;
	for (size_t steps = 0; steps < 2 * n; steps++) {
		size_t nx;
		double noff = off;
		if (dir > 0) {
			nx = cur + 1;
			if (nx == n) {
				nx = 0;
				noff += 360;
			}
		} else {
			if (cur == 0) {
				nx = n - 1;
				noff -= 360;
			} else {
				nx = cur - 1;
			}
		}
		double g0 = c[cur].g + off, g1 = c[nx].g + noff;
		if (c[nx].i < T) {
			double i0 = c[cur].i, i1 = c[nx].i;
			double f = i0 > i1 ? (i0 - T) / (i0 - i1) : 0;
			return g0 + f * (g1 - g0);
		}
		cur = nx;
		off = noff;
	}
	return NAN;
}

double pz_ies_spread(const struct pz_ies *ies, double phi_deg, double fraction, double *lo_deg,
                     double *hi_deg)
{
	size_t cap = 2 * (size_t)ies->n_v + 8;
	struct pt *c = pz_malloc(cap * sizeof *c);
	if (lo_deg) *lo_deg = 0;
	if (hi_deg) *hi_deg = 0;
	if (!c)
		return NAN;
	size_t n = plane_curve(ies, phi_deg, c);
	size_t k = 0;
	for (size_t i = 1; i < n; i++)
		if (c[i].i > c[k].i)
			k = i;
	double M = c[k].i, result;
	if (!(M > 0)) {
		result = 0;
	} else {
		double T = fraction * M;
		double hi = walk(c, n, k, +1, T), lo = walk(c, n, k, -1, T);
		if (isnan(hi) || isnan(lo)) {
			result = 360;
			lo = -180, hi = 180;
		} else {
			result = fmin(hi - lo, 360);
		}
		if (lo_deg) *lo_deg = lo;
		if (hi_deg) *hi_deg = hi;
	}
	pz_free(c);
	return result;
}

void pz_ies_sample(const struct pz_ies *ies, const double u[2], double dir[3], double *pdf_sr)
{
	int nv = ies->n_v;
	size_t cells = (size_t)(ies->n_p - 1) * (size_t)(nv - 1);
	double u0 = fmin(fmax(u[0], 0), 1 - 1e-16), u1 = fmin(fmax(u[1], 0), 1);
	/* The cell: the first with cdf[k + 1] > u0 (zero-flux cells are never taken) */
	size_t lo = 0, hi = cells;
	while (hi - lo > 1) {
		size_t mid = (lo + hi) / 2;
		if (ies->cell_cdf[mid] <= u0)
			lo = mid;
		else
			hi = mid;
	}
	while (lo > 0 && !(ies->cell_cdf[lo + 1] > ies->cell_cdf[lo])) /* u0 at 1, rounding */
		lo--;
	size_t j = lo / (size_t)(nv - 1), i = lo % (size_t)(nv - 1);
	double w = ies->cell_cdf[lo + 1] - ies->cell_cdf[lo];
	double ur = w > 0 ? fmin(fmax((u0 - ies->cell_cdf[lo]) / w, 0), 1) : 0.5;
	const double *g0 = ies->grid + j * (size_t)nv, *g1 = g0 + nv;
	double a = 0.5 * (g0[i] + g1[i]), b = 0.5 * (g0[i + 1] + g1[i + 1]);
	double t0 = ies->v_deg[i] * DEG, t1 = ies->v_deg[i + 1] * DEG, h = t1 - t0;

	/* Theta: F(theta) = ur F(t1), Newton safeguarded by bisection */
	double target = ur * cell_theta_cdf(a, b, t0, t1, t1);
	double x = t0 + ur * h, xl = t0, xh = t1;
	for (int it = 0; it < 60; it++) {
		double F = cell_theta_cdf(a, b, t0, t1, x) - target;
		if (F > 0) xh = x; else xl = x;
		double t = (x - t0) / h;
		double f = ((1 - t) * a + t * b) * sin(x);
		double nxt = f > 0 ? x - F / f : 0.5 * (xl + xh);
		if (!(nxt > xl && nxt < xh))
			nxt = 0.5 * (xl + xh);
		if (fabs(nxt - x) <= 1e-14 * (1 + fabs(x)) || xh - xl <= 1e-15) {
			x = nxt;
			break;
		}
		x = nxt;
	}
	double theta = x;

	/* Phi: linear density between the cell's two planes at this theta */
	double t = (theta - t0) / h;
	double c0 = (1 - t) * g0[i] + t * g0[i + 1], c1 = (1 - t) * g1[i] + t * g1[i + 1];
	double den = c0 + sqrt(fmax(c0 * c0 + u1 * (c1 * c1 - c0 * c0), 0));
	double s = den > 0 ? u1 * (c0 + c1) / den : u1;
	s = fmin(fmax(s, 0), 1);
	double phi = (ies->p_deg[j] + s * (ies->p_deg[j + 1] - ies->p_deg[j])) * DEG;

	double st = sin(theta);
	dir[0] = st * cos(phi);
	dir[1] = st * sin(phi);
	dir[2] = -cos(theta);
	if (pdf_sr)
		*pdf_sr = pz_ies_intensity(ies, theta / DEG, phi / DEG) / ies->flux;
}

double pz_ies_pdf(const struct pz_ies *ies, const double dir[3])
{
	return pz_ies_intensity_dir(ies, dir) / ies->flux;
}

const char *pz_ies_version_name(enum pz_ies_version v)
{
	switch (v) {
	case PZ_IES_1986: return "LM-63-1986";
	case PZ_IES_1991: return "LM-63-1991";
	case PZ_IES_1995: return "LM-63-1995";
	case PZ_IES_2002: return "LM-63-2002";
	case PZ_IES_2019: return "LM-63-2019";
	}
	return "?";
}

const char *pz_ies_symmetry_name(enum pz_ies_symmetry s)
{
	switch (s) {
	case PZ_IES_ROTATIONAL: return "rotational (one plane)";
	case PZ_IES_QUADRANT: return "quadrant (0-90)";
	case PZ_IES_BILATERAL: return "bilateral (0-180)";
	case PZ_IES_BILATERAL_90: return "bilateral about C90-C270 (90-270)";
	case PZ_IES_FULL: return "none (0-360)";
	}
	return "?";
}
