/* The bulk-modulus (BM) method: air in the pore fluid (Keishing & Hanley 2020,
   Sec. 2.2, 3.2, Appendix A).  Small inline functions: fix triax calls them
   every step, bm_api.cpp exports them with C linkage for tests and figures. */
#ifndef TRIAXSTYLES_BM_LAW_H
#define TRIAXSTYLES_BM_LAW_H

namespace TriaxBM {

struct Params {
  double kw;             // bulk modulus of water K_w [Pa]
  double sr;             // degree of saturation S_r, 0 < S_r <= 1
  double patm;           // atmospheric pressure P_atm [Pa]
  double pmin_factor;    // lower bound of P_a as a fraction of P_atm
  double p_max;          // upper bound of P_a: the total confining stress sigma_3 [Pa]
  double cap;            // largest |volumetric strain| applied in one step
  double dissipation;    // factor on the stored excess strain each step
  double ctf;            // continuous-time factor on Eq. 6 (Appendix A: 1/2)
};

struct State {
  double u;         // accumulated excess pore pressure [Pa]
  double p_abs;     // absolute fluid pressure P_a used this step [Pa]
  double kf;        // pore-fluid bulk modulus K_f this step [Pa]
  double stored;    // stored excess volumetric strain (carried to the next step)
  int capped;       // 1 if the cap limited this step
};

// Eq. 7: 1/K_f = 1/K_w + (1 - S_r)/P_a
inline double fluid_bulk_modulus(double p_abs, double sr, double kw)
{
  return 1.0 / (1.0 / kw + (1.0 - sr) / p_abs);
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

/* One time step.  dsig3 = sigma'_3(t) - sigma'_3(t - dt), so du = -dsig3 (Eq. 4);
   porosity = (V - V_s)/V.  Returns the compressive volumetric strain to apply
   this step: ctf * (du/K_f) * porosity (Eq. 6 as a strain, times 1/2), plus the
   stored excess, limited to +-cap; what the cap holds back is stored, and the
   store is multiplied by the dissipation factor. */
inline double step(const Params &p, State &s, double dsig3, double porosity)
{
  double du = -dsig3;
  s.u += du;
  s.p_abs = fluid_pressure(p, s.u);
  s.kf = fluid_bulk_modulus(s.p_abs, p.sr, p.kw);
  double request = p.ctf * du / s.kf * porosity + s.stored;
  double applied = request;
  if (applied > p.cap) applied = p.cap;
  if (applied < -p.cap) applied = -p.cap;
  s.capped = (applied != request) ? 1 : 0;
  s.stored = (request - applied) * p.dissipation;
  return applied;
}

}    // namespace TriaxBM

#endif
