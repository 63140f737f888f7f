#include "progress_bar.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace so3nmpc::cli {

ProgressBar::ProgressBar(std::string label, bool lines_when_not_a_terminal)
    : label_(std::move(label)),
      tty_(isatty(STDERR_FILENO) == 1),
      lines_(lines_when_not_a_terminal) {}

ProgressBar::~ProgressBar() { finish(); }

void ProgressBar::update(double fraction, const std::string& detail) {
  const double f = std::clamp(std::isfinite(fraction) ? fraction : 0.0, 0.0, 1.0);
  if (tty_) {
    // Redraw at most once per permille: a sweep has thousands of cases.
    const int permille = static_cast<int>(std::floor(f * 1000.0));
    if (permille == last_permille_) return;
    last_permille_ = permille;
    constexpr int kWidth = 30;
    const int filled = static_cast<int>(std::round(f * kWidth));
    const std::string bar = std::string(filled, '#') + std::string(kWidth - filled, '.');
    std::fprintf(stderr, "\r\033[K%s [%s] %5.1f%% %s", label_.c_str(), bar.c_str(), 100.0 * f,
                 detail.c_str());
    open_ = true;
  } else if (lines_) {
    const int tenth = static_cast<int>(std::floor(f * 10.0));
    if (tenth == last_tenth_) return;
    last_tenth_ = tenth;
    std::fprintf(stderr, "%s %3d%% %s\n", label_.c_str(), tenth * 10, detail.c_str());
  }
  std::fflush(stderr);
}

void ProgressBar::finish() {
  if (!open_) return;
  std::fprintf(stderr, "\n");
  std::fflush(stderr);
  open_ = false;
}

}  // namespace so3nmpc::cli
