#pragma once
/// @file
/// Finds, loads and checks plugins; indexes their node types.

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "amflow/plugin.hpp"

namespace amflow {

/// A plugin could not be found, loaded or accepted. The message quotes the
/// dynamic loader's own text and lists what was searched.
class PluginError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct LoadedPlugin;
class PluginIndex;

/// One node type offered by a loaded plugin.
struct NodeTypeEntry {
  std::string name;
  NodeSpec spec;
  const NodeTypeInfo* info = nullptr;
  std::shared_ptr<LoadedPlugin> plugin;  ///< keeps the library loaded
};

/// A loaded, accepted plugin. Destroying the last reference unloads it, so
/// every node instance holds one.
struct LoadedPlugin {
  std::string name;
  std::string version;
  std::filesystem::path path;
  const PluginManifest* manifest = nullptr;
  std::vector<std::string> node_types;
  std::shared_ptr<void> library;  ///< the boost::dll::shared_library
};

/// One folder of the plugin search path and why it is there.
struct SearchDir {
  std::filesystem::path path;
  std::string origin;  ///< "the pipeline's folder", "AMFLOW_PLUGIN_PATH", "the install prefix ..."
};

/// The plugins of one engine instance.
class PluginRegistry {
 public:
  /// `search_dirs` in order of preference.
  explicit PluginRegistry(std::vector<std::filesystem::path> search_dirs);

  /// The default search path, in order: `pipeline_dir` (if not empty), each
  /// entry of AMFLOW_PLUGIN_PATH (':'-separated), then the install prefix
  /// relative to the running executable, `<exe>/../lib/amflow/plugins` (the
  /// build tree has the same layout: build/bin, build/lib/amflow/plugins).
  /// Nothing else: no folder is compiled in. Duplicates are dropped.
  static std::vector<std::filesystem::path> default_search_path(
      const std::filesystem::path& pipeline_dir);
  /// The same folders, each with the reason it is searched (`amflow plugins`).
  static std::vector<SearchDir> explain_search_path(const std::filesystem::path& pipeline_dir);

  /// Loads a plugin by name (file amflow_<name>.so in the search path) or by
  /// path (contains '/' or ends in .so; relative to `base_dir`). Loading the
  /// same file twice returns the same plugin.
  /// @throws PluginError
  std::shared_ptr<LoadedPlugin> load(const std::string& name_or_path,
                                     const std::filesystem::path& base_dir = {});
  /// Loads every amflow_*.so found in the search path; returns the errors of
  /// those that failed (for `amflow plugins`).
  std::vector<std::string> load_all();

  /// A node type by name, or null.
  const NodeTypeEntry* find_type(const std::string& type) const;
  std::vector<std::string> type_names() const;
  const std::map<std::string, NodeTypeEntry>& types() const { return types_; }
  const std::vector<std::shared_ptr<LoadedPlugin>>& plugins() const { return plugins_; }
  const std::vector<std::filesystem::path>& search_dirs() const { return dirs_; }
  /// Every amflow_*.so in `dirs`, folder by folder (files sorted in each);
  /// of two files of the same name, the earlier folder's only.
  static std::vector<std::filesystem::path> plugin_files(
      const std::vector<std::filesystem::path>& dirs);
  /// Names of the plugin files present in the search path.
  std::vector<std::string> available() const;
  /// The plugin index of the search path (plugin_index.hpp): what every
  /// plugin there offers, loaded or not. Read on the first call.
  const PluginIndex& index() const;
  /// The node types of the loaded plugins and those the index lists for the
  /// others on the search path, sorted (for "did you mean" and "known:").
  std::vector<std::string> known_type_names() const;

 private:
  /// Who defined a message type name first, and with which layout.
  struct MessageOrigin {
    std::uint64_t fingerprint = 0;
    std::string who;  ///< "the amflow framework (...)" or "plugin 'x' (file)"
  };
  std::shared_ptr<LoadedPlugin> load_file(const std::filesystem::path& file);
  void check_message_layouts(const std::map<std::string, NodeTypeEntry>& types,
                             const LoadedPlugin& plugin);
  std::vector<std::filesystem::path> dirs_;
  std::vector<std::shared_ptr<LoadedPlugin>> plugins_;
  std::map<std::string, NodeTypeEntry> types_;
  std::map<std::string, MessageOrigin, std::less<>> message_types_;
  mutable std::shared_ptr<const PluginIndex> index_;
};

/// The message types the framework itself was compiled with (amflow.msgs.*).
/// A plugin whose port uses one of these names with another layout
/// fingerprint is refused at load.
const std::vector<const MessageType*>& framework_message_types();

}  // namespace amflow
