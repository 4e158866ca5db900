/* tabulated curves: monotone piecewise-cubic Hermite interpolation (PCHIP, Fritsch-Carlson
 * slopes), extended linearly with the end slopes. C1 everywhere, monotone wherever the data
 * are, and exact at the data points. (Written by the lead for dyn; model.c keeps the parser.) */
#include <math.h>

#include "neckmon/model.h"

// the Fritsch-Carlson slope at knot k
static double knot_slope(const nm_curve *c, int k)
{
    int n = c->n;
    if (n < 2)
        return 0.0;
    if (k == 0)
        return (c->y[1] - c->y[0]) / (c->x[1] - c->x[0]);
    if (k == n - 1)
        return (c->y[n - 1] - c->y[n - 2]) / (c->x[n - 1] - c->x[n - 2]);
    double h0 = c->x[k] - c->x[k - 1], h1 = c->x[k + 1] - c->x[k];
    double d0 = (c->y[k] - c->y[k - 1]) / h0, d1 = (c->y[k + 1] - c->y[k]) / h1;
    if (d0 * d1 <= 0.0)
        return 0.0;
    double w0 = 2.0 * h1 + h0, w1 = h1 + 2.0 * h0;
    return (w0 + w1) / (w0 / d0 + w1 / d1);
}

void nm_curve_prepare(nm_curve *c)
{
    c->prepared = 0;
    for (int k = 0; k < c->n; k++)
        c->m[k] = knot_slope(c, k);
    c->prepared = c->n > 0;
}

// the slope at knot k, prepared or computed
static inline double slope_at(const nm_curve *c, int k)
{
    return c->prepared ? c->m[k] : knot_slope(c, k);
}

// the value (and *slope) on the interval [x[lo], x[lo + 1]] that holds x
static double eval_on(const nm_curve *c, int lo, double x, double *slope)
{
    int hi = lo + 1;
    double h = c->x[hi] - c->x[lo], t = (x - c->x[lo]) / h;
    double m0 = slope_at(c, lo), m1 = slope_at(c, hi);
    double y0 = c->y[lo], y1 = c->y[hi];
    double t2 = t * t, t3 = t2 * t;
    double h00 = 2 * t3 - 3 * t2 + 1, h10 = t3 - 2 * t2 + t, h01 = -2 * t3 + 3 * t2, h11 = t3 - t2;
    if (slope) {
        double d00 = 6 * t2 - 6 * t, d10 = 3 * t2 - 4 * t + 1, d01 = -6 * t2 + 6 * t, d11 = 3 * t2 - 2 * t;
        *slope = (d00 * y0 + d01 * y1) / h + d10 * m0 + d11 * m1;
    }
    return h00 * y0 + h * h10 * m0 + h01 * y1 + h * h11 * m1;
}

// beyond the knots: linear with the end slopes (1, into *value), else 0
static int eval_outside(const nm_curve *c, double x, double *slope, double *value)
{
    int n = c->n;
    if (n <= 0) {
        if (slope)
            *slope = 0.0;
        *value = 0.0;
        return 1;
    }
    if (n == 1 || x <= c->x[0]) {
        double m = slope_at(c, 0);
        if (slope)
            *slope = m;
        *value = c->y[0] + m * (x - c->x[0]);
        return 1;
    }
    if (x >= c->x[n - 1]) {
        double m = slope_at(c, n - 1);
        if (slope)
            *slope = m;
        *value = c->y[n - 1] + m * (x - c->x[n - 1]);
        return 1;
    }
    return 0;
}

// the interval [x[lo], x[lo + 1]) holding x, x0 < x < xn: binary search
static int interval(const nm_curve *c, double x)
{
    int lo = 0, hi = c->n - 1;
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (c->x[mid] <= x)
            lo = mid;
        else
            hi = mid;
    }
    return lo;
}

double nm_curve_eval(const nm_curve *c, double x, double *slope)
{
    double v;
    if (eval_outside(c, x, slope, &v))
        return v;
    return eval_on(c, interval(c, x), x, slope);
}

double nm_curve_eval_near(const nm_curve *c, double x, double *slope, int *near)
{
    double v;
    if (eval_outside(c, x, slope, &v))
        return v;
    int lo = *near;
    if (!(lo >= 0 && lo < c->n - 1 && c->x[lo] <= x && x < c->x[lo + 1]))
        *near = lo = interval(c, x);
    return eval_on(c, lo, x, slope);
}
