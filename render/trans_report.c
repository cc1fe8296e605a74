/*
** trans_report.c -- the transmission section of the report: the Cairo
** schematic and the design-review tables (see trans_report.h).
*/
#include "trans_report.h"

#include <cairo.h>
#include <math.h>
#include <stdio.h>
#include <pango/pangocairo.h>
#include <stdlib.h>
#include <string.h>

#include "json.h"
#include "tmpl.h"

/* ---- schematic ---------------------------------------------------------------
** Gearsets are boxes along the top with one port per member; each shaft is a
** horizontal bus in its own colour, joined to its members' ports; shift
** elements stand in columns to the right: a clutch joins two buses through
** a plate pair, a brake joins a bus to the housing (hatched, at the
** bottom), a one-way clutch is drawn as a wedge. */

static const double PAL[10][3] = {{0.00, 0.45, 0.70}, {0.84, 0.37, 0.00}, {0.00, 0.62, 0.45},
                                  {0.80, 0.47, 0.65}, {0.90, 0.62, 0.00}, {0.34, 0.71, 0.91},
                                  {0.35, 0.35, 0.35}, {0.60, 0.20, 0.20}, {0.30, 0.50, 0.20},
                                  {0.45, 0.30, 0.60}};

static void text(cairo_t *cr, double x, double y, const char *s, double pt, int bold, int center)
{
    PangoLayout *l = pango_cairo_create_layout(cr);
    char font[64];
    snprintf(font, sizeof font, "DejaVu Sans %s%g", bold ? "Bold " : "", pt);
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

static void color(cairo_t *cr, int i) { cairo_set_source_rgb(cr, PAL[i % 10][0], PAL[i % 10][1], PAL[i % 10][2]); }

static cairo_status_t to_buf(void *closure, const unsigned char *data, unsigned int n)
{
    sl_buf_put(closure, data, n);
    return CAIRO_STATUS_SUCCESS;
}

int trrep_schematic(const tr_desc *t, const char *path, sl_err *e)
{
    const double setw = 230, gap = 30, x0 = 150, top = 30, boxh = 120, busgap = 34;
    const double elemw = 80;
    int nb = t->nshafts;
    double ex0 = x0 + t->nsets * (setw + gap) + 20;
    int W = (int)(ex0 + t->nelems * elemw + 60);
    double ybus0 = top + boxh + 70;
    double yh = ybus0 + nb * busgap + 30;
    int H = (int)(yh + 40);
    cairo_surface_t *surf = cairo_image_surface_create(CAIRO_FORMAT_RGB24, W, H);
    if (cairo_surface_status(surf) != CAIRO_STATUS_SUCCESS) {
        cairo_surface_destroy(surf);
        return sl_seterr(e, SL_EXIT_INPUT, "schematic: cannot create a %dx%d image", W, H);
    }
    cairo_t *cr = cairo_create(surf);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    double busy[TR_MAX_SHAFTS], xmin[TR_MAX_SHAFTS], xmax[TR_MAX_SHAFTS];
    for (int i = 0; i < nb; i++) {
        busy[i] = ybus0 + i * busgap;
        xmin[i] = 1e9;
        xmax[i] = -1e9;
    }
    /* member ports */
    double portx[TR_MAX_MEMBERS], porty = top + boxh;
    for (int s = 0; s < t->nsets; s++) {
        const tr_gearset *G = &t->set[s];
        double bx = x0 + s * (setw + gap);
        cairo_set_source_rgb(cr, 0.95, 0.95, 0.97);
        cairo_rectangle(cr, bx, top, setw, boxh);
        cairo_fill_preserve(cr);
        cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
        cairo_set_line_width(cr, 1.5);
        cairo_stroke(cr);
        char title[96];
        snprintf(title, sizeof title, "%s", G->name);
        text(cr, bx + setw / 2, top + 18, title, 12, 1, 1);
        char teeth[128];
        if (G->type == TR_SIMPLE)
            snprintf(teeth, sizeof teeth, "simple  %d/%d/%d", G->z[TR_G_SUN], G->z[TR_G_P1],
                     G->z[TR_G_RING]);
        else if (G->type == TR_DOUBLE_PINION)
            snprintf(teeth, sizeof teeth, "double pinion  %d/%d/%d/%d", G->z[TR_G_SUN],
                     G->z[TR_G_P1], G->z[TR_G_P2], G->z[TR_G_RING]);
        else
            snprintf(teeth, sizeof teeth, "Ravigneaux  %d,%d/%d,%d/%d", G->z[TR_G_SUN],
                     G->z[TR_G_SUNL], G->z[TR_G_P1], G->z[TR_G_P2], G->z[TR_G_RING]);
        text(cr, bx + setw / 2, top + 42, teeth, 9.5, 0, 1);
        char pl[64];
        snprintf(pl, sizeof pl, "%d planets, m %g mm", G->planets, G->module_mm);
        text(cr, bx + setw / 2, top + 62, pl, 9, 0, 1);
        for (int k = 0; k < G->nmem; k++) {
            int m = G->member[k];
            double px = bx + setw * (k + 0.5) / G->nmem;
            portx[m] = px;
            text(cr, px, porty - 18, tr_member_name(G->type, k), 9, 0, 1);
            int sh = t->mem_shaft[m];
            if (px < xmin[sh]) xmin[sh] = px;
            if (px > xmax[sh]) xmax[sh] = px;
        }
    }
    /* element columns extend the buses they touch */
    for (int k = 0; k < t->nelems; k++) {
        double x = ex0 + (k + 0.5) * elemw;
        const tr_element *E = &t->elem[k];
        int s2[2] = {E->a, E->b};
        for (int u = 0; u < 2; u++)
            if (s2[u] >= 0) {
                if (x < xmin[s2[u]]) xmin[s2[u]] = x;
                if (x > xmax[s2[u]]) xmax[s2[u]] = x;
            }
    }
    /* buses */
    for (int i = 0; i < nb; i++) {
        if (xmin[i] > xmax[i]) xmin[i] = xmax[i] = x0;
        color(cr, i);
        cairo_set_line_width(cr, t->shaft[i].grounded ? 2 : 3.5);
        if (t->shaft[i].grounded) {
            double d[2] = {6, 4};
            cairo_set_dash(cr, d, 2, 0);
        }
        cairo_move_to(cr, x0 - 10, busy[i]);
        cairo_line_to(cr, xmax[i] + 10, busy[i]);
        cairo_stroke(cr);
        cairo_set_dash(cr, NULL, 0, 0);
        char lab[64];
        snprintf(lab, sizeof lab, "%s%s", t->shaft[i].name,
                 i == t->input ? "  (in)" : i == t->output ? "  (out)" : "");
        text(cr, 8, busy[i], lab, 9.5, i == t->input || i == t->output, 0);
    }
    /* member drops */
    for (int m = 0; m < t->nmembers; m++) {
        int sh = t->mem_shaft[m];
        color(cr, sh);
        cairo_set_line_width(cr, 2.5);
        cairo_move_to(cr, portx[m], porty);
        cairo_line_to(cr, portx[m], busy[sh]);
        cairo_stroke(cr);
        cairo_arc(cr, portx[m], busy[sh], 4.5, 0, 2 * M_PI);
        cairo_fill(cr);
        cairo_arc(cr, portx[m], porty, 5, 0, 2 * M_PI);
        cairo_fill(cr);
    }
    /* housing */
    cairo_set_source_rgb(cr, 0.25, 0.25, 0.25);
    cairo_set_line_width(cr, 2);
    cairo_move_to(cr, ex0, yh);
    cairo_line_to(cr, ex0 + t->nelems * elemw, yh);
    cairo_stroke(cr);
    cairo_set_line_width(cr, 1);
    for (double x = ex0; x < ex0 + t->nelems * elemw; x += 10) {
        cairo_move_to(cr, x, yh);
        cairo_line_to(cr, x + 8, yh + 8);
    }
    cairo_stroke(cr);
    text(cr, ex0 + t->nelems * elemw / 2, yh + 22, "housing", 9, 0, 1);
    /* elements */
    for (int k = 0; k < t->nelems; k++) {
        const tr_element *E = &t->elem[k];
        double x = ex0 + (k + 0.5) * elemw;
        double ya = busy[E->a], yb = E->b >= 0 ? busy[E->b] : yh;
        double y1 = fmin(ya, yb), y2 = fmax(ya, yb), ym = 0.5 * (y1 + y2);
        if (E->b < 0) ym = yh - 16; /* a brake's plates sit by the housing */
        for (int i = 0; i < nb; i++)
            if (fabs(ym - busy[i]) < 10) ym = busy[i] + 0.5 * busgap; /* never on a bus */
        cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
        cairo_set_line_width(cr, 1.8);
        cairo_move_to(cr, x, y1);
        cairo_line_to(cr, x, ym - 6);
        cairo_move_to(cr, x, ym + 6);
        cairo_line_to(cr, x, y2);
        cairo_stroke(cr);
        if (E->type == TR_OWC) {
            cairo_move_to(cr, x - 10, ym - 6);
            cairo_line_to(cr, x + 10, ym - 6);
            cairo_line_to(cr, x, ym + 6);
            cairo_close_path(cr);
            cairo_fill(cr);
        } else {
            cairo_set_line_width(cr, 4);
            cairo_move_to(cr, x - 12, ym - 5);
            cairo_line_to(cr, x + 12, ym - 5);
            cairo_move_to(cr, x - 12, ym + 5);
            cairo_line_to(cr, x + 12, ym + 5);
            cairo_stroke(cr);
        }
        cairo_arc(cr, x, ya, 4, 0, 2 * M_PI);
        cairo_fill(cr);
        if (E->b >= 0) {
            cairo_arc(cr, x, yb, 4, 0, 2 * M_PI);
            cairo_fill(cr);
        }
        char lab[64];
        snprintf(lab, sizeof lab, "%s", E->name);
        text(cr, x, top + boxh + 30, lab, 11, 1, 1);
        text(cr, x, top + boxh + 48, tr_elem_type_name(E->type), 8.5, 0, 1);
    }
    cairo_destroy(cr);
    sl_buf png = {0};
    cairo_status_t st = cairo_surface_write_to_png_stream(surf, to_buf, &png);
    cairo_surface_destroy(surf);
    if (st != CAIRO_STATUS_SUCCESS) {
        sl_buf_free(&png);
        return sl_seterr(e, SL_EXIT_INPUT, "schematic: PNG output failed: %s",
                         cairo_status_to_string(st));
    }
    int rc = sl_write_file_atomic(path, png.data, png.len, e);
    sl_buf_free(&png);
    return rc;
}

/* ---- tables --------------------------------------------------------------------- */

static void esc(sl_buf *b, const char *s) { tmpl_escape(b, s, strlen(s)); }

static int engaged(const tr_gear *G, int e)
{
    for (int k = 0; k < G->neng; k++)
        if (G->eng[k] == e) return 1;
    return 0;
}

static void num(sl_buf *b, const char *fmt, double v)
{
    if (isfinite(v)) sl_buf_printf(b, fmt, v);
    else sl_buf_puts(b, "–");
}

static void tables(const tr_desc *t, sl_buf *b)
{
    /* engagement chart + ratios */
    sl_buf_puts(b, "<h3>Engagement chart and ratios</h3>\n<table class=\"compact\">\n<thead><tr>"
                   "<th>gear</th>");
    for (int e = 0; e < t->nelems; e++) {
        sl_buf_puts(b, "<th>");
        esc(b, t->elem[e].name);
        sl_buf_printf(b, "<br><span class=\"small\">%s</span></th>", tr_elem_type_name(t->elem[e].type));
    }
    sl_buf_puts(b, "<th>ratio</th><th>step</th></tr></thead>\n<tbody>\n");
    double rmax = 0, rmin = INFINITY;
    for (int g = 0; g < t->ngears; g++) {
        const tr_gear *G = &t->gear[g];
        sl_buf_puts(b, "<tr><td>");
        esc(b, G->name);
        sl_buf_puts(b, "</td>");
        for (int e = 0; e < t->nelems; e++) sl_buf_puts(b, engaged(G, e) ? "<td>●</td>" : "<td></td>");
        sl_buf_printf(b, "<td class=\"num\">%.4f</td><td class=\"num\">", G->ratio);
        if (g > 0 && G->ratio > 0 && t->gear[g - 1].ratio > 0)
            sl_buf_printf(b, "%.4f", t->gear[g - 1].ratio / G->ratio);
        sl_buf_puts(b, "</td></tr>\n");
        if (G->ratio > 0) rmax = fmax(rmax, G->ratio), rmin = fmin(rmin, G->ratio);
    }
    sl_buf_puts(b, "</tbody>\n</table>\n");
    if (rmax > 0) sl_buf_printf(b, "<p>Spread (largest / smallest forward ratio): %.4f.</p>\n", rmax / rmin);
    /* open-element slip */
    sl_buf_puts(b, "<h3>Open-element slip per unit input speed</h3>\n<table class=\"compact\">\n"
                   "<thead><tr><th>gear</th>");
    for (int e = 0; e < t->nelems; e++) {
        sl_buf_puts(b, "<th>");
        esc(b, t->elem[e].name);
        sl_buf_puts(b, "</th>");
    }
    sl_buf_puts(b, "</tr></thead>\n<tbody>\n");
    for (int g = 0; g < t->ngears; g++) {
        const tr_gear *G = &t->gear[g];
        sl_buf_puts(b, "<tr><td>");
        esc(b, G->name);
        sl_buf_puts(b, "</td>");
        for (int e = 0; e < t->nelems; e++) {
            if (engaged(G, e)) {
                sl_buf_puts(b, "<td>engaged</td>");
                continue;
            }
            int over = t->slip_limit > 0 && fabs(G->slip[e]) > t->slip_limit;
            sl_buf_printf(b, "<td class=\"num%s\">%.4f</td>", over ? " fail" : "", G->slip[e]);
        }
        sl_buf_puts(b, "</tr>\n");
    }
    sl_buf_puts(b, "</tbody>\n</table>\n");
    /* planet spins */
    sl_buf_puts(b, "<h3>Planet spin relative to the carrier per unit input speed</h3>\n"
                   "<table class=\"compact\">\n<thead><tr><th>gear</th>");
    static const char *pn[3][2] = {{"planet", ""}, {"inner", "outer"}, {"short", "long"}};
    for (int s = 0; s < t->nsets; s++)
        for (int k = 0; k < (t->set[s].type == TR_SIMPLE ? 1 : 2); k++) {
            sl_buf_puts(b, "<th>");
            esc(b, t->set[s].name);
            sl_buf_printf(b, ".%s</th>", pn[t->set[s].type][k]);
        }
    sl_buf_puts(b, "</tr></thead>\n<tbody>\n");
    for (int g = 0; g < t->ngears; g++) {
        sl_buf_puts(b, "<tr><td>");
        esc(b, t->gear[g].name);
        sl_buf_puts(b, "</td>");
        for (int s = 0; s < t->nsets; s++)
            for (int k = 0; k < (t->set[s].type == TR_SIMPLE ? 1 : 2); k++) {
                double v = t->gear[g].spin[s][k];
                int over = t->spin_limit > 0 && fabs(v) > t->spin_limit;
                sl_buf_printf(b, "<td class=\"num%s\">%.4f</td>", over ? " fail" : "", v);
            }
        sl_buf_puts(b, "</tr>\n");
    }
    sl_buf_puts(b, "</tbody>\n</table>\n");
}

/* The steady ratios and the shift scorecard of one case from its metrics.json. */
static void scorecard(const tr_desc *t, const char *id, const char *path, sl_buf *b)
{
    sl_err e = {0};
    json *j = json_read(path, &e);
    sl_buf_puts(b, "<h3>Case ");
    esc(b, id);
    sl_buf_puts(b, "</h3>\n");
    if (!j) {
        sl_buf_puts(b, "<p class=\"fail\">");
        esc(b, e.msg);
        sl_buf_puts(b, "</p>\n");
        return;
    }
    const json *g = json_get(j, "gears");
    if (g && g->type == JSON_ARR) {
        sl_buf_puts(b, "<table class=\"compact\">\n<thead><tr><th>gear</th><th>from (s)</th>"
                       "<th>to (s)</th><th>measured ratio</th><th>table</th><th>max deviation "
                       "(%)</th></tr></thead>\n<tbody>\n");
        for (size_t i = 0; i < g->n; i++) {
            const json *r = g->vals[i];
            double v[5] = {NAN, NAN, NAN, NAN, NAN};
            json_get_num(r, "from_s", &v[0]);
            json_get_num(r, "to_s", &v[1]);
            json_get_num(r, "ratio", &v[2]);
            json_get_num(r, "table_ratio", &v[3]);
            json_get_num(r, "max_deviation_pct", &v[4]);
            const char *gn = json_get_str(r, "gear");
            sl_buf_puts(b, "<tr><td>");
            esc(b, gn ? gn : "?");
            sl_buf_puts(b, "</td><td class=\"num\">");
            num(b, "%.3f", v[0]);
            sl_buf_puts(b, "</td><td class=\"num\">");
            num(b, "%.3f", v[1]);
            sl_buf_puts(b, "</td><td class=\"num\">");
            num(b, "%.4f", v[2]);
            sl_buf_puts(b, "</td><td class=\"num\">");
            num(b, "%.4f", v[3]);
            sl_buf_printf(b, "</td><td class=\"num%s\">", v[4] < 0.5 ? "" : " fail");
            num(b, "%.3f", v[4]);
            sl_buf_puts(b, "</td></tr>\n");
        }
        sl_buf_puts(b, "</tbody>\n</table>\n");
    }
    const json *sh = json_get(j, "shifts");
    if (sh && sh->type == JSON_ARR && sh->n) {
        static const struct { const char *key, *head, *fmt; } C[] = {
            {"start_s", "start (s)", "%.3f"}, {"lockup_s", "lock-up (s)", "%.3f"},
            {"duration_s", "duration (s)", "%.3f"}, {"lockup_error_pct", "vs design (%)", "%+.2f"},
            {"torque_phase_s", "torque phase (s)", "%.3f"}, {"inertia_phase_s", "inertia phase (s)", "%.3f"},
            {"overshoot_pct", "output torque overshoot (%)", "%.1f"},
            {"torque_hole_pct", "torque hole (%)", "%.1f"}, {"peak_jerk", "peak jerk", "%.3g"}};
        int nc = (int)(sizeof C / sizeof C[0]);
        sl_buf_puts(b, "<table class=\"compact\">\n<thead><tr><th>shift</th><th>off → on</th>"
                       "<th>class, order</th>");
        for (int c = 0; c < nc; c++) sl_buf_printf(b, "<th>%s</th>", C[c].head);
        sl_buf_puts(b, "<th>friction energy (J)</th></tr></thead>\n<tbody>\n");
        for (size_t i = 0; i < sh->n && (int)i < t->nshifts; i++) {
            const json *r = sh->vals[i];
            const tr_shift *S = &t->shift[i];
            sl_buf_puts(b, "<tr><td>");
            esc(b, t->gear[S->from].name);
            sl_buf_puts(b, "→");
            esc(b, t->gear[S->to].name);
            sl_buf_puts(b, "</td><td>");
            esc(b, t->elem[S->off].name);
            sl_buf_puts(b, " → ");
            esc(b, t->elem[S->on].name);
            char cls[40];
            tr_shift_class(S, cls, sizeof cls);
            sl_buf_printf(b, "</td><td>%s, %s</td>", cls,
                          S->order == TR_INERTIA_FIRST ? "inertia phase first"
                                                       : "torque phase first");
            for (int c = 0; c < nc; c++) {
                double v = NAN;
                json_get_num(r, C[c].key, &v);
                int bad = strcmp(C[c].key, "lockup_error_pct") == 0 && !(fabs(v) < 5);
                sl_buf_printf(b, "<td class=\"num%s\">", bad ? " fail" : "");
                num(b, C[c].fmt, v);
                if (strcmp(C[c].key, "peak_jerk") == 0) {
                    const char *u = json_get_str(r, "peak_jerk_unit");
                    if (u) {
                        sl_buf_puts(b, " ");
                        esc(b, u);
                    }
                }
                sl_buf_puts(b, "</td>");
            }
            sl_buf_puts(b, "<td>");
            const json *fe = json_get(r, "friction_energy_J");
            for (size_t q = 0; fe && fe->type == JSON_OBJ && q < fe->n; q++) {
                if (fe->vals[q]->type != JSON_NUM || fabs(fe->vals[q]->num) < 1) continue;
                esc(b, fe->keys[q]);
                sl_buf_printf(b, " %.0f ", fe->vals[q]->num);
            }
            sl_buf_puts(b, "</td></tr>\n");
        }
        sl_buf_puts(b, "</tbody>\n</table>\n");
    }
    const json *en = json_get(j, "energy");
    double res = NAN, wm = NAN;
    if (en) {
        json_get_num(en, "residual_pct", &res);
        json_get_num(en, "motor_work_J", &wm);
        sl_buf_puts(b, "<p>Energy ledger: motor work ");
        num(b, "%.4g J", wm);
        sl_buf_puts(b, ", residual ");
        num(b, "%.3g %%", res);
        sl_buf_puts(b, " of it.</p>\n");
    }
    json_free(&j);
}

int trrep_html(const scenario *s, const run_case_result *res, const char *outdir,
               const char *img, sl_buf *b, sl_err *e)
{
    const tr_desc *t = s->trans;
    sl_buf_puts(b, "<h2>2. Transmission: ");
    esc(b, t->name);
    sl_buf_puts(b, "</h2>\n");
    sl_buf_printf(b, "<p>%d gearset%s, %d shafts, %d shift elements, %d gears; input shaft ",
                  t->nsets, t->nsets == 1 ? "" : "s", t->nshafts, t->nelems, t->ngears);
    esc(b, t->shaft[t->input].name);
    sl_buf_puts(b, ", output shaft ");
    esc(b, t->shaft[t->output].name);
    sl_buf_puts(b, ".</p>\n");
    if (img) {
        sl_buf_puts(b, "<figure><img src=\"");
        esc(b, img);
        sl_buf_puts(b, "\" alt=\"schematic of the transmission\"><figcaption>Schematic: gearsets "
                       "with their members (top), shafts as coloured lines joining members, "
                       "clutches (plate pairs between two shafts), brakes (plates to the "
                       "housing) and one-way clutches (wedges).</figcaption></figure>\n");
    }
    if (img) {
        char *pp = sl_aprintf("%s/transmission/poses.png", outdir);
        FILE *fp = fopen(pp, "rb");
        if (fp) {
            fclose(fp);
            sl_buf_puts(b, "<figure><img src=\"transmission/poses.png\" alt=\"poses of every "
                           "gearset through the run\"><figcaption>Every gearset through the run "
                           "(one pose in each gear and one in each shift's inertia phase): members "
                           "coloured by shaft as in the schematic, one tick per tooth, the shift "
                           "elements open (grey), slipping (orange) or locked (green).</figcaption>"
                           "</figure>\n");
        }
        free(pp);
    }
    tables(t, b);
    sl_buf_puts(b, "<h3>Shifts: steady ratios and scorecard</h3>\n<p>Each shift's offgoing and "
                   "oncoming elements come from the gear table, the phase order from the shift's "
                   "class: power-on upshifts and power-off downshifts hand the torque over first "
                   "(the torque phase ends when the offgoing element lets go), power-on "
                   "downshifts (kickdown) and power-off upshifts let the offgoing element slip "
                   "first so the input reaches the new synchronous speed (the inertia phase ends "
                   "when the oncoming slip falls below 0.5 rad/s), then hand the torque over. "
                   "Lock-up is the first sample after which the oncoming slip stays below "
                   "0.5 rad/s and the offgoing element carries less than 1 % of its largest "
                   "torque of the shift; torque overshoot and hole are of the output shaft "
                   "torque against its levels after and before the shift.</p>\n");
    for (int c = 0; c < s->ncases; c++) {
        if (!res[c].ok) continue;
        char *p = sl_aprintf("%s/cases/%s/metrics.json", outdir, s->cases[c].id);
        scorecard(t, s->cases[c].id, p, b);
        free(p);
    }
    (void)e;
    return 0;
}

/* ---- the scorecard as a laid-out table (PDF, PNG) ----------------------------- */

int trrep_scorecard_rl(rl *L, const tr_desc *t, const char *metrics_path, double size,
                       sl_err *e)
{
    json *j = json_read(metrics_path, e);
    if (!j) return -1;
    const json *sh = json_get(j, "shifts");
    int n = sh && sh->type == JSON_ARR ? (int)sh->n : 0;
    if (n > t->nshifts) n = t->nshifts;
    enum { NC = 11 };
    static const char *H[NC] = {"shift", "off → on", "order", "lock-up s", "duration s",
                                "torque ph. s", "inertia ph. s", "oversh. %", "torque hole %",
                                "peak jerk", "friction J"};
    static const double F[NC] = {0.07, 0.08, 0.10, 0.08, 0.08, 0.09, 0.09, 0.09, 0.09, 0.11, 0.12};
    static const struct { const char *key, *fmt; } V[] = {
        {"lockup_s", "%.3f"}, {"duration_s", "%.3f"}, {"torque_phase_s", "%.3f"},
        {"inertia_phase_s", "%.3f"}, {"overshoot_pct", "%.1f"}, {"torque_hole_pct", "%.1f"},
        {"peak_jerk", "%.3g"}};
    const char **cells = sl_calloc((size_t)n * NC + 1, sizeof *cells);
    char (*buf)[64] = sl_calloc((size_t)n * NC + 1, sizeof *buf);
    int *sv = sl_calloc((size_t)n + 1, sizeof *sv);
    for (int i = 0; i < n; i++) {
        const json *r = sh->vals[i];
        const tr_shift *S = &t->shift[i];
        char (*c)[64] = buf + (size_t)i * NC;
        snprintf(c[0], 64, "%s→%s", t->gear[S->from].name, t->gear[S->to].name);
        snprintf(c[1], 64, "%s → %s", t->elem[S->off].name, t->elem[S->on].name);
        const char *o = json_get_str(r, "order");
        snprintf(c[2], 64, "%s", o && strcmp(o, "inertia_first") == 0 ? "inertia first"
                                 : "torque first");
        for (int k = 0; k < 7; k++) {
            double v = NAN;
            json_get_num(r, V[k].key, &v);
            if (isfinite(v)) snprintf(c[3 + k], 64, V[k].fmt, v);
            else snprintf(c[3 + k], 64, "n/a");
        }
        const char *u = json_get_str(r, "peak_jerk_unit");
        if (u) {
            size_t l = strlen(c[9]);
            snprintf(c[9] + l, 64 - l, " %s", u);
        }
        double E = 0;
        const json *fe = json_get(r, "friction_energy_J");
        for (size_t q = 0; fe && fe->type == JSON_OBJ && q < fe->n; q++)
            if (fe->vals[q]->type == JSON_NUM) E += fe->vals[q]->num;
        snprintf(c[10], 64, "%.0f", E);
        double err = NAN;
        json_get_num(r, "lockup_error_pct", &err);
        sv[i] = fabs(err) < 5 ? 0 : 2;
        for (int k = 0; k < NC; k++) cells[(size_t)i * NC + (size_t)k] = c[k];
    }
    int drawn = rl_table(L, NC, F, H, cells, n, sv, size);
    free(cells);
    free(buf);
    free(sv);
    json_free(&j);
    return drawn;
}
