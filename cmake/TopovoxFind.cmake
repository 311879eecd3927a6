# Files of Debian packages that ship no CMake config, searched for under the system prefixes
# (CMAKE_SYSTEM_PREFIX_PATH, CMAKE_PREFIX_PATH) rather than at hard-coded paths: OpenVDB's Find
# module, the grpc.health.v1 proto and the CGAL test meshes.

# topovox_find_under_prefixes(VAR FILE PACKAGE SUFFIX...): VAR = the path of FILE in the first
# <prefix>/<suffix> directory that has it, or a configure error naming the package to install.
function(topovox_find_under_prefixes var file package)
  set(dirs)
  foreach(prefix ${CMAKE_PREFIX_PATH} ${CMAKE_SYSTEM_PREFIX_PATH})
    foreach(suffix ${ARGN})
      list(APPEND dirs ${prefix}/${suffix})
    endforeach()
  endforeach()
  find_file(${var} ${file} PATHS ${dirs} NO_DEFAULT_PATH DOC "${file} (package ${package})")
  if(NOT ${var})
    message(FATAL_ERROR "${file} is missing: run scripts/install-deps.sh (package ${package}) "
      "or set ${var} to its path")
  endif()
endfunction()

# topovox_find_openvdb(): find_package(OpenVDB) through the Find module libopenvdb-dev installs in
# lib/<arch>/cmake/OpenVDB. The module sets BUILD_SHARED_LIBS=ON in the caller's scope: every
# add_library after it must say STATIC or SHARED.
macro(topovox_find_openvdb)
  topovox_find_under_prefixes(TOPOVOX_OPENVDB_FIND_MODULE FindOpenVDB.cmake libopenvdb-dev
    lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/OpenVDB lib/cmake/OpenVDB)
  get_filename_component(_topovox_openvdb_dir ${TOPOVOX_OPENVDB_FIND_MODULE} DIRECTORY)
  list(APPEND CMAKE_MODULE_PATH ${_topovox_openvdb_dir})
  find_package(OpenVDB REQUIRED)
endmacro()
