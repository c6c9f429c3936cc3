// The report's warnings about a sweep that cannot be measured as filmed: the window along the
// joint left short of surface, and damage whose 3D surface is a reconstruction fault.
#include <gtest/gtest.h>

#include "pipeline/inspect.h"
#include "pipeline/joint_window.h"

namespace jointdq::pipeline {
namespace {

quantify::QuantifyResult Measured(double damage_mm2, double covered_mm) {
  quantify::QuantifyResult r;
  r.damage_area_mm2 = damage_mm2;
  r.jdi_percent = quantify::JdiPercent(damage_mm2, 500, 25);
  r.window_covered_mm = covered_mm;
  return r;
}

quantify::DamageRegion Region(double area_mm2, double planimetric_mm2) {
  quantify::DamageRegion r;
  r.area_mm2 = area_mm2;
  r.planimetric_area_mm2 = planimetric_mm2;
  return r;
}

TEST(ReportWarnings, AWindowShortOfSurfaceSaysWhatWasCoveredAndWhatToFilm) {
  const JointWindow window{100, 600, "markers"};
  // 375 mm2 is 1 % over 500 mm, 1.67 % over the 300 mm covered.
  const auto w = WindowCoverageWarning(window, Measured(375, 300), 25);
  ASSERT_TRUE(w);
  EXPECT_NE(w->find("covers only 300 mm of the 500 mm measured (x 100 to 600 mm)"),
            std::string::npos)
      << *w;
  EXPECT_NE(w->find("it would be 1.67 %"), std::string::npos) << *w;
  EXPECT_NE(w->find("Film the whole stretch again"), std::string::npos) << *w;
  // Nothing reconstructed in the window at all.
  const auto none = WindowCoverageWarning(window, Measured(0, 0), 25);
  ASSERT_TRUE(none);
  EXPECT_NE(none->find("nothing of it was reconstructed"), std::string::npos) << *none;
}

TEST(ReportWarnings, ACoveredWindowOrTheWholeMeshGetsNoCoverageWarning) {
  EXPECT_FALSE(WindowCoverageWarning({100, 600, "markers"}, Measured(375, 460), 25));
  EXPECT_FALSE(WindowCoverageWarning(JointWindow{}, Measured(375, 0), 25));
}

TEST(ReportWarnings, DamageMeasuringManyTimesItsPlanAreaIsAReconstructionFault) {
  quantify::QuantifyResult r = Measured(1000, 500);
  r.regions = {Region(600, 100), Region(300, 200), Region(100, 20)};  // 6 x, 1.5 x, 5 x
  const auto w = SurfaceFaultWarning(r, 500, 25);
  ASSERT_TRUE(w);
  EXPECT_NE(w->find("2 damaged regions measure more than 4 times their area seen from above "
                    "(up to 6.0 times"),
            std::string::npos)
      << *w;
  EXPECT_NE(w->find("700 of the 1000 mm2 that the JDI of 2.67 % counts lie in them (120 mm2"),
            std::string::npos)
      << *w;
  EXPECT_NE(w->find("Look at them in the 3D view"), std::string::npos) << *w;
}

TEST(ReportWarnings, AFaultStandingVerticalIsNamedSo) {
  quantify::QuantifyResult r = Measured(500, 500);
  r.regions = {Region(500, 0)};  // no area seen from above at all
  const auto w = SurfaceFaultWarning(r, 500, 25);
  ASSERT_TRUE(w);
  EXPECT_NE(w->find("(some standing vertical)"), std::string::npos) << *w;
  EXPECT_EQ(w->find("inf"), std::string::npos) << *w;
}

TEST(ReportWarnings, SpallsAndSmallFaultsGetNoSurfaceWarning) {
  quantify::QuantifyResult spalls = Measured(1000, 500);
  spalls.regions = {Region(700, 240), Region(300, 150)};  // 2.9 x and 2 x: spalls
  EXPECT_FALSE(SurfaceFaultWarning(spalls, 500, 25));
  // A fault under 0.1 JDI points (37.5 mm2 over 500 mm at Dmax 25 mm)...
  quantify::QuantifyResult tiny = Measured(60, 500);
  tiny.regions = {Region(30, 3), Region(30, 20)};
  EXPECT_FALSE(SurfaceFaultWarning(tiny, 500, 25));
  // ... or under a tenth of a heavily damaged joint's area does not move its verdict.
  quantify::QuantifyResult heavy = Measured(10000, 500);
  heavy.regions = {Region(9000, 6000), Region(900, 50)};
  EXPECT_FALSE(SurfaceFaultWarning(heavy, 500, 25));
}

}  // namespace
}  // namespace jointdq::pipeline
