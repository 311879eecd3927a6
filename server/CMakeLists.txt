# topovox::service (the wire format in C++: request gate, chunk codec, content hashes; linked by
# the client too), topovox::server (the gRPC service) and the topovox-server executable.
add_library(topovox_service STATIC src/wire.cpp)
add_library(topovox::service ALIAS topovox_service)
target_include_directories(topovox_service PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(topovox_service PUBLIC topovox::core topovox::proto
  PRIVATE OpenSSL::Crypto topovox::warnings)

add_library(topovox_server_lib STATIC src/service.cpp)
add_library(topovox::server ALIAS topovox_server_lib)
target_link_libraries(topovox_server_lib PUBLIC topovox::service gRPC::grpc++
  PRIVATE gRPC::grpc++_reflection topovox::warnings)

add_executable(topovox-server src/main.cpp)
target_link_libraries(topovox-server PRIVATE topovox::server topovox::warnings)
