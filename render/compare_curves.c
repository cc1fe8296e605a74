/*
** compare_curves.c -- curves: the tube comparison of a trajectory's signals against
** the baseline on its own time grid, and the overlay plots of what moved.
*/
#include "compare_impl.h"

#include <dirent.h>
#include <errno.h>
#include <fnmatch.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "csv.h"
#include "imgdiff.h"
#include "json.h"
#include "plot.h"
#include "rundir.h"
#include "tmpl.h"

/* {================================ curves ================================= */

/* Linear interpolation of (t, y) at x with a moving hint (t sorted); clamps
** outside the range. NaN when a neighbour is not finite. */
static double interp(const double *t, const double *y, size_t n, size_t stride, double x,
                     size_t *hint)
{
    if (n == 0) return NAN;
    if (x <= t[0]) return y[0];
    if (x >= t[(n - 1) * stride]) return y[(n - 1) * stride];
    size_t i = *hint;
    if (i >= n - 1) i = n - 2;
    while (i > 0 && t[i * stride] > x) i--;
    while (i + 1 < n - 1 && t[(i + 1) * stride] <= x) i++;
    *hint = i;
    double t0 = t[i * stride], t1 = t[(i + 1) * stride];
    double y0 = y[i * stride], y1 = y[(i + 1) * stride];
    if (t1 <= t0) return y1;
    double w = (x - t0) / (t1 - t0);
    return y0 + w * (y1 - y0);
}

/* Sample of (t, y) at or before x (up = 0) or at or after x (up = 1), clamped
** to the ends: what a step signal may hold at x when its switch lies between
** two samples. */
static double hold(const double *t, const double *y, size_t n, size_t stride, double x, int up,
                   size_t *hint)
{
    if (n == 0) return NAN;
    if (x <= t[0]) return y[0];
    if (x >= t[(n - 1) * stride]) return y[(n - 1) * stride];
    size_t i = *hint;
    if (i >= n - 1) i = n - 2;
    while (i > 0 && t[i * stride] > x) i--;
    while (i + 1 < n - 1 && t[(i + 1) * stride] <= x) i++;
    *hint = i;
    if (!up || t[i * stride] == x) return y[i * stride];
    return y[(i + 1) * stride];
}

/* Sliding window min and max over base samples with times in [a, b] as a and b
** increase (monotonic deques of indices). */
typedef struct window {
    const double *t, *y;
    size_t n, stride;
    size_t *qmin, *qmax;
    size_t hmin, tmin, hmax, tmax; /* head/tail of each deque */
    size_t next;                    /* next sample to enter */
} window;

static void win_init(window *w, const double *t, const double *y, size_t n, size_t stride)
{
    memset(w, 0, sizeof *w);
    w->t = t;
    w->y = y;
    w->n = n;
    w->stride = stride;
    w->qmin = sl_calloc(n ? n : 1, sizeof *w->qmin);
    w->qmax = sl_calloc(n ? n : 1, sizeof *w->qmax);
}

static void win_free(window *w)
{
    free(w->qmin);
    free(w->qmax);
}

/* Moves the window to [a, b]; returns 1 and the extremes if it holds a finite
** sample, else 0. */
static int win_move(window *w, double a, double b, double *lo, double *hi)
{
    while (w->next < w->n && w->t[w->next * w->stride] <= b) {
        size_t i = w->next++;
        double v = w->y[i * w->stride];
        if (!isfinite(v)) continue;
        while (w->tmin > w->hmin && w->y[w->qmin[w->tmin - 1] * w->stride] >= v) w->tmin--;
        w->qmin[w->tmin++] = i;
        while (w->tmax > w->hmax && w->y[w->qmax[w->tmax - 1] * w->stride] <= v) w->tmax--;
        w->qmax[w->tmax++] = i;
    }
    while (w->hmin < w->tmin && w->t[w->qmin[w->hmin] * w->stride] < a) w->hmin++;
    while (w->hmax < w->tmax && w->t[w->qmax[w->hmax] * w->stride] < a) w->hmax++;
    if (w->hmin >= w->tmin) return 0;
    *lo = w->y[w->qmin[w->hmin] * w->stride];
    *hi = w->y[w->qmax[w->hmax] * w->stride];
    return 1;
}

static int time_col(const sl_table *t)
{
    int c = sl_table_col(t, "time_s");
    if (c < 0) c = sl_table_col(t, "time");
    if (c < 0) c = sl_table_col(t, "Time");
    return c < 0 ? 0 : c;
}

/* Checks that the time column is finite and non-decreasing. */
static int check_time(const sl_table *t, int tc, const char *path, sl_err *e)
{
    for (size_t i = 0; i < t->nrows; i++) {
        double v = sl_table_at(t, i, tc);
        if (!isfinite(v))
            return sl_seterr(e, SL_EXIT_INPUT, "%s: data row %zu: time '%s' is not finite", path,
                             i + 1, t->names[tc]);
        if (i && v < sl_table_at(t, i - 1, tc))
            return sl_seterr(e, SL_EXIT_INPUT, "%s: data row %zu: time '%s' goes backwards", path,
                             i + 1, t->names[tc]);
    }
    return 0;
}

/* Envelope of one signal on the candidate's time grid, kept for plots. */
typedef struct tube {
    size_t m;
    double *t, *y, *base, *lo, *hi; /* candidate time and value, base interpolated, tube */
} tube;

static void tube_free(tube *tb)
{
    free(tb->t);
    free(tb->y);
    free(tb->base);
    free(tb->lo);
    free(tb->hi);
    memset(tb, 0, sizeof *tb);
}

/* Compares column bc of base against column nc of cand; fills s and, if tb is
** not NULL, the tube. */
static void tube_compare(const sl_table *B, int btc, int bc, const sl_table *N, int ntc, int nc,
                         double h, double dt, cmp_signal *s, tube *tb)
{
    size_t n = B->nrows, m = N->nrows, bs = (size_t)B->ncols, ns = (size_t)N->ncols;
    const double *bt = &B->data[btc], *by = &B->data[bc];
    const double *nt = &N->data[ntc], *ny = &N->data[nc];
    double t0 = bt[0], t1 = bt[(n - 1) * bs];
    window w;
    win_init(&w, bt, by, n, bs);
    size_t hint = 0, ha = 0, hb = 0;
    if (tb) {
        memset(tb, 0, sizeof *tb);
        tb->t = sl_calloc(m, sizeof(double));
        tb->y = sl_calloc(m, sizeof(double));
        tb->base = sl_calloc(m, sizeof(double));
        tb->lo = sl_calloc(m, sizeof(double));
        tb->hi = sl_calloc(m, sizeof(double));
        tb->m = m;
    }
    double worst = -1, worst_dev = -1;
    for (size_t j = 0; j < m; j++) {
        double t = nt[j * ns], y = ny[j * ns];
        double a = t - dt, b = t + dt;
        double lo = INFINITY, hi = -INFINITY, wl, wh;
        if (win_move(&w, a, b, &wl, &wh)) { lo = wl; hi = wh; }
        double ib = interp(bt, by, n, bs, t, &hint);
        double ia, ie;
        if (s->exact) {
            /* a step signal: the samples bracketing the window, not a blend */
            ia = hold(bt, by, n, bs, a, 0, &ha);
            ie = hold(bt, by, n, bs, b, 1, &hb);
        } else {
            ia = interp(bt, by, n, bs, a, &ha);
            ie = interp(bt, by, n, bs, b, &hb);
        }
        double ends[3] = {ia, ib, ie};
        for (int k = 0; k < 3; k++)
            if (isfinite(ends[k])) {
                if (ends[k] < lo) lo = ends[k];
                if (ends[k] > hi) hi = ends[k];
            }
        lo -= h;
        hi += h;
        int inside_span = t >= t0 - dt && t <= t1 + dt;
        double exc = 0;
        if (!inside_span) {
            exc = 0; /* the case reports different spans */
        } else if (!isfinite(y) || lo > hi) {
            /* a non-finite value on one side only */
            exc = (!isfinite(y) && !isfinite(ib)) ? 0 : INFINITY;
        } else if (y > hi) {
            exc = y - hi;
        } else if (y < lo) {
            exc = lo - y;
        }
        if (exc > 0) s->n_outside++;
        double dev = fabs(y - ib);
        if (exc > worst || (exc == 0 && worst <= 0 && isfinite(dev) && dev > worst_dev)) {
            if (exc > worst) worst = exc;
            if (isfinite(dev) || exc > 0) {
                s->worst_t = t;
                s->worst_base = ib;
                s->worst_new = y;
            }
        }
        if (isfinite(dev) && dev > s->max_dev) s->max_dev = dev;
        if (isfinite(dev) && dev > worst_dev) worst_dev = dev;
        if (tb) {
            tb->t[j] = t;
            tb->y[j] = y;
            tb->base[j] = ib;
            tb->lo[j] = lo > hi ? NAN : lo;
            tb->hi[j] = lo > hi ? NAN : hi;
        }
    }
    win_free(&w);
    s->n_points = m;
    s->max_excursion = worst > 0 ? worst : 0;
    if (s->max_excursion == 0) s->moved = 0;
    else if (s->exact || h <= 0) s->moved = s->max_excursion;
    else s->moved = s->max_excursion / h;
    s->status = s->n_outside ? CMP_FAIL : CMP_PASS;
}

int cmp_ends_with(const char *s, const char *suf)
{
    size_t n = strlen(s), k = strlen(suf);
    return n >= k && strcmp(s + n - k, suf) == 0;
}

/* Default tube tolerance of a signal from its unit suffix (compare.h). */
static double default_rel(const char *name, int *exact)
{
    static const char *speed[] = {"_rad_s", "_rad", "_m_s", "_m", NULL};
    static const char *effort[] = {"_Nm", "_N", "_rad_s2", "_W", NULL};
    *exact = cmp_ends_with(name, "_mode") || cmp_ends_with(name, "_flag");
    for (int i = 0; speed[i]; i++)
        if (cmp_ends_with(name, speed[i])) return CMP_DEFAULT_CURVE_REL_SPEED;
    for (int i = 0; effort[i]; i++)
        if (cmp_ends_with(name, effort[i])) return CMP_DEFAULT_CURVE_REL_EFFORT;
    return CMP_DEFAULT_CURVE_REL;
}

/* Draws the overlay plot of one failing signal into path. */
static int draw_overlay(const cmp_signal *s, const tube *tb, const char *path, sl_err *e)
{
    plot_fig *f = plot_fig_new(2, 1, 1400, 1000, 1.0, e);
    if (!f) return -1;
    int rc = 0;
    sl_buf b = {0};
    plot_panel *p = plot_fig_panel(f, 0, 0), *q = plot_fig_panel(f, 1, 0);
    double *dev = sl_calloc(tb->m ? tb->m : 1, sizeof(double));
    double *dlo = sl_calloc(tb->m ? tb->m : 1, sizeof(double));
    double *dhi = sl_calloc(tb->m ? tb->m : 1, sizeof(double));
    for (size_t i = 0; i < tb->m; i++) {
        dev[i] = tb->y[i] - tb->base[i];
        dlo[i] = tb->lo[i] - tb->base[i];
        dhi[i] = tb->hi[i] - tb->base[i];
    }
    char mv[64], hw[64];
    cmp_fmtn(mv, sizeof mv, s->moved);
    cmp_fmtn(hw, sizeof hw, s->half_width);
    cmp_markup_escape(&b, s->case_id);
    sl_buf_puts(&b, ": <b>");
    cmp_markup_escape(&b, s->name);
    if (s->exact)
        sl_buf_printf(&b, "</b> (exact): differs by %s", mv);
    else
        sl_buf_printf(&b, "</b>: leaves the tube by %s h (h = %s)", mv, hw);
    rc |= plot_panel_set_title(p, b.data, e);
    b.len = 0;
    sl_buf_puts(&b, "");
    cmp_markup_escape(&b, s->name);
    rc |= plot_panel_set_ylabel(p, b.data, e);
    rc |= plot_panel_set_letter(p, "(a)", e);
    rc |= plot_panel_set_letter(q, "(b)", e);
    rc |= plot_panel_set_xlabel(q, "time (s)", e);
    rc |= plot_panel_set_title(q, "deviation from the baseline (candidate \xE2\x88\x92 baseline) and the tube", e);
    b.len = 0;
    sl_buf_puts(&b, "\xCE\x94 ");
    cmp_markup_escape(&b, s->name);
    rc |= plot_panel_set_ylabel(q, b.data, e);
    plot_panel_set_grid(p, 1);
    plot_panel_set_grid(q, 1);
    if (rc == 0) rc |= plot_panel_add_band(p, tb->t, tb->lo, tb->hi, tb->m, "tube", 5, e);
    if (rc == 0) rc |= plot_panel_add_series(p, tb->t, tb->base, tb->m, "baseline", 6, e);
    if (rc == 0) rc |= plot_panel_add_series(p, tb->t, tb->y, tb->m, "candidate", 1, e);
    if (rc == 0) rc |= plot_panel_add_band(q, tb->t, dlo, dhi, tb->m, "tube", 5, e);
    if (rc == 0) rc |= plot_panel_add_series(q, tb->t, dev, tb->m, "candidate \xE2\x88\x92 baseline", 1, e);
    if (rc == 0 && isfinite(s->worst_t)) {
        rc |= plot_panel_add_vline(p, s->worst_t, "worst", e);
        rc |= plot_panel_add_vline(q, s->worst_t, "worst", e);
        double span = tb->m ? tb->t[tb->m - 1] - tb->t[0] : 0;
        double hwin = fmax(0.015 * span, 5 * s->time_tol);
        if (rc == 0 && hwin > 0 && tb->m > 4)
            rc |= plot_panel_set_inset(p, s->worst_t - hwin, s->worst_t + hwin, NAN, NAN,
                                       PLOT_LOC_AUTO, e);
    }
    if (rc == 0) rc = plot_fig_write_png(f, path, e);
    free(dev);
    free(dlo);
    free(dhi);
    sl_buf_free(&b);
    plot_fig_free(&f);
    return rc ? -1 : 0;
}

/* Compares the trajectory files of one case. */
int cmp_curves(cmp_result *r, const char *case_id, const char *bpath, const char *npath,
               const chain *ch, const cmp_opts *o, int *nplots, sl_err *e)
{
    sl_table B = {0}, N = {0};
    int rc = -1;
    if (rd_table_read(bpath, &B, e) != 0) goto out;
    if (rd_table_read(npath, &N, e) != 0) goto out;
    int btc = time_col(&B), ntc = time_col(&N);
    if (check_time(&B, btc, bpath, e) != 0 || check_time(&N, ntc, npath, e) != 0) goto out;

    double time_rel = r->time_rel;
    const rule *tr = cmp_rule_lookup(ch, B.names[btc]);
    if (!tr) tr = cmp_rule_lookup(ch, "time_s");
    if (tr) time_rel = tr->kind == RULE_REL ? tr->rel : 0;
    double t0 = sl_table_at(&B, 0, btc), t1 = sl_table_at(&B, B.nrows - 1, btc);
    double dt = time_rel * (t1 - t0);
    double n0 = sl_table_at(&N, 0, ntc), n1 = sl_table_at(&N, N.nrows - 1, ntc);
    if (fabs(n0 - t0) > dt || fabs(n1 - t1) > dt) {
        char *note = sl_aprintf("time spans differ: baseline %.6g..%.6g s, candidate %.6g..%.6g s",
                                t0, t1, n0, n1);
        cmp_case *c = NULL;
        for (size_t i = 0; i < r->ncases; i++)
            if (strcmp(r->cases[i].id, case_id) == 0) c = &r->cases[i];
        if (c) {
            if (!cmp_is_difference(c->status)) r->ndiff++;
            c->status = CMP_FAIL;
            free(c->note);
            c->note = note;
        } else {
            cmp_add_case(r, case_id, CMP_FAIL, note);
        }
    }

    size_t first = r->nsignals;
    for (int c = 0; c < B.ncols; c++) {
        if (c == btc) continue;
        const char *name = B.names[c];
        int nc = sl_table_col(&N, name);
        cmp_signal *s = cmp_add_signal(r, case_id, name);
        const rule *ru = cmp_rule_lookup(ch, name);
        s->rel = default_rel(name, &s->exact);
        s->abs = CMP_DEFAULT_CURVE_ABS;
        s->time_tol = dt;
        if (ru && ru->kind == RULE_IGNORE) {
            s->status = CMP_IGNORED;
            continue;
        }
        if (ru) {
            s->exact = ru->kind == RULE_EXACT;
            if (ru->kind == RULE_REL) {
                s->rel = ru->rel;
                if (ru->abs >= 0) s->abs = ru->abs;
            }
        }
        if (s->exact) s->rel = s->abs = 0;
        if (nc < 0 || nc == ntc) {
            s->status = CMP_ONLY_BASE;
            r->ndiff++;
            continue;
        }
        double lo = INFINITY, hi = -INFINITY, amax = 0;
        for (size_t i = 0; i < B.nrows; i++) {
            double v = sl_table_at(&B, i, c);
            if (!isfinite(v)) continue;
            if (v < lo) lo = v;
            if (v > hi) hi = v;
            if (fabs(v) > amax) amax = fabs(v);
        }
        s->base_min = lo <= hi ? lo : NAN;
        s->base_max = lo <= hi ? hi : NAN;
        double h = 0;
        if (!s->exact) {
            double range = lo <= hi ? hi - lo : 0;
            h = fmax(fmax(s->rel * range, s->rel * 1e-3 * amax), s->abs);
        }
        s->half_width = h;
        tube_compare(&B, btc, c, &N, ntc, nc, h, dt, s, NULL);
        if (s->status == CMP_FAIL) r->ndiff++;
    }
    for (int c = 0; c < N.ncols; c++) {
        if (c == ntc || sl_table_col(&B, N.names[c]) >= 0) continue;
        cmp_signal *s = cmp_add_signal(r, case_id, N.names[c]);
        s->status = CMP_ONLY_NEW;
    }

    /* overlay plots of this case's failing signals, worst first */
    if (o && o->diff_dir) {
        size_t cnt = r->nsignals - first;
        qsort(r->signals + first, cnt, sizeof *r->signals, cmp_sig_order);
        for (size_t i = first; i < r->nsignals && *nplots < CMP_MAX_PLOTS; i++) {
            cmp_signal *s = &r->signals[i];
            if (s->status != CMP_FAIL) break;
            int bc = sl_table_col(&B, s->name), nc = sl_table_col(&N, s->name);
            tube tb;
            cmp_signal tmp = *s;
            tmp.n_outside = 0;
            tube_compare(&B, btc, bc, &N, ntc, nc, s->half_width, dt, &tmp, &tb);
            sl_buf rel = {0};
            sl_buf_puts(&rel, "curves/");
            cmp_safe_part(&rel, case_id);
            sl_buf_puts(&rel, "--");
            cmp_safe_part(&rel, s->name);
            sl_buf_puts(&rel, ".png");
            char *path = sl_path_join(o->diff_dir, rel.data);
            int prc = path ? draw_overlay(s, &tb, path, e) : -1;
            if (prc == 0) {
                s->plot = rel.data;
                rel.data = NULL;
            }
            free(path);
            sl_buf_free(&rel);
            tube_free(&tb);
            if (prc != 0) goto out;
            (*nplots)++;
        }
    }
    rc = 0;
out:
    sl_table_free(&B);
    sl_table_free(&N);
    return rc;
}

/* }========================================================================= */

