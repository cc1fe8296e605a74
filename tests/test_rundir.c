/*
** test_rundir.c -- the run-directory reader (src/rundir.c) against its
** writer (src/run.c): a real two-case run where one case fails (the solver
** gets a step budget it cannot meet), read back through rd_open,
** rd_trajectory, rd_metrics and rd_scenario; then malformed manifests, each
** named by manifest.json:LINE.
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

#include "run.h"
#include "rundir.h"

static char tmpdir[256];

static void put(const char *rel, const char *text)
{
    char *p = sl_path_join(tmpdir, rel);
    sl_err e = {0};
    char *d = sl_dirname(p);
    assert_int_equal(sl_mkdirs(d, &e), 0);
    free(d);
    assert_int_equal(sl_write_file_atomic(p, text, strlen(text), &e), 0);
    free(p);
}

static void test_reads_what_run_writes(void **st)
{
    (void)st;
    const char *ini = "[shift]\nstart = 3\nduration = 1\n[input]\nlaunch_s = 1\n"
                      "[sim]\nend = 6\noutput_dt = 0.01\n[case.good]\nshift.duration = 1\n"
                      "[case.bad]\nsim.max_steps = 20\n";
    sl_err e = {0};
    scenario *s = sc_load_mem("rd.ini", ini, strlen(ini), &e);
    assert_non_null(s);
    char *out = sl_path_join(tmpdir, "run");
    run_case_result res[2];
    memset(res, 0, sizeof res);
    run_opts o = {out, 1, 1, "shiftlab run rd.ini", 0};
    assert_int_equal(run_scenario(s, &o, res, &e), SL_EXIT_SOLVER); /* case bad fails */
    assert_int_equal(e.code, SL_EXIT_SOLVER);

    rundir r;
    if (rd_open(out, &r, &e) != 0) fail_msg("%s", e.msg);
    assert_int_equal(r.ncases, 2);
    int g = rd_find(&r, "good"), b = rd_find(&r, "bad");
    assert_true(g >= 0 && b >= 0);
    assert_true(r.cases[g].ok);
    assert_false(r.cases[b].ok);
    assert_int_equal(r.cases[b].exit_code, SL_EXIT_SOLVER);
    assert_non_null(strstr(r.cases[b].error, "sim.max_steps"));
    assert_int_equal(rd_first_ok(&r), g);
    assert_int_equal(rd_find(&r, "nope"), -1);
    assert_string_equal(r.command, "shiftlab run rd.ini");

    sl_table t;
    assert_int_equal(rd_trajectory(out, "good", &t, &e), 0);
    assert_true(sl_table_col(&t, "output_rad_s") >= 0);
    assert_int_equal((int)t.nrows, 601); /* 0..6 s at 10 ms */
    sl_table_free(&t);
    assert_int_equal(rd_trajectory(out, "bad", &t, &e), -1); /* a failed case has none */

    json *m = rd_metrics(out, "good", &e);
    assert_non_null(m);
    assert_string_equal(json_get_str(m, "case"), "good");
    double steps = 0;
    assert_int_equal(json_get_num(json_get(m, "solver"), "steps", &steps), 0);
    assert_true(steps > 0);
    json_free(&m);

    scenario *back = rd_scenario(out, &e);
    if (!back) fail_msg("%s", e.msg);
    assert_int_equal(back->ncases, 2);
    assert_true(fabs(back->cases[sc_find_case(back, "good")].P.gb.d_shift - 1) < 1e-12);
    sc_free(&back);
    rd_close(&r);
    rd_close(&r); /* twice is harmless */
    free(out);
    sc_free(&s);
}

/* A report's compact run: trajectory.csv.gz with the text a plain run writes,
** a case with an earlier case's parameters not run again (its manifest entry
** names that case's file), a stale plain CSV removed, and the reader finds
** every trajectory; a plain run into the same directory removes the .gz. A
** manifest "trajectory" outside cases/ID/trajectory.csv[.gz] is ignored. */
static void test_compact(void **st)
{
    (void)st;
    const char *ini = "[shift]\nstart = 3\nduration = 1\n[input]\nlaunch_s = 1\n"
                      "[sim]\nend = 6\noutput_dt = 0.01\n[case.a]\nshift.duration = 1\n"
                      "[case.b]\nshift.duration = 0.5\n[case.c]\nshift.duration = 1\n";
    sl_err e = {0};
    scenario *s = sc_load_mem("rc.ini", ini, strlen(ini), &e);
    assert_non_null(s);
    char *plain = sl_path_join(tmpdir, "plain"), *out = sl_path_join(tmpdir, "compact");
    run_case_result res[3];
    memset(res, 0, sizeof res);
    run_opts o = {plain, 2, 1, "shiftlab run rc.ini", 0};
    assert_int_equal(run_scenario(s, &o, res, &e), 0);
    assert_int_equal(res[2].dup_of, 0); /* a plain run runs every case */
    put("compact/cases/c/trajectory.csv", "time_s,x\n0,1\n"); /* stale */
    memset(res, 0, sizeof res);
    run_opts oc = {out, 2, 1, "shiftlab report rc.ini", 1};
    assert_int_equal(run_scenario(s, &oc, res, &e), 0);
    assert_int_equal(res[0].dup_of, 0);
    assert_int_equal(res[1].dup_of, 0);
    assert_int_equal(res[2].dup_of, 1); /* c has a's parameters */
    assert_true(res[2].ok);
    assert_int_equal(res[2].m.st.steps, res[0].m.st.steps);
    char *p = rd_trajectory_path(out, "c");
    assert_non_null(strstr(p, "/cases/a/trajectory.csv.gz"));
    free(p);
    char *stale = rd_case_file(out, "c", "trajectory.csv");
    assert_int_equal(access(stale, F_OK), -1);
    free(stale);
    for (int i = 0; i < 3; i++) {
        const char *id = s->cases[i].id;
        char *pp = rd_case_file(plain, id, "trajectory.csv");
        size_t n1 = 0, n2 = 0;
        char *t1 = sl_read_file(pp, 1u << 26, &n1, &e);
        char *cp = rd_trajectory_path(out, id);
        char *t2 = rd_read_text(cp, 1u << 26, &n2, &e);
        assert_non_null(t1);
        if (!t2) fail_msg("%s", e.msg);
        assert_int_equal(n1, n2);
        assert_memory_equal(t1, t2, n1);
        sl_table t;
        assert_int_equal(rd_trajectory(out, id, &t, &e), 0);
        assert_int_equal((int)t.nrows, 601);
        sl_table_free(&t);
        free(t1);
        free(t2);
        free(pp);
        free(cp);
        char *mp = rd_case_file(out, id, "metrics.json");
        assert_int_equal(access(mp, R_OK), 0);
        free(mp);
    }
    /* a text limit holds for the inflated size, a corrupt file is an error */
    char *gz = rd_case_file(out, "a", "trajectory.csv.gz");
    assert_null(rd_read_text(gz, 100, NULL, &e));
    assert_non_null(strstr(e.msg, "size limit"));
    put("bad/x.csv.gz", "\x1f\x8b\x08\x00 not really gzip");
    char *bad = sl_path_join(tmpdir, "bad/x.csv.gz");
    assert_null(rd_read_text(bad, 1000, NULL, &e));
    assert_int_equal(e.code, SL_EXIT_INPUT);
    free(bad);
    /* a plain run into the report's directory: plain CSVs again, no .gz left */
    memset(res, 0, sizeof res);
    run_opts op = {out, 1, 1, "shiftlab run rc.ini", 0};
    assert_int_equal(run_scenario(s, &op, res, &e), 0);
    assert_int_equal(access(gz, F_OK), -1);
    p = rd_trajectory_path(out, "c");
    assert_non_null(strstr(p, "/cases/c/trajectory.csv"));
    free(p);
    free(gz);
    /* a manifest may not point a trajectory outside the cases */
    put("m2/manifest.json", "{\"cases\": [{\"id\": \"a\", \"status\": \"ok\", "
                            "\"trajectory\": \"../../etc/passwd\"}]}");
    char *m2 = sl_path_join(tmpdir, "m2");
    p = rd_trajectory_path(m2, "a");
    assert_non_null(strstr(p, "m2/cases/a/trajectory.csv"));
    free(p);
    free(m2);
    free(plain);
    free(out);
    sc_free(&s);
}

static void expect_bad(const char *manifest, const char *want)
{
    put("m/manifest.json", manifest);
    char *dir = sl_path_join(tmpdir, "m");
    rundir r;
    sl_err e = {0};
    int rc = rd_open(dir, &r, &e);
    if (rc == 0 || e.code != SL_EXIT_INPUT || !strstr(e.msg, want))
        fail_msg("got rc %d '%s', want '%s'", rc, e.msg, want);
    assert_int_equal(r.ncases, 0);
    rd_close(&r);
    free(dir);
}

static void test_malformed(void **st)
{
    (void)st;
    expect_bad("{\"cases\": [\n{\"id\": \"a\"}]}", "manifest.json:2: case 'a': \"status\" must be");
    expect_bad("{\"cases\": [{\"id\": \"a\", \"status\": \"meh\"}]}", "\"status\" must be");
    expect_bad("{\"cases\": [{\"id\": \"../a\", \"status\": \"ok\"}]}", "missing or unsafe \"id\"");
    expect_bad("{\"cases\": [{\"id\": \"a\", \"status\": \"ok\"},\n {\"id\": \"a\", "
               "\"status\": \"ok\"}]}", "manifest.json:2: case 'a' listed twice");
    expect_bad("{\"tool\": \"shiftlab\"}", "no \"cases\" list");
    expect_bad("{\"cases\": [", "malformed JSON");
    rundir r;
    sl_err e = {0};
    char *nodir = sl_path_join(tmpdir, "none");
    assert_int_equal(rd_open(nodir, &r, &e), -1);
    assert_non_null(strstr(e.msg, "not a directory"));
    free(nodir);
}

static int setup(void **st)
{
    (void)st;
    snprintf(tmpdir, sizeof tmpdir, "/tmp/sl_rundir_XXXXXX");
    return mkdtemp(tmpdir) ? 0 : -1;
}

static int teardown(void **st)
{
    (void)st;
    char cmd[300];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", tmpdir);
    return system(cmd) == 0 ? 0 : -1;
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_reads_what_run_writes),
        cmocka_unit_test(test_malformed),
        cmocka_unit_test(test_compact),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
