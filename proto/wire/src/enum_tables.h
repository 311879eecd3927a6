// The wire's enums next to the core's, one table per enum read both ways (the gates and the
// messages a client sends use the same rows).
#pragma once

#include <cstddef>
#include <optional>
#include <utility>

#include "topovox/scene.h"
#include "topovox/v1/voxelizer.pb.h"
#include "topovox/voxelize.h"

namespace topovox::wire {

inline constexpr std::pair<v1::Dimension, Dimension> kDimensions[] = {
    {v1::DIMENSION_AUTO, Dimension::kAuto},
    {v1::DIMENSION_CURVE, Dimension::kCurve},
    {v1::DIMENSION_SURFACE, Dimension::kSurface},
};
inline constexpr std::pair<v1::SubdivisionBoundary, SubdivisionMesh::Boundary> kBoundaries[] = {
    {v1::SUBDIVISION_BOUNDARY_SMOOTH, SubdivisionMesh::Boundary::kSmooth},
    {v1::SUBDIVISION_BOUNDARY_NONE, SubdivisionMesh::Boundary::kNone},
    {v1::SUBDIVISION_BOUNDARY_PIN_CORNERS, SubdivisionMesh::Boundary::kPinCorners},
    {v1::SUBDIVISION_BOUNDARY_PIN_BOUNDARY, SubdivisionMesh::Boundary::kPinBoundary},
    {v1::SUBDIVISION_BOUNDARY_PIN_ALL, SubdivisionMesh::Boundary::kPinAll},
};
inline constexpr std::pair<v1::Engine, EngineKind> kEngines[] = {
    {v1::ENGINE_AUTO, EngineKind::kAuto},
    {v1::ENGINE_EMBREE, EngineKind::kEmbree},
    {v1::ENGINE_PROJECTION, EngineKind::kProjection},
};
inline constexpr std::pair<v1::Rays, RayMode> kRayModes[] = {
    {v1::RAYS_LONG, RayMode::kLong},
    {v1::RAYS_SHORT, RayMode::kShort},
};
inline constexpr std::pair<v1::Inside, InsideRule> kInsideRules[] = {
    {v1::INSIDE_WINDING, InsideRule::kWinding},
    {v1::INSIDE_VOTE, InsideRule::kVote},
    {v1::INSIDE_GENERALIZED, InsideRule::kGeneralized},
    {v1::INSIDE_AUTO, InsideRule::kAuto},
};

// The core value of wire value `v` in `table`, or nullopt (an untrusted value outside the enum).
template <class Wire, class Core, size_t N>
std::optional<Core> to_core(const std::pair<Wire, Core> (&table)[N], Wire v) {
  for (const auto& [w, c] : table)
    if (w == v) return c;
  return std::nullopt;
}

// The wire value of core value `v` (every core value has a row).
template <class Wire, class Core, size_t N>
Wire to_wire(const std::pair<Wire, Core> (&table)[N], Core v) {
  for (const auto& [w, c] : table)
    if (c == v) return w;
  return table[0].first;
}

}  // namespace topovox::wire
