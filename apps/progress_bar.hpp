#pragma once
// A fraction-done bar on stderr for batch commands (sweep, compare): redrawn in place on a
// terminal, one line per tenth otherwise (logs, CI), so progress is visible either way.
#include <string>

namespace so3nmpc::cli {

class ProgressBar {
 public:
  explicit ProgressBar(std::string label);
  ~ProgressBar();
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  /// `fraction` in [0, 1]; `detail` is appended ("412/1003, 0 failed").
  void update(double fraction, const std::string& detail = {});
  /// Ends the bar's line (also done by the destructor).
  void finish();

 private:
  std::string label_;
  bool tty_;
  bool open_ = false;
  int last_tenth_ = -1;
  int last_permille_ = -1;
};

}  // namespace so3nmpc::cli
