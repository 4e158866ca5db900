/* neckmon's memory set-up for a run: fewer page faults.
 *
 * A run touches 10-20 MB once (the run record, HDF5's caches, the parsed decks), and a first
 * touch of a fresh 4 KiB page is a fault. On the virtual machines we measured a fault costs
 * about 9 us (bench: 1746 faults, ~16 ms of a 125 ms `neckmon run`). So: big blocks come from
 * the heap rather than fresh mmaps and freed memory is kept (later allocations reuse touched
 * pages), the heap grows in 64 MiB steps, and that region is marked for transparent huge pages
 * (one fault per 2 MiB where the kernel allows them, "madvise" mode; otherwise harmless). The
 * same as glibc's tunables glibc.malloc.hugetlb=1:glibc.malloc.top_pad=67108864 would do,
 * which cannot be set from inside the process. Only address space is reserved: pages still
 * cost memory only once touched. */
#define _DEFAULT_SOURCE
#include <malloc.h>
#include <stdint.h>
#include <stdlib.h>
#include <sys/mman.h>
#include <unistd.h>

#include "cli/cli.h"

#define HEAP_STEP (64u << 20)
#define HUGE_PAGE (2u << 20)

void nm_cli_memory_setup(void)
{
    mallopt(M_ARENA_MAX, 1); // threads too (the run's results writer): one heap, touched once
    mallopt(M_MMAP_THRESHOLD, (int)HEAP_STEP); // blocks up to 64 MiB from the heap
    mallopt(M_TRIM_THRESHOLD, (int)(2 * HEAP_STEP));
    mallopt(M_TOP_PAD, (int)HEAP_STEP);
    uintptr_t start = (uintptr_t)sbrk(0);
    void *volatile first = malloc(1); // the heap's first growth, by HEAP_STEP (volatile: the
    free(first);                      // compiler would drop a malloc freed unused)
    uintptr_t end = (uintptr_t)sbrk(0);
    if (start == (uintptr_t)-1 || end == (uintptr_t)-1 || end <= start)
        return;
    uintptr_t a = (start + HUGE_PAGE - 1) & ~(uintptr_t)(HUGE_PAGE - 1);
    if (end > a + HUGE_PAGE)
        (void)madvise((void *)a, (end - a) & ~(uintptr_t)(HUGE_PAGE - 1), MADV_HUGEPAGE);
}
