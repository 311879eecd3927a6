// What a voxel can carry beside its bit: colour, a material label, a normal and the primitive
// that set it; the materials and textures they come from; their per-tile packed arrays.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace topovox {

// Which attributes a job computes (--attributes color,material,normal,primitive). None by
// default, and then the one-bit path does no attribute work at all.
struct AttributeSet {
  bool color = false;
  bool material = false;
  bool normal = false;
  bool primitive = false;
  bool any() const { return color || material || normal || primitive; }
  bool operator==(const AttributeSet&) const = default;
};

// "color,material,normal,primitive" (any subset, any order, no repeats; "" or "none": none). The
// message names the unknown or repeated word.
std::optional<AttributeSet> parse_attributes(std::string_view text, std::string* error = nullptr);
// The canonical text: the requested names in the order color, material, normal, primitive.
std::string attributes_name(const AttributeSet& set);

// No geometry or primitive (a voxel that no surface sets, e.g. an interior voxel with no
// containing shell found).
inline constexpr uint32_t kNoIndex = 0xFFFFFFFFu;

// Which geometry gives a set voxel its attributes (the core engine's rule; attributes never change
// which voxels are set). Every decision is a function of the voxel and the geometry alone, so the
// attributes are identical for any thread count, tile size, region and engine. Lattice space is
// voxel (i, j, k) = [i, i+1]^3, centre (i, j, k) + 0.5.
// - Surface: the point of the geometry nearest the voxel centre within 1 voxel (double
//   arithmetic; a set surface voxel always has geometry within sqrt(3)/2), ties (equal squared
//   distance) by the lower geometry, then the lower primitive. Meshes: the exact closest point on
//   each triangle (a quad is its two triangles (0, 1, 3), (2, 3, 1)). Analytic and user
//   primitives: the nearest crossing of the three axis lines through the centre within 1 voxel
//   (distance |t| along the line, normal from Primitive::intersect). 1D curves (centre lines):
//   the nearest of points sampled at most 1/8 voxel apart along the segment. Only primitives the
//   grid's tiles hold are searched (geometry wholly outside the grid is not).
// - From that point: geometry and primitive as in TileAttributes; material = an instance's
//   override, else Mesh::face_materials[primitive], else Mesh::material (the geometry's material
//   for the other kinds, Scene::primitive_materials for user primitives); normal = the triangle's
//   geometric normal (from its winding, unit, world space; through an instance the inverse
//   transpose of the prototype's, so a mirroring instance keeps outward normals outward), the
//   intersector's normal for analytic and user primitives, 0 for curves; colour = the material's
//   base_color x its texture at the interpolated uv (uv_transform applied; the footprint is one
//   voxel edge through the triangle's uv gradient; no texture lookup on a mesh without uvs) x the
//   interpolated vertex colour, packed with pack_rgba8. Analytic primitives have no uvs: their
//   colour is the material's base_color. Curves: base_color x Curves::colors interpolated
//   linearly between the segment's first and last control points.
// - Interior (a voxel set by the center target or fill with no surface within 1 voxel): cast the
//   -z line from the centre; the nearest crossing below the centre of a geometry whose own
//   winding at the centre is non-zero names it (mesh crossings exact, as the center target decides
//   them; closed analytic and user primitives through Primitive::intersect; equal heights by the
//   lower geometry, then primitive). For nested solids that is the innermost; where solids overlap,
//   the one whose surface is crossed nearest below the centre. Its material and colour at the
//   crossing point (texture included), geometry and primitive; normal 0, 0, 0. No such crossing:
//   geometry and primitive kNoIndex, material 0, the colour of material 0 (the default material:
//   white).
//   Under InsideRule::kGeneralized (or kAuto choosing it) on open meshes, a geometry contains the
//   centre when its own generalized winding number w there is at least 1/2 in magnitude (its own
//   boundary, welded by exact position, and above 256 boundary edges its own winding number tree;
//   a closed geometry, analytic or user primitive: its winding, as above, since w is that there).
//   The -z line names the innermost as above, the nearest crossing below of a containing
//   geometry, unless it leaves a containing geometry through a hole (one that contains the centre
//   with no winding from below): then the +z line names it, the nearest crossing above of a
//   containing geometry (equal heights as above), else the nearest below. Nested solids with a
//   hole in either get the inner one's label above the hole too. A function of the voxel and the
//   geometry alone, so the same for any thread count and tile size (only which voxels are set may
//   move at the damage with the tile size, see InsideRule). When the pass's meshes together are
//   closed the generalized rule is the winding rule, attributes included.
// - Any other voxel (e.g. of a subdivision surface or a curve tube, which only Embree
//   intersects): the lowest subdivision surface or curve tube whose bounds contain the centre,
//   its material and colour, primitive 0, normal 0; else as an interior voxel with no crossing.

// The values of one tile's set voxels: voxel n of the tile is the n-th set bit when its bricks
// are walked in order (TileBricks::bricks), each brick's mask word by word (local z), each word
// from bit 0 up (bit x + 8y). An array is empty unless its attribute was requested; otherwise it
// holds one entry (three for normal) per set voxel.
struct TileAttributes {
  // sRGB-encoded RGBA8 packed as r | g << 8 | b << 16 | a << 24 (alpha linear).
  std::vector<uint32_t> color;
  std::vector<uint32_t> material;  // index into Scene::materials (0 when the scene has none)
  std::vector<float> normal;       // xyz per voxel, unit length, world space; 0,0,0: none
  // Which geometry (its index in the scene's geometry order, see scene.h geometry_index) and
  // which primitive of it (triangles first, then quads, in the mesh's own order; 0 for an analytic
  // or user primitive; the segment for curves; the face for a subdivision mesh).
  std::vector<uint32_t> geometry;
  std::vector<uint32_t> primitive;
  bool empty() const {
    return color.empty() && material.empty() && normal.empty() && geometry.empty() &&
           primitive.empty();
  }
  uint64_t bytes() const {
    return 4 *
           (color.size() + material.size() + normal.size() + geometry.size() + primitive.size());
  }
};

// A colour texture, sampled by the attribute pass from many threads at once (sample must be
// thread-safe and must not throw). Implemented outside core (io/ decodes files with
// OpenImageIO); a library user may supply their own.
class Texture {
 public:
  virtual ~Texture() = default;
  // Linear RGBA at texture coordinate (u, v) (v = 0 at the image's first row unless the
  // implementation documents otherwise; wrap mode the texture's own), filtered over a footprint
  // of (du, dv) texture units around it (0: the nearest texel's level-0 value, bilinear).
  virtual std::array<float, 4> sample(float u, float v, float du, float dv) const = 0;
  // The same lookup for many points that share one footprint (the attribute pass: one per
  // triangle): what the footprint selects, computed once by `filter`, then `sample_filtered`,
  // which must equal sample(u, v, f.du, f.dv) bit for bit. By default filter keeps the footprint
  // and sample_filtered forwards to sample; an implementation may fill `level` (its mip level,
  // fraction included) to skip choosing it per lookup.
  struct Filter {
    float du = 0, dv = 0;
    double level = 0;
  };
  virtual Filter filter(float du, float dv) const { return {du, dv, 0}; }
  virtual std::array<float, 4> sample_filtered(float u, float v, const Filter& f) const {
    return sample(u, v, f.du, f.dv);
  }
  // A texture held as plain float mip levels may show them (level 0 first, each the next one's
  // source; linear RGBA, 4 floats a texel, rows from v = 0 on; repeat wrapped). It must then
  // sample as sample_mip_levels does, with the level its filter chooses: the attribute pass looks
  // them up itself, one prepared lookup per triangle and no virtual call per voxel. Every level
  // shown must be at least 1x1 and its rgba hold width * height texels. None by default (the
  // pass calls sample_filtered).
  struct MipLevel {
    const float* rgba = nullptr;
    int width = 0, height = 0;
  };
  virtual std::span<const MipLevel> mip_levels() const { return {}; }
  // Bytes it holds (counted against the job's memory budget).
  virtual uint64_t bytes() const { return 0; }
};

// A material: the label a voxel carries (its index in Scene::materials) and what gives the
// voxel's colour: base_color (linear RGBA) times the texture's value at the hit's UV, if any,
// times the vertex colour, if the geometry has them.
struct Material {
  std::string name;                                   // for messages and output metadata
  std::array<float, 4> base_color{1, 1, 1, 1};        // linear RGBA
  std::shared_ptr<const Texture> base_color_texture;  // optional
  // The UV transform applied before the lookup (glTF KHR_texture_transform): uv' = M (u, v, 1),
  // M row-major 2x3; the identity by default.
  std::array<float, 6> uv_transform{1, 0, 0, 0, 1, 0};
  std::string texture_path;  // where the texture came from (messages, metadata); may be empty
};

// sRGB <-> linear for one channel in [0, 1] (the IEC 61966-2-1 curve), and RGBA8 packing of a
// linear colour (sRGB-encoded rgb, linear alpha, clamped and rounded).
float srgb_to_linear(float c);
float linear_to_srgb(float c);
uint32_t pack_rgba8(const std::array<float, 4>& linear_rgba);
std::array<float, 4> unpack_rgba8(uint32_t rgba8);  // back to linear

// The lookup of mip levels (Texture::mip_levels, at least one) at (u, v) and `level` (from 0,
// fraction included): bilinear within the two levels around it, texel centres at
// ((i + 0.5) / width, (j + 0.5) / height), repeat wrapped, then linear between them, in float
// arithmetic; a non-finite u or v gives the last level's first texel (the average of a full
// chain). Textures made by topovox::io sample this way.
std::array<float, 4> sample_mip_levels(std::span<const Texture::MipLevel> levels, float u, float v,
                                       double level);

}  // namespace topovox
