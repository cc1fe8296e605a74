/*
** test_util.c -- the shared helpers of src/util.c that carry the error
** convention: sl_seterr, sl_exit_code (code -> process exit code) and
** sl_err_optional (an unavailable optional capability, not bad input).
*/
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <string.h>

#include "util.h"

static void test_error_convention(void **st)
{
    (void)st;
    sl_err e = {0};
    assert_int_equal(sl_seterr(&e, SL_EXIT_SOLVER, "case %s: t = %g", "bad", 1.5), -1);
    assert_string_equal(e.msg, "case bad: t = 1.5");
    assert_int_equal(sl_exit_code(&e), SL_EXIT_SOLVER);
    assert_false(sl_err_optional(&e));
    sl_seterr(&e, SL_ERR_UNAVAILABLE, "glr: no context");
    assert_int_equal(sl_exit_code(&e), SL_EXIT_INPUT); /* a command still fails with 2 */
    assert_true(sl_err_optional(&e));
    sl_seterr(&e, SL_EXIT_INPUT, "x.ini:3: sim.end: not a number");
    assert_int_equal(sl_exit_code(&e), SL_EXIT_INPUT);
    assert_false(sl_err_optional(&e));
    /* a key from --set has no line: "--set key:", wherever the message is made */
    sl_seterr(&e, SL_EXIT_INPUT, "case c: %s:%d: drive.shifts: bad", "--set", 0);
    assert_string_equal(e.msg, "case c: --set drive.shifts: bad");
    sl_seterr(&e, SL_EXIT_DIFF, "differs");
    assert_int_equal(sl_exit_code(&e), SL_EXIT_DIFF);
    e.code = 0; /* a failure nobody classified is bad input, never success */
    assert_int_equal(sl_exit_code(&e), SL_EXIT_INPUT);
    assert_int_equal(sl_exit_code(NULL), SL_EXIT_INPUT);
    assert_false(sl_err_optional(NULL));
    assert_int_equal(sl_seterr(NULL, SL_EXIT_INPUT, "ignored"), -1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_error_convention),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
