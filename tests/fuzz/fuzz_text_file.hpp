// Fuzzer support: the input written to a scratch file of this process, for readers that take a path.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

namespace vgrip::fuzz {

inline std::string scratch_file(const std::uint8_t* data, std::size_t size, const char* ext) {
  static const std::string path = [ext] {
    const std::filesystem::path dir = std::filesystem::exists("/dev/shm") ? "/dev/shm" : std::filesystem::temp_directory_path();
    return (dir / ("vgrip-fuzz-" + std::to_string(::getpid()) + ext)).string();
  }();
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();
  if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  return path;
}

}  // namespace vgrip::fuzz
