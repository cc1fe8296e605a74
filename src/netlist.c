/*
** netlist.c -- parser and evaluator of bond-graph netlists (see netlist.h and
** scenarios/models/README.md for the grammar).
**
** One statement per line; `#` starts a comment. Statements:
**   param NAME = EXPR
**   signal NAME = TYPE [ARGS] [key=EXPR ...]
**   law NAME = KIND key=EXPR ...
**   TYPE NAME [VALUE] [key=VALUE ...]        TYPE in I C R Se Sf TF GY 0 1
**   bond A -> B [-> C ...]
**   out NAME = LINEAR-EXPRESSION
** Names, laws and signals must be declared before they are used. Every check
** reports "file:line: ..." with SL_EXIT_INPUT.
*/
#include "netlist.h"

#include <ctype.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define MAXTOK 96

enum { LK_MSL, LK_QUAD, LK_CLUTCH, LK_OWC, LK_LOAD, LK_MOTOR };
enum { OF_FLOW, OF_EFFORT, OF_PHI, OF_POWER, OF_MODE, OF_CONST };

typedef struct nl_param {
    char *name, *text;
    int line;
} nl_param;

typedef struct nl_sigdef {
    char *name;
    sl_sig *s;
    int line;
} nl_sigdef;

typedef struct nl_lawdef {
    char *name;
    int kind;
    bg_law *law;        /* points into msl when kind == LK_MSL */
    law_msl *msl;
    int mode0;
    int node;           /* element using it, -1 */
    int line;
} nl_lawdef;

typedef struct nl_elem {
    char *name;
    int kind, node, line, nb, law;
} nl_elem;

typedef struct nl_term {
    int fn, node, law, quad;
    double coef;
} nl_term;

typedef struct nl_out {
    char *name;
    int n;
    nl_term t[8];
} nl_out;

struct nl_model {
    long ex_work;   /* expression evaluation budget: ${x} may expand many times */
    char *fname;
    bg_graph *g;
    bg_prog *p;
    nl_param *par;
    int npar;
    nl_sigdef *sig;
    int nsig;
    nl_lawdef *law;
    int nlaw;
    nl_elem *el;
    int nel;
    nl_out *out;
    int nout;
    int *qnode;          /* node integrated by each quadrature */
    int nq;
    double *xd;          /* scratch for nl_quad */
    int *inputs;
    sl_sig **insig;      /* each input's signal (borrowed from sig[]) */
    int nin;
    /* parse context */
    nl_lookup_fn lookup;
    void *lctx;
    int line;
    sl_err *e;
    nl_limits lim;
    long nstore, nstmt;  /* I/C elements and elements + bonds so far */
};

/* ---- small helpers ------------------------------------------------------ */

static int err(nl_model *m, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static int err(nl_model *m, const char *fmt, ...)
{
    char msg[900];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (m->line > 0) return sl_seterr(m->e, SL_EXIT_INPUT, "%s:%d: %s", m->fname, m->line, msg);
    return sl_seterr(m->e, SL_EXIT_INPUT, "%s: %s", m->fname, msg);
}

static int valid_name(const char *s)
{
    /* letters, digits, _ . - ; not a number, not starting with '-' */
    if (!*s || *s == '-' || *s == '.') return 0;
    int alpha = 0;
    for (const char *p = s; *p; p++) {
        if (!(isalnum((unsigned char)*p) || *p == '_' || *p == '.' || *p == '-')) return 0;
        if (isalpha((unsigned char)*p) || *p == '_') alpha = 1;
    }
    return alpha && !strstr(s, "->");
}

static int find_elem(const nl_model *m, const char *name)
{
    for (int i = 0; i < m->nel; i++)
        if (strcmp(m->el[i].name, name) == 0) return i;
    return -1;
}

static int find_sig(const nl_model *m, const char *name)
{
    for (int i = 0; i < m->nsig; i++)
        if (strcmp(m->sig[i].name, name) == 0) return i;
    return -1;
}

static int find_law(const nl_model *m, const char *name)
{
    for (int i = 0; i < m->nlaw; i++)
        if (strcmp(m->law[i].name, name) == 0) return i;
    return -1;
}

/* Any name already taken (elements, laws, signals share one namespace). */
static int name_taken(const nl_model *m, const char *name, int *line)
{
    int k;
    if ((k = find_elem(m, name)) >= 0) { *line = m->el[k].line; return 1; }
    if ((k = find_law(m, name)) >= 0) { *line = m->law[k].line; return 1; }
    if ((k = find_sig(m, name)) >= 0) { *line = m->sig[k].line; return 1; }
    return 0;
}

static int check_new_name(nl_model *m, const char *name)
{
    int line;
    if (!valid_name(name)) return err(m, "'%s' is not a valid name (letter or _ first, then "
                                         "letters, digits, _ . -)", name);
    if (name_taken(m, name, &line))
        return err(m, "duplicate name '%s' (first defined at line %d)", name, line);
    return 0;
}

/* ---- numeric expressions -------------------------------------------------
** sum := prod {(+|-) prod}; prod := unary {(*|/) unary}; unary := [-|+] pow;
** pow := atom [^ unary]; atom := NUMBER | ${name} | pi | sqrt(sum) | (sum). */

typedef struct ex {
    nl_model *m;
    const char *s;
    int depth, fail;
    int nest; /* parentheses and unary signs open: bounded against stack overflow */
} ex;

#define EX_MAX_NEST 64

static double ex_sum(ex *x);

static void ex_ws(ex *x)
{
    while (*x->s == ' ' || *x->s == '\t') x->s++;
}

static const char *param_text(nl_model *m, const char *name)
{
    const char *v = m->lookup ? m->lookup(m->lctx, name) : NULL;
    if (v) return v;
    for (int i = m->npar - 1; i >= 0; i--)
        if (strcmp(m->par[i].name, name) == 0) return m->par[i].text;
    return NULL;
}

static double eval_text(nl_model *m, const char *text, int depth, int *fail);

static double ex_atom(ex *x)
{
    ex_ws(x);
    const char *s = x->s;
    if (*s == '(') {
        x->s++;
        double v = ex_sum(x);
        ex_ws(x);
        if (*x->s != ')') {
            if (!x->fail) err(x->m, "missing ')' in expression");
            x->fail = 1;
            return 0;
        }
        x->s++;
        return v;
    }
    if (s[0] == '$' && s[1] == '{') {
        const char *end = strchr(s, '}');
        if (!end || end - s - 2 <= 0 || end - s - 2 >= MAXTOK) {
            if (!x->fail) err(x->m, "bad parameter reference '%.20s'", s);
            x->fail = 1;
            return 0;
        }
        char name[MAXTOK];
        snprintf(name, sizeof name, "%.*s", (int)(end - s - 2), s + 2);
        x->s = end + 1;
        const char *t = param_text(x->m, name);
        if (!t) {
            if (!x->fail)
                err(x->m, "parameter '%s' missing (define it in the scenario's [param] section or "
                          "with `param %s = VALUE`)", name, name);
            x->fail = 1;
            return 0;
        }
        if (x->depth > 16) {
            if (!x->fail) err(x->m, "parameter '%s': references nest too deep (a cycle?)", name);
            x->fail = 1;
            return 0;
        }
        int f = 0;
        /* each reference re-evaluates its text: bound the total work, or a
        ** few chained references blow up exponentially (found by fuzzing) */
        if (++x->m->ex_work > 100000) {
            if (!x->fail) err(x->m, "parameter expressions expand too much (more than 100000 "
                              "references)");
            x->fail = 1;
            return 0;
        }
        double v = eval_text(x->m, t, x->depth + 1, &f);
        if (f) x->fail = 1;
        return v;
    }
    if (strncmp(s, "pi", 2) == 0 && !isalnum((unsigned char)s[2])) {
        x->s += 2;
        return M_PI;
    }
    if (strncmp(s, "sqrt(", 5) == 0) {
        x->s += 4;
        double v = ex_atom(x);
        return sqrt(v);
    }
    char *end;
    double v = strtod(s, &end);
    if (end == s || isalpha((unsigned char)*end)) {
        if (!x->fail) err(x->m, "expected a number or ${param}, found '%.24s'", s);
        x->fail = 1;
        return 0;
    }
    x->s = end;
    return v;
}

static double ex_unary(ex *x);

static double ex_pow(ex *x)
{
    double v = ex_atom(x);
    ex_ws(x);
    if (*x->s == '^') {
        x->s++;
        v = pow(v, ex_unary(x));
    }
    return v;
}

static double ex_unary_inner(ex *x);

/* Unary signs and parentheses recurse: refuse pathological nesting (found
** by fuzzing: 12 000 '(' overflowed the stack). */
static double ex_unary(ex *x)
{
    if (++x->nest > EX_MAX_NEST) {
        if (!x->fail) err(x->m, "expression nested deeper than %d", EX_MAX_NEST);
        x->fail = 1;
        x->nest--;
        return 0;
    }
    double v = ex_unary_inner(x);
    x->nest--;
    return v;
}

static double ex_unary_inner(ex *x)
{
    ex_ws(x);
    if (*x->s == '-') {
        x->s++;
        return -ex_unary(x);
    }
    if (*x->s == '+') {
        x->s++;
        return ex_unary(x);
    }
    return ex_pow(x);
}

static double ex_prod(ex *x)
{
    double v = ex_unary(x);
    for (;;) {
        ex_ws(x);
        if (*x->s == '*') { x->s++; v *= ex_unary(x); }
        else if (*x->s == '/') { x->s++; v /= ex_unary(x); }
        else return v;
    }
}

static double ex_sum(ex *x)
{
    double v = ex_prod(x);
    for (;;) {
        ex_ws(x);
        if (*x->s == '+') { x->s++; v += ex_prod(x); }
        else if (*x->s == '-') { x->s++; v -= ex_prod(x); }
        else return v;
    }
}

static double eval_text(nl_model *m, const char *text, int depth, int *fail)
{
    ex x = {m, text, depth, 0, 0};
    double v = ex_sum(&x);
    ex_ws(&x);
    if (!x.fail && *x.s) {
        err(m, "unexpected '%.24s' in expression '%s'", x.s, text);
        x.fail = 1;
    }
    if (!x.fail && !isfinite(v)) {
        err(m, "expression '%s' is not finite", text);
        x.fail = 1;
    }
    *fail = x.fail;
    return v;
}

/* Evaluates an expression token; -1 on error (message set). */
static int num(nl_model *m, const char *text, double *out)
{
    int f = 0;
    *out = eval_text(m, text, 0, &f);
    return f ? -1 : 0;
}

/* ---- tokens --------------------------------------------------------------- */

typedef struct toks {
    int n;
    char *t[64];
} toks;

/* Splits s (modified in place) on blanks; commas count as blanks. */
static int split(nl_model *m, char *s, toks *T)
{
    T->n = 0;
    for (char *p = s; *p;) {
        while (*p == ' ' || *p == '\t' || *p == ',' || *p == '\r') *p++ = 0;
        if (!*p) break;
        if (T->n == 64) return err(m, "too many words on one line (max 64)");
        T->t[T->n++] = p;
        while (*p && *p != ' ' && *p != '\t' && *p != ',' && *p != '\r') p++;
    }
    return 0;
}

/* key=value argument lookup among tokens [from, n). Marks used keys. */
typedef struct kvs {
    int n;
    char *k[48], *v[48];
    int used[48];
} kvs;

static int parse_kvs(nl_model *m, toks *T, int from, kvs *K)
{
    K->n = 0;
    for (int i = from; i < T->n; i++) {
        char *eq = strchr(T->t[i], '=');
        if (!eq || eq == T->t[i] || !eq[1])
            return err(m, "expected key=value, found '%s'", T->t[i]);
        if (K->n == 48) return err(m, "too many key=value arguments");
        *eq = 0;
        K->k[K->n] = T->t[i];
        K->v[K->n] = eq + 1;
        K->used[K->n] = 0;
        K->n++;
    }
    return 0;
}

static const char *kv_get(kvs *K, const char *key)
{
    for (int i = 0; i < K->n; i++)
        if (strcmp(K->k[i], key) == 0) {
            K->used[i] = 1;
            return K->v[i];
        }
    return NULL;
}

/* Numeric key with default; -1 on a bad value. */
static int kv_num(nl_model *m, kvs *K, const char *key, double dflt, double *out)
{
    const char *v = kv_get(K, key);
    if (!v) {
        *out = dflt;
        return 0;
    }
    if (num(m, v, out) != 0) return -1;
    return 0;
}

static int kv_required(nl_model *m, kvs *K, const char *key, const char *what, double *out)
{
    const char *v = kv_get(K, key);
    if (!v) return err(m, "%s needs %s=VALUE", what, key);
    return num(m, v, out);
}

static int kv_unused(nl_model *m, kvs *K, const char *what)
{
    for (int i = 0; i < K->n; i++)
        if (!K->used[i]) return err(m, "%s: unknown argument '%s'", what, K->k[i]);
    return 0;
}

static int kv_signal(nl_model *m, kvs *K, const char *key, sl_sig **out)
{
    const char *v = kv_get(K, key);
    *out = NULL;
    if (!v) return 0;
    int k = find_sig(m, v);
    if (k < 0) return err(m, "unknown signal '%s' (declare it with `signal %s = ...` first)", v, v);
    *out = m->sig[k].s;
    return 0;
}

/* ---- statements ------------------------------------------------------------ */

static int st_param(nl_model *m, const char *name, const char *rest)
{
    if (!valid_name(name)) return err(m, "'%s' is not a valid parameter name", name);
    for (int i = 0; i < m->npar; i++)
        if (strcmp(m->par[i].name, name) == 0)
            return err(m, "duplicate name '%s' (parameter first defined at line %d)", name,
                       m->par[i].line);
    while (*rest == ' ' || *rest == '\t') rest++;
    if (!*rest) return err(m, "param %s: missing value", name);
    m->par = sl_reallocarray(m->par, (size_t)m->npar + 1, sizeof *m->par);
    m->par[m->npar].name = sl_strdup(name);
    m->par[m->npar].text = sl_strdup(rest);
    m->par[m->npar].line = m->line;
    m->npar++;
    return 0;
}

static int st_signal(nl_model *m, const char *name, toks *T)
{
    if (check_new_name(m, name) != 0) return -1;
    if (T->n < 1) return err(m, "signal %s: missing type (const table sine step ramp pulse)", name);
    sl_sig *s = sl_calloc(1, sizeof *s);
    m->sig = sl_reallocarray(m->sig, (size_t)m->nsig + 1, sizeof *m->sig);
    m->sig[m->nsig].name = sl_strdup(name);
    m->sig[m->nsig].s = s;
    m->sig[m->nsig].line = m->line;
    m->nsig++;
    const char *ty = T->t[0];
    char what[MAXTOK + 16];
    snprintf(what, sizeof what, "signal %s", name);
    if (strcmp(ty, "const") == 0) {
        double v;
        if (T->n != 2) return err(m, "%s: `const VALUE`", what);
        if (num(m, T->t[1], &v) != 0) return -1;
        sig_const(s, v);
        return 0;
    }
    if (strcmp(ty, "table") == 0) {
        if (T->n < 3 || (T->n - 1) % 2 != 0)
            return err(m, "%s: `table T0 V0 T1 V1 ...` needs pairs of numbers", what);
        for (int i = 1; i < T->n; i += 2) {
            double t, v;
            if (num(m, T->t[i], &t) != 0 || num(m, T->t[i + 1], &v) != 0) return -1;
            if (sig_table_add(s, t, v) != 0)
                return err(m, "%s: table times must increase (at most %d points)", what,
                           SIG_MAXPTS);
        }
        return 0;
    }
    if (strcmp(ty, "sine") && strcmp(ty, "step") && strcmp(ty, "ramp") && strcmp(ty, "pulse"))
        return err(m, "%s: unknown signal type '%s' (const table sine step ramp pulse)", what, ty);
    kvs K;
    if (parse_kvs(m, T, 1, &K) != 0) return -1;
    sig_reset(s, SIG_CONST);
    if (kv_num(m, &K, "offset", 0, &s->offset) || kv_num(m, &K, "start", 0, &s->start))
        return -1;
    if (strcmp(ty, "sine") == 0) {
        s->type = SIG_SINE;
        if (kv_num(m, &K, "amplitude", 1, &s->amplitude) ||
            kv_required(m, &K, "freq", what, &s->freq_hz) || kv_num(m, &K, "phase", 0, &s->phase))
            return -1;
    } else if (strcmp(ty, "step") == 0) {
        s->type = SIG_STEP;
        if (kv_num(m, &K, "height", 1, &s->height)) return -1;
    } else if (strcmp(ty, "ramp") == 0) {
        s->type = SIG_RAMP;
        if (kv_num(m, &K, "height", 1, &s->height) ||
            kv_required(m, &K, "duration", what, &s->duration))
            return -1;
        if (s->duration < 0) return err(m, "%s: duration must be >= 0", what);
    } else if (strcmp(ty, "pulse") == 0) {
        s->type = SIG_PULSE;
        if (kv_num(m, &K, "amplitude", 1, &s->amplitude) ||
            kv_required(m, &K, "width", what, &s->width) ||
            kv_required(m, &K, "period", what, &s->period))
            return -1;
        if (!(s->period > 0) || s->width < 0 || s->width > 100)
            return err(m, "%s: needs period > 0 and width in [0, 100] %%", what);
    } else {
        return err(m, "%s: unknown signal type '%s' (const table sine step ramp pulse)", what, ty);
    }
    return kv_unused(m, &K, what);
}

static int st_law(nl_model *m, const char *name, toks *T)
{
    if (check_new_name(m, name) != 0) return -1;
    if (T->n < 1) return err(m, "law %s: missing kind", name);
    const char *kd = T->t[0];
    char what[MAXTOK + 16];
    snprintf(what, sizeof what, "law %s (%s)", name, kd);
    kvs K;
    if (parse_kvs(m, T, 1, &K) != 0) return -1;
    nl_lawdef d = {0};
    d.name = sl_strdup(name);
    d.line = m->line;
    d.node = -1;
    int rc = 0;
    int mk = !strcmp(kd, "clutch") ? LAW_MSL_CLUTCH
           : !strcmp(kd, "brake") ? LAW_MSL_BRAKE
           : !strcmp(kd, "bearing") ? LAW_MSL_BEARING
           : !strcmp(kd, "oneway") ? LAW_MSL_ONEWAY : -1;
    if (mk >= 0) {
        double kf, peak, cgeo, fn_max, mu;
        sl_sig *u = NULL;
        d.kind = LK_MSL;
        d.msl = sl_calloc(1, sizeof *d.msl);
        d.law = &d.msl->base;
        if (kv_required(m, &K, "kf", what, &kf) || kv_num(m, &K, "peak", 1, &peak) ||
            kv_num(m, &K, "cgeo", 1, &cgeo) || kv_num(m, &K, "fn_max", 1, &fn_max)) {
            rc = -1;
        } else if (mk == LAW_MSL_BEARING) {
            rc = kv_required(m, &K, "tau", what, &mu);
            cgeo = fn_max = 1;
        } else {
            rc = kv_num(m, &K, "mu", 0.5, &mu);
            if (!rc) rc = kv_signal(m, &K, "u", &u);
        }
        if (!rc && !(kf > 0)) rc = err(m, "%s: kf must be > 0", what);
        if (!rc && !(peak >= 1)) rc = err(m, "%s: peak must be >= 1", what);
        if (!rc && (!(cgeo > 0) || !(fn_max >= 0) || !(mu >= 0)))
            rc = err(m, "%s: cgeo > 0, fn_max >= 0, mu >= 0 required", what);
        if (!rc) law_msl_friction(d.msl, mk, kf, peak, cgeo, fn_max, mu, u);
    } else if (!strcmp(kd, "quadratic")) {
        double tn, wn, dir;
        d.kind = LK_QUAD;
        d.law = sl_calloc(1, sizeof *d.law);
        rc = kv_required(m, &K, "tau_nominal", what, &tn) ||
             kv_required(m, &K, "w_nominal", what, &wn) || kv_num(m, &K, "direction", 0, &dir);
        if (!rc && !(wn > 0)) rc = err(m, "%s: w_nominal must be > 0", what);
        if (!rc) law_msl_quadratic(d.law, tn, wn, dir != 0);
    } else if (!strcmp(kd, "penalty_clutch")) {
        double kf, peak, tau;
        sl_sig *cap = NULL;
        d.kind = LK_CLUTCH;
        d.law = sl_calloc(1, sizeof *d.law);
        rc = kv_required(m, &K, "kf", what, &kf) || kv_num(m, &K, "peak", 1, &peak) ||
             kv_num(m, &K, "tau", 0, &tau) || kv_signal(m, &K, "capacity", &cap);
        if (!rc && !(kf > 0)) rc = err(m, "%s: kf must be > 0", what);
        if (!rc) law_clutch(d.law, kf, peak, tau, cap);
    } else if (!strcmp(kd, "owc")) {
        double ko, co;
        d.kind = LK_OWC;
        d.law = sl_calloc(1, sizeof *d.law);
        rc = kv_required(m, &K, "ko", what, &ko) || kv_num(m, &K, "co", 0, &co);
        if (!rc && !(ko > 0)) rc = err(m, "%s: ko must be > 0", what);
        if (!rc) law_owc(d.law, ko, co);
    } else if (!strcmp(kd, "load")) {
        double t0, c1, c2;
        sl_sig *r = NULL;
        d.kind = LK_LOAD;
        d.law = sl_calloc(1, sizeof *d.law);
        rc = kv_num(m, &K, "T0", 0, &t0) || kv_num(m, &K, "c1", 0, &c1) ||
             kv_num(m, &K, "c2", 0, &c2) || kv_signal(m, &K, "ramp", &r);
        if (!rc) law_load(d.law, t0, c1, c2, r);
    } else if (!strcmp(kd, "motor")) {
        double kp, ki, tmax;
        sl_sig *tff = NULL, *wref = NULL;
        d.kind = LK_MOTOR;
        d.law = sl_calloc(1, sizeof *d.law);
        rc = kv_required(m, &K, "kp", what, &kp) || kv_num(m, &K, "ki", 0, &ki) ||
             kv_num(m, &K, "tmax", 0, &tmax) || kv_signal(m, &K, "tff", &tff) ||
             kv_signal(m, &K, "wref", &wref);
        if (!rc) law_motor(d.law, kp, ki, tmax, tff, wref);
    } else {
        free(d.name);
        return err(m, "law %s: unknown kind '%s' (clutch brake bearing oneway quadratic "
                      "penalty_clutch owc load motor)", name, kd);
    }
    if (!rc) rc = kv_unused(m, &K, what);
    if (d.law) d.mode0 = d.law->mode;
    m->law = sl_reallocarray(m->law, (size_t)m->nlaw + 1, sizeof *m->law);
    m->law[m->nlaw++] = d;
    return rc ? -1 : 0;
}

static int kind_of(const char *s)
{
    static const char *names[] = {"I", "C", "R", "Se", "Sf", "TF", "GY", "0", "1"};
    for (int k = 0; k < BG_NKINDS; k++)
        if (strcmp(s, names[k]) == 0) return k;
    return -1;
}

static int st_elem(nl_model *m, int kind, toks *T)
{
    if (T->n < 2) return err(m, "%s element needs a name", bg_kind_name(kind));
    if (++m->nstmt > m->lim.max_elements)
        return err(m, "more than model.max_elements = %ld elements and bonds (raise "
                      "model.max_elements)", m->lim.max_elements);
    if ((kind == BG_I || kind == BG_C) && ++m->nstore > m->lim.max_states)
        return err(m, "more than model.max_states = %ld inertias and springs (the solver and the "
                      "modal analysis are dense: n^2 memory, n^3 time; raise model.max_states)",
                      m->lim.max_states);
    const char *name = T->t[1];
    if (check_new_name(m, name) != 0) return -1;
    int j = kind == BG_J0 || kind == BG_J1;
    int first_kv = 2;
    double value = 0;
    int have_value = 0;
    if (!j && T->n > 2 && !strchr(T->t[2], '=')) {
        if (num(m, T->t[2], &value) != 0) return -1;
        have_value = 1;
        first_kv = 3;
    }
    kvs K;
    if (parse_kvs(m, T, first_kv, &K) != 0) return -1;
    char what[MAXTOK + 16];
    snprintf(what, sizeof what, "%s %s", bg_kind_name(kind), name);
    const char *lawname = kv_get(&K, "law");
    sl_sig *sig = NULL;
    if (kv_signal(m, &K, "sig", &sig) != 0) return -1;
    if (sig && kind != BG_SE && kind != BG_SF && kind != BG_TF && kind != BG_GY)
        return err(m, "%s: sig= modulates Se, Sf, TF or GY only", what);
    if (lawname && kind != BG_R && kind != BG_C)
        return err(m, "%s: law= attaches to R or C elements only", what);
    int li = -1;
    if (lawname) {
        li = find_law(m, lawname);
        if (li < 0) return err(m, "%s: unknown law '%s' (declare it with `law %s = ...` first)",
                               what, lawname, lawname);
        if (m->law[li].node >= 0)
            return err(m, "%s: law '%s' is already used by %s", what, lawname,
                       bg_node_name(m->g, m->law[li].node));
    }
    if (!j && !have_value && !lawname && !sig)
        return err(m, "%s: missing value", what);
    if ((kind == BG_SE || kind == BG_SF) && !sig) {
        /* constant source: bind an internal constant signal, so every input
        ** can be perturbed for the B matrix */
        sig = sl_calloc(1, sizeof *sig);
        sig_const(sig, value);
        m->sig = sl_reallocarray(m->sig, (size_t)m->nsig + 1, sizeof *m->sig);
        m->sig[m->nsig].name = sl_aprintf("$%s", name);
        m->sig[m->nsig].s = sig;
        m->sig[m->nsig].line = m->line;
        m->nsig++;
    }
    if ((kind == BG_TF || kind == BG_GY) && !have_value) value = 1;
    if (kind == BG_C && lawname && !have_value) value = 1;
    sl_err be = {0};
    int id = bg_add(m->g, kind, name, value, &be);
    if (id < 0) return err(m, "%s", be.msg);
    if (li >= 0) {
        if (bg_set_law(m->g, id, m->law[li].law, &be) != 0) return err(m, "%s", be.msg);
        m->law[li].node = id;
    }
    if (sig && bg_set_signal(m->g, id, sig_bind(sig), &be) != 0) return err(m, "%s", be.msg);
    double x0;
    const char *iv = kind == BG_I ? "w0" : (kind == BG_C ? "q0" : NULL);
    if (iv) {
        const char *v0 = kv_get(&K, iv);
        if (v0) {
            if (num(m, v0, &x0) != 0) return -1;
            if (bg_set_initial(m->g, id, x0, &be) != 0) return err(m, "%s", be.msg);
        }
    }
    const char *hint = kv_get(&K, "hint");
    if (hint) {
        if (kind != BG_R) return err(m, "%s: hint= applies to R elements only", what);
        int h = !strcmp(hint, "effort") ? 1 : (!strcmp(hint, "flow") ? 2 : 0);
        if (!h) return err(m, "%s: hint must be effort (resistance) or flow (conductance)", what);
        bg_set_hint(m->g, id, h, &be);
    }
    if (kv_unused(m, &K, what) != 0) return -1;
    m->el = sl_reallocarray(m->el, (size_t)m->nel + 1, sizeof *m->el);
    nl_elem *E = &m->el[m->nel++];
    E->name = sl_strdup(name);
    E->kind = kind;
    E->node = id;
    E->line = m->line;
    E->nb = 0;
    E->law = li;
    if (kind == BG_SE || kind == BG_SF) {
        m->inputs = sl_reallocarray(m->inputs, (size_t)m->nin + 1, sizeof(int));
        m->insig = sl_reallocarray(m->insig, (size_t)m->nin + 1, sizeof(sl_sig *));
        m->insig[m->nin] = sig;
        m->inputs[m->nin++] = id;
    }
    return 0;
}

static int st_bond(nl_model *m, toks *T)
{
    /* T: bond A -> B [-> C ...] */
    int n = T->n - 1;
    if (n < 1) return err(m, "dangling bond: `bond A -> B` needs two ends");
    m->nstmt += n - 1;
    if (m->nstmt > m->lim.max_elements)
        return err(m, "more than model.max_elements = %ld elements and bonds (raise "
                      "model.max_elements)", m->lim.max_elements);
    for (int i = 1; i < T->n; i++) {
        int want_arrow = (i % 2) == 0;
        int is_arrow = strcmp(T->t[i], "->") == 0;
        if (want_arrow != is_arrow)
            return err(m, "bond: expected %s, found '%s'", want_arrow ? "'->'" : "an element name",
                       T->t[i]);
    }
    if (n % 2 == 0) return err(m, "dangling bond: '->' without an element after it");
    if (n < 3) return err(m, "dangling bond: `bond %s` has only one end", T->t[1]);
    for (int i = 1; i + 2 < T->n; i += 2) {
        int a = find_elem(m, T->t[i]), b = find_elem(m, T->t[i + 2]);
        if (a < 0 || b < 0) {
            const char *u = a < 0 ? T->t[i] : T->t[i + 2];
            return err(m, "bond: unknown element '%s'", u);
        }
        if (a == b) return err(m, "bond to itself: %s -> %s", T->t[i], T->t[i + 2]);
        sl_err be = {0};
        if (bg_bond(m->g, m->el[a].node, m->el[b].node, &be) < 0) return err(m, "%s", be.msg);
        m->el[a].nb++;
        m->el[b].nb++;
    }
    return 0;
}

/* ---- output expressions ------------------------------------------------- */

static char *trim(char *s)
{
    while (*s == ' ' || *s == '\t') s++;
    char *e = s + strlen(s);
    while (e > s && (e[-1] == ' ' || e[-1] == '\t' || e[-1] == '\r')) *--e = 0;
    return s;
}

static int quad_of(nl_model *m, int node)
{
    for (int i = 0; i < m->nq; i++)
        if (m->qnode[i] == node) return i;
    m->qnode = sl_reallocarray(m->qnode, (size_t)m->nq + 1, sizeof(int));
    m->qnode[m->nq] = node;
    return m->nq++;
}

/* One term: [COEF *] FUNC(NAME) | [COEF *] FUNC NAME | NUMBER. sign +-1. */
static int out_term(nl_model *m, nl_out *o, char *s, double sign)
{
    static const char *fns[] = {"flow", "effort", "phi", "power", "mode"};
    s = trim(s);
    if (!*s) return err(m, "out %s: empty term", o->name);
    if (o->n == 8) return err(m, "out %s: at most 8 terms", o->name);
    nl_term *t = &o->t[o->n];
    memset(t, 0, sizeof *t);
    t->law = -1;
    t->quad = -1;
    char *fpos = NULL;
    int fn = -1;
    for (int k = 0; k < 5 && !fpos; k++) {
        size_t L = strlen(fns[k]);
        for (char *p = s; (p = strstr(p, fns[k])) != NULL; p++) {
            int left_ok = p == s || p[-1] == '*' || p[-1] == ' ' || p[-1] == '\t';
            int right_ok = p[L] == '(' || p[L] == ' ' || p[L] == '\t';
            if (left_ok && right_ok) {
                fpos = p;
                fn = k;
                break;
            }
        }
    }
    double coef = 1;
    if (!fpos) {
        if (num(m, s, &coef) != 0) return -1;
        t->fn = OF_CONST;
        t->coef = sign * coef;
        o->n++;
        return 0;
    }
    if (fpos > s) {
        char *star = fpos - 1;
        while (star > s && (*star == ' ' || *star == '\t')) star--;
        if (*star != '*') return err(m, "out %s: expected COEF * %s(...)", o->name, fns[fn]);
        *star = 0;
        if (num(m, s, &coef) != 0) return -1;
    }
    char *arg = fpos + strlen(fns[fn]);
    while (*arg == ' ' || *arg == '\t') arg++;
    if (*arg == '(') {
        arg++;
        char *close = strchr(arg, ')');
        if (!close) return err(m, "out %s: missing ')'", o->name);
        *close = 0;
        if (*trim(close + 1)) return err(m, "out %s: unexpected '%s'", o->name, close + 1);
    }
    arg = trim(arg);
    int ei = find_elem(m, arg);
    if (ei < 0) return err(m, "out %s: unknown element '%s'", o->name, arg);
    t->node = m->el[ei].node;
    t->coef = sign * coef;
    t->fn = fn == 0 ? OF_FLOW : fn == 1 ? OF_EFFORT : fn == 2 ? OF_PHI : fn == 3 ? OF_POWER
                                                                                 : OF_MODE;
    if (t->fn == OF_MODE) {
        t->law = m->el[ei].law;
        if (t->law < 0) return err(m, "out %s: mode(%s): element has no law", o->name, arg);
    }
    if (m->el[ei].kind == BG_J0 || m->el[ei].kind == BG_J1) {
        if (t->fn == OF_POWER) return err(m, "out %s: power of a junction is zero", o->name);
    }
    if (t->fn == OF_PHI) t->quad = quad_of(m, t->node);
    o->n++;
    return 0;
}

static int st_out(nl_model *m, const char *name, char *rest)
{
    for (int i = 0; i < m->nout; i++)
        if (strcmp(m->out[i].name, name) == 0) return err(m, "duplicate output column '%s'", name);
    if (!*name || strchr(name, ',') || strchr(name, '"'))
        return err(m, "out: bad column name '%s'", name);
    m->out = sl_reallocarray(m->out, (size_t)m->nout + 1, sizeof *m->out);
    nl_out *o = &m->out[m->nout++];
    memset(o, 0, sizeof *o);
    o->name = sl_strdup(name);
    rest = trim(rest);
    if (!*rest) return err(m, "out %s: missing expression", name);
    /* split on top-level + and - (not unary, not exponents) */
    double sign = 1;
    char *start = rest;
    int depth = 0;
    for (char *p = rest;; p++) {
        if (*p == '(') depth++;
        if (*p == ')') depth--;
        int split_here = 0;
        if (*p == 0) split_here = 1;
        else if ((*p == '+' || *p == '-') && depth == 0) {
            char *q = p - 1;
            while (q >= start && (*q == ' ' || *q == '\t')) q--;
            int unary = q < start || *q == '*' || *q == '/';
            int expo = q >= start && (*q == 'e' || *q == 'E') && q > start &&
                       isdigit((unsigned char)q[-1]) && q + 1 == p;
            split_here = !unary && !expo;
            if (q < start) {
                if (*p == '-') sign = -sign;
                start = p + 1;
                continue;
            }
        }
        if (split_here) {
            char c = *p;
            *p = 0;
            if (out_term(m, o, start, sign) != 0) return -1;
            if (!c) break;
            sign = c == '-' ? -1 : 1;
            start = p + 1;
        }
    }
    return 0;
}

/* ---- driver ---------------------------------------------------------------- */

static int statement(nl_model *m, char *line)
{
    char *s = trim(line);
    if (!*s) return 0;
    /* "KEYWORD NAME = rest" forms */
    if (!strncmp(s, "param", 5) || !strncmp(s, "signal", 6) || !strncmp(s, "law", 3) ||
        !strncmp(s, "out", 3)) {
        char kw[16], name[MAXTOK];
        int n = 0;
        if (sscanf(s, "%15s %95[^= \t]%n", kw, name, &n) == 2) {
            int is_kw = !strcmp(kw, "param") || !strcmp(kw, "signal") || !strcmp(kw, "law") ||
                        !strcmp(kw, "out");
            if (is_kw) {
                char *rest = s + n;
                while (*rest == ' ' || *rest == '\t') rest++;
                if (*rest != '=') return err(m, "%s %s: expected '='", kw, name);
                rest++;
                if (!strcmp(kw, "param")) return st_param(m, name, rest);
                if (!strcmp(kw, "out")) return st_out(m, name, rest);
                toks T;
                if (split(m, rest, &T) != 0) return -1;
                if (!strcmp(kw, "signal")) return st_signal(m, name, &T);
                return st_law(m, name, &T);
            }
        }
    }
    /* arrows may be written without blanks */
    char buf[4096];
    size_t w = 0;
    for (const char *p = s; *p && w + 4 < sizeof buf; p++) {
        if (p[0] == '-' && p[1] == '>') {
            buf[w++] = ' ';
            buf[w++] = '-';
            buf[w++] = '>';
            buf[w++] = ' ';
            p++;
        } else {
            buf[w++] = *p;
        }
    }
    buf[w] = 0;
    toks T;
    if (split(m, buf, &T) != 0) return -1;
    if (T.n == 0) return 0;
    if (!strcmp(T.t[0], "bond")) return st_bond(m, &T);
    int kind = kind_of(T.t[0]);
    if (kind >= 0) return st_elem(m, kind, &T);
    if (T.n >= 2 && strcmp(T.t[1], "->") == 0)
        return err(m, "bond lines start with `bond` (bond %s -> ...)", T.t[0]);
    /* quote the word only when it could be a netlist word: a path to any
    ** other file must not copy that file's text into messages and reports */
    if (strlen(T.t[0]) <= 16 && valid_name(T.t[0]))
        return err(m, "unknown element type or statement '%s' (I C R Se Sf TF GY 0 1, bond, "
                      "param, signal, law, out)", T.t[0]);
    return err(m, "not a netlist statement (a line starts with I C R Se Sf TF GY 0 1, bond, "
                  "param, signal, law or out); is this a .bg netlist?");
}

static int finish(nl_model *m)
{
    m->line = 0;
    for (int i = 0; i < m->nel; i++) {
        nl_elem *E = &m->el[i];
        int need = (E->kind == BG_TF || E->kind == BG_GY) ? 2
                 : (E->kind == BG_J0 || E->kind == BG_J1) ? -1 : 1;
        m->line = E->line;
        if (need > 0 && E->nb != need)
            return err(m, "dangling bond: %s %s has %d bond(s), needs %d", bg_kind_name(E->kind),
                       E->name, E->nb, need);
        if (need < 0 && E->nb == 0)
            return err(m, "dangling bond: junction %s has no bonds", E->name);
    }
    for (int i = 0; i < m->nlaw; i++)
        if (m->law[i].node < 0) {
            m->line = m->law[i].line;
            return err(m, "law %s is not used by any element (R %s... law=%s)", m->law[i].name,
                       m->law[i].name, m->law[i].name);
        }
    m->line = 0;
    if (m->nel == 0) return err(m, "no elements");
    sl_err be = {0};
    m->p = bg_compile(m->g, &be);
    if (!m->p) {
        /* locate the element named first in the message */
        for (int i = 0; i < m->nel; i++) {
            size_t L = strlen(m->el[i].name);
            if (!strncmp(be.msg, m->el[i].name, L) && (be.msg[L] == ':' || be.msg[L] == ' ')) {
                m->line = m->el[i].line;
                break;
            }
        }
        return err(m, "%s", be.msg);
    }
    m->xd = sl_calloc((size_t)bg_nstates(m->p) + 1, sizeof(double));
    return 0;
}

nl_model *nl_parse(const char *text, size_t len, const char *fname, nl_lookup_fn lookup,
                   void *ctx, sl_err *e)
{
    return nl_parse_ex(text, len, fname, lookup, ctx, NULL, e);
}

nl_model *nl_parse_ex(const char *text, size_t len, const char *fname, nl_lookup_fn lookup,
                      void *ctx, const nl_limits *lim, sl_err *e)
{
    nl_model *m = sl_calloc(1, sizeof *m);
    m->lim.max_states = lim && lim->max_states > 0 ? lim->max_states : NL_MAX_STATES;
    m->lim.max_elements = lim && lim->max_elements > 0 ? lim->max_elements : NL_MAX_ELEMENTS;
    m->fname = sl_strdup(fname ? fname : "netlist");
    m->g = bg_new();
    m->lookup = lookup;
    m->lctx = ctx;
    m->e = e;
    char *buf = sl_malloc(len + 1);
    /* pass 0: `param` defaults (usable anywhere); pass 1: everything else */
    for (int pass = 0; pass < 2; pass++) {
        size_t i = 0;
        int line = 0;
        while (i < len) {
            size_t j = i;
            /* a lone CR (old Mac files) ends a line too */
            while (j < len && text[j] != '\n' &&
                   !(text[j] == '\r' && (j + 1 == len || text[j + 1] != '\n')))
                j++;
            line++;
            size_t n = j - i;
            memcpy(buf, text + i, n);
            buf[n] = 0;
            i = j + 1;
            m->line = line;
            if (memchr(buf, 0, n) != NULL) {
                err(m, "NUL byte in the netlist");
                goto fail;
            }
            char *hash = strchr(buf, '#');
            if (hash) *hash = 0;
            char *st = trim(buf);
            int is_param = !strncmp(st, "param", 5) && (st[5] == ' ' || st[5] == '\t');
            if (is_param != (pass == 0)) continue;
            if (statement(m, st) != 0) goto fail;
        }
    }
    free(buf);
    buf = NULL;
    if (finish(m) != 0) goto fail;
    m->e = NULL;
    m->line = 0;
    return m;
fail:
    free(buf);
    m->e = NULL;
    nl_free(&m);
    return NULL;
}

nl_model *nl_load(const char *path, nl_lookup_fn lookup, void *ctx, sl_err *e)
{
    return nl_load_ex(path, lookup, ctx, NULL, e);
}

nl_model *nl_load_ex(const char *path, nl_lookup_fn lookup, void *ctx, const nl_limits *lim,
                     sl_err *e)
{
    size_t len = 0;
    char *text = sl_read_file(path, 16u << 20, &len, e);
    if (!text) {
        if (e) e->code = SL_EXIT_INPUT;
        return NULL;
    }
    nl_model *m = nl_parse_ex(text, len, path, lookup, ctx, lim, e);
    free(text);
    return m;
}

void nl_free(nl_model **mp)
{
    if (!mp || !*mp) return;
    nl_model *m = *mp;
    bg_prog_free(&m->p);
    bg_free(&m->g);
    for (int i = 0; i < m->npar; i++) {
        free(m->par[i].name);
        free(m->par[i].text);
    }
    for (int i = 0; i < m->nsig; i++) {
        free(m->sig[i].name);
        free(m->sig[i].s);
    }
    for (int i = 0; i < m->nlaw; i++) {
        free(m->law[i].name);
        if (m->law[i].msl) free(m->law[i].msl);
        else free(m->law[i].law);
    }
    for (int i = 0; i < m->nel; i++) free(m->el[i].name);
    for (int i = 0; i < m->nout; i++) free(m->out[i].name);
    free(m->par);
    free(m->sig);
    free(m->law);
    free(m->el);
    free(m->out);
    free(m->qnode);
    free(m->xd);
    free(m->inputs);
    free(m->insig);
    free(m->fname);
    free(m);
    *mp = NULL;
}

bg_graph *nl_graph(const nl_model *m) { return m->g; }
bg_prog *nl_prog(const nl_model *m) { return m->p; }
int nl_nout(const nl_model *m) { return m->nout; }
const char *nl_out_name(const nl_model *m, int i) { return m->out[i].name; }
int nl_nquad(const nl_model *m) { return m->nq; }
int nl_ninputs(const nl_model *m) { return m->nin; }
int nl_input_node(const nl_model *m, int i) { return m->inputs[i]; }
bg_signal nl_input_signal(const nl_model *m, int i) { return sig_bind(m->insig[i]); }

int nl_out_is_mode(const nl_model *m, int i)
{
    return m->out[i].n == 1 && m->out[i].t[0].fn == OF_MODE;
}

void nl_reset(nl_model *m)
{
    for (int i = 0; i < m->nlaw; i++) {
        m->law[i].law->mode = m->law[i].mode0;
        if (m->law[i].msl) law_msl_clear_log(m->law[i].msl);
    }
}

void nl_quad(void *ctx, bg_prog *p, double t, const double *x, double *qdot)
{
    nl_model *m = ctx;
    bg_rhs(p, t, x, m->xd);
    for (int i = 0; i < m->nq; i++) qdot[i] = bg_node_flow(p, m->qnode[i]);
}

void nl_sample(nl_model *m, double t, const double *x, const double *q, double *row)
{
    bg_prog *p = m->p;
    bg_eval_all(p, t, x);
    for (int i = 0; i < m->nout; i++) {
        const nl_out *o = &m->out[i];
        double v = 0;
        for (int k = 0; k < o->n; k++) {
            const nl_term *T = &o->t[k];
            double u = 0;
            switch (T->fn) {
            case OF_FLOW: u = bg_node_flow(p, T->node); break;
            case OF_EFFORT: u = bg_node_effort(p, T->node); break;
            case OF_POWER: u = bg_node_power(p, T->node); break;
            case OF_PHI: u = q ? q[T->quad] : 0; break;
            case OF_MODE: u = m->law[T->law].law->mode; break;
            default: u = 1; break;
            }
            v += T->coef * u;
        }
        row[i] = v;
    }
}

int nl_breaks(const nl_model *m, double t0, double t1, double *out, int max)
{
    int n = 0;
    for (int i = 0; i < m->nsig && n < max; i++)
        n += sig_breaks(m->sig[i].s, t0, t1, out + n, max - n);
    for (int i = 1; i < n; i++)
        for (int j = i; j > 0 && out[j] < out[j - 1]; j--) {
            double t = out[j];
            out[j] = out[j - 1];
            out[j - 1] = t;
        }
    int w = 0;
    for (int i = 0; i < n; i++)
        if (w == 0 || out[i] > out[w - 1] + 1e-12) out[w++] = out[i];
    return w;
}

int nl_breaks_all(const nl_model *m, double t0, double t1, double **out, sl_err *e)
{
    *out = NULL;
    for (int max = 256;; max *= 2) {
        double *b = sl_malloc(sizeof(double) * (size_t)max);
        int n = 0;
        for (int i = 0; i < m->nsig && n < max; i++)
            n += sig_breaks(m->sig[i].s, t0, t1, b + n, max - n);
        if (n < max - 1) { /* nothing was cut: sort, merge duplicates */
            for (int i = 1; i < n; i++)
                for (int j = i; j > 0 && b[j] < b[j - 1]; j--) {
                    double t = b[j];
                    b[j] = b[j - 1];
                    b[j - 1] = t;
                }
            int w = 0;
            for (int i = 0; i < n; i++)
                if (w == 0 || b[i] > b[w - 1] + 1e-12) b[w++] = b[i];
            *out = b;
            return w;
        }
        free(b);
        if (max >= NL_MAX_BREAKS)
            return sl_seterr(e, SL_EXIT_INPUT, "%s: the signals have more than %d "
                             "discontinuities before t = %g s (a pulse period too short for "
                             "sim.end?)", m->fname, NL_MAX_BREAKS, t1);
    }
}

int nl_nlogged(const nl_model *m)
{
    int n = 0;
    for (int i = 0; i < m->nlaw; i++) n += m->law[i].msl != NULL;
    return n;
}

static int logged_index(const nl_model *m, int i)
{
    for (int k = 0; k < m->nlaw; k++)
        if (m->law[k].msl && i-- == 0) return k;
    return -1;
}

const char *nl_logged_name(const nl_model *m, int i)
{
    int k = logged_index(m, i);
    return k >= 0 ? bg_node_name(m->g, m->law[k].node) : NULL;
}

const law_msl *nl_logged_law(const nl_model *m, int i)
{
    int k = logged_index(m, i);
    return k >= 0 ? m->law[k].msl : NULL;
}

int nl_logged_out(const nl_model *m, int i)
{
    int k = logged_index(m, i);
    for (int j = 0; j < m->nout; j++)
        if (nl_out_is_mode(m, j) && m->out[j].t[0].law == k) return j;
    return -1;
}
