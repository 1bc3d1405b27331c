#include "vgrip/rsi/rsi_record.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>
#include <spdlog/spdlog.h>
#include <stdexcept>

namespace vgrip::rsi {

RsiRecorder::RsiRecorder(const std::string& path, double cycle_ms) : path_(path), buffer_(1 << 20) {
  f_ = std::fopen(path.c_str(), "wb");
  if (!f_) throw std::runtime_error("RSI recording: cannot open " + path + ": " + std::strerror(errno));
  std::setvbuf(f_, buffer_.data(), _IOFBF, buffer_.size());
  check(std::fprintf(f_, "# vgrip rsi recording 1 cycle_ms %g\n", cycle_ms) > 0);
}

RsiRecorder::~RsiRecorder() {
  if (!f_) return;
  check(std::fflush(f_) == 0);
  std::fclose(f_);
}

void RsiRecorder::check(bool ok) {
  if (ok || !good_) return;
  good_ = false;
  spdlog::error("RSI recording: writing {} failed ({}): the recording stops being complete here", path_, std::strerror(errno));
}

void RsiRecorder::put(char kind, std::int64_t t_us, std::string_view bytes) {
  check(std::fprintf(f_, "%c %lld %zu ", kind, static_cast<long long>(t_us), bytes.size()) > 0 &&
        std::fwrite(bytes.data(), 1, bytes.size(), f_) == bytes.size() && std::fputc('\n', f_) != EOF);
}

void RsiRecorder::command(std::int64_t t_us, std::string_view encoded) {
  static const char* hex = "0123456789abcdef";
  bool ok = std::fprintf(f_, "C %lld %zu ", static_cast<long long>(t_us), encoded.size()) > 0;
  for (unsigned char c : encoded) ok = ok && std::fputc(hex[c >> 4], f_) != EOF && std::fputc(hex[c & 15], f_) != EOF;
  check(ok && std::fputc('\n', f_) != EOF);
}

void RsiRecorder::link_lost(std::int64_t t_us) { check(std::fprintf(f_, "L %lld\n", static_cast<long long>(t_us)) > 0); }

void RsiRecorder::flush() { check(std::fflush(f_) == 0); }

namespace {

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

}  // namespace

std::vector<RsiRecordEntry> read_rsi_recording(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("RSI recording: cannot read " + path);
  const std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<RsiRecordEntry> out;
  std::size_t p = 0;
  int line = 0;
  const auto fail = [&](const char* why) { return std::runtime_error(path + ":" + std::to_string(line) + ": " + why); };
  const auto number = [&](std::int64_t& v) {
    const std::size_t e = s.find_first_of(" \n", p);
    if (e == std::string::npos || e == p) throw fail("a number expected");
    std::size_t used = 0;
    try {
      v = std::stoll(s.substr(p, e - p), &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != e - p || v < 0) throw fail("not a number");
    p = e;
  };
  while (p < s.size()) {
    ++line;
    if (s[p] == '#') {
      const std::size_t e = s.find('\n', p);
      p = e == std::string::npos ? s.size() : e + 1;
      continue;
    }
    RsiRecordEntry r;
    r.kind = s[p];
    if (r.kind != 'D' && r.kind != 'A' && r.kind != 'C' && r.kind != 'L') throw fail("not an event (D, A, C or L)");
    if (++p >= s.size() || s[p++] != ' ') throw fail("a space expected after the event's letter");
    number(r.t_us);
    if (r.kind != 'L') {
      std::int64_t n = 0;
      if (s[p++] != ' ') throw fail("a space expected");
      number(n);
      if (s[p++] != ' ') throw fail("a space expected");
      const std::size_t len = static_cast<std::size_t>(r.kind == 'C' ? 2 * n : n);
      if (p + len >= s.size() || s[p + len] != '\n') throw fail("the bytes do not end where the length says");
      if (r.kind == 'C') {
        for (std::size_t k = 0; k < len; k += 2) {
          const int hi = hex_value(s[p + k]), lo = hex_value(s[p + k + 1]);
          if (hi < 0 || lo < 0) throw fail("not hex");
          r.bytes.push_back(static_cast<char>(hi * 16 + lo));
        }
      } else {
        r.bytes = s.substr(p, len);
      }
      p += len;
    }
    if (p >= s.size() || s[p] != '\n') throw fail("the line does not end after the event");
    ++p;
    out.push_back(std::move(r));
  }
  return out;
}

}  // namespace vgrip::rsi
