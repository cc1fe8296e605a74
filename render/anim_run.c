/*
** anim_run.c -- reads a run directory (trajectory, tooth data, [animation]
** keys), checks every input and hands plain data to anim_render.
**
** INI files are read with libinih through a line-counting reader (as
** src/scenario.c does), so every message can name FILE:LINE. The case's
** scenario.ini holds the resolved parameters; run_dir/scenario.ini holds the
** [animation] section verbatim (the core does not interpret it).
*/
#include "anim_run.h"

#include <dirent.h>
#include <errno.h>
#include <ini.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "csv.h"
#include "glr.h"
#include "rundir.h"
#include "trans.h"
#include "trans_anim.h"
#include "trans_run.h"
#include "video.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#define DEFAULT_MAX_FRAMES 2000
#define DEFAULT_MAX_PIXELS (3840L * 2160L)

/* {====================================================================
** INI records with line numbers
** ===================================================================== */

typedef struct kv {
    char *sec, *key, *val;
    int line;
} kv;

typedef struct kvs {
    kv *v;
    int n;
    const char *file;
} kvs;

typedef struct ini_state {
    const char *pos, *end;
    int line, bad_line;
    kvs *out;
} ini_state;

static char *reader(char *str, int num, void *stream)
{
    ini_state *st = stream;
    if (st->pos >= st->end) return NULL;
    const char *nl = memchr(st->pos, '\n', (size_t)(st->end - st->pos));
    size_t len = nl ? (size_t)(nl - st->pos) + 1 : (size_t)(st->end - st->pos);
    st->line++;
    if (len + 1 > (size_t)num || memchr(st->pos, 0, len)) { /* too long or binary */
        if (!st->bad_line) st->bad_line = st->line;
        str[0] = '\n';
        str[1] = 0;
    } else {
        memcpy(str, st->pos, len);
        str[len] = 0;
    }
    st->pos += len;
    return str;
}

static int handler(void *user, const char *section, const char *name, const char *value)
{
    ini_state *st = user;
    kvs *k = st->out;
    k->v = sl_reallocarray(k->v, (size_t)k->n + 1, sizeof(kv));
    kv *r = &k->v[k->n++];
    r->sec = sl_strdup(section);
    r->key = sl_strdup(name);
    r->val = sl_strdup(value);
    r->line = st->line;
    return 1;
}

static void kvs_free(kvs *k)
{
    for (int i = 0; i < k->n; i++) {
        free(k->v[i].sec);
        free(k->v[i].key);
        free(k->v[i].val);
    }
    free(k->v);
    k->v = NULL;
    k->n = 0;
}

/* Reads every key of the INI file at path into k (k->file = path). A missing
** file is an error unless `optional` (then k stays empty and 1 is returned).
** Returns 0, 1 or -1 with e filled. */
static int read_ini(const char *path, int optional, kvs *k, sl_err *e)
{
    memset(k, 0, sizeof *k);
    k->file = path;
    struct stat sb;
    if (optional && stat(path, &sb) != 0 && errno == ENOENT) return 1;
    size_t len = 0;
    char *text = sl_read_file(path, 4u << 20, &len, e);
    if (!text) return -1;
    /* the same settings as src/scenario.c (these are libinih globals) */
    ini_use_stack = 0;
    ini_max_line = 4096;
    ini_initial_alloc = 4096;
    ini_allow_multiline = 0;
    ini_stop_on_first_error = 1;
    ini_state st = {text, text + len, 0, 0, k};
    int rc = ini_parse_stream(reader, &st, handler, &st);
    free(text);
    if (st.bad_line)
        return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: line too long or binary data", path,
                         st.bad_line);
    if (rc != 0)
        return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: syntax error (expected [section] or "
                         "key = value)", path, rc > 0 ? rc : 1);
    return 0;
}

/* The last record of section.key, or NULL. */
static const kv *kv_get(const kvs *k, const char *sec, const char *key)
{
    for (int i = k->n; i-- > 0;)
        if (strcmp(k->v[i].sec, sec) == 0 && strcmp(k->v[i].key, key) == 0) return &k->v[i];
    return NULL;
}

static int parse_double(const char *s, double *out)
{
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s || errno == ERANGE || !isfinite(v)) return -1;
    while (*end == ' ' || *end == '\t') end++;
    if (*end) return -1;
    *out = v;
    return 0;
}

static int parse_int(const char *s, long lo, long hi, long *out)
{
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (end == s || errno == ERANGE) return -1;
    while (*end == ' ' || *end == '\t') end++;
    if (*end || v < lo || v > hi) return -1;
    *out = v;
    return 0;
}

/* }==================================================================== */

/* {====================================================================
** Gear data and the trajectory
** ===================================================================== */

/* Number section.key of k into *out; `dflt` NAN means required. */
static int gear_num(const kvs *k, const char *key, double dflt, double lo, double hi,
                    double *out, sl_err *e)
{
    const kv *r = kv_get(k, "gear", key);
    if (!r) {
        if (isnan(dflt))
            return sl_seterr(e, SL_EXIT_INPUT, "%s: gear.%s: missing (the case's resolved "
                             "parameters should hold every key)", k->file, key);
        *out = dflt;
        return 0;
    }
    double v;
    if (parse_double(r->val, &v) != 0 || v < lo || v > hi)
        return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: gear.%s: '%s' is not a number in [%g, %g]",
                         k->file, r->line, key, r->val, lo, hi);
    *out = v;
    return 0;
}

static int read_gears(const char *path, anim_gears *g, double *shift_start, double *shift_dur,
                      sl_err *e)
{
    kvs k;
    if (read_ini(path, 0, &k, e) != 0) return -1;
    double zs, zp1, zp2, zr, np, mod, pa, fw, xs, xp1, xp2, xr;
    int rc = gear_num(&k, "z_sun", NAN, 6, 1000, &zs, e);
    if (!rc) rc = gear_num(&k, "z_p1", NAN, 6, 1000, &zp1, e);
    if (!rc) rc = gear_num(&k, "z_p2", NAN, 6, 1000, &zp2, e);
    if (!rc) rc = gear_num(&k, "z_ring", NAN, 12, 2000, &zr, e);
    if (!rc) rc = gear_num(&k, "planets", NAN, 1, 8, &np, e);
    if (!rc) rc = gear_num(&k, "module_mm", NAN, 0.01, 100, &mod, e);
    if (!rc) rc = gear_num(&k, "pressure_angle_deg", 20, 10, 35, &pa, e);
    if (!rc) rc = gear_num(&k, "face_width_mm", NAN, 0.1, 2000, &fw, e);
    if (!rc) rc = gear_num(&k, "x_sun", 0, -2, 2, &xs, e);
    if (!rc) rc = gear_num(&k, "x_p1", 0, -2, 2, &xp1, e);
    if (!rc) rc = gear_num(&k, "x_p2", 0, -2, 2, &xp2, e);
    if (!rc) rc = gear_num(&k, "x_ring", 0, -2, 2, &xr, e);
    if (!rc) {
        const double *counts[5] = {&zs, &zp1, &zp2, &zr, &np};
        static const char *names[5] = {"z_sun", "z_p1", "z_p2", "z_ring", "planets"};
        for (int i = 0; i < 5 && !rc; i++)
            if (*counts[i] != floor(*counts[i]))
                rc = sl_seterr(e, SL_EXIT_INPUT, "%s:%d: gear.%s: must be an integer", path,
                               kv_get(&k, "gear", names[i])->line, names[i]);
    }
    *shift_start = NAN;
    *shift_dur = NAN;
    const kv *s0 = kv_get(&k, "shift", "start"), *sd = kv_get(&k, "shift", "duration");
    double v;
    if (s0 && parse_double(s0->val, &v) == 0) *shift_start = v;
    if (sd && parse_double(sd->val, &v) == 0 && v >= 0) *shift_dur = v;
    kvs_free(&k);
    if (rc) return -1;
    memset(g, 0, sizeof *g);
    g->zs = (int)zs;
    g->zp1 = (int)zp1;
    g->zp2 = (int)zp2;
    g->zr = (int)zr;
    g->nplanets = (int)np;
    g->module_m = mod * 1e-3;
    g->alpha_rad = pa * M_PI / 180;
    g->face_m = fw * 1e-3;
    g->x_s = xs;
    g->x_p1 = xp1;
    g->x_p2 = xp2;
    g->x_r = xr;
    return 0;
}

enum { C_T, C_SUN, C_P1, C_P2, C_CAR, C_RING, C_OUT, C_SLIP, C_TQ, C_N };

/* Column-major copy of the trajectory's speed columns; owns buf. */
typedef struct track_buf {
    anim_track tr;
    double *buf;
} track_buf;

static int read_track(const char *path, track_buf *tb, sl_err *e)
{
    static const char *cols[C_N] = {"time_s", "sun_rad_s", "planet1_rad_s", "planet2_rad_s",
                                    "carrier_rad_s", "ring_rad_s", "output_rad_s",
                                    "clutch_slip_rad_s", "clutch_torque_Nm"};
    memset(tb, 0, sizeof *tb);
    sl_table t;
    if (rd_table_read(path, &t, e) != 0) return -1;
    int idx[C_N];
    for (int c = 0; c < C_N; c++) idx[c] = sl_table_col(&t, cols[c]);
    for (int c = 0; c < C_N; c++)
        if (idx[c] < 0 && (c == C_T || c == C_SUN || c == C_CAR)) {
            sl_seterr(e, SL_EXIT_INPUT, "%s:1: no column %s (needed for the animation)", path,
                      cols[c]);
            sl_table_free(&t);
            return -1;
        }
    size_t n = t.nrows;
    if (n < 2) {
        sl_seterr(e, SL_EXIT_INPUT, "%s: %zu sample(s); the animation needs at least 2", path, n);
        sl_table_free(&t);
        return -1;
    }
    tb->buf = sl_calloc(n * C_N, sizeof(double));
    const double *colp[C_N];
    for (int c = 0; c < C_N; c++) {
        double *d = tb->buf + (size_t)c * n;
        colp[c] = idx[c] >= 0 ? d : NULL;
        if (idx[c] < 0) continue;
        for (size_t r = 0; r < n; r++) {
            d[r] = sl_table_at(&t, r, idx[c]);
            if (!isfinite(d[r])) {
                /* data rows start on line 2 (the reader skips blank lines) */
                sl_seterr(e, SL_EXIT_INPUT, "%s: data row %zu: %s is not finite", path, r + 1,
                          cols[c]);
                sl_table_free(&t);
                free(tb->buf);
                tb->buf = NULL;
                return -1;
            }
        }
    }
    sl_table_free(&t);
    const double *tt = colp[C_T];
    for (size_t r = 1; r < n; r++)
        if (!(tt[r] > tt[r - 1])) {
            sl_seterr(e, SL_EXIT_INPUT, "%s: data row %zu: time_s = %g does not increase (%g "
                      "before)", path, r + 1, tt[r], tt[r - 1]);
            free(tb->buf);
            tb->buf = NULL;
            return -1;
        }
    anim_track *tr = &tb->tr;
    tr->n = n;
    tr->t = tt;
    tr->sun = colp[C_SUN];
    tr->planet1 = colp[C_P1];
    tr->planet2 = colp[C_P2];
    tr->carrier = colp[C_CAR];
    tr->ring = colp[C_RING];
    tr->output = colp[C_OUT];
    tr->slip = colp[C_SLIP];
    tr->clutch_torque = colp[C_TQ];
    return 0;
}

/* }==================================================================== */

/* {====================================================================
** [animation]
** ===================================================================== */

typedef struct anim_keys {
    int has_start, has_end;
    double start, end;
    int max_frames;
    long max_pixels;
    double poster_t;
    int has_poster;
    const kv *rec_start, *rec_end, *rec_max, *rec_size, *rec_poster, *rec_video, *rec_signal;
    const kv *rec_aa, *rec_msaa; /* antialias, msaa: one of them */
    char size_note[256];   /* "rounded to even" note, empty if none */
} anim_keys;

static const char *ANIM_KEYS = "start, end, fps, time_scale, spin_scale, width, height, size, "
                               "max_frames, max_pixels, video, frames, gif_max_mb, gif_width, "
                               "gif_fps, poster_t, title_s, crf, preset, encoder, antialias, msaa, "
                               "signal";

/* The error for a key of [animation] that is not in ANIM_KEYS: a "did you
** mean" for a near miss (as the scenario's own keys get), else the list. */
static int unknown_anim_key(const char *where, const char *key, sl_err *e)
{
    char list[512], best[32] = "";
    snprintf(list, sizeof list, "%s", ANIM_KEYS);
    int bd = 1 << 30;
    char *save = NULL;
    for (char *t = strtok_r(list, ", ", &save); t; t = strtok_r(NULL, ", ", &save)) {
        int d = sl_edit_distance(key, t);
        if (d < bd) bd = d, snprintf(best, sizeof best, "%s", t);
    }
    int lim = (int)strlen(key) / 3 + 1;
    if (lim < 2) lim = 2;
    if (*best && bd <= lim)
        return sl_seterr(e, SL_EXIT_INPUT, "%s: unknown key (did you mean animation.%s?)", where,
                         best);
    return sl_seterr(e, SL_EXIT_INPUT, "%s: unknown key (known: %s)", where, ANIM_KEYS);
}

static const char *X264_PRESETS[] = {"ultrafast", "superfast", "veryfast", "faster", "fast",
                                     "medium", "slow", "slower", "veryslow", NULL};

/* Parses "WxH" (also "W x H"); returns 0 or -1. */
static int parse_size(const char *s, long *w, long *h)
{
    char *end;
    errno = 0;
    long a = strtol(s, &end, 10);
    if (end == s || errno) return -1;
    while (*end == ' ') end++;
    if (*end != 'x' && *end != 'X') return -1;
    const char *q = end + 1;
    long b = strtol(q, &end, 10);
    if (end == q || errno) return -1;
    while (*end == ' ' || *end == '\t') end++;
    if (*end) return -1;
    *w = a;
    *h = b;
    return 0;
}

/* Checks and applies a frame size (from animation.size, width/height or
** --size): in 64x36..7680x4320 and at most max_pixels (checked later); odd
** values are rounded up to even (H.264 yuv420p needs even sizes) and
** ak->size_note says so. `where` is "FILE:LINE: animation.size" or
** "--size". */
static int apply_size(const char *where, const char *text, long w, long h, anim_opts *o,
                      anim_keys *ak, sl_err *e)
{
    if (w < 64 || w > 7680 || h < 36 || h > 4320)
        return sl_seterr(e, SL_EXIT_INPUT, "%s: '%s' must be WxH within 64x36 .. 7680x4320 "
                         "(e.g. 1280x720, 1920x1080, 3840x2160)", where, text);
    long rw = w + (w & 1), rh = h + (h & 1);
    if (rw != w || rh != h) {
        /* a --set key is at line 0 of "--set" (as its errors say: "--set KEY") */
        const char *wh = where;
        if (strncmp(wh, "--set:0: ", 9) == 0) wh += 9;
        snprintf(ak->size_note, sizeof ak->size_note, "%s%s: %ldx%ld rounded to %ldx%ld "
                 "(H.264 yuv420p needs an even width and height)", wh == where ? "" : "--set ",
                 wh, w, h, rw, rh);
    }
    o->width = (int)rw;
    o->height = (int)rh;
    return 0;
}

/* animation.video = any of webp, mp4, gif (comma or space separated). */
static int parse_outputs(const kvs *k, const kv *r, int *mask, sl_err *e)
{
    *mask = 0;
    if (strcmp(r->val, "none") == 0) return 0; /* frames = png alone (and the sheet, poster) */
    char buf[256];
    snprintf(buf, sizeof buf, "%s", r->val);
    char *save = NULL;
    for (char *t = strtok_r(buf, ", \t", &save); t; t = strtok_r(NULL, ", \t", &save)) {
        int bit = strcmp(t, "webp") == 0 ? ANIM_OUT_WEBP : strcmp(t, "mp4") == 0 ? ANIM_OUT_MP4
                  : strcmp(t, "gif") == 0                                          ? ANIM_OUT_GIF
                                                                                   : 0;
        if (!bit)
            return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: animation.video: unknown format '%s' "
                             "(known: webp, mp4, gif)", k->file, r->line, t);
        *mask |= bit;
    }
    if (!*mask)
        return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: animation.video: empty (give any of webp, "
                         "mp4, gif, or none)", k->file, r->line);
    return 0;
}

/* A number of [animation] in [lo, hi] (integers when is_int). */
static int anim_num(const kvs *k, const kv *r, int is_int, double lo, double hi, double *v,
                    sl_err *e)
{
    if (is_int) {
        long iv;
        if (parse_int(r->val, (long)lo, (long)hi, &iv) != 0)
            return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: animation.%s: '%s' is not an integer in "
                             "[%ld, %ld]", k->file, r->line, r->key, r->val, (long)lo, (long)hi);
        *v = (double)iv;
        return 0;
    }
    if (parse_double(r->val, v) != 0)
        return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: animation.%s: '%s' is not a number", k->file,
                         r->line, r->key, r->val);
    if (*v < lo || *v > hi)
        return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: animation.%s: %g is outside [%g, %g]",
                         k->file, r->line, r->key, *v, lo, hi);
    return 0;
}

/* One [animation] key into o / ak. */
static int anim_key(const kvs *k, const kv *r, anim_opts *o, anim_keys *ak, sl_err *e)
{
    const char *key = r->key;
    double v = 0;
    char where[600];
    snprintf(where, sizeof where, "%s:%d: animation.%s", k->file, r->line, key);
#define IS(name) (strcmp(key, name) == 0)
    if (IS("start") || IS("end") || IS("poster_t")) {
        if (parse_double(r->val, &v) != 0)
            return sl_seterr(e, SL_EXIT_INPUT, "%s: '%s' is not a number", where, r->val);
        if (IS("start")) { ak->has_start = 1; ak->start = v; ak->rec_start = r; }
        else if (IS("end")) { ak->has_end = 1; ak->end = v; ak->rec_end = r; }
        else { ak->has_poster = 1; ak->poster_t = v; ak->rec_poster = r; }
        return 0;
    }
    if (IS("fps")) {
        if (parse_double(r->val, &v) != 0)
            return sl_seterr(e, SL_EXIT_INPUT, "%s: '%s' is not a number", where, r->val);
        if (!(v > 0 && v <= 240))
            return sl_seterr(e, SL_EXIT_INPUT, "%s: %g is outside (0, 240]", where, v);
        o->fps = v;
        return 0;
    }
    if (IS("time_scale") || IS("spin_scale")) {
        if (parse_double(r->val, &v) != 0)
            return sl_seterr(e, SL_EXIT_INPUT, "%s: '%s' is not a number", where, r->val);
        if (!(v > 0) || v > 1e6)
            return sl_seterr(e, SL_EXIT_INPUT, "%s: %g must be in (0, 1e6]", where, v);
        if (key[0] == 't') o->time_scale = v; else o->spin_scale = v;
        return 0;
    }
    if (IS("width") || IS("height")) {
        int w = IS("width");
        if (anim_num(k, r, 1, w ? 64 : 36, w ? 7680 : 4320, &v, e) != 0) return -1;
        return apply_size(where, r->val, w ? (long)v : o->width, w ? o->height : (long)v, o, ak,
                          e);
    }
    if (IS("size")) {
        long w, h;
        ak->rec_size = r;
        if (parse_size(r->val, &w, &h) != 0)
            return sl_seterr(e, SL_EXIT_INPUT, "%s: '%s' is not WxH (1280x720, 1920x1080, "
                             "3840x2160 or any WxH)", where, r->val);
        return apply_size(where, r->val, w, h, o, ak, e);
    }
    if (IS("max_frames")) {
        if (anim_num(k, r, 1, 1, 100000, &v, e) != 0) return -1;
        ak->max_frames = (int)v;
        ak->rec_max = r;
        return 0;
    }
    if (IS("max_pixels")) {
        if (anim_num(k, r, 1, 64 * 36, 7680 * 4320, &v, e) != 0) return -1;
        ak->max_pixels = (long)v;
        return 0;
    }
    if (IS("video")) {
        ak->rec_video = r;
        return parse_outputs(k, r, &o->outputs, e);
    }
    if (IS("frames")) {
        if (strcmp(r->val, "png") != 0 && strcmp(r->val, "none") != 0)
            return sl_seterr(e, SL_EXIT_INPUT, "%s: '%s' must be png or none", where, r->val);
        o->write_frames = strcmp(r->val, "png") == 0;
        return 0;
    }
    if (IS("gif_max_mb")) {
        if (anim_num(k, r, 0, 0.01, 1024, &v, e) != 0) return -1;
        o->gif_max_mb = v;
        return 0;
    }
    if (IS("gif_width")) {
        if (anim_num(k, r, 1, 64, 3840, &v, e) != 0) return -1;
        o->gif_width = (int)v;
        return 0;
    }
    if (IS("gif_fps")) {
        if (anim_num(k, r, 0, 1, 50, &v, e) != 0) return -1;
        o->gif_fps = v;
        return 0;
    }
    if (IS("title_s")) {
        if (anim_num(k, r, 0, 0, 10, &v, e) != 0) return -1;
        o->title_s = v;
        return 0;
    }
    if (IS("crf")) {
        if (anim_num(k, r, 1, 0, 51, &v, e) != 0) return -1;
        o->crf = (int)v;
        return 0;
    }
    if (IS("msaa") || IS("antialias")) {
        const kv *other = IS("msaa") ? ak->rec_aa : ak->rec_msaa;
        if (other)
            return sl_seterr(e, SL_EXIT_INPUT, "%s: give animation.antialias or animation.msaa, "
                             "not both (animation.%s at line %d)", where, other->key,
                             other->line);
        if (IS("antialias")) {
            ak->rec_aa = r;
            if (strcmp(r->val, "fxaa") == 0) o->antialias = ANIM_AA_FXAA;
            else if (strcmp(r->val, "msaa4") == 0) o->antialias = ANIM_AA_MSAA, o->msaa = 4;
            else if (strcmp(r->val, "none") == 0) o->antialias = ANIM_AA_NONE;
            else
                return sl_seterr(e, SL_EXIT_INPUT, "%s: unknown mode '%s' (fxaa, msaa4 or none)",
                                 where, r->val);
            return 0;
        }
        ak->rec_msaa = r; /* the older key: GL samples, 1 = no anti-aliasing */
        if (anim_num(k, r, 1, 1, 4, &v, e) != 0) return -1;
        if (v == 3) return sl_seterr(e, SL_EXIT_INPUT, "%s: must be 1, 2 or 4", where);
        o->msaa = (int)v;
        o->antialias = v > 1 ? ANIM_AA_MSAA : ANIM_AA_NONE;
        return 0;
    }
    if (IS("preset")) {
        for (int i = 0; X264_PRESETS[i]; i++)
            if (strcmp(r->val, X264_PRESETS[i]) == 0) {
                o->preset = r->val;
                return 0;
            }
        return sl_seterr(e, SL_EXIT_INPUT, "%s: unknown x264 preset '%s' (ultrafast, superfast, "
                         "veryfast, faster, fast, medium, slow, slower, veryslow)", where,
                         r->val);
    }
    if (IS("signal")) { /* transmission runs: the inset plot's column */
        if (!*r->val || strlen(r->val) > 120)
            return sl_seterr(e, SL_EXIT_INPUT, "%s: needs a trajectory column name", where);
        ak->rec_signal = r;
        return 0;
    }
    if (IS("encoder")) {
        if (!*r->val || strlen(r->val) > 64)
            return sl_seterr(e, SL_EXIT_INPUT, "%s: needs a libavcodec encoder name", where);
        o->encoder = r->val;
        return 0;
    }
#undef IS
    return unknown_anim_key(where, key, e);
}

/* Validates run_dir/scenario.ini's [animation] section into o (sizes, rates,
** scales, outputs) and ak (window, caps). k must outlive o and ak. */
static int read_anim_keys(const kvs *k, anim_opts *o, anim_keys *ak, sl_err *e)
{
    memset(ak, 0, sizeof *ak);
    ak->max_frames = DEFAULT_MAX_FRAMES;
    ak->max_pixels = DEFAULT_MAX_PIXELS;
    for (int i = 0; i < k->n; i++) {
        const kv *r = &k->v[i];
        if (strcmp(r->sec, "animation") != 0) continue;
        for (int j = 0; j < i; j++)
            if (strcmp(k->v[j].sec, "animation") == 0 && strcmp(k->v[j].key, r->key) == 0)
                return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: animation.%s: duplicate key (first "
                                 "at line %d)", k->file, r->line, r->key, k->v[j].line);
        if (anim_key(k, r, o, ak, e) != 0) return -1;
    }
    return 0;
}

/* }==================================================================== */

/* {====================================================================
** Shifts (metrics.json) and the title card text (manifest, [report])
** ===================================================================== */

/* A gear name of a shifts entry: a string, or a number printed with %g. */
static int gear_name(const json *o, const char *key, char *out, size_t n)
{
    const char *sv = json_get_str(o, key);
    double v;
    if (sv && *sv) snprintf(out, n, "%s", sv);
    else if (json_get_num(o, key, &v) == 0 && isfinite(v)) snprintf(out, n, "%g", v);
    else return -1;
    return 0;
}

/* Shifts of the case: metrics.json "shifts" [{from, to, start_s, end_s |
** lockup_s | lockup_time_s | duration_s}...] when present (multi-shift runs,
** from/to gear names or numbers), else one
** 1->2 shift at "shift_start_s" (or [shift] start of the case's scenario)
** ending at "lockup_time_s" (or start + [shift] duration). Returns the number
** of shifts (0 when the run has none) and *out (caller frees); ends[i] gets
** each shift's end. -1 with e on a malformed list. */
static int read_shifts(const char *metrics_path, double ini_start, double ini_dur,
                       anim_shift **out, double **ends, sl_err *e)
{
    *out = NULL;
    *ends = NULL;
    /* metrics.json is optional (a run animated before its metrics exist) */
    int have = access(metrics_path, F_OK) == 0;
    json *m = have ? json_read(metrics_path, e) : NULL;
    if (have && !m) return -1;
    const json *list = m ? json_get(m, "shifts") : NULL;
    int n = 0;
    if (list) {
        if (list->type != JSON_ARR) {
            sl_seterr(e, SL_EXIT_INPUT, "%s:%d: shifts: not a list", metrics_path, list->line);
            json_free(&m);
            return -1;
        }
        *out = sl_calloc(list->n + 1, sizeof **out);
        *ends = sl_calloc(list->n + 1, sizeof **ends);
        for (size_t i = 0; i < list->n; i++) {
            const json *o = list->vals[i];
            double st, en, du;
            anim_shift sh = {0};
            if (gear_name(o, "from", sh.from, sizeof sh.from) != 0 ||
                gear_name(o, "to", sh.to, sizeof sh.to) != 0 ||
                json_get_num(o, "start_s", &st) != 0 || !isfinite(st)) {
                sl_seterr(e, SL_EXIT_INPUT, "%s:%d: shifts[%zu]: needs from and to (gear names "
                          "or numbers) and a number start_s", metrics_path, o->line, i);
                free(*out);
                free(*ends);
                *out = NULL;
                *ends = NULL;
                json_free(&m);
                return -1;
            }
            if ((json_get_num(o, "end_s", &en) != 0 || !isfinite(en)) &&
                (json_get_num(o, "lockup_s", &en) != 0 || !isfinite(en)) &&
                (json_get_num(o, "lockup_time_s", &en) != 0 || !isfinite(en))) {
                if (json_get_num(o, "duration_s", &du) == 0 && isfinite(du)) en = st + du;
                else en = st + (isfinite(ini_dur) ? ini_dur : 0);
            }
            sh.start_s = st;
            (*out)[n] = sh;
            (*ends)[n] = en;
            n++;
        }
        json_free(&m);
        return n;
    }
    double st = ini_start, en = NAN, v;
    if (m && json_get_num(m, "shift_start_s", &v) == 0 && isfinite(v)) st = v;
    if (m && json_get_num(m, "lockup_time_s", &v) == 0 && isfinite(v)) en = v;
    json_free(&m);
    if (!isfinite(st)) return 0;
    if (!isfinite(en) || en < st) en = st + (isfinite(ini_dur) ? ini_dur : 0);
    *out = sl_calloc(1, sizeof **out);
    *ends = sl_malloc(sizeof **ends);
    (*out)[0].start_s = st;
    snprintf((*out)[0].from, sizeof (*out)[0].from, "1");
    snprintf((*out)[0].to, sizeof (*out)[0].to, "2");
    (*ends)[0] = en;
    return 1;
}

/* A string field of run_dir/manifest.json into out ("" when absent). */
static void manifest_str(const char *run_dir, const char *key, char *out, size_t n)
{
    out[0] = 0;
    char *path = rd_dir_file(run_dir, "manifest.json");
    sl_err ie = {0};
    json *m = json_read(path, &ie);
    free(path);
    const char *v = m ? json_get_str(m, key) : NULL;
    if (v) snprintf(out, n, "%s", v);
    json_free(&m);
}

/* }==================================================================== */

/* {====================================================================
** Case selection, stale frames, the entry point
** ===================================================================== */

/* The default time scale of a transmission run's window ws..we with nsh
** shifts: real time (1 simulated s per video s), so a 0.6 s shift lasts 18
** frames at 30 fps, unless the video would then last more than 30 s (the
** window is then played in 30 s); without shifts the window lasts 10 s. */
static double anim_default_time_scale(double ws, double we, int nsh)
{
    if (nsh < 1) return (we - ws) / 10.0;
    return fmax(1.0, (we - ws) / 30.0);
}

/* The case the animation shows by default: "baseline" when the manifest has
** it with status ok, else the first ok case. */
static int default_case(const char *run_dir, char *out, size_t n, sl_err *e)
{
    rundir r;
    if (rd_open(run_dir, &r, e) != 0) return -1;
    int i = rd_find(&r, "baseline");
    if (i < 0 || !r.cases[i].ok) i = rd_first_ok(&r);
    if (i >= 0) snprintf(out, n, "%s", r.cases[i].id);
    else sl_seterr(e, SL_EXIT_INPUT, "%s: no case with status \"ok\"", r.manifest);
    rd_close(&r);
    return i >= 0 ? 0 : -1;
}

/* Removes frames/frame_NNNN.png left by an earlier animation. */
static void remove_stale_frames(const char *frames_dir)
{
    DIR *d = opendir(frames_dir);
    if (!d) return;
    struct dirent *de;
    while ((de = readdir(d)) != NULL) {
        const char *nm = de->d_name;
        size_t l = strlen(nm);
        if (l < 14 || strncmp(nm, "frame_", 6) != 0 || strcmp(nm + l - 4, ".png") != 0) continue;
        int digits = 1;
        for (size_t i = 6; i < l - 4; i++)
            if (nm[i] < '0' || nm[i] > '9') digits = 0;
        if (!digits) continue;
        char *p = sl_path_join(frames_dir, nm);
        if (p) unlink(p);
        free(p);
    }
    closedir(d);
}

/* libOSMesa, and with it libLLVM (a dlopen of 60-85 ms here), loads on a
** thread of its own while the run's files are read and the old frames
** removed; the first GL context then finds it loaded (glr_gl_load is
** thread-safe; a failure is kept and reported by glr_create). */
static void *preload_gl(void *arg)
{
    (void)arg;
    sl_err e = {0};
    glr_gl_load(&e);
    return NULL;
}

int anim_from_run(const char *run_dir, const char *case_id, const anim_run_opts *o,
                  anim_stats *st, sl_err *e)
{
    static const anim_run_opts zero;
    if (!o) o = &zero;
    if (!run_dir)
        return sl_seterr(e, SL_EXIT_INPUT, "animation: no run directory"), ANIM_ERR_ARG;
    char cid[128];
    if (case_id && *case_id) {
        if (!sl_safe_name(case_id))
            return sl_seterr(e, SL_EXIT_INPUT, "animation: bad case id '%s'", case_id),
                   ANIM_ERR_ARG;
        snprintf(cid, sizeof cid, "%s", case_id);
    } else if (default_case(run_dir, cid, sizeof cid, e) != 0) {
        return ANIM_ERR_ARG;
    }

    pthread_t pre;
    int preloading = pthread_create(&pre, NULL, preload_gl, NULL) == 0;
    char *traj = rd_trajectory_path(run_dir, cid);
    char *case_ini = rd_case_file(run_dir, cid, "scenario.ini");
    char *run_ini = rd_dir_file(run_dir, "scenario.ini");
    char *outdir = o->outdir ? sl_strdup(o->outdir) : sl_path_join(run_dir, "animation");
    sl_out_root(o->outdir ? o->outdir : run_dir); /* animation/frames: no symlinks followed */
    int rc = ANIM_ERR_ARG;
    track_buf tb = {0};
    tranim *ta = NULL;
    kvs k = {0};
    anim_gears g;
    double shift_start, shift_dur;
    anim_shift *shifts = NULL;
    double *shift_ends = NULL;
    char title[512], subtitle[256];
    struct stat cs;
    if (stat(case_ini, &cs) != 0 && stat(traj, &cs) == 0) {
        sl_seterr(e, SL_EXIT_INPUT, "%s: case %s has no scenario.ini: it ran a netlist model, "
                  "and the animation draws the built-in gear set only", run_dir, cid);
        goto done;
    }
    /* a transmission description: trans_anim.c draws every gearset */
    int is_tr = stat(case_ini, &cs) == 0 ? tranim_is_transmission(case_ini, e) : 0;
    if (is_tr < 0) goto done;
    if (is_tr) {
        if (!(ta = tranim_load(case_ini, traj, e))) goto done;
        shift_start = shift_dur = NAN;
    } else {
        if (read_gears(case_ini, &g, &shift_start, &shift_dur, e) != 0) goto done;
        if (read_track(traj, &tb, e) != 0) goto done;
    }
    int have_ini = read_ini(run_ini, 1, &k, e);
    if (have_ini < 0) goto done;

    anim_opts ao;
    anim_opts_default(&ao);
    ao.quiet = o->quiet;
    ao.write_frames = 0; /* animation.frames = none by default: the report shows videos */
    if (o->threads > 0) ao.threads = o->threads;
    anim_keys ak;
    if (read_anim_keys(&k, &ao, &ak, e) != 0) goto done;
    if (o->no_frames) ao.write_frames = 0;
    if (o->size) {
        long sw, sh;
        if (parse_size(o->size, &sw, &sh) != 0) {
            sl_seterr(e, SL_EXIT_INPUT, "--size: '%s' is not WxH (1280x720, 1920x1080, "
                      "3840x2160 or any WxH)", o->size);
            goto done;
        }
        ak.size_note[0] = 0;
        if (apply_size("--size", o->size, sw, sh, &ao, &ak, e) != 0) goto done;
    }
    if ((long)ao.width * ao.height > ak.max_pixels) {
        char where[600];
        if (o->size) snprintf(where, sizeof where, "--size");
        else if (ak.rec_size)
            snprintf(where, sizeof where, "%s:%d: animation.size", k.file, ak.rec_size->line);
        else snprintf(where, sizeof where, "%s: animation.size", run_ini);
        sl_seterr(e, SL_EXIT_INPUT, "%s: %dx%d = %ld pixels is above animation.max_pixels = %ld "
                  "(raise animation.max_pixels to allow it)", where, ao.width, ao.height,
                  (long)ao.width * ao.height, ak.max_pixels);
        goto done;
    }
    if (ak.size_note[0] && !o->quiet) fprintf(stderr, "shiftlab: note: %s\n", ak.size_note);
    if (ao.outputs & ANIM_OUT_MP4) {
        if (video_encoder_check(ao.encoder, e) != 0) {
            char msg[sizeof e->msg];
            snprintf(msg, sizeof msg, "%s", e->msg);
            if (ak.rec_video)
                sl_seterr(e, SL_EXIT_INPUT, "%s:%d: %s", k.file, ak.rec_video->line, msg);
            else
                sl_seterr(e, SL_EXIT_INPUT, "%s: %s", run_ini, msg);
            goto done;
        }
    }

    /* shifts: chapters and the default window (first shift start - 2 s .. last
    ** shift end + 2 s, clipped to the simulation) */
    const anim_track *tr = &tb.tr;
    double t0, t1;
    if (ta) tranim_time_range(ta, &t0, &t1);
    else t0 = tr->t[0], t1 = tr->t[tr->n - 1];
    if (ak.rec_signal) {
        char where[600];
        snprintf(where, sizeof where, "%s:%d", k.file, ak.rec_signal->line);
        if (!ta) {
            sl_seterr(e, SL_EXIT_INPUT, "%s: animation.signal: the study's gear-set animation "
                      "plots the output speed; signal chooses the inset plot of a transmission "
                      "run", where);
            goto done;
        }
        if (tranim_set_signal(ta, ak.rec_signal->val, where, e) != 0) goto done;
    }
    char *metrics = rd_case_file(run_dir, cid, "metrics.json");
    int nsh = read_shifts(metrics, shift_start, shift_dur, &shifts, &shift_ends, e);
    free(metrics);
    if (nsh < 0) goto done;
    double ws = t0, we = t1;
    if (nsh > 0 && shifts[0].start_s > t0 && shifts[0].start_s < t1) {
        ws = fmax(t0, shifts[0].start_s - 2);
        we = fmin(t1, fmax(shift_ends[nsh - 1], shifts[nsh - 1].start_s) + 2);
    }
    if (ak.has_start) {
        if (ak.start < t0 || ak.start >= t1) {
            sl_seterr(e, SL_EXIT_INPUT, "%s:%d: animation.start: %g s lies outside the "
                      "simulated time [%g, %g) s", k.file, ak.rec_start->line, ak.start, t0, t1);
            goto done;
        }
        ws = ak.start;
        if (!ak.has_end && we <= ws) we = t1;
    }
    if (ak.has_end) {
        if (ak.end > t1 + 1e-9 || ak.end <= t0) {
            sl_seterr(e, SL_EXIT_INPUT, "%s:%d: animation.end: %g s lies outside the simulated "
                      "time (%g, %g] s", k.file, ak.rec_end->line, ak.end, t0, t1);
            goto done;
        }
        we = fmin(ak.end, t1);
        if (!ak.has_start && ws >= we) ws = t0;
    }
    if (!(we > ws)) {
        sl_seterr(e, SL_EXIT_INPUT, "%s:%d: animation.end: %g s must be after animation.start "
                  "(%g s)", k.file, ak.rec_end ? ak.rec_end->line : ak.rec_start ? ak.rec_start->line : 1, we, ws);
        goto done;
    }
    ao.start = ws;
    ao.end = we;
    ao.shifts = shifts;
    ao.nshifts = nsh;
    /* poster: the middle of the first shift in the window, or animation.poster_t */
    if (ak.has_poster) {
        if (ak.poster_t < ws - 1e-9 || ak.poster_t > we + 1e-9) {
            sl_seterr(e, SL_EXIT_INPUT, "%s:%d: animation.poster_t: %g s lies outside the "
                      "animation window [%g, %g] s", k.file, ak.rec_poster->line, ak.poster_t,
                      ws, we);
            goto done;
        }
        ao.poster_t = ak.poster_t;
    } else {
        ao.poster_t = 0.5 * (ws + we);
        for (int i = 0; i < nsh; i++)
            if (shifts[i].start_s >= ws && shifts[i].start_s <= we) {
                ao.poster_t = fmin(we, 0.5 * (shifts[i].start_s + shift_ends[i]));
                break;
            }
    }
    /* title card: the report title and the scenario hash */
    const kv *rt = kv_get(&k, "report", "title");
    manifest_str(run_dir, "scenario_name", title, sizeof title);
    if (rt && *rt->val) snprintf(title, sizeof title, "%s", rt->val);
    else if (ta && tranim_name(ta)[0]) { /* "ZF 8HP70 · 1→2→3 …" */
        size_t L = (size_t)snprintf(title, sizeof title, "%s", tranim_name(ta));
        for (int i = 0; i < nsh && L < sizeof title - 40; i++) {
            int chain = i > 0 && strcmp(shifts[i].from, shifts[i - 1].to) == 0;
            if (chain)
                L += (size_t)snprintf(title + L, sizeof title - L, "\xe2\x86\x92%s", shifts[i].to);
            else
                L += (size_t)snprintf(title + L, sizeof title - L, "%s%s\xe2\x86\x92%s",
                                      i ? ", " : " \xc2\xb7 ", shifts[i].from, shifts[i].to);
        }
    }
    if (!title[0]) snprintf(title, sizeof title, "shiftlab");
    char hash[80];
    manifest_str(run_dir, "scenario_hash", hash, sizeof hash);
    snprintf(subtitle, sizeof subtitle, "scenario %s \xc2\xb7 case %s", hash[0] ? hash : "?",
             cid);
    ao.title = title;
    ao.subtitle = subtitle;

    double ts = ao.time_scale > 0 ? ao.time_scale
                : ta ? anim_default_time_scale(ws, we, nsh) : (we - ws) / 10.0;
    int nframes = anim_frame_count(ws, we, ao.fps, ts);
    if (nframes < 1 || nframes > ak.max_frames) {
        char where[64] = "";
        if (ak.rec_max) snprintf(where, sizeof where, ":%d", ak.rec_max->line);
        sl_seterr(e, SL_EXIT_INPUT, "%s%s: animation.max_frames: the window %g..%g s at fps %g "
                  "and time_scale %g needs %d frames, more than animation.max_frames = %d; "
                  "raise animation.max_frames, shorten animation.start/end or raise "
                  "animation.time_scale", run_ini, where, ws, we, ao.fps, ts, nframes,
                  ak.max_frames);
        goto done;
    }
    ao.outdir = outdir;
    if (sl_mkdirs(outdir, e) != 0) { rc = ANIM_ERR_IO; goto done; }
    char *frames = sl_path_join(outdir, "frames");
    struct stat fs;
    if (lstat(frames, &fs) == 0 && !S_ISDIR(fs.st_mode)) {
        /* a symlink (or anything but a directory) is refused, as every output
        ** under DIR: nothing outside DIR is cleaned or written */
        sl_seterr(e, SL_EXIT_INPUT, "%s: not a directory (a symlink?): refusing to write or "
                  "clean frames there", frames);
        free(frames);
        goto done;
    }
    remove_stale_frames(frames);
    rmdir(frames); /* only if empty: frames = none leaves no directory behind */
    free(frames);
    /* outputs not asked for this time must not survive from an earlier run */
    static const struct { int bit; const char *name; } olds[] = {
        {ANIM_OUT_WEBP, "gearset.webp"}, {ANIM_OUT_MP4, "gearset.mp4"}, {ANIM_OUT_GIF, "gearset.gif"}};
    for (int i = 0; i < 3; i++)
        if (!(ao.outputs & olds[i].bit)) {
            char *op = sl_path_join(outdir, olds[i].name);
            unlink(op);
            free(op);
        }
    if (ta) {
        ao.time_scale = ts;
        if (!(ao.spin_scale > 0)) ao.spin_scale = tranim_auto_spin(ta, ws, we, ao.fps, ts);
        rc = tranim_render(ta, &ao, shift_ends, st, e);
    } else {
        rc = anim_render(&g, tr, &ao, st, e);
    }
    if (st) snprintf(st->size_note, sizeof st->size_note, "%s", ak.size_note);
done:
    if (preloading) pthread_join(pre, NULL);
    free(shifts);
    free(shift_ends);
    kvs_free(&k);
    free(tb.buf);
    tranim_free(&ta);
    free(traj);
    free(case_ini);
    free(run_ini);
    free(outdir);
    return rc;
}

/* }==================================================================== */

/* {====================================================================
** Validation only (`shiftlab check`)
** ===================================================================== */

int anim_check_scenario(const scenario *s, char *note, size_t nnote, sl_err *e)
{
    if (note && nnote) note[0] = 0;
    if (sc_get(s, "model", "netlist", NULL)) return 0; /* netlist runs are not animated */
    kvs k = {0};
    for (int i = 0; i < s->nkv; i++) {
        const sc_kv *q = &s->kv[i];
        if (strcmp(q->section, "animation") != 0) continue;
        if (!k.file) k.file = q->file;
        k.v = sl_reallocarray(k.v, (size_t)k.n + 1, sizeof(kv));
        kv *r = &k.v[k.n++];
        r->sec = sl_strdup(q->section);
        r->key = sl_strdup(q->key);
        r->val = sl_strdup(q->value);
        r->line = q->line;
    }
    if (!k.file) k.file = s->path;
    anim_opts ao;
    anim_opts_default(&ao);
    anim_keys ak;
    int rc = read_anim_keys(&k, &ao, &ak, e);
    if (rc == 0 && (long)ao.width * ao.height > ak.max_pixels) {
        char where[300];
        if (ak.rec_size) snprintf(where, sizeof where, "%s:%d", k.file, ak.rec_size->line);
        else snprintf(where, sizeof where, "%s", k.file);
        rc = sl_seterr(e, SL_EXIT_INPUT, "%s: animation.size: %dx%d = %ld pixels is above "
                       "animation.max_pixels = %ld (raise animation.max_pixels to allow it)",
                       where, ao.width, ao.height, (long)ao.width * ao.height, ak.max_pixels);
    }
    /* the frame count of the default window (the shift +- 2 s, as anim_from_run) */
    const sc_case *c = &s->cases[sc_main_case(s)];
    double t1 = c->P.sim.end, ws = 0, we = t1;
    double ss = c->P.gb.t_shift, sd = c->P.gb.d_shift;
    int nsh = 0;
    if (s->trans && s->trans->nshifts > 0) { /* the whole sequence, as anim_from_run */
        const tr_desc *t = s->trans;
        nsh = t->nshifts;
        ss = t->shift[0].start;
        sd = t->shift[nsh - 1].start + t->shift[nsh - 1].duration - ss;
    }
    if (ss > 0 && ss < t1) {
        ws = fmax(0, ss - 2);
        we = fmin(t1, ss + sd + 2);
    }
    if (rc == 0 && ak.has_start) ws = ak.start;
    if (rc == 0 && ak.has_end) we = fmin(ak.end, t1);
    if (rc == 0 && ak.rec_signal && !s->trans)
        rc = sl_seterr(e, SL_EXIT_INPUT, "%s:%d: animation.signal: the study's gear-set "
                       "animation plots the output speed; signal chooses the inset plot of a "
                       "transmission run", k.file, ak.rec_signal->line);
    if (rc == 0 && ak.rec_signal && s->trans && ak.rec_signal->val[0]) {
        /* the columns a run of this description writes (trun_columns) */
        char **names = NULL, where[300];
        int n = 0;
        trun_columns(s->trans, &names, &n);
        snprintf(where, sizeof where, "%s:%d", k.file, ak.rec_signal->line);
        if (tranim_find_column(names, n, ak.rec_signal->val, where, e) < 0) rc = -1;
        trun_columns_free(&names, &n);
    }
    if (rc == 0 && note && nnote) snprintf(note, nnote, "%s", ak.size_note);
    if (rc == 0 && we > ws) {
        double ts = ao.time_scale > 0 ? ao.time_scale
                    : s->trans ? anim_default_time_scale(ws, we, nsh) : (we - ws) / 10.0;
        int nframes = anim_frame_count(ws, we, ao.fps, ts);
        if (nframes < 1 || nframes > ak.max_frames) {
            char where[300] = "";
            if (ak.rec_max) snprintf(where, sizeof where, "%s:%d: ", k.file, ak.rec_max->line);
            rc = sl_seterr(e, SL_EXIT_INPUT, "%sanimation.max_frames: the window %g..%g s at fps "
                           "%g and time_scale %g needs %d frames, more than animation.max_frames "
                           "= %d", where, ws, we, ao.fps, ts, nframes, ak.max_frames);
        }
    }
    /* line 0 is a --set key (file lines count from 1): say so, as sc_load does */
    char pre[300];
    snprintf(pre, sizeof pre, "%s:0: ", k.file);
    size_t np = strlen(pre);
    if (rc != 0 && strncmp(e->msg, pre, np) == 0) {
        char tail[sizeof e->msg];
        snprintf(tail, sizeof tail, "%s", e->msg + np);
        snprintf(e->msg, sizeof e->msg, "--set %.1000s", tail);
    }
    kvs_free(&k);
    return rc;
}

/* }==================================================================== */

/* {====================================================================
** Documentation (`shiftlab check --keys`)
** ===================================================================== */

void anim_doc(sl_buf *out)
{
    static const char *rows[][4] = {
        {"start", "shift-2", "s", "window start (default: first shift start - 2 s, clipped)"},
        {"end", "shift+2", "s", "window end (default: last shift end + 2 s, clipped)"},
        {"fps", "30", "1/s", "video frames per second, (0, 240]"},
        {"time_scale", "auto", "s/s", "simulated s per video s; default: study 10 video s, "
                                      "transmission with shifts real time (1; the window in "
                                      "at most 30 s)"},
        {"spin_scale", "auto", "-", "shown angle / real angle (default: fastest tooth <= 1/4 "
                                    "pitch per frame)"},
        {"size", "1280x720", "px", "WxH (or width, height; --size wins), odd values rounded up"},
        {"width", "1280", "px", "frame width (see size)"},
        {"height", "720", "px", "frame height (see size)"},
        {"max_pixels", "8294400", "px", "cap on width x height"},
        {"max_frames", "2000", "-", "refuse longer videos, 1..100000"},
        {"video", "webp, mp4", "-", "any of webp, mp4, gif"},
        {"frames", "none", "-", "png also writes frames/frame_NNNN.png"},
        {"title_s", "1.5", "s", "MP4 title card, 0..10"},
        {"poster_t", "shift mid", "s", "simulated time of poster.png"},
        {"crf", "18", "-", "x264 CRF 0..51"},
        {"preset", "veryfast", "-", "x264 preset"},
        {"encoder", "libx264", "-", "libavcodec H.264 encoder"},
        {"gif_max_mb", "8", "MiB", "GIF size cap"},
        {"gif_width", "640", "px", "GIF first-attempt width"},
        {"gif_fps", "15", "1/s", "GIF first-attempt rate"},
        {"antialias", "fxaa", "-", "fxaa (edge filter), msaa4 (llvmpipe 4x multisampling) "
                                   "or none"},
        {"msaa", "-", "-", "older form: GL samples 1 (none), 2, 4 (msaa4)"},
        {"signal", "INPUT_rad_s", "-", "transmission runs: the trajectory column of the inset "
                                       "plot (default the input shaft speed)"},
    };
    for (size_t i = 0; i < sizeof rows / sizeof rows[0]; i++)
        sl_buf_printf(out, "%-8s %-28s %-12s %-14s %s\n", "animation", rows[i][0], rows[i][1],
                      rows[i][2], rows[i][3]);
}

/* }==================================================================== */
