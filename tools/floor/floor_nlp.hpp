#pragma once
// The recovery floor as a multiple-shooting NLP solved by Ipopt (limited-memory Hessian,
// central-difference Jacobians of the interval map), multi-started from several guesses.
//
// Variables [x_0, u_0, x_1, u_1, ..., x_{N-1}, u_{N-1}, x_N, L] (x_0 fixed to the initial
// state). Minimise L subject to x_{k+1} = Phi(x_k, u_k), z_k + L >= 0 (k = 1..N),
// f_min <= u_k <= f_max, L >= 0, and the end conditions on x_N.
#include <cmath>
#include <string>
#include <vector>

#include "floor_model.hpp"

namespace so3floor {

struct SolveOptions {
  int max_iter = 500;
  double max_cpu_s = 60.0;   ///< per Ipopt run
  double tol = 1e-6;
  double constr_viol_tol = 1e-8;
  double feas_tol = 1e-6;    ///< a run's solution counts as feasible below this violation
  double fd_rel = 1e-6;      ///< central-difference step, relative
  int retries = 1;           ///< restart rounds when no start ends feasible
  bool verbose = false;
  int print_level = 0;
};

struct RunResult {
  std::string guess;
  double guess_loss = 0.0, guess_violation = 0.0;
  int status = 0;            ///< Ipopt::ApplicationReturnStatus
  std::string status_name;
  int iterations = 0;
  double seconds = 0.0;
  double L = 0.0;            ///< the NLP's loss variable
  double violation = 0.0;    ///< max unscaled constraint violation of the final point
  bool feasible = false;     ///< violation < feas_tol
  Eigen::MatrixXd U;         ///< commands (N x n)
  // forward re-simulation of U from x0 (no node states)
  double fwd_loss = 0.0;          ///< -min(0, min z over interval ends)
  double fwd_loss_sub = 0.0;      ///< ... over all substeps
  double fwd_end_violation = 0.0; ///< end constraints of the forward pass
};

/// One Ipopt solve from the commands of `g` (nodes initialised by simulating them).
RunResult solveFrom(const FloorModel& model, const Eigen::VectorXd& x0, const Guess& g,
                    const SolveOptions& opt);

/// The multi-start: Ipopt from every guess; the best run whose final point meets all the
/// constraints (violation < feas_tol), by L. With none, restarts (opt.retries rounds) from the
/// runs' final commands; then the least forward-pass loss of a run whose commands meet the end
/// constraints flown forward ("forward_only"), or of a guess that does ("guess_only",
/// unoptimised); with neither, ok = false.
struct CaseResult {
  bool ok = false;         ///< a feasible schedule was found
  bool optimised = false;  ///< ... by an Ipopt run (else it is an unoptimised guess)
  std::string guess, status;
  double loss = NAN;       ///< forward re-simulation: -min(0, min z at interval ends) [m]
  double L = NAN;          ///< the NLP's L (NaN for a guess)
  double loss_sub = NAN;   ///< forward re-simulation over substeps
  double fwd_end_violation = NAN;
  int iterations = 0, feasible_runs = 0;
  double seconds = 0.0;
  Eigen::MatrixXd U;
  std::vector<RunResult> runs;
};
CaseResult solveCase(const FloorModel& model, const Eigen::VectorXd& x0,
                     const std::vector<Guess>& guesses, const SolveOptions& opt);

/// The starts: `extra` (e.g. a log guess) first, then the best `starts` feedback-law members
/// (feedbackGuesses order), without duplicates.
std::vector<Guess> selectGuesses(const FloorModel& model, const Eigen::VectorXd& x0, int starts,
                                 const std::vector<Guess>& extra = {});

/// Max violation of all NLP constraints at a primal point z (length numVars).
double nlpViolation(const FloorModel& model, const Eigen::VectorXd& x0, const std::vector<double>& z);

const char* ipoptStatusName(int status);

}  // namespace so3floor
