// Failing-sensor line charts (see robustness_figure.h). Each line starts from the evaluation
// its setting equals at the level 0 (flicker and noise: in-modality; switch and fused_cut:
// cross-modal; switch_back: in-modality) and flicker also ends at p = 1 (cross-modal), taken
// from the paper's rows of the same policies (rl/sensor.h states the identities; the unit
// tests check them).
#include "experiment/robustness_figure.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

namespace gwrl::experiment {
namespace {

const char* kModels[] = {"attr", "v", "gw", "gw_nocycle", "clip", "avae"};
const char* kGraded[] = {"flicker", "noise", "switch", "switch_back", "fused_cut"};

std::string colour(const std::string& model) {
  static const std::map<std::string, std::string> c = {
      {"attr", "#7f7f7f"},       {"v", "#bcbd22"},    {"gw", "#2ca02c"},
      {"gw_nocycle", "#98df8a"}, {"clip", "#1f77b4"}, {"avae", "#9467bd"}};
  auto it = c.find(model);
  return it == c.end() ? "#444444" : it->second;
}

std::string num(double v, const char* f = "%.1f") {
  char b[32];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::string axis_name(const std::string& setting) {
  if (setting == "flicker") return "flicker: probability p of the other modality per step";
  if (setting == "noise") return "noise: Gaussian scale s on the training modality";
  if (setting == "switch") return "switch@k: the other modality from step k on";
  if (setting == "switch_back") return "switch_back@k: the training modality from step k on";
  return "fused_cut@k: fused, then the training modality's weight 0 from step k";
}

struct Point {
  double x, mean, low, high;
};

// The paper's aggregate a setting equals at a level, for one line, if present.
const Aggregate* anchor(const std::vector<Aggregate>& aggs, const Aggregate& like, bool cross) {
  for (const auto& a : aggs)
    if (!a.robustness() && a.env == like.env && a.algorithm == like.algorithm &&
        a.regime == like.regime && a.model == like.model &&
        a.train_modality == like.train_modality && (a.test_modality != a.train_modality) == cross)
      return &a;
  return nullptr;
}

std::vector<Point> line(const std::vector<Aggregate>& aggs, const std::string& env,
                        const std::string& algo, const std::string& regime,
                        const std::string& train, const std::string& model,
                        const std::string& setting) {
  std::vector<Point> pts;
  const Aggregate* first = nullptr;
  for (const auto& a : aggs)
    if (a.robustness() && a.env == env && a.algorithm == algo && a.model == model &&
        a.train_modality == train && a.setting == setting &&
        (a.regime == regime || a.regime == "all")) {
      pts.push_back({a.level, a.mean, a.ci_low, a.ci_high});
      if (!first) first = &a;
    }
  if (!first) return pts;
  const bool starts_cross = setting == "switch" || setting == "fused_cut";
  auto add = [&](double x, bool cross) {
    if (std::none_of(pts.begin(), pts.end(), [&](const Point& p) { return p.x == x; }))
      if (const Aggregate* a = anchor(aggs, *first, cross))
        pts.push_back({x, a->mean, a->ci_low, a->ci_high});
  };
  add(0, starts_cross);
  if (setting == "flicker") add(1, true);
  std::sort(pts.begin(), pts.end(), [](const Point& a, const Point& b) { return a.x < b.x; });
  return pts;
}

}  // namespace

std::string robustness_svg(const std::vector<Aggregate>& aggs, const std::string& env,
                           const std::string& algo) {
  std::vector<std::string> settings, regimes, trains;
  for (const char* s : kGraded)
    if (std::any_of(aggs.begin(), aggs.end(), [&](const Aggregate& a) {
          return a.robustness() && a.env == env && a.algorithm == algo && a.setting == s;
        }))
      settings.push_back(s);
  if (settings.empty()) return "";
  for (const auto& a : aggs)
    if (a.robustness() && a.env == env && a.algorithm == algo) {
      if (a.regime != "all" && std::find(regimes.begin(), regimes.end(), a.regime) == regimes.end())
        regimes.push_back(a.regime);
      if (std::find(trains.begin(), trains.end(), a.train_modality) == trains.end())
        trains.push_back(a.train_modality);
    }
  std::sort(regimes.begin(), regimes.end());
  std::sort(trains.begin(), trains.end());
  if (regimes.empty()) regimes.push_back("all");

  const int pw = 300, ph = 170, left = 70, top = 60, gap_x = 50, gap_y = 70, legend = 130;
  const int cols = int(settings.size()), rows = int(regimes.size() * trains.size());
  const int width = left + cols * (pw + gap_x) + legend, height = top + rows * (ph + gap_y) + 20;
  std::ostringstream os;
  os << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
     << "\" font-family=\"sans-serif\" font-size=\"11\">\n"
     << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
     << "<text x=\"" << left << "\" y=\"18\" font-size=\"14\" font-weight=\"bold\">" << env << " - "
     << algo << ": failing sensors, normalised return (random policy = 0), mean over seeds, 95% "
     << "bootstrap band</text>\n"
     << "<text x=\"" << left << "\" y=\"34\" fill=\"#555\">level 0 (and flicker p = 1): the "
     << "in-modality / cross-modal evaluation of the same policies; unimodal lines: the other "
     << "sensor is dead</text>\n";
  int row = 0;
  for (const auto& regime : regimes)
    for (const auto& train : trains) {
      for (int col = 0; col < cols; ++col) {
        const std::string& setting = settings[size_t(col)];
        std::map<std::string, std::vector<Point>> lines;
        double xmax = 0, lo = 0, hi = 0;
        for (const char* m : kModels) {
          auto pts = line(aggs, env, algo, regime, train, m, setting);
          if (pts.empty()) continue;
          for (const auto& p : pts) {
            xmax = std::max(xmax, p.x);
            lo = std::min({lo, p.low, p.mean});
            hi = std::max({hi, p.high, p.mean});
          }
          lines[m] = std::move(pts);
        }
        const int x0 = left + col * (pw + gap_x), y0 = top + row * (ph + gap_y);
        os << "<text x=\"" << x0 << "\" y=\"" << y0 - 8 << "\" font-size=\"12\">" << regime
           << " regime, trained on " << train << "</text>\n";
        if (lines.empty()) continue;
        if (xmax <= 0) xmax = 1;
        if (hi - lo < 1e-9) hi = lo + 1;
        const double pad = 0.06 * (hi - lo);
        lo -= pad;
        hi += pad;
        auto X = [&](double x) { return x0 + pw * x / xmax; };
        auto Y = [&](double y) { return y0 + ph * (hi - y) / (hi - lo); };
        os << "<rect x=\"" << x0 << "\" y=\"" << y0 << "\" width=\"" << pw << "\" height=\"" << ph
           << "\" fill=\"none\" stroke=\"#999\"/>\n";
        for (int t = 0; t <= 4; ++t) {
          const double v = lo + (hi - lo) * t / 4.0, x = xmax * t / 4.0;
          os << "<text x=\"" << x0 - 4 << "\" y=\"" << Y(v) + 4 << "\" text-anchor=\"end\">"
             << num(v, "%.0f") << "</text>\n"
             << "<text x=\"" << X(x) << "\" y=\"" << y0 + ph + 14 << "\" text-anchor=\"middle\">"
             << num(x, "%g") << "</text>\n";
        }
        if (lo < 0 && hi > 0)
          os << "<line x1=\"" << x0 << "\" y1=\"" << Y(0) << "\" x2=\"" << x0 + pw << "\" y2=\""
             << Y(0) << "\" stroke=\"#000\" stroke-dasharray=\"3,3\"/>\n";
        os << "<text x=\"" << x0 + pw / 2 << "\" y=\"" << y0 + ph + 30
           << "\" text-anchor=\"middle\" fill=\"#333\">" << axis_name(setting) << "</text>\n";
        for (const auto& [model, pts] : lines) {
          std::ostringstream band, path;
          for (const auto& p : pts) band << X(p.x) << "," << Y(p.high) << " ";
          for (auto it = pts.rbegin(); it != pts.rend(); ++it)
            band << X(it->x) << "," << Y(it->low) << " ";
          for (const auto& p : pts) path << X(p.x) << "," << Y(p.mean) << " ";
          os << "<polygon points=\"" << band.str() << "\" fill=\"" << colour(model)
             << "\" fill-opacity=\"0.18\" stroke=\"none\"/>\n"
             << "<polyline points=\"" << path.str() << "\" fill=\"none\" stroke=\"" << colour(model)
             << "\" stroke-width=\"2\" data-model=\"" << model << "\"/>\n";
          for (const auto& p : pts)
            os << "<circle cx=\"" << X(p.x) << "\" cy=\"" << Y(p.mean) << "\" r=\"2.5\" fill=\""
               << colour(model) << "\"><title>" << model << " " << setting_label(setting, p.x)
               << ": " << num(p.mean) << " [" << num(p.low) << ", " << num(p.high)
               << "]</title></circle>\n";
        }
      }
      ++row;
    }
  const int lx = left + cols * (pw + gap_x);
  int ly = top;
  for (const char* m : kModels)
    if (std::any_of(aggs.begin(), aggs.end(), [&](const Aggregate& a) {
          return a.robustness() && a.env == env && a.algorithm == algo && a.model == m;
        })) {
      os << "<rect x=\"" << lx << "\" y=\"" << ly - 9 << "\" width=\"14\" height=\"10\" fill=\""
         << colour(m) << "\"/><text x=\"" << lx + 20 << "\" y=\"" << ly << "\">" << m
         << "</text>\n";
      ly += 18;
    }
  os << "</svg>\n";
  return os.str();
}

std::vector<std::string> write_robustness_figures(const std::vector<Aggregate>& aggs,
                                                  const std::string& dir) {
  std::set<std::pair<std::string, std::string>> pairs;
  for (const auto& a : aggs)
    if (a.robustness()) pairs.insert({a.env, a.algorithm});
  std::vector<std::string> paths;
  for (const auto& [env, algo] : pairs) {
    const std::string svg = robustness_svg(aggs, env, algo);
    if (svg.empty()) continue;
    std::filesystem::create_directories(dir);
    const std::string path =
        (std::filesystem::path(dir) / ("robustness_" + env + "_" + algo + ".svg")).string();
    std::ofstream out(path);
    out << svg;
    if (!out) throw std::runtime_error("cannot write " + path);
    paths.push_back(path);
  }
  return paths;
}

}  // namespace gwrl::experiment
