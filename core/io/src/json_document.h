// Parsing untrusted JSON documents (scenes, 2D paths) so that a number beyond the range of a
// double is bad input naming its field, not an internal error.
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <string_view>

namespace topovox::io::detail {

// Parses `text`. A number nlohmann cannot hold (1e400, -1e999: it overflows a double) throws
// Error(kInvalidArgument, "<what>: <field>: the number <token> is beyond the range of a double"),
// the field named as the readers name it ("geometry[2].radius"; "(the document)" at the top).
// Syntax errors are left to the caller as json::parse_error (its byte offset words them best).
nlohmann::json parse_json_document(std::string_view text, const std::string& what);

}  // namespace topovox::io::detail
