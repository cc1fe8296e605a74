/*
** test_hostile.c -- the defects a hostile-user review found (issue 13), one
** test per class, each driving the built binary:
**   1. crashes and refusals of valid work (zero-state netlists, every shipped
**      scenario reports, reader caps >= writer caps, a report whose cases all
**      fail);
**   2. writing where we must not (symlinks, FIFOs, devices and empty paths
**      for every output subdirectory and every -o FILE; the stale-temporary
**      sweep);
**   3. saying a directory is complete when it is not (killed rerun, stale
**      files of a failed case, an output that is the baseline);
**   4. silent truncation and ignored input;
**   5. noise and reflection (solver messages, control characters, lines);
**   6. resource limits of netlists.
*/
#include <setjmp.h>
#include <signal.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <fcntl.h>
#include <glob.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cmocka.h>

#include "testutil.h"

#include "util.h"

static char dir[256];

/* Writes text to dir/name; returns the path (static buffer, one at a time). */
static const char *put(const char *name, const char *text)
{
    static char path[512];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *fp = fopen(path, "w");
    assert_non_null(fp);
    fputs(text, fp);
    fclose(fp);
    return path;
}

/* Reads dir/rel into a heap string (NULL when missing). */
static char *slurp(const char *rel)
{
    char p[700];
    snprintf(p, sizeof p, "%s/%s", dir, rel);
    sl_err e = {0};
    return sl_read_file(p, 1u << 30, NULL, &e);
}

static int exists(const char *rel)
{
    char p[700];
    struct stat st;
    snprintf(p, sizeof p, "%s/%s", dir, rel);
    return lstat(p, &st) == 0;
}


/* The [sim]/[input]/[shift] block a netlist scenario needs. */
#define NL_SIM "[sim]\nend = 1\noutput_dt = 0.1\n[input]\nspeed_rad_s = 1\nlaunch_s = 0.01\n" \
               "[shift]\nstart = 0.05\nduration = 0.05\n"

static void expect_msg(const char *cmd, int code, const char *needle);

/* {=================== 1. crashes and refusals of valid work =================== */

/* A netlist without states (Se -> 1 -> R; an Sf fixing the only I) is
** algebraic: run, model and report evaluate it on the output grid. */
static void test_zero_state_netlists(void **st)
{
    (void)st;
    put("z1.bg", "Se src 10\n1 j\nR r 2\nbond src -> j\nbond j -> r\n"
                 "out j.f = flow(r)\nout pr = power(r)\n");
    put("z1.ini", "[model]\nnetlist = z1.bg\n" NL_SIM);
    put("z2.bg", "Sf src 3\n1 j\nI m 2\nR r 2\nbond src -> j\nbond j -> m\nbond j -> r\n"
                 "out w = flow(m)\nout ph = phi(m)\n");
    put("z2.ini", "[model]\nnetlist = z2.bg\n" NL_SIM);
    assert_int_equal(tu_sh("%s run %s/z1.ini -o %s/z1 --quiet", tu_tool(), dir, dir), 0);
    char *t = slurp("z1/cases/baseline/trajectory.csv");
    assert_non_null(t);
    /* e = 10, f = e/R = 5, power 50 at every grid point 0, 0.1 .. 1 */
    assert_non_null(strstr(t, "time_s,j.f,pr\n0,5,50\n0.1,5,50\n"));
    assert_non_null(strstr(t, "\n1,5,50\n"));
    free(t);
    assert_int_equal(tu_sh("%s run %s/z2.ini -o %s/z2 --quiet", tu_tool(), dir, dir), 0);
    t = slurp("z2/cases/baseline/trajectory.csv");
    assert_non_null(t);
    assert_non_null(strstr(t, "\n0.5,3,1.5\n")); /* phi = 3 t */
    assert_non_null(strstr(t, "\n1,3,3\n"));
    free(t);
    for (int k = 1; k <= 2; k++) {
        assert_int_equal(tu_sh("%s model %s/z%d.ini >/dev/null", tu_tool(), dir, k), 0);
        assert_int_equal(tu_sh("%s report %s/z%d.ini -o %s/zr%d --quiet", tu_tool(), dir, k,
                               dir, k), 0);
    }
    assert_true(exists("zr1/index.html"));
}

/* Every shipped scenario reports with default options. */
static void test_every_shipped_scenario_reports(void **st)
{
    (void)st;
    glob_t g;
    memset(&g, 0, sizeof g);
    assert_int_equal(glob("scenarios/*.ini", 0, NULL, &g), 0);
    assert_int_equal(glob("scenarios/*/*.ini", GLOB_APPEND, NULL, &g), 0);
    assert_true(g.gl_pathc >= 7);
    for (size_t i = 0; i < g.gl_pathc; i++) {
        int rc = tu_sh("%s report %s -o %s/ship%zu --quiet", tu_tool(), g.gl_pathv[i], dir, i);
        if (rc != 0) fail_msg("report %s exited %d", g.gl_pathv[i], rc);
        char rel[64];
        snprintf(rel, sizeof rel, "ship%zu/index.html", i);
        assert_true(exists(rel));
        tu_sh("rm -rf %s/ship%zu", dir, i);
    }
    globfree(&g);
}

/* A figure may draw a netlist's `out` columns (check, report and plot). */
static void test_figure_on_netlist_columns(void **st)
{
    (void)st;
    put("nf.bg", "Sf src 3\n1 j\nI m 2\nR r 2\nbond src -> j\nbond j -> m\nbond j -> r\n"
                 "out m.w = flow(m)\nout m.phi = phi(m)\n");
    put("nf.ini", "[model]\nnetlist = nf.bg\n" NL_SIM
                  "[figure.w]\ntitle = Speed\ncases = baseline\nsignals = m.w, m.phi\n");
    char cmd[1400];
    snprintf(cmd, sizeof cmd, "%s check %s/nf.ini", tu_tool(), dir);
    expect_msg(cmd, 0, "1 case(s)");
    snprintf(cmd, sizeof cmd, "%s report %s/nf.ini -o %s/nf --quiet", tu_tool(), dir, dir);
    expect_msg(cmd, 0, NULL);
    assert_true(exists("nf/figures/w.png"));
    assert_true(exists("nf/figures/w.svg"));
    tu_sh("rm -rf %s/nf/figures", dir);
    snprintf(cmd, sizeof cmd, "cp -a %s/nf %s/nf_moved && %s plot %s/nf_moved --quiet", dir, dir,
             tu_tool(), dir);
    expect_msg(cmd, 0, NULL);
    assert_true(exists("nf_moved/figures/w.png"));
    snprintf(cmd, sizeof cmd, "%s check %s/nf.ini --set figure.w.signals=m.ww", tu_tool(), dir);
    expect_msg(cmd, 2, "unknown signal 'm.ww' (did you mean 'm.w'?)");
}

/* A report whose every case fails the solver exits 3 and writes the page. */
static void test_report_all_cases_fail(void **st)
{
    (void)st;
    put("f.ini", "[shift]\nstart = 3\nduration = 1\n[input]\nlaunch_s = 1\n"
                 "[sim]\nend = 6\noutput_dt = 0.01\nmax_steps = 20\n");
    assert_int_equal(tu_sh("%s report %s/f.ini -o %s/fail --quiet 2>/dev/null", tu_tool(), dir,
                           dir), 3);
    char *html = slurp("fail/index.html");
    assert_non_null(html);
    assert_non_null(strstr(html, "max_steps"));
    free(html);
}

/* What the writer may write (545k rows, 11 M values, under the default
** sim.max_samples) the readers accept: compare reads it. */
static void test_reader_caps_cover_writer_caps(void **st)
{
    (void)st;
    put("big.ini", "[shift]\nstart = 3\nduration = 1\n[input]\nlaunch_s = 1\n"
                   "[sim]\nend = 6\noutput_dt = 1.1e-5\n");
    assert_int_equal(tu_sh("%s run %s/big.ini -o %s/big --quiet", tu_tool(), dir, dir), 0);
    assert_int_equal(tu_sh("%s compare %s/big %s/big --quiet", tu_tool(), dir, dir), 0);
    tu_sh("rm -rf %s/big", dir);
    /* beyond what the readers take: refused before anything is written */
    assert_int_equal(tu_sh("%s check %s/big.ini --set sim.output_dt=1e-7 --set "
                           "sim.max_samples=100000000 >/dev/null 2>&1", tu_tool(), dir), 2);
}

/* }============================================================================ */

/* {======================= 2. writing where we must not ======================= */

static const char *MATRIX_SCN =
    "[shift]\nstart = 3\nduration = 1\n[input]\nlaunch_s = 1\n"
    "[sim]\nend = 6\noutput_dt = 0.01\n"
    "[figure.f1]\ntitle = Output\ncases = baseline\nsignals = output_rad_s\n"
    "[animation]\nfps = 2\nwidth = 160\nheight = 92\nframes = png\nvideo = webp, mp4, gif\n";

enum { PLANT_SYMLINK, PLANT_FIFO, PLANT_DEVICE, NPLANT };
static const char *const PLANT_NAME[NPLANT] = {"symlink", "FIFO", "device"};

/* Puts a hostile entry at path (its parents are made real directories):
** a symlink to victim, a FIFO, or a character device (/dev/null's numbers).
** Returns 0, or -1 when the kind cannot be made here (mknod needs root). */
static int plant(const char *path, int kind, const char *victim)
{
    tu_sh("mkdir -p \"$(dirname '%s')\"", path);
    switch (kind) {
    case PLANT_SYMLINK: return symlink(victim, path);
    case PLANT_FIFO: return mkfifo(path, 0644);
    default: return mknod(path, S_IFCHR | 0666, makedev(1, 3));
    }
}

/* After a refused run: the entry is still what was planted. */
static void assert_still_planted(const char *path, int kind)
{
    struct stat sb;
    assert_int_equal(lstat(path, &sb), 0);
    if (kind == PLANT_SYMLINK) assert_true(S_ISLNK(sb.st_mode));
    if (kind == PLANT_FIFO) assert_true(S_ISFIFO(sb.st_mode));
    if (kind == PLANT_DEVICE) assert_true(S_ISCHR(sb.st_mode));
}

/* The victims of symlinks: a directory and a file outside every output. */
static void reset_victims(void)
{
    tu_sh("rm -rf %s/victim; mkdir -p %s/victim; echo precious > %s/victim_file", dir, dir, dir);
}

static void assert_victims_untouched(const char *what)
{
    if (tu_sh("ls -A %s/victim | grep -q .", dir) != 1)
        fail_msg("%s: something was written into the symlinked directory", what);
    char *v = slurp("victim_file");
    assert_non_null(v);
    if (strcmp(v, "precious\n") != 0) fail_msg("%s: the symlinked file was overwritten", what);
    free(v);
}

/* Runs cmd in directory cwd (NULL: here) with a 60 s timeout (a FIFO must
** never block) and expects exit 2. */
static void expect_refused_in(const char *cwd, const char *what, const char *cmd)
{
    int rc = cwd ? tu_sh("cd %s && timeout 60 %s >/dev/null 2>&1", cwd, cmd)
                 : tu_sh("timeout 60 %s >/dev/null 2>&1", cmd);
    if (rc != 2) fail_msg("%s: exit %d, expected 2 (refused)", what, rc);
}

static void expect_refused(const char *what, const char *cmd)
{
    expect_refused_in(NULL, what, cmd);
}

/* Every directory and file a report, a compare, plot, animate and export
** create under their output, replaced by a symlink, a FIFO and a device:
** each run is refused (exit 2), nothing lands outside, the entry stays. */
static void test_special_file_matrix(void **st)
{
    (void)st;
    const char *scn = put("mx.ini", MATRIX_SCN);
    char scnp[512];
    snprintf(scnp, sizeof scnp, "%s", scn);
    /* a finished report to compare against and to plot/animate copies of */
    assert_int_equal(tu_sh("%s report %s -o %s/mbase --quiet", tu_tool(), scnp, dir), 0);
    static const char *const report_paths[] = {
        "cases", "cases/baseline", "figures", "animation", "animation/frames", "model",
        "baseline_diff", "baseline_diff/curves", "baseline_diff/figures",
        "manifest.json", "scenario.ini", "index.html", "cases/baseline/trajectory.csv",
        "cases/baseline/trajectory.csv.gz",
        "cases/baseline/metrics.json", "cases/baseline/scenario.ini", "figures/f1.png",
        "figures/f1.svg", "animation/gearset.webp", "animation/gearset.mp4",
        "animation/gearset.gif", "animation/poster.png", "model/bondgraph.dot",
        "baseline_diff/index.html"};
    char victim[600], out[600], p[800], cmd[2400], what[900];
    snprintf(victim, sizeof victim, "%s/victim", dir);
    int ndev = 0;
    for (size_t i = 0; i < sizeof report_paths / sizeof *report_paths; i++)
        for (int k = 0; k < NPLANT; k++) {
            reset_victims();
            snprintf(out, sizeof out, "%s/mx", dir);
            tu_sh("rm -rf %s", out);
            snprintf(p, sizeof p, "%s/%s", out, report_paths[i]);
            const char *dot = strrchr(report_paths[i], '.');
            snprintf(victim, sizeof victim, "%s/%s", dir, dot ? "victim_file" : "victim");
            if (plant(p, k, victim) != 0) {
                assert_int_equal(k, PLANT_DEVICE); /* only mknod may be refused (not root) */
                continue;
            }
            ndev += k == PLANT_DEVICE;
            snprintf(what, sizeof what, "report with %s as a %s", report_paths[i],
                     PLANT_NAME[k]);
            /* only what the planted path needs: the animation, the baseline diff */
            int anim = strncmp(report_paths[i], "animation", 9) == 0;
            int base = strncmp(report_paths[i], "baseline_diff", 13) == 0;
            snprintf(cmd, sizeof cmd, "%s report %s -o %s --quiet%s%s%s", tu_tool(), scnp, out,
                     anim ? "" : " --no-animation", base ? " --baseline " : "", base ? dir : "");
            if (base) strcat(cmd, "/mbase");
            expect_refused(what, cmd);
            assert_victims_untouched(what);
            assert_still_planted(p, k);
        }
    /* plot DIR and animate DIR write figures/ and animation/ of a run */
    static const char *const redraw[][2] = {{"plot", "figures"}, {"plot", "figures/f1.png"},
                                            {"animate", "animation"},
                                            {"animate", "animation/frames"},
                                            {"animate", "animation/gearset.webp"}};
    for (size_t i = 0; i < sizeof redraw / sizeof *redraw; i++)
        for (int k = 0; k < NPLANT; k++) {
            reset_victims();
            snprintf(out, sizeof out, "%s/mr", dir);
            tu_sh("rm -rf %s; cp -a %s/mbase %s; rm -rf %s/figures %s/animation", out, dir, out,
                  out, out);
            snprintf(p, sizeof p, "%s/%s", out, redraw[i][1]);
            snprintf(victim, sizeof victim, "%s/%s", dir,
                     strchr(redraw[i][1], '.') ? "victim_file" : "victim");
            if (plant(p, k, victim) != 0) continue;
            snprintf(what, sizeof what, "%s with %s as a %s", redraw[i][0], redraw[i][1],
                     PLANT_NAME[k]);
            snprintf(cmd, sizeof cmd, "%s %s %s --quiet", tu_tool(), redraw[i][0], out);
            expect_refused(what, cmd);
            assert_victims_untouched(what);
            assert_still_planted(p, k);
        }
    /* compare -o DIFF: curves/, figures/, index.html (a moved curve draws curves) */
    assert_int_equal(tu_sh("%s run %s -o %s/mmoved --quiet --set scale.damping=2", tu_tool(),
                           scnp, dir), 0);
    static const char *const diff_paths[] = {"curves", "figures", "index.html"};
    for (size_t i = 0; i < sizeof diff_paths / sizeof *diff_paths; i++)
        for (int k = 0; k < NPLANT; k++) {
            reset_victims();
            snprintf(out, sizeof out, "%s/md", dir);
            tu_sh("rm -rf %s", out);
            snprintf(p, sizeof p, "%s/%s", out, diff_paths[i]);
            snprintf(victim, sizeof victim, "%s/%s", dir,
                     strchr(diff_paths[i], '.') ? "victim_file" : "victim");
            if (plant(p, k, victim) != 0) continue;
            snprintf(what, sizeof what, "compare -o with %s as a %s", diff_paths[i],
                     PLANT_NAME[k]);
            snprintf(cmd, sizeof cmd, "%s compare %s/mbase %s/mmoved -o %s --quiet", tu_tool(),
                     dir, dir, out);
            expect_refused(what, cmd);
            assert_victims_untouched(what);
            assert_still_planted(p, k);
        }
    /* -o FILE (export) never renames over a symlink, FIFO or device */
    for (int k = 0; k < NPLANT; k++) {
        reset_victims();
        snprintf(p, sizeof p, "%s/exp_%d.py", dir, k);
        snprintf(victim, sizeof victim, "%s/victim_file", dir);
        if (plant(p, k, victim) != 0) continue;
        snprintf(what, sizeof what, "export -o a %s", PLANT_NAME[k]);
        snprintf(cmd, sizeof cmd, "%s export %s --format python -o %s", tu_tool(), scnp, p);
        expect_refused(what, cmd);
        assert_victims_untouched(what);
        assert_still_planted(p, k);
    }
    snprintf(cmd, sizeof cmd, "%s export %s --format python -o %s/expdir", tu_tool(), scnp, dir);
    tu_sh("mkdir -p %s/expdir", dir);
    expect_refused("export -o a directory", cmd);
    /* empty paths (an unset variable) everywhere: never taken as "/" or "." */
    static const char *const empties[] = {
        "run %s -o ''", "run %s --out=''", "report %s -o ''", "export %s --format python -o ''",
        "run ''", "plot ''", "animate ''", "compare '' ''", "check ''", "model ''",
        "report %s --baseline ''", "compare %s %s -o ''"};
    for (size_t i = 0; i < sizeof empties / sizeof *empties; i++) {
        char args[600];
        snprintf(args, sizeof args, empties[i], scnp, scnp);
        snprintf(cmd, sizeof cmd, "%s %s --quiet", tu_tool(), args);
        expect_refused_in(dir, args, cmd);
    }
    if (ndev == 0) print_message("(devices not tested: mknod needs root)\n");
}

/* The sweep of a killed run's temporaries removes only names we create. */
static void test_sweep_only_ours(void **st)
{
    (void)st;
    const char *scn = put("sw.ini", MATRIX_SCN);
    char scnp[512];
    snprintf(scnp, sizeof scnp, "%s", scn);
    tu_sh("mkdir -p %s/sw/cases/baseline %s/sw/figures", dir, dir);
    /* a PID that cannot exist (above any pid_max) */
    static const char *const users[] = {"sw/notes.tmp.2147483000", "sw/cases/a.tmp.2147483000",
                                        "sw/cases/baseline/x.csv.tmp.2147483000",
                                        "sw/figures/keep.tmp.2147483000"};
    for (size_t i = 0; i < sizeof users / sizeof *users; i++) put(users[i], "mine\n");
    put("sw/cases/baseline/" SL_TMP_PREFIX "2147483000.trajectory.csv", "stale\n");
    assert_int_equal(tu_sh("%s report %s -o %s/sw --quiet --no-animation", tu_tool(), scnp, dir),
                     0);
    for (size_t i = 0; i < sizeof users / sizeof *users; i++)
        if (!exists(users[i])) fail_msg("the sweep deleted the user's %s", users[i]);
    assert_false(exists("sw/cases/baseline/" SL_TMP_PREFIX "2147483000.trajectory.csv"));
    assert_int_equal(tu_sh("find %s/sw -name '" SL_TMP_PREFIX "*' | grep -q .", dir), 1);
}

/* }============================================================================ */

/* {============== 3. saying the directory is complete when it is not ============== */

/* The manifest's scenario_hash (static buffer; "" when there is none). */
static const char *manifest_hash(const char *rel)
{
    static char h[80];
    h[0] = 0;
    char *m = slurp(rel);
    if (!m) return h;
    const char *q = strstr(m, "\"scenario_hash\": \"");
    if (q) snprintf(h, sizeof h, "%.64s", q + 18);
    free(m);
    return h;
}

static double mtime_of(const char *rel)
{
    char p[700];
    struct stat sb;
    snprintf(p, sizeof p, "%s/%s", dir, rel);
    if (stat(p, &sb) != 0) return -1;
    return (double)sb.st_mtim.tv_sec + 1e-9 * (double)sb.st_mtim.tv_nsec;
}

/* A rerun killed after its first case leaves no manifest of the earlier run
** (old hash, every case "ok") beside the new trajectories. */
static void test_killed_rerun(void **st)
{
    (void)st;
    static const char *scn =
        "[shift]\nstart = 3\nduration = 1\n[input]\nlaunch_s = 1\n"
        "[sim]\nend = 6\noutput_dt = 0.0005\n[case.a]\nscale.damping = 0.5, 0.7, 1, 1.4, 2, 3\n";
    put("kr.ini", scn);
    char cmd[1200];
    snprintf(cmd, sizeof cmd, "%s run %s/kr.ini -o %s/kr -j 1 --quiet", tu_tool(), dir, dir);
    assert_int_equal(tu_sh("%s", cmd), 0);
    char old[80];
    snprintf(old, sizeof old, "%s", manifest_hash("kr/manifest.json"));
    assert_int_equal((int)strlen(old), 64);
    double t_first = mtime_of("kr/cases/a_0.5/trajectory.csv");
    /* the rerun: another scenario (another hash) into the same directory */
    put("kr.ini", "[shift]\nstart = 3\nduration = 1.2\n[input]\nlaunch_s = 1\n"
                  "[sim]\nend = 6\noutput_dt = 0.0005\n"
                  "[case.a]\nscale.damping = 0.5, 0.7, 1, 1.4, 2, 3\n");
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        char kr[400], out[400];
        snprintf(kr, sizeof kr, "%s/kr.ini", dir);
        snprintf(out, sizeof out, "%s/kr", dir);
        execl(tu_tool(), tu_tool(), "run", kr, "-o", out, "-j", "1", "--quiet", (char *)NULL);
        _exit(127);
    }
    /* kill as soon as the first case's new trajectory is in place */
    int status = 0, done = 0;
    for (int k = 0; k < 20000 && !done; k++) {
        if (mtime_of("kr/cases/a_0.5/trajectory.csv") > t_first) break;
        done = waitpid(pid, &status, WNOHANG) == pid;
        struct timespec ts = {0, 1000000L};
        nanosleep(&ts, NULL);
    }
    if (!done) {
        kill(pid, SIGKILL);
        waitpid(pid, &status, 0);
    }
    const char *now = manifest_hash("kr/manifest.json");
    if (exists("kr/manifest.json")) {
        /* only a finished rerun may leave a manifest, and then it is the new one */
        assert_true(done);
        assert_string_not_equal(now, old);
    } else {
        assert_false(done && WIFEXITED(status) && WEXITSTATUS(status) == 0);
    }
    /* a completed rerun writes the new manifest */
    assert_int_equal(tu_sh("%s", cmd), 0);
    assert_string_not_equal(manifest_hash("kr/manifest.json"), old);
}

/* A rerun whose case fails leaves nothing of the earlier run in the case's
** directory (trajectory, metrics, scenario.ini). */
static void test_failed_case_leaves_no_stale_files(void **st)
{
    (void)st;
    put("fc.ini", "[shift]\nstart = 3\nduration = 1\n[input]\nlaunch_s = 1\n"
                  "[sim]\nend = 6\noutput_dt = 0.01\n[case.a]\nsim.max_steps = 100000\n"
                  "[case.b]\nsim.max_steps = 100000\n");
    assert_int_equal(tu_sh("%s run %s/fc.ini -o %s/fc --quiet", tu_tool(), dir, dir), 0);
    assert_true(exists("fc/cases/b/scenario.ini"));
    put("fc.ini", "[shift]\nstart = 3\nduration = 1\n[input]\nlaunch_s = 1\n"
                  "[sim]\nend = 6\noutput_dt = 0.01\n[case.a]\nsim.max_steps = 100000\n"
                  "[case.b]\nsim.max_steps = 20\n");
    assert_int_equal(tu_sh("%s run %s/fc.ini -o %s/fc --quiet 2>/dev/null", tu_tool(), dir, dir),
                     3);
    assert_true(exists("fc/cases/a/scenario.ini"));
    assert_false(exists("fc/cases/b/scenario.ini"));
    assert_false(exists("fc/cases/b/trajectory.csv"));
    assert_false(exists("fc/cases/b/metrics.json"));
}

/* An output that is (or contains) the input it compares against is refused
** before anything is written. */
static void test_output_is_the_baseline(void **st)
{
    (void)st;
    put("ob.ini", "[shift]\nstart = 3\nduration = 1\n[input]\nlaunch_s = 1\n"
                  "[sim]\nend = 6\noutput_dt = 0.01\n");
    assert_int_equal(tu_sh("%s run %s/ob.ini -o %s/ob --quiet", tu_tool(), dir, dir), 0);
    double t0 = mtime_of("ob/manifest.json");
    static const char *const forms[] = {"%s/ob", "%s/ob/", "%s/ob/../ob", "%s"};
    for (size_t i = 0; i < sizeof forms / sizeof *forms; i++) {
        char out[600];
        snprintf(out, sizeof out, forms[i], dir);
        assert_int_equal(tu_sh("%s report %s/ob.ini -o %s --baseline %s/ob --quiet "
                               "--no-animation 2>/dev/null", tu_tool(), dir, out, dir), 2);
        assert_int_equal(tu_sh("%s compare %s/ob %s/ob -o %s --quiet 2>/dev/null", tu_tool(), dir,
                               dir, out), 2);
    }
    assert_true(mtime_of("ob/manifest.json") == t0);
    assert_false(exists("ob/index.html"));
}

/* }============================================================================ */

/* {================== 4. silent truncation and ignored input ================== */

/* Runs cmd, returns its exit status and its stderr+stdout in out (static). */
static int run_capture(const char *cmd, const char **out)
{
    static char *buf;
    free(buf);
    buf = NULL;
    char log[600];
    snprintf(log, sizeof log, "%s/capture.log", dir);
    int rc = tu_sh("timeout 60 %s > %s 2>&1", cmd, log);
    sl_err e = {0};
    buf = sl_read_file(log, 1u << 26, NULL, &e);
    *out = buf ? buf : "";
    return rc;
}

static void expect_msg(const char *cmd, int code, const char *needle)
{
    const char *o;
    int rc = run_capture(cmd, &o);
    if (rc != code || (needle && !strstr(o, needle)))
        fail_msg("%s: exit %d (expected %d), output:\n%s\n(expected '%s')", cmd, rc, code, o,
                 needle ? needle : "");
}

static void test_no_list_drops_input(void **st)
{
    (void)st;
    char cmd[1400], vals[1200] = "";
    for (int i = 1; i <= 100; i++)
        snprintf(vals + strlen(vals), sizeof vals - strlen(vals), "%s%d", i > 1 ? ", " : "", i);
    /* 100 swept values, allowed by sim.max_cases: 100 cases, not 64 */
    char text[4000];
    snprintf(text, sizeof text, "[shift]\nstart = 3\nduration = 1\n[sim]\nend = 6\nmax_cases = 200\n"
             "[case.a]\nscale.damping = %s\n", vals);
    put("sw100.ini", text);
    snprintf(cmd, sizeof cmd, "%s check %s/sw100.ini", tu_tool(), dir);
    expect_msg(cmd, 0, "100 case(s)");
    /* 100 x 100: the cap message counts 10000, not 4096 */
    snprintf(text, sizeof text, "[shift]\nstart = 3\nduration = 1\n[sim]\nend = 6\nmax_cases = 200\n"
             "[case.a]\nscale.damping = %s\nscale.stiffness = %s\n", vals, vals);
    put("sw10k.ini", text);
    snprintf(cmd, sizeof cmd, "%s check %s/sw10k.ini", tu_tool(), dir);
    expect_msg(cmd, 2, "expands to 10000 cases");
    /* two long case names are not cut into a bogus duplicate */
    put("long.ini", "[shift]\nstart = 3\nduration = 1\n"
                    "[case.aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa1]\nscale.damping = 1\n"
                    "[case.aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa2]\nscale.damping = 2\n");
    snprintf(cmd, sizeof cmd, "%s check %s/long.ini", tu_tool(), dir);
    expect_msg(cmd, 2, "long.ini:4: section name longer than 49");
    /* a sweep making a case name longer than a file name is an error, not a cut */
    put("longv.ini", "[shift]\nstart = 3\nduration = 1\n[case.aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa]\n"
                     "scale.damping = 0.12345678901234567890123456789, 2\n");
    snprintf(cmd, sizeof cmd, "%s check %s/longv.ini", tu_tool(), dir);
    expect_msg(cmd, 2, "longv.ini:5: case.aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa.scale.damping: case name");
    /* more keys in one case section than a case records: an error */
    char many[2000] = "[shift]\nstart = 3\nduration = 1\n[case.m]\n";
    static const char *const keys[] = {"scale.damping", "scale.stiffness", "scale.inertia",
                                       "sim.rtol", "sim.max_step", "sim.max_steps", "sim.end",
                                       "sim.output_dt", "shift.start", "shift.duration",
                                       "input.launch_s", "sim.atol_speed", "sim.atol_torque",
                                       "sim.max_samples", "sim.max_cases", "clutch.tau_s",
                                       "input.scheme"};
    static const char *const vals17[] = {"1", "1", "1", "1e-6", "0.05", "500000", "20", "0.001",
                                         "10", "2", "3", "1e-3", "1", "2000000", "64", "0", "A"};
    for (int i = 0; i < 17; i++)
        snprintf(many + strlen(many), sizeof many - strlen(many), "%s = %s\n", keys[i], vals17[i]);
    put("many.ini", many);
    snprintf(cmd, sizeof cmd, "%s check %s/many.ini", tu_tool(), dir);
    expect_msg(cmd, 2, "more than 16 keys");
    /* a pulse with 1000 edges: every edge reaches the solver (the list was cut
    ** at 256 and the rest of the pulses were stepped over). w' = u - w from
    ** rest with a 50 % duty cycle: w(1) = 0.5 (1 - e^-1) = 0.316 */
    put("pulse.bg", "signal u = pulse amplitude=1 width=50 period=0.002\nSe src sig=u\n1 j\n"
                    "I m 1\nR r 1\nbond src -> j\nbond j -> m\nbond j -> r\nout w = flow(m)\n");
    put("pulse.ini", "[model]\nnetlist = pulse.bg\n[sim]\nend = 1\noutput_dt = 0.001\n"
                     "[input]\nspeed_rad_s = 1\nlaunch_s = 0.01\n[shift]\nstart = 0.05\n"
                     "duration = 0.05\n");
    snprintf(cmd, sizeof cmd, "%s run %s/pulse.ini -o %s/pulse --quiet", tu_tool(), dir, dir);
    expect_msg(cmd, 0, NULL);
    char *t = slurp("pulse/cases/baseline/trajectory.csv");
    assert_non_null(t);
    const char *last = strstr(t, "\n1,");
    assert_non_null(last);
    double w1 = atof(last + 3);
    if (!(w1 > 0.311 && w1 < 0.321)) fail_msg("w(1) = %g, expected 0.316 +- 0.005", w1);
    free(t);
}

static void test_line_ends_and_special_inputs(void **st)
{
    (void)st;
    char cmd[1400];
    /* CR-only line ends: read as lines, not as an empty file running the defaults */
    put("cr.ini", "[shift]\rstart = 3\rduration = 1\r[sim]\rend = 7\r");
    snprintf(cmd, sizeof cmd, "%s check %s/cr.ini", tu_tool(), dir);
    expect_msg(cmd, 0, "end = 7 ");
    put("crbad.ini", "[shift]\rstart = 3\rdurration = 1\r");
    snprintf(cmd, sizeof cmd, "%s check %s/crbad.ini", tu_tool(), dir);
    expect_msg(cmd, 2, "crbad.ini:3: shift.durration");
    put("zcr.bg", "Se src 10\r1 j\rR r 2\rbond src -> j\rbond j -> r\rout f = flow(r)\r");
    put("zcr.ini", "[model]\nnetlist = zcr.bg\n" NL_SIM);
    snprintf(cmd, sizeof cmd, "%s run %s/zcr.ini -o %s/zcr --quiet", tu_tool(), dir, dir);
    expect_msg(cmd, 0, NULL);
    char *t = slurp("zcr/cases/baseline/trajectory.csv");
    assert_non_null(t);
    assert_non_null(strstr(t, "time_s,f\n0,5\n"));
    free(t);
    /* FIFOs as the scenario, as its base and as a netlist: refused, never blocking */
    char p[600];
    snprintf(p, sizeof p, "%s/fifo.ini", dir);
    assert_int_equal(mkfifo(p, 0644), 0);
    snprintf(cmd, sizeof cmd, "%s check %s", tu_tool(), p);
    expect_msg(cmd, 2, "not a regular file");
    put("withbase.ini", "base = fifo.ini\n[shift]\nstart = 3\n");
    snprintf(cmd, sizeof cmd, "%s check %s/withbase.ini", tu_tool(), dir);
    expect_msg(cmd, 2, "not a regular file");
    snprintf(p, sizeof p, "%s/fifo.bg", dir);
    assert_int_equal(mkfifo(p, 0644), 0);
    put("fifonl.ini", "[model]\nnetlist = fifo.bg\n" NL_SIM);
    snprintf(cmd, sizeof cmd, "%s run %s/fifonl.ini -o %s/fifonl --quiet", tu_tool(), dir, dir);
    expect_msg(cmd, 2, "not a regular file");
}

/* check refuses what report would refuse, before any run */
static void test_check_validates_what_report_will(void **st)
{
    (void)st;
    char cmd[1400];
    static const struct {
        const char *extra, *needle;
    } bad[] = {
        {"[figure.f]\ncases = nosuch\nsignals = output_rad_s\n", "unknown case 'nosuch'"},
        {"[figure.f]\ncases = baseline\nsignals = output_rad_s\ntitle = <b>x\n", "invalid markup"},
        {"[figure.f]\ncases = baseline\nsignals = output_rdd_s\n", "unknown signal"},
        {"[animation]\nmax_frames = 0\n", "animation.max_frames"},
        {"[animation]\nheight = 20\n", "animation.height"},
        {"[animation]\nvideo = webp, avi\n", "unknown format 'avi'"},
        {"[animation]\nvideo = webm\n", "animation.video: unknown format 'webm'"},
        {"[animation]\nsize = 3840x2160\nmax_pixels = 100000\n", "above animation.max_pixels"},
        {"[animation]\nfps = 240\nmax_frames = 10\n", "animation.max_frames"},
        {"[limits]\novershot_pct = 1\n", "did you mean limits.overshoot_pct"},
        {"[report]\ntitel = x\n", "did you mean report.title"},
        {"[model]\nmodal_a = 1\n", "did you mean model.modal_at"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof *bad; i++) {
        char text[1200];
        snprintf(text, sizeof text, "[shift]\nstart = 3\nduration = 1\n[input]\nlaunch_s = 1\n"
                 "[sim]\nend = 6\n%s", bad[i].extra);
        put("chk.ini", text);
        snprintf(cmd, sizeof cmd, "%s check %s/chk.ini", tu_tool(), dir);
        expect_msg(cmd, 2, bad[i].needle);
    }
}

/* Every flag and key is honoured or an error */
static void test_every_flag_honoured_or_refused(void **st)
{
    (void)st;
    char cmd[1400];
    put("fl.ini", "[shift]\nstart = 3\nduration = 1\n[input]\nlaunch_s = 1\n"
                  "[sim]\nend = 6\noutput_dt = 0.01\n"
                  "[figure.f]\ncases = baseline\nsignals = output_rad_s\n");
    snprintf(cmd, sizeof cmd, "%s run %s/fl.ini -o %s/fl --quiet", tu_tool(), dir, dir);
    expect_msg(cmd, 0, NULL);
    static const struct {
        const char *args, *needle;
    } refused[] = {
        {"plot %s/fl -o %s/other", "-o does not apply"},
        {"run %s/fl.ini --baseline %s/fl", "--baseline does not apply"},
        {"run %s/fl.ini --outfoo %s/x", "unknown option '--outfoo'"},
        {"animate %s/fl --tol x=1 -o %s/y", "does not apply"},
        {"check %s/fl.ini -j 2 --dpi 100 -o %s/y", "does not apply"},
        {"compare %s/fl %s/fl --tol typo=0.1 -o /tmp/never_written", "tolerance typo"},
        {"check %s/fl.ini --set report.titel=x -o %s/z", "does not apply"},
        {"check %s/fl.ini --set report.titel=x%s", "did you mean report.title"},
        {"check %s/fl.ini --set animation.fpz=3%s", "did you mean animation.fps"},
    };
    for (size_t i = 0; i < sizeof refused / sizeof *refused; i++) {
        char args[800];
        snprintf(args, sizeof args, refused[i].args, dir, i == 7 || i == 8 ? "" : dir);
        snprintf(cmd, sizeof cmd, "%s %s --quiet", tu_tool(), args);
        expect_msg(cmd, 2, refused[i].needle);
    }
    /* --set compare.X reaches the comparison (and a name matching nothing is an error) */
    snprintf(cmd, sizeof cmd, "%s run %s/fl.ini -o %s/fl2 --quiet --set compare.x=1", tu_tool(),
             dir, dir);
    expect_msg(cmd, 0, NULL);
    snprintf(cmd, sizeof cmd, "%s compare %s/fl %s/fl2 -o %s/fld --quiet", tu_tool(), dir, dir, dir);
    expect_msg(cmd, 2, "tolerance x");
    /* run honours [limits]: a failed limit is exit 1 (README) */
    put("lim.ini", "[shift]\nstart = 3\nduration = 1\n[input]\nlaunch_s = 1\n"
                   "[sim]\nend = 6\noutput_dt = 0.01\n[limits]\novershoot_pct = 0.0001\n");
    snprintf(cmd, sizeof cmd, "%s run %s/lim.ini -o %s/lim --quiet", tu_tool(), dir, dir);
    expect_msg(cmd, 1, "limit failed: overshoot_pct");
    /* plot of a run whose trajectory is empty: an error, not "no data" */
    put("fl/cases/baseline/trajectory.csv", "time_s,output_rad_s\n");
    snprintf(cmd, sizeof cmd, "%s plot %s/fl --quiet", tu_tool(), dir);
    expect_msg(cmd, 2, "no data rows");
}

/* }============================================================================ */

/* {========================= 5. noise and reflection ========================= */

static void test_noise_and_reflection(void **st)
{
    (void)st;
    char cmd[1400];
    const char *o;
    /* a stiff netlist (1e-12 kg m^2 behind steps at t = 1e6 s): CVODES warns
    ** "t + h = t"; never printed raw, summarised unless --quiet */
    put("stiff.bg", "signal u = table 0 0 1e6 0 1e6 1 1.2e6 1 1.2e6 0\nSe src sig=u\n1 j\n"
                    "I m 1e-12\nR r 1\nbond src -> j\nbond j -> m\nbond j -> r\nout w = flow(m)\n");
    put("stiff.ini", "[model]\nnetlist = stiff.bg\n[sim]\nend = 2e6\noutput_dt = 10\nmax_step = 0\n"
                     "max_steps = 20000\n[input]\nspeed_rad_s = 1\nlaunch_s = 0.01\n"
                     "[shift]\nstart = 0.05\nduration = 0.05\n");
    snprintf(cmd, sizeof cmd, "%s run %s/stiff.ini -o %s/stiff --quiet", tu_tool(), dir, dir);
    run_capture(cmd, &o);
    assert_null(strstr(o, "CVODES WARNING"));
    assert_null(strstr(o, "t + h = t"));
    assert_true(strlen(o) < 400);
    snprintf(cmd, sizeof cmd, "%s run %s/stiff.ini -o %s/stiff", tu_tool(), dir, dir);
    run_capture(cmd, &o);
    assert_null(strstr(o, "CVODES WARNING"));
    if (!strstr(o, "solver warnings, first: CVODES CVode: Internal t = 1e+06"))
        fail_msg("no warning summary in:\n%s", o);
    /* a netlist path pointing at any file: refused, and no word of it quoted */
    put("secret.txt", "TOPSECRET-Word and more\n");
    put("sec.ini", "[model]\nnetlist = secret.txt\n" NL_SIM);
    snprintf(cmd, sizeof cmd, "%s run %s/sec.ini -o %s/sec", tu_tool(), dir, dir);
    expect_msg(cmd, 2, "model.netlist: a netlist is a .bg file");
    put("secret.bg", "root:x:0:0:TOPSECRET:/root:/bin/bash\n");
    put("sec2.ini", "[model]\nnetlist = secret.bg\n" NL_SIM);
    snprintf(cmd, sizeof cmd, "%s report %s/sec2.ini -o %s/sec2 --no-animation", tu_tool(), dir,
             dir);
    run_capture(cmd, &o);
    assert_null(strstr(o, "TOPSECRET"));
    char *m = slurp("sec2/manifest.json");
    assert_non_null(m);
    assert_null(strstr(m, "TOPSECRET"));
    free(m);
    m = slurp("sec2/index.html");
    if (m) assert_null(strstr(m, "TOPSECRET"));
    free(m);
    /* entities in a caption are escaped once in the page */
    put("cap.ini", "[shift]\nstart = 3\nduration = 1\n[input]\nlaunch_s = 1\n"
                   "[sim]\nend = 6\noutput_dt = 0.01\n[figure.f1]\ntitle = A &amp; B\n"
                   "caption = C &amp; D &lt;E&gt; &#955;\ncases = baseline\nsignals = output_rad_s\n");
    snprintf(cmd, sizeof cmd, "%s report %s/cap.ini -o %s/cap --quiet --no-animation", tu_tool(),
             dir, dir);
    expect_msg(cmd, 0, NULL);
    m = slurp("cap/index.html");
    assert_non_null(m);
    assert_null(strstr(m, "&amp;amp;"));
    assert_null(strstr(m, "&amp;lt;"));
    assert_non_null(strstr(m, "A &amp; B"));
    assert_non_null(strstr(m, "C &amp; D &lt;E&gt; \xce\xbb"));
    free(m);
    /* a hostile key in metrics.json (an ESC sequence) never reaches the terminal raw */
    char big[4000];
    snprintf(big, sizeof big, "%s run %s/cap.ini -o %s/h1 --quiet && cp -a %s/h1 %s/h2 && "
             "sed -i 's/\"overshoot_pct\": [-0-9.e]*/\"\\\\u001b[2J\\\\u001b]0;pwned\\\\u0007x\": 1/' "
             "%s/h1/cases/baseline/metrics.json && "
             "sed -i 's/\"overshoot_pct\": [-0-9.e]*/\"\\\\u001b[2J\\\\u001b]0;pwned\\\\u0007x\": 2/' "
             "%s/h2/cases/baseline/metrics.json", tu_tool(), dir, dir, dir, dir, dir, dir);
    assert_int_equal(tu_sh("%s", big), 0);
    snprintf(cmd, sizeof cmd, "%s compare %s/h1 %s/h2 -o %s/hd", tu_tool(), dir, dir, dir);
    run_capture(cmd, &o);
    assert_non_null(strstr(o, "\\x1b[2J")); /* the key is shown, escaped */
    for (const char *q = o; *q; q++)
        if ((unsigned char)*q < 0x20 && *q != '\n' && *q != '\t' && *q != '\r')
            fail_msg("raw control character 0x%02x in the output:\n%s", *q, o);
    /* an ESC in a path argument is escaped too */
    snprintf(cmd, sizeof cmd, "%s check '%s/no\033[31mfile.ini'", tu_tool(), dir);
    run_capture(cmd, &o);
    assert_non_null(strstr(o, "\\x1b[31m"));
    assert_null(strchr(o, '\033'));
    /* every message has a line: the sweep cap, two cases with one name */
    put("cap2.ini", "[shift]\nstart = 3\nduration = 1\n[sim]\nend = 6\nmax_cases = 2\n"
                    "[case.a]\nscale.damping = 1, 2, 3\n");
    snprintf(cmd, sizeof cmd, "%s check %s/cap2.ini", tu_tool(), dir);
    expect_msg(cmd, 2, "cap2.ini:8: case.a.scale.damping: the scenario expands to 3 cases");
    put("dup.ini", "[shift]\nstart = 3\nduration = 1\n[sim]\nend = 6\n[case.d]\nscale.damping = 1, 1\n");
    snprintf(cmd, sizeof cmd, "%s check %s/dup.ini", tu_tool(), dir);
    expect_msg(cmd, 2, "dup.ini:7: [case.d]: two cases are both named 'd_1'");
    run_capture(cmd, &o);
    assert_null(strstr(o, ":0:"));
}

/* }============================================================================ */

/* {=========================== 6. resource limits =========================== */

/* A chain of n inertias joined by springs and dampers (2n - 1 storage
** elements) as dir/name. */
static void chain_netlist(const char *name, int n)
{
    char p[600];
    snprintf(p, sizeof p, "%s/%s", dir, name);
    FILE *fp = fopen(p, "w");
    assert_non_null(fp);
    fprintf(fp, "Se src 1\n1 j0\nI m0 1\nbond src -> j0\nbond j0 -> m0\n");
    for (int i = 1; i < n; i++)
        fprintf(fp, "0 z%d\nC k%d 100\n1 j%d\nI m%d 1\nR r%d 0.1\nbond j%d -> z%d -> j%d\n"
                    "bond z%d -> k%d\nbond j%d -> m%d\nbond j%d -> r%d\n",
                i, i, i, i, i, i - 1, i, i, i, i, i, i, i, i);
    fprintf(fp, "out w = flow(m%d)\n", n - 1);
    fclose(fp);
}

static void test_netlist_size_caps(void **st)
{
    (void)st;
    char cmd[1400];
    /* 20 000 inertias (39 999 states): refused at once naming the key, not
    ** an out-of-memory abort or minutes of dense algebra */
    chain_netlist("c20k.bg", 20000);
    put("c20k.ini", "[model]\nnetlist = c20k.bg\n" NL_SIM);
    static const char *const cmds[] = {"check %s/c20k.ini", "model %s/c20k.ini",
                                       "run %s/c20k.ini -o %s/c20k --quiet",
                                       "report %s/c20k.ini -o %s/c20kr --quiet"};
    for (size_t i = 0; i < sizeof cmds / sizeof *cmds; i++) {
        char args[700];
        snprintf(args, sizeof args, cmds[i], dir, dir);
        snprintf(cmd, sizeof cmd, "%s %s", tu_tool(), args);
        time_t t0 = time(NULL);
        expect_msg(cmd, 2, "raise model.max_states");
        assert_true(time(NULL) - t0 < 30);
    }
    /* the key raises the cap; a second key caps elements + bonds */
    chain_netlist("c300.bg", 300); /* 599 storage elements */
    put("c300.ini", "[model]\nnetlist = c300.bg\n" NL_SIM);
    snprintf(cmd, sizeof cmd, "%s check %s/c300.ini --set model.max_states=500", tu_tool(), dir);
    expect_msg(cmd, 2, "more than model.max_states = 500");
    snprintf(cmd, sizeof cmd, "%s check %s/c300.ini --set model.max_states=600", tu_tool(), dir);
    expect_msg(cmd, 0, "1 case(s)");
    snprintf(cmd, sizeof cmd, "%s check %s/c300.ini --set model.max_elements=100", tu_tool(), dir);
    expect_msg(cmd, 2, "raise model.max_elements");
    snprintf(cmd, sizeof cmd, "%s check %s/c300.ini --set model.max_states=many", tu_tool(), dir);
    expect_msg(cmd, 2, "model.max_states: expected a whole number");
    /* model of the 599-state chain (under the default cap) finishes */
    snprintf(cmd, sizeof cmd, "%s model %s/c300.ini", tu_tool(), dir);
    expect_msg(cmd, 0, "modal analysis");
}

/* }============================================================================ */

static int setup(void **st)
{
    (void)st;
    return tu_mkdtemp(dir, sizeof dir, "sl_hostile");
}

static int teardown(void **st)
{
    (void)st;
    return getenv("KEEP_TEST_OUTPUT") ? 0 : tu_rmrf(dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_zero_state_netlists),
        cmocka_unit_test(test_every_shipped_scenario_reports),
        cmocka_unit_test(test_figure_on_netlist_columns),
        cmocka_unit_test(test_report_all_cases_fail),
        cmocka_unit_test(test_reader_caps_cover_writer_caps),
        cmocka_unit_test(test_special_file_matrix),
        cmocka_unit_test(test_sweep_only_ours),
        cmocka_unit_test(test_killed_rerun),
        cmocka_unit_test(test_failed_case_leaves_no_stale_files),
        cmocka_unit_test(test_output_is_the_baseline),
        cmocka_unit_test(test_no_list_drops_input),
        cmocka_unit_test(test_line_ends_and_special_inputs),
        cmocka_unit_test(test_check_validates_what_report_will),
        cmocka_unit_test(test_every_flag_honoured_or_refused),
        cmocka_unit_test(test_noise_and_reflection),
        cmocka_unit_test(test_netlist_size_caps),
    };
    if (getenv("HOSTILE_ONLY")) cmocka_set_test_filter(getenv("HOSTILE_ONLY"));
    return cmocka_run_group_tests_name("hostile", tests, setup, teardown);
}
