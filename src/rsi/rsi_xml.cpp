#include "vgrip/rsi/rsi_xml.hpp"

#include <charconv>
#include <cmath>

namespace vgrip::rsi {

namespace {

constexpr int kMaxDepth = 8;
constexpr int kMaxAttrs = 8;  // of an element the scanner reads; skipped elements may have any number

struct Attr {
  std::string_view name, value;
};

/// One element as the scanner saw it: name, the first kMaxAttrs attributes, its text (for leaf elements).
struct Element {
  std::string_view name, text;
  Attr attrs[kMaxAttrs];
  int n_attrs = 0;
  bool too_many_attrs = false;
};

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }
bool is_name_start(char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || c == '_'; }
bool is_name_char(char c) { return is_name_start(c) || (c >= '0' && c <= '9') || c == '-' || c == '.' || c == ':'; }

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

bool parse_double(std::string_view s, double& v) {
  s = trim(s);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc() && ptr == s.data() + s.size() && std::isfinite(v);
}

template <typename Int>
bool parse_int(std::string_view s, Int& v) {
  s = trim(s);
  if (s.empty()) return false;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc() && ptr == s.data() + s.size();
}

/// A cursor over the datagram; every read is bounded by end.
class Scanner {
 public:
  explicit Scanner(std::string_view s) : p_(s.data()), end_(s.data() + s.size()) {}
  bool done() const { return p_ == end_; }
  void skip_space() {
    while (p_ != end_ && is_space(*p_)) ++p_;
  }
  bool starts(std::string_view s) const {
    return static_cast<std::size_t>(end_ - p_) >= s.size() && std::string_view(p_, s.size()) == s;
  }
  /// Past the next occurrence of s; false when there is none.
  bool skip_past(std::string_view s) {
    for (; p_ != end_; ++p_)
      if (starts(s)) return p_ += s.size(), true;
    return false;
  }
  /// Declarations, processing instructions and comments between elements.
  bool skip_misc() {
    for (;;) {
      skip_space();
      if (starts("<?")) {
        if (!skip_past("?>")) return false;
      } else if (starts("<!--")) {
        if (!skip_past("-->")) return false;
      } else {
        return true;
      }
    }
  }
  bool name(std::string_view& n) {
    if (p_ == end_ || !is_name_start(*p_)) return false;
    const char* b = p_;
    while (p_ != end_ && is_name_char(*p_)) ++p_;
    n = std::string_view(b, static_cast<std::size_t>(p_ - b));
    return true;
  }
  /// The start tag after '<': name, attributes, then '/>' (empty: true in empty) or '>'.
  bool start_tag(Element& e, bool& empty) {
    if (!name(e.name)) return false;
    for (;;) {
      const char* before = p_;
      skip_space();
      if (starts("/>")) return p_ += 2, empty = true, true;
      if (starts(">")) return p_ += 1, empty = false, true;
      if (p_ == before) return false;  // attributes are separated by whitespace
      Attr a;
      if (!name(a.name)) return false;
      skip_space();
      if (p_ == end_ || *p_ != '=') return false;
      ++p_;
      skip_space();
      if (p_ == end_ || (*p_ != '"' && *p_ != '\'')) return false;
      const char q = *p_++;
      const char* b = p_;
      while (p_ != end_ && *p_ != q && *p_ != '<') ++p_;
      if (p_ == end_ || *p_ != q) return false;
      a.value = std::string_view(b, static_cast<std::size_t>(p_ - b));
      ++p_;
      if (e.n_attrs < kMaxAttrs) {
        e.attrs[e.n_attrs++] = a;
      } else {
        e.too_many_attrs = true;
      }
    }
  }
  /// Text up to the next '<'.
  std::string_view text() {
    const char* b = p_;
    while (p_ != end_ && *p_ != '<') ++p_;
    return std::string_view(b, static_cast<std::size_t>(p_ - b));
  }
  bool end_tag(std::string_view n) {
    if (!starts("</")) return false;
    p_ += 2;
    std::string_view m;
    if (!name(m) || m != n) return false;
    skip_space();
    if (p_ == end_ || *p_ != '>') return false;
    ++p_;
    return true;
  }
  bool lt() {
    if (p_ == end_ || *p_ != '<') return false;
    ++p_;
    return true;
  }

 private:
  const char* p_;
  const char* end_;
};

/// The root element's children at depth 1, each handed to on_child (its text filled for leaf elements);
/// deeper elements are checked for well-formedness and skipped.
template <typename OnChild>
ParseError scan(std::string_view xml, std::string_view root, OnChild&& on_child) {
  if (xml.size() > kMaxDatagram) return ParseError::TooLong;
  if (trim(xml).empty()) return ParseError::Empty;
  Scanner s(xml);
  if (!s.skip_misc() || !s.lt()) return ParseError::Malformed;
  Element r;
  bool empty = false;
  if (!s.start_tag(r, empty)) return ParseError::Malformed;
  if (r.name != root) return r.name == "Rob" || r.name == "Sen" ? ParseError::WrongRoot : ParseError::Malformed;
  if (empty) return ParseError::MissingIpoc;
  // Depth-first over the children: the names of the open elements, to match their end tags.
  std::string_view open[kMaxDepth];
  int depth = 0;
  Element child;
  for (;;) {
    const std::string_view t = s.text();
    if (s.done()) return ParseError::Malformed;  // unclosed (a split datagram)
    if (s.starts("<!--")) {
      if (!s.skip_past("-->")) return ParseError::Malformed;
      continue;
    }
    if (s.starts("</")) {
      const std::string_view closing = depth == 0 ? root : open[depth - 1];
      if (!s.end_tag(closing)) return ParseError::Malformed;
      if (depth == 0) break;
      if (depth == 1) {
        child.text = t;
        if (const ParseError e = on_child(child); e != ParseError::None) return e;
      }
      --depth;
      continue;
    }
    if (!trim(t).empty() && depth == 0) return ParseError::Malformed;  // text beside the root's children
    s.lt();
    Element e;
    if (!s.start_tag(e, empty)) return ParseError::Malformed;
    if (empty) {
      if (depth == 0) {
        if (const ParseError err = on_child(e); err != ParseError::None) return err;
      }
      continue;
    }
    if (depth == kMaxDepth) return ParseError::TooDeep;
    if (depth == 0) child = e;
    open[depth++] = e.name;
  }
  if (!s.skip_misc() || !s.done()) return ParseError::Trailing;
  return ParseError::None;
}

/// Six values named by names[], each exactly once, into v.
ParseError six_values(const Element& e, const char* const names[6], std::array<double, 6>& v) {
  if (e.too_many_attrs) return ParseError::Malformed;
  bool seen[6] = {};
  for (int i = 0; i < e.n_attrs; ++i) {
    for (int k = 0; k < 6; ++k) {
      if (e.attrs[i].name != names[k]) continue;
      if (seen[k]) return ParseError::Repeated;
      if (!parse_double(e.attrs[i].value, v[static_cast<std::size_t>(k)])) return ParseError::BadNumber;
      seen[k] = true;
    }
  }
  for (bool b : seen)
    if (!b) return ParseError::MissingAxes;
  return ParseError::None;
}

/// A 0/1 attribute named name, exactly once.
ParseError one_value(const Element& e, std::string_view name, bool& v) {
  if (e.too_many_attrs) return ParseError::Malformed;
  bool seen = false;
  for (int i = 0; i < e.n_attrs; ++i) {
    if (e.attrs[i].name != name) continue;
    if (seen) return ParseError::Repeated;
    int x = -1;
    if (!parse_int(e.attrs[i].value, x) || (x != 0 && x != 1)) return ParseError::BadNumber;
    v = x == 1;
    seen = true;
  }
  return seen ? ParseError::None : ParseError::MissingAxes;
}

ParseError gripper_inputs(const Element& e, GripperInputs& g) {
  if (const ParseError r = one_value(e, "Closed", g.closed); r != ParseError::None) return r;
  if (const ParseError r = one_value(e, "Holding", g.holding); r != ParseError::None) return r;
  bool seen = false;
  for (int i = 0; i < e.n_attrs; ++i) {
    if (e.attrs[i].name != "Opening") continue;
    if (seen) return ParseError::Repeated;
    if (!parse_double(e.attrs[i].value, g.opening_mm) || g.opening_mm < 0) return ParseError::BadNumber;
    seen = true;
  }
  return seen ? ParseError::None : ParseError::MissingAxes;
}

constexpr const char* kTcp[6] = {"X", "Y", "Z", "A", "B", "C"};
constexpr const char* kAxes[6] = {"A1", "A2", "A3", "A4", "A5", "A6"};

/// Appends to a bounded buffer; ok() false once anything did not fit.
class Writer {
 public:
  Writer(char* buf, std::size_t cap) : p_(buf), b_(buf), end_(buf + cap) {}
  void put(std::string_view s) {
    if (static_cast<std::size_t>(end_ - p_) < s.size()) return void(ok_ = false);
    for (char c : s) *p_++ = c;
  }
  void num(double v) {
    if (!std::isfinite(v)) return void(ok_ = false);
    const auto [ptr, ec] = std::to_chars(p_, end_, v, std::chars_format::fixed, 4);
    if (ec != std::errc()) return void(ok_ = false);
    p_ = ptr;
  }
  void num(std::uint64_t v) {
    const auto [ptr, ec] = std::to_chars(p_, end_, v);
    if (ec != std::errc()) return void(ok_ = false);
    p_ = ptr;
  }
  void values(const char* element, const char* const names[6], const std::array<double, 6>& v) {
    put("<");
    put(element);
    for (int k = 0; k < 6; ++k) {
      put(" ");
      put(names[k]);
      put("=\"");
      num(v[static_cast<std::size_t>(k)]);
      put("\"");
    }
    put("/>");
  }
  std::size_t length() const { return ok_ ? static_cast<std::size_t>(p_ - b_) : 0; }

 private:
  char* p_;
  char* b_;
  char* end_;
  bool ok_ = true;
};

}  // namespace

const char* to_string(ParseError e) {
  switch (e) {
    case ParseError::None: return "ok";
    case ParseError::Empty: return "empty";
    case ParseError::TooLong: return "too long";
    case ParseError::Malformed: return "malformed";
    case ParseError::WrongRoot: return "wrong root element";
    case ParseError::MissingIpoc: return "no IPOC";
    case ParseError::MissingAxes: return "missing values";
    case ParseError::BadNumber: return "bad number";
    case ParseError::Repeated: return "repeated element or value";
    case ParseError::Trailing: return "bytes after the datagram";
    case ParseError::TooDeep: return "nested too deep";
  }
  return "?";
}

ParseError parse_robot(std::string_view xml, RobotDatagram& out) noexcept {
  RobotDatagram d;
  bool has_ipoc = false, has_ai = false;
  const ParseError e = scan(xml, "Rob", [&](const Element& c) -> ParseError {
    const auto once = [](bool& has) { return has ? false : (has = true); };
    if (c.name == "IPOC") {
      if (!once(has_ipoc)) return ParseError::Repeated;
      return parse_int(c.text, d.ipoc) ? ParseError::None : ParseError::BadNumber;
    }
    if (c.name == "AIPos") return once(has_ai) ? six_values(c, kAxes, d.ai_pos) : ParseError::Repeated;
    if (c.name == "ASPos") return once(d.has_as_pos) ? six_values(c, kAxes, d.as_pos) : ParseError::Repeated;
    if (c.name == "RIst") return once(d.has_r_ist) ? six_values(c, kTcp, d.r_ist) : ParseError::Repeated;
    if (c.name == "RSol") return once(d.has_r_sol) ? six_values(c, kTcp, d.r_sol) : ParseError::Repeated;
    if (c.name == "Delay") {
      if (!once(d.has_delay)) return ParseError::Repeated;
      for (int i = 0; i < c.n_attrs; ++i)
        if (c.attrs[i].name == "D") return parse_int(c.attrs[i].value, d.delay) && d.delay >= 0 ? ParseError::None : ParseError::BadNumber;
      return ParseError::MissingAxes;
    }
    if (c.name == "Gripper") {
      if (!once(d.has_gripper)) return ParseError::Repeated;
      return gripper_inputs(c, d.gripper);
    }
    return ParseError::None;  // digital I/O, technology values, ...: not ours
  });
  if (e != ParseError::None) return e;
  if (!has_ipoc) return ParseError::MissingIpoc;
  if (!has_ai) return ParseError::MissingAxes;
  out = d;
  return ParseError::None;
}

ParseError parse_answer(std::string_view xml, SensorAnswer& out) noexcept {
  SensorAnswer a;
  bool has_ipoc = false, has_ak = false;
  const ParseError e = scan(xml, "Sen", [&](const Element& c) -> ParseError {
    if (c.name == "IPOC") {
      if (has_ipoc) return ParseError::Repeated;
      has_ipoc = true;
      return parse_int(c.text, a.ipoc) ? ParseError::None : ParseError::BadNumber;
    }
    if (c.name == "AK") {
      if (has_ak) return ParseError::Repeated;
      has_ak = true;
      return six_values(c, kAxes, a.ak);
    }
    if (c.name == "Grip") {
      if (a.has_grip) return ParseError::Repeated;
      a.has_grip = true;
      return one_value(c, "Close", a.grip_close);
    }
    if (c.name == "Halt") {
      if (a.has_halt) return ParseError::Repeated;
      a.has_halt = true;
      return one_value(c, "Watchdog", a.halted);
    }
    return ParseError::None;
  });
  if (e != ParseError::None) return e;
  if (!has_ipoc) return ParseError::MissingIpoc;
  if (!has_ak) return ParseError::MissingAxes;
  out = a;
  return ParseError::None;
}

std::size_t write_answer(const SensorAnswer& a, char* buf, std::size_t cap) noexcept {
  Writer w(buf, cap);
  w.put("<Sen Type=\"ImFree\">");
  w.values("AK", kAxes, a.ak);
  if (a.has_grip) w.put(a.grip_close ? "<Grip Close=\"1\"/>" : "<Grip Close=\"0\"/>");
  if (a.has_halt) w.put(a.halted ? "<Halt Watchdog=\"1\"/>" : "<Halt Watchdog=\"0\"/>");
  w.put("<IPOC>");
  w.num(a.ipoc);
  w.put("</IPOC></Sen>");
  return w.length();
}

std::size_t write_robot(const RobotDatagram& d, char* buf, std::size_t cap) noexcept {
  Writer w(buf, cap);
  w.put("<Rob TYPE=\"KUKA\">");
  if (d.has_r_ist) w.values("RIst", kTcp, d.r_ist);
  if (d.has_r_sol) w.values("RSol", kTcp, d.r_sol);
  w.values("AIPos", kAxes, d.ai_pos);
  if (d.has_as_pos) w.values("ASPos", kAxes, d.as_pos);
  if (d.has_delay) {
    w.put("<Delay D=\"");
    w.num(static_cast<std::uint64_t>(d.delay < 0 ? 0 : d.delay));
    w.put("\"/>");
  }
  if (d.has_gripper) {
    w.put(d.gripper.closed ? "<Gripper Closed=\"1\"" : "<Gripper Closed=\"0\"");
    w.put(d.gripper.holding ? " Holding=\"1\" Opening=\"" : " Holding=\"0\" Opening=\"");
    w.num(d.gripper.opening_mm);
    w.put("\"/>");
  }
  w.put("<IPOC>");
  w.num(d.ipoc);
  w.put("</IPOC></Rob>");
  return w.length();
}

}  // namespace vgrip::rsi
