# Warning and sanitizer flags as INTERFACE targets that every topovox target links.
add_library(topovox_warnings INTERFACE)
add_library(topovox::warnings ALIAS topovox_warnings)
target_compile_options(topovox_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
  -Wno-sign-conversion -Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual
  # GCC 12 reports -Wrestrict falsely inside std::string concatenation at -O3 (GCC bug 105329).
  $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>
  # GCC takes a unity batch's included sources for headers and warns when a class of one uses a
  # type of its own anonymous namespace, which is right in a source file.
  $<$<AND:$<CXX_COMPILER_ID:GNU>,$<BOOL:${CMAKE_UNITY_BUILD}>>:-Wno-subobject-linkage>)
if(TOPOVOX_WERROR)
  target_compile_options(topovox_warnings INTERFACE -Werror)
endif()

add_library(topovox_sanitize INTERFACE)
add_library(topovox::sanitize ALIAS topovox_sanitize)
if(TOPOVOX_SANITIZE)
  # -O1 with line tables only, whatever the build type: a fifth of the compile time of -O2 -g
  # under the sanitizers (clang: export_vdb.cpp 129 s -> 25 s), and stack traces keep file:line.
  target_compile_options(topovox_sanitize INTERFACE -fsanitize=address,undefined
    -fno-omit-frame-pointer -fno-sanitize-recover=undefined -O1
    $<IF:$<CXX_COMPILER_ID:Clang>,-gline-tables-only,-g1>)
  target_link_options(topovox_sanitize INTERFACE -fsanitize=address,undefined)
  # For code that must know (GCC defines __SANITIZE_ADDRESS__, clang 14 does not): the tests
  # run their slowest sweeps on a slice and skip address-space limits that ASan's shadow breaks.
  target_compile_definitions(topovox_sanitize INTERFACE TOPOVOX_SANITIZED=1)
endif()
if(TOPOVOX_TSAN)
  if(TOPOVOX_SANITIZE)
    message(FATAL_ERROR "TOPOVOX_TSAN and TOPOVOX_SANITIZE exclude each other")
  endif()
  target_compile_options(topovox_sanitize INTERFACE -fsanitize=thread -fno-omit-frame-pointer -O1
    $<IF:$<CXX_COMPILER_ID:Clang>,-gline-tables-only,-g1>)
  target_link_options(topovox_sanitize INTERFACE -fsanitize=thread)
  # The same test slices as under ASan (TSan is slower still).
  target_compile_definitions(topovox_sanitize INTERFACE TOPOVOX_SANITIZED=1 TOPOVOX_TSAN=1)
endif()

# Test sources: -O1 in Release (see tests/CMakeLists.txt); other build types keep their flags.
add_library(topovox_test_flags INTERFACE)
add_library(topovox::test_flags ALIAS topovox_test_flags)
target_compile_options(topovox_test_flags INTERFACE $<$<CONFIG:Release>:-O1>)
