/* The bulk-modulus (BM) method: air in the pore fluid (Keishing & Hanley 2020,
   Sec. 2.2, 3.2, Appendix A).  Small inline functions: fix triax calls them
   every step, bm_api.cpp exports them with C linkage for tests and figures.

   The bound on the volume change is stated per unit of axial strain, so that it
   does not depend on the time step or the strain rate: a step that shortens the
   cell by d_eps_a may change its volume by at most D * |d_eps_a| (D the largest
   dilatancy rate |d eps_v / d eps_a|), and the excess held back decays by
   exp(-|d_eps_a| / decay_strain).  With the air-volume criterion (the paper's:
   |eps_v| never beyond the air in the pore fluid, (1 - S_r) n_0), the bound is
   also at most the air volume still free on the side the step moves to, spread
   over the axial strain left to the run's final strain. */
#ifndef TRIAXSTYLES_BM_LAW_H
#define TRIAXSTYLES_BM_LAW_H

#include <cmath>

namespace TriaxBM {

struct Params {
  double kw;             // bulk modulus of water K_w [Pa]
  double sr;             // degree of saturation S_r, 0 < S_r <= 1
  double patm;           // atmospheric pressure P_atm [Pa]
  double pmin_factor;    // lower bound of P_a as a fraction of P_atm
  double p_max;          // upper bound of P_a: the total confining stress sigma_3 [Pa]
  double dilatancy;      // largest |d eps_v / d eps_a| one step may apply, D
  double decay_strain;   // axial strain over which the stored excess decays by 1/e
  double ctf;            // continuous-time factor on Eq. 6 (Appendix A: 1/2)
  double air;            // air volume fraction (1 - S_r) n_0; < 0: no air criterion
  double final_strain;   // the run's final axial strain (the air criterion spreads to it)
};

struct State {
  double u;         // accumulated excess pore pressure [Pa]
  double p_abs;     // absolute fluid pressure P_a used this step [Pa]
  double kf;        // pore-fluid bulk modulus K_f this step [Pa]
  double stored;    // stored excess volumetric strain (carried to the next step)
  int capped;       // 1 if the bound limited this step
  int air_bound;    // 1 if the air criterion set this step's bound (tighter than D)
  double bound;     // the bound of this step, per unit axial strain
};

// Eq. 7: 1/K_f = 1/K_w + (1 - S_r)/P_a
inline double fluid_bulk_modulus(double p_abs, double sr, double kw)
{
  return 1.0 / (1.0 / kw + (1.0 - sr) / p_abs);
}

// the air in the pore fluid as a fraction of the total volume: (1 - S_r) n
inline double air_volume(double sr, double porosity)
{
  return (1.0 - sr) * porosity;
}

// P_a = P_atm + u, limited to pmin_factor*P_atm <= P_a <= sigma_3
inline double fluid_pressure(const Params &p, double u)
{
  double pa = p.patm + u;
  double lo = p.pmin_factor * p.patm;
  if (pa < lo) return lo;
  if (pa > p.p_max) return p.p_max;
  return pa;
}

/* The bound of one step per unit axial strain: D, or with the air criterion the
   air volume still free on the side of `direction` (+1 contraction, -1 dilation;
   eps_v compression positive) over the axial strain left, if that is smaller. */
inline double rate_bound(const Params &p, double direction, double eps_a, double eps_v,
                         double d_eps_a, int *air_bound)
{
  *air_bound = 0;
  if (p.air < 0.0) return p.dilatancy;
  double room = p.air - direction * eps_v;
  if (room < 0.0) room = 0.0;
  double left = p.final_strain - eps_a;
  if (left < d_eps_a) left = d_eps_a;    // at or past the final strain: what is left
  double air_rate = (left > 0.0) ? room / left : 0.0;
  if (air_rate < p.dilatancy) {
    *air_bound = 1;
    return air_rate;
  }
  return p.dilatancy;
}

/* Eq. 6 as a compressive volumetric strain: ctf * (du / K_f) * porosity. */
inline double fluid_strain(double ctf, double du, double kf, double porosity)
{
  return ctf * du / kf * porosity;
}

/* One time step.  dsig3 = sigma'_3(t) - sigma'_3(t - dt), so du = -dsig3 (Eq. 4);
   porosity = (V - V_s)/V; d_eps_a = |axial strain of this step|; eps_a, eps_v: the
   axial and volumetric strain since the start of shearing.  Returns the compressive volumetric strain to apply this step: ctf * (du/K_f) * porosity
   (Eq. 6 as a strain, times 1/2), plus the stored excess, limited to +-bound * d_eps_a;
   what the bound holds back is stored and decays with the axial strain. */
inline double step(const Params &p, State &s, double dsig3, double porosity, double d_eps_a,
                   double eps_a, double eps_v)
{
  double du = -dsig3;
  s.u += du;
  s.p_abs = fluid_pressure(p, s.u);
  s.kf = fluid_bulk_modulus(s.p_abs, p.sr, p.kw);
  double request = fluid_strain(p.ctf, du, s.kf, porosity) + s.stored;
  double da = std::fabs(d_eps_a);
  s.bound = rate_bound(p, request >= 0.0 ? 1.0 : -1.0, eps_a, eps_v, da, &s.air_bound);
  double cap = (da > 0.0) ? s.bound * da : 0.0;    // (D may be inf: no bound)
  double applied = request;
  if (applied > cap) applied = cap;
  if (applied < -cap) applied = -cap;
  s.capped = (applied != request) ? 1 : 0;
  if (!s.capped) s.air_bound = 0;    // the criterion set nothing this step
  s.stored = (request - applied) * std::exp(-da / p.decay_strain);
  return applied;
}

/* One time step of cyclic loading, where the pore pressure rises and no per-step cap is
   made for it (docs/physics.md, "Cyclic undrained loading").  The volume the pore fluid
   asks for accumulates, step by step by Eq. 6 at the current K_f, in s.stored as the
   residual r between it and the volume change applied; each step applies
       x = gain * r / (1 + ctf n skeleton / K_f),
   skeleton being the skeleton's affine d sigma'_3/d eps_v (an upper bound of its
   response), because a volume change x answers with du = -skeleton x and so asks back
   ctf n skeleton x / K_f.  Applied at once (gain 1, no denominator), a pore fluid far softer
   than the skeleton (air at P_a ~ P_atm: ctf n skeleton / K_f ~ 10^3) makes each step
   overshoot the last, growing; the denominator makes the loop's gain below 1 for any
   response up to the affine one, and the gain (< 1, the servo's) leaves room for the
   viscous part of a step's response.  The residual decays to zero: at equilibrium the
   applied volume is the one Eq. 6 asks for.  With the air criterion (p.air >= 0)
   |eps_v| never passes the air volume (the air compressed to nothing, or expanded by as
   much): what would pass it is dropped, not stored.  Returns x; s.capped is 1 where the
   air bound acted, s.bound the air left on the side of the step. */
inline double cyclic_step(const Params &p, State &s, double dsig3, double porosity,
                          double eps_v, double skeleton, double gain)
{
  const double du = -dsig3;
  s.u += du;
  s.p_abs = fluid_pressure(p, s.u);
  s.kf = fluid_bulk_modulus(s.p_abs, p.sr, p.kw);
  s.stored += fluid_strain(p.ctf, du, s.kf, porosity);
  double x = gain * s.stored / (1.0 + p.ctf * porosity * skeleton / s.kf);
  s.capped = 0;
  s.air_bound = 0;
  s.bound = NAN;
  if (p.air >= 0.0) {
    const double room = (x >= 0.0) ? p.air - eps_v : p.air + eps_v;    // on the step's side
    s.bound = room > 0.0 ? room : 0.0;
    if (fabs(x) > s.bound) {
      x = (x >= 0.0) ? s.bound : -s.bound;
      s.stored = x;    // the excess is dropped: the air is all used on that side
      s.capped = 1;
      s.air_bound = 1;
    }
  }
  s.stored -= x;
  return x;
}

}    // namespace TriaxBM

#endif
