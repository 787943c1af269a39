#include <malloc.h>

#include <iostream>

#include "vilc/app/cli.h"

namespace {

// glibc serves a request above its mmap threshold (dynamic, at most 32 MiB)
// with a fresh mapping and unmaps it on free, and trims the heap top above
// 2x that threshold. At 2048x1088 every image passes buffers of that size
// through SIFT (the doubled base image alone is 4096x2176 floats, 36 MB), so
// each one faulted in its pages anew: 30 % of a run's time went to page
// faults in the kernel. Serving them from the heap and keeping freed memory
// for the next image halves a 2048x1088 run (docs/results.md); the memory
// kept is what one image's pyramids need per thread.
void KeepLargeBuffers() {
  constexpr int kMiB = 1 << 20;
  mallopt(M_MMAP_THRESHOLD, 1024 * kMiB);
  mallopt(M_TRIM_THRESHOLD, 2047 * kMiB);
  mallopt(M_TOP_PAD, 64 * kMiB);
}

}  // namespace

int main(int argc, char** argv) {
  KeepLargeBuffers();
  return vilc::RunVilc(argc, argv, std::cout, std::cerr);
}
