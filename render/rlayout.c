/*
** rlayout.c -- text, tables and pictures for the PDF and PNG reports
** (rlayout.h).
*/
#include "rlayout.h"

#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <librsvg/rsvg.h>
#include <pango/pangocairo.h>

#include "fontmap.h"

typedef struct rl_priv {
    PangoFontMap *fm;
    PangoContext *pc;
    PangoLayout *lay;
    PangoFontDescription *fd;
} rl_priv;

/* A font map over DejaVu Sans, Sans Bold, Sans Oblique and Sans Mono only. */
static PangoFontMap *font_map(sl_err *e)
{
    static const char *const files[] = {"DejaVuSans.ttf", "DejaVuSans-Bold.ttf",
                                        "DejaVuSans-Oblique.ttf", "DejaVuSans-BoldOblique.ttf",
                                        "DejaVuSansMono.ttf", "DejaVuSansMono-Bold.ttf"};
    return font_map_new(files, sizeof files / sizeof files[0], 1u | 1u << 4, "report", e);
}

int rl_init(rl *L, cairo_t *cr, sl_err *e)
{
    rl_priv *P = sl_calloc(1, sizeof *P);
    P->fm = font_map(e);
    if (!P->fm) {
        free(P);
        return -1;
    }
    P->pc = pango_font_map_create_context(P->fm);
    cairo_font_options_t *fo = cairo_font_options_create();
    cairo_font_options_set_hint_metrics(fo, CAIRO_HINT_METRICS_OFF);
    cairo_font_options_set_hint_style(fo, CAIRO_HINT_STYLE_NONE);
    cairo_font_options_set_antialias(fo, CAIRO_ANTIALIAS_GRAY);
    pango_cairo_context_set_font_options(P->pc, fo);
    cairo_font_options_destroy(fo);
    P->lay = pango_layout_new(P->pc);
    P->fd = pango_font_description_new();
    L->cr = cr;
    L->priv = P;
    if (L->page < 1) L->page = 1;
    return 0;
}

void rl_free(rl *L)
{
    rl_priv *P = L->priv;
    if (!P) return;
    pango_font_description_free(P->fd);
    g_object_unref(P->lay);
    g_object_unref(P->pc);
    g_object_unref(P->fm);
    free(P);
    L->priv = NULL;
}

double rl_width(const rl *L)
{
    return L->page_w - L->left - L->right;
}

static void set_layout(rl *L, double w, const char *text, int font, double size, int align,
                       int markup)
{
    rl_priv *P = L->priv;
    pango_cairo_update_context(L->cr, P->pc);
    pango_layout_context_changed(P->lay);
    pango_font_description_set_family(P->fd, font == RL_MONO ? "DejaVu Sans Mono" : "DejaVu Sans");
    pango_font_description_set_weight(P->fd, font == RL_BOLD ? PANGO_WEIGHT_BOLD
                                                             : PANGO_WEIGHT_NORMAL);
    pango_font_description_set_style(P->fd, font == RL_ITALIC ? PANGO_STYLE_OBLIQUE
                                                              : PANGO_STYLE_NORMAL);
    pango_font_description_set_absolute_size(P->fd, size * PANGO_SCALE);
    pango_layout_set_font_description(P->lay, P->fd);
    pango_layout_set_width(P->lay, w > 0 ? (int)(w * PANGO_SCALE) : -1);
    pango_layout_set_wrap(P->lay, PANGO_WRAP_WORD_CHAR);
    pango_layout_set_alignment(P->lay, align == RL_CENTER ? PANGO_ALIGN_CENTER
                                       : align == RL_RIGHT ? PANGO_ALIGN_RIGHT
                                                           : PANGO_ALIGN_LEFT);
    if (markup) {
        pango_layout_set_markup(P->lay, text, -1);
    } else {
        /* no hyphens where a long word is broken: text extraction sees the word */
        PangoAttrList *al = pango_attr_list_new();
        pango_attr_list_insert(al, pango_attr_insert_hyphens_new(FALSE));
        pango_layout_set_attributes(P->lay, al);
        pango_attr_list_unref(al);
        pango_layout_set_text(P->lay, text, -1);
    }
}

double rl_text_at(rl *L, double x, double y, double w, const char *text, int font, double size,
                  int align, int markup, int draw, const double rgb[3])
{
    if (!text || !*text) return 0;
    set_layout(L, w, text, font, size, align, markup);
    int pw, ph;
    pango_layout_get_size(((rl_priv *)L->priv)->lay, &pw, &ph);
    if (draw) {
        cairo_save(L->cr);
        if (rgb) cairo_set_source_rgb(L->cr, rgb[0], rgb[1], rgb[2]);
        else cairo_set_source_rgb(L->cr, 0.1, 0.1, 0.12);
        cairo_move_to(L->cr, x, y);
        pango_cairo_show_layout(L->cr, ((rl_priv *)L->priv)->lay);
        cairo_restore(L->cr);
    }
    return (double)ph / PANGO_SCALE;
}

double rl_text_w(rl *L, const char *text, int font, double size)
{
    if (!text || !*text) return 0;
    set_layout(L, -1, text, font, size, RL_LEFT, 0);
    int pw, ph;
    pango_layout_get_size(((rl_priv *)L->priv)->lay, &pw, &ph);
    return (double)pw / PANGO_SCALE;
}

static double usable(const rl *L)
{
    return L->page_h - L->top - L->bottom;
}

void rl_break(rl *L)
{
    if (!L->new_page || L->y <= L->top + 0.5) return;
    L->new_page(L, L->ctx);
    L->page++;
    L->y = L->top;
}

void rl_need(rl *L, double h)
{
    if (L->new_page && L->y + h > L->page_h - L->bottom) rl_break(L);
}

void rl_para(rl *L, const char *text, int font, double size, double space_after)
{
    if (!text || !*text) return;
    double w = rl_width(L);
    double h = rl_text_at(L, L->left, L->y, w, text, font, size, RL_LEFT, 0, 0, NULL);
    if (L->new_page && h > usable(L) * 0.9 && strchr(text, '\n')) {
        /* too tall for any page: flow it line by line */
        const char *p = text;
        while (*p) {
            size_t n = strcspn(p, "\n");
            char *line = sl_strndup(p, n);
            double lh = rl_text_at(L, L->left, L->y, w, *line ? line : " ", font, size, RL_LEFT,
                                   0, 0, NULL);
            rl_need(L, lh);
            rl_text_at(L, L->left, L->y, w, *line ? line : " ", font, size, RL_LEFT, 0, 1, NULL);
            L->y += lh;
            free(line);
            p += n;
            if (*p == '\n') p++;
        }
        L->y += space_after;
        return;
    }
    rl_need(L, h);
    rl_text_at(L, L->left, L->y, w, text, font, size, RL_LEFT, 0, 1, NULL);
    L->y += h + space_after;
}

void rl_heading(rl *L, const char *text, double size, double keep)
{
    double h = rl_text_at(L, L->left, L->y, rl_width(L), text, RL_BOLD, size, RL_LEFT, 0, 0, NULL);
    rl_need(L, h + keep);
    static const double navy[3] = {0.08, 0.2, 0.4};
    rl_text_at(L, L->left, L->y, rl_width(L), text, RL_BOLD, size, RL_LEFT, 0, 1, navy);
    L->y += h + size * 0.35;
}

static double row_height(rl *L, int ncols, const double *x, const double *w,
                         const char *const *cells, int font, double size)
{
    double h = 0;
    for (int c = 0; c < ncols; c++) {
        double ch = rl_text_at(L, x[c], 0, w[c], cells[c] ? cells[c] : "", font, size, RL_LEFT, 0,
                               0, NULL);
        if (ch > h) h = ch;
    }
    return h + 0.5 * size;
}

static void draw_row(rl *L, int ncols, const double *x, const double *w, const char *const *cells,
                     int font, double size, double h, int status, int header)
{
    cairo_t *cr = L->cr;
    double x0 = L->left, tw = rl_width(L);
    if (header || status) {
        cairo_save(cr);
        if (header) cairo_set_source_rgb(cr, 0.88, 0.91, 0.95);
        else if (status == 1) cairo_set_source_rgb(cr, 0.90, 0.97, 0.90);
        else cairo_set_source_rgb(cr, 0.99, 0.88, 0.88);
        cairo_rectangle(cr, x0, L->y, tw, h);
        cairo_fill(cr);
        cairo_restore(cr);
    }
    for (int c = 0; c < ncols; c++)
        rl_text_at(L, x[c], L->y + 0.25 * size, w[c], cells[c] ? cells[c] : "", font, size,
                   RL_LEFT, 0, 1, NULL);
    cairo_save(cr);
    cairo_set_source_rgb(cr, 0.75, 0.78, 0.82);
    cairo_set_line_width(cr, 0.4);
    cairo_move_to(cr, x0, L->y + h);
    cairo_line_to(cr, x0 + tw, L->y + h);
    cairo_stroke(cr);
    cairo_restore(cr);
}

int rl_table(rl *L, int ncols, const double *frac, const char *const *header,
             const char *const *cells, int nrows, const int *status, double size)
{
    double x[32], w[32], pad = 0.35 * size;
    if (ncols > 32) ncols = 32;
    double cx = L->left, tw = rl_width(L);
    for (int c = 0; c < ncols; c++) {
        x[c] = cx + pad;
        w[c] = frac[c] * tw - 2 * pad;
        cx += frac[c] * tw;
    }
    double hh = header ? row_height(L, ncols, x, w, header, RL_BOLD, size) : 0;
    double r0 = nrows > 0 ? row_height(L, ncols, x, w, cells, RL_SANS, size) : 0;
    rl_need(L, hh + r0);
    if (header) {
        draw_row(L, ncols, x, w, header, RL_BOLD, size, hh, 0, 1);
        L->y += hh;
    }
    int drawn = 0;
    for (int r = 0; r < nrows; r++) {
        const char *const *row = cells + (size_t)r * (size_t)ncols;
        double h = row_height(L, ncols, x, w, row, RL_SANS, size);
        if (L->y + h > L->page_h - L->bottom) {
            if (!L->new_page) break;
            rl_break(L);
            if (header) {
                draw_row(L, ncols, x, w, header, RL_BOLD, size, hh, 0, 1);
                L->y += hh;
            }
        }
        draw_row(L, ncols, x, w, row, RL_SANS, size, h, status ? status[r] : 0, 0);
        L->y += h;
        drawn++;
    }
    L->y += size * 0.8;
    return drawn;
}

static RsvgHandle *open_svg(const char *path, double *wpx, double *hpx)
{
    GError *err = NULL;
    RsvgHandle *h = rsvg_handle_new_from_file(path, &err);
    if (!h) {
        if (err) g_error_free(err);
        return NULL;
    }
    gdouble w = 0, hh = 0;
    if (!rsvg_handle_get_intrinsic_size_in_pixels(h, &w, &hh)) w = hh = 0;
    *wpx = w;
    *hpx = hh;
    return h;
}

double rl_svg_aspect(const char *path)
{
    double w, h;
    RsvgHandle *r = open_svg(path, &w, &h);
    if (!r) return 0;
    g_object_unref(r);
    return w > 0 ? h / w : 0;
}

double rl_svg(rl *L, const char *path, double x, double y, double w, double h, sl_err *e)
{
    double sw, sh;
    RsvgHandle *r = open_svg(path, &sw, &sh);
    if (!r || !(sw > 0) || !(sh > 0)) {
        if (r) g_object_unref(r);
        sl_seterr(e, SL_EXIT_INPUT, "%s: cannot read the SVG picture", path);
        return -1;
    }
    double s = fmin(w / sw, h / sh);
    double dw = sw * s, dh = sh * s;
    RsvgRectangle vp = {x + (w - dw) / 2, y, dw, dh};
    GError *err = NULL;
    cairo_save(L->cr);
    gboolean ok = rsvg_handle_render_document(r, L->cr, &vp, &err);
    cairo_restore(L->cr);
    g_object_unref(r);
    if (!ok) {
        sl_seterr(e, SL_EXIT_INPUT, "%s: librsvg: %s", path, err ? err->message : "render failed");
        if (err) g_error_free(err);
        return -1;
    }
    return dh;
}
