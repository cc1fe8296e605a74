/*
** compare.c -- visual regression between two run directories (contract in
** compare.h): reads both run directories through rundir.h, walks their
** cases, compares the metrics and collects the results; the tolerance rules,
** curves, figures and the HTML report are in compare_rules.c,
** compare_curves.c, compare_images.c and compare_html.c (compare_impl.h).
*/
#include "compare_impl.h"

#include <dirent.h>
#include <errno.h>
#include <fnmatch.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "csv.h"
#include "imgdiff.h"
#include "json.h"
#include "plot.h"
#include "rundir.h"
#include "tmpl.h"

/* {=========================== small helpers =============================== */

int cmp_is_file(const char *p)
{
    struct stat st;
    return stat(p, &st) == 0 && S_ISREG(st.st_mode);
}

/* "%.4g" with a true infinity sign; for tables. */
void cmp_fmtn(char *out, size_t n, double v)
{
    if (isnan(v)) snprintf(out, n, "nan");
    else if (isinf(v)) snprintf(out, n, v > 0 ? "\xE2\x88\x9E" : "\xE2\x88\x92\xE2\x88\x9E");
    else snprintf(out, n, "%.4g", v);
}

static int rank(int status)
{
    switch (status) {
    case CMP_FAIL: return 0;
    case CMP_ONLY_BASE: return 1;
    case CMP_ONLY_NEW: return 2;
    case CMP_PASS: return 3;
    default: return 4;
    }
}

int cmp_is_difference(int status)
{
    return status == CMP_FAIL || status == CMP_ONLY_BASE;
}

const char *cmp_status_word(int status)
{
    switch (status) {
    case CMP_PASS: return "pass";
    case CMP_FAIL: return "FAIL";
    case CMP_ONLY_BASE: return "missing";
    case CMP_ONLY_NEW: return "new";
    default: return "ignored";
    }
}

/* Pango markup escape. */
void cmp_markup_escape(sl_buf *b, const char *s)
{
    for (; *s; s++) {
        switch (*s) {
        case '&': sl_buf_puts(b, "&amp;"); break;
        case '<': sl_buf_puts(b, "&lt;"); break;
        case '>': sl_buf_puts(b, "&gt;"); break;
        case '"': sl_buf_puts(b, "&quot;"); break;
        case '\'': sl_buf_puts(b, "&apos;"); break;
        default: sl_buf_put(b, s, 1);
        }
    }
}

/* A file-name-safe version of s (unsafe bytes become '_'), at most 60 bytes. */
void cmp_safe_part(sl_buf *b, const char *s)
{
    size_t n = 0;
    for (; *s && n < 60; s++, n++) {
        char c = *s;
        int ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                 c == '_' || c == '-' || c == '.';
        sl_buf_put(b, ok ? s : "_", 1);
    }
}

int cmp_copy_file(const char *from, const char *to, sl_err *e)
{
    size_t n;
    char *d = sl_read_file(from, IMG_MAX_FILE, &n, e);
    if (!d) return -1;
    int rc = sl_write_file_atomic(to, d, n, e);
    free(d);
    return rc;
}

/* }========================================================================= */

/* {=============================== results ================================= */

void cmp_opts_init(cmp_opts *o)
{
    memset(o, 0, sizeof *o);
}

void cmp_result_free(cmp_result *r)
{
    if (!r) return;
    for (size_t i = 0; i < r->ncases; i++) {
        free(r->cases[i].id);
        free(r->cases[i].note);
    }
    for (size_t i = 0; i < r->nsignals; i++) {
        free(r->signals[i].case_id);
        free(r->signals[i].name);
        free(r->signals[i].plot);
    }
    for (size_t i = 0; i < r->nmetrics; i++) {
        free(r->metrics[i].case_id);
        free(r->metrics[i].key);
        free(r->metrics[i].sbase);
        free(r->metrics[i].scand);
    }
    for (size_t i = 0; i < r->nimages; i++) {
        free(r->images[i].name);
        free(r->images[i].base_copy);
        free(r->images[i].new_copy);
        free(r->images[i].diff);
    }
    free(r->cases);
    free(r->signals);
    free(r->metrics);
    free(r->images);
    free(r->base_dir);
    free(r->new_dir);
    free(r->report);
    memset(r, 0, sizeof *r);
}

cmp_case *cmp_add_case(cmp_result *r, const char *id, int status, char *note)
{
    r->cases = sl_reallocarray(r->cases, r->ncases + 1, sizeof *r->cases);
    cmp_case *c = &r->cases[r->ncases++];
    c->id = sl_strdup(id);
    c->status = status;
    c->note = note;
    if (cmp_is_difference(status)) r->ndiff++;
    return c;
}

cmp_signal *cmp_add_signal(cmp_result *r, const char *case_id, const char *name)
{
    r->signals = sl_reallocarray(r->signals, r->nsignals + 1, sizeof *r->signals);
    cmp_signal *s = &r->signals[r->nsignals++];
    memset(s, 0, sizeof *s);
    s->case_id = sl_strdup(case_id);
    s->name = sl_strdup(name);
    s->worst_t = s->worst_base = s->worst_new = NAN;
    s->base_min = s->base_max = NAN;
    return s;
}

static cmp_metric *add_metric(cmp_result *r, const char *case_id, const char *key)
{
    r->metrics = sl_reallocarray(r->metrics, r->nmetrics + 1, sizeof *r->metrics);
    cmp_metric *m = &r->metrics[r->nmetrics++];
    memset(m, 0, sizeof *m);
    m->case_id = sl_strdup(case_id);
    m->key = sl_strdup(key);
    m->base = m->cand = m->delta = m->rel_delta = m->tol = NAN;
    return m;
}

cmp_image *cmp_add_image(cmp_result *r, const char *name)
{
    r->images = sl_reallocarray(r->images, r->nimages + 1, sizeof *r->images);
    cmp_image *m = &r->images[r->nimages++];
    memset(m, 0, sizeof *m);
    m->name = sl_strdup(name);
    m->rms = -1;
    m->pixels = -1;
    return m;
}

int cmp_sig_order(const void *pa, const void *pb)
{
    const cmp_signal *a = pa, *b = pb;
    if (rank(a->status) != rank(b->status)) return rank(a->status) - rank(b->status);
    if (a->moved != b->moved) return a->moved > b->moved ? -1 : 1;
    int c = strcmp(a->case_id, b->case_id);
    return c ? c : strcmp(a->name, b->name);
}

/* How far a metric is beyond its tolerance, in units of the tolerance (like a
** signal's "moved": 0 at the limit). */
double cmp_metric_badness(const cmp_metric *m)
{
    if (!m->numeric) return INFINITY;
    double t = m->tol > 0 ? (fabs(m->delta) - m->tol) / m->tol : (m->delta != 0 ? INFINITY : 0);
    if (t < 0) t = 0;
    return isnan(t) ? INFINITY : t;
}

static int met_order(const void *pa, const void *pb)
{
    const cmp_metric *a = pa, *b = pb;
    if (rank(a->status) != rank(b->status)) return rank(a->status) - rank(b->status);
    if (a->status == CMP_FAIL) {
        double x = cmp_metric_badness(a), y = cmp_metric_badness(b);
        if (x != y) return x > y ? -1 : 1;
    }
    int c = strcmp(a->case_id, b->case_id);
    return c ? c : strcmp(a->key, b->key);
}

static int img_order(const void *pa, const void *pb)
{
    const cmp_image *a = pa, *b = pb;
    if (rank(a->status) != rank(b->status)) return rank(a->status) - rank(b->status);
    if (a->pixels != b->pixels) return a->pixels > b->pixels ? -1 : 1;
    return strcmp(a->name, b->name);
}

/* }========================================================================= */

/* {================================ metrics ================================ */

typedef struct flat {
    char **keys;
    const json **vals;
    size_t n;
} flat;

static void flatten(flat *f, const json *v, const char *prefix)
{
    if (v->type == JSON_OBJ || v->type == JSON_ARR) {
        for (size_t i = 0; i < v->n; i++) {
            char *k;
            if (v->type == JSON_OBJ) k = *prefix ? sl_aprintf("%s.%s", prefix, v->keys[i]) : sl_strdup(v->keys[i]);
            else k = *prefix ? sl_aprintf("%s.%zu", prefix, i) : sl_aprintf("%zu", i);
            flatten(f, v->vals[i], k);
            free(k);
        }
        return;
    }
    f->keys = sl_reallocarray(f->keys, f->n + 1, sizeof *f->keys);
    f->vals = sl_reallocarray(f->vals, f->n + 1, sizeof *f->vals);
    f->keys[f->n] = sl_strdup(prefix);
    f->vals[f->n++] = v;
}

static void flat_free(flat *f)
{
    for (size_t i = 0; i < f->n; i++) free(f->keys[i]);
    free(f->keys);
    free(f->vals);
}

static const json *flat_get(const flat *f, const char *key)
{
    for (size_t i = 0; i < f->n; i++)
        if (strcmp(f->keys[i], key) == 0) return f->vals[i];
    return NULL;
}

static int skipped_metric(const char *key)
{
    return strncmp(key, "solver.", 7) == 0 || strcmp(key, "solver") == 0 ||
           cmp_ends_with(key, "wall_ms") || strstr(key, "residual") != NULL;
}

static char *jv_text(const json *v)
{
    if (!v) return sl_strdup("-");
    switch (v->type) {
    case JSON_NULL: return sl_strdup("null");
    case JSON_BOOL: return sl_strdup(v->num ? "true" : "false");
    case JSON_NUM: {
        char b[64];
        if (isfinite(v->num)) sl_fmt_double(b, sizeof b, v->num);
        else cmp_fmtn(b, sizeof b, v->num);
        return sl_strdup(b);
    }
    case JSON_STR: return sl_strdup(v->str);
    default: return sl_strdup("?");
    }
}

static int jv_equal_scalar(const json *a, const json *b)
{
    if (a->type != b->type) return 0;
    switch (a->type) {
    case JSON_NULL: return 1;
    case JSON_BOOL: return a->num == b->num;
    case JSON_STR: return strcmp(a->str, b->str) == 0;
    case JSON_NUM: return a->num == b->num || (isnan(a->num) && isnan(b->num));
    default: return 0;
    }
}

static int compare_metrics(cmp_result *r, const char *case_id, const char *bpath,
                           const char *npath, const chain *ch, sl_err *e)
{
    json *jb = json_read(bpath, e);
    if (!jb) return -1;
    json *jn = json_read(npath, e);
    if (!jn) { json_free(&jb); return -1; }
    if (jb->type != JSON_OBJ || jn->type != JSON_OBJ) {
        sl_seterr(e, SL_EXIT_INPUT, "%s: expected a JSON object of metrics",
                  jb->type != JSON_OBJ ? bpath : npath);
        json_free(&jb);
        json_free(&jn);
        return -1;
    }
    flat fb = {0}, fn = {0};
    flatten(&fb, jb, "");
    flatten(&fn, jn, "");
    for (size_t i = 0; i < fb.n; i++) {
        const char *key = fb.keys[i];
        if (skipped_metric(key)) continue;
        const json *a = fb.vals[i], *b = flat_get(&fn, key);
        cmp_metric *m = add_metric(r, case_id, key);
        m->sbase = jv_text(a);
        m->scand = jv_text(b);
        const rule *ru = cmp_rule_lookup(ch, key);
        if (ru && ru->kind == RULE_IGNORE) { m->status = CMP_IGNORED; continue; }
        if (!b) { m->status = CMP_ONLY_BASE; r->ndiff++; continue; }
        if (a->type == JSON_NUM && b->type == JSON_NUM) {
            m->numeric = 1;
            m->base = a->num;
            m->cand = b->num;
            m->delta = b->num - a->num;
            double rel = CMP_DEFAULT_METRIC_REL, abs = CMP_DEFAULT_METRIC_ABS;
            if (ru && ru->kind == RULE_EXACT) rel = abs = 0;
            if (ru && ru->kind == RULE_REL) {
                rel = ru->rel;
                if (ru->abs >= 0) abs = ru->abs;
            }
            m->tol = fmax(rel * fmax(fabs(a->num), fabs(b->num)), abs);
            m->rel_delta = a->num != 0 ? m->delta / fabs(a->num) : (m->delta == 0 ? 0 : INFINITY);
            int same = jv_equal_scalar(a, b);
            int ok = same || (isfinite(m->delta) && fabs(m->delta) <= m->tol);
            if (same) m->delta = m->rel_delta = 0;
            m->status = ok ? CMP_PASS : CMP_FAIL;
        } else {
            m->status = jv_equal_scalar(a, b) ? CMP_PASS : CMP_FAIL;
        }
        if (m->status == CMP_FAIL) r->ndiff++;
    }
    for (size_t i = 0; i < fn.n; i++) {
        if (skipped_metric(fn.keys[i]) || flat_get(&fb, fn.keys[i])) continue;
        cmp_metric *m = add_metric(r, case_id, fn.keys[i]);
        m->sbase = sl_strdup("-");
        m->scand = jv_text(fn.vals[i]);
        m->status = CMP_ONLY_NEW;
    }
    flat_free(&fb);
    flat_free(&fn);
    json_free(&jb);
    json_free(&jn);
    return 0;
}

/* }========================================================================= */

/* {============================ the directories ============================ */

/* Compares one case present in both directories. */
static int compare_case(cmp_result *r, const char *base_dir, const char *new_dir, const char *id,
                        const rules *low, const rules *high, const cmp_opts *o, int *nplots,
                        sl_err *e)
{
    char *bt = rd_case_file(base_dir, id, "trajectory.csv");
    char *nt = rd_case_file(new_dir, id, "trajectory.csv");
    char *bm = rd_case_file(base_dir, id, "metrics.json");
    char *nm = rd_case_file(new_dir, id, "metrics.json");
    char *ns = rd_case_file(new_dir, id, "scenario.ini");
    rules cr = {0};
    int rc = cmp_rules_from_ini(&cr, ns, 1, e);
    chain ch = {{low, &cr, high}, 3};
    if (rc == 0) rc = cmp_curves(r, id, bt, nt, &ch, o, nplots, e);
    if (rc == 0) {
        int hb = cmp_is_file(bm), hn = cmp_is_file(nm);
        if (hb || hn) {
            if (!hb) rc = sl_seterr(e, SL_EXIT_INPUT, "%s: cannot open (the candidate has one)", bm);
            else rc = compare_metrics(r, id, bm, nm, &ch, e);
        }
    }
    cmp_rules_free(&cr);
    free(bt);
    free(nt);
    free(bm);
    free(nm);
    free(ns);
    return rc;
}

/* The tolerances that are not per signal: time window and image limits. */
static void apply_global(cmp_result *r, const chain *ch)
{
    const rule *ru;
    if ((ru = cmp_rule_lookup(ch, "time_s")) || (ru = cmp_rule_lookup(ch, "time")))
        r->time_rel = ru->kind == RULE_REL ? ru->rel : 0;
    if ((ru = cmp_rule_lookup(ch, "figures.rms"))) r->rms_tol = ru->kind == RULE_REL ? ru->rel : 0;
    if ((ru = cmp_rule_lookup(ch, "figures.max_pixels")))
        r->max_pixels = ru->kind == RULE_REL ? (long)ru->rel : 0;
}

int cmp_run(const char *base_dir, const char *new_dir, const cmp_opts *o, cmp_result *r,
            sl_err *e)
{
    memset(r, 0, sizeof *r);
    if (o && o->diff_dir) sl_out_root(o->diff_dir); /* curves/, figures/: no symlinks */
    if (o && o->diff_dir) {
        /* a failed comparison never leaves an old report that looks current */
        char *idx = sl_path_join(o->diff_dir, "index.html");
        int rrc = idx ? sl_remove_output(idx, e) : 0;
        free(idx);
        if (rrc != 0) return -1;
    }
    r->base_dir = sl_strdup(base_dir);
    r->new_dir = sl_strdup(new_dir);
    r->time_rel = CMP_DEFAULT_TIME_REL;
    r->rms_tol = CMP_DEFAULT_RMS;
    r->max_pixels = -1;
    int quiet = o ? o->quiet : 1;
    rules low = {0}, high = {0}, all = {0};
    rundir rb = {0}, rn = {0};
    int rc = -1, nplots = 0;

    /* tolerance rules: compare.ini of both directories, then --tol */
    int csv_pair = cmp_is_file(base_dir) && cmp_is_file(new_dir);
    if (!csv_pair) {
        char *p1 = sl_path_join(base_dir, "compare.ini"), *p2 = sl_path_join(new_dir, "compare.ini");
        int frc = (p1 ? cmp_rules_from_ini(&high, p1, 1, e) : 0);
        if (frc == 0 && p2) frc = cmp_rules_from_ini(&high, p2, 1, e);
        free(p1);
        free(p2);
        if (frc != 0) goto out;
    }
    for (int i = 0; o && i < o->ntols; i++)
        if (cmp_rule_add_spec(&high, o->tols[i], e) != 0) goto out;

    if (csv_pair) {
        cmp_add_case(r, "csv", CMP_PASS, NULL);
        chain ch = {{&high}, 1};
        apply_global(r, &ch);
        if (o && o->diff_dir && sl_mkdirs(o->diff_dir, e) != 0) goto out;
        if (o && o->diff_dir) {
            char *cd = sl_path_join(o->diff_dir, "curves");
            int mrc = sl_mkdirs(cd, e);
            free(cd);
            if (mrc != 0) goto out;
        }
        if (cmp_curves(r, "csv", base_dir, new_dir, &ch, o, &nplots, e) != 0) goto out;
    } else {
        if (rd_open(base_dir, &rb, e) != 0) goto out;
        if (rd_open(new_dir, &rn, e) != 0) goto out;
        /* the run's resolved scenario (its --set compare.X included), else
        ** the file it was given */
        char *rsp = sl_path_join(new_dir, "scenario.ini");
        const char *ls = rsp && cmp_is_file(rsp) ? rsp : rn.scenario;
        int lrc = ls ? cmp_rules_from_ini(&low, ls, 1, e) : 0;
        free(rsp);
        if (lrc != 0) {
            /* the scenario may have moved since the run: only a readable but
            ** malformed [compare] section is an error */
            goto out;
        }
        chain gch = {{&low, &high}, 2};
        apply_global(r, &gch);
        if (o && o->diff_dir) {
            char *cd = sl_path_join(o->diff_dir, "curves"), *fd = sl_path_join(o->diff_dir, "figures");
            int mrc = (cd && fd) ? 0 : sl_seterr(e, SL_EXIT_INPUT, "%s: bad directory", o->diff_dir);
            if (mrc == 0) mrc = sl_mkdirs(cd, e);
            if (mrc == 0) mrc = sl_mkdirs(fd, e);
            free(cd);
            free(fd);
            if (mrc != 0) goto out;
        }
        for (int i = 0; i < rb.ncases; i++) {
            const rd_case *b = &rb.cases[i];
            int k = rd_find(&rn, b->id);
            if (k < 0) {
                cmp_add_case(r, b->id, CMP_ONLY_BASE, sl_strdup("missing in the candidate"));
                continue;
            }
            const rd_case *c = &rn.cases[k];
            if (!b->ok || !c->ok) {
                if (b->ok != c->ok)
                    cmp_add_case(r, b->id, CMP_FAIL,
                             sl_strdup(c->ok ? "failed in the baseline, ok in the candidate"
                                             : "failed in the candidate (solver)"));
                else
                    cmp_add_case(r, b->id, CMP_PASS, sl_strdup("failed in both: not compared"));
                continue;
            }
            cmp_add_case(r, b->id, CMP_PASS, NULL);
            if (!quiet) fprintf(stderr, "compare: case %s\n", b->id);
            if (compare_case(r, base_dir, new_dir, b->id, &low, &high, o, &nplots, e) != 0)
                goto out;
        }
        for (int i = 0; i < rn.ncases; i++)
            if (rd_find(&rb, rn.cases[i].id) < 0)
                cmp_add_case(r, rn.cases[i].id, CMP_ONLY_NEW, sl_strdup("only in the candidate"));
        if (cmp_images(r, base_dir, new_dir, o, e) != 0) goto out;
    }

    /* a rule from the command line or the run's scenario that matched nothing
    ** is a typo, not a tolerance: never ignore it silently */
    if (cmp_rule_unused(&high, 1, e) != 0 || cmp_rule_unused(&low, 0, e) != 0) goto out;
    if (!quiet) cmp_rule_warn_unused(&high);
    if (r->nsignals) qsort(r->signals, r->nsignals, sizeof *r->signals, cmp_sig_order);
    if (r->nmetrics) qsort(r->metrics, r->nmetrics, sizeof *r->metrics, met_order);
    if (r->nimages) qsort(r->images, r->nimages, sizeof *r->images, img_order);

    if (o && o->diff_dir) {
        cmp_rules_append(&all, &low);
        cmp_rules_append(&all, &high);
        if (cmp_write_report(r, o, &all, e) != 0) goto out;
    }
    rc = 0;
out:
    cmp_rules_free(&low);
    cmp_rules_free(&high);
    cmp_rules_free(&all);
    rd_close(&rb);
    rd_close(&rn);
    return rc;
}

/* }========================================================================= */

