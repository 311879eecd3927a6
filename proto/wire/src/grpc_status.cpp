// The status table of grpc_status.h: one row per gRPC code.
#include "topovox/wire/grpc_status.h"

#include "topovox/wire/client_text.h"

namespace topovox::wire {

namespace {

struct CodeRow {
  grpc::StatusCode grpc;
  StatusCode core;
  const char* name;
  const char* go_name;
  const char* meaning;
};

constexpr CodeRow kRows[] = {
    {grpc::StatusCode::OK, StatusCode::kOk, "OK", "OK", "ok"},
    {grpc::StatusCode::CANCELLED, StatusCode::kCancelled, "CANCELLED", "Canceled",
     "the call was cancelled"},
    {grpc::StatusCode::UNKNOWN, StatusCode::kInternal, "UNKNOWN", "Unknown", "the server failed"},
    {grpc::StatusCode::INVALID_ARGUMENT, StatusCode::kInvalidArgument, "INVALID_ARGUMENT",
     "InvalidArgument", "the server rejected the request"},
    {grpc::StatusCode::DEADLINE_EXCEEDED, StatusCode::kDeadlineExceeded, "DEADLINE_EXCEEDED",
     "DeadlineExceeded", "the deadline passed"},
    {grpc::StatusCode::NOT_FOUND, StatusCode::kNotFound, "NOT_FOUND", "NotFound",
     "not found on the server"},
    {grpc::StatusCode::ALREADY_EXISTS, StatusCode::kInternal, "ALREADY_EXISTS", "AlreadyExists",
     "the server failed"},
    {grpc::StatusCode::PERMISSION_DENIED, StatusCode::kInvalidArgument, "PERMISSION_DENIED",
     "PermissionDenied", "the token is not allowed this call"},
    {grpc::StatusCode::RESOURCE_EXHAUSTED, StatusCode::kResourceExhausted, "RESOURCE_EXHAUSTED",
     "ResourceExhausted", "over a server limit"},
    {grpc::StatusCode::FAILED_PRECONDITION, StatusCode::kInternal, "FAILED_PRECONDITION",
     "FailedPrecondition", "the server failed"},
    {grpc::StatusCode::ABORTED, StatusCode::kInternal, "ABORTED", "Aborted", "the server failed"},
    {grpc::StatusCode::OUT_OF_RANGE, StatusCode::kInternal, "OUT_OF_RANGE", "OutOfRange",
     "the server failed"},
    {grpc::StatusCode::UNIMPLEMENTED, StatusCode::kInternal, "UNIMPLEMENTED", "Unimplemented",
     "the server does not implement this call"},
    {grpc::StatusCode::INTERNAL, StatusCode::kInternal, "INTERNAL", "Internal",
     "the server failed"},
    {grpc::StatusCode::UNAVAILABLE, StatusCode::kInternal, "UNAVAILABLE", "Unavailable",
     "the server is unavailable (not running, unreachable or draining)"},
    {grpc::StatusCode::DATA_LOSS, StatusCode::kInternal, "DATA_LOSS", "DataLoss",
     "the server failed"},
    {grpc::StatusCode::UNAUTHENTICATED, StatusCode::kInvalidArgument, "UNAUTHENTICATED",
     "Unauthenticated", "the server did not accept the call's credentials (--token-file)"},
};

// The row of `code`; a code outside gRPC's list reads as UNKNOWN.
const CodeRow& row(grpc::StatusCode code) {
  for (const CodeRow& r : kRows)
    if (r.grpc == code) return r;
  return kRows[2];
}

}  // namespace

grpc::Status to_grpc(const Status& status) {
  if (status.ok()) return grpc::Status::OK;
  // A core code's first row (INVALID_ARGUMENT before the credential codes that a client reads as
  // bad input); kInternal is INTERNAL (not one of its other rows).
  grpc::StatusCode code = grpc::StatusCode::INTERNAL;
  for (const CodeRow& r : kRows)
    if (r.core == status.code() && r.core != StatusCode::kInternal) {
      code = r.grpc;
      break;
    }
  // Every message is bounded here, whatever client strings a core message may quote.
  if (status.message().size() <= kMaxStatusMessage) return {code, status.message()};
  return {code, status.message().substr(0, kMaxStatusMessage - 3) + "..."};  // within the bound
}

StatusCode from_grpc(grpc::StatusCode code) {
  return row(code).core;
}

const char* grpc_code_name(grpc::StatusCode code) {
  return row(code).name;
}

const char* grpc_code_go_name(grpc::StatusCode code) {
  return row(code).go_name;
}

const char* grpc_code_meaning(grpc::StatusCode code) {
  return row(code).meaning;
}

}  // namespace topovox::wire
