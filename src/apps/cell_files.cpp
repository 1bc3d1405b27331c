#include "cell_files.hpp"

#include <sstream>
#include <stdexcept>

namespace vgrip::apps {

Transform parse16(const std::string& text, const char* what) {
  std::istringstream in(text);
  double m[16];
  for (double& x : m)
    if (!(in >> x)) throw std::invalid_argument(std::string(what) + ": 16 numbers expected (row-major 4x4, metres)");
  return transform_from_row_major(m, what);
}

}  // namespace vgrip::apps
