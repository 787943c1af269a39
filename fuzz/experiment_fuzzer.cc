// The experiment configuration reader (session/experiment_config.h). A
// configuration that reads must write as YAML that reads back to the same
// YAML (FormatExperimentConfig is the form session.yaml stores).

#include "fuzz/fuzz_input.h"
#include "vilc/session/experiment_config.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = vilc::fuzz::WriteInput("experiment.yaml", data, size);
  vilc::StatusOr<vilc::ExperimentConfig> config = vilc::LoadExperimentConfig(path);
  vilc::fuzz::Note(config.status());
  if (!config.ok()) {
    return 0;
  }
  const std::string text = vilc::FormatExperimentConfig(*config);
  vilc::StatusOr<vilc::ExperimentConfig> back =
      vilc::ParseExperimentConfig(text, "written", vilc::fuzz::Scratch().path().string());
  if (!back.ok()) {
    vilc::fuzz::Fail("a configuration that read does not read back", back.status().message());
  }
  if (vilc::FormatExperimentConfig(*back) != text) {
    vilc::fuzz::Fail("a configuration read back differs", text);
  }
  return 0;
}
