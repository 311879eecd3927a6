# Fuzz targets: with TOPOVOX_FUZZ=ON libFuzzer executables (bench/fuzz.sh runs them); otherwise
# the same sources with replay_main.cpp. Either way CTest replays each target's committed corpus
# and regression inputs (fuzz.<target>), so every build re-checks every input that ever crashed.
add_library(topovox_fuzz_support STATIC fuzz_support.cpp)
target_link_libraries(topovox_fuzz_support PUBLIC topovox::core
  PRIVATE topovox::warnings topovox::test_flags)

add_custom_target(fuzz_targets)

# topovox_fuzz_target(NAME SOURCE [LIBS lib...] [DEFINES def...]): executable fuzz_NAME and the
# test fuzz.NAME over corpus/NAME and regressions/NAME.
function(topovox_fuzz_target name source)
  cmake_parse_arguments(arg "" "" "LIBS;DEFINES" ${ARGN})
  set(exe fuzz_${name})
  if(TOPOVOX_FUZZ)
    add_executable(${exe} ${source})
    target_link_options(${exe} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(${exe} ${source} replay_main.cpp)
  endif()
  target_link_libraries(${exe} PRIVATE topovox_fuzz_support ${arg_LIBS} topovox::warnings
    topovox::test_flags)
  target_compile_definitions(${exe} PRIVATE ${arg_DEFINES})
  add_dependencies(fuzz_targets ${exe})
  set(inputs ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name} ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
  if(TOPOVOX_FUZZ)
    # libFuzzer runs every input of the folders once and stops (-runs=0: no mutations).
    add_test(NAME fuzz.${name} COMMAND ${exe} -runs=0 ${inputs})
  else()
    add_test(NAME fuzz.${name} COMMAND ${exe} ${inputs})
  endif()
  set_tests_properties(fuzz.${name} PROPERTIES LABELS fuzz TIMEOUT 120
    ENVIRONMENT LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp)
endfunction()

foreach(format off obj ply stl)
  topovox_fuzz_target(mesh_${format} mesh_file_fuzz.cpp LIBS topovox::io
    DEFINES TOPOVOX_FUZZ_EXTENSION=".${format}")
endforeach()
# Our glTF reader itself (not through load_mesh: Assimp, its fallback, is not ours to fuzz).
topovox_fuzz_target(mesh_glb gltf_file_fuzz.cpp LIBS topovox::io)
target_include_directories(fuzz_mesh_glb PRIVATE ${CMAKE_SOURCE_DIR}/core/io/src)
topovox_fuzz_target(scene_json scene_json_fuzz.cpp LIBS topovox::io nlohmann_json::nlohmann_json)
topovox_fuzz_target(paths_svg path_file_fuzz.cpp LIBS topovox::io
  DEFINES TOPOVOX_FUZZ_PATH_FORMAT_SVG)
topovox_fuzz_target(paths_json path_file_fuzz.cpp LIBS topovox::io)
foreach(format ijk binvox)
  topovox_fuzz_target(voxels_${format} voxel_file_fuzz.cpp LIBS topovox::io
    DEFINES TOPOVOX_FUZZ_EXTENSION=".${format}")
endforeach()
if(TOPOVOX_BUILD_SERVICE)
  topovox_fuzz_target(voxelize_request voxelize_request_fuzz.cpp LIBS topovox::wire)
  topovox_fuzz_target(rasterize_request rasterize_request_fuzz.cpp LIBS topovox::wire)
endif()
