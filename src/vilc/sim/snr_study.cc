#include "vilc/sim/snr_study.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include "vilc/geometry/so3.h"
#include "vilc/odometry/crlb.h"
#include "vilc/sim/random.h"
#include "vilc/sim/synthetic.h"

namespace vilc {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
// Two configuration values (magnitudes, ratios, noise levels) closer than
// this are the same value.
constexpr double kSameValue = 1e-12;

struct StudyValues {
  std::vector<double> magnitudes;
  std::vector<double> noises;
  std::vector<double> depths;
  std::vector<int> points;
};

// Fixed values while another variable is swept (the setting of Fig 4.5: 100 % depth,
// 1 px where noise is not swept, 1000 points).
constexpr double kDefaultNoise = 1.0;
constexpr double kDefaultDepth = 1.0;
constexpr int kDefaultPoints = 1000;

std::vector<StudyConfig> MakeConfigs(const StudyValues& v) {
  std::vector<StudyConfig> configs;
  const StudyMotion motions[] = {StudyMotion::kTranslation, StudyMotion::kRotation,
                                 StudyMotion::kCombined};
  auto add = [&](const std::string& sweep, double depth, int points, double noise) {
    for (StudyMotion motion : motions) {
      for (double magnitude : v.magnitudes) {
        configs.push_back({sweep, motion, magnitude, depth, points, noise});
      }
    }
  };
  for (double noise : v.noises) {
    add("noise", kDefaultDepth, kDefaultPoints, noise);
  }
  for (double depth : v.depths) {
    add("depth", depth, kDefaultPoints, kDefaultNoise);
  }
  for (int points : v.points) {
    add("points", kDefaultDepth, points, kDefaultNoise);
  }
  return configs;
}

Pose TrueMotion(const StudyConfig& c) {
  const double s = c.motion == StudyMotion::kRotation ? 0.0 : c.magnitude;
  const double r = c.motion == StudyMotion::kTranslation ? 0.0 : c.magnitude;
  return MakePose(ExpSO3(Eigen::Vector3d::Constant(r)), Eigen::Vector3d::Constant(s));
}

struct TrialOutcome {
  int projected = 0;
  double crlb_t2 = kNan;
  double crlb_r2 = kNan;
  OdometryStatus status[2] = {OdometryStatus::kInvalidInput, OdometryStatus::kInvalidInput};
  double error_t2[2] = {kNan, kNan};
  double error_r2[2] = {kNan, kNan};
};

TrialOutcome RunTrial(const CameraModel& camera, const StudyConfig& config, uint64_t seed) {
  DeterministicRandom random(seed);
  SyntheticOptions scene;
  scene.num_points = config.num_points;
  scene.depth_ratio = config.depth_ratio;
  scene.pixel_sigma = config.noise;
  const Pose truth = TrueMotion(config);
  const SyntheticFeatures features = MakeSyntheticFeatures(camera, truth, scene, &random);
  TrialOutcome out;
  out.projected = features.projected;
  const Eigen::Matrix3d k = camera.Undistorted().CameraMatrix();
  if (config.noise > 0.0) {
    const StatusOr<Matrix6d> bound =
        CramerRaoBound(k, truth, features.truth, config.noise, config.noise);
    if (bound.ok()) {
      out.crlb_t2 = bound->topLeftCorner<3, 3>().trace();
      out.crlb_r2 = bound->bottomRightCorner<3, 3>().trace();
    }
  }
  // No outliers here: no RANSAC, the thesis' start x0 = 0, and no degeneracy gate
  // (the study measures the estimator itself).
  EstimatorOptions options;
  options.ransac = false;
  options.solver.pixel_sigma = config.noise > 0.0 ? config.noise : 1.0;
  options.solver.reference_pixel_sigma = options.solver.pixel_sigma;
  options.solver.max_translation_sigma = std::numeric_limits<double>::infinity();
  options.solver.max_rotation_sigma = std::numeric_limits<double>::infinity();
  for (int form = 0; form < 2; ++form) {
    options.solver.residuals = form == 0 ? ResidualForm::kDemo : ResidualForm::kMl;
    const PoseEstimate e = EstimatePose(k, features.matches, options);
    out.status[form] = e.status;
    if (e.ok()) {
      out.error_t2[form] =
          (e.current_from_reference.translation() - truth.translation()).squaredNorm();
    }
    if (e.ok() || e.status == OdometryStatus::kScaleUnobservable) {
      const double angle =
          RotationAngle(e.current_from_reference.linear().transpose() * truth.linear());
      out.error_r2[form] = angle * angle;
    }
  }
  return out;
}

double Ratio(double a, double b) { return b > 0.0 && a >= 0.0 ? a / b : 0.0; }

FormStatistics Reduce(const std::vector<TrialOutcome>& trials, int form, const StudyConfig& config,
                      double crlb_t, double crlb_r) {
  FormStatistics s;
  double sum_t = 0.0;
  double sum_r = 0.0;
  for (const TrialOutcome& t : trials) {
    if (!std::isnan(t.error_t2[form])) {
      ++s.estimated;
      sum_t += t.error_t2[form];
    }
    if (!std::isnan(t.error_r2[form])) {
      ++s.rotation_estimated;
      sum_r += t.error_r2[form];
    }
  }
  s.rms_translation = s.estimated > 0 ? std::sqrt(sum_t / s.estimated) : kNan;
  s.rms_rotation = s.rotation_estimated > 0 ? std::sqrt(sum_r / s.rotation_estimated) : kNan;
  const Pose truth = TrueMotion(config);
  s.snr_translation =
      std::isnan(s.rms_translation) ? 0.0 : Ratio(truth.translation().norm(), s.rms_translation);
  s.snr_rotation =
      std::isnan(s.rms_rotation) ? 0.0 : Ratio(RotationAngle(truth.linear()), s.rms_rotation);
  s.crlb_ratio_translation = std::isnan(s.rms_translation) ? 0.0 : Ratio(s.rms_translation, crlb_t);
  s.crlb_ratio_rotation = std::isnan(s.rms_rotation) ? 0.0 : Ratio(s.rms_rotation, crlb_r);
  // Sampling error of RMS = sqrt(m), m the mean of the n squared errors: SE(m) = sd / sqrt(n)
  // and, to first order, SE(RMS) = SE(m) / (2 RMS).
  const auto rms_standard_error = [&](auto squared_error, double rms, int n) {
    if (n < 2 || !(rms > 0.0)) {
      return 0.0;
    }
    const double mean = rms * rms;
    double sum = 0.0;
    for (const TrialOutcome& t : trials) {
      const double e2 = squared_error(t);
      if (!std::isnan(e2)) {
        sum += (e2 - mean) * (e2 - mean);
      }
    }
    return std::sqrt(sum / (n - 1) / n) / (2.0 * rms);
  };
  s.crlb_ratio_translation_se =
      Ratio(rms_standard_error([form](const TrialOutcome& t) { return t.error_t2[form]; },
                               s.rms_translation, s.estimated),
            crlb_t);
  s.crlb_ratio_rotation_se =
      Ratio(rms_standard_error([form](const TrialOutcome& t) { return t.error_r2[form]; },
                               s.rms_rotation, s.rotation_estimated),
            crlb_r);
  return s;
}

std::string Number(double v) {
  if (std::isnan(v)) {
    return "nan";
  }
  if (std::isinf(v)) {
    return v > 0 ? "inf" : "-inf";
  }
  return fmt::format("{:.6g}", v);
}

const StudyResult* Find(const std::vector<StudyResult>& results, const std::string& sweep,
                        StudyMotion motion, double magnitude, double depth, int points,
                        double noise) {
  for (const StudyResult& r : results) {
    const StudyConfig& c = r.config;
    if (c.sweep == sweep && c.motion == motion && std::abs(c.magnitude - magnitude) < kSameValue &&
        std::abs(c.depth_ratio - depth) < kSameValue && c.num_points == points &&
        std::abs(c.noise - noise) < kSameValue) {
      return &r;
    }
  }
  return nullptr;
}

const char* Holds(bool b) { return b ? "holds" : "does not hold"; }

// The thesis 4.2.1 statements: a noise above kStatementNoise px drives the
// translation SNR below 1 for motions up to kStatementMotion m; the
// crosstalk is compared for motions up to kCrosstalkMotion (m or rad); the
// side by side comparison is at kSideBySideMotion, kSideBySideDepth.
constexpr double kStatementNoise = 2.0;
constexpr double kStatementMotion = 0.001;
constexpr double kCrosstalkMotion = 0.005;
constexpr double kSideBySideMotion = 0.0005;
constexpr double kSideBySideDepth = 0.2;

const FormStatistics& FormOf(const StudyResult& r, int form) { return form == 0 ? r.demo : r.ml; }
const char* FormName(int form) { return form == 0 ? "demo" : "ml"; }

// 1. RMS / CRLB at 1 px, 100 % depth, 1000 points (the noise sweep at
// kDefaultNoise), and the worst ML ratio there.
void SummaryEfficiency(const std::vector<StudyResult>& results, std::ostringstream& out) {
  out << "1. Efficiency at noise 1 px, 100 % depth, 1000 points (RMS / CRLB, translation | "
         "rotation, +- one standard error of the sampling):\n";
  double worst_ml = 0.0;
  double worst_ml_se = 0.0;
  for (const StudyResult& r : results) {
    const StudyConfig& c = r.config;
    if (c.sweep != "noise" || std::abs(c.noise - kDefaultNoise) > kSameValue) {
      continue;
    }
    out << fmt::format(
        "   {:<11} {:>7} : demo {:.3f}+-{:.3f} | {:.3f}+-{:.3f}   ml {:.3f}+-{:.3f} | "
        "{:.3f}+-{:.3f}\n",
        StudyMotionName(c.motion), Number(c.magnitude), r.demo.crlb_ratio_translation,
        r.demo.crlb_ratio_translation_se, r.demo.crlb_ratio_rotation, r.demo.crlb_ratio_rotation_se,
        r.ml.crlb_ratio_translation, r.ml.crlb_ratio_translation_se, r.ml.crlb_ratio_rotation,
        r.ml.crlb_ratio_rotation_se);
    if (c.motion != StudyMotion::kRotation && r.ml.crlb_ratio_translation > worst_ml) {
      worst_ml = r.ml.crlb_ratio_translation;
      worst_ml_se = r.ml.crlb_ratio_translation_se;
    }
    if (c.motion != StudyMotion::kTranslation && r.ml.crlb_ratio_rotation > worst_ml) {
      worst_ml = r.ml.crlb_ratio_rotation;
      worst_ml_se = r.ml.crlb_ratio_rotation_se;
    }
  }
  out << fmt::format("   worst ML ratio there: {:.3f} +- {:.3f} (goal <= 1.1)\n", worst_ml,
                     worst_ml_se);
}

// The spread of RMS / CRLB over every configuration with a signal, per form.
void SummaryRatioSpread(const std::vector<StudyResult>& results, std::ostringstream& out) {
  for (int form = 0; form < 2; ++form) {
    std::vector<double> ratios;
    for (const StudyResult& r : results) {
      const FormStatistics& s = FormOf(r, form);
      if (r.config.motion != StudyMotion::kRotation && s.crlb_ratio_translation > 0.0) {
        ratios.push_back(s.crlb_ratio_translation);
      }
      if (r.config.motion != StudyMotion::kTranslation && s.crlb_ratio_rotation > 0.0) {
        ratios.push_back(s.crlb_ratio_rotation);
      }
    }
    std::sort(ratios.begin(), ratios.end());
    if (!ratios.empty()) {
      out << fmt::format(
          "   across the study, {}: RMS/CRLB min {:.3f}, median {:.3f}, 90 % {:.3f}, max {:.3f}\n",
          FormName(form), ratios.front(), ratios[ratios.size() / 2], ratios[ratios.size() * 9 / 10],
          ratios.back());
    }
  }
}

// 2. Both forms at 1 px, 20 % depth, 0.5 mm / 0.5 mrad per axis.
void SummarySideBySide(const std::vector<StudyResult>& results, std::ostringstream& out) {
  out << "\n2. Side by side at 1 px, 20 % depth, 0.5 mm / 0.5 mrad on every axis (combined "
         "motion):\n";
  const StudyResult* r = Find(results, "depth", StudyMotion::kCombined, kSideBySideMotion,
                              kSideBySideDepth, kDefaultPoints, kDefaultNoise);
  if (r == nullptr) {
    out << "   (not in this preset)\n";
    return;
  }
  out << fmt::format("   demo: SNR_t {:.3f}, SNR_r {:.3f}\n   ml:   SNR_t {:.3f}, SNR_r {:.3f}\n",
                     r->demo.snr_translation, r->demo.snr_rotation, r->ml.snr_translation,
                     r->ml.snr_rotation);
  out << fmt::format("   ml / demo: translation {:.2f}x, rotation {:.2f}x (goal >= 2x)\n",
                     Ratio(r->ml.snr_translation, r->demo.snr_translation),
                     Ratio(r->ml.snr_rotation, r->demo.snr_rotation));
  out << fmt::format(
      "   thesis 'SNR > 1 there': demo {} (t {:.2f}, r {:.2f}), ml {} (t {:.2f}, r {:.2f})\n",
      Holds(r->demo.snr_translation > 1 && r->demo.snr_rotation > 1), r->demo.snr_translation,
      r->demo.snr_rotation, Holds(r->ml.snr_translation > 1 && r->ml.snr_rotation > 1),
      r->ml.snr_translation, r->ml.snr_rotation);
}

// sigma > 2 px drives the translation SNR below 1 under 1 mm (100 % depth).
void NoiseStatement(const std::vector<StudyResult>& results, int form, std::ostringstream& out) {
  bool below = true;
  bool any = false;
  std::string values;
  for (const StudyResult& r : results) {
    const StudyConfig& c = r.config;
    if (c.sweep == "noise" && c.motion == StudyMotion::kTranslation &&
        c.magnitude <= kStatementMotion + kSameValue && c.noise > kStatementNoise) {
      any = true;
      below = below && FormOf(r, form).snr_translation < 1.0;
      values += fmt::format(" {}px/{}m:{:.2f}", Number(c.noise), Number(c.magnitude),
                            FormOf(r, form).snr_translation);
    }
  }
  out << fmt::format("   {}: 'noise > 2 px gives translation SNR < 1 below 1 mm' {}:{}\n",
                     FormName(form), any ? Holds(below) : "not tested", values);
}

// 45 projected features suffice for 0.5 mrad (the fewest points of the sweep).
void FeatureStatement(const std::vector<StudyResult>& results, int form, std::ostringstream& out) {
  int fewest = std::numeric_limits<int>::max();
  for (const StudyResult& r : results) {
    if (r.config.sweep == "points") {
      fewest = std::min(fewest, r.config.num_points);
    }
  }
  if (const StudyResult* r = Find(results, "points", StudyMotion::kRotation, kSideBySideMotion,
                                  kDefaultDepth, fewest, kDefaultNoise)) {
    out << fmt::format(
        "   {}: '45 projected features suffice for 0.5 mrad' {}: {} points, {:.0f} projected, "
        "SNR_r {:.2f}\n",
        FormName(form), Holds(FormOf(*r, form).snr_rotation > 1.0), fewest, r->mean_projected,
        FormOf(*r, form).snr_rotation);
  }
}

// Crosstalk at small motions (1 px, 100 % depth, 1000 points): the largest
// translation error in pure rotation and rotation error in pure translation.
void CrosstalkStatement(const std::vector<StudyResult>& results, int form,
                        std::ostringstream& out) {
  double t_cross = 0.0;
  double r_cross = 0.0;
  for (const StudyResult& r : results) {
    const StudyConfig& c = r.config;
    if (c.sweep == "noise" && std::abs(c.noise - kDefaultNoise) < kSameValue &&
        c.magnitude <= kCrosstalkMotion + kSameValue) {
      if (c.motion == StudyMotion::kRotation) {
        t_cross = std::max(t_cross, FormOf(r, form).rms_translation);
      } else if (c.motion == StudyMotion::kTranslation) {
        r_cross = std::max(r_cross, FormOf(r, form).rms_rotation);
      }
    }
  }
  out << fmt::format(
      "   {}: crosstalk up to 5 mm / 5 mrad: translation error in pure rotation {:.3f} mm "
      "(thesis ~0.6), "
      "rotation error in pure translation {:.3f} mrad (thesis ~5)\n",
      FormName(form), t_cross * 1e3, r_cross * 1e3);
}

// One panel of Figs 4.5-4.7: the SNR of t or of R for one motion.
struct PlotPanel {
  std::string file;
  std::string title;
  StudyMotion motion;
  bool translation;  // SNR of t, else of R
};
struct PlotFigure {
  std::string sweep;
  std::string number;
};

// The series of a panel: per title ("demo noise 1 px", ...) the rows
// "magnitude SNR" with a positive finite SNR, and the titles in the order
// of their first appearance.
void PanelSeries(const std::vector<StudyResult>& results, const PlotFigure& fig,
                 const PlotPanel& panel, std::map<std::string, std::vector<std::string>>* series,
                 std::vector<std::string>* order) {
  for (const StudyResult& r : results) {
    const StudyConfig& c = r.config;
    if (c.sweep != fig.sweep || c.motion != panel.motion) {
      continue;
    }
    const std::string value = fig.sweep == "noise" ? fmt::format("noise {} px", Number(c.noise))
                              : fig.sweep == "depth"
                                  ? fmt::format("depth {:.0f} %", 100 * c.depth_ratio)
                                  : fmt::format("{} points", c.num_points);
    for (int form = 0; form < 2; ++form) {
      const FormStatistics& s = FormOf(r, form);
      const std::string title = fmt::format("{} {}", FormName(form), value);
      if (series->find(title) == series->end()) {
        order->push_back(title);
      }
      const double snr = panel.translation ? s.snr_translation : s.snr_rotation;
      if (snr > 0.0 && std::isfinite(snr)) {
        (*series)[title].push_back(fmt::format("{} {}", Number(c.magnitude), Number(snr)));
      }
    }
  }
}

// The inline data blocks $d<block> of a panel and its plot command
// (nothing when no series has a point).
void WritePanel(const std::vector<StudyResult>& results, const PlotFigure& fig,
                const PlotPanel& panel, int* block, std::ostringstream& out) {
  std::map<std::string, std::vector<std::string>> series;  // title -> "x y" rows
  std::vector<std::string> order;
  PanelSeries(results, fig, panel, &series, &order);
  std::vector<std::string> plots;
  for (const std::string& title : order) {
    if (series[title].empty()) {
      continue;
    }
    out << fmt::format("$d{} << EOD\n", *block);
    for (const std::string& row : series[title]) {
      out << row << "\n";
    }
    out << "EOD\n";
    const bool demo = title.rfind("demo", 0) == 0;
    plots.push_back(
        fmt::format("$d{} with linespoints dt {} title '{}'", *block, demo ? 2 : 1, title));
    ++*block;
  }
  if (plots.empty()) {
    return;
  }
  out << fmt::format("set output 'fig{}{}.svg'\n", fig.number, panel.file);
  out << fmt::format("set title 'Fig {} ({} sweep), {}'\n", fig.number, fig.sweep, panel.title);
  out << fmt::format(
      "set xlabel 'magnitude per axis [{}]'\nset ylabel 'SNR'\n",
      panel.motion == StudyMotion::kRotation ? "rad" : (panel.translation ? "m" : "rad"));
  out << "plot 1 with lines lc 'black' dt 3 title 'SNR = 1', ";
  for (size_t i = 0; i < plots.size(); ++i) {
    out << plots[i] << (i + 1 < plots.size() ? ", \\\n  " : "\n");
  }
}

// Fig 4.8 panel 0 (translation error in pure rotation) or 1 (rotation
// error in pure translation) at 1 px, 100 % depth, 1000 points.
void WriteCrosstalkPanel(const std::vector<StudyResult>& results, int panel, int* block,
                         std::ostringstream& out) {
  const StudyMotion motion = panel == 0 ? StudyMotion::kRotation : StudyMotion::kTranslation;
  std::vector<std::string> plots;
  for (int form = 0; form < 2; ++form) {
    out << fmt::format("$d{} << EOD\n", *block);
    for (const StudyResult& r : results) {
      const StudyConfig& c = r.config;
      if (c.sweep == "noise" && std::abs(c.noise - kDefaultNoise) < kSameValue &&
          c.motion == motion) {
        const FormStatistics& s = FormOf(r, form);
        const double error = panel == 0 ? s.rms_translation : s.rms_rotation;
        if (error > 0.0 && std::isfinite(error)) {
          out << fmt::format("{} {}\n", Number(c.magnitude), Number(error));
        }
      }
    }
    out << "EOD\n";
    plots.push_back(fmt::format("$d{} with linespoints dt {} title '{}'", *block, form == 0 ? 2 : 1,
                                FormName(form)));
    ++*block;
  }
  out << fmt::format("set output 'fig4_8{}.svg'\n", panel == 0 ? "a_translation_error_in_rotation"
                                                               : "b_rotation_error_in_translation");
  out << fmt::format(
      "set title 'Fig 4.8{}: {} error in pure {} (1 px, 100 % depth, 1000 points)'\n",
      panel == 0 ? "a" : "b", panel == 0 ? "translation" : "rotation",
      panel == 0 ? "rotation" : "translation");
  out << fmt::format("set xlabel 'magnitude per axis [{}]'\nset ylabel 'RMS error [{}]'\n",
                     panel == 0 ? "rad" : "m", panel == 0 ? "m" : "rad");
  out << "plot " << plots[0] << ", \\\n  " << plots[1] << "\n";
}

}  // namespace

const char* StudyMotionName(StudyMotion motion) {
  switch (motion) {
    case StudyMotion::kTranslation:
      return "translation";
    case StudyMotion::kRotation:
      return "rotation";
    case StudyMotion::kCombined:
      return "combined";
  }
  return "unknown";
}

Status StudyConfig::Validate() const {
  if (!(magnitude >= 0.0) || !std::isfinite(magnitude)) {
    return InvalidArgument("magnitude must be finite and >= 0, got {}", magnitude);
  }
  if (!(depth_ratio >= 0.0 && depth_ratio <= 1.0)) {
    return InvalidArgument("depth_ratio must be in [0, 1], got {}", depth_ratio);
  }
  if (num_points < 1) {
    return InvalidArgument("num_points must be >= 1, got {}", num_points);
  }
  if (!(noise >= 0.0) || !std::isfinite(noise)) {
    return InvalidArgument("noise must be finite and >= 0, got {} px", noise);
  }
  return Status::Ok();
}

Status StudyPreset::Validate() const {
  if (trials < 1) {
    return InvalidArgument("trials must be >= 1, got {}", trials);
  }
  for (size_t i = 0; i < configs.size(); ++i) {
    if (Status s = configs[i].Validate(); !s.ok()) {
      return Status(s.code(), fmt::format("configs[{}]: {}", i, s.message()));
    }
  }
  return Status::Ok();
}

StatusOr<StudyPreset> MakeStudyPreset(const std::string& name) {
  StudyPreset preset;
  preset.name = name;
  StudyValues values;
  if (name == "thesis") {
    // Thesis Table 4.3.
    values.magnitudes = {0.0005, 0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2};
    values.noises = {0.0, 0.1, 1.0, 2.0, 5.0, 10.0};
    values.depths = {0.0, 0.2, 0.4, 0.6, 0.8, 0.9, 1.0};
    values.points = {100, 200, 500, 1000, 2000, 5000, 10000};
    preset.trials = 100;
  } else if (name == "quick") {
    values.magnitudes = {0.0005, 0.002, 0.01, 0.05};
    values.noises = {0.1, 1.0, 2.0, 5.0};
    values.depths = {0.0, 0.2, 0.9, 1.0};
    values.points = {100, 500, 1000, 2000};
    preset.trials = 20;
  } else if (name == "efficiency") {
    // The efficiency rows of `quick` (1 px, 100 % depth, 1000 points) with enough trials
    // to measure RMS / CRLB to about 2 % (one standard error).
    values.magnitudes = {0.0005, 0.002, 0.01, 0.05};
    values.noises = {1.0};
    preset.trials = 400;
  } else {
    return InvalidArgument("unknown preset '{}' (thesis, quick or efficiency)", name);
  }
  preset.configs = MakeConfigs(values);
  return preset;
}

std::vector<StudyResult> RunStudy(const StudyPreset& preset, const CameraModel& camera) {
  const Status valid = preset.Validate();
  VILC_CHECK(valid.ok(), "invalid SNR study preset: {}", valid.message());
  const size_t n_configs = preset.configs.size();
  const auto trials = static_cast<size_t>(preset.trials);
  std::vector<TrialOutcome> outcomes(n_configs * trials);
  tbb::parallel_for(size_t{0}, outcomes.size(), [&](size_t index) {
    const size_t config = index / trials;
    const size_t trial = index % trials;
    const uint64_t seed = preset.seed * 0x9E3779B97F4A7C15ULL + config * 1000003ULL + trial;
    outcomes[index] = RunTrial(camera, preset.configs[config], seed);
  });
  std::vector<StudyResult> results;
  results.reserve(n_configs);
  for (size_t c = 0; c < n_configs; ++c) {
    const std::vector<TrialOutcome> trial_outcomes(
        outcomes.begin() + static_cast<long>(c * trials),
        outcomes.begin() + static_cast<long>((c + 1) * trials));
    StudyResult r;
    r.config = preset.configs[c];
    double projected = 0.0;
    double crlb_t2 = 0.0;
    double crlb_r2 = 0.0;
    int bounded = 0;
    for (const TrialOutcome& t : trial_outcomes) {
      projected += t.projected;
      if (!std::isnan(t.crlb_t2)) {
        crlb_t2 += t.crlb_t2;
        crlb_r2 += t.crlb_r2;
        ++bounded;
      }
    }
    r.mean_projected = projected / static_cast<double>(trials);
    r.crlb_translation = bounded > 0 ? std::sqrt(crlb_t2 / bounded) : 0.0;
    r.crlb_rotation = bounded > 0 ? std::sqrt(crlb_r2 / bounded) : 0.0;
    r.demo = Reduce(trial_outcomes, 0, r.config, r.crlb_translation, r.crlb_rotation);
    r.ml = Reduce(trial_outcomes, 1, r.config, r.crlb_translation, r.crlb_rotation);
    results.push_back(r);
  }
  return results;
}

std::string StudyCsv(const std::vector<StudyResult>& results) {
  std::ostringstream out;
  out << "sweep,motion,magnitude,depth_ratio,points,noise_px,mean_projected,crlb_rms_t_m,crlb_rms_"
         "r_rad";
  for (const char* form : {"demo", "ml"}) {
    out << fmt::format(
        ",{0}_ok,{0}_rotation_ok,{0}_rms_t_m,{0}_rms_r_rad,{0}_snr_t,{0}_snr_r,{0}_crlb_ratio_t,{0}"
        "_crlb_ratio_r,{0}_crlb_ratio_t_se,{0}_crlb_ratio_r_se",
        form);
  }
  out << "\n";
  for (const StudyResult& r : results) {
    const StudyConfig& c = r.config;
    out << fmt::format("{},{},{},{},{},{},{},{},{}", c.sweep, StudyMotionName(c.motion),
                       Number(c.magnitude), Number(c.depth_ratio), c.num_points, Number(c.noise),
                       Number(r.mean_projected), Number(r.crlb_translation),
                       Number(r.crlb_rotation));
    for (const FormStatistics* s : {&r.demo, &r.ml}) {
      out << fmt::format(",{},{},{},{},{},{},{},{},{},{}", s->estimated, s->rotation_estimated,
                         Number(s->rms_translation), Number(s->rms_rotation),
                         Number(s->snr_translation), Number(s->snr_rotation),
                         Number(s->crlb_ratio_translation), Number(s->crlb_ratio_rotation),
                         Number(s->crlb_ratio_translation_se), Number(s->crlb_ratio_rotation_se));
    }
    out << "\n";
  }
  return out.str();
}

std::string StudySummary(const StudyPreset& preset, const std::vector<StudyResult>& results) {
  std::ostringstream out;
  out << fmt::format("SNR study, preset '{}': {} configurations x {} trials, both residual forms\n",
                     preset.name, results.size(), preset.trials);
  out << "SNR = |true motion| / RMS error over the trials (docs/odometry.md); CRLB ratio = RMS / "
         "Cramer-Rao RMS\n\n";
  SummaryEfficiency(results, out);
  SummaryRatioSpread(results, out);
  SummarySideBySide(results, out);
  out << "\n3. Thesis 4.2.1 statements, per formulation:\n";
  for (int form = 0; form < 2; ++form) {
    NoiseStatement(results, form, out);
    FeatureStatement(results, form, out);
    CrosstalkStatement(results, form, out);
  }
  out << "\nA trial counts for the translation when the solver status is ok; without depth (0 %) "
         "the "
         "scale is not observable and only the rotation is counted.\n";
  return out.str();
}

std::string StudyGnuplotScript(const std::vector<StudyResult>& results) {
  std::ostringstream out;
  out << "# SNR study plots (vilc snr-study). Run: gnuplot plots.gp\n"
         "set terminal svg size 900,560 dynamic enhanced font 'sans,12'\n"
         "set logscale xy\nset grid\nset key outside right\n";
  const std::vector<PlotFigure> figures = {{"noise", "4_5"}, {"depth", "4_6"}, {"points", "4_7"}};
  const std::vector<PlotPanel> panels = {
      {"a_translation", "translation only: SNR_t", StudyMotion::kTranslation, true},
      {"b_rotation", "rotation only: SNR_r", StudyMotion::kRotation, false},
      {"c_combined_t", "combined motion: SNR_t", StudyMotion::kCombined, true},
      {"d_combined_r", "combined motion: SNR_r", StudyMotion::kCombined, false}};
  int block = 0;
  for (const PlotFigure& fig : figures) {
    for (const PlotPanel& panel : panels) {
      WritePanel(results, fig, panel, &block, out);
    }
  }
  for (int panel = 0; panel < 2; ++panel) {
    WriteCrosstalkPanel(results, panel, &block, out);
  }
  out << "unset output\n";
  return out.str();
}

}  // namespace vilc
