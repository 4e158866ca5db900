/* Loaded models kept on disk (nm_model_load_cached, model.h).
 *
 * Parsing the deck and its muscle file (250 KB of JSON) and building the model (the Millard
 * curves' tables among it) is most of a single run's start: some 4 ms of a 50 ms `neckmon run`.
 * A loaded model is flat (fixed-size structs, and two arrays: the ligaments and the muscles),
 * so it is kept as it is in memory, in a file per deck:
 *
 *   header | the nm_model (its two array pointers zero) | nlig nm_ligament | nmus nm_muscle
 *
 * An entry is used only when everything that made it is the same: the executable (its GNU
 * build ID, which changes with any change of the code or of how it was built), the deck's path
 * and the SHA-256 of its text, the SHA-256 of the muscle file's text (both read and checksummed
 * on every load, as without a cache), the sizes of the structs, and the entry's own checksums
 * (against damage, not tampering: the entry is the user's own file, as the executable is).
 * Anything else (no entry, another build, a changed file, a damaged or truncated entry) loads
 * the deck as nm_model_load does and writes the entry anew; the model is then the same to the
 * last bit either way (tests/unit/test_model_cache.c).
 * Entries are written under a temporary name and renamed, not synced: a torn entry fails its
 * checksum. Writing one removes the entries of the same deck path from other builds, and all
 * but the 32 written last. */
#define _GNU_SOURCE /* dl_iterate_phdr */
#include <dirent.h>
#include <elf.h>
#include <fcntl.h>
#include <limits.h>
#include <link.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "model/muscles.h"
#include "neckmon/model.h"

#define BUILD_ID_MAX 64
#define ENTRY_VERSION 2 /* 2: the checksums cover every byte (1 left out a segment's tail) */
#define ELEMENTS_MAX 100000 /* more ligaments or muscles than this: not an entry of ours */
#define ENTRIES_KEPT 32     /* entries a cache folder keeps, its own included */

static const char MAGIC[8] = {'N', 'M', 'M', 'O', 'D', 'E', 'L', '\n'};

typedef struct {
    char magic[8];
    uint32_t version;
    uint32_t build_id_len;
    unsigned char build_id[BUILD_ID_MAX];
    uint64_t size_model, size_ligament, size_muscle;
    int64_t nlig, nmus;
    char deck_sha256[65]; /* the deck text's, hex */
    char pad[7];
    uint64_t check[3];    /* checksum() of the model, the ligaments, the muscles */
} entry_header;

// ---------------------------------------------------------------- the executable's build ID

typedef struct {
    unsigned char id[BUILD_ID_MAX];
    size_t len;
} build_id;

/* the GNU build ID note of the executable (the first object dl_iterate_phdr reports) */
static int find_build_id(struct dl_phdr_info *info, size_t size, void *data)
{
    (void)size;
    build_id *b = data;
    for (int i = 0; i < info->dlpi_phnum; i++) {
        const ElfW(Phdr) *ph = &info->dlpi_phdr[i];
        if (ph->p_type != PT_NOTE)
            continue;
        const unsigned char *p = (const unsigned char *)(info->dlpi_addr + ph->p_vaddr);
        size_t off = 0;
        while (off + sizeof(ElfW(Nhdr)) <= ph->p_memsz) {
            ElfW(Nhdr) nh;
            memcpy(&nh, p + off, sizeof nh);
            size_t name_at = off + sizeof nh, desc_at = name_at + ((nh.n_namesz + 3) & ~3u);
            size_t next = desc_at + ((nh.n_descsz + 3) & ~3u);
            if (next > ph->p_memsz)
                break;
            if (nh.n_type == NT_GNU_BUILD_ID && nh.n_namesz == 4 &&
                memcmp(p + name_at, "GNU", 4) == 0 && nh.n_descsz > 0 &&
                nh.n_descsz <= BUILD_ID_MAX) {
                memcpy(b->id, p + desc_at, nh.n_descsz);
                b->len = nh.n_descsz;
                return 1;
            }
            off = next;
        }
    }
    return 1; // the executable only
}

static int executable_build_id(build_id *b)
{
    b->len = 0;
    dl_iterate_phdr(find_build_id, b);
    return b->len > 0;
}

// ---------------------------------------------------------------- entries

/* the header of an entry of this build for a deck text's checksum, nlig ligaments and nmus
 * muscles; its checksums zero */
static entry_header header_for(const build_id *b, const char *deck_sha, int64_t nlig, int64_t nmus)
{
    entry_header h;
    memset(&h, 0, sizeof h);
    memcpy(h.magic, MAGIC, sizeof MAGIC);
    h.version = ENTRY_VERSION;
    h.build_id_len = (uint32_t)b->len;
    memcpy(h.build_id, b->id, b->len);
    h.size_model = sizeof(nm_model);
    h.size_ligament = sizeof(nm_ligament);
    h.size_muscle = sizeof(nm_muscle);
    h.nlig = nlig;
    h.nmus = nmus;
    snprintf(h.deck_sha256, sizeof h.deck_sha256, "%s", deck_sha);
    return h;
}

/* the entry's file: dir/model-<deck path's hash>-<build and deck's hash>.bin, the first part
 * naming every entry of that deck path */
static void entry_name(const char *dir, const char *path, const build_id *b, const char *deck_sha,
                       char *out, size_t n, char prefix[32])
{
    char ph[65], kh[65];
    nm_model_sha256_hex(path, strlen(path), ph);
    size_t kl = b->len + 1 + strlen(path) + 1 + 64;
    unsigned char *key = malloc(kl);
    kh[0] = '\0';
    if (key) {
        memcpy(key, b->id, b->len);
        key[b->len] = 0;
        memcpy(key + b->len + 1, path, strlen(path) + 1);
        memcpy(key + b->len + 2 + strlen(path), deck_sha, 64);
        nm_model_sha256_hex(key, kl, kh);
        free(key);
    }
    snprintf(prefix, 32, "model-%.16s-", ph);
    snprintf(out, n, "%s/%s%.16s.bin", dir, prefix, kh);
}

/* a 64-bit checksum of n bytes: four lanes of multiply and xor-shift over 8-byte words, 32
 * bytes a round, the last round's words one to a lane and the last word padded with zeros; the
 * lanes folded at the end with n (some 8 GB/s; SHA-256 takes a tenth of a millisecond per
 * 100 KB here) */
static uint64_t checksum(const void *p, size_t n)
{
    const uint64_t K = 0x9e3779b97f4a7c15u;
    uint64_t h[4] = {1, 2, 3, 4};
    const unsigned char *c = p;
    size_t i = 0;
    for (; i + 32 <= n; i += 32)
        for (int l = 0; l < 4; l++) {
            uint64_t w;
            memcpy(&w, c + i + 8 * l, sizeof w);
            h[l] = (h[l] ^ w) * K;
            h[l] ^= h[l] >> 29;
        }
    for (int l = 0; i < n; i += 8, l++) { // fewer than 32 bytes left: at most four words
        uint64_t w = 0;
        memcpy(&w, c + i, n - i < 8 ? n - i : 8);
        h[l] = (h[l] ^ w) * K;
        h[l] ^= h[l] >> 29;
    }
    uint64_t r = n;
    for (int l = 0; l < 4; l++)
        r = (r ^ h[l]) * K;
    return r ^ (r >> 31);
}

/* n bytes of fd into p; 0 when it has fewer */
static int read_all(int fd, void *p, size_t n)
{
    unsigned char *c = p;
    while (n > 0) {
        ssize_t k = read(fd, c, n);
        if (k <= 0)
            return 0;
        c += k;
        n -= (size_t)k;
    }
    return 1;
}

/* the checksum of the file at path equals sha (hex) */
static int file_sha256_is(const char *path, const char *sha)
{
    char hex[65];
    return nm_model_sha256_file(path, hex) && strcmp(hex, sha) == 0;
}

/* the model of the entry in fd, or NULL when it is not a valid entry for this build, the deck
 * path and the deck text's checksum, or its muscle file has changed. Read straight into the
 * model's own allocations */
static nm_model *entry_model(int fd, const build_id *b, const char *path, const char *deck_sha)
{
    entry_header h;
    if (!read_all(fd, &h, sizeof h) || h.nlig < 0 || h.nlig > ELEMENTS_MAX || h.nmus < 0 ||
        h.nmus > ELEMENTS_MAX)
        return NULL;
    entry_header want = header_for(b, deck_sha, h.nlig, h.nmus); // every byte but the checksums
    memcpy(want.check, h.check, sizeof h.check);
    if (memcmp(&want, &h, sizeof h) != 0)
        return NULL;
    size_t lb = (size_t)h.nlig * sizeof(nm_ligament), mb = (size_t)h.nmus * sizeof(nm_muscle);
    nm_model *m = malloc(sizeof *m);
    if (!m)
        return NULL;
    int ok = read_all(fd, m, sizeof *m) && checksum(m, sizeof *m) == h.check[0];
    m->lig = NULL;
    m->mus = NULL;
    ok = ok && m->nlig == h.nlig && m->nmus == h.nmus &&
         strncmp(m->path, path, sizeof m->path) == 0 && strcmp(m->sha256, deck_sha) == 0 &&
         memchr(m->muscles_path, 0, sizeof m->muscles_path) != NULL &&
         memchr(m->muscles_sha256, 0, sizeof m->muscles_sha256) != NULL;
    if (ok && lb)
        ok = (m->lig = malloc(lb)) && read_all(fd, m->lig, lb) &&
             checksum(m->lig, lb) == h.check[1];
    if (ok && mb)
        ok = (m->mus = malloc(mb)) && read_all(fd, m->mus, mb) &&
             checksum(m->mus, mb) == h.check[2];
    unsigned char extra;
    ok = ok && read(fd, &extra, 1) == 0; // nothing after the muscles
    if (ok && m->muscles_path[0]) // the muscle file as it is now
        ok = file_sha256_is(m->muscles_path, m->muscles_sha256);
    if (!ok) {
        nm_model_free(m);
        return NULL;
    }
    return m;
}

typedef struct {
    char name[256];
    time_t mtime;
} dir_entry;

static int newer_first(const void *a, const void *b)
{
    time_t x = ((const dir_entry *)a)->mtime, y = ((const dir_entry *)b)->mtime;
    return (x < y) - (x > y);
}

/* the cache folder kept small when an entry (name) has been written: the other builds' entries
 * of its deck path (prefix) go, and of the rest only the ENTRIES_KEPT - 1 written last stay
 * beside it (decks come and go: a test's scratch copy, say) */
static void prune(const char *dir, const char *prefix, const char *name)
{
    DIR *d = opendir(dir);
    if (!d)
        return;
    const char *own = strrchr(name, '/') + 1;
    dir_entry *others = NULL;
    size_t n = 0, cap = 0;
    struct dirent *e;
    char path[PATH_MAX + 300];
    while ((e = readdir(d)) != NULL) {
        size_t k = strlen(e->d_name);
        if (strncmp(e->d_name, "model-", 6) != 0 || k >= sizeof others[0].name ||
            strcmp(e->d_name + k - 4, ".bin") != 0 || strcmp(e->d_name, own) == 0)
            continue;
        snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
        struct stat st;
        if (strncmp(e->d_name, prefix, strlen(prefix)) == 0 || stat(path, &st) != 0) {
            unlink(path);
            continue;
        }
        if (n == cap) {
            dir_entry *more = realloc(others, (cap = cap ? 2 * cap : 16) * sizeof *others);
            if (!more)
                break;
            others = more;
        }
        snprintf(others[n].name, sizeof others[n].name, "%s", e->d_name);
        others[n++].mtime = st.st_mtime;
    }
    closedir(d);
    if (n > ENTRIES_KEPT - 1) {
        qsort(others, n, sizeof *others, newer_first);
        for (size_t i = ENTRIES_KEPT - 1; i < n; i++) {
            snprintf(path, sizeof path, "%s/%s", dir, others[i].name);
            unlink(path);
        }
    }
    free(others);
}

/* m as the entry name (failures ignored: the cache is only a shortcut) */
static void write_entry(const char *dir, const char *name, const char *prefix, const nm_model *m,
                        const build_id *b)
{
    nm_error e;
    if (nm_mkdir_p(dir, &e) != NM_OK)
        return;
    size_t lb = (size_t)m->nlig * sizeof(nm_ligament), mb = (size_t)m->nmus * sizeof(nm_muscle);
    nm_model flat = *m;
    flat.lig = NULL;
    flat.mus = NULL;
    entry_header h = header_for(b, m->sha256, m->nlig, m->nmus);
    h.check[0] = checksum(&flat, sizeof flat);
    h.check[1] = checksum(m->lig, lb);
    h.check[2] = checksum(m->mus, mb);
    nm_atomic_file af; // renamed without a sync: a torn entry fails its checksums
    if (nm_atomic_open(&af, name, &e) != NM_OK)
        return;
    if (fwrite(&h, sizeof h, 1, af.fp) != 1 || fwrite(&flat, sizeof flat, 1, af.fp) != 1 ||
        (lb && fwrite(m->lig, lb, 1, af.fp) != 1) || (mb && fwrite(m->mus, mb, 1, af.fp) != 1)) {
        nm_atomic_abort(&af);
        return;
    }
    if (nm_atomic_close(&af, &e) != NM_OK) // removes the temporary file when it fails
        return;
    if (rename(af.tmp, af.path) != 0) {
        nm_atomic_abort(&af);
        return;
    }
    prune(dir, prefix, name);
}

nm_status nm_model_load_cached(const char *path, const char *dir, nm_model **model,
                               int *from_cache, nm_error *err)
{
    if (from_cache)
        *from_cache = 0;
    build_id b;
    if (!dir || !dir[0] || !path || !model || !executable_build_id(&b))
        return nm_model_load(path, model, err);
    *model = NULL;
    char deck_sha[65], name[PATH_MAX + 200], prefix[32];
    if (!nm_model_sha256_file(path, deck_sha)) // nm_model_load names the problem
        return nm_model_load(path, model, err);
    entry_name(dir, path, &b, deck_sha, name, sizeof name, prefix);
    int fd = open(name, O_RDONLY);
    if (fd >= 0) {
        *model = entry_model(fd, &b, path, deck_sha);
        close(fd);
    }
    if (*model) {
        if (from_cache)
            *from_cache = 1;
        return NM_OK;
    }
    nm_status st = nm_model_load(path, model, err);
    if (st == NM_OK) { // its entry named by the text it parsed (the file may have changed since)
        entry_name(dir, path, &b, (*model)->sha256, name, sizeof name, prefix);
        write_entry(dir, name, prefix, *model, &b);
    }
    return st;
}
