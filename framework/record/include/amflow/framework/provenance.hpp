#pragma once
/// @file
/// Provenance of a run: which amflow build, which plugin files, which files
/// the parameters name, on which CPU, with which BLAS, on which host. Written
/// by `amflow run` to the run folder (provenance.json, and the `provenance`
/// table of run.db) and read back by `amflow compare`.
///
/// Nothing here holds a time: the provenance of two runs of one build on one
/// machine is byte-identical (the run's start time is in run.db's `run` table).

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "amflow/framework/graph.hpp"
#include "amflow/framework/plugin_registry.hpp"

namespace amflow {

/// The amflow build this process runs, compiled in when the framework was
/// built (not configured): a new commit or a local edit is seen by the next
/// `cmake --build`.
struct BuildInfo {
  std::string version;  ///< the CMake project version, "0.1.0"
  std::string commit;   ///< full sha of the source tree's HEAD, or "unknown" (no git checkout)
  std::optional<bool> dirty;  ///< tracked files modified at build time; unset if commit is unknown
  std::string compiler;       ///< "GNU 12.2.0"
  std::string build_type;     ///< "RelWithDebInfo", or "" if none was set
};

/// This build's identity.
const BuildInfo& build_info();

/// "amflow 0.1.0 (commit 1a2b3c4d5e6f, dirty)", "amflow 0.1.0 (commit unknown)".
std::string version_line(const BuildInfo& b = build_info());

/// A loaded plugin file.
struct PluginProvenance {
  std::string name;         ///< the plugin's name, from its manifest
  std::string version;      ///< the plugin's version, from its manifest
  std::string path;         ///< absolute, symbolic links resolved
  std::uintmax_t size = 0;  ///< bytes
  std::string sha256;       ///< lower-case hex
};

/// A regular file that a node's string parameter names (a checkpoint, a model).
struct FileProvenance {
  std::string node;
  std::string param;
  std::string path;  ///< as the node resolves it (Context::resolve_path)
  std::uintmax_t size = 0;
  std::string sha256;
};

struct CpuInfo {
  std::string model;     ///< /proc/cpuinfo's "model name" (or "unknown")
  int logical_cpus = 0;  ///< online CPUs: "processor" entries of /proc/cpuinfo
  std::string arch;      ///< uname's machine: "x86_64", "aarch64"
  /// Those of kVectorExtensions the CPU has, in that order.
  std::vector<std::string> vector_extensions;
};

/// The vector extensions looked for, in the order they are reported: the
/// names of /proc/cpuinfo's `flags` (x86) or `Features` (Arm) line, where
/// SSE3 is called `pni`.
inline constexpr std::string_view kVectorExtensions[] = {
    "sse2",        "sse3",     "ssse3",    "sse4_1",   "sse4_2",   "avx",      "avx2",
    "fma",         "avx512f",  "avx512dq", "avx512cd", "avx512bw", "avx512vl", "avx512_vnni",
    "avx512_bf16", "amx_tile", "asimd",    "sve",      "sve2"};

/// The BLAS libraries loaded in this process.
struct BlasInfo {
  /// Real path of the first BLAS library loaded (libblas, libopenblas,
  /// libmkl, libblis, libatlas, libcblas), or "none loaded".
  std::string library;
  /// Real paths of every loaded libblas/libcblas/libopenblas/liblapack/
  /// libmkl/libatlas/libblis, in load order.
  std::vector<std::string> loaded;
  /// openblas_get_config() where OpenBLAS is loaded, else "".
  std::string openblas_config;
};

/// The machine itself, apart from its CPU class: kept separate so that runs
/// on two hosts of one CPU model can be grouped together.
struct HostInfo {
  std::string hostname;
  std::string os;            ///< uname's sysname: "Linux"
  std::string kernel;        ///< uname's release: "6.1.0-18-amd64"
  std::string distribution;  ///< /etc/os-release's PRETTY_NAME, or ""
};

struct Provenance {
  BuildInfo amflow;
  std::vector<PluginProvenance> plugins;  ///< sorted by name
  std::vector<FileProvenance> files;      ///< sorted by node, then parameter
  CpuInfo cpu;
  BlasInfo blas;
  HostInfo host;
};

/// SHA-256 of a file's bytes, read in chunks, as lower-case hex.
/// @throws std::runtime_error naming the file if it cannot be read.
std::string sha256_file(const std::filesystem::path& path);
/// SHA-256 of some bytes, as lower-case hex.
std::string sha256_hex(std::string_view bytes);

/// Parses /proc/cpuinfo's text (model, logical CPUs, vector extensions);
/// `arch` is left to the caller.
CpuInfo parse_cpuinfo(std::string_view cpuinfo);
/// This machine's CPU (/proc/cpuinfo and uname).
CpuInfo detect_cpu();
/// The BLAS loaded in this process now: call it after the plugins are
/// loaded (libtorch brings its BLAS when the policy plugin loads).
BlasInfo detect_blas();
HostInfo detect_host();

/// Every plugin in `registry` (the ones the run loaded), hashed.
/// @throws std::runtime_error if a plugin file cannot be read.
std::vector<PluginProvenance> plugin_provenance(const PluginRegistry& registry);
/// Every string parameter of every node that names an existing regular file,
/// resolved as the node resolves it, hashed.
std::vector<FileProvenance> file_provenance(const ResolvedGraph& graph);

/// All of it, for a resolved graph whose plugins are loaded.
Provenance collect_provenance(const ResolvedGraph& graph, const PluginRegistry& registry);

/// The provenance as JSON, keys in a fixed order:
/// {"amflow": {version, commit, dirty, compiler, build_type},
///  "plugins": {NAME: {version, path, size, sha256}},
///  "files": {NODE: {PARAM: {path, size, sha256}}},
///  "cpu": {model, logical_cpus, arch, vector_extensions: [...]},
///  "blas": {library, loaded: [...], openblas_config},
///  "host": {hostname, os, kernel, distribution}}
nlohmann::ordered_json provenance_json(const Provenance& p);

/// provenance.json's text: provenance_json(p).dump(2) and a newline.
std::string provenance_text(const Provenance& p);

/// One row of run.db's `provenance` table: a dotted key and its value as
/// text (nullopt for JSON null).
using ProvenanceRow = std::pair<std::string, std::optional<std::string>>;

/// Flattens provenance JSON into dotted keys, in document order:
/// `amflow.commit`, `plugins.NAME.sha256`, `files.NODE.PARAM.sha256`;
/// arrays become one space-separated value (`cpu.vector_extensions`), numbers
/// and booleans their JSON text.
std::vector<ProvenanceRow> flatten_provenance(const nlohmann::ordered_json& j);

/// The provenance.json of a run folder, or nullopt if it has none (a run
/// written before provenance existed).
/// @throws std::runtime_error naming the file if it is not valid JSON.
std::optional<nlohmann::ordered_json> read_provenance(const std::filesystem::path& run_folder);

}  // namespace amflow
