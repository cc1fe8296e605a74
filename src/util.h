/*
** util.h -- small shared helpers for every shiftlab module: checked allocation,
** error messages, atomic file output, directory creation and safe path joining.
**
** Ownership: functions that return heap memory say so; the caller frees it with
** free(). Allocation failure aborts with a preallocated message (an out-of-memory
** condition in a batch tool is not recoverable in any useful way).
*/
#ifndef SL_UTIL_H
#define SL_UTIL_H

#include <stddef.h>
#include <stdio.h>
#include <stdarg.h>

/* Exit codes of the command-line contract (design.md section 3). */
enum { SL_EXIT_OK = 0, SL_EXIT_DIFF = 1, SL_EXIT_INPUT = 2, SL_EXIT_SOLVER = 3 };

/*
** The one error convention. A function that fails returns -1 (a constructor
** NULL; a module may return its own negative enum, documented as mapping onto
** this) and fills an sl_err: code says what failed, msg says where and why
** ("file:line: section.key: message"). Codes are the exit codes above plus
** SL_ERR_UNAVAILABLE: this machine cannot produce an optional output (no GL
** context, an encoder or an external tool failed), the input is fine. The
** command layer turns a code into the process exit code with sl_exit_code,
** and a view that is optional in a larger output (the report's animation)
** asks sl_err_optional whether to go on with a warning; nobody else
** interprets codes.
*/
enum { SL_ERR_UNAVAILABLE = 4 };

/* Error record: a status code and a message, filled by the module that failed. */
typedef struct sl_err {
    int code;        /* 0 OK, otherwise an SL_EXIT_* value or SL_ERR_UNAVAILABLE */
    char msg[1024];  /* "file:line: key: message" where it applies */
} sl_err;

/* The process exit code for a failure recorded in e: its code, with
** SL_ERR_UNAVAILABLE (and a missing code) giving SL_EXIT_INPUT. */
int sl_exit_code(const sl_err *e);
/* 1 when the failure in e is of an optional capability (SL_ERR_UNAVAILABLE):
** a caller drawing an optional part may report it as a warning and go on. */
int sl_err_optional(const sl_err *e);

/* Sets e->code and formats e->msg (printf style). Returns -1 so callers can
** write `return sl_seterr(e, 2, "...")`. e may be NULL (then it only returns). */
int sl_seterr(sl_err *e, int code, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

/* Copies src into dst (n bytes, NUL-terminated, cut at n) with every
** control character (below 0x20, and 0x7f) written as \xNN, so a message
** quoting a file or an argument never sends a raw escape sequence to a
** terminal. sl_seterr applies it to every message. Returns the length. */
size_t sl_printable(char *dst, size_t n, const char *src);

/* Checked allocation: abort with a clear message on failure or on size overflow. */
void *sl_malloc(size_t n);
void *sl_calloc(size_t count, size_t size);
void *sl_realloc(void *p, size_t n);
void *sl_reallocarray(void *p, size_t count, size_t size);
/* A zeroed block of n bytes for a large structure a case uses a small part of
** (fixed-size tables): fresh anonymous pages, zero without being written, so
** only the pages that are used cost a page fault (calloc clears them all);
** a block the same thread freed before is reused, cleared. Never NULL; free
** with sl_free_pages(p, n). */
void *sl_calloc_pages(size_t n);
void sl_free_pages(void *p, size_t n);
char *sl_strdup(const char *s);
char *sl_strndup(const char *s, size_t n);
/* printf into a fresh heap string. */
char *sl_aprintf(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

/* Growable byte buffer used by writers (CSV, JSON, HTML, SVG...). */
typedef struct sl_buf {
    char *data;
    size_t len, cap;
} sl_buf;
void sl_buf_put(sl_buf *b, const void *p, size_t n);
void sl_buf_puts(sl_buf *b, const char *s);
void sl_buf_printf(sl_buf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
void sl_buf_free(sl_buf *b);

/* JSON output: a quoted, escaped string; a number with 10 significant
** digits, or null when not finite. */
void sl_json_str(sl_buf *b, const char *s);
void sl_json_num(sl_buf *b, double v);

/* Output roots: the directories a command writes under (-o DIR, the run
** directory of `plot`/`animate`, a diff directory). Below a registered root
** every directory sl_mkdirs creates or walks and every file sl_atomic_open
** writes is refused when a component is a symlink (the root itself may be
** one: the user chose it). Registered by the writers themselves
** (run_scenario, the figures, the animation, compare) and by sl_mkdirs_in;
** set before threads start. sl_out_roots_clear forgets them (tests). */
void sl_out_root(const char *root);
void sl_out_roots_clear(void);

/* May path be written (atomically replaced)? Refuses an empty path, a
** symlinked directory below an output root, and an existing target that is
** not a regular file (symlink, FIFO, device, directory: renaming over them
** would replace /dev/full or a user's link). Returns 0 or -1 with e. */
int sl_check_out_file(const char *path, sl_err *e);

/* Removes an output file of an earlier run (absent is fine) after the
** checks of sl_check_out_file: a symlink, FIFO or device is refused, not
** removed. Returns 0 or -1 with e. */
int sl_remove_output(const char *path, sl_err *e);

/* Is inner the same directory as outer, or below it, after resolving
** symlinks and "..", for paths that need not exist yet? Used to refuse an
** output directory that is (or contains) an input. */
int sl_path_within(const char *inner, const char *outer);

/* Temporaries carry a distinctive prefix so the sweep of a killed run's
** leftovers never touches a user's file: DIR/.shiftlab-tmp.PID.NAME for
** DIR/NAME (heap string, caller frees). */
#define SL_TMP_PREFIX ".shiftlab-tmp."
char *sl_tmp_name(const char *path);

/* Writes n bytes to path atomically: a temporary file in the same directory
** (sl_tmp_name), flushed, then renamed over path; sl_check_out_file first. On failure nothing is left
** at path that was not there before, the temporary is removed, and e says why.
** Returns 0 or -1. */
int sl_write_file_atomic(const char *path, const void *data, size_t n, sl_err *e);

/* Streaming variant: sl_atomic_open returns a FILE* on the temporary name;
** sl_atomic_commit closes, checks for write errors and renames; sl_atomic_abort
** closes and removes the temporary. */
typedef struct sl_atomic {
    FILE *fp;
    char *path;
    char *tmp;
} sl_atomic;
int sl_atomic_open(sl_atomic *a, const char *path, sl_err *e);
int sl_atomic_commit(sl_atomic *a, sl_err *e);
void sl_atomic_abort(sl_atomic *a);

/* Reads a whole file into a NUL-terminated heap buffer (caller frees). Returns
** NULL and fills e on failure (missing file, directory, read error, or larger
** than max_bytes). *len may be NULL. */
char *sl_read_file(const char *path, size_t max_bytes, size_t *len, sl_err *e);

/* mkdir -p. Returns 0 or -1 with e filled. Refuses to follow a symlink for any
** component below `root` (root itself may be anything the user gave). */
int sl_mkdirs(const char *path, sl_err *e);

/* Creates root (as sl_mkdirs: the user may point it through a symlink), then
** each component of the relative path rel below it, refusing ".." and any
** component that is a symlink, so nothing written under root/rel can land
** outside root. Returns 0 or -1 with e. */
int sl_mkdirs_in(const char *root, const char *rel, sl_err *e);

/* Removes the temporaries (sl_tmp_name: ".shiftlab-tmp.PID.NAME", nothing
** else) that killed runs left in dir and its subdirectories (down to depth
** levels), when process PID is gone.
** Symlinks are not followed. Returns how many were removed. */
int sl_sweep_stale_tmp(const char *dir, int depth);

/* Is name a safe single path component (letters, digits, '_', '-', '.', not
** starting with '.', at most 64 chars)? Used for case ids, figure names. */
int sl_safe_name(const char *name);

/* Joins dir and a relative path; returns NULL if rel is absolute or contains a
** ".." component (so nothing from a scenario can escape the output directory). */
char *sl_path_join(const char *dir, const char *rel);

/* Directory part of a path ("." when none); caller frees. */
char *sl_dirname(const char *path);

/* Monotonic wall clock and process CPU time in seconds. */
double sl_wall_time(void);
double sl_cpu_time(void);

/* Formats a double for CSV/JSON output: shortest representation with 10
** significant digits, "null"-safe (non-finite values print as "nan"). */
void sl_fmt_double(char *out, size_t n, double v);

/* Fast formatter for bulk CSV output: 9 significant digits, shortest form
** (trailing zeros dropped), "nan" for non-finite. out needs 32 bytes.
** Returns the length written. */
int sl_fmt_g9(char *out, double v);

/* The same output as sl_fmt_g9, faster for a column of a table: *scale
** remembers the decimal exponent of the column's last value (the column's
** fixed-point precision), so a value of the same magnitude is formatted as
** one fixed-point integer: a multiply, an exact rounding and the digits.
** Start *scale at 0. */
int sl_fmt_g9_col(char *out, double v, int *scale);

/* Levenshtein distance (for "did you mean" hints), capped at 255. */
int sl_edit_distance(const char *a, const char *b);

/* SHA-256 of data as 64 hex chars + NUL into out[65] (for scenario hashes). */
void sl_sha256_hex(const void *data, size_t n, char out[65]);

#endif
