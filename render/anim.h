/*
** anim.h -- animation of the gear set from simulated speeds: frames (PNG), an
** animated WebP and a contact sheet.
**
** Input is plain data: tooth data (anim_gears) and sampled speeds (anim_track).
** Member angles are integrated from the speeds with the trapezoid rule (exact
** for speeds varying linearly between samples) from the window start, and
** multiplied by the visual spin scale.
**
** TIME BASE (the definition used everywhere):
**   time_scale  = simulated seconds shown per second of video (0.4 means the
**                 video runs 2.5x slower than reality);
**   spin_scale  = displayed rotation angle / simulated rotation angle (real
**                 speeds, ~100 rev/s, would alias at video rates);
**   frame k (k = 0 .. N-1) shows simulated time t_k = start + k*time_scale/fps;
**   N = floor((end - start)*fps/time_scale + 1e-9) + 1, so the first frame is at
**   `start`, no frame is later than `end`, and the video lasts N/fps seconds.
** A member turning at w rad/s (simulated) therefore turns at
** w*spin_scale/time_scale rad per video second; both scales are printed on
** every frame.
**
** Outputs under opts.outdir: frames/frame_0000.png ... (when write_frames; RGB, zlib level
** png_level, filter NONE), gearset.webp (animated; lossy quality webp_quality, or lossless
** when webp_quality < 0, at webp_width pixels wide), contact_sheet.png (4x3
** thumbnails of evenly spaced frames), and as `outputs` asks gearset.mp4
** (H.264: a title card of title_s seconds, then frame k at title frames + k,
** one chapter per shift in the window), gearset.gif (palette from the frames,
** under gif_max_mb) and poster.png (the frame nearest poster_t). Every file is
** written under a temporary name and renamed into place.
**
** Threads: GL rendering runs on the calling thread (it owns the GL context);
** overlay + PNG encoding run on `threads` worker threads; WebP, MP4 and GIF
** each take the composed frames in frame order on a thread of their own, so
** encoding overlaps rendering. Pixels are deterministic for the same input
** on the same machine (see glr.h for the llvmpipe settings).
*/
#ifndef ANIM_H
#define ANIM_H

#include <stddef.h>

#include "util.h"

/* Return values; each error also fills the sl_err (util.h): ANIM_ERR_ARG and
** ANIM_ERR_IO with SL_EXIT_INPUT, ANIM_ERR_GL and ANIM_ERR_ENC (GL, encoder)
** with SL_ERR_UNAVAILABLE. */
enum { ANIM_OK = 0, ANIM_ERR_ARG = -1, ANIM_ERR_GL = -2, ANIM_ERR_IO = -3, ANIM_ERR_ENC = -4 };

/* Tooth data. alpha in radians, module and face width in metres. Zero
** profile shifts are the usual case (standard centre distances). */
typedef struct anim_gears {
    int zs, zp1, zp2, zr, nplanets;
    double module_m, alpha_rad, face_m;
    double x_s, x_p1, x_p2, x_r;
} anim_gears;

/* Sampled motion, n >= 2 samples at increasing times t [s]. Speeds in rad/s;
** planet1/planet2 are spins RELATIVE to the carrier. output is the output
** shaft speed (the ring in this gearbox), slip = ring - carrier [rad/s],
** clutch_torque [N m]. planet1, planet2, ring may be NULL: they are then taken
** from the rigid kinematics of sun and carrier. output, slip, clutch_torque
** may be NULL (output = ring, slip = ring - carrier, torque shown as 0). */
typedef struct anim_track {
    size_t n;
    const double *t, *sun, *planet1, *planet2, *carrier, *ring, *output, *slip,
        *clutch_torque;
} anim_track;

/* Outputs besides the contact sheet (anim_opts.outputs). */
enum { ANIM_OUT_WEBP = 1, ANIM_OUT_MP4 = 2, ANIM_OUT_GIF = 4 };

/* A gear shift shown in the video: an MP4 chapter "FROM->TO" starts at
** start_s (simulated time). from/to are gear names ("1", "2", "R" ...). */
typedef struct anim_shift {
    double start_s;
    char from[16], to[16];
} anim_shift;

typedef struct anim_opts {
    double start, end;   /* window [s]; start >= end means the whole track */
    double fps;          /* video frames per second (default 30) */
    double time_scale;   /* simulated s per video s; <= 0: the window lasts 10 video s */
    double spin_scale;   /* displayed/simulated angle; <= 0: automatic (the fastest
                            member moves at most 1/4 tooth pitch per frame, rounded
                            down to 1, 2 or 5 x 10^k) */
    int width, height;   /* frame size (default 1280 x 720) */
    int threads;         /* PNG worker threads (default: online CPUs, at least 1) */
    int quiet;           /* no progress on stderr */
    int png_level;       /* zlib level 0..9 (default 6; 2 encodes 2.2x faster for
                            18 % larger files) */
    int webp_quality;    /* 0..100 lossy (default 80); < 0: lossless */
    int webp_width;      /* WebP width in pixels (default 640; 0: frame width) */
    int rigid_pose;      /* nonzero: pose planets and ring from sun and carrier only */
    int write_frames;    /* nonzero (default): write frames/frame_NNNN.png */
    const char *outdir;  /* output directory (created) */
    /* presentation outputs (see video.h for the encoders) */
    int outputs;         /* ANIM_OUT_* mask (default WEBP | MP4) */
    int crf;             /* H.264 CRF (default 18) */
    const char *preset;  /* x264 preset (default "veryfast") */
    const char *encoder; /* libavcodec H.264 encoder (default "libx264") */
    double gif_max_mb;   /* GIF size cap in MiB (default 8) */
    int gif_width;       /* first-attempt GIF width (default 640) */
    double gif_fps;      /* first-attempt GIF rate (default 15) */
    double poster_t;     /* simulated time of poster.png; NAN (default): no poster */
    double title_s;      /* title card at the start of the MP4, video s (default 1.5; 0: none) */
    const char *title;   /* title card heading (default "shiftlab") */
    const char *subtitle;/* title card second line (the scenario hash), may be NULL */
    const anim_shift *shifts; /* chapter marks of the MP4 */
    int nshifts;
    int antialias;       /* ANIM_AA_* (default ANIM_AA_FXAA) */
    int msaa;            /* samples with ANIM_AA_MSAA: 2 or 4 (default 4) */
} anim_opts;

/* Anti-aliasing of the GL frames (anim_opts.antialias; README "Animation and
** video", "Anti-aliasing"): ANIM_AA_FXAA renders one sample per pixel and runs
** aa.h's edge-directed filter where the frame is composed (worker threads);
** ANIM_AA_MSAA is llvmpipe's multisampling (anim_opts.msaa samples);
** ANIM_AA_NONE neither. */
enum { ANIM_AA_FXAA = 0, ANIM_AA_MSAA = 1, ANIM_AA_NONE = 2 };
/* GL samples per pixel for o (1 unless ANIM_AA_MSAA). */
int anim_gl_samples(const anim_opts *o);
/* "fxaa", "msaa4", "msaa2" or "none". */
const char *anim_aa_name(const anim_opts *o);

typedef struct anim_stats {
    int frames;
    double time_scale, spin_scale;  /* the values used (after the automatic choice) */
    double wall_s;                  /* whole anim_render call */
    double render_s;                /* main thread: pose + draw + read-back */
    double png_s;                   /* sum over frames of overlay + PNG encoding */
    double webp_s;                  /* WebP thread busy time */
    size_t png_bytes, webp_bytes, sheet_bytes;
    double fps;                     /* frames / wall_s */
    double cpu_s;                   /* process CPU time during the call */
    double mp4_s;                   /* MP4 thread busy time (conversion + encoder calls) */
    double gif_s;                   /* GIF: downscaling while rendering + final encode */
    size_t mp4_bytes, gif_bytes, poster_bytes;
    int mp4_frames, title_frames, chapters;
    double title_s;                 /* title card length in video s */
    int gif_width, gif_height;
    double gif_fps;
    char gif_choice[320];           /* how the GIF got under its cap */
    int outputs;                    /* ANIM_OUT_* written */
    int width, height;              /* frame size used */
    char size_note[256];            /* set by anim_from_run when a size was rounded */
} anim_stats;

/* Fills o with the defaults above (window: whole track). */
void anim_opts_default(anim_opts *o);

/* The w x h region of src (4 bytes per pixel, src_w pixels per row) box-
** filtered by f into dst (w/f x h/f, dst_stride bytes per row): each byte the
** rounded mean (sum + f*f/2) / (f*f) of its f x f block. */
void anim_box_down(const unsigned char *src, int src_w, int w, int h, int f,
                   unsigned char *dst, size_t dst_stride);

/* N for a window, as defined above; 0 if the arguments are invalid. */
int anim_frame_count(double start, double end, double fps, double time_scale);

/* Gear state shown on the overlay. */
typedef enum anim_state { ANIM_LOW = 0, ANIM_SHIFTING = 1, ANIM_HIGH = 2 } anim_state;
/* Classifies one sample: HIGH when |slip| <= max(0.5, 0.002 |sun|) rad/s; LOW
** when the carrier is (nearly) held, |carrier| <= 0.01 |sun| + 0.1 rad/s, and
** the clutch carries less than `torque_eps`; SHIFTING otherwise. */
anim_state anim_classify(double sun, double carrier, double slip, double clutch_torque,
                         double torque_eps);
const char *anim_state_name(anim_state s);

/* Index i with t[i] <= x < t[i+1] of the n >= 2 increasing times t (clamped
** to the first and last interval). */
size_t anim_find_seg(const double *t, size_t n, double x);

/* The linear interpolant of v (NULL: 0) over t at x, held at the ends. */
double anim_interp(const double *t, const double *v, size_t n, double x);

/* Member angles at simulated time t for a window starting at `start`:
** spin_scale * integral(start..t) of each speed (trapezoid; linear between
** samples; clamped to the track's time range). Output order: sun, carrier, ring,
** planet1 (relative), planet2 (relative). With rigid != 0, planets and ring come
** from sun and carrier by the tooth ratios. Returns 0 or -1 (bad track). */
int anim_angles_at(const anim_gears *g, const anim_track *tr, double start, double t,
                   double spin_scale, int rigid, double out[5]);

/* Renders the animation (see the header comment). st may be NULL. Returns
** ANIM_OK or a negative ANIM_ERR_* with e filled; on error no partial
** gearset.webp or contact sheet is left behind (frames already written stay). */
int anim_render(const anim_gears *g, const anim_track *tr, const anim_opts *o, anim_stats *st,
                sl_err *e);

/* A scene drawn by the caller instead of the study's gear set (the
** transmission animation, render/trans_anim.c), through the same pipeline:
** threads, overlay compositing, WebP, MP4 (title card, chapters), GIF,
** poster.png and the contact sheet.
**   box      the part {x, y, w, h} of the o->width x o->height frame that
**            `render` fills; the rest is the background
**            (SCENE_BG_R/G/B) with the overlay;
**   render   called on the calling thread of anim_render_scene (so a GL
**            context the caller made current stays valid), in frame order,
**            for simulated time t: writes box[2] x box[3] BGRA pixels,
**            top-down, into px. Returns ANIM_OK or an ANIM_ERR_* with e;
**   overlay  draws the overlay layers (ANIM_LAYER_* mask) of time t onto
**            cr, a Cairo context on the whole frame in pixels; called once
**            with ANIM_LAYER_STATIC for the base frame and then for every
**            frame with ANIM_LAYER_DYNAMIC from several worker threads at
**            once (it must only read ctx).
** Every frame starts as a copy of the base frame, so the dynamic layer may
** draw anywhere. */
enum { ANIM_LAYER_STATIC = 1, ANIM_LAYER_DYNAMIC = 2 };
struct _cairo;
typedef struct anim_scene {
    void *ctx;
    int box[4];
    int (*render)(void *ctx, double t, unsigned char *px, sl_err *e);
    void (*overlay)(void *ctx, struct _cairo *cr, double t, int layers);
} anim_scene;

/* Renders the frames of sc over o->start .. o->end (required, start < end)
** at o->time_scale (required, > 0); o->spin_scale (> 0) is only reported
** (title card, MP4 comment, st). Outputs, threads and error behaviour as
** anim_render. */
int anim_render_scene(const anim_scene *sc, const anim_opts *o, anim_stats *st, sl_err *e);

/* Benchmark: runs anim_render with o, then renders the same frames again and
** times libpng alone encoding them on one thread with the same settings.
** *png_only_s gets that time. Prints a summary to stderr unless o->quiet. */
int anim_bench(const anim_gears *g, const anim_track *tr, const anim_opts *o, anim_stats *st,
               double *png_only_s, sl_err *e);

/* Synthetic prescribed motion for tests and benchmarks: sun at 628 rad/s; low
** gear (carrier held, ring = output = 314) until t_shift, then the ring speed
** rises linearly to 628 over shift_dur (carrier = 2 ring - sun, slip = sun -
** ring), high gear after. Clutch torque 150 N m while slipping, 100 N m locked.
** Planet speeds follow 54/21/19/108 kinematics. Arrays are owned by the
** anim_synth; free with anim_synth_free. */
typedef struct anim_synth {
    anim_track track;
    double *buf;
} anim_synth;
void anim_synth_upshift(anim_synth *s, const anim_gears *g, double t_end, double dt,
                        double t_shift, double shift_dur);
void anim_synth_free(anim_synth *s);

/* The reference gear data: 54/21/19/108, three pairs, m = 2 mm, 20 degrees,
** 30 mm face width, no profile shift. */
void anim_gears_default(anim_gears *g);

#endif
