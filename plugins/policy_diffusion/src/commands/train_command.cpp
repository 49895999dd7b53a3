// `amflow train CONFIG`: trains a Diffusion Policy. A command the plugin
// contributes to the CLI (sdk: amflow/command.hpp); amflow finds it in the
// plugin and calls train_command() with the arguments after `train`.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <climits>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <string>

#include "amflow/command.hpp"
#include "amflow/policy/trainer.hpp"

namespace amflow::policy {

namespace {

std::string hms(double s) {
  const long t = static_cast<long>(s + 0.5);
  char b[32];
  if (t >= 3600)
    std::snprintf(b, sizeof b, "%ldh%02ldm", t / 3600, (t / 60) % 60);
  else
    std::snprintf(b, sizeof b, "%ldm%02lds", t / 60, t % 60);
  return b;
}

constexpr int kExitOk = 0, kExitFailed = 1, kExitInvalid = 2;

// SIGINT, SIGTERM and SIGHUP end training after the current step, its state
// saved; a second one ends the process at once (the last checkpoint stays).
volatile std::sig_atomic_t g_stop_signal = 0;

extern "C" void on_train_stop_signal(int sig) {
  if (g_stop_signal != 0) {
    std::signal(sig, SIG_DFL);
    std::raise(sig);
    return;
  }
  g_stop_signal = sig;
}

void catch_stop_signals() {
  struct sigaction sa {};
  sa.sa_handler = on_train_stop_signal;
  sigemptyset(&sa.sa_mask);
  for (int s : {SIGINT, SIGTERM, SIGHUP}) sigaction(s, &sa, nullptr);
}

// Checked before CLI11 converts the text, so that the error says what is
// expected: "--steps: must be an integer from 1 to 2147483647, not 'abc'".
CLI::Validator positive_int() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        try {
          std::size_t end = 0;
          const long long v = std::stoll(s, &end);
          if (end == s.size() && v >= 1 && v <= INT_MAX) return {};
        } catch (const std::exception&) {
        }
        return "must be an integer from 1 to " + std::to_string(INT_MAX) + ", not '" + s + "'";
      },
      "1..2^31-1", "positive int");
}

}  // namespace

int train_command(int argc, char** argv) {
  CLI::App app{
      "Trains a Diffusion Policy on an HDF5 demonstration dataset (docs/policy.md).\n"
      "Writes OUTPUT_DIR/policy.pt (EMA weights + normaliser + config) and\n"
      "OUTPUT_DIR/train_state.pt (to resume) every checkpoint_every steps.\n"
      "Exit status: 0 done, 1 training failed, 2 invalid input.",
      argc > 0 ? argv[0] : "amflow train"};
  std::string config;
  int steps = 0, threads = 0, stop_at = 0;
  bool no_resume = false;
  app.add_option("CONFIG", config, "Training config (YAML)")->required();
  app.add_option("--steps", steps, "Total training steps (overrides the config's steps)")
      ->check(positive_int());
  app.add_option("--threads", threads, "Intra-op threads of libtorch (overrides threads)")
      ->check(positive_int());
  app.add_option("--stop-at", stop_at, "Stop (and save) at this step, to train in slices")
      ->check(positive_int());
  app.add_flag("--no-resume", no_resume, "Start afresh even if OUTPUT_DIR/train_state.pt exists");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kExitOk : kExitInvalid;
  }

  TrainConfig cfg;
  try {
    cfg = load_train_config(config);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return kExitInvalid;
  }
  if (steps > 0) cfg.steps = steps;
  if (threads > 0) cfg.threads = threads;
  if (no_resume) cfg.resume = false;
  if (stop_at > 0) cfg.stop_at = stop_at;
  const bool tty = isatty(STDERR_FILENO);
  std::fprintf(stderr, "amflow train: %s -> %s (%d steps, batch %d, %d thread%s)\n",
               cfg.dataset.c_str(), cfg.output_dir.c_str(), cfg.steps, cfg.batch_size, cfg.threads,
               cfg.threads == 1 ? "" : "s");
  try {
    bool announced = false;
    catch_stop_signals();
    const auto sum = train(cfg, {}, [&](const TrainProgress& p) {
      if (!announced && p.resumed)
        std::fprintf(stderr, "resumed from %s/train_state.pt\n", cfg.output_dir.c_str());
      announced = true;
      const double frac = static_cast<double>(p.step) / p.total;
      const int width = 24, fill = static_cast<int>(frac * width + 0.5);
      const double rate = p.samples_per_s / cfg.batch_size;  // steps/s
      const double eta = rate > 0 ? (p.total - p.step) / rate : 0.0;
      std::fprintf(
          stderr,
          "%s  step %6d/%d [%s%s] %3.0f%%  loss %.5f  lr %.2e  %6.1f samples/s  %s, eta %s%s",
          tty ? "\r" : "", p.step, p.total,
          std::string(static_cast<std::size_t>(fill), '#').c_str(),
          std::string(static_cast<std::size_t>(width - fill), '.').c_str(), frac * 100.0, p.loss,
          p.lr, p.samples_per_s, hms(p.elapsed_s).c_str(), hms(eta).c_str(), tty ? " " : "\n");
      std::fflush(stderr);
    }, [] { return g_stop_signal != 0; });
    if (tty) std::fprintf(stderr, "\n");
    if (sum.interrupted) {
      std::fprintf(stderr,
                   "interrupted at step %d: state saved in %s/train_state.pt; the same command "
                   "goes on from there\n",
                   sum.start_step + sum.steps_done, cfg.output_dir.c_str());
      return 128 + static_cast<int>(g_stop_signal);
    }
    const auto policy = std::filesystem::path(cfg.output_dir) / "policy.pt";
    std::printf(
        "trained %d steps (from step %d) in %s: %zu samples, %zu parameters, loss %.5f -> %.5f\n",
        sum.steps_done, sum.start_step, hms(sum.seconds).c_str(), sum.samples, sum.parameters,
        sum.first_loss, sum.last_loss);
    std::printf("wrote %s (%.1f MB)\n", policy.c_str(),
                static_cast<double>(std::filesystem::file_size(policy)) / 1e6);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "\nerror: %s\n", e.what());
    return kExitFailed;
  }
  std::fflush(stdout);
  return kExitOk;
}

}  // namespace amflow::policy

namespace amflow::policy {
int import_command(int argc, char** argv);  // commands/import_command.cpp
}

AMFLOW_PLUGIN_COMMANDS(amflow::command("train",
                                       "Train a Diffusion Policy on recorded demonstrations "
                                       "(amflow train CONFIG [--steps N]; docs/policy.md)",
                                       &amflow::policy::train_command),
                       amflow::command("import",
                                       "Import demonstrations from other tools (amflow import "
                                       "umi STORE -o OUT.h5; docs/policy.md)",
                                       &amflow::policy::import_command));
