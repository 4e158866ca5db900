/* neckmon run: the injury assessment of a run (see run_injury.h) */
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"
#include "cli/run_injury.h"

void nm_run_injury_free(nm_run_injury *ri)
{
    if (ri->have_lim)
        nm_injury_limits_free(&ri->lim);
    free(ri->th);
    free(ri->lig);
    free(ri->strain);
    free(ri->slot);
    memset(ri, 0, sizeof *ri);
}

nm_status nm_run_injury_load(const char *given, const nm_model *m, nm_run_injury *ri,
                             nm_error *err)
{
    memset(ri, 0, sizeof *ri);
    char tried[4096];
    if (nm_cli_find_data("injury", "ligament_limits.json", given, ri->path, sizeof ri->path, tried,
                         sizeof tried) != 0)
        return nm_error_set(err, given ? NM_ERR_USAGE : NM_ERR_IO, given, 0, NULL,
                            "ligament limits not found (tried %s; set NECKMON_DATA or give "
                            "--limits)", tried);
    nm_status st = nm_injury_limits_load(ri->path, &ri->lim, err);
    if (st != NM_OK)
        return st;
    ri->have_lim = 1;
    ri->n_th = (size_t)NM_INJ_NLEVELS * (size_t)(m->nlig > 0 ? m->nlig : 0);
    size_t n = ri->n_th ? ri->n_th : 1;
    ri->th = nm_calloc(n, sizeof *ri->th);
    ri->lig = nm_calloc(n, sizeof *ri->lig);
    ri->strain = nm_calloc(n, sizeof *ri->strain);
    ri->slot = nm_calloc(n, sizeof *ri->slot);
    if (!ri->th || !ri->lig || !ri->strain || !ri->slot) {
        nm_run_injury_free(ri);
        return nm_error_set(err, NM_ERR_NOMEM, NULL, 0, NULL, "out of memory");
    }
    if ((st = nm_injury_thresholds(m, &ri->lim, ri->th, ri->n_th, err)) != NM_OK) {
        nm_run_injury_free(ri);
        return st;
    }
    ri->n_watch = nm_injury_watch_list(ri->th, ri->n_th, ri->lig, ri->strain, ri->slot);
    return NM_OK;
}

void nm_run_injury_apply(const nm_run_injury *ri, nm_drive_options *o)
{
    o->n_watch = ri->n_watch;
    o->watch_lig = ri->lig;
    o->watch_strain = ri->strain;
}

nm_status nm_run_injury_assess(const nm_run_injury *ri, const nm_model *m,
                               const nm_drive_result *res, nm_injury_result *out,
                               nm_error *err)
{
    double *t_cross = nm_calloc(ri->n_th ? ri->n_th : 1, sizeof *t_cross);
    if (!t_cross)
        return nm_error_set(err, NM_ERR_NOMEM, NULL, 0, NULL, "out of memory");
    if (res->crossing_t)
        nm_injury_crossings_from_watch(res->crossing_t, ri->slot, ri->n_watch, t_cross, ri->n_th);
    else
        for (size_t i = 0; i < ri->n_th; i++)
            t_cross[i] = NAN;
    nm_status st = nm_injury_assess(m, &ri->lim, &res->rec, t_cross, out, err);
    free(t_cross);
    return st;
}
