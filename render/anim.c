/*
** anim.c -- the animation pipeline: angles from speeds, GL frames, Cairo
** overlay, PNG frames, animated WebP and the contact sheet.
**
** Pipeline: a fixed pool of frame slots. The calling thread (GL context) takes a
** free slot, renders frame k into it and marks it RENDERED. GL renders only the
** rectangle the gear set can reach (scene_bounds, a third of a 1280x720 frame).
** Worker threads take rendered slots, compose the frame (the base layer --
** background plus the static overlay, drawn once -- with the GL crop pasted
** in and only the changing overlay text and cursor drawn), encode the PNG,
** copy a thumbnail into the contact sheet if k is one of its 12 frames, make
** the half-size WebP copy and mark it OVERLAID. The WebP thread takes slots
** strictly in frame order once OVERLAID, feeds WebPAnimEncoderAdd and frees
** the slot. One mutex and one condition variable guard all slot states; the
** first error wins and stops everybody.
**
** Encoding choices (measured on these frames, CPU time per 1280x720 frame):
** PNG as RGB (no alpha) with the NONE filter: the flat background makes every
** other filter both slower and larger (level 2: NONE 8.9 ms / 170 kB, SUB
** 10.9 ms / 203 kB; level 6: NONE 19.7 ms / 142 kB). Default level 6: the
** pipeline is bound by the GL stage, so on 2 cores level 6 costs ~5 % of the
** frame rate (39.5 -> 37 frames/s) for 18 % smaller frames. WebP
** lossy quality 80 at 640 px wide, method 0 (4.6 ms and 12.6 kB per frame;
** method 3: 11.4 ms, 9.9 kB): lossless 1280x720 frames of shaded gears cost
** ~0.5 MB each, while the 640 px lossy version is small enough to embed in the
** HTML report and still shows every tooth.
*/
#include "anim.h"

#include <cairo-ft.h>
#include <cairo.h>
#include <errno.h>
#include <pango/pangocairo.h>
#include <math.h>
#include <png.h>
#include <pthread.h>
#include <setjmp.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <webp/encode.h>
#include <webp/mux.h>

#include "aa.h"
#include "gear.h"
#include "glr.h"
#include "scene.h"
#include "video.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#define FONT_SANS "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf"
#define FONT_BOLD "/usr/share/fonts/truetype/dejavu/DejaVuSans-Bold.ttf"
#define SHEET_COLS 4
#define SHEET_ROWS 3
#define CHART_PTS 480
/* Segments per involute flank of the rendered outlines (plus one segment per
** tip half, fillet and root half arc): about 12 points per tooth, which at
** 720p (15 px per tooth) cannot be told from 30. */
#define ANIM_FLANK_RES 2

/* {====================================================================
** Defaults, time base, angles
** ===================================================================== */

void anim_opts_default(anim_opts *o)
{
    memset(o, 0, sizeof *o);
    o->fps = 30;
    o->width = 1280;
    o->height = 720;
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    o->threads = n > 0 ? (int)n : 1;
    o->png_level = 6;
    o->webp_quality = 80;
    o->webp_width = 640;
    o->write_frames = 1;
    o->outputs = ANIM_OUT_WEBP | ANIM_OUT_MP4;
    o->crf = VIDEO_DEFAULT_CRF;
    o->preset = VIDEO_DEFAULT_PRESET;
    o->encoder = VIDEO_DEFAULT_ENCODER;
    o->gif_max_mb = 8;
    o->gif_width = 640;
    o->gif_fps = 15;
    o->poster_t = NAN;
    o->title_s = 1.5;
    o->antialias = ANIM_AA_FXAA;
    o->msaa = 4;
}

int anim_gl_samples(const anim_opts *o)
{
    if (o->antialias != ANIM_AA_MSAA) return 1;
    return o->msaa > 1 ? o->msaa : 4;
}

const char *anim_aa_name(const anim_opts *o)
{
    if (o->antialias == ANIM_AA_FXAA) return "fxaa";
    if (o->antialias == ANIM_AA_NONE) return "none";
    return anim_gl_samples(o) == 2 ? "msaa2" : "msaa4";
}

void anim_gears_default(anim_gears *g)
{
    memset(g, 0, sizeof *g);
    g->zs = 54; g->zp1 = 21; g->zp2 = 19; g->zr = 108; g->nplanets = 3;
    g->module_m = 2e-3;
    g->alpha_rad = 20.0 * M_PI / 180.0;
    g->face_m = 0.03;
}

int anim_frame_count(double start, double end, double fps, double time_scale)
{
    if (!(fps > 0) || !(time_scale > 0) || !(end >= start) || !isfinite(end - start)) return 0;
    double n = floor((end - start) * fps / time_scale + 1e-9) + 1;
    if (n > 1e7) return 0;
    return (int)n;
}

anim_state anim_classify(double sun, double carrier, double slip, double torque,
                         double torque_eps)
{
    if (fabs(slip) <= fmax(0.5, 0.002 * fabs(sun))) return ANIM_HIGH;
    if (fabs(carrier) <= 0.01 * fabs(sun) + 0.1 && fabs(torque) <= torque_eps) return ANIM_LOW;
    return ANIM_SHIFTING;
}

const char *anim_state_name(anim_state s)
{
    return s == ANIM_LOW ? "LOW GEAR" : s == ANIM_HIGH ? "HIGH GEAR" : "SHIFTING";
}

size_t anim_find_seg(const double *t, size_t n, double x)
{
    if (x <= t[0]) return 0;
    if (x >= t[n - 1]) return n - 2;
    size_t lo = 0, hi = n - 1;
    while (hi - lo > 1) {
        size_t mid = (lo + hi) / 2;
        if (t[mid] <= x) lo = mid; else hi = mid;
    }
    return lo;
}

double anim_interp(const double *t, const double *v, size_t n, double x)
{
    if (!v) return 0;
    size_t i = anim_find_seg(t, n, x);
    double h = t[i + 1] - t[i];
    double u = h > 0 ? (x - t[i]) / h : 0;
    if (u < 0) u = 0;
    if (u > 1) u = 1;
    return v[i] + u * (v[i + 1] - v[i]);
}

/* Integral of the linear interpolant of v from t[0] to x. */
static double integral_to(const double *t, const double *v, size_t n, double x)
{
    double s = 0;
    if (x <= t[0]) return 0;
    if (x > t[n - 1]) x = t[n - 1];
    size_t i;
    for (i = 0; i + 1 < n && t[i + 1] <= x; i++) s += 0.5 * (v[i] + v[i + 1]) * (t[i + 1] - t[i]);
    if (i + 1 < n && x > t[i]) {
        double h = t[i + 1] - t[i], d = x - t[i];
        double slope = h > 0 ? (v[i + 1] - v[i]) / h : 0;
        s += v[i] * d + 0.5 * slope * d * d;
    }
    return s;
}

static int track_ok(const anim_track *tr)
{
    if (!tr || tr->n < 2 || !tr->t || !tr->sun || !tr->carrier) return 0;
    for (size_t i = 0; i + 1 < tr->n; i++)
        if (!(tr->t[i + 1] > tr->t[i])) return 0;
    return 1;
}

int anim_angles_at(const anim_gears *g, const anim_track *tr, double start, double t,
                   double spin, int rigid, double out[5])
{
    if (!track_ok(tr)) return -1;
    const double *v[5] = {tr->sun, tr->carrier, tr->ring, tr->planet1, tr->planet2};
    for (int k = 0; k < 5; k++)
        out[k] = v[k] ? spin * (integral_to(tr->t, v[k], tr->n, t) -
                                integral_to(tr->t, v[k], tr->n, start))
                      : 0;
    if (rigid || !tr->ring) out[2] = out[1] + (double)g->zs / g->zr * (out[0] - out[1]);
    if (rigid || !tr->planet1) out[3] = -(double)g->zs / g->zp1 * (out[0] - out[1]);
    if (rigid || !tr->planet2) out[4] = (double)g->zs / g->zp2 * (out[0] - out[1]);
    return 0;
}

/* Cumulative integrals at the track samples, for O(log n) angle look-ups. */
typedef struct cumul {
    double *c[5];
} cumul;

static void cumul_build(cumul *cu, const anim_track *tr)
{
    const double *v[5] = {tr->sun, tr->carrier, tr->ring, tr->planet1, tr->planet2};
    for (int k = 0; k < 5; k++) {
        cu->c[k] = NULL;
        if (!v[k]) continue;
        cu->c[k] = sl_malloc(tr->n * sizeof(double));
        cu->c[k][0] = 0;
        for (size_t i = 1; i < tr->n; i++)
            cu->c[k][i] = cu->c[k][i - 1] + 0.5 * (v[k][i] + v[k][i - 1]) * (tr->t[i] - tr->t[i - 1]);
    }
}

static double cumul_at(const cumul *cu, int k, const anim_track *tr, const double *v, double x)
{
    if (x <= tr->t[0]) return 0;
    if (x >= tr->t[tr->n - 1]) return cu->c[k][tr->n - 1];
    size_t i = anim_find_seg(tr->t, tr->n, x);
    double h = tr->t[i + 1] - tr->t[i], d = x - tr->t[i];
    return cu->c[k][i] + v[i] * d + 0.5 * (v[i + 1] - v[i]) / h * d * d;
}

static void cumul_free(cumul *cu)
{
    for (int k = 0; k < 5; k++) free(cu->c[k]);
}

/* }==================================================================== */

/* {====================================================================
** Synthetic motion
** ===================================================================== */

void anim_synth_upshift(anim_synth *s, const anim_gears *g, double t_end, double dt,
                        double t_shift, double shift_dur)
{
    size_t n = (size_t)floor(t_end / dt + 1e-9) + 1;
    if (n < 2) n = 2;
    s->buf = sl_calloc(n * 9, sizeof(double));
    double *t = s->buf, *sun = t + n, *p1 = sun + n, *p2 = p1 + n, *car = p2 + n, *ring = car + n,
           *slip = ring + n, *tq = slip + n;
    double ws = 628.0, kr = (double)g->zs / g->zr;
    for (size_t i = 0; i < n; i++) {
        double ti = i * dt, u = (ti - t_shift) / shift_dur;
        if (u < 0) u = 0;
        if (u > 1) u = 1;
        /* ring from ws*zs/zr (carrier held) to ws; carrier from Willis */
        double wr = ws * (kr + (1 - kr) * u);
        double wc = (g->zr * wr - g->zs * ws) / (g->zr - g->zs);
        t[i] = ti;
        sun[i] = ws;
        car[i] = wc;
        ring[i] = wr;
        p1[i] = -(double)g->zs / g->zp1 * (ws - wc);
        p2[i] = (double)g->zs / g->zp2 * (ws - wc);
        slip[i] = wr - wc;
        tq[i] = ti < t_shift ? 0.0 : u < 1 ? 150.0 : 100.0;
    }
    anim_track *tr = &s->track;
    memset(tr, 0, sizeof *tr);
    tr->n = n;
    tr->t = t; tr->sun = sun; tr->planet1 = p1; tr->planet2 = p2; tr->carrier = car;
    tr->ring = ring; tr->output = ring; tr->slip = slip; tr->clutch_torque = tq;
}

void anim_synth_free(anim_synth *s)
{
    if (!s) return;
    free(s->buf);
    s->buf = NULL;
    memset(&s->track, 0, sizeof s->track);
}

/* }==================================================================== */

/* {====================================================================
** PNG writing (libpng's setjmp stays inside this function)
** ===================================================================== */

/* Writes a BGRA (alpha ignored) image as RGB PNG to path atomically. */
static int write_png_bgra(const char *path, const unsigned char *px, int w, int h, size_t stride,
                          int level, size_t *bytes, sl_err *e)
{
    sl_atomic a;
    if (sl_atomic_open(&a, path, e) != 0) return ANIM_ERR_IO;
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    png_infop info = png ? png_create_info_struct(png) : NULL;
    png_bytep *rows = NULL;
    if (!png || !info) {
        png_destroy_write_struct(&png, info ? &info : NULL);
        sl_atomic_abort(&a);
        return sl_seterr(e, SL_ERR_UNAVAILABLE, "%s: libpng init failed", path), ANIM_ERR_ENC;
    }
    rows = sl_malloc((size_t)h * sizeof *rows);
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        free(rows);
        sl_atomic_abort(&a);
        return sl_seterr(e, SL_ERR_UNAVAILABLE, "%s: PNG encoding failed", path), ANIM_ERR_ENC;
    }
    png_init_io(png, a.fp);
    png_set_compression_level(png, level);
    png_set_filter(png, 0, PNG_FILTER_NONE);
    png_set_compression_buffer_size(png, 1 << 17);
    png_set_IHDR(png, info, (png_uint_32)w, (png_uint_32)h, 8, PNG_COLOR_TYPE_RGB,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    png_set_bgr(png);
    png_set_filler(png, 0, PNG_FILLER_AFTER);
    for (int y = 0; y < h; y++) rows[y] = (png_bytep)(px + (size_t)y * stride);
    png_write_image(png, rows);
    png_write_end(png, NULL);
    png_destroy_write_struct(&png, &info);
    free(rows);
    if (bytes) {
        fflush(a.fp);
        long pos = ftell(a.fp);
        *bytes = pos > 0 ? (size_t)pos : 0;
    }
    return sl_atomic_commit(&a, e) == 0 ? ANIM_OK : ANIM_ERR_IO;
}

/* }==================================================================== */

/* {====================================================================
** Overlay
** ===================================================================== */

/* Per-thread fonts (FreeType faces are not shared between threads). */
typedef struct fonts {
    FT_Library lib;
    FT_Face ft[2];
    cairo_font_face_t *face[2];
} fonts;

static void fonts_open(fonts *f)
{
    memset(f, 0, sizeof *f);
    if (FT_Init_FreeType(&f->lib) != 0) { f->lib = NULL; return; }
    const char *paths[2] = {FONT_SANS, FONT_BOLD};
    for (int i = 0; i < 2; i++) {
        if (FT_New_Face(f->lib, paths[i], 0, &f->ft[i]) == 0)
            f->face[i] = cairo_ft_font_face_create_for_ft_face(f->ft[i], 0);
    }
}

static void fonts_close(fonts *f)
{
    for (int i = 0; i < 2; i++) {
        if (f->face[i]) cairo_font_face_destroy(f->face[i]);
        /* cairo may hold the face until its caches drop it; the FT face is
        ** released after the cairo face (reference dropped above) */
    }
    for (int i = 0; i < 2; i++)
        if (f->ft[i]) FT_Done_Face(f->ft[i]);
    if (f->lib) FT_Done_FreeType(f->lib);
    memset(f, 0, sizeof *f);
}

static void use_font(cairo_t *cr, const fonts *f, int bold, double size)
{
    if (f->face[bold]) cairo_set_font_face(cr, f->face[bold]);
    else cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL,
                                bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, size);
}

/* Read-only data every overlay needs. */
typedef struct ovl_data {
    const anim_track *tr;
    double start, end, time_scale, spin_scale, fps, torque_eps;
    double chart_v[CHART_PTS], chart_min, chart_max;
} ovl_data;

static void panel(cairo_t *cr, double x, double y, double w, double h, double r)
{
    cairo_new_sub_path(cr);
    cairo_arc(cr, x + w - r, y + r, r, -M_PI / 2, 0);
    cairo_arc(cr, x + w - r, y + h - r, r, 0, M_PI / 2);
    cairo_arc(cr, x + r, y + h - r, r, M_PI / 2, M_PI);
    cairo_arc(cr, x + r, y + r, r, M_PI, 1.5 * M_PI);
    cairo_close_path(cr);
    cairo_set_source_rgba(cr, 0.05, 0.06, 0.08, 0.78);
    cairo_fill(cr);
}

static void text(cairo_t *cr, double x, double y, const char *s)
{
    cairo_move_to(cr, x, y);
    cairo_show_text(cr, s);
}

/* Overlay layers: the panels, labels, chart axes and curve never change
** (OVL_STATIC, drawn once into the base frame); the time, state, values and
** the chart cursor do (OVL_DYNAMIC, drawn on every frame over the static
** layer). Both layers come from this one routine so the layout stays in one
** place; drawing both in one call gives the same picture. */
enum { OVL_STATIC = 1, OVL_DYNAMIC = 2 };

/* Right edge of the overlay panels in pixels for an image of height h. */
static double ovl_extent(int h) { return (22 + 372 + 2) * h / 720.0; }

/* What one overlay frame shows at time t, shared by its panels. */
typedef struct ovl_now {
    double t, ws, wc, wr, wo, slip, tq;
    anim_state state;
    int st_, dy; /* draw the static / the dynamic layer */
} ovl_now;

/* The title panel: heading, time and the shift state. */
static void overlay_title(cairo_t *cr, const ovl_now *nw, const fonts *f)
{
    int st_ = nw->st_, dy = nw->dy;
    double t = nw->t;
    anim_state state = nw->state;
    double x0 = 22, y0 = 22, pw = 372;
    char buf[160];
    if (st_) {
        panel(cr, x0, y0, pw, 408, 10);
        cairo_set_source_rgb(cr, 0.85, 0.87, 0.92);
        use_font(cr, f, 1, 17);
        text(cr, x0 + 16, y0 + 30, "Double-pinion planetary upshift");
        use_font(cr, f, 0, 15);
        cairo_set_source_rgb(cr, 0.70, 0.73, 0.80);
        text(cr, x0 + 16, y0 + 52,
             "sun in \xe2\x80\xa2 ring out \xe2\x80\xa2 clutch ring\xe2\x86\x94" "carrier");
    }
    if (dy) {
        use_font(cr, f, 1, 30);
        cairo_set_source_rgb(cr, 1, 1, 1);
        snprintf(buf, sizeof buf, "t = %.3f s", t);
        text(cr, x0 + 16, y0 + 94, buf);
        static const double SC[3][3] = {{0.45, 0.70, 1.0}, {1.0, 0.62, 0.20}, {0.40, 0.90, 0.45}};
        cairo_set_source_rgb(cr, SC[state][0], SC[state][1], SC[state][2]);
        use_font(cr, f, 1, 24);
        text(cr, x0 + 16, y0 + 128, anim_state_name(state));
    }
}

/* The speeds, slip, torque, legends and scales under the title. */
static void overlay_values(cairo_t *cr, const ovl_now *nw, const ovl_data *d, const fonts *f)
{
    int st_ = nw->st_, dy = nw->dy;
    double x0 = 22, y0 = 22, ws = nw->ws, wc = nw->wc, wo = nw->wo, slip = nw->slip, tq = nw->tq;
    char buf[160];
    struct { const char *name; double v; float c[3]; } rows[] = {
        {"sun (input)", ws, {0.93f, 0.68f, 0.18f}},
        {"carrier", wc, {0.62f, 0.42f, 0.82f}},
        {"ring = output", wo, {0.62f, 0.64f, 0.68f}},
    };
    use_font(cr, f, 0, 16);
    double y = y0 + 162;
    for (int i = 0; i < 3; i++, y += 25) {
        if (st_) {
            cairo_set_source_rgb(cr, rows[i].c[0], rows[i].c[1], rows[i].c[2]);
            cairo_rectangle(cr, x0 + 16, y - 12, 12, 12);
            cairo_fill(cr);
            cairo_set_source_rgb(cr, 0.90, 0.91, 0.95);
            text(cr, x0 + 36, y, rows[i].name);
        }
        if (dy) {
            cairo_set_source_rgb(cr, 0.90, 0.91, 0.95);
            double v = fabs(rows[i].v) < 0.05 ? 0.0 : rows[i].v; /* no "-0.0" */
            snprintf(buf, sizeof buf, "%7.1f rad/s  %6.0f rpm", v, v * 30 / M_PI);
            text(cr, x0 + 160, y, buf);
        }
    }
    y += 6;
    cairo_set_source_rgb(cr, 0.90, 0.91, 0.95);
    if (dy) {
        snprintf(buf, sizeof buf, "clutch slip    %7.1f rad/s", slip);
        text(cr, x0 + 16, y, buf);
    }
    y += 25;
    if (dy) {
        snprintf(buf, sizeof buf, "clutch torque  %7.1f N\xc2\xb7m", tq);
        text(cr, x0 + 16, y, buf);
    }
    y += 25;
    if (st_) { /* planets legend, both scales */
        cairo_set_source_rgb(cr, 0.20, 0.45, 0.90);
        cairo_rectangle(cr, x0 + 16, y - 12, 12, 12);
        cairo_fill(cr);
        cairo_set_source_rgb(cr, 0.25, 0.75, 0.35);
        cairo_rectangle(cr, x0 + 32, y - 12, 12, 12);
        cairo_fill(cr);
        cairo_set_source_rgb(cr, 0.80, 0.82, 0.88);
        use_font(cr, f, 0, 14);
        text(cr, x0 + 52, y, "inner / outer planets (P1 / P2)");
    }
    y += 30;
    cairo_set_source_rgb(cr, 0.98, 0.85, 0.45);
    use_font(cr, f, 0, 14);
    if (st_) {
        snprintf(buf, sizeof buf, "time scale: %.3g simulated s per video s (\xc3\x97%.3g)",
                 d->time_scale, d->time_scale);
        text(cr, x0 + 16, y, buf);
        snprintf(buf, sizeof buf, "spin scale: \xc3\x97%.3g (shown angle / real angle)",
                 d->spin_scale);
        text(cr, x0 + 16, y + 21, buf);
    }
    y += 42;
    if (dy) {
        snprintf(buf, sizeof buf, "sun shown at %.2f rev per video s (real %.0f rev/s)",
                 ws * d->spin_scale / d->time_scale / (2 * M_PI), ws / (2 * M_PI));
        text(cr, x0 + 16, y, buf);
    }
}

/* The strip chart of the output speed, with the cursor at t. */
static void overlay_chart(cairo_t *cr, const ovl_now *nw, const ovl_data *d, const fonts *f)
{
    int st_ = nw->st_, dy = nw->dy;
    double t = nw->t, wo = nw->wo, x0 = 22, pw = 372;
    char buf[160];
    double cx = x0, cy = 720 - 22 - 230, cw = pw, ch = 230;
    double gx = cx + 56, gy = cy + 34, gw = cw - 72, gh = ch - 74;
    double lo = d->chart_min, hi = d->chart_max;
    if (st_) {
        panel(cr, cx, cy, cw, ch, 10);
        cairo_set_source_rgb(cr, 0.85, 0.87, 0.92);
        use_font(cr, f, 1, 14);
        text(cr, cx + 16, cy + 22, "output speed [rad/s]");
        cairo_set_line_width(cr, 1);
        cairo_set_source_rgb(cr, 0.35, 0.38, 0.45);
        cairo_rectangle(cr, gx + 0.5, gy + 0.5, gw, gh);
        cairo_stroke(cr);
        use_font(cr, f, 0, 12);
        cairo_set_source_rgb(cr, 0.70, 0.73, 0.80);
        for (int k = 0; k <= 2; k++) {
            double v = lo + (hi - lo) * k / 2, yy = gy + gh - gh * k / 2.0;
            snprintf(buf, sizeof buf, "%.0f", v);
            cairo_text_extents_t ex;
            cairo_text_extents(cr, buf, &ex);
            text(cr, gx - 6 - ex.x_advance, yy + 4, buf);
        }
        snprintf(buf, sizeof buf, "%.2f s", d->start);
        text(cr, gx, gy + gh + 16, buf);
        snprintf(buf, sizeof buf, "%.2f s", d->end);
        cairo_text_extents_t ex;
        cairo_text_extents(cr, buf, &ex);
        text(cr, gx + gw - ex.x_advance, gy + gh + 16, buf);
        cairo_set_source_rgb(cr, 0.62, 0.78, 1.0);
        cairo_set_line_width(cr, 2);
        for (int i = 0; i < CHART_PTS; i++) {
            double xx = gx + gw * i / (CHART_PTS - 1.0);
            double yy = gy + gh - gh * (d->chart_v[i] - lo) / (hi - lo);
            if (i == 0) cairo_move_to(cr, xx, yy); else cairo_line_to(cr, xx, yy);
        }
        cairo_stroke(cr);
    }
    if (dy) {
        double u = (t - d->start) / (d->end - d->start);
        double xc = gx + gw * (u < 0 ? 0 : u > 1 ? 1 : u);
        cairo_set_source_rgb(cr, 1.0, 0.45, 0.35);
        cairo_set_line_width(cr, 1.5);
        cairo_move_to(cr, xc, gy);
        cairo_line_to(cr, xc, gy + gh);
        cairo_stroke(cr);
        cairo_arc(cr, xc, gy + gh - gh * (wo - lo) / (hi - lo), 4, 0, 2 * M_PI);
        cairo_fill(cr);
    }
}

static void overlay_cr(cairo_t *cr, int h, double t, const ovl_data *d, const fonts *f,
                       int layers)
{
    cairo_font_options_t *fo = cairo_font_options_create();
    cairo_font_options_set_hint_style(fo, CAIRO_HINT_STYLE_NONE);
    cairo_font_options_set_hint_metrics(fo, CAIRO_HINT_METRICS_OFF);
    cairo_font_options_set_antialias(fo, CAIRO_ANTIALIAS_GRAY);
    cairo_set_font_options(cr, fo);
    cairo_font_options_destroy(fo);
    double S = h / 720.0; /* layout designed for 720 px */
    cairo_scale(cr, S, S);

    const anim_track *tr = d->tr;
    size_t n = tr->n;
    ovl_now v;
    v.t = t;
    v.st_ = layers & OVL_STATIC;
    v.dy = layers & OVL_DYNAMIC;
    v.ws = anim_interp(tr->t, tr->sun, n, t);
    v.wc = anim_interp(tr->t, tr->carrier, n, t);
    v.wr = tr->ring ? anim_interp(tr->t, tr->ring, n, t) : v.wc + (v.ws - v.wc) * 0.5;
    v.wo = tr->output ? anim_interp(tr->t, tr->output, n, t) : v.wr;
    v.slip = tr->slip ? anim_interp(tr->t, tr->slip, n, t) : v.wr - v.wc;
    v.tq = anim_interp(tr->t, tr->clutch_torque, n, t);
    v.state = anim_classify(v.ws, v.wc, v.slip, v.tq, d->torque_eps);
    overlay_title(cr, &v, f);
    overlay_values(cr, &v, d, f);
    overlay_chart(cr, &v, d, f);
}

/* Draws the overlay layers onto a BGRA (Cairo ARGB32) frame of w x h pixels. */
static void draw_overlay(unsigned char *px, int w, int h, double t, const ovl_data *d,
                         const fonts *f, int layers)
{
    cairo_surface_t *s = cairo_image_surface_create_for_data(px, CAIRO_FORMAT_ARGB32, w, h, w * 4);
    cairo_t *cr = cairo_create(s);
    overlay_cr(cr, h, t, d, f, layers);
    cairo_destroy(cr);
    cairo_surface_flush(s);
    cairo_surface_destroy(s);
}

/* }==================================================================== */

/* {====================================================================
** Pipeline
** ===================================================================== */

enum { SLOT_FREE, SLOT_RENDERED, SLOT_BUSY, SLOT_OVERLAID };

/* One frame in flight: the GL crop (box size), the composed full frame and
** its WebP-sized copy. */
typedef struct slot {
    int state, frame, fresh;
    int pending;           /* ordered consumers that still have to take this frame */
    unsigned char *crop, *px, *small;
} slot;

typedef struct pipe {
    pthread_mutex_t mu;
    pthread_cond_t cv;
    slot *slots;
    int nslots, nframes, next_webp, done_rendering;
    int failed;            /* 0, or the first failure\'s ANIM_ERR_* */
    sl_err err;
    /* shared read-only */
    int w, h;
    int box[4];            /* where the GL crop goes in the frame */
    int redraw_static;     /* the crop overlaps the overlay: redraw its static layer */
    int fxaa;              /* filter the crop (aa.h) as it is pasted */
    unsigned char *base;   /* background + static overlay layer, BGRA w x h */
    const anim_opts *o;
    const ovl_data *od;
    const anim_scene *sc;  /* a caller's scene (anim_render_scene), or NULL: the study's set */
    double *frame_t;
    char *frames_dir;
    int sheet_idx[SHEET_COLS * SHEET_ROWS];
    unsigned char *sheet; /* BGRA, (w/4*cols) x (h/4*rows) */
    int tw, th;
    /* WebP */
    WebPAnimEncoder *enc;
    int ww, wh, wf;        /* WebP size; wf: integer box-filter factor, 0 = rescale */
    /* MP4 and GIF (video.h) */
    video_mp4 *mp4;
    video_gif *gif;
    const unsigned char *title_px; /* title card frame, w x h BGRA, or NULL */
    int title_frames;
    int poster_idx;        /* frame written as poster.png, -1: none */
    int chapters;          /* chapter marks in the MP4 */
    /* ordered consumers: one thread each, frames in order */
    struct consumer *cons;
    int nconsumers;
    /* statistics (under mu) */
    double png_s, webp_s, mp4_s, gif_s;
    size_t png_bytes, poster_bytes;
} pipe_t;

/* Records the first failure of any thread: its ANIM_ERR_* and its message. */
static void pipe_fail(pipe_t *p, int rc, const sl_err *e)
{
    pthread_mutex_lock(&p->mu);
    if (!p->failed) {
        p->failed = rc;
        p->err = *e;
    }
    pthread_cond_broadcast(&p->cv);
    pthread_mutex_unlock(&p->mu);
}

/* Box-filters the w x h top-left part of a BGRA image (src_w pixels per row)
** by the integer factor f into dst (w/f x h/f, dst_stride bytes per row),
** rounding to nearest. f = 2 (the WebP copy of every frame) has its own loop
** that the compiler vectorises. */
void anim_box_down(const unsigned char *src, int src_w, int w, int h, int f,
                   unsigned char *dst, size_t dst_stride)
{
    int ow = w / f, oh = h / f;
    if (f == 2) {
        for (int y = 0; y < oh; y++) {
            const unsigned char *a = src + (size_t)(2 * y) * src_w * 4, *b = a + (size_t)src_w * 4;
            unsigned char *o = dst + (size_t)y * dst_stride;
            for (int x = 0; x < ow; x++)
                for (int c = 0; c < 4; c++) {
                    int k = 8 * x + c;
                    o[4 * x + c] = (unsigned char)((a[k] + a[k + 4] + b[k] + b[k + 4] + 2) >> 2);
                }
        }
        return;
    }
    unsigned *acc = sl_malloc((size_t)ow * 4 * sizeof(unsigned));
    for (int y = 0; y < oh; y++) {
        memset(acc, 0, (size_t)ow * 4 * sizeof(unsigned));
        for (int j = 0; j < f; j++) {
            const unsigned char *q = src + (size_t)(y * f + j) * src_w * 4;
            for (int x = 0; x < ow; x++)
                for (int i = 0; i < f; i++)
                    for (int c = 0; c < 4; c++) acc[4 * x + c] += q[4 * (x * f + i) + c];
        }
        unsigned char *o = dst + (size_t)y * dst_stride;
        unsigned ff = (unsigned)(f * f);
        for (int k = 0; k < 4 * ow; k++) o[k] = (unsigned char)((acc[k] + ff / 2) / ff);
    }
    free(acc);
}

static void thumb(pipe_t *p, const unsigned char *px, int tile)
{
    int f = p->w / p->tw;
    int ox = (tile % SHEET_COLS) * p->tw, oy = (tile / SHEET_COLS) * p->th;
    size_t sst = (size_t)p->tw * SHEET_COLS * 4;
    anim_box_down(px, p->w, p->tw * f, p->th * f, f, p->sheet + (size_t)oy * sst + (size_t)ox * 4,
             sst);
}

/* Copies rows y0..y1 (exclusive), columns x0..x1 of the base layer into px. */
static void restore(const pipe_t *p, unsigned char *px, int x0, int y0, int x1, int y1)
{
    if (x0 < 0) x0 = 0;
    if (y0 < 0) y0 = 0;
    if (x1 > p->w) x1 = p->w;
    if (y1 > p->h) y1 = p->h;
    for (int y = y0; y < y1 && x1 > x0; y++) {
        size_t off = ((size_t)y * p->w + (size_t)x0) * 4;
        memcpy(px + off, p->base + off, (size_t)(x1 - x0) * 4);
    }
}

/* Pastes the GL crop of slot s into its frame, through the anti-aliasing
** filter when the crop was rendered for it. */
static void paste_crop(const pipe_t *p, slot *s)
{
    const int *b = p->box;
    unsigned char *dst = s->px + ((size_t)b[1] * p->w + (size_t)b[0]) * 4;
    if (p->fxaa) {
        aa_fxaa(s->crop, (size_t)b[2] * 4, b[2], b[3], 1, dst, (size_t)p->w * 4, NULL);
        return;
    }
    for (int y = 0; y < b[3]; y++)
        memcpy(dst + (size_t)y * p->w * 4, s->crop + (size_t)y * b[2] * 4, (size_t)b[2] * 4);
}

/* The frame of slot s: base layer, the GL crop pasted in, the overlay. A
** slot's frame starts as a copy of the base (s->fresh == 0); afterwards only
** what a frame overwrites is restored: the overlay panels and the crop. */
static void compose(pipe_t *p, slot *s, const fonts *f)
{
    if (p->sc) { /* a caller's scene: base, crop, the dynamic layer anywhere */
        memcpy(s->px, p->base, (size_t)p->w * p->h * 4);
        paste_crop(p, s);
        cairo_surface_t *cs = cairo_image_surface_create_for_data(s->px, CAIRO_FORMAT_ARGB32,
                                                                  p->w, p->h, p->w * 4);
        cairo_t *cr = cairo_create(cs);
        p->sc->overlay(p->sc->ctx, cr, p->frame_t[s->frame], ANIM_LAYER_DYNAMIC);
        cairo_destroy(cr);
        cairo_surface_flush(cs);
        cairo_surface_destroy(cs);
        return;
    }
    if (!s->fresh || p->redraw_static) {
        memcpy(s->px, p->base, (size_t)p->w * p->h * 4);
        s->fresh = 1;
    } else {
        int e = (int)ceil(ovl_extent(p->h));
        restore(p, s->px, 0, 0, e, p->h);
    }
    paste_crop(p, s);
    draw_overlay(s->px, p->w, p->h, p->frame_t[s->frame], p->od, f,
                 OVL_DYNAMIC | (p->redraw_static ? OVL_STATIC : 0));
}

static void *png_worker(void *arg)
{
    pipe_t *p = arg;
    fonts f;
    fonts_open(&f);
    for (;;) {
        pthread_mutex_lock(&p->mu);
        int pick = -1;
        for (;;) {
            if (p->failed) break;
            int best = -1;
            for (int i = 0; i < p->nslots; i++)
                if (p->slots[i].state == SLOT_RENDERED &&
                    (best < 0 || p->slots[i].frame < p->slots[best].frame))
                    best = i;
            if (best >= 0) { pick = best; break; }
            if (p->done_rendering) break;
            pthread_cond_wait(&p->cv, &p->mu);
        }
        if (pick >= 0) p->slots[pick].state = SLOT_BUSY;
        pthread_mutex_unlock(&p->mu);
        if (pick < 0) break;
        slot *s = &p->slots[pick];
        double t0 = sl_wall_time();
        compose(p, s, &f);
        size_t bytes = 0;
        if (p->o->write_frames) {
            char name[64];
            snprintf(name, sizeof name, "frame_%04d.png", s->frame);
            char *path = sl_path_join(p->frames_dir, name);
            sl_err e = {0};
            int rc = write_png_bgra(path, s->px, p->w, p->h, (size_t)p->w * 4, p->o->png_level,
                                    &bytes, &e);
            free(path);
            if (rc != ANIM_OK) pipe_fail(p, rc, &e);
        }
        for (int k = 0; k < SHEET_COLS * SHEET_ROWS; k++)
            if (p->sheet_idx[k] == s->frame) thumb(p, s->px, k);
        if (p->wf > 1) anim_box_down(s->px, p->w, p->w, p->h, p->wf, s->small, (size_t)p->ww * 4);
        if (s->frame == p->poster_idx) {
            char *pp = sl_path_join(p->o->outdir, "poster.png");
            sl_err pe = {0};
            size_t pb = 0;
            if (write_png_bgra(pp, s->px, p->w, p->h, (size_t)p->w * 4, 6, &pb, &pe) != ANIM_OK)
                pipe_fail(p, ANIM_ERR_IO, &pe);
            free(pp);
            pthread_mutex_lock(&p->mu);
            p->poster_bytes = pb;
            pthread_mutex_unlock(&p->mu);
        }
        double dt = sl_wall_time() - t0;
        pthread_mutex_lock(&p->mu);
        p->png_s += dt;
        p->png_bytes += bytes;
        s->pending = p->nconsumers;
        s->state = p->nconsumers > 0 ? SLOT_OVERLAID : SLOT_FREE;
        pthread_cond_broadcast(&p->cv);
        pthread_mutex_unlock(&p->mu);
    }
    fonts_close(&f);
    return NULL;
}

/* Ordered consumers of composed frames: WebP, MP4, GIF. */
enum { CONS_WEBP, CONS_MP4, CONS_GIF };

typedef struct consumer {
    pipe_t *p;
    int kind, next;
    double busy_s;
    WebPConfig cfg;
} consumer;

/* Encodes slot s into the consumer's output. Runs without the lock. */
static int consume(consumer *c, slot *s, sl_err *e)
{
    pipe_t *p = c->p;
    if (c->kind == CONS_MP4)
        return video_mp4_add(p->mp4, s->px, (size_t)p->w * 4, e) == VIDEO_OK ? ANIM_OK
                                                                              : ANIM_ERR_ENC;
    if (c->kind == CONS_GIF)
        return video_gif_add(p->gif, s->px, (size_t)p->w * 4, e) == VIDEO_OK ? ANIM_OK
                                                                              : ANIM_ERR_ENC;
    WebPPicture pic;
    WebPPictureInit(&pic);
    pic.use_argb = 1;
    int ok;
    if (p->wf >= 1) {
        pic.width = p->ww;
        pic.height = p->wh;
        ok = WebPPictureImportBGRA(&pic, p->wf > 1 ? s->small : s->px, p->ww * 4);
    } else {
        pic.width = p->w;
        pic.height = p->h;
        ok = WebPPictureImportBGRA(&pic, s->px, p->w * 4);
        if (ok) ok = WebPPictureRescale(&pic, p->ww, p->wh);
    }
    int ts = (int)lround(s->frame * 1000.0 / p->o->fps);
    if (ok) ok = WebPAnimEncoderAdd(p->enc, &pic, ts, &c->cfg);
    WebPPictureFree(&pic);
    if (!ok)
        return sl_seterr(e, SL_ERR_UNAVAILABLE, "webp: encoding frame %d failed: %s", s->frame,
                         WebPAnimEncoderGetError(p->enc)), ANIM_ERR_ENC;
    return ANIM_OK;
}

static void *consumer_worker(void *arg)
{
    consumer *c = arg;
    pipe_t *p = c->p;
    if (c->kind == CONS_WEBP) {
        WebPConfigInit(&c->cfg);
        if (p->o->webp_quality < 0) {
            WebPConfigLosslessPreset(&c->cfg, 1);
        } else {
            c->cfg.quality = (float)p->o->webp_quality;
            c->cfg.method = 0; /* 2.5x faster than method 3, frames ~20 % larger */
        }
    }
    if (c->kind == CONS_MP4 && p->title_px) { /* the title card comes first */
        double t0 = sl_wall_time();
        for (int i = 0; i < p->title_frames; i++) {
            sl_err e = {0};
            /* a still: converted to yuv420p once */
            if ((i ? video_mp4_repeat(p->mp4, &e)
                   : video_mp4_add(p->mp4, p->title_px, (size_t)p->w * 4, &e)) != VIDEO_OK) {
                pipe_fail(p, ANIM_ERR_ENC, &e);
                break;
            }
        }
        c->busy_s += sl_wall_time() - t0;
    }
    for (;;) {
        pthread_mutex_lock(&p->mu);
        int pick = -1;
        for (;;) {
            if (p->failed || c->next >= p->nframes) break;
            for (int i = 0; i < p->nslots; i++)
                if (p->slots[i].state == SLOT_OVERLAID && p->slots[i].frame == c->next) pick = i;
            if (pick >= 0) break;
            pthread_cond_wait(&p->cv, &p->mu);
        }
        pthread_mutex_unlock(&p->mu);
        if (pick < 0) break;
        slot *s = &p->slots[pick];
        double t0 = sl_wall_time();
        sl_err e = {0};
        int rc = consume(c, s, &e);
        c->busy_s += sl_wall_time() - t0;
        if (rc != ANIM_OK) pipe_fail(p, rc, &e);
        pthread_mutex_lock(&p->mu);
        if (--s->pending == 0) s->state = SLOT_FREE;
        c->next++;
        pthread_cond_broadcast(&p->cv);
        pthread_mutex_unlock(&p->mu);
    }
    return NULL;
}

/* Everything needed to render frames on the GL thread. The GL context covers
** only `box`, the part of the frame the gear set can reach (about a third of a
** 1280x720 frame): clearing, multisample resolve and read-back scale with it. */
typedef struct renderer {
    glr_ctx *gl;
    scene *sc;
    scene_camera cam, crop_cam;
    int box[4];
    gear_layout L;
    cumul cu;
} renderer;

static int renderer_open(renderer *r, const anim_gears *g, const anim_track *tr, int w, int h,
                         int msaa, sl_err *e)
{
    memset(r, 0, sizeof *r);
    gear_set_spec gs = {.zs = g->zs, .zp1 = g->zp1, .zp2 = g->zp2, .zr = g->zr,
                        .nplanets = g->nplanets, .m = g->module_m, .alpha = g->alpha_rad,
                        .x_s = g->x_s, .x_p1 = g->x_p1, .x_p2 = g->x_p2, .x_r = g->x_r,
                        .thin = 0.04};
    if (gear_layout_compute(&gs, &r->L, e) != GEAR_OK) return ANIM_ERR_ARG;
    scene_default_camera(&r->L, g->face_m, w, h, &r->cam);
    if (scene_bounds(&r->L, g->face_m, &r->cam, w, h, r->box) != 0) {
        r->box[0] = r->box[1] = 0;
        r->box[2] = w;
        r->box[3] = h;
    }
    scene_camera_crop(&r->cam, w, h, r->box, &r->crop_cam);
    r->gl = glr_create(GLR_BACKEND_AUTO, r->box[2], r->box[3], msaa, e);
    if (!r->gl) return ANIM_ERR_GL;
    r->sc = scene_create(&r->L, g->face_m, ANIM_FLANK_RES, e);
    if (!r->sc) { glr_free(&r->gl); return ANIM_ERR_GL; }
    cumul_build(&r->cu, tr);
    return ANIM_OK;
}

static void renderer_close(renderer *r)
{
    scene_free(&r->sc);
    glr_free(&r->gl);
    cumul_free(&r->cu);
}

/* Poses the set for simulated time t and renders the crop into crop_px
** (box[2] x box[3] BGRA, top-down). */
static int render_frame(renderer *r, const anim_track *tr, double start, double t, double spin,
                        int rigid, unsigned char *crop_px, sl_err *e)
{
    const double *v[5] = {tr->sun, tr->carrier, tr->ring, tr->planet1, tr->planet2};
    double a[5];
    for (int k = 0; k < 5; k++)
        a[k] = v[k] ? spin * (cumul_at(&r->cu, k, tr, v[k], t) - cumul_at(&r->cu, k, tr, v[k], start))
                    : 0;
    gear_angles ga;
    if (rigid || !tr->ring || !tr->planet1 || !tr->planet2) {
        gear_angles_rigid(&r->L, a[0], a[1], &ga);
        if (!rigid && tr->ring) ga.ring = a[2];
        if (!rigid && tr->planet1) ga.p1_rel = a[3];
        if (!rigid && tr->planet2) ga.p2_rel = a[4];
    } else {
        ga.sun = a[0]; ga.carrier = a[1]; ga.ring = a[2]; ga.p1_rel = a[3]; ga.p2_rel = a[4];
    }
    glr_begin(r->gl);
    if (scene_draw(r->sc, &r->crop_cam, &ga, r->box[2], r->box[3], e) != SCENE_OK)
        return ANIM_ERR_GL;
    if (glr_read(r->gl, GLR_BGRA, crop_px, (size_t)r->box[2] * 4, e) != GLR_OK)
        return ANIM_ERR_GL;
    return ANIM_OK;
}

/* A w x h BGRA frame of the scene's background colour (the GL clear colour,
** byte-exact), opaque. */
static unsigned char *bg_frame(int w, int h)
{
    unsigned char *b = sl_malloc((size_t)w * h * 4);
    for (size_t i = 0; i < (size_t)w * h; i++) {
        b[4 * i] = SCENE_BG_B;
        b[4 * i + 1] = SCENE_BG_G;
        b[4 * i + 2] = SCENE_BG_R;
        b[4 * i + 3] = 255;
    }
    return b;
}

/* Background (the GL clear colour, byte-exact) and the static overlay layer. */
static unsigned char *make_base(int w, int h, const ovl_data *od)
{
    unsigned char *b = bg_frame(w, h);
    fonts f;
    fonts_open(&f);
    draw_overlay(b, w, h, od->start, od, &f, OVL_STATIC);
    fonts_close(&f);
    return b;
}

/* Validates and resolves the automatic choices. */
static int resolve_opts(const anim_gears *g, const anim_track *tr, const anim_opts *o,
                        double *start, double *end, double *ts, double *spin, sl_err *e)
{
    if (!g || !o || !o->outdir)
        return sl_seterr(e, SL_EXIT_INPUT, "animation: missing gears, options or outdir"),
               ANIM_ERR_ARG;
    if (!track_ok(tr))
        return sl_seterr(e, SL_EXIT_INPUT, "animation: the track needs >= 2 samples at "
                         "increasing times with sun and carrier speeds"), ANIM_ERR_ARG;
    if (o->width < 64 || o->height < 36 || o->width > 7680 || o->height > 4320 ||
        o->width % 2 || o->height % 2)
        return sl_seterr(e, SL_EXIT_INPUT, "animation: size %dx%d must be even in "
                         "64x36..7680x4320", o->width, o->height), ANIM_ERR_ARG;
    if (!(o->fps > 0 && o->fps <= 240))
        return sl_seterr(e, SL_EXIT_INPUT, "animation.fps = %g: must be in (0, 240]", o->fps),
               ANIM_ERR_ARG;
    *start = o->start;
    *end = o->end;
    if (!(*end > *start)) {
        *start = tr->t[0];
        *end = tr->t[tr->n - 1];
    }
    if (*start < tr->t[0] || *end > tr->t[tr->n - 1] + 1e-9)
        return sl_seterr(e, SL_EXIT_INPUT, "animation window [%g, %g] s lies outside the "
                         "simulated time [%g, %g] s", *start, *end, tr->t[0], tr->t[tr->n - 1]),
               ANIM_ERR_ARG;
    *ts = o->time_scale > 0 ? o->time_scale : (*end - *start) / 10.0;
    double dt = *ts / o->fps;
    if (o->spin_scale > 0) {
        *spin = o->spin_scale;
    } else {
        /* fastest tooth motion over the window: at most 1/4 pitch per frame */
        double lim = INFINITY;
        for (size_t i = 0; i < tr->n; i++) {
            if (tr->t[i] < *start - 1e-9 || tr->t[i] > *end + 1e-9) continue;
            double ws = tr->sun[i], wc = tr->carrier[i];
            double wr = tr->ring ? tr->ring[i] : wc + (ws - wc) * g->zs / g->zr;
            double p1 = tr->planet1 ? tr->planet1[i] : -(double)g->zs / g->zp1 * (ws - wc);
            double p2 = tr->planet2 ? tr->planet2[i] : (double)g->zs / g->zp2 * (ws - wc);
            double sp[4] = {fabs(ws), fmax(fabs(p1), fabs(p1 + wc)),
                            fmax(fabs(p2), fabs(p2 + wc)), fabs(wr)};
            int z[4] = {g->zs, g->zp1, g->zp2, g->zr};
            for (int k = 0; k < 4; k++)
                if (sp[k] > 0) lim = fmin(lim, 0.25 * 2 * M_PI / z[k] / (sp[k] * dt));
        }
        if (!isfinite(lim)) lim = 1;
        double p10 = pow(10, floor(log10(lim))), m = lim / p10;
        *spin = (m >= 5 ? 5 : m >= 2 ? 2 : 1) * p10;
    }
    int n = anim_frame_count(*start, *end, o->fps, *ts);
    if (n < 1 || n > 100000)
        return sl_seterr(e, SL_EXIT_INPUT, "animation: %d frames for window [%g, %g] s, fps %g, "
                         "time_scale %g (allowed 1..100000)", n, *start, *end, o->fps, *ts),
               ANIM_ERR_ARG;
    return ANIM_OK;
}

static void ovl_build(ovl_data *od, const anim_track *tr, double start, double end, double ts,
                      double spin, double fps)
{
    memset(od, 0, sizeof *od);
    od->tr = tr;
    od->start = start;
    od->end = end;
    od->time_scale = ts;
    od->spin_scale = spin;
    od->fps = fps;
    const double *out = tr->output ? tr->output : tr->ring ? tr->ring : tr->sun;
    double lo = INFINITY, hi = -INFINITY;
    for (int i = 0; i < CHART_PTS; i++) {
        double t = start + (end - start) * i / (CHART_PTS - 1.0);
        od->chart_v[i] = anim_interp(tr->t, out, tr->n, t);
        lo = fmin(lo, od->chart_v[i]);
        hi = fmax(hi, od->chart_v[i]);
    }
    double pad = 0.08 * (hi - lo) + 1e-9 + 0.02 * fabs(hi);
    od->chart_min = lo - pad;
    od->chart_max = hi + pad;
    double tmax = 0;
    if (tr->clutch_torque)
        for (size_t i = 0; i < tr->n; i++) tmax = fmax(tmax, fabs(tr->clutch_torque[i]));
    od->torque_eps = fmax(1e-3 * tmax, 1e-6);
}

/* The title card: background, the heading (report title), the subtitle
** (scenario hash) and what the video shows, drawn with Pango so any UTF-8
** title wraps and shapes; sizes follow the frame height like the overlay. */
static unsigned char *make_title(int w, int h, const anim_opts *o, double start, double end,
                                 double ts, double spin)
{
    unsigned char *b = bg_frame(w, h);
    cairo_surface_t *sf = cairo_image_surface_create_for_data(b, CAIRO_FORMAT_ARGB32, w, h, w * 4);
    cairo_t *cr = cairo_create(sf);
    double S = h / 720.0;
    PangoLayout *lay = pango_cairo_create_layout(cr);
    cairo_font_options_t *fo = cairo_font_options_create();
    cairo_font_options_set_hint_style(fo, CAIRO_HINT_STYLE_NONE);
    cairo_font_options_set_hint_metrics(fo, CAIRO_HINT_METRICS_OFF);
    cairo_font_options_set_antialias(fo, CAIRO_ANTIALIAS_GRAY);
    pango_cairo_context_set_font_options(pango_layout_get_context(lay), fo);
    cairo_font_options_destroy(fo);
    pango_layout_set_width(lay, (int)(0.8 * w * PANGO_SCALE));
    pango_layout_set_alignment(lay, PANGO_ALIGN_CENTER);
    pango_layout_set_wrap(lay, PANGO_WRAP_WORD_CHAR);
    char line[512];
    struct { const char *text; const char *font; double pt; double rgb[3]; } rows[3];
    if (ts > 0 && ts < 1 - 1e-12) /* the study's case: slow motion */
        snprintf(line, sizeof line, "%.4g\xe2\x80\x93%.4g s simulated, slowed \xc3\x97%.3g, "
                 "rotation scaled \xc3\x97%.3g", start, end, 1 / ts, spin);
    else if (ts > 1 + 1e-12)
        snprintf(line, sizeof line, "%.4g\xe2\x80\x93%.4g s simulated, sped up \xc3\x97%.3g, "
                 "rotation scaled \xc3\x97%.3g", start, end, ts, spin);
    else
        snprintf(line, sizeof line, "%.4g\xe2\x80\x93%.4g s simulated, in real time, rotation "
                 "scaled \xc3\x97%.3g", start, end, spin);
    rows[0].text = o->title && *o->title ? o->title : "shiftlab";
    rows[0].font = "DejaVu Sans Bold";
    rows[0].pt = 40;
    rows[1].text = o->subtitle ? o->subtitle : "";
    rows[1].font = "DejaVu Sans Mono";
    rows[1].pt = 18;
    rows[2].text = line;
    rows[2].font = "DejaVu Sans";
    rows[2].pt = 20;
    double col[3][3] = {{0.92, 0.93, 0.97}, {0.70, 0.73, 0.80}, {0.98, 0.85, 0.45}};
    double y = 0.30 * h;
    for (int i = 0; i < 3; i++) {
        PangoFontDescription *fd = pango_font_description_from_string(rows[i].font);
        pango_font_description_set_absolute_size(fd, rows[i].pt * S * PANGO_SCALE);
        pango_layout_set_font_description(lay, fd);
        pango_font_description_free(fd);
        pango_layout_set_text(lay, rows[i].text, -1);
        int lw, lh;
        pango_layout_get_pixel_size(lay, &lw, &lh);
        cairo_set_source_rgb(cr, col[i][0], col[i][1], col[i][2]);
        cairo_move_to(cr, 0.1 * w, y);
        pango_cairo_show_layout(cr, lay);
        y += lh + 28 * S;
    }
    g_object_unref(lay);
    cairo_destroy(cr);
    cairo_surface_flush(sf);
    cairo_surface_destroy(sf);
    return b;
}

/* Opens the encoders `outputs` asks for (MP4 first, so a missing H.264
** encoder fails before any frame is rendered) and the consumers. */
static int outputs_open(pipe_t *p, const anim_opts *o, double start, double end, double ts,
                        double spin, sl_err *e)
{
    int w = p->w, h = p->h, N = p->nframes;
    p->cons = sl_calloc(3, sizeof(consumer));
    if (o->outputs & ANIM_OUT_MP4) {
        p->title_frames = o->title_s > 0 ? (int)lround(o->title_s * o->fps) : 0;
        double title_v = p->title_frames / o->fps;
        video_chapter *ch = sl_calloc((size_t)o->nshifts + 1, sizeof *ch);
        int nch = 0;
        for (int i = 0; i < o->nshifts; i++) {
            double t = o->shifts[i].start_s;
            if (!(t >= start - 1e-9 && t <= end + 1e-9)) continue;
            double at = title_v + (t - start) / ts;
            if (nch == 0 && at > 0.5 / o->fps) {
                /* players read MP4 chapters as consecutive spans from 0: the
                ** title card and the lead-in before the first shift get one */
                ch[nch].start_s = 0;
                snprintf(ch[nch].title, sizeof ch[nch].title, "start");
                nch++;
            }
            ch[nch].start_s = at;
            snprintf(ch[nch].title, sizeof ch[nch].title, "%s\xe2\x86\x92%s", o->shifts[i].from,
                     o->shifts[i].to);
            nch++;
        }
        char comment[256];
        snprintf(comment, sizeof comment, "%s; %.4g-%.4g s simulated at %.4g simulated s per "
                 "video s, rotation x%.3g", o->subtitle ? o->subtitle : "shiftlab", start, end,
                 ts, spin);
        video_mp4_opts vo = {.width = w, .height = h, .fps = o->fps, .crf = o->crf,
                             .preset = o->preset, .encoder = o->encoder, .chapters = ch,
                             .nchapters = nch, .duration_s = (p->title_frames + N) / o->fps,
                             .title = o->title, .comment = comment,
                             .threads = 1 /* the pipeline gives the parallelism */};
        char *path = sl_path_join(o->outdir, "gearset.mp4");
        p->mp4 = video_mp4_open(path, &vo, e);
        free(path);
        free(ch);
        if (!p->mp4) return ANIM_ERR_ENC;
        p->chapters = nch; /* shifts (+ the lead-in chapter) */
        if (p->title_frames > 0) p->title_px = make_title(w, h, o, start, end, ts, spin);
        p->cons[p->nconsumers++] = (consumer){.p = p, .kind = CONS_MP4};
    }
    if (o->outputs & ANIM_OUT_GIF) {
        video_gif_opts go = {.src_w = w, .src_h = h, .src_fps = o->fps, .width = o->gif_width,
                             .fps = o->gif_fps,
                             .max_bytes = (size_t)(o->gif_max_mb * 1048576.0)};
        p->gif = video_gif_open(&go, e);
        if (!p->gif) return ANIM_ERR_ENC;
        p->cons[p->nconsumers++] = (consumer){.p = p, .kind = CONS_GIF};
    }
    if (o->outputs & ANIM_OUT_WEBP) {
        WebPAnimEncoderOptions eo;
        WebPAnimEncoderOptionsInit(&eo);
        eo.anim_params.loop_count = 0;
        eo.anim_params.bgcolor =
            0xff000000u | (SCENE_BG_R << 16) | (SCENE_BG_G << 8) | SCENE_BG_B;
        p->enc = WebPAnimEncoderNew(p->ww, p->wh, &eo);
        if (!p->enc)
            return sl_seterr(e, SL_ERR_UNAVAILABLE, "webp: WebPAnimEncoderNew failed"),
                   ANIM_ERR_ENC;
        p->cons[p->nconsumers++] = (consumer){.p = p, .kind = CONS_WEBP};
    }
    return ANIM_OK;
}

/* Finishes every output of a pipeline that did not fail: WebP, MP4, GIF,
** contact sheet; fills the byte counts in st. */
static int outputs_finish(pipe_t *p, const anim_opts *o, anim_stats *st, sl_err *e)
{
    int N = p->nframes;
    if (p->enc) {
        WebPData wd;
        WebPDataInit(&wd);
        int ts_end = (int)lround(N * 1000.0 / o->fps);
        int rc = ANIM_OK;
        if (!WebPAnimEncoderAdd(p->enc, NULL, ts_end, NULL) ||
            !WebPAnimEncoderAssemble(p->enc, &wd)) {
            rc = ANIM_ERR_ENC;
            sl_seterr(e, SL_ERR_UNAVAILABLE, "webp: assembling the animation failed: %s",
                      WebPAnimEncoderGetError(p->enc));
        } else {
            char *path = sl_path_join(o->outdir, "gearset.webp");
            if (sl_write_file_atomic(path, wd.bytes, wd.size, e) != 0) rc = ANIM_ERR_IO;
            st->webp_bytes = wd.size;
            free(path);
        }
        WebPDataClear(&wd);
        if (rc != ANIM_OK) return rc;
    }
    if (p->mp4) {
        double t0 = sl_wall_time();
        int rc = video_mp4_close(&p->mp4, &st->mp4_bytes, e);
        st->mp4_s += sl_wall_time() - t0;
        if (rc != VIDEO_OK) return ANIM_ERR_ENC;
        st->mp4_frames = p->title_frames + N;
        st->title_frames = p->title_frames;
        st->title_s = p->title_frames / o->fps;
        st->chapters = p->chapters;
    }
    if (p->gif) {
        double t0 = sl_wall_time();
        video_gif_result gr;
        char *path = sl_path_join(o->outdir, "gearset.gif");
        int rc = video_gif_close(&p->gif, path, &gr, e);
        free(path);
        st->gif_s += sl_wall_time() - t0;
        if (rc != VIDEO_OK) return ANIM_ERR_ENC;
        st->gif_bytes = gr.bytes;
        st->gif_width = gr.width;
        st->gif_height = gr.height;
        st->gif_fps = gr.fps;
        snprintf(st->gif_choice, sizeof st->gif_choice, "%s", gr.choice);
    }
    char *path = sl_path_join(o->outdir, "contact_sheet.png");
    int rc = write_png_bgra(path, p->sheet, p->tw * SHEET_COLS, p->th * SHEET_ROWS,
                            (size_t)p->tw * SHEET_COLS * 4, 6, &st->sheet_bytes, e);
    free(path);
    return rc;
}

/* The GL thread's loop: takes a free slot, renders frame k into it, hands it
** to the workers. Returns the GL time. */
static double render_loop(pipe_t *p, renderer *r, const anim_track *tr, double start,
                          double spin, double wall0)
{
    const anim_opts *o = p->o;
    double render_s = 0, last_report = wall0;
    int N = p->nframes;
    for (int k = 0; k < N; k++) {
        pthread_mutex_lock(&p->mu);
        int pick = -1;
        while (!p->failed) {
            for (int i = 0; i < p->nslots && pick < 0; i++)
                if (p->slots[i].state == SLOT_FREE) pick = i;
            if (pick >= 0) break;
            pthread_cond_wait(&p->cv, &p->mu);
        }
        pthread_mutex_unlock(&p->mu);
        if (pick < 0) break;
        double t0 = sl_wall_time();
        sl_err le = {0};
        int frc = p->sc ? p->sc->render(p->sc->ctx, p->frame_t[k], p->slots[pick].crop, &le)
                        : render_frame(r, tr, start, p->frame_t[k], spin, o->rigid_pose,
                                       p->slots[pick].crop, &le);
        if (frc != ANIM_OK) {
            pipe_fail(p, frc, &le);
            break;
        }
        double t1 = sl_wall_time();
        render_s += t1 - t0;
        pthread_mutex_lock(&p->mu);
        p->slots[pick].frame = k;
        p->slots[pick].state = SLOT_RENDERED;
        pthread_cond_broadcast(&p->cv);
        pthread_mutex_unlock(&p->mu);
        if (!o->quiet && (t1 - last_report > 0.5 || k == N - 1)) {
            fprintf(stderr, "\ranimation: frame %d/%d (%.1f frames/s)", k + 1, N,
                    (k + 1) / (t1 - wall0));
            last_report = t1;
        }
    }
    pthread_mutex_lock(&p->mu);
    p->done_rendering = 1;
    pthread_cond_broadcast(&p->cv);
    pthread_mutex_unlock(&p->mu);
    return render_s;
}

static void pipe_free(pipe_t *p)
{
    if (p->enc) WebPAnimEncoderDelete(p->enc);
    video_mp4_abort(&p->mp4);
    video_gif_abort(&p->gif);
    for (int i = 0; i < p->nslots; i++) {
        free(p->slots[i].crop);
        free(p->slots[i].px);
        free(p->slots[i].small);
    }
    free(p->slots);
    free(p->cons);
    free(p->sheet);
    free(p->base);
    free((void *)p->title_px);
    free(p->frame_t);
    free(p->frames_dir);
    free((void *)p->od);
}

/* Background and the static layer of a caller's scene. */
static unsigned char *make_base_scene(int w, int h, const anim_scene *sc)
{
    unsigned char *b = bg_frame(w, h);
    cairo_surface_t *cs = cairo_image_surface_create_for_data(b, CAIRO_FORMAT_ARGB32, w, h, w * 4);
    cairo_t *cr = cairo_create(cs);
    sc->overlay(sc->ctx, cr, NAN, ANIM_LAYER_STATIC);
    cairo_destroy(cr);
    cairo_surface_flush(cs);
    cairo_surface_destroy(cs);
    return b;
}

static int run_pipeline(const anim_gears *g, const anim_track *tr, const anim_scene *sc,
                        const anim_opts *o, double start, double end, double ts, double spin,
                        double wall0, double cpu0, anim_stats *st, sl_err *e);

int anim_render(const anim_gears *g, const anim_track *tr, const anim_opts *o, anim_stats *st,
                sl_err *e)
{
    double wall0 = sl_wall_time(), cpu0 = sl_cpu_time();
    double start, end, ts, spin;
    int rc = resolve_opts(g, tr, o, &start, &end, &ts, &spin, e);
    if (rc != ANIM_OK) return rc;
    return run_pipeline(g, tr, NULL, o, start, end, ts, spin, wall0, cpu0, st, e);
}

int anim_render_scene(const anim_scene *sc, const anim_opts *o, anim_stats *st, sl_err *e)
{
    double wall0 = sl_wall_time(), cpu0 = sl_cpu_time();
    if (!sc || !sc->render || !sc->overlay || !o || !o->outdir)
        return sl_seterr(e, SL_EXIT_INPUT, "animation: missing scene, options or outdir"),
               ANIM_ERR_ARG;
    if (o->width < 64 || o->height < 36 || o->width > 7680 || o->height > 4320 ||
        o->width % 2 || o->height % 2)
        return sl_seterr(e, SL_EXIT_INPUT, "animation: size %dx%d must be even in "
                         "64x36..7680x4320", o->width, o->height), ANIM_ERR_ARG;
    if (!(o->fps > 0 && o->fps <= 240) || !(o->end > o->start) || !(o->time_scale > 0) ||
        !(o->spin_scale > 0))
        return sl_seterr(e, SL_EXIT_INPUT, "animation: a scene needs fps in (0, 240], start < "
                         "end, time_scale > 0 and spin_scale > 0"), ANIM_ERR_ARG;
    const int *b = sc->box;
    if (b[0] < 0 || b[1] < 0 || b[2] < 1 || b[3] < 1 || b[0] + b[2] > o->width ||
        b[1] + b[3] > o->height)
        return sl_seterr(e, SL_EXIT_INPUT, "animation: scene box outside the frame"),
               ANIM_ERR_ARG;
    int n = anim_frame_count(o->start, o->end, o->fps, o->time_scale);
    if (n < 1 || n > 100000)
        return sl_seterr(e, SL_EXIT_INPUT, "animation: %d frames for window [%g, %g] s, fps %g, "
                         "time_scale %g (allowed 1..100000)", n, o->start, o->end, o->fps,
                         o->time_scale), ANIM_ERR_ARG;
    return run_pipeline(NULL, NULL, sc, o, o->start, o->end, o->time_scale, o->spin_scale, wall0,
                        cpu0, st, e);
}

/* The pipeline of anim_render (the study's set g, tr) and anim_render_scene
** (sc; g and tr NULL), from resolved window and scales. */
static int run_pipeline(const anim_gears *g, const anim_track *tr, const anim_scene *sc,
                        const anim_opts *o, double start, double end, double ts, double spin,
                        double wall0, double cpu0, anim_stats *st, sl_err *e)
{
    int rc;
    int N = anim_frame_count(start, end, o->fps, ts), w = o->width, h = o->height;
    anim_stats sts;
    memset(&sts, 0, sizeof sts);

    pipe_t p;
    memset(&p, 0, sizeof p);
    p.w = w;
    p.h = h;
    p.o = o;
    p.nframes = N;
    p.poster_idx = -1;
    if (isfinite(o->poster_t) && o->poster_t >= start - 1e-9 && o->poster_t <= end + 1e-9)
        p.poster_idx = (int)lround((o->poster_t - start) * o->fps / ts);
    if (p.poster_idx >= N) p.poster_idx = N - 1;
    p.frames_dir = sl_path_join(o->outdir, "frames");
    if (o->write_frames && sl_mkdirs(p.frames_dir, e) != 0) {
        free(p.frames_dir);
        return ANIM_ERR_IO;
    }
    if (sl_mkdirs(o->outdir, e) != 0) {
        free(p.frames_dir);
        return ANIM_ERR_IO;
    }
    p.ww = o->webp_width > 0 && o->webp_width < w ? o->webp_width : w;
    p.wh = (int)lround((double)h * p.ww / w);
    p.wf = w % p.ww == 0 && p.wh * (w / p.ww) == h ? w / p.ww : 0;
    if (!(o->outputs & ANIM_OUT_WEBP)) p.wf = 1; /* no WebP: no half-size copy of each frame */
    rc = outputs_open(&p, o, start, end, ts, spin, e);
    if (rc != ANIM_OK) {
        pipe_free(&p);
        return rc;
    }

    renderer r;
    memset(&r, 0, sizeof r);
    p.sc = sc;
    p.fxaa = o->antialias == ANIM_AA_FXAA;
    if (sc) {
        memcpy(p.box, sc->box, sizeof p.box);
        p.base = make_base_scene(w, h, sc);
    } else {
        rc = renderer_open(&r, g, tr, w, h, anim_gl_samples(o), e);
        if (rc != ANIM_OK) {
            pipe_free(&p);
            return rc;
        }
        memcpy(p.box, r.box, sizeof p.box);
        ovl_data *od = sl_malloc(sizeof *od);
        ovl_build(od, tr, start, end, ts, spin, o->fps);
        p.od = od;
        p.base = make_base(w, h, od);
        p.redraw_static = p.box[0] < ovl_extent(h);
    }
    p.frame_t = sl_malloc((size_t)N * sizeof(double));
    for (int k = 0; k < N; k++) p.frame_t[k] = start + k * ts / o->fps;
    for (int k = 0; k < SHEET_COLS * SHEET_ROWS; k++)
        p.sheet_idx[k] = (int)lround((double)k * (N - 1) / (SHEET_COLS * SHEET_ROWS - 1));
    p.tw = w / 4;
    p.th = h / 4;
    p.sheet = sl_calloc((size_t)p.tw * SHEET_COLS * p.th * SHEET_ROWS, 4);
    int nthreads = o->threads > 0 ? o->threads : 1;
    p.nslots = nthreads + 3;
    p.slots = sl_calloc((size_t)p.nslots, sizeof(slot));
    for (int i = 0; i < p.nslots; i++) {
        p.slots[i].crop = sl_malloc((size_t)p.box[2] * p.box[3] * 4);
        p.slots[i].px = sl_malloc((size_t)w * h * 4);
        if (p.wf > 1) p.slots[i].small = sl_malloc((size_t)p.ww * p.wh * 4);
    }
    pthread_mutex_init(&p.mu, NULL);
    pthread_cond_init(&p.cv, NULL);
    pthread_t *tids = sl_calloc((size_t)nthreads + 3, sizeof(pthread_t));
    int started = 0, cons_started = 0;
    for (int i = 0; i < nthreads; i++)
        if (pthread_create(&tids[i], NULL, png_worker, &p) == 0) started++;
    for (int i = 0; i < p.nconsumers; i++)
        if (pthread_create(&tids[nthreads + i], NULL, consumer_worker, &p.cons[i]) == 0)
            cons_started++;
    if (started == 0 || cons_started < p.nconsumers) {
        sl_err te = {0};
        sl_seterr(&te, SL_ERR_UNAVAILABLE, "animation: cannot start threads");
        pipe_fail(&p, ANIM_ERR_IO, &te);
    }

    double render_s = render_loop(&p, &r, tr, start, spin, wall0);
    for (int i = 0; i < started; i++) pthread_join(tids[i], NULL);
    for (int i = 0; i < cons_started; i++) pthread_join(tids[nthreads + i], NULL);
    if (!o->quiet) fprintf(stderr, "\n");
    if (!sc) renderer_close(&r);
    for (int i = 0; i < p.nconsumers; i++) {
        if (p.cons[i].kind == CONS_WEBP) p.webp_s = p.cons[i].busy_s;
        if (p.cons[i].kind == CONS_MP4) sts.mp4_s = p.cons[i].busy_s;
        if (p.cons[i].kind == CONS_GIF) sts.gif_s = p.cons[i].busy_s;
    }

    rc = ANIM_OK;
    if (p.failed) {
        *e = p.err;
        rc = p.failed;
    } else {
        rc = outputs_finish(&p, o, &sts, e);
    }
    sts.frames = N;
    sts.time_scale = ts;
    sts.spin_scale = spin;
    sts.wall_s = sl_wall_time() - wall0;
    sts.cpu_s = sl_cpu_time() - cpu0;
    sts.render_s = render_s;
    sts.png_s = p.png_s;
    sts.webp_s = p.webp_s;
    sts.png_bytes = p.png_bytes;
    sts.poster_bytes = p.poster_bytes;
    sts.fps = N / sts.wall_s;
    sts.outputs = o->outputs;
    sts.width = w;
    sts.height = h;
    if (st) *st = sts;
    free(tids);
    pipe_free(&p);
    pthread_mutex_destroy(&p.mu);
    pthread_cond_destroy(&p.cv);
    return rc;
}

int anim_bench(const anim_gears *g, const anim_track *tr, const anim_opts *o, anim_stats *st,
               double *png_only_s, sl_err *e)
{
    anim_stats s0;
    int rc = anim_render(g, tr, o, &s0, e);
    if (rc != ANIM_OK) return rc;
    if (st) *st = s0;
    double start, end, ts, spin;
    resolve_opts(g, tr, o, &start, &end, &ts, &spin, e);
    int N = s0.frames, w = o->width, h = o->height;
    renderer r;
    rc = renderer_open(&r, g, tr, w, h, anim_gl_samples(o), e);
    if (rc != ANIM_OK) return rc;
    /* the same frames, composed exactly as the pipeline does, then timed
    ** through libpng alone on this one thread */
    pipe_t p;
    memset(&p, 0, sizeof p);
    p.w = w;
    p.h = h;
    memcpy(p.box, r.box, sizeof p.box);
    p.fxaa = o->antialias == ANIM_AA_FXAA;
    ovl_data *od = sl_malloc(sizeof *od);
    ovl_build(od, tr, start, end, ts, spin, o->fps);
    p.od = od;
    p.base = make_base(w, h, od);
    p.redraw_static = p.box[0] < ovl_extent(h);
    p.frame_t = sl_malloc((size_t)N * sizeof(double));
    for (int k = 0; k < N; k++) p.frame_t[k] = start + k * ts / o->fps;
    fonts f;
    fonts_open(&f);
    slot sl = {0};
    sl.crop = sl_malloc((size_t)r.box[2] * r.box[3] * 4);
    sl.px = sl_malloc((size_t)w * h * 4);
    char *path = sl_path_join(o->outdir, "bench_png_only.png");
    double png_s = 0;
    for (int k = 0; k < N && rc == ANIM_OK; k++) {
        rc = render_frame(&r, tr, start, p.frame_t[k], spin, o->rigid_pose, sl.crop, e);
        if (rc != ANIM_OK) break;
        sl.frame = k;
        compose(&p, &sl, &f);
        double t0 = sl_wall_time();
        rc = write_png_bgra(path, sl.px, w, h, (size_t)w * 4, o->png_level, NULL, e);
        png_s += sl_wall_time() - t0;
    }
    unlink(path);
    free(path);
    free(sl.crop);
    free(sl.px);
    fonts_close(&f);
    free(p.base);
    free(p.frame_t);
    free(od);
    renderer_close(&r);
    if (png_only_s) *png_only_s = png_s;
    if (!o->quiet && rc == ANIM_OK)
        fprintf(stderr, "bench: %d frames %dx%d: pipeline %.2f s (%.1f frames/s; render %.1f "
                "ms/frame on the GL thread), libpng alone %.2f s (%.1f ms/frame, level %d): "
                "ratio %.2f; PNG %.1f MB, WebP %.2f MB\n", N, w, h, s0.wall_s, s0.fps,
                1e3 * s0.render_s / N, png_s, 1e3 * png_s / N, o->png_level, s0.wall_s / png_s,
                s0.png_bytes / 1e6, s0.webp_bytes / 1e6);
    return rc;
}

/* }==================================================================== */
