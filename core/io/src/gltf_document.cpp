// GltfDocument (gltf_document.h): the .glb container, the JSON, the buffers and the bounds of
// every accessor, checked before the reader allocates anything from what they claim.
#include "gltf_document.h"

#include <array>
#include <cstring>
#include <filesystem>
#include <map>
#include <string_view>

#include "json_document.h"
#include "topovox/status.h"

namespace topovox::io::detail {

namespace {

using nlohmann::json;

constexpr uint32_t kGlbMagic = 0x46546C67;        // "glTF"
constexpr uint32_t kChunkJson = 0x4E4F534A;       // "JSON"
constexpr uint32_t kChunkBin = 0x004E4942;        // "BIN\0"
constexpr uint64_t kMaxAccessorCount = 1u << 31;  // far above what fits in any buffer we map

uint32_t read_u32(std::string_view bytes, size_t at) {
  uint32_t v;
  std::memcpy(&v, bytes.data() + at, 4);
  return v;  // glb is little-endian, as every machine topovox builds for
}

std::string index_string(const std::string& array, uint64_t i) {
  return array + "[" + std::to_string(i) + "]";
}

uint32_t component_bytes(GltfComponent c) {
  switch (c) {
    case GltfComponent::kByte:
    case GltfComponent::kUnsignedByte:
      return 1;
    case GltfComponent::kShort:
    case GltfComponent::kUnsignedShort:
      return 2;
    case GltfComponent::kUnsignedInt:
    case GltfComponent::kFloat:
      return 4;
  }
  return 0;
}

int base64_value(unsigned char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+' || c == '-') return 62;  // '-' and '_': the URL-safe alphabet some writers use
  if (c == '/' || c == '_') return 63;
  return -1;
}

}  // namespace

void gltf_refuse(const std::string& path, const std::string& where, const std::string& what) {
  throw Error(StatusCode::kInvalidArgument, path + ": " + where + ": " + what);
}

namespace {

// What a value of the wrong type is, for a message: a scalar as written, else its JSON type
// (dump() of a deeply nested array or object would recurse as deep as the file nests).
std::string value_text(const json& value) {
  return value.is_primitive() ? value.dump() : std::string("a JSON ") + value.type_name();
}

}  // namespace

uint64_t gltf_uint(const std::string& path, const json& object, const char* key,
                   const std::string& where, std::optional<uint64_t> fallback) {
  const auto it = object.find(key);
  if (it == object.end()) {
    if (fallback) return *fallback;
    gltf_refuse(path, where + "." + key, "is missing");
  }
  if (!it->is_number_unsigned())
    gltf_refuse(path, where + "." + key, "must be a non-negative integer, not " + value_text(*it));
  return it->get<uint64_t>();
}

double gltf_number(const std::string& path, const json& object, const char* key,
                   const std::string& where, double fallback) {
  const auto it = object.find(key);
  if (it == object.end()) return fallback;
  if (!it->is_number())
    gltf_refuse(path, where + "." + key, "must be a number, not " + value_text(*it));
  return it->get<double>();
}

std::vector<double> gltf_numbers(const std::string& path, const json& object, const char* key,
                                 const std::string& where, size_t n, std::vector<double> fallback) {
  const auto it = object.find(key);
  if (it == object.end()) return fallback;
  if (!it->is_array() || it->size() != n)
    gltf_refuse(path, where + "." + key, "must be an array of " + std::to_string(n) + " numbers");
  std::vector<double> out;
  out.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    if (!(*it)[i].is_number())
      gltf_refuse(path, where + "." + key + "[" + std::to_string(i) + "]", "must be a number");
    out.push_back((*it)[i].get<double>());
  }
  return out;
}

const json* gltf_object(const std::string& path, const json& object, const char* key,
                        const std::string& where) {
  const auto it = object.find(key);
  if (it == object.end()) return nullptr;
  if (!it->is_object()) gltf_refuse(path, where + "." + key, "must be an object");
  return &*it;
}

std::string gltf_uri_file(const std::string& model_path, const std::string& uri) {
  auto hex = [](char c) {
    return c >= '0' && c <= '9'   ? c - '0'
           : c >= 'a' && c <= 'f' ? c - 'a' + 10
           : c >= 'A' && c <= 'F' ? c - 'A' + 10
                                  : -1;
  };
  std::string decoded;
  decoded.reserve(uri.size());
  for (size_t i = 0; i < uri.size(); ++i) {
    // "%00" stays as written: a NUL would cut the path short and name another file.
    if (uri[i] == '%' && i + 2 < uri.size() && hex(uri[i + 1]) >= 0 && hex(uri[i + 2]) >= 0 &&
        (hex(uri[i + 1]) | hex(uri[i + 2])) != 0) {
      decoded += char(hex(uri[i + 1]) * 16 + hex(uri[i + 2]));
      i += 2;
    } else {
      decoded += uri[i];
    }
  }
  if (decoded == uri) return uri;
  const std::filesystem::path dir = std::filesystem::path(model_path).parent_path();
  std::error_code ec;
  if (!std::filesystem::exists(dir / decoded, ec) && std::filesystem::exists(dir / uri, ec))
    return uri;
  return decoded;
}

std::vector<uint8_t> gltf_data_uri(const std::string& path, const std::string& uri,
                                   const std::string& where, std::string* media_type) {
  const size_t comma = uri.find(',');
  const std::string_view head = std::string_view(uri).substr(0, comma);
  constexpr std::string_view kBase64 = ";base64";
  if (comma == std::string::npos || head.size() < kBase64.size() ||
      head.substr(head.size() - kBase64.size()) != kBase64)
    gltf_refuse(path, where, "a data: URI must be base64 (\"data:<type>;base64,...\")");
  if (media_type) *media_type = std::string(head.substr(5, head.size() - 5 - kBase64.size()));
  const std::string_view text = std::string_view(uri).substr(comma + 1);
  std::vector<uint8_t> out;
  out.reserve(text.size() / 4 * 3 + 3);  // bounded by the URI itself, already in memory
  uint32_t bits = 0;
  int held = 0;
  size_t padding = 0;
  for (size_t i = 0; i < text.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c == '=') {
      ++padding;
      continue;
    }
    const int v = base64_value(c);
    if (v < 0 || padding > 0)
      gltf_refuse(path, where,
                  "the data: URI has a character outside base64 at offset " + std::to_string(i));
    bits = (bits << 6) | uint32_t(v);
    held += 6;
    if (held >= 8) {
      held -= 8;
      out.push_back(uint8_t(bits >> held));
    }
  }
  return out;
}

GltfDocument::GltfDocument(const std::string& path) : path_(path) {
  file_ = std::make_unique<MappedFile>(path);
  const std::string_view bytes = file_->text();
  if (bytes.size() >= 4 && read_u32(bytes, 0) == kGlbMagic) {
    read_glb(bytes);
  } else {
    try {
      json_ = parse_json_document(bytes, path);
    } catch (const json::parse_error& e) {
      gltf_refuse(path, "(the document)", std::string("not valid JSON: ") + e.what());
    }
  }
  if (!json_.is_object()) gltf_refuse(path, "(the document)", "must be a JSON object");
  const json* asset = gltf_object(path, json_, "asset", "(the document)");
  if (!asset) gltf_refuse(path, "asset", "is missing");
  const auto version = asset->find("version");
  if (version == asset->end() || !version->is_string())
    gltf_refuse(path, "asset.version", "is missing or not a string");
  if (version->get<std::string>().rfind("2.", 0) != 0)
    throw GltfDecline{"glTF version " + version->get<std::string>() + " (not 2.x)"};
  read_buffers();
}

void GltfDocument::read_glb(std::string_view bytes) {
  if (bytes.size() < 20) gltf_refuse(path_, "(the .glb header)", "shorter than 20 bytes");
  const uint32_t version = read_u32(bytes, 4);
  if (version != 2) throw GltfDecline{"a .glb of version " + std::to_string(version)};
  const uint64_t length = read_u32(bytes, 8);
  if (length > bytes.size())
    gltf_refuse(path_, "(the .glb header)",
                "declares " + std::to_string(length) + " bytes, the file has " +
                    std::to_string(bytes.size()));
  size_t at = 12;
  for (int chunk = 0; at + 8 <= length; ++chunk) {
    const uint64_t size = read_u32(bytes, at), type = read_u32(bytes, at + 4);
    const std::string where = "(the .glb chunk " + std::to_string(chunk) + ")";
    if (size > length - at - 8)
      gltf_refuse(path_, where,
                  "declares " + std::to_string(size) + " bytes, " +
                      std::to_string(length - at - 8) + " follow it");
    const std::string_view body = bytes.substr(at + 8, size);
    if (chunk == 0) {
      if (type != kChunkJson) gltf_refuse(path_, where, "the first chunk must be JSON");
      try {
        json_ = parse_json_document(body, path_);
      } catch (const json::parse_error& e) {
        gltf_refuse(path_, where, std::string("not valid JSON: ") + e.what());
      }
    } else if (chunk == 1 && type == kChunkBin) {
      bin_chunk_ = {reinterpret_cast<const uint8_t*>(body.data()), body.size()};
    }  // other chunks: to be ignored, says the specification
    at += 8 + size;
  }
  if (json_.is_null()) gltf_refuse(path_, "(the .glb)", "has no JSON chunk");
}

void GltfDocument::read_buffers() {
  const uint64_t n = count("buffers");
  const std::filesystem::path dir = std::filesystem::path(path_).parent_path();
  std::map<std::string, const MappedFile*> mapped_by_name;
  for (uint64_t i = 0; i < n; ++i) {
    const std::string where = index_string("buffers", i);
    const json& b = element("buffers", i, where);
    const uint64_t length = gltf_uint(path_, b, "byteLength", where);
    std::span<const uint8_t> bytes;
    const auto uri = b.find("uri");
    if (uri == b.end()) {
      if (i != 0 || bin_chunk_.data() == nullptr)
        gltf_refuse(path_, where + ".uri", "is missing (only a .glb's buffer 0 may omit it)");
      bytes = bin_chunk_;
    } else if (!uri->is_string()) {
      gltf_refuse(path_, where + ".uri", "must be a string");
    } else if (uri->get<std::string>().rfind("data:", 0) == 0) {
      decoded_.push_back(gltf_data_uri(path_, uri->get<std::string>(), where + ".uri", nullptr));
      bytes = {decoded_.back().data(), decoded_.back().size()};
    } else {
      const std::string file =
          (dir / gltf_uri_file(path_, uri->get<std::string>())).lexically_normal().string();
      const MappedFile*& mapped = mapped_by_name[file];  // once, however many buffers name it
      if (!mapped) {
        try {
          external_.push_back(std::make_unique<MappedFile>(file));
        } catch (const Error& e) {
          gltf_refuse(path_, where + ".uri", e.what());
        }
        mapped = external_.back().get();
      }
      const std::string_view text = mapped->text();
      bytes = {reinterpret_cast<const uint8_t*>(text.data()), text.size()};
    }
    if (length > bytes.size())
      gltf_refuse(path_, where + ".byteLength",
                  std::to_string(length) + " bytes, but only " + std::to_string(bytes.size()) +
                      " are there");
    buffers_.push_back(bytes.first(length));
  }
}

uint64_t GltfDocument::count(const char* array) const {
  const auto it = json_.find(array);
  if (it == json_.end()) return 0;
  if (!it->is_array()) gltf_refuse(path_, array, "must be an array");
  return it->size();
}

const json& GltfDocument::element(const char* array, uint64_t index,
                                  const std::string& where) const {
  const uint64_t n = count(array);
  if (index >= n)
    gltf_refuse(
        path_, where,
        std::to_string(index) + " is not below the file's " + std::to_string(n) + " " + array);
  const json& e = json_[array][index];
  if (!e.is_object()) gltf_refuse(path_, index_string(array, index), "must be an object");
  return e;
}

std::span<const uint8_t> GltfDocument::buffer_view(uint64_t index, const std::string& where) const {
  const json& v = element("bufferViews", index, where);
  const std::string at = index_string("bufferViews", index);
  const uint64_t buffer = gltf_uint(path_, v, "buffer", at);
  element("buffers", buffer, at + ".buffer");
  const std::span<const uint8_t> bytes = buffers_[buffer];
  const uint64_t offset = gltf_uint(path_, v, "byteOffset", at, 0);
  const uint64_t length = gltf_uint(path_, v, "byteLength", at);
  if (offset > bytes.size() || length > bytes.size() - offset)
    gltf_refuse(path_, at,
                "bytes " + std::to_string(offset) + " + " + std::to_string(length) +
                    " reach past the end of buffers[" + std::to_string(buffer) + "] (" +
                    std::to_string(bytes.size()) + " bytes)");
  return bytes.subspan(offset, length);
}

uint64_t GltfDocument::input_bytes() const {
  // Each byte once: the file (with a .glb's BIN chunk), each buffer file, each decoded data: URI
  // (not the buffers that view them: many may name one file).
  uint64_t bytes = file_->text().size();
  for (const auto& f : external_) bytes += f->text().size();
  for (const auto& d : decoded_) bytes += d.size();
  return bytes;
}

GltfAccessor GltfDocument::accessor(uint64_t index, const std::string& where) const {
  const json& a = element("accessors", index, where);
  const std::string at = index_string("accessors", index);
  if (a.contains("sparse")) throw GltfDecline{at + " is sparse"};
  if (!a.contains("bufferView")) throw GltfDecline{at + " has no bufferView (all zeros)"};
  GltfAccessor out;
  out.index = index;
  const uint64_t component = gltf_uint(path_, a, "componentType", at);
  out.component = GltfComponent(uint32_t(std::min<uint64_t>(component, UINT32_MAX)));
  const uint32_t size = component > UINT32_MAX ? 0 : component_bytes(out.component);
  if (size == 0)
    gltf_refuse(path_, at + ".componentType",
                std::to_string(component) + " is not a glTF component type");
  const auto type = a.find("type");
  if (type == a.end() || !type->is_string()) gltf_refuse(path_, at + ".type", "must be a string");
  static constexpr std::array<const char*, 4> kTypes{"SCALAR", "VEC2", "VEC3", "VEC4"};
  for (uint32_t k = 0; k < kTypes.size(); ++k)
    if (*type == kTypes[k]) out.components = k + 1;
  if (out.components == 0) throw GltfDecline{at + ".type " + type->dump()};
  if (const auto norm = a.find("normalized"); norm != a.end()) {
    if (!norm->is_boolean()) gltf_refuse(path_, at + ".normalized", "must be true or false");
    out.normalized = norm->get<bool>();
  }
  out.count = gltf_uint(path_, a, "count", at);
  if (out.count == 0) gltf_refuse(path_, at + ".count", "must be at least 1");
  if (out.count > kMaxAccessorCount)
    gltf_refuse(path_, at + ".count", std::to_string(out.count) + " elements is beyond any buffer");

  const uint64_t view_index = gltf_uint(path_, a, "bufferView", at);
  const std::span<const uint8_t> view = buffer_view(view_index, at + ".bufferView");
  const json& v = json_["bufferViews"][view_index];
  const uint64_t element_bytes = uint64_t(size) * out.components;
  out.stride =
      gltf_uint(path_, v, "byteStride", index_string("bufferViews", view_index), element_bytes);
  if (out.stride < element_bytes)
    gltf_refuse(path_, index_string("bufferViews", view_index) + ".byteStride",
                std::to_string(out.stride) + " is less than the " + std::to_string(element_bytes) +
                    " bytes of an element of " + at);
  const uint64_t offset = gltf_uint(path_, a, "byteOffset", at, 0);
  if (offset > view.size())
    gltf_refuse(path_, at + ".byteOffset",
                std::to_string(offset) + " is past the end of bufferViews[" +
                    std::to_string(view_index) + "] (" + std::to_string(view.size()) + " bytes)");
  // count <= 2^31 and stride <= 2^31 keep the product exact.
  if (out.stride > (uint64_t{1} << 31) ||
      (out.count - 1) * out.stride + element_bytes > view.size() - offset)
    gltf_refuse(path_, at + ".count",
                std::to_string(out.count) + " elements of " + std::to_string(element_bytes) +
                    " bytes every " + std::to_string(out.stride) + " from byte " +
                    std::to_string(offset) + " reach past the end of bufferViews[" +
                    std::to_string(view_index) + "] (" + std::to_string(view.size()) + " bytes)");
  out.data = view.data() + offset;
  return out;
}

}  // namespace topovox::io::detail
