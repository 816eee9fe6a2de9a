// Bird's-eye-view PNG of point clouds (cairo).
#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "dsc/atomic_file.hpp"
#include "dsc/error.hpp"
#include "dsc/sim/scan_stats.hpp"

namespace dsc::sim {

namespace {
cairo_status_t append_png(void* closure, const unsigned char* data, unsigned int length) {
  static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}
}  // namespace

void write_bev_png(const std::filesystem::path& path,
                   const std::vector<std::pair<std::string, const PointCloud*>>& panels, double half_extent,
                   int panel_pixels) {
  if (panels.empty() || panel_pixels < 16 || half_extent <= 0) throw Error("write_bev_png: nothing to draw");
  const int W = panel_pixels * static_cast<int>(panels.size()), H = panel_pixels + 28;
  cairo_surface_t* surf = cairo_image_surface_create(CAIRO_FORMAT_RGB24, W, H);
  cairo_t* cr = cairo_create(surf);
  cairo_set_source_rgb(cr, 0.05, 0.05, 0.08);
  cairo_paint(cr);
  const double scale = panel_pixels / (2.0 * half_extent);
  for (std::size_t k = 0; k < panels.size(); ++k) {
    const double x0 = static_cast<double>(k) * panel_pixels;
    cairo_set_source_rgb(cr, 0.9, 0.9, 0.9);
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, 15);
    cairo_move_to(cr, x0 + 8, 19);
    cairo_show_text(cr, panels[k].first.c_str());
    if (!panels[k].second) continue;
    for (const auto& p : panels[k].second->points) {
      if (std::abs(p.x) > half_extent || std::abs(p.y) > half_extent) continue;
      // x forward = up in the image, y left = left.
      const double u = x0 + (half_extent - p.y) * scale, v = 28 + (half_extent - p.x) * scale;
      const double h = std::clamp((p.z + 2.0) / 6.0, 0.0, 1.0);  // -2 m blue ... +4 m red
      cairo_set_source_rgb(cr, 0.2 + 0.8 * h, 0.9 - 0.6 * std::abs(h - 0.5), 1.0 - 0.8 * h);
      cairo_rectangle(cr, u, v, 1.0, 1.0);
      cairo_fill(cr);
    }
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_arc(cr, x0 + half_extent * scale, 28 + half_extent * scale, 3, 0, 6.3);
    cairo_fill(cr);
  }
  std::string png;
  cairo_surface_flush(surf);
  const cairo_status_t st = cairo_surface_write_to_png_stream(surf, append_png, &png);
  cairo_destroy(cr);
  cairo_surface_destroy(surf);
  if (st != CAIRO_STATUS_SUCCESS) throw file_error(path.string(), "cairo could not encode the PNG");
  write_file_atomic(path, png);
}

}  // namespace dsc::sim
