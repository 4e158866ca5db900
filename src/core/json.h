/* neckmon core, internal: cJSON helpers. Reading the checked JSON data files (the criteria
 * tables, the ligament limits): required members are refused with an error naming the file and
 * the JSON path. Writing the reports: numbers that may be unknown. Parsing and printing as cJSON
 * does, faster. */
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

/* the tree cJSON_ParseWithLengthOpts(text, len, end, 0) makes of text's len bytes (the cJSON
 * 1.7.15 Debian ships), node for node, and faster (json_parse.c): the root, or NULL where cJSON
 * fails; nodes and strings from cJSON_malloc, the tree freed with cJSON_Delete. *end (end may be
 * NULL) as cJSON sets it: just past the value on success (what follows is not looked at), where
 * cJSON places the error on failure (what cJSON_GetErrorPtr would give; this does not set it),
 * left as it was when text is NULL */
cJSON *json_parse(const char *text, size_t len, const char **end);

/* how json_parse_counted read a text's numbers: all of them, those nm_decimal_fast read, and
 * those strtod read as cJSON does */
typedef struct {
    size_t numbers, fast, strtod_path;
} json_parse_counts;

/* json_parse, counting the numbers into *counts */
cJSON *json_parse_counted(const char *text, size_t len, const char **end,
                          json_parse_counts *counts);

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
