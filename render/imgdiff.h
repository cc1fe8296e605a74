/*
** imgdiff.h -- image comparison for visual regression (`shiftlab compare`,
** golden tests): PNG load/save, pytest-mpl's RMS and a port of pixelmatch.
**
**   img_rms          sqrt(mean((a-b)^2)) over every channel value on 0..255, as
**                    matplotlib.testing.compare.compare_images (pytest-mpl)
**                    computes it: an image whose pixels are all opaque, or whose
**                    PNG had no RGBA alpha channel, is compared as RGB (3
**                    channels), otherwise as RGBA (4). Different sizes, or 3
**                    against 4 channels, are a mismatch, not a number.
**   img_pixelmatch   mapbox/pixelmatch index.js: YIQ distance
**                    0.5053 dY^2 + 0.299 dI^2 + 0.1957 dQ^2 after blending alpha
**                    with white; a pixel differs if it exceeds 35215 * t^2
**                    (default t = 0.1) and, unless include_aa, neither image
**                    shows it as anti-aliasing (3x3 neighbourhood test, both
**                    directions). Optional diff image: faded grey copy of a, red
**                    for differing pixels, yellow for anti-aliased ones.
**   img_compare_files  both, with the fast path "same bytes = identical"
**                    (no decoding) and a pass/fail verdict.
*/
#ifndef IMGDIFF_H
#define IMGDIFF_H

#include <stddef.h>

#include "util.h"

#define IMG_MAX_DIM 16384                 /* pixels per side */
#define IMG_MAX_PIXELS (1L << 26)         /* pixels per image (256 MiB of RGBA) */
#define IMG_MAX_FILE ((size_t)256 << 20)  /* bytes of a PNG file */
#define IMG_SIZE_MISMATCH (-1.0)          /* img_rms result for incomparable images */
#define IMG_DEFAULT_THRESHOLD 0.1         /* pixelmatch's default */
#define IMG_DEFAULT_RMS_TOL 2.0           /* pytest-mpl's default */

/* An 8-bit RGBA image, rows top to bottom, 4 bytes per pixel, not
** premultiplied. px is owned by the struct (free with img_free).
** rgb_only: 1 when the source file had no RGBA alpha channel (grey, RGB,
** palette, grey+alpha: Pillow turns those into RGB before pytest-mpl compares
** them), so img_rms ignores alpha; 0 (the default for images built in
** memory) lets alpha count when some pixel is not fully opaque. */
typedef struct img_rgba {
    int w, h;
    unsigned char *px;
    int rgb_only;
} img_rgba;

/* Allocates a w x h image of transparent black into *im (overwriting it
** without freeing). Returns 0, or -1 if the size is out of range. */
int img_init(img_rgba *im, int w, int h);

/* Frees im->px and zeroes *im. Accepts NULL; freeing twice is harmless. */
void img_free(img_rgba *im);

/* Decodes a PNG (any colour type and bit depth; 16-bit samples keep their high
** byte, gAMA and other colour chunks are ignored, as Pillow does) into *out.
** Returns 0, or -1 with e naming the file (SL_EXIT_INPUT): missing, not a PNG,
** corrupt or truncated, larger than IMG_MAX_DIM / IMG_MAX_PIXELS. *out is
** zeroed on failure. The _mem variant decodes n bytes; name is for messages. */
int img_load_png(const char *path, img_rgba *out, sl_err *e);
int img_load_png_mem(const void *data, size_t n, const char *name, img_rgba *out, sl_err *e);

/* Writes im as an 8-bit RGBA PNG, atomically (temporary name, then rename).
** Returns 0 or -1 with e set. */
int img_save_png(const char *path, const img_rgba *im, sl_err *e);

/* pytest-mpl RMS of a against b (see above), >= 0; IMG_SIZE_MISMATCH when the
** widths, heights or compared channel counts differ. */
double img_rms(const img_rgba *a, const img_rgba *b);

/* Number of compared channels img_rms uses for im: 3 or 4. */
int img_rms_channels(const img_rgba *im);

/* pixelmatch: number of differing pixels (>= 0), or -1 if the sizes differ.
** threshold is pixelmatch's t (0..1, smaller is stricter); include_aa counts
** anti-aliased pixels as differences too. If diff is not NULL it receives a
** new image (caller frees with img_free; any earlier content is overwritten,
** not freed). */
long img_pixelmatch(const img_rgba *a, const img_rgba *b, double threshold, int include_aa,
                    img_rgba *diff);

/* Options for img_compare_files; img_cmp_defaults fills pytest-mpl and
** pixelmatch defaults (rms_tol 2, threshold 0.1, max_pixels 0, include_aa 0). */
typedef struct img_cmp_opts {
    double rms_tol;    /* pass if rms <= rms_tol ... */
    long max_pixels;   /* ... or if at most this many pixels differ */
    double threshold;  /* pixelmatch t */
    int include_aa;
} img_cmp_opts;
void img_cmp_defaults(img_cmp_opts *o);

typedef struct img_cmp {
    int pass;          /* the verdict */
    int identical;     /* same bytes: nothing was decoded */
    int size_mismatch; /* sizes (or 3 vs 4 compared channels) differ: no rms/pixels */
    int w[2], h[2];    /* sizes of expected, actual (0 when identical) */
    int channels[2];   /* channels img_rms compared (3 or 4; 0 when identical) */
    double rms;        /* img_rms, or IMG_SIZE_MISMATCH */
    long pixels;       /* img_pixelmatch count, or -1 on size mismatch */
    int diff_written;  /* diff_path was written */
} img_cmp;

/* Compares PNG files expected and actual. o may be NULL (defaults). When the
** images are comparable but do not pass and diff_path is not NULL, writes the
** pixelmatch diff image there. Returns 0 when a verdict was reached (see
** r->pass; a size mismatch is a verdict: pass = 0), or -1 when a file is
** missing or not a valid PNG (e names it, code SL_EXIT_INPUT) or the diff
** image cannot be written. */
int img_compare_files(const char *expected, const char *actual, const img_cmp_opts *o,
                      const char *diff_path, img_cmp *r, sl_err *e);

#endif
