// The joint table reader (robot/joint_table.h): commanded.csv and joints.csv.
// A table that reads must write and read back bit-identical.

#include "fuzz/fuzz_input.h"
#include "vilc/robot/joint_table.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = vilc::fuzz::WriteInput("joints.csv", data, size);
  vilc::StatusOr<vilc::JointTable> table = vilc::ReadJointTable(path);
  vilc::fuzz::Note(table.status());
  if (!table.ok()) {
    return 0;
  }
  const std::string text = vilc::FormatJointTable(*table);
  vilc::StatusOr<vilc::JointTable> back = vilc::ParseJointTable(text, table->joint_count());
  if (!back.ok()) {
    vilc::fuzz::Fail("a joint table that read does not read back", back.status().message());
  }
  if (back->times != table->times || back->joints != table->joints) {
    vilc::fuzz::Fail("a joint table read back differs", text);
  }
  return 0;
}
