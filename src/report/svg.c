/* The SVG plotter of report.html: frames, ticks, labels, thinned polylines, bars, legends; and
 * the buffer the page is written into, with a printf of its own for the plots' numbers (the
 * coordinates are most of the page, and snprintf's "%.1f" was most of its cost). */
#include "report/svg.h"

#include "neckmon/html.h"

#include <assert.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MARGIN_L 66
#define MARGIN_R 18
#define MARGIN_T 30
#define MARGIN_B 44
#define BAR_MARGIN_B 92   /* room for the vertical bar labels and the group labels */
#define LEGEND_ROW 16
#define CHAR_W 6.3        /* mean width of a character at the legend's 11 px */
#define THIN_PX 0.7
#define SVG_MAX_KEYS 16  /* legend entries of a line plot */

/* ================================================================ the buffer */

#define BUF_MIN 65536      /* the first allocation of a buffer, bytes */
#define TENTHS_MAX 1e9     /* |10 v| below which svg_fmt writes %.1f itself */
#define TIE_EPS 1e-6       /* |10 v| this close to a half: left to snprintf */
#define TENTHS_ROOM 16     /* what tenths() may write: a sign, 9 digits, the point, a digit */

void svg_buf_free(svg_buf *b)
{
    free(b->s);
    *b = (svg_buf){0};
}

// room for n more bytes and the NUL; 0 (and b->nomem) if it cannot grow
int svg_buf_reserve(svg_buf *b, size_t n)
{
    if (b->nomem)
        return 0;
    if (b->len + n < b->cap)
        return 1;
    size_t cap = b->cap ? b->cap : BUF_MIN;
    while (cap <= b->len + n && cap < SIZE_MAX / 2)
        cap *= 2;
    char *s = cap > b->len + n ? realloc(b->s, cap) : NULL;
    if (!s) {
        b->nomem = 1;
        return 0;
    }
    b->s = s;
    b->cap = cap;
    return 1;
}

// n bytes of s, and the NUL after them
static void put_n(svg_buf *b, const char *s, size_t n)
{
    if (!svg_buf_reserve(b, n))
        return;
    memcpy(b->s + b->len, s, n);
    b->len += n;
    b->s[b->len] = '\0';
}

void svg_put(svg_buf *b, const char *s)
{
    put_n(b, s, strlen(s));
}

void svg_putc(svg_buf *b, char c)
{
    put_n(b, &c, 1);
}

void svg_escape(svg_buf *b, const char *s)
{
    while (s && *s) {
        size_t n = strcspn(s, "&<>\""); // the characters nm_html_entity replaces
        put_n(b, s, n);
        s += n;
        if (!*s)
            return;
        svg_put(b, nm_html_entity(*s++));
    }
}

void svg_printf(svg_buf *b, const char *fmt, ...)
{
    va_list ap, again;
    va_start(ap, fmt);
    va_copy(again, ap);
    size_t room = b->nomem ? 0 : b->cap - b->len;
    int n = vsnprintf(room ? b->s + b->len : NULL, room, fmt, ap);
    if (n < 0)
        b->nomem = 1;
    else if ((size_t)n >= room && svg_buf_reserve(b, (size_t)n))
        vsnprintf(b->s + b->len, b->cap - b->len, fmt, again);
    if (!b->nomem)
        b->len += (size_t)n;
    va_end(again);
    va_end(ap);
}

// v as printf's "%.1f" writes it, at p; the end, or NULL where snprintf must do it. printf
// rounds the exact value half to even; away from a tie, 10 v in floating point (off by under
// 1e-7 below TENTHS_MAX) rounds as the exact value does. A tie, a huge number and a NAN go to
// snprintf.
static char *tenths(char *p, double v)
{
    double a = 10.0 * fabs(v), whole = floor(a), frac = a - whole;
    if (!(a < TENTHS_MAX) || fabs(frac - 0.5) < TIE_EPS)
        return NULL;
    unsigned long long u = (unsigned long long)whole + (frac > 0.5), q = u / 10;
    if (signbit(v))
        *p++ = '-';
    int nd = 1;
    for (unsigned long long r = q; r >= 10; r /= 10)
        nd++;
    for (int k = nd - 1; k >= 0; k--, q /= 10)
        p[k] = (char)('0' + q % 10);
    p += nd;
    *p++ = '.';
    *p++ = (char)('0' + u % 10);
    return p;
}

// the buffer ends at p (within its capacity)
static void end_at(svg_buf *b, char *p)
{
    *p = '\0';
    b->len = (size_t)(p - b->s);
}

static void put_tenths(svg_buf *b, double v)
{
    char *p = svg_buf_reserve(b, TENTHS_ROOM) ? tenths(b->s + b->len, v) : NULL;
    if (p)
        end_at(b, p);
    else
        svg_printf(b, "%.1f", v);
}

// "x,y " of a polyline (svg_fmt's "%.1f,%.1f ", without reading a format)
static void put_point(svg_buf *b, double x, double y)
{
    char *p = svg_buf_reserve(b, 2 * TENTHS_ROOM + 2) ? tenths(b->s + b->len, x) : NULL;
    if (p)
        *p = ',';
    char *q = p ? tenths(p + 1, y) : NULL;
    if (!q) {
        svg_fmt(b, "%.1f,%.1f ", x, y);
        return;
    }
    *q = ' ';
    end_at(b, q + 1);
}

// v as "%d"
static void put_int(svg_buf *b, int v)
{
    char buf[16];
    int n = snprintf(buf, sizeof buf, "%d", v);
    put_n(b, buf, n > 0 ? (size_t)n : 0);
}

void svg_fmt(svg_buf *b, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    for (const char *p = fmt; *p;) {
        size_t n = strcspn(p, "%");
        put_n(b, p, n);
        p += n;
        if (!*p)
            break;
        if (strncmp(p, "%.1f", 4) == 0) {
            put_tenths(b, va_arg(ap, double));
            p += 4;
            continue;
        }
        switch (p[1]) {
        case 's': svg_put(b, va_arg(ap, const char *)); break;
        case 'd': put_int(b, va_arg(ap, int)); break;
        case 'c': svg_putc(b, (char)va_arg(ap, int)); break;
        case '%': svg_putc(b, '%'); break;
        default: assert(!"svg_fmt: a conversion other than %s %d %c %% %.1f"); va_end(ap); return;
        }
        p += 2;
    }
    va_end(ap);
}

/* ================================================================ text */

// <text x y [class] [anchor]>s</text>
static void text_at(svg_buf *out, double x, double y, const char *cls, const char *anchor,
                    const char *s)
{
    svg_fmt(out, "<text x=\"%.1f\" y=\"%.1f\"", x, y);
    if (cls)
        svg_fmt(out, " class=\"%s\"", cls);
    if (anchor)
        svg_fmt(out, " text-anchor=\"%s\"", anchor);
    svg_putc(out, '>');
    svg_escape(out, s);
    svg_put(out, "</text>");
}

static const char *dash_attr(svg_dash d)
{
    switch (d) {
    case SVG_DASHED: return " stroke-dasharray=\"7 4\"";
    case SVG_DOTTED: return " stroke-dasharray=\"2 3\"";
    case SVG_SOLID: break;
    }
    return "";
}

/* ================================================================ the frame */

typedef struct {
    double l, t, pw, ph;         /* plot area, px */
    double x0, x1, y0, y1;       /* axis ranges */
} frame;

static double map_x(const frame *f, double x)
{
    return f->l + (x - f->x0) / (f->x1 - f->x0) * f->pw;
}

static double map_y(const frame *f, double y)
{
    return f->t + f->ph - (y - f->y0) / (f->y1 - f->y0) * f->ph;
}

// a step of 1, 2 or 5 times a power of ten giving about `target` intervals over span
static double nice_step(double span, int target)
{
    double raw = span / target, p = pow(10.0, floor(log10(raw))), r = raw / p;
    return p * (r < 1.5 ? 1.0 : r < 3.0 ? 2.0 : r < 7.0 ? 5.0 : 10.0);
}

// a tick value with as many decimals as its step needs
static void tick_label(double v, double step, char *buf, size_t n)
{
    int dec = step >= 1.0 ? 0 : (int)ceil(-log10(step) - 1e-9);
    if (fabs(v) < 1e-9 * step)
        v = 0.0;
    snprintf(buf, n, "%.*f", dec, v);
}

// [lo, hi] widened to a usable range: a zero span opens to +-1 (or +-10 % of the value)
static void open_range(double *lo, double *hi)
{
    if (!(*hi > *lo)) {
        double d = fabs(*lo) > 0 ? 0.1 * fabs(*lo) : 1.0;
        *lo -= d;
        *hi += d;
    }
}

// the data's extent over the series and rules: {xmin, xmax, ymin, ymax}
static void data_extent(const svg_series *s, size_t ns, const svg_rule *r, size_t nr, double e[4])
{
    e[0] = e[2] = INFINITY;
    e[1] = e[3] = -INFINITY;
    for (size_t k = 0; k < ns; k++)
        for (size_t i = 0; i < s[k].n; i++) {
            double x = s[k].x[i], y = s[k].y[i];
            if (!isfinite(x) || !isfinite(y))
                continue;
            if (x < e[0]) e[0] = x;
            if (x > e[1]) e[1] = x;
            if (y < e[2]) e[2] = y;
            if (y > e[3]) e[3] = y;
        }
    for (size_t k = 0; k < nr; k++) {
        if (!isfinite(r[k].at))
            continue;
        int a = r[k].vertical ? 0 : 2;
        e[a] = fmin(e[a], r[k].at);
        e[a + 1] = fmax(e[a + 1], r[k].at);
    }
    if (!isfinite(e[0]))
        e[0] = 0, e[1] = 1;
    if (!isfinite(e[2]))
        e[2] = 0, e[3] = 1;
}

// the ranges of a plot: the given ones, else the data's (y padded by 5 %), equal scales if asked
static void frame_ranges(frame *f, const svg_axes *ax, const double e[4])
{
    double ypad = 0.05 * (e[3] - e[2]), xpad = ax->xy || ax->equal_aspect ? 0.05 * (e[1] - e[0]) : 0;
    f->x0 = isfinite(ax->xmin) ? ax->xmin : e[0] - xpad;
    f->x1 = isfinite(ax->xmax) ? ax->xmax : e[1] + xpad;
    f->y0 = isfinite(ax->ymin) ? ax->ymin : e[2] - ypad;
    f->y1 = isfinite(ax->ymax) ? ax->ymax : e[3] + ypad;
    open_range(&f->x0, &f->x1);
    open_range(&f->y0, &f->y1);
    if (!ax->equal_aspect)
        return;
    double sx = f->pw / (f->x1 - f->x0), sy = f->ph / (f->y1 - f->y0), s = fmin(sx, sy);
    double cx = 0.5 * (f->x0 + f->x1), cy = 0.5 * (f->y0 + f->y1);
    double hx = 0.5 * f->pw / s, hy = 0.5 * f->ph / s;
    f->x0 = cx - hx;
    f->x1 = cx + hx;
    f->y0 = cy - hy;
    f->y1 = cy + hy;
}

// how many legend rows the keys need across width w
static int legend_rows(const svg_key *keys, size_t n, double w)
{
    double x = MARGIN_L;
    int rows = 0;
    for (size_t i = 0; i < n; i++) {
        double iw = 34 + CHAR_W * (double)strlen(keys[i].label);
        if (rows == 0 || x + iw > w - MARGIN_R) {
            rows++;
            x = MARGIN_L;
        }
        x += iw;
    }
    return rows;
}

// <svg>, tall enough for the legend's rows, with its title and the clip path of the plot area
static void open_svg(svg_buf *out, const svg_axes *ax, const frame *f, const svg_key *keys,
                     size_t nk)
{
    int height = ax->height + legend_rows(keys, nk, ax->width) * LEGEND_ROW;
    svg_fmt(out, "<svg id=\"%s\" class=\"plot\" width=\"%d\" height=\"%d\" viewBox=\"0 0 %d %d\">",
            ax->id, ax->width, height, ax->width, height);
    svg_put(out, "<title>");
    svg_escape(out, ax->title);
    svg_put(out, "</title>");
    svg_fmt(out, "<defs><clipPath id=\"%s-clip\"><rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" "
                "height=\"%.1f\"/></clipPath></defs>\n",
            ax->id, f->l, f->t, f->pw, f->ph);
    text_at(out, f->l, 18, "ttl", NULL, ax->title);
}

// the y axis: grid lines, ticks and labels, and the y label
static void y_axis(svg_buf *out, const frame *f, const char *label)
{
    double step = nice_step(f->y1 - f->y0, 6);
    char buf[32];
    for (double v = ceil(f->y0 / step - 1e-9) * step; v <= f->y1 + 1e-9 * step; v += step) {
        double y = map_y(f, v);
        svg_fmt(out, "<line class=\"grid\" x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\"/>", f->l,
                y, f->l + f->pw, y);
        tick_label(v, step, buf, sizeof buf);
        text_at(out, f->l - 5, y + 4, "tick", "end", buf);
    }
    double cy = f->t + 0.5 * f->ph;
    svg_fmt(out, "<text class=\"lab\" text-anchor=\"middle\" "
                 "transform=\"translate(14,%.1f) rotate(-90)\">", cy);
    svg_escape(out, label);
    svg_put(out, "</text>\n");
}

// the x axis: grid lines, ticks and labels, and the x label
static void x_axis(svg_buf *out, const frame *f, const char *label)
{
    double step = nice_step(f->x1 - f->x0, (int)fmax(3.0, f->pw / 80.0));
    char buf[32];
    for (double v = ceil(f->x0 / step - 1e-9) * step; v <= f->x1 + 1e-9 * step; v += step) {
        double x = map_x(f, v);
        svg_fmt(out, "<line class=\"grid\" x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\"/>", x,
                f->t, x, f->t + f->ph);
        tick_label(v, step, buf, sizeof buf);
        text_at(out, x, f->t + f->ph + 15, "tick", "middle", buf);
    }
    text_at(out, f->l + 0.5 * f->pw, f->t + f->ph + 33, "lab", "middle", label);
    svg_putc(out, '\n');
}

// the box around the plot area
static void plot_box(svg_buf *out, const frame *f)
{
    svg_fmt(out, "<rect class=\"box\" x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\"/>\n",
            f->l, f->t, f->pw, f->ph);
}

/* ================================================================ thinned series */

typedef enum { EMIT_POINTS = 0, EMIT_MARKERS } emit_mode;

// one kept point: a polyline coordinate pair or a dot
static void emit(svg_buf *out, emit_mode mode, const char *color, double px, double py)
{
    switch (mode) {
    case EMIT_POINTS: put_point(out, px, py); break;
    case EMIT_MARKERS:
        svg_fmt(out, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"3\" fill=\"%s\"/>", px, py, color);
        break;
    }
}

// the points [a, b) of a finite run, thinned (see svg.h)
static void thin_run(svg_buf *out, const frame *f, const svg_series *s, size_t a, size_t b,
                     emit_mode mode)
{
    int monotonic = 1;
    for (size_t i = a + 1; i < b && monotonic; i++)
        monotonic = s->x[i] >= s->x[i - 1];
    if (!monotonic || mode == EMIT_MARKERS) {
        double lx = NAN, ly = NAN;
        for (size_t i = a; i < b; i++) {
            double px = map_x(f, s->x[i]), py = map_y(f, s->y[i]);
            if (i + 1 < b && i > a && hypot(px - lx, py - ly) < THIN_PX)
                continue;
            emit(out, mode, s->color, px, py);
            lx = px;
            ly = py;
        }
        return;
    }
    // M4: per pixel column its first, lowest, highest and last point, in their order
    size_t i = a;
    while (i < b) {
        double col = floor(map_x(f, s->x[i]));
        size_t first = i, lo = i, hi = i, last = i;
        for (i++; i < b && floor(map_x(f, s->x[i])) == col; i++) {
            if (s->y[i] < s->y[lo]) lo = i;
            if (s->y[i] > s->y[hi]) hi = i;
            last = i;
        }
        size_t keep[4] = {first, lo < hi ? lo : hi, lo < hi ? hi : lo, last};
        for (int k = 0; k < 4; k++)
            if (k == 0 || keep[k] != keep[k - 1])
                emit(out, mode, s->color, map_x(f, s->x[keep[k]]), map_y(f, s->y[keep[k]]));
    }
}

// a series: one polyline per finite run, then its dots
static void draw_series(svg_buf *out, const frame *f, const svg_series *s)
{
    for (int pass = 0; pass < 2; pass++) {
        emit_mode mode = pass == 0 ? EMIT_POINTS : EMIT_MARKERS;
        if ((mode == EMIT_POINTS && s->no_line) || (mode == EMIT_MARKERS && !s->markers))
            continue;
        size_t i = 0;
        while (i < s->n) {
            while (i < s->n && !(isfinite(s->x[i]) && isfinite(s->y[i])))
                i++;
            size_t a = i;
            while (i < s->n && isfinite(s->x[i]) && isfinite(s->y[i]))
                i++;
            if (i == a)
                continue;
            if (mode == EMIT_POINTS)
                svg_fmt(out, "<polyline fill=\"none\" stroke=\"%s\" stroke-width=\"1.6\"%s "
                             "points=\"",
                        s->color, dash_attr(s->dash));
            thin_run(out, f, s, a, i, mode);
            if (mode == EMIT_POINTS)
                svg_put(out, "\"/>");
        }
        svg_putc(out, '\n');
    }
}

// a rule across the plot, with its label at the right end (or at the top when vertical)
static void draw_rule(svg_buf *out, const frame *f, const svg_rule *r)
{
    if (!isfinite(r->at))
        return;
    double x1, y1, x2, y2;
    if (r->vertical) {
        x1 = x2 = map_x(f, r->at);
        y1 = f->t;
        y2 = f->t + f->ph;
    } else {
        x1 = f->l;
        x2 = f->l + f->pw;
        y1 = y2 = map_y(f, r->at);
    }
    svg_fmt(out, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"%s\" "
                "stroke-width=\"1.2\"%s/>",
            x1, y1, x2, y2, r->color, dash_attr(r->dash));
    if (!r->label)
        return;
    svg_fmt(out, "<text class=\"rule\" style=\"fill:%s\" x=\"%.1f\" y=\"%.1f\" text-anchor=\"%s\">",
            r->color, r->vertical ? x1 + 3 : x2 - 3, r->vertical ? y1 + 11 : y1 - 3,
            r->vertical ? "start" : "end");
    svg_escape(out, r->label);
    svg_put(out, "</text>\n");
}

/* ================================================================ legends */

// the sample of a legend entry at (x, y): a line, a box or a mark
static void key_sample(svg_buf *out, double x, double y, svg_key_kind kind, const char *color,
                       svg_dash dash, int dot)
{
    switch (kind) {
    case SVG_KEY_BOX:
        svg_fmt(out, "<rect x=\"%.1f\" y=\"%.1f\" width=\"20\" height=\"9\" fill=\"%s\"/>", x,
                y - 8, color);
        break;
    case SVG_KEY_LINE:
    case SVG_KEY_MARK:
        svg_fmt(out, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"%s\" "
                    "stroke-width=\"%s\"%s/>",
                x, y - 4, x + 20, y - 4, color, kind == SVG_KEY_MARK ? "3" : "1.6", dash_attr(dash));
        break;
    }
    if (dot)
        svg_fmt(out, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"3\" fill=\"%s\"/>", x + 10, y - 4, color);
}

// the legend under the x label, in rows (the wrapping of legend_rows), then </svg>
static void close_with_legend(svg_buf *out, const svg_axes *ax, const svg_key *keys, size_t nk)
{
    double x = MARGIN_L, y = ax->height - 4;
    for (size_t i = 0; i < nk; i++) {
        double iw = 34 + CHAR_W * (double)strlen(keys[i].label);
        if (i == 0 || x + iw > ax->width - MARGIN_R) {
            x = MARGIN_L;
            y += LEGEND_ROW;
        }
        key_sample(out, x, y, keys[i].kind, keys[i].color, keys[i].dash, keys[i].dot);
        text_at(out, x + 25, y, "leg", NULL, keys[i].label);
        x += iw;
    }
    svg_put(out, "</svg>\n");
}

/* ================================================================ the plots */

void svg_plot(svg_buf *out, const svg_axes *ax, const svg_series *s, size_t ns, const svg_rule *r,
              size_t nr)
{
    frame f = {MARGIN_L, MARGIN_T, ax->width - MARGIN_L - MARGIN_R,
               ax->height - MARGIN_T - MARGIN_B, 0, 0, 0, 0};
    double e[4];
    data_extent(s, ns, r, nr, e);
    frame_ranges(&f, ax, e);
    svg_key keys[SVG_MAX_KEYS];
    size_t nk = 0;
    for (size_t k = 0; k < ns && nk < SVG_MAX_KEYS; k++)
        if (s[k].label)
            keys[nk++] = (svg_key){s[k].label, s[k].color, SVG_KEY_LINE, s[k].dash, s[k].markers};
    open_svg(out, ax, &f, keys, nk);
    y_axis(out, &f, ax->ylabel);
    x_axis(out, &f, ax->xlabel);
    svg_fmt(out, "<g clip-path=\"url(#%s-clip)\">\n", ax->id);
    for (size_t k = 0; k < nr; k++)
        draw_rule(out, &f, &r[k]);
    for (size_t k = 0; k < ns; k++)
        draw_series(out, &f, &s[k]);
    svg_put(out, "</g>");
    plot_box(out, &f);
    close_with_legend(out, ax, keys, nk);
}

void svg_bars(svg_buf *out, const svg_axes *ax, const svg_bar *b, size_t n,
              const char *const mark_color[SVG_NMARKS], const svg_key *keys, size_t nk)
{
    frame f = {MARGIN_L, MARGIN_T, ax->width - MARGIN_L - MARGIN_R,
               ax->height - MARGIN_T - BAR_MARGIN_B, 0, 1, 0, 0};
    double lo = 0.0, hi = -INFINITY;
    size_t ngroups = 0;
    for (size_t i = 0; i < n; i++) {
        if (isfinite(b[i].value)) {
            lo = fmin(lo, b[i].value);
            hi = fmax(hi, b[i].value);
        }
        for (int k = 0; k < SVG_NMARKS; k++)
            if (isfinite(b[i].mark[k]))
                hi = fmax(hi, b[i].mark[k]);
        if (i == 0 || strcmp(b[i].group, b[i - 1].group) != 0)
            ngroups++;
    }
    f.y0 = isfinite(ax->ymin) ? ax->ymin : lo;
    f.y1 = isfinite(ax->ymax) ? ax->ymax : (isfinite(hi) ? 1.05 * hi : 1.0);
    open_range(&f.y0, &f.y1);
    open_svg(out, ax, &f, keys, nk);
    y_axis(out, &f, ax->ylabel);
    // a slot per bar and one empty slot between groups
    double slot = f.pw / (double)(n + (ngroups ? ngroups - 1 : 0) + 1), bw = fmax(1.0, 0.72 * slot);
    double x = f.l + 0.5 * slot, y0 = map_y(&f, fmax(f.y0, 0.0)), gx = x;
    for (size_t i = 0; i < n; i++) {
        if (i > 0 && strcmp(b[i].group, b[i - 1].group) != 0) {
            x += slot;
            svg_fmt(out, "<line class=\"grid\" x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\"/>",
                    x - 0.5 * slot, f.t, x - 0.5 * slot, f.t + f.ph + 58);
        }
        if (i == 0 || strcmp(b[i].group, b[i - 1].group) != 0)
            gx = x;
        double v = isfinite(b[i].value) ? b[i].value : 0.0, yv = map_y(&f, v);
        svg_fmt(out, "<rect class=\"bar\" x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" "
                    "fill=\"%s\">",
                x, fmin(y0, yv), bw, fabs(y0 - yv), b[i].color);
        if (b[i].tip) {
            svg_put(out, "<title>");
            svg_escape(out, b[i].tip);
            svg_put(out, "</title>");
        }
        svg_put(out, "</rect>");
        for (int k = 0; k < SVG_NMARKS; k++)
            if (isfinite(b[i].mark[k]))
                svg_fmt(out, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"%s\" "
                            "stroke-width=\"2.5\"/>",
                        x, map_y(&f, b[i].mark[k]), x + bw, map_y(&f, b[i].mark[k]),
                        mark_color[k]);
        svg_fmt(out, "<text class=\"blab\" text-anchor=\"end\" transform=\"translate(%.1f,%.1f) "
                    "rotate(-90)\">",
                x + 0.5 * bw + 3, f.t + f.ph + 5);
        svg_escape(out, b[i].label);
        svg_put(out, "</text>\n");
        if (i + 1 == n || strcmp(b[i].group, b[i + 1].group) != 0)
            text_at(out, 0.5 * (gx + x + bw), f.t + f.ph + 58, "glab", "middle", b[i].group);
        x += slot;
    }
    text_at(out, f.l + 0.5 * f.pw, f.t + f.ph + 76, "lab", "middle", ax->xlabel);
    plot_box(out, &f);
    close_with_legend(out, ax, keys, nk);
}
