vilc_add_library(NAME vilc_report
  SRCS summary.cc plots.cc report.cc run_result.cc record_fields.cc trial_record.cc
       demo_summary.cc
  DEPS vilc_util nlohmann_json::nlohmann_json)

vilc_add_test(NAME vilc_report_test
  SRCS report_test.cc run_result_test.cc trial_record_test.cc demo_summary_test.cc
  DEPS vilc_report)
