/*
** test_trans_anim.c -- the video animation of a transmission run
** (render/trans_anim.c, render/trans_gl.c through anim.c's pipeline).
**
** One short ZF 8HP run (`shiftlab run zf8hp.ini` with two 0.5 s upshifts,
** 1->2 at 1 s and 2->3 at 2 s, to 3.2 s) is animated at 640x360, 20 frames/s,
** real time (the default for a run with shifts), with PNG frames, and read
** back as a player would:
**   - ffprobe: h264, yuv420p, 640x360, 20/1, frames = duration x fps within
**     one frame, the title card included; one chapter per shift in the
**     window with the titles "1->2", "2->3" (after a leading "start") at
**     title_s + (shift start - window start) / time_scale;
**   - a frame decoded by ffmpeg at a known time is the renderer's own frame
**     (RMS <= 6, and closer to it than to its neighbours);
**   - members follow shafts: on the 3D image at the rest pose the two suns
**     of shaft s12 (PS1.sun, PS2.sun) have the same colour, and the suns of
**     r2s3 and r3s4 differ; PS2.ring and PS3.sun (shaft r2s3) share a hue;
**   - the element tiles change colour across a shift: clutch E (oncoming in
**     1->2) is open before, slipping in the inertia phase and locked after;
**     clutch C (offgoing) goes from locked to open;
**   - the report of zf8hp.ini embeds the MP4 in <video controls poster=...>
**     with the WebP fallback, and headless Chromium decodes that video;
**   - bad input: animation.signal naming no column (did you mean), and
**     animation.signal on a study run, exit 2 with file:line;
**   - every [animation] key the parser knows is in `check --keys`.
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
#include "trans_anim.h"

#define FPS 20
#define TITLE_S 0.5
#define TITLE_FRAMES 10

static char g_dir[256];
static anim_stats g_st;

static int have_ffmpeg(void)
{
    if (tu_sh("command -v ffprobe >/dev/null 2>&1 && command -v ffmpeg >/dev/null 2>&1") == 0)
        return 1;
    fail_msg("ffprobe/ffmpeg not installed: apt-get install ffmpeg (scripts/packages.txt)");
    return 0;
}

static int setup(void **state)
{
    (void)state;
    if (tu_mkdtemp(g_dir, sizeof g_dir, "trans_anim") != 0) return -1;
    if (tu_sh("%s run scenarios/transmissions/zf8hp.ini -o %s --quiet --set sim.end=3.2 "
              "--set 'drive.shifts=1>2@1.0:0.5, 2>3@2.0:0.5' --set animation.size=640x360 "
              "--set animation.fps=%d --set animation.frames=png --set animation.title_s=%g",
              tu_tool(), g_dir, FPS, TITLE_S) != 0)
        return -1;
    anim_run_opts o = {0};
    o.quiet = 1;
    sl_err e = {0};
    if (anim_from_run(g_dir, NULL, &o, &g_st, &e) != ANIM_OK) {
        fprintf(stderr, "setup: %s\n", e.msg);
        return -1;
    }
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    tu_rmrf(g_dir);
    return 0;
}

/* The default window (0 .. 3.2 s: the first shift - 2 s clipped, the last
** lock-up + 2 s clipped) at real time: 3.2 x 20 + 1 = 65 frames. */
static void test_probe(void **state)
{
    (void)state;
    have_ffmpeg();
    assert_int_equal(g_st.frames, 65);
    assert_true(fabs(g_st.time_scale - 1) < 1e-12);
    assert_int_equal(g_st.title_frames, TITLE_FRAMES);
    char mp4[600];
    snprintf(mp4, sizeof mp4, "%s/animation/gearset.mp4", g_dir);
    char *out = tu_out("ffprobe -v error -select_streams v:0 -count_frames -show_streams '%s'",
                       mp4);
    assert_string_equal(tu_probe_val(out, "codec_name"), "h264");
    assert_string_equal(tu_probe_val(out, "pix_fmt"), "yuv420p");
    assert_string_equal(tu_probe_val(out, "width"), "640");
    assert_string_equal(tu_probe_val(out, "height"), "360");
    assert_string_equal(tu_probe_val(out, "r_frame_rate"), "20/1");
    int nf = atoi(tu_probe_val(out, "nb_read_frames"));
    double dur = atof(tu_probe_val(out, "duration"));
    free(out);
    assert_int_equal(nf, 65 + TITLE_FRAMES);
    if (!(fabs(nf - dur * FPS) <= 1))
        fail_msg("%d frames in %g s at %d frames/s: more than one frame apart", nf, dur, FPS);
}

static void test_chapters(void **state)
{
    (void)state;
    have_ffmpeg();
    char *out = tu_out("ffprobe -v error -show_chapters -of compact=p=0:nk=0 "
                       "'%s/animation/gearset.mp4'", g_dir);
    double st[8];
    char ti[8][32];
    int n = 0;
    for (const char *p = out; (p = strstr(p, "start_time=")) && n < 8; n++, p++) {
        st[n] = atof(p + 11);
        const char *t = strstr(p, "tag:title=");
        size_t i = 0;
        if (t)
            for (t += 10; t[i] && t[i] != '\n' && t[i] != '|' && i < 31; i++) ti[n][i] = t[i];
        ti[n][i] = 0;
    }
    free(out);
    assert_int_equal(n, 3);
    assert_string_equal(ti[0], "start");
    assert_string_equal(ti[1], "1\xe2\x86\x92" "2");
    assert_string_equal(ti[2], "2\xe2\x86\x92" "3");
    /* window start 0, real time: the shift at 1 s is at 0.5 + 1 video s */
    if (!(fabs(st[1] - (TITLE_S + 1.0)) < 1e-3)) fail_msg("1->2 at %g s", st[1]);
    if (!(fabs(st[2] - (TITLE_S + 2.0)) < 1e-3)) fail_msg("2->3 at %g s", st[2]);
    assert_int_equal(g_st.chapters, 3);
}

static double decoded_rms(int k, int j)
{
    char png[700], ref[700];
    snprintf(png, sizeof png, "%s/animation/dec_%04d.png", g_dir, k);
    /* frame k shows from (title frames + k) / fps; ask half a frame before */
    double t = (TITLE_FRAMES + k - 0.5) / FPS;
    assert_int_equal(tu_sh("ffmpeg -v error -y -ss %.4f -i '%s/animation/gearset.mp4' "
                           "-frames:v 1 '%s'", t, g_dir, png), 0);
    snprintf(ref, sizeof ref, "%s/animation/frames/frame_%04d.png", g_dir, j);
    img_rgba a = {0}, b = {0};
    sl_err e = {0};
    if (img_load_png(png, &a, &e) != 0) fail_msg("%s", e.msg);
    if (img_load_png(ref, &b, &e) != 0) fail_msg("%s", e.msg);
    double r = img_rms(&a, &b);
    img_free(&a);
    img_free(&b);
    return r;
}

static void test_frame_rms(void **state)
{
    (void)state;
    have_ffmpeg();
    const int ks[2] = {25, 50}; /* 1.25 s (inside 1->2) and 2.5 s */
    for (int i = 0; i < 2; i++) {
        double same = decoded_rms(ks[i], ks[i]);
        double before = decoded_rms(ks[i], ks[i] - 1), after = decoded_rms(ks[i], ks[i] + 1);
        fprintf(stderr, "test_frame_rms: frame %d: RMS %.2f (neighbours %.2f, %.2f)\n", ks[i],
                same, before, after);
        if (!(same <= 6)) fail_msg("frame %d: RMS %.2f > 6", ks[i], same);
        if (!(same < before && same < after))
            fail_msg("frame %d: RMS %.2f, not below its neighbours' %.2f / %.2f", ks[i], same,
                     before, after);
    }
}

/* Mean colour of the 3x3 pixels around (x, y) of a w-wide BGRA image. */
static void mean_rgb(const unsigned char *px, int w, double x, double y, double rgb[3])
{
    int cx = (int)x, cy = (int)y;
    rgb[0] = rgb[1] = rgb[2] = 0;
    for (int dy = -1; dy <= 1; dy++)
        for (int dx = -1; dx <= 1; dx++) {
            const unsigned char *q = px + ((size_t)(cy + dy) * w + (size_t)(cx + dx)) * 4;
            rgb[0] += q[2] / 9.0;
            rgb[1] += q[1] / 9.0;
            rgb[2] += q[0] / 9.0;
        }
}

static double dist3(const double a[3], const double b[3])
{
    return sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                (a[2] - b[2]) * (a[2] - b[2]));
}

/* Chromaticity distance: colours of one shaft differ in lighting only. */
static double chroma_dist(const double a[3], const double b[3])
{
    double sa = a[0] + a[1] + a[2] + 1e-9, sb = b[0] + b[1] + b[2] + 1e-9;
    double d = 0;
    for (int i = 0; i < 3; i++) d += fabs(a[i] / sa - b[i] / sb);
    return d;
}

static void test_member_colours(void **state)
{
    (void)state;
    char ini[600], traj[600];
    snprintf(ini, sizeof ini, "%s/cases/baseline/scenario.ini", g_dir);
    snprintf(traj, sizeof traj, "%s/cases/baseline/trajectory.csv", g_dir);
    sl_err e = {0};
    tranim *a = tranim_load(ini, traj, &e);
    if (!a) fail_msg("%s", e.msg);
    const int W = 640, H = 240;
    unsigned char *px = malloc((size_t)W * H * 4);
    static const char *names[5] = {"PS1.sun", "PS2.sun", "PS3.sun", "PS4.sun", "PS2.ring"};
    double rgb[5][3];
    for (int i = 0; i < 5; i++) {
        int m = tranim_member(a, names[i]);
        assert_true(m >= 0);
        double at[2];
        if (tranim_render_scene_only(a, W, H, 0, 0, 1, px, m, at, &e) != 0)
            fail_msg("%s", e.msg);
        assert_true(at[0] >= 1 && at[0] < W - 1 && at[1] >= 1 && at[1] < H - 1);
        mean_rgb(px, W, at[0], at[1], rgb[i]);
        fprintf(stderr, "test_member_colours: %s at (%.0f, %.0f): %.0f %.0f %.0f\n", names[i],
                at[0], at[1], rgb[i][0], rgb[i][1], rgb[i][2]);
    }
    free(px);
    tranim_free(&a);
    /* s12 = PS1.sun + PS2.sun: the same colour (the same face, lit alike) */
    if (!(dist3(rgb[0], rgb[1]) < 12))
        fail_msg("PS1.sun and PS2.sun (shaft s12) differ by %.1f", dist3(rgb[0], rgb[1]));
    /* r2s3 (PS3.sun) and r3s4 (PS4.sun) are different shafts */
    if (!(dist3(rgb[2], rgb[3]) > 60))
        fail_msg("PS3.sun and PS4.sun (shafts r2s3, r3s4) too alike: %.1f", dist3(rgb[2], rgb[3]));
    if (!(dist3(rgb[0], rgb[2]) > 60)) fail_msg("s12 and r2s3 too alike");
    /* r2s3 = PS2.ring + PS3.sun: a ring face and a sun face, one hue */
    if (!(chroma_dist(rgb[4], rgb[2]) < 0.08))
        fail_msg("PS2.ring and PS3.sun (shaft r2s3) differ in hue: %.3f",
                 chroma_dist(rgb[4], rgb[2]));
    if (!(chroma_dist(rgb[4], rgb[3]) > 0.2)) fail_msg("PS2.ring looks like shaft r3s4");
}

/* The state colour a tile shows: 0 open, 1 slipping, 2 locked, -1 none
** (the fill colours of trans_anim.c; most pixels of a tile are its fill). */
static int tile_state(const img_rgba *im, const tranim *a, int k)
{
    static const int FILL[3][3] = {{66, 71, 84}, {242, 148, 38}, {64, 179, 89}};
    double r[4];
    tranim_tile_rect(a, k, im->w, im->h, r);
    int count[3] = {0};
    for (int y = (int)r[1] + 1; y < (int)(r[1] + r[3]) - 1; y++)
        for (int x = (int)r[0] + 1; x < (int)(r[0] + r[2]) - 1; x++) {
            const unsigned char *q = im->px + ((size_t)y * im->w + x) * 4;
            for (int s = 0; s < 3; s++)
                if (abs(q[0] - FILL[s][0]) + abs(q[1] - FILL[s][1]) + abs(q[2] - FILL[s][2]) < 12)
                    count[s]++;
        }
    int best = -1, bc = 0;
    for (int s = 0; s < 3; s++)
        if (count[s] > bc) bc = count[s], best = s;
    return bc > (r[2] * r[3]) * 0.3 ? best : -1;
}

static void test_tiles_change(void **state)
{
    (void)state;
    char ini[600], traj[600];
    snprintf(ini, sizeof ini, "%s/cases/baseline/scenario.ini", g_dir);
    snprintf(traj, sizeof traj, "%s/cases/baseline/trajectory.csv", g_dir);
    sl_err e = {0};
    tranim *a = tranim_load(ini, traj, &e);
    if (!a) fail_msg("%s", e.msg);
    /* elements A B C D E are 0..4; 1->2 takes C off, E on (1 s .. ~1.5 s) */
    const int C = 2, E = 4;
    const struct { int frame, c, e; } want[3] = {{14, 2, 0}, {27, 0, 1}, {36, 0, 2}};
    for (int i = 0; i < 3; i++) {
        char p[700];
        snprintf(p, sizeof p, "%s/animation/frames/frame_%04d.png", g_dir, want[i].frame);
        img_rgba im = {0};
        if (img_load_png(p, &im, &e) != 0) fail_msg("%s", e.msg);
        int sc = tile_state(&im, a, C), se = tile_state(&im, a, E);
        img_free(&im);
        fprintf(stderr, "test_tiles_change: t = %.2f s: C %d, E %d\n",
                want[i].frame / (double)FPS, sc, se);
        if (sc != want[i].c || se != want[i].e)
            fail_msg("frame %d (t = %.2f s): tiles C %d, E %d; want %d, %d (0 open, 1 "
                     "slipping, 2 locked)", want[i].frame, want[i].frame / (double)FPS, sc, se,
                     want[i].c, want[i].e);
    }
    tranim_free(&a);
}

/* Headless Chromium opens the report with a checker script appended: every
** image loads, and the <video> decodes the H.264 file at its size (as
** tests/test_report.c does for the study's report). */
static void browser_check(const char *dir)
{
    const char *c[] = {"/usr/bin/chromium", "/usr/bin/chromium-browser", NULL}, *chrome = NULL;
    for (int i = 0; c[i]; i++)
        if (access(c[i], X_OK) == 0) chrome = c[i];
    if (!chrome) TU_SKIP_MISSING_TOOL("chromium", "the browser check of the transmission report");
    char p[600];
    snprintf(p, sizeof p, "%s/index.html", dir);
    sl_err e = {0};
    size_t len;
    char *html = sl_read_file(p, 1 << 26, &len, &e);
    assert_non_null(html);
    char *end = strstr(html, "</body>");
    assert_non_null(end);
    snprintf(p, sizeof p, "%s/check.html", dir);
    FILE *fp = fopen(p, "w");
    assert_non_null(fp);
    fwrite(html, 1, (size_t)(end - html), fp);
    free(html);
    fputs("<script>window.addEventListener('load', function () {"
          " var imgs = document.images, bad = 0;"
          " for (var i = 0; i < imgs.length; i++) if (!imgs[i].complete || imgs[i].naturalWidth === 0) bad++;"
          " document.body.setAttribute('data-broken', bad);"
          " var v = document.getElementById('gearset-video');"
          " if (!v) { document.body.setAttribute('data-video', 'none'); return; }"
          " function vv() { document.body.setAttribute('data-video', v.error ? 'error ' +"
          "   v.error.code : v.videoWidth + 'x' + v.videoHeight + ' ' + v.readyState); }"
          " v.addEventListener('loadeddata', vv); v.addEventListener('error', vv, true);"
          " v.preload = 'auto'; v.load(); });</script></body></html>\n", fp);
    fclose(fp);
    char *dom = NULL;
    for (int attempt = 0; attempt < 3; attempt++) { /* media decodes in real time */
        free(dom);
        assert_int_equal(tu_sh("%s --headless --no-sandbox --disable-gpu --no-first-run "
                               "--disable-background-networking --disable-component-update "
                               "--disable-sync --allow-file-access-from-files "
                               "--user-data-dir=%s/chrome --virtual-time-budget=20000 "
                               "--dump-dom file://%s > %s/dom.html 2>/dev/null",
                               chrome, dir, p, dir), 0);
        char dp[600];
        snprintf(dp, sizeof dp, "%s/dom.html", dir);
        dom = sl_read_file(dp, 1 << 26, &len, &e);
        assert_non_null(dom);
        if (strstr(dom, "data-video=\"")) break;
    }
    const char *b = strstr(dom, "data-broken=\"");
    if (!b) fail_msg("the checker did not run in Chromium");
    assert_int_equal(atoi(b + 13), 0);
    const char *vd = strstr(dom, "data-video=\"");
    if (!vd) fail_msg("the video element never loaded its data in Chromium");
    if (strncmp(vd + 12, "320x180 ", 8) != 0)
        fail_msg("video in Chromium: '%.40s', want 320x180", vd + 12);
    assert_true(atoi(vd + 20) >= 2);
    free(dom);
}

/* `shiftlab report zf8hp.ini` (small and short: 320x180, the whole sequence
** at 4 simulated s per video s) embeds the video with its poster and the
** WebP fallback, and draws no sheet of poses beside it. */
static void test_report(void **state)
{
    (void)state;
    char dir[256];
    assert_int_equal(tu_mkdtemp(dir, sizeof dir, "trans_anim_report"), 0);
    assert_int_equal(tu_sh("%s report scenarios/transmissions/zf8hp.ini -o %s --quiet "
                           "--size 320x180 --set animation.time_scale=4", tu_tool(), dir), 0);
    char p[512];
    snprintf(p, sizeof p, "%s/index.html", dir);
    sl_err e = {0};
    size_t len;
    char *h = sl_read_file(p, 1 << 26, &len, &e);
    assert_non_null(h);
    const char *need[] = {"<section id=\"animation\">", "Animation of the transmission",
                          "<video id=\"gearset-video\" controls",
                          "poster=\"animation/poster.png\"",
                          "<source src=\"animation/gearset.mp4\" type=\"video/mp4\">",
                          "<img src=\"animation/gearset.webp\"", "chapter mark", NULL};
    for (int i = 0; need[i]; i++)
        if (!strstr(h, need[i])) fail_msg("'%s' not in the report", need[i]);
    assert_null(strstr(h, "transmission/poses.png"));
    free(h);
    const char *files[] = {"gearset.mp4", "gearset.webp", "poster.png", "contact_sheet.png",
                           NULL};
    for (int i = 0; files[i]; i++) {
        snprintf(p, sizeof p, "%s/animation/%s", dir, files[i]);
        assert_int_equal(access(p, R_OK), 0);
    }
    snprintf(p, sizeof p, "%s/transmission/poses.png", dir);
    assert_int_not_equal(access(p, F_OK), 0);
    browser_check(dir);
    tu_rmrf(dir);
}

static void test_bad_signal(void **state)
{
    (void)state;
    char *out = tu_out("cd %s && echo '[animation]' >> scenario.ini && "
                       "echo 'signal = output_rad_sx' >> scenario.ini && %s animate . 2>&1; "
                       "echo rc=$?", g_dir, tu_tool());
    if (!strstr(out, "animation.signal: no column output_rad_sx in the trajectory (did you "
                     "mean output_rad_s?)") || !strstr(out, "rc=2"))
        fail_msg("unexpected: %s", out);
    if (!strstr(out, "scenario.ini:")) fail_msg("no file:line: %s", out);
    free(out);
    /* check finds it before any run, against the columns the run will write */
    out = tu_out("%s check scenarios/transmissions/zf8hp.ini --set animation.signal=output_torqe_Nm "
                 "2>&1; echo rc=$?", tu_tool());
    if (!strstr(out, "shiftlab: --set animation.signal: no column output_torqe_Nm in the "
                     "trajectory (did you mean output_torque_Nm?)") || !strstr(out, "rc=2"))
        fail_msg("check: %s", out);
    free(out);
    out = tu_out("%s check scenarios/transmissions/zf8hp.ini --set animation.signal=C.slip_rad_s "
                 ">/dev/null 2>&1; echo rc=$?", tu_tool());
    if (!strstr(out, "rc=0")) fail_msg("check of an existing column: %s", out);
    free(out);
    out = tu_out("%s check scenarios/baseline.ini --set animation.signal=output_rad_s 2>&1; "
                 "echo rc=$?", tu_tool());
    if (!strstr(out, "animation.signal: the study's gear-set animation plots the output speed") ||
        !strstr(out, "rc=2"))
        fail_msg("unexpected: %s", out);
    free(out);
}

/* Every key the [animation] parser knows (its "known:" list) is documented
** in `shiftlab check --keys`, and animation.signal has its did-you-mean. */
static void test_keys_documented(void **state)
{
    (void)state;
    char *err = tu_out("%s check scenarios/baseline.ini --set animation.zzzzzzzzzzzz=1 2>&1",
                       tu_tool());
    const char *k = strstr(err, "(known: ");
    if (!k) fail_msg("no key list in: %s", err);
    char *keys = tu_out("%s check --keys", tu_tool());
    char list[1024];
    snprintf(list, sizeof list, "%s", k + 8);
    char *close = strchr(list, ')');
    if (close) *close = 0;
    int n = 0;
    char *save = NULL;
    for (char *t = strtok_r(list, ", ", &save); t; t = strtok_r(NULL, ", ", &save), n++) {
        char pat[96];
        snprintf(pat, sizeof pat, "animation %s ", t);
        if (!strstr(keys, pat)) fail_msg("animation.%s is not in check --keys", t);
    }
    assert_true(n >= 22);
    assert_non_null(strstr(keys, "animation signal "));
    free(keys);
    free(err);
    err = tu_out("%s check scenarios/transmissions/zf8hp.ini --set animation.signl=x 2>&1",
                 tu_tool());
    if (!strstr(err, "did you mean animation.signal?")) fail_msg("no hint: %s", err);
    free(err);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_probe),
        cmocka_unit_test(test_chapters),
        cmocka_unit_test(test_frame_rms),
        cmocka_unit_test(test_member_colours),
        cmocka_unit_test(test_tiles_change),
        cmocka_unit_test(test_report),
        cmocka_unit_test(test_bad_signal),
        cmocka_unit_test(test_keys_documented),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
