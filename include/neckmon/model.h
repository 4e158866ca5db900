/* neckmon model: the multibody neck deck (a neckmodel JSON file) as an immutable nm_model.
 *
 * Loaded once, never changed, safe to share between threads (MuJoCo's mjModel split). All
 * numbers SI. Axes: SAE J211 (x anterior, y right, z down). Every body frame has its origin at
 * the body's centre of mass and is parallel to the world frame in the neutral posture, so a
 * body's neutral pose is its CoM position alone; points on a body are stored in its frame.
 *
 * Body order is the chain from the prescribed base up: 0 T1, 1 C7, 2 C6, ... 7 C1, 8 head
 * (state ordering that keeps the Jacobian banded). */
#ifndef NECKMON_MODEL_H
#define NECKMON_MODEL_H

#include "neckmon/core.h"

#define NM_NBODY 9
#define NM_NJOINT 8
#define NM_CURVE_MAX 48
#define NM_BODY_T1 0
#define NM_BODY_HEAD 8

/* a tabulated curve y(x), x strictly increasing; evaluated as a monotone C1 cubic (PCHIP),
 * extended linearly with the end slopes outside [x0, xn] */
typedef struct {
    int n;
    double x[NM_CURVE_MAX];
    double y[NM_CURVE_MAX];
    double m[NM_CURVE_MAX]; /* the knots' slopes, when `prepared` (nm_curve_prepare) */
    int prepared;           /* 1: m holds the slopes of x, y; whoever changes them calls
                               nm_curve_prepare again (or sets 0: slopes computed per call) */
} nm_curve;

typedef struct {
    char name[16];       /* "T1", "C7" ... "C1", "head" */
    double mass;         /* kg */
    double inertia[3];   /* principal moments about the CoM along the body axes, kg m^2 */
    double com0[3];      /* neutral CoM position, world, m */
    int prescribed;      /* 1 for T1 (and the head in the t1-head drive mode, set by sim) */
} nm_body;

/* intervertebral joint (disc and facets lumped): a 6-DOF nonlinear bushing between a lower
 * and an upper body. The joint frame is fixed in the lower body at the joint centre, pitched by
 * `tilt` about y (disc-plane inclination); the upper body carries a matching frame that
 * coincides with it in the neutral posture. d = position of the upper frame's origin in the joint
 * frame, theta = rotation vector of the upper frame relative to the joint frame (SAE axes: +d_z
 * is the upper body moving down = compression, +theta_y = extension). Each curve gives the
 * joint's restoring load for a deflection and increases monotonically through (0, 0): the load
 * on the upper body is -curve[k](d_k) - damping[k] d_k' (translations x y z, m -> N) and
 * -curve[3+k](theta_k) - damping[3+k] theta_k' (rotations x y z, rad -> N m); the lower body
 * gets the reaction. Asymmetric tissue gives curves with different slopes either side of 0. */
typedef struct {
    char name[16];        /* "C7-T1", ..., "C0-C1" */
    int lower, upper;     /* body indices */
    double centre_lower[3]; /* joint centre in the lower body frame, m */
    double centre_upper[3]; /* the same point in the upper body frame (neutral), m */
    double tilt;          /* joint frame pitch relative to the body axes, rad */
    nm_curve curve[6];    /* x y z translation (m -> N), x y z rotation (rad -> N m) */
    double damping[6];    /* N s/m, N m s/rad */
} nm_joint;

typedef enum {
    NM_LIG_ALL, NM_LIG_PLL, NM_LIG_LF, NM_LIG_CL, NM_LIG_ISL, NM_LIG_LN, NM_LIG_AF,
    NM_LIG_AAOM, NM_LIG_PAOM, NM_LIG_AAAM, NM_LIG_PAAM, NM_LIG_TL, NM_LIG_ALAR, NM_LIG_APICAL,
    NM_LIG_TM, NM_LIG_NTYPES
} nm_ligament_type;

/* one tension-only ligament line element (DESIGN.md "The model", item 2) */
typedef struct {
    char name[40];        /* "C5-C6 CL L" */
    nm_ligament_type type;
    char level[8];        /* "C5-C6", "C0-C1", "C1-C2", "C0-C2" */
    char side;            /* 'L', 'R' or 'M' (midline) */
    int body_a, body_b;   /* lower and upper body */
    double pa[3], pb[3];  /* attachment points in their body frames, m */
    double l0;            /* rest length, m */
    double area;          /* m^2 */
    double e_toe;         /* toe strain */
    double E_toe, E_lin;  /* Pa */
    double m_rate;        /* lengthening-rate scaling s(v) = 1 + m_rate ln(v / v_ref) */
    double v_ref;         /* m/s (10 mm/s) */
    double damping;       /* N s/m, acts only while the element is taut */
    double e_trauma;      /* strain where the traumatic (softening) zone begins */
    double e_fail;        /* failure strain: stiffness reaches zero there */
    double prestrain;     /* neutral strain (l_neutral - l0) / l0 */
} nm_ligament;

/* ---------------------------------------------------------------- muscles (src/model/muscles.c) */

#define NM_MUSCLE_MAXPTS 12  /* path points of one muscle: origin, via points, insertion */
#define NM_MCURVE_N 1025     /* samples of a tabulated muscle curve */

typedef enum { NM_MUSCLE_FLEXOR = 0, NM_MUSCLE_EXTENSOR, NM_MUSCLE_NGROUPS } nm_muscle_group;

/* a normalised muscle curve (Millard 2012 quintic Bezier segments, src/model/millard.c) sampled at
 * load with its exact values and slopes on a uniform grid over the Bezier domain [x0, x1] and
 * evaluated by cubic Hermite interpolation between the samples (C1; values within 1e-7, slopes
 * within 1e-4 relative, test_muscles); linear with the end slopes outside [x0, x1] */
typedef struct {
    double x0, x1, h;                 /* domain and sample spacing */
    double v[NM_MCURVE_N][2];         /* per sample: value, slope (one cache line a lookup) */
} nm_mcurve;

/* the active and passive force-length curves sampled on one grid (one lookup for both in the
 * right-hand side; the same Hermite interpolation as nm_mcurve) */
typedef struct {
    double x0, x1, h;
    double v[NM_MCURVE_N][4];         /* per sample: fL, its slope, fPE, its slope */
} nm_mcurve2;

/* a Millard curve as built: up to 5 quintic Bezier segments x(u), y(u), linear with the end
 * slopes outside [x0, x1] */
typedef struct {
    int nseg;
    double px[5][6], py[5][6];
    double x0, x1, y0, y1, dydx0, dydx1;
} nm_bezier;

/* the Hill-type law shared by every muscle of a model: Millard2012EquilibriumMuscle with a rigid
 * tendon (DESIGN.md "The model", item 3; the numbers and their sources are in the muscle file) */
typedef struct {
    nm_bezier bezier[3];  /* the exact curves: active, passive, velocity */
    nm_mcurve active;     /* fL(l / l_opt) */
    nm_mcurve passive;    /* fPE(l / l_opt) */
    nm_mcurve velocity;   /* fV(v / (v_max l_opt)), + lengthening */
    nm_mcurve2 length;    /* fL and fPE on one grid */
    double damping;       /* beta: fibre damping, normalised force per normalised velocity */
    double v_max;         /* maximum contraction velocity, optimal fibre lengths per s */
    double cos_pen_min;   /* cosine of the largest pennation the fibre may reach */
    double min_active;    /* shortest normalised fibre length with active force */
    double tau_act, tau_deact; /* activation and deactivation time constants, s */
    double a_min;         /* minimum activation of a living muscle (active schemes) */
} nm_muscle_law;

/* one musculotendon line element through npts points (origin, via points, insertion), each on its
 * body; the tension acts along every segment on the bodies at its ends */
typedef struct {
    char name[40];        /* HYOID name: "stern_mast", "stern_mast_L" */
    nm_muscle_group group;
    char side;            /* 'L' or 'R' */
    int npts;
    int body[NM_MUSCLE_MAXPTS];
    double p[NM_MUSCLE_MAXPTS][3]; /* points in their body frames, m */
    double f_max;         /* maximum isometric force, N */
    double l_opt;         /* optimal fibre length, m */
    double l_slack;       /* tendon slack length, m */
    double pennation;     /* pennation at the optimal fibre length, rad */
    double height;        /* l_opt sin(pennation): the fibre's constant width */
    double l_neutral;     /* path length in the neutral posture, m */
    double seg_len0[NM_MUSCLE_MAXPTS]; /* segment k's length where both ends are on one body
                                          (constant), else 0 */
} nm_muscle;

typedef struct {
    char name[64];
    char path[512];
    char sha256[65];      /* checksum of the deck file */
    nm_body body[NM_NBODY];
    nm_joint joint[NM_NJOINT];
    int nlig;
    nm_ligament *lig;
    double condyle_head[3]; /* occipital condyles (C0-C1 joint centre) in the head frame */
    double gravity[3];    /* m/s^2, world; used when gravity is switched on */
    int nmus;             /* muscles of the deck's muscle file (0: none) */
    nm_muscle *mus;
    nm_muscle_law mlaw;
    char muscles_path[512]; /* the muscle file ("" if the deck has none) */
    char muscles_sha256[65]; /* its checksum */
} nm_model;

/* read, check and convert a deck; errors name the element and the field */
nm_status nm_model_load(const char *path, nm_model **model, nm_error *err);
/* the same through a cache of loaded models in the folder dir (NULL or "": none, as
 * nm_model_load): the deck and its muscle file are read and checksummed as always, and where dir
 * holds this executable's model of that deck path, deck text and muscle file, the model is
 * taken from it instead of parsed and built (the same to the last bit); otherwise the deck is
 * loaded and its entry written (a failure to write it is ignored). *from_cache (may be NULL):
 * 1 if the model came from the cache (src/model/cache.c) */
nm_status nm_model_load_cached(const char *path, const char *dir, nm_model **model,
                               int *from_cache, nm_error *err);
/* the same from JSON text (tests, fuzzing); name appears in errors */
nm_status nm_model_parse(const char *json, size_t len, const char *name, nm_model **model,
                         nm_error *err);
void nm_model_free(nm_model *model);

/* body index by name, -1 if none */
int nm_model_body(const nm_model *m, const char *name);
/* ligament type name ("ALL", "CL", ...) and back (-1 if unknown) */
const char *nm_ligament_type_name(nm_ligament_type t);
int nm_ligament_type_from_name(const char *s);

/* evaluate a curve and its slope at x (monotone cubic Hermite, linear outside) */
double nm_curve_eval(const nm_curve *c, double x, double *slope);
/* the same, the search for x's interval starting from *near, the interval of a call before (any
 * value the first time; it is updated): a curve read at slowly changing x finds it at once */
double nm_curve_eval_near(const nm_curve *c, double x, double *slope, int *near);
/* the knots' slopes into c->m once, for nm_curve_eval (the deck parser does it) */
void nm_curve_prepare(nm_curve *c);

/* a muscle curve and its slope at x (tabulated, see nm_mcurve; slope may be NULL) */
double nm_mcurve_eval(const nm_mcurve *c, double x, double *slope);
/* fL and fPE (and their slopes, unless dfl is NULL: then dfp is not set either) at x from the
 * common table */
void nm_mcurve2_eval(const nm_mcurve2 *c, double x, double *fl, double *dfl, double *fp,
                     double *dfp);
/* the exact Millard curve behind a tabulated one (0 active, 1 passive, 2 velocity) of a law, by
 * solving the quintic Bezier for x: for tests and the tabulation */
double nm_muscle_curve_exact(const nm_muscle_law *law, int which, double x, double *slope);
/* the name of a muscle group ("flexor", "extensor") and back (-1 if unknown) */
const char *nm_muscle_group_name(nm_muscle_group g);
int nm_muscle_group_from_name(const char *s);
/* muscle index by name, -1 if none */
int nm_model_muscle(const nm_model *m, const char *name);
/* a deep copy of a model (its own ligament and muscle arrays) */
nm_status nm_model_copy(const nm_model *m, nm_model **out, nm_error *err);

/* ---------------------------------------------------------------- postures (src/model/posture.c)
 * Occupant postures (seed 004) as neutral-pose changes of a deck, read from a posture file
 * (neckmodel/postures_<deck>.json, tools/build_postures.py): a torso lean turns T1 and the whole
 * neck forward about the C7-T1 centre; a head flexion turns each joint by its share of the angle
 * about its centre. The posture's deck has every body at its new pose with its frame re-aligned to
 * the world there (points, joint centres and tilts re-expressed; the principal moments kept, exact
 * about y for these sagittal turns), the joints re-zeroed in the new pose, and every ligament's and
 * muscle's rest length kept: an element stretched by the posture starts pre-strained (its
 * nm_ligament.prestrain says by how much). The run then holds the posture (nm_dyn_hold_pose). */

#define NM_POSTURE_MAX 8

typedef struct {
    char name[8];               /* "NP", "TL", "HF", "HF/TL" */
    double torso_pitch;         /* rad about y, SAE: + = extension, a forward lean is negative */
    double flexion[NM_NJOINT];  /* rad per joint, + = flexion (the upper body turns forward) */
} nm_posture;

typedef struct {
    int n;
    nm_posture p[NM_POSTURE_MAX];
    char path[512];
} nm_posture_set;

/* read a posture file; errors name the file, the posture and the field */
nm_status nm_posture_load(const char *path, nm_posture_set *set, nm_error *err);
/* a posture by name, NULL if none */
const nm_posture *nm_posture_find(const nm_posture_set *set, const char *name);
/* the deck m in posture p (a new model; free it with nm_model_free) */
nm_status nm_model_posture(const nm_model *m, const nm_posture *p, nm_model **out, nm_error *err);

#endif
