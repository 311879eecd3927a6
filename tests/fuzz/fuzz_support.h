// Shared by the fuzz targets: what counts as an expected outcome (a topovox::Error: bad input
// refused), untrusted bytes as a scratch file for the readers that take a path, and deadlines.
#pragma once

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <string_view>
#include <typeinfo>

#include "topovox/raster2d.h"
#include "topovox/status.h"
#include "topovox/voxelize.h"

namespace topovox::fuzz {

// A finding: says what and aborts, so that libFuzzer (or the replay) reports the input.
[[noreturn]] inline void finding(const std::string& what) {
  std::fprintf(stderr, "topovox fuzz finding: %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

// TOPOVOX_FUZZ_INTERNAL_IS_FINDING=1 also reports Error(kInternal) ("a bug"), which the targets
// otherwise accept like every Error: bad input must be kInvalidArgument or kResourceExhausted, so
// a campaign with it set finds the inputs that are misreported as internal errors.
inline bool internal_error_is_finding() {
  static const bool on = [] {
    const char* v = std::getenv("TOPOVOX_FUZZ_INTERNAL_IS_FINDING");
    return v && std::string_view(v) == "1";
  }();
  return on;
}

// TOPOVOX_FUZZ_VERBOSE=1 prints each input's outcome (accepted, or the refusal's code and
// message): to see what a seed exercises.
inline bool verbose() {
  static const bool on = [] {
    const char* v = std::getenv("TOPOVOX_FUZZ_VERBOSE");
    return v && std::string_view(v) == "1";
  }();
  return on;
}

// Runs `body` on one input. A topovox::Error is the expected refusal of bad input; any other
// exception escaping is a finding (crashes and sanitizer reports end the process by themselves).
template <class Body>
void run_expecting_errors_only(Body&& body) {
  try {
    body();
    if (verbose()) std::fprintf(stderr, "  accepted\n");
  } catch (const Error& e) {
    if (e.code() == StatusCode::kInternal && internal_error_is_finding())
      finding(std::string("internal error: ") + e.what());
    if (verbose())
      std::fprintf(stderr, "  refused: %s: %s\n", status_code_name(e.code()), e.what());
  } catch (const std::exception& e) {
    finding(std::string("an exception other than topovox::Error escaped (") + typeid(e).name() +
            "): " + e.what());
  } catch (...) {
    finding("an exception of a non-std type escaped");
  }
}

// The readers that take a path get the input as a file under /dev/shm (memory, no disk traffic),
// named with the process id so that libFuzzer's parallel jobs never share one, rewritten for
// every input and removed at exit. A crash leaves it behind: topovox-fuzz-<pid>-* is safe to
// delete.
class ScratchFile {
 public:
  explicit ScratchFile(const std::string& extension);
  ~ScratchFile();
  ScratchFile(const ScratchFile&) = delete;
  ScratchFile& operator=(const ScratchFile&) = delete;

  // Replaces the file's contents with the input; returns its path.
  const std::string& write(const uint8_t* data, size_t size);
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// A folder of the same kind (for scene files that name meshes beside them), removed at exit with
// what is in it.
class ScratchDir {
 public:
  ScratchDir();
  ~ScratchDir();
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;

  // Writes `contents` to the file `name` inside; returns its path.
  std::string add_file(const std::string& name, std::string_view contents) const;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// A token whose deadline is `seconds` from now: every run that takes a token gets a short one, so
// that an input too slow for the limits is refused (kDeadlineExceeded) in about that time; one
// that does not stop is a hang, which libFuzzer's -timeout reports.
inline void set_deadline_in(CancelToken& token, double seconds) {
  token.set_deadline(std::chrono::steady_clock::now() +
                     std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                         std::chrono::duration<double>(seconds)));
}
inline constexpr double kDeadlineSeconds = 1.0;

// rasterize() with a token of kDeadlineSeconds, then its documented result checked: pixels inside
// the image, sorted by y then x, each once, and with path_index one path index below the path
// count per pixel. A violation is a finding.
void rasterize_and_check(const raster2d::RasterInput& input, raster2d::RasterOptions options);

}  // namespace topovox::fuzz
