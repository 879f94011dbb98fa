/* ----------------------------------------------------------------------
   demtriax: compute contact/stats (see compute_contact_stats.h)

   One pass over an occasional full neighbour list.  With a full list every
   contact i-j is met twice: once from i and once from j, on the same rank
   or, for a pair straddling a sub-domain boundary, once on each of the two
   ranks owning i and j.  So per-particle contact counts come out directly
   for owned particles, and every pair sum gets weight 1/2.  No reverse
   communication is needed.
------------------------------------------------------------------------- */

#include "compute_contact_stats.h"

#include "atom.h"
#include "error.h"
#include "force.h"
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
    Compute(lmp, narg, arg), list(nullptr)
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
}

/* ---------------------------------------------------------------------- */

ComputeContactStats::~ComputeContactStats()
{
  delete[] vector;
}

/* ---------------------------------------------------------------------- */

void ComputeContactStats::init()
{
  // the pair style sets the neighbour and ghost cutoffs (2 x max radius for
  // granular styles), without it ghost particles would be missing

  if (force->pair == nullptr)
    error->all(FLERR, "Compute contact/stats requires a pair style be defined");

  // full list: each contact seen from both particles, so owned particles get
  // complete contact counts without reverse communication

  neighbor->add_request(this, NeighConst::REQ_FULL | NeighConst::REQ_SIZE |
                                  NeighConst::REQ_OCCASIONAL);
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

  const int inum = list->inum;
  const int *const ilist = list->ilist;
  const int *const numneigh = list->numneigh;
  int **const firstneigh = list->firstneigh;

  double **x = atom->x;
  const double *const radius = atom->radius;
  const int *const mask = atom->mask;

  // local sums; pair sums run over ordered pairs (i,j) and are halved below

  double sum[NSUM] = {0.0};
  double ovlmax = 0.0;

  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    if (!(mask[i] & groupbit)) continue;

    const double xi = x[i][0], yi = x[i][1], zi = x[i][2];
    const double radi = radius[i];
    const int *const jlist = firstneigh[i];
    const int jnum = numneigh[i];
    int ncontact = 0;

    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      if (!(mask[j] & groupbit)) continue;

      const double dx = xi - x[j][0];
      const double dy = yi - x[j][1];
      const double dz = zi - x[j][2];
      const double radsum = radi + radius[j];
      const double rsq = dx * dx + dy * dy + dz * dz;
      if (rsq >= radsum * radsum) continue;

      const double r = sqrt(rsq);
      const double overlap = radsum - r;
      ncontact++;
      sum[S_OVL] += overlap;
      if (overlap > ovlmax) ovlmax = overlap;

      if (r > 0.0) {    // coincident centres have no contact normal
        const double rinv2 = 1.0 / rsq;
        sum[S_PHI + 0] += dx * dx * rinv2;
        sum[S_PHI + 1] += dy * dy * rinv2;
        sum[S_PHI + 2] += dz * dz * rinv2;
        sum[S_PHI + 3] += dx * dy * rinv2;
        sum[S_PHI + 4] += dx * dz * rinv2;
        sum[S_PHI + 5] += dy * dz * rinv2;
      }
    }

    sum[S_N] += 1.0;
    sum[S_RAD] += radi;
    sum[S_NC] += ncontact;
    if (ncontact == 0) sum[S_N0] += 1.0;
    else if (ncontact == 1) sum[S_N1] += 1.0;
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

  // ordered-pair sums over 2C entries: dividing by 2C gives per-contact means

  double phi[6];
  for (int k = 0; k < 6; k++) phi[k] = all[S_PHI + k] / twoc;
  double lmax, lmin;
  sym3_extreme_eigenvalues(phi, lmax, lmin);
  vector[2] = lmax - lmin;

  const double radmean = all[S_RAD] / n;
  if (radmean > 0.0) {
    vector[3] = all[S_OVL] / twoc / radmean;
    vector[4] = allovlmax / radmean;
  }
  for (int k = 0; k < 6; k++) vector[8 + k] = phi[k];
}
