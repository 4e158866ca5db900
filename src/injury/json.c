/* The injury assessment as the report's "ligaments", "joints" and "neck" sections (cJSON).
 *
 * Units as engineers read them: strain in % (peak_strain also as a fraction, as the report had
 * it), angles in deg, forces in N, times in s. A value that does not exist is null, never 0: a
 * probability without a published limit is null, and the limit says "no published limit" with
 * the file's reason. */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "core/json.h"
#include "neckmon/injury.h"

#define PI 3.14159265358979323846

static const char *const LEVEL_KEYS[NM_INJ_NLEVELS] = {"physiological", "subcatastrophic",
                                                       "catastrophic"};
static const char *const ROM_KEYS[NM_ROM_N] = {"flexion", "extension", "lateral_bending",
                                               "axial_rotation"};

static const char *form_name(nm_injury_form f)
{
    switch (f) {
    case NM_INJ_FORM_NORMAL_TRUNC: return "normal_truncated_at_zero";
    case NM_INJ_FORM_NORMAL: return "normal";
    case NM_INJ_FORM_LOGNORMAL: return "lognormal";
    case NM_INJ_FORM_UNIFORM: return "uniform";
    case NM_INJ_FORM_NONE: break;
    }
    return "none";
}

// the report's unit of a quantity and the factor from SI
static const char *unit_of(nm_injury_quantity q, double *scale)
{
    *scale = q == NM_INJ_STRAIN ? 100.0 : q == NM_INJ_ELONGATION ? 1e3 : 1.0;
    return q == NM_INJ_STRAIN ? "%" : q == NM_INJ_ELONGATION ? "mm" : "N";
}

// one limit: the distribution as it applies, with its provenance; or "no published limit"
static cJSON *limit_json(const nm_injury_dist *d, const nm_injury_limit *src, double l0)
{
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "form", form_name(d->form));
    if (d->form == NM_INJ_FORM_NONE) {
        cJSON_AddStringToObject(o, "limit", "no published limit");
        cJSON_AddStringToObject(o, "reason", src ? src->reason
                                : "the limits file has no entry for this type and level");
        return o;
    }
    double s;
    cJSON_AddStringToObject(o, "quantity", d->quantity == NM_INJ_FORCE ? "force" : "strain");
    cJSON_AddStringToObject(o, "unit", unit_of(d->quantity, &s));
    json_add_num(o, "threshold", s * nm_injury_dist_threshold(d));
    if (d->form == NM_INJ_FORM_LOGNORMAL) {
        json_add_num(o, "median", s * exp(d->mu_ln));
        json_add_num(o, "sigma_ln", d->sigma_ln);
    } else if (d->form == NM_INJ_FORM_UNIFORM) {
        json_add_num(o, "lo", s * d->lo);
        json_add_num(o, "hi", s * d->hi);
    } else {
        json_add_num(o, "mean", s * d->mean);
        json_add_num(o, "sd", s * d->sd);
    }
    if (src && src->d.quantity == NM_INJ_ELONGATION && l0 > 0)
        json_add_num(o, "from_elongation_over_l0_mm", l0 * 1e3);
    cJSON_AddStringToObject(o, "cite", src ? src->cite : "");
    cJSON_AddStringToObject(o, "status", src ? src->status : "");
    cJSON_AddBoolToObject(o, "verified", src && src->verified);
    cJSON_AddBoolToObject(o, "estimated", src && src->estimated);
    if (src && src->estimated)
        cJSON_AddStringToObject(o, "reason", src->reason);
    return o;
}

/* ================================================================ ligaments */

// "sub-catastrophic: <cite>; catastrophic: <cite>", or "no published limit"
static void limit_source(const nm_injury_lig_limit *lm, char *buf, size_t n)
{
    int has_sub = lm->sub.form != NM_INJ_FORM_NONE, has_cat = lm->cat.form != NM_INJ_FORM_NONE;
    if (!has_sub && !has_cat) {
        snprintf(buf, n, "no published limit");
        return;
    }
    snprintf(buf, n, "sub-catastrophic: %s; catastrophic: %s",
             has_sub ? lm->sub_src->cite : "no published limit",
             has_cat ? lm->cat_src->cite : "no published limit");
}

// {"physiological": {"threshold", "unit", "time_s", "from"}, ...}
static cJSON *crossings_json(const nm_injury_lig_result *r)
{
    cJSON *o = cJSON_CreateObject();
    const nm_injury_dist *d[NM_INJ_NLEVELS] = {NULL, &r->limit.sub, &r->limit.cat};
    for (int k = 0; k < NM_INJ_NLEVELS; k++) {
        cJSON *x = cJSON_AddObjectToObject(o, LEVEL_KEYS[k]);
        double s = 100.0, thr = k == 0 ? r->limit.e_phys : nm_injury_dist_threshold(d[k]);
        const char *unit = k == 0 ? "%" : unit_of(d[k]->quantity, &s);
        json_add_num(x, "threshold", s * thr);
        cJSON_AddStringToObject(x, "unit", unit);
        json_add_num(x, "time_s", r->t_cross[k]);
        if (isfinite(r->t_cross[k]))
            cJSON_AddStringToObject(x, "from", r->t_cross_root[k] ? "root" : "samples");
        else
            cJSON_AddNullToObject(x, "from");
    }
    return o;
}

static cJSON *ligament_json(const nm_ligament *l, const nm_injury_lig_result *r)
{
    cJSON *o = cJSON_CreateObject();
    char side[2] = {l->side, 0}, src[256];
    cJSON_AddStringToObject(o, "name", l->name);
    cJSON_AddStringToObject(o, "type", nm_ligament_type_name(l->type));
    cJSON_AddStringToObject(o, "level", l->level);
    cJSON_AddStringToObject(o, "side", side);
    json_add_num(o, "peak_strain", r->peak_strain);
    json_add_num(o, "peak_strain_pct", 100.0 * r->peak_strain);
    json_add_num(o, "time_s", r->time_s);
    json_add_num(o, "strain_rate_per_s", r->strain_rate_per_s);
    json_add_num(o, "strain_rate_max_per_s", r->strain_rate_max_per_s);
    json_add_num(o, "peak_force_N", r->peak_force_N);
    json_add_num(o, "peak_force_time_s", r->force_time_s);
    json_add_num(o, "p_subcatastrophic", r->p_sub);
    json_add_num(o, "p_catastrophic", r->p_cat);
    cJSON_AddStringToObject(o, "verdict", nm_injury_verdict_name(r->verdict));
    limit_source(&r->limit, src, sizeof src);
    cJSON_AddStringToObject(o, "limit_source", src);
    json_add_num(o, "physiological_strain_pct", 100.0 * r->limit.e_phys);
    cJSON *lim = cJSON_AddObjectToObject(o, "limits");
    cJSON_AddItemToObject(lim, "subcatastrophic", limit_json(&r->limit.sub, r->limit.sub_src, l->l0));
    cJSON_AddItemToObject(lim, "catastrophic", limit_json(&r->limit.cat, r->limit.cat_src, l->l0));
    cJSON_AddItemToObject(o, "first_crossing", crossings_json(r));
    cJSON_AddBoolToObject(o, "past_model_failure_strain", r->past_deck_e_fail);
    return o;
}

cJSON *nm_injury_ligaments_json(const nm_model *m, const nm_injury_result *r)
{
    cJSON *arr = cJSON_CreateArray();
    for (int i = 0; arr && i < r->nlig && i < m->nlig; i++)
        cJSON_AddItemToArray(arr, ligament_json(&m->lig[i], &r->lig[i]));
    return arr;
}

/* ================================================================ joints */

// {"peak_N", "time_s", "p_injury", "limit"}
static cJSON *load_json(double peak, double t, double p, const nm_injury_limit *l)
{
    cJSON *o = cJSON_CreateObject();
    json_add_num(o, "peak_N", peak);
    json_add_num(o, "time_s", t);
    json_add_num(o, "p_injury", p);
    cJSON_AddItemToObject(o, "limit", limit_json(&l->d, l, 0));
    return o;
}

static cJSON *rotation_json(const nm_injury_joint_result *r, const nm_injury_joint_limits *jl)
{
    cJSON *o = cJSON_CreateObject();
    for (int a = 0; a < NM_ROM_N; a++) {
        cJSON *x = cJSON_AddObjectToObject(o, ROM_KEYS[a]);
        json_add_num(x, "peak_deg", r->peak_rot[a] * 180.0 / PI);
        json_add_num(x, "time_s", r->t_rot_s[a]);
        json_add_num(x, "physiological_deg", r->rot_phys[a] * 180.0 / PI);
        json_add_num(x, "injury_deg", r->rot_injury[a] * 180.0 / PI);
        if (isnan(r->rot_phys[a]))
            cJSON_AddNullToObject(x, "beyond_physiological");
        else
            cJSON_AddBoolToObject(x, "beyond_physiological", r->peak_rot[a] >= r->rot_phys[a]);
    }
    cJSON *src = cJSON_AddObjectToObject(o, "limits");
    cJSON_AddStringToObject(src, "physiological", jl->rom_phys.available ? jl->rom_phys.info.cite
                            : "no published limit");
    cJSON_AddStringToObject(src, "injury", jl->rom_injury.available ? jl->rom_injury.info.cite
                            : "no published limit");
    if (!jl->rom_injury.available)
        cJSON_AddStringToObject(src, "injury_reason", jl->rom_injury.info.reason);
    return o;
}

static cJSON *joint_json(const nm_joint *jt, const nm_injury_joint_result *r,
                         const nm_injury_joint_limits *jl)
{
    static const char *const AXES[3] = {"x", "y", "z"};
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "name", jt->name);
    cJSON_AddStringToObject(o, "verdict", nm_injury_joint_verdict_name(r->verdict));
    cJSON_AddItemToObject(o, "compression", load_json(r->peak_compression_N, r->t_compression_s,
                                                       r->p_compression, &jl->compression));
    cJSON_AddItemToObject(o, "tension", load_json(r->peak_tension_N, r->t_tension_s, r->p_tension,
                                                   &jl->tension));
    cJSON_AddItemToObject(o, "shear", load_json(r->peak_shear_N, r->t_shear_s, r->p_shear,
                                                 &jl->shear));
    cJSON *mo = cJSON_AddObjectToObject(o, "moment");
    for (int a = 0; a < 3; a++) {
        cJSON *x = cJSON_AddObjectToObject(mo, AXES[a]);
        json_add_num(x, "peak_abs_Nm", r->peak_moment_Nm[a]);
        json_add_num(x, "time_s", r->t_moment_s[a]);
    }
    cJSON_AddItemToObject(mo, "limit", limit_json(&jl->moment.d, &jl->moment, 0));
    cJSON_AddItemToObject(o, "rotation", rotation_json(r, jl));
    return o;
}

cJSON *nm_injury_joints_json(const nm_model *m, const nm_injury_result *r)
{
    cJSON *arr = cJSON_CreateArray();
    for (int j = 0; arr && j < NM_NJOINT; j++)
        cJSON_AddItemToArray(arr, joint_json(&m->joint[j], &r->joint[j], &r->lim->joints));
    return arr;
}

/* ================================================================ neck */

// a ligament's name, or null
static void add_lig(cJSON *o, const char *key, const nm_model *m, int i)
{
    if (i >= 0 && i < m->nlig)
        cJSON_AddStringToObject(o, key, m->lig[i].name);
    else
        cJSON_AddNullToObject(o, key);
}

static void add_counts(cJSON *o, const int n_at[NM_VERDICT_N])
{
    cJSON *c = cJSON_AddObjectToObject(o, "n_by_verdict");
    for (int v = 0; v < NM_VERDICT_N; v++)
        cJSON_AddNumberToObject(c, nm_injury_verdict_name((nm_injury_verdict)v), n_at[v]);
}

// the aggregate of a group: worst verdict, highest probabilities and their ligaments, counts
static void add_group(cJSON *o, const nm_model *m, const nm_injury_group *g)
{
    cJSON_AddNumberToObject(o, "n", g->n);
    cJSON_AddStringToObject(o, "worst_verdict", nm_injury_verdict_name(g->worst));
    add_lig(o, "worst_ligament", m, g->worst_lig);
    json_add_num(o, "p_subcatastrophic_max", g->p_sub_max);
    add_lig(o, "p_subcatastrophic_ligament", m, g->p_sub_lig);
    json_add_num(o, "p_catastrophic_max", g->p_cat_max);
    add_lig(o, "p_catastrophic_ligament", m, g->p_cat_lig);
    add_counts(o, g->n_at);
    cJSON_AddNumberToObject(o, "n_no_published_limit", g->n_no_limit);
}

static cJSON *group_json(const nm_model *m, const nm_injury_group *g)
{
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "name", g->name);
    add_group(o, m, g);
    return o;
}

cJSON *nm_injury_neck_json(const nm_model *m, const nm_injury_result *r)
{
    cJSON *o = cJSON_CreateObject();
    const nm_injury_group *g = &r->neck;
    cJSON *me = cJSON_AddObjectToObject(o, "measure");
    cJSON_AddStringToObject(me, "name", "p_catastrophic_max");
    json_add_num(me, "value", g->p_cat_max);
    add_lig(me, "ligament", m, g->p_cat_lig);
    cJSON_AddNumberToObject(me, "n_past_subcatastrophic", r->n_past_sub);
    cJSON_AddStringToObject(me, "definition",
        "the largest probability of catastrophic failure over the ligaments with a published "
        "limit (a lower bound of the probability that any ligament ruptured, with no "
        "independence assumed), beside the count of ligaments at or past sub-catastrophic");
    add_group(o, m, g);
    cJSON_AddNumberToObject(o, "n_past_subcatastrophic", r->n_past_sub);
    cJSON *none = cJSON_AddArrayToObject(o, "types_without_published_limit");
    for (int t = 0; t < NM_LIG_NTYPES; t++)
        if (r->type[t].n > 0 && r->type[t].n_no_limit == r->type[t].n)
            cJSON_AddItemToArray(none, cJSON_CreateString(r->type[t].name));
    cJSON_AddStringToObject(o, "joints_worst_verdict", nm_injury_joint_verdict_name(r->joint_worst));
    cJSON_AddNumberToObject(o, "crossing_times_from_simulation", r->n_root_times);
    cJSON_AddStringToObject(o, "limits_file", r->lim ? r->lim->path : "");
    cJSON *lv = cJSON_AddArrayToObject(o, "by_level");
    for (int i = 0; i < r->nlevels; i++)
        cJSON_AddItemToArray(lv, group_json(m, &r->level[i]));
    cJSON *ty = cJSON_AddArrayToObject(o, "by_type");
    for (int t = 0; t < NM_LIG_NTYPES; t++)
        if (r->type[t].n > 0)
            cJSON_AddItemToArray(ty, group_json(m, &r->type[t]));
    return o;
}

nm_status nm_injury_json_add(cJSON *report, const nm_model *m, const nm_injury_result *r,
                             nm_error *err)
{
    if (!report || !r->lim)
        return nm_error_set(err, NM_ERR_USAGE, NULL, 0, "injury", "no report object or no result");
    static const char *const KEYS[3] = {"ligaments", "joints", "neck"};
    cJSON *sec[3] = {nm_injury_ligaments_json(m, r), nm_injury_joints_json(m, r),
                     nm_injury_neck_json(m, r)};
    nm_status st = NM_OK;
    for (int k = 0; k < 3; k++) {
        if (!sec[k]) {
            st = nm_error_set(err, NM_ERR_NOMEM, NULL, 0, NULL, "out of memory");
            continue;
        }
        cJSON_DeleteItemFromObjectCaseSensitive(report, KEYS[k]);
        cJSON_AddItemToObject(report, KEYS[k], sec[k]);
    }
    return st;
}
