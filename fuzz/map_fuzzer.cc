// The map file reader (LoadFeatureMap, mapping/feature_map.h): map.vmap.

#include "fuzz/fuzz_input.h"
#include "vilc/mapping/feature_map.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = vilc::fuzz::WriteInput("map.vmap", data, size);
  vilc::fuzz::Note(vilc::LoadFeatureMap(path).status());
  return 0;
}
