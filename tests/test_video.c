/*
** test_video.c -- the presentation outputs of the animation (render/video.c
** through render/anim_run.c): gearset.mp4, gearset.gif, poster.png.
**
** Synthetic runs (the prescribed upshift of anim_synth_upshift at 10..12 s,
** as in test_anim_run.c) are animated, and the files are checked with the
** Debian `ffmpeg` tools, as a user's player would read them:
**   - ffprobe: codec h264, pix_fmt yuv420p, the configured size and rate, a
**     duration of frames / fps within one frame; moov before mdat (faststart,
**     read from the top-level boxes here);
**   - chapters: one per shift, at title_s + (shift start - window start) /
**     time_scale, for the single shift of metrics.json's shift_start_s and for
**     a three-shift `shifts` list;
**   - a frame decoded by ffmpeg at a known time equals the renderer's own
**     frame (frames = png) within RMS 6, and is closer to it than to the
**     neighbouring frames (so the timing is exact, not just close);
**   - poster.png is the frame at poster_t; the GIF opens, is under its cap,
**     and a small cap makes it lower the rate or size;
**   - bad input: unknown format, sizes (odd rounds with a note, above the cap,
**     malformed), a missing encoder, poster_t outside the window -- each a
**     "FILE:LINE: animation.KEY: message" with SL_EXIT_INPUT, and through the
**     command line exit 2 (--size too).
** Without ffprobe the suite fails naming the package (a `test` package of
** scripts/packages.txt, which make test and .ci/run install).
*/
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "testutil.h"

#include "anim.h"
#include "anim_run.h"
#include "imgdiff.h"

static void write_text(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

/* A run directory with one case "baseline": trajectory, tooth data, [shift],
** the run's scenario.ini with `anim_section`, a manifest, and metrics.json
** (`metrics`, may be NULL). Caller frees the returned path. */
static char *make_run(const char *anim_section, const char *metrics)
{
    char d[256];
    assert_int_equal(tu_mkdtemp(d, sizeof d, "test_video"), 0);
    char *dir = strdup(d);
    char path[512];
    snprintf(path, sizeof path, "%s/cases/baseline", dir);
    sl_err e = {0};
    assert_int_equal(sl_mkdirs(path, &e), 0);
    snprintf(path, sizeof path, "%s/cases/baseline/scenario.ini", dir);
    write_text(path, "[gear]\nz_sun = 54\nz_p1 = 21\nz_p2 = 19\nz_ring = 108\nplanets = 3\n"
                     "module_mm = 2\npressure_angle_deg = 20\nface_width_mm = 20\n"
                     "[shift]\nstart = 10\nduration = 2\n");
    anim_gears g;
    anim_gears_default(&g);
    anim_synth s;
    anim_synth_upshift(&s, &g, 13, 0.01, 10, 2);
    snprintf(path, sizeof path, "%s/cases/baseline/trajectory.csv", dir);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fprintf(f, "time_s,sun_rad_s,planet1_rad_s,planet2_rad_s,carrier_rad_s,ring_rad_s,"
               "output_rad_s,clutch_slip_rad_s,clutch_torque_Nm\n");
    const anim_track *t = &s.track;
    for (size_t i = 0; i < t->n; i++)
        fprintf(f, "%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g\n", t->t[i], t->sun[i],
                t->planet1[i], t->planet2[i], t->carrier[i], t->ring[i], t->output[i],
                t->slip[i], t->clutch_torque[i]);
    fclose(f);
    anim_synth_free(&s);
    if (metrics) {
        snprintf(path, sizeof path, "%s/cases/baseline/metrics.json", dir);
        write_text(path, metrics);
    }
    snprintf(path, sizeof path, "%s/scenario.ini", dir);
    char text[2048];
    snprintf(text, sizeof text, "[scenario]\nname = t\n[report]\ntitle = Video test\n\n%s",
             anim_section);
    write_text(path, text);
    snprintf(path, sizeof path, "%s/manifest.json", dir);
    write_text(path, "{\"tool\": \"shiftlab\", \"scenario_name\": \"t\", \"scenario_hash\": "
                     "\"0123abcd\", \"cases\": [{\"id\": \"baseline\", \"status\": \"ok\"}]}\n");
    return dir;
}

/* ffprobe and ffmpeg are a `test` package (scripts/packages.txt): without them
** the suite fails, naming the package, instead of skipping. */
static int have_ffmpeg(void)
{
    if (tu_sh("command -v ffprobe >/dev/null 2>&1 && command -v ffmpeg >/dev/null 2>&1") == 0)
        return 1;
    fail_msg("ffprobe/ffmpeg not installed: apt-get install ffmpeg (scripts/packages.txt)");
    return 0;
}

static long file_size(const char *path)
{
    struct stat sb;
    return stat(path, &sb) == 0 ? (long)sb.st_size : -1;
}

/* Offsets of the first top-level boxes `a` and `b` of an MP4 (walking the box
** sizes from the start, as a streaming player does). */
static void box_offsets(const char *path, const char *a, long *oa, const char *b, long *ob)
{
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    *oa = *ob = -1;
    long pos = 0;
    unsigned char h[16];
    while (fseek(f, pos, SEEK_SET) == 0 && fread(h, 1, 8, f) == 8) {
        uint64_t sz = (uint64_t)h[0] << 24 | (uint64_t)h[1] << 16 | (uint64_t)h[2] << 8 | h[3];
        if (sz == 1) {
            if (fread(h + 8, 1, 8, f) != 8) break;
            sz = 0;
            for (int i = 8; i < 16; i++) sz = sz << 8 | h[i];
        }
        if (memcmp(h + 4, a, 4) == 0 && *oa < 0) *oa = pos;
        if (memcmp(h + 4, b, 4) == 0 && *ob < 0) *ob = pos;
        if (sz < 8) break;
        pos += (long)sz;
    }
    fclose(f);
}

/* Chapter starts (s) and titles from ffprobe; returns the count. */
static int chapters(const char *mp4, double *start, char titles[][32], int max)
{
    char *out = tu_out("ffprobe -v error -show_chapters -of compact=p=0:nk=0 '%s'", mp4);
    int n = 0;
    for (const char *p = out; (p = strstr(p, "start_time=")) && n < max; n++) {
        start[n] = atof(p + 11);
        const char *t = strstr(p, "tag:title=");
        titles[n][0] = 0;
        if (t) {
            size_t i = 0;
            t += 10;
            while (t[i] && t[i] != '\n' && t[i] != '|' && i < 31) {
                titles[n][i] = t[i];
                i++;
            }
            titles[n][i] = 0;
        }
        p++;
    }
    free(out);
    return n;
}

/* {====================================================================
** One run with every output (640x360, 10 fps, window 9..13 s at 0.4 simulated
** s per video s: 101 frames, 1 s title card = 10 frames)
** ===================================================================== */

static char *g_dir;
static anim_stats g_st;

static int setup_main(void **state)
{
    (void)state;
    g_dir = make_run("[animation]\nstart = 9\nend = 13\nfps = 10\ntime_scale = 0.4\n"
                     "size = 640x360\nvideo = webp, mp4, gif\nframes = png\ntitle_s = 1\n"
                     "poster_t = 11\n",
                     "{\"case\": \"baseline\", \"shift_start_s\": 10, \"lockup_time_s\": 12}\n");
    anim_run_opts o = {0};
    o.quiet = 1;
    sl_err e = {0};
    if (anim_from_run(g_dir, NULL, &o, &g_st, &e) != ANIM_OK) {
        fprintf(stderr, "setup: %s\n", e.msg);
        return -1;
    }
    return 0;
}

static int teardown_main(void **state)
{
    (void)state;
    if (g_dir) tu_rmrf(g_dir);
    free(g_dir);
    return 0;
}

static void test_mp4_probe(void **state)
{
    (void)state;
    have_ffmpeg();
    assert_int_equal(g_st.frames, 101);
    assert_int_equal(g_st.title_frames, 10);
    assert_int_equal(g_st.mp4_frames, 111);
    char mp4[600];
    snprintf(mp4, sizeof mp4, "%s/animation/gearset.mp4", g_dir);
    assert_int_equal(file_size(mp4), (long)g_st.mp4_bytes);
    char *out = tu_out("ffprobe -v error -select_streams v:0 -count_packets -show_streams '%s'",
                       mp4);
    assert_string_equal(tu_probe_val(out, "codec_name"), "h264");
    assert_string_equal(tu_probe_val(out, "pix_fmt"), "yuv420p");
    assert_string_equal(tu_probe_val(out, "width"), "640");
    assert_string_equal(tu_probe_val(out, "height"), "360");
    assert_string_equal(tu_probe_val(out, "r_frame_rate"), "10/1");
    assert_string_equal(tu_probe_val(out, "avg_frame_rate"), "10/1");
    assert_int_equal(atoi(tu_probe_val(out, "nb_read_packets")), 111);
    double dur = atof(tu_probe_val(out, "duration"));
    if (!(fabs(dur - 111 / 10.0) <= 1 / 10.0))
        fail_msg("duration %g s, want %g s within one frame", dur, 111 / 10.0);
    free(out);
    long moov, mdat;
    box_offsets(mp4, "moov", &moov, "mdat", &mdat);
    assert_true(moov > 0 && mdat > 0);
    if (!(moov < mdat)) fail_msg("moov at %ld after mdat at %ld: not faststart", moov, mdat);
}

static void test_mp4_chapter_single(void **state)
{
    (void)state;
    have_ffmpeg();
    char mp4[600];
    snprintf(mp4, sizeof mp4, "%s/animation/gearset.mp4", g_dir);
    double st[8];
    char ti[8][32];
    int n = chapters(mp4, st, ti, 8);
    /* a lead-in chapter from 0 (title card), then the shift at 1 + (10 - 9) / 0.4 s */
    assert_int_equal(n, 2);
    assert_string_equal(ti[0], "start");
    assert_true(fabs(st[0]) < 1e-3);
    assert_string_equal(ti[1], "1\xe2\x86\x92" "2");
    if (!(fabs(st[1] - 3.5) <= 1e-3)) fail_msg("chapter 1->2 at %g s, want 3.5 s", st[1]);
}

/* RMS between the MP4 decoded at frame k and the renderer's frame_<j>.png.
** `ffmpeg -ss T` drops the frames whose timestamp is before T and returns the
** next one, so frame k (shown from (10 + k) / 10 s) is asked for half a frame
** before it starts. */
static double decoded_rms(int k, int j)
{
    char png[700], ref[700], cmd_dir[600];
    snprintf(cmd_dir, sizeof cmd_dir, "%s/animation", g_dir);
    snprintf(png, sizeof png, "%s/dec_%04d.png", cmd_dir, k);
    double t = (10 + k - 0.5) / 10.0; /* 10 title frames come first */
    int rc = tu_sh("ffmpeg -v error -y -ss %.4f -i '%s/gearset.mp4' -frames:v 1 '%s'", t,
                   cmd_dir, png);
    assert_int_equal(rc, 0);
    snprintf(ref, sizeof ref, "%s/frames/frame_%04d.png", cmd_dir, j);
    img_rgba a = {0}, b = {0};
    sl_err e = {0};
    if (img_load_png(png, &a, &e) != 0) fail_msg("%s", e.msg);
    if (img_load_png(ref, &b, &e) != 0) fail_msg("%s", e.msg);
    assert_int_equal(a.w, b.w);
    assert_int_equal(a.h, b.h);
    double r = img_rms(&a, &b);
    img_free(&a);
    img_free(&b);
    return r;
}

static void test_mp4_frame_rms(void **state)
{
    (void)state;
    have_ffmpeg();
    const int ks[3] = {5, 40, 90};
    for (int i = 0; i < 3; i++) {
        double same = decoded_rms(ks[i], ks[i]);
        double before = decoded_rms(ks[i], ks[i] - 1), after = decoded_rms(ks[i], ks[i] + 1);
        fprintf(stderr, "test_mp4_frame_rms: frame %d: RMS %.2f against its own frame, %.2f / "
                        "%.2f against the frames before / after\n", ks[i], same, before, after);
        if (!(same <= 6)) fail_msg("frame %d: RMS %.2f > 6", ks[i], same);
        if (!(same < before && same < after))
            fail_msg("frame %d: the decoded frame is not the rendered one (RMS %.2f; %.2f and "
                     "%.2f for its neighbours)", ks[i], same, before, after);
    }
}

static void test_poster(void **state)
{
    (void)state;
    /* poster_t = 11 s: frame (11 - 9) * 10 / 0.4 = 50, the same pixels */
    char a[600], b[600];
    snprintf(a, sizeof a, "%s/animation/poster.png", g_dir);
    snprintf(b, sizeof b, "%s/animation/frames/frame_0050.png", g_dir);
    img_rgba x = {0}, y = {0};
    sl_err e = {0};
    if (img_load_png(a, &x, &e) != 0) fail_msg("%s", e.msg);
    if (img_load_png(b, &y, &e) != 0) fail_msg("%s", e.msg);
    assert_int_equal(x.w, 640);
    assert_true(img_rms(&x, &y) == 0);
    img_free(&x);
    img_free(&y);
    assert_int_equal(file_size(a), (long)g_st.poster_bytes);
}

static void test_gif(void **state)
{
    (void)state;
    have_ffmpeg();
    char gif[600];
    snprintf(gif, sizeof gif, "%s/animation/gearset.gif", g_dir);
    long sz = file_size(gif);
    assert_true(sz > 0 && sz <= 8L * 1048576);
    assert_int_equal(sz, (long)g_st.gif_bytes);
    char *out = tu_out("ffprobe -v error -count_frames -show_streams '%s'", gif);
    assert_string_equal(tu_probe_val(out, "codec_name"), "gif");
    assert_int_equal(atoi(tu_probe_val(out, "width")), g_st.gif_width);
    assert_int_equal(atoi(tu_probe_val(out, "height")), g_st.gif_height);
    assert_true(g_st.gif_width <= 640 && g_st.gif_width >= 16);
    int nf = atoi(tu_probe_val(out, "nb_read_frames"));
    /* 101 frames at 10 fps shown at the GIF rate (<= 10 fps) */
    assert_true(nf >= 2 && nf <= 101);
    free(out);
    assert_non_null(strstr(g_st.gif_choice, "under the 8.00 MB cap"));
}

/* }==================================================================== */

static void test_gif_cap(void **state)
{
    (void)state;
    have_ffmpeg();
    /* 30 KB for ~100 frames of 320x180: the first attempt is far over, so the
    ** rate and then the size come down until it fits */
    char *dir = make_run("[animation]\nstart = 9\nend = 13\nfps = 10\ntime_scale = 0.4\n"
                         "size = 320x180\nvideo = gif\ngif_max_mb = 0.03\n", NULL);
    anim_run_opts o = {0};
    o.quiet = 1;
    anim_stats st;
    sl_err e = {0};
    int rc = anim_from_run(dir, NULL, &o, &st, &e);
    char gif[600];
    snprintf(gif, sizeof gif, "%s/animation/gearset.gif", dir);
    if (rc == ANIM_OK) {
        fprintf(stderr, "test_gif_cap: %s\n", st.gif_choice);
        long sz = file_size(gif);
        assert_true(sz > 0 && sz <= (long)(0.03 * 1048576));
        assert_non_null(strstr(st.gif_choice, "> cap")); /* something was lowered */
        assert_true(st.gif_fps < 10 || st.gif_width < 320);
    } else {
        /* the smallest attempt did not fit: an input error naming the key, no file */
        assert_int_equal(e.code, SL_EXIT_INPUT);
        assert_non_null(strstr(e.msg, "animation.gif_max_mb"));
        assert_int_equal(file_size(gif), -1);
    }
    /* the MP4 and WebP were not asked for */
    snprintf(gif, sizeof gif, "%s/animation/gearset.mp4", dir);
    assert_int_equal(file_size(gif), -1);
    tu_rmrf(dir);
    free(dir);
}

static void test_multi_shift_chapters(void **state)
{
    (void)state;
    have_ffmpeg();
    /* three shifts from a `shifts` list (the multi-shift runs of the
    ** transmissions work write gear names as strings and lockup_s; numbers
    ** and end_s are read too): default window 9.5 - 2 = 7.5 .. min(13, 12.5 + 2)
    ** = 13 s, 10 video s, so time_scale 0.55 */
    char *dir = make_run("[animation]\nfps = 5\nsize = 160x90\nvideo = mp4\n",
                         "{\"case\": \"baseline\", \"shift_start_s\": 9.5, \"shifts\": [\n"
                         "  {\"from\": 1, \"to\": 2, \"start_s\": 9.5, \"end_s\": 10.2},\n"
                         "  {\"from\": \"2\", \"to\": \"3\", \"start_s\": 10.8, \"lockup_s\": 11.4},\n"
                         "  {\"from\": 3, \"to\": 4, \"start_s\": 12.0, \"end_s\": 12.5}\n"
                         "]}\n");
    anim_run_opts o = {0};
    o.quiet = 1;
    anim_stats st;
    sl_err e = {0};
    if (anim_from_run(dir, NULL, &o, &st, &e) != ANIM_OK) fail_msg("%s", e.msg);
    assert_true(fabs(st.time_scale - 0.55) < 1e-9);
    char mp4[600];
    snprintf(mp4, sizeof mp4, "%s/animation/gearset.mp4", dir);
    double cs[8];
    char ti[8][32];
    int n = chapters(mp4, cs, ti, 8);
    static const double at[3] = {9.5, 10.8, 12.0};
    static const char *names[3] = {"1\xe2\x86\x92" "2", "2\xe2\x86\x92" "3",
                                   "3\xe2\x86\x92" "4"};
    int shifts = 0;
    for (int i = 0; i < n; i++) {
        if (!strstr(ti[i], "\xe2\x86\x92")) continue;
        assert_true(shifts < 3);
        assert_string_equal(ti[i], names[shifts]);
        /* the default title card: 1.5 s rounded to whole frames (8 at 5 fps) */
        assert_true(fabs(st.title_s - 1.6) < 1e-9);
        double want = st.title_s + (at[shifts] - 7.5) / 0.55;
        if (!(fabs(cs[i] - want) <= 1e-3))
            fail_msg("chapter %s at %g s, want %g s", ti[i], cs[i], want);
        shifts++;
    }
    assert_int_equal(shifts, 3); /* one chapter per shift */
    tu_rmrf(dir);
    free(dir);
}

static void expect_error(const char *section, const char *want)
{
    char *dir = make_run(section, NULL);
    anim_run_opts o = {0};
    o.quiet = 1;
    sl_err e = {0};
    int rc = anim_from_run(dir, "baseline", &o, NULL, &e);
    if (rc == ANIM_OK || e.code != SL_EXIT_INPUT || !strstr(e.msg, want))
        fail_msg("section '%s': rc %d code %d msg '%s', want '%s'", section, rc, e.code, e.msg,
                 want);
    /* nothing half-written */
    char p[600];
    snprintf(p, sizeof p, "%s/animation/gearset.mp4", dir);
    assert_int_equal(file_size(p), -1);
    tu_rmrf(dir);
    free(dir);
}

static void test_bad_input(void **state)
{
    (void)state;
    /* the [animation] header is on line 6 of the generated scenario.ini */
    expect_error("[animation]\nvideo = webp, webm\n",
                 "scenario.ini:7: animation.video: unknown format 'webm' (known: webp, mp4, gif)");
    expect_error("[animation]\nsize = 1280x\n", "scenario.ini:7: animation.size: '1280x' is not WxH");
    expect_error("[animation]\nsize = 9000x100\n", "animation.size: '9000x100' must be WxH within");
    expect_error("[animation]\nsize = 1920x1080\nmax_pixels = 1000000\n",
                 "scenario.ini:7: animation.size: 1920x1080 = 2073600 pixels is above "
                 "animation.max_pixels = 1000000");
    expect_error("[animation]\nsize = 3840x2160\nwidth = 7680\nheight = 4320\n",
                 "animation.size: 7680x4320 = 33177600 pixels is above animation.max_pixels = "
                 "8294400");
    expect_error("[animation]\nencoder = nonexistent264\n",
                 "scenario.ini: animation.video: mp4 needs the H.264 encoder 'nonexistent264'");
    expect_error("[animation]\nvideo = mp4\nencoder = nonexistent264\n",
                 "libx264-164");
    expect_error("[animation]\nposter_t = 2\n", "scenario.ini:7: animation.poster_t: 2 s lies "
                 "outside the animation window");
    expect_error("[animation]\nframes = jpg\n", "animation.frames: 'jpg' must be png or none");
    expect_error("[animation]\ncrf = 60\n", "animation.crf: '60' is not an integer in [0, 51]");
    expect_error("[animation]\npreset = fastest\n", "animation.preset: unknown x264 preset");
    expect_error("[animation]\ngif_max_mb = 0\n", "animation.gif_max_mb: 0 is outside");
    expect_error("[animation]\ntitle_s = -1\n", "animation.title_s: -1 is outside [0, 10]");
    expect_error("[animation]\nantialias = smaa\n",
                 "scenario.ini:7: animation.antialias: unknown mode 'smaa' (fxaa, msaa4 or none)");
    expect_error("[animation]\nmsaa = 4\nantialias = fxaa\n",
                 "scenario.ini:8: animation.antialias: give animation.antialias or "
                 "animation.msaa, not both (animation.msaa at line 7)");
    expect_error("[animation]\nmsaa = 3\n", "scenario.ini:7: animation.msaa: must be 1, 2 or 4");
}

static void test_odd_size_rounds(void **state)
{
    (void)state;
    have_ffmpeg();
    char *dir = make_run("[animation]\nstart = 11\nend = 12\nfps = 4\ntime_scale = 1\n"
                         "size = 161x91\nvideo = mp4\ntitle_s = 0\n", NULL);
    anim_run_opts o = {0};
    o.quiet = 1;
    anim_stats st;
    sl_err e = {0};
    if (anim_from_run(dir, NULL, &o, &st, &e) != ANIM_OK) fail_msg("%s", e.msg);
    assert_int_equal(st.width, 162);
    assert_int_equal(st.height, 92);
    assert_non_null(strstr(st.size_note, "animation.size: 161x91 rounded to 162x92"));
    char *out = tu_out("ffprobe -v error -select_streams v:0 -show_streams "
                       "'%s/animation/gearset.mp4'", dir);
    assert_string_equal(tu_probe_val(out, "width"), "162");
    assert_string_equal(tu_probe_val(out, "height"), "92");
    free(out);
    /* --size overrides the scenario through the command line and says so */
    int rc = tu_sh("%s animate '%s' --size 321x181 2>'%s/err.txt'", tu_tool(), dir, dir);
    assert_int_equal(rc, 0);
    out = tu_out("cat '%s/err.txt'", dir);
    assert_non_null(strstr(out, "--size: 321x181 rounded to 322x182"));
    free(out);
    out = tu_out("ffprobe -v error -select_streams v:0 -show_streams "
                 "'%s/animation/gearset.mp4'", dir);
    assert_string_equal(tu_probe_val(out, "width"), "322");
    assert_string_equal(tu_probe_val(out, "height"), "182");
    free(out);
    /* check says it before any run, naming the key (a --set key as --set) */
    out = tu_out("%s check scenarios/baseline.ini --set animation.size=641x361 2>&1; echo rc=$?",
                 tu_tool());
    if (!strstr(out, "shiftlab: note: --set animation.size: 641x361 rounded to 642x362") ||
        !strstr(out, "rc=0"))
        fail_msg("check: %s", out);
    free(out);
    /* bad --size and a missing encoder: exit 2 with the message */
    rc = tu_sh("%s animate '%s' --size 12x12 --quiet 2>'%s/err.txt'", tu_tool(), dir, dir);
    assert_int_equal(rc, 2);
    out = tu_out("cat '%s/err.txt'", dir);
    assert_non_null(strstr(out, "--size: '12x12' must be WxH within"));
    free(out);
    char p[600];
    snprintf(p, sizeof p, "%s/scenario.ini", dir);
    FILE *f = fopen(p, "a");
    assert_non_null(f);
    fputs("encoder = nonexistent264\n", f);
    fclose(f);
    rc = tu_sh("%s animate '%s' --quiet 2>'%s/err.txt'", tu_tool(), dir, dir);
    assert_int_equal(rc, 2);
    out = tu_out("cat '%s/err.txt'", dir);
    assert_non_null(strstr(out, "animation.video: mp4 needs the H.264 encoder 'nonexistent264'"));
    assert_non_null(strstr(out, "libx264-164"));
    free(out);
    tu_rmrf(dir);
    free(dir);
}

int main(void)
{
    /* one group (one cmocka summary for scripts/run-tests.sh); the first five
    ** read the run made by setup_main, the others make their own */
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_mp4_probe),
        cmocka_unit_test(test_mp4_chapter_single),
        cmocka_unit_test(test_mp4_frame_rms),
        cmocka_unit_test(test_poster),
        cmocka_unit_test(test_gif),
        cmocka_unit_test(test_gif_cap),
        cmocka_unit_test(test_multi_shift_chapters),
        cmocka_unit_test(test_bad_input),
        cmocka_unit_test(test_odd_size_rounds),
    };
    return cmocka_run_group_tests_name("video", tests, setup_main, teardown_main);
}
