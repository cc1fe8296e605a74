/*
** report_out.c -- JUnit, PNG and PDF outputs of the report (report_out.h).
*/
#include "report_out.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "junit.h"
#include "limitcheck.h"
#include "report_pdf.h"
#include "report_png.h"
#include "tmpl.h"

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void study_counts(const tmpl_val *data, int *n, int *fail, int *info)
{
    const tmpl_val *st = tmpl_get(data, "study");
    *n = (int)tmpl_len(st);
    *fail = *info = 0;
    for (size_t i = 0; i < tmpl_len(st); i++) {
        const tmpl_val *r = tmpl_at(st, i);
        if (tmpl_truthy(r, "info")) (*info)++;
        else if (!tmpl_truthy(r, "pass")) (*fail)++;
    }
}

int report_png_out(const cli_args *a, const report_in *in, const tmpl_val *data)
{
    sl_err e = {0};
    int code = 0;
    rpng_opts po = {0};
    po.page = a->page ? a->page : "a4";
    double t0 = now_s();
    if (rpng_write(in, data, &po, &e) != 0) {
        fprintf(stderr, "shiftlab: report.png: %s\n", e.msg);
        code = e.code ? e.code : SL_EXIT_INPUT;
    } else if (!a->quiet) {
        fprintf(stderr, "shiftlab: report.png: %s page, %.2f s\n", po.page, now_s() - t0);
    }
    return code;
}

int report_outputs(const cli_args *a, const report_in *in, const tmpl_val *data, int png_done,
                   int *study_fail)
{
    sl_err e = {0};
    *study_fail = 0;
    int code = 0, n, f, inf;
    study_counts(data, &n, &f, &inf);
    *study_fail = f;
    if (!a->quiet) {
        lim_check *L = NULL;
        int nl = 0;
        lim_eval(in->s, in->res, &L, &nl, &e);
        fputs("shiftlab: ", stderr);
        lim_print_summary(stderr, in->s, in->res, L, nl);
        free(L);
        fprintf(stderr, "shiftlab: study: %d rows, %d failed, %d informational\n", n, f, inf);
    }
    if (a->junit) {
        junit *j = junit_new("shiftlab report");
        report_junit(in, data, j);
        if (junit_write(j, a->junit, &e) != 0) {
            fprintf(stderr, "shiftlab: --junit: %s\n", e.msg);
            code = SL_EXIT_INPUT;
        }
        junit_free(&j);
    }
    if (code == 0 && !png_done) code = report_png_out(a, in, data);
    if (code == 0 && a->pdf) {
        double t0 = now_s();
        if (rpdf_write(in, data, &e) != 0) {
            fprintf(stderr, "shiftlab: report.pdf: %s\n", e.msg);
            code = e.code ? e.code : SL_EXIT_INPUT;
        } else if (!a->quiet) {
            fprintf(stderr, "shiftlab: report.pdf: %d pages, %.2f s\n", rpdf_pages(),
                    now_s() - t0);
        }
    }
    return code;
}
