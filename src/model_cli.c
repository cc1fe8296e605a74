/*
** model_cli.c -- `shiftlab model`: the causal bond graph of each distinct
** model of a scenario, its state variables with units, and the causality
** report (which storage got which causality, what was eliminated).
*/
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "run.h"

int cli_model(cli_args *a)
{
    if (a->npos != 1) {
        fprintf(stderr, "shiftlab: model expects one SCENARIO\n");
        return SL_EXIT_INPUT;
    }
    sl_err e = {0};
    scenario *s = sc_load(a->pos[0], a->sets, a->nsets, &e);
    if (!s) {
        fprintf(stderr, "shiftlab: %s\n", e.msg);
        return SL_EXIT_INPUT;
    }
    const char *fmt = a->format ? a->format : "text";
    if (strcmp(fmt, "text") != 0) {
        fprintf(stderr, "shiftlab: model: --format %s is not supported (text)\n", fmt);
        sc_free(&s);
        return SL_EXIT_INPUT;
    }
    gb_model *M = sl_calloc(1, sizeof *M);
    if (gb_build(&s->cases[0].P.gb, M, &e) != 0) {
        fprintf(stderr, "shiftlab: %s\n", e.msg);
        free(M);
        sc_free(&s);
        return SL_EXIT_INPUT;
    }
    sl_buf b = {0};
    sl_buf_printf(&b, "model of case %s: %d elements and junctions, %d bonds\n", s->cases[0].id,
                  bg_node_count(M->g), bg_bond_count(M->g));
    bg_describe(M->prog, &b);
    sl_buf_puts(&b, "\nstate variables:\n");
    for (int i = 0; i < bg_nstates(M->prog); i++)
        sl_buf_printf(&b, "  x[%2d] %-32s %s\n", i, bg_state_name(M->prog, i),
                      bg_state_unit(M->prog, i));
    fputs(b.data, stdout);
    sl_buf_free(&b);
    gb_free(M);
    free(M);
    sc_free(&s);
    return 0;
}
