/*
** test_tmpl.c -- template expander: variables, loops over lists of maps,
** nested sections, conditionals and inverted sections, HTML escaping (a
** "<script>" title comes out inert), raw triple-stache, and the errors a
** template author meets (missing variable with name and line, unbalanced
** sections, unsafe template names).
*/
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "tmpl.h"

/* Renders text against data; returns the output (caller frees) or NULL with e set. */
static char *render(const char *text, const tmpl_val *data, sl_err *e)
{
    sl_buf out = {0};
    memset(e, 0, sizeof *e);
    if (tmpl_render("report.html", text, strlen(text), data, &out, e) != 0) {
        assert_null(out.data); /* untouched on error */
        return NULL;
    }
    return out.data ? out.data : sl_strdup("");
}

static void expect(const char *text, const tmpl_val *data, const char *want)
{
    sl_err e;
    char *got = render(text, data, &e);
    if (!got) print_error("render failed: %s\n", e.msg);
    assert_non_null(got);
    assert_string_equal(got, want);
    free(got);
}

static void expect_error(const char *text, const tmpl_val *data, const char *want)
{
    sl_err e;
    char *got = render(text, data, &e);
    if (got || !strstr(e.msg, want))
        print_error("template <<%s>>: got '%s', msg '%s', wanted '%s'\n", text,
                    got ? got : "(null)", e.msg, want);
    assert_null(got);
    assert_int_equal(e.code, SL_EXIT_INPUT);
    assert_non_null(strstr(e.msg, want));
}

/* A report-like model: title, scenario map, list of case maps, flags. */
static tmpl_val *model(void)
{
    tmpl_val *m = tmpl_map();
    tmpl_set_str(m, "title", "Upshift study");
    tmpl_set_num(m, "overshoot", 7.25);
    tmpl_set_bool(m, "yes", 1);
    tmpl_set_bool(m, "no", 0);
    tmpl_val *sc = tmpl_map();
    tmpl_set_str(sc, "name", "baseline");
    tmpl_set_str(sc, "hash", "ab12");
    assert_int_equal(tmpl_set(m, "scenario", sc), 0);
    tmpl_val *cases = tmpl_list();
    const char *names[] = {"c1", "c2", "c3"};
    for (int i = 0; i < 3; i++) {
        tmpl_val *c = tmpl_map();
        tmpl_set_str(c, "id", names[i]);
        tmpl_set_bool(c, "failed", i == 1);
        tmpl_val *tags = tmpl_list();
        for (int j = 0; j <= i; j++) tmpl_add(tags, tmpl_strf("t%d", j));
        tmpl_set(c, "tags", tags);
        assert_int_equal(tmpl_add(cases, c), 0);
    }
    tmpl_set(m, "cases", cases);
    tmpl_set(m, "empty", tmpl_list());
    return m;
}

static void test_variables(void **state)
{
    tmpl_val *m = model();
    expect("<h1>{{title}}</h1>", m, "<h1>Upshift study</h1>");
    expect("{{ title }} {{overshoot}} {{yes}}", m, "Upshift study 7.25 true");
    expect("{{scenario.name}}/{{scenario.hash}}", m, "baseline/ab12");
    expect("a{{! a comment\n spanning lines }}b", m, "ab");
    expect("no tags at all\n", NULL, "no tags at all\n");
    expect("", m, "");
    tmpl_free(&m);
    assert_null(m);
    tmpl_free(&m);
    tmpl_free(NULL);
}

static void test_loops(void **state)
{
    tmpl_val *m = model();
    expect("{{#cases}}[{{id}}]{{/cases}}", m, "[c1][c2][c3]");
    /* nested loop over each case's tags; {{.}} is the current item; outer
    ** names stay visible from inside */
    expect("{{#cases}}{{id}}:{{#tags}}{{.}}{{scenario.name}};{{/tags}} {{/cases}}", m,
           "c1:t0baseline; c2:t0baseline;t1baseline; c3:t0baseline;t1baseline;t2baseline; ");
    /* a map as section pushes it as the context */
    expect("{{#scenario}}{{name}}@{{hash}} in {{title}}{{/scenario}}", m,
           "baseline@ab12 in Upshift study");
    expect("{{#empty}}x{{/empty}}{{^empty}}none{{/empty}}", m, "none");
    tmpl_free(&m);
}

static void test_conditionals(void **state)
{
    tmpl_val *m = model();
    expect("{{#yes}}Y{{/yes}}{{#no}}N{{/no}}{{^no}}not-no{{/no}}{{^yes}}not-yes{{/yes}}", m,
           "Ynot-no");
    expect("{{#cases}}{{id}}{{#failed}} FAILED{{/failed}}{{^failed}} ok{{/failed}}\n{{/cases}}",
           m, "c1 ok\nc2 FAILED\nc3 ok\n");
    tmpl_free(&m);
}

static void test_escaping(void **state)
{
    tmpl_val *m = tmpl_map();
    tmpl_set_str(m, "title", "<script>alert(1)</script>");
    tmpl_set_str(m, "q", "a&b \"c\" 'd'");
    tmpl_set_str(m, "svg", "<svg><path d='M0 0'/></svg>");
    expect("<title>{{title}}</title>", m,
           "<title>&lt;script&gt;alert(1)&lt;/script&gt;</title>");
    expect("<a title=\"{{q}}\">", m, "<a title=\"a&amp;b &quot;c&quot; &#39;d&#39;\">");
    expect("{{{svg}}}", m, "<svg><path d='M0 0'/></svg>");
    expect("{{{ title }}}", m, "<script>alert(1)</script>");
    tmpl_free(&m);
}

static void test_errors(void **state)
{
    tmpl_val *m = model();
    expect_error("<html>\n<head>\n<title>{{titel}}</title>", m,
                 "report.html:3: missing variable 'titel'");
    expect_error("line1\n{{#cases}}\n{{nope}}\n{{/cases}}", m,
                 "report.html:3: missing variable 'nope'");
    expect_error("{{scenario.nope}}", m, "report.html:1: missing variable 'scenario.nope'");
    expect_error("\n{{#missing}}x{{/missing}}", m, "report.html:2: missing section value 'missing'");
    expect_error("a\n{{#cases}}\nb\n", m, "report.html:2: section 'cases' is never closed");
    expect_error("a\n\n{{/cases}}", m,
                 "report.html:3: '{{/cases}}' closes a section that was never opened");
    expect_error("{{#cases}}\n{{#yes}}\n{{/cases}}\n{{/yes}}", m,
                 "report.html:3: '{{/cases}}' closes section 'yes' opened at line 2");
    expect_error("x\n{{title", m, "report.html:2: unterminated tag");
    expect_error("{{{title}}", m, "report.html:1: unterminated tag");
    expect_error("{{>partial}}", m, "report.html:1: unsupported tag");
    expect_error("{{&title}}", m, "report.html:1: unsupported tag");
    expect_error("{{}}", m, "report.html:1: invalid name ''");
    expect_error("{{a..b}}", m, "report.html:1: invalid name 'a..b'");
    expect_error("{{a b}}", m, "report.html:1: invalid name 'a b'");
    expect_error("{{cases}}", m, "report.html:1: 'cases' is a list and cannot be printed");
    expect_error("{{scenario}}", m, "report.html:1: 'scenario' is a map and cannot be printed");
    tmpl_free(&m);

    /* nesting depth is bounded */
    sl_buf b = {0};
    for (int i = 0; i <= TMPL_MAX_DEPTH; i++) sl_buf_puts(&b, "{{#a}}");
    expect_error(b.data, NULL, "report.html:1: sections nested deeper than 32");
    sl_buf_free(&b);
}

/* Exponential expansion (nested loops with empty bodies) stops with an error. */
static void test_work_bound(void **state)
{
    tmpl_val *m = tmpl_map();
    tmpl_val *l = tmpl_list();
    for (int i = 0; i < 10; i++) tmpl_add(l, tmpl_num(i));
    tmpl_set(m, "l", l);
    sl_buf b = {0};
    for (int i = 0; i < 12; i++) sl_buf_puts(&b, "{{#l}}");
    for (int i = 0; i < 12; i++) sl_buf_puts(&b, "{{/l}}");
    expect_error(b.data, m, "expansion too large");
    sl_buf_free(&b);

    /* explicit limits: output bound */
    tmpl_limits lim = {100, 0};
    sl_buf out = {0};
    sl_err e;
    const char *t = "{{#l}}0123456789abcdef{{/l}}{{#l}}0123456789abcdef{{/l}}";
    assert_int_equal(tmpl_render_ex("small", t, strlen(t), m, &lim, &out, &e), -1);
    assert_non_null(strstr(e.msg, "small:1: output larger than 100 bytes"));
    assert_null(out.data);
    lim.max_output = 1000;
    assert_int_equal(tmpl_render_ex("small", t, strlen(t), m, &lim, &out, &e), 0);
    assert_int_equal(out.len, 320);
    sl_buf_free(&out);
    tmpl_free(&m);
}

static void test_model_ownership(void **state)
{
    tmpl_val *m = tmpl_map(), *l = tmpl_list(), *s = tmpl_str("x");
    assert_int_equal(tmpl_set(m, "bad.key", s), -1); /* caller still owns s */
    assert_int_equal(tmpl_set(m, "", s), -1);
    assert_int_equal(tmpl_add(m, s), -1);            /* m is not a list */
    assert_int_equal(tmpl_set(m, "k", s), 0);
    assert_int_equal(tmpl_add(l, s), -1);            /* s already has a parent */
    assert_int_equal(tmpl_set(m, "l", l), 0);
    assert_int_equal(tmpl_add(l, m), -1);            /* would contain itself */
    assert_int_equal(tmpl_add(l, l), -1);
    assert_int_equal(tmpl_set_str(m, "k", "replaced"), 0);
    expect("{{k}}", m, "replaced");
    tmpl_free(&m);
}

static void test_render_file(void **state)
{
    char dir[] = "/tmp/test_tmpl_XXXXXX";
    assert_non_null(mkdtemp(dir));
    char *path = sl_aprintf("%s/page.html", dir);
    const char *text = "<h1>{{title}}</h1>\n<p>{{missing}}</p>\n";
    sl_err e;
    assert_int_equal(sl_write_file_atomic(path, text, strlen(text), &e), 0);
    tmpl_val *m = tmpl_map();
    tmpl_set_str(m, "title", "T");
    sl_buf out = {0};
    assert_int_equal(tmpl_render_file(dir, "page.html", m, &out, &e), -1);
    char *want = sl_aprintf("%s/page.html:2: missing variable 'missing'", dir);
    assert_string_equal(e.msg, want);
    free(want);
    tmpl_set_str(m, "missing", "here");
    assert_int_equal(tmpl_render_file(dir, "page.html", m, &out, &e), 0);
    assert_string_equal(out.data, "<h1>T</h1>\n<p>here</p>\n");
    sl_buf_free(&out);

    const char *bad[] = {"../page.html", "..", "a/b.html", "/etc/passwd", ".hidden", "a..b",
                         ""};
    for (size_t i = 0; i < sizeof bad / sizeof *bad; i++) {
        assert_int_equal(tmpl_render_file(dir, bad[i], m, &out, &e), -1);
        assert_int_equal(e.code, SL_EXIT_INPUT);
        assert_non_null(strstr(e.msg, "rejected"));
    }
    assert_int_equal(tmpl_render_file(dir, "absent.html", m, &out, &e), -1);
    assert_non_null(strstr(e.msg, "absent.html"));
    assert_null(out.data);
    tmpl_free(&m);
    unlink(path);
    rmdir(dir);
    free(path);
}

/* Odd bytes (NULs, lone braces, unbalanced stuff) never crash. */
static void test_odd_bytes(void **state)
{
    static const char t1[] = "a\0{{title}}\0{ {{ }} }}}{{{";
    tmpl_val *m = model();
    sl_buf out = {0};
    sl_err e;
    assert_int_equal(tmpl_render("x", t1, sizeof t1 - 1, m, &out, &e), -1);
    static const char t2[] = "a\0{{title}}\0}}";
    assert_int_equal(tmpl_render("x", t2, sizeof t2 - 1, m, &out, &e), 0);
    assert_int_equal(out.len, sizeof t2 - 1 - 9 + 13);
    assert_memory_equal(out.data, "a\0Upshift study\0}}", out.len);
    sl_buf_free(&out);
    tmpl_free(&m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_variables),   cmocka_unit_test(test_loops),
        cmocka_unit_test(test_conditionals), cmocka_unit_test(test_escaping),
        cmocka_unit_test(test_errors),      cmocka_unit_test(test_work_bound),
        cmocka_unit_test(test_model_ownership), cmocka_unit_test(test_render_file),
        cmocka_unit_test(test_odd_bytes),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
