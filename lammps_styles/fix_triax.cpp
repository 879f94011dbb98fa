/* fix triax: servo-controlled periodic triaxial cell.  See fix_triax.h. */

#include "fix_triax.h"

#include "atom.h"
#include "comm.h"
#include "compute.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "output.h"
#include "pair.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "update.h"
#include "step_law.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;

static constexpr double PI = 3.14159265358979323846;
static constexpr int NVECTOR = 41;
static constexpr int NRESTART = 36;
// the creep rate before its window is full: larger than any rate, and a number an input
// script's if can compare
static constexpr double NOT_YET = 1.0e300;
static const char *path_names[] = {"iso", "drained", "cv", "constp", "bm"};

// solve the 2x2 system a x = b; false if singular
static bool solve2(const double a[2][2], const double b[2], double x[2])
{
  double det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
  if (det == 0.0 || !std::isfinite(det)) return false;
  x[0] = (b[0] * a[1][1] - a[0][1] * b[1]) / det;
  x[1] = (a[0][0] * b[1] - a[1][0] * b[0]) / det;
  return true;
}

// solve the 3x3 system a x = b by Cramer's rule; false if singular
static bool solve3(const double a[3][3], const double b[3], double x[3])
{
  auto det3 = [](const double m[3][3]) {
    return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
        m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
        m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
  };
  double det = det3(a);
  if (det == 0.0 || !std::isfinite(det)) return false;
  for (int c = 0; c < 3; c++) {
    double m[3][3];
    for (int r = 0; r < 3; r++)
      for (int k = 0; k < 3; k++) m[r][k] = (k == c) ? b[r] : a[r][k];
    x[c] = det3(m) / det;
  }
  return true;
}

static double clip(double v, double cap)
{
  if (v > cap) return cap;
  if (v < -cap) return -cap;
  return v;
}

/* ---------------------------------------------------------------------- */

FixTriax::FixTriax(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), id_press(nullptr), pressure(nullptr), list(nullptr), ours(nullptr),
    kpart(nullptr), kpart_max(0)
{
  comm_reverse = 6;    // the stiffness sums of ghost atoms, to their owners
  if (narg < 5) utils::missing_cmd_args(FLERR, "fix triax", error);
  if (igroup != 0) error->all(FLERR, "Fix triax must be applied to group all");

  path = -1;
  target = -1.0;
  erate = -1.0;
  alpha = 0.2;
  maxrate = -1.0;
  gmod = -1.0;
  poisson = 0.0;
  stiff_every = 20;
  creep_window = 0;
  overlap_limit = 1.0;
  ke_limit = 1.0;
  servo_limit = 0.5;
  servo_patience = 5000;
  inertial = -1.0;
  i_d50 = i_rho = rate_min = rate_max = rate_change = 0.0;
  dt_safety = -1.0;
  dt_max = dt_growth = 0.0;
  dt_now = 0.0;
  step_min = NAN;
  // the BM constants have no defaults here: the workflow passes every one (its
  // config schema holds the paper's values)
  bm = TriaxBM::Params{0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0};
  bm_air_on = 0;
  int bm_given = 0;    // bit k: keyword k of bm_keywords given
  static const char *bm_keywords[] = {"kw", "sr", "patm", "pmin", "dilatancy", "decay", "ctf",
                                      "air", "final"};
  const int n_bm_keywords = 9;

  q_cyc = -1.0;
  wave = TRIANGLE;
  period = -1.0;
  da_limit = 0.05;
  ru_limit = 0.95;
  int wave_given = 0, liq_given = 0;

  int iarg = 3;
  while (iarg < narg) {
    std::string key = arg[iarg];
    auto need = [&](int n) {
      if (iarg + n >= narg) utils::missing_cmd_args(FLERR, "fix triax " + key, error);
    };
    if (key == "path") {
      need(1);
      std::string p = arg[iarg + 1];
      if (p == "iso") path = ISO;
      else if (p == "drained") path = DRAINED;
      else if (p == "cv") path = CV;
      else if (p == "constp") path = CONSTP;
      else if (p == "bm") path = BM;
      else
        error->all(FLERR,
                   "Fix triax path '{}' is unknown: valid paths are iso, drained, cv, constp, bm", p);
      iarg += 2;
    } else if (key == "target") {
      need(1);
      target = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (!(target > 0.0)) error->all(FLERR, "Fix triax target must be > 0 Pa, got {}", target);
      iarg += 2;
    } else if (key == "erate") {
      need(1);
      erate = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (!(erate > 0.0))
        error->all(FLERR, "Fix triax erate (axial compressive strain rate) must be > 0, got {}",
                   erate);
      iarg += 2;
    } else if (key == "alpha") {
      need(1);
      alpha = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (!(alpha > 0.0 && alpha <= 1.0))
        error->all(FLERR, "Fix triax alpha (servo gain) must be in (0, 1], got {}", alpha);
      iarg += 2;
    } else if (key == "maxrate") {
      need(1);
      maxrate = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (!(maxrate > 0.0))
        error->all(FLERR, "Fix triax maxrate (servo strain-rate cap) must be > 0, got {}", maxrate);
      iarg += 2;
    } else if (key == "inertial") {
      need(6);
      inertial = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      i_d50 = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
      i_rho = utils::numeric(FLERR, arg[iarg + 3], false, lmp);
      rate_min = utils::numeric(FLERR, arg[iarg + 4], false, lmp);
      rate_max = utils::numeric(FLERR, arg[iarg + 5], false, lmp);
      rate_change = utils::numeric(FLERR, arg[iarg + 6], false, lmp);
      if (!(inertial > 0.0 && inertial < 1.0))
        error->all(FLERR, "Fix triax inertial I (the inertial number to hold) must be in (0, 1), "
                   "got {}", inertial);
      if (!(i_d50 > 0.0 && i_rho > 0.0))
        error->all(FLERR, "Fix triax inertial d50 and density must be > 0, got {} m and {} kg/m3",
                   i_d50, i_rho);
      if (!(rate_min > 0.0 && rate_max >= rate_min))
        error->all(FLERR, "Fix triax inertial rate_min and rate_max must satisfy 0 < rate_min <= "
                   "rate_max, got {} and {} 1/s", rate_min, rate_max);
      if (!(rate_change > 0.0 && rate_change < 1.0))
        error->all(FLERR, "Fix triax inertial change (largest relative change of the rate per "
                   "update) must be in (0, 1), got {}", rate_change);
      iarg += 7;
    } else if (key == "dt_stiffness") {
      need(3);
      dt_safety = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      dt_max = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
      dt_growth = utils::numeric(FLERR, arg[iarg + 3], false, lmp);
      if (!(dt_safety > 0.0 && dt_safety <= 4.0))
        error->all(FLERR, "Fix triax dt_stiffness safety must be in (0, 4] (2 is the stability "
                   "limit of one mass on one spring), got {}", dt_safety);
      if (!(dt_max > 0.0)) error->all(FLERR, "Fix triax dt_stiffness dt_max must be > 0 s, got {}", dt_max);
      if (!(dt_growth > 0.0 && dt_growth < 1.0))
        error->all(FLERR, "Fix triax dt_stiffness growth (largest relative rise of the step per "
                   "update) must be in (0, 1), got {}", dt_growth);
      iarg += 4;
    } else if (key == "stiffness") {
      need(2);
      gmod = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      poisson = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
      if (!(gmod > 0.0)) error->all(FLERR, "Fix triax stiffness G must be > 0 Pa, got {}", gmod);
      if (!(poisson > -1.0 && poisson < 0.5))
        error->all(FLERR, "Fix triax stiffness nu must be in (-1, 0.5), got {}", poisson);
      iarg += 3;
    } else if (key == "overlap_limit") {
      need(1);
      overlap_limit = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (!(overlap_limit >= 0.0))
        error->all(FLERR, "Fix triax overlap_limit must be >= 0 (0 = off), got {}", overlap_limit);
      iarg += 2;
    } else if (key == "ke_limit") {
      need(1);
      ke_limit = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (!(ke_limit >= 0.0))
        error->all(FLERR, "Fix triax ke_limit must be >= 0 (0 = off), got {}", ke_limit);
      iarg += 2;
    } else if (key == "servo_limit") {
      need(2);
      servo_limit = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      servo_patience = utils::bnumeric(FLERR, arg[iarg + 2], false, lmp);
      if (!(servo_limit >= 0.0))
        error->all(FLERR, "Fix triax servo_limit error must be >= 0 (0 = off), got {}", servo_limit);
      if (servo_patience < 1)
        error->all(FLERR, "Fix triax servo_limit steps must be >= 1, got {}", servo_patience);
      iarg += 3;
    } else if (key == "creep_window") {
      need(1);
      creep_window = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      if (creep_window < 0)
        error->all(FLERR, "Fix triax creep_window must be >= 0 steps (0 = off), got {}",
                   creep_window);
      iarg += 2;
    } else if (key == "cyclic") {
      need(1);
      q_cyc = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (!(q_cyc > 0.0 && std::isfinite(q_cyc)))
        error->all(FLERR, "Fix triax cyclic (the deviator amplitude q_cyc = 2 CSR sigma'_0) must "
                   "be > 0 Pa, got {}", q_cyc);
      iarg += 2;
    } else if (key == "waveform") {
      need(1);
      std::string w = arg[iarg + 1];
      wave_given = 1;
      if (w == "triangle") {
        wave = TRIANGLE;
        iarg += 2;
      } else if (w == "sine") {
        need(2);
        wave = SINE;
        period = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
        if (!(period > 0.0 && std::isfinite(period)))
          error->all(FLERR, "Fix triax waveform sine needs its period > 0 s, got {}", period);
        iarg += 3;
      } else {
        error->all(FLERR, "Fix triax waveform '{}' is unknown: valid are triangle, sine <period>", w);
      }
    } else if (key == "liquefaction") {
      need(2);
      da_limit = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      ru_limit = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
      liq_given = 1;
      if (!(da_limit > 0.0 && std::isfinite(da_limit)))
        error->all(FLERR, "Fix triax liquefaction DA (double-amplitude axial strain) must be > 0, "
                   "got {}", da_limit);
      if (!(ru_limit > 0.0 && ru_limit <= 1.0))
        error->all(FLERR, "Fix triax liquefaction RU (pore-pressure ratio 1 - p'/p'_0) must be in "
                   "(0, 1], got {}", ru_limit);
      iarg += 3;
    } else if (key == "every") {
      need(1);
      stiff_every = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      if (stiff_every < 1) error->all(FLERR, "Fix triax every must be >= 1, got {}", stiff_every);
      iarg += 2;
    } else if (key == "air") {
      need(1);
      std::string v = arg[iarg + 1];
      if (v != "on" && v != "off")
        error->all(FLERR, "Fix triax air (the air-volume criterion) must be on or off, got {}", v);
      bm_air_on = (v == "on") ? 1 : 0;
      bm_given |= 1 << 7;
      iarg += 2;
    } else if (key == "kw" || key == "sr" || key == "patm" || key == "pmin" ||
               key == "dilatancy" || key == "decay" || key == "ctf" || key == "final") {
      need(1);
      // (dilatancy inf: no bound per unit axial strain)
      double v = (key == "dilatancy" && strcmp(arg[iarg + 1], "inf") == 0)
          ? INFINITY : utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      for (int k = 0; k < n_bm_keywords; k++)
        if (key == bm_keywords[k]) bm_given |= 1 << k;
      if (key == "kw") {
        if (!(v > 0.0)) error->all(FLERR, "Fix triax kw (bulk modulus of water) must be > 0 Pa, got {}", v);
        bm.kw = v;
      } else if (key == "sr") {
        if (!(v > 0.0 && v <= 1.0))
          error->all(FLERR, "Fix triax sr (degree of saturation) must be in (0, 1], got {}", v);
        bm.sr = v;
      } else if (key == "patm") {
        if (!(v > 0.0)) error->all(FLERR, "Fix triax patm (atmospheric pressure) must be > 0 Pa, got {}", v);
        bm.patm = v;
      } else if (key == "pmin") {
        if (!(v > 0.0 && v <= 1.0))
          error->all(FLERR, "Fix triax pmin (lower bound of P_a / P_atm) must be in (0, 1], got {}", v);
        bm.pmin_factor = v;
      } else if (key == "dilatancy") {
        if (!(v >= 0.0))
          error->all(FLERR, "Fix triax dilatancy (largest |d eps_v/d eps_a| per step) must be "
                     ">= 0 (inf: no bound), got {}", v);
        bm.dilatancy = v;
      } else if (key == "decay") {
        if (!(v > 0.0))
          error->all(FLERR, "Fix triax decay (axial strain of the stored excess's decay) must "
                     "be > 0, got {}", v);
        bm.decay_strain = v;
      } else if (key == "final") {
        if (!(v > 0.0))
          error->all(FLERR, "Fix triax final (the run's final axial strain) must be > 0, got {}", v);
        bm.final_strain = v;
      } else {
        if (!(v > 0.0 && v <= 1.0))
          error->all(FLERR, "Fix triax ctf (continuous-time factor) must be in (0, 1], got {}", v);
        bm.ctf = v;
      }
      iarg += 2;
    } else {
      error->all(FLERR,
                 "Fix triax keyword '{}' is unknown: valid keywords are path, target, erate, "
                 "alpha, maxrate, inertial, dt_stiffness, stiffness, every, creep_window, overlap_limit, ke_limit, servo_limit, cyclic, waveform, liquefaction, and for path bm: kw, sr, patm, pmin, dilatancy, "
                 "decay, ctf, air, final",
                 key);
    }
  }

  if (path < 0) error->all(FLERR, "Fix triax needs 'path iso|drained|cv|constp|bm'");
  if (maxrate < 0.0) error->all(FLERR, "Fix triax needs 'maxrate <1/s>'");
  if (gmod < 0.0) error->all(FLERR, "Fix triax needs 'stiffness <G> <nu>'");
  if ((path == ISO || path == DRAINED || path == CONSTP) && target < 0.0)
    error->all(FLERR, "Fix triax path {} needs 'target <Pa>'", path_names[path]);
  if (path != ISO && erate < 0.0 && inertial < 0.0)
    error->all(FLERR, "Fix triax path {} needs 'erate <1/s>' or 'inertial ...'", path_names[path]);
  if (erate > 0.0 && inertial > 0.0)
    error->all(FLERR, "Fix triax: give erate (a fixed rate) or inertial (a rate that holds an "
               "inertial number), not both");
  if (path == ISO && (erate > 0.0 || inertial > 0.0))
    error->all(FLERR, "Fix triax path iso servoes all three axes: erate and inertial are not allowed");
  if (inertial > 0.0) erate = -1.0;    // set at the first setup
  if ((path == CV || path == BM) && target > 0.0)
    error->all(FLERR, "Fix triax path {} sets the volume: target is not allowed", path_names[path]);
  if (bm_given && path != BM)
    error->all(FLERR, "Fix triax keywords kw, sr, patm, pmin, dilatancy, decay, ctf, air, final "
               "are for path bm only");
  if (q_cyc > 0.0 && path != CV && path != BM)
    error->all(FLERR, "Fix triax cyclic is for the undrained paths cv and bm, not {}",
               path_names[path]);
  if ((wave_given || liq_given) && q_cyc < 0.0)
    error->all(FLERR, "Fix triax waveform and liquefaction need 'cyclic <q_cyc>'");
  if (q_cyc > 0.0 && (bm_given & (1 << 8)))
    error->all(FLERR, "Fix triax path bm with cyclic takes no 'final': its air criterion bounds "
               "|eps_v| itself");
  if (q_cyc > 0.0) bm_given |= 1 << 8;    // (cyclic_step of bm_law.h reads no final strain)
  if (path == BM)
    for (int k = 0; k < n_bm_keywords; k++)
      if (!(bm_given & (1 << k)))
        error->all(FLERR, "Fix triax path bm needs '{} <value>' (every one of kw, sr, patm, pmin, "
                   "dilatancy, decay, ctf, air, final)", bm_keywords[k]);

  estar = gmod / (1.0 - poisson);

  vector_flag = 1;
  size_vector = NVECTOR;
  global_freq = 1;
  extvector = 0;
  restart_global = 1;
  nevery = 1;
  box_change = BOX_CHANGE_SIZE;

  ref_set = 0;
  creep_n = creep_next = 0;
  len0[0] = len0[1] = len0[2] = 0.0;
  vol0 = sig3_0 = vol_cv = 0.0;
  for (double &s : sigma) s = 0.0;
  for (auto &row : stiff)
    for (double &c : row) c = 0.0;
  stiff_step = -1;
  rate[0] = rate[1] = rate[2] = 0.0;
  servo_err = 0.0;
  servo_bad_steps = 0;
  vol_target = 0.0;
  bms = TriaxBM::State{0.0, bm.patm, TriaxBM::fluid_bulk_modulus(bm.patm, bm.sr, bm.kw), 0.0, 0,
                       0, bm.dilatancy};
  bm_n0 = 0.0;
  bm_steps = bm_capped_steps = bm_air_steps = 0;
  sig3_prev = 0.0;
  vsolid = 0.0;
  vsolid_step = -1;
  cyc_time = cyc_n = 0.0;
  cyc_leg = 0;
  leg_min[0] = leg_min[1] = leg_max[0] = leg_max[1] = 0.0;
  p_start = 0.0;
  n_liq_da = n_liq_ru = -1.0;

  id_press = utils::strdup(std::string(id) + "_press");
  pressure = modify->add_compute(fmt::format("{} all pressure NULL virial", id_press));
}

FixTriax::~FixTriax()
{
  if (modify->get_compute_by_id(id_press)) modify->delete_compute(id_press);
  delete[] id_press;
  memory->destroy(kpart);
}

int FixTriax::setmask()
{
  return END_OF_STEP;
}

void FixTriax::init()
{
  if (domain->triclinic) error->all(FLERR, "Fix triax needs an orthogonal box");
  if (!domain->xperiodic || !domain->yperiodic || !domain->zperiodic)
    error->all(FLERR, "Fix triax needs a box periodic in x, y and z");
  if (!atom->radius_flag) error->all(FLERR, "Fix triax needs atom style sphere (per-atom radius)");
  if (strcmp(update->unit_style, "si") != 0)
    error->all(FLERR, "Fix triax needs units si (stresses in Pa), not {}", update->unit_style);
  pressure = modify->get_compute_by_id(id_press);
  if (!pressure) error->all(FLERR, "Fix triax lost its pressure compute {}", id_press);
  for (const auto &ifix : modify->get_fix_list())
    if (ifix != this && ifix->box_change)
      error->all(FLERR, "Fix triax cannot be used with fix {} ({}), which also changes the box",
                 ifix->id, ifix->style);
  // the contact law whose tangents give the particle steps: the pair style's, else Hertz
  // with this fix's G and nu.  With pair triax/contact the stiffness pass walks the pair
  // style's half list (current at every step: newton on, and no list of its own to
  // build); with another pair style it builds an occasional full list
  Pair *pair = force->pair_match("triax/contact", 1);
  ours = pair;
  if (!pair)
    neighbor->add_request(this, NeighConst::REQ_FULL | NeighConst::REQ_SIZE |
                          NeighConst::REQ_OCCASIONAL);
  if (pair) {
    int dim;
    auto value = [&](const char *name) { return *(double *) pair->extract(name, dim); };
    const double sq = value("Sq");
    law = TriaxLaw::make_material(value("G"), value("nu"), value("mu"), sq,
                                  sq > 0.0 && value("sigma_star") != sq);
  } else {
    if (dt_safety > 0.0)
      error->all(FLERR, "Fix triax dt_stiffness needs pair style triax/contact (its contact "
                 "law's stiffness)");
    law = TriaxLaw::make_material(gmod, poisson, 0.0, 0.0, 1);
  }
}

void FixTriax::init_list(int, NeighList *ptr)
{
  list = ptr;
}

void FixTriax::setup(int)
{
  vsolid_step = -1;    // atoms may have been added or resized between runs
  measure_stress();
  estimate_stiffness();
  if (!ref_set) {
    for (int i = 0; i < 3; i++) len0[i] = domain->prd[i];
    vol0 = len0[0] * len0[1] * len0[2];
    vol_cv = vol0;
    sig3_0 = 0.5 * (sigma[0] + sigma[1]);
    sig3_prev = sig3_0;
    bm.p_max = sig3_0 + bm.patm;    // [choice] sigma_3 = sigma'_3,0 + P_atm
    bm_n0 = (vol0 - solid_volume()) / vol0;
    set_air();
    p_start = mean_stress();
    ref_set = 1;
  }
  if (dt_safety > 0.0 && dt_now <= 0.0) dt_now = update->dt;    // the step grows from the script's
  update_pace();
  pressure->addstep(update->ntimestep + 1);
}

/* the axial rate and the time step after a stiffness estimate (step_law.h) */

void FixTriax::update_pace()
{
  if (inertial > 0.0) {
    const double p = (sigma[0] + sigma[1] + sigma[2]) / 3.0;
    erate = TriaxStep::next_rate(erate, inertial, p, i_rho, i_d50, rate_min, rate_max,
                                 rate_change);
  }
  if (dt_safety > 0.0)
    set_timestep(TriaxStep::next_step(dt_now, step_min, dt_safety, dt_max, dt_growth));
}

/* a new time step for every style that depends on it (as fix dt/reset does) */

void FixTriax::set_timestep(double dt)
{
  dt_now = dt;
  if (dt == update->dt) return;
  update->update_time();
  update->dt = dt;
  update->dt_default = 0;
  if (force->pair) force->pair->reset_dt();
  for (auto &ifix : modify->get_fix_list()) ifix->reset_dt();
  output->reset_dt();
}

/* ----------------------------------------------------------------------
   the servo: measure, estimate stiffness now and then, move the box
------------------------------------------------------------------------- */

void FixTriax::end_of_step()
{
  measure_stress();
  if (q_cyc > 0.0) track_cycles();
  if (update->ntimestep - stiff_step >= stiff_every) {
    estimate_stiffness();
    update_pace();
  }
  if (creep_window > 0 && update->ntimestep % stiff_every == 0) sample_creep();
  double de[3];
  strain_increments(de);
  check_servo();
  apply_box_change(de);
  pressure->addstep(update->ntimestep + 1);
}

void FixTriax::measure_stress()
{
  pressure->compute_vector();
  for (int k = 0; k < 6; k++) sigma[k] = pressure->vector[k];
  for (int k = 0; k < 6; k++)
    if (!std::isfinite(sigma[k]))
      error->all(FLERR,
                 "Fix triax: the stress is not finite (NaN or inf) at step {}: the run is "
                 "unstable (time step too large for G, or particles lost their contacts' history)",
                 update->ntimestep);
}

/* a servo that cannot hold its target ends the run (not on the iso path,
   whose settling is judged by the input script's step budget) */

void FixTriax::check_servo()
{
  if (path == ISO || servo_limit <= 0.0) return;
  const double p = (sigma[0] + sigma[1] + sigma[2]) / 3.0;
  const bool meaningful = (path == DRAINED || path == CONSTP) || p > 0.01 * fabs(sig3_0);
  servo_bad_steps = (meaningful && servo_err > servo_limit) ? servo_bad_steps + 1 : 0;
  if (servo_bad_steps >= servo_patience)
    error->all(FLERR,
               "Fix triax: the servo cannot hold its target: relative error {:.3g} above {} for {} "
               "steps at step {} (raise maxrate or alpha, or lower erate)",
               servo_err, servo_limit, servo_patience, update->ntimestep);
}

/* affine normal-contact stiffness C_ab = (1/V) sum_c k_n |l|^2 n_a^2 n_b^2
   with the Hertz tangent k_n = 2 E* sqrt(R* delta): the immediate stress
   response to an affine strain increment, an upper bound of the relaxed one,
   so a gain alpha based on it never overshoots. */

void FixTriax::estimate_stiffness()
{
  double **v = atom->v;
  double *radius = atom->radius;
  double *rmass = atom->rmass;
  double local[8] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};    // xx yy zz xy xz yz ke sum d^3
  double ovl_local = 0.0;    // largest overlap / smaller radius
  double step_local = HUGE_VAL;    // smallest particle step
  contact_sums(local, ovl_local, step_local);
  for (int i = 0; i < atom->nlocal; i++) {
    local[6] += 0.5 * rmass[i] * (v[i][0] * v[i][0] + v[i][1] * v[i][1] + v[i][2] * v[i][2]);
    local[7] += 8.0 * radius[i] * radius[i] * radius[i];
  }
  double global[8], ovl_max;
  MPI_Allreduce(local, global, 8, MPI_DOUBLE, MPI_SUM, world);
  MPI_Allreduce(&ovl_local, &ovl_max, 1, MPI_DOUBLE, MPI_MAX, world);
  MPI_Allreduce(&step_local, &step_min, 1, MPI_DOUBLE, MPI_MIN, world);
  // the kinetic energy in units of p' sum(d^3): an unstable step raises it, a fine pinched
  // quasi-statically (or a stress too high for G) does not; p' no lower than at the start
  // of shearing, where a run has one (a liquefied sample at p' ~ 0 is not unstable)
  const double ke_ref = fmax(stress_scale(), p_start) * global[7];
  const double ke_rel = ke_ref > 0.0 ? global[6] / ke_ref : HUGE_VAL;
  if (overlap_limit > 0.0 && ovl_max > overlap_limit)
    error->all(FLERR,
               "Fix triax: an overlap of {:.1f}% of the smaller radius exceeds the limit of {:.0f}% "
               "at step {}, with the kinetic energy at {:.2g} p' sum(d^3): the run is unstable "
               "(time step too large), or, with a small kinetic energy, a fine is pinched or the "
               "stress too high for G",
               100.0 * ovl_max, 100.0 * overlap_limit, update->ntimestep, ke_rel);
  if (ke_limit > 0.0 && global[6] > ke_limit * ke_ref)
    error->all(FLERR,
               "Fix triax: the kinetic energy {:.4g} J exceeds ke_limit x p' x sum(d^3) = {:.4g} J "
               "at step {}: the run is unstable (time step too large, or a servo too fast)",
               global[6], ke_limit * ke_ref, update->ntimestep);
  double vol = domain->xprd * domain->yprd * domain->zprd;
  for (int k = 0; k < 6; k++) global[k] /= vol;
  stiff[0][0] = global[0];
  stiff[1][1] = global[1];
  stiff[2][2] = global[2];
  stiff[0][1] = stiff[1][0] = global[3];
  stiff[0][2] = stiff[2][0] = global[4];
  stiff[1][2] = stiff[2][1] = global[5];
  stiff_step = update->ntimestep;
}

/* ----------------------------------------------------------------------
   the contact sums of a stiffness estimate: the affine stiffness tensor (local[0..5],
   Hertz's k_n), the largest overlap and the smallest particle step (the law's tangents,
   step_law.h).  With pair triax/contact, over its half list: each contact once, its
   particle sums added to both atoms, a ghost's sent to its owner; else over a full
   occasional list, each contact seen from both atoms.
------------------------------------------------------------------------- */

void FixTriax::contact_sums(double *local, double &ovl_local, double &step_local)
{
  const int half = ours != nullptr;
  NeighList *const nl = half ? ours->list : list;
  if (!half) neighbor->build_one(list);
  if (!nl) error->all(FLERR, "Fix triax: no neighbour list for the stiffness estimate");
  const int nall = atom->nlocal + atom->nghost;
  if (nall == 0) return;
  const double *const x = atom->x[0];
  const double *const radius = atom->radius;
  const double *const rmass = atom->rmass;
  if (half) {
    if (atom->nmax > kpart_max) {
      kpart_max = atom->nmax;
      memory->destroy(kpart);
      memory->create(kpart, 6 * kpart_max, "triax:kpart");
    }
    for (int q = 0; q < 6 * nall; q++) kpart[q] = 0.0;
  }
  const double pairw = half ? 1.0 : 0.5;    // a full list has every contact twice

  for (int ii = 0; ii < nl->inum; ii++) {
    const int i = nl->ilist[ii];
    const int *jlist = nl->firstneigh[i];
    const int jnum = nl->numneigh[i];
    TriaxStep::Stiffness si;
    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      const double dx = x[3 * i] - x[3 * j];
      const double dy = x[3 * i + 1] - x[3 * j + 1];
      const double dz = x[3 * i + 2] - x[3 * j + 2];
      const double rsq = dx * dx + dy * dy + dz * dz;
      const double rsum = radius[i] + radius[j];
      if (rsq >= rsum * rsum) continue;
      const double r = sqrt(rsq);
      const double delta = rsum - r;
      const double rsmall = (radius[i] < radius[j]) ? radius[i] : radius[j];
      if (delta > ovl_local * rsmall) ovl_local = delta / rsmall;
      const double rstar = radius[i] * radius[j] / rsum;
      const double kn = 2.0 * estar * sqrt(rstar * delta);
      const double w = pairw * kn / rsq;    // |l|^2 n_a^2 n_b^2 = l_a^2 l_b^2/|l|^2
      const double xx = dx * dx, yy = dy * dy, zz = dz * dz;
      local[0] += w * xx * xx;
      local[1] += w * yy * yy;
      local[2] += w * zz * zz;
      local[3] += w * xx * yy;
      local[4] += w * xx * zz;
      local[5] += w * yy * zz;
      double dfn, kt;
      TriaxLaw::contact_law(law, delta, rstar, dfn, kt);
      const double n[3] = {dx / r, dy / r, dz / r};
      TriaxStep::add_contact(si, n, dfn, kt, radius[i] - 0.5 * delta);
      if (half) {
        TriaxStep::Stiffness sj;
        TriaxStep::add_contact(sj, n, dfn, kt, radius[j] - 0.5 * delta);
        double *kj = kpart + 6 * j;
        for (int a = 0; a < 3; a++) {
          kj[a] += sj.k[a];
          kj[3 + a] += sj.kr[a];
        }
      }
    }
    if (half) {
      double *ki = kpart + 6 * i;
      for (int a = 0; a < 3; a++) {
        ki[a] += si.k[a];
        ki[3 + a] += si.kr[a];
      }
    } else {
      step_local = fmin(step_local, TriaxStep::particle_step(si, rmass[i], radius[i]));
    }
  }
  if (half) {
    comm->reverse_comm(this);
    for (int i = 0; i < atom->nlocal; i++) {
      TriaxStep::Stiffness si;
      for (int a = 0; a < 3; a++) {
        si.k[a] = kpart[6 * i + a];
        si.kr[a] = kpart[6 * i + 3 + a];
      }
      step_local = fmin(step_local, TriaxStep::particle_step(si, rmass[i], radius[i]));
    }
  }
}

int FixTriax::pack_reverse_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++)
    for (int k = 0; k < 6; k++) buf[m++] = kpart[6 * i + k];
  return m;
}

void FixTriax::unpack_reverse_comm(int n, int *list_, double *buf)
{
  int m = 0;
  for (int i = 0; i < n; i++)
    for (int k = 0; k < 6; k++) kpart[6 * list_[i] + k] += buf[m++];
}

// a stress that makes a stiffness floor: with no contacts the servo then
// asks for strains of order alpha and runs at its rate cap
double FixTriax::stress_scale() const
{
  double p = (sigma[0] + sigma[1] + sigma[2]) / 3.0;
  double s = (target > 0.0) ? target : fabs(p);
  return (s > 1.0) ? s : 1.0;
}

/* compressive log-strain increments of x, y, z for this step */

void FixTriax::strain_increments(double *de)
{
  const double dt = update->dt;
  const double cap = maxrate * dt;
  double k[3][3];
  const double kfloor = stress_scale();
  for (int a = 0; a < 3; a++)
    for (int b = 0; b < 3; b++) k[a][b] = stiff[a][b] + (a == b ? kfloor : 0.0);
  const double sx = sigma[0], sy = sigma[1], sz = sigma[2];
  const double p = (sx + sy + sz) / 3.0;

  if (path == ISO) {
    double rhs[3] = {alpha * (target - sx), alpha * (target - sy), alpha * (target - sz)};
    if (!solve3(k, rhs, de)) error->one(FLERR, "Fix triax: singular stiffness in the iso servo");
    for (int a = 0; a < 3; a++) de[a] = clip(de[a], cap);
    servo_err = fmax(fabs(sx - target), fmax(fabs(sy - target), fabs(sz - target))) / target;
  } else {
    de[2] = (q_cyc > 0.0) ? cyclic_axial_increment(k, erate) : erate * dt;
    if (path == DRAINED) {
      double a[2][2] = {{k[0][0], k[0][1]}, {k[1][0], k[1][1]}};
      double b[2] = {alpha * (target - sx) - k[0][2] * de[2], alpha * (target - sy) - k[1][2] * de[2]};
      if (!solve2(a, b, de)) error->one(FLERR, "Fix triax: singular stiffness in the drained servo");
      de[0] = clip(de[0], cap);
      de[1] = clip(de[1], cap);
      servo_err = fmax(fabs(sx - target), fabs(sy - target)) / target;
    } else if (path == CONSTP) {
      // rows: 3 dp = sum of all rows; sigma_xx - sigma_yy = 0
      double a[2][2] = {{k[0][0] + k[1][0] + k[2][0], k[0][1] + k[1][1] + k[2][1]},
                        {k[0][0] - k[1][0], k[0][1] - k[1][1]}};
      double b[2] = {3.0 * alpha * (target - p) - (k[0][2] + k[1][2] + k[2][2]) * de[2],
                     -alpha * (sx - sy) - (k[0][2] - k[1][2]) * de[2]};
      if (!solve2(a, b, de)) error->one(FLERR, "Fix triax: singular stiffness in the constp servo");
      de[0] = clip(de[0], cap);
      de[1] = clip(de[1], cap);
      servo_err = fabs(p - target) / target;
    } else {
      // CV, BM: the lateral mean strain is kinematic (the volume is set: held
      // for CV, changed by the pore-fluid law for BM); only the difference of
      // the lateral strains is servoed, to keep sxx = syy
      const double vol = domain->xprd * domain->yprd * domain->zprd;
      double dev = 0.0;
      if (path == BM) {
        const double sig3 = 0.5 * (sx + sy);
        const double vs = solid_volume();
        if (q_cyc > 0.0) {
          // cyclic (bm_law.h cyclic_step): the skeleton's affine d sigma'_3/d eps_v (a
          // volume change goes through the lateral sides, half on each) and the servo gain
          const double skeleton = 0.25 * (k[0][0] + k[0][1] + k[1][0] + k[1][1]);
          dev = TriaxBM::cyclic_step(bm, bms, sig3 - sig3_prev, (vol - vs) / vol, vol_strain(),
                                     skeleton, alpha);
        } else {
          dev = TriaxBM::step(bm, bms, sig3 - sig3_prev, (vol - vs) / vol, de[2],
                              axial_strain(), vol_strain());
        }
        sig3_prev = sig3;
        bm_steps++;
        bm_capped_steps += bms.capped;
        bm_air_steps += bms.air_bound;
        vol_target = vol * exp(-dev);
      } else {
        vol_target = vol_cv;
      }
      double m = 0.5 * (dev - de[2]);
      double kd = k[0][0] - k[1][0] - k[0][1] + k[1][1];
      double rhs = -alpha * (sx - sy) - (k[0][2] - k[1][2]) * de[2] -
          m * (k[0][0] - k[1][0] + k[0][1] - k[1][1]);
      double d = clip(rhs / kd, cap);
      de[0] = m + d;
      de[1] = m - d;
      servo_err = (fabs(p) > 0.0) ? fabs(sx - sy) / fabs(p) : 0.0;
    }
  }
  for (int a = 0; a < 3; a++) rate[a] = de[a] / dt;
}

/* change the box by the compressive log strains de, centre fixed, remap x */

void FixTriax::apply_box_change(const double *de)
{
  double len[3];
  for (int a = 0; a < 3; a++) len[a] = domain->prd[a] * exp(-de[a]);
  if (path == CV || path == BM) {
    // set the volume to rounding: correct the lateral sides together
    double s = sqrt(vol_target / (len[0] * len[1] * len[2]));
    len[0] *= s;
    len[1] *= s;
  }

  const double dt = update->dt;
  const int nlocal = atom->nlocal;
  domain->x2lamda(nlocal);
  for (int a = 0; a < 3; a++) {
    double centre = 0.5 * (domain->boxlo[a] + domain->boxhi[a]);
    domain->h_rate[a] = (len[a] - domain->prd[a]) / dt;
    domain->h_ratelo[a] = -0.5 * domain->h_rate[a];
    domain->boxlo[a] = centre - 0.5 * len[a];
    domain->boxhi[a] = centre + 0.5 * len[a];
  }
  domain->set_global_box();
  domain->set_local_box();
  domain->lamda2x(nlocal);
}

/* the void ratio every `every` steps over the last creep_window steps: its
   least-squares rate of change de/dt [1/s] (the creep of the packing), robust to
   the servo's fluctuations, which a difference of two values is not */

void FixTriax::sample_creep()
{
  const int cap = creep_window / stiff_every + 1;
  if ((int) creep_t.size() != cap) {
    creep_t.assign(cap, 0.0);
    creep_e.assign(cap, 0.0);
    creep_n = creep_next = 0;
  }
  const double vol = domain->xprd * domain->yprd * domain->zprd;
  const double vs = solid_volume();
  creep_t[creep_next] = update->atime + (update->ntimestep - update->atimestep) * update->dt;
  creep_e[creep_next] = (vol - vs) / vs;
  creep_next = (creep_next + 1) % cap;
  if (creep_n < cap) creep_n++;
}

double FixTriax::creep_rate() const
{
  const int cap = (int) creep_t.size();
  if (creep_window <= 0 || creep_n < cap || cap < 3) return NOT_YET;
  double tm = 0.0, em = 0.0;
  for (int k = 0; k < cap; k++) {
    tm += creep_t[k];
    em += creep_e[k];
  }
  tm /= cap;
  em /= cap;
  double stt = 0.0, ste = 0.0;
  for (int k = 0; k < cap; k++) {
    stt += (creep_t[k] - tm) * (creep_t[k] - tm);
    ste += (creep_t[k] - tm) * (creep_e[k] - em);
  }
  return stt > 0.0 ? fabs(ste / stt) : NOT_YET;
}

double FixTriax::solid_volume()
{
  if (vsolid_step == update->ntimestep) return vsolid;
  double *radius = atom->radius;
  double local = 0.0;
  for (int i = 0; i < atom->nlocal; i++) local += radius[i] * radius[i] * radius[i];
  MPI_Allreduce(&local, &vsolid, 1, MPI_DOUBLE, MPI_SUM, world);
  vsolid *= 4.0 * PI / 3.0;
  vsolid_step = update->ntimestep;
  return vsolid;
}

/* compressive log strains since the start of shearing (0 before the reference is set) */

double FixTriax::axial_strain() const
{
  return ref_set ? -log(domain->prd[2] / len0[2]) : 0.0;
}

double FixTriax::vol_strain() const
{
  return ref_set ? -log(domain->xprd * domain->yprd * domain->zprd / vol0) : 0.0;
}

double FixTriax::compute_vector(int n)
{
  const double *prd = domain->prd;
  const double vol = prd[0] * prd[1] * prd[2];
  const double eps_a = axial_strain();
  const double eps_r = ref_set ? -0.5 * log(prd[0] * prd[1] / (len0[0] * len0[1])) : 0.0;
  const double sig3 = 0.5 * (sigma[0] + sigma[1]);
  switch (n) {
    case 0: case 1: case 2: case 3: case 4: case 5:
      return sigma[n];
    case 6:
      return mean_stress();
    case 7:
      return deviator();
    case 8:
      return eps_a;
    case 9:
      return eps_r;
    case 10:
      return vol_strain();
    case 11:
      return 2.0 / 3.0 * (eps_a - eps_r);
    case 12:
      return vol;
    case 13: {
      double vs = solid_volume();
      return (vol - vs) / vs;
    }
    case 14:
      if (path == CV) return sig3_0 - sig3;
      return (path == BM) ? bms.u : 0.0;
    case 15:
      return servo_err;
    case 16:
      return solid_volume();
    case 17: case 18: case 19:
      return rate[n - 17];
    case 20:
      return (stiff[0][0] + stiff[1][1] + stiff[2][2]) / 3.0;
    case 21:
      return (path == BM) ? bms.p_abs : std::nan("");
    case 22:
      return (path == BM) ? bms.kf : std::nan("");
    case 23:
      return bms.stored;
    case 24:
      return bms.capped;
    case 27:
      return (path == BM && bm_steps > 0) ? (double) bm_capped_steps / bm_steps : std::nan("");
    case 28:
      return (path == BM) ? TriaxBM::air_volume(bm.sr, bm_n0) : std::nan("");
    case 29:
      return (path == BM) ? bms.bound : std::nan("");
    case 30:
      return (path == BM && bm_steps > 0) ? (double) bm_air_steps / bm_steps : std::nan("");
    case 25:
      return vol - solid_volume();
    case 26:
      return creep_rate();
    case 31:
      return erate;
    case 32:
      return update->dt;
    case 33:
      return std::isfinite(step_min) ? step_min : std::nan("");
    case 34: case 35: case 36: case 37: case 38: case 39: case 40: {
      if (q_cyc < 0.0) return std::nan("");
      if (n == 34) return cyc_n;
      if (n == 35) return (wave == SINE) ? q_cyc * sin(2.0 * PI * cyc_n) : leg_sign() * q_cyc;
      if (n == 36) return double_amplitude();
      if (n == 37) return (p_start > 0.0) ? 1.0 - mean_stress() / p_start : std::nan("");
      if (n == 38) return n_liq_da;
      if (n == 39) return n_liq_ru;
      return (double) cyc_leg + 1.0;
    }
    default:
      return 0.0;
  }
}

/* the reference state survives restarts, so strains stay relative to the
   start of shearing */

void FixTriax::write_restart(FILE *fp)
{
  if (comm->me != 0) return;
  double buf[NRESTART] = {(double) ref_set, len0[0],   len0[1],    len0[2], vol0,
                          sig3_0,          vol_cv,    sig3_prev,  bms.u,   bms.p_abs,
                          bms.kf,          bms.stored, (double) bms.capped, servo_err,
                          (double) servo_bad_steps};
  for (int k = 0; k < 3; k++) buf[15 + k] = rate[k];
  buf[18] = bm_n0;
  buf[19] = (double) bm_steps;
  buf[20] = (double) bm_capped_steps;
  buf[21] = (double) bm_air_steps;
  buf[22] = (double) bms.air_bound;
  buf[23] = bms.bound;
  buf[24] = erate;
  buf[25] = dt_now;
  const double cyc[10] = {cyc_time, cyc_n, (double) cyc_leg, leg_min[0], leg_min[1],
                          leg_max[0], leg_max[1], p_start, n_liq_da, n_liq_ru};
  for (int k = 0; k < 10; k++) buf[26 + k] = cyc[k];
  int size = sizeof(buf);
  fwrite(&size, sizeof(int), 1, fp);
  fwrite(buf, sizeof(double), NRESTART, fp);
}

void FixTriax::restart(char *buf)
{
  auto *vals = (double *) buf;
  ref_set = (int) vals[0];
  len0[0] = vals[1];
  len0[1] = vals[2];
  len0[2] = vals[3];
  vol0 = vals[4];
  sig3_0 = vals[5];
  vol_cv = vals[6];
  sig3_prev = vals[7];
  bms.u = vals[8];
  bms.p_abs = vals[9];
  bms.kf = vals[10];
  bms.stored = vals[11];
  bms.capped = (int) vals[12];
  servo_err = vals[13];
  servo_bad_steps = (bigint) vals[14];
  for (int k = 0; k < 3; k++) rate[k] = vals[15 + k];
  bm_n0 = vals[18];
  bm_steps = (bigint) vals[19];
  bm_capped_steps = (bigint) vals[20];
  bm_air_steps = (bigint) vals[21];
  bms.air_bound = (int) vals[22];
  bms.bound = vals[23];
  if (inertial > 0.0) erate = vals[24];
  if (dt_safety > 0.0) dt_now = vals[25];
  cyc_time = vals[26];
  cyc_n = vals[27];
  cyc_leg = (int) vals[28];
  leg_min[0] = vals[29];
  leg_min[1] = vals[30];
  leg_max[0] = vals[31];
  leg_max[1] = vals[32];
  p_start = vals[33];
  n_liq_da = vals[34];
  n_liq_ru = vals[35];
  bm.p_max = sig3_0 + bm.patm;
  set_air();
}

/* the air volume fraction of the criterion, from the porosity at the start of
   shearing: (1 - S_r) n_0, or -1 (no criterion) */

void FixTriax::set_air()
{
  bm.air = bm_air_on ? TriaxBM::air_volume(bm.sr, bm_n0) : -1.0;
}

/* ----------------------------------------------------------------------
   cyclic loading (docs/physics.md section 11)
------------------------------------------------------------------------- */

/* every step, from the stress of this step: the cycle number, a triangle's reversals,
   the legs' ranges of eps_a and the first crossing of each liquefaction threshold */

void FixTriax::track_cycles()
{
  const double q = deviator();
  const double eps_a = axial_strain();
  cyc_time += update->dt;    // the time of this step's state
  int leg = cyc_leg;
  if (wave == SINE) {
    cyc_n = cyc_time / period;
    leg = (cyc_n < 0.25) ? 0 : (int) floor((cyc_n - 0.25) / 0.5) + 1;
  } else {
    if (leg_sign() * q >= q_cyc) leg = cyc_leg + 1;    // q reached the leg's amplitude
    // the progress of q along its leg: a quarter cycle from 0 to +Q, then half a cycle
    // from one amplitude to the other (never back: q fluctuates)
    double n;
    if (leg == 0) {
      n = 0.25 * fmin(fmax(q / q_cyc, 0.0), 1.0);
    } else {
      const double from = (leg % 2 == 1) ? q_cyc : -q_cyc;
      n = 0.25 + 0.5 * (leg - 1) + 0.5 * fmin(fmax(fabs(q - from) / (2.0 * q_cyc), 0.0), 1.0);
    }
    cyc_n = fmax(cyc_n, n);
  }
  if (leg != cyc_leg) {
    leg_min[1] = leg_min[0];
    leg_max[1] = leg_max[0];
    leg_min[0] = leg_max[0] = eps_a;
    cyc_leg = leg;
  }
  leg_min[0] = fmin(leg_min[0], eps_a);
  leg_max[0] = fmax(leg_max[0], eps_a);
  if (n_liq_da < 0.0 && double_amplitude() >= da_limit) n_liq_da = cyc_n;
  if (n_liq_ru < 0.0 && p_start > 0.0 && 1.0 - mean_stress() / p_start >= ru_limit)
    n_liq_ru = cyc_n;
}

/* the range of eps_a over the current and the previous leg (the first leg alone at first:
   the range from the start, eps_a = 0, is in it) */

double FixTriax::double_amplitude() const
{
  const double hi = (cyc_leg > 0) ? fmax(leg_max[0], leg_max[1]) : leg_max[0];
  const double lo = (cyc_leg > 0) ? fmin(leg_min[0], leg_min[1]) : leg_min[0];
  return hi - lo;
}

/* this step's compressive axial log-strain increment: triangle, the rate of erate or
   inertial in the leg's direction; sine, a servo of q to Q sin(2 pi N), which removes
   alpha of the error per step through the affine stiffness dq/d eps_a at the path's
   lateral strain (constant volume), its rate capped at that rate */

double FixTriax::cyclic_axial_increment(const double k[3][3], double cap_rate)
{
  const double dt = update->dt;
  if (wave == TRIANGLE) return leg_sign() * cap_rate * dt;
  const double q = deviator();
  const double target = q_cyc * sin(2.0 * PI * cyc_n);
  // d sigma for de = (-dz/2, -dz/2, dz): dq/dz
  const double kq = k[2][2] - 0.5 * (k[2][0] + k[2][1]) - 0.5 * (k[0][2] + k[1][2]) +
      0.25 * (k[0][0] + k[0][1] + k[1][0] + k[1][1]);
  if (!(kq > 0.0)) error->one(FLERR, "Fix triax: no stiffness for the cyclic q servo");
  return clip(alpha * (target - q) / kq, cap_rate * dt);
}
