/* a bounded busy wait (spin.h) */
#include "core/spin.h"

#include <time.h>

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

int nm_spin_until(int (*ready)(void *ctx), void *ctx, double max_s)
{
    double until = now_s() + max_s;
    for (unsigned i = 1;; i++) {
        if (ready(ctx))
            return 1;
        if (i % 64 == 0 && now_s() > until) // the clock read now and then: a vDSO call
            return ready(ctx);
#if defined(__x86_64__) || defined(__i386__)
        __builtin_ia32_pause(); // the other hyperthread (or vCPU) gets the pipeline meanwhile
#endif
    }
}
