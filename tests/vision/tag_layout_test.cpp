#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

#include "vgrip/vision/tag_layout.hpp"

using namespace vgrip;
namespace fs = std::filesystem;

namespace {
fs::path temp_file(const std::string& name, const std::string& text) {
  const fs::path p = fs::temp_directory_path() / ("vgrip_tag_layout_" + name + ".yaml");
  std::ofstream(p) << text;
  return p;
}
std::string message_of(const fs::path& p) {
  try {
    load_tag_layout(p.string());
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("tag layout: a box's tags written and read back give the same corners, frames and sizes", "[vision]") {
  const BoxPartModel box = BoxPartModel::with_tags(Vec3(0.10, 0.08, 0.06), 40, 0.5, TagFamily::Standard41h12);
  const fs::path p = fs::temp_directory_path() / "vgrip_tag_layout_box.yaml";
  save_tag_layout(TagLayout{TagFamily::Standard41h12, box.tags}, p.string());
  const TagLayout back = load_tag_layout(p.string());
  CHECK(back.family == TagFamily::Standard41h12);
  REQUIRE(back.tags.size() == 6);
  for (std::size_t i = 0; i < 6; ++i) {
    CHECK(back.tags[i].id == 40 + static_cast<int>(i));
    CHECK(back.tags[i].family == TagFamily::Standard41h12);
    CHECK(back.tags[i].size == Approx(box.tags[i].size).epsilon(1e-12));
    CHECK((back.tags[i].X_WT.matrix() - box.tags[i].X_WT.matrix()).norm() < 1e-12);
    for (std::size_t k = 0; k < 4; ++k) CHECK((back.tags[i].corners_W()[k] - box.tags[i].corners_W()[k]).norm() < 1e-12);
  }
  fs::remove(p);
}

TEST_CASE("tag layout: corners that are no square, ids repeated or out of the family, and missing keys are refused by name", "[vision]") {
  const std::string square = "[[0, 0, 0], [0.04, 0, 0], [0.04, 0.04, 0], [0, 0.04, 0]]";
  CHECK(message_of(temp_file("ok", "family: 36h11\ntags:\n  - id: 3\n    corners: " + square + "\n")).empty());
  CHECK_THAT(message_of(temp_file("rect", "family: 36h11\ntags:\n  - id: 3\n    corners: [[0, 0, 0], [0.05, 0, 0], [0.05, 0.04, 0], [0, 0.04, 0]]\n")),
             Catch::Contains("tag entry 1: tag 3: its sides differ"));
  CHECK_THAT(message_of(temp_file("rhombus", "family: 36h11\ntags:\n  - id: 3\n    corners: [[0, 0, 0], [0.04, 0, 0], [0.06, 0.0346, 0], [0.02, 0.0346, 0]]\n")),
             Catch::Contains("diagonals"));
  CHECK_THAT(message_of(temp_file("twice", "family: 36h11\ntags:\n  - id: 3\n    corners: " + square + "\n  - id: 3\n    corners: " + square + "\n")),
             Catch::Contains("id 3 given twice"));
  CHECK_THAT(message_of(temp_file("range", "family: 16h5\ntags:\n  - id: 30\n    corners: " + square + "\n")),
             Catch::Contains("tag16h5 has no id 30"));
  CHECK_THAT(message_of(temp_file("family", "family: 99h1\ntags:\n  - id: 3\n    corners: " + square + "\n")),
             Catch::Contains("one of 16h5"));
  CHECK_THAT(message_of(temp_file("three", "family: 36h11\ntags:\n  - id: 3\n    corners: [[0, 0, 0], [0.04, 0, 0], [0.04, 0.04, 0]]\n")),
             Catch::Contains("4 points"));
  CHECK_THAT(message_of(temp_file("keys", "family: 36h11\n")), Catch::Contains("needs `family` and `tags`"));
  CHECK_THAT(message_of(fs::temp_directory_path() / "vgrip_no_such_layout.yaml"), Catch::Contains("cannot read the file"));
}

TEST_CASE("apriltag textures: every family's tag as printed, its white border and the square its corners bound", "[vision]") {
  for (TagFamily f : {TagFamily::Tag16h5, TagFamily::Tag36h11, TagFamily::Circle21h7, TagFamily::Standard41h12, TagFamily::Standard52h13}) {
    const auto tex = apriltag_texture(f, 0, 4);
    INFO(to_string(f));
    CHECK(tex->width == tex->height);
    const int cells = tex->width / 4;
    CHECK(tag_border_fraction(f) * cells == Approx(std::round(tag_border_fraction(f) * cells)));
  }
  // The circle families' corners are no bit and no border: printed as the paper, not black.
  const auto circle = apriltag_texture(TagFamily::Circle21h7, 0, 1);
  CHECK(circle->at(0, 0) == 255);
  CHECK(circle->at(1, 1) == 0);  // the black ring around the white square
  CHECK(circle->at(2, 2) == 255);  // the white square the corners bound
  const auto classic = apriltag_texture(TagFamily::Tag36h11, 0, 1);
  CHECK(classic->at(0, 0) == 255);
  CHECK(classic->at(1, 1) == 0);
  CHECK(tag_family_size(TagFamily::Tag36h11) == 587);
  CHECK(tag_family_size(TagFamily::Standard41h12) == 2115);
  CHECK_THROWS_WITH(apriltag_texture(TagFamily::Tag16h5, 30), Catch::Contains("tag16h5 has no tag 30 (ids 0 to 29)"));
}
