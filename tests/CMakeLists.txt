# Tests: one GoogleTest executable per tests/<module>/<name>_test.cpp, registered with CTest.
find_package(GTest REQUIRED)
find_package(nlohmann_json 3 CONFIG REQUIRED)  # the load test reads topovox-load's JSON report
include(GoogleTest)

# Real closed meshes from Debian's libcgal-demo (data/meshes/*.off inside data.tar.gz).
set(TOPOVOX_TESTDATA_DIR ${CMAKE_BINARY_DIR}/testdata)
set(CGAL_DATA /usr/share/doc/libcgal-dev/data.tar.gz)
set(CGAL_MESHES bunny00.off fandisk.off elephant.off femur.off)
if(NOT EXISTS ${TOPOVOX_TESTDATA_DIR}/bunny00.off)
  if(NOT EXISTS ${CGAL_DATA})
    message(FATAL_ERROR "${CGAL_DATA} is missing: run scripts/install-deps.sh (package libcgal-demo)")
  endif()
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

file(GLOB TOPOVOX_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/*_test.cpp)
foreach(src ${TOPOVOX_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  get_filename_component(dir ${src} DIRECTORY)
  get_filename_component(module ${dir} NAME)
  set(target ${module}_${name})
  add_executable(${target} ${src})
  target_link_libraries(${target} PRIVATE topovox_test_support GTest::gtest_main topovox::warnings)
  if(module STREQUAL "e2e")
    add_dependencies(${target} topovox)
  endif()
  # The service tests: a real gRPC server (in the test process, or the topovox-server binary),
  # the remote CLI and the Python client with its generated stubs.
  if(module STREQUAL "server")
    target_link_libraries(${target} PRIVATE topovox::server topovox::client_rpc
      nlohmann_json::nlohmann_json)
    add_dependencies(${target} topovox topovox-server topovox-load topovox_python_stubs)
    target_compile_definitions(${target} PRIVATE
      TOPOVOX_SERVER_BIN="$<TARGET_FILE:topovox-server>"
      TOPOVOX_LOAD_BIN="$<TARGET_FILE:topovox-load>"
      TOPOVOX_PYTHON_STUBS="${TOPOVOX_PYTHON_STUBS_DIR}"
      TOPOVOX_PYTHON_CLIENT="${CMAKE_SOURCE_DIR}/client/python/topovox_client.py")
  endif()
  gtest_discover_tests(${target} TEST_PREFIX "${module}." DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS ${module})
endforeach()

# The io tests that read results back with the libraries themselves (only those two link them).
if(TARGET io_vdb_test)
  list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
  find_package(OpenVDB REQUIRED)  # sets BUILD_SHARED_LIBS=ON here: libraries above say STATIC
  target_link_libraries(io_vdb_test PRIVATE OpenVDB::openvdb)
endif()
if(TARGET io_png_test)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(TOPOVOX_TEST_OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
  target_link_libraries(io_png_test PRIVATE PkgConfig::TOPOVOX_TEST_OIIO)
  if(TARGET io_raster_image_test)
    target_link_libraries(io_raster_image_test PRIVATE PkgConfig::TOPOVOX_TEST_OIIO)
  endif()
endif()

# docker/: the Dockerfile, compose and Kubernetes files parsed and checked for consistency (image,
# port, probes, server limits vs resources); the real server is started with the Deployment's env.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME deploy.files_are_consistent
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/deploy/check_deploy.py
    ${CMAKE_SOURCE_DIR} $<TARGET_FILE:topovox-server> $<TARGET_FILE:topovox>)
set_tests_properties(deploy.files_are_consistent PROPERTIES LABELS deploy TIMEOUT 60)
