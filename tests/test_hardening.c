/*
** test_hardening.c -- failure handling and safe outputs: a report killed at
** several moments never leaves an index.html whose links are broken, and a
** rerun over the same directory works; nothing from a scenario or the
** command line writes outside -o DIR (symlinks inside DIR, case names with
** "..", absolute figure names); an output path that cannot be created is
** exit 2; no temporary files are left after a successful run.
*/
#include <setjmp.h>
#include <signal.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cmocka.h>

#include "testutil.h"

#include "util.h"

static char dir[256];

static const char *write_tmp(const char *name, const char *text)
{
    static char path[512];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *fp = fopen(path, "w");
    assert_non_null(fp);
    fputs(text, fp);
    fclose(fp);
    return path;
}

static const char *SCN = "[shift]\nstart = 3\nduration = 1\n[input]\nlaunch_s = 1\n"
                         "[sim]\nend = 6\noutput_dt = 0.002\n"
                         "[case.a]\nscale.damping = 0.5, 1, 2\n"
                         "[figure.f1]\ntitle = Output\ncases = a_0.5, a_1, a_2\n"
                         "signals = output_rad_s\n"
                         "[animation]\nfps = 10\nwidth = 320\nheight = 180\n";

/* Every src/href of DIR/index.html (if present) must resolve inside DIR. */
static void check_index(const char *d)
{
    char p[512];
    snprintf(p, sizeof p, "%s/index.html", d);
    sl_err e = {0};
    char *html = sl_read_file(p, 256u << 20, NULL, &e);
    if (!html) return; /* no report yet: fine, nothing looks complete */
    assert_non_null(strstr(html, "</html>"));
    const char *keys[] = {"src=\"", "href=\""};
    for (int k = 0; k < 2; k++)
        for (const char *q = strstr(html, keys[k]); q; q = strstr(q, keys[k])) {
            q += strlen(keys[k]);
            const char *end = strchr(q, '"');
            assert_non_null(end);
            char v[512];
            snprintf(v, sizeof v, "%.*s", (int)(end - q) < 500 ? (int)(end - q) : 500, q);
            if (v[0] == '#' || strncmp(v, "data:", 5) == 0) continue;
            char f[1024];
            snprintf(f, sizeof f, "%s/%s", d, v);
            struct stat st;
            if (stat(f, &st) != 0) fail_msg("killed report links to missing %s", v);
        }
    free(html);
}

static void test_kill_during_report(void **st)
{
    (void)st;
    const char *scn = write_tmp("k.ini", SCN);
    char out[512];
    snprintf(out, sizeof out, "%s/kill", dir);
    long delays_ms[] = {20, 80, 200, 400, 800};
    for (size_t i = 0; i < sizeof delays_ms / sizeof delays_ms[0]; i++) {
        pid_t pid = fork();
        assert_true(pid >= 0);
        if (pid == 0) {
            int fd = open("/dev/null", 1);
            if (fd >= 0) {
                dup2(fd, 1);
                dup2(fd, 2);
            }
            execl(tu_tool(), tu_tool(), "report", scn, "-o", out, "--quiet", (char *)NULL);
            _exit(127);
        }
        struct timespec ts = {0, delays_ms[i] * 1000000L};
        nanosleep(&ts, NULL);
        kill(pid, SIGKILL);
        int status;
        waitpid(pid, &status, 0);
        check_index(out);
    }
    /* a rerun over the same directory completes */
    assert_int_equal(tu_sh("%s report %s -o %s --quiet 2>/dev/null", tu_tool(), scn, out), 0);
    check_index(out);
    char p[600];
    snprintf(p, sizeof p, "%s/index.html", out);
    struct stat sb;
    assert_int_equal(stat(p, &sb), 0);
    /* and leaves no temporaries */
    assert_int_equal(tu_sh("find %s -name '.shiftlab-tmp.*' | grep -q .", out), 1);
}

static void test_symlink_inside_outdir(void **st)
{
    (void)st;
    const char *scn = write_tmp("s.ini", "[shift]\nstart = 3\nduration = 1\n[input]\nlaunch_s = 1\n"
                                         "[sim]\nend = 6\noutput_dt = 0.01\n");
    char out[512], victim[512];
    snprintf(out, sizeof out, "%s/sym", dir);
    snprintf(victim, sizeof victim, "%s/victim", dir);
    mkdir(out, 0755);
    mkdir(victim, 0755);
    char link[600];
    snprintf(link, sizeof link, "%s/cases", out);
    assert_int_equal(symlink(victim, link), 0);
    assert_int_equal(tu_sh("%s run %s -o %s --quiet 2>/dev/null", tu_tool(), scn, out), 2);
    assert_int_equal(tu_sh("ls -A %s | grep -q .", victim), 1); /* nothing written there */
}

static void test_names_cannot_escape(void **st)
{
    (void)st;
    write_tmp("e1.ini", "[shift]\nstart = 3\nduration = 1\n[case.../../x]\nscale.damping = 1\n");
    assert_int_equal(tu_sh("%s run %s/e1.ini -o %s/esc --quiet 2>/dev/null", tu_tool(), dir, dir), 2);
    write_tmp("e2.ini", "[shift]\nstart = 3\nduration = 1\n[figure./etc/x]\ntitle = t\n");
    assert_int_equal(tu_sh("%s run %s/e2.ini -o %s/esc --quiet 2>/dev/null", tu_tool(), dir, dir), 2);
    write_tmp("e3.ini", "[shift]\nstart = 3\nduration = 1\n[case.a]\nscale.damping = ../1, 2\n");
    assert_int_equal(tu_sh("%s run %s/e3.ini -o %s/esc --quiet 2>/dev/null", tu_tool(), dir, dir), 2);
    struct stat sb;
    char p[600];
    snprintf(p, sizeof p, "%s/x", dir);
    assert_int_not_equal(stat(p, &sb), 0);
}

static void test_unwritable_output(void **st)
{
    (void)st;
    const char *scn = write_tmp("u.ini", "[shift]\nstart = 3\nduration = 1\n[sim]\nend = 6\n");
    /* /proc does not take new directories, even for root */
    assert_int_equal(tu_sh("%s run %s -o /proc/shiftlab_nope --quiet 2>/dev/null", tu_tool(), scn), 2);
    assert_int_equal(tu_sh("%s run %s -o /dev/null --quiet 2>/dev/null", tu_tool(), scn), 2);
}

/* A bad [animation] key (in the file or from --set) fails the report before
** any case runs: exit 2, the scenario's own file:line or "--set", and no
** run directory left behind. */
static void test_bad_animation_key_fails_first(void **st)
{
    (void)st;
    const char *scn = write_tmp("badanim.ini", "[shift]\nstart = 3\nduration = 1\n[sim]\nend = 6\n"
                                               "[animation]\nfps = 10\nvideo = webp, avi\n");
    char scnp[512];
    snprintf(scnp, sizeof scnp, "%s", scn);
    assert_int_equal(tu_sh("%s report %s -o %s/ba1 --quiet 2>%s/ba1.err", tu_tool(), scnp, dir,
                           dir), 2);
    assert_int_equal(tu_sh("grep -q '%s:8: animation.video' %s/ba1.err", scnp, dir), 0);
    assert_int_equal(tu_sh("test -e %s/ba1", dir), 1);
    const char *ok = write_tmp("okanim.ini", "[shift]\nstart = 3\nduration = 1\n[sim]\nend = 6\n");
    char okp[512];
    snprintf(okp, sizeof okp, "%s", ok);
    assert_int_equal(tu_sh("%s report %s -o %s/ba2 --quiet --set animation.fps=0 2>%s/ba2.err",
                           tu_tool(), okp, dir, dir), 2);
    assert_int_equal(tu_sh("grep -q '^shiftlab: --set animation.fps: ' %s/ba2.err", dir), 0);
    assert_int_equal(tu_sh("test -e %s/ba2/cases", dir), 1);
}

static int setup(void **st)
{
    (void)st;
    return tu_mkdtemp(dir, sizeof dir, "sl_hard");
}

static int teardown(void **st)
{
    (void)st;
    return tu_rmrf(dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_kill_during_report),
        cmocka_unit_test(test_symlink_inside_outdir),
        cmocka_unit_test(test_names_cannot_escape),
        cmocka_unit_test(test_unwritable_output),
        cmocka_unit_test(test_bad_animation_key_fails_first),
    };
    return cmocka_run_group_tests_name("hardening", tests, setup, teardown);
}
