/*
** rundir.c -- reads what src/run.c writes (rundir.h).
*/
#include "rundir.h"

#include "gz.h"

#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static char *dup_or_null(const char *s)
{
    return s ? sl_strdup(s) : NULL;
}

/* One entry of "cases" into c; -1 with e naming manifest.json:LINE. */
static int read_case(const rundir *r, const json *v, size_t i, rd_case *c, sl_err *e)
{
    const char *id = json_get_str(v, "id");
    if (!id || !sl_safe_name(id))
        return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: case %zu: missing or unsafe \"id\"",
                         r->manifest, v->line, i + 1);
    if (rd_find(r, id) >= 0)
        return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: case '%s' listed twice", r->manifest, v->line,
                         id);
    const char *st = json_get_str(v, "status");
    if (!st || (strcmp(st, "ok") != 0 && strcmp(st, "failed") != 0))
        return sl_seterr(e, SL_EXIT_INPUT,
                         "%s:%d: case '%s': \"status\" must be \"ok\" or \"failed\"", r->manifest,
                         v->line, id);
    const char *grp = json_get_str(v, "group"), *err = json_get_str(v, "error");
    double code = 0;
    json_get_num(v, "exit_code", &code);
    c->id = sl_strdup(id);
    c->group = sl_strdup(grp ? grp : "");
    c->ok = strcmp(st, "ok") == 0;
    c->error = sl_strdup(err ? err : "");
    c->exit_code = code >= 0 && code <= 255 ? (int)code : 0;
    return 0;
}

int rd_open(const char *dir, rundir *r, sl_err *e)
{
    memset(r, 0, sizeof *r);
    struct stat st;
    if (stat(dir, &st) != 0 || !S_ISDIR(st.st_mode))
        return sl_seterr(e, SL_EXIT_INPUT, "%s: not a directory (expected a run directory)", dir);
    r->dir = sl_strdup(dir);
    r->manifest = sl_path_join(dir, "manifest.json");
    if (!r->manifest) {
        rd_close(r);
        return sl_seterr(e, SL_EXIT_INPUT, "%s: bad directory name", dir);
    }
    json *m = json_read(r->manifest, e);
    if (!m) {
        rd_close(r);
        return -1;
    }
    const json *cases = json_get(m, "cases");
    int rc = 0;
    if (!cases || cases->type != JSON_ARR) {
        rc = sl_seterr(e, SL_EXIT_INPUT, "%s: no \"cases\" list (is %s a run directory?)",
                       r->manifest, dir);
    } else {
        r->cases = sl_calloc(cases->n + 1, sizeof *r->cases);
        for (size_t i = 0; i < cases->n && rc == 0; i++) {
            rc = read_case(r, cases->vals[i], i, &r->cases[r->ncases], e);
            if (rc == 0) r->ncases++;
        }
    }
    if (rc == 0) {
        const char *sc = json_get_str(m, "scenario");
        r->scenario = sc && *sc ? sl_strdup(sc) : NULL;
        r->scenario_name = dup_or_null(json_get_str(m, "scenario_name"));
        r->command = dup_or_null(json_get_str(m, "command"));
    }
    json_free(&m);
    if (rc != 0) rd_close(r);
    return rc;
}

void rd_close(rundir *r)
{
    if (!r) return;
    for (int i = 0; i < r->ncases; i++) {
        free(r->cases[i].id);
        free(r->cases[i].group);
        free(r->cases[i].error);
    }
    free(r->cases);
    free(r->dir);
    free(r->manifest);
    free(r->scenario);
    free(r->scenario_name);
    free(r->command);
    memset(r, 0, sizeof *r);
}

int rd_find(const rundir *r, const char *id)
{
    for (int i = 0; i < r->ncases; i++)
        if (strcmp(r->cases[i].id, id) == 0) return i;
    return -1;
}

int rd_first_ok(const rundir *r)
{
    for (int i = 0; i < r->ncases; i++)
        if (r->cases[i].ok) return i;
    return -1;
}

char *rd_dir_file(const char *dir, const char *file)
{
    return sl_path_join(dir, file);
}

char *rd_case_file(const char *dir, const char *id, const char *file)
{
    char *rel = sl_aprintf("cases/%s/%s", id, file);
    char *p = sl_path_join(dir, rel);
    free(rel);
    return p;
}

scenario *rd_scenario(const char *dir, sl_err *e)
{
    char *path = sl_path_join(dir, "scenario.ini");
    if (!path) {
        sl_seterr(e, SL_EXIT_INPUT, "%s: bad directory name", dir);
        return NULL;
    }
    scenario *s = sc_load(path, NULL, 0, e);
    free(path);
    return s;
}

static int is_file(const char *p)
{
    struct stat st;
    return p && stat(p, &st) == 0 && S_ISREG(st.st_mode);
}

/* The manifest's "trajectory" of case id, checked to be
** cases/SAFE/trajectory.csv[.gz]; heap path below dir or NULL. */
static char *manifest_trajectory(const char *dir, const char *id)
{
    char *mp = sl_path_join(dir, "manifest.json");
    sl_err e = {0};
    json *m = mp ? json_read(mp, &e) : NULL;
    free(mp);
    const json *cases = m ? json_get(m, "cases") : NULL;
    char *out = NULL;
    for (size_t i = 0; cases && cases->type == JSON_ARR && i < cases->n && !out; i++) {
        const char *cid = json_get_str(cases->vals[i], "id");
        const char *tr = json_get_str(cases->vals[i], "trajectory");
        if (!cid || !tr || strcmp(cid, id) != 0 || strncmp(tr, "cases/", 6) != 0) continue;
        const char *name = tr + 6, *slash = strchr(name, '/');
        if (!slash || (size_t)(slash - name) >= 256) continue;
        char other[256];
        memcpy(other, name, (size_t)(slash - name));
        other[slash - name] = 0;
        if (!sl_safe_name(other) || (strcmp(slash, "/trajectory.csv") != 0 &&
                                     strcmp(slash, "/trajectory.csv.gz") != 0))
            continue;
        out = sl_path_join(dir, tr);
    }
    json_free(&m);
    return out;
}

char *rd_trajectory_path(const char *dir, const char *id)
{
    char *csv = rd_case_file(dir, id, "trajectory.csv");
    if (!csv || is_file(csv)) return csv;
    char *p = manifest_trajectory(dir, id);
    if (p) {
        free(csv);
        return p;
    }
    char *gz = rd_case_file(dir, id, "trajectory.csv.gz");
    if (is_file(gz)) {
        free(csv);
        return gz;
    }
    free(gz);
    return csv;
}

char *rd_read_text(const char *path, size_t max_bytes, size_t *len, sl_err *e)
{
    return sl_gz_name(path) ? sl_gz_read(path, max_bytes, len, e)
                            : sl_read_file(path, max_bytes, len, e);
}

int rd_table_read(const char *path, sl_table *t, sl_err *e)
{
    size_t len = 0;
    memset(t, 0, sizeof *t);
    char *text = rd_read_text(path, SL_TABLE_MAX_FILE, &len, e);
    if (!text) return -1;
    int rc = sl_table_parse(text, len, path, t, e);
    free(text);
    return rc;
}

int rd_trajectory(const char *dir, const char *id, sl_table *t, sl_err *e)
{
    char *path = rd_trajectory_path(dir, id);
    int rc = path ? rd_table_read(path, t, e)
                  : sl_seterr(e, SL_EXIT_INPUT, "%s: bad case name '%s'", dir, id);
    free(path);
    return rc;
}

json *rd_metrics(const char *dir, const char *id, sl_err *e)
{
    char *path = rd_case_file(dir, id, "metrics.json");
    if (!path) {
        sl_seterr(e, SL_EXIT_INPUT, "%s: bad case name '%s'", dir, id);
        return NULL;
    }
    json *m = json_read(path, e);
    if (m && m->type != JSON_OBJ) {
        sl_seterr(e, SL_EXIT_INPUT, "%s: not a JSON object", path);
        json_free(&m);
    }
    free(path);
    return m;
}
