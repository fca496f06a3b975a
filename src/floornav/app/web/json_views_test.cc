// The exploration's JSON view (ExplorationJson): every field the page reads.
#include "floornav/app/web/json_views.h"

#include <gtest/gtest.h>

#include "floornav/nav/explorer.h"

namespace floornav::app::web {
namespace {

using nlohmann::json;

nav::ExplorePicture Picture() {
  nav::ExplorePicture pic;
  nav::PictureFrontier open;
  open.cells = {{1.0004, 2.0}, {1.05, 2.0}};
  open.centroid = {1.025, 2.0};
  open.size_cells = 40;  // more than sampled
  nav::PictureFrontier given_up = open;
  given_up.fate = nav::FrontierFate::kOutOfView;
  pic.frontiers = {open, given_up};
  pic.frontiers_total = 3;
  pic.unreachable = {{4.0, 5.0}};
  pic.view = nav::ExploreView{Pose2{0.5, 2.0, 0.25}, 1.2345, 3.4, 0.3};
  pic.view_frontier = 0;
  pic.view_outline = {{1.0, 1.0}, {1.0, 3.0}, {0.6, 2.0}};
  return pic;
}

TEST(JsonViewsTest, NoExplorationIsNull) { EXPECT_TRUE(ExplorationJson(nullptr).is_null()); }

TEST(JsonViewsTest, TheExplorationCarriesFrontiersFatesAndTheView) {
  const nav::ExplorePicture pic = Picture();
  const json j = ExplorationJson(&pic);
  EXPECT_EQ(j["frontiers_total"], 3);
  ASSERT_EQ(j["frontiers"].size(), 2u);
  const json& f = j["frontiers"][0];
  EXPECT_EQ(f["fate"], "open");
  EXPECT_EQ(f["size_cells"], 40);
  ASSERT_EQ(f["cells"].size(), 2u);
  EXPECT_DOUBLE_EQ(f["cells"][0][0].get<double>(), 1.0);  // millimetres
  EXPECT_DOUBLE_EQ(f["centroid"][0].get<double>(), 1.025);
  EXPECT_EQ(j["frontiers"][1]["fate"], "out_of_view");
  ASSERT_EQ(j["unreachable"].size(), 1u);
  EXPECT_DOUBLE_EQ(j["unreachable"][0][1].get<double>(), 5.0);
  const json& v = j["view"];
  EXPECT_DOUBLE_EQ(v["pose"]["x"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(v["pose"]["yaw_rad"].get<double>(), 0.25);
  EXPECT_DOUBLE_EQ(v["gain_m2"].get<double>(), 1.235);
  EXPECT_DOUBLE_EQ(v["path_m"].get<double>(), 3.4);
  EXPECT_EQ(v["frontier"], 0);
  EXPECT_EQ(v["outline"].size(), 3u);
}

TEST(JsonViewsTest, AnEndedExplorationHasNoView) {
  nav::ExplorePicture pic = Picture();
  pic.view.reset();
  pic.view_frontier = -1;
  EXPECT_TRUE(ExplorationJson(&pic)["view"].is_null());
}

TEST(JsonViewsTest, TheSnapshotCarriesTheExploration) {
  SessionSnapshot s;
  EXPECT_TRUE(SnapshotJson(s)["exploration"].is_null());
  s.exploration = std::make_shared<const nav::ExplorePicture>(Picture());
  EXPECT_EQ(SnapshotJson(s)["exploration"]["frontiers"].size(), 2u);
}

}  // namespace
}  // namespace floornav::app::web
