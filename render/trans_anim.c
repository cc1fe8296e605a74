/*
** trans_anim.c -- the video animation of a transmission run (see
** trans_anim.h): trajectory columns, member angles, the overlay of a
** sequence of shifts, and the frames through anim.c's pipeline.
**
** Frame layout, designed at 720 px height and scaled by h/720 (so text and
** panels keep their size relative to the slide); W = the frame width in
** those units (1280 at 16:9):
**   y  12..122  title panel (name, time, commanded gear / shift in progress)
**               and the shaft legend (colour, name, speed)
**   y 128..488  the gearsets, 3D, one cell each (the GL box, full width)
**   y 490..506  cell captions
**   y 512..708  shift-element tiles (left half) and the inset plot (right)
** Angles: each member's angle is spin_scale x the integral of its speed from
** the window start (trapezoid on the samples, exact for speeds linear
** between samples), planets likewise from their spin relative to the
** carrier; one spin scale for the whole video.
*/
#include "trans_anim.h"

#include <cairo.h>
#include <math.h>
#include <pango/pangocairo.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "csv.h"
#include "rundir.h"
#include "scenario.h"
#include "scene.h"
#include "trans.h"
#include "trans_gl.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#define CHART_PTS 600
#define GL_Y0 128.0
#define GL_H 360.0
#define BOT_Y 512.0
#define BOT_H 196.0

struct tranim {
    scenario *s;
    const tr_desc *t;
    sl_table T;
    size_t n;
    double *tm;                                   /* time column (owned copy) */
    double *mem_w[TR_MAX_MEMBERS], *mem_c[TR_MAX_MEMBERS];
    double *pl_w[TR_MAX_SETS][2], *pl_c[TR_MAX_SETS][2];
    double *shaft_w[TR_MAX_SHAFTS];
    double *mode[TR_MAX_ELEMS], *slip[TR_MAX_ELEMS], *torque[TR_MAX_ELEMS];
    double *gear;
    double *sig;
    char sig_name[160];
    /* while rendering */
    const anim_opts *o;
    const double *ends;
    double start, spin;
    int w, h, box[4];
    trgl *gl;
    double chart_v[CHART_PTS], chart_lo, chart_hi;
    char caption[2 * TR_MAX_SETS][96];
    int cell_rect[2 * TR_MAX_SETS][4], ncell;
};

/* {====================================================================
** Trajectory
** ===================================================================== */

static double interp(const tranim *a, const double *v, double x)
{
    return anim_interp(a->tm, v, a->n, x);
}

/* The value at the sample at or before x (modes and gears do not blend). */
static double sample_at(const tranim *a, const double *v, double x)
{
    size_t i = anim_find_seg(a->tm, a->n, x);
    if (x >= a->tm[i + 1]) i++;
    return v[i];
}

/* Prefix integrals of v (trapezoid). */
static double *cumul(const tranim *a, const double *v)
{
    double *c = sl_malloc(a->n * sizeof(double));
    c[0] = 0;
    for (size_t i = 1; i < a->n; i++) c[i] = c[i - 1] + 0.5 * (v[i] + v[i - 1]) * (a->tm[i] - a->tm[i - 1]);
    return c;
}

static double cumul_at(const tranim *a, const double *c, const double *v, double x)
{
    if (x <= a->tm[0]) return 0;
    if (x >= a->tm[a->n - 1]) return c[a->n - 1];
    size_t i = anim_find_seg(a->tm, a->n, x);
    double h = a->tm[i + 1] - a->tm[i], d = x - a->tm[i];
    return c[i] + v[i] * d + 0.5 * (v[i + 1] - v[i]) / h * d * d;
}

int tranim_is_transmission(const char *case_ini, sl_err *e)
{
    size_t len = 0;
    char *text = sl_read_file(case_ini, 4u << 20, &len, e);
    if (!text) return -1;
    int yes = 0;
    for (const char *p = text; p && *p;) {
        while (*p == ' ' || *p == '\t') p++;
        if (strncmp(p, "[transmission]", 14) == 0) { yes = 1; break; }
        p = strchr(p, '\n');
        if (p) p++;
    }
    free(text);
    return yes;
}

/* Column `name` of the table as an owned array, or NULL with e. */
static double *column(tranim *a, const char *traj, const char *name, sl_err *e)
{
    int c = sl_table_col(&a->T, name);
    if (c < 0) {
        sl_seterr(e, SL_EXIT_INPUT, "%s:1: no column %s (needed for the transmission "
                  "animation)", traj, name);
        return NULL;
    }
    double *v = sl_malloc(a->n * sizeof(double));
    for (size_t r = 0; r < a->n; r++) {
        v[r] = sl_table_at(&a->T, r, c);
        if (!isfinite(v[r])) {
            sl_seterr(e, SL_EXIT_INPUT, "%s: data row %zu: %s is not finite", traj, r + 1, name);
            free(v);
            return NULL;
        }
    }
    return v;
}

static const char *planet_word(int type, int k)
{
    static const char *pn[3][2] = {{"planet", ""}, {"inner", "outer"}, {"short", "long"}};
    return pn[type][k];
}

tranim *tranim_load(const char *case_ini, const char *traj, sl_err *e)
{
    tranim *a = sl_calloc(1, sizeof *a);
    a->s = sc_load(case_ini, NULL, 0, e);
    if (!a->s) goto fail;
    if (!a->s->trans) {
        sl_seterr(e, SL_EXIT_INPUT, "%s: no [transmission] description", case_ini);
        goto fail;
    }
    a->t = a->s->trans;
    if (rd_table_read(traj, &a->T, e) != 0) goto fail;
    a->n = a->T.nrows;
    if (a->n < 2) {
        sl_seterr(e, SL_EXIT_INPUT, "%s: %zu sample(s); the animation needs at least 2", traj,
                  a->n);
        goto fail;
    }
    const tr_desc *t = a->t;
    char nm[160];
    if (!(a->tm = column(a, traj, "time_s", e))) goto fail;
    for (size_t r = 1; r < a->n; r++)
        if (!(a->tm[r] > a->tm[r - 1])) {
            sl_seterr(e, SL_EXIT_INPUT, "%s: data row %zu: time_s = %g does not increase", traj,
                      r + 1, a->tm[r]);
            goto fail;
        }
    if (!(a->gear = column(a, traj, "gear", e))) goto fail;
    for (int m = 0; m < t->nmembers; m++) {
        snprintf(nm, sizeof nm, "%s_rad_s", t->mem_name[m]);
        if (!(a->mem_w[m] = column(a, traj, nm, e))) goto fail;
        a->mem_c[m] = cumul(a, a->mem_w[m]);
    }
    for (int s = 0; s < t->nsets; s++)
        for (int k = 0; k < (t->set[s].type == TR_SIMPLE ? 1 : 2); k++) {
            snprintf(nm, sizeof nm, "%s.%s_rad_s", t->set[s].name, planet_word(t->set[s].type, k));
            if (!(a->pl_w[s][k] = column(a, traj, nm, e))) goto fail;
            a->pl_c[s][k] = cumul(a, a->pl_w[s][k]);
        }
    for (int i = 0; i < t->nshafts; i++) {
        snprintf(nm, sizeof nm, "%s_rad_s", t->shaft[i].name);
        if (!(a->shaft_w[i] = column(a, traj, nm, e))) goto fail;
    }
    for (int k = 0; k < t->nelems; k++) {
        snprintf(nm, sizeof nm, "%s.mode", t->elem[k].name);
        if (!(a->mode[k] = column(a, traj, nm, e))) goto fail;
        snprintf(nm, sizeof nm, "%s.slip_rad_s", t->elem[k].name);
        if (!(a->slip[k] = column(a, traj, nm, e))) goto fail;
        snprintf(nm, sizeof nm, "%s.torque_Nm", t->elem[k].name);
        if (!(a->torque[k] = column(a, traj, nm, e))) goto fail;
    }
    if (tranim_set_signal(a, NULL, traj, e) != 0) goto fail;
    return a;
fail:
    tranim_free(&a);
    return NULL;
}

void tranim_free(tranim **pa)
{
    if (!pa || !*pa) return;
    tranim *a = *pa;
    free(a->tm);
    free(a->gear);
    free(a->sig);
    for (int m = 0; m < TR_MAX_MEMBERS; m++) {
        free(a->mem_w[m]);
        free(a->mem_c[m]);
    }
    for (int s = 0; s < TR_MAX_SETS; s++)
        for (int k = 0; k < 2; k++) {
            free(a->pl_w[s][k]);
            free(a->pl_c[s][k]);
        }
    for (int i = 0; i < TR_MAX_SHAFTS; i++) free(a->shaft_w[i]);
    for (int k = 0; k < TR_MAX_ELEMS; k++) {
        free(a->mode[k]);
        free(a->slip[k]);
        free(a->torque[k]);
    }
    sl_table_free(&a->T);
    sc_free(&a->s);
    free(a);
    *pa = NULL;
}

void tranim_time_range(const tranim *a, double *t0, double *t1)
{
    *t0 = a->tm[0];
    *t1 = a->tm[a->n - 1];
}

int tranim_find_column(char *const *names, int n, const char *nm, const char *where, sl_err *e)
{
    for (int c = 0; c < n; c++)
        if (strcmp(names[c], nm) == 0) return c;
    const char *best = NULL;
    int bd = 1 << 30;
    for (int c = 0; c < n; c++) {
        int d = sl_edit_distance(nm, names[c]);
        if (d < bd) bd = d, best = names[c];
    }
    if (best && bd <= (int)strlen(nm) / 3 + 1)
        return sl_seterr(e, SL_EXIT_INPUT, "%s: animation.signal: no column %s in the "
                         "trajectory (did you mean %s?)", where, nm, best);
    return sl_seterr(e, SL_EXIT_INPUT, "%s: animation.signal: no column %s in the "
                     "trajectory (e.g. %s, output_torque_Nm)", where, nm,
                     n > 2 ? names[2] : "time_s");
}

int tranim_set_signal(tranim *a, const char *column_name, const char *where, sl_err *e)
{
    char nm[160];
    if (column_name && *column_name) snprintf(nm, sizeof nm, "%s", column_name);
    else snprintf(nm, sizeof nm, "%s_rad_s", a->t->shaft[a->t->input].name);
    if (tranim_find_column(a->T.names, (int)a->T.ncols, nm, where, e) < 0) return -1;
    double *v = column(a, where, nm, e);
    if (!v) return -1;
    free(a->sig);
    a->sig = v;
    snprintf(a->sig_name, sizeof a->sig_name, "%s", nm);
    return 0;
}

/* Tooth count that bounds the angular step of member m (its wheel). */
static int member_teeth(const tr_desc *t, int m)
{
    const tr_gearset *G = &t->set[t->mem_set[m]];
    int l = t->mem_local[m];
    if (l == G->nmem - 1) { /* carrier: its planets orbit; the pin circle counts as z = 2 pi r / pitch */
        double pitch = M_PI * G->module_mm * 1e-3;
        double r = G->orbit[G->type == TR_SIMPLE ? 0 : 1];
        int z = (int)lround(2 * M_PI * r / pitch);
        return z > 6 ? z : 6;
    }
    if (G->type == TR_RAVIGNEAUX) return G->z[l == 0 ? TR_G_SUN : l == 1 ? TR_G_SUNL : TR_G_RING];
    return G->z[l == 0 ? TR_G_SUN : TR_G_RING];
}

double tranim_auto_spin(const tranim *a, double start, double end, double fps,
                        double time_scale)
{
    const tr_desc *t = a->t;
    double dt = time_scale / fps, lim = INFINITY;
    for (size_t i = 0; i < a->n; i++) {
        if (a->tm[i] < start - 1e-9 || a->tm[i] > end + 1e-9) continue;
        for (int m = 0; m < t->nmembers; m++) {
            double w = fabs(a->mem_w[m][i]);
            if (w > 0) lim = fmin(lim, 0.25 * 2 * M_PI / member_teeth(t, m) / (w * dt));
        }
        for (int s = 0; s < t->nsets; s++) {
            const tr_gearset *G = &t->set[s];
            double wc = a->mem_w[G->member[G->nmem - 1]][i];
            for (int k = 0; k < (G->type == TR_SIMPLE ? 1 : 2); k++) {
                double r = a->pl_w[s][k][i], w = fmax(fabs(r), fabs(r + wc));
                int z = G->z[k ? TR_G_P2 : TR_G_P1];
                if (w > 0) lim = fmin(lim, 0.25 * 2 * M_PI / z / (w * dt));
            }
        }
    }
    if (!isfinite(lim)) lim = 1;
    double p10 = pow(10, floor(log10(lim))), mm = lim / p10;
    return (mm >= 5 ? 5 : mm >= 2 ? 2 : 1) * p10;
}

const char *tranim_name(const tranim *a) { return a->t->name; }

int tranim_member(const tranim *a, const char *name)
{
    for (int m = 0; m < a->t->nmembers; m++)
        if (strcmp(a->t->mem_name[m], name) == 0) return m;
    return -1;
}

/* }==================================================================== */

/* {====================================================================
** Pose and GL
** ===================================================================== */

static void pose_at(const tranim *a, double start, double t, double spin, trgl_pose *P)
{
    memset(P, 0, sizeof *P);
    const tr_desc *tr = a->t;
    for (int m = 0; m < tr->nmembers; m++)
        P->member[m] = spin * (cumul_at(a, a->mem_c[m], a->mem_w[m], t) -
                               cumul_at(a, a->mem_c[m], a->mem_w[m], start));
    for (int s = 0; s < tr->nsets; s++)
        for (int k = 0; k < (tr->set[s].type == TR_SIMPLE ? 1 : 2); k++)
            P->planet_rel[s][k] = spin * (cumul_at(a, a->pl_c[s][k], a->pl_w[s][k], t) -
                                          cumul_at(a, a->pl_c[s][k], a->pl_w[s][k], start));
}

static int render_cb(void *ctx, double t, unsigned char *px, sl_err *e)
{
    tranim *a = ctx;
    trgl_pose P;
    pose_at(a, a->start, t, a->spin, &P);
    return trgl_draw(a->gl, &P, px, e) == 0 ? ANIM_OK : ANIM_ERR_GL;
}

int tranim_render_scene_only(tranim *a, int w, int h, double start, double t, double spin,
                             unsigned char *px, int member, double member_px[2], sl_err *e)
{
    trgl *g = trgl_create(a->t, w, h, 4, e);
    if (!g) return -1;
    trgl_pose P;
    pose_at(a, start, t, spin, &P);
    int rc = trgl_draw(g, &P, px, e);
    if (rc == 0 && member_px && trgl_member_pixel(g, member, &member_px[0], &member_px[1]) != 0)
        rc = sl_seterr(e, SL_EXIT_INPUT, "member %d is not drawn", member);
    trgl_free(&g);
    return rc;
}

/* }==================================================================== */

/* {====================================================================
** Overlay (Pango)
** ===================================================================== */

typedef struct pen {
    cairo_t *cr;
    PangoLayout *lay;
    PangoFontDescription *fd[3]; /* sans, bold, mono */
    double S;
} pen;

static void pen_open(pen *p, cairo_t *cr, double S)
{
    p->cr = cr;
    p->S = S;
    p->lay = pango_cairo_create_layout(cr);
    cairo_font_options_t *fo = cairo_font_options_create();
    cairo_font_options_set_hint_style(fo, CAIRO_HINT_STYLE_NONE);
    cairo_font_options_set_hint_metrics(fo, CAIRO_HINT_METRICS_OFF);
    cairo_font_options_set_antialias(fo, CAIRO_ANTIALIAS_GRAY);
    pango_cairo_context_set_font_options(pango_layout_get_context(p->lay), fo);
    cairo_font_options_destroy(fo);
    static const char *fam[3] = {"DejaVu Sans", "DejaVu Sans Bold", "DejaVu Sans Mono"};
    for (int i = 0; i < 3; i++) p->fd[i] = pango_font_description_from_string(fam[i]);
}

static void pen_close(pen *p)
{
    for (int i = 0; i < 3; i++) pango_font_description_free(p->fd[i]);
    g_object_unref(p->lay);
}

/* Text at (x, y) in 720p units (y = top of the line); align 0 left, 1
** centre, 2 right of x. Returns the width in 720p units. */
static double txt(pen *p, int font, double size, double x, double y, int align, const char *s,
                  double r, double g, double b)
{
    pango_font_description_set_absolute_size(p->fd[font], size * p->S * PANGO_SCALE);
    pango_layout_set_font_description(p->lay, p->fd[font]);
    pango_layout_set_text(p->lay, s, -1);
    int lw, lh;
    pango_layout_get_pixel_size(p->lay, &lw, &lh);
    double wu = lw / p->S;
    double xx = align == 1 ? x - wu / 2 : align == 2 ? x - wu : x;
    cairo_set_source_rgb(p->cr, r, g, b);
    cairo_move_to(p->cr, xx * p->S, y * p->S);
    pango_cairo_show_layout(p->cr, p->lay);
    return wu;
}

static void rect(cairo_t *cr, double S, double x, double y, double w, double h)
{
    cairo_rectangle(cr, x * S, y * S, w * S, h * S);
}

static void panel(cairo_t *cr, double S, double x, double y, double w, double h)
{
    double r = 9;
    cairo_new_sub_path(cr);
    cairo_arc(cr, (x + w - r) * S, (y + r) * S, r * S, -M_PI / 2, 0);
    cairo_arc(cr, (x + w - r) * S, (y + h - r) * S, r * S, 0, M_PI / 2);
    cairo_arc(cr, (x + r) * S, (y + h - r) * S, r * S, M_PI / 2, M_PI);
    cairo_arc(cr, (x + r) * S, (y + r) * S, r * S, M_PI, 1.5 * M_PI);
    cairo_close_path(cr);
    cairo_set_source_rgba(cr, 0.05, 0.06, 0.08, 0.78);
    cairo_fill(cr);
}

static void gear_label(double g, char *out, size_t n)
{
    if (g < 0) snprintf(out, n, "R");
    else snprintf(out, n, "%.0f", g);
}

/* Layout of the element tiles in 720p units. */
typedef struct tiles {
    double x0, y0, tw, th, gap;
    int per_row;
} tiles;

static void tiles_layout(const tranim *a, double W, tiles *L)
{
    int n = a->t->nelems;
    double pw = 0.5 * W - 24;
    L->per_row = n <= 8 ? n : (n + 1) / 2;
    if (L->per_row < 1) L->per_row = 1;
    int rows = (n + L->per_row - 1) / L->per_row;
    L->gap = 6;
    L->x0 = 16 + 8;
    L->y0 = BOT_Y + 30;
    L->tw = (pw - 16 - (L->per_row - 1) * L->gap) / L->per_row;
    if (L->tw > 150) L->tw = 150;
    L->th = (BOT_H - 38 - (rows - 1) * L->gap) / rows;
}

void tranim_tile_rect(const tranim *a, int k, int w, int h, double r[4])
{
    double S = h / 720.0, W = w / S;
    tiles L;
    tiles_layout(a, W, &L);
    int row = k / L.per_row, col = k % L.per_row;
    r[0] = (L.x0 + col * (L.tw + L.gap)) * S;
    r[1] = (L.y0 + row * (L.th + L.gap)) * S;
    r[2] = L.tw * S;
    r[3] = L.th * S;
}

static void overlay_cb(void *ctx, struct _cairo *cr, double t, int layers)
{
    tranim *a = ctx;
    const tr_desc *tr = a->t;
    double S = a->h / 720.0, W = a->w / S;
    int st = layers & ANIM_LAYER_STATIC, dy = layers & ANIM_LAYER_DYNAMIC;
    pen p;
    pen_open(&p, cr, S);
    char buf[256];
    const double TXT[3] = {0.90, 0.91, 0.95}, DIM[3] = {0.66, 0.69, 0.76};

    /* ---- title panel: name, time, commanded gear ---- */
    double tx = 16, ty = 12, tw = 430, th = 110;
    if (st) {
        panel(cr, S, tx, ty, tw, th);
        txt(&p, 1, 18, tx + 14, ty + 8, 0, tr->name[0] ? tr->name : "transmission", TXT[0],
            TXT[1], TXT[2]);
        /* both scales on every frame, as the study's overlay */
        double ts = a->o->time_scale;
        char tsb[48];
        if (fabs(ts - 1) < 1e-12) snprintf(tsb, sizeof tsb, "real time");
        else if (ts < 1) snprintf(tsb, sizeof tsb, "slowed \xc3\x97%.3g", 1 / ts);
        else snprintf(tsb, sizeof tsb, "sped up \xc3\x97%.3g", ts);
        snprintf(buf, sizeof buf, "%d gearset%s \xc2\xb7 %s \xc2\xb7 rotation \xc3\x97%.3g "
                 "(shown / real angle)", tr->nsets, tr->nsets == 1 ? "" : "s", tsb, a->spin);
        txt(&p, 0, 13, tx + 14, ty + 34, 0, buf, DIM[0], DIM[1], DIM[2]);
    }
    if (dy) {
        snprintf(buf, sizeof buf, "t = %.3f s", t);
        txt(&p, 1, 26, tx + 14, ty + 58, 0, buf, 1, 1, 1);
        /* a shift in progress (start .. lock-up), else the commanded gear */
        int sh = -1;
        for (int i = 0; i < a->o->nshifts; i++)
            if (t >= a->o->shifts[i].start_s && t < a->ends[i]) sh = i;
        if (sh >= 0) {
            snprintf(buf, sizeof buf, "SHIFT %s\xe2\x86\x92%s", a->o->shifts[sh].from,
                     a->o->shifts[sh].to);
            txt(&p, 1, 24, tx + tw - 14, ty + 60, 2, buf, 1.0, 0.62, 0.20);
        } else {
            char g[16];
            gear_label(sample_at(a, a->gear, t), g, sizeof g);
            snprintf(buf, sizeof buf, "GEAR %s", g);
            txt(&p, 1, 24, tx + tw - 14, ty + 60, 2, buf, 0.45, 0.75, 1.0);
        }
    }

    /* ---- shaft legend: colour, name, speed ---- */
    double lx = tx + tw + 12, lw = W - lx - 16;
    int ns = tr->nshafts, cols = ns <= 12 ? 4 : (ns + 2) / 3;
    if (cols > ns) cols = ns > 0 ? ns : 1;
    double cw = (lw - 24) / cols;
    if (st) {
        panel(cr, S, lx, ty, lw, th);
        txt(&p, 0, 12, lx + 12, ty + 6, 0, "shafts \xe2\x80\x94 each member takes its shaft's "
            "colour; planets are steel (light: inner/short, dark: outer/long)", DIM[0], DIM[1],
            DIM[2]);
    }
    for (int i = 0; i < ns; i++) {
        double x = lx + 12 + (i % cols) * cw, y = ty + 28 + (i / cols) * 26;
        if (st) {
            double rgb[3];
            trgl_shaft_rgb(tr, i, rgb);
            cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
            rect(cr, S, x, y + 3, 12, 12);
            cairo_fill(cr);
            txt(&p, 0, 13, x + 17, y, 0, tr->shaft[i].name, TXT[0], TXT[1], TXT[2]);
        }
        if (dy && !tr->shaft[i].grounded) {
            double w = interp(a, a->shaft_w[i], t) * 30 / M_PI;
            if (fabs(w) < 0.5) w = 0;
            snprintf(buf, sizeof buf, "%6.0f rpm", w);
            txt(&p, 2, 12, x + cw - 10, y + 1, 2, buf, 0.98, 0.85, 0.45);
        }
    }

    /* ---- cell captions ---- */
    if (st)
        for (int c = 0; c < a->ncell; c++) {
            double cx = (a->cell_rect[c][0] + 0.5 * a->cell_rect[c][2]) / S;
            txt(&p, 0, 12, cx, GL_Y0 + GL_H + 2, 1, a->caption[c], DIM[0], DIM[1], DIM[2]);
        }

    /* ---- shift elements ---- */
    double ex = 16, ew = 0.5 * W - 24;
    tiles L;
    tiles_layout(a, W, &L);
    if (st) {
        panel(cr, S, ex, BOT_Y, ew, BOT_H);
        txt(&p, 1, 14, ex + 12, BOT_Y + 7, 0, "shift elements", TXT[0], TXT[1], TXT[2]);
        static const double SC[3][3] = {{0.26, 0.28, 0.33}, {0.95, 0.58, 0.15}, {0.25, 0.70, 0.35}};
        static const char *SN[3] = {"open", "slipping", "locked"};
        double x = ex + ew - 12;
        for (int k = 2; k >= 0; k--) {
            double wd = txt(&p, 0, 12, x, BOT_Y + 9, 2, SN[k], DIM[0], DIM[1], DIM[2]);
            x -= wd + 16;
            cairo_set_source_rgb(cr, SC[k][0], SC[k][1], SC[k][2]);
            rect(cr, S, x, BOT_Y + 10, 12, 12);
            cairo_fill(cr);
            x -= 14;
        }
    }
    if (dy)
        for (int k = 0; k < tr->nelems; k++) {
            double r[4];
            tranim_tile_rect(a, k, a->w, a->h, r);
            double x = r[0] / S, y = r[1] / S, w = r[2] / S, h = r[3] / S;
            int md = (int)lround(sample_at(a, a->mode[k], t));
            md = md < 0 ? 0 : md > 2 ? 2 : md;
            static const double FILL[3][3] = {{0.26, 0.28, 0.33}, {0.95, 0.58, 0.15},
                                              {0.25, 0.70, 0.35}};
            cairo_set_source_rgb(cr, FILL[md][0], FILL[md][1], FILL[md][2]);
            rect(cr, S, x, y, w, h);
            cairo_fill(cr);
            double fg = md == 0 ? 0.92 : 0.08;
            const tr_element *E = &tr->elem[k];
            txt(&p, 1, 16, x + 8, y + 5, 0, E->name, fg, fg, fg);
            if (w > 90) txt(&p, 0, 11, x + w - 6, y + 9, 2, tr_elem_type_name(E->type), fg, fg, fg);
            /* the two shafts it joins, as colour swatches */
            double sy = y + 28;
            for (int j = 0; j < 2; j++) {
                int sh = j == 0 ? E->a : E->b;
                double rgb[3];
                trgl_shaft_rgb(tr, sh, rgb);
                cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
                rect(cr, S, x + 8, sy + j * 16 + 2, 10, 10);
                cairo_fill(cr);
                txt(&p, 0, 11, x + 22, sy + j * 16, 0, sh >= 0 ? tr->shaft[sh].name : "housing",
                    fg, fg, fg);
            }
            static const char *SN[3] = {"OPEN", "SLIPPING", "LOCKED"};
            double yy = y + h - 48;
            if (yy < sy + 34) yy = sy + 34;
            txt(&p, 1, fmin(13, (w - 12) / 6.2), x + 8, yy, 0, SN[md], fg, fg, fg);
            /* values: mono, at most 14 characters across the tile */
            double fs = fmin(10.5, (w - 12) / (14 * 0.61));
            double sv = interp(a, a->slip[k], t), tv = interp(a, a->torque[k], t);
            snprintf(buf, sizeof buf, "\xce\x94\xcf\x89 %.0f rad/s", fabs(sv) < 0.5 ? 0.0 : sv);
            txt(&p, 2, fs, x + 8, yy + 17, 0, buf, fg, fg, fg);
            snprintf(buf, sizeof buf, "T %.0f N\xc2\xb7m", fabs(tv) < 0.5 ? 0.0 : tv);
            txt(&p, 2, fs, x + 8, yy + 31, 0, buf, fg, fg, fg);
        }

    /* ---- inset plot of the chosen signal ---- */
    double px0 = 0.5 * W + 8, pw = W - px0 - 16;
    double gx = px0 + 58, gy = BOT_Y + 30, gw = pw - 72, gh = BOT_H - 56;
    double lo = a->chart_lo, hi = a->chart_hi;
    if (st) {
        panel(cr, S, px0, BOT_Y, pw, BOT_H);
        txt(&p, 1, 14, px0 + 12, BOT_Y + 7, 0, a->sig_name, TXT[0], TXT[1], TXT[2]);
        /* shifts: shaded spans with their names */
        for (int i = 0; i < a->o->nshifts; i++) {
            double s0 = a->o->shifts[i].start_s, s1 = a->ends[i];
            if (s1 < a->o->start || s0 > a->o->end) continue;
            double u0 = (fmax(s0, a->o->start) - a->o->start) / (a->o->end - a->o->start);
            double u1 = (fmin(s1, a->o->end) - a->o->start) / (a->o->end - a->o->start);
            cairo_set_source_rgba(cr, 1.0, 0.62, 0.20, 0.22);
            rect(cr, S, gx + gw * u0, gy, fmax(1, gw * (u1 - u0)), gh);
            cairo_fill(cr);
        }
        cairo_set_line_width(cr, S);
        cairo_set_source_rgb(cr, 0.35, 0.38, 0.45);
        rect(cr, S, gx, gy, gw, gh);
        cairo_stroke(cr);
        for (int k = 0; k <= 2; k++) {
            double v = lo + (hi - lo) * k / 2, yy = gy + gh - gh * k / 2.0;
            snprintf(buf, sizeof buf, "%.4g", fabs(v) < 1e-9 * (hi - lo) ? 0.0 : v);
            txt(&p, 0, 11, gx - 5, yy - 7, 2, buf, DIM[0], DIM[1], DIM[2]);
        }
        snprintf(buf, sizeof buf, "%.2f s", a->o->start);
        txt(&p, 0, 11, gx, gy + gh + 3, 0, buf, DIM[0], DIM[1], DIM[2]);
        snprintf(buf, sizeof buf, "%.2f s", a->o->end);
        txt(&p, 0, 11, gx + gw, gy + gh + 3, 2, buf, DIM[0], DIM[1], DIM[2]);
        cairo_set_source_rgb(cr, 0.62, 0.78, 1.0);
        cairo_set_line_width(cr, 1.6 * S);
        for (int i = 0; i < CHART_PTS; i++) {
            double xx = gx + gw * i / (CHART_PTS - 1.0);
            double yy = gy + gh - gh * (a->chart_v[i] - lo) / (hi - lo);
            if (i == 0) cairo_move_to(cr, xx * S, yy * S); else cairo_line_to(cr, xx * S, yy * S);
        }
        cairo_stroke(cr);
        for (int i = 0; i < a->o->nshifts; i++) {
            double s0 = a->o->shifts[i].start_s;
            if (s0 < a->o->start || s0 > a->o->end) continue;
            double u0 = (s0 - a->o->start) / (a->o->end - a->o->start);
            snprintf(buf, sizeof buf, "%s\xe2\x86\x92%s", a->o->shifts[i].from,
                     a->o->shifts[i].to);
            txt(&p, 0, 10, gx + gw * u0 + 2, gy + 2, 0, buf, 1.0, 0.75, 0.45);
        }
    }
    if (dy) {
        double u = (t - a->o->start) / (a->o->end - a->o->start);
        u = u < 0 ? 0 : u > 1 ? 1 : u;
        double xc = gx + gw * u, v = interp(a, a->sig, t);
        cairo_set_source_rgb(cr, 1.0, 0.45, 0.35);
        cairo_set_line_width(cr, 1.5 * S);
        cairo_move_to(cr, xc * S, gy * S);
        cairo_line_to(cr, xc * S, (gy + gh) * S);
        cairo_stroke(cr);
        cairo_arc(cr, xc * S, (gy + gh - gh * (v - lo) / (hi - lo)) * S, 4 * S, 0, 2 * M_PI);
        cairo_fill(cr);
        snprintf(buf, sizeof buf, "%.4g", v);
        txt(&p, 2, 12, px0 + pw - 12, BOT_Y + 8, 2, buf, 1.0, 0.55, 0.45);
    }
    pen_close(&p);
}

/* }==================================================================== */

int tranim_render(tranim *a, const anim_opts *o, const double *shift_ends, anim_stats *st,
                  sl_err *e)
{
    a->o = o;
    a->ends = shift_ends;
    a->start = o->start;
    a->spin = o->spin_scale;
    a->w = o->width;
    a->h = o->height;
    double S = o->height / 720.0;
    int y0 = (int)lround(GL_Y0 * S), y1 = (int)lround((GL_Y0 + GL_H) * S);
    a->box[0] = 0;
    a->box[1] = y0;
    a->box[2] = o->width;
    a->box[3] = y1 - y0;
    /* the chart of the signal over the window */
    double lo = INFINITY, hi = -INFINITY;
    for (int i = 0; i < CHART_PTS; i++) {
        double tt = o->start + (o->end - o->start) * i / (CHART_PTS - 1.0);
        a->chart_v[i] = interp(a, a->sig, tt);
        lo = fmin(lo, a->chart_v[i]);
        hi = fmax(hi, a->chart_v[i]);
    }
    double pad = 0.08 * (hi - lo) + 1e-9 + 0.02 * fabs(hi);
    a->chart_lo = lo - pad;
    a->chart_hi = hi + pad;
    a->gl = trgl_create(a->t, a->box[2], a->box[3], anim_gl_samples(o), e);
    if (!a->gl) return ANIM_ERR_GL;
    a->ncell = trgl_ncells(a->gl);
    for (int c = 0; c < a->ncell; c++)
        trgl_cell(a->gl, c, a->cell_rect[c], a->caption[c], sizeof a->caption[c]);
    anim_scene sc = {.ctx = a, .render = render_cb, .overlay = overlay_cb};
    memcpy(sc.box, a->box, sizeof sc.box);
    int rc = anim_render_scene(&sc, o, st, e);
    trgl_free(&a->gl);
    return rc;
}
