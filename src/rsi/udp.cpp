#include "vgrip/rsi/udp.hpp"

#include <arpa/inet.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace vgrip::rsi {

sockaddr_in parse_udp_address(const std::string& s, const char* flag, int min_port) {
  const std::string what = std::string(flag) + " '" + s + "': ";
  const std::size_t colon = s.rfind(':');
  if (colon == std::string::npos) throw std::invalid_argument(what + "ADDRESS:PORT");
  sockaddr_in a{};
  a.sin_family = AF_INET;
  if (inet_pton(AF_INET, s.substr(0, colon).c_str(), &a.sin_addr) != 1) throw std::invalid_argument(what + "not an IPv4 address");
  int port = -1;
  try {
    std::size_t used = 0;
    port = std::stoi(s.substr(colon + 1), &used);
    if (used != s.size() - colon - 1) port = -1;
  } catch (const std::exception&) {
    port = -1;
  }
  if (port < min_port || port > 65535)
    throw std::invalid_argument(what + "the port must be " + std::to_string(min_port) + "..65535");
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  return a;
}

namespace {
int local_port(int fd) {
  sockaddr_in local{};
  socklen_t len = sizeof local;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&local), &len);
  return ntohs(local.sin_port);
}
}  // namespace

UdpSocket::UdpSocket(const std::string& what) : fd_(::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0)) {
  if (fd_ < 0) throw std::runtime_error(what + ": no UDP socket: " + std::strerror(errno));
}

UdpSocket UdpSocket::bound(const sockaddr_in& addr, const std::string& what) {
  UdpSocket s(what);
  if (::bind(s.fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0)
    throw std::runtime_error(what + ": cannot bind: " + std::strerror(errno));
  s.port_ = local_port(s.fd_);
  return s;
}

UdpSocket UdpSocket::connected(const sockaddr_in& peer, const std::string& what) {
  UdpSocket s(what);
  if (::connect(s.fd_, reinterpret_cast<const sockaddr*>(&peer), sizeof peer) != 0)
    throw std::runtime_error(what + ": cannot address the peer: " + std::strerror(errno));
  s.port_ = local_port(s.fd_);
  return s;
}

UdpSocket& UdpSocket::operator=(UdpSocket&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = o.fd_;
    port_ = o.port_;
    o.fd_ = -1;
  }
  return *this;
}

UdpSocket::~UdpSocket() {
  if (fd_ >= 0) ::close(fd_);
}

}  // namespace vgrip::rsi
