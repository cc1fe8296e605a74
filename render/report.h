/*
** report.h -- the HTML design-review report: collects the run's results,
** the study comparison, the declared limits, figures, animation, gear data,
** state-space and solver summaries into templates/report.html, and writes
** DIR/index.html last (temporary name, rename), so a report that looks
** complete is complete.
*/
#ifndef SL_REPORT_H
#define SL_REPORT_H

#include "run.h"

typedef struct report_fig {
    char file[96];        /* relative to DIR, e.g. figures/fig08.png */
    char svg[96];         /* relative, may be empty */
    char title[256];
    char caption[1024];
    char name[72];
} report_fig;

typedef struct report_in {
    const scenario *s;
    const run_case_result *res;
    const char *outdir;
    const char *cmdline;
    const char *templates;        /* directory of report.html / report.css */
    const report_fig *figs;
    int nfigs;
    const char *anim_webp;        /* relative paths, NULL when absent */
    const char *anim_sheet;
    const char *anim_mp4;         /* H.264 video, shown with <video controls poster=...> */
    const char *anim_poster;      /* poster.png */
    const char *anim_gif;         /* offered as a download link */
    int anim_frames;              /* with anim_webp/anim_mp4: what templates/report.html describes */
    double anim_time_scale, anim_spin_scale;
    int anim_width, anim_height;  /* frame size */
    double anim_mp4_mb, anim_title_s;
    int anim_chapters;            /* MP4 chapter marks */
    const char *anim_gif_choice;  /* how the GIF met its cap, or NULL */
    const char *anim_size_note;   /* a rounded frame size, or NULL / "" */
    const char *anim_note;        /* without the animation: why it is absent */
    const char *baseline_html;    /* raw fragment of the baseline comparison, or NULL */
    const char *trans_html;       /* the transmission section (render/trans_report.c), or NULL */
    int single_file;
    const char *robustness_html;  /* the study's Robustness section (render/study_fig.c), or NULL */
    const report_fig *study_figs; /* its figures */
    int nstudy_figs;
    const struct ref_result *reference; /* report --reference: the Modelica comparison, or NULL */
    const struct cmp_result *baseline;  /* report --baseline DIR: the comparison, or NULL */
} report_in;

struct fig_result;
/* The report's view of the figures drawn (captions without Pango markup);
** fr->nfigs entries, the caller frees. */
report_fig *report_figs(const struct fig_result *fr);

/* Evaluates [limits] against every case: fills *n_fail; returns the number of
** checks, or -1 with e on an unknown limit key (file:line). A study scenario
** ([study]/[vary]) has probability limits instead (study.h): returns 0. */
int report_limits(const scenario *s, const run_case_result *res, int *n_fail, sl_err *e);

/* The report's content as the template data tree (everything index.html
** shows, without the stylesheet; it also writes the model views, see
** report_write): the HTML, PDF and PNG reports all lay out this one tree.
** NULL with e on failure; free with tmpl_free. */
typedef struct tmpl_val tmpl_val;
tmpl_val *report_data(const report_in *in, sl_err *e);

/* Sets (again) the animation's keys of report_data's tree from in->anim_*:
** `shiftlab report` builds the tree while its animation process still runs
** (report.png needs nothing of it) and adds the animation when it is done.
** 0 or -1 with e (single-file mode: a file that cannot be read). */
int report_anim_data(const report_in *in, tmpl_val *root, sl_err *e);

/* Renders root (report_data's tree, given the stylesheet) into
** DIR/index.html. Returns 0 or -1 with e. */
int report_render(const report_in *in, tmpl_val *root, sl_err *e);

/* Adds the report's verdicts to a JUnit report: the cases and declared
** limits (lim_junit), a "SCENARIO.study" suite with one testcase per row of
** the study comparison (a <failure> when ours is outside the row's
** tolerance, <skipped> for informational rows), and the baseline or Modelica
** comparison when there is one. data is report_data's tree. */
typedef struct junit junit;
void report_junit(const report_in *in, const tmpl_val *data, junit *j);

/* report_data + report_render: renders and writes DIR/index.html. For the
** built-in gearbox it also
** writes DIR/model/bondgraph.dot (and .svg where Graphviz is installed) and
** the modal table of the main case (sc_main_case). The prose around the
** numbers is in templates/report.html. Returns 0 or -1 with e. */
int report_write(const report_in *in, sl_err *e);

#endif
