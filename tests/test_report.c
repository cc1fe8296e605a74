/*
** test_report.c -- the HTML report: a report over a tiny scenario has every
** link and image resolving inside DIR and no absolute paths; a failed case is
** flagged; --single-file has no external references; a <script> in the title
** comes out escaped; SOURCE_DATE_EPOCH fixes the date; and the page checked
** in headless Chromium (every image loaded, the MP4 decoded at its size, the
** page not blank), skipped with
** a message where Chromium is not installed; the report's own frame size
** (640x360) when the scenario sets none, the scenario's and --size winning;
** and an animation that fails in its process failing the whole report (exit
** 2, no index.html, no report.png).
*/
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmocka.h>

#include "testutil.h"

#include "imgdiff.h"
#include "util.h"

static char dir[256];

static char *slurp(const char *fmt, const char *a)
{
    char p[1024];
    snprintf(p, sizeof p, fmt, dir, a);
    sl_err e = {0};
    return sl_read_file(p, 512u << 20, NULL, &e);
}

static const char *SCN =
    "[scenario]\nname = tiny\n[report]\ntitle = Tiny <script>alert(1)</script> review\n"
    "[limits]\novershoot_pct = 50\n"
    "[shift]\nstart = 3\nduration = 1\n[input]\nlaunch_s = 1\n[sim]\nend = 6\noutput_dt = 0.005\n"
    "[case.good]\nshift.duration = 1\n[case.broken]\nsim.max_steps = 20\n"
    "[figure.fig01]\ntitle = Output speed\ncases = good, broken\nsignals = output_rad_s\n"
    "labels = good, broken\nylabel = ω<sub>out</sub> (rad/s)\nxlabel = t (s)\n"
    "caption = The output speed of the two cases.\n"
    "[animation]\nstart = 2.5\nend = 4.5\nfps = 10\nwidth = 320\nheight = 180\n"
    "video = webp, mp4, gif\n";

/* All src="..." and href="..." values of an HTML text. */
static void check_links(const char *html, int single)
{
    const char *keys[] = {"src=\"", "href=\""};
    for (int k = 0; k < 2; k++) {
        const char *p = html;
        while ((p = strstr(p, keys[k]))) {
            p += strlen(keys[k]);
            const char *q = strchr(p, '"');
            assert_non_null(q);
            char v[512];
            snprintf(v, sizeof v, "%.*s", (int)(q - p) < 500 ? (int)(q - p) : 500, p);
            if (v[0] == '#') continue;
            if (single) {
                if (strncmp(v, "data:", 5) != 0) fail_msg("external reference '%s'", v);
                continue;
            }
            if (strncmp(v, "data:", 5) == 0) continue;
            if (v[0] == '/' || strstr(v, "://") || strstr(v, ".."))
                fail_msg("link '%s' leaves the report directory", v);
            char path[1024];
            snprintf(path, sizeof path, "%s/rep/%s", dir, v);
            struct stat st;
            if (stat(path, &st) != 0) fail_msg("link '%s' does not resolve", v);
        }
    }
}

static void test_report_contents(void **st)
{
    (void)st;
    char p[512];
    snprintf(p, sizeof p, "%s/tiny.ini", dir);
    FILE *fp = fopen(p, "w");
    assert_non_null(fp);
    fputs(SCN, fp);
    fclose(fp);
    /* the broken case makes the run exit 3, but the report is still written */
    int rc = tu_sh("SOURCE_DATE_EPOCH=1700000000 %s report %s -o %s/rep --quiet 2>%s/err.txt", tu_tool(),
                p, dir, dir);
    assert_int_equal(rc, 3);
    char *html = slurp("%s/%s", "rep/index.html");
    assert_non_null(html);
    assert_null(strstr(html, "<script>alert"));
    assert_non_null(strstr(html, "&lt;script&gt;alert(1)&lt;/script&gt;"));
    assert_non_null(strstr(html, "2023-11-14 22:13 UTC"));
    assert_non_null(strstr(html, "broken"));
    assert_non_null(strstr(html, "FAILED"));
    assert_non_null(strstr(html, "sim.max_steps"));
    /* the scenario's [animation] video keys reach the report: MP4 with poster, GIF link */
    assert_non_null(strstr(html, "<video id=\"gearset-video\""));
    assert_non_null(strstr(html, "animation/gearset.gif"));
    check_links(html, 0);
    free(html);
}

static void test_single_file(void **st)
{
    (void)st;
    char p[512];
    snprintf(p, sizeof p, "%s/tiny.ini", dir);
    tu_sh("%s report %s -o %s/rep1 --single-file --quiet --no-animation 2>/dev/null", tu_tool(), p, dir);
    char *html = slurp("%s/%s", "rep1/index.html");
    assert_non_null(html);
    check_links(html, 1);
    free(html);
}

/* The tiny scenario with its [animation] section replaced by `anim`. */
static void write_scn(const char *name, const char *anim)
{
    char p[512];
    snprintf(p, sizeof p, "%s/%s", dir, name);
    FILE *fp = fopen(p, "w");
    assert_non_null(fp);
    const char *cut = strstr(SCN, "[animation]");
    assert_non_null(cut);
    fprintf(fp, "%.*s%s", (int)(cut - SCN), SCN, anim);
    fclose(fp);
}

/* width x height of DIR/REL/animation/gearset.mp4, by ffprobe. */
static void probe_size(const char *rel, int *w, int *h)
{
    char *o = tu_out("ffprobe -v error -select_streams v:0 -show_entries stream=width,height "
                     "-of default=noprint_wrappers=1 %s/%s/animation/gearset.mp4 2>/dev/null", dir,
                     rel);
    char *t = sl_aprintf("\n%s", o);
    *w = atoi(tu_probe_val(t, "width"));
    *h = atoi(tu_probe_val(t, "height"));
    free(t);
    free(o);
}

static void test_anim_size(void **st)
{
    (void)st;
    if (access("/usr/bin/ffprobe", X_OK) != 0) TU_SKIP_MISSING_TOOL("ffmpeg", "ffprobe reads the MP4's size");
    static const char *A = "[animation]\nstart = 2.5\nend = 4.5\nfps = 10\nvideo = webp, mp4\n";
    write_scn("sz.ini", A);
    int w = 0, h = 0;
    /* no size in the scenario: the report's 640x360, in the file and on the page */
    int rc = tu_sh("%s report %s/sz.ini -o %s/sz --quiet 2>/dev/null", tu_tool(), dir, dir);
    assert_int_equal(rc, 3); /* the broken case */
    probe_size("sz", &w, &h);
    assert_int_equal(w, 640);
    assert_int_equal(h, 360);
    char *html = slurp("%s/%s", "sz/index.html");
    assert_non_null(html);
    assert_non_null(strstr(html, "frames (640x360)"));
    assert_non_null(strstr(html, "contact sheet of the animation frames\" width=\"640\""));
    free(html);
    /* the scenario's animation.size wins over the report's default ... */
    rc = tu_sh("%s report %s/sz.ini -o %s/sz --quiet --set animation.size=480x270 2>/dev/null",
               tu_tool(), dir, dir);
    assert_int_equal(rc, 3);
    probe_size("sz", &w, &h);
    assert_int_equal(w, 480);
    assert_int_equal(h, 270);
    /* ... and --size over both */
    rc = tu_sh("%s report %s/sz.ini -o %s/sz --quiet --set animation.size=480x270 --size 320x180 "
               "2>/dev/null", tu_tool(), dir, dir);
    assert_int_equal(rc, 3);
    probe_size("sz", &w, &h);
    assert_int_equal(w, 320);
    assert_int_equal(h, 180);
}

/* The animation's process fails (DIR/animation is a file, which the safe-path
** layer refuses): the report fails with exit 2 naming it, and leaves no
** index.html and no report.png, though the figures and report.png were drawn
** while the animation ran. */
static void test_anim_failure(void **st)
{
    (void)st;
    static const char *A = "[animation]\nstart = 2.5\nend = 4.5\nfps = 10\nsize = 320x180\n";
    write_scn("af.ini", A);
    assert_int_equal(tu_sh("mkdir -p %s/af && echo x > %s/af/animation", dir, dir), 0);
    int rc = tu_sh("%s report %s/af.ini -o %s/af 2>%s/af_err.txt", tu_tool(), dir, dir, dir);
    assert_int_equal(rc, 2);
    char *err = slurp("%s/%s", "af_err.txt");
    assert_non_null(err);
    if (!strstr(err, "animation: exists and is not a directory")) fail_msg("stderr: %s", err);
    free(err);
    char p[600];
    struct stat sb;
    snprintf(p, sizeof p, "%s/af/index.html", dir);
    assert_int_not_equal(stat(p, &sb), 0);
    snprintf(p, sizeof p, "%s/af/report.png", dir);
    assert_int_not_equal(stat(p, &sb), 0);
    snprintf(p, sizeof p, "%s/af/figures/fig01.png", dir);
    assert_int_equal(stat(p, &sb), 0); /* drawn beside the animation */
}

static int have_chromium(char *path, size_t n)
{
    const char *c[] = {"/usr/bin/chromium", "/usr/bin/chromium-browser", "/usr/bin/google-chrome"};
    for (int i = 0; i < 3; i++)
        if (access(c[i], X_OK) == 0) {
            snprintf(path, n, "%s", c[i]);
            return 1;
        }
    return 0;
}

/* Opens a copy of the report with a checker script appended (the report
** itself has no JavaScript), lets Chromium load it, and reads the verdict the
** script wrote into the DOM; then takes a screenshot and checks it is not
** blank. */
static void test_browser(void **st)
{
    (void)st;
    char chrome[256];
    if (!have_chromium(chrome, sizeof chrome)) {
        TU_SKIP_MISSING_TOOL("chromium", "the browser check of the report");
    }
    char *html = slurp("%s/%s", "rep/index.html");
    assert_non_null(html);
    char p[512];
    snprintf(p, sizeof p, "%s/rep/check.html", dir);
    FILE *fp = fopen(p, "w");
    assert_non_null(fp);
    char *end = strstr(html, "</body>");
    assert_non_null(end);
    fwrite(html, 1, (size_t)(end - html), fp);
    fputs("<script>window.addEventListener('load', function () {"
          " var imgs = document.images, bad = 0;"
          " for (var i = 0; i < imgs.length; i++) if (!imgs[i].complete || imgs[i].naturalWidth === 0) bad++;"
          " document.body.setAttribute('data-images', imgs.length);"
          " document.body.setAttribute('data-broken', bad);"
          /* the MP4: Chromium must decode it (loadeddata gives its size) */
          " var v = document.getElementById('gearset-video');"
          " if (!v) { document.body.setAttribute('data-video', 'none'); return; }"
          " function vv() { document.body.setAttribute('data-video', v.error ? 'error ' +"
          "   v.error.code : v.videoWidth + 'x' + v.videoHeight + ' ' + v.readyState); }"
          " v.addEventListener('loadeddata', vv); v.addEventListener('error', vv, true);"
          " v.preload = 'auto'; v.load(); });</script></body></html>\n",
          fp);
    fclose(fp);
    free(html);
    const char *flags = "--headless --no-sandbox --disable-gpu --disable-quic --no-first-run "
                        "--disable-background-networking --disable-component-update --disable-sync "
                        "--allow-file-access-from-files";
    /* Virtual time does not wait for the media pipeline, which decodes in real
    ** time: on a loaded machine the DOM can be dumped before the video's first
    ** frame. Up to three loads; a video that cannot play fails all three. */
    char *dom = NULL;
    for (int attempt = 0; attempt < 3; attempt++) {
        free(dom);
        int rc = tu_sh("%s %s --user-data-dir=%s/chrome --virtual-time-budget=20000 --dump-dom "
                       "file://%s > %s/dom.html 2>/dev/null",
                       chrome, flags, dir, p, dir);
        assert_int_equal(rc, 0);
        dom = slurp("%s/%s", "dom.html");
        assert_non_null(dom);
        if (strstr(dom, "data-video=\"")) break;
    }
    int rc;
    const char *b = strstr(dom, "data-broken=\"");
    if (!b) fail_msg("the checker did not run in Chromium");
    assert_int_equal(atoi(b + 13), 0);
    const char *ni = strstr(dom, "data-images=\"");
    assert_non_null(ni);
    assert_true(atoi(ni + 13) >= 1);
    /* the report's <video> played the H.264 file at the animation's size */
    const char *vd = strstr(dom, "data-video=\"");
    if (!vd) fail_msg("the video element never loaded its data in Chromium");
    if (strncmp(vd + 12, "320x180 ", 8) != 0)
        fail_msg("video in Chromium: '%.40s', want 320x180", vd + 12);
    assert_true(atoi(vd + 20) >= 2); /* HAVE_CURRENT_DATA or better */
    free(dom);
    snprintf(p, sizeof p, "%s/rep/index.html", dir);
    rc = tu_sh("cd %s && %s %s --user-data-dir=%s/chrome --window-size=1280,2000 "
            "--screenshot=%s/shot.png file://%s >/dev/null 2>&1",
            dir, chrome, flags, dir, dir, p);
    assert_int_equal(rc, 0);
    img_rgba im = {0};
    sl_err e = {0};
    char sp[512];
    snprintf(sp, sizeof sp, "%s/shot.png", dir);
    assert_int_equal(img_load_png(sp, &im, &e), 0);
    /* not blank: a real page has many non-white pixels and several tones */
    long ink = 0;
    for (long i = 0; i < (long)im.w * im.h; i++) {
        const unsigned char *px = im.px + 4 * i;
        if (px[0] < 200 || px[1] < 200 || px[2] < 200) ink++;
    }
    img_free(&im);
    assert_true(ink > 5000);
}

static int setup(void **st)
{
    (void)st;
    return tu_mkdtemp(dir, sizeof dir, "sl_rep");
}

static int teardown(void **st)
{
    (void)st;
    return tu_rmrf(dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_report_contents),
        cmocka_unit_test(test_single_file),
        cmocka_unit_test(test_anim_size),
        cmocka_unit_test(test_anim_failure),
        cmocka_unit_test(test_browser),
    };
    return cmocka_run_group_tests_name("report", tests, setup, teardown);
}
