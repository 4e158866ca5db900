/* neckmon core, internal: a short wait for another thread without sleeping. */
#ifndef NM_CORE_SPIN_H
#define NM_CORE_SPIN_H

/* ready(ctx) asked again and again, for at most max_s seconds of the monotonic clock: 1 as soon
 * as it says 1, 0 when the time is up (the caller then sleeps on its condition as before). For
 * the ends of a run, where the other thread is at work on the other processor and a sleeping
 * thread's wake-up costs 0.1 to 0.3 ms on a virtual machine */
int nm_spin_until(int (*ready)(void *ctx), void *ctx, double max_s);

#endif
