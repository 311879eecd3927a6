// The foam target's seeded points (paper section 5.1): a random point inside each voxel, and a
// random point on each face, shared by the two voxels of the face, so the voxel's six segments
// from its interior point to its face points form a target that stays connected across faces.
// Pure functions of (seed, lattice cell): identical for any tile, thread or engine.
#pragma once

#include <cstdint>

#include "topovox/scene.h"

namespace topovox::detail {

class FoamPoints {
 public:
  explicit FoamPoints(uint64_t seed) {
    for (uint64_t tag = 0; tag < 4; ++tag)
      key_[tag] = mix(seed ^ (0xD1B54A32D192ED03ull * (tag + 1)));
  }

  // The interior point of voxel v.
  void centre(const int64_t v[3], double p[3]) const {
    const uint64_t h = hash(v[0], v[1], v[2], 3);
    p[0] = double(v[0]) + unit(h);
    p[1] = double(v[1]) + unit(h >> 20);
    p[2] = double(v[2]) + unit(h >> 40);
  }
  // The point of voxel v's face on axis `a` at lattice plane v[a] + side (side 0 or 1); the
  // neighbour across that face computes the same point.
  void face(const int64_t v[3], int a, int side, double p[3]) const {
    int64_t f[3] = {v[0], v[1], v[2]};
    f[a] += side;
    const uint64_t h = hash(f[0], f[1], f[2], a);
    const int b = (a + 1) % 3, c = (a + 2) % 3;
    p[a] = double(f[a]);
    p[b] = double(f[b]) + unit(h);
    p[c] = double(f[c]) + unit(h >> 20);
  }

 private:
  static uint64_t mix(uint64_t x) {  // splitmix64 finalizer
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
  }
  // A random offset in (0.05, 0.95) on a 1/1024 lattice (exact in float for coordinates < 2^13).
  static double unit(uint64_t h) { return (51.0 + double(h % 922) + 0.5) / 1024.0; }
  // One finalizer over a seeded linear key of the cell (four times cheaper than chaining one per
  // coordinate). Two cells with equal keys would only share their offsets: the target stays a
  // valid foam target in every voxel whatever the points are.
  uint64_t hash(int64_t i, int64_t j, int64_t k, int tag) const {
    return mix(key_[tag] + uint64_t(i) * 0x9E3779B97F4A7C15ull +
               uint64_t(j) * 0xC2B2AE3D27D4EB4Full + uint64_t(k) * 0x165667B19E3779F9ull);
  }

  uint64_t key_[4];
};

// Whether one of voxel v's six foam segments (lattice space, with the grid's world transform
// `world`) meets the primitive.
template <typename Geometry>
bool foam_segments_meet(const Geometry& g, const FoamPoints& points, const Primitive& prim,
                        const int64_t v[3]) {
  struct Any final : LineHits {
    bool found = false;
    void hit(double, const Vec3d&) override { found = true; }
  } any;
  double c[3];
  points.centre(v, c);
  const Vec3d cw = g.world(c);
  for (int a = 0; a < 3 && !any.found; ++a)
    for (int side = 0; side <= 1 && !any.found; ++side) {
      double q[3];
      points.face(v, a, side, q);
      const Vec3d qw = g.world(q);
      prim.intersect(cw, {qw.x - cw.x, qw.y - cw.y, qw.z - cw.z}, 0, 1, any);
    }
  return any.found;
}

}  // namespace topovox::detail
