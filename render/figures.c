/*
** figures.c -- [figure.NAME] sections of a scenario turned into PNG/SVG/PDF
** files with plot.h (see figures.h for the keys and the contract).
**
** Phases: (1) every figure section is parsed and validated into an fspec
** (errors name file, line and key; nothing is read yet); (2) the selected
** figures are split into groups that share no case (partition) and each group
** goes to a worker: this process, plus forked children when jobs > 1; (3) a
** worker queues the trajectories its figures need for reader threads, which
** parse only the needed columns into arrays, and draws its figures in order,
** waiting only for the cases the next figure needs (and reading queued files
** itself while it waits). Children send their per-figure results and
** warnings back as text lines on a pipe; the parent assembles everything in
** declaration order. Phase 1 is figures_spec.c, the readers of phase 3 are
** figures_cache.c (shared types in figures_impl.h); this file partitions,
** forks and draws.
*/
#include "figures_impl.h"

#include "trans.h"

#include <errno.h>
#include <malloc.h>
#include <math.h>
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <pango/pango.h>

#include "csv.h"
#include "forkguard.h"
#include "gearbox.h"
#include "plot.h"
#include "rundir.h"

/* {================================ drawing ================================ */

typedef struct wlist {
    char **v;
    int n, cap;
} wlist;

static void wadd(wlist *w, char *msg)
{
    if (w->n == w->cap) {
        w->cap = w->cap ? 2 * w->cap : 16;
        w->v = sl_reallocarray(w->v, (size_t)w->cap, sizeof *w->v);
    }
    w->v[w->n++] = msg;
}

/* The manifest's record of case id, or NULL. */
static const rd_case *run_case(const rundir *rd, const char *id)
{
    int i = rd_find(rd, id);
    return i < 0 ? NULL : &rd->cases[i];
}

/* What every drawing worker shares (read-only). */
typedef struct job {
    const char *run_dir;
    const scenario *s;
    const fspec *fs;
    int nf;
    const rundir *rd; /* the run's manifest */
    double dpi, t0;
    int pdf;
    int nthreads; /* reader threads per worker */
} job;

/* What drawing one figure produced, filled by the worker that drew it. */
typedef struct fres {
    int done; /* every file of the figure written */
    int w, h;
    double ms;
    wlist warn;
} fres;

/* Draws one panel's series. Returns -1 with e only for plot.h errors. */
static int draw_panel(const job *J, const fspec *f, int pi, plot_panel *pp, cache *c, fres *fr,
                      sl_err *e)
{
    const scenario *s = J->s;
    const pspec *p = &f->p[pi];
    if (plot_panel_set_title(pp, p->title, e) || plot_panel_set_xlabel(pp, p->xlabel, e) ||
        plot_panel_set_ylabel(pp, p->ylabel, e) || plot_panel_set_letter(pp, p->letter, e))
        return -1;
    if (p->xlim_set && plot_panel_set_xlim(pp, p->xlim[0], p->xlim[1], e)) return -1;
    if (p->ylim_set && plot_panel_set_ylim(pp, p->ylim[0], p->ylim[1], e)) return -1;
    plot_panel_set_grid(pp, p->grid);
    plot_panel_set_legend(pp, p->legend);
    for (int k = 0; k < p->ns; k++) {
        const sspec *q = &p->ser[k];
        const char *id = s->cases[q->ci].id;
        const rd_case *mc = run_case(J->rd, id);
        const double *x = NULL, *y = NULL;
        size_t n = 0;
        char *why = NULL;
        if (!mc) {
            why = sl_aprintf("case %s is not in the run's manifest", id);
        } else if (!mc->ok) {
            why = sl_aprintf("case %s failed in the run%s%s%s", id, mc->error[0] ? " (" : "",
                             mc->error, mc->error[0] ? ")" : "");
        } else {
            centry *ce = fig_wait_entry(c, q->ci);
            if (!ce->usable) /* the run says ok: an empty or broken file is bad input */
                return sl_seterr(e, SL_EXIT_INPUT, "case %s has status ok in the manifest, but "
                                 "%s", id, ce->why);
            else if (!ce->has[GB_T] || !ce->has[q->col]) {
                why = sl_aprintf("case %s: trajectory.csv has no column %s", id,
                                 !ce->has[GB_T] ? "time_s" : fig_cols[q->col]);
            } else {
                n = ce->nrows;
                x = ce->v[GB_T];
                y = ce->v[q->col];
                size_t fin = 0;
                for (size_t i = 0; i < n && !fin; i++) fin = isfinite(x[i]) && isfinite(y[i]);
                if (!fin) why = sl_aprintf("case %s: %s has no finite value", id,
                                           fig_cols[q->col]);
            }
        }
        if (why) {
            for (char *t = why; *t; t++)
                if (*t == '\n' || *t == '\r') *t = ' ';
            wadd(&fr->warn, sl_aprintf("figure.%s: %s: drawn as no data", f->name, why));
            free(why);
            x = y = NULL;
            n = 0;
        }
        const char *label = q->label;
        char *fallback = NULL;
        if (!label && n == 0) label = fallback = sl_aprintf("%s %s", id, fig_pretty(q->col, 0));
        int rc = plot_panel_add_series(pp, x, y, n, label, k, e);
        free(fallback);
        if (rc) return -1;
    }
    /* vertical markers */
    if (p->vmode == 0 && s->trans) {
        /* a transmission: one marker per shift of its drive */
        const tr_desc *t = s->trans;
        int nl = 0;
        for (int k = 0; k < t->nshifts && nl < MAX_VLINES; k++) {
            double ts = t->shift[k].start;
            if (p->xlim_set && (ts <= p->xlim[0] || ts >= p->xlim[1])) continue;
            if (plot_panel_add_vline(pp, ts, NULL, e)) return -1;
            nl++;
        }
    } else if (p->vmode == 0) {
        double seen[MAX_VLINES];
        int ns = 0;
        for (int k = 0; k < p->ns && ns < MAX_VLINES; k++) {
            double ts = s->cases[p->ser[k].ci].P.gb.t_shift;
            int dup = !isfinite(ts) || ts <= 0;
            for (int j = 0; j < ns && !dup; j++) dup = fabs(seen[j] - ts) < 1e-9;
            if (dup) continue;
            if (p->xlim_set && (ts <= p->xlim[0] || ts >= p->xlim[1])) continue;
            /* labelled only in one-panel figures: small panels have no room */
            const char *lab = ns == 0 && f->rows * f->cols == 1 ? "shift start" : NULL;
            if (plot_panel_add_vline(pp, ts, lab, e)) return -1;
            seen[ns++] = ts;
        }
    } else if (p->vmode == 2) {
        for (int k = 0; k < p->nv; k++)
            if (plot_panel_add_vline(pp, p->v[k], NULL, e)) return -1;
    }
    if (p->inset_set &&
        plot_panel_set_inset(pp, p->inset[0], p->inset[1], p->inset[2], p->inset[3],
                             p->inset_loc, e))
        return -1;
    return 0;
}

/* Prefixes e->msg with "figure.NAME: ". */
static int fig_fail(sl_err *e, const fspec *f)
{
    char tmp[sizeof e->msg];
    int k = snprintf(tmp, sizeof tmp, "figure.%s: ", f->name);
    if (k > 0 && (size_t)k < sizeof tmp) fig_copy_str(tmp + k, sizeof tmp - (size_t)k, e->msg);
    fig_copy_str(e->msg, sizeof e->msg, tmp);
    if (!e->code) e->code = SL_EXIT_INPUT;
    return -1;
}

static const char *const EXT[3] = {"png", "svg", "pdf"};

/* Draws figure f and writes its files (atomically, by plot.h). */
static int render_fig(const job *J, const fspec *f, cache *c, fres *fr, sl_err *e)
{
    double t0 = sl_wall_time();
    int wpx = (int)lround(f->w_in * J->dpi), hpx = (int)lround(f->h_in * J->dpi);
    plot_fig *pf = plot_fig_new(f->rows, f->cols, wpx, hpx, J->dpi / 100.0, e);
    if (!pf) return fig_fail(e, f);
    int rc = 0;
    for (int pi = 0; pi < f->rows * f->cols && rc == 0; pi++)
        rc = draw_panel(J, f, pi, plot_fig_panel(pf, pi / f->cols, pi % f->cols), c, fr, e);
    if (rc) {
        plot_fig_free(&pf);
        return fig_fail(e, f);
    }
    fr->w = plot_fig_width(pf);
    fr->h = plot_fig_height(pf);
    for (int k = 0; k < (J->pdf ? 3 : 2) && rc == 0; k++) {
        char *rel = sl_aprintf("figures/%s.%s", f->name, EXT[k]);
        char *path = sl_path_join(J->run_dir, rel);
        if (!path)
            rc = sl_seterr(e, SL_EXIT_INPUT, "figure.%s: bad output path %s", f->name, rel);
        else
            rc = k == 0 ? plot_fig_write_png(pf, path, e)
               : k == 1 ? plot_fig_write_svg(pf, path, e)
                        : plot_fig_write_pdf(pf, path, e);
        free(path);
        free(rel);
    }
    plot_fig_free(&pf);
    fr->done = rc == 0;
    fr->ms = 1000 * (sl_wall_time() - t0);
    if (rc && !e->code) e->code = SL_EXIT_INPUT;
    return rc;
}

/* Draws the figures i with owner[i] == me: queues their trajectories for
** J->nthreads reader threads, draws in declaration order as the data arrives,
** then frees the data. Stops at the first error (returned with e). */
static int run_worker(const job *J, const int *owner, int me, fres *res, int *ntab,
                      double *read_s, sl_err *e)
{
    const scenario *s = J->s;
    cache c = {.run_dir = J->run_dir, .s = s, .t0 = J->t0};
    c.ent = sl_calloc((size_t)s->ncases + 1, sizeof *c.ent);
    c.queue = sl_calloc((size_t)s->ncases + 1, sizeof *c.queue);
    pthread_mutex_init(&c.mu, NULL);
    pthread_cond_init(&c.cv, NULL);
    for (int i = 0; i < J->nf; i++) {
        if (owner[i] != me) continue;
        const fspec *f = &J->fs[i];
        for (int pi = 0; pi < f->rows * f->cols; pi++)
            for (int k = 0; k < f->p[pi].ns; k++) {
                int ci = f->p[pi].ser[k].ci;
                const rd_case *mc = run_case(J->rd, s->cases[ci].id);
                if (!mc || !mc->ok) continue;
                c.ent[ci].need[GB_T] = 1;
                c.ent[ci].need[f->p[pi].ser[k].col] = 1;
                if (c.ent[ci].queued) continue;
                c.ent[ci].queued = 1;
                c.queue[c.nq++] = ci;
            }
    }
    int nthr = J->nthreads < c.nq ? J->nthreads : c.nq;
    pthread_t th[MAX_READERS];
    int started = 0;
    for (int i = 0; i < nthr; i++)
        if (pthread_create(&th[started], NULL, fig_reader, &c) == 0) started++;
    int rc = 0;
    for (int i = 0; i < J->nf && rc == 0; i++)
        if (owner[i] == me) rc = render_fig(J, &J->fs[i], &c, &res[i], e);
    /* stop readers: drop what is still queued, then join */
    pthread_mutex_lock(&c.mu);
    c.next = c.nq;
    pthread_mutex_unlock(&c.mu);
    for (int i = 0; i < started; i++) pthread_join(th[i], NULL);
    for (int i = 0; i < s->ncases; i++) {
        *ntab += c.ent[i].usable;
        for (int g = 0; g < fig_ncols; g++) free(c.ent[i].v[g]);
    }
    if (c.t_read > *read_s) *read_s = c.t_read;
    pthread_mutex_destroy(&c.mu);
    pthread_cond_destroy(&c.cv);
    free(c.ent);
    free(c.queue);
    return rc;
}

/* CPUs this process may run on (its affinity mask: `taskset -c 0 shiftlab
** plot` draws on one thread), else the online CPUs. */
static int cpu_count(void)
{
    cpu_set_t set;
    long n = sched_getaffinity(0, sizeof set, &set) == 0 ? CPU_COUNT(&set) : 0;
    if (n < 1) n = sysconf(_SC_NPROCESSORS_ONLN);
    return n < 1 ? 1 : n > MAX_READERS ? MAX_READERS : (int)n;
}

/* Splits the selected figures (fs[i].rows > 0) among at most nw workers so that
** figures sharing a case stay together (each trajectory is then read by one
** process only), balancing an estimate of the work; owner[i] = worker or -1.
** Returns the number of workers used. */
static int partition(const fspec *fs, int nf, int ncases, int nw, int *owner)
{
    int *comp = sl_malloc(sizeof *comp * (size_t)(nf + 1));
    int *first = sl_malloc(sizeof *first * (size_t)(ncases + 1));
    for (int c = 0; c < ncases; c++) first[c] = -1;
    for (int i = 0; i < nf; i++) comp[i] = i;
    for (int i = 0; i < nf; i++) {
        if (!fs[i].rows) continue;
        for (int pi = 0; pi < fs[i].rows * fs[i].cols; pi++)
            for (int k = 0; k < fs[i].p[pi].ns; k++) {
                int ci = fs[i].p[pi].ser[k].ci;
                if (first[ci] < 0) {
                    first[ci] = i;
                    continue;
                }
                int a = i, b = first[ci];
                while (comp[a] != a) a = comp[a];
                while (comp[b] != b) b = comp[b];
                if (a != b) comp[a > b ? a : b] = a < b ? a : b;
            }
    }
    /* cost of each component: drawing (per figure and series) plus reading */
    double *cost = sl_calloc((size_t)(nf + 1), sizeof *cost);
    for (int i = 0; i < nf; i++) {
        if (!fs[i].rows) continue;
        int r = i;
        while (comp[r] != r) r = comp[r];
        comp[i] = r;
        cost[r] += 10;
        for (int pi = 0; pi < fs[i].rows * fs[i].cols; pi++) cost[r] += 2.0 * fs[i].p[pi].ns;
    }
    for (int c = 0; c < ncases; c++)
        if (first[c] >= 0) cost[comp[first[c]]] += 4;
    double load[MAX_READERS] = {0};
    int *wof = sl_malloc(sizeof *wof * (size_t)(nf + 1));
    for (int i = 0; i < nf; i++) wof[i] = -1;
    int used = 0;
    for (;;) { /* largest unassigned component to the least loaded worker */
        int best = -1;
        for (int i = 0; i < nf; i++)
            if (fs[i].rows && comp[i] == i && wof[i] < 0 && (best < 0 || cost[i] > cost[best]))
                best = i;
        if (best < 0) break;
        int w = 0;
        for (int k = 1; k < nw; k++)
            if (load[k] < load[w]) w = k;
        wof[best] = w;
        load[w] += cost[best];
        if (w + 1 > used) used = w + 1;
    }
    for (int i = 0; i < nf; i++) owner[i] = fs[i].rows ? wof[comp[i]] : -1;
    free(wof);
    free(cost);
    free(first);
    free(comp);
    return used;
}

/* Child side: the results of worker `me` as lines on fd, then _exit. Lines:
** "F i done w h ms", "W i message", "T ntables read_s", "E code message". */
static void child_report(int fd, const job *J, const int *owner, int me, const fres *res,
                         int ntab, double read_s, int rc, const sl_err *e)
{
    sl_buf b = {0};
    for (int i = 0; i < J->nf; i++) {
        if (owner[i] != me) continue;
        sl_buf_printf(&b, "F %d %d %d %d %.3f\n", i, res[i].done, res[i].w, res[i].h, res[i].ms);
        for (int k = 0; k < res[i].warn.n; k++) sl_buf_printf(&b, "W %d %s\n", i, res[i].warn.v[k]);
    }
    sl_buf_printf(&b, "T %d %.6f\n", ntab, read_s);
    if (rc) {
        char msg[sizeof e->msg];
        fig_copy_str(msg, sizeof msg, e->msg);
        for (char *t = msg; *t; t++)
            if (*t == '\n') *t = ' ';
        sl_buf_printf(&b, "E %d %s\n", e->code ? e->code : SL_EXIT_INPUT, msg);
    }
    size_t off = 0;
    while (off < b.len) {
        ssize_t k = write(fd, b.data + off, b.len - off);
        if (k < 0 && errno == EINTR) continue;
        if (k <= 0) break;
        off += (size_t)k;
    }
    _exit(rc ? 1 : 0);
}

/* Parent side: reads a child's lines into res; returns -1 with e on "E". */
static int child_collect(int fd, pid_t pid, int nf, fres *res, int *ntab, double *read_s,
                         sl_err *e)
{
    sl_buf b = {0};
    char chunk[65536];
    for (;;) {
        ssize_t k = read(fd, chunk, sizeof chunk);
        if (k < 0 && errno == EINTR) continue;
        if (k <= 0) break;
        sl_buf_put(&b, chunk, (size_t)k);
    }
    sl_buf_put(&b, "", 1);
    close(fd);
    int status = 0, rc = 0, seen_t = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    for (char *line = b.data; line && *line;) {
        char *nl = strchr(line, '\n');
        if (nl) *nl = 0;
        int i = -1, n = 0, done = 0, w = 0, h = 0;
        double ms = 0;
        if (line[0] == 'F' && sscanf(line, "F %d %d %d %d %lf", &i, &done, &w, &h, &ms) == 5 &&
            i >= 0 && i < nf) {
            res[i].done = done;
            res[i].w = w;
            res[i].h = h;
            res[i].ms = ms;
        } else if (line[0] == 'W' && sscanf(line, "W %d %n", &i, &n) == 1 && i >= 0 && i < nf) {
            wadd(&res[i].warn, sl_strdup(line + n));
        } else if (line[0] == 'T' && sscanf(line, "T %d %lf", &i, &ms) == 2) {
            *ntab += i;
            if (ms > *read_s) *read_s = ms;
            seen_t = 1;
        } else if (line[0] == 'E' && sscanf(line, "E %d %n", &i, &n) == 1) {
            rc = sl_seterr(e, i, "%s", line + n);
        }
        line = nl ? nl + 1 : NULL;
    }
    sl_buf_free(&b);
    if (rc == 0 && (!seen_t || !WIFEXITED(status) || WEXITSTATUS(status) != 0))
        rc = sl_seterr(e, SL_EXIT_INPUT, "figures: a drawing process failed (%s %d)",
                       WIFSIGNALED(status) ? "signal" : "status",
                       WIFSIGNALED(status) ? WTERMSIG(status) : WEXITSTATUS(status));
    return rc;
}

/* The figures allocate and free the same large blocks over and over (a
** 1600x1000 surface is 6.4 MB, a trajectory's text 3 MB): glibc's default
** gives each of them fresh mmap'ed pages, and the page faults were ~15 % of
** `shiftlab plot`'s CPU (11 600 faults for the paper campaign, 7 000 with
** this). Blocks up to 32 MB come from the heap and stay there for reuse. */
static void tune_malloc(void)
{
    mallopt(M_MMAP_THRESHOLD, 32 << 20);
    mallopt(M_TRIM_THRESHOLD, 128 << 20);
}

int fig_render_all(const char *run_dir, const scenario *s, const fig_opts *o, fig_result *r,
                   sl_err *e)
{
    double t0 = sl_wall_time();
    tune_malloc();
    if (r) memset(r, 0, sizeof *r);
    if (!run_dir || !s) return sl_seterr(e, SL_EXIT_INPUT, "figures: no run directory or scenario");
    sl_out_root(run_dir); /* figures/ below it: no symlinks followed */
    if (fig_set_columns_run(s, run_dir, e) != 0) return -1;
    double dpi = o && o->dpi > 0 ? o->dpi : FIG_DEFAULT_DPI;
    if (!(dpi >= 10 && dpi <= 2000))
        return sl_seterr(e, SL_EXIT_INPUT, "figures: dpi %g is outside 10..2000", dpi);

    /* phase 1: validate every figure */
    const char **names = NULL;
    int nf = fig_spec_list(s, &names);
    fspec *fs = sl_calloc((size_t)(nf ? nf : 1), sizeof *fs);
    int rc = 0, nsel = 0;
    for (int i = 0; i < nf && rc == 0; i++) {
        rc = fig_spec_parse(s, names[i], &fs[i], e);
        if (rc) continue;
        if (o && o->only && strcmp(o->only, fs[i].name)) fs[i].rows = 0; /* not selected */
        else nsel++;
    }
    free(names);
    if (rc == 0 && o && o->only && nsel == 0) {
        const char **cand = sl_malloc(sizeof *cand * (size_t)(nf + 1));
        for (int i = 0; i < nf; i++) cand[i] = fs[i].name;
        char h[160];
        fig_hint(h, sizeof h, o->only, cand, nf);
        free(cand);
        rc = sl_seterr(e, SL_EXIT_INPUT, "figures: no [figure.%s] in the scenario%s", o->only, h);
    }
    rundir rd = {0};
    if (rc == 0 && nsel > 0) rc = rd_open(run_dir, &rd, e);
    char *figdir = rc == 0 && nsel > 0 ? sl_path_join(run_dir, "figures") : NULL;
    if (rc == 0 && nsel > 0 && (!figdir || sl_mkdirs(figdir, e))) {
        if (!figdir) sl_seterr(e, SL_EXIT_INPUT, "figures: bad run directory %s", run_dir);
        rc = -1;
    }
    free(figdir);
    if (rc || nsel == 0) {
        for (int i = 0; i < nf; i++) fig_spec_free(&fs[i]);
        free(fs);
        rd_close(&rd);
        if (r) r->wall_s = sl_wall_time() - t0;
        return rc;
    }

    /* phases 2 and 3: workers (this process and forked children) read and draw
    ** groups of figures that share no case; each uses reader threads */
    int ncpu = cpu_count();
    int nw = o && o->jobs > 0 ? (o->jobs > MAX_READERS ? MAX_READERS : o->jobs) : ncpu;
    int *owner = sl_malloc(sizeof *owner * (size_t)nf);
    nw = partition(fs, nf, s->ncases, nw, owner);
    job J = {.run_dir = run_dir, .s = s, .fs = fs, .nf = nf, .rd = &rd, .dpi = dpi,
             .t0 = t0, .pdf = o && o->pdf};
    J.nthreads = ncpu / nw > 1 ? ncpu / nw : 1;
    fres *res = sl_calloc((size_t)nf, sizeof *res);
    pid_t pid[MAX_READERS];
    int fd[MAX_READERS], local[MAX_READERS] = {0}, ntab = 0;
    double read_s = 0;
    fflush(NULL);
    for (int w = 1; w < nw; w++) { /* children before any thread or font of ours */
        int pfd[2];
        pid[w] = -1;
        if (pipe(pfd) == 0) {
            pid[w] = sl_fork("figures: worker process");
            if (pid[w] == 0) {
                close(pfd[0]);
                int cnt = 0;
                double crd = 0;
                sl_err ce = {0};
                int crc = run_worker(&J, owner, w, res, &cnt, &crd, &ce);
                child_report(pfd[1], &J, owner, w, res, cnt, crd, crc, &ce);
            }
            close(pfd[1]);
            fd[w] = pfd[0];
            if (pid[w] < 0) close(pfd[0]);
        }
        local[w] = pid[w] < 0; /* no process: drawn here after our own share */
    }
    rc = run_worker(&J, owner, 0, res, &ntab, &read_s, e);
    for (int w = 1; w < nw; w++) {
        sl_err we = {0};
        int wrc = local[w] ? (rc ? 0 : run_worker(&J, owner, w, res, &ntab, &read_s, &we))
                           : child_collect(fd[w], pid[w], nf, res, &ntab, &read_s, &we);
        if (wrc && rc == 0) {
            *e = we;
            rc = -1;
        }
    }

    /* results in declaration order, whoever drew them */
    for (int i = 0; i < nf; i++) {
        if (owner[i] < 0) continue;
        if (r) {
            for (int k = 0; k < res[i].warn.n; k++) {
                r->warnings = sl_reallocarray(r->warnings, (size_t)r->nwarnings + 1,
                                              sizeof *r->warnings);
                r->warnings[r->nwarnings++] = res[i].warn.v[k];
                res[i].warn.v[k] = NULL;
            }
        }
        if (r && res[i].done) {
            r->figs = sl_reallocarray(r->figs, (size_t)r->nfigs + 1, sizeof *r->figs);
            fig_item *it = &r->figs[r->nfigs++];
            memset(it, 0, sizeof *it);
            fig_copy_str(it->name, sizeof it->name, fs[i].name);
            it->title = sl_strdup(fs[i].title);
            it->caption = sl_strdup(fs[i].caption);
            it->width_px = res[i].w;
            it->height_px = res[i].h;
            it->nwarnings = res[i].warn.n;
            it->render_ms = res[i].ms;
            for (int k = 0; k < (J.pdf ? 3 : 2); k++) {
                char *rel = sl_aprintf("figures/%s.%s", fs[i].name, EXT[k]);
                r->files = sl_reallocarray(r->files, (size_t)r->nfiles + 1, sizeof *r->files);
                r->files[r->nfiles++] = sl_strdup(rel);
                *(k == 0 ? &it->png : k == 1 ? &it->svg : &it->pdf) = rel;
            }
        }
        fig_free_items(res[i].warn.v, res[i].warn.n);
        free(res[i].warn.v);
    }
    if (r) {
        r->ntables = ntab;
        r->read_s = read_s;
        r->wall_s = sl_wall_time() - t0;
    }
    free(res);
    free(owner);
    for (int i = 0; i < nf; i++) fig_spec_free(&fs[i]);
    free(fs);
    rd_close(&rd);
    return rc;
}

void fig_result_free(fig_result *r)
{
    if (!r) return;
    for (int i = 0; i < r->nfigs; i++) {
        fig_item *it = &r->figs[i];
        free(it->title);
        free(it->caption);
        free(it->png);
        free(it->svg);
        free(it->pdf);
    }
    free(r->figs);
    fig_free_items(r->files, r->nfiles);
    free(r->files);
    fig_free_items(r->warnings, r->nwarnings);
    free(r->warnings);
    memset(r, 0, sizeof *r);
}

int fig_plot_dir(const char *run_dir, const fig_opts *o, sl_err *e)
{
    char *path = run_dir ? rd_dir_file(run_dir, "scenario.ini") : NULL;
    if (!path) return sl_seterr(e, SL_EXIT_INPUT, "plot: bad run directory");
    scenario *s = rd_scenario(run_dir, e);
    if (!s) {
        free(path);
        if (!e->code) e->code = SL_EXIT_INPUT;
        return -1;
    }
    fig_result r = {0};
    int rc = fig_render_all(run_dir, s, o, &r, e);
    int quiet = o && o->quiet;
    if (!quiet) {
        for (int i = 0; i < r.nwarnings; i++) fprintf(stderr, "shiftlab: warning: %s\n", r.warnings[i]);
        if (rc == 0 && r.nfigs == 0)
            fprintf(stderr, "shiftlab: warning: %s declares no [figure.*] sections\n", path);
        else if (rc == 0)
            fprintf(stderr, "shiftlab: %d figure%s (%d files) written to %s/figures in %.2f s\n",
                    r.nfigs, r.nfigs == 1 ? "" : "s", r.nfiles, run_dir, r.wall_s);
    }
    fig_result_free(&r);
    sc_free(&s);
    free(path);
    return rc;
}

/* }========================================================================= */
