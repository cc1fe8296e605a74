/*
** trans_out.c -- the design-review outputs of a transmission description:
** the JSON object of `shiftlab check SCENARIO --json` and the text tables of
** `shiftlab check SCENARIO` (ratios, steps, spread, open-element slips and
** planet spins per unit input speed, geometry and mesh stiffness).
*/
#include "trans.h"

#include <math.h>
#include <string.h>

static const char *wheel_key(int type, int w)
{
    static const char *k[3][TR_NG] = {{"sun", "ring", "planet", NULL, NULL},
                                      {"sun", "ring", "inner", "outer", NULL},
                                      {"sun_small", "ring", "short", "long", "sun_large"}};
    return k[type][w];
}

static const char *shaft_or_housing(const tr_desc *t, int s)
{
    return s >= 0 ? t->shaft[s].name : "housing";
}

static const char *member_name(const tr_desc *t, int i) { return t->mem_name[i]; }
static const char *elem_name(const tr_desc *t, int i) { return t->elem[i].name; }

/* A JSON array of the names of items idx[0..n-1]: ["a", "b"]. */
static void json_names(sl_buf *b, const tr_desc *t, const int *idx, int n,
                       const char *(*name)(const tr_desc *, int))
{
    sl_buf_puts(b, "[");
    for (int k = 0; k < n; k++) {
        if (k) sl_buf_puts(b, ", ");
        sl_json_str(b, name(t, idx[k]));
    }
    sl_buf_puts(b, "]");
}

void tr_json(const tr_desc *t, sl_buf *b)
{
    sl_buf_puts(b, "{\"transmission\": {\"name\": ");
    sl_json_str(b, t->name);
    sl_buf_puts(b, ", \"input\": ");
    sl_json_str(b, t->shaft[t->input].name);
    sl_buf_puts(b, ", \"output\": ");
    sl_json_str(b, t->shaft[t->output].name);
    sl_buf_puts(b, ",\n  \"gearsets\": [");
    for (int i = 0; i < t->nsets; i++) {
        const tr_gearset *G = &t->set[i];
        sl_buf_puts(b, i ? ",\n    {\"name\": " : "\n    {\"name\": ");
        sl_json_str(b, G->name);
        sl_buf_puts(b, ", \"type\": ");
        sl_json_str(b, tr_type_name(G->type));
        sl_buf_puts(b, ", \"teeth\": {");
        int first = 1;
        static const int order[TR_NG] = {TR_G_SUN, TR_G_SUNL, TR_G_RING, TR_G_P1, TR_G_P2};
        for (int k = 0; k < TR_NG; k++) {
            int w = order[k];
            const char *key = wheel_key(G->type, w);
            if (!key || !G->z[w]) continue;
            sl_buf_printf(b, "%s\"%s\": %d", first ? "" : ", ", key, G->z[w]);
            first = 0;
        }
        sl_buf_puts(b, "}, \"members\": ");
        json_names(b, t, G->member, G->nmem, member_name);
        sl_buf_puts(b, "}");
    }
    sl_buf_puts(b, "],\n  \"shafts\": [");
    for (int i = 0; i < t->nshafts; i++) {
        const tr_shaft *S = &t->shaft[i];
        sl_buf_puts(b, i ? ",\n    {\"name\": " : "\n    {\"name\": ");
        sl_json_str(b, S->name);
        sl_buf_puts(b, ", \"members\": ");
        json_names(b, t, S->mem, S->nmem, member_name);
        sl_buf_puts(b, "}");
    }
    sl_buf_puts(b, "],\n  \"elements\": [");
    for (int i = 0; i < t->nelems; i++) {
        const tr_element *E = &t->elem[i];
        sl_buf_puts(b, i ? ",\n    {\"name\": " : "\n    {\"name\": ");
        sl_json_str(b, E->name);
        sl_buf_puts(b, ", \"type\": ");
        sl_json_str(b, tr_elem_type_name(E->type));
        sl_buf_puts(b, ", \"between\": [");
        sl_json_str(b, shaft_or_housing(t, E->a));
        sl_buf_puts(b, ", ");
        sl_json_str(b, shaft_or_housing(t, E->b));
        sl_buf_puts(b, "]}");
    }
    sl_buf_puts(b, "],\n  \"gears\": [");
    for (int g = 0; g < t->ngears; g++) {
        const tr_gear *G = &t->gear[g];
        sl_buf_puts(b, g ? ",\n    {\"name\": " : "\n    {\"name\": ");
        sl_json_str(b, G->name);
        sl_buf_puts(b, ", \"engaged\": ");
        json_names(b, t, G->eng, G->neng, elem_name);
        sl_buf_puts(b, ", \"ratio\": ");
        sl_json_num(b, G->ratio);
        sl_buf_puts(b, ", \"open_slip_per_input\": {");
        int first = 1;
        for (int e = 0; e < t->nelems; e++) {
            int engaged = 0;
            for (int k = 0; k < G->neng; k++) engaged |= G->eng[k] == e;
            if (engaged) continue;
            sl_buf_puts(b, first ? "" : ", ");
            sl_json_str(b, t->elem[e].name);
            sl_buf_puts(b, ": ");
            sl_json_num(b, G->slip[e]);
            first = 0;
        }
        sl_buf_puts(b, "}}");
    }
    sl_buf_puts(b, "]\n}}\n");
}

void tr_report_text(const tr_desc *t, sl_buf *b)
{
    sl_buf_printf(b, "transmission %s: input %s, output %s; %d gearset%s, %d shafts, %d "
                  "elements, %d gears\n", t->name, t->shaft[t->input].name,
                  t->shaft[t->output].name, t->nsets, t->nsets == 1 ? "" : "s", t->nshafts,
                  t->nelems, t->ngears);
    sl_buf_puts(b, "\ngearsets (ISO 6336-1 Method B mesh stiffness c_gamma_alpha, contact ratio):\n");
    for (int i = 0; i < t->nsets; i++) {
        const tr_gearset *G = &t->set[i];
        sl_buf_printf(b, "  %-8s %-13s", G->name, tr_type_name(G->type));
        for (int w = 0; w < TR_NG; w++)
            if (G->z[w]) sl_buf_printf(b, " %s %d", wheel_key(G->type, w), G->z[w]);
        sl_buf_printf(b, ", %d planets, m %g mm, b %g mm\n", G->planets, G->module_mm, G->face_mm);
        for (int k = 0; k < G->nmesh; k++)
            sl_buf_printf(b, "           mesh %s-%s: a_w %.3f mm, eps_alpha %.3f, c_ga %.2f "
                          "N/(mm*um), k %.3e N/m\n", wheel_key(G->type, G->mesh_a[k]),
                          wheel_key(G->type, G->mesh_b[k]), G->mesh[k].aw_mm,
                          G->mesh[k].eps_alpha, G->mesh[k].cga, G->mesh[k].k_lin);
    }
    sl_buf_puts(b, "\nengagement chart (X engaged):\n  gear ");
    for (int e = 0; e < t->nelems; e++) sl_buf_printf(b, " %6.6s", t->elem[e].name);
    sl_buf_puts(b, "     ratio    step\n");
    double maxr = 0, minr = INFINITY;
    for (int g = 0; g < t->ngears; g++) {
        const tr_gear *G = &t->gear[g];
        sl_buf_printf(b, "  %-4s ", G->name);
        for (int e = 0; e < t->nelems; e++) {
            int en = 0;
            for (int k = 0; k < G->neng; k++) en |= G->eng[k] == e;
            sl_buf_printf(b, " %6s", en ? "X" : ".");
        }
        sl_buf_printf(b, "  %8.4f", G->ratio);
        if (g > 0 && G->ratio > 0 && t->gear[g - 1].ratio > 0)
            sl_buf_printf(b, "  %6.4f", t->gear[g - 1].ratio / G->ratio);
        sl_buf_puts(b, "\n");
        if (G->ratio > 0) {
            maxr = fmax(maxr, G->ratio);
            minr = fmin(minr, G->ratio);
        }
    }
    if (maxr > 0) sl_buf_printf(b, "  spread %.4f\n", maxr / minr);
    sl_buf_puts(b, "\nopen-element slip per unit input speed (engaged: -):\n  gear ");
    for (int e = 0; e < t->nelems; e++) sl_buf_printf(b, " %8.8s", t->elem[e].name);
    sl_buf_puts(b, "\n");
    int warn = 0;
    for (int g = 0; g < t->ngears; g++) {
        const tr_gear *G = &t->gear[g];
        sl_buf_printf(b, "  %-4s ", G->name);
        for (int e = 0; e < t->nelems; e++) {
            int en = 0;
            for (int k = 0; k < G->neng; k++) en |= G->eng[k] == e;
            int over = !en && t->slip_limit > 0 && fabs(G->slip[e]) > t->slip_limit;
            warn += over;
            if (en) sl_buf_printf(b, " %8s", "-");
            else sl_buf_printf(b, " %7.4f%s", G->slip[e], over ? "!" : " ");
        }
        sl_buf_puts(b, "\n");
    }
    sl_buf_puts(b, "\nplanet spin relative to the carrier per unit input speed:\n  gear ");
    for (int i = 0; i < t->nsets; i++) {
        const tr_gearset *G = &t->set[i];
        for (int k = 0; k < (G->type == TR_SIMPLE ? 1 : 2); k++) {
            char nm[48];
            snprintf(nm, sizeof nm, "%s.%s", G->name, wheel_key(G->type, k ? TR_G_P2 : TR_G_P1));
            sl_buf_printf(b, " %12.12s", nm);
        }
    }
    sl_buf_puts(b, "\n");
    for (int g = 0; g < t->ngears; g++) {
        const tr_gear *G = &t->gear[g];
        sl_buf_printf(b, "  %-4s ", G->name);
        for (int i = 0; i < t->nsets; i++)
            for (int k = 0; k < (t->set[i].type == TR_SIMPLE ? 1 : 2); k++) {
                int over = t->spin_limit > 0 && fabs(G->spin[i][k]) > t->spin_limit;
                warn += over;
                sl_buf_printf(b, " %11.4f%s", G->spin[i][k], over ? "!" : " ");
            }
        sl_buf_puts(b, "\n");
    }
    if (warn)
        sl_buf_printf(b, "\nwarning: %d value%s beyond the [transmission] slip/spin warning "
                      "limits (marked !)\n", warn, warn == 1 ? "" : "s");
    if (t->nshifts) {
        sl_buf_puts(b, "\nshifts (offgoing -> oncoming, from the gear table; class and phase "
                       "order):\n");
        for (int i = 0; i < t->nshifts; i++) {
            const tr_shift *S = &t->shift[i];
            char cls[40];
            tr_shift_class(S, cls, sizeof cls);
            sl_buf_printf(b, "  %s>%s at %g s over %g s: %s (%s) -> %s; %s, %s%s\n",
                          t->gear[S->from].name, t->gear[S->to].name, S->start, S->duration,
                          t->elem[S->off].name,
                          t->elem[S->off].type == TR_OWC ? "overruns" : "released",
                          t->elem[S->on].name, cls, tr_order_name(S->order),
                          S->order_given ? " (given)" : "");
        }
    }
}
