// The remote CLI's files against a local run's: every output of `topovox voxelize FLAGS` run with
// each of several remote flag sets is compared byte for byte with the local run's.
#pragma once

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "support/run_cli.h"
#include "support/scratch_dir.h"

namespace topovox::test {

// Every output of each remote run (CLI `flags` + one of `remotes`) equals the local run's, byte
// for byte (OpenVDB's random header UUID aside). Outputs go to `dir`.
inline void expect_remote_files_equal_local(const std::string& dir, const std::string& flags,
                                            const std::vector<std::string>& remotes) {
  const std::vector<std::string> exts = {".ply", ".ijk", ".vox", ".vdb"};
  auto outputs = [&](const std::string& stem) {
    std::string outs;
    for (const std::string& ext : exts) outs += " -o " + dir + "/" + stem + ext;
    return outs;
  };
  const CmdRun local = shell(std::string(TOPOVOX_CLI) + " voxelize " + flags + outputs("local"));
  ASSERT_EQ(local.code, 0) << local.output;
  for (const std::string& remote : remotes) {
    const CmdRun r =
        shell(std::string(TOPOVOX_CLI) + " voxelize " + flags + outputs("remote") + remote);
    ASSERT_EQ(r.code, 0) << r.output;
    for (const std::string& ext : exts) {
      std::string a = read_text(dir + "/local" + ext), b = read_text(dir + "/remote" + ext);
      if (ext == ".vdb" && a.size() > 57 && b.size() > 57)
        for (size_t i = 21; i < 57; ++i) a[i] = b[i] = '-';
      EXPECT_FALSE(a.empty()) << ext;
      EXPECT_TRUE(a == b) << remote << ": " << ext << " differs from the local run's";
    }
  }
}

}  // namespace topovox::test
