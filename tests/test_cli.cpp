// The amflow command as a user runs it: exit statuses and what it prints.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <regex>
#include <set>
#include <string>

#include "test_support.hpp"

namespace {

using Result = amflow::test::CliResult;
Result run(const std::string& args) { return amflow::test::amflow_cli(args); }

const std::string kFixtures = AMFLOW_TEST_PIPELINE_DIR;
const std::string kExample = std::string(AMFLOW_SOURCE_DIR) + "/pipelines/examples/pid_mass.yaml";

}  // namespace

TEST(Cli, InvalidPipelineExitsWith2AndShowsTheLine) {
  const auto r = run("check " + kFixtures + "/invalid-unknown-node-type.yaml");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_TRUE(std::regex_search(
      r.output, std::regex("invalid-unknown-node-type.yaml:6:16: error: nodes.src.type: "
                           "unknown node type 'countr'; did you mean 'counter'")))
      << r.output;
  EXPECT_NE(r.output.find("src: { type: countr, rate: 10 }"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("nothing was run"), std::string::npos);
}

TEST(Cli, AMissingPipelineFileIsNamedWithTheNearestOne) {
  // As a user types it, from the repository's root.
  const std::string cmd = "cd " + std::string(AMFLOW_SOURCE_DIR) +
                          " && " AMFLOW_EXE " run pipelines/peg_in_hole_outdor.yaml 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p)) out += buf.data();
  const int st = pclose(p);
  EXPECT_EQ(WEXITSTATUS(st), 2) << out;
  EXPECT_EQ(out,
            "pipelines/peg_in_hole_outdor.yaml: error: pipeline file not found; did you mean "
            "'pipelines/peg_in_hole_outdoor.yaml'?\n1 error; nothing was run.\n");
  // Nothing near: no suggestion.
  const auto r = run("check " + kFixtures + "/zzzz.yaml");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.output, kFixtures +
                          "/zzzz.yaml: error: pipeline file not found\n"
                          "1 error; nothing was run.\n");
  // An included file: the nearest of the including file's folder.
  const auto dir = amflow::test::temp_dir("include");
  amflow::test::write_file(dir / "base.yaml", "amflow: 2\nnodes: {}\n");
  const auto main =
      amflow::test::write_file(dir / "main.yaml", "amflow: 2\ninclude: [bsae.yaml]\n");
  const auto i = run("check " + main.string());
  EXPECT_NE(i.output.find("main.yaml:2:11: error: include: included file '" +
                          (dir / "bsae.yaml").string() + "' not found; did you mean '" +
                          (dir / "base.yaml").string() + "'?"),
            std::string::npos)
      << i.output;
}

TEST(Cli, RunWritesTheRunFolderAndPrintsASummary) {
  const auto out = amflow::test::temp_dir("runs");
  const auto r = run("run " + kExample + " --out " + out.string() + " --set clock.duration=2");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(std::regex_search(r.output,
                                std::regex("run 'pid_mass' seed 1 completed: 2.00 s of sim time")))
      << r.output;
  EXPECT_NE(r.output.find("rms_error"), std::string::npos);
  int folders = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(out))
    if (e.path().filename() == "metrics.json") ++folders;
  EXPECT_EQ(folders, 1);
}

TEST(Cli, TwoRunsWithTheSameSeedWriteIdenticalResults) {
  const auto out = amflow::test::temp_dir("runs");
  const std::string args =
      "run " + kExample +
      " -q --set clock.duration=3 --set nodes.reference.params.noise_std=0.1 --out ";
  ASSERT_EQ(run(args + (out / "a").string()).status, 0);
  ASSERT_EQ(run(args + (out / "b").string()).status, 0);
  ASSERT_EQ(run(args + (out / "c").string() + " --seed 2").status, 0);
  auto find = [&](const std::string& sub, const std::string& file) {
    for (const auto& e : std::filesystem::recursive_directory_iterator(out / sub))
      if (e.path().filename() == file) return e.path();
    return std::filesystem::path();
  };
  auto slurp = [](const std::filesystem::path& p) {
    std::ifstream f(p);
    return std::string(std::istreambuf_iterator<char>(f), {});
  };
  // Recorded series, dumped by SQLite itself.
  auto dump = [&](const std::string& sub) {
    const auto db = find(sub, "run.db");
    FILE* p = popen(("sqlite3 " + db.string() +
                     " 'SELECT * FROM \"ts:plant.position\"; SELECT * FROM \"ts:pid.command\";'")
                        .c_str(),
                    "r");
    std::string s;
    std::array<char, 4096> buf{};
    while (std::fgets(buf.data(), buf.size(), p)) s += buf.data();
    pclose(p);
    return s;
  };
  EXPECT_EQ(slurp(find("a", "metrics.json")), slurp(find("b", "metrics.json")));
  EXPECT_NE(slurp(find("a", "metrics.json")), slurp(find("c", "metrics.json")));
  const std::string da = dump("a");
  EXPECT_GT(da.size(), 10000u);
  EXPECT_EQ(da, dump("b"));
  EXPECT_NE(da, dump("c"));
  EXPECT_EQ(slurp(find("a", "pipeline.yaml")), slurp(find("b", "pipeline.yaml")));
}

TEST(Cli, FaultingRunExitsWith1NamingTheNode) {
  const auto out = amflow::test::temp_dir("runs");
  const auto file = amflow::test::write_file(out / "flaky.yaml",
                                             "amflow: 2\nplugins: [broken_step_throws]\n"
                                             "nodes:\n  motor: { type: flaky }\n");
  const auto r = run("run " + file.string() + " --out " + out.string());
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("node 'motor' (flaky) failed at t = 0.5"), std::string::npos) << r.output;
}

TEST(Cli, BadSetPathExitsWith2) {
  const auto r = run("check " + kExample + " --set nodes.pdi.params.kp=3");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("no key 'pdi' under 'nodes'; did you mean 'pid'?"), std::string::npos)
      << r.output;
}

TEST(Cli, PluginsJsonListsTypesPortsAndParams) {
  const auto r = run("plugins --json");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.output.find("\"name\": \"signal_generator\""), std::string::npos);
  EXPECT_NE(r.output.find("\"type\": \"amflow.msgs.Scalar\""), std::string::npos);
  EXPECT_NE(r.output.find("\"default\": \"sine\""), std::string::npos);
  EXPECT_NE(r.output.find("broken_wrong_abi"), std::string::npos);  // listed under errors
}

TEST(Cli, RunWithPlotsDrawsEveryRecordedSeries) {
  const auto out = amflow::test::temp_dir("runs");
  const auto r =
      run("run " + kExample + " -q --plots --set clock.duration=1 --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  std::set<std::string> pngs;
  for (const auto& e : std::filesystem::recursive_directory_iterator(out))
    if (e.path().extension() == ".png" && std::filesystem::file_size(e.path()) > 1000)
      pngs.insert(e.path().filename().string());
  EXPECT_EQ(pngs, (std::set<std::string>{"series_pid.command.png", "series_plant.position.png",
                                         "series_reference.signal.png"}));
  EXPECT_EQ(run("report " + out.string()).status, 2);  // not a run folder
}

TEST(Cli, CompareWritesTablesAndPlots) {
  const auto out = amflow::test::temp_dir("cmp");
  const auto r =
      run("compare " + kExample + " --seeds 2 -j 2 --set clock.duration=1 --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("## stiff − soft (paired by seed)"), std::string::npos) << r.output;
  int found = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(out))
    found += e.path().filename() == "metrics.png" || e.path().filename() == "compare.json";
  EXPECT_EQ(found, 2);
}

TEST(Cli, CompareOfSeedIndependentRunsSaysThereIsNoRandomnessToTest) {
  // pid_mass has no noise: soft and stiff differ by the same amount on every
  // seed, which is no evidence of anything a p-value could measure.
  const auto out = amflow::test::temp_dir("cmp");
  const auto r =
      run("compare " + kExample + " --variants soft,stiff --seeds 3 -j 2 --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("on every seed: no randomness to test"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find(" * |"), std::string::npos) << r.output;  // no star anywhere
  EXPECT_EQ(r.output.find("t(2)"), std::string::npos) << r.output;  // no t-test of rms_error
}

TEST(Cli, GraphPrintsDot) {
  const auto r = run("graph " + kExample);
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.output.find("digraph \"pid_mass\""), std::string::npos);
  EXPECT_NE(r.output.find("\"pid\":o_command -> \"plant\":i_force"), std::string::npos) << r.output;
}

TEST(Cli, EverySubcommandHasHelp) {
  for (const char* sub : {"run", "check", "graph", "plugins", "compare", "report", "collect"}) {
    const auto r = run(std::string(sub) + " --help");
    EXPECT_EQ(r.status, 0) << sub;
    EXPECT_NE(r.output.find("Usage"), std::string::npos) << sub;
  }
  const auto r = run("frobnicate");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("unknown command 'frobnicate'"), std::string::npos) << r.output;
}

TEST(Cli, UnknownCommandIsNamedWithASuggestionAndTheCommandsThereAre) {
  auto r = run("bogus");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("unknown command 'bogus'\n"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("commands: run, check, graph"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("testkit-echo (testkit)"), std::string::npos) << r.output;
  r = run("chekc pipeline.yaml");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("unknown command 'chekc'; did you mean 'check'?"), std::string::npos)
      << r.output;
  r = run("testkit-ehco");
  EXPECT_NE(r.output.find("did you mean 'testkit-echo'?"), std::string::npos) << r.output;
}

TEST(Cli, PluginContributedCommandRunsWithItsArguments) {
  auto r = run("testkit-echo a 'b c' --flag");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("testkit-echo: argc=4 argv0='amflow testkit-echo' [a] [b c] [--flag]"),
            std::string::npos)
      << r.output;
  EXPECT_EQ(run("testkit-echo --fail").status, 3);  // its exit status is amflow's
  r = run("testkit-echo --throw");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("command 'testkit-echo' of plugin 'testkit' failed: told to throw"),
            std::string::npos)
      << r.output;
}

TEST(Cli, HelpListsPluginContributedCommandsWithTheirPlugin) {
  const auto r = run("--help");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("Commands from plugins"), std::string::npos) << r.output;
  EXPECT_TRUE(std::regex_search(
      r.output,
      std::regex("testkit-echo +Print the arguments \\(a test command\\) \\[plugin testkit\\]")))
      << r.output;
#ifdef AMFLOW_TEST_HAVE_POLICY
  EXPECT_TRUE(std::regex_search(r.output, std::regex("\n  train +.*\\[plugin policy_tools\\]")))
      << r.output;
#endif
}

TEST(Cli, PluginsShowsTheSearchPathAndWhyEachFolderIsOnIt) {
  const auto r = run("plugins");
  EXPECT_NE(r.output.find(std::string(AMFLOW_TEST_PLUGIN_DIR) + "  (AMFLOW_PLUGIN_PATH)"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("(the install prefix (<exe>/../lib/amflow/plugins))"), std::string::npos)
      << r.output;
#ifdef AMFLOW_TEST_HAVE_POLICY
  EXPECT_NE(r.output.find("command amflow train"), std::string::npos) << r.output;
#endif
}

TEST(Cli, SeedsAreUnsigned64BitIntegers) {
  auto r = run("check " + kExample + " --seed -3");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--seed: seeds are integers from 0 to 18446744073709551615 (2^64-1), "
                          "not '-3'"),
            std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("e+308"), std::string::npos) << r.output;
  EXPECT_EQ(run("check " + kExample + " --seed 1.5").status, 2);
  EXPECT_EQ(run("check " + kExample + " --seed 18446744073709551616").status, 2);
  r = run("check " + kExample + " --seed 18446744073709551615");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("seed 18446744073709551615"), std::string::npos) << r.output;
  r = run("compare " + kExample + " --seed -1");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("not '-1'"), std::string::npos) << r.output;
}

TEST(Cli, CountsAreIntegersFromOne) {
  auto r = run("compare " + kExample + " --seeds 0");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--seeds: must be an integer from 1 to 2147483647, not '0'"),
            std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("1797693"), std::string::npos) << r.output;
  r = run("compare " + kExample + " -j abc");
  EXPECT_NE(r.output.find("--jobs: must be an integer from 1 to 2147483647, not 'abc'"),
            std::string::npos)
      << r.output;
  r = run("collect " + kExample + " --demos -2");
  EXPECT_NE(r.output.find("--demos: must be an integer from 1 to 2147483647, not '-2'"),
            std::string::npos)
      << r.output;
}

TEST(Cli, CollectWithoutARecorderIsAnError) {
  const auto r = run("collect " + kExample + " --demos 1");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("records nothing to collect: no node sets the metric collect.saved"),
            std::string::npos)
      << r.output;
}

// `train` is the policy plugin's command, not a built-in.
TEST(Cli, TrainIsThePolicyPluginsCommand) {
#ifndef AMFLOW_TEST_HAVE_POLICY
  GTEST_SKIP() << "the policy_diffusion plugin is not built";
#endif
  auto r = run("train --help");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("Usage: amflow train [OPTIONS] CONFIG"), std::string::npos) << r.output;
  r = run("train /nonexistent/train.yaml --steps abc");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--steps: must be an integer from 1 to 2147483647, not 'abc'"),
            std::string::npos)
      << r.output;
  r = run("train /nonexistent/train.yaml --threads 0");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--threads"), std::string::npos) << r.output;
  r = run("train /nonexistent/train.yaml");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("training config '/nonexistent/train.yaml' does not exist"),
            std::string::npos)
      << r.output;
}

namespace {
// The shipped plugins (sim_mujoco, estimator_lio, ...), as a user has them.
Result run_shipped(const std::string& args) {
  return amflow::test::amflow_cli(args, AMFLOW_BUILD_PLUGIN_DIR);
}

double json_number(const std::filesystem::path& file, const std::string& key) {
  std::ifstream f(file);
  const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const std::regex re("\"" + key + "\": ([-0-9.e+]+)");
  std::smatch m;
  if (!std::regex_search(text, m, re)) return std::nan("");
  return std::stod(m[1]);
}
}  // namespace

// A plugin that brings libGLX (policy_diffusion, through libtorch's OpenCV)
// loaded before sim_mujoco: MuJoCo's fatal error is a configure error that
// names the fix, not "Press Enter to exit" and exit(1).
TEST(Cli, GlLoadedBeforeTheSimulatorIsAClearConfigureError) {
#ifndef AMFLOW_TEST_HAVE_POLICY
  GTEST_SKIP() << "the policy_diffusion plugin is not built";
#endif
  const auto dir = amflow::test::temp_dir("gl_order");
  const auto r =
      run_shipped("run " + kFixtures + "/gl-policy-before-sim.yaml -q --run-dir " + dir.string());
  EXPECT_NE(r.status, 0) << r.output;
  EXPECT_TRUE(std::regex_search(
      r.output, std::regex("sim_mujoco camera: MuJoCo: gladLoadGL error: .*List sim_mujoco "
                           "first in the pipeline's `plugins:`")))
      << r.output;
  EXPECT_EQ(r.output.find("Press Enter"), std::string::npos) << r.output;
}

// The LIO's trajectory and the ground truth of a run, exported as TUM files,
// give through an evo-style ATE (share/tum_ate.py: evo_ape's pairing and
// RMSE, written apart from amflow) the ATE that trajectory_metrics computed
// in the run, within 1 mm.
TEST(Cli, TumExportReproducesTheRunsAteThroughAnEvoStyleScript) {
  const auto dir = amflow::test::temp_dir("tum_run") / "lio_hover";
  std::filesystem::remove_all(dir);
  const auto r = run_shipped("run " + std::string(AMFLOW_SOURCE_DIR) +
                             "/pipelines/lio_hover.yaml -q --run-dir " + dir.string() +
                             " --set clock.duration=8");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto e = run_shipped("export tum " + dir.string() + " --from 1.0");
  ASSERT_EQ(e.status, 0) << e.output;
  EXPECT_TRUE(std::regex_search(e.output, std::regex("wrote .*/tum/lio.state.tum: [0-9]+ poses")))
      << e.output;
  const auto gt = dir / "tum" / "sim.ground_truth.tum", est = dir / "tum" / "lio.state.tum";
  ASSERT_TRUE(std::filesystem::exists(gt) && std::filesystem::exists(est)) << e.output;
  {
    std::ifstream f(est);
    std::string header, line;
    std::getline(f, header);
    std::getline(f, line);
    EXPECT_TRUE(std::regex_match(line, std::regex("([-0-9.]+ ){7}[-0-9.]+"))) << line;
  }
  const std::string script = std::string(AMFLOW_SOURCE_DIR) + "/share/tum_ate.py";
  FILE* p =
      popen(("/usr/bin/python3 " + script + " " + gt.string() + " " + est.string() + " --json 2>&1")
                .c_str(),
            "r");
  std::string out;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p)) out += buf.data();
  ASSERT_EQ(pclose(p), 0) << out;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(out, m, std::regex("\"rmse\": ([-0-9.e]+)"))) << out;
  const double evo_style = std::stod(m[1]);
  const double amflow = json_number(dir / "metrics.json", "ate_rmse_m");
  ASSERT_TRUE(std::isfinite(amflow)) << "no ate_rmse_m in metrics.json";
  EXPECT_GT(amflow, 0.0);
  EXPECT_NEAR(evo_style, amflow, 1e-3) << out;
  std::printf("ATE: trajectory_metrics %.6f m, evo-style from the TUM files %.6f m\n", amflow,
              evo_style);

  // Bad input: each a located error, nothing written.
  const auto unknown = run_shipped("export tum " + dir.string() + " --series lio.stat --dir " +
                                   (dir / "bad").string());
  EXPECT_EQ(unknown.status, 2);
  EXPECT_TRUE(std::regex_search(
      unknown.output,
      std::regex("records no series 'lio.stat'; its pose series: sim.ground_truth, lio.state")))
      << unknown.output;
  const auto scalar = run_shipped("export tum " + dir.string() + " --series lio.solve_time");
  EXPECT_EQ(scalar.status, 2);
  EXPECT_TRUE(std::regex_search(
      scalar.output, std::regex("series 'lio.solve_time' is amflow.msgs.Scalar, not a pose")))
      << scalar.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "bad"));
}

// A UMI store written by python3-zarr and cjxl, imported with `amflow import
// umi` and trained on for a few steps with `amflow train`.
TEST(Cli, AUmiStoreImportsAndTrains) {
  ASSERT_EQ(std::system("/usr/bin/python3 -c 'import zarr' 2>/dev/null && command -v cjxl "
                        ">/dev/null"),
            0)
      << "python3-zarr and libjxl-tools: run scripts/install_deps.sh";
  const auto dir = amflow::test::temp_dir("umi_cli");
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string store = (dir / "store.zarr").string();
  ASSERT_EQ(std::system(("/usr/bin/python3 " + std::string(AMFLOW_SOURCE_DIR) +
                         "/plugins/policy_diffusion/tests/umi_store.py " + store + " " +
                         (dir / "e.json").string() + " --zip " + store + ".zip > /dev/null")
                            .c_str()),
            0);
  const auto h5 = dir / "imported.h5";
  const auto imp =
      run_shipped("import umi " + store + ".zip -o " + h5.string() + " --every 1 --size 16x16");
  ASSERT_EQ(imp.status, 0) << imp.output;
  EXPECT_TRUE(std::regex_search(
      imp.output, std::regex("imported 2 episodes from .*store.zarr.zip into .*imported.h5 "
                             "\\(60 Hz, 16x16 images\\)")))
      << imp.output;
  const auto again = run_shipped("import umi " + store + " -o " + h5.string());
  EXPECT_EQ(again.status, 1);
  EXPECT_NE(again.output.find("exists: the import writes a new dataset"), std::string::npos)
      << again.output;
  const auto bad_size = run_shipped("import umi " + store + " -o x.h5 --size 16");
  EXPECT_EQ(bad_size.status, 2);
  EXPECT_NE(bad_size.output.find("--size: expected HEIGHTxWIDTH"), std::string::npos);
  {
    std::ofstream cfg(dir / "train.yaml");
    cfg << "dataset: imported.h5\noutput_dir: out\nseed: 1\nsteps: 3\nbatch_size: 4\n"
           "lr: 1.0e-3\nwarmup_steps: 1\ncheckpoint_every: 0\nlog_every: 1\nthreads: 1\n"
           "resume: false\nmodel:\n  obs_horizon: 2\n  horizon: 4\n  action_steps: 2\n"
           "  image_size: [16, 16]\n  crop: 14\n  encoder_channels: [4, 8, 8, 8]\n"
           "  image_feature_dim: 8\n  down_dims: [32, 64]\n  kernel_size: 3\n  n_groups: 4\n"
           "  step_embed_dim: 16\n";
  }
  const auto tr = run_shipped("train " + (dir / "train.yaml").string());
  ASSERT_EQ(tr.status, 0) << tr.output;
  EXPECT_TRUE(std::regex_search(tr.output, std::regex("trained 3 steps .*: 12 samples")))
      << tr.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "out" / "policy.pt"));
}
