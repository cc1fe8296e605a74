/*
** test_gb_desc.c -- the study's gearbox as a transmission description
** (src/gb_desc.c) and the one builder (issue 14 item 2):
**  - the translated baseline and scenarios/transmissions/study.ini build the
**    same graph, node for node (kind and value), and the historic state
**    order and element names of the study's model;
**  - the description's study-derived features (a torque lag and a friction
**    factor on an element with a capacity_schedule; input = motor with a
**    feed-forward table) reproduce baseline.ini's clutch.tau_s,
**    clutch.friction_factor and input.scheme = B within 1e-6 of each
**    signal's range at the scenarios' own tolerances;
**  - the translation's kinematics agree with the kinematics solver.
*/
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>
#include "gb_desc.h"
#include "run.h"
#include "scenario.h"
#include "trans.h"
#include "trans_run.h"

typedef struct rows {
    double *v;
    long n, cap;
    int ncols;
} rows;

static void keep(rows *r, const double *row, int ncols)
{
    r->ncols = ncols;
    if (r->n == r->cap) {
        r->cap = r->cap ? 2 * r->cap : 32768;
        r->v = sl_reallocarray(r->v, (size_t)r->cap, sizeof(double) * (size_t)ncols);
    }
    memcpy(r->v + r->n * ncols, row, sizeof(double) * (size_t)ncols);
    r->n++;
}

static void keep_gb(void *ctx, const double *row) { keep(ctx, row, GB_NCOLS); }
static void keep_tr(void *ctx, const double *row, int ncols) { keep(ctx, row, ncols); }

static scenario *load(const char *path, const char **sets, int n)
{
    sl_err e = {0};
    scenario *s = sc_load(path, sets, n, &e);
    if (!s) fail_msg("%s: %s", path, e.msg);
    return s;
}

/* baseline.ini with bsets against study.ini with ssets: every compared
** column within 1e-6 of its range; returns the worst fraction. */
static double compare(const char **bsets, int nb, const char **ssets, int ns)
{
    sl_err e = {0};
    scenario *b = load("scenarios/baseline.ini", bsets, nb);
    scenario *s = load("scenarios/transmissions/study.ini", ssets, ns);
    rows rb = {0}, rs = {0};
    run_metrics m;
    if (run_case_mem(&b->cases[0], &m, keep_gb, &rb, &e) != 0) fail_msg("%s", e.msg);
    trun_result *tr = sl_calloc(1, sizeof *tr);
    if (trun_case(s, &s->cases[0], NULL, tr, keep_tr, &rs, &e) != 0) fail_msg("%s", e.msg);
    assert_int_equal(rb.n, rs.n);
    char **cn;
    int ncn;
    trun_columns(s->trans, &cn, &ncn);
    static const struct {
        int gb;
        const char *tr;
        double sign;
    } P[] = {{GB_SUN, "DP.sun_rad_s", 1},        {GB_P1, "DP.inner_rad_s", 1},
             {GB_P2, "DP.outer_rad_s", 1},       {GB_CAR, "DP.carrier_rad_s", 1},
             {GB_RING, "DP.ring_rad_s", 1},      {GB_OUT, "load_rad_s", 1},
             {GB_T_IN, "input_torque_Nm", 1},    {GB_T_CL, "CL.torque_Nm", 1},
             {GB_T_OWC, "OWC.torque_Nm", -1},    {GB_SLIP, "CL.slip_rad_s", 1},
             {GB_T_SHAFT, "output_torque_Nm", 1}, {GB_OUT_ACC, "output_accel_rad_s2", 1}};
    double worst = 0;
    for (size_t k = 0; k < sizeof P / sizeof P[0]; k++) {
        int c = -1;
        for (int i = 0; i < ncn; i++)
            if (strcmp(cn[i], P[k].tr) == 0) c = i;
        assert_true(c >= 0);
        double lo = INFINITY, hi = -INFINITY, d = 0;
        for (long i = 0; i < rb.n; i++) {
            double x = rb.v[i * GB_NCOLS + P[k].gb], y = P[k].sign * rs.v[i * rs.ncols + c];
            lo = fmin(lo, x);
            hi = fmax(hi, x);
            d = fmax(d, fabs(x - y));
        }
        assert_true(hi > lo);
        if (!(d <= 1e-6 * (hi - lo)))
            fail_msg("%s vs %s: max difference %.3g, %.3g of the range", GB_COLUMNS[P[k].gb],
                     P[k].tr, d, d / (hi - lo));
        worst = fmax(worst, d / (hi - lo));
    }
    trun_columns_free(&cn, &ncn);
    free(rb.v);
    free(rs.v);
    free(tr);
    sc_free(&b);
    sc_free(&s);
    return worst;
}

/* The translated baseline and study.ini: the same graph node for node, and
** the study's historic states in their order. */
static void test_same_graph(void **st)
{
    (void)st;
    sl_err e = {0};
    scenario *b = load("scenarios/baseline.ini", NULL, 0);
    scenario *s = load("scenarios/transmissions/study.ini", NULL, 0);
    gb_model *M = sl_calloc(1, sizeof *M);
    if (gb_model_build(&b->cases[0].P.gb, M, &e) != 0) fail_msg("%s", e.msg);
    tr_model *T = sl_calloc(1, sizeof *T);
    if (trb_build(s->trans, T, &e) != 0) fail_msg("%s", e.msg);
    int n = bg_node_count(M->g);
    assert_int_equal(n, 55);
    assert_int_equal(bg_node_count(T->g), n);
    assert_int_equal(bg_bond_count(T->g), bg_bond_count(M->g));
    for (int i = 0; i < n; i++) {
        assert_int_equal(bg_node_kind(M->g, i), bg_node_kind(T->g, i));
        if (bg_node_value(M->g, i) != bg_node_value(T->g, i))
            fail_msg("node %d %s / %s: %.17g vs %.17g", i, bg_node_name(M->g, i),
                     bg_node_name(T->g, i), bg_node_value(M->g, i), bg_node_value(T->g, i));
    }
    for (int i = 0; i < bg_bond_count(M->g); i++) {
        assert_int_equal(bg_bond_from(M->g, i), bg_bond_from(T->g, i));
        assert_int_equal(bg_bond_to(M->g, i), bg_bond_to(T->g, i));
    }
    static const char *const states[] = {
        "p.J_sun",  "p.J_p1", "p.J_p2", "p.J_carrier", "p.J_ring", "p.J_out", "q.K_shaft_in",
        "q.K_m1",   "q.K_m2", "q.K_m3", "q.K_drive",   "z.OWC.ratchet_angle"};
    assert_int_equal(bg_nstates(M->prog), 12);
    for (int i = 0; i < 12; i++) assert_string_equal(bg_state_name(M->prog, i), states[i]);
    /* the ledger's dissipators, in the order metrics.json lists them */
    static const char *const R[] = {"R_sun", "R_carrier", "R_ring", "R_out", "R_shaft_in",
                                    "R_m1", "R_m2", "R_m3", "R_pb1", "R_pb2", "R_drive"};
    assert_int_equal(M->nR, 11);
    for (int i = 0; i < 11; i++) assert_string_equal(bg_node_name(M->g, M->n_Rs[i]), R[i]);
    /* the description's gears agree with the kinematics solver */
    tr_desc *t = sl_calloc(1, sizeof *t);
    *t = *M->t;
    for (int g = 0; g < 2; g++) {
        double r = t->gear[g].ratio, w[3];
        memcpy(w, t->gear[g].shaft_w, sizeof w);
        if (tr_kinematics(t, g, &e) != 0) fail_msg("%s", e.msg);
        assert_true(fabs(t->gear[g].ratio - r) < 1e-12);
        for (int i = 0; i < 3; i++) assert_true(fabs(t->gear[g].shaft_w[i] - w[i]) < 1e-12);
        assert_true(fabs(t->gear[g].ratio - s->trans->gear[g].ratio) < 1e-12);
    }
    free(t);
    trb_free(T);
    free(T);
    gb_model_free(M);
    free(M);
    sc_free(&b);
    sc_free(&s);
}

static void test_default(void **st)
{
    (void)st;
    print_message("default: worst %.2e of a range\n", compare(NULL, 0, NULL, 0));
}

/* A clutch torque lag and a friction factor, as element keys. */
static void test_lag_and_friction(void **st)
{
    (void)st;
    const char *bs[] = {"clutch.tau_s=0.04", "clutch.friction_factor=0.95"};
    const char *ss[] = {"element.CL.tau_s=0.04", "element.CL.friction_factor=0.95"};
    print_message("tau + friction: worst %.2e of a range\n", compare(bs, 2, ss, 2));
    /* and both keys act: a 13th state (the lag), a later lock-up (less friction) */
    sl_err e = {0};
    run_metrics m0, m1;
    scenario *b0 = load("scenarios/baseline.ini", NULL, 0), *b1 = load("scenarios/baseline.ini", bs, 2);
    if (run_case_mem(&b0->cases[0], &m0, NULL, NULL, &e) != 0 ||
        run_case_mem(&b1->cases[0], &m1, NULL, NULL, &e) != 0)
        fail_msg("%s", e.msg);
    print_message("lock-up %.4f s -> %.4f s, states %d -> %d\n", m0.lockup_time, m1.lockup_time,
                  m0.nstates, m1.nstates);
    assert_int_equal(m1.nstates, 13);
    assert_true(m1.lockup_time > m0.lockup_time + 0.01);
    sc_free(&b0);
    sc_free(&b1);
}

/* Scheme B: input = motor with the feed-forward table gb_desc derives. */
static void test_motor(void **st)
{
    (void)st;
    sl_err e = {0};
    const char *bs[] = {"input.scheme=B"};
    scenario *b = load("scenarios/baseline.ini", bs, 1);
    gb_model *M = sl_calloc(1, sizeof *M);
    if (gb_model_build(&b->cases[0].P.gb, M, &e) != 0) fail_msg("%s", e.msg);
    assert_non_null(M->s_tff);
    assert_int_equal(bg_nstates(M->prog), 14);
    const sl_sig *f = &M->t->motor_ff;
    char ff[1024];
    size_t w = (size_t)snprintf(ff, sizeof ff, "drive.motor_feedforward=");
    for (int i = 0; i < f->n && w < sizeof ff; i++)
        w += (size_t)snprintf(ff + w, sizeof ff - w, "%s%.17g:%.17g", i ? ", " : "", f->p[i].t,
                              f->p[i].v);
    gb_model_free(M);
    free(M);
    sc_free(&b);
    const char *ss[] = {"drive.input=motor", ff};
    print_message("scheme B / input = motor: worst %.2e of a range\n", compare(bs, 1, ss, 2));
}

/* The description's scale factors against the study's scale.* keys: the
** same physics (the held clutch torque gb_derive solves for the scaled
** gearbox is given as the capacity schedule), the derived values rounded in
** a different order, so both are solved tightly. */
static void test_scales(void **st)
{
    (void)st;
    sl_err e = {0};
    const char *bs[] = {"scale.damping=1.2", "scale.stiffness=0.9", "scale.inertia=1.1",
                        "sim.rtol=1e-10", "sim.atol_speed=1e-8", "sim.atol_torque=1e-6",
                        "sim.max_steps=5000000"};
    scenario *b = load("scenarios/baseline.ini", bs, 3);
    gb_model *M = sl_calloc(1, sizeof *M);
    if (gb_model_build(&b->cases[0].P.gb, M, &e) != 0) fail_msg("%s", e.msg);
    const sl_sig *f = &M->t->schedule[0];
    char cap[1024];
    size_t w = (size_t)snprintf(cap, sizeof cap, "element.CL.capacity_schedule=");
    for (int i = 0; i < f->n && w < sizeof cap; i++)
        w += (size_t)snprintf(cap + w, sizeof cap - w, "%s%.17g:%.17g", i ? ", " : "", f->p[i].t,
                              f->p[i].v);
    print_message("held torque %.3f N*m (nominal 313.333)\n", M->D.T_hold);
    assert_true(fabs(M->D.T_hold - 313.333) > 1);
    gb_model_free(M);
    free(M);
    sc_free(&b);
    const char *ss[] = {"transmission.scale_damping=1.2", "transmission.scale_stiffness=0.9",
                        "transmission.scale_inertia=1.1", cap, bs[3], bs[4], bs[5], bs[6]};
    print_message("scales: worst %.2e of a range\n", compare(bs, 7, ss, 8));
}

/* A schedule point out of time order is an input error, not left out: the
** scenario's range checks keep the points ordered, so the parameters are
** set past them here (a ramp longer than the held phase). */
static void test_schedule_order(void **st)
{
    (void)st;
    sl_err e = {0};
    scenario *b = load("scenarios/baseline.ini", NULL, 0);
    gb_params P = b->cases[0].P.gb;
    P.ramp_fraction = 1.5;
    P.hold_margin = 0.1;
    gb_model *M = sl_calloc(1, sizeof *M);
    assert_int_not_equal(gb_model_build(&P, M, &e), 0);
    assert_int_equal(e.code, SL_EXIT_INPUT);
    if (!strstr(e.msg, "the clutch capacity schedule: point 4 (t = ")) fail_msg("%s", e.msg);
    assert_null(M->t);
    free(M);
    sc_free(&b);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_same_graph), cmocka_unit_test(test_default),
        cmocka_unit_test(test_lag_and_friction), cmocka_unit_test(test_motor),
        cmocka_unit_test(test_scales), cmocka_unit_test(test_schedule_order)};
    return cmocka_run_group_tests_name("gb_desc", tests, NULL, NULL);
}
