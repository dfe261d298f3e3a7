#include "bench/report.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/base/plot.hpp"
#include "sensorcl/version.hpp"

namespace sensorcl::bench {

std::string cell(double value) {
  if (!std::isfinite(value)) return "";
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", value);
  return text;
}

std::string cell(uint64_t value) { return std::to_string(value); }

std::string fixed(double value, int digits) {
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", digits, value);
  return text;
}

StudyReport::StudyReport(std::string study, std::vector<std::string> columns)
    : study_(std::move(study)), columns_(std::move(columns)) {}

std::vector<std::string> StudyReport::header() const {
  std::vector<std::string> h = columns_;
  h.insert(h.end(), common_columns().begin(), common_columns().end());
  return h;
}

size_t StudyReport::column_index(const std::string& column) const {
  const auto h = header();
  const auto it = std::find(h.begin(), h.end(), column);
  if (it == h.end()) throw Error("no column '" + column + "'", study_ + ".csv");
  return size_t(it - h.begin());
}

void StudyReport::add(std::vector<std::string> values, const Measurement& m) {
  if (values.size() != columns_.size())
    throw Error("row has " + std::to_string(values.size()) + " values for " + std::to_string(columns_.size()) +
                    " columns",
                study_ + ".csv");
  const bool simulated = m.sim_seconds > 0;
  values.push_back(simulated ? cell(m.sim_seconds) : "");
  values.push_back(cell(m.wall_seconds));
  values.push_back(simulated ? cell(m.wall_per_sim_second()) : "");
  values.push_back(cell(m.rays_per_second()));
  values.push_back(cell(uint64_t(m.devices)));
  rows_.push_back(std::move(values));
}

const std::string& StudyReport::at(size_t row, const std::string& column) const {
  return rows_.at(row).at(column_index(column));
}

void StudyReport::write_csv(const std::filesystem::path& dir) const {
  std::string text;
  const auto line = [&](const std::vector<std::string>& v) {
    for (size_t i = 0; i < v.size(); ++i) text += (i ? "," : "") + v[i];
    text += '\n';
  };
  line(header());
  for (const auto& r : rows_) line(r);
  plot::write_file(dir / (study_ + ".csv"), text);
}

namespace {
std::string gnuplot_string(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("''") : std::string(1, c);
  return q + "'";
}
}  // namespace

void StudyReport::plot(const std::filesystem::path& dir, const PlotSpec& spec) const {
  const size_t xi = column_index(spec.x), yi = column_index(spec.y);
  const size_t si = spec.series.empty() ? 0 : column_index(spec.series);
  // Inline data blocks, one per series in order of first appearance.
  std::vector<std::string> order;
  std::map<std::string, std::string> blocks;
  for (const auto& r : rows_) {
    const std::string key = spec.series.empty() ? spec.y : r[si];
    if (r[xi].empty() || r[yi].empty()) continue;
    if ((spec.log_x && std::stod(r[xi]) <= 0) || (spec.log_y && std::stod(r[yi]) <= 0)) continue;
    if (!blocks.count(key)) order.push_back(key);
    blocks[key] += r[xi] + " " + r[yi] + "\n";
  }
  if (order.empty()) throw Error("nothing to plot (no rows with " + spec.x + " and " + spec.y + ")", study_ + ".png");
  if (!plot::have_gnuplot()) throw Error("gnuplot is not installed (scripts/deps.sh installs gnuplot-nox)", study_);
  std::string gp =
      "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n"
      "  set terminal pngcairo noenhanced size 900,600\n"
      "} else {\n"
      "  set terminal png noenhanced size 900,600\n"
      "}\n"
      "set output " + gnuplot_string(study_ + ".png") + "\n"
      "set title " + gnuplot_string(spec.title.empty() ? study_ : spec.title) + "\n"
      "set xlabel " + gnuplot_string(spec.x_label.empty() ? spec.x : spec.x_label) + "\n"
      "set ylabel " + gnuplot_string(spec.y_label.empty() ? spec.y : spec.y_label) + "\n"
      "set grid\nset key top left\n";
  if (spec.log_x) gp += "set logscale x\n";
  if (spec.log_y) gp += "set logscale y\n";
  for (size_t i = 0; i < order.size(); ++i) gp += "$d" + std::to_string(i) + " << EOD\n" + blocks[order[i]] + "EOD\n";
  gp += "plot ";
  for (size_t i = 0; i < order.size(); ++i)
    gp += std::string(i ? ", \\\n     " : "") + "$d" + std::to_string(i) + " using 1:2 with linespoints lw 2 pt 7 title " +
          gnuplot_string(spec.series.empty() ? order[i] : spec.series + " " + order[i]);
  gp += "\n";
  const std::string script = study_ + ".gp";
  plot::write_file(dir / script, gp);
  if (!plot::run_gnuplot(dir, script)) throw Error("gnuplot failed on " + script, (dir / script).string());
  std::error_code ec;
  if (std::filesystem::file_size(dir / (study_ + ".png"), ec) == 0 || ec)
    throw Error("gnuplot wrote no image", (dir / (study_ + ".png")).string());
}

void StudyReport::write_markdown(const std::filesystem::path& dir, const std::string& intro,
                                 const std::string& findings) const {
  std::string md = "# " + study_ + "\n\n" + intro + "\n\n";
  const auto h = header();
  const auto line = [&](const std::vector<std::string>& v) {
    md += "|";
    for (const auto& c : v) md += " " + c + " |";
    md += "\n";
  };
  line(h);
  md += "|";
  for (size_t i = 0; i < h.size(); ++i) md += "---|";
  md += "\n";
  for (const auto& r : rows_) line(r);
  md += "\nPlot: `" + study_ + ".png`; data: `" + study_ + ".csv`. SensorCL " + version() + ", commit " +
        source_commit() + ".\n";
  if (!findings.empty()) md += "\n" + findings + "\n";
  plot::write_file(dir / (study_ + ".md"), md);
}

Progress::Progress(std::string study, size_t total)
    : study_(std::move(study)), total_(total), tty_(isatty(STDERR_FILENO) == 1) {}

Progress::~Progress() {
  if (tty_ && done_ > 0) std::cerr << "\r" << study_ << ": " << done_ << "/" << total_ << " done\033[K\n";
}

void Progress::step(const std::string& label) {
  ++done_;
  if (!tty_) {
    std::cerr << study_ << " " << done_ << "/" << total_ << " " << label << "\n";
    return;
  }
  constexpr size_t kWidth = 24;
  const size_t filled = total_ ? std::min(kWidth, (done_ - 1) * kWidth / total_) : 0;
  std::cerr << "\r" << study_ << " [" << std::string(filled, '#') << std::string(kWidth - filled, '.') << "] "
            << done_ << "/" << total_ << " " << label << "\033[K" << std::flush;
}

}  // namespace sensorcl::bench
