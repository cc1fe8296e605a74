/*
** trans_anim.h -- the video animation of a transmission run: every gearset
** in 3D (trans_gl.h), member rotation integrated from the trajectory's
** member speeds, and the overlays of the study's animation for a sequence
** of shifts -- title, time, the commanded gear (or the shift in progress),
** the shafts with their colours and speeds, one tile per shift element
** (open / slipping / locked, with slip and torque), and an inset plot of one
** signal with the shifts marked and a cursor. Everything scales with the
** frame height (designed at 720 px). The frames go through anim.c's
** pipeline (anim_render_scene): WebP, MP4 with title card and one chapter
** per shift, GIF, poster.png, contact sheet.
**
** Inputs (from a run directory, see anim_run.h, which calls these):
**   the case's scenario.ini (its [transmission] description, through
**   sc_load and tr_parse) and trajectory.csv (trans_run.h columns:
**   time_s, gear, SHAFT_rad_s, GEARSET.MEMBER_rad_s, planet spins
**   GEARSET.planet|inner|outer|short|long_rad_s relative to the carrier,
**   ELEMENT.mode|slip_rad_s|torque_Nm).
*/
#ifndef SL_TRANS_ANIM_H
#define SL_TRANS_ANIM_H

#include "anim.h"
#include "util.h"

typedef struct tranim tranim;

/* Does the case scenario at case_ini describe a transmission? (1, 0; -1
** with e when the file cannot be read.) */
int tranim_is_transmission(const char *case_ini, sl_err *e);

/* Loads the description (case_ini) and the trajectory (traj). NULL with e
** (SL_EXIT_INPUT, naming file and column) on failure. */
tranim *tranim_load(const char *case_ini, const char *traj, sl_err *e);
void tranim_free(tranim **a);

/* Simulated time covered by the trajectory. */
void tranim_time_range(const tranim *a, double *t0, double *t1);

/* The column shown in the inset plot; NULL or "": the input shaft's speed.
** -1 with e naming the column (and the nearest existing one) when absent. */
int tranim_set_signal(tranim *a, const char *column, const char *where, sl_err *e);

/* Index of column nm in names[0..n-1], or -1 with e ("WHERE: animation.signal:
** no column NM in the trajectory", with the nearest name as a did-you-mean). */
int tranim_find_column(char *const *names, int n, const char *nm, const char *where, sl_err *e);

/* The automatic spin scale of the window (the fastest tooth of any wheel
** moves at most a quarter pitch per frame; 1, 2 or 5 x 10^k), as anim.c's. */
double tranim_auto_spin(const tranim *a, double start, double end, double fps,
                        double time_scale);

/* Renders the animation through anim_render_scene. o must have start <
** end, time_scale > 0 and spin_scale > 0 set; shift_ends[i] is the end
** (lock-up) of o->shifts[i] (for the "shift in progress" state). */
int tranim_render(tranim *a, const anim_opts *o, const double *shift_ends, anim_stats *st,
                  sl_err *e);

/* For tests: renders the 3D part alone at simulated time t (window start
** `start`, spin scale `spin`) into a w x h BGRA image px (the GL box of a
** frame of that size is all of it); *member_px gets the pixel of `member`
** (trgl_member_pixel) when not NULL. 0 or -1 with e. */
int tranim_render_scene_only(tranim *a, int w, int h, double start, double t, double spin,
                             unsigned char *px, int member, double member_px[2], sl_err *e);

/* The transmission's name ([transmission] name; may be ""). */
const char *tranim_name(const tranim *a);

/* The global member id of "GEARSET.member" or -1. */
int tranim_member(const tranim *a, const char *name);

/* The pixel rectangle {x, y, w, h} of element k's tile in a w x h frame,
** for tests (the middle of the tile shows the state colour). */
void tranim_tile_rect(const tranim *a, int k, int w, int h, double rect[4]);

#endif
