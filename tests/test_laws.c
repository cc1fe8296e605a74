/*
** test_laws.c -- src/laws.c signals: sig_at (the table lookup that starts at
** the interval of the signal's last query) gives bit for bit what sig_value's
** bisection gives, for queries forward, backward and at random, on tables with
** repeated times (steps), at and outside the ends.
*/
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>

#include "laws.h"

static int same_bits(double a, double b) { return memcmp(&a, &b, sizeof a) == 0; }

/* every query of q through one signal, hint carried from query to query */
static void check_queries(sl_sig *s, const double *q, int nq)
{
    for (int i = 0; i < nq; i++) {
        double want = sig_value(s, q[i]), got = sig_at(s, q[i]);
        if (!same_bits(want, got))
            fail_msg("query %d, t = %.17g: sig_at %.17g, sig_value %.17g", i, q[i], got, want);
    }
}

static void test_sig_at_matches_bisection(void **st)
{
    (void)st;
    static sl_sig s; /* 4 kB: not on the stack */
    memset(&s, 0, sizeof s);
    /* a clutch-like schedule with a step (repeated time) and a plateau */
    const double tv[][2] = {{0, 0},    {10, 0},   {10.4, 313.3}, {12.2, 313.3},
                            {12.2, 900}, {12.4, 2000}, {15, -7.5}, {15, 1e-300}, {20, 3}};
    int n = (int)(sizeof tv / sizeof tv[0]);
    for (int i = 0; i < n; i++) assert_int_equal(sig_table_add(&s, tv[i][0], tv[i][1]), 0);
    double q[4000];
    int nq = 0;
    for (int k = 0; k <= 1200; k++) q[nq++] = -1 + k * (22.0 / 1200); /* forward */
    for (int k = 1200; k >= 0; k--) q[nq++] = -1 + k * (22.0 / 1200); /* backward */
    for (int i = 0; i < n; i++) { /* the table times themselves, and their neighbours */
        q[nq++] = tv[i][0];
        q[nq++] = nextafter(tv[i][0], -1e9);
        q[nq++] = nextafter(tv[i][0], 1e9);
    }
    uint64_t r = 88172645463325252u; /* xorshift: jumps across intervals */
    while (nq < 4000) {
        r ^= r << 13, r ^= r >> 7, r ^= r << 17;
        q[nq++] = -2 + 25.0 * (double)(r >> 11) / 9007199254740992.0;
    }
    check_queries(&s, q, nq);
    /* a stale or foreign hint is only a guess */
    s.hint = 1000;
    check_queries(&s, q, 50);
    s.hint = -3;
    check_queries(&s, q + 1201, 50);
}

static void test_sig_at_other_signals(void **st)
{
    (void)st;
    static sl_sig s;
    sig_const(&s, 4.25);
    assert_true(same_bits(sig_at(&s, 3), sig_value(&s, 3)));
    memset(&s, 0, sizeof s);
    s.type = SIG_TABLE; /* empty table */
    assert_true(sig_at(&s, 1) == 0);
    memset(&s, 0, sizeof s);
    assert_int_equal(sig_table_add(&s, 2, 5), 0); /* one point: constant */
    assert_true(sig_at(&s, 1) == 5 && sig_at(&s, 2) == 5 && sig_at(&s, 9) == 5);
    memset(&s, 0, sizeof s);
    s.type = SIG_RAMP;
    s.start = 1, s.duration = 2, s.height = 3, s.offset = -1;
    for (double t = 0; t < 4; t += 0.125) assert_true(same_bits(sig_at(&s, t), sig_value(&s, t)));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sig_at_matches_bisection),
        cmocka_unit_test(test_sig_at_other_signals),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
