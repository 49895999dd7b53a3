#include "amflow/framework/run_dir.hpp"

#include <sqlite3.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "amflow/version.hpp"

namespace fs = std::filesystem;

namespace amflow {

namespace {

std::string timestamp(const char* fmt) {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&now, &tm);
  std::ostringstream os;
  os << std::put_time(&tm, fmt);
  return os.str();
}

}  // namespace

RunDirectory::RunDirectory(const fs::path& out_root, const PipelineConfig& cfg) {
  started_ = timestamp("%Y-%m-%dT%H:%M:%SZ");
  std::string leaf = timestamp("%Y%m%d-%H%M%S") + "-seed" + std::to_string(cfg.clock.seed);
  if (!cfg.variant.empty()) leaf += "-" + cfg.variant;
  fs::path base = out_root / cfg.name / leaf;
  fs::path p = base;
  for (int i = 2; fs::exists(p); ++i) p = base.string() + "-" + std::to_string(i);
  open(p);
}

RunDirectory RunDirectory::at(const fs::path& folder) {
  RunDirectory d;
  d.started_ = timestamp("%Y-%m-%dT%H:%M:%SZ");
  d.open(folder);
  return d;
}

void RunDirectory::open(const fs::path& folder) {
  path_ = folder;
  std::error_code ec;
  fs::create_directories(path_, ec);
  if (ec)
    throw std::runtime_error("cannot create run folder " + path_.string() + ": " + ec.message());
  log_.open(path_ / "log.txt");
  if (!log_) throw std::runtime_error("cannot write " + (path_ / "log.txt").string());
}

void RunDirectory::log_line(const std::string& line) {
  if (log_) log_ << line << std::endl;  // flushed: a crash loses no line
}

void RunDirectory::write_pipeline(const ResolvedGraph& g) {
  std::ofstream out(path_ / "pipeline.yaml");
  out << "# Resolved pipeline: includes merged, variables substituted, overrides applied,\n"
         "# every default filled in. `amflow run` on this file reproduces the run.\n";
  out << to_yaml(resolved_document(g));
}

void RunDirectory::write_provenance(const Provenance& p) {
  const std::string text = provenance_text(p);
  const fs::path file = path_ / "provenance.json", tmp = path_ / "provenance.json.tmp";
  {
    std::ofstream out(tmp);
    out << text;
    out.close();
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
  }
  fs::rename(tmp, file);
  provenance_ = flatten_provenance(provenance_json(p));
}

std::string metrics_json(const RunResult& r) {
  nlohmann::ordered_json j = nlohmann::ordered_json::object();
  for (const auto& [k, v] : r.metrics) {
    if (std::isfinite(v))
      j[k] = v;
    else
      j[k] = nullptr;  // JSON has no NaN; null keeps the key visible
  }
  return j.dump(2) + "\n";
}

std::string ages_csv(const RunResult& r) {
  std::string s = "node,input,producer,count,negative,mean_ms,p50_ms,p90_ms,p99_ms,max_ms\n";
  auto num = [&s](double v) {
    s += ',';
    if (std::isfinite(v)) {
      char b[32];
      std::snprintf(b, sizeof b, "%.6g", v);
      s += b;
    }  // empty: nothing measured
  };
  for (const auto& a : r.ages) {
    // Node, input and output names are identifiers; the producer of an
    // input fed twice is "a.x,b.y": quoted.
    s += a.node + "," + a.input + ",\"" + a.producer + "\"," + std::to_string(a.count) + "," +
         std::to_string(a.negative);
    for (double v : {a.mean_ms, a.p50_ms, a.p90_ms, a.p99_ms, a.max_ms}) num(v);
    s += "\n";
  }
  return s;
}

std::map<std::string, std::string> RunDirectory::run_info(const ResolvedGraph& g) const {
  std::map<std::string, std::string> info;
  const auto& c = *g.pipeline;
  info["name"] = c.name;
  info["pipeline_file"] = c.file.string();
  info["variant"] = c.variant;
  info["seed"] = std::to_string(c.clock.seed);
  info["mode"] = to_string(c.clock.mode);
  info["duration"] = std::to_string(c.clock.duration);
  info["started_utc"] = started_;
  info["amflow_version"] = AMFLOW_SDK_VERSION;
  info["sdk_abi"] = std::to_string(AMFLOW_SDK_ABI_VERSION);
  return info;
}

void RunDirectory::begin_recording(const ResolvedGraph& g, Recorder& rec) {
  rec_ = &rec;
  auto info = run_info(g);
  // When recording began, to relate the commits' wall_seconds to the wall clock.
  char unix_time[32];
  std::snprintf(unix_time, sizeof unix_time, "%.6f",
                std::chrono::duration<double>(
                    std::chrono::system_clock::now().time_since_epoch())
                    .count());
  info["recording_started_unix"] = unix_time;
  db_ = std::make_unique<RunDatabase>(path_ / "run.db", g, info, provenance_);
}

void RunDirectory::checkpoint(const RunResult& so_far) {
  if (!db_ || !rec_) return;
  db_->commit(*rec_, so_far, so_far.wall_seconds, std::move(events_));
  events_.clear();
}

void RunDirectory::write_results(const ResolvedGraph& g, const RunResult& r, Recorder& rec) {
  {
    std::ofstream out(path_ / "metrics.json.tmp");
    out << metrics_json(r);
    out.close();
    if (!out) throw std::runtime_error("cannot write " + (path_ / "metrics.json.tmp").string());
  }
  fs::rename(path_ / "metrics.json.tmp", path_ / "metrics.json");
  if (!r.ages.empty()) {
    std::ofstream out(path_ / "ages.csv");
    out << ages_csv(r);
    out.close();
    if (!out) throw std::runtime_error("cannot write " + (path_ / "ages.csv").string());
  }
  if (!db_) begin_recording(g, rec);
  std::map<std::string, std::string> info;
  info["status"] = to_string(r.status);
  info["message"] = r.message;
  db_->finish(rec, r, info, std::move(events_));
  events_.clear();
}

}  // namespace amflow
