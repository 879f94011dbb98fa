/* C entry points of the crushing law (crush_law.h), for tests and figures (ctypes). */
#include "crush_law.h"

// law: m sigma0 d0 s0
static TriaxCrush::Law law_of(const double *law)
{
  TriaxCrush::Law l;
  l.m = law[0];
  l.sigma0 = law[1];
  l.d0 = law[2];
  l.s0 = law[3];
  return l;
}

extern "C" {

/* law: m sigma0 d0 s0 (4 values); out: a b xmin xmax (4 values) */
void triax_crush_line(const double *law, double *out)
{
  TriaxCrush::Law l = law_of(law);
  TriaxCrush::fit_line(l);
  out[0] = l.a;
  out[1] = l.b;
  out[2] = TriaxCrush::xmin(l);
  out[3] = TriaxCrush::xmax(l);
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
  TriaxCrush::fit_line(l);
  const double u = TriaxCrush::uniform(seed, TriaxCrush::STRENGTH, (uint64_t) tag, (uint64_t) k);
  return TriaxCrush::strength(l, d, u, f_old);
}

/* whether the force f_old [N] is beyond the strongest particle of diameter d */
int triax_crush_force_capped(const double *law, double d, double f_old)
{
  TriaxCrush::Law l = law_of(law);
  TriaxCrush::fit_line(l);
  return TriaxCrush::force_capped(l, d, f_old) ? 1 : 0;
}
}
