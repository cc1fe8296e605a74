/*
** imgdiff.c -- PNG I/O (libpng) and the two image metrics of the visual
** regression checks: pytest-mpl's RMS and a faithful port of mapbox/pixelmatch
** (index.js, white-background variant). See imgdiff.h for the contracts.
**
** libpng reports errors with longjmp; each setjmp stays inside the one
** function that created the png struct and becomes a return code there.
*/
#include "imgdiff.h"

#include <math.h>
#include <png.h>
#include <setjmp.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* {===================================================================
** Images and PNG I/O
** ==================================================================== */

int img_init(img_rgba *im, int w, int h)
{
    memset(im, 0, sizeof *im);
    if (w <= 0 || h <= 0 || w > IMG_MAX_DIM || h > IMG_MAX_DIM ||
        (long)w * (long)h > IMG_MAX_PIXELS)
        return -1;
    im->px = sl_calloc((size_t)w * (size_t)h, 4);
    im->w = w;
    im->h = h;
    return 0;
}

void img_free(img_rgba *im)
{
    if (!im) return;
    free(im->px);
    memset(im, 0, sizeof *im);
}

/* libpng error context: the message of the first error, the memory source. */
typedef struct pngio {
    char msg[200];
    const unsigned char *data;
    size_t n, pos;
    sl_buf *out;
} pngio;

static void png_err_fn(png_structp png, png_const_charp msg)
{
    pngio *io = png_get_error_ptr(png);
    if (io && !io->msg[0]) snprintf(io->msg, sizeof io->msg, "%s", msg);
    png_longjmp(png, 1);
}

static void png_warn_fn(png_structp png, png_const_charp msg)
{
    (void)png;
    (void)msg; /* warnings (bad ancillary chunks, ...) are not failures */
}

static void png_read_fn(png_structp png, png_bytep dst, png_size_t n)
{
    pngio *io = png_get_io_ptr(png);
    if (n > io->n - io->pos) png_error(png, "file truncated");
    memcpy(dst, io->data + io->pos, n);
    io->pos += n;
}

static void png_write_fn(png_structp png, png_bytep src, png_size_t n)
{
    pngio *io = png_get_io_ptr(png);
    sl_buf_put(io->out, src, n);
}

static void png_flush_fn(png_structp png)
{
    (void)png;
}

/*
** Decodes the PNG in io->data into *out. All libpng calls and the setjmp live
** here. Returns 0, or -1 with io->msg saying why (out untouched).
*/
static int decode_png(pngio *io, img_rgba *out)
{
    png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, io, png_err_fn, png_warn_fn);
    if (!png) {
        snprintf(io->msg, sizeof io->msg, "cannot initialise libpng");
        return -1;
    }
    png_infop info = png_create_info_struct(png);
    unsigned char *volatile px = NULL;
    png_bytep *volatile rows = NULL;
    if (!info || setjmp(png_jmpbuf(png))) {
        png_destroy_read_struct(&png, info ? &info : NULL, NULL);
        free(px);
        free(rows);
        if (!io->msg[0]) snprintf(io->msg, sizeof io->msg, "unknown libpng error");
        return -1;
    }
    png_set_read_fn(png, io, png_read_fn);
    png_set_user_limits(png, IMG_MAX_DIM, IMG_MAX_DIM);
    png_set_chunk_malloc_max(png, (png_alloc_size_t)64 << 20);
    png_read_info(png, info);

    png_uint_32 w, h;
    int depth, ctype, interlace;
    png_get_IHDR(png, info, &w, &h, &depth, &ctype, &interlace, NULL, NULL);
    if ((long)w * (long)h > IMG_MAX_PIXELS) png_error(png, "image too large");
    if (ctype == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
    if (ctype == PNG_COLOR_TYPE_GRAY && depth < 8) png_set_expand_gray_1_2_4_to_8(png);
    if (png_get_valid(png, info, PNG_INFO_tRNS)) png_set_tRNS_to_alpha(png);
    if (depth == 16) png_set_strip_16(png);
    if (ctype == PNG_COLOR_TYPE_GRAY || ctype == PNG_COLOR_TYPE_GRAY_ALPHA)
        png_set_gray_to_rgb(png);
    png_set_filler(png, 0xFF, PNG_FILLER_AFTER);
    png_set_interlace_handling(png);
    png_read_update_info(png, info);
    if (png_get_rowbytes(png, info) != (size_t)w * 4) png_error(png, "unexpected row layout");

    px = sl_malloc((size_t)w * (size_t)h * 4);
    rows = sl_malloc((size_t)h * sizeof *rows);
    for (png_uint_32 y = 0; y < h; y++) rows[y] = px + (size_t)y * w * 4;
    png_read_image(png, rows);
    png_read_end(png, NULL);
    png_destroy_read_struct(&png, &info, NULL);
    free(rows);

    out->w = (int)w;
    out->h = (int)h;
    out->px = px;
    out->rgb_only = ctype != PNG_COLOR_TYPE_RGB_ALPHA;
    return 0;
}

int img_load_png_mem(const void *data, size_t n, const char *name, img_rgba *out, sl_err *e)
{
    memset(out, 0, sizeof *out);
    if (!name) name = "<png>";
    if (!data || n < 8 || png_sig_cmp((png_const_bytep)data, 0, 8) != 0)
        return sl_seterr(e, SL_EXIT_INPUT, "%s: not a PNG file", name);
    pngio io;
    memset(&io, 0, sizeof io);
    io.data = data;
    io.n = n;
    if (decode_png(&io, out) != 0)
        return sl_seterr(e, SL_EXIT_INPUT, "%s: corrupt PNG: %s", name, io.msg);
    return 0;
}

int img_load_png(const char *path, img_rgba *out, sl_err *e)
{
    size_t n = 0;
    memset(out, 0, sizeof *out);
    char *data = sl_read_file(path, IMG_MAX_FILE, &n, e);
    if (!data) return -1;
    int rc = img_load_png_mem(data, n, path, out, e);
    free(data);
    return rc;
}

/* Encodes im as PNG into buf. Returns 0, or -1 with e set. */
static int encode_png(const char *path, const img_rgba *im, sl_buf *buf, sl_err *e)
{
    if (!im || !im->px || im->w <= 0 || im->h <= 0)
        return sl_seterr(e, SL_EXIT_INPUT, "%s: no image to write", path);
    pngio io;
    memset(&io, 0, sizeof io);
    io.out = buf;
    png_structp png =
        png_create_write_struct(PNG_LIBPNG_VER_STRING, &io, png_err_fn, png_warn_fn);
    if (!png) return sl_seterr(e, SL_EXIT_INPUT, "%s: cannot initialise libpng", path);
    png_infop info = png_create_info_struct(png);
    png_bytep *volatile rows = NULL;
    if (!info || setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, info ? &info : NULL);
        free(rows);
        return sl_seterr(e, SL_EXIT_INPUT, "%s: PNG encoding failed: %s", path,
                         io.msg[0] ? io.msg : "unknown error");
    }
    png_set_write_fn(png, &io, png_write_fn, png_flush_fn);
    png_set_IHDR(png, info, (png_uint_32)im->w, (png_uint_32)im->h, 8, PNG_COLOR_TYPE_RGB_ALPHA,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    rows = sl_malloc((size_t)im->h * sizeof *rows);
    for (int y = 0; y < im->h; y++) rows[y] = im->px + (size_t)y * (size_t)im->w * 4;
    png_write_image(png, rows);
    png_write_end(png, NULL);
    png_destroy_write_struct(&png, &info);
    free(rows);
    return 0;
}

int img_save_png(const char *path, const img_rgba *im, sl_err *e)
{
    sl_buf buf = {0};
    int rc = encode_png(path, im, &buf, e);
    if (rc == 0) rc = sl_write_file_atomic(path, buf.data, buf.len, e);
    sl_buf_free(&buf);
    return rc;
}

/* }=================================================================== */

/* {===================================================================
** pytest-mpl RMS
** ==================================================================== */

int img_rms_channels(const img_rgba *im)
{
    if (im->rgb_only) return 3;
    size_t n = (size_t)im->w * (size_t)im->h;
    for (size_t i = 0; i < n; i++)
        if (im->px[4 * i + 3] != 255) return 4;
    return 3;
}

double img_rms(const img_rgba *a, const img_rgba *b)
{
    if (!a || !b || a->w != b->w || a->h != b->h) return IMG_SIZE_MISMATCH;
    int ch = img_rms_channels(a);
    if (ch != img_rms_channels(b)) return IMG_SIZE_MISMATCH;
    size_t n = (size_t)a->w * (size_t)a->h;
    if (n == 0) return 0.0;
    /* exact integer sum of squares: at most 65025 per value, 2^28 values */
    uint64_t sum = 0;
    for (size_t i = 0; i < n; i++) {
        const unsigned char *p = a->px + 4 * i, *q = b->px + 4 * i;
        for (int c = 0; c < ch; c++) {
            int d = (int)p[c] - (int)q[c];
            sum += (uint64_t)(d * d);
        }
    }
    return sqrt((double)sum / ((double)n * ch));
}

/* }=================================================================== */

/* {===================================================================
** pixelmatch (port of mapbox/pixelmatch index.js; names follow it)
** ==================================================================== */

static double rgb2y(double r, double g, double b)
{
    return r * 0.29889531 + g * 0.58662247 + b * 0.11448223;
}
static double rgb2i(double r, double g, double b)
{
    return r * 0.59597799 - g * 0.27417610 - b * 0.32180189;
}
static double rgb2q(double r, double g, double b)
{
    return r * 0.21147017 - g * 0.52261711 + b * 0.31114694;
}

/* blend a semi-transparent colour with white */
static double blend(double c, double a)
{
    return 255 + (c - 255) * a;
}

/*
** Colour difference between pixel k of img1 and pixel m of img2 (byte offsets).
** With y_only, the brightness difference Y1 - Y2; otherwise the squared YIQ
** distance, negative when img2's pixel is the darker one (Y1 > Y2), as
** index.js encodes it.
*/
static double color_delta(const unsigned char *img1, const unsigned char *img2, size_t k,
                          size_t m, int y_only)
{
    double r1 = img1[k + 0], g1 = img1[k + 1], b1 = img1[k + 2], a1 = img1[k + 3];
    double r2 = img2[m + 0], g2 = img2[m + 1], b2 = img2[m + 2], a2 = img2[m + 3];

    if (a1 == a2 && r1 == r2 && g1 == g2 && b1 == b2) return 0;

    if (a1 < 255) {
        a1 /= 255;
        r1 = blend(r1, a1);
        g1 = blend(g1, a1);
        b1 = blend(b1, a1);
    }
    if (a2 < 255) {
        a2 /= 255;
        r2 = blend(r2, a2);
        g2 = blend(g2, a2);
        b2 = blend(b2, a2);
    }

    double y1 = rgb2y(r1, g1, b1), y2 = rgb2y(r2, g2, b2);
    double y = y1 - y2;
    if (y_only) return y;

    double i = rgb2i(r1, g1, b1) - rgb2i(r2, g2, b2);
    double q = rgb2q(r1, g1, b1) - rgb2q(r2, g2, b2);
    double delta = 0.5053 * y * y + 0.299 * i * i + 0.1957 * q * q;
    return y1 > y2 ? -delta : delta;
}

/* Does pixel (x1,y1) have 3+ adjacent pixels of exactly the same RGBA? */
static int has_many_siblings(const unsigned char *img, int x1, int y1, int width, int height)
{
    int x0 = x1 - 1 > 0 ? x1 - 1 : 0;
    int y0 = y1 - 1 > 0 ? y1 - 1 : 0;
    int x2 = x1 + 1 < width - 1 ? x1 + 1 : width - 1;
    int y2 = y1 + 1 < height - 1 ? y1 + 1 : height - 1;
    size_t pos = ((size_t)y1 * (size_t)width + (size_t)x1) * 4;
    int zeroes = (x1 == x0 || x1 == x2 || y1 == y0 || y1 == y2) ? 1 : 0;

    for (int x = x0; x <= x2; x++) {
        for (int y = y0; y <= y2; y++) {
            if (x == x1 && y == y1) continue;
            size_t pos2 = ((size_t)y * (size_t)width + (size_t)x) * 4;
            if (memcmp(img + pos, img + pos2, 4) == 0) zeroes++;
            if (zeroes > 2) return 1;
        }
    }
    return 0;
}

/*
** Is pixel (x1,y1) of img likely anti-aliasing? ("Anti-aliased Pixel and
** Intensity Slope Detector", V. Vysniauskas 2009, as index.js implements it.)
*/
static int antialiased(const unsigned char *img, int x1, int y1, int width, int height,
                       const unsigned char *img2)
{
    int x0 = x1 - 1 > 0 ? x1 - 1 : 0;
    int y0 = y1 - 1 > 0 ? y1 - 1 : 0;
    int x2 = x1 + 1 < width - 1 ? x1 + 1 : width - 1;
    int y2 = y1 + 1 < height - 1 ? y1 + 1 : height - 1;
    size_t pos = ((size_t)y1 * (size_t)width + (size_t)x1) * 4;
    int zeroes = (x1 == x0 || x1 == x2 || y1 == y0 || y1 == y2) ? 1 : 0;
    double min = 0, max = 0;
    int min_x = 0, min_y = 0, max_x = 0, max_y = 0;

    /* the 8 adjacent pixels, x outer and y inner as in index.js (ties keep the
    ** first one found) */
    for (int x = x0; x <= x2; x++) {
        for (int y = y0; y <= y2; y++) {
            if (x == x1 && y == y1) continue;
            double delta =
                color_delta(img, img, pos, ((size_t)y * (size_t)width + (size_t)x) * 4, 1);
            if (delta == 0) {
                zeroes++;
                if (zeroes > 2) return 0; /* more than 2 equal siblings: not AA */
            } else if (delta < min) {
                min = delta;
                min_x = x;
                min_y = y;
            } else if (delta > max) {
                max = delta;
                max_x = x;
                max_y = y;
            }
        }
    }

    /* no both darker and brighter siblings: not AA */
    if (min == 0 || max == 0) return 0;

    /* AA if the darkest or the brightest sibling has 3+ equal siblings in both
    ** images */
    return (has_many_siblings(img, min_x, min_y, width, height) &&
            has_many_siblings(img2, min_x, min_y, width, height)) ||
           (has_many_siblings(img, max_x, max_y, width, height) &&
            has_many_siblings(img2, max_x, max_y, width, height));
}

/* Uint8ClampedArray store: clamp to 0..255, round half to even. */
static unsigned char clamp_u8(double v)
{
    if (!(v > 0)) return 0;
    if (v >= 255) return 255;
    return (unsigned char)nearbyint(v);
}

static void draw_pixel(unsigned char *out, size_t pos, int r, int g, int b)
{
    out[pos + 0] = (unsigned char)r;
    out[pos + 1] = (unsigned char)g;
    out[pos + 2] = (unsigned char)b;
    out[pos + 3] = 255;
}

static void draw_gray_pixel(const unsigned char *img, size_t i, double alpha, unsigned char *out)
{
    double val = blend(rgb2y(img[i + 0], img[i + 1], img[i + 2]), alpha * img[i + 3] / 255);
    unsigned char v = clamp_u8(val);
    draw_pixel(out, i, v, v, v);
}

long img_pixelmatch(const img_rgba *a, const img_rgba *b, double threshold, int include_aa,
                    img_rgba *diff)
{
    if (!a || !b || !a->px || !b->px || a->w != b->w || a->h != b->h || a->w <= 0 || a->h <= 0)
        return -1;
    const int width = a->w, height = a->h;
    const unsigned char *img1 = a->px, *img2 = b->px;
    size_t len = (size_t)width * (size_t)height;
    unsigned char *output = NULL;
    if (diff) {
        if (img_init(diff, width, height) != 0) return -1;
        output = diff->px;
    }
    const double alpha = 0.1; /* opacity of the original in the diff image */

    if (memcmp(img1, img2, len * 4) == 0) { /* fast path if identical */
        if (output)
            for (size_t i = 0; i < len; i++) draw_gray_pixel(img1, 4 * i, alpha, output);
        return 0;
    }

    /* maximum acceptable square distance between two colours; 35215 is the
    ** maximum possible value of the YIQ difference metric */
    const double max_delta = 35215 * threshold * threshold;
    long count = 0;

    for (int y = 0; y < height; y++) {
        for (int x = 0; x < width; x++) {
            size_t pos = ((size_t)y * (size_t)width + (size_t)x) * 4;
            double delta = color_delta(img1, img2, pos, pos, 0);
            if (fabs(delta) > max_delta) {
                if (!include_aa && (antialiased(img1, x, y, width, height, img2) ||
                                    antialiased(img2, x, y, width, height, img1))) {
                    if (output) draw_pixel(output, pos, 255, 255, 0); /* AA: yellow */
                } else {
                    if (output) draw_pixel(output, pos, 255, 0, 0); /* real: red */
                    count++;
                }
            } else if (output) {
                draw_gray_pixel(img1, pos, alpha, output);
            }
        }
    }
    return count;
}

/* }=================================================================== */

/* {===================================================================
** File comparison
** ==================================================================== */

void img_cmp_defaults(img_cmp_opts *o)
{
    o->rms_tol = IMG_DEFAULT_RMS_TOL;
    o->max_pixels = 0;
    o->threshold = IMG_DEFAULT_THRESHOLD;
    o->include_aa = 0;
}

int img_compare_files(const char *expected, const char *actual, const img_cmp_opts *o,
                      const char *diff_path, img_cmp *r, sl_err *e)
{
    img_cmp_opts defaults;
    if (!o) {
        img_cmp_defaults(&defaults);
        o = &defaults;
    }
    memset(r, 0, sizeof *r);
    r->rms = IMG_SIZE_MISMATCH;
    r->pixels = -1;

    const char *paths[2] = {expected, actual};
    char *data[2] = {NULL, NULL};
    size_t n[2] = {0, 0};
    img_rgba im[2];
    memset(im, 0, sizeof im);
    int rc = -1;

    for (int k = 0; k < 2; k++) {
        data[k] = sl_read_file(paths[k], IMG_MAX_FILE, &n[k], e);
        if (!data[k]) goto done;
        if (n[k] < 8 || png_sig_cmp((png_const_bytep)data[k], 0, 8) != 0) {
            sl_seterr(e, SL_EXIT_INPUT, "%s: not a PNG file", paths[k]);
            goto done;
        }
    }
    if (n[0] == n[1] && memcmp(data[0], data[1], n[0]) == 0) {
        r->identical = r->pass = 1;
        r->rms = 0;
        r->pixels = 0;
        rc = 0;
        goto done;
    }
    for (int k = 0; k < 2; k++) {
        if (img_load_png_mem(data[k], n[k], paths[k], &im[k], e) != 0) goto done;
        free(data[k]);
        data[k] = NULL;
        r->w[k] = im[k].w;
        r->h[k] = im[k].h;
        r->channels[k] = img_rms_channels(&im[k]);
    }
    r->rms = img_rms(&im[0], &im[1]);
    if (r->rms < 0) {
        r->size_mismatch = 1;
        rc = 0;
        goto done;
    }
    img_rgba dimg;
    memset(&dimg, 0, sizeof dimg);
    r->pixels = img_pixelmatch(&im[0], &im[1], o->threshold, o->include_aa,
                               diff_path ? &dimg : NULL);
    r->pass = r->rms <= o->rms_tol || (r->pixels >= 0 && r->pixels <= o->max_pixels);
    rc = 0;
    if (!r->pass && diff_path) {
        if (img_save_png(diff_path, &dimg, e) != 0)
            rc = -1;
        else
            r->diff_written = 1;
    }
    img_free(&dimg);
done:
    for (int k = 0; k < 2; k++) {
        free(data[k]);
        img_free(&im[k]);
    }
    return rc;
}

/* }=================================================================== */
