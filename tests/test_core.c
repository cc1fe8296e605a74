/*
** test_core.c -- the bond-graph engine, ISO 6336 mesh stiffness and the
** gearbox model: causality on textbook graphs, derivative-causality
** elimination, algebraic-loop errors, ISO/TR 6336-30 Example 1, kinematics of
** both gears, the Willis relations during the transient, the energy ledger,
** the shift-duration design and the overshoot trend of the study.
*/
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "bg.h"
#include "gb_desc.h"
#include "gearbox.h"
#include "laws.h"
#include "run.h"
#include "scenario.h"
#include "sim.h"
#include "trans.h"
#include "trans_build.h"

#define assert_near(a, b, tol)                                                                \
    do {                                                                                      \
        double a_ = (a), b_ = (b), t_ = (tol);                                                \
        if (!(fabs(a_ - b_) <= t_)) fail_msg("%s = %.10g, expected %.10g +- %.3g", #a, a_, b_, t_); \
    } while (0)

/* ---- engine --------------------------------------------------------------- */

static double sine1(void *c, double t, const double *x)
{
    (void)c;
    (void)x;
    return sin(2 * M_PI * t);
}

typedef struct probe {
    bg_graph *g;
    int node;
    double maxerr;
    double (*exact)(double t);
} probe;

static double sdt_exact(double t)
{
    return 0.5 / (2 * M_PI) * (1 - cos(2 * M_PI * t));
}

static int probe_out(void *ctx, bg_prog *p, double t, const double *x, const double *q)
{
    (void)q;
    probe *pr = ctx;
    bg_eval_all(p, t, x);
    double err = fabs(bg_node_flow(p, pr->node) - pr->exact(t));
    if (err > pr->maxerr) pr->maxerr = err;
    return 0;
}

/* Se -> 1[w1] I(0.2) -> TF -> 1[w2] I(5): J2 is in derivative causality and is
** folded into J1 (effective 0.2 + 5/25 = 0.4 at the w1 side... here ratio 1/5
** so w2 = w1/5: M = 0.2 + 5*(1/5)^2 = 0.4). Closed form from MSL
** SimpleDriveTrain: w2 = (0.5/2pi)(1 - cos 2pi t). */
static void test_derivative_elimination(void **st)
{
    (void)st;
    sl_err e = {0};
    bg_graph *g = bg_new();
    int se = bg_add(g, BG_SE, "tau", 0, &e);
    int j1 = bg_add(g, BG_J1, "w1", 0, &e);
    int i1 = bg_add(g, BG_I, "J1", 0.2, &e);
    int tf = bg_add(g, BG_TF, "gear", 0.2, &e);
    int j2 = bg_add(g, BG_J1, "w2", 0, &e);
    int i2 = bg_add(g, BG_I, "J2", 5, &e);
    bg_set_signal(g, se, (bg_signal){sine1, NULL}, &e);
    assert_true(bg_bond(g, se, j1, &e) >= 0);
    bg_bond(g, j1, i1, &e);
    bg_bond(g, j1, tf, &e);
    bg_bond(g, tf, j2, &e);
    bg_bond(g, j2, i2, &e);
    bg_prog *p = bg_compile(g, &e);
    assert_non_null(p);
    assert_int_equal(bg_nstates(p), 1);
    assert_int_equal(bg_eliminated(p), 1);
    sl_buf b = {0};
    bg_describe(p, &b);
    assert_non_null(strstr(b.data, "DERIVATIVE"));
    assert_non_null(strstr(b.data, "folded into J1"));
    sl_buf_free(&b);
    double x0[1];
    bg_initial_state(p, x0);
    sim_opts o = {0};
    o.t_end = 1.1;
    o.dt_out = 2.2e-4;
    o.max_order = 5; /* smooth, non-stiff: full BDF order */
    o.rtol = 1e-8;
    o.atol = 1e-10;
    sim_stats ss;
    probe pr = {g, i2, 0, sdt_exact};
    assert_int_equal(sim_run(p, &o, x0, probe_out, &pr, &ss, &e), 0);
    assert_true(pr.maxerr < 1e-6 * 0.16); /* range of w2 is 1/pi = 0.159 */
    bg_prog_free(&p);
    bg_free(&g);
}

/* Mass-spring-damper driven by a step: textbook causality (Se, I integral, C
** integral, R resistance) and the static deflection F/k. */
static double step10(void *c, double t, const double *x)
{
    (void)c;
    (void)x;
    return t > 0 ? 10.0 : 0.0;
}

typedef struct last {
    double v;
    int node;
} last;

static int last_out(void *ctx, bg_prog *p, double t, const double *x, const double *q)
{
    (void)t;
    (void)q;
    last *l = ctx;
    bg_eval_all(p, t, x);
    l->v = bg_node_effort(p, l->node);
    return 0;
}

static void test_mass_spring_damper(void **st)
{
    (void)st;
    sl_err e = {0};
    bg_graph *g = bg_new();
    int se = bg_add(g, BG_SE, "F", 0, &e);
    int j = bg_add(g, BG_J1, "v", 0, &e);
    int m = bg_add(g, BG_I, "m", 2, &e);
    int k = bg_add(g, BG_C, "k", 800, &e);
    int r = bg_add(g, BG_R, "c", 8, &e);
    bg_set_signal(g, se, (bg_signal){step10, NULL}, &e);
    bg_bond(g, se, j, &e);
    bg_bond(g, j, m, &e);
    bg_bond(g, j, k, &e);
    bg_bond(g, j, r, &e);
    bg_prog *p = bg_compile(g, &e);
    assert_non_null(p);
    assert_int_equal(bg_nstates(p), 2);
    assert_int_equal(bg_eliminated(p), 0);
    assert_int_equal(bg_bond_effort_receiver(p, 1), m); /* I in integral causality */
    assert_int_not_equal(bg_bond_effort_receiver(p, 2), k); /* C gives effort */
    double x0[2];
    bg_initial_state(p, x0);
    sim_opts o = {0};
    o.t_end = 10;
    o.dt_out = 0.01;
    o.rtol = 1e-8;
    o.atol = 1e-10;
    sim_stats ss;
    last l = {0, k};
    assert_int_equal(sim_run(p, &o, x0, last_out, &l, &ss, &e), 0);
    assert_near(l.v, 10.0, 1e-4); /* spring carries the whole force at rest */
    bg_prog_free(&p);
    bg_free(&g);
}

/* Se -> 1[a] with R1, -> 0[b] with R2: no storage, so the flow of [a] is an
** implicit function of R1 and R2: an algebraic loop, named in the error. */
static void test_algebraic_loop(void **st)
{
    (void)st;
    sl_err e = {0};
    bg_graph *g = bg_new();
    int se = bg_add(g, BG_SE, "src", 1, &e);
    int a = bg_add(g, BG_J1, "a", 0, &e);
    int r1 = bg_add(g, BG_R, "R1", 2, &e);
    int b = bg_add(g, BG_J0, "b", 0, &e);
    int r2 = bg_add(g, BG_R, "R2", 3, &e);
    bg_bond(g, se, a, &e);
    bg_bond(g, a, r1, &e);
    bg_bond(g, a, b, &e);
    bg_bond(g, b, r2, &e);
    bg_prog *p = bg_compile(g, &e);
    assert_null(p);
    assert_non_null(strstr(e.msg, "algebraic loop"));
    assert_true(strstr(e.msg, "R1") || strstr(e.msg, "R2"));
    assert_true(strstr(e.msg, "junction a") || strstr(e.msg, "junction b"));
    bg_free(&g);
}

/* Two effort sources on one 0-junction: a causal conflict naming both. */
static void test_causal_conflict(void **st)
{
    (void)st;
    sl_err e = {0};
    bg_graph *g = bg_new();
    int s1 = bg_add(g, BG_SE, "E1", 1, &e);
    int s2 = bg_add(g, BG_SE, "E2", 2, &e);
    int z = bg_add(g, BG_J0, "node", 0, &e);
    int c = bg_add(g, BG_R, "R", 1, &e);
    bg_bond(g, s1, z, &e);
    bg_bond(g, s2, z, &e);
    bg_bond(g, z, c, &e);
    assert_null(bg_compile(g, &e));
    assert_non_null(strstr(e.msg, "node"));
    assert_non_null(strstr(e.msg, "E1"));
    assert_non_null(strstr(e.msg, "E2"));
    bg_free(&g);
}

static void test_graph_errors(void **st)
{
    (void)st;
    sl_err e = {0};
    bg_graph *g = bg_new();
    int i = bg_add(g, BG_I, "J", 1, &e);
    assert_true(bg_add(g, BG_I, "J", 1, &e) < 0);
    assert_non_null(strstr(e.msg, "duplicate"));
    assert_true(bg_add(g, BG_I, "Jneg", -1, &e) < 0);
    assert_true(bg_add(g, BG_C, "Knan", NAN, &e) < 0);
    assert_true(bg_bond(g, i, i, &e) < 0);
    assert_non_null(strstr(e.msg, "itself"));
    int j = bg_add(g, BG_J1, "w", 0, &e);
    bg_bond(g, j, i, &e);
    assert_true(bg_bond(g, j, i, &e) < 0); /* a 1-port with two bonds */
    bg_add(g, BG_R, "dangling", 1, &e);
    assert_null(bg_compile(g, &e));
    assert_non_null(strstr(e.msg, "dangling"));
    bg_free(&g);
}

/* ---- ISO 6336 -------------------------------------------------------------- */

static void test_iso_example1(void **st)
{
    (void)st;
    sl_err e = {0};
    iso_mesh m;
    /* ISO/TR 6336-30 Example 1: mn 8, 20 deg, z 17/103, x 0.145/0, beta 15.8,
    ** b 100, aw 500, rack D (CB 0.9), CR 1, CM 0.8 */
    double CB = iso_cb(1.4, 20);
    assert_near(CB, 0.9, 1e-12);
    assert_int_equal(iso_mesh_stiffness(17, 103, 0.145, 0, 15.8, 8, 20, 500, 100, 0.8, 1, CB, &m,
                                        &e), 0);
    assert_near(m.zn1, 18.905, 0.0005);
    assert_near(m.zn2, 114.543, 0.0005);
    assert_near(m.cth, 17.85584, 0.0005);
    assert_near(m.cp, 12.37047, 0.0005);
    /* c_gamma_alpha to 4 digits with the reference's contact ratio; ours to 0.1 % */
    double eps_ref = (17.46485 / 12.37047 - 0.25) / 0.75;
    assert_near(m.cp * (0.75 * eps_ref + 0.25), 17.46485, 0.0005);
    assert_near(m.eps_alpha, eps_ref, 2e-3 * eps_ref);
    assert_near(m.cgb / m.cga, 0.85, 1e-12);
}

static void test_iso_this_gearbox(void **st)
{
    (void)st;
    sl_err e = {0};
    iso_mesh m;
    /* physics.md 4.3, P1(21)/Sun(54), m 2, b 20, CB 0.975 */
    assert_int_equal(iso_mesh_stiffness(21, 54, 0, 0, 0, 2, 20, 0, 20, 0.8, 1, iso_cb(1.25, 20),
                                        &m, &e), 0);
    assert_near(m.qp, 0.059411, 5e-6);
    assert_near(m.cth, 16.832, 5e-4);
    assert_near(m.eps_alpha, 1.6684, 5e-4);
    assert_near(m.cga, 19.711, 5e-3);
    assert_near(m.k_lin, 3.942e8, 0.001e8);
    /* P2(19)/ring(108) internal, zn2 = infinity */
    assert_int_equal(iso_mesh_stiffness(19, -108, 0, 0, 0, 2, 20, 0, 20, 0.8, 1,
                                        iso_cb(1.25, 20), &m, &e), 0);
    assert_near(m.qp, 0.055415, 5e-6);
    assert_near(m.eps_alpha, 1.8452, 5e-4);
    assert_near(m.cga, 22.998, 5e-3);
    assert_near(m.clearance_mm, 0.16, 0.01);
}

/* ---- gearbox ---------------------------------------------------------------- */

typedef struct rows {
    double *r;
    long n, cap;
} rows;

static void keep_row(void *ctx, const double *row)
{
    rows *R = ctx;
    if (R->n == R->cap) {
        R->cap = R->cap ? 2 * R->cap : 8192;
        R->r = realloc(R->r, sizeof(double) * GB_NCOLS * (size_t)R->cap);
    }
    memcpy(R->r + R->n * GB_NCOLS, row, sizeof(double) * GB_NCOLS);
    R->n++;
}

static sc_case base_case(void)
{
    sc_case c;
    memset(&c, 0, sizeof c);
    snprintf(c.id, sizeof c.id, "t");
    sc_defaults(&c.P);
    return c;
}

static void test_kinematics_and_willis(void **st)
{
    (void)st;
    sc_case c = base_case();
    run_metrics m;
    rows R = {0};
    sl_err e = {0};
    assert_int_equal(run_case_mem(&c, &m, keep_row, &R, &e), 0);
    /* low gear (study: 628, -1615, 1785, 0, 314) within 0.1 % */
    assert_near(m.steady_low[0], 628, 0.628);
    assert_near(m.steady_low[1], -628.0 * 54 / 21, 1.615);
    assert_near(m.steady_low[2], 628.0 * 54 / 19, 1.785);
    assert_near(m.steady_low[3], 0, 0.01);
    assert_near(m.steady_low[5], 314, 0.314);
    /* high gear: output = input, planets' spin gone (creep T/kf only) */
    assert_near(m.steady_high[5], 628, 0.628);
    assert_near(m.steady_high[1], 0, 0.5);
    assert_near(m.steady_high[2], 0, 0.5);
    assert_int_equal(m.nstates, 12);
    /* Willis relations at every sample, during the transient too: the
    ** residual is the compliant mesh deflection rate, small against 628 */
    double worst_c = 0, worst_p1 = 0, worst_p2 = 0;
    for (long i = 0; i < R.n; i++) {
        const double *r = R.r + i * GB_NCOLS;
        double ws = r[GB_SUN], wc = r[GB_CAR], wr = r[GB_RING];
        double rc = fabs(wc - (108 * wr - 54 * ws) / 54.0);
        double rp1 = fabs(r[GB_P1] + 54.0 / 21 * (ws - wc));
        double rp2 = fabs(r[GB_P2] - 54.0 / 19 * (ws - wc));
        if (r[GB_T] > 0.05) {
            if (rc > worst_c) worst_c = rc;
            if (rp1 > worst_p1) worst_p1 = rp1;
            if (rp2 > worst_p2) worst_p2 = rp2;
        }
    }
    assert_true(worst_c < 0.5);
    assert_true(worst_p1 < 0.5);
    assert_true(worst_p2 < 0.5);
    /* energy ledger closes */
    assert_true(m.W_motor > 0);
    assert_true(fabs(m.residual_pct) < 0.5);
    /* lock-up at the designed time (within 5 %) */
    assert_near(m.shift_duration, 2.0, 0.1);
    free(R.r);
}

static double overshoot_for(double d, double *dur)
{
    sc_case c = base_case();
    c.P.gb.d_shift = d;
    run_metrics m;
    sl_err e = {0};
    assert_int_equal(run_case_mem(&c, &m, NULL, NULL, &e), 0);
    if (dur) *dur = m.shift_duration;
    return m.overshoot_pct;
}

/* Study: about 10.2 % at 0.47 s, 5.3 % at 0.99 s, 2.4 % at 2 s, falling
** monotonically; lock-up within 5 % of the designed duration for 0.3-3 s. */
static void test_shift_time_trend(void **st)
{
    (void)st;
    double ds[] = {0.3, 0.47, 0.99, 2.0, 3.0};
    double os[5], dur[5];
    for (int i = 0; i < 5; i++) {
        os[i] = overshoot_for(ds[i], &dur[i]);
        assert_true(fabs(dur[i] - ds[i]) <= 0.05 * ds[i]);
        if (i) assert_true(os[i] < os[i - 1]);
    }
    assert_true(os[1] > 8.5 && os[1] < 11.5);
    assert_true(os[2] > 4.2 && os[2] < 6.0);
    assert_true(os[3] > 2.0 && os[3] < 2.9);
}

/* More damping, more stiffness and less inertia each give a smaller overshoot
** and shorter settling. */
static void test_parameter_trends(void **st)
{
    (void)st;
    double *fields[3];
    const char *name[3] = {"damping", "stiffness", "inertia"};
    for (int k = 0; k < 3; k++) {
        double os[3], settle[3];
        double v[3] = {0.5, 1, 2};
        for (int i = 0; i < 3; i++) {
            sc_case c = base_case();
            fields[0] = &c.P.gb.s_damp;
            fields[1] = &c.P.gb.s_stiff;
            fields[2] = &c.P.gb.s_inertia;
            *fields[k] = v[i];
            run_metrics m;
            sl_err e = {0};
            assert_int_equal(run_case_mem(&c, &m, NULL, NULL, &e), 0);
            os[i] = m.overshoot_pct;
            settle[i] = m.settling_time;
        }
        if (k < 2) {
            if (!(os[0] > os[1] && os[1] > os[2])) fail_msg("%s: overshoot not falling", name[k]);
            if (!(settle[0] > settle[2])) fail_msg("%s: settling not shorter", name[k]);
        } else {
            if (!(os[0] < os[1] && os[1] < os[2])) fail_msg("%s: overshoot not rising", name[k]);
            if (!(settle[0] < settle[2])) fail_msg("%s: settling not longer", name[k]);
        }
    }
}

/* ---- lean root functions ---------------------------------------------------- */

typedef struct lean_cmp {
    int nr;
    long points, differ;
} lean_cmp;

static int same_bits(double a, double b) { return memcmp(&a, &b, sizeof a) == 0; }

/* At every output point (an interpolated state, a point of no evaluation so
** far) and with the cache of the point's whole evaluation: bg_roots_lean
** gives bg_roots' values bit for bit. */
static int lean_out(void *ctx, bg_prog *p, double t, const double *x, const double *q)
{
    (void)q;
    lean_cmp *c = ctx;
    double g0[64], g1[64], g2[64];
    bg_invalidate(p);
    bg_roots_lean(p, t, x, g1);  /* fresh point: the subset program */
    bg_roots(p, t, x, g0);       /* the whole evaluation, cached */
    bg_roots_lean(p, t, x, g2);  /* cache hit */
    bg_invalidate(p);
    int differ = 0;
    for (int i = 0; i < c->nr; i++) differ |= !same_bits(g0[i], g1[i]) || !same_bits(g0[i], g2[i]);
    c->differ += differ;
    c->points++;
    return 0;
}

static void lean_roots_of(bg_prog *p, double end, const double *breaks, int nbreaks,
                          const char *what)
{
    lean_cmp c = {bg_nroots(p), 0, 0};
    assert_true(c.nr > 0 && c.nr <= 64);
    int nx = bg_nstates(p);
    double *x0 = calloc((size_t)nx, sizeof(double)), *atol = calloc((size_t)nx, sizeof(double));
    bg_initial_state(p, x0);
    bg_state_atol(p, 1e-6, 1e-3, atol);
    sc_sim S = {0};
    S.rtol = 1e-6;
    S.output_dt = 0.01;
    S.end = end;
    sim_opts o = run_sim_opts(&S, end, atol);
    o.breaks = breaks;
    o.nbreaks = nbreaks;
    sim_stats ss;
    sl_err e = {0};
    assert_int_equal(sim_run(p, &o, x0, lean_out, &c, &ss, &e), 0);
    if (c.differ) fail_msg("%s: %ld of %ld points' root functions differ", what, c.differ, c.points);
    assert_true(c.points > 100);
    assert_true(ss.root_events > 0);
    free(x0);
    free(atol);
}

/* The baseline case's scenario (*s) and its model (calloc'ed; gb_model_free, free). */
static gb_model *baseline_model(scenario **s)
{
    sl_err e = {0};
    *s = sc_load("scenarios/baseline.ini", NULL, 0, &e);
    if (!*s) fail_msg("%s", e.msg);
    gb_model *M = calloc(1, sizeof *M);
    if (gb_model_build(&(*s)->cases[0].P.gb, M, &e) != 0) fail_msg("%s", e.msg);
    return M;
}

static void test_roots_lean(void **st)
{
    (void)st;
    sl_err e = {0};
    scenario *s;
    gb_model *M = baseline_model(&s);
    lean_roots_of(M->prog, s->cases[0].P.sim.end, M->breaks, M->nbreaks, "baseline");
    gb_model_free(M);
    free(M);
    sc_free(&s);
    /* a transmission: the scheduler's clutch laws, a one-way clutch, 7 shifts */
    s = sc_load("scenarios/transmissions/zf8hp.ini", NULL, 0, &e);
    if (!s) fail_msg("%s", e.msg);
    tr_model *T = calloc(1, sizeof *T);
    assert_int_equal(trb_build(s->trans, T, &e), 0);
    lean_roots_of(T->prog, 6, T->breaks, T->nbreaks, "zf8hp");
    trb_free(T);
    free(T);
    sc_free(&s);
}

/* ---- batched output probes ----------------------------------------------- */

typedef struct batch_cmp {
    gb_model *M;
    long points, batches, differ;
} batch_cmp;

/* Every batch the simulator delivers: the probes of the batch, of each point
** alone, and bg_eval_all's accessors at the point agree bit for bit. */
static int batch_out(void *ctx, bg_prog *p, int n, const double *t, const double *x,
                     const double *q)
{
    (void)q;
    batch_cmp *c = ctx;
    gb_model *M = c->M;
    int nx = bg_nstates(p), kind[4] = {BG_PROBE_FLOW, BG_PROBE_EFFORT, BG_PROBE_EFFORT,
                                       BG_PROBE_XDOT};
    int id[4] = {M->n_out, M->n_clutch, M->n_owc, M->x_out};
    bg_set_probes(p, 4, kind, id);
    double vb[BG_BATCH * 4], v1[BG_BATCH * 4];
    for (int r = 0; r < n; r++) {
        if (r % BG_BATCH == 0) {
            int m = n - r < BG_BATCH ? n - r : BG_BATCH;
            bg_probe_eval(p, m, t + r, x + r * nx, vb);
        }
        bg_probe_eval(p, 1, t + r, x + r * nx, v1);
        bg_eval_all(p, t[r], x + r * nx);
        double ref[4] = {bg_node_flow(p, M->n_out), bg_node_effort(p, M->n_clutch),
                         bg_node_effort(p, M->n_owc), bg_last_xdot(p)[M->x_out]};
        bg_invalidate(p);
        for (int i = 0; i < 4; i++)
            if (!same_bits(vb[i * BG_BATCH + r % BG_BATCH], v1[i * BG_BATCH]) ||
                !same_bits(v1[i * BG_BATCH], ref[i]))
                c->differ++;
    }
    M->probes_set = 0; /* the row probes are set again by gb_model_sample */
    c->points += n;
    c->batches++;
    return 0;
}

static void test_probe_batch(void **st)
{
    (void)st;
    sl_err e = {0};
    scenario *s;
    gb_model *M = baseline_model(&s);
    int nx = bg_nstates(M->prog);
    double *x0 = calloc((size_t)nx, sizeof(double)), *atol = calloc((size_t)nx, sizeof(double));
    bg_initial_state(M->prog, x0);
    bg_state_atol(M->prog, 1e-6, 1e-3, atol);
    sim_opts o = run_sim_opts(&s->cases[0].P.sim, s->cases[0].P.sim.end, atol);
    o.breaks = M->breaks;
    o.nbreaks = M->nbreaks;
    batch_cmp c = {M, 0, 0, 0};
    o.out_n = batch_out;
    sim_stats ss;
    assert_int_equal(sim_run(M->prog, &o, x0, NULL, &c, &ss, &e), 0);
    if (c.differ) fail_msg("%ld probe values differ (of %ld points)", c.differ, c.points);
    assert_int_equal(c.points, 20001);
    assert_true(c.batches > 2000 && c.batches < c.points / 2); /* batches of several points */
    free(x0);
    free(atol);
    gb_model_free(M);
    free(M);
    sc_free(&s);
}

static void test_geometry_errors(void **st)
{
    (void)st;
    sc_params P;
    gb_derived D;
    sl_err e = {0};
    sc_defaults(&P);
    P.gb.nplanets = 4; /* 54/4 not an integer */
    assert_int_equal(gb_derive(&P.gb, &D, &e), -1);
    assert_non_null(strstr(e.msg, "gear.planets"));
    sc_defaults(&P);
    P.gb.zp2 = 40; /* no triangle / tips collide */
    assert_int_equal(gb_derive(&P.gb, &D, &e), -1);
    sc_defaults(&P);
    P.gb.d_shift = 0.3; /* needs more than this clutch can give */
    P.gb.cap_max = 300;
    assert_int_equal(gb_derive(&P.gb, &D, &e), -1);
    assert_non_null(strstr(e.msg, "clutch.max_capacity_Nm"));
    sc_defaults(&P);
    assert_int_equal(gb_derive(&P.gb, &D, &e), 0);
    assert_near(D.triangle_deg, 26.51, 0.01);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_derivative_elimination),
        cmocka_unit_test(test_mass_spring_damper),
        cmocka_unit_test(test_algebraic_loop),
        cmocka_unit_test(test_causal_conflict),
        cmocka_unit_test(test_graph_errors),
        cmocka_unit_test(test_iso_example1),
        cmocka_unit_test(test_iso_this_gearbox),
        cmocka_unit_test(test_kinematics_and_willis),
        cmocka_unit_test(test_shift_time_trend),
        cmocka_unit_test(test_parameter_trends),
        cmocka_unit_test(test_geometry_errors),
        cmocka_unit_test(test_roots_lean),
        cmocka_unit_test(test_probe_batch),
    };
    return cmocka_run_group_tests_name("core", tests, NULL, NULL);
}
