/*
** What the scene commands (render, receivers) share: opening a scene file
** (its meshes, the lens it names, its materials' catalogue glasses) and
** their --time option.
*/
#include "cli.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io/scene.h"
#include "lens/lens.h"

int cli_open_scene(const char *cmd, const struct cli_lens_opts *o, bool with_lens,
                   struct pz_scene **sp, struct pz_lens **lensp)
{
	*sp = NULL;
	if (lensp)
		*lensp = NULL;
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	struct pz_scene *s = NULL;
	int rc = pz_scene_read_file(o->path, &s, &dl);
	if (rc == PZ_OK)
		rc = pz_scene_load_assets(s, &dl);
	if (rc != PZ_OK || dl.n_errors) {
		cli_print_diags(&dl);
		pz_diag_list_release(&dl);
		pz_scene_free(s);
		return rc == PZ_ERR_IO || rc == PZ_ERR_NOMEM ? EXIT_SYSTEM : EXIT_INPUT;
	}
	if (!o->quiet)
		cli_print_diags(&dl);
	pz_diag_list_release(&dl);
	struct pz_lens *lens = NULL;
	if (with_lens && s->camera.zmx_path) {
		struct cli_lens_opts lo = *o;
		lo.path = s->camera.zmx_path;
		int st;
		lens = cli_open_lens(cmd, &lo, NULL, &st);
		if (!lens) {
			pz_scene_free(s);
			return st;
		}
	}
	/* the scene's catalogue glasses, in the lens's GCAT order first */
	bool any_glass = false;
	for (size_t i = 0; i < s->n_materials; i++)
		any_glass = any_glass || s->materials[i].glass;
	if (any_glass) {
		int gst;
		const struct pz_glass_library *lib = cli_glass_library(o, &gst);
		pz_diag_list_init(&dl);
		if (pz_scene_resolve_glass(s, lib, lens ? (const char (*)[40])lens->gcat : NULL,
		                           lens ? lens->n_gcat : 0, &dl) > 0 || gst != EXIT_OK) {
			cli_print_diags(&dl);
			pz_diag_list_release(&dl);
			if (lens)
				pz_lens_free(lens);
			pz_scene_free(s);
			return gst != EXIT_OK ? gst : EXIT_INPUT;
		}
		pz_diag_list_release(&dl);
	}
	*sp = s;
	if (lensp)
		*lensp = lens;
	return EXIT_OK;
}

int cli_seconds_option(const char *cmd, int argc, char **argv, int *i, double *s)
{
	const char *opt = argv[*i], *v = cli_value(cmd, argc, argv, i, "a number");
	if (!v || !cli_parse_double(cmd, opt, v, s))
		return EXIT_USAGE;
	if (!(*s > 0.0)) {
		cli_error(cmd, "option '%s' must be a positive number of seconds, not '%s'", opt, v);
		return EXIT_USAGE;
	}
	return EXIT_OK;
}
