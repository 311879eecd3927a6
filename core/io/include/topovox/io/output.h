// Writing output files the way every topovox writer does (voxels, rasters, the CLI's
// --stats-json): a unique temporary file ".NAME.topovox-XXXXXX.tmp" beside NAME, created
// exclusively and never through a symbolic link, every write and the close checked, fsync()ed,
// then renamed over NAME. Readers of NAME see the previous file or the whole new one, never a part;
// a failed write leaves NAME as it was and removes its temporary.
//
// Durability: the file's data reaches the disk before the rename, so after a crash or power loss
// NAME is the old file or the complete new one, never a truncated one. The directory is not
// synced after the rename: a power loss right after a run may bring the old NAME back.
// A process killed while writing (SIGKILL, a crash) leaves its ".NAME.topovox-XXXXXX.tmp" behind;
// topovox never deletes such files itself, since it cannot prove that no other run is still
// writing one of them. They are safe to delete once no topovox run is writing NAME.
// A destination that exists and is not a regular file (/dev/null, a FIFO), or that is in /dev or
// /proc (/dev/stdout, /proc/self/fd/1), is written directly, with the same checks.
#pragma once

#include <string>
#include <string_view>

#include "topovox/status.h"

namespace topovox::io {

// Whether `path` can be written as above, decided without writing: kInvalidArgument naming the
// path when it is a directory, or its directory is missing, not a directory or not writable. A
// fast early check (a run can refuse before its work); the write itself checks again.
Status check_output_path(const std::string& path);

// Writes `contents` to `path` as described above. Throws Error naming the path: kInvalidArgument
// (a path that cannot be written), kResourceExhausted (disk full, quota, the file size limit:
// ENOSPC, EDQUOT, EFBIG), kInternal (any other I/O error). Thread-safe.
void write_file(const std::string& path, std::string_view contents);

}  // namespace topovox::io
