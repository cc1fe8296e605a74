/*
** test_plot.c -- cmocka tests of render/plot: tick labelling on awkward
** ranges, M4 decimation (column min/max kept, a one-sample spike survives at
** any width), rendered figures (size, ink in the plot area, nothing clipped at
** the border, legend text in the SVG, legend over empty space), "no data"
** handling, argument errors, PDF metadata, and a golden PNG compared by RMS
** (<= 2 on 0..255 over the RGB channels, as pytest-mpl computes it).
**
** Run from the repository root. SHIFTLAB_REGEN_GOLDEN=1 rewrites
** tests/golden/plot_small.png instead of comparing.
*/
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <float.h>
#include <math.h>
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "plot.h"
#include "util.h"

#define GOLDEN "tests/golden/plot_small.png"

/* {=============================== helpers ================================= */

static int buf_writer(void *ctx, const unsigned char *data, size_t n)
{
    sl_buf_put(ctx, data, n);
    return 0;
}

static int failing_writer(void *ctx, const unsigned char *data, size_t n)
{
    (void)ctx;
    (void)data;
    (void)n;
    return -1;
}

typedef struct image {
    int w, h;
    unsigned char *rgb; /* w*h*3 */
} image;

/* Decodes PNG bytes (or a file when path is set) to 8-bit RGB. */
static int png_decode(const void *data, size_t n, const char *path, image *img)
{
    png_image pi;
    memset(&pi, 0, sizeof pi);
    pi.version = PNG_IMAGE_VERSION;
    int ok = path ? png_image_begin_read_from_file(&pi, path)
                  : png_image_begin_read_from_memory(&pi, data, n);
    if (!ok) return -1;
    pi.format = PNG_FORMAT_RGB;
    img->w = (int)pi.width;
    img->h = (int)pi.height;
    img->rgb = malloc(PNG_IMAGE_SIZE(pi));
    if (!img->rgb || !png_image_finish_read(&pi, NULL, img->rgb, 0, NULL)) {
        png_image_free(&pi);
        free(img->rgb);
        img->rgb = NULL;
        return -1;
    }
    return 0;
}

static void image_free(image *img)
{
    free(img->rgb);
    img->rgb = NULL;
}

/* RMS over all RGB channel values, as matplotlib's compare_images. */
static double rms(const image *a, const image *b)
{
    size_t n = (size_t)a->w * (size_t)a->h * 3;
    double sum = 0;
    for (size_t i = 0; i < n; i++) {
        double d = (double)a->rgb[i] - (double)b->rgb[i];
        sum += d * d;
    }
    return sqrt(sum / (double)n);
}

static int is_white(const image *img, int x, int y)
{
    const unsigned char *p = img->rgb + ((size_t)y * img->w + x) * 3;
    return p[0] > 250 && p[1] > 250 && p[2] > 250;
}

/* Non-white pixels inside [x0, x1) x [y0, y1), clipped to the image. */
static long ink(const image *img, double x0, double y0, double x1, double y1)
{
    long n = 0;
    int ax = (int)ceil(x0), ay = (int)ceil(y0), bx = (int)floor(x1), by = (int)floor(y1);
    if (ax < 0) ax = 0;
    if (ay < 0) ay = 0;
    if (bx > img->w) bx = img->w;
    if (by > img->h) by = img->h;
    for (int y = ay; y < by; y++)
        for (int x = ax; x < bx; x++) n += !is_white(img, x, y);
    return n;
}

static void render_png(plot_fig *f, image *img)
{
    sl_buf b = {0};
    sl_err e = {0};
    int rc = plot_fig_write_png_to(f, buf_writer, &b, &e);
    if (rc != 0) fprintf(stderr, "render: %s\n", e.msg);
    assert_int_equal(rc, 0);
    assert_int_equal(png_decode(b.data, b.len, NULL, img), 0);
    sl_buf_free(&b);
}

static char *render_svg(plot_fig *f)
{
    sl_buf b = {0};
    sl_err e = {0};
    int rc = plot_fig_write_svg_to(f, buf_writer, &b, &e);
    if (rc != 0) fprintf(stderr, "svg: %s\n", e.msg);
    assert_int_equal(rc, 0);
    return b.data;
}

/* Three speed-like curves of n points over 0..20 s with an upshift at 10 s. */
static void curves(size_t n, double *t, double *y[3])
{
    for (size_t i = 0; i < n; i++) {
        t[i] = 20.0 * (double)i / (double)(n - 1);
        for (int k = 0; k < 3; k++) {
            double x = t[i], d = 0.5 * (k + 1);
            double v = x < 10 ? 314 * (1 - exp(-x / 1.5)) : 314 + 314 * fmin(1, (x - 10) / d);
            if (x > 10 + d) v += 60 / d * exp(-(x - 10 - d) * 2) * sin(12 * (x - 10 - d));
            y[k][i] = v;
        }
    }
}

/* }========================================================================= */

/* {================================ ticks ================================== */

static void check_ticks(double lo, double hi, int target)
{
    plot_ticks t;
    assert_int_equal(plot_nice_ticks(lo, hi, target, &t), 0);
    assert_true(t.step > 0);
    assert_true(t.count >= 2);
    assert_true(t.count <= 4 * target);
    assert_true(t.precision >= 0 && t.precision <= 17);
    assert_true(t.minor >= 1);
    double span = fabs(hi - lo), first = t.start, last = t.start + (t.count - 1) * t.step;
    if (span > 0) {
        /* covers most of the data, never far beyond it */
        assert_true(last - first >= 0.5 * span);
        assert_true(first >= fmin(lo, hi) - 0.5 * span && last <= fmax(lo, hi) + 0.5 * span);
        assert_true(first <= fmin(lo, hi) + 0.3 * span && last >= fmax(lo, hi) - 0.3 * span);
    }
    /* step is j * q * 10^z with q in Q = {1, 5, 2, 2.5, 4, 3} and a small skip j */
    double m = t.step / pow(10, floor(log10(t.step) + 1e-9));
    static const double q[] = {1, 5, 2, 2.5, 4, 3};
    int nice = 0;
    for (int j = 1; j <= 4; j++)
        for (size_t i = 0; i < sizeof q / sizeof q[0]; i++) {
            double v = j * q[i];
            while (v >= 10 - 1e-9) v /= 10;
            nice |= fabs(m - v) < 1e-6;
        }
    if (!nice) fprintf(stderr, "step %g for %g..%g (target %d)\n", t.step, lo, hi, target);
    assert_true(nice);
    /* every label distinct from its neighbour */
    char prev[64] = "", cur[64];
    for (int i = 0; i < t.count; i++) {
        plot_tick_label(&t, t.start + i * t.step, cur, sizeof cur);
        assert_true(cur[0] != 0);
        assert_string_not_equal(cur, prev);
        strcpy(prev, cur);
    }
}

static void expect_labels(double lo, double hi, int target, const char *const *want, int n)
{
    plot_ticks t;
    assert_int_equal(plot_nice_ticks(lo, hi, target, &t), 0);
    assert_int_equal(t.count, n);
    for (int i = 0; i < n; i++) {
        char buf[64];
        plot_tick_label(&t, t.start + i * t.step, buf, sizeof buf);
        assert_string_equal(buf, want[i]);
    }
}

static void test_ticks_awkward(void **state)
{
    (void)state;
    static const double ranges[][2] = {
        {0, 628},      {313.7, 314.2}, {-50, -3},      {0, 1e-9},    {1, 1 + 1e-9},
        {-1e-9, 2e-9}, {0, 1},         {-0.3, 0.7},    {0, 20},      {1e5, 1e5 + 3},
        {0, 7e6},      {-628, 628},    {2.2e-3, 3.9e-3}, {0.001, 1000}, {-1e300, 1e300},
    };
    for (size_t i = 0; i < sizeof ranges / sizeof ranges[0]; i++)
        for (int target = 2; target <= 10; target++)
            check_ticks(ranges[i][0], ranges[i][1], target);

    static const char *const a[] = {"0", "200", "400", "600"};
    expect_labels(0, 628, 5, a, 4);
    static const char *const b[] = {"313.7", "313.8", "313.9", "314.0", "314.1", "314.2"};
    expect_labels(313.7, 314.2, 5, b, 6);
    static const char *const c[] = {"\xe2\x88\x92" "50", "\xe2\x88\x92" "40", "\xe2\x88\x92" "30",
                                    "\xe2\x88\x92" "20", "\xe2\x88\x92" "10", "0"};
    expect_labels(-50, -3, 5, c, 6);

    /* tiny span near zero: labels use a x10^-9 multiplier */
    plot_ticks t;
    assert_int_equal(plot_nice_ticks(0, 1e-9, 6, &t), 0);
    assert_int_equal(t.exp10, -9);
    char buf[64];
    plot_tick_label(&t, t.start + (t.count - 1) * t.step, buf, sizeof buf);
    assert_string_equal(buf, "1.0");
    /* tiny span far from zero: enough decimals to tell the ticks apart */
    assert_int_equal(plot_nice_ticks(1, 1 + 1e-9, 6, &t), 0);
    assert_int_equal(t.exp10, 0);
    assert_true(t.precision >= 9);

    /* reversed range is swapped */
    plot_ticks r;
    assert_int_equal(plot_nice_ticks(628, 0, 5, &r), 0);
    assert_true(r.start == 0 && r.step == 200);
}

static void test_ticks_degenerate(void **state)
{
    (void)state;
    static const double vals[] = {5, 0, -3.25, 1e-300, 314.159, 1e12};
    for (size_t i = 0; i < sizeof vals / sizeof vals[0]; i++) {
        plot_ticks t;
        double v = vals[i];
        assert_int_equal(plot_nice_ticks(v, v, 5, &t), 0);
        assert_true(t.count >= 2 && t.step > 0);
        double last = t.start + (t.count - 1) * t.step;
        assert_true(t.start <= v + t.step && last >= v - t.step);
    }
    plot_ticks t = {0};
    assert_int_equal(plot_nice_ticks(NAN, 1, 5, &t), -1);
    assert_int_equal(plot_nice_ticks(0, INFINITY, 5, &t), -1);
    assert_int_equal(plot_nice_ticks(0, 1, 1, &t), -1);
    assert_int_equal(plot_nice_ticks(0, 1, 5, NULL), -1);
    assert_int_equal(plot_nice_ticks(-DBL_MAX, DBL_MAX, 5, &t), -1);

    /* zero never shows a sign, whatever rounding left in it */
    assert_int_equal(plot_nice_ticks(-1, 1, 5, &t), 0);
    char buf[64];
    plot_tick_label(&t, -1e-17, buf, sizeof buf);
    assert_true(strstr(buf, "\xe2\x88\x92") == NULL);
    assert_true(strspn(buf, "0.") == strlen(buf));
}

/* }========================================================================= */

/* {================================= M4 ==================================== */

static void test_m4_keeps_column_extremes(void **state)
{
    (void)state;
    size_t n = 20001;
    double *x = malloc(n * sizeof *x), *y = malloc(n * sizeof *y);
    uint32_t r = 12345;
    for (size_t i = 0; i < n; i++) {
        r = r * 1664525u + 1013904223u;
        x[i] = 20.0 * (double)i / (double)(n - 1);
        y[i] = sin(x[i] * 3) + ((double)(r >> 8) / 16777216.0 - 0.5) * 0.3;
    }
    static const int widths[] = {1, 2, 7, 100, 640, 1399, 1600, 5000, 30000};
    for (size_t wi = 0; wi < sizeof widths / sizeof widths[0]; wi++) {
        int nc = widths[wi];
        double *ox = malloc(4 * (size_t)nc * sizeof *ox), *oy = malloc(4 * (size_t)nc * sizeof *oy);
        double *cmin = malloc((size_t)nc * sizeof *cmin), *cmax = malloc((size_t)nc * sizeof *cmax);
        int *hmin = calloc((size_t)nc, sizeof *hmin), *hmax = calloc((size_t)nc, sizeof *hmax);
        int *used = calloc((size_t)nc, sizeof *used);
        for (int c = 0; c < nc; c++) {
            cmin[c] = INFINITY;
            cmax[c] = -INFINITY;
        }
        double kc = nc / 20.0; /* the same column formula as plot_m4 */
        for (size_t i = 0; i < n; i++) {
            int c = (int)floor(x[i] * kc);
            if (c >= nc) c = nc - 1;
            cmin[c] = fmin(cmin[c], y[i]);
            cmax[c] = fmax(cmax[c], y[i]);
            used[c] = 1;
        }
        size_t no = plot_m4(x, y, n, 0, 20, nc, ox, oy);
        assert_true(no > 0 && no <= 4 * (size_t)nc);
        assert_true(no <= n);
        /* output is a subsequence of the input, first and last kept */
        assert_true(ox[0] == x[0] && oy[0] == y[0]);
        assert_true(ox[no - 1] == x[n - 1] && oy[no - 1] == y[n - 1]);
        size_t j = 0;
        for (size_t k = 0; k < no; k++) {
            while (j < n && !(x[j] == ox[k] && y[j] == oy[k])) j++;
            assert_true(j < n);
            j++;
            int c = (int)floor(ox[k] * kc);
            if (c >= nc) c = nc - 1;
            if (oy[k] == cmin[c]) hmin[c] = 1;
            if (oy[k] == cmax[c]) hmax[c] = 1;
        }
        for (int c = 0; c < nc; c++) {
            if (!used[c]) continue;
            assert_true(hmin[c]);
            assert_true(hmax[c]);
        }
        free(ox);
        free(oy);
        free(cmin);
        free(cmax);
        free(hmin);
        free(hmax);
        free(used);
    }
    /* degenerate arguments */
    double o[8];
    assert_int_equal(plot_m4(x, y, 0, 0, 20, 2, o, o + 4), 0);
    assert_int_equal(plot_m4(x, y, n, 20, 20, 2, o, o + 4), 0);
    assert_int_equal(plot_m4(x, y, n, 0, 20, 0, o, o + 4), 0);
    assert_int_equal(plot_m4(x, y, n, 0, NAN, 2, o, o + 4), 0);
    free(x);
    free(y);
}

static void test_m4_spike_survives(void **state)
{
    (void)state;
    size_t n = 20001;
    double *x = malloc(n * sizeof *x), *y = malloc(n * sizeof *y);
    double *ox = malloc(4 * 4000 * sizeof *ox), *oy = malloc(4 * 4000 * sizeof *oy);
    static const size_t where[] = {0, 1, 7777, 10000, 19999, 20000};
    for (size_t s = 0; s < sizeof where / sizeof where[0]; s++) {
        for (size_t i = 0; i < n; i++) {
            x[i] = 0.001 * (double)i;
            y[i] = 0;
        }
        y[where[s]] = 1.0;   /* a single-sample overshoot */
        y[(where[s] + 5000) % n] = -1.0; /* and a dip */
        for (int nc = 1; nc <= 4000; nc += (nc < 50 ? 1 : 37)) {
            size_t no = plot_m4(x, y, n, 0, 20, nc, ox, oy);
            assert_true(no <= 4 * (size_t)nc);
            double mx = -INFINITY, mn = INFINITY;
            for (size_t k = 0; k < no; k++) {
                mx = fmax(mx, oy[k]);
                mn = fmin(mn, oy[k]);
            }
            assert_true(mx == 1.0);
            assert_true(mn == -1.0);
        }
    }
    /* NaNs are skipped; out-of-order x never overflows the output */
    for (size_t i = 0; i < n; i++) {
        x[i] = (i % 3 == 0) ? NAN : (double)((i * 7919) % 1000);
        y[i] = (i % 5 == 0) ? NAN : (double)i;
    }
    size_t no = plot_m4(x, y, n, 0, 1000, 10, ox, oy);
    assert_true(no <= 40);
    for (size_t k = 0; k < no; k++) assert_true(isfinite(ox[k]) && isfinite(oy[k]));
    free(x);
    free(y);
    free(ox);
    free(oy);
}

/* }========================================================================= */

/* {============================== rendering ================================ */

static plot_fig *synthetic(int w, int h, double scale, size_t n)
{
    sl_err e = {0};
    plot_fig *f = plot_fig_new(1, 1, w, h, scale, &e);
    assert_non_null(f);
    plot_panel *p = plot_fig_panel(f, 0, 0);
    assert_non_null(p);
    double *t = malloc(n * sizeof *t), *y[3];
    for (int k = 0; k < 3; k++) y[k] = malloc(n * sizeof *y[k]);
    curves(n, t, y);
    assert_int_equal(plot_panel_set_title(p, "Output speed", &e), 0);
    assert_int_equal(plot_panel_set_xlabel(p, "Time (s)", &e), 0);
    assert_int_equal(plot_panel_set_ylabel(p, "ω<sub>out</sub> (rad/s)", &e), 0);
    assert_int_equal(plot_panel_set_letter(p, "(a)", &e), 0);
    plot_panel_set_grid(p, 1);
    static const char *const names[] = {"Scheme A", "Scheme B", "T<sub>in</sub> &amp; more"};
    for (int k = 0; k < 3; k++)
        assert_int_equal(plot_panel_add_series(p, t, y[k], n, names[k], k, &e), 0);
    assert_int_equal(plot_panel_add_vline(p, 10, "shift start", &e), 0);
    for (int k = 0; k < 3; k++) free(y[k]);
    free(t);
    return f;
}

static void test_render_png(void **state)
{
    (void)state;
    plot_fig *f = synthetic(0, 0, 1.0, 20001);
    assert_int_equal(plot_fig_width(f), 1600);
    assert_int_equal(plot_fig_height(f), 1000);
    image img;
    render_png(f, &img);
    assert_int_equal(img.w, 1600);
    assert_int_equal(img.h, 1000);
    double a[4];
    assert_int_equal(plot_panel_area(plot_fig_panel(f, 0, 0), a), 0);
    /* the plot area is most of the figure and holds the curves */
    assert_true(a[0] > 0 && a[1] > 0 && a[0] + a[2] < 1600 && a[1] + a[3] < 1000);
    assert_true(a[2] > 1000 && a[3] > 600);
    long in = ink(&img, a[0] + 3, a[1] + 3, a[0] + a[2] - 3, a[1] + a[3] - 3);
    assert_true(in > 5000);
    /* the first style's blue is there */
    long blue = 0;
    for (long i = 0; i < (long)img.w * img.h; i++) {
        const unsigned char *p = img.rgb + 3 * i;
        blue += p[0] < 20 && p[1] > 100 && p[1] < 130 && p[2] > 165 && p[2] < 190;
    }
    assert_true(blue > 500);
    /* nothing is clipped at the figure border */
    assert_int_equal(ink(&img, 0, 0, 1600, 3), 0);
    assert_int_equal(ink(&img, 0, 997, 1600, 1000), 0);
    assert_int_equal(ink(&img, 0, 0, 3, 1000), 0);
    assert_int_equal(ink(&img, 1597, 0, 1600, 1000), 0);
    /* axes frame is crisp: a full-intensity dark column along the left edge */
    int x = (int)a[0] - 1, dark = 0;
    for (int y = (int)a[1]; y < (int)(a[1] + a[3]); y++) {
        const unsigned char *p = img.rgb + ((size_t)y * img.w + x) * 3;
        dark += p[0] < 30 && p[1] < 30 && p[2] < 30;
    }
    assert_true(dark > 0.95 * a[3]);
    /* the same input gives the same pixels */
    image again;
    render_png(f, &again);
    assert_true(rms(&img, &again) == 0);
    image_free(&again);
    image_free(&img);

    /* scale 2 doubles the default size */
    plot_fig *g = plot_fig_new(1, 1, 0, 0, 2.0, NULL);
    assert_non_null(g);
    assert_int_equal(plot_fig_width(g), 3200);
    assert_int_equal(plot_fig_height(g), 2000);
    plot_fig_free(&g);
    plot_fig_free(&f);
    assert_null(f);
}

static void test_svg_legend_text(void **state)
{
    (void)state;
    plot_fig *f = synthetic(0, 0, 1.0, 20001);
    char *svg = render_svg(f);
    assert_non_null(strstr(svg, "<svg"));
    assert_non_null(strstr(svg, "</svg>"));
    /* the invisible text layer sits inside the root element */
    char *layer = strstr(svg, "<g id=\"plot-text\"");
    assert_non_null(layer);
    assert_true(layer < strstr(layer, "</svg>"));
    assert_non_null(strstr(layer, ">Scheme A</text>"));
    assert_non_null(strstr(layer, ">Scheme B</text>"));
    assert_non_null(strstr(layer, ">Tin &amp; more</text>")); /* markup removed, escaped */
    assert_non_null(strstr(layer, ">\xcf\x89out (rad/s)</text>"));
    assert_non_null(strstr(layer, ">shift start</text>"));
    assert_non_null(strstr(layer, ">Time (s)</text>"));
    /* decimated: 3 x 20001 points do not become 60003 path vertices */
    assert_true(strlen(svg) < 1500000);
    double r[4];
    plot_loc where;
    assert_int_equal(plot_panel_legend_box(plot_fig_panel(f, 0, 0), r, &where), 0);
    assert_true(where >= PLOT_LOC_UPPER_RIGHT && where <= PLOT_LOC_OUTSIDE_RIGHT);
    free(svg);
    plot_fig_free(&f);
}

static void test_legend_avoids_curves(void **state)
{
    (void)state;
    /* a diagonal and its parallel: the lower-right and upper-left corners are free */
    sl_err e = {0};
    size_t n = 501;
    double x[501], y1[501], y2[501];
    for (size_t i = 0; i < n; i++) {
        x[i] = (double)i;
        y1[i] = (double)i;
        y2[i] = (double)i + 40;
    }
    for (int pass = 0; pass < 2; pass++) {
        plot_fig *f = plot_fig_new(1, 1, 800, 500, 0.5, &e);
        assert_non_null(f);
        plot_panel *p = plot_fig_panel(f, 0, 0);
        assert_int_equal(plot_panel_add_series(p, x, y1, n, "rising", 0, &e), 0);
        assert_int_equal(plot_panel_add_series(p, x, y2, n, "rising too", 1, &e), 0);
        image img;
        render_png(f, &img);
        double r[4];
        plot_loc where;
        assert_int_equal(plot_panel_legend_box(p, r, &where), 0);
        assert_true(where == PLOT_LOC_UPPER_LEFT || where == PLOT_LOC_LOWER_RIGHT);
        image_free(&img);
        /* same figure without the legend: no data ink where the legend was */
        plot_panel_set_legend(p, PLOT_LOC_NONE);
        render_png(f, &img);
        assert_int_equal(plot_panel_legend_box(p, NULL, NULL), -1);
        assert_true(ink(&img, r[0], r[1], r[0] + r[2], r[1] + r[3]) == 0);
        image_free(&img);
        plot_fig_free(&f);
    }
    /* a forced corner is honoured */
    plot_fig *f = plot_fig_new(1, 1, 800, 500, 0.5, &e);
    plot_panel *p = plot_fig_panel(f, 0, 0);
    assert_int_equal(plot_panel_add_series(p, x, y1, n, "rising", 0, &e), 0);
    plot_panel_set_legend(p, PLOT_LOC_LOWER_LEFT);
    image img;
    render_png(f, &img);
    plot_loc where;
    assert_int_equal(plot_panel_legend_box(p, NULL, &where), 0);
    assert_int_equal(where, PLOT_LOC_LOWER_LEFT);
    image_free(&img);
    plot_fig_free(&f);
}

static void test_no_data(void **state)
{
    (void)state;
    sl_err e = {0};
    plot_fig *f = plot_fig_new(2, 1, 800, 500, 0.5, &e);
    assert_non_null(f);
    double x[100], y[100], nan100[100];
    for (int i = 0; i < 100; i++) {
        x[i] = i;
        y[i] = i % 10 == 5 ? NAN : sin(i * 0.1); /* NaNs break the line */
        nan100[i] = NAN;
    }
    plot_panel *a = plot_fig_panel(f, 0, 0), *b = plot_fig_panel(f, 1, 0);
    assert_null(plot_fig_panel(f, 2, 0));
    assert_null(plot_fig_panel(f, 0, 1));
    assert_int_equal(plot_panel_add_series(a, x, nan100, 100, "Scheme B", 1, &e), 0);
    assert_int_equal(plot_panel_add_series(a, NULL, NULL, 0, "empty", 2, &e), 0);
    assert_int_equal(plot_panel_add_band(a, x, nan100, y, 100, "tube", 3, &e), 0);
    assert_int_equal(plot_panel_add_series(b, x, y, 100, "ok", 0, &e), 0);
    assert_int_equal(plot_panel_add_series(b, x, nan100, 100, NULL, 1, &e), 0);
    assert_int_equal(plot_fig_warning_count(f), 4);
    assert_int_equal(plot_panel_no_data(a), 3);
    assert_int_equal(plot_panel_no_data(b), 1);
    assert_non_null(strstr(plot_fig_warning(f, 0), "Scheme B"));
    assert_non_null(strstr(plot_fig_warning(f, 0), "no finite data"));
    assert_null(plot_fig_warning(f, 4));
    image img;
    render_png(f, &img);
    assert_int_equal(img.w, 800);
    image_free(&img);
    char *svg = render_svg(f);
    assert_non_null(strstr(svg, "no data: Scheme B</text>"));
    free(svg);
    sl_buf pdf = {0};
    assert_int_equal(plot_fig_write_pdf_to(f, buf_writer, &pdf, &e), 0);
    sl_buf_free(&pdf);
    plot_fig_free(&f);
}

static void test_band_and_inset(void **state)
{
    (void)state;
    sl_err e = {0};
    size_t n = 20001;
    double *t = malloc(n * sizeof *t), *y[3], *lo = malloc(n * sizeof *lo),
           *hi = malloc(n * sizeof *hi);
    for (int k = 0; k < 3; k++) y[k] = malloc(n * sizeof *y[k]);
    curves(n, t, y);
    for (size_t i = 0; i < n; i++) {
        lo[i] = y[1][i] - 12;
        hi[i] = y[1][i] + 12;
    }
    plot_fig *f = plot_fig_new(2, 1, 0, 0, 1.0, &e);
    assert_non_null(f);
    for (int r = 0; r < 2; r++) {
        plot_panel *p = plot_fig_panel(f, r, 0);
        for (int k = 0; k < 3; k++)
            assert_int_equal(plot_panel_add_series(p, t, y[k], n, k ? "B" : "A", k, &e), 0);
        assert_int_equal(plot_panel_add_band(p, t, lo, hi, n, "tolerance", 1, &e), 0);
        assert_int_equal(plot_panel_set_inset(p, 9.5, 12.5, NAN, NAN, PLOT_LOC_AUTO, &e), 0);
    }
    image img;
    render_png(f, &img);
    for (int r = 0; r < 2; r++) {
        plot_panel *p = plot_fig_panel(f, r, 0);
        double a[4], in[4], lg[4];
        assert_int_equal(plot_panel_area(p, a), 0);
        assert_int_equal(plot_panel_inset_box(p, in, NULL), 0);
        assert_true(in[0] >= a[0] && in[1] >= a[1] && in[0] + in[2] <= a[0] + a[2] &&
                    in[1] + in[3] <= a[1] + a[3]);
        assert_int_equal(plot_panel_legend_box(p, lg, NULL), 0);
        int overlap = lg[0] < in[0] + in[2] && in[0] < lg[0] + lg[2] &&
                      lg[1] < in[1] + in[3] && in[1] < lg[1] + lg[3];
        assert_false(overlap);
        /* the inset shows curves */
        assert_true(ink(&img, in[0] + in[2] * 0.3, in[1] + 2, in[0] + in[2] - 2,
                        in[1] + in[3] * 0.6) > 200);
    }
    image_free(&img);
    /* a fixed corner */
    plot_panel *p = plot_fig_panel(f, 0, 0);
    assert_int_equal(plot_panel_set_inset(p, 9.5, 12.5, 600, 700, PLOT_LOC_LOWER_RIGHT, &e), 0);
    render_png(f, &img);
    plot_loc where;
    assert_int_equal(plot_panel_inset_box(p, NULL, &where), 0);
    assert_int_equal(where, PLOT_LOC_LOWER_RIGHT);
    image_free(&img);
    plot_fig_free(&f);
    for (int k = 0; k < 3; k++) free(y[k]);
    free(t);
    free(lo);
    free(hi);
}

static void test_spike_visible_at_any_width(void **state)
{
    (void)state;
    size_t n = 20001;
    double *t = malloc(n * sizeof *t), *y = malloc(n * sizeof *y);
    for (size_t i = 0; i < n; i++) {
        t[i] = 20.0 * (double)i / (double)(n - 1);
        y[i] = 0;
    }
    y[12345] = 1.0; /* one sample = 1 ms of a 20 s run */
    static const int widths[] = {240, 400, 977, 1600, 3000};
    for (size_t k = 0; k < sizeof widths / sizeof widths[0]; k++) {
        sl_err e = {0};
        plot_fig *f = plot_fig_new(1, 1, widths[k], 300, 0.5, &e);
        assert_non_null(f);
        plot_panel *p = plot_fig_panel(f, 0, 0);
        assert_int_equal(plot_panel_add_series(p, t, y, n, NULL, 0, &e), 0);
        assert_int_equal(plot_panel_set_ylim(p, -0.2, 1.2, &e), 0);
        image img;
        render_png(f, &img);
        double a[4];
        assert_int_equal(plot_panel_area(p, a), 0);
        double ytop = a[1] + a[3] - (1.0 + 0.2) / 1.4 * a[3];
        double xs = a[0] + (t[12345] - 0) / 20.0 * a[2]; /* auto x range pads 3 % */
        (void)xs;
        /* ink near the top of the spike somewhere across the plot */
        assert_true(ink(&img, a[0] + 2, ytop - 2, a[0] + a[2] - 2, ytop + 3) > 0);
        image_free(&img);
        plot_fig_free(&f);
    }
    free(t);
    free(y);
}

static void test_extreme_values(void **state)
{
    (void)state;
    /* huge, tiny, constant and single-point data render without crashing */
    static const double big[] = {-1.7e308, 1.7e308, 0, 1e308};
    static const double tiny[] = {1e-320, 2e-320, 3e-320, 1e-320};
    static const double flat[] = {314, 314, 314, 314};
    static const double xs[] = {0, 1, 2, 3};
    static const double *const ys[] = {big, tiny, flat};
    for (int k = 0; k < 4; k++) {
        sl_err e = {0};
        plot_fig *f = plot_fig_new(1, 1, 400, 250, 0.5, &e);
        assert_non_null(f);
        plot_panel *p = plot_fig_panel(f, 0, 0);
        if (k < 3)
            assert_int_equal(plot_panel_add_series(p, k == 0 ? big : xs, ys[k], 4, "v", k, &e), 0);
        else
            assert_int_equal(plot_panel_add_series(p, xs, flat, 1, "one point", 0, &e), 0);
        image img;
        render_png(f, &img);
        assert_int_equal(img.w, 400);
        image_free(&img);
        char *svg = render_svg(f);
        free(svg);
        plot_fig_free(&f);
    }
}

static void test_errors(void **state)
{
    (void)state;
    sl_err e = {0};
    assert_null(plot_fig_new(0, 1, 0, 0, 1, &e));
    assert_non_null(strstr(e.msg, "rows"));
    assert_null(plot_fig_new(1, 9, 0, 0, 1, &e));
    assert_null(plot_fig_new(1, 1, 10, 10, 1, &e));
    assert_null(plot_fig_new(1, 1, 0, 0, 50, &e));
    plot_fig_free(NULL);
    plot_fig *none = NULL;
    plot_fig_free(&none);

    plot_fig *f = plot_fig_new(1, 1, 400, 250, 0.5, &e);
    assert_non_null(f);
    plot_panel *p = plot_fig_panel(f, 0, 0);
    assert_int_equal(plot_panel_set_xlabel(p, "T<sub>in", &e), -1);
    assert_non_null(strstr(e.msg, "T<sub>in"));
    assert_int_equal(plot_panel_set_title(p, "a & b", &e), -1);
    assert_int_equal(plot_panel_set_title(p, "ω<sub>out</sub>", &e), 0);
    assert_int_equal(plot_panel_set_xlim(p, 1, 0, &e), -1);
    assert_int_equal(plot_panel_set_xlim(p, 0, INFINITY, &e), -1);
    assert_int_equal(plot_panel_set_xlim(p, NAN, 5, &e), 0);
    assert_int_equal(plot_panel_set_ylim(p, 2, 2, &e), -1);
    assert_int_equal(plot_panel_set_inset(p, 3, 3, NAN, NAN, PLOT_LOC_AUTO, &e), -1);
    assert_int_equal(plot_panel_set_inset(p, 1, 3, 5, 4, PLOT_LOC_AUTO, &e), -1);
    assert_int_equal(plot_panel_set_inset(p, 1, 3, NAN, NAN, PLOT_LOC_NONE, &e), -1);
    assert_int_equal(plot_panel_add_vline(p, NAN, "x", &e), -1);
    assert_int_equal(plot_panel_add_series(p, NULL, NULL, 5, "x", 0, &e), -1);
    assert_int_equal(plot_panel_add_series(p, NULL, NULL, 5, "<b>", 0, &e), -1);
    assert_int_equal(plot_fig_warning_count(f), 0);
    assert_int_equal(plot_panel_area(p, NULL), -1); /* not rendered yet */

    /* a failing writer and an unwritable path are errors, not crashes */
    assert_int_equal(plot_fig_write_png_to(f, failing_writer, NULL, &e), -1);
    assert_int_equal(plot_fig_write_svg_to(f, failing_writer, NULL, &e), -1);
    assert_int_equal(plot_fig_write_pdf_to(f, failing_writer, NULL, &e), -1);
    assert_int_equal(plot_fig_write_png(f, "/nonexistent-dir/x.png", &e), -1);
    assert_non_null(strstr(e.msg, "/nonexistent-dir/x.png"));
    plot_fig_free(&f);
}

static void test_files_and_pdf(void **state)
{
    (void)state;
    sl_err e = {0};
    char dir[] = "/tmp/test_plot.XXXXXX";
    assert_non_null(mkdtemp(dir));
    plot_fig *f = synthetic(800, 500, 0.5, 2001);
    char *png = sl_aprintf("%s/f.png", dir), *svg = sl_aprintf("%s/f.svg", dir),
         *pdf = sl_aprintf("%s/f.pdf", dir);
    assert_int_equal(plot_fig_write_png(f, png, &e), 0);
    assert_int_equal(plot_fig_write_svg(f, svg, &e), 0);
    assert_int_equal(plot_fig_write_pdf(f, pdf, &e), 0);
    image img;
    assert_int_equal(png_decode(NULL, 0, png, &img), 0);
    assert_int_equal(img.w, 800);
    assert_int_equal(img.h, 500);
    image_free(&img);
    size_t len;
    char *s = sl_read_file(svg, 1 << 26, &len, &e);
    assert_non_null(s);
    assert_non_null(strstr(s, ">Scheme A</text>"));
    free(s);
    char *d = sl_read_file(pdf, 1 << 26, &len, &e);
    assert_non_null(d);
    assert_memory_equal(d, "%PDF-", 5);
    /* fixed CreationDate (cairo 1.16 writes it without the "D:" prefix) */
    assert_non_null(memmem(d, len, "/CreationDate (20000101000000", 29));
    /* same figure, same PDF bytes */
    sl_buf again = {0};
    assert_int_equal(plot_fig_write_pdf_to(f, buf_writer, &again, &e), 0);
    assert_int_equal(again.len, len);
    assert_memory_equal(again.data, d, len);
    sl_buf_free(&again);
    free(d);
    /* no temporaries left behind */
    char *cmd = sl_aprintf("ls %s | grep -c tmp", dir);
    FILE *ls = popen(cmd, "r");
    char out[16] = "";
    assert_non_null(ls);
    assert_non_null(fgets(out, sizeof out, ls));
    pclose(ls);
    assert_int_equal(atoi(out), 0);
    free(cmd);
    unlink(png);
    unlink(svg);
    unlink(pdf);
    rmdir(dir);
    free(png);
    free(svg);
    free(pdf);
    plot_fig_free(&f);
}

/* }========================================================================= */

/* {================================ golden ================================= */

/* A small figure that exercises every element: two series (one dashed, with a
** NaN gap), a band, a marker, grid, letter, title, labels with markup, inset. */
static plot_fig *golden_figure(void)
{
    sl_err e = {0};
    plot_fig *f = plot_fig_new(1, 1, 400, 250, 0.45, &e);
    assert_non_null(f);
    plot_panel *p = plot_fig_panel(f, 0, 0);
    enum { N = 401 };
    double t[N], a[N], b[N], lo[N], hi[N];
    for (int i = 0; i < N; i++) {
        t[i] = 0.05 * i;
        a[i] = t[i] < 10 ? 314 * (1 - exp(-t[i] / 1.5))
                         : 314 + 314 * fmin(1, (t[i] - 10) / 0.5) +
                               (t[i] > 10.5 ? 60 * exp(-(t[i] - 10.5) * 2) * sin(12 * (t[i] - 10.5))
                                            : 0);
        b[i] = t[i] < 10 ? a[i] : 314 + 314 * fmin(1, (t[i] - 10) / 2);
        lo[i] = b[i] - 20;
        hi[i] = b[i] + 20;
    }
    b[100] = NAN;
    assert_int_equal(plot_panel_set_letter(p, "(b)", &e), 0);
    assert_int_equal(plot_panel_set_title(p, "Output speed", &e), 0);
    assert_int_equal(plot_panel_set_xlabel(p, "Time (s)", &e), 0);
    assert_int_equal(plot_panel_set_ylabel(p, "ω<sub>out</sub> (rad/s)", &e), 0);
    plot_panel_set_grid(p, 1);
    assert_int_equal(plot_panel_add_band(p, t, lo, hi, N, "tolerance", 2, &e), 0);
    assert_int_equal(plot_panel_add_series(p, t, a, N, "0.5 s", 0, &e), 0);
    assert_int_equal(plot_panel_add_series(p, t, b, N, "2 s", 1, &e), 0);
    assert_int_equal(plot_panel_add_vline(p, 10, "shift", &e), 0);
    assert_int_equal(plot_panel_set_inset(p, 9.5, 13, NAN, NAN, PLOT_LOC_AUTO, &e), 0);
    return f;
}

static void test_golden_png(void **state)
{
    (void)state;
    plot_fig *f = golden_figure();
    sl_buf b = {0};
    sl_err e = {0};
    assert_int_equal(plot_fig_write_png_to(f, buf_writer, &b, &e), 0);
    const char *regen = getenv("SHIFTLAB_REGEN_GOLDEN");
    if (regen && strcmp(regen, "1") == 0) {
        assert_int_equal(sl_write_file_atomic(GOLDEN, b.data, b.len, &e), 0);
        fprintf(stderr, "test_plot: rewrote %s\n", GOLDEN);
    } else {
        image want, got;
        if (png_decode(NULL, 0, GOLDEN, &want) != 0) {
            fprintf(stderr, "test_plot: cannot read %s (run from the repository root, or "
                            "SHIFTLAB_REGEN_GOLDEN=1 to create it)\n", GOLDEN);
            fail();
        }
        assert_int_equal(png_decode(b.data, b.len, NULL, &got), 0);
        assert_int_equal(got.w, want.w);
        assert_int_equal(got.h, want.h);
        double r = rms(&got, &want);
        if (r > 2.0) {
            const char *out = "/tmp/plot_small-actual.png";
            sl_write_file_atomic(out, b.data, b.len, NULL);
            fprintf(stderr, "test_plot: golden RMS %.3f > 2; actual image in %s\n", r, out);
        }
        assert_true(r <= 2.0);
        image_free(&want);
        image_free(&got);
    }
    sl_buf_free(&b);
    plot_fig_free(&f);
}

/* }========================================================================= */

/* LeakSanitizer (make check) cannot follow fontconfig's offset-encoded
** pointers inside patterns and charsets, so the font loaded once per process
** shows up as "leaked" from libfontconfig even after plot_release_fonts. Only
** that library is suppressed; leaks in plot.c or Pango would still be found. */
const char *__lsan_default_suppressions(void);
const char *__lsan_default_suppressions(void)
{
    return "leak:libfontconfig.so\n";
}

static int teardown(void **state)
{
    (void)state;
    plot_release_fonts();
    return 0;
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_ticks_awkward),
        cmocka_unit_test(test_ticks_degenerate),
        cmocka_unit_test(test_m4_keeps_column_extremes),
        cmocka_unit_test(test_m4_spike_survives),
        cmocka_unit_test(test_render_png),
        cmocka_unit_test(test_svg_legend_text),
        cmocka_unit_test(test_legend_avoids_curves),
        cmocka_unit_test(test_no_data),
        cmocka_unit_test(test_band_and_inset),
        cmocka_unit_test(test_spike_visible_at_any_width),
        cmocka_unit_test(test_extreme_values),
        cmocka_unit_test(test_errors),
        cmocka_unit_test(test_files_and_pdf),
        cmocka_unit_test(test_golden_png),
    };
    return cmocka_run_group_tests(tests, NULL, teardown);
}
