#pragma once
// Minimum-cost assignment (Kuhn-Munkres with potentials, O(n^2 m)). Written here because
// OpenCV has no public one and the problem is tiny (19 fiducials).
#include <Eigen/Core>

#include <vector>

namespace mtfn {

/// Assign rows to columns minimising the total cost; rectangular matrices are allowed
/// (each row gets at most one column, each column at most one row). Entries that are
/// +infinity or >= `forbidden` are gates: such a pair is never used.
///
/// `unassignedCost` is what leaving a row unassigned costs. Infinite (the default): as
/// many rows as the gates allow are assigned, then the cost is minimised. Finite: a row
/// stays unassigned whenever every way of assigning it costs more, so a chain of shifted
/// pairs never beats leaving one spurious row out. Returns the column of each row, or -1.
std::vector<int> solveAssignment(const Eigen::MatrixXd& cost, double unassignedCost = 1e300, double forbidden = 1e18);

} // namespace mtfn
