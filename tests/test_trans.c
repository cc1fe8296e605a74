/*
** test_trans.c -- the transmission description (src/trans.c): the ratio
** tables of the shipped examples against their published values, planet
** spins of the study's set, the JSON layout of `check --json`, and every
** bad-input class of issue 14 item 7 (exit 2, "file:line: section.key:",
** did-you-mean), read from the scenario fuzz corpus so the corpus and the
** expectations cannot drift apart.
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
#include "run.h"

static tr_desc *load(const char *path)
{
    sl_err e = {0};
    scenario *s = sc_load(path, NULL, 0, &e);
    if (!s) fail_msg("%s: %s", path, e.msg);
    assert_non_null(s->trans);
    tr_desc *t = sl_malloc(sizeof *t);
    memcpy(t, s->trans, sizeof *t);
    sc_free(&s);
    return t;
}

static double ratio_of(const tr_desc *t, const char *gear)
{
    for (int g = 0; g < t->ngears; g++)
        if (strcmp(t->gear[g].name, gear) == 0) return t->gear[g].ratio;
    fail_msg("gear %s missing", gear);
    return NAN;
}

typedef struct pub {
    const char *gear;
    double ratio;
} pub;

static void check_table(const char *path, const pub *p, int n)
{
    tr_desc *t = load(path);
    assert_int_equal(t->ngears, n);
    for (int i = 0; i < n; i++) {
        double r = ratio_of(t, p[i].gear);
        if (fabs(r - p[i].ratio) > 1e-3)
            fail_msg("%s gear %s: ratio %.5f, published %.4f", path, p[i].gear, r, p[i].ratio);
    }
    free(t);
}

static void test_zf8hp_ratios(void **st)
{
    (void)st;
    static const pub p[] = {{"R", -3.297}, {"1", 4.696}, {"2", 3.130}, {"3", 2.104}, {"4", 1.667},
                            {"5", 1.285}, {"6", 1.000}, {"7", 0.839}, {"8", 0.667}};
    check_table("scenarios/transmissions/zf8hp.ini", p, 9);
}

static void test_zf6hp26_ratios(void **st)
{
    (void)st;
    static const pub p[] = {{"R", -3.403}, {"1", 4.171}, {"2", 2.340}, {"3", 1.521},
                            {"4", 1.143}, {"5", 0.867}, {"6", 0.691}};
    check_table("scenarios/transmissions/zf6hp26.ini", p, 7);
}

static void test_ford_aod_ratios(void **st)
{
    (void)st;
    /* the source's formulas: 72/30, (66/30)(72/108), 1, 72/108, -72/36 */
    static const pub p[] = {{"R", -2.0}, {"1", 2.4}, {"2", 66.0 / 30 * 72 / 108}, {"3", 1.0},
                            {"4", 72.0 / 108}};
    check_table("scenarios/transmissions/ford_aod.ini", p, 5);
}

static void test_study_kinematics(void **st)
{
    (void)st;
    tr_desc *t = load("scenarios/transmissions/study.ini");
    assert_int_equal(t->ngears, 2);
    assert_true(fabs(t->gear[0].ratio - 2.0) < 1e-12);
    assert_true(fabs(t->gear[1].ratio - 1.0) < 1e-12);
    /* physics.md 1.2: P1 -1615, P2 +1785 rad/s at 628 rad/s in low gear */
    assert_true(fabs(628 * t->gear[0].spin[0][0] + 1614.9) < 0.2);
    assert_true(fabs(628 * t->gear[0].spin[0][1] - 1784.8) < 0.2);
    /* open slips: the clutch in 1st (ring - carrier = 0.5), the OWC in 2nd */
    assert_true(fabs(t->gear[0].slip[0] - 0.5) < 1e-12);
    assert_true(fabs(t->gear[1].slip[1] - 1.0) < 1e-12);
    /* the 1-2 shift: the one-way clutch overruns, the clutch comes on */
    assert_int_equal(t->nshifts, 1);
    assert_string_equal(t->elem[t->shift[0].off].name, "OWC");
    assert_string_equal(t->elem[t->shift[0].on].name, "CL");
    free(t);
}

static void test_json_layout(void **st)
{
    (void)st;
    tr_desc *t = load("scenarios/transmissions/zf8hp.ini");
    sl_buf b = {0};
    tr_json(t, &b);
    const char *need[] = {"{\"transmission\": {\"name\": \"ZF 8HP70\"", "\"input\": \"input\"",
                          "\"output\": \"output\"", "\"gearsets\": [",
                          "\"teeth\": {\"sun\": 23, \"ring\": 85",
                          "\"members\": [\"PS1.sun\", \"PS1.ring\", \"PS1.carrier\"]",
                          "{\"name\": \"s12\", \"members\": [\"PS1.sun\", \"PS2.sun\"]}",
                          "{\"name\": \"A\", \"type\": \"brake\", \"between\": [\"s12\", \"housing\"]}",
                          "{\"name\": \"1\", \"engaged\": [\"A\", \"B\", \"C\"], \"ratio\": 4.695652174",
                          "\"open_slip_per_input\": {\"D\": ", NULL};
    for (int i = 0; need[i]; i++)
        if (!strstr(b.data, need[i])) fail_msg("'%s' not in:\n%s", need[i], b.data);
    sl_buf_free(&b);
    free(t);
}

/* Each bad-input class: the corpus file, and fragments its message must hold. */
static void test_bad_input_classes(void **st)
{
    (void)st;
    static const struct {
        const char *file, *f1, *f2;
    } C[] = {
        {"trans_member_twice.ini", ":24: shaft.carrier.members:", "DP.sun is already in shaft input"},
        {"trans_unknown_member.ini", ": shaft.output.members:", "did you mean DP.ring?"},
        {"trans_unknown_shaft.ini", ": element.CL.between:", "did you mean output?"},
        {"trans_element_self.ini", ": element.CL.between:", "between shaft carrier and itself"},
        {"trans_gear_too_few.ini", ": gears.1:", "not fully determined"},
        {"trans_gear_locks.ini", ": gears.2:", "locks the transmission"},
        {"trans_gear_too_many.ini", ": gears.2:", "too many engaged elements: CL2"},
        {"trans_shift_unknown_gear.ini", ": drive.shifts:", "gear 3 is not in the gear table"},
        {"trans_shift_overlap.ini", ": drive.shifts:", "shifts overlap"},
        {"trans_geometry_assembly.ini", ": gearset.DP.planets:", "assembly condition fails"},
        {"trans_geometry_clearance.ini", ": gearset.DP.z_ring:", "outer planet tips overlap the sun tips by 70.00 mm"},
        {"trans_unknown_key.ini", ": gearset.DP.z_iner:", "did you mean z_inner?"},
    };
    for (size_t i = 0; i < sizeof C / sizeof C[0]; i++) {
        char path[256];
        snprintf(path, sizeof path, "tests/fuzz/corpus/scenario/%s", C[i].file);
        sl_err e = {0};
        scenario *s = sc_load(path, NULL, 0, &e);
        if (s) fail_msg("%s: expected an error", path);
        assert_int_equal(e.code, SL_EXIT_INPUT);
        if (strncmp(e.msg, path, strlen(path)) != 0) fail_msg("no file:line in '%s'", e.msg);
        if (!strstr(e.msg, C[i].f1)) fail_msg("'%s' not in '%s'", C[i].f1, e.msg);
        if (!strstr(e.msg, C[i].f2)) fail_msg("'%s' not in '%s'", C[i].f2, e.msg);
        /* and through the command line: exit 2, nothing on stdout */
        assert_int_equal(tu_sh("%s check %s >/dev/null 2>&1", tu_tool(), path), 2);
    }
}

/* Runs a shipped example in memory; returns its results (caller frees). */
static trun_result *simulate(const char *path)
{
    sl_err e = {0};
    scenario *s = sc_load(path, NULL, 0, &e);
    if (!s) fail_msg("%s: %s", path, e.msg);
    trun_result *r = sl_calloc(1, sizeof *r);
    if (trun_case(s, &s->cases[0], NULL, r, NULL, NULL, &e) != 0) fail_msg("%s: %s", path, e.msg);
    sc_free(&s);
    return r;
}

/* The bars of issue 14 on a whole upshift sequence: steady input/output
** ratios within 0.5 % of the table between the shifts, every shift locked
** up within 5 % of its duration, the energy ledger closed within 0.5 % of
** the motor work. */
static void check_sequence(const char *path, int nshifts)
{
    trun_result *r = simulate(path);
    assert_int_equal(r->nshifts, nshifts);
    assert_int_equal(r->nsteady, nshifts + 1);
    for (int i = 0; i < r->nsteady; i++)
        if (!(r->st[i].err_pct < 0.5))
            fail_msg("%s: gear interval %d: ratio off by %.3f %%", path, i, r->st[i].err_pct);
    for (int k = 0; k < r->nshifts; k++) {
        double err = fabs(r->sh[k].duration - r->sh[k].designed) / r->sh[k].designed;
        if (!(err < 0.05))
            fail_msg("%s: shift %d locks up after %.3f s, designed %.3f s", path, k,
                     r->sh[k].duration, r->sh[k].designed);
        /* phases in order: a torque phase, then an inertia phase */
        assert_true(r->sh[k].torque_phase > 0 && r->sh[k].inertia_phase > 0);
    }
    if (!(fabs(r->residual_pct) < 0.5)) fail_msg("%s: ledger residual %.3f %%", path, r->residual_pct);
    assert_true(r->W_motor > 0);
    free(r);
}

static void test_zf8hp_sequence(void **st)
{
    (void)st;
    check_sequence("scenarios/transmissions/zf8hp.ini", 7);
}

static void test_aod_owc_overrun_sequence(void **st)
{
    (void)st;
    check_sequence("scenarios/transmissions/ford_aod.ini", 3);
}

/* A power-on downshift (3>2, inertia phase first by its class) and a
** power-off upshift (2>3 with the engine torque negative; at -20 N*m of drag
** the input cannot fall to the 3rd-gear speed in 0.6 s, so it is given
** :torque_first) on the AOD, set from the command line: the same bars. */
static void test_aod_downshift_power_off(void **st)
{
    (void)st;
    const char *sets[] = {"drive.torque_profile=0:0, 0.5:250, 11:250, 11.3:-20",
                          "drive.shifts=1>2@3:0.6, 2>3@6.5:0.6, 3>2@9:0.8, 2>3@11.5:0.6:torque_first",
                          "sim.end=14"};
    sl_err e = {0};
    scenario *s = sc_load("scenarios/transmissions/ford_aod.ini", sets, 3, &e);
    if (!s) fail_msg("%s", e.msg);
    trun_result *r = sl_calloc(1, sizeof *r);
    if (trun_case(s, &s->cases[0], NULL, r, NULL, NULL, &e) != 0) fail_msg("%s", e.msg);
    assert_int_equal(r->nshifts, 4);
    for (int i = 0; i < r->nsteady; i++) assert_true(r->st[i].err_pct < 0.5);
    for (int k = 0; k < 4; k++)
        if (!(fabs(r->sh[k].duration - r->sh[k].designed) < 0.05 * r->sh[k].designed))
            fail_msg("shift %d: %.3f s for %.3f s", k, r->sh[k].duration, r->sh[k].designed);
    assert_true(fabs(r->residual_pct) < 0.5);
    free(r);
    sc_free(&s);
}

static void test_zf6hp26_sequence(void **st)
{
    (void)st;
    check_sequence("scenarios/transmissions/zf6hp26.ini", 5);
}

/* The scheduler's capacity law: schedule value outside the tracking window;
** inside it the schedule plus K*(|w| - ref), the reference falling linearly
** from the held slip z to zero at the window's end; clipped to [0, max]. */
static void test_capacity_tracking(void **st)
{
    (void)st;
    sl_sig sig;
    memset(&sig, 0, sizeof sig);
    sig_table_add(&sig, 0, 0);
    sig_table_add(&sig, 1, 100);
    sig_table_add(&sig, 2, 100);
    trb_claw c;
    memset(&c, 0, sizeof c);
    c.base.sig = sig_bind(&sig);
    c.cap_max = 500;
    c.nwin = 1;
    c.t0[0] = 1;
    c.t1[0] = 2;
    c.K[0] = 10;
    assert_true(fabs(trb_capacity(&c, 0.5, 30, 30) - 50) < 1e-9);
    /* start of the window: slip equals the held value, no correction */
    assert_true(fabs(trb_capacity(&c, 1.0, 30, 30) - 100) < 1e-3);
    /* half way: reference 15; slip 20 lags by 5 -> +50 N*m */
    assert_true(fabs(trb_capacity(&c, 1.5, 20, 30) - 150) < 1e-3);
    /* ahead of the reference: less torque, never below zero, never above max */
    assert_true(fabs(trb_capacity(&c, 1.5, 10, 30) - 50) < 1e-3);
    assert_true(trb_capacity(&c, 1.5, 0, 300) == 0);
    assert_true(trb_capacity(&c, 1.5, 300, 0) == 500);
    /* after the window: the schedule again */
    assert_true(fabs(trb_capacity(&c, 2.0, 300, 30) - 100) < 1e-9);
}

/* Offgoing/oncoming derivation and refused shifts. */
static void test_scheduler_elements(void **st)
{
    (void)st;
    tr_desc *t = load("scenarios/transmissions/zf8hp.ini");
    static const char *off[7] = {"C", "A", "C", "E", "B", "E", "C"};
    static const char *on[7] = {"E", "C", "D", "C", "E", "A", "E"};
    assert_int_equal(t->nshifts, 7);
    for (int k = 0; k < 7; k++) {
        assert_string_equal(t->elem[t->shift[k].off].name, off[k]);
        assert_string_equal(t->elem[t->shift[k].on].name, on[k]);
    }
    free(t);
    sl_err e = {0};
    /* a skip shift 1>4 changes two elements: refused (1>3 is a single swap) */
    scenario *s = NULL;
    char path[] = "/tmp/trans_skipXXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    size_t len;
    char *txt = sl_read_file("scenarios/transmissions/zf8hp.ini", 1 << 20, &len, &e);
    assert_non_null(txt);
    char *sh = strstr(txt, "shifts = ");
    assert_non_null(sh);
    *sh = 0;
    FILE *fp = fdopen(fd, "w");
    fprintf(fp, "%sshifts = 1>4@2.5:0.6\n\n[sim]\nend = 5\n", txt);
    fclose(fp);
    free(txt);
    s = sc_load(path, NULL, 0, &e);
    unlink(path);
    assert_null(s);
    assert_non_null(strstr(e.msg, "drive.shifts: shift 1>4: changes 2 elements off and 2 on"));
}

/* `shiftlab report` of the 8HP: the transmission section with its schematic,
** engagement chart, tables and one scorecard row per shift; the study's
** sections are not shown for a transmission. */
static void test_report_8hp(void **st)
{
    (void)st;
    char dir[256];
    assert_int_equal(tu_mkdtemp(dir, sizeof dir, "trans_report"), 0);
    assert_int_equal(tu_sh("%s report scenarios/transmissions/zf8hp.ini -o %s --quiet "
                           "--no-animation", tu_tool(), dir), 0);
    char p[512];
    snprintf(p, sizeof p, "%s/transmission/schematic.png", dir);
    sl_err e = {0};
    size_t len;
    char *png = sl_read_file(p, 1 << 24, &len, &e);
    assert_non_null(png);
    assert_true(len > 8 && memcmp(png, "\x89PNG", 4) == 0);
    free(png);
    snprintf(p, sizeof p, "%s/transmission/poses.png", dir);
    assert_int_equal(access(p, R_OK), 0);
    snprintf(p, sizeof p, "%s/index.html", dir);
    char *h = sl_read_file(p, 1 << 24, &len, &e);
    assert_non_null(h);
    const char *need[] = {"<section id=\"transmission\">", "transmission/schematic.png",
                          "Engagement chart and ratios", "Open-element slip per unit input speed",
                          "Planet spin relative to the carrier", "<td>1→2</td><td>C → E</td>",
                          "<td>7→8</td><td>C → E</td>", "figures/speeds.png",
                          "transmission/poses.png", NULL};
    for (int i = 0; need[i]; i++)
        if (!strstr(h, need[i])) fail_msg("'%s' not in the report", need[i]);
    assert_null(strstr(h, "<section id=\"study\">"));
    assert_null(strstr(h, "<section id=\"gear\">"));
    free(h);
    for (int f = 0; f < 4; f++) {
        static const char *fig[4] = {"speeds", "elements", "vehicle", "shift23"};
        snprintf(p, sizeof p, "%s/figures/%s.png", dir, fig[f]);
        assert_int_equal(access(p, R_OK), 0);
    }
    tu_rmrf(dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_zf8hp_ratios),     cmocka_unit_test(test_zf6hp26_ratios),
        cmocka_unit_test(test_ford_aod_ratios),  cmocka_unit_test(test_study_kinematics),
        cmocka_unit_test(test_json_layout),      cmocka_unit_test(test_bad_input_classes),
        cmocka_unit_test(test_capacity_tracking), cmocka_unit_test(test_scheduler_elements),
        cmocka_unit_test(test_zf8hp_sequence),   cmocka_unit_test(test_aod_owc_overrun_sequence),
        cmocka_unit_test(test_zf6hp26_sequence),  cmocka_unit_test(test_report_8hp),
        cmocka_unit_test(test_aod_downshift_power_off),
    };
    return cmocka_run_group_tests_name("trans", tests, NULL, NULL);
}
