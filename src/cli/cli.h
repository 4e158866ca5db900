/* neckmon command line: shared helpers of the subcommands */
#ifndef NM_CLI_H
#define NM_CLI_H

#include "neckmon/neckmon.h"

/* exit codes (README "Exit codes") */
enum { NM_EXIT_OK = 0, NM_EXIT_FAIL = 1, NM_EXIT_USAGE = 2, NM_EXIT_INPUT = 3 };

/* print "neckmon: <error>" to stderr and return the exit code for its status */
int nm_cli_fail(const nm_error *err);
/* the exit code for a status */
int nm_cli_exit_code(nm_status st);
/* print a usage error and return NM_EXIT_USAGE */
int nm_cli_usage(const char *cmd, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* an option's value as a finite number, the whole text; 0, or -1 (s may be NULL: a missing
 * value) */
int nm_cli_number(const char *s, double *out);

/* where an installed neckmon keeps its data (neckmodel/, injury/) */
#define NM_INSTALL_SHARE "/usr/local/share/neckmon"

/* find a data file subdir/name: `given` if not NULL, else under $NECKMON_DATA (a data root, or
 * the subdir itself), ./subdir, the repository beside the executable (build/neckmon),
 * PREFIX/share/neckmon beside an installed executable, NM_INSTALL_SHARE. 0 if found (path in
 * out), -1 with the places tried in `tried` */
int nm_cli_find_data(const char *subdir, const char *name, const char *given, char *out, size_t n,
                     char *tried, size_t tn);

/* the folder of the cache of loaded models (nm_model_load_cached) into out: $NECKMON_CACHE if
 * set ("off" or "": no cache, NULL), else $XDG_CACHE_HOME/neckmon, else $HOME/.cache/neckmon;
 * NULL when there is none */
const char *nm_cli_cache_dir(char *out, size_t n);

/* the subcommands */
/* heap set-up against page faults, first thing in main (mem.c) */
void nm_cli_memory_setup(void);
/* after nm_cli_memory_setup: the heap's first `bytes` faulted in by a second thread, beside the
 * caller's work (src/cli/mem.c; nothing on one processor or without MADV_POPULATE_WRITE) */
void nm_cli_memory_prefault(size_t bytes);
/* the processors this process may run on (its affinity mask: a cpuset or taskset counts), at
 * least 1 (mem.c) */
int nm_cli_cpus(void);
/* cJSON's allocations on this thread from an arena that is never freed, for a process that
 * ends with its run without freeing (a single `neckmon run`, a batch's child: json_arena.c) */
void nm_cli_json_arena_start(void);

int nm_cmd_channels(int argc, char **argv);
int nm_cmd_convert(int argc, char **argv);
int nm_cmd_criteria(int argc, char **argv);
int nm_cmd_fsu(int argc, char **argv);
int nm_cmd_run(int argc, char **argv);
int nm_cmd_batch(int argc, char **argv);
int nm_cmd_rate(int argc, char **argv);

#endif
