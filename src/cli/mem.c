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
 * cost memory only once touched.
 *
 * A fault costs mostly the host's backing of the page (about 0.7 ms per MiB in huge pages, 2 ms
 * in small ones, on these virtual machines), and a single `neckmon run` touches some 12 MiB of
 * heap: nm_cli_memory_prefault has a second thread fault the heap's first pages in while the
 * run loads, MADV_POPULATE_WRITE (Linux 5.14), which maps them as a write would without writing
 * anything, so it races with nothing the allocator does. */
#define _GNU_SOURCE /* sched_getaffinity, CPU_COUNT; and what _DEFAULT_SOURCE gives */
#include <malloc.h>
#include <pthread.h>
#include <sched.h>
#include <stdint.h>
#include <stdlib.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include "cli/cli.h"

#define HEAP_STEP (64u << 20)
#define HUGE_PAGE (2u << 20)

static uintptr_t heap_lo, heap_hi; /* the huge-page region of the heap's first growth */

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
    if (end > a + HUGE_PAGE) {
        heap_lo = a;
        heap_hi = a + ((end - a) & ~(uintptr_t)(HUGE_PAGE - 1));
        (void)madvise((void *)heap_lo, heap_hi - heap_lo, MADV_HUGEPAGE);
    }
}

#ifdef MADV_POPULATE_WRITE
static size_t prefault_len;

/* a huge page at a time: the kernel holds the address space's lock while it populates, and a
 * thread being created (its stack mapped) waits for it. At the lowest priority (nice 19, this
 * thread only): the run's own threads go first when the two processors are taken (with the
 * model from the cache the load is short, and the main thread, the results writer's HDF5
 * set-up and this thread all want a processor at once: -0.9 ms of a run, paired runs) */
static void *prefault(void *arg)
{
    (void)arg;
    (void)setpriority(PRIO_PROCESS, (id_t)gettid(), 19);
    for (size_t off = 0; off < prefault_len; off += HUGE_PAGE)
        if (madvise((void *)(heap_lo + off), HUGE_PAGE, MADV_POPULATE_WRITE) != 0)
            break; // EINVAL before Linux 5.14
    return NULL;
}
#endif

void nm_cli_memory_prefault(size_t bytes)
{
#ifdef MADV_POPULATE_WRITE
    if (!heap_lo || nm_cli_cpus() < 2) // on one processor it only delays the run
        return;
    size_t room = heap_hi - heap_lo;
    prefault_len = (bytes < room ? bytes : room) & ~(size_t)(HUGE_PAGE - 1);
    pthread_t t;
    if (prefault_len && pthread_create(&t, NULL, prefault, NULL) == 0)
        pthread_detach(t);
#else
    (void)bytes;
#endif
}

int nm_cli_cpus(void)
{
    cpu_set_t set;
    if (sched_getaffinity(0, sizeof set, &set) == 0 && CPU_COUNT(&set) > 0)
        return CPU_COUNT(&set);
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n > 0 ? (int)n : 1;
}
