// The viewer's web server: the page and its scripts over HTTP (three.js from Debian's libjs-three, read
// from disk, never from a network), and a WebSocket on which every page gets the cell once and then the
// scene frames. Read-only: the only messages taken from a page are the viewer's own small control
// messages (play, pause, speed, seek); anything else is dropped and counted, and nothing from a page
// reaches the bus. Bounded: a connection limit, a message size limit, and frames skipped for a page that
// does not keep up. Runs on a thread of its own.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace vgrip::view {

struct ServerConfig {
  std::string bind = "127.0.0.1";
  int port = 7070;  ///< 0: any free port (port() says which)
  int max_connections = 8;
  std::size_t max_message_bytes = 1024;    ///< from a page; a larger one closes its connection
  std::size_t max_queued_bytes = 8 << 20;  ///< per page; frames beyond it are skipped for that page
  std::string three_dir = "/usr/share/javascript/three";  ///< Debian's libjs-three
};

/// What a page may ask: {"type":"control","op":"play"|"pause"|"seek"|"speed","value":x}.
struct Control {
  enum class Op { Play, Pause, Seek, Speed } op;
  double value = 0;
};
/// nullopt for anything but a well-formed control message (finite value; speed in (0, 100]; seek >= 0).
std::optional<Control> parse_control(const std::string& text);

struct ServerStats {
  std::int64_t open = 0, accepted = 0, refused = 0, frames_sent = 0, frames_skipped = 0, controls = 0, dropped = 0,
               http_ok = 0, http_not_found = 0;
};

class ViewServer {
 public:
  /// Listens now; throws std::runtime_error when it cannot (address in use, three.js missing).
  ViewServer(ServerConfig cfg, std::function<void(const Control&)> on_control);
  ~ViewServer();
  ViewServer(const ViewServer&) = delete;
  ViewServer& operator=(const ViewServer&) = delete;

  int port() const;
  /// The cell description every page gets first (and again when it changes).
  void set_cell(std::string json);
  /// The latest camera pictures: sent to every page now and to each page that connects later (after the cell).
  void set_pictures(std::vector<std::string> json);
  /// A log's plot history before the play head (PlotHistory::json): every page that connects gets it after
  /// the cell; `send_now` sends it to the open pages as well (after a seek).
  void set_history(std::string json, bool send_now);
  /// Extra JSON served at /info.json (the log's duration and when the arm holds a part).
  void set_info(std::string json);
  /// One text frame to every page.
  void broadcast(std::string json);
  ServerStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> d_;
};

}  // namespace vgrip::view
