// The plugin index (plugin_index.hpp): index.json beside the plugins, read
// instead of loading them, trusted per file only while the file's size and
// mtime are those recorded.
#include "amflow/framework/plugin_index.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>

#include "amflow/framework/commands.hpp"
#include "amflow/framework/plugin_registry.hpp"
#include "amflow/framework/sinks.hpp"
#include "amflow/version.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace amflow {

namespace {

// Version of the file's layout; a file of another version is not read.
constexpr int kIndexFormat = 1;

struct FileStamp {
  std::uintmax_t size = 0;
  std::int64_t mtime_ns = 0;  ///< ns since the Unix epoch
  bool ok = false;
};

FileStamp stamp_of(const fs::path& f) {
  std::error_code e1, e2;
  FileStamp s;
  s.size = fs::file_size(f, e1);
  // As ns since the Unix epoch, so that the index reads like `stat -c %Y`.
  const auto t = std::chrono::file_clock::to_sys(fs::last_write_time(f, e2));
  s.mtime_ns = static_cast<std::int64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count());
  s.ok = !e1 && !e2;
  return s;
}

json sink_json(const IndexedSink& s) {
  json j{{"name", s.name}, {"doc", s.spec.doc()}, {"options", json::array()}};
  for (const ParamSpec& o : s.spec.options()) {
    const auto* def = o.default_value ? std::get_if<std::string>(&*o.default_value) : nullptr;
    j["options"].push_back(
        {{"name", o.name}, {"default", def ? *def : ""}, {"doc", o.doc}, {"choices", o.choices}});
  }
  return j;
}

IndexedSink sink_from(const json& j) {
  IndexedSink s{j.at("name").get<std::string>(), {}};
  s.spec.doc(j.at("doc").get<std::string>());
  for (const json& o : j.at("options"))
    s.spec.option(o.at("name").get<std::string>(), o.at("default").get<std::string>(),
                  o.at("doc").get<std::string>(), o.at("choices").get<std::vector<std::string>>());
  return s;
}

json entry_json(const PluginIndexEntry& e) {
  json j{{"file", e.path.filename().string()}, {"size", e.size}, {"mtime_ns", e.mtime_ns}};
  if (!e.error.empty()) {
    j["error"] = e.error;
    return j;
  }
  j["name"] = e.name;
  j["version"] = e.version;
  j["node_types"] = e.node_types;
  j["commands"] = json::array();
  for (const auto& c : e.commands) j["commands"].push_back({{"name", c.name}, {"help", c.help}});
  j["sinks"] = json::array();
  for (const auto& s : e.sinks) j["sinks"].push_back(sink_json(s));
  if (!e.commands_error.empty()) j["commands_error"] = e.commands_error;
  if (!e.sinks_error.empty()) j["sinks_error"] = e.sinks_error;
  return j;
}

PluginIndexEntry entry_from(const json& j, const fs::path& dir) {
  PluginIndexEntry e;
  e.path = dir / j.at("file").get<std::string>();
  e.size = j.at("size").get<std::uintmax_t>();
  e.mtime_ns = j.at("mtime_ns").get<std::int64_t>();
  e.from_index = true;
  if (j.contains("error")) {
    e.error = j.at("error").get<std::string>();
    return e;
  }
  e.name = j.at("name").get<std::string>();
  e.version = j.at("version").get<std::string>();
  e.node_types = j.at("node_types").get<std::vector<std::string>>();
  for (const json& c : j.at("commands"))
    e.commands.push_back({c.at("name").get<std::string>(), c.at("help").get<std::string>()});
  for (const json& s : j.at("sinks")) e.sinks.push_back(sink_from(s));
  e.commands_error = j.value("commands_error", "");
  e.sinks_error = j.value("sinks_error", "");
  return e;
}

/// The entries of `dir`'s index by file name; none if there is no index,
/// it cannot be read, or another amflow (ABI, toolchain) wrote it.
std::map<std::string, PluginIndexEntry> read_folder_index(const fs::path& dir) {
  std::map<std::string, PluginIndexEntry> out;
  std::ifstream in(dir / PluginIndex::kFileName);
  if (!in) return out;
  try {
    const json j = json::parse(in);
    if (j.at("format").get<int>() != kIndexFormat ||
        j.at("amflow").get<std::string>() != plugin_index_identity())
      return out;
    for (const json& p : j.at("plugins")) {
      PluginIndexEntry e = entry_from(p, dir);
      out.emplace(e.path.filename().string(), std::move(e));
    }
  } catch (const std::exception&) {
    out.clear();  // a damaged index is no index: the plugins are loaded and it is rewritten
  }
  return out;
}

/// Writes `entries` as `dir`'s index, through a temporary file renamed over
/// the old one (readers see the old index or the new, never half of one).
/// @throws std::runtime_error if it cannot.
void write_folder_index(const fs::path& dir, const std::vector<PluginIndexEntry>& entries) {
  json j{{"format", kIndexFormat}, {"amflow", plugin_index_identity()}, {"plugins", json::array()}};
  for (const auto& e : entries) j["plugins"].push_back(entry_json(e));
  const fs::path tmp =
      dir / (std::string(".") + PluginIndex::kFileName + "." + std::to_string(::getpid()) + ".tmp");
  {
    std::ofstream out(tmp);
    out << j.dump(1) << "\n";
    if (!out.flush()) throw std::runtime_error("cannot write the plugin index " + tmp.string());
  }
  std::error_code ec;
  fs::rename(tmp, dir / PluginIndex::kFileName, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw std::runtime_error("cannot write the plugin index " +
                             (dir / PluginIndex::kFileName).string() + ": " + ec.message());
  }
}

bool fresh(const PluginIndexEntry& e, const FileStamp& s) {
  return s.ok && e.size == s.size && e.mtime_ns == s.mtime_ns;
}

/// `dir`'s index after some of its plugins were described anew: those, and
/// the old entries of its other files that are still fresh (files another
/// folder shadows, say). Entries of files that are gone are dropped.
std::vector<PluginIndexEntry> merged_folder(const fs::path& dir,
                                            const std::vector<const PluginIndexEntry*>& now,
                                            std::map<std::string, PluginIndexEntry>& old) {
  std::map<std::string, PluginIndexEntry> all;
  for (const auto* e : now) all[e->path.filename().string()] = *e;
  for (auto& [file, e] : old)
    if (!all.count(file) && fresh(e, stamp_of(dir / file))) all.emplace(file, std::move(e));
  std::vector<PluginIndexEntry> out;
  for (auto& [file, e] : all) out.push_back(std::move(e));
  return out;
}

}  // namespace

std::string plugin_index_identity() {
  return "SDK " AMFLOW_SDK_VERSION ", ABI " + std::to_string(AMFLOW_SDK_ABI_VERSION) +
         ", " AMFLOW_COMPILER_ID ", " AMFLOW_STDLIB_ID;
}

PluginIndexEntry describe_plugin(const fs::path& file) {
  PluginIndexEntry e;
  e.path = file;
  const FileStamp s = stamp_of(file);
  e.size = s.size;
  e.mtime_ns = s.mtime_ns;
  // A registry of its own, as find_commands always did: two plugins that
  // offer the same node type are each described.
  PluginRegistry reg({});
  std::shared_ptr<LoadedPlugin> p;
  try {
    p = reg.load(file.string());
  } catch (const PluginError& ex) {
    e.error = ex.what();
    return e;
  }
  e.name = p->name;
  e.version = p->version;
  e.node_types = p->node_types;
  std::sort(e.node_types.begin(), e.node_types.end());
  try {
    for (auto& c : plugin_commands(p)) e.commands.push_back({c.name, c.help});
  } catch (const PluginError& ex) {
    e.commands_error = ex.what();
  }
  try {
    for (auto& k : plugin_sinks(p)) e.sinks.push_back({k.name, k.spec});
  } catch (const PluginError& ex) {
    e.sinks_error = ex.what();
  }
  return e;
}

PluginIndex PluginIndex::read(const std::vector<fs::path>& dirs) {
  PluginIndex index;
  std::map<fs::path, std::map<std::string, PluginIndexEntry>> folders;
  std::set<fs::path> dirty;
  for (const auto& f : PluginRegistry::plugin_files(dirs)) {
    const fs::path dir = f.parent_path();
    auto it = folders.find(dir);
    if (it == folders.end()) it = folders.emplace(dir, read_folder_index(dir)).first;
    const auto e = it->second.find(f.filename().string());
    if (e != it->second.end() && fresh(e->second, stamp_of(f))) {
      index.plugins_.push_back(e->second);
      index.plugins_.back().path = f;
      continue;
    }
    index.plugins_.push_back(describe_plugin(f));
    dirty.insert(dir);
  }
  for (const auto& dir : dirty) {
    std::vector<const PluginIndexEntry*> now;
    for (const auto& e : index.plugins_)
      if (e.path.parent_path() == dir) now.push_back(&e);
    try {
      write_folder_index(dir, merged_folder(dir, now, folders[dir]));
    } catch (const std::exception&) {
      // A folder we may not write (an installed prefix): the plugins are
      // loaded each time, as without an index.
    }
  }
  return index;
}

std::vector<PluginIndexEntry> PluginIndex::write(const fs::path& dir) {
  std::vector<PluginIndexEntry> entries;
  for (const auto& f : PluginRegistry::plugin_files({dir})) entries.push_back(describe_plugin(f));
  write_folder_index(dir, entries);
  return entries;
}

const PluginIndexEntry* PluginIndex::find_file(const std::string& file_name) const {
  for (const auto& e : plugins_)
    if (e.path.filename() == file_name) return &e;
  return nullptr;
}

std::vector<std::string> PluginIndex::type_names() const {
  std::set<std::string> names;
  for (const auto& e : plugins_) names.insert(e.node_types.begin(), e.node_types.end());
  return {names.begin(), names.end()};
}

std::size_t PluginIndex::loaded() const {
  return static_cast<std::size_t>(std::count_if(
      plugins_.begin(), plugins_.end(), [](const PluginIndexEntry& e) { return !e.from_index; }));
}

}  // namespace amflow
