// The HTML report of `cefm psb --html` (app/psb_report.h).
#include "app/psb_report.h"

#include <cefm/error.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>

#include "app/render.h"
#include "app/view.h"
#include "io/palette.h"
#include "io/png.h"
#include "io/writers.h"
#include "render/render.h"

namespace cefm {

namespace embedded {
std::string_view view_css();
}  // namespace embedded

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct Metric {
  const char* key;    // summary.json's name
  const char* title;  // the table's
};
constexpr Metric kMetrics[] = {{"cd", "CD"},   {"hd", "HD"},   {"rm", "Rm"},  {"rf", "Rf"},
                               {"ri", "1-RI"}, {"gce", "GCE"}, {"lce", "LCE"}};

std::optional<double> value(const PsbScores& s, const std::string& key) {
  if (s.count == 0) return std::nullopt;
  if (key == "cd") return s.cd_count > 0 ? s.cd : std::nullopt;
  if (key == "hd") return s.hd;
  if (key == "rm") return s.rm;
  if (key == "rf") return s.rf;
  if (key == "ri") return s.ri;
  if (key == "gce") return s.gce;
  if (key == "lce") return s.lce;
  return std::nullopt;
}

std::optional<double> value(const json& scores, const std::string& key) {
  if (!scores.is_object() || !scores.contains(key) || !scores[key].is_number()) return std::nullopt;
  return scores[key].get<double>();
}

std::string number(std::optional<double> v, int digits = 3) {
  if (!v) return "&ndash;";
  std::ostringstream out;
  out.setf(std::ios::fixed);
  out.precision(digits);
  out << *v;
  return out.str();
}

std::string cell(std::optional<double> v) {
  return "<td data-value=\"" + (v ? number(v, 6) : std::string("")) + "\">" + number(v) + "</td>";
}

// The human run's and the reference's scores by category name ("" the overall row).
struct Levels {
  std::map<std::string, PsbScores> human;
  std::map<std::string, json> reference;
};

std::string score_row(const std::string& name, const std::string& extra,
                      const std::function<std::optional<double>(const std::string&)>& get) {
  std::string row = "<tr><th>" + html_escape(name) + "</th>" + extra;
  for (const Metric& m : kMetrics) row += cell(get(m.key));
  return row + "</tr>\n";
}

std::string score_header(const std::string& first, const std::string& extra,
                         const std::string& after = "") {
  std::string h = "<tr><th>" + first + "</th>" + extra;
  for (const Metric& m : kMetrics) h += "<th>" + std::string(m.title) + "</th>";
  return h + after + "</tr>\n";
}

// One metric's bars per category, with the human and reference levels as marks.
std::string chart(const PsbRun& run, const Levels& levels, const std::string& reference_name,
                  const Metric& m) {
  const int bar = 26, gap = 10, left = 40, top = 24, height = 160;
  const int n = static_cast<int>(run.categories.size());
  const int width = left + n * (bar + gap) + 10;
  double top_value = 0.0;
  for (const PsbCategoryResult& c : run.categories) {
    top_value = std::max(top_value, value(c.scores, m.key).value_or(0.0));
    if (levels.human.count(c.name)) {
      top_value = std::max(top_value, value(levels.human.at(c.name), m.key).value_or(0.0));
    }
    if (levels.reference.count(c.name)) {
      top_value = std::max(top_value, value(levels.reference.at(c.name), m.key).value_or(0.0));
    }
  }
  if (top_value <= 0.0) top_value = 1.0;
  auto y = [&](double v) { return top + height - static_cast<int>(std::lround(v / top_value * height)); };
  std::ostringstream s;
  s << "<figure class=\"chart\"><figcaption>" << m.title << " by category (lower is better): bars "
    << "cefm, black marks human" << (reference_name.empty() ? "" : ", red marks " + html_escape(reference_name))
    << "</figcaption>\n<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"bars\" data-metric=\"" << m.key
    << "\" width=\"" << width << "\" height=\"" << top + height + 70 << "\">\n";
  s << "<line x1=\"" << left << "\" y1=\"" << top + height << "\" x2=\"" << width << "\" y2=\""
    << top + height << "\" stroke=\"#888\"/>\n";
  s << "<text x=\"2\" y=\"" << top + 4 << "\" font-size=\"10\">" << number(top_value, 2) << "</text>\n";
  for (int i = 0; i < n; ++i) {
    const PsbCategoryResult& c = run.categories[static_cast<size_t>(i)];
    const int x = left + i * (bar + gap);
    const auto color = io::part_color(i);
    if (const auto v = value(c.scores, m.key)) {
      s << "<rect class=\"cefm\" x=\"" << x << "\" y=\"" << y(*v) << "\" width=\"" << bar
        << "\" height=\"" << top + height - y(*v) << "\" fill=\"rgb(" << int(color[0]) << ","
        << int(color[1]) << "," << int(color[2]) << ")\"><title>" << html_escape(c.name)
        << ": cefm " << number(v) << "</title></rect>\n";
    }
    if (levels.human.count(c.name)) {
      if (const auto v = value(levels.human.at(c.name), m.key)) {
        s << "<line class=\"human\" x1=\"" << x - 3 << "\" x2=\"" << x + bar + 3 << "\" y1=\""
          << y(*v) << "\" y2=\"" << y(*v) << "\" stroke=\"#000\" stroke-width=\"3\"><title>"
          << html_escape(c.name) << ": human " << number(v) << "</title></line>\n";
      }
    }
    if (levels.reference.count(c.name)) {
      if (const auto v = value(levels.reference.at(c.name), m.key)) {
        s << "<line class=\"reference\" x1=\"" << x - 3 << "\" x2=\"" << x + bar + 3 << "\" y1=\""
          << y(*v) << "\" y2=\"" << y(*v) << "\" stroke=\"#d00\" stroke-width=\"3\" "
          << "stroke-dasharray=\"4 2\"><title>" << html_escape(c.name) << ": "
          << html_escape(reference_name) << " " << number(v) << "</title></line>\n";
      }
    }
    s << "<text font-size=\"10\" transform=\"translate(" << x + bar / 2 + 3 << ","
      << top + height + 6 << ") rotate(60)\">" << html_escape(c.name) << "</text>\n";
  }
  s << "</svg></figure>\n";
  return s.str();
}

std::string thumbnail(const RenderResult& r, const std::string& alt) {
  return "<img alt=\"" + html_escape(alt) + "\" width=\"" + std::to_string(r.width) +
         "\" height=\"" + std::to_string(r.height) + "\" src=\"data:image/png;base64," +
         to_base64(io::encode_png(r.width, r.height, r.rgba)) + "\">";
}

void write_or_throw(const std::string& path, const std::string& bytes) {
  const io::Status s = io::write_file_atomic(path, bytes);
  if (!s) throw Error(Error::Kind::kIo, s.error().message());
}

const char* kSortScript = R"(
// Sorting the models' table: a click on a heading sorts by it, again reverses.
document.querySelectorAll('table.sortable').forEach(function (table) {
  table.querySelectorAll('thead th').forEach(function (th, column) {
    th.addEventListener('click', function () {
      var up = th.dataset.order !== 'up';
      table.querySelectorAll('thead th').forEach(function (o) { delete o.dataset.order; });
      th.dataset.order = up ? 'up' : 'down';
      var body = table.tBodies[0];
      var rows = Array.prototype.slice.call(body.rows);
      var key = function (row) {
        var c = row.cells[column];
        var v = c.dataset.value !== undefined ? c.dataset.value : c.textContent;
        var n = parseFloat(v);
        return v === '' ? null : (isNaN(n) ? v : n);
      };
      rows.sort(function (a, b) {
        var x = key(a), y = key(b);
        if (x === null || y === null) return x === y ? 0 : (x === null ? 1 : -1);
        var d = x < y ? -1 : (x > y ? 1 : 0);
        return up ? d : -d;
      });
      rows.forEach(function (r) { body.appendChild(r); });
    });
  });
});
)";

}  // namespace

void write_psb_report(const std::string& path, const PsbReportInput& in) {
  const PsbRun& run = *in.run;
  Levels levels;
  if (in.human != nullptr) {
    for (const PsbCategoryResult& c : in.human->categories) levels.human[c.name] = c.scores;
    levels.human[""] = in.human->overall;
  }
  if (!in.reference_summary.empty()) {
    std::ifstream file(in.reference_summary);
    if (!file) throw Error(Error::Kind::kIo, in.reference_summary + ": cannot be read");
    try {
      const json j = json::parse(file);
      for (const json& c : j.at("categories")) {
        levels.reference[c.at("name").get<std::string>()] = c.at("scores");
      }
      levels.reference[""] = j.at("overall");
    } catch (const json::exception& e) {
      throw Error(Error::Kind::kInvalidInput,
                  in.reference_summary + ": not a cefm psb summary.json (" + e.what() + ")");
    }
  }
  const std::string reference = in.reference_name.empty() ? "reference" : in.reference_name;
  const bool has_reference = !levels.reference.empty();

  // Viewer pages beside the report: REPORT_models/<id>.html.
  const fs::path report(path);
  const std::string models_dir = report.stem().string() + "_models";
  fs::create_directories(report.parent_path() / models_dir);

  std::ostringstream h;
  h << "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>cefm on the "
       "Princeton Segmentation Benchmark</title>\n<style>\n"
    << embedded::view_css()
    << "body.report { padding: 12px 16px; height: auto; }\n"
       "table { border-collapse: collapse; margin: 6px 0 18px; }\n"
       "th, td { border: 1px solid #ddd; padding: 3px 7px; text-align: right; }\n"
       "thead th { background: #f2f2f2; cursor: pointer; }\n"
       "thead th[data-order=up]::after { content: ' \\25B2'; }\n"
       "thead th[data-order=down]::after { content: ' \\25BC'; }\n"
       "td.pics { white-space: nowrap; }\n .charts { display: flex; flex-wrap: wrap; gap: 16px; }\n"
       "figure.chart { margin: 0; } figcaption { font-size: 12px; color: #444; }\n"
       "</style></head>\n<body class=\"report\">\n";
  h << "<h1>cefm on the Princeton Segmentation Benchmark</h1>\n<p>"
    << html_escape(run.layout.root) << ": " << run.models.size() << " models, " << run.failed
    << " failed, " << number(run.parts, 2) << " parts on average, " << number(run.seconds, 1)
    << " s. Errors: lower is better; 1-RI is one minus the Rand index.</p>\n";

  h << "<h2>Overall</h2>\n<table id=\"overall\"><thead>" << score_header("", "<th>parts</th>")
    << "</thead><tbody>\n";
  h << score_row("cefm", "<td>" + number(run.parts, 2) + "</td>",
                 [&](const std::string& k) { return value(run.overall, k); });
  if (in.human != nullptr) {
    h << score_row("human", "<td>" + number(in.human->parts, 2) + "</td>",
                   [&](const std::string& k) { return value(levels.human[""], k); });
  }
  if (has_reference) {
    h << score_row(reference, "<td></td>",
                   [&](const std::string& k) { return value(levels.reference[""], k); });
  }
  h << "</tbody></table>\n";

  h << "<h2>By category</h2>\n<table id=\"categories\" class=\"sortable\"><thead>"
    << score_header("category", "<th>models</th><th>parts</th>");
  h << "</thead><tbody>\n";
  for (const PsbCategoryResult& c : run.categories) {
    h << score_row(c.name,
                   "<td>" + std::to_string(c.models) + "</td><td data-value=\"" +
                       number(c.parts, 6) + "\">" + number(c.parts, 2) + "</td>",
                   [&](const std::string& k) { return value(c.scores, k); });
  }
  h << "</tbody></table>\n<div class=\"charts\">\n";
  for (const Metric& m : kMetrics) {
    const std::string key = m.key;
    if (key == "ri" || key == "gce" || key == "lce" || key == "hd" || key == "cd") {
      h << chart(run, levels, has_reference ? reference : "", m);
    }
  }
  h << "</div>\n";

  h << "<h2>Models</h2>\n<p>Click a heading to sort. Left picture: cefm; right: the first "
       "human segmentation, coloured like the cefm parts it overlaps. The id links to the "
       "model's page (cefm beside that human segmentation).</p>\n"
       "<table id=\"models\" class=\"sortable\"><thead>"
    << score_header("id", "<th>category</th><th>faces</th><th>parts</th>",
                    "<th>cefm | human</th>")
    << "</thead><tbody>\n";
  int failed_pages = 0;
  for (const PsbModelResult& m : run.models) {
    const std::string seg = (fs::path(in.results_dir) / (std::to_string(m.id) + ".seg")).string();
    const std::vector<std::string> humans = psb_human_segmentations(run.layout, m.id);
    std::string pics, link = std::to_string(m.id);
    if (m.ok()) {
      try {
        const std::string human = humans.empty() ? "" : humans.front();
        const std::string page = models_dir + "/" + std::to_string(m.id) + ".html";
        write_or_throw((report.parent_path() / page).string(),
                       mesh_page(m.off_path, seg, human, 400000).html);
        link = "<a href=\"" + html_escape(page) + "\">" + std::to_string(m.id) + "</a>";
        const LabelledMesh lm = load_labelled_mesh(m.off_path, seg);
        RenderOptions o;
        o.width = 112;
        o.height = 112;
        pics = thumbnail(render_labelled(lm.mesh(), lm.labels, o), "cefm");
        if (!human.empty()) {
          const LabelledMesh hm = load_labelled_mesh(m.off_path, human);
          pics += thumbnail(render_labelled_like(hm.mesh(), hm.labels, lm.labels, o), "human");
        }
      } catch (const Error& e) {
        if (e.kind() == Error::Kind::kIo) throw;
        std::cerr << "warning: psb: model " << m.id << ": no page: " << e.what() << "\n";
        ++failed_pages;
      }
    }
    h << "<tr><td data-value=\"" << m.id << "\">" << link << "</td><td>" << html_escape(m.category)
      << "</td><td>" << m.faces << "</td><td data-value=\"" << number(m.parts, 6) << "\">"
      << number(m.parts, 1) << "</td>";
    for (const Metric& metric : kMetrics) {
      h << cell(m.ok() ? value(m.scores, metric.key) : std::nullopt);
    }
    h << "<td class=\"pics\">" << (m.ok() ? pics : "failed: " + html_escape(m.error))
      << "</td></tr>\n";
  }
  h << "</tbody></table>\n<script>" << kSortScript << "</script>\n</body></html>\n";
  write_or_throw(path, h.str());
  std::cerr << path << ": " << run.models.size() << " models"
            << (failed_pages > 0 ? ", " + std::to_string(failed_pages) + " without a page"
                                 : std::string())
            << "; pages in " << (report.parent_path() / models_dir).string() << "\n";
}

}  // namespace cefm
