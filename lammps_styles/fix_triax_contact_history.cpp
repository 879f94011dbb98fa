/* Contact history store of pair style triax/contact.  See fix_triax_contact_history.h. */

#include "fix_triax_contact_history.h"

#include "contact_law.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "pair.h"

#include <cstring>
#include <mpi.h>

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {
enum { NPARTNER, PERPARTNER };
// format of the global restart record: 1 without the values per contact (3), 2 with them
constexpr int RESTART_VERSION = 2;
}    // namespace

/* ---------------------------------------------------------------------- */

FixTriaxContactHistory::FixTriaxContactHistory(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), pair(nullptr), values(3), offset(nullptr), ft(nullptr), touch(nullptr),
    entries_valid(0), store_current(1), lost(0.0), migrated(0.0), rebuilds(0.0),
    npartner(nullptr), pstart(nullptr), ptag(nullptr), pval(nullptr), pool_used(0), pool_max(0),
    maxpartner(0), nmax_offset(0), nentry_max(0), nlocal_neigh(0), nall_neigh(0),
    commflag(NPARTNER), file_values(3)
{
  if (strcmp(id, ID) != 0 || narg < 3 || narg > 4)
    error->all(FLERR, "Fix {} is internal to pair style triax/contact, which creates it; "
               "it cannot be defined in an input script", STYLE);
  if (narg == 4) values = utils::inumeric(FLERR, arg[3], false, lmp);
  if (values != 3 && values != 6)
    error->all(FLERR, "Fix {}: values per contact must be 3 or 6, got {}", STYLE, values);
  if (!atom->tag_enable) error->all(FLERR, "Pair style triax/contact needs atom IDs");

  restart_global = 1;      // write_restart() brings the per-atom lists up to date
  restart_peratom = 1;
  create_attribute = 1;
  maxexchange_dynamic = 1;
  maxexchange = 1;
  comm_reverse = 1;        // partner counts; the lists go by reverse_comm_variable()

  grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
  atom->add_callback(Atom::RESTART);
  for (int i = 0; i < atom->nmax; i++) npartner[i] = pstart[i] = 0;
}

FixTriaxContactHistory::~FixTriaxContactHistory()
{
  atom->delete_callback(id, Atom::GROW);
  atom->delete_callback(id, Atom::RESTART);
  memory->destroy(npartner);
  memory->destroy(pstart);
  memory->destroy(ptag);
  memory->destroy(pval);
  memory->destroy(offset);
  memory->destroy(ft);
  memory->destroy(touch);
}

int FixTriaxContactHistory::setmask()
{
  return PRE_EXCHANGE | MIN_PRE_EXCHANGE | POST_NEIGHBOR | MIN_POST_NEIGHBOR;
}

void FixTriaxContactHistory::init()
{
  if (!pair || force->pair != pair)
    error->all(FLERR, "Fix {} is internal to pair style triax/contact: that pair style "
               "must be the active pair style", STYLE);

  // the per-atom lists must be current when atoms migrate: a fix that
  // migrates atoms in its pre_exchange() must come after this one
  for (const auto &ifix : modify->get_fix_list()) {
    if (ifix == this) break;
    if (ifix->pre_exchange_migrate)
      error->all(FLERR, "Fix {} ({}) migrates atoms in pre_exchange and is defined before "
                 "pair style triax/contact: define the pair style first, so that the contact "
                 "history is handed to the atoms before they migrate", ifix->id, ifix->style);
  }
}

/* ---------------------------------------------------------------------- */

void FixTriaxContactHistory::setup_post_neighbor()
{
  post_neighbor();
}

void FixTriaxContactHistory::min_pre_exchange()
{
  pre_exchange();
}

void FixTriaxContactHistory::min_post_neighbor()
{
  post_neighbor();
}

void FixTriaxContactHistory::post_run()
{
  pre_exchange();
}

/* before atoms migrate or a restart file is written: per-entry -> per-atom */

void FixTriaxContactHistory::pre_exchange()
{
  if (store_current || !entries_valid) return;
  store_from_entries();
  store_current = 1;
}

int FixTriaxContactHistory::pool_get(int n)
{
  const int start = pool_used;
  if (pool_used + n > pool_max) {
    int want = pool_max ? 2 * pool_max : 1024;
    while (want < pool_used + n) want *= 2;
    pool_max = want;
    memory->grow(ptag, pool_max, "triax/contact:ptag");
    memory->grow(pval, values * pool_max, "triax/contact:pval");
  }
  pool_used += n;
  return start;
}

/* switch between 3 and 6 values per contact (rolling off / on), between runs: the
   per-atom lists are rewritten, F_t kept, F_s zero or dropped; the per-entry arrays
   are rebuilt at the next neighbour-list build (every run's setup makes one) */

void FixTriaxContactHistory::set_values(int n)
{
  if (n == values) return;
  if (n != 3 && n != 6) error->all(FLERR, "Fix {}: values per contact must be 3 or 6", STYLE);
  if (!store_current)
    error->all(FLERR, "Pair style triax/contact: rolling was switched on or off while the "
               "contact history was not stored (internal error)");
  double *old = pval;
  const int oldn = values;
  pval = nullptr;
  memory->create(pval, n * (pool_max > 0 ? pool_max : 1), "triax/contact:pval");
  for (int m = 0; m < pool_used; m++)
    for (int d = 0; d < n; d++) pval[n * m + d] = d < oldn ? old[oldn * m + d] : 0.0;
  memory->destroy(old);
  values = n;
  maxexchange = (values + 1) * maxpartner + 1;
  // the per-entry arrays have the other stride now: reallocated and refilled by the
  // next post_neighbor()
  memory->destroy(ft);
  memory->destroy(touch);
  nentry_max = 0;
  entries_valid = 0;
}

void FixTriaxContactHistory::pool_reset()
{
  pool_used = 0;
}

void FixTriaxContactHistory::store_from_entries()
{
  NeighList *list = pair->list;
  const int inum = list->inum;
  const int *ilist = list->ilist;
  const int *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;
  const tagint *tag = atom->tag;

  // 1st pass: partner counts of owned and ghost atoms, ghosts' added to owners

  for (int i = 0; i < nall_neigh; i++) npartner[i] = 0;
  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const int *jlist = firstneigh[i];
    const unsigned char *t = touch + offset[i];
    for (int jj = 0; jj < numneigh[i]; jj++)
      if (t[jj]) {
        npartner[i]++;
        npartner[jlist[jj] & NEIGHMASK]++;
      }
  }
  commflag = NPARTNER;
  comm->reverse_comm(this);

  // chunks for owned atoms (own + ghost-image partners) and for ghosts

  pool_reset();
  for (int i = 0; i < nall_neigh; i++) {
    pstart[i] = pool_get(npartner[i]);
    npartner[i] = 0;
  }

  // 2nd pass: each contact to both atoms, the force on each

  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const int *jlist = firstneigh[i];
    const int k0 = offset[i];
    for (int jj = 0; jj < numneigh[i]; jj++) {
      const int k = k0 + jj;
      if (!touch[k]) continue;
      const int j = jlist[jj] & NEIGHMASK;
      const double *h = ft + stride() * k;
      int m = pstart[i] + npartner[i]++;
      ptag[m] = tag[j];
      for (int d = 0; d < values; d++) pval[values * m + d] = h[entry_slot(d)];
      m = pstart[j] + npartner[j]++;
      ptag[m] = tag[i];
      // F_t on j is -F_t on i; the rolling spring force is the same seen from either side
      // (R* (w_i - w_j) x n is unchanged when i and j swap: n turns too)
      for (int d = 0; d < values; d++) pval[values * m + d] = (d < 3 ? -1.0 : 1.0) * h[entry_slot(d)];
    }
  }

  // ghost lists to their owners
  commflag = PERPARTNER;
  comm->reverse_comm_variable(this);

  maxpartner = 0;
  for (int i = 0; i < nlocal_neigh; i++)
    if (npartner[i] > maxpartner) maxpartner = npartner[i];
  maxexchange = (values + 1) * maxpartner + 1;

  // atoms added since the list was built (none in this project's scenes)
  for (int i = nlocal_neigh; i < atom->nlocal; i++) npartner[i] = 0;
}

/* after a neighbour list build: per-atom -> per-entry of the new list */

void FixTriaxContactHistory::post_neighbor()
{
  const int nlocal = atom->nlocal;
  nlocal_neigh = nlocal;
  nall_neigh = nlocal + atom->nghost;

  NeighList *list = pair->list;
  const int inum = list->inum;
  const int *ilist = list->ilist;
  const int *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;
  const tagint *tag = atom->tag;

  if (atom->nmax > nmax_offset) {
    nmax_offset = atom->nmax;
    memory->destroy(offset);
    memory->create(offset, nmax_offset, "triax/contact:offset");
  }
  int total = 0;
  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    offset[i] = total;
    total += numneigh[i];
  }
  if (total > nentry_max) {
    nentry_max = total + total / 5 + 64;
    memory->destroy(ft);
    memory->destroy(touch);
    memory->create(ft, stride() * nentry_max, "triax/contact:ft");
    memory->create(touch, nentry_max, "triax/contact:touch");
  }

  double found = 0.0;
  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const int *jlist = firstneigh[i];
    const int np = npartner[i];
    const tagint *pt = ptag + pstart[i];
    const double *pv = pval + values * pstart[i];
    const int k0 = offset[i];
    for (int jj = 0; jj < numneigh[i]; jj++) {
      const int k = k0 + jj;
      const tagint jtag = tag[jlist[jj] & NEIGHMASK];
      int m = 0;
      while (m < np && pt[m] != jtag) m++;
      double *h = ft + stride() * k;
      if (m < np) {
        for (int d = 0; d < values; d++) h[entry_slot(d)] = pv[values * m + d];
        h[3] = TriaxLaw::inv_norm(h[0], h[1], h[2]);
        if (values == 6) h[7] = TriaxLaw::inv_norm(h[4], h[5], h[6]);
        touch[k] = 1;
        found += 1.0;
      } else {
        for (int d = 0; d < stride(); d++) h[d] = 0.0;
        touch[k] = 0;
      }
    }
  }

  // every contact is held by both of its atoms: half an entry each
  double owed = 0.0;
  for (int i = 0; i < nlocal; i++) owed += npartner[i];
  lost += 0.5 * owed - found;
  if (comm->me == 0) rebuilds += 1.0;

  entries_valid = 1;
  store_current = 1;
}

int FixTriaxContactHistory::find_entry(int i, int j) const
{
  if (!entries_valid || i < 0 || i >= nlocal_neigh || !pair || !pair->list) return -1;
  const NeighList *list = pair->list;
  const int *jlist = list->firstneigh[i];
  const int jnum = list->numneigh[i];
  for (int jj = 0; jj < jnum; jj++)
    if ((jlist[jj] & NEIGHMASK) == j) return offset[i] + jj;
  return -1;
}

/* ----------------------------------------------------------------------
   global restart record.  Brings the per-atom lists up to date first (they
   go into the file with the atoms).  It also keeps the box rate
   domain->h_rate, which LAMMPS does not write: the positions in the file
   were remapped by that rate after the last force evaluation, and the
   streaming term of the first step after read_restart must include it, as
   it does in an unbroken run.
------------------------------------------------------------------------- */

void FixTriaxContactHistory::write_restart(FILE *fp)
{
  pre_exchange();
  if (comm->me == 0) {
    double buf[1 + 6 + 3 + 1];
    buf[0] = RESTART_VERSION;
    for (int k = 0; k < 6; k++) buf[1 + k] = domain->h_rate[k];
    for (int k = 0; k < 3; k++) buf[7 + k] = domain->h_ratelo[k];
    buf[10] = values;
    int size = sizeof(buf);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(buf, sizeof(double), 11, fp);
  }
}

void FixTriaxContactHistory::restart(char *buf)
{
  double vals[11];
  memcpy(vals, buf, 10 * sizeof(double));
  const int version = (int) vals[0];
  if (version != 1 && version != RESTART_VERSION)
    error->all(FLERR, "Restart file holds contact history of format {}; this plugin reads "
               "formats 1 and {}", version, RESTART_VERSION);
  if (version >= 2) memcpy(vals + 10, buf + 10 * sizeof(double), sizeof(double));
  file_values = version >= 2 ? (int) vals[10] : 3;
  if (file_values != 3 && file_values != 6)
    error->all(FLERR, "Restart file holds {} contact-history values per contact; valid are 3 "
               "and 6", file_values);
  for (int k = 0; k < 6; k++) domain->h_rate[k] = vals[1 + k];
  for (int k = 0; k < 3; k++) domain->h_ratelo[k] = vals[7 + k];
}

/* ----------------------------------------------------------------------
   per-atom arrays
------------------------------------------------------------------------- */

void FixTriaxContactHistory::grow_arrays(int nmax)
{
  memory->grow(npartner, nmax, "triax/contact:npartner");
  memory->grow(pstart, nmax, "triax/contact:pstart");
}

void FixTriaxContactHistory::copy_arrays(int i, int j, int /*delflag*/)
{
  // the chunk stays where it is; it is orphaned at the next pool reset
  npartner[j] = npartner[i];
  pstart[j] = pstart[i];
  entries_valid = 0;    // local atoms were renumbered
}

void FixTriaxContactHistory::set_arrays(int i)
{
  npartner[i] = 0;
  pstart[i] = 0;
}

/* one atom's partner list as doubles: count, then (tag, values) per partner;
   the same record migrates with the atom and goes into restart files */

int FixTriaxContactHistory::pack_partners(int i, double *buf) const
{
  int m = 0;
  buf[m++] = npartner[i];
  const int s = pstart[i];
  for (int n = 0; n < npartner[i]; n++) {
    buf[m++] = (double) ptag[s + n];
    for (int d = 0; d < values; d++) buf[m++] = pval[values * (s + n) + d];
  }
  return m;
}

int FixTriaxContactHistory::unpack_partners(int i, const double *buf, int nv)
{
  int m = 0;
  const int n = static_cast<int>(buf[m++]);
  const int s = pool_get(n);
  npartner[i] = n;
  pstart[i] = s;
  for (int k = 0; k < n; k++) {
    ptag[s + k] = (tagint) buf[m++];
    // a record of nv values: the common ones kept, F_s zero where the record has none
    for (int d = 0; d < values; d++) pval[values * (s + k) + d] = d < nv ? buf[m + d] : 0.0;
    m += nv;
  }
  if (n > maxpartner) maxpartner = n;
  return m;
}

int FixTriaxContactHistory::pack_exchange(int i, double *buf)
{
  return pack_partners(i, buf);
}

int FixTriaxContactHistory::unpack_exchange(int nlocal, double *buf)
{
  const int m = unpack_partners(nlocal, buf, values);
  if (npartner[nlocal] > 0) migrated += 1.0;
  entries_valid = 0;
  return m;
}

int FixTriaxContactHistory::pack_restart(int i, double *buf)
{
  const int m = 1 + pack_partners(i, buf + 1);
  buf[0] = m;    // other fixes skip this record by its length
  return m;
}

void FixTriaxContactHistory::unpack_restart(int nlocal, int nth)
{
  double **extra = atom->extra;
  int m = 0;
  for (int k = 0; k < nth; k++) m += static_cast<int>(extra[nlocal][m]);
  unpack_partners(nlocal, &extra[nlocal][m + 1], file_values);
  store_current = 1;
}

int FixTriaxContactHistory::size_restart(int nlocal)
{
  return (values + 1) * npartner[nlocal] + 2;
}

int FixTriaxContactHistory::maxsize_restart()
{
  int mine = 0;
  for (int i = 0; i < atom->nlocal; i++)
    if (npartner[i] > mine) mine = npartner[i];
  int all;
  MPI_Allreduce(&mine, &all, 1, MPI_INT, MPI_MAX, world);
  return (values + 1) * all + 2;
}

/* ----------------------------------------------------------------------
   reverse communication: NPARTNER adds ghost counts to the owners,
   PERPARTNER appends ghost lists to the owners' chunks
------------------------------------------------------------------------- */

int FixTriaxContactHistory::pack_reverse_comm_size(int n, int first)
{
  int m = 0;
  for (int i = first; i < first + n; i++) m += 1 + (values + 1) * npartner[i];
  return m;
}

int FixTriaxContactHistory::pack_reverse_comm(int n, int first, double *buf)
{
  int m = 0;
  if (commflag == NPARTNER) {
    for (int i = first; i < first + n; i++) buf[m++] = npartner[i];
  } else {
    for (int i = first; i < first + n; i++) m += pack_partners(i, buf + m);
  }
  return m;
}

void FixTriaxContactHistory::unpack_reverse_comm(int n, int *list, double *buf)
{
  int m = 0;
  if (commflag == NPARTNER) {
    for (int i = 0; i < n; i++) npartner[list[i]] += static_cast<int>(buf[m++]);
  } else {
    for (int i = 0; i < n; i++) {
      const int j = list[i];
      const int count = static_cast<int>(buf[m++]);
      for (int k = 0; k < count; k++) {
        const int slot = pstart[j] + npartner[j]++;
        ptag[slot] = (tagint) buf[m++];
        for (int d = 0; d < values; d++) pval[values * slot + d] = buf[m++];
      }
    }
  }
}

double FixTriaxContactHistory::memory_usage()
{
  double bytes = 2.0 * atom->nmax * sizeof(int);
  bytes += (double) pool_max * (sizeof(tagint) + values * sizeof(double));
  bytes += (double) nmax_offset * sizeof(int);
  bytes += (double) nentry_max * (stride() * sizeof(double) + 1);
  return bytes;
}
