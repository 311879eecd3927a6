# topovox::server (the gRPC service: its calls, the scene cache, the job slots) and the
# topovox-server executable. The wire format is topovox::wire (proto/wire/).
add_library(topovox_server_lib STATIC
  src/job_slots.cpp
  src/rasterize_call.cpp
  src/raw_request.cpp
  src/request_log.cpp
  src/scene_cache.cpp
  src/server.cpp
  src/service.cpp
  src/streaming_call.cpp
  src/texture_decoder.cpp
  src/tls.cpp
  src/tokens.cpp
  src/upload_call.cpp
  src/upload_watch.cpp
  src/voxelize_call.cpp)
add_library(topovox::server ALIAS topovox_server_lib)
target_include_directories(topovox_server_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(topovox_server_lib PUBLIC topovox::wire gRPC::grpc++
  PRIVATE topovox::io gRPC::grpc++_reflection OpenSSL::Crypto topovox::warnings)

add_executable(topovox-server src/main.cpp)
target_link_libraries(topovox-server PRIVATE topovox::server topovox::version topovox::warnings)
install(TARGETS topovox-server RUNTIME DESTINATION bin)
