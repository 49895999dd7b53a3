// amflow-train CONFIG: trains a Diffusion Policy (what `amflow train` runs).
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

#include "amflow/policy/trainer.hpp"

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

int usage() {
  std::fprintf(
      stderr,
      "usage: amflow train CONFIG [--steps N] [--threads N] [--stop-at STEP] [--no-resume]\n"
      "  Trains a Diffusion Policy on an HDF5 demonstration dataset (docs/policy.md).\n"
      "  Writes OUTPUT_DIR/policy.pt (EMA weights + normaliser + config) and\n"
      "  OUTPUT_DIR/train_state.pt (to resume) every checkpoint_every steps.\n"
      "Exit status: 0 done, 1 training failed, 2 invalid input.\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string config;
  int steps = -1, threads = -1, stop_at = 0;
  bool no_resume = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> const char* { return i + 1 < argc ? argv[++i] : nullptr; };
    if (a == "-h" || a == "--help") {
      usage();
      return 0;
    } else if (a == "--steps") {
      const char* v = next();
      if (!v) return usage();
      steps = std::atoi(v);
    } else if (a == "--threads") {
      const char* v = next();
      if (!v) return usage();
      threads = std::atoi(v);
    } else if (a == "--stop-at") {
      const char* v = next();
      if (!v) return usage();
      stop_at = std::atoi(v);
    } else if (a == "--no-resume") {
      no_resume = true;
    } else if (!a.empty() && a[0] == '-') {
      std::fprintf(stderr, "error: unknown option '%s'\n", a.c_str());
      return usage();
    } else if (config.empty()) {
      config = a;
    } else {
      return usage();
    }
  }
  if (config.empty()) return usage();
  amflow::policy::TrainConfig cfg;
  try {
    cfg = amflow::policy::load_train_config(config);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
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
    const auto sum = amflow::policy::train(cfg, {}, [&](const amflow::policy::TrainProgress& p) {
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
    });
    if (tty) std::fprintf(stderr, "\n");
    const auto policy = std::filesystem::path(cfg.output_dir) / "policy.pt";
    std::printf(
        "trained %d steps (from step %d) in %s: %zu samples, %zu parameters, loss %.5f -> %.5f\n",
        sum.steps_done, sum.start_step, hms(sum.seconds).c_str(), sum.samples, sum.parameters,
        sum.first_loss, sum.last_loss);
    std::printf("wrote %s (%.1f MB)\n", policy.c_str(),
                static_cast<double>(std::filesystem::file_size(policy)) / 1e6);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "\nerror: %s\n", e.what());
    return 1;
  }
  return 0;
}
