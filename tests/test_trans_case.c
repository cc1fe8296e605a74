/*
** test_trans_case.c -- transmission keys in cases and studies
** (src/trans_case.c, the key check of src/trans.c, the [case.*] expansion of
** src/scenario.c, the transmission studies of src/study*.c): a case's keys
** reach the model that is built and run, swept keys expand into cases,
** every refused key is exit 2 with the case key's file:line and a hint, and
** a small study of zf8hp_robustness.ini runs, spreads every shift's metrics
** and keeps the nominal case equal to the plain 8HP run.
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
#include "study.h"
#include "trans.h"
#include "trans_build.h"
#include "trans_run.h"

static char tmp[256];

static int setup(void **st)
{
    (void)st;
    return tu_mkdtemp(tmp, sizeof tmp, "shiftlab_transcase");
}

static int teardown(void **st)
{
    (void)st;
    return tu_rmrf(tmp);
}

/* Writes a scenario on top of zf8hp.ini (or another base) with the given
** body; returns its path (static buffer). */
static const char *write_sc(const char *name, const char *base, const char *body)
{
    static char p[512];
    char cwd[400];
    assert_non_null(getcwd(cwd, sizeof cwd));
    snprintf(p, sizeof p, "%s/%s.ini", tmp, name);
    FILE *fp = fopen(p, "w");
    assert_non_null(fp);
    fprintf(fp, "base = %s/scenarios/transmissions/%s\n%s", cwd, base, body);
    fclose(fp);
    return p;
}

static int case_index(const scenario *s, const char *id)
{
    int i = sc_find_case(s, id);
    if (i < 0) fail_msg("no case %s", id);
    return i;
}

/* A case's transmission keys reach the description, the built model and
** the run; cases without them share the scenario's description. */
static void test_case_reaches_model(void **st)
{
    (void)st;
    const char *p = write_sc("cases", "zf8hp.ini",
                             "[case.nominal]\nsim.end = 19\n"
                             "[case.heavy]\nvehicle.mass_kg = 2400\nshift.1.duration_s = 0.8\n"
                             "[case.mu]\nelement.E.friction_factor = 0.9, 1.1\n");
    sl_err e = {0};
    scenario *s = sc_load(p, NULL, 0, &e);
    if (!s) fail_msg("%s", e.msg);
    assert_int_equal(s->ncases, 4);
    int own;
    const sc_case *cn = &s->cases[case_index(s, "nominal")];
    tr_desc *t = tr_for_case(s, cn, &own, &e);
    assert_true(t == s->trans && own == 0);
    const sc_case *ch = &s->cases[case_index(s, "heavy")];
    t = tr_for_case(s, ch, &own, &e);
    assert_non_null(t);
    assert_int_equal(own, 1);
    assert_true(t->veh.mass == 2400 && s->trans->veh.mass == 1900);
    assert_true(t->shift[0].duration == 0.8 && t->shift[1].duration == 0.6);
    assert_true(t->shift[0].start == s->trans->shift[0].start);
    /* the built model sees the mass: the vehicle inertia at the output */
    tr_model *M0 = sl_calloc(1, sizeof *M0), *M1 = sl_calloc(1, sizeof *M1);
    if (trb_build(s->trans, M0, &e) != 0 || trb_build(t, M1, &e) != 0) fail_msg("%s", e.msg);
    if (!(fabs(M1->J_load / M0->J_load - (2400 * 0.34 * 0.34 + 4) / (1900 * 0.34 * 0.34 + 4)) <
          1e-12))
        fail_msg("J_load %g vs %g", M1->J_load, M0->J_load);
    trb_free(M0);
    trb_free(M1);
    free(M0);
    free(M1);
    tr_free(&t);
    /* and the run: shift 1 takes its 0.8 s, the heavier car accelerates less */
    trun_result *r0 = sl_calloc(1, sizeof *r0), *r1 = sl_calloc(1, sizeof *r1);
    if (trun_case(s, cn, NULL, r0, NULL, NULL, &e) != 0) fail_msg("%s", e.msg);
    if (trun_case(s, ch, NULL, r1, NULL, NULL, &e) != 0) fail_msg("%s", e.msg);
    assert_true(fabs(r1->sh[0].designed - 0.8) < 1e-12);
    if (!(fabs(r1->sh[0].duration - 0.8) < 0.04)) fail_msg("heavy: shift 1 %.3f s", r1->sh[0].duration);
    assert_true(fabs(r0->sh[0].duration - 0.6) < 0.03);
    assert_true(r1->sh[0].friction_J[4] > r0->sh[0].friction_J[4]); /* E slips longer */
    /* a swept key: two cases, the friction factor scales the element's torque
    ** for the same commanded capacity, so a weaker lining locks later */
    const sc_case *c9 = &s->cases[case_index(s, "mu_0.9")];
    const sc_case *c11 = &s->cases[case_index(s, "mu_1.1")];
    assert_int_equal(c9->nover, 1);
    assert_string_equal(c9->over_key[0], "element.E.friction_factor");
    t = tr_for_case(s, c9, &own, &e);
    assert_true(own && t->elem[4].mu_factor == 0.9 && strcmp(t->elem[4].name, "E") == 0);
    tr_free(&t);
    trun_result *r9 = sl_calloc(1, sizeof *r9), *r11 = sl_calloc(1, sizeof *r11);
    if (trun_case(s, c9, NULL, r9, NULL, NULL, &e) != 0) fail_msg("%s", e.msg);
    if (trun_case(s, c11, NULL, r11, NULL, NULL, &e) != 0) fail_msg("%s", e.msg);
    /* shift 1 (1>2) puts E on */
    if (!(r9->sh[0].lockup > r0->sh[0].lockup && r11->sh[0].lockup < r0->sh[0].lockup))
        fail_msg("E on in 1>2: lock-up %.4f (0.9) %.4f (1) %.4f (1.1)", r9->sh[0].lockup,
                 r0->sh[0].lockup, r11->sh[0].lockup);
    free(r0);
    free(r1);
    free(r9);
    free(r11);
    sc_free(&s);
}

/* Refused case keys: exit 2, the case key's file and line, a hint. */
static void test_case_bad_keys(void **st)
{
    (void)st;
    static const struct {
        const char *line, *msg;
    } bad[] = {
        {"element.X.capacity_Nm = 3", "case.x.element.X.capacity_Nm: the transmission has no "
                                      "element 'X' (did you mean A?)"},
        {"element.C.capacty_Nm = 3", "case.x.element.C.capacty_Nm: unknown key (did you mean "
                                     "element.C.capacity_Nm?)"},
        {"element.C.type = brake", "case.x.element.C.type: element.C.type is the transmission's "
                                   "structure and cannot vary by case"},
        {"drive.shifts = 1>2@2:0.5", "(vary shift.N.start_s or shift.N.duration_s)"},
        {"gears.1 = A", "case.x.gears.1: [gears] is the transmission's structure"},
        {"shift.9.duration_s = 1", "case.x.shift.9.duration_s: the drive has shifts 1..7"},
        {"shift.1.duraton_s = 1", "unknown key (did you mean shift.1.duration_s?)"},
        {"vehicle.mas_kg = 3", "unknown key (did you mean vehicle.mass_kg?)"},
        {"gearset.PS9.module_mm = 2", "the transmission has no gearset 'PS9' (did you mean PS1?)"},
        {"element.C.capacity_Nm = -5", "element.C.capacity_Nm: must be in [0.001, 1e+07], got -5"},
        {"element.C.friction_factor = 0.9, abc", "element.C.friction_factor: expected a number, "
                                                 "got 'abc'"},
        {"shift.2.start_s = 2.1", "drive.shifts: shifts overlap: 2>3 starts at 2.1 s"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        char body[256];
        snprintf(body, sizeof body, "[case.x]\n%s\n", bad[i].line);
        const char *p = write_sc("bad", "zf8hp.ini", body);
        sl_err e = {0};
        scenario *s = sc_load(p, NULL, 0, &e);
        if (s) fail_msg("%s: accepted", bad[i].line);
        assert_int_equal(e.code, SL_EXIT_INPUT);
        char where[600];
        snprintf(where, sizeof where, "%s:3: ", p);
        if (strncmp(e.msg, where, strlen(where)) != 0 || !strstr(e.msg, bad[i].msg))
            fail_msg("%s: got '%s'", bad[i].line, e.msg);
    }
    /* a constant input torque where a profile gives it: refused in a case
    ** (line 3); accepted as the base file's value the derived file's profile
    ** replaces (and so in a run directory's merged scenario.ini) */
    {
        const char *pc = write_sc("prof_case", "zf8hp_kickdown.ini",
                                  "[case.x]\ndrive.input_torque_Nm = 300\n");
        sl_err ec = {0};
        assert_null(sc_load(pc, NULL, 0, &ec));
        assert_int_equal(ec.code, SL_EXIT_INPUT);
        char where[600];
        snprintf(where, sizeof where, "%s:3: drive.input_torque_Nm: has no effect with "
                 "drive.torque_profile", pc);
        if (strncmp(ec.msg, where, strlen(where)) != 0) fail_msg("got '%s'", ec.msg);
        const char *pb = write_sc("prof_base", "zf8hp.ini",
                                  "[drive]\ntorque_profile = 0:0, 1:300\n");
        sl_err eb = {0};
        scenario *sb = sc_load(pb, NULL, 0, &eb);
        if (!sb) fail_msg("%s", eb.msg);
        sc_free(&sb);
    }
    /* a vehicle key without a [vehicle]: the outputs would change */
    const char *p = write_sc("noveh", "study.ini", "[case.x]\nvehicle.mass_kg = 1500\n");
    sl_err e = {0};
    assert_null(sc_load(p, NULL, 0, &e));
    if (!strstr(e.msg, "the transmission has no [vehicle]")) fail_msg("%s", e.msg);
}

/* [vary] of transmission keys: refused keys name the line; study-gearbox
** keys do nothing to a transmission and are refused too. */
static void test_vary_bad_keys(void **st)
{
    (void)st;
    static const struct {
        const char *line, *msg;
    } bad[] = {
        {"element.Q.friction_factor = normal(1, 0.05)",
         "vary.element.Q.friction_factor: cannot be varied: the transmission has no element 'Q'"},
        {"clutch.friction_factor = normal(1, 0.05)",
         "vary.clutch.friction_factor: unknown transmission key"},
        {"element.C.friction_factor = uniform(0.01, 0.05)",
         "element.C.friction_factor: must be in [0.2, 5]"},
        {"element.C.between = discrete(1, 2)", "cannot be varied: element.C.between is the "
                                               "transmission's structure"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        char body[256];
        snprintf(body, sizeof body, "[study]\nmethod = lhs\nsamples = 4\n[vary]\n%s\n",
                 bad[i].line);
        const char *p = write_sc("vbad", "zf8hp.ini", body);
        sl_err e = {0};
        scenario *s = sc_load(p, NULL, 0, &e);
        if (!s) fail_msg("%s", e.msg);
        study *sd = study_load(s, &e);
        if (sd) fail_msg("%s: accepted", bad[i].line);
        char where[600];
        snprintf(where, sizeof where, "%s:6: ", p);
        if (strncmp(e.msg, where, strlen(where)) != 0 || !strstr(e.msg, bad[i].msg))
            fail_msg("%s: got '%s'", bad[i].line, e.msg);
        sc_free(&s);
    }
    /* an unknown shift metric gets a hint */
    const char *p = write_sc("mbad", "zf8hp.ini",
                             "[study]\nmethod = lhs\nsamples = 4\nmetrics = shift.2.lockup_eror_pct\n"
                             "[vary]\nvehicle.mass_kg = uniform(1800, 2000)\n");
    sl_err e = {0};
    scenario *s = sc_load(p, NULL, 0, &e);
    assert_non_null(s);
    assert_null(study_load(s, &e));
    if (!strstr(e.msg, "(did you mean shift.2.lockup_error_pct?)")) fail_msg("%s", e.msg);
    sc_free(&s);
}

static double metric_of(const study_summary *S, const char *name, int what)
{
    for (int m = 0; m < S->nmetrics; m++)
        if (strcmp(S->metric[m].name, name) == 0)
            return what == 0 ? S->metric[m].nominal : what == 1 ? S->metric[m].std
                                                                 : (double)S->metric[m].failed;
    fail_msg("no metric %s", name);
    return NAN;
}

/* zf8hp_robustness.ini, 8 samples, through the binary: every shift's
** metrics spread, the nominal case is the plain 8HP run, the report shows
** the per-shift spread table. */
static void test_study_zf8hp(void **st)
{
    (void)st;
    char out[400];
    snprintf(out, sizeof out, "%s/rob", tmp);
    int rc = tu_sh("%s report scenarios/transmissions/zf8hp_robustness.ini -o %s --quiet -j 2 "
                   "--set study.samples=8 --set study.trajectories=none --set limits.p_exceed_max=0.5 "
                   ">%s/rob.log 2>&1",
                   tu_tool(), out, tmp);
    if (rc != 0) {
        tu_sh("cat %s/rob.log", tmp);
        fail_msg("report exit %d", rc);
    }
    study_summary S;
    memset(&S, 0, sizeof S);
    sl_err e = {0};
    if (study_summary_load(out, &S, &e) != 0) fail_msg("%s", e.msg);
    assert_int_equal(S.ncases, 8);
    assert_int_equal(S.nok, 8);
    assert_int_equal(S.ninputs, 6);
    assert_int_equal(S.nmetrics, 4 * 7 + 2);
    /* the nominal case equals the plain run of zf8hp.ini */
    scenario *s = sc_load("scenarios/transmissions/zf8hp.ini", NULL, 0, &e);
    assert_non_null(s);
    trun_result *r = sl_calloc(1, sizeof *r);
    if (trun_case(s, &s->cases[0], NULL, r, NULL, NULL, &e) != 0) fail_msg("%s", e.msg);
    for (int k = 0; k < 7; k++) {
        char nm[64];
        snprintf(nm, sizeof nm, "shift.%d.torque_hole_pct", k + 1);
        double nom = metric_of(&S, nm, 0);
        if (!(fabs(nom - r->sh[k].torque_hole_pct) < 1e-6 * fabs(nom)))
            fail_msg("%s: nominal %.9g, plain run %.9g", nm, nom, r->sh[k].torque_hole_pct);
        /* friction scatter spreads the lock-up and the jerk of every shift */
        snprintf(nm, sizeof nm, "shift.%d.peak_jerk", k + 1);
        assert_true(metric_of(&S, nm, 1) > 0);
        snprintf(nm, sizeof nm, "shift.%d.lockup_error_pct", k + 1);
        assert_true(metric_of(&S, nm, 2) == 0);
    }
    /* the ledger closes in every case */
    for (int m = 0; m < S.nmetrics; m++)
        if (strcmp(S.metric[m].name, "energy.residual_pct") == 0) assert_true(S.metric[m].max < 0.5);
    free(r);
    sc_free(&s);
    study_summary_free(&S);
    char html[500];
    snprintf(html, sizeof html, "%s/index.html", out);
    assert_int_equal(tu_sh("grep -q 'Per-shift spread' %s", html), 0);
    assert_int_equal(tu_sh("grep -q '1: 1→2</td><td>power-on upshift, torque_first' %s", html), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_case_reaches_model),
        cmocka_unit_test(test_case_bad_keys),
        cmocka_unit_test(test_vary_bad_keys),
        cmocka_unit_test(test_study_zf8hp),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
