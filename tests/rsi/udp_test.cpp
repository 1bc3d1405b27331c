#include <catch2/catch.hpp>
#include <poll.h>
#include <sys/socket.h>

#include <cstring>
#include <utility>

#include "vgrip/rsi/udp.hpp"

using namespace vgrip::rsi;

TEST_CASE("RSI UDP ends: an address parsed or refused by name, a bound end answers the connected one, a taken port refused",
          "[rsi]") {
  CHECK_THROWS_WITH(parse_udp_address("127.0.0.1", "--bind", 0), Catch::Contains("--bind '127.0.0.1'") && Catch::Contains("ADDRESS:PORT"));
  CHECK_THROWS_WITH(parse_udp_address("localhost:5", "--rsi-peer", 1), Catch::Contains("not an IPv4 address"));
  CHECK_THROWS_WITH(parse_udp_address("127.0.0.1:0", "--rsi-peer", 1), Catch::Contains("the port must be 1..65535"));
  CHECK_THROWS_WITH(parse_udp_address("127.0.0.1:70000", "--bind", 0), Catch::Contains("the port must be 0..65535"));

  UdpSocket sensor = UdpSocket::bound(parse_udp_address("127.0.0.1:0", "--bind", 0), "sensor");
  REQUIRE(sensor.port() > 0);
  const std::string peer = "127.0.0.1:" + std::to_string(sensor.port());
  UdpSocket controller = UdpSocket::connected(parse_udp_address(peer, "--rsi-peer", 1), "controller");
  CHECK(controller.port() > 0);
  CHECK(controller.port() != sensor.port());
  REQUIRE(::send(controller.fd(), "<Rob/>", 6, 0) == 6);
  pollfd p{sensor.fd(), POLLIN, 0};
  REQUIRE(::poll(&p, 1, 1000) == 1);
  char buf[16];
  sockaddr_in from{};
  socklen_t len = sizeof from;
  REQUIRE(::recvfrom(sensor.fd(), buf, sizeof buf, 0, reinterpret_cast<sockaddr*>(&from), &len) == 6);
  CHECK(std::memcmp(buf, "<Rob/>", 6) == 0);
  REQUIRE(::sendto(sensor.fd(), "<Sen/>", 6, 0, reinterpret_cast<const sockaddr*>(&from), len) == 6);
  pollfd q{controller.fd(), POLLIN, 0};
  REQUIRE(::poll(&q, 1, 1000) == 1);
  CHECK(::recv(controller.fd(), buf, sizeof buf, 0) == 6);

  CHECK_THROWS_WITH(UdpSocket::bound(parse_udp_address(peer, "--bind", 0), "RSI: " + peer),
                    Catch::Contains("RSI: " + peer + ": cannot bind") && Catch::Contains("in use"));
  // Moved: the new owner holds the socket, the old one closes nothing.
  const int fd = sensor.fd();
  UdpSocket moved = std::move(sensor);
  CHECK(moved.fd() == fd);
  CHECK(sensor.fd() == -1);
}
