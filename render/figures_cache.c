/*
** figures_cache.c -- the trajectory cache of the figure workers: queued
** cases are parsed by reader threads into arrays of only the columns some
** figure draws; a worker waits only for the cases its next figure needs.
*/
#include "figures_impl.h"

#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <pango/pango.h>

#include "csv.h"
#include "gearbox.h"
#include "plot.h"
#include "rundir.h"

/* {============================ trajectory cache =========================== */



/*
** Decimal number at s (the CSV writer's "%.9g"-style output): returns the end
** of the number and *out, or NULL when s needs strtod (nan, inf, hex, a huge
** exponent). Up to 19 significant digits are kept; with an exponent of at most
** 22 the result is correctly rounded (one exact power of ten), beyond that it
** is within a few ulp, which no plot can show.
*/
static const char *fast_num(const char *s, double *out)
{
    static const double P10[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                   1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                   1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
    const char *p = s;
    int neg = 0, nd = 0, ex = 0, any = 0;
    if (*p == '-' || *p == '+') neg = *p++ == '-';
    unsigned long long m = 0;
    for (; *p >= '0' && *p <= '9'; p++, any = 1) {
        if (nd < 19) {
            m = m * 10 + (unsigned)(*p - '0');
            nd += m != 0;
        } else {
            ex++;
        }
    }
    if (*p == '.')
        for (p++; *p >= '0' && *p <= '9'; p++, any = 1)
            if (nd < 19) {
                m = m * 10 + (unsigned)(*p - '0');
                nd += m != 0;
                ex--;
            }
    if (!any) return NULL;
    if (*p == 'e' || *p == 'E') {
        const char *q = p + 1;
        int eneg = 0, e = 0, ed = 0;
        if (*q == '-' || *q == '+') eneg = *q++ == '-';
        for (; *q >= '0' && *q <= '9'; q++, ed++)
            if (e < 10000) e = e * 10 + (*q - '0');
        if (!ed) return NULL;
        ex += eneg ? -e : e;
        p = q;
    }
    if (ex < -300 || ex > 300 || nd > 18) return NULL;
    double v = (double)m;
    if (ex >= 0)
        v = ex <= 22 ? v * P10[ex] : v * pow(10, ex);
    else
        v = ex >= -22 ? v / P10[-ex] : v / pow(10, -ex);
    *out = neg ? -v : v;
    return p;
}

/*
** Parses the needed columns of one trajectory.csv. The header and the first
** data row go through sl_table_parse (the strict reader: names, quoting,
** BOM); the remaining rows are split on commas and only the needed fields are
** converted, which is what makes ten figures from 15 files of 20 columns x
** 20 001 rows fast. A row with the wrong number of fields, a bad number in a
** needed column or a missing final newline fails the whole file ("FILE:LINE:
** why" in ce->why), as sl_table_read would.
*/
static int parse_traj(const char *path, const char *text, size_t len, centry *ce)
{
    const char *end = text + len;
    const char *l1 = memchr(text, '\n', len);
    const char *l2 = l1 ? memchr(l1 + 1, '\n', (size_t)(end - l1 - 1)) : NULL;
    sl_table h = {0};
    sl_err e = {0};
    if (sl_table_parse(text, l2 ? (size_t)(l2 + 1 - text) : len, path, &h, &e)) {
        fig_copy_str(ce->why, sizeof ce->why, e.msg);
        return -1;
    }
    int ncols = h.ncols;
    signed char *want = sl_calloc((size_t)ncols, 1);
    for (int g = 0; g < fig_ncols; g++) {
        int c = sl_table_col(&h, fig_cols[g]);
        ce->has[g] = c >= 0;
        if (c >= 0 && ce->need[g]) want[c] = 1;
    }
    /* first guess of the row count from the first data row's length; grown if short */
    size_t first = l2 ? (size_t)(l2 - l1) : 1;
    size_t cap = (size_t)(end - l1) / (first ? first : 1) + 16;
    int map[SL_TABLE_MAX_COLS];
    for (int c = 0; c < ncols; c++) {
        map[c] = -1;
        if (!want[c]) continue;
        for (int g = 0; g < fig_ncols; g++)
            if (strcmp(h.names[c], fig_cols[g]) == 0) map[c] = g;
        ce->v[map[c]] = sl_reallocarray(NULL, cap, sizeof(double));
    }
    free(want);
    sl_table_free(&h);
    size_t r = 0;
    long line = 1;
    const char *p = l1 + 1;
    int rc = 0;
    /* one pass over the bytes: skipped fields are scanned, needed ones strtod'ed
    ** (the buffer is NUL-terminated, so strtod and the scans stop at its end) */
    while (p < end && rc == 0) {
        line++;
        const char *q = p;
        while (*q == ' ' || *q == '\t' || *q == '\r') q++;
        if (*q == '\n') {
            p = q + 1;
            continue;
        }
        if (r == cap) {
            cap *= 2;
            for (int g = 0; g < fig_ncols; g++)
                if (ce->v[g]) ce->v[g] = sl_reallocarray(ce->v[g], cap, sizeof(double));
        }
        int f = 0;
        q = p;
        for (;;) {
            if (f < ncols && map[f] >= 0) {
                double v;
                const char *ne = fast_num(q, &v);
                if (!ne) {
                    char *se;
                    v = strtod(q, &se);
                    ne = se;
                }
                const char *t = ne;
                while (*t == ' ' || *t == '\t') t++;
                if (ne == q || (*t != ',' && *t != '\n' && *t != '\r' && *t)) {
                    snprintf(ce->why, sizeof ce->why, "%s:%ld: column %s: not a number", path,
                             line, fig_cols[map[f]]);
                    rc = -1;
                    break;
                }
                ce->v[map[f]][r] = v;
                q = t;
            } else {
                while (*q && *q != ',' && *q != '\n') q++;
            }
            f++;
            if (*q == '\r' && q[1] == '\n') q++;
            if (*q != ',') break;
            q++;
        }
        if (rc) break;
        if (*q != '\n') {
            snprintf(ce->why, sizeof ce->why, *q ? "%s:%ld: unexpected character in a field"
                                                 : "%s:%ld: last line has no newline (truncated "
                                                   "file?)", path, line);
            rc = -1;
            break;
        }
        if (f != ncols) {
            snprintf(ce->why, sizeof ce->why, "%s:%ld: %d fields, the header has %d", path, line, f,
                     ncols);
            rc = -1;
            break;
        }
        r++;
        p = q + 1;
    }
    ce->nrows = r;
    return rc;
}

static void load_entry(cache *c, int ci)
{
    centry *ce = &c->ent[ci];
    char *path = rd_trajectory_path(c->run_dir, c->s->cases[ci].id);
    if (!path) {
        snprintf(ce->why, sizeof ce->why, "bad case name '%s'", c->s->cases[ci].id);
        return;
    }
    sl_err e = {0};
    size_t len = 0;
    char *text = rd_read_text(path, SL_TABLE_MAX_FILE, &len, &e);
    if (!text)
        fig_copy_str(ce->why, sizeof ce->why, e.msg);
    else if (parse_traj(path, text, len, ce) == 0)
        ce->usable = 1;
    if (!ce->usable)
        for (int g = 0; g < fig_ncols; g++) {
            free(ce->v[g]);
            ce->v[g] = NULL;
        }
    free(text);
    free(path);
}

/* Takes the next queued case and loads it; returns 0 when the queue is empty.
** Called with c->mu held; releases it while reading. */
static int take_one(cache *c)
{
    if (c->next >= c->nq) return 0;
    int ci = c->queue[c->next++];
    pthread_mutex_unlock(&c->mu);
    load_entry(c, ci);
    pthread_mutex_lock(&c->mu);
    c->ent[ci].done = 1;
    c->t_read = sl_wall_time() - c->t0;
    pthread_cond_broadcast(&c->cv);
    return 1;
}

void *fig_reader(void *arg)
{
    cache *c = arg;
    pthread_mutex_lock(&c->mu);
    while (take_one(c)) {
    }
    pthread_mutex_unlock(&c->mu);
    return NULL;
}

/* Blocks until case ci is loaded (or failed), reading queued files meanwhile. */
centry *fig_wait_entry(cache *c, int ci)
{
    centry *ce = &c->ent[ci];
    pthread_mutex_lock(&c->mu);
    while (!ce->done)
        if (!take_one(c)) pthread_cond_wait(&c->cv, &c->mu);
    pthread_mutex_unlock(&c->mu);
    return ce;
}

/* }========================================================================= */

