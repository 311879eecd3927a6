// Comparing .vdb files byte for byte: OpenVDB writes a fresh UUID into every file's header.
#pragma once

#include <algorithm>
#include <cctype>
#include <string>

namespace topovox::test {

// `vdb` with its first UUID (36 characters, xxxxxxxx-xxxx-...) replaced by 'U's, so that two
// .vdb files of the same voxels compare equal.
inline std::string without_uuid(std::string vdb) {
  for (size_t at = 0; at + 36 <= vdb.size(); ++at)
    if (vdb[at + 8] == '-' && vdb[at + 13] == '-' && vdb[at + 18] == '-' && vdb[at + 23] == '-' &&
        std::all_of(vdb.begin() + long(at), vdb.begin() + long(at) + 8, ::isxdigit)) {
      vdb.replace(at, 36, 36, 'U');
      break;
    }
  return vdb;
}

}  // namespace topovox::test
