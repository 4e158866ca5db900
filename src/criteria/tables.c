/* The criteria tables (injury/nij.json): read with cJSON and checked on the way in.
 *
 * Every number must carry "source", "verified" and "status"; a table that lacks one, or whose
 * intercepts are not positive, is refused with the JSON path of the offending item. */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "core/json.h"
#include "neckmon/criteria.h"
#include "neckmon/io.h"

// {"value": x | null, "verified": bool, "status": "...", "source": "..."}
static nm_status get_sourced(jread *c, const cJSON *o, const char *key, const char *parent,
                             nm_sourced *out)
{
    char path[160];
    snprintf(path, sizeof path, "%s.%s", parent, key);
    const cJSON *it = jread_get(o, key);
    if (!cJSON_IsObject(it))
        return jread_bad(c, path,
                         "missing (expected an object with value, verified, status and source)");
    const cJSON *v = jread_get(it, "value");
    if (cJSON_IsNumber(v))
        out->value = v->valuedouble;
    else if (cJSON_IsNull(v))
        out->value = NAN;
    else
        return jread_bad(c, path, "'value' is missing or not a number");
    nm_status st = jread_bool(c, it, "verified", path, &out->verified);
    if (st == NM_OK)
        st = jread_str(c, it, "source", path, out->source, sizeof out->source);
    if (st == NM_OK)
        st = jread_str(c, it, "status", path, out->status, sizeof out->status);
    if (st == NM_OK && out->verified && strcmp(out->status, "verified") != 0)
        return jread_bad(c, path, "'verified' is true but 'status' is '%s'", out->status);
    return st;
}

// refuse a non-positive intercept
static nm_status positive(jread *c, const nm_sourced *s, const char *path)
{
    if (!(s->value > 0) || !isfinite(s->value))
        return jread_bad(c, path, "expected a positive number");
    return NM_OK;
}

/* ---------------------------------------------------------------- sections */

static nm_status read_dummy(jread *c, const cJSON *o, const char *path, nm_nij_dummy *d)
{
    memset(d, 0, sizeof *d);
    nm_status st = jread_str(c, o, "id", path, d->id, sizeof d->id);
    if (st == NM_OK)
        st = jread_str(c, o, "code", path, d->code, sizeof d->code);
    if (st == NM_OK)
        st = jread_str(c, o, "name", path, d->name, sizeof d->name);
    if (st != NM_OK)
        return st;
    jread_copy(d->position, sizeof d->position, jread_get(o, "position"));
    jread_copy(d->regulation, sizeof d->regulation, jread_get(o, "regulation"));
    d->code_default = cJSON_IsTrue(jread_get(o, "code_default"));
    const cJSON *al = jread_get(o, "aliases"), *a;
    int k = 0;
    cJSON_ArrayForEach(a, al) {
        if (k < 4 && cJSON_IsString(a))
            jread_copy(d->aliases[k++], sizeof d->aliases[0], a);
    }
    struct { const char *key; nm_sourced *dst; int must_be_positive; } F[] = {
        {"tension_N", &d->tension_N, 1}, {"compression_N", &d->compression_N, 1},
        {"flexion_Nm", &d->flexion_Nm, 1}, {"extension_Nm", &d->extension_Nm, 1},
        {"condyle_offset_m", &d->condyle_offset_m, 0},
        {"peak_tension_N", &d->peak_tension_N, 0}, {"peak_compression_N", &d->peak_compression_N, 0},
    };
    for (size_t i = 0; i < sizeof F / sizeof F[0]; i++) {
        char p[160];
        snprintf(p, sizeof p, "%s.%s", path, F[i].key);
        st = get_sourced(c, o, F[i].key, path, F[i].dst);
        if (st == NM_OK && F[i].must_be_positive)
            st = positive(c, F[i].dst, p);
        if (st != NM_OK)
            return st;
    }
    if (!isfinite(d->condyle_offset_m.value) || d->condyle_offset_m.value < 0) {
        char p[160];
        snprintf(p, sizeof p, "%s.condyle_offset_m", path);
        return jread_bad(c, p, "expected a number >= 0 (metres)");
    }
    return NM_OK;
}

// "nij": limit, class and the intercept sets
static nm_status read_nij(jread *c, const cJSON *root, nm_criteria_tables *t)
{
    const cJSON *nij = jread_get(root, "nij");
    if (!cJSON_IsObject(nij))
        return jread_bad(c, "nij", "missing section");
    nm_status st = get_sourced(c, nij, "limit", "nij", &t->nij_limit);
    if (st == NM_OK)
        st = get_sourced(c, nij, "cfc", "nij", &t->nij_cfc);
    if (st != NM_OK)
        return st;
    const cJSON *arr = jread_get(nij, "dummies");
    int n = cJSON_GetArraySize(arr);
    if (!cJSON_IsArray(arr) || n < 1)
        return jread_bad(c, "nij.dummies", "expected a non-empty array");
    t->dummies = nm_calloc((size_t)n, sizeof *t->dummies);
    if (!t->dummies)
        return nm_error_set(c->err, NM_ERR_NOMEM, c->name, 0, NULL, "out of memory");
    for (int i = 0; i < n; i++) {
        char path[64];
        snprintf(path, sizeof path, "nij.dummies[%d]", i);
        st = read_dummy(c, cJSON_GetArrayItem(arr, i), path, &t->dummies[i]);
        if (st != NM_OK)
            return st;
        t->n_dummies++;
    }
    return NM_OK;
}

// "risk_curves": the four Eppinger levels, all required
static nm_status read_risk(jread *c, const cJSON *root, nm_criteria_tables *t)
{
    static const char *LEVELS[NM_RISK_NLEVELS] = {"AIS2+", "AIS3+", "AIS4+", "AIS5+"};
    const cJSON *arr = jread_get(
        jread_get(root, "risk_curves"), "curves");
    for (int k = 0; k < NM_RISK_NLEVELS; k++) {
        const cJSON *it, *found = NULL;
        cJSON_ArrayForEach(it, arr) {
            const cJSON *lv = jread_get(it, "level");
            if (cJSON_IsString(lv) && strcmp(lv->valuestring, LEVELS[k]) == 0)
                found = it;
        }
        char path[64];
        snprintf(path, sizeof path, "risk_curves.curves[%s]", LEVELS[k]);
        if (!found)
            return jread_bad(c, path, "missing the %s curve", LEVELS[k]);
        snprintf(t->risk[k].level, sizeof t->risk[k].level, "%s", LEVELS[k]);
        nm_status st = get_sourced(c, found, "a", path, &t->risk[k].a);
        if (st == NM_OK)
            st = get_sourced(c, found, "b", path, &t->risk[k].b);
        if (st != NM_OK)
            return st;
    }
    return NM_OK;
}

// "nkm" intercepts and "nic" class and tolerance
static nm_status read_nkm_nic(jread *c, const cJSON *root, nm_criteria_tables *t)
{
    const cJSON *nkm = jread_get(root, "nkm");
    const cJSON *nic = jread_get(root, "nic");
    nm_status st = get_sourced(c, nkm, "shear_N", "nkm", &t->nkm_shear_N);
    if (st == NM_OK)
        st = positive(c, &t->nkm_shear_N, "nkm.shear_N");
    if (st == NM_OK)
        st = get_sourced(c, nkm, "flexion_Nm", "nkm", &t->nkm_flexion_Nm);
    if (st == NM_OK)
        st = positive(c, &t->nkm_flexion_Nm, "nkm.flexion_Nm");
    if (st == NM_OK)
        st = get_sourced(c, nkm, "extension_Nm", "nkm", &t->nkm_extension_Nm);
    if (st == NM_OK)
        st = positive(c, &t->nkm_extension_Nm, "nkm.extension_Nm");
    if (st == NM_OK)
        st = get_sourced(c, nkm, "limit", "nkm", &t->nkm_limit);
    if (st == NM_OK)
        st = get_sourced(c, nic, "cfc", "nic", &t->nic_cfc);
    if (st == NM_OK)
        st = positive(c, &t->nic_cfc, "nic.cfc");
    if (st == NM_OK)
        st = get_sourced(c, nic, "tolerance_m2_s2", "nic", &t->nic_tolerance_m2_s2);
    return st;
}

// one rating scheme entry: bands and increasing upper bounds
static nm_status read_rating(jread *c, const cJSON *o, const char *path, nm_rating_limit *r)
{
    nm_status st = jread_str(c, o, "scheme", path, r->scheme, sizeof r->scheme);
    if (st == NM_OK)
        st = jread_str(c, o, "dummy", path, r->dummy_code, sizeof r->dummy_code);
    if (st == NM_OK)
        st = jread_str(c, o, "quantity", path, r->quantity, sizeof r->quantity);
    if (st == NM_OK)
        st = jread_str(c, o, "source", path, r->source, sizeof r->source);
    if (st == NM_OK)
        st = jread_str(c, o, "status", path, r->status, sizeof r->status);
    if (st != NM_OK)
        return st;
    const cJSON *ver = jread_get(o, "verified");
    if (!cJSON_IsBool(ver))
        return jread_bad(c, path, "'verified' is missing (expected true or false)");
    r->verified = cJSON_IsTrue(ver);
    const cJSON *bands = jread_get(o, "bands");
    const cJSON *ub = jread_get(o, "upper_bounds");
    int nb = cJSON_GetArraySize(bands), nu = cJSON_GetArraySize(ub);
    if (!cJSON_IsArray(bands) || !cJSON_IsArray(ub) || nu < 1 || nb != nu + 1 ||
        nb > NM_RATING_MAXBANDS)
        return jread_bad(c, path, "expected 'upper_bounds' (1..4 numbers) and one more 'bands' "
                                  "name than bounds");
    r->n_bounds = nu;
    for (int i = 0; i < nb; i++)
        jread_copy(r->band[i], sizeof r->band[i], cJSON_GetArrayItem(bands, i));
    for (int i = 0; i < nu; i++) {
        const cJSON *v = cJSON_GetArrayItem(ub, i);
        if (!cJSON_IsNumber(v) || (i > 0 && v->valuedouble < r->upper[i - 1]))
            return jread_bad(c, path, "'upper_bounds' must be increasing numbers");
        r->upper[i] = v->valuedouble;
    }
    return NM_OK;
}

// "ratings" (optional)
static nm_status read_ratings(jread *c, const cJSON *root, nm_criteria_tables *t)
{
    const cJSON *arr = jread_get(root, "ratings");
    int n = cJSON_GetArraySize(arr);
    if (n == 0)
        return NM_OK;
    t->ratings = nm_calloc((size_t)n, sizeof *t->ratings);
    if (!t->ratings)
        return nm_error_set(c->err, NM_ERR_NOMEM, c->name, 0, NULL, "out of memory");
    for (int i = 0; i < n; i++) {
        char path[64];
        snprintf(path, sizeof path, "ratings[%d]", i);
        nm_status st = read_rating(c, cJSON_GetArrayItem(arr, i), path, &t->ratings[i]);
        if (st != NM_OK)
            return st;
        t->n_ratings++;
    }
    return NM_OK;
}

// a 3-vector member
static nm_status get_vec3(jread *c, const cJSON *o, const char *key, const char *path, double v[3])
{
    const cJSON *a = jread_get(o, key);
    if (cJSON_GetArraySize(a) != 3)
        return jread_bad(c, path, "missing '%s' (expected 3 numbers)", key);
    for (int k = 0; k < 3; k++) {
        const cJSON *x = cJSON_GetArrayItem(a, k);
        if (!cJSON_IsNumber(x))
            return jread_bad(c, path, "'%s' must hold numbers", key);
        v[k] = x->valuedouble;
    }
    return NM_OK;
}

// "heads": rigid-head properties for inverse dynamics
static nm_status read_heads(jread *c, const cJSON *root, nm_criteria_tables *t)
{
    const cJSON *arr = jread_get(root, "heads");
    int n = cJSON_GetArraySize(arr);
    if (n == 0)
        return NM_OK;
    t->heads = nm_calloc((size_t)n, sizeof *t->heads);
    if (!t->heads)
        return nm_error_set(c->err, NM_ERR_NOMEM, c->name, 0, NULL, "out of memory");
    for (int i = 0; i < n; i++) {
        const cJSON *o = cJSON_GetArrayItem(arr, i);
        nm_head_props *h = &t->heads[i];
        char path[64];
        snprintf(path, sizeof path, "heads[%d]", i);
        nm_status st = jread_str(c, o, "id", path, h->id, sizeof h->id);
        if (st == NM_OK)
            st = jread_str(c, o, "source", path, h->source, sizeof h->source);
        if (st == NM_OK)
            st = get_vec3(c, o, "inertia_kg_m2", path, h->inertia_kg_m2);
        if (st == NM_OK)
            st = get_vec3(c, o, "cg_from_oc_m", path, h->cg_from_oc_m);
        if (st != NM_OK)
            return st;
        jread_copy(h->description, sizeof h->description,
                 jread_get(o, "description"));
        const cJSON *m = jread_get(o, "mass_kg");
        const cJSON *ver = jread_get(o, "verified");
        if (!cJSON_IsNumber(m) || !(m->valuedouble > 0))
            return jread_bad(c, path, "'mass_kg' must be a positive number");
        if (!cJSON_IsBool(ver))
            return jread_bad(c, path, "'verified' is missing (expected true or false)");
        h->mass_kg = m->valuedouble;
        h->verified = cJSON_IsTrue(ver);
        for (int k = 0; k < 3; k++)
            if (!(h->inertia_kg_m2[k] > 0))
                return jread_bad(c, path, "'inertia_kg_m2' must be positive");
        t->n_heads++;
    }
    return NM_OK;
}

/* ---------------------------------------------------------------- public */

nm_status nm_criteria_tables_parse(const char *json, size_t len, const char *name,
                                   nm_criteria_tables *tab, nm_error *err)
{
    memset(tab, 0, sizeof *tab);
    snprintf(tab->path, sizeof tab->path, "%s", name ? name : "");
    jread c = {name ? name : "criteria tables", err};
    const char *at = NULL; /* where the text goes wrong */
    cJSON *root = json_parse(json, len, &at);
    if (!root) {
        long line = nm_text_line(json, len, at);
        return nm_error_set(err, NM_ERR_INPUT, c.name, at ? line : 0, NULL,
                            "not valid JSON (expected the criteria tables, injury/nij.json)");
    }
    jread_copy(tab->provenance, sizeof tab->provenance,
             jread_get(root, "provenance"));
    nm_status st = read_nij(&c, root, tab);
    if (st == NM_OK)
        st = read_risk(&c, root, tab);
    if (st == NM_OK)
        st = read_nkm_nic(&c, root, tab);
    if (st == NM_OK)
        st = read_ratings(&c, root, tab);
    if (st == NM_OK)
        st = read_heads(&c, root, tab);
    cJSON_Delete(root);
    if (st != NM_OK)
        nm_criteria_tables_free(tab);
    return st;
}

nm_status nm_criteria_tables_load(const char *path, nm_criteria_tables *tab, nm_error *err)
{
    memset(tab, 0, sizeof *tab);
    char *buf = NULL;
    size_t len = 0;
    nm_status st = nm_read_file(path, 16u << 20, &buf, &len, err);
    if (st != NM_OK)
        return st;
    st = nm_criteria_tables_parse(buf, len, path, tab, err);
    free(buf);
    return st;
}

void nm_criteria_tables_free(nm_criteria_tables *tab)
{
    free(tab->dummies);
    free(tab->ratings);
    free(tab->heads);
    memset(tab, 0, sizeof *tab);
}

const nm_nij_dummy *nm_criteria_find_dummy(const nm_criteria_tables *tab, const char *key)
{
    if (!key || !*key)
        return NULL;
    for (size_t i = 0; i < tab->n_dummies; i++)
        if (strcasecmp(tab->dummies[i].id, key) == 0)
            return &tab->dummies[i];
    for (size_t i = 0; i < tab->n_dummies; i++)
        for (int k = 0; k < 4; k++)
            if (tab->dummies[i].aliases[k][0] && strcasecmp(tab->dummies[i].aliases[k], key) == 0)
                return &tab->dummies[i];
    for (size_t i = 0; i < tab->n_dummies; i++)
        if (tab->dummies[i].code_default && strcasecmp(tab->dummies[i].code, key) == 0)
            return &tab->dummies[i];
    // a name: "Hybrid III 50th male", or "... out of position" to pick the position
    for (size_t i = 0; i < tab->n_dummies; i++) {
        const nm_nij_dummy *d = &tab->dummies[i];
        char full[160];
        snprintf(full, sizeof full, "%s %s", d->name, d->position);
        if (strcasecmp(full, key) == 0 || (d->code_default && strcasecmp(d->name, key) == 0))
            return d;
    }
    return NULL;
}

const nm_head_props *nm_criteria_find_head(const nm_criteria_tables *tab, const char *id)
{
    for (size_t i = 0; i < tab->n_heads; i++)
        if (id && strcasecmp(tab->heads[i].id, id) == 0)
            return &tab->heads[i];
    return NULL;
}
