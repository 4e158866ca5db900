/* neckmon model: the deck's muscle file (neckmodel/muscles_<deck>.json, tools/build_muscles.py)
 * read, checked and converted into the model's muscles and their shared law.
 *
 * The deck names the file by its top-level key "muscles" (a path relative to the deck's folder);
 * a deck without the key, or with an empty array, has no muscles. The file declares its units,
 * its sources (every muscle and every law block names keys of them), the law (Millard 2012 curve
 * parameters, fibre damping, maximum contraction velocity and pennation, activation time
 * constants) and the muscles: name, excitation group, side, path points (world coordinates of the
 * deck's neutral posture, each on a body), maximum isometric force, optimal fibre length, tendon
 * slack length and pennation. Every error names the file, the muscle and the field. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/json.h"
#include "model/muscles.h"

#define MUSCLE_FILE_MAX_BYTES ((size_t)16 << 20)
#define MUSCLE_MAX 512

static const char *const GROUP_NAMES[NM_MUSCLE_NGROUPS] = {"flexor", "extensor"};
static const char *const BODY_NAMES[NM_NBODY] = {"T1", "C7", "C6", "C5", "C4",
                                                 "C3", "C2", "C1", "head"};

const char *nm_muscle_group_name(nm_muscle_group g)
{
    return g >= 0 && g < NM_MUSCLE_NGROUPS ? GROUP_NAMES[g] : "?";
}

int nm_muscle_group_from_name(const char *s)
{
    for (int g = 0; s && g < NM_MUSCLE_NGROUPS; g++)
        if (strcmp(s, GROUP_NAMES[g]) == 0)
            return g;
    return -1;
}

int nm_model_muscle(const nm_model *m, const char *name)
{
    for (int i = 0; m && name && i < m->nmus; i++)
        if (strcmp(m->mus[i].name, name) == 0)
            return i;
    return -1;
}

// ---------------------------------------------------------------- reading context

typedef struct {
    const char *file;
    nm_error *err;
    const cJSON *sources;
    double length, force, angle, time; /* file units to SI */
    const char *u_length;
} mfile;

static nm_status bad(const mfile *f, const char *where, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static nm_status bad(const mfile *f, const char *where, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    nm_status st = nm_error_setv(f->err, NM_ERR_INPUT, f->file, 0, where, fmt, ap);
    va_end(ap);
    return st;
}

static const cJSON *get(const cJSON *o, const char *key)
{
    return cJSON_GetObjectItemCaseSensitive(o, key);
}

// a required finite number, times scale; a {"value": x} object is taken as x
static nm_status number(const mfile *f, const cJSON *o, const char *key, const char *where,
                        double scale, double *out)
{
    const cJSON *it = get(o, key);
    if (cJSON_IsObject(it))
        it = get(it, "value");
    if (!it)
        return bad(f, where, "missing field '%s' (a number)", key);
    if (!cJSON_IsNumber(it) || !isfinite(it->valuedouble))
        return bad(f, where, "field '%s' is not a finite number", key);
    *out = it->valuedouble * scale;
    return NM_OK;
}

static nm_status string(const mfile *f, const cJSON *o, const char *key, const char *where,
                        char *out, size_t n)
{
    const cJSON *it = get(o, key);
    if (!cJSON_IsString(it) || !it->valuestring)
        return bad(f, where, "field '%s' is %s, expected a string", key, it ? "not a string" :
                   "missing");
    if (strlen(it->valuestring) >= n)
        return bad(f, where, "field '%s' is longer than %zu characters", key, n - 1);
    snprintf(out, n, "%s", it->valuestring);
    return NM_OK;
}

// field `key` (e.g. "source") names keys of "sources", at least one
static nm_status sourced(const mfile *f, const cJSON *o, const char *key, const char *where)
{
    char keys[512], *save = NULL;
    nm_status st = string(f, o, key, where, keys, sizeof keys);
    if (st != NM_OK)
        return st;
    int n = 0;
    for (char *k = strtok_r(keys, ", ", &save); k; k = strtok_r(NULL, ", ", &save), n++)
        if (!cJSON_IsString(get(f->sources, k)))
            return bad(f, where, "field '%s': key '%s' is not in 'sources'", key, k);
    return n ? NM_OK : bad(f, where, "field '%s' names no source key", key);
}

// the "units" object: length, force, angle, time, each one of the names this reader knows
static nm_status units(mfile *f, const cJSON *u)
{
    static const struct {
        const char *q, *name;
        double scale;
    } KNOWN[] = {{"length", "mm", 1e-3}, {"length", "cm", 1e-2}, {"length", "m", 1.0},
                 {"force", "N", 1.0},    {"force", "kN", 1e3},   {"angle", "rad", 1.0},
                 {"angle", "deg", 3.14159265358979323846 / 180.0}, {"time", "ms", 1e-3},
                 {"time", "s", 1.0}};
    double *dst[4] = {&f->length, &f->force, &f->angle, &f->time};
    const char *q[4] = {"length", "force", "angle", "time"};
    if (!cJSON_IsObject(u))
        return bad(f, "units", "missing or not an object");
    for (int k = 0; k < 4; k++) {
        const cJSON *v = get(u, q[k]);
        if (!cJSON_IsString(v))
            return bad(f, "units", "field '%s' is missing or not a unit name", q[k]);
        size_t i = 0;
        while (i < sizeof KNOWN / sizeof KNOWN[0] &&
               (strcmp(KNOWN[i].q, q[k]) != 0 || strcmp(KNOWN[i].name, v->valuestring) != 0))
            i++;
        if (i == sizeof KNOWN / sizeof KNOWN[0])
            return bad(f, "units", "field '%s' is '%s', not a unit this reader knows", q[k],
                       v->valuestring);
        *dst[k] = KNOWN[i].scale;
        if (k == 0)
            f->u_length = KNOWN[i].name;
    }
    return NM_OK;
}

// ---------------------------------------------------------------- the law

// a law block: an object with a valid "source"
static nm_status block(const mfile *f, const cJSON *law, const char *key, const cJSON **out)
{
    char where[64];
    snprintf(where, sizeof where, "law %s", key);
    *out = get(law, key);
    if (!cJSON_IsObject(*out))
        return bad(f, "law", "missing block '%s'", key);
    return sourced(f, *out, "source", where);
}

// numbers of a block by name into out[], unscaled
static nm_status numbers(const mfile *f, const cJSON *o, const char *where,
                         const char *const *names, int n, double *out)
{
    for (int i = 0; i < n; i++) {
        nm_status st = number(f, o, names[i], where, 1.0, &out[i]);
        if (st != NM_OK)
            return st;
    }
    return NM_OK;
}

static nm_status law_curves(const mfile *f, const cJSON *law, nm_muscle_law *L)
{
    static const char *const ACT[] = {"min_norm_active_fiber_length", "transition_norm_fiber_length",
                                      "max_norm_active_fiber_length", "minimum_value",
                                      "shallow_ascending_slope", "curviness"};
    static const char *const PAS[] = {"strain_at_zero_force", "strain_at_one_norm_force",
                                      "stiffness_at_low_force", "stiffness_at_one_norm_force",
                                      "curviness"};
    static const char *const VEL[] = {"concentric_slope_at_vmax", "concentric_slope_near_vmax",
                                      "isometric_slope", "eccentric_slope_at_vmax",
                                      "eccentric_slope_near_vmax",
                                      "max_eccentric_velocity_force_multiplier",
                                      "concentric_curviness", "eccentric_curviness"};
    const cJSON *o;
    double a[6], p[5], v[8];
    nm_status st;
    if ((st = block(f, law, "active_force_length", &o)) ||
        (st = numbers(f, o, "law active_force_length", ACT, 6, a)))
        return st;
    if (!nm_millard_active(&L->bezier[0], a[0], a[1], a[2], a[3], a[4], a[5]))
        return bad(f, "law active_force_length", "the parameters do not make a Millard curve "
                   "(need 0 <= x0 < x1 < 1 < x3, 0 <= slope < (1 - minimum) / (1 - x1), "
                   "curviness in [0, 1])");
    L->min_active = a[0];
    if ((st = block(f, law, "passive_force_length", &o)) ||
        (st = numbers(f, o, "law passive_force_length", PAS, 5, p)))
        return st;
    if (!nm_millard_passive(&L->bezier[1], p[0], p[1], p[2], p[3], p[4]))
        return bad(f, "law passive_force_length", "the parameters do not make a Millard curve "
                   "(need e1 > e0, 0 < klow < 1 / (e1 - e0) < kiso, curviness in [0, 1])");
    if ((st = block(f, law, "force_velocity", &o)) ||
        (st = numbers(f, o, "law force_velocity", VEL, 8, v)))
        return st;
    if (!nm_millard_velocity(&L->bezier[2], v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7]))
        return bad(f, "law force_velocity", "the parameters do not make a Millard curve (see "
                   "OpenSim's ForceVelocityCurve for the admissible slopes)");
    nm_mcurve_build(&L->active, &L->bezier[0]);
    nm_mcurve_build(&L->passive, &L->bezier[1]);
    nm_mcurve_build(&L->velocity, &L->bezier[2]);
    nm_mcurve2_build(&L->length, &L->bezier[0], &L->bezier[1]);
    return NM_OK;
}

static nm_status law_scalars(const mfile *f, const cJSON *law, nm_muscle_law *L)
{
    const cJSON *o;
    double pen;
    nm_status st;
    if ((st = block(f, law, "fiber_damping", &o)) ||
        (st = number(f, law, "fiber_damping", "law", 1.0, &L->damping)) ||
        (st = block(f, law, "max_contraction_velocity", &o)) ||
        (st = number(f, law, "max_contraction_velocity", "law", 1.0, &L->v_max)) ||
        (st = block(f, law, "max_pennation", &o)) ||
        (st = number(f, law, "max_pennation", "law", f->angle, &pen)) ||
        (st = block(f, law, "activation", &o)) ||
        (st = number(f, o, "tau_act", "law activation", f->time, &L->tau_act)) ||
        (st = number(f, o, "tau_deact", "law activation", f->time, &L->tau_deact)) ||
        (st = number(f, o, "minimum", "law activation", 1.0, &L->a_min)))
        return st;
    if (L->damping < 0)
        return bad(f, "law fiber_damping", "is negative");
    if (!(L->v_max > 0))
        return bad(f, "law max_contraction_velocity", "must be positive (optimal lengths per s)");
    if (!(pen > 0 && pen < 1.5707963267948966))
        return bad(f, "law max_pennation", "must lie between 0 and 90 deg");
    if (!(L->tau_act > 0) || !(L->tau_deact > 0))
        return bad(f, "law activation", "fields 'tau_act' and 'tau_deact' must be positive times");
    if (!(L->a_min >= 0 && L->a_min < 1))
        return bad(f, "law activation", "field 'minimum' must lie in [0, 1)");
    L->cos_pen_min = cos(pen);
    return NM_OK;
}

// ---------------------------------------------------------------- one muscle

// chain index of a body name, -1 if none
static int body_index(const char *name)
{
    for (int b = 0; b < NM_NBODY; b++)
        if (strcmp(BODY_NAMES[b], name) == 0)
            return b;
    return -1;
}

// the path: 2 ... NM_MUSCLE_MAXPTS points, each {"body", "point"}, stored in body frames
static nm_status muscle_path(const mfile *f, const cJSON *path, const char *where,
                             const nm_model *m, nm_muscle *u)
{
    int n = cJSON_GetArraySize(path);
    if (!cJSON_IsArray(path) || n < 2 || n > NM_MUSCLE_MAXPTS)
        return bad(f, where, "field 'path' must be an array of 2 to %d points", NM_MUSCLE_MAXPTS);
    u->npts = n;
    double prev[3] = {0, 0, 0};
    int k = 0, bodies = 0;
    u->l_neutral = 0.0;
    for (const cJSON *pt = path->child; pt; pt = pt->next, k++) {
        char bname[16], pw[96];
        snprintf(pw, sizeof pw, "%s point %d", where, k + 1);
        nm_status st = string(f, pt, "body", pw, bname, sizeof bname);
        if (st != NM_OK)
            return st;
        int b = body_index(bname);
        if (b < 0)
            return bad(f, pw, "field 'body': unknown body '%s' (expected T1, C7 ... C1, head)", bname);
        const cJSON *x = get(pt, "point");
        if (!cJSON_IsArray(x) || cJSON_GetArraySize(x) != 3)
            return bad(f, pw, "field 'point' must be three numbers (%s, world)", f->u_length);
        double w[3];
        int i = 0;
        for (const cJSON *v = x->child; v; v = v->next, i++) {
            if (!cJSON_IsNumber(v) || !isfinite(v->valuedouble))
                return bad(f, pw, "field 'point' component %d is not a finite number", i + 1);
            w[i] = v->valuedouble * f->length;
        }
        u->body[k] = b;
        for (i = 0; i < 3; i++)
            u->p[k][i] = w[i] - m->body[b].com0[i];
        if (k > 0) {
            double d = sqrt((w[0] - prev[0]) * (w[0] - prev[0]) + (w[1] - prev[1]) * (w[1] - prev[1]) +
                            (w[2] - prev[2]) * (w[2] - prev[2]));
            if (!(d > 1e-9))
                return bad(f, pw, "the point coincides with the one before it");
            u->l_neutral += d;
            bodies += b != u->body[k - 1];
            u->seg_len0[k - 1] = b == u->body[k - 1] ? d : 0.0;
        }
        memcpy(prev, w, sizeof prev);
    }
    if (bodies == 0)
        return bad(f, where, "field 'path': every point is on body %s, so the muscle loads nothing",
                   BODY_NAMES[u->body[0]]);
    return NM_OK;
}

static nm_status muscle(const mfile *f, const cJSON *o, int idx, const nm_model *m,
                        const nm_muscle_law *L, nm_muscle *u)
{
    char where[80], group[16], side[4];
    snprintf(where, sizeof where, "muscles[%d]", idx);
    if (!cJSON_IsObject(o))
        return bad(f, where, "is not an object");
    nm_status st = string(f, o, "name", where, u->name, sizeof u->name);
    if (st != NM_OK)
        return st;
    snprintf(where, sizeof where, "muscle '%s'", u->name);
    for (int i = 0; i < idx; i++)
        if (strcmp(m->mus[i].name, u->name) == 0)
            return bad(f, where, "field 'name': muscle '%s' appears twice", u->name);
    if ((st = string(f, o, "group", where, group, sizeof group)) ||
        (st = string(f, o, "side", where, side, sizeof side)))
        return st;
    int g = nm_muscle_group_from_name(group);
    if (g < 0)
        return bad(f, where, "field 'group' is '%s', expected flexor or extensor", group);
    u->group = (nm_muscle_group)g;
    if (strcmp(side, "L") != 0 && strcmp(side, "R") != 0)
        return bad(f, where, "field 'side' is '%s', expected L or R", side);
    u->side = side[0];
    if ((st = muscle_path(f, get(o, "path"), where, m, u)) ||
        (st = number(f, o, "f_max", where, f->force, &u->f_max)) ||
        (st = number(f, o, "l_opt", where, f->length, &u->l_opt)) ||
        (st = number(f, o, "l_slack", where, f->length, &u->l_slack)) ||
        (st = number(f, o, "pennation", where, f->angle, &u->pennation)))
        return st;
    if (!(u->f_max > 0))
        return bad(f, where, "field 'f_max' is %g N, expected a positive force", u->f_max);
    if (!(u->l_opt > 0))
        return bad(f, where, "field 'l_opt' is %g %s, expected a positive length",
                   u->l_opt / f->length, f->u_length);
    if (!(u->l_slack >= 0))
        return bad(f, where, "field 'l_slack' is negative");
    if (!(u->pennation >= 0 && cos(u->pennation) > L->cos_pen_min))
        return bad(f, where, "field 'pennation' must lie between 0 and the law's max_pennation");
    u->height = u->l_opt * sin(u->pennation);
    if ((st = sourced(f, o, "source", where)))
        return st;
    return get(o, "group_source") ? sourced(f, o, "group_source", where) : NM_OK;
}

// ---------------------------------------------------------------- the file

static nm_status parse_file(mfile *f, const cJSON *root, nm_model *m)
{
    nm_status st;
    if (!cJSON_IsObject(root))
        return bad(f, "muscle file", "the top level is not an object");
    f->sources = get(root, "sources");
    if (!cJSON_IsObject(f->sources))
        return bad(f, "muscle file", "missing field 'sources' (an object of citations)");
    if ((st = units(f, get(root, "units"))))
        return st;
    const cJSON *law = get(root, "law");
    if (!cJSON_IsObject(law))
        return bad(f, "muscle file", "missing field 'law' (an object)");
    if ((st = sourced(f, law, "source", "law")) || (st = law_curves(f, law, &m->mlaw)) ||
        (st = law_scalars(f, law, &m->mlaw)))
        return st;
    const cJSON *arr = get(root, "muscles");
    int n = cJSON_GetArraySize(arr);
    if (!cJSON_IsArray(arr) || n > MUSCLE_MAX)
        return bad(f, "muscle file", "field 'muscles' must be an array of at most %d muscles",
                   MUSCLE_MAX);
    m->mus = nm_calloc((size_t)(n > 0 ? n : 1), sizeof *m->mus);
    if (!m->mus)
        return nm_error_set(f->err, NM_ERR_NOMEM, f->file, 0, "muscles", "out of memory");
    int i = 0;
    for (const cJSON *o = arr->child; o; o = o->next, i++) {
        if ((st = muscle(f, o, i, m, &m->mlaw, &m->mus[i])))
            return st;
        m->nmus = i + 1;
    }
    return NM_OK;
}

// the muscle file's path: name relative to the deck's folder (absolute names kept)
static void resolve(const char *deck_file, const char *name, char *out, size_t n)
{
    const char *slash = strrchr(deck_file, '/');
    if (name[0] == '/' || !slash)
        snprintf(out, n, "%s", name);
    else
        snprintf(out, n, "%.*s/%s", (int)(slash - deck_file), deck_file, name);
}

nm_status nm_model_muscles(nm_model *m, const cJSON *item, const char *deck_file, nm_error *err)
{
    m->nmus = 0;
    m->mus = NULL;
    if (!item || (cJSON_IsArray(item) && cJSON_GetArraySize(item) == 0))
        return NM_OK;
    if (!cJSON_IsString(item) || !item->valuestring || !item->valuestring[0])
        return nm_error_set(err, NM_ERR_INPUT, deck_file, 0, "deck", "field 'muscles' must name "
                            "the deck's muscle file (a path relative to the deck) or be []");
    resolve(deck_file, item->valuestring, m->muscles_path, sizeof m->muscles_path);
    char *text = NULL;
    size_t len = 0;
    nm_error rerr;
    if (nm_read_file(m->muscles_path, MUSCLE_FILE_MAX_BYTES, &text, &len, &rerr) != NM_OK)
        return nm_error_set(err, NM_ERR_INPUT, deck_file, 0, "deck", "field 'muscles': cannot "
                            "read the muscle file %s: %s", m->muscles_path, rerr.msg);
    const char *at = NULL; /* where the text goes wrong */
    cJSON *root = json_parse(text, len, &at);
    nm_status st;
    mfile f = {.file = m->muscles_path, .err = err};
    if (!root)
        st = nm_error_set(err, NM_ERR_INPUT, f.file, at ? nm_text_line(text, len, at) : 0,
                          "muscle file", "not valid JSON");
    else
        st = parse_file(&f, root, m);
    if (st == NM_OK)
        nm_model_sha256_hex(text, len, m->muscles_sha256);
    cJSON_Delete(root);
    free(text);
    return st;
}

nm_status nm_model_copy(const nm_model *m, nm_model **out, nm_error *err)
{
    nm_model *c = nm_calloc(1, sizeof *c);
    if (c) {
        *c = *m;
        c->lig = nm_calloc((size_t)(m->nlig > 0 ? m->nlig : 1), sizeof *c->lig);
        c->mus = nm_calloc((size_t)(m->nmus > 0 ? m->nmus : 1), sizeof *c->mus);
    }
    if (!c || !c->lig || !c->mus) {
        if (c) {
            free(c->lig);
            free(c->mus);
        }
        free(c);
        return nm_error_set(err, NM_ERR_NOMEM, NULL, 0, NULL, "out of memory copying a model");
    }
    if (m->nlig > 0)
        memcpy(c->lig, m->lig, (size_t)m->nlig * sizeof *c->lig);
    if (m->nmus > 0)
        memcpy(c->mus, m->mus, (size_t)m->nmus * sizeof *c->mus);
    *out = c;
    return NM_OK;
}
