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
bool open_and_decode(const msgs::BusAuth& auth, const char* channel, const lcm_recv_buf_t* rb, T& m) {
  int n = 0;
  std::string detail;
  return auth.open(channel, rb->data, static_cast<int>(rb->data_size), &n, &detail) == msgs::Reject::None &&
         msgs::decode(rb->data, n, m, {}) == msgs::Reject::None;
}

template <class T>
Row memq_round(const msgs::BusAuth& auth, const T& msg, int count, const std::string& what) {
  lcm::LCM lcm("memq://");
  Row row{what, auth.seal("BENCH", msgs::encode(msg)).size(), {}};
  Clock::time_point t0;
  int got = 0;
  struct H {
    Row* row;
    Clock::time_point* t0;
    int* got;
    const msgs::BusAuth* auth;
    static void on(const lcm_recv_buf_t* rb, const char*, void* self) {
      H* h = static_cast<H*>(self);
      T m;
      if (open_and_decode(*h->auth, "BENCH", rb, m)) {
        h->row->us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - *h->t0).count());
        ++*h->got;
      }
    }
  } h{&row, &t0, &got, &auth};
  // The C API: LCM 1.3's C++ untyped subscriptions misroute their callback under UBSan (see nodes/inbox.hpp).
  lcm_subscribe(lcm.getUnderlyingLCM(), "BENCH", &H::on, &h);
  const auto start = Clock::now();
  for (int i = 0; i < count; ++i) {
    t0 = Clock::now();
    msgs::publish(lcm, auth, "BENCH", msg);
    lcm.handleTimeout(100);
  }
  row.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  row.lost = count - got;
  return row;
}

// udpm: ping from this thread, an echo thread with its own LCM instance sends the bytes back.
template <class T>
Row udpm_round(const std::string& url, const msgs::BusAuth& auth, const T& msg, int count, const std::string& what) {
  Row row{what, auth.seal("BENCH_PING", msgs::encode(msg)).size(), {}};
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
  // The echo sends the sealed bytes back as they came, so the tag was made for BENCH_PING.
  struct H {
    bool back = false;
    const msgs::BusAuth* auth;
    static void on(const lcm_recv_buf_t* rb, const char*, void* self) {
      H* h = static_cast<H*>(self);
      T m;
      h->back = open_and_decode(*h->auth, "BENCH_PING", rb, m);
    }
  } h{false, &auth};
  bool& back = h.back;
  lcm_subscribe(lcm.getUnderlyingLCM(), "BENCH_PONG", &H::on, &h);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // let the echo subscribe
  const auto start = Clock::now();
  for (int i = 0; i < count; ++i) {
    back = false;
    const auto t0 = Clock::now();
    msgs::publish(lcm, auth, "BENCH_PING", msg);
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

arm_status_t status_sample() {
  arm_status_t m{};
  for (int i = 0; i < 16; i += 5) m.X_RF[i] = 1.0;
  m.command_seq = -1;
  return m;
}

arm_command_t command_sample() {
  arm_command_t m{};
  for (int i = 0; i < 16; i += 5) m.X_RG[i] = 1.0;
  m.max_joint_speed_frac = 0.5;
  m.features_seq = -1;
  return m;
}

struct CryptoRow {
  std::string what;
  std::size_t bytes = 0;
  double encode_us = 0, decode_us = 0, seal_us = 0, open_us = 0;
};

template <class F>
double mean_us(int n, F&& f) {
  const auto t0 = Clock::now();
  for (int i = 0; i < n; ++i) f();
  return std::chrono::duration<double, std::micro>(Clock::now() - t0).count() / n;
}

// Per message: LCM encoding and the guarded decode (wire check, decode, validate) next to sealing and
// opening (HMAC-SHA256 over channel and encoding), all in this thread.
template <class T>
CryptoRow crypto_row(const msgs::BusAuth& auth, const T& msg, int n, const std::string& what) {
  CryptoRow r;
  r.what = what;
  const std::vector<std::uint8_t> enc = msgs::encode(msg);
  const std::vector<std::uint8_t> sealed = auth.seal("BENCH", enc);
  r.bytes = enc.size();
  volatile std::size_t sink = 0;
  r.encode_us = mean_us(n, [&] { sink = sink + msgs::encode(msg).size(); });
  T m;
  r.decode_us = mean_us(n, [&] { sink = sink + (msgs::decode(enc.data(), static_cast<int>(enc.size()), m, {}) == msgs::Reject::None); });
  r.seal_us = mean_us(n, [&] { sink = sink + auth.seal("BENCH", enc).size(); });
  r.open_us = mean_us(n, [&] {
    int k = 0;
    std::string d;
    sink = sink + (auth.open("BENCH", sealed.data(), static_cast<int>(sealed.size()), &k, &d) == msgs::Reject::None);
  });
  return r;
}

void print_crypto(const std::vector<CryptoRow>& rows) {
  std::cout << "cost of authentication per message (one thread; HMAC-SHA256 seal = 48 bytes)\n"
            << std::left << std::setw(38) << "message" << std::right << std::setw(10) << "bytes" << std::setw(11) << "encode us"
            << std::setw(11) << "decode us" << std::setw(10) << "seal us" << std::setw(10) << "open us" << std::setw(14)
            << "signed/plain" << "\n";
  for (const CryptoRow& r : rows)
    std::cout << std::left << std::setw(38) << r.what << std::right << std::setw(10) << r.bytes << std::fixed
              << std::setprecision(2) << std::setw(11) << r.encode_us << std::setw(11) << r.decode_us << std::setw(10)
              << r.seal_us << std::setw(10) << r.open_us << std::setw(14)
              << (r.encode_us + r.decode_us + r.seal_us + r.open_us) / (r.encode_us + r.decode_us) << "\n";
}

}  // namespace

void run_lcm_bench(const LcmBenchOptions& opt) {
  const bool memq = opt.url.rfind("memq", 0) == 0;
  const features_t f = features_sample(50);
  const stereo_image_t s = stereo_sample();
  const msgs::BusAuth plain, sealed({msgs::CellKey::random()});
  if (opt.progress) std::fprintf(stderr, "bench lcm: cost of sealing and opening\n");
  const int nc = std::max(10, opt.count);
  print_crypto({crypto_row(sealed, f, nc, "features_t (50 features)"), crypto_row(sealed, status_sample(), nc, "arm_status_t"),
                crypto_row(sealed, command_sample(), nc, "arm_command_t"),
                crypto_row(sealed, s, std::max(10, nc / 20), "stereo_image_t (2 x 640x480 mono8)")});
  std::vector<Row> rows;
  const int n_img = std::max(1, opt.count / 10);
  for (const msgs::BusAuth* auth : {&plain, &sealed}) {
    const std::string tag = auth->secure() ? ", signed" : "";
    if (opt.progress) std::fprintf(stderr, "bench lcm: features_t over %s%s\n", memq ? "memq" : opt.url.c_str(), tag.c_str());
    rows.push_back(memq ? memq_round(*auth, f, opt.count, "features_t (50 features)" + tag)
                        : udpm_round(opt.url, *auth, f, opt.count, "features_t (50 features)" + tag));
    if (opt.progress) std::fprintf(stderr, "bench lcm: stereo_image_t 2 x 640x480%s\n", tag.c_str());
    rows.push_back(memq ? memq_round(*auth, s, n_img, "stereo_image_t (2 x 640x480)" + tag)
                        : udpm_round(opt.url, *auth, s, n_img, "stereo_image_t (2 x 640x480)" + tag));
  }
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
