/* neckmon core, internal: cJSON helpers. Reading the checked JSON data files (the criteria
 * tables, the ligament limits): required members are refused with an error naming the file and
 * the JSON path. Writing the reports: numbers that may be unknown. */
#ifndef NM_CORE_JSON_H
#define NM_CORE_JSON_H

#include <cjson/cJSON.h>

#include "neckmon/core.h"

typedef struct {
    const char *name; /* the file, for errors */
    nm_error *err;
} jread;

/* an input error at a JSON path of the file */
nm_status jread_bad(const jread *c, const char *path, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

/* member key of o (case-sensitive), NULL if absent */
const cJSON *jread_get(const cJSON *o, const char *key);

/* a string value into a fixed buffer, "" unless s is a string */
void jread_copy(char *dst, size_t n, const cJSON *s);

/* required members: a non-empty string, a boolean, a finite number */
nm_status jread_str(const jread *c, const cJSON *o, const char *key, const char *path, char *dst,
                    size_t n);
nm_status jread_bool(const jread *c, const cJSON *o, const char *key, const char *path, int *out);
nm_status jread_num(const jread *c, const cJSON *o, const char *key, const char *path,
                    double *out);

/* key: v, or null when v is NAN or infinite (unknown, not computed) */
void json_add_num(cJSON *o, const char *key, double v);
/* key: s, or null when s is NULL or empty */
void json_add_str(cJSON *o, const char *key, const char *s);

/* the text cJSON_Print(item) makes (cJSON 1.7.15, formatted), byte for byte, for any tree and
 * faster (json_print.c); NULL out of memory and where cJSON_Print fails (a NULL item, a raw
 * item without text, a type cJSON does not print). Freed with cJSON_free */
char *json_print(const cJSON *item);

/* how json_print_counted wrote a tree's numbers: all of them (null included), the whole ones
 * below 10^15 from their digits, others from their exact roundings, the rest through snprintf
 * and sscanf as cJSON does */
typedef struct {
    size_t numbers, whole, exact, printf_path;
} json_print_counts;

/* json_print, counting the numbers into *counts */
char *json_print_counted(const cJSON *item, json_print_counts *counts);

#endif
