/* How fast a shear run may go (physics.md section 7): the axial rate that holds an
   inertial number, and the time step that the contact stiffness allows.  Small
   inline functions: fix triax calls them, step_api.cpp exports them with C linkage
   for tests and the cost model (one implementation).

   Inertial number I = eps_dot d50 sqrt(rho / p'), so the rate that holds a target I is
     eps_dot_I = I sqrt(p' / rho) / d50                (p' <= 0: the lowest rate),
   held within [rate_min, rate_max] and changed by at most a factor (1 +- change)
   per update, so that the rate follows p' smoothly (the servo sees no jumps).

   Time step from the contact stiffness (YADE's GlobalStiffnessTimeStepper is the
   anchor).  Per particle i, over its contacts c with unit normal n and the law's
   tangents k_n = dF_n/d delta and k_t:
     K_a   = sum_c k_n n_a^2 + k_t (1 - n_a^2)           translational, axis a
     K_r,a = sum_c k_t l_i^2 (1 - n_a^2)                 rotational, lever l_i = R_i - delta/2
     dt_i  = min_a ( sqrt(m_i / K_a), sqrt(I_i / K_r,a) ),  I_i = 2/5 m_i R_i^2,
   and the step is safety x min_i dt_i (particles without contacts do not limit it),
   never above dt_max, and larger than the last step by at most a factor (1 + growth)
   per update (a smaller step applies at once).  For one mass on one spring the
   central-difference scheme is stable up to 2 sqrt(m/k): safety 1 is half of that. */

#ifndef TRIAXSTYLES_STEP_LAW_H
#define TRIAXSTYLES_STEP_LAW_H

#include <cmath>

namespace TriaxStep {

/* the rate [1/s] that holds inertial number `inertial` at p' [Pa], density rho [kg/m3]
   and d50 [m]; 0 where p' <= 0 */
inline double inertial_rate(double inertial, double p_eff, double rho, double d50)
{
  return p_eff > 0.0 ? inertial * std::sqrt(p_eff / rho) / d50 : 0.0;
}

/* `target` within [lo, hi], and within a factor (1 +- change) of `previous` (> 0) */
inline double bounded_update(double previous, double target, double lo, double hi, double change)
{
  double v = target < lo ? lo : (target > hi ? hi : target);
  if (previous > 0.0) {
    const double up = previous * (1.0 + change), down = previous * (1.0 - change);
    if (v > up) v = up;
    if (v < down) v = down;
  }
  return v;
}

/* the next axial rate of a run holding inertial number `inertial`: previous <= 0 at
   the start of a run (no bound on the change then) */
inline double next_rate(double previous, double inertial, double p_eff, double rho, double d50,
                        double rate_min, double rate_max, double change)
{
  return bounded_update(previous, inertial_rate(inertial, p_eff, rho, d50), rate_min, rate_max,
                        change);
}

/* one particle's stiffness sums */
struct Stiffness {
  double k[3] = {0.0, 0.0, 0.0};     // translational, per axis [N/m]
  double kr[3] = {0.0, 0.0, 0.0};    // rotational, per axis [N m]
};

/* add one contact of particle i: unit normal n, law tangents kn, kt [N/m], lever [m] */
inline void add_contact(Stiffness &s, const double n[3], double kn, double kt, double lever)
{
  for (int a = 0; a < 3; a++) {
    const double n2 = n[a] * n[a];
    s.k[a] += kn * n2 + kt * (1.0 - n2);
    s.kr[a] += kt * lever * lever * (1.0 - n2);
  }
}

/* the critical-step estimate sqrt(m/K) of one particle of mass m [kg], radius r [m];
   a huge value if it has no contact */
inline double particle_step(const Stiffness &s, double mass, double radius)
{
  const double inertia = 0.4 * mass * radius * radius;
  double dt = HUGE_VAL;
  for (int a = 0; a < 3; a++) {
    if (s.k[a] > 0.0) dt = std::fmin(dt, std::sqrt(mass / s.k[a]));
    if (s.kr[a] > 0.0) dt = std::fmin(dt, std::sqrt(inertia / s.kr[a]));
  }
  return dt;
}

/* the next time step from the smallest particle step `min_step` (HUGE_VAL: no
   contacts anywhere): safety x min_step, at most dt_max, at most (1 + growth) x
   previous (previous <= 0: no bound) */
inline double next_step(double previous, double min_step, double safety, double dt_max,
                        double growth)
{
  double dt = std::isfinite(min_step) ? safety * min_step : dt_max;
  if (dt > dt_max) dt = dt_max;
  if (previous > 0.0 && dt > previous * (1.0 + growth)) dt = previous * (1.0 + growth);
  return dt;
}

}    // namespace TriaxStep

#endif
