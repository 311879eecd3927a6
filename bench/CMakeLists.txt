# Benchmarks: whole-program scripts (bench/run.sh) and the OpenVDB baseline program.
# The OpenVDB Find module sets BUILD_SHARED_LIBS=ON in this scope: any add_library here says STATIC.
topovox_find_openvdb()

# OpenVDB's meshToVolume on the same mesh and voxel size: the reference narrow-band voxelizer.
add_executable(topovox_openvdb_baseline openvdb_baseline.cpp)
target_link_libraries(topovox_openvdb_baseline PRIVATE topovox::io OpenVDB::openvdb TBB::tbb
  topovox::warnings)

# 1-to-4^K midpoint subdivision: the same surface with many more triangles.
add_executable(topovox_split_mesh split_mesh.cpp)
target_link_libraries(topovox_split_mesh PRIVATE topovox::io topovox::warnings)

# --inside generalized against the brute-force winding number on a small grid (bench/winding.sh).
add_executable(topovox_winding_reference winding_reference.cpp)
target_link_libraries(topovox_winding_reference PRIVATE topovox::io topovox::warnings)
add_executable(topovox_winding_tree_bench winding_tree_bench.cpp)
target_link_libraries(topovox_winding_tree_bench PRIVATE topovox::io topovox::warnings)

# The rasterize floor: 10,000 random cubic Beziers on 4096^2 with crosshair-2d.
add_executable(topovox_raster2d_bench raster2d_bench.cpp)
target_link_libraries(topovox_raster2d_bench PRIVATE topovox::core topovox::warnings)

# The attributes floor: bunny00 at 1024, --attributes material,normal against the one-bit run.
add_executable(topovox_attributes_bench attributes_bench.cpp)
target_link_libraries(topovox_attributes_bench PRIVATE topovox::io topovox::warnings)

# The service benchmark (bench/service.sh): remote against in-process, first chunk, small requests.
if(TOPOVOX_BUILD_SERVICE)
  add_executable(topovox_service_bench service_bench.cpp)
  target_link_libraries(topovox_service_bench PRIVATE topovox::client_rpc topovox::io
    topovox::warnings)
endif()
