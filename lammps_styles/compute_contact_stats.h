/* -*- c++ -*- ----------------------------------------------------------
   demtriax: compute contact/stats

   compute ID group contact/stats

   Global vector of 14 intensive contact-network statistics of a sphere
   packing (atom style sphere), evaluated in one pass over an occasional
   half, size-based neighbour list that is built only when the compute is
   invoked (so it works with comm_modify reduce/multi).  A contact is a
   geometric overlap r_i + r_j - |x_i - x_j| > 0 between two particles of
   the group.

     1  Z     = 2C/N                         coordination number
     2  Z_m   = (2C - N1)/(N - N0 - N1)      mechanical coordination
                                             (Thornton 2000), 0 if N = N0 + N1
     3  phi_d = phi_1 - phi_3                deviatoric fabric: largest minus
                                             smallest eigenvalue of phi below
     4  mean overlap / mean radius           (mean over contacts / over group)
     5  max overlap / mean radius
     6  (N0 + N1)/N                          rattler fraction
     7  C                                    number of contacts
     8  N                                    number of particles in the group
     9-14 phi_xx phi_yy phi_zz phi_xy phi_xz phi_yz
          Satake fabric phi_ij = (1/C) sum_c n_i n_j (trace 1)

   N0, N1: particles with zero / one contact.  All entries are 0 where they
   are undefined (N = 0 or C = 0).
------------------------------------------------------------------------- */

#ifdef COMPUTE_CLASS
// clang-format off
ComputeStyle(contact/stats,ComputeContactStats);
// clang-format on
#else

#ifndef DEMTRIAX_COMPUTE_CONTACT_STATS_H
#define DEMTRIAX_COMPUTE_CONTACT_STATS_H

#include "compute.h"

namespace LAMMPS_NS {

class ComputeContactStats : public Compute {
 public:
  static constexpr int NVALUES = 14;

  ComputeContactStats(class LAMMPS *, int, char **);
  ~ComputeContactStats() override;
  void init() override;
  void init_list(int, class NeighList *) override;
  void compute_vector() override;
  int pack_reverse_comm(int, int, double *) override;
  void unpack_reverse_comm(int, int *, double *) override;
  double memory_usage() override;

 private:
  class NeighList *list;
  double *count;    // contacts per particle, owned and ghost
  int nmax;
};

}    // namespace LAMMPS_NS

#endif
#endif
