/* fix triax: servo-controlled periodic triaxial cell.

   fix ID all triax path PATH keyword value ...

   PATH = iso | drained | cv | constp | bm
   keywords:
     target S      stress target [Pa]: sigma'_0 (iso), sigma'_3 (drained), p' (constp)
     erate R       prescribed axial (z) compressive strain rate [1/s] (all paths but iso;
                   or inertial)
     inertial I d50 rho rmin rmax C
                   instead of erate: the axial rate holds the inertial number
                   I = rate d50 sqrt(rho/p') (d50 [m], rho [kg/m3]), updated at every
                   stiffness estimate within [rmin, rmax] [1/s] and by at most a factor
                   1 +- C per update (step_law.h); it starts at the target
     dt_stiffness S DTMAX G
                   the time step from the contact stiffness (step_law.h): S x the
                   smallest particle step sqrt(m/K), at every stiffness estimate, at
                   most DTMAX [s], rising by at most a factor 1 + G per update from the
                   script's time step; needs pair style triax/contact (its law's
                   tangents dF_n/d delta and k_t)
     alpha A       fraction of the stress error removed per step, 0 < A <= 1 (default 0.2)
     maxrate R     cap on the servo strain rate of any axis [1/s] (required)
     stiffness G nu  particle shear modulus [Pa] and Poisson ratio, for the affine
                   Hertz stiffness estimate that scales the servo gain (required)
     every N       steps between stiffness estimates (default 20)
     creep_window N  steps over which the rate of change of the void ratio is measured
                   (output 27; sampled every `every` steps; default 0 = off)
   failure detection (each ends the run with an ERROR line naming the cause):
     overlap_limit X  largest overlap / smaller radius allowed (1.0; 0 = off), checked
                   at every stiffness estimate (an unstable step overlaps by 125-345 %
                   at the first estimate that sees it; a fine pinched between large
                   particles reaches 30-60 % quasi-statically at the paper's stresses)
     ke_limit X    kinetic energy allowed, in units of p' sum(d^3) (1.0; 0 = off), p' no
                   lower than at the start of shearing
     servo_limit E N  relative servo error above E for N steps running (0.5 5000; not on iso)
   a non-finite stress always ends the run.
   bm only (the bulk-modulus method, air in the pore fluid), every one required:
     kw K          bulk modulus of water [Pa] (the paper: 2.2e9)
     sr S          degree of saturation, 0 < S <= 1 (0.95)
     patm P        atmospheric pressure [Pa] (1e5)
     pmin F        lower bound of P_a as a fraction of P_atm, 0 < F <= 1 (0.25)
     dilatancy D   largest |d eps_v / d eps_a| a step may apply, >= 0: a step that
                   shortens the cell by d eps_a changes its volume by at most D |d eps_a|
     decay E       axial strain over which the stored excess decays by 1/e, > 0
     ctf X         continuous-time factor on Eq. 6, 0 < X <= 1 (0.5, Appendix A)
     air on|off    the air-volume criterion: |eps_v| never beyond (1 - S_r) n_0, the air
                   still free spread over the axial strain left to `final` (bm_law.h)
     final E       the run's final axial strain, > 0 (monotonic runs; a cyclic run's air
                   criterion bounds |eps_v| itself, see below)
   cyclic undrained loading (paths cv and bm only; docs/physics.md section 11):
     cyclic Q      cycle the deviator q between +Q and -Q [Pa] (Q = 2 CSR sigma'_0), from
                   the state at the start (q = 0 up first), with the axial rate of erate
                   or inertial as below and the lateral strain set by the path
     waveform W [T]  triangle (the default): the axial rate of erate/inertial, its sign
                   reversed when q reaches +Q (loading) or -Q (unloading); sine T: q follows
                   Q sin(2 pi t / T) (T the period [s]) by a servo on the axial strain, its
                   rate capped at the rate of erate/inertial (q lags its target where the
                   sample cannot follow at that rate)
     liquefaction DA RU  the thresholds whose first crossing is recorded as a cycle number:
                   double-amplitude axial strain >= DA (0.05) and the pore-pressure ratio
                   r_u = 1 - p'/p'_0 >= RU (0.95: p' <= 5 % of p'_0)
                   On path bm the pore fluid's K_f (Eq. 7) is the physics: the air criterion
                   (air on) bounds the volume change itself, |eps_v| <= (1 - S_r) n_0 (the air
                   can be compressed to nothing, no further), and dilatancy D bounds it per
                   unit axial strain travelled (inf: no such bound); final is not used.
                   The volume Eq. 6 asks for is applied there as a servo on the residual,
                   with the skeleton's affine response and the gain alpha (bm_law.h
                   cyclic_step): applied at once, a pore fluid far softer than the skeleton
                   makes each step overshoot the last, which the per-step cap of monotonic
                   runs hides; output 24 is then the residual not yet applied.

   Stresses are computed from contact forces (the virial part of the pressure
   tensor, Love-Weber), compression positive.  Strains are logarithmic,
   compression positive, relative to the cell at the setup of the first run
   of this fix.  The box is changed affinely every step with its centre fixed
   and positions remapped (remap x); domain->h_rate holds the box rate.
   The state (reference, BM state, servo counters) is in restart files; the
   stiffness is estimated again at every setup, so a run split into `run`
   segments takes the same steps whether or not it was resumed from a restart.

   Global vector (1-based indices as used in f_ID[i]):
     1-6  sigma xx yy zz xy xz yz [Pa]     7 p' [Pa]     8 q [Pa]
     9 eps_a   10 eps_r   11 eps_v   12 eps_q
     13 V [m3]   14 void ratio e   15 excess pore pressure du [Pa]
     16 servo error (relative)   17 solid volume V_s [m3]
     18-20 applied compressive strain rates x y z [1/s]
     21 mean affine stiffness estimate (C_xx+C_yy+C_zz)/3 [Pa]
     22 absolute fluid pressure P_a [Pa]   23 pore-fluid bulk modulus K_f [Pa]
     24 stored excess volumetric strain   25 bound active this step (0/1)
     26 pore-fluid volume V - V_s [m3]
     32 axial compressive strain rate [1/s]   33 time step [s]
     34 smallest particle step estimate min_i sqrt(m_i/K_i) (step_law.h) [s], at the
        last stiffness estimate (with any pair style; Hertz if not triax/contact)
     27 |de/dt| [1/s]: least-squares slope of e over the last creep_window steps (1e300 until
        the window is full or with creep_window 0)
     28 share of the bm steps so far with the bound active
     29 air volume fraction (1 - S_r) n_0 (n_0 the porosity at the start of shearing)
     30 the bound of this step, per unit axial strain
     31 share of the bm steps so far where the air criterion set the bound
     35 cycle number N (cyclic; sine: t/T; triangle: a quarter cycle from q = 0 to +Q, half a
        cycle per leg from one amplitude to the other, by the progress of q along the leg)
     36 the q the loading heads for: Q sin(2 pi N) (sine), +Q or -Q (triangle) [Pa]
     37 double-amplitude axial strain: the range of eps_a over the current and the previous leg
     38 pore-pressure ratio r_u = 1 - p'/p'_0
     39 N when the double-amplitude strain first reached DA (-1 until then)
     40 N when r_u first reached RU (-1 until then)
     41 legs begun: the reversals of loading so far, plus one
   (35-41 are NaN on monotonic runs.)
   (22, 23, 28-31 are NaN on paths other than bm; 15 is the accumulated u on bm.)
*/

#ifndef TRIAXSTYLES_FIX_TRIAX_H
#define TRIAXSTYLES_FIX_TRIAX_H

#include "fix.h"
#include "bm_law.h"
#include "contact_law.h"

#include <vector>

namespace LAMMPS_NS {

class FixTriax : public Fix {
 public:
  enum Path { ISO, DRAINED, CV, CONSTP, BM };

  FixTriax(class LAMMPS *, int, char **);
  ~FixTriax() override;
  int setmask() override;
  void init() override;
  void init_list(int, class NeighList *) override;
  void setup(int) override;
  void end_of_step() override;
  double compute_vector(int) override;
  void write_restart(FILE *) override;
  void restart(char *) override;
  int pack_reverse_comm(int, int, double *) override;
  void unpack_reverse_comm(int, int *, double *) override;
  // radii changed or atoms were added (fix crush, crush/insert): drop the cached V_s
  void solid_volume_changed() { vsolid_step = -1; }
  enum Wave { TRIANGLE, SINE };

 private:
  int path;
  double target, erate, alpha, maxrate;
  double gmod, poisson, estar;
  int stiff_every;
  int creep_window;                          // steps; 0: no creep monitor
  std::vector<double> creep_t, creep_e;      // ring of (time, void ratio) samples
  int creep_n, creep_next;
  double overlap_limit, ke_limit, servo_limit;
  // rate and time step (step_law.h)
  double inertial, i_d50, i_rho, rate_min, rate_max, rate_change;
  double dt_safety, dt_max, dt_growth, dt_now;
  double step_min;                 // smallest particle step at the last estimate [s]
  TriaxLaw::Material law;          // the pair style's contact law, for the particle steps
  bigint servo_patience, servo_bad_steps;

  char *id_press;
  class Compute *pressure;
  class NeighList *list;     // with another pair style: an occasional full list
  class Pair *ours;          // pair triax/contact: its own half list is used
  double *kpart;             // per atom (ghosts too): stiffness sums k[3], kr[3]
  int kpart_max;

  // reference state (start of this fix's first run)
  int ref_set;
  double len0[3], vol0, sig3_0, vol_cv;

  double sigma[6];     // current stress, compression positive
  double stiff[3][3];  // affine stiffness d sigma_ii / d eps_jj [Pa]
  bigint stiff_step;
  double rate[3];      // last applied compressive strain rates
  double servo_err;
  double vol_target;   // cv, bm: the volume the box is set to this step

  // bm: constants, state, sigma'_3 of the previous step
  TriaxBM::Params bm;
  TriaxBM::State bms;
  double sig3_prev;
  int bm_air_on;          // the air-volume criterion
  double bm_n0;           // porosity at the start of shearing
  bigint bm_steps, bm_capped_steps, bm_air_steps;
  double vsolid;
  bigint vsolid_step;

  // cyclic loading (q_cyc > 0): settings, and the state carried in restart files
  double q_cyc, period, da_limit, ru_limit;
  int wave;
  double cyc_time;        // time since the start of cyclic loading [s]
  double cyc_n;           // cycle number N
  int cyc_leg;            // legs begun - 1: 0 the first (q from 0 to +Q)
  double leg_min[2], leg_max[2];    // eps_a range of the current [0] and previous [1] leg
  double p_start;         // p' at the start of shearing (cyclic loading's r_u, the ke limit)
  double n_liq_da, n_liq_ru;        // N at the first crossing of each threshold, -1 before

  void track_cycles();
  double cyclic_axial_increment(const double k[3][3], double cap_rate);
  double double_amplitude() const;
  // the triangle's direction: +1 loading (q up to +Q) on the legs 0, 2, ..., -1 unloading
  double leg_sign() const { return (cyc_leg % 2 == 0) ? 1.0 : -1.0; }
  double mean_stress() const { return (sigma[0] + sigma[1] + sigma[2]) / 3.0; }
  double deviator() const { return sigma[2] - 0.5 * (sigma[0] + sigma[1]); }

  void measure_stress();
  void check_servo();
  void estimate_stiffness();
  void contact_sums(double *, double &, double &);
  void update_pace();
  void set_timestep(double);
  void strain_increments(double *);
  void apply_box_change(const double *);
  double solid_volume();
  double axial_strain() const;
  double vol_strain() const;
  void set_air();
  void sample_creep();
  double creep_rate() const;
  double stress_scale() const;
};

}    // namespace LAMMPS_NS

#endif
