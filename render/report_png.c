/*
** report_png.c -- the one-page PNG summary (see report_png.h), laid out in
** points on the page and rendered at 300 dpi (a4, letter) or on a 3840 x
** 2160 slide (16:9): a title band, the verdict badges and the limit table,
** the study comparison (or, for a scenario without the study's cases, the
** per-case metrics), and the key figures drawn from their SVGs.
** Key figures: `[report] summary_figures = fig06, fig08, ...` (at most 4),
** else the first four figures.
*/
#include "report_png.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cairo.h>

#include "refresult.h"
#include "rlayout.h"
#include "trans_report.h"
#include "tmpl.h"

typedef struct page {
    const char *name;
    int w_px, h_px;
    double w_pt, h_pt; /* layout units */
    int landscape;
} page;

static const page PAGES[] = {
    {"a4", 2480, 3508, 595.276, 841.890, 0},
    {"letter", 2550, 3300, 612, 792, 0},
    {"16:9", 3840, 2160, 960, 540, 1},
};

static const double NAVY[3] = {0.08, 0.2, 0.4}, WHITE[3] = {1, 1, 1}, GREY[3] = {0.35, 0.35, 0.4},
                    GREEN[3] = {0.12, 0.5, 0.2}, RED[3] = {0.75, 0.12, 0.12};

/* A coloured badge "label" at (x, y); returns its width. */
static double badge(rl *L, double x, double y, const char *text, int ok, double size)
{
    double h = size * 2;
    cairo_t *cr = L->cr;
    double w = rl_text_w(L, text, RL_BOLD, size) + size * 1.6;
    cairo_save(cr);
    const double *c = ok ? GREEN : RED;
    cairo_set_source_rgb(cr, c[0], c[1], c[2]);
    double r = size * 0.5;
    cairo_new_sub_path(cr);
    cairo_arc(cr, x + w - r, y + r, r, -M_PI / 2, 0);
    cairo_arc(cr, x + w - r, y + h - r, r, 0, M_PI / 2);
    cairo_arc(cr, x + r, y + h - r, r, M_PI / 2, M_PI);
    cairo_arc(cr, x + r, y + r, r, M_PI, 3 * M_PI / 2);
    cairo_close_path(cr);
    cairo_fill(cr);
    cairo_restore(cr);
    rl_text_at(L, x, y + size * 0.42, w, text, RL_BOLD, size, RL_CENTER, 0, 1, WHITE);
    return w;
}

static int count_study(const tmpl_val *st, int *pass, int *fail, int *info)
{
    *pass = *fail = *info = 0;
    for (size_t i = 0; i < tmpl_len(st); i++) {
        const tmpl_val *r = tmpl_at(st, i);
        if (tmpl_truthy(r, "info")) (*info)++;
        else if (tmpl_truthy(r, "pass")) (*pass)++;
        else (*fail)++;
    }
    return (int)tmpl_len(st);
}

/* A Modelica comparison (report --reference): one row per reference curve. */
static void reference_table(rl *L, const ref_result *r, double size)
{
    char b[700];
    snprintf(b, sizeof b, "Against the Modelica result %s", r->ref_path);
    rl_text_at(L, L->left, L->y, rl_width(L), b, RL_BOLD, size * 1.45, RL_LEFT, 0, 1, NAVY);
    L->y += rl_text_at(L, L->left, L->y, rl_width(L), b, RL_BOLD, size * 1.45, RL_LEFT, 0, 0,
                       NULL) + size * 0.6;
    static const char *H[5] = {"curve", "ours", "verdict", "points outside", "largest excursion"};
    static const double F[5] = {0.3, 0.3, 0.14, 0.13, 0.13};
    int n = r->ncurves;
    const char **cells = sl_calloc((size_t)n * 5 + 1, sizeof *cells);
    char(*buf)[64] = sl_calloc((size_t)n * 3 + 1, sizeof *buf);
    int *sv = sl_calloc((size_t)n + 1, sizeof *sv);
    for (int i = 0; i < n; i++) {
        const ref_curve *c = &r->curves[i];
        cells[i * 5] = c->ref_name;
        cells[i * 5 + 1] = c->our_name ? c->our_name : "-";
        cells[i * 5 + 2] = c->status == REF_FAIL ? "FAIL" : c->status == REF_MISSING ? "not compared"
                                                                                  : "pass";
        snprintf(buf[i * 3], 64, "%zu of %zu", c->n_outside, c->n_points);
        if (c->n_outside) snprintf(buf[i * 3 + 1], 64, "%.3g dy beyond", c->moved);
        else snprintf(buf[i * 3 + 1], 64, "inside");
        cells[i * 5 + 3] = c->status == REF_MISSING ? "" : buf[i * 3];
        cells[i * 5 + 4] = c->status == REF_MISSING ? "" : buf[i * 3 + 1];
        sv[i] = c->status == REF_FAIL ? 2 : c->status == REF_PASS ? 1 : 0;
    }
    rl_table(L, 5, F, H, cells, n, sv, size);
    free(cells);
    free(buf);
    free(sv);
}

/* The study comparison without notes, or the per-case metrics. */
static void main_table(rl *L, const report_in *in, const tmpl_val *d, double size)
{
    char b[256];
    if (in->reference) {
        reference_table(L, in->reference, size);
        return;
    }
    const tmpl_val *st = tmpl_get(d, "study");
    int p, f, inf;
    count_study(st, &p, &f, &inf);
    if (p + f > 0) {
        rl_text_at(L, L->left, L->y, rl_width(L), "Comparison with the study", RL_BOLD, size * 1.45,
                   RL_LEFT, 0, 1, NAVY);
        L->y += size * 2.1;
        size_t n = tmpl_len(st);
        static const char *K[6] = {"quantity", "study", "ours", "diff", "tol", "verdict"};
        static const char *H[6] = {"quantity", "study", "ours", "difference", "tolerance", "verdict"};
        static const double F[6] = {0.36, 0.14, 0.16, 0.12, 0.12, 0.10};
        const char **cells = sl_calloc(n * 6 + 1, sizeof *cells);
        char(*buf)[200] = sl_calloc(n * 6 + 1, sizeof *buf);
        int *sv = sl_calloc(n + 1, sizeof *sv);
        for (size_t i = 0; i < n; i++) {
            const tmpl_val *r = tmpl_at(st, i);
            for (int c = 0; c < 6; c++) {
                const char *v = tmpl_text(r, K[c], buf[i * 6 + (size_t)c], 200);
                if (v != buf[i * 6 + (size_t)c]) snprintf(buf[i * 6 + (size_t)c], 200, "%s", v);
                cells[i * 6 + (size_t)c] = buf[i * 6 + (size_t)c];
            }
            sv[i] = tmpl_truthy(r, "info") ? 0 : tmpl_truthy(r, "pass") ? 1 : 2;
        }
        int drawn = rl_table(L, 6, F, H, cells, (int)n, sv, size);
        if (drawn < (int)n) {
            snprintf(b, sizeof b, "... %d more rows in index.html", (int)n - drawn);
            rl_text_at(L, L->left, L->y - size * 0.6, rl_width(L), b, RL_ITALIC, size, RL_LEFT, 0,
                       1, GREY);
            L->y += size * 1.2;
        }
        free(cells);
        free(buf);
        free(sv);
        return;
    }
    if (in->s->trans) {
        /* a transmission: the main case's per-shift scorecard */
        int mc = sc_main_case(in->s);
        char t[200];
        snprintf(t, sizeof t, "Shift scorecard (case %s)", in->s->cases[mc].id);
        rl_text_at(L, L->left, L->y, rl_width(L), t, RL_BOLD, size * 1.45, RL_LEFT, 0, 1, NAVY);
        L->y += size * 2.1;
        char *mp = sl_aprintf("%s/cases/%s/metrics.json", in->outdir, in->s->cases[mc].id);
        sl_err e = {0};
        int drawn = in->res[mc].ok ? trrep_scorecard_rl(L, in->s->trans, mp, size * 0.92, &e) : -1;
        free(mp);
        if (drawn < 0) {
            rl_text_at(L, L->left, L->y, rl_width(L), in->res[mc].ok ? e.msg : "case failed",
                       RL_ITALIC, size, RL_LEFT, 0, 1, GREY);
            L->y += size * 1.6;
        } else if (drawn < in->s->trans->nshifts) {
            snprintf(b, sizeof b, "... %d more shifts in index.html", in->s->trans->nshifts - drawn);
            rl_text_at(L, L->left, L->y - size * 0.6, rl_width(L), b, RL_ITALIC, size, RL_LEFT, 0,
                       1, GREY);
            L->y += size * 1.2;
        }
        return;
    }
    /* per-case metrics */
    rl_text_at(L, L->left, L->y, rl_width(L), "Cases", RL_BOLD, size * 1.45, RL_LEFT, 0, 1, NAVY);
    L->y += size * 2.1;
    static const char *want[5] = {"overshoot", "lock-up time", "settling time after shift start",
                                  "peak output acceleration", "clutch friction energy"};
    static const char *H[6] = {"case", "overshoot %", "lock-up s", "settling s",
                               "peak accel. rad/s²", "clutch energy J"};
    static const double F[6] = {0.24, 0.14, 0.14, 0.14, 0.18, 0.16};
    const tmpl_val *C = tmpl_get(d, "cases");
    size_t n = tmpl_len(C);
    const char **cells = sl_calloc(n * 6 + 1, sizeof *cells);
    char(*buf)[160] = sl_calloc(n * 6 + 1, sizeof *buf);
    int *sv = sl_calloc(n + 1, sizeof *sv);
    for (size_t i = 0; i < n; i++) {
        const tmpl_val *c = tmpl_at(C, i);
        snprintf(buf[i * 6], 160, "%s", tmpl_text(c, "id", b, sizeof b));
        const tmpl_val *rows = tmpl_get(c, "rows");
        for (int k = 0; k < 5; k++) {
            snprintf(buf[i * 6 + 1 + (size_t)k], 160, "%s", tmpl_truthy(c, "ok") ? "-" : "failed");
            for (size_t r = 0; r < tmpl_len(rows); r++) {
                char nb[160], vb[64];
                const char *nm = tmpl_text(tmpl_at(rows, r), "name", nb, sizeof nb);
                if (strncmp(nm, want[k], strlen(want[k])) == 0) {
                    snprintf(buf[i * 6 + 1 + (size_t)k], 160, "%s",
                             tmpl_text(tmpl_at(rows, r), "value", vb, sizeof vb));
                    break;
                }
            }
        }
        for (int k = 0; k < 6; k++) cells[i * 6 + (size_t)k] = buf[i * 6 + (size_t)k];
        sv[i] = tmpl_truthy(c, "ok") ? 0 : 2;
    }
    int drawn = rl_table(L, 6, F, H, cells, (int)n, sv, size);
    if (drawn < (int)n) {
        snprintf(b, sizeof b, "... %d more cases in index.html", (int)n - drawn);
        rl_text_at(L, L->left, L->y - size * 0.6, rl_width(L), b, RL_ITALIC, size, RL_LEFT, 0, 1,
                   GREY);
        L->y += size * 1.2;
    }
    free(cells);
    free(buf);
    free(sv);
}

/* The key figures, at most 4, in a 2 x 2 grid inside (x, y, w, h). */
static void key_figures(rl *L, const report_in *in, const tmpl_val *d, double x, double y,
                        double w, double h, double size)
{
    const tmpl_val *F = tmpl_get(d, "figures");
    const tmpl_val *pick[4];
    int n = 0;
    const char *want = sc_get(in->s, "report", "summary_figures", NULL);
    char b[128], b2[512], b3[128];
    if (want) {
        char *list = sl_strdup(want), *save = NULL;
        for (char *t = strtok_r(list, ", \t", &save); t && n < 4; t = strtok_r(NULL, ", \t", &save))
            for (size_t i = 0; i < tmpl_len(F); i++)
                if (strcmp(tmpl_text(tmpl_at(F, i), "name", b, sizeof b), t) == 0)
                    pick[n++] = tmpl_at(F, i);
        free(list);
    }
    for (size_t i = 0; n == 0 && i < tmpl_len(F) && i < 4; i++) pick[i] = tmpl_at(F, i);
    if (n == 0) n = (int)(tmpl_len(F) < 4 ? tmpl_len(F) : 4);
    if (n == 0) {
        rl_text_at(L, x, y, w, "No figures were drawn.", RL_ITALIC, size, RL_LEFT, 0, 1, GREY);
        return;
    }
    rl_text_at(L, x, y, w, "Key figures", RL_BOLD, size * 1.45, RL_LEFT, 0, 1, NAVY);
    y += size * 2.2;
    h -= size * 2.2;
    int cols = n == 1 ? 1 : 2, rows = (n + cols - 1) / cols;
    double gap = size * 1.2, cw = (w - gap * (cols - 1)) / cols, chh = (h - gap * (rows - 1)) / rows;
    /* a row is as tall as its tallest figure at the cell width (at most its
    ** share of the page), so short figures leave no hole under them */
    double need[2] = {0, 0};
    char *svgs[4] = {0};
    for (int i = 0; i < n; i++) {
        const char *svg = tmpl_text(pick[i], "svg", b3, sizeof b3);
        svgs[i] = *svg ? sl_path_join(in->outdir, svg) : NULL;
        double a = svgs[i] ? rl_svg_aspect(svgs[i]) : 0;
        double hh = a > 0 ? cw * a + size * 3.2 : chh;
        if (hh > need[i / cols]) need[i / cols] = hh;
    }
    double cy = y;
    for (int r = 0; r < rows; r++) {
        double rh = fmin(chh, need[r] > 0 ? need[r] : chh);
        for (int i = r * cols; i < n && i < (r + 1) * cols; i++) {
            double cx = x + (i % cols) * (cw + gap);
            char head[700];
            snprintf(head, sizeof head, "%s: %s", tmpl_text(pick[i], "name", b, sizeof b),
                     tmpl_text(pick[i], "title", b2, sizeof b2));
            double th = rl_text_at(L, cx, cy, cw, head, RL_BOLD, size * 0.95, RL_LEFT, 0, 1,
                                   NULL);
            sl_err e = {0};
            if (!svgs[i] || rl_svg(L, svgs[i], cx, cy + th + 2, cw, rh - th - 2, &e) < 0)
                rl_text_at(L, cx, cy + th + 4, cw, "(figure file missing)", RL_ITALIC, size,
                           RL_LEFT, 0, 1, GREY);
        }
        cy += rh + gap;
    }
    for (int i = 0; i < n; i++) free(svgs[i]);
}

static void verdict_block(rl *L, const report_in *in, const tmpl_val *d, double size)
{
    char b[256];
    int nc = (int)tmpl_len(tmpl_get(d, "cases")), nf = (int)tmpl_len(tmpl_get(d, "failed"));
    const tmpl_val *LS = tmpl_get(d, "limits");
    int nl = (int)tmpl_len(LS), lp = 0;
    for (int i = 0; i < nl; i++) lp += tmpl_truthy(tmpl_at(LS, i), "pass");
    int sp, sf, si;
    count_study(tmpl_get(d, "study"), &sp, &sf, &si);
    rl_text_at(L, L->left, L->y, rl_width(L), "Verdicts", RL_BOLD, size * 1.45, RL_LEFT, 0, 1,
               NAVY);
    L->y += size * 2.2;
    double x = L->left, gap = size;
    snprintf(b, sizeof b, "cases %d/%d ok", nc - nf, nc);
    x += badge(L, x, L->y, b, nf == 0, size) + gap;
    if (nl) {
        snprintf(b, sizeof b, "limits %d/%d pass", lp, nl);
        x += badge(L, x, L->y, b, lp == nl, size) + gap;
    }
    if (sp + sf) {
        snprintf(b, sizeof b, "study %d/%d pass", sp, sp + sf);
        x += badge(L, x, L->y, b, sf == 0, size) + gap;
    }
    if (in->reference) {
        const ref_result *r = in->reference;
        snprintf(b, sizeof b, "Modelica %d/%d curves", r->ncompared - r->nfail, r->ncompared);
        badge(L, x, L->y, b, r->nfail == 0, size);
    } else if (tmpl_truthy(d, "has_baseline")) {
        badge(L, x, L->y, "baseline: see report", 1, size);
    }
    L->y += size * 3;
    const tmpl_val *S = tmpl_get(d, "limit_summary");
    size_t n = tmpl_len(S);
    if (!n) {
        rl_text_at(L, L->left, L->y, rl_width(L), "The scenario declares no [limits].", RL_ITALIC,
                   size, RL_LEFT, 0, 1, GREY);
        L->y += size * 2;
        return;
    }
    static const char *K[5] = {"what", "limit", "worst_case", "worst_value", "passing"};
    static const char *H[5] = {"declared limit", "max", "worst case", "worst value", "passing"};
    static const double F[5] = {0.46, 0.1, 0.16, 0.14, 0.14};
    const char **cells = sl_calloc(n * 5 + 1, sizeof *cells);
    char(*buf)[200] = sl_calloc(n * 5 + 1, sizeof *buf);
    int *sv = sl_calloc(n + 1, sizeof *sv);
    for (size_t i = 0; i < n; i++) {
        const tmpl_val *r = tmpl_at(S, i);
        for (int c = 0; c < 5; c++) {
            const char *v = tmpl_text(r, K[c], buf[i * 5 + (size_t)c], 200);
            if (v != buf[i * 5 + (size_t)c]) snprintf(buf[i * 5 + (size_t)c], 200, "%s", v);
            cells[i * 5 + (size_t)c] = buf[i * 5 + (size_t)c];
        }
        sv[i] = tmpl_truthy(r, "pass") ? 1 : 2;
    }
    rl_table(L, 5, F, H, cells, (int)n, sv, size);
    free(cells);
    free(buf);
    free(sv);
}

static void header(rl *L, const tmpl_val *d, double x, double w, double size)
{
    char b[512], b2[128], b3[128], line[1024];
    cairo_save(L->cr);
    cairo_set_source_rgb(L->cr, NAVY[0], NAVY[1], NAVY[2]);
    double y0 = L->y;
    double th = rl_text_at(L, x + size, y0 + size, w - 2 * size, tmpl_text(d, "title", b, sizeof b),
                           RL_BOLD, size * 2.1, RL_LEFT, 0, 0, NULL);
    snprintf(line, sizeof line, "scenario %s  ·  hash %.16s…  ·  %s case(s)  ·  %s  ·  shiftlab %s",
             tmpl_text(d, "scenario_name", b2, sizeof b2), tmpl_text(d, "hash", b3, sizeof b3),
             tmpl_text(d, "ncases", b, sizeof b), tmpl_text(d, "date", b2, sizeof b2),
             tmpl_text(d, "version", b3, sizeof b3));
    double lh = rl_text_at(L, x + size, 0, w - 2 * size, line, RL_SANS, size * 0.95, RL_LEFT, 0, 0,
                           NULL);
    double bh = th + lh + size * 2.6;
    cairo_rectangle(L->cr, x, y0, w, bh);
    cairo_fill(L->cr);
    cairo_restore(L->cr);
    rl_text_at(L, x + size, y0 + size, w - 2 * size, tmpl_text(d, "title", b, sizeof b), RL_BOLD,
               size * 2.1, RL_LEFT, 0, 1, WHITE);
    static const double pale[3] = {0.82, 0.87, 0.95};
    rl_text_at(L, x + size, y0 + size * 1.6 + th, w - 2 * size, line, RL_SANS, size * 0.95,
               RL_LEFT, 0, 1, pale);
    L->y = y0 + bh + size * 1.4;
}

int rpng_write(const report_in *in, const tmpl_val *data, const rpng_opts *o, sl_err *e)
{
    const page *P = &PAGES[0];
    for (size_t i = 0; o && o->page && i < sizeof PAGES / sizeof PAGES[0]; i++)
        if (strcmp(PAGES[i].name, o->page) == 0) P = &PAGES[i];
    cairo_surface_t *s = cairo_image_surface_create(CAIRO_FORMAT_RGB24, P->w_px, P->h_px);
    if (cairo_surface_status(s) != CAIRO_STATUS_SUCCESS) {
        cairo_surface_destroy(s);
        return sl_seterr(e, SL_EXIT_INPUT, "cairo: cannot create a %dx%d image", P->w_px, P->h_px);
    }
    cairo_t *cr = cairo_create(s);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    cairo_scale(cr, P->w_px / P->w_pt, P->h_px / P->h_pt);
    rl L;
    memset(&L, 0, sizeof L);
    L.page_w = P->w_pt;
    L.page_h = P->h_pt;
    double m = P->landscape ? 22 : 28, size = P->landscape ? 7.2 : 7.6;
    L.left = L.right = m;
    L.top = m;
    L.y = m;
    if (rl_init(&L, cr, e) != 0) {
        cairo_destroy(cr);
        cairo_surface_destroy(s);
        return -1;
    }
    char cb[64];
    const char *cmd = tmpl_text(data, "command", cb, sizeof cb);
    double foot = P->h_pt - m - size;
    if (!P->landscape) {
        header(&L, data, m, P->w_pt - 2 * m, size * 1.2);
        verdict_block(&L, in, data, size);
        /* the table stops where the figures need their half of the page */
        double stop = fmax(L.y + 120, P->h_pt * 0.55);
        L.bottom = P->h_pt - stop;
        main_table(&L, in, data, size * 0.84);
        double fy = L.y + size;
        key_figures(&L, in, data, m, fy, P->w_pt - 2 * m, foot - fy - size, size * 1.1);
    } else {
        double lw = P->w_pt * 0.42;
        header(&L, data, m, P->w_pt - 2 * m, size * 1.25);
        double top = L.y;
        L.right = P->w_pt - m - lw;
        verdict_block(&L, in, data, size);
        L.bottom = m + size * 2;
        main_table(&L, in, data, size * 0.88);
        double fx = m + lw + size * 2;
        key_figures(&L, in, data, fx, top, P->w_pt - m - fx, foot - top - size, size * 1.1);
    }
    rl_text_at(&L, m, foot, P->w_pt - 2 * m, cmd, RL_MONO, size * 0.75, RL_LEFT, 0, 1, GREY);
    rl_free(&L);
    cairo_destroy(cr);
    cairo_surface_flush(s);
    char *path = o && o->path ? sl_strdup(o->path) : sl_aprintf("%s/report.png", in->outdir);
    char *tmp = sl_aprintf("%s.tmp.%ld", path, (long)getpid());
    cairo_status_t st = cairo_surface_write_to_png(s, tmp);
    cairo_surface_destroy(s);
    int rc = 0;
    if (st != CAIRO_STATUS_SUCCESS) {
        unlink(tmp);
        rc = sl_seterr(e, SL_EXIT_INPUT, "%s: %s", path, cairo_status_to_string(st));
    } else if (rename(tmp, path) != 0) {
        unlink(tmp);
        rc = sl_seterr(e, SL_EXIT_INPUT, "%s: cannot rename", path);
    }
    free(tmp);
    free(path);
    return rc;
}
