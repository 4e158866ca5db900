/* finding neckmon's data files (model decks, criteria tables) from the command line */
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli/cli.h"

static int readable(const char *p)
{
    return access(p, R_OK) == 0;
}

// the directory of the running executable, "" if unknown
static void exe_dir(char *buf, size_t n)
{
    char path[PATH_MAX];
    ssize_t k = readlink("/proc/self/exe", path, sizeof path - 1);
    buf[0] = '\0';
    if (k <= 0)
        return;
    path[k] = '\0';
    char *slash = strrchr(path, '/');
    if (slash) {
        *slash = '\0';
        snprintf(buf, n, "%s", path);
    }
}

const char *nm_cli_cache_dir(char *out, size_t n)
{
    const char *env = getenv("NECKMON_CACHE"), *xdg = getenv("XDG_CACHE_HOME"),
               *home = getenv("HOME");
    if (env)
        return *env && strcmp(env, "off") != 0 && snprintf(out, n, "%s", env) < (int)n ? out
                                                                                      : NULL;
    if (xdg && xdg[0] == '/') // the XDG base directory specification: absolute paths only
        return snprintf(out, n, "%s/neckmon", xdg) < (int)n ? out : NULL;
    if (home && home[0] == '/')
        return snprintf(out, n, "%s/.cache/neckmon", home) < (int)n ? out : NULL;
    return NULL;
}

int nm_cli_find_data(const char *subdir, const char *name, const char *given, char *out, size_t n,
                     char *tried, size_t tn)
{
    char cand[8][PATH_MAX + 64];
    int k = 0;
    if (given) {
        snprintf(out, n, "%s", given);
        if (readable(given))
            return 0;
        snprintf(tried, tn, "%s", given);
        return -1;
    }
    const char *env = getenv("NECKMON_DATA");
    if (env && *env) {
        snprintf(cand[k++], sizeof cand[0], "%.3900s/%s/%s", env, subdir, name);
        snprintf(cand[k++], sizeof cand[0], "%.3900s/%s", env, name);
    }
    snprintf(cand[k++], sizeof cand[0], "%s/%s", subdir, name);
    char dir[PATH_MAX];
    exe_dir(dir, sizeof dir);
    if (dir[0]) {
        snprintf(cand[k++], sizeof cand[0], "%.3900s/../%s/%s", dir, subdir, name);
        snprintf(cand[k++], sizeof cand[0], "%.3900s/../share/neckmon/%s/%s", dir, subdir, name);
    }
    snprintf(cand[k++], sizeof cand[0], "%s/%s/%s", NM_INSTALL_SHARE, subdir, name);
    size_t tl = 0;
    tried[0] = '\0';
    for (int i = 0; i < k; i++) {
        if (readable(cand[i])) {
            snprintf(out, n, "%.4095s", cand[i]);
            return 0;
        }
        if (tl < tn)
            tl += (size_t)snprintf(tried + tl, tn - tl, "%s%s", i ? ", " : "", cand[i]);
    }
    return -1;
}
