/* the ligament law (DESIGN.md "The model", item 2; seed 002 eq. 1-4 as the Kuo plugin
 * implements them, reference/kuo_ligament_model.json; seed 000 Figure 12 for the traumatic zone)
 *
 *   sigma(e) = 0                                   e <= 0
 *            = E_toe e                             0 < e <= e_toe
 *            = E_toe e_toe + E_lin (e - e_toe)     e_toe < e <= e_trauma
 *   traumatic: the slope falls linearly from E_lin at e_trauma to 0 at e_fail (SIMon BC);
 *   past e_fail the stress stays at its peak, or drops to 0 once ruptured (progressive rupture).
 *   F = s(v) A sigma(e) + c v while taut,  s(v) = 1 + m_rate ln(v / v_ref) for v > v_ref.
 *
 * The two kinks are rounded over a width w = min(1 % strain, e_toe / 5): slack to toe by the
 * cubic E_toe (2 e^2 / w - e^3 / w^2) on 0 < e < w (zero at and below e = 0, so a ligament at
 * its rest length carries nothing and the neutral posture is force-free), toe to linear by a
 * quadratic blend centred on e_toe. The law is C1 everywhere, which the implicit integrator
 * needs, and equals the piecewise law outside the blends.
 *
 * The rate factor's kink at v_ref (slope 0 below, m_rate / v_ref above) is rounded the same way
 * in z = ln(v / v_ref): s = 1 + m_rate rho(z), rho(z) = max(z, 0) replaced by the quadratic
 * (z + d)^2 / (4 d) for |z| < d, d = RATE_BLEND = 0.25, i.e. for v_ref e^-0.25 < v < v_ref e^0.25
 * (7.8 to 12.8 mm/s at v_ref = 10 mm/s). s is C1, equals the law outside that band and differs
 * from it inside by at most m_rate d / 4 (0.08 for m_rate = 1.3, at v = v_ref). The kink cost the
 * implicit integrator steps at every crossing (75 ligaments cross v_ref several times in a
 * pulse): 10 to 15 % of the steps of bench_pulse's 15 g pulse (1011 to 858 with stock BDF
 * dense at rtol 1e-4), and accuracy.
 *
 * nm_ligament_tension_d also returns the tension's partial derivatives (analytic Jacobian). */
#include <math.h>

#include "neckmon/dyn.h"

#define RATE_BLEND 0.25                  /* half width of the rate factor's rounding, in ln v */
#define RATE_BLEND_LO 0.7788007830714049 /* exp(-RATE_BLEND) */

// width of the rounded corners
static double blend_width(const nm_ligament *l)
{
    double w = 0.2 * l->e_toe;
    return w < 0.01 ? w : 0.01;
}

// the law without the traumatic zone: piecewise linear with rounded kinks; *slope = dsigma/de
static double stress_elastic(const nm_ligament *l, double e, double *slope)
{
    double w = blend_width(l), h = 0.5 * w;
    if (e <= 0.0) {
        *slope = 0.0;
        return 0.0;
    }
    if (e < w) { // slack -> toe: a cubic from (0, 0, slope 0) onto the toe line at w
        double u = e / w;
        *slope = l->E_toe * u * (4.0 - 3.0 * u);
        return l->E_toe * e * u * (2.0 - u);
    }
    double et = l->e_toe;
    if (e <= et - h) {
        *slope = l->E_toe;
        return l->E_toe * e;
    }
    if (e < et + h) { // toe -> linear
        double s = e - et + h;
        *slope = l->E_toe + (l->E_lin - l->E_toe) * s / w;
        return l->E_toe * e + (l->E_lin - l->E_toe) * s * s / (2.0 * w);
    }
    *slope = l->E_lin;
    return l->E_toe * et + l->E_lin * (e - et);
}

// sigma(e) and its slope
static double stress(const nm_ligament *l, double e, double *slope)
{
    double etr = l->e_trauma;
    if (e <= etr)
        return stress_elastic(l, e, slope);
    double ds0, s0 = stress_elastic(l, etr, &ds0), span = l->e_fail - etr;
    if (e >= l->e_fail) {
        *slope = 0.0;
        return s0 + l->E_lin * span / 2.0;
    }
    double x = e - etr;
    *slope = l->E_lin * (1.0 - x / span);
    return s0 + l->E_lin * (x - x * x / (2.0 * span));
}

double nm_ligament_stress(const nm_ligament *l, double e)
{
    double slope;
    return stress(l, e, &slope);
}

// the rate factor s(v) = 1 + m_rate ln(v / v_ref) past v_ref, rounded around v_ref; *slope = ds/dv
// (slope NULL: the value alone, a division fewer)
static double rate_factor(const nm_ligament *l, double v, double *slope)
{
    if (slope)
        *slope = 0.0;
    if (v <= l->v_ref * RATE_BLEND_LO)
        return 1.0;
    double z = log(v / l->v_ref);
    if (z >= RATE_BLEND) {
        if (slope)
            *slope = l->m_rate / v;
        return 1.0 + l->m_rate * z;
    }
    double zb = z + RATE_BLEND;
    if (slope)
        *slope = l->m_rate * zb / (2.0 * RATE_BLEND * v);
    return 1.0 + l->m_rate * zb * zb / (4.0 * RATE_BLEND);
}

/* the tension and, unless df_de is NULL, its partial derivatives (without them the rate factor's
 * slope, a division, is not made) */
static double tension(const nm_ligament *l, double e, double v, const nm_dyn_options *opt,
                      int ruptured, double *df_de, double *df_dv)
{
    if (df_de)
        *df_de = *df_dv = 0.0;
    if (ruptured && opt->progressive_rupture)
        return 0.0;
    double dsigma, sigma = stress(l, e, &dsigma);
    if (sigma <= 0.0)
        return 0.0;
    double s = 1.0, ds = 0.0;
    if (opt->rate_effects)
        s = rate_factor(l, v, df_de ? &ds : NULL);
    double f = s * l->area * sigma, fe = s * l->area * dsigma, fv = ds * l->area * sigma;
    if (opt->damping && e > 0.0) {
        f += l->damping * v;
        fv += l->damping;
    }
    if (f <= 0.0)
        return 0.0;
    if (df_de) {
        *df_de = fe;
        *df_dv = fv;
    }
    return f;
}

double nm_ligament_tension_d(const nm_ligament *l, double e, double v, const nm_dyn_options *opt,
                             int ruptured, double *df_de, double *df_dv)
{
    return tension(l, e, v, opt, ruptured, df_de, df_dv);
}

double nm_ligament_tension(const nm_ligament *l, double e, double v, const nm_dyn_options *opt,
                           int ruptured)
{
    return tension(l, e, v, opt, ruptured, NULL, NULL);
}

// 3-point Gauss-Legendre on [a, b]: exact for the quadratic pieces of the law
static double gauss3(const nm_ligament *l, double a, double b)
{
    static const double x[3] = {-0.7745966692414834, 0.0, 0.7745966692414834};
    static const double wt[3] = {5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0};
    double c = 0.5 * (a + b), h = 0.5 * (b - a), s = 0;
    for (int i = 0; i < 3; i++)
        s += wt[i] * nm_ligament_stress(l, c + h * x[i]);
    return s * h;
}

double nm_ligament_energy(const nm_ligament *l, double e)
{
    double w = blend_width(l), h = 0.5 * w;
    double br[6] = {0.0, w, l->e_toe - h, l->e_toe + h, l->e_trauma, l->e_fail};
    for (int i = 1; i < 6; i++) // keep the breakpoints ordered whatever the deck says
        for (int j = i; j > 0 && br[j] < br[j - 1]; j--) {
            double t = br[j];
            br[j] = br[j - 1];
            br[j - 1] = t;
        }
    double a = 0.0, sum = 0;
    if (e <= a)
        return 0.0;
    for (int k = 1; k < 6 && a < e; k++) {
        double b = br[k] < e ? br[k] : e;
        if (b > a) {
            sum += gauss3(l, a, b);
            a = b;
        }
    }
    if (e > a) // past failure: constant stress
        sum += nm_ligament_stress(l, e) * (e - a);
    return sum * l->area * l->l0;
}
