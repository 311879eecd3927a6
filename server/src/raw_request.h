// A request's bytes as a call receives them (the methods are raw): parsed by the call's job on
// its worker, with the memory the parse takes bounded from the bytes first, then freed.
#pragma once

#include <grpcpp/support/byte_buffer.h>

#include <cstdint>
#include <string>

#include "topovox/status.h"
#include "topovox/v1/voxelizer.pb.h"

namespace topovox::service {

class RawRequest {
 public:
  // Takes the bytes over from gRPC's buffer (left empty), so that they can be freed once parsed.
  // A call cancelled (or past its deadline) before its request arrived still reaches the handler,
  // with a buffer that holds no message at all (not an empty one): parse() then says kCancelled.
  explicit RawRequest(const grpc::ByteBuffer* request);

  // The request's string field `field_number` (e.g. its request_id) from its first fields, for
  // a call refused before parsing; "" when not there.
  std::string peek_string(int field_number) const;
  // Parses the bytes into `out` if the raw bytes and the parsed message fit in `budget` together
  // (kResourceExhausted naming --memory-budget-mib otherwise); kInvalidArgument for bytes that are
  // not a valid message of its type; kCancelled when no request arrived. The raw bytes are freed
  // either way. *parsed_bytes
  // (optional): the bound of the parsed message's memory.
  Status parse(uint64_t budget, google::protobuf::Message* out, uint64_t* parsed_bytes = nullptr);

 private:
  grpc::ByteBuffer bytes_;
  size_t size_ = 0;
  bool arrived_ = false;
};

}  // namespace topovox::service
