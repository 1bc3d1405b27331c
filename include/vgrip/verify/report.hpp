// What `vgrip verify` leaves for a person: report.json (every measurement, per baseline, variant and object
// position), summary.txt (the table against +-1 mm / +-1 deg and the verdict against vgrip's goal: RP within
// 10 % of the true calibration's at every baseline, mm and deg), fig11.png and fig12.png.
#pragma once

#include <string>

#include "vgrip/verify/experiment.hpp"

namespace vgrip {

struct VerifyVerdict {
  bool goals_met = false;  ///< vgrip's RP within 10 % of the true calibration's, mm and deg, at every baseline
  std::string summary;     ///< the table, as summary.txt holds it
};

/// Writes the four files into dir (created); throws std::runtime_error when one cannot be written.
VerifyVerdict write_verify_report(const ExperimentResult& r, const std::string& dir);
/// The chapter's figures: Fig. 11 (repeatability error per coordinate, baseline and variant) and Fig. 12
/// (camera 1 to the object at every vantage point).
void write_fig11(const ExperimentResult& r, const std::string& path);
void write_fig12(const ExperimentResult& r, const std::string& path);

}  // namespace vgrip
