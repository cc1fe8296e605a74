/*
** figures_spec.c -- phase 1 of figures.c: the key tables, value parsing
** and validation of every [figure.NAME] section into an fspec (errors name
** file, line and key; nothing is read yet).
*/
#include "figures_impl.h"

#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <pango/pango.h>

#include "csv.h"
#include "gearbox.h"
#include "netrun.h"
#include "plot.h"
#include "rundir.h"
#include "trans.h"
#include "trans_run.h"

/* {============================== key tables =============================== */

static const char *const PANEL_KEYS[NPK] = {
    "title", "cases", "signals", "labels", "xlabel", "ylabel", "xlim", "ylim",
    "inset", "inset_loc", "legend", "grid", "vline", "letter"};

static const char *const FIG_KEYS[NFK] = {"caption", "panels", "size"};

static const struct {
    const char *name;
    plot_loc loc;
} LOCS[] = {{"auto", PLOT_LOC_AUTO},           {"upper right", PLOT_LOC_UPPER_RIGHT},
            {"upper left", PLOT_LOC_UPPER_LEFT}, {"lower left", PLOT_LOC_LOWER_LEFT},
            {"lower right", PLOT_LOC_LOWER_RIGHT}, {"outside", PLOT_LOC_OUTSIDE_RIGHT},
            {"none", PLOT_LOC_NONE}};
#define NLOCS ((int)(sizeof LOCS / sizeof LOCS[0]))

/* Axis-label markup of the known trajectory columns (fallback: the name). */
static const struct {
    const char *col, *axis, *legend;
} PRETTY[] = {
    {"time_s", "t (s)", "time"},
    {"input_rad_s", "ω<sub>in</sub> (rad/s)", "input"},
    {"sun_rad_s", "ω<sub>s</sub> (rad/s)", "sun"},
    {"planet1_rad_s", "ω<sub>P1</sub> (rad/s)", "P1"},
    {"planet2_rad_s", "ω<sub>P2</sub> (rad/s)", "P2"},
    {"carrier_rad_s", "ω<sub>c</sub> (rad/s)", "carrier"},
    {"ring_rad_s", "ω<sub>r</sub> (rad/s)", "ring"},
    {"output_rad_s", "ω<sub>out</sub> (rad/s)", "output"},
    {"output_accel_rad_s2", "dω<sub>out</sub>/dt (rad/s²)", "output acceleration"},
    {"input_torque_Nm", "T<sub>in</sub> (N·m)", "input torque"},
    {"clutch_torque_Nm", "T<sub>cl</sub> (N·m)", "clutch torque"},
    {"owc_torque_Nm", "T<sub>owc</sub> (N·m)", "one-way clutch torque"},
    {"clutch_slip_rad_s", "Δω<sub>cl</sub> (rad/s)", "clutch slip"},
    {"clutch_capacity_Nm", "T<sub>cap</sub> (N·m)", "clutch capacity"},
    {"output_shaft_torque_Nm", "T<sub>out</sub> (N·m)", "output shaft torque"},
    {"mesh1_force_N", "F<sub>m1</sub> (N)", "mesh 1 force"},
    {"mesh2_force_N", "F<sub>m2</sub> (N)", "mesh 2 force"},
    {"mesh3_force_N", "F<sub>m3</sub> (N)", "mesh 3 force"},
};
#define NPRETTY ((int)(sizeof PRETTY / sizeof PRETTY[0]))

const char *const *fig_cols = GB_COLUMNS;
int fig_ncols = GB_NCOLS;
static char **nl_cols; /* the netlist's, when fig_cols points here */

/* The column names of the first readable cases/ID/trajectory.csv header of
** run_dir into a heap array (*n entries), or NULL. */
static char **header_columns(const char *run_dir, const scenario *s, int *n)
{
    for (int i = 0; run_dir && i < s->ncases; i++) {
        char *p = sl_aprintf("%s/cases/%s/trajectory.csv", run_dir, s->cases[i].id);
        struct stat sb;
        FILE *fp = stat(p, &sb) == 0 && S_ISREG(sb.st_mode) ? fopen(p, "rb") : NULL;
        free(p);
        if (!fp) continue;
        char line[16384];
        char *ok = fgets(line, sizeof line, fp);
        fclose(fp);
        if (!ok || !strchr(line, '\n')) continue;
        /* our writers' headers: plain names separated by commas */
        line[strcspn(line, "\r\n")] = 0;
        int nc = 1;
        for (const char *q = line; *q; q++) nc += *q == ',';
        if (nc > FIG_MAX_COLS || strncmp(line, "time_s,", 7) != 0) continue;
        char **v = sl_calloc((size_t)nc, sizeof *v);
        char *save = NULL;
        int k = 0;
        for (char *tok = strtok_r(line, ",", &save); tok && k < nc; tok = strtok_r(NULL, ",", &save))
            v[k++] = sl_strdup(tok);
        *n = k;
        return v;
    }
    return NULL;
}

int fig_set_columns(const scenario *s, sl_err *e)
{
    return fig_set_columns_run(s, NULL, e);
}

int fig_set_columns_run(const scenario *s, const char *run_dir, sl_err *e)
{
    if (nl_cols) {
        for (int i = 0; i < fig_ncols; i++) free(nl_cols[i]);
        free(nl_cols);
        nl_cols = NULL;
    }
    fig_cols = GB_COLUMNS;
    fig_ncols = GB_NCOLS;
    if (s && s->trans) { /* a transmission description: its trajectory columns */
        int n = 0;
        trun_columns(s->trans, &nl_cols, &n);
        for (int i = FIG_MAX_COLS; i < n; i++) free(nl_cols[i]); /* cannot be named */
        if (n > FIG_MAX_COLS) n = FIG_MAX_COLS;
        fig_cols = (const char *const *)nl_cols;
        fig_ncols = n;
        return 0;
    }
    char *path = s ? netrun_netlist_path(s) : NULL;
    if (!path) return 0;
    /* a run directory's own trajectories say what they hold (the netlist
    ** named by its scenario.ini is relative to where the run was made) */
    int nh = 0;
    char **hc = header_columns(run_dir, s, &nh);
    if (hc) {
        free(path);
        nl_cols = hc;
        fig_cols = (const char *const *)nl_cols;
        fig_ncols = nh;
        return 0;
    }
    nl_model *m = netrun_load(s, path, e);
    free(path);
    if (!m) return -1;
    int n = nl_nout(m) + 1;
    if (n > FIG_MAX_COLS) {
        nl_free(&m);
        return sl_seterr(e, SL_EXIT_INPUT, "figures: the netlist has %d out columns; figures "
                         "draw from at most %d", n - 1, FIG_MAX_COLS - 1);
    }
    nl_cols = sl_calloc((size_t)n, sizeof *nl_cols);
    nl_cols[0] = sl_strdup("time_s");
    for (int j = 1; j < n; j++) nl_cols[j] = sl_strdup(nl_out_name(m, j - 1));
    nl_free(&m);
    fig_cols = (const char *const *)nl_cols;
    fig_ncols = n;
    return 0;
}

const char *fig_pretty(int col, int axis)
{
    for (int i = 0; i < NPRETTY; i++)
        if (strcmp(PRETTY[i].col, fig_cols[col]) == 0)
            return axis ? PRETTY[i].axis : PRETTY[i].legend;
    return fig_cols[col];
}

/* The candidate closest to w by edit distance, or NULL when none is close. */
static const char *closest(const char *w, const char *const *cand, int n)
{
    const char *best = NULL;
    int bd = 1 << 30;
    int lim = (int)strlen(w) / 3 + 1;
    if (lim < 2) lim = 2;
    for (int i = 0; i < n; i++) {
        int d = sl_edit_distance(w, cand[i]);
        if (d < bd) bd = d, best = cand[i];
    }
    return bd <= lim ? best : NULL;
}

/* " (did you mean 'x'?)" or "" into buf. */
void fig_hint(char *buf, size_t n, const char *w, const char *const *cand, int ncand)
{
    const char *c = closest(w, cand, ncand);
    if (c)
        snprintf(buf, n, " (did you mean '%s'?)", c);
    else
        buf[0] = 0;
}

/* }========================================================================= */

/* {============================ value parsing ============================== */

static char *trim(char *s)
{
    while (*s == ' ' || *s == '\t') s++;
    size_t n = strlen(s);
    while (n > 0 && (s[n - 1] == ' ' || s[n - 1] == '\t')) s[--n] = 0;
    return s;
}

/* Splits a comma list into at most MAX_ITEMS trimmed heap strings; an item in
** double quotes may hold commas. Returns the count, or -1 for an empty item,
** an unterminated quote or too many items (*why says which). */
static int split_list(const char *v, char **items, const char **why)
{
    int n = 0;
    const char *p = v;
    for (;;) {
        while (*p == ' ' || *p == '\t') p++;
        char *it;
        if (*p == '"') {
            const char *q = strchr(p + 1, '"');
            if (!q) {
                *why = "unterminated quote";
                goto fail;
            }
            it = sl_strndup(p + 1, (size_t)(q - p - 1));
            p = q + 1;
            while (*p == ' ' || *p == '\t') p++;
            if (*p && *p != ',') {
                free(it);
                *why = "text after a quoted item";
                goto fail;
            }
        } else {
            const char *q = strchr(p, ',');
            size_t len = q ? (size_t)(q - p) : strlen(p);
            char *tmp = sl_strndup(p, len);
            it = sl_strdup(trim(tmp));
            free(tmp);
            p += len;
            if (!it[0]) {
                free(it);
                *why = "empty item in the list";
                goto fail;
            }
        }
        if (n == MAX_ITEMS) {
            free(it);
            *why = "too many items (at most 64)";
            goto fail;
        }
        items[n++] = it;
        if (*p != ',') break;
        p++;
    }
    return n;
fail:
    for (int i = 0; i < n; i++) free(items[i]);
    return -1;
}

void fig_free_items(char **items, int n)
{
    for (int i = 0; i < n; i++) free(items[i]);
}

static int parse_num(const char *s, double *v)
{
    char *end;
    errno = 0;
    *v = strtod(s, &end);
    if (end == s || errno == ERANGE || !isfinite(*v)) return -1;
    while (*end == ' ' || *end == '\t') end++;
    return *end ? -1 : 0;
}

/* "a, b, ..." of exactly `want` numbers (or between lo_n and hi_n). */
static int parse_nums(const char *v, double *out, int lo_n, int hi_n, int *got)
{
    char *it[MAX_ITEMS];
    const char *why;
    int n = split_list(v, it, &why);
    if (n < 0) return -1;
    int rc = n >= lo_n && n <= hi_n ? 0 : -1;
    for (int i = 0; i < n && rc == 0; i++)
        if (parse_num(it[i], &out[i])) rc = -1;
    fig_free_items(it, n);
    if (got) *got = n;
    return rc;
}

/* "RxC" (also "R x C", "RXC") into rows, cols. */
static int parse_grid(const char *v, double *a, double *b)
{
    char buf[64];
    snprintf(buf, sizeof buf, "%s", v);
    char *x = strpbrk(buf, "xX×");
    if (!x) return -1;
    *x = 0;
    char *rest = x + 1;
    if ((unsigned char)*rest == 0x97) rest++; /* the second byte of U+00D7 */
    return parse_num(trim(buf), a) || parse_num(trim(rest), b) ? -1 : 0;
}

/* Copies src into dst[n], truncating; always NUL-terminates (n > 0). */
void fig_copy_str(char *dst, size_t n, const char *src)
{
    size_t k = strlen(src);
    if (k >= n) k = n - 1;
    memcpy(dst, src, k);
    dst[k] = 0;
}

static int ieq(const char *a, const char *b)
{
    return strcasecmp(a, b) == 0;
}

/* }========================================================================= */

/* {============================ figure specs =============================== */




void fig_spec_free(fspec *f)
{
    free(f->title);
    free(f->caption);
    for (int i = 0; i < FIG_MAX_PANELS; i++) {
        pspec *p = &f->p[i];
        free(p->title);
        free(p->xlabel);
        free(p->ylabel);
        free(p->letter);
        for (int k = 0; k < p->ns; k++) free(p->ser[k].label);
        free(p->ser);
    }
    memset(f, 0, sizeof *f);
}

/* "file:line: figure.NAME.key: " written by the caller's format. */
static int kv_err(sl_err *e, const sc_kv *kv, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static int kv_err(sl_err *e, const sc_kv *kv, const char *fmt, ...)
{
    char msg[800];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (kv->line <= 0) /* from the command line: "--set figure.x.key: ...", no line */
        return sl_seterr(e, SL_EXIT_INPUT, "%s %s.%s: %s", kv->file, kv->section, kv->key, msg);
    return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: %s.%s: %s", kv->file, kv->line, kv->section,
                     kv->key, msg);
}

static int check_markup(const sc_kv *kv, const char *text, sl_err *e)
{
    GError *err = NULL;
    if (pango_parse_markup(text, -1, 0, NULL, NULL, NULL, &err)) return 0;
    kv_err(e, kv, "invalid markup: %s", err ? err->message : "?");
    if (err) g_error_free(err);
    return -1;
}

/* Candidate names for "unknown case" hints: ids then groups. */
static int case_names(const scenario *s, const char **out, int max)
{
    int n = 0;
    for (int i = 0; i < s->ncases && n < max; i++) out[n++] = s->cases[i].id;
    for (int i = 0; i < s->ncases && n < max; i++) {
        int seen = 0;
        for (int j = 0; j < i; j++) seen |= strcmp(s->cases[j].group, s->cases[i].group) == 0;
        if (!seen && s->cases[i].group[0]) out[n++] = s->cases[i].group;
    }
    return n;
}

/* Resolves "cases" into case indices (ids first, then group names). */
static int resolve_cases(const scenario *s, const sc_kv *kv, int *idx, int *nidx, sl_err *e)
{
    char *it[MAX_ITEMS];
    const char *why;
    int n = split_list(kv->value, it, &why);
    if (n < 0) return kv_err(e, kv, "%s", why);
    int m = 0, rc = 0;
    for (int i = 0; i < n && rc == 0; i++) {
        int found = 0;
        for (int c = 0; c < s->ncases && !found; c++)
            if (strcmp(s->cases[c].id, it[i]) == 0) {
                if (m < MAX_ITEMS) idx[m++] = c;
                found = 1;
            }
        for (int c = 0; c < s->ncases && !found; c++)
            if (strcmp(s->cases[c].group, it[i]) == 0) {
                for (int d = c; d < s->ncases; d++)
                    if (strcmp(s->cases[d].group, it[i]) == 0 && m < MAX_ITEMS) idx[m++] = d;
                found = 1;
            }
        if (!found) {
            const char **cand = sl_malloc(sizeof *cand * (size_t)(2 * s->ncases + 1));
            int nc = case_names(s, cand, 2 * s->ncases);
            char h[160];
            fig_hint(h, sizeof h, it[i], cand, nc);
            free(cand);
            rc = kv_err(e, kv, "unknown case '%s'%s", it[i], h);
        }
    }
    fig_free_items(it, n);
    *nidx = m;
    return rc;
}

static int resolve_signals(const sc_kv *kv, int *cols, int *ncols, sl_err *e)
{
    char *it[MAX_ITEMS];
    const char *why;
    int n = split_list(kv->value, it, &why);
    if (n < 0) return kv_err(e, kv, "%s", why);
    int rc = 0;
    for (int i = 0; i < n && rc == 0; i++) {
        cols[i] = -1;
        for (int c = 0; c < fig_ncols; c++)
            if (strcmp(fig_cols[c], it[i]) == 0) cols[i] = c;
        if (cols[i] < 0) {
            char h[160];
            fig_hint(h, sizeof h, it[i], fig_cols, fig_ncols);
            rc = kv_err(e, kv, "unknown signal '%s'%s (signals are trajectory.csv columns)", it[i],
                        h);
        }
    }
    fig_free_items(it, n);
    *ncols = n;
    return rc;
}

/* A position name among the first n of LOCS into *out (AUTO when kv is NULL). */
static int parse_loc(const sc_kv *kv, int n, plot_loc *out, sl_err *e)
{
    *out = PLOT_LOC_AUTO;
    if (!kv) return 0;
    const char *names[NLOCS] = {0};
    for (int i = 0; i < n; i++) {
        names[i] = LOCS[i].name;
        if (ieq(kv->value, LOCS[i].name)) {
            *out = LOCS[i].loc;
            return 0;
        }
    }
    char h[160], list[200] = "";
    fig_hint(h, sizeof h, kv->value, names, n);
    for (int i = 0; i < n; i++) {
        strcat(list, i ? ", " : "");
        strcat(list, names[i]);
    }
    return kv_err(e, kv, "unknown position '%s'%s (%s)", kv->value, h, list);
}

/* Parses the effective keys of panel pi of f. */
static int build_panel(const scenario *s, fspec *f, int pi, sl_err *e)
{
    pspec *p = &f->p[pi];
    const sc_kv *const *kv = p->kv;
    int npanels = f->rows * f->cols;

    if (!kv[PK_CASES] || !kv[PK_SIGNALS]) {
        const char *miss = !kv[PK_CASES] ? "cases" : "signals";
        if (npanels > 1)
            return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: %s.%c.%s: missing (panel %c has no %s)",
                             f->first->file, f->first->line, f->first->section, 'a' + pi, miss,
                             'a' + pi, miss);
        return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: %s.%s: missing", f->first->file,
                         f->first->line, f->first->section, miss);
    }
    int ci[MAX_ITEMS], cols[MAX_ITEMS], nc = 0, nsig = 0;
    if (resolve_cases(s, kv[PK_CASES], ci, &nc, e)) return -1;
    if (resolve_signals(kv[PK_SIGNALS], cols, &nsig, e)) return -1;
    if (nc * nsig > MAX_ITEMS)
        return kv_err(e, kv[PK_SIGNALS], "%d cases x %d signals is more than %d series", nc, nsig,
                      MAX_ITEMS);
    p->ns = nc * nsig;
    p->ser = sl_calloc((size_t)p->ns, sizeof *p->ser);
    for (int a = 0; a < nc; a++)
        for (int b = 0; b < nsig; b++) {
            sspec *q = &p->ser[a * nsig + b];
            q->ci = ci[a];
            q->col = cols[b];
            if (p->ns == 1)
                q->label = NULL;
            else if (nsig == 1)
                q->label = sl_strdup(s->cases[ci[a]].id);
            else if (nc == 1)
                q->label = sl_strdup(fig_pretty(cols[b], 0));
            else
                q->label = sl_aprintf("%s: %s", s->cases[ci[a]].id, fig_pretty(cols[b], 0));
        }
    if (kv[PK_LABELS]) {
        char *it[MAX_ITEMS];
        const char *why;
        int n = split_list(kv[PK_LABELS]->value, it, &why);
        if (n < 0) return kv_err(e, kv[PK_LABELS], "%s", why);
        if (n != p->ns) {
            fig_free_items(it, n);
            return kv_err(e, kv[PK_LABELS], "%d label%s for %d series (%d case%s x %d signal%s)",
                          n, n == 1 ? "" : "s", p->ns, nc, nc == 1 ? "" : "s", nsig,
                          nsig == 1 ? "" : "s");
        }
        for (int i = 0; i < n; i++) {
            free(p->ser[i].label);
            p->ser[i].label = it[i];
            if (check_markup(kv[PK_LABELS], it[i], e)) {
                for (int j = i + 1; j < n; j++) free(it[j]);
                return -1;
            }
        }
    }
    /* texts */
    const sc_kv *tk = kv[PK_TITLE] ? kv[PK_TITLE] : (npanels == 1 ? f->kv_title : NULL);
    if (tk) {
        if (check_markup(tk, tk->value, e)) return -1;
        p->title = sl_strdup(tk->value);
    }
    if (kv[PK_XLABEL]) {
        if (check_markup(kv[PK_XLABEL], kv[PK_XLABEL]->value, e)) return -1;
        p->xlabel = sl_strdup(kv[PK_XLABEL]->value);
    } else {
        p->xlabel = sl_strdup("t (s)");
    }
    if (kv[PK_YLABEL]) {
        if (check_markup(kv[PK_YLABEL], kv[PK_YLABEL]->value, e)) return -1;
        p->ylabel = sl_strdup(kv[PK_YLABEL]->value);
    } else {
        int same = 1;
        for (int b = 1; b < nsig; b++) same &= cols[b] == cols[0];
        p->ylabel = sl_strdup(same ? fig_pretty(cols[0], 1) : "");
    }
    if (kv[PK_LETTER]) {
        if (check_markup(kv[PK_LETTER], kv[PK_LETTER]->value, e)) return -1;
        p->letter = sl_strdup(kv[PK_LETTER]->value);
    } else if (npanels > 1) {
        p->letter = sl_aprintf("(%c)", 'a' + pi);
    }
    /* limits */
    const int lim_keys[2] = {PK_XLIM, PK_YLIM};
    for (int k = 0; k < 2; k++) {
        const sc_kv *l = kv[lim_keys[k]];
        if (!l || ieq(l->value, "auto")) continue;
        double *d = k ? p->ylim : p->xlim;
        if (parse_nums(l->value, d, 2, 2, NULL) || !(d[0] < d[1]))
            return kv_err(e, l, "expected \"lo, hi\" with lo < hi, or auto (got '%s')", l->value);
        if (k)
            p->ylim_set = 1;
        else
            p->xlim_set = 1;
    }
    if (kv[PK_INSET] && !ieq(kv[PK_INSET]->value, "none")) {
        int got = 0;
        p->inset[2] = p->inset[3] = NAN;
        if (parse_nums(kv[PK_INSET]->value, p->inset, 2, 4, &got) || got == 3 ||
            !(p->inset[0] < p->inset[1]) || (got == 4 && !(p->inset[2] < p->inset[3])))
            return kv_err(e, kv[PK_INSET],
                          "expected \"x0, x1\" or \"x0, x1, y0, y1\" with x0 < x1 and y0 < y1, or "
                          "none (got '%s')", kv[PK_INSET]->value);
        p->inset_set = 1;
    }
    if (parse_loc(kv[PK_LEGEND], NLOCS, &p->legend, e) ||
        parse_loc(kv[PK_INSET_LOC], NLOCS - 2, &p->inset_loc, e)) /* insets: corners or auto */
        return -1;
    p->grid = 1;
    if (kv[PK_GRID]) {
        const char *v = kv[PK_GRID]->value;
        if (ieq(v, "on") || ieq(v, "yes") || ieq(v, "true") || ieq(v, "1"))
            p->grid = 1;
        else if (ieq(v, "off") || ieq(v, "no") || ieq(v, "false") || ieq(v, "0"))
            p->grid = 0;
        else
            return kv_err(e, kv[PK_GRID], "expected on or off (got '%s')", v);
    }
    p->vmode = 0;
    if (kv[PK_VLINE]) {
        const char *v = kv[PK_VLINE]->value;
        if (ieq(v, "shift"))
            p->vmode = 0;
        else if (ieq(v, "none"))
            p->vmode = 1;
        else if (parse_nums(v, p->v, 1, MAX_VLINES, &p->nv) == 0)
            p->vmode = 2;
        else
            return kv_err(e, kv[PK_VLINE], "expected shift, none or up to %d times (got '%s')",
                          MAX_VLINES, v);
    }
    return 0;
}

/* Parses section figure.NAME (records kv[0..nkv) of s in that section). */
int fig_spec_parse(const scenario *s, const char *section, fspec *f, sl_err *e)
{
    memset(f, 0, sizeof *f);
    fig_copy_str(f->name, sizeof f->name, section + 7);
    f->rows = f->cols = 1;
    f->w_in = FIG_DEFAULT_WIDTH_IN;
    f->h_in = FIG_DEFAULT_HEIGHT_IN;
    const sc_kv *fig_pk[NPK] = {0};
    /* candidate keys for hints: figure keys and panel keys */
    const char *cand[NFK + NPK];
    for (int i = 0; i < NFK; i++) cand[i] = FIG_KEYS[i];
    for (int i = 0; i < NPK; i++) cand[NFK + i] = PANEL_KEYS[i];

    /* pass 1: figure-level keys (later records replace earlier ones) */
    for (int i = 0; i < s->nkv; i++) {
        const sc_kv *kv = &s->kv[i];
        if (strcmp(kv->section, section)) continue;
        if (!f->first) f->first = kv;
        const char *k = kv->key;
        if (k[0] >= 'a' && k[0] <= 'z' && k[1] == '.') continue;
        int found = 0;
        for (int j = 0; j < NFK; j++)
            if (strcmp(k, FIG_KEYS[j]) == 0) f->fkv[j] = kv, found = 1;
        for (int j = 0; j < NPK; j++)
            if (strcmp(k, PANEL_KEYS[j]) == 0) fig_pk[j] = kv, found = 1;
        if (!found) {
            char h[160];
            fig_hint(h, sizeof h, k, cand, NFK + NPK);
            if (!h[0] && strchr(k, '.'))
                snprintf(h, sizeof h, " (panel keys are a letter, a dot and a key: a.cases)");
            return kv_err(e, kv, "unknown figure key%s", h);
        }
    }
    if (!f->first) return sl_seterr(e, SL_EXIT_INPUT, "[%s]: empty figure section", section);
    f->kv_title = fig_pk[PK_TITLE];
    if (f->fkv[FK_PANELS]) {
        double r, c;
        const sc_kv *kv = f->fkv[FK_PANELS];
        if (parse_grid(kv->value, &r, &c) || r < 1 || c < 1 || r != floor(r) || c != floor(c) ||
            r > 8 || c > 8 || r * c > FIG_MAX_PANELS)
            return kv_err(e, kv, "expected \"RxC\" with 1..8 rows and columns and at most %d "
                          "panels (got '%s')", FIG_MAX_PANELS, kv->value);
        f->rows = (int)r;
        f->cols = (int)c;
    }
    if (f->fkv[FK_SIZE]) {
        const sc_kv *kv = f->fkv[FK_SIZE];
        if (parse_grid(kv->value, &f->w_in, &f->h_in) || !(f->w_in >= 1 && f->w_in <= 40) ||
            !(f->h_in >= 1 && f->h_in <= 40))
            return kv_err(e, kv, "expected \"WxH\" in inches, 1..40 each (got '%s')", kv->value);
    }
    int np = f->rows * f->cols;
    for (int pi = 0; pi < np; pi++) memcpy(f->p[pi].kv, fig_pk, sizeof fig_pk);
    /* pass 2: panel keys */
    for (int i = 0; i < s->nkv; i++) {
        const sc_kv *kv = &s->kv[i];
        if (strcmp(kv->section, section)) continue;
        const char *k = kv->key;
        if (!(k[0] >= 'a' && k[0] <= 'z' && k[1] == '.')) continue;
        int pi = k[0] - 'a';
        if (pi >= np)
            return kv_err(e, kv, "panel '%c' is outside the %dx%d layout (panels a..%c)", k[0],
                          f->rows, f->cols, 'a' + np - 1);
        int found = 0;
        for (int j = 0; j < NPK; j++)
            if (strcmp(k + 2, PANEL_KEYS[j]) == 0) f->p[pi].kv[j] = kv, found = 1;
        if (!found) {
            char h[160];
            fig_hint(h, sizeof h, k + 2, PANEL_KEYS, NPK);
            return kv_err(e, kv, "unknown panel key '%s'%s", k + 2, h);
        }
    }
    if (f->kv_title) {
        if (check_markup(f->kv_title, f->kv_title->value, e)) return -1;
        f->title = sl_strdup(f->kv_title->value);
    } else {
        f->title = sl_strdup("");
    }
    f->caption = sl_strdup(f->fkv[FK_CAPTION] ? f->fkv[FK_CAPTION]->value : "");
    for (int pi = 0; pi < np; pi++)
        if (build_panel(s, f, pi, e)) return -1;
    return 0;
}

/* Figure sections of s in first-appearance order (heap array of borrowed names). */
int fig_spec_list(const scenario *s, const char ***out)
{
    const char **names = sl_malloc(sizeof *names * (size_t)(s->nkv + 1));
    int n = 0;
    for (int i = 0; i < s->nkv; i++) {
        const char *sec = s->kv[i].section;
        if (strncmp(sec, "figure.", 7) || !sec[7]) continue;
        int seen = 0;
        for (int j = 0; j < n && !seen; j++) seen = strcmp(names[j], sec) == 0;
        if (!seen) names[n++] = sec;
    }
    *out = names;
    return n;
}

/* }========================================================================= */

/* {=========================== validation only ============================ */

int fig_check(const scenario *s, int *nfigs, sl_err *e)
{
    if (fig_set_columns(s, e) != 0) return -1;
    const char **names = NULL;
    int nf = fig_spec_list(s, &names);
    int rc = 0;
    for (int i = 0; i < nf && rc == 0; i++) {
        fspec f;
        memset(&f, 0, sizeof f);
        rc = fig_spec_parse(s, names[i], &f, e);
        fig_spec_free(&f);
    }
    free(names);
    if (nfigs) *nfigs = nf;
    return rc;
}

/* }========================================================================= */
