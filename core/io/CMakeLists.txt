# topovox::io: mesh import (Assimp) and voxel export (.binvox .vdb .vox .ply .ijk .png).
find_package(assimp CONFIG REQUIRED)
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
find_package(OpenVDB REQUIRED)  # its Find module sets BUILD_SHARED_LIBS=ON: libraries say STATIC
# OpenImageIO through pkg-config: Debian's CMake config needs openimageio-tools and names
# /usr/include/opencv4, which need not exist.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)

add_library(topovox_io STATIC
  src/import.cpp
  src/import_off.cpp
  src/export.cpp
  src/export_binvox.cpp
  src/export_vdb.cpp
  src/export_vox.cpp
  src/export_png.cpp
  src/read_voxels.cpp
)
add_library(topovox::io ALIAS topovox_io)
target_include_directories(topovox_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(topovox_io PUBLIC topovox::core
  PRIVATE assimp::assimp OpenVDB::openvdb PkgConfig::OIIO TBB::tbb topovox::warnings)
