// Writing output files the way every topovox writer does (voxels, rasters, the CLI's
// --stats-json): a unique temporary file ".NAME.topovox-XXXXXX.tmp" beside NAME, created
// exclusively and never through a symbolic link, every write and the close checked, then renamed
// over NAME. Readers of NAME see the previous file or the whole new one, never a part; a failed
// write leaves NAME as it was and removes its temporary.
//
// Durability: a run that returns has handed the whole file to the operating system, so a crash
// of the process or of topovox itself never leaves a partial NAME. Against a power loss or an
// operating system crash, ask for OutputOptions::sync (the command line's --sync): the file's
// data then reaches the disk before the rename, so NAME is the old file or the complete new one.
// It is off by default, as in most tools (cp, tar, OpenVDB's own writer): waiting for the disk
// cost more than the whole write of a .vdb of bunny00 at 2048 across (bench/results/
// issue14-export.md). Without it, ext4 in its default mode still writes a file replaced by a
// rename before the rename's journal commit (auto_da_alloc). The directory is never synced after
// the rename: a power loss right after a run may bring the old NAME back.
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

// How an output file is written (see Durability above).
struct OutputOptions {
  bool sync = false;  // fsync() the file before renaming it into place
};

// Whether `path` can be written as above, decided without writing: kInvalidArgument naming the
// path when it is a directory, or its directory is missing, not a directory or not writable. A
// fast early check (a run can refuse before its work); the write itself checks again.
Status check_output_path(const std::string& path);

// Writes `contents` to `path` as described above. Throws Error naming the path: kInvalidArgument
// (a path that cannot be written), kResourceExhausted (disk full, quota, the file size limit:
// ENOSPC, EDQUOT, EFBIG), kInternal (any other I/O error). Thread-safe.
void write_file(const std::string& path, std::string_view contents,
                const OutputOptions& options = {});

}  // namespace topovox::io
