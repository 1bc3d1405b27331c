// The controller's end of an RSI link in the tests: a UDP socket on 127.0.0.1 that sends datagrams to the
// node's port and reads its answers.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <string>

#include "vgrip/rsi/rsi_xml.hpp"

namespace vgrip::rsi::testing {

struct UdpPeer {
  int fd = -1;
  sockaddr_in node{};
  explicit UdpPeer(int port) {
    fd = ::socket(AF_INET, SOCK_DGRAM, 0);
    REQUIRE(fd >= 0);
    node.sin_family = AF_INET;
    node.sin_port = htons(static_cast<std::uint16_t>(port));
    inet_pton(AF_INET, "127.0.0.1", &node.sin_addr);
  }
  ~UdpPeer() { ::close(fd); }
  UdpPeer(const UdpPeer&) = delete;
  UdpPeer& operator=(const UdpPeer&) = delete;
  void send(const std::string& s) const {
    REQUIRE(::sendto(fd, s.data(), s.size(), 0, reinterpret_cast<const sockaddr*>(&node), sizeof node) ==
            static_cast<ssize_t>(s.size()));
  }
  /// The next answer, if one comes within timeout_ms (what comes must parse).
  bool receive(SensorAnswer& a, int timeout_ms) const {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) <= 0) return false;
    char buf[1024];
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) return false;
    REQUIRE(parse_answer(std::string_view(buf, static_cast<std::size_t>(n)), a) == ParseError::None);
    return true;
  }
};

}  // namespace vgrip::rsi::testing
