// The run status reader (Session::ReadStatus, session/session.h): the input
// is iter_0001/status.yaml of a session opened to read.

#include "fuzz/session_fixture.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const vilc::Session& session = vilc::fuzz::FixtureSession();
  vilc::fuzz::WriteInput("session/iter_0001/status.yaml", data, size);
  vilc::fuzz::Note(session.ReadStatus(1).status());
  return 0;
}
