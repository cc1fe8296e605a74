/*
** test_modal.c -- modal analysis: a two-inertia-spring system against its
** closed form; the gearbox's low-gear state count and its shuffle
** (output-shaft) mode against gb_derived.shuffle_hz; the mesh modes against
** physics.md section 4.3 (9.7-12.2 kHz, reported).
*/
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "modal.h"
#include "netlist.h"

static const char TWO_MASS[] =
    "# J1 -- k -- J2, free-free\n"
    "param J1 = 1\nparam J2 = 2\nparam k = 100\n"
    "I J1 ${J1} w0=1\nI J2 ${J2}\nC K ${k}\n"
    "1 w1\n1 w2\n0 n\n"
    "bond w1 -> J1\nbond w2 -> J2\nbond w1 -> n -> w2\nbond n -> K\n"
    "out w2 = flow(J2)\n";

static void test_two_inertia_spring(void **st)
{
    (void)st;
    sl_err e = {0};
    nl_model *m = nl_parse(TWO_MASS, strlen(TWO_MASS), "two_mass.bg", NULL, NULL, &e);
    if (!m) fail_msg("%s", e.msg);
    bg_prog *p = nl_prog(m);
    assert_int_equal(bg_nstates(p), 3);
    double x[3];
    bg_initial_state(p, x);
    modal_result r;
    assert_int_equal(modal_analyse(p, nl_graph(m), NULL, 0, 0, x, "free-free", &r, &e), 0);
    double f = sqrt(100 * (1.0 / 1 + 1.0 / 2)) / (2 * M_PI);
    assert_int_equal(r.nosc, 1);
    const modal_mode *M = modal_nearest(&r, f);
    assert_non_null(M);
    print_message("two-mass: f = %.9g Hz, closed form %.9g Hz, zeta %.3g (%s)\n", M->freq_hz, f,
                  M->zeta, M->members);
    assert_true(fabs(M->freq_hz - f) < 1e-6 * f);
    assert_true(fabs(M->zeta) < 1e-6);
    /* the rigid-body mode: one zero eigenvalue */
    int zeros = 0;
    for (int i = 0; i < r.nmodes; i++)
        if (!r.modes[i].oscillatory && fabs(r.modes[i].re) < 1e-6) zeros++;
    assert_int_equal(zeros, 1);
    modal_result_free(&r);
    nl_free(&m);
}

static void test_gearbox_modes(void **st)
{
    (void)st;
    sc_case c;
    memset(&c, 0, sizeof c);
    snprintf(c.id, sizeof c.id, "baseline");
    sc_defaults(&c.P);
    modal_result r[3];
    gb_derived D;
    sl_err e = {0};
    if (modal_gearbox(&c, r, &D, &e) != 3) fail_msg("%s", e.msg);
    sl_buf b = {0};
    modal_table_text(r, 3, 0, &b);
    print_message("%s", b.data);
    sl_buf_free(&b);
    assert_int_equal(r[0].n, 12);
    assert_int_equal(r[0].nu, 1);
    for (int k = 0; k < 3; k += 2) {
        const modal_mode *M = modal_nearest(&r[k], D.shuffle_hz);
        assert_non_null(M);
        print_message("%s: shuffle %.4g Hz (closed form %.4g Hz), zeta %.3f, %s\n", r[k].label,
                      M->freq_hz, D.shuffle_hz, M->zeta, M->members);
        assert_true(fabs(M->freq_hz - D.shuffle_hz) < 0.05 * D.shuffle_hz);
        assert_non_null(strstr(M->members, "J_out"));
    }
    /* mesh modes of the low gear: the three highest oscillatory frequencies */
    int n = r[0].nosc;
    assert_true(n >= 3);
    for (int i = n - 3; i < n; i++)
        print_message("low gear mode %d: %.4g Hz (physics.md 4.3 estimate 9.7-12.2 kHz), %s\n",
                      i + 1, r[0].modes[i].freq_hz, r[0].modes[i].members);
    for (int k = 0; k < 3; k++) modal_result_free(&r[k]);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_two_inertia_spring),
        cmocka_unit_test(test_gearbox_modes),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
