// The bridge's cost per message through a live ROS topic, both directions:
// a message goes out through a Publisher (convert, serialise, TCPROS), an
// echo process (forked before roscpp starts) reads it with a Subscriber
// (deserialise, convert) and sends it back the same way, and this process
// reads the echo. One iteration is that round trip: two passes through each
// direction of the bridge plus two loopback TCP hops and the subscribers'
// callback-thread wake-ups. Counters: the publisher's call alone
// (`publish_us`, convert + serialise + hand to the socket).
//
//   build/bin/bench_ros_live [--benchmark_min_time=2]
//
// Uses the master at ROS_MASTER_URI when one answers, else starts a private
// roscore (scripts/roscore.sh, port 11412) and stops it at the end.
#include <benchmark/benchmark.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include "amflow/ros_bridge/live.hpp"

using namespace amflow::ros_bridge;

namespace {

TopicOptions topic(const std::string& t) {
  TopicOptions o;
  o.topic = t;
  o.queue_size = 100;
  return o;
}

CloudData cloud(std::size_t n) {
  CloudData c;
  c.stamp_ns = 1000000000;
  c.duration = 0.1;
  c.points.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    c.points[i] = {0.001f * i, 1.0f, -0.5f, 10.0f, static_cast<float>(i) * 5e-6f,
                   static_cast<std::uint8_t>(i % 4)};
  return c;
}

ImageData image() {
  ImageData m{1000000000, 96, 96, 3, std::vector<std::uint8_t>(96 * 96 * 3)};
  for (std::size_t i = 0; i < m.data.size(); ++i) m.data[i] = static_cast<std::uint8_t>(i * 7);
  return m;
}

// The echo process: each topic's messages back on <topic>_back.
template <class T>
struct Echo {
  Subscriber<T> in;
  Publisher<T> out;
  T buf;
  Echo(WireKind k, const std::string& t) : in(k, topic(t), {}), out(k, topic(t + "_back"), {}) {
    in.start(0);
  }
  void pump(double wait_s) {
    std::string why;
    if (in.wait(&buf, wait_s)) out.publish(buf, &why);
    while (in.poll(&buf)) out.publish(buf, &why);
  }
};

[[noreturn]] void echo_main() {
  MasterOptions m;
  m.node_name = "bench_echo";
  m.timeout_s = 20;
  connect(m);
  Echo<ImuData> imu(WireKind::kImu, "/bench/imu");
  Echo<CloudData> cl(WireKind::kCloud, "/bench/cloud");
  Echo<ImageData> img(WireKind::kImage, "/bench/image");
  // One thread per topic, each asleep until its message comes.
  std::thread a([&] {
    while (getppid() != 1) imu.pump(0.1);
  });
  std::thread b([&] {
    while (getppid() != 1) cl.pump(0.1);
  });
  while (getppid() != 1) img.pump(0.1);
  a.join();
  b.join();
  std::_Exit(0);
}

template <class T>
void round_trip(benchmark::State& state, WireKind kind, const std::string& t, T msg) {
  Publisher<T> out(kind, topic(t), {});
  Subscriber<T> back(kind, topic(t + "_back"), {});
  back.start(0);
  T got;
  std::string why;
  // Connections up both ways: publish until the first echo comes back.
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (!back.poll(&got)) {
    if (std::chrono::steady_clock::now() > give_up) {
      state.SkipWithError("no echo within 30 s (is the echo process connected?)");
      return;
    }
    out.publish(msg, &why);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  while (back.poll(&got)) {
  }
  double publish_s = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    if (!out.publish(msg, &why)) {
      state.SkipWithError(why.c_str());
      return;
    }
    publish_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!back.wait(&got, 10.0)) {
      state.SkipWithError("an echo did not come back within 10 s");
      return;
    }
    benchmark::DoNotOptimize(got);
  }
  state.counters["publish_us"] =
      benchmark::Counter(publish_s * 1e6 / static_cast<double>(state.iterations()));
}

void BM_LiveRoundTripImu(benchmark::State& s) {
  round_trip(s, WireKind::kImu, "/bench/imu", ImuData{1000000000, {0.1, 0.2, 0.3}, {0, 0, 9.81}});
}
void BM_LiveRoundTripCloud20k(benchmark::State& s) {
  round_trip(s, WireKind::kCloud, "/bench/cloud", cloud(20000));
}
void BM_LiveRoundTripImage96(benchmark::State& s) {
  round_trip(s, WireKind::kImage, "/bench/image", image());
}
BENCHMARK(BM_LiveRoundTripImu)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_LiveRoundTripCloud20k)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_LiveRoundTripImage96)->Unit(benchmark::kMicrosecond)->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  std::string core_dir;
  if (std::system("timeout 5 rostopic list > /dev/null 2>&1") != 0) {
    core_dir = "/tmp/amflow_bench_roscore_" + std::to_string(getpid());
    setenv("ROS_MASTER_URI", "http://127.0.0.1:11412", 1);
    const std::string start =
        std::string(AMFLOW_SOURCE_DIR) + "/scripts/roscore.sh start " + core_dir + " 11412";
    if (std::system(start.c_str()) != 0) return 1;
  }
  // The echo before roscpp starts here: its threads do not survive a fork.
  const pid_t echo = fork();
  if (echo == 0) echo_main();
  MasterOptions m;
  m.node_name = "bench_ros_live";
  connect(m);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  kill(echo, SIGKILL);
  waitpid(echo, nullptr, 0);
  if (!core_dir.empty())
    std::system((std::string(AMFLOW_SOURCE_DIR) + "/scripts/roscore.sh stop " + core_dir).c_str());
  std::_Exit(0);  // roscpp's threads are still up: skip its static destructors
}
