// The job's tile stream: every pass's bins and solid tiles merged in z-y-x order.
#include "pipeline/tile_stream.h"

#include <tuple>
#include <utility>

namespace topovox::detail {

namespace {

bool yx_less(const std::array<int32_t, 3>& x, const std::array<int32_t, 3>& y) {
  return x[1] != y[1] ? x[1] < y[1] : x[0] < y[0];
}

bool zyx_less(const std::array<int32_t, 3>& x, const std::array<int32_t, 3>& y) {
  return std::tie(x[2], x[1], x[0]) < std::tie(y[2], y[1], y[0]);
}

}  // namespace

void PassTileCursor::fill_layer(int32_t z) {
  layer_.clear();
  layer_next_ = 0;
  std::vector<std::array<int32_t, 3>> coords;
  solid_->layer(z, coords);
  const TileBins& bins = *bins_;
  size_t c = 0;
  auto bin_in_layer = [&] { return bin_next_ < bins.size() && bins.tiles[bin_next_][2] == z; };
  while (c < coords.size() || bin_in_layer()) {
    if (bin_in_layer() && (c == coords.size() || !yx_less(coords[c], bins.tiles[bin_next_]))) {
      if (c < coords.size() && coords[c] == bins.tiles[bin_next_]) ++c;
      layer_.push_back({bins.tiles[bin_next_], int64_t(bin_next_)});
      ++bin_next_;
    } else {
      layer_.push_back({coords[c++], -1});
    }
  }
}

bool PassTileCursor::peek(std::array<int32_t, 3>& coord, int64_t& bin) {
  if (!solid_) {
    if (bin_next_ >= bins_->size()) return false;
    coord = bins_->tiles[bin_next_];
    bin = int64_t(bin_next_);
    return true;
  }
  while (layer_next_ >= layer_.size() && next_layer_ < solid_->layers()) fill_layer(next_layer_++);
  if (layer_next_ >= layer_.size()) return false;
  coord = layer_[layer_next_].coord;
  bin = layer_[layer_next_].bin;
  return true;
}

void PassTileCursor::advance() {
  if (!solid_)
    ++bin_next_;
  else
    ++layer_next_;
}

bool TileStream::next(TileRef& ref) {
  std::array<std::array<int32_t, 3>, kMaxPasses> coord{};
  std::array<int64_t, kMaxPasses> bin{};
  std::array<bool, kMaxPasses> has{};
  bool any = false;
  for (size_t i = 0; i < passes_.size(); ++i) {
    has[i] = passes_[i].peek(coord[i], bin[i]);
    if (has[i] && (!any || zyx_less(coord[i], ref.coord))) ref.coord = coord[i];
    any = any || has[i];
  }
  if (!any) return false;
  for (size_t i = 0; i < kMaxPasses; ++i) {
    const bool here = i < passes_.size() && has[i] && coord[i] == ref.coord;
    ref.passes[i] = here ? PassTile{true, bin[i]} : PassTile{};
    if (here) passes_[i].advance();
  }
  return true;
}

size_t TileStream::count(const CancelToken* cancel) const {
  TileStream walk = *this;
  TileRef ref;
  size_t n = 0;
  while (walk.next(ref)) {
    ++n;
    if (cancel && (n & 0xFFFF) == 0) cancel->check();
  }
  return n;
}

}  // namespace topovox::detail
