#define ASIO_STANDALONE
#include "vgrip/view/server.hpp"

#include <spdlog/spdlog.h>

#include <cmath>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>
#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

#include "view_assets.hpp"

namespace vgrip::view {

std::optional<Control> parse_control(const std::string& text) {
  if (text.size() > 256) return std::nullopt;
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object() || j.size() > 3) return std::nullopt;
  const auto type = j.find("type"), op = j.find("op"), value = j.find("value");
  if (type == j.end() || *type != "control" || op == j.end() || !op->is_string()) return std::nullopt;
  Control c{Control::Op::Play, 0};
  if (value != j.end()) {
    if (!value->is_number()) return std::nullopt;
    c.value = value->get<double>();
    if (!std::isfinite(c.value)) return std::nullopt;
  }
  const std::string o = *op;
  if (o == "play") c.op = Control::Op::Play;
  else if (o == "pause") c.op = Control::Op::Pause;
  else if (o == "seek") {
    if (value == j.end() || c.value < 0) return std::nullopt;
    c.op = Control::Op::Seek;
  } else if (o == "speed") {
    if (value == j.end() || !(c.value > 0 && c.value <= 100)) return std::nullopt;
    c.op = Control::Op::Speed;
  } else {
    return std::nullopt;
  }
  return c;
}

namespace {
using WsServer = websocketpp::server<websocketpp::config::asio>;
using Hdl = websocketpp::connection_hdl;

std::string read_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("cannot read " + path + ": the viewer needs Debian's libjs-three (apt-get install libjs-three)");
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}
}  // namespace

struct ViewServer::Impl {
  ServerConfig cfg;
  std::function<void(const Control&)> on_control;
  WsServer ws;
  std::thread io;
  std::set<Hdl, std::owner_less<Hdl>> pages;  // touched on the io thread only
  std::string cell, info = "{}";               // likewise
  std::vector<std::string> pictures;           // likewise
  std::string history;                         // likewise (a log's plots before the play head)
  std::map<std::string, std::pair<std::string, std::string>> files;  // resource -> (content type, body)
  int port = 0;
  mutable std::mutex stats_mutex;
  ServerStats stats;

  void count(std::int64_t ServerStats::*f, std::int64_t n = 1) {
    std::lock_guard<std::mutex> l(stats_mutex);
    stats.*f += n;
  }

  void on_http(Hdl h) {
    WsServer::connection_ptr con = ws.get_con_from_hdl(h);
    std::string res = con->get_resource();
    res = res.substr(0, res.find('?'));
    if (res == "/") res = "/index.html";
    con->append_header("Cache-Control", "no-store");
    if (res == "/info.json") {
      con->append_header("Content-Type", "application/json");
      con->set_body(info);
      con->set_status(websocketpp::http::status_code::ok);
      count(&ServerStats::http_ok);
      return;
    }
    const auto it = files.find(res);
    if (con->get_request().get_method() != "GET" || it == files.end()) {
      con->set_status(websocketpp::http::status_code::not_found);
      con->set_body("not found\n");
      count(&ServerStats::http_not_found);
      return;
    }
    con->append_header("Content-Type", it->second.first);
    con->set_body(it->second.second);
    con->set_status(websocketpp::http::status_code::ok);
    count(&ServerStats::http_ok);
  }

  void send(Hdl h, const std::string& text) {
    websocketpp::lib::error_code ec;
    WsServer::connection_ptr con = ws.get_con_from_hdl(h, ec);
    if (ec) return;
    if (con->get_buffered_amount() > cfg.max_queued_bytes) {
      count(&ServerStats::frames_skipped);
      return;
    }
    ws.send(h, text, websocketpp::frame::opcode::text, ec);
    if (!ec) count(&ServerStats::frames_sent);
  }
};

ViewServer::ViewServer(ServerConfig cfg, std::function<void(const Control&)> on_control) : d_(std::make_unique<Impl>()) {
  Impl& d = *d_;
  d.cfg = std::move(cfg);
  d.on_control = std::move(on_control);
  d.files["/index.html"] = {"text/html; charset=utf-8", assets::index_html};
  d.files["/viewer.js"] = {"application/javascript", assets::viewer_js};
  d.files["/three.min.js"] = {"application/javascript", read_file(d.cfg.three_dir + "/build/three.min.js")};
  d.files["/OrbitControls.js"] = {"application/javascript", read_file(d.cfg.three_dir + "/examples/js/controls/OrbitControls.js")};

  d.ws.clear_access_channels(websocketpp::log::alevel::all);
  d.ws.clear_error_channels(websocketpp::log::elevel::all);
  d.ws.init_asio();
  d.ws.set_reuse_addr(true);
  d.ws.set_max_message_size(d.cfg.max_message_bytes);
  d.ws.set_max_http_body_size(d.cfg.max_message_bytes);
  d.ws.set_listen_backlog(64);
  d.ws.set_http_handler([&d](Hdl h) { d.on_http(h); });
  d.ws.set_validate_handler([&d](Hdl h) {
    if (static_cast<int>(d.pages.size()) >= d.cfg.max_connections) {
      d.count(&ServerStats::refused);
      d.ws.get_con_from_hdl(h)->set_status(websocketpp::http::status_code::service_unavailable);
      return false;
    }
    return true;
  });
  d.ws.set_open_handler([&d](Hdl h) {
    d.pages.insert(h);
    d.count(&ServerStats::accepted);
    d.count(&ServerStats::open);
    if (!d.cell.empty()) d.send(h, d.cell);
    for (const std::string& p : d.pictures) d.send(h, p);
    if (!d.history.empty()) d.send(h, d.history);
  });
  const auto gone = [&d](Hdl h) {
    if (d.pages.erase(h)) d.count(&ServerStats::open, -1);
  };
  d.ws.set_close_handler(gone);
  d.ws.set_fail_handler(gone);
  d.ws.set_message_handler([&d](Hdl, WsServer::message_ptr m) {
    const std::optional<Control> c =
        m->get_opcode() == websocketpp::frame::opcode::text ? parse_control(m->get_payload()) : std::nullopt;
    if (!c) {
      d.count(&ServerStats::dropped);
      return;
    }
    d.count(&ServerStats::controls);
    if (d.on_control) d.on_control(*c);
  });

  asio::error_code aec;
  const asio::ip::address addr = asio::ip::make_address(d.cfg.bind, aec);
  if (aec) throw std::invalid_argument("--bind: '" + d.cfg.bind + "' is not an IP address");
  websocketpp::lib::error_code ec;
  d.ws.listen(asio::ip::tcp::endpoint(addr, static_cast<unsigned short>(d.cfg.port)), ec);
  if (ec) throw std::runtime_error("cannot listen on " + d.cfg.bind + ":" + std::to_string(d.cfg.port) + ": " + ec.message());
  d.port = d.ws.get_local_endpoint(aec).port();
  d.ws.start_accept(ec);
  if (ec) throw std::runtime_error("cannot accept connections: " + ec.message());
  d.io = std::thread([&d] {
    for (;;) {
      try {
        d.ws.run();
        return;
      } catch (const std::exception& e) {
        // A page's connection that fails in a way websocketpp throws for must not stop the viewer.
        spdlog::warn("view: server: {}", e.what());
      }
    }
  });
}

ViewServer::~ViewServer() {
  Impl& d = *d_;
  asio::post(d.ws.get_io_service(), [&d] {
    websocketpp::lib::error_code ec;
    d.ws.stop_listening(ec);
    for (const Hdl& h : d.pages) d.ws.close(h, websocketpp::close::status::going_away, "viewer stopped", ec);
  });
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  while (std::chrono::steady_clock::now() < until) {
    {
      std::lock_guard<std::mutex> l(d.stats_mutex);
      if (d.stats.open == 0) break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  d.ws.stop();
  if (d.io.joinable()) d.io.join();
}

int ViewServer::port() const { return d_->port; }

void ViewServer::set_cell(std::string json) {
  Impl& d = *d_;
  asio::post(d.ws.get_io_service(), [&d, j = std::move(json)]() mutable {
    d.cell = std::move(j);
    for (const Hdl& h : d.pages) d.send(h, d.cell);
  });
}

void ViewServer::set_pictures(std::vector<std::string> json) {
  Impl& d = *d_;
  asio::post(d.ws.get_io_service(), [&d, j = std::move(json)]() mutable {
    d.pictures = std::move(j);
    for (const Hdl& h : d.pages)
      for (const std::string& p : d.pictures) d.send(h, p);
  });
}

void ViewServer::set_history(std::string json, bool send_now) {
  Impl& d = *d_;
  asio::post(d.ws.get_io_service(), [&d, j = std::move(json), send_now]() mutable {
    d.history = std::move(j);
    if (send_now)
      for (const Hdl& h : d.pages) d.send(h, d.history);
  });
}

void ViewServer::set_info(std::string json) {
  Impl& d = *d_;
  asio::post(d.ws.get_io_service(), [&d, j = std::move(json)]() mutable { d.info = std::move(j); });
}

void ViewServer::broadcast(std::string json) {
  Impl& d = *d_;
  asio::post(d.ws.get_io_service(), [&d, j = std::move(json)] {
    for (const Hdl& h : d.pages) d.send(h, j);
  });
}

ServerStats ViewServer::stats() const {
  std::lock_guard<std::mutex> l(d_->stats_mutex);
  return d_->stats;
}

}  // namespace vgrip::view
