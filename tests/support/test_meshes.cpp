// Procedural and real test meshes, and random poses.
#include "support/test_meshes.h"

#include <cmath>
#include <numbers>

#include "topovox/io/mesh_io.h"

namespace topovox::test {

namespace {

uint32_t add_vertex(Mesh& m, double x, double y, double z) {
  m.positions.push_back(float(x));
  m.positions.push_back(float(y));
  m.positions.push_back(float(z));
  return uint32_t(m.vertex_count() - 1);
}

void add_triangle(Mesh& m, uint32_t a, uint32_t b, uint32_t c) {
  m.triangles.insert(m.triangles.end(), {a, b, c});
}

}  // namespace

Mesh make_sphere(double r, Vec3d c, int slices, int stacks) {
  Mesh m;
  m.name = "sphere";
  const double pi = std::numbers::pi;
  const uint32_t top = add_vertex(m, c.x, c.y, c.z + r);
  for (int i = 1; i < stacks; ++i) {
    const double phi = pi * i / stacks;
    for (int j = 0; j < slices; ++j) {
      const double th = 2 * pi * j / slices;
      add_vertex(m, c.x + r * std::sin(phi) * std::cos(th), c.y + r * std::sin(phi) * std::sin(th),
                 c.z + r * std::cos(phi));
    }
  }
  const uint32_t bottom = add_vertex(m, c.x, c.y, c.z - r);
  auto ring = [&](int i, int j) { return uint32_t(1 + (i - 1) * slices + (j % slices)); };
  for (int j = 0; j < slices; ++j) add_triangle(m, top, ring(1, j), ring(1, j + 1));
  for (int i = 1; i + 1 < stacks; ++i) {
    for (int j = 0; j < slices; ++j) {
      add_triangle(m, ring(i, j), ring(i + 1, j), ring(i + 1, j + 1));
      add_triangle(m, ring(i, j), ring(i + 1, j + 1), ring(i, j + 1));
    }
  }
  for (int j = 0; j < slices; ++j)
    add_triangle(m, bottom, ring(stacks - 1, j + 1), ring(stacks - 1, j));
  return m;
}

Mesh make_torus(double R, double r, Vec3d c, int major_segments, int minor_segments) {
  Mesh m;
  m.name = "torus";
  const double pi = std::numbers::pi;
  for (int i = 0; i < major_segments; ++i) {
    const double u = 2 * pi * i / major_segments;
    for (int j = 0; j < minor_segments; ++j) {
      const double v = 2 * pi * j / minor_segments;
      add_vertex(m, c.x + (R + r * std::cos(v)) * std::cos(u),
                 c.y + (R + r * std::cos(v)) * std::sin(u), c.z + r * std::sin(v));
    }
  }
  auto idx = [&](int i, int j) {
    return uint32_t((i % major_segments) * minor_segments + (j % minor_segments));
  };
  for (int i = 0; i < major_segments; ++i) {
    for (int j = 0; j < minor_segments; ++j) {
      add_triangle(m, idx(i, j), idx(i + 1, j), idx(i + 1, j + 1));
      add_triangle(m, idx(i, j), idx(i + 1, j + 1), idx(i, j + 1));
    }
  }
  return m;
}

Mesh make_box(Vec3d lo, Vec3d hi) {
  Mesh m;
  m.name = "box";
  for (int i = 0; i < 8; ++i)
    add_vertex(m, (i & 1) ? hi.x : lo.x, (i & 2) ? hi.y : lo.y, (i & 4) ? hi.z : lo.z);
  const uint32_t f[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                            {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : f) {
    add_triangle(m, q[0], q[1], q[2]);
    add_triangle(m, q[0], q[2], q[3]);
  }
  return m;
}

Mesh make_octahedron(double r, Vec3d c) {
  Mesh m;
  m.name = "octahedron";
  add_vertex(m, c.x + r, c.y, c.z);
  add_vertex(m, c.x - r, c.y, c.z);
  add_vertex(m, c.x, c.y + r, c.z);
  add_vertex(m, c.x, c.y - r, c.z);
  add_vertex(m, c.x, c.y, c.z + r);
  add_vertex(m, c.x, c.y, c.z - r);
  const uint32_t f[8][3] = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                            {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  for (const auto& t : f) add_triangle(m, t[0], t[1], t[2]);
  return m;
}

Mesh make_triangle(Vec3d a, Vec3d b, Vec3d c) {
  Mesh m;
  m.name = "triangle";
  for (const Vec3d& p : {a, b, c}) {
    m.positions.push_back(float(p.x));
    m.positions.push_back(float(p.y));
    m.positions.push_back(float(p.z));
  }
  m.triangles = {0, 1, 2};
  return m;
}

Mesh make_plane(Vec3d centre, Vec3d n, double h) {
  const double len = std::sqrt(n.x * n.x + n.y * n.y + n.z * n.z);
  n = {n.x / len, n.y / len, n.z / len};
  // Two tangents orthogonal to n.
  Vec3d a = std::fabs(n.x) < 0.9 ? Vec3d{1, 0, 0} : Vec3d{0, 1, 0};
  Vec3d t1{n.y * a.z - n.z * a.y, n.z * a.x - n.x * a.z, n.x * a.y - n.y * a.x};
  const double l1 = std::sqrt(t1.x * t1.x + t1.y * t1.y + t1.z * t1.z);
  t1 = {t1.x / l1, t1.y / l1, t1.z / l1};
  const Vec3d t2{n.y * t1.z - n.z * t1.y, n.z * t1.x - n.x * t1.z, n.x * t1.y - n.y * t1.x};
  Mesh m;
  m.name = "plane";
  for (int i = 0; i < 4; ++i) {
    const double s = (i == 0 || i == 3) ? -h : h, t = (i < 2) ? -h : h;
    add_vertex(m, centre.x + s * t1.x + t * t2.x, centre.y + s * t1.y + t * t2.y,
               centre.z + s * t1.z + t * t2.z);
  }
  add_triangle(m, 0, 1, 2);
  add_triangle(m, 0, 2, 3);
  return m;
}

std::string testdata_path(const std::string& file) {
  return std::string(TOPOVOX_TESTDATA_DIR) + "/" + file;
}

Mesh load_cgal_mesh(const std::string& name) {
  return io::load_mesh(testdata_path(name + ".off"));
}

void rotate(Mesh& mesh, double ax, double ay, double az) {
  const Box3d b = referenced_bounds(mesh);
  const Vec3d c{0.5 * (b.lo.x + b.hi.x), 0.5 * (b.lo.y + b.hi.y), 0.5 * (b.lo.z + b.hi.z)};
  const double ca = std::cos(ax), sa = std::sin(ax), cb = std::cos(ay), sb = std::sin(ay),
               cc = std::cos(az), sc = std::sin(az);
  // R = Rz * Ry * Rx
  const double r[3][3] = {{cc * cb, cc * sb * sa - sc * ca, cc * sb * ca + sc * sa},
                          {sc * cb, sc * sb * sa + cc * ca, sc * sb * ca - cc * sa},
                          {-sb, cb * sa, cb * ca}};
  for (size_t i = 0; i < mesh.vertex_count(); ++i) {
    const double p[3] = {mesh.positions[3 * i] - c.x, mesh.positions[3 * i + 1] - c.y,
                         mesh.positions[3 * i + 2] - c.z};
    for (int a = 0; a < 3; ++a)
      mesh.positions[3 * i + a] = float(c[a] + r[a][0] * p[0] + r[a][1] * p[1] + r[a][2] * p[2]);
  }
}

void random_pose(Mesh& mesh, std::mt19937& rng) {
  std::uniform_real_distribution<double> angle(0, 2 * std::numbers::pi), shift(-0.37, 0.37);
  rotate(mesh, angle(rng), angle(rng), angle(rng));
  const double dx = shift(rng), dy = shift(rng), dz = shift(rng);
  for (size_t i = 0; i < mesh.vertex_count(); ++i) {
    mesh.positions[3 * i] += float(dx);
    mesh.positions[3 * i + 1] += float(dy);
    mesh.positions[3 * i + 2] += float(dz);
  }
}

Mesh merge(const std::vector<Mesh>& parts) {
  Mesh m;
  m.name = "merged";
  for (const Mesh& p : parts) {
    const uint32_t base = uint32_t(m.vertex_count());
    m.positions.insert(m.positions.end(), p.positions.begin(), p.positions.end());
    for (uint32_t i : p.triangles) m.triangles.push_back(base + i);
    for (uint32_t i : p.quads) m.quads.push_back(base + i);
  }
  return m;
}

Grid unit_grid(int64_t n) {
  return unit_grid(n, n, n);
}

Grid unit_grid(int64_t nx, int64_t ny, int64_t nz) {
  Grid g;
  g.origin = {0, 0, 0};
  g.voxel_size = 1;
  g.dims = {nx, ny, nz};
  return g;
}

namespace {

Grid grid_around(const Box3d& bounds, int resolution, int padding) {
  GridSpec spec;
  spec.resolution = resolution;
  spec.padding = padding;
  return make_grid(spec, bounds);
}

}  // namespace

Grid grid_for(const Mesh& mesh, int resolution, int padding) {
  return grid_around(referenced_bounds(mesh), resolution, padding);
}

Grid grid_for(const Scene& scene, int resolution, int padding) {
  return grid_around(scene_bounds(scene), resolution, padding);
}

}  // namespace topovox::test
