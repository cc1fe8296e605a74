/*
** gz.c -- gzip files through a lazily loaded zlib (gz.h).
*/
#include "gz.h"

#include <pthread.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#define ZLIB_CONST
#include <zlib.h>

#include "lazy.h"

static lazy_lib ZLIB = LAZY_LIB("libz.so.1");
static struct {
    __typeof__(deflateInit2_) *deflateInit2_;
    __typeof__(deflate) *deflate;
    __typeof__(deflateEnd) *deflateEnd;
    __typeof__(deflateBound) *deflateBound;
    __typeof__(inflateInit2_) *inflateInit2_;
    __typeof__(inflate) *inflate;
    __typeof__(inflateReset) *inflateReset;
    __typeof__(inflateEnd) *inflateEnd;
} Z;
static pthread_mutex_t Z_mu = PTHREAD_MUTEX_INITIALIZER;
static int Z_loaded;

/* zlib's functions, once; 0 or -1 with e (SL_ERR_UNAVAILABLE). */
static int z_load(sl_err *e)
{
    int rc = 0;
    pthread_mutex_lock(&Z_mu);
    if (!Z_loaded) {
        struct { void **slot; const char *name; } F[] = {
            {(void **)&Z.deflateInit2_, "deflateInit2_"}, {(void **)&Z.deflate, "deflate"},
            {(void **)&Z.deflateEnd, "deflateEnd"}, {(void **)&Z.deflateBound, "deflateBound"},
            {(void **)&Z.inflateInit2_, "inflateInit2_"}, {(void **)&Z.inflate, "inflate"},
            {(void **)&Z.inflateReset, "inflateReset"}, {(void **)&Z.inflateEnd, "inflateEnd"},
        };
        for (size_t i = 0; i < sizeof F / sizeof F[0] && rc == 0; i++) {
            void *f = lazy_sym(&ZLIB, F[i].name, e);
            if (!f) rc = -1;
            else *F[i].slot = f;
        }
        Z_loaded = rc == 0;
    }
    pthread_mutex_unlock(&Z_mu);
    return rc;
}

int sl_gz_name(const char *path)
{
    size_t n = path ? strlen(path) : 0;
    return n > 3 && strcmp(path + n - 3, ".gz") == 0;
}

int sl_gz_write(const char *path, const void *data, size_t n, int level, sl_err *e)
{
    if (z_load(e) != 0) return -1;
    z_stream zs;
    memset(&zs, 0, sizeof zs);
    /* windowBits 15 + 16: a gzip header and trailer; memLevel 8 as gzip(1) */
    if (Z.deflateInit2_(&zs, level, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY, ZLIB_VERSION,
                        (int)sizeof zs) != Z_OK)
        return sl_seterr(e, SL_ERR_UNAVAILABLE, "%s: zlib: cannot start deflate", path);
    size_t cap = Z.deflateBound(&zs, (uLong)n) + 64;
    unsigned char *out = sl_malloc(cap);
    zs.next_in = data;
    zs.avail_in = (uInt)n;
    zs.next_out = out;
    zs.avail_out = (uInt)cap;
    int zr = n > 0xffffffffu ? Z_BUF_ERROR : Z.deflate(&zs, Z_FINISH);
    size_t outn = cap - zs.avail_out;
    Z.deflateEnd(&zs);
    int rc;
    if (zr != Z_STREAM_END)
        rc = sl_seterr(e, SL_EXIT_INPUT, "%s: zlib: deflate failed (%d)", path, zr);
    else
        rc = sl_write_file_atomic(path, out, outn, e);
    free(out);
    return rc;
}

char *sl_gz_read(const char *path, size_t max_bytes, size_t *len, sl_err *e)
{
    if (z_load(e) != 0) {
        e->code = SL_EXIT_INPUT; /* a reader cannot go on without its input */
        return NULL;
    }
    size_t zn = 0;
    /* the compressed file is smaller than its text (gzip's worst case adds a
    ** few bytes per 16 KiB block) */
    char *zd = sl_read_file(path, max_bytes / 2 + (1u << 20), &zn, e);
    if (!zd) return NULL;
    z_stream zs;
    memset(&zs, 0, sizeof zs);
    if (Z.inflateInit2_(&zs, 15 + 16, ZLIB_VERSION, (int)sizeof zs) != Z_OK) {
        free(zd);
        sl_seterr(e, SL_EXIT_INPUT, "%s: zlib: cannot start inflate", path);
        return NULL;
    }
    size_t cap = zn * 4 + 4096, outn = 0;
    if (cap > max_bytes + 1) cap = max_bytes + 1;
    char *out = sl_malloc(cap + 1);
    zs.next_in = (const Bytef *)zd;
    zs.avail_in = (uInt)zn;
    const char *bad = NULL;
    for (;;) {
        if (outn == cap) {
            if (cap > max_bytes) { bad = "inflates past the size limit"; break; }
            cap = cap * 2 > max_bytes + 1 ? max_bytes + 1 : cap * 2;
            out = sl_realloc(out, cap + 1);
        }
        zs.next_out = (Bytef *)out + outn;
        zs.avail_out = (uInt)(cap - outn);
        int zr = Z.inflate(&zs, Z_NO_FLUSH);
        outn = cap - zs.avail_out;
        if (zr == Z_STREAM_END) {
            if (zs.avail_in == 0) break;
            Z.inflateReset(&zs); /* a concatenated member */
            continue;
        }
        if (zr == Z_BUF_ERROR && zs.avail_out > 0) { bad = "truncated"; break; }
        if (zr != Z_OK && zr != Z_BUF_ERROR) { bad = "corrupt gzip data"; break; }
    }
    if (!bad && outn > max_bytes) bad = "inflates past the size limit";
    Z.inflateEnd(&zs);
    free(zd);
    if (bad) {
        free(out);
        sl_seterr(e, SL_EXIT_INPUT, "%s: %s", path, bad);
        return NULL;
    }
    out[outn] = 0;
    if (len) *len = outn;
    return out;
}
