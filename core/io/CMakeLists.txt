# topovox::io: mesh import (Assimp) and voxel export (.binvox .vdb .vox .ply .ijk .png).
find_package(assimp CONFIG REQUIRED)
# OpenImageIO through pkg-config: Debian's CMake config needs openimageio-tools and names
# /usr/include/opencv4, which need not exist.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
find_package(tinyxml2 CONFIG REQUIRED)       # SVG input of rasterize
find_package(nlohmann_json 3 CONFIG REQUIRED)  # JSON scenes and the JSON path input of rasterize

add_library(topovox_io STATIC
  src/import.cpp
  src/import_off.cpp
  src/import_ply.cpp
  src/import_materials.cpp
  src/import_mapped_file.cpp
  src/gltf_document.cpp
  src/gltf_geometry.cpp
  src/gltf_import.cpp
  src/gltf_materials.cpp
  src/obj_parse.cpp
  src/obj_mtl.cpp
  src/stl_parse.cpp
  src/texture.cpp
  src/export.cpp
  src/export_binvox.cpp
  src/export_vdb.cpp
  src/export_vox.cpp
  src/export_vox_palette.cpp
  src/modules.cpp
  src/output_file.cpp
  src/voxel_order.cpp
  src/read_voxels.cpp
  src/scene_io.cpp
  src/scene_fields.cpp
  src/scene_meshes.cpp
  src/scene_shapes.cpp
  src/scene_materials.cpp
  src/path_import.cpp
  src/path_data.cpp
  src/svg_import.cpp
  src/json_document.cpp
  src/json_paths_import.cpp
  src/raster_export.cpp
)
add_library(topovox::io ALIAS topovox_io)
# Sources with a file-local name that another source of the target also defines.
set_source_files_properties(src/scene_io.cpp src/stl_parse.cpp PROPERTIES
  SKIP_UNITY_BUILD_INCLUSION ON)
target_include_directories(topovox_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(topovox_io PUBLIC topovox::core
  PRIVATE assimp::assimp nlohmann_json::nlohmann_json TBB::tbb topovox::warnings ${CMAKE_DL_LIBS}
  tinyxml2::tinyxml2 blosc)  # blosc: the .vdb attribute grids' compression, as OpenVDB's

# The .png preview and the OpenImageIO writer (2D images, texture decoding) are modules loaded on
# demand (see modules.cpp): OpenImageIO's ~250 shared libraries are paid only when used. OpenVDB
# is no dependency of the tools: .vdb files are written by our own serializer; the tests and the
# benchmarks read them back with OpenVDB itself.
function(topovox_writer_module name source)
  add_library(topovox_${name} MODULE ${source})
  target_include_directories(topovox_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include
    ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(topovox_${name} PRIVATE topovox::core TBB::tbb topovox::warnings ${ARGN})
  set_target_properties(topovox_${name} PROPERTIES PREFIX "lib")
  target_link_options(topovox_${name} PRIVATE -Wl,--exclude-libs,ALL)
  string(TOUPPER ${name} upper)
  target_compile_definitions(topovox_io PRIVATE
    TOPOVOX_${upper}_MODULE_BUILD_PATH="$<TARGET_FILE:topovox_${name}>")
  add_dependencies(topovox_io topovox_${name})
  install(TARGETS topovox_${name} LIBRARY DESTINATION lib/topovox)  # modules.cpp's installed layout
endfunction()
# The preview encodes its PNG with zlib alone: loading OpenImageIO would cost more than drawing.
find_package(ZLIB REQUIRED)
topovox_writer_module(png src/export_png.cpp ZLIB::ZLIB)
target_sources(topovox_png PRIVATE src/export_png_encode.cpp src/export_png_render.cpp)
topovox_writer_module(image src/export_image.cpp PkgConfig::OIIO)
# The texture decoder of mesh import shares the OpenImageIO module (texture_decode.h).
target_sources(topovox_image PRIVATE src/texture_decode.cpp)
