// "ADDRESS:PORT" of an RSI link's UDP end, as the command lines give it (the node's --bind, the simulated
// controller's --rsi-peer), into a socket address; one parser for both ends so they read the same text.
#pragma once

#include <netinet/in.h>

#include <string>

namespace vgrip::rsi {

/// IPv4 ADDRESS:PORT with PORT in [min_port, 65535]; throws std::invalid_argument naming `flag` and what
/// is wrong.
sockaddr_in parse_udp_address(const std::string& s, const char* flag, int min_port);

}  // namespace vgrip::rsi
