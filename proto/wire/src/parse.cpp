// The bound of a message's parsed size, read from its wire bytes field by field, and the parse
// behind it (see parse.h).
#include "topovox/wire/parse.h"

#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>
#include <google/protobuf/wire_format_lite.h>

#include <algorithm>
#include <string>
#include <utility>
#include <vector>

#include "field_errors.h"

namespace topovox::wire {

namespace {

using google::protobuf::Descriptor;
using google::protobuf::FieldDescriptor;
using google::protobuf::Message;
using google::protobuf::MessageFactory;
using google::protobuf::io::CodedInputStream;
using WireType = google::protobuf::internal::WireFormatLite::WireType;
using google::protobuf::internal::WireFormatLite;

// The parser's own recursion limit (CodedInputStream's default): deeper is not a message.
constexpr int kMaxDepth = 100;
// What one heap block costs beyond its payload (the allocator's header and rounding).
constexpr uint64_t kAllocation = 16;
// Repeated fields grow by doubling while they are parsed: up to twice their elements.
constexpr uint64_t kGrowth = 2;
// A field the message does not know is kept in its unknown-field set: an entry, and for a
// length-delimited one a string of its bytes.
constexpr uint64_t kUnknownField = 2 * 16 + sizeof(std::string) + kAllocation;

// Bytes of one element of a repeated scalar field in memory.
uint64_t element_bytes(const FieldDescriptor& f) {
  switch (f.cpp_type()) {
    case FieldDescriptor::CPPTYPE_BOOL:
      return 1;
    case FieldDescriptor::CPPTYPE_INT32:
    case FieldDescriptor::CPPTYPE_UINT32:
    case FieldDescriptor::CPPTYPE_FLOAT:
    case FieldDescriptor::CPPTYPE_ENUM:
      return 4;
    default:
      return 8;
  }
}

// The wire type a field's elements have when they are not packed.
WireType element_wire_type(const FieldDescriptor& f) {
  return WireFormatLite::WireTypeForFieldType(WireFormatLite::FieldType(f.type()));
}

class SizeScan {
 public:
  explicit SizeScan(CodedInputStream& in) : in_(in) {}

  // The fields up to the current limit of a message of type `d`, added to bytes_.
  bool message(const Descriptor& d, int depth) {
    if (depth > kMaxDepth) return false;
    while (in_.BytesUntilLimit() > 0) {
      const uint32_t tag = in_.ReadTag();
      if (tag == 0 || WireFormatLite::GetTagFieldNumber(tag) == 0) return false;
      const FieldDescriptor* f = d.FindFieldByNumber(int(WireFormatLite::GetTagFieldNumber(tag)));
      if (!field(f, WireFormatLite::GetTagWireType(tag), depth)) return false;
    }
    return in_.BytesUntilLimit() == 0;
  }

  uint64_t bytes() const { return bytes_; }

 private:
  bool field(const FieldDescriptor* f, WireType wire, int depth) {
    switch (wire) {
      case WireFormatLite::WIRETYPE_VARINT: {
        uint64_t v;
        if (!in_.ReadVarint64(&v)) return false;
        return scalar(f, wire);
      }
      case WireFormatLite::WIRETYPE_FIXED64: {
        uint64_t v;
        if (!in_.ReadLittleEndian64(&v)) return false;
        return scalar(f, wire);
      }
      case WireFormatLite::WIRETYPE_FIXED32: {
        uint32_t v;
        if (!in_.ReadLittleEndian32(&v)) return false;
        return scalar(f, wire);
      }
      case WireFormatLite::WIRETYPE_LENGTH_DELIMITED:
        return delimited(f, depth);
      default:
        return false;  // groups (no topovox.v1 message has one) and invalid wire types
    }
  }

  // A scalar outside a packed array: inside its message, or one element of a repeated field.
  bool scalar(const FieldDescriptor* f, WireType wire) {
    if (!f || element_wire_type(*f) != wire || f->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE ||
        f->cpp_type() == FieldDescriptor::CPPTYPE_STRING)
      bytes_ += kUnknownField;
    else if (f->is_repeated())
      bytes_ += kGrowth * element_bytes(*f);
    return true;
  }

  bool delimited(const FieldDescriptor* f, int depth) {
    uint32_t length;
    if (!in_.ReadVarint32(&length) || int64_t(length) > int64_t(in_.BytesUntilLimit()))
      return false;
    if (f && f->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE) {
      bytes_ +=
          object_bytes(*f->message_type()) + kAllocation + (f->is_repeated() ? kGrowth * 8 : 0);
      const CodedInputStream::Limit limit = in_.PushLimit(int(length));
      const bool ok = message(*f->message_type(), depth + 1);
      in_.PopLimit(limit);
      return ok;
    }
    if (f && f->cpp_type() == FieldDescriptor::CPPTYPE_STRING) {
      bytes_ += length + sizeof(std::string) + kAllocation +
                (f->is_repeated() ? kGrowth * 8 + sizeof(std::string) + kAllocation : 0);
      return in_.Skip(int(length));
    }
    if (f && f->is_repeated() && f->is_packable()) return packed(*f, length);
    bytes_ += kUnknownField + length;
    return in_.Skip(int(length));
  }

  // A packed array: its element count from the bytes (fixed-size elements by division, varints
  // by their last bytes), each element as large as in memory, with growth slack.
  bool packed(const FieldDescriptor& f, uint32_t length) {
    uint64_t count = 0;
    const WireType wire = element_wire_type(f);
    const int fixed = wire == WireFormatLite::WIRETYPE_FIXED32   ? 4
                      : wire == WireFormatLite::WIRETYPE_FIXED64 ? 8
                                                                 : 0;
    if (fixed > 0) {
      count = (uint64_t(length) + uint64_t(fixed) - 1) / uint64_t(fixed);
      if (!in_.Skip(int(length))) return false;
    } else {
      for (uint32_t left = length; left > 0;) {
        const void* data;
        int size;
        if (!in_.GetDirectBufferPointer(&data, &size)) return false;
        const uint32_t n = std::min(left, uint32_t(size));
        const auto* b = static_cast<const unsigned char*>(data);
        count += uint64_t(std::count_if(b, b + n, [](unsigned char c) { return c < 0x80; }));
        if (!in_.Skip(int(n))) return false;
        left -= n;
      }
      ++count;  // an unterminated last varint (the parser refuses it; the bound need not)
    }
    bytes_ += kGrowth * count * element_bytes(f) + kAllocation;
    return true;
  }

  // sizeof the generated class, from its default instance (cached: a scan meets few types).
  uint64_t object_bytes(const Descriptor& d) {
    for (const auto& [type, size] : object_sizes_)
      if (type == &d) return size;
    const Message* prototype = MessageFactory::generated_factory()->GetPrototype(&d);
    const uint64_t size =
        prototype ? uint64_t(prototype->GetReflection()->SpaceUsedLong(*prototype)) : 1024;
    object_sizes_.emplace_back(&d, size);
    return size;
  }

  CodedInputStream& in_;
  uint64_t bytes_ = 0;
  std::vector<std::pair<const Descriptor*, uint64_t>> object_sizes_;
};

}  // namespace

Status parsed_size_bound(const Descriptor& message_type,
                         google::protobuf::io::ZeroCopyInputStream& bytes, uint64_t size,
                         uint64_t* bound) {
  const Status malformed = invalid("the request is not a valid " + message_type.full_name());
  if (size > uint64_t(INT32_MAX)) return malformed;  // past what the parser reads
  CodedInputStream in(&bytes);
  // The whole input is the message: a limit at its end makes its end a limit like any other.
  const CodedInputStream::Limit limit = in.PushLimit(int(size));
  SizeScan scan(in);
  const bool ok = scan.message(message_type, 0);
  in.PopLimit(limit);
  if (!ok) return malformed;
  *bound = scan.bytes() + kAllocation;
  return Status::Ok();
}

Status check_parse_budget(const Descriptor& message_type, uint64_t bound, uint64_t held,
                          uint64_t budget, const char* budget_flag) {
  if (bound <= budget && held <= budget - bound) return Status::Ok();
  return {StatusCode::kResourceExhausted,
          message_type.name() + ": parsing it takes up to " + mib_text(bound) +
              (held > 0 ? " (besides " + mib_text(held) + " held)" : "") +
              ", over the server's budget of " + mib_text(budget) + " (" + budget_flag + ")"};
}

Status parse_message(google::protobuf::io::ZeroCopyInputStream& bytes, Message* out) {
  out->Clear();
  if (!out->ParseFromZeroCopyStream(&bytes))
    return invalid("the request is not a valid " + out->GetDescriptor()->full_name());
  return Status::Ok();
}

Status parse_within_budget(std::string_view bytes, uint64_t budget, const char* budget_flag,
                           Message* out, uint64_t* parsed_bound) {
  const int size = int(std::min<size_t>(bytes.size(), INT32_MAX));  // larger: refused by the bound
  return parse_within_budget(
      [&] { return google::protobuf::io::ArrayInputStream(bytes.data(), size); }, bytes.size(),
      budget, budget_flag, out, parsed_bound);
}

std::string peek_string_field(google::protobuf::io::ZeroCopyInputStream& bytes, uint64_t size,
                              int field_number, size_t max_bytes) {
  constexpr int kFieldsLooked = 16;  // a request's fields come in order, the id among the first
  if (size > uint64_t(INT32_MAX)) return "";
  CodedInputStream in(&bytes);
  in.PushLimit(int(size));
  for (int i = 0; i < kFieldsLooked && in.BytesUntilLimit() > 0; ++i) {
    const uint32_t tag = in.ReadTag();
    if (tag == 0) return "";
    if (int(WireFormatLite::GetTagFieldNumber(tag)) == field_number &&
        WireFormatLite::GetTagWireType(tag) == WireFormatLite::WIRETYPE_LENGTH_DELIMITED) {
      uint32_t length;
      std::string value;
      if (!in.ReadVarint32(&length) ||
          !in.ReadString(&value, int(std::min<size_t>(length, max_bytes))))
        return "";
      return value;
    }
    // Groups are skipped field by field: not worth it for a log line.
    if (WireFormatLite::GetTagWireType(tag) == WireFormatLite::WIRETYPE_START_GROUP ||
        !WireFormatLite::SkipField(&in, tag))
      return "";
  }
  return "";
}

}  // namespace topovox::wire
