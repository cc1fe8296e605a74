/*
** study_run.c -- runs the cases of a study (or of one shard of it) into the
** record file DIR/study/cases.bin (see study_impl.h), resumes a killed run,
** and merges shards. Each case is simulated in memory; its metrics and band
** samples are taken from the output rows as they stream past, so nothing per
** row is kept. Cases whose trajectories are kept (study.trajectories) also
** get DIR/cases/cNNNNNNN/{trajectory.csv, metrics.json, scenario.ini}.
*/
#include "study_impl.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "matfile.h"
#include "netrun.h"
#include "trans.h"
#include "trans_run.h"

/* ---- the record file's header ----------------------------------------------------- */

size_t st_rec_size(const st_meta *m)
{
    size_t r = 8 + ST_ERRLEN + 8 * (size_t)(m->d + m->m) + 4 * (size_t)m->nb * (size_t)m->T;
    return (r + 7) & ~(size_t)7;
}

void st_meta_from_study(const study *st, long lo, long hi, int k, int n, st_meta *m)
{
    memset(m, 0, sizeof *m);
    snprintf(m->hash, sizeof m->hash, "%s", st->s->hash);
    snprintf(m->method, sizeof m->method, "%s", study_method(st));
    m->n = st->ncases;
    m->samples = st->samples;
    m->lo = lo;
    m->hi = hi;
    m->seed = st->seed;
    m->shard_k = k;
    m->shard_n = n;
    m->d = st->d;
    m->m = st->m;
    m->nb = st->nb;
    m->T = st->T;
    m->bootstrap = st->bootstrap;
    m->t_end = st->s->cases[0].P.sim.end;
    for (int i = 0; i < st->d; i++) snprintf(m->input[i], 96, "%s", st->in[i].name);
    for (int i = 0; i < st->m; i++) snprintf(m->metric[i], 96, "%s", st->met[i].name);
    for (int i = 0; i < st->nb; i++) snprintf(m->band[i], 96, "%s", st->band[i]);
    m->nlim = st->nlim;
    for (int i = 0; i < st->nlim; i++) {
        snprintf(m->lim_metric[i], 96, "%s", st->met[st->lim_metric[i]].name);
        m->lim_value[i] = st->lim_value[i];
    }
    m->p_exceed_max = st->p_exceed_max;
}

void st_meta_write(const st_meta *m, char out[ST_HEADER])
{
    sl_buf b = {0};
    sl_buf_printf(&b, "SLSTUDY1\nhash=%s\nmethod=%s\nn=%ld\nsamples=%ld\nseed=%llu\nlo=%ld\n"
                  "hi=%ld\nshard=%d/%d\nd=%d\nm=%d\nnb=%d\nT=%d\nbootstrap=%d\nt_end=%.17g\n"
                  "p_exceed_max=%.17g\n", m->hash, m->method, m->n, m->samples,
                  (unsigned long long)m->seed, m->lo, m->hi, m->shard_k, m->shard_n, m->d, m->m,
                  m->nb, m->T, m->bootstrap, m->t_end, m->p_exceed_max);
    for (int i = 0; i < m->d; i++) sl_buf_printf(&b, "input=%s\n", m->input[i]);
    for (int i = 0; i < m->m; i++) sl_buf_printf(&b, "metric=%s\n", m->metric[i]);
    for (int i = 0; i < m->nb; i++) sl_buf_printf(&b, "band=%s\n", m->band[i]);
    for (int i = 0; i < m->nlim; i++)
        sl_buf_printf(&b, "limit=%.17g %s\n", m->lim_value[i], m->lim_metric[i]);
    memset(out, 0, ST_HEADER);
    memcpy(out, b.data, b.len < ST_HEADER - 1 ? b.len : ST_HEADER - 1);
    sl_buf_free(&b);
}

int st_meta_parse(const char *text, st_meta *m, const char *what, sl_err *e)
{
    memset(m, 0, sizeof *m);
    if (strncmp(text, "SLSTUDY1\n", 9) != 0)
        return sl_seterr(e, SL_EXIT_INPUT, "%s: not a shiftlab study record file", what);
    const char *p = text + 9;
    char line[256];
    int nin = 0, nme = 0, nba = 0;
    while (*p) {
        size_t n = strcspn(p, "\n");
        snprintf(line, sizeof line, "%.*s", (int)(n < 255 ? n : 255), p);
        p += n + (p[n] == '\n');
        char *eq = strchr(line, '=');
        if (!eq) continue;
        *eq = 0;
        const char *k = line, *v = eq + 1;
        unsigned long long u;
        if (!strcmp(k, "hash")) snprintf(m->hash, sizeof m->hash, "%s", v);
        else if (!strcmp(k, "method")) snprintf(m->method, sizeof m->method, "%s", v);
        else if (!strcmp(k, "n")) m->n = atol(v);
        else if (!strcmp(k, "samples")) m->samples = atol(v);
        else if (!strcmp(k, "seed") && sscanf(v, "%llu", &u) == 1) m->seed = u;
        else if (!strcmp(k, "lo")) m->lo = atol(v);
        else if (!strcmp(k, "hi")) m->hi = atol(v);
        else if (!strcmp(k, "shard")) sscanf(v, "%d/%d", &m->shard_k, &m->shard_n);
        else if (!strcmp(k, "d")) m->d = atoi(v);
        else if (!strcmp(k, "m")) m->m = atoi(v);
        else if (!strcmp(k, "nb")) m->nb = atoi(v);
        else if (!strcmp(k, "T")) m->T = atoi(v);
        else if (!strcmp(k, "bootstrap")) m->bootstrap = atoi(v);
        else if (!strcmp(k, "t_end")) m->t_end = strtod(v, NULL);
        else if (!strcmp(k, "p_exceed_max")) m->p_exceed_max = strtod(v, NULL);
        else if (!strcmp(k, "input") && nin < ST_MAX_INPUTS) snprintf(m->input[nin++], 96, "%s", v);
        else if (!strcmp(k, "metric") && nme < ST_MAX_METRICS) snprintf(m->metric[nme++], 96, "%s", v);
        else if (!strcmp(k, "band") && nba < ST_MAX_BANDS) snprintf(m->band[nba++], 96, "%s", v);
        else if (!strcmp(k, "limit") && m->nlim < ST_MAX_LIMITS) {
            char *sp;
            m->lim_value[m->nlim] = strtod(v, &sp);
            snprintf(m->lim_metric[m->nlim], 96, "%s", *sp ? sp + 1 : "");
            m->nlim++;
        }
    }
    if (nin != m->d || nme != m->m || nba != m->nb || m->n < 0 || m->lo < 0 || m->hi < m->lo ||
        m->hi > m->n || m->T < 2 || m->d > ST_MAX_INPUTS || m->m > ST_MAX_METRICS ||
        m->nb > ST_MAX_BANDS)
        return sl_seterr(e, SL_EXIT_INPUT, "%s: damaged study record header", what);
    return 0;
}

int st_reader_open(st_reader *r, const char *path, sl_err *e)
{
    memset(r, 0, sizeof *r);
    r->fp = fopen(path, "rb");
    if (!r->fp) return sl_seterr(e, SL_EXIT_INPUT, "%s: %s", path, strerror(errno));
    char *h = sl_calloc(ST_HEADER + 1, 1);
    if (fread(h, 1, ST_HEADER, r->fp) != ST_HEADER) {
        free(h);
        fclose(r->fp);
        r->fp = NULL;
        return sl_seterr(e, SL_EXIT_INPUT, "%s: truncated study record file", path);
    }
    int rc = st_meta_parse(h, &r->meta, path, e);
    free(h);
    if (rc != 0) {
        fclose(r->fp);
        r->fp = NULL;
        return -1;
    }
    r->rs = st_rec_size(&r->meta);
    r->rec = sl_calloc(1, r->rs);
    setvbuf(r->fp, NULL, _IOFBF, 1 << 20);
    return 0;
}

void st_reader_rewind(st_reader *r)
{
    fseeko(r->fp, (off_t)ST_HEADER + (off_t)r->rs, SEEK_SET);
}

int st_reader_next(st_reader *r)
{
    return fread(r->rec, 1, r->rs, r->fp) == r->rs;
}

void st_reader_close(st_reader *r)
{
    if (r->fp) fclose(r->fp);
    free(r->rec);
    memset(r, 0, sizeof *r);
}

/* ---- one case --------------------------------------------------------------------- */

typedef struct case_acc {
    const study *st;
    double opv[ST_MAX_METRICS];
    long opn[ST_MAX_METRICS];
    float *band;            /* nb * T */
    int next_k;
    double dt, t_end;
    FILE *csv;
    int ncsv;
    double last[1];         /* unused; keeps the struct non-empty for C11 pedantry */
} case_acc;

static void acc_row(case_acc *a, const double *row)
{
    const study *st = a->st;
    double t = row[0];
    for (int k = 0; k < st->m; k++) {
        const st_metric *mt = &st->met[k];
        if (mt->kind == MK_GB || mt->kind == MK_TR) continue;
        double v = row[mt->col];
        switch (mt->kind) {
        case MK_MAX: if (a->opn[k] == 0 || v > a->opv[k]) a->opv[k] = v; break;
        case MK_MIN: if (a->opn[k] == 0 || v < a->opv[k]) a->opv[k] = v; break;
        case MK_FINAL: a->opv[k] = v; break;
        default: a->opv[k] += v; break;
        }
        a->opn[k]++;
    }
    while (a->next_k < st->T) {
        double tk = a->t_end * a->next_k / (st->T - 1);
        if (t < tk - 0.5 * a->dt) break;
        for (int b = 0; b < st->nb; b++)
            a->band[b * st->T + a->next_k] = (float)row[st->band_col[b]];
        a->next_k++;
    }
    if (a->csv) {
        char buf[40];
        for (int i = 0; i < a->ncsv; i++) {
            int n = sl_fmt_g9(buf, row[i]);
            buf[n++] = i + 1 < a->ncsv ? ',' : '\n';
            fwrite(buf, 1, (size_t)n, a->csv);
        }
    }
}

static void gb_row(void *ctx, const double *row) { acc_row(ctx, row); }

static void tr_row(void *ctx, const double *row, int ncols)
{
    (void)ncols;
    acc_row(ctx, row);
}

/* A transmission case of the study: the base case's transmission keys and
** the sample's varied ones applied to the description (trans_case.c), run in
** memory (or into dir, which then gets trajectory.csv, metrics.json and
** scenario.ini from trans_run.c). Returns 0 or -1 with e. */
static int run_trans(const study *st, const sc_case *base, const sc_case *c, const double *x,
                     int varied, const char *dir, case_acc *a, trun_result *r, sl_err *e)
{
    const scenario *s = st->s;
    const char *keys[SC_MAX_OVER + ST_MAX_INPUTS], *vals[SC_MAX_OVER + ST_MAX_INPUTS];
    char vbuf[ST_MAX_INPUTS][40];
    int n = 0;
    for (int k = 0; k < base->nover; k++) {
        char h[4];
        if (tr_key_check(s->trans, base->over_key[k], h, sizeof h) != 1) continue;
        keys[n] = base->over_key[k];
        vals[n++] = base->over_val[k];
    }
    for (int k = 0; k < st->d && varied; k++) {
        if (!st->in[k].is_tr) continue;
        snprintf(vbuf[k], sizeof vbuf[k], "%.17g", x[k]);
        keys[n] = st->in[k].name;
        vals[n++] = vbuf[k];
    }
    const tr_desc *t = s->trans;
    tr_desc *own = NULL;
    if (n > 0) {
        own = tr_parse_over(s, n, keys, vals, NULL, NULL, e);
        if (!own) return -1;
        t = own;
    }
    int rc = trun_case_desc(s, t, c, dir, r, tr_row, a, e);
    tr_free(&own);
    return rc;
}

typedef struct nl_row_ctx {
    case_acc *a;
    double *buf;
} nl_row_ctx;

static void net_row(void *ctx, double t, const double *row)
{
    nl_row_ctx *c = ctx;
    c->buf[0] = t;
    memcpy(c->buf + 1, row, sizeof(double) * (size_t)(c->a->st->ncols - 1));
    acc_row(c->a, c->buf);
}

typedef struct param_over {
    const scenario *s;
    const study *st;
    char val[ST_MAX_INPUTS][40];
} param_over;

static const char *over_param(void *ctx, const char *name)
{
    param_over *p = ctx;
    for (int i = 0; i < p->st->d; i++)
        if (p->st->in[i].is_param && strcmp(p->st->in[i].name + 6, name) == 0) return p->val[i];
    return sc_get(p->s, "param", name, NULL);
}

/* Runs case idx (idx < 0: the nominal case) into the record rec. Writes the
** trajectory files when traj_dir is given. Never fails as a whole: a failed
** case is a record with status REC_FAILED. */
static void run_case(const study *st, long idx, const st_meta *meta, unsigned char *rec,
                     const char *outdir, int keep)
{
    const scenario *s = st->s;
    memset(rec, 0, st_rec_size(meta));
    double *x = st_rec_x(rec), *y = st_rec_y(rec, meta);
    float *band = st_rec_band(rec, meta);
    sc_case *c = sl_malloc(sizeof *c);
    int grid_sweep = st->method == SM_GRID && st->d == 0;
    *c = s->cases[grid_sweep && idx >= 0 ? idx : 0];
    c->nover = 0; /* the copy does not own the override strings */
    snprintf(c->id, sizeof c->id, idx < 0 ? "nominal" : "c%07ld", idx);
    param_over po;
    po.s = s;
    po.st = st;
    sl_err e = {0};
    int rc = 0;
    if (idx >= 0) study_case_inputs(st, idx, x);
    else
        for (int k = 0; k < st->d; k++) x[k] = NAN;
    for (int k = 0; k < st->d && idx >= 0 && rc == 0; k++) {
        char v[40];
        snprintf(v, sizeof v, "%.17g", x[k]);
        if (st->in[k].is_param) snprintf(po.val[k], sizeof po.val[k], "%s", v);
        else if (!st->in[k].is_tr) rc = sc_apply(&c->P, st->in[k].name, v, &e);
    }
    if (rc == 0 && c->P.gb.t_shift + c->P.gb.d_shift * (1 + c->P.gb.hold_margin) >= c->P.sim.end &&
        !st->netlist && !st->trans)
        rc = sl_seterr(&e, SL_EXIT_INPUT, "the shift does not end before sim.end");
    case_acc a;
    memset(&a, 0, sizeof a);
    a.st = st;
    a.band = band;
    a.dt = c->P.sim.output_dt;
    a.t_end = c->P.sim.end;
    sl_atomic at = {0};
    char *dir = NULL;
    if (rc == 0 && keep && idx >= 0) {
        char *rel = sl_aprintf("cases/%s", c->id);
        if (sl_mkdirs_in(outdir, rel, &e) == 0) {
            dir = sl_aprintf("%s/%s", outdir, rel);
            char *p = sl_aprintf("%s/trajectory.csv", dir);
            if (st->trans) {
                /* trans_run.c writes the case's files */
            } else if (sl_atomic_open(&at, p, &e) == 0) {
                a.csv = at.fp;
                a.ncsv = st->ncols;
                for (int i = 0; i < st->ncols; i++)
                    fprintf(at.fp, "%s%c", st->cols[i], i + 1 < st->ncols ? ',' : '\n');
            }
            free(p);
        }
        free(rel);
    }
    run_metrics *rm = sl_calloc(1, sizeof *rm);
    trun_result *tres = NULL;
    if (rc == 0 && st->trans) {
        tres = sl_calloc(1, sizeof *tres);
        const sc_case *base = &s->cases[grid_sweep && idx >= 0 ? idx : 0];
        rc = run_trans(st, base, c, x, idx >= 0, dir, &a, tres, &e);
    } else if (rc == 0 && !st->netlist) {
        rc = run_case_mem(c, rm, gb_row, &a, &e);
    } else if (rc == 0) {
        nl_model *m = nl_load(st->netlist_path, over_param, &po, &e);
        if (!m) {
            rc = -1;
        } else {
            nl_row_ctx nc = {&a, sl_calloc((size_t)st->ncols + 1, sizeof(double))};
            sim_stats sst;
            rc = netrun_sim(m, &c->P.sim, c->P.sim.end, net_row, &nc, NULL, &sst, &e);
            free(nc.buf);
            nl_free(&m);
        }
    }
    if (rc == 0) {
        for (int k = 0; k < st->m; k++) {
            const st_metric *mt = &st->met[k];
            if (mt->kind == MK_GB) y[k] = st_gb_metric(mt->gb, rm, c);
            else if (mt->kind == MK_TR) y[k] = st_tr_metric(mt, tres);
            else if (a.opn[k] == 0) y[k] = NAN;
            else y[k] = mt->kind == MK_MEAN ? a.opv[k] / (double)a.opn[k] : a.opv[k];
        }
        /* band points after the last row take its values */
        for (int k = a.next_k; k < st->T && a.next_k > 0; k++)
            for (int b = 0; b < st->nb; b++) band[b * st->T + k] = band[b * st->T + a.next_k - 1];
        *st_rec_status(rec) = REC_OK;
    } else {
        *st_rec_status(rec) = REC_FAILED;
        *st_rec_code(rec) = e.code ? e.code : SL_EXIT_SOLVER;
        memcpy(st_rec_err(rec), e.msg, ST_ERRLEN - 1);
        st_rec_err(rec)[ST_ERRLEN - 1] = 0;
        for (int k = 0; k < st->m; k++) y[k] = NAN;
        for (int k = 0; k < st->nb * st->T; k++) band[k] = NAN;
    }
    if (a.csv) {
        if (rc == 0 && sl_atomic_commit(&at, &e) == 0) {
            sl_buf b = {0};
            if (!st->netlist) {
                run_metrics_json(&b, c, rm);
                char *p = sl_aprintf("%s/metrics.json", dir);
                sl_write_file_atomic(p, b.data, b.len, &e);
                free(p);
                sl_buf_free(&b);
                sc_case_ini(c, &b);
                p = sl_aprintf("%s/scenario.ini", dir);
                sl_write_file_atomic(p, b.data, b.len, &e);
                free(p);
                sl_buf_free(&b);
            }
        } else if (rc != 0) {
            sl_atomic_abort(&at);
        }
    }
    free(dir);
    free(rm);
    free(tres);
    free(c);
}

/* ---- the runner ------------------------------------------------------------------- */

typedef struct runner {
    const study *st;
    const st_meta *meta;
    const study_opts *o;
    int fd;
    size_t rs;
    pthread_mutex_t mu;
    long next, done, skipped, failed, total;
    double t0, last_print;
    int werr;
} runner;

static off_t rec_off(const runner *R, long idx)
{
    /* the nominal record sits at slot 0 */
    return (off_t)ST_HEADER + (off_t)R->rs * (off_t)(idx < 0 ? 0 : idx - R->meta->lo + 1);
}

static void progress(runner *R, int final)
{
    if (R->o->quiet) return;
    double now = sl_wall_time();
    if (!final && now - R->last_print < (isatty(2) ? 0.2 : 5.0)) return;
    R->last_print = now;
    long n = R->total, d = R->done;
    double rate = now > R->t0 ? (double)(d - R->skipped) / (now - R->t0) : 0;
    if (isatty(2)) {
        int w = 30, f = n ? (int)(d * w / n) : w;
        fprintf(stderr, "\r[%.*s%*s] %ld/%ld cases, %ld failed, %.0f cases/s ", f,
                "##############################", w - f, "", d, n, R->failed, rate);
        if (final) fputc('\n', stderr);
    } else {
        fprintf(stderr, "study: %ld/%ld cases, %ld failed, %.0f cases/s\n", d, n, R->failed,
                rate);
    }
}

static void *worker(void *arg)
{
    runner *R = arg;
    unsigned char *rec = sl_malloc(R->rs);
    for (;;) {
        pthread_mutex_lock(&R->mu);
        long idx = R->next < R->meta->hi ? R->next++ : -1;
        pthread_mutex_unlock(&R->mu);
        if (idx < 0) break;
        int32_t status = 0;
        if (R->o->resume &&
            pread(R->fd, &status, sizeof status, rec_off(R, idx)) == (ssize_t)sizeof status &&
            status != REC_TODO) {
            pthread_mutex_lock(&R->mu);
            R->done++;
            R->skipped++;
            if (status == REC_FAILED) R->failed++;
            pthread_mutex_unlock(&R->mu);
            continue;
        }
        run_case(R->st, idx, R->meta, rec, R->o->outdir, idx < R->st->traj_keep);
        int bad = pwrite(R->fd, rec, R->rs, rec_off(R, idx)) != (ssize_t)R->rs;
        pthread_mutex_lock(&R->mu);
        if (bad) R->werr = errno ? errno : EIO;
        R->done++;
        if (*st_rec_status(rec) == REC_FAILED) {
            R->failed++;
            if (!R->o->quiet && R->failed <= 5)
                fprintf(stderr, "%sstudy: case %ld failed: %s\n", isatty(2) ? "\n" : "", idx,
                        st_rec_err(rec));
        }
        progress(R, 0);
        pthread_mutex_unlock(&R->mu);
    }
    free(rec);
    return NULL;
}

static int study_cases_mat(const char *outdir, int want, sl_err *e);

/* Opens (or, resuming, reopens) the partial record file of this slice. */
static int open_records(runner *R, const char *part, const char *done_path, int *complete,
                        sl_err *e)
{
    char hdr[ST_HEADER];
    st_meta_write(R->meta, hdr);
    *complete = 0;
    if (R->o->resume) {
        const char *have = access(part, F_OK) == 0 ? part : (access(done_path, F_OK) == 0 ? done_path : NULL);
        if (have) {
            int fd = open(have, O_RDWR);
            char old[ST_HEADER];
            if (fd < 0 || pread(fd, old, ST_HEADER, 0) != ST_HEADER ||
                memcmp(old, hdr, ST_HEADER) != 0) {
                if (fd >= 0) close(fd);
                return sl_seterr(e, SL_EXIT_INPUT, "%s: cannot resume: written by another "
                                 "scenario, study or slice (rerun without --resume)", have);
            }
            if (have == done_path) {
                *complete = 1;
                close(fd);
                return 0;
            }
            struct stat sb;
            off_t want = (off_t)ST_HEADER + (off_t)R->rs * (off_t)(R->meta->hi - R->meta->lo + 1);
            if (fstat(fd, &sb) == 0 && sb.st_size < want && ftruncate(fd, want) != 0) {
                close(fd);
                return sl_seterr(e, SL_EXIT_INPUT, "%s: %s", have, strerror(errno));
            }
            R->fd = fd;
            return 0;
        }
    }
    unlink(done_path);
    int fd = open(part, O_RDWR | O_CREAT | O_TRUNC, 0644);
    if (fd < 0) return sl_seterr(e, SL_EXIT_INPUT, "%s: %s", part, strerror(errno));
    off_t want = (off_t)ST_HEADER + (off_t)R->rs * (off_t)(R->meta->hi - R->meta->lo + 1);
    if (pwrite(fd, hdr, ST_HEADER, 0) != ST_HEADER || ftruncate(fd, want) != 0) {
        close(fd);
        unlink(part);
        return sl_seterr(e, SL_EXIT_INPUT, "%s: %s", part, strerror(errno));
    }
    R->fd = fd;
    return 0;
}

static void study_json(sl_buf *b, const st_meta *m, const study_opts *o, long nrun, long nfail,
                       double wall)
{
    sl_buf_puts(b, "{\n  \"tool\": \"shiftlab\",\n  \"version\": \"" SL_VERSION "\",\n  \"command\": ");
    sl_json_str(b, o->cmdline ? o->cmdline : "");
    sl_buf_printf(b, ",\n  \"scenario_hash\": \"%s\",\n  \"method\": \"%s\",\n  \"cases\": %ld,\n"
                  "  \"slice\": {\"shard\": \"%d/%d\", \"first\": %ld, \"end\": %ld},\n"
                  "  \"ran\": %ld,\n  \"failed\": %ld,\n  \"wall_s\": ", m->hash, m->method, m->n,
                  m->shard_k, m->shard_n, m->lo, m->hi, nrun, nfail);
    sl_json_num(b, wall);
    sl_buf_puts(b, ",\n  \"cases_per_s\": ");
    sl_json_num(b, wall > 0 ? (double)nrun / wall : NAN);
    sl_buf_puts(b, "\n}\n");
}

int study_run(const scenario *s, study *st, const study_opts *o, sl_err *e)
{
    int K = o->shard_n ? o->shard_k : 1, N = o->shard_n ? o->shard_n : 1;
    if (K < 1 || N < 1 || K > N)
        return sl_seterr(e, SL_EXIT_INPUT, "--shard %d/%d: K must be in 1..N", K, N), SL_EXIT_INPUT;
    long n = st->ncases;
    long lo = (long)((__int128)n * (K - 1) / N), hi = (long)((__int128)n * K / N);
    st_meta meta;
    st_meta_from_study(st, lo, hi, K, N, &meta);
    if (sl_mkdirs_in(o->outdir, "study", e) != 0) return SL_EXIT_INPUT;
    sl_sweep_stale_tmp(o->outdir, 3);
    char *part = sl_aprintf("%s/study/cases.bin.partial", o->outdir);
    char *done_path = sl_aprintf("%s/study/cases.bin", o->outdir);
    runner R;
    memset(&R, 0, sizeof R);
    pthread_mutex_init(&R.mu, NULL);
    R.st = st;
    R.meta = &meta;
    R.o = o;
    R.rs = st_rec_size(&meta);
    R.next = lo;
    R.total = hi - lo;
    R.fd = -1;
    int code = SL_EXIT_INPUT, complete = 0;
    double t0 = sl_wall_time();
    R.t0 = t0;
    if (open_records(&R, part, done_path, &complete, e) != 0) goto out;
    /* the resolved scenario beside the results */
    {
        sl_buf b = {0};
        sc_resolved_ini(s, &b);
        char *sp = sl_aprintf("%s/scenario.ini", o->outdir);
        int rc = sl_write_file_atomic(sp, b.data, b.len, e);
        free(sp);
        sl_buf_free(&b);
        if (rc != 0) goto out;
    }
    if (!complete) {
        if (!o->quiet)
            fprintf(stderr, "study: %s design, %ld cases%s, slice %d/%d = cases %ld..%ld\n",
                    study_method(st), n, st->method == SM_SOBOL ? " (Saltelli N*(d+2))" : "", K,
                    N, lo, hi - 1);
        unsigned char *rec = sl_malloc(R.rs);
        int32_t status = 0;
        if (!(o->resume && pread(R.fd, &status, 4, rec_off(&R, -1)) == 4 && status != REC_TODO)) {
            run_case(st, -1, &meta, rec, o->outdir, 0);
            if (pwrite(R.fd, rec, R.rs, rec_off(&R, -1)) != (ssize_t)R.rs) R.werr = errno;
        }
        free(rec);
        int nt = o->jobs < 1 ? 1 : (o->jobs > 64 ? 64 : o->jobs);
        pthread_t th[64];
        int started = 0;
        for (int i = 0; i < nt && nt > 1; i++)
            if (pthread_create(&th[i], NULL, worker, &R) == 0) started++;
        if (started == 0) worker(&R);
        for (int i = 0; i < started; i++) pthread_join(th[i], NULL);
        progress(&R, 1);
        if (o->resume && R.skipped && !o->quiet)
            fprintf(stderr, "study: resumed: %ld of %ld cases were already done, %ld rerun\n",
                    R.skipped, R.total, R.total - R.skipped);
        if (R.werr) {
            sl_seterr(e, SL_EXIT_INPUT, "%s: write failed: %s", part, strerror(R.werr));
            goto out;
        }
        if (fsync(R.fd) != 0 || close(R.fd) != 0 || rename(part, done_path) != 0) {
            R.fd = -1;
            sl_seterr(e, SL_EXIT_INPUT, "%s: %s", done_path, strerror(errno));
            goto out;
        }
        R.fd = -1;
    } else if (!o->quiet) {
        fprintf(stderr, "study: %s is already complete\n", done_path);
    }
    double wall = sl_wall_time() - t0;
    {
        sl_buf b = {0};
        study_json(&b, &meta, o, R.total - R.skipped, R.failed, wall);
        char *p = sl_aprintf("%s/study/%s", o->outdir, N > 1 ? "shard.json" : "study.json");
        int rc = sl_write_file_atomic(p, b.data, b.len, e);
        free(p);
        sl_buf_free(&b);
        if (rc != 0) goto out;
    }
    if (N > 1) {
        code = SL_EXIT_OK;
        if (!o->quiet)
            fprintf(stderr, "study: shard %d/%d done (%ld cases in %.1f s); merge with shiftlab "
                    "merge\n", K, N, R.total, wall);
        goto out;
    }
    code = st_finalize(done_path, o->outdir, NULL, o->quiet, e);
    if (code < 0) code = sl_exit_code(e);
    else if (study_cases_mat(o->outdir, sc_formats(s) & SC_FMT_MAT, e) != 0)
        code = sl_exit_code(e);
out:
    if (R.fd >= 0) close(R.fd);
    pthread_mutex_destroy(&R.mu);
    free(part);
    free(done_path);
    return code;
}

/* DIR/study/cases.mat beside cases.csv when the scenario asks for MAT files
** (sim.formats = csv, mat), else an earlier run's cases.mat is removed so no
** stale file sits beside the new table. Returns 0 or -1 with e. */
static int study_cases_mat(const char *outdir, int want, sl_err *e)
{
    char *csv = sl_aprintf("%s/study/cases.csv", outdir);
    char *mat = sl_aprintf("%s/study/cases.mat", outdir);
    int rc = want ? mat_from_csv(csv, mat, e) : sl_remove_output(mat, e);
    free(csv);
    free(mat);
    return rc;
}

/* ---- merging shards ---------------------------------------------------------------- */

static int copy_file(const char *from, const char *to, sl_err *e)
{
    size_t len;
    char *d = sl_read_file(from, (size_t)64 << 20, &len, e);
    if (!d) return -1;
    int rc = sl_write_file_atomic(to, d, len, e);
    free(d);
    return rc;
}

int study_merge(const char *outdir, const char *const *shards, int ns, int quiet, sl_err *e)
{
    if (ns < 1) return sl_seterr(e, SL_EXIT_INPUT, "merge: no shard directories"), SL_EXIT_INPUT;
    st_reader *r = sl_calloc((size_t)ns, sizeof *r);
    int code = SL_EXIT_INPUT, opened = 0;
    char *tmp = NULL, *dst = NULL;
    FILE *out = NULL;
    for (int i = 0; i < ns; i++, opened++) {
        char *p = sl_aprintf("%s/study/cases.bin", shards[i]);
        if (access(p, F_OK) != 0) {
            char *q = sl_aprintf("%s/study/cases.bin.partial", shards[i]);
            int partial = access(q, F_OK) == 0;
            free(q);
            sl_seterr(e, SL_EXIT_INPUT, "merge: %s: %s", shards[i],
                      partial ? "the shard did not finish (study/cases.bin.partial); rerun it "
                                "with --resume" : "not a study shard (no study/cases.bin)");
            free(p);
            goto out;
        }
        int rc = st_reader_open(&r[i], p, e);
        free(p);
        if (rc != 0) goto out;
    }
    const st_meta *m0 = &r[0].meta;
    int N = m0->shard_n;
    char *seen = sl_calloc((size_t)N + 1, 1);
    int *who = sl_calloc((size_t)N + 1, sizeof(int));
    for (int i = 0; i < ns; i++) {
        const st_meta *m = &r[i].meta;
        char h0[ST_HEADER], h1[ST_HEADER];
        st_meta tmpm = *m;
        tmpm.lo = m0->lo, tmpm.hi = m0->hi, tmpm.shard_k = m0->shard_k;
        st_meta_write(&tmpm, h1);
        st_meta_write(m0, h0);
        if (strcmp(m->hash, m0->hash) != 0 || memcmp(h0, h1, ST_HEADER) != 0) {
            sl_seterr(e, SL_EXIT_INPUT, "merge: %s and %s are shards of different studies "
                      "(scenario hash %.12s vs %.12s%s)", shards[0], shards[i], m0->hash, m->hash,
                      strcmp(m->hash, m0->hash) ? "" : ", same scenario but another split");
            free(seen);
            free(who);
            goto out;
        }
        if (seen[m->shard_k]) {
            sl_seterr(e, SL_EXIT_INPUT, "merge: slice %d/%d given twice: %s and %s", m->shard_k, N,
                      shards[who[m->shard_k]], shards[i]);
            free(seen);
            free(who);
            goto out;
        }
        seen[m->shard_k] = 1;
        who[m->shard_k] = i;
    }
    {
        sl_buf miss = {0};
        for (int k = 1; k <= N; k++)
            if (!seen[k]) sl_buf_printf(&miss, "%s%d/%d", miss.len ? ", " : "", k, N);
        if (miss.len) {
            sl_seterr(e, SL_EXIT_INPUT, "merge: missing slice%s %s of the %d-way split",
                      strchr(miss.data, ',') ? "s" : "", miss.data, N);
            sl_buf_free(&miss);
            free(seen);
            free(who);
            goto out;
        }
    }
    if (sl_mkdirs_in(outdir, "study", e) != 0) {
        free(seen);
        free(who);
        goto out;
    }
    dst = sl_aprintf("%s/study/cases.bin", outdir);
    tmp = sl_aprintf("%s.tmp.%ld", dst, (long)getpid());
    out = fopen(tmp, "wb");
    if (!out) {
        sl_seterr(e, SL_EXIT_INPUT, "%s: %s", tmp, strerror(errno));
        free(seen);
        free(who);
        goto out;
    }
    st_meta full = *m0;
    full.lo = 0;
    full.hi = full.n;
    full.shard_k = full.shard_n = 1;
    char hdr[ST_HEADER];
    st_meta_write(&full, hdr);
    fwrite(hdr, 1, ST_HEADER, out);
    /* the nominal record (the same in every shard), then the slices in order */
    fseeko(r[0].fp, ST_HEADER, SEEK_SET);
    if (!st_reader_next(&r[0])) {
        sl_seterr(e, SL_EXIT_INPUT, "%s: truncated", shards[0]);
        free(seen);
        free(who);
        goto out;
    }
    fwrite(r[0].rec, 1, r[0].rs, out);
    long ncopied = 0;
    for (int k = 1; k <= N; k++) {
        st_reader *rk = &r[who[k]];
        st_reader_rewind(rk);
        long want = rk->meta.hi - rk->meta.lo;
        for (long j = 0; j < want; j++) {
            if (!st_reader_next(rk) || *st_rec_status(rk->rec) == REC_TODO) {
                sl_seterr(e, SL_EXIT_INPUT, "merge: %s: case %ld of slice %d/%d is missing",
                          shards[who[k]], rk->meta.lo + j, k, N);
                free(seen);
                free(who);
                goto out;
            }
            fwrite(rk->rec, 1, rk->rs, out);
            ncopied++;
        }
    }
    free(seen);
    free(who);
    if (fflush(out) != 0 || ferror(out) || fsync(fileno(out)) != 0) {
        sl_seterr(e, SL_EXIT_INPUT, "%s: write failed: %s", tmp, strerror(errno));
        goto out;
    }
    fclose(out);
    out = NULL;
    if (rename(tmp, dst) != 0) {
        sl_seterr(e, SL_EXIT_INPUT, "%s: %s", dst, strerror(errno));
        goto out;
    }
    {
        char *from = sl_aprintf("%s/scenario.ini", shards[0]);
        char *to = sl_aprintf("%s/scenario.ini", outdir);
        if (access(from, R_OK) == 0 && strcmp(from, to) != 0) copy_file(from, to, e);
        free(from);
        free(to);
    }
    if (!quiet) fprintf(stderr, "merge: %d shards, %ld cases into %s\n", ns, ncopied, dst);
    code = st_finalize(dst, outdir, NULL, quiet, e);
    if (code < 0) {
        code = sl_exit_code(e);
    } else {
        /* MAT or not as the shards' resolved scenario says */
        char *ini = sl_aprintf("%s/scenario.ini", outdir);
        sl_err le = {0};
        scenario *ms = access(ini, R_OK) == 0 ? sc_load(ini, NULL, 0, &le) : NULL;
        if (study_cases_mat(outdir, ms && (sc_formats(ms) & SC_FMT_MAT), e) != 0)
            code = sl_exit_code(e);
        sc_free(&ms);
        free(ini);
    }
out:
    if (out) {
        fclose(out);
        unlink(tmp);
    }
    for (int i = 0; i < opened; i++) st_reader_close(&r[i]);
    free(r);
    free(tmp);
    free(dst);
    return code;
}
