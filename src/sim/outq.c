/* neckmon sim: the outputs' evaluation on a second thread (outq.h).
 *
 * A ring of SLOTS slots between the integrating thread (the producer: head) and the queue's
 * thread (the consumer: tail); both counters only grow, a slot is head % SLOTS. Outputs come
 * every 0.1-1 ms of the integration and take some 10 us each to evaluate, so the consumer is
 * mostly idle, and it need not be quick: it sleeps POLL_US at a time when the ring is empty
 * and looks again, so the producer never makes a system call to wake it (a futex wake per
 * output would cost the integrating thread more than the queue saves) and the consumer does not
 * spin a processor. Only a full ring (the consumer behind) and the end of the run wake it. */
#include <pthread.h>
#include <sched.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "core/spin.h"
#include "sim/outq.h"

#define SLOTS 64
#define POLL_US 200 /* the consumer's nap on an empty ring: 64 slots last 6 ms or more */

typedef struct {
    size_t k;
    double t;
    nm_body_state bs[NM_NBODY];
} slot;

struct nm_outq {
    nm_dyn dyn;               /* the consumer's own */
    nm_outq_eval_fn eval;
    const void *sim;
    nm_output_fn out;
    void *ctx;
    size_t nlig;
    slot ring[SLOTS];
    unsigned char *rupt;      /* SLOTS x nlig: each slot's latched ruptures */
    _Alignas(64) atomic_size_t head; /* written by the producer */
    _Alignas(64) atomic_size_t tail; /* written by the consumer */
    _Alignas(64) atomic_int done; /* the producer has pushed its last output */
    atomic_int status;        /* the consumer's first error (nm_status), NM_OK until then */
    nm_error err;             /* an evaluation's error message, read after the join */
    int eval_failed;          /* the error is the evaluation's (the callback reports its own) */
    pthread_mutex_t lock;
    pthread_cond_t wake;
    pthread_t thread;
};

// the consumer: the next slot to handle, or 0 when the producer is done and the ring empty
static int wait_for_slot(nm_outq *q, size_t tail)
{
    for (;;) {
        if (atomic_load_explicit(&q->head, memory_order_acquire) != tail)
            return 1;
        if (atomic_load_explicit(&q->done, memory_order_acquire))
            return atomic_load(&q->head) != tail;
        struct timespec until;
        clock_gettime(CLOCK_MONOTONIC, &until);
        until.tv_nsec += POLL_US * 1000L;
        if (until.tv_nsec >= 1000000000L) {
            until.tv_sec++;
            until.tv_nsec -= 1000000000L;
        }
        pthread_mutex_lock(&q->lock);
        if (atomic_load(&q->head) == tail && !atomic_load(&q->done))
            pthread_cond_timedwait(&q->wake, &q->lock, &until); // woken early by wake()
        pthread_mutex_unlock(&q->lock);
    }
}

static void *consumer(void *arg)
{
    nm_outq *q = arg;
    size_t tail = 0;
    while (wait_for_slot(q, tail)) {
        const slot *s = &q->ring[tail % SLOTS];
        if (atomic_load_explicit(&q->status, memory_order_relaxed) == NM_OK) {
            memcpy(q->dyn.bs, s->bs, sizeof q->dyn.bs);
            if (q->nlig)
                memcpy(q->dyn.lig_ruptured, q->rupt + (tail % SLOTS) * q->nlig, q->nlig);
            nm_status st = q->eval(q->sim, &q->dyn, s->t, &q->err);
            q->eval_failed = st != NM_OK;
            if (st == NM_OK && q->out)
                st = q->out(q->ctx, s->k, s->t, &q->dyn);
            if (st != NM_OK)
                atomic_store(&q->status, (int)st);
        }
        atomic_store_explicit(&q->tail, ++tail, memory_order_release);
    }
    return NULL;
}

// the producer: the consumer woken (the ring is full, or the run is over)
static void wake(nm_outq *q)
{
    pthread_mutex_lock(&q->lock);
    pthread_cond_signal(&q->wake);
    pthread_mutex_unlock(&q->lock);
}

static void outq_free(nm_outq *q)
{
    nm_dyn_free(&q->dyn);
    free(q->rupt);
    free(q);
}

nm_status nm_outq_start(nm_outq **out_q, const nm_dyn *proto, nm_outq_eval_fn eval,
                        const void *sim, nm_output_fn out, void *ctx, nm_error *err)
{
    *out_q = NULL;
    const nm_model *m = proto->m;
    nm_outq *q = nm_calloc(1, sizeof *q);
    if (!q)
        return nm_error_set(err, NM_ERR_NOMEM, NULL, 0, NULL, "out of memory");
    nm_status st = nm_dyn_init_like(&q->dyn, proto, err);
    if (st != NM_OK) {
        free(q);
        return st;
    }
    q->nlig = m->nlig > 0 ? (size_t)m->nlig : 0;
    q->rupt = nm_calloc(SLOTS * (q->nlig ? q->nlig : 1), 1);
    if (!q->rupt) {
        outq_free(q);
        return nm_error_set(err, NM_ERR_NOMEM, NULL, 0, NULL, "out of memory");
    }
    q->eval = eval;
    q->sim = sim;
    q->out = out;
    q->ctx = ctx;
    atomic_init(&q->head, 0);
    atomic_init(&q->tail, 0);
    atomic_init(&q->done, 0);
    atomic_init(&q->status, NM_OK);
    nm_error_clear(&q->err);
    pthread_mutex_init(&q->lock, NULL);
    pthread_condattr_t ca; // timed waits on the monotonic clock
    pthread_condattr_init(&ca);
    pthread_condattr_setclock(&ca, CLOCK_MONOTONIC);
    pthread_cond_init(&q->wake, &ca);
    pthread_condattr_destroy(&ca);
    if (pthread_create(&q->thread, NULL, consumer, q) != 0) {
        pthread_cond_destroy(&q->wake);
        pthread_mutex_destroy(&q->lock);
        outq_free(q);
        return NM_OK; // no thread: the caller evaluates its outputs itself
    }
    *out_q = q;
    return NM_OK;
}

nm_status nm_outq_push(nm_outq *q, size_t k, double t, const nm_dyn *d)
{
    size_t head = atomic_load_explicit(&q->head, memory_order_relaxed);
    while (head - atomic_load_explicit(&q->tail, memory_order_acquire) >= SLOTS) {
        wake(q); // full: the consumer is behind, or napping
        sched_yield();
    }
    slot *s = &q->ring[head % SLOTS];
    s->k = k;
    s->t = t;
    memcpy(s->bs, d->bs, sizeof s->bs);
    if (q->nlig)
        memcpy(q->rupt + (head % SLOTS) * q->nlig, d->lig_ruptured, q->nlig);
    atomic_store_explicit(&q->head, head + 1, memory_order_release);
    return (nm_status)atomic_load_explicit(&q->status, memory_order_relaxed);
}

// the consumer has handled every slot pushed (the producer's view)
static int drained(void *arg)
{
    nm_outq *q = arg;
    return atomic_load_explicit(&q->tail, memory_order_acquire) ==
           atomic_load_explicit(&q->head, memory_order_relaxed);
}

nm_status nm_outq_finish(nm_outq *q, nm_error *err)
{
    if (!q)
        return NM_OK;
    atomic_store(&q->done, 1);
    wake(q);
    /* the last outputs are being evaluated on the other processor: watched for 2 ms rather
     * than slept on (then the join finds the thread leaving) */
    nm_spin_until(drained, q, 2e-3);
    pthread_join(q->thread, NULL);
    nm_status st = (nm_status)atomic_load(&q->status);
    if (st != NM_OK && q->eval_failed && err)
        *err = q->err;
    pthread_cond_destroy(&q->wake);
    pthread_mutex_destroy(&q->lock);
    outq_free(q);
    return st;
}
