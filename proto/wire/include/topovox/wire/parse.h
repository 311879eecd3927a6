// Untrusted request bytes to topovox.v1 messages, with the memory they take once parsed bounded
// from the bytes alone before anything is allocated (a few bytes on the wire can become far
// more in memory: an empty sub-message is 2 bytes, its object about 60).
#pragma once

#include <google/protobuf/io/zero_copy_stream.h>
#include <google/protobuf/message.h>

#include <cstdint>
#include <string>
#include <string_view>

#include "topovox/status.h"

namespace topovox::wire {

// An upper bound of the heap memory `message_type` takes when parsed from the `size` bytes of
// `bytes` (objects,
// arrays with their growth slack, strings, unknown fields), read field by field without
// parsing. kInvalidArgument when the bytes are not a wire encoding of a message (a bad tag or
// wire type, a length past the end, nesting over 100 deep). Reads `bytes` to its end; allocates
// nothing that grows with the input. Thread-safe.
Status parsed_size_bound(const google::protobuf::Descriptor& message_type,
                         google::protobuf::io::ZeroCopyInputStream& bytes, uint64_t size,
                         uint64_t* bound);

// A budget for parsing: the bound plus `held` (what the caller holds besides) against `budget`.
// kResourceExhausted naming `budget_flag` when over, e.g. "VoxelizeRequest: parsing 70 MiB ..."
Status check_parse_budget(const google::protobuf::Descriptor& message_type, uint64_t bound,
                          uint64_t held, uint64_t budget, const char* budget_flag);

// Parses `bytes` into `out` (cleared first); kInvalidArgument "the request is not a valid
// topovox.v1.VoxelizeRequest" when they are not one (also for a string field that is not UTF-8).
Status parse_message(google::protobuf::io::ZeroCopyInputStream& bytes,
                     google::protobuf::Message* out);

// The two steps over the `size` bytes that `open()` streams (a fresh ZeroCopyInputStream per
// call; it is called twice): the bound, with the raw bytes themselves counted as held, against
// `budget` (see check_parse_budget), then the parse. *parsed_bound (optional) receives the bound.
template <class OpenStream>
Status parse_within_budget(OpenStream&& open, uint64_t size, uint64_t budget,
                           const char* budget_flag, google::protobuf::Message* out,
                           uint64_t* parsed_bound = nullptr) {
  uint64_t bound = 0;
  {
    auto in = open();
    if (Status s = parsed_size_bound(*out->GetDescriptor(), in, size, &bound); !s.ok()) return s;
  }
  if (Status s = check_parse_budget(*out->GetDescriptor(), bound, size, budget, budget_flag);
      !s.ok())
    return s;
  if (parsed_bound) *parsed_bound = bound;
  auto in = open();
  return parse_message(in, out);
}
// The same on contiguous bytes.
Status parse_within_budget(std::string_view bytes, uint64_t budget, const char* budget_flag,
                           google::protobuf::Message* out, uint64_t* parsed_bound = nullptr);

// The first `field_number` string field among the first few top-level fields of the `size`
// bytes (at most `max_bytes` of it), without parsing the rest: a request's id for the log line
// of a call refused before it is parsed. Empty when not found there or malformed.
std::string peek_string_field(google::protobuf::io::ZeroCopyInputStream& bytes, uint64_t size,
                              int field_number, size_t max_bytes = 256);

}  // namespace topovox::wire
