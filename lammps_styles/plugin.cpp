/* Registers every style of this project with LAMMPS (plugin load <path>/triaxstyles.so). */
#include "plugin_api.h"

#ifdef TRIAX_HAVE_VERSION_H
#include "version.h"
#endif

#include "compute_contact_stats.h"
#include "fix_crush.h"
#include "fix_triax.h"
#include "fix_triax_contact_history.h"
#include "pair_triax_contact.h"

using namespace LAMMPS_NS;

static Fix *fix_triax_creator(LAMMPS *lmp, int argc, char **argv)
{
  return new FixTriax(lmp, argc, argv);
}

static Compute *compute_contact_stats_creator(LAMMPS *lmp, int argc, char **argv)
{
  return new ComputeContactStats(lmp, argc, argv);
}

static Pair *pair_triax_contact_creator(LAMMPS *lmp)
{
  return new PairTriaxContact(lmp);
}

static Fix *fix_triax_contact_history_creator(LAMMPS *lmp, int argc, char **argv)
{
  return new FixTriaxContactHistory(lmp, argc, argv);
}

static Fix *fix_crush_creator(LAMMPS *lmp, int argc, char **argv)
{
  return new FixCrush(lmp, argc, argv);
}

static Command *crush_insert_creator(LAMMPS *lmp)
{
  return new CrushInsert(lmp);
}

extern "C" void lammpsplugin_init(void *lmp, void *handle, void *regfunc)
{
  auto register_plugin = (lammpsplugin_regfunc) regfunc;
  lammpsplugin_t plugin;
  plugin.version = LAMMPS_VERSION;
  plugin.author = "demtriax developers";
  plugin.handle = handle;

  plugin.style = "fix";
  plugin.name = "triax";
  plugin.info = "servo-controlled periodic triaxial cell (iso, drained, cv, constp)";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &fix_triax_creator;
  (*register_plugin)(&plugin, lmp);

  plugin.style = "compute";
  plugin.name = "contact/stats";
  plugin.info = "coordination, mechanical coordination, deviatoric fabric, overlaps";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &compute_contact_stats_creator;
  (*register_plugin)(&plugin, lmp);

  plugin.style = "pair";
  plugin.name = "triax/contact";
  plugin.info = "simplified Hertz-Mindlin and Otsubo rough-surface contacts with own history";
  plugin.creator.v1 = (lammpsplugin_factory1 *) &pair_triax_contact_creator;
  (*register_plugin)(&plugin, lmp);

  plugin.style = "fix";
  plugin.name = FixTriaxContactHistory::STYLE;
  plugin.info = "contact history store of pair style triax/contact (internal)";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &fix_triax_contact_history_creator;
  (*register_plugin)(&plugin, lmp);

  plugin.style = "fix";
  plugin.name = "crush";
  plugin.info = "particle crushing, Hanley et al. 2015 max-force criterion";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &fix_crush_creator;
  (*register_plugin)(&plugin, lmp);

  plugin.style = "command";
  plugin.name = "crush/insert";
  plugin.info = "insert the crushed-off volume of a fix crush as fines";
  plugin.creator.v1 = (lammpsplugin_factory1 *) &crush_insert_creator;
  (*register_plugin)(&plugin, lmp);
}
