/*
** model.c -- the text views behind `shiftlab model SCENARIO [--format
** text|latex|dot]` (see model.h): the causal bond graph of the scenario's model (the built-in gearbox, or the
** netlist named by [model] netlist), which storage got which causality and
** what was eliminated, the state variables with units, the state equations
** (junction balances, and the linearised equations at the operating point),
** the linearised A and B, and the modal table per operating point (gearbox:
** low gear, slipping shift, high gear; netlist: t = sim.end, or the times in
** [model] modal_at = T1, T2...). --format dot prints the causal bond graph as
** Graphviz DOT: half arrows (lvee) give the power direction, a tee marks the
** causal stroke at the end that receives the effort.
*/
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model.h"
#include "modal.h"
#include "netrun.h"
#include "run.h"
#include "gb_desc.h"
#include "trans_build.h"

enum { FMT_TEXT = MODEL_TEXT, FMT_LATEX = MODEL_LATEX, FMT_DOT = MODEL_DOT };

/* ---- state equations from the junction structure ---------------------- */

static int is_junction(int k)
{
    return k == BG_J0 || k == BG_J1;
}

static int bond_of(const bg_graph *g, int node)
{
    for (int b = 0; b < bg_bond_count(g); b++)
        if (bg_bond_from(g, b) == node || bg_bond_to(g, b) == node) return b;
    return -1;
}

static void var_name(sl_buf *o, int fmt, char ef, const char *nm)
{
    if (fmt == FMT_LATEX) {
        sl_buf_printf(o, "%c_{\\mathrm{", ef);
        for (const char *s = nm; *s; s++) {
            if (*s == '_') sl_buf_puts(o, "\\_");
            else sl_buf_put(o, s, 1);
        }
        sl_buf_puts(o, "}}");
    } else {
        sl_buf_printf(o, "%c[%s]", ef, nm);
    }
}

/* d(state)/dt as a signed sum of the bond variables at the storage's
** junction, each named by the element or junction at its other end. */
static void structural_equation(const bg_graph *g, bg_prog *p, int i, int fmt, sl_buf *o)
{
    int n = bg_state_node(p, i);
    const char *sn = bg_state_name(p, i);
    int kind = bg_node_kind(g, n);
    int b = bond_of(g, n);
    if (fmt == FMT_LATEX) {
        sl_buf_puts(o, "\\dot{");
        for (const char *s = sn; *s; s++) {
            if (*s == '_') sl_buf_puts(o, "\\_");
            else sl_buf_put(o, s, 1);
        }
        sl_buf_puts(o, "} &= ");
    } else {
        sl_buf_printf(o, "  d %-26s/dt = ", sn);
    }
    if (sn[0] == 'z' || b < 0 || (kind != BG_I && kind != BG_C)) {
        sl_buf_puts(o, fmt == FMT_LATEX ? "\\text{(law state, see the law)}" : "(law state: its law's equation)");
        return;
    }
    int J = bg_bond_from(g, b) == n ? bg_bond_to(g, b) : bg_bond_from(g, b);
    char want = kind == BG_I ? 'e' : 'f';
    int jk = bg_node_kind(g, J);
    if (!is_junction(jk)) {
        var_name(o, fmt, want, bg_node_name(g, J));
        return;
    }
    /* I on a 1-junction: sum of efforts; C on a 0-junction: sum of flows.
    ** Otherwise the junction's common variable. */
    int sum = (kind == BG_I && jk == BG_J1) || (kind == BG_C && jk == BG_J0);
    if (!sum) {
        var_name(o, fmt, want, bg_node_name(g, J));
        return;
    }
    int first = 1;
    for (int k = 0; k < bg_bond_count(g); k++) {
        if (k == b) continue;
        int f = bg_bond_from(g, k), t = bg_bond_to(g, k);
        if (f != J && t != J) continue;
        int other = f == J ? t : f;
        int sgn = t == J ? 1 : -1;
        sl_buf_puts(o, sgn > 0 ? (first ? "" : " + ") : (first ? "-" : " - "));
        var_name(o, fmt, want, bg_node_name(g, other));
        first = 0;
    }
    if (first) sl_buf_puts(o, "0");
}

static void linear_equations(const modal_result *r, int fmt, sl_buf *o)
{
    for (int i = 0; i < r->n; i++) {
        if (fmt == FMT_LATEX) sl_buf_printf(o, "\\dot{x}_{%d} &=", i + 1);
        else sl_buf_printf(o, "  d x%-2d/dt =", i + 1);
        int any = 0;
        for (int j = 0; j < r->n; j++) {
            double a = r->A[i * r->n + j];
            if (fabs(a) < 1e-12) continue;
            if (fmt == FMT_LATEX) sl_buf_printf(o, " %+.4g\\,x_{%d}", a, j + 1);
            else sl_buf_printf(o, " %+.4g x%d", a, j + 1);
            any = 1;
        }
        for (int k = 0; k < r->nu; k++) {
            double bb = r->B[i * r->nu + k];
            if (fabs(bb) < 1e-12) continue;
            if (fmt == FMT_LATEX) sl_buf_printf(o, " %+.4g\\,u_{%d}", bb, k + 1);
            else sl_buf_printf(o, " %+.4g u%d", bb, k + 1);
            any = 1;
        }
        if (!any) sl_buf_puts(o, " 0");
        sl_buf_puts(o, fmt == FMT_LATEX ? " \\\\\n" : "\n");
    }
}

/* ---- DOT ----------------------------------------------------------------- */

void model_dot(const bg_graph *g, bg_prog *p, const char *title, sl_buf *o)
{
    sl_buf_printf(o, "digraph bondgraph {\n  label=\"%s: causal bond graph (half arrow = power "
                  "direction, bar = causal stroke at the effort-receiving end)\";\n"
                  "  rankdir=LR;\n  node [fontname=\"Helvetica\", fontsize=10];\n"
                  "  edge [fontname=\"Helvetica\", fontsize=8];\n", title);
    for (int i = 0; i < bg_node_count(g); i++) {
        int k = bg_node_kind(g, i);
        const char *nm = bg_node_name(g, i);
        if (is_junction(k))
            sl_buf_printf(o, "  n%d [label=\"%s\", shape=circle, width=0.3, fixedsize=true, "
                          "tooltip=\"%s\"];\n", i, k == BG_J0 ? "0" : "1", nm);
        else
            sl_buf_printf(o, "  n%d [label=\"%s:%s\", shape=plaintext];\n", i, bg_kind_name(k),
                          nm);
    }
    for (int b = 0; b < bg_bond_count(g); b++) {
        int f = bg_bond_from(g, b), t = bg_bond_to(g, b);
        int r = bg_bond_effort_receiver(p, b);
        if (r == t)
            sl_buf_printf(o, "  n%d -> n%d [arrowhead=teelvee, label=\"%d\"];\n", f, t, b);
        else
            sl_buf_printf(o, "  n%d -> n%d [dir=both, arrowtail=tee, arrowhead=lvee, "
                          "label=\"%d\"];\n", f, t, b);
    }
    sl_buf_puts(o, "}\n");
}

/* ---- report --------------------------------------------------------------- */

static void states_table(bg_prog *p, int fmt, sl_buf *o)
{
    if (fmt == FMT_LATEX) {
        sl_buf_puts(o, "\\begin{tabular}{rll}\n\\hline\n & state & unit \\\\\n\\hline\n");
        for (int i = 0; i < bg_nstates(p); i++) {
            sl_buf_printf(o, "$x_{%d}$ & \\texttt{", i + 1);
            for (const char *s = bg_state_name(p, i); *s; s++) {
                if (*s == '_') sl_buf_puts(o, "\\_");
                else sl_buf_put(o, s, 1);
            }
            sl_buf_printf(o, "} & %s \\\\\n", bg_state_unit(p, i));
        }
        sl_buf_puts(o, "\\hline\n\\end{tabular}\n\n");
        return;
    }
    sl_buf_puts(o, "\nstate variables:\n");
    for (int i = 0; i < bg_nstates(p); i++)
        sl_buf_printf(o, "  x%-2d %-32s %s\n", i + 1, bg_state_name(p, i), bg_state_unit(p, i));
}

static void report(const bg_graph *g, bg_prog *p, const char *title, modal_result *r, int nr,
                   int fmt, sl_buf *o)
{
    if (fmt == FMT_LATEX) {
        sl_buf_printf(o, "%% shiftlab model: %s\n\\paragraph{Causality.}\n\\begin{verbatim}\n",
                      title);
        bg_describe(p, o);
        sl_buf_puts(o, "\\end{verbatim}\n\\paragraph{States.}\n");
        states_table(p, fmt, o);
        sl_buf_puts(o, "\\paragraph{State equations (junction balances).}\n\\begin{align*}\n");
        for (int i = 0; i < bg_nstates(p); i++) {
            structural_equation(g, p, i, fmt, o);
            sl_buf_puts(o, " \\\\\n");
        }
        sl_buf_puts(o, "\\end{align*}\n");
        for (int k = 0; k < nr; k++) {
            sl_buf_printf(o, "\\paragraph{Linearised at $t = %.4g$ s (%s).}\n\\begin{align*}\n",
                          r[k].t_op, r[k].label);
            linear_equations(&r[k], fmt, o);
            sl_buf_puts(o, "\\end{align*}\n\\[\n");
            modal_matrices_latex(&r[k], o);
            sl_buf_puts(o, "\\]\n");
        }
        sl_buf_puts(o, "\\paragraph{Modes.}\n");
        modal_table_latex(r, nr, 0, o);
        return;
    }
    sl_buf_printf(o, "model %s: %d elements and junctions, %d bonds\n", title,
                  bg_node_count(g), bg_bond_count(g));
    bg_describe(p, o);
    states_table(p, fmt, o);
    sl_buf_puts(o, "\nstate equations (junction balances; e[X]/f[X] = effort/flow of the bond "
                   "to X):\n");
    for (int i = 0; i < bg_nstates(p); i++) {
        structural_equation(g, p, i, fmt, o);
        sl_buf_puts(o, "\n");
    }
    for (int k = 0; k < nr; k++) {
        sl_buf_printf(o, "\nlinearised state equations at t = %.4g s (%s):\n", r[k].t_op,
                      r[k].label);
        linear_equations(&r[k], fmt, o);
        sl_buf_puts(o, "\n");
        modal_matrices_text(&r[k], o);
    }
    sl_buf_puts(o, "\nmodal analysis:\n");
    modal_table_text(r, nr, 0, o);
}

static int model_netlist(const scenario *s, const char *path, int fmt, sl_buf *o, sl_err *e)
{
    nl_model *m = netrun_load(s, path, e);
    if (!m) return -1;
    bg_prog *p = nl_prog(m);
    bg_graph *g = nl_graph(m);
    if (fmt == FMT_DOT) {
        model_dot(g, p, path, o);
        nl_free(&m);
        return 0;
    }
    const sc_case *c = &s->cases[0];
    double times[8];
    int nt = 0;
    const char *at = sc_get(s, "model", "modal_at", NULL);
    if (at) {
        char *dup = sl_strdup(at), *save = NULL;
        for (char *tok = strtok_r(dup, ", ", &save); tok && nt < 8;
             tok = strtok_r(NULL, ", ", &save)) {
            char *end;
            double v = strtod(tok, &end);
            if (*end || !(v >= 0)) {
                free(dup);
                nl_free(&m);
                return sl_seterr(e, SL_EXIT_INPUT, "%s: model.modal_at: '%s' is not a time",
                                 s->path, tok);
            }
            times[nt++] = v;
        }
        free(dup);
    }
    if (nt == 0) times[nt++] = c->P.sim.end;
    int n = bg_nstates(p), nu = nl_ninputs(m);
    modal_result r[8];
    modal_input in[16];
    if (nu > 16) nu = 16;
    for (int k = 0; k < nu; k++) {
        in[k].node = nl_input_node(m, k);
        in[k].sig = nl_input_signal(m, k);
        in[k].name = bg_node_name(g, in[k].node);
    }
    double *x = sl_malloc(sizeof(double) * (size_t)n + 8);
    int k, rc = 0;
    for (k = 0; k < nt && rc == 0; k++) {
        sim_stats st;
        if (times[k] > 0) {
            rc = netrun_sim(m, &c->P.sim, times[k], NULL, NULL, x, &st, e);
        } else {
            nl_reset(m);
            bg_initial_state(p, x);
            bg_events(p, 0, x);
        }
        if (rc == 0) {
            char label[64];
            snprintf(label, sizeof label, "operating point t = %.4g s", times[k]);
            rc = modal_analyse(p, g, in, nu, times[k], x, label, &r[k], e);
        }
    }
    int nr = rc == 0 ? nt : k - 1;
    if (rc == 0) report(g, p, path, r, nr, fmt, o);
    for (int j = 0; j < nr; j++) modal_result_free(&r[j]);
    free(x);
    nl_free(&m);
    return rc;
}

static int model_gearbox(const scenario *s, int fmt, sl_buf *o, sl_err *e)
{
    const sc_case *c = &s->cases[0];
    gb_model *M = sl_calloc(1, sizeof *M);
    if (gb_model_build(&c->P.gb, M, e) != 0) {
        free(M);
        return -1;
    }
    char title[160];
    snprintf(title, sizeof title, "built-in gearbox, case %s", c->id);
    int rc = 0;
    if (fmt == FMT_DOT) {
        model_dot(M->g, M->prog, title, o);
    } else {
        modal_result r[3];
        gb_derived D;
        if (modal_gearbox(c, r, &D, e) != 3) {
            rc = -1;
        } else {
            report(M->g, M->prog, title, r, 3, fmt, o);
            if (fmt == FMT_TEXT) {
                const modal_mode *sh = modal_nearest(&r[2], D.shuffle_hz);
                sl_buf_printf(o, "shuffle (output shaft) mode in high gear: %.4g Hz; closed form "
                              "sqrt(k_out/J_out)/2pi = %.4g Hz\n",
                              sh ? sh->freq_hz : NAN, D.shuffle_hz);
                sl_buf_puts(o, "mesh modes in low gear (highest three):");
                for (int i = r[0].nosc - 3; i < r[0].nosc; i++)
                    if (i >= 0) sl_buf_printf(o, " %.4g Hz", r[0].modes[i].freq_hz);
                sl_buf_puts(o, "; physics.md 4.3 estimate 9.7-12.2 kHz\n");
            }
            for (int k = 0; k < 3; k++) modal_result_free(&r[k]);
        }
    }
    gb_model_free(M);
    free(M);
    return rc;
}

int model_format(const char *name)
{
    if (!name || !strcmp(name, "text")) return MODEL_TEXT;
    if (!strcmp(name, "latex")) return MODEL_LATEX;
    if (!strcmp(name, "dot")) return MODEL_DOT;
    return -1;
}

/* A transmission description: the bond graph trans_build.c emits (causality,
** states), or its DOT picture. */
static int model_trans(const scenario *s, int fmt, sl_buf *o, sl_err *e)
{
    tr_model *M = sl_calloc(1, sizeof *M);
    if (trb_build(s->trans, M, e) != 0) {
        free(M);
        return -1;
    }
    if (fmt == FMT_DOT) {
        model_dot(M->g, M->prog, s->trans->name, o);
    } else {
        sl_buf_printf(o, "transmission %s: %d nodes, %d bonds, %d states\n\n",
                      s->trans->name, bg_node_count(M->g), bg_bond_count(M->g),
                      bg_nstates(M->prog));
        bg_describe(M->prog, o);
        sl_buf_puts(o, "\nstates:\n");
        for (int i = 0; i < bg_nstates(M->prog); i++)
            sl_buf_printf(o, "  x%-3d %-28s %s\n", i, bg_state_name(M->prog, i),
                          bg_state_unit(M->prog, i));
    }
    trb_free(M);
    free(M);
    return 0;
}

int model_describe(const scenario *s, int fmt, sl_buf *o, sl_err *e)
{
    if (s->trans) return model_trans(s, fmt, o, e);
    char *np = netrun_netlist_path(s);
    int rc = np ? model_netlist(s, np, fmt, o, e) : model_gearbox(s, fmt, o, e);
    free(np);
    return rc;
}
