// Table-driven pipeline cases: every tests/pipelines/valid-*.yaml must load,
// resolve, configure and run; every invalid-*.yaml must be rejected with a
// diagnostic at the location and with the text its header announces:
//   # expect-error: FILE:LINE:COL REGEX     (or: --set ... REGEX)
//   # set: key.path=value                   (optional overrides)
//   # variant: name                         (optional)
#include <fstream>
#include <regex>

#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace amflow;

namespace {

std::vector<std::string> fixtures(const std::string& prefix) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(AMFLOW_TEST_PIPELINE_DIR)) {
    const auto f = e.path().filename().string();
    if (f.rfind(prefix, 0) == 0 && e.path().extension() == ".yaml") out.push_back(f);
  }
  std::sort(out.begin(), out.end());
  return out;
}

struct Header {
  std::vector<std::string> sets;
  std::string variant;
  std::string expect_loc, expect_regex;
};

Header read_header(const fs::path& p) {
  Header h;
  std::ifstream in(p);
  std::string line;
  while (std::getline(in, line) && line.rfind("#", 0) == 0) {
    auto value = [&](const std::string& tag) -> std::optional<std::string> {
      if (line.rfind(tag, 0) != 0) return std::nullopt;
      return line.substr(tag.size());
    };
    if (auto v = value("# set: ")) h.sets.push_back(*v);
    if (auto v = value("# variant: ")) h.variant = *v;
    if (auto v = value("# expect-error: ")) {
      // The location is the first token, or "--set <arg>" for overrides.
      std::string rest = *v;
      std::size_t split;
      if (rest.rfind("--set ", 0) == 0)
        split = rest.find(' ', 6);
      else
        split = rest.find(' ');
      h.expect_loc = rest.substr(0, split);
      h.expect_regex = rest.substr(split + 1);
    }
  }
  return h;
}

std::string name_of(const ::testing::TestParamInfo<std::string>& info) {
  std::string n = info.param.substr(0, info.param.size() - 5);
  for (char& c : n)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return n;
}

class ValidPipeline : public ::testing::TestWithParam<std::string> {};
class InvalidPipeline : public ::testing::TestWithParam<std::string> {};

}  // namespace

TEST_P(ValidPipeline, LoadsResolvesAndRuns) {
  const fs::path file = fs::path(AMFLOW_TEST_PIPELINE_DIR) / GetParam();
  const Header h = read_header(file);
  LoadOptions o;
  o.sets = h.sets;
  o.variant = h.variant;
  std::unique_ptr<test::Loaded> l;
  ASSERT_NO_THROW(l = test::load_file(file, o))
      << test::config_error_of([&] { test::load_file(file, o); });
  const RunResult r = l->run();
  EXPECT_EQ(r.status, RunStatus::kCompleted) << r.message;
  EXPECT_EQ(r.sim_time, Time::from_seconds(l->cfg.clock.duration));
  // Every variant must also load and run.
  for (const auto& v : l->cfg.variants) {
    LoadOptions ov = o;
    ov.variant = v.name;
    auto lv = test::load_file(file, ov);
    EXPECT_EQ(lv->run().status, RunStatus::kCompleted) << v.name;
  }
}

TEST_P(InvalidPipeline, IsRejectedWithLocatedMessage) {
  const fs::path file = fs::path(AMFLOW_TEST_PIPELINE_DIR) / GetParam();
  const Header h = read_header(file);
  ASSERT_FALSE(h.expect_loc.empty()) << GetParam() << " has no '# expect-error:' header";
  LoadOptions o;
  o.sets = h.sets;
  o.variant = h.variant;
  bool threw = false;
  try {
    auto l = test::load_file(file, o);
    Engine engine(l->graph, {});  // construction and configure() errors count too
  } catch (const ConfigurationError& e) {
    threw = true;
    const std::regex re(h.expect_regex);
    bool matched = false;
    for (const auto& d : e.diagnostics()) {
      const std::string loc = d.loc.str();
      const bool loc_ok =
          loc.size() >= h.expect_loc.size() &&
          loc.compare(loc.size() - h.expect_loc.size(), h.expect_loc.size(), h.expect_loc) == 0;
      if (loc_ok && std::regex_search(d.str(), re)) matched = true;
    }
    EXPECT_TRUE(matched) << "expected at " << h.expect_loc << ": /" << h.expect_regex
                         << "/\n got:\n"
                         << e.what();
  }
  EXPECT_TRUE(threw) << GetParam() << " was accepted";
}

INSTANTIATE_TEST_SUITE_P(Fixtures, ValidPipeline, ::testing::ValuesIn(fixtures("valid-")), name_of);
INSTANTIATE_TEST_SUITE_P(Fixtures, InvalidPipeline, ::testing::ValuesIn(fixtures("invalid-")),
                         name_of);

TEST(PipelineFixtures, TableIsNotEmpty) {
  EXPECT_GE(fixtures("valid-").size(), 5u);
  EXPECT_GE(fixtures("invalid-").size(), 30u);
}
