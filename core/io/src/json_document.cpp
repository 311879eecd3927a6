// parse_json_document (json_document.h): a plain parse, and on a number overflow a second parse
// that follows the fields down to the number, to name it.
#include "json_document.h"

#include <string_view>
#include <vector>

#include "topovox/status.h"

namespace topovox::io::detail {

namespace {

using nlohmann::json;

// nlohmann's id for "number overflow parsing '<token>'".
constexpr int kNumberOverflow = 406;

// The field being parsed, kept up to date by a parser callback: one level per open object (its
// current key) or array (the index of its current element).
class FieldTrail {
 public:
  bool on_event(json::parse_event_t event, const json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start:
        levels_.push_back({false, 0, {}});
        break;
      case json::parse_event_t::array_start:
        levels_.push_back({true, 0, {}});
        break;
      case json::parse_event_t::key:
        levels_.back().key = parsed.get<std::string>();
        break;
      case json::parse_event_t::value:
        element_done();
        break;
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end:
        levels_.pop_back();
        element_done();
        break;
    }
    return true;
  }

  std::string where() const {
    std::string out;
    for (const Level& l : levels_)
      out += l.array ? "[" + std::to_string(l.index) + "]" : (out.empty() ? "" : ".") + l.key;
    return out.empty() ? "(the document)" : out;
  }

 private:
  struct Level {
    bool array;
    size_t index;
    std::string key;
  };
  void element_done() {
    if (!levels_.empty() && levels_.back().array) ++levels_.back().index;
  }
  std::vector<Level> levels_;
};

// The quoted token of nlohmann's "number overflow parsing '1e400'".
std::string overflowing_token(const json::out_of_range& e) {
  const std::string_view m = e.what();
  const size_t open = m.find('\''), close = m.rfind('\'');
  return open == std::string_view::npos || close <= open
             ? std::string("a number")
             : std::string(m.substr(open + 1, close - open - 1));
}

}  // namespace

json parse_json_document(std::string_view text, const std::string& what) {
  try {
    return json::parse(text);
  } catch (const json::out_of_range& e) {
    if (e.id != kNumberOverflow) throw;
    FieldTrail trail;
    try {
      [[maybe_unused]] const json again =
          json::parse(text, [&](int, json::parse_event_t event, json& parsed) {
            return trail.on_event(event, parsed);
          });
    } catch (const json::out_of_range&) {
      throw Error(StatusCode::kInvalidArgument, what + ": " + trail.where() + ": the number " +
                                                    overflowing_token(e) +
                                                    " is beyond the range of a double");
    }
    throw;  // the second parse found no overflow: cannot happen, report the first
  }
}

}  // namespace topovox::io::detail
