# topovox::core: the engine (Embree 3 + oneTBB only) and topovox::io (Assimp import, exporters).
add_library(topovox_core STATIC
  src/status.cpp
  src/geometry.cpp
  src/analytic.cpp
  src/curves.cpp
  src/curve_engine.cpp
  src/grid.cpp
  src/targets.cpp
  src/voxel_set.cpp
  src/voxelize.cpp
  src/tiling.cpp
  src/lattice_lines.cpp
  src/exact.cpp
  src/embree_engine.cpp
  src/projection_engine.cpp
  src/family_engine.cpp
  src/cover_engine.cpp
  src/center_engine.cpp
  src/verify.cpp
  src/raster2d/curve.cpp
  src/raster2d/path.cpp
  src/raster2d/rasterize.cpp
)
add_library(topovox::core ALIAS topovox_core)
target_include_directories(topovox_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(topovox_core PRIVATE embree TBB::tbb topovox::warnings
  PUBLIC topovox::sanitize Threads::Threads)

add_subdirectory(io)
