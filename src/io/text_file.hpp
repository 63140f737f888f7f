#pragma once
// Private to io: write a whole text file or throw naming it.
#include <fstream>
#include <stdexcept>
#include <string>

namespace so3nmpc::detail {

/// Writes `text` to `path`; `what` names the file's role in the message ("compare table").
inline void writeTextFile(const std::string& path, const std::string& text, const char* what) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error(std::string("cannot write ") + what + " '" + path + "'");
  f << text;
  f.close();
  if (!f) throw std::runtime_error(std::string("error while writing ") + what + " '" + path + "'");
}

}  // namespace so3nmpc::detail
