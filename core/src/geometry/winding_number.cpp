// The fast generalized winding number: a tree over triangles with order-1/2 Taylor expansions of
// the solid-angle kernel at its nodes, exact van Oosterom-Strackee solid angles near the query.
#include "topovox/winding.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "pipeline/saturating.h"

namespace topovox {

namespace {

constexpr uint32_t kLeafTriangles = 8;
constexpr double kInvFourPi = 0.25 / std::numbers::pi;
// Below this many triangles a subtree is built on the calling thread.
constexpr uint32_t kSerialBuild = 8192;

using Vec = std::array<double, 3>;

Vec sub(const double* a, const double* b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
double dot(const Vec& a, const Vec& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
Vec cross(const Vec& a, const Vec& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double norm(const Vec& a) {
  return std::sqrt(dot(a, a));
}

// The solid angle of triangle (A, B, C) at q over 4 pi; sets on_surface (and returns 0) when q lies
// in the triangle's plane inside or on it, where the angle jumps by 2 pi and its sign is noise.
double solid_angle_winding(const double* A, const double* B, const double* C, const double* q,
                           bool& on_surface) {
  const Vec a = sub(A, q), b = sub(B, q), c = sub(C, q);
  const double la = norm(a), lb = norm(b), lc = norm(c);
  const double det = dot(a, cross(b, c));
  const double den = la * lb * lc + dot(a, b) * lc + dot(a, c) * lb + dot(b, c) * la;
  // In the plane, den < 0 inside the triangle (angle 2 pi), 0 on an edge, > 0 outside.
  const double scale = 1e-12 * la * lb * lc;
  if (std::fabs(det) <= scale && den <= scale) {
    on_surface = true;
    return 0;
  }
  return 2 * std::atan2(det, den) * kInvFourPi;
}

// Order-2 moments use N_ijk = sum over triangles of a_i * (second moment about p)_jk / area, stored
// for j <= k: pairs (0,0) (0,1) (0,2) (1,1) (1,2) (2,2).
constexpr int kPair[3][3] = {{0, 1, 2}, {1, 3, 4}, {2, 4, 5}};

// A node in two parts, each in its own array (same index): what the traversal reads at every node
// it visits, and the moments, read only where the node is replaced by its expansion. Most visited
// nodes are opened, so the traversal streams through 48 bytes a node rather than 296. Both are
// trivial types, allocated uninitialized: each node is set where it is built, on the thread that
// builds it (the first touch of its pages is parallel too).
struct NodeBounds {
  Vec p;                  // expansion centre: area-weighted centroid
  double radius;          // every triangle of the node lies within radius of p
  uint32_t first, count;  // the node's triangles [first, first + count)
  uint32_t right;         // inner nodes: the right child (the left one follows the node)
  bool leaf() const { return right == 0; }
};
struct NodeMoments {
  Vec area;         // sum of area vectors a = area * unit normal
  double abs_area;  // sum of areas
  double m1[3][3];  // m1[j][i] = sum (centroid - p)_j * a_i
  double m2[3][6];  // m2[i][pair(j,k)] = N_ijk
};
constexpr size_t kNodeBytes = sizeof(NodeBounds) + sizeof(NodeMoments);

// Nodes of the subtree over m triangles: fixed by m, so every subtree's place in the preorder
// array is known before it is built and parallel building needs no allocation order.
uint64_t subtree_nodes(uint64_t m) {
  if (m <= kLeafTriangles) return 1;
  return 1 + subtree_nodes(m / 2) + subtree_nodes(m - m / 2);
}

}  // namespace

struct WindingNumber::Tree {
  WindingNumberOptions options;
  size_t triangle_count = 0, node_count = 0;
  std::unique_ptr<double[]> corners;  // 9 doubles per triangle, in tree order
  std::unique_ptr<NodeBounds[]> bounds;
  std::unique_ptr<NodeMoments[]> moments;

  const double* corner(uint32_t t, int v) const { return &corners[9 * size_t(t) + 3 * size_t(v)]; }
  // The input being sorted into the tree: triangle order[i] (an index into kept) goes to
  // position i.
  struct Input {
    std::span<const double> xyz;
    std::span<const uint32_t> triangles;
    std::vector<uint32_t> kept, order;
    std::vector<Vec> centroid;
    const CancelToken* cancel;
  };
  void build(uint32_t node, uint32_t first, uint32_t count, Input& in);
  void leaf_moments(NodeBounds& b, NodeMoments& n) const;
  void merge_moments(uint32_t node) const;
  double farthest_corner(uint32_t node, const double* p, double best) const;
  double far_field(const NodeBounds& b, const NodeMoments& n, const Vec& R, double D2,
                   double& bound) const;
};

void WindingNumber::Tree::leaf_moments(NodeBounds& b, NodeMoments& n) const {
  double total = 0;
  Vec weighted{};
  for (uint32_t t = b.first; t < b.first + b.count; ++t) {
    const Vec e1 = sub(corner(t, 1), corner(t, 0)), e2 = sub(corner(t, 2), corner(t, 0));
    const double area = 0.5 * norm(cross(e1, e2));
    for (int ax = 0; ax < 3; ++ax)
      weighted[ax] += area * (corner(t, 0)[ax] + corner(t, 1)[ax] + corner(t, 2)[ax]) / 3;
    total += area;
  }
  for (int ax = 0; ax < 3; ++ax) b.p[ax] = weighted[ax] / total;
  n.abs_area = total;
  for (uint32_t t = b.first; t < b.first + b.count; ++t) {
    const Vec e1 = sub(corner(t, 1), corner(t, 0)), e2 = sub(corner(t, 2), corner(t, 0));
    const Vec nv = cross(e1, e2);
    const Vec a = {0.5 * nv[0], 0.5 * nv[1], 0.5 * nv[2]};
    Vec v[3], c{};
    for (int k = 0; k < 3; ++k) {
      v[k] = sub(corner(t, k), b.p.data());
      b.radius = std::max(b.radius, norm(v[k]));
      for (int ax = 0; ax < 3; ++ax) c[ax] += v[k][ax] / 3;
    }
    for (int ax = 0; ax < 3; ++ax) n.area[ax] += a[ax];
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i) n.m1[j][i] += c[j] * a[i];
    // The triangle's second moment about p over its area: (sum v v^T + 9 c c^T) / 12.
    for (int j = 0; j < 3; ++j)
      for (int k = j; k < 3; ++k) {
        const double s =
            (v[0][j] * v[0][k] + v[1][j] * v[1][k] + v[2][j] * v[2][k] + 9 * c[j] * c[k]) / 12;
        for (int i = 0; i < 3; ++i) n.m2[i][kPair[j][k]] += a[i] * s;
      }
  }
}

// The largest of `best` and the distances from p to the corners of the subtree at `node`. A
// subtree whose sphere lies within `best` of p is skipped: the result is the maximum over every
// corner, bit for bit, without visiting most of them. The margin covers the rounding of the
// sphere's own distances (relative 1e-15 at most; the margin is far larger).
double WindingNumber::Tree::farthest_corner(uint32_t node, const double* p, double best) const {
  const NodeBounds& b = bounds[node];
  const double reach = norm(sub(b.p.data(), p)) + b.radius;
  if (reach * (1 + 1e-9) + 1e-9 < best) return best;
  if (b.leaf()) {
    for (uint32_t t = b.first; t < b.first + b.count; ++t)
      for (int v = 0; v < 3; ++v) best = std::max(best, norm(sub(corner(t, v), p)));
    return best;
  }
  best = farthest_corner(node + 1, p, best);
  return farthest_corner(b.right, p, best);
}

// The parent's moments from its children's, moved from their centres to the parent's:
// with s = p_child - p, d' = d + s.
void WindingNumber::Tree::merge_moments(uint32_t node) const {
  NodeBounds& b = bounds[node];
  NodeMoments& n = moments[node];
  const NodeBounds& lb = bounds[node + 1];
  const NodeBounds& rb = bounds[b.right];
  const NodeMoments& l = moments[node + 1];
  const NodeMoments& r = moments[b.right];
  n.abs_area = l.abs_area + r.abs_area;
  for (int ax = 0; ax < 3; ++ax)
    b.p[ax] = n.abs_area > 0 ? (l.abs_area * lb.p[ax] + r.abs_area * rb.p[ax]) / n.abs_area
                             : 0.5 * (lb.p[ax] + rb.p[ax]);
  // The radius over the node's own corners: tighter than the children's spheres grown by their
  // offsets (which compound up the tree and open far nodes needlessly).
  b.radius = farthest_corner(b.right, b.p.data(), farthest_corner(node + 1, b.p.data(), 0));
  for (const auto& [child_bounds, child] :
       {std::pair<const NodeBounds*, const NodeMoments*>{&lb, &l}, {&rb, &r}}) {
    const Vec s = sub(child_bounds->p.data(), b.p.data());
    for (int i = 0; i < 3; ++i) n.area[i] += child->area[i];
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i) n.m1[j][i] += child->m1[j][i] + s[j] * child->area[i];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        for (int k = j; k < 3; ++k)
          n.m2[i][kPair[j][k]] += child->m2[i][kPair[j][k]] + s[j] * child->m1[k][i] +
                                  s[k] * child->m1[j][i] + s[j] * s[k] * child->area[i];
  }
}

void WindingNumber::Tree::build(uint32_t node, uint32_t first, uint32_t count, Input& in) {
  bounds[node] = NodeBounds{};
  moments[node] = NodeMoments{};
  NodeBounds& n = bounds[node];
  n.first = first, n.count = count;
  if (count <= kLeafTriangles) {
    // The leaf's range is final: no other subtree moves these entries of `order`.
    for (uint32_t i = first; i < first + count; ++i) {
      const uint32_t t = in.kept[in.order[i]];
      for (int v = 0; v < 3; ++v)
        for (int ax = 0; ax < 3; ++ax)
          corners[9 * size_t(i) + 3 * size_t(v) + size_t(ax)] =
              in.xyz[3 * size_t(in.triangles[3 * size_t(t) + size_t(v)]) + size_t(ax)];
    }
    leaf_moments(n, moments[node]);
    return;
  }
  if (in.cancel && count >= kSerialBuild) in.cancel->check();
  const std::vector<Vec>& centroid = in.centroid;
  std::vector<uint32_t>& order = in.order;
  // Median split along the widest axis of the centroids; ties by index, so the tree is a
  // function of the input alone.
  Vec lo = centroid[order[first]], hi = lo;
  for (uint32_t i = first; i < first + count; ++i)
    for (int ax = 0; ax < 3; ++ax) {
      lo[ax] = std::min(lo[ax], centroid[order[i]][ax]);
      hi[ax] = std::max(hi[ax], centroid[order[i]][ax]);
    }
  int axis = 0;
  for (int ax = 1; ax < 3; ++ax)
    if (hi[ax] - lo[ax] > hi[axis] - lo[axis]) axis = ax;
  const uint32_t half = count / 2;
  auto begin = order.begin() + first;
  std::nth_element(begin, begin + half, begin + count, [&](uint32_t x, uint32_t y) {
    return centroid[x][axis] != centroid[y][axis] ? centroid[x][axis] < centroid[y][axis] : x < y;
  });
  const uint32_t left = node + 1;
  n.right = uint32_t(left + subtree_nodes(half));
  auto build_left = [&] { build(left, first, half, in); };
  auto build_right = [&] { build(n.right, first + half, count - half, in); };
  if (count >= kSerialBuild)
    tbb::parallel_invoke(build_left, build_right);
  else
    build_left(), build_right();
  merge_moments(node);
}

// The node's expansion at q (as a solid angle over 4 pi, R = p - q, D2 = |R|^2) and its
// truncation bound.
double WindingNumber::Tree::far_field(const NodeBounds& b, const NodeMoments& n, const Vec& R,
                                      double D2, double& bound) const {
  const double D = std::sqrt(D2);
  const double inv3 = 1 / (D2 * D), inv5 = inv3 / D2;
  double omega = dot(n.area, R) * inv3;
  double trace = 0, rmr = 0;
  for (int j = 0; j < 3; ++j) {
    trace += n.m1[j][j];
    for (int i = 0; i < 3; ++i) rmr += R[j] * n.m1[j][i] * R[i];
  }
  omega += trace * inv3 - 3 * rmr * inv5;
  if (options.order >= 2) {
    const double inv7 = inv5 / D2;
    // R_j R_k over the pairs j <= k, off-diagonal pairs twice (N_ijk is symmetric in j, k).
    const double rr[6] = {R[0] * R[0], 2 * R[0] * R[1], 2 * R[0] * R[2],
                          R[1] * R[1], 2 * R[1] * R[2], R[2] * R[2]};
    double diag = 0, contracted = 0, cubic = 0;
    for (int i = 0; i < 3; ++i) {
      const double* m = n.m2[i];
      contracted += (m[0] + m[3] + m[5]) * R[i];                                      // N_ijj R_i
      diag += m[kPair[i][0]] * R[0] + m[kPair[i][1]] * R[1] + m[kPair[i][2]] * R[2];  // N_iij R_j
      cubic += R[i] * (m[0] * rr[0] + m[1] * rr[1] + m[2] * rr[2] + m[3] * rr[3] + m[4] * rr[4] +
                       m[5] * rr[5]);
    }
    omega += 0.5 * (-3 * (2 * diag + contracted) * inv5 + 15 * cubic * inv7);
  }
  const double inv_gap = 1 / (D - b.radius), ratio = b.radius * inv_gap;
  const double ratio_power = options.order == 1 ? ratio * ratio : ratio * ratio * ratio;
  bound += n.abs_area * (options.order + 2) * ratio_power * (inv_gap * inv_gap) * kInvFourPi;
  return omega * kInvFourPi;
}

uint64_t WindingNumber::bytes_for(uint64_t triangles) {
  return detail::sat_add(
      detail::sat_mul(triangles, 9 * sizeof(double) + 2 * sizeof(uint32_t) + 3 * sizeof(double)),
      detail::sat_mul(subtree_nodes(std::max<uint64_t>(triangles, 1)), kNodeBytes));
}

WindingNumber::WindingNumber(std::span<const double> xyz, std::span<const uint32_t> triangles,
                             const WindingNumberOptions& options, uint64_t memory_budget,
                             const CancelToken* cancel)
    : tree_(std::make_unique<Tree>()) {
  if (options.order != 1 && options.order != 2)
    throw Error(StatusCode::kInvalidArgument,
                "winding.order = " + std::to_string(options.order) + ": must be 1 or 2");
  if (!(options.beta > 1) || !std::isfinite(options.beta))
    throw Error(StatusCode::kInvalidArgument,
                "winding.beta = " + std::to_string(options.beta) + ": must be finite and > 1");
  tree_->options = options;
  const uint64_t n_in = triangles.size() / 3;
  const uint64_t need = bytes_for(n_in);
  if (need > memory_budget)
    throw Error(StatusCode::kResourceExhausted,
                "memory_budget: the generalized winding number's tree over " +
                    std::to_string(n_in) + " triangles needs " + mib_text(need) +
                    ", more than the " + mib_text(memory_budget) + " left of the budget");
  // The triangles of non-zero area, with their centroids.
  Tree::Input in{xyz, triangles, {}, {}, {}, cancel};
  for (uint64_t t = 0; t < n_in; ++t) {
    if (cancel && (t & 65535) == 0) cancel->check();
    const double* v0 = &xyz[3 * size_t(triangles[3 * t])];
    const double* v1 = &xyz[3 * size_t(triangles[3 * t + 1])];
    const double* v2 = &xyz[3 * size_t(triangles[3 * t + 2])];
    const Vec nv = cross(sub(v1, v0), sub(v2, v0));
    if (nv[0] != 0 || nv[1] != 0 || nv[2] != 0) in.kept.push_back(uint32_t(t));
  }
  const uint32_t n = uint32_t(in.kept.size());
  if (n == 0) return;
  in.centroid.resize(n);
  tbb::parallel_for(tbb::blocked_range<uint32_t>(0, n, 4096), [&](const auto& r) {
    for (uint32_t i = r.begin(); i < r.end(); ++i)
      for (size_t ax = 0; ax < 3; ++ax) {
        double s = 0;
        for (size_t v = 0; v < 3; ++v)
          s += xyz[3 * size_t(triangles[3 * size_t(in.kept[i]) + v]) + ax];
        in.centroid[i][ax] = s / 3;
      }
  });
  in.order.resize(n);
  for (uint32_t i = 0; i < n; ++i) in.order[i] = i;
  tree_->node_count = subtree_nodes(n);
  tree_->triangle_count = n;
  tree_->bounds = std::make_unique_for_overwrite<NodeBounds[]>(tree_->node_count);
  tree_->moments = std::make_unique_for_overwrite<NodeMoments[]>(tree_->node_count);
  tree_->corners = std::make_unique_for_overwrite<double[]>(9 * size_t(n));
  tree_->build(0, 0, n, in);
}

WindingNumber::~WindingNumber() = default;
WindingNumber::WindingNumber(WindingNumber&&) noexcept = default;
WindingNumber& WindingNumber::operator=(WindingNumber&&) noexcept = default;

size_t WindingNumber::triangle_count() const {
  return tree_->triangle_count;
}

uint64_t WindingNumber::bytes() const {
  return 9 * tree_->triangle_count * sizeof(double) + tree_->node_count * kNodeBytes;
}

double triangle_winding(const double a[3], const double b[3], const double c[3],
                        const double q[3]) {
  bool on_surface = false;
  return solid_angle_winding(a, b, c, q, on_surface);
}

double triangle_winding(const double a[3], const double b[3], const double c[3], const double q[3],
                        bool& on_triangle) {
  return solid_angle_winding(a, b, c, q, on_triangle);
}

double WindingNumber::brute_force(const double q[3]) const {
  double w = 0;
  bool on_surface = false;
  for (uint32_t t = 0; t < triangle_count(); ++t)
    w += solid_angle_winding(tree_->corner(t, 0), tree_->corner(t, 1), tree_->corner(t, 2), q,
                             on_surface);
  return w;
}

WindingValue WindingNumber::operator()(const double q[3]) const {
  WindingValue out;
  const Tree& tree = *tree_;
  if (tree.node_count == 0 || tree.triangle_count == 0) return out;
  const double beta2 = tree.options.beta * tree.options.beta;
  // Depth is at most log2(2^32 / 4) + 1 < 32: a node pushes at most one entry beyond its own.
  uint32_t stack[64];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const uint32_t self = stack[--top];
    const NodeBounds& n = tree.bounds[self];
    const Vec R = sub(n.p.data(), q);
    const double D2 = dot(R, R);
    if (D2 > beta2 * n.radius * n.radius) {
      out.value += tree.far_field(n, tree.moments[self], R, D2, out.error_bound);
      continue;
    }
    if (n.leaf()) {
      for (uint32_t t = n.first; t < n.first + n.count; ++t)
        out.value += solid_angle_winding(tree.corner(t, 0), tree.corner(t, 1), tree.corner(t, 2), q,
                                         out.on_surface);
      continue;
    }
    stack[top++] = n.right;
    stack[top++] = self + 1;
  }
  return out;
}

}  // namespace topovox
