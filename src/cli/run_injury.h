/* neckmon run: the injury assessment of a run (src/cli/run_injury.c) */
#ifndef NM_CLI_RUN_INJURY_H
#define NM_CLI_RUN_INJURY_H

#include <cjson/cJSON.h>

#include "neckmon/drive.h"
#include "neckmon/injury.h"

/* the limits and the strain levels every run watches, made once for the model (read-only) */
typedef struct {
    nm_injury_limits lim;
    int have_lim;
    size_t n_th;               /* NM_INJ_NLEVELS * nlig */
    nm_injury_threshold *th;   /* the layout of nm_injury_thresholds */
    size_t n_watch;            /* the strain levels handed to the simulation */
    int *lig;
    double *strain;
    size_t *slot;
    char path[4096 + 64];
} nm_run_injury;

/* find (given, or injury/ligament_limits.json) and load the limits; the watch list for m */
nm_status nm_run_injury_load(const char *given, const nm_model *m, nm_run_injury *ri,
                             nm_error *err);
void nm_run_injury_free(nm_run_injury *ri);

/* the watch list into the drive's options (the arrays stay ri's) */
void nm_run_injury_apply(const nm_run_injury *ri, nm_drive_options *o);

/* judge the run res (crossing times from the simulation's limit crossings) into out (free it
 * with nm_injury_result_free); nm_injury_json_add puts it into the report */
nm_status nm_run_injury_assess(const nm_run_injury *ri, const nm_model *m,
                               const nm_drive_result *res, nm_injury_result *out,
                               nm_error *err);

#endif
