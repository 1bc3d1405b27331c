// The RSI recording format: what is written reads back byte for byte, whatever the bytes; a damaged file is
// refused with the line that is wrong.
#include <catch2/catch.hpp>

#include <cstdio>
#include <fstream>
#include <string>
#include <unistd.h>

#include "vgrip/rsi/rsi_record.hpp"

using namespace vgrip::rsi;

namespace {
std::string temp_path(const char* name) { return "/tmp/vgrip_rsi_record_" + std::to_string(::getpid()) + "_" + name; }
}  // namespace

TEST_CASE("recording: datagrams, answers, commands and link losses read back as written, any bytes", "[rsi]") {
  const std::string path = temp_path("roundtrip.rsirec");
  const std::string dgram = "<Rob TYPE=\"KUKA\">\n  <IPOC>7</IPOC>\r\n</Rob>";  // newlines inside: kept
  const std::string odd("\x00\xff\n\nA 1 2 x", 12);                           // bytes that look like a record
  const std::string cmd("\x4b\x06\x00\x0a\xff", 5);
  {
    RsiRecorder r(path, 4);
    r.datagram(10, dgram);
    r.answer(11, "<Sen/>");
    r.command(12, cmd);
    r.datagram(13, odd);
    r.link_lost(200000);
    r.answer(200001, "");
    CHECK(r.good());
  }
  const std::vector<RsiRecordEntry> e = read_rsi_recording(path);
  REQUIRE(e.size() == 6);
  CHECK(e[0].kind == 'D');
  CHECK(e[0].t_us == 10);
  CHECK(e[0].bytes == dgram);
  CHECK(e[1].kind == 'A');
  CHECK(e[1].bytes == "<Sen/>");
  CHECK(e[2].kind == 'C');
  CHECK(e[2].bytes == cmd);
  CHECK(e[3].bytes == odd);
  CHECK(e[4].kind == 'L');
  CHECK(e[4].t_us == 200000);
  CHECK(e[5].bytes.empty());
  std::remove(path.c_str());
}

TEST_CASE("recording: a damaged file is refused with its line", "[rsi]") {
  const std::string path = temp_path("damaged.rsirec");
  const auto refuses = [&](const std::string& text, const std::string& why) {
    std::ofstream(path, std::ios::binary) << text;
    CHECK_THROWS_WITH(read_rsi_recording(path), Catch::Contains(why));
  };
  refuses("# vgrip rsi recording 1 cycle_ms 4\nD 1 9 <Rob>\n", ":2: the bytes do not end where the length says");
  refuses("D 1 3 abc\nX 2\n", ":2: not an event");
  refuses("D -1 3 abc\n", ":1: not a number");
  refuses("C 1 2 zz00\n", ":1: not hex");
  refuses("L 5 extra\n", ":1: the line does not end");
  CHECK_THROWS_WITH(read_rsi_recording(path + ".absent"), Catch::Contains("cannot read"));
  std::remove(path.c_str());
}
