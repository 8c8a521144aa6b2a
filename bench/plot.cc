#include "plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <cairo-svg.h>
#include <cairo.h>

namespace pto::bench {

namespace {

constexpr double kWidth = 900.0;
constexpr double kPanelHeight = 300.0;
constexpr double kMarginLeft = 80.0, kMarginRight = 190.0, kMarginTop = 50.0;
constexpr double kGap = 45.0, kMarginBottom = 86.0;

struct Rgb {
  double r, g, b;
};
// Okabe-Ito colours: distinguishable for colour-blind readers.
const Rgb kColours[] = {{0.0, 0.447, 0.698}, {0.835, 0.369, 0.0}, {0.0, 0.620, 0.451},
                        {0.800, 0.475, 0.655}, {0.337, 0.706, 0.914}, {0.902, 0.624, 0.0}};

const Rgb& colour(std::size_t i) { return kColours[i % (sizeof(kColours) / sizeof(kColours[0]))]; }

void text(cairo_t* cr, double x, double y, const std::string& s, double size, double align_x,
          double align_y, bool bold = false) {
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  cairo_text_extents_t ext;
  cairo_text_extents(cr, s.c_str(), &ext);
  cairo_move_to(cr, x - align_x * ext.width - ext.x_bearing,
                y - align_y * ext.height - ext.y_bearing);
  cairo_show_text(cr, s.c_str());
}

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}

/// Tick values: powers of ten with 2 and 5 between (log), or a 1-2-5 step (linear).
std::vector<double> ticks(double lo, double hi, bool log) {
  std::vector<double> out;
  if (log) {
    for (double decade = std::pow(10.0, std::floor(std::log10(lo))); decade <= hi; decade *= 10) {
      for (double m : {1.0, 2.0, 5.0}) {
        const double v = decade * m;
        if (v >= lo * 0.999 && v <= hi * 1.001) out.push_back(v);
      }
    }
    return out;
  }
  const double raw = (hi - lo) / 6.0;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (mag * m >= raw) {
      step = mag * m;
      break;
    }
  }
  for (double v = std::ceil(lo / step) * step; v <= hi + 1e-9 * step; v += step) out.push_back(v);
  return out;
}

struct Axes {
  double left, top, width, height;
  double x0, x1, y0, y1;
  bool log_x;
  [[nodiscard]] double px(double x) const {
    const double f = log_x ? std::log(x / x0) / std::log(x1 / x0) : (x - x0) / (x1 - x0);
    return left + f * width;
  }
  [[nodiscard]] double py(double y) const {
    return top + height - (std::min(y, y1) - y0) / (y1 - y0) * height;
  }
};

void dataRange(const Panel& panel, double& lo, double& hi) {
  lo = INFINITY;
  hi = -INFINITY;
  for (const auto& c : panel.curves) {
    for (const auto* v : {&c.y, &c.lo, &c.hi}) {
      for (double y : *v) {
        if (std::isfinite(y)) {
          lo = std::min(lo, y);
          hi = std::max(hi, y);
        }
      }
    }
  }
  if (!std::isfinite(lo)) lo = 0.0, hi = 1.0;
  if (hi - lo < 1e-9) hi = lo + 1.0;
  const double pad = 0.05 * (hi - lo);
  lo -= pad;
  hi += pad;
}

void drawPanel(cairo_t* cr, const Figure& fig, const Panel& panel, const Axes& a, bool x_labels) {
  // Frame and grid.
  cairo_set_line_width(cr, 1.0);
  for (double t : ticks(a.y0, a.y1, false)) {
    cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
    cairo_move_to(cr, a.left, a.py(t));
    cairo_line_to(cr, a.left + a.width, a.py(t));
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
    text(cr, a.left - 8, a.py(t), panel.y_percent ? number(std::round(t * 100)) + "%" : number(t),
         12, 1.0, 0.5);
  }
  for (double t : ticks(a.x0, a.x1, fig.log_x)) {
    cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
    cairo_move_to(cr, a.px(t), a.top);
    cairo_line_to(cr, a.px(t), a.top + a.height);
    cairo_stroke(cr);
    if (x_labels) {
      cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
      text(cr, a.px(t), a.top + a.height + 8, number(t), 12, 0.5, 0.0);
    }
  }
  cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
  cairo_rectangle(cr, a.left, a.top, a.width, a.height);
  cairo_stroke(cr);
  cairo_save(cr);
  cairo_translate(cr, a.left - 58, a.top + a.height / 2);
  cairo_rotate(cr, -M_PI / 2);
  text(cr, 0, 0, panel.y_label, 14, 0.5, 0.5);
  cairo_restore(cr);

  cairo_save(cr);
  cairo_rectangle(cr, a.left, a.top, a.width, a.height);
  cairo_clip(cr);
  for (std::size_t i = 0; i < panel.curves.size(); ++i) {
    const Curve& c = panel.curves[i];
    const Rgb& col = colour(i);
    // Band: each run of consecutive points with a band is one closed polygon.
    if (!c.lo.empty()) {
      std::size_t k = 0;
      while (k < c.x.size()) {
        while (k < c.x.size() && std::isnan(c.lo[k])) ++k;
        std::size_t end = k;
        while (end < c.x.size() && !std::isnan(c.lo[end])) ++end;
        if (end > k) {
          // Steps like the line: lower edge forwards, upper edge backwards.
          cairo_move_to(cr, a.px(c.x[k]), a.py(c.lo[k]));
          for (std::size_t j = k + 1; j < end; ++j) {
            cairo_line_to(cr, a.px(c.x[j]), a.py(c.lo[j - 1]));
            cairo_line_to(cr, a.px(c.x[j]), a.py(c.lo[j]));
          }
          cairo_line_to(cr, a.px(c.x[end - 1]), a.py(c.hi[end - 1]));
          for (std::size_t j = end - 1; j > k; --j) {
            cairo_line_to(cr, a.px(c.x[j]), a.py(c.hi[j - 1]));
            cairo_line_to(cr, a.px(c.x[j - 1]), a.py(c.hi[j - 1]));
          }
          cairo_close_path(cr);
          cairo_set_source_rgba(cr, col.r, col.g, col.b, 0.18);
          cairo_fill(cr);
        }
        k = end;
      }
    }
    // Line, broken at NaN, drawn as steps (the value holds until the next sample).
    cairo_set_source_rgb(cr, col.r, col.g, col.b);
    cairo_set_line_width(cr, 2.2);
    bool pen = false;
    for (std::size_t k = 0; k < c.x.size(); ++k) {
      if (std::isnan(c.y[k])) {
        pen = false;
        continue;
      }
      if (pen) {
        cairo_line_to(cr, a.px(c.x[k]), a.py(c.y[k - 1]));
        cairo_line_to(cr, a.px(c.x[k]), a.py(c.y[k]));
      } else {
        cairo_move_to(cr, a.px(c.x[k]), a.py(c.y[k]));
      }
      pen = true;
    }
    cairo_stroke(cr);
  }
  cairo_restore(cr);
}

void drawFigure(cairo_t* cr, const Figure& fig, double height) {
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
  text(cr, kMarginLeft, 20, fig.title, 17, 0.0, 0.0, true);
  const double plot_width = kWidth - kMarginLeft - kMarginRight;
  for (std::size_t p = 0; p < fig.panels.size(); ++p) {
    const Panel& panel = fig.panels[p];
    double lo = 0.0, hi = 0.0;
    dataRange(panel, lo, hi);
    Axes a{kMarginLeft, kMarginTop + p * (kPanelHeight + kGap), plot_width, kPanelHeight,
           fig.x_min, fig.x_max, std::isnan(panel.y_min) ? lo : panel.y_min,
           std::isnan(panel.y_max) ? hi : panel.y_max, fig.log_x};
    drawPanel(cr, fig, panel, a, p + 1 == fig.panels.size());
    // Legend to the right of the panel.
    for (std::size_t i = 0; i < panel.curves.size(); ++i) {
      const Rgb& col = colour(i);
      const double y = a.top + 12 + 24 * i;
      cairo_set_source_rgb(cr, col.r, col.g, col.b);
      cairo_set_line_width(cr, 3.0);
      cairo_move_to(cr, a.left + a.width + 14, y);
      cairo_line_to(cr, a.left + a.width + 38, y);
      cairo_stroke(cr);
      cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
      text(cr, a.left + a.width + 44, y, panel.curves[i].label, 13, 0.0, 0.5);
    }
  }
  cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
  const double bottom = height - kMarginBottom;
  text(cr, kMarginLeft + plot_width / 2, bottom + 30, fig.x_label, 14, 0.5, 0.0);
  cairo_set_source_rgb(cr, 0.35, 0.35, 0.35);
  std::size_t start = 0;
  for (int line = 0; start <= fig.note.size(); ++line) {
    const std::size_t end = std::min(fig.note.find('\n', start), fig.note.size());
    text(cr, kMarginLeft, bottom + 50 + 15 * line, fig.note.substr(start, end - start), 11, 0.0,
         0.0);
    start = end + 1;
  }
}

}  // namespace

bool writeFigure(const Figure& figure, const std::string& path_prefix) {
  const double height = kMarginTop + figure.panels.size() * (kPanelHeight + kGap) - kGap +
                        kMarginBottom;
  bool ok = true;
  {
    cairo_surface_t* svg =
        cairo_svg_surface_create((path_prefix + ".svg").c_str(), kWidth, height);
    cairo_t* cr = cairo_create(svg);
    drawFigure(cr, figure, height);
    cairo_destroy(cr);
    cairo_surface_finish(svg);
    ok = ok && cairo_surface_status(svg) == CAIRO_STATUS_SUCCESS;
    cairo_surface_destroy(svg);
  }
  {
    cairo_surface_t* png = cairo_image_surface_create(
        CAIRO_FORMAT_RGB24, static_cast<int>(kWidth), static_cast<int>(std::ceil(height)));
    cairo_t* cr = cairo_create(png);
    drawFigure(cr, figure, height);
    cairo_destroy(cr);
    ok = ok && cairo_surface_write_to_png(png, (path_prefix + ".png").c_str()) ==
                   CAIRO_STATUS_SUCCESS;
    cairo_surface_destroy(png);
  }
  return ok;
}

}  // namespace pto::bench
