// The PLY reader that load_mesh uses instead of Assimp's (which trusted the header's counts: a
// binary file claiming millions of elements allocated gigabytes before failing, and an ASCII face
// claiming more indices than its line holds was accepted).
#pragma once

#include <string>

#include "topovox/io/mesh_io.h"

namespace topovox::io::detail {

// Reads a PLY file: ascii, binary_little_endian or binary_big_endian 1.0. The "vertex" element's
// x, y and z may be any numeric type; the "face" element's "vertex_indices" (or "vertex_index")
// list may have any integer count and index types, and is fanned from its first vertex (faces of
// 1 or 2 vertices count as skipped primitives). Every other property and element is skipped by
// its declared size. The header's counts are checked against the bytes present before anything is
// allocated; every index is checked against the vertex count and every ASCII value against its
// declared type (one element per line, exactly its values). Throws Error(kInvalidArgument,
// "<path>: ...") naming the element, the item and the line (ascii) or byte offset (binary). The
// result is not yet validated (non-finite coordinates are kept for validate()). The file is mapped;
// a binary file of triangles whose elements up to the faces hold scalars only (the common case) is
// read in parallel, anything else (and every error) in one sequential pass.
//
// With `attributes` (import_mesh), also the vertex colours (red, green, blue and optional alpha:
// integer types sRGB-encoded over their range, float types linear), texture coordinates (s/t,
// u/v, texture_u/texture_v or texture_s/texture_t; v up in the file, flipped to v down) and the
// face's "material_index" (or "material") integer, below 65536, for each of its triangles;
// attributes->materials is then one more than the largest index.
struct PlyAttributes {
  uint32_t materials = 0;
};
// With `non_finite_positions` nan and inf coordinates (ASCII or binary) are kept (a mesh report
// counts them; ImportOptions::non_finite_positions), not refused naming the line.
Mesh read_ply(const std::string& path, ImportStats& stats, PlyAttributes* attributes = nullptr,
              bool non_finite_positions = false);

}  // namespace topovox::io::detail
