/*
** export.c -- generates a standalone Python/SciPy or Octave/MATLAB script of
** a case from its compiled bond graph (see export.h).
**
** The equations are emitted op by op from the bg_op introspection API, in the
** engine's evaluation order, so the script computes what bg_rhs computes. The
** laws are re-expressed from laws.c (same branches, same tolerances) and the
** driver follows sim.c: modes set at t0, restarts at breakpoints and roots,
** modes updated at the first point past a located crossing (CVODE returns the
** root as the end of its bracket where g has changed sign), output on the
** uniform grid by the integrator's interpolant.
*/
#include "export.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gb_desc.h"
#include "laws.h"
#include "run.h"

#define IDLEN 64

typedef struct esig {
    const sl_sig *s;
    char name[IDLEN];
    const char *what;
} esig;

typedef struct gen {
    const struct lang_def *L;    /* the language table entry */
    int depth;               /* statement nesting while emitting */
    const char *const *fn_outs; /* results of the function being emitted */
    int fn_nout;
    sl_buf *o;
    gb_model *M;
    const sc_case *c;
    bg_prog *p;
    bg_graph *g;
    int nx, nI, nC, nops, nlaw, nroots, nnodes;
    char (*nid)[IDLEN];      /* identifier of each node's value */
    char (*sid)[IDLEN];      /* identifier of each state */
    char (*lid)[IDLEN];      /* prefix of each law (its node's identifier) */
    int *lroot;              /* first root index of each law */
    int *lzi;                /* first state of each law (or -1) */
    int *lnode;
    esig sig[16];
    int nsig;
    int li_clutch, li_owc;
    sl_err *e;
} gen;

/* ---- small helpers ------------------------------------------------------- */

/* Shortest of %.15g / %.17g that reads back exactly. */
static const char *num(char *buf, double v)
{
    snprintf(buf, 40, "%.15g", v);
    if (strtod(buf, NULL) != v) snprintf(buf, 40, "%.17g", v);
    /* make integers read as floats in both languages */
    if (!strpbrk(buf, ".eEn")) strcat(buf, ".0");
    return buf;
}

#define NUM(v) num((char[40]){0}, (v))

static void ident(char *out, const char *name, const char *prefix)
{
    size_t k = 0;
    if (prefix) {
        snprintf(out, IDLEN, "%s", prefix);
        k = strlen(out);
    }
    if (!prefix && (name[0] >= '0' && name[0] <= '9')) out[k++] = 'n';
    for (const char *s = name; *s && k + 1 < IDLEN; s++) {
        char ch = *s;
        int ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9');
        out[k++] = ok ? ch : '_';
    }
    out[k] = 0;
}

/* Names the script uses itself, which element identifiers must avoid. */
static int reserved(const char *s)
{
    static const char *const R[] = {"t",      "x",     "xdot",   "mode",   "what",  "np",
                                    "in",     "if",    "else",   "end",    "for",   "return",
                                    "global", "model", "roots",  "events", "sample", "sys",
                                    "time",   "pi",    "i",      "j",      "e",     "lambda",
                                    "is",     "or",    "and",    "not",    "def",   "class",
                                    "T0",     "T_END", "DT_OUT", "RTOL",   "ATOL",  "X0",
                                    "BREAKS", "MODE",  "function"};
    for (size_t i = 0; i < sizeof R / sizeof R[0]; i++)
        if (strcmp(s, R[i]) == 0) return 1;
    if ((s[0] == 'e' || s[0] == 'f') && s[1]) {
        const char *q = s + 1;
        while (*q >= '0' && *q <= '9') q++;
        if (!*q) return 1;
    }
    return 0;
}

static void out(gen *G, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void out(gen *G, const char *fmt, ...)
{
    char tmp[4096];
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(tmp, sizeof tmp, fmt, ap);
    va_end(ap);
    if (n < 0) return;
    if ((size_t)n < sizeof tmp) {
        sl_buf_put(G->o, tmp, (size_t)n);
        return;
    }
    char *big = sl_malloc((size_t)n + 1);
    va_start(ap, fmt);
    vsnprintf(big, (size_t)n + 1, fmt, ap);
    va_end(ap);
    sl_buf_put(G->o, big, (size_t)n);
    free(big);
}


/* The variable of bond variable index v (2b effort, 2b+1 flow). */
static const char *var(char *buf, int v)
{
    snprintf(buf, 24, "%c%d", v % 2 ? 'f' : 'e', v / 2);
    return buf;
}
#define VAR(v) var((char[24]){0}, (v))

static int first_bond(const gen *G, int node, int *sgn)
{
    int nb = bg_bond_count(G->g);
    for (int b = 0; b < nb; b++) {
        if (bg_bond_to(G->g, b) == node) {
            *sgn = 1;
            return b;
        }
        if (bg_bond_from(G->g, b) == node) {
            *sgn = -1;
            return b;
        }
    }
    *sgn = 1;
    return -1;
}

/* Expression of bg_node_flow / bg_node_effort (times an extra sign). */
static void node_var(const gen *G, int node, int flow, int sign, char *buf, size_t n)
{
    int s;
    int b = node >= 0 ? first_bond(G, node, &s) : -1;
    if (b < 0) {
        snprintf(buf, n, "0.0");
        return;
    }
    s *= sign;
    snprintf(buf, n, "%s%c%d", s < 0 ? "-" : "", flow ? 'f' : 'e', b);
}

static const char *kind_word(int kind)
{
    switch (kind) {
    case BG_I: return "inertia";
    case BG_C: return "stiffness";
    case BG_R: return "resistance";
    case BG_SE: return "effort source";
    case BG_SF: return "flow source";
    case BG_TF: return "transformer modulus";
    case BG_GY: return "gyrator modulus";
    default: return "junction";
    }
}

/* Units of an element's value in this model (rotational members; the mesh
** springs and dampers act on tooth deflections in metres). */
static const char *value_unit(const gen *G, int node)
{
    int kind = bg_node_kind(G->g, node);
    const char *nm = bg_node_name(G->g, node);
    int mesh = strncmp(nm + 1, "_m", 2) == 0 && nm[3] >= '1' && nm[3] <= '9' && !nm[4];
    switch (kind) {
    case BG_I: return "kg*m^2";
    case BG_C: return mesh ? "N/m" : "N*m/rad";
    case BG_R: return mesh ? "N*s/m" : "N*m*s/rad";
    default: return "";
    }
}

static int add_sig(gen *G, const bg_signal *b, const char *where)
{
    if (!b->fn) return -1;
    if (b->fn != sig_fn)
        return sl_seterr(G->e, SL_EXIT_INPUT,
                         "export: the signal of %s is not a schedule table or standard "
                         "signal; it cannot be exported",
                         where) - 1;
    const sl_sig *s = b->ctx;
    for (int i = 0; i < G->nsig; i++)
        if (G->sig[i].s == s) return i;
    if (G->nsig >= 16) return sl_seterr(G->e, SL_EXIT_INPUT, "export: too many signals") - 1;
    esig *q = &G->sig[G->nsig];
    q->s = s;
    const gb_model *M = G->M;
    if (s == M->s_in) {
        snprintf(q->name, IDLEN, "input_speed");
        q->what = "input speed schedule, rad/s";
    } else if (s == M->s_cap) {
        snprintf(q->name, IDLEN, "clutch_capacity");
        q->what = "clutch kinetic torque capacity, N*m";
    } else if (s == M->s_load) {
        snprintf(q->name, IDLEN, "load_ramp");
        q->what = "load torque ramp, 0..1";
    } else if (s == M->s_tff) {
        snprintf(q->name, IDLEN, "motor_torque_ff");
        q->what = "motor feed-forward torque, N*m";
    } else {
        snprintf(q->name, IDLEN, "signal_%d", G->nsig);
        q->what = where;
    }
    return G->nsig++;
}

static const char *sig_call(gen *G, const bg_signal *b, const char *dflt, char *buf, size_t n,
                            const char *where)
{
    if (!b->fn) {
        snprintf(buf, n, "%s", dflt);
        return buf;
    }
    int i = add_sig(G, b, where);
    if (i < 0) return NULL;
    snprintf(buf, n, "%s(t)", G->sig[i].name);
    return buf;
}

/* ---- setup --------------------------------------------------------------- */

static int law_supported(const bg_law *L)
{
    static const char *const ok[] = {"clutch",      "clutch_lag", "one_way_clutch",
                                     "load_torque", "motor_pi",   "quadratic_torque"};
    for (size_t i = 0; i < sizeof ok / sizeof ok[0]; i++)
        if (strcmp(L->cls->name, ok[i]) == 0) return 1;
    return 0;
}

static int setup(gen *G)
{
    bg_prog *p = G->p;
    G->nx = bg_nstates(p);
    G->nI = bg_n_inertia(p);
    G->nC = bg_ncompliances(p);
    G->nops = bg_nops(p);
    G->nlaw = bg_nlaws(p);
    G->nroots = bg_nroots(p);
    G->nnodes = bg_node_count(G->g);
    G->nid = sl_calloc((size_t)G->nnodes + 1, sizeof *G->nid);
    G->sid = sl_calloc((size_t)G->nx + 1, sizeof *G->sid);
    G->lid = sl_calloc((size_t)G->nlaw + 1, sizeof *G->lid);
    G->lroot = sl_calloc((size_t)G->nlaw + 1, sizeof(int));
    G->lzi = sl_calloc((size_t)G->nlaw + 1, sizeof(int));
    G->lnode = sl_calloc((size_t)G->nlaw + 1, sizeof(int));
    for (int i = 0; i < G->nnodes; i++) {
        ident(G->nid[i], bg_node_name(G->g, i), NULL);
        int clash = reserved(G->nid[i]);
        for (int j = 0; j < i && !clash; j++) clash = strcmp(G->nid[i], G->nid[j]) == 0;
        if (clash) {
            char tmp[IDLEN];
            snprintf(tmp, sizeof tmp, "%s", G->nid[i]);
            snprintf(G->nid[i], IDLEN, "p_%.48s_%d", tmp, i);
        }
    }
    for (int i = 0; i < G->nx; i++) {
        ident(G->sid[i], bg_state_name(p, i), NULL);
        int clash = reserved(G->sid[i]);
        for (int j = 0; j < i && !clash; j++) clash = strcmp(G->sid[i], G->sid[j]) == 0;
        for (int j = 0; j < G->nnodes && !clash; j++) clash = strcmp(G->sid[i], G->nid[j]) == 0;
        if (clash) {
            char tmp[IDLEN];
            snprintf(tmp, sizeof tmp, "%s", G->sid[i]);
            snprintf(G->sid[i], IDLEN, "x_%.48s_%d", tmp, i);
        }
    }
    int r = 0;
    G->li_clutch = G->li_owc = -1;
    for (int l = 0; l < G->nlaw; l++) {
        int node, zi;
        const bg_law *L = bg_law_at(p, l, &node, &zi);
        if (!law_supported(L))
            return sl_seterr(G->e, SL_EXIT_INPUT, "export: law '%s' of %s is not supported",
                             L->cls->name, bg_node_name(G->g, node));
        if (L->cls->nstates > 1)
            return sl_seterr(G->e, SL_EXIT_INPUT, "export: law %s has %d states (at most 1)",
                             bg_node_name(G->g, node), L->cls->nstates);
        snprintf(G->lid[l], IDLEN, "%s", G->nid[node]);
        G->lnode[l] = node;
        G->lzi[l] = L->cls->nstates > 0 ? zi : -1;
        G->lroot[l] = r;
        r += L->cls->nroots;
        if (L == G->M->clutch) G->li_clutch = l;
        if (L == G->M->owc) G->li_owc = l;
    }
    if (r != G->nroots)
        return sl_seterr(G->e, SL_EXIT_INPUT, "export: root count mismatch (%d vs %d)", r,
                         G->nroots);
    if (G->li_clutch < 0 || G->li_owc < 0)
        return sl_seterr(G->e, SL_EXIT_INPUT, "export: the model has no clutch or one-way clutch");
    /* every op kind must be one we can express */
    for (int i = 0; i < G->nops; i++) {
        bg_opinfo o;
        bg_op(p, i, &o);
        if (o.kind == BG_OP_CLAW)
            return sl_seterr(G->e, SL_EXIT_INPUT, "export: C-element laws are not supported (%s)",
                             bg_node_name(G->g, o.node));
    }
    return 0;
}

static void gen_free(gen *G)
{
    free(G->nid);
    free(G->sid);
    free(G->lid);
    free(G->lroot);
    free(G->lzi);
    free(G->lnode);
}

/* ---- the language table ---------------------------------------------------
**
** One emitter writes all three languages: the parts below (settings, element
** values, signals, laws, the model, roots and events) are written once in
** terms of this table and the statement helpers after it; only each
** language's driver (the integration loop, sim.c's) is its own text. */
typedef struct lang_def {
    const char *name, *ext;
    const char *cm;             /* line comment */
    const char *sc;             /* statement end */
    int base;                   /* first array index */
    char lb, rb;                /* array index brackets */
    const char *mode;           /* the modes array */
    const char *and_, *or_, *ne, *not_;
    const char *abs, *fmod, *sin, *pi, *nan, *min, *max;
    const char *to_num;         /* printf format turning a condition into 0/1 */
    int inline_values;          /* element values as literals: no per-call constants */
    int exact_coef;             /* coefficients as numbers, never as TF names (bit-exact) */
    int typed;                  /* C: declarations, pointer outputs, braces */
    int blocks_end;             /* Octave/C: blocks close with end / } */
} lang_def;

static const lang_def LANGS[] = {
    [EXPORT_PYTHON] = {"python", "py", "#", "", 0, '[', ']', "mode", " and ", " or ", " != ",
                       "not ", "abs", "math.fmod", "math.sin", "math.pi", "float('nan')", "min",
                       "max", "int(%s)", 0, 0, 0, 0},
    [EXPORT_OCTAVE] = {"octave", "m", "%", ";", 1, '(', ')', "MODE", " && ", " || ", " ~= ", "~",
                       "abs", "mod", "sin", "pi", "NaN", "min", "max", "double(%s)", 1, 0, 0, 1},
    [EXPORT_C] = {"c", "c", "//", ";", 0, '[', ']', "mode", " && ", " || ", " != ", "!", "fabs",
                  "fmod", "sin", "M_PI", "NAN", "fmin", "fmax", "(double)(%s)", 0, 1, 1, 1},
};

static const char *CM(const gen *G) { return G->L->cm; }
static const char *SC(const gen *G) { return G->L->sc; }

/* arr[i] in the language's indexing: x[3] / x(4). */
static const char *idx(char *buf, const gen *G, const char *arr, int i)
{
    snprintf(buf, 64, "%s%c%d%c", arr, G->L->lb, i + G->L->base, G->L->rb);
    return buf;
}
#define IDX(arr, i) idx((char[64]){0}, G, (arr), (i))
#define MODE(l) idx((char[64]){0}, G, G->L->mode, (l))

/* The value of element node: its named constant, or the number itself in a
** language where constants cost per call (Octave). */
static const char *val(char *buf, const gen *G, int node)
{
    if (G->L->inline_values) return num(buf, bg_node_value(G->g, node));
    snprintf(buf, 40, "%s", G->nid[node]);
    return buf;
}
#define VAL(node) val((char[64]){0}, G, (node))

/* ---- statements ---------------------------------------------------------- */

static void ind(gen *G)
{
    for (int i = 0; i < G->depth; i++) out(G, "    ");
}

/* lhs = expr (C: declared with type when decl is non-NULL). */
static void let(gen *G, const char *type, const char *lhs, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
static void let(gen *G, const char *type, const char *lhs, const char *fmt, ...)
{
    char e[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(e, sizeof e, fmt, ap);
    va_end(ap);
    ind(G);
    out(G, "%s%s%s = %s%s\n", G->L->typed && type ? type : "", G->L->typed && type ? " " : "", lhs,
        e, SC(G));
}

static void if_(gen *G, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void if_(gen *G, const char *fmt, ...)
{
    char c[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(c, sizeof c, fmt, ap);
    va_end(ap);
    ind(G);
    if (G->L->typed) out(G, "if (%s) {\n", c);
    else if (G->L->blocks_end) out(G, "if %s\n", c);
    else out(G, "if %s:\n", c);
    G->depth++;
}

static void elif_(gen *G, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void elif_(gen *G, const char *fmt, ...)
{
    char c[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(c, sizeof c, fmt, ap);
    va_end(ap);
    G->depth--;
    ind(G);
    if (G->L->typed) out(G, "} else if (%s) {\n", c);
    else if (G->L->blocks_end) out(G, "elseif %s\n", c);
    else out(G, "elif %s:\n", c);
    G->depth++;
}

static void else_(gen *G)
{
    G->depth--;
    ind(G);
    out(G, "%s\n", G->L->typed ? "} else {" : G->L->blocks_end ? "else" : "else:");
    G->depth++;
}

static void end_(gen *G)
{
    G->depth--;
    if (G->L->blocks_end) {
        ind(G);
        out(G, "%s\n", G->L->typed ? "}" : "end");
    }
}

static void comment(gen *G, const char *text)
{
    ind(G);
    out(G, "%s %s\n", CM(G), text);
}

/* A function whose results are outs[0..nout) (double), arguments args (all
** double, comma-separated). The first result is the return value in C, the
** others are written through pointers named <out>_o. */
static void fn_begin(gen *G, const char *name, const char *const *outs, int nout,
                     const char *args, const char *doc, int uses_mode)
{
    if (G->L->typed) {
        char a[256] = "", *p = a;
        const char *s = args;
        while (*s) {
            const char *c = strchr(s, ',');
            size_t n = c ? (size_t)(c - s) : strlen(s);
            p += snprintf(p, sizeof a - (size_t)(p - a), "%sdouble %.*s", p == a ? "" : ", ",
                          (int)n, s);
            s += n;
            while (*s == ',' || *s == ' ') s++;
        }
        for (int i = 1; i < nout; i++)
            p += snprintf(p, sizeof a - (size_t)(p - a), ", double *%s_o", outs[i]);
        out(G, "\n/* %s */\nstatic double %s(%s)\n{\n", doc, name, a);
        G->depth = 1;
        ind(G);
        out(G, "double %s = 0.0", outs[0]);
        for (int i = 1; i < nout; i++) out(G, ", %s = 0.0", outs[i]);
        out(G, ";\n");
    } else if (G->L->blocks_end) {
        out(G, "\nfunction ");
        if (nout > 1) out(G, "[");
        for (int i = 0; i < nout; i++) out(G, "%s%s", i ? ", " : "", outs[i]);
        out(G, "%s = %s(%s)\n  %% %s\n", nout > 1 ? "]" : "", name, args, doc);
        if (uses_mode) out(G, "  global MODE\n");
        G->depth = 1;
    } else {
        out(G, "\n\ndef %s(%s):\n    \"\"\"%s\"\"\"\n", name, args, doc);
        G->depth = 1;
    }
    if (!G->L->typed && nout > 1) /* every result defined on every path */
        for (int i = 0; i < nout; i++) let(G, NULL, outs[i], "0.0");
    G->fn_outs = outs;
    G->fn_nout = nout;
}

static void fn_end(gen *G)
{
    const char *const *outs = G->fn_outs;
    int nout = G->fn_nout;
    if (G->L->typed) {
        for (int i = 1; i < nout; i++) out(G, "    *%s_o = %s;\n", outs[i], outs[i]);
        out(G, "    return %s;\n}\n", outs[0]);
    } else if (G->L->blocks_end) {
        out(G, "end\n");
    } else {
        out(G, "    return ");
        for (int i = 0; i < nout; i++) out(G, "%s%s", i ? ", " : "", outs[i]);
        out(G, "\n");
    }
    G->depth = 0;
}

/* outs = name(args): the call of an fn_begin function. */
static void call(gen *G, const char *type, const char *const *outs, int nout, const char *name,
                 const char *args)
{
    ind(G);
    if (G->L->typed) {
        if (type) {
            out(G, "%s ", type);
            for (int i = 0; i < nout; i++) out(G, "%s%s", i ? ", " : "", outs[i]);
            out(G, ";\n");
            ind(G);
        }
        out(G, "%s = %s(%s", outs[0], name, args);
        for (int i = 1; i < nout; i++) out(G, ", &%s", outs[i]);
        out(G, ");\n");
    } else {
        if (nout > 1 && G->L->blocks_end) out(G, "[");
        for (int i = 0; i < nout; i++) out(G, "%s%s", i ? ", " : "", outs[i]);
        out(G, "%s = %s(%s)%s\n", nout > 1 && G->L->blocks_end ? "]" : "", name, args, SC(G));
    }
}
static void mode_comment(gen *G, int l, char *buf, size_t n)
{
    const bg_law *L = bg_law_at(G->p, l, NULL, NULL);
    const char *nm = L->cls->name;
    if (strncmp(nm, "clutch", 6) == 0)
        snprintf(buf, n, "%s: 0 stuck, 1 forward slip, -1 backward slip, 2 free", G->lid[l]);
    else if (strcmp(nm, "one_way_clutch") == 0)
        snprintf(buf, n, "%s: 1 engaged, 0 free", G->lid[l]);
    else
        snprintf(buf, n, "%s: no modes", G->lid[l]);
}


/* ---- parts written once for every language -------------------------------- */

static void header(gen *G)
{
    const char *cm = CM(G);
    sl_buf ini = {0};
    sc_case_ini(G->c, &ini);
    out(G, "%s Resolved parameters of the case (shiftlab check; units in the comments):\n", cm);
    const char *s = ini.data ? ini.data : "";
    while (*s) {
        const char *nl = strchr(s, '\n');
        size_t n = nl ? (size_t)(nl - s) : strlen(s);
        out(G, "%s   %.*s\n", cm, (int)n, s);
        s += n + (nl ? 1 : 0);
    }
    sl_buf_free(&ini);
}

/* NAME = value (a named constant at file level); comment may be NULL. */
static void const_scalar(gen *G, const char *name, const char *type, const char *value,
                         const char *comment)
{
    const lang_def *L = G->L;
    if (L->typed && strcmp(type, "int") == 0) out(G, "enum { %s = %s };", name, value);
    else if (L->typed) out(G, "static const %s %s = %s;", type, name, value);
    else out(G, "%s = %s%s", name, value, SC(G));
    if (comment) out(G, "  %s %s", CM(G), comment);
    out(G, "\n");
}

/* NAME = [v0, v1, ...] (Python: a numpy array, Octave: a column vector). */
static void const_array(gen *G, const char *name, int n, const double *v, const char *comment)
{
    const lang_def *L = G->L;
    if (L->typed) out(G, "static const double %s[%d] = {", name, n > 0 ? n : 1);
    else if (L->blocks_end) out(G, "%s = [", name);
    else out(G, "%s = np.array([", name);
    for (int i = 0; i < n; i++) out(G, "%s%s", i ? (L->blocks_end && !L->typed ? "; " : ", ") : "", NUM(v[i]));
    if (L->typed) out(G, "%s};", n > 0 ? "" : "0.0");
    else if (L->blocks_end) out(G, "];");
    else out(G, "], dtype=float)");
    if (comment) out(G, "  %s %s", CM(G), comment);
    out(G, "\n");
}

static void settings(gen *G)
{
    const sc_case *c = G->c;
    gb_model *M = G->M;
    char v[64];
    out(G, "\n%s ---- solver settings (sim.*) ---------------------------------------------\n\n",
        CM(G));
    const_scalar(G, "T0", "double", "0.0", "s");
    const_scalar(G, "T_END", "double", NUM(c->P.sim.end), "s");
    const_scalar(G, "DT_OUT", "double", NUM(c->P.sim.output_dt), "output grid, s");
    const_scalar(G, "RTOL", "double", NUM(c->P.sim.rtol), NULL);
    const_scalar(G, "MAX_STEP", "double", NUM(c->P.sim.max_step), "s (0 = none)");
    snprintf(v, sizeof v, "%ld", c->P.sim.max_steps);
    const_scalar(G, "MAX_STEPS", "long", v, "step budget over the run (sim.max_steps)");
    if (!G->L->typed || 1) const_scalar(G, "MAX_ORDER", "int", "2", "BDF order limit, as sim.c");
    snprintf(v, sizeof v, "%d", M->nbreaks);
    if (G->L->typed) const_scalar(G, "NBREAKS", "int", v, NULL);
    const_array(G, "BREAKS", M->nbreaks, M->breaks, "schedule breakpoints: restart there, s");
    double *x0 = sl_calloc((size_t)G->nx + 1, sizeof(double));
    double *atol = sl_calloc((size_t)G->nx + 1, sizeof(double));
    bg_initial_state(G->p, x0);
    bg_state_atol(G->p, c->P.sim.atol_speed, c->P.sim.atol_torque, atol);
    out(G, "\n%s states: x%c%d%c name (unit); initial values X0 and absolute tolerances ATOL\n"
           "%s (bg_state_atol with atol_speed = %s rad/s, atol_torque = %s N*m)\n",
        CM(G), G->L->lb, G->L->base, G->L->rb, CM(G), NUM(c->P.sim.atol_speed),
        NUM(c->P.sim.atol_torque));
    for (int i = 0; i < G->nx; i++) {
        const char *u = bg_state_unit(G->p, i);
        out(G, "%s   x%c%d%c %s (%s)\n", CM(G), G->L->lb, i + G->L->base, G->L->rb,
            bg_state_name(G->p, i), u && *u ? u : "-");
    }
    snprintf(v, sizeof v, "%d", G->nx);
    const_scalar(G, "NX", "int", v, "states");
    const_array(G, "X0", G->nx, x0, NULL);
    const_array(G, "ATOL", G->nx, atol, NULL);
    free(x0);
    free(atol);
    snprintf(v, sizeof v, "%d", G->nroots);
    const_scalar(G, "NROOTS", "int", v, "root functions");
    snprintf(v, sizeof v, "%d", G->nlaw);
    const_scalar(G, "NLAW", "int", v, "laws");
    snprintf(v, sizeof v, "%d", GB_NCOLS);
    const_scalar(G, "NCOLS", "int", v, "output columns");
    if (G->L->typed) out(G, "static const char *const COLUMNS[NCOLS] = {");
    else out(G, "COLUMNS = %s", G->L->blocks_end ? "{" : "(");
    for (int i = 0; i < GB_NCOLS; i++)
        out(G, "%s%s%s%s", i ? ", " : "", G->L->typed ? "\"" : "'", GB_COLUMNS[i],
            G->L->typed ? "\"" : "'");
    out(G, "%s\n", G->L->typed ? "};" : G->L->blocks_end ? "};" : ")");
    /* the modes */
    char buf[160];
    if (G->L->typed) out(G, "\nstatic int mode[NLAW > 0 ? NLAW : 1] = {");
    else out(G, "\n%s = [", G->L->mode);
    for (int l = 0; l < G->nlaw; l++)
        out(G, "%s%d", l ? (G->L->blocks_end && !G->L->typed ? " " : ", ") : "",
            bg_law_at(G->p, l, NULL, NULL)->mode);
    out(G, "%s  %s discrete mode of each law:\n", G->L->typed ? "};" : G->L->blocks_end ? "];" : "]",
        CM(G));
    for (int l = 0; l < G->nlaw; l++) {
        mode_comment(G, l, buf, sizeof buf);
        out(G, "%s   %s %s\n", CM(G), MODE(l), buf);
    }
}

/* Element values as named constants (C, Python), or as a comment table where
** the equations carry them as numbers (Octave). */
static void element_values(gen *G)
{
    const char *cm = CM(G);
    out(G, "\n%s ---- element values (after the case's scale factors) ---------------------\n\n",
        cm);
    for (int i = 0; i < G->nnodes; i++) {
        int k = bg_node_kind(G->g, i);
        if (k == BG_J0 || k == BG_J1) continue;
        bg_signal sg;
        if ((k == BG_SE || k == BG_SF || k == BG_TF || k == BG_GY) && bg_node_signal(G->g, i, &sg))
            continue;
        /* laws carry their own parameters */
        int has_law = 0;
        for (int l = 0; l < G->nlaw; l++) has_law |= G->lnode[l] == i;
        if (has_law) continue;
        const char *u = value_unit(G, i);
        char what[160];
        snprintf(what, sizeof what, "%s %s%s%s", bg_kind_name(k), kind_word(k), *u ? ", " : "", u);
        if (G->L->inline_values)
            out(G, "%s   %s = %s  (%s)\n", cm, G->nid[i], NUM(bg_node_value(G->g, i)), what);
        else
            const_scalar(G, G->nid[i], "double", NUM(bg_node_value(G->g, i)), what);
    }
    if (G->L->inline_values)
        out(G, "%s (the equations carry these values as numbers: no constants per call)\n", cm);
}

/* Term "c*v" of a LIN op, preferring the TF's name to a bare number (not in C,
** which keeps the engine's coefficient so the sums round the same). */
static void lin_term(gen *G, const bg_opinfo *o, int k, int first)
{
    double c = o->coef[k];
    const char *v = VAR(o->src[k]);
    const char *sign = c < 0 ? (first ? "-" : " - ") : (first ? "" : " + ");
    double a = fabs(c);
    if (a == 1.0) {
        out(G, "%s%s", sign, v);
        return;
    }
    int kind = bg_node_kind(G->g, o->node);
    if (!G->L->exact_coef && (kind == BG_TF || kind == BG_GY)) {
        double m = bg_node_value(G->g, o->node);
        if (fabs(a - m) <= 1e-15 * m) {
            out(G, "%s%s*%s", sign, VAL(o->node), v);
            return;
        }
        if (fabs(a - 1 / m) <= 1e-15 / m) {
            out(G, "%s%s/%s", sign, v, VAL(o->node));
            return;
        }
    }
    out(G, "%s%s*%s", sign, NUM(a), v);
}

static void bond_comment(gen *G, int v)
{
    int b = v / 2;
    out(G, "  %s %s of bond %d: %s -> %s", CM(G), v % 2 ? "flow" : "effort", b,
        bg_node_name(G->g, bg_bond_from(G->g, b)), bg_node_name(G->g, bg_bond_to(G->g, b)));
}

/* The ops in evaluation order, as statements of model(). Returns -1 on an
** unsupported signal. */
static int equations(gen *G)
{
    const char *sc = SC(G), *cm = CM(G);
    const char *dbl = G->L->typed ? "double " : "";
    const double *minv = bg_mass_inverse(G->p);
    if (minv) {
        comment(G, "inertia flows from the momenta: f = Minv*p (rigid couplings folded in)");
        for (int k = 0; k < G->nI; k++) {
            ind(G);
            out(G, "%sw%d = ", dbl, k);
            int first = 1;
            for (int j = 0; j < G->nI; j++) {
                double c = minv[k * G->nI + j];
                if (c == 0) continue;
                out(G, "%s%s*%s", first ? "" : " + ", NUM(c), G->sid[j]);
                first = 0;
            }
            out(G, "%s%s\n", first ? "0.0" : "", sc);
        }
    }
    comment(G, "bond variables, in the engine's evaluation order");
    for (int i = 0; i < G->nops; i++) {
        bg_opinfo o;
        bg_op(G->p, i, &o);
        const char *d = VAR(o.dst);
        const char *neg = o.sgn < 0 ? "-" : "";
        char buf[128];
        switch (o.kind) {
        case BG_OP_LIN:
            ind(G);
            out(G, "%s%s = ", dbl, d);
            if (o.n == 0) out(G, "0.0");
            for (int k = 0; k < o.n; k++) lin_term(G, &o, k, k == 0);
            out(G, "%s", sc);
            break;
        case BG_OP_IFLOW:
            ind(G);
            if (minv) out(G, "%s%s = %sw%d%s", dbl, d, neg, o.a, sc);
            else if (G->L->exact_coef) /* the engine multiplies by 1/I */
                out(G, "%s%s = %s%s*%s%s", dbl, d, neg, G->sid[o.a],
                    NUM(bg_inv_inertia(G->p)[o.a]), sc);
            else
                out(G, "%s%s = %s%s/%s%s", dbl, d, neg, G->sid[o.a],
                    VAL(bg_state_node(G->p, o.a)), sc);
            break;
        case BG_OP_CEFF:
            ind(G);
            out(G, "%s%s = %s%s*%s%s", dbl, d, neg, VAL(o.node), G->sid[o.a], sc);
            break;
        case BG_OP_SRC: {
            bg_signal sg;
            ind(G);
            if (bg_node_signal(G->g, o.node, &sg)) {
                if (!sig_call(G, &sg, "0.0", buf, sizeof buf, bg_node_name(G->g, o.node)))
                    return -1;
                out(G, "%s%s = %s%s", dbl, d, buf, sc);
            } else {
                out(G, "%s%s = %s%s", dbl, d, VAL(o.node), sc);
            }
            break;
        }
        case BG_OP_RLIN_E:
            ind(G);
            out(G, "%s%s = %s*%s%s", dbl, d, VAL(o.node), VAR(o.a), sc);
            break;
        case BG_OP_RLIN_F:
            ind(G);
            out(G, "%s%s = %s/%s%s", dbl, d, VAR(o.a), VAL(o.node), sc);
            break;
        case BG_OP_RLAW: {
            int l = o.law_index;
            const char *id = G->lid[l];
            char in[80], T[80], zd[80], fn[96], args[200];
            snprintf(in, sizeof in, "in_%s", id);
            snprintf(T, sizeof T, "T_%s", id);
            snprintf(zd, sizeof zd, "zd_%s", id);
            snprintf(fn, sizeof fn, "%s_effort", id);
            snprintf(args, sizeof args, "t, %s, %s", in,
                     G->lzi[l] >= 0 ? G->sid[o.law_state] : "0.0");
            let(G, "double", in, "%s%s", neg, VAR(o.a));
            const char *outs[2] = {T, zd};
            call(G, "double", outs, 2, fn, args);
            ind(G);
            out(G, "%s%s = %s%s%s", dbl, d, neg, T, sc);
            break;
        }
        case BG_OP_TFMOD: {
            bg_signal sg;
            if (!bg_node_signal(G->g, o.node, &sg) ||
                !sig_call(G, &sg, "1.0", buf, sizeof buf, bg_node_name(G->g, o.node)))
                return sl_seterr(G->e, SL_EXIT_INPUT, "export: modulated %s has no signal",
                                 bg_node_name(G->g, o.node));
            ind(G);
            if (G->L->exact_coef && o.pw < 0) /* as the engine rounds it */
                out(G, "%s%s = (1.0 / %s) * %s%s", dbl, d, buf, VAR(o.a), sc);
            else
                out(G, "%s%s = %s %s %s%s", dbl, d, VAR(o.a), o.pw > 0 ? "*" : "/", buf, sc);
            break;
        }
        case BG_OP_DSLOT:
            ind(G);
            out(G, "%s%s = 0.0%s  %s effort of an eliminated inertia: 0 in the RHS (bg.h)\n", dbl,
                d, sc, cm);
            continue;
        default:
            return sl_seterr(G->e, SL_EXIT_INPUT, "export: unknown op kind %d", o.kind);
        }
        bond_comment(G, o.dst);
        out(G, "\n");
    }
    return 0;
}

/* Expression of xdot[i]. */
static void xdot_expr(gen *G, int i, char *buf, size_t n)
{
    if (i < G->nI + G->nC) {
        int v, s;
        bg_deriv(G->p, i, &v, &s);
        snprintf(buf, n, "%s%s", s < 0 ? "-" : "", VAR(v));
        return;
    }
    for (int l = 0; l < G->nlaw; l++)
        if (G->lzi[l] == i) {
            snprintf(buf, n, "zd_%s", G->lid[l]);
            return;
        }
    snprintf(buf, n, "0.0");
}

/* Output-row expressions, in GB_COLUMNS order. */
static void row_exprs(gen *G, char rows[GB_NCOLS][160])
{
    gb_model *M = G->M;
    char a[64], b[64];
    snprintf(rows[GB_T], 160, "t");
    if (M->t->drive.motor_input) node_var(G, M->n_src, 1, 1, rows[GB_IN], 160);
    else node_var(G, M->n_src, 1, -1, rows[GB_IN], 160);
    node_var(G, M->n_src, 0, -1, rows[GB_T_IN], 160);
    node_var(G, M->n_sun, 1, 1, rows[GB_SUN], 160);
    node_var(G, M->n_car, 1, 1, b, sizeof b);
    snprintf(rows[GB_CAR], 160, "%s", b);
    node_var(G, M->n_p1, 1, 1, a, sizeof a);
    snprintf(rows[GB_P1], 160, "%s - (%s)", a, b);
    node_var(G, M->n_p2, 1, 1, a, sizeof a);
    snprintf(rows[GB_P2], 160, "%s - (%s)", a, b);
    node_var(G, M->n_ring, 1, 1, rows[GB_RING], 160);
    node_var(G, M->n_out, 1, 1, rows[GB_OUT], 160);
    if (M->x_out >= 0) {
        xdot_expr(G, M->x_out, a, sizeof a);
        snprintf(rows[GB_OUT_ACC], 160, "(%s)/%s", a, NUM(M->D.J_o));
    } else {
        snprintf(rows[GB_OUT_ACC], 160, "%s", G->L->nan);
    }
    node_var(G, M->n_clutch, 0, 1, rows[GB_T_CL], 160);
    node_var(G, M->n_owc, 0, -1, rows[GB_T_OWC], 160);
    node_var(G, M->n_clutch, 1, 1, rows[GB_SLIP], 160);
    snprintf(rows[GB_CAP], 160, "clutch_capacity(t)");
    node_var(G, M->n_kout, 0, 1, a, sizeof a);
    node_var(G, M->n_rout, 0, 1, b, sizeof b);
    snprintf(rows[GB_T_SHAFT], 160, "%s + %s", a, b);
    for (int i = 0; i < 3; i++) {
        node_var(G, M->n_m[i], 0, 1, a, sizeof a);
        node_var(G, M->n_rm[i], 0, 1, b, sizeof b);
        snprintf(rows[GB_F1 + i], 160, "%s + %s", a, b);
    }
    snprintf(rows[GB_CL_MODE], 160, "%s", MODE(G->li_clutch));
    snprintf(rows[GB_OWC_MODE], 160, "%s", MODE(G->li_owc));
}


/* ---- signals (laws.c sig_value) ------------------------------------------ */

static const char PY_SIG_TABLE[] =
    "\n\ndef sig_table(tt, vv, n, t):\n"
    "    \"\"\"Piecewise-linear table, held constant outside its range.\"\"\"\n"
    "    if t <= tt[0]:\n        return vv[0]\n"
    "    if t >= tt[n - 1]:\n        return vv[n - 1]\n"
    "    lo, hi = 0, n - 1\n"
    "    while hi - lo > 1:\n        mid = (lo + hi) // 2\n"
    "        if tt[mid] <= t:\n            lo = mid\n        else:\n            hi = mid\n"
    "    dt = tt[hi] - tt[lo]\n"
    "    if dt <= 0:\n        return vv[hi]\n"
    "    return vv[lo] + (vv[hi] - vv[lo]) * (t - tt[lo]) / dt\n";

static const char OCT_SIG_TABLE[] =
    "\nfunction v = sig_table(tt, vv, n, t)\n"
    "  % Piecewise-linear table, held constant outside its range.\n"
    "  if t <= tt(1)\n    v = vv(1);\n    return;\n  end\n"
    "  if t >= tt(n)\n    v = vv(n);\n    return;\n  end\n"
    "  lo = 1; hi = n;\n"
    "  while hi - lo > 1\n    mid = floor((lo + hi) / 2);\n"
    "    if tt(mid) <= t\n      lo = mid;\n    else\n      hi = mid;\n    end\n  end\n"
    "  dt = tt(hi) - tt(lo);\n"
    "  if dt <= 0\n    v = vv(hi);\n  else\n"
    "    v = vv(lo) + (vv(hi) - vv(lo)) * (t - tt(lo)) / dt;\n  end\nend\n";

static const char C_SIG_TABLE[] =
    "\n/* Piecewise-linear table, held constant outside its range. */\n"
    "static double sig_table(const double *tt, const double *vv, int n, double t)\n{\n"
    "    if (t <= tt[0]) return vv[0];\n"
    "    if (t >= tt[n - 1]) return vv[n - 1];\n"
    "    int lo = 0, hi = n - 1;\n"
    "    while (hi - lo > 1) {\n        int mid = (lo + hi) / 2;\n"
    "        if (tt[mid] <= t) lo = mid;\n        else hi = mid;\n    }\n"
    "    double dt = tt[hi] - tt[lo];\n"
    "    if (dt <= 0) return vv[hi];\n"
    "    return vv[lo] + (vv[hi] - vv[lo]) * (t - tt[lo]) / dt;\n}\n";

static void signals(gen *G)
{
    const lang_def *L = G->L;
    out(G, "\n%s ---- input schedule (laws.c sig_value) ------------------------------------\n",
        CM(G));
    out(G, "%s", L->typed ? C_SIG_TABLE : L->blocks_end ? OCT_SIG_TABLE : PY_SIG_TABLE);
    static const char *const V[] = {"v"};
    for (int i = 0; i < G->nsig; i++) {
        const sl_sig *s = G->sig[i].s;
        const char *nm = G->sig[i].name;
        char up[IDLEN + 4], tn[IDLEN + 8], vn[IDLEN + 8];
        size_t k;
        for (k = 0; nm[k] && k + 1 < IDLEN; k++)
            up[k] = (char)(nm[k] >= 'a' && nm[k] <= 'z' ? nm[k] - 32 : nm[k]);
        up[k] = 0;
        snprintf(tn, sizeof tn, "%s_T", up);
        snprintf(vn, sizeof vn, "%s_V", up);
        if (s->type == SIG_TABLE && !L->inline_values) {
            double ts[SIG_MAXPTS], vs[SIG_MAXPTS];
            for (int j = 0; j < s->n; j++) {
                ts[j] = s->p[j].t;
                vs[j] = s->p[j].v;
            }
            out(G, "\n");
            const_array(G, tn, s->n, ts, "s");
            const_array(G, vn, s->n, vs, NULL);
        }
        char doc[200];
        snprintf(doc, sizeof doc, "%s", G->sig[i].what);
        fn_begin(G, nm, V, 1, "t", doc, 0);
        switch (s->type) {
        case SIG_TABLE:
            if (L->inline_values) {
                ind(G);
                out(G, "v = sig_table([");
                for (int j = 0; j < s->n; j++) out(G, "%s%s", j ? " " : "", NUM(s->p[j].t));
                out(G, "], [");
                for (int j = 0; j < s->n; j++) out(G, "%s%s", j ? " " : "", NUM(s->p[j].v));
                out(G, "], %d, t)%s\n", s->n, SC(G));
            } else {
                let(G, NULL, "v", "sig_table(%s, %s, %d, t)", tn, vn, s->n);
            }
            break;
        case SIG_CONST: let(G, NULL, "v", "%s", NUM(s->offset)); break;
        case SIG_SINE:
            let(G, NULL, "v", "%s", NUM(s->offset));
            if_(G, "t >= %s", NUM(s->start));
            let(G, NULL, "v", "%s + %s * %s(2 * %s * %s * (t - %s) + %s)", NUM(s->offset),
                NUM(s->amplitude), L->sin, L->pi, NUM(s->freq_hz), NUM(s->start), NUM(s->phase));
            end_(G);
            break;
        case SIG_STEP:
            let(G, NULL, "v", "%s", NUM(s->offset));
            if_(G, "t >= %s", NUM(s->start));
            let(G, NULL, "v", "%s + %s", NUM(s->offset), NUM(s->height));
            end_(G);
            break;
        case SIG_RAMP:
            if (s->duration > 0) {
                let(G, "double", "u", "(t - %s) / %s", NUM(s->start), NUM(s->duration));
            } else {
                let(G, "double", "u", "0.0");
                if_(G, "t >= %s", NUM(s->start));
                let(G, NULL, "u", "1.0");
                end_(G);
            }
            if_(G, "u < 0");
            let(G, NULL, "u", "0.0");
            elif_(G, "u > 1");
            let(G, NULL, "u", "1.0");
            end_(G);
            let(G, NULL, "v", "%s + %s * u", NUM(s->offset), NUM(s->height));
            break;
        case SIG_PULSE:
            let(G, NULL, "v", "%s", NUM(s->offset));
            if_(G, "t >= %s%s%s > 0", NUM(s->start), L->and_, NUM(s->period));
            let(G, "double", "ph", "%s(t - %s, %s)", L->fmod, NUM(s->start), NUM(s->period));
            if_(G, "ph < %s / 100.0 * %s", NUM(s->width), NUM(s->period));
            let(G, NULL, "v", "%s + %s", NUM(s->offset), NUM(s->amplitude));
            end_(G);
            end_(G);
            break;
        default: let(G, NULL, "v", "0.0"); break;
        }
        fn_end(G);
    }
}

/* ---- laws (laws.c) -------------------------------------------------------- */

/* A law parameter: a named file-level constant, or the number (Octave). */
static const char *lawp(gen *G, char *buf, int l, const char *what, double v)
{
    if (G->L->inline_values) return num(buf, v);
    snprintf(buf, 64, "%s_%s", G->lid[l], what);
    return buf;
}

/* The law's parameters as named constants (not for inline languages). */
static void law_params(gen *G, int l, const char *const *names, const double *v,
                       const char *const *comments, int n)
{
    if (G->L->inline_values) return;
    out(G, "\n");
    for (int i = 0; i < n; i++) {
        char nm[96];
        snprintf(nm, sizeof nm, "%s_%s", G->lid[l], names[i]);
        const_scalar(G, nm, "double", NUM(v[i]), comments[i]);
    }
}

static const char *const OUT_T[] = {"T", "zd"}, *const OUT_G[] = {"g0", "g1"},
                  *const OUT_CH[] = {"changed"}, *const OUT_TGT[] = {"T"};

/* changed = (mode != old), as a number */
static void law_changed(gen *G, int l)
{
    char c[96];
    snprintf(c, sizeof c, "%s%sold", MODE(l), G->L->ne);
    let(G, NULL, "changed", G->L->to_num, c);
}

static int emit_clutch(gen *G, int l, int node, const bg_law *L)
{
    const char *n = G->lid[l];
    char s1[96], kf[64], pk[64], tau[64], fn[96], fn2[96], doc[256];
    if (!sig_call(G, &L->sig, "0.0", s1, sizeof s1, bg_node_name(G->g, node))) return -1;
    int lag = L->p[2] > 0;
    static const char *const PN[] = {"KF", "PEAK", "TAU"};
    static const char *const PC[] = {"stuck-mode penalty slope, N*m*s/rad",
                                     "static / kinetic capacity ratio", "torque lag, s"};
    law_params(G, l, PN, L->p, PC, lag ? 3 : 2);
    lawp(G, kf, l, "KF", L->p[0]);
    lawp(G, pk, l, "PEAK", L->p[1]);
    lawp(G, tau, l, "TAU", L->p[2]);
    snprintf(fn, sizeof fn, "%s_target", n);
    snprintf(doc, sizeof doc, "Friction clutch %s (laws.c clutch_target): torque for slip speed w "
                              "(rad/s) in the current mode; free when the capacity is not positive",
             n);
    fn_begin(G, fn, OUT_TGT, 1, "t, w", doc, 1);
    let(G, "double", "cap", "%s", s1);
    if_(G, "%s(cap > 0)", G->L->not_);
    let(G, NULL, "T", "0.0");
    elif_(G, "%s == 1", MODE(l));
    let(G, NULL, "T", "cap");
    elif_(G, "%s == -1", MODE(l));
    let(G, NULL, "T", "-cap");
    else_(G);
    let(G, "double", "smax", "%s * cap", pk);
    let(G, NULL, "T", "%s * w", kf);
    if_(G, "T > smax");
    let(G, NULL, "T", "smax");
    elif_(G, "T < -smax");
    let(G, NULL, "T", "-smax");
    end_(G);
    end_(G);
    fn_end(G);

    snprintf(fn2, sizeof fn2, "%s_effort", n);
    fn_begin(G, fn2, OUT_T, 2, "t, w, z",
             lag ? "lagged clutch torque z (N*m): returns the torque and dz/dt"
                 : "clutch torque (N*m) and 0 (no state)",
             0);
    if (lag) {
        let(G, NULL, "zd", "(%s(t, w) - z) / %s", fn, tau);
        let(G, NULL, "T", "z");
    } else {
        let(G, NULL, "T", "%s(t, w)", fn);
    }
    fn_end(G);

    snprintf(fn2, sizeof fn2, "%s_roots", n);
    fn_begin(G, fn2, OUT_G, 2, "t, w, z",
             "slip: w crosses zero (lock-up); stuck: |kf*w| reaches the static limit", 1);
    if_(G, "%s == 1%s%s == -1", MODE(l), G->L->or_, MODE(l));
    let(G, NULL, "g0", "w");
    let(G, NULL, "g1", "w");
    else_(G);
    let(G, "double", "cap", "%s", s1);
    let(G, "double", "c0", "0.0");
    if_(G, "cap > 0");
    let(G, NULL, "c0", "cap");
    end_(G);
    let(G, "double", "smax", "%s * c0", pk);
    let(G, NULL, "g0", "%s * w - smax", kf);
    let(G, NULL, "g1", "%s * w + smax", kf);
    end_(G);
    fn_end(G);

    snprintf(fn2, sizeof fn2, "%s_event", n);
    fn_begin(G, fn2, OUT_CH, 1, "t, w, z", "mode update at a root or restart (laws.c clutch_event)",
             1);
    let(G, "int", "old", "%s", MODE(l));
    let(G, "double", "cap", "%s", s1);
    let(G, "double", "c0", "0.0");
    if_(G, "cap > 0");
    let(G, NULL, "c0", "cap");
    end_(G);
    let(G, "double", "smax", "%s * c0", pk);
    let(G, "double", "kfw", "%s * w", kf);
    if_(G, "%s == 1%sw <= 0", MODE(l), G->L->and_);
    let(G, NULL, MODE(l), "0");
    end_(G);
    if_(G, "%s == -1%sw >= 0", MODE(l), G->L->and_);
    let(G, NULL, MODE(l), "0");
    end_(G);
    if_(G, "%s == 0%s%s == 2", MODE(l), G->L->or_, MODE(l));
    let(G, NULL, MODE(l), "0");
    let(G, "double", "tol", "1e-9 * smax + 1e-12");
    if_(G, "kfw > smax + tol");
    let(G, NULL, MODE(l), "1");
    elif_(G, "kfw < -smax - tol");
    let(G, NULL, MODE(l), "-1");
    end_(G);
    end_(G);
    law_changed(G, l);
    fn_end(G);
    return 0;
}

static void emit_owc(gen *G, int l, const bg_law *L)
{
    const char *n = G->lid[l];
    char ko[64], co[64], fn[96];
    static const char *const PN[] = {"KO", "CO"};
    static const char *const PC[] = {"ratchet stiffness, N*m/rad", "ratchet damping, N*m*s/rad"};
    law_params(G, l, PN, L->p, PC, 2);
    lawp(G, ko, l, "KO", L->p[0]);
    lawp(G, co, l, "CO", L->p[1]);
    snprintf(fn, sizeof fn, "%s_effort", n);
    fn_begin(G, fn, OUT_T, 2, "t, w, z",
             "one-way clutch (laws.c owc_eval): speed w (rad/s), ratchet angle z (rad); engaged: "
             "torque min(0, ko*z + co*w), dz/dt = w; free: 0, 0",
             1);
    if_(G, "%s == 1", MODE(l));
    let(G, NULL, "zd", "w");
    let(G, NULL, "T", "%s * z + %s * w", ko, co);
    if_(G, "%s(T < 0)", G->L->not_);
    let(G, NULL, "T", "0.0");
    end_(G);
    end_(G);
    fn_end(G);
    snprintf(fn, sizeof fn, "%s_roots", n);
    fn_begin(G, fn, OUT_G, 2, "t, w, z", "engaged: z and the torque reach zero; free: w does", 1);
    if_(G, "%s == 1", MODE(l));
    let(G, NULL, "g0", "z");
    let(G, NULL, "g1", "%s * z + %s * w", ko, co);
    else_(G);
    let(G, NULL, "g0", "w");
    let(G, NULL, "g1", "w");
    end_(G);
    fn_end(G);
    snprintf(fn, sizeof fn, "%s_event", n);
    fn_begin(G, fn, OUT_CH, 1, "t, w, z",
             "engaged -> free when z >= 0 and w > 0; free -> engaged when w < 0", 1);
    let(G, "int", "old", "%s", MODE(l));
    if_(G, "%s == 1%sz >= 0%sw > 0", MODE(l), G->L->and_, G->L->and_);
    let(G, NULL, MODE(l), "0");
    elif_(G, "%s == 0%sw < 0", MODE(l), G->L->and_);
    let(G, NULL, MODE(l), "1");
    end_(G);
    law_changed(G, l);
    fn_end(G);
}

/* A law's functions NAME_effort (torque, dz/dt), NAME_roots (two root
** functions), NAME_event (mode update; 1 when it changed). */
static int law(gen *G, int l)
{
    int node;
    const bg_law *L = bg_law_at(G->p, l, &node, NULL);
    const char *n = G->lid[l], *cls = L->cls->name;
    char s1[96], s2[96], fn[96];
    snprintf(fn, sizeof fn, "%s_effort", n);
    if (strncmp(cls, "clutch", 6) == 0) return emit_clutch(G, l, node, L);
    if (strcmp(cls, "one_way_clutch") == 0) {
        emit_owc(G, l, L);
    } else if (strcmp(cls, "load_torque") == 0) {
        if (!sig_call(G, &L->sig, "1.0", s1, sizeof s1, bg_node_name(G->g, node))) return -1;
        fn_begin(G, fn, OUT_T, 2, "t, w, z",
                 "load torque (N*m) into the element at speed w: T0*ramp(t) + c1*w + c2*w|w|", 0);
        let(G, NULL, "T", "%s * %s + %s * w + %s * w * %s(w)", NUM(L->p[0]), s1, NUM(L->p[1]),
            NUM(L->p[2]), G->L->abs);
        fn_end(G);
    } else if (strcmp(cls, "motor_pi") == 0) {
        if (!sig_call(G, &L->sig, "0.0", s1, sizeof s1, bg_node_name(G->g, node))) return -1;
        if (!sig_call(G, &L->sig2, "0.0", s2, sizeof s2, bg_node_name(G->g, node))) return -1;
        fn_begin(G, fn, OUT_T, 2, "t, w, z",
                 "speed-governed motor: delivered T_ff + kp*(w_ref - w) + ki*z (clamped), z' = "
                 "w_ref - w; the element absorbs -T",
                 0);
        let(G, "double", "err", "%s - w", s2);
        let(G, NULL, "zd", "err");
        let(G, "double", "Td", "%s + %s * err + %s * z", s1, NUM(L->p[0]), NUM(L->p[1]));
        if (L->p[2] > 0) {
            if_(G, "Td > %s", NUM(L->p[2]));
            let(G, NULL, "Td", "%s", NUM(L->p[2]));
            elif_(G, "Td < -%s", NUM(L->p[2]));
            let(G, NULL, "Td", "-%s", NUM(L->p[2]));
            end_(G);
        }
        let(G, NULL, "T", "-Td");
        fn_end(G);
    } else if (strcmp(cls, "quadratic_torque") == 0) {
        fn_begin(G, fn, OUT_T, 2, "t, w, z", "quadratic speed-dependent torque", 0);
        let(G, "double", "u", "w / %s", NUM(L->p[1]));
        let(G, NULL, "T", "-%s * u * u", NUM(L->p[0]));
        fn_end(G);
    }
    return 0;
}

/* ---- the Python and Octave drivers (sim.c) ---------------------------------- */

static const char PY_DRIVER[] =
    "\n\n# ---- driver (sim.c) ---------------------------------------------------------\n"
    "\n"
    "class BDF2(BDF):\n"
    "    \"\"\"SciPy's BDF with its order limited to MAX_ORDER, as shiftlab limits CVODES\n"
    "    (sim.c: BDF orders above 2 are not A-stable). SciPy reads the module constant\n"
    "    MAX_ORDER at every step.\"\"\"\n"
    "\n"
    "    def _step_impl(self):\n"
    "        saved = _bdf.MAX_ORDER\n"
    "        _bdf.MAX_ORDER = MAX_ORDER\n"
    "        try:\n"
    "            return super()._step_impl()\n"
    "        finally:\n"
    "            _bdf.MAX_ORDER = saved\n"
    "\n"
    "\n"
    "_root_cache = [None, None, None]\n"
    "\n"
    "\n"
    "def root_values(t, x):\n"
    "    \"\"\"roots(t, x), cached: solve_ivp calls each event function at the same point.\"\"\"\n"
    "    key = x.tobytes()\n"
    "    if _root_cache[0] != t or _root_cache[1] != key:\n"
    "        _root_cache[0], _root_cache[1], _root_cache[2] = t, key, roots(t, x)\n"
    "    return _root_cache[2]\n"
    "\n"
    "\n"
    "# Per segment: the sign of each root function at the segment start or, when it is\n"
    "# zero there, the sign it takes first (CVODE ignores a root that starts at zero\n"
    "# until it leaves zero). A root fires when its sign differs from this one.\n"
    "seg_sign = [0] * NROOTS\n"
    "\n"
    "\n"
    "def _event(i):\n"
    "    def ev(t, x):\n"
    "        g = root_values(t, x)[i]\n"
    "        s = seg_sign[i]\n"
    "        if s == 0:\n"
    "            if g == 0:\n"
    "                return 1.0\n"
    "            s = seg_sign[i] = 1 if g > 0 else -1\n"
    "        return s * g\n"
    "    ev.terminal = True\n"
    "    ev.direction = -1\n"
    "    return ev\n"
    "\n"
    "\n"
    "EVENTS = [_event(i) for i in range(NROOTS)]\n"
    "\n"
    "\n"
    "def crossed(g, s):\n"
    "    return g != 0 and (s == 0 or (g > 0) != (s > 0))\n"
    "\n"
    "\n"
    "def past_root(sol, t, x, i):\n"
    "    \"\"\"The first point past root i's crossing, where sim.c applies the mode\n"
    "    update (CVODE reports a root at the end of its bracket, where g_i has changed\n"
    "    sign): from the located root along the last step's interpolant, in steps\n"
    "    growing from 100 ulp. (t, x) itself when the root only touched zero.\"\"\"\n"
    "    s = seg_sign[i]\n"
    "    if crossed(roots(t, x)[i], s):\n"
    "        return t, x\n"
    "    ip = sol.sol.interpolants[-1]\n"
    "    dt = 100 * 2.220446049250313e-16 * (abs(t) + 1.0)\n"
    "    while True:\n"
    "        t1 = min(t + dt, ip.t_max)\n"
    "        x1 = ip(t1)\n"
    "        if crossed(roots(t1, x1)[i], s):\n"
    "            return t1, x1\n"
    "        if t1 >= ip.t_max:\n"
    "            return t, x\n"
    "        dt *= 2\n"
    "\n"
    "\n"
    "def simulate(stats):\n"
    "    \"\"\"Integrates from T0 to T_END; returns the output rows (uniform grid).\"\"\"\n"
    "    method = BDF2 if MAX_ORDER < 5 else 'BDF'\n"
    "    t, x = T0, np.array(X0, dtype=float)\n"
    "    events(t, x)\n"
    "    rows = [sample(t, x)]\n"
    "    nout = int(math.floor((T_END - T0) / DT_OUT + 1e-9))\n"
    "    k, bi = 1, 0\n"
    "    while bi < len(BREAKS) and BREAKS[bi] <= T0 + 1e-12:\n"
    "        bi += 1\n"
    "    last_root_t, repeats = None, 0\n"
    "    while k <= nout:\n"
    "        tstop = BREAKS[bi] if bi < len(BREAKS) and BREAKS[bi] < T_END else T_END\n"
    "        seg_sign[:] = [int(g > 0) - int(g < 0) for g in roots(t, x)]\n"
    "        _root_cache[0] = None\n"
    "        sol = solve_ivp(model, (t, tstop), x, method=method, rtol=RTOL, atol=ATOL,\n"
    "                        max_step=MAX_STEP if MAX_STEP > 0 else np.inf,\n"
    "                        events=EVENTS if NROOTS else None, dense_output=True)\n"
    "        if sol.status < 0:\n"
    "            raise RuntimeError('solver failed at t = %.6g s: %s' % (sol.t[-1], sol.message))\n"
    "        stats['steps'] += len(sol.t) - 1\n"
    "        stats['rhs_evals'] += sol.nfev\n"
    "        stats['jac_evals'] += sol.njev\n"
    "        t1, x1 = sol.t[-1], sol.y[:, -1]\n"
    "        root = -1\n"
    "        if sol.status == 1:\n"
    "            hit = [i for i in range(NROOTS) if len(sol.t_events[i])]\n"
    "            root = min(hit, key=lambda i: sol.t_events[i][0])\n"
    "            t1, x1 = past_root(sol, t1, x1, root)\n"
    "        ks = []\n"
    "        while k <= nout:\n"
    "            tk = T0 + k * DT_OUT\n"
    "            if tk > t1 + 1e-12 * (1 + abs(t1)):\n"
    "                break\n"
    "            ks.append(min(tk, t1))\n"
    "            k += 1\n"
    "        if ks:\n"
    "            Y = sol.sol(np.array(ks))\n"
    "            rows.extend(sample(tk, Y[:, j]) for j, tk in enumerate(ks))\n"
    "        if root >= 0:\n"
    "            stats['root_events'] += 1\n"
    "            repeats = repeats + 1 if last_root_t is not None and t1 - last_root_t < 1e-10 else 0\n"
    "            if repeats > 1000:\n"
    "                raise RuntimeError('event chattering at t = %.9g s (root %d)' % (t1, root))\n"
    "            last_root_t = t1\n"
    "            events(t1, x1)\n"
    "        else:\n"
    "            if bi < len(BREAKS) and abs(t1 - BREAKS[bi]) < 1e-9 * (1 + abs(t1)):\n"
    "                bi += 1\n"
    "                while bi < len(BREAKS) and BREAKS[bi] <= t1 + 1e-12:\n"
    "                    bi += 1\n"
    "                events(t1, x1)\n"
    "            if t1 >= T_END:\n"
    "                t, x = t1, x1\n"
    "                break\n"
    "        t, x = t1, x1\n"
    "    while k <= nout:\n"
    "        rows.append(sample(min(T0 + k * DT_OUT, t), x))\n"
    "        k += 1\n"
    "    return rows\n"
    "\n"
    "\n"
    "def main(argv):\n"
    "    global MAX_ORDER\n"
    "    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])\n"
    "    ap.add_argument('-o', '--output', default='trajectory.csv', help='CSV file to write')\n"
    "    ap.add_argument('--stats', action='store_true', help='print solve statistics as JSON')\n"
    "    ap.add_argument('--max-order', type=int, default=MAX_ORDER, help='BDF order limit (1-5)')\n"
    "    a = ap.parse_args(argv)\n"
    "    MAX_ORDER = max(1, min(5, a.max_order))\n"
    "    stats = {'steps': 0, 'rhs_evals': 0, 'jac_evals': 0, 'root_events': 0}\n"
    "    c0, w0 = time.process_time(), time.perf_counter()\n"
    "    rows = simulate(stats)\n"
    "    stats['solve_cpu_s'] = time.process_time() - c0\n"
    "    stats['solve_wall_s'] = time.perf_counter() - w0\n"
    "    with open(a.output, 'w') as fp:\n"
    "        fp.write(','.join(COLUMNS) + '\\n')\n"
    "        for r in rows:\n"
    "            fp.write(','.join('%.9g' % v for v in r) + '\\n')\n"
    "    if a.stats:\n"
    "        print(json.dumps(stats))\n"
    "    return 0\n"
    "\n"
    "\n"
    "if __name__ == '__main__':\n"
    "    sys.exit(main(sys.argv[1:]))\n";

static const char OCT_DRIVER[] =
    "\n% ---- driver (sim.c) -----------------------------------------------------------\n"
    "\n"
    "function xd = rhs(t, x)\n"
    "  global NRHS\n"
    "  NRHS = NRHS + 1;\n"
    "  xd = model(t, x, 0);\n"
    "end\n"
    "\n"
    "function [value, isterminal, direction] = ode_events(t, x)\n"
    "  % Per segment, SEG_SIGN holds the sign of each root function at the segment\n"
    "  % start or, when it is zero there, the sign it takes first (CVODE ignores a\n"
    "  % root that starts at zero until it leaves zero). A root fires when its sign\n"
    "  % differs from this one: value = SEG_SIGN .* g decreasing through zero.\n"
    "  global SEG_SIGN\n"
    "  g = roots_(t, x);\n"
    "  z = SEG_SIGN == 0 & g ~= 0;\n"
    "  SEG_SIGN(z) = sign(g(z));\n"
    "  value = SEG_SIGN .* g;\n"
    "  value(SEG_SIGN == 0) = 1;\n"
    "  isterminal = ones(numel(value), 1);\n"
    "  direction = -ones(numel(value), 1);\n"
    "end\n"
    "\n"
    "function c = crossed(g, s0)\n"
    "  c = g ~= 0 && (s0 == 0 || sign(g) ~= s0);\n"
    "end\n"
    "\n"
    "function y = hermite(ta, ya, fa, tb, yb, fb, t)\n"
    "  % cubic Hermite interpolant between two solver points (values and slopes)\n"
    "  h = tb - ta;\n  s = (t - ta) / h;\n"
    "  y = (2*s^3 - 3*s^2 + 1) * ya + (s^3 - 2*s^2 + s) * h * fa ...\n"
    "      + (-2*s^3 + 3*s^2) * yb + (s^3 - s^2) * h * fb;\n"
    "end\n"
    "\n"
    "function [t1, x1] = past_root(tt, yy, te, ye, i, s0)\n"
    "  % The first point past root i's crossing, where sim.c applies the mode update\n"
    "  % (CVODE reports a root at the end of its bracket, where g_i has changed sign).\n"
    "  % ode15s locates events by linear interpolation between output points; refine\n"
    "  % by bisection on the cubic Hermite interpolant of the bracketing points.\n"
    "  a = find(tt <= te, 1, 'last');\n  b = find(tt > te, 1, 'first');\n"
    "  t1 = te; x1 = ye(:);\n"
    "  if isempty(a) || isempty(b)\n    return;\n  end\n"
    "  ta = tt(a); ya = yy(a, :)'; tb = tt(b); yb = yy(b, :)';\n"
    "  fa = model(ta, ya, 0); fb = model(tb, yb, 0);\n"
    "  ga = roots_(ta, ya); gb = roots_(tb, yb);\n"
    "  if crossed(ga(i), s0) || ~crossed(gb(i), s0)\n    return;\n  end\n"
    "  lo = ta; hi = tb;\n"
    "  while hi - lo > 100 * eps * (abs(hi) + 1)\n"
    "    mid = 0.5 * (lo + hi);\n"
    "    g = roots_(mid, hermite(ta, ya, fa, tb, yb, fb, mid));\n"
    "    if crossed(g(i), s0)\n      hi = mid;\n    else\n      lo = mid;\n    end\n"
    "  end\n"
    "  t1 = hi; x1 = hermite(ta, ya, fa, tb, yb, fb, hi);\n"
    "end\n"
    "\n"
    "function [rows, st] = simulate_case()\n"
    "  % Integrates from T0 to T_END; returns the output rows on the uniform grid.\n"
    "  global MODE T0 T_END DT_OUT RTOL ATOL MAX_STEP MAX_ORDER BREAKS X0 NCOLS SEG_SIGN NRHS\n"
    "  st = struct('points', 0, 'rhs_evals', 0, 'root_events', 0);\n"
    "  NRHS = 0;\n"
    "  t = T0; x = X0(:);\n"
    "  events_(t, x);\n"
    "  nout = floor((T_END - T0) / DT_OUT + 1e-9);\n"
    "  rows = zeros(nout + 1, NCOLS);\n"
    "  rows(1, :) = model(t, x, 2);\n"
    "  k = 1; bi = 1;\n"
    "  while bi <= numel(BREAKS) && BREAKS(bi) <= T0 + 1e-12\n    bi = bi + 1;\n  end\n"
    "  opts = odeset('RelTol', RTOL, 'AbsTol', ATOL(:), 'MaxOrder', MAX_ORDER, ...\n"
    "                'Events', @ode_events);\n"
    "  if MAX_STEP > 0\n    opts = odeset(opts, 'MaxStep', MAX_STEP);\n  end\n"
    "  while k <= nout\n"
    "    if bi <= numel(BREAKS) && BREAKS(bi) < T_END\n      tstop = BREAKS(bi);\n"
    "    else\n      tstop = T_END;\n    end\n"
    "    SEG_SIGN = sign(roots_(t, x));\n"
    "    tg = T0 + (k:nout) * DT_OUT;\n"
    "    tg = tg(tg > t + 1e-12 * (1 + abs(t)) & tg < tstop - 1e-12 * (1 + abs(tstop)));\n"
    "    [tt, yy, te, ye, ie] = ode15s(@rhs, [t, tg, tstop], x, opts);\n"
    "    st.points = st.points + numel(tt) - 1;\n"
    "    root = 0;\n"
    "    if ~isempty(ie)\n"
    "      root = ie(1);\n"
    "      [t1, x1] = past_root(tt, yy, te(1), ye(1, :), root, SEG_SIGN(root));\n"
    "    else\n"
    "      t1 = tt(end); x1 = yy(end, :)';\n"
    "    end\n"
    "    % grid points reached: the requested output times, else interpolated;\n"
    "    % j walks forward through tt (the grid and tt both increase), so the\n"
    "    % segment's rows cost linear time\n"
    "    j = 1; ntt = numel(tt);\n"
    "    while k <= nout\n"
    "      tk = T0 + k * DT_OUT;\n"
    "      if tk > t1 + 1e-12 * (1 + abs(t1))\n        break;\n      end\n"
    "      tk = min(tk, t1);\n"
    "      tol = 1e-12 * (1 + abs(tk));\n"
    "      while j < ntt && tt(j) < tk - tol\n        j = j + 1;\n      end\n"
    "      if abs(tt(j) - tk) <= tol\n        xk = yy(j, :)';\n"
    "      elseif tk >= t1 || tt(j) < tk || j == 1\n        xk = x1;\n"
    "      else\n"
    "        a = j - 1; b = j;\n"
    "        xk = hermite(tt(a), yy(a, :)', model(tt(a), yy(a, :)', 0), ...\n"
    "                     tt(b), yy(b, :)', model(tt(b), yy(b, :)', 0), tk);\n"
    "      end\n"
    "      rows(k + 1, :) = model(tk, xk, 2);\n"
    "      k = k + 1;\n"
    "    end\n"
    "    if root > 0\n"
    "      st.root_events = st.root_events + 1;\n"
    "      events_(t1, x1);\n"
    "    else\n"
    "      if bi <= numel(BREAKS) && abs(t1 - BREAKS(bi)) < 1e-9 * (1 + abs(t1))\n"
    "        bi = bi + 1;\n"
    "        while bi <= numel(BREAKS) && BREAKS(bi) <= t1 + 1e-12\n          bi = bi + 1;\n        end\n"
    "        events_(t1, x1);\n"
    "      end\n"
    "      if t1 >= T_END\n        t = t1; x = x1;\n        break;\n      end\n"
    "    end\n"
    "    t = t1; x = x1;\n"
    "  end\n"
    "  while k <= nout\n"
    "    rows(k + 1, :) = model(min(T0 + k * DT_OUT, t), x, 2);\n    k = k + 1;\n"
    "  end\n"
    "  st.rhs_evals = NRHS;\n"
    "end\n"
    "\n"
    "% ---- main --------------------------------------------------------------------\n"
    "\n"
    "if exist('argv')\n  args = argv();\nelse\n  args = {};  % MATLAB: set outfile below\nend\n"
    "outfile = 'trajectory.csv'; want_stats = false;\n"
    "for ai = 1:numel(args)\n"
    "  if strcmp(args{ai}, '-o') && ai < numel(args)\n    outfile = args{ai + 1};\n"
    "  elseif strcmp(args{ai}, '--stats')\n    want_stats = true;\n  end\n"
    "end\n"
    "c0 = cputime(); w0 = tic();\n"
    "[rows, st] = simulate_case();\n"
    "st.solve_cpu_s = cputime() - c0;\n"
    "st.solve_wall_s = toc(w0);\n"
    "fid = fopen(outfile, 'w');\n"
    "if fid < 0\n  error('cannot write %s', outfile);\nend\n"
    "fprintf(fid, '%s\\n', strjoin(COLUMNS, ','));\n"
    "fmt = [repmat('%.9g,', 1, NCOLS - 1), '%.9g\\n'];\n"
    "fprintf(fid, fmt, rows');\n"
    "fclose(fid);\n"
    "if want_stats\n"
    "  fprintf('{\"output_points\": %d, \"rhs_evals\": %d, \"root_events\": %d, \"solve_cpu_s\": %.6g, "
    "\"solve_wall_s\": %.6g}\\n', ...\n"
    "         st.points, st.rhs_evals, st.root_events, st.solve_cpu_s, st.solve_wall_s);\n"
    "end\n";


/* ---- the C driver (sim.c, with CVODES) ------------------------------------ */

static const char C_DRIVER[] =
    "\n/* ---- output rows: 9 significant digits, as shiftlab writes them --------- */\n"
    "\n"
    "static char *digits_back(char *end, unsigned long long n, int mindigits)\n"
    "{\n"
    "    char *p = end;\n"
    "    do {\n"
    "        *--p = (char)('0' + n % 10);\n"
    "        n /= 10;\n"
    "    } while (n);\n"
    "    while (end - p < mindigits) *--p = '0';\n"
    "    return p;\n"
    "}\n"
    "\n"
    "/* %.9g without trailing zeros (shiftlab's sl_fmt_g9): returns the length */\n"
    "static int fmt_g9(char *out, double v)\n"
    "{\n"
    "    static const double P10[] = {1e-4, 1e-3, 1e-2, 1e-1, 1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6,\n"
    "                                 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16};\n"
    "    if (!isfinite(v)) { memcpy(out, \"nan\", 3); return 3; }\n"
    "    if (v == 0) { out[0] = '0'; return 1; }\n"
    "    double a = fabs(v);\n"
    "    int w = 0;\n"
    "    if (v < 0) out[w++] = '-';\n"
    "    if (a < 1e-4 || a >= 1e9) {\n"
    "        int ex = (int)floor(log10(a));\n"
    "        unsigned long long n = (unsigned long long)llround(a / pow(10, ex) * 1e8);\n"
    "        if (n >= 1000000000ULL) { n /= 10; ex++; }\n"
    "        char tmp[24], *end = tmp + sizeof tmp, *p = digits_back(end, n, 9);\n"
    "        int last = (int)(end - p);\n"
    "        while (last > 1 && p[last - 1] == '0') last--;\n"
    "        out[w++] = p[0];\n"
    "        if (last > 1) {\n"
    "            out[w++] = '.';\n"
    "            memcpy(out + w, p + 1, (size_t)(last - 1));\n"
    "            w += last - 1;\n"
    "        }\n"
    "        return w + snprintf(out + w, 8, \"e%c%02d\", ex < 0 ? '-' : '+', ex < 0 ? -ex : ex);\n"
    "    }\n"
    "    int e10 = -4;\n"
    "    while (e10 < 8 && a >= P10[e10 + 5]) e10++;\n"
    "    int d = 8 - e10;\n"
    "    if (d < 0) d = 0;\n"
    "    if (d > 12) d = 12;\n"
    "    unsigned long long n = (unsigned long long)llround(a * P10[d + 4]);\n"
    "    char tmp[32], *end = tmp + sizeof tmp, *p = digits_back(end, n, d + 1);\n"
    "    int len = (int)(end - p), ip = len - d, last = len;\n"
    "    memcpy(out + w, p, (size_t)ip);\n"
    "    w += ip;\n"
    "    while (last > ip && p[last - 1] == '0') last--;\n"
    "    if (last > ip) {\n"
    "        out[w++] = '.';\n"
    "        memcpy(out + w, p + ip, (size_t)(last - ip));\n"
    "        w += last - ip;\n"
    "    }\n"
    "    return w;\n"
    "}\n"
    "\n"
    "typedef struct output {\n"
    "    FILE *fp;          /* NULL: rows are sampled, not written (--no-output) */\n"
    "    char buf[1 << 16];\n"
    "    size_t len;\n"
    "    double check;      /* a sum of the rows, so --no-output still samples */\n"
    "    long rows;\n"
    "} output;\n"
    "\n"
    "static void put_row(output *o, double t, const double *x)\n"
    "{\n"
    "    double r[NCOLS];\n"
    "    model(t, x, 2, r);\n"
    "    o->rows++;\n"
    "    if (!o->fp) {\n"
    "        for (int i = 0; i < NCOLS; i++) o->check += r[i];\n"
    "        return;\n"
    "    }\n"
    "    if (o->len + 40 * NCOLS > sizeof o->buf) {\n"
    "        fwrite(o->buf, 1, o->len, o->fp);\n"
    "        o->len = 0;\n"
    "    }\n"
    "    char *b = o->buf + o->len;\n"
    "    int w = 0;\n"
    "    for (int i = 0; i < NCOLS; i++) {\n"
    "        w += fmt_g9(b + w, r[i]);\n"
    "        b[w++] = i + 1 < NCOLS ? ',' : '\\n';\n"
    "    }\n"
    "    o->len += (size_t)w;\n"
    "}\n"
    "\n"
    "/* ---- integration (sim.c) ------------------------------------------------- */\n"
    "\n"
    "static int f_rhs(realtype t, N_Vector y, N_Vector yd, void *ud)\n"
    "{\n"
    "    (void)ud;\n"
    "    double *d = N_VGetArrayPointer(yd);\n"
    "    model(t, N_VGetArrayPointer(y), 0, d);\n"
    "    for (int i = 0; i < NX; i++)\n"
    "        if (!isfinite(d[i])) return 1; /* recoverable: CVODE cuts the step */\n"
    "    return 0;\n"
    "}\n"
    "\n"
    "static int f_roots(realtype t, N_Vector y, realtype *g, void *ud)\n"
    "{\n"
    "    (void)ud;\n"
    "    roots(t, N_VGetArrayPointer(y), g);\n"
    "    return 0;\n"
    "}\n"
    "\n"
    "static double cpu_s(void)\n"
    "{\n"
    "    struct timespec ts;\n"
    "    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);\n"
    "    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;\n"
    "}\n"
    "\n"
    "/* Page faults so far (a first touch of a fresh page; --stats reports the solve's) */\n"
    "static long minflt(void)\n"
    "{\n"
    "    struct rusage u;\n"
    "    getrusage(RUSAGE_SELF, &u);\n"
    "    return u.ru_minflt;\n"
    "}\n"
    "\n"
    "static double wall_s(void)\n"
    "{\n"
    "    struct timespec ts;\n"
    "    clock_gettime(CLOCK_MONOTONIC, &ts);\n"
    "    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;\n"
    "}\n"
    "\n"
    "static int fail(const char *what, double t)\n"
    "{\n"
    "    fprintf(stderr, \"solver failed at t = %.6g s: %s\\n\", t, what);\n"
    "    return 3;\n"
    "}\n"
    "\n"
    "/* Grid points k.. up to time t (all remaining, clamped to t, when flush),\n"
    "** interpolated by CVodeGetDky. */\n"
    "static void emit(void *mem, N_Vector yi, double t, int flush, long *k, long nout, output *o)\n"
    "{\n"
    "    while (*k <= nout) {\n"
    "        double tk = T0 + (double)*k * DT_OUT;\n"
    "        if (!flush && tk > t + 1e-12 * (1 + fabs(t))) break;\n"
    "        if (tk > t) tk = t;\n"
    "        CVodeGetDky(mem, tk, 0, yi);\n"
    "        put_row(o, tk, N_VGetArrayPointer(yi));\n"
    "        (*k)++;\n"
    "    }\n"
    "}\n"
    "\n"
    "static int simulate(output *o, long *st)\n"
    "{\n"
    "    SUNContext sctx;\n"
    "    if (SUNContext_Create(NULL, &sctx) != 0) return fail(\"no SUNDIALS context\", T0);\n"
    "    N_Vector y = N_VNew_Serial(NX, sctx), yi = N_VNew_Serial(NX, sctx);\n"
    "    N_Vector av = N_VNew_Serial(NX, sctx);\n"
    "    memcpy(N_VGetArrayPointer(y), X0, sizeof X0);\n"
    "    memcpy(N_VGetArrayPointer(av), ATOL, sizeof ATOL);\n"
    "    void *mem = CVodeCreate(CV_BDF, sctx);\n"
    "    SUNMatrix A = SUNDenseMatrix(NX, NX, sctx);\n"
    "    SUNLinearSolver LS = SUNLinSol_Dense(y, A, sctx);\n"
    "    if (!mem || !A || !LS || CVodeInit(mem, f_rhs, T0, y) != CV_SUCCESS ||\n"
    "        CVodeSVtolerances(mem, RTOL, av) != CV_SUCCESS ||\n"
    "        CVodeSetLinearSolver(mem, LS, A) != CV_SUCCESS)\n"
    "        return fail(\"cannot set up CVODES\", T0);\n"
    "    long budget = MAX_STEPS > 0 ? MAX_STEPS : 500000;\n"
    "    CVodeSetMaxNumSteps(mem, budget);\n"
    "    if (MAX_STEP > 0) CVodeSetMaxStep(mem, MAX_STEP);\n"
    "    CVodeSetMaxErrTestFails(mem, 20);\n"
    "    CVodeSetMaxConvFails(mem, 50);\n"
    "    CVodeSetMaxOrd(mem, MAX_ORDER);\n"
    "    CVodeSetNoInactiveRootWarn(mem);\n"
    "    if (NROOTS > 0) CVodeRootInit(mem, NROOTS, f_roots);\n"
    "    events(T0, N_VGetArrayPointer(y));\n"
    "    long nout = (long)floor((T_END - T0) / DT_OUT + 1e-9), k = 1, before = 0;\n"
    "    put_row(o, T0, N_VGetArrayPointer(y));\n"
    "    int bi = 0, rc = 0;\n"
    "    while (bi < NBREAKS && BREAKS[bi] <= T0 + 1e-12) bi++;\n"
    "    double t = T0;\n"
    "    while (k <= nout) {\n"
    "        while (bi < NBREAKS && BREAKS[bi] <= t + 1e-12 * (1 + fabs(t))) bi++;\n"
    "        double tstop = (bi < NBREAKS && BREAKS[bi] < T_END) ? BREAKS[bi] : T_END, tret;\n"
    "        CVodeSetStopTime(mem, tstop);\n"
    "        int flag = CVode(mem, tstop, y, &tret, CV_ONE_STEP);\n"
    "        long ns = 0;\n"
    "        CVodeGetNumSteps(mem, &ns);\n"
    "        if (flag < 0) { rc = fail(CVodeGetReturnFlagName(flag), tret); break; }\n"
    "        if (before + ns > budget) { rc = fail(\"step budget exhausted\", tret); break; }\n"
    "        t = tret;\n"
    "        emit(mem, yi, t, 0, &k, nout, o);\n"
    "        int restart = 0;\n"
    "        if (flag == CV_ROOT_RETURN) {\n"
    "            st[3]++;\n"
    "            events(t, N_VGetArrayPointer(y));\n"
    "            restart = 1;\n"
    "        } else if (flag == CV_TSTOP_RETURN) {\n"
    "            if (bi < NBREAKS && fabs(t - BREAKS[bi]) < 1e-9 * (1 + fabs(t))) {\n"
    "                bi++;\n"
    "                while (bi < NBREAKS && BREAKS[bi] <= t + 1e-12) bi++;\n"
    "                events(t, N_VGetArrayPointer(y));\n"
    "                restart = 1;\n"
    "            }\n"
    "            if (t >= T_END) break;\n"
    "        }\n"
    "        if (restart) {\n"
    "            long s1, r1, j1;\n"
    "            CVodeGetNumSteps(mem, &s1);\n"
    "            CVodeGetNumRhsEvals(mem, &r1);\n"
    "            CVodeGetNumJacEvals(mem, &j1);\n"
    "            st[0] += s1;\n"
    "            st[1] += r1;\n"
    "            st[2] += j1;\n"
    "            before += s1;\n"
    "            CVodeReInit(mem, t, y);\n"
    "        }\n"
    "    }\n"
    "    if (rc == 0) emit(mem, yi, t, 1, &k, nout, o);\n"
    "    long s1 = 0, r1 = 0, j1 = 0;\n"
    "    CVodeGetNumSteps(mem, &s1);\n"
    "    CVodeGetNumRhsEvals(mem, &r1);\n"
    "    CVodeGetNumJacEvals(mem, &j1);\n"
    "    st[0] += s1;\n"
    "    st[1] += r1;\n"
    "    st[2] += j1;\n"
    "    CVodeFree(&mem);\n"
    "    SUNLinSolFree(LS);\n"
    "    SUNMatDestroy(A);\n"
    "    N_VDestroy(y);\n"
    "    N_VDestroy(yi);\n"
    "    N_VDestroy(av);\n"
    "    SUNContext_Free(&sctx);\n"
    "    return rc;\n"
    "}\n"
    "\n"
    "int main(int argc, char **argv)\n"
    "{\n"
    "    const char *path = \"trajectory.csv\";\n"
    "    int stats = 0, write = 1;\n"
    "    for (int i = 1; i < argc; i++) {\n"
    "        if (strcmp(argv[i], \"-o\") == 0 && i + 1 < argc) path = argv[++i];\n"
    "        else if (strcmp(argv[i], \"--stats\") == 0) stats = 1;\n"
    "        else if (strcmp(argv[i], \"--no-output\") == 0) write = 0;\n"
    "        else {\n"
    "            fprintf(stderr, \"usage: %s [-o trajectory.csv] [--stats] [--no-output]\\n\", argv[0]);\n"
    "            return 2;\n"
    "        }\n"
    "    }\n"
    "    static output o;\n"
    "    char tmp[4096];\n"
    "    if (write) {\n"
    "        snprintf(tmp, sizeof tmp, \"%s.tmp\", path);\n"
    "        o.fp = fopen(tmp, \"w\");\n"
    "        if (!o.fp) {\n"
    "            fprintf(stderr, \"cannot write %s\\n\", tmp);\n"
    "            return 2;\n"
    "        }\n"
    "        for (int i = 0; i < NCOLS; i++) fprintf(o.fp, \"%s%c\", COLUMNS[i], i + 1 < NCOLS ? ',' : '\\n');\n"
    "    }\n"
    "    long st[4] = {0, 0, 0, 0}; /* steps, rhs evaluations, Jacobians, root events */\n"
    "    long f0 = minflt();\n"
    "    double c0 = cpu_s(), w0 = wall_s();\n"
    "    int rc = simulate(&o, st);\n"
    "    double cpu = cpu_s() - c0, wall = wall_s() - w0;\n"
    "    long faults = minflt() - f0;\n"
    "    if (o.fp) {\n"
    "        fwrite(o.buf, 1, o.len, o.fp);\n"
    "        if (fclose(o.fp) != 0 || rc != 0 || rename(tmp, path) != 0) {\n"
    "            remove(tmp);\n"
    "            if (rc == 0) fprintf(stderr, \"cannot write %s\\n\", path);\n"
    "            return rc ? rc : 2;\n"
    "        }\n"
    "    }\n"
    "    if (stats)\n"
    "        printf(\"{\\\"steps\\\": %ld, \\\"rhs_evals\\\": %ld, \\\"jac_evals\\\": %ld, \\\"root_events\\\": %ld, \"\n"
    "               \"\\\"rows\\\": %ld, \\\"solve_cpu_s\\\": %.6g, \\\"solve_wall_s\\\": %.6g, \\\"solve_minflt\\\": %ld, \"\n"
    "               \"\\\"check\\\": %.17g}\\n\",\n"
    "               st[0], st[1], st[2], st[3], o.rows, cpu, wall, faults, o.check);\n"
    "    return rc;\n"
    "}\n";

/* ---- model(), roots(), events() --------------------------------------------- */

/* r = [e0, e1, ...]: the result of model() for one value of what. */
static void result(gen *G, int n, char (*e)[160], const char *const *cmt, int row)
{
    const lang_def *L = G->L;
    for (int i = 0; i < n; i++) {
        const char *c = cmt ? cmt[i] : NULL;
        int pad = (int)(30 - strlen(e[i]));
        if (L->typed) {
            out(G, "        r[%d] = %s;", i, e[i]);
        } else if (L->blocks_end) {
            out(G, "      %s%s", e[i], row ? "," : ";");
        } else {
            out(G, "            %s,", e[i]);
        }
        if (c) out(G, "%*s%s %s", pad > 0 ? pad : 1, "", CM(G), c);
        out(G, "\n");
    }
}

static int model_fn(gen *G)
{
    const lang_def *L = G->L;
    char (*e)[160] = sl_calloc((size_t)(G->nx + G->nlaw + GB_NCOLS) + 1, sizeof *e);
    const char **cm = sl_calloc((size_t)(G->nx + GB_NCOLS) + 1, sizeof *cm);
    char (*dn)[96] = sl_calloc((size_t)G->nx + 1, sizeof *dn);
    out(G, "\n%s ---- state equations (the compiled bond graph) ---------------------------\n",
        CM(G));
    const char *doc = "State derivatives at (t, x) (what = 0), the laws' inputs (what = 1), or "
                      "an output row with the columns of trajectory.csv (what = 2).";
    if (L->typed) {
        out(G, "\n/* %s */\nstatic void model(double t, const double *x, int what, double *r)\n{\n",
            doc);
    } else if (L->blocks_end) {
        out(G, "\nfunction r = model(t, x, what)\n  %% %s\n  global MODE\n"
               "  if nargin < 3\n    what = 0;\n  end\n", doc);
    } else {
        out(G, "\n\ndef model(t, x, what=0):\n    \"\"\"%s\"\"\"\n", doc);
    }
    G->depth = 1;
    if (L->typed || L->blocks_end) {
        for (int i = 0; i < G->nx; i++) {
            const char *u = bg_state_unit(G->p, i);
            ind(G);
            out(G, "%s%s = %s%s  %s %s\n", L->typed ? "const double " : "", G->sid[i], IDX("x", i),
                SC(G), CM(G), u && *u ? u : "-");
        }
    } else {
        out(G, "    (");
        for (int i = 0; i < G->nx; i++) out(G, "%s%s", i ? ", " : "", G->sid[i]);
        out(G, "%s) = x.tolist()\n", G->nx == 1 ? "," : "");
    }
    int rc = equations(G);
    if (rc == 0) {
        for (int i = 0; i < G->nx; i++) {
            xdot_expr(G, i, e[i], sizeof e[i]);
            snprintf(dn[i], sizeof dn[i], "d(%s)/dt", bg_state_name(G->p, i));
            cm[i] = dn[i];
        }
        char (*lin)[160] = e + G->nx, (*row)[160] = lin + G->nlaw;
        for (int l = 0; l < G->nlaw; l++) snprintf(lin[l], 160, "in_%s", G->lid[l]);
        row_exprs(G, row);
        if (L->typed) {
            out(G, "    if (what == 0) {\n");
            result(G, G->nx, e, cm, 0);
            out(G, "        return;\n    }\n    if (what == 1) {\n");
            result(G, G->nlaw, lin, NULL, 0);
            out(G, "        return;\n    }\n");
            for (int i = 0; i < GB_NCOLS; i++)
                out(G, "    r[%d] = %s;  // %s\n", i, row[i], GB_COLUMNS[i]);
            out(G, "}\n");
        } else if (L->blocks_end) {
            out(G, "  if what == 0\n    r = [\n");
            result(G, G->nx, e, cm, 0);
            out(G, "    ];\n  elseif what == 1\n    r = [");
            for (int l = 0; l < G->nlaw; l++) out(G, "%s%s", l ? "; " : "", lin[l]);
            out(G, "];\n  else\n    r = [\n");
            result(G, GB_NCOLS, row, GB_COLUMNS, 1);
            out(G, "    ];\n  end\nend\n");
        } else {
            out(G, "    if what == 0:\n        return np.array([\n");
            result(G, G->nx, e, cm, 0);
            out(G, "        ])\n    if what == 1:\n        return (");
            for (int l = 0; l < G->nlaw; l++) out(G, "%s%s", l ? ", " : "", lin[l]);
            out(G, "%s)\n    return [\n", G->nlaw == 1 ? "," : "");
            for (int i = 0; i < GB_NCOLS; i++) {
                int pad = (int)(30 - strlen(row[i]));
                out(G, "        %s,%*s# %s\n", row[i], pad > 0 ? pad : 1, "", GB_COLUMNS[i]);
            }
            out(G, "    ]\n");
        }
    }
    G->depth = 0;
    free(e);
    free(cm);
    free(dn);
    return rc;
}

/* The law's state argument: x[zi], or 0 for a law without state. */
static const char *zarg(gen *G, int l, char *buf)
{
    if (G->lzi[l] < 0) return "0.0";
    return idx(buf, G, "x", G->lzi[l]);
}

static void roots_events(gen *G)
{
    const lang_def *L = G->L;
    const char *rname = L->blocks_end && !L->typed ? "roots_" : "roots";
    const char *ename = L->blocks_end && !L->typed ? "events_" : "events";
    char zb[64], args[160], fn[96], o0[32], o1[32];
    if (L->typed)
        out(G, "\n/* Root functions of the laws in the current modes. */\n"
               "static void %s(double t, const double *x, double *g)\n{\n"
               "    double lin[NLAW > 0 ? NLAW : 1];\n    model(t, x, 1, lin);\n", rname);
    else if (L->blocks_end)
        out(G, "\nfunction g = %s(t, x)\n  %% root functions of the laws in the current modes\n"
               "  lin = model(t, x, 1);\n", rname);
    else
        out(G, "\n\ndef %s(t, x):\n    \"\"\"Root functions of the laws in the current modes.\"\"\"\n"
               "    lin = model(t, x, 1)\n", rname);
    G->depth = 1;
    int r = 0;
    for (int l = 0; l < G->nlaw; l++) {
        const bg_law *B = bg_law_at(G->p, l, NULL, NULL);
        if (!B->cls->nroots) continue;
        if (L->typed) {
            snprintf(o0, sizeof o0, "g[%d]", r);
            snprintf(o1, sizeof o1, "g[%d]", r + 1);
        } else {
            snprintf(o0, sizeof o0, "g%d", r);
            snprintf(o1, sizeof o1, "g%d", r + 1);
        }
        const char *outs[2] = {o0, o1};
        snprintf(fn, sizeof fn, "%s_roots", G->lid[l]);
        snprintf(args, sizeof args, "t, %s, %s", IDX("lin", l), zarg(G, l, zb));
        call(G, NULL, outs, 2, fn, args);
        r += 2;
    }
    if (L->typed) {
        out(G, "}\n");
    } else {
        out(G, L->blocks_end ? "  g = [" : "    return (");
        for (int i = 0; i < r; i++) out(G, "%sg%d", i ? (L->blocks_end ? "; " : ", ") : "", i);
        out(G, "%s\n", L->blocks_end ? "];\nend" : r == 1 ? ",)" : ")");
    }
    if (L->typed)
        out(G, "\n/* Mode updates of every law at (t, x), as bg_events: the inputs are evaluated\n"
               "** first, in the current modes. Returns how many modes changed. */\n"
               "static int %s(double t, const double *x)\n{\n"
               "    double lin[NLAW > 0 ? NLAW : 1];\n    model(t, x, 1, lin);\n"
               "    double changed = 0;\n", ename);
    else if (L->blocks_end)
        out(G, "\nfunction changed = %s(t, x)\n  %% mode updates of every law at (t, x), as "
               "bg_events: the inputs are evaluated\n  %% first, in the current modes\n"
               "  lin = model(t, x, 1);\n  changed = 0;\n", ename);
    else
        out(G, "\n\ndef %s(t, x):\n    \"\"\"Mode updates of every law at (t, x), as bg_events: "
               "the inputs are\n    evaluated first, in the current modes. Returns how many "
               "modes changed.\"\"\"\n    lin = model(t, x, 1)\n    changed = 0\n", ename);
    for (int l = 0; l < G->nlaw; l++) {
        const bg_law *B = bg_law_at(G->p, l, NULL, NULL);
        if (!B->cls->event) continue;
        let(G, NULL, "changed", "changed + %s_event(t, %s, %s)", G->lid[l], IDX("lin", l),
            zarg(G, l, zb));
    }
    if (L->typed) out(G, "    return (int)changed;\n}\n");
    else if (L->blocks_end) out(G, "end\n");
    else out(G, "    return changed\n\n\ndef sample(t, x):\n    return model(t, x, 2)\n");
    G->depth = 0;
}

/* ---- the script ----------------------------------------------------------- */

static void preamble(gen *G)
{
    const sc_case *c = G->c;
    const lang_def *L = G->L;
    const char *about =
        "model() evaluates the same ops as the engine, in its order: e<b> and f<b> are\n"
        "the effort and the flow of bond b (N*m or N, rad/s or m/s), positive in the\n"
        "bond's power direction. The laws keep the engine's discrete modes, changed only\n"
        "at located roots and schedule breakpoints, after which the integration restarts.\n";
    char counts[200];
    snprintf(counts, sizeof counts,
             "bond graph: %d elements and junctions, %d bonds, %d states, %d root functions.\n",
             bg_node_count(G->g), bg_bond_count(G->g), G->nx, G->nroots);
    if (L->typed) {
        out(G, "/*\n** Case %s of shiftlab's double-planetary gearbox, as a standalone C program\n"
               "** (SUNDIALS CVODES, BDF, dense direct solver), integrated as shiftlab's sim.c\n"
               "** does: one-step mode, output on the uniform grid by CVodeGetDky, restarts at\n"
               "** the schedule breakpoints and located roots.\n**\n"
               "** Exported by shiftlab %s (`shiftlab export ... --format c`) from the compiled\n** %s",
            c->id, SL_VERSION, counts);
        for (const char *s = about; *s;) {
            const char *nl = strchr(s, '\n');
            out(G, "** %.*s\n", (int)(nl - s), s);
            s = nl + 1;
        }
        out(G, "**\n** Build (Debian: libsundials-dev):\n"
               "**   cc -O2 -o %s %s.c -lsundials_cvodes -lsundials_nvecserial \\\n"
               "**      -lsundials_sunmatrixdense -lsundials_sunlinsoldense -lm\n"
               "** Run: ./%s [-o trajectory.csv] [--stats] [--no-output]\n"
               "** --stats prints one JSON line: steps, evaluations, root events, and the CPU and\n"
               "** wall seconds of the solve (integration, output sampling and formatting; with\n"
               "** --no-output the rows are sampled but not formatted or written).\n*/\n",
            c->id, c->id, c->id);
        out(G, "#define _POSIX_C_SOURCE 200809L\n#include <math.h>\n#include <stdio.h>\n"
               "#include <stdlib.h>\n#include <string.h>\n#include <time.h>\n\n#include <sys/resource.h>\n\n"
               "#include <cvodes/cvodes.h>\n#include <nvector/nvector_serial.h>\n"
               "#include <sundials/sundials_context.h>\n#include <sunlinsol/sunlinsol_dense.h>\n"
               "#include <sunmatrix/sunmatrix_dense.h>\n\n"
               "#ifndef M_PI\n#define M_PI 3.14159265358979323846\n#endif\n\n");
        header(G);
    } else if (L->blocks_end) {
        out(G, "%% Case %s of shiftlab's double-planetary gearbox, as a standalone Octave/MATLAB\n"
               "%% model (ode15s).\n%%\n"
               "%% Exported by shiftlab %s (`shiftlab export ... --format octave`) from the compiled\n"
               "%% %s", c->id, SL_VERSION, counts);
        for (const char *s = about; *s;) {
            const char *nl = strchr(s, '\n');
            out(G, "%% %.*s\n", (int)(nl - s), s);
            s = nl + 1;
        }
        out(G, "%%\n%% Usage: octave --no-gui -q %s.m [-o trajectory.csv] [--stats]\n"
               "%% MATLAB: local functions must come last in a script there, so move the\n"
               "%% section \"main\" at the end to the top (the output file is then\n"
               "%% trajectory.csv in the current folder).\n%%\n", c->id);
        header(G);
        out(G, "1;  %% a script file, not a function file\n\n");
        out(G, "global MODE T0 T_END DT_OUT RTOL ATOL MAX_STEP MAX_STEPS MAX_ORDER BREAKS X0 NX "
               "NROOTS NLAW NCOLS SEG_SIGN NRHS\n");
    } else {
        out(G, "#!/usr/bin/env python3\n\"\"\"\n"
               "Case %s of shiftlab's double-planetary gearbox, as a standalone SciPy model.\n\n"
               "Exported by shiftlab %s (`shiftlab export ... --format python`) from the compiled\n"
               "%s%s\nUsage: python3 %s.py [-o trajectory.csv] [--stats] [--max-order N]\n\"\"\"\n",
            c->id, SL_VERSION, counts, about, c->id);
        out(G, "import argparse\nimport json\nimport math\nimport sys\nimport time\n\n"
               "import numpy as np\nfrom scipy.integrate import BDF, solve_ivp\n"
               "from scipy.integrate._ivp import bdf as _bdf\n\n");
        header(G);
    }
}

static int script(gen *G)
{
    preamble(G);
    settings(G);
    element_values(G);
    /* laws, then the model: both register the signals they call, which are
    ** written before them */
    sl_buf *saved = G->o, laws = {0}, body = {0};
    int rc = 0;
    G->o = &laws;
    out(G, "\n%s ---- laws (laws.c) and their modes ------------------------------------------\n",
        CM(G));
    for (int l = 0; l < G->nlaw && rc == 0; l++) rc = law(G, l);
    G->o = &body;
    if (rc == 0) rc = model_fn(G);
    if (rc == 0) roots_events(G);
    G->o = saved;
    if (rc == 0) {
        signals(G);
        sl_buf_put(G->o, laws.data, laws.len);
        sl_buf_put(G->o, body.data, body.len);
        const lang_def *L = G->L;
        out(G, "%s", L->typed ? C_DRIVER : L->blocks_end ? OCT_DRIVER : PY_DRIVER);
    }
    sl_buf_free(&laws);
    sl_buf_free(&body);
    return rc;
}
/* ---- public --------------------------------------------------------------- */

int export_lang(const char *name)
{
    if (!name) return 0;
    if (strcmp(name, "python") == 0 || strcmp(name, "py") == 0 || strcmp(name, "scipy") == 0)
        return EXPORT_PYTHON;
    if (strcmp(name, "octave") == 0 || strcmp(name, "matlab") == 0 || strcmp(name, "m") == 0)
        return EXPORT_OCTAVE;
    if (strcmp(name, "c") == 0 || strcmp(name, "C") == 0) return EXPORT_C;
    return 0;
}

int export_case(const sc_case *c, int lang, sl_buf *o, sl_err *e)
{
    if (lang != EXPORT_PYTHON && lang != EXPORT_OCTAVE && lang != EXPORT_C)
        return sl_seterr(e, SL_EXIT_INPUT, "export: unknown language %d (python, octave or c)",
                         lang);
    gb_model *M = sl_calloc(1, sizeof *M);
    if (gb_model_build(&c->P.gb, M, e) != 0) {
        free(M);
        return -1;
    }
    gen G;
    memset(&G, 0, sizeof G);
    G.L = &LANGS[lang];
    G.o = o;
    G.M = M;
    G.c = c;
    G.p = M->prog;
    G.g = M->g;
    G.e = e;
    int rc = setup(&G);
    if (rc == 0) {
        /* the capacity column needs the clutch schedule even without a clutch signal */
        bg_signal cap = sig_bind(M->s_cap);
        rc = add_sig(&G, &cap, "clutch capacity") < 0 ? -1 : 0;
    }
    if (rc == 0) rc = script(&G);
    gen_free(&G);
    gb_model_free(M);
    free(M);
    return rc;
}
