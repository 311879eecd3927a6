# Tests: GoogleTest executables per module (tests/<module>/*_test.cpp), registered with CTest.
find_package(GTest REQUIRED)
# No unity batches here (see TOPOVOX_UNITY_BUILD): test files keep many small file-local helpers
# of the same names, and a call that quietly bound to a neighbour's overload would weaken a test
# without a compile error. The libraries under test are built in batches and tested as built.
set(CMAKE_UNITY_BUILD OFF)
find_package(nlohmann_json 3 CONFIG REQUIRED)  # the load test reads topovox-load's JSON report
include(GoogleTest)

# Real closed meshes from Debian's libcgal-demo (data/meshes/*.off inside data.tar.gz).
set(TOPOVOX_TESTDATA_DIR ${CMAKE_BINARY_DIR}/testdata)
set(CGAL_MESHES bunny00.off fandisk.off elephant.off femur.off)
if(NOT EXISTS ${TOPOVOX_TESTDATA_DIR}/bunny00.off)
  topovox_find_under_prefixes(TOPOVOX_CGAL_DATA data.tar.gz libcgal-demo share/doc/libcgal-dev)
  set(CGAL_DATA ${TOPOVOX_CGAL_DATA})
  file(MAKE_DIRECTORY ${TOPOVOX_TESTDATA_DIR})
  set(members)
  foreach(m ${CGAL_MESHES})
    list(APPEND members data/meshes/${m})
  endforeach()
  execute_process(COMMAND tar -xzf ${CGAL_DATA} -C ${TOPOVOX_TESTDATA_DIR} --strip-components=2
    ${members} RESULT_VARIABLE tar_result)
  if(NOT tar_result EQUAL 0)
    message(FATAL_ERROR "could not extract the test meshes from ${CGAL_DATA}")
  endif()
endif()

add_library(topovox_test_support STATIC support/test_meshes.cpp support/voxelize_helpers.cpp)
target_include_directories(topovox_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(topovox_test_support PUBLIC topovox::core topovox::io GTest::gtest
  PRIVATE topovox::warnings)
target_compile_definitions(topovox_test_support PUBLIC
  TOPOVOX_TESTDATA_DIR="${TOPOVOX_TESTDATA_DIR}"
  TOPOVOX_CLI="$<TARGET_FILE:topovox>")

# One GoogleTest executable per module (tests/<module>/*_test.cpp -> <module>_tests): four links
# instead of one per file. CTest still runs every test on its own, as <module>.<Suite>.<Name>.
# The test sources compile at -O1 in Release (topovox::test_flags): they are fixtures and
# checkers, the code under test is the libraries at -O3, and -O3 doubled their compile time.
set(TOPOVOX_TEST_MODULES core io e2e)
if(TOPOVOX_BUILD_SERVICE)
  list(APPEND TOPOVOX_TEST_MODULES server)
endif()
foreach(module ${TOPOVOX_TEST_MODULES})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*_test.cpp)
  set(target ${module}_tests)
  add_executable(${target} ${sources})
  target_link_libraries(${target} PRIVATE topovox_test_support GTest::gtest_main topovox::warnings
    topovox::test_flags)
  gtest_discover_tests(${target} TEST_PREFIX "${module}." DISCOVERY_TIMEOUT 120
    PROPERTIES LABELS ${module})
endforeach()
# The core tests reach a few internals of core (the static library's own): the exact tie
# predicates (exact_predicates_test.cpp) and attributes/triangle_sweep.h's test-only width.
target_include_directories(core_tests PRIVATE ${CMAKE_SOURCE_DIR}/core/src)
add_dependencies(e2e_tests topovox)
# After the discovered tests: the slowest run first under `ctest -j` (see the file).
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_SOURCE_DIR}/slow_tests.cmake)

# The io tests that read results back with the libraries themselves (OpenVDB, OpenImageIO).
topovox_find_openvdb()  # sets BUILD_SHARED_LIBS=ON here: libraries above say STATIC
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOPOVOX_TEST_OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
target_link_libraries(io_tests PRIVATE OpenVDB::openvdb PkgConfig::TOPOVOX_TEST_OIIO)
# Debian 12's oneTBB casts its tagged "rehash required" pointer (0x3) to a node pointer in
# concurrent_hash_map's iterator (oneTBB issue #908, fixed upstream after 2021.8), which UBSan's
# alignment check reports whenever an OpenVDB tree built in these files is destroyed. The header's
# own defect, not ours: the two files that build OpenVDB trees go without that one check.
if(TOPOVOX_SANITIZE)
  set_source_files_properties(io/vdb_test.cpp io/attribute_export_test.cpp PROPERTIES
    COMPILE_OPTIONS -fno-sanitize=alignment)
endif()
# The .png preview's renderer and encoder, compiled in to be checked pixel by pixel and byte by
# byte (png_preview_test.cpp, png_encode_test.cpp): the module that ships them is loaded at run
# time and exports only its writer.
target_sources(io_tests PRIVATE ${CMAKE_SOURCE_DIR}/core/io/src/export_png_render.cpp
  ${CMAKE_SOURCE_DIR}/core/io/src/export_png_encode.cpp)
target_include_directories(io_tests PRIVATE ${CMAKE_SOURCE_DIR}/core/io/src)
find_package(ZLIB REQUIRED)
target_link_libraries(io_tests PRIVATE TBB::tbb ZLIB::ZLIB)

# The fuzz targets and the replay of their corpus and regression inputs (fuzz.<target>).
add_subdirectory(fuzz)

if(NOT TOPOVOX_BUILD_SERVICE)
  return()
endif()
# The service tests: a real gRPC server (in the test process, or the topovox-server binary),
# the remote CLI and the Python client with its generated stubs.
# The end-to-end tests start a real server for the remote CLI runs when the service is built.
add_dependencies(e2e_tests topovox-server)
target_compile_definitions(e2e_tests PRIVATE TOPOVOX_SERVER_BIN="$<TARGET_FILE:topovox-server>")
target_link_libraries(server_tests PRIVATE topovox::server topovox::client_rpc topovox::io
  nlohmann_json::nlohmann_json)
# raw_request_test.cpp checks the server's own request buffer (server/src/raw_request.h).
target_include_directories(server_tests PRIVATE ${CMAKE_SOURCE_DIR}/server/src)
add_dependencies(server_tests topovox topovox-server topovox-load topovox_python_stubs)
target_compile_definitions(server_tests PRIVATE
  TOPOVOX_SERVER_BIN="$<TARGET_FILE:topovox-server>"
  TOPOVOX_LOAD_BIN="$<TARGET_FILE:topovox-load>"
  TOPOVOX_PYTHON_STUBS="${TOPOVOX_PYTHON_STUBS_DIR}"
  TOPOVOX_PYTHON_CLIENT="${CMAKE_SOURCE_DIR}/client/python/topovox_client.py")

# docker/: the Dockerfile, compose and Kubernetes files parsed and checked for consistency (image,
# port, probes, server limits vs resources, the TLS wiring); the real server is started with the
# Deployment's env, and with the TLS settings of compose.tls.yaml and the Deployment (openssl).
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME deploy.files_are_consistent
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/deploy/check_deploy.py
    ${CMAKE_SOURCE_DIR} $<TARGET_FILE:topovox-server> $<TARGET_FILE:topovox>)
set_tests_properties(deploy.files_are_consistent PROPERTIES LABELS deploy TIMEOUT 60)
# The Kubernetes manifests against the API's JSON schemas (npm kubernetes-models, installed into the
# build tree on the first run; skipped without node or offline).
add_test(NAME deploy.k8s_manifests_match_api_schemas
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/deploy/k8s_schema.py
    ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/deploy-npm)
set_tests_properties(deploy.k8s_manifests_match_api_schemas PROPERTIES LABELS deploy TIMEOUT 200
  SKIP_RETURN_CODE 77)
