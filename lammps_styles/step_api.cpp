/* C entry points of the rate and time-step laws (step_law.h), for tests and the cost
   model (ctypes). */
#include "step_law.h"

extern "C" {

double triax_inertial_rate(double inertial, double p_eff, double rho, double d50)
{
  return TriaxStep::inertial_rate(inertial, p_eff, rho, d50);
}

double triax_next_rate(double previous, double inertial, double p_eff, double rho, double d50,
                       double rate_min, double rate_max, double change)
{
  return TriaxStep::next_rate(previous, inertial, p_eff, rho, d50, rate_min, rate_max, change);
}

/* the step of one particle with n contacts: normals[3k..3k+2], kn[k], kt[k], lever[k] */
double triax_particle_step(int n, const double *normals, const double *kn, const double *kt,
                           const double *lever, double mass, double radius)
{
  TriaxStep::Stiffness s;
  for (int k = 0; k < n; k++) TriaxStep::add_contact(s, normals + 3 * k, kn[k], kt[k], lever[k]);
  return TriaxStep::particle_step(s, mass, radius);
}

double triax_next_step(double previous, double min_step, double safety, double dt_max,
                       double growth)
{
  return TriaxStep::next_step(previous, min_step, safety, dt_max, growth);
}
}
