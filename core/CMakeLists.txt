# topovox::core: the engine (Embree 3 + oneTBB only) and topovox::io (Assimp import, exporters).
add_library(topovox_core STATIC
  src/attributes.cpp
  src/attributes/sources.cpp
  src/attributes/tile_attributes.cpp
  src/attributes/triangle_sweep.cpp
  src/attributes/triangle_bins.cpp
  src/attributes/gather.cpp
  src/attributes/interior.cpp
  src/attributes/geometry_windings.cpp
  src/status.cpp
  src/parse.cpp
  src/grid.cpp
  src/targets.cpp
  src/voxel_set.cpp
  src/geometry/mesh.cpp
  src/geometry/analytic.cpp
  src/geometry/scene.cpp
  src/geometry/curves.cpp
  src/geometry/winding_number.cpp
  src/exact/expansion.cpp
  src/exact/lattice_lines.cpp
  src/pipeline/voxelize.cpp
  src/pipeline/job.cpp
  src/pipeline/engine_choice.cpp
  src/pipeline/tile_stream.cpp
  src/pipeline/lattice.cpp
  src/pipeline/tiling.cpp
  src/pipeline/primitive_tiles.cpp
  src/pipeline/tile_grid.cpp
  src/pipeline/solid_columns.cpp
  src/engines/embree/scene_build.cpp
  src/engines/embree/tie_settlement.cpp
  src/engines/embree/near_index.cpp
  src/engines/embree/casting.cpp
  src/engines/projection/crosshair_engine.cpp
  src/engines/projection/family_engine.cpp
  src/engines/cover_engine.cpp
  src/engines/center_engine.cpp
  src/engines/generalized_solid.cpp
  src/engines/sheet_engine.cpp
  src/verify/predicates.cpp
  src/verify/triangles.cpp
  src/verify/separation.cpp
  src/verify/segment_triangle.cpp
  src/verify/tunnels.cpp
  src/verify/properties.cpp
  src/report/mesh_report.cpp
  src/report/self_intersections.cpp
  src/raster2d/segment_crossings.cpp
  src/raster2d/path.cpp
  src/raster2d/line_targets.cpp
  src/raster2d/fills.cpp
  src/raster2d/stroke_outline.cpp
  src/raster2d/memory_estimate.cpp
  src/raster2d/rasterize.cpp
)
add_library(topovox::core ALIAS topovox_core)
# Sources with a file-local name that another source of the target also defines.
set_source_files_properties(src/attributes/tile_attributes.cpp src/attributes/triangle_sweep.cpp
  PROPERTIES
  SKIP_UNITY_BUILD_INCLUSION ON)
target_include_directories(topovox_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(topovox_core PRIVATE embree TBB::tbb topovox::warnings
  PUBLIC topovox::sanitize Threads::Threads)

add_subdirectory(io)
