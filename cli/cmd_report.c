/*
** cmd_report.c -- `shiftlab report SCENARIO`: runs the scenario, then draws
** the figures, the animation and the baseline comparison into the run
** directory and writes index.html last (render/report.c adds the model
** views). Phases: prepare, run, figures and animation (the animation on a
** thread of its own beside the figures, the baseline comparison and the
** transmission pages: it is most of the report's time), write, verdict.
** Without --quiet the wall time of each phase is printed.
*/
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"
#include "rundir.h"
#include "anim_run.h"
#include "compare.h"
#include "figures.h"
#include "refresult.h"
#include "netrun.h"
#include "report.h"
#include "report_out.h"
#include "run.h"
#include "trans_report.h"
#include "trans_scene.h"
#include "study.h"
#include "study_fig.h"
#include "tmpl.h"

/* The output directory is usable, the [limits] keys are known, and no stale
** index.html survives a rerun that fails half-way. */
static int prepare(const cli_args *a, const scenario *s, const char *out)
{
    if (cli_check_outdir(out) != 0) return SL_EXIT_INPUT;
    if (a->baseline && sl_path_within(a->baseline, out)) {
        fprintf(stderr, "shiftlab: --baseline %s: the output directory %s is (or contains) the "
                "baseline; the report would overwrite what it compares against\n", a->baseline,
                out);
        return SL_EXIT_INPUT;
    }
    int nfail = 0;
    sl_err e = {0};
    if (report_limits(s, NULL, &nfail, &e) < 0) {
        fprintf(stderr, "shiftlab: %s\n", e.msg);
        return SL_EXIT_INPUT;
    }
    /* a bad [animation] key fails before the cases run, naming the scenario's
    ** own file and line (not the copy the animation step reads later) */
    if (!a->no_anim && anim_check_scenario(s, NULL, 0, &e) != 0) {
        fprintf(stderr, "shiftlab: %s\n", e.msg);
        return SL_EXIT_INPUT;
    }
    /* through the safe-path layer: a symlink or FIFO named index.html is
    ** refused, not removed */
    sl_out_root(out);
    char *ip = sl_aprintf("%s/index.html", out);
    int rrc = sl_remove_output(ip, &e);
    free(ip);
    if (rrc != 0) {
        fprintf(stderr, "shiftlab: %s\n", e.msg);
        return SL_EXIT_INPUT;
    }
    return SL_EXIT_OK;
}

/* Draws the [figure.*] sections into in->figs (the caller frees them). */
static int figures(const cli_args *a, const scenario *s, const char *out, report_in *in)
{
    fig_opts fo = {0};
    fo.dpi = a->dpi;
    fo.pdf = a->pdf;
    fo.quiet = a->quiet;
    fig_result fr;
    memset(&fr, 0, sizeof fr);
    sl_err e = {0};
    if (fig_render_all(out, s, &fo, &fr, &e) != 0) {
        fprintf(stderr, "shiftlab: %s\n", e.msg);
        fig_result_free(&fr);
        return sl_exit_code(&e);
    }
    if (!a->quiet)
        for (int i = 0; i < fr.nwarnings; i++)
            fprintf(stderr, "shiftlab: warning: %s\n", fr.warnings[i]);
    in->figs = report_figs(&fr);
    in->nfigs = fr.nfigs;
    fig_result_free(&fr);
    return SL_EXIT_OK;
}

/* Animates the baseline (or first ok) case. A machine that cannot draw it
** gives a report without it and a warning; bad input stops the report. */
static int animation(const cli_args *a, const scenario *s, int nok, const char *out,
                     report_in *in, char *note, size_t n)
{
    snprintf(note, n, "The animation was not rendered (--no-animation).");
    in->anim_note = note;
    if (a->no_anim) return SL_EXIT_OK;
    char *nl = netrun_netlist_path(s);
    if (nl) { /* the gear-set animation needs the built-in gearbox */
        snprintf(note, n, "No animation: the model is the netlist %s, and the animation draws "
                 "the built-in gear set.", nl);
        free(nl);
        return SL_EXIT_OK;
    }
    if (nok == 0) {
        snprintf(note, n, "No animation: every case failed.");
        return SL_EXIT_OK;
    }
    anim_run_opts ao = {0};
    ao.quiet = a->quiet;
    ao.size = a->size;
    static anim_stats st; /* in->anim_gif_choice and anim_size_note point into it */
    memset(&st, 0, sizeof st);
    sl_err e = {0};
    if (anim_from_run(out, NULL, &ao, &st, &e) == 0) {
        if (st.outputs & ANIM_OUT_WEBP) in->anim_webp = "animation/gearset.webp";
        if (st.outputs & ANIM_OUT_MP4) {
            in->anim_mp4 = "animation/gearset.mp4";
            in->anim_poster = "animation/poster.png";
        }
        if (st.outputs & ANIM_OUT_GIF) in->anim_gif = "animation/gearset.gif";
        in->anim_sheet = "animation/contact_sheet.png";
        in->anim_frames = st.frames;
        in->anim_time_scale = st.time_scale;
        in->anim_spin_scale = st.spin_scale;
        in->anim_width = st.width;
        in->anim_height = st.height;
        in->anim_mp4_mb = st.mp4_bytes / 1048576.0;
        in->anim_title_s = st.title_s;
        in->anim_chapters = st.chapters;
        in->anim_gif_choice = st.gif_choice;
        in->anim_size_note = st.size_note;
        return SL_EXIT_OK;
    }
    if (!sl_err_optional(&e)) {
        fprintf(stderr, "shiftlab: %s\n", e.msg);
        return sl_exit_code(&e);
    }
    snprintf(note, n, "The animation could not be rendered: %s", e.msg);
    if (!a->quiet) fprintf(stderr, "shiftlab: warning: %s\n", note);
    return SL_EXIT_OK;
}

/* The animation phase on its own thread (anim_from_run renders on the
** calling thread, which then owns the GL context). Fields of report_in it
** fills (anim_*) are its own; the figures fill others. */
typedef struct anim_job {
    const cli_args *a;
    const scenario *s;
    int nok;
    const char *out;
    report_in *in;
    char *note;
    size_t n;
    int code;
    double wall_s;
} anim_job;

static void *anim_thread(void *arg)
{
    anim_job *j = arg;
    double t0 = sl_wall_time();
    j->code = animation(j->a, j->s, j->nok, j->out, j->in, j->note, j->n);
    j->wall_s = sl_wall_time() - t0;
    return NULL;
}

/* A transmission: the schematic, the section's HTML into *html, and -- only
** when no video was rendered (--no-animation, no GL) -- a sheet of poses of
** every gearset (first successful case); with a video its contact sheet and
** poster show the same and the sheet is not drawn (a stale one is removed).
** Drawing failures are warnings: the tables still go into the report. */
static void transmission(const cli_args *a, const scenario *s, const run_case_result *res,
                         const char *out, int have_video, sl_buf *html)
{
    sl_err e = {0};
    const char *img = NULL;
    if (sl_mkdirs_in(out, "transmission", &e) == 0) {
        char *sp = sl_aprintf("%s/transmission/schematic.png", out);
        if (trrep_schematic(s->trans, sp, &e) == 0 && !a->single_file)
            img = "transmission/schematic.png";
        else if (e.msg[0] && !a->quiet)
            fprintf(stderr, "shiftlab: warning: %s\n", e.msg);
        free(sp);
        if (have_video) {
            char *pp = sl_aprintf("%s/transmission/poses.png", out);
            sl_err re = {0};
            sl_remove_output(pp, &re);
            free(pp);
        }
        for (int c = 0; c < s->ncases && !have_video; c++) {
            if (!res[c].ok) continue;
            char *tp = rd_trajectory_path(out, s->cases[c].id);
            char *pp = sl_aprintf("%s/transmission/poses.png", out);
            sl_err pe = {0};
            if (trscene_sheet(s->trans, tp, pp, &pe) != 0 && !a->quiet)
                fprintf(stderr, "shiftlab: warning: %s\n", pe.msg);
            free(tp);
            free(pp);
            break;
        }
    }
    trrep_html(s, res, out, img, html, &e);
    if (!html->data) sl_buf_put(html, "", 0);
}

/* --baseline DIR: compares it with this run into DIR/baseline_diff (kept in
** *cr for the JUnit report); --reference FILE or --baseline FILE (a
** regular file): compares a Modelica result with the run (*rr). Puts the
** summary into *html; *differs tells whether anything moved. */
static int baseline(const cli_args *a, const char *out, sl_buf *html, int *differs,
                    cmp_result *cr, ref_result *rr, report_in *in)
{
    *differs = 0;
    const char *refp = a->reference;
    struct stat st;
    if (!refp && a->baseline && stat(a->baseline, &st) == 0 && S_ISREG(st.st_mode))
        refp = a->baseline;
    sl_err e = {0};
    if (refp) {
        ref_opts ro = {a->maps, a->nmaps, a->tols, a->ntols, a->case_id};
        if (ref_compare(refp, out, &ro, rr, &e) != 0) {
            fprintf(stderr, "shiftlab: --reference: %s\n", e.msg);
            return SL_EXIT_INPUT;
        }
        if (!a->quiet) ref_print_summary(rr, stderr, 0);
        ref_summary_html(rr, html);
        *differs = rr->nfail > 0;
        in->reference = rr;
        return SL_EXIT_OK;
    }
    if (!a->baseline) return SL_EXIT_OK;
    cmp_opts co;
    cmp_opts_init(&co);
    char *dd = sl_aprintf("%s/baseline_diff", out);
    co.diff_dir = dd;
    co.quiet = 1;
    co.tols = a->tols;
    co.ntols = a->ntols;
    int code = SL_EXIT_OK;
    if (cmp_run(a->baseline, out, &co, cr, &e) != 0) {
        fprintf(stderr, "shiftlab: --baseline: %s\n", e.msg);
        code = SL_EXIT_INPUT;
    } else {
        cmp_summary_html(cr, "baseline_diff", html);
        if (!html->data) sl_buf_put(html, "", 0);
        *differs = cr->ndiff > 0;
        in->baseline = cr;
    }
    free(dd);
    return code;
}

/* The exit code of a report that was written: the run's, else 1 when the
** baseline differs or a limit failed. */
static int verdict(const cli_args *a, const scenario *s, const run_case_result *res, int code,
                   int base_diff)
{
    if (base_diff && code == SL_EXIT_OK) {
        fprintf(stderr, "shiftlab: results differ from the baseline %s (see the report)\n",
                a->reference ? a->reference : a->baseline);
        code = SL_EXIT_DIFF;
    }
    int nfail = 0;
    sl_err e = {0};
    report_limits(s, res, &nfail, &e);
    if (nfail > 0 && code == SL_EXIT_OK) {
        fprintf(stderr, "shiftlab: %d limit check(s) failed (see the report)\n", nfail);
        code = SL_EXIT_DIFF;
    }
    return code;
}

/* The study part of a report: runs the study's cases into DIR/study/, draws
** its figures and writes its Robustness section. Returns the study's exit
** code (0, 1 a limit failed, 3 cases failed) or 2 with a message. */
static int report_study(const scenario *s, study *st, const cli_args *a, const char *out,
                        report_fig figs[3], int *nfigs, sl_buf *html)
{
    study_opts o = {out, a->jobs, a->quiet, 0, 0, 0, a->cmdline};
    sl_err e = {0};
    int code = study_run(s, st, &o, &e);
    if (code == SL_EXIT_INPUT) {
        fprintf(stderr, "shiftlab: %s\n", e.msg);
        return code;
    }
    study_summary S;
    if (study_summary_load(out, &S, &e) != 0) {
        fprintf(stderr, "shiftlab: %s\n", e.msg);
        return SL_EXIT_INPUT;
    }
    int n = study_figures(out, &S, a->dpi, a->pdf, figs, &e);
    if (n < 0) {
        fprintf(stderr, "shiftlab: study figures: %s\n", e.msg);
        study_summary_free(&S);
        return SL_EXIT_INPUT;
    }
    *nfigs = n;
    study_report_html(s, &S, html);
    study_summary_free(&S);
    return code;
}

int cli_report(cli_args *a)
{
    if (cli_format_sets(a) != 0) return SL_EXIT_INPUT;
    sl_err e = {0};
    scenario *s = sc_load(a->pos[0], a->sets, a->nsets, &e);
    if (!s) {
        fprintf(stderr, "shiftlab: %s\n", e.msg);
        return SL_EXIT_INPUT;
    }
    const char *out = a->out ? a->out : "out/report";
    int code = prepare(a, s, out);
    study *st = NULL;
    if (code == SL_EXIT_OK && study_present(s) && !(st = study_load(s, &e))) {
        fprintf(stderr, "shiftlab: %s\n", e.msg);
        code = SL_EXIT_INPUT;
    }
    if (code != SL_EXIT_OK) {
        sc_free(&s);
        return code;
    }
    run_case_result *res = sl_calloc((size_t)s->ncases, sizeof *res);
    run_opts o = {out, a->jobs, a->quiet, a->cmdline, 1};
    double t_start = sl_wall_time(), cpu_start = sl_cpu_time();
    int run_code = run_scenario(s, &o, res, &e);
    double t_run = sl_wall_time(), cpu_run = sl_cpu_time();
    if (run_code != SL_EXIT_OK) /* go on: the report shows the failed cases flagged */
        fprintf(stderr, "shiftlab: %s\n", e.msg);
    int ran = 0, nok = 0; /* did the cases run (each has a status), or did the run stop first? */
    for (int i = 0; i < s->ncases; i++) {
        ran |= res[i].ok || res[i].code;
        nok += res[i].ok;
    }
    if (run_code != SL_EXIT_OK && !ran) {
        study_free(&st);
        free(res);
        sc_free(&s);
        return run_code;
    }
    report_fig sfigs[3];
    int nsfigs = 0;
    sl_buf rhtml = {0};
    if (st) { /* a study: its cases, figures and Robustness section */
        int sc = report_study(s, st, a, out, sfigs, &nsfigs, &rhtml);
        if (sc == SL_EXIT_INPUT) {
            sl_buf_free(&rhtml);
            study_free(&st);
            free(res);
            sc_free(&s);
            return sc;
        }
        if (run_code == SL_EXIT_OK) run_code = sc;
    }
    report_in in = {0};
    if (st) {
        in.robustness_html = rhtml.data ? rhtml.data : "";
        in.study_figs = sfigs;
        in.nstudy_figs = nsfigs;
    }
    in.s = s;
    in.res = res;
    in.outdir = out;
    in.cmdline = a->cmdline;
    char *tdir = tmpl_dir("report.html");
    in.templates = tdir;
    in.single_file = a->single_file;
    char note[1400];
    sl_buf bhtml = {0}, thtml = {0};
    int base_diff = 0;
    cmp_result cr;
    ref_result rr;
    memset(&cr, 0, sizeof cr);
    memset(&rr, 0, sizeof rr);
    /* the figures first: their workers are forked processes, and a process
    ** must not fork while another of its threads may hold a lock (malloc's,
    ** fontconfig's: the child would wait for it forever); then the
    ** animation on its own thread beside the baseline comparison */
    double t_fig0 = sl_wall_time();
    code = figures(a, s, out, &in);
    double t_fig = sl_wall_time() - t_fig0;
    anim_job aj = {a, s, nok, out, &in, note, sizeof note, SL_EXIT_OK, 0};
    pthread_t ath;
    int threaded = 0;
    if (code == SL_EXIT_OK) {
        threaded = pthread_create(&ath, NULL, anim_thread, &aj) == 0;
        if (!threaded) anim_thread(&aj);
    }
    if (code == SL_EXIT_OK) code = baseline(a, out, &bhtml, &base_diff, &cr, &rr, &in);
    in.baseline_html = bhtml.data;
    if (threaded) pthread_join(ath, NULL);
    if (code == SL_EXIT_OK) code = aj.code;
    /* after the animation: its pose sheet is drawn only when no video was */
    if (code == SL_EXIT_OK && s->trans) {
        transmission(a, s, res, out, in.anim_webp || in.anim_mp4, &thtml);
        in.trans_html = thtml.data;
    }
    double t_views = sl_wall_time(), cpu_views = sl_cpu_time();
    if (code == SL_EXIT_OK) {
        /* one content tree for index.html, report.png, report.pdf and JUnit */
        sl_err re = {0};
        tmpl_val *data = report_data(&in, &re);
        if (!data || report_render(&in, data, &re) != 0) {
            fprintf(stderr, "shiftlab: report: %s\n", re.msg);
            code = sl_exit_code(&re);
        } else {
            int study_fail = 0;
            code = report_outputs(a, &in, data, &study_fail);
            if (code == SL_EXIT_OK) code = verdict(a, s, res, run_code, base_diff);
            /* the study comparison is a verdict in the report and the JUnit
            ** file, not a declared limit: it does not change the exit code (a
            ** scenario with other gear data need not reproduce the study) */
            if (study_fail > 0 && !a->quiet)
                fprintf(stderr, "shiftlab: %d row(s) of the study comparison out of tolerance "
                                "(see the report)\n", study_fail);
            if (!a->quiet) {
                double t_end = sl_wall_time();
                double cpu_end = sl_cpu_time();
                fprintf(stderr, "shiftlab: report phases, wall (CPU): run %.2f s (%.2f), "
                        "figures %.2f s, then animation %.2f s beside the baseline: %.2f s "
                        "(%.2f), page and outputs %.2f s (%.2f); %.2f s in all (%.2f)\n", t_run - t_start,
                        cpu_run - cpu_start, t_fig, aj.wall_s, t_views - t_run,
                        cpu_views - cpu_run, t_end - t_views, cpu_end - cpu_views,
                        t_end - t_start, cpu_end - cpu_start);
                fprintf(stderr, "shiftlab: report written to %s/index.html\n", out);
            }
        }
        tmpl_free(&data);
    }
    cmp_result_free(&cr);
    ref_result_free(&rr);
    sl_buf_free(&bhtml);
    sl_buf_free(&thtml);
    sl_buf_free(&rhtml);
    study_free(&st);
    free((void *)in.figs);
    free(tdir);
    free(res);
    sc_free(&s);
    return code;
}
