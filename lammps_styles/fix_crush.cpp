/* ----------------------------------------------------------------------
   demtriax: fix crush and command crush/insert (see fix_crush.h)
------------------------------------------------------------------------- */

#include "fix_crush.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix_triax.h"
#include "force.h"
#include "library.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "pair.h"
#include "update.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <mpi.h>
#include <string>
#include <vector>

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {
constexpr double PI = 3.14159265358979323846;
constexpr double FOUR_THIRDS_PI = 4.0 * PI / 3.0;
constexpr int NVEC = 12;
constexpr int NCOL = 3;       // per atom: sigma_f, draws, the criterion's value
constexpr int NGLOBAL = 9;    // restart: pool events inserted checks insert_calls density seed_hi seed_lo capped

double positive(Error *error, const char *key, const char *val, bool allow_zero = false)
{
  double v = 0.0;
  try {
    v = std::stod(val);
  } catch (...) {
    error->all(FLERR, "Fix crush: {} must be a number, not '{}'", key, val);
  }
  if (!std::isfinite(v) || v < 0.0 || (!allow_zero && v == 0.0))
    error->all(FLERR, "Fix crush: {} must be {} (got {})", key,
               allow_zero ? "a finite number >= 0" : "a finite number > 0", val);
  return v;
}
}    // namespace

/* ---------------------------------------------------------------------- */

FixCrush::FixCrush(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), rlim(5.0e-5), eps(0.01), density(0.0), fine_type(1), density_auto(1),
    seed(0), criterion(MAX_FORCE), chi(100.0), alpha(1.0), young(0.0), poisson(0.0),
    triax(nullptr), strength(nullptr), fmax(nullptr), dmax(nullptr), gstress(nullptr),
    nmax_comm(0), pool(0.0), events(0.0), inserted(0.0), last_events(0.0), checks(0.0),
    insert_calls(0.0), capped(0.0), value_max(0.0)
{
  if (!atom->radius_flag || !atom->rmass_flag)
    error->all(FLERR, "Fix crush needs atom style sphere (per-atom radius and mass)");

  nevery = 1;
  bool have_seed = false, have_line = false, have_survival = false;
  for (int iarg = 3; iarg < narg; iarg += 2) {
    const std::string key = arg[iarg];
    if (iarg + 1 >= narg) error->all(FLERR, "Fix crush: keyword {} needs a value", key);
    const char *val = arg[iarg + 1];
    if (key == "line") {
      if (iarg + 2 >= narg) error->all(FLERR, "Fix crush: keyword line needs two values (A B)");
      law.a = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      law.b = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
      if (!(law.a < 0.0) || !(law.b > 0.0) || !std::isfinite(law.a) || !std::isfinite(law.b))
        error->all(FLERR, "Fix crush: line A B needs a slope A < 0 and an intercept B > 0 "
                   "(P_s = A sigma/sigma_0,d + B), got {} {}", arg[iarg + 1], arg[iarg + 2]);
      have_line = true;
      iarg++;
    } else if (key == "criterion") {
      if (strcmp(val, "max_force") == 0) criterion = MAX_FORCE;
      else if (strcmp(val, "christensen") == 0) criterion = CHRISTENSEN;
      else
        error->all(FLERR, "Fix crush: criterion must be max_force or christensen, got '{}'", val);
    } else if (key == "chi") chi = positive(error, "chi (C/T - 1 of christensen)", val);
    else if (key == "alpha") alpha = positive(error, "alpha (factor on the compressive strength)", val);
    else if (key == "events") events_path = val;
    else if (key == "weibull") law.m = positive(error, "weibull (Weibull modulus m)", val);
    else if (key == "sigma0") law.sigma0 = positive(error, "sigma0 [Pa]", val);
    else if (key == "d0") law.d0 = positive(error, "d0 [m]", val);
    else if (key == "survival") {
      law.s0 = positive(error, "survival (P_s at sigma_0,d)", val);
      if (law.s0 >= 1.0) error->all(FLERR, "Fix crush: survival must lie in (0, 1), got {}", val);
      have_survival = true;
    } else if (key == "rlim") rlim = positive(error, "rlim (comminution radius) [m]", val);
    else if (key == "every") {
      nevery = utils::inumeric(FLERR, val, false, lmp);
      if (nevery < 1) error->all(FLERR, "Fix crush: every must be an integer >= 1, got {}", val);
    } else if (key == "eps") eps = positive(error, "eps (overlap factor)", val, true);
    else if (key == "seed") {
      const bigint s = utils::bnumeric(FLERR, val, false, lmp);
      if (s <= 0) error->all(FLERR, "Fix crush: seed must be an integer > 0, got {}", val);
      seed = (uint64_t) s;
      have_seed = true;
    } else if (key == "density") {
      if (strcmp(val, "auto") == 0) density_auto = 1;
      else {
        density = positive(error, "density [kg/m^3]", val);
        density_auto = 0;
      }
    } else if (key == "type") {
      fine_type = utils::inumeric(FLERR, val, false, lmp);
      if (fine_type < 1 || fine_type > atom->ntypes)
        error->all(FLERR, "Fix crush: type must be an atom type 1..{}, got {}", atom->ntypes, val);
    } else
      error->all(FLERR, "Fix crush: unknown keyword '{}' (valid: weibull sigma0 d0 line "
                 "survival criterion chi alpha rlim every eps seed density type events)", key);
  }
  if (!have_seed) error->all(FLERR, "Fix crush: keyword seed is required (an integer > 0)");
  if (have_line && have_survival)
    error->all(FLERR, "Fix crush: give the survival line (line A B) or the survival at "
               "sigma_0,d to fit it to (survival S0), not both");

  if (have_survival) {
    TriaxCrush::fit_line(law);
    if (!(law.a < 0.0))
      error->all(FLERR, "Fix crush: the survival line has slope {} >= 0 for weibull {} "
                 "survival {}", law.a, law.m, law.s0);
  }

  vector_flag = 1;
  size_vector = NVEC;
  global_freq = 1;
  extvector = 0;
  peratom_flag = 1;
  size_peratom_cols = NCOL;
  peratom_freq = 1;
  restart_global = 1;
  restart_peratom = 1;
  create_attribute = 1;
  comm_forward = 2;
  comm_reverse = criterion == CHRISTENSEN ? 8 : 2;
  maxexchange = NCOL;

  FixCrush::grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
  atom->add_callback(Atom::RESTART);

  // density of the fines: the sample's mean (all particles share one density here)
  double loc[2] = {0.0, 0.0}, tot[2];
  for (int i = 0; i < atom->nlocal; i++) {
    loc[0] += atom->rmass[i];
    loc[1] += FOUR_THIRDS_PI * pow(atom->radius[i], 3);
  }
  MPI_Allreduce(loc, tot, 2, MPI_DOUBLE, MPI_SUM, world);
  if (density_auto) density = tot[1] > 0.0 ? tot[0] / tot[1] : 0.0;

  for (int i = 0; i < atom->nlocal; i++) {
    FixCrush::set_arrays(i);
    assign_strength(i);
  }

  if (comm->me == 0)
    utils::logmesg(lmp, "Fix crush: survival line P_s = {:.6g} sigma/sigma_0,d + {:.6g}; "
                   "sigma_f/sigma_0,d uniform in [{:.6g}, {:.6g}]; criterion {}{}; seed {}; "
                   "fines r = {} rho = {:.6g}; check every {} steps\n",
                   law.a, law.b, TriaxCrush::xmin(law), TriaxCrush::xmax(law),
                   criterion == CHRISTENSEN ? "christensen" : "max_force",
                   criterion == CHRISTENSEN ? fmt::format(" (chi {}, alpha {})", chi, alpha) : "",
                   seed, rlim, density, nevery);
}

FixCrush::~FixCrush()
{
  atom->delete_callback(id, Atom::GROW);
  atom->delete_callback(id, Atom::RESTART);
  memory->destroy(strength);
  memory->destroy(fmax);
  memory->destroy(dmax);
  memory->destroy(gstress);
}

int FixCrush::setmask()
{
  return END_OF_STEP;
}

void FixCrush::init()
{
  if (!force->pair || !force->pair->single_enable)
    error->all(FLERR, "Fix crush needs a pair style with single() (pair granular or "
               "triax/contact) for the normal contact forces");
  if (density <= 0.0)
    error->all(FLERR, "Fix crush: the density of the fines is unknown (no atoms when the fix "
               "was defined): give density RHO");
  if (criterion == CHRISTENSEN) {
    // the grain stress needs the tangential forces, and C the elastic constants: the
    // project's pair style has both
    Pair *pair = force->pair_match("triax/contact", 1);
    if (!pair)
      error->all(FLERR, "Fix crush: criterion christensen needs pair style triax/contact (its "
                 "tangential forces and G, nu)");
    int dim;
    const double g = *(double *) pair->extract("G", dim);
    poisson = *(double *) pair->extract("nu", dim);
    young = 2.0 * g * (1.0 + poisson);
  }
  triax = nullptr;
  for (auto &f : modify->get_fix_by_style("^triax$")) triax = f;
}

void FixCrush::setup(int)
{
  for (int i = 0; i < atom->nlocal; i++)
    if (strength[i][0] < 0.0) assign_strength(i);
}

/* ---------------------------------------------------------------------- */

void FixCrush::assign_strength(int i, double f_old)
{
  const auto k = (uint64_t) strength[i][1];
  const double u = TriaxCrush::uniform(seed, TriaxCrush::STRENGTH, (uint64_t) atom->tag[i], k);
  strength[i][0] = TriaxCrush::strength(law, 2.0 * atom->radius[i], u, f_old);
  strength[i][1] = (double) (k + 1);
}

void FixCrush::end_of_step()
{
  crush_check();
}

void FixCrush::crush_check()
{
  Pair *pair = force->pair;
  NeighList *list = pair->list;
  if (!list) error->all(FLERR, "Fix crush: the pair style has no neighbour list");
  const bool chris = criterion == CHRISTENSEN;

  const int nlocal = atom->nlocal;
  const int nall = nlocal + atom->nghost;
  if (nall > nmax_comm) {
    nmax_comm = atom->nmax > nall ? atom->nmax : nall;
    memory->destroy(fmax);
    memory->destroy(dmax);
    memory->destroy(gstress);
    memory->create(fmax, nmax_comm, "crush:fmax");
    memory->create(dmax, nmax_comm, "crush:dmax");
    if (chris) memory->create(gstress, 6 * nmax_comm, "crush:gstress");
  }
  for (int i = 0; i < nall; i++) fmax[i] = dmax[i] = 0.0;
  if (chris)
    for (int q = 0; q < 6 * nall; q++) gstress[q] = 0.0;

  double **x = atom->x;
  double *radius = atom->radius;
  double *rmass = atom->rmass;
  int *type = atom->type;
  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    const int *jlist = list->firstneigh[i];
    const int jnum = list->numneigh[i];
    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      const double dx = x[i][0] - x[j][0], dy = x[i][1] - x[j][1], dz = x[i][2] - x[j][2];
      const double rsq = dx * dx + dy * dy + dz * dz;
      const double radsum = radius[i] + radius[j];
      if (rsq >= radsum * radsum) continue;
      double fforce = 0.0;
      pair->single(i, j, type[i], type[j], rsq, 1.0, 1.0, fforce);
      const double r = sqrt(rsq);
      const double fn = fforce * r;
      const double delta = radsum - r;
      fmax[i] = std::max(fmax[i], fn);
      fmax[j] = std::max(fmax[j], fn);
      dmax[i] = std::max(dmax[i], delta);
      dmax[j] = std::max(dmax[j], delta);
      if (chris) {
        // the force on i, F_n n + F_t (n from j to i; F_t the pair's stored tangential
        // force of the pair (i, j): single()'s svector 3-5), on j its opposite; the
        // branch vectors from each centre to the contact point are -(r_i - delta/2) n and
        // +(r_j - delta/2) n.  sum f_a l_b, symmetrised, compression positive:
        // -(sum f l) for i, +(r_j - delta/2)(f n) for j with f the force on i
        const double n[3] = {dx / r, dy / r, dz / r};
        const double *ft = pair->svector + 3;
        const double f[3] = {fn * n[0] + ft[0], fn * n[1] + ft[1], fn * n[2] + ft[2]};
        const double li = radius[i] - 0.5 * delta, lj = radius[j] - 0.5 * delta;
        static const int ab[6][2] = {{0, 0}, {1, 1}, {2, 2}, {0, 1}, {0, 2}, {1, 2}};
        for (int q = 0; q < 6; q++) {
          const int a = ab[q][0], b = ab[q][1];
          const double fl = 0.5 * (f[a] * n[b] + f[b] * n[a]);
          gstress[6 * i + q] += li * fl;
          gstress[6 * j + q] += lj * fl;
        }
      }
    }
  }
  comm->reverse_comm(this);

  double lost = 0.0, nev = 0.0, ncap = 0.0, vmax = 0.0;
  std::vector<double> happened;    // per event: step eps_a tag d_old d_new value volume
  const double eps_a = triax ? triax->compute_vector(8) : std::nan("");
  const double rcut = rlim * (1.0 + 1.0e-12);
  for (int i = 0; i < nlocal; i++) {
    strength[i][2] = 0.0;
    if (!(atom->mask[i] & groupbit) || radius[i] <= rcut || fmax[i] <= 0.0) continue;
    if (strength[i][0] < 0.0) assign_strength(i);
    const double value = criterion_value(i);
    strength[i][2] = value;
    vmax = std::max(vmax, value);
    if (value < 1.0) continue;
    const double d = 2.0 * radius[i];
    const double f_old = strength[i][0] * d * d;    // its crushing force
    const double r = radius[i];
    double rnew = r - (1.0 + eps) * dmax[i];
    if (rnew < rlim) rnew = rlim;
    const double s = rnew / r;
    const double dv = FOUR_THIRDS_PI * (r * r * r - rnew * rnew * rnew);
    lost += dv;
    radius[i] = rnew;
    rmass[i] *= s * s * s;
    // a new strength whose crushing force exceeds the old one (crush_law.h)
    if (TriaxCrush::force_capped(law, 2.0 * rnew, f_old)) ncap += 1.0;
    assign_strength(i, f_old);
    nev += 1.0;
    if (!events_path.empty())
      happened.insert(happened.end(), {(double) update->ntimestep, eps_a,
                                       (double) atom->tag[i], d, 2.0 * rnew, value, dv});
  }
  double loc[3] = {lost, nev, ncap}, tot[3];
  MPI_Allreduce(loc, tot, 3, MPI_DOUBLE, MPI_SUM, world);
  MPI_Allreduce(&vmax, &value_max, 1, MPI_DOUBLE, MPI_MAX, world);
  pool += tot[0];
  events += tot[1];
  capped += tot[2];
  last_events = tot[1];
  checks += 1.0;
  if (tot[1] > 0.0) {
    if (!events_path.empty()) write_events(happened);
    comm->forward_comm(this);    // ghosts get the new radii and masses now
    notify_volume_change();
  }
}

/* the criterion's value for local atom i (>= 1: it fails): F_max / F_f, or Christensen's
   failure function of its average stress (crush_law.h) */

double FixCrush::criterion_value(int i) const
{
  const double d = 2.0 * atom->radius[i];
  const double f_f = strength[i][0] * d * d;
  if (criterion == MAX_FORCE) return fmax[i] / f_f;
  const double vp = FOUR_THIRDS_PI * pow(atom->radius[i], 3);
  double sig[6];
  for (int q = 0; q < 6; q++) sig[q] = gstress[6 * i + q] / vp;
  const double c = TriaxCrush::compressive_strength(f_f, d, young, poisson, alpha);
  return TriaxCrush::christensen_value(sig, c, chi);
}

/* rank 0 appends every rank's events of this check to the events file */

void FixCrush::write_events(const std::vector<double> &local)
{
  const int nprocs = comm->nprocs;
  const int n = (int) local.size();
  std::vector<int> counts(nprocs), displs(nprocs);
  MPI_Gather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, world);
  int total = 0;
  if (comm->me == 0)
    for (int p = 0; p < nprocs; p++) {
      displs[p] = total;
      total += counts[p];
    }
  std::vector<double> all(comm->me == 0 ? std::max(total, 1) : 1);
  MPI_Gatherv(local.data(), n, MPI_DOUBLE, all.data(), counts.data(), displs.data(), MPI_DOUBLE,
              0, world);
  if (comm->me != 0) return;
  FILE *fp = fopen(events_path.c_str(), "a");
  if (!fp) error->one(FLERR, "Fix crush: cannot append to the events file {}", events_path);
  for (int k = 0; k + 6 < total; k += 7)
    fmt::print(fp, "{:.0f} {:.10g} {:.0f} {:.10g} {:.10g} {:.6g} {:.10g}\n", all[k], all[k + 1],
               all[k + 2], all[k + 3], all[k + 4], all[k + 5], all[k + 6]);
  fclose(fp);
}

void FixCrush::notify_volume_change()
{
  for (auto &f : modify->get_fix_by_style("^triax$")) {
    auto *t = dynamic_cast<FixTriax *>(f);
    if (t) t->solid_volume_changed();
  }
}

double FixCrush::solid_volume()
{
  double loc = 0.0, tot = 0.0;
  for (int i = 0; i < atom->nlocal; i++) loc += pow(atom->radius[i], 3);
  MPI_Allreduce(&loc, &tot, 1, MPI_DOUBLE, MPI_SUM, world);
  return FOUR_THIRDS_PI * tot;
}

double FixCrush::compute_vector(int n)
{
  switch (n) {
    case 0: return (double) atom->natoms;
    case 1: return events;
    case 2: return inserted;
    case 3: return pool;
    case 4: return solid_volume();
    case 5: return solid_volume() + pool;
    case 6: {
      const double vs = solid_volume();
      return (domain->xprd * domain->yprd * domain->zprd - vs) / vs;
    }
    case 7: {
      double loc = 0.0, tot = 0.0;
      const double rcut = rlim * (1.0 + 1.0e-12);
      for (int i = 0; i < atom->nlocal; i++)
        if (atom->radius[i] <= rcut) loc += 1.0;
      MPI_Allreduce(&loc, &tot, 1, MPI_DOUBLE, MPI_SUM, world);
      return tot;
    }
    case 8: return last_events;
    case 9: return checks;
    case 10: return capped;
    case 11: return value_max;
    default: return 0.0;
  }
}

/* ---- per-atom storage ---- */

void FixCrush::grow_arrays(int nmax)
{
  memory->grow(strength, nmax, NCOL, "crush:strength");
  array_atom = strength;
}

void FixCrush::copy_arrays(int i, int j, int)
{
  for (int c = 0; c < NCOL; c++) strength[j][c] = strength[i][c];
}

void FixCrush::set_arrays(int i)
{
  strength[i][0] = -1.0;    // drawn when first needed
  strength[i][1] = 0.0;
  strength[i][2] = 0.0;
}

int FixCrush::pack_exchange(int i, double *buf)
{
  for (int c = 0; c < NCOL; c++) buf[c] = strength[i][c];
  return NCOL;
}

int FixCrush::unpack_exchange(int nlocal, double *buf)
{
  for (int c = 0; c < NCOL; c++) strength[nlocal][c] = buf[c];
  return NCOL;
}

int FixCrush::pack_restart(int i, double *buf)
{
  buf[0] = 3;
  buf[1] = strength[i][0];
  buf[2] = strength[i][1];
  return 3;
}

void FixCrush::unpack_restart(int nlocal, int nth)
{
  double **extra = atom->extra;
  int m = 0;
  for (int i = 0; i < nth; i++) m += static_cast<int>(extra[nlocal][m]);
  m++;
  strength[nlocal][0] = extra[nlocal][m++];
  strength[nlocal][1] = extra[nlocal][m++];
  strength[nlocal][2] = 0.0;
}

int FixCrush::size_restart(int)
{
  return 3;
}

int FixCrush::maxsize_restart()
{
  return 3;
}

void FixCrush::write_restart(FILE *fp)
{
  double list[NGLOBAL] = {pool, events, inserted, checks, insert_calls, density,
                          (double) (seed >> 32), (double) (seed & 0xffffffffULL), capped};
  if (comm->me == 0) {
    int size = NGLOBAL * sizeof(double);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(list, sizeof(double), NGLOBAL, fp);
  }
}

void FixCrush::restart(char *buf)
{
  auto *list = (double *) buf;
  pool = list[0];
  events = list[1];
  inserted = list[2];
  checks = list[3];
  insert_calls = list[4];
  density = list[5];
  capped = list[8];
  const uint64_t s = ((uint64_t) list[6] << 32) | (uint64_t) list[7];
  if (s != seed && comm->me == 0)
    error->warning(FLERR, "Fix crush: seed {} differs from the restart's {}; the stored "
                   "strengths are kept, new draws use {}", seed, s, seed);
}

/* ---- communication ---- */

int FixCrush::pack_forward_comm(int n, int *list, double *buf, int, int *)
{
  int m = 0;
  for (int k = 0; k < n; k++) {
    buf[m++] = atom->radius[list[k]];
    buf[m++] = atom->rmass[list[k]];
  }
  return m;
}

void FixCrush::unpack_forward_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++) {
    atom->radius[i] = buf[m++];
    atom->rmass[i] = buf[m++];
  }
}

int FixCrush::pack_reverse_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++) {
    buf[m++] = fmax[i];
    buf[m++] = dmax[i];
    if (criterion == CHRISTENSEN)
      for (int q = 0; q < 6; q++) buf[m++] = gstress[6 * i + q];
  }
  return m;
}

void FixCrush::unpack_reverse_comm(int n, int *list, double *buf)
{
  int m = 0;
  for (int k = 0; k < n; k++) {
    const int j = list[k];
    fmax[j] = std::max(fmax[j], buf[m++]);
    dmax[j] = std::max(dmax[j], buf[m++]);
    if (criterion == CHRISTENSEN)
      for (int q = 0; q < 6; q++) gstress[6 * j + q] += buf[m++];
  }
}

double FixCrush::memory_usage()
{
  return (double) atom->nmax * NCOL * sizeof(double) +
      (double) nmax_comm * (criterion == CHRISTENSEN ? 8 : 2) * sizeof(double);
}

/* ----------------------------------------------------------------------
   crush/insert fixID [maxtry N]
------------------------------------------------------------------------- */

void CrushInsert::command(int narg, char **arg)
{
  if (narg < 1) error->all(FLERR, "crush/insert: usage: crush/insert fixID [maxtry N]");
  if (!domain->box_exist) error->all(FLERR, "crush/insert: no simulation box yet");
  auto *fix = dynamic_cast<FixCrush *>(modify->get_fix_by_id(arg[0]));
  if (!fix) error->all(FLERR, "crush/insert: '{}' is not the ID of a fix crush", arg[0]);
  long maxtry = 10000;
  for (int iarg = 1; iarg < narg; iarg += 2) {
    if (strcmp(arg[iarg], "maxtry") == 0 && iarg + 1 < narg) {
      maxtry = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      if (maxtry < 1) error->all(FLERR, "crush/insert: maxtry must be >= 1, got {}", arg[iarg + 1]);
    } else
      error->all(FLERR, "crush/insert: unknown argument '{}' (valid: maxtry N)", arg[iarg]);
  }

  const double rlim = fix->rlim;
  const double vlim = FOUR_THIRDS_PI * rlim * rlim * rlim;
  const auto nwant = (long) floor(fix->pool / vlim);
  fix->insert_calls += 1.0;
  if (nwant <= 0) return;

  // every rank gathers every particle (positions, radii)
  const int nlocal = atom->nlocal;
  int nprocs = comm->nprocs;
  std::vector<int> counts(nprocs), displs(nprocs);
  MPI_Allgather(&nlocal, 1, MPI_INT, counts.data(), 1, MPI_INT, world);
  long ntot = 0;
  for (int p = 0; p < nprocs; p++) {
    displs[p] = (int) ntot;
    ntot += counts[p];
  }
  std::vector<double> locx(4 * (size_t) nlocal);
  tagint maxtag_loc = 0;
  for (int i = 0; i < nlocal; i++) {
    for (int c = 0; c < 3; c++) locx[4 * i + c] = atom->x[i][c];
    locx[4 * i + 3] = atom->radius[i];
    maxtag_loc = std::max(maxtag_loc, atom->tag[i]);
  }
  tagint maxtag = 0;
  MPI_Allreduce(&maxtag_loc, &maxtag, 1, MPI_LMP_TAGINT, MPI_MAX, world);
  std::vector<int> c4(nprocs), d4(nprocs);
  for (int p = 0; p < nprocs; p++) {
    c4[p] = 4 * counts[p];
    d4[p] = 4 * displs[p];
  }
  std::vector<double> all(4 * (size_t) ntot + 4 * (size_t) nwant);
  MPI_Allgatherv(locx.data(), 4 * nlocal, MPI_DOUBLE, all.data(), c4.data(), d4.data(),
                 MPI_DOUBLE, world);

  // cell list over the periodic box, cells at least rmax + rlim wide
  const double lo[3] = {domain->boxlo[0], domain->boxlo[1], domain->boxlo[2]};
  const double len[3] = {domain->xprd, domain->yprd, domain->zprd};
  double rmax = rlim;
  for (long k = 0; k < ntot; k++) rmax = std::max(rmax, all[4 * k + 3]);
  const double h = rmax + rlim;
  int nc[3];
  bool brute = false;
  for (int c = 0; c < 3; c++) {
    nc[c] = (int) floor(len[c] / h);
    if (nc[c] < 3) brute = true;
  }
  if (brute) nc[0] = nc[1] = nc[2] = 1;
  const long ncell = (long) nc[0] * nc[1] * nc[2];
  std::vector<long> head(ncell, -1), next;
  next.reserve(ntot + nwant);
  long nbin = 0;
  auto cell_of = [&](const double *p, int *ic) {
    for (int c = 0; c < 3; c++) {
      double s = (p[c] - lo[c]) / len[c];
      s -= floor(s);
      ic[c] = std::min(nc[c] - 1, (int) (s * nc[c]));
    }
  };
  auto bin = [&](long k) {
    int ic[3];
    cell_of(&all[4 * k], ic);
    const long cidx = ((long) ic[2] * nc[1] + ic[1]) * nc[0] + ic[0];
    next.push_back(head[cidx]);
    head[cidx] = k;
    nbin++;
  };
  for (long k = 0; k < ntot; k++) bin(k);

  auto free_at = [&](const double *p) {
    int ic[3];
    cell_of(p, ic);
    const int span = brute ? 0 : 1;
    for (int oz = -span; oz <= span; oz++)
      for (int oy = -span; oy <= span; oy++)
        for (int ox = -span; ox <= span; ox++) {
          const int cx = (ic[0] + ox + nc[0]) % nc[0];
          const int cy = (ic[1] + oy + nc[1]) % nc[1];
          const int cz = (ic[2] + oz + nc[2]) % nc[2];
          for (long k = head[((long) cz * nc[1] + cy) * nc[0] + cx]; k >= 0; k = next[k]) {
            double dsq = 0.0;
            for (int c = 0; c < 3; c++) {
              double d = p[c] - all[4 * k + c];
              d -= len[c] * std::round(d / len[c]);
              dsq += d * d;
            }
            const double rs = all[4 * k + 3] + rlim;
            if (dsq < rs * rs) return false;
          }
        }
    return true;
  };

  // rejection sampling, identical on every rank (counter-based random numbers)
  const auto call = (uint64_t) fix->insert_calls;
  std::vector<double> newx;
  uint64_t attempt = 0;
  long nmade = 0;
  for (long f = 0; f < nwant; f++) {
    bool placed = false;
    for (long t = 0; t < maxtry; t++, attempt++) {
      double p[3];
      for (int c = 0; c < 3; c++) {
        const double u = TriaxCrush::uniform(fix->seed, TriaxCrush::INSERT, call, 3 * attempt + c);
        p[c] = lo[c] + u * len[c];
        if (p[c] >= lo[c] + len[c]) p[c] = lo[c];
      }
      if (!free_at(p)) continue;
      const long k = ntot + nmade;
      for (int c = 0; c < 3; c++) all[4 * k + c] = p[c];
      all[4 * k + 3] = rlim;
      bin(k);
      for (int c = 0; c < 3; c++) newx.push_back(p[c]);
      nmade++;
      placed = true;
      attempt++;
      break;
    }
    if (!placed) {
      if (comm->me == 0)
        error->warning(FLERR, "crush/insert: no free point for a fine after {} tries; {} of {} "
                       "fines inserted, the rest stays in the pool", maxtry, nmade, nwant);
      break;
    }
  }
  if (nmade == 0) return;

  std::vector<tagint> ids(nmade);
  std::vector<int> types(nmade, (int) fix->fine_type);
  for (long k = 0; k < nmade; k++) ids[k] = maxtag + 1 + (tagint) k;
  const bigint natoms_before = atom->natoms;
  lammps_create_atoms((void *) lmp, (int) nmade, ids.data(), types.data(), newx.data(), nullptr,
                      nullptr, 0);
  if (atom->natoms != natoms_before + nmade)
    error->all(FLERR, "crush/insert: {} fines were to be created but the atom count went from "
               "{} to {}", nmade, natoms_before, atom->natoms);

  for (int i = 0; i < atom->nlocal; i++) {
    if (atom->tag[i] <= maxtag) continue;
    atom->radius[i] = rlim;
    atom->rmass[i] = fix->density * vlim;
    for (int c = 0; c < 3; c++) atom->v[i][c] = atom->omega[i][c] = 0.0;
    fix->set_arrays(i);
    fix->assign_strength(i);
  }
  fix->pool -= (double) nmade * vlim;
  fix->inserted += (double) nmade;
  fix->notify_volume_change();
}
