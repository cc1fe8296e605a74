/*
** test_compare.c -- `shiftlab compare`: curves by tube, metrics, figures, the
** diff report and the exit codes.
**
** Physical picture: a transmission engineer raises every damping by 5 % and
** asks CI which curves moved. The real runs come from the built tool
** ($SHIFTLAB, else ./shiftlab) on tests/data/short.ini (upshift at 10 s over
** 1 s, 13 s, 2 ms output): two identical runs must compare equal (exit 0), the
** damping change must be caught on the output speed (exit 1) and shown in a
** diff report. Synthetic run directories (a damped oscillation like the output
** speed after a shift) check what the tool cannot produce on demand: other time
** grids, truncated files, missing cases, moved or re-rendered figures.
*/
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <cairo.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "cli.h"
#include "compare.h"
#include "imgdiff.h"
#include "plot.h"

static char g_root[256];

static char *tpath(const char *rel)
{
    return sl_aprintf("%s/%s", g_root, rel);
}

static void put_file(const char *dir, const char *rel, const char *text)
{
    char *p = sl_aprintf("%s/%s", dir, rel);
    char *d = sl_dirname(p);
    sl_err e;
    assert_int_equal(sl_mkdirs(d, &e), 0);
    assert_int_equal(sl_write_file_atomic(p, text, strlen(text), &e), 0);
    free(d);
    free(p);
}

/* y(t): launch to 300, then a damped oscillation around 314 after t = 2, like
** the output speed after an upshift. amp scales the oscillation. */
static double curve(double t, double amp)
{
    double y = 314 * (1 - exp(-2 * t));
    if (t > 2) y += amp * 20 * exp(-(t - 2)) * sin(2 * M_PI * 1.5 * (t - 2));
    return y;
}

/* A trajectory CSV with time_s, speed_rad_s, torque_Nm, clutch_mode on a grid
** of step dt up to t_end. */
static char *make_csv(double dt, double t_end, double amp)
{
    sl_buf b = {0};
    sl_buf_puts(&b, "time_s,speed_rad_s,torque_Nm,clutch_mode\n");
    size_t n = (size_t)floor(t_end / dt + 1e-9);
    for (size_t i = 0; i <= n; i++) {
        double t = (double)i * dt;
        if (t > t_end) t = t_end;
        sl_buf_printf(&b, "%.9g,%.9g,%.9g,%d\n", t, curve(t, amp), 50 + 10 * sin(t),
                      t >= 2.5 ? 1 : 0);
    }
    if (n * dt < t_end - 1e-12)
        sl_buf_printf(&b, "%.9g,%.9g,%.9g,%d\n", t_end, curve(t_end, amp), 50 + 10 * sin(t_end),
                      1);
    return b.data;
}

static const char *METRICS_FMT =
    "{\n  \"case\": \"%s\",\n  \"steady_high\": {\"output\": %.10g, \"sun\": 628},\n"
    "  \"overshoot_pct\": %.10g,\n  \"settling_time_s\": null,\n"
    "  \"solver\": {\"steps\": %d, \"wall_ms\": %.3f}\n}\n";

/* A synthetic run directory dir with the given cases (comma-free ids). */
static void make_run(const char *dir, const char **ids, int n, double dt, double amp,
                     double overshoot)
{
    sl_buf m = {0};
    sl_buf_puts(&m, "{\n  \"tool\": \"shiftlab\",\n  \"cases\": [\n");
    for (int i = 0; i < n; i++) {
        sl_buf_printf(&m, "    {\"id\": \"%s\", \"status\": \"ok\", \"files\": []}%s\n", ids[i],
                      i + 1 < n ? "," : "");
        char *rel = sl_aprintf("cases/%s/trajectory.csv", ids[i]);
        char *csv = make_csv(dt, 6, amp);
        put_file(dir, rel, csv);
        free(rel);
        free(csv);
        rel = sl_aprintf("cases/%s/metrics.json", ids[i]);
        char *js = sl_aprintf(METRICS_FMT, ids[i], curve(6, amp), overshoot, 100 + (int)(dt * 1e4),
                              dt * 1e3);
        put_file(dir, rel, js);
        free(rel);
        free(js);
    }
    sl_buf_puts(&m, "  ]\n}\n");
    put_file(dir, "manifest.json", m.data);
    sl_buf_free(&m);
}

static const cmp_signal *find_signal(const cmp_result *r, const char *case_id, const char *name)
{
    for (size_t i = 0; i < r->nsignals; i++)
        if (strcmp(r->signals[i].case_id, case_id) == 0 && strcmp(r->signals[i].name, name) == 0)
            return &r->signals[i];
    return NULL;
}

static const cmp_metric *find_metric(const cmp_result *r, const char *key)
{
    for (size_t i = 0; i < r->nmetrics; i++)
        if (strcmp(r->metrics[i].key, key) == 0) return &r->metrics[i];
    return NULL;
}

static int cli2(const char *a, const char *b, const char *out, const char **tols, int ntols)
{
    return cli_compare_dirs(a, b, out, tols, ntols, 1);
}

static char *slurp(const char *path)
{
    sl_err e;
    return sl_read_file(path, 64u << 20, NULL, &e);
}

/* {========================= real runs of the tool ========================= */

static const char *tool(void)
{
    const char *s = getenv("SHIFTLAB");
    if (!s || !*s) s = "./shiftlab";
    return access(s, X_OK) == 0 ? s : NULL;
}

static int run_tool(const char *scenario, const char *out, const char *set)
{
    const char *bin = tool();
    if (!bin) return -1;
    char *cmd = sl_aprintf("'%s' run '%s' -o '%s' --quiet %s%s >/dev/null", bin, scenario, out,
                           set ? "--set " : "", set ? set : "");
    int rc = system(cmd);
    free(cmd);
    return rc;
}

static void test_identical_runs(void **state)
{
    if (!tool()) fail_msg("no shiftlab binary ($SHIFTLAB or ./shiftlab): make test builds it");
    char *a = tpath("run_a"), *b = tpath("run_b"), *d = tpath("diff_same");
    assert_int_equal(run_tool("tests/data/short.ini", a, NULL), 0);
    assert_int_equal(run_tool("tests/data/short.ini", b, NULL), 0);
    assert_int_equal(cli2(a, b, d, NULL, 0), SL_EXIT_OK);

    cmp_result r;
    sl_err e;
    assert_int_equal(cmp_run(a, b, NULL, &r, &e), 0);
    assert_int_equal(r.ndiff, 0);
    assert_true(r.nsignals >= 11);
    assert_true(r.nmetrics >= 10);
    for (size_t i = 0; i < r.nsignals; i++) assert_true(r.signals[i].moved == 0);
    assert_null(find_metric(&r, "solver.wall_ms")); /* not physics */
    assert_null(find_metric(&r, "solver.steps"));
    assert_non_null(find_metric(&r, "steady_high.output"));
    sl_buf h = {0};
    assert_int_equal(cmp_summary_html(&r, "diff", &h), 0);
    assert_non_null(strstr(h.data, "within tolerance"));
    sl_buf_free(&h);
    cmp_result_free(&r);
    char *idx = sl_aprintf("%s/index.html", d);
    char *html = slurp(idx);
    assert_non_null(html);
    assert_non_null(strstr(html, "within tolerance"));
    free(html);
    free(idx);
    free(a);
    free(b);
    free(d);
}

static void test_damping_moves_output(void **state)
{
    if (!tool()) fail_msg("no shiftlab binary ($SHIFTLAB or ./shiftlab): make test builds it");
    char *a = tpath("run_a"), *c = tpath("run_damp"), *d = tpath("diff_damp");
    if (access(a, F_OK) != 0) assert_int_equal(run_tool("tests/data/short.ini", a, NULL), 0);
    assert_int_equal(run_tool("tests/data/short.ini", c, "scale.damping=1.05"), 0);
    assert_int_equal(cli2(a, c, d, NULL, 0), SL_EXIT_DIFF);

    cmp_opts o;
    cmp_opts_init(&o);
    o.diff_dir = d;
    o.quiet = 1;
    cmp_result r;
    sl_err e;
    assert_int_equal(cmp_run(a, c, &o, &r, &e), 0);
    assert_true(r.ndiff > 0);
    const cmp_signal *s = find_signal(&r, "baseline", "output_rad_s");
    assert_non_null(s);
    assert_int_equal(s->status, CMP_FAIL);
    assert_true(s->moved > 0);
    assert_true(s->worst_t > 10); /* after the shift */
    print_message("damping x1.05: output_rad_s moved %.3g h (h = %.3g rad/s, max |d| %.3g rad/s "
                  "at t = %.3f s)\n",
                  s->moved, s->half_width, s->max_dev, s->worst_t);
    for (size_t i = 0; i < r.nsignals && r.signals[i].status == CMP_FAIL; i++)
        print_message("  %-24s moved %7.3g h  max|d| %.4g at %.3f s\n", r.signals[i].name,
                      r.signals[i].moved, r.signals[i].max_dev, r.signals[i].worst_t);
    /* the input speed is prescribed: it must not move */
    const cmp_signal *in = find_signal(&r, "baseline", "input_rad_s");
    assert_non_null(in);
    assert_int_equal(in->status, CMP_PASS);
    /* worst first */
    for (size_t i = 1; i < r.nsignals; i++)
        if (r.signals[i].status == CMP_FAIL) assert_true(r.signals[i - 1].moved >= r.signals[i].moved || r.signals[i - 1].exact || r.signals[i].exact);

    /* the report shows it, with an overlay plot that exists */
    assert_non_null(r.report);
    char *html = slurp(r.report);
    assert_non_null(html);
    assert_non_null(strstr(html, "output_rad_s"));
    assert_non_null(strstr(html, "curves/baseline--output_rad_s.png"));
    assert_null(strstr(html, "<script"));
    free(html);
    assert_non_null(s->plot);
    char *png = sl_aprintf("%s/%s", d, s->plot);
    img_rgba im;
    assert_int_equal(img_load_png(png, &im, &e), 0);
    assert_true(im.w > 500);
    img_free(&im);
    free(png);

    sl_buf h = {0};
    cmp_summary_html(&r, "diff", &h);
    assert_non_null(strstr(h.data, "output_rad_s"));
    assert_non_null(strstr(h.data, "diff/index.html"));
    sl_buf_free(&h);
    cmp_result_free(&r);

    /* a per-signal tolerance loosens it: --tol and compare.ini */
    const char *tols[] = {"output_rad_s=0.01"};
    cmp_opts_init(&o);
    o.tols = tols;
    o.ntols = 1;
    assert_int_equal(cmp_run(a, c, &o, &r, &e), 0);
    assert_int_equal(find_signal(&r, "baseline", "output_rad_s")->status, CMP_PASS);
    assert_true(r.ndiff > 0); /* the others still moved */
    cmp_result_free(&r);
    free(a);
    free(c);
    free(d);
}

/* A fresh run of tests/data/golden.ini against tests/golden/run/ (made by
** scripts/golden.sh, `make golden`). */
static void test_golden(void **state)
{
    if (access("tests/golden/run/manifest.json", F_OK) != 0)
        fail_msg("tests/golden/run is missing (it is in git; `make golden` regenerates it)");
    if (!tool()) fail_msg("no shiftlab binary ($SHIFTLAB or ./shiftlab): make test builds it");
    char *a = tpath("golden_now"), *d = tpath("diff_golden");
    assert_int_equal(run_tool("tests/data/golden.ini", a, NULL), 0);
    cmp_opts o;
    cmp_opts_init(&o);
    o.diff_dir = d;
    o.quiet = 1;
    cmp_result r;
    sl_err e;
    int rc = cmp_run("tests/golden/run", a, &o, &r, &e);
    if (rc != 0) print_message("%s\n", e.msg);
    assert_int_equal(rc, 0);
    if (r.ndiff) {
        cmp_print_summary(&r, stderr, 0);
        print_message("golden differs: see %s (regenerate with `make golden` if intended)\n",
                      r.report ? r.report : d);
    }
    assert_int_equal(r.ndiff, 0);
    cmp_result_free(&r);
    free(a);
    free(d);
}

/* }========================================================================= */

/* {========================= synthetic directories ========================= */

static const char *ONE[] = {"baseline"};

static void test_time_grids(void **state)
{
    char *a = tpath("grid_a"), *b = tpath("grid_b"), *c = tpath("grid_moved");
    make_run(a, ONE, 1, 0.002, 1.0, 5.0);
    make_run(b, ONE, 1, 0.0037, 1.0, 5.0); /* another grid, not aligned */
    make_run(c, ONE, 1, 0.0037, 1.03, 5.0);
    cmp_result r;
    sl_err e;
    assert_int_equal(cmp_run(a, b, NULL, &r, &e), 0);
    const cmp_signal *s = find_signal(&r, "baseline", "speed_rad_s");
    assert_non_null(s);
    print_message("other grid: speed moved %g, max |d| %.3g (h %.3g)\n", s->moved, s->max_dev,
                  s->half_width);
    assert_int_equal(s->status, CMP_PASS);
    assert_int_equal(find_signal(&r, "baseline", "clutch_mode")->status, CMP_PASS);
    assert_int_equal(find_signal(&r, "baseline", "torque_Nm")->status, CMP_PASS);
    if (r.ndiff) cmp_print_summary(&r, stderr, 1);
    assert_int_equal(r.ndiff, 0);
    cmp_result_free(&r);
    /* and the reverse direction */
    assert_int_equal(cmp_run(b, a, NULL, &r, &e), 0);
    assert_int_equal(r.ndiff, 0);
    cmp_result_free(&r);

    /* 3 % more oscillation (0.6 rad/s of a 330 rad/s range) is caught */
    assert_int_equal(cmp_run(a, c, NULL, &r, &e), 0);
    s = find_signal(&r, "baseline", "speed_rad_s");
    assert_int_equal(s->status, CMP_FAIL);
    assert_true(s->moved > 1);
    assert_true(s->worst_t > 2 && s->worst_t < 3.5);
    assert_int_equal(find_signal(&r, "baseline", "torque_Nm")->status, CMP_PASS);
    cmp_result_free(&r);
    free(a);
    free(b);
    free(c);
}

/* A mode flag switching one sample later passes (time window); switching
** 0.1 s later fails. Two bare CSV files are compared as one case. */
static void test_mode_flag_and_csv_pair(void **state)
{
    char *pa = tpath("pair_a.csv"), *pb = tpath("pair_b.csv"), *pc = tpath("pair_c.csv");
    sl_buf a = {0}, b = {0}, c = {0};
    const char *hdr = "time,owc_mode,w\n";
    sl_buf_puts(&a, hdr);
    sl_buf_puts(&b, hdr);
    sl_buf_puts(&c, hdr);
    for (int i = 0; i <= 10000; i++) {
        double t = i * 1e-3;
        sl_buf_printf(&a, "%g,%d,%g\n", t, t >= 5.0 ? 1 : 0, sin(t));
        sl_buf_printf(&b, "%g,%d,%g\n", t, t >= 5.0005 ? 1 : 0, sin(t));
        sl_buf_printf(&c, "%g,%d,%g\n", t, t >= 5.1 ? 1 : 0, sin(t));
    }
    sl_err e;
    assert_int_equal(sl_write_file_atomic(pa, a.data, a.len, &e), 0);
    assert_int_equal(sl_write_file_atomic(pb, b.data, b.len, &e), 0);
    assert_int_equal(sl_write_file_atomic(pc, c.data, c.len, &e), 0);
    cmp_result r;
    assert_int_equal(cmp_run(pa, pb, NULL, &r, &e), 0);
    assert_int_equal(r.ndiff, 0);
    const cmp_signal *s = find_signal(&r, "csv", "owc_mode");
    assert_non_null(s);
    assert_true(s->exact);
    cmp_result_free(&r);
    assert_int_equal(cmp_run(pa, pc, NULL, &r, &e), 0);
    s = find_signal(&r, "csv", "owc_mode");
    assert_int_equal(s->status, CMP_FAIL);
    assert_true(s->worst_t >= 5.0 && s->worst_t < 5.1);
    assert_int_equal(find_signal(&r, "csv", "w")->status, CMP_PASS);
    cmp_result_free(&r);
    /* "ignore" and a looser time window */
    const char *tols[] = {"owc_mode=ignore"};
    assert_int_equal(cli2(pa, pc, NULL, tols, 1), SL_EXIT_OK);
    const char *tols2[] = {"time=0.02"}; /* 0.2 s of a 10 s run */
    assert_int_equal(cli2(pa, pc, NULL, tols2, 1), SL_EXIT_OK);
    const char *bad[] = {"w=lots"};
    assert_int_equal(cli2(pa, pc, NULL, bad, 1), SL_EXIT_INPUT);
    sl_buf_free(&a);
    sl_buf_free(&b);
    sl_buf_free(&c);
    free(pa);
    free(pb);
    free(pc);
}

static void test_truncated_csv(void **state)
{
    char *a = tpath("trunc_a"), *b = tpath("trunc_b");
    make_run(a, ONE, 1, 0.01, 1.0, 5.0);
    make_run(b, ONE, 1, 0.01, 1.0, 5.0);
    /* cut the candidate's trajectory in the middle of a row */
    char *p = sl_aprintf("%s/cases/baseline/trajectory.csv", b);
    char *text = slurp(p);
    size_t n = strlen(text);
    sl_err e;
    assert_int_equal(sl_write_file_atomic(p, text, n / 2 + 3, &e), 0);
    cmp_result r;
    assert_int_equal(cmp_run(a, b, NULL, &r, &e), -1);
    assert_int_equal(e.code, SL_EXIT_INPUT);
    print_message("truncated: %s\n", e.msg);
    assert_non_null(strstr(e.msg, p));
    cmp_result_free(&r);
    assert_int_equal(cli2(a, b, NULL, NULL, 0), SL_EXIT_INPUT);

    /* a missing trajectory, a malformed metrics.json, a missing manifest */
    assert_int_equal(unlink(p), 0);
    assert_int_equal(cmp_run(a, b, NULL, &r, &e), -1);
    assert_non_null(strstr(e.msg, "trajectory.csv"));
    cmp_result_free(&r);
    char *csv = make_csv(0.01, 6, 1.0);
    put_file(b, "cases/baseline/trajectory.csv", csv);
    free(csv);
    put_file(b, "cases/baseline/metrics.json", "{\"case\": \"baseline\", \"x\": [1, 2,");
    assert_int_equal(cmp_run(a, b, NULL, &r, &e), -1);
    assert_non_null(strstr(e.msg, "metrics.json:1"));
    cmp_result_free(&r);
    char *nodir = tpath("does_not_exist");
    assert_int_equal(cli2(a, nodir, NULL, NULL, 0), SL_EXIT_INPUT);
    char *m = sl_aprintf("%s/manifest.json", b);
    unlink(m);
    assert_int_equal(cmp_run(a, b, NULL, &r, &e), -1);
    assert_non_null(strstr(e.msg, "manifest.json"));
    cmp_result_free(&r);
    /* one directory only: the command table's argument-count error */
    if (tool()) {
        char *cmd = sl_aprintf("'%s' compare '%s' 2>/dev/null", tool(), a);
        int st = system(cmd);
        assert_true(WIFEXITED(st) && WEXITSTATUS(st) == SL_EXIT_INPUT);
        free(cmd);
    }
    free(m);
    free(nodir);
    free(text);
    free(p);
    free(a);
    free(b);
}

/* Arbitrary bytes in metrics.json never crash the reader: each mutation is
** either a malformed-input error naming the file or a completed comparison. */
static void test_json_robust(void **state)
{
    char *a = tpath("json_a"), *b = tpath("json_b");
    make_run(a, ONE, 1, 0.05, 1.0, 5.0);
    make_run(b, ONE, 1, 0.05, 1.0, 5.0);
    char *p = sl_aprintf("%s/cases/baseline/metrics.json", b);
    char *orig = slurp(p);
    size_t n = strlen(orig);
    const char *odd[] = {"", "{", "[", "{\"a\":}", "{\"a\":1,}", "{\"a\":\"\\u12\"}", "nul",
                         "{\"a\":01}", "{\"a\":1e}", "{\"a\":\"\x01\"}", "\"s\"", "{} x",
                         "{\"a\":-inf,\"b\":nan,\"c\":\"\\ud83d\\ude00\"}"};
    sl_err e;
    cmp_result r;
    int errors = 0;
    for (size_t i = 0; i < sizeof odd / sizeof *odd; i++) {
        put_file(b, "cases/baseline/metrics.json", odd[i]);
        int rc = cmp_run(a, b, NULL, &r, &e);
        if (rc != 0) {
            errors++;
            assert_int_equal(e.code, SL_EXIT_INPUT);
            assert_non_null(strstr(e.msg, "metrics.json"));
        }
        cmp_result_free(&r);
    }
    assert_true(errors >= 11); /* all but the last (lenient non-finite words) */
    unsigned seed = 12345;
    char *buf = sl_malloc(n + 1);
    for (int k = 0; k < 300; k++) {
        memcpy(buf, orig, n + 1);
        for (int j = 0; j < 3; j++) {
            seed = seed * 1103515245u + 12345u;
            buf[(seed >> 8) % n] = (char)(seed >> 20);
        }
        size_t len = (seed >> 4) % 7 == 0 ? (seed >> 9) % n : n;
        assert_int_equal(sl_write_file_atomic(p, buf, len, &e), 0);
        int rc = cmp_run(a, b, NULL, &r, &e);
        if (rc != 0) assert_int_equal(e.code, SL_EXIT_INPUT);
        cmp_result_free(&r);
    }
    /* deep nesting is an error, not a stack overflow */
    sl_buf deep = {0};
    for (int i = 0; i < 100000; i++) sl_buf_puts(&deep, "[");
    assert_int_equal(sl_write_file_atomic(p, deep.data, deep.len, &e), 0);
    assert_int_equal(cmp_run(a, b, NULL, &r, &e), -1);
    assert_non_null(strstr(e.msg, "nested too deeply"));
    cmp_result_free(&r);
    sl_buf_free(&deep);
    free(buf);
    free(orig);
    free(p);
    free(a);
    free(b);
}

static void test_missing_case_and_metrics(void **state)
{
    char *a = tpath("cases_a"), *b = tpath("cases_b"), *d = tpath("diff_cases");
    const char *two[] = {"dur_0p5", "dur_1"};
    const char *other[] = {"dur_1", "dur_2"};
    make_run(a, two, 2, 0.01, 1.0, 5.0);
    make_run(b, other, 2, 0.01, 1.0, 5.2); /* overshoot +4 %: a metric moved */
    cmp_opts o;
    cmp_opts_init(&o);
    o.diff_dir = d;
    o.quiet = 1;
    cmp_result r;
    sl_err e;
    assert_int_equal(cmp_run(a, b, &o, &r, &e), 0);
    int missing = 0, added = 0;
    for (size_t i = 0; i < r.ncases; i++) {
        if (strcmp(r.cases[i].id, "dur_0p5") == 0) missing = r.cases[i].status == CMP_ONLY_BASE;
        if (strcmp(r.cases[i].id, "dur_2") == 0) added = r.cases[i].status == CMP_ONLY_NEW;
    }
    assert_true(missing);
    assert_true(added);
    const cmp_metric *m = find_metric(&r, "overshoot_pct");
    assert_non_null(m);
    assert_int_equal(m->status, CMP_FAIL);
    assert_true(fabs(m->delta - 0.2) < 1e-9);
    assert_true(fabs(m->rel_delta - 0.04) < 1e-9);
    const cmp_metric *st = find_metric(&r, "settling_time_s"); /* null == null */
    assert_non_null(st);
    assert_int_equal(st->status, CMP_PASS);
    assert_int_equal(find_metric(&r, "steady_high.output")->status, CMP_PASS);
    assert_null(find_metric(&r, "solver.steps"));
    assert_int_equal(r.ndiff, 2); /* the missing case and the metric */
    char *html = slurp(r.report);
    assert_non_null(strstr(html, "dur_0p5"));
    assert_non_null(strstr(html, "missing in the candidate"));
    assert_non_null(strstr(html, "overshoot_pct"));
    free(html);
    cmp_result_free(&r);
    assert_int_equal(cli2(a, b, d, NULL, 0), SL_EXIT_DIFF);
    /* the metric's own tolerance in compare.ini of the baseline */
    put_file(a, "compare.ini", "; tolerances of this golden\n[compare]\novershoot_pct = 0.05\n");
    const char *tols[] = {"dur_*=0"}; /* matches no signal or metric name */
    assert_int_equal(cmp_run(a, b, NULL, &r, &e), 0);
    assert_int_equal(find_metric(&r, "overshoot_pct")->status, CMP_PASS);
    assert_int_equal(r.ndiff, 1);
    cmp_result_free(&r);
    /* a --tol that matches nothing is a typo: bad input, never ignored (issue 13) */
    assert_int_equal(cli2(a, b, NULL, tols, 1), SL_EXIT_INPUT);
    /* a compare.ini rule that matches nothing is kept (a shared file may name
    ** other runs' signals) but said on stderr with its file and line; the missing
    ** case still makes the directories differ (exit 1) */
    if (tool()) {
        put_file(a, "compare.ini", "[compare]\novershoot_pct = 0.05\nno_such_signal = 1\n");
        char *log = sl_aprintf("%s/compare.stderr", d);
        char *cmd = sl_aprintf("'%s' compare '%s' '%s' -o '%s' 2>'%s' >/dev/null", tool(), a, b,
                               d, log);
        int xs = system(cmd);
        assert_true(WIFEXITED(xs) && WEXITSTATUS(xs) == SL_EXIT_DIFF);
        char *txt = slurp(log);
        assert_non_null(txt);
        assert_non_null(strstr(txt, "compare.ini:3: tolerance no_such_signal matches nothing"));
        assert_null(strstr(txt, "tolerance overshoot_pct"));
        free(txt);
        free(cmd);
        free(log);
    }
    put_file(a, "compare.ini", "[compare]\novershoot_pct 0.05\n");
    assert_int_equal(cmp_run(a, b, NULL, &r, &e), -1);
    assert_non_null(strstr(e.msg, "compare.ini:2"));
    cmp_result_free(&r);
    free(a);
    free(b);
    free(d);
}

/* Names from the inputs are escaped in the HTML; columns missing in the
** candidate are differences, new ones are not. */
static void test_escaping_and_columns(void **state)
{
    char *a = tpath("esc_a"), *b = tpath("esc_b"), *d = tpath("diff_esc");
    put_file(a, "manifest.json", "{\"cases\": [{\"id\": \"c1\", \"status\": \"ok\"}]}");
    put_file(b, "manifest.json", "{\"cases\": [{\"id\": \"c1\", \"status\": \"ok\"}]}");
    put_file(a, "cases/c1/trajectory.csv", "time,\"<b>x&y\",gone\n0,1,1\n1,2,1\n2,3,1\n");
    put_file(b, "cases/c1/trajectory.csv", "time,\"<b>x&y\",added\n0,1,1\n1,2.5,1\n2,3,1\n");
    cmp_opts o;
    cmp_opts_init(&o);
    o.diff_dir = d;
    o.quiet = 1;
    cmp_result r;
    sl_err e;
    assert_int_equal(cmp_run(a, b, &o, &r, &e), 0);
    assert_int_equal(find_signal(&r, "c1", "gone")->status, CMP_ONLY_BASE);
    assert_int_equal(find_signal(&r, "c1", "added")->status, CMP_ONLY_NEW);
    assert_int_equal(find_signal(&r, "c1", "<b>x&y")->status, CMP_FAIL);
    assert_int_equal(r.ndiff, 2);
    sl_buf h = {0};
    cmp_summary_html(&r, NULL, &h);
    assert_non_null(strstr(h.data, "&lt;b&gt;x&amp;y"));
    assert_null(strstr(h.data, "<b>x"));
    sl_buf_free(&h);
    char *html = slurp(r.report);
    assert_non_null(strstr(html, "&lt;b&gt;x&amp;y"));
    assert_null(strstr(html, "<b>x"));
    free(html);
    cmp_result_free(&r);
    free(a);
    free(b);
    free(d);
}

/* {------------------------------ figures -------------------------------- */

#define W 400
#define H 240

/* A figure-like PNG: axes and a damped curve, offset (dx, dy) px. */
static void draw_fig(const char *path, double dx, double dy)
{
    cairo_surface_t *s = cairo_image_surface_create(CAIRO_FORMAT_RGB24, W, H);
    cairo_t *cr = cairo_create(s);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    cairo_set_antialias(cr, CAIRO_ANTIALIAS_GRAY);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 1);
    cairo_rectangle(cr, 30.5, 10.5, 360, 210);
    cairo_stroke(cr);
    cairo_set_line_width(cr, 1.5);
    cairo_set_source_rgb(cr, 0.0, 0.45, 0.70);
    for (int i = 0; i <= 600; i++) {
        double t = i / 600.0;
        double x = 35 + 350 * t + dx;
        double y = 120 - 80 * exp(-3 * t) * cos(18 * t) + dy;
        if (i == 0) cairo_move_to(cr, x, y);
        else cairo_line_to(cr, x, y);
    }
    cairo_stroke(cr);
    cairo_destroy(cr);
    char *d = sl_dirname(path);
    sl_err e;
    assert_int_equal(sl_mkdirs(d, &e), 0);
    free(d);
    assert_int_equal(cairo_surface_write_to_png(s, path), CAIRO_STATUS_SUCCESS);
    cairo_surface_destroy(s);
}

static const cmp_image *find_image(const cmp_result *r, const char *name)
{
    for (size_t i = 0; i < r->nimages; i++)
        if (strcmp(r->images[i].name, name) == 0) return &r->images[i];
    return NULL;
}

static void test_figures(void **state)
{
    char *a = tpath("fig_a"), *b = tpath("fig_b"), *d = tpath("diff_fig");
    make_run(a, ONE, 1, 0.05, 1.0, 5.0);
    make_run(b, ONE, 1, 0.05, 1.0, 5.0);
    char *p;
#define FIG(dir, name, dx, dy)                                                       \
    p = sl_aprintf("%s/figures/%s", dir, name);                                      \
    draw_fig(p, dx, dy);                                                             \
    free(p)
    FIG(a, "fig06.png", 0, 0);
    FIG(b, "fig06.png", 0, 0);      /* same bytes */
    FIG(a, "fig08.png", 0, 0);
    FIG(b, "fig08.png", 0.25, 0.25); /* sub-pixel re-render */
    FIG(a, "fig09.png", 0, 0);
    FIG(b, "fig09.png", 0, 5);       /* the curve moved */
    FIG(a, "fig10.png", 0, 0);       /* missing in the candidate */
    FIG(b, "fig11.png", 0, 0);       /* new */
#undef FIG
    cmp_opts o;
    cmp_opts_init(&o);
    o.diff_dir = d;
    o.quiet = 1;
    cmp_result r;
    sl_err e;
    assert_int_equal(cmp_run(a, b, &o, &r, &e), 0);
    const cmp_image *same = find_image(&r, "fig06.png"), *sub = find_image(&r, "fig08.png"),
                    *moved = find_image(&r, "fig09.png"), *gone = find_image(&r, "fig10.png"),
                    *added = find_image(&r, "fig11.png");
    assert_true(same && sub && moved && gone && added);
    print_message("figures: sub-pixel rms %.3f, %ld px; moved rms %.3f, %ld px\n", sub->rms,
                  sub->pixels, moved->rms, moved->pixels);
    assert_true(same->identical);
    assert_int_equal(same->status, CMP_PASS);
    assert_int_equal(sub->status, CMP_PASS);
    assert_true(sub->rms > 0);
    assert_true(sub->pixels <= CMP_DEFAULT_MAX_PIXELS);
    assert_int_equal(moved->status, CMP_FAIL);
    assert_true(moved->pixels > 10 * CMP_DEFAULT_MAX_PIXELS);
    assert_int_equal(gone->status, CMP_ONLY_BASE);
    assert_int_equal(added->status, CMP_ONLY_NEW);
    assert_int_equal(r.ndiff, 2);
    assert_string_equal(r.images[0].name, "fig09.png"); /* worst first */
    /* baseline, candidate and diff copied next to the report */
    assert_non_null(moved->diff);
    const char *rel[] = {moved->base_copy, moved->new_copy, moved->diff};
    for (int i = 0; i < 3; i++) {
        assert_non_null(rel[i]);
        char *f = sl_aprintf("%s/%s", d, rel[i]);
        assert_int_equal(access(f, R_OK), 0);
        free(f);
    }
    char *html = slurp(r.report);
    assert_non_null(strstr(html, "figures/fig09.diff.png"));
    assert_non_null(strstr(html, "figures/fig09.base.png"));
    assert_null(strstr(html, "fig08.diff.png"));
    free(html);
    cmp_result_free(&r);
    /* a corrupt PNG is malformed input naming the file */
    char *bad = sl_aprintf("%s/figures/fig08.png", b);
    assert_int_equal(sl_write_file_atomic(bad, "\x89PNG\r\n\x1a\nxx", 10, &e), 0);
    assert_int_equal(cmp_run(a, b, NULL, &r, &e), -1);
    assert_non_null(strstr(e.msg, "fig08.png"));
    cmp_result_free(&r);
    free(bad);
    free(a);
    free(b);
    free(d);
}

/* }------------------------------------------------------------------------ */

/* }========================================================================= */

/* LeakSanitizer (make check) cannot follow fontconfig's offset-encoded
** pointers, so the font the plot module loads once per process shows up as
** "leaked" from libfontconfig (as in test_plot.c). Only that library is
** suppressed. */
const char *__lsan_default_suppressions(void);
const char *__lsan_default_suppressions(void)
{
    return "leak:libfontconfig.so\n";
}

static int setup(void **state)
{
    snprintf(g_root, sizeof g_root, "/tmp/test_compare_%ld", (long)getpid());
    sl_err e;
    return sl_mkdirs(g_root, &e);
}

static int teardown(void **state)
{
    plot_release_fonts(); /* for leak checkers */
    if (!getenv("KEEP_TEST_OUTPUT")) {
        char *cmd = sl_aprintf("rm -rf '%s'", g_root);
        if (system(cmd) != 0) fprintf(stderr, "could not remove %s\n", g_root);
        free(cmd);
    }
    return 0;
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_identical_runs),
        cmocka_unit_test(test_damping_moves_output),
        cmocka_unit_test(test_golden),
        cmocka_unit_test(test_time_grids),
        cmocka_unit_test(test_mode_flag_and_csv_pair),
        cmocka_unit_test(test_truncated_csv),
        cmocka_unit_test(test_json_robust),
        cmocka_unit_test(test_missing_case_and_metrics),
        cmocka_unit_test(test_escaping_and_columns),
        cmocka_unit_test(test_figures),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
