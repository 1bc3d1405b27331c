// How every `vgrip` subcommand ends: its status, or on an exception the message on stderr and status 2.
#pragma once

#include <exception>
#include <functional>
#include <iostream>
#include <string>

namespace vgrip::apps {

inline int report_errors(const std::string& command, const std::function<int()>& run) {
  try {
    return run();
  } catch (const std::exception& e) {
    std::cerr << "vgrip " << command << ": " << e.what() << "\n";
    return 2;
  }
}

}  // namespace vgrip::apps
