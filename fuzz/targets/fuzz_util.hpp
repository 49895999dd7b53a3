#pragma once
/// @file
/// Helpers shared by the fuzz targets: a private scratch folder per process
/// (the readers take paths, so the input bytes become files), and splitting
/// one input into several files.

#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

namespace amflow::fuzz {

/// A folder of this process's own under $TMPDIR (made once, removed at exit):
/// libFuzzer's -fork/-jobs workers each get their own.
inline const std::filesystem::path& scratch_dir() {
  static const std::filesystem::path dir = [] {
    const char* t = std::getenv("TMPDIR");
    std::string tmpl = std::string(t && *t ? t : "/tmp") + "/amflow-fuzz-XXXXXX";
    if (!mkdtemp(tmpl.data())) std::abort();
    static struct Cleanup {
      std::filesystem::path p;
      ~Cleanup() {
        std::error_code ec;
        std::filesystem::remove_all(p, ec);
      }
    } cleanup{tmpl};
    return std::filesystem::path(tmpl);
  }();
  return dir;
}

/// Writes `bytes` to scratch_dir()/name (folders made as needed) and
/// returns the path.
inline std::filesystem::path write_file(const std::string& name, std::string_view bytes) {
  const std::filesystem::path p = scratch_dir() / name;
  std::filesystem::create_directories(p.parent_path());
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!f) std::abort();
  return p;
}

/// Splits `text` at every line that is exactly `sep` (the line and its
/// newline removed): part 0 is what precedes the first such line.
inline std::vector<std::string_view> split_parts(std::string_view text, std::string_view sep) {
  std::vector<std::string_view> parts;
  std::size_t start = 0, line = 0;
  while (line <= text.size()) {
    std::size_t end = text.find('\n', line);
    if (end == std::string_view::npos) end = text.size();
    if (text.substr(line, end - line) == sep) {
      parts.push_back(text.substr(start, line - start));
      start = end + 1 > text.size() ? text.size() : end + 1;
    }
    line = end + 1;
  }
  parts.push_back(text.substr(start));
  return parts;
}

/// The lines of `text` (without their newlines).
inline std::vector<std::string_view> split_lines(std::string_view text) {
  std::vector<std::string_view> lines;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    lines.push_back(text.substr(start, end - start));
    start = end + 1;
  }
  return lines;
}

inline std::string_view as_text(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

}  // namespace amflow::fuzz
