/*
** targets.c -- the fuzz targets (see targets.h).
*/
#include "targets.h"

#include <stdlib.h>
#include <string.h>

#include "csv.h"
#include "netlist.h"
#include "scenario.h"
#include "tmpl.h"

int fuzz_scenario(const uint8_t *d, size_t n)
{
    sl_err e = {0};
    scenario *s = sc_load_mem("fuzz.ini", (const char *)d, n, &e);
    if (s) {
        sl_buf b = {0};
        sc_resolved_ini(s, &b);
        for (int i = 0; i < s->ncases && i < 4; i++) sc_case_ini(&s->cases[i], &b);
        sl_buf_free(&b);
        sc_free(&s);
    } else if (e.msg[0] == 0) {
        abort(); /* a failure must say why */
    }
    return 0;
}

int fuzz_csv(const uint8_t *d, size_t n)
{
    sl_table t;
    sl_err e = {0};
    if (sl_table_parse((const char *)d, n, "fuzz.csv", &t, &e) == 0) {
        volatile double acc = 0;
        for (size_t i = 0; i < t.nrows * (size_t)t.ncols; i++) acc += t.data[i];
        (void)sl_table_col(&t, "time_s");
        sl_table_free(&t);
    }
    return 0;
}

int fuzz_tmpl(const uint8_t *d, size_t n)
{
    tmpl_val *root = tmpl_map();
    tmpl_set_str(root, "title", "<t>");
    tmpl_set_num(root, "n", 3);
    tmpl_set_bool(root, "flag", 1);
    tmpl_val *list = tmpl_list();
    for (int i = 0; i < 3; i++) {
        tmpl_val *m = tmpl_map();
        tmpl_set_str(m, "name", "x&y");
        tmpl_set_num(m, "value", i);
        tmpl_add(list, m);
    }
    tmpl_set(root, "items", list);
    tmpl_limits lim = {1 << 20, 1 << 16};
    sl_buf out = {0};
    sl_err e = {0};
    tmpl_render_ex("fuzz.html", (const char *)d, n, root, &lim, &out, &e);
    sl_buf_free(&out);
    tmpl_free(&root);
    return 0;
}

int fuzz_netlist(const uint8_t *d, size_t n)
{
    sl_err e = {0};
    nl_model *m = nl_parse((const char *)d, n, "fuzz.bg", NULL, NULL, &e);
    if (m) nl_free(&m);
    else if (e.msg[0] == 0) abort();
    return 0;
}
