# topovox: the command-line client (in-process engine by default, --server for a topovox-server).
find_package(nlohmann_json 3 CONFIG REQUIRED)

add_executable(topovox main.cpp cli_args.cpp inspect.cpp load_input.cpp rasterize.cpp stats_json.cpp)
target_link_libraries(topovox PRIVATE topovox::core topovox::io topovox::version
  nlohmann_json::nlohmann_json topovox::warnings)
# `cmake --install`: the programs in bin/, the writer modules in lib/topovox/ (core/io), where
# the executables look for them (../lib/topovox next to the executable).
install(TARGETS topovox RUNTIME DESTINATION bin)
if(NOT TOPOVOX_BUILD_SERVICE)
  target_sources(topovox PRIVATE remote_unavailable.cpp)
  return()
endif()
add_subdirectory(rpc)
target_sources(topovox PRIVATE remote.cpp shard.cpp)
target_link_libraries(topovox PRIVATE topovox::client_rpc)

# topovox-load: the load generator for topovox-server (client/load/).
add_executable(topovox-load load/main.cpp load/options.cpp load/report.cpp load/runner.cpp
  load/scenario.cpp cli_args.cpp)
target_link_libraries(topovox-load PRIVATE topovox::core topovox::io topovox::client_rpc
  nlohmann_json::nlohmann_json topovox::warnings)
install(TARGETS topovox-load RUNTIME DESTINATION bin)
