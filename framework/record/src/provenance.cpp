// Provenance of a run: the build, the plugin files, the files parameters
// name, the CPU, the BLAS and the host.
#include "amflow/framework/provenance.hpp"

#include <dlfcn.h>
#include <link.h>
#include <openssl/evp.h>
#include <sys/utsname.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <climits>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <stdexcept>

#include "amflow/version.hpp"

namespace fs = std::filesystem;

// Written at build time by cmake/amflow_build_info.cmake (build_info.cpp).
namespace amflow::detail {
extern const char* const kBuildVersion;
extern const char* const kBuildCommit;
extern const char* const kBuildDirty;  // "true", "false" or "unknown"
extern const char* const kBuildCompiler;
extern const char* const kBuildType;
}  // namespace amflow::detail

namespace amflow {

namespace {

std::string trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t\r\n");
  return std::string(s.substr(b, e - b + 1));
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

struct DigestDeleter {
  void operator()(EVP_MD_CTX* c) const { EVP_MD_CTX_free(c); }
};

class Sha256 {
 public:
  Sha256() : ctx_(EVP_MD_CTX_new()) {
    if (!ctx_ || EVP_DigestInit_ex(ctx_.get(), EVP_sha256(), nullptr) != 1)
      throw std::runtime_error("sha256: OpenSSL could not initialise a SHA-256 digest");
  }
  void update(const void* data, std::size_t n) {
    if (n && EVP_DigestUpdate(ctx_.get(), data, n) != 1)
      throw std::runtime_error("sha256: OpenSSL's EVP_DigestUpdate failed");
  }
  std::string hex() {
    std::array<unsigned char, EVP_MAX_MD_SIZE> md{};
    unsigned int len = 0;
    if (EVP_DigestFinal_ex(ctx_.get(), md.data(), &len) != 1)
      throw std::runtime_error("sha256: OpenSSL's EVP_DigestFinal_ex failed");
    static constexpr char kHex[] = "0123456789abcdef";
    std::string s;
    for (unsigned int i = 0; i < len; ++i) {
      s += kHex[md[i] >> 4];
      s += kHex[md[i] & 0xf];
    }
    return s;
  }

 private:
  std::unique_ptr<EVP_MD_CTX, DigestDeleter> ctx_;
};

std::string real_path(const std::string& p) {
  std::error_code ec;
  const fs::path c = fs::weakly_canonical(fs::absolute(p, ec), ec);
  return ec ? p : c.string();
}

// The file name of a loaded object names a BLAS or LAPACK library (by its
// prefix: libopenblasp-r0.3.21.so, libmkl_rt.so.2 and libblas.so.3 all count).
bool is_blas_name(const std::string& file, bool* is_lapack_only) {
  static constexpr std::string_view kPrefixes[] = {
      "libblas", "libcblas", "libopenblas", "liblapack", "libmkl", "libatlas", "libblis"};
  for (const auto& p : kPrefixes)
    if (file.rfind(p, 0) == 0) {
      *is_lapack_only = p == "liblapack";
      return true;
    }
  return false;
}

struct LoadedObject {
  std::string name;  // as the dynamic loader has it
  std::string real;
  bool lapack_only = false;
};

int collect_object(dl_phdr_info* info, std::size_t, void* data) {
  auto* out = static_cast<std::vector<LoadedObject>*>(data);
  if (!info->dlpi_name || !*info->dlpi_name) return 0;
  const std::string name = info->dlpi_name;
  bool lapack = false;
  if (is_blas_name(fs::path(name).filename().string(), &lapack))
    out->push_back({name, real_path(name), lapack});
  return 0;
}

using ConfigFn = char* (*)();

// openblas_get_config from the global scope, or else from one of the loaded
// libraries: plugins are loaded RTLD_LOCAL, so libtorch's OpenBLAS is not in
// the global scope. RTLD_NOLOAD opens nothing that is not loaded already.
std::string openblas_config(const std::vector<LoadedObject>& objects) {
  void* sym = dlsym(RTLD_DEFAULT, "openblas_get_config");
  for (std::size_t i = 0; !sym && i < objects.size(); ++i) {
    void* h = dlopen(objects[i].name.c_str(), RTLD_LAZY | RTLD_NOLOAD);
    if (!h) continue;
    sym = dlsym(h, "openblas_get_config");
    dlclose(h);  // drops the reference NOLOAD took; the library stays loaded
  }
  if (!sym) return {};
  const char* s = reinterpret_cast<ConfigFn>(sym)();
  return s ? trim(s) : std::string();
}

std::string plugin_real_path(const fs::path& p) {
  std::error_code ec;
  const fs::path c = fs::weakly_canonical(fs::absolute(p, ec), ec);
  return ec ? p.string() : c.string();
}

}  // namespace

// ------------------------------------------------------------ build

const BuildInfo& build_info() {
  static const BuildInfo b = [] {
    BuildInfo i;
    i.version = detail::kBuildVersion;
    i.commit = detail::kBuildCommit;
    const std::string d = detail::kBuildDirty;
    if (d == "true") i.dirty = true;
    if (d == "false") i.dirty = false;
    i.compiler = detail::kBuildCompiler;
    i.build_type = detail::kBuildType;
    return i;
  }();
  return b;
}

std::string version_line(const BuildInfo& b) {
  std::string s = "amflow " + b.version + " (commit ";
  if (b.commit == "unknown" || b.commit.empty()) return s + "unknown)";
  s += b.commit.substr(0, 12);
  if (b.dirty) s += *b.dirty ? ", dirty" : "";
  return s + ")";
}

// ------------------------------------------------------------ hashing

std::string sha256_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path.string() + " to hash it");
  Sha256 h;
  std::vector<char> buf(1 << 16);
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    h.update(buf.data(), static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad()) throw std::runtime_error("error reading " + path.string() + " to hash it");
  return h.hex();
}

std::string sha256_hex(std::string_view bytes) {
  Sha256 h;
  h.update(bytes.data(), bytes.size());
  return h.hex();
}

// ------------------------------------------------------------ machine

CpuInfo parse_cpuinfo(std::string_view text) {
  CpuInfo c;
  std::set<std::string, std::less<>> flags;
  std::istringstream in{std::string(text)};
  std::string line;
  while (std::getline(in, line)) {
    const auto colon = line.find(':');
    if (colon == std::string::npos) continue;
    const std::string key = trim(std::string_view(line).substr(0, colon));
    const std::string value = trim(std::string_view(line).substr(colon + 1));
    if (key == "processor") {
      ++c.logical_cpus;
    } else if (key == "model name" && c.model.empty()) {
      c.model = value;
    } else if ((key == "flags" || key == "Features") && flags.empty()) {
      std::istringstream fs(value);
      for (std::string f; fs >> f;) flags.insert(f);
    }
  }
  if (c.model.empty()) c.model = "unknown";
  // Linux names SSE3 "pni" (Prescott New Instructions) in the flags line.
  if (flags.count("pni")) flags.insert("sse3");
  for (const auto& e : kVectorExtensions)
    if (flags.count(e)) c.vector_extensions.emplace_back(e);
  return c;
}

CpuInfo detect_cpu() {
  CpuInfo c = parse_cpuinfo(slurp("/proc/cpuinfo"));
  if (c.logical_cpus == 0) c.logical_cpus = static_cast<int>(sysconf(_SC_NPROCESSORS_ONLN));
  utsname u{};
  c.arch = uname(&u) == 0 ? u.machine : "unknown";
  return c;
}

BlasInfo detect_blas() {
  std::vector<LoadedObject> objects;
  dl_iterate_phdr(collect_object, &objects);
  BlasInfo b;
  std::set<std::string> seen;
  for (const auto& o : objects) {
    if (!seen.insert(o.real).second) continue;
    b.loaded.push_back(o.real);
    if (b.library.empty() && !o.lapack_only) b.library = o.real;
  }
  if (b.library.empty()) b.library = "none loaded";
  b.openblas_config = openblas_config(objects);
  return b;
}

HostInfo detect_host() {
  HostInfo h;
  std::array<char, HOST_NAME_MAX + 1> name{};
  if (gethostname(name.data(), name.size() - 1) == 0) h.hostname = name.data();
  utsname u{};
  if (uname(&u) == 0) {
    h.os = u.sysname;
    h.kernel = u.release;
  }
  std::istringstream in(slurp("/etc/os-release"));
  for (std::string line; std::getline(in, line);)
    if (line.rfind("PRETTY_NAME=", 0) == 0) {
      std::string v = line.substr(12);
      if (v.size() >= 2 && (v.front() == '"' || v.front() == '\'') && v.back() == v.front())
        v = v.substr(1, v.size() - 2);
      h.distribution = v;
    }
  return h;
}

// ------------------------------------------------------------ the run

std::vector<PluginProvenance> plugin_provenance(const PluginRegistry& registry) {
  std::vector<PluginProvenance> out;
  for (const auto& p : registry.plugins()) {
    PluginProvenance pp;
    pp.name = p->name;
    pp.version = p->version;
    pp.path = plugin_real_path(p->path);
    pp.size = fs::file_size(pp.path);
    pp.sha256 = sha256_file(pp.path);
    out.push_back(std::move(pp));
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) {
    return a.name < b.name || (a.name == b.name && a.path < b.path);
  });
  return out;
}

std::vector<FileProvenance> file_provenance(const ResolvedGraph& graph) {
  std::vector<FileProvenance> out;
  for (const auto& n : graph.nodes) {
    if (!n.type || !n.type->plugin) continue;
    for (const auto& [name, value] : n.params) {
      const auto* s = std::get_if<std::string>(&value);
      if (!s || s->empty()) continue;
      const std::string path = resolve_param_path(n, name, *s);
      std::error_code ec;
      if (!fs::is_regular_file(path, ec)) continue;
      FileProvenance f;
      f.node = n.config->name;
      f.param = name;
      f.path = path;
      f.size = fs::file_size(path, ec);
      f.sha256 = sha256_file(path);
      out.push_back(std::move(f));
    }
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) {
    return a.node < b.node || (a.node == b.node && a.param < b.param);
  });
  return out;
}

Provenance collect_provenance(const ResolvedGraph& graph, const PluginRegistry& registry) {
  Provenance p;
  p.amflow = build_info();
  p.plugins = plugin_provenance(registry);
  p.files = file_provenance(graph);
  p.cpu = detect_cpu();
  p.blas = detect_blas();
  p.host = detect_host();
  return p;
}

// ------------------------------------------------------------ JSON

nlohmann::ordered_json provenance_json(const Provenance& p) {
  using J = nlohmann::ordered_json;
  J j = J::object();
  J& a = j["amflow"] = J::object();
  a["version"] = p.amflow.version;
  a["commit"] = p.amflow.commit;
  a["dirty"] = p.amflow.dirty ? J(*p.amflow.dirty) : J(nullptr);
  a["compiler"] = p.amflow.compiler;
  a["build_type"] = p.amflow.build_type;
  J& pl = j["plugins"] = J::object();
  for (const auto& x : p.plugins)
    pl[x.name] = {{"version", x.version}, {"path", x.path}, {"size", x.size}, {"sha256", x.sha256}};
  J& fl = j["files"] = J::object();
  for (const auto& x : p.files) {
    if (!fl.contains(x.node)) fl[x.node] = J::object();
    fl[x.node][x.param] = {{"path", x.path}, {"size", x.size}, {"sha256", x.sha256}};
  }
  j["cpu"] = {{"model", p.cpu.model},
              {"logical_cpus", p.cpu.logical_cpus},
              {"arch", p.cpu.arch},
              {"vector_extensions", p.cpu.vector_extensions}};
  j["blas"] = {{"library", p.blas.library},
               {"loaded", p.blas.loaded},
               {"openblas_config", p.blas.openblas_config}};
  j["host"] = {{"hostname", p.host.hostname},
               {"os", p.host.os},
               {"kernel", p.host.kernel},
               {"distribution", p.host.distribution}};
  return j;
}

std::string provenance_text(const Provenance& p) { return provenance_json(p).dump(2) + "\n"; }

namespace {

void flatten_into(const nlohmann::ordered_json& j, const std::string& key,
                  std::vector<ProvenanceRow>& out) {
  if (j.is_object()) {
    for (const auto& [k, v] : j.items()) flatten_into(v, key.empty() ? k : key + "." + k, out);
  } else if (j.is_array()) {
    std::string s;
    for (const auto& e : j) {
      if (!s.empty()) s += ' ';
      s += e.is_string() ? e.get<std::string>() : e.dump();
    }
    out.emplace_back(key, s);
  } else if (j.is_null()) {
    out.emplace_back(key, std::nullopt);
  } else if (j.is_string()) {
    out.emplace_back(key, j.get<std::string>());
  } else {
    out.emplace_back(key, j.dump());
  }
}

}  // namespace

std::vector<ProvenanceRow> flatten_provenance(const nlohmann::ordered_json& j) {
  std::vector<ProvenanceRow> out;
  flatten_into(j, "", out);
  return out;
}

std::optional<nlohmann::ordered_json> read_provenance(const fs::path& run_folder) {
  const fs::path f = run_folder / "provenance.json";
  std::error_code ec;
  if (!fs::exists(f, ec)) return std::nullopt;
  std::ifstream in(f);
  try {
    return nlohmann::ordered_json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(f.string() + ": not valid JSON: " + e.what());
  }
}

}  // namespace amflow
