#pragma once

// The reference side of the odometry taken from the global feature map
// (thesis 3.2.1-3.2.2): the SIFT features of one reference image, each with
// the depth the map triangulated for it in that camera, or none. This is what
// the visual odometry of every later run compares its image with.

#include "vilc/mapping/feature_map.h"
#include "vilc/odometry/image_pipeline.h"
#include "vilc/util/status.h"

namespace vilc {

// Features and reference-camera points of map image `index` (points are
// z * Unproject(pixel), NaN where the map has no depth). Fails for an index
// out of range or an image the map could not use.
StatusOr<ReferenceView> ReferenceViewFromMap(const FeatureMap& map, int index);

}  // namespace vilc
