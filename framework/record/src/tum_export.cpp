#include "amflow/framework/tum_export.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

#include "amflow/framework/run_db.hpp"
#include "amflow/math/rotation.hpp"

namespace amflow {
namespace fs = std::filesystem;

namespace {

constexpr const char* kBaseState = "amflow.msgs.BaseState";
constexpr const char* kPose = "amflow.msgs.Pose";

std::size_t column(const SeriesData& d, const std::string& name) {
  for (std::size_t i = 0; i < d.columns.size(); ++i)
    if (d.columns[i] == name) return i;
  throw std::runtime_error("series '" + d.topic + "' (" + d.type + ") has no column '" + name +
                           "'");
}

TumFile write_tum(const fs::path& run, const SeriesData& d, const fs::path& out_dir,
                  double from) {
  const bool base = d.type == kBaseState;
  // BaseState: p, eta = (roll, pitch, yaw) with R = Rz Ry Rx; Pose: position
  // and the quaternion (w, x, y, z).
  const std::vector<std::string> names =
      base ? std::vector<std::string>{"p.x", "p.y", "p.z", "eta.x", "eta.y", "eta.z"}
           : std::vector<std::string>{"position.x",    "position.y",    "position.z",
                                      "orientation.w", "orientation.x", "orientation.y",
                                      "orientation.z"};
  std::vector<std::size_t> c;
  for (const auto& n : names) c.push_back(column(d, n));
  TumFile f;
  f.topic = d.topic;
  f.file = out_dir / (d.topic + ".tum");
  const fs::path tmp = f.file.string() + ".tmp";
  {
    std::ofstream os(tmp);
    if (!os) throw std::runtime_error("cannot write " + tmp.string());
    os << "# " << d.topic << " of " << run.string() << ": t x y z qx qy qz qw (world frame)\n";
    char line[256];
    for (std::size_t r = 0; r < d.t.size(); ++r) {
      bool finite = std::isfinite(d.t[r]);
      for (std::size_t k : c) finite = finite && std::isfinite(d.at(r, k));
      if (!finite || d.t[r] < from) {
        ++f.skipped;
        continue;
      }
      Eigen::Quaterniond q;
      if (base) {
        q = Eigen::Quaterniond(math::euler_zyx_to_rotation(
            Eigen::Vector3d(d.at(r, c[3]), d.at(r, c[4]), d.at(r, c[5]))));
      } else {
        q = Eigen::Quaterniond(d.at(r, c[3]), d.at(r, c[4]), d.at(r, c[5]), d.at(r, c[6]));
        if (!(q.norm() > 1e-9)) {
          ++f.skipped;
          continue;
        }
      }
      q.normalize();
      if (q.w() < 0) q.coeffs() *= -1.0;
      std::snprintf(line, sizeof line, "%.9f %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n", d.t[r],
                    d.at(r, c[0]), d.at(r, c[1]), d.at(r, c[2]), q.x(), q.y(), q.z(), q.w());
      os << line;
      ++f.rows;
    }
    os.flush();
    if (!os) throw std::runtime_error("cannot write " + tmp.string());
  }
  fs::rename(tmp, f.file);
  return f;
}

}  // namespace

std::vector<TumFile> export_tum(const fs::path& run_folder, const fs::path& out_dir,
                                const std::vector<std::string>& topics, double from) {
  const RunFolderSummary s = read_run_folder(run_folder);
  if (!s.has_db)
    throw std::runtime_error(run_folder.string() + ": " + s.message);
  std::vector<std::string> pose_topics;
  for (const auto& se : s.series)
    if (se.type == kBaseState || se.type == kPose) pose_topics.push_back(se.topic);
  auto list = [&] {
    std::string l;
    for (const auto& t : pose_topics) l += (l.empty() ? "" : ", ") + t;
    return l.empty() ? std::string("none") : l;
  };
  std::vector<std::string> want = topics.empty() ? pose_topics : topics;
  if (want.empty())
    throw std::runtime_error(run_folder.string() +
                             " records no pose series (amflow.msgs.BaseState or Pose): add them "
                             "to the pipeline's record: list");
  // Every name checked before any file is written.
  std::vector<SeriesData> data;
  for (const auto& t : want) {
    bool known = false;
    for (const auto& se : s.series) known = known || se.topic == t;
    if (!known)
      throw std::runtime_error(run_folder.string() + " records no series '" + t +
                               "'; its pose series: " + list());
    SeriesData d = read_series(run_folder, t);
    if (d.type != kBaseState && d.type != kPose)
      throw std::runtime_error(run_folder.string() + ": series '" + t + "' is " + d.type +
                               ", not a pose (amflow.msgs.BaseState or Pose); its pose series: " +
                               list());
    data.push_back(std::move(d));
  }
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) throw std::runtime_error("cannot create " + out_dir.string() + ": " + ec.message());
  std::vector<TumFile> out;
  for (const auto& d : data) out.push_back(write_tum(run_folder, d, out_dir, from));
  return out;
}

}  // namespace amflow
