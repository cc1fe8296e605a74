/*
** test_study_cli.c -- the study commands through the built binary: a
** sharded run merged equals the unsharded run byte for byte (cases.csv,
** summary.json, bands.csv) for the robustness scenario (at N = 8 base
** samples: 56 cases), merge refuses duplicated, missing, foreign and
** unfinished shards with exit 2 naming them, a shard killed half-way and
** resumed gives the same records as one that was never killed, kept
** trajectories, a netlist study (param.NAME, max(COL)), and bad command
** lines (check refuses a bad [vary] key before any run).
*/
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "testutil.h"

static char tmp[256], root[1024];

static int setup(void **state)
{
    (void)state;
    if (!getcwd(root, sizeof root)) return -1;
    return tu_mkdtemp(tmp, sizeof tmp, "shiftlab_studycli");
}

static int teardown(void **state)
{
    (void)state;
    return tu_rmrf(tmp);
}

/* A small, fast variant of scenarios/robustness.ini. */
static const char *small_study(const char *name, const char *extra)
{
    static char path[512];
    snprintf(path, sizeof path, "%s/%s.ini", tmp, name);
    FILE *fp = fopen(path, "w");
    assert_non_null(fp);
    fprintf(fp, "base = %s/scenarios/robustness.ini\n[study]\nsamples = 8\n%s", root,
            extra ? extra : "");
    fclose(fp);
    return path;
}

static int file_has(const char *path, const char *needle)
{
    FILE *fp = fopen(path, "r");
    if (!fp) return 0;
    static char buf[1 << 20];
    size_t n = fread(buf, 1, sizeof buf - 1, fp);
    buf[n] = 0;
    fclose(fp);
    return strstr(buf, needle) != NULL;
}

static long count_lines(const char *path)
{
    FILE *fp = fopen(path, "r");
    if (!fp) return -1;
    long n = 0;
    int c;
    while ((c = fgetc(fp)) != EOF) n += c == '\n';
    fclose(fp);
    return n;
}

static void test_shard_merge_equals_unsharded(void **state)
{
    (void)state;
    const char *sc = small_study("rb", NULL);
    const char *T = tu_tool();
    int full = tu_sh("%s run %s -o %s/full -j 2 --quiet", T, sc, tmp);
    assert_true(full == 0 || full == 1); /* 1: a limit verdict failed; both are results */
    for (int k = 1; k <= 3; k++)
        assert_int_equal(tu_sh("%s run %s --shard %d/3 -o %s/s%d -j 1 --quiet", T, sc, k, tmp, k), 0);
    /* a shard has only its records, no summary */
    char p[600];
    snprintf(p, sizeof p, "%s/s2/study/summary.json", tmp);
    assert_int_not_equal(access(p, F_OK), 0);
    int merged = tu_sh("%s merge -o %s/merged %s/s3 %s/s1 %s/s2 2>/dev/null", T, tmp, tmp, tmp, tmp);
    assert_int_equal(merged, full);
    static const char *const F[] = {"cases.csv", "summary.json", "bands.csv", "nominal.csv"};
    for (int i = 0; i < 4; i++)
        assert_int_equal(tu_sh("cmp -s %s/full/study/%s %s/merged/study/%s", tmp, F[i], tmp, F[i]), 0);
    /* the contract of the files */
    snprintf(p, sizeof p, "%s/full/study/cases.csv", tmp);
    assert_int_equal(count_lines(p), 1 + 8 * 7);
    assert_true(file_has(p, "id,status,clutch.friction_factor,clutch.max_capacity_Nm,"
                            "damping.bearing_Nms_rad,scale.stiffness,scale.inertia,overshoot_pct,"));
    snprintf(p, sizeof p, "%s/full/study/summary.json", tmp);
    assert_true(file_has(p, "\"metrics\": {"));
    assert_true(file_has(p, "\"p05\": "));
    assert_true(file_has(p, "\"sensitivity\": {"));
    assert_true(file_has(p, "\"S1_ci\": ["));
    assert_true(file_has(p, "\"ST_ci\": ["));
    assert_true(file_has(p, "\"spearman\": "));
    assert_true(file_has(p, "\"limits\": {\n    \"overshoot_pct\": {\"limit\": 3.5"));
    snprintf(p, sizeof p, "%s/full/study/bands.csv", tmp);
    assert_true(file_has(p, "time_s,output_rad_s.p05,output_rad_s.p50,output_rad_s.p95,"
                            "clutch_slip_rad_s.p05"));
    assert_int_equal(count_lines(p), 1 + 801); /* robustness.ini: band_points = 801 */
    /* first 8 trajectories kept (trajectories = first 8) */
    snprintf(p, sizeof p, "%s/full/cases/c0000007/trajectory.csv", tmp);
    assert_int_equal(access(p, R_OK), 0);
    snprintf(p, sizeof p, "%s/full/cases/c0000007/metrics.json", tmp);
    assert_true(file_has(p, "\"overshoot_pct\""));
    snprintf(p, sizeof p, "%s/full/cases/c0000008", tmp);
    assert_int_not_equal(access(p, F_OK), 0);
}

static void test_merge_refusals(void **state)
{
    (void)state;
    const char *T = tu_tool();
    char out[2048];
    snprintf(out, sizeof out, "%s/merge_err.txt", tmp);
    /* a duplicated slice */
    assert_int_equal(tu_sh("%s merge -o %s/m1 %s/s1 %s/s1 %s/s2 2>%s", T, tmp, tmp, tmp, tmp, out), 2);
    assert_true(file_has(out, "slice 1/3 given twice"));
    /* a missing slice */
    assert_int_equal(tu_sh("%s merge -o %s/m1 %s/s1 %s/s3 2>%s", T, tmp, tmp, tmp, out), 2);
    assert_true(file_has(out, "missing slice 2/3"));
    /* a shard of another study (other seed: other hash) */
    const char *other = small_study("rb_other", "seed = 5\n");
    assert_int_equal(tu_sh("%s run %s --shard 2/3 -o %s/o2 -j 2 --quiet", T, other, tmp), 0);
    assert_int_equal(tu_sh("%s merge -o %s/m1 %s/s1 %s/o2 %s/s3 2>%s", T, tmp, tmp, tmp, tmp, out), 2);
    assert_true(file_has(out, "are shards of different studies"));
    assert_true(file_has(out, "/o2"));
    /* not a shard at all */
    assert_int_equal(tu_sh("%s merge -o %s/m1 %s/s1 %s 2>%s", T, tmp, tmp, tmp, out), 2);
    assert_true(file_has(out, "not a study shard"));
    /* nothing was written */
    char p[600];
    snprintf(p, sizeof p, "%s/m1/study/summary.json", tmp);
    assert_int_not_equal(access(p, F_OK), 0);
}

static void test_kill_and_resume(void **state)
{
    (void)state;
    const char *sc = small_study("rb", NULL);
    const char *T = tu_tool();
    /* killed (SIGKILL) part-way, then resumed: the records equal an uninterrupted shard */
    tu_sh("(timeout -s KILL 0.7 %s run %s --shard 2/3 -o %s/k2 -j 1 --quiet) 2>/dev/null", T, sc,
          tmp);
    char p[600];
    snprintf(p, sizeof p, "%s/k2/study/cases.bin", tmp);
    int finished = access(p, F_OK) == 0;
    snprintf(p, sizeof p, "%s/k2/study/cases.bin.partial", tmp);
    if (!finished) assert_int_equal(access(p, F_OK), 0);
    /* an unfinished shard is refused by merge */
    if (!finished) {
        char out[600];
        snprintf(out, sizeof out, "%s/merge_err2.txt", tmp);
        assert_int_equal(tu_sh("%s merge -o %s/m2 %s/s1 %s/k2 %s/s3 2>%s", T, tmp, tmp, tmp, tmp,
                               out), 2);
        assert_true(file_has(out, "did not finish"));
        assert_true(file_has(out, "--resume"));
    }
    assert_int_equal(tu_sh("%s run %s --shard 2/3 -o %s/k2 -j 2 --resume --quiet", T, sc, tmp), 0);
    assert_int_equal(tu_sh("cmp -s %s/k2/study/cases.bin %s/s2/study/cases.bin", tmp, tmp), 0);
    /* resuming a finished shard runs nothing and keeps it */
    assert_int_equal(tu_sh("%s run %s --shard 2/3 -o %s/k2 --resume 2>%s/resume.txt", T, sc, tmp,
                           tmp), 0);
    snprintf(p, sizeof p, "%s/resume.txt", tmp);
    assert_true(file_has(p, "already complete"));
    /* resuming another study's shard is refused */
    const char *other = small_study("rb_other2", "seed = 6\n");
    assert_int_equal(tu_sh("%s run %s --shard 2/3 -o %s/k2 --resume --quiet 2>/dev/null", T,
                           other, tmp), 2);
}

static void test_netlist_study(void **state)
{
    (void)state;
    char sc[600];
    snprintf(sc, sizeof sc, "%s/first_study.ini", tmp);
    FILE *fp = fopen(sc, "w");
    assert_non_null(fp);
    fprintf(fp, "base = %s/scenarios/validation/First.ini\n[model]\nnetlist = %s/scenarios/"
            "validation/First.bg\n[study]\nmethod = lhs\nsamples = 20\nseed = 3\nmetrics = max(inertia3.w), final(inertia3.phi), mean(inertia3.w)\n"
            "bands = inertia3.w\n[vary]\nparam.J_load = uniform(1, 3)\nparam.d = "
            "lognormal(2.3, 0.2)\n", root, root);
    fclose(fp);
    const char *T = tu_tool();
    assert_int_equal(tu_sh("%s run %s -o %s/net -j 2 --quiet", T, sc, tmp), 0);
    char p[600];
    snprintf(p, sizeof p, "%s/net/study/cases.csv", tmp);
    assert_true(file_has(p, "id,status,param.J_load,param.d,max(inertia3.w),final(inertia3.phi),"
                            "mean(inertia3.w)"));
    assert_int_equal(count_lines(p), 21);
    assert_false(file_has(p, "failed"));
    /* a heavier load turns less: final angle falls with J_load */
    snprintf(p, sizeof p, "%s/net/study/summary.json", tmp);
    assert_true(file_has(p, "\"final(inertia3.phi)\": {\n      \"param.J_load\": {\"spearman\": -"));
    /* an unknown netlist parameter gets a hint */
    fp = fopen(sc, "w");
    fprintf(fp, "base = %s/scenarios/validation/First.ini\n[model]\nnetlist = %s/scenarios/"
            "validation/First.bg\n[study]\nmethod = lhs\nsamples = 20\n[vary]\n"
            "param.J_lod = uniform(1, 3)\n", root, root);
    fclose(fp);
    char out[600];
    snprintf(out, sizeof out, "%s/net_err.txt", tmp);
    assert_int_equal(tu_sh("%s run %s -o %s/net2 2>%s", T, sc, tmp, out), 2);
    assert_true(file_has(out, "first_study.ini:8: vary.param.J_lod: the netlist has no parameter "
                              "'J_lod' (did you mean param.J_load?)"));
}

static void test_report_robustness_section(void **state)
{
    (void)state;
    const char *sc = small_study("rb", NULL);
    int rc = tu_sh("%s report %s -o %s/rep -j 2 --no-animation --quiet", tu_tool(), sc, tmp);
    assert_true(rc == 0 || rc == 1); /* 1: the overshoot limit's probability failed */
    char p[600];
    snprintf(p, sizeof p, "%s/rep/index.html", tmp);
    assert_true(file_has(p, "<section id=\"robustness\">"));
    assert_true(file_has(p, "<h3>Limit probabilities</h3>"));
    assert_true(file_has(p, "<td>overshoot_pct</td><td>3.5</td>"));
    assert_true(file_has(p, "src=\"study/figures/fan.png\""));
    assert_true(file_has(p, "src=\"study/figures/tornado.png\""));
    assert_true(file_has(p, "src=\"study/figures/scatter.png\""));
    assert_true(file_has(p, "Spearman rank correlation; first-order S1"));
    static const char *const F[] = {"fan", "tornado", "scatter"};
    for (int i = 0; i < 3; i++) {
        snprintf(p, sizeof p, "%s/rep/study/figures/%s.png", tmp, F[i]);
        FILE *fp = fopen(p, "rb");
        assert_non_null(fp);
        unsigned char sig[8];
        assert_int_equal(fread(sig, 1, 8, fp), 8);
        fclose(fp);
        assert_memory_equal(sig, "\x89PNG\r\n\x1a\n", 8);
    }
    /* the nominal case is run and reported as usual beside the study */
    snprintf(p, sizeof p, "%s/rep/cases/baseline/trajectory.csv.gz", tmp); /* a report's */
    assert_int_equal(access(p, R_OK), 0);
}

static void test_bad_command_lines(void **state)
{
    (void)state;
    const char *T = tu_tool();
    const char *sc = small_study("rb", NULL);
    assert_int_equal(tu_sh("%s run %s --shard 4/3 -o %s/x 2>/dev/null", T, sc, tmp), 2);
    assert_int_equal(tu_sh("%s run %s --shard 0/3 -o %s/x 2>/dev/null", T, sc, tmp), 2);
    assert_int_equal(tu_sh("%s run %s/scenarios/baseline.ini --shard 1/2 -o %s/x 2>/dev/null", T,
                           root, tmp), 2);
    assert_int_equal(tu_sh("%s merge %s/s1 2>/dev/null", T, tmp), 2);
    assert_int_equal(tu_sh("%s slurm %s -o %s/x 2>/dev/null", T, sc, tmp), 2);
    assert_int_equal(tu_sh("%s slurm %s -o %s/x --tasks 1000 2>/dev/null", T, sc, tmp), 2);
    /* writing the scripts without submitting */
    assert_int_equal(tu_sh("%s slurm %s -o %s/sl --tasks 4 --partition batch --time 00:30:00 "
                           "--cpus-per-task 2 --quiet", T, sc, tmp), 0);
    char p[600];
    snprintf(p, sizeof p, "%s/sl/slurm/array.sbatch", tmp);
    assert_true(file_has(p, "#SBATCH --array=1-4\n"));
    assert_true(file_has(p, "#SBATCH --partition=batch\n"));
    assert_true(file_has(p, "#SBATCH --time=00:30:00\n"));
    assert_true(file_has(p, "#SBATCH --cpus-per-task=2\n"));
    assert_true(file_has(p, "--shard \"$SLURM_ARRAY_TASK_ID/4\" --resume"));
    snprintf(p, sizeof p, "%s/sl/slurm/merge.sbatch", tmp);
    assert_true(file_has(p, " merge -o \"$D\" \"$D/shards/1\" \"$D/shards/2\" \"$D/shards/3\" "
                            "\"$D/shards/4\""));
    /* check validates the study as run will, before any run: a varied key
    ** that does not exist is exit 2 at its line; the good study passes (last:
    ** small_study's path buffer is reused) */
    assert_int_equal(tu_sh("%s check %s >/dev/null 2>&1", T, sc), 0);
    const char *bad = small_study("rbv", "[vary]\nclutch.friction_factr = normal(1, 0.05)\n");
    char *out = tu_out("%s check %s 2>&1 >/dev/null; echo rc=$?", T, bad);
    char want[700];
    snprintf(want, sizeof want, "%s:5: vary.clutch.friction_factr", bad);
    if (!strstr(out, want) || !strstr(out, "rc=2")) fail_msg("check of a bad study: %s", out);
    free(out);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_shard_merge_equals_unsharded),
        cmocka_unit_test(test_merge_refusals),
        cmocka_unit_test(test_kill_and_resume),
        cmocka_unit_test(test_netlist_study),
        cmocka_unit_test(test_report_robustness_section),
        cmocka_unit_test(test_bad_command_lines),
    };
    return cmocka_run_group_tests_name("study_cli", tests, setup, teardown);
}
