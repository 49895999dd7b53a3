#include "amflow/cloud/cloud_io.hpp"

#include <fcntl.h>
#include <pcl/PCLPointCloud2.h>
#include <pcl/common/io.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <initializer_list>
#include <stdexcept>
#include <string>

#include "amflow/internal/child_process.hpp"

namespace amflow::cloud {
namespace {

namespace fs = std::filesystem;

enum class Format { pcd, ply };

std::string where(const fs::path& p) { return "cloud '" + p.string() + "': "; }

Format format_of(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".pcd") return Format::pcd;
  if (ext == ".ply") return Format::ply;
  throw std::runtime_error(where(p) + "unknown extension '" + p.extension().string() +
                           "' (.pcd or .ply)");
}

const pcl::PCLPointField* find_field(const pcl::PCLPointCloud2& c,
                                     std::initializer_list<const char*> names) {
  for (const char* n : names)
    for (const auto& f : c.fields)
      if (f.name == n) return &f;
  return nullptr;
}

// One value of a field of any of PCL's numeric types, as float.
float value_at(const std::uint8_t* p, std::uint8_t type) {
  auto get = [p](auto v) {
    std::memcpy(&v, p, sizeof v);
    return static_cast<float>(v);
  };
  switch (type) {
    case pcl::PCLPointField::INT8:
      return get(std::int8_t{});
    case pcl::PCLPointField::UINT8:
      return get(std::uint8_t{});
    case pcl::PCLPointField::INT16:
      return get(std::int16_t{});
    case pcl::PCLPointField::UINT16:
      return get(std::uint16_t{});
    case pcl::PCLPointField::INT32:
      return get(std::int32_t{});
    case pcl::PCLPointField::UINT32:
      return get(std::uint32_t{});
    case pcl::PCLPointField::FLOAT32:
      return get(float{});
    case pcl::PCLPointField::FLOAT64:
      return get(double{});
    default:
      return 0.0f;  // not reached: checked by the caller
  }
}

// PCL's blob to our cloud, every size checked against the data (a parser
// that let a corrupt file through must not make us read past it).
Cloud convert(const pcl::PCLPointCloud2& c, const fs::path& p) {
  const pcl::PCLPointField* f[4] = {find_field(c, {"x"}), find_field(c, {"y"}),
                                    find_field(c, {"z"}),
                                    find_field(c, {"intensity", "scalar_intensity"})};
  if (!f[0] || !f[1] || !f[2]) {
    std::string names;
    for (const auto& g : c.fields) names += (names.empty() ? "" : " ") + g.name;
    throw std::runtime_error(
        where(p) + "no x, y and z fields (fields: " + (names.empty() ? "none" : names) + ")");
  }
  const std::uint64_t w = c.width, h = c.height, step = c.point_step;
  for (const auto* g : f) {
    if (!g) continue;
    const std::uint64_t size = pcl::getFieldSize(g->datatype);
    if (size == 0 || g->count < 1 || g->offset + size > step)
      throw std::runtime_error(where(p) + "field '" + g->name + "' has type " +
                               std::to_string(g->datatype) + " at offset " +
                               std::to_string(g->offset) + " of a " + std::to_string(step) +
                               "-byte point");
  }
  if (w == 0 || h == 0) return {};
  if (c.row_step < w * step || static_cast<std::uint64_t>(c.data.size()) / h < c.row_step)
    throw std::runtime_error(where(p) + std::to_string(w) + " x " + std::to_string(h) +
                             " points of " + std::to_string(step) + " bytes need " +
                             std::to_string(w * h * step) + " bytes of data, the file gave " +
                             std::to_string(c.data.size()));
  Cloud out;
  const std::size_t n = static_cast<std::size_t>(w * h);
  out.points.resize(n);
  if (f[3]) out.intensity.resize(n);
  std::size_t i = 0;
  for (std::uint64_t r = 0; r < h; ++r)
    for (std::uint64_t col = 0; col < w; ++col, ++i) {
      const std::uint8_t* pt = c.data.data() + r * c.row_step + col * step;
      for (int k = 0; k < 3; ++k) out.points[i][k] = value_at(pt + f[k]->offset, f[k]->datatype);
      if (f[3]) out.intensity[i] = value_at(pt + f[3]->offset, f[3]->datatype);
    }
  return out;
}

Cloud parse(const fs::path& p, Format fmt) {
  pcl::PCLPointCloud2 blob;
  Eigen::Vector4f origin;
  Eigen::Quaternionf orientation;
  int version = 0;
  int r;
  if (fmt == Format::pcd) {
    pcl::PCDReader reader;
    r = reader.read(p.string(), blob, origin, orientation, version);
  } else {
    pcl::PLYReader reader;
    r = reader.read(p.string(), blob, origin, orientation, version);
  }
  if (r < 0) throw std::runtime_error(where(p) + "PCL could not read it");
  return convert(blob, p);
}

// ------------------------------------------------------------ the child
//
// The child parses, then sends back one message on a pipe: 'E' and the error
// text, or 'C', the point count (u64), 1 if it has intensity, the points,
// the intensities. PCL's own messages (stderr, in the child a temporary
// file) are appended to an error: they say what PCL disliked.

constexpr int kBaseTimeoutMs = 60'000;

// In the child: a failed write to the parent ends it (the parent reports
// the malformed result).
void write_all(int fd, const void* data, std::size_t n) {
  if (!internal::write_all(fd, data, n)) _exit(6);
}

// PCL's messages from the child's stderr file: escape sequences (colours)
// removed, lines joined, at most 1000 characters.
std::string pcl_messages(int fd) {
  std::string s(4096, '\0');
  if (lseek(fd, 0, SEEK_SET) != 0) return {};
  const ssize_t n = read(fd, s.data(), s.size());
  s.resize(n > 0 ? static_cast<std::size_t>(n) : 0);
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '\033') {
      while (i < s.size() && !std::isalpha(static_cast<unsigned char>(s[i]))) ++i;
      continue;
    }
    if (s[i] == '\n') {
      if (!out.empty() && out.back() != ' ') out += "; ";
      continue;
    }
    out += s[i];
  }
  while (!out.empty() && (out.back() == ' ' || out.back() == ';')) out.pop_back();
  if (out.size() > 1000) out.resize(1000);
  return out;
}

// The child's side: parse, then send 'C' n has_i points [intensities], or
// 'E' and the error text (exit status 3).
int run_child(const fs::path& p, Format fmt, int out_fd) {
  std::FILE* err = std::tmpfile();
  if (err) dup2(fileno(err), STDERR_FILENO);
  try {
    const Cloud c = parse(p, fmt);
    const std::uint64_t n = c.points.size();
    const std::uint8_t has_i = c.intensity.empty() ? 0 : 1;
    write_all(out_fd, "C", 1);
    write_all(out_fd, &n, sizeof n);
    write_all(out_fd, &has_i, 1);
    write_all(out_fd, c.points.data(), n * sizeof(Eigen::Vector3f));
    if (has_i) write_all(out_fd, c.intensity.data(), n * sizeof(float));
    return 0;
  } catch (const std::exception& e) {
    std::string msg = e.what();
    std::fflush(stderr);
    const std::string pcl = err ? pcl_messages(STDERR_FILENO) : std::string();
    if (!pcl.empty()) msg += " (PCL: " + pcl + ")";
    write_all(out_fd, "E", 1);
    write_all(out_fd, msg.data(), msg.size());
    return 3;
  }
}

Cloud decode(const std::string& msg, const fs::path& p) {
  const std::string corrupt = where(p) + "the reading process sent a malformed result";
  if (msg.size() < 10 || msg[0] != 'C') throw std::runtime_error(corrupt);
  std::uint64_t n = 0;
  std::memcpy(&n, msg.data() + 1, sizeof n);
  const bool has_i = msg[9] != 0;
  const std::uint64_t per = sizeof(Eigen::Vector3f) + (has_i ? sizeof(float) : 0);
  if ((msg.size() - 10) / per != n || (msg.size() - 10) % per != 0)
    throw std::runtime_error(corrupt);
  Cloud c;
  if (n == 0) return c;  // (memcpy of null pointers, even of 0 bytes, is undefined)
  c.points.resize(n);
  std::memcpy(static_cast<void*>(c.points.data()), msg.data() + 10, n * sizeof(Eigen::Vector3f));
  if (has_i) {
    c.intensity.resize(n);
    std::memcpy(c.intensity.data(), msg.data() + 10 + n * sizeof(Eigen::Vector3f),
                n * sizeof(float));
  }
  return c;
}

}  // namespace

Cloud read_cloud(const fs::path& p) {
  const Format fmt = format_of(p);
  std::error_code ec;
  const auto size = fs::file_size(p, ec);
  if (ec) throw std::runtime_error(where(p) + "cannot read it: " + ec.message());
  if (!fs::is_regular_file(p, ec)) throw std::runtime_error(where(p) + "not a regular file");

  const int timeout_ms = kBaseTimeoutMs + static_cast<int>(std::min<std::uintmax_t>(
                                              size / (10u << 20) * 1000, 3'600'000));
  const internal::ChildOutcome child = internal::run_in_child(
      [&](int fd) { return run_child(p, fmt, fd); }, std::chrono::milliseconds(timeout_ms));
  if (!child.started)
    throw std::runtime_error(where(p) +
                             "cannot start its reader: " + std::strerror(child.start_errno));
  const int st = child.status;
  const std::string& msg = child.output;
  if (child.timed_out)
    throw std::runtime_error(where(p) + "PCL did not finish reading it in " +
                             std::to_string(timeout_ms / 1000) +
                             " s (a corrupt file? the reading process was killed)");
  if (WIFSIGNALED(st))
    throw std::runtime_error(where(p) + "PCL crashed reading it (signal " +
                             internal::signal_text(WTERMSIG(st)) +
                             "): the file is corrupt or truncated (PCL trusts the sizes in a "
                             "file's header; see docs/reliability.md)");
  if (WIFEXITED(st) && WEXITSTATUS(st) == 3 && !msg.empty() && msg[0] == 'E')
    throw std::runtime_error(msg.substr(1));
  if (!WIFEXITED(st) || WEXITSTATUS(st) != 0)
    throw std::runtime_error(where(p) + "the reading process failed with exit status " +
                             std::to_string(WIFEXITED(st) ? WEXITSTATUS(st) : -1));
  return decode(msg, p);
}

void write_cloud(const fs::path& p, const Cloud& cloud, bool binary) {
  const Format fmt = format_of(p);
  const std::size_t n = cloud.points.size();
  const bool has_i = !cloud.intensity.empty();
  if (has_i && cloud.intensity.size() != n)
    throw std::runtime_error(where(p) + std::to_string(cloud.intensity.size()) +
                             " intensities for " + std::to_string(n) + " points");
  if (n > 0xffffffffu) throw std::runtime_error(where(p) + "over 2^32 points");
  pcl::PCLPointCloud2 blob;
  const char* names[4] = {"x", "y", "z", "intensity"};
  for (std::uint32_t k = 0; k < (has_i ? 4u : 3u); ++k) {
    pcl::PCLPointField f;
    f.name = names[k];
    f.offset = 4 * k;
    f.datatype = pcl::PCLPointField::FLOAT32;
    f.count = 1;
    blob.fields.push_back(f);
  }
  blob.point_step = has_i ? 16 : 12;
  blob.width = static_cast<std::uint32_t>(n);
  blob.height = 1;
  blob.row_step = blob.point_step * blob.width;
  blob.is_dense = std::all_of(cloud.points.begin(), cloud.points.end(),
                              [](const Eigen::Vector3f& v) { return v.allFinite(); });
  blob.data.resize(static_cast<std::size_t>(blob.row_step));
  for (std::size_t i = 0; i < n; ++i) {
    std::uint8_t* d = blob.data.data() + i * blob.point_step;
    std::memcpy(d, cloud.points[i].data(), 12);
    if (has_i) std::memcpy(d + 12, &cloud.intensity[i], 4);
  }

  // The temporary file: beside the target (same file system, so rename is
  // atomic), with the target's extension (PCL's writers look at nothing
  // else, but a leftover should say what it is).
  const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  const fs::path tmp =
      dir / ("." + p.stem().string() + ".tmp" + std::to_string(getpid()) + p.extension().string());
  int r;
  const Eigen::Vector4f origin = Eigen::Vector4f::Zero();
  const Eigen::Quaternionf orientation = Eigen::Quaternionf::Identity();
  if (fmt == Format::pcd) {
    pcl::PCDWriter w;
    r = binary ? w.writeBinary(tmp.string(), blob, origin, orientation)
               : w.writeASCII(tmp.string(), blob, origin, orientation, 8);
  } else {
    pcl::PLYWriter w;
    r = w.write(tmp.string(), blob, origin, orientation, binary, /*use_camera=*/false);
  }
  std::error_code ec;
  if (r < 0) {
    fs::remove(tmp, ec);
    throw std::runtime_error(where(p) + "PCL could not write it (to " + tmp.string() + ")");
  }
  // On disk before it takes the name: a crash then leaves the old file or
  // the new one, whole.
  const int fd = open(tmp.c_str(), O_RDONLY | O_CLOEXEC);
  const bool synced = fd >= 0 && fsync(fd) == 0;
  const int e = errno;
  if (fd >= 0) close(fd);
  if (!synced) {
    fs::remove(tmp, ec);
    throw std::runtime_error(where(p) + "cannot flush " + tmp.string() + ": " + std::strerror(e));
  }
  fs::rename(tmp, p, ec);
  if (ec) {
    std::error_code ec2;
    fs::remove(tmp, ec2);
    throw std::runtime_error(where(p) + "cannot rename " + tmp.string() +
                             " to it: " + ec.message());
  }
  const int dfd = open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    fsync(dfd);  // the rename itself on disk; a failure here loses nothing written
    close(dfd);
  }
}

}  // namespace amflow::cloud
