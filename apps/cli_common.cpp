#include "cli_common.hpp"

#include <unistd.h>

#include <cstdio>

#include "so3nmpc/io/vehicle_config.hpp"

namespace so3nmpc::cli {

VehicleParams loadVehicleOrDefault(const std::string& path) {
  return path.empty() ? fireflyParams() : loadVehicleConfig(path);
}

ProgressLine::ProgressLine(std::string label, double duration_s, double min_duration_s)
    : label_(std::move(label)),
      duration_s_(duration_s),
      enabled_(duration_s >= min_duration_s && isatty(STDERR_FILENO) == 1) {}

ProgressLine::~ProgressLine() { finish(); }

void ProgressLine::update(double t_s) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (shown_ && now - last_draw_ < std::chrono::milliseconds(100)) return;
  last_draw_ = now;
  const double pct = duration_s_ > 0.0 ? 100.0 * t_s / duration_s_ : 100.0;
  std::fprintf(stderr, "\r%s  t = %6.2f / %.2f s  %3.0f%%", label_.c_str(), t_s, duration_s_, pct);
  std::fflush(stderr);
  shown_ = true;
}

void ProgressLine::finish() {
  if (!shown_) return;
  // Erase the line so the summary starts clean.
  std::fprintf(stderr, "\r\033[K");
  std::fflush(stderr);
  shown_ = false;
}

}  // namespace so3nmpc::cli
