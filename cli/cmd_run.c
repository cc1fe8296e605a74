/*
** cmd_run.c -- `shiftlab run SCENARIO` (simulate every case into a run
** directory) and `shiftlab check SCENARIO | --keys` (validate only).
*/
#include <stdio.h>
#include <stdlib.h>

#include <string.h>

#include "cli.h"
#include "junit.h"
#include "limitcheck.h"
#include "lazy.h"
#include "netrun.h"
#include "run.h"
#include "scenario.h"
#include "study.h"

/* Does s have a section the drawing module validates (fig, anim: [figure.*],
** [animation]; lim: [limits])? The module is loaded only then. */
static int has_section(const scenario *s, int fig, int anim, int lim)
{
    for (int i = 0; i < s->nkv; i++) {
        const char *sec = s->kv[i].section;
        if ((fig && strncmp(sec, "figure.", 7) == 0) || (anim && strcmp(sec, "animation") == 0) ||
            (lim && strcmp(sec, "limits") == 0))
            return 1;
    }
    return 0;
}

int cli_run(cli_args *a)
{
    if (cli_format_sets(a) != 0) return SL_EXIT_INPUT;
    sl_err e = {0};
    scenario *s = sc_load(a->pos[0], a->sets, a->nsets, &e);
    if (!s) {
        fprintf(stderr, "shiftlab: %s\n", e.msg);
        return SL_EXIT_INPUT;
    }
    if (study_present(s) || a->shard_n || a->resume) {
        sc_free(&s);
        return cli_study_run(a);
    }
    const char *out = a->out ? a->out : "out/run";
    if (cli_check_outdir(out) != 0) {
        sc_free(&s);
        return SL_EXIT_INPUT;
    }
    if (lim_eval(s, NULL, NULL, NULL, &e) < 0) {
        fprintf(stderr, "shiftlab: %s\n", e.msg);
        sc_free(&s);
        return SL_EXIT_INPUT;
    }
    run_case_result *res = sl_calloc((size_t)s->ncases, sizeof *res);
    run_opts o = {out, a->jobs, a->quiet, a->cmdline, 0};
    int code = run_scenario(s, &o, res, &e);
    if (code != SL_EXIT_OK) {
        fprintf(stderr, "shiftlab: %s\n", e.msg);
    } else if (!a->quiet) {
        fprintf(stderr, "shiftlab: %d case(s) written to %s\n", s->ncases, out);
    }
    /* declared limits: a text summary, JUnit XML, exit 1 when one fails */
    lim_check *L = NULL;
    int nl = 0, nfail = lim_eval(s, res, &L, &nl, &e);
    if (nfail < 0) nfail = 0;
    if (!a->quiet || nfail > 0) {
        fputs("shiftlab: ", stderr);
        lim_print_summary(stderr, s, res, L, nl);
    }
    if (a->junit) {
        junit *j = junit_new("shiftlab run");
        lim_junit(j, s, res, L, nl);
        sl_err je = {0};
        if (junit_write(j, a->junit, &je) != 0) {
            fprintf(stderr, "shiftlab: --junit: %s\n", je.msg);
            if (code == SL_EXIT_OK) code = SL_EXIT_INPUT;
        }
        junit_free(&j);
    }
    if (nfail > 0 && code == SL_EXIT_OK) {
        fprintf(stderr, "shiftlab: %d limit check(s) failed\n", nfail);
        code = SL_EXIT_DIFF;
    }
    free(L);
    free(res);
    sc_free(&s);
    return code;
}

int cli_check(cli_args *a)
{
    sl_buf b = {0};
    if (a->keys) {
        sc_doc(&b);
        void *f = lazy_render_sym("anim_doc"); /* [animation], kept with its parser */
        void (*doc)(sl_buf *) = NULL;
        if (f) memcpy(&doc, &f, sizeof doc);
        if (doc) doc(&b);
        fputs(b.data, stdout);
        sl_buf_free(&b);
        return 0;
    }
    sl_err e = {0};
    scenario *s = sc_load(a->pos[0], a->sets, a->nsets, &e);
    if (!s) {
        fprintf(stderr, "shiftlab: %s\n", e.msg);
        return SL_EXIT_INPUT;
    }
    if (a->json && !s->trans) return cli_check_trans(a, s);
    /* a study's [study], [vary] and [limits], as `run` will parse them */
    if (study_present(s)) {
        study *st = study_load(s, &e);
        if (!st) {
            fprintf(stderr, "shiftlab: %s\n", e.msg);
            sc_free(&s);
            return SL_EXIT_INPUT;
        }
        study_free(&st);
    }
    /* everything `report` will validate, before any run */
    if (has_section(s, 1, 1, 1)) {
        void *f = lazy_render_sym("cli_check_draw");
        int (*fn)(const scenario *, sl_err *) = NULL;
        if (f) memcpy(&fn, &f, sizeof fn);
        if (!fn || fn(s, &e) != 0) {
            if (fn) fprintf(stderr, "shiftlab: %s\n", e.msg);
            sc_free(&s);
            return SL_EXIT_INPUT;
        }
    }
    if (s->trans) return cli_check_trans(a, s);
    char *nlp = netrun_netlist_path(s);
    if (nlp) { /* the netlist as run will load it: grammar, engine, size caps */
        nl_model *m = netrun_load(s, nlp, &e);
        free(nlp);
        if (!m) {
            fprintf(stderr, "shiftlab: %s\n", e.msg);
            sc_free(&s);
            return SL_EXIT_INPUT;
        }
        nl_free(&m);
    }
    printf("scenario %s (%s), hash %s, %d case(s)\n", s->name, s->path, s->hash, s->ncases);
    for (int i = 0; i < s->ncases; i++) {
        const sc_case *c = &s->cases[i];
        gb_derived D;
        gb_derive(&c->P.gb, &D, &e);
        printf("\ncase %s: shift %.3g s at %.3g s, capacity hold %.1f N*m, J_eff(ring) %.4g "
               "kg*m^2, shuffle %.2f Hz\n",
               c->id, c->P.gb.d_shift, c->P.gb.t_shift, D.T_hold, D.J_eff_ring, D.shuffle_hz);
        if (i == 0) {
            sc_case_ini(c, &b);
            fputs(b.data, stdout);
            sl_buf_free(&b);
        }
    }
    sc_free(&s);
    return 0;
}
