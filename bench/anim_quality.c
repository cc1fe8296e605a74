/*
** anim_quality.c -- picture quality and GL cost of the animation's
** anti-aliasing modes, measured against a heavily supersampled reference.
**
** The study's gear set as the animation renders it (1280x720 frame, the
** scene_bounds crop, the animation's flank resolution) at five poses, drawn
** with every mode (none, fxaa, msaa4) and as a reference: 4x multisampled at
** 4x the width and height, box-downsampled 4x4 (64 samples per pixel).
** Prints, per mode, RMS / PSNR (RGB, 0..255) against the reference over the
** whole gear region and over its edge pixels (3x3 luma range >= 16 in the
** reference), and the process CPU time of render + resolve + read-back per
** frame (median of 3 rounds of 40 frames, modes interleaved). One BENCH_JSON
** line on stderr for bench/run.py.
**
**   build/anim_quality [crops.png]
** writes the 1:1 crops (reference | msaa4 | fxaa | none, top; the same at 3x
** nearest-neighbour, bottom) when a path is given.
*/
#include <math.h>
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "aa.h"
#include "anim.h"
#include "gear.h"
#include "glr.h"
#include "scene.h"

#define NPOSE 5
#define SS 4 /* reference: SS x SS pixels per pixel, each 4x multisampled */

typedef struct mode {
    const char *name;
    int samples, fxaa;
} mode;

static const mode MODES[3] = {{"none", 1, 0}, {"fxaa", 1, 1}, {"msaa4", 4, 0}};
static aa_params PRM;

static double cpu_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static void pose(const gear_layout *L, int k, gear_angles *a)
{
    gear_angles_rigid(L, 0.37 * k + 0.11, 0.05 + 0.13 * k, a);
}

/* Renders the NPOSE poses into px[k] (w x h BGRA). Returns the CPU s per frame
** of `reps` extra renders (0 when reps is 0). */
static double render(const gear_layout *L, double face, const scene_camera *cam, int w, int h,
                     int samples, int fxaa, unsigned char **px, int reps)
{
    sl_err e = {0};
    glr_ctx *c = glr_create(GLR_BACKEND_AUTO, w, h, samples, &e);
    if (!c) { fprintf(stderr, "anim_quality: %s\n", e.msg); exit(1); }
    scene *s = scene_create(L, face, 2, &e);
    if (!s) { fprintf(stderr, "anim_quality: %s\n", e.msg); exit(1); }
    gear_angles a;
    unsigned char *tmp = malloc((size_t)w * h * 4);
    for (int k = 0; k < NPOSE; k++) {
        pose(L, k, &a);
        glr_begin(c);
        if (scene_draw(s, cam, &a, w, h, &e) != SCENE_OK ||
            glr_read(c, GLR_BGRA, fxaa ? tmp : px[k], (size_t)w * 4, &e) != GLR_OK) {
            fprintf(stderr, "anim_quality: %s\n", e.msg);
            exit(1);
        }
        if (fxaa) aa_fxaa(tmp, (size_t)w * 4, w, h, 1, px[k], (size_t)w * 4, &PRM);
    }
    double t = 0;
    if (reps > 0) {
        unsigned char *out = malloc((size_t)w * h * 4);
        double t0 = cpu_now();
        for (int i = 0; i < reps; i++) {
            pose(L, i % NPOSE, &a);
            glr_begin(c);
            scene_draw(s, cam, &a, w, h, &e);
            glr_read(c, GLR_BGRA, tmp, (size_t)w * 4, &e);
            if (fxaa) aa_fxaa(tmp, (size_t)w * 4, w, h, 1, out, (size_t)w * 4, &PRM);
        }
        t = (cpu_now() - t0) / reps;
        free(out);
    }
    free(tmp);
    scene_free(&s);
    glr_free(&c);
    return t;
}

static double luma(const unsigned char *p) { return 0.114 * p[0] + 0.587 * p[1] + 0.299 * p[2]; }

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double psnr(double rms) { return rms > 0 ? 20 * log10(255 / rms) : 99; }

/* Copies the cw x ch rectangle at (x, y) of img (w wide) into out at (ox, oy)
** (ow wide, RGB), magnified z times. */
static void paste(const unsigned char *img, int w, int x, int y, int cw, int ch, int z,
                  unsigned char *out, int ow, int ox, int oy)
{
    for (int j = 0; j < ch * z; j++)
        for (int i = 0; i < cw * z; i++) {
            const unsigned char *p = img + ((size_t)(y + j / z) * w + (x + i / z)) * 4;
            unsigned char *q = out + ((size_t)(oy + j) * ow + ox + i) * 3;
            q[0] = p[2]; q[1] = p[1]; q[2] = p[0];
        }
}

int main(int argc, char **argv)
{
    PRM = AA_DEFAULTS;
    if (getenv("AA_SUB")) PRM.sub_q = atof(getenv("AA_SUB")); /* tuning */
    if (getenv("AA_STEPS")) PRM.steps = atoi(getenv("AA_STEPS"));
    if (getenv("AA_MIN")) PRM.edge_min = atoi(getenv("AA_MIN"));
    if (getenv("AA_REL")) PRM.edge_rel = atof(getenv("AA_REL"));
    int reps = getenv("AA_REPS") ? atoi(getenv("AA_REPS")) : 40;
    anim_gears g;
    anim_gears_default(&g);
    gear_set_spec gs = {.zs = g.zs, .zp1 = g.zp1, .zp2 = g.zp2, .zr = g.zr,
                        .nplanets = g.nplanets, .m = g.module_m, .alpha = g.alpha_rad,
                        .thin = 0.04};
    gear_layout L;
    if (gear_layout_compute(&gs, &L, NULL) != GEAR_OK) return 1;
    const int W = 1280, H = 720;
    scene_camera cam, cc;
    scene_default_camera(&L, g.face_m, W, H, &cam);
    int box[4];
    if (scene_bounds(&L, g.face_m, &cam, W, H, box) != 0) return 1;
    scene_camera_crop(&cam, W, H, box, &cc);
    const int w = box[2], h = box[3];
    size_t np = (size_t)w * h;

    /* reference */
    unsigned char *big[NPOSE], *ref[NPOSE], *img[3][NPOSE];
    for (int k = 0; k < NPOSE; k++) big[k] = malloc(np * SS * SS * 4);
    render(&L, g.face_m, &cc, w * SS, h * SS, 4, 0, big, 0);
    for (int k = 0; k < NPOSE; k++) {
        ref[k] = malloc(np * 4);
        anim_box_down(big[k], w * SS, w * SS, h * SS, SS, ref[k], (size_t)w * 4);
        free(big[k]);
    }
    /* edge mask of the reference */
    unsigned char *edge = calloc(np, NPOSE);
    size_t nedge = 0;
    for (int k = 0; k < NPOSE; k++)
        for (int y = 1; y < h - 1; y++)
            for (int x = 1; x < w - 1; x++) {
                double lo = 1e9, hi = -1e9;
                for (int j = -1; j <= 1; j++)
                    for (int i = -1; i <= 1; i++) {
                        double l = luma(ref[k] + ((size_t)(y + j) * w + x + i) * 4);
                        lo = fmin(lo, l);
                        hi = fmax(hi, l);
                    }
                if (hi - lo >= 16) edge[k * np + (size_t)y * w + x] = 1, nedge++;
            }

    /* modes: pictures, then interleaved timing rounds */
    double cpu[3][3];
    for (int m = 0; m < 3; m++) {
        for (int k = 0; k < NPOSE; k++) img[m][k] = malloc(np * 4);
        render(&L, g.face_m, &cc, w, h, MODES[m].samples, MODES[m].fxaa, img[m], 0);
    }
    for (int r = 0; r < 3; r++)
        for (int m = 0; m < 3; m++) {
            unsigned char *tmp[NPOSE];
            for (int k = 0; k < NPOSE; k++) tmp[k] = malloc(np * 4);
            cpu[m][r] = render(&L, g.face_m, &cc, w, h, MODES[m].samples, MODES[m].fxaa, tmp,
                               reps);
            for (int k = 0; k < NPOSE; k++) free(tmp[k]);
        }
    printf("gear region %dx%d of a %dx%d frame, %d poses, reference %dx%d px x 4x MSAA "
           "per pixel; edge pixels %.1f %%\n", w, h, W, H, NPOSE, SS, SS,
           100.0 * nedge / ((double)np * NPOSE));
    printf("%-6s %8s %8s %10s %10s %14s\n", "mode", "RMS", "PSNR", "edge RMS", "edge PSNR",
           "CPU ms/frame");
    double res[3][3];
    for (int m = 0; m < 3; m++) {
        double sa = 0, se = 0;
        for (int k = 0; k < NPOSE; k++)
            for (size_t i = 0; i < np; i++)
                for (int c = 0; c < 3; c++) {
                    double d = (double)img[m][k][4 * i + c] - ref[k][4 * i + c];
                    sa += d * d;
                    if (edge[k * np + i]) se += d * d;
                }
        double rms = sqrt(sa / (3.0 * np * NPOSE)), erms = sqrt(se / (3.0 * nedge));
        qsort(cpu[m], 3, sizeof(double), cmp_d);
        res[m][0] = psnr(rms);
        res[m][1] = psnr(erms);
        res[m][2] = 1e3 * cpu[m][1];
        printf("%-6s %8.3f %8.2f %10.3f %10.2f %14.2f\n", MODES[m].name, rms, res[m][0], erms,
               res[m][1], res[m][2]);
    }
    fprintf(stderr, "BENCH_JSON {\"aa_psnr_none\": %.3f, \"aa_psnr_fxaa\": %.3f, "
            "\"aa_psnr_msaa4\": %.3f, \"aa_edge_psnr_none\": %.3f, \"aa_edge_psnr_fxaa\": %.3f, "
            "\"aa_edge_psnr_msaa4\": %.3f, \"aa_gl_cpu_ms_none\": %.3f, \"aa_gl_cpu_ms_fxaa\": "
            "%.3f, \"aa_gl_cpu_ms_msaa4\": %.3f}\n", res[0][0], res[1][0], res[2][0], res[0][1],
            res[1][1], res[2][1], res[0][2], res[1][2], res[2][2]);

    if (argc > 1) { /* crops: reference, msaa4, fxaa, none */
        const int cw = 200, ch = 150, z = 3, zw = cw / z, zh = ch / z;
        const int cx = w / 2 - cw / 2 - w / 6, cy = h / 2 - ch;
        const int zx = cx + 88, zy = cy + 40;
        const int gap = 4, ow = 4 * cw + 3 * gap, oh = 2 * ch + gap;
        unsigned char *out = malloc((size_t)ow * oh * 3);
        memset(out, 255, (size_t)ow * oh * 3);
        const unsigned char *src[4] = {ref[1], img[2][1], img[1][1], img[0][1]};
        for (int p = 0; p < 4; p++) {
            paste(src[p], w, cx, cy, cw, ch, 1, out, ow, p * (cw + gap), 0);
            paste(src[p], w, zx, zy, zw, zh, z, out, ow, p * (cw + gap), ch + gap);
        }
        png_image pi;
        memset(&pi, 0, sizeof pi);
        pi.version = PNG_IMAGE_VERSION;
        pi.width = ow;
        pi.height = oh;
        pi.format = PNG_FORMAT_RGB;
        if (!png_image_write_to_file(&pi, argv[1], 0, out, ow * 3, NULL)) {
            fprintf(stderr, "anim_quality: cannot write %s\n", argv[1]);
            return 1;
        }
        free(out);
    }
    for (int k = 0; k < NPOSE; k++) {
        free(ref[k]);
        for (int m = 0; m < 3; m++) free(img[m][k]);
    }
    free(edge);
    return 0;
}
