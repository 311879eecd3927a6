// Client strings escaped and truncated for messages and logs (see client_text.h).
#include "topovox/wire/client_text.h"

#include <cstdio>

namespace topovox::wire {

namespace {

void append_escaped(std::string& out, unsigned char c, bool escape_double_quote) {
  switch (c) {
    case '\n':
      out += "\\n";
      return;
    case '\r':
      out += "\\r";
      return;
    case '\t':
      out += "\\t";
      return;
    case '\\':
      out += "\\\\";
      return;
    default:
      break;
  }
  if (c == '"' && escape_double_quote) {
    out += "\\\"";
  } else if (c < 0x20 || c >= 0x7f) {
    char hex[8];
    std::snprintf(hex, sizeof hex, "\\x%02x", c);
    out += hex;
  } else {
    out += char(c);
  }
}

std::string escaped(std::string_view s, size_t max_chars, bool escape_double_quote) {
  std::string out;
  const size_t kept = s.size() <= max_chars ? s.size() : max_chars;
  out.reserve(kept + 16);
  for (size_t i = 0; i < kept; ++i)
    append_escaped(out, static_cast<unsigned char>(s[i]), escape_double_quote);
  if (kept < s.size()) out += "...(" + std::to_string(s.size()) + " bytes)";
  return out;
}

}  // namespace

std::string printable(std::string_view s, size_t max_chars) {
  return escaped(s, max_chars, false);
}

std::string echoed(std::string_view s) {
  return "'" + printable(s) + "'";
}

std::string log_quoted(std::string_view s, size_t max_chars) {
  return "\"" + escaped(s, max_chars, true) + "\"";
}

}  // namespace topovox::wire
