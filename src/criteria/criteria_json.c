/* The criteria result as JSON (for `neckmon criteria --json` and report.json).
 *
 * Keys: nij.{max,mode,time_s,limit,status,modes.{NTE,NTF,NCE,NCF}.{max,time_s}},
 * neck_tension_max_N, neck_compression_max_N (with _time_s, _limit_N, _status), nkm.max,
 * nic.max, risk.nij_ais{2,3,4,5}plus, ratings, dummy, loads, channels, notes. A value that was
 * not computed is null, with a "status" that says why; never a zero. */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "core/json.h"
#include "neckmon/criteria.h"

// a table number with its provenance
static void add_sourced(cJSON *o, const char *key, const nm_sourced *s)
{
    cJSON *x = cJSON_AddObjectToObject(o, key);
    json_add_num(x, "value", s->value);
    cJSON_AddBoolToObject(x, "verified", s->verified);
    cJSON_AddStringToObject(x, "status", s->status);
    cJSON_AddStringToObject(x, "source", s->source);
}

// "pass" / "fail" against a regulatory limit, or why not computed
static const char *verdict(const nm_crit_value *v, double limit, char *buf, size_t n)
{
    if (!v->computed)
        return v->note;
    if (!isfinite(limit))
        return "no limit";
    snprintf(buf, n, "%s", v->value <= limit ? "pass" : "fail");
    return buf;
}

// "below" / "above" a threshold that is proposed or recalled rather than regulatory
static const char *against(const nm_crit_value *v, double limit, char *buf, size_t n)
{
    if (!v->computed)
        return v->note;
    snprintf(buf, n, "%s", v->value <= limit ? "below threshold" : "above threshold");
    return buf;
}

// {"NTE": {"max", "time_s"}, ...} (or the Nkm modes)
static void add_modes(cJSON *o, const nm_mode_result *m, const char *const names[4])
{
    cJSON *modes = cJSON_AddObjectToObject(o, "modes");
    for (int k = 0; k < 4; k++) {
        cJSON *x = cJSON_AddObjectToObject(modes, names[k]);
        json_add_num(x, "max", m->modes[k].computed ? m->modes[k].value : NAN);
        json_add_num(x, "time_s", m->modes[k].time_s);
    }
}

// the "nij" object
static void add_nij(cJSON *root, const nm_criteria_result *r, const nm_criteria_tables *tab)
{
    static const char *const N[4] = {"NTE", "NTF", "NCE", "NCF"};
    cJSON *o = cJSON_AddObjectToObject(root, "nij");
    const nm_crit_value *v = &r->nij.max;
    char buf[16];
    json_add_num(o, "max", v->computed ? v->value : NAN);
    if (v->computed) {
        cJSON_AddStringToObject(o, "mode", nm_nij_mode_name((nm_nij_mode)r->nij.mode));
        cJSON_AddStringToObject(o, "mode_words", nm_nij_mode_words((nm_nij_mode)r->nij.mode));
    } else {
        cJSON_AddNullToObject(o, "mode");
    }
    json_add_num(o, "time_s", v->time_s);
    json_add_num(o, "limit", tab->nij_limit.value);
    cJSON_AddStringToObject(o, "status", verdict(v, tab->nij_limit.value, buf, sizeof buf));
    add_modes(o, &r->nij, N);
    cJSON_AddNumberToObject(o, "cfc", tab->nij_cfc.value);
}

// neck_<key>_max_N, _time_s, _limit_N, _status
static void add_peak(cJSON *root, const char *key, const char *unit, const nm_crit_value *v,
                     double limit)
{
    char k[80], buf[16];
    snprintf(k, sizeof k, "%s_max_%s", key, unit);
    json_add_num(root, k, v->computed ? v->value : NAN);
    snprintf(k, sizeof k, "%s_time_s", key);
    json_add_num(root, k, v->time_s);
    snprintf(k, sizeof k, "%s_limit_%s", key, unit);
    json_add_num(root, k, limit);
    snprintf(k, sizeof k, "%s_status", key);
    cJSON_AddStringToObject(root, k, verdict(v, limit, buf, sizeof buf));
}

// the intercept set used, every number with its source
static void add_dummy(cJSON *root, const nm_criteria_result *r)
{
    cJSON *o = cJSON_AddObjectToObject(root, "dummy");
    const nm_nij_dummy *d = &r->dummy;
    cJSON_AddStringToObject(o, "id", d->id);
    cJSON_AddStringToObject(o, "code", d->code);
    cJSON_AddStringToObject(o, "name", d->name);
    cJSON_AddStringToObject(o, "position", d->position);
    cJSON_AddStringToObject(o, "regulation", d->regulation);
    cJSON_AddStringToObject(o, "basis", r->dummy_basis);
    if (!d->id[0])
        return;
    add_sourced(o, "tension_N", &d->tension_N);
    add_sourced(o, "compression_N", &d->compression_N);
    add_sourced(o, "flexion_Nm", &d->flexion_Nm);
    add_sourced(o, "extension_Nm", &d->extension_Nm);
    add_sourced(o, "condyle_offset_m", &d->condyle_offset_m);
    add_sourced(o, "peak_tension_N", &d->peak_tension_N);
    add_sourced(o, "peak_compression_N", &d->peak_compression_N);
}

// where the upper-neck loads came from (load cell or inverse dynamics, head used)
static void add_loads(cJSON *root, const nm_criteria_result *r)
{
    cJSON *o = cJSON_AddObjectToObject(root, "loads");
    cJSON_AddStringToObject(o, "source", r->loads_from_head ? "inverse dynamics of the head" : "upper-neck load cell");
    cJSON_AddStringToObject(o, "moment", r->loads_from_head ? "at the occipital condyle"
                                                            : "load cell, corrected to the condyle: My - D Fx");
    if (!r->loads_from_head)
        return;
    cJSON *h = cJSON_AddObjectToObject(o, "head");
    cJSON_AddStringToObject(h, "id", r->head.id);
    cJSON_AddStringToObject(h, "description", r->head.description);
    cJSON_AddNumberToObject(h, "mass_kg", r->head.mass_kg);
    cJSON_AddItemToObject(h, "inertia_kg_m2", cJSON_CreateDoubleArray(r->head.inertia_kg_m2, 3));
    cJSON_AddItemToObject(h, "cg_from_oc_m", cJSON_CreateDoubleArray(r->head.cg_from_oc_m, 3));
    cJSON_AddBoolToObject(h, "verified", r->head.verified);
    cJSON_AddStringToObject(h, "source", r->head.source);
    cJSON_AddStringToObject(o, "basis", r->head_basis);
}

// a value, or null when not computed
static void add_value(cJSON *o, const char *key, const nm_crit_value *v)
{
    json_add_num(o, key, v->computed ? v->value : NAN);
}

cJSON *nm_criteria_json(const nm_criteria_result *r, const nm_criteria_tables *tab)
{
    static const char *const K[4] = {"Nfa", "Nfp", "Nea", "Nep"};
    static const char *const RISK[NM_RISK_NLEVELS] = {"nij_ais2plus", "nij_ais3plus", "nij_ais4plus",
                                                      "nij_ais5plus"};
    cJSON *root = cJSON_CreateObject();
    if (!root)
        return NULL;
    char buf[24];
    cJSON_AddStringToObject(root, "tables", tab->path);
    add_dummy(root, r);
    add_loads(root, r);
    add_nij(root, r, tab);

    add_peak(root, "neck_tension", "N", &r->tension, r->dummy.peak_tension_N.value);
    add_peak(root, "neck_compression", "N", &r->compression, r->dummy.peak_compression_N.value);
    add_value(root, "neck_shear_max_N", &r->shear);
    add_value(root, "neck_flexion_moment_max_Nm", &r->flexion_moment);
    add_value(root, "neck_extension_moment_max_Nm", &r->extension_moment);
    add_value(root, "neck_tension_cfc1000_max_N", &r->tension_cfc1000);
    add_value(root, "neck_shear_cfc1000_max_N", &r->shear_cfc1000);

    cJSON *nkm = cJSON_AddObjectToObject(root, "nkm");
    add_value(nkm, "max", &r->nkm.max);
    if (r->nkm.max.computed)
        cJSON_AddStringToObject(nkm, "mode", nm_nkm_mode_name((nm_nkm_mode)r->nkm.mode));
    else
        cJSON_AddNullToObject(nkm, "mode");
    json_add_num(nkm, "time_s", r->nkm.max.time_s);
    json_add_num(nkm, "limit", tab->nkm_limit.value);
    cJSON_AddStringToObject(nkm, "status", against(&r->nkm.max, tab->nkm_limit.value, buf, sizeof buf));
    add_modes(nkm, &r->nkm, K);

    cJSON *nic = cJSON_AddObjectToObject(root, "nic");
    add_value(nic, "max", &r->nic);
    json_add_num(nic, "time_s", r->nic.time_s);
    json_add_num(nic, "tolerance_m2_s2", tab->nic_tolerance_m2_s2.value);
    cJSON *win = cJSON_AddArrayToObject(nic, "window_s");
    for (int i = 0; i < 2; i++)
        cJSON_AddItemToArray(win, isfinite(r->nic_window_s[i]) ? cJSON_CreateNumber(r->nic_window_s[i])
                                                               : cJSON_CreateNull());
    cJSON_AddStringToObject(nic, "status", against(&r->nic, tab->nic_tolerance_m2_s2.value, buf, sizeof buf));

    cJSON *risk = cJSON_AddObjectToObject(root, "risk");
    for (int k = 0; k < NM_RISK_NLEVELS; k++)
        json_add_num(risk, RISK[k], r->risk[k]);
    json_add_num(risk, "at_nij", r->nij.max.computed ? r->nij.max.value : NAN);
    if (!r->nij.max.computed)
        cJSON_AddStringToObject(risk, "status", r->nij.max.note);

    cJSON *rat = cJSON_AddArrayToObject(root, "ratings");
    for (size_t i = 0; i < r->n_ratings; i++) {
        const nm_rating_result *x = &r->ratings[i];
        cJSON *o = cJSON_CreateObject();
        cJSON_AddStringToObject(o, "scheme", x->limit->scheme);
        cJSON_AddStringToObject(o, "quantity", x->limit->quantity);
        cJSON_AddNumberToObject(o, "value", x->value);
        cJSON_AddStringToObject(o, "band", x->limit->band[x->band]);
        cJSON_AddItemToObject(o, "upper_bounds", cJSON_CreateDoubleArray(x->limit->upper, x->limit->n_bounds));
        cJSON_AddBoolToObject(o, "verified", x->limit->verified);
        cJSON_AddStringToObject(o, "source", x->limit->source);
        cJSON_AddItemToArray(rat, o);
    }

    cJSON *ch = cJSON_AddArrayToObject(root, "channels");
    for (size_t i = 0; i < r->n_channels; i++) {
        const nm_crit_channel *c = &r->channels[i];
        cJSON *o = cJSON_CreateObject();
        cJSON_AddStringToObject(o, "role", c->role);
        cJSON_AddStringToObject(o, "name", c->name);
        cJSON_AddStringToObject(o, "use", c->use);
        cJSON_AddNumberToObject(o, "cfc_in", c->cfc_in);
        cJSON_AddNumberToObject(o, "cfc", c->cfc);
        cJSON_AddBoolToObject(o, "filtered", c->filtered);
        cJSON_AddItemToArray(ch, o);
    }
    cJSON *notes = cJSON_AddArrayToObject(root, "notes");
    for (size_t i = 0; i < r->n_notes; i++)
        cJSON_AddItemToArray(notes, cJSON_CreateString(r->notes[i]));
    return root;
}
