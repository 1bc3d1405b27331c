// A test client of `vgrip view`: as a page it connects to the WebSocket, and
//   --frames S: plays the log and counts the scene frames of S seconds (prints frames/s);
//   --seek T --shot PNG [--width W --height H]: seeks to T, takes the scene there and checks the screenshot
//   a browser took of the page at ?t=T&view=overview: the canvas is not blank, the arm's upper arm and
//   forearm and the true part are where the overview preset projects them, in their colours, and the grasp
//   plot beside the view has its dots (--expect holding, the default); or, with --expect path, the planner's
//   predicted path is drawn (cyan) where the preset projects its far end;
//   --report REPORT.json (with --seek): the grasps the viewer scored up to T against the demo's own scores.
// --bus-cell: the cell's description (belt, both cameras, the taught grip) must come from the planner's cell_t.
// Exit 0 when every check holds, else 1 with what failed.
#define ASIO_STANDALONE
#include <CLI/CLI.hpp>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <thread>
#include <websocketpp/client.hpp>
#include <websocketpp/config/asio_no_tls_client.hpp>

#include "vgrip/view/cell_view.hpp"

using Client = websocketpp::client<websocketpp::config::asio_client>;
using nlohmann::json;
using namespace vgrip;

namespace {

struct Conn {
  Client c;
  std::thread io;
  websocketpp::connection_hdl hdl;
  std::mutex m;
  std::condition_variable cv;
  std::vector<json> msgs;
  std::atomic<bool> open{false};
  explicit Conn(int port) {
    c.clear_access_channels(websocketpp::log::alevel::all);
    c.clear_error_channels(websocketpp::log::elevel::all);
    c.init_asio();
    c.set_open_handler([this](websocketpp::connection_hdl) { open = true; cv.notify_all(); });
    c.set_message_handler([this](websocketpp::connection_hdl, Client::message_ptr p) {
      std::lock_guard<std::mutex> l(m);
      msgs.push_back(json::parse(p->get_payload(), nullptr, false));
      cv.notify_all();
    });
    websocketpp::lib::error_code ec;
    auto con = c.get_connection("ws://127.0.0.1:" + std::to_string(port) + "/ws", ec);
    if (ec) throw std::runtime_error("cannot connect: " + ec.message());
    hdl = con->get_handle();
    c.connect(con);
    io = std::thread([this] { c.run(); });
    std::unique_lock<std::mutex> l(m);
    if (!cv.wait_for(l, std::chrono::seconds(5), [this] { return open.load(); })) throw std::runtime_error("the viewer's WebSocket does not open");
  }
  ~Conn() {
    websocketpp::lib::error_code ec;
    c.close(hdl, websocketpp::close::status::normal, "", ec);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    c.stop();
    io.join();
  }
  void send(const json& j) {
    websocketpp::lib::error_code ec;
    c.send(hdl, j.dump(), websocketpp::frame::opcode::text, ec);
  }
  // The first message (from index `from` on) for which pred holds.
  template <class P>
  json wait_for(P pred, double s, std::size_t from = 0) {
    std::unique_lock<std::mutex> l(m);
    json found;
    cv.wait_for(l, std::chrono::duration<double>(s), [&] {
      for (std::size_t i = from; i < msgs.size(); ++i)
        if (pred(msgs[i])) return found = msgs[i], true;
      return false;
    });
    return found;
  }
};

Transform mat16(const json& a) {
  Transform X = Transform::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) X.matrix()(r, c) = a[r * 4 + c].get<double>();
  return X;
}

int failures = 0;
void check(bool ok, const std::string& what) {
  std::printf("%s: %s\n", ok ? "ok" : "FAILED", what.c_str());
  if (!ok) ++failures;
}

// Pixels of a colour class within r pixels of px.
int count_near(const cv::Mat& img, const Vec2& px, int r, const std::function<bool(int, int, int)>& is) {
  int n = 0;
  for (int y = static_cast<int>(px.y()) - r; y <= static_cast<int>(px.y()) + r; ++y)
    for (int x = static_cast<int>(px.x()) - r; x <= static_cast<int>(px.x()) + r; ++x) {
      if (x < 0 || y < 0 || x >= img.cols || y >= img.rows) continue;
      const cv::Vec3b b = img.at<cv::Vec3b>(y, x);
      n += is(b[2], b[1], b[0]) ? 1 : 0;
    }
  return n;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("A test client of vgrip view");
  int port = 7070, width = 940, height = 676;
  double frames_s = 0, seek = -1, min_fps = 28;
  std::string shot, expect = "holding", report;
  double tol_mm = 0.1, tol_deg = 0.05;
  bool bus_cell = false;
  app.add_option("--port", port)->required();
  app.add_flag("--bus-cell", bus_cell, "the viewer runs without --cell: the cell with its belt and both cameras must come from the planner's cell_t");
  app.add_option("--frames", frames_s, "count the scene frames of this many seconds while the log plays");
  app.add_option("--min-fps", min_fps, "--frames: the least frame rate that passes");
  app.add_option("--seek", seek, "the time of the screenshot");
  app.add_option("--shot", shot, "the browser's screenshot of ?t=SEEK&view=overview");
  app.add_option("--expect", expect, "what the screenshot shows: the arm holding a part, or the predicted path")
      ->check(CLI::IsMember({"holding", "path"}));
  app.add_option("--report", report, "the recorded demo's report.json: its grasps against the viewer's");
  app.add_option("--tolerance-mm", tol_mm, "--report: the viewer's grasp error may differ from the demo's by the teaching's bias and this");
  app.add_option("--tolerance-deg", tol_deg, "--report: likewise in degrees");
  app.add_option("--width", width, "the 3D view's width in the screenshot");
  app.add_option("--height", height, "the 3D view's height in the screenshot");
  CLI11_PARSE(app, argc, argv);
  try {
    Conn conn(port);
    const json cell = conn.wait_for([](const json& j) { return j.is_object() && j.value("type", "") == "cell"; }, 5);
    check(cell.is_object(), "the cell comes first");
    if (bus_cell) {
      const json c = conn.wait_for([](const json& j) { return j.is_object() && j.value("type", "") == "cell" && j.contains("belt"); }, 5);
      check(c.is_object() && c["cameras"].size() == 2 && c.contains("X_WGa"),
            "the planner's cell_t gives the belt, both cameras and the taught grip");
    }
    if (frames_s > 0) {
      conn.send({{"type", "control"}, {"op", "seek"}, {"value", 0.0}});
      conn.send({{"type", "control"}, {"op", "play"}});
      std::this_thread::sleep_for(std::chrono::milliseconds(300));
      std::size_t n0;
      {
        std::lock_guard<std::mutex> l(conn.m);
        n0 = conn.msgs.size();
      }
      std::this_thread::sleep_for(std::chrono::duration<double>(frames_s));
      int scenes = 0;
      double t_first = -1, t_last = -1;
      {
        std::lock_guard<std::mutex> l(conn.m);
        for (std::size_t i = n0; i < conn.msgs.size(); ++i)
          if (conn.msgs[i].is_object() && conn.msgs[i].value("type", "") == "scene") {
            ++scenes;
            if (t_first < 0) t_first = conn.msgs[i]["t"];
            t_last = conn.msgs[i]["t"];
          }
      }
      const double fps = scenes / frames_s;
      std::printf("frames: %d scene frames in %.1f s: %.1f per second; log time %.2f .. %.2f s\n", scenes, frames_s, fps, t_first, t_last);
      check(fps >= min_fps, "at least " + std::to_string(min_fps).substr(0, 4) + " scene frames per second (the viewer sends 30)");
      check(t_last > t_first, "the log plays");
    }
    if (seek >= 0) {
      conn.send({{"type", "control"}, {"op", "pause"}});
      conn.send({{"type", "control"}, {"op", "seek"}, {"value", seek}});
      const json f = conn.wait_for(
          [&](const json& j) { return j.is_object() && j.value("type", "") == "scene" && std::abs(j["t"].get<double>() - seek) < 1e-6; }, 5);
      check(f.is_object() && f.contains("arm") && f.contains("truth"), "a scene at the seek time with the arm and the truth");
      if (!f.is_object() || !f.contains("arm") || !f.contains("truth")) return 1;
      if (!report.empty()) {
        // The demo scores each closing against the taught grip on the part's true pose at teaching; the
        // viewer against the grip the cell was taught (the part as vision saw it): two targets as far apart
        // as the tracker's bias at teaching, so the scores differ by at most that, and by what the jaws do to
        // the part in the last truth's 33 ms before the closing (the viewer carries that truth on).
        std::ifstream in(report);
        const json r = json::parse(in, nullptr, false);
        check(r.is_object() && r.contains("outcomes") && r.contains("teach_bias_mm"), "the report reads");
        const double bias_mm = r.value("teach_bias_mm", 0.0), bias_deg = r.value("teach_bias_deg", 0.0);
        std::printf("teaching's bias: %.3f mm / %.3f deg\n", bias_mm, bias_deg);
        std::vector<json> theirs;
        for (const json& o : r.value("outcomes", json::array()))
          if (o.value("t_grasp_s", 1e9) <= seek) theirs.push_back(o);
        const json& ours = f["grasps"];
        check(!theirs.empty() && ours.size() == theirs.size(), "the viewer scored as many closings up to the seek time as the demo (" +
                                                                 std::to_string(ours.size()) + " and " + std::to_string(theirs.size()) + ")");
        for (std::size_t i = 0; i < std::min(ours.size(), theirs.size()); ++i) {
          const json &a = ours[i], &b = theirs[i];
          const bool scored = a.contains("mm");
          std::printf("grasp %zu: part %d, viewer %.3f mm / %.3f deg, demo %.3f mm / %.3f deg\n", i + 1, a["part"].get<int>(),
                      scored ? a["mm"].get<double>() : -1.0, scored ? a["deg"].get<double>() : -1.0, b["grasp_error_mm"].get<double>(),
                      b["grasp_error_deg"].get<double>());
          check(scored && a["part"] == b["part"] && a["held"] == b["grasped"], "the same part, held alike");
          check(scored && std::abs(a["mm"].get<double>() - b["grasp_error_mm"].get<double>()) <= bias_mm + tol_mm &&
                    std::abs(a["deg"].get<double>() - b["grasp_error_deg"].get<double>()) <= bias_deg + tol_deg,
                "the viewer's grasp error agrees with the demo's to the teaching's bias");
        }
      }
      // The plots' history of the half minute before the seek time comes with it.
      const json hist = conn.wait_for(
          [&](const json& j) { return j.is_object() && j.value("type", "") == "history" && std::abs(j["t"].get<double>() - seek) < 1e-6; }, 5);
      check(hist.is_object() && hist["tracked"].size() >= 10 && hist["target"].size() >= 10,
            "the plots' history before the seek time (tracked vs true, TCP to target: 10 samples or more)");
      if (hist.is_object())
        std::printf("history: %zu tracked, %zu predicted, %zu target, %zu latency samples\n", hist["tracked"].size(), hist["predicted"].size(),
                    hist["target"].size(), hist["latency"].size());
      if (expect == "holding") check(f["arm"]["holding"].get<bool>(), "the arm holds a part then");
      else check(f.contains("grip") && !f["grip"]["path"].empty(), "the planner's predicted path is in the scene then");
      const json picture = conn.wait_for([](const json& j) { return j.is_object() && j.value("type", "") == "image"; }, 5);
      check(picture.is_object() && picture["width"].get<int>() > 0 && !picture["gray_b64"].get<std::string>().empty(),
            "a camera picture for the frusta");
      const cv::Mat img = cv::imread(shot, cv::IMREAD_COLOR);
      check(!img.empty(), "the screenshot reads");
      if (img.empty()) return 1;
      const view::ViewPreset v = view::view_presets({})[0];
      // Not blank: a good share of the 3D view differs from the background (#1b1d22).
      int drawn = 0;
      for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
          const cv::Vec3b b = img.at<cv::Vec3b>(y, x);
          drawn += (std::abs(b[2] - 0x1b) + std::abs(b[1] - 0x1d) + std::abs(b[0] - 0x22)) > 30 ? 1 : 0;
        }
      std::printf("drawn: %.1f %% of the 3D view\n", 100.0 * drawn / (width * height));
      check(drawn > width * height / 20, "the canvas is not blank (over 5 % drawn)");
      if (expect == "path") {
        // The far end of the path, where the part will be in a second: cyan (0x00d0ff), a line.
        const json& path = f["grip"]["path"];
        const json& end = path[path.size() - 1];
        const auto px = view::project_preset(v, width, height, Vec3(end[0], end[1], end[2]));
        const auto cyan = [](int r, int g, int b) { return r < 110 && g > 140 && b > 170; };
        const int n = px ? count_near(img, *px, 3, cyan) : 0;
        std::printf("the path's far end: projected at (%.0f, %.0f), %d of 49 pixels cyan\n", px ? px->x() : -1, px ? px->y() : -1, n);
        check(n >= 3, "the predicted path is drawn where the preset projects it");
        // The plots beside the view drew the history: the tracked (green, 0x00cc44) and predicted (cyan)
        // part against the truth.
        int green = 0, cyan_plot = 0;
        for (int y = 0; y < img.rows; ++y)
          for (int x = width + 10; x < img.cols; ++x) {
            const cv::Vec3b b = img.at<cv::Vec3b>(y, x);
            green += b[2] < 60 && b[1] > 150 && b[0] < 110 ? 1 : 0;
            cyan_plot += b[2] < 60 && b[1] > 150 && b[0] > 200 ? 1 : 0;
          }
        std::printf("plots: %d green and %d cyan pixels in the side panel\n", green, cyan_plot);
        check(green >= 20 && cyan_plot >= 20, "the plots show the tracked and the predicted part against the truth");
        return failures ? 1 : 0;
      }
      const auto orange = [](int r, int g, int b) { return r > 180 && g > 90 && g < 220 && b < 90 && r > g + 30; };
      const auto blue = [](int r, int g, int b) { return b > 120 && b > r + 50 && b > g + 20; };
      const json& p = f["arm"]["points"];
      const auto pt = [&](int i) { return Vec3(p[i][0], p[i][1], p[i][2]); };
      for (const auto& [name, a, b] : {std::tuple{"upper arm", 2, 3}, std::tuple{"forearm", 4, 5}}) {
        const auto px = view::project_preset(v, width, height, 0.5 * (pt(a) + pt(b)));
        const int n = px ? count_near(img, *px, 3, orange) : 0;
        std::printf("%s: projected at (%.0f, %.0f), %d of 49 pixels orange\n", name, px ? px->x() : -1, px ? px->y() : -1, n);
        check(n >= 25, std::string("the ") + name + " is orange where the preset projects it");
      }
      // The true part nearest the TCP (the one held), its centre.
      const Vec3 tcp = pt(8);
      Vec3 best = Vec3::Zero();
      double d = 1e9;
      for (const auto& part : f["truth"]["parts"]) {
        const Vec3 c = mat16(part["X_RW"]).translation();
        if ((c - tcp).norm() < d) d = (c - tcp).norm(), best = c;
      }
      check(d < 0.2, "a true part at the TCP");
      const auto px = view::project_preset(v, width, height, best);
      const int n = px ? count_near(img, *px, 4, blue) : 0;
      std::printf("held part: projected at (%.0f, %.0f), %d of 81 pixels steel blue\n", px ? px->x() : -1, px ? px->y() : -1, n);
      check(n >= 8, "the held part is drawn where the preset projects it");
      // The grasp plot beside the view: its dots are steel blue (held), each 6x6 pixels, in the side panel's top.
      int dots = 0;
      for (int y = 0; y < std::min(img.rows, 240); ++y)
        for (int x = width + 10; x < img.cols; ++x) {
          const cv::Vec3b b = img.at<cv::Vec3b>(y, x);
          dots += std::abs(b[2] - 0x3c) + std::abs(b[1] - 0x78) + std::abs(b[0] - 0xd8) < 40 ? 1 : 0;
        }
      std::printf("grasp plot: %d steel blue pixels in the side panel's top\n", dots);
      check(dots >= 24, "the grasp plot shows the part held (a dot of 6x6 pixels)");
      // And a place where nothing is: the top-left corner of the view is background or grid.
      check(count_near(img, Vec2(30, height - 30), 3, orange) == 0 && count_near(img, Vec2(30, height - 30), 3, blue) == 0,
            "no arm or part colour where the cell is not");
    }
  } catch (const std::exception& e) {
    std::printf("FAILED: %s\n", e.what());
    return 1;
  }
  return failures ? 1 : 0;
}
