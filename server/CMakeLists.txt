# topovox::server (the gRPC service) and the topovox-server executable. The wire format is
# topovox::wire (proto/wire/).
add_library(topovox_server_lib STATIC src/service.cpp)
add_library(topovox::server ALIAS topovox_server_lib)
target_include_directories(topovox_server_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(topovox_server_lib PUBLIC topovox::wire gRPC::grpc++
  PRIVATE gRPC::grpc++_reflection topovox::warnings)

add_executable(topovox-server src/main.cpp)
target_link_libraries(topovox-server PRIVATE topovox::server topovox::warnings)
