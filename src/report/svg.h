/* A small SVG plotter for report.html (private to src/report): a line or x-y plot with axes,
 * ticks, axis labels (with their units), reference rules and a legend; and a bar chart whose
 * bars are grouped (by level) and carry limit marks. Every plot of the page goes through these
 * two functions.
 *
 * Long series are thinned to what the screen can show. A run of points whose x never decreases
 * (a time history) keeps, per pixel column, its first, lowest, highest and last point, in their
 * order (the "M4" reduction: the drawn line is the same as with every point); any other run (an
 * x-y trajectory) keeps a point once it lies 0.7 px or more from the last point kept. A NAN in
 * x or y breaks the line. Numbers are written to 0.1 px.
 *
 * Layout: the plot area sits in a frame of fixed margins (title above, x label below, y label
 * left); the legend goes under the x label, wrapped into as many rows as it needs, so it never
 * covers data. Text is escaped (as nm_html_escape does).
 *
 * The plots are written into a buffer in memory (svg_buf), which the page writes out at once;
 * the page's own text goes into the same buffer. */
#ifndef NM_REPORT_SVG_H
#define NM_REPORT_SVG_H

#include <stddef.h>

/* ================================================================ the buffer */

/* text in memory: len bytes at s, NUL-terminated once anything is written. It grows as it
 * needs; a growth that fails sets nomem, and what follows is dropped. Zero it to start. */
typedef struct {
    char *s;
    size_t len, cap;
    int nomem;
} svg_buf;

void svg_buf_free(svg_buf *b);
/* room for n more bytes; 0 (and nomem) if the buffer cannot grow */
int svg_buf_reserve(svg_buf *b, size_t n);
void svg_put(svg_buf *b, const char *s);
void svg_putc(svg_buf *b, char c);
/* s with & < > " escaped, for HTML text and attribute values (s may be NULL) */
void svg_escape(svg_buf *b, const char *s);
/* printf onto b (any conversion; the page's text) */
void svg_printf(svg_buf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* the plots' fast printf: the conversions %s %d %c %% and %.1f only, each written as printf
 * writes it (a coordinate to 0.1 px) */
void svg_fmt(svg_buf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* ================================================================ the plots */

typedef enum { SVG_SOLID = 0, SVG_DASHED, SVG_DOTTED } svg_dash;

/* one line (or set of dots) of a plot */
typedef struct {
    const double *x, *y;   /* n points in axis units */
    size_t n;
    const char *label;     /* legend text; NULL: not in the legend */
    const char *color;     /* a CSS colour */
    svg_dash dash;
    int markers;           /* 1: a dot at every point kept */
    int no_line;           /* 1: the dots only */
} svg_series;

/* a straight reference line across the plot (a limit, an instant) */
typedef struct {
    double at;             /* the y value, or the x value when vertical */
    int vertical;
    const char *label;     /* written at the line's end; NULL: none */
    const char *color;
    svg_dash dash;
} svg_rule;

/* the frame of a plot */
typedef struct {
    const char *id;        /* the svg element's id, unique in the page */
    const char *title;
    const char *xlabel, *ylabel;   /* with their units: "time [ms]" */
    int width, height;     /* px, without the legend */
    double xmin, xmax, ymin, ymax; /* NAN: from the data (and the rules) */
    int xy;                /* 1: an x-y plot: x padded as y is (a time axis is not) */
    int equal_aspect;      /* 1: one mm of x is one mm of y on the screen (implies xy) */
} svg_axes;

/* a line or x-y plot of ns series with nr rules */
void svg_plot(svg_buf *out, const svg_axes *ax, const svg_series *s, size_t ns, const svg_rule *r,
              size_t nr);

#define SVG_NMARKS 3

/* one bar */
typedef struct {
    double value;
    const char *label;     /* under the bar (written vertically) */
    const char *group;     /* consecutive bars of one group share a label under them */
    const char *tip;       /* the tooltip text (<title>), or NULL */
    const char *color;
    double mark[SVG_NMARKS]; /* limit marks across the bar, in axis units; NAN: none */
} svg_bar;

typedef enum { SVG_KEY_BOX = 0, SVG_KEY_LINE, SVG_KEY_MARK } svg_key_kind;

/* a legend entry */
typedef struct {
    const char *label, *color;
    svg_key_kind kind;
    svg_dash dash;         /* SVG_KEY_LINE */
    int dot;               /* 1: a dot on the line (a series with markers) */
} svg_key;

/* a bar chart of n bars: mark k drawn in mark_color[k]; keys make the legend. ax->xlabel names
 * the groups; the x range is not used. */
void svg_bars(svg_buf *out, const svg_axes *ax, const svg_bar *b, size_t n,
              const char *const mark_color[SVG_NMARKS], const svg_key *keys, size_t nk);

#endif
