// Message ages at their consumers (realtime mode): the histogram's
// quantiles against an exact sort, and what the engine measures in runs
// whose ages the schedule fixes, up to the scheduler's lateness.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#include "amflow/framework/age_histogram.hpp"
#include "amflow/framework/run_dir.hpp"
#include "test_support.hpp"

using namespace amflow;

namespace {

/// numpy's default percentile: linear between the neighbouring ranks.
double exact_quantile(const std::vector<std::int64_t>& sorted, double p) {
  const double r = p * static_cast<double>(sorted.size() - 1);
  const auto k = static_cast<std::size_t>(std::floor(r));
  if (k + 1 >= sorted.size()) return static_cast<double>(sorted[k]);
  return static_cast<double>(sorted[k]) +
         (r - static_cast<double>(k)) * static_cast<double>(sorted[k + 1] - sorted[k]);
}

/// Checks every quantile of `ages` (ns) against the exact one: the estimate
/// lies in the bins of the two samples it interpolates between (the
/// histogram's guarantee), and within `rel` of the exact value.
void check_quantiles(std::vector<std::int64_t> ages, double rel, const std::string& what) {
  AgeHistogram h;
  double sum = 0;
  std::uint64_t negative = 0;
  for (std::int64_t a : ages) {
    h.add(a);
    sum += static_cast<double>(a);
    negative += a < 0;
  }
  std::sort(ages.begin(), ages.end());
  ASSERT_EQ(h.count(), ages.size());
  EXPECT_EQ(h.negative(), negative);
  EXPECT_NEAR(h.mean_seconds(), sum / static_cast<double>(ages.size()) * 1e-9, 1e-12) << what;
  EXPECT_DOUBLE_EQ(h.max_seconds(), static_cast<double>(ages.back()) * 1e-9) << what;
  std::vector<std::int64_t> clamped(ages);  // negative ages enter the quantiles as 0
  for (auto& a : clamped) a = std::max<std::int64_t>(a, 0);
  for (double p : {0.0, 0.01, 0.1, 0.25, 0.5, 0.75, 0.9, 0.95, 0.99, 0.999, 1.0}) {
    const double exact = exact_quantile(clamped, p);
    const double est = h.quantile_seconds(p) * 1e9;
    const double r = p * static_cast<double>(clamped.size() - 1);
    const auto lo = clamped[static_cast<std::size_t>(std::floor(r))];
    const auto hi = clamped[static_cast<std::size_t>(std::ceil(r))];
    EXPECT_GE(est, AgeHistogram::bin_lower_ns(AgeHistogram::bin_of(lo)) * (1 - 1e-12))
        << what << " p" << p;
    EXPECT_LE(est, AgeHistogram::bin_upper_ns(AgeHistogram::bin_of(hi)) * (1 + 1e-12))
        << what << " p" << p;
    if (exact >= 1e3)
      EXPECT_NEAR(est / exact, 1.0, rel) << what << " p" << p << " exact " << exact;
    else
      EXPECT_NEAR(est, exact, 1e3) << what << " p" << p;  // below 1 us: 1 us resolution
  }
}

}  // namespace

TEST(AgeHistogram, QuantilesMatchAnExactSortOfTheSameSamples) {
  std::mt19937_64 gen(7);
  std::vector<std::int64_t> v;
  // Uniform over 0..40 ms (a 50 Hz consumer of a faster producer).
  std::uniform_int_distribution<std::int64_t> uni(0, 40'000'000);
  for (int i = 0; i < 20000; ++i) v.push_back(uni(gen));
  check_quantiles(v, 0.048, "uniform");
  // Log-normal around 2 ms with a long tail: the p99 is the tail's.
  v.clear();
  std::lognormal_distribution<double> logn(std::log(2e6), 1.0);
  for (int i = 0; i < 20000; ++i) v.push_back(static_cast<std::int64_t>(logn(gen)));
  check_quantiles(v, 0.048, "lognormal");
  // Two clusters (a queue's 0 and 15 ms messages), some negative (another
  // process's clock ahead), sub-microsecond ones, one beyond 100 s.
  v.clear();
  std::normal_distribution<double> a(5e6, 2e5), b(15e6, 2e5);
  for (int i = 0; i < 5000; ++i) v.push_back(static_cast<std::int64_t>(i % 2 ? a(gen) : b(gen)));
  for (int i = 0; i < 30; ++i) v.push_back(-1000 * i);
  for (int i = 0; i < 30; ++i) v.push_back(17 * i);
  v.push_back(250'000'000'000);
  check_quantiles(v, 0.097, "clusters");  // between clusters a rank pair spans two bins
}

TEST(AgeHistogram, FewOrEqualSamplesAreExactAtTheEdges) {
  AgeHistogram h;
  EXPECT_EQ(h.count(), 0u);
  EXPECT_TRUE(std::isnan(h.quantile_seconds(0.5)));
  EXPECT_TRUE(std::isnan(h.mean_seconds()));
  for (int i = 0; i < 100; ++i) h.add(20'000'000);  // every age 20 ms: no bin width left
  EXPECT_DOUBLE_EQ(h.quantile_seconds(0.5), 0.02);
  EXPECT_DOUBLE_EQ(h.quantile_seconds(0.99), 0.02);
  EXPECT_DOUBLE_EQ(h.mean_seconds(), 0.02);
  AgeHistogram one;
  one.add(3'000'000);
  EXPECT_DOUBLE_EQ(one.quantile_seconds(0.0), 0.003);
  EXPECT_DOUBLE_EQ(one.quantile_seconds(1.0), 0.003);
  AgeHistogram neg;
  neg.add(-5'000'000);
  EXPECT_EQ(neg.negative(), 1u);
  EXPECT_EQ(neg.quantile_seconds(0.5), 0.0);  // clamped into the quantiles as 0
  EXPECT_DOUBLE_EQ(neg.max_seconds(), -0.005);
  // The bins: 50 per decade from 1 us, contiguous.
  EXPECT_EQ(AgeHistogram::bin_of(999), 0);
  EXPECT_EQ(AgeHistogram::bin_of(1000), 1);
  EXPECT_EQ(AgeHistogram::bin_of(10'000), 51);
  EXPECT_EQ(AgeHistogram::bin_of(200'000'000'000), AgeHistogram::kBins - 1);
  for (int b = 0; b + 1 < AgeHistogram::kBins; ++b)
    EXPECT_DOUBLE_EQ(AgeHistogram::bin_upper_ns(b), AgeHistogram::bin_lower_ns(b + 1));
}

namespace {

// Each consumer's ages are fixed by the schedule, plus the executor's
// lateness (how late a tick starts; a loaded machine's scheduler adds tens
// of ms at worst: kSlack):
//   d <- src   non-feedthrough, d steps first: the previous tick's message,
//              20 ms old, each once (49 of 50 steps)
//   g <- fast  feedthrough, 1 kHz into 50 Hz: the same tick's message, ~0
//   q <- qsrc  queue of 4 at 50 Hz from 200 Hz: every message once, 0, 5,
//              10 and 15 ms old
//   a <- fast  asynchronous (worker thread): at the worker's step start
//   o          an unconnected input: not measured
const char* kAgesPipeline = R"(amflow: 2
plugins: [testkit, basic]
clock: { mode: MODE, duration: 1.0 }
nodes:
  d: { type: delay, rate: 50, inputs: { in: src.out } }
  src: { type: counter, rate: 50 }
  g: { type: gain, rate: 50, inputs: { in: fast.signal } }
  fast: { type: signal_generator, rate: 1000 }
  q: { type: queue_sink, rate: 50, inputs: { in: qsrc.out } }
  qsrc: { type: counter, rate: 200 }
  a: { type: sink, rate: 50, latency: 0.001, inputs: { in: fast.signal } }
  o: { type: optional_sink, rate: 50 }
)";

std::string ages_pipeline(const std::string& mode) {
  std::string s = kAgesPipeline;
  s.replace(s.find("MODE"), 4, mode);
  return s;
}

constexpr double kSlackMs = 150.0;

const NodeStats& node(const RunResult& r, const std::string& name) {
  for (const auto& n : r.nodes)
    if (n.name == name) return n;
  throw std::runtime_error("no node " + name);
}

}  // namespace

TEST(RealtimeExecutor, MeasuresEachInputsMessageAgeAtItsConsumersStep) {
  auto l = test::load_text(ages_pipeline("realtime"));
  const auto out = test::temp_dir("runs");
  RunDirectory dir(out, l->cfg);
  const RunResult r = l->run();
  dir.write_results(l->graph, r, l->recorder);
  ASSERT_EQ(r.status, RunStatus::kCompleted) << r.message;
  const auto& m = r.metrics;
  auto age = [&](const std::string& key) {
    const auto it = m.find("engine.age." + key);
    if (it == m.end()) throw std::runtime_error("no metric engine.age." + key);
    return it->second;
  };

  // One period old, never less (the executor sleeps until the tick's time).
  EXPECT_EQ(age("d.in.count"), static_cast<double>(node(r, "d").steps - 1));
  EXPECT_GE(age("d.in.p50_ms"), 20.0);
  EXPECT_LT(age("d.in.p50_ms"), 20.0 + kSlackMs);
  EXPECT_GE(age("d.in.max_ms"), age("d.in.p99_ms"));
  EXPECT_GE(age("d.in.p99_ms"), age("d.in.p50_ms"));
  EXPECT_LT(age("d.in.max_ms"), 20.0 + kSlackMs);

  // Fresh: the producer stepped in the same tick.
  EXPECT_EQ(age("g.in.count"), static_cast<double>(node(r, "g").steps));
  EXPECT_GT(age("g.in.p50_ms"), 0.0);
  EXPECT_LT(age("g.in.p50_ms"), 20.0 + kSlackMs);  // ~0.1 ms on an idle machine
  EXPECT_LT(age("g.in.max_ms"), kSlackMs);

  // Every queued message once: 1 at t = 0, then 4 per step.
  EXPECT_EQ(age("q.in.count"), static_cast<double>(4 * (node(r, "q").steps - 1) + 1));
  EXPECT_EQ(m.at("q.popped"), age("q.in.count"));
  EXPECT_GE(age("q.in.max_ms"), 15.0);
  EXPECT_LT(age("q.in.max_ms"), 15.0 + kSlackMs);
  EXPECT_GE(age("q.in.p50_ms"), 5.0 * 0.95);  // ranks 1/4 .. 1/2 are 5 ms old; one bin
  EXPECT_LT(age("q.in.p50_ms"), 10.0 + kSlackMs);
  EXPECT_GE(age("q.in.mean_ms"), 7.5 * 0.95);  // (0 + 5 + 10 + 15) / 4, less the first step's

  // The worker's steps.
  EXPECT_EQ(age("a.in.count"), static_cast<double>(node(r, "a").steps));
  EXPECT_GT(age("a.in.count"), 0.0);
  EXPECT_GE(age("a.in.p50_ms"), 0.0);
  EXPECT_LT(age("a.in.max_ms"), kSlackMs);

  for (const auto& [k, v] : m) {
    EXPECT_EQ(k.find("engine.age.o."), std::string::npos) << k;  // unconnected
    EXPECT_EQ(k.find(".negative"), std::string::npos) << k;      // one clock: never negative
  }

  ASSERT_EQ(r.ages.size(), 4u);
  EXPECT_EQ(r.ages[0].node, "d");
  EXPECT_EQ(r.ages[0].input, "in");
  EXPECT_EQ(r.ages[0].producer, "src.out");
  EXPECT_EQ(r.ages[3].producer, "fast.signal");
  EXPECT_EQ(r.ages[0].p50_ms, age("d.in.p50_ms"));

  std::ifstream csv(dir.path() / "ages.csv");
  ASSERT_TRUE(csv) << "no ages.csv in " << dir.path();
  std::string header, row;
  std::getline(csv, header);
  EXPECT_EQ(header, "node,input,producer,count,negative,mean_ms,p50_ms,p90_ms,p99_ms,max_ms");
  std::getline(csv, row);
  const std::string start =
      "d,in,\"src.out\"," + std::to_string(node(r, "d").steps - 1) + ",0,";
  EXPECT_EQ(row.rfind(start, 0), 0u) << row;
}

TEST(SimExecutor, MeasuresNoMessageAges) {
  auto l = test::load_text(ages_pipeline("sim"));
  const auto out = test::temp_dir("runs");
  RunDirectory dir(out, l->cfg);
  const RunResult r = l->run();
  dir.write_results(l->graph, r, l->recorder);
  ASSERT_EQ(r.status, RunStatus::kCompleted) << r.message;
  EXPECT_TRUE(r.ages.empty());
  for (const auto& [k, v] : r.metrics) EXPECT_EQ(k.rfind("engine.age.", 0), std::string::npos) << k;
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "ages.csv"));
}

TEST(Cli, RealtimeRunPrintsTheMessageAgesAndWritesAgesCsv) {
  const auto out = test::temp_dir("runs");
  const auto r = test::amflow_cli("run " + std::string(AMFLOW_SOURCE_DIR) +
                                  "/pipelines/examples/pid_mass.yaml --out " + out.string() +
                                  " --set clock.mode=realtime --set clock.duration=0.5");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("message age (ms)"), std::string::npos) << r.output;
  int csvs = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(out))
    if (e.path().filename() == "ages.csv") ++csvs;
  EXPECT_EQ(csvs, 1);
}
