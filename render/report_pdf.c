/*
** report_pdf.c -- DIR/report.pdf from the report's content tree (see
** report_pdf.h). The document is laid out twice with the same code: the
** first pass (into a PDF surface that discards its bytes) finds the page of
** every section and the page count, the second draws the table of contents
** with those numbers, the links, the outline and "page N of M".
*/
#include "report_pdf.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <cairo-pdf.h>

#include "rlayout.h"
#include "tmpl.h"
#include "trans_report.h"

#define MAXSEC 64

typedef struct sec {
    char title[160];
    int level;            /* 0 section, 1 figure */
    int page;
    double y;
} sec;

typedef struct doc {
    const report_in *in;
    const tmpl_val *d;
    cairo_surface_t *surf;
    rl L;
    int measure;          /* a measuring pass: pictures are not drawn */
    sec secs[MAXSEC];
    int nsec;
    const sec *known;     /* pass 1: the pages found by pass 0 */
    int known_n, total_pages;
    sl_err *e;
    int err;
} doc;

static int last_pages;

int rpdf_pages(void) { return last_pages; }

static const char *T(const tmpl_val *m, const char *k, char *b, size_t n)
{
    return tmpl_text(m, k, b, n);
}

static void footer(doc *D)
{
    rl *L = &D->L;
    char b[64], left[400];
    snprintf(left, sizeof left, "%s — shiftlab report", T(D->d, "title", b, sizeof b));
    static const double grey[3] = {0.4, 0.4, 0.45};
    double y = L->page_h - L->bottom + 14;
    rl_text_at(L, L->left, y, rl_width(L) * 0.7, left, RL_SANS, 7.5, RL_LEFT, 0, 1, grey);
    char pg[64];
    if (D->total_pages > 0) snprintf(pg, sizeof pg, "page %d of %d", L->page, D->total_pages);
    else snprintf(pg, sizeof pg, "page %d", L->page);
    rl_text_at(L, L->left, y, rl_width(L), pg, RL_SANS, 7.5, RL_RIGHT, 0, 1, grey);
}

static void new_page(rl *L, void *ctx)
{
    doc *D = ctx;
    footer(D);
    cairo_show_page(L->cr);
}

/* A section heading: records its page (pass 0), marks the outline target. */
static void section(doc *D, const char *title, int level)
{
    rl *L = &D->L;
    if (level == 0) rl_break(L);
    double size = level == 0 ? 15 : 11;
    double h = rl_text_at(L, L->left, L->y, rl_width(L), title, RL_BOLD, size, RL_LEFT, 0, 0, NULL);
    rl_need(L, h + (level == 0 ? 60 : 200));
    if (D->nsec < MAXSEC) {
        sec *s = &D->secs[D->nsec++];
        snprintf(s->title, sizeof s->title, "%s", title);
        s->level = level;
        s->page = L->page;
        s->y = L->y;
    }
    rl_heading(L, title, size, 0);
}


/* ---- title page and contents ------------------------------------------------ */

static void title_page(doc *D)
{
    rl *L = &D->L;
    const tmpl_val *d = D->d;
    char b[4096], b2[256];
    static const double navy[3] = {0.08, 0.2, 0.4}, grey[3] = {0.35, 0.35, 0.4};
    L->y = L->top + 40;
    L->y += rl_text_at(L, L->left, L->y, rl_width(L), T(d, "title", b, sizeof b), RL_BOLD, 24,
                       RL_LEFT, 0, 1, navy) + 10;
    const char *desc = T(d, "description", b, sizeof b);
    if (*desc) rl_para(L, desc, RL_SANS, 11, 14);
    const char *meta[12];
    char sc[600], cases[32];
    snprintf(sc, sizeof sc, "%s (%s)", T(d, "scenario_name", b2, sizeof b2),
             T(d, "scenario_path", b, sizeof b));
    snprintf(cases, sizeof cases, "%s", T(d, "ncases", b, sizeof b));
    char hash[80], cmd[2048], ver[64], date[64];
    snprintf(hash, sizeof hash, "%s", T(d, "hash", b, sizeof b));
    snprintf(cmd, sizeof cmd, "%s", T(d, "command", b, sizeof b));
    snprintf(ver, sizeof ver, "shiftlab %s", T(d, "version", b, sizeof b));
    snprintf(date, sizeof date, "%s", T(d, "date", b, sizeof b));
    meta[0] = "scenario"; meta[1] = sc;
    meta[2] = "scenario hash"; meta[3] = hash;
    meta[4] = "cases"; meta[5] = cases;
    meta[6] = "command"; meta[7] = cmd;
    meta[8] = "tool"; meta[9] = ver;
    meta[10] = "date"; meta[11] = date;
    static const double f2[2] = {0.22, 0.78};
    rl_table(L, 2, f2, NULL, meta, 6, NULL, 9);
    /* the overall verdict */
    int nf = (int)tmpl_len(tmpl_get(d, "failed"));
    int lf = (int)strtol(T(d, "limit_fails", b, sizeof b), NULL, 10);
    int sf = 0;
    const tmpl_val *st = tmpl_get(d, "study");
    for (size_t i = 0; i < tmpl_len(st); i++)
        if (!tmpl_truthy(tmpl_at(st, i), "pass") && !tmpl_truthy(tmpl_at(st, i), "info")) sf++;
    char v[400];
    snprintf(v, sizeof v, "Verdict: %d case(s) failed, %d limit check(s) failed, %d study row(s) "
             "out of tolerance.", nf, lf, sf);
    static const double red[3] = {0.7, 0.1, 0.1}, green[3] = {0.1, 0.45, 0.15};
    L->y += rl_text_at(L, L->left, L->y, rl_width(L), v, RL_BOLD, 11, RL_LEFT, 0, 1,
                       nf + lf + sf ? red : green) + 18;
    /* contents */
    rl_text_at(L, L->left, L->y, rl_width(L), "Contents", RL_BOLD, 14, RL_LEFT, 0, 1, navy);
    L->y += 22;
    for (int i = 0; i < D->known_n; i++) {
        const sec *s = &D->known[i];
        double ind = s->level ? 18 : 0, size = s->level ? 8.5 : 10.5;
        char attr[128], pg[16];
        snprintf(attr, sizeof attr, "page=%d pos=[%.1f %.1f]", s->page, L->left, s->y);
        snprintf(pg, sizeof pg, "%d", s->page);
        rl_need(L, size * 1.5);
        cairo_tag_begin(L->cr, CAIRO_TAG_LINK, attr);
        double h = rl_text_at(L, L->left + ind, L->y, rl_width(L) - ind - 40, s->title,
                              s->level ? RL_SANS : RL_BOLD, size, RL_LEFT, 0, 1, NULL);
        rl_text_at(L, L->left, L->y, rl_width(L), pg, RL_SANS, size, RL_RIGHT, 0, 1, grey);
        cairo_tag_end(L->cr, CAIRO_TAG_LINK);
        L->y += h + 2;
    }
}

/* ---- sections ------------------------------------------------------------------ */

static void verdicts(doc *D)
{
    rl *L = &D->L;
    const tmpl_val *d = D->d;
    char b[256];
    section(D, "1. Verdicts", 0);
    if (tmpl_truthy(d, "has_limits")) {
        const tmpl_val *S = tmpl_get(d, "limit_summary");
        size_t n = tmpl_len(S);
        const char **cells = sl_calloc(n * 6 + 1, sizeof *cells);
        int *stv = sl_calloc(n + 1, sizeof *stv);
        char (*buf)[256] = sl_calloc(n * 6 + 1, sizeof *buf);
        for (size_t i = 0; i < n; i++) {
            const tmpl_val *r = tmpl_at(S, i);
            snprintf(buf[i * 6 + 0], 256, "%s (limits.%s)", T(r, "what", b, sizeof b),
                     tmpl_text(r, "key", buf[i * 6 + 5], 256));
            snprintf(buf[i * 6 + 1], 256, "%s", T(r, "limit", b, sizeof b));
            snprintf(buf[i * 6 + 2], 256, "%s", T(r, "worst_case", b, sizeof b));
            snprintf(buf[i * 6 + 3], 256, "%s", T(r, "worst_value", b, sizeof b));
            snprintf(buf[i * 6 + 4], 256, "%s", T(r, "passing", b, sizeof b));
            int pass = tmpl_truthy(r, "pass");
            snprintf(buf[i * 6 + 5], 256, "%s", pass ? "pass" : "FAIL");
            for (int c = 0; c < 6; c++) cells[i * 6 + (size_t)c] = buf[i * 6 + (size_t)c];
            stv[i] = pass ? 1 : 2;
        }
        static const char *H[6] = {"limit", "max", "worst case", "worst value", "passing",
                                   "verdict"};
        static const double F[6] = {0.38, 0.08, 0.16, 0.14, 0.12, 0.12};
        rl_para(L, "Declared limits, worst case over all cases:", RL_SANS, 9.5, 4);
        rl_table(L, 6, F, H, cells, (int)n, stv, 8.5);
        free(cells);
        free(stv);
        free(buf);
        /* every check */
        const tmpl_val *C = tmpl_get(d, "limits");
        n = tmpl_len(C);
        cells = sl_calloc(n * 5 + 1, sizeof *cells);
        stv = sl_calloc(n + 1, sizeof *stv);
        buf = sl_calloc(n * 5 + 1, sizeof *buf);
        for (size_t i = 0; i < n; i++) {
            const tmpl_val *r = tmpl_at(C, i);
            static const char *K[4] = {"case", "what", "limit", "value"};
            for (int c = 0; c < 4; c++) snprintf(buf[i * 5 + (size_t)c], 256, "%s", T(r, K[c], b, sizeof b));
            int pass = tmpl_truthy(r, "pass");
            snprintf(buf[i * 5 + 4], 256, "%s", pass ? "pass" : "FAIL");
            for (int c = 0; c < 5; c++) cells[i * 5 + (size_t)c] = buf[i * 5 + (size_t)c];
            stv[i] = pass ? 1 : 2;
        }
        static const char *H2[5] = {"case", "limit", "max", "value", "verdict"};
        static const double F2[5] = {0.18, 0.48, 0.1, 0.12, 0.12};
        rl_para(L, "Every case against every declared limit:", RL_SANS, 9.5, 4);
        rl_table(L, 5, F2, H2, cells, (int)n, stv, 8);
        free(cells);
        free(stv);
        free(buf);
    } else {
        rl_para(L, "The scenario declares no [limits].", RL_SANS, 9.5, 8);
    }
    const tmpl_val *F = tmpl_get(d, "failed");
    for (size_t i = 0; i < tmpl_len(F); i++) {
        char m[1500], b2[1200];
        snprintf(m, sizeof m, "FAILED case %s: %s", T(tmpl_at(F, i), "id", b, sizeof b),
                 T(tmpl_at(F, i), "error", b2, sizeof b2));
        rl_para(L, m, RL_BOLD, 9, 4);
    }
    if (tmpl_truthy(d, "has_baseline")) {
        /* the baseline section as text: tags dropped, rows on their own lines */
        char bb[64];
        const char *h = T(d, "baseline_html", bb, sizeof bb);
        sl_buf t = {0};
        int in_tag = 0;
        for (const char *p = h; *p; p++) {
            if (*p == '<') {
                in_tag = 1;
                if (!strncmp(p, "</tr", 4) || !strncmp(p, "</p", 3) || !strncmp(p, "</li", 4) ||
                    !strncmp(p, "<br", 3) || !strncmp(p, "</h", 3))
                    sl_buf_puts(&t, "\n");
                else if (!strncmp(p, "<td", 3) || !strncmp(p, "<th", 3))
                    sl_buf_puts(&t, "  ");
            } else if (*p == '>' && in_tag) {
                in_tag = 0;
            } else if (!in_tag) {
                if (!strncmp(p, "&amp;", 5)) { sl_buf_puts(&t, "&"); p += 4; }
                else if (!strncmp(p, "&lt;", 4)) { sl_buf_puts(&t, "<"); p += 3; }
                else if (!strncmp(p, "&gt;", 4)) { sl_buf_puts(&t, ">"); p += 3; }
                else if (!strncmp(p, "&quot;", 6)) { sl_buf_puts(&t, "\""); p += 5; }
                else if (!strncmp(p, "&#39;", 5)) { sl_buf_puts(&t, "'"); p += 4; }
                else sl_buf_put(&t, p, 1);
            }
        }
        rl_heading(L, "Changed since the baseline", 11, 40);
        rl_para(L, t.data ? t.data : "", RL_SANS, 8, 8);
        sl_buf_free(&t);
    }
}

/* A transmission's section 2: the per-shift scorecard of every case that ran
** (render/trans_report.c reads each case's metrics.json). */
static void scorecards(doc *D)
{
    rl *L = &D->L;
    const scenario *s = D->in->s;
    section(D, "2. Transmission: shift scorecard", 0);
    rl_para(L, "One row per shift of the drive: the offgoing and oncoming elements from the gear "
               "table; the phase order from the shift's class (power-on upshifts and power-off "
               "downshifts hand the torque over first, power-on downshifts and power-off upshifts "
               "change the input speed first); lock-up when the oncoming element stays locked and "
               "the offgoing one has let go; torque overshoot and hole of the output shaft torque "
               "against its levels after and before the shift; the friction energy of all "
               "elements during the shift. Rows in red lock up 5 % or more away from the designed "
               "duration. index.html has the ratio tables and the schematic.", RL_SANS, 9, 4);
    for (int c = 0; c < s->ncases; c++) {
        char h[200];
        snprintf(h, sizeof h, "case %s", s->cases[c].id);
        rl_heading(L, h, 10.5, 90);
        if (!D->in->res[c].ok) {
            rl_para(L, "FAILED (see section 4)", RL_BOLD, 9, 6);
            continue;
        }
        char *p = sl_aprintf("%s/cases/%s/metrics.json", D->in->outdir, s->cases[c].id);
        sl_err e = {0};
        if (trrep_scorecard_rl(L, s->trans, p, 7, &e) < 0) rl_para(L, e.msg, RL_ITALIC, 8, 6);
        free(p);
        L->y += 6;
    }
}

static void study(doc *D)
{
    rl *L = &D->L;
    if (D->in->s->trans) {
        scorecards(D);
        return;
    }
    const tmpl_val *S = tmpl_get(D->d, "study");
    section(D, "2. Comparison with the study", 0);
    rl_para(L, "Each number the study's text gives, with ours from the same case, the difference "
               "and the tolerance the verdict uses.", RL_SANS, 9.5, 4);
    size_t n = tmpl_len(S);
    static const char *K[7] = {"quantity", "study", "ours", "diff", "tol", "verdict", "note"};
    static const char *H[7] = {"quantity", "study", "ours", "difference", "tolerance", "verdict",
                               "note"};
    static const double F[7] = {0.22, 0.1, 0.14, 0.1, 0.1, 0.08, 0.26};
    const char **cells = sl_calloc(n * 7 + 1, sizeof *cells);
    char (*buf)[600] = sl_calloc(n * 7 + 1, sizeof *buf);
    int *stv = sl_calloc(n + 1, sizeof *stv);
    for (size_t i = 0; i < n; i++) {
        const tmpl_val *r = tmpl_at(S, i);
        for (int c = 0; c < 7; c++) {
            tmpl_text(r, K[c], buf[i * 7 + (size_t)c], 600);
            const char *v = tmpl_text(r, K[c], buf[i * 7 + (size_t)c], 600);
            if (v != buf[i * 7 + (size_t)c]) snprintf(buf[i * 7 + (size_t)c], 600, "%s", v);
            cells[i * 7 + (size_t)c] = buf[i * 7 + (size_t)c];
        }
        stv[i] = tmpl_truthy(r, "info") ? 0 : tmpl_truthy(r, "pass") ? 1 : 2;
    }
    rl_table(L, 7, F, H, cells, (int)n, stv, 7.5);
    free(cells);
    free(buf);
    free(stv);
}

/* Draws a figure's SVG (vector) or, without one, its PNG; then the caption. */
static void figure(doc *D, const tmpl_val *f, int idx)
{
    rl *L = &D->L;
    char b1[128], b2[512], b3[1200], b4[128], b5[128];
    const char *name = T(f, "name", b1, sizeof b1), *title = T(f, "title", b2, sizeof b2);
    char head[700];
    snprintf(head, sizeof head, "%s: %s", name, title);
    const char *svg = T(f, "svg", b4, sizeof b4), *png = T(f, "file", b5, sizeof b5);
    char *sp = *svg ? sl_path_join(D->in->outdir, svg) : NULL;
    double w = rl_width(L), aspect = sp ? rl_svg_aspect(sp) : 0;
    if (!(aspect > 0)) aspect = 0.625;
    double h = w * aspect;
    char cap[1800];
    snprintf(cap, sizeof cap, "Figure %s: %s. %s", name, title, T(f, "caption", b3, sizeof b3));
    double ch = rl_text_at(L, L->left, 0, w, cap, RL_ITALIC, 8.5, RL_LEFT, 0, 0, NULL);
    rl_need(L, 20 + h + ch + 6);
    (void)idx;
    section(D, head, 1);
    double used = -1;
    sl_err e = {0};
    if (sp && access(sp, R_OK) == 0 && D->measure && rl_svg_aspect(sp) > 0)
        used = h; /* the first pass only needs the height (w * aspect) */
    else if (sp && access(sp, R_OK) == 0)
        used = rl_svg(L, sp, L->left, L->y, w, h, &e);
    if (used < 0) {
        /* no SVG: the PNG, scaled (raster) */
        char *pp = sl_path_join(D->in->outdir, png);
        cairo_surface_t *img = pp ? cairo_image_surface_create_from_png(pp) : NULL;
        if (img && cairo_surface_status(img) == CAIRO_STATUS_SUCCESS) {
            double iw = cairo_image_surface_get_width(img), ih = cairo_image_surface_get_height(img);
            double s = fmin(w / iw, h / ih);
            cairo_save(L->cr);
            cairo_translate(L->cr, L->left, L->y);
            cairo_scale(L->cr, s, s);
            cairo_set_source_surface(L->cr, img, 0, 0);
            cairo_paint(L->cr);
            cairo_restore(L->cr);
            used = ih * s;
        } else {
            rl_para(L, "(figure file missing)", RL_ITALIC, 9, 4);
            used = 0;
        }
        if (img) cairo_surface_destroy(img);
        free(pp);
    }
    free(sp);
    L->y += used + 4;
    rl_para(L, cap, RL_ITALIC, 8.5, 14);
}

static void figures(doc *D)
{
    const tmpl_val *F = tmpl_get(D->d, "figures");
    section(D, "3. Figures", 0);
    if (!tmpl_len(F)) rl_para(&D->L, "No figures were drawn.", RL_SANS, 9.5, 8);
    for (size_t i = 0; i < tmpl_len(F); i++) figure(D, tmpl_at(F, i), (int)i);
    char b[1500];
    char an2[800];
    const char *an = T(D->d, "anim_note", b, sizeof b);
    if (tmpl_truthy(D->d, "has_anim")) {
        char f1[32], f2[32], f3[32];
        snprintf(an2, sizeof an2, "The animation (animation/gearset.webp, %s frames, time slowed %s "
                 "times, rotations scaled by %s) is in the HTML report.",
                 T(D->d, "anim_frames", f1, sizeof f1), T(D->d, "anim_slowdown", f2, sizeof f2),
                 T(D->d, "anim_spin_scale", f3, sizeof f3));
        an = an2;
    }
    if (*an) {
        rl_heading(&D->L, "Animation", 11, 30);
        rl_para(&D->L, an, RL_SANS, 8.5, 6);
    }
}

static void rows3(doc *D, const tmpl_val *rows, double size)
{
    size_t n = tmpl_len(rows);
    const char **cells = sl_calloc(n * 3 + 1, sizeof *cells);
    char (*buf)[300] = sl_calloc(n * 3 + 1, sizeof *buf);
    static const char *K[3] = {"name", "value", "unit"};
    for (size_t i = 0; i < n; i++)
        for (int c = 0; c < 3; c++) {
            const char *v = tmpl_text(tmpl_at(rows, i), K[c], buf[i * 3 + (size_t)c], 300);
            if (v != buf[i * 3 + (size_t)c]) snprintf(buf[i * 3 + (size_t)c], 300, "%s", v);
            cells[i * 3 + (size_t)c] = buf[i * 3 + (size_t)c];
        }
    static const double F[3] = {0.55, 0.27, 0.18};
    static const char *H[3] = {"quantity", "value", "unit"};
    rl_table(&D->L, 3, F, H, cells, (int)n, NULL, size);
    free(cells);
    free(buf);
}

static void cases(doc *D)
{
    rl *L = &D->L;
    const tmpl_val *C = tmpl_get(D->d, "cases");
    section(D, "4. Cases", 0);
    char b[256], b2[1300];
    for (size_t i = 0; i < tmpl_len(C); i++) {
        const tmpl_val *c = tmpl_at(C, i);
        char h[300];
        snprintf(h, sizeof h, "case %s", T(c, "id", b, sizeof b));
        rl_heading(L, h, 10.5, 120);
        rl_para(L, T(c, "overrides", b2, sizeof b2), RL_ITALIC, 8, 3);
        if (!tmpl_truthy(c, "ok")) {
            char m[1400];
            snprintf(m, sizeof m, "FAILED: %s", T(c, "error", b2, sizeof b2));
            rl_para(L, m, RL_BOLD, 9, 8);
            continue;
        }
        rows3(D, tmpl_get(c, "rows"), 7.5);
    }
}

/* A transmission's section 5: its gear table (the study gearbox's data do not
** apply); the geometry and the slip and spin tables are in index.html and in
** `shiftlab check`. */
static void gear_trans(doc *D)
{
    rl *L = &D->L;
    const tr_desc *t = D->in->s->trans;
    section(D, "5. Gear data and model", 0);
    char p[400];
    snprintf(p, sizeof p, "Transmission %s: %d gearset%s, %d shafts, %d shift elements, %d gears. "
             "The gearsets' teeth, the mesh stiffnesses, the open-element slips and the planet "
             "spins are in index.html (section 2) and in `shiftlab check`.", t->name, t->nsets,
             t->nsets == 1 ? "" : "s", t->nshafts, t->nelems, t->ngears);
    rl_para(L, p, RL_SANS, 9, 4);
    rl_heading(L, "Gear table", 11, 80);
    const char **cells = sl_calloc((size_t)t->ngears * 4 + 1, sizeof *cells);
    char (*buf)[200] = sl_calloc((size_t)t->ngears * 4 + 1, sizeof *buf);
    for (int g = 0; g < t->ngears; g++) {
        char (*c)[200] = buf + (size_t)g * 4;
        snprintf(c[0], 200, "%s", t->gear[g].name);
        size_t len = 0;
        for (int k = 0; k < t->gear[g].neng && len < 180; k++)
            len += (size_t)snprintf(c[1] + len, 200 - len, "%s%s", k ? ", " : "",
                                    t->elem[t->gear[g].eng[k]].name);
        snprintf(c[2], 200, "%.4f", t->gear[g].ratio);
        if (g > 0 && t->gear[g - 1].ratio > 0 && t->gear[g].ratio > 0)
            snprintf(c[3], 200, "%.4f", t->gear[g - 1].ratio / t->gear[g].ratio);
        for (int k = 0; k < 4; k++) cells[(size_t)g * 4 + (size_t)k] = c[k];
    }
    static const double F[4] = {0.15, 0.45, 0.2, 0.2};
    static const char *H[4] = {"gear", "engaged", "ratio", "step"};
    rl_table(L, 4, F, H, cells, t->ngears, NULL, 8);
    free(cells);
    free(buf);
}

static void gear(doc *D)
{
    rl *L = &D->L;
    if (D->in->s->trans) {
        gear_trans(D);
        return;
    }
    section(D, "5. Gear data and model", 0);
    rl_heading(L, "Gear data (baseline case)", 11, 80);
    rows3(D, tmpl_get(D->d, "gear"), 8);
    rl_heading(L, "Derived quantities", 11, 80);
    rows3(D, tmpl_get(D->d, "derived"), 8);
    char b[64], h[128];
    snprintf(h, sizeof h, "State variables (%s)", T(D->d, "nstates", b, sizeof b));
    rl_heading(L, h, 11, 80);
    const tmpl_val *S = tmpl_get(D->d, "states");
    size_t n = tmpl_len(S);
    const char **cells = sl_calloc(n * 2 + 1, sizeof *cells);
    char (*buf)[200] = sl_calloc(n * 2 + 1, sizeof *buf);
    for (size_t i = 0; i < n; i++) {
        snprintf(buf[2 * i], 200, "%s", tmpl_text(tmpl_at(S, i), "name", buf[2 * i + 1], 200));
        const char *u = tmpl_text(tmpl_at(S, i), "value", buf[2 * i + 1], 200);
        if (u != buf[2 * i + 1]) snprintf(buf[2 * i + 1], 200, "%s", u);
        cells[2 * i] = buf[2 * i];
        cells[2 * i + 1] = buf[2 * i + 1];
    }
    static const double F[2] = {0.6, 0.4};
    static const char *H[2] = {"state", "unit"};
    rl_table(L, 2, F, H, cells, (int)n, NULL, 8);
    free(cells);
    free(buf);
    char bsv[64];
    const char *bsvg = T(D->d, "bondgraph_svg", bsv, sizeof bsv);
    if (*bsvg) {
        char *p = sl_path_join(D->in->outdir, bsvg);
        double a = p ? rl_svg_aspect(p) : 0;
        if (a > 0) {
            double w = rl_width(L), hh = fmin(w * a, L->page_h - L->top - L->bottom - 60);
            rl_heading(L, "Causal bond graph", 11, hh + 10);
            sl_err e = {0};
            double used = D->measure ? fmin(hh, w * a) : rl_svg(L, p, L->left, L->y, w, hh, &e);
            if (used > 0) L->y += used + 6;
        }
        free(p);
    }
    char cb[64];
    const char *caus = T(D->d, "causality", cb, sizeof cb);
    if (*caus) {
        rl_heading(L, "Causality as assigned by the engine", 11, 40);
        rl_para(L, caus, RL_MONO, 6.5, 8);
    }
}

static void modal(doc *D)
{
    section(D, "6. Modal analysis", 0);
    char b[64];
    const char *t = T(D->d, "modal_text", b, sizeof b);
    if (*t) rl_para(&D->L, t, RL_MONO, 7, 8);
    else if (D->in->s && D->in->s->trans)
        rl_para(&D->L, "No modal analysis: the report's modal table is made for the study's "
                "gearbox; `shiftlab model SCENARIO` prints a transmission's bond graph and "
                "states.", RL_SANS, 9.5, 8);
    else rl_para(&D->L, "No modal analysis (netlist model or failure; see index.html).", RL_SANS,
                 9.5, 8);
}

static void solver(doc *D)
{
    section(D, "7. Solver statistics", 0);
    const tmpl_val *S = tmpl_get(D->d, "solver");
    size_t n = tmpl_len(S);
    static const char *K[7] = {"id", "steps", "rhs", "jac", "roots", "restarts", "wall_ms"};
    static const char *H[7] = {"case", "steps", "rhs evals", "jac evals", "root events",
                               "restarts", "wall ms"};
    static const double F[7] = {0.22, 0.12, 0.14, 0.13, 0.13, 0.12, 0.14};
    const char **cells = sl_calloc(n * 7 + 1, sizeof *cells);
    char (*buf)[64] = sl_calloc(n * 7 + 1, sizeof *buf);
    for (size_t i = 0; i < n; i++)
        for (int c = 0; c < 7; c++) {
            const char *v = tmpl_text(tmpl_at(S, i), K[c], buf[i * 7 + (size_t)c], 64);
            if (v != buf[i * 7 + (size_t)c]) snprintf(buf[i * 7 + (size_t)c], 64, "%s", v);
            cells[i * 7 + (size_t)c] = buf[i * 7 + (size_t)c];
        }
    rl_table(&D->L, 7, F, H, cells, (int)n, NULL, 8);
    free(cells);
    free(buf);
}

/* ---- the two passes ------------------------------------------------------------ */

static cairo_status_t discard(void *c, const unsigned char *d, unsigned int n)
{
    (void)c;
    (void)d;
    (void)n;
    return CAIRO_STATUS_SUCCESS;
}

static cairo_status_t to_file(void *c, const unsigned char *d, unsigned int n)
{
    return fwrite(d, 1, n, (FILE *)c) == n ? CAIRO_STATUS_SUCCESS : CAIRO_STATUS_WRITE_ERROR;
}

static int layout(doc *D, FILE *fp)
{
    const double W = 595.276, H = 841.890; /* A4 in points */
    D->surf = cairo_pdf_surface_create_for_stream(fp ? to_file : discard, fp, W, H);
    if (cairo_surface_status(D->surf) != CAIRO_STATUS_SUCCESS) {
        cairo_surface_destroy(D->surf);
        return sl_seterr(D->e, SL_EXIT_INPUT, "cairo: cannot create the PDF surface");
    }
    cairo_pdf_surface_restrict_to_version(D->surf, CAIRO_PDF_VERSION_1_5);
    if (fp) {
        char b[512];
        cairo_pdf_surface_set_metadata(D->surf, CAIRO_PDF_METADATA_TITLE,
                                       tmpl_text(D->d, "title", b, sizeof b));
        cairo_pdf_surface_set_metadata(D->surf, CAIRO_PDF_METADATA_AUTHOR, "shiftlab");
        char subj[600];
        snprintf(subj, sizeof subj, "scenario %s, hash %s", D->in->s->name, D->in->s->hash);
        cairo_pdf_surface_set_metadata(D->surf, CAIRO_PDF_METADATA_SUBJECT, subj);
        snprintf(subj, sizeof subj, "shiftlab %s", tmpl_text(D->d, "version", b, sizeof b));
        cairo_pdf_surface_set_metadata(D->surf, CAIRO_PDF_METADATA_CREATOR, subj);
        time_t now = time(NULL);
        const char *sde = getenv("SOURCE_DATE_EPOCH");
        if (sde && *sde) now = (time_t)strtoll(sde, NULL, 10);
        struct tm tmv;
        gmtime_r(&now, &tmv);
        char iso[32];
        strftime(iso, sizeof iso, "%Y-%m-%dT%H:%M:%SZ", &tmv);
        cairo_pdf_surface_set_metadata(D->surf, CAIRO_PDF_METADATA_CREATE_DATE, iso);
        cairo_pdf_surface_set_metadata(D->surf, CAIRO_PDF_METADATA_MOD_DATE, iso);
    }
    cairo_t *cr = cairo_create(D->surf);
    memset(&D->L, 0, sizeof D->L);
    D->L.page_w = W;
    D->L.page_h = H;
    D->L.left = D->L.right = 50;
    D->L.top = 50;
    D->L.bottom = 56;
    D->L.y = D->L.top;
    D->L.new_page = new_page;
    D->L.ctx = D;
    D->nsec = 0;
    if (rl_init(&D->L, cr, D->e) != 0) {
        cairo_destroy(cr);
        cairo_surface_destroy(D->surf);
        return -1;
    }
    title_page(D);
    verdicts(D);
    study(D);
    figures(D);
    cases(D);
    gear(D);
    modal(D);
    solver(D);
    footer(D);
    cairo_show_page(cr);
    int pages = D->L.page;
    /* outline: one entry per section, figures under "3. Figures" */
    if (fp) {
        int parent = CAIRO_PDF_OUTLINE_ROOT;
        for (int i = 0; i < D->nsec; i++) {
            const sec *s = &D->secs[i];
            char attr[128];
            snprintf(attr, sizeof attr, "page=%d pos=[%.1f %.1f]", s->page, D->L.left, s->y);
            int id = cairo_pdf_surface_add_outline(D->surf, s->level ? parent : CAIRO_PDF_OUTLINE_ROOT,
                                                   s->title, attr, 0);
            if (!s->level) parent = id;
        }
    }
    rl_free(&D->L);
    cairo_destroy(cr);
    cairo_surface_finish(D->surf);
    cairo_status_t st = cairo_surface_status(D->surf);
    cairo_surface_destroy(D->surf);
    if (st != CAIRO_STATUS_SUCCESS)
        return sl_seterr(D->e, SL_EXIT_INPUT, "cairo: %s", cairo_status_to_string(st));
    return pages;
}

int rpdf_write(const report_in *in, const tmpl_val *data, sl_err *e)
{
    doc *A = sl_calloc(1, sizeof *A), *B = sl_calloc(1, sizeof *B), *D = sl_calloc(1, sizeof *D);
    int rc = -1, pages = -1;
    /* measuring passes until the pages settle: the first has no contents, the
    ** next lays them out with the pages found before (they could push the
    ** sections if the contents did not fit on the title page) */
    doc *prev = NULL, *cur = A;
    for (int iter = 0; iter < 4; iter++) {
        memset(cur, 0, sizeof *cur);
        cur->in = in;
        cur->d = data;
        cur->e = e;
        cur->measure = 1; /* pictures measured, not drawn */
        if (prev) {
            cur->known = prev->secs;
            cur->known_n = prev->nsec;
            cur->total_pages = pages;
        }
        int pg = layout(cur, NULL);
        if (pg < 0) goto out;
        int same = prev && pg == pages && cur->nsec == prev->nsec;
        for (int i = 0; same && i < cur->nsec; i++) same = cur->secs[i].page == prev->secs[i].page;
        pages = pg;
        prev = cur;
        cur = cur == A ? B : A;
        if (same) break;
    }
    D->in = in;
    D->d = data;
    D->e = e;
    D->known = prev->secs;
    D->known_n = prev->nsec;
    D->total_pages = pages;
    char *path = sl_aprintf("%s/report.pdf", in->outdir);
    sl_atomic at;
    if (sl_atomic_open(&at, path, e) != 0) {
        free(path);
        goto out;
    }
    int p2 = layout(D, at.fp);
    if (p2 < 0) {
        sl_atomic_abort(&at);
        free(path);
        goto out;
    }
    if (p2 != pages) {
        sl_atomic_abort(&at);
        sl_seterr(e, SL_EXIT_INPUT, "report.pdf: the layout passes disagree (%d vs %d pages)",
                  pages, p2);
        free(path);
        goto out;
    }
    if (sl_atomic_commit(&at, e) != 0) {
        free(path);
        goto out;
    }
    free(path);
    last_pages = pages;
    rc = 0;
out:
    free(A);
    free(B);
    free(D);
    return rc;
}
