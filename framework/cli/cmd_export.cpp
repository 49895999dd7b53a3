// `amflow export tum RUN`: a run folder's pose series as TUM trajectories.
#include <cstdio>

#include "amflow/framework/tum_export.hpp"
#include "cli.hpp"

namespace fs = std::filesystem;

namespace amflow::cli {

Command add_export(CLI::App& app) {
  struct Args {
    fs::path run;
    std::string out;
    std::vector<std::string> series;
    double from = 0.0;
    std::string stamps = "node";
  };
  auto a = std::make_shared<Args>();
  auto* exp =
      app.add_subcommand("export", "Write a run folder's recordings in other tools' formats");
  exp->require_subcommand(1);
  auto* tum = exp->add_subcommand(
      "tum", "Pose and base-state series as TUM trajectories (t x y z qx qy qz qw), for evo");
  tum->add_option("run", a->run, "Run folder (with run.db)")
      ->required()
      ->check(CLI::ExistingDirectory);
  tum->add_option("--series", a->series,
                  "Recorded topic to write (repeatable; default: every pose series)");
  tum->add_option("--from", a->from, "Leave out samples before this run time, s")
      ->check(CLI::NonNegativeNumber);
  tum->add_option("--dir", a->out, "Output folder (default: RUN/tum)");
  tum->add_option("--stamps", a->stamps,
                  "Time of t: node (the run's, from 0), bag (the stamps of the bag that the "
                  "run's bag_player replayed, exact to the ns) or bag:<node>")
      ->capture_default_str();
  return {
      tum, [a] {
        const fs::path out = a->out.empty() ? a->run / "tum" : fs::path(a->out);
        try {
          for (const TumFile& f : export_tum(a->run, out, a->series, a->from, a->stamps))
            std::printf(
                "wrote %s: %zu poses of %s%s%s\n", f.file.c_str(), f.rows, f.topic.c_str(),
                f.skipped ? (" (" + std::to_string(f.skipped) + " left out)").c_str() : "",
                f.bag_node.empty() ? "" : (", t: the stamps of " + f.bag_node + "'s bag").c_str());
        } catch (const std::runtime_error& e) {
          std::fprintf(stderr, "error: %s\n", e.what());
          return kExitInvalid;
        }
        return kExitOk;
      }};
}

}  // namespace amflow::cli
