// The session reader (Session::Open, session/session.h): the input is
// session.yaml, the session opened to read. A session that opens must have
// a configuration that writes and reads back to the same YAML.

#include "fuzz/fuzz_input.h"
#include "vilc/session/session.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  vilc::fuzz::WriteInput("opened/session.yaml", data, size);
  const std::string dir = (vilc::fuzz::Scratch().path() / "opened").string();
  vilc::StatusOr<vilc::Session> session = vilc::Session::Open(dir, vilc::SessionAccess::kRead);
  vilc::fuzz::Note(session.status());
  if (!session.ok()) {
    return 0;
  }
  const std::string text = vilc::FormatExperimentConfig(session->config());
  vilc::StatusOr<vilc::ExperimentConfig> back = vilc::ParseExperimentConfig(text, "written", dir);
  if (!back.ok()) {
    vilc::fuzz::Fail("a session's configuration does not read back", back.status().message());
  }
  if (vilc::FormatExperimentConfig(*back) != text) {
    vilc::fuzz::Fail("a session's configuration read back differs", text);
  }
  return 0;
}
