#include "amflow/framework/run_dir.hpp"

#include <sqlite3.h>

#include <chrono>
#include <cmath>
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

class Db {
 public:
  explicit Db(const fs::path& file) {
    if (sqlite3_open(file.c_str(), &db_) != SQLITE_OK) {
      const std::string msg = db_ ? sqlite3_errmsg(db_) : "out of memory";
      sqlite3_close(db_);
      throw std::runtime_error("cannot create " + file.string() + ": " + msg);
    }
  }
  ~Db() { sqlite3_close(db_); }
  void exec(const std::string& sql) {
    char* err = nullptr;
    if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
      const std::string msg = err ? err : "?";
      sqlite3_free(err);
      throw std::runtime_error("run.db: " + msg + " in: " + sql.substr(0, 200));
    }
  }
  sqlite3_stmt* prepare(const std::string& sql) {
    sqlite3_stmt* s = nullptr;
    if (sqlite3_prepare_v2(db_, sql.c_str(), -1, &s, nullptr) != SQLITE_OK)
      throw std::runtime_error(std::string("run.db: ") + sqlite3_errmsg(db_) +
                               " in: " + sql.substr(0, 200));
    return s;
  }
  void step(sqlite3_stmt* s) {
    if (sqlite3_step(s) != SQLITE_DONE)
      throw std::runtime_error(std::string("run.db: ") + sqlite3_errmsg(db_));
    sqlite3_reset(s);
  }

 private:
  sqlite3* db_ = nullptr;
};

std::string quote_ident(const std::string& s) {
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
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
  if (log_) log_ << line << '\n';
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

void write_run_database(const fs::path& file, const ResolvedGraph& g, const RunResult& r,
                        const Recorder& rec, const std::map<std::string, std::string>& info,
                        const std::vector<ProvenanceRow>& provenance) {
  fs::remove(file);
  Db db(file);
  db.exec("PRAGMA journal_mode=OFF; PRAGMA synchronous=OFF; BEGIN;");
  db.exec("CREATE TABLE run (key TEXT PRIMARY KEY, value TEXT)");
  db.exec(
      "CREATE TABLE params (node TEXT, type TEXT, name TEXT, value TEXT, PRIMARY KEY (node, "
      "name))");
  db.exec("CREATE TABLE metrics (key TEXT PRIMARY KEY, value REAL)");
  db.exec(
      "CREATE TABLE nodes (name TEXT PRIMARY KEY, type TEXT, steps INTEGER, faults INTEGER, "
      "overruns INTEGER, "
      "deadline_misses INTEGER, exec_seconds REAL, max_step_seconds REAL)");
  db.exec(
      "CREATE TABLE series (topic TEXT PRIMARY KEY, type TEXT, table_name TEXT, rows INTEGER, "
      "columns TEXT)");
  db.exec("CREATE TABLE provenance (key TEXT PRIMARY KEY, value TEXT)");
  {
    sqlite3_stmt* s = db.prepare("INSERT INTO run VALUES (?, ?)");
    for (const auto& [k, v] : info) {
      sqlite3_bind_text(s, 1, k.c_str(), -1, SQLITE_TRANSIENT);
      sqlite3_bind_text(s, 2, v.c_str(), -1, SQLITE_TRANSIENT);
      db.step(s);
    }
    sqlite3_finalize(s);
  }
  {
    sqlite3_stmt* s = db.prepare("INSERT INTO provenance VALUES (?, ?)");
    for (const auto& [k, v] : provenance) {
      sqlite3_bind_text(s, 1, k.c_str(), -1, SQLITE_TRANSIENT);
      if (v)
        sqlite3_bind_text(s, 2, v->c_str(), -1, SQLITE_TRANSIENT);
      else
        sqlite3_bind_null(s, 2);
      db.step(s);
    }
    sqlite3_finalize(s);
  }
  {
    sqlite3_stmt* s = db.prepare("INSERT INTO params VALUES (?, ?, ?, ?)");
    for (const auto& n : g.nodes)
      for (const auto& [k, v] : n.params) {
        const std::string val = param_to_string(v);
        sqlite3_bind_text(s, 1, n.config->name.c_str(), -1, SQLITE_TRANSIENT);
        sqlite3_bind_text(s, 2, n.config->type.c_str(), -1, SQLITE_TRANSIENT);
        sqlite3_bind_text(s, 3, k.c_str(), -1, SQLITE_TRANSIENT);
        sqlite3_bind_text(s, 4, val.c_str(), -1, SQLITE_TRANSIENT);
        db.step(s);
      }
    sqlite3_finalize(s);
  }
  {
    sqlite3_stmt* s = db.prepare("INSERT INTO metrics VALUES (?, ?)");
    for (const auto& [k, v] : r.metrics) {
      sqlite3_bind_text(s, 1, k.c_str(), -1, SQLITE_TRANSIENT);
      if (std::isfinite(v))
        sqlite3_bind_double(s, 2, v);
      else
        sqlite3_bind_null(s, 2);
      db.step(s);
    }
    sqlite3_finalize(s);
  }
  {
    sqlite3_stmt* s = db.prepare("INSERT INTO nodes VALUES (?, ?, ?, ?, ?, ?, ?, ?)");
    for (const auto& n : r.nodes) {
      sqlite3_bind_text(s, 1, n.name.c_str(), -1, SQLITE_TRANSIENT);
      sqlite3_bind_text(s, 2, n.type.c_str(), -1, SQLITE_TRANSIENT);
      sqlite3_bind_int64(s, 3, static_cast<sqlite3_int64>(n.steps));
      sqlite3_bind_int64(s, 4, static_cast<sqlite3_int64>(n.faults));
      sqlite3_bind_int64(s, 5, static_cast<sqlite3_int64>(n.overruns));
      sqlite3_bind_int64(s, 6, static_cast<sqlite3_int64>(n.deadline_misses));
      sqlite3_bind_double(s, 7, n.exec_seconds);
      sqlite3_bind_double(s, 8, n.max_step_seconds);
      db.step(s);
    }
    sqlite3_finalize(s);
  }
  for (const auto& sp : rec.series()) {
    const Series& se = *sp;
    const std::string table = "ts:" + se.topic;
    std::string cols = "t REAL";
    std::string qs = "?";
    nlohmann::json colnames = se.columns;
    for (const auto& c : se.columns) {
      cols += ", " + quote_ident(c) + " REAL";
      qs += ", ?";
    }
    db.exec("CREATE TABLE " + quote_ident(table) + " (" + cols + ")");
    sqlite3_stmt* meta = db.prepare("INSERT INTO series VALUES (?, ?, ?, ?, ?)");
    const std::string cj = colnames.dump();
    sqlite3_bind_text(meta, 1, se.topic.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(meta, 2, se.type.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(meta, 3, table.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_int64(meta, 4, static_cast<sqlite3_int64>(se.rows()));
    sqlite3_bind_text(meta, 5, cj.c_str(), -1, SQLITE_TRANSIENT);
    db.step(meta);
    sqlite3_finalize(meta);
    sqlite3_stmt* s = db.prepare("INSERT INTO " + quote_ident(table) + " VALUES (" + qs + ")");
    const std::size_t nc = se.columns.size();
    for (std::size_t row = 0; row < se.rows(); ++row) {
      sqlite3_bind_double(s, 1, se.t[row]);
      for (std::size_t c = 0; c < nc; ++c) {
        const double v = se.values[row * nc + c];
        if (std::isfinite(v))
          sqlite3_bind_double(s, static_cast<int>(c + 2), v);
        else
          sqlite3_bind_null(s, static_cast<int>(c + 2));
      }
      db.step(s);
    }
    sqlite3_finalize(s);
  }
  db.exec("COMMIT;");
}

void RunDirectory::write_results(const ResolvedGraph& g, const RunResult& r, const Recorder& rec) {
  {
    std::ofstream out(path_ / "metrics.json");
    out << metrics_json(r);
  }
  std::map<std::string, std::string> info;
  const auto& c = *g.pipeline;
  info["name"] = c.name;
  info["pipeline_file"] = c.file.string();
  info["variant"] = c.variant;
  info["seed"] = std::to_string(c.clock.seed);
  info["mode"] = to_string(c.clock.mode);
  info["duration"] = std::to_string(c.clock.duration);
  info["status"] = to_string(r.status);
  info["message"] = r.message;
  info["sim_time"] = std::to_string(r.sim_time.seconds());
  info["wall_seconds"] = std::to_string(r.wall_seconds);
  info["started_utc"] = started_;
  info["amflow_version"] = AMFLOW_SDK_VERSION;
  info["sdk_abi"] = std::to_string(AMFLOW_SDK_ABI_VERSION);
  write_run_database(path_ / "run.db", g, r, rec, info, provenance_);
}

}  // namespace amflow
