// The field layer of the JSON scene reader: typed access to a geometry's fields, each check
// failing with a message that names the scene, the geometry and the field, as in
// "scene.json: geometry[2] ('ring').minor_radius: must be positive".
#pragma once

#include <nlohmann/json.hpp>

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

#include "topovox/scene.h"

namespace topovox::io::scene_input {

using nlohmann::json;

class SceneMaterials;  // scene_materials.h

// `where` in every call is the field's path below the scene ("geometry[2] ('ring').radius").
// Every check throws Error(kInvalidArgument, "<what>: <where>: <message>").
class Fields {
 public:
  // `what` names the scene in messages; `base` is the folder mesh paths are relative to.
  Fields(std::string what, std::string base) : what_(std::move(what)), base_(std::move(base)) {}

  [[noreturn]] void fail(const std::string& where, const std::string& msg) const;

  // Rejects a field of `j` outside `allowed`, listing what it takes.
  void check_keys(const json& j, const std::set<std::string>& allowed,
                  const std::string& where) const;
  const json& require(const json& g, const char* key, const std::string& where) const;

  // Every number is range-checked here before it is narrowed: a value that does not fit the type
  // it is stored in is refused, never wrapped, rounded to infinity or passed on as NaN.
  double number(const json& j, const std::string& where) const;    // finite
  double positive(const json& j, const std::string& where) const;  // finite and > 0
  float single(const json& j, const std::string& where) const;     // finite as a float
  // An index stored as uint32_t: an integer in [0, 2^32 - 1] (the range against the element count
  // is checked by the geometry's validate()).
  uint32_t index(const json& j, const std::string& where) const;
  Vec3d vec3(const json& j, const std::string& where) const;
  // A computed point stored as floats (a transformed vertex): each coordinate finite as a float.
  // `where` names it: a string, or a callable that makes the string (only if the point is
  // refused: a transform's loop over a mesh's vertices builds no message per vertex).
  template <class Where>
  std::array<float, 3> floats3(const Vec3d& v, const Where& where) const {
    for (int c = 0; c < 3; ++c)
      if (!(std::fabs(v[c]) <= double(std::numeric_limits<float>::max()))) {
        if constexpr (std::is_invocable_v<const Where&>)
          out_of_float_range(v, where());
        else
          out_of_float_range(v, where);
      }
    return {float(v.x), float(v.y), float(v.z)};
  }
  [[noreturn]] void out_of_float_range(const Vec3d& v, const std::string& where) const;
  // A computed transform (a composition of the scene's): every entry finite.
  const Affine& finite(const Affine& a, const std::string& where) const;
  // "transform": 12 numbers (row-major 3x4), or {"translate", "rotate" (degrees about x, then y,
  // then z), "scale" (a number or 3)}: world = translate * rotate * scale * local. The result is
  // finite (an angle of 1e300 degrees or a scale of 1e200 times 1e200 is refused).
  Affine transform(const json& j, const std::string& where) const;
  // "dimension" of geometry `g`: "auto", 1 or 2 (3 is the center target or --fill, not a
  // per-geometry choice); absent is auto.
  Dimension dimension(const json& g, const std::string& where) const;
  // Points as [x, y, z, r] arrays or one flat array of 4 numbers per point.
  std::vector<float> floats4(const json& j, const std::string& where) const;
  // A rotation taking +z to the unit vector along n (which must not be zero; any finite size).
  Affine orient_z(const Vec3d& n, const std::string& where) const;

  // The mesh file `file` (relative to the scene's folder unless absolute), read by load_mesh; its
  // errors keep their code and are prefixed with "<what>: <where>.path: ".
  // What of a mesh file's attributes load_mesh_file keeps: none (a subdivision cage), its UVs
  // and colours (the scene names the material), or its materials too.
  enum class FileAttributes { kNone, kVertex, kAll };
  // With the materials set and their attributes asked for, through import_mesh: the file's
  // materials (kAll) are appended to the scene's and its warnings kept, each prefixed the same
  // way.
  Mesh load_mesh_file(const std::string& file, const std::string& where,
                      FileAttributes keep = FileAttributes::kAll) const;
  // `file` relative to the scene's folder unless absolute.
  std::string relative_to_scene(const std::string& file) const;

  // The scene's materials (set by the scene reader; null: geometry only).
  void set_materials(SceneMaterials* materials) { materials_ = materials; }
  SceneMaterials* materials() const { return materials_; }

  const std::string& what() const { return what_; }

 private:
  std::string what_, base_;
  SceneMaterials* materials_ = nullptr;
};

}  // namespace topovox::io::scene_input
