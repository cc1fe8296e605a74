/*
** test_trans_build.c -- white-box tests of src/trans_build.c's cheap model
** build (issue 16): the pre-simulation's input torque, evaluated once per
** span where sig_span proves it constant, is the value input_torque_at gives
** at every step, bit for bit (the drives of every shipped transmission, and
** crafted tables with equal points, -0 and non-finite values); the study's
** gearbox (speed input, no shift that reads the pre-simulated speed) builds
** neither the pre-simulation nor the input torque's tables, and its model's
** signals keep their points as the description gave them (sig_copy).
*/
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "../src/trans_build.c"

#include "gb_desc.h"
#include "scenario.h"

static int same_bits(double a, double b) { return memcmp(&a, &b, sizeof a) == 0; }

/* Every query time of [t0, t1) that a claim "constant over [t0, t1)" covers:
** t0, its neighbours, points along the span and the last double before t1. */
static void check_span(const sl_sig *s, double t0, double t1)
{
    double v0 = sig_value(s, t0);
    double ts[8] = {t0, nextafter(t0, INFINITY), t0 + 1e-3, 0.5 * (t0 + t1), t1 - 1e-3,
                    nextafter(t1, -INFINITY), t0 + 0.25 * (t1 - t0), t0 + 0.75 * (t1 - t0)};
    for (int i = 0; i < 8; i++) {
        double t = ts[i];
        if (!(t >= t0 && t < t1)) continue;
        if (!same_bits(sig_value(s, t), v0))
            fail_msg("sig_span: [%.17g, %.17g) is not constant: %.17g at %.17g, %.17g at %.17g",
                     t0, t1, v0, t0, sig_value(s, t), t);
    }
}

/* sig_span on crafted tables: what it calls constant is constant to the
** bit; a slope, a -0 segment (x + 0 = +0) and a NaN or infinite segment are
** not constant; the spans end at the table's points. */
static void test_sig_span(void **st)
{
    (void)st;
    static const double tv[][2] = {{0.5, 2}, {1, 2}, {1.5, 3}, {2, 3}, {2, -0.0}, {3, -0.0},
                                   {3.5, 0}, {4, 0}, {4, 7}, {5, INFINITY}, {6, INFINITY},
                                   {7, 1e-300}, {8, 1e-300}, {9, 4}};
    sl_sig s;
    sig_reset(&s, SIG_CONST);
    for (size_t i = 0; i < sizeof tv / sizeof tv[0]; i++)
        assert_int_equal(sig_table_add(&s, tv[i][0], tv[i][1]), 0);
    double until;
    int nconst = 0, nvar = 0;
    for (double t = -1; t < 10.5; t += 0.03125) {
        int c = sig_span(&s, t, &until);
        assert_true(until >= t);
        if (c) {
            assert_true(until > t);
            check_span(&s, t, until > 12 ? 12 : until);
            nconst++;
        } else {
            nvar++;
        }
    }
    assert_true(nconst > 100 && nvar > 50);
    /* before the first point, between equal points, after the last */
    assert_true(sig_span(&s, 0, &until) && until == 0.5);
    assert_true(sig_span(&s, 0.75, &until) && until == 1);
    assert_true(sig_span(&s, 9.5, &until) && isinf(until));
    /* a slope, the -0 segment, the infinite segment: may vary */
    assert_false(sig_span(&s, 1.25, &until));
    assert_true(until == 1.5);
    assert_false(sig_span(&s, 2.5, &until));
    assert_false(sig_span(&s, 5.5, &until));
    /* the zero segment and the tiny one are constant */
    assert_true(sig_span(&s, 3.75, &until) && until == 4);
    assert_true(sig_span(&s, 7.5, &until) && until == 8);
    /* a constant signal; a sine varies everywhere */
    sig_const(&s, 3);
    assert_true(sig_span(&s, 1, &until) && isinf(until));
    sig_reset(&s, SIG_SINE);
    s.amplitude = 1, s.freq_hz = 1;
    assert_false(sig_span(&s, 1, &until));
    assert_true(until == 1);
}

/* The pre-simulation's input torque of every shipped transmission (cuts,
** blips, launch ramps, a torque profile where one is given), step by step as
** the pre-simulation advances its time, equals input_torque_at's. */
static void test_presim_torque_bits(void **st)
{
    (void)st;
    static const char *const paths[] = {
        "scenarios/transmissions/zf8hp.ini", "scenarios/transmissions/zf8hp_kickdown.ini",
        "scenarios/transmissions/zf6hp26.ini", "scenarios/transmissions/ford_aod.ini",
        "scenarios/transmissions/study.ini"};
    static const char *const profile[] = {"drive.torque_profile=0:0,0.4:150,1.2:150,1.6:-30,"
                                          "2.5:-30,2.6:-30"};
    int nmodels = 0;
    for (size_t i = 0; i < sizeof paths / sizeof paths[0]; i++)
        for (int with_profile = 0; with_profile < 2; with_profile++) {
            sl_err e = {0};
            scenario *s = sc_load(paths[i], with_profile ? profile : NULL, with_profile, &e);
            if (!s) {
                /* the profile may not fit a transmission's shifts (refused at load) */
                assert_true(with_profile);
                continue;
            }
            assert_non_null(s->trans);
            tr_model *M = sl_calloc(1, sizeof *M);
            if (trb_build(s->trans, M, &e) != 0) {
                assert_true(with_profile);
                free(M);
                sc_free(&s);
                continue;
            }
            const tr_desc *t = s->trans;
            if (M->has_torque) {
                double tend = 1;
                if (t->nshifts) tend += t->shift[t->nshifts - 1].start + t->shift[t->nshifts - 1].duration;
                tspan sp = {-INFINITY, 0, 0};
                long nsteps = 0, nreused = 0;
                for (double tt = 0; tt < tend; tt += 1e-3, nsteps++) {
                    int was = sp.cst && tt < sp.end;
                    double a = presim_torque(M, &sp, tt), b = input_torque_at(M, tt);
                    if (!same_bits(a, b))
                        fail_msg("%s%s: t = %.17g: presim_torque %.17g, input_torque_at %.17g",
                                 paths[i], with_profile ? " (profile)" : "", tt, a, b);
                    nreused += was;
                }
                /* most steps reuse the span's value */
                assert_true(nreused > nsteps / 2);
                nmodels++;
            }
            trb_free(M);
            free(M);
            sc_free(&s);
        }
    assert_true(nmodels >= 5);
}

/* The study's gearbox: the speed input and an oncoming element with its own
** schedule leave nothing for the pre-simulation or the torque tables to do;
** its clutch's capacity is the description's schedule (sig_copy), and its
** breakpoints are the schedule's. */
static void test_study_build(void **st)
{
    (void)st;
    sl_err e = {0};
    scenario *s = sc_load("scenarios/baseline.ini", NULL, 0, &e);
    if (!s) fail_msg("%s", e.msg);
    gb_model *M = sl_calloc_pages(sizeof *M);
    if (gb_model_build(&s->cases[0].P.gb, M, &e) != 0) fail_msg("%s", e.msg);
    const tr_model *T = &M->tm;
    assert_int_equal(T->has_torque, 0);
    assert_int_equal(T->win_mask, 0);
    assert_false(reads_speed(M->t, 0));
    const sl_sig *a = &T->cap[0], *b = &M->t->schedule[0];
    assert_int_equal(a->type, SIG_TABLE);
    assert_int_equal(a->n, b->n);
    assert_true(a->n == 5);
    for (int i = 0; i < a->n; i++) {
        assert_true(same_bits(a->p[i].t, b->p[i].t));
        assert_true(same_bits(a->p[i].v, b->p[i].v));
    }
    assert_true(same_bits(a->first.v, b->p[0].v) && same_bits(a->last.v, b->p[4].v));
    for (double t = -0.5; t < 5; t += 0.01) assert_true(same_bits(sig_value(a, t), sig_value(b, t)));
    /* every point after 0 of the schedule, the load ramp and the speed is a breakpoint */
    for (int i = 1; i < b->n; i++) {
        int found = 0;
        for (int k = 0; k < T->nbreaks; k++) found |= fabs(T->breaks[k] - b->p[i].t) < 1e-12;
        assert_true(found);
    }
    gb_model_free(M);
    sl_free_pages(M, sizeof *M);
    sc_free(&s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sig_span),
        cmocka_unit_test(test_presim_torque_bits),
        cmocka_unit_test(test_study_build),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
