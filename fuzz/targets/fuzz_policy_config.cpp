// The checkpoint's config text (PolicyConfig::from_text, stored in every
// checkpoint) and the training config (load_train_config, YAML). The input's
// first byte picks which; the rest is the text.
#include <cstdint>
#include <stdexcept>
#include <string>

#include "amflow/policy/policy_model.hpp"
#include "amflow/policy/trainer.hpp"
#include "fuzz_util.hpp"

using namespace amflow::policy;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const auto text = amflow::fuzz::as_text(data + 1, size - 1);
  try {
    if (data[0] & 1) {
      const auto p = amflow::fuzz::write_file("train.yaml", text);
      const TrainConfig c = load_train_config(p.string());
      std::string why;
      (void)c.model.is_valid(&why);
    } else {
      const PolicyConfig c = PolicyConfig::from_text(std::string(text));
      std::string why;
      if (c.is_valid(&why)) {
        // A valid config survives its own text form.
        const PolicyConfig back = PolicyConfig::from_text(c.to_text());
        if (back.to_text() != c.to_text()) __builtin_trap();
      }
    }
  } catch (const std::runtime_error&) {
    // the documented way to fail
  }
  return 0;
}
