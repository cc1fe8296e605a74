/*
** video.h -- MP4 (H.264) and GIF encoding of rendered BGRA frames, in-process.
**
** Every libavcodec / libavformat / libswscale / libavfilter call of the
** project lives in video.c, behind this interface of plain data, so the
** library set can be loaded lazily with the rest of the render stack.
**
** MP4: H.264 through libavcodec's `encoder` (default libx264), yuv420p
** (BT.709, limited range, converted by libswscale), constant frame rate (time
** base 1/fps, one packet duration per frame), a keyframe every 2 s so players
** seek fast, `+faststart` (the moov atom is moved before mdat when the file is
** closed, so it streams), optional chapters (Nero `chpl` plus the QuickTime
** chapter track that libavformat writes for MP4). The file is written under a
** temporary name beside the target and renamed on video_mp4_close.
**
** GIF: frames are decimated to the GIF rate and downscaled (libswscale, area
** filter) as they arrive and kept in memory; on video_gif_close libavfilter's
** palettegen (one 256-colour palette from all kept frames, stats_mode=full)
** and paletteuse (Bayer dither, scale 3, only changed rectangles) turn them
** into PAL8 frames for libavcodec's GIF encoder. When the result is larger than
** max_bytes the encode is repeated with half the frame rate (while it stays at
** least 5 frames/s: motion stays readable), then with the size scaled by
** sqrt(cap/bytes) * 0.9, at most 8 attempts; the result says which.
*/
#ifndef SL_VIDEO_H
#define SL_VIDEO_H

#include <stddef.h>

#include "util.h"

enum { VIDEO_OK = 0, VIDEO_ERR_ARG = -1, VIDEO_ERR_ENC = -2, VIDEO_ERR_IO = -3,
       VIDEO_ERR_CAP = -4 };

#define VIDEO_DEFAULT_ENCODER "libx264"
#define VIDEO_DEFAULT_CRF 18
#define VIDEO_DEFAULT_PRESET "veryfast"

typedef struct video_chapter {
    double start_s;   /* chapter start in video seconds; a chapter ends where the next starts */
    char title[64];   /* UTF-8, e.g. "1\u21922" */
} video_chapter;

typedef struct video_mp4_opts {
    int width, height;          /* even, >= 16 */
    double fps;                 /* (0, 240] */
    int crf;                    /* 0..51, x264 constant-quality factor */
    const char *preset;         /* x264 preset name (ultrafast .. veryslow) */
    const char *encoder;        /* libavcodec encoder name; NULL: libx264 */
    const video_chapter *chapters;
    int nchapters;
    double duration_s;          /* video length, the end of the last chapter */
    const char *title;          /* metadata; may be NULL */
    const char *comment;        /* metadata; may be NULL */
    int threads;                /* encoder threads; 0: libavcodec's choice */
} video_mp4_opts;

typedef struct video_mp4 video_mp4;

/* Checks that libavcodec has the H.264 encoder `encoder` (NULL: libx264).
** Returns 0, or -1 with e (code SL_EXIT_INPUT) naming the Debian package. */
int video_encoder_check(const char *encoder, sl_err *e);

/* The libav* versions linked, e.g. "libavcodec 59.37.100, libavformat 59.27.100". */
const char *video_versions(void);

/* Opens path.tmp.PID for writing and writes the header. Returns NULL with e
** filled on bad options, a missing encoder (SL_EXIT_INPUT) or I/O failure. */
video_mp4 *video_mp4_open(const char *path, const video_mp4_opts *o, sl_err *e);

/* Encodes one w x h BGRA frame (Cairo ARGB32 on little-endian, alpha ignored),
** rows `stride` bytes apart; frames get consecutive timestamps. Returns
** VIDEO_OK or a negative VIDEO_ERR_* with e. */
int video_mp4_add(video_mp4 *v, const unsigned char *bgra, size_t stride, sl_err *e);
/* Encodes the frame last given to video_mp4_add once more (a still: the
** title card), without converting it again. VIDEO_ERR_ARG before any frame. */
int video_mp4_repeat(video_mp4 *v, sl_err *e);

/* Flushes the encoder, writes the trailer (faststart), renames the file into
** place and frees *v (set to NULL). *bytes (may be NULL) gets the file size.
** On failure the temporary is removed. */
int video_mp4_close(video_mp4 **v, size_t *bytes, sl_err *e);

/* Frees *v and removes the temporary; accepts NULL. */
void video_mp4_abort(video_mp4 **v);

typedef struct video_gif_opts {
    int src_w, src_h;       /* size of the frames given to video_gif_add */
    double src_fps;         /* their rate */
    int width;              /* first-attempt GIF width (height keeps the aspect); 0: 640 */
    double fps;             /* first-attempt GIF rate, <= src_fps; 0: 15 */
    size_t max_bytes;       /* size cap of the GIF file */
    size_t max_store_bytes; /* memory for kept frames; 0: 256 MiB (the first-attempt
                               size or rate is lowered up front to fit) */
} video_gif_opts;

typedef struct video_gif_result {
    int width, height;      /* of the written GIF */
    double fps;
    int frames;
    size_t bytes;
    int attempts;
    char choice[320];       /* what was lowered and why, for the log and the report */
} video_gif_result;

typedef struct video_gif video_gif;

video_gif *video_gif_open(const video_gif_opts *o, sl_err *e);
/* Offers every source frame in order; keeps the ones on the GIF rate. */
int video_gif_add(video_gif *g, const unsigned char *bgra, size_t stride, sl_err *e);
/* Encodes (repeating with lower rate or size while over the cap), writes path
** atomically, fills r and frees *g. VIDEO_ERR_CAP (SL_EXIT_INPUT) when even the
** smallest attempt is over max_bytes; nothing is written then. */
int video_gif_close(video_gif **g, const char *path, video_gif_result *r, sl_err *e);
void video_gif_abort(video_gif **g);

#endif
