/*
** bench_core.c -- times the simulation core in-process: the baseline case and
** the whole paper campaign, solve only (no files), CPU and wall time, median
** of N runs. Prints one JSON object on stdout.
**
**   bench_core BASELINE.ini PAPER.ini|- [N]     (-: the baseline case only)
**   bench_core BASELINE.ini build [N]          the model build alone (as run_one
**                                              does it): the process's first, then
**                                              the median of N more
**   bench_core BASELINE.ini rows [N]           the exported C program's work
**                                              (run_case_rows: integration and
**                                              output rows, no metrics or ledger)
*/
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <pthread.h>
#include <sys/resource.h>

#include "gb_desc.h"
#include "run.h"

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

static int solve_all(const scenario *s, int only_first)
{
    for (int i = 0; i < (only_first ? 1 : s->ncases); i++) {
        run_metrics m;
        sl_err e = {0};
        if (run_case_mem(&s->cases[i], &m, NULL, NULL, &e) != 0) {
            fprintf(stderr, "bench: %s\n", e.msg);
            return -1;
        }
    }
    return 0;
}

typedef struct half {
    const scenario *s;
    int from, step, rc;
} half;

static void *solve_half(void *arg)
{
    half *h = arg;
    for (int i = h->from; i < h->s->ncases; i += h->step) {
        run_metrics m;
        sl_err e = {0};
        if (run_case_mem(&h->s->cases[i], &m, NULL, NULL, &e) != 0) h->rc = -1;
    }
    return NULL;
}

/* The campaign on two threads (cases interleaved), wall seconds. */
static double campaign_2threads(const scenario *s)
{
    double w0 = sl_wall_time();
    half h[2] = {{s, 0, 2, 0}, {s, 1, 2, 0}};
    pthread_t t;
    pthread_create(&t, NULL, solve_half, &h[1]);
    solve_half(&h[0]);
    pthread_join(t, NULL);
    return sl_wall_time() - w0;
}

static long minflt(void)
{
    struct rusage u;
    getrusage(RUSAGE_SELF, &u);
    return u.ru_minflt;
}

/* One model build and free of case c, as run_one does them; CPU seconds. */
static double build_once(const sc_case *c)
{
    sl_err e = {0};
    double c0 = sl_cpu_time();
    gb_model *M = sl_calloc_pages(sizeof *M);
    if (gb_model_build(&c->P.gb, M, &e) != 0) {
        fprintf(stderr, "bench: %s\n", e.msg);
        exit(3);
    }
    gb_model_free(M);
    sl_free_pages(M, sizeof *M);
    return sl_cpu_time() - c0;
}

static int bench_build(const scenario *s, int reps)
{
    double v[64];
    long f0 = minflt();
    double first = build_once(&s->cases[0]);
    long f1 = minflt();
    for (int r = 0; r < reps; r++) v[r] = build_once(&s->cases[0]);
    printf("{\"build_cpu_ms_first\": %.4f, \"build_minflt_first\": %ld, \"build_cpu_ms\": %.4f, "
           "\"runs\": %d}\n", 1e3 * first, f1 - f0, 1e3 * median(v, reps), reps);
    return 0;
}

/* Sums every column of every row, as the exported C program's --no-output
** does, so the rows are computed and checked against its "check". */
typedef struct rowsum {
    double check;
    long rows;
} rowsum;

static void sum_row(void *ctx, const double *row)
{
    rowsum *r = ctx;
    double c = r->check; /* a local sum, as the C program's put_row */
    for (int i = 0; i < GB_NCOLS; i++) c += row[i];
    r->check = c;
    r->rows++;
}

static int bench_rows(const scenario *s, int reps)
{
    double v[64];
    long flt = 0;
    rowsum r = {0, 0};
    for (int k = 0; k < reps; k++) {
        sl_err e = {0};
        sim_stats st;
        r = (rowsum){0, 0};
        long f0 = minflt();
        double c0 = sl_cpu_time();
        if (run_case_rows(&s->cases[0], sum_row, &r, &st, &e) != 0) {
            fprintf(stderr, "bench: %s\n", e.msg);
            return 3;
        }
        v[k] = sl_cpu_time() - c0;
        if (k == 0) flt = minflt() - f0;
    }
    printf("{\"rows_cpu_ms\": %.3f, \"rows_minflt_first\": %ld, \"rows\": %ld, "
           "\"check\": %.17g, \"runs\": %d}\n", 1e3 * median(v, reps), flt, r.rows, r.check, reps);
    return 0;
}

int main(int argc, char **argv)
{
    const char *base = argc > 1 ? argv[1] : "scenarios/baseline.ini";
    const char *paper = argc > 2 ? argv[2] : "scenarios/paper.ini";
    int reps = argc > 3 ? atoi(argv[3]) : 7;
    sl_err e = {0};
    /* PAPER "-": the baseline case only (bench/bench_peers.py, per round) */
    int base_only = strcmp(paper, "-") == 0;
    if (reps > 64) reps = 64;
    if (reps < 1) reps = 1;
    if (strcmp(paper, "build") == 0 || strcmp(paper, "rows") == 0) {
        scenario *b = sc_load(base, NULL, 0, &e);
        if (!b) {
            fprintf(stderr, "bench: %s\n", e.msg);
            return 2;
        }
        int rc = paper[0] == 'b' ? bench_build(b, reps) : bench_rows(b, reps);
        sc_free(&b);
        return rc;
    }
    scenario *sb = sc_load(base, NULL, 0, &e), *sp = base_only ? sb : sc_load(paper, NULL, 0, &e);
    if (!sb || !sp) {
        fprintf(stderr, "bench: %s\n", e.msg);
        return 2;
    }
    double bc[64], bw[64], pc[64], pw[64], p2[64];
    long flt_first = 0;
    for (int r = 0; r < reps; r++) {
        long f0 = minflt();
        double c0 = sl_cpu_time(), w0 = sl_wall_time();
        if (solve_all(sb, 1)) return 3;
        if (r == 0) flt_first = minflt() - f0;
        bc[r] = sl_cpu_time() - c0;
        bw[r] = sl_wall_time() - w0;
        if (base_only) {
            pc[r] = pw[r] = p2[r] = 0;
            continue;
        }
        c0 = sl_cpu_time();
        w0 = sl_wall_time();
        if (solve_all(sp, 0)) return 3;
        pc[r] = sl_cpu_time() - c0;
        pw[r] = sl_wall_time() - w0;
        p2[r] = campaign_2threads(sp);
    }
    printf("{\"baseline_cpu_ms\": %.3f, \"baseline_wall_ms\": %.3f, \"baseline_minflt_first\": %ld, "
           "\"campaign_cases\": %d, "
           "\"campaign_cpu_s\": %.4f, \"campaign_wall_s\": %.4f, "
           "\"campaign_wall_s_2threads\": %.4f, \"runs\": %d}\n",
           1e3 * median(bc, reps), 1e3 * median(bw, reps), flt_first, sp->ncases, median(pc, reps),
           median(pw, reps), median(p2, reps), reps);
    if (!base_only) sc_free(&sp);
    sc_free(&sb);
    return 0;
}
