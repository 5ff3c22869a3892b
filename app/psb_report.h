// `cefm psb ... --html REPORT.html`: a benchmark run as one page. Overall and per-category
// tables; per-category bar charts (inline SVG) of each error with the human level (the human
// segmentations scored against each other) and, when given, another method's level (e.g.
// CGAL's, from its summary.json); a sortable table of the models with cefm's and a human's
// parts side by side (cefm's own renders) and a link to each model's viewer page
// (app/view.h), written into REPORT_models/ beside the report.
#pragma once

#include <string>

#include "eval/psb.h"

namespace cefm {

struct PsbReportInput {
  const PsbRun* run = nullptr;    // cefm's run (its labels in results_dir/<id>.seg)
  const PsbRun* human = nullptr;  // the same models in human mode; null: no human level
  std::string results_dir;
  std::string reference_name;     // e.g. "CGAL"; empty: none
  std::string reference_summary;  // that method's summary.json (psb_summary_json's format)
};

// Writes the report and the viewer pages; cefm::Error (kIo) when a file cannot be written,
// kInvalidInput when the reference summary cannot be read.
void write_psb_report(const std::string& path, const PsbReportInput& input);

}  // namespace cefm
