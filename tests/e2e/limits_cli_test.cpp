// The CLI on jobs too big for their memory budget: exit 3 naming memory_budget, never a crash or
// an absurd allocation first (the CLI runs under a 2 GB address-space limit here).
#include <gtest/gtest.h>

#include <string>

#include "support/run_cli.h"
#include "support/scratch_dir.h"

namespace {

using topovox::test::topovox;
using topovox::test::write_text;

class CliLimits : public ::testing::Test {
 protected:
  std::string path(const std::string& name) const { return dir_.file(name); }
  // The triangle: diagonal across the whole grid.
  std::string triangle() const {
    return write_text(path("t.off"), "OFF\n3 1 0\n0 0 0\n1 1 0\n0 1 1\n3 0 1 2\n");
  }
  topovox::test::ScratchDir dir_{"cli_limits"};
};

// One triangle at resolution 16382 with 8-voxel tiles crashed in the binning (a tile count past
// 32 bits); at the largest resolution it segfaulted after allocating gigabytes.
TEST_F(CliLimits, HugeTriangleJobsAreRefusedByTheMemoryBudget) {
  const std::string t = triangle();
  for (const std::string& grid :
       {std::string("-r 16382 --tile 8"), std::string("--resolution 1048574"),
        std::string("--voxel-size 1e-6 --origin 0 0 0 --dims 1048576 1048576 1048576")}) {
    const auto r =
        topovox("voxelize " + t + " " + grid + " --memory-budget 64 -o " + path("t.ijk"));
    EXPECT_EQ(r.code, 3) << grid << ": " << r.output;
    EXPECT_NE(r.output.find("memory_budget"), std::string::npos) << grid << ": " << r.output;
  }
}

}  // namespace
