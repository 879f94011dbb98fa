/* ----------------------------------------------------------------------
   demtriax: compute contact/stats (see compute_contact_stats.h)

   One pass over an occasional half neighbour list, so that it works with
   `comm_modify ... reduce/multi` (which refuses full lists) and meets every
   contact once.  With newton on (pair) a contact with a ghost j is stored on
   one rank only: both particles' counts are added there and j's is sent to
   its owner by reverse communication.  With newton off it is stored on the
   ranks of both particles: each counts its own particle, and the contact's
   sums get weight 1/2 on each.
------------------------------------------------------------------------- */

#include "compute_contact_stats.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "update.h"

#include <cmath>
#include <mpi.h>

using namespace LAMMPS_NS;

namespace {

// slots of the array summed over ranks
enum { S_N, S_N0, S_N1, S_NC, S_RAD, S_OVL, S_PHI, NSUM = S_PHI + 6 };

/* largest and smallest eigenvalue of the symmetric 3x3 matrix
   t = (xx, yy, zz, xy, xz, yz), by the closed-form trigonometric
   solution of the characteristic cubic */

void sym3_extreme_eigenvalues(const double *t, double &lmax, double &lmin)
{
  const double q = (t[0] + t[1] + t[2]) / 3.0;
  const double off = t[3] * t[3] + t[4] * t[4] + t[5] * t[5];
  const double a = t[0] - q, b = t[1] - q, c = t[2] - q;
  const double p2 = (a * a + b * b + c * c + 2.0 * off) / 6.0;

  if (p2 <= 0.0) {    // multiple of the identity
    lmax = lmin = q;
    return;
  }

  // B = (t - q I)/p has trace 0; its eigenvalues are 2 cos(theta + 2 pi k/3)
  // with cos(3 theta) = det(B)/2
  const double p = sqrt(p2);
  const double detb = (a * (b * c - t[5] * t[5]) - t[3] * (t[3] * c - t[5] * t[4]) +
                       t[4] * (t[3] * t[5] - b * t[4])) / (p2 * p);
  double r = 0.5 * detb;
  if (r > 1.0) r = 1.0;
  if (r < -1.0) r = -1.0;
  const double theta = acos(r) / 3.0;
  constexpr double TWO_PI_3 = 2.0943951023931954923;    // 2 pi / 3
  lmax = q + 2.0 * p * cos(theta);
  lmin = q + 2.0 * p * cos(theta + TWO_PI_3);
}

}    // namespace

/* ---------------------------------------------------------------------- */

ComputeContactStats::ComputeContactStats(LAMMPS *lmp, int narg, char **arg) :
    Compute(lmp, narg, arg), list(nullptr), count(nullptr), nmax(0)
{
  if (narg > 3)
    error->all(FLERR, 3, "Illegal compute contact/stats command: unexpected argument '{}' "
               "(the style takes no arguments)", arg[3]);

  if (!atom->radius_flag)
    error->all(FLERR, "Compute contact/stats requires atom style sphere (per-particle radius)");

  vector_flag = 1;
  size_vector = NVALUES;
  extvector = 0;

  vector = new double[NVALUES];
  for (int m = 0; m < NVALUES; m++) vector[m] = 0.0;
  comm_reverse = 1;    // a ghost's contact count, to its owner
}

/* ---------------------------------------------------------------------- */

ComputeContactStats::~ComputeContactStats()
{
  delete[] vector;
  memory->destroy(count);
}

/* ---------------------------------------------------------------------- */

void ComputeContactStats::init()
{
  // the pair style sets the neighbour and ghost cutoffs (2 x max radius for
  // granular styles), without it ghost particles would be missing

  if (force->pair == nullptr)
    error->all(FLERR, "Compute contact/stats requires a pair style be defined");

  // half list: each contact once (twice across a rank boundary with newton off)

  neighbor->add_request(this, NeighConst::REQ_SIZE | NeighConst::REQ_OCCASIONAL);
}

/* ---------------------------------------------------------------------- */

void ComputeContactStats::init_list(int /*id*/, NeighList *ptr)
{
  list = ptr;
}

/* ---------------------------------------------------------------------- */

void ComputeContactStats::compute_vector()
{
  invoked_vector = update->ntimestep;

  neighbor->build_one(list);

  const int nlocal = atom->nlocal;
  const int nall = nlocal + atom->nghost;
  if (atom->nmax > nmax) {
    nmax = atom->nmax;
    memory->destroy(count);
    memory->create(count, nmax, "contact/stats:count");
  }
  for (int i = 0; i < nall; i++) count[i] = 0.0;

  const int newton = force->newton_pair;
  const int inum = list->inum;
  const int *const ilist = list->ilist;
  const int *const numneigh = list->numneigh;
  int **const firstneigh = list->firstneigh;

  double **x = atom->x;
  const double *const radius = atom->radius;
  const int *const mask = atom->mask;

  // local sums; pair sums run over contacts (weight 1/2 for one stored on two ranks)

  double sum[NSUM] = {0.0};
  double ovlmax = 0.0;

  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    if (!(mask[i] & groupbit)) continue;

    const double xi = x[i][0], yi = x[i][1], zi = x[i][2];
    const double radi = radius[i];
    const int *const jlist = firstneigh[i];
    const int jnum = numneigh[i];

    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      if (!(mask[j] & groupbit)) continue;

      const double dx = xi - x[j][0];
      const double dy = yi - x[j][1];
      const double dz = zi - x[j][2];
      const double radsum = radi + radius[j];
      const double rsq = dx * dx + dy * dy + dz * dz;
      if (rsq >= radsum * radsum) continue;

      const double w = (newton || j < nlocal) ? 1.0 : 0.5;
      const double r = sqrt(rsq);
      const double overlap = radsum - r;
      count[i] += 1.0;
      if (newton || j < nlocal) count[j] += 1.0;
      sum[S_OVL] += w * overlap;
      if (overlap > ovlmax) ovlmax = overlap;

      if (r > 0.0) {    // coincident centres have no contact normal
        const double rinv2 = w / rsq;
        sum[S_PHI + 0] += dx * dx * rinv2;
        sum[S_PHI + 1] += dy * dy * rinv2;
        sum[S_PHI + 2] += dz * dz * rinv2;
        sum[S_PHI + 3] += dx * dy * rinv2;
        sum[S_PHI + 4] += dx * dz * rinv2;
        sum[S_PHI + 5] += dy * dz * rinv2;
      }
    }
  }
  if (newton) comm->reverse_comm(this);

  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double ncontact = count[i];
    sum[S_N] += 1.0;
    sum[S_RAD] += radius[i];
    sum[S_NC] += ncontact;
    if (ncontact == 0.0) sum[S_N0] += 1.0;
    else if (ncontact == 1.0) sum[S_N1] += 1.0;
  }

  double all[NSUM];
  MPI_Allreduce(sum, all, NSUM, MPI_DOUBLE, MPI_SUM, world);
  double allovlmax;
  MPI_Allreduce(&ovlmax, &allovlmax, 1, MPI_DOUBLE, MPI_MAX, world);

  // counts are sums of integers, exact in double far beyond any packing size

  const double n = all[S_N];
  const double n0 = all[S_N0];
  const double n1 = all[S_N1];
  const double twoc = all[S_NC];    // sum of per-particle contact counts = 2C

  for (int m = 0; m < NVALUES; m++) vector[m] = 0.0;
  vector[6] = 0.5 * twoc;
  vector[7] = n;
  if (n == 0.0) return;

  vector[0] = twoc / n;
  const double nmech = n - n0 - n1;
  if (nmech > 0.0) vector[1] = (twoc - n1) / nmech;
  vector[5] = (n0 + n1) / n;
  if (twoc == 0.0) return;

  // contact sums over C contacts: dividing by C gives per-contact means

  const double c = 0.5 * twoc;
  double phi[6];
  for (int k = 0; k < 6; k++) phi[k] = all[S_PHI + k] / c;
  double lmax, lmin;
  sym3_extreme_eigenvalues(phi, lmax, lmin);
  vector[2] = lmax - lmin;

  const double radmean = all[S_RAD] / n;
  if (radmean > 0.0) {
    vector[3] = all[S_OVL] / c / radmean;
    vector[4] = allovlmax / radmean;
  }
  for (int k = 0; k < 6; k++) vector[8 + k] = phi[k];
}

/* ---------------------------------------------------------------------- */

int ComputeContactStats::pack_reverse_comm(int n, int first, double *buf)
{
  for (int i = 0; i < n; i++) buf[i] = count[first + i];
  return n;
}

void ComputeContactStats::unpack_reverse_comm(int n, int *list_, double *buf)
{
  for (int i = 0; i < n; i++) count[list_[i]] += buf[i];
}

double ComputeContactStats::memory_usage()
{
  return (double) nmax * sizeof(double);
}
