#include "amflow/framework/tum_export.hpp"

#include <cmath>
#include <cstdint>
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

// The files' time: the run's, or a replayed bag's (its node and the bag
// time of run time 0, in ns).
struct Stamps {
  std::string bag_node;
  std::int64_t origin_ns = 0;
};

constexpr const char* kOriginSec = ".bag_time_origin.sec";
constexpr const char* kOriginNsec = ".bag_time_origin.nsec";

Stamps resolve_stamps(const fs::path& run, const RunFolderSummary& s, const std::string& stamps) {
  if (stamps == "node") return {};
  const bool any = stamps == "bag";
  if (!any && stamps.rfind("bag:", 0) != 0)
    throw std::runtime_error("--stamps '" + stamps + "': not one of: node, bag, bag:<node>");
  // The bag_player nodes: those that recorded the origin.
  std::vector<std::string> nodes;
  const std::string sec(kOriginSec);
  for (const auto& [key, v] : s.metrics)
    if (key.size() > sec.size() && key.compare(key.size() - sec.size(), sec.size(), sec) == 0)
      nodes.push_back(key.substr(0, key.size() - sec.size()));
  std::string list;
  for (const auto& n : nodes) list += (list.empty() ? "" : ", ") + n;
  if (nodes.empty())
    throw std::runtime_error(run.string() + ": --stamps " + stamps +
                             ": the run replays no bag (no bag_player recorded the metric "
                             "<node>" +
                             sec + "); valid: --stamps node");
  std::string node = any ? nodes.front() : stamps.substr(4);
  if (any && nodes.size() > 1)
    throw std::runtime_error(run.string() + ": --stamps bag: the run replays several bags (" +
                             list + "); name one: --stamps bag:" + nodes.front());
  const auto sec_it = s.metrics.find(node + kOriginSec);
  const auto nsec_it = s.metrics.find(node + kOriginNsec);
  if (sec_it == s.metrics.end())
    throw std::runtime_error(run.string() + ": --stamps " + stamps + ": node '" + node +
                             "' replayed no bag; the nodes that did: " + list);
  const double whole = sec_it->second, ns = nsec_it == s.metrics.end() ? NAN : nsec_it->second;
  if (!(std::isfinite(whole) && std::isfinite(ns) && whole == std::floor(whole) &&
        ns == std::floor(ns) && ns >= 0 && ns < 1e9 && std::fabs(whole) < 9.2e9))
    throw std::runtime_error(run.string() + ": metrics " + node + kOriginSec + " and " + node +
                             kOriginNsec + " are not a time in whole s and ns");
  return {node, static_cast<std::int64_t>(whole) * 1000000000 + static_cast<std::int64_t>(ns)};
}

// t as "<s>.<9 digits>": a run time, or exactly the bag stamp it maps to.
void format_time(char* out, std::size_t n, double t, const Stamps& stamps) {
  if (stamps.bag_node.empty()) {
    std::snprintf(out, n, "%.9f", t);
    return;
  }
  const std::int64_t ns = stamps.origin_ns + std::llround(t * 1e9);
  const std::int64_t a = ns < 0 ? -ns : ns;
  std::snprintf(out, n, "%s%lld.%09lld", ns < 0 ? "-" : "", static_cast<long long>(a / 1000000000),
                static_cast<long long>(a % 1000000000));
}

std::size_t column(const SeriesData& d, const std::string& name) {
  for (std::size_t i = 0; i < d.columns.size(); ++i)
    if (d.columns[i] == name) return i;
  throw std::runtime_error("series '" + d.topic + "' (" + d.type + ") has no column '" + name +
                           "'");
}

TumFile write_tum(const fs::path& run, const SeriesData& d, const fs::path& out_dir, double from,
                  const Stamps& stamps) {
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
  f.bag_node = stamps.bag_node;
  const fs::path tmp = f.file.string() + ".tmp";
  {
    std::ofstream os(tmp);
    if (!os) throw std::runtime_error("cannot write " + tmp.string());
    os << "# " << d.topic << " of " << run.string() << ": t x y z qx qy qz qw (world frame"
       << (stamps.bag_node.empty() ? ""
                                   : "; t: stamps of the bag that " + stamps.bag_node + " replayed")
       << ")\n";
    char line[256], t[40];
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
      format_time(t, sizeof t, d.t[r], stamps);
      std::snprintf(line, sizeof line, "%s %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n", t, d.at(r, c[0]),
                    d.at(r, c[1]), d.at(r, c[2]), q.x(), q.y(), q.z(), q.w());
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
                                const std::vector<std::string>& topics, double from,
                                const std::string& stamps) {
  const RunFolderSummary s = read_run_folder(run_folder);
  if (!s.has_db)
    throw std::runtime_error(run_folder.string() + ": " + s.message);
  const Stamps time_base = resolve_stamps(run_folder, s, stamps);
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
  for (const auto& d : data) out.push_back(write_tum(run_folder, d, out_dir, from, time_base));
  return out;
}

}  // namespace amflow
