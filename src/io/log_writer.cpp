#include "so3nmpc/io/log_writer.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

namespace so3nmpc {

std::vector<std::string> logColumns(int rotor_count) {
  std::vector<std::string> c = {"t_s"};
  const char* xyz[] = {"x", "y", "z"};
  auto vec = [&](const std::string& prefix, const std::string& unit) {
    for (const char* a : xyz) c.push_back(prefix + a + unit);
  };
  auto mat = [&](const std::string& prefix) {
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 3; ++k) c.push_back(prefix + std::to_string(r) + std::to_string(k));
  };
  vec("p_", "_m");
  vec("v_", "_m_s");
  for (const char* q : {"q_w", "q_x", "q_y", "q_z"}) c.push_back(q);
  mat("R_WB_");
  vec("omega_", "_rad_s");
  vec("p_ref_", "_m");
  vec("v_ref_", "_m_s");
  c.push_back("yaw_ref_rad");
  mat("R_d_");
  vec("omega_d_", "_rad_s");
  c.push_back("thrust_d_N");
  for (int i = 0; i < rotor_count; ++i) c.push_back("thrust_cmd_" + std::to_string(i) + "_N");
  for (int i = 0; i < rotor_count; ++i) c.push_back("thrust_" + std::to_string(i) + "_N");
  for (const char* s :
       {"status", "command_valid", "compute_time_us", "qp_iterations", "objective", "max_slack",
        "governed", "spin_target", "recovery_law"}) {
    c.push_back(s);
  }
  return c;
}

namespace {

class RowWriter {
 public:
  explicit RowWriter(std::ostream& out) : out_(out) {}
  void num(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.10g", v);
    sep();
    out_ << buf;
  }
  void text(const char* s) {
    sep();
    out_ << s;
  }
  void vec(const Vec3& v) {
    for (int i = 0; i < 3; ++i) num(v(i));
  }
  void mat(const Mat3& m) {
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 3; ++k) num(m(r, k));
  }
  void rotors(const RotorVec& f, int n) {
    for (int i = 0; i < n; ++i) num(i < f.size() ? f(i) : std::nan(""));
  }
  void end() {
    out_ << '\n';
    first_ = true;
  }

 private:
  void sep() {
    if (!first_) out_ << ',';
    first_ = false;
  }
  std::ostream& out_;
  bool first_ = true;
};

}  // namespace

void writeLogCsv(const RunLog& log, std::ostream& out) {
  const std::vector<std::string> cols = logColumns(log.rotor_count);
  for (std::size_t i = 0; i < cols.size(); ++i) out << (i ? "," : "") << cols[i];
  out << '\n';
  RowWriter w(out);
  for (const LogRow& r : log.rows) {
    w.num(r.t_s);
    w.vec(r.p_W);
    w.vec(r.v_W);
    for (int i = 0; i < 4; ++i) w.num(r.q_WB(i));
    w.mat(r.R_WB);
    w.vec(r.omega_B);
    w.vec(r.p_ref_W);
    w.vec(r.v_ref_W);
    w.num(r.yaw_ref_rad);
    w.mat(r.R_d);
    w.vec(r.omega_d);
    w.num(r.thrust_d_N);
    w.rotors(r.thrust_cmd_N, log.rotor_count);
    w.rotors(r.thrust_N, log.rotor_count);
    w.text(toString(r.status));
    w.num(r.command_valid ? 1.0 : 0.0);
    w.num(r.compute_time_us);
    w.num(r.qp_iterations);
    w.num(r.objective);
    w.num(r.max_slack);
    w.num(r.governed ? 1.0 : 0.0);
    w.num(r.spin_target ? 1.0 : 0.0);
    w.num(r.recovery_law ? 1.0 : 0.0);
    w.end();
  }
}

void writeLogCsv(const RunLog& log, const std::string& path) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error("cannot write log '" + path + "'");
  writeLogCsv(log, f);
  f.close();
  if (!f) throw std::runtime_error("error while writing log '" + path + "'");
}

}  // namespace so3nmpc
