/*
** plot.c -- the plotting module: tick labelling, M4 decimation, figure and
** panel objects, layout (margins measured from the real text), legend and
** inset placement on a coarse occupancy grid of the data ink, and one drawing
** routine shared by the PNG (libpng, fast zlib settings), SVG and PDF writers.
**
** All drawing coordinates are PNG pixels ("px", y down). Vector surfaces get a
** px -> pt scale on the Cairo matrix, so the layout is identical in all three.
*/
#include "plot.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cairo.h>
#include <cairo-pdf.h>
#include <cairo-svg.h>
#include <pango/pangocairo.h>
#include <png.h>
#include <zlib.h>

#include "fontmap.h"

#define PDF_FIXED_DATE "2000-01-01T00:00:00Z"

/* Font sizes in points (scaled by the figure's scale). */
#define FS_TICK 12.0
#define FS_LABEL 14.0
#define FS_TITLE 14.0
#define FS_LEGEND 12.0
#define FS_NOTE 11.0
#define FS_INSET 10.0

#define CHUNK 1000      /* points per cairo_stroke on the direct path */
#define M4_DENSITY 4.0  /* points per pixel column above which M4 is used */
#define OCC_CELL 4.0    /* occupancy grid cell, px at scale 1 */
#define MAX_WARN 16

/* {=============================== ticks =================================== */

static const double TQ[] = {1, 5, 2, 2.5, 4, 3};
enum { NQ = 6 };

/* a * 10^z with an exact power of ten for |z| <= 22 (so 0.1 is 1/10). */
static double scaled(double a, int z)
{
    double p = 1;
    int k = z < 0 ? -z : z;
    while (k-- > 0) p *= 10;
    return z < 0 ? a / p : a * p;
}

static double coverage(double dmin, double dmax, double lmin, double lmax)
{
    double r = 0.1 * (dmax - dmin);
    return 1 - 0.5 * ((dmax - lmax) * (dmax - lmax) + (dmin - lmin) * (dmin - lmin)) / (r * r);
}

static double coverage_max(double dmin, double dmax, double span)
{
    double range = dmax - dmin;
    if (span <= range) return 1;
    double half = (span - range) / 2, r = 0.1 * range;
    return 1 - half * half / (r * r);
}

static double density(int k, int m, double dmin, double dmax, double lmin, double lmax)
{
    double r = (k - 1) / (lmax - lmin);
    double rt = (m - 1) / (fmax(lmax, dmax) - fmin(dmin, lmin));
    return 2 - fmax(r / rt, rt / r);
}

static double density_max(int k, int m)
{
    return k >= m ? 2 - (double)(k - 1) / (m - 1) : 1;
}

/* Minor intervals per major step, from the step's leading digits. */
static int minor_count(double qj)
{
    while (qj >= 10 - 1e-9) qj /= 10;
    static const struct { double m; int n; } tab[] = {
        {1, 5}, {2, 4}, {2.5, 5}, {3, 3}, {4, 4}, {5, 5}, {6, 3}, {8, 4}, {9, 3}};
    for (size_t i = 0; i < sizeof tab / sizeof tab[0]; i++)
        if (fabs(qj - tab[i].m) < 1e-6) return tab[i].n;
    return 1;
}

int plot_nice_ticks(double lo, double hi, int target, plot_ticks *out)
{
    if (!out || !isfinite(lo) || !isfinite(hi) || target < 2) return -1;
    if (lo > hi) {
        double t = lo;
        lo = hi;
        hi = t;
    }
    if (!isfinite(hi - lo)) return -1;
    double mag = fmax(fabs(lo), fabs(hi));
    if (hi - lo <= mag * 1e-12 || hi == lo) {
        double c = 0.5 * (lo + hi);
        double d = c == 0 ? 1 : 0.05 * fabs(c);
        lo = c - d;
        hi = c + d;
    }
    /* search on the range scaled to a span of 1..10, so extreme magnitudes
    ** (1e-300, 1e300) neither overflow nor lose the powers of ten */
    int sh = (int)floor(log10(hi - lo));
    double olo = lo, ohi = hi;
    lo = scaled(olo, -sh);
    hi = scaled(ohi, -sh);
    if (!isfinite(lo) || !isfinite(hi) || !(lo < hi)) return -1;
    const double w[4] = {0.25, 0.2, 0.5, 0.05};
    const int m = target;
    double best = -2, blmin = lo, bstep = (hi - lo), bq = 1;
    int bk = 2, bz = 0, bj = 1, found = 0;

    for (int j = 1; j <= 50; j++) {
        int stop = 0;
        for (int qi = 0; qi < NQ; qi++) {
            double q = TQ[qi];
            double sm = 1 - (double)qi / (NQ - 1) - j + 1;
            if (w[0] * sm + w[1] + w[2] + w[3] < best) {
                stop = 1;
                break;
            }
            for (int k = 2; k <= 10 * m + 10; k++) {
                double dm = density_max(k, m);
                if (w[0] * sm + w[1] + w[2] * dm + w[3] < best) break;
                double delta = (hi - lo) / (k + 1) / j / q;
                int z = (int)ceil(log10(delta));
                for (int zi = 0; zi < 40; zi++, z++) {
                    double step = scaled(j * q, z);
                    double cm = coverage_max(lo, hi, step * (k - 1));
                    if (w[0] * sm + w[1] * cm + w[2] * dm + w[3] < best) break;
                    double unit = scaled(q, z); /* step / j */
                    double min_start = floor(hi / step) * j - (double)(k - 1) * j;
                    double max_start = ceil(lo / step) * j;
                    if (min_start > max_start) continue;
                    if (max_start - min_start > 10000) continue;
                    for (double st = min_start; st <= max_start; st++) {
                        double lmin = st * unit;
                        double lmax = lmin + step * (k - 1);
                        int zero = fmod(st, (double)j) == 0 && lmin <= 0 && lmax >= 0;
                        double s = 1 - (double)qi / (NQ - 1) - j + zero;
                        double c = coverage(lo, hi, lmin, lmax);
                        double g = density(k, m, lo, hi, lmin, lmax);
                        double score = w[0] * s + w[1] * c + w[2] * g + w[3];
                        if (score > best) {
                            best = score;
                            blmin = lmin;
                            bstep = step;
                            bk = k;
                            bz = z;
                            bj = j;
                            bq = q;
                            found = 1;
                        }
                    }
                }
            }
        }
        if (stop) break;
    }
    if (!found) return -1;

    blmin = scaled(blmin, sh);
    bstep = scaled(bstep, sh);
    bz += sh;
    if (!isfinite(blmin) || !isfinite(bstep) || !(bstep > 0)) return -1;
    out->start = blmin;
    out->step = bstep;
    out->count = bk;
    out->minor = minor_count(bq * bj);
    double amax = fmax(fabs(blmin), fabs(blmin + bstep * (bk - 1)));
    int e10 = 0;
    if (amax >= 1e5 || (amax > 0 && amax < 1e-3)) e10 = (int)floor(log10(amax) + 1e-9);
    int prec = -(bz - e10) + (bq == 2.5 ? 1 : 0);
    out->exp10 = e10;
    out->precision = prec < 0 ? 0 : prec > 17 ? 17 : prec;
    return 0;
}

void plot_tick_label(const plot_ticks *t, double v, char *buf, size_t n)
{
    if (!buf || n == 0) return;
    buf[0] = 0;
    if (!t || !isfinite(v)) return;
    if (fabs(v) < fabs(t->step) * 1e-6) v = 0;
    double mant = t->exp10 ? scaled(v, -t->exp10) : v;
    char tmp[64];
    snprintf(tmp, sizeof tmp, "%.*f", t->precision, fabs(mant));
    int nonzero = 0;
    for (const char *c = tmp; *c; c++)
        if (*c >= '1' && *c <= '9') nonzero = 1;
    if (mant < 0 && nonzero)
        snprintf(buf, n, "\xe2\x88\x92%s", tmp);
    else
        snprintf(buf, n, "%s", tmp);
}

/* }========================================================================= */

/* {================================ M4 ===================================== */

static size_t m4_emit(const double *x, const double *y, size_t first, size_t imin, size_t imax,
                      size_t last, double *ox, double *oy, size_t o)
{
    size_t idx[4] = {first, imin < imax ? imin : imax, imin < imax ? imax : imin, last};
    size_t prev = (size_t)-1;
    for (int k = 0; k < 4; k++) {
        if (idx[k] == prev) continue;
        ox[o] = x[idx[k]];
        oy[o] = y[idx[k]];
        o++;
        prev = idx[k];
    }
    return o;
}

size_t plot_m4(const double *x, const double *y, size_t n, double x0, double x1, int ncols,
               double *ox, double *oy)
{
    if (!x || !y || !ox || !oy || n == 0 || ncols < 1 || !isfinite(x0) || !isfinite(x1) ||
        !(x1 > x0))
        return 0;
    double k = ncols / (x1 - x0);
    size_t o = 0, first = 0, last = 0, imin = 0, imax = 0;
    long cur = -1;
    int have = 0;
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(x[i]) || !isfinite(y[i])) continue;
        double c = floor((x[i] - x0) * k);
        long col = c < 0 ? 0 : c >= ncols ? ncols - 1 : (long)c;
        if (have && col <= cur) {
            last = i;
            if (y[i] < y[imin]) imin = i;
            if (y[i] > y[imax]) imax = i;
            continue;
        }
        if (have) o = m4_emit(x, y, first, imin, imax, last, ox, oy, o);
        have = 1;
        cur = col;
        first = last = imin = imax = i;
    }
    if (have) o = m4_emit(x, y, first, imin, imax, last, ox, oy, o);
    return o;
}

/* }========================================================================= */

/* {=============================== styles ================================== */

static const double PALETTE[7][3] = {
    {0 / 255.0, 114 / 255.0, 178 / 255.0},   /* blue */
    {213 / 255.0, 94 / 255.0, 0 / 255.0},    /* vermillion */
    {0 / 255.0, 158 / 255.0, 115 / 255.0},   /* bluish green */
    {204 / 255.0, 121 / 255.0, 167 / 255.0}, /* reddish purple */
    {230 / 255.0, 159 / 255.0, 0 / 255.0},   /* orange */
    {86 / 255.0, 180 / 255.0, 233 / 255.0},  /* sky blue */
    {0, 0, 0},                               /* black */
};

/* Dash patterns in px at scale 1 (0-terminated). */
static const double DASHES[6][7] = {
    {0},
    {8, 4, 0},
    {2.2, 3, 0},
    {8, 3, 2.2, 3, 0},
    {14, 4.5, 0},
    {8, 3, 2.2, 3, 2.2, 3, 0},
};

static int style_mod(int s, int n)
{
    return ((s % n) + n) % n;
}

void plot_style_rgb(int style, double rgb[3])
{
    const double *c = PALETTE[style_mod(style, 7)];
    rgb[0] = c[0];
    rgb[1] = c[1];
    rgb[2] = c[2];
}

/* }========================================================================= */

/* {=============================== objects ================================= */

typedef struct text {
    char *markup;
    char *plain;
} text;

typedef struct item { /* a series (y2 == NULL) or a band (y = lower, y2 = upper) */
    double *x, *y, *y2;
    size_t n;
    text label;
    int style;
    int mono;      /* finite x values are non-decreasing */
    int allx;      /* every x is finite (binary search allowed) */
    int has_data;  /* at least one finite point */
} item;

typedef struct vmark {
    double x;
    text label;
} vmark;

typedef struct axes { /* a plot area and the data window it shows */
    double x, y, w, h;
    double xlo, xhi, ylo, yhi;
} axes;

typedef struct lay { /* per-render layout scratch of one panel */
    double cell[4];
    double xlo, xhi, ylo, yhi;
    plot_ticks xt, yt;
    double ml, mr, mt, mb;
    axes ax;
    int outside;      /* legend outside on the right */
    double legw, legh, rowh;
    int nleg;
} lay;

struct plot_panel {
    plot_fig *fig;
    int row, col;
    text title, xlabel, ylabel, letter;
    double xlim[2], ylim[2];
    int grid;
    plot_loc legend;
    item *lines;
    size_t nlines, caplines;
    item *bands;
    size_t nbands, capbands;
    vmark *vl;
    size_t nvl, capvl;
    int inset_on;
    double inset_win[4];
    plot_loc inset_where;
    int nodata;
    /* results of the last render */
    int rendered, legend_shown, inset_shown;
    double r_area[4], r_legend[4], r_inset[4];
    plot_loc legend_used, inset_used;
    lay L;
};

struct plot_fig {
    int rows, cols, w, h;
    double scale;
    plot_panel *panels;
    int nwarn;
    char warn[MAX_WARN][256];
};

static void text_free(text *t)
{
    free(t->markup);
    free(t->plain);
    t->markup = t->plain = NULL;
}

/* Validates markup with Pango's parser and stores it with its plain text. */
static int text_set(text *t, const char *markup, sl_err *e)
{
    if (!markup || !*markup) {
        text_free(t);
        return 0;
    }
    char *plain = NULL;
    GError *ge = NULL;
    if (!pango_parse_markup(markup, -1, 0, NULL, &plain, NULL, &ge)) {
        sl_seterr(e, SL_EXIT_INPUT, "invalid label markup \"%s\": %s", markup,
                  ge ? ge->message : "parse error");
        if (ge) g_error_free(ge);
        return -1;
    }
    text_free(t);
    t->markup = sl_strdup(markup);
    t->plain = sl_strdup(plain);
    g_free(plain);
    return 0;
}

static PangoFontMap *g_fontmap;

/* Creates (once) a Pango font map over a private fontconfig configuration that
** holds only the DejaVu Sans files, so no system font can change the output. */
static PangoFontMap *font_map(sl_err *e)
{
    if (g_fontmap) return g_fontmap;
    static const char *const files[] = {"DejaVuSans.ttf", "DejaVuSans-Bold.ttf",
                                        "DejaVuSans-Oblique.ttf", "DejaVuSans-BoldOblique.ttf"};
    g_fontmap = font_map_new(files, sizeof files / sizeof files[0], 1u, "figure", e);
    return g_fontmap;
}

void plot_release_fonts(void)
{
    if (g_fontmap) g_object_unref(g_fontmap);
    g_fontmap = NULL;
}

plot_fig *plot_fig_new(int rows, int cols, int width_px, int height_px, double scale, sl_err *e)
{
    if (!(scale > 0)) scale = 1;
    if (rows < 1 || rows > PLOT_MAX_GRID || cols < 1 || cols > PLOT_MAX_GRID) {
        sl_seterr(e, SL_EXIT_INPUT, "figure grid %dx%d: rows and cols must be 1..%d", rows, cols,
                  PLOT_MAX_GRID);
        return NULL;
    }
    if (!isfinite(scale) || scale < 0.1 || scale > 20) {
        sl_seterr(e, SL_EXIT_INPUT, "figure scale %g: must be 0.1..20", scale);
        return NULL;
    }
    if (width_px <= 0) width_px = (int)lround(PLOT_DEFAULT_WIDTH * scale);
    if (height_px <= 0) height_px = (int)lround(PLOT_DEFAULT_HEIGHT * scale);
    if (width_px < 64 || width_px > 8192 || height_px < 64 || height_px > 8192) {
        sl_seterr(e, SL_EXIT_INPUT,
                  "figure size %dx%d px: each side must be 64..8192 (lower --dpi or the "
                  "figure's size key)",
                  width_px, height_px);
        return NULL;
    }
    if (!font_map(e)) return NULL;
    plot_fig *f = sl_calloc(1, sizeof *f);
    f->rows = rows;
    f->cols = cols;
    f->w = width_px;
    f->h = height_px;
    f->scale = scale;
    f->panels = sl_calloc((size_t)(rows * cols), sizeof *f->panels);
    for (int i = 0; i < rows * cols; i++) {
        plot_panel *p = &f->panels[i];
        p->fig = f;
        p->row = i / cols;
        p->col = i % cols;
        p->xlim[0] = p->xlim[1] = p->ylim[0] = p->ylim[1] = NAN;
        p->legend = PLOT_LOC_AUTO;
    }
    return f;
}

static void item_free(item *it)
{
    free(it->x);
    free(it->y);
    free(it->y2);
    text_free(&it->label);
}

void plot_fig_free(plot_fig **fp)
{
    if (!fp || !*fp) return;
    plot_fig *f = *fp;
    for (int i = 0; i < f->rows * f->cols; i++) {
        plot_panel *p = &f->panels[i];
        text_free(&p->title);
        text_free(&p->xlabel);
        text_free(&p->ylabel);
        text_free(&p->letter);
        for (size_t k = 0; k < p->nlines; k++) item_free(&p->lines[k]);
        for (size_t k = 0; k < p->nbands; k++) item_free(&p->bands[k]);
        for (size_t k = 0; k < p->nvl; k++) text_free(&p->vl[k].label);
        free(p->lines);
        free(p->bands);
        free(p->vl);
    }
    free(f->panels);
    free(f);
    *fp = NULL;
}

int plot_fig_width(const plot_fig *f)
{
    return f ? f->w : 0;
}

int plot_fig_height(const plot_fig *f)
{
    return f ? f->h : 0;
}

plot_panel *plot_fig_panel(plot_fig *f, int row, int col)
{
    if (!f || row < 0 || row >= f->rows || col < 0 || col >= f->cols) return NULL;
    return &f->panels[row * f->cols + col];
}

int plot_fig_warning_count(const plot_fig *f)
{
    return f ? f->nwarn : 0;
}

const char *plot_fig_warning(const plot_fig *f, int i)
{
    if (!f || i < 0 || i >= f->nwarn || i >= MAX_WARN) return NULL;
    return f->warn[i];
}

int plot_panel_set_title(plot_panel *p, const char *markup, sl_err *e)
{
    return text_set(&p->title, markup, e);
}

int plot_panel_set_xlabel(plot_panel *p, const char *markup, sl_err *e)
{
    return text_set(&p->xlabel, markup, e);
}

int plot_panel_set_ylabel(plot_panel *p, const char *markup, sl_err *e)
{
    return text_set(&p->ylabel, markup, e);
}

int plot_panel_set_letter(plot_panel *p, const char *markup, sl_err *e)
{
    return text_set(&p->letter, markup, e);
}

static int set_lim(double lim[2], double lo, double hi, const char *what, sl_err *e)
{
    if (isinf(lo) || isinf(hi))
        return sl_seterr(e, SL_EXIT_INPUT, "%s: limits must be finite or NAN (automatic)", what);
    if (!isnan(lo) && !isnan(hi) && !(lo < hi))
        return sl_seterr(e, SL_EXIT_INPUT, "%s: lower limit %g must be below upper limit %g",
                         what, lo, hi);
    lim[0] = lo;
    lim[1] = hi;
    return 0;
}

int plot_panel_set_xlim(plot_panel *p, double lo, double hi, sl_err *e)
{
    return set_lim(p->xlim, lo, hi, "xlim", e);
}

int plot_panel_set_ylim(plot_panel *p, double lo, double hi, sl_err *e)
{
    return set_lim(p->ylim, lo, hi, "ylim", e);
}

void plot_panel_set_grid(plot_panel *p, int on)
{
    p->grid = on != 0;
}

void plot_panel_set_legend(plot_panel *p, plot_loc loc)
{
    p->legend = (loc < PLOT_LOC_AUTO || loc > PLOT_LOC_NONE) ? PLOT_LOC_AUTO : loc;
}

static double *dup_doubles(const double *a, size_t n)
{
    double *d = sl_reallocarray(NULL, n ? n : 1, sizeof *d);
    if (n) memcpy(d, a, n * sizeof *d);
    return d;
}

static void warn(plot_fig *f, const char *msg)
{
    if (f->nwarn < MAX_WARN) snprintf(f->warn[f->nwarn], sizeof f->warn[0], "%s", msg);
    f->nwarn++;
}

/* Copies the data into a new item of list *v; shared by series and bands. */
static int add_item(plot_panel *p, item **v, size_t *nv, size_t *cap, const double *x,
                    const double *y, const double *y2, size_t n, const char *label, int style,
                    const char *kind, sl_err *e)
{
    if (n > 0 && (!x || !y || (kind[0] == 'b' && !y2)))
        return sl_seterr(e, SL_EXIT_INPUT, "%s \"%s\": %zu points but no data arrays", kind,
                         label ? label : "", n);
    text lab = {0};
    if (text_set(&lab, label, e) != 0) return -1;
    if (*nv == *cap) {
        *cap = *cap ? 2 * *cap : 4;
        *v = sl_reallocarray(*v, *cap, sizeof **v);
    }
    item *it = &(*v)[(*nv)++];
    memset(it, 0, sizeof *it);
    it->n = n;
    it->x = dup_doubles(x, n);
    it->y = dup_doubles(y, n);
    if (y2) it->y2 = dup_doubles(y2, n);
    it->label = lab;
    it->style = style;
    it->mono = 1;
    it->allx = 1;
    double lastx = -INFINITY;
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(x[i])) {
            it->allx = 0;
            continue;
        }
        if (x[i] < lastx) it->mono = 0;
        lastx = x[i];
        if (isfinite(y[i]) && (!y2 || isfinite(y2[i]))) it->has_data = 1;
    }
    if (!it->has_data) {
        p->nodata++;
        char msg[256];
        snprintf(msg, sizeof msg, "panel %d,%d: %s \"%s\": no finite data, drawn as \"no data\"",
                 p->row + 1, p->col + 1, kind, lab.plain ? lab.plain : "(unlabelled)");
        warn(p->fig, msg);
    }
    return 0;
}

int plot_panel_add_series(plot_panel *p, const double *x, const double *y, size_t n,
                          const char *label, int style, sl_err *e)
{
    return add_item(p, &p->lines, &p->nlines, &p->caplines, x, y, NULL, n, label, style,
                    "series", e);
}

int plot_panel_add_band(plot_panel *p, const double *x, const double *ylo, const double *yhi,
                        size_t n, const char *label, int style, sl_err *e)
{
    return add_item(p, &p->bands, &p->nbands, &p->capbands, x, ylo, yhi, n, label, style, "band",
                    e);
}

int plot_panel_add_vline(plot_panel *p, double x, const char *label, sl_err *e)
{
    if (!isfinite(x)) return sl_seterr(e, SL_EXIT_INPUT, "marker line: x must be finite");
    text lab = {0};
    if (text_set(&lab, label, e) != 0) return -1;
    if (p->nvl == p->capvl) {
        p->capvl = p->capvl ? 2 * p->capvl : 4;
        p->vl = sl_reallocarray(p->vl, p->capvl, sizeof *p->vl);
    }
    p->vl[p->nvl].x = x;
    p->vl[p->nvl].label = lab;
    p->nvl++;
    return 0;
}

int plot_panel_set_inset(plot_panel *p, double wx0, double wx1, double wy0, double wy1,
                         plot_loc where, sl_err *e)
{
    if (!isfinite(wx0) || !isfinite(wx1) || !(wx0 < wx1))
        return sl_seterr(e, SL_EXIT_INPUT, "inset: x window %g..%g must be finite with x0 < x1",
                         wx0, wx1);
    if (isinf(wy0) || isinf(wy1) || (!isnan(wy0) && !isnan(wy1) && !(wy0 < wy1)))
        return sl_seterr(e, SL_EXIT_INPUT, "inset: y window %g..%g must have y0 < y1 (or NAN)",
                         wy0, wy1);
    if (where == PLOT_LOC_NONE || where == PLOT_LOC_OUTSIDE_RIGHT || where < PLOT_LOC_AUTO ||
        where > PLOT_LOC_NONE)
        return sl_seterr(e, SL_EXIT_INPUT, "inset: location must be a corner or automatic");
    p->inset_on = 1;
    p->inset_win[0] = wx0;
    p->inset_win[1] = wx1;
    p->inset_win[2] = wy0;
    p->inset_win[3] = wy1;
    p->inset_where = where;
    return 0;
}

int plot_panel_no_data(const plot_panel *p)
{
    return p ? p->nodata : 0;
}

static int get_rect(const double src[4], double r[4])
{
    if (r) memcpy(r, src, 4 * sizeof *r);
    return 0;
}

int plot_panel_area(const plot_panel *p, double r[4])
{
    if (!p || !p->rendered) return -1;
    return get_rect(p->r_area, r);
}

int plot_panel_legend_box(const plot_panel *p, double r[4], plot_loc *where)
{
    if (!p || !p->rendered || !p->legend_shown) return -1;
    if (where) *where = p->legend_used;
    return get_rect(p->r_legend, r);
}

int plot_panel_inset_box(const plot_panel *p, double r[4], plot_loc *where)
{
    if (!p || !p->rendered || !p->inset_shown) return -1;
    if (where) *where = p->inset_used;
    return get_rect(p->r_inset, r);
}

/* }========================================================================= */

/* {============================ drawing context ============================ */

typedef struct dc {
    cairo_t *cr;
    PangoContext *pc;
    PangoFontDescription *fd;
    double s;      /* figure scale */
    double pxpt;   /* px per pt */
    int raster;    /* snap strokes to device pixels */
    sl_buf *tl;    /* SVG text layer, or NULL */
    double vk;     /* px -> output units (text layer) */
} dc;

static PangoLayout *mk_layout(dc *d, const char *markup, double pt, int bold, int italic)
{
    PangoLayout *l = pango_layout_new(d->pc);
    pango_font_description_set_absolute_size(d->fd, pt * d->pxpt * PANGO_SCALE);
    pango_font_description_set_weight(d->fd, bold ? PANGO_WEIGHT_BOLD : PANGO_WEIGHT_NORMAL);
    pango_font_description_set_style(d->fd, italic ? PANGO_STYLE_OBLIQUE : PANGO_STYLE_NORMAL);
    pango_layout_set_font_description(l, d->fd);
    pango_layout_set_markup(l, markup, -1);
    return l;
}

static void text_size(dc *d, const char *markup, double pt, int bold, double *w, double *h)
{
    *w = *h = 0;
    if (!markup || !*markup) return;
    PangoLayout *l = mk_layout(d, markup, pt, bold, 0);
    PangoRectangle lr;
    pango_layout_get_extents(l, NULL, &lr);
    *w = lr.width / (double)PANGO_SCALE;
    *h = lr.height / (double)PANGO_SCALE;
    g_object_unref(l);
}

static void xml_escape(sl_buf *b, const char *s)
{
    for (; *s; s++) {
        switch (*s) {
        case '&': sl_buf_puts(b, "&amp;"); break;
        case '<': sl_buf_puts(b, "&lt;"); break;
        case '>': sl_buf_puts(b, "&gt;"); break;
        case '"': sl_buf_puts(b, "&quot;"); break;
        default: sl_buf_put(b, s, 1);
        }
    }
}

/* Draws markup with its logical box anchored at (x, y): ax, ay are the anchor
** as fractions of the box (0 left/top .. 1 right/bottom) in the text's own
** frame, rotated by angle (radians, clockwise on screen). Records the plain
** text for the SVG text layer. */
static void draw_text(dc *d, const char *markup, const char *plain, double pt, int bold,
                      int italic, double x, double y, double ax, double ay, double angle)
{
    if (!markup || !*markup) return;
    cairo_t *cr = d->cr;
    PangoLayout *l = mk_layout(d, markup, pt, bold, italic);
    PangoRectangle lr;
    pango_layout_get_extents(l, NULL, &lr);
    double w = lr.width / (double)PANGO_SCALE, h = lr.height / (double)PANGO_SCALE;
    double ox = -ax * w - lr.x / (double)PANGO_SCALE, oy = -ay * h - lr.y / (double)PANGO_SCALE;
    cairo_save(cr);
    cairo_translate(cr, x, y);
    if (angle != 0) cairo_rotate(cr, angle);
    cairo_move_to(cr, ox, oy);
    pango_cairo_update_layout(cr, l);
    pango_cairo_show_layout(cr, l);
    cairo_restore(cr);
    if (d->tl && plain && *plain) {
        double base = pango_layout_get_baseline(l) / (double)PANGO_SCALE;
        double u = ox, v = oy + base;
        double c = cos(angle), s = sin(angle);
        double tx = (x + u * c - v * s) * d->vk, ty = (y + u * s + v * c) * d->vk;
        sl_buf_printf(d->tl, "<text x=\"%.2f\" y=\"%.2f\" font-size=\"%.2f\" textLength=\"%.2f\""
                             " lengthAdjust=\"spacingAndGlyphs\"",
                      tx, ty, pt * d->pxpt * d->vk, w * d->vk);
        if (angle != 0)
            sl_buf_printf(d->tl, " transform=\"rotate(%.3f %.2f %.2f)\"", angle * 180 / M_PI, tx,
                          ty);
        sl_buf_puts(d->tl, ">");
        xml_escape(d->tl, plain);
        sl_buf_puts(d->tl, "</text>\n");
    }
    g_object_unref(l);
}

/* Snaps a user coordinate so that a stroke of user width lw is crisp on the
** device: integer + 0.5 for odd device widths, integer for even ones. */
static double snap1(dc *d, double v, double lw, int horiz)
{
    if (!d->raster) return v;
    double x = horiz ? v : 0, y = horiz ? 0 : v, wx = lw, wy = 0;
    cairo_user_to_device(d->cr, &x, &y);
    cairo_user_to_device_distance(d->cr, &wx, &wy);
    long dw = lround(fabs(wx));
    double dv = horiz ? x : y;
    dv = (dw % 2) ? floor(dv) + 0.5 : round(dv);
    if (horiz)
        x = dv;
    else
        y = dv;
    cairo_device_to_user(d->cr, &x, &y);
    return horiz ? x : y;
}

static double axis_lw(dc *d)
{
    double lw = round(1.0 * d->s);
    return lw < 1 ? 1 : lw;
}

static void set_grey(cairo_t *cr, double g)
{
    cairo_set_source_rgb(cr, g, g, g);
}

/* Maps data to px; clamps far-off values so Cairo's fixed point never wraps. */
static double map_x(const axes *a, double v)
{
    double p = a->x + (v - a->xlo) / (a->xhi - a->xlo) * a->w;
    return p < -1e6 ? -1e6 : p > 1e6 ? 1e6 : p;
}

static double map_y(const axes *a, double v)
{
    double p = a->y + a->h - (v - a->ylo) / (a->yhi - a->ylo) * a->h;
    return p < -1e6 ? -1e6 : p > 1e6 ? 1e6 : p;
}

/* }========================================================================= */

/* {================================ layout ================================= */

/* Indices i with start + i*step inside [lo, hi] (empty when not computable). */
static void tick_range(const plot_ticks *t, double lo, double hi, long *i0, long *i1)
{
    double eps = t->step * 1e-6;
    double a = ceil((lo - eps - t->start) / t->step), b = floor((hi + eps - t->start) / t->step);
    if (!(t->step > 0) || !isfinite(a) || !isfinite(b) || fabs(a) > 1e9 || fabs(b) > 1e9) {
        *i0 = 0;
        *i1 = -1;
        return;
    }
    *i0 = (long)a;
    *i1 = (long)b;
    if (*i1 - *i0 > 200) *i1 = *i0 + 200;
}

/* Ticks for an axis of length len px, with labels that do not collide;
** returns the widest and tallest label. */
static void axis_ticks(dc *d, double lo, double hi, double len, int horiz, double pt,
                       double spacing, plot_ticks *t, double *maxw, double *maxh)
{
    int target = (int)(len / (spacing * d->s));
    if (target < 3) target = 3;
    if (target > 10) target = 10;
    int shrunk = 0, grown = 0;
    for (;;) {
        if (plot_nice_ticks(lo, hi, target, t) != 0) {
            t->start = lo;
            t->step = hi - lo;
            t->count = 2;
            t->precision = 3;
            t->exp10 = 0;
            t->minor = 1;
        }
        long i0, i1;
        tick_range(t, lo, hi, &i0, &i1);
        *maxw = *maxh = 0;
        for (long i = i0; i <= i1; i++) {
            char buf[64];
            double w, h;
            plot_tick_label(t, t->start + (double)i * t->step, buf, sizeof buf);
            text_size(d, buf, pt, 0, &w, &h);
            if (w > *maxw) *maxw = w;
            if (h > *maxh) *maxh = h;
        }
        long n = i1 - i0 + 1;
        double need = horiz ? (double)n * (*maxw + 1.2 * pt * d->pxpt) : (double)n * (*maxh * 1.3);
        if (need > len && target > 2 && !grown) {
            target--; /* labels would collide */
            shrunk = 1;
        } else if (n < 3 && target < 12 && !shrunk) {
            target++; /* the nice ticks fell mostly outside the limits */
            grown = 1;
        } else {
            break;
        }
    }
}

/* Axis limits from the data extent [d0, d1]: an empty extent becomes [0, 1],
** a degenerate one is widened around its value, then padded by frac of the
** span; a finite user limit (lim[0], lim[1]) replaces the padded end. */
static void axis_range(double d0, double d1, double frac, const double lim[2], double *lo,
                       double *hi)
{
    if (!(d0 <= d1)) {
        d0 = 0;
        d1 = 1;
    }
    if (d1 - d0 <= 1e-12 * fmax(fabs(d0), fabs(d1))) {
        double dd = d0 == 0 ? 0.5 : 0.05 * fabs(d0);
        d0 -= dd;
        d1 += dd;
    }
    double pad = frac * (d1 - d0);
    *lo = isnan(lim[0]) ? d0 - pad : lim[0];
    *hi = isnan(lim[1]) ? d1 + pad : lim[1];
    if (!(*lo < *hi)) *hi = *lo + fmax(1e-9, fabs(*lo) * 0.1);
}

/* Automatic data limits of the panel; y only over data inside the x limits. */
static void data_limits(const plot_panel *p, lay *L)
{
    double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
    for (int pass = 0; pass < 2; pass++) {
        const item *v = pass ? p->bands : p->lines;
        size_t nv = pass ? p->nbands : p->nlines;
        for (size_t k = 0; k < nv; k++) {
            const item *it = &v[k];
            for (size_t i = 0; i < it->n; i++) {
                if (!isfinite(it->x[i]) || !isfinite(it->y[i])) continue;
                if (it->y2 && !isfinite(it->y2[i])) continue;
                x0 = fmin(x0, it->x[i]);
                x1 = fmax(x1, it->x[i]);
            }
        }
    }
    for (size_t k = 0; k < p->nvl; k++) {
        x0 = fmin(x0, p->vl[k].x);
        x1 = fmax(x1, p->vl[k].x);
    }
    axis_range(x0, x1, 0.03, p->xlim, &L->xlo, &L->xhi);

    for (int pass = 0; pass < 2; pass++) {
        const item *v = pass ? p->bands : p->lines;
        size_t nv = pass ? p->nbands : p->nlines;
        for (size_t k = 0; k < nv; k++) {
            const item *it = &v[k];
            for (size_t i = 0; i < it->n; i++) {
                double xi = it->x[i];
                if (!isfinite(xi) || xi < L->xlo || xi > L->xhi) continue;
                if (isfinite(it->y[i])) {
                    y0 = fmin(y0, it->y[i]);
                    y1 = fmax(y1, it->y[i]);
                }
                if (it->y2 && isfinite(it->y2[i])) {
                    y0 = fmin(y0, it->y2[i]);
                    y1 = fmax(y1, it->y2[i]);
                }
            }
        }
    }
    axis_range(y0, y1, 0.05, p->ylim, &L->ylo, &L->yhi);
    /* data near +-DBL_MAX: keep the spans finite so the mapping stays defined */
    const double big = 4e307;
    if (!isfinite(L->xhi - L->xlo)) {
        L->xlo = fmax(L->xlo, -big);
        L->xhi = fmin(L->xhi, big);
    }
    if (!isfinite(L->yhi - L->ylo)) {
        L->ylo = fmax(L->ylo, -big);
        L->yhi = fmin(L->yhi, big);
    }
}

/* Markup shown for an item in the legend ("label (no data)" when empty). */
static char *legend_markup(const item *it)
{
    if (it->has_data) return sl_strdup(it->label.markup);
    return sl_aprintf("%s <i>(no data)</i>", it->label.markup);
}

static void legend_size(dc *d, const plot_panel *p, lay *L)
{
    double s = d->s, maxw = 0, maxh = 0;
    L->nleg = 0;
    for (int pass = 0; pass < 2; pass++) {
        const item *v = pass ? p->bands : p->lines;
        size_t nv = pass ? p->nbands : p->nlines;
        for (size_t k = 0; k < nv; k++) {
            if (!v[k].label.markup) continue;
            char *m = legend_markup(&v[k]);
            double w, h;
            text_size(d, m, FS_LEGEND, 0, &w, &h);
            free(m);
            maxw = fmax(maxw, w);
            maxh = fmax(maxh, h);
            L->nleg++;
        }
    }
    L->rowh = maxh + 3 * s;
    L->legw = 10 * s + 36 * s + 8 * s + maxw + 10 * s;
    L->legh = 7 * s * 2 + L->nleg * L->rowh;
}

/* Margins around the plot area for a given area size. */
static void panel_margins(dc *d, const plot_panel *p, lay *L, double aw, double ah)
{
    double s = d->s, pad = 10 * s, gap = 7 * s, tl = 6 * s, tg = 4 * s;
    double yw, yh, xw, xh, w, h;
    axis_ticks(d, L->ylo, L->yhi, ah, 0, FS_TICK, 75, &L->yt, &yw, &yh);
    axis_ticks(d, L->xlo, L->xhi, aw, 1, FS_TICK, 150, &L->xt, &xw, &xh);
    text_size(d, p->ylabel.markup, FS_LABEL, 0, &w, &h);
    L->ml = pad + (h > 0 ? h + gap : 0) + yw + tg + tl;
    text_size(d, p->xlabel.markup, FS_LABEL, 0, &w, &h);
    L->mb = pad + (h > 0 ? h + gap : 0) + xh + tg + tl;
    double th, lh;
    text_size(d, p->title.markup, FS_TITLE, 0, &w, &th);
    text_size(d, p->letter.markup, FS_TITLE, 1, &w, &lh);
    double top = fmax(th, lh);
    if (L->yt.exp10) top = fmax(top, yh);
    L->mt = pad + (top > 0 ? top + gap : yh * 0.5);
    L->mr = pad + fmax(xw * 0.5, 4 * s);
    if (L->outside) L->mr = pad + L->legw + 12 * s;
}

static void fig_layout(dc *d, plot_fig *f)
{
    double cw = f->w / (double)f->cols, ch = f->h / (double)f->rows, s = d->s;
    int np = f->rows * f->cols;
    for (int i = 0; i < np; i++) {
        plot_panel *p = &f->panels[i];
        lay *L = &p->L;
        L->cell[0] = p->col * cw;
        L->cell[1] = p->row * ch;
        L->cell[2] = cw;
        L->cell[3] = ch;
        data_limits(p, L);
        legend_size(d, p, L);
        double aw = fmax(cw - 130 * s, 20), ah = fmax(ch - 110 * s, 20);
        for (int it = 0; it < 2; it++) {
            panel_margins(d, p, L, aw, ah);
            aw = fmax(cw - L->ml - L->mr, 20);
            ah = fmax(ch - L->mt - L->mb, 20);
        }
    }
    /* align plot areas: same left/right edges in a column, top/bottom in a row */
    for (int c = 0; c < f->cols; c++) {
        double ml = 0, mr = 0;
        for (int r = 0; r < f->rows; r++) {
            ml = fmax(ml, f->panels[r * f->cols + c].L.ml);
            mr = fmax(mr, f->panels[r * f->cols + c].L.mr);
        }
        for (int r = 0; r < f->rows; r++) {
            f->panels[r * f->cols + c].L.ml = ml;
            f->panels[r * f->cols + c].L.mr = mr;
        }
    }
    for (int r = 0; r < f->rows; r++) {
        double mt = 0, mb = 0;
        for (int c = 0; c < f->cols; c++) {
            mt = fmax(mt, f->panels[r * f->cols + c].L.mt);
            mb = fmax(mb, f->panels[r * f->cols + c].L.mb);
        }
        for (int c = 0; c < f->cols; c++) {
            f->panels[r * f->cols + c].L.mt = mt;
            f->panels[r * f->cols + c].L.mb = mb;
        }
    }
    for (int i = 0; i < np; i++) {
        lay *L = &f->panels[i].L;
        double x0 = round(L->cell[0] + L->ml), y0 = round(L->cell[1] + L->mt);
        double x1 = round(L->cell[0] + L->cell[2] - L->mr);
        double y1 = round(L->cell[1] + L->cell[3] - L->mb);
        L->ax.x = x0;
        L->ax.y = y0;
        L->ax.w = fmax(x1 - x0, 10);
        L->ax.h = fmax(y1 - y0, 10);
        L->ax.xlo = L->xlo;
        L->ax.xhi = L->xhi;
        L->ax.ylo = L->ylo;
        L->ax.yhi = L->yhi;
        double w, h;
        axis_ticks(d, L->ylo, L->yhi, L->ax.h, 0, FS_TICK, 75, &L->yt, &w, &h);
        axis_ticks(d, L->xlo, L->xhi, L->ax.w, 1, FS_TICK, 150, &L->xt, &w, &h);
    }
}

/* }========================================================================= */

/* {========================= occupancy and placement ======================= */

typedef struct occ {
    int gw, gh;
    double cs, x0, y0;
    int *v;
} occ;

static void occ_init(occ *o, const axes *a, double s)
{
    o->cs = OCC_CELL * s;
    o->x0 = a->x;
    o->y0 = a->y;
    o->gw = (int)ceil(a->w / o->cs);
    o->gh = (int)ceil(a->h / o->cs);
    o->v = sl_calloc((size_t)o->gw * (size_t)o->gh, sizeof *o->v);
}

static void occ_ink(occ *o, int gx, int gy)
{
    if (gx < 0 || gy < 0 || gx >= o->gw || gy >= o->gh) return;
    int *c = &o->v[(size_t)gy * (size_t)o->gw + (size_t)gx];
    if (*c == 0) *c = 1;
}

static void occ_seg(occ *o, double ax, double ay, double bx, double by)
{
    double gx0 = (ax - o->x0) / o->cs, gy0 = (ay - o->y0) / o->cs;
    double gx1 = (bx - o->x0) / o->cs, gy1 = (by - o->y0) / o->cs;
    if ((gx0 < 0 && gx1 < 0) || (gy0 < 0 && gy1 < 0) || (gx0 >= o->gw && gx1 >= o->gw) ||
        (gy0 >= o->gh && gy1 >= o->gh))
        return;
    double len = fmax(fabs(gx1 - gx0), fabs(gy1 - gy0));
    int steps = len > 4 * (o->gw + o->gh) ? 4 * (o->gw + o->gh) : (int)ceil(len);
    for (int k = 0; k <= steps; k++) {
        double t = steps ? (double)k / steps : 0;
        occ_ink(o, (int)floor(gx0 + t * (gx1 - gx0)), (int)floor(gy0 + t * (gy1 - gy0)));
    }
}

/* Adds val to every cell touching the px rectangle r (reserved regions). */
static void occ_add(occ *o, const double r[4], int val)
{
    int gx0 = (int)floor((r[0] - o->x0) / o->cs), gy0 = (int)floor((r[1] - o->y0) / o->cs);
    int gx1 = (int)floor((r[0] + r[2] - o->x0) / o->cs);
    int gy1 = (int)floor((r[1] + r[3] - o->y0) / o->cs);
    for (int gy = gy0 < 0 ? 0 : gy0; gy <= gy1 && gy < o->gh; gy++)
        for (int gx = gx0 < 0 ? 0 : gx0; gx <= gx1 && gx < o->gw; gx++)
            o->v[(size_t)gy * (size_t)o->gw + (size_t)gx] += val;
}

static long occ_score(const occ *o, const double r[4], long *cells)
{
    int gx0 = (int)floor((r[0] - o->x0) / o->cs), gy0 = (int)floor((r[1] - o->y0) / o->cs);
    int gx1 = (int)floor((r[0] + r[2] - o->x0) / o->cs);
    int gy1 = (int)floor((r[1] + r[3] - o->y0) / o->cs);
    long sum = 0, n = 0;
    for (int gy = gy0 < 0 ? 0 : gy0; gy <= gy1 && gy < o->gh; gy++)
        for (int gx = gx0 < 0 ? 0 : gx0; gx <= gx1 && gx < o->gw; gx++) {
            sum += o->v[(size_t)gy * (size_t)o->gw + (size_t)gx];
            n++;
        }
    if (cells) *cells = n;
    return sum;
}

/* Marks the data ink of the panel on the grid. */
static void occ_data(occ *o, const plot_panel *p, const axes *a)
{
    for (size_t k = 0; k < p->nlines; k++) {
        const item *it = &p->lines[k];
        int have = 0;
        long cx = 0, cy = 0;
        double px = 0, py = 0;
        for (size_t i = 0; i < it->n; i++) {
            if (!isfinite(it->x[i]) || !isfinite(it->y[i])) {
                have = 0;
                continue;
            }
            double qx = map_x(a, it->x[i]), qy = map_y(a, it->y[i]);
            long gx = (long)floor((qx - o->x0) / o->cs), gy = (long)floor((qy - o->y0) / o->cs);
            if (!have || labs(gx - cx) > 1 || labs(gy - cy) > 1) {
                occ_seg(o, have ? px : qx, have ? py : qy, qx, qy);
            } else if (gx != cx || gy != cy) { /* dense data: neighbouring cell */
                occ_ink(o, (int)gx, (int)gy);
            }
            px = qx;
            py = qy;
            cx = gx;
            cy = gy;
            have = 1;
        }
    }
    for (size_t k = 0; k < p->nbands; k++) {
        const item *it = &p->bands[k];
        for (size_t i = 0; i + 1 < it->n; i++) {
            const double *x = it->x, *lo = it->y, *hi = it->y2;
            if (!isfinite(x[i]) || !isfinite(x[i + 1]) || !isfinite(lo[i]) ||
                !isfinite(lo[i + 1]) || !isfinite(hi[i]) || !isfinite(hi[i + 1]))
                continue;
            double ax = map_x(a, x[i]), bx = map_x(a, x[i + 1]);
            int g0 = (int)floor((fmin(ax, bx) - o->x0) / o->cs);
            int g1 = (int)floor((fmax(ax, bx) - o->x0) / o->cs);
            if (g1 < 0 || g0 >= o->gw) continue;
            if (g0 < 0) g0 = 0;
            if (g1 >= o->gw) g1 = o->gw - 1;
            for (int gx = g0; gx <= g1; gx++) {
                double t = g1 > g0 ? (double)(gx - g0) / (g1 - g0) : 0;
                double l = map_y(a, lo[i] + t * (lo[i + 1] - lo[i]));
                double h = map_y(a, hi[i] + t * (hi[i + 1] - hi[i]));
                int gy0 = (int)floor((fmin(l, h) - o->y0) / o->cs);
                int gy1 = (int)floor((fmax(l, h) - o->y0) / o->cs);
                for (int gy = gy0 < 0 ? 0 : gy0; gy <= gy1 && gy < o->gh; gy++) occ_ink(o, gx, gy);
            }
        }
    }
}

/* Box of size w x h in corner loc of axes a, m px from the frame. */
static void corner_box(const axes *a, plot_loc loc, double w, double h, double m, double r[4])
{
    int right = loc == PLOT_LOC_UPPER_RIGHT || loc == PLOT_LOC_LOWER_RIGHT;
    int lower = loc == PLOT_LOC_LOWER_LEFT || loc == PLOT_LOC_LOWER_RIGHT;
    r[0] = right ? a->x + a->w - m - w : a->x + m;
    r[1] = lower ? a->y + a->h - m - h : a->y + m;
    r[2] = w;
    r[3] = h;
}

/* Picks the corner with the least score (ties: UR, UL, LL, LR). */
static plot_loc best_corner(const occ *o, const axes *a, double w, double h, double m,
                            long *score, long *cells)
{
    static const plot_loc order[] = {PLOT_LOC_UPPER_RIGHT, PLOT_LOC_UPPER_LEFT,
                                     PLOT_LOC_LOWER_LEFT, PLOT_LOC_LOWER_RIGHT};
    plot_loc best = PLOT_LOC_UPPER_RIGHT;
    long bs = -1, bc = 0;
    for (int i = 0; i < 4; i++) {
        double r[4], g = 3 * o->cs / OCC_CELL;
        corner_box(a, order[i], w, h, m, r);
        r[0] -= g;
        r[1] -= g;
        r[2] += 2 * g;
        r[3] += 2 * g;
        long c, sc = occ_score(o, r, &c);
        if (bs < 0 || sc < bs) {
            bs = sc;
            bc = c;
            best = order[i];
        }
    }
    if (score) *score = bs;
    if (cells) *cells = bc;
    return best;
}

static void inset_window(const plot_panel *p, double win[4])
{
    memcpy(win, p->inset_win, 4 * sizeof *win);
    if (!isnan(win[2]) && !isnan(win[3])) return;
    double y0 = INFINITY, y1 = -INFINITY;
    for (int pass = 0; pass < 2; pass++) {
        const item *v = pass ? p->bands : p->lines;
        size_t nv = pass ? p->nbands : p->nlines;
        for (size_t k = 0; k < nv; k++)
            for (size_t i = 0; i < v[k].n; i++) {
                double xi = v[k].x[i];
                if (!isfinite(xi) || xi < win[0] || xi > win[1]) continue;
                if (isfinite(v[k].y[i])) {
                    y0 = fmin(y0, v[k].y[i]);
                    y1 = fmax(y1, v[k].y[i]);
                }
                if (v[k].y2 && isfinite(v[k].y2[i])) {
                    y0 = fmin(y0, v[k].y2[i]);
                    y1 = fmax(y1, v[k].y2[i]);
                }
            }
    }
    if (!(y0 <= y1)) {
        y0 = p->L.ylo;
        y1 = p->L.yhi;
    }
    if (y1 - y0 <= 1e-12 * fmax(fabs(y0), fabs(y1))) {
        double dd = y0 == 0 ? 0.5 : 0.02 * fabs(y0);
        y0 -= dd;
        y1 += dd;
    }
    double pd = 0.08 * (y1 - y0);
    if (isnan(win[2])) win[2] = isnan(win[3]) ? y0 - pd : fmin(y0 - pd, win[3] - pd);
    if (isnan(win[3])) win[3] = y1 + pd;
    if (!(win[2] < win[3])) win[3] = win[2] + fmax(1e-9, fabs(win[2]) * 0.1);
}

/* Window rectangle in px, clipped to the axes. */
static void window_rect(const axes *a, const double win[4], double r[4])
{
    double x0 = fmax(map_x(a, win[0]), a->x), x1 = fmin(map_x(a, win[1]), a->x + a->w);
    double y0 = fmax(map_y(a, win[3]), a->y), y1 = fmin(map_y(a, win[2]), a->y + a->h);
    r[0] = x0;
    r[1] = y0;
    r[2] = fmax(x1 - x0, 0);
    r[3] = fmax(y1 - y0, 0);
}

/* Places inset and legend of every panel; returns 1 when a legend moved
** outside (the figure must then be laid out again). */
static int place_all(dc *d, plot_fig *f)
{
    int relayout = 0;
    double s = d->s;
    for (int i = 0; i < f->rows * f->cols; i++) {
        plot_panel *p = &f->panels[i];
        lay *L = &p->L;
        const axes *a = &L->ax;
        occ o;
        occ_init(&o, a, s);
        occ_data(&o, p, a);
        p->inset_shown = 0;
        if (p->inset_on) {
            double win[4], wr[4];
            inset_window(p, win);
            window_rect(a, win, wr);
            occ_add(&o, wr, 200);
            double bw = round(0.42 * a->w), bh = round(0.46 * a->h), m = round(10 * s);
            plot_loc c = p->inset_where;
            if (c == PLOT_LOC_AUTO) c = best_corner(&o, a, bw, bh, m, NULL, NULL);
            corner_box(a, c, bw, bh, m, p->r_inset);
            p->inset_used = c;
            p->inset_shown = bw > 80 * s && bh > 60 * s;
            if (p->inset_shown) occ_add(&o, p->r_inset, 1000);
        }
        for (size_t k = 0; k < p->nvl; k++) { /* marker labels sit at the top */
            double r[4] = {map_x(a, p->vl[k].x) - 2 * s, a->y, 120 * s, 22 * s};
            if (p->vl[k].label.markup) occ_add(&o, r, 20);
        }
        p->legend_shown = 0;
        if (L->nleg > 0 && p->legend != PLOT_LOC_NONE) {
            double m = round(8 * s);
            int fits = L->legw + 2 * m <= a->w && L->legh + 2 * m <= a->h;
            if (L->outside) {
                p->r_legend[0] = a->x + a->w + 12 * s;
                p->r_legend[1] = a->y;
                p->r_legend[2] = L->legw;
                p->r_legend[3] = L->legh;
                p->legend_used = PLOT_LOC_OUTSIDE_RIGHT;
                p->legend_shown = 1;
            } else if (p->legend == PLOT_LOC_AUTO) {
                long sc, cells;
                plot_loc c = best_corner(&o, a, L->legw, L->legh, m, &sc, &cells);
                if (!fits || (double)sc > 0.005 * (double)cells) {
                    L->outside = 1;
                    relayout = 1;
                } else {
                    corner_box(a, c, L->legw, L->legh, m, p->r_legend);
                    p->legend_used = c;
                    p->legend_shown = 1;
                }
            } else if (p->legend == PLOT_LOC_OUTSIDE_RIGHT) {
                L->outside = 1;
                relayout = 1;
            } else {
                corner_box(a, p->legend, L->legw, L->legh, m, p->r_legend);
                p->legend_used = p->legend;
                p->legend_shown = 1;
            }
        }
        free(o.v);
    }
    return relayout;
}

/* }========================================================================= */

/* {================================ drawing ================================ */

static void apply_style(dc *d, int style, double lw)
{
    double rgb[3];
    plot_style_rgb(style, rgb);
    cairo_set_source_rgb(d->cr, rgb[0], rgb[1], rgb[2]);
    cairo_set_line_width(d->cr, lw);
    cairo_set_line_join(d->cr, CAIRO_LINE_JOIN_ROUND);
    cairo_set_line_cap(d->cr, CAIRO_LINE_CAP_BUTT);
}

static int style_dash(dc *d, int style, double dash[6])
{
    const double *pat = DASHES[style_mod(style, 6)];
    int n = 0;
    while (n < 6 && pat[n] > 0) {
        dash[n] = pat[n] * d->s;
        n++;
    }
    return n;
}

/* Strokes a polyline in chunks of CHUNK points, keeping the dash phase
** continuous across chunks; a single point becomes a dot. */
static void stroke_poly(dc *d, const axes *a, const double *x, const double *y, size_t n,
                        const double *dash, int nd)
{
    cairo_t *cr = d->cr;
    if (n == 0) return;
    if (n == 1) {
        double r = cairo_get_line_width(cr) * 0.75;
        cairo_set_dash(cr, NULL, 0, 0);
        cairo_new_path(cr);
        cairo_arc(cr, map_x(a, x[0]), map_y(a, y[0]), r, 0, 2 * M_PI);
        cairo_fill(cr);
        return;
    }
    double off = 0;
    size_t start = 0;
    while (start + 1 < n) {
        size_t end = start + CHUNK < n - 1 ? start + CHUNK : n - 1;
        if (nd) cairo_set_dash(cr, dash, nd, off);
        double px = map_x(a, x[start]), py = map_y(a, y[start]);
        cairo_new_path(cr);
        cairo_move_to(cr, px, py);
        for (size_t i = start + 1; i <= end; i++) {
            double qx = map_x(a, x[i]), qy = map_y(a, y[i]);
            cairo_line_to(cr, qx, qy);
            if (nd) off += hypot(qx - px, qy - py);
            px = qx;
            py = qy;
        }
        cairo_stroke(cr);
        start = end;
    }
}

/* Index window [*i0, *i1) of the points needed to draw x range lo..hi. */
static void visible(const item *it, double lo, double hi, size_t *i0, size_t *i1)
{
    *i0 = 0;
    *i1 = it->n;
    if (!it->allx || !it->mono || it->n < 3) return;
    size_t a = 0, b = it->n;
    while (a < b) { /* first x >= lo */
        size_t mid = a + (b - a) / 2;
        if (it->x[mid] < lo) a = mid + 1; else b = mid;
    }
    *i0 = a > 0 ? a - 1 : 0;
    a = *i0;
    b = it->n;
    while (a < b) { /* first x > hi */
        size_t mid = a + (b - a) / 2;
        if (it->x[mid] <= hi) a = mid + 1; else b = mid;
    }
    *i1 = a < it->n ? a + 1 : it->n;
}

static void draw_line_item(dc *d, const axes *a, const item *it, double lw)
{
    if (!it->has_data) return;
    double dash[6];
    int nd = style_dash(d, it->style, dash);
    apply_style(d, it->style, lw);
    cairo_set_dash(d->cr, NULL, 0, 0);
    size_t i0, i1;
    visible(it, a->xlo, a->xhi, &i0, &i1);
    int ncols = (int)ceil(a->w);
    double *ox = NULL, *oy = NULL;
    size_t i = i0;
    while (i < i1) {
        while (i < i1 && !(isfinite(it->x[i]) && isfinite(it->y[i]))) i++;
        size_t r0 = i;
        while (i < i1 && isfinite(it->x[i]) && isfinite(it->y[i])) i++;
        size_t nr = i - r0;
        if (nr == 0) continue;
        if (it->mono && nr > 8 && (!d->raster || nr > M4_DENSITY * a->w)) {
            if (!ox) {
                ox = sl_reallocarray(NULL, 4 * (size_t)ncols, sizeof *ox);
                oy = sl_reallocarray(NULL, 4 * (size_t)ncols, sizeof *oy);
            }
            size_t no = plot_m4(it->x + r0, it->y + r0, nr, a->xlo, a->xhi, ncols, ox, oy);
            stroke_poly(d, a, ox, oy, no, dash, nd);
        } else {
            stroke_poly(d, a, it->x + r0, it->y + r0, nr, dash, nd);
        }
    }
    free(ox);
    free(oy);
    cairo_set_dash(d->cr, NULL, 0, 0);
}

/* Fills one finite run of a band (decimated to a per-column envelope when
** dense) and strokes its two edges thinly. */
static void band_run(dc *d, const axes *a, const item *it, size_t r0, size_t nr, double rgb[3])
{
    const double *x = it->x + r0, *lo = it->y + r0, *hi = it->y2 + r0;
    double *ex = NULL, *el = NULL, *eh = NULL;
    size_t ne = nr;
    if (it->mono && nr > 8 && (!d->raster || nr > M4_DENSITY * a->w)) {
        int ncols = (int)ceil(a->w);
        double k = ncols / (a->xhi - a->xlo);
        ex = sl_reallocarray(NULL, 2 * (size_t)ncols + 4, sizeof *ex);
        el = sl_reallocarray(NULL, 2 * (size_t)ncols + 4, sizeof *el);
        eh = sl_reallocarray(NULL, 2 * (size_t)ncols + 4, sizeof *eh);
        ne = 0;
        long cur = -2;
        for (size_t i = 0; i < nr; i++) {
            double c = floor((x[i] - a->xlo) * k);
            long col = c < -1 ? -1 : c > ncols ? ncols : (long)c;
            if (ne > 0 && col <= cur) {
                ex[ne - 1] = x[i];
                el[ne - 1] = fmin(el[ne - 1], lo[i]);
                eh[ne - 1] = fmax(eh[ne - 1], hi[i]);
                el[ne - 2] = fmin(el[ne - 2], lo[i]);
                eh[ne - 2] = fmax(eh[ne - 2], hi[i]);
                continue;
            }
            if (ne + 2 > 2 * (size_t)ncols + 4) break;
            cur = col;
            ex[ne] = ex[ne + 1] = x[i];
            el[ne] = el[ne + 1] = lo[i];
            eh[ne] = eh[ne + 1] = hi[i];
            ne += 2;
        }
        x = ex;
        lo = el;
        hi = eh;
    }
    cairo_t *cr = d->cr;
    cairo_new_path(cr);
    cairo_move_to(cr, map_x(a, x[0]), map_y(a, hi[0]));
    for (size_t i = 1; i < ne; i++) cairo_line_to(cr, map_x(a, x[i]), map_y(a, hi[i]));
    for (size_t i = ne; i-- > 0;) cairo_line_to(cr, map_x(a, x[i]), map_y(a, lo[i]));
    cairo_close_path(cr);
    cairo_set_source_rgba(cr, rgb[0], rgb[1], rgb[2], 0.22);
    cairo_fill(cr);
    cairo_set_source_rgba(cr, rgb[0], rgb[1], rgb[2], 0.7);
    cairo_set_line_width(cr, 1.0 * d->s);
    stroke_poly(d, a, x, hi, ne, NULL, 0);
    stroke_poly(d, a, x, lo, ne, NULL, 0);
    free(ex);
    free(el);
    free(eh);
}

static void draw_band_item(dc *d, const axes *a, const item *it)
{
    if (!it->has_data) return;
    double rgb[3];
    plot_style_rgb(it->style, rgb);
    cairo_set_dash(d->cr, NULL, 0, 0);
    cairo_set_line_join(d->cr, CAIRO_LINE_JOIN_ROUND);
    size_t i0, i1;
    visible(it, a->xlo, a->xhi, &i0, &i1);
    size_t i = i0;
    while (i < i1) {
#define BAND_OK(j) (isfinite(it->x[j]) && isfinite(it->y[j]) && isfinite(it->y2[j]))
        while (i < i1 && !BAND_OK(i)) i++;
        size_t r0 = i;
        while (i < i1 && BAND_OK(i)) i++;
#undef BAND_OK
        if (i > r0) band_run(d, a, it, r0, i - r0, rgb);
    }
}

static void clip_axes(dc *d, const axes *a)
{
    cairo_new_path(d->cr);
    cairo_rectangle(d->cr, a->x, a->y, a->w, a->h);
    cairo_clip(d->cr);
}

/* Bands, lines and (optionally labelled) markers of a panel in axes a. */
static void draw_data(dc *d, const plot_panel *p, const axes *a, double lwk, int labels)
{
    cairo_t *cr = d->cr;
    double s = d->s;
    cairo_save(cr);
    clip_axes(d, a);
    for (size_t k = 0; k < p->nbands; k++) draw_band_item(d, a, &p->bands[k]);
    for (size_t k = 0; k < p->nlines; k++) draw_line_item(d, a, &p->lines[k], 2.0 * s * lwk);
    double alw = axis_lw(d);
    double dash[2] = {5 * s, 3.5 * s};
    for (size_t k = 0; k < p->nvl; k++) {
        double vx = p->vl[k].x;
        if (vx < a->xlo || vx > a->xhi) continue;
        double px = snap1(d, map_x(a, vx), alw, 1);
        set_grey(cr, 0.35);
        cairo_set_line_width(cr, alw);
        cairo_set_dash(cr, dash, 2, 0);
        cairo_new_path(cr);
        cairo_move_to(cr, px, a->y);
        cairo_line_to(cr, px, a->y + a->h);
        cairo_stroke(cr);
        cairo_set_dash(cr, NULL, 0, 0);
    }
    cairo_restore(cr);
    if (!labels) return;
    double prev_bottom = -1, prev_right = -1e9;
    for (size_t k = 0; k < p->nvl; k++) {
        const vmark *v = &p->vl[k];
        if (!v->label.markup || v->x < a->xlo || v->x > a->xhi) continue;
        double w, h, px = map_x(a, v->x);
        text_size(d, v->label.markup, FS_NOTE, 0, &w, &h);
        double ty = a->y + 4 * s;
        int left = px + 4 * s + w > a->x + a->w - 2 * s;
        double tx0 = left ? px - 4 * s - w : px + 4 * s;
        if (tx0 < prev_right + 4 * s && prev_bottom > 0) ty = prev_bottom + 2 * s;
        set_grey(cr, 0.25);
        draw_text(d, v->label.markup, v->label.plain, FS_NOTE, 0, 0, left ? px - 4 * s : px + 4 * s,
                  ty, left ? 1 : 0, 0, 0);
        prev_bottom = ty + h;
        prev_right = tx0 + w;
    }
}

static void draw_grid(dc *d, const lay *L)
{
    cairo_t *cr = d->cr;
    const axes *a = &L->ax;
    double lw = axis_lw(d);
    long i0, i1;
    cairo_save(cr);
    set_grey(cr, 0.88);
    cairo_set_line_width(cr, lw);
    cairo_new_path(cr);
    tick_range(&L->xt, a->xlo, a->xhi, &i0, &i1);
    for (long i = i0; i <= i1; i++) {
        double px = snap1(d, map_x(a, L->xt.start + (double)i * L->xt.step), lw, 1);
        cairo_move_to(cr, px, a->y);
        cairo_line_to(cr, px, a->y + a->h);
    }
    tick_range(&L->yt, a->ylo, a->yhi, &i0, &i1);
    for (long i = i0; i <= i1; i++) {
        double py = snap1(d, map_y(a, L->yt.start + (double)i * L->yt.step), lw, 0);
        cairo_move_to(cr, a->x, py);
        cairo_line_to(cr, a->x + a->w, py);
    }
    cairo_stroke(cr);
    cairo_restore(cr);
}

/* Frame, major and minor ticks, tick labels and axis multipliers of axes a.
** Returns the height taken by the x tick labels (for the x label below). */
static double draw_axes(dc *d, const axes *a, const plot_ticks *xt, const plot_ticks *yt,
                        double pt, double k)
{
    cairo_t *cr = d->cr;
    double s = d->s, lw = axis_lw(d), tl = 6 * s * k, tml = 3.5 * s * k, tg = 4 * s * k;
    set_grey(cr, 0);
    cairo_set_line_width(cr, lw);
    cairo_set_dash(cr, NULL, 0, 0);
    cairo_set_line_cap(cr, CAIRO_LINE_CAP_SQUARE);
    double l = snap1(d, a->x - lw / 2, lw, 1), r = snap1(d, a->x + a->w + lw / 2, lw, 1);
    double t = snap1(d, a->y - lw / 2, lw, 0), b = snap1(d, a->y + a->h + lw / 2, lw, 0);
    cairo_new_path(cr);
    cairo_rectangle(cr, l, t, r - l, b - t);
    cairo_stroke(cr);
    cairo_set_line_cap(cr, CAIRO_LINE_CAP_BUTT);

    long i0, i1;
    double xh = 0;
    char buf[64];
    /* x ticks */
    tick_range(xt, a->xlo, a->xhi, &i0, &i1);
    cairo_new_path(cr);
    for (long i = i0 - 1; i <= i1; i++) {
        for (int m = 1; m < xt->minor; m++) {
            double v = xt->start + ((double)i + (double)m / xt->minor) * xt->step;
            if (v < a->xlo || v > a->xhi) continue;
            double px = snap1(d, map_x(a, v), lw, 1);
            cairo_move_to(cr, px, b);
            cairo_line_to(cr, px, b + tml);
        }
    }
    for (long i = i0; i <= i1; i++) {
        double px = snap1(d, map_x(a, xt->start + (double)i * xt->step), lw, 1);
        cairo_move_to(cr, px, b);
        cairo_line_to(cr, px, b + tl);
    }
    tick_range(yt, a->ylo, a->yhi, &i0, &i1);
    for (long i = i0 - 1; i <= i1; i++) {
        for (int m = 1; m < yt->minor; m++) {
            double v = yt->start + ((double)i + (double)m / yt->minor) * yt->step;
            if (v < a->ylo || v > a->yhi) continue;
            double py = snap1(d, map_y(a, v), lw, 0);
            cairo_move_to(cr, l, py);
            cairo_line_to(cr, l - tml, py);
        }
    }
    for (long i = i0; i <= i1; i++) {
        double py = snap1(d, map_y(a, yt->start + (double)i * yt->step), lw, 0);
        cairo_move_to(cr, l, py);
        cairo_line_to(cr, l - tl, py);
    }
    cairo_stroke(cr);

    /* labels */
    tick_range(xt, a->xlo, a->xhi, &i0, &i1);
    for (long i = i0; i <= i1; i++) {
        double v = xt->start + (double)i * xt->step, w, h;
        plot_tick_label(xt, v, buf, sizeof buf);
        text_size(d, buf, pt, 0, &w, &h);
        xh = fmax(xh, h);
        draw_text(d, buf, buf, pt, 0, 0, map_x(a, v), b + tl + tg, 0.5, 0, 0);
    }
    tick_range(yt, a->ylo, a->yhi, &i0, &i1);
    for (long i = i0; i <= i1; i++) {
        double v = yt->start + (double)i * yt->step;
        plot_tick_label(yt, v, buf, sizeof buf);
        draw_text(d, buf, buf, pt, 0, 0, l - tl - tg, map_y(a, v), 1, 0.5, 0);
    }
    if (yt->exp10) {
        snprintf(buf, sizeof buf, "×10<sup>%s%d</sup>", yt->exp10 < 0 ? "\xe2\x88\x92" : "",
                 abs(yt->exp10));
        char plain[32];
        snprintf(plain, sizeof plain, "x10^%d", yt->exp10);
        draw_text(d, buf, plain, pt, 0, 0, a->x, a->y - 3 * s, 0, 1, 0);
    }
    if (xt->exp10) {
        snprintf(buf, sizeof buf, "×10<sup>%s%d</sup>", xt->exp10 < 0 ? "\xe2\x88\x92" : "",
                 abs(xt->exp10));
        char plain[32];
        snprintf(plain, sizeof plain, "x10^%d", xt->exp10);
        draw_text(d, buf, plain, pt, 0, 0, a->x + a->w, b + tl + tg + xh + 2 * s, 1, 0, 0);
    }
    return b + tl + tg + xh;
}

static void draw_legend(dc *d, const plot_panel *p)
{
    cairo_t *cr = d->cr;
    const lay *L = &p->L;
    double s = d->s, lw = axis_lw(d);
    const double *r = p->r_legend;
    double l = snap1(d, r[0], lw, 1), t = snap1(d, r[1], lw, 0);
    double rr = snap1(d, r[0] + r[2], lw, 1), bb = snap1(d, r[1] + r[3], lw, 0);
    cairo_new_path(cr);
    cairo_rectangle(cr, l, t, rr - l, bb - t);
    cairo_set_source_rgba(cr, 1, 1, 1, 0.92);
    cairo_fill_preserve(cr);
    set_grey(cr, 0.7);
    cairo_set_line_width(cr, lw);
    cairo_stroke(cr);
    double y = r[1] + 7 * s, sx = r[0] + 10 * s, sw = 36 * s;
    for (int pass = 0; pass < 2; pass++) {
        const item *v = pass ? p->bands : p->lines;
        size_t nv = pass ? p->nbands : p->nlines;
        for (size_t k = 0; k < nv; k++) {
            const item *it = &v[k];
            if (!it->label.markup) continue;
            double cy = y + L->rowh / 2, rgb[3], dash[6];
            plot_style_rgb(it->style, rgb);
            if (it->has_data && pass == 0) {
                int nd = style_dash(d, it->style, dash);
                apply_style(d, it->style, 2.0 * s);
                cairo_set_dash(cr, dash, nd, 0);
                cairo_new_path(cr);
                cairo_move_to(cr, sx, cy);
                cairo_line_to(cr, sx + sw, cy);
                cairo_stroke(cr);
                cairo_set_dash(cr, NULL, 0, 0);
            } else if (it->has_data) {
                double bh = 0.55 * L->rowh;
                cairo_new_path(cr);
                cairo_rectangle(cr, sx, cy - bh / 2, sw, bh);
                cairo_set_source_rgba(cr, rgb[0], rgb[1], rgb[2], 0.22);
                cairo_fill_preserve(cr);
                cairo_set_source_rgba(cr, rgb[0], rgb[1], rgb[2], 0.7);
                cairo_set_line_width(cr, 1.0 * s);
                cairo_stroke(cr);
            }
            char *m = legend_markup(it);
            char *plain = it->has_data ? sl_strdup(it->label.plain)
                                       : sl_aprintf("%s (no data)", it->label.plain);
            set_grey(cr, it->has_data ? 0 : 0.4);
            draw_text(d, m, plain, FS_LEGEND, 0, 0, sx + sw + 8 * s, cy, 0, 0.5, 0);
            free(m);
            free(plain);
            y += L->rowh;
        }
    }
}

static void draw_inset(dc *d, const plot_panel *p)
{
    cairo_t *cr = d->cr;
    const lay *L = &p->L;
    double s = d->s, k = 0.85, lw = axis_lw(d);
    double win[4];
    inset_window(p, win);
    const double *b = p->r_inset;
    /* mark the window in the main axes */
    double wr[4];
    window_rect(&L->ax, win, wr);
    if (wr[2] > 0 && wr[3] > 0) {
        double l = snap1(d, wr[0], lw, 1), t = snap1(d, wr[1], lw, 0);
        double r = snap1(d, wr[0] + wr[2], lw, 1), bt = snap1(d, wr[1] + wr[3], lw, 0);
        set_grey(cr, 0.3);
        cairo_set_line_width(cr, lw);
        cairo_new_path(cr);
        cairo_rectangle(cr, l, t, r - l, bt - t);
        cairo_stroke(cr);
    }
    /* inset axes inside the box, leaving room for its tick labels */
    plot_ticks xt, yt;
    double yw, yh, xw, xh, tl = 6 * s * k, tg = 4 * s * k;
    axes ia = {0};
    ia.xlo = win[0];
    ia.xhi = win[1];
    ia.ylo = win[2];
    ia.yhi = win[3];
    axis_ticks(d, ia.ylo, ia.yhi, b[3] * 0.7, 0, FS_INSET, 70, &yt, &yw, &yh);
    axis_ticks(d, ia.xlo, ia.xhi, b[2] * 0.7, 1, FS_INSET, 110, &xt, &xw, &xh);
    ia.x = round(b[0] + 6 * s + yw + tg + tl);
    ia.y = round(b[1] + (yt.exp10 ? yh + 4 * s : 0.5 * yh + 2 * s));
    ia.w = round(b[0] + b[2] - fmax(6 * s, 0.5 * xw)) - ia.x;
    ia.h = round(b[1] + b[3] - (xh + tg + tl + 5 * s)) - ia.y;
    if (ia.w < 20 || ia.h < 20) return;
    cairo_new_path(cr);
    cairo_rectangle(cr, b[0], b[1], b[2], b[3]);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_fill(cr);
    /* ticks for the final inset size */
    axis_ticks(d, ia.ylo, ia.yhi, ia.h, 0, FS_INSET, 70, &yt, &yw, &yh);
    axis_ticks(d, ia.xlo, ia.xhi, ia.w, 1, FS_INSET, 110, &xt, &xw, &xh);
    draw_data(d, p, &ia, 0.8, 0);
    draw_axes(d, &ia, &xt, &yt, FS_INSET, k);
}

static void draw_panel(dc *d, plot_panel *p)
{
    cairo_t *cr = d->cr;
    lay *L = &p->L;
    const axes *a = &L->ax;
    double s = d->s, gap = 7 * s, pad = 10 * s;
    if (p->grid) draw_grid(d, L);
    draw_data(d, p, a, 1.0, 1);
    double xb = draw_axes(d, a, &L->xt, &L->yt, FS_TICK, 1.0);
    set_grey(cr, 0);
    if (p->xlabel.markup)
        draw_text(d, p->xlabel.markup, p->xlabel.plain, FS_LABEL, 0, 0, a->x + a->w / 2,
                  xb + gap, 0.5, 0, 0);
    if (p->ylabel.markup)
        draw_text(d, p->ylabel.markup, p->ylabel.plain, FS_LABEL, 0, 0, L->cell[0] + pad,
                  a->y + a->h / 2, 0.5, 0, -M_PI / 2);
    if (p->title.markup)
        draw_text(d, p->title.markup, p->title.plain, FS_TITLE, 0, 0, a->x + a->w / 2,
                  a->y - gap, 0.5, 1, 0);
    if (p->letter.markup)
        draw_text(d, p->letter.markup, p->letter.plain, FS_TITLE, 1, 0, L->cell[0] + pad,
                  a->y - gap, 0, 1, 0);
    if (p->inset_shown) draw_inset(d, p);
    if (p->legend_shown) draw_legend(d, p);
    /* a panel with nothing to draw says so in its middle */
    int any = 0;
    for (size_t k = 0; k < p->nlines; k++) any |= p->lines[k].has_data;
    for (size_t k = 0; k < p->nbands; k++) any |= p->bands[k].has_data;
    if (p->nodata > 0 && (!any || !p->legend_shown)) {
        double y = a->y + a->h / 2;
        set_grey(cr, 0.4);
        for (int pass = 0; pass < 2; pass++) {
            const item *v = pass ? p->bands : p->lines;
            size_t nv = pass ? p->nbands : p->nlines;
            for (size_t k = 0; k < nv; k++) {
                if (v[k].has_data) continue;
                char *m = sl_aprintf("<i>no data: %s</i>",
                                     v[k].label.markup ? v[k].label.markup : "(unlabelled)");
                char *pl = sl_aprintf("no data: %s",
                                      v[k].label.plain ? v[k].label.plain : "(unlabelled)");
                draw_text(d, m, pl, FS_NOTE, 0, 0, a->x + a->w / 2, y, 0.5, 0.5, 0);
                y += FS_NOTE * d->pxpt * 1.4;
                free(m);
                free(pl);
            }
        }
    }
    memcpy(p->r_area, (double[4]){a->x, a->y, a->w, a->h}, sizeof p->r_area);
    p->rendered = 1;
}

/* Draws the whole figure on surf. vk is the px -> surface unit factor. */
static int render(plot_fig *f, cairo_surface_t *surf, int raster, double vk, sl_buf *tl,
                  sl_err *e)
{
    PangoFontMap *fm = font_map(e);
    if (!fm) return -1;
    cairo_t *cr = cairo_create(surf);
    if (!raster) cairo_scale(cr, vk, vk);
    dc d = {0};
    d.cr = cr;
    d.s = f->scale;
    d.pxpt = 100.0 * f->scale / 72.0;
    d.raster = raster;
    d.tl = tl;
    d.vk = vk;
    d.pc = pango_font_map_create_context(fm);
    cairo_font_options_t *fo = cairo_font_options_create();
    cairo_font_options_set_hint_metrics(fo, CAIRO_HINT_METRICS_OFF);
    cairo_font_options_set_hint_style(fo, CAIRO_HINT_STYLE_NONE);
    cairo_font_options_set_antialias(fo, CAIRO_ANTIALIAS_GRAY);
    pango_cairo_context_set_font_options(d.pc, fo);
    cairo_font_options_destroy(fo);
    pango_context_set_round_glyph_positions(d.pc, FALSE);
    pango_cairo_update_context(cr, d.pc);
    d.fd = pango_font_description_new();
    pango_font_description_set_family(d.fd, "DejaVu Sans");

    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    for (int i = 0; i < f->rows * f->cols; i++) f->panels[i].L.outside = 0;
    /* each pass can only move more legends outside, so this ends */
    fig_layout(&d, f);
    for (int pass = 0; pass <= f->rows * f->cols && place_all(&d, f); pass++) fig_layout(&d, f);
    for (int i = 0; i < f->rows * f->cols; i++) draw_panel(&d, &f->panels[i]);

    int rc = 0;
    cairo_status_t st = cairo_status(cr);
    if (st != CAIRO_STATUS_SUCCESS)
        rc = sl_seterr(e, SL_EXIT_INPUT, "cairo: drawing failed: %s", cairo_status_to_string(st));
    pango_font_description_free(d.fd);
    g_object_unref(d.pc);
    cairo_destroy(cr);
    return rc;
}

/* }========================================================================= */

/* {================================ output ================================= */

typedef struct fwd { /* forwards a writer's pieces to a plot_write_fn */
    plot_write_fn fn;
    void *ctx;
    int failed;
    char msg[200];
} fwd;

static void png_on_error(png_structp png, png_const_charp msg)
{
    fwd *w = png_get_error_ptr(png);
    snprintf(w->msg, sizeof w->msg, "%s", msg);
    png_longjmp(png, 1);
}

static void png_on_warning(png_structp png, png_const_charp msg)
{
    (void)png;
    (void)msg;
}

static void png_on_write(png_structp png, png_bytep data, size_t n)
{
    fwd *w = png_get_io_ptr(png);
    if (w->failed || w->fn(w->ctx, data, n) != 0) {
        w->failed = 1;
        png_error(png, "write failed");
    }
}

static void png_on_flush(png_structp png)
{
    (void)png;
}

/* Encodes an RGB24 Cairo image as 8-bit RGB PNG with the Up filter and zlib's
** run-length strategy: plots are mostly flat colour, so this is about twice as
** fast as the defaults for files ~20 % larger. libpng's longjmp stays here. */
static int png_write_surface(cairo_surface_t *surf, fwd *w, sl_err *e)
{
    cairo_surface_flush(surf);
    const unsigned char *data = cairo_image_surface_get_data(surf);
    int stride = cairo_image_surface_get_stride(surf);
    size_t wd = (size_t)cairo_image_surface_get_width(surf);
    size_t ht = (size_t)cairo_image_surface_get_height(surf);
    unsigned char *row = sl_reallocarray(NULL, wd, 3);
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, w, png_on_error,
                                              png_on_warning);
    png_infop info = png ? png_create_info_struct(png) : NULL;
    if (!info) {
        png_destroy_write_struct(&png, NULL);
        free(row);
        return sl_seterr(e, SL_EXIT_INPUT, "libpng: cannot create a writer");
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        free(row);
        return sl_seterr(e, SL_EXIT_INPUT, "PNG output: %s", w->msg);
    }
    png_set_write_fn(png, w, png_on_write, png_on_flush);
    png_set_IHDR(png, info, (png_uint_32)wd, (png_uint_32)ht, 8, PNG_COLOR_TYPE_RGB,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_set_compression_level(png, 1);
    png_set_compression_strategy(png, Z_RLE);
    png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_UP);
    png_write_info(png, info);
    for (size_t y = 0; y < ht; y++) {
        const uint32_t *src = (const uint32_t *)(const void *)(data + y * (size_t)stride);
        for (size_t x = 0; x < wd; x++) {
            uint32_t px = src[x];
            row[3 * x] = (unsigned char)(px >> 16);
            row[3 * x + 1] = (unsigned char)(px >> 8);
            row[3 * x + 2] = (unsigned char)px;
        }
        png_write_row(png, row);
    }
    png_write_end(png, info);
    png_destroy_write_struct(&png, &info);
    free(row);
    return 0;
}

static int png_encode(plot_fig *f, plot_write_fn fn, void *ctx, sl_err *e)
{
    cairo_surface_t *surf = cairo_image_surface_create(CAIRO_FORMAT_RGB24, f->w, f->h);
    if (cairo_surface_status(surf) != CAIRO_STATUS_SUCCESS) {
        sl_seterr(e, SL_EXIT_INPUT, "cairo: cannot create a %dx%d image: %s", f->w, f->h,
                  cairo_status_to_string(cairo_surface_status(surf)));
        cairo_surface_destroy(surf);
        return -1;
    }
    int rc = render(f, surf, 1, 1.0, NULL, e);
    if (rc == 0) {
        fwd w = {fn, ctx, 0, ""};
        rc = png_write_surface(surf, &w, e);
    }
    cairo_surface_destroy(surf);
    return rc;
}

static cairo_status_t to_buf(void *closure, const unsigned char *data, unsigned int n)
{
    sl_buf_put(closure, data, n);
    return CAIRO_STATUS_SUCCESS;
}

static int finish_surface(cairo_surface_t *surf, const char *what, sl_err *e)
{
    cairo_surface_finish(surf);
    cairo_status_t st = cairo_surface_status(surf);
    cairo_surface_destroy(surf);
    if (st != CAIRO_STATUS_SUCCESS)
        return sl_seterr(e, SL_EXIT_INPUT, "cairo: %s output failed: %s", what,
                         cairo_status_to_string(st));
    return 0;
}

static int svg_encode(plot_fig *f, plot_write_fn fn, void *ctx, sl_err *e)
{
    double vk = 72.0 / (100.0 * f->scale);
    sl_buf out = {0}, tl = {0};
    cairo_surface_t *surf =
        cairo_svg_surface_create_for_stream(to_buf, &out, f->w * vk, f->h * vk);
    sl_buf_puts(&tl, "<g id=\"plot-text\" fill-opacity=\"0\" font-family=\"DejaVu Sans\">\n"
                     "<!-- invisible copy of the drawn text, for search and selection -->\n");
    int rc = render(f, surf, 0, vk, &tl, e);
    if (finish_surface(surf, "SVG", rc == 0 ? e : NULL) != 0) rc = -1;
    sl_buf_puts(&tl, "</g>\n");
    if (rc == 0) {
        const char *end = NULL;
        for (const char *q = out.data; q && (q = strstr(q, "</svg>")) != NULL; q++) end = q;
        if (!end) {
            rc = sl_seterr(e, SL_EXIT_INPUT, "SVG output: no closing </svg> from cairo");
        } else {
            size_t pre = (size_t)(end - out.data);
            if (fn(ctx, (const unsigned char *)out.data, pre) != 0 ||
                fn(ctx, (const unsigned char *)tl.data, tl.len) != 0 ||
                fn(ctx, (const unsigned char *)end, out.len - pre) != 0)
                rc = sl_seterr(e, SL_EXIT_INPUT, "SVG output: write failed");
        }
    }
    sl_buf_free(&out);
    sl_buf_free(&tl);
    return rc;
}

static cairo_status_t to_fn(void *closure, const unsigned char *data, unsigned int n)
{
    fwd *w = closure;
    if (w->failed || w->fn(w->ctx, data, n) != 0) {
        w->failed = 1;
        return CAIRO_STATUS_WRITE_ERROR;
    }
    return CAIRO_STATUS_SUCCESS;
}

static int pdf_encode(plot_fig *f, plot_write_fn fn, void *ctx, sl_err *e)
{
    double vk = 72.0 / (100.0 * f->scale);
    fwd w = {fn, ctx, 0, ""};
    cairo_surface_t *surf = cairo_pdf_surface_create_for_stream(to_fn, &w, f->w * vk, f->h * vk);
    cairo_pdf_surface_set_metadata(surf, CAIRO_PDF_METADATA_CREATE_DATE, PDF_FIXED_DATE);
    cairo_pdf_surface_set_metadata(surf, CAIRO_PDF_METADATA_CREATOR, "shiftlab");
    int rc = render(f, surf, 0, vk, NULL, e);
    if (finish_surface(surf, "PDF", rc == 0 ? e : NULL) != 0) rc = -1;
    return rc;
}

int plot_fig_write_png_to(plot_fig *f, plot_write_fn fn, void *ctx, sl_err *e)
{
    if (!f || !fn) return sl_seterr(e, SL_EXIT_INPUT, "plot: no figure or writer");
    return png_encode(f, fn, ctx, e);
}

int plot_fig_write_svg_to(plot_fig *f, plot_write_fn fn, void *ctx, sl_err *e)
{
    if (!f || !fn) return sl_seterr(e, SL_EXIT_INPUT, "plot: no figure or writer");
    return svg_encode(f, fn, ctx, e);
}

int plot_fig_write_pdf_to(plot_fig *f, plot_write_fn fn, void *ctx, sl_err *e)
{
    if (!f || !fn) return sl_seterr(e, SL_EXIT_INPUT, "plot: no figure or writer");
    return pdf_encode(f, fn, ctx, e);
}

static int to_file(void *ctx, const unsigned char *data, size_t n)
{
    FILE *fp = ctx;
    return n && fwrite(data, 1, n, fp) != n ? -1 : 0;
}

typedef int (*encoder)(plot_fig *, plot_write_fn, void *, sl_err *);

static int write_file(plot_fig *f, const char *path, encoder enc, sl_err *e)
{
    if (!f || !path) return sl_seterr(e, SL_EXIT_INPUT, "plot: no figure or path");
    sl_atomic a;
    if (sl_atomic_open(&a, path, e) != 0) return -1;
    if (enc(f, to_file, a.fp, e) != 0) {
        sl_atomic_abort(&a);
        if (e) {
            char *msg = sl_aprintf("%s: %s", path, e->msg);
            snprintf(e->msg, sizeof e->msg, "%s", msg);
            free(msg);
        }
        return -1;
    }
    return sl_atomic_commit(&a, e);
}

int plot_fig_write_png(plot_fig *f, const char *path, sl_err *e)
{
    return write_file(f, path, png_encode, e);
}

int plot_fig_write_svg(plot_fig *f, const char *path, sl_err *e)
{
    return write_file(f, path, svg_encode, e);
}

int plot_fig_write_pdf(plot_fig *f, const char *path, sl_err *e)
{
    return write_file(f, path, pdf_encode, e);
}

/* }========================================================================= */
