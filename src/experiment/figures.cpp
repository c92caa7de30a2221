// Figure 3 style SVG bar charts (see figures.h).
#include "experiment/figures.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <sstream>

namespace gwrl::experiment {
namespace {

struct Bar {
  const Aggregate* a;
  std::string label;
};

std::string colour(const std::string& model, const std::string& train) {
  static const std::map<std::string, std::pair<std::string, std::string>> c = {
      {"attr", {"#7f7f7f", "#7f7f7f"}}, {"v", {"#bcbd22", "#bcbd22"}},
      {"gw", {"#2ca02c", "#d62728"}},   {"gw_nocycle", {"#98df8a", "#ff9896"}},
      {"clip", {"#1f77b4", "#aec7e8"}}, {"avae", {"#9467bd", "#c5b0d5"}}};
  auto it = c.find(model);
  if (it == c.end()) return "#444444";
  return train == "attr" ? it->second.first : it->second.second;
}

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", v);
  return b;
}

std::string escape(const std::string& s) {
  std::string o;
  for (char ch : s) {
    if (ch == '<')
      o += "&lt;";
    else if (ch == '>')
      o += "&gt;";
    else if (ch == '&')
      o += "&amp;";
    else
      o += ch;
  }
  return o;
}

const char* kModelOrder[] = {"attr", "v", "gw", "gw_nocycle", "clip", "avae"};

std::vector<std::vector<Bar>> panel_sections(const std::vector<Aggregate>& aggs,
                                             const std::string& env, const std::string& algo,
                                             const std::string& regime) {
  std::vector<std::vector<Bar>> sections(3);
  for (const char* m : kModelOrder)
    for (const auto& a : aggs) {
      if (a.env != env || a.algorithm != algo || a.model != m) continue;
      const bool uni = a.setting == "unimodal";
      if (uni ? a.regime != "all" : a.regime != regime) continue;
      const int s = uni ? 0 : a.setting == "multimodal" ? 1 : 2;
      sections[size_t(s)].push_back(
          {&a, a.model + " " + a.train_modality + "\u2192" + a.test_modality});
    }
  return sections;
}

}  // namespace

std::string figure_svg(const std::vector<Aggregate>& all, const std::string& env,
                       const std::string& algo) {
  // The paper's bars only; the failing-sensor rows have their own figure.
  std::vector<Aggregate> aggs;
  std::copy_if(all.begin(), all.end(), std::back_inserter(aggs),
               [](const Aggregate& a) { return !a.robustness(); });
  std::vector<std::string> regimes;
  for (const auto& a : aggs)
    if (a.env == env && a.algorithm == algo && a.regime != "all" &&
        std::find(regimes.begin(), regimes.end(), a.regime) == regimes.end())
      regimes.push_back(a.regime);
  std::sort(regimes.begin(), regimes.end());  // full, low
  if (regimes.empty()) regimes.push_back("all");

  double lo = 0, hi = 0;
  for (const auto& a : aggs)
    if (a.env == env && a.algorithm == algo) {
      lo = std::min({lo, a.ci_low, a.mean});
      hi = std::max({hi, a.ci_high, a.mean});
    }
  if (hi - lo < 1e-9) hi = lo + 1;
  const double pad = 0.08 * (hi - lo);
  lo -= lo < 0 ? pad : 0;
  hi += pad;

  const int bar_w = 18, gap = 4, section_gap = 24, panel_gap = 60, left = 70, top = 50,
            plot_h = 260;
  const int bottom = 110;
  std::vector<int> panel_w;
  for (const auto& r : regimes) {
    auto secs = panel_sections(aggs, env, algo, r);
    int w = 0;
    for (const auto& s : secs) w += int(s.size()) * (bar_w + gap) + section_gap;
    panel_w.push_back(std::max(w, 120));
  }
  int width = left;
  for (int w : panel_w) width += w + panel_gap;
  const int height = top + plot_h + bottom;
  auto y_of = [&](double v) { return top + plot_h * (hi - v) / (hi - lo); };

  std::ostringstream os;
  os << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
     << "\" font-family=\"sans-serif\" font-size=\"11\">\n";
  os << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  os << "<text x=\"" << left << "\" y=\"18\" font-size=\"14\" font-weight=\"bold\">" << escape(env)
     << " - " << escape(algo)
     << ": normalised return (random policy = 0), mean over seeds, 95% bootstrap CI</text>\n";
  int x0 = left;
  for (size_t p = 0; p < regimes.size(); ++p) {
    const auto secs = panel_sections(aggs, env, algo, regimes[p]);
    os << "<text x=\"" << x0 << "\" y=\"38\" font-size=\"12\">" << escape(regimes[p])
       << " data regime</text>\n";
    // axis and grid
    os << "<line x1=\"" << x0 - 6 << "\" y1=\"" << top << "\" x2=\"" << x0 - 6 << "\" y2=\""
       << top + plot_h << "\" stroke=\"black\"/>\n";
    for (int t = 0; t <= 4; ++t) {
      const double v = lo + (hi - lo) * t / 4.0;
      const double y = y_of(v);
      os << "<line x1=\"" << x0 - 9 << "\" y1=\"" << y << "\" x2=\"" << x0 + panel_w[p]
         << "\" y2=\"" << y << "\" stroke=\"#e0e0e0\"/>\n";
      os << "<text x=\"" << x0 - 11 << "\" y=\"" << y + 4 << "\" text-anchor=\"end\">" << num(v)
         << "</text>\n";
    }
    os << "<line x1=\"" << x0 - 6 << "\" y1=\"" << y_of(0) << "\" x2=\"" << x0 + panel_w[p]
       << "\" y2=\"" << y_of(0) << "\" stroke=\"black\"/>\n";
    int x = x0;
    const char* names[] = {"unimodal", "multimodal", "cross-modal"};
    for (size_t s = 0; s < 3; ++s) {
      const int sw = int(secs[s].size()) * (bar_w + gap);
      os << "<text x=\"" << x + sw / 2 << "\" y=\"" << top + plot_h + 100
         << "\" text-anchor=\"middle\">" << names[s] << "</text>\n";
      for (const auto& b : secs[s]) {
        const auto& a = *b.a;
        const double y1 = y_of(std::max(a.mean, 0.0)), y2 = y_of(std::min(a.mean, 0.0));
        os << "<rect x=\"" << x << "\" y=\"" << y1 << "\" width=\"" << bar_w << "\" height=\""
           << std::max(0.5, y2 - y1) << "\" fill=\"" << colour(a.model, a.train_modality)
           << "\"><title>" << escape(b.label) << ": " << num(a.mean) << " [" << num(a.ci_low)
           << ", " << num(a.ci_high) << "], " << a.n << " seeds</title></rect>\n";
        const double cx = x + bar_w / 2.0;
        os << "<line x1=\"" << cx << "\" y1=\"" << y_of(a.ci_low) << "\" x2=\"" << cx << "\" y2=\""
           << y_of(a.ci_high) << "\" stroke=\"black\"/>\n";
        for (double v : {a.ci_low, a.ci_high})
          os << "<line x1=\"" << cx - 4 << "\" y1=\"" << y_of(v) << "\" x2=\"" << cx + 4
             << "\" y2=\"" << y_of(v) << "\" stroke=\"black\"/>\n";
        os << "<text transform=\"translate(" << cx + 3 << "," << top + plot_h + 6
           << ") rotate(60)\" font-size=\"9\">" << escape(b.label) << "</text>\n";
        x += bar_w + gap;
      }
      if (s < 2)
        os << "<line x1=\"" << x + section_gap / 2 - gap << "\" y1=\"" << top << "\" x2=\""
           << x + section_gap / 2 - gap << "\" y2=\"" << top + plot_h
           << "\" stroke=\"#999\" stroke-dasharray=\"4,3\"/>\n";
      x += section_gap;
    }
    x0 += panel_w[p] + panel_gap;
  }
  os << "</svg>\n";
  return os.str();
}

std::vector<std::string> write_figures(const std::vector<Aggregate>& aggs, const std::string& dir) {
  std::set<std::pair<std::string, std::string>> pairs;
  for (const auto& a : aggs)
    if (!a.robustness()) pairs.insert({a.env, a.algorithm});
  std::filesystem::create_directories(dir);
  std::vector<std::string> paths;
  for (const auto& [env, algo] : pairs) {
    const std::string path =
        (std::filesystem::path(dir) / ("fig3_" + env + "_" + algo + ".svg")).string();
    std::ofstream out(path);
    out << figure_svg(aggs, env, algo);
    if (!out) throw std::runtime_error("cannot write " + path);
    paths.push_back(path);
  }
  return paths;
}

}  // namespace gwrl::experiment
