/* C entry points of the BM law (bm_law.h), for tests and figures (ctypes). */
#include "bm_law.h"

extern "C" {

double triax_bm_fluid_bulk_modulus(double p_abs, double sr, double kw)
{
  return TriaxBM::fluid_bulk_modulus(p_abs, sr, kw);
}

/* Run n steps of the update rule on a given sequence of sigma'_3 increments.
   params: kw sr patm pmin_factor p_max cap dissipation ctf (8 values);
   state in/out: u p_abs kf stored capped (5 values);
   out_strain[k]: the strain applied at step k; out_state[5k..5k+4]: the state after step k. */
void triax_bm_steps(const double *params, double *state, int n, const double *dsig3,
                    const double *porosity, double *out_strain, double *out_state)
{
  TriaxBM::Params p{params[0], params[1], params[2], params[3],
                    params[4], params[5], params[6], params[7]};
  TriaxBM::State s{state[0], state[1], state[2], state[3], (int) state[4]};
  for (int k = 0; k < n; k++) {
    out_strain[k] = TriaxBM::step(p, s, dsig3[k], porosity[k]);
    if (out_state) {
      out_state[5 * k] = s.u;
      out_state[5 * k + 1] = s.p_abs;
      out_state[5 * k + 2] = s.kf;
      out_state[5 * k + 3] = s.stored;
      out_state[5 * k + 4] = s.capped;
    }
  }
  state[0] = s.u;
  state[1] = s.p_abs;
  state[2] = s.kf;
  state[3] = s.stored;
  state[4] = s.capped;
}
}
