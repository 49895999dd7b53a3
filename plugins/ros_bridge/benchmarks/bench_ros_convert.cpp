// The ROS bridge's cost per message, in process: amflow's message (its
// plain mirror, types.hpp) converted to the ROS message and serialised to
// the bytes roscpp sends or rosbag writes, and back (deserialised, then
// converted), for an IMU sample, a 20k-point cloud with per-point times and
// a 96x96 RGB image. The live topic's socket and roscore are not in it
// (they are the transport's, not the bridge's). Run on one core:
//   taskset -c 0 build/bin/bench_ros_convert
#include <benchmark/benchmark.h>
#include <ros/serialization.h>

#include <cstdint>
#include <random>
#include <vector>

#include "amflow/ros_bridge/convert.hpp"

using namespace amflow::ros_bridge;
namespace ser = ros::serialization;

namespace {

template <typename M>
std::vector<std::uint8_t> serialise(const M& m) {
  std::vector<std::uint8_t> buf(ser::serializationLength(m));
  ser::OStream s(buf.data(), static_cast<std::uint32_t>(buf.size()));
  ser::serialize(s, m);
  return buf;
}

template <typename M>
void deserialise(std::vector<std::uint8_t>& buf, M* m) {
  ser::IStream s(buf.data(), static_cast<std::uint32_t>(buf.size()));
  ser::deserialize(s, *m);
}

ImuData imu() { return ImuData{1'000'000'000, {0.01, -0.02, 0.03}, {0.1, 0.2, 9.81}}; }

CloudData cloud(int n) {
  CloudData c;
  c.stamp_ns = 1'000'000'000;
  c.duration = 0.1;
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-40.0f, 40.0f);
  c.points.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    CloudPoint& p = c.points[static_cast<std::size_t>(i)];
    p.x = u(rng);
    p.y = u(rng);
    p.z = u(rng) * 0.05f;
    p.intensity = static_cast<float>(i % 255);
    p.time_offset = 0.1f * static_cast<float>(i) / static_cast<float>(n);
    p.line = static_cast<std::uint8_t>(i % 32);
  }
  return c;
}

ImageData image(int side) {
  ImageData d;
  d.stamp_ns = 1'000'000'000;
  d.width = d.height = side;
  d.channels = 3;
  d.data.resize(static_cast<std::size_t>(3 * side * side));
  for (std::size_t i = 0; i < d.data.size(); ++i) d.data[i] = static_cast<std::uint8_t>(i * 7);
  return d;
}

// amflow -> ROS -> bytes. With `reuse`, one ROS message and one byte buffer
// serve every iteration, as a publisher that keeps its buffers does; without,
// each message is allocated anew (on this VM the page faults of a fresh
// 480 KB buffer cost far more than converting it).
template <typename Plain, typename Ros>
void outbound(benchmark::State& state, const Plain& in) {
  const bool reuse = state.range(0) != 0;
  const ResolvedOptions o = resolve_options({});
  std::string why;
  std::size_t bytes = 0;
  Ros kept;
  std::vector<std::uint8_t> buf;
  for (auto _ : state) {
    Ros fresh;
    Ros& m = reuse ? kept : fresh;
    if (!to_ros(in, o, &m, &why)) state.SkipWithError(why.c_str());
    if (reuse) {
      buf.resize(ser::serializationLength(m));
      ser::OStream s(buf.data(), static_cast<std::uint32_t>(buf.size()));
      ser::serialize(s, m);
    } else {
      buf = serialise(m);
    }
    bytes = buf.size();
    benchmark::DoNotOptimize(buf.data());
    if (!reuse) std::vector<std::uint8_t>().swap(buf);
  }
  state.counters["bytes"] = static_cast<double>(bytes);
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes));
}

// bytes -> ROS -> amflow; `reuse` as above.
template <typename Plain, typename Ros>
void inbound(benchmark::State& state, const Plain& in) {
  const bool reuse = state.range(0) != 0;
  const ResolvedOptions o = resolve_options({});
  std::string why;
  Ros m;
  if (!to_ros(in, o, &m, &why)) state.SkipWithError(why.c_str());
  std::vector<std::uint8_t> buf = serialise(m);
  Ros kept_ros;
  Plain kept_back;
  for (auto _ : state) {
    Ros fresh_ros;
    Plain fresh_back;
    Ros& r = reuse ? kept_ros : fresh_ros;
    Plain& back = reuse ? kept_back : fresh_back;
    deserialise(buf, &r);
    if (!from_ros(r, o, &back, &why)) state.SkipWithError(why.c_str());
    benchmark::DoNotOptimize(&back);
  }
  state.counters["bytes"] = static_cast<double>(buf.size());
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * buf.size()));
}

void BM_ImuOut(benchmark::State& s) { outbound<ImuData, sensor_msgs::Imu>(s, imu()); }
void BM_ImuIn(benchmark::State& s) { inbound<ImuData, sensor_msgs::Imu>(s, imu()); }
void BM_Cloud20kOut(benchmark::State& s) {
  outbound<CloudData, sensor_msgs::PointCloud2>(s, cloud(20000));
}
void BM_Cloud20kIn(benchmark::State& s) {
  inbound<CloudData, sensor_msgs::PointCloud2>(s, cloud(20000));
}
void BM_Image96Out(benchmark::State& s) { outbound<ImageData, sensor_msgs::Image>(s, image(96)); }
void BM_Image96In(benchmark::State& s) { inbound<ImageData, sensor_msgs::Image>(s, image(96)); }

// Arg: 1 = buffers reused (a node's steady state), 0 = allocated per message.
BENCHMARK(BM_ImuOut)->ArgName("reuse")->Arg(1)->Arg(0);
BENCHMARK(BM_ImuIn)->ArgName("reuse")->Arg(1)->Arg(0);
BENCHMARK(BM_Cloud20kOut)->ArgName("reuse")->Arg(1)->Arg(0)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Cloud20kIn)->ArgName("reuse")->Arg(1)->Arg(0)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Image96Out)->ArgName("reuse")->Arg(1)->Arg(0)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Image96In)->ArgName("reuse")->Arg(1)->Arg(0)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
