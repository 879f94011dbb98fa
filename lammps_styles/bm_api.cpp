/* C entry points of the BM law (bm_law.h), for tests and figures (ctypes). */
#include "bm_law.h"

// the rule's constants and state as the C entry points pass them (10 and 7 values)
static TriaxBM::Params params_of(const double *v)
{
  return TriaxBM::Params{v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8], v[9]};
}

static TriaxBM::State state_of(const double *v)
{
  return TriaxBM::State{v[0], v[1], v[2], v[3], (int) v[4], (int) v[5], v[6]};
}

static void put_state(const TriaxBM::State &s, double *o)
{
  o[0] = s.u;
  o[1] = s.p_abs;
  o[2] = s.kf;
  o[3] = s.stored;
  o[4] = s.capped;
  o[5] = s.air_bound;
  o[6] = s.bound;
}

extern "C" {

double triax_bm_fluid_bulk_modulus(double p_abs, double sr, double kw)
{
  return TriaxBM::fluid_bulk_modulus(p_abs, sr, kw);
}

double triax_bm_air_volume(double sr, double porosity)
{
  return TriaxBM::air_volume(sr, porosity);
}

double triax_bm_fluid_strain(double ctf, double du, double kf, double porosity)
{
  return TriaxBM::fluid_strain(ctf, du, kf, porosity);
}

/* One step of the cyclic rule (cyclic_step) on params (as triax_bm_steps) and state (in/
   out, 7 values); returns the strain applied. */
double triax_bm_cyclic_step(const double *params, double *state, double dsig3,
                            double porosity, double eps_v, double skeleton, double gain)
{
  TriaxBM::State s = state_of(state);
  const double x = TriaxBM::cyclic_step(params_of(params), s, dsig3, porosity, eps_v, skeleton,
                                        gain);
  put_state(s, state);
  return x;
}

/* Run n steps of the update rule on a given sequence of sigma'_3 increments and
   axial strain increments, from zero strain.
   params: kw sr patm pmin_factor p_max dilatancy decay_strain ctf air final_strain (10);
   state in/out: u p_abs kf stored capped air_bound bound (7 values);
   out_strain[k]: the strain applied at step k; out_state[7k..7k+6]: the state after step k.
   eps_a and eps_v are the sums of d_eps_a and of the applied strains. */
void triax_bm_steps(const double *params, double *state, int n, const double *dsig3,
                    const double *porosity, const double *d_eps_a, double *out_strain,
                    double *out_state)
{
  const TriaxBM::Params p = params_of(params);
  TriaxBM::State s = state_of(state);
  double eps_a = 0.0, eps_v = 0.0;
  for (int k = 0; k < n; k++) {
    out_strain[k] = TriaxBM::step(p, s, dsig3[k], porosity[k], d_eps_a[k], eps_a, eps_v);
    eps_a += d_eps_a[k];
    eps_v += out_strain[k];
    if (out_state) put_state(s, out_state + 7 * k);
  }
  put_state(s, state);
}
}
