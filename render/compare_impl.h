/*
** compare_impl.h -- what the files of the compare view share (not public:
** compare.h is the interface). compare.c runs the comparison (run
** directories, metrics, results), compare_rules.c holds the [compare]
** tolerance rules, compare_curves.c the tube comparison of curves and their
** overlay plots, compare_images.c the figures, compare_html.c the diff
** report and the summaries.
*/
#ifndef SL_COMPARE_IMPL_H
#define SL_COMPARE_IMPL_H

#include "compare.h"

enum { RULE_REL, RULE_EXACT, RULE_IGNORE };

typedef struct rule {
    char *pat;
    int kind;
    double rel, abs; /* abs < 0: not given (use the kind's default floor) */
    char *where;     /* "FILE:LINE" or "--tol" for messages and the report */
    int used;        /* some name matched it (an unused --tol is a typo) */
} rule;

typedef struct rules {
    rule *v;
    size_t n;
} rules;

typedef struct chain {
    const rules *sets[4];
    int n;
} chain;

/* compare.c */
int cmp_is_file(const char *p);
void cmp_fmtn(char *out, size_t n, double v);
int cmp_is_difference(int status);
const char *cmp_status_word(int status);
void cmp_markup_escape(sl_buf *b, const char *s);
void cmp_safe_part(sl_buf *b, const char *s);
int cmp_copy_file(const char *from, const char *to, sl_err *e);
cmp_case *cmp_add_case(cmp_result *r, const char *id, int status, char *note);
cmp_signal *cmp_add_signal(cmp_result *r, const char *case_id, const char *name);
cmp_image *cmp_add_image(cmp_result *r, const char *name);
int cmp_sig_order(const void *pa, const void *pb);
double cmp_metric_badness(const cmp_metric *m);

/* compare_rules.c */
void cmp_rules_free(rules *rs);
int cmp_rule_add_spec(rules *rs, const char *spec, sl_err *e);
int cmp_rules_from_ini(rules *rs, const char *path, int optional, sl_err *e);
void cmp_rules_append(rules *dst, const rules *src);
/* A rule no name matched is a typo, not a tolerance: -1 with e naming it
** (only the --tol rules when only_cli), else 0. */
int cmp_rule_unused(const rules *rs, int only_cli, sl_err *e);
/* Warns on stderr about each compare.ini rule of rs that matched nothing (a
** shared compare.ini may hold rules for other runs, so it is not an error). */
void cmp_rule_warn_unused(const rules *rs);
const rule *cmp_rule_lookup(const chain *c, const char *name);

/* compare_curves.c */
int cmp_ends_with(const char *s, const char *suf);
int cmp_curves(cmp_result *r, const char *case_id, const char *bpath, const char *npath,
               const chain *ch, const cmp_opts *o, int *nplots, sl_err *e);

/* compare_images.c */
int cmp_images(cmp_result *r, const char *base_dir, const char *new_dir, const cmp_opts *o,
               sl_err *e);

/* compare_html.c */
int cmp_write_report(cmp_result *r, const cmp_opts *o, const rules *all, sl_err *e);

#endif
