/*
** testutil.h -- helpers shared by the suites that drive the built binary:
** the tool's path, running a shell command and reading its output, ffprobe's
** key=value output, a private temporary directory.
** Header-only (static inline functions), so each test binary stays one
** file. Include it after <cmocka.h>.
*/
#ifndef SL_TESTUTIL_H
#define SL_TESTUTIL_H

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

/* The binary under test: $SHIFTLAB (set by the test runner) or ./shiftlab. */
static inline const char *tu_tool(void)
{
    const char *t = getenv("SHIFTLAB");
    return t ? t : "./shiftlab";
}

/* Runs a shell command (printf format); returns its exit status, -1 if it
** did not exit normally. */
__attribute__((format(printf, 1, 2))) static inline int tu_sh(const char *fmt, ...)
{
    char cmd[4096];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(cmd, sizeof cmd, fmt, ap);
    va_end(ap);
    int rc = system(cmd);
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

/* Creates /tmp/PREFIX_XXXXXX into dir; returns 0 or -1 (cmocka setup). */
static inline int tu_mkdtemp(char *dir, size_t n, const char *prefix)
{
    snprintf(dir, n, "/tmp/%s_XXXXXX", prefix);
    return mkdtemp(dir) ? 0 : -1;
}

/* The standard output of a shell command (printf format), NUL-terminated
** (heap; the caller frees). Fails the test if the command cannot start. */
__attribute__((format(printf, 1, 2))) static inline char *tu_out(const char *fmt, ...)
{
    char cmd[4096];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(cmd, sizeof cmd, fmt, ap);
    va_end(ap);
    FILE *p = popen(cmd, "r");
    if (!p) fail_msg("cannot run: %s", cmd);
    size_t n = 0, cap = 4096, got;
    char *b = malloc(cap);
    if (!b) fail_msg("out of memory");
    while ((got = fread(b + n, 1, cap - n - 1, p)) > 0) {
        n += got;
        if (cap - n < 2) {
            char *nb = realloc(b, cap *= 2);
            if (!nb) fail_msg("out of memory");
            b = nb;
        }
    }
    pclose(p);
    b[n] = 0;
    return b;
}

/* Value of "key=" in ffprobe's default (key=value per line) output, or ""
** (a static buffer, overwritten by the next call). */
static inline const char *tu_probe_val(const char *text, const char *key)
{
    static char v[256];
    char pat[80];
    snprintf(pat, sizeof pat, "\n%s=", key);
    const char *p = strstr(text, pat);
    v[0] = 0;
    if (!p) return v;
    p += strlen(pat);
    size_t i = 0;
    while (p[i] && p[i] != '\n' && i + 1 < sizeof v) {
        v[i] = p[i];
        i++;
    }
    v[i] = 0;
    return v;
}

static inline int tu_rmrf(const char *dir)
{
    return tu_sh("rm -rf '%s'", dir) == 0 ? 0 : -1;
}

/* Skips the current test because an optional tool is missing: pkg is its
** Debian package, hint how to get it. scripts/run-tests.sh counts and names
** such skips; a skip without this line, or for a package that is installed,
** is a failure there. */
#define TU_SKIP_MISSING_TOOL(pkg, hint)                                               \
    do {                                                                           \
        printf("SKIPPED: missing optional tool %s (%s)\n", (pkg), (hint));          \
        fflush(stdout);                                                            \
        skip();                                                                    \
    } while (0)

#endif
