/* neckmon html: report.html, one self-contained page of a run (DESIGN.md "Reports").
 *
 * Inline CSS and SVG, no network: nothing in the page is loaded from anywhere. Sections (their
 * element ids): summary, criteria (a table of every dummy criterion with its limit and
 * pass/fail, and the neck verdict of the injury assessment when the report has one), pulses
 * (the input channels of T1, the head and the sled by role, grouped by quantity, in report
 * units), head (pitch relative to T1 and displacement, the model beside the measured head
 * where the input has head.ry / head.x / head.z), strain-histories (the six worst ligaments,
 * each with its limits), peak-strains (every ligament's peak strain as a bar, grouped by level,
 * with its limit marks), nij (Nij and Nkm over time, and the path in the Fz-My_oc plane with
 * the Nij = 1 envelope of the intercepts used), spine (a sagittal stick figure of the column at
 * the start, at peak head flexion or extension and at the first rupture), ligament-table and
 * warnings. Every axis names its quantity and unit.
 *
 * What comes from where: peak strains and every time history from the record (the numbers the
 * run computed); the verdicts, limits and probabilities from the report object (report.json's
 * content), matched to the model's ligaments by name: ligaments[i].verdict,
 * .p_subcatastrophic, .p_catastrophic, .physiological_strain_pct,
 * .limits.{subcatastrophic,catastrophic}.threshold when its .unit is "%", and
 * .first_crossing.catastrophic.time_s; the summary from "neck" (worst_verdict,
 * p_catastrophic_max, n_past_subcatastrophic). Without them (no injury assessment) the page
 * draws the strains alone and says "limits not available", and the stick figure's rupture
 * instant is the first sample where a ligament reaches the deck's own failure strain e_fail.
 * Nij, Nkm and the neck loads come from the criteria result's histories (computed with
 * nm_criteria_options.keep_histories); without them the page says so.
 *
 * A small script at the end of the page checks that every plot has drawn (a non-empty
 * bounding box) and sets the html element's data-nm-check attribute to "ok N" (N plots), or to
 * the error; the browser test reads it. */
#ifndef NECKMON_HTML_H
#define NECKMON_HTML_H

#include <stdio.h>

#include "neckmon/channel.h"
#include "neckmon/core.h"
#include "neckmon/criteria.h"
#include "neckmon/model.h"
#include "neckmon/report.h"

struct cJSON;

/* what one page is made from; set and crit may be NULL */
typedef struct {
    const struct cJSON *report;       /* the finished report object */
    const nm_run_record *rec;         /* at least one sample */
    const nm_model *model;
    const nm_chset *set;              /* the input channels as read */
    const nm_criteria_result *crit;   /* the dummy criteria (with histories when kept) */
} nm_html_sources;

/* the page onto fp; NM_ERR_USAGE for missing sources, NM_ERR_IO if a write failed */
nm_status nm_html_print(const nm_html_sources *src, FILE *fp, nm_error *err);

/* the page written atomically to path */
nm_status nm_html_write(const nm_html_sources *src, const char *path, nm_error *err);
/* the page into af's temporary file beside path, closed by nm_atomic_close, for
 * nm_atomic_place_all */
nm_status nm_html_write_unsynced(const nm_html_sources *src, const char *path,
                                 nm_atomic_file *af, nm_error *err);

/* s onto fp with & < > " escaped, for HTML text and attribute values (s may be NULL) */
void nm_html_escape(FILE *fp, const char *s);
/* the entity that stands for c in HTML text and attribute values ("&amp;" for '&' ...), NULL
 * when c stands for itself */
const char *nm_html_entity(char c);

#endif
