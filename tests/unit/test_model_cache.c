/* The cache of loaded models (src/model/cache.c): a model taken from the cache is the model
 * nm_model_load builds, to the last bit; an entry is used only for the same deck path, deck
 * text and muscle file, and a damaged, truncated or foreign entry is ignored (the deck then
 * loaded and the entry written anew); an unusable cache folder only means no cache. The deck
 * and muscle file are copies of neckmodel/ in a scratch folder, so the tests can change them. */
#include <fcntl.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "neckmon/model.h"
#include "nm_test.h"

typedef struct {
    char dir[64];       /* the scratch folder */
    char deck[128];     /* its copy of male50.json */
    char muscles[128];  /* and of the muscle file beside it */
    char cache[128];    /* the cache folder */
} fixture;

static void copy_file(const char *from, const char *to)
{
    char *text;
    size_t len;
    nm_error err;
    assert_int_equal(nm_read_file(from, (size_t)64 << 20, &text, &len, &err), NM_OK);
    FILE *f = fopen(to, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(text, 1, len, f), len);
    assert_int_equal(fclose(f), 0);
    free(text);
}

static int setup(void **state)
{
    fixture *f = calloc(1, sizeof *f);
    snprintf(f->dir, sizeof f->dir, "/tmp/nm_cache_XXXXXX");
    if (!f || !mkdtemp(f->dir))
        return -1;
    snprintf(f->deck, sizeof f->deck, "%s/male50.json", f->dir);
    snprintf(f->muscles, sizeof f->muscles, "%s/muscles_male50.json", f->dir);
    snprintf(f->cache, sizeof f->cache, "%s/cache", f->dir);
    copy_file("neckmodel/male50.json", f->deck);
    copy_file("neckmodel/muscles_male50.json", f->muscles);
    *state = f;
    return 0;
}

static int teardown(void **state)
{
    fixture *f = *state;
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf %s", f->dir);
    int rc = system(cmd);
    free(f);
    return rc == 0 ? 0 : -1;
}

// a and b the same model to the last bit (the struct but its two array pointers, the arrays)
static void assert_same_model(const nm_model *a, const nm_model *b)
{
    nm_model x = *a, y = *b;
    x.lig = y.lig = NULL;
    x.mus = y.mus = NULL;
    assert_int_equal(memcmp(&x, &y, sizeof x), 0);
    assert_int_equal(memcmp(a->lig, b->lig, (size_t)a->nlig * sizeof *a->lig), 0);
    assert_int_equal(memcmp(a->mus, b->mus, (size_t)a->nmus * sizeof *a->mus), 0);
}

// a load of the fixture's deck through the cache, expecting a hit or a miss; the model
static nm_model *load(const fixture *f, int expect_hit)
{
    nm_model *m = NULL;
    nm_error err;
    int hit = -1;
    assert_int_equal(nm_model_load_cached(f->deck, f->cache, &m, &hit, &err), NM_OK);
    assert_non_null(m);
    if (hit != expect_hit)
        fail_msg("expected a cache %s", expect_hit ? "hit" : "miss");
    return m;
}

static nm_model *load_plain(const fixture *f)
{
    nm_model *m = NULL;
    nm_error err;
    assert_int_equal(nm_model_load(f->deck, &m, &err), NM_OK);
    return m;
}

// the one entry in the cache folder (a test fails if there is not exactly one)
static void entry_path(const fixture *f, char *out, size_t n)
{
    char cmd[256];
    snprintf(cmd, sizeof cmd, "ls %s/model-*.bin", f->cache);
    FILE *p = popen(cmd, "r");
    assert_non_null(p);
    assert_non_null(fgets(out, (int)n, p));
    out[strcspn(out, "\n")] = '\0';
    char more[256];
    assert_null(fgets(more, sizeof more, p));
    pclose(p);
}

static long file_size(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 ? (long)st.st_size : -1;
}

// byte `at` of the file (negative: from its end) xor-ed with 0x40
static void flip_byte(const char *path, long at)
{
    FILE *fp = fopen(path, "r+b");
    assert_non_null(fp);
    assert_int_equal(fseek(fp, at, at < 0 ? SEEK_END : SEEK_SET), 0);
    long pos = ftell(fp);
    int c = fgetc(fp);
    assert_true(c != EOF);
    assert_int_equal(fseek(fp, pos, SEEK_SET), 0);
    fputc(c ^ 0x40, fp);
    assert_int_equal(fclose(fp), 0);
}

// the first occurrence of `from` in the file replaced by `to` (the same length)
static void edit_file(const char *path, const char *from, const char *to)
{
    char *text;
    size_t len;
    nm_error err;
    assert_int_equal(strlen(from), strlen(to));
    assert_int_equal(nm_read_file(path, (size_t)64 << 20, &text, &len, &err), NM_OK);
    char *p = strstr(text, from);
    assert_non_null(p);
    memcpy(p, to, strlen(to));
    FILE *fp = fopen(path, "wb");
    assert_non_null(fp);
    assert_int_equal(fwrite(text, 1, len, fp), len);
    assert_int_equal(fclose(fp), 0);
    free(text);
}

static void test_cache_hit_is_the_loaded_model(void **state)
{
    fixture *f = *state;
    nm_model *plain = load_plain(f), *first = load(f, 0), *again = load(f, 1), *third = load(f, 1);
    assert_same_model(plain, first);
    assert_same_model(plain, again);
    assert_same_model(plain, third);
    assert_true(again->nlig > 50 && again->nmus > 50); // the arrays came along
    assert_string_equal(again->sha256, plain->sha256);
    nm_model_free(plain);
    nm_model_free(first);
    nm_model_free(again);
    nm_model_free(third);
}

static void test_cache_ignores_damaged_entries(void **state)
{
    fixture *f = *state;
    nm_model *plain = load_plain(f);
    nm_model_free(load(f, 0));
    char entry[256];
    entry_path(f, entry, sizeof entry);
    long size = file_size(entry);
    // a byte of the header (the build ID, and the zeros after it), of the model, of the
    // ligaments, of the muscles, and the last byte of each of the three (75 ligaments of 200
    // bytes: their array's length is no multiple of the checksum's 32-byte rounds); then an
    // entry one byte short, one byte long
    long mus = (long)(plain->nmus * sizeof *plain->mus);
    long lig = (long)(plain->nlig * sizeof *plain->lig);
    long at[] = {20, 40, 2000, size - mus - 100, -10, size - mus - lig - 1, size - mus - 1, -1};
    for (size_t i = 0; i < sizeof at / sizeof *at; i++) {
        flip_byte(entry, at[i]);
        nm_model *m = load(f, 0); // damaged: loaded afresh, the entry written again
        assert_same_model(plain, m);
        nm_model_free(m);
        m = load(f, 1);
        assert_same_model(plain, m);
        nm_model_free(m);
    }
    assert_int_equal(truncate(entry, size - 1), 0);
    nm_model_free(load(f, 0));
    FILE *fp = fopen(entry, "ab");
    assert_non_null(fp);
    fputc('x', fp);
    fclose(fp);
    nm_model *m = load(f, 0);
    assert_same_model(plain, m);
    nm_model_free(m);
    nm_model_free(load(f, 1));
    nm_model_free(plain);
}

static void test_cache_follows_the_deck_and_muscle_file(void **state)
{
    fixture *f = *state;
    nm_model_free(load(f, 0));
    nm_model *before = load(f, 1);
    edit_file(f->muscles, "\"f_max\": 109.62", "\"f_max\": 209.62"); // the first muscle's
    nm_model *m = load(f, 0), *plain = load_plain(f);
    assert_same_model(plain, m);
    assert_true(m->mus[0].f_max == 209.62 && before->mus[0].f_max == 109.62);
    nm_model_free(m);
    m = load(f, 1);
    assert_same_model(plain, m);
    nm_model_free(m);
    nm_model_free(plain);
    edit_file(f->deck, "\"name\": \"male50\"", "\"name\": \"male51\"");
    m = load(f, 0);
    plain = load_plain(f);
    assert_same_model(plain, m);
    assert_string_equal(m->name, "male51");
    assert_string_not_equal(m->sha256, before->sha256);
    nm_model_free(m);
    nm_model_free(plain);
    nm_model_free(before);
}

static void test_cache_entries_per_deck_path(void **state)
{
    fixture *f = *state;
    nm_model_free(load(f, 0));
    char entry[256], stale[300], other[128];
    entry_path(f, entry, sizeof entry);
    // another build's entry of this deck path (the same name up to the last part) goes when
    // this build writes its own
    snprintf(stale, sizeof stale, "%.*s0123456789abcdef.bin", (int)(strrchr(entry, '-') + 1 - entry),
             entry);
    copy_file(entry, stale);
    assert_int_equal(unlink(entry), 0);
    nm_model_free(load(f, 0));
    assert_int_equal(access(stale, F_OK), -1);
    assert_int_equal(access(entry, F_OK), 0);
    // the same text at another path is another entry, loaded afresh (its own path inside)
    snprintf(other, sizeof other, "%s/copy.json", f->dir);
    copy_file(f->deck, other);
    nm_model *m = NULL;
    nm_error err;
    int hit = -1;
    assert_int_equal(nm_model_load_cached(other, f->cache, &m, &hit, &err), NM_OK);
    assert_int_equal(hit, 0);
    assert_string_equal(m->path, other);
    nm_model_free(m);
    assert_int_equal(nm_model_load_cached(other, f->cache, &m, &hit, &err), NM_OK);
    assert_int_equal(hit, 1);
    assert_string_equal(m->path, other);
    nm_model_free(m);
    nm_model_free(load(f, 1)); // the first deck's entry is still there
}

// the number of entries in the cache folder
static int count_entries(const fixture *f)
{
    char cmd[256];
    snprintf(cmd, sizeof cmd, "ls %s | grep -c '^model-.*\\.bin$'", f->cache);
    FILE *p = popen(cmd, "r");
    assert_non_null(p);
    int n = -1;
    assert_int_equal(fscanf(p, "%d", &n), 1);
    pclose(p);
    return n;
}

static void test_cache_keeps_the_32_newest_entries(void **state)
{
    fixture *f = *state;
    nm_model_free(load(f, 0)); // makes the folder
    char entry[256];
    entry_path(f, entry, sizeof entry);
    assert_int_equal(unlink(entry), 0);
    for (int i = 0; i < 40; i++) { // other decks' entries, entry i written i hours ago
        char fake[256];
        snprintf(fake, sizeof fake, "%s/model-%016d-0000000000000000.bin", f->cache, i);
        FILE *fp = fopen(fake, "w");
        assert_non_null(fp);
        fclose(fp);
        struct timespec t[2];
        clock_gettime(CLOCK_REALTIME, &t[0]);
        t[0].tv_sec -= 3600 * i;
        t[1] = t[0];
        assert_int_equal(utimensat(AT_FDCWD, fake, t, 0), 0);
    }
    nm_model_free(load(f, 0)); // writes its entry: 31 of the others stay, the newest
    assert_int_equal(count_entries(f), 32);
    char path[256];
    snprintf(path, sizeof path, "%s/model-%016d-0000000000000000.bin", f->cache, 30);
    assert_int_equal(access(path, F_OK), 0);
    snprintf(path, sizeof path, "%s/model-%016d-0000000000000000.bin", f->cache, 31);
    assert_int_equal(access(path, F_OK), -1);
    nm_model_free(load(f, 1));
}

static void test_cache_unusable_folder_means_no_cache(void **state)
{
    fixture *f = *state;
    nm_model *plain = load_plain(f);
    FILE *fp = fopen(f->cache, "w"); // a file where the folder would be
    assert_non_null(fp);
    fclose(fp);
    for (int i = 0; i < 2; i++) {
        nm_model *m = load(f, 0);
        assert_same_model(plain, m);
        nm_model_free(m);
    }
    nm_model *m = NULL;
    nm_error err;
    int hit = -1;
    assert_int_equal(nm_model_load_cached(f->deck, NULL, &m, &hit, &err), NM_OK); // no folder
    assert_int_equal(hit, 0);
    assert_same_model(plain, m);
    nm_model_free(m);
    nm_status plain_st = nm_model_load("/nonexistent/deck.json", &m, &err);
    assert_int_not_equal(plain_st, NM_OK);
    assert_int_equal(nm_model_load_cached("/nonexistent/deck.json", f->dir, &m, &hit, &err),
                     plain_st); // the deck's own errors as without a cache
    assert_null(m);
    nm_model_free(plain);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_cache_hit_is_the_loaded_model, setup, teardown),
        cmocka_unit_test_setup_teardown(test_cache_ignores_damaged_entries, setup, teardown),
        cmocka_unit_test_setup_teardown(test_cache_follows_the_deck_and_muscle_file, setup,
                                        teardown),
        cmocka_unit_test_setup_teardown(test_cache_entries_per_deck_path, setup, teardown),
        cmocka_unit_test_setup_teardown(test_cache_keeps_the_32_newest_entries, setup, teardown),
        cmocka_unit_test_setup_teardown(test_cache_unusable_folder_means_no_cache, setup,
                                        teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
