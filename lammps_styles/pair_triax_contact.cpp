/* pair style triax/contact.  See pair_triax_contact.h for the syntax and the law. */

// square roots of non-negative numbers only: no errno handling in the force loop
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC optimize("no-math-errno")
#endif

#include "pair_triax_contact.h"

#include "fix_triax_contact_history.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "update.h"

#include <cmath>
#include <cstring>
#include <mpi.h>
#if defined(_OPENMP)
#include <omp.h>
#endif

using namespace LAMMPS_NS;

// scale the tangential force (h1, h2, h3) by ratio and store it, with 1/|F_t|, in h
static inline void store_scaled(double *h, double &h1, double &h2, double &h3, double ratio,
                                double inv_mag)
{
  h1 *= ratio;
  h2 *= ratio;
  h3 *= ratio;
  h[0] = h1;
  h[1] = h2;
  h[2] = h3;
  h[3] = inv_mag;
}

static constexpr const char *DUMMY_ID = "TRIAX_CONTACT_HISTORY_DUMMY";

/* ---------------------------------------------------------------------- */

PairTriaxContact::PairTriaxContact(LAMMPS *lmp) :
    Pair(lmp), affine(1), affine_active(0), sigma_star_value(0.0), roll_on(0), roll_relative(0),
    roll_k(0.0), roll_gamma(0.0), roll_mu(0.0), history(nullptr), onerad(nullptr),
    cand(nullptr), maxcand(0), rollbuf(nullptr), maxroll(0), tbuf(nullptr), tbuf_atoms(0),
    tbuf_threads(0)
{
  single_enable = 1;
  restartinfo = 1;
  finitecutflag = 1;
  single_extra = NSINGLE;
  svector = new double[NSINGLE];
  nextra = NEXTRA;
  pvector = new double[NEXTRA];
  for (int k = 0; k < NEXTRA; k++) pvector[k] = 0.0;
  for (int k = 0; k < NSINGLE; k++) svector[k] = 0.0;
  set_material(1.0, 0.0, 0.0, 0.0, 1);

  // a placeholder for the history fix, replaced by it at the first run: it
  // keeps the fix's place before fixes defined later (fix deform, balance...
  // must migrate atoms only after the history has been handed to the atoms)
  if (!modify->get_fix_by_id(DUMMY_ID) && !modify->get_fix_by_id(FixTriaxContactHistory::ID))
    modify->add_fix(fmt::format("{} all DUMMY", DUMMY_ID));
}

PairTriaxContact::~PairTriaxContact()
{
  delete[] svector;
  delete[] pvector;
  svector = pvector = nullptr;
  if (modify->get_fix_by_id(FixTriaxContactHistory::ID))
    modify->delete_fix(FixTriaxContactHistory::ID);
  if (modify->get_fix_by_id(DUMMY_ID)) modify->delete_fix(DUMMY_ID);
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
  }
  memory->destroy(onerad);
  memory->destroy(cand);
  memory->destroy(rollbuf);
  memory->sfree(tbuf);
}

void PairTriaxContact::allocate()
{
  allocated = 1;
  const int n = atom->ntypes + 1;
  memory->create(setflag, n, n, "pair:setflag");
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++) setflag[i][j] = 0;
  memory->create(cutsq, n, n, "pair:cutsq");
  memory->create(onerad, n, "pair:onerad");
  for (int i = 0; i < n; i++) onerad[i] = 0.0;
}

void PairTriaxContact::set_material(double g, double nu, double mu, double sq, int sqrt2)
{
  mat = TriaxLaw::make_material(g, nu, mu, sq, sqrt2);
  sigma_star_value = mat.sigma;
}

/* ----------------------------------------------------------------------
   pair_style triax/contact G nu mu Sq [sigma sqrt2|sq] [affine yes|no]
                            [rolling off | rolling k gamma mu_r] [rolling_stiffness absolute|kt]
   (re-issuing it changes the values and keeps the contact history)
------------------------------------------------------------------------- */

void PairTriaxContact::settings(int narg, char **arg)
{
  if (narg < 4)
    error->all(FLERR, "Pair style triax/contact needs G nu mu Sq (shear modulus [Pa], Poisson "
               "ratio, friction coefficient, rms roughness [m]), got {} argument(s)", narg);
  const double g = utils::numeric(FLERR, arg[0], false, lmp);
  const double nu = utils::numeric(FLERR, arg[1], false, lmp);
  const double mu = utils::numeric(FLERR, arg[2], false, lmp);
  const double sq = utils::numeric(FLERR, arg[3], false, lmp);
  if (!(g > 0.0) || !std::isfinite(g))
    error->all(FLERR, "Pair style triax/contact G (shear modulus) must be > 0 Pa, got {}", arg[0]);
  if (!(nu > -1.0 && nu < 0.5))
    error->all(FLERR, "Pair style triax/contact nu (Poisson ratio) must be in (-1, 0.5), got {}",
               arg[1]);
  if (!(mu >= 0.0) || !std::isfinite(mu))
    error->all(FLERR, "Pair style triax/contact mu (friction coefficient) must be >= 0, got {}",
               arg[2]);
  if (!(sq >= 0.0) || !std::isfinite(sq))
    error->all(FLERR, "Pair style triax/contact Sq (rms roughness) must be >= 0 m (0: smooth), "
               "got {}", arg[3]);

  int sqrt2 = 1;
  int aff = 1;
  int ron = 0, rrel = 0;
  double rk = 0.0, rgamma = 0.0, rmu = 0.0;
  int iarg = 4;
  while (iarg < narg) {
    const std::string key = arg[iarg];
    if (iarg + 1 >= narg)
      error->all(FLERR, "Pair style triax/contact keyword '{}' needs a value", key);
    const std::string val = arg[iarg + 1];
    if (key == "rolling" && val == "off") {
      ron = 0;
      iarg += 2;
      continue;
    }
    if (key == "rolling") {
      if (iarg + 3 >= narg)
        error->all(FLERR, "Pair style triax/contact rolling needs 'off' or three values: "
                   "k_roll gamma_roll mu_roll");
      rk = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      rgamma = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
      rmu = utils::numeric(FLERR, arg[iarg + 3], false, lmp);
      if (!(rk > 0.0) || !std::isfinite(rk))
        error->all(FLERR, "Pair style triax/contact rolling k_roll (rolling stiffness) must be "
                   "> 0, got {}", arg[iarg + 1]);
      if (!(rgamma >= 0.0) || !std::isfinite(rgamma))
        error->all(FLERR, "Pair style triax/contact rolling gamma_roll (rolling damping) must be "
                   ">= 0 N s/m, got {}", arg[iarg + 2]);
      if (!(rmu >= 0.0) || !std::isfinite(rmu))
        error->all(FLERR, "Pair style triax/contact rolling mu_roll (rolling friction) must be "
                   ">= 0, got {}", arg[iarg + 3]);
      ron = rmu > 0.0;    // mu_roll = 0 caps the rolling force at zero: off
      iarg += 4;
      continue;
    }
    if (key == "sigma") {
      if (val == "sqrt2") sqrt2 = 1;
      else if (val == "sq") sqrt2 = 0;
      else
        error->all(FLERR, "Pair style triax/contact sigma '{}' is unknown: valid values are "
                   "sqrt2 (sigma* = sqrt(2) Sq) and sq (sigma* = Sq)", val);
    } else if (key == "affine") {
      if (val == "yes") aff = 1;
      else if (val == "no") aff = 0;
      else
        error->all(FLERR, "Pair style triax/contact affine '{}' is unknown: valid values are "
                   "yes and no", val);
    } else if (key == "rolling_stiffness") {
      if (val == "absolute") rrel = 0;
      else if (val == "kt") rrel = 1;
      else
        error->all(FLERR, "Pair style triax/contact rolling_stiffness '{}' is unknown: valid "
                   "values are absolute (k_roll in N/m) and kt (k_roll a multiple of the "
                   "contact's tangential stiffness)", val);
    } else {
      error->all(FLERR, "Pair style triax/contact keyword '{}' is unknown: valid keywords are "
                 "sigma, affine, rolling and rolling_stiffness", key);
    }
    iarg += 2;
  }
  set_material(g, nu, mu, sq, sqrt2);
  affine = aff;
  roll_on = ron;
  roll_relative = rrel;
  roll_k = ron ? rk : 0.0;
  roll_gamma = ron ? rgamma : 0.0;
  roll_mu = ron ? rmu : 0.0;
}

/* pair_coeff * *: one material for all types */

void PairTriaxContact::coeff(int narg, char **arg)
{
  if (narg != 2)
    error->all(FLERR, "Pair coeff for triax/contact takes only the two atom type ranges "
               "(e.g. pair_coeff * *); G nu mu Sq are given in pair_style, got {} arguments",
               narg);
  if (!allocated) allocate();
  int ilo, ihi, jlo, jhi;
  utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
  utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);
  int count = 0;
  for (int i = ilo; i <= ihi; i++)
    for (int j = (jlo > i ? jlo : i); j <= jhi; j++) {
      setflag[i][j] = 1;
      count++;
    }
  if (count == 0) error->all(FLERR, "Pair coeff for triax/contact: no atom type pairs in {} {}",
                             arg[0], arg[1]);
}

/* ---------------------------------------------------------------------- */

void PairTriaxContact::init_style()
{
  if (!atom->radius_flag || !atom->rmass_flag || !atom->omega_flag || !atom->torque_flag)
    error->all(FLERR, "Pair style triax/contact needs atom style sphere (per-atom radius, mass, "
               "angular velocity and torque)");
  if (comm->ghost_velocity == 0)
    error->all(FLERR, "Pair style triax/contact needs the velocities of ghost atoms: use "
               "comm_modify vel yes");
  if (!force->newton_pair)
    error->all(FLERR, "Pair style triax/contact needs newton on (pair)");
  if (affine && domain->triclinic)
    error->all(FLERR, "Pair style triax/contact affine yes needs an orthogonal box (the "
               "streaming term uses the diagonal box rates); use affine no");

  neighbor->add_request(this, NeighConst::REQ_SIZE);

  // the history store, created once (at the first run, so that a restart
  // file's per-atom history, read by then, is handed to it)
  if (!history) {
    Fix *old = modify->get_fix_by_id(FixTriaxContactHistory::ID);
    if (old) history = dynamic_cast<FixTriaxContactHistory *>(old);
    if (!history) {
      const std::string cmd = fmt::format("{} all {} {}", FixTriaxContactHistory::ID,
                                          FixTriaxContactHistory::STYLE, history_values());
      Fix *made = modify->get_fix_by_id(DUMMY_ID) ? modify->replace_fix(DUMMY_ID, cmd, 1)
                                                   : modify->add_fix(cmd);
      history = dynamic_cast<FixTriaxContactHistory *>(made);
    }
    if (!history) error->all(FLERR, "Pair style triax/contact could not create its history fix");
  }
  history->pair = this;
  // rolling switched on or off since the history was made: the per-atom lists gain or
  // lose the rolling spring force (zero where it starts)
  history->set_values(history_values());

  // the streaming term needs a fix that changes the box size (it sets
  // domain->h_rate); without one, a stale box rate must not be used
  affine_active = 0;
  if (affine)
    for (const auto &ifix : modify->get_fix_list())
      if (ifix->box_change & Fix::BOX_CHANGE_SIZE) affine_active = 1;

  // cutoff per type: largest radius of the type
  const int nt = atom->ntypes;
  auto *local = new double[nt + 1];
  for (int t = 0; t <= nt; t++) local[t] = 0.0;
  const double *radius = atom->radius;
  const int *type = atom->type;
  for (int i = 0; i < atom->nlocal; i++)
    if (radius[i] > local[type[i]]) local[type[i]] = radius[i];
  MPI_Allreduce(local, onerad, nt + 1, MPI_DOUBLE, MPI_MAX, world);
  delete[] local;
}

double PairTriaxContact::init_one(int i, int j)
{
  if (setflag[i][j] == 0)
    error->all(FLERR, "Pair style triax/contact: pair_coeff is missing for types {} {}", i, j);
  return onerad[i] + onerad[j];
}

/* ---------------------------------------------------------------------- */

void PairTriaxContact::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);

  if (!history || !history->entries_valid)
    error->one(FLERR, "Pair style triax/contact: the contact history does not match the "
               "neighbour list (internal error)");
  if (update->setupflag && affine_active && domain->deform_vremap)
    error->all(FLERR, "Pair style triax/contact affine yes with fix deform remap v would count "
               "the affine velocity twice: use remap x, or affine no");
  const int aff = affine_active;
  const int tally = vflag_either;

  if (history->values != history_values())
    error->one(FLERR, "Pair style triax/contact: the contact history holds {} values per "
               "contact, the law needs {} (internal error)", history->values, history_values());
  if (roll_on) dispatch<1>(aff, tally);
  else dispatch<0>(aff, tally);

  if (vflag_fdotr) virial_fdotr_compute();

  history->store_current = 0;
  pvector[2] = history->lost;
  pvector[3] = history->migrated;
  pvector[4] = history->rebuilds;
}

template <int ROLL> void PairTriaxContact::dispatch(int aff, int tally)
{
  if (mat.rough) {
    if (aff) tally ? eval<1, 1, 1, ROLL>() : eval<1, 1, 0, ROLL>();
    else tally ? eval<1, 0, 1, ROLL>() : eval<1, 0, 0, ROLL>();
  } else {
    if (aff) tally ? eval<0, 1, 1, ROLL>() : eval<0, 1, 0, ROLL>();
    else tally ? eval<0, 0, 1, ROLL>() : eval<0, 0, 0, ROLL>();
  }
}

/* ----------------------------------------------------------------------
   threads of the force loop: comm->nthreads (1 without OpenMP, and for per-atom
   virial tallies, which add to shared arrays)
------------------------------------------------------------------------- */

int PairTriaxContact::threads_for(int tally) const
{
#if defined(_OPENMP)
  return tally ? 1 : comm->nthreads;
#else
  (void) tally;
  return 1;
#endif
}

static inline int thread_id()
{
#if defined(_OPENMP)
  return omp_get_thread_num();
#else
  return 0;
#endif
}

// buffers for nthr - 1 threads of at least nall atoms (and atom->nmax), zeroed
void PairTriaxContact::grow_thread_buffers(int nthr, int nall)
{
  if (nthr - 1 <= tbuf_threads && nall <= tbuf_atoms) return;
  tbuf_threads = nthr - 1 > tbuf_threads ? nthr - 1 : tbuf_threads;
  tbuf_atoms = nall > atom->nmax ? nall : atom->nmax;
  const bigint n = (bigint) tbuf_threads * 6 * tbuf_atoms;
  memory->sfree(tbuf);
  tbuf = (double *) memory->smalloc(n * sizeof(double), "pair:tbuf");
  for (bigint q = 0; q < n; q++) tbuf[q] = 0.0;
}

/* ----------------------------------------------------------------------
   the force loop.  Per contact the operations of stock mindlin/force (see the
   header), written for speed with changes of rounding only:
   - two flat passes: the first tests every neighbour for contact, branch-free,
     into one list of contacts; the second computes the contacts, with no
     per-atom loop exits and hardly any data-dependent branch;
   - the rescale that keeps |F_t| after the projection onto the new tangent
     plane is 1/sqrt(1-e), e = (F_t.n)^2/|F_t|^2 (~1e-10 a step), by its series
     (the exact form above e = 1e-6), with 1/|F_t| stored beside F_t by the
     previous step, so no square root or division on this path;
   - the Coulomb cap is branch-free (while shearing, half the contacts slide);
   - one division for 1/r and 1/(R_i+R_j); per-atom arrays read through their
     contiguous storage.
------------------------------------------------------------------------- */

/* the atoms ilist[ii0..ii1) with both passes, forces and torques into fo and to: the
   contacts of these atoms are listed from cl (room for their neighbour entries).  A
   function of its own (not a lambda capturing eval's locals): its pointers stay in
   registers, where a capture's would be reloaded after every store of a contact flag */

template <int ROUGH, int AFFINE, int TALLY, int ROLL>
void PairTriaxContact::eval_atoms(int ii0, int ii1, double *const fo, double *const to,
                                  int *const cl, double *const rb, int &ncontact, int &nslide,
                                  int &nroll)
{
  const double *const x = atom->x[0];
  const double *const v = atom->v[0];
  const double *const omega = atom->omega[0];
  const double *const radius = atom->radius;
  const int nlocal = atom->nlocal;

  const int *const ilist = list->ilist;
  const int *const numneigh = list->numneigh;
  int **const firstneigh = list->firstneigh;

  const int *const offset = history->offset;
  double *const ftall = history->ft;
  unsigned char *const touchall = history->touch;

  const TriaxLaw::Material m = mat;
  const TriaxLaw::RoughTables &tab = TriaxLaw::rough_tables();
  const double mu = m.mu;
  const double dt = update->dt;
  const int hist_update = update->setupflag ? 0 : 1;
  const int friction = mu > 0.0;

  double rate0 = 0.0, rate1 = 0.0, rate2 = 0.0;
  if (AFFINE) {
    rate0 = domain->h_rate[0] / domain->prd[0];
    rate1 = domain->h_rate[1] / domain->prd[1];
    rate2 = domain->h_rate[2] / domain->prd[2];
  }

  constexpr int ES = ROLL ? FixTriaxContactHistory::ESTRIDE_ROLL : FixTriaxContactHistory::ESTRIDE;
  const double rk = roll_k, rgamma = roll_gamma, rmu = roll_mu;
  const int rrel = roll_relative;

  int nc = 0;
  for (int ii = ii0; ii < ii1; ii++) {
    const int i = ilist[ii];
    const double xi = x[3 * i], yi = x[3 * i + 1], zi = x[3 * i + 2];
    const double radi = radius[i];
    const int *const jlist = firstneigh[i];
    const int jnum = numneigh[i];
    const int k0 = offset[i];
    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      const double delx = xi - x[3 * j];
      const double dely = yi - x[3 * j + 1];
      const double delz = zi - x[3 * j + 2];
      const double rsq = delx * delx + dely * dely + delz * delz;
      const double radsum = radi + radius[j];
      const int in = rsq < radsum * radsum;
      const int k = k0 + jj;
      int *const cnd = cl + 3 * nc;
      cnd[0] = i;
      cnd[1] = j;
      cnd[2] = k;
      nc += in;
      if (touchall[k] > in) {    // the contact opened: it loses its history
        double *const h = ftall + ES * k;
        h[0] = h[1] = h[2] = h[3] = 0.0;
        if (ROLL) h[4] = h[5] = h[6] = h[7] = 0.0;
      }
      touchall[k] = (unsigned char) in;
    }
  }
  ncontact = nc;

  // pass 2: one flat loop over the contacts
  for (int c = 0; c < nc; c++) {
    const int i = cl[3 * c];
    const int j = cl[3 * c + 1];
    double *const h = ftall + ES * cl[3 * c + 2];
    {
      const double delx = x[3 * i] - x[3 * j];
      const double dely = x[3 * i + 1] - x[3 * j + 1];
      const double delz = x[3 * i + 2] - x[3 * j + 2];
      const double rsq = delx * delx + dely * dely + delz * delz;
      const double radi = radius[i];
      const double radj = radius[j];
      const double radsum = radi + radj;
      const double r = sqrt(rsq);
      const double inv = 1.0 / (r * radsum);    // one division for 1/r and 1/(R_i+R_j)
      const double rinv = radsum * inv;
      const double delta = radsum - r;
      const double reff = radi * radj * (r * inv);
      const double nx = rinv * delx, ny = rinv * dely, nz = rinv * delz;

      double dfn, kt;
      const double fn = TriaxLaw::normal_law<ROUGH>(m, tab, delta, reff, dfn, kt);
      const double fscrit = mu * fn;

      double h1 = 0.0, h2 = 0.0, h3 = 0.0;
      if (friction) {
        h1 = h[0];
        h2 = h[1];
        h3 = h[2];
        if (hist_update) {
          // relative velocity at the contact, with the cell's streaming velocity
          double vr1 = v[3 * i] - v[3 * j];
          double vr2 = v[3 * i + 1] - v[3 * j + 1];
          double vr3 = v[3 * i + 2] - v[3 * j + 2];
          if (AFFINE) {
            vr1 += rate0 * delx;
            vr2 += rate1 * dely;
            vr3 += rate2 * delz;
          }
          const double vnnr = vr1 * nx + vr2 * ny + vr3 * nz;
          const double wr1 = radi * omega[3 * i] + radj * omega[3 * j];
          const double wr2 = radi * omega[3 * i + 1] + radj * omega[3 * j + 1];
          const double wr3 = radi * omega[3 * i + 2] + radj * omega[3 * j + 2];
          const double vtr1 = (vr1 - vnnr * nx) - (wr2 * nz - wr3 * ny);
          const double vtr2 = (vr2 - vnnr * ny) - (wr3 * nx - wr1 * nz);
          const double vtr3 = (vr3 - vnnr * nz) - (wr1 * ny - wr2 * nx);

          // rotate the stored force onto the new tangent plane, keeping |F_t|:
          // factor 1/sqrt(1-e), e = (F.n)^2/|F|^2 (~1e-10 per step), by its series
          const double rsht = h1 * nx + h2 * ny + h3 * nz;
          if (fabs(rsht) > TriaxLaw::FRAME_EPSILON * fscrit)
            TriaxLaw::project_keeping_magnitude(h1, h2, h3, rsht, h[3], nx, ny, nz);
          // incremental elastic update
          const double inc = -kt * dt;
          h1 += inc * vtr1;
          h2 += inc * vtr2;
          h3 += inc * vtr3;
        }

        // Coulomb cap, branch-free (many contacts slide while shearing):
        // ratio = 1 when |F_t| <= mu F_n
        const double mag = sqrt(h1 * h1 + h2 * h2 + h3 * h3);
        nslide += mag > fscrit;
        if (hist_update) {
          const double hi = (mag > fscrit ? mag : fscrit) + 1e-300;
          const double lo = (mag < fscrit ? mag : fscrit) + 1e-300;
          store_scaled(h, h1, h2, h3, fscrit / hi, 1.0 / lo);    // 1/|F_t|: huge, unused, at F_t = 0
        } else if (mag > fscrit * (1.0 + 1e-12)) {
          // the setup evaluation (start of a run) caps, as stock does, but only a
          // force that exceeds mu F_n by more than rounding (mu lowered between
          // runs): re-capping an already capped force would change its last bits,
          // and a run split in pieces or restarted would not continue exactly as
          // an unbroken one
          store_scaled(h, h1, h2, h3, fscrit / mag, 1.0 / fscrit);
        }
      } else {
        h[0] = h[1] = h[2] = h[3] = 0.0;    // mu = 0 caps F_t at zero
      }

      const double fx = fn * nx + h1;
      const double fy = fn * ny + h2;
      const double fz = fn * nz + h3;
      const double c1 = nz * h2 - ny * h3;    // -(n x F_t)
      const double c2 = nx * h3 - nz * h1;
      const double c3 = ny * h1 - nx * h2;
      const double di = radi - 0.5 * delta;
      const double dj = radj - 0.5 * delta;

      fo[3 * i] += fx;
      fo[3 * i + 1] += fy;
      fo[3 * i + 2] += fz;
      to[3 * i] += di * c1;
      to[3 * i + 1] += di * c2;
      to[3 * i + 2] += di * c3;
      fo[3 * j] -= fx;
      fo[3 * j + 1] -= fy;
      fo[3 * j + 2] -= fz;
      to[3 * j] += dj * c1;
      to[3 * j + 1] += dj * c2;
      to[3 * j + 2] += dj * c3;

      if (ROLL) {    // what the rolling pass needs of this contact
        double *const q = rb + 6 * c;
        q[0] = nx;
        q[1] = ny;
        q[2] = nz;
        q[3] = reff;    // R* = R_i R_j/(R_i + R_j)
        q[4] = rmu * fn;
        q[5] = rrel ? rk * kt : rk;
      }

      if (TALLY) ev_tally_xyz(i, j, nlocal, 1, 0.0, 0.0, fx, fy, fz, delx, dely, delz);
    }
  }

  // pass 3, rolling resistance (contact_law.h rolling_law) over the same contacts: a loop
  // of its own keeps pass 2 as it is without rolling and gives this short body the
  // registers (in pass 2 its values spilled to the stack)
  if (ROLL) {
    for (int c = 0; c < nc; c++) {
      const int i = cl[3 * c];
      const int j = cl[3 * c + 1];
      double *const h = ftall + ES * cl[3 * c + 2];
      const double *const q = rb + 6 * c;
      const double nx = q[0], ny = q[1], nz = q[2], rs = q[3], frcrit = q[4];
      // rolling velocity R* (w_i - w_j) x n
      const double w1 = omega[3 * i] - omega[3 * j];
      const double w2 = omega[3 * i + 1] - omega[3 * j + 1];
      const double w3 = omega[3 * i + 2] - omega[3 * j + 2];
      const double vrl[3] = {rs * (w2 * nz - w3 * ny), rs * (w3 * nx - w1 * nz),
                             rs * (w1 * ny - w2 * nx)};
      double fr[3];
      TriaxLaw::rolling_law(q, vrl, q[5], rgamma, frcrit, dt, hist_update, h + 4, fr);
      nroll += fr[0] * fr[0] + fr[1] * fr[1] + fr[2] * fr[2] >= frcrit * frcrit * (1.0 - 1e-12);
      // torque R* n x F_r on i, its opposite on j
      const double r1 = rs * (ny * fr[2] - nz * fr[1]);
      const double r2 = rs * (nz * fr[0] - nx * fr[2]);
      const double r3 = rs * (nx * fr[1] - ny * fr[0]);
      to[3 * i] += r1;
      to[3 * i + 1] += r2;
      to[3 * i + 2] += r3;
      to[3 * j] -= r1;
      to[3 * j + 1] -= r2;
      to[3 * j + 2] -= r3;
    }
  }
}

template <int ROUGH, int AFFINE, int TALLY, int ROLL> void PairTriaxContact::eval()
{
  double *const f = atom->f[0];
  double *const torque = atom->torque[0];
  const int inum = list->inum;
  const int *const ilist = list->ilist;
  const int *const numneigh = list->numneigh;
  const int *const offset = history->offset;

  // room for pass 1's list of contacts (i, j, entry): one per neighbour entry
  const int nentry = inum ? offset[ilist[inum - 1]] + numneigh[ilist[inum - 1]] : 0;
  if (nentry > maxcand) {
    maxcand = nentry + nentry / 4 + 64;
    memory->destroy(cand);
    memory->create(cand, 3 * maxcand, "pair:cand");
  }
  // and for the rolling pass's 6 values per contact
  if (ROLL && maxcand > maxroll) {
    maxroll = maxcand;
    memory->destroy(rollbuf);
    memory->create(rollbuf, 6 * maxroll, "pair:rollbuf");
  }

  int ncontact = 0, nslide = 0, nroll = 0;
  const int nthr = threads_for(TALLY);
  if (nthr <= 1) {
    eval_atoms<ROUGH, AFFINE, TALLY, ROLL>(0, inum, f, torque, cand, rollbuf, ncontact, nslide,
                                           nroll);
  } else {
    // threads: atoms split by neighbour entries; thread 0 adds into f and torque,
    // the others into their own zeroed buffers, summed in after the loop (and left
    // zeroed), in thread order, so that a run is the same for the same threads
    const int nall = atom->nlocal + atom->nghost;
    grow_thread_buffers(nthr, nall);
    double *const buf = tbuf;
    const int stride = 6 * tbuf_atoms;
#if defined(_OPENMP)
#pragma omp parallel num_threads(nthr) reduction(+ : ncontact, nslide, nroll)
#endif
    {
      const int t = thread_id();
      auto first = [&](int part) {    // first ii whose entries start at or after part/nthr
        const long target = (long) nentry * part / nthr;
        int lo = 0, hi = inum;
        while (lo < hi) {
          const int mid = (lo + hi) / 2;
          if (offset[ilist[mid]] < target) lo = mid + 1;
          else hi = mid;
        }
        return lo;
      };
      const int ii0 = first(t), ii1 = first(t + 1);
      double *const fo = t ? buf + (long) (t - 1) * stride : f;
      double *const to = t ? fo + 3 * tbuf_atoms : torque;
      int nct = 0, nsl = 0, nrl = 0;
      if (ii1 > ii0)
        eval_atoms<ROUGH, AFFINE, TALLY, ROLL>(
            ii0, ii1, fo, to, cand + 3 * (long) offset[ilist[ii0]],
            ROLL ? rollbuf + 6 * (long) offset[ilist[ii0]] : nullptr, nct, nsl, nrl);
      ncontact += nct;
      nslide += nsl;
      nroll += nrl;
#if defined(_OPENMP)
#pragma omp barrier
#endif
      const long a = 3L * nall * t / nthr, b = 3L * nall * (t + 1) / nthr;
      for (int s = 1; s < nthr; s++) {
        double *const bf = buf + (long) (s - 1) * stride;
        double *const bt = bf + 3 * tbuf_atoms;
        for (long q = a; q < b; q++) {
          f[q] += bf[q];
          torque[q] += bt[q];
          bf[q] = 0.0;
          bt[q] = 0.0;
        }
      }
    }
  }

  pvector[0] = ncontact;
  pvector[1] = nslide;
  pvector[5] = nroll;
}

/* ----------------------------------------------------------------------
   one pair, for compute pair/local: F_n and the stored F_t
------------------------------------------------------------------------- */

double PairTriaxContact::single(int i, int j, int /*itype*/, int /*jtype*/, double rsq,
                                double /*factor_coul*/, double /*factor_lj*/, double &fforce)
{
  for (int k = 0; k < NSINGLE; k++) svector[k] = 0.0;
  fforce = 0.0;
  const double *radius = atom->radius;
  const double radsum = radius[i] + radius[j];
  if (rsq >= radsum * radsum) return 0.0;

  const double r = sqrt(rsq);
  const double delta = radsum - r;
  const double reff = radius[i] * radius[j] / radsum;
  double dfn, kt;
  const double fn = TriaxLaw::contact_law(mat, delta, reff, dfn, kt);
  fforce = fn / r;
  svector[0] = delta;
  svector[1] = fn;

  if (history) {
    double sign = 1.0;
    int k = history->find_entry(i, j);
    if (k < 0 && j < atom->nlocal) {
      k = history->find_entry(j, i);
      sign = -1.0;
    }
    if (k >= 0 && history->touch[k]) {
      const double *h = history->ft + history->stride() * k;
      svector[3] = sign * h[0];
      svector[4] = sign * h[1];
      svector[5] = sign * h[2];
      svector[2] = sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
    }
  }
  return 0.0;
}

void *PairTriaxContact::extract(const char *str, int &dim)
{
  dim = 0;
  if (strcmp(str, "G") == 0) return (void *) &mat.gmod;
  if (strcmp(str, "nu") == 0) return (void *) &mat.poisson;
  if (strcmp(str, "mu") == 0) return (void *) &mat.mu;
  if (strcmp(str, "Sq") == 0) return (void *) &mat.sq;
  if (strcmp(str, "sigma_star") == 0) return (void *) &sigma_star_value;
  if (strcmp(str, "estar") == 0) return (void *) &mat.estar;
  if (strcmp(str, "k_roll") == 0) return (void *) &roll_k;
  if (strcmp(str, "gamma_roll") == 0) return (void *) &roll_gamma;
  if (strcmp(str, "mu_roll") == 0) return (void *) &roll_mu;
  return nullptr;
}

/* ----------------------------------------------------------------------
   restart: the settings and the type pairs set; the contact history goes
   with the atoms (fix TRIAX/CONTACT/HISTORY)
------------------------------------------------------------------------- */

// the first flag holds sigma_sqrt2 (bit 0) and "a rolling record follows" (bit 1): with
// rolling off the record is the one written before rolling existed
static constexpr int ROLL_RECORD = 2;

void PairTriaxContact::write_restart_settings(FILE *fp)
{
  double d[4] = {mat.gmod, mat.poisson, mat.mu, mat.sq};
  int flags[2] = {mat.sigma_sqrt2 | (roll_on ? ROLL_RECORD : 0), affine};
  fwrite(d, sizeof(double), 4, fp);
  fwrite(flags, sizeof(int), 2, fp);
  if (roll_on) {
    double r[4] = {roll_k, roll_gamma, roll_mu, (double) roll_relative};
    fwrite(r, sizeof(double), 4, fp);
  }
}

void PairTriaxContact::read_restart_settings(FILE *fp)
{
  double d[4] = {0.0, 0.0, 0.0, 0.0};
  int flags[2] = {1, 1};
  double r[4] = {0.0, 0.0, 0.0, 0.0};
  if (comm->me == 0) {
    utils::sfread(FLERR, d, sizeof(double), 4, fp, nullptr, error);
    utils::sfread(FLERR, flags, sizeof(int), 2, fp, nullptr, error);
    if (flags[0] & ROLL_RECORD) utils::sfread(FLERR, r, sizeof(double), 4, fp, nullptr, error);
  }
  MPI_Bcast(d, 4, MPI_DOUBLE, 0, world);
  MPI_Bcast(flags, 2, MPI_INT, 0, world);
  MPI_Bcast(r, 4, MPI_DOUBLE, 0, world);
  set_material(d[0], d[1], d[2], d[3], flags[0] & 1);
  affine = flags[1];
  roll_on = (flags[0] & ROLL_RECORD) ? 1 : 0;
  roll_k = r[0];
  roll_gamma = r[1];
  roll_mu = r[2];
  roll_relative = (int) r[3];
}

void PairTriaxContact::write_restart(FILE *fp)
{
  write_restart_settings(fp);
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) fwrite(&setflag[i][j], sizeof(int), 1, fp);
}

void PairTriaxContact::read_restart(FILE *fp)
{
  read_restart_settings(fp);
  allocate();
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) {
      if (comm->me == 0) utils::sfread(FLERR, &setflag[i][j], sizeof(int), 1, fp, nullptr, error);
      MPI_Bcast(&setflag[i][j], 1, MPI_INT, 0, world);
    }
}

double PairTriaxContact::memory_usage()
{
  return Pair::memory_usage() + 3.0 * maxcand * sizeof(int) + 6.0 * maxroll * sizeof(double) +
      6.0 * tbuf_threads * tbuf_atoms * sizeof(double);
}
