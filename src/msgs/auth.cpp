#include "vgrip/msgs/auth.hpp"

#include <fcntl.h>
#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/hmac.h>
#include <openssl/rand.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>

namespace vgrip::msgs {

namespace {

std::vector<std::uint8_t> tag_of(arm_command_t m, const CommandKey& key) {
  m.auth_size = kAuthTagBytes;
  m.auth.assign(kAuthTagBytes, 0);
  std::vector<std::uint8_t> buf(static_cast<std::size_t>(m.getEncodedSize()));
  if (m.encode(buf.data(), 0, static_cast<int>(buf.size())) != static_cast<int>(buf.size()))
    throw std::invalid_argument("arm_command_t: cannot encode the command to sign it");
  std::vector<std::uint8_t> tag(EVP_MAX_MD_SIZE);
  unsigned int n = 0;
  if (!HMAC(EVP_sha256(), key.bytes().data(), static_cast<int>(key.bytes().size()), buf.data(), buf.size(), tag.data(), &n) ||
      n != kAuthTagBytes)
    throw std::runtime_error("OpenSSL HMAC-SHA256 failed");
  tag.resize(n);
  return tag;
}

std::string mode_text(mode_t m) {
  char s[8];
  std::snprintf(s, sizeof s, "%04o", static_cast<unsigned>(m & 07777));
  return s;
}

}  // namespace

CommandKey::CommandKey(std::vector<std::uint8_t> secret) : secret_(std::move(secret)) {
  if (static_cast<int>(secret_.size()) < kMinKeyBytes)
    throw std::invalid_argument("command key of " + std::to_string(secret_.size()) + " bytes: at least " +
                                std::to_string(kMinKeyBytes) + " needed");
}

CommandKey CommandKey::from_file(const std::string& path) {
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
  return CommandKey(std::move(bytes));
}

CommandKey CommandKey::random() {
  std::vector<std::uint8_t> b(kMinKeyBytes);
  if (RAND_bytes(b.data(), static_cast<int>(b.size())) != 1) throw std::runtime_error("OpenSSL RAND_bytes failed");
  return CommandKey(std::move(b));
}

void CommandKey::write_new_file(const std::string& path) {
  const CommandKey k = random();
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0) throw KeyFileError("cannot create key file " + path + ": " + std::strerror(errno));
  const ssize_t n = ::write(fd, k.bytes().data(), k.bytes().size());
  const int closed = ::close(fd);
  if (n != static_cast<ssize_t>(k.bytes().size()) || closed != 0) throw KeyFileError("cannot write key file " + path);
}

void sign(arm_command_t& m, const CommandKey& key) {
  m.auth = tag_of(m, key);
  m.auth_size = kAuthTagBytes;
}

bool verify(const arm_command_t& m, const CommandKey& key) {
  if (m.auth_size != kAuthTagBytes || m.auth.size() != static_cast<std::size_t>(kAuthTagBytes)) return false;
  const std::vector<std::uint8_t> t = tag_of(m, key);
  return CRYPTO_memcmp(t.data(), m.auth.data(), kAuthTagBytes) == 0;
}

}  // namespace vgrip::msgs
