#include "vgrip/bench/lcm_bench.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <thread>

#include "vgrip/msgs/convert.hpp"

namespace vgrip::bench {

namespace {

using Clock = std::chrono::steady_clock;

features_t features_sample(int n) {
  features_t f{};
  f.num_features = n;
  f.features.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) f.features[i].id = i, f.features[i].p_C1[2] = 0.4;
  for (int i = 0; i < 16; i += 5) f.X_RF[i] = 1.0;  // identity
  f.quality = 1;
  return f;
}

stereo_image_t stereo_sample() {
  stereo_image_t s{};
  for (int i = 0; i < 16; ++i) s.X_RF[i] = (i % 5 == 0) ? 1.0 : 0.0;
  for (image_t* im : {&s.c1, &s.c2}) {
    im->width = 640;
    im->height = 480;
    im->stride = 640;
    im->pixel_format = image_t::PIXEL_MONO8;
    im->size = 640 * 480;
    im->data.assign(640 * 480, 0x55);
  }
  return s;
}

double pct(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * (v.size() - 1))];
}

struct Row {
  std::string what;
  std::size_t bytes;
  std::vector<double> us;
  double seconds = 0;
  int lost = 0;
};

// memq: one instance; publish then handle: encode, copy, wire check, decode, validate, dispatch.
template <class T>
Row memq_round(const T& msg, int count, const char* what) {
  lcm::LCM lcm("memq://");
  Row row{what, msgs::encode(msg).size(), {}};
  Clock::time_point t0;
  int got = 0;
  struct H {
    Row* row;
    Clock::time_point* t0;
    int* got;
    static void on(const lcm_recv_buf_t* rb, const char*, void* self) {
      H* h = static_cast<H*>(self);
      T m;
      if (msgs::decode(rb->data, static_cast<int>(rb->data_size), m, {}) == msgs::Reject::None) {
        h->row->us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - *h->t0).count());
        ++*h->got;
      }
    }
  } h{&row, &t0, &got};
  // The C API: LCM 1.3's C++ untyped subscriptions misroute their callback under UBSan (see nodes/inbox.hpp).
  lcm_subscribe(lcm.getUnderlyingLCM(), "BENCH", &H::on, &h);
  const auto start = Clock::now();
  for (int i = 0; i < count; ++i) {
    t0 = Clock::now();
    msgs::publish(lcm, "BENCH", msg);
    lcm.handleTimeout(100);
  }
  row.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  row.lost = count - got;
  return row;
}

// udpm: ping from this thread, an echo thread with its own LCM instance sends the bytes back.
template <class T>
Row udpm_round(const std::string& url, const T& msg, int count, const char* what) {
  Row row{what, msgs::encode(msg).size(), {}};
  std::atomic<bool> stop{false};
  std::thread echo([&] {
    lcm::LCM e(url);
    struct E {
      static void on(const lcm_recv_buf_t* rb, const char*, void* self) {
        static_cast<lcm::LCM*>(self)->publish("BENCH_PONG", rb->data, rb->data_size);
      }
    };
    lcm_subscribe(e.getUnderlyingLCM(), "BENCH_PING", &E::on, &e);
    while (!stop) e.handleTimeout(20);
  });
  lcm::LCM lcm(url);
  bool back = false;
  struct H {
    static void on(const lcm_recv_buf_t* rb, const char*, void* self) {
      T m;
      *static_cast<bool*>(self) = msgs::decode(rb->data, static_cast<int>(rb->data_size), m, {}) == msgs::Reject::None;
    }
  };
  lcm_subscribe(lcm.getUnderlyingLCM(), "BENCH_PONG", &H::on, &back);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // let the echo subscribe
  const auto start = Clock::now();
  for (int i = 0; i < count; ++i) {
    back = false;
    const auto t0 = Clock::now();
    msgs::publish(lcm, "BENCH_PING", msg);
    while (!back && Clock::now() - t0 < std::chrono::milliseconds(500)) lcm.handleTimeout(100);
    if (back)
      row.us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    else
      ++row.lost;
  }
  row.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  stop = true;
  echo.join();
  return row;
}

}  // namespace

void run_lcm_bench(const LcmBenchOptions& opt) {
  const bool memq = opt.url.rfind("memq", 0) == 0;
  const features_t f = features_sample(50);
  const stereo_image_t s = stereo_sample();
  std::vector<Row> rows;
  if (opt.progress) std::fprintf(stderr, "bench lcm: features_t over %s\n", memq ? "memq" : opt.url.c_str());
  rows.push_back(memq ? memq_round(f, opt.count, "features_t (50 features)")
                      : udpm_round(opt.url, f, opt.count, "features_t (50 features)"));
  if (opt.progress) std::fprintf(stderr, "bench lcm: stereo_image_t 2 x 640x480\n");
  const int n_img = std::max(1, opt.count / 10);
  rows.push_back(memq ? memq_round(s, n_img, "stereo_image_t (2 x 640x480 mono8)")
                      : udpm_round(opt.url, s, n_img, "stereo_image_t (2 x 640x480 mono8)"));
  std::cout << (memq ? "memq (one process; publish, guarded decode, dispatch)"
                     : "round trip over " + opt.url + " (two LCM instances, echo thread)")
            << "\n";
  std::cout << std::left << std::setw(38) << "message" << std::right << std::setw(10) << "bytes" << std::setw(8)
            << "n" << std::setw(7) << "lost" << std::setw(12) << "p50 us" << std::setw(12) << "p99 us" << std::setw(12)
            << "msg/s" << std::setw(10) << "MB/s" << "\n";
  for (const Row& r : rows) {
    const double rate = r.us.size() / r.seconds;
    std::cout << std::left << std::setw(38) << r.what << std::right << std::setw(10) << r.bytes << std::setw(8)
              << r.us.size() << std::setw(7) << r.lost << std::fixed << std::setprecision(1) << std::setw(12)
              << pct(r.us, 0.5) << std::setw(12) << pct(r.us, 0.99) << std::setw(12) << rate << std::setw(10)
              << rate * r.bytes / 1e6 << "\n";
  }
}

void add_lcm_bench(CLI::App& bench, int& exit_code) {
  auto opt = std::make_shared<LcmBenchOptions>();
  CLI::App* c = bench.add_subcommand("lcm", "LCM latency and throughput of features_t and stereo images");
  c->add_option("--lcm-url,--url", opt->url, "memq:// (default) or a udpm URL; run udpm inside a private network namespace "
                                   "(scripts/bench-lcm.sh does)");
  c->add_option("--count", opt->count, "round trips of features_t (a tenth as many images)")->check(CLI::PositiveNumber);
  c->callback([opt, &exit_code] {
    run_lcm_bench(*opt);
    exit_code = 0;
  });
}

}  // namespace vgrip::bench
