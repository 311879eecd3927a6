// A glTF 2.0 file (.gltf or .glb) opened for the fast reader: its JSON, every buffer's bytes
// (the .glb's BIN chunk, mapped .bin files, decoded data: URIs) and typed accessor views whose
// every offset, stride and count has been checked against the bytes actually there.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "import_mapped_file.h"

namespace topovox::io::detail {

// Thrown inside the reader when the file uses what it does not implement (Draco, sparse
// accessors, glTF 1.0, ...): read_gltf catches it and the caller falls back to Assimp.
struct GltfDecline {
  std::string reason;
};

// Error(kInvalidArgument, "<path>: <where>: <what>"), `where` a JSON path ("accessors[3].count").
[[noreturn]] void gltf_refuse(const std::string& path, const std::string& where,
                              const std::string& what);

// The component types of glTF accessors (5120 byte ... 5126 float).
enum class GltfComponent : uint32_t {
  kByte = 5120,
  kUnsignedByte = 5121,
  kShort = 5122,
  kUnsignedShort = 5123,
  kUnsignedInt = 5125,
  kFloat = 5126,
};

// accessors[index] over its buffer view: element i's components start at data + i * stride.
// count >= 1 elements of `components` values each, all inside the buffer (checked).
struct GltfAccessor {
  uint64_t index = 0;
  const uint8_t* data = nullptr;
  uint64_t count = 0;
  uint64_t stride = 0;
  GltfComponent component = GltfComponent::kFloat;
  uint32_t components = 0;  // SCALAR 1, VEC2 2, VEC3 3, VEC4 4 (matrices are declined)
  bool normalized = false;
};

class GltfDocument {
 public:
  // Opens `path` (.glb by its magic, else JSON text) and every buffer it declares. Throws
  // Error(kInvalidArgument) naming the file and the JSON path for what is malformed, GltfDecline
  // for what the reader does not implement.
  explicit GltfDocument(const std::string& path);
  GltfDocument(const GltfDocument&) = delete;
  GltfDocument& operator=(const GltfDocument&) = delete;

  const std::string& path() const { return path_; }
  // The bytes of the file, of each buffer file and of each data: URI, each counted once however
  // many buffers name it (bounds what the scene may draw).
  uint64_t input_bytes() const;
  const nlohmann::json& root() const { return json_; }

  // The checked view of accessors[index]; `where` names the field that referenced it.
  GltfAccessor accessor(uint64_t index, const std::string& where) const;
  // The bytes of bufferViews[index] (an embedded image's).
  std::span<const uint8_t> buffer_view(uint64_t index, const std::string& where) const;

  // Element `index` of the top-level array `array` ("meshes"), as an object; `where` is the
  // field holding the index, named in the error when it is out of range.
  const nlohmann::json& element(const char* array, uint64_t index, const std::string& where) const;
  // The length of the top-level array `array` (0 when absent; an error when not an array).
  uint64_t count(const char* array) const;

 private:
  void read_glb(std::string_view bytes);
  void read_buffers();

  std::string path_;
  nlohmann::json json_;
  std::unique_ptr<MappedFile> file_;
  std::span<const uint8_t> bin_chunk_;  // a .glb's BIN chunk, if any
  std::vector<std::unique_ptr<MappedFile>> external_;
  std::vector<std::vector<uint8_t>> decoded_;  // data: URIs
  std::vector<std::span<const uint8_t>> buffers_;
};

// Typed reads of JSON members with the path in every error: a missing member is `fallback`
// when given, else an error; a member of the wrong type is an error.
uint64_t gltf_uint(const std::string& path, const nlohmann::json& object, const char* key,
                   const std::string& where, std::optional<uint64_t> fallback = std::nullopt);
double gltf_number(const std::string& path, const nlohmann::json& object, const char* key,
                   const std::string& where, double fallback);
// An array of exactly n numbers, else `fallback`.
std::vector<double> gltf_numbers(const std::string& path, const nlohmann::json& object,
                                 const char* key, const std::string& where, size_t n,
                                 std::vector<double> fallback);
// The member as an object (nullptr when absent; an error when not an object).
const nlohmann::json* gltf_object(const std::string& path, const nlohmann::json& object,
                                  const char* key, const std::string& where);

// The bytes of a "data:[<media type>][;base64],<data>" URI and its media type; refuses a URI
// that is not base64 or holds a character outside the base64 alphabet.
std::vector<uint8_t> gltf_data_uri(const std::string& path, const std::string& uri,
                                   const std::string& where, std::string* media_type);

// A relative file reference (a buffer's or an image's "uri" that is not a data: URI) as the file
// name it stands for: glTF URIs are RFC 3986, so "%XX" escapes are decoded ("My%20Box.bin" is
// "My Box.bin"); a '%' not followed by two hex digits, and "%00", are kept as written. When the
// decoded name does not exist beside the model but the name as written does (an exporter that did
// not escape a '%'), the name as written is taken.
std::string gltf_uri_file(const std::string& model_path, const std::string& uri);

}  // namespace topovox::io::detail
