# topovox::wire: the wire format of topovox.v1 in C++, linked by the server and every client:
# the request gates (scene, job, raster), the chunk codec, the response stream readers, content
# hashes and the status table. It depends on core and the generated code only and makes no gRPC
# calls (grpc_status.h uses gRPC's status types).
add_library(topovox_wire STATIC
  src/chunk_codec.cpp
  src/client_text.cpp
  src/content_hash.cpp
  src/grpc_status.cpp
  src/job_gate.cpp
  src/parse.cpp
  src/raster_gate.cpp
  src/raster_messages.cpp
  src/scene_attributes.cpp
  src/scene_gate.cpp
  src/scene_to_proto.cpp
  src/voxelize_stream.cpp)
add_library(topovox::wire ALIAS topovox_wire)
target_include_directories(topovox_wire PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(topovox_wire PUBLIC topovox::core topovox::proto
  PRIVATE OpenSSL::Crypto topovox::warnings)
