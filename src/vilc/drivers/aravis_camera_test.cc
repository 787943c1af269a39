#include "vilc/drivers/aravis_camera.h"
#include <gtest/gtest.h>
TEST(X,Y){}
