/* Contact laws of pair style triax/contact (physics.md section 2), as small
   inline functions.  The pair style inlines them in its hot loop and
   contact_api.cpp exports them with C linkage, so tests call the very code
   the pair style runs (no formula is written twice).

   Per contact: R* = (1/R_i + 1/R_j)^-1, E* = G/(1-nu), overlap delta > 0.

   Smooth (Sq = 0), simplified Hertz-Mindlin:
     F_n = 4/3 E* sqrt(R*) delta^1.5,  dF_n/ddelta = 2 E* a,  k_t = 4 G a/(2-nu),
     a = sqrt(R* delta).
   The moduli are derived from E = 2G(1+nu) with the same operations, in the
   same order, as stock pair granular hertz/material + mindlin/force
   (E* = 1/(2(1-nu^2)/E), k_t/a = 8/(4(2-nu)(1+nu)/E)), so that a stock
   cross-check can agree to the last bit; mathematically E* = G/(1-nu) and
   k_t/a = 4G/(2-nu).

   Rough (Sq > 0), Otsubo et al. (2017), with sigma* = sqrt(2) Sq (default) or Sq:
     delta_1 = 0.82 sigma*, delta_2 = 1.24 sigma*,
     N_T1 = sigma* E* sqrt(2 R* sigma*), N_T2 = 100 N_T1,
     delta_T2 = (3 N_T2/(4 E* sqrt(R*)))^(2/3) + delta_1 + delta_2,
     b = 2 E* sqrt(R*(delta_T2-delta_1-delta_2)) (delta_T2-delta_1)/N_T2,
     delta_T1 = (delta_T2-delta_1)(N_T1/N_T2)^(1/b) + delta_1,
     c = b (N_T2/N_T1) delta_T1 (delta_T2-delta_1)^-b (delta_T1-delta_1)^(b-1);
     N = N_T1 (delta/delta_T1)^c                          delta <= delta_T1
       = N_T2 ((delta-delta_1)/(delta_T2-delta_1))^b      delta_T1 < delta <= delta_T2
       = 4/3 E* sqrt(R*) (delta-delta_1-delta_2)^1.5      delta > delta_T2
     k_t = 2(1-nu)/(2-nu) dN/ddelta.
   All of delta_T1/sigma*, delta_T2/sigma*, b and c are independent of R*, E*
   and sigma* (the laws scale exactly), so they are computed once.

   Speed: the power laws are rewritten so that each contact needs one sqrt
   (as in the smooth law) and one power x^q with a small exponent q
   (q = c - 5/2 or b - 3/2), evaluated from tables in a few nanoseconds
   (PowSmall, a few ulp), and no division:
     regime 1: N = C1 E* a delta^2 delta^(c-5/2),        a = sqrt(R* delta)
     regime 2: N = C2 E* a s s^(b-3/2),  s = delta - delta_1, a = sqrt(R* s)
     regime 3: N = 4/3 E* a s,           s = delta - delta_1 - delta_2, a = sqrt(R* s)
   with C1 = sqrt(2) sigma*^1.5 delta_T1^-c and C2 = 100 sqrt(2) sigma*^1.5 (delta_T2-delta_1)^-b.
*/

#ifndef TRIAXSTYLES_CONTACT_LAW_H
#define TRIAXSTYLES_CONTACT_LAW_H

#include <cmath>
#include <cstdint>
#include <cstring>

namespace TriaxLaw {

static constexpr double FOURTHIRDS = 1.33333333333333333333;    // as in stock pair granular
static constexpr double D1_FACTOR = 0.82;                       // delta_1 / sigma*
static constexpr double D2_FACTOR = 1.24;                       // delta_2 / sigma*
static constexpr double LOAD_RATIO = 100.0;                     // N_T2 / N_T1 (T = 200 vs T = 2)
// as stock: a stored force is turned onto the new tangent plane only where its normal
// part exceeds this fraction of its Coulomb limit (tangential and rolling alike)
static constexpr double FRAME_EPSILON = 1e-10;

/* x^q for x > 0 with a small exponent |q| < 1, to a few ulp:
   x = 2^e m, m in [1,2); m = c_i (1+r) with c_i the centre of one of 256
   intervals (|r| < 2^-9), (1+r)^q by its binomial series to r^5
   (truncation < 1e-18).  2^(q e) and c_i^q come from tables built with
   std::pow.  Zero, subnormal, infinite and NaN arguments fall back to std::pow. */

class PowSmall {
 public:
  explicit PowSmall(double q) : q_(q)
  {
    // (2^k)^q, the power of an exact argument (q k would round)
    for (int e = 1; e < 2047; e++) expo_[e] = std::pow(std::ldexp(1.0, e - 1023), q);
    expo_[0] = expo_[2047] = 0.0;    // not used: fall back to std::pow
    for (int i = 0; i < 256; i++) {
      const double ci = 1.0 + (i + 0.5) / 256.0;
      mant_[i] = std::pow(ci, q);
      inv_[i] = 1.0 / ci;
    }
    k_[0] = q;
    for (int n = 1; n < 5; n++) k_[n] = k_[n - 1] * (q - n) / (n + 1);
  }

  double exponent() const { return q_; }

  inline double operator()(double x) const
  {
    uint64_t bits;
    std::memcpy(&bits, &x, sizeof(bits));
    const unsigned e = (unsigned) (bits >> 52);    // sign bit included: x < 0 -> e >= 2048
    if (e - 1u >= 2046u) return std::pow(x, q_);    // 0, subnormal, inf, nan, negative
    const unsigned i = (unsigned) (bits >> 44) & 0xffu;
    const uint64_t mbits = (bits & 0x000fffffffffffffULL) | 0x3ff0000000000000ULL;
    double m;
    std::memcpy(&m, &mbits, sizeof(m));
    const double r = m * inv_[i] - 1.0;
    const double p = 1.0 + r * (k_[0] + r * (k_[1] + r * (k_[2] + r * (k_[3] + r * k_[4]))));
    return expo_[e] * mant_[i] * p;
  }

 private:
  double q_;
  double k_[5];
  double expo_[2048];
  double mant_[256];
  double inv_[256];
};

/* the dimensionless shape of the rough law (sigma* = R* = E* = 1) */

struct RoughShape {
  double d1, d2;      // delta_1/sigma*, delta_2/sigma*
  double dt1, dt2;    // delta_T1/sigma*, delta_T2/sigma*
  double b, c;        // exponents of the transition and asperity regimes
  double c1, c2;      // C1, C2 at sigma* = 1 (see the header comment)
};

inline RoughShape make_rough_shape()
{
  RoughShape s;
  s.d1 = D1_FACTOR;
  s.d2 = D2_FACTOR;
  const double nt1 = std::sqrt(2.0);    // sigma* E* sqrt(2 R* sigma*)
  const double nt2 = LOAD_RATIO * nt1;
  s.dt2 = std::pow(3.0 * nt2 / 4.0, 2.0 / 3.0) + s.d1 + s.d2;
  s.b = 2.0 * std::sqrt(s.dt2 - s.d1 - s.d2) * (s.dt2 - s.d1) / nt2;
  s.dt1 = (s.dt2 - s.d1) * std::pow(nt1 / nt2, 1.0 / s.b) + s.d1;
  s.c = s.b * (nt2 / nt1) * s.dt1 * std::pow(s.dt2 - s.d1, -s.b) * std::pow(s.dt1 - s.d1, s.b - 1.0);
  s.c1 = nt1 * std::pow(s.dt1, -s.c);
  s.c2 = nt2 * std::pow(s.dt2 - s.d1, -s.b);
  return s;
}

/* shape and power tables, built once (thread-safe static initialisation) */

struct RoughTables {
  RoughShape shape;
  PowSmall pow1;    // x^(c - 5/2)
  PowSmall pow2;    // x^(b - 3/2)
  RoughTables(const RoughShape &s) : shape(s), pow1(s.c - 2.5), pow2(s.b - 1.5) {}
};

inline const RoughTables &rough_tables()
{
  static const RoughTables tables(make_rough_shape());
  return tables;
}

/* material constants of one law (one pair style instance) */

struct Material {
  double gmod, poisson, mu, sq;
  int sigma_sqrt2;    // 1: sigma* = sqrt(2) Sq, 0: sigma* = Sq

  double emod;      // E = 2 G (1 + nu)
  double estar;     // E*
  double kn;        // 4/3 E*: F_n = kn a delta (smooth)
  double kn15;      // 2 E*: dF_n/ddelta = kn15 a (smooth)
  double kt;        // k_t = kt a (smooth)
  double tratio;    // k_t / (dF_n/ddelta) = 2(1-nu)/(2-nu)

  int rough;                  // Sq > 0
  double sigma;               // sigma*
  double d1, d12, dt1, dt2;   // delta_1, delta_1 + delta_2, delta_T1, delta_T2 [m]
  double c1e, c2e;            // C1 E*, C2 E* (dimensional)
  double b, c;
};

inline double sigma_star(double sq, int sigma_sqrt2)
{
  return sigma_sqrt2 ? std::sqrt(2.0) * sq : sq;
}

inline Material make_material(double gmod, double poisson, double mu, double sq, int sigma_sqrt2)
{
  Material m;
  m.gmod = gmod;
  m.poisson = poisson;
  m.mu = mu;
  m.sq = sq;
  m.sigma_sqrt2 = sigma_sqrt2;

  // stock pair granular: hertz/material E -> 4/3 mix_stiffnessE(E,E,nu,nu),
  // mindlin/force NULL -> 8 mix_stiffnessG(E,E,nu,nu)
  m.emod = 2.0 * gmod * (1.0 + poisson);
  const double fe = (1 - poisson * poisson) / m.emod;
  m.estar = 1 / (fe + fe);
  m.kn = FOURTHIRDS * m.estar;
  m.kn15 = 2.0 * m.estar;
  const double fg = 2 * (2 - poisson) * (1 + poisson) / m.emod;
  m.kt = 8.0 * (1 / (fg + fg));
  m.tratio = 2.0 * (1.0 - poisson) / (2.0 - poisson);

  m.rough = sq > 0.0;
  const RoughShape &s = rough_tables().shape;
  m.b = s.b;
  m.c = s.c;
  m.sigma = sigma_star(sq, sigma_sqrt2);
  m.d1 = s.d1 * m.sigma;
  m.d12 = (s.d1 + s.d2) * m.sigma;
  m.dt1 = s.dt1 * m.sigma;
  m.dt2 = s.dt2 * m.sigma;
  if (m.rough) {
    const double s15 = m.sigma * std::sqrt(m.sigma);
    m.c1e = s.c1 * s15 * std::pow(m.sigma, -s.c) * m.estar;
    m.c2e = s.c2 * s15 * std::pow(m.sigma, -s.b) * m.estar;
  } else {
    m.c1e = m.c2e = 0.0;
  }
  return m;
}

/* ---------------------------------------------------------------------- */

/* smooth Hertz: returns F_n, sets dfn = dF_n/ddelta and kt = k_t */

inline double hertz_law(const Material &m, double delta, double rstar, double &dfn, double &kt)
{
  const double a = std::sqrt(delta * rstar);    // contact radius, as stock: sqrt(delta R*)
  dfn = m.kn15 * a;
  kt = m.kt * a;
  return m.kn * a * delta;
}

/* one regime of the rough law (1 asperity, 2 transition, 3 shifted Hertz),
   evaluated whatever delta is (tests compare regimes at the thresholds) */

inline double rough_regime(const Material &m, const RoughTables &t, int regime, double delta,
                           double rstar, double &dfn, double &kt)
{
  double fn;
  if (regime == 1) {
    const double a = std::sqrt(rstar * delta);
    const double p = m.c1e * t.pow1(delta);
    const double pa = p * a * delta;
    fn = pa * delta;
    dfn = m.c * pa;
  } else if (regime == 2) {
    const double s = delta - m.d1;
    const double a = std::sqrt(rstar * s);
    const double pa = m.c2e * t.pow2(s) * a;
    fn = pa * s;
    dfn = m.b * pa;
  } else {
    const double s = delta - m.d12;
    const double a = std::sqrt(rstar * s);
    fn = m.kn * a * s;
    dfn = m.kn15 * a;
  }
  kt = m.tratio * dfn;
  return fn;
}

inline int rough_regime_of(const Material &m, double delta)
{
  return (delta <= m.dt1) ? 1 : ((delta <= m.dt2) ? 2 : 3);
}

inline double rough_law(const Material &m, const RoughTables &t, double delta, double rstar,
                        double &dfn, double &kt)
{
  return rough_regime(m, t, rough_regime_of(m, delta), delta, rstar, dfn, kt);
}

/* the law selected at compile time: the smooth instance has no rough branch */

template <int ROUGH>
inline double normal_law(const Material &m, const RoughTables &t, double delta, double rstar,
                         double &dfn, double &kt)
{
  if (ROUGH) return rough_law(m, t, delta, rstar, dfn, kt);
  return hertz_law(m, delta, rstar, dfn, kt);
}

inline double contact_law(const Material &m, double delta, double rstar, double &dfn, double &kt)
{
  if (m.rough) return rough_law(m, rough_tables(), delta, rstar, dfn, kt);
  return hertz_law(m, delta, rstar, dfn, kt);
}

/* 1/|F_t| kept beside F_t in the pair style's per-contact entries: the rescale
   after the frame rotation needs it, and stored it is off the critical path of
   the next step.  0 for F_t = 0 (it is then never used). */

inline double inv_norm(double h1, double h2, double h3)
{
  const double m2 = h1 * h1 + h2 * h2 + h3 * h3;
  return m2 > 0.0 ? 1.0 / std::sqrt(m2) : 0.0;
}

/* a stored contact force (f1, f2, f3) projected onto the tangent plane of the new normal
   n, its magnitude kept: F <- (F - (F.n) n) / sqrt(1 - e), e = (F.n)^2/|F|^2 = (dot inv)^2
   with dot = F.n and inv = 1/|F| kept from the previous step; the factor by its series
   below e = 1e-6 (a step turns the plane by a small angle: e ~ 1e-10), exactly above.
   The tangential force and the rolling spring use it. */

inline void project_keeping_magnitude(double &f1, double &f2, double &f3, double dot, double inv,
                                      double nx, double ny, double nz)
{
  const double rn = dot * inv;
  const double e = rn * rn;
  double scale;
  if (e < 1e-6) {
    scale = 1.0 + e * (0.5 + 0.375 * e);
  } else {
    const double shr2 = f1 * f1 + f2 * f2 + f3 * f3;
    const double p1 = f1 - dot * nx, p2 = f2 - dot * ny, p3 = f3 - dot * nz;
    const double prj2 = p1 * p1 + p2 * p2 + p3 * p3;
    scale = (prj2 > 0.0) ? std::sqrt(shr2 / prj2) : 0.0;
  }
  f1 = (f1 - dot * nx) * scale;
  f2 = (f2 - dot * ny) * scale;
  f3 = (f3 - dot * nz) * scale;
}

/* Rolling resistance (physics.md section 10): a spring-dashpot-slider on the
   relative rolling displacement, with the kinematics of stock pair granular
   `rolling sds k gamma mu_r` (Wang et al. 2015, Particuology 23, Eq. 31):
     v_roll = R* (w_i - w_j) x n                 (R* = R_i R_j/(R_i + R_j));
     the spring's force F_s = -k u (u the rolling displacement) is projected
     onto the new tangent plane keeping its magnitude (when |F_s.n| > 1e-10
     mu_r F_n), then F_s <- F_s - k v_roll dt;
     F_r = F_s - gamma v_roll, capped at |F_r| <= mu_r F_n, where the spring is
     reset to the slider's force: F_s = mu_r F_n F_r/|F_r| + gamma v_roll;
     torques R* n x F_r on i and -R* n x F_r on j.
   Stock keeps u and computes -k u; this law keeps F_s, the same for a constant
   k up to rounding, and incremental (as the tangential law, and PFC's rolling
   model) when k follows the contact (k = kr k_t, see pair_triax_contact.h).
   Keeping the force makes a run restarted from a file continue as an unbroken
   one: the first force evaluation of a run (update = 0: F_s is not updated)
   gives the last step's F_r again (with gamma = 0), and caps it only if it
   exceeds mu_r F_n by more than rounding (mu_r lowered between runs).
   Written for speed with changes of rounding only (as the tangential law in the pair
   style): the rescale after the projection is 1/sqrt(1-e), e = (F_s.n)^2/|F_s|^2, by its
   series below e = 1e-6, with 1/|F_s| kept beside F_s (fs[3], computed at the end of the
   previous step, off the critical path of this one), and the slider is branch-free
   (selects, not jumps: in a sheared packing the contacts at the slider and below it are
   mixed, and a mispredicted jump per contact cost more than the rest of the law).
   fs: F_s and 1/|F_s| (0 for F_s = 0), fr: F_r; n the unit normal, vrl the rolling
   velocity. */


inline void rolling_law(const double *n, const double *vrl, double k, double gamma,
                        double frcrit, double dt, int update, double *fs, double *fr)
{
  double s0 = fs[0], s1 = fs[1], s2 = fs[2];
  if (update) {
    const double sdotn = s0 * n[0] + s1 * n[1] + s2 * n[2];
    if (std::fabs(sdotn) > FRAME_EPSILON * frcrit)
      project_keeping_magnitude(s0, s1, s2, sdotn, fs[3], n[0], n[1], n[2]);
    const double kdt = k * dt;
    s0 -= kdt * vrl[0];
    s1 -= kdt * vrl[1];
    s2 -= kdt * vrl[2];
  }
  fr[0] = s0 - gamma * vrl[0];
  fr[1] = s1 - gamma * vrl[1];
  fr[2] = s2 - gamma * vrl[2];
  // the slider: c = mu_r F_n/|F_r| where |F_r| exceeds it (at a run's first evaluation by
  // more than rounding), else exactly 1; as stock, no spring (F_s = 0) gives no force there
  const double mag = std::sqrt(fr[0] * fr[0] + fr[1] * fr[1] + fr[2] * fr[2]);
  const double lim = update ? frcrit : frcrit * (1.0 + 1e-12);
  const bool slide = mag > lim;
  const bool spring = (s0 != 0.0) | (s1 != 0.0) | (s2 != 0.0);
  const double c = frcrit / ((slide ? mag : frcrit) + 1e-300);
  const double cf = (slide && !spring) ? 0.0 : c;
  fr[0] *= cf;
  fr[1] *= cf;
  fr[2] *= cf;
  const bool reset = slide && spring;
  s0 = reset ? fr[0] + gamma * vrl[0] : s0;
  s1 = reset ? fr[1] + gamma * vrl[1] : s1;
  s2 = reset ? fr[2] + gamma * vrl[2] : s2;
  if (update) {
    fs[0] = s0;
    fs[1] = s1;
    fs[2] = s2;
    // 1/|F_s|: without a dashpot F_s is F_r, whose magnitude is known (mu_r F_n where it
    // slid): no second square root (huge, and unused, at F_s = 0)
    fs[3] = gamma == 0.0 ? 1.0 / ((slide ? frcrit : mag) + 1e-300) : inv_norm(s0, s1, s2);
  }
}

}    // namespace TriaxLaw

#endif
