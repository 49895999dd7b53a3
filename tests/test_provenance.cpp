// Provenance: SHA-256 against published digests and sha256sum, /proc/cpuinfo
// parsing against fixtures, the build's commit against git, and what
// `amflow run` writes (provenance.json and run.db's provenance table).
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <random>
#include <regex>
#include <set>
#include <string>

#include "amflow/framework/provenance.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace amflow;

namespace {

// stdout of a shell command; `status` its exit status.
std::string shell(const std::string& cmd, int* status = nullptr) {
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p)) out += buf.data();
  const int st = pclose(p);
  if (status) *status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return out;
}

// The digest /usr/bin/sha256sum prints for a file.
std::string sha256sum(const fs::path& f) {
  int st = 0;
  const std::string out = shell("/usr/bin/sha256sum '" + f.string() + "'", &st);
  EXPECT_EQ(st, 0) << out;
  return out.substr(0, out.find(' '));
}

std::string trim(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s;
}

// Excerpts of real /proc/cpuinfo files (two logical CPUs each).
const char* const kXeonCpuinfo = R"(processor	: 0
vendor_id	: GenuineIntel
cpu family	: 6
model		: 106
model name	: Intel(R) Xeon(R) Platinum 8375C CPU @ 2.90GHz
flags		: fpu vme de pse tsc msr pae mce cx8 apic sep mtrr pge mca cmov pat pse36 clflush mmx fxsr sse sse2 ss ht syscall nx pdpe1gb rdtscp lm constant_tsc rep_good nopl xtopology nonstop_tsc cpuid aperfmperf tsc_known_freq pni pclmulqdq ssse3 fma cx16 pcid sse4_1 sse4_2 x2apic movbe popcnt tsc_deadline_timer aes xsave avx f16c rdrand hypervisor lahf_lm abm 3dnowprefetch invpcid_single ssbd ibrs ibpb stibp ibrs_enhanced fsgsbase tsc_adjust bmi1 avx2 smep bmi2 erms invpcid avx512f avx512dq rdseed adx smap avx512ifma clflushopt clwb avx512cd sha_ni avx512bw avx512vl xsaveopt xsavec xgetbv1 xsaves wbnoinvd ida arat avx512vbmi pku ospke avx512_vbmi2 gfni vaes vpclmulqdq avx512_vnni avx512_bitalg tme avx512_vpopcntdq rdpid md_clear flush_l1d arch_capabilities
bugs		: spectre_v1 spectre_v2 spec_store_bypass swapgs mmio_stale_data eibrs_pbrsb

processor	: 1
vendor_id	: GenuineIntel
model name	: Intel(R) Xeon(R) Platinum 8375C CPU @ 2.90GHz
flags		: fpu vme sse sse2 avx avx2 avx512f
)";

const char* const kEpycCpuinfo = R"(processor	: 0
vendor_id	: AuthenticAMD
cpu family	: 23
model		: 49
model name	: AMD EPYC 7R32
flags		: fpu vme de pse tsc msr pae mce cx8 apic sep mtrr pge mca cmov pat pse36 clflush mmx fxsr fxsr_opt sse sse2 ht syscall nx mmxext pdpe1gb rdtscp lm constant_tsc rep_good nopl nonstop_tsc cpuid extd_apicid aperfmperf tsc_known_freq pni pclmulqdq ssse3 fma cx16 sse4_1 sse4_2 movbe popcnt aes xsave avx f16c rdrand hypervisor lahf_lm cmp_legacy cr8_legacy abm sse4a misalignsse 3dnowprefetch topoext ssbd ibrs ibpb stibp vmmcall fsgsbase bmi1 avx2 smep bmi2 rdseed adx smap clflushopt clwb sha_ni xsaveopt xsavec xgetbv1 clzero xsaveerptr rdpru wbnoinvd arat npt nrip_save rdpid

processor	: 1
vendor_id	: AuthenticAMD
model name	: AMD EPYC 7R32
flags		: fpu sse sse2
)";

const char* const kGravitonCpuinfo = R"(processor	: 0
BogoMIPS	: 243.75
Features	: fp asimd evtstrm aes pmull sha1 sha2 crc32 atomics fphp asimdhp cpuid asimdrdm jscvt fcma lrcpc dcpop sha3 sm3 sm4 asimddp sha512 sve asimdfhm dit uscat ilrcpc flagm ssbs paca pacg dcpodp svei8mm svebf16 i8mm bf16 dgh rng
CPU implementer	: 0x41
CPU part	: 0xd40
)";

}  // namespace

TEST(Provenance, Sha256MatchesTheFips180_2Examples) {
  // FIPS 180-2, appendix B.1 and B.2, and the digest of the empty message.
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  const auto dir = test::temp_dir("files");
  EXPECT_EQ(sha256_file(test::write_file(dir / "abc", "abc")),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_file(test::write_file(dir / "empty", "")),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
}

TEST(Provenance, Sha256OfAFileSeveralChunksLongMatchesSha256sum) {
  // 1 MiB + 7 bytes of noise: many read chunks and a partial last one.
  const auto dir = test::temp_dir("files");
  std::mt19937_64 rng(42);
  std::string bytes(1024 * 1024 + 7, '\0');
  for (auto& c : bytes) c = static_cast<char>(rng() & 0xff);
  const auto f = test::write_file(dir / "noise.bin", bytes);
  ASSERT_EQ(fs::file_size(f), bytes.size());
  EXPECT_EQ(sha256_file(f), sha256sum(f));
  EXPECT_EQ(sha256_file(f), sha256_hex(bytes));
}

TEST(Provenance, Sha256OfAMissingFileThrowsNamingIt) {
  try {
    sha256_file("/nonexistent/checkpoint.pt");
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(std::regex_search(e.what(), std::regex("cannot read /nonexistent/checkpoint.pt")))
        << e.what();
  }
}

TEST(Provenance, CpuinfoWithAvx512GivesTheFixedListInOrder) {
  const CpuInfo c = parse_cpuinfo(kXeonCpuinfo);
  EXPECT_EQ(c.model, "Intel(R) Xeon(R) Platinum 8375C CPU @ 2.90GHz");
  EXPECT_EQ(c.logical_cpus, 2);
  // From the first processor's flags, where SSE3 is called "pni".
  const std::vector<std::string> want = {
      "sse2", "sse3",    "ssse3",    "sse4_1",   "sse4_2",   "avx",      "avx2",
      "fma",  "avx512f", "avx512dq", "avx512cd", "avx512bw", "avx512vl", "avx512_vnni"};
  EXPECT_EQ(c.vector_extensions, want);
}

TEST(Provenance, CpuinfoWithoutAvx512) {
  const CpuInfo c = parse_cpuinfo(kEpycCpuinfo);
  EXPECT_EQ(c.model, "AMD EPYC 7R32");
  EXPECT_EQ(c.logical_cpus, 2);
  const std::vector<std::string> want = {"sse2",   "sse3", "ssse3", "sse4_1",
                                         "sse4_2", "avx",  "avx2",  "fma"};
  EXPECT_EQ(c.vector_extensions, want);
}

TEST(Provenance, CpuinfoOfAnArmCpuReadsFeatures) {
  const CpuInfo c = parse_cpuinfo(kGravitonCpuinfo);
  EXPECT_EQ(c.model, "unknown");  // Arm's cpuinfo has no model name
  EXPECT_EQ(c.logical_cpus, 1);
  EXPECT_EQ(c.vector_extensions, (std::vector<std::string>{"asimd", "sve"}));
}

TEST(Provenance, ThisMachinesCpuAgreesWithNproc) {
  const CpuInfo c = detect_cpu();
  int st = 0;
  // Every online CPU, as /proc/cpuinfo lists them (not the affinity mask a
  // test runner may set, which `nproc` would count).
  EXPECT_EQ(std::to_string(c.logical_cpus), trim(shell("getconf _NPROCESSORS_ONLN", &st)));
  EXPECT_EQ(st, 0);
  EXPECT_EQ(c.arch, trim(shell("uname -m")));
  EXPECT_NE(c.model, "");
}

TEST(Provenance, BuildInfoIsTheSourceTreesHead) {
  const BuildInfo& b = build_info();
  EXPECT_EQ(b.version, AMFLOW_PROJECT_VERSION);
  int st = 0;
  const std::string head =
      trim(shell("git -C '" AMFLOW_SOURCE_DIR "' rev-parse HEAD 2>/dev/null", &st));
  if (st != 0) {
    EXPECT_EQ(b.commit, "unknown");
    EXPECT_FALSE(b.dirty.has_value());
    return;
  }
  EXPECT_EQ(b.commit, head) << "built from another commit: rebuild";
  EXPECT_TRUE(b.dirty.has_value());
  // `amflow --version` says the same.
  const std::string v = shell(AMFLOW_EXE " --version");
  EXPECT_TRUE(
      std::regex_search(v, std::regex("^amflow " + b.version + " \\(commit " + head.substr(0, 12) +
                                      (*b.dirty ? ", dirty" : "") + "\\)\n")))
      << v;
}

TEST(Provenance, VersionLineSaysUnknownOutsideAGitCheckout) {
  BuildInfo b;
  b.version = "1.2.3";
  b.commit = "unknown";
  EXPECT_EQ(version_line(b), "amflow 1.2.3 (commit unknown)");
  b.commit = "1a2b3c4d5e6f7a8b9c0d1a2b3c4d5e6f7a8b9c0d";
  b.dirty = true;
  EXPECT_EQ(version_line(b), "amflow 1.2.3 (commit 1a2b3c4d5e6f, dirty)");
  b.dirty = false;
  EXPECT_EQ(version_line(b), "amflow 1.2.3 (commit 1a2b3c4d5e6f)");
}

TEST(Provenance, FilesAreResolvedAsTheNodeResolvesThem) {
  // A path that exists relative to the source tree only: found through
  // AMFLOW_DATA_PATH, as Context::resolve_path finds it, and not without.
  const std::string rel = "pipelines/examples/pid_mass.yaml";
  const std::string yaml =
      "amflow: 2\nplugins: [testkit]\nnodes:\n  p: { type: path_probe, params: { file: " + rel +
      ", fail: false } }\n  q: { type: path_probe, params: { file: no_such_file, fail: false } }\n";
  unsetenv("AMFLOW_DATA_PATH");
  auto l = test::load_text(yaml);
  EXPECT_TRUE(file_provenance(l->graph).empty());
  setenv("AMFLOW_DATA_PATH", AMFLOW_SOURCE_DIR, 1);
  const auto files = file_provenance(l->graph);
  unsetenv("AMFLOW_DATA_PATH");
  ASSERT_EQ(files.size(), 1u);
  const fs::path want = (fs::path(AMFLOW_SOURCE_DIR) / rel).lexically_normal();
  EXPECT_EQ(files[0].node, "p");
  EXPECT_EQ(files[0].param, "file");
  EXPECT_EQ(files[0].path, want.string());
  EXPECT_EQ(files[0].size, fs::file_size(want));
  EXPECT_EQ(files[0].sha256, sha256sum(want));
}

TEST(Provenance, FlattenGivesDottedKeysAndSpaceSeparatedLists) {
  nlohmann::ordered_json j = {{"amflow", {{"commit", "abc"}, {"dirty", nullptr}}},
                              {"cpu", {{"logical_cpus", 8}, {"vector_extensions", {"avx", "fma"}}}},
                              {"files", {{"policy", {{"checkpoint", {{"sha256", "00ff"}}}}}}}};
  const std::vector<ProvenanceRow> want = {{"amflow.commit", "abc"},
                                           {"amflow.dirty", std::nullopt},
                                           {"cpu.logical_cpus", "8"},
                                           {"cpu.vector_extensions", "avx fma"},
                                           {"files.policy.checkpoint.sha256", "00ff"}};
  EXPECT_EQ(flatten_provenance(j), want);
}

namespace {

std::map<std::string, std::optional<std::string>> provenance_table(const fs::path& db_file) {
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open_v2(db_file.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_stmt* s = nullptr;
  EXPECT_EQ(sqlite3_prepare_v2(db, "SELECT key, value FROM provenance", -1, &s, nullptr), SQLITE_OK)
      << sqlite3_errmsg(db);
  std::map<std::string, std::optional<std::string>> out;
  while (s && sqlite3_step(s) == SQLITE_ROW) {
    const auto* k = reinterpret_cast<const char*>(sqlite3_column_text(s, 0));
    const auto* v = reinterpret_cast<const char*>(sqlite3_column_text(s, 1));
    out[k] = v ? std::optional<std::string>(v) : std::nullopt;
  }
  sqlite3_finalize(s);
  sqlite3_close(db);
  return out;
}

int run_amflow(const std::string& args, std::string* output) {
  int st = 0;
  *output =
      shell("AMFLOW_PLUGIN_PATH=" AMFLOW_TEST_PLUGIN_DIR " " AMFLOW_EXE " " + args + " 2>&1", &st);
  return st;
}

}  // namespace

TEST(Provenance, RunWritesProvenanceJsonAndTheRunDbTable) {
  const auto dir = test::temp_dir("run");
  test::write_file(dir / "weights.bin", "not really a checkpoint\n");
  fs::create_directories(dir / "a_folder");
  const auto pipeline = test::write_file(dir / "pipeline.yaml", R"(amflow: 2
name: provenance
plugins: [testkit]
clock: { duration: 0.5 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10, inputs: { in: src.out } }
  probe: { type: path_probe, params: { file: weights.bin, fail: false } }
  folder: { type: path_probe, params: { file: a_folder, fail: false } }
  missing: { type: path_probe, params: { file: missing.bin, fail: false } }
)");
  std::string out;
  ASSERT_EQ(run_amflow("run " + pipeline.string() + " -q --run-dir " + (dir / "r").string(), &out),
            0)
      << out;
  const auto j = read_provenance(dir / "r");
  ASSERT_TRUE(j.has_value());
  // The top-level keys in their fixed order.
  std::vector<std::string> keys;
  for (const auto& [k, v] : j->items()) keys.push_back(k);
  EXPECT_EQ(keys, (std::vector<std::string>{"amflow", "plugins", "files", "cpu", "blas", "host"}));

  // Only the plugin the run loaded, hashed as sha256sum hashes it.
  const fs::path so = fs::canonical(fs::path(AMFLOW_TEST_PLUGIN_DIR) / "amflow_testkit.so");
  ASSERT_EQ(j->at("plugins").size(), 1u) << j->at("plugins").dump(2);
  const auto& tk = j->at("plugins").at("testkit");
  EXPECT_EQ(tk.at("version"), "1.0.0");
  EXPECT_EQ(tk.at("path"), so.string());
  EXPECT_EQ(tk.at("size"), fs::file_size(so));
  EXPECT_EQ(tk.at("sha256"), sha256sum(so));

  // The parameter naming a regular file, and none for a folder or a missing file.
  ASSERT_EQ(j->at("files").size(), 1u) << j->at("files").dump(2);
  const auto& wf = j->at("files").at("probe").at("file");
  EXPECT_EQ(wf.at("path"), (dir / "weights.bin").string());
  EXPECT_EQ(wf.at("sha256"), sha256sum(dir / "weights.bin"));
  EXPECT_EQ(wf.at("size"), 24);

  EXPECT_EQ(j->at("amflow").at("commit"), build_info().commit);
  EXPECT_EQ(j->at("cpu").at("logical_cpus"), detect_cpu().logical_cpus);
  // testkit brings no BLAS.
  EXPECT_EQ(j->at("blas").at("library"), "none loaded");

  // run.db holds the same values under dotted keys.
  const auto table = provenance_table(dir / "r" / "run.db");
  EXPECT_EQ(table.at("plugins.testkit.sha256"), sha256sum(so));
  EXPECT_EQ(table.at("files.probe.file.sha256"), sha256sum(dir / "weights.bin"));
  EXPECT_EQ(table.at("amflow.commit"), build_info().commit);
  std::string ext;
  for (const auto& e : detect_cpu().vector_extensions) ext += (ext.empty() ? "" : " ") + e;
  EXPECT_EQ(table.at("cpu.vector_extensions"), ext);
  EXPECT_EQ(table.at("blas.library"), "none loaded");
  const auto rows = flatten_provenance(*j);
  EXPECT_EQ(table.size(), rows.size());
  for (const auto& [k, v] : rows) EXPECT_EQ(table.at(k), v) << k;

  // No time in it: a second run of the same build gives the same bytes.
  ASSERT_EQ(run_amflow("run " + pipeline.string() + " -q --run-dir " + (dir / "r2").string(), &out),
            0)
      << out;
  EXPECT_EQ(*read_provenance(dir / "r2"), *j);
}

TEST(Provenance, ARunThatFailsToConfigureStillHasItsProvenance) {
  const auto dir = test::temp_dir("run");
  test::write_file(dir / "weights.bin", "x");
  const auto pipeline = test::write_file(dir / "pipeline.yaml", R"(amflow: 2
name: provenance_fault
plugins: [testkit]
nodes:
  probe: { type: path_probe, params: { file: weights.bin } }
)");
  std::string out;
  EXPECT_NE(run_amflow("run " + pipeline.string() + " -q --run-dir " + (dir / "r").string(), &out),
            0)
      << out;
  EXPECT_NE(out.find("resolved to"), std::string::npos) << out;
  const auto j = read_provenance(dir / "r");
  ASSERT_TRUE(j.has_value());
  EXPECT_EQ(j->at("files").at("probe").at("file").at("sha256"), sha256sum(dir / "weights.bin"));
}

TEST(Provenance, ReadProvenanceOfAFolderWithoutOneIsEmptyAndOfBadJsonThrows) {
  const auto dir = test::temp_dir("run");
  EXPECT_FALSE(read_provenance(dir).has_value());
  test::write_file(dir / "provenance.json", "{ not json");
  try {
    read_provenance(dir);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(std::regex_search(e.what(), std::regex("provenance.json: not valid JSON")))
        << e.what();
  }
}

#ifdef AMFLOW_TEST_HAVE_POLICY
TEST(Provenance, BlasIsReportedWhenThePolicyPluginIsLoaded) {
  // This test process links no BLAS; the policy plugin's libtorch does.
  EXPECT_EQ(detect_blas().library, "none loaded");
  PluginRegistry reg({AMFLOW_BUILD_PLUGIN_DIR});
  reg.load("policy_diffusion");
  const BlasInfo b = detect_blas();
  ASSERT_NE(b.library, "none loaded");
  EXPECT_TRUE(std::regex_search(fs::path(b.library).filename().string(),
                                std::regex("^lib(blas|cblas|openblas|mkl|atlas|blis)")))
      << b.library;
  EXPECT_EQ(b.library, fs::canonical(b.library).string());  // a real path
  // Mapped in this process, as the kernel sees it.
  std::ifstream maps("/proc/self/maps");
  const std::string m(std::istreambuf_iterator<char>(maps), {});
  for (const auto& l : b.loaded) EXPECT_NE(m.find(l), std::string::npos) << l;
  // Debian's libopenblas0-serial (scripts/install_deps.sh) is the BLAS of
  // libtorch here: OpenBLAS says its configuration.
  if (b.library.find("openblas") != std::string::npos) {
    EXPECT_TRUE(std::regex_search(b.openblas_config, std::regex("^OpenBLAS \\d+\\.\\d+")))
        << b.openblas_config;
  }
}
#endif
