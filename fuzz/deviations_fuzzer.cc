// The deviations reader (Session::ReadDeviations, session/session.h): the
// input is iter_0001/deviations.csv of a session opened to read, read for
// as many waypoints as it has lines that are neither blank nor comments
// (so that the rows themselves are parsed, not only counted).

#include <algorithm>

#include "fuzz/session_fixture.h"

namespace {

int DataLineCount(std::string_view text) {
  int count = 0;
  size_t start = 0;
  while (start < text.size()) {
    const size_t end = std::min(text.find('\n', start), text.size());
    const std::string_view line = text.substr(start, end - start);
    if (!line.empty() && line != "\r" && line.front() != '#') {
      ++count;
    }
    start = end + 1;
  }
  return count;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const vilc::Session& session = vilc::fuzz::FixtureSession();
  vilc::fuzz::WriteInput("session/iter_0001/deviations.csv", data, size);
  vilc::fuzz::Note(
      session.ReadDeviations(1, DataLineCount(vilc::fuzz::AsText(data, size))).status());
  return 0;
}
