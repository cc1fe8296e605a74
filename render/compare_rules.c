/*
** compare_rules.c -- the [compare] tolerance rules: parsing (compare.ini, the scenario's
** [compare] section, --tol) and the lookup chain, most specific first.
*/
#include "compare_impl.h"

#include <dirent.h>
#include <errno.h>
#include <fnmatch.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "csv.h"
#include "imgdiff.h"
#include "json.h"
#include "plot.h"
#include "rundir.h"
#include "tmpl.h"

#define INI_MAX_FILE ((size_t)4 << 20)
#define MAX_RULE_NAME 256

/* {=========================== tolerance rules ============================= */



void cmp_rules_free(rules *rs)
{
    for (size_t i = 0; i < rs->n; i++) {
        free(rs->v[i].pat);
        free(rs->v[i].where);
    }
    free(rs->v);
    rs->v = NULL;
    rs->n = 0;
}

static char *trim(char *s)
{
    while (*s == ' ' || *s == '\t') s++;
    size_t n = strlen(s);
    while (n && (s[n - 1] == ' ' || s[n - 1] == '\t' || s[n - 1] == '\r' || s[n - 1] == '\n'))
        s[--n] = 0;
    return s;
}

static int parse_num(const char *s, double *out)
{
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s || *end || errno || !isfinite(v) || v < 0) return -1;
    *out = v;
    return 0;
}

/* Parses "NAME=VALUE" (already split) into a rule appended to rs. where names
** the origin for error messages. */
static int rule_add(rules *rs, const char *name, const char *value, const char *where, sl_err *e)
{
    rule r = {0};
    r.abs = -1;
    if (!*name || strlen(name) > MAX_RULE_NAME)
        return sl_seterr(e, SL_EXIT_INPUT, "%s: tolerance: bad name '%s'", where, name);
    if (strcmp(value, "exact") == 0) {
        r.kind = RULE_EXACT;
    } else if (strcmp(value, "ignore") == 0) {
        r.kind = RULE_IGNORE;
    } else {
        char buf[128];
        snprintf(buf, sizeof buf, "%s", value);
        char *colon = strchr(buf, ':');
        if (colon) *colon = 0;
        r.kind = RULE_REL;
        if (parse_num(trim(buf), &r.rel) != 0 || (colon && parse_num(trim(colon + 1), &r.abs) != 0))
            return sl_seterr(e, SL_EXIT_INPUT,
                             "%s: tolerance %s=%s: expected REL, REL:ABS (non-negative numbers), "
                             "exact or ignore",
                             where, name, value);
    }
    r.pat = sl_strdup(name);
    r.where = sl_strdup(where);
    rs->v = sl_reallocarray(rs->v, rs->n + 1, sizeof *rs->v);
    rs->v[rs->n++] = r;
    return 0;
}

/* Parses "NAME=VALUE" from the command line. */
int cmp_rule_add_spec(rules *rs, const char *spec, sl_err *e)
{
    const char *eq = strchr(spec, '=');
    if (!eq) return sl_seterr(e, SL_EXIT_INPUT, "--tol %s: expected NAME=VALUE", spec);
    char *name = sl_strndup(spec, (size_t)(eq - spec));
    char *tn = trim(name);
    char *val = sl_strdup(eq + 1);
    int rc = rule_add(rs, tn, trim(val), "--tol", e);
    free(name);
    free(val);
    return rc;
}

/* Adds the rules of the [compare] section of an INI file. A missing file is
** not an error when optional; a malformed line in the section is (file:line). */
int cmp_rules_from_ini(rules *rs, const char *path, int optional, sl_err *e)
{
    if (!cmp_is_file(path)) {
        if (optional) return 0;
        return sl_seterr(e, SL_EXIT_INPUT, "%s: cannot open", path);
    }
    char *text = sl_read_file(path, INI_MAX_FILE, NULL, e);
    if (!text) return -1;
    int in = 0, line = 0, rc = 0;
    char *save = NULL;
    for (char *l = text; l && rc == 0; l = save) {
        char *nl = strchr(l, '\n');
        save = nl ? nl + 1 : NULL;
        if (nl) *nl = 0;
        line++;
        /* strip comments: ';' or '#' at the start or after whitespace */
        for (char *c = l; *c; c++)
            if ((*c == ';' || *c == '#') && (c == l || c[-1] == ' ' || c[-1] == '\t')) {
                *c = 0;
                break;
            }
        char *s = trim(l);
        if (!*s) continue;
        if (*s == '[') {
            char *close = strchr(s, ']');
            if (close) *close = 0;
            in = strcmp(trim(s + 1), "compare") == 0;
            continue;
        }
        if (!in) continue;
        char *eq = strchr(s, '=');
        if (!eq) eq = strchr(s, ':');
        char where[1100];
        snprintf(where, sizeof where, "%s:%d", path, line);
        if (!eq) {
            rc = sl_seterr(e, SL_EXIT_INPUT, "%s: expected NAME = VALUE in [compare]", where);
            break;
        }
        *eq = 0;
        rc = rule_add(rs, trim(s), trim(eq + 1), where, e);
    }
    free(text);
    return rc;
}

/* Appends copies of src's rules to dst. */
void cmp_rules_append(rules *dst, const rules *src)
{
    for (size_t i = 0; i < src->n; i++) {
        dst->v = sl_reallocarray(dst->v, dst->n + 1, sizeof *dst->v);
        rule *d = &dst->v[dst->n++];
        *d = src->v[i];
        d->pat = sl_strdup(src->v[i].pat);
        d->where = sl_strdup(src->v[i].where);
    }
}

/* A chain of rule sets, lowest priority first. */

static int is_special(const char *name)
{
    return strcmp(name, "time_s") == 0 || strcmp(name, "time") == 0 ||
           strncmp(name, "figures.", 8) == 0;
}

int cmp_rule_unused(const rules *rs, int only_cli, sl_err *e)
{
    for (size_t i = 0; i < rs->n; i++) {
        const rule *ru = &rs->v[i];
        if (ru->used || (only_cli && strcmp(ru->where, "--tol") != 0)) continue;
        if (is_special(ru->pat) && strncmp(ru->pat, "figures.", 8) != 0) continue;
        return sl_seterr(e, SL_EXIT_INPUT, "%s: tolerance %s: matches no signal, metric or "
                         "figure setting of these directories (names are trajectory.csv "
                         "columns, metrics.json keys, time_s, figures.rms, figures.max_pixels; "
                         "* and ? match)", ru->where, ru->pat);
    }
    return 0;
}

void cmp_rule_warn_unused(const rules *rs)
{
    for (size_t i = 0; i < rs->n; i++) {
        const rule *ru = &rs->v[i];
        if (ru->used || strcmp(ru->where, "--tol") == 0) continue;
        if (is_special(ru->pat) && strncmp(ru->pat, "figures.", 8) != 0) continue;
        fprintf(stderr, "compare: warning: %s: tolerance %s matches nothing in these "
                        "directories (kept: a shared compare.ini may name other runs' signals)\n",
                ru->where, ru->pat);
    }
}

/* The highest-priority rule matching name (patterns for ordinary names;
** special names only match literally), or NULL. */
const rule *cmp_rule_lookup(const chain *c, const char *name)
{
    int special = is_special(name);
    for (int k = c->n - 1; k >= 0; k--) {
        const rules *rs = c->sets[k];
        for (size_t i = rs->n; i-- > 0;) {
            const char *pat = rs->v[i].pat;
            /* the sets are the caller's (non-const) rules: mark the match */
            if (special || is_special(pat)) {
                if (strcmp(pat, name) == 0) return (((rule *)rs->v)[i].used = 1, &rs->v[i]);
            } else if (fnmatch(pat, name, 0) == 0) {
                return (((rule *)rs->v)[i].used = 1, &rs->v[i]);
            }
        }
    }
    return NULL;
}

/* }========================================================================= */

