// The map file reader (LoadFeatureMap, mapping/feature_map.h): map.vmap.
// The input is the file's payload, everything after its header (the camera,
// the method, the images, the tracks); the target puts the header of this
// build's format before it: the magic and the version, and from format 2 on
// the payload's size and CRC-32. So mutations reach the payload's checks
// instead of stopping at the checksum, and the seeds of fuzz/corpus/map are
// the same for every format version with this payload.

#include <zlib.h>

#include <cstring>

#include "fuzz/fuzz_input.h"
#include "vilc/mapping/feature_map.h"

namespace {

constexpr char kMagic[8] = {'V', 'I', 'L', 'C', 'M', 'A', 'P', '\0'};

template <typename T>
void Append(std::string* out, const T& value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  out->append(bytes, sizeof(T));
}

std::string MapFile(std::string_view payload) {
  std::string file(kMagic, sizeof(kMagic));
  Append(&file, vilc::kFeatureMapVersion);
  if constexpr (vilc::kFeatureMapVersion >= 2) {
    Append(&file, static_cast<uint64_t>(payload.size()));
    const uLong crc = crc32_z(crc32_z(0L, Z_NULL, 0),
                              reinterpret_cast<const Bytef*>(payload.data()), payload.size());
    Append(&file, static_cast<uint32_t>(crc));
  }
  file.append(payload);
  return file;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path =
      vilc::fuzz::WriteScratchFile("map.vmap", MapFile(vilc::fuzz::AsText(data, size)));
  vilc::fuzz::Note(vilc::LoadFeatureMap(path).status());
  return 0;
}
