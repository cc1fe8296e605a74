/*
** cmd_views.c -- `shiftlab plot DIR` and `shiftlab animate DIR`: redraw the
** figures or the animation of an existing run directory.
*/
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "rundir.h"
#include "scenario.h"
#include "anim_run.h"
#include "figures.h"
#include "report.h"

int cli_plot(cli_args *a)
{
    fig_opts fo = {0};
    fo.dpi = a->dpi;
    fo.pdf = a->pdf;
    fo.quiet = a->quiet;
    sl_err e = {0};
    if (fig_plot_dir(a->pos[0], &fo, &e) != 0) {
        fprintf(stderr, "shiftlab: %s\n", e.msg);
        return sl_exit_code(&e);
    }
    return SL_EXIT_OK;
}

int cli_animate(cli_args *a)
{
    anim_run_opts ao = {0};
    ao.quiet = a->quiet;
    ao.size = a->size;
    anim_stats st;
    memset(&st, 0, sizeof st);
    sl_err e = {0};
    if (anim_from_run(a->pos[0], a->case_id, &ao, &st, &e) != 0) {
        fprintf(stderr, "shiftlab: %s\n", e.msg);
        return sl_exit_code(&e);
    }
    if (!a->quiet) {
        fprintf(stderr, "shiftlab: %d frames at %.1f frames/s into %s/animation (CPU %.1f ms "
                "per frame, %.1f ms of it rendering on the GL thread)\n", st.frames, st.fps,
                a->pos[0], st.frames ? 1e3 * st.cpu_s / st.frames : 0.0,
                st.frames ? 1e3 * st.render_s / st.frames : 0.0);
        if (st.outputs & ANIM_OUT_MP4)
            fprintf(stderr, "shiftlab: gearset.mp4: %dx%d, %d frames (%d of title card), %d "
                    "chapter(s), %.2f MB\n", st.width, st.height, st.mp4_frames,
                    st.title_frames, st.chapters, st.mp4_bytes / 1048576.0);
        if (st.outputs & ANIM_OUT_GIF)
            fprintf(stderr, "shiftlab: gearset.gif: %s\n", st.gif_choice);
    }
    return SL_EXIT_OK;
}

/* {============ validation for `check` and `run` (in the module) ============ */

/* What `report` will validate before drawing: [limits] keys, every
** [figure.*] (cases, signals, markup) and [animation]. 0 or -1 with e. */
int cli_check_draw(const scenario *s, sl_err *e)
{
    int nfail = 0, nfigs = 0;
    if (report_limits(s, NULL, &nfail, e) < 0) return -1;
    if (fig_check(s, &nfigs, e) != 0) return -1;
    char note[300];
    if (anim_check_scenario(s, note, sizeof note, e) != 0) return -1;
    if (note[0]) fprintf(stderr, "shiftlab: note: %s\n", note);
    return 0;
}


/* }========================================================================= */
