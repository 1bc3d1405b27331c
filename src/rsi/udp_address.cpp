#include "vgrip/rsi/udp_address.hpp"

#include <arpa/inet.h>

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

}  // namespace vgrip::rsi
