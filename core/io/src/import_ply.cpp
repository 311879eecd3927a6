// The PLY reader (import_ply.h): the header into elements and typed properties, the counts checked
// against the bytes present, then one pass over the body (ASCII tokens or binary values of either
// byte order) that keeps the vertex coordinates and the face index lists and skips the rest.
#include "import_ply.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <optional>
#include <string_view>
#include <vector>

#include "import_mapped_file.h"
#include "topovox/attributes.h"

namespace topovox::io::detail {

namespace {

enum class Type : uint8_t { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

std::optional<Type> type_named(std::string_view name) {
  static constexpr std::pair<std::string_view, Type> kNames[] = {
      {"char", Type::kInt8},      {"int8", Type::kInt8},       {"uchar", Type::kUint8},
      {"uint8", Type::kUint8},    {"short", Type::kInt16},     {"int16", Type::kInt16},
      {"ushort", Type::kUint16},  {"uint16", Type::kUint16},   {"int", Type::kInt32},
      {"int32", Type::kInt32},    {"uint", Type::kUint32},     {"uint32", Type::kUint32},
      {"float", Type::kFloat32},  {"float32", Type::kFloat32}, {"double", Type::kFloat64},
      {"float64", Type::kFloat64}};
  for (const auto& [n, t] : kNames)
    if (n == name) return t;
  return std::nullopt;
}

size_t size_of(Type t) {
  constexpr size_t kSizes[] = {1, 1, 2, 2, 4, 4, 4, 8};
  return kSizes[size_t(t)];
}

bool is_integer(Type t) {
  return t != Type::kFloat32 && t != Type::kFloat64;
}

struct Property {
  std::string name;
  Type type = Type::kFloat32;  // the value type; for a list, the type of its items
  std::optional<Type> count;   // set for a list: the type of its length
};

struct Element {
  std::string name;
  uint64_t count = 0;
  std::vector<Property> properties;
  // The fewest bytes one item can take (lists empty): binary values, or for ASCII one character
  // and a separator per value.
  uint64_t least_bytes(bool ascii) const {
    uint64_t n = 0;
    for (const Property& p : properties) n += ascii ? 2 : size_of(p.count.value_or(p.type));
    return n;
  }
};

enum class Format { kAscii, kLittleEndian, kBigEndian };

struct Header {
  Format format = Format::kAscii;
  std::vector<Element> elements;
  size_t body = 0;    // offset of the first byte after "end_header\n"
  int64_t lines = 0;  // lines of the header
};

// The words of `line` (split at spaces and tabs) into `words` (cleared first; its capacity is
// kept, so a body of a million lines allocates once).
void words_of(std::string_view line, std::vector<std::string_view>& words) {
  words.clear();
  size_t at = 0;
  while (at < line.size()) {
    const size_t start = line.find_first_not_of(" \t\r", at);
    if (start == std::string_view::npos) break;
    const size_t stop = std::min(line.find_first_of(" \t\r", start), line.size());
    words.push_back(line.substr(start, stop - start));
    at = stop;
  }
}

template <class T>
bool parse_number(std::string_view word, T& value) {
  const char* begin = word.data();
  if constexpr (std::is_floating_point_v<T>) {
    if (!word.empty() && word[0] == '+') ++begin;  // from_chars takes no '+'
  }
  const auto [end, ec] = std::from_chars(begin, word.data() + word.size(), value);
  return ec == std::errc() && end == word.data() + word.size();
}

class HeaderParser {
 public:
  HeaderParser(const std::string& path, std::string_view text) : path_(path), text_(text) {}

  Header parse() {
    if (next_line() != "ply") fail("not a PLY file (it does not start with 'ply')");
    Header h;
    bool format_seen = false;
    for (;;) {
      const std::string_view line = next_line();
      std::vector<std::string_view> w;
      words_of(line, w);
      if (w.empty()) continue;
      if (w[0] == "end_header") break;
      if (w[0] == "comment" || w[0] == "obj_info") continue;
      if (w[0] == "format") {
        h.format = format(w);
        format_seen = true;
      } else if (w[0] == "element") {
        h.elements.push_back(element(w));
      } else if (w[0] == "property") {
        if (h.elements.empty()) fail("a property before any element");
        h.elements.back().properties.push_back(property(w));
      } else {
        fail("unknown header line '" + std::string(line.substr(0, 40)) + "'");
      }
    }
    if (!format_seen) fail("the header has no 'format' line");
    h.body = pos_;
    h.lines = line_;
    return h;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw Error(StatusCode::kInvalidArgument,
                path_ + ":" + std::to_string(line_) + ": PLY header: " + what);
  }
  std::string_view next_line() {
    if (pos_ >= text_.size()) fail("the file ends before 'end_header'");
    const size_t nl = text_.find('\n', pos_);
    if (nl == std::string_view::npos) fail("the file ends before 'end_header'");
    std::string_view line = text_.substr(pos_, nl - pos_);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos_ = nl + 1;
    ++line_;
    return line;
  }
  Format format(const std::vector<std::string_view>& w) const {
    if (w.size() != 3 || w[2] != "1.0")
      fail("expected 'format ascii|binary_little_endian|...' 1.0");
    if (w[1] == "ascii") return Format::kAscii;
    if (w[1] == "binary_little_endian") return Format::kLittleEndian;
    if (w[1] == "binary_big_endian") return Format::kBigEndian;
    fail("unknown format '" + std::string(w[1]) + "'");
  }
  Element element(const std::vector<std::string_view>& w) const {
    Element e;
    if (w.size() != 3 || !parse_number(w[2], e.count)) fail("expected 'element NAME COUNT'");
    e.name = std::string(w[1]);
    return e;
  }
  Type type(std::string_view name) const {
    const std::optional<Type> t = type_named(name);
    if (!t) fail("unknown property type '" + std::string(name) + "'");
    return *t;
  }
  Property property(const std::vector<std::string_view>& w) const {
    Property p;
    if (w.size() == 5 && w[1] == "list") {
      p.count = type(w[2]);
      if (!is_integer(*p.count)) fail("a list's length type must be an integer type");
      p.type = type(w[3]);
      p.name = std::string(w[4]);
    } else if (w.size() == 3) {
      p.type = type(w[1]);
      p.name = std::string(w[2]);
    } else {
      fail("expected 'property TYPE NAME' or 'property list COUNT_TYPE TYPE NAME'");
    }
    return p;
  }

  const std::string& path_;
  std::string_view text_;
  size_t pos_ = 0;
  int64_t line_ = 0;
};

// The body's values, ASCII: one element item per line, exactly its values.
class AsciiBody {
 public:
  AsciiBody(const std::string& path, std::string_view text, size_t pos, int64_t line)
      : path_(path), text_(text), pos_(pos), line_(line) {}

  void begin_item(const Element& e, uint64_t item) {
    element_ = &e;
    item_ = item;
    do {
      if (pos_ >= text_.size()) fail("the file ends before it");
      const size_t nl = std::min(text_.find('\n', pos_), text_.size());
      words_of(text_.substr(pos_, nl - pos_), words_);
      pos_ = nl + 1;
      ++line_;
    } while (words_.empty());
    next_ = 0;
  }
  void end_item() const {
    if (next_ != words_.size())
      fail("the line holds " + std::to_string(words_.size()) + " values, more than the " +
           std::to_string(next_) + " its properties declare");
  }
  double real(Type t, const char* what) {
    const std::string_view w = word(what);
    if (t == Type::kFloat32 || t == Type::kFloat64) {
      float f = 0;
      double d = 0;
      if (t == Type::kFloat32 ? parse_number(w, f) : parse_number(w, d))
        return t == Type::kFloat32 ? double(f) : d;
      fail(std::string(what) + " '" + std::string(w) + "' is not a number of its type");
    }
    return double(checked_integer(w, t, what));
  }
  int64_t integer(Type t, const char* what) { return checked_integer(word(what), t, what); }
  void skip(Type t, uint64_t n, const char* what) {
    for (uint64_t k = 0; k < n; ++k) real(t, what);
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw Error(StatusCode::kInvalidArgument, path_ + ":" + std::to_string(line_) + ": element '" +
                                                  element_->name + "' " + std::to_string(item_) +
                                                  ": " + what);
  }

 private:
  std::string_view word(const char* what) {
    if (next_ == words_.size())
      fail("the line ends before its " + std::string(what) + " (it holds " +
           std::to_string(words_.size()) + " values)");
    return words_[next_++];
  }
  int64_t checked_integer(std::string_view w, Type t, const char* what) const {
    int64_t v = 0;
    constexpr int64_t kLow[] = {-128, 0, -32768, 0, INT32_MIN, 0};
    constexpr int64_t kHigh[] = {127, 255, 32767, 65535, INT32_MAX, UINT32_MAX};
    if (!parse_number(w, v) || v < kLow[size_t(t)] || v > kHigh[size_t(t)])
      fail(std::string(what) + " '" + std::string(w) + "' is not an integer of its type");
    return v;
  }

  const std::string& path_;
  std::string_view text_;
  size_t pos_;
  int64_t line_;
  const Element* element_ = nullptr;
  uint64_t item_ = 0;
  std::vector<std::string_view> words_;
  size_t next_ = 0;
};

// The body's values, binary in either byte order; every read checked against the file's end.
class BinaryBody {
 public:
  BinaryBody(const std::string& path, std::string_view text, size_t pos, bool big_endian)
      : path_(path),
        text_(text),
        pos_(pos),
        swap_(big_endian != (std::endian::native == std::endian::big)) {}

  void begin_item(const Element& e, uint64_t item) {
    element_ = &e;
    item_ = item;
    item_start_ = pos_;
  }
  void end_item() const {}
  double real(Type t, const char* what) {
    switch (t) {
      case Type::kFloat32:
        return double(value<float>(what));
      case Type::kFloat64:
        return value<double>(what);
      default:
        return double(integer(t, what));
    }
  }
  int64_t integer(Type t, const char* what) {
    switch (t) {
      case Type::kInt8:
        return value<int8_t>(what);
      case Type::kUint8:
        return value<uint8_t>(what);
      case Type::kInt16:
        return value<int16_t>(what);
      case Type::kUint16:
        return value<uint16_t>(what);
      case Type::kInt32:
        return value<int32_t>(what);
      case Type::kUint32:
        return value<uint32_t>(what);
      default:
        fail(std::string(what) + " must have an integer type");
    }
  }
  void skip(Type t, uint64_t n, const char* what) {
    if (n > (text_.size() - pos_) / size_of(t)) ends_inside(what);
    pos_ += size_t(n) * size_of(t);
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw Error(StatusCode::kInvalidArgument, path_ + ": element '" + element_->name + "' " +
                                                  std::to_string(item_) + " (byte offset " +
                                                  std::to_string(item_start_) + "): " + what);
  }

 private:
  [[noreturn]] void ends_inside(const char* what) const {
    fail("the file ends inside its " + std::string(what));
  }
  template <class T>
  T value(const char* what) {
    if (text_.size() - pos_ < sizeof(T)) ends_inside(what);
    unsigned char bytes[sizeof(T)];
    std::memcpy(bytes, text_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    if (swap_)
      for (size_t b = 0; b < sizeof(T) / 2; ++b) std::swap(bytes[b], bytes[sizeof(T) - 1 - b]);
    T v;
    std::memcpy(&v, bytes, sizeof(T));
    return v;
  }

  const std::string& path_;
  std::string_view text_;
  size_t pos_;
  bool swap_;
  const Element* element_ = nullptr;
  uint64_t item_ = 0;
  size_t item_start_ = 0;
};

// What the body pass keeps: the x, y, z of "vertex" and the index list of "face"; with the
// attributes, the vertex colour and texture coordinate properties and the face's material.
enum class Role : uint8_t { kSkip, kRed, kGreen, kBlue, kAlpha, kU, kV };
struct Layout {
  const Element* vertex = nullptr;
  size_t xyz[3] = {0, 0, 0};
  const Element* face = nullptr;
  size_t indices = 0;
  std::vector<Role> vertex_roles;  // per vertex property; empty without the attributes
  bool colors = false, uvs = false;
  std::optional<size_t> face_material;
};

constexpr uint32_t kMaxPlyMaterials = 65536;

// The attribute properties of the vertex and face elements (scalars only; lists are skipped).
void attribute_layout(const Element& e, Layout& l) {
  static constexpr std::pair<std::string_view, Role> kNames[] = {
      {"red", Role::kRed},     {"green", Role::kGreen}, {"blue", Role::kBlue},
      {"alpha", Role::kAlpha}, {"s", Role::kU},         {"t", Role::kV},
      {"u", Role::kU},         {"v", Role::kV},         {"texture_u", Role::kU},
      {"texture_v", Role::kV}, {"texture_s", Role::kU}, {"texture_t", Role::kV}};
  if (&e == l.vertex) {
    l.vertex_roles.assign(e.properties.size(), Role::kSkip);
    for (size_t p = 0; p < e.properties.size(); ++p)
      for (const auto& [name, role] : kNames)
        if (!e.properties[p].count && e.properties[p].name == name) l.vertex_roles[p] = role;
    const auto has = [&](Role r) {
      return std::find(l.vertex_roles.begin(), l.vertex_roles.end(), r) != l.vertex_roles.end();
    };
    l.colors = has(Role::kRed) && has(Role::kGreen) && has(Role::kBlue);
    l.uvs = has(Role::kU) && has(Role::kV);
    for (Role& r : l.vertex_roles)  // a lone "red" or "u" is no attribute
      if ((!l.colors && r >= Role::kRed && r <= Role::kAlpha) || (!l.uvs && r >= Role::kU))
        r = Role::kSkip;
  } else if (&e == l.face) {
    for (size_t p = 0; p < e.properties.size(); ++p) {
      const Property& prop = e.properties[p];
      if (!prop.count && is_integer(prop.type) &&
          (prop.name == "material_index" || prop.name == "material"))
        l.face_material = p;
    }
  }
}

// A colour channel as stored: integer types over their range (sRGB-encoded for red, green,
// blue), float types as they are (linear).
float channel(double value, Type t, bool alpha) {
  constexpr double kMax[] = {127, 255, 32767, 65535, 2147483647.0, 4294967295.0};
  if (!is_integer(t)) return float(value);
  const float unit = float(std::clamp(value / kMax[size_t(t)], 0.0, 1.0));
  return alpha ? unit : srgb_to_linear(unit);
}

[[noreturn]] void refuse(const std::string& path, const std::string& what) {
  throw Error(StatusCode::kInvalidArgument, path + ": " + what);
}

Layout layout_of(const std::string& path, const Header& h, bool attributes) {
  Layout l;
  for (const Element& e : h.elements) {
    const auto named = [&](std::string_view name) -> std::optional<size_t> {
      for (size_t p = 0; p < e.properties.size(); ++p)
        if (e.properties[p].name == name) return p;
      return std::nullopt;
    };
    if (e.name == "vertex") {
      if (l.vertex) refuse(path, "two 'vertex' elements");
      l.vertex = &e;
      for (int a = 0; a < 3; ++a) {
        const char name[2] = {char('x' + a), 0};
        const std::optional<size_t> p = named(name);
        if (!p || e.properties[*p].count)
          refuse(path, "element 'vertex' has no scalar property '" + std::string(name) + "'");
        l.xyz[a] = *p;
      }
    } else if (e.name == "face") {
      if (l.face) refuse(path, "two 'face' elements");
      l.face = &e;
      const std::optional<size_t> p =
          named("vertex_indices") ? named("vertex_indices") : named("vertex_index");
      if (!p || !e.properties[*p].count || !is_integer(e.properties[*p].type))
        refuse(path, "element 'face' has no integer list property 'vertex_indices'");
      l.indices = *p;
    }
  }
  if (!l.vertex) refuse(path, "no 'vertex' element");
  if (attributes)
    for (const Element& e : h.elements) attribute_layout(e, l);
  return l;
}

// The counts against the bytes present, before anything is allocated: every item takes at least
// least_bytes().
void check_counts(const std::string& path, const Header& h, const Layout& l, size_t file_size) {
  if (l.vertex->count > uint64_t{0xFFFFFFFF})
    refuse(path, std::to_string(l.vertex->count) + " vertices exceed the 2^32-1 index range");
  const bool ascii = h.format == Format::kAscii;
  uint64_t left = file_size - h.body;
  for (const Element& e : h.elements) {
    const uint64_t least = e.least_bytes(ascii);
    if (least == 0) continue;
    if (e.count > left / least)
      refuse(path, "the header's " + std::to_string(e.count) + " '" + e.name +
                       "' elements (at least " + std::to_string(least) +
                       " bytes each) do not fit in the " + std::to_string(left) +
                       " bytes left in the file");
    left -= e.count * least;
  }
}

// One vertex attribute value into the mesh's colours or texture coordinates.
template <class Body>
void read_vertex_attribute(Body& body, const Property& prop, Role role, uint64_t item, Mesh& mesh) {
  const double v = body.real(prop.type, prop.name.c_str());
  if (role == Role::kU || role == Role::kV) {
    // v up in the file, down in topovox; a non-finite value is kept for import_mesh's message.
    mesh.uvs[2 * size_t(item) + (role == Role::kV)] = role == Role::kV ? float(1.0 - v) : float(v);
  } else {
    const size_t c = size_t(role) - size_t(Role::kRed);
    mesh.colors[4 * size_t(item) + c] = channel(v, prop.type, role == Role::kAlpha);
  }
}

template <class Body>
void read_body(Body& body, const Header& h, const Layout& l, Mesh& mesh, ImportStats& stats,
               bool non_finite_positions) {
  const uint64_t vertices = l.vertex->count;
  uint32_t material = 0;  // the current face's (its material property may follow its indices)
  for (const Element& e : h.elements) {
    if (e.properties.empty()) continue;  // items of no bytes: nothing to read
    for (uint64_t item = 0; item < e.count; ++item) {
      body.begin_item(e, item);
      for (size_t p = 0; p < e.properties.size(); ++p) {
        const Property& prop = e.properties[p];
        const char* what = prop.name.c_str();
        if (&e == l.face && p == l.indices) {
          const int64_t n = body.integer(*prop.count, "vertex_indices length");
          if (n < 0) body.fail("a negative vertex_indices length");
          uint32_t first = 0, previous = 0;
          for (int64_t c = 0; c < n; ++c) {
            const int64_t index = body.integer(prop.type, "vertex_indices");
            if (index < 0 || uint64_t(index) >= vertices)
              body.fail("index " + std::to_string(index) + " is not below the " +
                        std::to_string(vertices) + " vertices");
            if (c == 0) first = uint32_t(index);
            if (c >= 2)
              mesh.triangles.insert(mesh.triangles.end(), {first, previous, uint32_t(index)});
            previous = uint32_t(index);
          }
          if (n < 3)
            ++stats.skipped_primitives;
          else
            stats.triangles += size_t(n - 2);
        } else if (&e == l.face && l.face_material && p == *l.face_material) {
          const int64_t k = body.integer(prop.type, what);
          if (k < 0 || k >= kMaxPlyMaterials)
            body.fail(prop.name + " " + std::to_string(k) + " is not in [0, " +
                      std::to_string(kMaxPlyMaterials - 1) + "]");
          material = uint32_t(k);
        } else if (prop.count) {
          const int64_t n = body.integer(*prop.count, what);
          if (n < 0) body.fail("a negative length of list '" + prop.name + "'");
          body.skip(prop.type, uint64_t(n), what);
        } else if (&e == l.vertex && (p == l.xyz[0] || p == l.xyz[1] || p == l.xyz[2])) {
          const double v = body.real(prop.type, what);
          // With non_finite_positions NaN and infinities are kept (a mesh report counts them);
          // a finite value a float cannot hold is refused either way.
          const bool kept = non_finite_positions && !std::isfinite(v);
          if (!kept && !(std::fabs(v) <= double(std::numeric_limits<float>::max())))
            body.fail(prop.name + " " + std::to_string(v) + " is not a finite float");
          const size_t axis = p == l.xyz[0] ? 0 : p == l.xyz[1] ? 1 : 2;
          mesh.positions[3 * size_t(item) + axis] = float(v);
        } else if (&e == l.vertex && !l.vertex_roles.empty() && l.vertex_roles[p] != Role::kSkip) {
          read_vertex_attribute(body, prop, l.vertex_roles[p], item, mesh);
        } else {
          body.skip(prop.type, 1, what);
        }
      }
      body.end_item();
      if (&e == l.face && l.face_material)
        mesh.face_materials.resize(mesh.triangles.size() / 3, material);
    }
  }
}

// The common binary layout read in parallel: every element before "face" (and "vertex" itself)
// of scalar properties only, x, y, z float or double, and a face element of nothing but its index
// list with 32-bit indices and every face a triangle. False (nothing kept) for anything else,
// including every error, which the general pass then reports with its message. Non-finite
// coordinates as read_body takes them (kept only with `non_finite_positions`).
bool read_binary_triangles(std::string_view text, const Header& h, const Layout& l, Mesh& mesh,
                           bool non_finite_positions) {
  if (h.format == Format::kAscii || !l.face || l.face->properties.size() != 1) return false;
  const bool swap = (h.format == Format::kBigEndian) != (std::endian::native == std::endian::big);
  const Property& list = l.face->properties[0];
  if (size_of(list.type) != 4) return false;
  // Where each element starts; the vertex element's item size and x, y, z offsets.
  size_t at = h.body, vertex_start = 0, vertex_size = 0, face_start = 0;
  size_t offsets[3] = {0, 0, 0};
  for (const Element& e : h.elements) {
    if (&e == l.face) {
      face_start = at;
      break;
    }
    size_t size = 0;
    for (size_t p = 0; p < e.properties.size(); ++p) {
      if (e.properties[p].count) return false;
      for (int a = 0; a < 3; ++a)
        if (&e == l.vertex && p == l.xyz[a]) {
          if (e.properties[p].type != Type::kFloat32 && e.properties[p].type != Type::kFloat64)
            return false;
          offsets[a] = size;
        }
      size += size_of(e.properties[p].type);
    }
    if (&e == l.vertex) vertex_start = at, vertex_size = size;
    if (size != 0 && e.count > (text.size() - at) / size) return false;
    at += size_t(e.count) * size;
  }
  if (face_start == 0 || vertex_size == 0) return false;  // no face, or it comes before "vertex"
  const size_t count_size = size_of(*list.count), face_size = count_size + 12;
  const uint64_t faces = l.face->count, vertices = l.vertex->count;
  if (faces > (text.size() - face_start) / face_size) return false;
  // The elements after the faces are skipped, but must be there, as the general pass checks.
  uint64_t left = text.size() - face_start - faces * face_size;
  for (auto e = std::find_if(h.elements.begin(), h.elements.end(),
                             [&](const Element& x) { return &x == l.face; }) +
                1;
       e != h.elements.end(); ++e) {
    uint64_t size = 0;
    for (const Property& p : e->properties) {
      if (p.count) return false;
      size += size_of(p.type);
    }
    if (size != 0 && e->count > left / size) return false;
    left -= e->count * size;
  }

  const auto load = [&](const char* p, size_t n, auto& value) {
    unsigned char bytes[8];
    std::memcpy(bytes, p, n);
    if (swap) std::reverse(bytes, bytes + n);
    std::memcpy(&value, bytes, n);
  };
  std::atomic<bool> fine{true};
  mesh.triangles.resize(3 * size_t(faces));
  tbb::parallel_for(tbb::blocked_range<size_t>(0, size_t(faces), 8192), [&](const auto& r) {
    for (size_t f = r.begin(); f != r.end(); ++f) {
      const char* p = text.data() + face_start + f * face_size;
      uint64_t n = 0;  // the list's length, of an integer type of count_size bytes
      load(p, count_size, n);
      if (n != 3) return fine.store(false);
      for (size_t c = 0; c < 3; ++c) {
        uint32_t index = 0;
        load(p + count_size + 4 * c, 4, index);
        if (index >= vertices) return fine.store(false);  // also a negative int32
        mesh.triangles[3 * f + c] = index;
      }
    }
  });
  if (!fine) return false;
  const Type types[3] = {l.vertex->properties[l.xyz[0]].type, l.vertex->properties[l.xyz[1]].type,
                         l.vertex->properties[l.xyz[2]].type};
  tbb::parallel_for(tbb::blocked_range<size_t>(0, size_t(vertices), 8192), [&](const auto& r) {
    for (size_t v = r.begin(); v != r.end(); ++v)
      for (int a = 0; a < 3; ++a) {
        const char* p = text.data() + vertex_start + v * vertex_size + offsets[a];
        double value = 0;
        if (types[a] == Type::kFloat32) {
          float f = 0;
          load(p, 4, f);
          value = f;
        } else {
          load(p, 8, value);
        }
        const bool kept = non_finite_positions && !std::isfinite(value);
        if (!kept && !(std::fabs(value) <= double(std::numeric_limits<float>::max())))
          return fine.store(false);
        mesh.positions[3 * v + size_t(a)] = float(value);
      }
  });
  return fine;
}

}  // namespace

Mesh read_ply(const std::string& path, ImportStats& stats, PlyAttributes* attributes,
              bool non_finite_positions) {
  const MappedFile file(path);
  const std::string_view text = file.text();
  const Header header = HeaderParser(path, text).parse();
  const Layout layout = layout_of(path, header, attributes != nullptr);
  check_counts(path, header, layout, text.size());

  Mesh mesh;
  mesh.name = std::filesystem::path(path).filename().string();
  mesh.positions.resize(3 * size_t(layout.vertex->count));
  if (layout.colors) mesh.colors.assign(4 * size_t(layout.vertex->count), 1.0f);
  if (layout.uvs) mesh.uvs.assign(2 * size_t(layout.vertex->count), 0.0f);
  if (layout.face) {
    // Room for the triangles of faces of 3 indices, as many as the bytes left can hold.
    const Property& list = layout.face->properties[layout.indices];
    const uint64_t least_face =
        header.format == Format::kAscii ? 8 : size_of(*list.count) + 3 * size_of(list.type);
    mesh.triangles.reserve(
        3 * size_t(std::min(layout.face->count, (text.size() - header.body) / least_face)));
  }
  const bool plain = !layout.colors && !layout.uvs && !layout.face_material;
  if (plain && read_binary_triangles(text, header, layout, mesh, non_finite_positions)) {
    stats.triangles = mesh.triangle_count();
  } else if (header.format == Format::kAscii) {
    mesh.triangles.clear();
    AsciiBody body(path, text, header.body, header.lines);
    read_body(body, header, layout, mesh, stats, non_finite_positions);
  } else {
    mesh.triangles.clear();
    BinaryBody body(path, text, header.body, header.format == Format::kBigEndian);
    read_body(body, header, layout, mesh, stats, non_finite_positions);
  }
  stats.meshes = 1;
  if (attributes && layout.face_material) {
    attributes->materials = 1;
    for (uint32_t k : mesh.face_materials)
      attributes->materials = std::max(attributes->materials, k + 1);
  }
  return mesh;
}

}  // namespace topovox::io::detail
