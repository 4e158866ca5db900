/* The injury limits file (injury/ligament_limits.json): read with cJSON and checked on the way in.
 *
 * Every limit states its form and, unless the form is "none", its quantity, unit, parameters,
 * source, citation, status, "verified" and "estimated" (with a reason when estimated); a "none"
 * states the reason. Every ligament type of the model must have an entry, so a missing limit is
 * said, not silent; two entries may not cover the same type and level. Errors name the file and
 * the JSON path of the field. Numbers are converted to SI here (% -> 1, mm -> m, deg -> rad). */
#include <assert.h>
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/json.h"
#include "neckmon/injury.h"

#define LIMITS_SCHEMA "neckmon-ligament-limits/1"
#define LIMITS_MAX_BYTES ((size_t)16 << 20)
#define PI 3.14159265358979323846

/* ---------------------------------------------------------------- one limit */

static const struct {
    const char *name;
    nm_injury_form form;
} FORMS[] = {
    {"none", NM_INJ_FORM_NONE},           {"normal_truncated_at_zero", NM_INJ_FORM_NORMAL_TRUNC},
    {"normal", NM_INJ_FORM_NORMAL},       {"lognormal", NM_INJ_FORM_LOGNORMAL},
    {"uniform", NM_INJ_FORM_UNIFORM},
};

static const char *const STATUSES[] = {"verified", "seed", "derived", "not found"};

// the quantity and how many of the file's units make one SI unit (a divisor: 35 / 100 is
// exactly the double 0.35, 35 * 0.01 is not)
static nm_status read_quantity(jread *c, const cJSON *o, const char *path, int force_only,
                               nm_injury_quantity *q, double *per_si)
{
    static const struct {
        const char *quantity, *unit;
        nm_injury_quantity q;
        double per_si;
    } U[] = {
        {"strain", "%", NM_INJ_STRAIN, 100.0},    {"strain", "1", NM_INJ_STRAIN, 1.0},
        {"elongation", "mm", NM_INJ_ELONGATION, 1e3}, {"elongation", "m", NM_INJ_ELONGATION, 1.0},
        {"force", "N", NM_INJ_FORCE, 1.0},        {"force", "kN", NM_INJ_FORCE, 1e-3},
    };
    char qs[24], us[16];
    nm_status st = jread_str(c, o, "quantity", path, qs, sizeof qs);
    if (st == NM_OK)
        st = jread_str(c, o, "unit", path, us, sizeof us);
    if (st != NM_OK)
        return st;
    if (force_only && strcmp(qs, "force") != 0)
        return jread_bad(c, path, "'quantity' is '%s', expected 'force' for a joint load", qs);
    int known_q = 0;
    for (size_t i = 0; i < sizeof U / sizeof U[0]; i++) {
        if (strcmp(qs, U[i].quantity) != 0)
            continue;
        known_q = 1;
        if (strcmp(us, U[i].unit) == 0) {
            *q = U[i].q;
            *per_si = U[i].per_si;
            return NM_OK;
        }
    }
    if (!known_q)
        return jread_bad(c, path,
                         "'quantity' is '%s', expected 'strain', 'elongation' or 'force'", qs);
    return jread_bad(c, path,
                     "'unit' is '%s', which is not a unit of %s (strain: %% or 1, elongation: "
               "mm or m, force: N or kN)", us, qs);
}

// the parameters of a form, converted to SI
static nm_status read_params(jread *c, const cJSON *o, const char *path, double per_si,
                             nm_injury_dist *d)
{
    nm_status st = NM_OK;
    switch (d->form) {
    case NM_INJ_FORM_NORMAL:
    case NM_INJ_FORM_NORMAL_TRUNC:
        if ((st = jread_num(c, o, "mean", path, &d->mean)) || (st = jread_num(c, o, "sd", path,
                                                                              &d->sd)))
            return st;
        if (!(d->mean > 0))
            return jread_bad(c, path, "'mean' must be a positive number");
        if (!(d->sd > 0))
            return jread_bad(c, path, "'sd' must be a positive number");
        d->mean /= per_si;
        d->sd /= per_si;
        break;
    case NM_INJ_FORM_LOGNORMAL:
        if ((st = jread_num(c, o, "mu_ln", path, &d->mu_ln)) ||
            (st = jread_num(c, o, "sigma_ln", path, &d->sigma_ln)))
            return st;
        if (!(d->sigma_ln > 0))
            return jread_bad(c, path, "'sigma_ln' must be a positive number");
        d->mu_ln -= log(per_si);
        break;
    case NM_INJ_FORM_UNIFORM:
        if ((st = jread_num(c, o, "lo", path, &d->lo)) || (st = jread_num(c, o, "hi", path,
                                                                          &d->hi)))
            return st;
        if (!(d->lo >= 0) || !(d->hi > d->lo))
            return jread_bad(c, path, "expected 0 <= 'lo' < 'hi'");
        d->lo /= per_si;
        d->hi /= per_si;
        break;
    case NM_INJ_FORM_NONE:
        break;
    }
    return st;
}

// the provenance members: status, verified, estimated (+ reason), source, cite
static nm_status read_provenance(jread *c, const cJSON *o, const char *path, nm_injury_limit *l)
{
    nm_status st = jread_str(c, o, "status", path, l->status, sizeof l->status);
    if (st != NM_OK)
        return st;
    int known = 0;
    for (size_t i = 0; i < sizeof STATUSES / sizeof STATUSES[0]; i++)
        known |= strcmp(l->status, STATUSES[i]) == 0;
    if (!known)
        return jread_bad(c, path, "'status' is '%s', expected verified, seed, derived or not found",
                   l->status);
    if ((st = jread_bool(c, o, "verified", path, &l->verified)) ||
        (st = jread_bool(c, o, "estimated", path, &l->estimated)) ||
        (st = jread_str(c, o, "source", path, l->source, sizeof l->source)) ||
        (st = jread_str(c, o, "cite", path, l->cite, sizeof l->cite)))
        return st;
    if (l->verified && strcmp(l->status, "verified") != 0)
        return jread_bad(c, path, "'verified' is true but 'status' is '%s'", l->status);
    if (l->estimated && !l->reason[0])
        return jread_bad(c, path, "'estimated' is true but there is no 'reason'");
    return NM_OK;
}

/* a limit object: {"form": "none", "reason"} or a distribution with its provenance. *l is zeroed
 * already (it lies in the calloc'd entries or the memset limits): clearing its 3 kB again would
 * fault in the pages of strings that stay empty, at some 9 us a page */
static nm_status read_limit(jread *c, const cJSON *o, const char *path, int force_only,
                            int none_allowed, nm_injury_limit *l)
{
    assert(l->d.form == NM_INJ_FORM_NONE && !l->status[0] && !l->cite[0]);
    if (!cJSON_IsObject(o))
        return jread_bad(c, path, "missing (expected an object with 'form' and its parameters, or "
                   "'form': 'none' with the 'reason')");
    char fs[40];
    nm_status st = jread_str(c, o, "form", path, fs, sizeof fs);
    if (st != NM_OK)
        return st;
    int found = 0;
    for (size_t i = 0; i < sizeof FORMS / sizeof FORMS[0]; i++)
        if (strcmp(fs, FORMS[i].name) == 0) {
            l->d.form = FORMS[i].form;
            found = 1;
        }
    if (!found)
        return jread_bad(c, path, "'form' is '%s', expected normal_truncated_at_zero, normal, "
                   "lognormal, uniform or none", fs);
    jread_copy(l->reason, sizeof l->reason, jread_get(o, "reason"));
    jread_copy(l->note, sizeof l->note, jread_get(o, "note"));
    jread_copy(l->cite, sizeof l->cite, jread_get(o, "cite"));
    jread_copy(l->source, sizeof l->source, jread_get(o, "source"));
    if (l->d.form == NM_INJ_FORM_NONE) {
        if (!none_allowed)
            return jread_bad(c, path, "an alternative must be a distribution, not 'none'");
        if (!l->reason[0])
            return jread_bad(c, path,
                             "'form' is 'none' but there is no 'reason' (say where the limit "
                       "was looked for)");
        snprintf(l->status, sizeof l->status, "not found");
        return NM_OK;
    }
    double per_si = 1.0;
    if ((st = read_quantity(c, o, path, force_only, &l->d.quantity, &per_si)) ||
        (st = read_params(c, o, path, per_si, &l->d)) || (st = read_provenance(c, o, path, l)))
        return st;
    if (l->d.form == NM_INJ_FORM_UNIFORM && !l->estimated)
        return jread_bad(c, path,
                         "a 'uniform' range is a reading of a range without mean or SD: mark "
                   "it 'estimated': true with the reason");
    const cJSON *n = jread_get(o, "n");
    if (n && !cJSON_IsNull(n)) {
        if (!cJSON_IsNumber(n) || n->valuedouble < 0 || n->valuedouble != floor(n->valuedouble))
            return jread_bad(c, path, "'n' must be a whole number of specimens or null");
        l->n = (int)n->valuedouble;
    }
    return NM_OK;
}

// an optional array of alternatives
static nm_status read_alternatives(jread *c, const cJSON *o, const char *key, const char *parent,
                                   nm_injury_limit *alt, int *n)
{
    const cJSON *arr = jread_get(o, key);
    char path[128];
    snprintf(path, sizeof path, "%s.%s", parent, key);
    *n = 0;
    if (!arr)
        return NM_OK;
    if (!cJSON_IsArray(arr) || cJSON_GetArraySize(arr) > NM_INJURY_MAX_ALT)
        return jread_bad(c, path, "expected an array of at most %d limits", NM_INJURY_MAX_ALT);
    const cJSON *it;
    cJSON_ArrayForEach(it, arr) {
        char p[160];
        snprintf(p, sizeof p, "%s[%d]", path, *n);
        nm_status st = read_limit(c, it, p, 0, 0, &alt[*n]);
        if (st != NM_OK)
            return st;
        (*n)++;
    }
    return NM_OK;
}

/* ---------------------------------------------------------------- ligament entries */

// a level name: "C5-C6", "C0-C2", "C7-T1"
static int level_ok(const char *s)
{
    int a, b;
    char tail[4];
    if (sscanf(s, "C%d-C%d%1s", &a, &b, tail) == 2)
        return a >= 0 && a <= 7 && b > a && b <= 7;
    return strcmp(s, "C7-T1") == 0;
}

static int entry_covers(const nm_injury_entry *e, const char *level)
{
    if (e->all_levels)
        return 1;
    for (int k = 0; k < e->nlevels; k++)
        if (strcmp(e->levels[k], level) == 0)
            return 1;
    return 0;
}

// "levels": "all" or an array of level names
static nm_status read_levels(jread *c, const cJSON *o, const char *path, nm_injury_entry *e)
{
    const cJSON *lv = jread_get(o, "levels");
    if (cJSON_IsString(lv) && strcmp(lv->valuestring, "all") == 0) {
        e->all_levels = 1;
        return NM_OK;
    }
    int n = cJSON_GetArraySize(lv);
    if (!cJSON_IsArray(lv) || n < 1 || n > NM_INJURY_MAX_LEVELS)
        return jread_bad(c, path, "'levels' must be \"all\" or an array of 1..%d level names",
                   NM_INJURY_MAX_LEVELS);
    for (int k = 0; k < n; k++) {
        const cJSON *s = cJSON_GetArrayItem(lv, k);
        if (!cJSON_IsString(s) || strlen(s->valuestring) >= sizeof e->levels[0] ||
            !level_ok(s->valuestring))
            return jread_bad(c, path,
                             "'levels'[%d] is not a level such as 'C5-C6', 'C0-C2' or 'C7-T1'", k);
        snprintf(e->levels[k], sizeof e->levels[k], "%s", s->valuestring);
    }
    e->nlevels = n;
    return NM_OK;
}

// refuse an entry that covers a type and level an earlier entry covers
static nm_status check_overlap(jread *c, const nm_injury_limits *lim, const nm_injury_entry *e,
                               const char *path)
{
    for (int i = 0; i < lim->nentries; i++) {
        const nm_injury_entry *o = &lim->entry[i];
        if (o->type != e->type)
            continue;
        if (o->all_levels || e->all_levels)
            return jread_bad(c, path,
                             "type '%s' is already covered at every level by ligaments[%d]",
                       nm_ligament_type_name(e->type), i);
        for (int k = 0; k < e->nlevels; k++)
            if (entry_covers(o, e->levels[k]))
                return jread_bad(c, path,
                                 "type '%s' at level %s is already covered by ligaments[%d]",
                           nm_ligament_type_name(e->type), e->levels[k], i);
    }
    return NM_OK;
}

// one entry; *e is zeroed already (calloc'd: 34 kB, mostly unused alternatives, see read_limit)
static nm_status read_entry(jread *c, const cJSON *o, const char *path, nm_injury_limits *lim,
                            nm_injury_entry *e)
{
    assert(e->nlevels == 0 && !e->all_levels && e->n_sub_alt == 0 && e->n_cat_alt == 0);
    if (!cJSON_IsObject(o))
        return jread_bad(c, path,
                         "expected an object with type, levels, subcatastrophic, catastrophic");
    char ts[16], p[128];
    nm_status st = jread_str(c, o, "type", path, ts, sizeof ts);
    if (st != NM_OK)
        return st;
    int t = nm_ligament_type_from_name(ts);
    if (t < 0)
        return jread_bad(c, path,
                         "'type' is '%s', not a ligament type of the model (ALL PLL LF CL ISL "
                   "LN AF AAOM PAOM AAAM PAAM TL ALAR APICAL TM)", ts);
    e->type = (nm_ligament_type)t;
    if ((st = read_levels(c, o, path, e)) || (st = check_overlap(c, lim, e, path)))
        return st;
    snprintf(p, sizeof p, "%s.subcatastrophic", path);
    if ((st = read_limit(c, jread_get(o, "subcatastrophic"), p, 0, 1, &e->sub)))
        return st;
    snprintf(p, sizeof p, "%s.catastrophic", path);
    if ((st = read_limit(c, jread_get(o, "catastrophic"), p, 0, 1, &e->cat)))
        return st;
    if ((st = read_alternatives(c, o, "subcatastrophic_alternatives", path, e->sub_alt,
                                &e->n_sub_alt)) ||
        (st = read_alternatives(c, o, "catastrophic_alternatives", path, e->cat_alt,
                                &e->n_cat_alt)))
        return st;
    jread_copy(e->default_reason, sizeof e->default_reason, jread_get(o, "default_reason"));
    if ((e->n_sub_alt || e->n_cat_alt) && !e->default_reason[0])
        return jread_bad(c, path,
                         "alternatives are listed but there is no 'default_reason' (say which "
                   "value is the default and why)");
    return NM_OK;
}

// "ligaments": the entries, and every model type at least once
static nm_status read_ligaments(jread *c, const cJSON *root, nm_injury_limits *lim)
{
    const cJSON *arr = jread_get(root, "ligaments");
    int n = cJSON_GetArraySize(arr);
    if (!cJSON_IsArray(arr) || n < 1)
        return jread_bad(c, "ligaments", "expected a non-empty array");
    lim->entry = nm_calloc((size_t)n, sizeof *lim->entry);
    if (!lim->entry)
        return nm_error_set(c->err, NM_ERR_NOMEM, c->name, 0, NULL, "out of memory");
    for (int i = 0; i < n; i++) {
        char path[32];
        snprintf(path, sizeof path, "ligaments[%d]", i);
        nm_status st = read_entry(c, cJSON_GetArrayItem(arr, i), path, lim, &lim->entry[i]);
        if (st != NM_OK)
            return st;
        lim->nentries++;
    }
    for (int t = 0; t < NM_LIG_NTYPES; t++) {
        int seen = 0;
        for (int i = 0; i < lim->nentries; i++)
            seen |= lim->entry[i].type == (nm_ligament_type)t;
        if (!seen)
            return jread_bad(c, "ligaments",
                             "no entry for type '%s': list it, with 'form': 'none' and the reason "
                             "where no limit is published",
                             nm_ligament_type_name((nm_ligament_type)t));
    }
    return NM_OK;
}

/* ---------------------------------------------------------------- physiological, joints */

// "physiological": the rule (only the deck's toe strain) and its source
static nm_status read_physiological(jread *c, const cJSON *root, nm_injury_limits *lim)
{
    const cJSON *o = jread_get(root, "physiological");
    if (!cJSON_IsObject(o))
        return jread_bad(c, "physiological", "missing section (expected the rule and its source)");
    char rule[32];
    nm_status st = jread_str(c, o, "rule", "physiological", rule, sizeof rule);
    if (st == NM_OK && strcmp(rule, "deck_e_toe") != 0)
        return jread_bad(c, "physiological",
                         "'rule' is '%s', expected 'deck_e_toe' (the toe strain of "
                   "each element in the deck)", rule);
    if (st == NM_OK)
        st = jread_str(c, o, "source", "physiological", lim->phys_source, sizeof lim->phys_source);
    return st;
}

// a range-of-motion table: {"form": "none", "reason"} or provenance and "levels"
static nm_status read_rom(jread *c, const cJSON *o, const char *path, nm_injury_rom_table *r)
{
    static const char *const KEYS[NM_ROM_N] = {"flexion", "extension", "lateral_bending",
                                               "axial_rotation"};
    memset(r, 0, sizeof *r);
    if (!cJSON_IsObject(o))
        return jread_bad(c, path,
                         "missing (expected 'levels' with their source, or 'form': 'none')");
    const cJSON *form = jread_get(o, "form");
    if (cJSON_IsString(form)) {
        if (strcmp(form->valuestring, "none") != 0)
            return jread_bad(c, path,
                             "'form' is '%s': a range-of-motion table is 'none' or has 'levels'",
                       form->valuestring);
        jread_copy(r->info.reason, sizeof r->info.reason, jread_get(o, "reason"));
        if (!r->info.reason[0])
            return jread_bad(c, path, "'form' is 'none' but there is no 'reason'");
        return NM_OK;
    }
    jread_copy(r->info.reason, sizeof r->info.reason, jread_get(o, "reason"));
    jread_copy(r->info.note, sizeof r->info.note, jread_get(o, "note"));
    nm_status st = read_provenance(c, o, path, &r->info);
    if (st != NM_OK)
        return st;
    const cJSON *lv = jread_get(o, "levels"), *it;
    if (!cJSON_IsObject(lv) || cJSON_GetArraySize(lv) > NM_INJURY_MAX_LEVELS)
        return jread_bad(c, path, "'levels' must be an object of at most %d levels",
                         NM_INJURY_MAX_LEVELS);
    cJSON_ArrayForEach(it, lv) {
        int k = r->nlevels;
        char p[160];
        snprintf(p, sizeof p, "%s.levels.%s", path, it->string);
        if (strlen(it->string) >= sizeof r->level[0] || !level_ok(it->string))
            return jread_bad(c, p, "not a joint level such as 'C5-C6' or 'C7-T1'");
        snprintf(r->level[k], sizeof r->level[k], "%s", it->string);
        r->nlevels++;
        if (cJSON_IsNull(it))
            continue;
        for (int a = 0; a < NM_ROM_N; a++) {
            double deg = 0.0;
            if ((st = jread_num(c, it, KEYS[a], p, &deg)))
                return st;
            if (!(deg > 0))
                return jread_bad(c, p, "'%s' must be a positive angle in degrees", KEYS[a]);
            r->rad[k][a] = deg * PI / 180.0;
        }
        r->has[k] = 1;
    }
    r->available = 1;
    return NM_OK;
}

static nm_status read_joints(jread *c, const cJSON *root, nm_injury_limits *lim)
{
    const cJSON *o = jread_get(root, "joints");
    nm_injury_joint_limits *j = &lim->joints;
    if (!cJSON_IsObject(o))
        return jread_bad(c, "joints",
                         "missing section (expected compression_N, tension_N, shear_N, "
                   "moment_Nm, rom_physiological_deg, rom_injury_deg)");
    nm_status st;
    if ((st = read_limit(c, jread_get(o, "compression_N"), "joints.compression_N", 1, 1,
                         &j->compression)) ||
        (st = read_limit(c, jread_get(o, "tension_N"), "joints.tension_N", 1, 1, &j->tension)) ||
        (st = read_limit(c, jread_get(o, "shear_N"), "joints.shear_N", 1, 1, &j->shear)) ||
        (st = read_limit(c, jread_get(o, "moment_Nm"), "joints.moment_Nm", 1, 1, &j->moment)))
        return st;
    if (j->moment.d.form != NM_INJ_FORM_NONE)
        return jread_bad(c, "joints.moment_Nm", "only 'form': 'none' is supported (no rule yet for "
                   "which moment a limit applies to)");
    if ((st = read_rom(c, jread_get(o, "rom_physiological_deg"), "joints.rom_physiological_deg",
                       &j->rom_phys)) ||
        (st = read_rom(c, jread_get(o, "rom_injury_deg"), "joints.rom_injury_deg", &j->rom_injury)))
        return st;
    return NM_OK;
}

/* ---------------------------------------------------------------- public */

nm_status nm_injury_limits_parse(const char *json, size_t len, const char *name,
                                 nm_injury_limits *lim, nm_error *err)
{
    memset(lim, 0, sizeof *lim);
    snprintf(lim->path, sizeof lim->path, "%s", name ? name : "");
    jread c = {name ? name : "ligament limits", err};
    const char *at = NULL; /* where the text goes wrong */
    cJSON *root = json_parse(json, len, &at);
    if (!root) {
        long line = nm_text_line(json, len, at);
        return nm_error_set(err, NM_ERR_INPUT, c.name, at ? line : 0, NULL,
                            "not valid JSON (expected the ligament limits, "
                            "injury/ligament_limits.json)");
    }
    nm_status st = NM_OK;
    const cJSON *schema = jread_get(root, "schema");
    if (!cJSON_IsObject(root))
        st = jread_bad(&c, "", "the top level must be an object");
    else if (!cJSON_IsString(schema) || strcmp(schema->valuestring, LIMITS_SCHEMA) != 0)
        st = jread_bad(&c, "schema", "expected \"%s\"", LIMITS_SCHEMA);
    if (st == NM_OK) {
        jread_copy(lim->provenance, sizeof lim->provenance, jread_get(root, "provenance"));
        st = read_physiological(&c, root, lim);
    }
    if (st == NM_OK)
        st = read_ligaments(&c, root, lim);
    if (st == NM_OK)
        st = read_joints(&c, root, lim);
    cJSON_Delete(root);
    if (st != NM_OK)
        nm_injury_limits_free(lim);
    return st;
}

nm_status nm_injury_limits_load(const char *path, nm_injury_limits *lim, nm_error *err)
{
    memset(lim, 0, sizeof *lim);
    char *buf = NULL;
    size_t len = 0;
    nm_status st = nm_read_file(path, LIMITS_MAX_BYTES, &buf, &len, err);
    if (st != NM_OK)
        return st;
    st = nm_injury_limits_parse(buf, len, path, lim, err);
    free(buf);
    return st;
}

void nm_injury_limits_free(nm_injury_limits *lim)
{
    free(lim->entry);
    memset(lim, 0, sizeof *lim);
}
