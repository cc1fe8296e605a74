/*
** cli_render.c -- the commands that draw: report, plot, animate, compare.
*/
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"
#include "compare.h"
#include "report.h"
#include "run.h"

static int outdir_ok(const char *dir)
{
    struct stat st;
    if (stat(dir, &st) == 0 && !S_ISDIR(st.st_mode)) {
        fprintf(stderr, "shiftlab: %s: output path exists and is not a directory\n", dir);
        return 0;
    }
    return 1;
}

int cli_report(cli_args *a)
{
    if (a->npos != 1) {
        fprintf(stderr, "shiftlab: report expects one SCENARIO (see shiftlab --help)\n");
        return SL_EXIT_INPUT;
    }
    sl_err e = {0};
    scenario *s = sc_load(a->pos[0], a->sets, a->nsets, &e);
    if (!s) {
        fprintf(stderr, "shiftlab: %s\n", e.msg);
        return SL_EXIT_INPUT;
    }
    const char *out = a->out ? a->out : "out/report";
    int code = SL_EXIT_OK, nfail = 0;
    char *tdir = report_templates_dir();
    run_case_result *res = NULL;
    if (!outdir_ok(out)) {
        code = SL_EXIT_INPUT;
        goto done;
    }
    if (report_limits(s, NULL, &nfail, &e) < 0) {
        fprintf(stderr, "shiftlab: %s\n", e.msg);
        code = SL_EXIT_INPUT;
        goto done;
    }
    /* a stale index.html must not survive a rerun that fails half-way */
    {
        char *ip = sl_aprintf("%s/index.html", out);
        remove(ip);
        free(ip);
    }
    res = calloc((size_t)s->ncases, sizeof *res);
    run_opts o = {out, a->jobs, a->quiet, a->cmdline};
    if (run_scenario(s, &o, res, &e) != 0) {
        fprintf(stderr, "shiftlab: %s\n", e.msg);
        code = e.code ? e.code : SL_EXIT_SOLVER;
        /* go on: the report shows the failed cases flagged */
    }
    report_in in = {0};
    in.s = s;
    in.res = res;
    in.outdir = out;
    in.cmdline = a->cmdline;
    in.templates = tdir;
    in.single_file = a->single_file;
    in.anim_note = "The animation was not rendered.";
    /* changed since the baseline */
    sl_buf bhtml = {0};
    int base_diff = 0;
    if (a->baseline) {
        cmp_opts co;
        cmp_opts_init(&co);
        char *dd = sl_aprintf("%s/baseline_diff", out);
        co.diff_dir = dd;
        co.quiet = 1;
        co.tols = a->tols;
        co.ntols = a->ntols;
        cmp_result cr;
        memset(&cr, 0, sizeof cr);
        sl_err ce = {0};
        if (cmp_run(a->baseline, out, &co, &cr, &ce) != 0) {
            fprintf(stderr, "shiftlab: --baseline: %s\n", ce.msg);
            free(dd);
            sl_buf_free(&bhtml);
            code = SL_EXIT_INPUT;
            goto done;
        }
        cmp_summary_html(&cr, "baseline_diff", &bhtml);
        base_diff = cr.ndiff > 0;
        cmp_result_free(&cr);
        free(dd);
        in.baseline_html = bhtml.data ? bhtml.data : "";
    }
    sl_err re = {0};
    if (report_write(&in, &re) != 0) {
        sl_buf_free(&bhtml);
        fprintf(stderr, "shiftlab: report: %s\n", re.msg);
        code = re.code ? re.code : SL_EXIT_INPUT;
        goto done;
    }
    sl_buf_free(&bhtml);
    if (base_diff && code == SL_EXIT_OK) {
        fprintf(stderr, "shiftlab: results differ from the baseline %s (see the report)\n",
                a->baseline);
        code = SL_EXIT_DIFF;
    }
    report_limits(s, res, &nfail, &e);
    if (nfail > 0 && code == SL_EXIT_OK) {
        fprintf(stderr, "shiftlab: %d limit check(s) failed (see the report)\n", nfail);
        code = SL_EXIT_DIFF;
    }
    if (!a->quiet) fprintf(stderr, "shiftlab: report written to %s/index.html\n", out);
done:
    free(res);
    free(tdir);
    sc_free(&s);
    return code;
}

int cli_plot(cli_args *a)
{
    fprintf(stderr, "shiftlab: plot: not built yet\n");
    return SL_EXIT_INPUT;
}

int cli_animate(cli_args *a)
{
    fprintf(stderr, "shiftlab: animate: not built yet\n");
    return SL_EXIT_INPUT;
}

int cli_compare(cli_args *a)
{
    return cli_compare_main(a->npos, a->pos, a->out, a->tols, a->ntols, a->quiet);
}
