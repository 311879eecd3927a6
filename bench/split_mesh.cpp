// topovox_split_mesh: splits every triangle 1-to-4 at its edge midpoints K times (the same
// surface, 4^K times the triangles) and writes a binary little-endian PLY, for scaling runs.
#include <algorithm>
#include <bit>
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <fstream>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <vector>

#include "topovox/io/mesh_io.h"

namespace {

static_assert(std::endian::native == std::endian::little,
              "the PLY is written with the host's byte order and says binary_little_endian");

constexpr const char* kUsage =
    "usage: topovox_split_mesh IN OUT.ply --times K\n"
    "  splits every triangle 1-to-4 by edge midpoints K times (K=2: 1-to-16); midpoints are\n"
    "  shared per edge, so a closed mesh stays closed\n";

// Largest triangle count we agree to produce: indices stay in uint32 with room to spare, and the
// output stays around 28 GB at worst (13 bytes per face, about 6 per vertex).
constexpr uint64_t kMaxTriangles = uint64_t{1} << 31;

// One 1-to-4 split: triangle (a,b,c) with midpoints ab, bc, ca becomes (a,ab,ca), (ab,b,bc),
// (ca,bc,c) and (ab,bc,ca), all with the input's orientation. The midpoint of an edge is created
// once, by whichever triangle meets the edge first, and found by the other through the hash map;
// (p+q)/2 in float is also symmetric in p and q, so even duplicated input vertices get one point.
void split_once(std::vector<float>& positions, std::vector<uint32_t>& triangles) {
  const size_t tri_count = triangles.size() / 3;
  std::unordered_map<uint64_t, uint32_t> midpoint_of_edge;
  midpoint_of_edge.reserve(tri_count * 3 / 2 + 16);  // a closed mesh has 3/2 edges per triangle
  positions.reserve(positions.size() + 3 * (tri_count * 3 / 2 + 16));
  auto midpoint = [&](uint32_t p, uint32_t q) -> uint32_t {
    const uint64_t key = p < q ? (uint64_t(p) << 32) | q : (uint64_t(q) << 32) | p;
    auto [it, inserted] = midpoint_of_edge.try_emplace(key, 0);
    if (inserted) {
      it->second = uint32_t(positions.size() / 3);
      for (size_t axis = 0; axis < 3; ++axis)
        positions.push_back((positions[3 * size_t(p) + axis] + positions[3 * size_t(q) + axis]) *
                            0.5f);
    }
    return it->second;
  };
  std::vector<uint32_t> split;
  split.reserve(triangles.size() * 4);
  for (size_t t = 0; t < tri_count; ++t) {
    const uint32_t a = triangles[3 * t], b = triangles[3 * t + 1], c = triangles[3 * t + 2];
    const uint32_t ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
    for (uint32_t v : {a, ab, ca, ab, b, bc, ca, bc, c, ab, bc, ca}) split.push_back(v);
  }
  triangles.swap(split);
}

void write_binary_ply(const std::string& path, const std::vector<float>& positions,
                      const std::vector<uint32_t>& triangles) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw std::runtime_error(path + ": cannot open for writing");
  const size_t vertex_count = positions.size() / 3, tri_count = triangles.size() / 3;
  out << "ply\nformat binary_little_endian 1.0\ncomment topovox_split_mesh\n"
      << "element vertex " << vertex_count << "\nproperty float x\nproperty float y\n"
      << "property float z\nelement face " << tri_count
      << "\nproperty list uchar uint vertex_indices\nend_header\n";
  out.write(reinterpret_cast<const char*>(positions.data()),
            std::streamsize(positions.size() * sizeof(float)));
  // Faces are 13 bytes (count + 3 indices): pack them in chunks rather than 4 writes per face.
  constexpr size_t kFaceBytes = 1 + 3 * sizeof(uint32_t), kChunk = 1 << 16;
  std::vector<char> buffer(kChunk * kFaceBytes);
  for (size_t first = 0; first < tri_count; first += kChunk) {
    const size_t n = std::min(kChunk, tri_count - first);
    for (size_t i = 0; i < n; ++i) {
      char* face = &buffer[i * kFaceBytes];
      face[0] = 3;
      std::memcpy(face + 1, &triangles[3 * (first + i)], 3 * sizeof(uint32_t));
    }
    out.write(buffer.data(), std::streamsize(n * kFaceBytes));
  }
  out.close();
  if (!out) throw std::runtime_error(path + ": write failed");
}

int run(int argc, char** argv) {
  std::vector<std::string> positional;
  int times = -1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--times" || a == "-k") {
      if (i + 1 >= argc) throw std::invalid_argument(a + ": needs a value");
      const std::string v = argv[++i];
      auto [p, ec] = std::from_chars(v.data(), v.data() + v.size(), times);
      if (ec != std::errc() || p != v.data() + v.size() || times < 0 || times > 15)
        throw std::invalid_argument(a + ": '" + v + "' is not an integer in [0, 15]");
    } else if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (!a.empty() && a[0] == '-') {
      throw std::invalid_argument("unknown option '" + a + "'");
    } else {
      positional.push_back(a);
    }
  }
  if (positional.size() != 2) throw std::invalid_argument("give IN and OUT.ply");
  if (times < 0) throw std::invalid_argument("--times K is required");

  topovox::Mesh mesh = topovox::io::load_mesh(positional[0]);
  std::vector<uint32_t> triangles = std::move(mesh.triangles);
  for (size_t q = 0; q < mesh.quad_count(); ++q) {  // 0-2 diagonal, as topovox's engines split
    const uint32_t* v = &mesh.quads[4 * q];
    for (uint32_t i : {v[0], v[1], v[2], v[0], v[2], v[3]}) triangles.push_back(i);
  }
  const uint64_t in_triangles = triangles.size() / 3;
  if ((in_triangles << (2 * times)) > kMaxTriangles)
    throw std::invalid_argument("--times " + std::to_string(times) + ": " +
                                std::to_string(in_triangles) + " triangles would become over " +
                                std::to_string(kMaxTriangles));
  for (int k = 0; k < times; ++k) split_once(mesh.positions, triangles);
  write_binary_ply(positional[1], mesh.positions, triangles);
  std::printf("topovox_split_mesh: %llu -> %zu triangles, %zu vertices -> %s\n",
              static_cast<unsigned long long>(in_triangles), triangles.size() / 3,
              mesh.positions.size() / 3, positional[1].c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "topovox_split_mesh: %s\n%s", e.what(), kUsage);
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "topovox_split_mesh: error: %s\n", e.what());
    return 4;
  }
}
