# Warning and sanitizer flags as INTERFACE targets that every topovox target links.
add_library(topovox_warnings INTERFACE)
add_library(topovox::warnings ALIAS topovox_warnings)
target_compile_options(topovox_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
  -Wno-sign-conversion -Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual
  # GCC 12 reports -Wrestrict falsely inside std::string concatenation at -O3 (GCC bug 105329).
  $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>)
if(TOPOVOX_WERROR)
  target_compile_options(topovox_warnings INTERFACE -Werror)
endif()

add_library(topovox_sanitize INTERFACE)
add_library(topovox::sanitize ALIAS topovox_sanitize)
if(TOPOVOX_SANITIZE)
  target_compile_options(topovox_sanitize INTERFACE -fsanitize=address,undefined
    -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(topovox_sanitize INTERFACE -fsanitize=address,undefined)
endif()

# Test sources: -O1 in Release (see tests/CMakeLists.txt); other build types keep their flags.
add_library(topovox_test_flags INTERFACE)
add_library(topovox::test_flags ALIAS topovox_test_flags)
target_compile_options(topovox_test_flags INTERFACE $<$<CONFIG:Release>:-O1>)
