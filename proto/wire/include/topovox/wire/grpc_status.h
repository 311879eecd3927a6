// The one table between topovox status codes and gRPC status codes, with the names the server's
// log, the load generator's report and the CLI's messages give each code. It uses gRPC's status
// types only; no calls.
#pragma once

#include <grpcpp/support/status.h>

#include "topovox/status.h"

namespace topovox::wire {

// The server's translation of a core status: each core code to its gRPC code, the message kept
// (cut at kMaxStatusMessage, client_text.h).
grpc::Status to_grpc(const Status& status);

// The client's: the core code a gRPC code stands for; codes without one (UNAVAILABLE,
// UNIMPLEMENTED, ...) are kInternal.
StatusCode from_grpc(grpc::StatusCode code);

// "RESOURCE_EXHAUSTED": the code as gRPC spells it (the server's log and job records).
const char* grpc_code_name(grpc::StatusCode code);

// "ResourceExhausted": as Go's codes.Code.String() prints it (ghz-like load reports).
const char* grpc_code_go_name(grpc::StatusCode code);

// "over a server limit": what the code tells a client, for its error messages.
const char* grpc_code_meaning(grpc::StatusCode code);

}  // namespace topovox::wire
