// `topovox inspect MESH`: why a mesh does or does not bound a solid (topovox/mesh_report.h), as
// text or JSON, with a last line that says what to do.
#pragma once

#include <string>
#include <vector>

namespace topovox::cli {

// Runs the command on its arguments (after "inspect"). Returns 0 for a report, whatever the mesh's
// defects; throws Error for bad usage or input (kInvalidArgument naming the flag or the file) and
// limits (kResourceExhausted).
int run_inspect(const std::vector<std::string>& args);

}  // namespace topovox::cli
