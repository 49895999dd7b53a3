#pragma once
/// @file
/// The plugin index: what each plugin file of a folder offers (node types,
/// commands, sinks), kept in `index.json` beside the plugins, so that
/// listing commands and sinks (`amflow --help`) or looking for the plugin of
/// a node type loads no plugin (a plugin linking libtorch takes ~0.5 s to
/// load). The build writes it after the plugins (`amflow plugins
/// --write-index`), and so does `cmake --install`.
///
/// An entry is trusted only while its file has the size and modification
/// time the index recorded, and only if the index was written by an amflow
/// of the same SDK ABI, compiler and standard library. A stale entry, or a
/// plugin file the index does not list, is loaded and read as without an
/// index, and the folder's index is rewritten when the folder is writable.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "amflow/sink.hpp"

namespace amflow {

/// One command a plugin contributes (name and one-line help).
struct IndexedCommand {
  std::string name;
  std::string help;
};

/// One sink a plugin contributes, with its description (doc, options with
/// their defaults and choices).
struct IndexedSink {
  std::string name;
  SinkSpec spec;
};

/// One plugin file, as the index (or loading it) describes it.
struct PluginIndexEntry {
  std::filesystem::path path;  ///< the file, as found on the search path
  std::uintmax_t size = 0;     ///< bytes
  std::int64_t mtime_ns = 0;   ///< last write time, ns since the Unix epoch
  std::string name;            ///< plugin name (manifest)
  std::string version;
  std::vector<std::string> node_types;   ///< sorted
  std::vector<IndexedCommand> commands;  ///< in the order the plugin declares them
  std::vector<IndexedSink> sinks;        ///< in the order the plugin declares them
  /// Why the loader refused the plugin ("" if it accepted it; then name,
  /// version and the lists are empty).
  std::string error;
  /// Why its command table or its sink table was refused ("" if fine).
  std::string commands_error;
  std::string sinks_error;
  /// True if read from the folder's index.json, false if the plugin was
  /// loaded to describe it (stale or missing entry, or no index).
  bool from_index = false;
};

/// The plugins of a search path, each from its folder's index when the
/// entry is fresh, else by loading it.
class PluginIndex {
 public:
  /// The index file's name, in each plugin folder.
  static constexpr const char* kFileName = "index.json";

  /// Every plugin file of `dirs` (PluginRegistry::plugin_files: folder by
  /// folder, files sorted, the first file of a name only). A folder whose
  /// index had a stale or missing entry gets its index rewritten if it is
  /// writable (atomically: a temporary file renamed over it); a folder with
  /// no plugin file gets none.
  static PluginIndex read(const std::vector<std::filesystem::path>& dirs);

  /// Loads every plugin file of `dir` and writes its index. Returns the
  /// entries written. @throws std::runtime_error if the file cannot be written.
  static std::vector<PluginIndexEntry> write(const std::filesystem::path& dir);

  const std::vector<PluginIndexEntry>& plugins() const { return plugins_; }
  /// The entry of a plugin file by its file name ("amflow_basic.so"), or null.
  const PluginIndexEntry* find_file(const std::string& file_name) const;
  /// The node types of every accepted plugin, sorted, without duplicates.
  std::vector<std::string> type_names() const;
  /// How many plugins had to be loaded (not described by a fresh entry).
  std::size_t loaded() const;

 private:
  std::vector<PluginIndexEntry> plugins_;
};

/// Loads `file` into a registry of its own and describes it as the index
/// does (the loader's refusal, or its types, commands and sinks, with the
/// refusal of either table). Size and mtime are the file's now.
PluginIndexEntry describe_plugin(const std::filesystem::path& file);

/// The identity an index is valid for: SDK version and ABI, compiler and
/// standard library of this amflow.
std::string plugin_index_identity();

}  // namespace amflow
