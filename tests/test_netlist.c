/*
** test_netlist.c -- the bond-graph netlist: one parse error per class (each
** naming file:line with exit code 2), parameters from the caller and the
** netlist's defaults, expressions and output columns, a netlist-model case
** written by netrun_case, and the equivalence of
** scenarios/models/double_planetary.bg with the built-in gearbox builder.
*/
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "csv.h"
#include "netrun.h"
#include "run.h"

static const char GOOD[] =
    "# two inertias and a spring, driven by a step torque\n"
    "param J = 2\n"
    "signal T = step height=${T0} start=0.1\n"
    "Se src sig=T\n"
    "1 w1\n"
    "I J1 ${J}/2 w0=1      # 1 kg*m^2\n"
    "0 n\n"
    "C K 100*${J}\n"
    "1 w2\n"
    "I J2 ${J}\n"
    "R d 0.5 hint=effort\n"
    "bond src -> w1 -> J1\n"
    "bond w1->n->w2\n"
    "bond n -> K\n"
    "bond w2 -> J2\n"
    "bond w2 -> d\n"
    "out w1 = flow(J1)\n"
    "out w_rel = flow(J2) - flow J1\n"
    "out twist = 2 * phi(J1) - 2*phi(J2) + 1e-3\n";

static const char *lookup(void *ctx, const char *name)
{
    (void)ctx;
    if (!strcmp(name, "T0")) return "3";
    if (!strcmp(name, "J")) return "4"; /* overrides the netlist's default 2 */
    return NULL;
}

static void test_good(void **st)
{
    (void)st;
    sl_err e = {0};
    nl_model *m = nl_parse(GOOD, strlen(GOOD), "good.bg", lookup, NULL, &e);
    if (!m) fail_msg("%s", e.msg);
    bg_graph *g = nl_graph(m);
    assert_int_equal(bg_node_count(g), 8);
    assert_int_equal(bg_bond_count(g), 7);
    assert_true(bg_node_value(g, bg_find(g, "J1")) == 2);
    assert_true(bg_node_value(g, bg_find(g, "K")) == 400);
    assert_int_equal(nl_nout(m), 3);
    assert_string_equal(nl_out_name(m, 1), "w_rel");
    assert_int_equal(nl_nquad(m), 2);
    assert_int_equal(nl_ninputs(m), 1);
    double br[8];
    assert_int_equal(nl_breaks(m, 0, 1, br, 8), 1);
    assert_true(fabs(br[0] - 0.1) < 1e-15);
    double x[8], row[3], q[2] = {0.5, 0.25};
    bg_initial_state(nl_prog(m), x);
    nl_sample(m, 0, x, q, row);
    assert_true(fabs(row[0] - 1) < 1e-12);
    assert_true(fabs(row[1] + 1) < 1e-12);
    assert_true(fabs(row[2] - (2 * 0.5 - 2 * 0.25 + 1e-3)) < 1e-12);
    nl_free(&m);
    assert_null(m);
}

/* Parses text and expects a failure whose message contains want. */
static void expect_error(const char *text, const char *want)
{
    sl_err e = {0};
    nl_model *m = nl_parse(text, strlen(text), "bad.bg", NULL, NULL, &e);
    if (m) {
        nl_free(&m);
        fail_msg("accepted, expected an error containing '%s'", want);
    }
    assert_int_equal(e.code, SL_EXIT_INPUT);
    if (!strstr(e.msg, want)) fail_msg("message '%s' lacks '%s'", e.msg, want);
    print_message("  %s\n", e.msg);
}

static void test_errors(void **st)
{
    (void)st;
    expect_error("I J 1\n1 w\nbond w -> J\nbond w -> X\n", "bad.bg:4: bond: unknown element 'X'");
    expect_error("I J 1\n1 w\nbond w -> J\nQ q 1\n", "bad.bg:4: unknown element type");
    expect_error("I J 1\n1 w\nbond w -> J\nbond w ->\n", "bad.bg:4: dangling bond");
    expect_error("I J 1\n1 w\nbond w -> J\nI J2 1\n", "bad.bg:4: dangling bond: I J2 has 0");
    expect_error("I J 1\n1 w\nbond w -> J\nbond w -> w\n", "bad.bg:4: bond to itself");
    expect_error("I J 1\n1 w\nbond w -> J\nC J 5\n",
                 "bad.bg:4: duplicate name 'J' (first defined at line 1)");
    expect_error("I J ${J0}\n1 w\nbond w -> J\n", "bad.bg:1: parameter 'J0' missing");
    expect_error("I J 1\n1 w\nbond w -> J\nout a = flow(Z)\n", "bad.bg:4: out a: unknown element 'Z'");
    expect_error("I J 1\n1 w\nbond w -> J\nR r law=nolaw\n", "bad.bg:4: R r: unknown law");
    expect_error("signal s = wobble 1\n", "bad.bg:1: signal s: unknown signal type");
    expect_error("I J -1\n", "bad.bg:1: J: I value must be > 0");
    expect_error("param a = ${b}\nparam b = ${a}\nI J ${a}\n", "nest too deep");
}

static void test_netrun_case(void **st)
{
    (void)st;
    sl_err e = {0};
    char dir[] = "/tmp/shiftlab_nlXXXXXX";
    assert_non_null(mkdtemp(dir));
    char *bg = sl_aprintf("%s/m.bg", dir), *ini = sl_aprintf("%s/m.ini", dir);
    FILE *fp = fopen(bg, "w");
    assert_non_null(fp);
    fputs(GOOD, fp);
    fputs("param T0 = 1\n", fp);
    fclose(fp);
    fp = fopen(ini, "w");
    assert_non_null(fp);
    fputs("[model]\nnetlist = m.bg\n[sim]\nend = 0.5\noutput_dt = 0.01\n"
          "[input]\nlaunch_s = 0.01\nspeed_rad_s = 1\n[shift]\nstart = 0.05\nduration = 0.05\n",
          fp);
    fclose(fp);
    scenario *s = sc_load(ini, NULL, 0, &e);
    if (!s) fail_msg("%s", e.msg);
    char *np = netrun_netlist_path(s);
    assert_string_equal(np, bg);
    char *cd = sl_aprintf("%s/cases/baseline", dir);
    if (netrun_case(s, &s->cases[0], NULL, cd, &e) != 0) fail_msg("%s", e.msg);
    char *tp = sl_aprintf("%s/trajectory.csv", cd);
    sl_table T = {0};
    if (sl_table_read(tp, &T, &e) != 0) fail_msg("%s", e.msg);
    assert_int_equal(T.ncols, 4);
    assert_string_equal(T.names[0], "time_s");
    assert_string_equal(T.names[2], "w_rel");
    assert_int_equal((int)T.nrows, 51);
    sl_table_free(&T);
    char *mp = sl_aprintf("%s/metrics.json", cd);
    size_t len;
    char *js = sl_read_file(mp, 1 << 20, &len, &e);
    assert_non_null(js);
    assert_non_null(strstr(js, "\"case\": \"baseline\""));
    assert_non_null(strstr(js, "\"solver\": {"));
    free(js);
    char *cmd = sl_aprintf("rm -rf '%s'", dir);
    if (system(cmd) != 0) print_message("could not remove %s\n", dir);
    free(cmd);
    free(mp);
    free(tp);
    free(cd);
    free(np);
    free(bg);
    free(ini);
    sc_free(&s);
}

/* ---- builder/netlist equivalence ------------------------------------------ */

typedef struct series {
    double *t, *v;
    long n, cap;
    int col;
} series;

static void push(series *S, double t, double v)
{
    if (S->n == S->cap) {
        S->cap = S->cap ? 2 * S->cap : 4096;
        S->t = sl_reallocarray(S->t, (size_t)S->cap, sizeof(double));
        S->v = sl_reallocarray(S->v, (size_t)S->cap, sizeof(double));
    }
    S->t[S->n] = t;
    S->v[S->n] = v;
    S->n++;
}

static void gb_row(void *ctx, const double *row)
{
    push(ctx, row[GB_T], row[GB_OUT]);
}

static void nl_row(void *ctx, double t, const double *row)
{
    series *S = ctx;
    push(S, t, row[S->col]);
}

static void test_gearbox_equivalence(void **st)
{
    (void)st;
    sl_err e = {0};
    scenario *s = sc_load("scenarios/models/double_planetary.ini", NULL, 0, &e);
    if (!s) fail_msg("%s", e.msg);
    const sc_case *c = &s->cases[0];
    series A = {0}, B = {0};
    run_metrics rm;
    if (run_case_mem(c, &rm, gb_row, &A, &e) != 0) fail_msg("builder: %s", e.msg);
    char *np = netrun_netlist_path(s);
    nl_model *m = netrun_load(s, np, &e);
    if (!m) fail_msg("%s", e.msg);
    B.col = -1;
    for (int j = 0; j < nl_nout(m); j++)
        if (!strcmp(nl_out_name(m, j), "output_rad_s")) B.col = j;
    assert_true(B.col >= 0);
    assert_int_equal(bg_nstates(nl_prog(m)), rm.nstates);
    sim_stats ss;
    if (netrun_sim(m, &c->P.sim, 0, nl_row, &B, NULL, &ss, &e) != 0) fail_msg("%s", e.msg);
    assert_int_equal(A.n, B.n);
    double vmax = 0, dmax = 0;
    for (long i = 0; i < A.n; i++) {
        assert_true(fabs(A.t[i] - B.t[i]) < 1e-12);
        if (fabs(A.v[i]) > vmax) vmax = fabs(A.v[i]);
    }
    for (long i = 0; i < A.n; i++) {
        double d = fabs(A.v[i] - B.v[i]) / vmax;
        if (d > dmax) dmax = d;
    }
    print_message("gearbox: builder vs netlist output speed: %ld rows, max difference %.3e of "
                  "max |w_out| = %.4g rad/s\n", A.n, dmax, vmax);
    assert_true(dmax <= 1e-6);
    free(A.t);
    free(A.v);
    free(B.t);
    free(B.v);
    free(np);
    nl_free(&m);
    sc_free(&s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_good),
        cmocka_unit_test(test_errors),
        cmocka_unit_test(test_netrun_case),
        cmocka_unit_test(test_gearbox_equivalence),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
