#include "amflow/lio/scan_io.hpp"

#include <charconv>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

namespace amflow::lio {

namespace {

// Header lines longer than this are not PLY (and getline would otherwise
// read a whole binary file into one string).
constexpr std::size_t kMaxHeaderLine = 4096;

}  // namespace

std::vector<Eigen::Vector3f> read_ply(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::runtime_error(p.string() + ": cannot open");
  int lineno = 0;
  auto fail = [&](const std::string& what) -> std::runtime_error {
    return std::runtime_error(p.string() + ":" + std::to_string(lineno) + ": " + what);
  };
  std::string line;
  auto next_line = [&]() {
    line.clear();
    char c;
    while (in.get(c) && c != '\n') {
      if (line.size() == kMaxHeaderLine) throw fail("header line longer than 4096 bytes");
      line += c;
    }
    if (!in && line.empty()) return false;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    ++lineno;
    return true;
  };
  if (!next_line() || line != "ply") throw fail("not a PLY file (no 'ply' first line)");
  // The stoul of the test's reader threw std::invalid_argument on a bad
  // count and n * props could overflow: every field is checked here, and
  // the count against the file's size before anything is allocated.
  std::size_t n = 0, props = 0;
  bool binary = false, have_vertex = false, ended = false;
  const char* const axes[3] = {"x", "y", "z"};
  while (next_line()) {
    std::istringstream ls(line);
    std::string w, a, b, extra;
    ls >> w >> a >> b;
    if (w == "end_header") {
      ended = true;
      break;
    }
    if (w == "comment" || w == "obj_info" || w.empty()) continue;
    if (w == "format") {
      if (a != "binary_little_endian")
        throw fail("format '" + a + "' not supported; expected binary_little_endian");
      binary = true;
    } else if (w == "element") {
      if (a != "vertex" || have_vertex)
        throw fail("element '" + a + "': only one 'vertex' element is supported");
      const auto r = std::from_chars(b.data(), b.data() + b.size(), n);
      if (b.empty() || r.ec != std::errc() || r.ptr != b.data() + b.size())
        throw fail("vertex count '" + b + "' is not a non-negative integer");
      have_vertex = true;
    } else if (w == "property") {
      if (!have_vertex) throw fail("property before the vertex element");
      if (a != "float") throw fail("property '" + b + "' is " + a + "; only float is supported");
      if (props < 3 && b != axes[props])
        throw fail("property '" + b + "': the first three must be x y z");
      ++props;
    } else {
      throw fail("unknown header keyword '" + w + "'");
    }
  }
  if (!ended) throw fail("no end_header");
  if (!binary) throw fail("no 'format binary_little_endian' line");
  if (!have_vertex || props < 3) throw fail("no vertex element with float x y z");
  const auto data_start = in.tellg();
  in.seekg(0, std::ios::end);
  const auto data_bytes = static_cast<std::size_t>(in.tellg() - data_start);
  in.seekg(data_start);
  const std::size_t stride = props * sizeof(float);
  if (n > data_bytes / stride)
    throw fail("truncated: " + std::to_string(n) + " vertices of " + std::to_string(stride) +
               " bytes need more than the " + std::to_string(data_bytes) +
               " bytes after the header");
  std::vector<float> buf(n * props);
  in.read(reinterpret_cast<char*>(buf.data()), static_cast<std::streamsize>(buf.size() * 4));
  if (!in) throw fail("truncated vertex data");
  std::vector<Eigen::Vector3f> out(n);
  for (std::size_t i = 0; i < n; ++i)
    out[i] = {buf[i * props], buf[i * props + 1], buf[i * props + 2]};
  return out;
}

}  // namespace amflow::lio
