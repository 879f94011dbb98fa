/* Registers every style of this project with LAMMPS (plugin load <path>/triaxstyles.so). */
#include "plugin_api.h"

#ifdef TRIAX_HAVE_VERSION_H
#include "version.h"
#endif

#include "compute_contact_stats.h"
#include "fix_triax.h"

using namespace LAMMPS_NS;

static Fix *fix_triax_creator(LAMMPS *lmp, int argc, char **argv)
{
  return new FixTriax(lmp, argc, argv);
}

static Compute *compute_contact_stats_creator(LAMMPS *lmp, int argc, char **argv)
{
  return new ComputeContactStats(lmp, argc, argv);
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
}
