// The .binvox writer (Patrick Min's binvox format), computed sparsely from the bricks.
//
// Conventions (the reader in read_voxels.cpp uses the same ones):
//   - The binvox grid is cubic: D = max(dims). Voxels beyond the topovox grid's dims are empty.
//   - Header: "#binvox 1\ndim D D D\ntranslate tx ty tz\nscale s\ndata\n" with translate = the
//     grid origin (world position of the min corner of voxel (0,0,0)) and scale = D * voxel_size
//     (the world length of the cube's edge), so voxel (i,j,k)'s min corner is at
//     translate + (i,j,k) / D * scale, exactly as binvox normalises coordinates.
//   - Topovox (i,j,k) is binvox (x,y,z) with no axis swap; the data is linearised the binvox way,
//     index = x * D * D + z * D + y (y fastest, then z, then x). Viewers that take binvox's y as
//     "up" therefore show topovox's j axis up.
//   - Data: (value, count) byte pairs, value 0 or 1, count 1..255, covering all D^3 voxels. Since
//     even empty space costs 2 bytes per 255 voxels, D is limited to kMaxBinvoxDim (8192).
// Nothing of size D^3 is ever allocated: runs of zeros are emitted between the occupied voxels,
// which are produced in increasing binvox index order straight from the bricks.
#include <algorithm>
#include <array>
#include <cstdio>

#include "export_formats.h"

namespace topovox::io::detail {

namespace {

// 2 * 8192^3 / 255 bytes = 4.2 GB of runs at the least.
constexpr uint64_t kMaxBinvoxDim = 8192;

// Run-length encoder over the binvox voxel sequence; merges adjacent equal runs and splits them
// into counts of at most 255.
class BinvoxRuns {
 public:
  explicit BinvoxRuns(OutputFile& out) : out_(out) {
    for (size_t i = 0; i < kZeroBlock; ++i) zero_pairs_[i] = i % 2 ? 255 : 0;
  }

  void add(uint8_t value, uint64_t count) {
    if (count == 0) return;
    if (value != value_) {
      flush();
      value_ = value;
    }
    count_ += count;
  }

  void flush() {
    if (value_ == 0) {
      // Long empty stretches (most of a sparse grid) are written in big ready-made blocks.
      constexpr uint64_t kBlockPairs = kZeroBlock / 2;
      while (count_ >= kBlockPairs * 255) {
        out_.write(zero_pairs_.data(), zero_pairs_.size());
        count_ -= kBlockPairs * 255;
      }
    }
    while (count_ >= 255) {
      const uint8_t pair[2] = {value_, 255};
      out_.write(pair, 2);
      count_ -= 255;
    }
    if (count_ > 0) {
      const uint8_t pair[2] = {value_, uint8_t(count_)};
      out_.write(pair, 2);
      count_ = 0;
    }
  }

 private:
  static constexpr size_t kZeroBlock = 1 << 16;
  OutputFile& out_;
  std::array<uint8_t, kZeroBlock> zero_pairs_;
  uint8_t value_ = 0;
  uint64_t count_ = 0;
};

}  // namespace

void write_binvox(OutputFile& out, const VoxelSet& voxels) {
  const Grid& g = voxels.grid();
  const uint64_t dim = uint64_t(std::max({g.dims[0], g.dims[1], g.dims[2]}));
  // Even an empty grid costs 2 bytes per 255 voxels of D^3: refuse what would not finish.
  if (dim > kMaxBinvoxDim)
    throw Error(StatusCode::kResourceExhausted,
                out.path() + ": binvox grid of dim " + std::to_string(dim) + " exceeds " +
                    std::to_string(kMaxBinvoxDim) + " (the format is dense: at least " +
                    std::to_string(dim * dim / 255 * dim * 2 >> 30) + " GiB)");
  char header[256];
  const int n =
      std::snprintf(header, sizeof header,
                    "#binvox 1\ndim %llu %llu %llu\ntranslate %.17g %.17g %.17g\nscale "
                    "%.17g\ndata\n",
                    static_cast<unsigned long long>(dim), static_cast<unsigned long long>(dim),
                    static_cast<unsigned long long>(dim), g.origin.x, g.origin.y, g.origin.z,
                    double(dim) * g.voxel_size);
  out.write(header, size_t(n));

  // Bricks in binvox order: brick x, then brick z, then brick y. Within one brick-x slab, local x
  // is the slowest varying coordinate, then (brick z, local z), then (brick y, local y).
  // Pointers into the set (no copy of the bricks); a repeated coordinate is refused.
  std::vector<const Brick*> order = bricks_in_order(voxels, out.path());
  std::sort(order.begin(), order.end(), [](const Brick* a, const Brick* b) {
    if (a->coord.x != b->coord.x) return a->coord.x < b->coord.x;
    if (a->coord.z != b->coord.z) return a->coord.z < b->coord.z;
    return a->coord.y < b->coord.y;
  });
  const auto bricks = [&order](size_t at) -> const Brick& { return *order[at]; };

  BinvoxRuns runs(out);
  uint64_t next = 0;                                   // first binvox index not yet encoded
  constexpr uint64_t kColumn = 0x0101010101010101ull;  // bits (0, ly) for ly = 0..7
  for (size_t slab = 0; slab < order.size();) {
    size_t slab_end = slab;
    while (slab_end < order.size() && bricks(slab_end).coord.x == bricks(slab).coord.x) ++slab_end;
    for (int lx = 0; lx < kBrickSize; ++lx) {
      const uint64_t x = uint64_t(bricks(slab).coord.x) * kBrickSize + uint64_t(lx);
      for (size_t column = slab; column < slab_end;) {
        size_t column_end = column;
        while (column_end < slab_end && bricks(column_end).coord.z == bricks(column).coord.z)
          ++column_end;
        for (int lz = 0; lz < kBrickSize; ++lz) {
          const uint64_t z = uint64_t(bricks(column).coord.z) * kBrickSize + uint64_t(lz);
          const uint64_t row = (x * dim + z) * dim;
          for (size_t b = column; b < column_end; ++b) {
            uint64_t bits = (bricks(b).mask[size_t(lz)] >> lx) & kColumn;
            const uint64_t y0 = uint64_t(bricks(b).coord.y) * kBrickSize;
            while (bits) {
              const uint64_t index = row + y0 + uint64_t(std::countr_zero(bits) >> 3);
              bits &= bits - 1;
              runs.add(0, index - next);
              runs.add(1, 1);
              next = index + 1;
            }
          }
        }
        column = column_end;
      }
    }
    slab = slab_end;
  }
  runs.add(0, dim * dim * dim - next);
  runs.flush();
}

}  // namespace topovox::io::detail
