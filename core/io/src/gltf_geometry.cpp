// The glTF reader's copy of accessor data into the flat Mesh (gltf_parts.h): positions through
// the node's world transform, UVs and colours decoded from their component types, triangles
// from the primitive's mode with every index checked; blocks of elements in parallel.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <cstring>
#include <limits>

#include "gltf_parts.h"
#include "topovox/status.h"

namespace topovox::io::detail {

namespace {

constexpr uint64_t kGrain = 1 << 14;

// fn(first, last) over [0, n) in blocks, on oneTBB.
template <typename Fn>
void in_blocks(uint64_t n, Fn&& fn) {
  tbb::parallel_for(tbb::blocked_range<uint64_t>(0, n, kGrain),
                    [&](const tbb::blocked_range<uint64_t>& r) { fn(r.begin(), r.end()); });
}

template <typename T>
T load(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

// Component c of element i as a float: floats as they are, normalized unsigned integers over
// their range (the only other types the reader lets through for UVs and colours).
float component(const GltfAccessor& a, uint64_t i, uint32_t c) {
  const uint8_t* p = a.data + i * a.stride;
  switch (a.component) {
    case GltfComponent::kUnsignedByte:
      return float(p[c]) / 255.0f;
    case GltfComponent::kUnsignedShort:
      return float(load<uint16_t>(p + 2 * c)) / 65535.0f;
    default:
      return load<float>(p + 4 * c);
  }
}

// The corner indices of a primitive: its indices accessor, else 0, 1, 2, ...
template <typename T>
struct Corners {
  const GltfAccessor* indices;
  uint64_t operator()(uint64_t k) const {
    return indices ? uint64_t(load<T>(indices->data + k * indices->stride)) : k;
  }
};

// Triangle t's corners in Assimp's order for the mode (strips alternate to keep the winding).
template <typename T>
std::array<uint64_t, 3> triangle(GltfMode mode, const Corners<T>& at, uint64_t t) {
  switch (mode) {
    case GltfMode::kTriangleStrip:
      return t % 2 ? std::array{at(t + 1), at(t), at(t + 2)}
                   : std::array{at(t), at(t + 1), at(t + 2)};
    case GltfMode::kTriangleFan:
      return {at(0), at(t + 1), at(t + 2)};
    default:
      return {at(3 * t), at(3 * t + 1), at(3 * t + 2)};
  }
}

template <typename T>
void write_triangles(const std::string& path, const GltfPrimitive& p, uint32_t base,
                     uint32_t* out) {
  const Corners<T> at{p.indices ? &*p.indices : nullptr};
  const uint64_t vertices = p.positions.count;
  std::atomic<uint64_t> first_bad{std::numeric_limits<uint64_t>::max()};
  in_blocks(p.triangles, [&](uint64_t first, uint64_t last) {
    for (uint64_t t = first; t < last; ++t) {
      const std::array<uint64_t, 3> c = triangle(p.mode, at, t);
      if (c[0] >= vertices || c[1] >= vertices || c[2] >= vertices) {
        uint64_t seen = first_bad.load();
        while (t < seen && !first_bad.compare_exchange_weak(seen, t)) {
        }
        return;
      }
      for (int k = 0; k < 3; ++k) out[3 * t + uint64_t(k)] = base + uint32_t(c[size_t(k)]);
    }
  });
  const uint64_t bad = first_bad.load();
  if (bad == std::numeric_limits<uint64_t>::max()) return;
  const std::array<uint64_t, 3> c = triangle(p.mode, at, bad);
  gltf_refuse(path,
              p.indices ? "accessors[" + std::to_string(p.indices->index) + "]"
                        : p.where + ".attributes.POSITION",
              "triangle " + std::to_string(bad) + " of " + p.where + " has corners " +
                  std::to_string(c[0]) + ", " + std::to_string(c[1]) + ", " + std::to_string(c[2]) +
                  ", not all below its " + std::to_string(vertices) + " vertices");
}

}  // namespace

uint64_t gltf_triangle_count(GltfMode mode, uint64_t corners) {
  switch (mode) {
    case GltfMode::kTriangles:
      return corners / 3;  // a partial last triangle is dropped, as Assimp does
    case GltfMode::kTriangleStrip:
    case GltfMode::kTriangleFan:
      return corners >= 3 ? corners - 2 : 0;
    default:
      return 0;
  }
}

uint64_t gltf_skipped_count(GltfMode mode, uint64_t corners) {
  switch (mode) {
    case GltfMode::kPoints:
      return corners;
    case GltfMode::kLines:
      return corners / 2;
    case GltfMode::kLineLoop:
      return corners >= 2 ? corners : 0;
    case GltfMode::kLineStrip:
      return corners >= 2 ? corners - 1 : 0;
    default:
      return 0;
  }
}

void gltf_write_positions(const GltfPrimitive& p, const GltfTransform& m, float* out) {
  const GltfAccessor& a = p.positions;
  if (m == kGltfIdentity) {  // the float bits as they are: what Assimp's identity gives
    in_blocks(a.count, [&](uint64_t first, uint64_t last) {
      if (a.stride == 12) {
        std::memcpy(out + 3 * first, a.data + 12 * first, 12 * (last - first));
        return;
      }
      for (uint64_t i = first; i < last; ++i) std::memcpy(out + 3 * i, a.data + i * a.stride, 12);
    });
    return;
  }
  in_blocks(a.count, [&](uint64_t first, uint64_t last) {
    for (uint64_t i = first; i < last; ++i) {
      float v[3];
      std::memcpy(v, a.data + i * a.stride, 12);
      const double x = v[0], y = v[1], z = v[2];
      for (int r = 0; r < 3; ++r)
        out[3 * i + uint64_t(r)] = float(m[size_t(4 * r)] * x + m[size_t(4 * r + 1)] * y +
                                         m[size_t(4 * r + 2)] * z + m[size_t(4 * r + 3)]);
    }
  });
}

void gltf_write_uvs(const GltfPrimitive& p, float* out) {
  const GltfAccessor& a = *p.uvs;
  in_blocks(a.count, [&](uint64_t first, uint64_t last) {
    for (uint64_t i = first; i < last; ++i) {
      out[2 * i] = component(a, i, 0);
      out[2 * i + 1] = component(a, i, 1);
    }
  });
}

void gltf_write_colors(const GltfPrimitive& p, float* out) {
  const GltfAccessor& a = *p.colors;
  in_blocks(a.count, [&](uint64_t first, uint64_t last) {
    for (uint64_t i = first; i < last; ++i)
      for (uint32_t c = 0; c < 4; ++c)
        out[4 * i + c] = c < a.components ? component(a, i, c) : 1.0f;  // VEC3: opaque
  });
}

void gltf_write_triangles(const std::string& path, const GltfPrimitive& p, uint32_t base,
                          uint32_t* out) {
  if (!p.indices) return write_triangles<uint32_t>(path, p, base, out);
  switch (p.indices->component) {
    case GltfComponent::kUnsignedByte:
      return write_triangles<uint8_t>(path, p, base, out);
    case GltfComponent::kUnsignedShort:
      return write_triangles<uint16_t>(path, p, base, out);
    default:
      return write_triangles<uint32_t>(path, p, base, out);
  }
}

}  // namespace topovox::io::detail
