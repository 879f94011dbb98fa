/* C entry points of the contact laws (contact_law.h), for tests and figures
   through ctypes (workflow/demtriax/contact_law.py).  They call the same
   inline functions that pair style triax/contact inlines in its hot loop.

   Arguments: delta overlap [m], rstar R* [m], gmod G [Pa], nu Poisson ratio,
   sq rms roughness Sq [m] (0: smooth), sqrt2 1 for sigma* = sqrt(2) Sq,
   0 for sigma* = Sq.  Forces in N, stiffnesses in N/m. */

#include "contact_law.h"

using namespace TriaxLaw;

namespace {
Material material(double gmod, double nu, double sq, int sqrt2)
{
  return make_material(gmod, nu, 0.0, sq, sqrt2);
}
}    // namespace

extern "C" {

/* E* = G/(1-nu), as the pair style computes it (via E = 2G(1+nu)) */
double triax_estar(double gmod, double nu)
{
  return material(gmod, nu, 0.0, 1).estar;
}

/* normal force F_n(delta) */
double triax_normal_force(double delta, double rstar, double gmod, double nu, double sq, int sqrt2)
{
  double dfn, kt;
  return contact_law(material(gmod, nu, sq, sqrt2), delta, rstar, dfn, kt);
}

/* normal tangent stiffness dF_n/ddelta */
double triax_normal_stiffness(double delta, double rstar, double gmod, double nu, double sq,
                              int sqrt2)
{
  double dfn, kt;
  contact_law(material(gmod, nu, sq, sqrt2), delta, rstar, dfn, kt);
  return dfn;
}

/* tangential stiffness k_t */
double triax_tangential_stiffness(double delta, double rstar, double gmod, double nu, double sq,
                                  int sqrt2)
{
  double dfn, kt;
  contact_law(material(gmod, nu, sq, sqrt2), delta, rstar, dfn, kt);
  return kt;
}

/* one regime (1, 2, 3) of the rough law evaluated at delta whatever delta is;
   out[0] = F_n, out[1] = dF_n/ddelta, out[2] = k_t.  Returns the regime that
   the law itself selects at delta. */
int triax_rough_regime(double delta, double rstar, double gmod, double nu, double sq, int sqrt2,
                       int regime, double *out)
{
  const Material m = material(gmod, nu, sq, sqrt2);
  double dfn, kt;
  out[0] = rough_regime(m, rough_tables(), regime, delta, rstar, dfn, kt);
  out[1] = dfn;
  out[2] = kt;
  return rough_regime_of(m, delta);
}

/* the dimensionless rough-law constants:
   out = {delta_1/sigma*, delta_2/sigma*, delta_T1/sigma*, delta_T2/sigma*, b, c} */
void triax_rough_constants(double *out)
{
  const RoughShape &s = rough_tables().shape;
  out[0] = s.d1;
  out[1] = s.d2;
  out[2] = s.dt1;
  out[3] = s.dt2;
  out[4] = s.b;
  out[5] = s.c;
}

/* the dimensional thresholds for one material and roughness:
   out = {sigma*, delta_1, delta_2, delta_T1, delta_T2} [m] */
void triax_rough_thresholds(double sq, int sqrt2, double *out)
{
  const Material m = material(1.0, 0.0, sq, sqrt2);
  out[0] = m.sigma;
  out[1] = m.d1;
  out[2] = m.d12 - m.d1;
  out[3] = m.dt1;
  out[4] = m.dt2;
}

/* x^q through the table-based power the rough law uses (q = c - 5/2 or b - 3/2:
   which = 1 or 2) */
double triax_pow_small(double x, int which)
{
  const RoughTables &t = rough_tables();
  return which == 1 ? t.pow1(x) : t.pow2(x);
}

/* its exponent */
double triax_pow_small_exponent(int which)
{
  const RoughTables &t = rough_tables();
  return which == 1 ? t.pow1.exponent() : t.pow2.exponent();
}
}
