/*
** test_report_pdf.c -- the PDF and PNG reports (render/report_pdf.c,
** render/report_png.c) of a three-case scenario with two figures and one
** failing limit: pdfinfo's page count equals the tool's, every section
** starts on the page its contents line gives, pdftotext finds the title,
** every figure caption and every verdict, the text uses embedded fonts
** (pdffonts), the figure pages hold no raster image (pdfimages: vector),
** the outline and the contents links exist; report.png has the page's
** pixel size for a4, letter and 16:9 and is drawn (title band, figures).
** poppler-utils is a test package: the PDF checks fail without it.
*/
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cairo.h>

#include "json.h"
#include "testutil.h"
#include "util.h"

static char dir[64];

static const char *SCN =
    "; three shifts of the default gearbox, two figures, one limit that fails\n"
    "[scenario]\nname = pdfcheck\n[report]\ntitle = Upshift review for the PDF test\n"
    "[limits]\novershoot_pct = 50\nsettling_time_s = 0.0001\n"
    "[shift]\nstart = 10\nduration = 2\n[sim]\nend = 14\noutput_dt = 0.005\n"
    "[case.baseline]\nshift.duration = 2\n[case.duration]\nshift.duration = 0.5, 1\n"
    "[figure.fig01]\ntitle = Output speed of three shifts\ncases = baseline, duration\n"
    "signals = output_rad_s\nylabel = ω (rad/s)\nxlabel = t (s)\n"
    "caption = Quartz output speed for shift durations of 0.5, 1 and 2 s.\n"
    "[figure.fig02]\ntitle = Clutch torque and slip\npanels = 2x1\n"
    "a.cases = baseline\na.signals = clutch_torque_Nm\nb.cases = baseline\n"
    "b.signals = clutch_slip_rad_s\nxlabel = t (s)\n"
    "caption = Zircon clutch torque (a) and slip speed (b) of the 2 s shift.\n";

static int setup(void **st)
{
    (void)st;
    if (tu_mkdtemp(dir, sizeof dir, "shiftlab_pdf") != 0) return -1;
    char p[128];
    snprintf(p, sizeof p, "%s/s.ini", dir);
    FILE *fp = fopen(p, "w");
    if (!fp) return -1;
    fputs(SCN, fp);
    fclose(fp);
    /* one report for all tests; exit 1: the settling limit fails */
    int rc = tu_sh("SOURCE_DATE_EPOCH=1700000000 %s report %s/s.ini -o %s/rep --pdf "
                   "--no-animation 2>%s/log.txt", tu_tool(), dir, dir, dir);
    if (rc != 1) {
        tu_sh("cat %s/log.txt >&2", dir);
        return -1;
    }
    return 0;
}

static int teardown(void **st)
{
    (void)st;
    return tu_rmrf(dir);
}

/* poppler-utils is a test package (scripts/packages.txt): without it the PDF
** checks fail rather than skip. */
static void need_poppler(void)
{
    if (access("/usr/bin/pdftotext", X_OK) != 0 || access("/usr/bin/pdfinfo", X_OK) != 0)
        fail_msg("pdftotext/pdfinfo not installed: apt-get install poppler-utils");
}

/* Collapses runs of white space to one blank (pdftotext breaks lines). */
static void squash(char *s)
{
    char *w = s;
    int sp = 0;
    for (char *r = s; *r; r++) {
        if (isspace((unsigned char)*r)) {
            if (!sp && w != s) *w++ = ' ';
            sp = 1;
        } else {
            *w++ = *r;
            sp = 0;
        }
    }
    *w = 0;
}

/* Removes all white space. */
static void nospace(char *s)
{
    char *w = s;
    for (char *r = s; *r; r++)
        if (!isspace((unsigned char)*r)) *w++ = *r;
    *w = 0;
}

static int pdf_pages(void)
{
    char *info = tu_out("pdfinfo %s/rep/report.pdf", dir);
    const char *p = strstr(info, "Pages:");
    int n = p ? atoi(p + 6) : -1;
    free(info);
    return n;
}

static void test_pages_and_contents(void **st)
{
    (void)st;
    need_poppler();
    char *log = tu_out("cat %s/log.txt", dir);
    const char *p = strstr(log, "report.pdf: ");
    assert_non_null(p);
    int said = atoi(p + strlen("report.pdf: "));
    free(log);
    int n = pdf_pages();
    print_message("report.pdf: %d pages (the tool said %d)\n", n, said);
    assert_int_equal(n, said);
    assert_true(n >= 8); /* title, verdicts, study, figures, cases, gear, modal, solver */
    /* every contents line "TITLE ... PAGE" of page 1: TITLE is on page PAGE */
    char *toc = tu_out("pdftotext -layout -f 1 -l 1 %s/rep/report.pdf -", dir);
    const char *want[] = {"1. Verdicts", "2. Comparison with the study", "3. Figures",
                          "fig01: Output speed of three shifts", "fig02: Clutch torque and slip",
                          "4. Cases", "5. Gear data and model", "6. Modal analysis",
                          "7. Solver statistics"};
    int last = 1;
    for (size_t i = 0; i < sizeof want / sizeof want[0]; i++) {
        const char *l = strstr(toc, want[i]);
        if (!l) fail_msg("contents line '%s' missing", want[i]);
        const char *eol = strchr(l, '\n');
        const char *q = eol ? eol : l + strlen(l);
        while (q > l && isspace((unsigned char)q[-1])) q--;
        while (q > l && isdigit((unsigned char)q[-1])) q--;
        int pg = atoi(q);
        assert_true(pg >= last && pg <= n);
        last = pg;
        char *page = tu_out("pdftotext -f %d -l %d %s/rep/report.pdf -", pg, pg, dir);
        if (!strstr(page, want[i])) fail_msg("'%s' is not on page %d", want[i], pg);
        free(page);
        print_message("contents: %-36s page %d\n", want[i], pg);
    }
    free(toc);
    /* page numbers in the footer */
    char *lastp = tu_out("pdftotext -f %d -l %d %s/rep/report.pdf -", n, n, dir);
    char pn[64];
    snprintf(pn, sizeof pn, "page %d of %d", n, n);
    assert_non_null(strstr(lastp, pn));
    free(lastp);
}

static void test_text(void **st)
{
    (void)st;
    need_poppler();
    char *t = tu_out("pdftotext %s/rep/report.pdf -", dir);
    squash(t);
    const char *want[] = {
        "Upshift review for the PDF test",
        /* every figure caption, as written */
        "Quartz output speed for shift durations of 0.5, 1 and 2 s.",
        "Zircon clutch torque (a) and slip speed (b) of the 2 s shift.",
        /* the verdicts */
        "Verdict: 0 case(s) failed, 3 limit check(s) failed",
        "output overshoot after the shift, % (max) (limits.overshoot_pct) 50 ",
        "3 of 3 pass",
        "output settling time after the shift start, s (max) (limits.settling_time_s) 0.0001",
        "0 of 3 FAIL",
        /* the study, the cases, gear data, modal, solver */
        "low gear: sun speed", "628.0", "case duration_0.5", "teeth sun / P1 / P2 / ring",
        "modes at t =", "rhs evals",
    };
    for (size_t i = 0; i < sizeof want / sizeof want[0]; i++)
        if (!strstr(t, want[i])) fail_msg("pdftotext does not find '%s'", want[i]);
    /* each case x limit verdict: 6 checks, 3 pass and 3 FAIL in the detail table */
    int fails = 0;
    for (const char *p = t; (p = strstr(p, "FAIL")); p += 4) fails++;
    assert_true(fails >= 4); /* summary row + three checks */
    free(t);
    char *fonts = tu_out("pdffonts %s/rep/report.pdf", dir);
    assert_non_null(strstr(fonts, "DejaVuSans"));
    assert_non_null(strstr(fonts, "DejaVuSansMono"));
    free(fonts);
    /* metadata */
    char *info = tu_out("pdfinfo %s/rep/report.pdf", dir);
    assert_non_null(strstr(info, "Upshift review for the PDF test"));
    assert_non_null(strstr(info, "2023")); /* SOURCE_DATE_EPOCH = 1700000000: 2023-11-14 */
    free(info);
}

static void test_vector_and_outline(void **st)
{
    (void)st;
    need_poppler();
    /* the figures are vector: no raster image anywhere in the document */
    char *im = tu_out("pdfimages -list %s/rep/report.pdf | tail -n +3 | wc -l", dir);
    assert_int_equal(atoi(im), 0);
    free(im);
    sl_err e = {0};
    size_t len;
    char path[128];
    snprintf(path, sizeof path, "%s/rep/report.pdf", dir);
    char *pdf = sl_read_file(path, 64u << 20, &len, &e);
    assert_non_null(pdf);
    int outlines = 0, links = 0, fig_entry = 0;
    for (size_t i = 0; i + 12 < len; i++) {
        if (!memcmp(pdf + i, "/Outlines", 9)) outlines++;
        if (!memcmp(pdf + i, "/Subtype /Link", 14)) links++;
        if (!memcmp(pdf + i, "(3. Figures)", 12)) fig_entry++;
    }
    print_message("report.pdf: %d /Outlines, %d link annotations\n", outlines, links);
    assert_true(outlines >= 1);
    assert_true(fig_entry >= 1);
    assert_true(links >= 9); /* one per contents line */
    free(pdf);
}

/* Width and height from the PNG header. */
static void png_size(const char *path, int *w, int *h)
{
    FILE *fp = fopen(path, "rb");
    assert_non_null(fp);
    unsigned char b[24];
    assert_int_equal(fread(b, 1, 24, fp), 24);
    fclose(fp);
    assert_memory_equal(b + 1, "PNG", 3);
    *w = (b[16] << 24) | (b[17] << 16) | (b[18] << 8) | b[19];
    *h = (b[20] << 24) | (b[21] << 16) | (b[22] << 8) | b[23];
}

/* Share of pixels that are not white in rows [y0, y1). */
static double inked(cairo_surface_t *s, int y0, int y1)
{
    int w = cairo_image_surface_get_width(s), stride = cairo_image_surface_get_stride(s);
    const unsigned char *d = cairo_image_surface_get_data(s);
    long n = 0, tot = 0;
    for (int y = y0; y < y1; y++)
        for (int x = 0; x < w; x += 2, tot++) {
            const unsigned char *p = d + (size_t)y * (size_t)stride + 4 * (size_t)x;
            if (p[0] < 235 || p[1] < 235 || p[2] < 235) n++;
        }
    return tot ? (double)n / (double)tot : 0;
}

static void test_png(void **st)
{
    (void)st;
    char p[160];
    snprintf(p, sizeof p, "%s/rep/report.png", dir);
    int w, h;
    png_size(p, &w, &h);
    assert_int_equal(w, 2480);
    assert_int_equal(h, 3508);
    cairo_surface_t *s = cairo_image_surface_create_from_png(p);
    assert_int_equal(cairo_surface_status(s), CAIRO_STATUS_SUCCESS);
    cairo_surface_flush(s);
    /* the title band is navy, the figures (lower half) are drawn */
    const unsigned char *d = cairo_image_surface_get_data(s);
    const unsigned char *px = d + (size_t)200 * (size_t)cairo_image_surface_get_stride(s) + 4 * 130;
    double fig = inked(s, h * 45 / 100, h * 65 / 100), low = inked(s, h * 70 / 100, h * 95 / 100);
    print_message("report.png: %dx%d, pixel (130, 200) = %d %d %d, ink in the figure band "
                  "%.3f, below it %.4f\n", w, h, px[2], px[1], px[0], fig, low);
    assert_true(px[0] > px[2] + 40); /* blue over red (BGRA in memory) */
    assert_true(fig > 0.03);
    cairo_surface_destroy(s);
    /* the other pages: same report, other pixel sizes */
    const char *pages[2] = {"letter", "16:9"};
    const int sz[2][2] = {{2550, 3300}, {3840, 2160}};
    for (int i = 0; i < 2; i++) {
        assert_int_equal(tu_sh("%s report %s/s.ini -o %s/rep%d --page %s --no-animation --quiet",
                               tu_tool(), dir, dir, i, pages[i]), 1);
        snprintf(p, sizeof p, "%s/rep%d/report.png", dir, i);
        png_size(p, &w, &h);
        assert_int_equal(w, sz[i][0]);
        assert_int_equal(h, sz[i][1]);
        /* no --pdf: no PDF */
        snprintf(p, sizeof p, "%s/rep%d/report.pdf", dir, i);
        assert_int_not_equal(access(p, F_OK), 0);
    }
    assert_int_equal(tu_sh("%s report %s/s.ini -o %s/bad --page a3 2>/dev/null", tu_tool(), dir,
                           dir), 2);
}

/* A transmission report: section 2 of the PDF is the per-shift scorecard,
** one row per shift of zf8hp_kickdown.ini with its from->to, elements,
** phase order and the lock-up, phases, torque hole and jerk metrics.json
** gives; report.png draws the same table in its upper half. */
static void test_trans_scorecard(void **st)
{
    (void)st;
    need_poppler();
    int rc = tu_sh("%s report scenarios/transmissions/zf8hp_kickdown.ini -o %s/kd --pdf "
                   "--no-animation --quiet 2>%s/kd.log", tu_tool(), dir, dir);
    if (rc != 0) {
        tu_sh("cat %s/kd.log >&2", dir);
        fail_msg("report exit %d", rc);
    }
    /* pdftotext keeps the cells in row order but not every narrow space:
    ** compare without white space */
    char *t = tu_out("pdftotext %s/kd/report.pdf -", dir);
    nospace(t);
    const char *sec = strstr(t, "2.Transmission:shiftscorecardOnerowpershift");
    if (!sec) fail_msg("no scorecard section in: %.600s", t);
    const char *end = strstr(sec, "3.Figures");
    assert_non_null(end);
    char path[160];
    snprintf(path, sizeof path, "%s/kd/cases/baseline/metrics.json", dir);
    sl_err e = {0};
    json *j = json_read(path, &e);
    if (!j) fail_msg("%s", e.msg);
    const json *sh = json_get(j, "shifts");
    assert_non_null(sh);
    assert_int_equal((int)sh->n, 8);
    static const char *row[8] = {"1→2C→Etorquefirst", "2→3A→Ctorquefirst",
                                 "3→4C→Dtorquefirst", "4→5E→Ctorquefirst",
                                 "5→6B→Etorquefirst", "6→4C→Binertiafirst",
                                 "4→5E→Cinertiafirst", "5→4C→Etorquefirst"};
    const char *at = sec;
    for (int k = 0; k < 8; k++) {
        const char *r = strstr(at, row[k]);
        if (!r || r > end) fail_msg("shift %d: no row '%s' in the scorecard", k + 1, row[k]);
        /* the row's numbers, as metrics.json has them, in the scorecard's order */
        static const char *const K[] = {"lockup_s", "duration_s", "torque_phase_s",
                                        "inertia_phase_s", "overshoot_pct", "torque_hole_pct",
                                        "peak_jerk"};
        static const char *const FM[] = {"%.3f", "%.3f", "%.3f", "%.3f", "%.1f", "%.1f", "%.3g"};
        char want[300];
        size_t len = (size_t)snprintf(want, sizeof want, "%s", row[k]);
        for (int c = 0; c < 7; c++) {
            double v = NAN;
            json_get_num(sh->vals[k], K[c], &v);
            len += (size_t)snprintf(want + len, sizeof want - len, FM[c], v);
        }
        snprintf(want + len, sizeof want - len, "m/s^3");
        if (strncmp(r, want, strlen(want)) != 0)
            fail_msg("shift %d: row '%.100s', metrics.json '%s'", k + 1, r, want);
        at = r + 1;
    }
    json_free(&j);
    free(t);
    /* the contents line names the section */
    char *toc = tu_out("pdftotext -layout -f 1 -l 1 %s/kd/report.pdf -", dir);
    assert_non_null(strstr(toc, "2. Transmission: shift scorecard"));
    assert_null(strstr(toc, "Comparison with the study"));
    free(toc);
    /* report.png: the scorecard rows between the verdicts and the figures */
    snprintf(path, sizeof path, "%s/kd/report.png", dir);
    cairo_surface_t *s = cairo_image_surface_create_from_png(path);
    assert_int_equal(cairo_surface_status(s), CAIRO_STATUS_SUCCESS);
    cairo_surface_flush(s);
    int h = cairo_image_surface_get_height(s);
    double band = inked(s, h * 20 / 100, h * 30 / 100);
    print_message("report.png: ink in the scorecard band %.3f\n", band);
    assert_true(band > 0.01);
    cairo_surface_destroy(s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pages_and_contents),
        cmocka_unit_test(test_text),
        cmocka_unit_test(test_vector_and_outline),
        cmocka_unit_test(test_png),
        cmocka_unit_test(test_trans_scorecard),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
