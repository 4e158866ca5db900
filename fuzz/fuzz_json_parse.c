/* libFuzzer target: json_parse against cJSON_ParseWithLengthOpts on arbitrary bytes. Both must
 * succeed or fail together, at the same end or error position, with the same tree: types,
 * keys and strings byte for byte, numbers to the bit, children in order with cJSON's links. */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "core/json.h"

// a and b are the same tree
static int same_tree(const cJSON *a, const cJSON *b)
{
    if (a->type != b->type || a->valueint != b->valueint ||
        memcmp(&a->valuedouble, &b->valuedouble, sizeof a->valuedouble) != 0)
        return 0;
    if (!a->string != !b->string || (a->string && strcmp(a->string, b->string) != 0))
        return 0;
    if (!a->valuestring != !b->valuestring ||
        (a->valuestring && strcmp(a->valuestring, b->valuestring) != 0))
        return 0;
    const cJSON *x = a->child, *y = b->child, *last = NULL;
    for (; x && y; x = x->next, y = y->next) {
        if ((last && y->prev != last) || !same_tree(x, y))
            return 0;
        last = y;
    }
    return !x && !y && (!b->child || b->child->prev == last);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *text = (const char *)data, *want_end = NULL, *got_end = NULL;
    cJSON *want = cJSON_ParseWithLengthOpts(text, size, &want_end, 0);
    cJSON *got = json_parse(text, size, &got_end);
    if (!want != !got || want_end != got_end || (want && !same_tree(want, got)))
        __builtin_trap();
    cJSON_Delete(want);
    cJSON_Delete(got);
    return 0;
}
