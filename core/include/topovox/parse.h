// Strict numbers from text (command-line flags, environment variables): the whole string must be
// the number, in range and finite. Shared by the CLI and the server so both refuse alike.
#pragma once

#include <cstdint>
#include <string>

namespace topovox {

// An integer in [lo, hi]. Throws Error(kInvalidArgument) naming `what` ("--tile: 'x' is not an
// integer", "--tile: 9 is outside [8, 1024]").
int64_t parse_int(const std::string& what, const std::string& text, int64_t lo, int64_t hi);

// A finite double. Throws Error(kInvalidArgument) naming `what`.
double parse_double(const std::string& what, const std::string& text);

}  // namespace topovox
