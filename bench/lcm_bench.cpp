#include "vgrip/bench/lcm_bench.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <poll.h>
#include <stdexcept>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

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

// udpm between two processes: stereo pairs at a camera's rate for a while, each sent back as it came by
// an echo in a child process (forked before this process has any LCM instance or thread). A pair not
// back within 0.5 s is lost.
struct StreamRow {
  std::size_t bytes = 0;
  int sent = 0;
  std::vector<double> us;  ///< the round trips of the pairs that came back
};

[[noreturn]] void echo_process(const std::string& url, int ready_fd) {
  prctl(PR_SET_PDEATHSIG, SIGTERM);  // never outlives the bench
  lcm::LCM e(url);
  if (!e.good()) _exit(2);
  struct E {
    static void on(const lcm_recv_buf_t* rb, const char*, void* self) {
      static_cast<lcm::LCM*>(self)->publish("BENCH_PAIR_BACK", rb->data, rb->data_size);
    }
  };
  lcm_subscribe(e.getUnderlyingLCM(), "BENCH_PAIR", &E::on, &e);
  const char c = 1;
  if (write(ready_fd, &c, 1) != 1) _exit(2);
  close(ready_fd);
  for (;;) e.handleTimeout(100);
}

StreamRow stream_pairs(const std::string& url, const msgs::BusAuth& auth, double hz, double seconds, bool progress) {
  int ready[2];
  if (pipe(ready) != 0) throw std::runtime_error("bench lcm: pipe failed");
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("bench lcm: fork failed");
  if (pid == 0) {
    close(ready[0]);
    echo_process(url, ready[1]);
  }
  close(ready[1]);
  struct Child {  // stopped and reaped however this returns
    pid_t pid;
    ~Child() {
      kill(pid, SIGTERM);
      waitpid(pid, nullptr, 0);
    }
  } child{pid};
  pollfd pf{ready[0], POLLIN, 0};
  char c = 0;
  const bool up = poll(&pf, 1, 5000) == 1 && read(ready[0], &c, 1) == 1;
  close(ready[0]);
  if (!up) throw std::runtime_error("bench lcm: the echo process did not start on " + url);
  lcm::LCM lcm(url);
  if (!lcm.good()) throw std::runtime_error("bench lcm: cannot open " + url);
  stereo_image_t pair = stereo_sample();
  const int n = static_cast<int>(std::lround(hz * seconds));
  std::vector<Clock::time_point> t_sent(static_cast<std::size_t>(n));
  std::vector<double> back_us(static_cast<std::size_t>(n), -1.0);
  bool warm = false;
  struct H {
    const msgs::BusAuth* auth;
    std::vector<Clock::time_point>* t_sent;
    std::vector<double>* back_us;
    bool* warm;
    static void on(const lcm_recv_buf_t* rb, const char*, void* self) {
      H* h = static_cast<H*>(self);
      stereo_image_t m;
      if (!open_and_decode(*h->auth, "BENCH_PAIR", rb, m)) return;
      if (m.seq < 0) {
        *h->warm = true;
      } else if (m.seq < static_cast<std::int64_t>(h->back_us->size()) && (*h->back_us)[m.seq] < 0) {
        (*h->back_us)[m.seq] = std::chrono::duration<double, std::micro>(Clock::now() - (*h->t_sent)[m.seq]).count();
      }
    }
  } h{&auth, &t_sent, &back_us, &warm};
  lcm_subscribe(lcm.getUnderlyingLCM(), "BENCH_PAIR_BACK", &H::on, &h);
  const auto handle_until = [&](Clock::time_point until) {
    for (auto now = Clock::now(); now < until; now = Clock::now()) {
      const int ms = static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(until - now).count());
      if (lcm.handleTimeout(ms) <= 0 && ms == 0) std::this_thread::sleep_for(std::chrono::microseconds(100));
    }
  };
  // One pair there and back before the clock starts: both ends have joined the group.
  for (int k = 0; k < 40 && !warm; ++k) {
    pair.seq = -1;
    msgs::publish(lcm, auth, "BENCH_PAIR", pair);
    handle_until(Clock::now() + std::chrono::milliseconds(50));
  }
  if (!warm) throw std::runtime_error("bench lcm: no pair came back from the echo process in 2 s over " + url);
  const auto start = Clock::now();
  const auto period = std::chrono::duration<double>(1.0 / hz);
  int said = 0;
  for (int k = 0; k < n; ++k) {
    handle_until(start + std::chrono::duration_cast<Clock::duration>(k * period));
    pair.seq = k;
    t_sent[static_cast<std::size_t>(k)] = Clock::now();
    msgs::publish(lcm, auth, "BENCH_PAIR", pair);
    const int s_now = static_cast<int>(k / hz);
    if (progress && s_now >= said + 10) {
      said = s_now;
      const auto back = std::count_if(back_us.begin(), back_us.begin() + k, [](double x) { return x >= 0; });
      std::fprintf(stderr, "bench lcm: %d of %.0f s, %d pairs sent, %ld back\n", s_now, seconds, k, static_cast<long>(back));
    }
  }
  handle_until(Clock::now() + std::chrono::milliseconds(500));
  StreamRow row;
  row.bytes = auth.seal("BENCH_PAIR", msgs::encode(pair)).size();
  row.sent = n;
  for (double us : back_us)
    if (us >= 0 && us <= 500000) row.us.push_back(us);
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

void run_lcm_stream(const LcmBenchOptions& opt) {
  if (opt.url.rfind("udpm", 0) != 0) throw std::invalid_argument("--stream-s needs a udpm:// URL (two processes)");
  const msgs::BusAuth sealed({msgs::CellKey::random()});
  if (opt.progress)
    std::fprintf(stderr, "bench lcm: signed stereo pairs at %.0f Hz for %.0f s over %s, an echo process sending each back\n",
                 opt.stream_hz, opt.stream_s, opt.url.c_str());
  const StreamRow r = stream_pairs(opt.url, sealed, opt.stream_hz, opt.stream_s, opt.progress);
  const int lost = r.sent - static_cast<int>(r.us.size());
  std::cout << "stereo pairs (2 x 640x480 mono8, signed) at " << opt.stream_hz << " Hz for " << opt.stream_s << " s over "
            << opt.url << ", between two processes\n"
            << std::left << std::setw(10) << "bytes" << std::right << std::setw(8) << "sent" << std::setw(8) << "back"
            << std::setw(7) << "lost" << std::setw(12) << "p50 us" << std::setw(12) << "p99 us" << std::setw(12) << "max us"
            << std::setw(14) << "MB/s one way" << "\n"
            << std::left << std::setw(10) << r.bytes << std::right << std::setw(8) << r.sent << std::setw(8) << r.us.size()
            << std::setw(7) << lost << std::fixed << std::setprecision(1) << std::setw(12) << pct(r.us, 0.5) << std::setw(12)
            << pct(r.us, 0.99) << std::setw(12) << pct(r.us, 1.0) << std::setw(14) << opt.stream_hz * r.bytes / 1e6 << "\n";
}

void run_lcm_bench(const LcmBenchOptions& opt) {
  if (opt.stream_s > 0) return run_lcm_stream(opt);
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
  c->add_option("--stream-s", opt->stream_s, "instead: signed stereo pairs at --stream-hz for this long over the udpm URL, "
                                             "each sent back by a second process; round trips and pairs lost")
      ->check(CLI::Range(0.0, 3600.0));
  c->add_option("--stream-hz", opt->stream_hz, "the pairs' rate with --stream-s")->check(CLI::Range(1.0, 240.0));
  c->callback([opt, &exit_code] {
    try {
      run_lcm_bench(*opt);
      exit_code = 0;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "bench lcm: %s\n", e.what());
      exit_code = 1;
    }
  });
}

}  // namespace vgrip::bench
