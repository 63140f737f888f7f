#pragma once
// Header-only reader for the Maros-Meszaros QP text layout of ../shared/data/qp/maros_meszaros:
//
//   # comment lines (any number, anywhere)
//   n m
//   r <constant>
//   P <nnz>          then nnz lines "i j v" (0-based, full symmetric P, duplicates summed)
//   q                then n lines
//   A <nnz>          then nnz lines "i j v" (A is m×n)
//   l                then m lines   ("inf"/"-inf" allowed)
//   u                then m lines
//
// Problem: minimise ½xᵀPx + qᵀx + r subject to l ≤ Ax ≤ u, the last n rows of A being the identity
// (the variable bounds). toDenseQp() maps those rows to lb/ub and keeps the others as rows.
#include <Eigen/Core>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <istream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>

#include "so3nmpc/qp/dense_qp.hpp"

namespace so3nmpc::testing {

/// One problem as stored in the file.
struct MarosMeszarosQp {
  std::string name;
  int n = 0;
  int m = 0;
  double r = 0.0;
  Eigen::MatrixXd P;
  Eigen::VectorXd q;
  Eigen::MatrixXd A;  ///< m×n, the last n rows being the identity
  Eigen::VectorXd l;
  Eigen::VectorXd u;
};

namespace detail {

/// Whitespace tokens with their line numbers; '#' starts a comment to the end of the line.
class TokenReader {
 public:
  TokenReader(std::istream& in, std::string source) : in_(in), source_(std::move(source)) {}

  std::string next(const char* what) {
    std::string tok;
    while (!(line_stream_ >> tok)) {
      std::string line;
      if (!std::getline(in_, line)) fail(std::string("unexpected end of file, expected ") + what);
      ++line_no_;
      const auto hash = line.find('#');
      if (hash != std::string::npos) line.erase(hash);
      line_stream_.clear();
      line_stream_.str(line);
    }
    return tok;
  }

  double number(const char* what) {
    const std::string tok = next(what);
    char* end = nullptr;
    const double v = std::strtod(tok.c_str(), &end);
    if (end == tok.c_str() || *end != '\0' || std::isnan(v)) {
      fail(std::string("expected ") + what + ", got '" + tok + "'");
    }
    return v;
  }

  int integer(const char* what, int lo, int hi) {
    const std::string tok = next(what);
    char* end = nullptr;
    const long v = std::strtol(tok.c_str(), &end, 10);
    if (end == tok.c_str() || *end != '\0' || v < lo || v > hi) {
      fail(std::string("expected ") + what + " in [" + std::to_string(lo) + ", " +
           std::to_string(hi) + "], got '" + tok + "'");
    }
    return static_cast<int>(v);
  }

  void keyword(const char* word) {
    const std::string tok = next(word);
    if (tok != word) fail(std::string("expected section '") + word + "', got '" + tok + "'");
  }

  /// Fails unless nothing but comments and blank space remain.
  void expectEnd() {
    std::string tok;
    if (line_stream_ >> tok) fail("trailing data '" + tok + "'");
    std::string line;
    while (std::getline(in_, line)) {
      ++line_no_;
      const auto hash = line.find('#');
      if (hash != std::string::npos) line.erase(hash);
      std::istringstream s(line);
      if (s >> tok) fail("trailing data '" + tok + "'");
    }
  }

  [[noreturn]] void fail(const std::string& why) const {
    throw std::runtime_error(source_ + ":" + std::to_string(line_no_) + ": " + why);
  }

 private:
  std::istream& in_;
  std::string source_;
  std::istringstream line_stream_;
  int line_no_ = 0;
};

inline void readTriplets(TokenReader& t, Eigen::MatrixXd& M, const char* section) {
  t.keyword(section);
  const int nnz = t.integer("nnz", 0, 100000000);
  for (int k = 0; k < nnz; ++k) {
    const int i = t.integer("row index", 0, static_cast<int>(M.rows()) - 1);
    const int j = t.integer("column index", 0, static_cast<int>(M.cols()) - 1);
    const double v = t.number("value");
    if (!std::isfinite(v)) t.fail(std::string(section) + " entry is not finite");
    M(i, j) += v;
  }
}

inline void readVector(TokenReader& t, Eigen::VectorXd& v, const char* section) {
  t.keyword(section);
  for (int k = 0; k < v.size(); ++k) v[k] = t.number(section);
}

}  // namespace detail

/// Parses one problem. Throws std::runtime_error "source:line: reason" on malformed input.
inline MarosMeszarosQp parseMarosMeszaros(std::istream& in, const std::string& source,
                                          const std::string& name) {
  detail::TokenReader t(in, source);
  MarosMeszarosQp p;
  p.name = name;
  p.n = t.integer("n", 1, 1000000);
  p.m = t.integer("m", p.n, 1000000);
  t.keyword("r");
  p.r = t.number("r");
  p.P = Eigen::MatrixXd::Zero(p.n, p.n);
  p.q = Eigen::VectorXd::Zero(p.n);
  p.A = Eigen::MatrixXd::Zero(p.m, p.n);
  p.l = Eigen::VectorXd::Zero(p.m);
  p.u = Eigen::VectorXd::Zero(p.m);
  detail::readTriplets(t, p.P, "P");
  detail::readVector(t, p.q, "q");
  detail::readTriplets(t, p.A, "A");
  detail::readVector(t, p.l, "l");
  detail::readVector(t, p.u, "u");
  t.expectEnd();
  if (!p.P.isApprox(p.P.transpose(), 1e-12)) t.fail("P is not symmetric (both triangles expected)");
  return p;
}

/// Reads a problem file; the name is the file name up to its first '.'.
inline MarosMeszarosQp loadMarosMeszaros(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error("cannot open " + path);
  const auto slash = path.find_last_of('/');
  std::string name = slash == std::string::npos ? path : path.substr(slash + 1);
  name = name.substr(0, name.find('.'));
  return parseMarosMeszaros(f, path, name);
}

/// Splits the file's constraints: the last n rows of A (each must be exactly e_jᵀ) become
/// lb/ub, the first m − n rows stay general constraints. Throws std::runtime_error otherwise.
inline qp::DenseQp toDenseQp(const MarosMeszarosQp& p) {
  const int nc = p.m - p.n;
  for (int j = 0; j < p.n; ++j) {
    Eigen::RowVectorXd e = Eigen::RowVectorXd::Zero(p.n);
    e[j] = 1.0;
    if (p.A.row(nc + j) != e) {
      throw std::runtime_error(p.name + ": row " + std::to_string(nc + j) +
                               " of A is not the identity row of variable " + std::to_string(j));
    }
  }
  qp::DenseQp qp(p.n, nc);
  qp.H = p.P;
  qp.g = p.q;
  qp.A = p.A.topRows(nc);
  qp.lbA = p.l.head(nc);
  qp.ubA = p.u.head(nc);
  qp.lb = p.l.tail(p.n);
  qp.ub = p.u.tail(p.n);
  return qp;
}

/// reference_objectives.csv ("name,fstar" header, then one problem per line) → name → f*.
inline std::map<std::string, double> loadReferenceObjectives(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error("cannot open " + path);
  std::map<std::string, double> refs;
  std::string line;
  std::getline(f, line);
  if (line.rfind("name,fstar", 0) != 0) throw std::runtime_error(path + ": unexpected header '" + line + "'");
  while (std::getline(f, line)) {
    if (line.empty()) continue;
    const auto comma = line.find(',');
    if (comma == std::string::npos) throw std::runtime_error(path + ": bad line '" + line + "'");
    refs[line.substr(0, comma)] = std::stod(line.substr(comma + 1));
  }
  return refs;
}

}  // namespace so3nmpc::testing
