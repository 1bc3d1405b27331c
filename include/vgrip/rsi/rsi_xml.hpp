// KUKA RSI 3.x datagrams (KR C4, the ETHERNET object's XML over UDP): what the controller sends every
// interpolation cycle, and the sensor's answer with the axis corrections. Parsed and written without a heap
// allocation, so the answer within the cycle never waits on the allocator. Units as on the wire (mm, deg).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

namespace vgrip::rsi {

/// The gripper's inputs on the controller, sent as `<Gripper Closed="0|1" Holding="0|1" Opening="mm"/>`
/// (data/rsi/vgrip_rsi.xml maps them from the controller's digital and analog inputs).
struct GripperInputs {
  bool closed = false;       ///< the jaws are shut (on a part or on nothing)
  bool holding = false;      ///< a part between them (the gripper's part-present sensor)
  double opening_mm = 0;     ///< distance between the fingers
};

/// Controller -> sensor, once per cycle: `<Rob TYPE="KUKA"> <RIst X Y Z A B C/> <RSol .../> <AIPos A1..A6/>
/// <ASPos A1..A6/> <Delay D/> <Gripper .../> <IPOC>n</IPOC> </Rob>`, elements in any order, others
/// (digital I/O, technology parameters) skipped. AIPos and IPOC are required, the rest optional.
struct RobotDatagram {
  std::uint64_t ipoc = 0;
  std::array<double, 6> r_ist{};   ///< actual TCP: X Y Z (mm), A B C (deg)
  std::array<double, 6> r_sol{};   ///< setpoint TCP
  std::array<double, 6> ai_pos{};  ///< actual axes A1..A6 (deg)
  std::array<double, 6> as_pos{};  ///< setpoint axes A1..A6 (deg)
  std::int64_t delay = 0;          ///< late answers counted by the controller so far
  GripperInputs gripper;
  bool has_r_ist = false, has_r_sol = false, has_as_pos = false, has_delay = false, has_gripper = false;
};

/// Sensor -> controller: `<Sen Type="ImFree"><AK A1..A6/><Grip Close="0|1"/><Halt Watchdog="0|1"/><IPOC>n</IPOC></Sen>`:
/// the axis corrections (deg, relative to the axes at RSI_ON in absolute correction mode), the gripper's
/// output and the watchdog's (levels, held by the controller when absent: HOLDON) and the IPOC of the
/// datagram answered.
struct SensorAnswer {
  std::uint64_t ipoc = 0;
  std::array<double, 6> ak{};
  bool has_grip = false;
  bool grip_close = false;  ///< jaws commanded shut (else open)
  /// The sensor stopped the motion on its own watchdog (its TRACK stream went silent) and no command has
  /// moved the arm since. The controller cannot see that stop in the corrections; on an output of its own
  /// it tells the conveyor's PLC, which stops the belt while the arm stands over it.
  bool has_halt = false;
  bool halted = false;
};

enum class ParseError {
  None,
  Empty,        ///< no bytes, or only whitespace
  TooLong,      ///< longer than kMaxDatagram
  Malformed,    ///< not well-formed XML of this shape (split datagram, unclosed tag, stray bytes, non-ASCII names)
  WrongRoot,    ///< another document (a Sen where a Rob was expected, or the reverse)
  MissingIpoc,
  MissingAxes,  ///< a required element absent, or a position element without all six values
  BadNumber,    ///< a value that is not a finite number (or not an unsigned integer for IPOC and Delay)
  Repeated,     ///< an element or value given twice
  Trailing,     ///< bytes after the root element (two datagrams in one)
  TooDeep,      ///< elements nested deeper than the scanner follows
};
const char* to_string(ParseError e);

constexpr std::size_t kMaxDatagram = 8192;  ///< bytes; a KR C4 datagram of this shape is well under 2 kB

ParseError parse_robot(std::string_view xml, RobotDatagram& out) noexcept;
ParseError parse_answer(std::string_view xml, SensorAnswer& out) noexcept;

/// Writes the document into buf[0, cap) (no terminating NUL needed by the wire); returns its length, or 0
/// when it does not fit or a value is not finite. Values with 4 decimals, as KUKA's own examples.
std::size_t write_answer(const SensorAnswer& a, char* buf, std::size_t cap) noexcept;
/// The controller's side (the simulator as a KUKA controller, and the tests' peer).
std::size_t write_robot(const RobotDatagram& d, char* buf, std::size_t cap) noexcept;

}  // namespace vgrip::rsi
