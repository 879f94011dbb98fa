/* Plugin registration interface of LAMMPS's PLUGIN package.

   Installed LAMMPS trees (the PyPI wheel among them) do not ship
   lammpsplugin.h, so the layout below is written from the LAMMPS
   documentation ("Writing plugins").  LAMMPS passes a pointer to its own
   registration function to lammpsplugin_init(), which fills one of these
   structs per style and hands it back. */
#ifndef TRIAXSTYLES_PLUGIN_API_H
#define TRIAXSTYLES_PLUGIN_API_H

extern "C" {
typedef void *(lammpsplugin_factory1)(void *);
typedef void *(lammpsplugin_factory2)(void *, int, char **);

typedef struct {
  const char *version;    // LAMMPS version string the plugin was built against
  const char *style;      // "pair", "fix", "compute", "command", ...
  const char *name;       // style name as used in an input script
  const char *info;       // one-line description
  const char *author;
  union {
    lammpsplugin_factory1 *v1;    // pair, bond, ..., command: (LAMMPS *)
    lammpsplugin_factory2 *v2;    // fix, compute, region: (LAMMPS *, int, char **)
  } creator;
  void *handle;    // dlopen() handle, passed through from LAMMPS
} lammpsplugin_t;

typedef void (*lammpsplugin_regfunc)(lammpsplugin_t *, void *);
void lammpsplugin_init(void *lmp, void *handle, void *regfunc);
}

#endif
