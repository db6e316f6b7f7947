#pragma once
// Minimum-cost assignment (Kuhn-Munkres with potentials, O(n^2 m)). Written here because
// OpenCV has no public one and the problem is tiny (19 fiducials).
#include <Eigen/Core>

#include <vector>

namespace mtfn {

/// Assign rows to columns minimising the total cost; rectangular matrices are allowed
/// (each row gets at most one column, each column at most one row). Entries that are
/// +infinity or >= `forbidden` are gates: such a pair is never used, and a row whose only
/// choices are gated stays unassigned (-1). Returns the column of each row, or -1.
std::vector<int> solveAssignment(const Eigen::MatrixXd& cost, double forbidden = 1e18);

} // namespace mtfn
