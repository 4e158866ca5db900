/* neckmon injury: every ligament and joint of a run judged against injury/ligament_limits.json.
 *
 * Limits (nm_injury_limits). Per ligament type, and per level where the data differ: the
 * sub-catastrophic and the catastrophic failure limit as a distribution (normal truncated at
 * zero, normal, lognormal or uniform) with its source, or "no published limit" with the reason.
 * Joints: compression, tension and shear load limits, and physiological and injury ranges of
 * motion per level. nm_injury_limits_load reads and checks the file; every error names the file
 * and the JSON path of the field ("ligaments[3].catastrophic: 'sd' must be a positive number").
 *
 * Assessment (nm_injury_assess), for every ligament element of an nm_run_record:
 *   - the peak strain and its time;
 *   - the strain rate of the loading that led to the peak: the mean rate from the onset of
 *     tension (the last time the strain was <= 0) to the peak, and the largest sample rate on it.
 *     At the peak itself the rate is zero, so this is the rate to set beside the test rates of
 *     the limits;
 *   - the peak force;
 *   - p_sub and p_cat: the CDF of each limit's distribution at the peak (strain, or force for a
 *     force limit). NAN means "no published limit";
 *   - the first time it crossed each verdict threshold. These are the CVODE root times the
 *     simulation supplies, else a linear interpolation of the samples;
 *   - a verdict: intact, beyond physiological (past the element's toe strain e_toe, the
 *     physiological limit the file names), sub-catastrophic, ruptured.
 * Aggregates per level, per ligament type and for the whole neck give the worst verdict and the
 * highest probabilities. Per joint: peak compression, tension, shear, moments and rotations
 * against the joint limits.
 *
 * Verdict thresholds are each distribution's central value: the mean of the normal forms, the
 * median exp(mu_ln) of the lognormal, the middle of the uniform's range. A level counts as
 * reached when the sampled peak is at or past its threshold, or when the simulation reports a
 * root crossing of it.
 *
 * The neck measure, set beside Nij: p_cat_max, the largest probability of catastrophic
 * failure over all ligaments that have a published limit (a lower bound of the probability that
 * any ligament ruptured; no independence between ligaments is assumed). With it go the count
 * of ligaments at or past sub-catastrophic and the worst verdict.
 *
 * Units inside are SI: strain as a fraction, m, N, N m, rad, s. The JSON builders write the
 * report's units (%, deg, N, s). A result points into the limits it was made with, so keep the
 * limits until the result is freed. */
#ifndef NECKMON_INJURY_H
#define NECKMON_INJURY_H

#include <stddef.h>

#include "neckmon/core.h"
#include "neckmon/model.h"
#include "neckmon/report.h"

struct cJSON;

/* ================================================================ limits */

typedef enum {
    NM_INJ_FORM_NONE = 0,       /* no published limit */
    NM_INJ_FORM_NORMAL_TRUNC,   /* normal conditioned on x > 0 (the default: failure is > 0) */
    NM_INJ_FORM_NORMAL,
    NM_INJ_FORM_LOGNORMAL,
    NM_INJ_FORM_UNIFORM         /* a published range without mean or SD (always estimated) */
} nm_injury_form;

typedef enum {
    NM_INJ_STRAIN = 0,   /* strain (1) */
    NM_INJ_ELONGATION,   /* m; strain = elongation / l0 of the element */
    NM_INJ_FORCE         /* N */
} nm_injury_quantity;

/* the numbers of a distribution, SI */
typedef struct {
    nm_injury_form form;
    nm_injury_quantity quantity;
    double mean, sd;          /* NM_INJ_FORM_NORMAL, _NORMAL_TRUNC */
    double mu_ln, sigma_ln;   /* NM_INJ_FORM_LOGNORMAL: ln of the SI value */
    double lo, hi;            /* NM_INJ_FORM_UNIFORM */
} nm_injury_dist;

/* a limit as the file states it: its distribution and its provenance */
typedef struct {
    nm_injury_dist d;
    int n;                /* specimens, 0 if not stated */
    int verified;         /* read in primary text */
    int estimated;        /* estimated or applied beyond its tests; reason says how */
    char status[16];      /* "verified", "seed", "derived", "not found" */
    char cite[96];        /* a short citation for tables ("seed 004 Table 4 (80 +/- 29 %)") */
    char source[1024];
    char reason[1024];    /* why estimated; for NM_INJ_FORM_NONE, why there is no limit */
    char note[1024];
} nm_injury_limit;

#define NM_INJURY_MAX_LEVELS 16
#define NM_INJURY_MAX_ALT 4

/* one entry of "ligaments": a type at some or all levels */
typedef struct {
    nm_ligament_type type;
    int all_levels;                          /* 1: "levels": "all" */
    int nlevels;
    char levels[NM_INJURY_MAX_LEVELS][8];
    nm_injury_limit sub, cat;                /* the defaults */
    int n_sub_alt, n_cat_alt;                /* the values the default was chosen over */
    nm_injury_limit sub_alt[NM_INJURY_MAX_ALT], cat_alt[NM_INJURY_MAX_ALT];
    char default_reason[1024];
} nm_injury_entry;

enum { NM_ROM_FLEXION = 0, NM_ROM_EXTENSION, NM_ROM_LATERAL, NM_ROM_AXIAL, NM_ROM_N };

/* a range-of-motion table: per level, the flexion, extension, lateral bending and axial
 * rotation limits (rad, magnitudes); unavailable ("form": "none") when info.reason says so */
typedef struct {
    int available;
    nm_injury_limit info;                    /* provenance; info.d is unused */
    int nlevels;
    char level[NM_INJURY_MAX_LEVELS][8];
    int has[NM_INJURY_MAX_LEVELS];           /* 0: the file gives null for the level */
    double rad[NM_INJURY_MAX_LEVELS][NM_ROM_N];
} nm_injury_rom_table;

typedef struct {
    nm_injury_limit compression, tension, shear; /* force limits, N */
    nm_injury_limit moment;                  /* "none" only, for now */
    nm_injury_rom_table rom_phys, rom_injury;
} nm_injury_joint_limits;

typedef struct {
    char path[512];
    char provenance[1024];
    char phys_source[1024];                  /* the physiological limit: the deck's e_toe */
    int nentries;
    nm_injury_entry *entry;
    nm_injury_joint_limits joints;
} nm_injury_limits;

/* read and check a limits file (injury/ligament_limits.json) */
nm_status nm_injury_limits_load(const char *path, nm_injury_limits *lim, nm_error *err);
/* the same from text in memory; name is used in errors */
nm_status nm_injury_limits_parse(const char *json, size_t len, const char *name,
                                 nm_injury_limits *lim, nm_error *err);
void nm_injury_limits_free(nm_injury_limits *lim);

/* ================================================================ one ligament's limits */

/* the limits of one model ligament: the file's entry for its type and level, converted to the
 * element (an elongation becomes a strain through the deck's l0) */
typedef struct {
    const nm_injury_entry *entry;            /* NULL: the file has no entry for the type and level */
    double e_phys;                           /* physiological limit: the deck's e_toe (strain) */
    nm_injury_dist sub, cat;                 /* quantity NM_INJ_STRAIN or NM_INJ_FORCE; or NONE */
    const nm_injury_limit *sub_src, *cat_src;/* provenance in the limits; NULL without an entry */
} nm_injury_lig_limit;

void nm_injury_ligament_limit(const nm_model *m, const nm_injury_limits *lim, int lig,
                              nm_injury_lig_limit *out);

/* P(failure quantity <= x) under the distribution; NAN for NM_INJ_FORM_NONE */
double nm_injury_cdf(const nm_injury_dist *d, double x);
/* the verdict threshold: the distribution's central value; NAN for NM_INJ_FORM_NONE */
double nm_injury_dist_threshold(const nm_injury_dist *d);

/* ================================================================ levels the sim watches */

typedef enum {
    NM_INJ_LEVEL_PHYS = 0,   /* the physiological limit (e_toe) */
    NM_INJ_LEVEL_SUB,        /* the sub-catastrophic threshold */
    NM_INJ_LEVEL_CAT,        /* the catastrophic threshold */
    NM_INJ_NLEVELS
} nm_injury_level;

/* the threshold of level k for a ligament: e_phys, or the central value of the sub- or
 * catastrophic limit; *is_force says it is a force (N), not a strain. NAN: no published limit */
double nm_injury_level_threshold(const nm_injury_lig_limit *lm, nm_injury_level k, int *is_force);

/* a level to watch: its first upward crossing (strain or force rising through value) */
typedef struct {
    nm_injury_quantity quantity;  /* NM_INJ_STRAIN: nm_dyn.lig_strain[lig]; NM_INJ_FORCE: lig_force */
    double value;                 /* strain (1) or N; NAN: no limit at this level, not watched */
} nm_injury_threshold;

/* the levels the simulation should watch (nm_sim_watch_strains), in the fixed layout
 * th[NM_INJ_NLEVELS * lig + level], n >= NM_INJ_NLEVELS * m->nlig. The simulation gives back the
 * first time each was crossed in an array of the same layout (NAN: not crossed, or not watched). */
nm_status nm_injury_thresholds(const nm_model *m, const nm_injury_limits *lim,
                               nm_injury_threshold *th, size_t n, nm_error *err);

/* the strain levels of th (n entries, the layout above) as nm_sim_watch_strains takes them:
 * lig[w] and strain[w], with slot[w] the index in th. Force levels (the TL and alar limits) and
 * NAN are left out: the simulation watches strains only, and those fall back to the samples.
 * Each array needs room for n; returns the number of levels written. */
size_t nm_injury_watch_list(const nm_injury_threshold *th, size_t n, int *lig, double *strain,
                            size_t *slot);
/* the simulation's crossing times (nm_sim_crossing_times: n_watch numbers, in the order of
 * nm_injury_watch_list) back into t_cross[n] in the layout of th, NAN elsewhere */
void nm_injury_crossings_from_watch(const double *times, const size_t *slot, size_t n_watch,
                                    double *t_cross, size_t n);

/* the first time the sampled series y (n samples, y[k * stride]) reaches level from below:
 * linear interpolation between the last sample under it and the first at or above it; t[0] if
 * it starts there; NAN if it never does. The fallback when the simulation gave no root time. */
double nm_injury_first_crossing(const double *t, const double *y, size_t n, size_t stride,
                                double level);

/* ================================================================ assessment */

typedef enum {
    NM_VERDICT_INTACT = 0,
    NM_VERDICT_BEYOND_PHYSIOLOGICAL,
    NM_VERDICT_SUBCATASTROPHIC,
    NM_VERDICT_RUPTURED,
    NM_VERDICT_N
} nm_injury_verdict;

/* "intact", "beyond physiological", "sub-catastrophic", "ruptured" */
const char *nm_injury_verdict_name(nm_injury_verdict v);

typedef struct {
    nm_injury_lig_limit limit;
    double peak_strain, time_s;
    double strain_rate_per_s;      /* mean rate of the loading from the onset of tension to the peak */
    double strain_rate_max_per_s;  /* the largest sample-to-sample rate on that loading */
    double peak_force_N, force_time_s;
    double p_sub, p_cat;           /* at the peak; NAN: no published limit */
    nm_injury_verdict verdict;
    double t_cross[NM_INJ_NLEVELS];/* first crossing of each threshold, s; NAN if never */
    int t_cross_root[NM_INJ_NLEVELS]; /* 1: the simulation's root time, 0: interpolated */
    int past_deck_e_fail;          /* the peak is past the deck's own failure strain e_fail */
} nm_injury_lig_result;

/* a group of ligaments: one level, one type, or the whole neck */
typedef struct {
    char name[16];
    int n;                         /* ligaments in the group (0: the type is absent) */
    nm_injury_verdict worst;
    int worst_lig;                 /* the ligament with the worst verdict, -1 if n == 0 */
    double p_sub_max, p_cat_max;   /* NAN if no ligament of the group has that limit */
    int p_sub_lig, p_cat_lig;      /* -1 likewise */
    int n_at[NM_VERDICT_N];        /* ligaments at each verdict */
    int n_no_limit;                /* ligaments with neither failure limit published */
} nm_injury_group;

typedef enum {
    NM_JOINT_INTACT = 0,
    NM_JOINT_BEYOND_PHYSIOLOGICAL, /* a rotation past its physiological value */
    NM_JOINT_INJURED               /* a load (or rotation) past its injury threshold */
} nm_injury_joint_verdict;

/* "intact", "beyond physiological", "injured" */
const char *nm_injury_joint_verdict_name(nm_injury_joint_verdict v);

/* one joint over the run. Loads: the joint's load on the upper body in the joint frame
 * (compression = -Fz where Fz < 0, tension = Fz where > 0, shear = |(Fx, Fy)|). Rotations: the
 * joint's rotation vector (SAE: +theta_y extension): flexion = max(-theta_y), extension =
 * max(theta_y), lateral = max|theta_x|, axial = max|theta_z| */
typedef struct {
    double peak_compression_N, t_compression_s;
    double peak_tension_N, t_tension_s;
    double peak_shear_N, t_shear_s;
    double peak_moment_Nm[3], t_moment_s[3];   /* largest |M| about x, y, z */
    double peak_rot[NM_ROM_N], t_rot_s[NM_ROM_N]; /* rad */
    double p_compression, p_tension, p_shear;  /* NAN: no limit */
    double rot_phys[NM_ROM_N];                 /* the physiological values, rad; NAN if none */
    double rot_injury[NM_ROM_N];               /* injury values, rad; NAN if none */
    nm_injury_joint_verdict verdict;
} nm_injury_joint_result;

typedef struct nm_injury_result {
    const nm_injury_limits *lim;   /* the limits used (not owned) */
    int nlig;
    nm_injury_lig_result *lig;
    int nlevels;
    nm_injury_group *level;        /* ligament levels in the order they first occur in the model */
    nm_injury_group type[NM_LIG_NTYPES];
    nm_injury_group neck;          /* the neck measure: neck.p_cat_max (see the top of this file) */
    int n_past_sub;                /* ligaments at sub-catastrophic or ruptured */
    nm_injury_joint_result joint[NM_NJOINT];
    nm_injury_joint_verdict joint_worst;
    int n_root_times;              /* crossing times taken from the simulation */
} nm_injury_result;

/* judge a run. t_cross (may be NULL): the simulation's first crossing times in the layout of
 * nm_injury_thresholds (NAN where none). The record must hold the model's ligaments and at
 * least one sample with unit quaternions. */
nm_status nm_injury_assess(const nm_model *m, const nm_injury_limits *lim,
                           const nm_run_record *rec, const double *t_cross,
                           nm_injury_result *res, nm_error *err);
void nm_injury_result_free(nm_injury_result *res);

/* ================================================================ report sections */

/* "ligaments": one object per element (name, type, level, side, peak_strain, peak_strain_pct,
 * time_s, strain_rate_per_s, peak_force_N, p_subcatastrophic, p_catastrophic, verdict,
 * first_crossing, limits, limit_source or "no published limit") */
struct cJSON *nm_injury_ligaments_json(const nm_model *m, const nm_injury_result *r);
/* "joints": per joint, peak loads, moments and rotations against the joint limits */
struct cJSON *nm_injury_joints_json(const nm_model *m, const nm_injury_result *r);
/* "neck": the neck measure, the worst verdicts, and the aggregates by level and by type */
struct cJSON *nm_injury_neck_json(const nm_model *m, const nm_injury_result *r);
/* add (or replace) the three sections in a report object */
nm_status nm_injury_json_add(struct cJSON *report, const nm_model *m, const nm_injury_result *r,
                             nm_error *err);

#endif
