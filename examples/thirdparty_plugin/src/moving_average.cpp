// A third-party node: the moving average of the last `window` inputs.
#include <amflow/sdk.hpp>
#include <vector>

namespace example {

class MovingAverage final : public amflow::Node {
 public:
  // Ports and parameters are declared once; `amflow plugins` shows them and
  // the engine checks pipelines against them before anything runs.
  static void describe(amflow::NodeSpec& s) {
    s.doc("Moving average of the last `window` input values.")
        .input<amflow::msgs::Scalar>("in", "noisy value")
        .output<amflow::msgs::Scalar>("out", "average of the last `window` values");
    s.param("window", 10, "number of samples averaged").range(1, 10000);
  }

  void configure() override {
    in_ = input<amflow::msgs::Scalar>("in");
    out_ = output<amflow::msgs::Scalar>("out");
    ring_.assign(static_cast<std::size_t>(param<int>("window")),
                 0.0);  // allocate here, not in step()
  }

  void step(amflow::Time now) override {
    if (!in_.updated()) return;
    const double x = in_.latest()->value;
    sum_ += x - ring_[head_];
    ring_[head_] = x;
    head_ = (head_ + 1) % ring_.size();
    count_ = std::min(count_ + 1, ring_.size());
    auto m = out_.loan();  // pooled: no allocation in steady state
    m->stamp = now;
    m->value = sum_ / static_cast<double>(count_);
    out_.publish(std::move(m));
  }

 private:
  amflow::Input<amflow::msgs::Scalar> in_;
  amflow::Output<amflow::msgs::Scalar> out_;
  std::vector<double> ring_;
  std::size_t head_ = 0, count_ = 0;
  double sum_ = 0.0;
};

}  // namespace example

AMFLOW_PLUGIN(moving_average, "1.0.0", amflow::node_type<example::MovingAverage>("moving_average"));
