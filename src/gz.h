/*
** gz.h -- gzip files through zlib, loaded on first use (lazy.h), so `run`
** and `--version` never map it. Used for the compressed trajectories of a
** report directory (run.c writes them, rundir.c reads them).
*/
#ifndef SL_GZ_H
#define SL_GZ_H

#include <stddef.h>

#include "util.h"

/* zlib level of the report's trajectory.csv.gz (1: measured on the paper
** campaign, 1.44 MB per 3.6 MB case in 60 ms CPU; level 6 gives 1.28 MB in
** 230 ms, level 9 1.28 MB in 440 ms). */
#define SL_GZ_LEVEL 1

/* Writes the gzip stream of n bytes of data to path atomically
** (sl_write_file_atomic's contract). Returns 0 or -1 with e
** (SL_ERR_UNAVAILABLE when zlib cannot be loaded). */
int sl_gz_write(const char *path, const void *data, size_t n, int level, sl_err *e);

/* Reads a gzip file (one or more members) into a NUL-terminated heap buffer
** of at most max_bytes inflated bytes (caller frees); *len may be NULL.
** NULL with e (SL_EXIT_INPUT) on a missing, special, corrupt or truncated
** file or one that inflates past max_bytes. */
char *sl_gz_read(const char *path, size_t max_bytes, size_t *len, sl_err *e);

/* Is path's name ending in ".gz"? */
int sl_gz_name(const char *path);

#endif
