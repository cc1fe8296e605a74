/*
** test_imgdiff.c -- image comparison for visual regression.
**
** Physical picture: a figure's curve drawn with anti-aliasing (Cairo, test
** only). Redrawing it shifted by a sub-pixel or one pixel changes only the
** anti-aliased fringe, which pixelmatch must ignore; moving the curve by
** several pixels is a real change it must count. RMS values are checked
** against hand computations, and size mismatches must be reported as such.
*/
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <cairo.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "imgdiff.h"


#define W 240
#define H 120

/* Draws a damped-oscillation curve (like an output-speed trace after a shift)
** on white, offset by (dx, dy) pixels, anti-aliased, 1.5 px wide, in blue. */
static void draw_curve(img_rgba *im, double dx, double dy)
{
    cairo_surface_t *s = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, W, H);
    cairo_t *cr = cairo_create(s);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    cairo_set_antialias(cr, CAIRO_ANTIALIAS_GRAY);
    cairo_set_line_width(cr, 1.5);
    cairo_set_source_rgb(cr, 0.12, 0.47, 0.71);
    for (int i = 0; i <= 400; i++) {
        double t = i / 400.0;
        double x = 10 + 220 * t + dx;
        double y = 60 - 40 * exp(-3 * t) * cos(18 * t) + dy;
        if (i == 0)
            cairo_move_to(cr, x, y);
        else
            cairo_line_to(cr, x, y);
    }
    cairo_stroke(cr);
    cairo_destroy(cr);
    cairo_surface_flush(s);

    assert_int_equal(img_init(im, W, H), 0);
    const unsigned char *data = cairo_image_surface_get_data(s);
    int stride = cairo_image_surface_get_stride(s);
    for (int y = 0; y < H; y++) {
        const uint32_t *row = (const uint32_t *)(const void *)(data + (size_t)y * stride);
        for (int x = 0; x < W; x++) {
            uint32_t p = row[x]; /* opaque, so premultiplication is moot */
            unsigned char *q = im->px + 4 * ((size_t)y * W + x);
            q[0] = (unsigned char)(p >> 16);
            q[1] = (unsigned char)(p >> 8);
            q[2] = (unsigned char)p;
            q[3] = (unsigned char)(p >> 24);
        }
    }
    cairo_surface_destroy(s);
}

static void fill(img_rgba *im, int w, int h, unsigned r, unsigned g, unsigned b, unsigned a)
{
    assert_int_equal(img_init(im, w, h), 0);
    for (int i = 0; i < w * h; i++) {
        im->px[4 * i + 0] = (unsigned char)r;
        im->px[4 * i + 1] = (unsigned char)g;
        im->px[4 * i + 2] = (unsigned char)b;
        im->px[4 * i + 3] = (unsigned char)a;
    }
}

static unsigned char *px(img_rgba *im, int x, int y)
{
    return im->px + 4 * ((size_t)y * (size_t)im->w + (size_t)x);
}

static char *tmpname(const char *tag)
{
    return sl_aprintf("/tmp/test_imgdiff_%ld_%s.png", (long)getpid(), tag);
}

static void test_identical(void **state)
{
    img_rgba a, b, d;
    draw_curve(&a, 0, 0);
    draw_curve(&b, 0, 0);
    assert_true(img_rms(&a, &b) == 0.0);
    assert_int_equal(img_pixelmatch(&a, &b, 0.1, 0, NULL), 0);
    assert_int_equal(img_pixelmatch(&a, &b, 0.0, 1, &d), 0);
    /* diff of identical images is the faded grey copy: white stays white */
    assert_int_equal(px(&d, 0, 0)[0], 255);
    assert_int_equal(px(&d, 0, 0)[3], 255);
    img_free(&d);

    /* file level: the same bytes are identical without decoding */
    char *pa = tmpname("ida"), *pb = tmpname("idb");
    sl_err e;
    assert_int_equal(img_save_png(pa, &a, &e), 0);
    assert_int_equal(img_save_png(pb, &b, &e), 0);
    img_cmp r;
    assert_int_equal(img_compare_files(pa, pb, NULL, NULL, &r, &e), 0);
    assert_true(r.identical && r.pass);
    assert_true(r.rms == 0.0);
    assert_int_equal(r.pixels, 0);
    unlink(pa);
    unlink(pb);
    free(pa);
    free(pb);
    img_free(&a);
    img_free(&b);
}

/* Re-rendering the curve a quarter pixel off (what a different rasteriser or
** a rounding change does) alters only the anti-aliased fringe: pixelmatch's
** AA check absorbs it. Moving the curve by several pixels is a real change.
** A whole-pixel translation is in between: pixelmatch (the JS reference gives
** the same counts) flags the curve's solid core there, so it is printed, not
** asserted as a pass. */
static void test_aa_shift_vs_moved_curve(void **state)
{
    img_rgba base, sub, one, moved, d;
    draw_curve(&base, 0, 0);
    draw_curve(&sub, 0.25, 0.25);
    draw_curve(&one, 1, 0);
    draw_curve(&moved, 0, 6);

    long n_sub = img_pixelmatch(&base, &sub, 0.1, 0, &d);
    long n_sub_aa = img_pixelmatch(&base, &sub, 0.1, 1, NULL);
    long n_one = img_pixelmatch(&base, &one, 0.1, 0, NULL);
    long n_one_aa = img_pixelmatch(&base, &one, 0.1, 1, NULL);
    long n_moved = img_pixelmatch(&base, &moved, 0.1, 0, NULL);
    print_message("pixelmatch (AA ignored / counted): shift 0.25px %ld / %ld, 1px %ld / %ld, "
                  "6px %ld\n",
                  n_sub, n_sub_aa, n_one, n_one_aa, n_moved);
    print_message("rms: shift 0.25px %.3f, 1px %.3f, 6px %.3f\n", img_rms(&base, &sub),
                  img_rms(&base, &one), img_rms(&base, &moved));

    assert_true(n_sub <= 20);
    assert_true(n_sub_aa > 10 * (n_sub + 1)); /* the AA check is what saves it */
    assert_true(n_moved > 250);
    assert_true(n_moved > 10 * (n_sub + 1));

    /* the diff image marks anti-aliased pixels yellow, real ones red */
    long yellow = 0, red = 0;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            const unsigned char *p = px(&d, x, y);
            if (p[0] == 255 && p[1] == 255 && p[2] == 0) yellow++;
            if (p[0] == 255 && p[1] == 0 && p[2] == 0) red++;
        }
    assert_int_equal(yellow + red, n_sub_aa);
    assert_int_equal(red, n_sub);
    img_free(&d);

    /* file level, pass = rms <= 2 or at most 20 differing pixels: the
    ** sub-pixel shift passes, the moved curve fails and gets a diff image */
    char *pb = tmpname("base"), *ps = tmpname("sub"), *pm = tmpname("moved"),
         *pd = tmpname("diff");
    sl_err e;
    assert_int_equal(img_save_png(pb, &base, &e), 0);
    assert_int_equal(img_save_png(ps, &sub, &e), 0);
    assert_int_equal(img_save_png(pm, &moved, &e), 0);
    img_cmp_opts o;
    img_cmp_defaults(&o);
    o.max_pixels = 20;
    img_cmp r;
    unlink(pd);
    assert_int_equal(img_compare_files(pb, ps, &o, pd, &r, &e), 0);
    assert_true(r.pass);
    assert_false(r.identical);
    assert_true(r.rms > 2.0); /* RMS alone would have failed it */
    assert_int_equal(r.pixels, n_sub);
    assert_false(r.diff_written);
    assert_int_equal(access(pd, F_OK), -1);
    assert_int_equal(img_compare_files(pb, pm, &o, pd, &r, &e), 0);
    assert_false(r.pass);
    assert_int_equal(r.pixels, n_moved);
    assert_true(r.rms > 2.0);
    assert_true(r.diff_written);
    img_rgba dl;
    assert_int_equal(img_load_png(pd, &dl, &e), 0);
    assert_int_equal(dl.w, W);
    img_free(&dl);
    char *files[] = {pb, ps, pm, pd};
    for (int i = 0; i < 4; i++) {
        unlink(files[i]);
        free(files[i]);
    }
    img_free(&base);
    img_free(&sub);
    img_free(&one);
    img_free(&moved);
}

/* Anti-aliased sine curve by analytic coverage (no Cairo: deterministic to
** the bit), ink (30,120,180), 1.5 px wide, shifted dy pixels. opaque=0 draws
** on a transparent background (ink with alpha = coverage). */
static void analytic_curve(img_rgba *im, double dy, int opaque)
{
    assert_int_equal(img_init(im, 96, 48), 0);
    for (int y = 0; y < 48; y++)
        for (int x = 0; x < 96; x++) {
            double cx = x + 0.5, cy = y + 0.5, k = 6.283185307179586 / 64;
            double f = 24 - 14 * sin(k * cx) + dy, fp = -14 * k * cos(k * cx);
            double dist = fabs(cy - f) / sqrt(1 + fp * fp);
            double c = 0.75 + 0.5 - dist;
            c = c < 0 ? 0 : c > 1 ? 1 : c;
            unsigned char *p = px(im, x, y);
            static const double ink[3] = {30, 120, 180};
            for (int i = 0; i < 3; i++)
                p[i] = (unsigned char)lround(opaque ? 255 - c * (255 - ink[i]) : ink[i]);
            p[3] = (unsigned char)(opaque ? 255 : lround(255 * c));
        }
}

/* The counts below were produced by the reference implementation
** (pixelmatch 5.3.0 index.js under node, images read with pngjs) on these
** same images saved as PNG; set IMGDIFF_DUMP=DIR to write them again. */
static void test_pixelmatch_reference(void **state)
{
    static const struct {
        double dy;
        int opaque;
        long want, want_aa; /* includeAA false, true */
    } cases[] = {
        {0.3, 1, 7, 238}, {1.0, 1, 106, 360},
        {5.0, 1, 151, 576}, {0.3, 0, 7, 238},
        {1.0, 0, 106, 360},
    };
    const char *dump = getenv("IMGDIFF_DUMP");
    for (size_t i = 0; i < sizeof cases / sizeof *cases; i++) {
        img_rgba a, b;
        analytic_curve(&a, 0, cases[i].opaque);
        analytic_curve(&b, cases[i].dy, cases[i].opaque);
        long n = img_pixelmatch(&a, &b, 0.1, 0, NULL);
        long n_aa = img_pixelmatch(&a, &b, 0.1, 1, NULL);
        print_message("ref case %zu: dy %.1f opaque %d: %ld %ld\n", i, cases[i].dy,
                      cases[i].opaque, n, n_aa);
        if (dump) {
            sl_err e;
            char *pa = sl_aprintf("%s/ref%zu_a.png", dump, i);
            char *pb = sl_aprintf("%s/ref%zu_b.png", dump, i);
            assert_int_equal(img_save_png(pa, &a, &e), 0);
            assert_int_equal(img_save_png(pb, &b, &e), 0);
            free(pa);
            free(pb);
            print_message("dumped to %s; counts not checked\n", dump);
        } else {
            assert_int_equal(n, cases[i].want);
            assert_int_equal(n_aa, cases[i].want_aa);
        }
        img_free(&a);
        img_free(&b);
    }
}

/* RMS by hand. */
static void test_rms_known(void **state)
{
    img_rgba a, b;
    /* 4x4 opaque black vs the same with one pixel pure red: one channel value
    ** differs by 255 among 4*4*3 = 48 compared values (alpha is not compared) */
    fill(&a, 4, 4, 0, 0, 0, 255);
    fill(&b, 4, 4, 0, 0, 0, 255);
    px(&b, 2, 1)[0] = 255;
    assert_int_equal(img_rms_channels(&a), 3);
    assert_float_equal(img_rms(&a, &b), 255.0 / sqrt(48.0), 1e-12); /* 36.806 */
    assert_float_equal(img_rms(&b, &a), 255.0 / sqrt(48.0), 1e-12);
    img_free(&b);

    /* every pixel 10 brighter in R and G: sqrt((100+100+0)/3) */
    fill(&b, 4, 4, 10, 10, 0, 255);
    assert_float_equal(img_rms(&a, &b), sqrt(200.0 / 3.0), 1e-12);
    img_free(&a);
    img_free(&b);

    /* translucent images are compared as RGBA: R differs by 12 everywhere,
    ** alpha 128 equal: sqrt(144 / 4) = 6 */
    fill(&a, 3, 2, 100, 50, 0, 128);
    fill(&b, 3, 2, 112, 50, 0, 128);
    assert_int_equal(img_rms_channels(&a), 4);
    assert_float_equal(img_rms(&a, &b), 6.0, 1e-12);
    /* ... unless the source PNG had no RGBA alpha (Pillow converts to RGB) */
    a.rgb_only = b.rgb_only = 1;
    assert_float_equal(img_rms(&a, &b), sqrt(144.0 / 3.0), 1e-12);
    img_free(&b);

    /* opaque against translucent: (h,w,3) vs (h,w,4) is a size mismatch */
    a.rgb_only = 0;
    fill(&b, 3, 2, 100, 50, 0, 255);
    assert_true(img_rms(&a, &b) == IMG_SIZE_MISMATCH);
    img_free(&a);
    img_free(&b);
}

static void test_size_mismatch(void **state)
{
    img_rgba a, b, d;
    fill(&a, 10, 8, 255, 255, 255, 255);
    fill(&b, 8, 10, 255, 255, 255, 255);
    assert_true(img_rms(&a, &b) == IMG_SIZE_MISMATCH);
    memset(&d, 0, sizeof d);
    assert_int_equal(img_pixelmatch(&a, &b, 0.1, 0, &d), -1);
    assert_null(d.px);

    char *pa = tmpname("sa"), *pb = tmpname("sb"), *pd = tmpname("sd");
    sl_err e;
    assert_int_equal(img_save_png(pa, &a, &e), 0);
    assert_int_equal(img_save_png(pb, &b, &e), 0);
    img_cmp r;
    unlink(pd);
    assert_int_equal(img_compare_files(pa, pb, NULL, pd, &r, &e), 0);
    assert_true(r.size_mismatch);
    assert_false(r.pass);
    assert_int_equal(r.w[0], 10);
    assert_int_equal(r.h[0], 8);
    assert_int_equal(r.w[1], 8);
    assert_int_equal(r.h[1], 10);
    assert_int_equal(r.pixels, -1);
    assert_int_equal(access(pd, F_OK), -1);
    unlink(pa);
    unlink(pb);
    free(pa);
    free(pb);
    free(pd);
    img_free(&a);
    img_free(&b);
}

/* pixelmatch details: threshold, alpha blending with white, diff colours. */
static void test_pixelmatch_details(void **state)
{
    img_rgba a, b, d;
    fill(&a, 5, 5, 0, 0, 0, 255);
    fill(&b, 5, 5, 0, 0, 0, 255);
    /* one isolated pixel changed in a flat field: not anti-aliasing */
    px(&b, 2, 2)[0] = 255;
    assert_int_equal(img_pixelmatch(&a, &b, 0.1, 0, &d), 1);
    assert_memory_equal(px(&d, 2, 2), "\xff\x00\x00\xff", 4);
    /* background: grey of black blended 10% over white = 229.5 -> 230 */
    assert_memory_equal(px(&d, 0, 0), "\xe6\xe6\xe6\xff", 4);
    img_free(&d);

    /* a small colour change below threshold does not count: 0.1 -> max delta
    ** 352.15; a grey step of 10 gives 0.5053 * 10^2 = 50.5 */
    px(&b, 2, 2)[0] = 10;
    px(&b, 2, 2)[1] = 10;
    px(&b, 2, 2)[2] = 10;
    assert_int_equal(img_pixelmatch(&a, &b, 0.1, 0, NULL), 0);
    assert_int_equal(img_pixelmatch(&a, &b, 0.0, 0, NULL), 1);
    img_free(&a);
    img_free(&b);

    /* fully transparent black blends to white: equal to opaque white */
    fill(&a, 3, 3, 0, 0, 0, 0);
    fill(&b, 3, 3, 255, 255, 255, 255);
    assert_int_equal(img_pixelmatch(&a, &b, 0.0, 1, NULL), 0);
    img_free(&a);
    img_free(&b);
}

static void test_png_io(void **state)
{
    img_rgba a, b;
    fill(&a, 7, 3, 10, 20, 30, 40);
    px(&a, 6, 2)[0] = 250;
    char *p = tmpname("io");
    sl_err e;
    assert_int_equal(img_save_png(p, &a, &e), 0);
    assert_int_equal(img_load_png(p, &b, &e), 0);
    assert_int_equal(b.w, 7);
    assert_int_equal(b.h, 3);
    assert_int_equal(b.rgb_only, 0);
    assert_memory_equal(a.px, b.px, 7 * 3 * 4);
    img_free(&b);

    /* truncated PNG: error names the file */
    size_t n = 0;
    char *bytes = sl_read_file(p, 1 << 20, &n, &e);
    assert_non_null(bytes);
    assert_int_equal(sl_write_file_atomic(p, bytes, n / 2, &e), 0);
    assert_int_equal(img_load_png(p, &b, &e), -1);
    assert_int_equal(e.code, SL_EXIT_INPUT);
    assert_non_null(strstr(e.msg, p));
    assert_non_null(strstr(e.msg, "corrupt PNG"));
    assert_null(b.px);
    img_cmp r;
    char *q = tmpname("io2");
    assert_int_equal(img_save_png(q, &a, &e), 0);
    assert_int_equal(img_compare_files(q, p, NULL, NULL, &r, &e), -1);
    assert_non_null(strstr(e.msg, p));

    /* not a PNG, missing file, flipped byte in the image data */
    assert_int_equal(sl_write_file_atomic(p, "hello, world", 12, &e), 0);
    assert_int_equal(img_load_png(p, &b, &e), -1);
    assert_non_null(strstr(e.msg, "not a PNG file"));
    assert_int_equal(img_load_png("/nonexistent/x.png", &b, &e), -1);
    assert_non_null(strstr(e.msg, "/nonexistent/x.png"));
    bytes[n - 20] ^= 0x55;
    assert_int_equal(img_load_png_mem(bytes, n, "mem.png", &b, &e), -1);
    assert_non_null(strstr(e.msg, "mem.png: corrupt PNG"));
    free(bytes);
    unlink(p);
    unlink(q);
    free(p);
    free(q);
    img_free(&a);

    /* an RGB (no alpha) PNG loads opaque and rgb_only */
    cairo_surface_t *s = cairo_image_surface_create(CAIRO_FORMAT_RGB24, 4, 4);
    char *c = tmpname("rgb");
    assert_int_equal(cairo_surface_write_to_png(s, c), CAIRO_STATUS_SUCCESS);
    cairo_surface_destroy(s);
    assert_int_equal(img_load_png(c, &b, &e), 0);
    assert_int_equal(b.rgb_only, 1);
    assert_int_equal(px(&b, 3, 3)[3], 255);
    img_free(&b);
    unlink(c);
    free(c);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_identical),     cmocka_unit_test(test_aa_shift_vs_moved_curve),
        cmocka_unit_test(test_pixelmatch_reference),
        cmocka_unit_test(test_rms_known),     cmocka_unit_test(test_size_mismatch),
        cmocka_unit_test(test_pixelmatch_details), cmocka_unit_test(test_png_io),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
