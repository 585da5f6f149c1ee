#include <gtest/gtest.h>

#include "core/model/model.hpp"

namespace icocal {
namespace {

TEST(Calibration, ParamsRoundTripInDocumentedOrder) {
  Calibration c;
  c.S << 1.1, 0.01, -0.02,  //
      0.01, 0.95, 0.03,     //
      -0.02, 0.03, 1.05;
  c.O << 0.1, -0.2, 0.05;
  const Params p = c.toParams();
  EXPECT_DOUBLE_EQ(p(0), 1.1);    // Sxx
  EXPECT_DOUBLE_EQ(p(1), 0.01);   // Sxy
  EXPECT_DOUBLE_EQ(p(2), -0.02);  // Sxz
  EXPECT_DOUBLE_EQ(p(3), 0.95);   // Syy
  EXPECT_DOUBLE_EQ(p(4), 0.03);   // Syz
  EXPECT_DOUBLE_EQ(p(5), 1.05);   // Szz
  EXPECT_DOUBLE_EQ(p(8), 0.05);   // Oz
  const Calibration back = Calibration::fromParams(p);
  EXPECT_EQ(back.S, c.S);
  EXPECT_EQ(back.O, c.O);
}

TEST(Calibration, AppliesScaleToOffsetReading) {
  Calibration c;
  c.S = Mat3::Identity() * 2.0;
  c.O = Vec3(0.5, 0, -0.5);
  EXPECT_TRUE(c.apply(Vec3(0, 1, 1)).isApprox(Vec3(1, 2, 1)));
}

}  // namespace
}  // namespace icocal
