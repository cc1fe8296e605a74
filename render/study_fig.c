/*
** study_fig.c -- fan, tornado and scatter charts of a study and its report
** section (see study_fig.h). Bars are drawn as two-point bands of the plot
** module, scatter points as small crosses (two short strokes each).
*/
#include "study_fig.h"

#include "trans.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "plot.h"
#include "tmpl.h"

static void grid_of(int n, int *rows, int *cols)
{
    *cols = n <= 1 ? 1 : (n <= 4 ? 2 : 3);
    *rows = (n + *cols - 1) / *cols;
    if (*rows > PLOT_MAX_GRID) *rows = PLOT_MAX_GRID;
}

/* Pango markup of a plain name (escapes & < >). */
static void markup(char *out, size_t n, const char *s)
{
    size_t w = 0;
    for (; *s && w + 6 < n; s++) {
        const char *r = *s == '&' ? "&amp;" : *s == '<' ? "&lt;" : *s == '>' ? "&gt;" : NULL;
        if (r) {
            memcpy(out + w, r, strlen(r));
            w += strlen(r);
        } else {
            out[w++] = *s;
        }
    }
    out[w] = 0;
}

static int write_fig(plot_fig *f, const char *outdir, const char *name, int pdf, report_fig *rf,
                     const char *title, const char *caption, sl_err *e)
{
    char *base = sl_aprintf("%s/study/figures/%s", outdir, name);
    char *png = sl_aprintf("%s.png", base), *svg = sl_aprintf("%s.svg", base);
    char *pd = sl_aprintf("%s.pdf", base);
    int rc = plot_fig_write_png(f, png, e);
    if (rc == 0) rc = plot_fig_write_svg(f, svg, e);
    if (rc == 0 && pdf) rc = plot_fig_write_pdf(f, pd, e);
    free(base);
    free(png);
    free(svg);
    free(pd);
    if (rc != 0) return -1;
    memset(rf, 0, sizeof *rf);
    snprintf(rf->file, sizeof rf->file, "study/figures/%s.png", name);
    snprintf(rf->svg, sizeof rf->svg, "study/figures/%s.svg", name);
    snprintf(rf->name, sizeof rf->name, "study_%s", name);
    snprintf(rf->title, sizeof rf->title, "%s", title);
    snprintf(rf->caption, sizeof rf->caption, "%s", caption);
    return 0;
}

static int fan_chart(const char *outdir, const study_summary *S, double scale, int pdf,
                     report_fig *rf, sl_err *e)
{
    int rows, cols, T = S->npoints;
    grid_of(S->nbands, &rows, &cols);
    plot_fig *f = plot_fig_new(rows, cols, 0, 0, scale, e);
    if (!f) return -1;
    double *lo = sl_calloc((size_t)T, sizeof(double)), *hi = sl_calloc((size_t)T, sizeof(double));
    double *md = sl_calloc((size_t)T, sizeof(double)), *nm = sl_calloc((size_t)T, sizeof(double));
    int rc = 0;
    for (int b = 0; b < S->nbands && b < rows * cols && rc == 0; b++) {
        plot_panel *p = plot_fig_panel(f, b / cols, b % cols);
        for (int k = 0; k < T; k++) {
            const double *q = S->band_q + ((size_t)b * T + k) * 3;
            lo[k] = q[0];
            md[k] = q[1];
            hi[k] = q[2];
            nm[k] = S->band_nominal[(size_t)b * T + k];
        }
        char lab[200], tt[300];
        markup(lab, sizeof lab, S->band[b]);
        snprintf(tt, sizeof tt, "%s over %ld cases", lab, S->nok);
        rc = plot_panel_set_title(p, tt, e) || plot_panel_set_xlabel(p, "time (s)", e) ||
             plot_panel_set_ylabel(p, lab, e) ||
             plot_panel_add_band(p, S->band_t, lo, hi, (size_t)T, "5–95 %", 0, e) ||
             plot_panel_add_series(p, S->band_t, md, (size_t)T, "median", 0, e) ||
             plot_panel_add_series(p, S->band_t, nm, (size_t)T, "nominal", 6, e);
        plot_panel_set_grid(p, 1);
        /* magnify where the cases spread most */
        int kw = -1;
        double ww = 0, lo_all = INFINITY, hi_all = -INFINITY;
        for (int k = 0; k < T; k++) {
            if (isfinite(hi[k] - lo[k]) && hi[k] - lo[k] > ww) ww = hi[k] - lo[k], kw = k;
            if (isfinite(lo[k]) && lo[k] < lo_all) lo_all = lo[k];
            if (isfinite(hi[k]) && hi[k] > hi_all) hi_all = hi[k];
        }
        double span = S->band_t[T - 1] - S->band_t[0];
        if (rc == 0 && kw >= 0 && ww > 0.02 * (hi_all - lo_all) && span > 0) {
            double w0 = S->band_t[kw] - 0.08 * span, w1 = S->band_t[kw] + 0.08 * span;
            if (w0 < S->band_t[0]) w0 = S->band_t[0];
            if (w1 > S->band_t[T - 1]) w1 = S->band_t[T - 1];
            rc = plot_panel_set_inset(p, w0, w1, NAN, NAN, PLOT_LOC_AUTO, e);
        }
        if (S->nbands > 1) {
            char L[8];
            snprintf(L, sizeof L, "(%c)", 'a' + b);
            plot_panel_set_letter(p, L, e);
        }
    }
    if (rc == 0)
        rc = write_fig(f, outdir, "fan", pdf, rf, "Fan chart: median and 5–95 % band over time",
                       "Per band signal, the 5th to 95th percentile of every case at each of the "
                       "band times (fixed-bin quantiles, 4 096 bins between that time's min and "
                       "max), the median (solid) and the nominal case (black, on top); the "
                       "inset magnifies where the cases spread most.", e);
    free(lo);
    free(hi);
    free(md);
    free(nm);
    plot_fig_free(&f);
    return rc ? -1 : 0;
}

/* Sort helper: input indices by |value| ascending (largest bar drawn on top). */
typedef struct bar {
    int input;
    double v, lo, hi;
} bar;

static int cmp_bar(const void *a, const void *b)
{
    double x = fabs(((const bar *)a)->v), y = fabs(((const bar *)b)->v);
    if (!isfinite(x)) x = -1;
    if (!isfinite(y)) y = -1;
    return x < y ? -1 : x > y;
}

static int tornado(const char *outdir, const study_summary *S, double scale, int pdf,
                   report_fig *rf, sl_err *e)
{
    int rows, cols, d = S->ninputs;
    grid_of(S->nmetrics, &rows, &cols);
    if (cols > 2) { /* the legends sit beside the panels: two columns */
        cols = 2;
        rows = (S->nmetrics + 1) / 2 > PLOT_MAX_GRID ? PLOT_MAX_GRID : (S->nmetrics + 1) / 2;
    }
    plot_fig *f = plot_fig_new(rows, cols, 0, 0, scale, e);
    if (!f) return -1;
    bar *bars = sl_calloc((size_t)d + 1, sizeof *bars);
    int rc = 0;
    for (int m = 0; m < S->nmetrics && m < rows * cols && rc == 0; m++) {
        plot_panel *p = plot_fig_panel(f, m / cols, m % cols);
        for (int k = 0; k < d; k++) {
            const study_sens *z = &S->sens[m * d + k];
            bars[k].input = k;
            if (S->sobol) {
                double sg = z->spearman < 0 ? -1 : 1;
                bars[k].v = sg * z->ST;
                bars[k].lo = sg * z->ST_lo;
                bars[k].hi = sg * z->ST_hi;
            } else {
                bars[k].v = z->spearman;
                bars[k].lo = bars[k].hi = NAN;
            }
        }
        qsort(bars, (size_t)d, sizeof *bars, cmp_bar);
        char lab[200];
        markup(lab, sizeof lab, S->metric[m].name);
        rc = plot_panel_set_title(p, lab, e) ||
             plot_panel_set_xlabel(p, S->sobol ? "± total Sobol index S<sub>T</sub> (sign of ρ)"
                                               : "Spearman rank correlation ρ", e) ||
             plot_panel_set_ylabel(p, "inputs (largest on top)", e);
        double xmax = 0;
        for (int j = 0; j < d && rc == 0; j++) {
            double y0 = j + 1 - 0.35, y1 = j + 1 + 0.35, v = isfinite(bars[j].v) ? bars[j].v : 0;
            double x[2] = {0, v}, ylo[2] = {y0, y0}, yhi[2] = {y1, y1};
            if (v < 0) x[0] = v, x[1] = 0;
            char nm[200];
            markup(nm, sizeof nm, S->input[bars[j].input]);
            rc = plot_panel_add_band(p, x, ylo, yhi, 2, nm, bars[j].input, e);
            if (fabs(v) > xmax) xmax = fabs(v);
            if (rc == 0 && isfinite(bars[j].lo) && isfinite(bars[j].hi)) {
                double wx[2] = {bars[j].lo, bars[j].hi}, wy[2] = {j + 1, j + 1};
                rc = plot_panel_add_series(p, wx, wy, 2, NULL, 6, e);
                if (fabs(bars[j].lo) > xmax) xmax = fabs(bars[j].lo);
                if (fabs(bars[j].hi) > xmax) xmax = fabs(bars[j].hi);
            }
        }
        if (!(xmax > 0)) xmax = 1;
        if (xmax > 1.2) xmax = 1.2;
        if (rc == 0) rc = plot_panel_set_xlim(p, -1.05 * xmax, 1.05 * xmax, e);
        if (rc == 0) rc = plot_panel_set_ylim(p, 0.4, d + 0.6, e);
        if (rc == 0) rc = plot_panel_add_vline(p, 0, NULL, e);
        plot_panel_set_legend(p, PLOT_LOC_OUTSIDE_RIGHT);
    }
    if (rc == 0)
        rc = write_fig(f, outdir, "tornado", pdf, rf, "Tornado chart of sensitivities per metric",
                       S->sobol ? "Bar length: total Sobol index S_T of the input (Jansen "
                                  "estimator, Saltelli design), drawn to the side of the sign of "
                                  "its Spearman rank correlation; black whiskers: bootstrap 95 % "
                                  "interval. Largest at the top."
                                : "Bar: Spearman rank correlation of the metric with the input "
                                  "over all cases. Largest at the top.", e);
    free(bars);
    plot_fig_free(&f);
    return rc ? -1 : 0;
}

static int scatter(const char *outdir, const study_summary *S, double scale, int pdf,
                   report_fig *rf, sl_err *e)
{
    int rows, cols, d = S->ninputs, n = S->nscatter;
    grid_of(S->nmetrics, &rows, &cols);
    plot_fig *f = plot_fig_new(rows, cols, 0, 0, scale, e);
    if (!f) return -1;
    double *px = sl_calloc((size_t)n * 6 + 1, sizeof(double));
    double *py = sl_calloc((size_t)n * 6 + 1, sizeof(double));
    int rc = 0;
    for (int m = 0; m < S->nmetrics && m < rows * cols && rc == 0; m++) {
        plot_panel *p = plot_fig_panel(f, m / cols, m % cols);
        int best = 0;
        double bv = -1;
        for (int k = 0; k < d; k++) {
            double r = fabs(S->sens[m * d + k].spearman);
            if (isfinite(r) && r > bv) bv = r, best = k;
        }
        double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
        for (int i = 0; i < n; i++) {
            double x = S->scatter_x[(size_t)i * d + best], y = S->scatter_y[(size_t)i * S->nmetrics + m];
            if (!isfinite(x) || !isfinite(y)) continue;
            if (x < x0) x0 = x;
            if (x > x1) x1 = x;
            if (y < y0) y0 = y;
            if (y > y1) y1 = y;
        }
        double hx = x1 > x0 ? 0.006 * (x1 - x0) : 1e-3, hy = y1 > y0 ? 0.01 * (y1 - y0) : 1e-3;
        size_t w = 0;
        for (int i = 0; i < n; i++) {
            double x = S->scatter_x[(size_t)i * d + best], y = S->scatter_y[(size_t)i * S->nmetrics + m];
            if (!isfinite(x) || !isfinite(y)) continue;
            double cx[6] = {x - hx, x + hx, NAN, x, x, NAN}, cy[6] = {y, y, NAN, y - hy, y + hy, NAN};
            memcpy(px + w, cx, sizeof cx);
            memcpy(py + w, cy, sizeof cy);
            w += 6;
        }
        char lab[200], xl[200], tt[500];
        markup(lab, sizeof lab, S->metric[m].name);
        markup(xl, sizeof xl, d ? S->input[best] : "");
        snprintf(tt, sizeof tt, "%s (ρ = %.2f)", xl, d ? S->sens[m * d + best].spearman : NAN);
        rc = plot_panel_set_title(p, lab, e) || plot_panel_set_xlabel(p, tt, e) ||
             plot_panel_set_ylabel(p, lab, e) ||
             plot_panel_add_series(p, px, py, w, NULL, m % 6, e);
        plot_panel_set_grid(p, 1);
    }
    if (rc == 0) {
        char cap[400];
        snprintf(cap, sizeof cap, "Each metric against the input with the largest rank "
                 "correlation, one cross per case (the first %d cases of the design).", n);
        rc = write_fig(f, outdir, "scatter", pdf, rf, "Metrics against their strongest input",
                       cap, e);
    }
    free(px);
    free(py);
    plot_fig_free(&f);
    return rc ? -1 : 0;
}

int study_figures(const char *outdir, const study_summary *S, double dpi, int pdf,
                  report_fig figs[3], sl_err *e)
{
    if (sl_mkdirs_in(outdir, "study/figures", e) != 0) return -1;
    double scale = dpi > 0 ? dpi / 100.0 : 1.0;
    int n = 0;
    if (S->nbands > 0) {
        if (fan_chart(outdir, S, scale, pdf, &figs[n], e) != 0) return -1;
        n++;
    }
    if (S->ninputs > 0 && S->nmetrics > 0) {
        if (tornado(outdir, S, scale, pdf, &figs[n], e) != 0) return -1;
        n++;
        if (S->nscatter > 0) {
            if (scatter(outdir, S, scale, pdf, &figs[n], e) != 0) return -1;
            n++;
        }
    }
    return n;
}

/* ---- the report section ------------------------------------------------------------ */

static void esc(sl_buf *b, const char *s)
{
    tmpl_escape(b, s, strlen(s));
}

static void num(sl_buf *b, double v, const char *fmt)
{
    if (fabs(v) < 5e-4 && strcmp(fmt, "%.3f") == 0) v = 0; /* no "-0.000" */
    if (!isfinite(v)) sl_buf_puts(b, "n/a");
    else sl_buf_printf(b, fmt, v);
}

/* A transmission study's per-shift metrics (shift.N.FIELD) as one table: a
** row per shift, per field the nominal value and the p05 - p95 range. */
static void shift_spread(const tr_desc *t, const study_summary *S, sl_buf *h)
{
    char fields[16][64];
    int nf = 0;
    for (int m = 0; m < S->nmetrics; m++) {
        int k, off = 0;
        if (sscanf(S->metric[m].name, "shift.%d.%n", &k, &off) != 1 || off == 0) continue;
        const char *f = S->metric[m].name + off;
        if (strlen(f) >= sizeof fields[0]) continue;
        int seen = 0;
        for (int i = 0; i < nf; i++) seen |= strcmp(fields[i], f) == 0;
        if (!seen && nf < 16) snprintf(fields[nf++], sizeof fields[0], "%s", f);
    }
    if (nf == 0) return;
    sl_buf_puts(h, "<h3>Per-shift spread</h3>\n<p>Each shift's metrics over the cases: the "
                "nominal value, then the 5th to 95th percentile.</p>\n<table>\n<thead><tr>"
                "<th>shift</th><th>class, order</th>");
    for (int i = 0; i < nf; i++) {
        sl_buf_puts(h, "<th>");
        esc(h, fields[i]);
        sl_buf_puts(h, "</th>");
    }
    sl_buf_puts(h, "</tr></thead>\n<tbody>\n");
    for (int k = 0; k < t->nshifts; k++) {
        const tr_shift *T = &t->shift[k];
        char cls[48];
        tr_shift_class(T, cls, sizeof cls);
        sl_buf_printf(h, "<tr><td>%d: ", k + 1);
        esc(h, t->gear[T->from].name);
        sl_buf_puts(h, "→");
        esc(h, t->gear[T->to].name);
        sl_buf_printf(h, "</td><td>%s, %s</td>", cls, tr_order_name(T->order));
        for (int i = 0; i < nf; i++) {
            char nm[sizeof fields[0] + 24];
            snprintf(nm, sizeof nm, "shift.%d.%.63s", k + 1, fields[i]);
            const study_metric_sum *M = NULL;
            for (int m = 0; m < S->nmetrics && !M; m++)
                if (strcmp(S->metric[m].name, nm) == 0) M = &S->metric[m];
            sl_buf_puts(h, "<td>");
            if (M) {
                double nv = fabs(M->nominal) < 1e-9 ? 0 : M->nominal; /* no -5.6e-14 */
                num(h, nv, "%.4g");
                sl_buf_puts(h, " (");
                num(h, M->p05, "%.4g");
                sl_buf_puts(h, " – ");
                num(h, M->p95, "%.4g");
                sl_buf_puts(h, ")");
            }
            sl_buf_puts(h, "</td>");
        }
        sl_buf_puts(h, "</tr>\n");
    }
    sl_buf_puts(h, "</tbody>\n</table>\n");
}

void study_report_html(const scenario *s, const study_summary *S, sl_buf *h)
{
    sl_buf_printf(h, "<p>A <strong>%s</strong> design of %ld cases (%ld ran, %ld failed) around "
                  "the nominal case; every case's inputs follow from the seed and its index, so "
                  "the cases are the same however they are split over threads, shards or "
                  "cluster nodes. Files: <a href=\"study/cases.csv\">cases.csv</a>, "
                  "<a href=\"study/summary.json\">summary.json</a>, "
                  "<a href=\"study/bands.csv\">bands.csv</a>.</p>\n", S->method, S->ncases,
                  S->nok, S->nfailed);
    sl_buf_puts(h, "<table>\n<thead><tr><th>input</th><th>distribution</th></tr></thead>\n<tbody>\n");
    for (int i = 0; i < s->nkv; i++) {
        if (strcmp(s->kv[i].section, "vary") != 0) continue;
        sl_buf_puts(h, "<tr><td>");
        esc(h, s->kv[i].key);
        sl_buf_puts(h, "</td><td>");
        esc(h, s->kv[i].value);
        sl_buf_puts(h, "</td></tr>\n");
    }
    sl_buf_puts(h, "</tbody>\n</table>\n");
    if (S->nlimits > 0) {
        sl_buf_printf(h, "<h3>Limit probabilities</h3>\n<p>A limit passes when the upper end of "
                      "the 95 %% (Wilson) interval of the probability of exceeding it is below "
                      "%.3g %% ([limits] p_exceed_max). Failed cases count as exceeding.</p>\n"
                      "<table>\n<thead><tr><th>metric</th><th>limit</th><th>exceeded</th>"
                      "<th>P(exceed)</th><th>95 %% interval</th><th>allowed</th><th>verdict</th>"
                      "</tr></thead>\n<tbody>\n", 100 * S->p_exceed_max);
        for (int l = 0; l < S->nlimits; l++) {
            const study_limit_sum *L = &S->limit[l];
            sl_buf_puts(h, "<tr><td>");
            esc(h, L->metric);
            sl_buf_puts(h, "</td><td>");
            num(h, L->limit, "%.4g");
            sl_buf_printf(h, "</td><td>%ld of %ld</td><td>", L->n_exceed, L->n);
            num(h, 100 * L->p_exceed, "%.3g %%");
            sl_buf_puts(h, "</td><td>");
            num(h, 100 * L->lo, "%.3g");
            sl_buf_puts(h, " – ");
            num(h, 100 * L->hi, "%.3g %%");
            sl_buf_printf(h, "</td><td>%.3g %%</td><td class=\"%s\">%s</td></tr>\n",
                          100 * S->p_exceed_max, L->pass ? "pass" : "fail",
                          L->pass ? "pass" : "fail");
        }
        sl_buf_puts(h, "</tbody>\n</table>\n");
    }
    if (s->trans) shift_spread(s->trans, S, h);
    sl_buf_puts(h, "<h3>Metrics over the cases</h3>\n<p>Quantiles from fixed-bin histograms "
                "(65 536 bins between the exact extremes).</p>\n<table>\n<thead><tr><th>metric"
                "</th><th>n</th><th>failed</th><th>nominal</th><th>mean</th><th>std</th><th>min"
                "</th><th>p05</th><th>p50</th><th>p95</th><th>max</th></tr></thead>\n<tbody>\n");
    for (int m = 0; m < S->nmetrics; m++) {
        const study_metric_sum *M = &S->metric[m];
        sl_buf_puts(h, "<tr><td>");
        esc(h, M->name);
        sl_buf_printf(h, "</td><td>%ld</td><td>%ld</td>", M->n, M->failed);
        double v[] = {M->nominal, M->mean, M->std, M->min, M->p05, M->p50, M->p95, M->max};
        for (int q = 0; q < 8; q++) {
            sl_buf_puts(h, "<td>");
            num(h, v[q], "%.5g");
            sl_buf_puts(h, "</td>");
        }
        sl_buf_puts(h, "</tr>\n");
    }
    sl_buf_puts(h, "</tbody>\n</table>\n");
    if (S->ninputs > 0) {
        sl_buf_printf(h, "<h3>Sensitivities</h3>\n<p>Spearman rank correlation%s.</p>\n<table>\n"
                      "<thead><tr><th>metric</th><th>input</th><th>ρ</th>%s</tr></thead>\n"
                      "<tbody>\n", S->sobol ? "; first-order S1 (Saltelli 2010) and total ST "
                      "(Jansen 1999) Sobol indices with bootstrap 95 % intervals" : "",
                      S->sobol ? "<th>S1</th><th>S1 95 %</th><th>ST</th><th>ST 95 %</th>" : "");
        for (int m = 0; m < S->nmetrics; m++)
            for (int k = 0; k < S->ninputs; k++) {
                const study_sens *z = &S->sens[m * S->ninputs + k];
                sl_buf_puts(h, "<tr><td>");
                esc(h, S->metric[m].name);
                sl_buf_puts(h, "</td><td>");
                esc(h, S->input[k]);
                sl_buf_puts(h, "</td><td>");
                num(h, z->spearman, "%.3f");
                sl_buf_puts(h, "</td>");
                if (S->sobol) {
                    double v[] = {z->S1, NAN, z->ST, NAN};
                    double lo[] = {z->S1_lo, 0, z->ST_lo, 0}, hi[] = {z->S1_hi, 0, z->ST_hi, 0};
                    for (int q = 0; q < 4; q += 2) {
                        sl_buf_puts(h, "<td>");
                        num(h, v[q], "%.3f");
                        sl_buf_puts(h, "</td><td>");
                        num(h, lo[q], "%.3f");
                        sl_buf_puts(h, " – ");
                        num(h, hi[q], "%.3f");
                        sl_buf_puts(h, "</td>");
                    }
                }
                sl_buf_puts(h, "</tr>\n");
            }
        sl_buf_puts(h, "</tbody>\n</table>\n");
    }
}
