/* report.html (src/report/html.c) and its SVG plotter (src/report/svg.c).
 *
 * The page is made from the male50 deck, a made-up record whose every strain is known, a small
 * channel set with upper-neck loads (so the criteria have Nij histories) and a report object
 * built here; it is rendered into memory and read back as text: its sections, balanced tags,
 * no reference to the network, axis labels with units, the bar of a ligament equal to the
 * record's peak, limits and verdicts drawn when the report has them and "limits not available"
 * when it has not. The plotter's thinning is checked on its own: extremes kept, points bounded
 * by the pixels; and its buffer: its own "%.1f" writes what printf writes, ties included. */
#include <cjson/cJSON.h>
#include <math.h>
#include <unistd.h>

#include "neckmon/criteria.h"
#include "neckmon/html.h"
#include "neckmon/model.h"
#include "neckmon/report.h"
#include "nm_test.h"
#include "report/svg.h"

#define PI 3.14159265358979323846
#define NS 200          /* record samples, 1 ms apart */
#define NCH 2000        /* channel samples, 0.1 ms apart */
#define LIG 7           /* the ligament whose bar is checked */

typedef struct {
    nm_model *m;
    nm_run_record rec;
    nm_chset set;
    nm_criteria_tables tab;
    nm_criteria_result cr;
    cJSON *report;
    char dir[64];
} fixture;

// sample k: bodies at their neutral centres moving forward 0.5 mm per sample, the head pitching
// forward (flexion) by 0.005 k rad; ligament i strained 0.002 (i + 1) sin(pi k / NS) + a spike
static void fill_record(fixture *f)
{
    nm_run_record *r = &f->rec;
    for (size_t k = 0; k < NS; k++) {
        r->t[k] = 0.001 * (double)k;
        for (int b = 0; b < NM_NBODY; b++) {
            double a = b == NM_BODY_HEAD ? -0.005 * (double)k : 0.0, *q = &r->quat[(k * NM_NBODY + b) * 4];
            for (int i = 0; i < 3; i++)
                r->pos[(k * NM_NBODY + b) * 3 + i] = f->m->body[b].com0[i] + (i == 0 ? 5e-4 * (double)k : 0);
            q[0] = cos(a / 2);
            q[2] = sin(a / 2);
        }
        for (int i = 0; i < r->nlig; i++)
            r->strain[k * (size_t)r->nlig + (size_t)i] = 0.002 * (i + 1) * sin(PI * (double)k / NS);
    }
    r->strain[37 * (size_t)r->nlig + 3] = 0.9; /* a one-sample spike on ligament 3 */
    r->n = NS;
}

// t1.ax, head.ry and head.x, and the upper-neck loads of a Hybrid III
static void fill_channels(fixture *f)
{
    static const char *const ROLE[6] = {"t1.ax", "head.ry", "head.x", "neckup.fx", "neckup.fz", "neckup.my"};
    static const char *const UNIT[6] = {"m/s^2", "rad", "m", "N", "N", "N m"};
    nm_chset_init(&f->set);
    for (int c = 0; c < 6; c++) {
        nm_test_add_channel(&f->set, ROLE[c], NULL, UNIT[c], 0.0, 1e-4, NCH, 0, c == 2 ? 1 : 0);
        snprintf(f->set.ch[c].role, sizeof f->set.ch[c].role, "%s", ROLE[c]);
    }
    snprintf(f->set.dummy, sizeof f->set.dummy, "H3");
}

// the report object as report.json has it (the parts the page reads)
static cJSON *make_report(const fixture *f)
{
    cJSON *r = cJSON_CreateObject();
    cJSON *in = cJSON_AddObjectToObject(r, "input");
    cJSON_AddStringToObject(in, "file", "tests/made_up_test.csv");
    cJSON_AddStringToObject(in, "format", "csv");
    cJSON_AddStringToObject(in, "dummy", "H3");
    cJSON_AddStringToObject(r, "mode", "t1");
    cJSON *hd = cJSON_AddObjectToObject(r, "head");
    cJSON_AddNumberToObject(hd, "peak_flexion_deg", 0.005 * (NS - 1) * 180 / PI);
    cJSON_AddNumberToObject(hd, "t_peak_flexion_s", 0.001 * (NS - 1));
    cJSON_AddNumberToObject(hd, "peak_extension_deg", 0.0);
    cJSON_AddNumberToObject(hd, "t_peak_extension_s", 0.0);
    cJSON_AddItemToObject(r, "criteria", nm_criteria_json(&f->cr, &f->tab));
    cJSON *lig = cJSON_AddArrayToObject(r, "ligaments");
    for (int i = 0; i < f->m->nlig; i++) {
        cJSON *o = cJSON_CreateObject();
        cJSON_AddStringToObject(o, "name", f->m->lig[i].name);
        cJSON_AddItemToArray(lig, o);
    }
    cJSON *w = cJSON_AddArrayToObject(r, "warnings");
    cJSON_AddItemToArray(w, cJSON_CreateString("a <warning> & \"more\""));
    return r;
}

static int setup(void **state)
{
    fixture *f = calloc(1, sizeof *f);
    nm_error err;
    if (nm_model_load("neckmodel/male50.json", &f->m, &err) != NM_OK ||
        nm_run_record_alloc(&f->rec, f->m, NS, &err) != NM_OK ||
        nm_criteria_tables_load("injury/nij.json", &f->tab, &err) != NM_OK)
        return -1;
    fill_record(f);
    fill_channels(f);
    nm_criteria_options o;
    nm_criteria_options_default(&o);
    o.filter = NM_CRIT_FILTER_NONE;
    o.keep_histories = 1;
    if (nm_criteria_compute(&f->set, &f->tab, &o, &f->cr, &err) != NM_OK)
        return -1;
    f->report = make_report(f);
    snprintf(f->dir, sizeof f->dir, "/tmp/nm_test_html_XXXXXX");
    if (!mkdtemp(f->dir))
        return -1;
    *state = f;
    return 0;
}

static int teardown(void **state)
{
    fixture *f = *state;
    char p[128];
    snprintf(p, sizeof p, "%s/report.html", f->dir);
    unlink(p);
    rmdir(f->dir);
    cJSON_Delete(f->report);
    nm_criteria_result_free(&f->cr);
    nm_criteria_tables_free(&f->tab);
    nm_chset_free(&f->set);
    nm_run_record_free(&f->rec);
    nm_model_free(f->m);
    free(f);
    return 0;
}

// the page in memory (caller frees)
static char *render(const fixture *f)
{
    char *buf = NULL;
    size_t len = 0;
    FILE *fp = open_memstream(&buf, &len);
    assert_non_null(fp);
    nm_html_sources src = {f->report, &f->rec, f->m, &f->set, &f->cr};
    nm_error err;
    nm_error_clear(&err);
    nm_assert_ok(nm_html_print(&src, fp, &err), &err);
    fclose(fp);
    return buf;
}

static size_t count(const char *s, const char *needle)
{
    size_t n = 0;
    for (const char *p = strstr(s, needle); p; p = strstr(p + 1, needle))
        n++;
    return n;
}

/* ---------------------------------------------------------------- the page */

static void test_page_has_every_section_and_balanced_tags(void **state)
{
    char *page = render(*state);
    static const char *const IDS[] = {"summary", "criteria", "pulses", "head", "strain-histories",
                                      "peak-strains", "nij", "spine", "ligament-table", "warnings"};
    for (size_t i = 0; i < sizeof IDS / sizeof IDS[0]; i++) {
        char id[64];
        snprintf(id, sizeof id, "<section id=\"%s\">", IDS[i]);
        if (!strstr(page, id))
            fail_msg("no section %s", id);
    }
    assert_int_equal(count(page, "<svg "), count(page, "</svg>"));
    assert_int_equal(count(page, "<section "), count(page, "</section>"));
    assert_int_equal(count(page, "<table>"), count(page, "</table>"));
    // pulses (3 quantities of the 3 pulse channels), 2 head, 6 strains, bars, 3 Nij, spine
    assert_int_equal(count(page, "class=\"plot\""), 3 + 2 + 6 + 1 + 3 + 1);
    assert_non_null(strstr(page, "data-nm-check=\"pending\""));
    assert_non_null(strstr(page, "</html>\n"));
    free(page);
}

static void test_page_loads_nothing_from_the_network(void **state)
{
    char *page = render(*state);
    assert_null(strstr(page, "http://"));
    assert_null(strstr(page, "https://"));
    assert_null(strstr(page, " src="));
    assert_null(strstr(page, "<link"));
    assert_null(strstr(page, "<img"));
    // every href is an anchor in the page
    for (const char *p = strstr(page, "href=\""); p; p = strstr(p + 1, "href=\""))
        assert_int_equal(p[6], '#');
    free(page);
}

static void test_axes_are_labelled_with_units(void **state)
{
    char *page = render(*state);
    static const char *const LABELS[] = {
        "time [ms]", "acceleration [g]", "angle [deg]", "displacement [mm]",
        "pitch [deg] (+ extension, - flexion)", "strain [%]", "peak strain [%]", "Nij, Nkm [1]",
        "My_oc [N m] (+ flexion, - extension)", "Fz [N] (+ tension, - compression)",
        "x, forward [mm]", "up, -z [mm]"};
    for (size_t i = 0; i < sizeof LABELS / sizeof LABELS[0]; i++)
        if (!strstr(page, LABELS[i]))
            fail_msg("no axis label '%s'", LABELS[i]);
    free(page);
}

static void test_bar_of_a_ligament_equals_the_record_peak(void **state)
{
    fixture *f = *state;
    char *page = render(f);
    double e, t, force;
    nm_run_ligament_peak(&f->rec, LIG, &e, &t, &force);
    char key[96];
    snprintf(key, sizeof key, "<title>%s: peak strain ", f->m->lig[LIG].name);
    const char *p = strstr(page, key);
    assert_non_null(p);
    double pct = NAN, ms = NAN;
    assert_int_equal(sscanf(p + strlen(key), "%lf %% at %lf ms", &pct, &ms), 2);
    // 0.002 (LIG + 1) sin(pi k / NS) peaks at k = NS / 2: 1.6 % at 100 ms
    nm_assert_near(pct, 100 * e, 0.05);
    nm_assert_near(pct, 100 * 0.002 * (LIG + 1), 0.05);
    nm_assert_near(ms, 1e3 * t, 0.05);
    nm_assert_near(ms, 100.0, 0.05);
    // the spike of ligament 3 is its peak, in the bar and in the ligament table
    snprintf(key, sizeof key, "<title>%s: peak strain 90.0 %% at 37.0 ms", f->m->lig[3].name);
    assert_non_null(strstr(page, key));
    free(page);
}

static void test_without_limits_the_page_says_limits_not_available(void **state)
{
    char *page = render(*state);
    assert_non_null(strstr(page, "limits not available"));
    assert_non_null(strstr(page, "Limits not available"));
    assert_null(strstr(page, "catastrophic limit</text>"));
    // the stick figure's rupture falls back on the deck's failure strain: none reaches it here
    assert_non_null(strstr(page, "No ligament reached the deck's failure strain"));
    free(page);
}

// give a ligament a verdict, limits of 20, 35 and 80 % and a first catastrophic crossing, as
// the injury assessment writes them into the report
static void add_limits(fixture *f, int lig, const char *verdict, double t_cat)
{
    cJSON *e = cJSON_GetArrayItem(cJSON_GetObjectItem(f->report, "ligaments"), lig);
    cJSON_AddStringToObject(e, "verdict", verdict);
    cJSON_AddNumberToObject(e, "p_subcatastrophic", 0.75);
    cJSON_AddNumberToObject(e, "p_catastrophic", 0.25);
    cJSON_AddNumberToObject(e, "physiological_strain_pct", 20.0);
    cJSON *lim = cJSON_AddObjectToObject(e, "limits");
    static const char *const K[2] = {"subcatastrophic", "catastrophic"};
    for (int k = 0; k < 2; k++) {
        cJSON *l = cJSON_AddObjectToObject(lim, K[k]);
        cJSON_AddStringToObject(l, "unit", "%");
        cJSON_AddNumberToObject(l, "threshold", k ? 80.0 : 35.0);
    }
    cJSON *x = cJSON_AddObjectToObject(cJSON_AddObjectToObject(e, "first_crossing"), "catastrophic");
    cJSON_AddNumberToObject(x, "time_s", t_cat);
}

static void test_limits_and_verdicts_from_the_report_are_drawn(void **state)
{
    fixture *f = *state;
    add_limits(f, 3, "ruptured", 0.037);
    cJSON *neck = cJSON_AddObjectToObject(f->report, "neck");
    cJSON_AddStringToObject(neck, "worst_verdict", "ruptured");
    cJSON_AddNumberToObject(neck, "p_catastrophic_max", 0.25);
    cJSON_AddNumberToObject(neck, "n_past_subcatastrophic", 1);
    char *page = render(f);
    assert_null(strstr(page, "imits not available"));
    // the ruptured ligament is the first strain history, with its three limits
    const char *first = strstr(page, "<svg id=\"strain-");
    assert_non_null(first);
    char title[96];
    snprintf(title, sizeof title, "<title>%s (ruptured)</title>", f->m->lig[3].name);
    assert_ptr_equal(strstr(first, "<title>"), strstr(page, title));
    assert_non_null(strstr(first, ">physiological 20.0 %</text>"));
    assert_non_null(strstr(first, ">sub-catastrophic 35.0 %</text>"));
    assert_non_null(strstr(first, ">catastrophic 80.0 %</text>"));
    // its bar is red, with the limit marks and their legend
    assert_non_null(strstr(page, "fill=\"#c62828\"><title>"));
    assert_non_null(strstr(page, ">catastrophic limit</text>"));
    // the stick figure shows the first rupture at 37 ms, the criteria table the neck verdict
    snprintf(title, sizeof title, "first rupture: %s past its catastrophic limit (37.0 ms)", f->m->lig[3].name);
    assert_non_null(strstr(page, title));
    assert_non_null(strstr(page, "<td class=\"fail\">ruptured</td>"));
    free(page);
}

static void test_report_text_is_escaped(void **state)
{
    char *page = render(*state);
    assert_non_null(strstr(page, "a &lt;warning&gt; &amp; &quot;more&quot;"));
    assert_null(strstr(page, "<warning>"));
    free(page);
}

static void test_write_is_atomic_and_refuses_bad_sources(void **state)
{
    fixture *f = *state;
    char path[128];
    snprintf(path, sizeof path, "%s/report.html", f->dir);
    nm_html_sources src = {f->report, &f->rec, f->m, &f->set, &f->cr};
    nm_error err;
    nm_error_clear(&err);
    nm_assert_ok(nm_html_write(&src, path, &err), &err);
    char *text = NULL;
    size_t len = 0;
    nm_assert_ok(nm_read_file(path, 10u << 20, &text, &len, &err), &err);
    char *mem = render(f);
    assert_int_equal(len, strlen(mem));
    assert_memory_equal(text, mem, len);
    free(text);
    free(mem);
    // nothing but the page in the folder
    DIR *d = opendir(f->dir);
    struct dirent *e;
    int files = 0;
    while ((e = readdir(d)))
        files += e->d_name[0] != '.';
    closedir(d);
    assert_int_equal(files, 1);
    assert_int_equal(nm_html_write(&src, "/nonexistent_dir/report.html", &err), NM_ERR_IO);
    nm_html_sources none = {NULL, &f->rec, f->m, NULL, NULL};
    assert_int_equal(nm_html_print(&none, stdout, &err), NM_ERR_USAGE);
    // the page without channels and criteria still draws, and says what it lacks
    nm_html_sources bare = {f->report, &f->rec, f->m, NULL, NULL};
    char *bare_page = NULL;
    FILE *fp = open_memstream(&bare_page, &len);
    nm_assert_ok(nm_html_print(&bare, fp, &err), &err);
    fclose(fp);
    assert_non_null(strstr(bare_page, "no input channels given to the page"));
    assert_non_null(strstr(bare_page, "Nij time history not available"));
    free(bare_page);
}

/* ---------------------------------------------------------------- the plotter */

// the points of the first polyline in s, px
static size_t polyline_points(const char *s, double *x, double *y, size_t max)
{
    const char *p = strstr(s, " points=\"");
    assert_non_null(p);
    p += 9;
    size_t n = 0;
    int used;
    while (n < max && sscanf(p, "%lf,%lf %n", &x[n], &y[n], &used) == 2) {
        p += used;
        n++;
    }
    return n;
}

// the svg of one series into *out (caller frees)
static void plot_to_text(const svg_axes *ax, const svg_series *s, char **out)
{
    svg_buf b = {0};
    svg_plot(&b, ax, s, 1, NULL, 0);
    assert_false(b.nomem);
    assert_non_null(b.s);
    *out = b.s;
}

static void test_thinning_keeps_a_one_sample_spike_and_four_points_a_column(void **state)
{
    (void)state;
    enum { N = 100000 };
    double *x = malloc(N * sizeof *x), *y = malloc(N * sizeof *y);
    for (size_t i = 0; i < N; i++) {
        x[i] = (double)i;
        y[i] = 0.5 + 0.1 * sin(0.001 * (double)i);
    }
    y[31337] = 1.0;
    y[77777] = 0.0;
    svg_axes ax = {"t", "spike", "i [1]", "y [1]", 600, 300, 0, N - 1, 0, 1, 0, 0};
    svg_series s = {x, y, N, "y", "#000", SVG_SOLID, 0, 0};
    char *svg = NULL;
    plot_to_text(&ax, &s, &svg);
    double *px = malloc(N * sizeof *px), *py = malloc(N * sizeof *py);
    size_t n = polyline_points(svg, px, py, N);
    // plot area: 600 - 66 - 18 = 516 px wide, from y = 30 (value 1) to 256 (value 0)
    assert_true(n <= 4 * 517);
    assert_true(n > 516);
    double top = INFINITY, bottom = -INFINITY;
    for (size_t i = 0; i < n; i++) {
        top = fmin(top, py[i]);
        bottom = fmax(bottom, py[i]);
        if (i)
            assert_true(px[i] >= px[i - 1]);
    }
    nm_assert_near(top, 30.0, 0.05);
    nm_assert_near(bottom, 30.0 + 226.0, 0.05);
    free(svg);
    free(px);
    free(py);
    free(x);
    free(y);
}

static void test_thinning_of_a_trajectory_keeps_points_apart(void **state)
{
    (void)state;
    enum { N = 50000 };
    double *x = malloc(N * sizeof *x), *y = malloc(N * sizeof *y);
    for (size_t i = 0; i < N; i++) {
        x[i] = cos(2 * PI * (double)i / (N - 1));
        y[i] = sin(2 * PI * (double)i / (N - 1));
    }
    svg_axes ax = {"c", "circle", "x [m]", "y [m]", 400, 400, NAN, NAN, NAN, NAN, 1, 1};
    svg_series s = {x, y, N, NULL, "#000", SVG_SOLID, 0, 0};
    char *svg = NULL;
    plot_to_text(&ax, &s, &svg);
    double *px = malloc(N * sizeof *px), *py = malloc(N * sizeof *py);
    size_t n = polyline_points(svg, px, py, N);
    // a circle of diameter < 400 px: at most its circumference / 0.7 px points, and closed
    assert_true(n < (size_t)(PI * 400 / 0.7));
    assert_true(n > 100);
    nm_assert_near(px[0], px[n - 1], 0.05);
    nm_assert_near(py[0], py[n - 1], 0.05);
    for (size_t i = 1; i + 1 < n; i++)
        assert_true(hypot(px[i] - px[i - 1], py[i] - py[i - 1]) >= 0.7 - 0.1);
    // equal scales: the circle is as wide as it is tall on the screen
    double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
    for (size_t i = 0; i < n; i++) {
        x0 = fmin(x0, px[i]);
        x1 = fmax(x1, px[i]);
        y0 = fmin(y0, py[i]);
        y1 = fmax(y1, py[i]);
    }
    nm_assert_near(x1 - x0, y1 - y0, 1.0);
    free(svg);
    free(px);
    free(py);
    free(x);
    free(y);
}

/* ---------------------------------------------------------------- the buffer */

// svg_fmt's "%.1f" against printf's for v, -v and the neighbours of v
static void assert_tenths_as_printf(double v)
{
    const double w[4] = {v, -v, nextafter(v, INFINITY), nextafter(v, -INFINITY)};
    for (int k = 0; k < 4; k++) {
        char want[1200]; /* three numbers of up to 310 digits */
        snprintf(want, sizeof want, "<%.1f|%.1f,%.1f >", w[k], w[k], 0.5 * w[k]);
        svg_buf b = {0};
        svg_fmt(&b, "<%.1f|%.1f,%.1f >", w[k], w[k], 0.5 * w[k]);
        assert_false(b.nomem);
        if (strcmp(b.s, want) != 0)
            fail_msg("%.17g: svg_fmt wrote %s, printf %s", w[k], b.s, want);
        svg_buf_free(&b);
    }
}

static void test_fast_tenths_write_what_printf_writes(void **state)
{
    (void)state;
    // ties and near ties of the rounding (half to even on the exact binary value), signed
    // zeros, the rounding to a new digit, the edge of the fast path, and what is not a number
    static const double EDGE[] = {0.0, 0.05, 0.15, 0.25, 0.35, 0.45, 0.04, 0.95, 9.95, 99.95,
                                  2.5, 1.25, 0.125, 1e-300, 0.0499999999, 123.45, 1234.5678,
                                  999999.95, 99999999.95, 1e8, 1e9, 1e10, 4.2e17, 1e300,
                                  INFINITY, NAN};
    for (size_t i = 0; i < sizeof EDGE / sizeof EDGE[0]; i++)
        assert_tenths_as_printf(EDGE[i]);
    // pixel coordinates and others: every quarter of a tenth up to 2000 px, and random ones
    for (int i = 0; i <= 80000; i++)
        assert_tenths_as_printf(0.025 * i);
    unsigned seed = 12345;
    for (int i = 0; i < 200000; i++) {
        seed = seed * 1103515245u + 12345u;
        double u = (double)(seed >> 8) / (double)(1u << 24);
        assert_tenths_as_printf(pow(10.0, 12.0 * u - 4.0));
    }
}

static void test_buffer_grows_and_formats_text(void **state)
{
    (void)state;
    enum { N = 50000 };
    svg_buf b = {0};
    for (int i = 0; i < N; i++)
        svg_fmt(&b, "<a id=\"%s\" n=\"%d\" c=\"%c\">%%</a>", "x&y", i - N / 2, 'q');
    svg_printf(&b, "[%5.2e|%-4s]", 12345.678, "ab");
    svg_escape(&b, "a<b>&\"c\"");
    assert_false(b.nomem);
    assert_int_equal(b.len, strlen(b.s));
    char line[96];
    size_t at = 0;
    for (int i = 0; i < N; i++) {
        int n = snprintf(line, sizeof line, "<a id=\"%s\" n=\"%d\" c=\"%c\">%%</a>", "x&y",
                         i - N / 2, 'q');
        assert_memory_equal(b.s + at, line, (size_t)n);
        at += (size_t)n;
    }
    assert_string_equal(b.s + at, "[1.23e+04|ab  ]a&lt;b&gt;&amp;&quot;c&quot;");
    svg_buf_free(&b);
    assert_null(b.s);
    assert_int_equal(b.len, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_page_has_every_section_and_balanced_tags, setup, teardown),
        cmocka_unit_test_setup_teardown(test_page_loads_nothing_from_the_network, setup, teardown),
        cmocka_unit_test_setup_teardown(test_axes_are_labelled_with_units, setup, teardown),
        cmocka_unit_test_setup_teardown(test_bar_of_a_ligament_equals_the_record_peak, setup, teardown),
        cmocka_unit_test_setup_teardown(test_without_limits_the_page_says_limits_not_available, setup, teardown),
        cmocka_unit_test_setup_teardown(test_limits_and_verdicts_from_the_report_are_drawn, setup, teardown),
        cmocka_unit_test_setup_teardown(test_report_text_is_escaped, setup, teardown),
        cmocka_unit_test_setup_teardown(test_write_is_atomic_and_refuses_bad_sources, setup, teardown),
        cmocka_unit_test(test_thinning_keeps_a_one_sample_spike_and_four_points_a_column),
        cmocka_unit_test(test_thinning_of_a_trajectory_keeps_points_apart),
        cmocka_unit_test(test_fast_tenths_write_what_printf_writes),
        cmocka_unit_test(test_buffer_grows_and_formats_text),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
