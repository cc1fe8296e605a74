/*
** test_anim.c -- camera and pose math, the time base, angle integration, a
** small golden render and the whole animation pipeline (render/anim.c,
** render/scene.c, render/glr.c).
**
** Motion: the synthetic upshift of anim_synth_upshift -- low gear until
** t = 10 s (carrier held, ring 314 rad/s), linear shift to high gear by 12 s
** (everything at 628 rad/s). Expected: angles equal the exact integrals of the
** piecewise-linear speeds; a 192x108 render matches tests/golden/scene_small.png
** within RMS 2 (regenerate with SHIFTLAB_REGEN_GOLDEN=1); the WebP decodes
** with libwebpdemux into exactly N frames.
**
** SHIFTLAB_BENCH=1 additionally runs anim_bench at 1280x720 (not a test: it
** prints frame rate and sizes).
*/
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <dirent.h>
#include <math.h>
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include <webp/demux.h>

#include "aa.h"
#include "anim.h"
#include "gear.h"
#include "glr.h"
#include "scene.h"

/* Double-precision comparison (cmocka's assert_float_equal works in float). */
#define assert_near(a, b, tol)                                                            \
    do {                                                                                  \
        double a_ = (a), b_ = (b);                                                        \
        if (!(fabs(a_ - b_) <= (tol)))                                                    \
            fail_msg("%s = %.17g, expected %.17g (tol %g)", #a, a_, b_, (double)(tol));   \
    } while (0)

#define GOLDEN "tests/golden/scene_small.png"

static void test_frame_count(void **state)
{
    (void)state;
    /* 4 simulated s at 0.4 sim s per video s and 30 fps: 10 video s, 300 steps */
    assert_int_equal(anim_frame_count(9, 13, 30, 0.4), 301);
    assert_int_equal(anim_frame_count(0, 1, 10, 1), 11);
    assert_int_equal(anim_frame_count(0, 1.05, 10, 1), 11); /* no frame after end */
    assert_int_equal(anim_frame_count(5, 5, 30, 1), 1);
    assert_int_equal(anim_frame_count(0, 1, 0, 1), 0);
    assert_int_equal(anim_frame_count(0, 1, 30, 0), 0);
    assert_int_equal(anim_frame_count(2, 1, 30, 1), 0);
}

static void test_angles(void **state)
{
    (void)state;
    anim_gears g;
    anim_gears_default(&g);
    anim_synth s;
    anim_synth_upshift(&s, &g, 14, 0.01, 10, 2);
    double a[5];
    const double spin = 1e-3;
    /* low gear: carrier still, ring at half the sun speed */
    assert_int_equal(anim_angles_at(&g, &s.track, 8, 9.5, spin, 0, a), 0);
    assert_near(a[0], spin * 628 * 1.5, 1e-9);
    assert_near(a[1], 0, 1e-12);
    assert_near(a[2], spin * 314 * 1.5, 1e-9);
    assert_near(a[3], -spin * 628 * 54.0 / 21 * 1.5, 1e-9);
    assert_near(a[4], spin * 628 * 54.0 / 19 * 1.5, 1e-9);
    /* across the shift: ring speed 314 + 157 (t-10) on [10, 12]; from 9 to 11
    ** the ring turns 314*2 + 157/2 rad */
    assert_int_equal(anim_angles_at(&g, &s.track, 9, 11, spin, 0, a), 0);
    assert_near(a[2], spin * (314 * 2 + 78.5), 1e-9);
    /* carrier = 2 ring - sun: 0 at 10 s, 628 at 12 s; integral 10..11 = 157 */
    assert_near(a[1], spin * 157, 1e-9);
    /* rigid pose gives the same angles for a consistent track */
    double b[5];
    assert_int_equal(anim_angles_at(&g, &s.track, 9, 11, spin, 1, b), 0);
    for (int k = 0; k < 5; k++) assert_near(a[k], b[k], 1e-9);
    /* high gear: one block, planets still relative to the carrier */
    double c[5], d[5];
    anim_angles_at(&g, &s.track, 0, 13, 1, 0, c);
    anim_angles_at(&g, &s.track, 0, 13.5, 1, 0, d);
    for (int k = 0; k < 3; k++) assert_near(d[k] - c[k], 628 * 0.5, 1e-6);
    assert_near(d[3] - c[3], 0, 1e-9);
    anim_synth_free(&s);
    /* gear state */
    assert_int_equal(anim_classify(628, 0, 314, 0, 0.1), ANIM_LOW);
    assert_int_equal(anim_classify(628, 100, 264, 150, 0.1), ANIM_SHIFTING);
    assert_int_equal(anim_classify(628, 628, 0.01, 100, 0.1), ANIM_HIGH);
}

static void test_camera_pose(void **state)
{
    (void)state;
    gear_set_spec gs = {.zs = 54, .zp1 = 21, .zp2 = 19, .zr = 108, .nplanets = 3, .m = 2e-3,
                        .alpha = 20 * M_PI / 180, .thin = 0.04};
    gear_layout L;
    assert_int_equal(gear_layout_compute(&gs, &L, NULL), GEAR_OK);
    scene_camera cam;
    scene_default_camera(&L, 0.03, 1280, 720, &cam);
    /* the target lands at the shifted centre: x = (1 + shift)/2 * w */
    double x, y, o[3] = {0, 0, 0};
    assert_int_equal(scene_project(&cam, 1280, 720, o, &x, &y), 0);
    assert_near(x, (1 + cam.shift_x) / 2 * 1280, 1e-6);
    assert_near(y, 360, 1e-6);
    /* any point on the line of sight projects to the same pixel */
    double q[3] = {0.3 * cam.eye[0], 0.3 * cam.eye[1], 0.3 * cam.eye[2]}, x2, y2;
    assert_int_equal(scene_project(&cam, 1280, 720, q, &x2, &y2), 0);
    assert_near(x2, x, 1e-6);
    assert_near(y2, y, 1e-6);
    /* three-quarter view: 38 degrees between the line of sight and the axis */
    double d = sqrt(cam.eye[0] * cam.eye[0] + cam.eye[1] * cam.eye[1] + cam.eye[2] * cam.eye[2]);
    assert_near(acos(cam.eye[2] / d) * 180 / M_PI, 38, 1e-9);
    /* the ring rim fits inside the frame at every angle */
    double rim = gear_root_radius(&L.ring) + 0.12 * gear_pitch_radius(&L.ring);
    for (int k = 0; k < 36; k++) {
        double p[3] = {rim * cos(k * M_PI / 18), rim * sin(k * M_PI / 18), 0.015};
        assert_int_equal(scene_project(&cam, 1280, 720, p, &x, &y), 0);
        assert_true(x > 400 && x < 1280 && y > 0 && y < 720);
    }
    /* behind the camera */
    double b[3] = {2 * cam.eye[0], 2 * cam.eye[1], 2 * cam.eye[2]};
    assert_int_equal(scene_project(&cam, 1280, 720, b, &x, &y), -1);
    /* model matrix: rotation about z then translation */
    gear_place pl = {0.1, -0.2, M_PI / 2};
    double m[16];
    scene_model_matrix(&pl, m);
    assert_near(m[0] * 1 + m[12], 0.1, 1e-12);  /* (1,0,0) -> (0.1, -0.2+1) */
    assert_near(m[1] * 1 + m[13], 0.8, 1e-12);
    /* planets orbit with the carrier and spin with carrier + relative angle */
    gear_angles a = {0, M_PI / 3, 0, 0.25, 0};
    gear_world w;
    gear_world_pose(&L, &a, &w);
    assert_near(atan2(w.p1[0].cy, w.p1[0].cx), M_PI / 3, 1e-12);
    assert_near(w.p1[0].rot, L.p1_phase[0] + M_PI / 3 + 0.25, 1e-12);
}

/* ---- golden image ---- */

static unsigned char *render_small(int w, int h)
{
    sl_err e = {0};
    glr_ctx *c = glr_create(GLR_BACKEND_AUTO, w, h, 4, &e);
    if (!c) fail_msg("%s", e.msg);
    gear_set_spec gs = {.zs = 54, .zp1 = 21, .zp2 = 19, .zr = 108, .nplanets = 3, .m = 2e-3,
                        .alpha = 20 * M_PI / 180, .thin = 0.04};
    gear_layout L;
    assert_int_equal(gear_layout_compute(&gs, &L, NULL), GEAR_OK);
    scene *s = scene_create(&L, 0.03, 2, &e); /* the animation's flank resolution */
    if (!s) fail_msg("%s", e.msg);
    scene_camera cam;
    scene_default_camera(&L, 0.03, w, h, &cam);
    gear_angles a;
    gear_angles_rigid(&L, 0.2, 0.05, &a);
    unsigned char *px = malloc((size_t)w * h * 4);
    assert_int_equal(glr_begin(c), GLR_OK);
    assert_int_equal(scene_draw(s, &cam, &a, w, h, &e), SCENE_OK);
    assert_int_equal(glr_read(c, GLR_RGBA, px, (size_t)w * 4, &e), GLR_OK);
    scene_free(&s);
    glr_free(&c);
    return px;
}

static void test_golden_render(void **state)
{
    (void)state;
    const int w = 192, h = 108;
    unsigned char *px = render_small(w, h);
    /* top rows are background, the middle shows the set: checks the row order */
    assert_true(px[0] < 60 && px[1] < 60 && px[2] < 70);
    png_image img;
    if (getenv("SHIFTLAB_REGEN_GOLDEN") && atoi(getenv("SHIFTLAB_REGEN_GOLDEN")) == 1) {
        memset(&img, 0, sizeof img);
        img.version = PNG_IMAGE_VERSION;
        img.width = w;
        img.height = h;
        img.format = PNG_FORMAT_RGBA;
        assert_true(png_image_write_to_file(&img, GOLDEN, 0, px, w * 4, NULL));
        fprintf(stderr, "wrote %s\n", GOLDEN);
    }
    memset(&img, 0, sizeof img);
    img.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(&img, GOLDEN))
        fail_msg("cannot read %s (run from the repo root; SHIFTLAB_REGEN_GOLDEN=1 writes it)",
                 GOLDEN);
    assert_int_equal(img.width, w);
    assert_int_equal(img.height, h);
    img.format = PNG_FORMAT_RGBA;
    unsigned char *gold = malloc((size_t)w * h * 4);
    assert_true(png_image_finish_read(&img, NULL, gold, w * 4, NULL));
    double sum = 0;
    for (size_t i = 0; i < (size_t)w * h; i++)
        for (int c = 0; c < 3; c++) { /* opaque: compare RGB as pytest-mpl does */
            double d = (double)px[4 * i + c] - gold[4 * i + c];
            sum += d * d;
        }
    double rms = sqrt(sum / ((double)w * h * 3));
    if (rms > 2) fprintf(stderr, "golden RMS %.3f\n", rms);
    assert_true(rms <= 2.0);
    free(gold);
    free(px);
}

/* The test gear set's layout, the default camera for a w x h frame, the
** scene's bounding box in it and the camera of that crop. */
static void test_layout(int w, int h, gear_layout *L, scene_camera *cam, int box[4],
                        scene_camera *cc)
{
    gear_set_spec gs = {.zs = 54, .zp1 = 21, .zp2 = 19, .zr = 108, .nplanets = 3, .m = 2e-3,
                        .alpha = 20 * M_PI / 180, .thin = 0.04};
    assert_int_equal(gear_layout_compute(&gs, L, NULL), GEAR_OK);
    scene_default_camera(L, 0.03, w, h, cam);
    assert_int_equal(scene_bounds(L, 0.03, cam, w, h, box), 0);
    scene_camera_crop(cam, w, h, box, cc);
}

/* The animation renders only scene_bounds' rectangle with scene_camera_crop:
** composed onto the background it must match the full-frame render, and the
** full render must be pure background outside the rectangle. */
static void test_crop_render(void **state)
{
    (void)state;
    const int w = 320, h = 180;
    sl_err e = {0};
    gear_layout L;
    scene_camera cam, cc;
    int box[4];
    test_layout(w, h, &L, &cam, box, &cc);
    assert_true(box[0] > w / 4 && box[2] < w / 2 + w / 8 && box[3] <= h);
    gear_angles a;
    gear_angles_rigid(&L, 0.3, 0.1, &a);
    unsigned char *full = malloc((size_t)w * h * 4), *crop = malloc((size_t)box[2] * box[3] * 4);
    for (int pass = 0; pass < 2; pass++) {
        int cw = pass ? box[2] : w, ch = pass ? box[3] : h;
        glr_ctx *c = glr_create(GLR_BACKEND_AUTO, cw, ch, 4, &e);
        if (!c) fail_msg("%s", e.msg);
        scene *s = scene_create(&L, 0.03, 2, &e);
        if (!s) fail_msg("%s", e.msg);
        assert_int_equal(glr_begin(c), GLR_OK);
        assert_int_equal(scene_draw(s, pass ? &cc : &cam, &a, cw, ch, &e), SCENE_OK);
        assert_int_equal(glr_read(c, GLR_BGRA, pass ? crop : full, (size_t)cw * 4, &e), GLR_OK);
        scene_free(&s);
        glr_free(&c);
    }
    double sum = 0;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            const unsigned char *f = full + ((size_t)y * w + x) * 4;
            int in = x >= box[0] && x < box[0] + box[2] && y >= box[1] && y < box[1] + box[3];
            unsigned char bg[4] = {SCENE_BG_B, SCENE_BG_G, SCENE_BG_R, 255};
            const unsigned char *q =
                in ? crop + ((size_t)(y - box[1]) * box[2] + (x - box[0])) * 4 : bg;
            if (!in) assert_memory_equal(f, bg, 4);
            for (int k = 0; k < 3; k++) sum += (double)(f[k] - q[k]) * (f[k] - q[k]);
        }
    double rms = sqrt(sum / ((double)w * h * 3));
    if (rms > 0.5) fprintf(stderr, "crop RMS %.3f\n", rms);
    assert_true(rms <= 0.5);
    free(full);
    free(crop);
}

/* ---- anti-aliasing (aa.h) ---- */

static double rms_rgb(const unsigned char *a, const unsigned char *b, size_t n)
{
    double s = 0;
    for (size_t i = 0; i < n; i++)
        for (int c = 0; c < 3; c++) {
            double d = (double)a[4 * i + c] - b[4 * i + c];
            s += d * d;
        }
    return sqrt(s / (3.0 * n));
}

/* A shallow straight edge drawn by pixel centres (stairs) comes out closer to
** its exact area coverage; flat pixels and alpha are left as they were. */
static void test_aa_filter(void **state)
{
    (void)state;
    const int w = 96, h = 48;
    const size_t n = (size_t)w * h;
    unsigned char *bin = malloc(n * 4), *cov = malloc(n * 4), *out = malloc(n * 4);
    const double in[3] = {40, 180, 200}, ou[3] = {40, 30, 30}; /* BGR */
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            int k = 0; /* 16 x 16 sub-samples under the line y = 0.23 x + 12 */
            for (int j = 0; j < 16; j++)
                for (int i = 0; i < 16; i++)
                    k += y + (j + 0.5) / 16 > 0.23 * (x + (i + 0.5) / 16) + 12;
            int c0 = y + 0.5 > 0.23 * (x + 0.5) + 12;
            for (int c = 0; c < 3; c++) {
                bin[4 * ((size_t)y * w + x) + c] = (unsigned char)(c0 ? in[c] : ou[c]);
                cov[4 * ((size_t)y * w + x) + c] =
                    (unsigned char)lrint((k * in[c] + (256 - k) * ou[c]) / 256);
            }
            bin[4 * ((size_t)y * w + x) + 3] = cov[4 * ((size_t)y * w + x) + 3] = 77;
        }
    aa_fxaa(bin, (size_t)w * 4, w, h, 1, out, (size_t)w * 4, NULL);
    double rb = rms_rgb(bin, cov, n), rf = rms_rgb(out, cov, n);
    if (!(rf < 0.6 * rb)) fail_msg("stairs RMS %.3f, filtered %.3f (want < 0.6x)", rb, rf);
    for (size_t i = 0; i < n; i++) assert_int_equal(out[4 * i + 3], 77);
    /* the flat corners are copied exactly */
    assert_memory_equal(out, bin, 4 * 8);
    assert_memory_equal(out + 4 * (n - 8), bin + 4 * (n - 8), 4 * 8);
    /* a flat image is unchanged */
    memset(bin, 90, n * 4);
    aa_fxaa(bin, (size_t)w * 4, w, h, 1, out, (size_t)w * 4, NULL);
    assert_memory_equal(out, bin, n * 4);
    free(bin);
    free(cov);
    free(out);
}

/* The SIMD paths (the flat-run skip, the luma of 4 pixels at a time) give the
** per-pixel filter's bytes exactly: images of flat areas, a gentle gradient,
** a dark edge of contrast 9 (just over edge_min), edges and noise at every phase of
** the 14-pixel runs, widths below and around a run, BGRA and RGBA. */
static void test_aa_fast_paths_exact(void **state)
{
    (void)state;
    const int ws[] = {1, 3, 14, 15, 16, 17, 29, 97, 160};
    unsigned seed = 12345;
    aa_params ref = AA_DEFAULTS;
    ref.per_pixel = 1;
    for (size_t wi = 0; wi < sizeof ws / sizeof ws[0]; wi++)
        for (int kind = 0; kind < 4; kind++)
            for (int bgr = 0; bgr <= 1; bgr++) {
                const int w = ws[wi], h = 23;
                const size_t n = (size_t)w * h;
                unsigned char *src = malloc(n * 4), *a = malloc(n * 4), *b = malloc(n * 4);
                for (int y = 0; y < h; y++)
                    for (int x = 0; x < w; x++) {
                        unsigned char *px = src + 4 * ((size_t)y * w + x);
                        seed = seed * 1103515245u + 12345u;
                        int rnd = (int)(seed >> 16) & 0xff, v;
                        switch (kind) {
                        case 0: v = 60 + (x / 7 + y / 5) % 2 * 100; break;  /* blocks: edges */
                        case 1: v = 40 + (x + 2 * y) / 3; break;            /* gentle gradient */
                        case 2: v = y + 0.5 > 0.23 * (x + 0.5) + 3 ? 29 : 20; /* dark edge of 9 */
                            break;
                        default: v = (x % 19 == 5 || y % 11 == 3) ? rnd : 128; /* lines, noise */
                        }
                        int gray = kind == 1 || kind == 2; /* luma = v */
                        px[0] = (unsigned char)v;
                        px[1] = (unsigned char)(gray ? v : 255 - v);
                        px[2] = (unsigned char)(gray ? v : (v * 3) & 0xff);
                        px[3] = (unsigned char)rnd;
                    }
                aa_fxaa(src, (size_t)w * 4, w, h, bgr, a, (size_t)w * 4, NULL);
                aa_fxaa(src, (size_t)w * 4, w, h, bgr, b, (size_t)w * 4, &ref);
                if (memcmp(a, b, n * 4) != 0)
                    fail_msg("width %d, image %d, %s: the fast paths differ from the per-pixel filter",
                             w, kind, bgr ? "BGRA" : "RGBA");
                free(src);
                free(a);
                free(b);
            }
}

/* The gear region at 640x360 against a 64-sample reference (4x multisampled
** at 4x the size, box-downsampled): the filtered single-sampled render is at
** least 2 dB closer than the unfiltered one, as multisampling is
** (bench/anim_quality measures the animation's own size). */
static void test_aa_scene_quality(void **state)
{
    (void)state;
    const int W = 640, H = 360, SS = 4;
    sl_err e = {0};
    gear_layout L;
    scene_camera cam, cc;
    int box[4];
    test_layout(W, H, &L, &cam, box, &cc);
    const int w = box[2], h = box[3];
    const size_t n = (size_t)w * h;
    gear_angles a;
    gear_angles_rigid(&L, 0.48, 0.18, &a);
    unsigned char *img[3];
    const int cw[3] = {w * SS, w, w}, ch[3] = {h * SS, h, h}, ns[3] = {4, 1, 4};
    for (int m = 0; m < 3; m++) {
        img[m] = malloc((size_t)cw[m] * ch[m] * 4);
        glr_ctx *c = glr_create(GLR_BACKEND_AUTO, cw[m], ch[m], ns[m], &e);
        if (!c) fail_msg("%s", e.msg);
        scene *s = scene_create(&L, 0.03, 2, &e);
        if (!s) fail_msg("%s", e.msg);
        assert_int_equal(glr_begin(c), GLR_OK);
        assert_int_equal(scene_draw(s, &cc, &a, cw[m], ch[m], &e), SCENE_OK);
        assert_int_equal(glr_read(c, GLR_BGRA, img[m], (size_t)cw[m] * 4, &e), GLR_OK);
        scene_free(&s);
        glr_free(&c);
    }
    unsigned char *ref = malloc(n * 4), *fx = malloc(n * 4);
    anim_box_down(img[0], w * SS, w * SS, h * SS, SS, ref, (size_t)w * 4);
    aa_fxaa(img[1], (size_t)w * 4, w, h, 1, fx, (size_t)w * 4, NULL);
    double p_none = 20 * log10(255 / rms_rgb(img[1], ref, n));
    double p_fx = 20 * log10(255 / rms_rgb(fx, ref, n));
    double p_ms = 20 * log10(255 / rms_rgb(img[2], ref, n));
    fprintf(stderr, "aa PSNR vs reference: none %.2f, fxaa %.2f, msaa4 %.2f dB\n", p_none, p_fx,
            p_ms);
    if (!(p_fx >= p_none + 2.0)) fail_msg("fxaa %.2f dB, none %.2f dB", p_fx, p_none);
    assert_true(p_ms >= p_none + 2.0); /* the reference tells anti-aliasing apart */
    for (int m = 0; m < 3; m++) free(img[m]);
    free(ref);
    free(fx);
}

static unsigned char *read_rgb(const char *path, int w, int h)
{
    png_image img;
    memset(&img, 0, sizeof img);
    img.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(&img, path)) fail_msg("cannot read %s", path);
    assert_int_equal(img.width, w);
    assert_int_equal(img.height, h);
    img.format = PNG_FORMAT_RGB;
    unsigned char *px = malloc((size_t)w * h * 3);
    assert_true(png_image_finish_read(&img, NULL, px, w * 3, NULL));
    return px;
}

static char *tmpdir(void);
static void rm_rf(const char *dir);

/* The filter works on the GL crop before the overlay is drawn: frames made
** with fxaa and with none are identical outside scene_bounds' rectangle (the
** Pango/Cairo overlay, the background) and differ inside it. */
static void test_aa_overlay_untouched(void **state)
{
    (void)state;
    const int w = 640, h = 360;
    anim_gears g;
    anim_gears_default(&g);
    anim_synth s;
    anim_synth_upshift(&s, &g, 14, 0.005, 10, 2);
    char *dir[2];
    for (int m = 0; m < 2; m++) {
        dir[m] = tmpdir();
        anim_opts o;
        anim_opts_default(&o);
        o.start = 9.5;
        o.end = 9.8;
        o.fps = 10;
        o.time_scale = 1;
        o.width = w;
        o.height = h;
        o.outputs = 0;
        o.quiet = 1;
        o.outdir = dir[m];
        o.antialias = m ? ANIM_AA_NONE : ANIM_AA_FXAA;
        sl_err e = {0};
        if (anim_render(&g, &s.track, &o, NULL, &e) != ANIM_OK) fail_msg("%s", e.msg);
    }
    gear_set_spec gs = {.zs = 54, .zp1 = 21, .zp2 = 19, .zr = 108, .nplanets = 3, .m = 2e-3,
                        .alpha = 20 * M_PI / 180, .thin = 0.04};
    gear_layout L;
    assert_int_equal(gear_layout_compute(&gs, &L, NULL), GEAR_OK);
    scene_camera cam;
    scene_default_camera(&L, g.face_m, w, h, &cam);
    int box[4];
    assert_int_equal(scene_bounds(&L, g.face_m, &cam, w, h, box), 0);
    char p0[600], p1[600];
    snprintf(p0, sizeof p0, "%s/frames/frame_0002.png", dir[0]);
    snprintf(p1, sizeof p1, "%s/frames/frame_0002.png", dir[1]);
    unsigned char *a = read_rgb(p0, w, h), *b = read_rgb(p1, w, h);
    size_t out_diff = 0, in_diff = 0;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            int in = x >= box[0] && x < box[0] + box[2] && y >= box[1] && y < box[1] + box[3];
            int d = memcmp(a + ((size_t)y * w + x) * 3, b + ((size_t)y * w + x) * 3, 3) != 0;
            if (in) in_diff += d;
            else out_diff += d;
        }
    fprintf(stderr, "aa overlay: %zu pixels differ inside the GL rectangle, %zu outside\n",
            in_diff, out_diff);
    assert_int_equal(out_diff, 0);
    assert_true(in_diff > 1000);
    free(a);
    free(b);
    for (int m = 0; m < 2; m++) {
        rm_rf(dir[m]);
        free(dir[m]);
    }
    anim_synth_free(&s);
}

/* ---- the pipeline ---- */

static char *tmpdir(void)
{
    char tmpl[] = "/tmp/test_anim.XXXXXX";
    char *d = mkdtemp(tmpl);
    assert_non_null(d);
    return strdup(d);
}

static void rm_rf(const char *dir)
{
    char cmd[512];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (system(cmd) != 0) fprintf(stderr, "cannot remove %s\n", dir);
}

static int count_frames(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d) return -1;
    int n = 0;
    struct dirent *de;
    while ((de = readdir(d)))
        if (strncmp(de->d_name, "frame_", 6) == 0 && strstr(de->d_name, ".png") &&
            !strstr(de->d_name, ".tmp"))
            n++;
    closedir(d);
    return n;
}

static void test_pipeline(void **state)
{
    (void)state;
    anim_gears g;
    anim_gears_default(&g);
    anim_synth s;
    anim_synth_upshift(&s, &g, 14, 0.005, 10, 2);
    char *dir = tmpdir();
    anim_opts o;
    anim_opts_default(&o);
    o.start = 9.5;
    o.end = 12.5;
    o.fps = 10;
    o.time_scale = 0.5;
    o.width = 192;
    o.height = 108;
    o.webp_width = 0;
    o.quiet = 1;
    o.outdir = dir;
    anim_stats st;
    sl_err e = {0};
    int rc = anim_render(&g, &s.track, &o, &st, &e);
    if (rc != ANIM_OK) fail_msg("%s", e.msg);
    int N = anim_frame_count(9.5, 12.5, 10, 0.5);
    assert_int_equal(N, 61);
    assert_int_equal(st.frames, N);
    assert_true(st.spin_scale > 0);
    char path[600];
    snprintf(path, sizeof path, "%s/frames", dir);
    assert_int_equal(count_frames(path), N);
    snprintf(path, sizeof path, "%s/frames/frame_%04d.png", dir, N - 1);
    struct stat sb;
    assert_int_equal(stat(path, &sb), 0);

    /* the WebP decodes into N frames of the right size */
    snprintf(path, sizeof path, "%s/gearset.webp", dir);
    size_t len = 0;
    char *data = sl_read_file(path, 1 << 28, &len, &e);
    assert_non_null(data);
    assert_int_equal(len, st.webp_bytes);
    WebPData wd = {(const uint8_t *)data, len};
    WebPAnimDecoderOptions dopt;
    assert_true(WebPAnimDecoderOptionsInit(&dopt));
    dopt.color_mode = MODE_RGBA;
    WebPAnimDecoder *dec = WebPAnimDecoderNew(&wd, &dopt);
    assert_non_null(dec);
    WebPAnimInfo info;
    assert_true(WebPAnimDecoderGetInfo(dec, &info));
    assert_int_equal(info.frame_count, (uint32_t)N);
    assert_int_equal(info.canvas_width, 192);
    assert_int_equal(info.canvas_height, 108);
    int got = 0, last_ts = 0;
    while (WebPAnimDecoderHasMoreFrames(dec)) {
        uint8_t *buf;
        int ts;
        assert_true(WebPAnimDecoderGetNext(dec, &buf, &ts));
        got++;
        last_ts = ts;
    }
    assert_int_equal(got, N);
    assert_int_equal(last_ts, (int)lround(N * 1000.0 / 10)); /* end of the last frame */
    WebPAnimDecoderDelete(dec);
    free(data);

    /* contact sheet: 4 x 3 thumbnails of a quarter size */
    snprintf(path, sizeof path, "%s/contact_sheet.png", dir);
    png_image img;
    memset(&img, 0, sizeof img);
    img.version = PNG_IMAGE_VERSION;
    assert_true(png_image_begin_read_from_file(&img, path));
    assert_int_equal(img.width, 4 * 48);
    assert_int_equal(img.height, 3 * 27);
    png_image_free(&img);

    /* a window outside the simulated time is refused */
    o.end = 20;
    assert_int_equal(anim_render(&g, &s.track, &o, NULL, &e), ANIM_ERR_ARG);
    assert_non_null(strstr(e.msg, "outside"));
    rm_rf(dir);
    free(dir);
    anim_synth_free(&s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_frame_count),
        cmocka_unit_test(test_angles),
        cmocka_unit_test(test_camera_pose),
        cmocka_unit_test(test_golden_render),
        cmocka_unit_test(test_crop_render),
        cmocka_unit_test(test_aa_filter),
        cmocka_unit_test(test_aa_fast_paths_exact),
        cmocka_unit_test(test_aa_scene_quality),
        cmocka_unit_test(test_aa_overlay_untouched),
        cmocka_unit_test(test_pipeline),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
