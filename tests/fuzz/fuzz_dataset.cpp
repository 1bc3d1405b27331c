// libFuzzer target: the hand-eye dataset reader (vgrip calibrate hand-eye DATASET.yaml). Bad input must
// end in its std::runtime_error naming the problem, never a crash, a hang or undefined behaviour.
#include <cstdint>
#include <stdexcept>

#include "fuzz_text_file.hpp"
#include "vgrip/calib/dataset.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 65536) return 0;
  const std::string path = vgrip::fuzz::scratch_file(data, size, ".yaml");
  try {
    vgrip::load_calib_dataset(path);
  } catch (const std::exception&) {
  }
  return 0;
}
