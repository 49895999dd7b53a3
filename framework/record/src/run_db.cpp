// run.db written while the run goes: a writer thread commits the batches the
// run's thread hands over (see run_db.hpp for the layout and the guarantees).
#include "amflow/framework/run_db.hpp"

#include <sqlite3.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

namespace fs = std::filesystem;

namespace amflow {

namespace {

std::string quote_ident(const std::string& s) {
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

/// An SQL string literal.
std::string quote_text(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("''") : std::string(1, c);
  return q + "'";
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

// ------------------------------------------------------------ SQLite handle

struct RunDatabase::Db {
  sqlite3* db = nullptr;
  std::string file;

  Db(const fs::path& f, int flags) : file(f.string()) {
    if (sqlite3_open_v2(file.c_str(), &db, flags, nullptr) != SQLITE_OK) {
      const std::string msg = db ? sqlite3_errmsg(db) : "out of memory";
      sqlite3_close(db);
      db = nullptr;
      throw std::runtime_error("cannot open " + file + ": " + msg);
    }
    sqlite3_busy_timeout(db, 5000);
  }
  ~Db() {
    if (db) sqlite3_close(db);
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error(file + ": " + sqlite3_errmsg(db) + " (" + what.substr(0, 200) + ")");
  }
  void exec(const std::string& sql) {
    char* err = nullptr;
    if (sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
      const std::string msg = err ? err : "?";
      sqlite3_free(err);
      throw std::runtime_error(file + ": " + msg + " (in: " + sql.substr(0, 200) + ")");
    }
  }
  sqlite3_stmt* prepare(const std::string& sql) {
    sqlite3_stmt* s = nullptr;
    if (sqlite3_prepare_v2(db, sql.c_str(), -1, &s, nullptr) != SQLITE_OK) fail(sql);
    return s;
  }
  void step(sqlite3_stmt* s) {
    if (sqlite3_step(s) != SQLITE_DONE) fail(sqlite3_sql(s));
    sqlite3_reset(s);
  }
};

/// A statement finalized when it goes out of scope.
class Stmt {
 public:
  Stmt(RunDatabase::Db& db, const std::string& sql) : db_(db), s_(db.prepare(sql)) {}
  ~Stmt() { sqlite3_finalize(s_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;
  Stmt& text(int i, const std::string& v) {
    sqlite3_bind_text(s_, i, v.c_str(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Stmt& real(int i, double v) {
    if (std::isfinite(v))
      sqlite3_bind_double(s_, i, v);
    else
      sqlite3_bind_null(s_, i);
    return *this;
  }
  Stmt& integer(int i, std::uint64_t v) {
    sqlite3_bind_int64(s_, i, static_cast<sqlite3_int64>(v));
    return *this;
  }
  Stmt& null(int i) {
    sqlite3_bind_null(s_, i);
    return *this;
  }
  void run() { db_.step(s_); }

 private:
  RunDatabase::Db& db_;
  sqlite3_stmt* s_;
};

// ------------------------------------------------------------ batches

/// What one commit writes. Built on the run's thread (copies only), written
/// on the writer thread.
struct RunDatabase::Batch {
  struct NewTable {
    std::size_t series;
    std::string topic, type, table;
    std::vector<std::string> columns, units, frames;
  };
  std::vector<NewTable> tables;
  std::vector<SeriesRows> rows;
  std::vector<std::uint64_t> row_totals;  // per series, after this batch
  std::optional<RunResult> result;
  std::map<std::string, std::string> info;
  std::vector<FaultEvent> events;
  double wall_seconds = 0.0;
  double sim_time = 0.0;
};

namespace {

std::string table_name(const std::string& topic) { return "ts:" + topic; }

void write_result(RunDatabase::Db& db, const RunResult& r) {
  db.exec("DELETE FROM metrics; DELETE FROM nodes;");
  {
    Stmt s(db, "INSERT INTO metrics VALUES (?, ?)");
    for (const auto& [k, v] : r.metrics) {
      s.text(1, k).real(2, v);
      s.run();
    }
  }
  Stmt s(db, "INSERT INTO nodes VALUES (?, ?, ?, ?, ?, ?, ?, ?)");
  for (const auto& n : r.nodes) {
    s.text(1, n.name).text(2, n.type).integer(3, n.steps).integer(4, n.faults);
    s.integer(5, n.overruns).integer(6, n.deadline_misses).real(7, n.exec_seconds);
    s.real(8, n.max_step_seconds);
    s.run();
  }
}

void write_info(RunDatabase::Db& db, const std::map<std::string, std::string>& info) {
  Stmt s(db, "INSERT OR REPLACE INTO run VALUES (?, ?)");
  for (const auto& [k, v] : info) {
    s.text(1, k).text(2, v);
    s.run();
  }
}

std::string number(double v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  return os.str();
}

}  // namespace

// ------------------------------------------------------------ RunDatabase

RunDatabase::RunDatabase(const fs::path& file, const ResolvedGraph& g,
                         const std::map<std::string, std::string>& info,
                         const std::vector<ProvenanceRow>& provenance)
    : file_(file) {
  for (const char* suffix : {"", "-wal", "-shm", "-journal"}) fs::remove(file.string() + suffix);
  db_ = std::make_unique<Db>(file, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
  Db& db = *db_;
  // WAL: a commit appends to run.db-wal, never rewrites pages in place, and
  // a reader after a crash replays it. synchronous=NORMAL: no fsync per
  // commit (a killed process loses nothing the OS has; a power cut may lose
  // the last commits, never the database's consistency).
  db.exec("PRAGMA journal_mode=WAL; PRAGMA synchronous=NORMAL;");
  db.exec("BEGIN;");
  db.exec("CREATE TABLE run (key TEXT PRIMARY KEY, value TEXT)");
  db.exec(
      "CREATE TABLE params (node TEXT, type TEXT, name TEXT, value TEXT, PRIMARY KEY (node, "
      "name))");
  db.exec("CREATE TABLE metrics (key TEXT PRIMARY KEY, value REAL)");
  db.exec(
      "CREATE TABLE nodes (name TEXT PRIMARY KEY, type TEXT, steps INTEGER, faults INTEGER, "
      "overruns INTEGER, deadline_misses INTEGER, exec_seconds REAL, max_step_seconds REAL)");
  db.exec(
      "CREATE TABLE series (topic TEXT PRIMARY KEY, type TEXT, table_name TEXT, rows INTEGER, "
      "columns TEXT)");
  // What each column of a ts: table means: the unit and frame its message
  // type's fields() declare ('' if none), in the table's column order.
  db.exec(
      "CREATE TABLE columns (table_name TEXT, column_name TEXT, unit TEXT, frame TEXT, "
      "PRIMARY KEY (table_name, column_name))");
  db.exec("CREATE TABLE provenance (key TEXT PRIMARY KEY, value TEXT)");
  db.exec("CREATE TABLE faults (t REAL, fault TEXT, target TEXT, action TEXT)");
  db.exec("CREATE TABLE commits (wall_seconds REAL, sim_time REAL, rows INTEGER)");
  auto run_info = info;
  run_info["status"] = "running";
  write_info(db, run_info);
  {
    Stmt s(db, "INSERT INTO provenance VALUES (?, ?)");
    for (const auto& [k, v] : provenance) {
      s.text(1, k);
      if (v)
        s.text(2, *v);
      else
        s.null(2);
      s.run();
    }
  }
  {
    Stmt s(db, "INSERT INTO params VALUES (?, ?, ?, ?)");
    for (const auto& n : g.nodes)
      for (const auto& [k, v] : n.params) {
        s.text(1, n.config->name).text(2, n.config->type).text(3, k).text(4, param_to_string(v));
        s.run();
      }
  }
  db.exec("COMMIT;");
  writer_ = std::thread([this] { writer_loop(); });
}

RunDatabase::~RunDatabase() {
  {
    std::lock_guard lock(m_);
    quit_ = true;
  }
  cv_.notify_one();
  if (writer_.joinable()) writer_.join();
}

std::unique_ptr<RunDatabase::Batch> RunDatabase::make_batch(Recorder& rec, const RunResult& r,
                                                            double wall_seconds) {
  const auto t0 = std::chrono::steady_clock::now();
  auto b = std::make_unique<Batch>();
  const auto& series = rec.series();
  table_made_.resize(series.size(), false);
  written_rows_.resize(series.size(), 0);
  rec.drain(b->rows);
  for (const auto& rows : b->rows) written_rows_[rows.series] += rows.t.size();
  // A series' table is created with its first rows (their columns come
  // from its first message), or at the end if it recorded nothing.
  for (std::size_t i = 0; i < series.size(); ++i)
    if (!table_made_[i] && written_rows_[i] > 0) {
      const Series& s = *series[i];
      b->tables.push_back({i, s.topic, s.type, table_name(s.topic), s.columns, s.units, s.frames});
      table_made_[i] = true;
    }
  b->row_totals = written_rows_;
  b->result = r;
  b->wall_seconds = wall_seconds;
  b->sim_time = r.sim_time.seconds();
  stats_.handoff_seconds += seconds_since(t0);
  return b;
}

void RunDatabase::hand_over(std::unique_ptr<Batch> b) {
  {
    std::lock_guard lock(m_);
    queue_.push_back(std::move(b));
  }
  cv_.notify_one();
}

void RunDatabase::commit(Recorder& rec, const RunResult& so_far, double wall_seconds,
                         std::vector<FaultEvent> events) {
  if (finished_) return;
  auto b = make_batch(rec, so_far, wall_seconds);
  b->events = std::move(events);
  hand_over(std::move(b));
}

void RunDatabase::finish(Recorder& rec, const RunResult& r,
                         const std::map<std::string, std::string>& info,
                         std::vector<FaultEvent> events) {
  if (finished_) return;
  finished_ = true;
  auto b = make_batch(rec, r, r.wall_seconds);
  // Series that never recorded a row still get their (empty) table.
  const auto& series = rec.series();
  for (std::size_t i = 0; i < series.size(); ++i)
    if (!table_made_[i]) {
      const Series& s = *series[i];
      b->tables.push_back({i, s.topic, s.type, table_name(s.topic), s.columns, s.units, s.frames});
      table_made_[i] = true;
    }
  b->events = std::move(events);
  b->info = info;
  hand_over(std::move(b));
  std::unique_lock lock(m_);
  done_cv_.wait(lock, [&] { return (queue_.empty() && !busy_) || !error_.empty(); });
  quit_ = true;
  lock.unlock();
  cv_.notify_one();
  writer_.join();
  if (!error_.empty()) throw std::runtime_error(error_);
  // One file again: readers need no -wal/-shm, and the folder copies as is.
  db_->exec("PRAGMA journal_mode=DELETE;");
  db_.reset();
}

namespace {

/// Creates the tables of the batch's new series (their names into `tables`,
/// by series index) and inserts its rows, counting them in `rows`.
void write_series(RunDatabase::Db& db, const RunDatabase::Batch& b,
                  std::vector<std::string>& tables, std::uint64_t& rows) {
  for (const auto& t : b.tables) {
    if (tables.size() <= t.series) tables.resize(t.series + 1);
    std::string cols = "t REAL";
    for (const auto& c : t.columns) cols += ", " + quote_ident(c) + " REAL";
    db.exec("CREATE TABLE " + quote_ident(t.table) + " (" + cols + ")");
    Stmt meta(db, "INSERT INTO series VALUES (?, ?, ?, 0, ?)");
    meta.text(1, t.topic)
        .text(2, t.type)
        .text(3, t.table)
        .text(4, nlohmann::json(t.columns).dump());
    meta.run();
    Stmt col(db, "INSERT INTO columns VALUES (?, ?, ?, ?)");
    for (std::size_t c = 0; c < t.columns.size(); ++c) {
      col.text(1, t.table).text(2, t.columns[c]);
      col.text(3, c < t.units.size() ? t.units[c] : "");
      col.text(4, c < t.frames.size() ? t.frames[c] : "");
      col.run();
    }
    tables[t.series] = t.table;
  }
  for (const auto& r : b.rows) {
    const std::string& table = tables.at(r.series);
    const std::size_t nc = r.t.empty() ? 0 : r.values.size() / r.t.size();
    std::string qs = "?";
    for (std::size_t c = 0; c < nc; ++c) qs += ", ?";
    Stmt s(db, "INSERT INTO " + quote_ident(table) + " VALUES (" + qs + ")");
    for (std::size_t row = 0; row < r.t.size(); ++row) {
      s.real(1, r.t[row]);
      for (std::size_t c = 0; c < nc; ++c) s.real(static_cast<int>(c + 2), r.values[row * nc + c]);
      s.run();
    }
    rows += r.t.size();
  }
  Stmt s(db, "UPDATE series SET rows = ? WHERE table_name = ?");
  for (std::size_t i = 0; i < b.row_totals.size() && i < tables.size(); ++i) {
    if (tables[i].empty()) continue;
    s.integer(1, b.row_totals[i]).text(2, tables[i]);
    s.run();
  }
}

/// One commit: the batch's series, fault events, result and run info, and
/// its row in `commits`; the rows written are counted in `rows`. @throws on
/// a failure (the caller rolls back).
void write_batch(RunDatabase::Db& db, const RunDatabase::Batch& b, std::vector<std::string>& tables,
                 std::uint64_t& rows) {
  db.exec("BEGIN;");
  write_series(db, b, tables, rows);
  if (!b.events.empty()) {
    Stmt s(db, "INSERT INTO faults VALUES (?, ?, ?, ?)");
    for (const auto& ev : b.events) {
      s.real(1, ev.t.seconds()).text(2, ev.fault).text(3, ev.target).text(4, ev.action);
      s.run();
    }
  }
  if (b.result) write_result(db, *b.result);
  auto info = b.info;
  info["sim_time"] = number(b.sim_time);
  info["wall_seconds"] = number(b.wall_seconds);
  write_info(db, info);
  Stmt c(db, "INSERT INTO commits VALUES (?, ?, ?)");
  c.real(1, b.wall_seconds).real(2, b.sim_time).integer(3, rows);
  c.run();
  db.exec("COMMIT;");
}

}  // namespace

void RunDatabase::writer_loop() {
  std::unique_lock lock(m_);
  std::vector<std::string> tables;  // per series, once created
  while (true) {
    cv_.wait(lock, [&] { return quit_ || !queue_.empty(); });
    if (queue_.empty()) return;  // quit, and everything handed over is written
    std::unique_ptr<Batch> b = std::move(queue_.front());
    queue_.pop_front();
    busy_ = true;
    lock.unlock();
    const auto t0 = std::chrono::steady_clock::now();
    std::uint64_t rows = 0;
    std::string error;
    try {
      write_batch(*db_, *b, tables, rows);
    } catch (const std::exception& e) {
      error = e.what();
      try {
        db_->exec("ROLLBACK;");
      } catch (...) {
      }
    }
    lock.lock();
    busy_ = false;
    stats_.writer_seconds += seconds_since(t0);
    stats_.rows += rows;
    stats_.events += b->events.size();
    if (error.empty())
      ++stats_.commits;
    else if (error_.empty())
      error_ = error;
    done_cv_.notify_all();
  }
}

// ------------------------------------------------------------ reading

namespace {

class Reader {
 public:
  explicit Reader(const fs::path& f) : file_(f.string()) {
    // Read-write (not read-only): a killed run leaves its last commits in
    // run.db-wal, which the first reader folds in.
    // A folder we may not write (a copy on read-only media) is read as is.
    int rc = sqlite3_open_v2(file_.c_str(), &db_, SQLITE_OPEN_READWRITE, nullptr);
    if (rc != SQLITE_OK) {
      sqlite3_close(db_);
      rc = sqlite3_open_v2(file_.c_str(), &db_, SQLITE_OPEN_READONLY, nullptr);
    }
    if (rc != SQLITE_OK) {
      const std::string msg = db_ ? sqlite3_errmsg(db_) : "out of memory";
      sqlite3_close(db_);
      db_ = nullptr;
      throw std::runtime_error(file_ + ": cannot open: " + msg);
    }
    sqlite3_busy_timeout(db_, 2000);
  }
  ~Reader() { sqlite3_close(db_); }
  bool has_table(const std::string& t) {
    bool found = false;
    query("SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = '" + t + "'",
          [&](sqlite3_stmt*) { found = true; });
    return found;
  }
  template <class F>
  void query(const std::string& sql, F&& row) {
    sqlite3_stmt* s = nullptr;
    if (sqlite3_prepare_v2(db_, sql.c_str(), -1, &s, nullptr) != SQLITE_OK)
      throw std::runtime_error(file_ + ": " + sqlite3_errmsg(db_) + " (in: " + sql + ")");
    int rc;
    while ((rc = sqlite3_step(s)) == SQLITE_ROW) row(s);
    sqlite3_finalize(s);
    if (rc != SQLITE_DONE)
      throw std::runtime_error(file_ + ": " + sqlite3_errmsg(db_) + " (in: " + sql + ")");
  }

 private:
  std::string file_;
  sqlite3* db_ = nullptr;
};

std::string column_text(sqlite3_stmt* s, int i) {
  const auto* p = sqlite3_column_text(s, i);
  return p ? reinterpret_cast<const char*>(p) : "";
}

double column_real(sqlite3_stmt* s, int i) {
  return sqlite3_column_type(s, i) == SQLITE_NULL ? std::nan("") : sqlite3_column_double(s, i);
}

double to_number(const std::string& s) {
  try {
    return std::stod(s);
  } catch (...) {
    return std::nan("");
  }
}

}  // namespace

RunFolderSummary read_run_folder(const fs::path& folder) {
  if (!fs::is_directory(folder))
    throw std::runtime_error("run folder " + folder.string() + " does not exist");
  RunFolderSummary s;
  s.folder = folder;
  s.has_pipeline = fs::exists(folder / "pipeline.yaml");
  s.has_provenance = fs::exists(folder / "provenance.json");
  s.has_metrics_json = fs::exists(folder / "metrics.json");
  const fs::path db = folder / "run.db";
  s.has_db = fs::exists(db);
  if (!s.has_db) {
    s.status = "not started";
    s.message = "no run.db: the run ended before it began recording";
    return s;
  }
  Reader r(db);
  std::uint64_t tables_there = 0;
  r.query("SELECT COUNT(*) FROM sqlite_master WHERE type = 'table'", [&](sqlite3_stmt* st) {
    tables_there = static_cast<std::uint64_t>(sqlite3_column_int64(st, 0));
  });
  if (tables_there == 0) {  // died while creating it: its first commit never happened
    s.status = "not started";
    s.message = "run.db is empty: the run ended while it was being created";
    return s;
  }
  for (const char* t : {"run", "metrics", "series"})
    if (!r.has_table(t))
      throw std::runtime_error(db.string() + " is not an amflow run database: no table '" + t +
                               "'");
  r.query("SELECT key, value FROM run",
          [&](sqlite3_stmt* st) { s.info[column_text(st, 0)] = column_text(st, 1); });
  const std::string status = s.info.count("status") ? s.info["status"] : "";
  s.status = status == "running" ? "killed" : status;
  s.message = s.info.count("message") ? s.info["message"] : "";
  if (s.status == "killed")
    s.message =
        "the process ended without finishing the run (killed or crashed); run.db holds "
        "what was recorded up to its last commit";
  s.sim_time = s.info.count("sim_time") ? to_number(s.info["sim_time"]) : 0.0;
  s.wall_seconds = s.info.count("wall_seconds") ? to_number(s.info["wall_seconds"]) : 0.0;
  r.query("SELECT key, value FROM metrics",
          [&](sqlite3_stmt* st) { s.metrics[column_text(st, 0)] = column_real(st, 1); });
  std::vector<std::pair<std::string, std::string>> tables;
  r.query("SELECT topic, type, table_name FROM series ORDER BY rowid", [&](sqlite3_stmt* st) {
    s.series.push_back({column_text(st, 0), column_text(st, 1), 0, std::nan("")});
    tables.emplace_back(column_text(st, 2), "");
  });
  for (std::size_t i = 0; i < s.series.size(); ++i) {
    // Counted from the table itself: the truth after a crash, whatever the
    // series table's count says.
    r.query("SELECT COUNT(*), MAX(t) FROM " + quote_ident(tables[i].first), [&](sqlite3_stmt* st) {
      s.series[i].rows = static_cast<std::uint64_t>(sqlite3_column_int64(st, 0));
      s.series[i].last_t = column_real(st, 1);
    });
  }
  if (r.has_table("commits"))
    r.query("SELECT COUNT(*) FROM commits", [&](sqlite3_stmt* st) {
      s.commits = static_cast<std::uint64_t>(sqlite3_column_int64(st, 0));
    });
  if (r.has_table("faults"))
    r.query("SELECT COUNT(*) FROM faults", [&](sqlite3_stmt* st) {
      s.fault_events = static_cast<std::uint64_t>(sqlite3_column_int64(st, 0));
    });
  return s;
}

SeriesData read_series(const fs::path& folder, const std::string& topic) {
  const fs::path db = folder / "run.db";
  if (!fs::exists(db))
    throw std::runtime_error(folder.string() + " has no run.db (not a run folder, or the run " +
                             "ended before it began recording)");
  Reader r(db);
  if (!r.has_table("series"))
    throw std::runtime_error(db.string() + " is not an amflow run database: no table 'series'");
  SeriesData d;
  std::string table, columns;
  std::vector<std::string> topics;
  r.query("SELECT topic, type, table_name, columns FROM series ORDER BY rowid",
          [&](sqlite3_stmt* st) {
            topics.push_back(column_text(st, 0));
            if (topics.back() != topic) return;
            d.topic = topic;
            d.type = column_text(st, 1);
            table = column_text(st, 2);
            columns = column_text(st, 3);
          });
  if (d.topic.empty()) {
    std::string list;
    for (const auto& t : topics) list += (list.empty() ? "" : ", ") + t;
    throw std::runtime_error(db.string() + " records no series '" + topic +
                             "'; it records: " + (list.empty() ? "none" : list));
  }
  const auto cols = nlohmann::json::parse(columns, nullptr, false);
  if (!cols.is_array())
    throw std::runtime_error(db.string() + ": the column list of series '" + topic +
                             "' is not a JSON array");
  for (const auto& c : cols) d.columns.push_back(c.is_string() ? c.get<std::string>() : "");
  const std::size_t nc = d.columns.size();
  // Units and frames: a run.db written before the columns table has none.
  d.units.assign(nc, "");
  d.frames.assign(nc, "");
  if (r.has_table("columns")) {
    std::map<std::string, std::size_t> index;
    for (std::size_t c = 0; c < nc; ++c) index.emplace(d.columns[c], c);
    r.query("SELECT column_name, unit, frame FROM columns WHERE table_name = " + quote_text(table),
            [&](sqlite3_stmt* st) {
              const auto it = index.find(column_text(st, 0));
              if (it == index.end()) return;
              d.units[it->second] = column_text(st, 1);
              d.frames[it->second] = column_text(st, 2);
            });
  }
  r.query("SELECT * FROM " + quote_ident(table) + " ORDER BY rowid", [&](sqlite3_stmt* st) {
    d.t.push_back(column_real(st, 0));
    for (std::size_t c = 0; c < nc; ++c)
      d.values.push_back(column_real(st, static_cast<int>(c + 1)));
  });
  return d;
}

std::string summary_text(const RunFolderSummary& s) {
  std::ostringstream os;
  char buf[160];
  os << "run folder " << s.folder.string() << "\n";
  const std::string name = s.info.count("name") ? s.info.at("name") : "?";
  const std::string seed = s.info.count("seed") ? s.info.at("seed") : "?";
  std::snprintf(buf, sizeof buf, "  run '%s' seed %s: %s", name.c_str(), seed.c_str(),
                s.status.c_str());
  os << buf;
  if (s.has_db) {
    std::snprintf(buf, sizeof buf, " at t = %.3f s (%.2f s wall, %llu commits)", s.sim_time,
                  s.wall_seconds, static_cast<unsigned long long>(s.commits));
    os << buf;
  }
  os << "\n";
  if (!s.message.empty()) os << "  " << s.message << "\n";
  for (const auto& se : s.series) {
    std::snprintf(buf, sizeof buf, "  series %-32s %8llu rows", se.topic.c_str(),
                  static_cast<unsigned long long>(se.rows));
    os << buf;
    if (se.rows) {
      std::snprintf(buf, sizeof buf, ", up to t = %.3f s", se.last_t);
      os << buf;
    }
    os << "\n";
  }
  if (s.fault_events) os << "  fault events: " << s.fault_events << "\n";
  std::size_t shown = 0;
  for (const auto& [k, v] : s.metrics)
    if (k.rfind("engine.", 0) != 0) {
      if (shown++ == 0) os << "  metrics" << (s.status == "killed" ? " (so far)" : "") << ":\n";
      std::snprintf(buf, sizeof buf, "    %-36s %.6g\n", k.c_str(), v);
      os << buf;
    }
  return os.str();
}

}  // namespace amflow
