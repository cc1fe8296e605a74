/*
** png_encode.c -- the reference of the frame benchmark: libpng alone encoding
** real frames. Decodes the given PNG files (the frames the animation
** pipeline wrote) into memory, then encodes all of them again with libpng at
** the given zlib level and the pipeline's settings (RGB, filter NONE) on T
** threads (frames dealt round-robin), into memory, and prints one JSON line:
** frames, threads, level, the encoding wall and process CPU seconds (medians
** of R rounds) and the bytes produced. Decoding is not timed.
**
**   png_encode LEVEL THREADS ROUNDS FRAME.png...
*/
#include <png.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>

typedef struct img {
    int w, h;
    unsigned char *rgb;
} img;

typedef struct job {
    img *im;
    int n, from, step, level;
    size_t bytes;
} job;

static double wall(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double cpu(void)
{
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    return (double)ru.ru_utime.tv_sec + 1e-6 * (double)ru.ru_utime.tv_usec +
           (double)ru.ru_stime.tv_sec + 1e-6 * (double)ru.ru_stime.tv_usec;
}

static int load(const char *path, img *im)
{
    png_image pi;
    memset(&pi, 0, sizeof pi);
    pi.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(&pi, path)) return -1;
    pi.format = PNG_FORMAT_RGB;
    im->w = (int)pi.width;
    im->h = (int)pi.height;
    im->rgb = malloc(PNG_IMAGE_SIZE(pi));
    if (!im->rgb || !png_image_finish_read(&pi, NULL, im->rgb, 0, NULL)) return -1;
    return 0;
}

static void sink(png_structp png, png_bytep data, png_size_t n)
{
    (void)data;
    *(size_t *)png_get_io_ptr(png) += n;
}

static void flush_none(png_structp png) { (void)png; }

static void *encode(void *arg)
{
    job *J = arg;
    for (int i = J->from; i < J->n; i += J->step) {
        img *im = &J->im[i];
        png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
        png_infop info = png_create_info_struct(png);
        if (setjmp(png_jmpbuf(png))) {
            png_destroy_write_struct(&png, &info);
            continue;
        }
        png_set_write_fn(png, &J->bytes, sink, flush_none);
        png_set_compression_level(png, J->level);
        png_set_filter(png, 0, PNG_FILTER_NONE);
        png_set_compression_buffer_size(png, 1 << 17);
        png_set_IHDR(png, info, (png_uint_32)im->w, (png_uint_32)im->h, 8, PNG_COLOR_TYPE_RGB,
                     PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
        png_write_info(png, info);
        for (int y = 0; y < im->h; y++) png_write_row(png, im->rgb + (size_t)y * 3 * (size_t)im->w);
        png_write_end(png, info);
        png_destroy_write_struct(&png, &info);
    }
    return NULL;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv)
{
    if (argc < 5) {
        fprintf(stderr, "usage: png_encode LEVEL THREADS ROUNDS FRAME.png...\n");
        return 2;
    }
    int level = atoi(argv[1]), nt = atoi(argv[2]), rounds = atoi(argv[3]), n = argc - 4;
    if (nt < 1 || nt > 64 || rounds < 1 || rounds > 64) return 2;
    img *im = calloc((size_t)n, sizeof *im);
    for (int i = 0; i < n; i++)
        if (load(argv[4 + i], &im[i]) != 0) {
            fprintf(stderr, "png_encode: cannot read %s\n", argv[4 + i]);
            return 2;
        }
    double t[64], c[64];
    size_t bytes = 0;
    for (int r = 0; r < rounds; r++) {
        job J[64];
        pthread_t th[64];
        double t0 = wall(), c0 = cpu();
        for (int k = 0; k < nt; k++) {
            J[k] = (job){im, n, k, nt, level, 0};
            if (k) pthread_create(&th[k], NULL, encode, &J[k]);
        }
        encode(&J[0]);
        for (int k = 1; k < nt; k++) pthread_join(th[k], NULL);
        t[r] = wall() - t0;
        c[r] = cpu() - c0;
        bytes = 0;
        for (int k = 0; k < nt; k++) bytes += J[k].bytes;
    }
    qsort(t, (size_t)rounds, sizeof t[0], cmp);
    qsort(c, (size_t)rounds, sizeof c[0], cmp);
    printf("{\"frames\": %d, \"width\": %d, \"height\": %d, \"threads\": %d, \"level\": %d, "
           "\"encode_wall_s\": %.4f, \"encode_cpu_s\": %.4f, \"bytes\": %zu, \"rounds\": %d}\n",
           n, im[0].w, im[0].h, nt, level, t[rounds / 2], c[rounds / 2], bytes, rounds);
    for (int i = 0; i < n; i++) free(im[i].rgb);
    free(im);
    return 0;
}
