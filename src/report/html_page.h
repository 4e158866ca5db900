/* The page of report.html as its sections see it (private to src/report): the sources, each
 * ligament's numbers matched between the record and the report, the scratch space of the plots,
 * and the helpers html.c gives the plot sections of html_plots.c. */
#ifndef NM_REPORT_HTML_PAGE_H
#define NM_REPORT_HTML_PAGE_H

#include "neckmon/html.h"
#include "report/svg.h"

struct cJSON;

typedef struct {
    double peak, t_peak;         /* strain (1) and s, from the record */
    const char *verdict;         /* the report's, NULL if none */
    double lim_pct[SVG_NMARKS];  /* physiological, sub-catastrophic, catastrophic strain, %; NAN */
    double p_sub, p_cat;         /* probabilities (0..1); NAN */
    double t_rupture;            /* the first catastrophic crossing, s; NAN */
} html_lig;

typedef struct {
    svg_buf out;                 /* the page as it is made */
    const nm_html_sources *src;
    const nm_run_record *rec;
    const nm_model *m;
    html_lig *lig;
    int have_limits, have_verdicts;
    double *t_ms;                /* the record's times, ms */
    double *arena;               /* scratch for the plots' numbers, reset per plot */
    size_t cap, used;
    int nplots;
    char id[32];                 /* the id of the plot being made */
} html_page;

/* the verdicts of the injury assessment, from the mildest */
#define HTML_N_VERDICTS 4
extern const char *const html_verdicts[HTML_N_VERDICTS];

/* what a section says where the report has no ligament limits */
#define HTML_NO_LIMITS                                                                   \
    "Limits not available: the report carries no ligament failure limits (no injury "   \
    "assessment), so the strains are drawn alone."

/* a plot's numbers outgrew the scratch space (sized up front: a broken invariant) */
#define HTML_ERR_SCRATCH NM_ERR_INTERNAL

/* the item at a dotted path ("criteria.nij.max") under o, NULL if absent; its number (NAN if
 * not a number) or string (NULL if not a string) */
const struct cJSON *html_jget(const struct cJSON *o, const char *path);
double html_jnum(const struct cJSON *o, const char *path);
const char *html_jstr(const struct cJSON *o, const char *path);

/* n doubles of the plot scratch space; NULL when it is spent */
double *html_take(html_page *pg, size_t n);
/* the next plot's id ("prefix-N"); empties the scratch space for it */
const char *html_next_id(html_page *pg, const char *prefix);
/* the index of a verdict in html_verdicts, -1 for NULL or an unknown one */
int html_verdict_rank(const char *v);

/* <section id><h2>title</h2> ... </section>, and an escaped paragraph of notes */
void html_section(html_page *pg, const char *id, const char *title);
void html_section_end(html_page *pg);
void html_note(html_page *pg, const char *text);

/* the plot sections (html_plots.c), in the page's order; HTML_ERR_SCRATCH is the only failure */
nm_status html_pulses(html_page *pg);
nm_status html_head(html_page *pg);
nm_status html_strains(html_page *pg);
nm_status html_peaks(html_page *pg);
nm_status html_nij(html_page *pg);
nm_status html_spine(html_page *pg);

#endif
