/*
** test_trans_sched.c -- the shift scheduler of src/trans_build.c: the phase
** order per shift class (power-on upshift and power-off downshift: torque
** phase first; power-on downshift (kickdown) and power-off upshift: inertia
** phase first), the input-torque cut and blip that go with each order, and
** the bars of issue 14 on zf8hp_kickdown.ini (every class in one drive):
** lock-up within 5 % of each shift's duration, steady ratios within 0.5 % of
** the gear table between the shifts, energy-ledger residual below 0.5 % of
** the motor work; measured phase durations in the designed order.
*/
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "testutil.h"

#include "scenario.h"
#include "trans.h"
#include "trans_build.h"
#include "trans_run.h"

#define KICKDOWN "scenarios/transmissions/zf8hp_kickdown.ini"

static scenario *load(const char *path, const char *const *sets, int nsets)
{
    sl_err e = {0};
    scenario *s = sc_load(path, sets, nsets, &e);
    if (!s) fail_msg("%s: %s", path, e.msg);
    assert_non_null(s->trans);
    return s;
}

/* The class and the derived order of every shift of the kickdown drive. */
static void test_order_per_class(void **st)
{
    (void)st;
    scenario *s = load(KICKDOWN, NULL, 0);
    const tr_desc *t = s->trans;
    static const struct {
        const char *from, *to, *cls;
        int order;
    } want[8] = {
        {"1", "2", "power-on upshift", TR_TORQUE_FIRST},
        {"2", "3", "power-on upshift", TR_TORQUE_FIRST},
        {"3", "4", "power-on upshift", TR_TORQUE_FIRST},
        {"4", "5", "power-on upshift", TR_TORQUE_FIRST},
        {"5", "6", "power-on upshift", TR_TORQUE_FIRST},
        {"6", "4", "power-on downshift", TR_INERTIA_FIRST},
        {"4", "5", "power-off upshift", TR_INERTIA_FIRST},
        {"5", "4", "power-off downshift", TR_TORQUE_FIRST},
    };
    assert_int_equal(t->nshifts, 8);
    for (int k = 0; k < 8; k++) {
        const tr_shift *S = &t->shift[k];
        char cls[40];
        tr_shift_class(S, cls, sizeof cls);
        assert_string_equal(t->gear[S->from].name, want[k].from);
        assert_string_equal(t->gear[S->to].name, want[k].to);
        assert_string_equal(cls, want[k].cls);
        if (S->order != want[k].order)
            fail_msg("shift %d (%s): order %s", k, cls, tr_order_name(S->order));
    }
    /* the kickdown skips a gear with one element off (C) and one on (B) */
    assert_string_equal(t->elem[t->shift[5].off].name, "C");
    assert_string_equal(t->elem[t->shift[5].on].name, "B");
    sc_free(&s);

    /* an order given in the item wins; a misspelt one is exit 2 with a hint */
    const char *given[] = {"drive.shifts=1>2@2:0.6:inertia_first, 2>1@4:0.6:torque_first",
                           "sim.end=6"};
    s = load(KICKDOWN, given, 2);
    assert_int_equal(s->trans->shift[0].order, TR_INERTIA_FIRST);
    assert_int_equal(s->trans->shift[1].order, TR_TORQUE_FIRST);
    sc_free(&s);
    const char *bad[] = {"drive.shifts=1>2@2:0.6:inertia_frist", "sim.end=6"};
    sl_err e = {0};
    s = sc_load(KICKDOWN, bad, 2, &e);
    assert_null(s);
    assert_int_equal(e.code, SL_EXIT_INPUT);
    if (!strstr(e.msg, "drive.shifts: shift 1>2: unknown phase order 'inertia_frist'") ||
        !strstr(e.msg, "did you mean inertia_first?"))
        fail_msg("%s", e.msg);
}

/* The schedule the builder makes: phase boundaries, the offgoing element's
** controlled level and its rising slip reference in an inertia-first shift,
** the cut in the inertia phase of a power-on upshift but in the handover
** of the kickdown, and the blip in the coast downshift's inertia phase. */
static void test_schedule_shape(void **st)
{
    (void)st;
    scenario *s = load(KICKDOWN, NULL, 0);
    const tr_desc *t = s->trans;
    tr_model *M = sl_calloc(1, sizeof *M);
    sl_err e = {0};
    if (trb_build(t, M, &e) != 0) fail_msg("%s", e.msg);
    double f = t->drive.torque_fraction, red = t->drive.torque_reduction;
    assert_true(red > 0 && t->drive.torque_blip > 0);
    for (int k = 0; k < t->nshifts; k++) {
        const tr_shift *S = &t->shift[k];
        const trb_phase *P = &M->ph[k];
        double D = S->duration, t0 = S->start, t1 = S->start + D;
        assert_int_equal(P->order, S->order);
        assert_true(fabs(P->lock_design - t1) < 1e-12);
        double mid_first = 0, mid_second = 0; /* middle of the first and second phase */
        if (S->order == TR_INERTIA_FIRST) {
            assert_true(fabs(P->sync_design - (t0 + (1 - f) * D)) < 1e-12);
            mid_first = 0.5 * (t0 + P->sync_design);
            mid_second = 0.5 * (P->sync_design + t1);
            const trb_claw *off = &M->claw[S->off];
            const tr_element *Eo = &t->elem[S->off];
            /* offgoing: below its capacity, slipping, tracking a rising reference */
            double lvl = sig_value(&M->cap[S->off], mid_first);
            assert_true(fabs(lvl - P->t_off) < 1e-9 && lvl > 0 && lvl < Eo->capacity);
            int w = -1;
            for (int i = 0; i < off->nwin; i++)
                if (fabs(off->t0[i] - t0) < 1e-12) w = i;
            assert_true(w >= 0);
            assert_true(fabs(off->t1[w] - P->sync_design) < 1e-12);
            assert_true(off->r1[w] > 0 && fabs(off->r1[w] - P->s1_est) < 1e-12);
            /* on the reference half way: the scheduled level; lagging: less torque */
            double ref = 0.5 * off->r1[w];
            assert_true(fabs(trb_capacity(off, mid_first, ref, 0) - lvl) < 1e-3 * lvl + 1e-6);
            assert_true(trb_capacity(off, mid_first, 0.5 * ref, 0) < lvl);
            /* it lets go by the end of the shift; the oncoming one is empty before it
            ** catches at sync and holds the new gear in the handover */
            assert_true(sig_value(&M->cap[S->off], t1) == 0);
            assert_true(sig_value(&M->cap[S->on], mid_first) == 0);
            assert_true(sig_value(&M->cap[S->on], mid_second) > 0);
        } else {
            mid_first = 0.5 * (P->fill_end + P->torque_end);
            mid_second = 0.5 * (P->torque_end + t1);
            assert_true(fabs(P->torque_end - (P->fill_end + f * D)) < 1e-12);
            /* the oncoming element's slip falls to zero: reference r1 = 0 */
            const trb_claw *on = &M->claw[S->on];
            int w = -1;
            for (int i = 0; i < on->nwin; i++)
                if (fabs(on->t0[i] - P->torque_end) < 1e-12) w = i;
            assert_true(w >= 0 && on->r1[w] == 0);
        }
        double cut_first = sig_value(&M->torque, mid_first);
        double cut_second = sig_value(&M->torque, mid_second);
        double blip = sig_value(&M->blip, mid_second);
        if (S->power_on && S->upshift) { /* cut in the inertia phase (second) */
            assert_true(fabs(cut_first - 1) < 1e-12 && fabs(cut_second - (1 - red)) < 1e-12);
        } else if (S->power_on) { /* kickdown: full torque to flare, cut in the handover */
            assert_true(fabs(cut_first - 1) < 1e-12 && fabs(cut_second - (1 - red)) < 1e-12);
            assert_true(S->order == TR_INERTIA_FIRST);
        } else { /* power off: no cut */
            assert_true(fabs(cut_first - 1) < 1e-12 && fabs(cut_second - 1) < 1e-12);
        }
        if (!S->power_on && !S->upshift) assert_true(fabs(blip - t->drive.torque_blip) < 1e-12);
        else assert_true(sig_value(&M->blip, mid_first) == 0 && blip == 0);
    }
    trb_free(M);
    free(M);
    sc_free(&s);
}

static trun_result *simulate(scenario *s)
{
    sl_err e = {0};
    trun_result *r = sl_calloc(1, sizeof *r);
    if (trun_case(s, &s->cases[0], NULL, r, NULL, NULL, &e) != 0) fail_msg("%s", e.msg);
    return r;
}

/* Issue 14's bars on every class of shift, and the phases in their order:
** torque-first shifts measure a short torque phase (the offgoing element
** breaks away) then the inertia phase; inertia-first shifts reach the new
** synchronous speed after about (1 - f) x duration, then hand over. */
static void test_kickdown_drive(void **st)
{
    (void)st;
    scenario *s = load(KICKDOWN, NULL, 0);
    const tr_desc *t = s->trans;
    trun_result *r = simulate(s);
    double f = t->drive.torque_fraction;
    assert_int_equal(r->nshifts, 8);
    assert_int_equal(r->nsteady, 9);
    for (int i = 0; i < r->nsteady; i++)
        if (!(r->st[i].err_pct < 0.5))
            fail_msg("gear interval %d (%s): ratio off by %.3f %%", i, t->gear[r->st[i].gear].name,
                     r->st[i].err_pct);
    for (int k = 0; k < r->nshifts; k++) {
        const trun_shift *S = &r->sh[k];
        double D = S->designed;
        if (!(fabs(S->duration - D) < 0.05 * D))
            fail_msg("shift %d: locks up after %.3f s, designed %.3f s", k, S->duration, D);
        assert_int_equal(S->order, t->shift[k].order);
        double first = S->order == TR_INERTIA_FIRST ? S->inertia_phase : S->torque_phase;
        double second = S->order == TR_INERTIA_FIRST ? S->torque_phase : S->inertia_phase;
        /* designed: first f*D (torque first) or (1-f)*D (inertia first) */
        double want = S->order == TR_INERTIA_FIRST ? (1 - f) * D : f * D;
        if (!(fabs(first - want) < 0.1 * D) || !(second > 0.05 * D))
            fail_msg("shift %d (%s): phases %.3f s then %.3f s, designed %.3f s first", k,
                     tr_order_name(S->order), first, second, want);
    }
    if (!(fabs(r->residual_pct) < 0.5)) fail_msg("ledger residual %.3f %%", r->residual_pct);
    assert_true(r->W_motor > 0);

    /* the same drive with the two inertia-first shifts forced torque-first:
    ** the kickdown and the power-off upshift jerk harder and dig a deeper
    ** torque hole (the reason for the order) */
    const char *sets[] = {"drive.shifts=1>2@1.97:0.6, 2>3@3.17:0.6, 3>4@5.53:0.6, 4>5@8.12:0.6, "
                          "5>6@11:0.6, 6>4@12.6:0.6:torque_first, 4>5@15:1.0:torque_first, "
                          "5>4@17.5:0.8"};
    scenario *s2 = load(KICKDOWN, sets, 1);
    trun_result *r2 = simulate(s2);
    for (int k = 5; k <= 6; k++) {
        assert_int_equal(r2->sh[k].order, TR_TORQUE_FIRST);
        if (!(r->sh[k].peak_jerk < 0.7 * r2->sh[k].peak_jerk) ||
            !(r->sh[k].torque_hole_pct < r2->sh[k].torque_hole_pct - 10))
            fail_msg("shift %d: inertia first jerk %.1f hole %.1f %%, torque first %.1f, %.1f %%",
                     k, r->sh[k].peak_jerk, r->sh[k].torque_hole_pct, r2->sh[k].peak_jerk,
                     r2->sh[k].torque_hole_pct);
    }
    free(r2);
    sc_free(&s2);
    free(r);
    sc_free(&s);
}

/* An inertia-first shift the engine cannot make: exit 2 naming the shift. */
static void test_inertia_first_refused(void **st)
{
    (void)st;
    const char *sets[] = {"drive.torque_profile=0:0, 0.5:350, 2.5:350, 2.7:-5",
                          "drive.shifts=1>2@1.97:0.6, 2>3@4:0.3", "sim.end=6"};
    scenario *s = load(KICKDOWN, sets, 3);
    assert_int_equal(s->trans->shift[1].order, TR_INERTIA_FIRST);
    tr_model *M = sl_calloc(1, sizeof *M);
    sl_err e = {0};
    assert_int_equal(trb_build(s->trans, M, &e), -1);
    assert_int_equal(e.code, SL_EXIT_INPUT);
    if (!strstr(e.msg, "drive.shifts: shift 2>3 (power-off, inertia phase first)")) fail_msg("%s", e.msg);
    trb_free(M);
    free(M);
    sc_free(&s);
}

/* A long sequence: all seven upshifts of the 8HP, then three power-on
** downshifts (ten shifts, several per element, each adding points to the
** element's capacity table and to the engine's torque-cut table). Every
** shift locks within 5 % of its duration and the ledger closes. */
static void test_long_sequence(void **st)
{
    (void)st;
    const char *sets[] = {"drive.shifts=1>2@1.97:0.6, 2>3@3.17:0.6, 3>4@5.53:0.6, 4>5@8.12:0.6, "
                          "5>6@11:0.6, 6>7@13.5:0.6, 7>8@16:0.6, 8>7@20:0.6, 7>6@23:0.6, "
                          "6>5@26:0.8",
                          "sim.end=30"};
    scenario *s = load("scenarios/transmissions/zf8hp.ini", sets, 2);
    trun_result *r = simulate(s);
    assert_int_equal(r->nshifts, 10);
    for (int k = 0; k < r->nshifts; k++) {
        const trun_shift *S = &r->sh[k];
        if (!(fabs(S->duration - S->designed) < 0.05 * S->designed))
            fail_msg("shift %d: locks up after %.3f s, designed %.3f s", k, S->duration,
                     S->designed);
    }
    for (int k = 7; k < 10; k++) assert_int_equal(r->sh[k].order, TR_INERTIA_FIRST);
    if (!(fabs(r->residual_pct) < 0.5)) fail_msg("ledger residual %.3f %%", r->residual_pct);
    free(r);
    sc_free(&s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_order_per_class),
        cmocka_unit_test(test_long_sequence),
        cmocka_unit_test(test_schedule_shape),
        cmocka_unit_test(test_kickdown_drive),
        cmocka_unit_test(test_inertia_first_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
