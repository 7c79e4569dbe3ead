/*
** Helpers shared by the subcommands: diagnostics printing, the command line,
** lens loading with glass catalogue directories, number options, exit
** statuses, JSON output, man pages.
*/
#include "cli.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/num.h"
#include "seq/aim.h"
#include "lens/glass.h"
#include "lens/zmx.h"

const char *cli_progname = "petzval";

void cli_print_diags(const struct pz_diag_list *dl)
{
	char line[600];
	for (size_t i = 0; i < dl->n; i++) {
		pz_diag_format(&dl->v[i], line, sizeof line);
		fprintf(stderr, "%s\n", line);
	}
	if (dl->n_dropped)
		fprintf(stderr, "%s: %zu more messages not shown\n", cli_progname, dl->n_dropped);
}

int cli_exit_status(int st)
{
	switch (st) {
	case PZ_OK: return EXIT_OK;
	case PZ_ERR_IO: case PZ_ERR_NOMEM: return EXIT_SYSTEM;
	/* the command line is checked here, in src/cli: a library call's bad
	 * argument is about the lens it was given (too few surfaces, no off-axis
	 * field), an input error like any other */
	default: return EXIT_INPUT;
	}
}

void cli_error(const char *cmd, const char *fmt, ...)
{
	va_list ap;
	fprintf(stderr, "%s %s: ", cli_progname, cmd);
	va_start(ap, fmt);
	vfprintf(stderr, fmt, ap);
	va_end(ap);
	fputc('\n', stderr);
}

bool cli_parse_double(const char *cmd, const char *opt, const char *s, double *out)
{
	if (s && pz_parse_double(s, strlen(s), true, out) == PZ_NUM_OK)
		return true;
	cli_error(cmd, "option '%s' needs a number, not '%s'", opt, s ? s : "");
	return false;
}

bool cli_parse_int(const char *cmd, const char *opt, const char *s, int *out)
{
	long v;
	if (s && pz_parse_int(s, strlen(s), &v) == PZ_NUM_OK && v >= INT_MIN && v <= INT_MAX) {
		*out = (int)v;
		return true;
	}
	cli_error(cmd, "option '%s' needs a whole number, not '%s'", opt, s ? s : "");
	return false;
}

int cli_lens_option(const char *cmd, int argc, char **argv, int *i, struct cli_lens_opts *o)
{
	const char *a = argv[*i];
	if (!strcmp(a, "--json")) {
		o->json = true;
		return 1;
	}
	if (!strcmp(a, "--quiet") || !strcmp(a, "-q")) {
		o->quiet = true;
		return 1;
	}
	if (!strcmp(a, "--verbose") || !strcmp(a, "-v")) {
		o->verbose = true;
		return 1;
	}
	if (!strcmp(a, "--aim")) {
		const char *v = cli_value(cmd, argc, argv, i, "a value");
		if (!v)
			return -1;
		if (strcmp(v, "off") && strcmp(v, "paraxial") && strcmp(v, "real") && strcmp(v, "lens")) {
			cli_error(cmd, "option '--aim' takes 'off', 'paraxial', 'real' or 'lens', not '%s'",
			          v);
			return -1;
		}
		o->aim = v;
		return 1;
	}
	if (!strcmp(a, "--config") || !strcmp(a, "--glass-dir")) {
		const char *v = cli_value(cmd, argc, argv, i, "a value");
		if (!v)
			return -1;
		if (!strcmp(a, "--config"))
			return cli_parse_int(cmd, a, v, &o->config) ? 1 : -1;
		if (o->n_glass_dirs >= 16) {
			cli_error(cmd, "at most 16 '--glass-dir' options");
			return -1;
		}
		o->glass_dirs[o->n_glass_dirs++] = v;
		return 1;
	}
	return 0;
}

const char *cli_value(const char *cmd, int argc, char **argv, int *i, const char *what)
{
	if (*i + 1 >= argc) {
		cli_error(cmd, "option '%s' needs %s", argv[*i], what);
		return NULL;
	}
	return argv[++*i];
}

int cli_arg(const char *cmd, int argc, char **argv, int *i, struct cli_lens_opts *o,
            void (*help)(FILE *))
{
	const char *a = argv[*i];
	if (!strcmp(a, "--")) {
		/* the end of the options: what follows is the lens file, even "-x" */
		for (++*i; *i < argc; ++*i) {
			if (o->path) {
				cli_error(cmd, "one lens file at a time ('%s' and '%s')", o->path, argv[*i]);
				return EXIT_USAGE;
			}
			o->path = argv[*i];
		}
		return CLI_NEXT;
	}
	int taken = cli_lens_option(cmd, argc, argv, i, o);
	if (taken)
		return taken < 0 ? EXIT_USAGE : CLI_NEXT;
	if (help && (!strcmp(a, "--help") || !strcmp(a, "-h"))) {
		help(stdout);
		return EXIT_OK;
	}
	if (a[0] == '-' && a[1]) {
		cli_error(cmd, "unknown option '%s'", a);
		if (help)
			help(stderr);
		return EXIT_USAGE;
	}
	if (o->path) {
		cli_error(cmd, "one lens file at a time ('%s' and '%s')", o->path, a);
		return EXIT_USAGE;
	}
	o->path = a;
	return CLI_NEXT;
}

int cli_aim_mode(const struct cli_lens_opts *o)
{
	if (o->aim && !strcmp(o->aim, "off"))
		return PZ_AIM_OFF;
	if (o->aim && !strcmp(o->aim, "paraxial"))
		return PZ_AIM_PARAXIAL;
	if (o->aim && !strcmp(o->aim, "real"))
		return PZ_AIM_REAL;
	return PZ_AIM_DEFAULT;
}

const char *cli_aim_name(const struct cli_lens_opts *o, const struct pz_lens *lens)
{
	int m = cli_aim_mode(o);
	if (m == PZ_AIM_DEFAULT)
		m = lens->ray_aim;
	if (m == PZ_AIM_REAL)
		return "real (chief ray through the stop centre, rim on the stop rim; stop radius from "
		       "the real axial marginal ray)";
	if (m == PZ_AIM_PARAXIAL)
		return "paraxial (chief ray through the stop centre, rim on the stop rim; stop radius "
		       "from the paraxial marginal ray)";
	return "off (paraxial entrance pupil at the primary wavelength)";
}

int cli_shipped_file(const char *rel, char *out, size_t size)
{
	char exe[PATH_MAX];
	ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
	if (n <= 0)
		return -1;
	exe[n] = 0;
	char *slash = strrchr(exe, '/');
	if (!slash)
		return -1;
	*slash = 0;
	/* build tree: <exe>/../<rel> (build/petzval); installed: <exe>/../share/petzval/<rel>;
	 * the sanitizer build tree: <exe>/../../<rel> (build/san/petzval); last, the
	 * source tree the binary was built from (a build directory anywhere, BUILD=) */
	static const char *const base[] = { "/..", "/../share/petzval", "/../.." };
	for (size_t k = 0; k <= sizeof base / sizeof base[0]; k++) {
		char path[PATH_MAX + 256];
		if (k < sizeof base / sizeof base[0])
			snprintf(path, sizeof path, "%s%s/%s", exe, base[k], rel);
#ifdef PZ_SOURCE_DIR
		else
			snprintf(path, sizeof path, "%s/%s", PZ_SOURCE_DIR, rel);
#else
		else
			break;
#endif
		if (access(path, R_OK) == 0 && realpath(path, out) && strlen(out) < size)
			return 0;
	}
	return -1;
}

static int add_shipped_catalogs(struct pz_glass_library *lib, struct pz_diag_list *dl)
{
	char dir[PATH_MAX];
	if (cli_shipped_file("prescriptions/catalogs", dir, sizeof dir))
		return -1;
	return pz_glass_library_add_dir(lib, dir, dl);
}

static struct pz_glass_library *load_glass_library(const struct cli_lens_opts *o,
                                                   struct pz_diag_list *dl)
{
	struct pz_glass_library *lib = pz_glass_library_new();
	if (!lib)
		return NULL;
	for (int i = 0; i < o->n_glass_dirs; i++)
		pz_glass_library_add_dir(lib, o->glass_dirs[i], dl);
	const char *env = getenv("PETZVAL_GLASS_PATH");
	if (env && *env) {
		char *copy = strdup(env), *save = NULL;
		for (char *d = copy ? strtok_r(copy, ":", &save) : NULL; d; d = strtok_r(NULL, ":", &save))
			pz_glass_library_add_dir(lib, d, dl);
		free(copy);
	}
	add_shipped_catalogs(lib, dl);
	return lib;
}

/* One library per process: commands load one lens, the corpus run many. */
static struct pz_glass_library *glass_lib;

static void free_glass_lib(void)
{
	pz_glass_library_free(glass_lib);
	glass_lib = NULL;
}

/* The status of the glass catalogues' own errors, for every lens of the process. */
static int glass_status = EXIT_OK;

/* GCAT names a catalogue that none of the directories has: a warning, since
 * the glasses are then looked up in the other catalogues. */
static void warn_missing_catalogs(const struct pz_lens *lens, struct pz_glass_library *lib,
                                  struct pz_diag_list *dl)
{
	for (int i = 0; i < lens->n_gcat; i++)
		if (!pz_glass_library_find_catalog(lib, lens->gcat[i]))
			pz_diag_add(dl, PZ_WARNING, PZ_ERR_CATALOG, lens->source, 0, 0,
			            "catalogue '%s' named by 'GCAT' is in none of the glass directories",
			            lens->gcat[i]);
}

struct pz_glass_library *cli_glass_library(const struct cli_lens_opts *o, int *status)
{
	if (!glass_lib) {
		/* the catalogues' own notes and warnings are about vendor data, not
		 * about this lens: show their errors only, unless asked */
		struct pz_diag_list cat;
		pz_diag_list_init(&cat);
		glass_lib = load_glass_library(o, &cat);
		atexit(free_glass_lib);
		for (size_t k = 0; k < cat.n; k++)
			if (cat.v[k].level == PZ_ERROR || o->verbose) {
				char line[600];
				pz_diag_format(&cat.v[k], line, sizeof line);
				fprintf(stderr, "%s\n", line);
			}
		/* an error printed is a failed run: a catalogue directory that
		 * cannot be read (3), a catalogue with bad data (1) */
		const struct pz_diag *ce = pz_diag_first_error(&cat);
		if (ce)
			glass_status = ce->code == PZ_ERR_IO || ce->code == PZ_ERR_NOMEM
			               ? EXIT_SYSTEM : EXIT_INPUT;
		pz_diag_list_release(&cat);
	}
	if (status)
		*status = glass_status;
	return glass_lib;
}

struct pz_lens *cli_load_lens(const char *cmd, const struct cli_lens_opts *o, int *status)
{
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	struct pz_zmx_options zo = { .config = o->config };
	struct pz_lens *lens = NULL;
	int rc = pz_zmx_read_file(o->path, &zo, &lens, &dl);
	if (rc == PZ_OK) {
		cli_glass_library(o, NULL);
		if (rc == PZ_OK)
			warn_missing_catalogs(lens, glass_lib, &dl);
		if (pz_lens_resolve_media(lens, glass_lib, &dl) > 0)
			rc = PZ_ERR_GLASS;
	}
	cli_finish_diags(o, &dl);
	*status = cli_exit_status(rc);
	if (*status == EXIT_OK)
		*status = glass_status;
	if (rc != PZ_OK && rc != PZ_ERR_GLASS) {
		pz_lens_free(lens);
		return NULL;
	}
	(void)cmd;
	return lens;
}

struct pz_lens *cli_open_lens(const char *cmd, const struct cli_lens_opts *o,
                              void (*help)(FILE *), int *status)
{
	if (!o->path) {
		help(stderr);
		*status = EXIT_USAGE;
		return NULL;
	}
	struct pz_lens *lens = cli_load_lens(cmd, o, status);
	if (lens && *status != EXIT_OK) {
		pz_lens_free(lens);
		lens = NULL;
	}
	return lens;
}

int cli_input_status(int st)
{
	return cli_exit_status(st);
}

int cli_failure_status(const struct pz_diag_list *dl)
{
	const struct pz_diag *e = pz_diag_first_error(dl);
	return e ? cli_input_status((int)e->code) : EXIT_INPUT;
}

void cli_finish_diags(const struct cli_lens_opts *o, struct pz_diag_list *dl)
{
	if (!o->quiet || dl->n_errors)
		cli_print_diags(dl);
	pz_diag_list_release(dl);
}

void cli_json_num(cJSON *o, const char *key, double v)
{
	if (isfinite(v))
		cJSON_AddNumberToObject(o, key, v);
	else
		cJSON_AddNullToObject(o, key);
}

const char *cli_unit_name(enum pz_unit u)
{
	switch (u) {
	case PZ_UNIT_CM: return "cm";
	case PZ_UNIT_IN: return "in";
	case PZ_UNIT_M: return "m";
	default: return "mm";
	}
}

void cli_print_json(cJSON *j)
{
	char *s = j ? cJSON_Print(j) : NULL;
	if (s)
		printf("%s\n", s);
	free(s);
	cJSON_Delete(j);
}

int cli_show_manual(const char *page)
{
	char cmd[2 * PATH_MAX + 256];
	fflush(stdout);   /* man(1) writes to the same descriptor */
	/* prefer the page beside the binary (build tree), then the installed one */
	char exe[PATH_MAX];
	ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
	if (n > 0) {
		exe[n] = 0;
		char *slash = strrchr(exe, '/');
		if (slash) {
			*slash = 0;
			for (int k = 0; k < 4; k++) {
				/* build tree (man/), then installed (share/man/manN/); sections 1, 5 */
				int sect = k % 2 ? 5 : 1;
				char path[PATH_MAX + 64];
				char rel[256], found[PATH_MAX];
				snprintf(rel, sizeof rel, "man/%s.%d", page, sect);
				/* the source tree's man/ wherever the build directory is */
				if (k < 2 && cli_shipped_file(rel, found, sizeof found) == 0)
					snprintf(path, sizeof path, "%s", found);
				else if (k < 2)
					snprintf(path, sizeof path, "%s/../man/%s.%d", exe, page, sect);
				else
					snprintf(path, sizeof path, "%s/../share/man/man%d/%s.%d", exe, sect,
					         page, sect);
				if (access(path, R_OK) == 0) {
					/* mandoc is a dependency; man(1) may not be installed */
					snprintf(cmd, sizeof cmd, "mandoc -a '%s' 2>/dev/null || man -l '%s'",
					         path, path);
					if (!strchr(path, '\'') && system(cmd) == 0)
						return EXIT_OK;
				}
			}
		}
	}
	snprintf(cmd, sizeof cmd, "man %s", page);
	if (system(cmd) == 0)
		return EXIT_OK;
	fprintf(stderr, "%s: no manual page '%s' found; try '%s --help'\n", cli_progname, page,
	        cli_progname);
	return EXIT_SYSTEM;
}

void cli_field_text(const struct pz_lens *L, int fi, char *buf, size_t n)
{
	const struct pz_field *f = &L->fields[fi];
	const char *u = L->field_type == PZ_FIELD_ANGLE ? " deg" : "";
	if (f->x == 0.0)
		snprintf(buf, n, "%g%s", f->y, u);
	else
		snprintf(buf, n, "(%g, %g)%s", f->x, f->y, u);
}

double cli_clean(double v)
{
	return fabs(v) < 5e-7 ? 0.0 : v;
}
