// SIGINT and SIGTERM ask a long-running subcommand (a node's loop) to finish cleanly.
#pragma once

#include <csignal>

namespace vgrip::apps {

inline volatile std::sig_atomic_t g_stop_requested = 0;

/// From now on SIGINT and SIGTERM set the flag stop_requested() reads instead of killing the process.
inline void catch_stop_signals() {
  std::signal(SIGINT, [](int) { g_stop_requested = 1; });
  std::signal(SIGTERM, [](int) { g_stop_requested = 1; });
}

inline bool stop_requested() { return g_stop_requested != 0; }

}  // namespace vgrip::apps
