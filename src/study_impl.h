/*
** study_impl.h -- what the study modules share: the parsed study (study.c),
** the case-record file (study_run.c) and its header ("meta"), which carries
** everything the statistics (study_stats.c) need, so a merge needs no
** scenario.
**
** DIR/study/cases.bin: a 16384-byte text header (meta_write), one record for
** the nominal case, then one fixed-size record per case of the slice
** [lo, hi) in case order. A record: int32 status (0 not run, 1 ok, 2 failed),
** int32 exit code, char error[120], double inputs[d], double metrics[m],
** float bands[nb * T]. The file is cases.bin.partial while cases are missing.
*/
#ifndef SL_STUDY_IMPL_H
#define SL_STUDY_IMPL_H

#include <stdint.h>
#include <sys/types.h>

#include "run.h"
#include "study.h"

#define ST_MAX_INPUTS 32
#define ST_MAX_METRICS 64
#define ST_MAX_BANDS 8
#define ST_MAX_LIMITS 32
#define ST_MAX_LEVELS 256
#define ST_HEADER 16384
#define ST_ERRLEN 120

enum { SD_UNIFORM, SD_NORMAL, SD_LOGNORMAL, SD_TRIANGULAR, SD_DISCRETE };
enum { SM_GRID, SM_RANDOM, SM_LHS, SM_SOBOL };
enum { MK_GB, MK_MAX, MK_MIN, MK_FINAL, MK_MEAN, MK_TR };
enum { REC_TODO = 0, REC_OK = 1, REC_FAILED = 2 };

typedef struct st_dist {
    int kind;
    double p[3];
    double *v;           /* discrete values */
    int nv;
} st_dist;

typedef struct st_input {
    char name[96];       /* "section.key" or "param.NAME" */
    int is_param;
    int is_tr;           /* a transmission key (trans.h, "cases and studies") */
    st_dist d;
    const char *file;
    int line;
} st_input;

typedef struct st_metric {
    char name[96];
    int kind;            /* MK_GB: gearbox metric gb; MK_TR: transmission metric gb of
                         ** shift col (-1: of the run); else an op on trajectory column col */
    int gb, col;
} st_metric;

/* Header of a record file: the study's shape and the slice it holds. */
typedef struct st_meta {
    char hash[65];
    char method[16];
    long n, samples, lo, hi;
    uint64_t seed;
    int shard_k, shard_n;
    int d, m, nb, T, bootstrap;
    double t_end;
    char input[ST_MAX_INPUTS][96];
    char metric[ST_MAX_METRICS][96];
    char band[ST_MAX_BANDS][96];
    int nlim;
    char lim_metric[ST_MAX_LIMITS][96];
    double lim_value[ST_MAX_LIMITS];
    double p_exceed_max;
} st_meta;

struct study {
    const scenario *s;
    int method;
    long samples, ncases;
    uint64_t seed;
    int levels, T, bootstrap;
    int traj_keep;       /* trajectories written for cases idx < traj_keep */
    int d;
    st_input in[ST_MAX_INPUTS];
    int m;
    st_metric met[ST_MAX_METRICS];
    int nb;
    int band_col[ST_MAX_BANDS];
    char band[ST_MAX_BANDS][96];
    int nlim;
    int lim_metric[ST_MAX_LIMITS];
    double lim_value[ST_MAX_LIMITS];
    double p_exceed_max;
    int netlist;          /* a netlist model: columns from its outputs */
    int trans;            /* a transmission description: its columns and shift metrics */
    char *netlist_path;
    int ncols;            /* trajectory columns (time first) */
    char **cols;
    uint32_t sobol_shift[2 * ST_MAX_INPUTS];
};

/* Gearbox metric accessors (study.c). */
int st_gb_metric_count(void);
const char *st_gb_metric_name(int k);
double st_gb_metric(int k, const run_metrics *m, const sc_case *c);

/* Transmission metrics (study.c): shift.N.FIELD and the run's; the value of
** metric mt from a transmission run. */
struct trun_result;
double st_tr_metric(const st_metric *mt, const struct trun_result *r);

/* Fills the meta of a study for slice [lo, hi). */
void st_meta_from_study(const study *st, long lo, long hi, int k, int n, st_meta *m);
/* Header text (<= ST_HEADER bytes, NUL padded) and its parser (0 or -1 with e). */
void st_meta_write(const st_meta *m, char out[ST_HEADER]);
int st_meta_parse(const char *text, st_meta *m, const char *what, sl_err *e);
size_t st_rec_size(const st_meta *m);

/* Reads the record file at path (header, nominal, records) sequentially. */
typedef struct st_reader {
    FILE *fp;
    st_meta meta;
    size_t rs;
    unsigned char *rec;
} st_reader;
int st_reader_open(st_reader *r, const char *path, sl_err *e);
void st_reader_rewind(st_reader *r); /* to the first case record */
int st_reader_next(st_reader *r);    /* 1 with r->rec filled, 0 at the end */
void st_reader_close(st_reader *r);

/* Record field access. */
static inline int32_t *st_rec_status(unsigned char *r) { return (int32_t *)r; }
static inline int32_t *st_rec_code(unsigned char *r) { return (int32_t *)(r + 4); }
static inline char *st_rec_err(unsigned char *r) { return (char *)(r + 8); }
static inline double *st_rec_x(unsigned char *r) { return (double *)(r + 8 + ST_ERRLEN); }
static inline double *st_rec_y(unsigned char *r, const st_meta *m)
{
    return st_rec_x(r) + m->d;
}
static inline float *st_rec_band(unsigned char *r, const st_meta *m)
{
    return (float *)(st_rec_y(r, m) + m->m);
}

/* Computes the statistics of a complete record file. With outdir, writes
** DIR/study/{cases.csv, summary.json, bands.csv, nominal.csv} atomically;
** with sum, fills it. Returns the study exit code (0, 1, 3) or -1 with e. */
int st_finalize(const char *recpath, const char *outdir, study_summary *sum, int quiet,
                sl_err *e);

/* Hash helpers shared by the samplers and the bootstrap. */
uint64_t st_mix(uint64_t x);
double st_u01(uint64_t seed, uint64_t a, uint64_t b);

#endif
