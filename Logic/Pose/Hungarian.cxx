#include "Pose/Hungarian.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace mtfn {

namespace {

// Shortest-augmenting-path Hungarian algorithm for n <= m (rows <= columns), 1-based
// internally as in the classic formulation with row/column potentials u, v.
std::vector<int> assignRowsToColumns(const Eigen::MatrixXd& a) {
  const int n = static_cast<int>(a.rows()), m = static_cast<int>(a.cols());
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> u(n + 1, 0), v(m + 1, 0), minv(m + 1);
  std::vector<int> p(m + 1, 0), way(m + 1, 0);
  std::vector<char> used(m + 1);
  for (int i = 1; i <= n; ++i) {
    p[0] = i;
    int j0 = 0;
    std::fill(minv.begin(), minv.end(), inf);
    std::fill(used.begin(), used.end(), 0);
    do {
      used[j0] = 1;
      const int i0 = p[j0];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= m; ++j) {
        if (used[j]) continue;
        const double cur = a(i0 - 1, j - 1) - u[i0] - v[j];
        if (cur < minv[j]) {
          minv[j] = cur;
          way[j] = j0;
        }
        if (minv[j] < delta) {
          delta = minv[j];
          j1 = j;
        }
      }
      for (int j = 0; j <= m; ++j) {
        if (used[j]) {
          u[p[j]] += delta;
          v[j] -= delta;
        } else {
          minv[j] -= delta;
        }
      }
      j0 = j1;
    } while (p[j0] != 0);
    do {
      const int j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0);
  }
  std::vector<int> rowToCol(n, -1);
  for (int j = 1; j <= m; ++j)
    if (p[j] != 0) rowToCol[p[j] - 1] = j - 1;
  return rowToCol;
}

} // namespace

std::vector<int> solveAssignment(const Eigen::MatrixXd& cost, double unassignedCost, double forbidden) {
  const int n = static_cast<int>(cost.rows()), m = static_cast<int>(cost.cols());
  std::vector<int> result(n, -1);
  if (n == 0 || m == 0) return result;
  if (std::isfinite(unassignedCost) && unassignedCost < forbidden) {
    // Give every row a private "unassigned" column at that cost.
    Eigen::MatrixXd a = Eigen::MatrixXd::Constant(n, m + n, std::numeric_limits<double>::infinity());
    a.leftCols(m) = cost;
    for (int i = 0; i < n; ++i) a(i, m + i) = unassignedCost;
    std::vector<int> r = solveAssignment(a);
    for (int& j : r)
      if (j >= m) j = -1;
    return r;
  }
  // Gated pairs get a finite "big" cost larger than any sum of allowed costs, so the
  // algorithm stays well-defined; pairs that end up on a gate are dropped afterwards.
  double maxAllowed = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j)
      if (std::isfinite(cost(i, j)) && cost(i, j) < forbidden) maxAllowed = std::max(maxAllowed, std::abs(cost(i, j)));
  const double big = (maxAllowed + 1.0) * (std::max(n, m) + 1);
  Eigen::MatrixXd a(n, m);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) a(i, j) = (std::isfinite(cost(i, j)) && cost(i, j) < forbidden) ? cost(i, j) : big;
  std::vector<int> assign;
  if (n <= m) {
    assign = assignRowsToColumns(a);
  } else {
    const std::vector<int> colToRow = assignRowsToColumns(a.transpose());
    assign.assign(n, -1);
    for (int j = 0; j < m; ++j)
      if (colToRow[j] >= 0) assign[colToRow[j]] = j;
  }
  for (int i = 0; i < n; ++i)
    if (assign[i] >= 0 && a(i, assign[i]) >= big) assign[i] = -1;
  return assign;
}

} // namespace mtfn
