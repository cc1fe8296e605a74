/*
** test_fuzz_replay.c -- replays every input of tests/fuzz/corpus/TARGET/
** (seeds and the crashers that fuzzing found, kept as regressions) through
** its fuzz target, so `make test` (and `make check` under the sanitizers)
** guards the parsers without running a fuzzer.
*/
#include <dirent.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "fuzz/targets.c"

static int replay(const char *dir, int (*fn)(const uint8_t *, size_t))
{
    DIR *d = opendir(dir);
    if (!d) return -1;
    int n = 0;
    struct dirent *de;
    while ((de = readdir(d))) {
        if (de->d_name[0] == '.') continue;
        char p[1024];
        snprintf(p, sizeof p, "%s/%s", dir, de->d_name);
        sl_err e = {0};
        size_t len;
        char *buf = sl_read_file(p, 64u << 20, &len, &e);
        if (!buf) continue;
        fn((const uint8_t *)buf, len);
        free(buf);
        n++;
    }
    closedir(d);
    return n;
}

static void test_replay_scenario(void **st)
{
    (void)st;
    assert_true(replay("tests/fuzz/corpus/scenario", fuzz_scenario) > 0);
}

static void test_replay_csv(void **st)
{
    (void)st;
    assert_true(replay("tests/fuzz/corpus/csv", fuzz_csv) > 0);
}

static void test_replay_tmpl(void **st)
{
    (void)st;
    assert_true(replay("tests/fuzz/corpus/tmpl", fuzz_tmpl) > 0);
}

static void test_replay_netlist(void **st)
{
    (void)st;
    assert_true(replay("tests/fuzz/corpus/netlist", fuzz_netlist) > 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_replay_netlist),
        cmocka_unit_test(test_replay_scenario),
        cmocka_unit_test(test_replay_csv),
        cmocka_unit_test(test_replay_tmpl),
    };
    return cmocka_run_group_tests_name("fuzz_replay", tests, NULL, NULL);
}
