/* neckmon model: the normalised muscle curves of the Millard2012EquilibriumMuscle (Millard,
 * Uchida, Seth, Delp 2013, J Biomech Eng 135:021005) as OpenSim 4 builds them from the curve
 * parameters of a muscle file, and their tabulation for the right-hand side.
 *
 * Each curve is a chain of quintic Bezier "corners": a corner joins (x0, y0) with slope dydx0 to
 * (x1, y1) with slope dydx1; its control points are (P0, M0, M0, M1, M1, P1) with M = P + c (C - P),
 * C the intersection of the two end tangents and c = 0.1 + 0.8 curviness (OpenSim's
 * SegmentedQuinticBezierToolkit), so the curve is C2 with zero curvature at the corners. Outside
 * the first and last corner the curve continues linearly with its end slopes. The corner points of
 * the three curves (active force-length, passive fibre force-length, force-velocity) follow
 * OpenSim 4's SmoothSegmentedFunctionFactory; the parameter names are the .osim's.
 *
 * y(x) needs x(u) = x solved for u: Newton on the segment, kept inside a bracket. That is exact
 * but too slow for the right-hand side, so every curve is also sampled at NM_MCURVE_N points with
 * its exact value and slope, and evaluated by cubic Hermite interpolation (nm_mcurve_eval). The
 * sampling walks up the grid: each solve starts from the previous sample's u, a Newton step on,
 * so it takes two or three iterations instead of a cold start's six or more. */
#include <math.h>
#include <string.h>

#include "model/muscles.h"

// ---------------------------------------------------------------- one quintic Bezier

static const double BINOM[6] = {1, 5, 10, 10, 5, 1};

// value and first derivative in u of a quintic Bezier with control values p
static double bezier_u(const double p[6], double u, double *du)
{
    double v = 1.0 - u, up[6], vp[6];
    up[0] = vp[0] = 1.0;
    for (int k = 1; k < 6; k++) {
        up[k] = up[k - 1] * u;
        vp[k] = vp[k - 1] * v;
    }
    double y = 0.0, d = 0.0;
    for (int k = 0; k < 6; k++)
        y += BINOM[k] * up[k] * vp[5 - k] * p[k];
    for (int k = 0; k < 5; k++) // derivative: a quartic on the control differences
        d += 5.0 * (k == 0 ? 1.0 : k == 4 ? 1.0 : k == 2 ? 6.0 : 4.0) * up[k] * vp[4 - k] *
             (p[k + 1] - p[k]);
    *du = d;
    return y;
}

/* the corner from (x0, y0, dydx0) to (x1, y1, dydx1) with scaled curviness c into segment s;
 * 0 if the tangents do not form a C-shaped corner (OpenSim refuses those too) */
static int corner(nm_bezier *b, int s, double x0, double y0, double dydx0, double x1, double y1,
                  double dydx1, double c)
{
    double xc = fabs(dydx0 - dydx1) > 1.4901161193847656e-08
                    ? (y1 - y0 - x1 * dydx1 + x0 * dydx0) / (dydx0 - dydx1)
                    : 0.5 * (x0 + x1);
    double yc = (xc - x1) * dydx1 + y1;
    double a2 = (xc - x0) * (xc - x0) + (yc - y0) * (yc - y0);
    double b2 = (xc - x1) * (xc - x1) + (yc - y1) * (yc - y1);
    double c2 = (x1 - x0) * (x1 - x0) + (y1 - y0) * (y1 - y0);
    if (!(c2 > a2 && c2 > b2))
        return 0;
    double x0m = x0 + c * (xc - x0), y0m = y0 + c * (yc - y0);
    double x1m = x1 + c * (xc - x1), y1m = y1 + c * (yc - y1);
    double px[6] = {x0, x0m, x0m, x1m, x1m, x1}, py[6] = {y0, y0m, y0m, y1m, y1m, y1};
    memcpy(b->px[s], px, sizeof px);
    memcpy(b->py[s], py, sizeof py);
    return 1;
}

static double scale_curviness(double c)
{
    return 0.1 + 0.8 * c;
}

// ---------------------------------------------------------------- the three curves

/* active force-length (createFiberActiveForceLengthCurve, OpenSim 4): x0 steep ascending limb
 * start, x1 transition, x2 = 1 optimal, x3 end of the descending limb; ylow minimum value; dydx
 * the shallow ascending slope */
int nm_millard_active(nm_bezier *b, double x0, double x1, double x3, double ylow, double dydx,
                      double curviness)
{
    const double x2 = 1.0;
    double c = scale_curviness(curviness), xd = 0.05 * x2, xs = x2 - xd;
    double y1 = 1.0 - dydx * (xs - x1);
    double dydx01 = 1.25 * y1 / (x1 - x0), x01 = x0 + 0.5 * (x1 - x0), y01 = 0.5 * y1;
    double x1s = x1 + 0.5 * (xs - x1), y1s = y1 + 0.5 * (1.0 - y1);
    double x23 = (x2 + xd) + 0.5 * (x3 - (x2 + xd)), y23 = 0.5;
    double dydx23 = -1.0 / ((x3 - xd) - (x2 + xd));
    if (!(x0 >= 0 && x1 > x0 && x2 > x1 && x3 > x2 && ylow >= 0 && dydx >= 0 &&
          dydx < (1 - ylow) / (x2 - x1) && curviness >= 0 && curviness <= 1))
        return 0;
    b->nseg = 5;
    int ok = corner(b, 0, x0, ylow, 0.0, x01, y01, dydx01, c) &&
             corner(b, 1, x01, y01, dydx01, x1s, y1s, dydx, c) &&
             corner(b, 2, x1s, y1s, dydx, x2, 1.0, 0.0, c) &&
             corner(b, 3, x2, 1.0, 0.0, x23, y23, dydx23, c) &&
             corner(b, 4, x23, y23, dydx23, x3, ylow, 0.0, c);
    b->x0 = x0, b->x1 = x3, b->y0 = b->y1 = ylow, b->dydx0 = b->dydx1 = 0.0;
    return ok;
}

/* passive fibre force-length (createFiberForceLengthCurve): force from strain e0, one normalised
 * force at strain e1, slopes klow near the foot and kiso at e1 */
int nm_millard_passive(nm_bezier *b, double e0, double e1, double klow, double kiso,
                       double curviness)
{
    if (!(e1 > e0 && kiso > 1.0 / (e1 - e0) && klow > 0 && klow < 1.0 / (e1 - e0) &&
          curviness >= 0 && curviness <= 1))
        return 0;
    double c = scale_curviness(curviness), xz = 1.0 + e0, xi = 1.0 + e1;
    double dx = fmin(0.1 / kiso, 0.1 * (xi - xz)), xlow = xz + dx, xfoot = xz + 0.5 * dx;
    double ylow = klow * (xlow - xfoot);
    b->nseg = 2;
    int ok = corner(b, 0, xz, 0.0, 0.0, xlow, ylow, klow, c) &&
             corner(b, 1, xlow, ylow, klow, xi, 1.0, kiso, c);
    b->x0 = xz, b->x1 = xi, b->y0 = 0.0, b->y1 = 1.0, b->dydx0 = 0.0, b->dydx1 = kiso;
    return ok;
}

/* force-velocity (createFiberForceVelocityCurve, OpenSim 4): normalised velocity -1 (maximum
 * shortening) to 1 (maximum lengthening); slopes at and near -1, at 0, near and at 1; fmax_e the
 * multiplier at 1 */
int nm_millard_velocity(nm_bezier *b, double dydx_c, double dydx_near_c, double dydx_iso,
                        double dydx_e, double dydx_near_e, double fmax_e, double curv_c,
                        double curv_e)
{
    if (!(fmax_e > 1 && dydx_c >= 0 && dydx_c < 1 && dydx_near_c > dydx_c && dydx_near_c <= 1 &&
          dydx_iso > 1 && dydx_e >= 0 && dydx_e < fmax_e - 1 && dydx_near_e >= dydx_e &&
          dydx_near_e < fmax_e - 1 && curv_c >= 0 && curv_c <= 1 && curv_e >= 0 && curv_e <= 1))
        return 0;
    double cc = scale_curviness(curv_c), ce = scale_curviness(curv_e);
    double xnc = -0.9, ync = 0.5 * dydx_near_c * 0.1 + 0.5 * dydx_c * 0.1;
    double xne = 0.9, yne = fmax_e - 0.5 * dydx_near_e * 0.1 - 0.5 * dydx_e * 0.1;
    b->nseg = 4;
    int ok = corner(b, 0, -1.0, 0.0, dydx_c, xnc, ync, dydx_near_c, cc) &&
             corner(b, 1, xnc, ync, dydx_near_c, 0.0, 1.0, dydx_iso, cc) &&
             corner(b, 2, 0.0, 1.0, dydx_iso, xne, yne, dydx_near_e, ce) &&
             corner(b, 3, xne, yne, dydx_near_e, 1.0, fmax_e, dydx_e, ce);
    b->x0 = -1.0, b->x1 = 1.0, b->y0 = 0.0, b->y1 = fmax_e, b->dydx0 = dydx_c, b->dydx1 = dydx_e;
    return ok;
}

// ---------------------------------------------------------------- exact evaluation

/* the parameter u in [lo, hi] of one segment where x(u) = x, by Newton from u; a step that leaves
 * the bracket, or lands on its end (a cycle in the rounding noise), bisects it instead; a step
 * too small to change u (x(u) = x to the last bit) ends the solve. x(lo) <= x <= x(hi). */
static double segment_u(const double px[6], double x, double lo, double hi, double u)
{
    for (int it = 0; it < 100; it++) {
        double dx, f = bezier_u(px, u, &dx) - x;
        if (f > 0)
            hi = u;
        else
            lo = u;
        double step = dx > 0 ? f / dx : 0.0, un = u - step;
        if (dx > 0 && un == u)
            return u;
        if (!(dx > 0) || un <= lo || un >= hi)
            un = 0.5 * (lo + hi); // Newton left the bracket: bisect
        if (fabs(un - u) < 1e-15 || hi - lo < 1e-15)
            return un;
        u = un;
    }
    return u;
}

// y and dy/dx of a segment at its parameter u; dx/du into *dxdu
static double segment_y(const double px[6], const double py[6], double u, double *slope,
                        double *dxdu)
{
    double dy, y = bezier_u(py, u, &dy);
    bezier_u(px, u, dxdu);
    *slope = dy / *dxdu;
    return y;
}

// the curve's linear continuation outside [x0, x1]; 0 if x is inside
static int beyond_ends(const nm_bezier *b, double x, double *y, double *slope)
{
    if (x <= b->x0) {
        *slope = b->dydx0;
        *y = b->y0 + b->dydx0 * (x - b->x0);
        return 1;
    }
    if (x >= b->x1) {
        *slope = b->dydx1;
        *y = b->y1 + b->dydx1 * (x - b->x1);
        return 1;
    }
    return 0;
}

// y(x) and dy/dx on a built curve: the segment holding x, u by bracketed Newton
double nm_bezier_eval(const nm_bezier *b, double x, double *slope)
{
    double y, dxdu;
    if (beyond_ends(b, x, &y, slope))
        return y;
    int s = 0;
    while (s < b->nseg - 1 && x > b->px[s][5])
        s++;
    const double *px = b->px[s];
    double u = segment_u(px, x, 0.0, 1.0, (x - px[0]) / (px[5] - px[0]));
    return segment_y(px, b->py[s], u, slope, &dxdu);
}

/* a walk along one curve at rising x (the tabulation): the segment search carries on from the
 * previous x, and Newton starts from its u advanced by (x - x_prev) / x'(u_prev), inside the
 * bracket [u_prev, 1] (x(u_prev) = x_prev < x) */
typedef struct {
    const nm_bezier *b;
    int s;                /* segment of the previous x inside the curve, -1 before the first */
    double x, u, dxdu;    /* that x, its u and dx/du there */
} bezier_walk;

static double walk_eval(bezier_walk *w, double x, double *slope)
{
    const nm_bezier *b = w->b;
    double y;
    if (beyond_ends(b, x, &y, slope))
        return y;
    int s = w->s < 0 ? 0 : w->s;
    while (s < b->nseg - 1 && x > b->px[s][5])
        s++;
    const double *px = b->px[s];
    double lo = 0.0, u = (x - px[0]) / (px[5] - px[0]);
    if (s == w->s && x > w->x) {
        lo = w->u;
        u = w->u + (x - w->x) / w->dxdu;
        if (!(u > lo && u < 1.0))
            u = lo;
    }
    u = segment_u(px, x, lo, 1.0, u);
    y = segment_y(px, b->py[s], u, slope, &w->dxdu);
    w->s = s;
    w->x = x;
    w->u = u;
    return y;
}

double nm_muscle_curve_exact(const nm_muscle_law *law, int which, double x, double *slope)
{
    return nm_bezier_eval(&law->bezier[which], x, slope);
}

// ---------------------------------------------------------------- the tabulated curves

void nm_mcurve_build(nm_mcurve *c, const nm_bezier *b)
{
    c->x0 = b->x0;
    c->x1 = b->x1;
    c->h = (b->x1 - b->x0) / (NM_MCURVE_N - 1);
    bezier_walk w = {.b = b, .s = -1};
    for (int i = 0; i < NM_MCURVE_N; i++) {
        double x = i == NM_MCURVE_N - 1 ? b->x1 : b->x0 + c->h * i;
        c->v[i][0] = walk_eval(&w, x, &c->v[i][1]);
    }
    // the end points carry the curve's own end values and slopes (the extrapolation's)
    c->v[0][0] = b->y0;
    c->v[NM_MCURVE_N - 1][0] = b->y1;
}

double nm_mcurve_eval(const nm_mcurve *c, double x, double *slope)
{
    if (x <= c->x0) {
        if (slope)
            *slope = c->v[0][1];
        return c->v[0][0] + c->v[0][1] * (x - c->x0);
    }
    if (x >= c->x1) {
        if (slope)
            *slope = c->v[NM_MCURVE_N - 1][1];
        return c->v[NM_MCURVE_N - 1][0] + c->v[NM_MCURVE_N - 1][1] * (x - c->x1);
    }
    double s = (x - c->x0) / c->h;
    int i = (int)s;
    if (i > NM_MCURVE_N - 2)
        i = NM_MCURVE_N - 2;
    double t = s - i, h = c->h;
    double y0 = c->v[i][0], y1 = c->v[i + 1][0], m0 = c->v[i][1] * h, m1 = c->v[i + 1][1] * h;
    double t2 = t * t, t3 = t2 * t;
    double h00 = 2 * t3 - 3 * t2 + 1, h10 = t3 - 2 * t2 + t, h01 = -2 * t3 + 3 * t2, h11 = t3 - t2;
    if (slope)
        *slope = ((6 * t2 - 6 * t) * y0 + (3 * t2 - 4 * t + 1) * m0 + (-6 * t2 + 6 * t) * y1 +
                  (3 * t2 - 2 * t) * m1) / h;
    return h00 * y0 + h10 * m0 + h01 * y1 + h11 * m1;
}

// ---------------------------------------------------------------- fL and fPE together

void nm_mcurve2_build(nm_mcurve2 *c, const nm_bezier *act, const nm_bezier *pas)
{
    c->x0 = fmin(act->x0, pas->x0);
    c->x1 = fmax(act->x1, pas->x1);
    c->h = (c->x1 - c->x0) / (NM_MCURVE_N - 1);
    bezier_walk wa = {.b = act, .s = -1}, wp = {.b = pas, .s = -1};
    for (int i = 0; i < NM_MCURVE_N; i++) {
        double x = i == NM_MCURVE_N - 1 ? c->x1 : c->x0 + c->h * i;
        c->v[i][0] = walk_eval(&wa, x, &c->v[i][1]);
        c->v[i][2] = walk_eval(&wp, x, &c->v[i][3]);
    }
}

void nm_mcurve2_eval(const nm_mcurve2 *c, double x, double *fl, double *dfl, double *fp,
                     double *dfp)
{
    int i;
    double t;
    if (x <= c->x0 || x >= c->x1) { // linear with the end slopes
        i = x <= c->x0 ? 0 : NM_MCURVE_N - 1;
        double dx = x - (i ? c->x1 : c->x0);
        if (dfl) {
            *dfl = c->v[i][1];
            *dfp = c->v[i][3];
        }
        *fl = c->v[i][0] + c->v[i][1] * dx;
        *fp = c->v[i][2] + c->v[i][3] * dx;
        return;
    }
    double s = (x - c->x0) / c->h;
    i = (int)s;
    if (i > NM_MCURVE_N - 2)
        i = NM_MCURVE_N - 2;
    t = s - i;
    double h = c->h, t2 = t * t, t3 = t2 * t;
    double h00 = 2 * t3 - 3 * t2 + 1, h10 = t3 - 2 * t2 + t, h01 = -2 * t3 + 3 * t2, h11 = t3 - t2;
    *fl = h00 * c->v[i][0] + h * (h10 * c->v[i][1] + h11 * c->v[i + 1][1]) + h01 * c->v[i + 1][0];
    *fp = h00 * c->v[i][2] + h * (h10 * c->v[i][3] + h11 * c->v[i + 1][3]) + h01 * c->v[i + 1][2];
    if (!dfl)
        return;
    double g00 = (6 * t2 - 6 * t) / h, g10 = 3 * t2 - 4 * t + 1, g01 = -g00, g11 = 3 * t2 - 2 * t;
    *dfl = g00 * c->v[i][0] + g10 * c->v[i][1] + g01 * c->v[i + 1][0] + g11 * c->v[i + 1][1];
    *dfp = g00 * c->v[i][2] + g10 * c->v[i][3] + g01 * c->v[i + 1][2] + g11 * c->v[i + 1][3];
}
