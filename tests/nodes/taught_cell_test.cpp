#include <catch2/catch.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "vgrip/geometry/rotation.hpp"
#include "vgrip/nodes/taught_cell.hpp"

using namespace vgrip;
using namespace vgrip::nodes;

namespace {
TaughtCell sample() {
  TaughtCell c;
  c.q_look << 0.1, -1.2, 1.5, 0.0, 1.1, -0.3;
  c.X_RF_look = make_transform(rotation_from_euler_zyx({0.3, 0.1, M_PI}), Vec3(1.1, -0.5, 1.08));
  c.X_FC1 = make_transform(rotation_from_euler_zyx({M_PI / 2, 0, 0}), Vec3(0, -0.11, 0.12));
  c.X_FG = make_transform(Mat3::Identity(), Vec3(0, 0, 0.2));
  c.X_RGb = c.X_RF_look * c.X_FG * make_transform(Mat3::Identity(), Vec3(0, 0, 0.05));
  c.X_RGa = c.X_RGb * make_transform(Mat3::Identity(), Vec3(0.11, 0, 0.35));
  c.X_C1W = make_transform(rotation_from_euler_zyx({0.2, 0, M_PI}), Vec3(0.01, 0.02, 0.48));
  c.point_ids = {16, 17, 18};
  c.p_C1 = {Vec3(-0.02, -0.02, 0.45), Vec3(0.02, -0.02, 0.45), Vec3(0.02, 0.02, 0.45)};
  c.symmetry = 2;
  return c;
}

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("vgrip_taught_cell_" + name)).string();
}

std::string write(const std::string& name, const std::string& text) {
  const std::string p = temp_path(name);
  std::ofstream(p) << text;
  return p;
}
}  // namespace

TEST_CASE("taught cell: written and read back exactly, and its loop-equation view is consistent", "[nodes]") {
  const TaughtCell c = sample();
  save_taught_cell(c, temp_path("test.yaml"));
  const TaughtCell r = load_taught_cell(temp_path("test.yaml"));
  CHECK((r.q_look - c.q_look).norm() < 1e-15);
  CHECK(r.X_RGa.isApprox(c.X_RGa, 1e-15));
  CHECK(r.X_C1W.isApprox(c.X_C1W, 1e-15));
  REQUIRE(r.p_C1.size() == 3);
  CHECK(r.point_ids == c.point_ids);
  CHECK((r.p_C1[2] - c.p_C1[2]).norm() < 1e-15);
  CHECK(r.symmetry == 2);
  // X_C1G X_GGb X_GbGa takes camera 1 at Look to Ga, as the robot poses say.
  const TaughtGrip g = r.grip();
  const Transform X_RC1 = r.X_RF_look * r.X_FC1;
  CHECK((X_RC1 * g.X_C1G * g.X_GGb * g.X_GbGa).isApprox(r.X_RGa, 1e-12));
}

TEST_CASE("taught cell: a malformed file is refused with the key named", "[nodes]") {
  save_taught_cell(sample(), temp_path("good.yaml"));
  std::ifstream in(temp_path("good.yaml"));
  const std::string good((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    const auto at = s.find(from);
    REQUIRE(at != std::string::npos);
    return s.replace(at, from.size(), to);
  };
  CHECK_THROWS_WITH(load_taught_cell(write("tc1.yaml", replaced("version: 1", "version: 2"))), Catch::Contains("version"));
  CHECK_THROWS_WITH(load_taught_cell(write("tc2.yaml", replaced("q_look: [", "q_look: [nan, "))), Catch::Contains("q_look"));
  CHECK_THROWS_WITH(load_taught_cell(write("tc3.yaml", replaced("symmetry: 2", "symmetry: 0"))), Catch::Contains("symmetry"));
  CHECK_THROWS_WITH(load_taught_cell(write("tc4.yaml", replaced("X_FG: [1", "X_FG: [2"))), Catch::Contains("X_FG"));
  CHECK_THROWS_WITH(load_taught_cell("no-such-taught-cell.yaml"), Catch::Contains("no-such-taught-cell.yaml"));
}
