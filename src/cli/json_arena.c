/* The cJSON allocations of a single `neckmon run`, or of a batch's child, from a bump arena
 * (cli.h).
 *
 * The report's tree is some 13,000 small allocations (5,700 nodes, 7,400 keys and strings for
 * NBDL test 1607), built while the results writer's thread makes timeseries.h5 with HDF5's own
 * allocations: both threads then take the heap's one lock in turn (src/cli/mem.c keeps one
 * heap), and each waits for the other. Here cJSON's nodes and strings come from blocks this
 * thread owns, without a lock; nothing is freed, since the process ends by _exit once its files
 * are on disk (nm_run_opts.exiting). Any other thread's cJSON calls, and frees of memory that
 * is not the arena's (a text from json_print, say), go to the heap as before. */
#include <cjson/cJSON.h>
#include <pthread.h>
#include <stdlib.h>

#include "cli/cli.h"

#define BLOCK_BYTES ((size_t)1 << 20)
#define MAX_BLOCKS 256 /* 256 MiB of JSON: then the heap */

static pthread_t owner;
static char *block[MAX_BLOCKS];
static int nblock;
static size_t used; /* in the last block */

static int in_arena(const void *p)
{
    for (int i = 0; i < nblock; i++)
        if ((const char *)p >= block[i] && (const char *)p < block[i] + BLOCK_BYTES)
            return 1;
    return 0;
}

static void *arena_malloc(size_t n)
{
    if (!pthread_equal(pthread_self(), owner) || n > BLOCK_BYTES / 4)
        return malloc(n);
    n = (n + 15) & ~(size_t)15;
    if (nblock == 0 || used + n > BLOCK_BYTES) {
        char *b = nblock < MAX_BLOCKS ? malloc(BLOCK_BYTES) : NULL;
        if (!b)
            return malloc(n);
        block[nblock++] = b;
        used = 0;
    }
    void *p = block[nblock - 1] + used;
    used += n;
    return p;
}

static void arena_free(void *p)
{
    if (p && (!pthread_equal(pthread_self(), owner) || !in_arena(p)))
        free(p);
}

void nm_cli_json_arena_start(void)
{
    owner = pthread_self();
    cJSON_Hooks h = {arena_malloc, arena_free};
    cJSON_InitHooks(&h);
}
