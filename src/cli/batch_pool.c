/* neckmon batch: run jobs in forked children, a few at a time.
 *
 * The parent holds the read-only model and tables (nm_run_data, loaded once); each job forks a
 * child that inherits them copy-on-write, runs nm_run_one quietly and leaves with _exit. On a
 * failure the child writes its error to a pipe before it exits; the parent polls the pipes of
 * its running children, so a closed pipe says a child has ended, and a poll timeout lets it kill
 * a child past the time limit. A child that dies of a signal is a failed test naming the
 * signal: libhdf5 and libmatio can crash on a malformed file (README "Fuzzing"), and no test
 * ever runs in the parent. */
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "cli/batch.h"

#define TICK_MS 1000

typedef struct {
    pid_t pid;               /* 0: the slot is free */
    int fd;                  /* read end of the child's error pipe */
    int index;
    struct timespec start;
    int timed_out;
    size_t got;
    char msg[1024];          /* what the child wrote */
} slot;

static double seconds_since(const struct timespec *t0)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)(t.tv_sec - t0->tv_sec) + 1e-9 * (double)(t.tv_nsec - t0->tv_nsec);
}

// the child: one test, its error into fd, never back to the caller
static void child_main(const nm_run_opts *base, const nm_run_data *data, const batch_job *job,
                       int fd)
{
    nm_run_opts o = *base;
    o.input = job->input;
    o.out_dir = job->dir;
    o.quiet = 1;
    o.json = 0;
    o.exiting = NM_RUN_EXIT_UNFREED; // this process ends with the test (by _exit, below)
    if (o.exiting)
        nm_cli_json_arena_start();
    nm_error err;
    nm_error_clear(&err);
    nm_status st = nm_run_one(&o, data, job->dir, &err);
    if (st != NM_OK) {
        char msg[2048], line[1024];
        nm_error_format(&err, msg, sizeof msg);
        int k = snprintf(line, sizeof line, "%s: %s", nm_status_name(st), msg);
        if (k > 0 && write(fd, line, (size_t)k < sizeof line ? (size_t)k : sizeof line - 1) < 0)
            k = 0;
    }
    _exit(st == NM_OK ? 0 : nm_cli_exit_code(st));
}

// fork a child for a job into a free slot
static nm_status start(slot *s, slot *all, int n, const nm_run_opts *base, const nm_run_data *data,
                       const batch_job *job, nm_error *err)
{
    int p[2];
    if (pipe(p) != 0)
        return nm_error_set(err, NM_ERR_IO, NULL, 0, NULL, "pipe: %s", strerror(errno));
    fflush(NULL);
    pid_t pid = fork();
    if (pid < 0) {
        int e = errno;
        close(p[0]);
        close(p[1]);
        return nm_error_set(err, NM_ERR_IO, NULL, 0, NULL, "fork: %s", strerror(e));
    }
    if (pid == 0) {
        close(p[0]);
        for (int i = 0; i < n; i++)
            if (all[i].pid > 0)
                close(all[i].fd);
        child_main(base, data, job, p[1]);
    }
    close(p[1]);
    memset(s, 0, sizeof *s);
    s->pid = pid;
    s->fd = p[0];
    s->index = job->index;
    clock_gettime(CLOCK_MONOTONIC, &s->start);
    return NM_OK;
}

// the outcome of a child that has closed its pipe: wait for it, say how it ended
static void reap(slot *s, batch_outcome *out, double timeout_s)
{
    int status = 0;
    while (waitpid(s->pid, &status, 0) < 0 && errno == EINTR)
        ;
    memset(out, 0, sizeof *out);
    out->index = s->index;
    out->runtime_s = seconds_since(&s->start);
    s->msg[s->got < sizeof s->msg ? s->got : sizeof s->msg - 1] = '\0';
    if (s->timed_out)
        snprintf(out->error, sizeof out->error, "timed out after %g s (killed)", timeout_s);
    else if (WIFSIGNALED(status))
        snprintf(out->error, sizeof out->error, "crashed: %s (signal %d)",
                 strsignal(WTERMSIG(status)), WTERMSIG(status));
    else if (WIFEXITED(status) && WEXITSTATUS(status) == 0)
        out->ok = 1;
    else if (s->msg[0])
        snprintf(out->error, sizeof out->error, "%s", s->msg);
    else
        snprintf(out->error, sizeof out->error, "exited with code %d", WEXITSTATUS(status));
    close(s->fd);
    s->pid = 0;
}

// read what a child wrote; 1 when its pipe is closed (the child has ended)
static int drain(slot *s)
{
    char buf[512];
    for (;;) {
        ssize_t k = read(s->fd, buf, sizeof buf);
        if (k < 0 && errno == EINTR)
            continue;
        if (k <= 0)
            return 1;   /* EOF, or a broken pipe: the child is gone either way */
        size_t room = sizeof s->msg - 1 - (s->got < sizeof s->msg ? s->got : sizeof s->msg - 1);
        size_t take = (size_t)k < room ? (size_t)k : room;
        memcpy(s->msg + s->got, buf, take);
        s->got += take;
        if ((size_t)k < sizeof buf)
            return 0;   /* more may come, or EOF on the next poll */
    }
}

// the poll timeout: the next tick or the nearest time limit, ms
static int wait_ms(const slot *sl, int n, double timeout_s)
{
    double ms = TICK_MS;
    for (int i = 0; timeout_s > 0 && i < n; i++)
        if (sl[i].pid > 0 && !sl[i].timed_out) {
            double left = 1e3 * (timeout_s - seconds_since(&sl[i].start));
            if (left < ms)
                ms = left < 0 ? 0 : left;
        }
    return (int)ceil(ms);
}

typedef struct {
    const nm_run_opts *base;
    const nm_run_data *data;
    int jobs;
    double timeout_s;
    const batch_source *src;
    slot *sl;
    struct pollfd *pf;
    int *who;
    batch_outcome *ended;    /* outcomes reaped, not yet handed to the source */
    int n_ended, running, more;
} pool;

// a job into every free slot while the source has any
static nm_status fill(pool *p, nm_error *err)
{
    for (int i = 0; i < p->jobs && p->more; i++) {
        batch_job job;
        if (p->sl[i].pid > 0)
            continue;
        if (!(p->more = p->src->next(p->src->ctx, &job)))
            break;
        nm_status st = start(&p->sl[i], p->sl, p->jobs, p->base, p->data, &job, err);
        if (st != NM_OK) {
            batch_outcome out = {.index = job.index, .runtime_s = 0};
            snprintf(out.error, sizeof out.error, "not started: %.1000s", err->msg);
            p->src->done(p->src->ctx, &out);
            p->more = 0;
            return st;
        }
        p->running++;
    }
    return NM_OK;
}

// wait for children to end (or the next tick), reaping the ended ones; kill those past the limit
static nm_status wait_children(pool *p, nm_error *err)
{
    int np = 0;
    for (int i = 0; i < p->jobs; i++)
        if (p->sl[i].pid > 0) {
            p->pf[np] = (struct pollfd){.fd = p->sl[i].fd, .events = POLLIN};
            p->who[np++] = i;
        }
    int r = poll(p->pf, (nfds_t)np, wait_ms(p->sl, p->jobs, p->timeout_s));
    if (r < 0 && errno != EINTR) {
        nm_status st = nm_error_set(err, NM_ERR_IO, NULL, 0, NULL, "poll: %s", strerror(errno));
        for (int k = 0; k < np; k++) {   /* stop: end the children, each a failed test */
            slot *s = &p->sl[p->who[k]];
            kill(s->pid, SIGKILL);
            reap(s, &p->ended[p->n_ended], p->timeout_s);
            snprintf(p->ended[p->n_ended++].error, sizeof p->ended[0].error, "killed: poll failed");
            p->running--;
        }
        p->more = 0;
        return st;
    }
    for (int k = 0; r > 0 && k < np; k++) {
        slot *s = &p->sl[p->who[k]];
        if (!(p->pf[k].revents & (POLLIN | POLLHUP | POLLERR)) || !drain(s))
            continue;
        reap(s, &p->ended[p->n_ended++], p->timeout_s);
        p->running--;
    }
    for (int i = 0; p->timeout_s > 0 && i < p->jobs; i++) {
        slot *s = &p->sl[i];
        if (s->pid > 0 && !s->timed_out && seconds_since(&s->start) >= p->timeout_s) {
            kill(s->pid, SIGKILL);
            s->timed_out = 1;
        }
    }
    return NM_OK;
}

nm_status batch_pool_run(const nm_run_opts *base, const nm_run_data *data, int jobs,
                         double timeout_s, const batch_source *src, nm_error *err)
{
    pool p = {base, data, jobs < 1 ? 1 : jobs, timeout_s, src, NULL, NULL, NULL, NULL, 0, 0, 1};
    p.sl = nm_calloc((size_t)p.jobs, sizeof *p.sl);
    p.pf = nm_calloc((size_t)p.jobs, sizeof *p.pf);
    p.who = nm_calloc((size_t)p.jobs, sizeof *p.who);
    p.ended = nm_calloc((size_t)p.jobs, sizeof *p.ended);
    nm_status st = NM_OK;
    if (!p.sl || !p.pf || !p.who || !p.ended)
        st = nm_error_set(err, NM_ERR_NOMEM, NULL, 0, NULL, "out of memory starting the workers");
    while (st == NM_OK || p.running > 0 || p.n_ended > 0) {
        if (st == NM_OK)
            st = fill(&p, err);
        /* the ended tests are handed on only once their slots are busy again: the parent's
         * work on a result (reading its report, the stamp) never keeps a core idle */
        for (int k = 0; k < p.n_ended; k++)
            src->done(src->ctx, &p.ended[k]);
        p.n_ended = 0;
        if (p.running == 0)
            break;
        nm_status w = wait_children(&p, err);
        if (st == NM_OK)
            st = w;
        if (src->tick)
            src->tick(src->ctx);
    }
    free(p.sl);
    free(p.pf);
    free(p.who);
    free(p.ended);
    return st;
}
