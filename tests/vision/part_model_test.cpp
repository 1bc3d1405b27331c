#include <catch2/catch.hpp>

#include <sstream>
#include <string>
#include <vector>

#include "vgrip/vision/part_model.hpp"

using namespace vgrip;

TEST_CASE("the part's ViSP .cao model: its 8 corners, 6 faces wound counter-clockwise seen from outside", "[vision]") {
  BoxPartModel m;
  m.size = Vec3(0.10, 0.08, 0.06);
  std::istringstream in(m.cao());
  std::string line;
  std::vector<std::string> lines;
  while (std::getline(in, line))
    if (!line.empty() && line[0] != '#') lines.push_back(line);
  REQUIRE(lines.size() >= 2 + 8 + 2 + 1 + 6 + 2);
  CHECK(lines[0] == "V1");
  CHECK(lines[1] == "8");
  std::vector<Vec3> v;
  for (int i = 0; i < 8; ++i) {
    std::istringstream p(lines[2 + i]);
    Vec3 x;
    p >> x.x() >> x.y() >> x.z();
    REQUIRE(p);
    v.push_back(x);
    CHECK((x - m.corners()[i]).norm() < 1e-9);
    CHECK(x.cwiseAbs().isApprox(0.5 * m.size, 1e-9));
  }
  CHECK(lines[10] == "0");  // no lines
  CHECK(lines[11] == "0");  // no faces from lines
  CHECK(lines[12] == "6");
  for (int f = 0; f < 6; ++f) {
    std::istringstream p(lines[13 + f]);
    int n = 0, a = 0, b = 0, c = 0, d = 0;
    p >> n >> a >> b >> c >> d;
    REQUIRE(n == 4);
    const Vec3 centre = 0.25 * (v[a] + v[b] + v[c] + v[d]);
    // Counter-clockwise seen from outside: the winding's normal points away from the box's centre.
    const Vec3 normal = (v[b] - v[a]).cross(v[c] - v[b]);
    CHECK(normal.dot(centre) > 0);
    CHECK((v[d] - v[c]).cross(v[a] - v[d]).dot(centre) > 0);
    // The four corners share the face's coordinate.
    const int axis = std::abs(centre.x()) > 1e-9 ? 0 : std::abs(centre.y()) > 1e-9 ? 1 : 2;
    for (int i : {a, b, c, d}) CHECK(std::abs(v[i][axis] - centre[axis]) < 1e-12);
  }
}
