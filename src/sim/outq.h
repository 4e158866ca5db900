/* neckmon sim: the outputs of a run evaluated on a second thread (nm_sim_options.output_thread).
 *
 * At every output time nm_sim_run evaluates every element's load in the bodies' states and
 * hands them to the caller's callback, which records them: some 20 % of a simulation's work
 * (599 evaluations in a 300 ms NBDL test against 2,400 right-hand sides), none of which the
 * integration needs. The queue takes that part off the integrating thread: nm_outq_push copies
 * the bodies' states and the latched ruptures at an output into a ring of slots, and a thread
 * of the queue's own evaluates them into its own nm_dyn (the same evaluation, so the same
 * numbers, bit for bit) and calls the callback, in the order of the outputs. One producer, one
 * consumer: the integrating thread pushes, the queue's thread evaluates. */
#ifndef NM_SIM_OUTQ_H
#define NM_SIM_OUTQ_H

#include "neckmon/sim.h"

/* the sim's evaluation at time t into d (prescribed bodies, external loads, activations, then
 * every element's load): what nm_sim_run does at an output before its callback */
typedef nm_status (*nm_outq_eval_fn)(const void *sim, nm_dyn *d, double t, nm_error *err);

typedef struct nm_outq nm_outq;

/* a queue whose thread evaluates outputs in a copy of proto (nm_dyn_init_like: its model,
 * options, removed elements, joint preloads and activations as they are now) with
 * eval(sim, ...) and hands each to out(ctx, ...). *q is NULL, with NM_OK, when no thread can
 * be made: the caller then does the work itself. */
nm_status nm_outq_start(nm_outq **q, const nm_dyn *proto, nm_outq_eval_fn eval, const void *sim,
                        nm_output_fn out, void *ctx, nm_error *err);

/* output k at time t: d's body states and latched ruptures are copied and queued (waits while
 * the ring is full). Returns the first error the thread has met so far (the run should stop),
 * else NM_OK. */
nm_status nm_outq_push(nm_outq *q, size_t k, double t, const nm_dyn *d);

/* every queued output handled, the thread joined and the queue freed (NULL: nothing). Returns
 * the first error of an evaluation or a callback: an evaluation's message goes into *err (err
 * may be NULL), a callback's is where the callback put it, as when nm_sim_run calls it. */
nm_status nm_outq_finish(nm_outq *q, nm_error *err);

#endif
