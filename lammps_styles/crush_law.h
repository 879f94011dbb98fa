/* ----------------------------------------------------------------------
   demtriax: the particle-crushing law of Hanley et al. (2015), as used by
   Keishing & Hanley (2020); physics.md section 5.  Header-only, shared by
   fix crush, the command crush/insert and the C entry points of
   crush_api.cpp (Python: demtriax.crushing), so the law is written once.

   Size effect: sigma_0,d = sigma_0 (d/d_0)^(-3/m).
   Survival: the linear trendline P_s = a (sigma/sigma_0,d) + b.

   a, b: given (the default, the Aio sand line of the authors' code family,
   a = -0.5882, b = 1.0: sigma_f uniform on [0, 1.70] sigma_0,d), or
   [choice, the earlier default] the least-squares fit of the line to the
   Weibull survival curve W(x) = exp(-x^m), x = sigma/sigma_0,d, over the x
   range in which W runs from 0.95 down to 0.05, subject to the line passing
   through (1, s0) with s0 = survival_at_sigma0 (a + b = s0).  Writing the
   line as s0 + a (x - 1), the constrained least-squares slope is
       a = int (W(x) - s0)(x - 1) dx / int (x - 1)^2 dx,   b = s0 - a,
   evaluated by composite Simpson's rule (2000 intervals).  For m = 4.2,
   s0 = 0.37: a = -1.29919, b = 1.66919, sigma_f/sigma_0,d in [0.5151, 1.2848].
   A linear survival function means sigma_f is uniform between the
   strengths at which the line gives P_s = 1 and P_s = 0:
       x in [(b - 1)/(-a), b/(-a)]   (clipped below at X_FLOOR > 0).
   Draw U ~ U(0,1), solve P_s = U:  x = (U - b)/a;  F_f = sigma_f d^2.

   Failure criteria (fix crush keyword criterion):
   - max_force (the paper's text): a particle fails when its largest normal
     contact force reaches F_f; the criterion's value is F_max / F_f.
   - christensen (the authors' code family): Christensen's (2000)
     two-parameter criterion for brittle isotropic materials on the grain's
     average stress tensor sigma_ij = (1/V_p) sum_c f_i l_j (symmetrised;
     here tension positive, as the criterion is written),
         chi I1 / C + 3 (chi + 1) J2 / C^2 >= 1,
     I1 = sigma_kk, J2 = s_ij s_ij / 2, with C the uniaxial compressive and
     T = C / (chi + 1) the tensile strength (chi = C/T - 1); the value is the
     left side.  In the invariants kappa = (chi + 1) C / sqrt(3) of the code
     family it reads (chi) kappa I1 / sqrt(3) + (chi + 1)^2 J2 >=
     kappa^2 / (chi + 1).  C follows from the particle's crushing force F_f
     (the survival line above) as Russell & Muir Wood (2009) relate a point
     load to the strength: the contact pressure of F_f on a rigid flat,
         C = alpha K(nu) F_f / A,  A = pi (3 F_f r / (4 E'))^(2/3),
         E' = E / (1 - nu^2),  E = 2 G (1 + nu),
         K(nu) = 3 (3/32 + sqrt2/24 + nu (sqrt2/12 - 1/4)
                     + nu^2 (1/2 - sqrt2/3)) / ((2 - sqrt2)(1 + nu)),
     times a factor alpha (the code family's example: 0.001, "because the
     particles tend to be far too strong").  [choice] K takes Poisson's
     ratio, as the elastic solution it comes from; the code family passes
     its friction coefficient there (K(0.2) = 0.544, K(0.25) = 0.497).

   Redraw after a failure (physics.md section 5; the paper: "its crushing
   force is increased"): the new sigma_f is drawn from the new diameter's
   distribution conditioned on its crushing force exceeding the old one,
   sigma_f d_new^2 > F_old, that is sigma_f > F_old / d_new^2.  For the
   uniform distribution this is exactly the outcome of rejection sampling,
   done in one draw: uniform on [max(lo, F_old / d_new^2), hi].
   [choice] Where even the strongest particle of the new size, hi d_new^2,
   cannot exceed F_old (hi d^2 falls as d^(2 - 3/m) when d shrinks), the
   rejection sampling would never end: the particle gets sigma_f = hi, the
   largest force its size allows (`force_capped`).  Both criteria redraw so.

   Random numbers: counter-based (splitmix64 of seed, atom tag, draw
   number), so a particle's strengths do not depend on the rank count, the
   order of the atoms or on other particles.
------------------------------------------------------------------------- */
#ifndef DEMTRIAX_CRUSH_LAW_H
#define DEMTRIAX_CRUSH_LAW_H

#include <cmath>
#include <cstdint>

namespace TriaxCrush {

constexpr double X_FLOOR = 1.0e-6;    // smallest sigma_f/sigma_0,d drawn

// the Aio sand line of the authors' code family (physics.md section 5)
constexpr double AIO_SLOPE = -0.5882;
constexpr double AIO_INTERCEPT = 1.0;

struct Law {
  double m = 4.2;          // Weibull modulus
  double sigma0 = 7.6e8;   // Pa, characteristic strength at d0
  double d0 = 1.29e-3;     // m
  double s0 = 0.37;        // survival at sigma = sigma_0,d (fit_line only)
  double a = AIO_SLOPE, b = AIO_INTERCEPT;    // the trendline (given, or fit_line)
};

/* constrained least-squares line through (1, s0) fitted to exp(-x^m)
   over W in [0.05, 0.95] */
inline void fit_line(Law &law)
{
  const double m = law.m, s0 = law.s0;
  const double xlo = pow(-log(0.95), 1.0 / m), xhi = pow(-log(0.05), 1.0 / m);
  const int n = 2000;
  const double h = (xhi - xlo) / n;
  double num = 0.0, den = 0.0;
  for (int k = 0; k <= n; k++) {
    const double x = xlo + k * h;
    const double w = (k == 0 || k == n) ? 1.0 : ((k % 2) ? 4.0 : 2.0);
    num += w * (exp(-pow(x, m)) - s0) * (x - 1.0);
    den += w * (x - 1.0) * (x - 1.0);
  }
  law.a = num / den;
  law.b = s0 - law.a;
}

inline double sigma0_d(const Law &law, double d)
{
  return law.sigma0 * pow(d / law.d0, -3.0 / law.m);
}

// range of sigma_f/sigma_0,d: P_s = 1 at xmin, P_s = 0 at xmax
inline double xmin(const Law &law)
{
  const double x = (1.0 - law.b) / law.a;
  return x > X_FLOOR ? x : X_FLOOR;
}
inline double xmax(const Law &law)
{
  const double x = -law.b / law.a;
  return x > X_FLOOR ? x : X_FLOOR;
}

// survival probability at strength sigma for diameter d (clipped to [0,1])
inline double survival(const Law &law, double sigma, double d)
{
  const double p = law.a * sigma / sigma0_d(law, d) + law.b;
  return p < 0.0 ? 0.0 : (p > 1.0 ? 1.0 : p);
}

/* whether the crushing force F_old [N] is beyond the strongest particle of diameter d */
inline bool force_capped(const Law &law, double d, double f_old)
{
  return f_old >= xmax(law) * sigma0_d(law, d) * d * d;
}

/* strength sigma_f [Pa] for diameter d from U in (0,1), conditioned on the crushing
   force sigma_f d^2 exceeding f_old [N] (f_old <= 0: unconditioned; beyond the
   strongest particle of this size: that particle's strength) */
inline double strength(const Law &law, double d, double u, double f_old = 0.0)
{
  const double s0d = sigma0_d(law, d);
  double lo = xmin(law) * s0d;
  const double hi = xmax(law) * s0d;
  const double s_min = f_old / (d * d);
  if (s_min > lo) lo = s_min < hi ? s_min : hi;
  return lo + u * (hi - lo);
}

/* ---- Christensen's criterion (the authors' code family) ---- */

inline double rmw_factor(double nu)
{
  const double r2 = 1.41421356237309504880;
  return 3.0 * (3.0 / 32.0 + r2 / 24.0 + nu * (r2 / 12.0 - 0.25) + nu * nu * (0.5 - r2 / 3.0)) /
      ((2.0 - r2) * (1.0 + nu));
}

/* the uniaxial compressive strength C [Pa] of a particle of diameter d [m] whose crushing
   force is f_f [N], with Young's modulus e [Pa], Poisson's ratio nu and the factor alpha */
inline double compressive_strength(double f_f, double d, double e, double nu, double alpha)
{
  const double PI = 3.14159265358979323846;
  const double eflat = e / (1.0 - nu * nu);
  const double area = PI * pow(0.75 * f_f * 0.5 * d / eflat, 2.0 / 3.0);
  return alpha * rmw_factor(nu) * f_f / area;
}

/* Christensen's failure function chi I1/C + 3 (chi+1) J2/C^2 (>= 1: failure) of the stress
   s = xx yy zz xy xz yz [Pa], compression positive (as the cell's stresses) */
inline double christensen_value(const double *s, double c, double chi)
{
  const double i1 = -(s[0] + s[1] + s[2]);    // tension positive
  const double d01 = s[0] - s[1], d12 = s[1] - s[2], d20 = s[2] - s[0];
  const double j2 = (d01 * d01 + d12 * d12 + d20 * d20) / 6.0 + s[3] * s[3] + s[4] * s[4] +
      s[5] * s[5];
  return chi * i1 / c + 3.0 * (chi + 1.0) * j2 / (c * c);
}

/* ---- counter-based random numbers ---- */

inline uint64_t splitmix64(uint64_t z)
{
  z += 0x9E3779B97F4A7C15ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// U in (0,1) for (seed, stream, key, counter)
inline double uniform(uint64_t seed, uint64_t stream, uint64_t key, uint64_t counter)
{
  uint64_t h = splitmix64(seed);
  h = splitmix64(h ^ (stream * 0xD6E8FEB86659FD93ULL));
  h = splitmix64(h ^ key);
  h = splitmix64(h ^ (counter * 0xA0761D6478BD642FULL));
  return ((double) (h >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

enum Stream : uint64_t { STRENGTH = 1, INSERT = 2 };

}    // namespace TriaxCrush

#endif
