// The RSI datagram scanner against the shapes a KR C4 sends (KUKA's RSI 3.x examples: the ETHERNET object
// with RIst, RSol, AIPos, ASPos, Delay, digital I/O and IPOC) and everything a network can do to them.
#include <catch2/catch.hpp>

#include <string>

#include "vgrip/rsi/rsi_xml.hpp"

using namespace vgrip::rsi;

namespace {

const std::string kRob =
    "<Rob TYPE=\"KUKA\">"
    "<RIst X=\"1100.5000\" Y=\"-440.0000\" Z=\"1080.0000\" A=\"-180.0000\" B=\"0.0000\" C=\"180.0000\"/>"
    "<RSol X=\"1100.4000\" Y=\"-440.1000\" Z=\"1080.2000\" A=\"-179.9000\" B=\"0.1000\" C=\"179.9000\"/>"
    "<AIPos A1=\"21.8014\" A2=\"-74.2000\" A3=\"95.1000\" A4=\"0.0000\" A5=\"69.1000\" A6=\"-21.8014\"/>"
    "<ASPos A1=\"21.8000\" A2=\"-74.2100\" A3=\"95.1100\" A4=\"0.0010\" A5=\"69.1000\" A6=\"-21.8000\"/>"
    "<Delay D=\"3\"/>"
    "<Digout o1=\"0\" o2=\"1\" o3=\"0\"/>"
    "<IPOC>4208236</IPOC>"
    "</Rob>";

ParseError robot(const std::string& s, RobotDatagram* out = nullptr) {
  RobotDatagram d;
  const ParseError e = parse_robot(s, d);
  if (out) *out = d;
  return e;
}

std::string replace(std::string s, const std::string& what, const std::string& with) {
  const std::size_t at = s.find(what);
  REQUIRE(at != std::string::npos);
  return s.replace(at, what.size(), with);
}

}  // namespace

TEST_CASE("datagram: a controller datagram: every element, in any order, with whitespace and a declaration", "[rsi]") {
  RobotDatagram d;
  REQUIRE(robot(kRob, &d) == ParseError::None);
  CHECK(d.ipoc == 4208236u);
  CHECK(d.has_r_ist);
  CHECK(d.has_r_sol);
  CHECK(d.has_as_pos);
  CHECK(d.has_delay);
  CHECK(d.delay == 3);
  CHECK(d.r_ist[0] == 1100.5);
  CHECK(d.r_ist[1] == -440.0);
  CHECK(d.r_ist[5] == 180.0);
  CHECK(d.r_sol[4] == 0.1);
  CHECK(d.ai_pos[0] == 21.8014);
  CHECK(d.ai_pos[1] == -74.2);
  CHECK(d.ai_pos[5] == -21.8014);
  CHECK(d.as_pos[3] == 0.001);

  // Attributes in another order, single quotes, elements reordered, whitespace and newlines everywhere, an
  // XML declaration and a comment: the same values.
  const std::string shuffled =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<Rob TYPE='KUKA' >\n  <IPOC> 4208236 </IPOC>\n"
      "  <!-- technology values follow -->\n"
      "  <AIPos A6 = \"-21.8014\"  A5=\"69.1\" A4='0' A3=\"95.1\"\tA2=\"-74.2\" A1=\"21.8014\" />\n"
      "  <RIst C=\"180\" B=\"0\" A=\"-180\" Z=\"1080\" Y=\"-440\" X=\"1100.5\"/>\r\n"
      "</Rob >\n";
  RobotDatagram e;
  REQUIRE(robot(shuffled, &e) == ParseError::None);
  CHECK(e.ipoc == d.ipoc);
  CHECK(e.ai_pos == d.ai_pos);
  CHECK(e.r_ist == d.r_ist);
  CHECK_FALSE(e.has_r_sol);
  CHECK_FALSE(e.has_delay);

  // Numbers in exponent form and with a sign.
  REQUIRE(robot(replace(kRob, "A1=\"21.8014\"", "A1=\"2.18014E+01\""), &e) == ParseError::None);
  CHECK(e.ai_pos[0] == Approx(21.8014).epsilon(1e-15));
  REQUIRE(robot(replace(kRob, "A4=\"0.0000\"", "A4=\"+1e-3\""), &e) == ParseError::None);
  CHECK(e.ai_pos[3] == Approx(0.001).epsilon(1e-15));
  // Unknown elements, nested ones included, are skipped.
  REQUIRE(robot(replace(kRob, "<Delay D=\"3\"/>", "<Delay D=\"3\"/><Tech C11=\"0\"><T21>1</T21><T22 x=\"2\"/></Tech>"), &e) ==
          ParseError::None);
}

TEST_CASE("datagram: a datagram that is split, doubled, truncated or not of this shape is refused with its reason", "[rsi]") {
  CHECK(robot("") == ParseError::Empty);
  CHECK(robot(" \n\t ") == ParseError::Empty);
  CHECK(robot(std::string(kMaxDatagram + 1, ' ')) == ParseError::TooLong);
  // Split over two datagrams: either half alone.
  CHECK(robot(kRob.substr(0, kRob.size() / 2)) == ParseError::Malformed);
  CHECK(robot(kRob.substr(kRob.size() / 2)) == ParseError::Malformed);
  for (std::size_t n = 0; n < kRob.size(); ++n) {  // every truncation
    INFO(n << " bytes");
    CHECK(robot(kRob.substr(0, n)) != ParseError::None);
  }
  // Two in one.
  CHECK(robot(kRob + kRob) == ParseError::Trailing);
  CHECK(robot(kRob + "x") == ParseError::Trailing);
  CHECK(robot(kRob + "\r\n") == ParseError::None);
  // The answer where a datagram was expected, and the reverse.
  SensorAnswer a;
  CHECK(robot("<Sen Type=\"ImFree\"><AK A1=\"0\" A2=\"0\" A3=\"0\" A4=\"0\" A5=\"0\" A6=\"0\"/><IPOC>1</IPOC></Sen>") ==
        ParseError::WrongRoot);
  CHECK(parse_answer(kRob, a) == ParseError::WrongRoot);
  CHECK(robot("<html><body/></html>") == ParseError::Malformed);
  CHECK(robot("Rob TYPE=\"KUKA\"") == ParseError::Malformed);
  // Required content.
  CHECK(robot(replace(kRob, "<IPOC>4208236</IPOC>", "")) == ParseError::MissingIpoc);
  CHECK(robot("<Rob TYPE=\"KUKA\"/>") == ParseError::MissingIpoc);
  CHECK(robot(replace(kRob, "<IPOC>4208236</IPOC>", "<IPOC></IPOC>")) == ParseError::BadNumber);
  CHECK(robot(replace(kRob, "<IPOC>4208236</IPOC>", "<IPOC>-5</IPOC>")) == ParseError::BadNumber);
  CHECK(robot(replace(kRob, "<IPOC>4208236</IPOC>", "<IPOC>99999999999999999999999</IPOC>")) == ParseError::BadNumber);
  CHECK(robot(replace(kRob, "<AIPos", "<XIPos")) == ParseError::MissingAxes);
  CHECK(robot(replace(kRob, " A6=\"-21.8014\"/>", "/>")) == ParseError::MissingAxes);
  CHECK(robot(replace(kRob, "Z=\"1080.0000\" ", "")) == ParseError::MissingAxes);
  CHECK(robot(replace(kRob, "<Delay D=\"3\"/>", "<Delay/>")) == ParseError::MissingAxes);
  // Numbers.
  CHECK(robot(replace(kRob, "A2=\"-74.2000\"", "A2=\"nan\"")) == ParseError::BadNumber);
  CHECK(robot(replace(kRob, "A2=\"-74.2000\"", "A2=\"inf\"")) == ParseError::BadNumber);
  CHECK(robot(replace(kRob, "A2=\"-74.2000\"", "A2=\"1e400\"")) == ParseError::BadNumber);
  CHECK(robot(replace(kRob, "A2=\"-74.2000\"", "A2=\"-74,2\"")) == ParseError::BadNumber);
  CHECK(robot(replace(kRob, "A2=\"-74.2000\"", "A2=\"\"")) == ParseError::BadNumber);
  CHECK(robot(replace(kRob, "A2=\"-74.2000\"", "A2=\"0x10\"")) == ParseError::BadNumber);
  CHECK(robot(replace(kRob, "<Delay D=\"3\"/>", "<Delay D=\"-1\"/>")) == ParseError::BadNumber);
  // Repeats.
  CHECK(robot(replace(kRob, "<IPOC>4208236</IPOC>", "<IPOC>1</IPOC><IPOC>2</IPOC>")) == ParseError::Repeated);
  CHECK(robot(replace(kRob, "A1=\"21.8014\"", "A1=\"21.8014\" A1=\"0\"")) == ParseError::Repeated);
  CHECK(robot(replace(kRob, "<Delay D=\"3\"/>", "<AIPos A1=\"0\" A2=\"0\" A3=\"0\" A4=\"0\" A5=\"0\" A6=\"0\"/>")) ==
        ParseError::Repeated);
  // Broken structure: unquoted or unterminated values, mismatched end tags, stray text beside elements.
  CHECK(robot(replace(kRob, "A1=\"21.8014\"", "A1=21.8014")) == ParseError::Malformed);
  CHECK(robot(replace(kRob, "A1=\"21.8014\"", "A1=\"21.8014")) == ParseError::Malformed);
  CHECK(robot(replace(kRob, "A1=\"21.8014\" A2", "A1=\"21.8014\"A2")) == ParseError::Malformed);
  CHECK(robot(replace(kRob, "</IPOC>", "</IPOX>")) == ParseError::Malformed);
  CHECK(robot(replace(kRob, "</Rob>", "</Sen>")) == ParseError::Malformed);
  CHECK(robot(replace(kRob, "<Delay", "stray<Delay")) == ParseError::Malformed);
  std::string deep = "<Rob><IPOC>1</IPOC>";
  for (int i = 0; i < 20; ++i) deep += "<a>";
  for (int i = 0; i < 20; ++i) deep += "</a>";
  CHECK(robot(deep + "</Rob>") == ParseError::TooDeep);
  // Bytes that are not ASCII: in a name, malformed; in a value, not a number; in skipped text, harmless.
  CHECK(robot(replace(kRob, "<Digout", "<Dig\xc3\xb6ut")) == ParseError::Malformed);
  CHECK(robot(replace(kRob, "A3=\"95.1000\"", "A3=\"95\xe2\x80\xaf" "1\"")) == ParseError::BadNumber);
  CHECK(robot(replace(kRob, "<Digout o1=\"0\" o2=\"1\" o3=\"0\"/>", "<Text>\xff\xfe caf\xc3\xa9</Text>")) == ParseError::None);
  CHECK(robot(std::string("\0\0\0", 3)) == ParseError::Malformed);
}

TEST_CASE("datagram: answers and datagrams written without allocating read back to the same values", "[rsi]") {
  SensorAnswer a;
  a.ipoc = 18446744073709551615ull;  // the largest IPOC
  a.ak = {0.1234, -0.0001, 12.5, -180.0, 0.0, 359.9999};
  char buf[512];
  const std::size_t n = write_answer(a, buf, sizeof buf);
  REQUIRE(n > 0);
  const std::string s(buf, n);
  CHECK(s ==
        "<Sen Type=\"ImFree\"><AK A1=\"0.1234\" A2=\"-0.0001\" A3=\"12.5000\" A4=\"-180.0000\" A5=\"0.0000\" "
        "A6=\"359.9999\"/><IPOC>18446744073709551615</IPOC></Sen>");
  SensorAnswer b;
  REQUIRE(parse_answer(s, b) == ParseError::None);
  CHECK(b.ipoc == a.ipoc);
  CHECK(b.ak == a.ak);
  // A buffer too small for it, and a value that is not finite: nothing written.
  CHECK(write_answer(a, buf, n - 1) == 0);
  a.ak[2] = std::nan("");
  CHECK(write_answer(a, buf, sizeof buf) == 0);

  RobotDatagram d;
  REQUIRE(robot(kRob, &d) == ParseError::None);
  const std::size_t m = write_robot(d, buf, sizeof buf);
  REQUIRE(m > 0);
  RobotDatagram e;
  REQUIRE(parse_robot(std::string_view(buf, m), e) == ParseError::None);
  CHECK(e.ipoc == d.ipoc);
  CHECK(e.ai_pos == d.ai_pos);
  CHECK(e.as_pos == d.as_pos);
  CHECK(e.r_ist == d.r_ist);
  CHECK(e.r_sol == d.r_sol);
  CHECK(e.delay == d.delay);
  // An answer lacking its correction or its IPOC.
  CHECK(parse_answer("<Sen Type=\"ImFree\"><IPOC>1</IPOC></Sen>", b) == ParseError::MissingAxes);
  CHECK(parse_answer("<Sen Type=\"ImFree\"><AK A1=\"0\" A2=\"0\" A3=\"0\" A4=\"0\" A5=\"0\" A6=\"0\"/></Sen>", b) ==
        ParseError::MissingIpoc);
}

TEST_CASE("datagram: the gripper's inputs and output ride along: written, read back, refused when malformed", "[rsi]") {
  RobotDatagram d;
  REQUIRE(robot(kRob, &d) == ParseError::None);
  CHECK_FALSE(d.has_gripper);
  const std::string with = replace(kRob, "<Delay D=\"3\"/>", "<Delay D=\"3\"/><Gripper Opening=\"81.5000\" Holding=\"1\" Closed=\"1\"/>");
  REQUIRE(robot(with, &d) == ParseError::None);
  CHECK(d.has_gripper);
  CHECK(d.gripper.closed);
  CHECK(d.gripper.holding);
  CHECK(d.gripper.opening_mm == 81.5);
  char buf[1024];
  const std::size_t m = write_robot(d, buf, sizeof buf);
  REQUIRE(m > 0);
  RobotDatagram e;
  REQUIRE(parse_robot(std::string_view(buf, m), e) == ParseError::None);
  CHECK(e.has_gripper);
  CHECK(e.gripper.closed);
  CHECK(e.gripper.holding);
  CHECK(e.gripper.opening_mm == 81.5);
  CHECK(robot(replace(with, "Closed=\"1\"", "Closed=\"2\"")) == ParseError::BadNumber);
  CHECK(robot(replace(with, "Opening=\"81.5000\"", "Opening=\"-1\"")) == ParseError::BadNumber);
  CHECK(robot(replace(with, " Holding=\"1\"", "")) == ParseError::MissingAxes);
  CHECK(robot(replace(with, "Closed=\"1\"", "Closed=\"1\" Closed=\"0\"")) == ParseError::Repeated);
  CHECK(robot(replace(with, "<Delay D=\"3\"/>", "<Delay D=\"3\"/><Gripper Opening=\"1\" Holding=\"0\" Closed=\"0\"/>")) ==
        ParseError::Repeated);

  SensorAnswer a;
  a.ipoc = 7;
  a.has_grip = true;
  a.grip_close = true;
  const std::size_t n = write_answer(a, buf, sizeof buf);
  REQUIRE(n > 0);
  CHECK(std::string(buf, n).find("<Grip Close=\"1\"/>") != std::string::npos);
  SensorAnswer b;
  REQUIRE(parse_answer(std::string_view(buf, n), b) == ParseError::None);
  CHECK(b.has_grip);
  CHECK(b.grip_close);
  a.grip_close = false;
  REQUIRE(parse_answer(std::string_view(buf, write_answer(a, buf, sizeof buf)), b) == ParseError::None);
  CHECK(b.has_grip);
  CHECK_FALSE(b.grip_close);
  a.has_grip = false;  // no output set yet: the element is left out (the controller holds its value)
  const std::size_t k = write_answer(a, buf, sizeof buf);
  CHECK(std::string(buf, k).find("Grip") == std::string::npos);
  REQUIRE(parse_answer(std::string_view(buf, k), b) == ParseError::None);
  CHECK_FALSE(b.has_grip);
  CHECK(parse_answer("<Sen Type=\"ImFree\"><AK A1=\"0\" A2=\"0\" A3=\"0\" A4=\"0\" A5=\"0\" A6=\"0\"/><Grip Close=\"yes\"/><IPOC>1</IPOC></Sen>", b) ==
        ParseError::BadNumber);
  // The watchdog's output: a level like the gripper's, left out until set.
  CHECK_FALSE(b.has_halt);
  a.has_halt = true;
  a.halted = true;
  const std::size_t h = write_answer(a, buf, sizeof buf);
  CHECK(std::string(buf, h).find("<Halt Watchdog=\"1\"/>") != std::string::npos);
  REQUIRE(parse_answer(std::string_view(buf, h), b) == ParseError::None);
  CHECK(b.has_halt);
  CHECK(b.halted);
  a.halted = false;
  REQUIRE(parse_answer(std::string_view(buf, write_answer(a, buf, sizeof buf)), b) == ParseError::None);
  CHECK(b.has_halt);
  CHECK_FALSE(b.halted);
  const std::string sen = "<Sen Type=\"ImFree\"><AK A1=\"0\" A2=\"0\" A3=\"0\" A4=\"0\" A5=\"0\" A6=\"0\"/>";
  CHECK(parse_answer(sen + "<Halt Watchdog=\"1\"/><Halt Watchdog=\"0\"/><IPOC>1</IPOC></Sen>", b) == ParseError::Repeated);
  CHECK(parse_answer(sen + "<Halt Watchdog=\"2\"/><IPOC>1</IPOC></Sen>", b) == ParseError::BadNumber);
}
