#include "amflow/framework/run_session.hpp"

#include <optional>

#include "amflow/framework/builtin_sinks.hpp"
#include "amflow/framework/provenance.hpp"
#include "amflow/framework/recorder.hpp"
#include "amflow/framework/run_dir.hpp"
#include "amflow/framework/sinks.hpp"

namespace fs = std::filesystem;

namespace amflow {

namespace {

std::string note_line(const Diagnostic& n) {
  return n.loc.str() + ": note: " + n.key_path + ": " + n.message;
}

}  // namespace

bool RunOutcome::sink_failed() const {
  for (const auto& s : sinks)
    if (s.failed) return true;
  return false;
}

int RunOutcome::exit_status(int signal) const {
  if (result.status == RunStatus::kInterrupted) return 128 + signal;
  if (result.status != RunStatus::kCompleted || sink_failed()) return 1;
  return 0;
}

struct RunSession::Impl {
  std::unique_ptr<PreparedPipeline> prepared;
  std::optional<RunDirectory> dir;
  Recorder recorder;
  std::unique_ptr<SinkHost> sinks;
  std::optional<SinkCatalog> catalog;  // plugins' sinks, found when one is asked for
  Provenance provenance;
  RunOutcome outcome;
  bool ran = false;

  void log(const std::string& line) {
    if (dir) dir->log_line(line);
  }
  void make_folder(const RunRequest& req);
  void add_sinks(const RunRequest& req);
  EngineOptions engine_options(const RunRequest& req);
  void write_results(const RunRequest& req);
};

RunSession::RunSession(RunRequest request) : req_(std::move(request)), impl_(new Impl) {
  PrepareOptions po;
  po.plugin_dirs = req_.plugin_dirs;
  impl_->prepared = prepare_pipeline(req_.pipeline, req_.load, po);
}

RunSession::~RunSession() = default;

const PipelineConfig& RunSession::config() const { return impl_->prepared->cfg; }
const ResolvedGraph& RunSession::graph() const { return impl_->prepared->graph; }
const PluginRegistry& RunSession::plugins() const { return *impl_->prepared->registry; }
const std::vector<Diagnostic>& RunSession::notes() const { return impl_->prepared->graph.notes; }

void RunSession::Impl::make_folder(const RunRequest& req) {
  const PipelineConfig& cfg = prepared->cfg;
  if (!req.write_folder) {
    if (!req.sinks.empty())
      throw RunRefused(2, "sink '" + req.sinks.front().name + "' needs a run folder");
    return;
  }
  if (req.run_dir.empty())
    dir.emplace(req.out_root, cfg);
  else
    dir.emplace(RunDirectory::at(req.run_dir));
  outcome.folder = dir->path();
}

// The built-in sinks first (run.db, then the video), then the plugins' in
// the order asked; a name no sink has is refused with the names there are.
void RunSession::Impl::add_sinks(const RunRequest& req) {
  const ResolvedGraph& g = prepared->graph;
  sinks = std::make_unique<SinkHost>(g, dir ? dir->path() : fs::path(),
                                     [this](const std::string& line) { log(line); });
  if (!dir) return;
  SinkSpec record_spec;
  RecordSink::describe(record_spec);
  sinks->add("record", std::make_shared<RecordSink>(g, recorder), record_spec, {});
  for (const SinkRequest& s : req.sinks) {
    if (s.name == "video") {
      SinkSpec spec;
      VideoSink::describe(spec);
      sinks->add(s.name, std::make_shared<VideoSink>(g), spec, s.options);
      continue;
    }
    if (!catalog)
      catalog =
          find_sinks(req.plugin_dirs.empty()
                         ? PluginRegistry::default_search_path(prepared->cfg.file.parent_path())
                         : req.plugin_dirs);
    const PluginSink* ps = catalog->find(s.name);
    if (!ps) {
      std::vector<std::string> names{"video"};
      for (const auto& c : catalog->sinks) names.push_back(c.name + " (" + c.plugin + ")");
      std::string why = "no sink '" + s.name + "'; sinks: " + join(names);
      for (const auto& e : catalog->errors) why += "\n  (a plugin was refused: " + e + ")";
      throw RunRefused(2, why);
    }
    sinks->add(s.name, ps->create(), ps->spec, s.options);
  }
}

EngineOptions RunSession::Impl::engine_options(const RunRequest& req) {
  EngineOptions eo;
  eo.log.write = [this](const std::string& line) { log(line); };
  eo.log.terminal_level = req.terminal_level;
  eo.interrupted = req.interrupted;
  eo.progress = req.progress;
  if (dir) {
    eo.run_dir = dir->path();  // ${run_dir} in the nodes' parameters
    if (req.record_while_running)
      eo.checkpoint = [this](const RunResult& so_far) { dir->checkpoint(so_far); };
    eo.fault_event = [this](const FaultEvent& ev) { dir->fault_event(ev); };
  }
  try {
    sinks->open(eo.taps);
  } catch (const SinkOptionError& e) {
    log(std::string("error: ") + e.what());
    throw RunRefused(2, e.what());
  } catch (const std::invalid_argument& e) {
    log(std::string("error: ") + e.what());
    throw RunRefused(2, e.what());
  } catch (const std::exception& e) {
    log(std::string("error: ") + e.what());
    throw RunRefused(1, e.what());
  }
  return eo;
}

// metrics.json and run.db's end, the provenance again if a BLAS was loaded
// since (a plugin may dlopen one), the sinks' reports, run.db's counters.
void RunSession::Impl::write_results(const RunRequest&) {
  const RunResult& r = outcome.result;
  if (!dir) return;
  if (BlasInfo blas = detect_blas(); blas.loaded != provenance.blas.loaded) {
    provenance.blas = std::move(blas);
    dir->write_provenance(provenance);
  }
  dir->log_line(std::string("run ") + to_string(r.status) +
                " at t = " + std::to_string(r.sim_time.seconds()) + " s after " +
                std::to_string(r.wall_seconds) + " s wall" +
                (r.message.empty() ? "" : ": " + r.message));
  dir->write_results(prepared->graph, r, recorder);
  if (const RunDatabaseStats* st = dir->recording_stats()) {
    char line[200];
    std::snprintf(line, sizeof line,
                  "run.db: %llu commits, %llu rows, %.3f s in the writer thread, %.4f s handing "
                  "over on the run's thread",
                  static_cast<unsigned long long>(st->commits),
                  static_cast<unsigned long long>(st->rows), st->writer_seconds,
                  st->handoff_seconds);
    outcome.db_line = line;
    dir->log_line(line);
  }
}

const RunOutcome& RunSession::run() {
  Impl& s = *impl_;
  if (s.ran) throw std::logic_error("RunSession::run() called twice");
  s.ran = true;
  const PipelineConfig& cfg = s.prepared->cfg;
  const ResolvedGraph& g = s.prepared->graph;
  s.make_folder(req_);
  s.add_sinks(req_);
  if (s.dir) {
    s.dir->write_pipeline(g);
    // Provenance before anything runs: a run that faults (or a node that
    // throws while it is built) still says what produced it.
    s.provenance = collect_provenance(g, *s.prepared->registry);
    s.dir->write_provenance(s.provenance);
    s.dir->log_line(version_line() + ": running '" + cfg.name + "' from " + cfg.file.string() +
                    (cfg.variant.empty() ? "" : " variant " + cfg.variant) + ", seed " +
                    std::to_string(cfg.clock.seed) + ", " + to_string(cfg.clock.mode) + " mode, " +
                    std::to_string(cfg.clock.duration) + " s");
    for (const auto& n : g.notes) s.dir->log_line(note_line(n));
  }
  EngineOptions eo = s.engine_options(req_);
  Engine engine(g, std::move(eo));
  // run.db from here on, committed about once a second while the run goes
  // (after the nodes are built: a run that fails to configure has none).
  if (s.dir && req_.record_while_running) {
    s.dir->begin_recording(g, s.recorder);
    s.recorder.keep_in_memory(false);
  }
  s.outcome.result = engine.run();
  s.write_results(req_);
  s.outcome.sinks = s.sinks->finish(s.outcome.result.sim_time);
  for (const SinkOutcome& o : s.outcome.sinks) {
    if (o.failed) s.log("error: " + o.error);
    if (!o.report.line.empty()) s.log(o.report.line);
    for (const auto& w : o.report.warnings) s.log("warning: " + w);
  }
  return s.outcome;
}

}  // namespace amflow
