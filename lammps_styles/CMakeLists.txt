# Builds triaxstyles.so: one LAMMPS plugin holding every style of this project.
#
#   cmake -S lammps_styles -B build/styles -DLAMMPS_DIR=<prefix> -DCMAKE_CXX_COMPILER=<mpicxx>
#
# LAMMPS_DIR is either the `lammps` package directory of the PyPI wheel
# (site-packages/lammps, headers in include/lammps) or the install prefix of
# a user's own LAMMPS build (headers in include/lammps).  The wheel's own
# LAMMPSConfig.cmake takes site-packages as its prefix and is unusable, so we
# look for the headers directly.  The plugin is not linked against liblammps:
# its symbols are resolved from the LAMMPS process that loads it.
cmake_minimum_required(VERSION 3.16)
project(triaxstyles LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

set(LAMMPS_DIR "" CACHE PATH "LAMMPS install prefix, or the wheel's lammps package directory")
set(LAMMPS_SIZES "SMALLBIG" CACHE STRING "LAMMPS integer sizes (SMALLBIG, BIGBIG, SMALLSMALL)")
set(LAMMPS_VERSION_STRING "" CACHE STRING "LAMMPS version string, e.g. '22 Jul 2025' (needed when version.h is absent)")

find_path(LAMMPS_INCLUDE_DIR NAMES lammps.h pointers.h
  PATHS "${LAMMPS_DIR}/include/lammps" "${LAMMPS_DIR}/include" "${LAMMPS_DIR}/src"
  NO_DEFAULT_PATH)
if(NOT LAMMPS_INCLUDE_DIR)
  message(FATAL_ERROR "LAMMPS headers (lammps.h, pointers.h) not found under LAMMPS_DIR='${LAMMPS_DIR}'. "
    "Give -DLAMMPS_DIR=<install prefix> (with include/lammps) or the wheel's site-packages/lammps directory.")
endif()
message(STATUS "LAMMPS headers: ${LAMMPS_INCLUDE_DIR}")

# every .cpp here is part of the plugin: the styles, the registration file
# (plugin.cpp) and the C entry points of the laws (*_api.cpp)
file(GLOB TRIAX_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
add_library(triaxstyles MODULE ${TRIAX_SOURCES})
set_target_properties(triaxstyles PROPERTIES PREFIX "" SUFFIX ".so")
target_include_directories(triaxstyles PRIVATE "${LAMMPS_INCLUDE_DIR}" "${CMAKE_CURRENT_SOURCE_DIR}")
target_compile_definitions(triaxstyles PRIVATE LAMMPS_${LAMMPS_SIZES})
if(EXISTS "${LAMMPS_INCLUDE_DIR}/version.h")
  target_compile_definitions(triaxstyles PRIVATE TRIAX_HAVE_VERSION_H)
elseif(LAMMPS_VERSION_STRING)
  target_compile_definitions(triaxstyles PRIVATE "LAMMPS_VERSION=\"${LAMMPS_VERSION_STRING}\"")
else()
  message(FATAL_ERROR "version.h is not among the LAMMPS headers: give -DLAMMPS_VERSION_STRING='<d Mon yyyy>'")
endif()
target_compile_options(triaxstyles PRIVATE -Wall -Wextra -Wno-unused-parameter)

# Threads in the pair style's force loop (comm->nthreads of LAMMPS: OMP_NUM_THREADS or
# `package omp N`).  Compiled with OpenMP but not linked to a runtime: the GOMP symbols
# are resolved, like LAMMPS's own, from the LAMMPS process, whose OPENMP package has
# loaded its runtime (the wheel's bundled libgomp); two runtimes in one process would
# each keep their own thread pool.  OFF for a LAMMPS without the OPENMP package.
option(TRIAX_OPENMP "thread the pair style's force loop (needs LAMMPS with OPENMP)" ON)
if(TRIAX_OPENMP)
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-fopenmp TRIAX_HAVE_FOPENMP)
  if(NOT TRIAX_HAVE_FOPENMP)
    message(FATAL_ERROR "TRIAX_OPENMP=ON but the compiler does not take -fopenmp: give -DTRIAX_OPENMP=OFF")
  endif()
  target_compile_options(triaxstyles PRIVATE -fopenmp)
endif()
