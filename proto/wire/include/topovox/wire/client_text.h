// Strings a client sent, as the server repeats them in error messages and log lines: escaped (no
// control character can start a forged log line or reach a terminal) and truncated, in one place.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace topovox::wire {

// Characters of a client string kept in an error message or a log line; the rest becomes "...".
inline constexpr size_t kEchoedChars = 64;

// `s` with every byte outside printable ASCII (and the backslash) written as \n, \r, \t or \xNN,
// cut after `max_chars` characters of the input with "..." and its length appended:
// "abc...(1048576 bytes)". The result is one line of printable ASCII.
std::string printable(std::string_view s, size_t max_chars = kEchoedChars);

// printable(s) in single quotes, for error messages: "target: unknown target 'banana'".
std::string echoed(std::string_view s);

// printable(s, max_chars) in double quotes with '"' escaped too, for key="value" log fields.
std::string log_quoted(std::string_view s, size_t max_chars = kEchoedChars);

// The longest status message the server sends (gRPC carries it in a header; clients refuse
// headers over 8 KiB): longer ones are cut with "...".
inline constexpr size_t kMaxStatusMessage = 1024;

}  // namespace topovox::wire
