// Simulator cost on one core: real-time factor of the outdoor world with
// physics + IMU + mocap (target >= 20x) and with LiDAR + camera too (target
// >= 5x), and the cost of one LiDAR scan and one camera frame.
//
//   build/bin/bench_sim --benchmark_format=json
//
// The "rtf" counter is simulated seconds per wall-clock second.
#include <benchmark/benchmark.h>

#include <chrono>

#include "amflow/sim/simulator.hpp"

using namespace amflow;
using namespace amflow::sim;

namespace {

SimConfig outdoor(bool lidar, bool camera) {
  SimConfig c;
  c.seed = 1;
  c.scene.world = "outdoor_field";
  c.sensors.enable_lidar = lidar;
  c.sensors.enable_camera = camera;
  return c;
}

// One iteration: one simulated second (1000 steps).
void run_rtf(benchmark::State& state, bool lidar, bool camera) {
  Simulator sim(outdoor(lidar, camera));
  msgs::WholeBodyCommand cmd;
  cmd.q_ref = sim.layout().q_arm;
  cmd.gripper_width = 0.02;
  sim.set_command(cmd);
  double sim_s = 0, wall_s = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    sim.run_for(1.0);
    wall_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    sim_s += 1.0;
    benchmark::DoNotOptimize(sim.outputs().imu.angular_velocity);
  }
  state.counters["rtf"] = sim_s / wall_s;
}

void BM_OutdoorPhysicsImuMocap(benchmark::State& s) { run_rtf(s, false, false); }
void BM_OutdoorAllSensors(benchmark::State& s) { run_rtf(s, true, true); }

void BM_LidarScan(benchmark::State& state) {
  Simulator sim(outdoor(true, false));
  sim.run_for(0.01);
  msgs::PointCloud pc;
  for (auto _ : state) {
    sim.lidar()->scan_now(sim.data(), sim.time(), pc);
    benchmark::DoNotOptimize(pc.points.data());
  }
  state.counters["points"] = static_cast<double>(pc.points.size());
  state.counters["rays_per_s"] =
      benchmark::Counter(static_cast<double>(sim.lidar()->params().points_per_scan),
                         benchmark::Counter::kIsIterationInvariantRate);
}

void BM_CameraFrame(benchmark::State& state) {
  Simulator sim(outdoor(false, true));
  sim.run_for(0.01);
  msgs::Image img;
  for (auto _ : state) {
    sim.camera()->render(sim.data(), sim.time(), img);
    benchmark::DoNotOptimize(img.data.data());
  }
}

// Baseline for ratios on this shared machine: one simulated second of a
// single free box (MuJoCo's own floor of cost per step).
void BM_BaselineFreeBox(benchmark::State& state) {
  ModelPtr m = compile_mjcf(
      "<mujoco><option timestep=\"0.001\"/><worldbody><body pos=\"0 0 1\"><freejoint/>"
      "<geom type=\"box\" size=\"0.1 0.1 0.1\"/></body></worldbody></mujoco>",
      "baseline");
  DataPtr d(mj_makeData(m.get()));
  m->opt.gravity[2] = 0;
  for (auto _ : state) {
    for (int i = 0; i < 1000; ++i) mj_step(m.get(), d.get());
    benchmark::DoNotOptimize(d->qpos[0]);
  }
  state.counters["rtf"] = benchmark::Counter(1.0, benchmark::Counter::kIsIterationInvariantRate);
}

}  // namespace

BENCHMARK(BM_BaselineFreeBox)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OutdoorPhysicsImuMocap)->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(BM_OutdoorAllSensors)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_LidarScan)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CameraFrame)->Unit(benchmark::kMicrosecond);
BENCHMARK_MAIN();
