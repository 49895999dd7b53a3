#include "amflow/framework/plugin_registry.hpp"

#include <boost/dll/runtime_symbol_info.hpp>
#include <boost/dll/shared_library.hpp>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <set>

#include "amflow/framework/diagnostics.hpp"
#include "amflow/framework/plugin_index.hpp"
#include "amflow/msgs/all.hpp"

namespace fs = std::filesystem;

namespace amflow {

namespace {

constexpr const char* kManifestSymbol = "amflow_plugin_manifest";

// Boost.DLL appends a misleading errno text to the loader's message; the
// useful part is what dlerror() said.
std::string dlerror_text(const std::exception& e) {
  const std::string w = e.what();
  const std::string tag = "dlerror system message: ";
  const auto b = w.find(tag);
  if (b == std::string::npos) return w;
  const auto start = b + tag.size();
  const auto end = w.rfind(')');
  return w.substr(start, end == std::string::npos || end < start ? std::string::npos : end - start);
}

bool is_plugin_file(const fs::path& p) {
  const std::string f = p.filename().string();
  return f.rfind("amflow_", 0) == 0 && p.extension() == ".so";
}

std::string hex(std::uint64_t v) {
  char buf[24];
  std::snprintf(buf, sizeof buf, "0x%016llx", static_cast<unsigned long long>(v));
  return buf;
}

std::string framework_identity() {
  std::error_code ec;
  const fs::path exe = boost::dll::program_location(ec);
  return "the amflow framework (SDK " AMFLOW_SDK_VERSION ", ABI " +
         std::to_string(AMFLOW_SDK_ABI_VERSION) + (ec ? std::string() : ", in " + exe.string()) +
         ")";
}

}  // namespace

const std::vector<const MessageType*>& framework_message_types() {
  static const std::vector<const MessageType*> types = {
      &message_type<msgs::BaseState>(),  &message_type<msgs::EePlan>(),
      &message_type<msgs::Image>(),      &message_type<msgs::Imu>(),
      &message_type<msgs::JointState>(), &message_type<msgs::PointCloud>(),
      &message_type<msgs::Pose>(),       &message_type<msgs::Scalar>(),
      &message_type<msgs::TaskStatus>(), &message_type<msgs::WholeBodyCommand>()};
  return types;
}

PluginRegistry::PluginRegistry(std::vector<fs::path> search_dirs) : dirs_(std::move(search_dirs)) {
  const std::string me = framework_identity();
  for (const MessageType* t : framework_message_types())
    message_types_.emplace(std::string(t->name), MessageOrigin{t->fingerprint, me});
}

std::vector<SearchDir> PluginRegistry::explain_search_path(const fs::path& pipeline_dir) {
  std::vector<SearchDir> dirs;
  if (!pipeline_dir.empty()) dirs.push_back({pipeline_dir, "the pipeline's folder"});
  if (const char* env = std::getenv("AMFLOW_PLUGIN_PATH")) {
    std::string s = env;
    std::size_t pos = 0;
    while (pos <= s.size()) {
      const auto next = s.find(':', pos);
      const std::string part =
          s.substr(pos, next == std::string::npos ? std::string::npos : next - pos);
      if (!part.empty()) dirs.push_back({part, "AMFLOW_PLUGIN_PATH"});
      if (next == std::string::npos) break;
      pos = next + 1;
    }
  }
  // The install prefix, relative to the executable: <prefix>/bin/amflow ->
  // <prefix>/lib/amflow/plugins. The build tree has the same layout.
  std::error_code ec;
  const fs::path exe = boost::dll::program_location(ec);
  if (!ec)
    dirs.push_back({exe.parent_path().parent_path() / "lib" / "amflow" / "plugins",
                    "the install prefix (<exe>/../lib/amflow/plugins)"});
  // De-duplicate, keeping the first occurrence.
  std::vector<SearchDir> unique;
  std::set<std::string> seen;
  for (auto& d : dirs) {
    const std::string key = fs::weakly_canonical(d.path, ec).string();
    if (seen.insert(key.empty() ? d.path.string() : key).second) unique.push_back(std::move(d));
  }
  return unique;
}

std::vector<fs::path> PluginRegistry::default_search_path(const fs::path& pipeline_dir) {
  std::vector<fs::path> dirs;
  for (auto& d : explain_search_path(pipeline_dir)) dirs.push_back(std::move(d.path));
  return dirs;
}

std::vector<std::string> PluginRegistry::available() const {
  std::set<std::string> names;
  for (const auto& d : dirs_) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(d, ec)) {
      if (is_plugin_file(e.path())) {
        std::string n = e.path().stem().string().substr(7);
        names.insert(n);
      }
    }
  }
  return {names.begin(), names.end()};
}

std::shared_ptr<LoadedPlugin> PluginRegistry::load(const std::string& name_or_path,
                                                   const fs::path& base_dir) {
  const bool is_path =
      name_or_path.find('/') != std::string::npos || fs::path(name_or_path).extension() == ".so";
  if (is_path) {
    fs::path p = name_or_path;
    if (p.is_relative() && !base_dir.empty()) p = base_dir / p;
    if (!fs::exists(p)) throw PluginError("plugin file '" + p.string() + "' does not exist");
    return load_file(p);
  }
  std::vector<std::string> tried;
  for (const auto& d : dirs_) {
    const fs::path f = d / ("amflow_" + name_or_path + ".so");
    tried.push_back(f.string());
    if (fs::exists(f)) return load_file(f);
  }
  const auto avail = available();
  std::string msg = "plugin '" + name_or_path + "' not found" + did_you_mean(name_or_path, avail) +
                    "\n  searched: " + join(tried, "\n            ");
  msg += "\n  available plugins: " + (avail.empty() ? std::string("(none)") : join(avail));
  msg += "\n  (set AMFLOW_PLUGIN_PATH to add folders)";
  throw PluginError(msg);
}

std::vector<fs::path> PluginRegistry::plugin_files(const std::vector<fs::path>& dirs) {
  std::vector<fs::path> out;
  std::set<std::string> seen;
  for (const auto& d : dirs) {
    std::error_code ec;
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(d, ec))
      if (is_plugin_file(e.path())) files.push_back(e.path());
    std::sort(files.begin(), files.end());
    for (auto& f : files)
      if (seen.insert(f.filename().string()).second) out.push_back(std::move(f));
  }
  return out;
}

std::vector<std::string> PluginRegistry::load_all() {
  std::vector<std::string> errors;
  for (const auto& f : plugin_files(dirs_)) {
    try {
      load_file(f);
    } catch (const PluginError& e) {
      errors.push_back(e.what());
    }
  }
  return errors;
}

namespace {

/// Opens a plugin file and checks its manifest (magic, ABI, toolchain)
/// before anything in it is called. @throws PluginError
std::shared_ptr<LoadedPlugin> open_plugin(const fs::path& canon) {
  auto lib = std::make_shared<boost::dll::shared_library>();
  try {
    lib->load(canon, boost::dll::load_mode::rtld_now | boost::dll::load_mode::rtld_local);
  } catch (const std::exception& e) {
    throw PluginError("cannot load plugin '" + canon.string() + "': " + dlerror_text(e));
  }
  if (!lib->has(kManifestSymbol)) {
    throw PluginError("'" + canon.string() +
                      "' is not an amflow plugin: it does not export the symbol '" +
                      kManifestSymbol + "' (define it with AMFLOW_PLUGIN(...) in one source file)");
  }
  const auto& m = lib->get<const PluginManifest>(kManifestSymbol);
  const std::string where = "plugin '" + canon.string() + "'";
  if (m.magic != kManifestMagic) throw PluginError(where + ": corrupt manifest (bad magic number)");
  if (m.abi_version != AMFLOW_SDK_ABI_VERSION) {
    throw PluginError(where + " was built against amflow SDK ABI version " +
                      std::to_string(m.abi_version) + ", but this amflow uses ABI version " +
                      std::to_string(AMFLOW_SDK_ABI_VERSION) +
                      ": rebuild the plugin against this SDK");
  }
  if (std::strcmp(m.compiler, AMFLOW_COMPILER_ID) != 0 ||
      std::strcmp(m.stdlib, AMFLOW_STDLIB_ID) != 0) {
    throw PluginError(
        where + " was built with " + m.compiler + " / " + m.stdlib +
        ", but this amflow was built with " AMFLOW_COMPILER_ID " / " AMFLOW_STDLIB_ID
        ": C++ objects cannot cross that boundary; rebuild the plugin with the same toolchain");
  }
  auto plugin = std::make_shared<LoadedPlugin>();
  plugin->name = m.plugin_name;
  plugin->version = m.plugin_version;
  plugin->path = canon;
  plugin->manifest = &m;
  plugin->library = lib;
  return plugin;
}

/// Calls a node type's describe() and checks that it names no port or
/// parameter twice. @throws PluginError
void describe_type(const std::string& where, const std::string& tname, NodeTypeEntry& e) {
  try {
    e.info->describe(e.spec);
  } catch (const std::exception& ex) {
    throw PluginError(where + ": describe() of node type '" + tname + "' threw: " + ex.what());
  } catch (...) {
    throw PluginError(where + ": describe() of node type '" + tname +
                      "' threw a non-standard exception");
  }
  std::set<std::string> ports;
  for (const auto& in : e.spec.inputs())
    if (!ports.insert("in:" + in.name).second)
      throw PluginError(where + ": node type '" + tname + "' declares input '" + in.name +
                        "' twice");
  for (const auto& out : e.spec.outputs())
    if (!ports.insert("out:" + out.name).second)
      throw PluginError(where + ": node type '" + tname + "' declares output '" + out.name +
                        "' twice");
  std::set<std::string> params;
  for (const auto& p : e.spec.params())
    if (!params.insert(p.name).second)
      throw PluginError(where + ": node type '" + tname + "' declares parameter '" + p.name +
                        "' twice");
}

}  // namespace

std::shared_ptr<LoadedPlugin> PluginRegistry::load_file(const fs::path& file) {
  std::error_code ec;
  const fs::path canon = fs::weakly_canonical(file, ec);
  for (const auto& p : plugins_)
    if (p->path == canon) return p;

  auto plugin = open_plugin(canon);
  const PluginManifest& m = *plugin->manifest;
  const std::string where = "plugin '" + canon.string() + "'";
  for (const auto& p : plugins_) {
    if (p->name == plugin->name)
      throw PluginError(where + " is named '" + plugin->name + "', like the already loaded '" +
                        p->path.string() + "'");
  }

  std::map<std::string, NodeTypeEntry> mine;
  for (std::uint32_t i = 0; i < m.num_node_types; ++i) {
    const NodeTypeInfo& info = m.node_types[i];
    if (!info.name || !info.describe || !info.create)
      throw PluginError(where + ": node type #" + std::to_string(i) + " is incomplete");
    const std::string tname = info.name;
    if (mine.count(tname)) throw PluginError(where + " declares node type '" + tname + "' twice");
    if (const auto it = types_.find(tname); it != types_.end())
      throw PluginError(where + " declares node type '" + tname +
                        "', already provided by plugin '" + it->second.plugin->name + "' (" +
                        it->second.plugin->path.string() + ")");
    NodeTypeEntry e;
    e.name = tname;
    e.info = &info;
    e.plugin = plugin;
    describe_type(where, tname, e);
    mine.emplace(tname, std::move(e));
  }
  check_message_layouts(mine, *plugin);
  for (auto& [n, e] : mine) {
    plugin->node_types.push_back(n);
    types_.emplace(n, std::move(e));
  }
  plugins_.push_back(plugin);
  return plugin;
}

// Every port's message type must have the layout that the framework (for
// amflow.msgs.*) or the first plugin that used the name was compiled with:
// shared_ptr<const void> carries no layout, so a mismatch would be read as
// garbage, silently. Registers this plugin's new names once all pass.
void PluginRegistry::check_message_layouts(const std::map<std::string, NodeTypeEntry>& types,
                                           const LoadedPlugin& plugin) {
  const std::string me = "plugin '" + plugin.name + "' (" + plugin.path.string() + ")";
  std::map<std::string, MessageOrigin, std::less<>> added;
  const auto check = [&](const std::string& tname, const PortSpec& port, const char* kind) {
    const MessageType& t = *port.type;
    const MessageOrigin* first = nullptr;
    if (const auto it = message_types_.find(t.name); it != message_types_.end())
      first = &it->second;
    else if (const auto a = added.find(t.name); a != added.end())
      first = &a->second;
    if (!first) {
      added.emplace(std::string(t.name), MessageOrigin{t.fingerprint, me});
      return;
    }
    if (first->fingerprint == t.fingerprint) return;
    const std::string name(t.name);
    throw PluginError(me + ": node type '" + tname + "' " + kind + " '" + port.name +
                      "' uses message type " + name + " with layout fingerprint " +
                      hex(t.fingerprint) + ", but " + first->who + " defines " + name +
                      " with layout fingerprint " + hex(first->fingerprint) +
                      ": the plugin was built against another definition of " + name +
                      " (another SDK version or a modified header); rebuild the plugin "
                      "against this SDK");
  };
  for (const auto& [tname, e] : types) {
    for (const auto& in : e.spec.inputs()) check(tname, in, "input");
    for (const auto& out : e.spec.outputs()) check(tname, out, "output");
  }
  for (auto& [n, o] : added) message_types_.emplace(n, std::move(o));
}

const NodeTypeEntry* PluginRegistry::find_type(const std::string& type) const {
  const auto it = types_.find(type);
  return it == types_.end() ? nullptr : &it->second;
}

const PluginIndex& PluginRegistry::index() const {
  if (!index_) index_ = std::make_shared<const PluginIndex>(PluginIndex::read(dirs_));
  return *index_;
}

std::vector<std::string> PluginRegistry::known_type_names() const {
  std::set<std::string> names;
  for (const auto& [k, v] : types_) names.insert(k);
  for (auto& n : index().type_names()) names.insert(std::move(n));
  return {names.begin(), names.end()};
}

std::vector<std::string> PluginRegistry::type_names() const {
  std::vector<std::string> n;
  for (const auto& [k, v] : types_) n.push_back(k);
  return n;
}

}  // namespace amflow
