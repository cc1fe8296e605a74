/*
** trans_case.c -- the transmission of one case or study sample: the
** scenario's description with the case's transmission keys applied (see
** "cases and studies" in trans.h). The overrides replace the keys they name
** in a shallow copy of the scenario's key list (shift.N.start_s and
** shift.N.duration_s rewrite item N of drive.shifts), and the copy is
** parsed by tr_parse, so a case is checked exactly as the file is and its
** messages name the case key's file and line.
*/
#include "trans.h"

#include "scenario.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Rewrites field f (0 start, 1 duration) of item k (0-based) of a
** drive.shifts value; returns a heap string or NULL when the item is not
** there (tr_parse has accepted the value, so its items are well formed). */
static char *shift_rewrite(const char *shifts, int k, int f, const char *val)
{
    sl_buf b = {0};
    const char *p = shifts;
    int item = 0, done = 0;
    while (*p) {
        size_t len = strcspn(p, ",");
        if (item == k) {
            const char *at = memchr(p, '@', len);
            const char *co = at ? memchr(at, ':', len - (size_t)(at - p)) : NULL;
            if (!at || !co) break;
            const char *co2 = memchr(co + 1, ':', len - (size_t)(co + 1 - p));
            const char *end = p + len;
            sl_buf_printf(&b, "%.*s", (int)(at + 1 - p), p);
            if (f == 0) sl_buf_printf(&b, "%s%.*s", val, (int)(end - co), co);
            else {
                sl_buf_printf(&b, "%.*s%s", (int)(co + 1 - (at + 1)), at + 1, val);
                if (co2) sl_buf_printf(&b, "%.*s", (int)(end - co2), co2);
            }
            done = 1;
        } else {
            sl_buf_printf(&b, "%.*s", (int)len, p);
        }
        p += len;
        if (*p == ',') {
            sl_buf_puts(&b, ",");
            p++;
        }
        item++;
    }
    if (!done) {
        sl_buf_free(&b);
        return NULL;
    }
    char *r = sl_strdup(b.data);
    sl_buf_free(&b);
    return r;
}

/* Replaces section.key in place (its order among the sections stays), or
** appends it. The strings are borrowed. */
static void set_kv(scenario *c, const char *sec, const char *key, const char *val,
                   const char *file, int line)
{
    sc_kv *o = NULL;
    for (int j = c->nkv - 1; j >= 0 && !o; j--)
        if (strcmp(c->kv[j].section, sec) == 0 && strcmp(c->kv[j].key, key) == 0) o = &c->kv[j];
    if (!o) {
        o = &c->kv[c->nkv++];
        o->section = (char *)sec;
        o->key = (char *)key;
    }
    o->value = (char *)val;
    o->file = (char *)file;
    o->line = line;
}

tr_desc *tr_parse_over(const scenario *s, int n, const char *const *keys,
                       const char *const *vals, const char *const *wfile, const int *wline,
                       sl_err *e)
{
    scenario c = *s;
    c.kv = sl_calloc((size_t)s->nkv + (size_t)n + 1, sizeof(sc_kv));
    memcpy(c.kv, s->kv, sizeof(sc_kv) * (size_t)s->nkv);
    c.nkv = s->nkv;
    char **owned = sl_calloc((size_t)n * 3 + 1, sizeof(char *));
    int nown = 0;
    tr_desc *t = NULL;
    for (int i = 0; i < n; i++) {
        const char *dot = strrchr(keys[i], '.');
        if (!dot) continue;
        char *sec = sl_aprintf("%.*s", (int)(dot - keys[i]), keys[i]);
        owned[nown++] = sec;
        const char *key = dot + 1;
        const char *file = wfile && wfile[i] ? wfile[i] : s->path;
        int line = wline ? wline[i] : 0;
        if (strncmp(sec, "shift.", 6) == 0) {
            /* item N of drive.shifts, in the list as overridden so far */
            int k = atoi(sec + 6) - 1;
            const sc_kv *dk = NULL;
            for (int j = c.nkv - 1; j >= 0 && !dk; j--)
                if (strcmp(c.kv[j].section, "drive") == 0 && strcmp(c.kv[j].key, "shifts") == 0)
                    dk = &c.kv[j];
            char *nv = dk ? shift_rewrite(dk->value, k, strcmp(key, "start_s") == 0 ? 0 : 1,
                                          vals[i])
                          : NULL;
            if (!nv) {
                sl_seterr(e, SL_EXIT_INPUT, "%s:%d: %s: the drive has no shift %d", file, line,
                          keys[i], k + 1);
                goto out;
            }
            owned[nown++] = nv;
            set_kv(&c, "drive", "shifts", nv, file, line);
            continue;
        }
        set_kv(&c, sec, key, vals[i], file, line);
    }
    t = tr_parse(&c, e);
    for (int i = 0; t && i < n; i++)
        if (t->drive.has_profile && strcmp(keys[i], "drive.input_torque_Nm") == 0) {
            /* the profile gives the input torque: the case's value would be ignored */
            sl_seterr(e, SL_EXIT_INPUT, "%s:%d: %s: has no effect with drive.torque_profile, "
                      "which gives the input torque over time (the profile cannot vary)",
                      wfile && wfile[i] ? wfile[i] : s->path, wline ? wline[i] : 0, keys[i]);
            tr_free(&t);
        }
out:
    for (int i = 0; i < nown; i++) free(owned[i]);
    free(owned);
    free(c.kv);
    return t;
}

tr_desc *tr_for_case(const scenario *s, const sc_case *c, int *own, sl_err *e)
{
    *own = 0;
    if (!s->trans) return NULL;
    const char *keys[SC_MAX_OVER], *vals[SC_MAX_OVER], *files[SC_MAX_OVER];
    int lines[SC_MAX_OVER], n = 0;
    char sec[sizeof c->group + 8];
    snprintf(sec, sizeof sec, "case.%s", c->group);
    for (int k = 0; k < c->nover && n < SC_MAX_OVER; k++) {
        char h[4];
        if (tr_key_check(s->trans, c->over_key[k], h, sizeof h) != 1) continue;
        const sc_kv *kv = NULL;
        sc_get(s, sec, c->over_key[k], &kv);
        keys[n] = c->over_key[k];
        vals[n] = c->over_val[k];
        files[n] = kv ? kv->file : s->path;
        lines[n] = kv ? kv->line : 0;
        n++;
    }
    if (n == 0) return s->trans;
    tr_desc *t = tr_parse_over(s, n, keys, vals, files, lines, e);
    if (t) *own = 1;
    return t;
}
