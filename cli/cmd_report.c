/*
** cmd_report.c -- `shiftlab report SCENARIO`: runs the scenario, then draws
** the figures, the animation and the baseline comparison into the run
** directory and writes index.html last (render/report.c adds the model
** views). Phases: prepare, run, then the animation in a process of its own
** (forked as soon as the cases are solved, while this process has one
** thread: it is most of the report's time) beside the figures, the baseline
** comparison, the page's data and report.png; then index.html and the other
** outputs, verdict. Without --quiet the wall and CPU time of each phase is
** printed.
*/
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "cli.h"
#include "rundir.h"
#include "anim_run.h"
#include "compare.h"
#include "figures.h"
#include "forkguard.h"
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

/* The report's frame size when neither --size nor the scenario's
** animation.size (or width/height) sets one. The page shows the video 640 CSS
** px wide (the contact sheet, four frames across, at its own width up to
** 960 px); `shiftlab animate` keeps its 1280x720 for slides. README
** (Animation and video, "In the report") says what this costs in picture. */
#define REPORT_ANIM_SIZE "640x360"

static const char *report_anim_size(const cli_args *a, const scenario *s)
{
    if (a->size) return a->size;
    static const char *keys[3] = {"size", "width", "height"};
    for (int i = 0; i < 3; i++)
        if (sc_get(s, "animation", keys[i], NULL)) return NULL; /* the scenario's own */
    return REPORT_ANIM_SIZE;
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
    ao.size = report_anim_size(a, s);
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

/* Will animation() render anything (else it only writes the note)? */
static int anim_renders(const cli_args *a, const scenario *s, int nok)
{
    if (a->no_anim || nok == 0) return 0;
    char *nl = netrun_netlist_path(s);
    free(nl);
    return nl == NULL;
}

/* The animation in a process of its own: forked right after the run, while
** this process has one thread (sl_fork checks it), so that it overlaps the
** figures (whose workers are forked too), the baseline comparison, the
** page's data and report.png. What it fills of report_in comes back through
** a pipe as anim_msg; the strings then live in the anim_proc. */
typedef struct anim_msg {
    int code;     /* animation()'s exit code */
    int outputs;  /* ANIM_MSG_* */
    int frames, width, height, chapters;
    double time_scale, spin_scale, mp4_mb, title_s, wall_s;
    char gif_choice[320], size_note[256], note[1400];
} anim_msg;

enum { ANIM_MSG_WEBP = 1, ANIM_MSG_MP4 = 2, ANIM_MSG_GIF = 4, ANIM_MSG_SHEET = 8 };

typedef struct anim_proc {
    pid_t pid;  /* > 0: the process runs; 0: done here (or nothing to render) */
    int fd;
    double t0, cpu_s; /* start (wall); the process's CPU (user + sys), once reaped */
    anim_msg m;
} anim_proc;

static void msg_from_in(anim_msg *m, const report_in *in)
{
    m->outputs = (in->anim_webp ? ANIM_MSG_WEBP : 0) | (in->anim_mp4 ? ANIM_MSG_MP4 : 0) |
                 (in->anim_gif ? ANIM_MSG_GIF : 0) | (in->anim_sheet ? ANIM_MSG_SHEET : 0);
    m->frames = in->anim_frames;
    m->width = in->anim_width;
    m->height = in->anim_height;
    m->chapters = in->anim_chapters;
    m->time_scale = in->anim_time_scale;
    m->spin_scale = in->anim_spin_scale;
    m->mp4_mb = in->anim_mp4_mb;
    m->title_s = in->anim_title_s;
    snprintf(m->gif_choice, sizeof m->gif_choice, "%s", in->anim_gif_choice ? in->anim_gif_choice : "");
    snprintf(m->size_note, sizeof m->size_note, "%s", in->anim_size_note ? in->anim_size_note : "");
}

static void in_from_msg(report_in *in, const anim_msg *m)
{
    in->anim_webp = m->outputs & ANIM_MSG_WEBP ? "animation/gearset.webp" : NULL;
    in->anim_mp4 = m->outputs & ANIM_MSG_MP4 ? "animation/gearset.mp4" : NULL;
    in->anim_poster = m->outputs & ANIM_MSG_MP4 ? "animation/poster.png" : NULL;
    in->anim_gif = m->outputs & ANIM_MSG_GIF ? "animation/gearset.gif" : NULL;
    in->anim_sheet = m->outputs & ANIM_MSG_SHEET ? "animation/contact_sheet.png" : NULL;
    in->anim_frames = m->frames;
    in->anim_width = m->width;
    in->anim_height = m->height;
    in->anim_chapters = m->chapters;
    in->anim_time_scale = m->time_scale;
    in->anim_spin_scale = m->spin_scale;
    in->anim_mp4_mb = m->mp4_mb;
    in->anim_title_s = m->title_s;
    in->anim_gif_choice = m->gif_choice[0] ? m->gif_choice : NULL;
    in->anim_size_note = m->size_note;
    in->anim_note = m->note;
}

/* Runs animation() here, into p->m. */
static void anim_here(const cli_args *a, const scenario *s, int nok, const char *out,
                      anim_proc *p)
{
    report_in tmp = {0};
    double t0 = sl_wall_time();
    p->m.code = animation(a, s, nok, out, &tmp, p->m.note, sizeof p->m.note);
    p->m.wall_s = sl_wall_time() - t0;
    msg_from_in(&p->m, &tmp);
}

static void anim_start(const cli_args *a, const scenario *s, int nok, const char *out,
                       anim_proc *p)
{
    memset(p, 0, sizeof *p);
    p->fd = -1;
    p->t0 = sl_wall_time();
    int pfd[2];
    pid_t parent = getpid();
    if (anim_renders(a, s, nok) && pipe2(pfd, O_CLOEXEC) == 0) {
        p->pid = sl_fork("report: animation process");
        if (p->pid == 0) {
            close(pfd[0]);
            /* a report killed (not by the terminal's signal to the whole
            ** group) takes its animation with it instead of leaving it to
            ** burn the CPU for a report nobody writes */
            prctl(PR_SET_PDEATHSIG, SIGTERM);
            if (getppid() != parent) _exit(1);
            anim_here(a, s, nok, out, p);
            const char *b = (const char *)&p->m;
            size_t left = sizeof p->m;
            while (left > 0) {
                ssize_t w = write(pfd[1], b, left);
                if (w < 0 && errno == EINTR) continue;
                if (w <= 0) _exit(1);
                b += w;
                left -= (size_t)w;
            }
            _exit(0); /* no atexit handlers, no stdio of the parent's flushed twice */
        }
        close(pfd[1]);
        if (p->pid > 0) {
            p->fd = pfd[0];
            return;
        }
        close(pfd[0]);
        p->pid = 0; /* no process: rendered here, after the run */
    }
    anim_here(a, s, nok, out, p);
}

/* Waits for the animation process and fills in from it. Returns its exit
** code; a process that died without its result fails the report (2). */
static int anim_finish(anim_proc *p, report_in *in)
{
    int code = p->m.code;
    if (p->pid > 0) {
        char *b = (char *)&p->m;
        size_t got = 0;
        while (got < sizeof p->m) {
            ssize_t r = read(p->fd, b + got, sizeof p->m - got);
            if (r < 0 && errno == EINTR) continue;
            if (r <= 0) break;
            got += (size_t)r;
        }
        close(p->fd);
        int st = 0;
        struct rusage ru;
        memset(&ru, 0, sizeof ru);
        pid_t w;
        do
            w = wait4(p->pid, &st, 0, &ru);
        while (w < 0 && errno == EINTR);
        p->cpu_s = (double)ru.ru_utime.tv_sec + 1e-6 * (double)ru.ru_utime.tv_usec +
                   (double)ru.ru_stime.tv_sec + 1e-6 * (double)ru.ru_stime.tv_usec;
        p->pid = 0;
        if (w < 0 || got != sizeof p->m || !WIFEXITED(st) || WEXITSTATUS(st) != 0) {
            if (w > 0 && WIFSIGNALED(st))
                fprintf(stderr, "shiftlab: the animation process was killed by signal %d (%s); "
                        "the report is not written\n", WTERMSIG(st), strsignal(WTERMSIG(st)));
            else
                fprintf(stderr, "shiftlab: the animation process ended without its result "
                        "(exit status %d); the report is not written\n",
                        w > 0 && WIFEXITED(st) ? WEXITSTATUS(st) : -1);
            memset(&p->m, 0, sizeof p->m);
            snprintf(p->m.note, sizeof p->m.note, "The animation process failed.");
            in_from_msg(in, &p->m);
            return SL_EXIT_INPUT;
        }
        code = p->m.code;
    }
    in_from_msg(in, &p->m);
    return code;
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
    /* the animation needs only the solved cases: its process starts now,
    ** while this one has a single thread (the run's threads are joined) */
    anim_proc ap;
    anim_start(a, s, nok, out, &ap);
    report_in in = {0};
    report_fig sfigs[3];
    int nsfigs = 0;
    sl_buf rhtml = {0};
    if (st) { /* a study: its cases, figures and Robustness section */
        int sc = report_study(s, st, a, out, sfigs, &nsfigs, &rhtml);
        if (sc == SL_EXIT_INPUT) {
            anim_finish(&ap, &in); /* no process left behind writing into DIR */
            sl_buf_free(&rhtml);
            study_free(&st);
            free(res);
            sc_free(&s);
            return sc;
        }
        if (run_code == SL_EXIT_OK) run_code = sc;
    }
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
    sl_buf bhtml = {0}, thtml = {0};
    int base_diff = 0;
    cmp_result cr;
    ref_result rr;
    memset(&cr, 0, sizeof cr);
    memset(&rr, 0, sizeof rr);
    /* beside the animation process: the figures (their workers are forked:
    ** this process still has one thread), the baseline comparison, and --
    ** unless a transmission's pages wait for the video -- the page's data
    ** and report.png, which show nothing of the animation */
    double t_fig0 = sl_wall_time();
    code = figures(a, s, out, &in);
    double t_fig = sl_wall_time() - t_fig0;
    if (code == SL_EXIT_OK) code = baseline(a, out, &bhtml, &base_diff, &cr, &rr, &in);
    in.baseline_html = bhtml.data;
    double t_base = sl_wall_time() - t_fig0 - t_fig;
    tmpl_val *data = NULL;
    int png_done = 0;
    sl_err re = {0};
    double t_early0 = sl_wall_time();
    if (code == SL_EXIT_OK && !s->trans && ap.pid > 0) {
        if (!(data = report_data(&in, &re))) {
            fprintf(stderr, "shiftlab: report: %s\n", re.msg);
            code = sl_exit_code(&re);
        } else {
            code = report_png_out(a, &in, data);
            png_done = code == SL_EXIT_OK;
        }
    }
    double t_wait0 = sl_wall_time();
    int acode = anim_finish(&ap, &in);
    double t_wait = sl_wall_time() - t_wait0, t_early = t_wait0 - t_early0;
    if (code == SL_EXIT_OK) code = acode;
    /* after the animation: its pose sheet is drawn only when no video was */
    if (code == SL_EXIT_OK && s->trans) {
        transmission(a, s, res, out, in.anim_webp || in.anim_mp4, &thtml);
        in.trans_html = thtml.data;
    }
    double t_views = sl_wall_time(), cpu_views = sl_cpu_time();
    if (code == SL_EXIT_OK) {
        /* one content tree for index.html, report.png, report.pdf and JUnit */
        if (data && report_anim_data(&in, data, &re) != 0) tmpl_free(&data);
        else if (!data) data = report_data(&in, &re);
        if (!data || report_render(&in, data, &re) != 0) {
            fprintf(stderr, "shiftlab: report: %s\n", re.msg);
            code = sl_exit_code(&re);
        } else {
            int study_fail = 0;
            code = report_outputs(a, &in, data, png_done, &study_fail);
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
                struct rusage ch;
                getrusage(RUSAGE_CHILDREN, &ch);
                double cpu_ch = (double)ch.ru_utime.tv_sec + 1e-6 * (double)ch.ru_utime.tv_usec +
                                (double)ch.ru_stime.tv_sec + 1e-6 * (double)ch.ru_stime.tv_usec;
                fprintf(stderr, "shiftlab: report phases, wall (CPU): run %.2f s (%.2f); from "
                        "there the animation process %.2f s (%.2f), beside it figures %.2f s, "
                        "baseline %.2f s, page data and report.png %.2f s, then waited %.2f s; "
                        "page and outputs %.2f s (%.2f); %.2f s in all (%.2f, %.2f of it in "
                        "child processes)\n",
                        t_run - t_start, cpu_run - cpu_start, ap.m.wall_s, ap.cpu_s, t_fig,
                        t_base, t_early, t_wait, t_end - t_views, cpu_end - cpu_views,
                        t_end - t_start, cpu_end - cpu_start + cpu_ch, cpu_ch);
                fprintf(stderr, "shiftlab: report written to %s/index.html\n", out);
            }
        }
    }
    if (code != SL_EXIT_OK && png_done) { /* no summary of a report that was not written */
        char *pp = sl_aprintf("%s/report.png", out);
        sl_err pe = {0};
        sl_remove_output(pp, &pe);
        free(pp);
    }
    tmpl_free(&data);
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
