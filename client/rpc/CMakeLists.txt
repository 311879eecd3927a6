# topovox::client_rpc: the client's side of the topovox.v1 calls (channels, upload, the read
# loops over the wire library's stream readers), shared by the CLI, topovox-load, the tests and
# the service benchmark.
add_library(topovox_client_rpc STATIC src/rpc.cpp src/tls.cpp)
add_library(topovox::client_rpc ALIAS topovox_client_rpc)
target_include_directories(topovox_client_rpc PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(topovox_client_rpc PUBLIC topovox::wire gRPC::grpc++
  PRIVATE topovox::warnings)
