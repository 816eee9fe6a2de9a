#include "dsc/eval/plot.hpp"

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>

#include "dsc/atomic_file.hpp"
#include "dsc/error.hpp"

namespace dsc::eval {

bool plots_available() { return true; }

namespace {

struct Rgb {
  double r, g, b;
};
// A qualitative palette (Tableau 10).
const Rgb kPalette[] = {{0.12, 0.47, 0.71}, {1.00, 0.50, 0.05}, {0.17, 0.63, 0.17}, {0.84, 0.15, 0.16},
                        {0.58, 0.40, 0.74}, {0.55, 0.34, 0.29}, {0.89, 0.47, 0.76}, {0.50, 0.50, 0.50}};

using Surface = std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)>;
using Context = std::unique_ptr<cairo_t, decltype(&cairo_destroy)>;

struct Canvas {
  Surface surface{nullptr, cairo_surface_destroy};
  Context cr{nullptr, cairo_destroy};
  Canvas(int w, int h) {
    if (w < 100 || h < 100) throw Error("plot size must be at least 100 x 100 pixels");
    surface.reset(cairo_image_surface_create(CAIRO_FORMAT_RGB24, w, h));
    cr.reset(cairo_create(surface.get()));
    cairo_set_source_rgb(cr.get(), 1, 1, 1);
    cairo_paint(cr.get());
    cairo_select_font_face(cr.get(), "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  }
  cairo_t* operator*() const { return cr.get(); }
  void save(const std::filesystem::path& png) {
    cairo_surface_flush(surface.get());
    std::string bytes;
    const auto status = cairo_surface_write_to_png_stream(
        surface.get(),
        [](void* closure, const unsigned char* data, unsigned int length) {
          static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
          return CAIRO_STATUS_SUCCESS;
        },
        &bytes);
    if (status != CAIRO_STATUS_SUCCESS)
      throw file_error(png.string(), std::string("cairo cannot encode PNG: ") + cairo_status_to_string(status));
    write_file_atomic(png, bytes);
  }
};

void text(cairo_t* cr, double x, double y, const std::string& s, double size, double align = 0.0) {
  cairo_set_font_size(cr, size);
  cairo_text_extents_t ext;
  cairo_text_extents(cr, s.c_str(), &ext);
  cairo_move_to(cr, x - align * ext.width, y);
  cairo_show_text(cr, s.c_str());
}

std::string fmt(double v, const char* f = "%.2f") {
  char buf[32];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// Axes box with ticks for [x0,x1] x [y0,y1] mapped into the plot area.
struct Axes {
  double px0, py0, pw, ph;  // plot area (pixels), y down
  double x0, x1, y0, y1;    // data range
  double X(double x) const { return px0 + (x - x0) / (x1 - x0) * pw; }
  double Y(double y) const { return py0 + ph - (y - y0) / (y1 - y0) * ph; }
  void draw(cairo_t* cr, const std::string& xlabel, const std::string& ylabel, const char* tick_fmt) const {
    cairo_set_source_rgb(cr, 0.9, 0.9, 0.9);
    cairo_set_line_width(cr, 1);
    for (int i = 0; i <= 5; ++i) {
      const double fx = px0 + pw * i / 5, fy = py0 + ph * i / 5;
      cairo_move_to(cr, fx, py0);
      cairo_line_to(cr, fx, py0 + ph);
      cairo_move_to(cr, px0, fy);
      cairo_line_to(cr, px0 + pw, fy);
    }
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_rectangle(cr, px0, py0, pw, ph);
    cairo_stroke(cr);
    for (int i = 0; i <= 5; ++i) {
      text(cr, px0 + pw * i / 5, py0 + ph + 16, fmt(x0 + (x1 - x0) * i / 5, tick_fmt), 11, 0.5);
      text(cr, px0 - 6, py0 + ph - ph * i / 5 + 4, fmt(y0 + (y1 - y0) * i / 5, tick_fmt), 11, 1.0);
    }
    text(cr, px0 + pw / 2, py0 + ph + 36, xlabel, 13, 0.5);
    cairo_save(cr);
    cairo_move_to(cr, px0 - 44, py0 + ph / 2);
    cairo_rotate(cr, -M_PI / 2);
    cairo_set_font_size(cr, 13);
    cairo_text_extents_t ext;
    cairo_text_extents(cr, ylabel.c_str(), &ext);
    cairo_rel_move_to(cr, -ext.width / 2, 0);
    cairo_show_text(cr, ylabel.c_str());
    cairo_restore(cr);
  }
};

void legend_entry(cairo_t* cr, double x, double y, const Rgb& c, const std::string& label, bool line) {
  cairo_set_source_rgb(cr, c.r, c.g, c.b);
  if (line) {
    cairo_set_line_width(cr, 2.5);
    cairo_move_to(cr, x, y - 4);
    cairo_line_to(cr, x + 22, y - 4);
    cairo_stroke(cr);
  } else {
    cairo_arc(cr, x + 11, y - 4, 4, 0, 2 * M_PI);
    cairo_fill(cr);
  }
  cairo_set_source_rgb(cr, 0, 0, 0);
  text(cr, x + 28, y, label, 12);
}

}  // namespace

void plot_pr_curves(const std::filesystem::path& png, const std::string& title, const std::vector<PrSeries>& series,
                    const PlotConfig& config) {
  Canvas canvas(config.width, config.height);
  cairo_t* cr = *canvas;
  const double m = config.margin;
  Axes ax{m, m, config.width - 1.6 * m, config.height - 2.0 * m, 0, 1, 0, 1};
  ax.draw(cr, "Recall", "Precision", "%.1f");
  cairo_set_source_rgb(cr, 0, 0, 0);
  text(cr, config.width / 2.0, m * 0.6, title, 15, 0.5);
  cairo_rectangle(cr, ax.px0, ax.py0, ax.pw, ax.ph);
  cairo_clip(cr);
  for (std::size_t s = 0; s < series.size(); ++s) {
    const auto& c = series[s].curve;
    const Rgb col = kPalette[s % (sizeof kPalette / sizeof kPalette[0])];
    cairo_set_source_rgb(cr, col.r, col.g, col.b);
    cairo_set_line_width(cr, 2.0);
    // Points ascend in threshold / descend in recall; draw from the sentinel (R 0) upwards.
    for (std::size_t k = c.precision.size(); k-- > 0;) {
      const double x = ax.X(c.recall[k]), y = ax.Y(c.precision[k]);
      if (k + 1 == c.precision.size()) cairo_move_to(cr, x, y);
      else cairo_line_to(cr, x, y);
    }
    cairo_stroke(cr);
  }
  cairo_reset_clip(cr);
  for (std::size_t s = 0; s < series.size(); ++s)
    legend_entry(cr, ax.px0 + 12, ax.py0 + ax.ph - 14 - 18.0 * double(series.size() - 1 - s),
                 kPalette[s % (sizeof kPalette / sizeof kPalette[0])], series[s].label, true);
  canvas.save(png);
}

namespace {
// Axes over [x0, x1] x [y0, y1] with equal scales on both, centred in the plot area.
Axes equal_axes(double x0, double x1, double y0, double y1, const PlotConfig& config) {
  const double m = config.margin;
  const double pw = config.width - 1.6 * m, ph = config.height - 2.0 * m;
  const double span = std::max({x1 - x0, y1 - y0, 1.0}) * 1.05;
  const double sx = span * std::max(1.0, pw / ph), sy = span * std::max(1.0, ph / pw);
  const double cx = (x0 + x1) / 2, cy = (y0 + y1) / 2;
  return Axes{m, m, pw, ph, cx - sx / 2, cx + sx / 2, cy - sy / 2, cy + sy / 2};
}
}  // namespace

LoopCounts plot_loops(const std::filesystem::path& png, const std::string& title, const Trajectory& trajectory,
                      const std::vector<Pair>& pairs, const std::vector<double>& scores, double threshold,
                      const PlotConfig& config) {
  if (pairs.size() != scores.size())
    throw Error("plot_loops: " + std::to_string(pairs.size()) + " pairs but " + std::to_string(scores.size()) + " scores",
                Error::Kind::Internal);
  if (trajectory.size() == 0) throw Error("plot_loops: empty trajectory");
  double xmin = std::numeric_limits<double>::max(), xmax = -xmin, zmin = xmin, zmax = -xmin;
  for (std::size_t i = 0; i < trajectory.size(); ++i) {
    const auto p = trajectory.ground_xz(i);
    xmin = std::min(xmin, p.x());
    xmax = std::max(xmax, p.x());
    zmin = std::min(zmin, p.y());
    zmax = std::max(zmax, p.y());
  }
  const double m = config.margin;
  const Axes ax = equal_axes(xmin, xmax, zmin, zmax, config);
  Canvas canvas(config.width, config.height);
  cairo_t* cr = *canvas;
  ax.draw(cr, "x (m)", "z (m)", "%.0f");
  cairo_set_source_rgb(cr, 0, 0, 0);
  text(cr, config.width / 2.0, m * 0.6, title, 15, 0.5);
  cairo_set_source_rgb(cr, 0.55, 0.55, 0.55);
  cairo_set_line_width(cr, 1.2);
  for (std::size_t i = 0; i < trajectory.size(); ++i) {
    const auto p = trajectory.ground_xz(i);
    if (i == 0) cairo_move_to(cr, ax.X(p.x()), ax.Y(p.y()));
    else cairo_line_to(cr, ax.X(p.x()), ax.Y(p.y()));
  }
  cairo_stroke(cr);
  const Rgb green{0.1, 0.65, 0.2}, red{0.85, 0.1, 0.1}, orange{1.0, 0.6, 0.0};
  LoopCounts counts;
  auto dot = [&](std::uint32_t f, const Rgb& c, double r) {
    const auto p = trajectory.ground_xz(f);
    cairo_set_source_rgb(cr, c.r, c.g, c.b);
    cairo_arc(cr, ax.X(p.x()), ax.Y(p.y()), r, 0, 2 * M_PI);
    cairo_fill(cr);
  };
  // Missed first (underneath), then true positives, then false positives on top.
  for (int pass = 0; pass < 3; ++pass) {
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      const Pair& p = pairs[k];
      if (p.query >= trajectory.size() || p.database >= trajectory.size())
        throw Error("plot_loops: pair frame out of range of the trajectory");
      const bool detected = scores[k] >= threshold;
      if (pass == 0 && p.label == 1 && !detected) {
        dot(p.query, orange, 2.5);
        ++counts.missed;
      } else if (pass == 1 && p.label == 1 && detected) {
        dot(p.query, green, 3.0);
        ++counts.true_positives;
      } else if (pass == 2 && p.label == 0 && detected) {
        const auto a = trajectory.ground_xz(p.query), b = trajectory.ground_xz(p.database);
        cairo_set_source_rgba(cr, red.r, red.g, red.b, 0.5);
        cairo_set_line_width(cr, 0.8);
        cairo_move_to(cr, ax.X(a.x()), ax.Y(a.y()));
        cairo_line_to(cr, ax.X(b.x()), ax.Y(b.y()));
        cairo_stroke(cr);
        dot(p.query, red, 3.0);
        ++counts.false_positives;
      }
    }
  }
  const double lx = ax.px0 + 12, ly = ax.py0 + 20;
  legend_entry(cr, lx, ly, green, "true positive (" + std::to_string(counts.true_positives) + ")", false);
  legend_entry(cr, lx, ly + 18, red, "false positive (" + std::to_string(counts.false_positives) + ")", false);
  legend_entry(cr, lx, ly + 36, orange, "missed positive (" + std::to_string(counts.missed) + ")", false);
  cairo_set_source_rgb(cr, 0, 0, 0);
  text(cr, lx, ly + 56, "threshold " + fmt(threshold, "%.4g"), 12);
  canvas.save(png);
  return counts;
}

void plot_trajectories(const std::filesystem::path& png, const std::string& title,
                       const std::vector<TrajectoryLine>& lines,
                       const std::vector<std::pair<std::size_t, std::size_t>>& loops, std::size_t loops_on,
                       const PlotConfig& config) {
  double xmin = std::numeric_limits<double>::max(), xmax = -xmin, ymin = xmin, ymax = -xmin;
  for (const auto& l : lines)
    for (const auto& p : l.xy) {
      xmin = std::min(xmin, p.x());
      xmax = std::max(xmax, p.x());
      ymin = std::min(ymin, p.y());
      ymax = std::max(ymax, p.y());
    }
  if (xmin > xmax) throw Error("plot_trajectories: no position to draw");
  const double m = config.margin;
  const Axes ax = equal_axes(xmin, xmax, ymin, ymax, config);
  Canvas canvas(config.width, config.height);
  cairo_t* cr = *canvas;
  ax.draw(cr, "x (m)", "y (m)", "%.0f");
  cairo_set_source_rgb(cr, 0, 0, 0);
  text(cr, config.width / 2.0, m * 0.6, title, 15, 0.5);
  const std::size_t np = sizeof kPalette / sizeof kPalette[0];
  if (loops_on < lines.size()) {
    const auto& xy = lines[loops_on].xy;
    const Rgb c = kPalette[3];
    cairo_set_source_rgba(cr, c.r, c.g, c.b, 0.35);
    cairo_set_line_width(cr, 0.7);
    for (const auto& [a, b] : loops) {
      if (a >= xy.size() || b >= xy.size()) throw Error("plot_trajectories: a loop names a frame beyond the line");
      cairo_move_to(cr, ax.X(xy[a].x()), ax.Y(xy[a].y()));
      cairo_line_to(cr, ax.X(xy[b].x()), ax.Y(xy[b].y()));
    }
    cairo_stroke(cr);
  }
  for (std::size_t k = 0; k < lines.size(); ++k) {
    const Rgb c = kPalette[k % np];
    cairo_set_source_rgb(cr, c.r, c.g, c.b);
    cairo_set_line_width(cr, 1.4);
    const auto& xy = lines[k].xy;
    for (std::size_t i = 0; i < xy.size(); ++i) {
      if (i == 0) cairo_move_to(cr, ax.X(xy[i].x()), ax.Y(xy[i].y()));
      else cairo_line_to(cr, ax.X(xy[i].x()), ax.Y(xy[i].y()));
    }
    cairo_stroke(cr);
    legend_entry(cr, ax.px0 + 12, ax.py0 + 20 + 18.0 * double(k), c, lines[k].label, true);
  }
  if (loops_on < lines.size())
    legend_entry(cr, ax.px0 + 12, ax.py0 + 20 + 18.0 * double(lines.size()), kPalette[3],
                 std::to_string(loops.size()) + " loop closures (on " + lines[loops_on].label + ")", true);
  canvas.save(png);
}

}  // namespace dsc::eval
