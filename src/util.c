/*
** util.c -- checked allocation, error records, atomic output files, paths,
** timing and hashing shared by the core and the renderers.
*/

#include "util.h"

#include <errno.h>
#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <math.h>
#include <pthread.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <nettle/sha2.h>

static const char OOM_MSG[] = "shiftlab: out of memory\n";

static void oom(void)
{
    ssize_t r = write(2, OOM_MSG, sizeof OOM_MSG - 1);
    (void)r;
    abort();
}

int sl_exit_code(const sl_err *e)
{
    if (!e || e->code <= 0 || e->code == SL_ERR_UNAVAILABLE || e->code > SL_EXIT_SOLVER)
        return SL_EXIT_INPUT;
    return e->code;
}

int sl_err_optional(const sl_err *e)
{
    return e && e->code == SL_ERR_UNAVAILABLE;
}

size_t sl_printable(char *dst, size_t n, const char *src)
{
    static const char HEX[] = "0123456789abcdef";
    size_t w = 0;
    if (n == 0) return 0;
    for (const unsigned char *p = (const unsigned char *)(src ? src : ""); *p; p++) {
        if (*p < 0x20 || *p == 0x7f) { /* never a raw escape sequence on a terminal */
            if (w + 5 > n) break;
            dst[w++] = '\\';
            dst[w++] = 'x';
            dst[w++] = HEX[*p >> 4];
            dst[w++] = HEX[*p & 15];
        } else {
            if (w + 2 > n) break;
            dst[w++] = (char)*p;
        }
    }
    dst[w] = 0;
    return w;
}

int sl_seterr(sl_err *e, int code, const char *fmt, ...)
{
    if (e) {
        /* formatted apart (an argument may be e->msg itself), then every
        ** control character escaped: messages quote file contents */
        char raw[sizeof e->msg];
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(raw, sizeof raw, fmt, ap);
        va_end(ap);
        /* a key from --set has no line: "--set key: message", wherever the
        ** message is made (load, build or run) */
        char *q = strstr(raw, "--set:0: ");
        if (q) memmove(q + 5, q + 8, strlen(q + 8) + 1), q[5] = ' ';
        e->code = code;
        sl_printable(e->msg, sizeof e->msg, raw);
    }
    return -1;
}

void *sl_malloc(size_t n)
{
    void *p = malloc(n ? n : 1);
    if (!p) oom();
    return p;
}

void *sl_calloc(size_t count, size_t size)
{
    void *p = calloc(count ? count : 1, size ? size : 1);
    if (!p) oom();
    return p;
}

/* Blocks freed by sl_free_pages stay with their thread for the next case of a
** campaign (reused blocks are cleared: their pages are in memory by then, a
** fault each again would cost more); a thread's blocks are unmapped when it
** ends. */
#define PAGE_CACHE 4
static _Thread_local struct {
    void *p;
    size_t n;
} page_cache[PAGE_CACHE];
static pthread_key_t page_key;
static pthread_once_t page_once = PTHREAD_ONCE_INIT;

static void page_cache_drop(void *unused)
{
    (void)unused;
    for (int i = 0; i < PAGE_CACHE; i++)
        if (page_cache[i].p) {
            munmap(page_cache[i].p, page_cache[i].n);
            page_cache[i].p = NULL;
        }
}

static void page_key_init(void)
{
    pthread_key_create(&page_key, page_cache_drop);
}

void *sl_calloc_pages(size_t n)
{
    if (n == 0) n = 1;
    for (int i = 0; i < PAGE_CACHE; i++)
        if (page_cache[i].p && page_cache[i].n == n) {
            void *p = page_cache[i].p;
            page_cache[i].p = NULL;
            memset(p, 0, n);
            return p;
        }
    void *p = mmap(NULL, n, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (p == MAP_FAILED) oom();
    return p;
}

void sl_free_pages(void *p, size_t n)
{
    if (!p) return;
    if (n == 0) n = 1;
    for (int i = 0; i < PAGE_CACHE; i++)
        if (!page_cache[i].p) {
            pthread_once(&page_once, page_key_init);
            pthread_setspecific(page_key, page_cache); /* so the thread's end drops them */
            page_cache[i].p = p;
            page_cache[i].n = n;
            return;
        }
    munmap(p, n);
}

void *sl_realloc(void *p, size_t n)
{
    void *q = realloc(p, n ? n : 1);
    if (!q) oom();
    return q;
}

void *sl_reallocarray(void *p, size_t count, size_t size)
{
    if (size && count > SIZE_MAX / size) oom();
    return sl_realloc(p, count * size);
}

char *sl_strdup(const char *s)
{
    return sl_strndup(s, strlen(s));
}

char *sl_strndup(const char *s, size_t n)
{
    char *d = sl_malloc(n + 1);
    memcpy(d, s, n);
    d[n] = 0;
    return d;
}

char *sl_aprintf(const char *fmt, ...)
{
    va_list ap, aq;
    va_start(ap, fmt);
    va_copy(aq, ap);
    int n = vsnprintf(NULL, 0, fmt, ap);
    va_end(ap);
    if (n < 0) oom();
    char *s = sl_malloc((size_t)n + 1);
    vsnprintf(s, (size_t)n + 1, fmt, aq);
    va_end(aq);
    return s;
}

void sl_buf_put(sl_buf *b, const void *p, size_t n)
{
    if (b->len + n + 1 > b->cap) {
        size_t cap = b->cap ? b->cap : 256;
        while (cap < b->len + n + 1) {
            if (cap > SIZE_MAX / 2) oom();
            cap *= 2;
        }
        b->data = sl_realloc(b->data, cap);
        b->cap = cap;
    }
    memcpy(b->data + b->len, p, n);
    b->len += n;
    b->data[b->len] = 0;
}

void sl_buf_puts(sl_buf *b, const char *s)
{
    sl_buf_put(b, s, strlen(s));
}

void sl_buf_printf(sl_buf *b, const char *fmt, ...)
{
    char tmp[512];
    va_list ap, aq;
    va_start(ap, fmt);
    va_copy(aq, ap);
    int n = vsnprintf(tmp, sizeof tmp, fmt, ap);
    va_end(ap);
    if (n < 0) {
        va_end(aq);
        return;
    }
    if ((size_t)n < sizeof tmp) {
        sl_buf_put(b, tmp, (size_t)n);
    } else {
        char *s = sl_malloc((size_t)n + 1);
        vsnprintf(s, (size_t)n + 1, fmt, aq);
        sl_buf_put(b, s, (size_t)n);
        free(s);
    }
    va_end(aq);
}

void sl_buf_free(sl_buf *b)
{
    free(b->data);
    b->data = NULL;
    b->len = b->cap = 0;
}

void sl_json_str(sl_buf *b, const char *s)
{
    sl_buf_puts(b, "\"");
    for (; *s; s++) {
        unsigned char ch = (unsigned char)*s;
        if (ch == '"' || ch == '\\') sl_buf_printf(b, "\\%c", ch);
        else if (ch < 0x20) sl_buf_printf(b, "\\u%04x", ch);
        else sl_buf_put(b, s, 1);
    }
    sl_buf_puts(b, "\"");
}

void sl_json_num(sl_buf *b, double v)
{
    if (!isfinite(v)) {
        sl_buf_puts(b, "null");
        return;
    }
    sl_buf_printf(b, "%.10g", v);
}

/* {======================== output roots (safe paths) ======================== */

/* The output roots registered by the commands and writers (-o DIR, a run
** directory being plotted, a diff directory). Below a root no component may
** be a symlink, so nothing written there can land outside it; the root itself
** may be anything the user gave. Growable: no root is ever dropped. */
static pthread_mutex_t roots_mu = PTHREAD_MUTEX_INITIALIZER;
static char **roots;
static size_t nroots;

void sl_out_root(const char *root)
{
    if (!root || !*root) return;
    size_t n = strlen(root);
    while (n > 1 && root[n - 1] == '/') n--;
    pthread_mutex_lock(&roots_mu);
    for (size_t i = 0; i < nroots; i++)
        if (strlen(roots[i]) == n && strncmp(roots[i], root, n) == 0) {
            pthread_mutex_unlock(&roots_mu);
            return;
        }
    roots = sl_reallocarray(roots, nroots + 1, sizeof *roots);
    roots[nroots++] = sl_strndup(root, n);
    pthread_mutex_unlock(&roots_mu);
}

void sl_out_roots_clear(void)
{
    pthread_mutex_lock(&roots_mu);
    for (size_t i = 0; i < nroots; i++) free(roots[i]);
    free(roots);
    roots = NULL;
    nroots = 0;
    pthread_mutex_unlock(&roots_mu);
}

/* Length of the outermost registered root that path lies strictly below
** (path = ROOT/...), 0 when none: a root registered inside another (a diff
** directory inside a report) is itself checked as a component. */
static size_t root_prefix(const char *path)
{
    size_t best = 0;
    pthread_mutex_lock(&roots_mu);
    for (size_t i = 0; i < nroots; i++) {
        size_t n = strlen(roots[i]);
        int below = strncmp(path, roots[i], n) == 0 &&
                    (path[n] == '/' || (n == 1 && roots[i][0] == '/'));
        if (below && (best == 0 || n < best)) best = n;
    }
    pthread_mutex_unlock(&roots_mu);
    return best;
}

/* Refuses a symlink (or a non-directory) among the existing directory
** components of path that lie below a registered root. The last component
** is checked only when whole is set. Returns 0 or -1 with e. */
static int check_components(const char *path, int whole, sl_err *e)
{
    size_t start = root_prefix(path);
    if (start == 0) return 0;
    char *p = sl_strdup(path);
    size_t n = strlen(p);
    int rc = 0;
    for (size_t i = start + 1; i <= n && rc == 0; i++) {
        if (p[i] != '/' && p[i] != 0) continue;
        if (p[i] == 0 && !whole) break;
        if (i > 0 && p[i - 1] == '/') continue; /* "a//b" */
        char c = p[i];
        p[i] = 0;
        struct stat st;
        if (lstat(p, &st) == 0) {
            if (S_ISLNK(st.st_mode))
                rc = sl_seterr(e, SL_EXIT_INPUT, "%s: is a symlink inside the output directory; "
                               "refusing to write through it", p);
            else if (!S_ISDIR(st.st_mode))
                rc = sl_seterr(e, SL_EXIT_INPUT, "%s: exists and is not a directory", p);
        }
        p[i] = c;
    }
    free(p);
    return rc;
}

int sl_check_out_file(const char *path, sl_err *e)
{
    if (!path || !*path) return sl_seterr(e, SL_EXIT_INPUT, "empty output path");
    if (check_components(path, 0, e) != 0) return -1;
    struct stat st;
    if (lstat(path, &st) == 0 && !S_ISREG(st.st_mode))
        return sl_seterr(e, SL_EXIT_INPUT, "%s: exists and is not a regular file (%s); refusing "
                         "to replace it", path,
                         S_ISLNK(st.st_mode)    ? "a symlink"
                         : S_ISDIR(st.st_mode)  ? "a directory"
                         : S_ISFIFO(st.st_mode) ? "a FIFO"
                         : S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode) ? "a device"
                                                                      : "a special file");
    return 0;
}

int sl_remove_output(const char *path, sl_err *e)
{
    if (sl_check_out_file(path, e) != 0) return -1;
    if (unlink(path) != 0 && errno != ENOENT)
        return sl_seterr(e, SL_EXIT_INPUT, "%s: cannot remove: %s", path, strerror(errno));
    return 0;
}

/* realpath of path, or of its longest existing ancestor with the rest
** appended (an output directory that does not exist yet). Heap string. */
static char *resolve_path(const char *path)
{
    char *r = realpath(path, NULL);
    if (r) return r;
    char *p = sl_strdup(path);
    char *rest = NULL;
    for (;;) {
        char *slash = strrchr(p, '/');
        if (!slash) {
            char *cwd = realpath(".", NULL);
            char *out = sl_aprintf("%s/%s%s%s", cwd ? cwd : ".", p, rest ? "/" : "",
                                   rest ? rest : "");
            free(cwd);
            free(p);
            free(rest);
            return out;
        }
        char *tail = rest ? sl_aprintf("%s/%s", slash + 1, rest) : sl_strdup(slash + 1);
        free(rest);
        rest = tail;
        if (slash == p) slash[1] = 0;
        else *slash = 0;
        r = realpath(p, NULL);
        if (r) {
            char *out = sl_aprintf("%s%s%s", r, strcmp(r, "/") ? "/" : "", rest);
            free(r);
            free(p);
            free(rest);
            return out;
        }
        if (strcmp(p, "/") == 0) break;
    }
    free(p);
    return rest;
}

int sl_path_within(const char *inner, const char *outer)
{
    char *a = resolve_path(inner), *b = resolve_path(outer);
    size_t n = strlen(b);
    while (n > 1 && b[n - 1] == '/') b[--n] = 0;
    int in = strncmp(a, b, n) == 0 && (a[n] == 0 || a[n] == '/' || strcmp(b, "/") == 0);
    free(a);
    free(b);
    return in;
}

char *sl_tmp_name(const char *path)
{
    const char *slash = strrchr(path, '/');
    if (!slash) return sl_aprintf(SL_TMP_PREFIX "%ld.%s", (long)getpid(), path);
    return sl_aprintf("%.*s/" SL_TMP_PREFIX "%ld.%s", (int)(slash - path), path,
                      (long)getpid(), slash + 1);
}

/* }========================================================================= */

int sl_atomic_open(sl_atomic *a, const char *path, sl_err *e)
{
    a->fp = NULL;
    a->path = a->tmp = NULL;
    if (sl_check_out_file(path, e) != 0) return -1;
    a->path = sl_strdup(path);
    a->tmp = sl_tmp_name(path);
    int fd = open(a->tmp, O_WRONLY | O_CREAT | O_TRUNC | O_NOFOLLOW | O_CLOEXEC, 0644);
    if (fd < 0) {
        sl_seterr(e, SL_EXIT_INPUT, "%s: cannot create: %s", path, strerror(errno));
        free(a->path);
        free(a->tmp);
        a->path = a->tmp = NULL;
        return -1;
    }
    a->fp = fdopen(fd, "wb");
    if (!a->fp) {
        close(fd);
        unlink(a->tmp);
        sl_seterr(e, SL_EXIT_INPUT, "%s: cannot open: %s", path, strerror(errno));
        free(a->path);
        free(a->tmp);
        a->path = a->tmp = NULL;
        return -1;
    }
    return 0;
}

int sl_atomic_commit(sl_atomic *a, sl_err *e)
{
    int bad = ferror(a->fp);
    if (fclose(a->fp) != 0) bad = 1;
    a->fp = NULL;
    int rc = 0;
    if (bad) {
        rc = sl_seterr(e, SL_EXIT_INPUT, "%s: write failed: %s", a->path, strerror(errno));
        unlink(a->tmp);
    } else if (rename(a->tmp, a->path) != 0) {
        rc = sl_seterr(e, SL_EXIT_INPUT, "%s: cannot rename into place: %s", a->path,
                       strerror(errno));
        unlink(a->tmp);
    }
    free(a->path);
    free(a->tmp);
    a->path = a->tmp = NULL;
    return rc;
}

void sl_atomic_abort(sl_atomic *a)
{
    if (a->fp) fclose(a->fp);
    if (a->tmp) unlink(a->tmp);
    free(a->path);
    free(a->tmp);
    a->fp = NULL;
    a->path = a->tmp = NULL;
}

int sl_write_file_atomic(const char *path, const void *data, size_t n, sl_err *e)
{
    sl_atomic a;
    if (sl_atomic_open(&a, path, e) != 0) return -1;
    if (n && fwrite(data, 1, n, a.fp) != n) {
        sl_atomic_abort(&a);
        return sl_seterr(e, SL_EXIT_INPUT, "%s: write failed: %s", path, strerror(errno));
    }
    return sl_atomic_commit(&a, e);
}

char *sl_read_file(const char *path, size_t max_bytes, size_t *len, sl_err *e)
{
    struct stat st;
    if (stat(path, &st) != 0) {
        sl_seterr(e, SL_EXIT_INPUT, "%s: cannot open: %s", path, strerror(errno));
        return NULL;
    }
    if (S_ISDIR(st.st_mode)) {
        sl_seterr(e, SL_EXIT_INPUT, "%s: is a directory, expected a file", path);
        return NULL;
    }
    if (!S_ISREG(st.st_mode)) { /* a FIFO would block forever, a device never end */
        sl_seterr(e, SL_EXIT_INPUT, "%s: is not a regular file (%s)", path,
                  S_ISFIFO(st.st_mode) ? "a FIFO" : "a device or special file");
        return NULL;
    }
    /* O_NONBLOCK: the file may have been swapped for a FIFO since the stat */
    int fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    struct stat fst;
    if (fd >= 0 && (fstat(fd, &fst) != 0 || !S_ISREG(fst.st_mode))) {
        close(fd);
        sl_seterr(e, SL_EXIT_INPUT, "%s: is not a regular file", path);
        return NULL;
    }
    FILE *fp = fd >= 0 ? fdopen(fd, "rb") : NULL;
    if (!fp && fd >= 0) close(fd);
    if (!fp) {
        sl_seterr(e, SL_EXIT_INPUT, "%s: cannot open: %s", path, strerror(errno));
        return NULL;
    }
    sl_buf b = {0};
    char chunk[65536];
    size_t n;
    while ((n = fread(chunk, 1, sizeof chunk, fp)) > 0) {
        if (b.len + n > max_bytes) {
            fclose(fp);
            sl_buf_free(&b);
            sl_seterr(e, SL_EXIT_INPUT, "%s: larger than the limit of %zu bytes", path,
                      max_bytes);
            return NULL;
        }
        sl_buf_put(&b, chunk, n);
    }
    int bad = ferror(fp);
    fclose(fp);
    if (bad) {
        sl_buf_free(&b);
        sl_seterr(e, SL_EXIT_INPUT, "%s: read error", path);
        return NULL;
    }
    if (!b.data) sl_buf_put(&b, "", 0);
    if (len) *len = b.len;
    return b.data;
}

int sl_mkdirs(const char *path, sl_err *e)
{
    if (!path || !*path) return sl_seterr(e, SL_EXIT_INPUT, "empty directory path");
    size_t below = root_prefix(path);
    char *p = sl_strdup(path);
    size_t n = strlen(p);
    for (size_t i = 1; i <= n; i++) {
        if (p[i] == '/' || p[i] == 0) {
            char c = p[i];
            p[i] = 0;
            struct stat st;
            if (lstat(p, &st) == 0) {
                if (S_ISLNK(st.st_mode) && below && i > below) {
                    sl_seterr(e, SL_EXIT_INPUT, "%s: is a symlink inside the output directory; "
                              "refusing to write through it", p);
                    free(p);
                    return -1;
                } else if (S_ISLNK(st.st_mode) && stat(p, &st) == 0 && S_ISDIR(st.st_mode)) {
                    /* a symlinked directory given by the user is accepted */
                } else if (!S_ISDIR(st.st_mode)) {
                    sl_seterr(e, SL_EXIT_INPUT, "%s: exists and is not a directory", p);
                    free(p);
                    return -1;
                }
            } else if (mkdir(p, 0755) != 0 && errno != EEXIST) {
                sl_seterr(e, SL_EXIT_INPUT, "%s: cannot create directory: %s", p,
                          strerror(errno));
                free(p);
                return -1;
            }
            p[i] = c;
        }
    }
    free(p);
    return 0;
}

int sl_mkdirs_in(const char *root, const char *rel, sl_err *e)
{
    if (sl_mkdirs(root, e) != 0) return -1;
    sl_out_root(root);
    char *full = sl_path_join(root, rel);
    if (!full) return sl_seterr(e, SL_EXIT_INPUT, "%s: path leaves the output directory", rel);
    size_t start = strlen(root) + 1, n = strlen(full);
    int rc = 0;
    for (size_t i = start; i <= n && rc == 0; i++) {
        if (full[i] != '/' && full[i] != 0) continue;
        char c = full[i];
        full[i] = 0;
        struct stat st;
        if (lstat(full, &st) == 0) {
            if (S_ISLNK(st.st_mode))
                rc = sl_seterr(e, SL_EXIT_INPUT, "%s: is a symlink inside the output directory; "
                               "refusing to write through it", full);
            else if (!S_ISDIR(st.st_mode))
                rc = sl_seterr(e, SL_EXIT_INPUT, "%s: exists and is not a directory", full);
        } else if (mkdir(full, 0755) != 0 && errno != EEXIST) {
            rc = sl_seterr(e, SL_EXIT_INPUT, "%s: cannot create directory: %s", full,
                           strerror(errno));
        }
        full[i] = c;
    }
    free(full);
    return rc;
}

/* Has process pid ended? Gone, or a zombie (dead, not yet reaped: the
** report's animation process, orphaned when the report was killed, waits so
** for init; it holds no file any more). */
static int pid_ended(long pid)
{
    if (kill((pid_t)pid, 0) != 0) return errno == ESRCH;
    char p[64], buf[256];
    snprintf(p, sizeof p, "/proc/%ld/stat", pid);
    FILE *f = fopen(p, "r");
    if (!f) return 0;
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = 0;
    const char *rp = strrchr(buf, ')'); /* "pid (comm) S ...": comm may hold spaces */
    return rp && rp[1] == ' ' && rp[2] == 'Z';
}

int sl_sweep_stale_tmp(const char *dir, int depth)
{
    DIR *d = opendir(dir);
    if (!d) return 0;
    int removed = 0;
    struct dirent *de;
    const size_t np = strlen(SL_TMP_PREFIX);
    while ((de = readdir(d))) {
        const char *nm = de->d_name;
        if (strcmp(nm, ".") == 0 || strcmp(nm, "..") == 0) continue;
        int ours = strncmp(nm, SL_TMP_PREFIX, np) == 0;
        if (nm[0] == '.' && !ours) continue;
        char *p = sl_aprintf("%s/%s", dir, nm);
        struct stat st;
        if (lstat(p, &st) == 0) {
            if (S_ISDIR(st.st_mode) && depth > 0 && !ours) {
                removed += sl_sweep_stale_tmp(p, depth - 1);
            } else if (S_ISREG(st.st_mode) && ours) {
                /* only names sl_tmp_name makes: PREFIX PID "." NAME */
                char *end;
                long pid = strtol(nm + np, &end, 10);
                if (end != nm + np && *end == '.' && end[1] && pid > 0 &&
                    pid != (long)getpid() && pid_ended(pid) && unlink(p) == 0)
                    removed++;
            }
        }
        free(p);
    }
    closedir(d);
    return removed;
}

int sl_safe_name(const char *name)
{
    size_t n = strlen(name);
    if (n == 0 || n > 64 || name[0] == '.') return 0;
    for (size_t i = 0; i < n; i++) {
        char c = name[i];
        int ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                 c == '_' || c == '-' || c == '.';
        if (!ok) return 0;
    }
    return 1;
}

char *sl_path_join(const char *dir, const char *rel)
{
    if (!rel || !*rel || rel[0] == '/') return NULL;
    const char *s = rel;
    while (*s) {
        const char *t = strchr(s, '/');
        size_t len = t ? (size_t)(t - s) : strlen(s);
        if (len == 2 && s[0] == '.' && s[1] == '.') return NULL;
        s += len;
        if (*s == '/') s++;
    }
    return sl_aprintf("%s/%s", dir, rel);
}

char *sl_dirname(const char *path)
{
    const char *slash = strrchr(path, '/');
    if (!slash) return sl_strdup(".");
    if (slash == path) return sl_strdup("/");
    return sl_strndup(path, (size_t)(slash - path));
}

double sl_wall_time(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

double sl_cpu_time(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void sl_fmt_double(char *out, size_t n, double v)
{
    if (!isfinite(v)) {
        snprintf(out, n, "nan");
        return;
    }
    if (v == 0) {
        snprintf(out, n, "0");
        return;
    }
    snprintf(out, n, "%.10g", v);
}

/* Writes the decimal digits of n (n < 10^19) into buf backwards from end;
** returns the start. Two digits per division. */
static char *digits_back(char *end, unsigned long long n, int mindigits)
{
    static const char PAIRS[] = "00010203040506070809101112131415161718192021222324252627282930"
                                "31323334353637383940414243444546474849505152535455565758596061"
                                "62636465666768697071727374757677787980818283848586878889909192"
                                "93949596979899";
    char *p = end;
    while (n >= 100) {
        unsigned r = (unsigned)(n % 100);
        n /= 100;
        *--p = PAIRS[2 * r + 1];
        *--p = PAIRS[2 * r];
    }
    if (n >= 10) {
        *--p = PAIRS[2 * n + 1];
        *--p = PAIRS[2 * n];
    } else {
        *--p = (char)('0' + n);
    }
    while (end - p < mindigits) *--p = '0';
    return p;
}

int sl_fmt_g9(char *out, double v)
{
    static const double P10[] = {1e-4, 1e-3, 1e-2, 1e-1, 1e0,  1e1,  1e2,  1e3,  1e4,
                                 1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11, 1e12, 1e13,
                                 1e14, 1e15, 1e16};
    if (!isfinite(v)) {
        memcpy(out, "nan", 4);
        return 3;
    }
    if (v == 0) {
        memcpy(out, "0", 2);
        return 1;
    }
    double a = fabs(v);
    int w = 0;
    if (v < 0) out[w++] = '-';
    if (a < 1e-4 || a >= 1e9) {
        /* d.dddddddde[+-]XX */
        int ex = (int)floor(log10(a));
        double m = a / pow(10, ex);
        unsigned long long n = (unsigned long long)llround(m * 1e8);
        if (n >= 1000000000ULL) {
            n /= 10;
            ex++;
        }
        char tmp[24], *end = tmp + sizeof tmp, *p = digits_back(end, n, 9);
        int last = (int)(end - p);
        while (last > 1 && p[last - 1] == '0') last--;
        out[w++] = p[0];
        if (last > 1) {
            out[w++] = '.';
            memcpy(out + w, p + 1, (size_t)(last - 1));
            w += last - 1;
        }
        w += snprintf(out + w, 8, "e%c%02d", ex < 0 ? '-' : '+', ex < 0 ? -ex : ex);
        return w;
    }
    int e10 = -4;
    while (e10 < 8 && a >= P10[e10 + 5]) e10++; /* a in [10^e10, 10^(e10+1)) */
    int d = 8 - e10; /* decimals for 9 significant digits */
    if (d < 0) d = 0;
    if (d > 12) d = 12;
    unsigned long long n = (unsigned long long)llround(a * P10[d + 4]);
    char tmp[32], *end = tmp + sizeof tmp, *p = digits_back(end, n, d + 1);
    int len = (int)(end - p), ip = len - d;
    memcpy(out + w, p, (size_t)ip);
    w += ip;
    int last = len;
    while (last > ip && p[last - 1] == '0') last--;
    if (last > ip) {
        out[w++] = '.';
        memcpy(out + w, p + ip, (size_t)(last - ip));
        w += last - ip;
    }
    out[w] = 0;
    return w;
}

int sl_fmt_g9_col(char *out, double v, int *scale)
{
    static const double P10[] = {1e-4, 1e-3, 1e-2, 1e-1, 1e0,  1e1,  1e2,  1e3,  1e4,
                                 1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11, 1e12, 1e13,
                                 1e14, 1e15, 1e16};
    double a = fabs(v);
    if (!(a >= 1e-4 && a < 1e9)) return sl_fmt_g9(out, v); /* 0, nan, inf, exponent form */
    int e10 = *scale;
    if (e10 < -4 || e10 > 8 || !(a >= P10[e10 + 4] && (e10 == 8 || a < P10[e10 + 5]))) {
        e10 = -4;
        while (e10 < 8 && a >= P10[e10 + 5]) e10++; /* a in [10^e10, 10^(e10+1)) */
        *scale = e10;
    }
    int d = 8 - e10; /* decimals for 9 significant digits: 0..12 */
    if (d < 0) d = 0;
    double x = a * P10[d + 4];
    /* llround(x) exactly (half away from zero): x < 2^53, so x - trunc(x) is exact */
    uint64_t n = (uint64_t)x;
    if (x - (double)n >= 0.5) n++;
    int w = 0;
    if (v < 0) out[w++] = '-';
    /* trailing zeros of the fraction are not written */
    while (d > 0 && n % 10 == 0) {
        n /= 10;
        d--;
    }
    /* the fraction's trailing zeros are not written */
    while (d > 0 && n % 10 == 0) {
        n /= 10;
        d--;
    }
    char tmp[32], *end = tmp + sizeof tmp, *p = digits_back(end, n, d + 1);
    int len = (int)(end - p), ip = len - d;
    memcpy(out + w, p, (size_t)ip);
    w += ip;
    if (d > 0) {
        out[w++] = '.';
        memcpy(out + w, p + ip, (size_t)d);
        w += d;
    }
    return w;
}

int sl_edit_distance(const char *a, const char *b)
{
    /* optimal string alignment: Levenshtein plus adjacent transpositions,
    ** so "shfit" is one edit from "shift" */
    size_t la = strlen(a), lb = strlen(b);
    if (la > 64 || lb > 64) return 255;
    int d[65][65];
    for (size_t i = 0; i <= la; i++) d[i][0] = (int)i;
    for (size_t j = 0; j <= lb; j++) d[0][j] = (int)j;
    for (size_t i = 1; i <= la; i++)
        for (size_t j = 1; j <= lb; j++) {
            int cost = a[i - 1] != b[j - 1];
            int m = d[i - 1][j] + 1;
            if (d[i][j - 1] + 1 < m) m = d[i][j - 1] + 1;
            if (d[i - 1][j - 1] + cost < m) m = d[i - 1][j - 1] + cost;
            if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] &&
                d[i - 2][j - 2] + 1 < m)
                m = d[i - 2][j - 2] + 1;
            d[i][j] = m;
        }
    return d[la][lb] > 255 ? 255 : d[la][lb];
}

void sl_sha256_hex(const void *data, size_t n, char out[65])
{
    /* nettle: no library initialisation (OpenSSL 3's first EVP call costs
    ** about 4 ms of CPU, a sixth of a whole `shiftlab run`) */
    unsigned char md[SHA256_DIGEST_SIZE];
    struct sha256_ctx c;
    sha256_init(&c);
    sha256_update(&c, n, data);
    sha256_digest(&c, sizeof md, md);
    static const char HEX[] = "0123456789abcdef";
    for (unsigned i = 0; i < 32; i++) {
        out[2 * i] = HEX[md[i] >> 4];
        out[2 * i + 1] = HEX[md[i] & 15];
    }
    out[64] = 0;
}
