#pragma once

// A session for the targets that read a file of one (status.yaml,
// deviations.csv): SCRATCH/session with a minimal session.yaml whose id is
// that of the seeds of fuzz/corpus, opened to read.

#include <string>

#include "fuzz/fuzz_input.h"
#include "vilc/session/session.h"

namespace vilc::fuzz {

inline constexpr const char* kSessionId = "bf9feac274eb7efbab34af98fea5ab31";

inline const Session& FixtureSession() {
  static const Session session = [] {
    const std::string dir = (Scratch().path() / "session").string();
    WriteScratchFile("session/session.yaml", std::string("session: {id: ") + kSessionId +
                                                 "}\ndriver: sim\nscenario: thesis\n");
    StatusOr<Session> opened = Session::Open(dir, SessionAccess::kRead);
    if (!opened.ok()) {
      Fail("the fixture session does not open", opened.status().message());
    }
    return std::move(opened).value();
  }();
  return session;
}

}  // namespace vilc::fuzz
