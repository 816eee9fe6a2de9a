#include "plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include <cairo.h>

#include "dsc/atomic_file.hpp"
#include "dsc/error.hpp"

namespace dsc::train {

namespace {

struct Panel {
  double x0, y0, w, h;        // pixel rectangle of the plot area
  double xmin, xmax, ymin, ymax;
  double px(double x) const { return x0 + (x - xmin) / std::max(1e-12, xmax - xmin) * w; }
  double py(double y) const { return y0 + h - (y - ymin) / std::max(1e-12, ymax - ymin) * h; }
};

void text(cairo_t* cr, double x, double y, const std::string& s, double size = 12) {
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_font_size(cr, size);
  cairo_move_to(cr, x, y);
  cairo_show_text(cr, s.c_str());
}

void axes(cairo_t* cr, const Panel& p, const std::string& title, const std::string& xlabel) {
  cairo_set_source_rgb(cr, 0.85, 0.85, 0.85);
  cairo_set_line_width(cr, 1);
  char buf[32];
  for (int i = 0; i <= 4; ++i) {
    const double y = p.ymin + (p.ymax - p.ymin) * i / 4.0;
    cairo_move_to(cr, p.x0, p.py(y));
    cairo_line_to(cr, p.x0 + p.w, p.py(y));
    cairo_stroke(cr);
    std::snprintf(buf, sizeof buf, "%.3g", y);
    text(cr, p.x0 - 42, p.py(y) + 4, buf, 11);
    cairo_set_source_rgb(cr, 0.85, 0.85, 0.85);
  }
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_rectangle(cr, p.x0, p.y0, p.w, p.h);
  cairo_stroke(cr);
  std::snprintf(buf, sizeof buf, "%.4g", p.xmin);
  text(cr, p.x0, p.y0 + p.h + 16, buf, 11);
  std::snprintf(buf, sizeof buf, "%.4g", p.xmax);
  text(cr, p.x0 + p.w - 30, p.y0 + p.h + 16, buf, 11);
  text(cr, p.x0 + p.w / 2 - 20, p.y0 + p.h + 30, xlabel, 12);
  text(cr, p.x0, p.y0 - 8, title, 14);
}

void polyline(cairo_t* cr, const Panel& p, const std::vector<double>& xs, const std::vector<double>& ys,
              double r, double g, double b, double width) {
  if (xs.empty()) return;
  cairo_set_source_rgb(cr, r, g, b);
  cairo_set_line_width(cr, width);
  cairo_move_to(cr, p.px(xs[0]), p.py(ys[0]));
  for (std::size_t i = 1; i < xs.size(); ++i) cairo_line_to(cr, p.px(xs[i]), p.py(ys[i]));
  cairo_stroke(cr);
  if (xs.size() < 40)
    for (std::size_t i = 0; i < xs.size(); ++i) {
      cairo_arc(cr, p.px(xs[i]), p.py(ys[i]), 3, 0, 6.2832);
      cairo_fill(cr);
    }
}

cairo_status_t append(void* closure, const unsigned char* data, unsigned int length) {
  static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}

}  // namespace

void write_curve_png(const std::filesystem::path& path, const std::vector<EpochStats>& epochs,
                     const std::vector<float>& step_losses) {
  const int W = 1000, H = 420;
  cairo_surface_t* surface = cairo_image_surface_create(CAIRO_FORMAT_RGB24, W, H);
  cairo_t* cr = cairo_create(surface);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);

  // Left: loss against epoch (steps spread evenly over their epochs).
  const double E = std::max<double>(1, static_cast<double>(epochs.size()));
  std::vector<double> sx, sy, ax, ay, ex, ey;
  double ymax = 0;
  const std::size_t S = step_losses.size();
  for (std::size_t i = 0; i < S; ++i) {
    sx.push_back(E * static_cast<double>(i + 1) / static_cast<double>(S));
    sy.push_back(step_losses[i]);
    ymax = std::max(ymax, static_cast<double>(step_losses[i]));
  }
  const std::size_t win = std::max<std::size_t>(1, S / 50);
  double acc = 0;
  for (std::size_t i = 0; i < S; ++i) {
    acc += step_losses[i];
    if (i >= win) acc -= step_losses[i - win];
    if (i + 1 >= win) {
      ax.push_back(sx[i]);
      ay.push_back(acc / static_cast<double>(win));
    }
  }
  for (const auto& e : epochs) {
    ex.push_back(e.epoch);
    ey.push_back(e.loss);
    ymax = std::max(ymax, e.loss);
  }
  const Panel left{60, 40, 400, 320, 0, E, 0, std::max(0.1, ymax * 1.05)};
  axes(cr, left, "lazy quadruplet loss (grey: step, blue: moving avg, red: epoch)", "epoch");
  polyline(cr, left, sx, sy, 0.75, 0.75, 0.75, 0.7);
  polyline(cr, left, ax, ay, 0.1, 0.3, 0.9, 1.5);
  polyline(cr, left, ex, ey, 0.85, 0.1, 0.1, 2);

  // Right: validation F1max and EP per epoch.
  std::vector<double> fx, fy, px, py, vx, vy;
  for (const auto& e : epochs) {
    if (e.average_val_f1 >= 0) {
      vx.push_back(e.epoch);
      vy.push_back(e.average_val_f1);
    }
    if (e.val_f1 >= 0) {
      fx.push_back(e.epoch);
      fy.push_back(e.val_f1);
    }
    if (e.val_ep >= 0) {
      px.push_back(e.epoch);
      py.push_back(e.val_ep);
    }
  }
  const Panel right{560, 40, 400, 320, 0, E, 0, 1};
  axes(cr, right, "validation (green: F1max, orange: EP, purple: average)", "epoch");
  polyline(cr, right, fx, fy, 0.1, 0.6, 0.2, 2);
  polyline(cr, right, px, py, 0.95, 0.55, 0.1, 2);
  polyline(cr, right, vx, vy, 0.55, 0.2, 0.75, 2);

  cairo_destroy(cr);
  std::string png;
  const cairo_status_t status = cairo_surface_write_to_png_stream(surface, append, &png);
  cairo_surface_destroy(surface);
  if (status != CAIRO_STATUS_SUCCESS) throw file_error(path.string(), "cannot encode the PNG");
  write_file_atomic(path, png);
}

}  // namespace dsc::train
