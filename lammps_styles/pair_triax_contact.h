/* pair style triax/contact: simplified Hertz-Mindlin (Sq = 0) and the
   Otsubo et al. (2017) rough-surface law (Sq > 0) for spheres, with its own
   contact history (physics.md sections 2 and 3).

   pair_style triax/contact G nu mu Sq keyword value ...
   pair_coeff * *

     G      particle shear modulus [Pa], > 0
     nu     Poisson ratio, -1 < nu < 0.5
     mu     Coulomb friction coefficient, >= 0
     Sq     rms surface roughness of each particle [m], >= 0 (0: smooth law)
   keywords:
     sigma sqrt2|sq   combined roughness sigma* = sqrt(2) Sq (default) or Sq,
                      the length the delta_1, delta_2 offsets scale with
     affine yes|no    add the cell's streaming velocity (eps_dot . r_ij, from
                      the box rate domain->h_rate that fix triax sets) to the
                      relative contact velocity (default yes).  With no, the
                      law is stock pair granular's (see below).
     rolling off | rolling k gamma mu_r
                      rolling resistance (default off): a spring k (> 0), a
                      dashpot gamma [N s/m] (>= 0) and a slider mu_r (>= 0) on
                      the relative rolling displacement, with the kinematics of
                      stock rolling sds (contact_law.h rolling_law).  mu_r = 0
                      is off.  Its spring force is contact history like F_t.
     rolling_stiffness absolute|kt
                      k of rolling in N/m (absolute, default, as stock), or a
                      multiple of the contact's tangential stiffness k_t (kt:
                      k_roll = k k_t, which follows the overlap and the law).

   One material for all atom types: pair_coeff takes only the type ranges.
   Re-issuing pair_style triax/contact with new values (e.g. another mu)
   keeps every contact's history.  Needs atom_style sphere, newton on and
   comm_modify vel yes.

   Per contact (delta = R_i + R_j - |x_i - x_j| > 0, n = (x_i - x_j)/|.|):
     F_n from contact_law.h (Hertz, or the three rough regimes), no dashpot;
     v = v_i - v_j [+ eps_dot (x_i - x_j) with affine yes],
     v_t = v - (v.n) n - (R_i w_i + R_j w_j) x n;
     the stored tangential force F_t is rotated onto the new tangent plane
     keeping its magnitude, then F_t <- F_t - k_t v_t dt, then capped at
     |F_t| <= mu F_n;
     force on i: F_n n + F_t; torques -(R_i - delta/2) n x F_t on i and
     -(R_j - delta/2) n x F_t on j.
   With affine no and Sq = 0 this is stock pair granular hertz/material E 0 nu
   tangential mindlin/force NULL 0 mu damping viscoelastic with E = 2G(1+nu),
   operation for operation up to rounding (the moduli are computed from E as
   stock does; history not updated in setup force evaluations; rotation
   skipped when |F_t.n| <= 1e-10 mu F_n, as in stock).  Deliberate
   differences from stock:
   - the streaming term (affine yes, the default); affine no switches it off;
   - the setup force evaluation at the start of a run caps F_t only where it
     exceeds mu F_n by more than 1e-12 (mu lowered between runs); stock
     re-caps every sliding contact there, which changes the last bits of
     F_t, so that a run split in pieces, or restarted, would not continue
     exactly as an unbroken one;
   - rewrites that change rounding only (pair_triax_contact.cpp, above eval).
   Like stock, the stored F_t is projected onto the new tangent plane (and
   rescaled), but not turned with the pair's spin about the normal: no such
   rotation correction is applied.
   With rolling on, the torques gain R* n x F_r on i and -R* n x F_r on j, as
   stock pair granular ... rolling sds; with it off, no operation of the loop
   changes (the history keeps 3 values per contact, the rolling branch is not
   compiled into the loop that runs).
   The virial is F.r summed over atoms (Pair::virial_fdotr_compute), stock
   pair granular tallies it pair by pair: equal up to rounding.
   The neighbour cutoff of a type pair is the sum of the largest radii of
   the two types at the start of a run.

   single(): fforce = F_n/r; svector (compute pair/local p1..p6):
     1 delta [m], 2 F_n [N], 3 |F_t| [N], 4-6 F_t x y z [N] (force on i).
   pvector (compute ID all pair triax/contact, c_ID[1..5], summed over ranks):
     1 contacts, 2 sliding contacts (|F_t| = mu F_n), 3 contacts that existed
     before a neighbour-list rebuild but were not found after it (cumulative;
     0 unless history is lost), 4 atoms that arrived from another rank carrying
     contact history (cumulative), 5 neighbour-list rebuilds (cumulative),
     6 contacts whose rolling force is at its slider, |F_r| = mu_r F_n (0 with
     rolling off).
   extract(): "G", "nu", "mu", "Sq", "sigma_star", "estar", "k_roll", "gamma_roll",
   "mu_roll" (scalars; 0 with rolling off).

   Threads: the force loop runs on comm->nthreads OpenMP threads (OMP_NUM_THREADS, or
   package omp N), when the plugin is built with TRIAX_OPENMP.  Each thread takes the
   atoms of an equal share of the neighbour entries; forces on the shared atoms go into
   per-thread buffers summed after the loop in thread order, so a run is reproducible
   for a given number of threads (and bit-identical to the serial loop on one thread).
   Per-atom virial tallies (compute stress/atom) run on one thread.
*/

#ifdef PAIR_CLASS
// clang-format off
PairStyle(triax/contact,PairTriaxContact);
// clang-format on
#else

#ifndef TRIAXSTYLES_PAIR_TRIAX_CONTACT_H
#define TRIAXSTYLES_PAIR_TRIAX_CONTACT_H

#include "contact_law.h"
#include "pair.h"

namespace LAMMPS_NS {

class PairTriaxContact : public Pair {
 public:
  static constexpr int NEXTRA = 6;
  static constexpr int NSINGLE = 6;

  PairTriaxContact(class LAMMPS *);
  ~PairTriaxContact() override;
  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double init_one(int, int) override;
  void write_restart(FILE *) override;
  void read_restart(FILE *) override;
  void write_restart_settings(FILE *) override;
  void read_restart_settings(FILE *) override;
  double single(int, int, int, int, double, double, double, double &) override;
  void *extract(const char *, int &) override;
  double memory_usage() override;

 private:
  TriaxLaw::Material mat;
  int affine;           // keyword affine
  int affine_active;    // affine and a fix changes the box size
  double sigma_star_value;
  int roll_on;          // rolling resistance (mu_roll > 0)
  int roll_relative;    // rolling_stiffness kt: k_roll = roll_k k_t
  double roll_k, roll_gamma, roll_mu;
  class FixTriaxContactHistory *history;
  double *onerad;    // per type: largest radius
  int *cand;         // the contacts found by pass 1 of the force loop: (i, j, entry)
  int maxcand;
  double *rollbuf;   // with rolling: per contact of pass 1, n, R*, mu_r F_n, k_roll (pass 3)
  int maxroll;
  double *tbuf;      // per extra thread: forces then torques of tbuf_atoms atoms, zeroed
  int tbuf_atoms, tbuf_threads;

  void allocate();
  void set_material(double, double, double, double, int);
  int threads_for(int) const;
  void grow_thread_buffers(int, int);
  int history_values() const { return roll_on ? 6 : 3; }    // per contact: F_t [, F_s]
  template <int ROLL> void dispatch(int, int);
  template <int ROUGH, int AFFINE, int TALLY, int ROLL> void eval();
  template <int ROUGH, int AFFINE, int TALLY, int ROLL>
  void eval_atoms(int, int, double *, double *, int *, double *, int &, int &, int &);
};

}    // namespace LAMMPS_NS

#endif
#endif
