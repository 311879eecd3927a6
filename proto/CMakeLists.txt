# The wire contract: C++ messages and gRPC stubs generated from topovox/v1/*.proto (plus the
# standard grpc.health.v1 proto from Debian's grpc-proto, for the client's health check) into
# one library (topovox::proto) that the server, the client and the tests link.
topovox_find_under_prefixes(TOPOVOX_HEALTH_PROTO health.proto grpc-proto
  share/grpc-proto/grpc/health/v1)
get_filename_component(TOPOVOX_HEALTH_PROTO_DIR ${TOPOVOX_HEALTH_PROTO}/../../../.. ABSOLUTE)

set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(py_dir ${CMAKE_BINARY_DIR}/python)
find_program(TOPOVOX_GRPC_PYTHON_PLUGIN grpc_python_plugin REQUIRED)
set(gen_sources)
set(py_outputs)

# topovox_protoc(<import dir> <file relative to it>): C++ and Python code for one proto file.
function(topovox_protoc import_dir rel)
  string(REGEX REPLACE "\\.proto$" "" stem ${rel})
  set(out ${gen_dir}/${stem})
  add_custom_command(
    OUTPUT ${out}.pb.cc ${out}.pb.h ${out}.grpc.pb.cc ${out}.grpc.pb.h
    COMMAND protobuf::protoc
      --proto_path=${import_dir}
      --cpp_out=${gen_dir}
      --grpc_out=${gen_dir}
      --plugin=protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>
      ${import_dir}/${rel}
    DEPENDS ${import_dir}/${rel} protobuf::protoc gRPC::grpc_cpp_plugin
    COMMENT "protoc ${rel}"
    VERBATIM)
  add_custom_command(
    OUTPUT ${py_dir}/${stem}_pb2.py ${py_dir}/${stem}_pb2_grpc.py
    COMMAND ${CMAKE_COMMAND} -E make_directory ${py_dir}
    COMMAND protobuf::protoc --proto_path=${import_dir} --python_out=${py_dir}
      --grpc_python_out=${py_dir} --plugin=protoc-gen-grpc_python=${TOPOVOX_GRPC_PYTHON_PLUGIN}
      ${import_dir}/${rel}
    DEPENDS ${import_dir}/${rel} protobuf::protoc
    COMMENT "protoc --python_out ${rel}"
    VERBATIM)
  set(gen_sources ${gen_sources} ${out}.pb.cc ${out}.grpc.pb.cc PARENT_SCOPE)
  set(py_outputs ${py_outputs} ${py_dir}/${stem}_pb2.py ${py_dir}/${stem}_pb2_grpc.py PARENT_SCOPE)
endfunction()

file(MAKE_DIRECTORY ${gen_dir}/topovox/v1 ${gen_dir}/grpc/health/v1)
topovox_protoc(${CMAKE_CURRENT_SOURCE_DIR} topovox/v1/scene.proto)
topovox_protoc(${CMAKE_CURRENT_SOURCE_DIR} topovox/v1/voxelizer.proto)
topovox_protoc(${TOPOVOX_HEALTH_PROTO_DIR} grpc/health/v1/health.proto)

add_library(topovox_proto STATIC ${gen_sources})
add_library(topovox::proto ALIAS topovox_proto)
# protoc's files each define the same file-local tables (schemas, file_default_instances).
set_target_properties(topovox_proto PROPERTIES UNITY_BUILD OFF)
# Generated code is not ours to warn about: its include directory is a system one.
target_include_directories(topovox_proto SYSTEM PUBLIC ${gen_dir})
# The sanitizers reach the code that uses the messages, not protoc's own output (uninstrumented,
# like libprotobuf itself): a sixth of the sanitizer build's compile time for nothing of ours.
target_link_libraries(topovox_proto PUBLIC protobuf::libprotobuf gRPC::grpc++
  INTERFACE topovox::sanitize)

# Python stubs of grpc.reflection.v1alpha for the tests' reflection check: generated from the
# proto's own directory, so the module is `reflection_pb2` (a `grpc.*` module path would clash
# with the grpc package).
set(reflection_dir ${TOPOVOX_HEALTH_PROTO_DIR}/grpc/reflection/v1alpha)
add_custom_command(
  OUTPUT ${py_dir}/reflection_pb2.py ${py_dir}/reflection_pb2_grpc.py
  COMMAND ${CMAKE_COMMAND} -E make_directory ${py_dir}
  COMMAND protobuf::protoc --proto_path=${reflection_dir} --python_out=${py_dir}
    --grpc_python_out=${py_dir} --plugin=protoc-gen-grpc_python=${TOPOVOX_GRPC_PYTHON_PLUGIN}
    ${reflection_dir}/reflection.proto
  DEPENDS ${reflection_dir}/reflection.proto protobuf::protoc
  COMMENT "protoc --python_out reflection.proto"
  VERBATIM)
list(APPEND py_outputs ${py_dir}/reflection_pb2.py ${py_dir}/reflection_pb2_grpc.py)

# Python stubs for client/python in build/python (the tests put it on PYTHONPATH).
add_custom_target(topovox_python_stubs ALL DEPENDS ${py_outputs})
set(TOPOVOX_PYTHON_STUBS_DIR ${py_dir} CACHE INTERNAL "generated Python stubs")

# The wire codec in C++ over the generated messages (proto/wire/).
add_subdirectory(wire)
