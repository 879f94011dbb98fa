/* Internal fix of pair style triax/contact: the contact history store.

   Created by the pair style (ID TRIAX_CONTACT_HISTORY, style
   TRIAX/CONTACT/HISTORY); not meant for input scripts.

   Two representations of the same data, the tangential force vector of
   every contact:

   - per neighbour entry, aligned with the pair style's half neighbour list
     (offset[i] = index of the first entry of local atom i): what the pair
     style reads and updates every step;
   - per owned atom, a list of (partner tag, force on this atom from the
     partner), held for BOTH atoms of each contact: this list travels with
     the atom when it migrates to another rank, is sorted with it and goes
     into restart files.

   pre_exchange() (on reneighbouring steps, before atoms migrate, and before
   a restart file or the end of a run) turns the per-entry data into the
   per-atom lists: each contact i-j (i owned, j owned or ghost) is written to
   i with +F and to j with -F, and ghost lists are sent to their owners by a
   variable-size reverse communication.  post_neighbor() rebuilds the
   per-entry data of the new list from the per-atom lists of the i atoms.
   Whichever rank and whichever side computes a contact after the rebuild
   finds its history.  A contact that opens has its entry zeroed by the pair
   style and is not written to the lists, so it loses its history.

   With rolling resistance each contact also holds its rolling spring force
   F_s (the same for both atoms, where F_t changes sign: the rolling velocity
   R* (w_i - w_j) x n does not change when i and j swap): 6 values instead of 3.  The pair
   style switches the store between the two (set_values) when rolling is
   switched on or off; a restart file written with the other setting is read
   with F_s zero or dropped.

   Restart files: the per-atom lists go with the atoms (pack_restart); the
   global record also keeps domain->h_rate, which LAMMPS does not write,
   because the positions in the file were remapped at that rate after the
   last force evaluation and the first step after read_restart must load the
   contacts with that remap, as an unbroken run does.

   Diagnostics (see pair style triax/contact, compute pair): contacts that
   existed before a rebuild but were not found after it (each contact is
   held by both of its atoms: half an entry each), atoms that arrived by
   migration carrying history, and the number of rebuilds.
*/

#ifndef TRIAXSTYLES_FIX_TRIAX_CONTACT_HISTORY_H
#define TRIAXSTYLES_FIX_TRIAX_CONTACT_HISTORY_H

#include "fix.h"

namespace LAMMPS_NS {

class FixTriaxContactHistory : public Fix {
 public:
  static constexpr const char *ID = "TRIAX_CONTACT_HISTORY";
  static constexpr const char *STYLE = "TRIAX/CONTACT/HISTORY";
  static constexpr int ESTRIDE = 4;         // doubles per entry: F_t x y z, 1/|F_t|
  static constexpr int ESTRIDE_ROLL = 8;    // with rolling: ..., F_s x y z, 1/|F_s|

  FixTriaxContactHistory(class LAMMPS *, int, char **);
  ~FixTriaxContactHistory() override;
  int setmask() override;
  void init() override;
  void setup_post_neighbor() override;
  void pre_exchange() override;
  void min_pre_exchange() override;
  void post_neighbor() override;
  void min_post_neighbor() override;
  void post_run() override;
  void write_restart(FILE *) override;
  void restart(char *) override;

  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  void set_arrays(int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  int pack_restart(int, double *) override;
  void unpack_restart(int, int) override;
  int size_restart(int) override;
  int maxsize_restart() override;
  int pack_reverse_comm_size(int, int) override;
  int pack_reverse_comm(int, int, double *) override;
  void unpack_reverse_comm(int, int *, double *) override;
  double memory_usage() override;

  class Pair *pair;    // the owning pair style (its list is used)

  // values per contact in the per-atom lists: 3 (F_t), or 6 with rolling (F_t, F_s);
  // the per-entry stride is ESTRIDE or ESTRIDE_ROLL
  int values;
  void set_values(int);    // switch, keeping F_t; F_s starts at zero
  int stride() const { return values == 3 ? ESTRIDE : ESTRIDE_ROLL; }    // doubles per entry

  // per neighbour entry of the pair's list, valid when entries_valid
  int *offset;             // per local atom: first entry
  double *ft;              // stride() per entry: tangential force on i from j, 1/|F_t| [, F_s]
  unsigned char *touch;    // 1 if the pair was in contact at the last force evaluation
  int entries_valid;       // the arrays match the current list and atom indices
  int store_current;       // the per-atom lists hold the latest per-entry data

  // diagnostics, summed over ranks by compute pair
  double lost;         // contacts not found after rebuilds (cumulative, this rank's share)
  double migrated;     // atoms arrived by migration with history (cumulative)
  double rebuilds;     // history rebuilds (post_neighbor calls)

  // entry of pair i-j (i owned) in the pair's list, or -1
  int find_entry(int i, int j) const;

 private:
  // per-atom partner lists: chunks of a pool that is refilled at each pre_exchange
  int *npartner;       // partners of atom i
  int *pstart;         // first pool slot of atom i
  tagint *ptag;        // pool: partner tags
  double *pval;        // pool: 3 values per slot
  int pool_used, pool_max;
  int maxpartner;

  int nmax_offset, nentry_max;
  int nlocal_neigh, nall_neigh;
  int commflag;

  int file_values;    // values per contact of the restart file being read

  // the entry slot of list value d: F_t in 0-2, 1/|F_t| in 3, F_s in 4-6 (1/|F_s| in 7)
  static int entry_slot(int d) { return d < 3 ? d : d + 1; }
  int pool_get(int n);
  int pack_partners(int, double *) const;    // one atom's list as a record
  int unpack_partners(int, const double *, int);   // and back (record of n values); its length
  void pool_reset();
  void store_from_entries();
};

}    // namespace LAMMPS_NS

#endif
