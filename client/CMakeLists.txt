# topovox: the command-line client (in-process engine by default).
add_executable(topovox main.cpp cli_args.cpp rasterize.cpp)
target_link_libraries(topovox PRIVATE topovox::core topovox::io topovox::warnings)
