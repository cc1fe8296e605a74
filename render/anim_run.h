/*
** anim_run.h -- the gear-set animation of a finished simulation run
** (`shiftlab report` and `shiftlab animate DIR`).
**
** Inputs, all inside run_dir:
**   cases/CASE/trajectory.csv  time_s, sun_rad_s, carrier_rad_s (required);
**                              planet1_rad_s, planet2_rad_s (spins relative to
**                              the carrier), ring_rad_s, output_rad_s,
**                              clutch_slip_rad_s, clutch_torque_Nm (optional);
**   cases/CASE/scenario.ini    [gear] z_sun z_p1 z_p2 z_ring planets module_mm
**                              pressure_angle_deg face_width_mm x_sun x_p1 x_p2
**                              x_ring; [shift] start duration (default window);
**   cases/CASE/metrics.json    optional: "shifts" [{from, to, start_s, end_s |
**                              lockup_s | lockup_time_s | duration_s}] for
**                              multi-shift runs, else shift_start_s and
**                              lockup_time_s (one shift 1->2): chapters, the
**                              default window and the poster;
**   manifest.json              scenario_name, scenario_hash (title card);
**   scenario.ini               [report] title (title card) and an optional
**                              [animation] section:
**       start, end    window [s]           default first shift start - 2 s ..
**                                          last shift end + 2 s, clipped to the
**                                          trajectory (the whole trajectory
**                                          when there is no shift)
**       fps           video frames/s       default 30, in (0, 240]
**       time_scale    simulated s per video s, > 0; default: the window lasts
**                                          10 video s (300 frames at 30 fps)
**       spin_scale    shown angle / real angle, > 0; default automatic (the
**                                          fastest tooth moves <= 1/4 pitch per
**                                          frame), one value for the whole video
**                                          so rotation stays proportional to
**                                          the simulated speeds
**       size          WxH (or width, height; --size wins) default 1280x720,
**                                          64x36 .. 7680x4320; odd values are
**                                          rounded up to even, with a note
**       max_pixels    cap on W*H           default 3840*2160
**       max_frames    refuse longer videos default 2000, 1 .. 100000
**       video         webp, mp4, gif       default webp, mp4; none: no video
**                                          (PNG frames, contact sheet and
**                                          poster only)
**       frames        png | none           default none
**       title_s       MP4 title card [s]   default 1.5, 0 .. 10
**       poster_t      poster.png time [s]  default middle of the first shift
**       crf, preset, encoder               default 18, veryfast, libx264
**       gif_max_mb, gif_width, gif_fps     default 8, 640, 15
**       antialias     fxaa | msaa4 | none  default fxaa (README "Anti-aliasing")
**       msaa          1, 2 or 4            older form of antialias (1: none,
**                                          2 or 4: multisampling); not both
**   Unknown keys, duplicates and bad values fail with SL_EXIT_INPUT and
**   "FILE:LINE: animation.KEY: why"; so does mp4 without its encoder (the
**   message names the Debian package).
** Outputs under run_dir/animation (see anim.h): gearset.webp, gearset.mp4,
** gearset.gif as asked, poster.png, contact_sheet.png, frames/ with frames =
** png; stale frame_*.png and outputs not asked for this time are removed.
*/
#ifndef ANIM_RUN_H
#define ANIM_RUN_H

#include "anim.h"
#include "scenario.h"
#include "util.h"

typedef struct anim_run_opts {
    const char *outdir; /* NULL: run_dir/animation */
    int quiet;          /* no progress on stderr */
    int threads;        /* PNG worker threads; 0: online CPUs */
    int no_frames;      /* nonzero: skip the frame_NNNN.png files even with animation.frames = png */
    const char *size;   /* "WxH" (--size): overrides animation.size / width / height */
} anim_run_opts;

/* Renders the animation of case `case_id` of the run in run_dir. case_id NULL
** or "": "baseline" if that case exists, else the first case whose status is
** "ok" in run_dir/manifest.json. o may be NULL (defaults: all zero). st may be
** NULL. Returns ANIM_OK, or a negative ANIM_ERR_* with e filled (e->code
** SL_EXIT_INPUT for bad input files or [animation] keys). */
int anim_from_run(const char *run_dir, const char *case_id, const anim_run_opts *o,
                  anim_stats *st, sl_err *e);

/* Validates s's [animation] keys (types, ranges, the frame count of the
** default window against animation.max_frames, a transmission's
** animation.signal against the columns its run writes) as anim_from_run
** will, before any run (`shiftlab check`). note (may be NULL) gets the note
** anim_from_run prints for an odd animation.size ("" if none). 0 or -1 with
** e (file:line). */
int anim_check_scenario(const scenario *s, char *note, size_t nnote, sl_err *e);

/* Appends one line per [animation] key (section, key, default, unit,
** meaning; the layout of sc_doc) for `shiftlab check --keys`. */
void anim_doc(sl_buf *out);

#endif
