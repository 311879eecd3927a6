# topovox: the command-line client (in-process engine by default, --server for a topovox-server).
add_executable(topovox main.cpp cli_args.cpp remote.cpp rasterize.cpp)
target_link_libraries(topovox PRIVATE topovox::core topovox::io topovox::service
  topovox::warnings)
