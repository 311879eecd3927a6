// The .vox palette: voxel colours quantized by median cut in Oklab (plus alpha), at most 255
// entries, deterministic; and the per-material palette of a set with material but no colour.
//
// Space: each RGBA8 colour is a point (L, a, b, alpha) with (L, a, b) Oklab of its linear sRGB
// and alpha in [0, 1]; distances are Euclidean there (Oklab's deltaE when alphas are equal).
// A set with at most 255 distinct colours gets exactly those colours (error 0). Otherwise median
// cut over the distinct colours weighted by their voxel counts: the box with the largest weighted
// squared error is split along its widest axis (largest weighted variance) where the halves'
// summed squared error is least, until there are 255 boxes; each box's entry is its weighted mean,
// rounded to RGBA8, and each colour takes its box's entry. Ties are broken by colour value, so the
// palette depends only on the multiset of colours, never on the order of voxels, tiles or threads.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <unordered_map>

#include "export_formats.h"

namespace topovox::io::detail {

namespace {

using Point = OklabAlpha;

double distance(const Point& a, const Point& b) {
  double d = 0;
  for (size_t c = 0; c < 4; ++c) d += (a[c] - b[c]) * (a[c] - b[c]);
  return std::sqrt(d);
}

struct Sample {
  uint32_t color;
  uint64_t count;
  Point point;
};

// A range of samples, with its weighted mean and squared error.
struct Box {
  size_t begin, end;
  Point mean{};
  double error = 0;   // weighted sum of squared distances to the mean
  size_t widest = 0;  // axis of the largest weighted variance
};

Box make_box(const std::vector<Sample>& samples, size_t begin, size_t end) {
  Box box{begin, end};
  double weight = 0;
  for (size_t i = begin; i < end; ++i) {
    weight += double(samples[i].count);
    for (size_t c = 0; c < 4; ++c) box.mean[c] += double(samples[i].count) * samples[i].point[c];
  }
  for (double& c : box.mean) c /= weight;
  Point spread{};
  for (size_t i = begin; i < end; ++i)
    for (size_t c = 0; c < 4; ++c) {
      const double d = samples[i].point[c] - box.mean[c];
      spread[c] += double(samples[i].count) * d * d;
    }
  box.error = spread[0] + spread[1] + spread[2] + spread[3];
  box.widest = size_t(std::max_element(spread.begin(), spread.end()) - spread.begin());
  return box;
}

// Splits `box` (two or more samples) along its widest axis where the two halves' summed squared
// error is least (variance-minimizing, better than the median for skewed boxes).
std::pair<Box, Box> split(std::vector<Sample>& samples, const Box& box) {
  const size_t axis = box.widest;
  std::sort(samples.begin() + ptrdiff_t(box.begin), samples.begin() + ptrdiff_t(box.end),
            [axis](const Sample& a, const Sample& b) {
              if (a.point[axis] != b.point[axis]) return a.point[axis] < b.point[axis];
              return a.color < b.color;
            });
  // Squared error of a part from its weight w, weighted sum s and weighted sum of squares q:
  // q - |s|^2 / w over the four axes.
  struct Moments {
    double w = 0, q = 0;
    Point s{};
    void add(const Sample& x, double sign) {
      const double weight = sign * double(x.count);
      w += weight;
      for (size_t c = 0; c < 4; ++c) {
        s[c] += weight * x.point[c];
        q += weight * x.point[c] * x.point[c];
      }
    }
    double error() const { return q - (s[0] * s[0] + s[1] * s[1] + s[2] * s[2] + s[3] * s[3]) / w; }
  };
  Moments low, high;
  for (size_t i = box.begin; i < box.end; ++i) high.add(samples[i], 1);
  size_t cut = box.begin + 1;
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = box.begin; i + 1 < box.end; ++i) {
    low.add(samples[i], 1);
    high.add(samples[i], -1);
    const double e = low.error() + high.error();
    if (e < best) {  // strict: the first of equal cuts, so that ties stay deterministic
      best = e;
      cut = i + 1;
    }
  }
  return {make_box(samples, box.begin, cut), make_box(samples, cut, box.end)};
}

}  // namespace

VoxPalette quantize_palette(const std::unordered_map<uint32_t, uint64_t>& histogram,
                            size_t max_entries) {
  std::vector<Sample> samples;
  samples.reserve(histogram.size());
  for (const auto& [color, count] : histogram) samples.push_back({color, count, {}});
  std::sort(samples.begin(), samples.end(),
            [](const Sample& a, const Sample& b) { return a.color < b.color; });
  VoxPalette palette;
  if (samples.empty()) return palette;
  if (samples.size() <= max_entries) {  // exact: every colour its own entry
    for (const Sample& s : samples) {
      palette.entry_of.emplace(s.color, uint8_t(palette.colors.size()));
      palette.colors.push_back(s.color);
    }
    return palette;
  }
  for (Sample& s : samples) s.point = oklab_of(s.color);

  std::vector<Box> boxes = {make_box(samples, 0, samples.size())};
  while (boxes.size() < max_entries) {
    size_t worst = boxes.size();
    for (size_t b = 0; b < boxes.size(); ++b)
      if (boxes[b].end - boxes[b].begin > 1 &&
          (worst == boxes.size() || boxes[b].error > boxes[worst].error))
        worst = b;
    if (worst == boxes.size()) break;  // every box holds one colour
    auto [low, high] = split(samples, boxes[worst]);
    boxes[worst] = low;
    boxes.push_back(high);
  }

  uint64_t voxels = 0;
  double error_sum = 0;
  for (const Box& box : boxes) {
    const uint32_t entry = rgba8_of_oklab(box.mean);
    const Point held = oklab_of(entry);  // the error of what the file holds, after rounding
    for (size_t i = box.begin; i < box.end; ++i) {
      palette.entry_of.emplace(samples[i].color, uint8_t(palette.colors.size()));
      const double e = distance(samples[i].point, held);
      error_sum += e * double(samples[i].count);
      voxels += samples[i].count;
      palette.max_error = std::max(palette.max_error, e);
    }
    palette.colors.push_back(entry);
  }
  palette.mean_error = error_sum / double(voxels);
  return palette;
}

VoxPalette material_palette(const std::unordered_map<uint32_t, uint64_t>& materials,
                            size_t max_entries) {
  std::vector<uint32_t> ids;
  ids.reserve(materials.size());
  for (const auto& [id, count] : materials) ids.push_back(id);
  std::sort(ids.begin(), ids.end());
  VoxPalette palette;
  for (size_t e = 0; e < std::min(ids.size(), max_entries); ++e)
    palette.colors.push_back(label_color(ids[e]));
  // More materials than entries share them in turn (documented in voxel_io.h).
  for (size_t r = 0; r < ids.size(); ++r)
    palette.entry_of.emplace(ids[r], uint8_t(r % max_entries));
  return palette;
}

}  // namespace topovox::io::detail
