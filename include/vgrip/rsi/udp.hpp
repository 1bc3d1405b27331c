// An RSI link's UDP end: "ADDRESS:PORT" as the command lines give it (the node's --bind, the simulated
// controller's --rsi-peer), one parser for both ends so they read the same text; and the socket, closed
// with its owner.
#pragma once

#include <netinet/in.h>

#include <string>

namespace vgrip::rsi {

/// IPv4 ADDRESS:PORT with PORT in [min_port, 65535]; throws std::invalid_argument naming `flag` and what
/// is wrong.
sockaddr_in parse_udp_address(const std::string& s, const char* flag, int min_port);

/// A datagram socket (close-on-exec). Bound: the sensor's end, which answers whoever sent (port 0: any
/// free port, port() says which). Connected: the controller's end, which talks to one sensor and hears
/// only it. Both throw std::runtime_error naming `what` and the system's reason.
class UdpSocket {
 public:
  static UdpSocket bound(const sockaddr_in& addr, const std::string& what);
  static UdpSocket connected(const sockaddr_in& peer, const std::string& what);
  UdpSocket(UdpSocket&& o) noexcept : fd_(o.fd_), port_(o.port_) { o.fd_ = -1; }
  UdpSocket& operator=(UdpSocket&& o) noexcept;
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;
  ~UdpSocket();
  int fd() const { return fd_; }
  int port() const { return port_; }  ///< the local port

 private:
  explicit UdpSocket(const std::string& what);
  int fd_ = -1, port_ = 0;
};

}  // namespace vgrip::rsi
