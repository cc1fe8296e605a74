/*
** video.c -- MP4 (H.264) and GIF writers over libavcodec, libavformat,
** libswscale and libavfilter (see video.h). The only file that includes
** libav* headers.
**
** Defaults (measured on the gear-set frames, 1280x720, 301 frames, see the
** README): CRF 18 with preset veryfast, one encoder thread. The error against
** the rendered frames is set by yuv420p's half-resolution chroma, not by the
** CRF: RGB PSNR 37.7 dB even lossless (CRF 0), 37.2 dB at CRF 18 (RMS ~3.5
** on 0..255), 36.7 dB at CRF 20, while the file goes 3.6 / 2.2 / 1.7 MB for
** CRF 14 / 18 / 20; "faster" gains 0.3 dB for 15 % more CPU, "superfast" and
** "ultrafast" are 2.4x and 3.5x larger. x264's own frame threads cost ~4 ms
** CPU per frame more than one thread; the animation pipeline already runs the
** encoder on a thread of its own beside rendering. Accurate-rounding BGRA to
** yuv420p: the fast bilinear path is 0.8 dB worse.
*/
#include "video.h"

#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <libavcodec/avcodec.h>
#include <libavfilter/avfilter.h>
#include <libavfilter/buffersink.h>
#include <libavfilter/buffersrc.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>

/* libav prints only errors, once set up (x264 talks at INFO level). */
static pthread_once_t log_once = PTHREAD_ONCE_INIT;
static void log_init(void) { av_log_set_level(AV_LOG_ERROR); }

static const char *averr(int rc, char *buf, size_t n)
{
    av_strerror(rc, buf, n);
    return buf;
}

int video_encoder_check(const char *encoder, sl_err *e)
{
    pthread_once(&log_once, log_init);
    const char *name = encoder && *encoder ? encoder : VIDEO_DEFAULT_ENCODER;
    const AVCodec *c = avcodec_find_encoder_by_name(name);
    if (!c)
        return sl_seterr(e, SL_EXIT_INPUT, "animation.video: mp4 needs the H.264 encoder '%s', "
                         "which this libavcodec (%s) does not have: install the Debian package "
                         "libavcodec59 with libx264-164 (apt-get install libavcodec59 "
                         "libx264-164), or drop mp4 from animation.video", name,
                         LIBAVCODEC_IDENT);
    if (c->id != AV_CODEC_ID_H264)
        return sl_seterr(e, SL_EXIT_INPUT, "animation.encoder: '%s' is not an H.264 encoder",
                         name);
    return 0;
}

const char *video_versions(void)
{
    static char buf[160];
    unsigned a = avcodec_version(), f = avformat_version(), s = swscale_version();
    snprintf(buf, sizeof buf, "libavcodec %u.%u.%u, libavformat %u.%u.%u, libswscale %u.%u.%u",
             a >> 16, (a >> 8) & 255, a & 255, f >> 16, (f >> 8) & 255, f & 255, s >> 16,
             (s >> 8) & 255, s & 255);
    return buf;
}

/* {====================================================================
** MP4
** ===================================================================== */

struct video_mp4 {
    AVFormatContext *oc;
    AVCodecContext *cc;
    AVStream *st;
    struct SwsContext *sws;
    AVFrame *frame;
    AVPacket *pkt;
    char *path, *tmp;
    int w, h;
    int64_t next_pts;
    int header_written;
};

static void mp4_free(video_mp4 *v, int remove_tmp)
{
    if (!v) return;
    if (v->oc && v->oc->pb) avio_closep(&v->oc->pb);
    if (remove_tmp && v->tmp) unlink(v->tmp);
    avformat_free_context(v->oc);
    avcodec_free_context(&v->cc);
    sws_freeContext(v->sws);
    av_frame_free(&v->frame);
    av_packet_free(&v->pkt);
    free(v->path);
    free(v->tmp);
    free(v);
}

/* Adds the chapters (times in ms) before the header is written. */
static int add_chapters(AVFormatContext *oc, const video_mp4_opts *o)
{
    if (o->nchapters <= 0) return 0;
    oc->chapters = av_calloc((size_t)o->nchapters, sizeof *oc->chapters);
    if (!oc->chapters) return AVERROR(ENOMEM);
    for (int i = 0; i < o->nchapters; i++) {
        AVChapter *ch = av_mallocz(sizeof *ch);
        if (!ch) return AVERROR(ENOMEM);
        oc->chapters[oc->nb_chapters++] = ch;
        ch->id = i + 1;
        ch->time_base = (AVRational){1, 1000};
        ch->start = llround(o->chapters[i].start_s * 1000);
        double end = i + 1 < o->nchapters ? o->chapters[i + 1].start_s : o->duration_s;
        ch->end = llround(end * 1000);
        if (ch->end <= ch->start) ch->end = ch->start + 1;
        av_dict_set(&ch->metadata, "title", o->chapters[i].title, 0);
    }
    return 0;
}

/* Sends frame (NULL: flush) and writes every packet the encoder returns. */
static int mp4_encode(video_mp4 *v, AVFrame *f, sl_err *e)
{
    char eb[128];
    int rc = avcodec_send_frame(v->cc, f);
    if (rc < 0)
        return sl_seterr(e, SL_ERR_UNAVAILABLE, "%s: H.264 encoding failed: %s", v->path,
                         averr(rc, eb, sizeof eb)), VIDEO_ERR_ENC;
    for (;;) {
        rc = avcodec_receive_packet(v->cc, v->pkt);
        if (rc == AVERROR(EAGAIN) || rc == AVERROR_EOF) return VIDEO_OK;
        if (rc < 0)
            return sl_seterr(e, SL_ERR_UNAVAILABLE, "%s: H.264 encoding failed: %s", v->path,
                             averr(rc, eb, sizeof eb)), VIDEO_ERR_ENC;
        if (v->pkt->duration <= 0) v->pkt->duration = 1; /* constant frame rate */
        av_packet_rescale_ts(v->pkt, v->cc->time_base, v->st->time_base);
        v->pkt->stream_index = v->st->index;
        rc = av_interleaved_write_frame(v->oc, v->pkt);
        if (rc < 0)
            return sl_seterr(e, SL_ERR_UNAVAILABLE, "%s: writing the MP4 failed: %s", v->tmp,
                             averr(rc, eb, sizeof eb)), VIDEO_ERR_IO;
    }
}

video_mp4 *video_mp4_open(const char *path, const video_mp4_opts *o, sl_err *e)
{
    pthread_once(&log_once, log_init);
    char eb[128];
    if (!path || !o || o->width < 16 || o->height < 16 || (o->width & 1) || (o->height & 1) ||
        !(o->fps > 0 && o->fps <= 240) || o->crf < 0 || o->crf > 51) {
        sl_seterr(e, SL_EXIT_INPUT, "mp4: bad options (%dx%d, fps %g, crf %d; sizes must be "
                  "even and >= 16)", o ? o->width : 0, o ? o->height : 0, o ? o->fps : 0,
                  o ? o->crf : 0);
        return NULL;
    }
    if (video_encoder_check(o->encoder, e) != 0) return NULL;
    /* a symlink, FIFO or device at the target is refused, not replaced */
    if (sl_check_out_file(path, e) != 0) return NULL;
    const AVCodec *codec = avcodec_find_encoder_by_name(o->encoder && *o->encoder
                                                            ? o->encoder
                                                            : VIDEO_DEFAULT_ENCODER);
    video_mp4 *v = calloc(1, sizeof *v);
    if (!v) return sl_seterr(e, SL_ERR_UNAVAILABLE, "mp4: out of memory"), NULL;
    v->path = sl_strdup(path);
    v->tmp = sl_tmp_name(path); /* swept by sl_sweep_stale_tmp if we are killed */
    v->w = o->width;
    v->h = o->height;
    AVRational fr = av_d2q(o->fps, 100000);
    int rc = avformat_alloc_output_context2(&v->oc, NULL, "mp4", v->tmp);
    if (rc < 0 || !v->oc) {
        sl_seterr(e, SL_ERR_UNAVAILABLE, "mp4: no MP4 muxer in libavformat: %s",
                  averr(rc, eb, sizeof eb));
        goto fail;
    }
    v->st = avformat_new_stream(v->oc, NULL);
    v->cc = avcodec_alloc_context3(codec);
    v->pkt = av_packet_alloc();
    v->frame = av_frame_alloc();
    if (!v->st || !v->cc || !v->pkt || !v->frame) {
        sl_seterr(e, SL_ERR_UNAVAILABLE, "mp4: out of memory");
        goto fail;
    }
    AVCodecContext *cc = v->cc;
    cc->width = o->width;
    cc->height = o->height;
    cc->pix_fmt = AV_PIX_FMT_YUV420P;
    cc->time_base = av_inv_q(fr);
    cc->framerate = fr;
    cc->sample_aspect_ratio = (AVRational){1, 1};
    cc->gop_size = (int)lround(2 * o->fps); /* a keyframe every 2 s: fast seeking */
    if (cc->gop_size < 1) cc->gop_size = 1;
    cc->max_b_frames = 2;
    cc->color_range = AVCOL_RANGE_MPEG;
    cc->colorspace = AVCOL_SPC_BT709;
    cc->color_primaries = AVCOL_PRI_BT709;
    cc->color_trc = AVCOL_TRC_BT709;
    cc->thread_count = o->threads > 0 ? o->threads : 0;
    if (v->oc->oformat->flags & AVFMT_GLOBALHEADER) cc->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    AVDictionary *copts = NULL;
    char crf[16];
    snprintf(crf, sizeof crf, "%d", o->crf);
    av_dict_set(&copts, "crf", crf, 0);
    av_dict_set(&copts, "preset", o->preset && *o->preset ? o->preset : VIDEO_DEFAULT_PRESET, 0);
    rc = avcodec_open2(cc, codec, &copts);
    av_dict_free(&copts);
    if (rc < 0) {
        sl_seterr(e, SL_ERR_UNAVAILABLE, "mp4: cannot open the H.264 encoder %s (preset '%s', crf "
                  "%d): %s", codec->name, o->preset ? o->preset : VIDEO_DEFAULT_PRESET, o->crf,
                  averr(rc, eb, sizeof eb));
        goto fail;
    }
    rc = avcodec_parameters_from_context(v->st->codecpar, cc);
    if (rc < 0) {
        sl_seterr(e, SL_ERR_UNAVAILABLE, "mp4: %s", averr(rc, eb, sizeof eb));
        goto fail;
    }
    v->st->time_base = cc->time_base;
    v->st->avg_frame_rate = fr;
    v->st->r_frame_rate = fr;
    if (o->title) av_dict_set(&v->oc->metadata, "title", o->title, 0);
    if (o->comment) av_dict_set(&v->oc->metadata, "comment", o->comment, 0);
    av_dict_set(&v->oc->metadata, "encoder", "shiftlab", 0);
    if (add_chapters(v->oc, o) < 0) {
        sl_seterr(e, SL_ERR_UNAVAILABLE, "mp4: out of memory");
        goto fail;
    }
    v->sws = sws_getContext(o->width, o->height, AV_PIX_FMT_BGRA, o->width, o->height,
                            AV_PIX_FMT_YUV420P, SWS_BILINEAR | SWS_ACCURATE_RND, NULL, NULL,
                            NULL);
    if (!v->sws) {
        sl_seterr(e, SL_ERR_UNAVAILABLE, "mp4: libswscale cannot convert BGRA to yuv420p");
        goto fail;
    }
    /* full-range RGB in, BT.709 limited-range YUV out (what the stream says) */
    sws_setColorspaceDetails(v->sws, sws_getCoefficients(SWS_CS_ITU709), 1,
                             sws_getCoefficients(SWS_CS_ITU709), 0, 0, 1 << 16, 1 << 16);
    v->frame->format = AV_PIX_FMT_YUV420P;
    v->frame->width = o->width;
    v->frame->height = o->height;
    v->frame->color_range = AVCOL_RANGE_MPEG;
    v->frame->colorspace = AVCOL_SPC_BT709;
    rc = av_frame_get_buffer(v->frame, 0);
    if (rc < 0) {
        sl_seterr(e, SL_ERR_UNAVAILABLE, "mp4: %s", averr(rc, eb, sizeof eb));
        goto fail;
    }
    rc = avio_open(&v->oc->pb, v->tmp, AVIO_FLAG_WRITE);
    if (rc < 0) {
        sl_seterr(e, SL_ERR_UNAVAILABLE, "%s: cannot create: %s", v->tmp, averr(rc, eb, sizeof eb));
        goto fail;
    }
    AVDictionary *mopts = NULL;
    av_dict_set(&mopts, "movflags", "+faststart", 0);
    rc = avformat_write_header(v->oc, &mopts);
    av_dict_free(&mopts);
    if (rc < 0) {
        sl_seterr(e, SL_ERR_UNAVAILABLE, "%s: writing the MP4 header failed: %s", v->tmp,
                  averr(rc, eb, sizeof eb));
        goto fail;
    }
    v->header_written = 1;
    return v;
fail:
    mp4_free(v, 1);
    return NULL;
}

int video_mp4_add(video_mp4 *v, const unsigned char *bgra, size_t stride, sl_err *e)
{
    if (!v || !bgra) return sl_seterr(e, SL_EXIT_INPUT, "mp4: no frame"), VIDEO_ERR_ARG;
    int rc = av_frame_make_writable(v->frame);
    if (rc < 0) return sl_seterr(e, SL_ERR_UNAVAILABLE, "mp4: out of memory"), VIDEO_ERR_ENC;
    const uint8_t *src[4] = {bgra, NULL, NULL, NULL};
    int srcs[4] = {(int)stride, 0, 0, 0};
    sws_scale(v->sws, src, srcs, 0, v->h, v->frame->data, v->frame->linesize);
    v->frame->pts = v->next_pts++;
    return mp4_encode(v, v->frame, e);
}

int video_mp4_repeat(video_mp4 *v, sl_err *e)
{
    if (!v || v->next_pts == 0)
        return sl_seterr(e, SL_EXIT_INPUT, "mp4: no frame to repeat"), VIDEO_ERR_ARG;
    /* keeps the pixels: a buffer the encoder still references is copied */
    int rc = av_frame_make_writable(v->frame);
    if (rc < 0) return sl_seterr(e, SL_ERR_UNAVAILABLE, "mp4: out of memory"), VIDEO_ERR_ENC;
    v->frame->pts = v->next_pts++;
    return mp4_encode(v, v->frame, e);
}

int video_mp4_close(video_mp4 **vp, size_t *bytes, sl_err *e)
{
    video_mp4 *v = vp ? *vp : NULL;
    if (!v) return sl_seterr(e, SL_EXIT_INPUT, "mp4: not open"), VIDEO_ERR_ARG;
    *vp = NULL;
    char eb[128];
    int rc = mp4_encode(v, NULL, e);
    if (rc == VIDEO_OK) {
        int r = av_write_trailer(v->oc); /* faststart: moov moved before mdat here */
        if (r < 0) {
            sl_seterr(e, SL_ERR_UNAVAILABLE, "%s: finishing the MP4 failed: %s", v->tmp,
                      averr(r, eb, sizeof eb));
            rc = VIDEO_ERR_IO;
        }
    }
    if (rc == VIDEO_OK) {
        int r = avio_closep(&v->oc->pb);
        if (r < 0) {
            sl_seterr(e, SL_ERR_UNAVAILABLE, "%s: %s", v->tmp, averr(r, eb, sizeof eb));
            rc = VIDEO_ERR_IO;
        }
    }
    if (rc == VIDEO_OK && rename(v->tmp, v->path) != 0) {
        sl_seterr(e, SL_ERR_UNAVAILABLE, "%s: rename failed: %s", v->path, strerror(errno));
        rc = VIDEO_ERR_IO;
    }
    if (rc == VIDEO_OK && bytes) {
        FILE *f = fopen(v->path, "rb");
        *bytes = 0;
        if (f) {
            if (fseek(f, 0, SEEK_END) == 0) {
                long n = ftell(f);
                *bytes = n > 0 ? (size_t)n : 0;
            }
            fclose(f);
        }
    }
    mp4_free(v, rc != VIDEO_OK);
    return rc;
}

void video_mp4_abort(video_mp4 **vp)
{
    if (!vp || !*vp) return;
    mp4_free(*vp, 1);
    *vp = NULL;
}

/* }==================================================================== */

/* {====================================================================
** GIF
** ===================================================================== */

struct video_gif {
    video_gif_opts o;
    int kw, kh;              /* kept frame size */
    int keep_every;          /* keep source frames k with k % keep_every == 0 */
    long seen;
    unsigned char *store;    /* kept frames, BGRA kw x kh each */
    int nkept, cap;
    struct SwsContext *sws;
};

static int even_down(double x)
{
    int v = (int)floor(x);
    v &= ~1;
    return v < 16 ? 16 : v;
}

video_gif *video_gif_open(const video_gif_opts *o, sl_err *e)
{
    pthread_once(&log_once, log_init);
    if (!o || o->src_w < 16 || o->src_h < 16 || !(o->src_fps > 0) || o->max_bytes == 0) {
        sl_seterr(e, SL_EXIT_INPUT, "gif: bad options");
        return NULL;
    }
    video_gif *g = calloc(1, sizeof *g);
    if (!g) return sl_seterr(e, SL_ERR_UNAVAILABLE, "gif: out of memory"), NULL;
    g->o = *o;
    double fps = o->fps > 0 ? fmin(o->fps, o->src_fps) : fmin(15, o->src_fps);
    int w = o->width > 0 ? o->width : 640;
    if (w > o->src_w) w = o->src_w;
    g->keep_every = (int)lround(o->src_fps / fps);
    if (g->keep_every < 1) g->keep_every = 1;
    g->kw = even_down(w);
    g->kh = even_down((double)o->src_h * g->kw / o->src_w);
    g->sws = sws_getContext(o->src_w, o->src_h, AV_PIX_FMT_BGRA, g->kw, g->kh, AV_PIX_FMT_BGRA,
                            SWS_AREA, NULL, NULL, NULL);
    if (!g->sws) {
        sl_seterr(e, SL_ERR_UNAVAILABLE, "gif: libswscale cannot scale %dx%d to %dx%d", o->src_w,
                  o->src_h, g->kw, g->kh);
        free(g);
        return NULL;
    }
    return g;
}

int video_gif_add(video_gif *g, const unsigned char *bgra, size_t stride, sl_err *e)
{
    if (!g || !bgra) return sl_seterr(e, SL_EXIT_INPUT, "gif: no frame"), VIDEO_ERR_ARG;
    long k = g->seen++;
    if (k % g->keep_every) return VIDEO_OK;
    size_t fsz = (size_t)g->kw * g->kh * 4;
    size_t limit = g->o.max_store_bytes ? g->o.max_store_bytes : (size_t)256 << 20;
    if ((size_t)(g->nkept + 1) * fsz > limit) {
        /* over the memory budget: keep every other frame of what we have */
        int j = 0;
        for (int i = 0; i < g->nkept; i += 2, j++)
            memmove(g->store + (size_t)j * fsz, g->store + (size_t)i * fsz, fsz);
        g->nkept = j;
        g->keep_every *= 2;
        if (k % g->keep_every) return VIDEO_OK;
    }
    if (g->nkept == g->cap) {
        g->cap = g->cap ? 2 * g->cap : 64;
        g->store = sl_reallocarray(g->store, (size_t)g->cap, fsz);
    }
    uint8_t *dst[4] = {g->store + (size_t)g->nkept * fsz, NULL, NULL, NULL};
    int dsts[4] = {g->kw * 4, 0, 0, 0};
    const uint8_t *src[4] = {bgra, NULL, NULL, NULL};
    int srcs[4] = {(int)stride, 0, 0, 0};
    sws_scale(g->sws, src, srcs, 0, g->o.src_h, dst, dsts);
    g->nkept++;
    return VIDEO_OK;
}

/* One attempt: every `step`-th kept frame, scaled to w x h, palettegen +
** paletteuse, GIF encoder and muxer into memory; *out and *outn get the file. */
static int gif_encode(video_gif *g, int step, int w, int h, uint8_t **out, int *outn, sl_err *e)
{
    char eb[128], args[256], desc[512];
    int rc = 0, ret = VIDEO_ERR_ENC;
    AVFilterGraph *fg = avfilter_graph_alloc();
    AVFilterContext *src = NULL, *sink = NULL;
    AVFilterInOut *ins = avfilter_inout_alloc(), *outs = avfilter_inout_alloc();
    AVFormatContext *oc = NULL;
    AVCodecContext *cc = NULL;
    AVFrame *in = av_frame_alloc(), *pf = av_frame_alloc();
    AVPacket *pkt = av_packet_alloc();
    AVStream *st = NULL;
    AVRational src_fr = av_d2q(g->o.src_fps, 100000);
    AVRational tb = av_mul_q(av_inv_q(src_fr), (AVRational){g->keep_every * step, 1});
    *out = NULL;
    *outn = 0;
    if (!fg || !ins || !outs || !in || !pf || !pkt) {
        sl_seterr(e, SL_ERR_UNAVAILABLE, "gif: out of memory");
        goto done;
    }
    snprintf(args, sizeof args, "video_size=%dx%d:pix_fmt=%d:time_base=%d/%d:pixel_aspect=1/1",
             g->kw, g->kh, AV_PIX_FMT_BGRA, tb.num, tb.den);
    rc = avfilter_graph_create_filter(&src, avfilter_get_by_name("buffer"), "in", args, NULL, fg);
    if (rc >= 0)
        rc = avfilter_graph_create_filter(&sink, avfilter_get_by_name("buffersink"), "out", NULL,
                                          NULL, fg);
    if (rc < 0) {
        sl_seterr(e, SL_ERR_UNAVAILABLE, "gif: libavfilter: %s", averr(rc, eb, sizeof eb));
        goto done;
    }
    snprintf(desc, sizeof desc,
             "scale=%d:%d:flags=area,split[a][b];[a]palettegen=stats_mode=full[p];"
             "[b][p]paletteuse=dither=bayer:bayer_scale=3:diff_mode=rectangle",
             w, h);
    outs->name = av_strdup("in");
    outs->filter_ctx = src;
    outs->pad_idx = 0;
    outs->next = NULL;
    ins->name = av_strdup("out");
    ins->filter_ctx = sink;
    ins->pad_idx = 0;
    ins->next = NULL;
    rc = avfilter_graph_parse_ptr(fg, desc, &ins, &outs, NULL);
    if (rc >= 0) rc = avfilter_graph_config(fg, NULL);
    if (rc < 0) {
        sl_seterr(e, SL_ERR_UNAVAILABLE, "gif: libavfilter graph '%s': %s (needs palettegen and "
                  "paletteuse: Debian libavfilter8)", desc, averr(rc, eb, sizeof eb));
        goto done;
    }
    const AVCodec *gc = avcodec_find_encoder(AV_CODEC_ID_GIF);
    if (!gc) {
        sl_seterr(e, SL_ERR_UNAVAILABLE, "gif: libavcodec has no GIF encoder (Debian libavcodec59)");
        goto done;
    }
    rc = avformat_alloc_output_context2(&oc, NULL, "gif", NULL);
    if (rc < 0 || !oc) {
        sl_seterr(e, SL_ERR_UNAVAILABLE, "gif: libavformat has no GIF muxer");
        goto done;
    }
    st = avformat_new_stream(oc, NULL);
    cc = avcodec_alloc_context3(gc);
    if (!st || !cc) {
        sl_seterr(e, SL_ERR_UNAVAILABLE, "gif: out of memory");
        goto done;
    }
    cc->width = w;
    cc->height = h;
    cc->pix_fmt = AV_PIX_FMT_PAL8;
    cc->time_base = tb;
    rc = avcodec_open2(cc, gc, NULL);
    if (rc >= 0) rc = avcodec_parameters_from_context(st->codecpar, cc);
    if (rc >= 0) {
        st->time_base = tb;
        rc = avio_open_dyn_buf(&oc->pb);
    }
    if (rc >= 0) {
        AVDictionary *mo = NULL;
        av_dict_set(&mo, "loop", "0", 0);
        rc = avformat_write_header(oc, &mo);
        av_dict_free(&mo);
    }
    if (rc < 0) {
        sl_seterr(e, SL_ERR_UNAVAILABLE, "gif: %s", averr(rc, eb, sizeof eb));
        goto done;
    }
    size_t fsz = (size_t)g->kw * g->kh * 4;
    int64_t pts = 0;
    int nin = 0;
    for (int i = 0;; i += step) {
        int last = i >= g->nkept;
        if (!last) {
            in->format = AV_PIX_FMT_BGRA;
            in->width = g->kw;
            in->height = g->kh;
            in->data[0] = g->store + (size_t)i * fsz; /* borrowed: the graph copies it */
            in->linesize[0] = g->kw * 4;
            in->pts = pts++;
            rc = av_buffersrc_add_frame_flags(src, in, AV_BUFFERSRC_FLAG_KEEP_REF);
            in->data[0] = NULL;
            nin++;
        } else {
            rc = av_buffersrc_add_frame_flags(src, NULL, 0);
        }
        if (rc < 0) break;
        for (;;) {
            rc = av_buffersink_get_frame(sink, pf);
            if (rc == AVERROR(EAGAIN) || rc == AVERROR_EOF) { rc = 0; break; }
            if (rc < 0) break;
            rc = avcodec_send_frame(cc, pf);
            av_frame_unref(pf);
            while (rc >= 0) {
                rc = avcodec_receive_packet(cc, pkt);
                if (rc < 0) break;
                if (pkt->duration <= 0) pkt->duration = 1;
                av_packet_rescale_ts(pkt, cc->time_base, st->time_base);
                pkt->stream_index = st->index;
                rc = av_interleaved_write_frame(oc, pkt);
            }
            if (rc == AVERROR(EAGAIN)) rc = 0;
            if (rc < 0) break;
        }
        if (rc < 0 || last) break;
    }
    if (rc >= 0) {
        rc = avcodec_send_frame(cc, NULL);
        while (rc >= 0) {
            rc = avcodec_receive_packet(cc, pkt);
            if (rc < 0) break;
            if (pkt->duration <= 0) pkt->duration = 1;
            av_packet_rescale_ts(pkt, cc->time_base, st->time_base);
            pkt->stream_index = st->index;
            rc = av_interleaved_write_frame(oc, pkt);
        }
        if (rc == AVERROR_EOF) rc = 0;
    }
    if (rc >= 0) rc = av_write_trailer(oc);
    if (rc < 0) {
        sl_seterr(e, SL_ERR_UNAVAILABLE, "gif: encoding failed: %s", averr(rc, eb, sizeof eb));
        goto done;
    }
    *outn = avio_close_dyn_buf(oc->pb, out);
    oc->pb = NULL;
    (void)nin;
    ret = VIDEO_OK;
done:
    if (oc && oc->pb) {
        uint8_t *junk = NULL;
        avio_close_dyn_buf(oc->pb, &junk);
        av_free(junk);
        oc->pb = NULL;
    }
    avformat_free_context(oc);
    avcodec_free_context(&cc);
    avfilter_inout_free(&ins);
    avfilter_inout_free(&outs);
    avfilter_graph_free(&fg);
    av_frame_free(&in);
    av_frame_free(&pf);
    av_packet_free(&pkt);
    return ret;
}

int video_gif_close(video_gif **gp, const char *path, video_gif_result *r, sl_err *e)
{
    video_gif *g = gp ? *gp : NULL;
    if (!g) return sl_seterr(e, SL_EXIT_INPUT, "gif: not open"), VIDEO_ERR_ARG;
    *gp = NULL;
    video_gif_result res;
    memset(&res, 0, sizeof res);
    int rc = VIDEO_OK, step = 1, w = g->kw, h = g->kh;
    double base_fps = g->o.src_fps / g->keep_every;
    size_t cap = g->o.max_bytes;
    char *choice = res.choice;
    size_t cn = sizeof res.choice;
    snprintf(choice, cn, "%dx%d at %.3g frames/s", w, h, base_fps);
    if (g->nkept == 0) {
        sl_seterr(e, SL_EXIT_INPUT, "gif: no frames");
        rc = VIDEO_ERR_ARG;
        goto done;
    }
    for (int attempt = 1; attempt <= 8; attempt++) {
        uint8_t *buf = NULL;
        int n = 0;
        rc = gif_encode(g, step, w, h, &buf, &n, e);
        if (rc != VIDEO_OK) goto done;
        res.attempts = attempt;
        if (n > 0 && (size_t)n <= cap) {
            if (sl_write_file_atomic(path, buf, (size_t)n, e) != 0) rc = VIDEO_ERR_IO;
            res.width = w;
            res.height = h;
            res.fps = base_fps / step;
            res.frames = (g->nkept + step - 1) / step;
            res.bytes = (size_t)n;
            size_t l = strlen(choice);
            snprintf(choice + l, cn - l, "%s: %.2f MB under the %.2f MB cap",
                     attempt == 1 ? "" : " (final)", n / 1048576.0, cap / 1048576.0);
            av_free(buf);
            goto done;
        }
        av_free(buf);
        double ratio = (double)n / (double)cap;
        size_t l = strlen(choice);
        /* lower the rate first (motion stays readable down to 5 frames/s), then the size */
        if (base_fps / (2 * step) >= 5) {
            step *= 2;
            snprintf(choice + l, cn - l, " = %.2f MB > cap; %.3g frames/s", n / 1048576.0,
                     base_fps / step);
        } else {
            double f = sqrt(1 / ratio) * 0.9;
            int nw = even_down(w * f), nh = even_down(h * f);
            if (nw >= w) nw = even_down(w - 2);
            if (nh >= h) nh = even_down(h - 2);
            if (nw <= 16 || nh <= 16) break;
            w = nw;
            h = nh;
            snprintf(choice + l, cn - l, " = %.2f MB > cap; %dx%d", n / 1048576.0, w, h);
        }
    }
    rc = VIDEO_ERR_CAP;
    sl_seterr(e, SL_EXIT_INPUT, "animation.gif_max_mb: the GIF does not fit in %.2f MB even "
              "at %dx%d, %.3g frames/s (%s); raise animation.gif_max_mb or shorten the window",
              cap / 1048576.0, w, h, base_fps / step, choice);
done:
    if (r) *r = res;
    sws_freeContext(g->sws);
    free(g->store);
    free(g);
    return rc;
}

void video_gif_abort(video_gif **gp)
{
    if (!gp || !*gp) return;
    sws_freeContext((*gp)->sws);
    free((*gp)->store);
    free(*gp);
    *gp = NULL;
}

/* }==================================================================== */
