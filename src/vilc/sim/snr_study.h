#pragma once

// The SNR study of the thesis (4.1.4, Table 4.3, Figs 4.5-4.8) with both residual forms
// side by side and the Cramer-Rao lower bound of every configuration
// (docs/odometry.md, "SNR study").

#include <cstdint>
#include <string>
#include <vector>

#include "vilc/camera/camera_model.h"
#include "vilc/odometry/pose_solver.h"
#include "vilc/util/status.h"

namespace vilc {

enum class StudyMotion { kTranslation, kRotation, kCombined };
const char* StudyMotionName(StudyMotion motion);  // "translation", "rotation", "combined"

struct StudyConfig {
  std::string sweep;  // "noise" (Fig 4.5), "depth" (Fig 4.6), "points" (Fig 4.7)
  StudyMotion motion = StudyMotion::kCombined;
  // Applied on all three axes at once: t = s (1, 1, 1) m and/or theta = s (1, 1, 1) rad.
  double magnitude = 0.0;
  double depth_ratio = 1.0;
  int num_points = 1000;
  double noise = 1.0;  // px
  // sweep is a label and not checked; magnitude and noise finite and >= 0,
  // depth_ratio in [0, 1], num_points >= 1.
  Status Validate() const;
};

struct StudyPreset {
  std::string name;
  std::vector<StudyConfig> configs;
  int trials = 100;
  uint64_t seed = 1;
  // trials >= 1 and every configuration valid ("configs[3]: ...").
  Status Validate() const;
};

// "thesis": every value of Table 4.3, 100 trials; "quick": a subset, 20 trials;
// "efficiency": the 12 efficiency configurations of "quick" (1 px, 100 % depth, 1000
// points), 400 trials.
StatusOr<StudyPreset> MakeStudyPreset(const std::string& name);

struct FormStatistics {
  int estimated = 0;             // trials with status ok (translation) ...
  int rotation_estimated = 0;    // ... or ok / scale_unobservable (rotation)
  double rms_translation = 0.0;  // m, over the estimated trials
  double rms_rotation = 0.0;     // rad
  double snr_translation = 0.0;  // |t| / rms (0 when there is no translation signal)
  double snr_rotation = 0.0;
  double crlb_ratio_translation = 0.0;  // rms / CRLB rms
  double crlb_ratio_rotation = 0.0;
  // One standard error of the ratios from the sampling over the trials (the bound is
  // taken as exact): SE(RMS) = sd(e^2) / (2 RMS sqrt(n)).
  double crlb_ratio_translation_se = 0.0;
  double crlb_ratio_rotation_se = 0.0;
};

struct StudyResult {
  StudyConfig config;
  double mean_projected = 0.0;
  // sqrt(mean over trials of the trace of the bound's translation / rotation block);
  // 0 when undefined (no noise, or no depth).
  double crlb_translation = 0.0;
  double crlb_rotation = 0.0;
  FormStatistics demo;
  FormStatistics ml;
};

// Every configuration of the preset with `trials` trials each, in parallel (TBB) and
// deterministically (one seeded generator per configuration and trial). Throws
// ContractViolation on an invalid preset (call Validate first).
std::vector<StudyResult> RunStudy(const StudyPreset& preset, const CameraModel& camera);

std::string StudyCsv(const std::vector<StudyResult>& results);
// The acceptance numbers and the thesis' statements (4.2.1), checked per formulation.
std::string StudySummary(const StudyPreset& preset, const std::vector<StudyResult>& results);
// A gnuplot script (data inline) that writes one SVG per figure panel: SNR against the
// magnitude for every sweep value and both forms (Figs 4.5-4.7, translation-only,
// rotation-only and combined motion), and the crosstalk of Fig 4.8.
std::string StudyGnuplotScript(const std::vector<StudyResult>& results);

}  // namespace vilc
