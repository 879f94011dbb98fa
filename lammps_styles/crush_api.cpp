/* C entry points of the crushing law (crush_law.h), for tests and figures (ctypes). */
#include "crush_law.h"

// law: m sigma0 d0 a b (the survival line P_s = a sigma/sigma_0,d + b)
static TriaxCrush::Law law_of(const double *law)
{
  TriaxCrush::Law l;
  l.m = law[0];
  l.sigma0 = law[1];
  l.d0 = law[2];
  l.a = law[3];
  l.b = law[4];
  return l;
}

extern "C" {

/* the line fitted to the Weibull curve through (1, s0) for modulus m (fit_line);
   out: a b xmin xmax (4 values) */
void triax_crush_fit_line(double m, double s0, double *out)
{
  TriaxCrush::Law l;
  l.m = m;
  l.s0 = s0;
  TriaxCrush::fit_line(l);
  out[0] = l.a;
  out[1] = l.b;
  out[2] = TriaxCrush::xmin(l);
  out[3] = TriaxCrush::xmax(l);
}

/* the range [xmin, xmax] of sigma_f / sigma_0,d of a law (out: 2 values) */
void triax_crush_range(const double *law, double *out)
{
  TriaxCrush::Law l = law_of(law);
  out[0] = TriaxCrush::xmin(l);
  out[1] = TriaxCrush::xmax(l);
}

double triax_crush_sigma0_d(const double *law, double d)
{
  TriaxCrush::Law l = law_of(law);
  return TriaxCrush::sigma0_d(l, d);
}

/* the strength fix crush gives atom `tag` of diameter d at its draw number k
   (k = 0: the first), conditioned on a crushing force sigma_f d^2 above f_old [N] */
double triax_crush_strength(const double *law, double d, unsigned long long seed, long long tag,
                            long long k, double f_old)
{
  TriaxCrush::Law l = law_of(law);
  const double u = TriaxCrush::uniform(seed, TriaxCrush::STRENGTH, (uint64_t) tag, (uint64_t) k);
  return TriaxCrush::strength(l, d, u, f_old);
}

/* whether the force f_old [N] is beyond the strongest particle of diameter d */
int triax_crush_force_capped(const double *law, double d, double f_old)
{
  TriaxCrush::Law l = law_of(law);
  return TriaxCrush::force_capped(l, d, f_old) ? 1 : 0;
}

/* Christensen's criterion: K(nu), the compressive strength C [Pa] from a crushing force,
   and the failure function of a stress (xx yy zz xy xz yz, compression positive) */
double triax_crush_rmw_factor(double nu)
{
  return TriaxCrush::rmw_factor(nu);
}

double triax_crush_compressive_strength(double f_f, double d, double e, double nu, double alpha)
{
  return TriaxCrush::compressive_strength(f_f, d, e, nu, alpha);
}

double triax_crush_christensen(const double *stress, double c, double chi)
{
  return TriaxCrush::christensen_value(stress, c, chi);
}
}
