#pragma once

// summary.json as the program writes it (docs/report.md; schema
// kSummarySchema): the trials of a session (`vilc run`, `vilc report`) or of
// a demo, with a demo's static baseline (Table 4.5), drift (Fig. 4.9) and
// pending trials; and a demo's trial record OUT/trials/NAME.json (schema
// kDemoTrialSchema, docs/session.md). Written with ToJson(), read back with
// ...FromJson(), whose errors name the file and the field's path. The report
// reads summary.json with ParseSummary (summary.h), which also takes the
// hand-written and older files the format allows.

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "vilc/report/summary.h"
#include "vilc/report/trial_record.h"
#include "vilc/util/status.h"

namespace vilc::report {

inline constexpr const char* kDemoTrialSchema = "vilc-demo-trial/1";

// Fig. 4.9: the drift trial's runs against its first run and, as the rigid
// mount, those of the static trial at the same speed.
struct DriftSection {
  double speed = 0.0;
  std::vector<DriftEntry> runs;  // a missing truth is written as null
  std::optional<std::vector<DriftEntry>> rigid;

  bool operator==(const DriftSection&) const = default;
};

// bugprone-exception-escape takes nlohmann's noexcept move of `config` for one
// that throws.
struct DemoSummary {  // NOLINT(bugprone-exception-escape)
  double wall_time_s = 0.0;
  std::string mode;               // session | default | full
  nlohmann::ordered_json config;  // free-form: what the run was made with
  std::vector<TrialRecord> trials;
  std::optional<int> invocations;               // a demo's
  std::vector<StaticBaseline> static_baseline;  // written when not empty
  std::optional<DriftSection> drift;
  std::vector<std::string> pending_trials;  // written when not empty

  nlohmann::ordered_json ToJson() const;
  bool operator==(const DemoSummary&) const = default;
};

StatusOr<DemoSummary> DemoSummaryFromJson(const nlohmann::ordered_json& json,
                                          const std::string& source);

// What identifies a demo's trial: a record is taken as a trial's result only
// when its identity is the trial's.
struct DemoTrialIdentity {
  std::string name;
  std::string kind;
  std::string law;
  double speed = 0.0;
  int max_runs = 0;
  bool learning = false;
  bool static_mount = false;
  std::string camera;  // the camera file's name

  nlohmann::ordered_json ToJson() const;
  bool operator==(const DemoTrialIdentity&) const = default;
};

struct DemoTrialRecord {
  DemoTrialIdentity trial;
  double compute_time_s = 0.0;
  TrialRecord summary;

  nlohmann::ordered_json ToJson() const;
  bool operator==(const DemoTrialRecord&) const = default;
};

// The schema and identity of a trial record, without its summary.
StatusOr<DemoTrialIdentity> DemoTrialIdentityFromJson(const nlohmann::ordered_json& json,
                                                      const std::string& source);
StatusOr<DemoTrialRecord> DemoTrialRecordFromJson(const nlohmann::ordered_json& json,
                                                  const std::string& source);

}  // namespace vilc::report
