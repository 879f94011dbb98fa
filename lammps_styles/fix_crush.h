/* ----------------------------------------------------------------------
   demtriax: fix crush -- particle crushing after Hanley et al. (2015)
   (physics.md section 5; law and criteria in crush_law.h), and the command
   crush/insert, which puts the crushed-off solid volume back as fines of the
   comminution radius.

   fix ID group crush keyword value ...
     weibull m        Weibull modulus (4.2)
     sigma0 S         characteristic strength at d0 [Pa] (7.6e8)
     d0 D             reference diameter [m] (1.29e-3)
     line A B         the survival line P_s = A sigma/sigma_0,d + B (A < 0, B > 0;
                      default the Aio sand line -0.5882 1.0)
     survival S0      instead of line: the line fitted to the Weibull curve through
                      (1, S0) (crush_law.h fit_line; the earlier default, S0 = 0.37)
     criterion C      max_force (default: the largest normal contact force reaches
                      F_f = sigma_f d^2) or christensen (Christensen's criterion on the
                      grain's average stress tensor; needs pair triax/contact)
     chi X            christensen: C/T - 1 (100)
     alpha A          christensen: factor on the compressive strength (1.0)
     rlim R           comminution radius [m] (5e-5); r <= rlim never crushes
     every N          check the criterion every N steps (1)
     eps E            radius cut r' = r - (1+E) max overlap (0.01)
     seed S           seed of the strengths and of the fines' positions (required)
     density RHO|auto density of the fines [kg/m^3] (auto: total mass / total volume at start)
     type T           atom type of the fines (1)
     events FILE      append a line per crushing event to FILE: step, axial strain (of
                      the fix triax, NaN without one), atom id, diameter before and
                      after [m], the criterion's value, the volume sent to the pool [m^3]

   Every N steps, at the end of the step, the normal contact forces of every
   particle are taken from the pair style's single() over the pair style's
   own neighbour list (so the force is the pair style's: pair granular or
   triax/contact, smooth or rough), with its largest overlap delta_max; for
   christensen also the tangential forces (pair triax/contact's stored F_t),
   summed into the grain's stress sigma_ij = (1/V_p) sum_c f_i l_j, l from the
   centre to the contact point.  A particle with r > rlim whose criterion's
   value reaches 1 (F_max / F_f, or Christensen's) fails:
   r' = max(r - (1+eps) delta_max, rlim), its mass scaled by (r'/r)^3
   (density kept), a new strength drawn (crush_law.h), and the lost volume
   (4/3) pi (r^3 - r'^3) added to a pool.

   crush/insert fixID [maxtry N]
     between runs: inserts floor(pool / v_lim) fines of radius rlim at random
     points of the periodic box where they overlap no particle (rejection
     sampling, up to N tries per fine, 10000 by default), with zero
     velocity, through lammps_create_atoms() of the LAMMPS library
     interface; the pool keeps the remainder.  V_solid + pool is conserved.

   How the intervals affect the result:
   - every N (check interval): a particle loaded past its strength fails at
     the next check, so the load at failure overshoots it by up to N dt of its
     rise, and peaks shorter than N steps are missed (fewer, later events);
     the overlap at the late check is larger, so the cut r - (1+eps) delta_max
     and the volume moved to the pool per event are larger.  N dt should be
     small against the time the contact forces take to change (a fraction of
     the strain between outputs; the workflow's default 100 steps is ~1e-4
     axial strain in the smoke study).  The check costs about one extra pair
     force evaluation, i.e. ~1/N of the run.
   - the insertion interval (the run segments between crush/insert calls):
     the crushed-off volume is missing from the solid until the next
     insertion, so V_s (and fix triax's void ratio) dips by up to the volume
     crushed in one interval, and the fines appear with zero velocity at
     random free points, not where their parent was.  The results converge
     as the interval shrinks; each insertion costs a run setup and an
     all-gather of the particles.
   - Both do not affect conservation: V_s + pool is exact at every step.

   Global vector (12): 1 particle count, 2 crushing events (cumulative),
   3 fines inserted (cumulative), 4 pool volume [m^3], 5 solid volume V_s
   [m^3], 6 V_s + pool, 7 void ratio (V - V_s)/V_s, 8 particles at the limit
   (r <= rlim), 9 events in the last check, 10 checks done, 11 events whose
   new strength could not raise the crushing force (the new size's strongest
   particle is weaker than the old force: crush_law.h, cumulative), 12 the
   largest value of the criterion at the last check.
   Per-atom array (3): sigma_f [Pa], the number of strength draws, and the
   criterion's value at the last check (F_max / F_f, or Christensen's).
   Restart: the strengths (per atom) and the pool, counters and density.
------------------------------------------------------------------------- */
#ifdef FIX_CLASS
#else

#ifndef DEMTRIAX_FIX_CRUSH_H
#define DEMTRIAX_FIX_CRUSH_H

#include "command.h"
#include "crush_law.h"
#include "fix.h"

#include <string>
#include <vector>

namespace LAMMPS_NS {

class FixCrush : public Fix {
  friend class CrushInsert;

 public:
  FixCrush(class LAMMPS *, int, char **);
  ~FixCrush() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void end_of_step() override;
  double compute_vector(int) override;

  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  void set_arrays(int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  int pack_restart(int, double *) override;
  void unpack_restart(int, int) override;
  int size_restart(int) override;
  int maxsize_restart() override;
  void write_restart(FILE *) override;
  void restart(char *) override;

  int pack_forward_comm(int, int *, double *, int, int *) override;
  void unpack_forward_comm(int, int, double *) override;
  int pack_reverse_comm(int, int, double *) override;
  void unpack_reverse_comm(int, int *, double *) override;
  double memory_usage() override;

 private:
  enum { MAX_FORCE, CHRISTENSEN };
  TriaxCrush::Law law;
  double rlim, eps, density, fine_type;
  int density_auto;
  uint64_t seed;
  int criterion;
  double chi, alpha;          // christensen
  double young, poisson;      // christensen: the pair style's E and nu
  std::string events_path;    // "" = no event file
  class Fix *triax;           // the cell's fix triax (its axial strain), or null

  double **strength;    // per atom: sigma_f, number of draws, criterion's value
  double *fmax, *dmax;  // per atom (local + ghost): largest normal force, overlap
  double *gstress;      // christensen: per atom (local + ghost) sum f_i l_j (6 values)
  int nmax_comm;

  double pool;          // solid volume waiting to be inserted [m^3]
  double events, inserted, last_events, checks, insert_calls, capped, value_max;

  // a new strength (f_old > 0: its crushing force above f_old [N], crush_law.h)
  void assign_strength(int i, double f_old = 0.0);
  void crush_check();
  double criterion_value(int i) const;
  void write_events(const std::vector<double> &local);
  void notify_volume_change();
  double solid_volume();
};

class CrushInsert : public Command {
 public:
  CrushInsert(class LAMMPS *lmp) : Command(lmp) {}
  void command(int, char **) override;
};

}    // namespace LAMMPS_NS

#endif
#endif
