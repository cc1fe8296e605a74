/*
** trans_scene.c -- scene content for any transmission: every gearset in
** front view side by side (suns, planets on their carriers, rings, drawn
** with one tick per tooth so rotation shows), members coloured by the shaft
** they belong to, and the shift elements as tiles coloured open / slipping
** / locked. trscene_draw poses one frame from member angles; trscene_sheet
** draws a contact sheet of poses through a run (one per gear and one in each
** shift's inertia phase) from a trajectory.csv. The video pipeline (render/
** anim*.c) animates the study's set; these functions are its content for
** transmission descriptions.
*/
#include "trans_scene.h"

#include <math.h>
#include <pango/pangocairo.h>
#include <stdlib.h>
#include <string.h>

#include "csv.h"
#include "rundir.h"

static const double PAL[10][3] = {{0.00, 0.45, 0.70}, {0.84, 0.37, 0.00}, {0.00, 0.62, 0.45},
                                  {0.80, 0.47, 0.65}, {0.90, 0.62, 0.00}, {0.34, 0.71, 0.91},
                                  {0.35, 0.35, 0.35}, {0.60, 0.20, 0.20}, {0.30, 0.50, 0.20},
                                  {0.45, 0.30, 0.60}};

static void rgb(cairo_t *cr, int i, double a)
{
    cairo_set_source_rgba(cr, PAL[i % 10][0], PAL[i % 10][1], PAL[i % 10][2], a);
}

static void label(cairo_t *cr, double x, double y, const char *s, double pt, int center)
{
    PangoLayout *l = pango_cairo_create_layout(cr);
    char font[48];
    snprintf(font, sizeof font, "DejaVu Sans %g", pt);
    PangoFontDescription *fd = pango_font_description_from_string(font);
    pango_layout_set_font_description(l, fd);
    pango_font_description_free(fd);
    pango_layout_set_text(l, s, -1);
    int w, h;
    pango_layout_get_pixel_size(l, &w, &h);
    cairo_move_to(cr, center ? x - w / 2.0 : x, y - h / 2.0);
    pango_cairo_show_layout(cr, l);
    g_object_unref(l);
}

/* A wheel of z teeth at (x, y), pitch radius r (px), turned by ang: a disc
** (internal: an annulus outside r) with one tick per tooth. */
static void wheel(cairo_t *cr, double x, double y, double r, int z, double ang, int internal,
                  int col, double m)
{
    cairo_new_path(cr);
    rgb(cr, col, 0.35);
    if (internal) {
        cairo_arc(cr, x, y, r + 2.2 * m, 0, 2 * M_PI);
        cairo_arc_negative(cr, x, y, r, 2 * M_PI, 0);
    } else {
        cairo_arc(cr, x, y, r, 0, 2 * M_PI);
    }
    cairo_fill(cr);
    rgb(cr, col, 1);
    cairo_set_line_width(cr, fmax(0.6, 0.25 * m));
    for (int k = 0; k < z; k++) {
        double a = ang + 2 * M_PI * k / z;
        double r0 = internal ? r : r - 0.9 * m, r1 = internal ? r + 0.9 * m : r;
        cairo_move_to(cr, x + r0 * cos(a), y - r0 * sin(a));
        cairo_line_to(cr, x + r1 * cos(a), y - r1 * sin(a));
    }
    cairo_stroke(cr);
    /* a spoke shows the angle */
    cairo_new_path(cr);
    cairo_set_line_width(cr, fmax(1.2, 0.5 * m));
    double rs = internal ? r + 2.2 * m : r - m;
    double r0 = internal ? r + m : 0;
    cairo_move_to(cr, x + r0 * cos(ang), y - r0 * sin(ang));
    cairo_line_to(cr, x + rs * cos(ang), y - rs * sin(ang));
    cairo_stroke(cr);
}

void trscene_draw(cairo_t *cr, double x0, double y0, double w, double h, const tr_desc *t,
                  const trscene_pose *P)
{
    cairo_save(cr);
    cairo_rectangle(cr, x0, y0, w, h);
    cairo_clip(cr);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    double tile_h = 26, top = 22;
    double cell = fmin(w / t->nsets, h - tile_h - top - 10);
    /* one scale for every set: the largest ring fills 90 % of its cell */
    double rmax = 0;
    for (int s = 0; s < t->nsets; s++) {
        const tr_gearset *G = &t->set[s];
        rmax = fmax(rmax, 0.5 * G->module_mm * G->z[TR_G_RING] + 2.2 * G->module_mm);
    }
    double k = 0.45 * cell / rmax; /* px per mm */
    for (int s = 0; s < t->nsets; s++) {
        const tr_gearset *G = &t->set[s];
        double cx = x0 + (s + 0.5) * w / t->nsets, cy = y0 + top + 0.5 * cell;
        double m = G->module_mm * k;
        int sh_c = t->mem_shaft[G->member[G->nmem - 1]];
        int sh_s = t->mem_shaft[G->member[0]];
        int sh_r = t->mem_shaft[G->member[G->type == TR_RAVIGNEAUX ? 2 : 1]];
        double ac = P->shaft_angle[sh_c];
        wheel(cr, cx, cy, 0.5 * m * G->z[TR_G_RING], G->z[TR_G_RING], P->shaft_angle[sh_r], 1,
              sh_r, m);
        if (G->type == TR_RAVIGNEAUX) {
            int sh_l = t->mem_shaft[G->member[1]];
            /* the large sun sits behind the small one: drawn first, lighter */
            wheel(cr, cx, cy, 0.5 * m * G->z[TR_G_SUNL], G->z[TR_G_SUNL], P->shaft_angle[sh_l],
                  0, sh_l, m);
        }
        /* carrier: a translucent disc to the outer planets' axes */
        double orbit_o = 1e3 * k * G->orbit[G->type == TR_SIMPLE ? 0 : 1];
        rgb(cr, sh_c, 0.18);
        cairo_new_path(cr);
        cairo_arc(cr, cx, cy, orbit_o, 0, 2 * M_PI);
        cairo_fill(cr);
        wheel(cr, cx, cy, 0.5 * m * G->z[TR_G_SUN], G->z[TR_G_SUN], P->shaft_angle[sh_s], 0,
              sh_s, m);
        /* planets: positions turn with the carrier, spins are their own */
        double phi = 0;
        if (G->type != TR_SIMPLE) {
            double a1 = G->orbit[0], a3 = G->orbit[1], a2 = 1e-3 * G->mesh[1].aw_mm;
            double c = (a1 * a1 + a3 * a3 - a2 * a2) / (2 * a1 * a3);
            phi = acos(fmax(-1, fmin(1, c)));
        }
        for (int p = 0; p < (G->type == TR_SIMPLE ? 1 : 2); p++) {
            int wz = p ? TR_G_P2 : TR_G_P1;
            double orb = 1e3 * k * G->orbit[p];
            for (int q = 0; q < G->planets; q++) {
                double a = ac + 2 * M_PI * q / G->planets + (p ? phi : 0);
                double px = cx + orb * cos(a), py = cy - orb * sin(a);
                wheel(cr, px, py, 0.5 * m * G->z[wz], G->z[wz], P->planet_angle[s][p], 0, sh_c, m);
            }
        }
        cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
        label(cr, cx, y0 + 10, G->name, 10, 1);
    }
    /* element tiles */
    double tw = fmin(90, w / (t->nelems + 1));
    double ty = y0 + h - tile_h - 4;
    for (int e = 0; e < t->nelems; e++) {
        double tx = x0 + 0.5 * w - 0.5 * tw * t->nelems + e * tw;
        int md = P->elem_mode ? P->elem_mode[e] : 0;
        if (md == 2) cairo_set_source_rgb(cr, 0.20, 0.62, 0.30);
        else if (md == 1) cairo_set_source_rgb(cr, 0.93, 0.55, 0.10);
        else cairo_set_source_rgb(cr, 0.82, 0.82, 0.82);
        cairo_rectangle(cr, tx + 2, ty, tw - 4, tile_h);
        cairo_fill(cr);
        cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
        char b[64];
        snprintf(b, sizeof b, "%s %s", t->elem[e].name, md == 2 ? "locked" : md == 1 ? "slip" : "open");
        label(cr, tx + tw / 2, ty + tile_h / 2, b, 8, 1);
    }
    if (P->caption) {
        cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
        label(cr, x0 + 6, y0 + h - tile_h - 16, P->caption, 9, 0);
    }
    cairo_restore(cr);
}

/* ---- the contact sheet ----------------------------------------------------------- */

static int col_of(const sl_table *T, const char *name, sl_err *e)
{
    int c = sl_table_col(T, name);
    if (c < 0) sl_seterr(e, SL_EXIT_INPUT, "trajectory has no column %s", name);
    return c;
}

static cairo_status_t to_buf(void *closure, const unsigned char *data, unsigned int n)
{
    sl_buf_put(closure, data, n);
    return CAIRO_STATUS_SUCCESS;
}

int trscene_sheet(const tr_desc *t, const char *traj, const char *png_path, sl_err *e)
{
    sl_table T;
    if (rd_table_read(traj, &T, e) != 0) return -1;
    int rc = -1;
    int csh[TR_MAX_SHAFTS], cpl[TR_MAX_SETS][2], cmode[TR_MAX_ELEMS];
    char nm[128];
    for (int i = 0; i < t->nshafts; i++) {
        snprintf(nm, sizeof nm, "%s_rad_s", t->shaft[i].name);
        if ((csh[i] = col_of(&T, nm, e)) < 0) goto out;
    }
    static const char *pn[3][2] = {{"planet", ""}, {"inner", "outer"}, {"short", "long"}};
    for (int s = 0; s < t->nsets; s++)
        for (int p = 0; p < (t->set[s].type == TR_SIMPLE ? 1 : 2); p++) {
            snprintf(nm, sizeof nm, "%s.%s_rad_s", t->set[s].name, pn[t->set[s].type][p]);
            if ((cpl[s][p] = col_of(&T, nm, e)) < 0) goto out;
        }
    for (int k = 0; k < t->nelems; k++) {
        snprintf(nm, sizeof nm, "%s.mode", t->elem[k].name);
        if ((cmode[k] = col_of(&T, nm, e)) < 0) goto out;
    }
    if (T.nrows < 2) {
        sl_seterr(e, SL_EXIT_INPUT, "%s: too few rows for poses", traj);
        goto out;
    }
    /* instants: the middle of each gear's stay and of each inertia phase */
    double times[2 * TR_MAX_SHIFTS + 2];
    char caps[2 * TR_MAX_SHIFTS + 2][96];
    int nt = 0;
    double tend = sl_table_at(&T, T.nrows - 1, 0);
    double prev = 0;
    for (int k = 0; k <= t->nshifts && nt < 12; k++) {
        double ts = k < t->nshifts ? t->shift[k].start : tend;
        int g = k == 0 ? t->drive.launch : t->shift[k - 1].to;
        times[nt] = 0.5 * (prev + ts);
        snprintf(caps[nt], sizeof caps[nt], "t = %.2f s, gear %s", times[nt], t->gear[g].name);
        nt++;
        if (k < t->nshifts && nt < 12) {
            const tr_shift *S = &t->shift[k];
            times[nt] = S->start + 0.6 * S->duration;
            snprintf(caps[nt], sizeof caps[nt], "t = %.2f s, shift %s>%s", times[nt],
                     t->gear[S->from].name, t->gear[S->to].name);
            nt++;
            prev = S->start + S->duration;
        }
    }
    int cols = nt <= 4 ? nt : 4, rows = (nt + cols - 1) / cols;
    double pw = 150.0 * t->nsets + 80, ph = 240;
    if (pw < 420) pw = 420;
    int W = (int)(cols * pw), H = (int)(rows * ph);
    cairo_surface_t *surf = cairo_image_surface_create(CAIRO_FORMAT_RGB24, W, H);
    cairo_t *cr = cairo_create(surf);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    /* angles integrated along the trajectory (trapezoid), sampled at the instants */
    double ang[TR_MAX_SHAFTS] = {0}, pang[TR_MAX_SETS][2] = {{0}};
    int ti = 0;
    for (size_t r = 1; r < T.nrows && ti < nt; r++) {
        double t0 = sl_table_at(&T, r - 1, 0), t1 = sl_table_at(&T, r, 0), dt = t1 - t0;
        for (int i = 0; i < t->nshafts; i++)
            ang[i] += 0.5 * dt * (sl_table_at(&T, r - 1, csh[i]) + sl_table_at(&T, r, csh[i]));
        for (int s = 0; s < t->nsets; s++)
            for (int p = 0; p < (t->set[s].type == TR_SIMPLE ? 1 : 2); p++) {
                int c = cpl[s][p], cc = csh[t->mem_shaft[t->set[s].member[t->set[s].nmem - 1]]];
                pang[s][p] += 0.5 * dt * (sl_table_at(&T, r - 1, c) + sl_table_at(&T, r, c) +
                                          sl_table_at(&T, r - 1, cc) + sl_table_at(&T, r, cc));
            }
        while (ti < nt && t1 >= times[ti]) {
            trscene_pose P = {0};
            memcpy(P.shaft_angle, ang, sizeof ang);
            memcpy(P.planet_angle, pang, sizeof pang);
            int modes[TR_MAX_ELEMS];
            for (int k = 0; k < t->nelems; k++) modes[k] = (int)lround(sl_table_at(&T, r, cmode[k]));
            P.elem_mode = modes;
            P.caption = caps[ti];
            int cx = ti % cols, cy = ti / cols;
            trscene_draw(cr, cx * pw, cy * ph, pw - 4, ph - 4, t, &P);
            ti++;
        }
    }
    cairo_destroy(cr);
    sl_buf png = {0};
    cairo_status_t st = cairo_surface_write_to_png_stream(surf, to_buf, &png);
    cairo_surface_destroy(surf);
    if (st != CAIRO_STATUS_SUCCESS) {
        sl_seterr(e, SL_EXIT_INPUT, "poses: PNG output failed: %s", cairo_status_to_string(st));
        sl_buf_free(&png);
        goto out;
    }
    rc = sl_write_file_atomic(png_path, png.data, png.len, e);
    sl_buf_free(&png);
out:
    sl_table_free(&T);
    return rc;
}
