// LIO cost on one core with real simulator scans (outdoor field, Mid-360-like
// ~18k returns per scan at 10 Hz, the vehicle hovering open loop, wind off):
// per-scan processing (undistortion, downsampling, IEKF iterations, map
// update) as mean / p99 / max counters, one IMU propagation step, and the
// map's size after the sequence.
//
//   taskset -c 0 build/bin/bench_lio --benchmark_repetitions=3
//   --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>

#include "amflow/lio/lio_filter.hpp"
#include "amflow/math/rotation.hpp"
#include "amflow/sim/simulator.hpp"

using namespace amflow;

namespace {

struct Event {
  bool scan = false;
  lio::ImuSample imu;
  double stamp = 0, duration = 0;
  std::vector<Eigen::Vector3f> pts;
  std::vector<float> off;
};

// 20 s of simulated sensor data, generated once.
const std::vector<Event>& sequence() {
  static const std::vector<Event> seq = [] {
    sim::SimConfig c;
    c.seed = 1;
    c.scene.world = "outdoor_field";
    c.scene.randomize = false;
    c.sensors.enable_camera = false;
    c.wind = sim::WindParams{};  // enabled = false: still air
    sim::Simulator s(c);
    msgs::WholeBodyCommand cmd;
    cmd.q_ref = s.layout().q_arm;
    cmd.gripper_width = 0.02;
    s.set_command(cmd);
    std::vector<Event> out;
    for (int k = 0; k < 20000; ++k) {
      const auto& o = s.step();
      if (o.lidar_new) {
        Event e;
        e.scan = true;
        const auto& pc = s.lidar_scan();
        e.stamp = pc.stamp.seconds();
        e.duration = pc.duration;
        for (const auto& p : pc.points) {
          e.pts.emplace_back(p.x, p.y, p.z);
          e.off.push_back(p.time_offset);
        }
        out.push_back(std::move(e));
      }
      if (o.imu_new) {
        Event e;
        e.imu = {o.imu.stamp.seconds(), o.imu.angular_velocity, o.imu.linear_acceleration};
        out.push_back(std::move(e));
      }
    }
    return out;
  }();
  return seq;
}

lio::LioOptions options() {
  lio::LioOptions o;
  o.initial_position = {0.1, 0.0, 1.45};
  o.R_IL = math::euler_zyx_to_rotation({M_PI, 0, 0});
  o.t_IL = {0, 0, -0.12};
  return o;
}

void BM_LioScanProcessing(benchmark::State& state) {
  const auto& seq = sequence();
  std::vector<double> ms;
  std::size_t voxels = 0, bytes = 0, points = 0;
  double matched = 0, iters = 0, scans = 0;
  for (auto _ : state) {
    lio::LioFilter f(options());
    for (const Event& e : seq) {
      const auto t0 = std::chrono::steady_clock::now();
      if (e.scan)
        f.add_scan(e.stamp, e.duration, e.pts, e.off);
      else
        f.add_imu(e.imu);
      if (f.take_scan_done()) {
        ms.push_back(
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                .count());
        matched += f.health().last.matched;
        iters += f.health().last.iterations;
        scans += 1;
      }
    }
    voxels = f.map().voxels();
    bytes = f.map().bytes();
    points = f.map().points();
  }
  std::sort(ms.begin(), ms.end());
  double sum = 0;
  for (double v : ms) sum += v;
  state.counters["scan_mean_ms"] = ms.empty() ? 0 : sum / static_cast<double>(ms.size());
  state.counters["scan_p50_ms"] = ms.empty() ? 0 : ms[ms.size() / 2];
  state.counters["scan_p99_ms"] =
      ms.empty() ? 0 : ms[std::min(ms.size() - 1, ms.size() * 99 / 100)];
  state.counters["scan_max_ms"] = ms.empty() ? 0 : ms.back();
  state.counters["matched"] = matched / std::max(scans, 1.0);
  state.counters["iterations"] = iters / std::max(scans, 1.0);
  state.counters["map_voxels"] = static_cast<double>(voxels);
  state.counters["map_points"] = static_cast<double>(points);
  state.counters["map_MB"] = static_cast<double>(bytes) / 1e6;
}
BENCHMARK(BM_LioScanProcessing)->Unit(benchmark::kMillisecond)->Iterations(1);

void BM_ImuPropagation(benchmark::State& state) {
  lio::State x;
  lio::Covariance P = lio::Covariance::Identity() * 1e-4;
  const Eigen::Vector3d w(0.01, -0.02, 0.3), a(0.1, 0.2, 9.8);
  const lio::ImuNoise n;
  for (auto _ : state) {
    lio::propagate(x, P, w, a, 0.005, n);
    benchmark::DoNotOptimize(P.data());
  }
}
BENCHMARK(BM_ImuPropagation);

// The map over a long flight: 3000 synthetic scans of 2000 points along a
// 3 km straight line; memory is fixed by the capacity, eviction keeps it.
void BM_MapLongFlight(benchmark::State& state) {
  lio::VoxelMapOptions o;
  o.capacity = 100000;
  std::vector<Eigen::Vector3f> scan(2000);
  std::size_t voxels = 0, bytes = 0, evictions = 0;
  for (auto _ : state) {
    lio::VoxelMap map(o);
    for (int s = 0; s < 3000; ++s) {
      for (int i = 0; i < 2000; ++i)  // ground and two walls around x = s m
        scan[static_cast<std::size_t>(i)] = {
            static_cast<float>(s) + 0.01f * (i % 100), 0.2f * static_cast<float>(i / 100) - 2.0f,
            (i % 3 == 0) ? 0.0f : 0.5f * static_cast<float>(i % 5)};
      map.add(scan);
    }
    voxels = map.voxels();
    bytes = map.bytes();
    evictions = map.evictions();
  }
  state.counters["voxels"] = static_cast<double>(voxels);
  state.counters["evictions"] = static_cast<double>(evictions);
  state.counters["MB"] = static_cast<double>(bytes) / 1e6;
}
BENCHMARK(BM_MapLongFlight)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
