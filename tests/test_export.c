/*
** test_export.c -- `shiftlab export` (src/export.c): the generated Python and
** Octave scripts, and their cross-validation against the engine.
**
** Problem: the baseline case (launch 0 -> 628 rad/s over 2 s, low gear held
** by the one-way clutch, upshift at 10 s over 2 s by the ring-carrier clutch)
** exported to Python/SciPy (solve_ivp, BDF) and to Octave (ode15s), each run
** with the case's own tolerances.
**
** Expected: the output speed of the exported script agrees with shiftlab's
** (run_case_mem, same case) to 0.1 % at every sample away from events, i.e.
** not within 20 ms of a schedule breakpoint (launch end, shift start, the
** capacity kinks), the lock-up or a clutch/one-way-clutch mode change in
** either trajectory. At the very start of the launch, where the output is
** below 50 rad/s (the first 0.3 s), the bound is 0.1 % of 50 rad/s: there
** both integrators' global error at rtol 1e-6 / atol 1e-3 rad/s is of that
** size (a run at rtol 1e-10 differs from either by 0.03-0.08 rad/s).
** Python needs python3 with SciPy (Debian python3-scipy), Octave needs
** `octave`; each check is skipped, with a message, when its tool is absent.
** The Octave run is shortened to sim.end = 14 s (still launch, low gear,
** shift and 2 s of high gear) to keep the suite fast.
**
** The exported C program (CVODES, integrated as sim.c does) is built with
** `cc` and the Debian SUNDIALS libraries alone and must agree with the engine
** in every column to 1e-6 of the column's range at every sample, events
** included: the baseline case and the paper's Scheme B case (speed-governed
** motor, feed-forward torque schedule).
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
#include "export.h"
#include "testutil.h"
#include "gb_desc.h"
#include "run.h"

#define BASELINE "scenarios/baseline.ini"
#define FLOOR_RAD_S 50.0
#define REL_TOL 1e-3
#define EVENT_WINDOW_S 0.02

typedef struct traj {
    double *t, *out, *clm, *owm;
    int n, cap;
} traj;

static void traj_add(traj *T, double t, double out, double clm, double owm)
{
    if (T->n == T->cap) {
        T->cap = T->cap ? 2 * T->cap : 4096;
        T->t = realloc(T->t, sizeof(double) * (size_t)T->cap);
        T->out = realloc(T->out, sizeof(double) * (size_t)T->cap);
        T->clm = realloc(T->clm, sizeof(double) * (size_t)T->cap);
        T->owm = realloc(T->owm, sizeof(double) * (size_t)T->cap);
        assert_non_null(T->t);
        assert_non_null(T->out);
        assert_non_null(T->clm);
        assert_non_null(T->owm);
    }
    T->t[T->n] = t;
    T->out[T->n] = out;
    T->clm[T->n] = clm;
    T->owm[T->n] = owm;
    T->n++;
}

static void traj_free(traj *T)
{
    free(T->t);
    free(T->out);
    free(T->clm);
    free(T->owm);
    memset(T, 0, sizeof *T);
}

static void on_row(void *ctx, const double *row)
{
    traj_add(ctx, row[GB_T], row[GB_OUT], row[GB_CL_MODE], row[GB_OWC_MODE]);
}

/* Reads time_s, output_rad_s and the mode columns of a trajectory CSV. */
static int read_csv(const char *path, traj *T)
{
    FILE *fp = fopen(path, "r");
    if (!fp) return -1;
    static char line[8192];
    int col[4] = {-1, -1, -1, -1};
    static const char *const want[4] = {"time_s", "output_rad_s", "clutch_mode", "owc_mode"};
    if (!fgets(line, sizeof line, fp)) {
        fclose(fp);
        return -1;
    }
    int k = 0;
    for (char *s = strtok(line, ",\r\n"); s; s = strtok(NULL, ",\r\n"), k++)
        for (int j = 0; j < 4; j++)
            if (strcmp(s, want[j]) == 0) col[j] = k;
    for (int j = 0; j < 4; j++)
        if (col[j] < 0) {
            fclose(fp);
            return -1;
        }
    while (fgets(line, sizeof line, fp)) {
        double v[4] = {NAN, NAN, NAN, NAN};
        char *s = line;
        for (k = 0; s && *s && *s != '\n'; k++) {
            char *end;
            double x = strtod(s, &end);
            for (int j = 0; j < 4; j++)
                if (col[j] == k) v[j] = x;
            s = strchr(end, ',');
            if (s) s++;
        }
        traj_add(T, v[0], v[1], v[2], v[3]);
    }
    fclose(fp);
    return 0;
}

static scenario *load_case(const char *const *sets, int nsets)
{
    sl_err e = {0};
    scenario *s = sc_load(BASELINE, sets, nsets, &e);
    if (!s) fail_msg("%s", e.msg);
    return s;
}

/* Times near which samples are not compared. */
static int event_times(const sc_case *c, const run_metrics *m, const traj *a, const traj *b,
                       double *ev, int max)
{
    int n = 0;
    gb_model *M = calloc(1, sizeof *M);
    sl_err e = {0};
    assert_int_equal(gb_model_build(&c->P.gb, M, &e), 0);
    for (int i = 0; i < M->nbreaks && n < max; i++) ev[n++] = M->breaks[i];
    gb_model_free(M);
    free(M);
    if (n < max) ev[n++] = 0;
    if (n < max && isfinite(m->shift_start)) ev[n++] = m->shift_start;
    if (n < max && isfinite(m->lockup_time)) ev[n++] = m->lockup_time;
    const traj *tr[2] = {a, b};
    for (int k = 0; k < 2; k++)
        for (int i = 1; i < tr[k]->n && n < max; i++)
            if (tr[k]->clm[i] != tr[k]->clm[i - 1] || tr[k]->owm[i] != tr[k]->owm[i - 1])
                ev[n++] = tr[k]->t[i];
    return n;
}

/* Compares peer against ref; returns the largest relative error away from
** events (of the value, or of FLOOR_RAD_S below it) and counts samples. */
static double compare(const traj *ref, const traj *peer, const double *ev, int nev,
                      int *ncompared, double *worst_t)
{
    assert_int_equal(ref->n, peer->n);
    double worst = 0;
    *ncompared = 0;
    *worst_t = NAN;
    for (int i = 0; i < ref->n; i++) {
        assert_true(fabs(ref->t[i] - peer->t[i]) < 1e-9);
        int near = 0;
        for (int k = 0; k < nev && !near; k++) near = fabs(ref->t[i] - ev[k]) <= EVENT_WINDOW_S;
        if (near) continue;
        double den = fmax(fabs(ref->out[i]), FLOOR_RAD_S);
        double rel = fabs(peer->out[i] - ref->out[i]) / den;
        if (!(rel <= worst) || isnan(rel)) {
            worst = isnan(rel) ? INFINITY : rel;
            *worst_t = ref->t[i];
        }
        (*ncompared)++;
    }
    return worst;
}

/* The interpreter to run exported Python with: $PYTHON, python3, then
** /usr/bin/python3 (Debian's, with python3-scipy), whichever imports scipy. */
static const char *find_python(void)
{
    static char found[512];
    const char *cand[3] = {getenv("PYTHON"), "python3", "/usr/bin/python3"};
    for (int i = 0; i < 3; i++) {
        if (!cand[i] || !*cand[i]) continue;
        char cmd[700];
        snprintf(cmd, sizeof cmd, "'%s' -c 'import scipy.integrate' >/dev/null 2>&1", cand[i]);
        if (system(cmd) == 0) {
            snprintf(found, sizeof found, "%s", cand[i]);
            return found;
        }
    }
    return NULL;
}

static int have_octave(void)
{
    return system("octave --version >/dev/null 2>&1") == 0;
}

static char *tmpdir(void)
{
    char tmpl[] = "/tmp/shiftlab_export_XXXXXX";
    char *d = mkdtemp(tmpl);
    assert_non_null(d);
    return strdup(d);
}

static void rm_rf(const char *dir)
{
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (system(cmd) != 0) fprintf(stderr, "test_export: could not remove %s\n", dir);
}

/* Exports case c in lang, runs it with runner (printf format with the script
** and the CSV paths) and checks it against run_case_mem. */
static void crossval(const sc_case *c, int lang, const char *runner, const char *what)
{
    char *dir = tmpdir();
    char script[600], csv[600], cmd[2400];
    snprintf(script, sizeof script, "%s/%s.%s", dir, c->id, lang == EXPORT_PYTHON ? "py" : "m");
    snprintf(csv, sizeof csv, "%s/trajectory.csv", dir);
    sl_buf b = {0};
    sl_err e = {0};
    assert_int_equal(export_case(c, lang, &b, &e), 0);
    assert_int_equal(sl_write_file_atomic(script, b.data, b.len, &e), 0);
    sl_buf_free(&b);
    char run[1300];
    snprintf(run, sizeof run, runner, script, csv);
    snprintf(cmd, sizeof cmd, "cd '%s' && %s > '%s/stats.json' 2> '%s/stderr.txt'", dir, run, dir,
             dir);
    double t0 = sl_wall_time();
    int rc = system(cmd);
    double wall = sl_wall_time() - t0;
    if (rc != 0) {
        char err[700];
        snprintf(err, sizeof err, "%s/stderr.txt", dir);
        char *txt = sl_read_file(err, 1 << 20, NULL, &e);
        fail_msg("%s export failed to run (status %d): %s", what, rc, txt ? txt : "?");
    }
    traj peer = {0}, ref = {0};
    assert_int_equal(read_csv(csv, &peer), 0);
    run_metrics m;
    assert_int_equal(run_case_mem(c, &m, on_row, &ref, &e), 0);
    double ev[128];
    int nev = event_times(c, &m, &ref, &peer, ev, 128);
    int ncmp;
    double wt;
    double worst = compare(&ref, &peer, ev, nev, &ncmp, &wt);
    /* the same excluding the low-speed start, as a plain relative error */
    double worst_rel = 0;
    for (int i = 0; i < ref.n; i++) {
        int near = 0;
        for (int k = 0; k < nev && !near; k++) near = fabs(ref.t[i] - ev[k]) <= EVENT_WINDOW_S;
        if (!near && fabs(ref.out[i]) >= FLOOR_RAD_S)
            worst_rel = fmax(worst_rel, fabs(peer.out[i] - ref.out[i]) / fabs(ref.out[i]));
    }
    fprintf(stderr,
            "test_export: %s: %d of %d samples away from %d events: output speed within "
            "%.4f %% (worst at t = %.3f s; %.4f %% where |w| >= %.0f rad/s); run %.2f s wall\n",
            what, ncmp, ref.n, nev, 100 * worst, wt, 100 * worst_rel, FLOOR_RAD_S, wall);
    assert_true(ncmp > ref.n / 2);
    if (!(worst <= REL_TOL))
        fail_msg("%s: output speed differs by %.4f %% at t = %.4f s (bound %.2f %%)", what,
                 100 * worst, wt, 100 * REL_TOL);
    traj_free(&peer);
    traj_free(&ref);
    rm_rf(dir);
    free(dir);
}

/* ---- tests ---------------------------------------------------------------- */

static void test_lang_names(void **state)
{
    (void)state;
    assert_int_equal(export_lang("python"), EXPORT_PYTHON);
    assert_int_equal(export_lang("octave"), EXPORT_OCTAVE);
    assert_int_equal(export_lang("matlab"), EXPORT_OCTAVE);
    assert_int_equal(export_lang("c"), EXPORT_C);
    assert_int_equal(export_lang("fortran"), 0);
    assert_int_equal(export_lang(NULL), 0);
}

static void test_bad_language(void **state)
{
    (void)state;
    scenario *s = load_case(NULL, 0);
    sl_buf b = {0};
    sl_err e = {0};
    assert_int_equal(export_case(&s->cases[0], 99, &b, &e), -1);
    assert_int_equal(e.code, SL_EXIT_INPUT);
    assert_non_null(strstr(e.msg, "language"));
    sl_buf_free(&b);
    sc_free(&s);
}

/* The scripts name every state with its unit, carry the laws with their
** modes and the schedule, and use the case's tolerances. */
static void test_script_contents(void **state)
{
    (void)state;
    scenario *s = load_case(NULL, 0);
    const sc_case *c = &s->cases[0];
    static const char *const common[] = {"p_J_sun", "q_K_m1", "z_OWC_ratchet_angle",
                                         "N*m*s", "CL_event", "OWC_event", "clutch_capacity",
                                         "input_speed", "output_rad_s", "owc_mode", "z_sun = 54"};
    for (int lang = EXPORT_PYTHON; lang <= EXPORT_OCTAVE; lang++) {
        sl_buf b = {0};
        sl_err e = {0};
        assert_int_equal(export_case(c, lang, &b, &e), 0);
        assert_non_null(b.data);
        for (size_t i = 0; i < sizeof common / sizeof common[0]; i++)
            if (!strstr(b.data, common[i]))
                fail_msg("%s script lacks '%s'", lang == EXPORT_PYTHON ? "Python" : "Octave",
                         common[i]);
        if (lang == EXPORT_PYTHON) {
            assert_non_null(strstr(b.data, "solve_ivp("));
            assert_non_null(strstr(b.data, "RTOL = 1e-06"));
            assert_non_null(strstr(b.data, "def model(t, x, what=0):"));
        } else {
            assert_non_null(strstr(b.data, "ode15s("));
            assert_non_null(strstr(b.data, "RTOL = 1e-06;"));
            assert_non_null(strstr(b.data, "function r = model(t, x, what)"));
        }
        sl_buf_free(&b);
    }
    sc_free(&s);
}

static void test_python_crossval(void **state)
{
    (void)state;
    const char *py = find_python();
    if (!py) {
        TU_SKIP_MISSING_TOOL("python3-scipy", "Python cross-validation: no python3 with SciPy");
    }
    scenario *s = load_case(NULL, 0);
    char runner[700];
    snprintf(runner, sizeof runner, "'%s' '%%s' -o '%%s' --stats", py);
    crossval(&s->cases[0], EXPORT_PYTHON, runner, "Python/SciPy BDF");
    sc_free(&s);
}

static void test_octave_crossval(void **state)
{
    (void)state;
    if (!have_octave()) {
        TU_SKIP_MISSING_TOOL("octave", "Octave cross-validation: octave is not installed");
    }
    const char *sets[] = {"sim.end=14"};
    scenario *s = load_case(sets, 1);
    crossval(&s->cases[0], EXPORT_OCTAVE, "octave --no-gui -q '%s' -o '%s' --stats",
             "Octave ode15s");
    sc_free(&s);
}

/* ---- the exported C program ------------------------------------------------ */

typedef struct rows {
    double *v;
    long n, cap;
} rows;

static void on_full_row(void *ctx, const double *row)
{
    rows *R = ctx;
    if (R->n == R->cap) {
        R->cap = R->cap ? 2 * R->cap : 4096;
        R->v = realloc(R->v, sizeof(double) * GB_NCOLS * (size_t)R->cap);
        assert_non_null(R->v);
    }
    memcpy(R->v + R->n * GB_NCOLS, row, sizeof(double) * GB_NCOLS);
    R->n++;
}

/* Exports case c as C, builds it with cc and SUNDIALS, runs it and compares
** every column with run_case_mem's rows: |diff| <= 1e-6 * range. */
static void c_crossval(const sc_case *c)
{
    char *dir = tmpdir();
    char src[600], exe[600], csv[600], cmd[3000];
    snprintf(src, sizeof src, "%s/%s.c", dir, c->id);
    snprintf(exe, sizeof exe, "%s/%s", dir, c->id);
    snprintf(csv, sizeof csv, "%s/trajectory.csv", dir);
    sl_buf b = {0};
    sl_err e = {0};
    assert_int_equal(export_case(c, EXPORT_C, &b, &e), 0);
    assert_non_null(strstr(b.data, "CVodeGetDky"));
    assert_null(strstr(b.data, "shiftlab.h"));
    assert_int_equal(sl_write_file_atomic(src, b.data, b.len, &e), 0);
    sl_buf_free(&b);
    snprintf(cmd, sizeof cmd,
             "cc -O2 -o '%s' '%s' -lsundials_cvodes -lsundials_nvecserial "
             "-lsundials_sunmatrixdense -lsundials_sunlinsoldense -lm 2> '%s/cc.txt' && "
             "'%s' -o '%s' --stats > '%s/stats.json'",
             exe, src, dir, exe, csv, dir);
    int rc = system(cmd);
    if (rc != 0) {
        char err[700];
        snprintf(err, sizeof err, "%s/cc.txt", dir);
        char *txt = sl_read_file(err, 1 << 20, NULL, &e);
        fail_msg("exported C of %s failed to build or run (status %d): %s", c->id, rc,
                 txt ? txt : "?");
    }
    sl_table T = {0};
    if (sl_table_read(csv, &T, &e) != 0) fail_msg("%s", e.msg);
    assert_int_equal(T.ncols, GB_NCOLS);
    for (int k = 0; k < GB_NCOLS; k++) assert_string_equal(T.names[k], GB_COLUMNS[k]);
    rows R = {0};
    run_metrics m;
    assert_int_equal(run_case_mem(c, &m, on_full_row, &R, &e), 0);
    assert_int_equal((long)T.nrows, R.n);
    double worst = 0;
    int wcol = 0;
    for (int k = 0; k < GB_NCOLS; k++) {
        double lo = INFINITY, hi = -INFINITY, err = 0;
        for (long i = 0; i < R.n; i++) {
            double v = R.v[i * GB_NCOLS + k];
            lo = fmin(lo, v);
            hi = fmax(hi, v);
        }
        double range = hi > lo ? hi - lo : 1;
        for (long i = 0; i < R.n; i++) {
            double d = fabs(sl_table_at(&T, i, k) - R.v[i * GB_NCOLS + k]) / range;
            if (!(d <= err)) err = isnan(d) ? INFINITY : d;
        }
        if (!(err <= 1e-6))
            fail_msg("exported C, case %s: %s differs by %.3g of its range (bound 1e-6)", c->id,
                     GB_COLUMNS[k], err);
        if (err > worst) {
            worst = err;
            wcol = k;
        }
    }
    fprintf(stderr, "test_export: C/CVODES %s: %ld rows, %d columns, worst %.3g of range (%s)\n",
            c->id, R.n, GB_NCOLS, worst, GB_COLUMNS[wcol]);
    free(R.v);
    sl_table_free(&T);
    rm_rf(dir);
    free(dir);
}

static void test_c_crossval(void **state)
{
    (void)state;
    scenario *s = load_case(NULL, 0);
    c_crossval(&s->cases[0]);
    sc_free(&s);
    sl_err e = {0};
    s = sc_load("scenarios/paper.ini", NULL, 0, &e);
    if (!s) fail_msg("%s", e.msg);
    const sc_case *c = NULL;
    for (int i = 0; i < s->ncases; i++)
        if (s->cases[i].P.gb.scheme == 'B') c = &s->cases[i];
    assert_non_null(c);
    c_crossval(c);
    sc_free(&s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_lang_names),
        cmocka_unit_test(test_bad_language),
        cmocka_unit_test(test_script_contents),
        cmocka_unit_test(test_python_crossval),
        cmocka_unit_test(test_octave_crossval),
        cmocka_unit_test(test_c_crossval),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
