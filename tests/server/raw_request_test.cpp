// Tests of the raw request bytes (server/src/raw_request.cpp): the message a call received, an
// empty message, and no message at all (a call cancelled before its request arrived).
#include "raw_request.h"

#include <grpcpp/support/byte_buffer.h>
#include <gtest/gtest.h>

#include <string>

namespace topovox {
namespace {

grpc::ByteBuffer buffer_of(const std::string& bytes) {
  grpc::Slice slice(bytes);
  return grpc::ByteBuffer(&slice, 1);
}

TEST(RawRequest, ARequestThatNeverArrivedIsTheCallsCancelNotAnEmptyMessage) {
  // gRPC hands a raw method's handler a buffer without any message when the client cancelled (or
  // its deadline passed) while the request was on its way; validating it as an empty request
  // would answer INVALID_ARGUMENT for the client's own cancel.
  const grpc::ByteBuffer none;
  service::RawRequest request(&none);
  v1::RasterizeRequest out;
  const Status s = request.parse(1 << 20, &out);
  EXPECT_EQ(s.code(), StatusCode::kCancelled) << s.message();
  EXPECT_NE(s.message().find("never arrived"), std::string::npos) << s.message();
}

TEST(RawRequest, AnEmptyMessageThatArrivedParsesAsTheDefaults) {
  const grpc::ByteBuffer empty = buffer_of("");
  service::RawRequest request(&empty);
  v1::RasterizeRequest out;
  out.set_width(7);
  const Status s = request.parse(1 << 20, &out);
  EXPECT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(out.width(), 0);
}

TEST(RawRequest, TheBytesOfAMessageParseBackToIt) {
  v1::RasterizeRequest in;
  in.set_width(640);
  in.set_height(480);
  in.set_request_id("r-1");
  const grpc::ByteBuffer bytes = buffer_of(in.SerializeAsString());
  service::RawRequest request(&bytes);
  EXPECT_EQ(request.peek_string(v1::RasterizeRequest::kRequestIdFieldNumber), "r-1");
  v1::RasterizeRequest out;
  ASSERT_TRUE(request.parse(1 << 20, &out).ok());
  EXPECT_EQ(out.width(), 640);
  EXPECT_EQ(out.height(), 480);
  EXPECT_EQ(out.request_id(), "r-1");
}

}  // namespace
}  // namespace topovox
