/*
** av_lazy.c -- libavcodec, libavformat, libavfilter, libswscale and libavutil
** loaded on the first call instead of with the drawing module.
**
** Those five libraries pull in about 130 more (x264, x265, vpx, aom, OpenCL,
** flite, ...): loading and relocating them cost ~150 ms of CPU, the largest
** single item of `shiftlab plot` (which never encodes video) and of every
** other drawing command. shiftlab-render.so is therefore linked without them
** (Makefile: RENDER_LIBS leaves out AV_PKGS); this file defines the libav
** functions that render/ calls, with the prototypes of the installed
** headers, and each one forwards to the real function, looked up with dlsym
** in the libraries of the headers' major versions, all loaded at the first
** call (pthread_once). If a library cannot be loaded (not possible on a
** machine that built shiftlab), one line says which, and the functions
** return their failure value (NULL, AVERROR(ENOSYS), nothing), so the
** video code reports the failure as it reports a missing encoder.
**
** A new libav function called from render/ is added to the table below; a
** missing one shows as an undefined symbol when the module is loaded (every
** drawing test fails). Programs that link the archive with libav (the tests)
** use these stubs too: dlsym on the library's handle finds the library's own
** definition, never the stub.
*/
#include <dlfcn.h>
#include <errno.h>
#include <pthread.h>
#include <stdio.h>

#include <libavcodec/avcodec.h>
#include <libavfilter/avfilter.h>
#include <libavfilter/buffersink.h>
#include <libavfilter/buffersrc.h>
#include <libavformat/avformat.h>
#include <libavutil/avutil.h>
#include <libswscale/swscale.h>

#define AVL_STR2(x) #x
#define AVL_STR(x) AVL_STR2(x)

static const char *const AVL_LIBS[] = {
    "libavutil.so." AVL_STR(LIBAVUTIL_VERSION_MAJOR),
    "libavcodec.so." AVL_STR(LIBAVCODEC_VERSION_MAJOR),
    "libavformat.so." AVL_STR(LIBAVFORMAT_VERSION_MAJOR),
    "libavfilter.so." AVL_STR(LIBAVFILTER_VERSION_MAJOR),
    "libswscale.so." AVL_STR(LIBSWSCALE_VERSION_MAJOR),
};
#define AVL_NLIBS (int)(sizeof AVL_LIBS / sizeof AVL_LIBS[0])

/* X(return type, name, (parameters), (arguments), value on failure) */
#define AVL_FUNCS(X, V)                                                                           \
    X(int, av_buffersink_get_frame, (AVFilterContext * ctx, AVFrame * frame), (ctx, frame),       \
      AVERROR(ENOSYS))                                                                            \
    X(int, av_buffersrc_add_frame_flags, (AVFilterContext * src, AVFrame * frame, int flags),     \
      (src, frame, flags), AVERROR(ENOSYS))                                                       \
    X(void *, av_calloc, (size_t nmemb, size_t size), (nmemb, size), NULL)                        \
    X(AVRational, av_d2q, (double d, int max), (d, max), avl_q0)                                  \
    V(av_dict_free, (AVDictionary * *m), (m))                                                     \
    X(int, av_dict_set, (AVDictionary * *pm, const char *key, const char *value, int flags),      \
      (pm, key, value, flags), AVERROR(ENOSYS))                                                   \
    X(AVFrame *, av_frame_alloc, (void), (), NULL)                                                \
    V(av_frame_free, (AVFrame * *frame), (frame))                                                 \
    X(int, av_frame_get_buffer, (AVFrame * frame, int align), (frame, align), AVERROR(ENOSYS))    \
    X(int, av_frame_make_writable, (AVFrame * frame), (frame), AVERROR(ENOSYS))                   \
    V(av_frame_unref, (AVFrame * frame), (frame))                                                 \
    V(av_free, (void *ptr), (ptr))                                                                \
    X(int, av_interleaved_write_frame, (AVFormatContext * s, AVPacket * pkt), (s, pkt),           \
      AVERROR(ENOSYS))                                                                            \
    V(av_log_set_level, (int level), (level))                                                     \
    X(void *, av_mallocz, (size_t size), (size), NULL)                                            \
    X(AVRational, av_mul_q, (AVRational b, AVRational c), (b, c), avl_q0)                         \
    X(AVPacket *, av_packet_alloc, (void), (), NULL)                                              \
    V(av_packet_free, (AVPacket * *pkt), (pkt))                                                   \
    V(av_packet_rescale_ts, (AVPacket * pkt, AVRational a, AVRational b), (pkt, a, b))            \
    X(char *, av_strdup, (const char *s), (s), NULL)                                              \
    X(int, av_strerror, (int errnum, char *buf, size_t size), (errnum, buf, size),                \
      avl_strerror(buf, size))                                                                    \
    X(int, av_write_trailer, (AVFormatContext * s), (s), AVERROR(ENOSYS))                         \
    X(AVCodecContext *, avcodec_alloc_context3, (const AVCodec *codec), (codec), NULL)            \
    X(const AVCodec *, avcodec_find_encoder, (enum AVCodecID id), (id), NULL)                     \
    X(const AVCodec *, avcodec_find_encoder_by_name, (const char *name), (name), NULL)            \
    V(avcodec_free_context, (AVCodecContext * *avctx), (avctx))                                   \
    X(int, avcodec_open2, (AVCodecContext * avctx, const AVCodec *codec, AVDictionary **opt),     \
      (avctx, codec, opt), AVERROR(ENOSYS))                                                       \
    X(int, avcodec_parameters_from_context, (AVCodecParameters * par, const AVCodecContext *c),   \
      (par, c), AVERROR(ENOSYS))                                                                  \
    X(int, avcodec_receive_packet, (AVCodecContext * avctx, AVPacket * pkt), (avctx, pkt),        \
      AVERROR(ENOSYS))                                                                            \
    X(int, avcodec_send_frame, (AVCodecContext * avctx, const AVFrame *frame), (avctx, frame),    \
      AVERROR(ENOSYS))                                                                            \
    X(unsigned, avcodec_version, (void), (), 0)                                                   \
    X(const AVFilter *, avfilter_get_by_name, (const char *name), (name), NULL)                   \
    X(AVFilterGraph *, avfilter_graph_alloc, (void), (), NULL)                                    \
    X(int, avfilter_graph_config, (AVFilterGraph * g, void *log_ctx), (g, log_ctx),               \
      AVERROR(ENOSYS))                                                                            \
    X(int, avfilter_graph_create_filter,                                                          \
      (AVFilterContext * *fc, const AVFilter *f, const char *name, const char *args,              \
       void *opaque, AVFilterGraph *g),                                                           \
      (fc, f, name, args, opaque, g), AVERROR(ENOSYS))                                            \
    V(avfilter_graph_free, (AVFilterGraph * *graph), (graph))                                     \
    X(int, avfilter_graph_parse_ptr,                                                              \
      (AVFilterGraph * g, const char *filters, AVFilterInOut **in, AVFilterInOut **out,           \
       void *log_ctx),                                                                            \
      (g, filters, in, out, log_ctx), AVERROR(ENOSYS))                                            \
    X(AVFilterInOut *, avfilter_inout_alloc, (void), (), NULL)                                    \
    V(avfilter_inout_free, (AVFilterInOut * *inout), (inout))                                     \
    X(int, avformat_alloc_output_context2,                                                        \
      (AVFormatContext * *ctx, const AVOutputFormat *of, const char *fmt, const char *filename),  \
      (ctx, of, fmt, filename), AVERROR(ENOSYS))                                                  \
    V(avformat_free_context, (AVFormatContext * s), (s))                                          \
    X(AVStream *, avformat_new_stream, (AVFormatContext * s, const AVCodec *c), (s, c), NULL)     \
    X(unsigned, avformat_version, (void), (), 0)                                                  \
    X(int, avformat_write_header, (AVFormatContext * s, AVDictionary **opt), (s, opt),            \
      AVERROR(ENOSYS))                                                                            \
    X(int, avio_close_dyn_buf, (AVIOContext * s, uint8_t **buf), (s, buf), 0)                     \
    X(int, avio_closep, (AVIOContext * *s), (s), AVERROR(ENOSYS))                                 \
    X(int, avio_open, (AVIOContext * *s, const char *url, int flags), (s, url, flags),            \
      AVERROR(ENOSYS))                                                                            \
    X(int, avio_open_dyn_buf, (AVIOContext * *s), (s), AVERROR(ENOSYS))                           \
    V(sws_freeContext, (struct SwsContext * c), (c))                                              \
    X(const int *, sws_getCoefficients, (int colorspace), (colorspace), NULL)                     \
    X(unsigned, swscale_version, (void), (), 0)                                                   \
    X(struct SwsContext *, sws_getContext,                                                        \
      (int sw, int sh, enum AVPixelFormat sf, int dw, int dh, enum AVPixelFormat df, int flags,   \
       SwsFilter *srcf, SwsFilter *dstf, const double *param),                                    \
      (sw, sh, sf, dw, dh, df, flags, srcf, dstf, param), NULL)                                   \
    X(int, sws_scale,                                                                             \
      (struct SwsContext * c, const uint8_t *const src[], const int srcs[], int y, int h,         \
       uint8_t *const dst[], const int dsts[]),                                                   \
      (c, src, srcs, y, h, dst, dsts), 0)                                                         \
    X(int, sws_setColorspaceDetails,                                                              \
      (struct SwsContext * c, const int inv[4], int sr, const int tab[4], int dr, int b, int ct,  \
       int s),                                                                                    \
      (c, inv, sr, tab, dr, b, ct, s), -1)

static const AVRational avl_q0 = {0, 1};

static int avl_strerror(char *buf, size_t size)
{
    if (buf && size) snprintf(buf, size, "libav not loaded");
    return AVERROR(ENOSYS);
}

/* The real functions, filled once. */
#define AVL_PTR_X(ret, name, params, args, fail) ret(*name) params;
#define AVL_PTR_V(name, params, args) void(*name) params;
static struct {
    AVL_FUNCS(AVL_PTR_X, AVL_PTR_V)
} avl;

static pthread_once_t avl_once = PTHREAD_ONCE_INIT;

static void *avl_find(void *const *h, const char *name)
{
    for (int i = 0; i < AVL_NLIBS; i++) {
        void *f = h[i] ? dlsym(h[i], name) : NULL;
        if (f) return f;
    }
    return NULL;
}

static void avl_load(void)
{
    void *h[AVL_NLIBS];
    for (int i = 0; i < AVL_NLIBS; i++) {
        h[i] = dlopen(AVL_LIBS[i], RTLD_NOW | RTLD_LOCAL);
        if (!h[i]) fprintf(stderr, "shiftlab: cannot load %s: %s\n", AVL_LIBS[i], dlerror());
    }
    /* the handles stay open for the life of the process */
#define AVL_LOAD_X(ret, name, params, args, fail) *(void **)&avl.name = avl_find(h, #name);
#define AVL_LOAD_V(name, params, args) *(void **)&avl.name = avl_find(h, #name);
    AVL_FUNCS(AVL_LOAD_X, AVL_LOAD_V)
}

#define AVL_DEF_X(ret, name, params, args, fail)                                                 \
    ret name params                                                                              \
    {                                                                                            \
        pthread_once(&avl_once, avl_load);                                                       \
        if (!avl.name) return fail;                                                              \
        return avl.name args;                                                                    \
    }
#define AVL_DEF_V(name, params, args)                                                            \
    void name params                                                                             \
    {                                                                                            \
        pthread_once(&avl_once, avl_load);                                                       \
        if (avl.name) avl.name args;                                                             \
    }
AVL_FUNCS(AVL_DEF_X, AVL_DEF_V)
