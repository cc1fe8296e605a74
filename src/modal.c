/*
** modal.c -- linearisation (central differences on bg_rhs), eigen-analysis
** (LAPACKE_dgeev) and modal tables; see modal.h.
*/
#include "modal.h"

#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "gb_desc.h"
#include "lazy.h"
#include "sim.h"

/* Typical magnitude of each state (1 rad/s, 1 N*m expressed in the state's
** unit), for difference steps and energy weights. */
static void state_scales(bg_prog *p, double *s)
{
    bg_state_atol(p, 1.0, 1.0, s);
}

void modal_linearise(bg_prog *p, double t, const double *x, double *A)
{
    int n = bg_nstates(p);
    double *xp = sl_malloc(sizeof(double) * (size_t)n * 4 + 8);
    double *fp = xp + n, *fm = fp + n, *sc = fm + n;
    state_scales(p, sc);
    memcpy(xp, x, sizeof(double) * (size_t)n);
    for (int j = 0; j < n; j++) {
        double s = fabs(x[j]) > sc[j] ? fabs(x[j]) : sc[j];
        double h = 1e-6 * (s > 0 ? s : 1e-6);
        xp[j] = x[j] + h;
        bg_rhs(p, t, xp, fp);
        xp[j] = x[j] - h;
        bg_rhs(p, t, xp, fm);
        xp[j] = x[j];
        for (int i = 0; i < n; i++) A[i * n + j] = (fp[i] - fm[i]) / (2 * h);
    }
    bg_rhs(p, t, x, fp); /* leave the program's variables at the operating point */
    free(xp);
}

/* A source value plus a perturbation, for the B matrix. */
typedef struct perturbed {
    bg_signal orig;
    double delta;
} perturbed;

static double perturbed_fn(void *ctx, double t, const double *x)
{
    perturbed *q = ctx;
    return q->orig.fn(q->orig.ctx, t, x) + q->delta;
}

/* bg_rhs may cache its result for the last (t, x); a signal change does not
** show in the key, so evaluate at a different point first to drop it. */
static void rhs_fresh(bg_prog *p, double t, const double *x, double *xd, double *xs)
{
    int n = bg_nstates(p);
    memcpy(xs, x, sizeof(double) * (size_t)n);
    xs[0] = x[0] + (fabs(x[0]) + 1);
    bg_rhs(p, t, xs, xd);
    bg_rhs(p, t, x, xd);
}

static void input_matrix(bg_prog *p, bg_graph *g, const modal_input *in, int nu, double t,
                         const double *x, double *B)
{
    int n = bg_nstates(p);
    double *fp = sl_malloc(sizeof(double) * (size_t)n * 3 + 8), *fm = fp + n, *xs = fm + n;
    memset(B, 0, sizeof(double) * (size_t)(n * nu));
    for (int k = 0; k < nu; k++) {
        if (!in[k].sig.fn) continue;
        double v0 = in[k].sig.fn(in[k].sig.ctx, t, x);
        double h = 1e-6 * (fabs(v0) > 1 ? fabs(v0) : 1);
        perturbed q = {in[k].sig, h};
        bg_signal w = {perturbed_fn, &q};
        bg_set_signal(g, in[k].node, w, NULL);
        rhs_fresh(p, t, x, fp, xs);
        q.delta = -h;
        rhs_fresh(p, t, x, fm, xs);
        bg_set_signal(g, in[k].node, in[k].sig, NULL);
        for (int i = 0; i < n; i++) B[i * nu + k] = (fp[i] - fm[i]) / (2 * h);
    }
    rhs_fresh(p, t, x, fp, xs);
    free(fp);
}

static int cmp_mode(const void *a, const void *b)
{
    const modal_mode *x = a, *y = b;
    if (x->oscillatory != y->oscillatory) return y->oscillatory - x->oscillatory;
    double fx = x->oscillatory ? x->freq_hz : -x->re, fy = y->oscillatory ? y->freq_hz : -y->re;
    return (fx > fy) - (fx < fy);
}

int modal_eigen(modal_result *r, bg_prog *p, sl_err *e)
{
    int n = r->n;
    free(r->modes);
    r->modes = NULL;
    r->nmodes = r->nosc = 0;
    if (n == 0) return 0;
    double *a = sl_malloc(sizeof(double) * (size_t)n * (size_t)n);
    double *vr = sl_malloc(sizeof(double) * (size_t)n * (size_t)n);
    double *wr = sl_malloc(sizeof(double) * (size_t)n), *wi = sl_malloc(sizeof(double) * (size_t)n);
    double *sc = sl_malloc(sizeof(double) * (size_t)n), *en = sl_malloc(sizeof(double) * (size_t)n);
    memcpy(a, r->A, sizeof(double) * (size_t)n * (size_t)n);
    if (p) {
        state_scales(p, sc);
    } else {
        for (int i = 0; i < n; i++) sc[i] = 1;
    }
    int nI = p ? bg_n_inertia(p) : 0;
    /* LAPACKE is loaded on first use (lazy.h): commands without a modal
    ** analysis never map it and its Fortran run-time */
    static lazy_lib LAPACKE = LAZY_LIB("liblapacke.so.3");
    void *sym = lazy_sym(&LAPACKE, "LAPACKE_dgeev", e);
    if (!sym) {
        free(a); free(vr); free(wr); free(wi); free(sc); free(en);
        return -1;
    }
    __typeof__(LAPACKE_dgeev) *dgeev;
    memcpy(&dgeev, &sym, sizeof dgeev);
    lapack_int info = dgeev(LAPACK_ROW_MAJOR, 'N', 'V', n, a, n, wr, wi, NULL, 1, vr, n);
    if (info != 0) {
        free(a); free(vr); free(wr); free(wi); free(sc); free(en);
        return sl_seterr(e, SL_EXIT_SOLVER, "modal analysis: LAPACKE_dgeev failed (info %d)",
                         (int)info);
    }
    r->modes = sl_calloc((size_t)n, sizeof(modal_mode));
    for (int j = 0; j < n; j++) {
        if (wi[j] < 0) continue; /* the conjugate of the previous column */
        modal_mode *M = &r->modes[r->nmodes++];
        M->re = wr[j];
        M->im = wi[j];
        double mag = hypot(wr[j], wi[j]);
        M->oscillatory = wi[j] > 0;
        if (M->oscillatory) {
            M->freq_hz = mag / (2 * M_PI);
            M->damped_hz = wi[j] / (2 * M_PI);
            M->zeta = mag > 0 ? -wr[j] / mag : 0;
            r->nosc++;
        } else {
            M->zeta = wr[j] < 0 ? 1 : (wr[j] > 0 ? -1 : 0);
            M->tau_s = wr[j] != 0 ? -1 / wr[j] : INFINITY;
        }
        /* energy shares: momenta |v|^2/m, displacements and law states |v|^2/scale */
        double tot = 0;
        for (int i = 0; i < n; i++) {
            double re = vr[i * n + j], im = M->oscillatory ? vr[i * n + j + 1] : 0;
            double v2 = re * re + im * im;
            en[i] = (i < nI ? v2 / sc[i] : v2 / (sc[i] > 0 ? sc[i] : 1));
            tot += en[i];
        }
        M->ndom = 0;
        M->members[0] = 0;
        size_t w = 0;
        for (int k = 0; k < MODAL_NDOM && tot > 0; k++) {
            int best = -1;
            for (int i = 0; i < n; i++) {
                int used = 0;
                for (int q = 0; q < M->ndom; q++) used |= M->dom_state[q] == i;
                if (!used && (best < 0 || en[i] > en[best])) best = i;
            }
            if (best < 0 || en[best] / tot < 0.05) break;
            M->dom_state[M->ndom] = best;
            M->dom_share[M->ndom] = en[best] / tot;
            M->ndom++;
            const char *nm = r->state ? r->state[best] : "x";
            const char *dot = strchr(nm, '.');
            int len = snprintf(M->members + w, sizeof M->members - w, "%s%s %.0f%%",
                               w ? ", " : "", dot ? dot + 1 : nm, 100 * en[best] / tot);
            if (len > 0 && (size_t)len < sizeof M->members - w) w += (size_t)len;
        }
    }
    qsort(r->modes, (size_t)r->nmodes, sizeof(modal_mode), cmp_mode);
    free(a); free(vr); free(wr); free(wi); free(sc); free(en);
    return 0;
}

int modal_analyse(bg_prog *p, bg_graph *g, const modal_input *in, int nu, double t,
                  const double *x, const char *label, modal_result *r, sl_err *e)
{
    memset(r, 0, sizeof *r);
    int n = bg_nstates(p);
    snprintf(r->label, sizeof r->label, "%s", label ? label : "");
    r->t_op = t;
    r->n = n;
    r->nu = nu;
    r->x = sl_malloc(sizeof(double) * (size_t)n + 8);
    memcpy(r->x, x, sizeof(double) * (size_t)n);
    r->A = sl_malloc(sizeof(double) * (size_t)n * (size_t)n + 8);
    r->state = sl_calloc((size_t)n + 1, sizeof(char *));
    for (int i = 0; i < n; i++) r->state[i] = sl_strdup(bg_state_name(p, i));
    modal_linearise(p, t, x, r->A);
    if (nu > 0) {
        r->B = sl_malloc(sizeof(double) * (size_t)(n * nu));
        r->input = sl_calloc((size_t)nu, sizeof(char *));
        for (int k = 0; k < nu; k++)
            r->input[k] = sl_strdup(in[k].name ? in[k].name : bg_node_name(g, in[k].node));
        input_matrix(p, g, in, nu, t, x, r->B);
    }
    return modal_eigen(r, p, e);
}

void modal_result_free(modal_result *r)
{
    if (!r) return;
    if (r->state)
        for (int i = 0; i < r->n; i++) free(r->state[i]);
    if (r->input)
        for (int i = 0; i < r->nu; i++) free(r->input[i]);
    free(r->state);
    free(r->input);
    free(r->x);
    free(r->A);
    free(r->B);
    free(r->modes);
    memset(r, 0, sizeof *r);
}

const modal_mode *modal_nearest(const modal_result *r, double hz)
{
    const modal_mode *best = NULL;
    for (int i = 0; i < r->nmodes; i++) {
        const modal_mode *m = &r->modes[i];
        if (!m->oscillatory) continue;
        if (!best || fabs(m->freq_hz - hz) < fabs(best->freq_hz - hz)) best = m;
    }
    return best;
}

/* ---- gearbox operating points ------------------------------------------- */

typedef struct lastx {
    double *x;
    int n;
} lastx;

static int keep_last(void *ctx, bg_prog *p, double t, const double *x, const double *q)
{
    (void)p;
    (void)t;
    (void)q;
    lastx *L = ctx;
    memcpy(L->x, x, sizeof(double) * (size_t)L->n);
    return 0;
}

static int gb_advance(gb_model *M, const sc_case *c, double t0, double t1, double *x, sl_err *e)
{
    int n = bg_nstates(M->prog);
    double *atol = sl_malloc(sizeof(double) * (size_t)n);
    bg_state_atol(M->prog, c->P.sim.atol_speed, c->P.sim.atol_torque, atol);
    sim_opts o = {0};
    o.t0 = t0;
    o.t_end = t1;
    o.dt_out = t1 - t0;
    o.rtol = c->P.sim.rtol;
    o.atol_vec = atol;
    o.max_step = c->P.sim.max_step;
    o.max_steps = c->P.sim.max_steps;
    o.breaks = M->breaks;
    o.nbreaks = M->nbreaks;
    double *x0 = sl_malloc(sizeof(double) * (size_t)n);
    memcpy(x0, x, sizeof(double) * (size_t)n);
    lastx L = {x, n};
    sim_stats st;
    int rc = sim_run(M->prog, &o, x0, keep_last, &L, &st, e);
    free(x0);
    free(atol);
    return rc;
}

static const char *cl_mode_name(int m)
{
    switch (m) {
    case CLUTCH_STUCK: return "clutch locked";
    case CLUTCH_FWD: return "clutch slipping +";
    case CLUTCH_BWD: return "clutch slipping -";
    default: return "clutch free";
    }
}

int modal_gearbox(const sc_case *c, modal_result *out, gb_derived *D, sl_err *e)
{
    gb_model *M = sl_calloc(1, sizeof *M);
    if (gb_model_build(&c->P.gb, M, e) != 0) {
        free(M);
        return -1;
    }
    if (D) *D = M->D;
    int n = bg_nstates(M->prog);
    double *x = sl_malloc(sizeof(double) * (size_t)n);
    bg_initial_state(M->prog, x);
    const gb_params *P = &c->P.gb;
    double tp[3] = {P->t_shift - 0.01, P->t_shift + 0.5 * P->d_shift, c->P.sim.end};
    const char *what[3] = {"low gear", "shift (inertia phase)", "high gear"};
    modal_input in = {M->n_src, sig_bind(M->s_in), "input speed"};
    int nu = M->t->drive.speed_input; /* a speed source is the one input */
    double t = 0;
    int k;
    for (k = 0; k < 3; k++) {
        if (gb_advance(M, c, t, tp[k], x, e) != 0) break;
        t = tp[k];
        /* the laws' modes are those at t; note them in the label */
        char label[64];
        double cap = sig_value(M->s_cap, t);
        snprintf(label, sizeof label, "%s: %s, OWC %s", what[k],
                 cap > 0 ? cl_mode_name(M->clutch->mode) : "clutch open",
                 M->owc->mode == OWC_ENGAGED ? "engaged" : "free");
        double *xc = sl_malloc(sizeof(double) * (size_t)n);
        memcpy(xc, x, sizeof(double) * (size_t)n);
        int rc = modal_analyse(M->prog, M->g, &in, nu, t, xc, label, &out[k], e);
        free(xc);
        if (rc != 0) break;
    }
    if (k < 3)
        for (int j = 0; j < k; j++) modal_result_free(&out[j]);
    free(x);
    gb_model_free(M);
    free(M);
    return k < 3 ? -1 : 3;
}

/* ---- formatting ------------------------------------------------------------ */

static int rows_of(const modal_result *r, int max_modes)
{
    return max_modes > 0 && max_modes < r->nmodes ? max_modes : r->nmodes;
}

void modal_table_text(const modal_result *r, int n, int max_modes, sl_buf *out)
{
    for (int k = 0; k < n; k++) {
        sl_buf_printf(out, "modes at t = %.4g s, %s (%d states, %d oscillatory modes)\n",
                      r[k].t_op, r[k].label, r[k].n, r[k].nosc);
        sl_buf_puts(out, "   #   f_n [Hz]     zeta      Re(lambda)    Im(lambda)   dominant members\n");
        int m = rows_of(&r[k], max_modes);
        for (int i = 0; i < m; i++) {
            const modal_mode *M = &r[k].modes[i];
            if (M->oscillatory)
                sl_buf_printf(out, "  %2d %11.5g %9.4f %13.5g %13.5g   %s\n", i + 1, M->freq_hz,
                              M->zeta, M->re, M->im, M->members);
            else
                sl_buf_printf(out, "  %2d %11s %9s %13.5g %13s   %s\n", i + 1, "real", "-",
                              M->re, M->re == 0 ? "integrator" : "", M->members);
        }
        sl_buf_puts(out, "\n");
    }
}

static void html_esc(sl_buf *b, const char *s)
{
    for (; *s; s++) {
        if (*s == '<') sl_buf_puts(b, "&lt;");
        else if (*s == '>') sl_buf_puts(b, "&gt;");
        else if (*s == '&') sl_buf_puts(b, "&amp;");
        else sl_buf_put(b, s, 1);
    }
}

void modal_table_html(const modal_result *r, int n, int max_modes, sl_buf *out)
{
    sl_buf_puts(out, "<table class=\"modal\">\n<thead><tr><th>state</th><th>#</th>"
                     "<th>f<sub>n</sub> [Hz]</th><th>&zeta;</th><th>Re &lambda; [1/s]</th>"
                     "<th>Im &lambda; [1/s]</th><th>dominant members (energy share)</th></tr>"
                     "</thead>\n<tbody>\n");
    for (int k = 0; k < n; k++) {
        int m = rows_of(&r[k], max_modes);
        for (int i = 0; i < m; i++) {
            const modal_mode *M = &r[k].modes[i];
            sl_buf_puts(out, "<tr>");
            if (i == 0) {
                sl_buf_printf(out, "<td rowspan=\"%d\">", m);
                html_esc(out, r[k].label);
                sl_buf_printf(out, "<br>t = %.4g s</td>", r[k].t_op);
            }
            if (M->oscillatory)
                sl_buf_printf(out, "<td>%d</td><td>%.5g</td><td>%.4f</td><td>%.5g</td>"
                              "<td>%.5g</td><td>", i + 1, M->freq_hz, M->zeta, M->re, M->im);
            else
                sl_buf_printf(out, "<td>%d</td><td>real</td><td>&ndash;</td><td>%.5g</td>"
                              "<td>0</td><td>", i + 1, M->re);
            html_esc(out, M->members);
            sl_buf_puts(out, "</td></tr>\n");
        }
    }
    sl_buf_puts(out, "</tbody>\n</table>\n");
}

static void tex_esc(sl_buf *b, const char *s)
{
    for (; *s; s++) {
        if (*s == '_' || *s == '%' || *s == '&' || *s == '#') sl_buf_printf(b, "\\%c", *s);
        else sl_buf_put(b, s, 1);
    }
}

void modal_table_latex(const modal_result *r, int n, int max_modes, sl_buf *out)
{
    sl_buf_puts(out, "\\begin{tabular}{rrrrrl}\n\\hline\n"
                     "\\# & $f_n$ [Hz] & $\\zeta$ & $\\Re\\lambda$ & $\\Im\\lambda$ & dominant "
                     "members \\\\\n\\hline\n");
    for (int k = 0; k < n; k++) {
        sl_buf_puts(out, "\\multicolumn{6}{l}{");
        tex_esc(out, r[k].label);
        sl_buf_printf(out, ", $t = %.4g$ s} \\\\\n", r[k].t_op);
        int m = rows_of(&r[k], max_modes);
        for (int i = 0; i < m; i++) {
            const modal_mode *M = &r[k].modes[i];
            if (M->oscillatory)
                sl_buf_printf(out, "%d & %.5g & %.4f & %.5g & %.5g & ", i + 1, M->freq_hz, M->zeta,
                              M->re, M->im);
            else
                sl_buf_printf(out, "%d & real & -- & %.5g & 0 & ", i + 1, M->re);
            tex_esc(out, M->members);
            sl_buf_puts(out, " \\\\\n");
        }
        sl_buf_puts(out, "\\hline\n");
    }
    sl_buf_puts(out, "\\end{tabular}\n");
}

void modal_matrices_text(const modal_result *r, sl_buf *out)
{
    sl_buf_printf(out, "linearised dx/dt = A x + B u at t = %.4g s (%s)\n", r->t_op, r->label);
    sl_buf_puts(out, "A =\n");
    for (int i = 0; i < r->n; i++) {
        sl_buf_printf(out, "  %-26s", r->state[i]);
        for (int j = 0; j < r->n; j++) sl_buf_printf(out, " %11.4g", r->A[i * r->n + j]);
        sl_buf_puts(out, "\n");
    }
    if (r->nu > 0) {
        sl_buf_puts(out, "B =");
        for (int k = 0; k < r->nu; k++) sl_buf_printf(out, " [%s]", r->input[k]);
        sl_buf_puts(out, "\n");
        for (int i = 0; i < r->n; i++) {
            sl_buf_printf(out, "  %-26s", r->state[i]);
            for (int k = 0; k < r->nu; k++) sl_buf_printf(out, " %11.4g", r->B[i * r->nu + k]);
            sl_buf_puts(out, "\n");
        }
    }
}

void modal_matrices_latex(const modal_result *r, sl_buf *out)
{
    sl_buf_printf(out, "%% linearised at t = %.4g s\n", r->t_op);
    sl_buf_printf(out, "A = \\left[\\begin{array}{*{%d}{r}}\n", r->n);
    for (int i = 0; i < r->n; i++) {
        for (int j = 0; j < r->n; j++)
            sl_buf_printf(out, "%s%.4g", j ? " & " : "", r->A[i * r->n + j]);
        sl_buf_puts(out, " \\\\\n");
    }
    sl_buf_puts(out, "\\end{array}\\right]\n");
    if (r->nu > 0) {
        sl_buf_printf(out, "\\qquad B = \\left[\\begin{array}{*{%d}{r}}\n", r->nu);
        for (int i = 0; i < r->n; i++) {
            for (int k = 0; k < r->nu; k++)
                sl_buf_printf(out, "%s%.4g", k ? " & " : "", r->B[i * r->nu + k]);
            sl_buf_puts(out, " \\\\\n");
        }
        sl_buf_puts(out, "\\end{array}\\right]\n");
    }
}
