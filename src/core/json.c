/* cJSON helpers (json.h) */
#include "core/json.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>

nm_status jread_bad(const jread *c, const char *path, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    nm_status st = nm_error_setv(c->err, NM_ERR_INPUT, c->name, 0, path, fmt, ap);
    va_end(ap);
    return st;
}

const cJSON *jread_get(const cJSON *o, const char *key)
{
    return cJSON_GetObjectItemCaseSensitive(o, key);
}

void jread_copy(char *dst, size_t n, const cJSON *s)
{
    snprintf(dst, n, "%s", cJSON_IsString(s) ? s->valuestring : "");
}

nm_status jread_str(const jread *c, const cJSON *o, const char *key, const char *path, char *dst,
                    size_t n)
{
    const cJSON *s = jread_get(o, key);
    if (!cJSON_IsString(s) || !s->valuestring[0])
        return jread_bad(c, path, "missing '%s' (expected a non-empty string)", key);
    jread_copy(dst, n, s);
    return NM_OK;
}

nm_status jread_bool(const jread *c, const cJSON *o, const char *key, const char *path, int *out)
{
    const cJSON *b = jread_get(o, key);
    if (!cJSON_IsBool(b))
        return jread_bad(c, path, "'%s' is missing (expected true or false)", key);
    *out = cJSON_IsTrue(b);
    return NM_OK;
}

nm_status jread_num(const jread *c, const cJSON *o, const char *key, const char *path,
                    double *out)
{
    const cJSON *v = jread_get(o, key);
    if (!cJSON_IsNumber(v) || !isfinite(v->valuedouble))
        return jread_bad(c, path, "'%s' is missing or not a number", key);
    *out = v->valuedouble;
    return NM_OK;
}

void json_add_num(cJSON *o, const char *key, double v)
{
    if (isfinite(v))
        cJSON_AddNumberToObject(o, key, v);
    else
        cJSON_AddNullToObject(o, key);
}

void json_add_str(cJSON *o, const char *key, const char *s)
{
    if (s && s[0])
        cJSON_AddStringToObject(o, key, s);
    else
        cJSON_AddNullToObject(o, key);
}
