/* C entry points of the BM law (bm_law.h), for tests and figures (ctypes). */
#include "bm_law.h"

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
  TriaxBM::Params p{params[0], params[1], params[2], params[3], params[4],
                    params[5], params[6], params[7], params[8], params[9]};
  TriaxBM::State s{state[0], state[1], state[2], state[3], (int) state[4], (int) state[5],
                   state[6]};
  const double x = TriaxBM::cyclic_step(p, s, dsig3, porosity, eps_v, skeleton, gain);
  state[0] = s.u;
  state[1] = s.p_abs;
  state[2] = s.kf;
  state[3] = s.stored;
  state[4] = s.capped;
  state[5] = s.air_bound;
  state[6] = s.bound;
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
  TriaxBM::Params p{params[0], params[1], params[2], params[3], params[4],
                    params[5], params[6], params[7], params[8], params[9]};
  TriaxBM::State s{state[0], state[1], state[2], state[3], (int) state[4], (int) state[5],
                   state[6]};
  double eps_a = 0.0, eps_v = 0.0;
  for (int k = 0; k < n; k++) {
    out_strain[k] = TriaxBM::step(p, s, dsig3[k], porosity[k], d_eps_a[k], eps_a, eps_v);
    eps_a += d_eps_a[k];
    eps_v += out_strain[k];
    if (out_state) {
      double *o = out_state + 7 * k;
      o[0] = s.u;
      o[1] = s.p_abs;
      o[2] = s.kf;
      o[3] = s.stored;
      o[4] = s.capped;
      o[5] = s.air_bound;
      o[6] = s.bound;
    }
  }
  state[0] = s.u;
  state[1] = s.p_abs;
  state[2] = s.kf;
  state[3] = s.stored;
  state[4] = s.capped;
  state[5] = s.air_bound;
  state[6] = s.bound;
}
}
