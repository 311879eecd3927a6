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
  src/png_module.cpp
  src/read_voxels.cpp
)
add_library(topovox::io ALIAS topovox_io)
target_include_directories(topovox_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(topovox_io PUBLIC topovox::core
  PRIVATE assimp::assimp OpenVDB::openvdb TBB::tbb topovox::warnings ${CMAKE_DL_LIBS})

# The .png writer is a module loaded on demand: OpenImageIO's ~250 shared libraries would cost
# every process ~0.2 s of dynamic linking at start-up (see png_module.cpp).
add_library(topovox_png MODULE src/export_png.cpp)
target_include_directories(topovox_png PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include
  ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(topovox_png PRIVATE topovox::core PkgConfig::OIIO TBB::tbb topovox::warnings)
set_target_properties(topovox_png PROPERTIES PREFIX "lib" CXX_VISIBILITY_PRESET hidden)
target_link_options(topovox_png PRIVATE -Wl,--exclude-libs,ALL)
target_compile_definitions(topovox_io PRIVATE
  TOPOVOX_PNG_MODULE_BUILD_PATH="$<TARGET_FILE:topovox_png>")
add_dependencies(topovox_io topovox_png)
