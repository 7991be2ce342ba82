// Runs the robustness mission (tracking_trial.h) with and without adaptation and writes an SVG of the
// cross-track and depth errors versus time with the plant change marked (docs/img/controller-robustness.svg).
//
//   tracking_plot OUT.svg      prints the error statistics before and after the event for both runs
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "sim/vehicle/tracking_trial.h"

namespace {

using auvkit::sim::TrackingTrial;

struct Series {
  std::string label;
  std::string color;
  const TrackingTrial* trial;
};

std::string fmt(double v, int decimals = 1) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

// One panel: value(sample) against time, symmetric y range +-y_max.
void panel(std::ostringstream& svg, double x0, double y0, double w, double h, double t_max, double y_max,
           const std::string& title, const std::vector<Series>& series, double event_t,
           double (*value)(const auvkit::sim::TrackingSample&)) {
  auto X = [&](double t) { return x0 + w * t / t_max; };
  auto Y = [&](double v) { return y0 + h * 0.5 * (1.0 - std::clamp(v, -y_max, y_max) / y_max); };
  svg << "<rect x='" << x0 << "' y='" << y0 << "' width='" << w << "' height='" << h
      << "' fill='white' stroke='#444'/>\n";
  for (int k = -2; k <= 2; ++k) {
    const double v = y_max * k / 2.0;
    svg << "<line x1='" << x0 << "' x2='" << x0 + w << "' y1='" << Y(v) << "' y2='" << Y(v)
        << "' stroke='#ddd'/>\n<text x='" << x0 - 6 << "' y='" << Y(v) + 4 << "' text-anchor='end'>" << fmt(v, 1)
        << "</text>\n";
  }
  const double tick = t_max > 600 ? 100.0 : 50.0;
  for (double t = 0.0; t <= t_max + 1e-9; t += tick)
    svg << "<line x1='" << X(t) << "' x2='" << X(t) << "' y1='" << y0 + h << "' y2='" << y0 + h + 4
        << "' stroke='#444'/>\n<text x='" << X(t) << "' y='" << y0 + h + 18 << "' text-anchor='middle'>" << fmt(t, 0)
        << "</text>\n";
  svg << "<text x='" << x0 << "' y='" << y0 - 8 << "' font-weight='bold'>" << title << "</text>\n";
  svg << "<line x1='" << X(event_t) << "' x2='" << X(event_t) << "' y1='" << y0 << "' y2='" << y0 + h
      << "' stroke='#000' stroke-dasharray='6,4'/>\n<text x='" << X(event_t) + 4 << "' y='" << y0 + 14
      << "'>event</text>\n";
  for (const Series& s : series) {
    svg << "<polyline fill='none' stroke='" << s.color << "' stroke-width='1.3' points='";
    for (const auto& p : s.trial->samples) svg << fmt(X(p.t_s), 1) << "," << fmt(Y(value(p)), 1) << " ";
    svg << "'/>\n";
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: tracking_plot OUT.svg\n";
    return 2;
  }
  using namespace auvkit::sim;
  const World world = robustness_world();
  TrackingTrial trials[2];
  const double event_t = robustness_event_t_s();
  for (int adaptive = 1; adaptive >= 0; --adaptive) {
    nlohmann::json s = robustness_scenario(adaptive == 1, event_t);
    Config v(s["vehicle"], "robustness", "vehicle"), m(s["mission"], "robustness", "mission");
    VehicleSimulation sim(v, m, world);
    trials[adaptive] = run_tracking_trial(sim, 3.0 * sim.planned_duration_s(), 0.5);
    const TrackingStats before = tracking_stats(trials[adaptive], 0.0, event_t, 20.0);
    const TrackingStats after = tracking_stats(trials[adaptive], event_t, 1e9, 20.0);
    std::printf("%-10s completed %d in %.0f s | before event: cross-track rms %.3f max %.3f, depth rms %.3f max %.3f |"
                " after: cross-track rms %.3f max %.3f, depth rms %.3f max %.3f\n",
                adaptive ? "adaptive" : "fixed PID", trials[adaptive].completed ? 1 : 0, trials[adaptive].end_time_s,
                before.cross_track_rms_m, before.cross_track_max_m, before.depth_rms_m, before.depth_max_m,
                after.cross_track_rms_m, after.cross_track_max_m, after.depth_rms_m, after.depth_max_m);
  }
  const double t_max = std::max(trials[0].end_time_s, trials[1].end_time_s);
  const std::vector<Series> series = {{"adaptive (observer)", "#1f77b4", &trials[1]},
                                      {"fixed-gain PID", "#d62728", &trials[0]}};
  std::ostringstream svg;
  const double W = 900, H = 560;
  svg << "<svg xmlns='http://www.w3.org/2000/svg' width='" << W << "' height='" << H
      << "' font-family='sans-serif' font-size='12'>\n<rect width='100%' height='100%' fill='#fafafa'/>\n";
  svg << "<text x='" << W / 2 << "' y='22' text-anchor='middle' font-size='13' font-weight='bold'>"
      << "4 x 200 m lawnmower at 1.5 m/s. Event: mass +30 %, damping -40 %, added mass +20 %, "
      << "current 0.3 -> 0.5 m/s</text>\n";
  panel(svg, 70, 60, 800, 190, t_max, 4.0, "cross-track error (m)", series, event_t,
        [](const TrackingSample& p) { return p.error.survey_line ? p.error.cross_track_m : 0.0; });
  panel(svg, 70, 310, 800, 190, t_max, 0.2, "depth error (m)", series, event_t,
        [](const TrackingSample& p) { return p.error.depth_error_m; });
  svg << "<text x='" << 70 + 400 << "' y='" << 540 << "' text-anchor='middle'>time (s); cross-track shown on survey "
      << "lines only (0 on turns)</text>\n";
  double lx = 330;
  for (const Series& s : series) {
    svg << "<line x1='" << lx << "' x2='" << lx + 25 << "' y1='40' y2='40' stroke='" << s.color
        << "' stroke-width='2'/><text x='" << lx + 30 << "' y='44'>" << s.label << "</text>\n";
    lx += 180;
  }
  svg << "</svg>\n";
  std::ofstream out(argv[1]);
  out << svg.str();
  if (!out) {
    std::cerr << "tracking_plot: cannot write " << argv[1] << "\n";
    return 1;
  }
  return 0;
}
