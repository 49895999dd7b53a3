// `amflow import umi STORE -o OUT.h5`: UMI's zarr replay buffers into
// amflow's demonstration format (amflow/policy/umi_import.hpp). A command the
// plugin contributes to the CLI, like `train`.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <regex>
#include <string>

#include "amflow/policy/umi_import.hpp"

namespace amflow::policy {

int import_command(int argc, char** argv) {
  CLI::App app{
      "Imports demonstrations from another tool into amflow's HDF5 dataset format\n"
      "(docs/policy.md). Exit status: 0 done, 1 the import failed, 2 invalid input.",
      argc > 0 ? argv[0] : "amflow import"};
  app.require_subcommand(1);
  auto* umi = app.add_subcommand(
      "umi", "A UMI replay buffer (zarr directory or .zarr.zip): JPEG-XL images, EE poses as "
             "rotation vectors, gripper widths, meta/episode_ends");
  std::string store, out, size = "96x96";
  UmiImportOptions o;
  umi->add_option("STORE", store, "The zarr store: a directory or its zip")->required();
  umi->add_option("-o,--out", out, "The HDF5 dataset to write (must not exist)")->required();
  umi->add_option("--every", o.every, "Keep every N-th sample (60 Hz / 6 = the policy's 10 Hz)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  umi->add_option("--rate", o.source_rate_hz, "The store's sample rate, Hz")
      ->capture_default_str()
      ->check(CLI::Range(0.001, 1e5));
  umi->add_option("--size", size, "Image size written, HEIGHTxWIDTH (the policy's input)")
      ->capture_default_str();
  umi->add_option("--camera", o.camera, "The camera's array under data/")->capture_default_str();
  umi->add_option("--max-episodes", o.max_episodes, "Import only the first N episodes (0: all)")
      ->check(CLI::NonNegativeNumber);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  std::smatch m;
  if (!std::regex_match(size, m, std::regex("([0-9]{1,4})x([0-9]{1,4})")) ||
      std::stoi(m[1]) < 1 || std::stoi(m[2]) < 1) {
    std::fprintf(stderr, "error: --size: expected HEIGHTxWIDTH (e.g. 96x96), not '%s'\n",
                 size.c_str());
    return 2;
  }
  o.height = std::stoi(m[1]);
  o.width = std::stoi(m[2]);
  try {
    const auto t0 = std::chrono::steady_clock::now();
    const std::size_t n = import_umi(store, out, o);
    const double s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("imported %zu episodes from %s into %s (%.4g Hz, %dx%d images) in %.1f s\n", n,
                store.c_str(), out.c_str(), o.source_rate_hz / o.every, o.height, o.width, s);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}

}  // namespace amflow::policy
