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

TEST_CASE("seals: a sealed message opens under its key, any change to it, another key or channel does not", "[msgs]") {
  const msgs::CellKey key(std::vector<std::uint8_t>(32, 7)), other(std::vector<std::uint8_t>(32, 8));
  const msgs::BusAuth auth({key}), auth_other({other}), plain;
  const std::vector<std::uint8_t> enc = msgs::encode(command(5));
  const std::vector<std::uint8_t> sealed = auth.seal("VGRIP_ARM_COMMAND", enc);
  REQUIRE(sealed.size() == enc.size() + msgs::kSealBytes);
  CHECK(std::equal(enc.begin(), enc.end(), sealed.begin()));  // the LCM encoding first, as LCM's tools read it
  CHECK(msgs::has_seal(sealed.data(), static_cast<int>(sealed.size())));
  CHECK_FALSE(msgs::has_seal(enc.data(), static_cast<int>(enc.size())));
  CHECK(auth.seal("VGRIP_ARM_COMMAND", enc) == sealed);  // deterministic
  int n = 0;
  std::string why;
  const auto open = [&](const msgs::BusAuth& a, const std::string& ch, const std::vector<std::uint8_t>& b) {
    why.clear();
    return a.open(ch, b.data(), static_cast<int>(b.size()), &n, &why);
  };
  CHECK(open(auth, "VGRIP_ARM_COMMAND", sealed) == msgs::Reject::None);
  CHECK(n == static_cast<int>(enc.size()));
  // Another key, another channel (a replay onto another cell's prefix), any flipped byte.
  CHECK(open(auth_other, "VGRIP_ARM_COMMAND", sealed) == msgs::Reject::UnknownKey);
  CHECK_THAT(why, Catch::Contains(msgs::to_hex(key.id())));
  CHECK(open(auth, "CELL2_VGRIP_ARM_COMMAND", sealed) == msgs::Reject::Unauthenticated);
  for (std::size_t i = 0; i < sealed.size() - 8; i += 7) {
    std::vector<std::uint8_t> c = sealed;
    c[i] ^= 0x10;
    const msgs::Reject r = open(auth, "VGRIP_ARM_COMMAND", c);
    INFO("byte " << i);
    CHECK((r == msgs::Reject::Unauthenticated || r == msgs::Reject::UnknownKey));
  }
  // A truncated seal is no seal; unsigned is refused by a keyed node, and taken by an insecure one.
  CHECK(open(auth, "VGRIP_ARM_COMMAND", std::vector<std::uint8_t>(sealed.begin(), sealed.end() - 1)) == msgs::Reject::Unsigned);
  CHECK(open(auth, "VGRIP_ARM_COMMAND", enc) == msgs::Reject::Unsigned);
  CHECK(open(plain, "VGRIP_ARM_COMMAND", enc) == msgs::Reject::None);
  CHECK(n == static_cast<int>(enc.size()));
  // Insecure: a sealed message (a signed recording replayed --insecure) is taken as recorded, seal set aside.
  CHECK(open(plain, "VGRIP_ARM_COMMAND", sealed) == msgs::Reject::None);
  CHECK(n == static_cast<int>(enc.size()));
  CHECK(plain.seal("X", enc) == enc);
  CHECK_FALSE(plain.secure());
  CHECK(auth.secure());
}

TEST_CASE("key change: two keys accepted, the first signs, and copies of a BusAuth share their keys", "[msgs]") {
  const msgs::CellKey k1 = msgs::CellKey::random(), k2 = msgs::CellKey::random();
  CHECK(k1.id() != k2.id());
  msgs::BusAuth a({k1});
  const msgs::BusAuth copy = a;
  const std::vector<std::uint8_t> enc = msgs::encode(command(1));
  const std::vector<std::uint8_t> by1 = a.seal("C", enc), by2 = msgs::BusAuth({k2}).seal("C", enc);
  int n = 0;
  std::string why;
  CHECK(copy.open("C", by2.data(), static_cast<int>(by2.size()), &n, &why) == msgs::Reject::UnknownKey);
  a.set_keys({k2, k1});
  CHECK(copy.open("C", by2.data(), static_cast<int>(by2.size()), &n, &why) == msgs::Reject::None);
  CHECK(copy.open("C", by1.data(), static_cast<int>(by1.size()), &n, &why) == msgs::Reject::None);
  CHECK(copy.seal("C", enc) == by2);
  CHECK(copy.key_ids() == std::vector<msgs::KeyId>{k2.id(), k1.id()});
  a.set_keys({k2});
  CHECK(copy.open("C", by1.data(), static_cast<int>(by1.size()), &n, &why) == msgs::Reject::UnknownKey);
}

TEST_CASE("key file watch: F.next is accepted as well, F replaced signs, the old key lasts the overlap", "[msgs]") {
  const std::string f = scratch("watched"), next = f + ".next";
  std::filesystem::remove(next);
  msgs::CellKey::write_new_file(f);
  const msgs::CellKey k1 = msgs::CellKey::from_file(f);
  msgs::BusAuth auth;
  msgs::KeyFileWatch watch(f, auth, 10.0);
  CHECK(auth.key_ids() == std::vector<msgs::KeyId>{k1.id()});
  watch.poll(0.0);
  msgs::CellKey::write_new_file(next);
  const msgs::CellKey k2 = msgs::CellKey::from_file(next);
  watch.poll(0.5);  // looked at once a second: not yet
  CHECK(auth.key_ids().size() == 1);
  watch.poll(1.0);
  CHECK(auth.key_ids() == std::vector<msgs::KeyId>{k1.id(), k2.id()});
  std::filesystem::rename(next, f);
  watch.poll(2.0);
  CHECK(auth.key_ids() == std::vector<msgs::KeyId>{k2.id(), k1.id()});
  CHECK_THAT(watch.summary(), Catch::Contains("old " + msgs::to_hex(k1.id())));
  watch.poll(11.9);
  CHECK(auth.key_ids().size() == 2);
  watch.poll(12.9);  // the overlap ended at 12.0; the files are looked at once a second
  CHECK(auth.key_ids() == std::vector<msgs::KeyId>{k2.id()});
  // A key file that turns unreadable (mode 0644) keeps the keys as they are.
  REQUIRE(::chmod(f.c_str(), 0644) == 0);
  watch.poll(14.0);
  CHECK(auth.key_ids() == std::vector<msgs::KeyId>{k2.id()});
  std::filesystem::remove(f);
}

TEST_CASE("cell keys: short keys, key files others may read, and keygen's file", "[msgs]") {
  CHECK_THROWS_AS(msgs::CellKey(std::vector<std::uint8_t>(31, 1)), std::invalid_argument);
  CHECK(msgs::CellKey::random().bytes() != msgs::CellKey::random().bytes());
  const std::string p = scratch("key");
  const std::string secret(40, 'x');
  write_file(p, secret, 0644);
  CHECK_THROWS_WITH(msgs::CellKey::from_file(p), Catch::Contains("mode 0644"));
  REQUIRE(::chmod(p.c_str(), 0640) == 0);
  CHECK_THROWS_AS(msgs::CellKey::from_file(p), msgs::KeyFileError);
  REQUIRE(::chmod(p.c_str(), 0600) == 0);
  CHECK(msgs::CellKey::from_file(p).bytes() == std::vector<std::uint8_t>(secret.begin(), secret.end()));
  REQUIRE(::chmod(p.c_str(), 0400) == 0);
  CHECK(msgs::CellKey::from_file(p).bytes().size() == 40);
  std::filesystem::remove(p);
  write_file(p, "too short", 0600);
  CHECK_THROWS_WITH(msgs::CellKey::from_file(p), Catch::Contains("9 bytes"));
  std::filesystem::remove(p);
  CHECK_THROWS_AS(msgs::CellKey::from_file(p), msgs::KeyFileError);  // missing
  msgs::CellKey::write_new_file(p);
  struct stat st {};
  REQUIRE(::stat(p.c_str(), &st) == 0);
  CHECK((st.st_mode & 0777) == 0600);
  CHECK(st.st_size == msgs::kMinKeyBytes);
  CHECK_THROWS_AS(msgs::CellKey::write_new_file(p), msgs::KeyFileError);  // never overwritten
  CHECK(msgs::CellKey::from_file(p).bytes().size() == 32);
  std::filesystem::remove(p);
}
