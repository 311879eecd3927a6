# topovox: topological voxelization (Laine's intersection targets) on Embree and oneTBB.
cmake_minimum_required(VERSION 3.25)
# The version lives in VERSION only: CMake, topovox --version, topovox-server --version and the
# image tags of docker/ (checked by the deploy test) all read it.
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/VERSION TOPOVOX_VERSION LIMIT_COUNT 1)
project(topovox VERSION ${TOPOVOX_VERSION} LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)  # strict C++20; the one __float128 is marked __extension__
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)  # the static core is also linked into a module
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(TOPOVOX_WERROR "Treat warnings as errors" OFF)
option(TOPOVOX_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# ThreadSanitizer (clang), not with TOPOVOX_SANITIZE: scripts/tsan.sh builds the server tests
# with it and runs them with the suppressions of tests/tsan.supp.
option(TOPOVOX_TSAN "Build with ThreadSanitizer" OFF)
# Unity builds (batches of 8 sources per compile): the sources of a target share the parsing of
# their headers and the code of their inline functions, about half the compile time of a clean
# build (scripts/test.sh builds twice from scratch). A file that cannot share a compile with its
# neighbours says so with SKIP_UNITY_BUILD_INCLUSION where its target lists it.
option(TOPOVOX_UNITY_BUILD "Compile each target's sources in batches (CMAKE_UNITY_BUILD)" ON)
if(TOPOVOX_UNITY_BUILD AND NOT DEFINED CMAKE_UNITY_BUILD)
  set(CMAKE_UNITY_BUILD ON)
  set(CMAKE_UNITY_BUILD_BATCH_SIZE 8)
endif()
option(TOPOVOX_BUILD_TESTS "Build the tests" ON)
option(TOPOVOX_BUILD_BENCH "Build the benchmarks" ON)
# OFF: core, io and the local CLI only, without gRPC, Protobuf or OpenSSL (no proto/, server/,
# topovox-load, --server, or the service tests and benchmark).
option(TOPOVOX_BUILD_SERVICE "Build the gRPC service, its wire library and the remote clients" ON)
# libFuzzer executables of tests/fuzz (bench/fuzz.sh runs them): every library compiled with
# -fsanitize=fuzzer-no-link under ASan and UBSan, the targets linked with -fsanitize=fuzzer.
# Needs clang. OFF: the same targets are replay programs over their committed inputs.
option(TOPOVOX_FUZZ "Build the fuzz targets with libFuzzer (clang; implies TOPOVOX_SANITIZE)" OFF)
if(TOPOVOX_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "TOPOVOX_FUZZ needs clang: -DCMAKE_CXX_COMPILER=clang++")
  endif()
  set(TOPOVOX_SANITIZE ON)
endif()
# x86-64-v2 (SSE4.2, POPCNT; every x86-64 CPU since about 2009) inlines floor/round/popcount.
set(TOPOVOX_ARCH "x86-64-v2" CACHE STRING "Value of -march (empty: compiler default)")
if(TOPOVOX_ARCH)
  add_compile_options(-march=${TOPOVOX_ARCH})
endif()
# No fused multiply-adds unless the code asks: the exact predicates' expansions (two-product
# splits) and the attribute pass's bit-identical closest points and lookups depend on every
# product being rounded, whatever -march (FMA from x86-64-v3 up) allows.
add_compile_options(-ffp-contract=off)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(TopovoxFlags)
if(TOPOVOX_FUZZ)
  target_compile_options(topovox_sanitize INTERFACE -fsanitize=fuzzer-no-link)
endif()

find_package(embree 3.13 CONFIG REQUIRED)
find_package(TBB CONFIG REQUIRED COMPONENTS tbb)
find_package(Threads REQUIRED)
include(TopovoxFind)
# topovox/version.h (kVersion) for the programs that print it.
configure_file(cmake/version.h.in ${CMAKE_BINARY_DIR}/generated/topovox/version.h @ONLY)
add_library(topovox_version INTERFACE)
add_library(topovox::version ALIAS topovox_version)
target_include_directories(topovox_version INTERFACE ${CMAKE_BINARY_DIR}/generated)
if(TOPOVOX_BUILD_SERVICE)
  # The service (proto/, server/, the client's --server): gRPC 1.51 and Protobuf 3.21 as Debian
  # 12 ships them (see DEBIAN-NOTES), and OpenSSL's SHA-256 for content-hash scene ids.
  find_package(Protobuf REQUIRED)
  find_package(gRPC CONFIG REQUIRED)
  find_package(OpenSSL REQUIRED COMPONENTS Crypto)
endif()

add_subdirectory(core)
if(TOPOVOX_BUILD_SERVICE)
  add_subdirectory(proto)
  add_subdirectory(server)
endif()
add_subdirectory(client)

if(TOPOVOX_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TOPOVOX_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# clang-format over every tracked C++ source: `cmake --build build --target format`
# (format-check fails on drift; CI runs it).
file(GLOB_RECURSE TOPOVOX_FORMAT_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/core/*.h ${CMAKE_CURRENT_SOURCE_DIR}/core/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/proto/*.h ${CMAKE_CURRENT_SOURCE_DIR}/proto/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/client/*.h ${CMAKE_CURRENT_SOURCE_DIR}/client/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/server/*.h ${CMAKE_CURRENT_SOURCE_DIR}/server/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/tests/*.h ${CMAKE_CURRENT_SOURCE_DIR}/tests/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.h ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp)
find_program(CLANG_FORMAT clang-format)
if(CLANG_FORMAT)
  add_custom_target(format COMMAND ${CLANG_FORMAT} -i ${TOPOVOX_FORMAT_SOURCES})
  add_custom_target(format-check COMMAND ${CLANG_FORMAT} --dry-run --Werror ${TOPOVOX_FORMAT_SOURCES})
endif()
