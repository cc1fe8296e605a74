/*
** refresult.c -- Modelica results as baselines, compared by csv-compare's
** tube (see refresult.h for the exact definition).
*/
#include "refresult.h"

#include <fnmatch.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "matfile.h"
#include "rundir.h"

static int ends_with(const char *s, const char *suf)
{
    size_t a = strlen(s), b = strlen(suf);
    return a >= b && strcmp(s + a - b, suf) == 0;
}

int ref_read(const char *path, sl_table *t, sl_err *e)
{
    if (ends_with(path, ".mat") || ends_with(path, ".MAT")) return mat_read_dsres(path, t, NULL, e);
    return rd_table_read(path, t, e); /* a report's trajectory.csv.gz too */
}

static int time_col(const sl_table *t)
{
    static const char *names[] = {"time", "Time", "time_s", NULL};
    for (int i = 0; names[i]; i++) {
        int c = sl_table_col(t, names[i]);
        if (c >= 0) return c;
    }
    return -1;
}

static int is_time_name(const char *s)
{
    return !strcmp(s, "time") || !strcmp(s, "Time") || !strcmp(s, "time_s");
}

/* Time must be finite and non-decreasing (repeated stamps are events). */
static int check_time(const sl_table *t, int tc, const char *path, sl_err *e)
{
    for (size_t i = 0; i < t->nrows; i++) {
        double v = sl_table_at(t, i, tc);
        if (!isfinite(v) || (i && v < sl_table_at(t, i - 1, tc)))
            return sl_seterr(e, SL_EXIT_INPUT, "%s: data row %zu: time %s", path, i + 1,
                             isfinite(v) ? "goes backwards" : "is not finite");
    }
    if (t->nrows < 2 || sl_table_at(t, t->nrows - 1, tc) <= sl_table_at(t, 0, tc))
        return sl_seterr(e, SL_EXIT_INPUT, "%s: needs at least two distinct time stamps", path);
    return 0;
}

/* Linear interpolation of (t, y) at x, clamped to the ends; at a repeated
** time stamp the later value. hint speeds up increasing x. */
static double interp(const double *t, const double *y, size_t n, double x, size_t *hint)
{
    if (x <= t[0]) return y[0];
    if (x >= t[n - 1]) return y[n - 1];
    size_t i = *hint < n - 1 ? *hint : n - 2;
    while (i > 0 && t[i] > x) i--;
    while (i + 1 < n - 1 && t[i + 1] <= x) i++;
    *hint = i;
    double dt = t[i + 1] - t[i];
    if (dt <= 0) return y[i + 1];
    return y[i] + (y[i + 1] - y[i]) * (x - t[i]) / dt;
}

void ref_tube(const double *rt, const double *ry, size_t n, const double *ct, const double *cy,
              size_t m, double tol, ref_curve *c)
{
    double t1 = rt[0], tn = rt[n - 1], T = tn - t1;
    double lo = INFINITY, hi = -INFINITY;
    for (size_t i = 0; i < n; i++)
        if (isfinite(ry[i])) {
            if (ry[i] < lo) lo = ry[i];
            if (ry[i] > hi) hi = ry[i];
        }
    c->ref_min = lo;
    c->ref_max = hi;
    c->tol = tol;
    c->dt = tol * (T + fabs(t1));
    double ratio = fmax(0.0004, (hi - lo + fabs(lo)) / T);
    c->dy = ratio * c->dt;
    c->n_points = c->n_outside = 0;
    c->max_excursion = c->moved = 0;
    c->worst_t = c->worst_ref = c->worst_ours = NAN;
    size_t start = 0, ha = 0, hb = 0, hm = 0;
    double worst_dev = -1;
    for (size_t j = 0; j < m; j++) {
        double t = ct[j], y = cy[j];
        if (!(t >= t1 && t <= tn)) continue;
        c->n_points++;
        double a = t - c->dt, b = t + c->dt;
        while (start < n && rt[start] < a) start++;
        double wlo = interp(rt, ry, n, a, &ha), whi = wlo;
        double ve = interp(rt, ry, n, b, &hb);
        if (ve < wlo) wlo = ve;
        if (ve > whi) whi = ve;
        for (size_t i = start; i < n && rt[i] <= b; i++) {
            if (ry[i] < wlo) wlo = ry[i];
            if (ry[i] > whi) whi = ry[i];
        }
        double up = whi + c->dy, dn = wlo - c->dy, exc = 0;
        if (!isfinite(y)) exc = INFINITY;
        else if (y > up) exc = y - up;
        else if (y < dn) exc = dn - y;
        double yr = interp(rt, ry, n, t, &hm);
        double dev = fabs(y - yr);
        if (exc > 0) c->n_outside++;
        if (exc > c->max_excursion || (c->max_excursion == 0 && dev > worst_dev)) {
            if (exc > c->max_excursion) c->max_excursion = exc;
            if (dev > worst_dev) worst_dev = dev;
            c->worst_t = t;
            c->worst_ref = yr;
            c->worst_ours = y;
        }
    }
    c->moved = c->dy > 0 ? c->max_excursion / c->dy : c->max_excursion;
    c->status = c->n_outside ? REF_FAIL : REF_PASS;
}

/* The run's trajectory: a file, or DIR/cases/CASE/trajectory.csv of the
** case --case names, else the only case, else "baseline" (read through the
** run-directory reader, so a failed case is refused with its message). */
static char *run_trajectory(const char *run, const char *case_id, char **case_out, sl_err *e)
{
    struct stat st;
    *case_out = NULL;
    if (stat(run, &st) != 0) {
        sl_seterr(e, SL_EXIT_INPUT, "%s: no such run directory or file", run);
        return NULL;
    }
    if (!S_ISDIR(st.st_mode)) return sl_strdup(run);
    rundir rd;
    if (rd_open(run, &rd, e) != 0) return NULL;
    int k = -1;
    if (case_id) {
        k = rd_find(&rd, case_id);
        if (k < 0) sl_seterr(e, SL_EXIT_INPUT, "%s: no case '%s' (--case)", run, case_id);
    } else if (rd.ncases == 1) {
        k = 0;
    } else if ((k = rd_find(&rd, "baseline")) < 0) {
        sl_buf all = {0};
        for (int i = 0; i < rd.ncases; i++) sl_buf_printf(&all, "%s%s", i ? ", " : "", rd.cases[i].id);
        sl_seterr(e, SL_EXIT_INPUT, "%s: %d cases (%s): choose one with --case", run, rd.ncases,
                  all.data ? all.data : "none");
        sl_buf_free(&all);
    }
    char *p = NULL;
    if (k >= 0 && !rd.cases[k].ok) {
        sl_seterr(e, SL_EXIT_INPUT, "%s: case %s failed in the run: %s", run, rd.cases[k].id,
                  rd.cases[k].error);
    } else if (k >= 0) {
        p = rd_trajectory_path(run, rd.cases[k].id);
        *case_out = sl_strdup(rd.cases[k].id);
    }
    rd_close(&rd);
    return p;
}

static double tol_for(const ref_opts *o, const char *name, sl_err *e, int *bad)
{
    double tol = REF_DEFAULT_TOL;
    for (int i = 0; o && i < o->ntols; i++) {
        const char *eq = strrchr(o->tols[i], '=');
        if (!eq) {
            *bad = 1;
            sl_seterr(e, SL_EXIT_INPUT, "--tol %s: expected NAME=TOL", o->tols[i]);
            return tol;
        }
        char pat[256];
        snprintf(pat, sizeof pat, "%.*s", (int)(eq - o->tols[i]), o->tols[i]);
        char *end;
        double v = strtod(eq + 1, &end);
        if (end == eq + 1 || *end || !(v > 0 && v < 1)) {
            *bad = 1;
            sl_seterr(e, SL_EXIT_INPUT, "--tol %s: the tolerance is a fraction in (0, 1)",
                      o->tols[i]);
            return tol;
        }
        if (fnmatch(pat, name, 0) == 0) tol = v;
    }
    return tol;
}

int ref_compare(const char *ref_path, const char *run, const ref_opts *o, ref_result *r,
                sl_err *e)
{
    memset(r, 0, sizeof *r);
    r->ref_path = sl_strdup(ref_path);
    sl_table R = {0}, C = {0};
    int rc = -1;
    char *cid = NULL;
    char *cp = run_trajectory(run, o ? o->case_id : NULL, &cid, e);
    if (!cp) return -1;
    r->run_path = cp;
    r->case_id = cid;
    if (ref_read(ref_path, &R, e) != 0) goto out;
    if (ref_read(cp, &C, e) != 0) goto out;
    int rtc = time_col(&R), ctc = time_col(&C);
    if (rtc < 0) {
        sl_seterr(e, SL_EXIT_INPUT, "%s: no time column (time, Time or time_s)", ref_path);
        goto out;
    }
    if (ctc < 0) {
        sl_seterr(e, SL_EXIT_INPUT, "%s: no time column (time, Time or time_s)", cp);
        goto out;
    }
    if (check_time(&R, rtc, ref_path, e) != 0 || check_time(&C, ctc, cp, e) != 0) goto out;
    /* --map entries must name a reference curve and one of ours */
    for (int i = 0; o && i < o->nmaps; i++) {
        const char *eq = strchr(o->maps[i], '=');
        char rn[512];
        snprintf(rn, sizeof rn, "%.*s", eq ? (int)(eq - o->maps[i]) : 0, o->maps[i]);
        if (!eq || sl_table_col(&R, rn) < 0) {
            sl_seterr(e, SL_EXIT_INPUT, "--map %s: %s has no curve '%s'", o->maps[i], ref_path, rn);
            goto out;
        }
        if (sl_table_col(&C, eq + 1) < 0) {
            sl_seterr(e, SL_EXIT_INPUT, "--map %s: %s has no column '%s'", o->maps[i], cp, eq + 1);
            goto out;
        }
    }
    size_t n = R.nrows, m = C.nrows;
    double *rt = sl_reallocarray(NULL, n, sizeof(double)), *ry = sl_reallocarray(NULL, n, sizeof(double));
    double *ct = sl_reallocarray(NULL, m, sizeof(double)), *cy = sl_reallocarray(NULL, m, sizeof(double));
    for (size_t i = 0; i < n; i++) rt[i] = sl_table_at(&R, i, rtc);
    for (size_t j = 0; j < m; j++) ct[j] = sl_table_at(&C, j, ctc);
    r->curves = sl_calloc((size_t)R.ncols, sizeof *r->curves);
    int bad = 0;
    for (int k = 0; k < R.ncols && !bad; k++) {
        if (k == rtc || is_time_name(R.names[k])) continue;
        ref_curve *c = &r->curves[r->ncurves++];
        c->ref_name = sl_strdup(R.names[k]);
        const char *ours = R.names[k];
        for (int i = 0; o && i < o->nmaps; i++) {
            const char *eq = strchr(o->maps[i], '=');
            if ((size_t)(eq - o->maps[i]) == strlen(R.names[k]) &&
                strncmp(o->maps[i], R.names[k], (size_t)(eq - o->maps[i])) == 0)
                ours = eq + 1;
        }
        int oc = sl_table_col(&C, ours);
        c->tol = tol_for(o, R.names[k], e, &bad);
        if (oc < 0 || oc == ctc) {
            c->status = REF_MISSING;
            r->nmissing++;
            continue;
        }
        c->our_name = sl_strdup(ours);
        for (size_t i = 0; i < n; i++) ry[i] = sl_table_at(&R, i, k);
        for (size_t j = 0; j < m; j++) cy[j] = sl_table_at(&C, j, oc);
        ref_tube(rt, ry, n, ct, cy, m, c->tol, c);
        r->ncompared++;
        if (c->status == REF_FAIL) r->nfail++;
    }
    free(rt);
    free(ry);
    free(ct);
    free(cy);
    if (bad) goto out;
    if (r->ncompared == 0) {
        sl_seterr(e, SL_EXIT_INPUT, "%s and %s have no curve in common (use --map REF=OURS)",
                  ref_path, cp);
        goto out;
    }
    rc = 0;
out:
    sl_table_free(&R);
    sl_table_free(&C);
    return rc;
}

void ref_result_free(ref_result *r)
{
    if (!r) return;
    for (int i = 0; i < r->ncurves; i++) {
        free(r->curves[i].ref_name);
        free(r->curves[i].our_name);
    }
    free(r->curves);
    free(r->ref_path);
    free(r->run_path);
    free(r->case_id);
    memset(r, 0, sizeof *r);
}

static void curve_phrase(const ref_curve *c, char *buf, size_t n)
{
    if (c->status == REF_MISSING) {
        snprintf(buf, n, "not in the run (use --map %s=COLUMN to compare it)", c->ref_name);
        return;
    }
    if (c->n_outside == 0) {
        double dev = fabs(c->worst_ours - c->worst_ref);
        snprintf(buf, n, "inside the tube (%zu points); largest |ours - reference| at equal time "
                 "%.4g (%.3g dy) at t = %.6g s; tube dy = %.4g, dt = %.4g s (tolerance %g)",
                 c->n_points, dev, c->dy > 0 ? dev / c->dy : dev, c->worst_t, c->dy, c->dt, c->tol);
        return;
    }
    snprintf(buf, n, "%zu of %zu points outside the tube, largest excursion %.4g (%.3g dy) at t = "
             "%.6g s (reference %.6g, ours %.6g); tube dy = %.4g, dt = %.4g s (tolerance %g)",
             c->n_outside, c->n_points, c->max_excursion, c->moved, c->worst_t, c->worst_ref,
             c->worst_ours, c->dy, c->dt, c->tol);
}

static const char *base_name(const char *p)
{
    const char *s = strrchr(p, '/');
    return s ? s + 1 : p;
}

void ref_print_summary(const ref_result *r, FILE *fp, int verbose)
{
    char buf[700];
    for (int i = 0; i < r->ncurves; i++) {
        const ref_curve *c = &r->curves[i];
        if (c->status == REF_PASS && !verbose) continue;
        curve_phrase(c, buf, sizeof buf);
        const char *w = c->status == REF_FAIL ? "FAIL" : c->status == REF_MISSING ? "skip" : "pass";
        if (c->our_name && strcmp(c->our_name, c->ref_name))
            fprintf(fp, "%-7s curve  %s (ours %s): %s\n", w, c->ref_name, c->our_name, buf);
        else
            fprintf(fp, "%-7s curve  %s: %s\n", w, c->ref_name, buf);
    }
    fprintf(fp, "reference %s: %d curve%s compared, %d failed, %d not in the run\n",
            base_name(r->ref_path), r->ncompared, r->ncompared == 1 ? "" : "s", r->nfail,
            r->nmissing);
}

void ref_junit(const ref_result *r, junit *j)
{
    char sn[300], cn[300], nm[600], buf[700];
    snprintf(sn, sizeof sn, "reference.%s", base_name(r->ref_path));
    junit_suite(j, sn);
    snprintf(cn, sizeof cn, "reference.%s%s%s", base_name(r->ref_path), r->case_id ? "." : "",
             r->case_id ? r->case_id : "");
    for (int i = 0; i < r->ncurves; i++) {
        const ref_curve *c = &r->curves[i];
        if (c->our_name && strcmp(c->our_name, c->ref_name))
            snprintf(nm, sizeof nm, "%s (ours %s)", c->ref_name, c->our_name);
        else
            snprintf(nm, sizeof nm, "%s", c->ref_name);
        curve_phrase(c, buf, sizeof buf);
        int st = c->status == REF_FAIL ? JUNIT_FAILURE : c->status == REF_MISSING ? JUNIT_SKIPPED
                                                                                  : JUNIT_PASS;
        junit_case(j, cn, nm, 0, st, st == JUNIT_PASS ? NULL : buf, st == JUNIT_PASS ? buf : NULL);
    }
}

static void esc(sl_buf *b, const char *s)
{
    for (; *s; s++) {
        switch (*s) {
        case '&': sl_buf_puts(b, "&amp;"); break;
        case '<': sl_buf_puts(b, "&lt;"); break;
        case '>': sl_buf_puts(b, "&gt;"); break;
        case '"': sl_buf_puts(b, "&quot;"); break;
        case '\'': sl_buf_puts(b, "&#39;"); break;
        default: sl_buf_put(b, s, 1);
        }
    }
}

void ref_summary_html(const ref_result *r, sl_buf *out)
{
    char buf[700];
    sl_buf_printf(out, "<section class=\"cmp-summary\"><p class=\"%s banner\">",
                  r->nfail ? "fail" : "pass");
    sl_buf_printf(out, "%d of %d curve%s within the csv-compare tube of the Modelica result <code>",
                  r->ncompared - r->nfail, r->ncompared, r->ncompared == 1 ? "" : "s");
    esc(out, r->ref_path);
    sl_buf_puts(out, "</code>");
    if (r->case_id) {
        sl_buf_puts(out, " (case <code>");
        esc(out, r->case_id);
        sl_buf_puts(out, "</code>)");
    }
    sl_buf_printf(out, "; %d reference curve%s not in the run.</p>\n<table><thead><tr><th>curve"
                  "</th><th>ours</th><th>verdict</th><th>detail</th></tr></thead><tbody>\n",
                  r->nmissing, r->nmissing == 1 ? "" : "s");
    for (int i = 0; i < r->ncurves; i++) {
        const ref_curve *c = &r->curves[i];
        curve_phrase(c, buf, sizeof buf);
        sl_buf_printf(out, "<tr class=\"%s\"><td><code>", c->status == REF_FAIL ? "fail" : "pass");
        esc(out, c->ref_name);
        sl_buf_puts(out, "</code></td><td><code>");
        esc(out, c->our_name ? c->our_name : "-");
        sl_buf_printf(out, "</code></td><td>%s</td><td>", c->status == REF_FAIL ? "FAIL"
                                                          : c->status == REF_MISSING ? "not compared"
                                                                                     : "pass");
        esc(out, buf);
        sl_buf_puts(out, "</td></tr>\n");
    }
    sl_buf_puts(out, "</tbody></table></section>\n");
}
