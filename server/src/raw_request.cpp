// Raw request bytes to messages (see raw_request.h).
#include "raw_request.h"

#include <grpcpp/support/proto_buffer_reader.h>

#include "topovox/wire/parse.h"

namespace topovox::service {

RawRequest::RawRequest(const grpc::ByteBuffer* request) {
  // gRPC owns the buffer object until the call ends; its slices are what the request holds.
  arrived_ = request->Valid();
  bytes_.Swap(const_cast<grpc::ByteBuffer*>(request));
  size_ = bytes_.Length();
}

std::string RawRequest::peek_string(int field_number) const {
  grpc::ByteBuffer copy(bytes_);  // shares the slices
  grpc::ProtoBufferReader reader(&copy);
  return wire::peek_string_field(reader, size_, field_number);
}

Status RawRequest::parse(uint64_t budget, google::protobuf::Message* out, uint64_t* parsed_bytes) {
  if (!arrived_)
    return {StatusCode::kCancelled,
            "the request never arrived (the client cancelled the call or its deadline passed)"};
  const Status status =
      wire::parse_within_budget([this] { return grpc::ProtoBufferReader(&bytes_); }, size_, budget,
                                "--memory-budget-mib", out, parsed_bytes);
  bytes_.Clear();
  return status;
}

}  // namespace topovox::service
