#pragma once
// A fraction-done bar on stderr for batch commands (sweep, compare): redrawn in place on a
// terminal; when stderr is not a terminal (logs, CI), one line per tenth if asked for, else
// nothing.
#include <string>

namespace so3nmpc::cli {

class ProgressBar {
 public:
  explicit ProgressBar(std::string label, bool lines_when_not_a_terminal = true);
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
  bool lines_;
  bool open_ = false;
  int last_tenth_ = -1;
  int last_permille_ = -1;
};

}  // namespace so3nmpc::cli
