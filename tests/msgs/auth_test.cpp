#include <catch2/catch.hpp>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "vgrip/msgs/auth.hpp"
#include "vgrip/msgs/convert.hpp"

using namespace vgrip;

namespace {
arm_command_t command(std::int64_t seq) {
  ArmCommand c;
  c.mode = ArmMode::Lin;
  c.X_RG = Transform::Identity();
  c.X_RG.translation() = Vec3(1.0, 0.2, 0.8);
  return msgs::to_lcm(c, 123456, seq);
}

std::string scratch(const std::string& name) {
  const auto p = std::filesystem::temp_directory_path() / ("vgrip-auth-test-" + std::to_string(::getpid()) + "-" + name);
  std::filesystem::remove(p);
  return p.string();
}

void write_file(const std::string& path, const std::string& content, mode_t mode) {
  std::ofstream(path, std::ios::binary) << content;
  REQUIRE(::chmod(path.c_str(), mode) == 0);
}
}  // namespace

TEST_CASE("HMAC-SHA256 tags: a signed command verifies, any change to it or another key does not", "[msgs]") {
  const msgs::CommandKey key(std::vector<std::uint8_t>(32, 7)), other(std::vector<std::uint8_t>(32, 8));
  arm_command_t m = command(5);
  msgs::sign(m, key);
  CHECK(m.auth_size == msgs::kAuthTagBytes);
  CHECK(msgs::verify(m, key));
  CHECK_FALSE(msgs::verify(m, other));
  // The tag is over the encoded message with the tag zeroed: signing again gives the same tag.
  arm_command_t again = m;
  msgs::sign(again, key);
  CHECK(again.auth == m.auth);
  // Every field counts: seq, utime, a target coordinate, the gripper, one bit of the tag.
  arm_command_t c = m;
  c.seq += 1;
  CHECK_FALSE(msgs::verify(c, key));
  c = m;
  c.utime += 1;
  CHECK_FALSE(msgs::verify(c, key));
  c = m;
  c.X_RG[3] += 1e-9;
  CHECK_FALSE(msgs::verify(c, key));
  c = m;
  c.gripper = arm_command_t::GRIPPER_CLOSE;
  CHECK_FALSE(msgs::verify(c, key));
  c = m;
  c.auth[31] ^= 1;
  CHECK_FALSE(msgs::verify(c, key));
  // Unsigned, or a tag of the wrong length.
  c = command(5);
  CHECK_FALSE(msgs::verify(c, key));
  c = m;
  c.auth.resize(16);
  c.auth_size = 16;
  CHECK_FALSE(msgs::verify(c, key));
  // The tag survives the wire.
  arm_command_t d;
  const std::vector<std::uint8_t> wire = msgs::encode(m);
  REQUIRE(msgs::decode(wire.data(), static_cast<int>(wire.size()), d, msgs::WireLimits{}) == msgs::Reject::None);
  CHECK(msgs::verify(d, key));
}

TEST_CASE("command keys: short keys, key files others may read, and keygen's file", "[msgs]") {
  CHECK_THROWS_AS(msgs::CommandKey(std::vector<std::uint8_t>(31, 1)), std::invalid_argument);
  CHECK(msgs::CommandKey::random().bytes() != msgs::CommandKey::random().bytes());
  const std::string p = scratch("key");
  const std::string secret(40, 'x');
  write_file(p, secret, 0644);
  CHECK_THROWS_WITH(msgs::CommandKey::from_file(p), Catch::Contains("mode 0644"));
  REQUIRE(::chmod(p.c_str(), 0640) == 0);
  CHECK_THROWS_AS(msgs::CommandKey::from_file(p), msgs::KeyFileError);
  REQUIRE(::chmod(p.c_str(), 0600) == 0);
  CHECK(msgs::CommandKey::from_file(p).bytes() == std::vector<std::uint8_t>(secret.begin(), secret.end()));
  REQUIRE(::chmod(p.c_str(), 0400) == 0);
  CHECK(msgs::CommandKey::from_file(p).bytes().size() == 40);
  std::filesystem::remove(p);
  write_file(p, "too short", 0600);
  CHECK_THROWS_WITH(msgs::CommandKey::from_file(p), Catch::Contains("9 bytes"));
  std::filesystem::remove(p);
  CHECK_THROWS_AS(msgs::CommandKey::from_file(p), msgs::KeyFileError);  // missing
  msgs::CommandKey::write_new_file(p);
  struct stat st {};
  REQUIRE(::stat(p.c_str(), &st) == 0);
  CHECK((st.st_mode & 0777) == 0600);
  CHECK(st.st_size == msgs::kMinKeyBytes);
  CHECK_THROWS_AS(msgs::CommandKey::write_new_file(p), msgs::KeyFileError);  // never overwritten
  CHECK(msgs::CommandKey::from_file(p).bytes().size() == 32);
  std::filesystem::remove(p);
}
