/*
** trans_build.c -- bond graph and shift schedule of a transmission
** description (see trans_build.h).
*/
#include "trans_build.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* ---- the shift-element law ----------------------------------------------
** p[0] kf, p[1] peak; z[0] holds |w| (first-order, 10 ms) outside the
** slip-tracking windows and freezes inside them: the slip at the start of
** the inertia phase, from which the reference falls linearly to zero. */

#define HOLD_TAU 0.01

static double absw(double w) { return sqrt(w * w + 1e-6); }

static int window_of(const trb_claw *c, double t)
{
    for (int k = 0; k < c->nwin; k++)
        if (t >= c->t0[k] && t < c->t1[k]) return k;
    return -1;
}

double trb_capacity(const trb_claw *c, double t, double w, double z)
{
    const bg_law *L = &c->base;
    double cap = L->sig.fn ? L->sig.fn(L->sig.ctx, t, NULL) : 0;
    int k = window_of(c, t);
    if (k >= 0) {
        double u = (t - c->t0[k]) / (c->t1[k] - c->t0[k]);
        double ref = z * (1 - u) + c->r1[k] * u;
        cap += c->K[k] * (absw(w) - ref);
    }
    if (cap < 0) cap = 0;
    if (cap > c->cap_max) cap = c->cap_max;
    return c->mu > 0 ? c->mu * cap : cap;
}

static double cl_target(const bg_law *L, double t, double w, const double *z)
{
    const trb_claw *c = (const trb_claw *)L;
    double cap = trb_capacity(c, t, w, z[0]);
    if (!(cap > 0)) return 0;
    double smax = L->p[1] * cap;
    switch (L->mode) {
    case CLUTCH_FWD: return cap;
    case CLUTCH_BWD: return -cap;
    default: {
        double T = L->p[0] * w;
        return T > smax ? smax : (T < -smax ? -smax : T);
    }
    }
}

/* p[2] tau: with a pressure lag z[1] is the element's torque,
** tau*z1' = target - z1 (physics.md 2.1 reading (a)). */
static double cl_eval(const bg_law *L, double t, double w, const double *z, double *zd)
{
    const trb_claw *c = (const trb_claw *)L;
    zd[0] = window_of(c, t) >= 0 ? 0 : (absw(w) - z[0]) / HOLD_TAU;
    double T = cl_target(L, t, w, z);
    if (L->p[2] > 0) {
        zd[1] = (T - z[1]) / L->p[2];
        return z[1];
    }
    return T;
}

static void cl_roots(const bg_law *L, double t, double w, const double *z, double *g)
{
    const trb_claw *c = (const trb_claw *)L;
    if (L->mode == CLUTCH_FWD || L->mode == CLUTCH_BWD) {
        g[0] = w;
        g[1] = w;
    } else {
        double smax = L->p[1] * trb_capacity(c, t, w, z[0]);
        g[0] = L->p[0] * w - smax;
        g[1] = L->p[0] * w + smax;
    }
}

static int cl_event(bg_law *L, double t, double w, const double *z)
{
    const trb_claw *c = (const trb_claw *)L;
    int old = L->mode;
    double smax = L->p[1] * trb_capacity(c, t, w, z[0]);
    double kfw = L->p[0] * w;
    if (L->mode == CLUTCH_FWD && w <= 0) L->mode = CLUTCH_STUCK;
    if (L->mode == CLUTCH_BWD && w >= 0) L->mode = CLUTCH_STUCK;
    if (L->mode == CLUTCH_STUCK || L->mode == CLUTCH_FREE) {
        L->mode = CLUTCH_STUCK;
        double tol = 1e-9 * smax + 1e-12;
        if (kfw > smax + tol) L->mode = CLUTCH_FWD;
        else if (kfw < -smax - tol) L->mode = CLUTCH_BWD;
    }
    return L->mode != old;
}

static const bg_law_class TR_CLAW = {"shift_element", 1, 2, cl_eval, cl_roots, cl_event, NULL,
                                     NULL};
static const bg_law_class TR_CLAW_LAG = {"shift_element_lag", 2, 2, cl_eval, cl_roots, cl_event,
                                         NULL, NULL};

/* ---- graph helpers -------------------------------------------------------- */

typedef struct bb {
    bg_graph *g;
    sl_err *e;
    int fail;
} bb;

static int N(bb *B, int kind, const char *name, double v)
{
    if (B->fail) return -1;
    int id = bg_add(B->g, kind, name, v, B->e);
    if (id < 0) B->fail = 1;
    return id;
}

static void L(bb *B, int a, int b)
{
    if (B->fail) return;
    if (bg_bond(B->g, a, b, B->e) < 0) B->fail = 1;
}

static void addR(tr_model *M, int id)
{
    if (id >= 0 && M->nR < 96) M->n_R[M->nR++] = id;
}

/* Spring-damper between 1-junctions ja -> jb (relative speed wa - wb). */
static void spring_damper(bb *B, tr_model *M, const char *name, int ja, int jb, double k,
                          double c, int *cid, int *rid)
{
    char buf[160];
    snprintf(buf, sizeof buf, "0_%s", name);
    int z = N(B, BG_J0, buf, 0);
    L(B, ja, z);
    L(B, z, jb);
    snprintf(buf, sizeof buf, "1_%s", name);
    int r = N(B, BG_J1, buf, 0);
    L(B, z, r);
    snprintf(buf, sizeof buf, "K_%s", name);
    *cid = N(B, BG_C, buf, k);
    L(B, r, *cid);
    snprintf(buf, sizeof buf, "R_%s", name);
    *rid = N(B, BG_R, buf, c > 0 ? c : 1e-9);
    L(B, r, *rid);
    addR(M, *rid);
}

/* A mesh: deflection rate sum_k coef[k]*w(j[k]) on a 0-junction (positive
** coefficients through TFs into it, TF_NAME_i; negative ones out of it,
** TF_NAME_nk), with the mesh spring and damper on a 1-junction. */
static void mesh(bb *B, tr_model *M, const char *name, const int *j, const double *coef, int n,
                 double k, double c, int *kid, int *rid)
{
    char buf[160];
    snprintf(buf, sizeof buf, "0_%s", name);
    int z = N(B, BG_J0, buf, 0);
    for (int i = 0, nn = 0; i < n; i++) {
        if (coef[i] == 0 || j[i] < 0) continue;
        if (coef[i] > 0) {
            snprintf(buf, sizeof buf, "TF_%s_%d", name, i);
            int tf = N(B, BG_TF, buf, coef[i]);
            L(B, j[i], tf);
            L(B, tf, z);
        } else {
            snprintf(buf, sizeof buf, "TF_%s_n%d", name, nn++);
            int tf = N(B, BG_TF, buf, -1.0 / coef[i]);
            L(B, z, tf);
            L(B, tf, j[i]);
        }
    }
    snprintf(buf, sizeof buf, "1_%s", name);
    int r = N(B, BG_J1, buf, 0);
    L(B, z, r);
    snprintf(buf, sizeof buf, "K_%s", name);
    *kid = N(B, BG_C, buf, k);
    if (!B->fail) bg_set_unit(B->g, *kid, "m", B->e);
    L(B, r, *kid);
    snprintf(buf, sizeof buf, "R_%s", name);
    *rid = N(B, BG_R, buf, c);
    L(B, r, *rid);
    addR(M, *rid);
}

/* ---- inertias and the rigid reduced model ------------------------------ */

/* Absolute speed of planet k of set s per unit shaft speeds: row over shafts. */
static void planet_row(const tr_desc *t, int s, int k, double *row)
{
    const tr_gearset *G = &t->set[s];
    memset(row, 0, sizeof(double) * (size_t)t->nshafts);
    int c = t->mem_shaft[G->member[G->nmem - 1]];
    int ref = t->mem_shaft[G->member[0]];
    double coef;
    const int *z = G->z;
    if (G->type == TR_SIMPLE) coef = -(double)z[TR_G_SUN] / z[TR_G_P1];
    else if (G->type == TR_DOUBLE_PINION)
        coef = k ? (double)z[TR_G_SUN] / z[TR_G_P2] : -(double)z[TR_G_SUN] / z[TR_G_P1];
    else if (k == 0) coef = -(double)z[TR_G_SUN] / z[TR_G_P1];
    else {
        ref = t->mem_shaft[G->member[1]];
        coef = -(double)z[TR_G_SUNL] / z[TR_G_P2];
    }
    row[c] += 1 - coef;
    row[ref] += coef;
}

static int nplanet_types(const tr_gearset *G) { return G->type == TR_SIMPLE ? 1 : 2; }

/* The vehicle's rolling and grade force, N (0 without a vehicle). */
static double grade_force(const tr_desc *t)
{
    if (!t->veh.present) return 0;
    const tr_vehicle *V = &t->veh;
    double th = atan(V->grade_pct / 100);
    return V->mass * 9.81 * (V->crr * cos(th) + sin(th));
}

/* Load torque at the output shaft for output speed w (N*m, resisting), with
** F0 = grade_force(t) (the pre-simulation computes it once). */
static double load_with(const tr_desc *t, double F0, double w)
{
    if (t->veh.present) {
        const tr_vehicle *V = &t->veh;
        double ww = w / V->final_drive, r = V->wheel_r;
        double F = F0 + 0.5 * V->rho_air * V->cd_a * ww * r * ww * r;
        return F * r / V->final_drive;
    }
    const tr_drive *D = &t->drive;
    return D->load_torque + D->load_c1 * w + D->load_c2 * w * fabs(w);
}

static double load_at_output(const tr_desc *t, double w)
{
    return load_with(t, grade_force(t), w);
}

/* Effective inertia at the input of gear g (rigid, per unit input speed). */
static double gear_inertia(const tr_model *M, int g)
{
    const tr_desc *t = M->t;
    const tr_gear *G = &t->gear[g];
    double J = 0, row[TR_MAX_SHAFTS];
    for (int i = 0; i < t->nshafts; i++) J += M->J_shaft[i] * G->shaft_w[i] * G->shaft_w[i];
    for (int s = 0; s < t->nsets; s++)
        for (int k = 0; k < nplanet_types(&t->set[s]); k++) {
            planet_row(t, s, k, row);
            double w = 0;
            for (int i = 0; i < t->nshafts; i++) w += row[i] * G->shaft_w[i];
            J += M->J_planet[s][k] * w * w;
        }
    J += M->J_load * G->shaft_w[t->output] * G->shaft_w[t->output];
    return J;
}

/* The two-degree-of-freedom neutral of a shift (the elements common to
** both gears engaged): shaft speeds w = Nb q' for two coordinates q, and the
** inverse of its reduced (rigid) inertia matrix. Returns 0 or -1. */
typedef struct nmodel {
    double Nb[TR_MAX_SHAFTS][2];
    double Mi[2][2];
} nmodel;

static int neutral_model(const tr_model *M, const tr_shift *S, nmodel *nm)
{
    const tr_desc *t = M->t;
    int n = t->nshafts;
    double A[(2 * TR_MAX_SETS + TR_MAX_ELEMS + TR_MAX_SHAFTS) * TR_MAX_SHAFTS];
    double vt[TR_MAX_SHAFTS * TR_MAX_SHAFTS], sv[TR_MAX_SHAFTS], sup[TR_MAX_SHAFTS];
    memset(A, 0, sizeof A);
    int nr = 0;
    for (int s = 0; s < t->nsets; s++) {
        const tr_gearset *G = &t->set[s];
        double *r = A + nr * n;
        if (G->type == TR_RAVIGNEAUX) {
            int ss = t->mem_shaft[G->member[0]], sl = t->mem_shaft[G->member[1]],
                sr = t->mem_shaft[G->member[2]], sc = t->mem_shaft[G->member[3]];
            double zs = G->z[TR_G_SUN], zl = G->z[TR_G_SUNL], zr = G->z[TR_G_RING];
            r[ss] += zs, r[sr] -= zr, r[sc] += zr - zs;
            r = A + (++nr) * n;
            r[sl] += zl, r[sr] += zr, r[sc] -= zl + zr;
            nr++;
            continue;
        }
        int ss = t->mem_shaft[G->member[0]], sr = t->mem_shaft[G->member[1]],
            sc = t->mem_shaft[G->member[2]];
        double zs = G->z[TR_G_SUN], zr = G->z[TR_G_RING];
        if (G->type == TR_SIMPLE) r[ss] += zs, r[sr] += zr, r[sc] -= zs + zr;
        else r[ss] += zs, r[sr] -= zr, r[sc] += zr - zs;
        nr++;
    }
    for (int i = 0; i < n; i++)
        if (t->shaft[i].grounded) A[(nr++) * n + i] = 1;
    const tr_gear *G0 = &t->gear[S->from];
    for (int k = 0; k < G0->neng; k++) {
        int e = G0->eng[k];
        if (e == S->off) continue;
        A[nr * n + t->elem[e].a] += 1;
        if (t->elem[e].b >= 0) A[nr * n + t->elem[e].b] -= 1;
        nr++;
    }
    if (tr_dgesvd(nr, n, A, sv, vt, sup) != 0) return -1;
    /* basis of the null space: the last two right singular vectors */
    for (int i = 0; i < n; i++) {
        nm->Nb[i][0] = vt[(n - 2) * n + i];
        nm->Nb[i][1] = vt[(n - 1) * n + i];
    }
    double Mr[2][2] = {{0, 0}, {0, 0}}, row[TR_MAX_SHAFTS];
    for (int i = 0; i < n; i++) {
        double J = M->J_shaft[i] + (i == t->output ? M->J_load : 0);
        for (int p = 0; p < 2; p++)
            for (int q = 0; q < 2; q++) Mr[p][q] += J * nm->Nb[i][p] * nm->Nb[i][q];
    }
    for (int s = 0; s < t->nsets; s++)
        for (int k = 0; k < nplanet_types(&t->set[s]); k++) {
            planet_row(t, s, k, row);
            double pn[2] = {0, 0};
            for (int i = 0; i < n; i++)
                for (int p = 0; p < 2; p++) pn[p] += row[i] * nm->Nb[i][p];
            for (int p = 0; p < 2; p++)
                for (int q = 0; q < 2; q++) Mr[p][q] += M->J_planet[s][k] * pn[p] * pn[q];
        }
    double det = Mr[0][0] * Mr[1][1] - Mr[0][1] * Mr[1][0];
    if (!(fabs(det) > 0)) return -1;
    nm->Mi[0][0] = Mr[1][1] / det;
    nm->Mi[0][1] = -Mr[0][1] / det;
    nm->Mi[1][0] = -Mr[1][0] / det;
    nm->Mi[1][1] = Mr[0][0] / det;
    return 0;
}

/* An element's slip (w_a - w_b) as a row over the two coordinates. */
static void nm_elem(const tr_desc *t, const nmodel *nm, int el, double c[2])
{
    const tr_element *E = &t->elem[el];
    for (int p = 0; p < 2; p++) c[p] = nm->Nb[E->a][p] - (E->b >= 0 ? nm->Nb[E->b][p] : 0);
}

/* u' Minv v. */
static double nm_dot(const nmodel *nm, const double u[2], const double v[2])
{
    double r = 0;
    for (int p = 0; p < 2; p++)
        for (int q = 0; q < 2; q++) r += u[p] * nm->Mi[p][q] * v[q];
    return r;
}

/* The generalised forces of shaft torques tau. */
static void nm_force(const tr_desc *t, const nmodel *nm, const double *tau, double f[2])
{
    f[0] = f[1] = 0;
    for (int p = 0; p < 2; p++)
        for (int i = 0; i < t->nshafts; i++) f[p] += nm->Nb[i][p] * tau[i];
}

/* The neutral of a shift: with the oncoming slip c'w, torques tau on the
** shafts, a = c'N Minv N'tau and b = c'N Minv N'c. Returns 0 or -1. */
static int neutral_ab(const tr_model *M, const tr_shift *S, const double *tau, double *a,
                      double *b)
{
    nmodel nm;
    if (neutral_model(M, S, &nm) != 0) return -1;
    double cn[2], tn[2];
    nm_elem(M->t, &nm, S->on, cn);
    nm_force(M->t, &nm, tau, tn);
    *a = nm_dot(&nm, cn, tn);
    *b = nm_dot(&nm, cn, cn);
    return *b > 0 ? 0 : -1;
}

/* ---- the schedule ----------------------------------------------------------
** A rigid pre-simulation of the drive (one degree of freedom per gear)
** estimates the speeds at each shift; the reduced two-degree-of-freedom
** model of the shift gives the oncoming capacity that brings its slip to
** zero over the inertia phase. */

static double base_torque(const tr_desc *t, double tm)
{
    const tr_drive *D = &t->drive;
    if (D->has_profile) return sig_value(&t->profile, tm);
    return tm < D->launch_s ? D->torque * tm / D->launch_s : D->torque;
}

double trb_input_torque(const tr_model *M, double tm)
{
    return base_torque(M->t, tm) * sig_value(&M->torque, tm) + sig_value(&M->blip, tm);
}

/* trb_input_torque of the model's own tables (sig_at: the search starts at
** the last query's interval), the same value */
static double input_torque_at(tr_model *M, double tm)
{
    return base_torque(M->t, tm) * sig_at(&M->torque, tm) + sig_at(&M->blip, tm);
}

/* ---- the pre-simulation's input torque ------------------------------------
** The input torque is a pure function of time, constant over long spans of a
** drive (after the launch ramp, away from the cuts and blips of the shifts):
** the pre-simulation evaluates it once per such span. sig_span tells where a
** signal provably returns one value: a table returns its end values beyond
** its ends, and p[lo].v + (p[hi].v - p[lo].v)*u = p[lo].v + 0 exactly between
** two equal finite points (not -0, which + 0 would turn into +0). */
static int sig_span(const sl_sig *s, double tm, double *until)
{
    *until = INFINITY;
    if (s->type == SIG_CONST) return 1;
    if (s->type != SIG_TABLE) {
        *until = tm; /* may vary: ask again at the next step */
        return 0;
    }
    int n = s->n;
    if (n == 0 || tm >= s->p[n - 1].t) return 1;
    if (tm < s->p[0].t) {
        *until = s->p[0].t;
        return 1;
    }
    int lo = 0;
    while (!(tm < s->p[lo + 1].t)) lo++; /* p[lo].t <= tm < p[lo + 1].t */
    double v = s->p[lo].v;
    *until = s->p[lo + 1].t;
    return s->p[lo + 1].v == v && isfinite(v) && !(v == 0 && signbit(v));
}

/* Is the input torque constant over [tm, *until)? 0: it may vary before
** *until (where it may become constant). */
static int torque_span(const tr_model *M, double tm, double *until)
{
    const tr_drive *D = &M->t->drive;
    double ub = INFINITY, uc, ux;
    int cb;
    if (D->has_profile) cb = sig_span(&M->t->profile, tm, &ub);
    else if (!(cb = !(tm < D->launch_s))) ub = D->launch_s; /* base_torque's branch */
    int cc = sig_span(&M->torque, tm, &uc), cx = sig_span(&M->blip, tm, &ux);
    *until = fmin(ub, fmin(uc, ux));
    return cb && cc && cx;
}

/* input_torque_at for the pre-simulation's times (non-decreasing): the value
** of the span it is constant over, computed at the span's first step. */
typedef struct tspan {
    double end, T;
    int cst;
} tspan;

static double presim_torque(tr_model *M, tspan *sp, double tm)
{
    if (!(tm < sp->end)) {
        sp->cst = torque_span(M, tm, &sp->end);
        if (sp->cst) sp->T = input_torque_at(M, tm);
    }
    return sp->cst ? sp->T : input_torque_at(M, tm);
}

static double torque_fn(void *ctx, double tm, const double *x)
{
    (void)x;
    return input_torque_at(ctx, tm);
}

/* A slip-tracking window [t0, t1) of element k's law, gain K, reference r1
** at t1; -1 when its law has TRB_MAXWIN already. */
static int add_window(tr_model *M, int k, double t0, double t1, double K, double r1)
{
    trb_claw *c = &M->claw[k];
    if (c->nwin >= TRB_MAXWIN) return -1;
    c->t0[c->nwin] = t0;
    c->t1[c->nwin] = t1;
    c->K[c->nwin] = K;
    c->r1[c->nwin] = r1;
    c->nwin++;
    M->win_mask |= 1u << k;
    return 0;
}

static int sched_full(const tr_shift *S, sl_err *e)
{
    return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: drive.shifts: too many shifts of one element "
                     "for its schedule (at most %d tracked shifts per element)", S->at.file,
                     S->at.line, TRB_MAXWIN);
}

/* The rigid model's torques on the shafts at input speed w_in in gear g:
** the engine at time tm (with the cut and blip of the schedule) less its
** drag, and the load at the output. */
static void shaft_torques(const tr_model *M, int g, double tm, double w_in, double *tau)
{
    const tr_desc *t = M->t;
    memset(tau, 0, sizeof(double) * TR_MAX_SHAFTS);
    tau[t->input] = trb_input_torque(M, tm) - t->drive.c_engine * w_in;
    tau[t->output] -= load_at_output(t, w_in / t->gear[g].ratio);
}

/* Inertia phase first (power-on downshift, power-off upshift), shift k
** starting at input speed w_in in its from-gear: over the inertia phase
** [start, sync] the offgoing element holds the torque T_off that lets the
** engine torque (or drag) bring the oncoming slip linearly to zero, its own
** slip tracking a reference rising to the slip it will have at sync; in the
** torque phase [sync, start + duration] the oncoming element holds the new
** gear (1.3 x the torque the reduced model asks for) while the offgoing one
** ramps to zero; then full capacity. Returns 0 or -1 with e. */
static int schedule_inertia_first(tr_model *M, int k, double w_in, sl_err *e)
{
    const tr_desc *t = M->t;
    const tr_shift *S = &t->shift[k];
    trb_phase *P = &M->ph[k];
    const tr_element *On = &t->elem[S->on], *Off = &t->elem[S->off];
    const char *gf = t->gear[S->from].name, *gt = t->gear[S->to].name;
    double D = S->duration, ti = P->sync_design - S->start, tp = P->lock_design - P->sync_design;
    nmodel nm;
    if (neutral_model(M, S, &nm) != 0)
        return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: drive.shifts: shift %s>%s: the transmission "
                         "with %s released is not a two-degree-of-freedom neutral", S->at.file,
                         S->at.line, gf, gt, Off->name);
    double tau[TR_MAX_SHAFTS], f[2], con[2], cof[2];
    shaft_torques(M, S->from, S->start + 0.5 * ti, w_in, tau);
    nm_force(t, &nm, tau, f);
    nm_elem(t, &nm, S->on, con);
    nm_elem(t, &nm, S->off, cof);
    double a = nm_dot(&nm, con, f), d = nm_dot(&nm, con, cof);
    double b_on = nm_dot(&nm, con, con), b_off = nm_dot(&nm, cof, cof);
    double s0 = t->gear[S->from].slip[S->on] * w_in;
    double sig = s0 >= 0 ? 1 : -1;
    double so = t->gear[S->to].slip[S->off] >= 0 ? 1 : -1;
    /* d|s_on|/dt = sig*(a - T*so*d) = -|s0|/ti */
    double den = sig * so * d;
    double Toff = fabs(den) > 0 ? (sig * a + fabs(s0) / ti) / den : -1;
    if (!(Toff >= 0))
        return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: drive.shifts: shift %s>%s (%s, inertia phase "
                         "first): the engine torque cannot move the input %.0f rad/s in %.3g s "
                         "even with %s fully released (lengthen the shift, or give it "
                         ":torque_first)", S->at.file, S->at.line, gf, gt,
                         S->power_on ? "power-on" : "power-off", fabs(s0), ti, Off->name);
    if (Toff > Off->capacity)
        return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: drive.shifts: shift %s>%s needs %.0f N*m "
                         "on %s in its inertia phase, above its capacity_Nm = %g (lengthen the "
                         "shift)", S->at.file, S->at.line, gf, gt, Toff, Off->name,
                         Off->capacity);
    /* the output's speed at sync (rigid estimate), hence the offgoing slip */
    double ft[2];
    for (int p = 0; p < 2; p++) ft[p] = f[p] - Toff * so * cof[p];
    double cout[2] = {nm.Nb[t->output][0], nm.Nb[t->output][1]};
    double w_out_sync = w_in / t->gear[S->from].ratio + nm_dot(&nm, cout, ft) * ti;
    double s1 = fabs(t->gear[S->to].slip[S->off] * t->gear[S->to].ratio * w_out_sync);
    P->t_off = Toff;
    P->s1_est = s1;
    P->s0_est = fabs(s0);
    /* the oncoming element's torque to hold the new gear: at sync with the
    ** offgoing element still at T_off, and with it released */
    double hold0 = fmin(On->capacity, 1.3 * fabs(s0) / (ti * b_on));
    double hold1 = fmin(On->capacity, fmax(hold0, 1.3 * fabs(a) / b_on));
    P->t_ff = hold1;
    P->k_gain = 1.0 / (b_off * 0.05 * ti);
    /* offgoing: down to T_off (tracking its slip), then to zero in the torque phase */
    sl_sig *o = &M->cap[S->off];
    if (sig_table_add(o, S->start, Off->capacity) ||
        sig_table_add(o, S->start + 0.05 * ti, Toff) || sig_table_add(o, P->sync_design, Toff) ||
        sig_table_add(o, P->lock_design, 0))
        return sched_full(S, e);
    if (add_window(M, S->off, S->start, P->sync_design, P->k_gain, s1) != 0)
        return sched_full(S, e);
    /* oncoming: filled during the inertia phase, catches at sync, holds, full */
    sl_sig *c = &M->cap[S->on];
    double catch0 = P->sync_design - 0.03 * D;
    if (sig_table_add(c, catch0, 0) || sig_table_add(c, P->sync_design, hold0) ||
        sig_table_add(c, P->sync_design + 0.5 * tp, hold1) ||
        sig_table_add(c, P->lock_design, hold1) ||
        sig_table_add(c, P->lock_design + 0.1 * D, On->capacity))
        return sched_full(S, e);
    return 0;
}

/* The input torque's cut factor (1 until the shifts' cuts) and blip (0):
** built only when something reads them (an engine input, the
** pre-simulation, a shift's cut or blip: their breakpoints), so a speed or
** motor input (the study's gearbox) does not touch their pages. */
static void torque_tables(tr_model *M)
{
    sig_reset(&M->torque, SIG_CONST);
    sig_reset(&M->blip, SIG_CONST);
    sig_table_add(&M->torque, 0, 1);
    M->has_torque = 1;
}

/* Does shift k's schedule read the pre-simulated input speed? (The inertia
** phase first, or an oncoming element the scheduler drives; a one-way clutch
** or a scheduled element comes on without it.) */
static int reads_speed(const tr_desc *t, int k)
{
    const tr_shift *S = &t->shift[k];
    const tr_element *On = &t->elem[S->on];
    return S->order == TR_INERTIA_FIRST || !(On->type == TR_OWC || On->has_schedule);
}

static int schedule(tr_model *M, sl_err *e)
{
    const tr_desc *t = M->t;
    const tr_drive *D = &t->drive;
    /* the phases of every shift; the input torque's cut factor (power on:
    ** over the inertia phase of an upshift, over the torque phase of a
    ** downshift) and blip (power-off downshifts, over the inertia phase) */
    int last = -1; /* the last shift whose schedule reads the pre-simulated speed */
    for (int k = 0; k < t->nshifts; k++)
        if (reads_speed(t, k)) last = k;
    if (!(D->speed_input || D->motor_input) || last >= 0) torque_tables(M);
    for (int k = 0; k < t->nshifts; k++) {
        const tr_shift *S = &t->shift[k];
        trb_phase *P = &M->ph[k];
        double fill = t->elem[S->on].fill_s;
        P->order = S->order;
        P->start = S->start;
        P->fill_end = S->start + fill;
        P->lock_design = S->start + S->duration;
        double c0, c1; /* the window of the cut or blip */
        if (S->order == TR_INERTIA_FIRST) {
            P->sync_design = S->start + (1 - D->torque_fraction) * S->duration;
            P->torque_end = P->lock_design;
            if (P->fill_end > P->sync_design - 0.05 * S->duration)
                return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: drive.shifts: shift %s>%s: the fill "
                                 "of %s (%g s) does not end before the inertia phase (%g s)",
                                 S->at.file, S->at.line, t->gear[S->from].name,
                                 t->gear[S->to].name, t->elem[S->on].name, fill,
                                 P->sync_design - S->start);
            c0 = P->sync_design;
            c1 = P->lock_design;
        } else {
            P->torque_end = P->fill_end + D->torque_fraction * S->duration;
            P->sync_design = P->lock_design;
            if (P->torque_end > S->start + 0.8 * S->duration)
                return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: drive.shifts: shift %s>%s: the fill "
                                 "(%g s) and torque phase leave less than 20 %% of %g s for the "
                                 "inertia phase", S->at.file, S->at.line, t->gear[S->from].name,
                                 t->gear[S->to].name, fill, S->duration);
            c0 = P->torque_end;
            c1 = P->lock_design;
        }
        double w = c1 - c0;
        if (S->power_on && D->torque_reduction > 0) {
            if (!M->has_torque) torque_tables(M);
            if (sig_table_add(&M->torque, c0, 1) ||
                sig_table_add(&M->torque, c0 + 0.1 * w, 1 - D->torque_reduction) ||
                sig_table_add(&M->torque, c1, 1 - D->torque_reduction) ||
                sig_table_add(&M->torque, c1 + 0.1 * S->duration, 1))
                return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: drive.shifts: too many shifts for "
                                 "the torque schedule", S->at.file, S->at.line);
        }
        if (!S->power_on && !S->upshift && D->torque_blip > 0) {
            if (!M->has_torque) torque_tables(M);
            if (sig_table_add(&M->blip, c0, 0) ||
                sig_table_add(&M->blip, c0 + 0.1 * w, D->torque_blip) ||
                sig_table_add(&M->blip, c1, D->torque_blip) ||
                sig_table_add(&M->blip, c1 + 0.1 * S->duration, 0))
                return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: drive.shifts: too many shifts for "
                                 "the torque blip schedule", S->at.file, S->at.line);
        }
    }
    /* capacities: engaged in the launch gear = full from t = 0 */
    const tr_gear *G0 = &t->gear[D->launch];
    for (int el = 0; el < t->nelems; el++) {
        int on = 0;
        for (int k = 0; k < G0->neng; k++) on |= G0->eng[k] == el;
        sig_reset(&M->cap[el], SIG_CONST);
        sig_table_add(&M->cap[el], 0, on ? t->elem[el].capacity : 0);
    }
    /* rigid pre-simulation, as far as the last shift that reads its speed */
    double w_in = 0, tt = 0, h = 1e-3;
    tspan sp = {-INFINITY, 0, 0};
    double F0 = grade_force(t);
    int g = D->launch;
    for (int k = 0; k < t->nshifts; k++) {
        const tr_shift *S = &t->shift[k];
        trb_phase *P = &M->ph[k];
        double Jg = k <= last ? gear_inertia(M, g) : 0;
        double t_plan = S->order == TR_INERTIA_FIRST ? S->start : P->torque_end;
        double ratio = t->gear[g].ratio, c_eng = D->c_engine, launch_s = D->launch_s;
        while (k <= last && tt < t_plan) {
            double w_out = w_in / ratio;
            double Tin = presim_torque(M, &sp, tt) - c_eng * w_in;
            double Tl = tt < launch_s ? load_with(t, F0, w_out) * tt / launch_s
                                      : load_with(t, F0, w_out);
            w_in += h * (Tin - Tl / ratio) / Jg;
            if (w_in < 0) w_in = 0;
            tt += h;
        }
        double w_out = w_in / t->gear[g].ratio;
        const tr_element *On = &t->elem[S->on];
        if (S->order == TR_INERTIA_FIRST) {
            if (schedule_inertia_first(M, k, w_in, e) != 0) return -1;
        } else if (On->type == TR_OWC || On->has_schedule) {
            /* a one-way clutch comes on by itself when its slip reverses: only the
            ** offgoing element is scheduled, and the inertia phase is the engine's */
            const tr_element *Off = &t->elem[S->off];
            sl_sig *o = &M->cap[S->off];
            if (Off->type != TR_OWC && !Off->has_schedule &&
                (sig_table_add(o, S->start, Off->capacity) || sig_table_add(o, P->torque_end, 0)))
                return sched_full(S, e);
            P->t_ff = 0;
        } else {
            double ti = P->lock_design - P->torque_end;
            double tau[TR_MAX_SHAFTS];
            shaft_torques(M, g, P->torque_end + 0.5 * ti, w_in, tau);
            double T = base_torque(t, P->torque_end);
            double a, b;
            if (neutral_ab(M, S, tau, &a, &b) != 0)
                return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: drive.shifts: shift %s>%s: the "
                                 "transmission with %s released is not a two-degree-of-freedom "
                                 "neutral", S->at.file, S->at.line, t->gear[S->from].name,
                                 t->gear[S->to].name, t->elem[S->off].name);
            double s0 = t->gear[g].slip[S->on] * w_in;
            double sig = s0 >= 0 ? 1 : -1;
            double Tff = (sig * a + fabs(s0) / ti) / b;
            if (Tff < 0) Tff = 0;
            P->t_ff = Tff;
            P->s0_est = fabs(s0);
            P->k_gain = 1.0 / (b * 0.05 * ti);
            if (Tff > On->capacity)
                return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: drive.shifts: shift %s>%s needs %.0f "
                                 "N*m on %s, above its capacity_Nm = %g (lengthen the shift)",
                                 S->at.file, S->at.line, t->gear[S->from].name,
                                 t->gear[S->to].name, Tff, On->name, On->capacity);
            /* oncoming: fill, ramp, hold (+ tracking), full */
            sl_sig *c = &M->cap[S->on];
            int bad = sig_table_add(c, P->fill_end, 0) || sig_table_add(c, P->torque_end, Tff) ||
                      sig_table_add(c, P->lock_design, Tff) ||
                      sig_table_add(c, P->lock_design + 0.1 * S->duration, On->capacity);
            if (add_window(M, S->on, P->torque_end, P->lock_design, P->k_gain, 0) != 0)
                return sched_full(S, e);
            /* offgoing: from 1.3 x its static torque to zero over the torque phase */
            const tr_element *Off = &t->elem[S->off];
            if (Off->type != TR_OWC && !Off->has_schedule) {
                double sn = t->gear[S->to].slip[S->off];
                double r0 = t->gear[S->from].ratio, r1 = t->gear[S->to].ratio;
                double Ts = fabs(sn) > 1e-9 ? fabs(T) * fabs(1 - r0 / r1) / fabs(sn)
                                            : Off->capacity;
                double hold = fmin(Off->capacity, 1.3 * Ts);
                sl_sig *o = &M->cap[S->off];
                bad = bad || sig_table_add(o, S->start, Off->capacity) ||
                      sig_table_add(o, P->fill_end, hold) || sig_table_add(o, P->torque_end, 0);
            }
            if (bad) return sched_full(S, e);
        }
        /* on to the new gear: the output keeps its speed */
        (void)w_out;
        if (k < last) {
            while (tt < P->lock_design) {
                double Tin = presim_torque(M, &sp, tt) - c_eng * w_in;
                w_in += h * (Tin - load_with(t, F0, w_in / ratio) / ratio) / Jg;
                tt += h;
            }
            w_in = w_in / t->gear[g].ratio * t->gear[S->to].ratio;
        }
        g = S->to;
    }
    return 0;
}

/* ---- the graph -------------------------------------------------------------- */

/* Shaft i: its 1-junction with the inertia and the drag (only when positive),
** or a zero-flow source for the housing. */
static void emit_shaft(bb *B, tr_model *M, int i)
{
    const tr_desc *t = M->t;
    const tr_drive *D = &t->drive;
    char buf[96];
    snprintf(buf, sizeof buf, "1_%s", t->shaft[i].name);
    M->j_shaft[i] = N(B, BG_J1, buf, 0);
    M->n_shaft_I[i] = -1;
    if (t->shaft[i].grounded) {
        snprintf(buf, sizeof buf, "Sf_%s", t->shaft[i].name);
        int sf = N(B, BG_SF, buf, 0);
        L(B, sf, M->j_shaft[i]);
        return;
    }
    snprintf(buf, sizeof buf, "J_%s", t->shaft[i].name);
    M->n_shaft_I[i] = N(B, BG_I, buf, M->J_shaft[i]);
    L(B, M->j_shaft[i], M->n_shaft_I[i]);
    int engine = i == t->input && !D->speed_input && !D->motor_input;
    double c = M->sd * (engine ? D->c_engine : t->shaft[i].drag);
    if (c > 0) {
        snprintf(buf, sizeof buf, "R_%s", t->shaft[i].name);
        int r = N(B, BG_R, buf, c);
        L(B, M->j_shaft[i], r);
        addR(M, r);
    }
}

/* The shaft of member loc of set s, once. */
static void emit_member_shaft(bb *B, tr_model *M, int s, int loc, int *done)
{
    int sh = M->t->mem_shaft[M->t->set[s].member[loc]];
    if (sh >= 0 && !done[sh]) {
        done[sh] = 1;
        emit_shaft(B, M, sh);
    }
}

/* Inertias, in a fixed order (the state order): per gearset its sun
** shaft(s), its planets, its carrier shaft, its ring shaft; then the shafts
** no set reaches; then the load inertia (no vehicle). A one-set transmission
** names its planets, meshes and bearings p1, m1, pb1; more sets prefix them
** with the set's name (PS1.p1, m_PS1_1, PS1.pb1). */
static void emit_inertias(bb *B, tr_model *M)
{
    const tr_desc *t = M->t;
    int done[TR_MAX_SHAFTS] = {0};
    char buf[96], pfx[TR_NAME + 2];
    for (int s = 0; s < t->nsets; s++) {
        const tr_gearset *G = &t->set[s];
        int rav = G->type == TR_RAVIGNEAUX;
        snprintf(pfx, sizeof pfx, "%s%s", t->nsets > 1 ? G->name : "", t->nsets > 1 ? "." : "");
        emit_member_shaft(B, M, s, 0, done);
        if (rav) emit_member_shaft(B, M, s, 1, done);
        for (int k = 0; k < nplanet_types(G); k++) {
            snprintf(buf, sizeof buf, "1_%sp%d", pfx, k + 1);
            M->j_planet[s][k] = N(B, BG_J1, buf, 0);
            snprintf(buf, sizeof buf, "J_%sp%d", pfx, k + 1);
            M->n_planet_I[s][k] = N(B, BG_I, buf, M->J_planet[s][k]);
            L(B, M->j_planet[s][k], M->n_planet_I[s][k]);
        }
        emit_member_shaft(B, M, s, G->nmem - 1, done);
        emit_member_shaft(B, M, s, rav ? 2 : 1, done);
    }
    for (int i = 0; i < t->nshafts; i++)
        if (!done[i]) emit_shaft(B, M, i);
    M->j_load = -1;
    if (!t->veh.present) {
        M->j_load = N(B, BG_J1, "1_out", 0);
        M->n_load_I = N(B, BG_I, "J_out", M->J_load);
        L(B, M->j_load, M->n_load_I);
        if (t->drive.c_load_drag > 0) {
            int r = N(B, BG_R, "R_out", M->sd * t->drive.c_load_drag);
            L(B, M->j_load, r);
            addR(M, r);
        }
    }
}

/* The input: an engine torque on the input shaft, or a speed source / a PI
** speed-controlled motor on its rotor, through an input shaft. */
static void emit_input(bb *B, tr_model *M, sl_err *e)
{
    const tr_desc *t = M->t;
    const tr_drive *D = &t->drive;
    M->n_kin = M->n_rin = M->n_motor_I = -1;
    if (!D->speed_input && !D->motor_input) {
        M->n_src = N(B, BG_SE, "Se_engine", 0);
        L(B, M->n_src, M->j_shaft[t->input]);
        if (!B->fail) {
            bg_signal ts = {torque_fn, M};
            bg_set_signal(M->g, M->n_src, ts, e);
        }
        return;
    }
    sig_reset(&M->speed, SIG_CONST);
    sig_table_add(&M->speed, 0, 0);
    sig_table_add(&M->speed, D->launch_s, D->w_in);
    int js;
    if (D->motor_input) {
        js = N(B, BG_J1, "1_motor", 0);
        M->n_motor_I = N(B, BG_I, "J_motor", M->si * D->J_motor);
        L(B, js, M->n_motor_I);
        sig_copy(&M->motor_ff, &t->motor_ff);
        law_motor(&M->motor, M->sd * D->motor_kp, M->sd * D->motor_ki, D->motor_tmax, &M->motor_ff,
                  &M->speed);
        M->n_src = N(B, BG_R, "MOTOR", 0);
        L(B, js, M->n_src);
        if (!B->fail) bg_set_law(M->g, M->n_src, &M->motor, e);
    } else {
        M->n_src = N(B, BG_SF, "Sf_in", 0);
        js = N(B, BG_J1, bg_find(M->g, "1_input") < 0 ? "1_input" : "1_source", 0);
        L(B, M->n_src, js);
        if (!B->fail) bg_set_signal(M->g, M->n_src, sig_bind(&M->speed), e);
    }
    spring_damper(B, M, "shaft_in", js, M->j_shaft[t->input], M->sk * D->k_in, M->sd * D->c_in,
                  &M->n_kin, &M->n_rin);
}

/* Every mesh of set s in the carrier frame, then its planet bearings. */
static void emit_meshes(bb *B, tr_model *M, int s)
{
    const tr_desc *t = M->t;
    const tr_gearset *G = &t->set[s];
    char buf[96];
    int jc = M->j_shaft[t->mem_shaft[G->member[G->nmem - 1]]];
    for (int q = 0; q < G->nmesh; q++) {
        int wa = G->mesh_a[q], wb = G->mesh_b[q];
        int wheel[2] = {wa, wb}, jj[2];
        double Jw[2];
        for (int u = 0; u < 2; u++) {
            int w = wheel[u];
            if (w == TR_G_P1 || w == TR_G_P2) {
                jj[u] = M->j_planet[s][w == TR_G_P1 ? 0 : 1];
                Jw[u] = M->J_planet[s][w == TR_G_P1 ? 0 : 1];
            } else {
                int loc = w == TR_G_SUN ? 0 : (w == TR_G_RING ? (G->type == TR_RAVIGNEAUX ? 2 : 1) : 1);
                int sh = t->mem_shaft[G->member[loc]];
                jj[u] = M->j_shaft[sh];
                Jw[u] = M->J_shaft[sh];
            }
        }
        double ra = G->rb[wa], rbb = G->rb[wb];
        int j3[3];
        double c3[3];
        if (wb == TR_G_RING) { /* internal: rb_p*wp + (rb_r - rb_p)*wc - rb_r*wr */
            j3[0] = jj[0], j3[1] = jc, j3[2] = jj[1];
            c3[0] = ra, c3[1] = rbb - ra, c3[2] = -rbb;
        } else {
            j3[0] = jj[0], j3[1] = jj[1], j3[2] = jc;
            c3[0] = ra, c3[1] = rbb, c3[2] = -(ra + rbb);
        }
        /* stiffness and damping before scaling; a derived damping from the
        ** unscaled stiffness and inertias, so the scale factors act alone */
        double k0 = G->k_mesh[q] > 0 ? G->k_mesh[q] : G->planets * G->mesh[q].k_lin;
        double c = M->sd * G->c_mesh[q];
        if (!(G->c_mesh[q] > 0)) {
            double me = 1.0 / (ra * ra / (Jw[0] / M->si) + rbb * rbb / (Jw[1] / M->si));
            c = M->sd * 2 * (G->mesh_zeta > 0 ? G->mesh_zeta : 0.05) * sqrt(k0 * me);
        }
        double k = M->sk * k0;
        if (t->nsets > 1) snprintf(buf, sizeof buf, "m_%s_%d", G->name, q + 1);
        else snprintf(buf, sizeof buf, "m%d", q + 1);
        mesh(B, M, buf, j3, c3, 3, k, c, &M->n_mesh_K[s][q], &M->n_mesh_R[s][q]);
    }
    /* planet bearings relative to the carrier (when they have drag) */
    for (int k = 0; k < nplanet_types(G) && G->c_planet > 0; k++) {
        if (t->nsets > 1) snprintf(buf, sizeof buf, "0_%s.pb%d", G->name, k + 1);
        else snprintf(buf, sizeof buf, "0_pb%d", k + 1);
        int z = N(B, BG_J0, buf, 0);
        if (t->nsets > 1) snprintf(buf, sizeof buf, "R_%s.pb%d", G->name, k + 1);
        else snprintf(buf, sizeof buf, "R_pb%d", k + 1);
        int r = N(B, BG_R, buf, M->sd * G->c_planet);
        L(B, M->j_planet[s][k], z);
        L(B, z, jc);
        L(B, z, r);
        addR(M, r);
    }
}

/* Shift element k: clutch on the relative speed of its shafts, brake or
** one-way clutch on its shaft's speed. */
static void emit_element(bb *B, tr_model *M, int k, sl_err *e)
{
    const tr_element *E = &M->t->elem[k];
    bg_law *law;
    char buf[96];
    if (E->type == TR_OWC) {
        law_owc(&M->law[k], M->sk * E->ko, M->sd * E->co);
        law = &M->law[k];
    } else if (E->has_schedule) {
        law_clutch(&M->law[k], E->kf, E->peak, E->tau_s, &M->cap[k]);
        law = &M->law[k];
    } else {
        trb_claw *c = &M->claw[k];
        c->base.cls = E->tau_s > 0 ? &TR_CLAW_LAG : &TR_CLAW;
        c->base.p[0] = E->kf;
        c->base.p[1] = E->peak;
        c->base.p[2] = E->tau_s;
        c->base.state_names[1] = "torque";
        c->base.zscale[1] = 1;
        c->base.mode = CLUTCH_STUCK;
        c->base.sig = sig_bind(&M->cap[k]);
        c->base.state_names[0] = "slip_hold";
        c->base.zscale[0] = 1.0 / E->kf;
        c->cap_max = E->capacity;
        c->mu = E->mu_factor;
        law = &c->base;
    }
    if (E->b >= 0) {
        snprintf(buf, sizeof buf, "0_%s", E->name);
        int z = N(B, BG_J0, buf, 0);
        M->n_elem[k] = N(B, BG_R, E->name, 0);
        L(B, M->j_shaft[E->a], z);
        L(B, z, M->j_shaft[E->b]);
        L(B, z, M->n_elem[k]);
    } else {
        M->n_elem[k] = N(B, BG_R, E->name, 0);
        L(B, M->j_shaft[E->a], M->n_elem[k]);
    }
    if (!B->fail) bg_set_law(M->g, M->n_elem[k], law, e);
}

/* The output: the load inertia through the output shaft ("drive"), or the
** vehicle through the final drive and the half-shafts; then the load law. */
static void emit_output(bb *B, tr_model *M, sl_err *e)
{
    const tr_desc *t = M->t;
    const tr_drive *D = &t->drive;
    sig_reset(&M->load_ramp, SIG_CONST);
    sig_table_add(&M->load_ramp, 0, 0);
    sig_table_add(&M->load_ramp, D->launch_s, 1);
    int jo = M->j_shaft[t->output], jl;
    if (t->veh.present) {
        const tr_vehicle *V = &t->veh;
        int tf = N(B, BG_TF, "TF_final_drive", 1.0 / V->final_drive);
        int ja = N(B, BG_J1, "1_axle", 0);
        L(B, jo, tf);
        L(B, tf, ja);
        jl = N(B, BG_J1, "1_wheels", 0);
        M->n_load_I = N(B, BG_I, "J_vehicle",
                        M->si * (V->mass * V->wheel_r * V->wheel_r + V->J_wheels));
        L(B, jl, M->n_load_I);
        spring_damper(B, M, "halfshafts", ja, jl, M->sk * V->k_half, M->sd * V->c_half,
                      &M->n_kout, &M->n_rout);
        double th = atan(V->grade_pct / 100), r = V->wheel_r;
        law_load(&M->load, V->mass * 9.81 * (V->crr * cos(th) + sin(th)) * r, 0,
                 0.5 * V->rho_air * V->cd_a * r * r * r, &M->load_ramp);
    } else {
        jl = M->j_load;
        spring_damper(B, M, "drive", jo, jl, M->sk * D->k_output, M->sd * D->c_output, &M->n_kout,
                      &M->n_rout);
        law_load(&M->load, D->load_torque, D->load_c1, D->load_c2, &M->load_ramp);
    }
    M->n_load = N(B, BG_R, "LOAD", 0);
    L(B, jl, M->n_load);
    if (!B->fail) bg_set_law(M->g, M->n_load, &M->load, e);
}

/* Every schedule point and tracking-window edge, sorted, unique, > 0. */
static void collect_breaks(tr_model *M)
{
    const tr_desc *t = M->t;
    const tr_drive *D = &t->drive;
    int nb = 0;
    if (M->has_torque) {
        nb += sig_breaks(&M->torque, 0, 1e300, M->breaks + nb, 256 - nb);
        nb += sig_breaks(&M->blip, 0, 1e300, M->breaks + nb, 256 - nb);
    }
    if (D->has_profile) nb += sig_breaks(&t->profile, 0, 1e300, M->breaks + nb, 256 - nb);
    else if (nb < 256) M->breaks[nb++] = D->launch_s;
    nb += sig_breaks(&M->load_ramp, 0, 1e300, M->breaks + nb, 256 - nb);
    if (D->speed_input || D->motor_input)
        nb += sig_breaks(&M->speed, 0, 1e300, M->breaks + nb, 256 - nb);
    if (D->motor_input) nb += sig_breaks(&M->motor_ff, 0, 1e300, M->breaks + nb, 256 - nb);
    for (int k = 0; k < t->nelems; k++) {
        nb += sig_breaks(&M->cap[k], 0, 1e300, M->breaks + nb, 256 - nb);
        for (int w = 0; (M->win_mask >> k & 1) && w < M->claw[k].nwin && nb < 254; w++) {
            M->breaks[nb++] = M->claw[k].t0[w];
            M->breaks[nb++] = M->claw[k].t1[w];
        }
    }
    for (int i = 1; i < nb; i++)
        for (int j = i; j > 0 && M->breaks[j] < M->breaks[j - 1]; j--) {
            double x = M->breaks[j];
            M->breaks[j] = M->breaks[j - 1];
            M->breaks[j - 1] = x;
        }
    int w = 0;
    for (int i = 0; i < nb; i++)
        if (M->breaks[i] > 0 && (w == 0 || M->breaks[i] > M->breaks[w - 1] + 1e-12))
            M->breaks[w++] = M->breaks[i];
    M->nbreaks = w;
}

int trb_build(const tr_desc *t, tr_model *M, sl_err *e)
{
    M->t = t;
    const tr_drive *D = &t->drive;
    int src_shaft = D->speed_input || D->motor_input;
    M->sd = t->s_damp > 0 ? t->s_damp : 1;
    M->sk = t->s_stiff > 0 ? t->s_stiff : 1;
    M->si = t->s_inertia > 0 ? t->s_inertia : 1;
    /* inertias */
    for (int i = 0; i < t->nshafts; i++) {
        const tr_shaft *S = &t->shaft[i];
        if (S->J_total > 0) {
            M->J_shaft[i] = M->si * S->J_total;
            continue;
        }
        double J = S->J_extra;
        for (int k = 0; k < S->nmem; k++) {
            int m = S->mem[k];
            const tr_gearset *G = &t->set[t->mem_set[m]];
            const char *nm = tr_member_name(G->type, t->mem_local[m]);
            if (strcmp(nm, "carrier") == 0) {
                J += G->J[TR_NG];
                for (int p = 0; p < nplanet_types(G); p++)
                    J += G->planets * G->mass_p[p] * G->orbit[p] * G->orbit[p];
            } else if (strcmp(nm, "ring") == 0) J += G->J[TR_G_RING];
            else if (strcmp(nm, "sun_large") == 0) J += G->J[TR_G_SUNL];
            else J += G->J[TR_G_SUN];
        }
        if (i == t->input && !src_shaft) J += D->J_engine;
        M->J_shaft[i] = M->si * (J > 1e-4 ? J : 1e-4);
    }
    for (int s = 0; s < t->nsets; s++)
        for (int k = 0; k < nplanet_types(&t->set[s]); k++)
            M->J_planet[s][k] =
                M->si * (t->set[s].J_lumped[k] > 0
                             ? t->set[s].J_lumped[k]
                             : t->set[s].planets * t->set[s].J[k ? TR_G_P2 : TR_G_P1]);
    if (t->veh.present) {
        const tr_vehicle *V = &t->veh;
        M->J_load = M->si * (V->mass * V->wheel_r * V->wheel_r + V->J_wheels) /
                    (V->final_drive * V->final_drive);
    } else {
        M->J_load = M->si * D->J_output;
    }
    /* M is zeroed: every claw[k] has no window (claw[k] is touched only when used) */
    if (schedule(M, e) != 0) return -1;
    for (int k = 0; k < t->nelems; k++) {
        if (!t->elem[k].has_schedule) continue;
        sig_copy(&M->cap[k], &t->schedule[k]);
        /* friction_factor: the element delivers mu x the commanded capacity (a
        ** scheduled element: trb_capacity) */
        double mu = t->elem[k].mu_factor;
        if (mu > 0 && mu != 1) sig_table_scale(&M->cap[k], mu);
    }

    /* the graph; its node order fixes the state order (bg.h) */
    M->g = bg_new();
    bb B = {M->g, e, 0};
    emit_inertias(&B, M);
    emit_input(&B, M, e);
    for (int s = 0; s < t->nsets; s++) emit_meshes(&B, M, s);
    for (int k = 0; k < t->nelems; k++) emit_element(&B, M, k, e);
    emit_output(&B, M, e);
    if (B.fail) {
        bg_free(&M->g);
        return -1;
    }
    M->prog = bg_compile(M->g, e);
    if (!M->prog) {
        bg_free(&M->g);
        return -1;
    }
    M->x_load = -1;
    for (int i = 0; i < bg_nstates(M->prog); i++)
        if (bg_state_node(M->prog, i) == M->n_load_I && bg_state_name(M->prog, i)[0] == 'p')
            M->x_load = i;
    collect_breaks(M);
    return 0;
}

void trb_free(tr_model *M)
{
    bg_prog_free(&M->prog);
    bg_free(&M->g);
}
