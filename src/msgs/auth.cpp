#include "vgrip/msgs/auth.hpp"

#include <fcntl.h>
#include <openssl/core_names.h>
#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/params.h>
#include <openssl/rand.h>
#include <openssl/sha.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>
#include <mutex>

#include <spdlog/spdlog.h>

namespace vgrip::msgs {

namespace {

constexpr std::uint8_t kMagic[8] = {'V', 'G', 'R', 'I', 'P', 'A', 'U', '1'};
using Tag = std::array<std::uint8_t, kAuthTagBytes>;

EVP_MAC* hmac() {
  static EVP_MAC* const mac = EVP_MAC_fetch(nullptr, "HMAC", nullptr);
  if (!mac) throw std::runtime_error("OpenSSL: no HMAC");
  return mac;
}

/// HMAC-SHA256(key, channel || NUL || encoding).
Tag tag_of(const CellKey& key, const std::string& channel, const std::uint8_t* enc, std::size_t n) {
  std::unique_ptr<EVP_MAC_CTX, decltype(&EVP_MAC_CTX_free)> ctx(EVP_MAC_CTX_new(hmac()), &EVP_MAC_CTX_free);
  char digest[] = "SHA256";
  const OSSL_PARAM params[] = {OSSL_PARAM_construct_utf8_string(OSSL_MAC_PARAM_DIGEST, digest, 0), OSSL_PARAM_construct_end()};
  const std::uint8_t nul = 0;
  Tag t{};
  std::size_t len = 0;
  if (!ctx || !EVP_MAC_init(ctx.get(), key.bytes().data(), key.bytes().size(), params) ||
      !EVP_MAC_update(ctx.get(), reinterpret_cast<const std::uint8_t*>(channel.data()), channel.size()) ||
      !EVP_MAC_update(ctx.get(), &nul, 1) || !EVP_MAC_update(ctx.get(), enc, n) ||
      !EVP_MAC_final(ctx.get(), t.data(), &len, t.size()) || len != t.size())
    throw std::runtime_error("OpenSSL HMAC-SHA256 failed");
  return t;
}

std::string mode_text(mode_t m) {
  char s[8];
  std::snprintf(s, sizeof s, "%04o", static_cast<unsigned>(m & 07777));
  return s;
}

}  // namespace

std::string to_hex(const KeyId& id) {
  static const char* const d = "0123456789abcdef";
  std::string s;
  for (std::uint8_t b : id) {
    s += d[b >> 4];
    s += d[b & 15];
  }
  return s;
}

CellKey::CellKey(std::vector<std::uint8_t> secret) : secret_(std::move(secret)) {
  if (static_cast<int>(secret_.size()) < kMinKeyBytes)
    throw std::invalid_argument("cell key of " + std::to_string(secret_.size()) + " bytes: at least " +
                                std::to_string(kMinKeyBytes) + " needed");
  const char label[] = "vgrip key id";
  std::vector<std::uint8_t> in(label, label + sizeof label);
  in.insert(in.end(), secret_.begin(), secret_.end());
  std::uint8_t h[SHA256_DIGEST_LENGTH];
  SHA256(in.data(), in.size(), h);
  OPENSSL_cleanse(in.data(), in.size());
  std::memcpy(id_.data(), h, id_.size());
}

CellKey CellKey::from_file(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw KeyFileError("key file " + path + ": " + std::strerror(errno));
  if (!S_ISREG(st.st_mode)) throw KeyFileError("key file " + path + " is not a regular file");
  if ((st.st_mode & 077) != 0)
    throw KeyFileError("key file " + path + " has mode " + mode_text(st.st_mode) +
                       ": others than its owner may read it; chmod 600 it (0600 or stricter)");
  std::ifstream f(path, std::ios::binary);
  if (!f) throw KeyFileError("cannot read key file " + path);
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (static_cast<int>(bytes.size()) < kMinKeyBytes)
    throw KeyFileError("key file " + path + " holds " + std::to_string(bytes.size()) + " bytes: at least " +
                       std::to_string(kMinKeyBytes) + " needed (vgrip keygen FILE makes one)");
  return CellKey(std::move(bytes));
}

CellKey CellKey::random() {
  std::vector<std::uint8_t> b(kMinKeyBytes);
  if (RAND_bytes(b.data(), static_cast<int>(b.size())) != 1) throw std::runtime_error("OpenSSL RAND_bytes failed");
  return CellKey(std::move(b));
}

void CellKey::write_new_file(const std::string& path) {
  const CellKey k = random();
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0) throw KeyFileError("cannot create key file " + path + ": " + std::strerror(errno));
  const ssize_t n = ::write(fd, k.bytes().data(), k.bytes().size());
  const int closed = ::close(fd);
  if (n != static_cast<ssize_t>(k.bytes().size()) || closed != 0) throw KeyFileError("cannot write key file " + path);
}

struct BusAuth::Keys {
  mutable std::mutex m;
  std::shared_ptr<const std::vector<CellKey>> list = std::make_shared<std::vector<CellKey>>();
  std::shared_ptr<const std::vector<CellKey>> get() const {
    std::lock_guard<std::mutex> l(m);
    return list;
  }
};

BusAuth::BusAuth() : keys_(std::make_shared<Keys>()) {}

BusAuth::BusAuth(std::vector<CellKey> keys) : BusAuth() { set_keys(std::move(keys)); }

bool BusAuth::secure() const { return !keys_->get()->empty(); }

void BusAuth::set_keys(std::vector<CellKey> keys) {
  auto l = std::make_shared<const std::vector<CellKey>>(std::move(keys));
  std::lock_guard<std::mutex> g(keys_->m);
  keys_->list = std::move(l);
}

std::vector<KeyId> BusAuth::key_ids() const {
  std::vector<KeyId> ids;
  for (const CellKey& k : *keys_->get()) ids.push_back(k.id());
  return ids;
}

std::vector<std::uint8_t> BusAuth::seal(const std::string& channel, std::vector<std::uint8_t> enc) const {
  const auto keys = keys_->get();
  if (keys->empty()) return enc;
  const CellKey& k = keys->front();
  const Tag t = tag_of(k, channel, enc.data(), enc.size());
  enc.insert(enc.end(), k.id().begin(), k.id().end());
  enc.insert(enc.end(), t.begin(), t.end());
  enc.insert(enc.end(), std::begin(kMagic), std::end(kMagic));
  return enc;
}

bool has_seal(const void* data, int size) {
  return size >= kSealBytes && std::memcmp(static_cast<const std::uint8_t*>(data) + size - 8, kMagic, 8) == 0;
}

Reject BusAuth::open(const std::string& channel, const void* data, int size, int* encoding_size, std::string* detail) const {
  const auto keys = keys_->get();
  const bool sealed = has_seal(data, size);
  *encoding_size = sealed ? size - kSealBytes : size;
  if (keys->empty()) return Reject::None;  // insecure: taken as it is, a seal set aside unchecked
  if (!sealed) {
    *detail = "unsigned message (this node holds the cell's key)";
    return Reject::Unsigned;
  }
  const auto* p = static_cast<const std::uint8_t*>(data);
  KeyId id;
  std::memcpy(id.data(), p + *encoding_size, id.size());
  for (const CellKey& k : *keys) {
    if (k.id() != id) continue;
    const Tag t = tag_of(k, channel, p, static_cast<std::size_t>(*encoding_size));
    if (CRYPTO_memcmp(t.data(), p + *encoding_size + kKeyIdBytes, t.size()) == 0) return Reject::None;
    *detail = "authentication tag does not verify under key " + to_hex(id);
    return Reject::Unauthenticated;
  }
  *detail = "signed with key " + to_hex(id) + ", not one this node holds";
  return Reject::UnknownKey;
}

}  // namespace vgrip::msgs

namespace vgrip::msgs {

namespace {
std::optional<CellKey> read_key_if_there(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0 && errno == ENOENT) return std::nullopt;
  return CellKey::from_file(path);
}
}  // namespace

KeyFileWatch::KeyFileWatch(std::string path, BusAuth auth, double overlap_s)
    : path_(std::move(path)), auth_(std::move(auth)), overlap_s_(overlap_s) {
  current_ = CellKey::from_file(path_);
  next_ = read_key_if_there(path_ + ".next");
  apply(0);
}

void KeyFileWatch::apply(double steady_s) {
  std::vector<CellKey> keys{*current_};
  if (next_ && next_->id() != current_->id()) keys.push_back(*next_);
  if (old_ && steady_s < old_until_s_ && old_->id() != current_->id()) keys.push_back(*old_);
  auth_.set_keys(std::move(keys));
}

void KeyFileWatch::poll(double steady_s) {
  if (steady_s < next_look_s_) return;
  next_look_s_ = steady_s + 1.0;
  try {
    const CellKey now = CellKey::from_file(path_);
    std::optional<CellKey> next = read_key_if_there(path_ + ".next");
    const bool changed = now.id() != current_->id();
    const bool next_changed = (next.has_value() != next_.has_value()) || (next && next->id() != next_->id());
    const bool old_expired = old_ && steady_s >= old_until_s_;
    if (changed) {
      spdlog::warn("key file {}: new key {} signs from now on; the old one, {}, is accepted for {:.0f} s more", path_,
                   to_hex(now.id()), to_hex(current_->id()), overlap_s_);
      old_ = current_;
      old_until_s_ = steady_s + overlap_s_;
      current_ = now;
    }
    if (next_changed && next && next->id() != current_->id())
      spdlog::warn("key file {}.next: key {} is accepted as well (not yet used to sign)", path_, to_hex(next->id()));
    next_ = std::move(next);
    if (old_expired) {
      spdlog::warn("key file {}: the old key {} is no longer accepted", path_, to_hex(old_->id()));
      old_.reset();
    }
    if (changed || next_changed || old_expired) apply(steady_s);
  } catch (const std::exception& e) {
    spdlog::error("key file {}: {}; the keys stay as they are", path_, e.what());
  }
}

std::string KeyFileWatch::summary() const {
  std::string s = "key " + to_hex(current_->id());
  if (next_ && next_->id() != current_->id()) s += ", accepting also the next " + to_hex(next_->id());
  if (old_) s += ", accepting also the old " + to_hex(old_->id());
  return s;
}

}  // namespace vgrip::msgs
